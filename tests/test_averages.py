"""The study's one steady-state estimator (issue 21): the Flyvbjerg–Petersen ratio of sums
(forcespace.averages.ratio_block_average), and η, μ of a series from the simulator's summary and
from the rheology's steady state agreeing on one series."""

import numpy as np
import pytest

from forcespace.averages import block_average, ratio_block_average
from forcespace.rheology.steady import steady_state
from forcespace.trajectory import steady_state_summary


def test_ratio_with_equal_denominators_is_the_block_average_of_the_numerators():
    rng = np.random.default_rng(1)
    a = rng.normal(3.0, 1.0, 1000)
    r, e = ratio_block_average(a, np.full(a.size, 2.0))
    m, em = block_average(a)
    assert r == pytest.approx(m / 2.0, rel=1e-12) and e == pytest.approx(em / 2.0, rel=1e-12)


def test_ratio_of_sums_is_exact_for_any_sampling_and_its_error_follows_the_scatter():
    # a flow with γ̇(t) = 1 + 0.5 sin t sampled at random times: σ Δt/Δγ = σ T / Δγ exactly
    rng = np.random.default_rng(2)
    t = np.sort(rng.uniform(0, 200.0, 4001))
    g = t - 0.5 * np.cos(t)
    dt, dg = np.diff(t), np.diff(g)
    inv, err = ratio_block_average(dt, dg)
    assert inv == pytest.approx((t[-1] - t[0]) / (g[-1] - g[0]), rel=1e-12)
    assert np.isfinite(err) and err > 0  # (the oscillation's blocks scatter: correlated samples)
    # independent noise: the error is the standard error of the mean ratio
    x = rng.normal(1.0, 0.1, 4096)
    r, e = ratio_block_average(x, np.ones_like(x))
    assert e == pytest.approx(0.1 / 64, rel=0.25)


def test_too_few_samples_give_a_nan_error_and_an_empty_denominator_a_nan_ratio():
    r, e = ratio_block_average([1.0, 2.0, 3.0], [1.0, 1.0, 1.0])
    assert r == pytest.approx(2.0) and np.isnan(e)
    assert np.isnan(ratio_block_average([1.0], [0.0])[0])


def test_summary_and_rheology_give_one_eta_and_one_error_for_one_series():
    rng = np.random.default_rng(3)
    n = 600
    strain = np.cumsum(np.full(n, 0.01)) - 0.01
    rate = np.exp(rng.normal(0, 0.3, n))  # γ̇ per interval, η = σ/γ̇ fluctuating
    time = np.r_[0.0, np.cumsum(0.01 / rate[1:])]
    sxy = np.full(n, 5.0)
    p = 10.0 + rng.normal(0, 0.5, n)
    ts = {
        "strain": strain,
        "time": time,
        "shear_stress": sxy,
        "particle_pressure": p,
        "viscosity": 5.0 / rate,
        "shear_rate": rate,
        "mu": sxy / p,
    }
    s = steady_state_summary(ts, 1.0)
    ss = steady_state(ts, 5.0, transient=1.0)
    keep = strain >= 1.0
    exact = 5.0 * (time[keep][-1] - time[keep][0]) / (strain[keep][-1] - strain[keep][0])
    assert s["viscosity"] == pytest.approx(exact, rel=1e-12) and ss.eta == pytest.approx(exact, rel=1e-12)
    assert s["viscosity_err"] == pytest.approx(ss.eta_err, rel=1e-12) and s["viscosity_err"] > 0
    assert s["mu"] == pytest.approx(ss.mu, rel=1e-12) and s["mu_err"] == pytest.approx(ss.mu_err, rel=1e-12)
    assert s["mu"] == pytest.approx(np.sum(sxy[keep]) / np.sum(p[keep]), rel=1e-12)
