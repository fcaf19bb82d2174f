"""Bad input to the tiling gets a clear ValueError naming the problem (issue 4, test (f))."""

import numpy as np
import pytest
from tiling_networks import delaunay_network, triangular_lattice

from forcespace import Snapshot
from forcespace.tiling import find_crossings, tile


@pytest.fixture(scope="module")
def snap():
    return delaunay_network(30, seed=1, strain=0.2)[0]


def _raw(snap, pairs=None, f=None):
    """A Snapshot built directly (bypassing from_arrays' validation), as a user might."""
    pairs = snap.pairs if pairs is None else pairs
    f = snap.total_force() if f is None else f
    return Snapshot(
        snap.positions,
        snap.radii,
        snap.cell_matrix,
        np.asarray(pairs),
        {"contact_normal": np.asarray(f, dtype=float)},
        np.zeros(len(pairs), np.int8),
    )


def test_index_out_of_range(snap):
    pairs = snap.pairs.copy()
    pairs[3, 1] = snap.n_particles + 5
    with pytest.raises(ValueError, match=r"pairs\[3\].*out of range 0\.\.29"):
        tile(_raw(snap, pairs=pairs))


def test_non_finite_force(snap):
    f = snap.total_force()
    f[7, 0] = np.nan
    with pytest.raises(ValueError, match="force of pair 7.*not finite"):
        tile(_raw(snap, f=f))


def test_no_contacts(snap):
    empty = Snapshot.from_arrays(
        snap.positions, snap.radii, snap.cell_matrix, np.zeros((0, 2)), {"contact_normal": np.zeros((0, 2))}
    )
    with pytest.raises(ValueError, match="no contacts"):
        tile(empty)


def test_every_particle_a_rattler():
    pos = np.array([[1.0, 1.0], [2.0, 1.0], [5.0, 5.0], [6.0, 5.0]])
    s = Snapshot.from_arrays(
        pos, np.full(4, 0.5), (10.0, 10.0), [[0, 1], [2, 3]], {"repulsion": [[1.0, 0.0], [1.0, 0.0]]}
    )
    with pytest.raises(ValueError, match="every particle is a rattler"):
        tile(s)


def test_duplicate_and_self_pairs(snap):
    pairs = np.vstack([snap.pairs, snap.pairs[2][::-1]])
    f = np.vstack([snap.total_force(), [[0.0, 0.0]]])
    with pytest.raises(ValueError, match="more than once"):
        tile(_raw(snap, pairs=pairs, f=f))
    pairs = snap.pairs.copy()
    pairs[0] = [4, 4]
    with pytest.raises(ValueError, match="with itself"):
        tile(_raw(snap, pairs=pairs))


def test_bad_parameters(snap):
    with pytest.raises(ValueError, match="force_unit"):
        tile(snap, force_unit=-1.0)
    with pytest.raises(ValueError, match="force_unit"):
        tile(snap, force_unit="newton")
    with pytest.raises(ValueError, match="convention"):
        tile(snap, convention="sideways")
    with pytest.raises(ValueError, match="min_force"):
        tile(snap, min_force=float("nan"))
    with pytest.raises(ValueError, match="unknown force kind"):
        tile(snap, kinds=["gravity"])
    with pytest.raises(ValueError, match="has none of the kinds"):
        tile(snap, kinds=["lubrication"])
    with pytest.raises(ValueError, match="forcespace.Snapshot"):
        tile({"positions": []})


def test_crossing_edges_are_detected_and_reported():
    snap = triangular_lattice(6, 6, 1.0)
    # add a second-neighbour bond: it crosses exactly one nearest-neighbour bond
    cell = snap.cell
    pr = cell.pairs_within(snap.positions, 2.0 * 1.01 * np.sqrt(3))
    far = np.flatnonzero((pr.r > 2.5) & (pr.r < 3.6))[0]
    pairs = np.vstack([snap.pairs, [[pr.i[far], pr.j[far]]]])
    f = np.vstack([snap.total_force(), pr.d[far] / pr.r[far]])
    s2 = Snapshot.from_arrays(snap.positions, snap.radii, snap.cell_matrix, pairs, {"repulsion": f})
    with pytest.raises(ValueError, match=r"not planar: 1 pairs of edges cross \(e\.g\. \(\d+, \d+\)×\(\d+, \d+\)\)"):
        tile(s2)
    vec = s2.pair_vectors()
    cr = find_crossings(s2.cell, s2.positions, s2.pairs, vec)
    assert len(cr) == 1 and np.all(cr.max(axis=1) == len(pairs) - 1)
    assert len(find_crossings(snap.cell, snap.positions, snap.pairs, snap.pair_vectors())) == 0


def test_network_that_does_not_span_the_torus_fails_the_euler_check():
    # a ring of particles around the centre of a big cell: a single face winds nowhere but the
    # outside is not a disc, so Euler's relation fails and Γ is undetermined
    th = np.linspace(0, 2 * np.pi, 12, endpoint=False)
    pos = 10 + 2 * np.stack([np.cos(th), np.sin(th)], axis=1)
    pairs = np.stack([np.arange(12), (np.arange(12) + 1) % 12], axis=1)
    d = pos[pairs[:, 1]] - pos[pairs[:, 0]]
    s = Snapshot.from_arrays(pos, np.full(12, 0.1), (20.0, 20.0), pairs, {"repulsion": d})
    with pytest.raises(ValueError, match="Euler check failed"):
        tile(s)
