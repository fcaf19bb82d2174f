"""Flow curves and the DST locus: log slopes d ln η/d ln σ, the DST crossings (where the slope
is 1, i.e. dγ̇/dσ = 0), the shear-jamming stress and the phase diagram from flow curves.

Units: stresses σ in σ0 = F0/(6πa²); viscosities η relative to the solvent η0; shear rates
γ̇ = σ/η in γ̇0 = F0/(6πη0a²); μ = σ_xy/P dimensionless; φ area fractions (docs/rheology.md).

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

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from scipy import interpolate, optimize

from ..errors import ParameterError
from .validate import _array, _check_method


def shear_rate(sigma, eta) -> np.ndarray:
    """γ̇ = σ/η of the stresses ``sigma`` (σ0) and viscosities ``eta`` (η0; array-likes that
    broadcast) → γ̇ in γ̇0 = σ0/η0 = F0/(6πη0a²). A jammed state (η = ∞) has γ̇ = 0."""
    sigma = np.asarray(sigma, dtype=np.float64)
    eta = np.asarray(eta, dtype=np.float64)
    with np.errstate(divide="ignore"):
        return np.where(np.isinf(eta), 0.0, sigma / eta)


def _sorted_curve(sigma, eta) -> tuple[np.ndarray, np.ndarray]:
    sigma = _array(sigma, "sigma", positive=True)
    eta = _array(eta, "eta", positive=True)
    if sigma.shape != eta.shape or sigma.ndim != 1:
        raise ParameterError(f"sigma and eta must be 1D of equal length, got {sigma.shape}, {eta.shape}")
    o = np.argsort(sigma)
    sigma, eta = sigma[o], eta[o]
    if np.any(np.diff(sigma) <= 0):
        raise ParameterError("sigma values must be distinct")
    return np.log(sigma), np.log(eta)


def _slope_function(x: np.ndarray, y: np.ndarray, method: str) -> Callable[[np.ndarray], np.ndarray]:
    """s(x) = dy/dx of the interpolant of (x, y) = (ln σ, ln η); see the module docstring."""
    _check_method(method)
    if x.size < 2:
        raise ParameterError("a flow curve needs at least 2 stresses")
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
    docstring (``method``: ``"spline"``, ``"pchip"`` or ``"linear"``); ``n_fine`` samples per
    data interval bracket the roots, Brent refines them.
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
        raise ParameterError("jammed must have the shape of sigma")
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
    (frictional and frictionless jamming fractions, NaN when the source does not give them);
    ``meta``: free-form further entries of the source (e.g. ``phi_j_from``, where the study's
    φ_J came from; ``sigma_at_phi_dst``, σ0, of the Wyart–Cates diagram), stored with it in
    the results file.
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


def phase_diagram_from_curves(
    phi,
    sigma,
    eta,
    jammed=None,
    *,
    method: str = "spline",
    source: str = "simulation",
    phi_j_mu: float = float("nan"),
    phi_j_0: float = float("nan"),
) -> PhaseDiagram:
    """Phase diagram from flow curves on a (φ, σ) set of points.

    ``phi``, ``sigma`` (σ0), ``eta`` (η0) are equal-length 1D arrays, one entry per state point;
    ``jammed`` (bool, default: ``eta`` non-finite) marks points without a flowing state. For each
    distinct φ the flowing points form the flow curve whose DST crossings
    (:func:`dst_crossings`) and shear-jamming stress (:func:`shear_jamming_stress`) are found.
    A φ whose curve diverges (a jammed point above flowing ones) has DST into shear jamming; its
    ``max_slope`` is ``inf`` when fewer than 2 flowing points are left. ``phi_j_mu``/``phi_j_0``
    are passed through (e.g. from :func:`fit_wyart_cates`). ``method``: the interpolation of
    :func:`dst_crossings` (``"spline"``, ``"pchip"`` or ``"linear"``); ``source``: the name of
    the diagram's origin (``"simulation"``, ``"theory"``, ...), stored as its ``source``.
    """
    phi = _array(phi, "phi")
    sigma = _array(sigma, "sigma", positive=True)
    eta = _array(eta, "eta", allow_nonfinite=True)
    if not (phi.shape == sigma.shape == eta.shape):
        raise ParameterError("phi, sigma and eta must have the same shape")
    jam = ~(np.isfinite(eta) & (eta > 0)) if jammed is None else np.asarray(jammed, dtype=bool)
    if jam.shape != phi.shape:
        raise ParameterError("jammed must have the shape of phi")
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
    return PhaseDiagram(
        source,
        phis,
        on,
        end,
        smax,
        sj,
        br,
        _phi_dst_from_slopes(phis, smax),
        float(phi_j_mu),
        float(phi_j_0),
        {"method": method},
    )
