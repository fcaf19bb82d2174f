"""The edge set as a choice of the tiling (issue 22, reading (a)): "all" | "contact+repulsion" |
{"threshold": F}. On a balanced network whose pairs carry contact, repulsion-only and
lubrication-only forces, each edge set tiles exactly the stress of its own forces (Γ = Γ of
Σ_c r_c ⊗ f_c of the tiled edges), and the difference between two edge sets is the Γ of the
forces one leaves out. The choice is recorded with the tiling and selectable in the config."""

import lfdem_sample
import numpy as np
import pytest
from tiling_networks import delaunay_network

from forcespace import Snapshot, io
from forcespace.config import ConfigError, load_config
from forcespace.store import read_tiling, write_tiling
from forcespace.tiling import edge_set_label, gamma_from_virial, tile

N_S = 8  # lubrication-only pairs (no contact or repulsion force)
N_T = 8  # repulsion pairs whose lubrication cancels the repulsion (total force 0)


def _forces(t0, heights, gamma):
    """Pair forces h_R − h_L + Γ m_c of face heights and a lattice Γ on the network of t0."""
    fl, fr = t0.edge_faces[:, 0], t0.edge_faces[:, 1]
    return heights[fr] - heights[fl] + t0.edge_winding @ gamma.T


def _mixed_network(seed=3):
    """A balanced Delaunay network whose pairs carry (i) contact (normal + tangential) and
    lubrication, (ii) repulsion and lubrication, (S) lubrication only, (T) repulsion with an
    equal and opposite lubrication force. The contact + repulsion forces derive from face
    heights H1 merged across the S pairs (so they vanish there) and Γ1; the total from heights
    Htot merged across the T pairs and Γtot. Returns the snapshot, Γ1, Γtot and the S, T masks."""
    rng = np.random.default_rng(seed)
    snap0, _, _ = delaunay_network(60, seed=seed, strain=0.0)
    t0 = tile(snap0, force_unit="F0")
    ne, nv = t0.n_edges, t0.n_vertices
    used = np.zeros(nv, dtype=bool)
    s_mask, t_mask = np.zeros(ne, bool), np.zeros(ne, bool)
    for e in rng.permutation(ne):
        a, b = t0.edge_faces[e]
        if a == b or used[a] or used[b] or np.any(t0.edge_winding[e] != 0):
            continue
        if s_mask.sum() < N_S:
            s_mask[e] = True
        elif t_mask.sum() < N_T:
            t_mask[e] = True
        else:
            break
        used[[a, b]] = True
    assert s_mask.sum() == N_S and t_mask.sum() == N_T

    def merged(mask):
        h = rng.normal(size=(nv, 2))
        for e in np.flatnonzero(mask):
            a, b = t0.edge_faces[e]
            h[b] = h[a]
        return h

    g1, gtot = rng.normal(size=(2, 2)) * 3.0, rng.normal(size=(2, 2)) * 3.0
    f_cr = _forces(t0, merged(s_mask), g1)
    f_tot = _forces(t0, merged(t_mask), gtot)
    assert np.all(f_cr[s_mask] == 0) and np.all(f_tot[t_mask] == 0)
    f_lub = f_tot - f_cr
    repulsion_only = t_mask | ((rng.random(ne) < 0.5) & ~s_mask)
    contact = ~repulsion_only & ~s_mask
    kinds = {
        "contact_normal": np.where(contact[:, None], 0.7 * f_cr, 0.0),
        "contact_tangential": np.where(contact[:, None], 0.3 * f_cr, 0.0),
        "repulsion": np.where(repulsion_only[:, None], f_cr, 0.0),
        "lubrication": f_lub,
    }
    snap = Snapshot.from_arrays(snap0.positions, snap0.radii, snap0.cell_matrix, t0.edges, kinds)
    # every pair outside S (T) is above the thresholds, so exactly S (T) is left out
    mag_cr = np.linalg.norm(f_cr, axis=1)
    assert mag_cr[~s_mask].min() > 0.01 * mag_cr.mean()
    mag = np.linalg.norm(f_tot, axis=1)
    assert mag[~t_mask].min() > 0.01 * mag.mean()
    return snap, t0, g1, gtot, s_mask, t_mask


def _virial(snap, mask, kinds=None):
    return snap.pair_vectors()[mask].T @ snap.total_force(kinds)[mask]


def test_each_edge_set_tiles_exactly_the_stress_of_its_own_forces():
    snap, t0, g1, gtot, s_mask, t_mask = _mixed_network()
    ne, nv, m = t0.n_edges, t0.n_vertices, snap.cell_matrix
    everything = np.ones(ne, dtype=bool)
    cr = ["contact_normal", "contact_tangential", "repulsion"]

    t_all = tile(snap, edges="all", force_unit="F0")
    assert (t_all.edge_set, t_all.n_edges, t_all.n_vertices) == ("all", ne, nv)
    np.testing.assert_allclose(t_all.gamma, gtot, atol=1e-10)
    np.testing.assert_allclose(t_all.gamma, gamma_from_virial(_virial(snap, everything), m), atol=1e-10)

    t_cr = tile(snap, edges="contact+repulsion", force_unit="F0")
    # the S pairs (lubrication only) are not edges: their two faces merge into one vertex
    assert (t_cr.edge_set, t_cr.n_edges, t_cr.n_vertices, t_cr.n_particles) == (
        "contact+repulsion",
        ne - N_S,
        nv - N_S,
        snap.n_particles,
    )
    assert not np.isin(t_cr.edge_index, np.flatnonzero(s_mask)).any()
    np.testing.assert_allclose(t_cr.gamma, g1, atol=1e-10)
    np.testing.assert_allclose(t_cr.gamma, gamma_from_virial(_virial(snap, everything, cr), m), atol=1e-10)
    np.testing.assert_allclose(t_cr.residual, 0, atol=1e-10)
    # what the contact + repulsion tiling leaves out is exactly the lubrication stress
    lub = gamma_from_virial(_virial(snap, everything, ["lubrication"]), m)
    np.testing.assert_allclose(t_all.gamma - t_cr.gamma, lub, atol=1e-10)

    t_th = tile(snap, edges={"threshold": 0.01}, force_unit="F0")
    assert (t_th.edge_set, t_th.n_edges, t_th.n_vertices) == ("threshold=0.01", ne - N_T, nv - N_T)
    np.testing.assert_allclose(t_th.gamma, gtot, atol=1e-10)
    np.testing.assert_allclose(t_th.gamma, gamma_from_virial(_virial(snap, ~t_mask), m), atol=1e-10)
    # the derived μ is the μ of the tiled forces' stress in each case
    for t in (t_all, t_cr, t_th):
        assert t.mu == pytest.approx(t.mu_stress, rel=1e-9)


def test_edge_set_labels_and_bad_input():
    assert edge_set_label("all") == "all"
    assert edge_set_label({"threshold": 0.05}) == "threshold=0.05"
    assert edge_set_label("threshold=0.05") == "threshold=0.05"
    for bad in ("contacts", {"threshold": -1}, {"threshold": "x"}, {"thresh": 0.1}, 3):
        with pytest.raises(ValueError, match="edges"):
            edge_set_label(bad)
    snap = lfdem_sample.load(0)
    with pytest.raises(ValueError, match="not both"):
        tile(snap, edges="all", kinds=["repulsion"])


def test_lfdem_contact_repulsion_edges_are_the_spec_network_and_are_recorded(tmp_path):
    # spec §1: contact + repulsion above 1 % of the mean: N_v ≈ 330–380, σ_F ≈ 7.2 at
    # N = 500 (against N_v ≈ 715, σ_F ≈ 10 with every interacting pair)
    snap = lfdem_sample.load(1)
    t = tile(snap, edges="contact+repulsion")
    t_all = tile(snap)
    assert 330 <= t.n_vertices <= 380 and t_all.n_vertices > 700
    assert 7.0 < t.sigma < 7.4 < 9.5 < t_all.sigma
    # the tiled forces exclude lubrication: the edges carry the contact + repulsion force only
    f = snap.total_force(["contact_normal", "contact_tangential", "repulsion"])[t.edge_index]
    np.testing.assert_allclose(t.edge_forces * t.force_unit, f, rtol=1e-12)
    path = tmp_path / "r.h5"
    with io.open_results(path, "w") as fh:
        stage = io.stage_group(io.point_group(fh, 0.78, 10.0, create=True), "tiling", create=True)
        write_tiling(stage, t)
    with io.open_results(path) as fh:
        g = io.stage_group(io.point_group(fh, 0.78, 10.0), "tiling")["0000"]
        assert io.read_attrs(g)["edges"] == "contact+repulsion"
        back = read_tiling(g)
    assert back.edge_set == "contact+repulsion" and back.summary() == t.summary()


def test_config_selects_the_edge_set_and_the_presets_keep_all():
    for preset in ("smoke", "quick", "reference"):
        assert load_config(preset=preset).tiling.edges == "all"
    assert load_config(preset="quick", overrides={"tiling": {"edges": "contact+repulsion"}}).tiling.edges == (
        "contact+repulsion"
    )
    assert (
        load_config(preset="quick", overrides={"tiling": {"edges": {"threshold": 0.02}}}).tiling.edges
        == "threshold=0.02"
    )
    with pytest.raises(ConfigError, match="tiling.edges"):
        load_config(preset="quick", overrides={"tiling": {"edges": "contacts"}})
    with pytest.raises(ConfigError, match="tiling.kinds"):
        load_config(preset="quick", overrides={"tiling": {"edges": "contact+repulsion", "kinds": ["repulsion"]}})
