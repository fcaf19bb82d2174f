"""tiling/NNNN records of the results file: a tiling survives the round trip."""

import lfdem_sample
import numpy as np

from forcespace import io
from forcespace.store import read_tiling, write_tiling
from forcespace.tiling import tile


def test_tiling_record_round_trip(tmp_path):
    snap = lfdem_sample.load(1)
    t = tile(snap)
    path = tmp_path / "r.h5"
    with io.open_results(path, "w") as f:
        stage = io.stage_group(io.point_group(f, 0.78, 10.0, create=True), "tiling", create=True)
        g = write_tiling(stage, t, snapshot_ref="simulation/snapshots/0001")
        assert g.name.endswith("tiling/0000")
        write_tiling(stage, tile(lfdem_sample.load(0)))
    with io.open_results(path) as f:
        stage = io.stage_group(io.point_group(f, 0.78, 10.0), "tiling")
        assert sorted(stage) == ["0000", "0001"]
        assert io.read_array(stage["0000"], "heights")[1] == "<|f|>"
        assert io.read_attrs(stage["0000"])["summary"]["n_vertices"] == t.n_vertices
        back = read_tiling(stage["0000"])
    np.testing.assert_array_equal(back.heights, t.heights)
    np.testing.assert_array_equal(back.gamma, t.gamma)
    np.testing.assert_array_equal(back.imbalance, t.imbalance)
    assert back.faces == t.faces
    assert all((a is None and b is None) or np.array_equal(a, b) for a, b in zip(back.tiles, t.tiles))
    assert back.summary() == t.summary()
