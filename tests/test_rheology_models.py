"""Closed forms of the rheology models: reference values and numerical derivatives."""

import numpy as np
import pytest

from forcespace import rheology as rh


@pytest.fixture
def wc():
    # spec/reference-values.md: φ0 = 0.84, φμ = 0.78, σ* = 1, f = 1 − e^{−σ/σ*}, α = 2, A = 1
    return rh.WyartCates(phi_0=0.84, phi_mu=0.78, sigma_star=1.0, A=1.0)


def test_wyart_cates_reference_minimum_of_dst_line(wc):
    phi_dst, sigma_min = wc.dst_minimum()
    assert phi_dst == pytest.approx(0.755, abs=5e-4)
    assert sigma_min == pytest.approx(1.55, abs=0.01)


def test_wyart_cates_reference_viscosity(wc):
    # η_r(φ = 0.76, σ = 10) = 1520 (A = 1)
    assert float(wc.viscosity(0.76, 10.0)) == pytest.approx(1520, rel=1e-3)


def test_wyart_cates_log_slope_matches_numerical_derivative(wc):
    sig = np.logspace(-1.5, 1.0, 17)
    for phi in (0.70, 0.75, 0.77):
        h = 1e-5
        num = (np.log(wc.viscosity(phi, sig * np.exp(h))) - np.log(wc.viscosity(phi, sig * np.exp(-h)))) / (2 * h)
        flowing = np.isfinite(num)
        np.testing.assert_allclose(wc.log_slope(phi, sig)[flowing], num[flowing], rtol=1e-7, atol=1e-9)


def test_wyart_cates_dst_line_is_where_numerical_slope_is_one(wc):
    for sigma in (0.3, 1.0, 1.55, 3.0):
        phi = float(wc.dst_phi(sigma))
        h = 1e-6
        num = (np.log(wc.viscosity(phi, sigma * np.exp(h))) - np.log(wc.viscosity(phi, sigma * np.exp(-h)))) / (2 * h)
        assert num == pytest.approx(1.0, rel=1e-6)


def test_wyart_cates_dphi_j_matches_numerical_derivative():
    for stretch in (1.0, 0.7, 1.5):
        m = rh.WyartCates(0.84, 0.78, 2.0, stretch=stretch)
        s = np.logspace(-1, 1, 9)
        h = 1e-6 * s
        num = (m.phi_j(s + h) - m.phi_j(s - h)) / (2 * h)
        np.testing.assert_allclose(m.dphi_j(s), num, rtol=1e-6, atol=1e-10)


def test_wyart_cates_shear_jamming_is_where_phi_equals_phi_j():
    for stretch in (1.0, 0.6):
        m = rh.WyartCates(0.84, 0.78, 1.0, stretch=stretch)
        phi = np.array([0.785, 0.80, 0.83])
        sj = m.shear_jamming_sigma(phi)
        np.testing.assert_allclose(m.phi_j(sj), phi, rtol=1e-12)
        # flowing just below, jammed just above
        assert np.all(np.isfinite(m.viscosity(phi, sj * 0.999)))
        assert np.all(np.isinf(m.viscosity(phi, sj * 1.001)))
    assert np.isnan(m.shear_jamming_sigma(0.77)) and np.isnan(m.shear_jamming_sigma(0.85))


def test_wyart_cates_dst_sigma_are_roots_of_the_closed_form(wc):
    lo, hi = wc.dst_sigma(0.77)
    assert lo < 1.55 < hi
    np.testing.assert_allclose(wc.log_slope(0.77, np.array([lo, hi])), 1.0, rtol=1e-9)
    assert np.isnan(wc.dst_sigma(0.74)[0])  # below φ_DST: CST
    lo2, hi2 = wc.dst_sigma(0.79)  # above φ_μ: DST into shear jamming, no upper turning point
    assert np.isfinite(lo2) and np.isnan(hi2) and lo2 < float(wc.shear_jamming_sigma(0.79))


def test_wyart_cates_rejects_bad_parameters():
    with pytest.raises(ValueError, match="phi_mu < phi_0"):
        rh.WyartCates(0.78, 0.84, 1.0)
    with pytest.raises(ValueError, match="sigma_star"):
        rh.WyartCates(0.84, 0.78, -1.0)


def test_boyer_reference_numbers_at_phi_055():
    b = rh.BoyerGuazzelliPouliquen()
    I = float(b.viscous_number(0.55))
    assert I == pytest.approx(4.05e-3, rel=2e-3)
    assert float(b.mu(I)) == pytest.approx(0.587, abs=5e-4)
    assert float(b.shear_viscosity(0.55)) == pytest.approx(145, rel=2e-3)
    assert float(b.phi(I)) == pytest.approx(0.55, rel=1e-12)  # φ(I_v(φ)) = φ


def test_boyer_small_iv_limit_is_eq1():
    # μ − μ1 = a√I + bI + O(I²), a = 2.5φ_m, b = 1 + (μ2 − μ1)/I0, so
    # η_s/η_Eq1 = (μ − μ1)²/(K I) = (1 + (b/a)√I)² with K = a²: → 1 with slope 2b/a in √I.
    b = rh.BoyerGuazzelliPouliquen()
    mu_c, K = b.eq1_limit()
    a_, b_ = 2.5 * b.phi_m, 1 + (b.mu2 - b.mu1) / b.I0
    I = np.array([1e-6, 1e-8, 1e-10])  # the neglected O(I²) term is ~1e-5, 1e-8, 1e-11 relative
    mu = b.mu(I)
    ratio = (mu / I) / rh.viscosity_from_mu(mu, mu_c, K)
    for r, i, tol in zip(ratio, I, (3e-5, 1e-7, 1e-9)):
        assert r == pytest.approx((1 + (b_ / a_) * np.sqrt(i)) ** 2, rel=tol)
    assert np.all(np.diff(np.abs(ratio - 1)) < 0)


def test_eq1_viscosity_diverges_at_mu_c_and_is_inf_below():
    eta = rh.viscosity_from_mu([0.3, 0.29, 0.2851, 0.285, 0.28], 0.285, 2.0)
    assert np.all(np.diff(eta[:3]) > 0)
    assert np.isinf(eta[3]) and np.isinf(eta[4])
    assert eta[0] == pytest.approx(2.0 * 0.3 / 0.015**2)
