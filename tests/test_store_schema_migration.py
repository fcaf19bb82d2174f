"""One schema version: files of an older one are refused with the command that upgrades them,
and `forcespace migrate` upgrades them in place (atomically) to the one documented layout."""

from __future__ import annotations

import json

import h5py
import numpy as np
import pytest

from forcespace import cli, io, store


def _v1_file(path):
    """A file as schema version 1 wrote it: plain-JSON pipeline_status, theory with mu/F."""
    with io.open_results(path, "w") as f:
        point = io.point_group(f, 0.78, 10.0, create=True)
        th = io.stage_group(point, "theory", create=True)
        io.write_array(th, "mu", np.array([0.3, 0.4, 0.5]), "1")
        io.write_array(th, "F", np.array([1.0, 0.5, 2.0]), "1")
        io.write_attrs(th, {"mu_min": 0.41})
    with h5py.File(path, "r+") as f:
        f.attrs["schema_version"] = 1
        f["points/phi=0.7800_sigma=10"].attrs["pipeline_status"] = json.dumps({"tiling": {"status": "done"}})


def test_an_older_file_is_refused_with_the_migration_command(tmp_path):
    path = tmp_path / "old.h5"
    _v1_file(path)
    for mode in ("r", "a"):
        with pytest.raises(io.ResultsFileError, match=r"old\.h5: schema version 1.*forcespace migrate"):
            with io.open_results(path, mode):
                pass


def test_migrate_upgrades_to_the_one_layout(tmp_path, capsys):
    path = tmp_path / "old.h5"
    _v1_file(path)
    assert cli.main(["migrate", str(path)]) == 0
    assert "schema version 1 → 2" in capsys.readouterr().out
    with io.open_results(path) as f:
        assert io.schema_version(f) == io.SCHEMA_VERSION
        point = io.point_group(f, 0.78, 10.0)
        assert store.read_status(point) == {"tiling": {"status": "done"}}
        assert point.attrs["pipeline_status"].startswith("json:")
        th = store.read_theory(point["theory"])
        np.testing.assert_array_equal(th.mu_grid, [0.3, 0.4, 0.5])
        np.testing.assert_array_equal(th.free_energy, [1.0, 0.5, 2.0])
        assert th.summary["mu_min"] == 0.41 and "mu" not in point["theory"]
    assert store.migrate(path) == (io.SCHEMA_VERSION, io.SCHEMA_VERSION)


def test_every_group_round_trips_through_its_store_module(tmp_path):
    from forcespace.freeenergy import TheoryResult
    from forcespace.rheology import FLOW_UNITS, StudyRheology

    path = tmp_path / "r.h5"
    th = TheoryResult(
        summary={"mu_theory": 0.4, "method": "test"},
        mu_grid=np.array([0.3, 0.4, 0.5]),
        free_energy=np.array([1.0, 0.0, 1.0]),
        convergence=(np.array([10.0, 20.0]), np.ones((3, 2))),
    )
    flow = {k: np.array([0.78]) for k in FLOW_UNITS}
    with io.open_results(path, "w") as f:
        point = io.point_group(f, 0.78, 10.0, create=True)
        store.write_theory(io.stage_group(point, "theory", create=True), th)
        store.write_status(point, {"theory": {"status": "done", "seconds": 1.5}})
        store.write_rheology(f, StudyRheology(flow=flow, status={"eq1": "not fitted"}))
    with io.open_results(path) as f:
        point = io.point_group(f, 0.78, 10.0)
        back = store.read_theory(point["theory"])
        assert back.summary == th.summary and back.epsilon is None
        np.testing.assert_array_equal(back.convergence[1], th.convergence[1])
        assert store.read_mu_theory(point) == 0.4
        assert store.read_status(point)["theory"]["seconds"] == 1.5
        r = store.read_rheology(f)
        assert r["status"] == {"eq1": "not fitted"} and r["flow"]["phi"].tolist() == [0.78] and r["eq1"] is None
