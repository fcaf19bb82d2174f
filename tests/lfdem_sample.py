"""The LF_DEM sample run (tests/data/lfdem: N = 500, φ = 0.78, σ = 10σ0), read with
``forcespace.read_lfdem``, for tests on real (not constructed) networks."""

from __future__ import annotations

import functools
import os

from forcespace import read_lfdem

DATA = os.path.join(os.path.dirname(__file__), "data", "lfdem")


@functools.lru_cache(maxsize=1)
def run():
    return read_lfdem(DATA)


def load(k: int = -1):
    """Snapshot ``k`` of the sample (0: strain 0.9, 1: strain 1.0)."""
    return run().snapshots[k]
