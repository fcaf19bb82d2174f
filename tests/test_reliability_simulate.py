"""Issue 13, forcespace simulate: a point's simulation group is one run, whole (--fresh, a point
holding an import); a resumed time series equals an uninterrupted one row for row; bad ends of
the run (snapshots and transient beyond it, a seed beyond 64 bits) are refused before it runs."""

from __future__ import annotations

import numpy as np
import pytest
from lfdem_sample import DATA

import forcespace as fs
from forcespace import cli, import_lfdem, io, store
from forcespace.simulate import TIMESERIES_UNITS

PHI, SIGMA = 0.76, 1.0
BASE = ["simulate", "--phi", str(PHI), "--stress", str(SIGMA), "--n", "40", "--strain", "0.1", "--quiet"]


def _simulation(path, phi=PHI, sigma=SIGMA):
    with io.open_results(path) as f:
        g = io.stage_group(io.point_group(f, phi, sigma), "simulation")
        snaps = [s for _, s in store.read_snapshots(g["snapshots"])] if "snapshots" in g else []
        return io.read_attrs(g), io.read_table(g, "timeseries"), snaps


def test_fresh_run_replaces_the_old_runs_snapshots(tmp_path, capsys):
    """Issue 13.1: --fresh kept seed 7's snapshots beside seed 8's series and dropped 0.05."""
    path = str(tmp_path / "same.h5")
    assert cli.main(BASE + ["--snapshot", "0.02", "--snapshot", "0.08", "--seed", "7", "--out", path]) == 0
    assert cli.main(BASE + ["--snapshot", "0.05", "--seed", "8", "--fresh", "--out", path]) == 0
    attrs, ts, snaps = _simulation(path)
    assert attrs["params"]["seed"] == 8
    assert [round(s.strain, 2) for s in snaps] == [0.05]  # seed 8's one snapshot, none of seed 7's
    ref = fs.simulate(phi=PHI, stress=SIGMA, n=40, strain=0.1, seed=8, snapshot_strains=[0.05], progress=False)
    np.testing.assert_array_equal(ts["viscosity"], ref.timeseries["viscosity"])
    np.testing.assert_array_equal(snaps[0].positions, ref.snapshots[0].positions)


def test_simulating_into_an_imported_point_needs_fresh(tmp_path, capsys):
    """Issue 13.1: simulating into a point holding an LF_DEM import mixed the two runs."""
    path = tmp_path / "lf.h5"
    import_lfdem(DATA, path)
    argv = ["simulate", "--phi", "0.78", "--stress", "10", "--n", "40", "--strain", "0.02", "--quiet"]
    argv += ["--snapshot", "0.01", "--out", str(path)]
    before = path.read_bytes()
    assert cli.main(argv) == 1
    err = capsys.readouterr().err
    assert "LF_DEM" in err and "--fresh" in err
    assert path.read_bytes() == before
    assert cli.main(argv + ["--fresh"]) == 0
    attrs, ts, snaps = _simulation(path, 0.78, 10.0)
    assert "source" not in attrs and attrs["params"]["n"] == 40
    assert len(snaps) == 1 and snaps[0].n_particles == 40
    assert set(ts) <= set(TIMESERIES_UNITS)  # the simulator's columns only, none of LF_DEM's


def _grid_index(strain, start, every):
    """The record multiple each row belongs to (rows are the first step at or past each)."""
    return np.floor((np.asarray(strain) - start) / every + 1e-9).astype(int)


def test_resumed_series_equals_an_uninterrupted_one_row_for_row(tmp_path):
    """Issue 13.7: a resume added an off-grid row (the state it resumed from) next to the last
    recorded one, and the rows after it were off the record grid."""
    kw = dict(phi=PHI, stress=10.0, n=40, strain=0.1, seed=3, progress=False)
    full = fs.simulate(**kw)
    path = tmp_path / "r.h5"
    # stopped after 37 steps, four times (between two records, at an arbitrary step), then finished
    for _ in range(4):
        r = fs.simulate(**kw, results=path, resume=path.exists(), max_wall_s=1e-9, chunk_steps=37)
        assert r.outcome == "wall_limit"
    r = fs.simulate(**kw, results=path, resume=True)
    assert r.outcome == "finished"
    a, b = full.timeseries, r.timeseries
    assert len(b["strain"]) == len(a["strain"])
    np.testing.assert_array_equal(_grid_index(b["strain"], 0.0, 0.01), np.arange(len(b["strain"])))
    np.testing.assert_allclose(b["strain"], a["strain"], rtol=0, atol=1e-9)
    np.testing.assert_allclose(b["viscosity"], a["viscosity"], rtol=1e-6)
    with io.open_results(path) as f:
        stored = store.read_timeseries(io.point_group(f, PHI, 10.0))
    np.testing.assert_array_equal(stored["strain"], b["strain"])


def test_check_only_sees_the_engines_packing_box():
    """simulate(check_only=True), which the configuration uses before the first task, checks the
    engine's box (radii and side of its packing) against the interaction range without packing."""
    from forcespace import _core
    from forcespace.run.start import packing_radii_and_box as _packing_radii_and_box

    for n in (8, 13, 40, 77, 500):
        pk = _core.random_packing(n, 0.7, 1)
        radii, side = _packing_radii_and_box(n, 0.7)
        np.testing.assert_array_equal(np.sort(pk["radii"]), np.sort(radii))
        assert side == pytest.approx(pk["l"], rel=1e-14)
    assert fs.simulate(phi=0.76, n=48, strain=1.0, check_only=True) is None
    with pytest.raises(fs.ParameterError, match="too small for the interaction range"):
        fs.simulate(phi=0.76, n=8, strain=1.0, check_only=True)
    with pytest.raises(fs.ParameterError, match="kn = 10.0 and kn_fixed = 20.0"):
        fs.simulate(phi=0.76, n=48, strain=1.0, kn=10.0, kn_fixed=20.0, check_only=True)
