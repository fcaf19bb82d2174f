"""g2/<name> records of the results file: a g2 histogram survives the round trip."""

import numpy as np

from forcespace import io
from forcespace.correlation import g2, radial_g2
from forcespace.store import read_g2, write_g2


def test_g2_record_round_trip(tmp_path):
    rng = np.random.default_rng(0)
    gamma = np.array([[-15.0, 50.0], [-50.0, 15.0]])
    snaps = [(rng.random((300, 2)) @ gamma.T, gamma) for _ in range(3)]
    r2, rr = g2(snaps, h_max=5.0, bins=20), radial_g2(snaps, h_max=5.0, bins=10)
    path = tmp_path / "r.h5"
    with io.open_results(path, "w") as f:
        st = io.stage_group(io.point_group(f, 0.76, 10.0, create=True), "g2", create=True)
        write_g2(st, r2, "2d")
        write_g2(st, rr, "radial")
    with io.open_results(path) as f:
        st = io.stage_group(io.point_group(f, 0.76, 10.0), "g2")
        a, b = read_g2(st["2d"]), read_g2(st["radial"])
        assert io.read_array(st["radial"], "edges1")[1] == "rad"
    for x, y in ((a, r2), (b, rr)):
        assert x.grid == y.grid
        for k in ("g2", "err", "counts", "per_snapshot", "n_vertices", "areas"):
            np.testing.assert_array_equal(getattr(x, k), getattr(y, k))
        np.testing.assert_array_equal(x.edges[0], y.edges[0])
