"""The simulator's records read back through the store equal what simulate returned."""

from __future__ import annotations

import numpy as np

import forcespace as fs
from forcespace import io, store


def test_read_simulation_returns_the_run(tmp_path):
    path = tmp_path / "r.h5"
    r = fs.simulate(
        phi=0.74, stress=10.0, n=40, strain=0.03, seed=3, snapshot_strains=[0.02], results=path, progress=False
    )
    with io.open_results(path) as f:
        point = io.point_group(f, 0.74, 10.0)
        back = store.read_simulation(point)
        assert store.has_checkpoint(point) and store.read_outcome(point) is False
    assert back.outcome == r.outcome == "finished"
    assert back.params == r.params
    np.testing.assert_array_equal(back.timeseries["viscosity"], r.timeseries["viscosity"])
    assert len(back.snapshots) == 1 and back.snapshots[0].strain == r.snapshots[0].strain
    np.testing.assert_array_equal(back.checkpoint["positions"], r.checkpoint["positions"])
    assert back.summary["n_rows"] == r.summary["n_rows"]
