"""The Wyart–Cates model: f(σ), φ_J(σ), η(φ, σ), the closed-form DST line
φ_DST(σ) = φ_J²/(φ_J + α σ|dφ_J/dσ|), its minimum, shear jamming σ_SJ(φ) = σ* ln[(φ0 − φμ)/(φ − φμ)],
and its fit to simulated flow curves (φ0, φμ, σ*, A with errors).

Units: stresses σ in σ0 = F0/(6πa²); viscosities η relative to the solvent η0; shear rates
γ̇ = σ/η in γ̇0 = F0/(6πη0a²); μ = σ_xy/P dimensionless; φ area fractions (docs/rheology.md).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import optimize

from ..errors import ParameterError
from .fitquality import scale_covariance, why_not_drawn
from .flow import PhaseDiagram
from .validate import _array


@dataclass(frozen=True)
class WyartCates:
    """Wyart–Cates model (PRL 112, 098302 (2014)), spec §6.

    f(σ) = 1 − exp(−(σ/σ*)^β) (β = ``stretch``, 1: the plain exponential), the jamming fraction
    φ_J(σ) = f φ_μ + (1 − f) φ_0, and η_r = A (1 − φ/φ_J)^(−α) (α = ``alpha``, 2 by default),
    σ and σ* in σ0, η in η0. ``phi_0`` φ_0 is the frictionless (φ_J^0), ``phi_mu`` φ_μ the
    frictional (φ_J^μ) jamming fraction, 0 < φ_μ < φ_0 < 1; ``sigma_star`` σ* (σ0, > 0) the
    onset stress of friction; ``A`` the prefactor of η_r.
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
                raise ParameterError(f"{name} must be finite, got {v}")
        if not (0 < self.phi_mu < self.phi_0 < 1):
            raise ParameterError(f"need 0 < phi_mu < phi_0 < 1, got phi_mu={self.phi_mu}, phi_0={self.phi_0}")
        if self.sigma_star <= 0 or self.A <= 0 or self.alpha <= 0 or self.stretch <= 0:
            raise ParameterError("sigma_star, A, alpha and stretch must be > 0")

    def fraction(self, sigma) -> np.ndarray:
        """f(σ), the fraction of frictional contacts, at stresses ``sigma`` (σ0; array-like)."""
        z = (np.asarray(sigma, dtype=np.float64) / self.sigma_star) ** self.stretch
        return -np.expm1(-z)

    def dfraction(self, sigma) -> np.ndarray:
        """df/dσ (1/σ0) at stresses ``sigma`` (σ0)."""
        s = np.asarray(sigma, dtype=np.float64)
        b = self.stretch
        z = (s / self.sigma_star) ** b
        return b / self.sigma_star * (s / self.sigma_star) ** (b - 1) * np.exp(-z)

    def phi_j(self, sigma) -> np.ndarray:
        """φ_J(σ) = f φ_μ + (1 − f) φ_0 at stresses ``sigma`` (σ0)."""
        f = self.fraction(sigma)
        return f * self.phi_mu + (1 - f) * self.phi_0

    def dphi_j(self, sigma) -> np.ndarray:
        """dφ_J/dσ = −(φ_0 − φ_μ) f'(σ) (< 0), 1/σ0, at stresses ``sigma`` (σ0)."""
        return -(self.phi_0 - self.phi_mu) * self.dfraction(sigma)

    def viscosity(self, phi, sigma) -> np.ndarray:
        """η_r(φ, σ) = A (1 − φ/φ_J)^(−α) (η0) at area fractions ``phi`` and stresses ``sigma``
        (σ0; broadcast together); ∞ where φ ≥ φ_J (shear jammed)."""
        pj = self.phi_j(sigma)
        phi = np.asarray(phi, dtype=np.float64)
        with np.errstate(divide="ignore", invalid="ignore"):
            eta = self.A * (1 - phi / pj) ** (-self.alpha)
        return np.where(phi < pj, eta, np.inf)

    def log_slope(self, phi, sigma) -> np.ndarray:
        """Closed form d ln η/d ln σ = α φ σ |φ_J'| / (φ_J (φ_J − φ)) (flowing states) at area
        fractions ``phi`` and stresses ``sigma`` (σ0)."""
        pj = self.phi_j(sigma)
        s = np.asarray(sigma, dtype=np.float64)
        return self.alpha * phi * s * np.abs(self.dphi_j(s)) / (pj * (pj - phi))

    def dst_phi(self, sigma) -> np.ndarray:
        """Closed-form DST line: φ_DST(σ) = φ_J² / (φ_J + α σ |dφ_J/dσ|) (slope = 1 there), at
        stresses ``sigma`` (σ0)."""
        pj = self.phi_j(sigma)
        s = np.asarray(sigma, dtype=np.float64)
        return pj**2 / (pj + self.alpha * s * np.abs(self.dphi_j(s)))

    def dst_minimum(self) -> tuple[float, float]:
        """(φ_DST, σ at the minimum) of the DST line: the lowest φ showing DST."""
        ls = np.log(self.sigma_star)
        g = lambda x: float(self.dst_phi(np.exp(x)))  # noqa: E731
        xs = np.linspace(ls - 6, ls + 6, 241)
        k = int(np.argmin([g(x) for x in xs]))
        r = (
            optimize.minimize_scalar(g, bracket=(xs[max(k - 1, 0)], xs[k], xs[min(k + 1, xs.size - 1)]), tol=1e-12)
            if 0 < k < xs.size - 1
            else None
        )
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
        """σ_SJ(φ) (σ0) = σ* [ln((φ_0 − φ_μ)/(φ − φ_μ))]^(1/β) at area fractions ``phi``, for
        φ_μ < φ < φ_0; NaN otherwise.

        Above σ_SJ, φ ≥ φ_J(σ): no flowing state. (β = 1: the spec's closed form.)
        """
        phi = np.asarray(phi, dtype=np.float64)
        with np.errstate(divide="ignore", invalid="ignore"):
            z = np.log((self.phi_0 - self.phi_mu) / (phi - self.phi_mu))
            out = self.sigma_star * z ** (1.0 / self.stretch)
        return np.where((phi > self.phi_mu) & (phi < self.phi_0), out, np.nan)

    def phase_diagram(self, phi) -> PhaseDiagram:
        """The Wyart–Cates diagram (a :class:`PhaseDiagram`, stresses in σ0) on the area
        fractions ``phi`` (closed forms)."""
        phi = _array(phi, "phi")
        on = np.empty(phi.size)
        end = np.empty(phi.size)
        for k, p in enumerate(phi):
            on[k], end[k] = self.dst_sigma(p)
        sj = self.shear_jamming_sigma(phi)
        pmin, smin = self.dst_minimum()
        smax = np.full(phi.size, np.nan)
        return PhaseDiagram(
            "wyart-cates",
            phi,
            on,
            end,
            smax,
            sj,
            np.column_stack([sj, sj]),
            pmin,
            self.phi_mu,
            self.phi_0,
            {"sigma_at_phi_dst": smin},
        )


@dataclass(frozen=True)
class WyartCatesFit:
    """Result of :func:`fit_wyart_cates`: ``model`` (best fit), ``errors`` (1σ of phi_0, phi_mu,
    sigma_star, A), ``covariance`` (4×4, that order), ``chi2_red`` (of ln η), ``n_used``,
    ``at_bounds`` (the parameters the optimum left on a bound of the search box: φ_0 just above
    the densest flowing φ, φ_μ at 0.3 or 0.999, σ* five e-folds outside the stresses, A at e^±20).
    :attr:`identified` is False when the data do not determine the four parameters: fewer than
    five points (no degree of freedom), a parameter on its bound, or a non-finite error.
    ``errors_scaled``: whether the errors were multiplied by √χ²_red (a weighted fit that
    scatters more than its error bars, χ²_red > 1); ``branch``: which points were fitted, in
    words ("" when all the flowing points given); ``weighted``: whether the fit was weighted by
    the viscosity errors (``eta_err`` given)."""

    model: WyartCates
    errors: dict
    covariance: np.ndarray
    chi2_red: float
    n_used: int
    at_bounds: tuple = ()
    errors_scaled: bool = False
    branch: str = ""
    weighted: bool = True

    @property
    def drawn(self) -> bool:
        """Identified and χ²_red ≤ :data:`~forcespace.rheology.fitquality.CHI2_RED_MAX`
        (:mod:`forcespace.rheology.fitquality`): only then drawn and used for φ_J."""
        return not self.why_not_drawn()

    def why_not_drawn(self) -> str:
        """One line: why the fit is not drawn ('' when it is)."""
        errs = list(self.errors.values())
        return why_not_drawn(self.chi2_red, self.n_used - 4, errs, self.at_bounds, self.weighted)

    @property
    def identified(self) -> bool:
        """Whether the data determine (φ_0, φ_μ, σ*, A): ≥ 1 degree of freedom, no parameter on
        its bound, every error finite."""
        return bool(self.n_used > 4 and not self.at_bounds and all(np.isfinite(v) for v in self.errors.values()))

    def why_not_identified(self) -> str:
        """One line saying why :attr:`identified` is False ('' when it is True)."""
        why = []
        if self.n_used <= 4:
            why.append(f"{self.n_used} points for 4 parameters")
        if self.at_bounds:
            why.append("on the bound of the search: " + ", ".join(self.at_bounds))
        if not all(np.isfinite(v) for v in self.errors.values()):
            why.append("non-finite errors")
        return "; ".join(why)


def fit_wyart_cates(
    phi, sigma, eta, eta_err=None, *, alpha: float = 2.0, stretch: float = 1.0, p0: dict | None = None
) -> WyartCatesFit:
    """Fit the Wyart–Cates model (φ_0, φ_μ, σ*, A) to flow curves, in ln η.

    ``phi``, ``sigma`` (σ0), ``eta`` (η0) are equal-length arrays of state points; non-finite η
    (jammed) are left out. ``eta_err`` (1σ of η) weights the residuals (ln η errors
    ``eta_err/eta``); without it the covariance is scaled by the residual variance. ``alpha`` and
    ``stretch`` are held fixed. A flowing point needs φ < φ_J(σ) ≤ φ_0: the fit keeps φ_0 above
    every flowing φ (bound) and penalises φ ≥ φ_J smoothly (a steep barrier in the residual).
    ``p0`` optional starting values (keys phi_0, phi_mu, sigma_star, A).
    Errors: square roots of the diagonal of (JᵀJ)⁻¹ (× χ²_red when unweighted, and when weighted
    with χ²_red > 1: :mod:`forcespace.rheology.fitquality`), with σ* fitted
    in ln σ* and A in ln A and propagated back (δσ* = σ* δ ln σ*).
    """
    phi = _array(phi, "phi")
    sigma = _array(sigma, "sigma", positive=True)
    eta = _array(eta, "eta", allow_nonfinite=True)
    if not (phi.shape == sigma.shape == eta.shape):
        raise ParameterError("phi, sigma and eta must have the same shape")
    ok = np.isfinite(eta) & (eta > 0)
    weighted = eta_err is not None
    if weighted:
        err = _array(eta_err, "eta_err", allow_nonfinite=True)
        if err.shape != eta.shape:
            raise ParameterError("eta_err must have the shape of eta")
        ok &= np.isfinite(err) & (err > 0)
        sig_ln = err[ok] / eta[ok]
    phi, sigma, eta = phi[ok], sigma[ok], eta[ok]
    if phi.size < 5:
        raise ParameterError(f"fit_wyart_cates needs at least 5 flowing points, got {phi.size}")
    if not weighted:
        sig_ln = np.ones_like(eta)
    y = np.log(eta)
    pmax = float(phi.max())

    def model_ln(p):
        phi0, phimu, lss, lnA = p
        f = -np.expm1(-((sigma / np.exp(lss)) ** stretch))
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
        starts.append(
            [
                p0.get("phi_0", pmax + 0.05),
                p0.get("phi_mu", pmax - 0.01),
                np.log(p0.get("sigma_star", np.sqrt(sigma.min() * sigma.max()))),
                np.log(p0.get("A", 1.0)),
            ]
        )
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
        cov_t, scaled = cov_t * chi2, False
    else:  # a weighted fit that scatters more than its error bars: errors × √χ²_red
        cov_t, scaled = scale_covariance(cov_t, chi2, weighted)
    names = ("phi_0", "phi_mu", "sigma_star", "A")
    span = np.array(hi) - np.array(lo)
    at_bounds = tuple(
        f"{k} = {v:.4g}" if k in ("phi_0", "phi_mu") else k
        for k, v, a, b, w in zip(names, best.x, lo, hi, span)
        if min(v - a, b - v) <= 1e-6 * w
    )
    phi0, phimu, lss, lnA = best.x
    ss, A = float(np.exp(lss)), float(np.exp(lnA))
    jac_back = np.diag([1.0, 1.0, ss, A])
    cov = jac_back @ cov_t @ jac_back
    if not (phimu < phi0):
        phimu, phi0 = min(phimu, phi0 - 1e-9), phi0
    model = WyartCates(float(phi0), float(phimu), ss, A, alpha, stretch)
    e = np.sqrt(np.clip(np.diag(cov), 0, None))
    return WyartCatesFit(model, dict(zip(names, map(float, e))), cov, chi2, n, at_bounds, scaled, "", bool(weighted))
