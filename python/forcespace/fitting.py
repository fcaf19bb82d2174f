"""Fits of the radial g2 at small h and the clustering measures H, ξ, I (supplement Eqs. 18–21,
Figs. 7–10).

* Eq. 18, the peak of the vertex pair correlation at small h (:func:`g2_peak`, fitted by
  :func:`fit_g2_peak` → :class:`G2PeakFit`, or from a radial g2 by :func:`fit_g2`):
  ``g2(h) = 1 + C (exp(1/(a + b h²)) − 1)``, h = |h| in the heights' unit (below).
* Eq. 19: peak height ``H = g2(0) − 1 = C (e^{1/a} − 1)``.
* Eq. 20 (implemented as written): ``ξ = √(1 − a L) / √(b L)``, ``L = ln((e^{1/a} + 1)/2)``;
  at ``h = ξ`` the excess ``g2 − 1`` is half its value at 0 (ξ is the half width at half maximum
  of the excess, which the supplement calls the full width at half maximum).
* Eq. 21: clustering intensity ``I = ∫₀^ξ g2(h) dh`` (height units).

Bin bias (issue 31, item 2). A radial histogram's bin holds the **ring average** of g2,
``⟨g2⟩_ring = ∫ g2 d²h / ring area``, not g2 at the bin centre; near h = 0, where bins of
0.05 are as wide as ξ, fitting the centre value biases H, ξ, I (H 196 → 268 at (0.78, 10σ0)
going from 0.05 to 0.01 bins). :func:`fit_g2` therefore fits by default the ring average of
Eq. 18 over each bin (``model="ring"``, :func:`g2_peak_ring_mean`: exact, a Gauss–Legendre rule in
``u = h²``, in which the ring area is uniform), on the bins wholly below ``h_max``, so the result
does not depend on the bin width beyond its statistics; ``model="centre"`` is the old reading.

Units: h, ξ and I in the heights' unit (⟨|f|⟩, or the supplement's σ_xy·L_2000/15, see
:mod:`forcespace.tiling`); H, C, a dimensionless; b in height units⁻².

Fit parameters come with their covariance (weighted least squares, ``absolute_sigma``), and H, ξ,
I with errors propagated linearly through their gradients (central differences).
Check values (Fig. 7): C = 5.17576, a = 0.438877, b = 43.8752 → H = 45.352, ξ = 0.05950,
I = 2.1969.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.integrate import quad
from scipy.optimize import curve_fit

from .deprecation import alias, moved
from .errors import ParameterError

__all__ = [
    "g2_peak",
    "g2_peak_ring_mean",
    "FIT_MODELS",
    "peak_height",
    "clustering_length",
    "clustering_intensity",
    "G2PeakFit",
    "fit_g2_peak",
    "fit_g2",
]


def g2_peak(h, c, a, b):
    """The peak of the vertex pair correlation at small h (supplement Eq. 18, formerly
    ``eq18``): ``1 + C (exp(1/(a + b h²)) − 1)`` at ``h`` = |h| (array-like, height units: ⟨|f|⟩
    or the supplement's unit), with ``c`` = C [1], ``a`` [1] (> 0) and ``b`` [height units⁻²]
    (> 0). Returns g2 (dimensionless), the shape of ``h``."""
    h = np.asarray(h, dtype=float)
    return 1.0 + c * np.expm1(1.0 / (a + b * h * h))


#: Models of :func:`fit_g2`: "ring" (the ring average of Eq. 18 over each bin, default: no bin
#: bias) and "centre" (Eq. 18 at the bin centres, biased where the bins are not ≪ ξ).
FIT_MODELS = ("ring", "centre")

# Gauss–Legendre nodes and weights on [0, 1] for the ring averages (in u = h²).
_GL_X, _GL_W = np.polynomial.legendre.leggauss(16)
_GL_X, _GL_W = 0.5 * (_GL_X + 1.0), 0.5 * _GL_W


def _ring_mean(model, edges, c, a, b):
    """Area-weighted mean of ``model(h, c, a, b)`` over each ring [edges[k], edges[k+1]): the
    plain mean over u = h² (d²h = π du), by 16-point Gauss–Legendre in u."""
    e = np.asarray(edges, dtype=float)
    u0, u1 = e[:-1] ** 2, e[1:] ** 2
    u = u0[:, None] + (u1 - u0)[:, None] * _GL_X[None, :]
    return np.sum(model(np.sqrt(u), c, a, b) * _GL_W[None, :], axis=1)


def g2_peak_ring_mean(edges, c, a, b):
    """The ring average of the g2 peak (:func:`g2_peak`, Eq. 18; formerly ``eq18_ring_mean``) over each bin ``[edges[k], edges[k+1])`` of a radial
    histogram: ``∫ g2 d²h / (π (r1² − r0²))`` — what a histogram bin estimates.

    Parameters
    ----------
    edges : array (n + 1,)
        Increasing ring edges |h| ≥ 0, height units.
    c, a, b : float
        Eq. 18's C [1], a [1] (> 0) and b [height units⁻²] (> 0).

    Returns
    -------
    array (n,)
        The ring means [1]; equal to :func:`g2_peak` at the centres only for bins ≪ ξ.
    """
    e = np.asarray(edges, dtype=float)
    if e.ndim != 1 or e.size < 2 or np.any(np.diff(e) <= 0) or e[0] < 0:
        raise ParameterError("edges must be an increasing 1-d array of ring radii >= 0 (at least 2)")
    return _ring_mean(g2_peak, e, c, a, b)


#: Largest |g2| the fit's model returns as a number (:func:`_g2_peak_trial`).
_TRIAL_CAP = 1e100


def _g2_peak_trial(h, c, a, b):
    """Eq. 18 as the optimizer's model: where a trial step makes it astronomically large (a
    towards 0: ``e^{1/a}`` leaves the float range past a = 1/709, and long before that its
    square in the optimizer's cost, ``0.5 f·f``, overflows: scipy's "overflow encountered in
    dot"), it is ``inf``. The optimizer (least squares, ``trf``) takes a non-finite model as a
    step too long and shortens it, which is what an overflowing cost made it do, with a
    warning; no fit ends there (the data are g2 of order 1–100)."""
    h = np.asarray(h, dtype=float)
    with np.errstate(over="ignore"):  # e^{1/a} beyond the float range is inf: refused below
        g = 1.0 + c * np.expm1(1.0 / (a + b * h * h))
    return np.where(np.abs(g) <= _TRIAL_CAP, g, np.inf)


def _check_ab(a, b=None):
    if not (np.isfinite(a) and a > 0):
        raise ParameterError(f"a must be finite and > 0, got {a}")
    if b is not None and not (np.isfinite(b) and b > 0):
        raise ParameterError(f"b must be finite and > 0, got {b}")


def peak_height(c, a) -> float:
    """Eq. 19: ``H = C (e^{1/a} − 1)`` (dimensionless) from Eq. 18's ``c`` = C [1] and ``a`` [1]
    (> 0)."""
    _check_ab(a)
    return float(c * np.expm1(1.0 / a))


def clustering_length(a, b) -> float:
    """Eq. 20 as written: ``ξ = √(1 − a L)/√(b L)``, ``L = ln((e^{1/a} + 1)/2)`` (height units).
    Uses ``L = 1/a + ln((1 + e^{−1/a})/2)`` to stay finite for small a."""
    _check_ab(a, b)
    lg = 1.0 / a + np.log1p(np.exp(-1.0 / a)) - np.log(2.0)
    return float(np.sqrt(1.0 - a * lg) / np.sqrt(b * lg))


def clustering_intensity(c, a, b) -> float:
    """Eq. 21: ``I = ∫₀^ξ g2(h) dh`` with g2 of Eq. 18 and ξ of Eq. 20 (adaptive quadrature),
    from Eq. 18's ``c`` = C [1], ``a`` [1] (> 0) and ``b`` [height units⁻²] (> 0); I in height
    units (those of h: ⟨|f|⟩ or the supplement's unit)."""
    xi = clustering_length(a, b)
    val, _ = quad(lambda h: float(g2_peak(h, c, a, b)), 0.0, xi, epsabs=0.0, epsrel=1e-12, limit=200)
    return float(val)


def _gradient(fun, p, rel=1e-6):
    g = np.empty(len(p))
    for k in range(len(p)):
        step = rel * max(abs(p[k]), 1e-12)
        up, dn = p.copy(), p.copy()
        up[k] += step
        dn[k] -= step
        g[k] = (fun(up) - fun(dn)) / (2 * step)
    return g


@dataclass(frozen=True)
class G2PeakFit:
    """Result of :func:`fit_g2_peak` and :func:`fit_g2` (formerly ``Eq18Fit``): the parameters
    (C, a, b) of the g2 peak (Eq. 18), their covariance, χ² and the derived clustering measures
    H, ξ, I with linearly propagated errors.

    ``params``: (3,) the fitted (C [1], a [1], b [height units⁻²]); ``cov``: (3, 3) their
    covariance (absolute with errors given; unweighted fits: scaled by χ²/dof); ``chi2``:
    Σ ((g2 − model)/err)² over the fitted points (unweighted: Σ (g2 − model)²); ``dof``:
    ``n_points − 3``; ``n_points``: the number of points fitted. Height units: those of the
    fitted h (⟨|f|⟩ or the supplement's unit)."""

    params: np.ndarray
    cov: np.ndarray
    chi2: float
    dof: int
    n_points: int

    @property
    def errors(self) -> np.ndarray:
        """(3,) 1σ errors of (C, a, b): √diag(cov)."""
        return np.sqrt(np.diag(self.cov))

    @property
    def c(self) -> float:
        """Eq. 18's C (dimensionless)."""
        return float(self.params[0])

    @property
    def a(self) -> float:
        """Eq. 18's a (dimensionless, > 0)."""
        return float(self.params[1])

    @property
    def b(self) -> float:
        """Eq. 18's b (height units⁻², > 0)."""
        return float(self.params[2])

    def _prop(self, fun):
        val = fun(self.params)
        g = _gradient(fun, self.params.astype(float))
        return float(val), float(np.sqrt(max(g @ self.cov @ g, 0.0)))

    @property
    def H(self) -> tuple[float, float]:
        """(H, error), Eq. 19."""
        return self._prop(lambda p: peak_height(p[0], p[1]))

    @property
    def xi(self) -> tuple[float, float]:
        """(ξ, error), Eq. 20."""
        return self._prop(lambda p: clustering_length(p[1], p[2]))

    @property
    def I(self) -> tuple[float, float]:  # noqa: E743 (the paper's name)
        """(I, error), Eq. 21."""
        return self._prop(lambda p: clustering_intensity(p[0], p[1], p[2]))

    def summary(self) -> dict:
        """A flat dict of the fit: ``C``, ``a``, ``b``, ``H``, ``xi``, ``I``, each with its 1σ
        error (``<name>_err``), and ``chi2``, ``dof``, ``n_points`` (units as in the class)."""
        e = self.errors
        (h, dh), (x, dx), (i, di) = self.H, self.xi, self.I
        return {
            "C": self.c,
            "C_err": e[0],
            "a": self.a,
            "a_err": e[1],
            "b": self.b,
            "b_err": e[2],
            "H": h,
            "H_err": dh,
            "xi": x,
            "xi_err": dx,
            "I": i,
            "I_err": di,
            "chi2": self.chi2,
            "dof": self.dof,
            "n_points": self.n_points,
        }


def fit_g2_peak(h, g2, err=None, h_max=None, p0=None, edges=None) -> G2PeakFit:
    """Weighted least-squares fit of the g2 peak (:func:`g2_peak`, Eq. 18; formerly
    ``fit_eq18``) to radial g2 values.

    ``h``: bin centres (height units); ``g2``; ``err``: standard errors (None: unweighted, the
    covariance then scaled by χ²/dof); ``h_max``: use only ``h < h_max`` (the supplement fits
    small h); ``p0``: starting (C, a, b), by default estimated from the data. ``edges``: None
    (Eq. 18 at ``h``) or the ring edges (n + 1, height units) of the n bins whose centres are
    ``h``: the model is then the ring average over each bin (:func:`g2_peak_ring_mean`), which is
    what a histogram estimates (no bin bias).
    Bounds: a > 0, b > 0. Raises ``ValueError`` on bad input or when the fit fails."""
    h = np.asarray(h, dtype=float).ravel()
    ring = None
    if edges is not None:
        ring = np.asarray(edges, dtype=float).ravel()
        if ring.shape != (h.size + 1,) or np.any(np.diff(ring) <= 0) or ring[0] < 0:
            raise ParameterError(
                f"edges must hold the {h.size + 1} increasing ring edges (>= 0) of the {h.size} bins of h, "
                f"got shape {ring.shape}"
            )
    y = np.asarray(g2, dtype=float).ravel()
    if h.shape != y.shape:
        raise ParameterError(f"h and g2 must have the same length, got {h.shape} and {y.shape}")
    sel = np.isfinite(h) & np.isfinite(y)
    if err is not None:
        s = np.asarray(err, dtype=float).ravel()
        if s.shape != h.shape:
            raise ParameterError(f"err must have the length of h, got {s.shape}")
        sel &= np.isfinite(s) & (s > 0)
    if h_max is not None:
        if not (np.isfinite(h_max) and h_max > 0):
            raise ParameterError(f"h_max must be finite and > 0, got {h_max}")
        sel &= h < h_max
    if np.any(h[sel] < 0):
        raise ParameterError("h must be >= 0 (radial distances)")
    if sel.sum() < 4:
        raise ParameterError(f"need at least 4 usable points to fit Eq. 18 (3 parameters), got {int(sel.sum())}")
    lo_hi = None if ring is None else np.stack([ring[:-1][sel], ring[1:][sel]], axis=1)
    h, y = h[sel], y[sel]
    s = None if err is None else np.asarray(err, dtype=float).ravel()[sel]
    model = _g2_peak_trial
    if lo_hi is not None:

        def model(_h, c, a, b):  # the ring average of each selected bin (the x values are unused)
            u0, u1 = lo_hi[:, 0:1] ** 2, lo_hi[:, 1:2] ** 2
            u = u0 + (u1 - u0) * _GL_X[None, :]
            return np.sum(_g2_peak_trial(np.sqrt(u), c, a, b) * _GL_W[None, :], axis=1)

    if p0 is None:
        excess = max(float(y[np.argmin(h)] - 1.0), 1e-3)
        a0 = 0.5
        c0 = excess / np.expm1(1.0 / a0)
        half = h[y - 1.0 < 0.5 * excess]
        hw = float(half.min()) if half.size else float(h.max())
        b0 = max((1.0 / np.log1p(0.5 * np.expm1(1.0 / a0)) - a0) / max(hw, 1e-6) ** 2, 1e-6)
        p0 = (c0, a0, b0)
    try:
        popt, pcov = curve_fit(
            model,
            h,
            y,
            p0=p0,
            sigma=s,
            absolute_sigma=s is not None,
            bounds=([-np.inf, 1e-6, 1e-12], [np.inf, np.inf, np.inf]),
            maxfev=20000,
        )
    except (RuntimeError, ValueError) as e:
        raise ParameterError(f"the Eq. 18 fit failed: {e}") from None
    if not np.all(np.isfinite(pcov)):
        raise ParameterError(
            "the Eq. 18 fit is degenerate (infinite parameter covariance): use more points or a wider h range"
        )
    with np.errstate(over="ignore"):  # inf: refused here
        height = float(popt[0] * np.expm1(1.0 / popt[1]))
    if not np.isfinite(height):
        raise ParameterError(
            f"the Eq. 18 fit is degenerate: a = {popt[1]:.3g} (its lower bound is 1e-06), so the peak height "
            "H = C (e^{1/a} - 1) is beyond the float range: the points (from h = "
            f"{h.min():.3g}) do not fix g2 at h = 0; fit from smaller h (finer bins)"
        )
    r = y - model(h, *popt)
    chi2 = float(np.sum((r / s) ** 2)) if s is not None else float(np.sum(r**2))
    return G2PeakFit(np.asarray(popt), np.asarray(pcov), chi2, int(len(h) - 3), int(len(h)))


def fit_g2(radial, h_max=0.5, p0=None, model="ring") -> G2PeakFit:
    """Fit Eq. 18 to a radial :class:`forcespace.correlation.G2` (``radial_g2``), weighted by its
    errors.

    Parameters
    ----------
    radial : forcespace.correlation.G2
        A radial g2 (polar grid, one sector).
    h_max : float > 0
        Upper end of the fitted range, in the heights' unit (⟨|f|⟩ or the supplement's).
    p0 : None or (C, a, b)
        Starting parameters; default from the data.
    model : "ring" or "centre"
        ``"ring"`` (default, issue 31): the bins lying wholly below ``h_max``, each fitted by the
        ring average of Eq. 18 over it (:func:`g2_peak_ring_mean`) — no bin bias, so H, ξ, I do not
        move when the bins are halved (beyond their statistics); ``"centre"``: the bins with
        centres below ``h_max``, Eq. 18 at the centres (biased for bins not ≪ ξ).
    """
    if radial.grid != "polar" or radial.g2.shape[1] != 1:
        raise ParameterError("fit_g2 needs a radial g2 (forcespace.correlation.radial_g2)")
    if model not in FIT_MODELS:
        raise ParameterError(f"model must be one of {list(FIT_MODELS)}, got {model!r}")
    r = radial.centers[0]
    if model == "centre":
        return fit_g2_peak(r, radial.g2[:, 0], radial.err[:, 0], h_max=h_max, p0=p0)
    if not (np.isfinite(h_max) and h_max > 0):
        raise ParameterError(f"h_max must be finite and > 0, got {h_max}")
    e = np.asarray(radial.edges[0], dtype=float)
    k = int(np.sum(e[1:] <= h_max * (1 + 1e-9)))  # bins wholly below h_max
    return fit_g2_peak(r[:k], radial.g2[:k, 0], radial.err[:k, 0], p0=p0, edges=e[: k + 1])


# Deprecated (one release): the names that were only the equation number.
eq18 = alias(g2_peak, "eq18")
eq18_ring_mean = alias(g2_peak_ring_mean, "eq18_ring_mean")
fit_eq18 = alias(fit_g2_peak, "fit_eq18")

# The results-file record (fit/<name>) is forcespace.store.fit; the old names here (and the
# result class's old name, a rename within this module):
__getattr__ = moved(
    __name__,
    {"write_fit": "forcespace.store.fit", "read_fit": "forcespace.store.fit", "Eq18Fit": f"{__name__}:G2PeakFit"},
)
