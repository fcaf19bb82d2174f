"""Force tilings of constructed networks: exact cases, recovered heights and Γ, the virial,
tile areas, and least squares on unbalanced networks (issue 4, tests (a)–(e))."""

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st
from tiling_networks import delaunay_network, triangular_lattice

from forcespace import Snapshot
from forcespace.tiling import gamma_from_virial, tile


def _virial(snap):
    """Σ_ab = Σ_c r_a f_b of all the snapshot's pairs (independent of the tiling code)."""
    return snap.pair_vectors().T @ snap.total_force()


def _same_point_sets(a, b, tol):
    a, b = np.asarray(a), np.asarray(b)
    if a.shape != b.shape:
        return False
    d = np.linalg.norm(a[:, None, :] - b[None, :, :], axis=2)
    return bool(np.all(d.min(axis=1) < tol) and np.all(d.min(axis=0) < tol))


# (a) ---------------------------------------------------------------------------------------
@pytest.mark.parametrize("fmag", [1.0, 2.5])
def test_triangular_lattice_with_equal_forces_tiles_as_a_honeycomb_of_side_f(fmag):
    snap = triangular_lattice(6, 8, fmag)
    t = tile(snap, force_unit="F0")
    n = snap.n_particles
    assert t.n_edges == 3 * n and t.n_vertices == 2 * n and t.euler_ok
    for poly in t.tiles:
        assert poly.shape == (6, 2)
        sides = np.linalg.norm(np.roll(poly, -1, axis=0) - poly, axis=1)
        np.testing.assert_allclose(sides, fmag, rtol=1e-12)
        # a regular hexagon: every vertex at distance |f| from the centre
        np.testing.assert_allclose(np.linalg.norm(poly - poly.mean(axis=0), axis=1), fmag, rtol=1e-12)
    np.testing.assert_allclose(t.tile_areas, 1.5 * np.sqrt(3) * fmag**2, rtol=1e-12)
    np.testing.assert_allclose(t.residual, 0, atol=1e-12 * fmag)
    # isotropic stress: σ = 𝒩1 = 0, μ = 0
    assert abs(t.sigma) < 1e-12 * fmag and abs(t.n1) < 1e-12 * fmag * n
    assert t.p > 0


def test_mean_force_unit_scales_the_honeycomb_to_unit_side():
    t = tile(triangular_lattice(6, 6, 3.7))
    assert t.force_unit == pytest.approx(3.7)
    np.testing.assert_allclose(np.linalg.norm(t.edge_forces, axis=1), 1.0, rtol=1e-12)
    sides = np.linalg.norm(np.diff(t.tiles[0], axis=0), axis=1)
    np.testing.assert_allclose(sides, 1.0, rtol=1e-12)


# (b), (c), (d) on random periodic Delaunay networks -----------------------------------------
def _check_balanced(res):
    snap, gamma, around = res
    t = tile(snap, force_unit="F0")
    assert t.euler_ok and len(t.removed) == 0
    scale = np.abs(gamma).max() + 1.0
    # (b) Γ exactly, heights up to one translation
    np.testing.assert_allclose(t.gamma, gamma, atol=1e-10 * scale)
    shift = t.tiles[0].mean(axis=0) - around[0].mean(axis=0)
    for i in range(snap.n_particles):
        assert _same_point_sets(t.tiles[i] - shift, around[i], 1e-9 * scale), i
    np.testing.assert_allclose(t.residual, 0, atol=1e-10 * scale)
    np.testing.assert_allclose(t.imbalance, 0, atol=1e-10 * scale)
    # (c) Γ from the heights reproduces the virial Σ r ⊗ f (docs/conventions.md formula)
    np.testing.assert_allclose(gamma_from_virial(_virial(snap), snap.cell_matrix), t.gamma, atol=1e-10 * scale)
    # and back: (Σ_yx, Σ_yy) = Ly Γx, (Σ_xx, Σ_xy) = Δ Γx − Lx Γy for a Lees–Edwards cell
    lx, delta, ly = snap.cell_matrix[0, 0], snap.cell_matrix[0, 1], snap.cell_matrix[1, 1]
    s = _virial(snap)
    np.testing.assert_allclose(s[1], ly * t.gamma[:, 0], atol=1e-9 * scale * ly)
    np.testing.assert_allclose(s[0], delta * t.gamma[:, 0] - lx * t.gamma[:, 1], atol=1e-9 * scale * lx)
    # (d) signed tile areas sum to det Γ (|Γx × Γy| in absolute value)
    assert t.tile_areas.sum() == pytest.approx(np.linalg.det(t.gamma), rel=1e-9, abs=1e-9 * scale**2)
    return t


@pytest.mark.parametrize("strain", [0.0, 0.37, 0.8])
def test_random_delaunay_network_recovers_heights_and_gamma(strain):
    res = delaunay_network(60, seed=11, strain=strain, lx=12.0, ly=9.0)
    assert res is not None
    _check_balanced(res)


@settings(max_examples=12, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    n=st.integers(25, 70),
    seed=st.integers(0, 2**31 - 1),
    strain=st.floats(0.0, 1.0),
    aspect=st.floats(0.6, 1.6),
)
def test_property_delaunay_networks_in_sheared_cells(n, seed, strain, aspect):
    res = delaunay_network(n, seed=seed, strain=strain, lx=10.0 * aspect, ly=10.0 / aspect)
    assume(res is not None)
    _check_balanced(res)


def test_derived_quantities_follow_the_stress_of_the_edges():
    # Balanced, square unsheared box (docs/conventions.md): with the tension-positive stress
    # σ = −Σ/L², σ_F = L σ_xy, 𝒩1 = L (σ_xx − σ_yy), 𝒫 = 2 L P; μ of Eq. 14 = τ/2P.
    res = delaunay_network(50, seed=5, strain=0.0, lx=10.0, ly=10.0, gamma=np.array([[0.4, 3.0], [-2.5, -0.3]]))
    snap, gamma, _ = res
    t = tile(snap, force_unit="F0")
    st_ = -_virial(snap) / 100.0
    assert t.sigma == pytest.approx(10 * 0.5 * (st_[0, 1] + st_[1, 0]), rel=1e-10)
    assert t.n1 == pytest.approx(10 * (st_[0, 0] - st_[1, 1]), rel=1e-10)
    assert t.p == pytest.approx(-10 * (st_[0, 0] + st_[1, 1]), rel=1e-10)
    np.testing.assert_allclose(t.stress, st_, rtol=1e-12)
    assert t.mu == pytest.approx(t.mu_stress, rel=1e-10)
    assert t.area == pytest.approx(abs(np.linalg.det(gamma)), rel=1e-10)
    assert t.rho_v == pytest.approx(t.n_vertices / t.area)


def test_sheared_cell_derived_quantities_use_the_square_cell_gamma():
    res = delaunay_network(50, seed=8, strain=0.45, lx=10.0, ly=10.0, gamma=np.array([[0.4, 3.0], [-2.5, -0.3]]))
    t = tile(res[0], force_unit="F0")
    assert t.mu == pytest.approx(t.mu_stress, rel=1e-10)
    np.testing.assert_allclose(t.gamma_square, gamma_from_virial(t.virial, np.eye(2) * 10.0), rtol=1e-10)


def test_rotated_convention_rotates_heights_and_gamma_by_90_degrees():
    snap = delaunay_network(40, seed=2, strain=0.2)[0]
    a = tile(snap, force_unit="F0")
    b = tile(snap, force_unit="F0", convention="rotated")
    rot = np.array([[0.0, -1.0], [1.0, 0.0]])
    np.testing.assert_allclose(b.gamma, rot @ a.gamma, atol=1e-10)
    np.testing.assert_allclose(b.heights, a.heights @ rot.T, atol=1e-10)
    assert b.mu == pytest.approx(a.mu, rel=1e-12)


# (e) unbalanced networks -----------------------------------------------------------------
def test_unbalanced_network_gives_least_squares_heights_and_the_imposed_imbalance():
    snap, gamma, _ = delaunay_network(50, seed=3, strain=0.3)
    rng = np.random.default_rng(4)
    f = snap.total_force()
    df = np.zeros_like(f)
    hit = rng.choice(len(f), 10, replace=False)
    df[hit] = rng.normal(size=(10, 2)) * 0.3
    bad = Snapshot.from_arrays(snap.positions, snap.radii, snap.cell_matrix, snap.pairs, {"contact_normal": f + df})
    t = tile(bad, force_unit="F0")
    # the imbalance is the net injected force: +δf on j, −δf on i
    want = np.zeros((bad.n_particles, 2))
    np.add.at(want, bad.pairs[:, 1], df)
    np.add.at(want, bad.pairs[:, 0], -df)
    np.testing.assert_allclose(t.imbalance, want, atol=1e-12)
    # each tile polygon closes, so its edge misfits sum to minus the particle's net force:
    # Σ_(c: i is j_c) r_c − Σ_(c: i is i_c) r_c = −F_i
    closure = np.zeros((bad.n_particles, 2))
    np.add.at(closure, t.edges[:, 1], t.residual)
    np.add.at(closure, t.edges[:, 0], -t.residual)
    np.testing.assert_allclose(closure, -want, atol=1e-10)
    # least squares: the residual is orthogonal to every column (faces and Γ), i.e. Aᵀ r = 0
    fl, fr = t.edge_faces.T
    face_sum = np.zeros((t.n_vertices, 2))
    np.add.at(face_sum, fl, t.residual)
    np.add.at(face_sum, fr, -t.residual)
    np.testing.assert_allclose(face_sum, 0, atol=1e-10)
    np.testing.assert_allclose(t.edge_winding.T.astype(float) @ t.residual, 0, atol=1e-10)
    # and no other heights do better: random perturbations increase the misfit
    base = np.sum(t.residual**2)
    for _ in range(5):
        dh = rng.normal(size=t.heights.shape) * 1e-3
        dg = rng.normal(size=(2, 2)) * 1e-3
        h2, g2 = t.heights + dh, t.gamma + dg
        r2 = h2[fr] - h2[fl] + t.edge_winding @ g2.T - t.edge_forces
        assert np.sum(r2**2) > base
    assert np.sum(t.residual**2) > 0


def test_rattlers_are_removed_repeatedly_and_reported():
    snap, _, _ = delaunay_network(40, seed=9, strain=0.1)
    n = snap.n_particles
    # a dangling chain n → n+1 attached to particle 0: both are rattlers (removed in two rounds)
    pos = np.vstack([snap.positions, snap.positions[0] + [0.05, 0.0], snap.positions[0] + [0.1, 0.0]])
    pairs = np.vstack([snap.pairs, [[0, n], [n, n + 1]]])
    f = np.vstack([snap.total_force(), [[1.0, 0.0], [1.0, 0.0]]])
    s2 = Snapshot.from_arrays(pos, np.full(n + 2, 0.01), snap.cell_matrix, pairs, {"repulsion": f})
    t = tile(s2, force_unit="F0", check_planarity=False)
    assert list(t.removed) == [n, n + 1]
    assert t.tiles[n] is None and np.isnan(t.imbalance[n]).all()
    np.testing.assert_allclose(t.imbalance[:n], 0, atol=1e-10)


def test_kinds_select_the_edge_forces():
    snap, gamma, _ = delaunay_network(40, seed=6, strain=0.0)
    f = snap.total_force()
    s2 = Snapshot.from_arrays(
        snap.positions, snap.radii, snap.cell_matrix, snap.pairs, {"contact_normal": 0.25 * f, "lubrication": 0.75 * f}
    )
    t_all = tile(s2, force_unit="F0")
    t_c = tile(s2, kinds=["contact_normal"], force_unit="F0")
    np.testing.assert_allclose(t_all.gamma, gamma, atol=1e-10)
    np.testing.assert_allclose(t_c.gamma, 0.25 * gamma, atol=1e-10)


def test_tile_all_tiles_every_snapshot_and_keeps_results_on_interrupt():
    from forcespace.tiling import tile_all

    snaps = [delaunay_network(30, seed=s, strain=0.1)[0] for s in (1, 2)]
    ts = tile_all(snaps, progress=False, force_unit="F0")
    assert [t.n_vertices for t in ts] == [tile(s, force_unit="F0").n_vertices for s in snaps]

    def interrupted():
        yield snaps[0]
        raise KeyboardInterrupt

    with pytest.warns(RuntimeWarning, match="returning the 1 tilings"):
        part = tile_all(interrupted(), progress=False)
    assert len(part) == 1
    with pytest.raises(KeyboardInterrupt):
        tile_all(interrupted(), progress=False, keep_on_interrupt=False)
