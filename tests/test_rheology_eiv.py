"""Eq. 1 with errors on both axes (issue 30, item 4): the errors-in-variables fit (orthogonal
distance regression, :func:`forcespace.rheology.fit_viscosity_from_mu` with ``mu_err``) recovers a known μ_c and
K from synthetic data with errors on μ and η, with honest errors; the ordinary fit (errors on η
only) on the same data is biased and its χ²_red says the model misses the points."""

import numpy as np
import pytest

from forcespace.errors import ParameterError
from forcespace.rheology import fit_viscosity_from_mu, viscosity_from_mu
from forcespace.rheology.fitquality import CHI2_RED_MAX

MU_C, K = 0.32, 0.4
#: A frictional branch like the N = 500 study's: μ from just above μ_c to 0.7.
MU_TRUE = np.array([0.335, 0.345, 0.36, 0.38, 0.41, 0.45, 0.5, 0.56, 0.63, 0.7])
D_MU, D_LN_ETA = 0.006, 0.05  # the study's typical block errors: δμ ≈ 0.005–0.01, δη/η ≈ 5%


def _ensemble(n_real=150, seed=7):
    rng = np.random.default_rng(seed)
    eiv, ols = [], []
    dm = np.full(MU_TRUE.size, D_MU)
    for _ in range(n_real):
        mu = MU_TRUE + rng.normal(size=MU_TRUE.size) * dm
        eta = viscosity_from_mu(MU_TRUE, MU_C, K) * np.exp(rng.normal(size=MU_TRUE.size) * D_LN_ETA)
        for out, kw in ((eiv, {"mu_err": dm}), (ols, {})):
            f = fit_viscosity_from_mu(mu, eta, eta * D_LN_ETA, mu_c="fit", **kw)
            out.append((f.mu_c, f.mu_c_err, f.K, f.K_err, f.chi2_red, f.errors_in_mu))
    return np.array(eiv), np.array(ols)


def test_errors_in_variables_fit_recovers_mu_c_and_K_and_the_ordinary_fit_is_biased():
    eiv, ols = _ensemble()
    n = len(eiv)
    assert eiv[:, 5].all() and not ols[:, 5].any()
    # Unbiased to a quarter of one fit's error, errors that match the scatter, χ²_red ≈ 1.
    assert abs(eiv[:, 0].mean() - MU_C) < 0.25 * np.median(eiv[:, 1])
    assert abs(eiv[:, 2].mean() - K) < 0.25 * np.median(eiv[:, 3])
    pull = (eiv[:, 0] - MU_C) / eiv[:, 1]
    assert 0.7 < pull.std() < 1.3
    assert 0.6 < np.median(eiv[:, 4]) < 1.4
    # The ordinary fit: μ_c biased low by more than 3 standard errors of the ensemble mean, its
    # errors understate its scatter by more than 2x, and its χ²_red fails the drawing rule.
    se = ols[:, 0].std() / np.sqrt(n)
    assert ols[:, 0].mean() < MU_C - 3 * se
    assert ((ols[:, 0] - MU_C) / ols[:, 1]).std() > 2.0
    assert np.median(ols[:, 4]) > CHI2_RED_MAX


def test_fixed_mu_c_with_errors_in_mu_recovers_K():
    rng = np.random.default_rng(3)
    ks, errs = [], []
    dm = np.full(MU_TRUE.size, D_MU)
    for _ in range(60):
        mu = MU_TRUE + rng.normal(size=MU_TRUE.size) * dm
        eta = viscosity_from_mu(MU_TRUE, MU_C, K) * np.exp(rng.normal(size=MU_TRUE.size) * D_LN_ETA)
        f = fit_viscosity_from_mu(mu, eta, eta * D_LN_ETA, mu_c=MU_C, mu_err=dm)
        assert f.mu_c == MU_C and f.mu_c_err == 0.0 and f.mu_c_mode == "given"
        ks.append(f.K)
        errs.append(f.K_err)
    assert abs(np.mean(ks) - K) < 0.25 * np.median(errs)
    assert 0.6 < np.std((np.array(ks) - K) / np.array(errs)) < 1.4


def test_mu_err_needs_eta_err_and_positive_values():
    mu = MU_TRUE
    eta = viscosity_from_mu(mu, MU_C, K)
    with pytest.raises(ParameterError, match="mu_err needs eta_err"):
        fit_viscosity_from_mu(mu, eta, mu_c="fit", mu_err=np.full(mu.size, 0.01))
    with pytest.raises(ParameterError, match="mu_err"):
        fit_viscosity_from_mu(mu, eta, 0.05 * eta, mu_c="fit", mu_err=np.zeros(mu.size))
    with pytest.raises(ParameterError, match="shape"):
        fit_viscosity_from_mu(mu, eta, 0.05 * eta, mu_c="fit", mu_err=np.ones(3))
