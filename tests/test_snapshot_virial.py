"""Snapshot.virial: exact small cases and invariance under relabelling a pair."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from forcespace import Snapshot


def test_two_particles_exact():
    # j sits across the periodic boundary: x_j − x_i = (−8, 0.5), minimum image (2, 0.5)
    s = Snapshot.from_arrays([[9.0, 5.0], [1.0, 5.5]], [1.0, 1.0], (10.0, 10.0), [[0, 1]], {"repulsion": [[3.0, 0.75]]})
    np.testing.assert_allclose(s.pair_vectors(), [[2.0, 0.5]])
    np.testing.assert_allclose(s.virial(), [[6.0, 1.5], [1.5, 0.375]])


def test_kinds_are_summed_and_selectable():
    s = Snapshot.from_arrays(
        [[0.0, 0.0], [2.0, 0.0]],
        [1.0, 1.0],
        (10.0, 10.0),
        [[0, 1]],
        {"repulsion": [[1.0, 0.0]], "contact_tangential": [[0.0, 2.0]]},
    )
    np.testing.assert_allclose(s.virial(), [[2.0, 4.0], [0.0, 0.0]])
    np.testing.assert_allclose(s.virial(["repulsion"]), [[2.0, 0.0], [0.0, 0.0]])
    with pytest.raises(ValueError, match="unknown force kind"):
        s.virial(["friction"])


@settings(max_examples=50, deadline=None)
@given(
    st.lists(st.tuples(st.floats(0, 10), st.floats(0, 10)), min_size=2, max_size=6, unique=True),
    st.floats(-3, 3),
    st.floats(-3, 3),
    st.floats(0, 5),
)
def test_relabelling_a_pair_leaves_the_virial_unchanged(points, fx, fy, delta):
    """(i, j, f) and (j, i, −f) describe the same interaction: same virial."""
    n = len(points)
    pairs = np.array([[k, (k + 1) % n] for k in range(n - 1)])
    f = np.tile([fx, fy], (len(pairs), 1)) * np.arange(1, len(pairs) + 1)[:, None]
    a = Snapshot.from_arrays(points, np.ones(n), (10.0, 10.0, delta), pairs, {"repulsion": f})
    b = Snapshot.from_arrays(points, np.ones(n), (10.0, 10.0, delta), pairs[:, ::-1], {"repulsion": -f})
    np.testing.assert_allclose(a.virial(), b.virial(), atol=1e-9)
