"""The fit-quality rules (issue 21, forcespace.rheology.fitquality): errors scaled by χ²_red, a
fit that misses its points reported and not drawn, Eq. 1 on the frictional branch with both
definitions of μ_c, Wyart–Cates above the repulsive thinning."""

import matplotlib

matplotlib.use("Agg")

import numpy as np  # noqa: E402
import pytest  # noqa: E402

from forcespace import rheology as rh  # noqa: E402
from forcespace.plots import rheology as pr  # noqa: E402
from forcespace.rheology.fitquality import CHI2_RED_MAX  # noqa: E402
from forcespace.rheology.study import above_thinning, analyse_study  # noqa: E402


def _eq1_points(rng, rel_err, n=12, mu_c=0.3, K=0.5):
    mu = np.linspace(mu_c + 0.04, 0.6, n)
    eta = rh.viscosity_from_mu(mu, mu_c, K) * np.exp(rel_err * rng.standard_normal(n))
    return mu, eta, rel_err * eta


def test_a_fit_that_describes_its_points_is_drawn_with_unscaled_errors():
    mu, eta, err = _eq1_points(np.random.default_rng(4), 0.05)
    f = rh.fit_viscosity_from_mu(mu, eta, err, mu_c=0.3)
    assert f.weighted and f.dof == 11 and f.chi2_red < CHI2_RED_MAX
    assert f.drawn and f.why_not_drawn() == ""
    assert f.K == pytest.approx(0.5, rel=0.05)
    free = rh.fit_viscosity_from_mu(mu, eta, err, mu_c="fit")
    assert free.drawn and abs(free.mu_c - 0.3) < 3 * free.mu_c_err + 1e-3


def test_a_fit_that_misses_its_points_is_reported_not_drawn_and_its_errors_scaled():
    rng = np.random.default_rng(5)
    mu, eta, err = _eq1_points(rng, 0.02)
    eta = eta * np.exp(0.4 * np.sin(20 * mu))  # a wiggle Eq. 1 cannot follow, 20× the error bars
    f = rh.fit_viscosity_from_mu(mu, eta, err, mu_c=0.3)
    assert f.chi2_red > CHI2_RED_MAX and not f.drawn
    assert "χ²_red" in f.why_not_drawn()
    raw = rh.fit_viscosity_from_mu(mu, eta, err * np.sqrt(f.chi2_red), mu_c=0.3)  # errors that explain the scatter
    assert f.errors_scaled and f.K_err == pytest.approx(raw.K_err, rel=1e-9)
    ax = pr.plot_eq1(np.full(mu.size, 0.76), mu, eta, fits=[f], eta_err=err)
    assert not [ln for ln in ax.get_lines() if str(ln.get_label()).startswith("Eq. 1")]
    assert any("not drawn" in t.get_text() for t in ax.texts)


def test_an_unweighted_fit_is_not_judged_by_its_chi2():
    mu, eta, _ = _eq1_points(np.random.default_rng(6), 0.5)
    f = rh.fit_viscosity_from_mu(mu, eta)
    assert not f.weighted and f.drawn


def test_above_thinning_keeps_each_phi_from_its_lowest_viscosity_up():
    phi = np.array([0.76, 0.76, 0.76, 0.76, 0.78, 0.78])
    sig = np.array([0.1, 0.3, 1.0, 10.0, 0.1, 1.0])
    eta = np.array([50.0, 40.0, 45.0, 300.0, 90.0, 80.0])
    np.testing.assert_array_equal(above_thinning(phi, sig, eta), [False, True, True, True, False, True])


def test_study_fits_eq1_on_the_frictional_branch_with_both_mu_c():
    rng = np.random.default_rng(7)
    mu_f, eta_f, err_f = _eq1_points(rng, 0.05, n=8, mu_c=0.35)
    # frictionless points (Z ≈ 0): lower μ, far below the Eq. 1 curve of the frictional branch
    mu_0 = np.array([0.30, 0.32, 0.33])
    eta_0 = np.array([50.0, 40.0, 60.0])
    n = mu_f.size + 3
    flow = {
        "phi": np.r_[np.full(mu_f.size, 0.78), np.full(3, 0.76)],
        "sigma": np.r_[np.logspace(1, 2, mu_f.size), [0.1, 0.3, 1.0]],
        "eta": np.r_[eta_f, eta_0],
        "eta_err": np.r_[err_f, 0.02 * eta_0],
        "mu": np.r_[mu_f, mu_0],
        "mu_err": np.full(n, 0.005),
        "shear_rate": np.ones(n),
        "pressure": np.ones(n),
        "contact_number": np.r_[np.full(mu_f.size, 2.0), [0.0, 0.1, 0.3]],
        "contact_number_err": np.full(n, 0.01),
        "jammed": np.zeros(n),
    }
    out = analyse_study(flow, {}, None)
    lowest, free = out.eq1, out.eq1_free
    assert lowest.mu_c == pytest.approx(0.30) and lowest.mu_c_mode == "lowest"  # of all flowing points
    assert lowest.n_used == mu_f.size and "Z ≥ 1" in lowest.branch  # only the frictional branch
    assert free.mu_c_mode == "fit" and abs(free.mu_c - 0.35) < 3 * free.mu_c_err + 2e-3 and free.drawn
    assert lowest.chi2_red > free.chi2_red
    for key in ("eq1", "eq1_free"):
        assert "χ²_red" in out.status[key]
