"""The dilute-gas (second-virial) limit of ε(μ, N_v) against the estimators, and the collapse of
a potential that is not H-stable (docs/vertex-gas.md, "Stability")."""

import numpy as np
import pytest

from forcespace import freeenergy as fe
from forcespace.potential import PairPotential
from forcespace.vertexgas import VertexGas, box_area


def well(h_hc):
    """A −2 k_BT anisotropic well (widths 0.6 / 0.25), cut-off 1.5, range 2, hard core h_hc."""
    return PairPotential.anisotropic_gaussian(-2.0, 0.6, 0.25, 0.6, 2.0, h_hc=h_hc, h_co=1.5)


def test_two_vertices_second_virial_is_exact():
    # For N_v = 2 the "second virial" is Eq. 26 itself: ε = −ln(1 + B/A). Check it against an
    # independent polar quadrature of B = ∫ (e^{−V} − 1) d²h.
    p = well(0.15)
    nr, nt = 4000, 720
    r = (np.arange(nr) + 0.5) / nr * p.range
    t = (np.arange(nt) + 0.5) / nt * 2 * np.pi
    R, T = np.meshgrid(r, t, indexing="ij")
    h = np.column_stack([(R * np.cos(T)).ravel(), (R * np.sin(T)).ravel()])
    b = np.sum(np.expm1(-p(h)) * R.ravel()) * (p.range / nr) * (2 * np.pi / nt)
    mus = np.array([0.3, 0.5])
    v = fe.second_virial(p, mus, 2)
    assert v["B"] == pytest.approx(b, rel=2e-3)
    assert np.allclose(v["eps"], -np.log1p(b / box_area(mus)), rtol=2e-3)
    assert v["B"] > 0  # net attraction


def test_dilute_gas_eq28_and_mc_energy_match_the_second_virial():
    # 32 vertices in A(0.4) = 1181: B/A ≈ 1.6e-3, neglected cluster terms ~ N³(B/A)²/6 ≈ 0.014.
    p = well(0.15)
    v = fe.second_virial(p, [0.4], 32)
    e28 = fe.epsilon_uniform(p, [0.4], 32, n_mc=100_000, threads=2, progress=False)
    assert abs(e28.eps[0] - v["eps"][0]) < 4 * e28.err[0] + 0.02, (e28.eps, e28.err, v["eps"])
    g = VertexGas(p, 0.4, 32, box_every=0, step=1.0, seed=3, mode="sequential")
    g.run(1000, progress=False)
    e = np.asarray(g.run(40_000, sample_every=10, progress=False).energy)
    blocks = e.reshape(20, -1).mean(axis=1)
    mean, err = blocks.mean(), blocks.std(ddof=1) / np.sqrt(20)
    assert abs(mean - v["U"][0]) < 4 * err + 0.05 * abs(v["U"][0]), (mean, err, v["U"])


def test_a_thin_hard_core_under_the_well_collapses_the_gas():
    # Same well with the paper's h_HC = 0.02: not H-stable. The second virial predicts
    # ⟨U⟩ ≈ −2.2 for the gas, but 32 vertices fall into one cluster (U of order −N_v²).
    p = well(0.02)
    v = fe.second_virial(p, [0.4], 32)
    assert -3 < v["U"][0] < -1.5
    g = VertexGas(p, 0.4, 32, box_every=0, step=1.0, seed=3, mode="sequential")
    e = np.asarray(g.run(20_000, sample_every=100, progress=False).energy)
    assert e[-20:].mean() < -100, e[-20:]


def test_second_virial_bad_input():
    with pytest.raises(ValueError, match="range"):
        fe.second_virial(PairPotential.ideal(), [0.4], 10)
    with pytest.raises(ValueError, match="n_grid"):
        fe.second_virial(well(0.15), [0.4], 10, n_grid=3)
    with pytest.raises(ValueError, match="mu"):
        fe.second_virial(well(0.15), [1.4], 10)
