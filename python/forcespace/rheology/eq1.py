"""Eq. 1 of the supplement, η = K μ (μ − μ_c)⁻², the viscosity as a function of the stress
anisotropy μ: :func:`viscosity_from_mu` and its fit to simulated (μ, η) points,
:func:`fit_viscosity_from_mu` → :class:`ViscosityFromMuFit` (μ_c = the lowest observed μ by
default, K fitted with its error; Fig. 1). Formerly ``eq1_viscosity``, ``fit_eq1`` and
``Eq1Fit``: those names still work for one release, with a ``DeprecationWarning``.

With errors on μ too (``mu_err``), the fit is an errors-in-variables fit by **orthogonal distance
regression** (the maximum-likelihood fit for Gaussian errors on both axes): each point's true μ
is a parameter of the fit, and χ² = Σ (ln η − ln η_model(μ_true))²/(δη/η)² + (μ − μ_true)²/δμ².
Near μ_c, ∂ln η/∂μ = 1/μ − 2/(μ − μ_c) ≈ −15 to −20, so δμ = 0.005 weighs as 7–10% in η, as
much as η's own errors: a fit in η alone then has χ²_red ≫ 1 and errors that are too small.
(The effective-variance shortcut, weights (δη/η)² + (∂ln η/∂μ)²δμ², was measured against it on
synthetic data: its μ_c pulls scatter 1.4× their quoted errors; the latent-μ fit's 1.05×.)

Units: stresses σ in σ0 = F0/(6πa²); viscosities η relative to the solvent η0; shear rates
γ̇ = σ/η in γ̇0 = F0/(6πη0a²); μ = σ_xy/P dimensionless; φ area fractions (docs/rheology.md).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import optimize

from ..deprecation import alias, moved
from ..errors import ParameterError
from .fitquality import scale_covariance, why_not_drawn
from .validate import _array


def viscosity_from_mu(mu, mu_c: float, K: float = 1.0) -> np.ndarray:
    """The viscosity from the stress anisotropy, supplement Eq. 1: η = K μ (μ − μ_c)⁻²
    (relative viscosity, units of η0) at the stress
    anisotropies ``mu`` μ = σ_xy/P (dimensionless, array-like), with the critical anisotropy
    ``mu_c`` μ_c (dimensionless) and the prefactor ``K`` (η0).

    Valid for μ → μ_c⁺. Where μ ≤ μ_c there is no flowing state (shear jammed): ``inf``.
    """
    mu = np.asarray(mu, dtype=np.float64)
    with np.errstate(divide="ignore", invalid="ignore"):
        eta = K * mu / (mu - mu_c) ** 2
    return np.where(mu > mu_c, eta, np.inf)


@dataclass(frozen=True)
class ViscosityFromMuFit:
    """Result of :func:`fit_viscosity_from_mu`: the fitted η = K μ (μ − μ_c)⁻² (Eq. 1).

    ``K`` and ``K_err`` (1σ, from the scatter of ln η about the model, or the given errors —
    then × √χ²_red when χ²_red > 1, ``errors_scaled``), ``mu_c`` (and ``mu_c_err``, 0 unless μ_c
    was fitted), ``n_used`` points entering the fit (points at μ ≤ μ_c are excluded: Eq. 1 has no
    flowing state there), ``chi2_red`` the reduced χ² of ln η (≈ 1 when ``eta_err`` is right),
    ``dof`` its degrees of freedom, ``weighted`` whether η errors weighted it, ``mu_c_mode``
    "lowest", "given" or "fit", ``branch`` which points were offered (e.g. "Z ≥ 1", set by the
    caller), ``errors_in_mu`` whether μ's errors entered (orthogonal distance regression).
    :attr:`drawn` follows
    :mod:`forcespace.rheology.fitquality`.
    """

    K: float
    K_err: float
    mu_c: float
    mu_c_err: float
    n_used: int
    chi2_red: float
    mu_c_mode: str
    dof: int = 0
    errors_scaled: bool = False
    branch: str = ""
    weighted: bool = True
    errors_in_mu: bool = False

    @property
    def drawn(self) -> bool:
        """Whether the fit is drawn (:func:`forcespace.rheology.fitquality.why_not_drawn`)."""
        return not self.why_not_drawn()

    def why_not_drawn(self) -> str:
        """One line: why the fit is not drawn ('' when it is)."""
        errs = [self.K_err] + ([self.mu_c_err] if self.mu_c_mode == "fit" else [])
        return why_not_drawn(self.chi2_red, self.dof, errs, weighted=self.weighted)

    def viscosity(self, mu) -> np.ndarray:
        """η(μ) (η0) of the fitted Eq. 1 at the stress anisotropies ``mu`` (dimensionless)."""
        return viscosity_from_mu(mu, self.mu_c, self.K)


def fit_viscosity_from_mu(mu, eta, eta_err=None, *, mu_c: float | str = "lowest", mu_err=None) -> ViscosityFromMuFit:
    """Fit the viscosity's law in the stress anisotropy (Eq. 1), η = K μ (μ − μ_c)⁻², to
    simulated (μ, η) pairs (Fig. 1).

    ``mu`` (dimensionless stress anisotropy σ_xy/P) and ``eta`` (relative viscosity, η0) are
    steady-state means over flowing states; points with non-finite η or μ (shear jammed: no steady flowing state) are ignored.
    ``mu_c="lowest"`` (the supplement's choice, 0.285 there) takes the lowest observed μ, and that
    point itself (where Eq. 1 diverges) leaves the fit; a float fixes μ_c; ``"fit"`` fits μ_c
    too (nonlinear least squares, μ_c < min μ). K is fitted in ln η, weighted by
    ``eta_err/eta`` if given (otherwise unweighted, error from the residual scatter).
    ``mu_err`` (1σ errors of μ; needs ``eta_err``) makes it an errors-in-variables fit
    (orthogonal distance regression, the module docstring); with ``mu_c="lowest"`` μ_c is the
    lowest μ *observed* and its own error is not propagated (the supplement's definition).
    """
    mu = _array(mu, "mu", allow_nonfinite=True)
    eta = _array(eta, "eta", allow_nonfinite=True)
    if mu.shape != eta.shape:
        raise ParameterError(f"mu and eta must have the same shape, got {mu.shape} and {eta.shape}")
    if eta_err is None:
        err = np.full_like(eta, np.nan)
    else:
        err = _array(eta_err, "eta_err", allow_nonfinite=True)
        if err.shape != eta.shape:
            raise ParameterError("eta_err must have the shape of eta")
    if mu_err is None:
        merr = np.zeros_like(mu)
    else:
        if eta_err is None:
            raise ParameterError("mu_err needs eta_err (an errors-in-variables fit weighs both axes by their errors)")
        merr = _array(mu_err, "mu_err", allow_nonfinite=True)
        if merr.shape != mu.shape:
            raise ParameterError("mu_err must have the shape of mu")
    ok = np.isfinite(eta) & (eta > 0) & np.isfinite(mu)
    mu, eta, err, merr = mu[ok], eta[ok], err[ok], merr[ok]
    if mu.size < 2:
        raise ParameterError(f"fit_viscosity_from_mu needs at least 2 flowing (finite η > 0) points, got {mu.size}")
    weighted = eta_err is not None and np.all(np.isfinite(err) & (err > 0))
    sig_ln = err / eta if weighted else np.ones_like(eta)
    if mu_err is not None and weighted and not np.all(np.isfinite(merr) & (merr > 0)):
        raise ParameterError("mu_err must be finite and > 0 at every flowing point")
    in_mu = mu_err is not None and weighted

    if isinstance(mu_c, str):
        if mu_c not in ("lowest", "fit"):
            raise ParameterError(f"mu_c must be 'lowest', 'fit' or a float, got {mu_c!r}")
        mode = mu_c
    else:
        mode = "given"
        mu_c = float(mu_c)
        if not np.isfinite(mu_c):
            raise ParameterError("mu_c must be finite")

    def lnK_given(mc):
        use = mu > mc
        if not use.any():
            raise ParameterError(f"no point has μ > μ_c = {mc:g}")
        g = np.log(mu[use] / (mu[use] - mc) ** 2)
        w = 1.0 / sig_ln[use] ** 2
        y = np.log(eta[use]) - g
        lnK = np.sum(w * y) / np.sum(w)
        return lnK, use, y, w

    if in_mu:
        mc = None if mode == "fit" else (float(mu.min()) if mode == "lowest" else mu_c)
        return _fit_odr(mu, eta, sig_ln, merr, mc, mode)

    if mode in ("lowest", "given"):
        mc = float(mu.min()) if mode == "lowest" else mu_c
        lnK, use, y, w = lnK_given(mc)
        n = int(use.sum())
        if n < 1:
            raise ParameterError(f"no point has μ > μ_c = {mc:g}")
        res = (y - lnK) * np.sqrt(w)
        dof = n - 1
        chi2 = float(np.sum(res**2) / dof) if dof > 0 else float("nan")
        if weighted:
            var_lnK, scaled = scale_covariance(1.0 / np.sum(w), chi2, True)
        else:
            var_lnK, scaled = ((np.sum((y - lnK) ** 2) / dof / n) if dof > 0 else float("nan")), False
        K = float(np.exp(lnK))
        return ViscosityFromMuFit(
            K, K * float(np.sqrt(var_lnK)), mc, 0.0, n, chi2, mode, max(dof, 0), bool(scaled), "", bool(weighted)
        )

    # mode == "fit": ln η = ln K + ln μ − 2 ln(μ − μ_c), μ_c < min μ
    lo_mu = float(mu.min())
    if mu.size < 3:
        raise ParameterError("fitting μ_c needs at least 3 flowing points")

    def resid(p):
        lnK, mc = p
        return (np.log(eta) - lnK - np.log(mu) + 2 * np.log(mu - mc)) / sig_ln

    span = float(np.ptp(mu)) or 0.1
    best = None
    for frac in (0.05, 0.2, 0.5, 1.0):
        mc0 = lo_mu - frac * span
        lnK0 = float(np.mean(np.log(eta) - np.log(mu / (mu - mc0) ** 2)))
        try:
            r = optimize.least_squares(
                resid, [lnK0, mc0], bounds=([-np.inf, -np.inf], [np.inf, lo_mu - 1e-12 * max(1, abs(lo_mu))])
            )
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
        cov, scaled = cov * chi2, False
    else:
        cov, scaled = scale_covariance(cov, chi2, weighted)
    lnK, mc = best.x
    K = float(np.exp(lnK))
    return ViscosityFromMuFit(
        K,
        K * float(np.sqrt(cov[0, 0])),
        float(mc),
        float(np.sqrt(cov[1, 1])),
        n,
        chi2,
        "fit",
        max(dof, 0),
        scaled,
        "",
        bool(weighted),
    )


def _fit_odr(mu, eta, sig_ln, merr, mu_c, mode) -> ViscosityFromMuFit:
    """Eq. 1 by orthogonal distance regression: parameters ln K, μ_c (unless ``mu_c`` is given)
    and each point's true μ, written μ_c + e^s so that it stays above μ_c; residuals
    (ln η − ln K − ln μ_true + 2 ln(μ_true − μ_c))/δln η and (μ − μ_true)/δμ. Points at or below
    a given μ_c leave the fit (no flowing state there). Errors from the Jacobian at the minimum
    (× χ²_red when above 1, :func:`~forcespace.rheology.fitquality.scale_covariance`)."""
    free = mu_c is None
    if not free:
        use = mu > mu_c
        mu, eta, sig_ln, merr = mu[use], eta[use], sig_ln[use], merr[use]
        if mu.size < 1:
            raise ParameterError(f"no point has μ > μ_c = {mu_c:g}")
    elif mu.size < 3:
        raise ParameterError("fitting μ_c needs at least 3 flowing points")
    y = np.log(eta)
    n, n_par = mu.size, (2 if free else 1)

    def unpack(p):
        lnK, mc = (p[0], p[1]) if free else (p[0], mu_c)
        return lnK, mc, p[n_par:]

    def resid(p):
        lnK, mc, s = unpack(p)
        mt = mc + np.exp(s)
        return np.concatenate([(y - lnK - np.log(mt) + 2 * s) / sig_ln, (mu - mt) / merr])

    span = float(np.ptp(mu)) or 0.1
    best = None
    for frac in (0.05, 0.2, 0.5, 1.0) if free else (None,):
        mc0 = float(mu.min()) - frac * span if free else mu_c
        s0 = np.log(np.maximum(mu - mc0, 1e-3 * span))
        lnK0 = float(np.mean(y - np.log(mu) + 2 * s0))
        p0 = np.concatenate([[lnK0, mc0] if free else [lnK0], s0])
        try:
            r = optimize.least_squares(resid, p0)
        except ValueError:
            continue
        if r.success and (best is None or r.cost < best.cost):
            best = r
    if best is None:
        raise ValueError("Eq. 1 errors-in-variables fit did not converge")
    dof = n - n_par
    chi2 = float(2 * best.cost / dof) if dof > 0 else float("nan")
    cov, scaled = scale_covariance(np.linalg.pinv(best.jac.T @ best.jac), chi2, True)
    lnK, mc, _ = unpack(best.x)
    K = float(np.exp(lnK))
    return ViscosityFromMuFit(
        K,
        K * float(np.sqrt(cov[0, 0])),
        float(mc),
        float(np.sqrt(cov[1, 1])) if free else 0.0,
        n,
        chi2,
        mode,
        max(dof, 0),
        bool(scaled),
        "",
        True,
        True,
    )


# Deprecated (one release): the names that were only the equation number.
eq1_viscosity = alias(viscosity_from_mu, "eq1_viscosity", "forcespace.rheology.viscosity_from_mu")
fit_eq1 = alias(fit_viscosity_from_mu, "fit_eq1", "forcespace.rheology.fit_viscosity_from_mu")
__getattr__ = moved(__name__, {"Eq1Fit": f"{__name__}:ViscosityFromMuFit"})
