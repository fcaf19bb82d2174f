"""Issue 32, cases 1–3: one rule for every writer of a results file. Nothing is replaced without
asking (``--fresh`` / ``fresh=True``), replacing a point's simulation data invalidates every
stage derived from it (the pipeline's stage records carry the digest of the data they derived
from), and a rerun that computes nothing leaves the file byte-identical."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest
from lfdem_sample import DATA

import forcespace as fs
from forcespace import cli, import_lfdem, io, store
from forcespace import pipeline as pl
from forcespace.config import load_config
from forcespace.errors import ParameterError

PHI, SIGMA = 0.78, 10.0  # the LF_DEM sample's point
SIM = ["simulate", "--phi", "0.78", "--stress", "10", "--n", "48", "--quiet"]


def _sim_group(path, phi=PHI, sigma=SIGMA):
    with io.open_results(path) as f:
        g = io.stage_group(io.point_group(f, phi, sigma), "simulation")
        return {k: io.read_attrs(g).get(k) for k in ("source", "params", "run_id")}, sorted(g)


# ---------------------------------------------------------------------------- case 1
def test_import_lfdem_into_a_simulated_point_is_refused_without_fresh(tmp_path, capsys):
    """Case 1: import-lfdem into a point holding a simulation exited 0 and destroyed it."""
    out = tmp_path / "s.h5"
    assert cli.main(SIM + ["--strain", "0.3", "--out", str(out)]) == 0
    before = out.read_bytes()
    argv = ["import-lfdem", DATA, "--out", str(out), "--phi", "0.78", "--stress", "10"]
    assert cli.main(argv) == 1
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1, err
    assert "phi=0.7800_sigma=10" in err and "forcespace simulate run" in err and "--fresh" in err
    assert out.read_bytes() == before  # series, checkpoint and snapshots all kept
    assert cli.main(argv + ["--fresh"]) == 0
    attrs, members = _sim_group(out)
    assert attrs["source"]["program"] == "LF_DEM" and attrs["params"] is None
    assert "checkpoint" not in members and "summary" not in members  # the import only, whole


def test_import_lfdem_onto_an_import_needs_fresh_too(tmp_path):
    """The rule is one for every writer and every kind of data: an import is not replaced by
    another without fresh=True either (the Python function takes the same option)."""
    out = tmp_path / "lf.h5"
    import_lfdem(DATA, out)
    first = _sim_group(out)[0]["run_id"]
    before = out.read_bytes()
    with pytest.raises(ParameterError, match=r"an import of an LF_DEM run .*fresh=True"):
        import_lfdem(DATA, out)
    assert out.read_bytes() == before
    import_lfdem(DATA, out, fresh=True)
    assert _sim_group(out)[0]["run_id"] not in (None, first)  # a new run id: new data


def test_replacing_a_points_data_deletes_the_stages_derived_from_it(tmp_path):
    """Replacing the data invalidates every stage derived from it: the groups and their records
    in the pipeline's status go, the simulation's record stays (the pipeline sees the change by
    its digest)."""
    out = tmp_path / "lf.h5"
    import_lfdem(DATA, out)
    with io.open_results(out, "a") as f:
        point = io.point_group(f, PHI, SIGMA)
        io.write_attrs(point.create_group("tiling"), {"n_tilings": 2})
        point.create_group("g2")
        store.write_status(point, {"simulation": {"status": "imported"}, "tiling": {"status": "done"}})
    import_lfdem(DATA, out, fresh=True)
    with io.open_results(out) as f:
        point = io.point_group(f, PHI, SIGMA)
        assert "tiling" not in point and "g2" not in point
        assert set(store.read_status(point)) == {"simulation"}


# ---------------------------------------------------------------------------- case 2
def _log(ctx, stage):
    with open(Path(os.environ["FS_TEST_LOG_DIR"]) / "calls.log", "a") as fh:
        fh.write(f"{stage}\n")


def _simulation_stage(cfg, path, ctx):
    """The real simulator into the point file (as the pipeline's stage), tiny."""
    _log(ctx, "simulation")
    with io.open_results(path, "r") as f:
        resume = store.has_checkpoint(io.point_group(f, ctx["phi"], ctx["sigma"]))
    r = fs.simulate(
        ctx["phi"], ctx["sigma"], n=40, strain=0.02, snapshot_strains=[0.02], results=str(path), resume=resume
    )
    return {"outcome": r.outcome}


def _tiling_stage(cfg, point, ctx):
    """Derived from the simulation data: how many particles its last snapshot has."""
    _log(ctx, "tiling")
    sim = point["simulation"]
    last = store.read_snapshot(sim["snapshots"][store.list_snapshots(sim["snapshots"])[-1]])
    io.write_attrs(point.require_group("tiling"), {"n_particles": last.n_particles})
    return {"n_particles": last.n_particles}


def _avail():
    return None


def _stages(imported=False):
    return [
        pl.Stage("simulation", _simulation_stage, _avail, ("simulation",), writes_file=True),
        pl.Stage("tiling", _tiling_stage, _avail, ("tiling",), ("simulation",)),
    ]


@pytest.fixture
def finished(tmp_path, monkeypatch):
    """A finished pipeline of one point (0.78, 10): its directory and configuration."""
    monkeypatch.setenv("FS_TEST_LOG_DIR", str(tmp_path))
    cfg = load_config(
        overrides={
            "study": {"phi": [PHI], "sigma": [SIGMA]},
            "simulation": {"strain": 0.02, "transient": 0.0, "n_particles": 40},
            "execution": {"plots": False},
        }
    )
    out = tmp_path / "out"
    rep = pl.run_pipeline(cfg, out, stages=_stages(), progress=False, workers=1, study=False)
    assert rep.statuses[io.point_name(PHI, SIGMA)]["tiling"]["results"]["n_particles"] == 40
    (tmp_path / "calls.log").unlink()
    return out, cfg


def _rerun(out, cfg, tmp_path):
    rep = pl.run_pipeline(cfg, out, stages=_stages(), progress=False, workers=1, study=False)
    log = tmp_path / "calls.log"
    return rep.statuses[io.point_name(PHI, SIGMA)], (log.read_text().split() if log.exists() else [])


def _merged_tiling(out):
    with io.open_results(out / "results.h5") as f:
        return io.read_attrs(io.point_group(f, PHI, SIGMA)["tiling"])["n_particles"]


def test_a_rerun_after_import_lfdem_fresh_into_a_point_file_redoes_its_analysis(finished, tmp_path):
    """Case 2: the analysis stages stayed done with the old numbers, and the rerun merged them."""
    out, cfg = finished
    point_file = pl.point_path(out, PHI, SIGMA)
    assert cli.main(["import-lfdem", DATA, "--out", str(point_file)]) == 1  # the rule: not without --fresh
    assert cli.main(["import-lfdem", DATA, "--out", str(point_file), "--fresh"]) == 0
    status, calls = _rerun(out, cfg, tmp_path)
    assert calls == ["tiling"]  # the import is kept (not simulated over), its analysis redone
    assert status["simulation"]["status"] == "imported"
    assert status["tiling"]["status"] == "done" and status["tiling"]["results"]["n_particles"] == 500
    assert _merged_tiling(out) == 500
    assert _rerun(out, cfg, tmp_path)[1] == ["tiling"]  # (the log of the run before) and nothing more ran


def test_a_rerun_after_simulate_fresh_into_a_point_file_redoes_its_analysis(finished, tmp_path):
    out, cfg = finished
    point_file = pl.point_path(out, PHI, SIGMA)
    argv = ["simulate", "--phi", "0.78", "--stress", "10", "--n", "56", "--strain", "0.02", "--quiet"]
    assert cli.main(argv + ["--snapshot", "0.02", "--fresh", "--out", str(point_file)]) == 0
    status, calls = _rerun(out, cfg, tmp_path)
    assert calls == ["tiling"]
    assert status["tiling"]["results"]["n_particles"] == 56 and _merged_tiling(out) == 56


def test_simulation_data_changed_by_other_means_is_seen_by_its_digest(finished, tmp_path):
    """A change that bypasses the writers (an older forcespace, h5py by hand) is caught too: the
    stage's record carries the digest of the data it derived from."""
    out, cfg = finished
    point_file = pl.point_path(out, PHI, SIGMA)
    with io.open_results(point_file, "a") as f:  # swap in another run's data, by hand
        point = io.point_group(f, PHI, SIGMA)
        del point["simulation"]
        r = fs.simulate(PHI, SIGMA, n=44, strain=0.02, snapshot_strains=[0.02])
        store.write_snapshot(point.create_group("simulation").create_group("snapshots"), r.snapshots[0], "0000")
    status, calls = _rerun(out, cfg, tmp_path)
    assert calls == ["tiling"] and status["tiling"]["results"]["n_particles"] == 44


# ---------------------------------------------------------------------------- case 3
@pytest.mark.parametrize("second", [[], ["--integrator", "pc"], ["--disp-max", "0.002"]])
def test_an_equal_strain_rerun_leaves_the_file_byte_identical(tmp_path, capsys, second):
    """Case 3: the second call set steps_per_second to 0.0 and relabelled params with an
    integrator / disp_max that never ran."""
    out = tmp_path / "s.h5"
    argv = SIM + ["--strain", "0.1", "--out", str(out)]
    assert cli.main(argv) == 0
    before = out.read_bytes()
    capsys.readouterr()
    assert cli.main(argv + second) == 0
    assert "nothing run" in capsys.readouterr().out
    assert out.read_bytes() == before
    with io.open_results(out) as f:
        point = io.point_group(f, PHI, SIGMA)
        assert store.read_summary(point)["steps_per_second"] > 0


def test_an_equal_strain_rerun_with_another_transient_rewrites_only_the_summary(tmp_path):
    """A rerun that does compute something (the summary over another transient) writes it, with
    the speed and the parameters of the run that ran."""
    out = tmp_path / "s.h5"
    kw = dict(n=48, strain=0.1, results=str(out), progress=False)
    first = fs.simulate(PHI, SIGMA, **kw)
    again = fs.simulate(PHI, SIGMA, resume=True, **kw)
    assert again.meta.get("unchanged") and again.steps_per_second == first.steps_per_second
    other = fs.simulate(PHI, SIGMA, resume=True, transient=0.05, integrator="pc", **kw)
    assert not other.meta.get("unchanged")
    with io.open_results(out) as f:
        res = store.read_simulation(io.point_group(f, PHI, SIGMA))
    assert res.summary["transient"] == 0.05 and res.summary["steps_per_second"] == first.steps_per_second
    assert res.params["integrator"] == first.params["integrator"] != "pc"


# ---------------------------------------------------------------------------- the doc's "last one wins"
def test_two_simulates_on_one_file_keep_both_points(tmp_path):
    """docs/reliability.md said two simulates on one file meant 'the last one wins': each commit
    copies the file as it is then, so both runs' points are kept (their commits did not overlap)."""
    out = tmp_path / "two.h5"
    cmd = [sys.executable, "-m", "forcespace.cli", "simulate", "--n", "48", "--quiet", "--out", str(out)]
    a = subprocess.Popen(cmd + ["--phi", "0.76", "--stress", "10", "--strain", "0.3"])
    b = subprocess.Popen(cmd + ["--phi", "0.78", "--stress", "10", "--strain", "0.02"])
    assert b.wait(120) == 0 and a.wait(120) == 0
    with io.open_results(out) as f:
        assert io.list_points(f) == [(0.76, 10.0), (0.78, 10.0)]
        for p in io.list_points(f):
            assert store.read_summary(io.point_group(f, *p))["outcome"] == "finished"


# ---------------------------------------------------------------------------- flowcurve
def test_flowcurve_into_a_file_holding_another_run_of_its_point_is_refused(tmp_path, capsys):
    """The merge of a flow-curve point replaced the point of --out whatever it held: refused
    before any point runs; a rerun of the same flow curve (the same runs) still merges."""
    out = tmp_path / "fc.h5"
    assert cli.main(SIM + ["--strain", "0.02", "--out", str(out)]) == 0
    before = out.read_bytes()
    fc = ["flowcurve", "--phi", "0.78", "--stress", "10", "--n", "48", "--strain", "0.02", "--workers", "1"]
    fc += ["--no-figure", "--out", str(out)]
    capsys.readouterr()
    assert cli.main(fc) == 1
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "phi=0.7800_sigma=10" in err and "--fresh" in err, err
    assert out.read_bytes() == before and not (tmp_path / "fc.points" / "phi=0.7800_sigma=10.h5").exists()
    other = tmp_path / "own.h5"
    fc[-1] = str(other)
    assert cli.main(fc) == 0 and cli.main(fc) == 0  # its own points: merged again


@pytest.mark.slow
def test_the_real_pipeline_redoes_every_analysis_stage_of_a_replaced_point(tmp_path):
    """Case 2 as the issue ran it: a finished pipeline (every real stage, from the LF_DEM
    sample), then `simulate --fresh` into its point file; the rerun redid every analysis stage
    on the new data and merged them (it skipped all seven and merged the stale results)."""
    src = tmp_path / "lf.h5"
    import_lfdem(DATA, src)
    over = {
        "input": {"file": str(src)},
        "study": {"phi": [], "sigma": []},
        "g2": {"bins": 24, "radial_bins": 30},
        "montecarlo": {"n_vertices": 32, "sweeps": 60},
        "simulation": {"transient": 0.1},
        "execution": {"plots": False},
    }
    cfg = load_config(overrides=over)
    out = tmp_path / "out"
    first = pl.run_pipeline(cfg, out, progress=False, workers=1).statuses[io.point_name(PHI, SIGMA)]
    assert all(r["status"] in ("done", "imported") for r in first.values()), first
    point_file = pl.point_path(out, PHI, SIGMA)
    argv = ["simulate", "--phi", "0.78", "--stress", "10", "--n", "64", "--strain", "0.3", "--quiet"]
    assert cli.main(argv + ["--snapshot", "0.2", "--snapshot", "0.3", "--fresh", "--out", str(point_file)]) == 0
    with io.open_results(point_file) as f:
        point = io.point_group(f, PHI, SIGMA)
        assert set(store.read_status(point)) == {"simulation"} and "tiling" not in point
        data = store.simulation_digest(point)
    again = pl.run_pipeline(cfg, out, progress=False, workers=1).statuses[io.point_name(PHI, SIGMA)]
    assert again["simulation"]["status"] == "imported" and again["simulation"]["data_digest"] == data
    for stage in ("tiling", "g2", "fit", "potential", "montecarlo", "theory"):
        assert again[stage].get("input_digest") == data, (stage, again[stage])
        assert again[stage]["run"] != first[stage]["run"]
    with io.open_results(out / "results.h5") as f:
        point = io.point_group(f, PHI, SIGMA)
        assert store.simulation_digest(point) == data
        assert store.read_status(point)["tiling"]["input_digest"] == data


def test_the_python_api_does_not_replace_a_stored_run_without_fresh(tmp_path):
    """``fs.simulate(results=FILE)`` into a point that holds a run: refused (it replaced the run
    silently: ``resume=False`` was the default); ``resume=True`` continues it, ``fresh=True``
    replaces it, and the refusal leaves the file byte-identical."""
    import forcespace as fs
    from forcespace.errors import ParameterError

    out = tmp_path / "a.h5"
    kw = dict(phi=0.7, stress=10, n=48, strain=0.05, results=str(out), progress=False)
    fs.simulate(**kw)
    before = out.read_bytes()
    with pytest.raises(ParameterError, match="not replaced without asking; pass resume=True.*fresh=True"):
        fs.simulate(**kw)
    assert out.read_bytes() == before
    assert fs.simulate(**{**kw, "strain": 0.08}, resume=True).outcome == "finished"
    assert fs.simulate(**kw, fresh=True).outcome == "finished"
