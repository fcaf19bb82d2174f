"""Reading (b) of issue 22: the potential from non-bonded vertex pairs only, and the paper's μ
grid [0.15, 0.85] with the potential's full range (the box grown, not the grid clipped)."""

import numpy as np
import pytest
from tiling_networks import delaunay_network

from forcespace import io
from forcespace.cell import Cell
from forcespace.config import load_config
from forcespace.correlation import bonded_pair_counts, g2
from forcespace.forcebox import gamma_box, paper_mu_grid
from forcespace.potential import PairPotential
from forcespace.store import read_potential, write_potential
from forcespace.tiling import tile


def _tilings():
    out = []
    for seed in (1, 2, 4):
        res = delaunay_network(120, seed=seed, lx=12.0, ly=12.0, gamma=np.array([[-4.0, -9.0], [9.0, 4.0]]))
        if res is not None:
            out.append(tile(res[0], force_unit="F0"))
    assert len(out) >= 2
    return out


def _bond_vectors(t):
    """The force of one edge per pair of adjacent faces, minimum-imaged in the force box (Cell):
    for a balanced network the separation of two faces sharing edge c is that edge's force
    (h_R − h_L + Γ m_c = f_c)."""
    ef = np.sort(t.edge_faces, axis=1)
    _, first = np.unique(ef, axis=0, return_index=True)
    first = first[ef[first, 0] != ef[first, 1]]
    return Cell.from_gamma(t.gamma).minimum_image(t.edge_forces[first])[0]


def _force_histogram(t, h_max, bins):
    """±(bond vectors) binned on the Cartesian grid [−h_max, h_max)²."""
    f = _bond_vectors(t)
    e = np.linspace(-h_max, h_max, bins + 1)
    d = np.vstack([f, -f])
    return np.histogram2d(d[:, 0], d[:, 1], bins=[e, e])[0]


def test_bonded_pairs_are_the_edge_forces_and_non_bonded_g2_is_the_rest():
    tilings = _tilings()
    h_max, bins = 2.0, 40
    for t in tilings:
        np.testing.assert_array_equal(bonded_pair_counts(t, h_max=h_max, bins=bins), _force_histogram(t, h_max, bins))
    full = g2(tilings, grid="cartesian", h_max=h_max, bins=bins)
    nb = g2(tilings, grid="cartesian", h_max=h_max, bins=bins, pairs="non-bonded")
    assert (full.pairs, nb.pairs) == ("all", "non-bonded")
    bonded = sum(bonded_pair_counts(t, h_max=h_max, bins=bins) for t in tilings)
    np.testing.assert_array_equal(full.counts - nb.counts, bonded)
    # same normalisation A/(N_v(N_v − 1)): g2 − g2_nb is the bonded part, g2_nb = g2 in every
    # bin that no bond vector reaches
    free = bonded == 0
    assert free.any() and (~free).any()
    np.testing.assert_array_equal(nb.g2[free], full.g2[free])
    assert np.all(nb.g2[~free] < full.g2[~free])
    assert np.all(nb.g2 <= full.g2 + 1e-15)
    # polar grid: the same subtraction
    rad_full = g2(tilings, grid="polar", h_max=h_max, bins=20, n_theta=6)
    rad_nb = g2(tilings, grid="polar", h_max=h_max, bins=20, n_theta=6, pairs="non-bonded")
    rb = sum(bonded_pair_counts(t, grid="polar", h_max=h_max, bins=20, n_theta=6) for t in tilings)
    np.testing.assert_array_equal(rad_full.counts - rad_nb.counts, rb)
    assert rb.sum() == sum(2 * int(np.sum(np.linalg.norm(_bond_vectors(t), axis=1) < h_max)) for t in tilings)
    with pytest.raises(ValueError, match="Tilings"):
        g2([(t.heights, t.gamma) for t in tilings], h_max=h_max, bins=bins, pairs="non-bonded")
    with pytest.raises(ValueError, match="pairs"):
        g2(tilings, h_max=h_max, bins=bins, pairs="bonded")


def test_non_bonded_potential_is_recorded_and_has_no_bonded_well(tmp_path):
    tilings = _tilings()
    full = g2(tilings, grid="cartesian", h_max=2.0, bins=40)
    nb = g2(tilings, grid="cartesian", h_max=2.0, bins=40, pairs="non-bonded")
    p_full, p_nb = PairPotential.from_g2(full), PairPotential.from_g2(nb)
    assert p_full.description["g2_pairs"] == "all" and p_nb.description["g2_pairs"] == "non-bonded"
    # V2 = −ln g2: leaving the bonded pairs out can only raise V2 (fewer pairs, same norm.)
    v_full, v_nb = p_full.table[2], p_nb.table[2]
    assert np.all(v_nb >= v_full - 1e-12) and np.any(v_nb > v_full + 0.1)
    with pytest.raises(ValueError, match="non-bonded"):
        PairPotential.from_g2(full, pairs="non-bonded")
    path = tmp_path / "p.h5"
    with io.open_results(path, "w") as f:
        write_potential(f.create_group("potential"), p_nb)
    with io.open_results(path) as f:
        back = read_potential(f["potential"])
    assert back.description["g2_pairs"] == "non-bonded"
    h = np.array([[0.3, 0.1], [1.0, -0.5]])
    np.testing.assert_array_equal(back(h), p_nb(h))


@pytest.mark.parametrize(("range_h", "sigma"), [(3.0, 10.0), (3.0, 40.0), (14.0, 15.0)])
def test_paper_mu_grid_is_not_clipped_and_the_box_is_the_smallest_that_fits(range_h, sigma):
    mus, s = paper_mu_grid(range_h, sigma, n_mu=15)
    assert mus[0] == pytest.approx(0.15) and mus[-1] == pytest.approx(0.85) and len(mus) == 15
    assert s >= sigma
    assert all(Cell.from_gamma(gamma_box(m, s)).max_cutoff >= range_h for m in mus)
    if s > sigma:  # grown: a slightly smaller box would not hold the range at μ = 0.85
        assert Cell.from_gamma(gamma_box(0.85, 0.999 * s)).max_cutoff < range_h


def test_config_selects_pairs_range_and_grid_and_presets_keep_today():
    for preset in ("smoke", "quick", "reference"):
        cfg = load_config(preset=preset)
        assert (cfg.potential.pairs, cfg.potential.range, cfg.montecarlo.mu_grid) == ("all", 0.0, "config")
    cfg = load_config(
        preset="quick",
        overrides={"potential": {"pairs": "non-bonded", "range": 3.0}, "montecarlo": {"mu_grid": "paper"}},
    )
    assert (cfg.potential.pairs, cfg.potential.range, cfg.montecarlo.mu_grid) == ("non-bonded", 3.0, "paper")
    with pytest.raises(ValueError, match="potential.pairs"):
        load_config(preset="quick", overrides={"potential": {"pairs": "bonded"}})
    with pytest.raises(ValueError, match="montecarlo.mu_grid"):
        load_config(preset="quick", overrides={"montecarlo": {"mu_grid": "clipped"}})


def test_pipeline_runs_readings_a_and_b_with_the_paper_grid_and_records_them(tmp_path):
    from forcespace import cli, store

    out = tmp_path / "out"
    toml = tmp_path / "ab.toml"
    toml.write_text(
        '[study]\nphi = [0.76]\nsigma = [1.0]\n[tiling]\nsnapshots = 3\nedges = "contact+repulsion"\n'
        '[potential]\npairs = "non-bonded"\nrange = 3.0\nn_boot = 0\n'
        '[montecarlo]\nn_vertices = 32\nsweeps = 40\nn_mc = 50\nn_mu = 5\nmu_grid = "paper"\n'
        "[live]\nstrain = 0.0\n[execution]\nworkers = 1\nplots = false\n",
        encoding="utf-8",
    )
    assert cli.main(["pipeline", "--preset", "quick", "--config", str(toml), "--out", str(out)]) == 0
    with io.open_results(out / "results.h5", "r") as f:
        pt = io.point_group(f, 0.76, 1.0)
        tilings = store.read_tilings(io.stage_group(pt, "tiling"))
        pg = io.stage_group(pt, "potential")
        pot = store.read_potential(pg)
        g_nb = store.read_g2(pg["g2_nonbonded"])
        th = store.read_theory(io.stage_group(pt, "theory"))
    assert len(tilings) == 3 and all(t.edge_set == "contact+repulsion" for t in tilings)
    assert 250 < np.mean([t.n_vertices for t in tilings]) < 450  # the contact + repulsion network
    assert pot.description["g2_pairs"] == "non-bonded" and g_nb.pairs == "non-bonded"
    assert pot.range == pytest.approx(3.0)
    # the non-bonded g2 is the all-pair g2 of the same tilings less their bonded pairs
    full = g2(tilings, grid="cartesian", h_max=float(g_nb.edges[0][-1]), bins=len(g_nb.edges[0]) - 1)
    np.testing.assert_array_equal(
        full.counts - g_nb.counts,
        sum(bonded_pair_counts(t, h_max=float(g_nb.edges[0][-1]), bins=len(g_nb.edges[0]) - 1) for t in tilings),
    )
    s = th.summary
    assert s["mu_grid"] == "paper" and s["sigma_box"] >= 15.0
    mus = np.asarray(th.mu_grid)
    np.testing.assert_allclose(mus, np.linspace(0.15, 0.85, 5))
    assert s["n_vertices_eq28"] == round(32 * (s["sigma_box"] / 15.0) ** 2)
