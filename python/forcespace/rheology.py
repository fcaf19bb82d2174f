"""Rheology: Eq. 1, flow curves, the DST locus, shear jamming, Wyart–Cates and μ(I_v).

Units: stresses σ (shear stress σ_xy) in σ0 = F0/(6πa²); viscosities η relative to the solvent
η0 (η_r = σ_xy/(η0 γ̇)); shear rates γ̇ = σ/η in γ̇0 = F0/(6πη0a²); μ = σ_xy/P (the stress
anisotropy, dimensionless). Packing fractions φ are area fractions. See docs/rheology.md and
``spec/force-space.md`` §6.

Contents
--------
* **Eq. 1 of the supplement**, η = K μ (μ − μ_c)⁻²:
  :func:`eq1_viscosity`, :func:`fit_eq1` (μ_c = the lowest observed μ by default, K fitted with
  its error; Fig. 1) and :func:`theory_flow` (Eq. 1 driven by a theory μ(φ, σ) with
  μ_c = μ(φ = 0.80, σ = 100σ0); Fig. 13).
* **Flow curves and the DST locus**: :func:`log_slope` (d ln η/d ln σ by a documented
  interpolation), :func:`dst_crossings` (where d ln η/d ln σ = 1, i.e. dγ̇/dσ = 0),
  :func:`shear_jamming_stress`, :func:`phase_diagram_from_curves` (DST locus, shear-jamming
  boundary, φ_DST).
* **Wyart–Cates**: :class:`WyartCates` (f(σ), φ_J(σ), η(φ, σ), the closed-form DST line
  φ_DST(σ) = φ_J²/(φ_J + α σ|dφ_J/dσ|), its minimum, shear jamming
  σ_SJ(φ) = σ* ln[(φ0 − φμ)/(φ − φμ)]) and :func:`fit_wyart_cates` (φ0, φμ, σ*, A with errors).
* **Boyer–Guazzelli–Pouliquen** μ(I_v) rheology: :class:`BoyerGuazzelliPouliquen`.
* **Steady state** of a stress-controlled run (η, μ with block errors, jammed flag):
  :func:`steady_state`.

DST interpolation (the documented choice)
-----------------------------------------
Along one flow curve at fixed φ, ln η is interpolated as a function of ln σ by a cubic spline
(``method="spline"``, not-a-knot; with 3 points a parabola, with 2 a straight line) or by a
monotone PCHIP cubic (``method="pchip"``), and the slope s(σ) = d ln η/d ln σ is the analytic
derivative of that interpolant. The DST points are the roots of s − 1, located by sampling s on
a fine grid (``n_fine`` points per interval of data) and refining each sign change with Brent's
method. A crossing with s rising through 1 is the DST *onset* (lower turning point of the
S-curve, γ̇ starts to decrease with σ); s falling through 1 is the *end* of the DST region
(upper turning point). ``method="linear"`` uses midpoint finite differences of (ln σ, ln η),
linearly interpolated: robust for noisy data, first-order accurate.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable

import numpy as np
from scipy import interpolate, optimize

__all__ = [
    "eq1_viscosity",
    "Eq1Fit",
    "fit_eq1",
    "TheoryFlow",
    "theory_flow",
    "shear_rate",
    "log_slope",
    "DSTCrossings",
    "dst_crossings",
    "shear_jamming_stress",
    "PhaseDiagram",
    "phase_diagram_from_curves",
    "WyartCates",
    "WyartCatesFit",
    "fit_wyart_cates",
    "BoyerGuazzelliPouliquen",
    "MU_C_PHI",
    "MU_C_SIGMA",
    "SteadyState",
    "steady_state",
]

#: The theory's μ_c is μ(φ = MU_C_PHI, σ = MU_C_SIGMA σ0) (supplement, text before Eq. 1).
MU_C_PHI = 0.80
#: See :data:`MU_C_PHI`.
MU_C_SIGMA = 100.0

_METHODS = ("spline", "pchip", "linear")


# ----------------------------------------------------------------------------- validation
def _array(x, name: str, *, positive: bool = False, allow_nonfinite: bool = False) -> np.ndarray:
    try:
        a = np.asarray(x, dtype=np.float64)
    except (TypeError, ValueError) as e:
        raise ValueError(f"{name} must be numeric: {e}") from None
    a = np.atleast_1d(a)
    if not allow_nonfinite and not np.all(np.isfinite(a)):
        raise ValueError(f"{name} must be finite")
    if positive and np.any(a[np.isfinite(a)] <= 0):
        raise ValueError(f"{name} must be > 0")
    return a


def _check_method(method: str) -> None:
    if method not in _METHODS:
        raise ValueError(f"method must be one of {_METHODS}, got {method!r}")


# ----------------------------------------------------------------------------- Eq. 1
def eq1_viscosity(mu, mu_c: float, K: float = 1.0) -> np.ndarray:
    """Supplement Eq. 1: η = K μ (μ − μ_c)⁻² (relative viscosity, units of η0).

    Valid for μ → μ_c⁺. Where μ ≤ μ_c there is no flowing state (shear jammed): ``inf``.
    """
    mu = np.asarray(mu, dtype=np.float64)
    with np.errstate(divide="ignore", invalid="ignore"):
        eta = K * mu / (mu - mu_c) ** 2
    return np.where(mu > mu_c, eta, np.inf)


@dataclass(frozen=True)
class Eq1Fit:
    """Result of :func:`fit_eq1`.

    ``K`` and ``K_err`` (1σ, from the scatter of ln η about the model, or the given errors),
    ``mu_c`` (and ``mu_c_err``, 0 unless μ_c was fitted), ``n_used`` points entering the fit
    (points at μ ≤ μ_c are excluded: Eq. 1 has no flowing state there), ``chi2_red`` the reduced
    χ² of ln η (≈ 1 when ``eta_err`` is right), ``mu_c_mode`` "lowest", "given" or "fit".
    """

    K: float
    K_err: float
    mu_c: float
    mu_c_err: float
    n_used: int
    chi2_red: float
    mu_c_mode: str

    def viscosity(self, mu) -> np.ndarray:
        """η(μ) of the fitted Eq. 1."""
        return eq1_viscosity(mu, self.mu_c, self.K)


def fit_eq1(mu, eta, eta_err=None, *, mu_c: float | str = "lowest") -> Eq1Fit:
    """Fit Eq. 1, η = K μ (μ − μ_c)⁻², to simulated (μ, η) pairs (Fig. 1).

    ``mu`` (dimensionless stress anisotropy σ_xy/P) and ``eta`` (relative viscosity, η0) are
    steady-state means over flowing states; points with non-finite η or μ (shear jammed: no steady flowing state) are ignored.
    ``mu_c="lowest"`` (the supplement's choice, 0.285 there) takes the lowest observed μ, and that
    point itself (where Eq. 1 diverges) leaves the fit; a float fixes μ_c; ``"fit"`` fits μ_c
    too (nonlinear least squares, μ_c < min μ). K is fitted in ln η, weighted by
    ``eta_err/eta`` if given (otherwise unweighted, error from the residual scatter).
    """
    mu = _array(mu, "mu", allow_nonfinite=True)
    eta = _array(eta, "eta", allow_nonfinite=True)
    if mu.shape != eta.shape:
        raise ValueError(f"mu and eta must have the same shape, got {mu.shape} and {eta.shape}")
    if eta_err is None:
        err = np.full_like(eta, np.nan)
    else:
        err = _array(eta_err, "eta_err", allow_nonfinite=True)
        if err.shape != eta.shape:
            raise ValueError("eta_err must have the shape of eta")
    ok = np.isfinite(eta) & (eta > 0) & np.isfinite(mu)
    mu, eta, err = mu[ok], eta[ok], err[ok]
    if mu.size < 2:
        raise ValueError(f"fit_eq1 needs at least 2 flowing (finite η > 0) points, got {mu.size}")
    weighted = eta_err is not None and np.all(np.isfinite(err) & (err > 0))
    sig_ln = err / eta if weighted else np.ones_like(eta)

    if isinstance(mu_c, str):
        if mu_c not in ("lowest", "fit"):
            raise ValueError(f"mu_c must be 'lowest', 'fit' or a float, got {mu_c!r}")
        mode = mu_c
    else:
        mode = "given"
        mu_c = float(mu_c)
        if not np.isfinite(mu_c):
            raise ValueError("mu_c must be finite")

    def lnK_given(mc):
        use = mu > mc
        g = np.log(mu[use] / (mu[use] - mc) ** 2)
        w = 1.0 / sig_ln[use] ** 2
        y = np.log(eta[use]) - g
        lnK = np.sum(w * y) / np.sum(w)
        return lnK, use, y, w

    if mode in ("lowest", "given"):
        mc = float(mu.min()) if mode == "lowest" else mu_c
        lnK, use, y, w = lnK_given(mc)
        n = int(use.sum())
        if n < 1:
            raise ValueError(f"no point has μ > μ_c = {mc:g}")
        res = (y - lnK) * np.sqrt(w)
        dof = n - 1
        chi2 = float(np.sum(res**2) / dof) if dof > 0 else float("nan")
        if weighted:
            var_lnK = 1.0 / np.sum(w)
        else:
            var_lnK = (np.sum((y - lnK) ** 2) / dof / n) if dof > 0 else float("nan")
        K = float(np.exp(lnK))
        return Eq1Fit(K, K * float(np.sqrt(var_lnK)), mc, 0.0, n, chi2, mode)

    # mode == "fit": ln η = ln K + ln μ − 2 ln(μ − μ_c), μ_c < min μ
    lo_mu = float(mu.min())
    if mu.size < 3:
        raise ValueError("fitting μ_c needs at least 3 flowing points")

    def resid(p):
        lnK, mc = p
        return (np.log(eta) - lnK - np.log(mu) + 2 * np.log(mu - mc)) / sig_ln

    span = float(np.ptp(mu)) or 0.1
    best = None
    for frac in (0.05, 0.2, 0.5, 1.0):
        mc0 = lo_mu - frac * span
        lnK0 = float(np.mean(np.log(eta) - np.log(mu / (mu - mc0) ** 2)))
        try:
            r = optimize.least_squares(resid, [lnK0, mc0], bounds=([-np.inf, -np.inf], [np.inf, lo_mu - 1e-12 * max(1, abs(lo_mu))]))
        except ValueError:
            continue
        if best is None or r.cost < best.cost:
            best = r
    if best is None:
        raise ValueError("Eq. 1 fit with free μ_c did not converge")
    n = mu.size
    dof = n - 2
    J = best.jac
    cov = np.linalg.pinv(J.T @ J)
    chi2 = float(2 * best.cost / dof) if dof > 0 else float("nan")
    if not weighted and dof > 0:
        cov = cov * chi2
    lnK, mc = best.x
    K = float(np.exp(lnK))
    return Eq1Fit(K, K * float(np.sqrt(cov[0, 0])), float(mc), float(np.sqrt(cov[1, 1])), n, chi2, "fit")


# ----------------------------------------------------------------------------- flow curves
def shear_rate(sigma, eta) -> np.ndarray:
    """γ̇ = σ/η (σ in σ0, η in η0 → γ̇ in γ̇0 = σ0/η0). A jammed state (η = ∞) has γ̇ = 0."""
    sigma = np.asarray(sigma, dtype=np.float64)
    eta = np.asarray(eta, dtype=np.float64)
    with np.errstate(divide="ignore"):
        return np.where(np.isinf(eta), 0.0, sigma / eta)


def _sorted_curve(sigma, eta) -> tuple[np.ndarray, np.ndarray]:
    sigma = _array(sigma, "sigma", positive=True)
    eta = _array(eta, "eta", positive=True)
    if sigma.shape != eta.shape or sigma.ndim != 1:
        raise ValueError(f"sigma and eta must be 1D of equal length, got {sigma.shape}, {eta.shape}")
    o = np.argsort(sigma)
    sigma, eta = sigma[o], eta[o]
    if np.any(np.diff(sigma) <= 0):
        raise ValueError("sigma values must be distinct")
    return np.log(sigma), np.log(eta)


def _slope_function(x: np.ndarray, y: np.ndarray, method: str) -> Callable[[np.ndarray], np.ndarray]:
    """s(x) = dy/dx of the interpolant of (x, y) = (ln σ, ln η); see the module docstring."""
    _check_method(method)
    if x.size < 2:
        raise ValueError("a flow curve needs at least 2 stresses")
    if method == "linear" or x.size == 2:
        xm = 0.5 * (x[1:] + x[:-1])
        sm = np.diff(y) / np.diff(x)
        if sm.size == 1:
            return lambda t: np.full_like(np.asarray(t, dtype=float), sm[0])
        return lambda t: np.interp(t, xm, sm)
    if method == "pchip":
        return interpolate.PchipInterpolator(x, y).derivative()
    if x.size == 3:  # not-a-knot with 3 points: the interpolating parabola
        c = np.polyfit(x, y, 2)
        dc = np.polyder(c)
        return lambda t: np.polyval(dc, t)
    return interpolate.CubicSpline(x, y, bc_type="not-a-knot").derivative()


def log_slope(sigma, eta, *, method: str = "spline", at=None) -> np.ndarray:
    """d ln η / d ln σ of a flow curve (see the module docstring for ``method``).

    ``sigma`` (σ0) and ``eta`` (η0) are the curve's points (flowing states only, any order);
    ``at`` are the stresses where the slope is evaluated (default: the data's σ).
    DST, dγ̇/dσ = 0, is where this equals 1; above 1, γ̇ decreases with σ.
    """
    x, y = _sorted_curve(sigma, eta)
    s = _slope_function(x, y, method)
    t = x if at is None else np.log(_array(at, "at", positive=True))
    return np.asarray(s(t), dtype=np.float64)


@dataclass(frozen=True)
class DSTCrossings:
    """Stresses (σ0) where d ln η/d ln σ = 1 along one flow curve.

    ``onset``: the slope rises through 1 (start of the DST region, lower turning point of the
    S-curve); ``end``: the slope falls through 1 (upper turning point). ``max_slope`` is the
    largest slope of the interpolant in the data range, at ``sigma_max_slope``.
    """

    onset: np.ndarray
    end: np.ndarray
    max_slope: float
    sigma_max_slope: float


def _crossings_of(s: Callable, x0: float, x1: float, n: int, level: float = 1.0):
    t = np.linspace(x0, x1, n)
    v = np.asarray(s(t), dtype=float) - level
    up, down = [], []
    for k in range(n - 1):
        a, b = v[k], v[k + 1]
        if a == 0.0 and k > 0:
            continue  # counted as the right end of the previous interval
        if a == 0.0 or b == 0.0 or (a < 0) != (b < 0):
            if a == 0.0:
                r = t[k]
            elif b == 0.0:
                r = t[k + 1]
            else:
                r = optimize.brentq(lambda z: float(s(z)) - level, t[k], t[k + 1], xtol=1e-13)
            # direction from the neighbouring samples
            lo = v[k - 1] if (a == 0.0 and k > 0) else a
            hi = v[k + 2] if (b == 0.0 and k + 2 < n) else b
            if lo < 0 <= hi or (lo <= 0 < hi):
                up.append(r)
            elif hi < 0 <= lo or (hi <= 0 < lo):
                down.append(r)
    k = int(np.argmax(v))
    return np.array(up), np.array(down), float(v[k] + level), float(t[k])


def dst_crossings(sigma, eta, *, method: str = "spline", n_fine: int = 200) -> DSTCrossings:
    """DST points of one flow curve η(σ): roots of d ln η/d ln σ = 1 in the data range.

    ``sigma`` in σ0, ``eta`` in η0 (flowing states; at least 2). Interpolation per the module
    docstring; ``n_fine`` samples per data interval bracket the roots, Brent refines them.
    """
    x, y = _sorted_curve(sigma, eta)
    s = _slope_function(x, y, method)
    n = max(2, int(n_fine)) * (x.size - 1) + 1
    up, down, smax, tmax = _crossings_of(s, x[0], x[-1], n)
    return DSTCrossings(np.exp(up), np.exp(down), smax, float(np.exp(tmax)))


def shear_jamming_stress(sigma, jammed) -> tuple[float, float, float]:
    """Shear-jamming boundary of one φ from a stress scan with jammed/flowing flags.

    ``sigma`` (σ0) and ``jammed`` (bool: no flowing steady state, γ̇ → 0 in the simulation or
    μ ≤ μ_c in the theory). Returns ``(estimate, last_flowing, first_jammed)``: the bracket is
    the largest flowing stress below the lowest jammed stress and that jammed stress, the estimate
    their geometric mean (the boundary is a stress above which no flowing state exists). All NaN
    if no point is jammed; ``last_flowing`` NaN if even the lowest stress is jammed.
    """
    sigma = _array(sigma, "sigma", positive=True)
    jammed = np.asarray(jammed, dtype=bool)
    if jammed.shape != sigma.shape:
        raise ValueError("jammed must have the shape of sigma")
    if not jammed.any():
        return (float("nan"),) * 3
    first = float(sigma[jammed].min())
    below = sigma[(~jammed) & (sigma < first)]
    if below.size == 0:
        return float("nan"), float("nan"), first
    last = float(below.max())
    return float(np.sqrt(last * first)), last, first


# ----------------------------------------------------------------------------- phase diagram
@dataclass
class PhaseDiagram:
    """The (φ, σ) DST phase diagram (Fig. 2) of one source ("simulation", "theory", ...).

    Per φ in ``phi``: ``sigma_dst_onset`` / ``sigma_dst_end`` (σ0; NaN where absent: the first
    onset and the last end crossing), ``max_slope`` (max d ln η/d ln σ), ``sigma_sj`` (shear
    jamming estimate, σ0, NaN if none) with its bracket ``sigma_sj_bracket`` (n, 2).
    Scalars: ``phi_dst`` (lowest φ with DST: where max_slope(φ) = 1, linear interpolation in φ
    between the grid's φ; NaN if no curve or every curve reaches 1), ``phi_j_mu``, ``phi_j_0``
    (frictional and frictionless jamming fractions, NaN when the source does not give them).
    """

    source: str
    phi: np.ndarray
    sigma_dst_onset: np.ndarray
    sigma_dst_end: np.ndarray
    max_slope: np.ndarray
    sigma_sj: np.ndarray
    sigma_sj_bracket: np.ndarray
    phi_dst: float
    phi_j_mu: float = float("nan")
    phi_j_0: float = float("nan")
    meta: dict = field(default_factory=dict)

    def as_dict(self) -> dict:
        """Plain dict (arrays and floats) for the results file."""
        return {
            "source": self.source,
            "phi": self.phi,
            "sigma_dst_onset": self.sigma_dst_onset,
            "sigma_dst_end": self.sigma_dst_end,
            "max_slope": self.max_slope,
            "sigma_sj": self.sigma_sj,
            "sigma_sj_bracket": self.sigma_sj_bracket,
            "phi_dst": self.phi_dst,
            "phi_j_mu": self.phi_j_mu,
            "phi_j_0": self.phi_j_0,
        }


def _phi_dst_from_slopes(phi: np.ndarray, smax: np.ndarray) -> float:
    """Lowest φ where max slope reaches 1, linear interpolation between grid φ."""
    ok = np.isfinite(smax)
    phi, smax = phi[ok], smax[ok]
    if phi.size == 0:
        return float("nan")
    o = np.argsort(phi)
    phi, smax = phi[o], smax[o]
    above = np.flatnonzero(smax >= 1.0)
    if above.size == 0:
        return float("nan")
    k = int(above[0])
    if k == 0:
        return float("nan")  # DST already at the lowest φ: φ_DST below the grid
    p0, p1, s0, s1 = phi[k - 1], phi[k], smax[k - 1], smax[k]
    return float(p0 + (1.0 - s0) * (p1 - p0) / (s1 - s0))


def phase_diagram_from_curves(phi, sigma, eta, jammed=None, *, method: str = "spline",
                              source: str = "simulation", phi_j_mu: float = float("nan"),
                              phi_j_0: float = float("nan")) -> PhaseDiagram:
    """Phase diagram from flow curves on a (φ, σ) set of points.

    ``phi``, ``sigma`` (σ0), ``eta`` (η0) are equal-length 1D arrays, one entry per state point;
    ``jammed`` (bool, default: ``eta`` non-finite) marks points without a flowing state. For each
    distinct φ the flowing points form the flow curve whose DST crossings
    (:func:`dst_crossings`) and shear-jamming stress (:func:`shear_jamming_stress`) are found.
    A φ whose curve diverges (a jammed point above flowing ones) has DST into shear jamming; its
    ``max_slope`` is ``inf`` when fewer than 2 flowing points are left. ``phi_j_mu``/``phi_j_0``
    are passed through (e.g. from :func:`fit_wyart_cates`).
    """
    phi = _array(phi, "phi")
    sigma = _array(sigma, "sigma", positive=True)
    eta = _array(eta, "eta", allow_nonfinite=True)
    if not (phi.shape == sigma.shape == eta.shape):
        raise ValueError("phi, sigma and eta must have the same shape")
    jam = ~(np.isfinite(eta) & (eta > 0)) if jammed is None else np.asarray(jammed, dtype=bool)
    if jam.shape != phi.shape:
        raise ValueError("jammed must have the shape of phi")
    phis = np.unique(phi)
    n = phis.size
    on, end, smax, sj = (np.full(n, np.nan) for _ in range(4))
    br = np.full((n, 2), np.nan)
    for k, p in enumerate(phis):
        sel = phi == p
        s, e, j = sigma[sel], eta[sel], jam[sel]
        sj[k], br[k, 0], br[k, 1] = shear_jamming_stress(s, j)
        flow = ~j
        if np.isfinite(br[k, 1]):
            flow &= s < br[k, 1]  # flowing states below the jamming stress form the curve
        if flow.sum() >= 2:
            c = dst_crossings(s[flow], e[flow], method=method)
            smax[k] = c.max_slope
            if c.onset.size:
                on[k] = c.onset[0]
            if c.end.size:
                end[k] = c.end[-1]
        elif np.isfinite(sj[k]) or np.isfinite(br[k, 1]):
            smax[k] = np.inf
        if np.isfinite(br[k, 1]) and not np.isfinite(on[k]) and np.isfinite(smax[k]):
            smax[k] = np.inf  # the curve diverges before the jammed point: DST into SJ
    return PhaseDiagram(source, phis, on, end, smax, sj, br, _phi_dst_from_slopes(phis, smax),
                        float(phi_j_mu), float(phi_j_0), {"method": method})


# ----------------------------------------------------------------------------- theory (Eq. 1)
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
        raise ValueError(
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
        raise ValueError(f"mu_c='theory': μ is missing at φ = {MU_C_PHI}, σ = {MU_C_SIGMA}σ0 (or a grid "
                         "neighbour); pass mu_c explicitly")
    return v


def theory_flow(phi, sigma, mu, *, mu_c: float | str = "theory", K: float = 1.0,
                n_fine: int = 400, method: str = "spline", phi_j_0: float = float("nan")) -> TheoryFlow:
    """η(φ, σ) from Eq. 1 with the theory's μ(φ, σ) (supplement Fig. 13) and its phase diagram.

    ``phi`` (n_φ,) and ``sigma`` (n_σ,, σ0) span the grid of ``mu`` (n_φ, n_σ), the theory's μ
    (the minimum of F(μ), spec §5); NaN marks points without a theory value (a φ keeps its curve
    between its finite points, η NaN outside; fewer than 2 finite points: no curve). ``mu_c="theory"`` takes μ_c = μ(φ = 0.80, σ = 100σ0) (the
    supplement's definition; bilinear in (φ, ln σ)); a float overrides it. ``K`` is the
    prefactor of Eq. 1 (η0; e.g. from :func:`fit_eq1`, 1 by default: Fig. 13's "∝").
    μ is interpolated along ln σ per φ (spline or pchip as in :func:`log_slope`, linear for 2
    points) onto ``n_fine`` log-spaced stresses; η = K μ (μ − μ_c)⁻², ∞ where μ ≤ μ_c and at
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
        raise ValueError(f"mu must have shape (len(phi), len(sigma)) = {(phi.size, sigma.size)}, got {mu.shape}")
    if np.any(np.diff(phi) <= 0) or np.any(np.diff(sigma) <= 0):
        raise ValueError("phi and sigma must be strictly increasing")
    if sigma.size < 2:
        raise ValueError("theory_flow needs at least 2 stresses per φ")
    _check_method(method)
    if isinstance(mu_c, str):
        if mu_c != "theory":
            raise ValueError(f"mu_c must be 'theory' or a float, got {mu_c!r}")
        mc = _mu_c_from_grid(phi, sigma, mu)
    else:
        mc = float(mu_c)
    if not (K > 0 and np.isfinite(K)):
        raise ValueError(f"K must be finite and > 0, got {K}")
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
    eta = np.where(defined, eq1_viscosity(np.where(defined, mu_f, 1.0), mc, K), np.nan)
    # above the first stress without a flowing state there is none (the shear-jamming boundary
    # is the maximal flowing stress, Fig. 2): interpolation wiggles about μ_c do not re-open flow
    for k in range(phi.size):
        bad = np.flatnonzero(defined[k] & ~np.isfinite(eta[k]))
        if bad.size:
            eta[k, bad[0]:] = np.where(defined[k, bad[0]:], np.inf, np.nan)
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
    diag = PhaseDiagram("theory", phi, on, end, smax, sj, br, _phi_dst_from_slopes(phi, smax), pj,
                        float(phi_j_0), {"method": method, "mu_c": mc, "K": float(K)})
    return TheoryFlow(phi, np.exp(xf), mu_f, eta, mc, float(K), diag)


# ----------------------------------------------------------------------------- Wyart–Cates
@dataclass(frozen=True)
class WyartCates:
    """Wyart–Cates model (PRL 112, 098302 (2014)), spec §6.

    f(σ) = 1 − exp(−(σ/σ*)^β) (β = ``stretch``, 1: the plain exponential), the jamming fraction
    φ_J(σ) = f φ_μ + (1 − f) φ_0, and η_r = A (1 − φ/φ_J)^(−α) (α = ``alpha``, 2 by default),
    σ and σ* in σ0, η in η0. φ_0 is the frictionless (φ_J^0), φ_μ the frictional (φ_J^μ) jamming
    fraction, φ_μ < φ_0.
    """

    phi_0: float
    phi_mu: float
    sigma_star: float
    A: float = 1.0
    alpha: float = 2.0
    stretch: float = 1.0

    def __post_init__(self):
        for name in ("phi_0", "phi_mu", "sigma_star", "A", "alpha", "stretch"):
            v = getattr(self, name)
            if not np.isfinite(v):
                raise ValueError(f"{name} must be finite, got {v}")
        if not (0 < self.phi_mu < self.phi_0 < 1):
            raise ValueError(f"need 0 < phi_mu < phi_0 < 1, got phi_mu={self.phi_mu}, phi_0={self.phi_0}")
        if self.sigma_star <= 0 or self.A <= 0 or self.alpha <= 0 or self.stretch <= 0:
            raise ValueError("sigma_star, A, alpha and stretch must be > 0")

    def fraction(self, sigma) -> np.ndarray:
        """f(σ), the fraction of frictional contacts."""
        z = (np.asarray(sigma, dtype=np.float64) / self.sigma_star) ** self.stretch
        return -np.expm1(-z)

    def dfraction(self, sigma) -> np.ndarray:
        """df/dσ (1/σ0)."""
        s = np.asarray(sigma, dtype=np.float64)
        b = self.stretch
        z = (s / self.sigma_star) ** b
        return b / self.sigma_star * (s / self.sigma_star) ** (b - 1) * np.exp(-z)

    def phi_j(self, sigma) -> np.ndarray:
        """φ_J(σ) = f φ_μ + (1 − f) φ_0."""
        f = self.fraction(sigma)
        return f * self.phi_mu + (1 - f) * self.phi_0

    def dphi_j(self, sigma) -> np.ndarray:
        """dφ_J/dσ = −(φ_0 − φ_μ) f'(σ) (< 0), 1/σ0."""
        return -(self.phi_0 - self.phi_mu) * self.dfraction(sigma)

    def viscosity(self, phi, sigma) -> np.ndarray:
        """η_r(φ, σ) = A (1 − φ/φ_J)^(−α); ∞ where φ ≥ φ_J (shear jammed)."""
        pj = self.phi_j(sigma)
        phi = np.asarray(phi, dtype=np.float64)
        with np.errstate(divide="ignore", invalid="ignore"):
            eta = self.A * (1 - phi / pj) ** (-self.alpha)
        return np.where(phi < pj, eta, np.inf)

    def log_slope(self, phi, sigma) -> np.ndarray:
        """Closed form d ln η/d ln σ = α φ σ |φ_J'| / (φ_J (φ_J − φ)) (flowing states)."""
        pj = self.phi_j(sigma)
        s = np.asarray(sigma, dtype=np.float64)
        return self.alpha * phi * s * np.abs(self.dphi_j(s)) / (pj * (pj - phi))

    def dst_phi(self, sigma) -> np.ndarray:
        """Closed-form DST line: φ_DST(σ) = φ_J² / (φ_J + α σ |dφ_J/dσ|) (slope = 1 there)."""
        pj = self.phi_j(sigma)
        s = np.asarray(sigma, dtype=np.float64)
        return pj**2 / (pj + self.alpha * s * np.abs(self.dphi_j(s)))

    def dst_minimum(self) -> tuple[float, float]:
        """(φ_DST, σ at the minimum) of the DST line: the lowest φ showing DST."""
        ls = np.log(self.sigma_star)
        g = lambda x: float(self.dst_phi(np.exp(x)))  # noqa: E731
        xs = np.linspace(ls - 6, ls + 6, 241)
        k = int(np.argmin([g(x) for x in xs]))
        r = optimize.minimize_scalar(g, bracket=(xs[max(k - 1, 0)], xs[k], xs[min(k + 1, xs.size - 1)]),
                                     tol=1e-12) if 0 < k < xs.size - 1 else None
        if r is None:
            return g(xs[k]), float(np.exp(xs[k]))
        return float(r.fun), float(np.exp(r.x))

    def dst_sigma(self, phi) -> tuple[float, float]:
        """The two stresses (onset, end) where d ln η/d ln σ = 1 at ``phi``; NaN where absent.

        For φ ≥ φ_μ the end does not exist (DST into shear jamming): NaN. Roots of the closed
        form φ_DST(σ) = φ on each side of its minimum (Brent in ln σ).
        """
        phi = float(phi)
        pmin, smin = self.dst_minimum()
        if phi < pmin:
            return float("nan"), float("nan")
        h = lambda x: float(self.dst_phi(np.exp(x))) - phi  # noqa: E731
        xm = np.log(smin)
        lo, hi = float("nan"), float("nan")
        a = xm
        while h(a) < 0 and a > xm - 60:
            a -= 1.0
        if h(a) >= 0:
            lo = float(np.exp(optimize.brentq(h, a, xm, xtol=1e-14)))
        b = xm
        while h(b) < 0 and b < xm + 60:
            b += 1.0
        if h(b) >= 0 and phi < self.phi_mu:
            hi = float(np.exp(optimize.brentq(h, xm, b, xtol=1e-14)))
        return lo, hi

    def shear_jamming_sigma(self, phi) -> np.ndarray:
        """σ_SJ(φ) = σ* [ln((φ_0 − φ_μ)/(φ − φ_μ))]^(1/β) for φ_μ < φ < φ_0; NaN otherwise.

        Above σ_SJ, φ ≥ φ_J(σ): no flowing state. (β = 1: the spec's closed form.)
        """
        phi = np.asarray(phi, dtype=np.float64)
        with np.errstate(divide="ignore", invalid="ignore"):
            z = np.log((self.phi_0 - self.phi_mu) / (phi - self.phi_mu))
            out = self.sigma_star * z ** (1.0 / self.stretch)
        return np.where((phi > self.phi_mu) & (phi < self.phi_0), out, np.nan)

    def phase_diagram(self, phi) -> PhaseDiagram:
        """The Wyart–Cates diagram on the given φ values (closed forms)."""
        phi = _array(phi, "phi")
        on = np.empty(phi.size)
        end = np.empty(phi.size)
        for k, p in enumerate(phi):
            on[k], end[k] = self.dst_sigma(p)
        sj = self.shear_jamming_sigma(phi)
        pmin, smin = self.dst_minimum()
        smax = np.full(phi.size, np.nan)
        return PhaseDiagram("wyart-cates", phi, on, end, smax, sj, np.column_stack([sj, sj]), pmin,
                            self.phi_mu, self.phi_0, {"sigma_at_phi_dst": smin})


@dataclass(frozen=True)
class WyartCatesFit:
    """Result of :func:`fit_wyart_cates`: ``model`` (best fit), ``errors`` (1σ of phi_0, phi_mu,
    sigma_star, A), ``covariance`` (4×4, that order), ``chi2_red`` (of ln η), ``n_used``."""

    model: WyartCates
    errors: dict
    covariance: np.ndarray
    chi2_red: float
    n_used: int


def fit_wyart_cates(phi, sigma, eta, eta_err=None, *, alpha: float = 2.0, stretch: float = 1.0,
                    p0: dict | None = None) -> WyartCatesFit:
    """Fit the Wyart–Cates model (φ_0, φ_μ, σ*, A) to flow curves, in ln η.

    ``phi``, ``sigma`` (σ0), ``eta`` (η0) are equal-length arrays of state points; non-finite η
    (jammed) are left out. ``eta_err`` (1σ of η) weights the residuals (ln η errors
    ``eta_err/eta``); without it the covariance is scaled by the residual variance. ``alpha`` and
    ``stretch`` are held fixed. A flowing point needs φ < φ_J(σ) ≤ φ_0: the fit keeps φ_0 above
    every flowing φ (bound) and penalises φ ≥ φ_J smoothly (a steep barrier in the residual).
    ``p0`` optional starting values (keys phi_0, phi_mu, sigma_star, A).
    Errors: square roots of the diagonal of (JᵀJ)⁻¹ (× χ²_red when unweighted), with σ* fitted
    in ln σ* and A in ln A and propagated back (δσ* = σ* δ ln σ*).
    """
    phi = _array(phi, "phi")
    sigma = _array(sigma, "sigma", positive=True)
    eta = _array(eta, "eta", allow_nonfinite=True)
    if not (phi.shape == sigma.shape == eta.shape):
        raise ValueError("phi, sigma and eta must have the same shape")
    ok = np.isfinite(eta) & (eta > 0)
    weighted = eta_err is not None
    if weighted:
        err = _array(eta_err, "eta_err", allow_nonfinite=True)
        if err.shape != eta.shape:
            raise ValueError("eta_err must have the shape of eta")
        ok &= np.isfinite(err) & (err > 0)
        sig_ln = err[ok] / eta[ok]
    phi, sigma, eta = phi[ok], sigma[ok], eta[ok]
    if phi.size < 5:
        raise ValueError(f"fit_wyart_cates needs at least 5 flowing points, got {phi.size}")
    if not weighted:
        sig_ln = np.ones_like(eta)
    y = np.log(eta)
    pmax = float(phi.max())

    def model_ln(p):
        phi0, phimu, lss, lnA = p
        f = -np.expm1(-(sigma / np.exp(lss)) ** stretch)
        pj = f * phimu + (1 - f) * phi0
        gap = 1 - phi / pj
        # barrier: the model needs gap > 0; below eps, ln(gap) is continued linearly (C¹, finite)
        eps = 1e-6
        ln_gap = np.log(np.maximum(gap, eps)) + np.minimum(gap - eps, 0.0) / eps
        return lnA - alpha * ln_gap

    resid = lambda p: (model_ln(p) - y) / sig_ln  # noqa: E731
    lo = [pmax + 1e-6, 0.3, np.log(sigma.min()) - 5, -20]
    hi = [0.999, 0.999, np.log(sigma.max()) + 5, 20]
    starts = []
    if p0:
        starts.append([p0.get("phi_0", pmax + 0.05), p0.get("phi_mu", pmax - 0.01),
                       np.log(p0.get("sigma_star", np.sqrt(sigma.min() * sigma.max()))), np.log(p0.get("A", 1.0))])
    for d0 in (0.02, 0.06, 0.12):
        for lss in np.log(sigma.min()) + np.linspace(0, np.log(sigma.max() / sigma.min()), 4):
            for dm in (0.01, 0.04):
                starts.append([min(pmax + d0, 0.99), max(pmax - dm, 0.31), lss, 0.0])
    best = None
    for s0 in starts:
        s0 = np.clip(s0, np.array(lo) + 1e-9, np.array(hi) - 1e-9)
        try:
            r = optimize.least_squares(resid, s0, bounds=(lo, hi), x_scale=[0.01, 0.01, 1.0, 1.0], max_nfev=2000)
        except ValueError:
            continue
        if best is None or r.cost < best.cost:
            best = r
    if best is None or not best.success and best.status <= 0:
        raise ValueError("Wyart–Cates fit did not converge")
    n = phi.size
    dof = n - 4
    J = best.jac
    cov_t = np.linalg.pinv(J.T @ J)
    chi2 = float(2 * best.cost / dof) if dof > 0 else float("nan")
    if not weighted and dof > 0:
        cov_t = cov_t * chi2
    phi0, phimu, lss, lnA = best.x
    ss, A = float(np.exp(lss)), float(np.exp(lnA))
    jac_back = np.diag([1.0, 1.0, ss, A])
    cov = jac_back @ cov_t @ jac_back
    if not (phimu < phi0):
        phimu, phi0 = min(phimu, phi0 - 1e-9), phi0
    model = WyartCates(float(phi0), float(phimu), ss, A, alpha, stretch)
    e = np.sqrt(np.clip(np.diag(cov), 0, None))
    return WyartCatesFit(model, dict(zip(("phi_0", "phi_mu", "sigma_star", "A"), map(float, e))), cov, chi2, n)


# ----------------------------------------------------------------------------- Boyer et al.
@dataclass(frozen=True)
class BoyerGuazzelliPouliquen:
    """μ(I_v) rheology of Boyer, Guazzelli, Pouliquen, PRL 107, 188301 (2011).

    μ(I) = μ1 + (μ2 − μ1)/(1 + I0/I) + I + (5/2) φ_m I^(1/2) and φ(I) = φ_m/(1 + I^(1/2)),
    I = I_v = η_f γ̇/P the viscous number. Shear and normal viscosities relative to the fluid:
    η_s = μ/I, η_n = 1/I. Small-I limit: μ − μ1 ≈ (5/2) φ_m I^(1/2), i.e. Eq. 1 with μ_c = μ1 and
    K = ((5/2) φ_m)² (:meth:`eq1_limit`).
    """

    mu1: float = 0.32
    mu2: float = 0.7
    I0: float = 0.005
    phi_m: float = 0.585

    def viscous_number(self, phi) -> np.ndarray:
        """I_v(φ) = (φ_m/φ − 1)², for 0 < φ < φ_m (NaN otherwise)."""
        phi = np.asarray(phi, dtype=np.float64)
        with np.errstate(divide="ignore", invalid="ignore"):
            i = (self.phi_m / phi - 1) ** 2
        return np.where((phi > 0) & (phi < self.phi_m), i, np.nan)

    def mu(self, I) -> np.ndarray:
        """μ(I_v)."""
        I = np.asarray(I, dtype=np.float64)
        return self.mu1 + (self.mu2 - self.mu1) / (1 + self.I0 / I) + I + 2.5 * self.phi_m * np.sqrt(I)

    def phi(self, I) -> np.ndarray:
        """φ(I_v) = φ_m/(1 + √I_v)."""
        return self.phi_m / (1 + np.sqrt(np.asarray(I, dtype=np.float64)))

    def shear_viscosity(self, phi) -> np.ndarray:
        """η_s(φ) = μ(I_v(φ))/I_v(φ) (relative to the fluid)."""
        I = self.viscous_number(phi)
        return self.mu(I) / I

    def normal_viscosity(self, phi) -> np.ndarray:
        """η_n(φ) = P/(η_f γ̇) = 1/I_v(φ)."""
        return 1.0 / self.viscous_number(phi)

    def eq1_limit(self) -> tuple[float, float]:
        """(μ_c, K) of Eq. 1 reached as I_v → 0: (μ1, (2.5 φ_m)²)."""
        return self.mu1, (2.5 * self.phi_m) ** 2


# ----------------------------------------------------------------------------- steady state
@dataclass(frozen=True)
class SteadyState:
    """Steady-state averages of one stress-controlled run (see :func:`steady_state`).

    ``eta`` (η0) and ``eta_err``, ``mu`` (σ_xy/P) and ``mu_err``, ``shear_rate`` (γ̇0),
    ``pressure`` (σ0), ``strain_window`` (start, end), ``n_blocks``, ``jammed`` (no flowing steady
    state: the mean γ̇ ≤ 0 over the window, or the run said so) and ``reason`` (why, or "").
    """

    eta: float
    eta_err: float
    mu: float
    mu_err: float
    shear_rate: float
    pressure: float
    strain_window: tuple
    n_blocks: int
    jammed: bool
    reason: str = ""


def steady_state(columns: dict, sigma: float, *, transient: float, n_blocks: int = 5,
                 jammed: bool | None = None) -> SteadyState:
    """Steady-state η and μ of a stress-controlled run from its time series.

    ``columns``: ``strain`` (1), ``sigma_xy`` (or ``shear_stress``) and ``particle_pressure`` (σ0, positive in
    compression), and ``time`` (6πη0a²/F0) or ``shear_rate`` (γ̇0); ``sigma`` the imposed σ_xy (σ0).
    Rows with strain ≥ ``transient`` form the window. η = σ·Δt/Δγ over the window (= σ/⟨γ̇⟩ in
    time, exact for any sampling) when ``time`` is present, else σ/⟨γ̇⟩ of the rows;
    μ = ⟨σ_xy⟩/⟨P⟩. Errors: standard error over ``n_blocks`` consecutive blocks of the window
    (NaN with fewer than 2 blocks). ``jammed`` forces the flag (e.g. from the simulator);
    otherwise a window with Δγ ≤ 0 or mean γ̇ ≤ 0 is jammed (η = ∞, γ̇ = 0).
    Raises ``ValueError`` if the run never reached ``transient``.
    """
    strain = np.asarray(columns["strain"], dtype=float)
    key = "sigma_xy" if "sigma_xy" in columns else "shear_stress"
    if key not in columns or "particle_pressure" not in columns:
        raise ValueError("steady_state needs columns strain, sigma_xy (or shear_stress), particle_pressure "
                         "and time or shear_rate")
    sxy = np.asarray(columns[key], dtype=float)
    p = np.asarray(columns["particle_pressure"], dtype=float)
    t = np.asarray(columns["time"], dtype=float) if "time" in columns else None
    gd = np.asarray(columns["shear_rate"], dtype=float) if "shear_rate" in columns else None
    if t is None and gd is None:
        raise ValueError("steady_state needs a time or a shear_rate column")
    w = strain >= transient
    if w.sum() < 2:
        raise ValueError(f"the run never passed the transient strain {transient} (max strain {strain.max() if strain.size else 'n/a'})")
    idx = np.flatnonzero(w)
    window = (float(strain[idx[0]]), float(strain[idx[-1]]))

    def block_stats(sel):
        if t is not None:
            dg = strain[sel[-1]] - strain[sel[0]]
            dt = t[sel[-1]] - t[sel[0]]
            g = dg / dt if dt > 0 else float("nan")
        else:
            g = float(np.mean(gd[sel]))
        return g, float(np.mean(sxy[sel])), float(np.mean(p[sel]))

    g_all, s_all, p_all = block_stats(idx)
    is_jammed = bool(jammed) if jammed is not None else not (np.isfinite(g_all) and g_all > 0)
    mu = s_all / p_all if p_all != 0 else float("nan")
    nb = int(min(n_blocks, idx.size // 2))
    blocks = [b for b in np.array_split(idx, nb) if b.size >= 2] if nb >= 2 else []
    if len(blocks) >= 2:
        st = np.array([block_stats(b) for b in blocks])
        with np.errstate(divide="ignore", invalid="ignore"):
            eta_b = sigma / st[:, 0]
            mu_b = st[:, 1] / st[:, 2]
        eta_err = float(np.std(eta_b, ddof=1) / np.sqrt(len(blocks)))
        mu_err = float(np.std(mu_b, ddof=1) / np.sqrt(len(blocks)))
    else:
        eta_err = mu_err = float("nan")
    if is_jammed:
        return SteadyState(float("inf"), float("nan"), mu, mu_err, 0.0, p_all, window, len(blocks), True,
                           "reported jammed by the run" if jammed else "mean shear rate ≤ 0 over the window")
    return SteadyState(float(sigma / g_all), eta_err, mu, mu_err, float(g_all), p_all, window, len(blocks), False)
