"""Eq. 18 fits and the clustering measures H, ξ, I of Eqs. 19–21 (issue 4)."""

import numpy as np
import pytest

from forcespace.correlation import G2
from forcespace.fitting import (
    clustering_intensity,
    clustering_length,
    fit_g2,
    fit_g2_peak,
    g2_peak,
    g2_peak_ring_mean,
    peak_height,
)

FIG7 = (5.17576, 0.438877, 43.8752)


def test_fig7_check_values():
    c, a, b = FIG7
    assert peak_height(c, a) == pytest.approx(45.352, abs=5e-4)
    assert clustering_length(a, b) == pytest.approx(0.05950, abs=5e-6)
    assert clustering_intensity(c, a, b) == pytest.approx(2.1969, abs=5e-5)


def test_xi_is_where_the_excess_falls_to_half_and_I_is_the_integral():
    c, a, b = FIG7
    xi = clustering_length(a, b)
    assert g2_peak(xi, c, a, b) - 1 == pytest.approx(0.5 * peak_height(c, a), rel=1e-12)
    assert g2_peak(0.0, c, a, b) - 1 == pytest.approx(peak_height(c, a), rel=1e-12)
    h = np.linspace(0, xi, 200001)
    assert clustering_intensity(c, a, b) == pytest.approx(np.trapezoid(g2_peak(h, c, a, b), h), rel=1e-8)
    # small a stays finite (no overflow of e^{1/a} inside ξ)
    assert np.isfinite(clustering_length(0.002, 10.0))


def _synthetic(rng, p, h, rel=0.02, floor=0.05):
    g = g2_peak(h, *p)
    s = rel * g + floor
    return g + rng.normal(size=h.shape) * s, s


def test_fit_of_synthetic_eq18_data_recovers_the_parameters_within_errors():
    rng = np.random.default_rng(0)
    h = np.linspace(0.0025, 0.5, 100)
    pulls = []
    for _ in range(60):
        y, s = _synthetic(rng, FIG7, h)
        fit = fit_g2_peak(h, y, s)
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
        f = fit_g2_peak(h, y, s)
        pulls.append([(v - t) / e for (v, e), t in zip((f.H, f.xi, f.I), truth)])
    pulls = np.array(pulls)
    assert np.all(np.abs(pulls) < 4.5)
    assert np.all(np.abs(pulls.std(axis=0) - 1) < 0.45)


def test_fit_of_a_poisson_histogram_from_eq18():
    # counts of a radial histogram with expectation ∝ g2(h) × ring area, as from vertices
    rng = np.random.default_rng(2)
    edges = np.linspace(0, 0.6, 121)
    ring = np.pi * (edges[1:] ** 2 - edges[:-1] ** 2)
    density = 4.0e6  # pairs per unit area per unit g2
    lam = density * ring * g2_peak_ring_mean(edges, *FIG7)  # a bin holds the ring average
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
        fit_g2_peak(h, h[:5])
    with pytest.raises(ValueError, match="at least 4"):
        fit_g2_peak(h, g2_peak(h, *FIG7), h_max=0.25)
    with pytest.raises(ValueError, match="h_max"):
        fit_g2_peak(h, g2_peak(h, *FIG7), h_max=-1)


def _ring_truth(edges):
    """Ring averages of Eq. 18 (Fig. 7 parameters) by adaptive quadrature: independent of the
    fit's Gauss–Legendre rule."""
    from scipy.integrate import quad

    out = []
    for r0, r1 in zip(edges[:-1], edges[1:]):
        v, _ = quad(lambda r: 2 * np.pi * r * float(g2_peak(r, *FIG7)), r0, r1, epsabs=0, epsrel=1e-12)
        out.append(v / (np.pi * (r1 * r1 - r0 * r0)))
    return np.array(out)


def test_ring_mean_is_the_area_average_of_eq18_over_each_bin():
    edges = np.array([0.0, 0.01, 0.05, 0.1, 0.3, 0.5])
    np.testing.assert_allclose(g2_peak_ring_mean(edges, *FIG7), _ring_truth(edges), rtol=1e-9)
    with pytest.raises(ValueError, match="edges must be an increasing"):
        g2_peak_ring_mean([0.1, 0.0], *FIG7)


def _radial(counts, edges, density):
    ring = np.pi * (edges[1:] ** 2 - edges[:-1] ** 2)
    g = counts / (density * ring)
    err = g * np.sqrt(2.0 / np.maximum(counts, 1))  # ±h pairs: each unordered pair counted twice
    return G2(
        "polar",
        (edges, np.array([-np.pi, np.pi])),
        g[:, None],
        err[:, None],
        counts[:, None],
        g[None, :, None],
        np.array([3000]),
        ring[:, None],
    )


def test_h_xi_i_are_stable_under_halving_the_bins_where_the_centre_fit_is_biased():
    # Pair counts of a radial histogram (expectation ∝ the ring average of g2, Fig. 7's
    # parameters: ξ = 0.0595) on bins of 0.00625, merged into 0.0125, 0.025 and 0.05 — the
    # same data, bins halved three times; each unordered pair counted at ±h (counts even).
    rng = np.random.default_rng(7)
    fine = np.linspace(0, 0.5, 81)
    density = 2.0e5
    lam = density * np.pi * (fine[1:] ** 2 - fine[:-1] ** 2) * _ring_truth(fine) / 2
    pairs = rng.poisson(lam)
    truth = {"H": 45.352, "xi": 0.05950, "I": 2.1969}
    got = {}
    for merge in (1, 2, 4, 8):
        edges = fine[::merge]
        counts = 2 * pairs.reshape(-1, merge).sum(axis=1)
        s = fit_g2(_radial(counts, edges, density), h_max=0.5).summary()
        for k, v in truth.items():
            assert abs(s[k] - v) < 4 * s[k + "_err"], (merge, k, s[k], s[k + "_err"])
        got[merge] = s
    for k in truth:  # halving: the same values within the coarser fit's error
        for m in (1, 2, 4):
            assert abs(got[m][k] - got[2 * m][k]) < 2 * got[2 * m][k + "_err"], (k, m)
    # the old reading (Eq. 18 at the bin centres) on 0.05 bins (≈ ξ) is biased: this test detects it
    c = fit_g2(_radial(2 * pairs.reshape(-1, 8).sum(axis=1), fine[::8], density), h_max=0.5, model="centre")
    h, dh = c.H
    assert abs(h - truth["H"]) > 5 * dh, (h, dh)
    with pytest.raises(ValueError, match="model must be one of"):
        fit_g2(_radial(2 * pairs, fine, density), model="binned")
