"""Eq. 18 fits and the clustering measures H, ξ, I of Eqs. 19–21 (issue 4)."""

import numpy as np
import pytest

from forcespace.correlation import G2
from forcespace.fitting import clustering_intensity, clustering_length, eq18, fit_eq18, fit_g2, peak_height

FIG7 = (5.17576, 0.438877, 43.8752)


def test_fig7_check_values():
    c, a, b = FIG7
    assert peak_height(c, a) == pytest.approx(45.352, abs=5e-4)
    assert clustering_length(a, b) == pytest.approx(0.05950, abs=5e-6)
    assert clustering_intensity(c, a, b) == pytest.approx(2.1969, abs=5e-5)


def test_xi_is_where_the_excess_falls_to_half_and_I_is_the_integral():
    c, a, b = FIG7
    xi = clustering_length(a, b)
    assert eq18(xi, c, a, b) - 1 == pytest.approx(0.5 * peak_height(c, a), rel=1e-12)
    assert eq18(0.0, c, a, b) - 1 == pytest.approx(peak_height(c, a), rel=1e-12)
    h = np.linspace(0, xi, 200001)
    assert clustering_intensity(c, a, b) == pytest.approx(np.trapezoid(eq18(h, c, a, b), h), rel=1e-8)
    # small a stays finite (no overflow of e^{1/a} inside ξ)
    assert np.isfinite(clustering_length(0.002, 10.0))


def _synthetic(rng, p, h, rel=0.02, floor=0.05):
    g = eq18(h, *p)
    s = rel * g + floor
    return g + rng.normal(size=h.shape) * s, s


def test_fit_of_synthetic_eq18_data_recovers_the_parameters_within_errors():
    rng = np.random.default_rng(0)
    h = np.linspace(0.0025, 0.5, 100)
    pulls = []
    for _ in range(60):
        y, s = _synthetic(rng, FIG7, h)
        fit = fit_eq18(h, y, s)
        pulls.append((fit.params - np.array(FIG7)) / fit.errors)
    pulls = np.array(pulls)
    assert np.all(np.abs(pulls) < 4.5)
    # the errors are right: pulls have mean 0 and standard deviation 1 (60 fits)
    assert np.all(np.abs(pulls.mean(axis=0)) < 0.45)
    assert np.all(np.abs(pulls.std(axis=0) - 1) < 0.3)


def test_derived_errors_cover_the_truth():
    rng = np.random.default_rng(1)
    h = np.linspace(0.0025, 0.5, 100)
    truth = (peak_height(*FIG7[:2]), clustering_length(*FIG7[1:]), clustering_intensity(*FIG7))
    pulls = []
    for _ in range(25):
        y, s = _synthetic(rng, FIG7, h)
        f = fit_eq18(h, y, s)
        pulls.append([(v - t) / e for (v, e), t in zip((f.H, f.xi, f.I), truth)])
    pulls = np.array(pulls)
    assert np.all(np.abs(pulls) < 4.5)
    assert np.all(np.abs(pulls.std(axis=0) - 1) < 0.45)


def test_fit_of_a_poisson_histogram_from_eq18():
    # counts of a radial histogram with expectation ∝ g2(h) × ring area, as from vertices
    rng = np.random.default_rng(2)
    edges = np.linspace(0, 0.6, 121)
    ring = np.pi * (edges[1:] ** 2 - edges[:-1] ** 2)
    centre = 0.5 * (edges[1:] + edges[:-1])
    density = 4.0e6  # pairs per unit area per unit g2
    lam = density * ring * eq18(centre, *FIG7)
    counts = rng.poisson(lam)
    g = counts / (density * ring)
    err = g * np.sqrt(1.0 / np.maximum(counts, 1))
    res = G2(
        "polar",
        (edges, np.array([-np.pi, np.pi])),
        g[:, None],
        err[:, None],
        counts[:, None],
        g[None, :, None],
        np.array([1000]),
        ring[:, None],
    )
    fit = fit_g2(res, h_max=0.6)
    z = (fit.params - np.array(FIG7)) / fit.errors
    assert np.all(np.abs(z) < 4), z
    assert fit.chi2 / fit.dof == pytest.approx(1.0, abs=0.35)
    s = fit.summary()
    assert s["H"] == pytest.approx(45.352, rel=5 * s["H_err"] / s["H"])


def test_bad_input():
    h = np.linspace(0, 1, 10)
    with pytest.raises(ValueError, match="a must be"):
        peak_height(1.0, 0.0)
    with pytest.raises(ValueError, match="b must be"):
        clustering_length(0.4, -1.0)
    with pytest.raises(ValueError, match="same length"):
        fit_eq18(h, h[:5])
    with pytest.raises(ValueError, match="at least 4"):
        fit_eq18(h, eq18(h, *FIG7), h_max=0.25)
    with pytest.raises(ValueError, match="h_max"):
        fit_eq18(h, eq18(h, *FIG7), h_max=-1)
