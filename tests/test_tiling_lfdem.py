"""Tilings of real networks: the LF_DEM sample (N = 500, φ = 0.78, σ = 10σ0)."""

import lfdem_sample
import numpy as np
import pytest

from forcespace.tiling import tile


@pytest.mark.parametrize("k", [0, 1])
def test_lfdem_network_embeds_on_the_torus_and_gamma_matches_its_stress(k):
    snap = lfdem_sample.load(k)
    t = tile(snap)
    # every interacting pair: planar (checked inside), Euler's relation, no rattlers
    assert t.euler_ok and t.n_vertices == t.n_edges - snap.n_particles
    assert t.force_unit == pytest.approx(np.mean(np.linalg.norm(snap.total_force(), axis=1)))
    # contact + repulsion + lubrication leave a small imbalance (spec: median 4–16 %)
    assert 0.01 < np.nanmedian(t.imbalance_relative) < 0.16
    # least squares Γ close to the virial's (not exact: the drag is not an edge force)
    np.testing.assert_allclose(t.gamma_force, t.gamma_virial, atol=0.05 * np.abs(t.gamma).max())
    assert t.mu == pytest.approx(t.mu_stress, rel=0.02)
    # the (tension-positive) stress of the edges is LF_DEM's total stress: σ_xy = 10σ0,
    # P ≈ 26σ0 (st_ file: 25.7 and 26.3)
    six_pi = 6 * np.pi
    assert t.stress[0, 1] * six_pi == pytest.approx(10.0, rel=0.03)
    assert -0.5 * np.trace(t.stress) * six_pi == pytest.approx(26.0, rel=0.03)
    assert t.sigma > 0 and t.p > 0 and 0.3 < t.mu < 0.45
    assert t.mu_approx == pytest.approx(t.mu, rel=0.01)  # 𝒩1 ≪ 𝒫
    # signed tile areas sum to det Γ for any heights (least squares included)
    assert t.tile_areas.sum() == pytest.approx(np.linalg.det(t.gamma), rel=1e-9)


def test_lfdem_contact_network_without_lubrication_is_less_balanced():
    snap = lfdem_sample.load(1)
    full = tile(snap)
    cr = tile(snap, kinds=["contact_normal", "contact_tangential", "repulsion"], min_force=0.01)
    assert cr.euler_ok and len(cr.removed) > 0
    assert np.nanmedian(cr.imbalance_relative) > np.nanmedian(full.imbalance_relative)


def test_measured_box_is_the_monte_carlo_box_at_the_measured_mu():
    # docs/conventions.md: Γ(μ) = [[−σ_F, −σ_F/μ], [σ_F/μ, σ_F]] (columns Γx, Γy) equals the
    # measured box when 𝒩1 = 0; here 𝒩1/𝒫 ≈ 1 %, so agreement to a few % of |Γ|
    for k in (0, 1):
        t = tile(lfdem_sample.load(k))
        s, mu = t.sigma, t.mu
        mc = np.array([[-s, -s / mu], [s / mu, s]])
        np.testing.assert_allclose(t.gamma_square, mc, atol=0.03 * np.abs(mc).max())
        assert abs(np.linalg.det(mc)) == pytest.approx(s**2 * (1 / mu**2 - 1))
