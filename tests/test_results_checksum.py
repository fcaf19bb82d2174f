"""tests/results_checksum.py, the bitwise comparison of results files: a value that changes
changes exactly its line; provenance and wall-clock fields do not count."""

from __future__ import annotations

import h5py
import numpy as np
from results_checksum import sums

from forcespace import io


def test_results_checksum_sees_data_and_ignores_provenance(tmp_path):
    p = tmp_path / "r.h5"
    with io.open_results(p, "w") as f:
        g = io.point_group(f, 0.76, 10.0, create=True)
        io.write_array(g, "x", np.arange(5.0), "1")
        io.write_attrs(g, {"status": {"finished_utc": "2026-01-01T00:00:00", "seconds": 1.0, "mu": 0.3}})
    before = sums(p)
    with h5py.File(p, "a") as f:  # the file's provenance and a status's wall clock change
        f.attrs["created_utc"] = "2027-01-01T00:00:00"
        f.attrs["hostname"] = "elsewhere"
        g = f["points"][next(iter(f["points"]))]
        g.attrs["status"] = str(g.attrs["status"]).replace('"seconds": 1.0', '"seconds": 7.0')
    assert sums(p) == before
    with h5py.File(p, "a") as f:  # one value changes: exactly its line does
        f["points"][next(iter(f["points"]))]["x"][2] = 2.5
    after = sums(p)
    assert len(after) == len(before) and sum(a != b for a, b in zip(before, after)) == 1
