"""DST locus, shear jamming and φ_DST from flow curves, against closed forms."""

import numpy as np
import pytest

from forcespace import rheology as rh

WC = rh.WyartCates(phi_0=0.84, phi_mu=0.78, sigma_star=1.0)


@pytest.mark.parametrize("method,rtol", [("spline", 2e-3), ("pchip", 2e-2), ("linear", 3e-2)])
def test_dst_of_synthetic_s_curve_found_at_known_stress(method, rtol):
    # A WC flow curve at φ = 0.77 is an S-curve in (γ̇, σ): γ̇ rises, falls, rises again.
    sigma = np.logspace(-1, 1.2, 45)
    eta = WC.viscosity(0.77, sigma)
    gd = rh.shear_rate(sigma, eta)
    assert np.any(np.diff(gd) < 0) and gd[-1] > gd[np.argmax(gd[:25])]
    lo, hi = WC.dst_sigma(0.77)
    c = rh.dst_crossings(sigma, eta, method=method)
    assert c.onset.size == 1 and c.end.size == 1
    assert c.onset[0] == pytest.approx(lo, rel=rtol)
    assert c.end[0] == pytest.approx(hi, rel=rtol)
    assert c.max_slope > 1


def test_dst_crossings_unordered_input_and_no_dst_in_cst():
    sigma = np.logspace(-1, 1, 20)
    rng = np.random.default_rng(3)
    p = rng.permutation(sigma.size)
    eta = WC.viscosity(0.77, sigma)
    a = rh.dst_crossings(sigma[p], eta[p])
    b = rh.dst_crossings(sigma, eta)
    np.testing.assert_allclose(a.onset, b.onset)
    cst = rh.dst_crossings(sigma, WC.viscosity(0.72, sigma))
    assert cst.onset.size == 0 and cst.end.size == 0 and cst.max_slope < 1


def test_log_slope_of_power_law_is_exponent():
    sigma = np.logspace(-1, 2, 7)
    for m in ("spline", "pchip", "linear"):
        np.testing.assert_allclose(rh.log_slope(sigma, 3.0 * sigma**0.4, method=m), 0.4, rtol=1e-10)


def test_shear_jamming_bracket():
    sigma = np.array([0.1, 1.0, 10.0, 100.0])
    est, last, first = rh.shear_jamming_stress(sigma, [False, False, True, True])
    assert (last, first) == (1.0, 10.0) and est == pytest.approx(np.sqrt(10.0))
    assert all(np.isnan(rh.shear_jamming_stress(sigma, [False] * 4)))


def test_phase_diagram_from_wc_flow_data_matches_closed_forms():
    phis = np.round(np.arange(0.74, 0.8001, 0.005), 4)
    sig = np.logspace(-1.3, 1.3, 60)
    P, S = np.meshgrid(phis, sig, indexing="ij")
    eta = WC.viscosity(P, S)
    d = rh.phase_diagram_from_curves(P.ravel(), S.ravel(), eta.ravel())
    for k, p in enumerate(d.phi):
        lo, hi = WC.dst_sigma(p)
        if np.isfinite(lo):
            assert d.sigma_dst_onset[k] == pytest.approx(lo, rel=1e-2)
        else:
            assert np.isnan(d.sigma_dst_onset[k])
        if np.isfinite(hi) and hi < sig[-1]:
            assert d.sigma_dst_end[k] == pytest.approx(hi, rel=1e-2)
        sj = float(WC.shear_jamming_sigma(p))
        if np.isfinite(sj) and sig[0] < sj < sig[-1]:
            lo_b, hi_b = d.sigma_sj_bracket[k]
            assert lo_b <= sj <= hi_b
    # φ_DST from max slope(φ) = 1, linear between grid points 0.005 apart
    assert d.phi_dst == pytest.approx(WC.dst_minimum()[0], abs=1.5e-3)


def _mu_reproducing_wc(phi, sigma, mu_c, K):
    """A smooth μ(φ, σ) with K μ (μ − μ_c)⁻² = η_WC where WC flows, μ < μ_c where it is jammed.

    With g = 1 − φ/φ_J(σ) (signed), η_WC = A g⁻² ⇔ (μ − μ_c)/√μ = g √(K/A) =: u, so
    √μ = (u + √(u² + 4μ_c))/2: continuous through g = 0, the shear-jamming line.
    """
    g = 1 - phi / WC.phi_j(sigma)
    u = g * np.sqrt(K / WC.A)
    return ((u + np.sqrt(u * u + 4 * mu_c)) / 2) ** 2


def test_theory_flow_reproduces_wc_when_mu_is_built_from_it():
    mu_c, K = 0.285, 0.5
    phis = np.round(np.arange(0.74, 0.8001, 0.005), 4)
    sig = np.logspace(-2, 2, 41)
    mu = _mu_reproducing_wc(phis[:, None], sig[None, :], mu_c, K)
    tf = rh.theory_flow(phis, sig, mu, mu_c=mu_c, K=K, n_fine=2000)
    d = tf.diagram
    for k, p in enumerate(phis):
        lo, hi = WC.dst_sigma(p)
        if np.isfinite(lo):
            assert d.sigma_dst_onset[k] == pytest.approx(lo, rel=2e-2), p
        sj = float(WC.shear_jamming_sigma(p))
        if np.isfinite(sj) and sig[0] < sj < sig[-1]:
            assert d.sigma_sj[k] == pytest.approx(sj, rel=3e-2), p
        else:
            assert np.isnan(d.sigma_sj[k]) or (p == WC.phi_mu and d.sigma_sj[k] > 10)
    assert d.phi_dst == pytest.approx(WC.dst_minimum()[0], abs=2e-3)
    exact = WC.viscosity(phis[:, None], tf.sigma[None, :])
    flowing = np.isfinite(tf.eta) & (exact < 1e5)  # away from the divergence
    np.testing.assert_allclose(tf.eta[flowing], exact[flowing], rtol=0.02)


def test_theory_mu_c_is_mu_at_080_and_100():
    phis = np.array([0.76, 0.78, 0.80])
    sig = np.array([1.0, 10.0, 100.0])
    mu = 0.5 - 0.1 * (phis[:, None] - 0.76) / 0.04 - 0.05 * np.log10(sig)[None, :]
    tf = rh.theory_flow(phis, sig, mu)
    assert tf.mu_c == pytest.approx(mu[2, 2])
    assert np.isinf(tf.eta[2, -1])  # μ = μ_c: no flowing state
    assert tf.diagram.phi_j_mu == pytest.approx(0.80)
    with pytest.raises(ValueError, match="inside the grid"):
        rh.theory_flow(phis[:2], sig, mu[:2])


def test_theory_flow_with_missing_points():
    # NaN = no theory value (e.g. a shear-jammed point): curves only between finite points
    phis = np.array([0.76, 0.78, 0.80])
    sig = np.array([1.0, 10.0, 100.0])
    mu = 0.5 - 0.1 * (phis[:, None] - 0.76) / 0.04 - 0.03 * np.log10(sig)[None, :]
    full = rh.theory_flow(phis, sig, mu, mu_c=0.3)
    mu[1, 2] = mu[2, 1] = mu[2, 2] = np.nan
    tf = rh.theory_flow(phis, sig, mu, mu_c=0.3)
    np.testing.assert_allclose(tf.eta[0], full.eta[0])  # a complete row is unchanged
    assert np.all(np.isnan(tf.eta[2]))  # one finite point: no curve
    inside = tf.sigma <= 10.0 * (1 + 1e-12)
    assert np.all(np.isfinite(tf.eta[1][inside])) and np.all(np.isnan(tf.eta[1][~inside]))
    with pytest.raises(ValueError, match="missing"):
        rh.theory_flow(phis, sig, mu)  # μ(0.80, 100σ0) is not available
