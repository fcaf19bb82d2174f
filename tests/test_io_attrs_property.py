"""Property test: any JSON-like attribute value survives write_attrs / read_attrs."""

from __future__ import annotations

import math

import h5py
from hypothesis import given, settings
from hypothesis import strategies as st

from forcespace import io

_scalars = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(-(2**62), 2**62),
    st.floats(allow_nan=False, allow_infinity=False),
    st.text(max_size=20),
)
_values = st.recursive(
    _scalars,
    lambda inner: st.one_of(
        st.lists(inner, max_size=4), st.dictionaries(st.text(min_size=1, max_size=8), inner, max_size=4)
    ),
    max_leaves=12,
)


@settings(max_examples=100, deadline=None)
@given(
    st.dictionaries(
        st.text(min_size=1, max_size=12).filter(lambda k: "/" not in k and "\x00" not in k and k != "."),
        _values,
        max_size=5,
    )
)
def test_attrs_round_trip(mapping):
    with h5py.File("attrs.h5", "w", driver="core", backing_store=False) as f:  # in memory
        io.write_attrs(f, mapping)
        back = io.read_attrs(f)
    assert back.keys() == mapping.keys()
    for k, v in mapping.items():
        if isinstance(v, float) and isinstance(back[k], float):
            assert back[k] == v or (math.isnan(v) and math.isnan(back[k]))
        else:
            assert back[k] == v and type(back[k]) is type(v)
