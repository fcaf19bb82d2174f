"""The vertex-gas engine through the Python API: box convention, reproducibility, incremental
energy, the ideal-gas Gamma law, Ctrl-C, bad input."""

import os
import signal
import threading

import numpy as np
import pytest

from forcespace.potential import PairPotential
from forcespace.vertexgas import VertexGas, box_area, gamma_box, mu_of_area


def tiling_gamma_from_stress(L, stress):
    """Γ of a square real-space box of side L per docs/conventions.md: with the virial
    Σ = −L² σ (σ tension-positive), Δh(R) = [R_x (Σ_yx, Σ_yy) − R_y (Σ_xx, Σ_xy)] / L²."""
    virial = -L * L * np.asarray(stress, float)
    out = np.empty((2, 2))
    for col, (rx, ry) in enumerate([(L, 0.0), (0.0, L)]):
        out[:, col] = (rx * virial[1, :] - ry * virial[0, :]) / (L * L)
    return out


def test_box_equals_the_tiling_box_at_mu_obs():
    P, sxy, L = 0.8, 0.27, 31.0  # N1 = 0: σ_xx = σ_yy = −P
    g_t = tiling_gamma_from_stress(L, [[-P, sxy], [sxy, -P]])
    sigma_f = 0.5 * (g_t[1, 1] - g_t[0, 0])
    n1 = g_t[1, 0] + g_t[0, 1]
    script_p = g_t[1, 0] - g_t[0, 1]
    assert abs(n1) < 1e-12 and script_p > 0
    mu_obs = 2 * sigma_f / script_p
    np.testing.assert_allclose(gamma_box(mu_obs, sigma_f), g_t, rtol=1e-12, atol=1e-12)
    g = gamma_box(0.3)
    np.testing.assert_allclose(g[:, 0], [-15, 50])  # Γx = (−σ, σ/μ)
    np.testing.assert_allclose(g[:, 1], [-50, 15])  # Γy = (−σ/μ, σ)
    assert abs(abs(np.linalg.det(g)) - 2275.0) < 1e-9
    assert abs(box_area(0.3) - 2275.0) < 1e-9 and abs(mu_of_area(2275.0) - 0.3) < 1e-12


def soft():
    return PairPotential.anisotropic_gaussian(2.0, 0.9, 0.35, 0.4, 3.0, h_hc=0.02, h_co=2.0)


def test_same_seed_same_run_for_any_thread_count_and_incremental_energy():
    runs = []
    for threads in (1, 2, 2):
        gas = VertexGas(soft(), 0.4, 400, seed=3, threads=threads, step=0.05)
        tr = gas.run(60, sample_every=5, progress=False)
        runs.append((tr.energy, tr.mu, gas.scaled, gas.energy, gas.full_energy()))
    for r in runs[1:]:
        for a, b in zip(runs[0], r):
            np.testing.assert_array_equal(a, b)
    e, full = runs[0][3], runs[0][4]
    assert abs(e - full) <= 1e-9 * abs(full)
    other = VertexGas(soft(), 0.4, 400, seed=4, step=0.05).run(60, sample_every=5, progress=False)
    assert not np.array_equal(other.energy, runs[0][0])


def test_ideal_gas_area_follows_the_gamma_law():
    nv, f = 3, 1.0 / 1000.0
    gas = VertexGas(PairPotential.ideal(), 0.5, nv, pressure=f, box_every=1, box_step=0.1, mode="sequential", seed=2)
    gas.run(1000, sample_every=1000, tune=True, progress=False)
    a = gas.run(60000, progress=False).area
    k, rate = nv + 1, nv * f
    b = a.reshape(30, -1)
    for stat, exact in ((b.mean(1), k / rate), ((b**2).mean(1), k * (k + 1) / rate**2)):
        m, e = stat.mean(), stat.std(ddof=1) / np.sqrt(len(stat))
        assert abs(m - exact) < 4 * e, (m, e, exact)
        assert e < 0.03 * exact


def test_ctrl_c_stops_cleanly_and_keeps_the_samples():
    gas = VertexGas(soft(), 0.3, 3000, seed=1, threads=1, step=0.05)
    timer = threading.Timer(0.5, lambda: os.kill(os.getpid(), signal.SIGINT))
    timer.start()
    with pytest.raises(KeyboardInterrupt):
        gas.run(10**6, sample_every=1, progress=False)
    timer.cancel()
    tr = gas.trace
    assert tr.interrupted and 0 < len(tr.energy) < 10**6
    assert abs(gas.energy - gas.full_energy()) <= 1e-9 * abs(gas.full_energy())


def test_bad_input_is_a_value_error_naming_the_parameter():
    pot = soft()
    for kwargs, word in [
        (dict(mu=1.0, n_vertices=10), "mu"),
        (dict(mu=0.3, n_vertices=1), "n_vertices"),
        (dict(mu=0.3, n_vertices=10, mode="x"), "mode"),
        (dict(mu=0.3, n_vertices=10, threads=0), "threads"),
        (dict(mu=0.3, n_vertices=10, lam=1.5), "lambda"),
        (dict(mu=0.3, n_vertices=10, pressure=-1), "pressure"),
    ]:
        with pytest.raises(ValueError, match=word):
            VertexGas(pot, **kwargs)
    with pytest.raises(ValueError, match="range"):
        VertexGas(PairPotential.gaussian(1.0, 1.0, 30.0), 0.3, 10)
    with pytest.raises(ValueError, match="s"):
        VertexGas(pot, 0.3, s=np.full((5, 2), np.nan))
