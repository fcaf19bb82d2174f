"""Eq. 1 driven by the theory's μ(φ, σ): flow curves η(σ) at each φ of the grid on a fine
stress grid, with μ_c = μ(φ = 0.80, σ = 100σ0) (the supplement's choice, :data:`MU_C_PHI`,
:data:`MU_C_SIGMA`) and their DST phase diagram (Fig. 13).

Units: stresses σ in σ0 = F0/(6πa²); viscosities η relative to the solvent η0; shear rates
γ̇ = σ/η in γ̇0 = F0/(6πη0a²); μ = σ_xy/P dimensionless; φ area fractions (docs/rheology.md).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import interpolate

from ..errors import ParameterError
from .eq1 import viscosity_from_mu
from .flow import PhaseDiagram, _crossings_of, _phi_dst_from_slopes, shear_rate
from .validate import _array, _check_method

#: The theory's μ_c is μ(φ = MU_C_PHI, σ = MU_C_SIGMA σ0) (supplement, text before Eq. 1).
MU_C_PHI = 0.80
#: See :data:`MU_C_PHI`.
MU_C_SIGMA = 100.0


@dataclass
class TheoryFlow:
    """Eq. 1 driven by the theory's μ(φ, σ) (Fig. 13): see :func:`theory_flow`.

    ``phi`` (n_φ,), ``sigma`` (n_σ,) the fine stress grid (σ0), ``mu`` and ``eta`` (n_φ, n_σ)
    (η = ∞ where μ ≤ μ_c: shear jammed), ``mu_c``, ``K``, and the phase diagram ``diagram``.
    """

    phi: np.ndarray
    sigma: np.ndarray
    mu: np.ndarray
    eta: np.ndarray
    mu_c: float
    K: float
    diagram: PhaseDiagram

    @property
    def shear_rate(self) -> np.ndarray:
        """γ̇ = σ/η (γ̇0), 0 where jammed."""
        return shear_rate(self.sigma[None, :], self.eta)


def _mu_c_from_grid(phi, sigma, mu) -> float:
    """μ(0.80, 100σ0) by bilinear interpolation in (φ, ln σ); must lie on the grid."""
    if not (phi.min() - 1e-12 <= MU_C_PHI <= phi.max() + 1e-12) or not (
        sigma.min() * (1 - 1e-12) <= MU_C_SIGMA <= sigma.max() * (1 + 1e-12)
    ):
        raise ParameterError(
            f"mu_c='theory' needs μ at φ = {MU_C_PHI} and σ = {MU_C_SIGMA}σ0 inside the grid "
            f"(φ in [{phi.min():g}, {phi.max():g}], σ in [{sigma.min():g}, {sigma.max():g}]); pass mu_c explicitly"
        )
    if phi.size == 1 and sigma.size == 1:
        return float(mu[0, 0])
    if phi.size == 1:
        return float(np.interp(np.log(MU_C_SIGMA), np.log(sigma), mu[0]))
    if sigma.size == 1:
        return float(np.interp(MU_C_PHI, phi, mu[:, 0]))
    ip = interpolate.RegularGridInterpolator((phi, np.log(sigma)), mu, method="linear")
    v = float(ip([[MU_C_PHI, np.log(MU_C_SIGMA)]])[0])
    if not np.isfinite(v):
        raise ParameterError(
            f"mu_c='theory': μ is missing at φ = {MU_C_PHI}, σ = {MU_C_SIGMA}σ0 (or a grid "
            "neighbour); pass mu_c explicitly"
        )
    return v


def theory_flow(
    phi,
    sigma,
    mu,
    *,
    mu_c: float | str = "theory",
    K: float = 1.0,
    n_fine: int = 400,
    method: str = "spline",
    phi_j_0: float = float("nan"),
) -> TheoryFlow:
    """η(φ, σ) from Eq. 1 with the theory's μ(φ, σ) (supplement Fig. 13) and its phase diagram.

    ``phi`` (n_φ,) and ``sigma`` (n_σ,, σ0) span the grid of ``mu`` (n_φ, n_σ), the theory's μ
    (the minimum of F(μ), spec §5); NaN marks points without a theory value (a φ keeps its curve
    between its finite points, η NaN outside; fewer than 2 finite points: no curve). ``mu_c="theory"`` takes μ_c = μ(φ = 0.80, σ = 100σ0) (the
    supplement's definition; bilinear in (φ, ln σ)); a float overrides it. ``K`` is the
    prefactor of Eq. 1 (η0; e.g. from :func:`fit_viscosity_from_mu`, 1 by default: Fig. 13's "∝").
    μ is interpolated along ln σ per φ (``method``: ``"spline"`` or ``"pchip"`` as in
    :func:`log_slope`, ``"linear"``; linear for 2 points) onto ``n_fine`` log-spaced stresses; η = K μ (μ − μ_c)⁻², ∞ where μ ≤ μ_c and at
    every larger stress of that φ (no flowing state above the shear-jamming stress).
    The diagram: DST crossings of the analytic slope
    d ln η/d ln σ = (dμ/d ln σ)(1/μ − 2/(μ − μ_c)) on the flowing part, shear jamming where
    μ − μ_c crosses 0 (linear in ln σ between fine samples), φ_DST from max slope(φ) = 1, and
    φ_J^μ where μ(φ, σ_max) = μ_c (linear in φ; NaN if not bracketed). ``phi_j_0`` is passed
    through (the theory's grid does not reach the frictionless limit).
    """
    phi = _array(phi, "phi")
    sigma = _array(sigma, "sigma", positive=True)
    mu = _array(mu, "mu", allow_nonfinite=True)
    if mu.shape != (phi.size, sigma.size):
        raise ParameterError(f"mu must have shape (len(phi), len(sigma)) = {(phi.size, sigma.size)}, got {mu.shape}")
    if np.any(np.diff(phi) <= 0) or np.any(np.diff(sigma) <= 0):
        raise ParameterError("phi and sigma must be strictly increasing")
    if sigma.size < 2:
        raise ParameterError("theory_flow needs at least 2 stresses per φ")
    _check_method(method)
    if isinstance(mu_c, str):
        if mu_c != "theory":
            raise ParameterError(f"mu_c must be 'theory' or a float, got {mu_c!r}")
        mc = _mu_c_from_grid(phi, sigma, mu)
    else:
        mc = float(mu_c)
    if not (K > 0 and np.isfinite(K)):
        raise ParameterError(f"K must be finite and > 0, got {K}")
    x = np.log(sigma)
    xf = np.linspace(x[0], x[-1], max(int(n_fine), 10))
    mu_f = np.full((phi.size, xf.size), np.nan)
    dmu_f = np.full_like(mu_f, np.nan)
    for k in range(phi.size):
        ok = np.isfinite(mu[k])
        if ok.sum() < 2:
            continue  # a φ with fewer than 2 theory points has no curve
        xk, mk = x[ok], mu[k][ok]
        inside = (xf >= xk[0] - 1e-12) & (xf <= xk[-1] + 1e-12)
        t = xf[inside]
        if method == "linear" or xk.size == 2:
            mu_f[k, inside] = np.interp(t, xk, mk)
            sl = np.diff(mk) / np.diff(xk)
            dmu_f[k, inside] = np.interp(t, 0.5 * (xk[1:] + xk[:-1]), sl) if sl.size > 1 else sl[0]
        elif method == "pchip" or xk.size > 3:
            ip = interpolate.PchipInterpolator(xk, mk) if method == "pchip" else interpolate.CubicSpline(xk, mk)
            mu_f[k, inside], dmu_f[k, inside] = ip(t), ip.derivative()(t)
        else:
            c = np.polyfit(xk, mk, 2)
            mu_f[k, inside], dmu_f[k, inside] = np.polyval(c, t), np.polyval(np.polyder(c), t)
    defined = np.isfinite(mu_f)
    eta = np.where(defined, viscosity_from_mu(np.where(defined, mu_f, 1.0), mc, K), np.nan)
    # above the first stress without a flowing state there is none (the shear-jamming boundary
    # is the maximal flowing stress, Fig. 2): interpolation wiggles about μ_c do not re-open flow
    for k in range(phi.size):
        bad = np.flatnonzero(defined[k] & ~np.isfinite(eta[k]))
        if bad.size:
            eta[k, bad[0] :] = np.where(defined[k, bad[0] :], np.inf, np.nan)
    n = phi.size
    on, end, smax, sj = (np.full(n, np.nan) for _ in range(4))
    br = np.full((n, 2), np.nan)
    for k in range(n):
        idx = np.flatnonzero(defined[k])
        if idx.size < 2:
            continue
        xs, ms, ds = xf[idx], mu_f[k, idx], dmu_f[k, idx]
        g = ms - mc
        flow = g > 0
        jam_idx = np.flatnonzero(~flow)
        last = xs.size - 1
        if jam_idx.size:
            j0 = int(jam_idx[0])
            if j0 > 0:
                # linear root of μ − μ_c in ln σ between the last flowing and first jammed sample
                a, b = g[j0 - 1], g[j0]
                xr = xs[j0 - 1] + a * (xs[j0] - xs[j0 - 1]) / (a - b)
                sj[k] = np.exp(xr)
                br[k] = np.exp(xs[j0 - 1]), np.exp(xs[j0])
                last = j0 - 1
            else:
                sj[k] = np.nan
                br[k] = np.nan, np.exp(xs[0])
                smax[k] = np.inf
                continue
        m_k, d_k = ms[: last + 1], ds[: last + 1]
        t, v = xs[: last + 1], d_k * (1.0 / m_k - 2.0 / (m_k - mc))
        if t.size >= 2:
            fs = lambda z, t=t, v=v: np.interp(z, t, v)  # noqa: E731
            up, down, m, _ = _crossings_of(fs, t[0], t[-1], t.size)
            smax[k] = np.inf if jam_idx.size else m
            if up.size:
                on[k] = np.exp(up[0])
            if down.size:
                end[k] = np.exp(down[-1])
    # φ_J^μ: μ(φ, σ_max) = μ_c
    top = mu_f[:, -1] - mc
    pj = float("nan")
    for k in range(n - 1):
        if top[k] > 0 >= top[k + 1]:
            pj = float(phi[k] + top[k] * (phi[k + 1] - phi[k]) / (top[k] - top[k + 1]))
            break
    else:
        if n and top[-1] == 0:
            pj = float(phi[-1])
    diag = PhaseDiagram(
        "theory",
        phi,
        on,
        end,
        smax,
        sj,
        br,
        _phi_dst_from_slopes(phi, smax),
        pj,
        float(phi_j_0),
        {"method": method, "mu_c": mc, "K": float(K)},
    )
    return TheoryFlow(phi, np.exp(xf), mu_f, eta, mc, float(K), diag)
