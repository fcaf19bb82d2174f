"""One pressure for the study by leave-one-out (issue 22, item 3): on a synthetic study whose
points all sit at the F-minimum of one known pressure Π0, the stationary pressure of each point
is Π0, the leave-one-out pressure is Π0 everywhere and the predicted μ are the points' own; a
point whose measured μ is wrong is predicted at its true μ (its own μ never enters)."""

import numpy as np
import pytest
from scipy.optimize import brentq

from forcespace.forcebox import box_area
from forcespace.freeenergy import free_energy, loo_pressure_route, stationary_pressure

PI0 = 1.3  # k_B T per <|f|>², the study's pressure
GRID = np.linspace(0.15, 0.85, 71)


def _study():
    """Points with ε = a (μ − b)² (k_B T), their own N_v and σ, and the μ where F is minimal
    at Π0 (dF/dμ = 0 solved exactly)."""
    rng = np.random.default_rng(4)
    pts = []
    for nv, sigma in ((300, 7.0), (600, 10.0), (700, 12.0), (750, 13.5), (400, 8.0), (800, 11.0)):
        a, b = rng.uniform(50, 400), rng.uniform(0.3, 0.6)

        def dF(m, a=a, b=b, nv=nv, sigma=sigma):
            ap = -2 * sigma**2 / m**3
            return 2 * a * (m - b) - nv * ap / box_area(m, sigma) + PI0 * ap + 3 / m

        mu = brentq(dF, 0.16, 0.84)
        pts.append(dict(mus=GRID, eps=a * (GRID - b) ** 2, n_vertices=nv, sigma=sigma, mu_target=mu, mu_true=mu))
    return pts


def test_ideal_gas_stationary_pressure_is_n_over_a():
    m, s, n = 0.4, 10.0, 500
    assert stationary_pressure(GRID, np.zeros_like(GRID), n, s, m) == pytest.approx(
        n / box_area(m, s) + 3 * m**2 / (2 * s**2), rel=1e-12
    )
    assert np.isnan(stationary_pressure(GRID, np.zeros_like(GRID), n, s, 0.9))


def test_one_known_pressure_is_recovered_and_predicts_every_point():
    pts = _study()
    r = loo_pressure_route(pts)
    np.testing.assert_allclose(r["pressure_obs"], PI0, rtol=1e-9)
    np.testing.assert_allclose(r["pressure_loo"], PI0, rtol=1e-9)
    assert r["pressure_study"] == pytest.approx(PI0, rel=1e-9)
    np.testing.assert_allclose(r["fp_star_loo"], PI0 / np.array([p["n_vertices"] for p in pts]), rtol=1e-9)
    assert not r["at_edge"].any()
    # the minimum of F on the 0.01 grid (parabola through three points) at the true μ
    np.testing.assert_allclose(r["mu"], [p["mu_true"] for p in pts], atol=2e-4)
    for p, pi, mu in zip(pts, r["pressure_loo"], r["mu"]):
        F = free_energy(p["mus"], p["eps"], p["n_vertices"], pi / p["n_vertices"], p["sigma"])
        assert abs(GRID[np.argmin(F)] - mu) <= 0.01


def test_a_wrong_measured_mu_does_not_enter_its_own_prediction():
    pts = _study()
    pts[2] = dict(pts[2], mu_target=pts[2]["mu_true"] + 0.1)
    r = loo_pressure_route(pts)
    assert abs(r["pressure_obs"][2] - PI0) > 0.05  # its own stationary pressure is off
    assert r["pressure_loo"][2] == pytest.approx(PI0, rel=1e-9)  # the others' is Π0
    assert r["mu"][2] == pytest.approx(pts[2]["mu_true"], abs=2e-4)  # predicted at its true μ
    others = np.delete(np.arange(len(pts)), 2)
    assert np.all(np.abs(r["pressure_loo"][others] - PI0) > 0.01)  # the outlier shifts the others
    with pytest.raises(ValueError, match="2 points"):
        loo_pressure_route(pts[:1])
