"""ε(μ, N_v) estimators, F(μ) and the theory's μ against exact values and the direct NPT run."""

import os

import numpy as np
import pytest

from forcespace import Cell
from forcespace import freeenergy as fe
from forcespace.potential import PairPotential
from forcespace.vertexgas import VertexGas, box_area, gamma_box


def pot():
    return PairPotential.anisotropic_gaussian(-2.5, 1.6, 0.7, 0.5, 4.0, h_hc=0.05, h_co=3.5)


def eps_two_vertices_quadrature(p, mu, n=700):
    r = p.range
    c = -r + (np.arange(n) + 0.5) * 2 * r / n
    X, Y = np.meshgrid(c, c, indexing="ij")
    h = np.column_stack([X.ravel(), Y.ravel()])
    inside = np.hypot(h[:, 0], h[:, 1]) < r
    i = np.sum(np.expm1(-p(h[inside]))) * (2 * r / n) ** 2
    return -np.log1p(i / box_area(mu))


def test_two_vertices_both_estimators_match_the_quadrature_of_eq26():
    p = pot()
    mus = np.array([0.5, 0.7])
    exact = np.array([eps_two_vertices_quadrature(p, m) for m in mus])
    e28 = fe.epsilon_uniform(p, mus, 2, n_mc=100_000, threads=2, progress=False)
    assert np.all(np.abs(exact) > 10 * e28.err)
    assert np.all(np.abs(e28.eps - exact) < 4 * e28.err), (e28.eps, e28.err, exact)
    bar = fe.epsilon_staged(
        p,
        mus,
        2,
        lambdas=[0, 0.25, 0.5, 1.0],
        n_equil=1000,
        n_samples=20_000,
        thin=2,
        step=0.5,
        mode="sequential",
        threads=2,
        progress=False,
    )
    assert np.all(np.abs(bar.eps - exact) < 4 * bar.err), (bar.eps, bar.err, exact)
    ch, conv = e28.convergence
    assert conv.shape == (2, len(ch)) and conv[0, -1] == pytest.approx(e28.eps[0])


def test_free_energy_gives_the_mean_mu_of_the_direct_npt_run():
    # N_v = 6, weak attraction: Eq. 28 is reliable; ⟨μ⟩ under e^{−F} must equal the NPT ⟨μ⟩.
    # (With a strong attraction, amplitude −2.5, the uniform configurations of Eq. 28 miss the
    # bound clusters and F's ⟨μ⟩ is off by 0.15: the paper's estimator breaking down.)
    p = PairPotential.gaussian(-1.5, 1.2, 3.0)
    nv, f = 6, 1.0 / 900.0
    # The NPT box cannot shrink below 2·range (a hard wall at μ_wall): the grid ends there too.
    lo, hi = 0.5, 0.99
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if Cell.from_gamma(gamma_box(mid)).max_cutoff >= p.range else (lo, mid)
    mus = np.linspace(0.12, lo, 40)
    scan = fe.epsilon_uniform(p, mus, nv, n_mc=20_000, threads=2, progress=False)
    F = fe.free_energy(mus, scan.eps, nv, f)
    th = fe.mu_from_free_energy(mus, F, scan.err)
    gas = VertexGas(p, 0.5, nv, pressure=f, box_every=1, box_step=0.05, step=0.6, mode="sequential", seed=1)
    gas.run(2000, sample_every=2000, tune=True, progress=False)
    tr = gas.run(100_000, progress=False)
    b = tr.mu.reshape(25, -1).mean(1)
    m, e = b.mean(), b.std(ddof=1) / 5
    outside = np.mean((tr.mu < mus[0]) | (tr.mu > mus[-1]))
    assert outside < 2e-3, f"the μ grid must cover the NPT samples ({outside:.2%} outside)"
    tol = 4 * np.hypot(e, th.mu_mean_err) + 0.002  # + trapezoid error of the grid
    assert abs(th.mu_mean - m) < tol, (th, m, e)
    ideal = fe.mu_from_free_energy(mus, fe.free_energy(mus, np.zeros_like(mus), nv, f)).mu_mean
    assert abs(ideal - m) > 6 * e, "the NPT run does not resolve the interaction's effect on ⟨μ⟩"


def test_scaling_collapse_and_extrapolation_of_eq27():
    mus = np.array([0.3, 0.4])
    scans = [
        fe.EpsilonScan(mus, n, 2e-6 * n**3 * np.array([1.0, 2.0]), 1e-3 * np.ones(2), "bar", {}) for n in (512, 1024)
    ]
    col = fe.scaling_collapse(scans)
    np.testing.assert_allclose(col[512][1], col[1024][1])
    eps, err = fe.extrapolate(scans, 3000)
    np.testing.assert_allclose(eps, 2e-6 * 3000**3 * np.array([1.0, 2.0]))
    assert np.all(err > 0)


def test_bad_input():
    p = pot()
    with pytest.raises(ValueError, match="mu"):
        fe.epsilon_uniform(p, [0.5, 1.2], 10, progress=False)
    with pytest.raises(ValueError, match="n_vertices"):
        fe.epsilon_uniform(p, [0.5], 1, progress=False)
    with pytest.raises(ValueError, match="lambdas"):
        fe.epsilon_staged(p, [0.5], 4, lambdas=[0.2, 1.0], progress=False)
    with pytest.raises(ValueError, match="join"):
        fe.epsilon_staged(p, [0.5], 4, join="x", progress=False)


def test_results_file_stages_and_pictures_round_trip(tmp_path):
    from forcespace import io, store
    from forcespace.plots import montecarlo as pm
    from forcespace.store import write_potential

    p = PairPotential.gaussian(1.0, 1.0, 3.0)
    mus = np.array([0.3, 0.4, 0.5])
    scan = fe.epsilon_uniform(p, mus, 8, n_mc=500, progress=False)
    F = fe.free_energy(mus, scan.eps, 8, 1e-3)
    th = fe.mu_from_free_energy(mus, F, scan.err, n_draws=20)
    x = np.linspace(-1, 1, 11)
    tab = PairPotential.from_table(x, x, np.zeros((11, 11)))
    path = tmp_path / "r.h5"
    with io.open_results(path, "w") as f:
        pt = io.point_group(f, 0.76, 10.0, create=True)
        write_potential(io.stage_group(pt, "potential", create=True), tab)
        store.write_montecarlo(io.stage_group(pt, "montecarlo", create=True), scan)
        store.write_free_energy(io.stage_group(pt, "theory", create=True), mus, F, th, 8, 1e-3)
    with io.open_results(path, "r") as f:
        pt = io.point_group(f, 0.76, 10.0)
        eps, units = io.read_array(pt["montecarlo"]["eps_eq28_nv8"], "eps")
        np.testing.assert_array_equal(eps, scan.eps)
        assert units == "1"
        assert io.read_attrs(pt["theory"])["mu_min"] == th.mu_min
        np.testing.assert_array_equal(io.read_array(pt["potential"], "v2")[0], np.zeros((11, 11)))
    out = pm.save_figure(pm.plot_free_energy(mus, F, th), tmp_path / "F.png")
    assert os.path.getsize(out) > 1000
    pm.save_figure(pm.plot_collapse([scan]), tmp_path / "c.png")
    pm.save_figure(pm.plot_convergence(scan), tmp_path / "n.png")
