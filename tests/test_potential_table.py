"""The potential from g2: Eqs. 22–23, V2 = −ln g2 on the grid, bilinear table, bad input; at low
density V = −ln g2_target reproduces g2_target in the Monte Carlo."""

import numpy as np
import pytest

from forcespace.correlation import radial_g2
from forcespace.potential import PairPotential, fermi_cutoff, hard_core, v2_from_g2
from forcespace.vertexgas import VertexGas


def grid(h_max=2.0, bins=40):
    e = np.linspace(-h_max, h_max, bins + 1)
    c = 0.5 * (e[1:] + e[:-1])
    return e, c


def test_eqs_22_23_and_the_table_at_its_nodes():
    e, c = grid()
    X, Y = np.meshgrid(c, c, indexing="ij")
    g = np.exp(-(-1.5 * np.exp(-(X**2 + 0.3 * Y**2) / 0.2)))  # anisotropic, symmetric
    x, y, v2 = v2_from_g2(e, e, g)
    np.testing.assert_allclose(v2, -np.log(g), rtol=1e-12)
    pot = PairPotential.from_g2(e, e, g, h_co=1.5, range=2.5)
    pts = np.array([[x[3], y[7]], [x[20], y[21]], [x[35], y[2]]])
    r = np.hypot(pts[:, 0], pts[:, 1])
    v2p = np.array([v2[3, 7], v2[20, 21], v2[35, 2]])
    np.testing.assert_allclose(pot(pts), fermi_cutoff(r, 1.5) * (v2p + hard_core(r)), rtol=1e-10)
    # bilinear: midway between two nodes along x is the mean
    mid = np.array([[0.5 * (x[10] + x[11]), y[5]]])
    rm = np.hypot(*mid[0])
    np.testing.assert_allclose(
        pot(mid), fermi_cutoff(rm, 1.5) * (0.5 * (v2[10, 5] + v2[11, 5]) + hard_core(rm)), rtol=1e-10
    )
    assert pot(np.array([[3.0, 0.0]]))[0] == 0.0
    assert hard_core(0.02) == pytest.approx(np.e - 1)
    assert fermi_cutoff(10.0) == pytest.approx(0.5)


def test_empty_and_low_count_bins_are_finite_and_the_histogram_is_symmetrised():
    e, c = grid(1.0, 10)
    g = np.ones((10, 10))
    g[0, 0] = 0.0  # empty bin
    g[2, 3] = 3.0  # asymmetric spike
    counts = np.full((10, 10), 100.0)
    counts[0, 0] = counts[9, 9] = 0
    _, _, v2 = v2_from_g2(e, e, g, counts, min_count=10, smooth=1.0, empty_value=20.0)
    assert np.all(np.isfinite(v2)) and v2.max() <= 20.0
    np.testing.assert_allclose(v2, v2[::-1, ::-1])
    assert v2[2, 3] == pytest.approx(-np.log(2.0))
    _, _, v2b = v2_from_g2(e, e, g)  # no counts: symmetrising averages the empty bin with its mirror
    assert v2b[0, 0] == pytest.approx(np.log(2.0))
    g[9, 9] = 0.0
    _, _, v2c = v2_from_g2(e, e, g)
    assert v2c[0, 0] == 20.0 and v2c[9, 9] == 20.0


def test_bad_tables_are_rejected():
    e, _ = grid(1.0, 10)
    with pytest.raises(ValueError, match="shape"):
        v2_from_g2(e, e, np.ones((9, 10)))
    with pytest.raises(ValueError, match="finite"):
        v2_from_g2(e, e, np.full((10, 10), np.nan))
    with pytest.raises(ValueError, match="symmetric"):
        v2_from_g2(e + 0.1, e, np.ones((10, 10)))
    x = np.linspace(-1, 1, 5)
    v = np.zeros((5, 5))
    v[1, 2] = np.nan
    with pytest.raises(ValueError, match="not finite"):
        PairPotential.from_table(x, x, v)
    with pytest.raises(ValueError, match="shape"):
        PairPotential.from_table(x, x, np.zeros((5, 4)))
    v = np.zeros((5, 5))
    v[0, 0] = 1.0
    with pytest.raises(ValueError, match="symmetric"):
        PairPotential.from_table(x, x, v)


def test_low_density_potential_of_mean_force_reproduces_g2():
    # Target g2 = exp(−V_true) is exact at vanishing density; at ρ = 150/2275 the O(ρ) correction
    # is ≈ ρ ∫(e^{−V}−1) ≈ 1%, below the statistical error of this check.
    h_max, bins = 1.2, 48
    e, c = grid(h_max, bins)
    X, Y = np.meshgrid(c, c, indexing="ij")
    g_target = np.exp(1.2 * np.exp(-(X**2 + Y**2) / (2 * 0.15**2)))  # attractive well
    pot = PairPotential.from_g2(e, e, g_target, h_hc=None, h_co=None, range=h_max)
    gas = VertexGas(pot, 0.3, 150, box_every=0, step=0.2, seed=5)
    gas.run(200, sample_every=200, progress=False)
    snaps = gas.run(6000, sample_every=1000, snapshot_every=10, progress=False).snapshots
    res = radial_g2([(h, gas.gamma) for h in snaps], h_max=0.6, bins=6)
    r = res.centers[0]
    expected = np.exp(1.2 * np.exp(-(r**2) / (2 * 0.15**2)))
    g, err = res.g2.reshape(-1), res.err.reshape(-1)
    z = (g - expected) / err
    assert np.all(np.abs(z) < 4), (g, err, expected)
    assert expected[0] > 2.5 and err[0] < 0.1 * expected[0]


@pytest.mark.slow
def test_ibi_matches_the_target_g2_at_higher_density():
    # Target: g2 of a dense gas (1200 vertices in A = 2275) with a known soft repulsion (an
    # attraction without a core collapses into clusters and has no reproducible g2). Then
    # V2 = −ln g2_target misses it (density effects); IBI must reduce the mismatch.
    from forcespace.boltzmann_inversion import iterative_boltzmann_inversion
    from forcespace.correlation import g2 as measure_g2

    true = PairPotential.gaussian(2.5, 0.25, 1.2)
    gas = VertexGas(true, 0.3, 1200, box_every=0, step=0.1, seed=1)
    gas.run(300, sample_every=300, progress=False)
    snaps = gas.run(3000, sample_every=3000, snapshot_every=10, progress=False).snapshots
    target = measure_g2([(h, gas.gamma) for h in snaps], grid="cartesian", h_max=0.8, bins=16)
    pot, history = iterative_boltzmann_inversion(
        target,
        0.3,
        1200,
        n_iter=4,
        n_sweeps=2000,
        n_equil=300,
        snapshot_every=10,
        alpha=0.5,
        h_hc=None,
        h_co=None,
        range=1.2,
        seed=3,
    )
    assert history[-1] < 0.7 * history[0], history
