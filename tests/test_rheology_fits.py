"""Eq. 1 and Wyart–Cates fits recover the parameters of synthetic data within their errors."""

import numpy as np
import pytest

from forcespace import rheology as rh


def _eq1_data(rng, K=0.8, mu_c=0.285, n=25, noise=0.03):
    mu = np.sort(rng.uniform(mu_c + 0.01, 0.5, n))
    eta = rh.viscosity_from_mu(mu, mu_c, K) * np.exp(noise * rng.standard_normal(n))
    return mu, eta, noise * eta


def test_eq1_fit_with_given_mu_c_recovers_K_within_errors():
    rng = np.random.default_rng(11)
    mu, eta, err = _eq1_data(rng)
    for e in (None, err):
        fit = rh.fit_viscosity_from_mu(mu, eta, e, mu_c=0.285)
        assert abs(fit.K - 0.8) < 3 * fit.K_err
        assert fit.n_used == mu.size and fit.mu_c_mode == "given"
    assert fit.chi2_red == pytest.approx(1.0, abs=0.6)


def test_eq1_fit_errors_have_correct_coverage():
    rng = np.random.default_rng(5)
    pulls = []
    for _ in range(200):
        mu, eta, err = _eq1_data(rng, n=12)
        fit = rh.fit_viscosity_from_mu(mu, eta, err, mu_c=0.285)
        pulls.append((fit.K - 0.8) / fit.K_err)
    pulls = np.array(pulls)
    # weighted fit in ln η: ln K estimate is Gaussian, the K error by propagation (first order)
    assert abs(np.mean(pulls)) < 0.25
    assert np.std(pulls) == pytest.approx(1.0, abs=0.15)


def test_eq1_fit_lowest_mu_is_mu_c_and_that_point_leaves_the_fit():
    mu = np.array([0.285, 0.29, 0.31, 0.35, 0.42])
    eta = rh.viscosity_from_mu(mu, 0.285, 1.3)
    eta[0] = 1e7  # a measured (finite) viscosity at the lowest observed μ
    fit = rh.fit_viscosity_from_mu(mu, eta)
    assert fit.mu_c == 0.285 and fit.n_used == 4 and fit.mu_c_mode == "lowest"
    assert fit.K == pytest.approx(1.3, rel=1e-12) and fit.K_err == pytest.approx(0, abs=1e-12)


def test_eq1_fit_with_free_mu_c_recovers_both():
    rng = np.random.default_rng(2)
    mu, eta, err = _eq1_data(rng, K=0.5, mu_c=0.27, n=30, noise=0.02)
    fit = rh.fit_viscosity_from_mu(mu, eta, err, mu_c="fit")
    assert abs(fit.mu_c - 0.27) < 3 * fit.mu_c_err
    assert abs(fit.K - 0.5) < 3 * fit.K_err
    assert fit.mu_c < mu.min()


def test_eq1_fit_ignores_jammed_points_and_rejects_bad_input():
    mu = np.array([0.3, 0.32, 0.35, 0.31])
    eta = np.array([np.inf, 500.0, 100.0, 900.0])
    assert rh.fit_viscosity_from_mu(mu, eta, mu_c=0.28).n_used == 3
    with pytest.raises(ValueError, match="same shape"):
        rh.fit_viscosity_from_mu(mu, eta[:2])
    with pytest.raises(ValueError, match="mu_c"):
        rh.fit_viscosity_from_mu(mu, eta, mu_c="median")
    with pytest.raises(ValueError, match="at least 2"):
        rh.fit_viscosity_from_mu([0.3], [10.0])


TRUE = dict(phi_0=0.84, phi_mu=0.78, sigma_star=1.0, A=1.2)


def _wc_data(rng, noise=0.03):
    m = rh.WyartCates(**TRUE)
    phis = np.array([0.70, 0.73, 0.75, 0.76, 0.77])
    sig = np.logspace(-1.5, 1.5, 9)
    P, S = (a.ravel() for a in np.meshgrid(phis, sig, indexing="ij"))
    eta = m.viscosity(P, S) * np.exp(noise * rng.standard_normal(P.size))
    return P, S, eta, noise * eta


def test_wyart_cates_fit_recovers_parameters_within_errors():
    rng = np.random.default_rng(7)
    P, S, eta, err = _wc_data(rng)
    fit = rh.fit_wyart_cates(P, S, eta, err)
    for k, v in TRUE.items():
        assert abs(getattr(fit.model, k) - v) < 3 * fit.errors[k], (k, getattr(fit.model, k), fit.errors[k])
        assert fit.errors[k] > 0
    assert fit.chi2_red == pytest.approx(1.0, abs=0.5)
    assert fit.n_used == P.size


def test_wyart_cates_fit_unweighted_and_jammed_points_left_out():
    rng = np.random.default_rng(8)
    P, S, eta, _ = _wc_data(rng, noise=0.02)
    P = np.append(P, 0.80)
    S = np.append(S, 30.0)
    eta = np.append(eta, np.inf)  # shear jammed
    fit = rh.fit_wyart_cates(P, S, eta)
    assert fit.n_used == P.size - 1
    for k, v in TRUE.items():
        assert abs(getattr(fit.model, k) - v) < 3 * fit.errors[k], k


def test_wyart_cates_fit_pull_distribution():
    rng = np.random.default_rng(21)
    pulls = []
    for _ in range(30):
        P, S, eta, err = _wc_data(rng)
        fit = rh.fit_wyart_cates(P, S, eta, err)
        pulls.append([(getattr(fit.model, k) - v) / fit.errors[k] for k, v in TRUE.items()])
    pulls = np.array(pulls)
    # 30 fits: the fraction within 1σ should be near 68% for every parameter
    inside = np.mean(np.abs(pulls) < 1, axis=0)
    assert np.all((inside > 0.45) & (inside < 0.9)), inside


def test_wyart_cates_fit_needs_enough_points():
    with pytest.raises(ValueError, match="at least 5"):
        rh.fit_wyart_cates([0.7, 0.7], [1.0, 2.0], [10.0, 12.0])


def test_wyart_cates_fit_says_when_the_data_do_not_identify_it():
    # A grid that determines the model is identified (nothing on a bound).
    rng = np.random.default_rng(7)
    P, S, eta, err = _wc_data(rng)
    assert rh.fit_wyart_cates(P, S, eta, err).identified
    # The reference study's first five points (three φ, a flow curve at one of them only): one
    # degree of freedom, and φ_μ runs to its bound — a fit the pipeline must not draw or use.
    P = [0.70, 0.76, 0.76, 0.76, 0.78]
    S = [0.1, 0.1, 1.0, 10.0, 1.0]
    eta = [17.54, 51.8, 42.65, 273.7, 74.21]
    err = [0.39, 0.84, 1.1, 12.0, 1.8]
    fit = rh.fit_wyart_cates(P, S, eta, err)
    assert not fit.identified
    assert "phi_mu" in fit.why_not_identified()


def test_study_rheology_does_not_use_an_unidentified_wyart_cates_fit():
    from forcespace.rheology.study import analyse_study

    flow = {
        "phi": np.array([0.70, 0.76, 0.76, 0.76, 0.78]),
        "sigma": np.array([0.1, 0.1, 1.0, 10.0, 1.0]),
        "eta": np.array([17.54, 51.8, 42.65, 273.7, 74.21]),
        "eta_err": np.array([0.39, 0.84, 1.1, 12.0, 1.8]),
        "mu": np.array([0.719, 0.395, 0.579, 0.485, 0.47]),
        "jammed": np.zeros(5, dtype=int),
    }
    out = analyse_study(flow, {}, None)
    assert out.status["wyart_cates"].startswith(("not drawn", "not fitted"))
    assert out.wyart_cates is None
