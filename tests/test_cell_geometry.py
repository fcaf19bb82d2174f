"""forcespace.Cell against numpy brute force: minimum image, wrapping, pairs within a cut-off,
on sheared Lees–Edwards boxes and the skewed force-space box (docs/conventions.md)."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from forcespace import Cell


def force_box(mu, sigma=15.0):
    return Cell.from_gamma(np.array([[-sigma, sigma / mu], [-sigma / mu, sigma]]))


def brute_min_image(cell, d, k=25):
    m = cell.matrix
    s = np.linalg.solve(m, d.T).T
    base = d - np.rint(s) @ m.T
    n = np.arange(-k, k + 1)
    na, nb = np.meshgrid(n, n, indexing="ij")
    shifts = np.stack([na.ravel(), nb.ravel()], axis=1) @ m.T  # (K, 2)
    cand = base[:, None, :] + shifts[None, :, :]
    best = np.argmin((cand**2).sum(-1), axis=1)
    return cand[np.arange(len(d)), best]


cells = st.one_of(
    st.tuples(st.floats(5, 60), st.floats(5, 60), st.floats(-0.5, 0.5)).map(
        lambda t: Cell([t[0], 0.0], [t[2] * t[0], t[1]])
    ),
    st.floats(0.25, 0.95).map(force_box),
)


@settings(max_examples=30, deadline=None)
@given(cell=cells, seed=st.integers(0, 2**31 - 1), frac=st.floats(0.05, 1.0))
def test_pairs_within_equals_brute_force(cell, seed, frac):
    rng = np.random.default_rng(seed)
    pts = rng.uniform(-1, 2, size=(50, 2)) @ cell.matrix.T
    cutoff = frac * cell.max_cutoff
    pairs = cell.pairs_within(pts, cutoff)
    i, j = np.triu_indices(len(pts), 1)
    d = brute_min_image(cell, pts[j] - pts[i])
    r = np.linalg.norm(d, axis=1)
    keep = np.abs(r - cutoff) > 1e-9 * cutoff
    want = {(a, b) for a, b, rr, kk in zip(i, j, r, keep) if rr < cutoff and kk}
    got_r = {(a, b): rr for a, b, rr in zip(pairs.i, pairs.j, pairs.r)}
    got = {p for p in got_r if abs(got_r[p] - cutoff) > 1e-9 * cutoff}
    assert got == want
    lookup = {(a, b): rr for a, b, rr in zip(i, j, r)}
    for p in got:
        assert got_r[p] == pytest.approx(lookup[p], rel=1e-12, abs=1e-12)
    # offsets reproduce the image: d = x_j - x_i + n_a a + n_b b
    recon = pts[pairs.j] - pts[pairs.i] + pairs.offset @ cell.matrix.T
    np.testing.assert_allclose(recon, pairs.d, atol=1e-9)


@settings(max_examples=30, deadline=None)
@given(cell=cells, seed=st.integers(0, 2**31 - 1))
def test_minimum_image_is_shortest(cell, seed):
    rng = np.random.default_rng(seed)
    d = rng.uniform(-3, 3, size=(30, 2)) @ cell.matrix.T
    img, off = cell.minimum_image(d)
    ref = brute_min_image(cell, d)
    np.testing.assert_allclose(np.linalg.norm(img, axis=1), np.linalg.norm(ref, axis=1), rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(d + off @ cell.matrix.T, img, atol=1e-9)


def test_lees_edwards_wrap_reenters_shifted_by_delta():
    cell = Cell.lees_edwards(10.0, 10.0, strain=0.3)  # Δ = 3
    w, off = cell.wrap([[2.0, 10.5]])
    np.testing.assert_allclose(w, [[9.0, 0.5]], atol=1e-12)
    assert off.tolist() == [[1, -1]]
    w, _ = cell.wrap([[2.0, 10.5]], domain="parallelogram")
    s = np.linalg.solve(cell.matrix, w[0])
    assert 0 <= s[0] < 1 and 0 <= s[1] < 1


@pytest.mark.parametrize(
    "make, match",
    [
        (lambda: Cell([1, 0], [2, 0]), "zero area"),
        (lambda: Cell([np.nan, 0], [0, 1]), "finite"),
        (lambda: Cell.lees_edwards(-1, 1), "lx"),
        (lambda: Cell.lees_edwards(1, 1, np.inf), "strain"),
        (lambda: Cell.lees_edwards(10, 10).pairs_within(np.zeros((3, 2)), 6.0), "cutoff"),
        (lambda: Cell.lees_edwards(10, 10).pairs_within(np.zeros((3, 3)), 1.0), "shape"),
        (lambda: Cell.from_gamma(np.eye(3)), "gamma"),
    ],
)
def test_bad_input_raises_value_error(make, match):
    with pytest.raises(ValueError, match=match):
        make()
