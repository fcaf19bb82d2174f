"""Issue 31, item 4: the vertex gas in a box narrower than twice the potential's range (the image
sum, against a brute-force sum over images), and the anisotropy-only potential
V2 = −ln[g2/ḡ2(|h|)] (zero radial mean of its Mayer function by construction)."""

import numpy as np
import pytest

from forcespace.errors import ParameterError
from forcespace.forcebox import gamma_box
from forcespace.potential import PairPotential, ring_mean, v2_anisotropy_from_g2
from forcespace.vertexgas import VertexGas


def lobes(range_h=10.0):
    return PairPotential.anisotropic_gaussian(1.2, 4.0, 1.5, 0.7, range_h, h_hc=0.05, h_co=range_h - 1.0)


def brute_images(pot, heights, gamma, n=14):
    """U = Σ_{i<j} Σ_L V(h_j − h_i + L) + (N/2) Σ_{L≠0} V(L), L = a Γx + b Γy, |a|, |b| ≤ n."""
    a, b = np.meshgrid(np.arange(-n, n + 1), np.arange(-n, n + 1), indexing="ij")
    lat = a.reshape(-1, 1) * gamma[:, 0] + b.reshape(-1, 1) * gamma[:, 1]
    i, j = np.triu_indices(len(heights), 1)
    d = heights[j] - heights[i]
    pair = pot((d[:, None, :] + lat[None, :, :]).reshape(-1, 2)).sum()
    own = pot(lat[np.any(lat != 0, axis=1)]).sum()
    return float(pair + 0.5 * len(heights) * own)


@pytest.mark.parametrize("mu", [0.6, 0.8])
def test_image_sum_matches_brute_force_in_the_supplements_literal_box(mu):
    pot = lobes()
    with pytest.raises(ParameterError, match="exceeds half the smallest width"):
        VertexGas(pot, mu, 30, sigma_box=15.0, seed=1)
    vg = VertexGas(pot, mu, 30, sigma_box=15.0, seed=1, images=True, box_every=0, step=0.3)
    g = gamma_box(mu, 15.0)
    assert vg.energy == pytest.approx(brute_images(pot, vg.heights, g), rel=1e-10, abs=1e-10)
    vg.run(20, sample_every=20)
    assert vg.energy == pytest.approx(brute_images(pot, vg.heights, g), rel=1e-8, abs=1e-8)


def test_unaffordable_image_sum_is_refused_with_numbers():
    with pytest.raises(ParameterError, match=r"mu = 0\.999 needs \d+ periodic images.*at most 1024"):
        VertexGas(lobes(), 0.999, 10, sigma_box=15.0, images=True)


def _lobed_g2(n=80, half=8.0):
    e = np.linspace(-half, half, n + 1)
    c = 0.5 * (e[1:] + e[:-1])
    x, y = np.meshgrid(c, c, indexing="ij")
    r, th = np.hypot(x, y), np.arctan2(y, x)
    g = 1.0 + 1.5 * np.exp(-r / 0.7) + 0.6 * np.exp(-((r - 2.0) ** 2)) * np.cos(2 * th) ** 2 * (1 + 0.5 * np.sin(th))
    return e, np.clip(g, 0.0, None)


def test_anisotropy_only_potential_has_zero_radial_mean():
    # The radial mean is the plain mean over the grid's bins in rings one bin wide
    # (forcespace.potential.ring_mean): on those rings it vanishes to round-off (1e-12).
    e, g = _lobed_g2()
    x, y, v = v2_anisotropy_from_g2(e, e, g)
    _, mayer = ring_mean(x, y, np.exp(-v) - 1.0)
    assert np.nanmax(np.abs(mayer)) < 1e-12  # B = 0 ring by ring (the ḡ2)
    _, vbar = ring_mean(x, y, v)
    assert np.nanmin(vbar) > -1e-12 and np.nanmax(vbar) > 1e-3  # Jensen: ⟨V2⟩ ≥ 0, and not trivial
    # The geometric reading: zero ring mean of V2 itself.
    x, y, vg = v2_anisotropy_from_g2(e, e, g, mean="geometric")
    _, vgbar = ring_mean(x, y, vg)
    assert np.nanmax(np.abs(vgbar)) < 1e-12
    # An isotropic g2 has no anisotropy: V2 = 0 up to the variation of g2 across a ring one bin
    # wide (the discretisation), i.e. |V2| ≤ ln(max/min of g2 on the ring).
    r = np.hypot(x[:, None], y[None, :])
    g0 = 1.0 + np.exp(-r)
    _, _, v0 = v2_anisotropy_from_g2(e, e, g0)
    ring, _ = ring_mean(x, y, g0)
    spread = np.array([np.log(g0[ring == k].max() / g0[ring == k].min()) for k in range(ring.max() + 1)])
    assert np.all(np.abs(v0) <= spread[ring] + 1e-12) and np.max(np.abs(v0)) < 0.05
    # The potential built from it: V2 on the nodes (beyond the hard core), recorded as such.
    pot = PairPotential.from_g2_anisotropy(e, e, g, h_hc=None, h_co=None, range=7.0)
    assert pot.description["v2"] == "anisotropy-only"
    k = np.hypot(x[:, None], y[None, :]) < 6.5
    nodes = np.stack(np.meshgrid(x, y, indexing="ij"), axis=-1)[k]
    np.testing.assert_allclose(pot(nodes), v[k], atol=1e-9)
    with pytest.raises(ParameterError, match="mean"):
        v2_anisotropy_from_g2(e, e, g, mean="median")
