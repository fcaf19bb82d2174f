"""g2(h) of points in the skewed force box: the Rust kernel against its numpy twin, the ideal
gas, symmetry, an exact lattice case, snapshot averages, lobe angles (issue 4)."""

import numpy as np
import pytest

from forcespace.correlation import g2, lobe_angles, pair_counts, pair_counts_numpy, radial_g2


def mc_box(sigma=15.0, mu=0.3):
    """docs/conventions.md: Γ(μ) = [[−σ, σ/μ], [−σ/μ, σ]] (columns Γx, Γy)."""
    return np.array([[-sigma, sigma / mu], [-sigma / mu, sigma]])


def uniform(gamma, n, rng):
    return rng.random((n, 2)) @ np.asarray(gamma).T


@pytest.mark.parametrize(
    "grid,kw", [("cartesian", dict(h_max=10.0, bins=41)), ("polar", dict(h_max=10.0, bins=17, n_theta=12))]
)
@pytest.mark.parametrize("gamma", [mc_box(), np.array([[40.0, 14.0], [2.0, 36.0]])])
def test_rust_kernel_equals_numpy_brute_force(grid, kw, gamma):
    rng = np.random.default_rng(0)
    pts = uniform(gamma, 500, rng) + rng.integers(-2, 3, size=(500, 2)) @ gamma.T  # any image
    a = pair_counts(pts, gamma, grid, **kw)
    b = pair_counts_numpy(pts, gamma, grid, **kw)
    np.testing.assert_array_equal(a[0], b[0])
    np.testing.assert_allclose(a[1], b[1], rtol=1e-14)
    assert a[2] == pytest.approx(b[2], rel=1e-14)


def test_uniform_points_give_g2_one_within_the_statistical_error():
    rng = np.random.default_rng(1)
    gamma = mc_box()
    snaps = [(uniform(gamma, 1500, rng), gamma) for _ in range(8)]
    r = radial_g2(snaps, h_max=10.0, bins=20)
    z = (r.g2[:, 0] - 1.0) / r.err[:, 0]
    assert np.all(np.abs(z) < 4.0), z
    chi2 = float(np.sum(z**2))
    assert chi2 < 20 + 4 * np.sqrt(40), chi2  # χ² with 20 dof
    c = g2(snaps, grid="cartesian", h_max=7.0, bins=14)
    # against the Poisson error of the pooled counts (±h fall in different bins)
    poisson = 1.0 / np.sqrt(c.counts)
    zc = (c.g2 - 1.0) / poisson
    assert np.all(np.abs(zc) < 4.5)
    assert abs(np.mean(zc**2) - 1.0) < 0.45  # ≈ 98 independent bins (h and −h are one)
    # the error from the scatter between snapshots estimates the same thing
    assert 0.6 < np.mean(c.err**2) / np.mean(poisson**2) < 1.6
    # one snapshot: Poisson errors of the counts
    one = radial_g2(snaps[0], h_max=10.0, bins=10)
    assert np.all(np.abs(one.g2 - 1) < 4 * one.err)


def test_g2_is_symmetric_under_h_to_minus_h():
    rng = np.random.default_rng(2)
    gamma = mc_box(15, 0.45)
    c, _, _ = pair_counts(uniform(gamma, 400, rng), gamma, "cartesian", 8.0, 30)
    np.testing.assert_array_equal(c, c[::-1, ::-1])


def test_square_lattice_has_g2_peaks_at_the_lattice_vectors_only():
    # 10 × 10 points of spacing 2 in a square box of side 20: every point sees 4 neighbours at
    # distance 2, 4 at 2√2, 4 at 4 and 8 at √20; rings of width 0.65 keep them off the edges
    x = 2.0 * np.arange(10) + 0.3
    pts = np.array([(a, b) for a in x for b in x])
    gamma = np.diag([20.0, 20.0])
    dr = 0.65
    c, areas, area = pair_counts(pts, gamma, "polar", 7 * dr, 7, 1)
    want = np.zeros(7, dtype=np.int64)
    want[3] = 400  # r = 2 in [1.95, 2.6)
    want[4] = 400  # r = 2√2 in [2.6, 3.25)
    want[6] = 400 + 800  # r = 4 and √20 in [3.9, 4.55)
    np.testing.assert_array_equal(c[:, 0], want)
    r = radial_g2((pts, gamma), h_max=7 * dr, bins=7)
    ring = np.pi * ((np.arange(1, 8) * dr) ** 2 - (np.arange(7) * dr) ** 2)
    np.testing.assert_allclose(r.g2[:, 0], area / (100 * 99) * want / ring)


def test_grid_larger_than_the_box_is_rejected_naming_h_max():
    gamma = mc_box()
    pts = uniform(gamma, 10, np.random.default_rng(3))
    with pytest.raises(ValueError, match=r"h_max = 16.0 is out of range.*<= 15\.4"):
        pair_counts(pts, gamma, "cartesian", 16.0, 10)
    with pytest.raises(ValueError, match="h_max = 30.0 is out of range"):
        pair_counts_numpy(pts, gamma, "polar", 30.0, 10)
    with pytest.raises(ValueError, match="at least 2"):
        pair_counts(pts[:1], gamma, "polar", 5.0, 10)
    with pytest.raises(ValueError, match="grid must be"):
        g2((pts, gamma), grid="hexagonal")
    with pytest.raises(ValueError, match="bins"):
        g2((pts, gamma), bins=0)
    bad = pts.copy()
    bad[2, 1] = np.inf
    with pytest.raises(ValueError, match="finite"):
        g2((bad, gamma))


def test_average_over_tilings_uses_each_snapshot_box():
    from tiling_networks import delaunay_network

    from forcespace.tiling import tile

    tilings = [
        tile(delaunay_network(60, seed=s, strain=0.2, gamma=np.array([[-6.0, 14.0], [-14.0, 6.0]]))[0])
        for s in (1, 2, 3)
    ]
    hmax = min(t.box.max_cutoff for t in tilings) * 0.9
    res = radial_g2(tilings, h_max=hmax, bins=6)
    each = [radial_g2(t, h_max=hmax, bins=6).g2 for t in tilings]
    np.testing.assert_allclose(res.g2, np.mean(each, axis=0))
    np.testing.assert_allclose(res.err, np.std(each, axis=0, ddof=1) / np.sqrt(3))
    assert res.n_snapshots == 3 and list(res.n_vertices) == [t.n_vertices for t in tilings]


def _dimer_gas(gamma, n_dimers, angles_deg, rng, length=1.0):
    c = uniform(gamma, n_dimers, rng)
    th = np.deg2rad(np.asarray(angles_deg))[np.arange(n_dimers) % len(angles_deg)]
    d = 0.5 * length * np.stack([np.cos(th), np.sin(th)], axis=1)
    return np.vstack([c - d, c + d])


def test_lobe_angles_find_the_directions_of_an_anisotropic_dimer_gas():
    rng = np.random.default_rng(4)
    gamma = mc_box()
    snaps = [(_dimer_gas(gamma, 1500, [35.0, 118.0], rng), gamma) for _ in range(4)]
    la = lobe_angles(snaps, h_shell=(0.5, 1.5), n_theta=90, smooth=1)
    assert la.theta1 == pytest.approx(35.0, abs=1.0)
    assert la.theta2 == pytest.approx(118.0, abs=1.0)
    assert np.isfinite(la.err1) and la.err1 < 2.0
    assert la.profile.shape == (90,) and la.profile.max() > 1.0
    with pytest.raises(ValueError, match="h_shell"):
        lobe_angles(snaps, h_shell=(2.0, 1.0))


def test_a_lobe_at_the_wrap_of_180_degrees_keeps_a_small_jackknife_error():
    """Issue 21: a lobe at 0° that some leave-one-out replicates find just below 180° swapped the
    replicates' columns (they were sorted on [0, 180)): errors of 81° and 83° for lobes that
    every replicate places within about 1°. Dimers with an 8° spread of their angles."""
    rng = np.random.default_rng(1)
    gamma = mc_box()

    def gas(n=1500, spread=8.0):
        c = uniform(gamma, n, rng)
        th = np.deg2rad(np.where(np.arange(n) % 2 == 0, 60.0, 0.0) + rng.normal(0.0, spread, n))
        d = 0.5 * np.stack([np.cos(th), np.sin(th)], axis=1)
        return np.vstack([c - d, c + d])

    la = lobe_angles([(gas(), gamma) for _ in range(10)], h_shell=(0.5, 1.5), n_theta=90, smooth=3)
    assert la.theta1 == pytest.approx(0.0, abs=1.5) and la.theta2 == pytest.approx(60.0, abs=1.5)
    assert la.err1 < 3.0 and la.err2 < 3.0, (la.err1, la.err2)
