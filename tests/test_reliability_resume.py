"""Issue 13.5: a changed ``[simulation]`` table (n_particles, strain, the seed) starts that point's
simulation over (docs/pipeline.md: "changing a table redoes exactly the stages that depend on
it"), while an interrupted run of the same configuration resumes from its checkpoint (the real
simulator on small systems; a real Ctrl-C)."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time

import numpy as np

from forcespace import io, store
from forcespace import pipeline as pl
from forcespace.config import load_config

PHI, SIGMA = 0.74, 1.0
NAME = io.point_name(PHI, SIGMA)


def _cfg(seed=None, **sim):
    over = {
        "study": {"phi": [PHI], "sigma": [SIGMA]},
        "simulation": {"n_particles": 16, "strain": 0.05, "transient": 0.01, "snapshots": 1, **sim},
        "execution": {"plots": False},
    }
    if seed is not None:
        over["study"]["seed"] = seed
    return load_config(overrides=over)


def _run(cfg, out):
    return pl.run_pipeline(cfg, out, stages=[pl.default_stages()[0]], progress=False, workers=1, study=False)


def _point(out):
    with io.open_results(pl.point_path(out, PHI, SIGMA)) as f:
        g = io.point_group(f, PHI, SIGMA)
        res = store.read_simulation(g)
        return res, store.read_status(g)


def test_a_changed_simulation_table_starts_the_simulation_over(tmp_path):
    out = tmp_path / "out"
    assert _run(_cfg(), out).statuses[NAME]["simulation"]["status"] == "done"
    first, _ = _point(out)
    # n_particles: used to fail the resume check ("n = 20 (checkpoint: 16)"), exit code 0
    rep = _run(_cfg(n_particles=20), out)
    assert rep.statuses[NAME]["simulation"]["status"] == "done", rep.statuses[NAME]["simulation"]
    res, _ = _point(out)
    assert res.params["n"] == 20 and [s.n_particles for s in res.snapshots] == [20]
    assert res.checkpoint["positions"].shape == (20, 2)
    # a shorter strain: used to be marked done with the old run's snapshots and series
    rep = _run(_cfg(n_particles=20, strain=0.03), out)
    assert rep.statuses[NAME]["simulation"]["status"] == "done"
    res, _ = _point(out)
    assert res.params["strain"] == 0.03 and len(res.snapshots) == 1
    assert 0.03 <= res.snapshots[0].strain < 0.031  # the new schedule (transient + 1 × (strain − transient))
    assert res.timeseries["strain"][-1] < 0.031 and res.summary["final_strain"] < 0.031
    # the study seed (each point's seed derives from it)
    rep = _run(_cfg(n_particles=20, strain=0.03, seed=7), out)
    res7, _ = _point(out)
    assert res7.params["seed"] != res.params["seed"]
    assert not np.array_equal(res7.snapshots[0].positions, res.snapshots[0].positions)
    # the same configuration again: nothing is redone
    before = pl.point_path(out, PHI, SIGMA).read_bytes()
    _run(_cfg(n_particles=20, strain=0.03, seed=7), out)
    assert pl.point_path(out, PHI, SIGMA).read_bytes() == before
    assert first.params["n"] == 16


def test_an_interrupted_simulation_of_the_same_configuration_resumes(tmp_path):
    out = tmp_path / "out"
    cfg = tmp_path / "c.toml"
    cfg.write_text(
        f"[study]\nphi = [{PHI}]\nsigma = [{SIGMA}]\n"
        "[simulation]\nn_particles = 16\nstrain = 30.0\ntransient = 1.0\nsnapshots = 1\n"
        "[simulation.extra]\ncheckpoint_every = 0.5\n"
        "[execution]\nworkers = 1\nplots = false\n"
    )
    argv = [sys.executable, "-m", "forcespace.cli", "pipeline", "--config", str(cfg), "--out", str(out)]
    proc = subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    path = pl.point_path(out, PHI, SIGMA)
    try:
        deadline = time.time() + 120
        while True:  # wait for the first checkpoint of the run
            assert time.time() < deadline and proc.poll() is None, proc.communicate()
            if path.exists():
                try:
                    with io.open_results(path) as f:
                        if store.has_checkpoint(io.point_group(f, PHI, SIGMA)):
                            break
                except (io.ResultsFileError, KeyError):
                    pass
            time.sleep(0.05)
        proc.send_signal(signal.SIGINT)
        out_text, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 130, err
    assert "simulation started (its checkpoint at strain" in out_text
    part, status = _point(out)
    assert status["simulation"]["status"] == "started" and part.outcome == "interrupted"
    n_part = len(part.timeseries["strain"])
    r = subprocess.run(argv, capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    full, status = _point(out)
    assert status["simulation"]["status"] == "done" and full.outcome == "finished"
    # resumed, not restarted: the interrupted run's rows are kept as they were
    np.testing.assert_array_equal(full.timeseries["strain"][:n_part], part.timeseries["strain"])
    assert full.checkpoint["step"] > part.checkpoint["step"]
    assert np.all(np.diff(full.timeseries["strain"]) > 0.5 * 0.01)  # one row per record_every, no duplicate
    assert os.path.exists(path)
