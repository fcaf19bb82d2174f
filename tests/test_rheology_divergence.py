"""φ_J(σ) from the divergence η_r ∝ (φ_J − φ)^(−2) at each stress (forcespace.rheology.divergence)."""

from __future__ import annotations

import numpy as np
import pytest

from forcespace.rheology.divergence import divergence_by_stress, divergence_fit, jamming_fractions


def _eta(phi, phi_j, amp=2.0):
    return amp * (phi_j - np.asarray(phi)) ** -2.0


def test_an_exact_divergence_is_recovered_from_the_three_densest_flowing_points():
    phi = np.array([0.70, 0.74, 0.76, 0.77, 0.78])
    eta = _eta(phi, 0.801)
    f = divergence_fit(30.0, phi, eta, 0.03 * eta)
    assert f.phi == (0.76, 0.77, 0.78) and f.drawn
    assert f.phi_j == pytest.approx(0.801, abs=1e-12) and f.chi2_red == pytest.approx(0.0, abs=1e-12)
    assert 0 < f.err < 0.01


def test_noisy_points_scatter_phi_j_within_its_error():
    """300 noisy draws (3% errors): the pulls (φ_J − true)/err have a spread of about 1."""
    rng = np.random.default_rng(3)
    phi = np.array([0.76, 0.77, 0.78])
    eta = _eta(phi, 0.80)
    pulls = []
    for _ in range(300):
        e = 0.03 * eta
        f = divergence_fit(10.0, phi, eta + rng.normal(0.0, e), e)
        pulls.append((f.phi_j - 0.80) / f.err)
    pulls = np.array(pulls)
    assert abs(np.median(pulls)) < 0.3 and 0.7 < np.std(pulls) < 1.5


def test_jammed_and_non_finite_points_are_left_out_and_a_flat_curve_has_no_phi_j():
    phi = np.array([0.76, 0.77, 0.78, 0.79])
    eta = _eta(phi, 0.80)
    eta[-1] = np.inf  # jammed
    f = divergence_fit(100.0, phi, eta, 0.02 * eta)
    assert f.phi == (0.76, 0.77, 0.78)
    flat = divergence_fit(1.0, phi[:3], np.full(3, 50.0), np.full(3, 1.0))
    assert not flat.drawn and "does not grow" in flat.why and np.isnan(flat.phi_j)
    one = divergence_fit(1.0, [0.76], [50.0], [1.0])
    assert not one.drawn and "1 flowing" in one.why
    with pytest.raises(ValueError, match="n_last = 1 is out of range: n_last >= 2"):
        divergence_fit(1.0, phi, eta, eta, n_last=1)


def test_the_study_picks_the_highest_and_lowest_stress_whose_fit_is_drawn():
    phi = np.repeat([0.74, 0.76, 0.78], 3)
    sigma = np.tile([0.1, 1.0, 100.0], 3)
    pj = {0.1: 0.84, 1.0: 0.83, 100.0: 0.80}
    eta = np.array([_eta(p, pj[s]) for p, s in zip(phi, sigma)])
    err = 0.02 * eta
    err[sigma == 0.1] = 1e-9 * eta[sigma == 0.1]  # a "bad" stress: a bent curve with tiny errors
    eta[(sigma == 0.1) & (phi == 0.76)] *= 1.5
    fits = divergence_by_stress(phi, sigma, eta, err)
    assert [f.sigma for f in fits] == [0.1, 1.0, 100.0] and not fits[0].drawn
    hi, lo = jamming_fractions(fits)
    assert hi.sigma == 100.0 and hi.phi_j == pytest.approx(0.80, abs=1e-9)
    assert lo.sigma == 1.0 and lo.phi_j == pytest.approx(0.83, abs=1e-9)
    assert jamming_fractions([fits[0]]) == (None, None)
