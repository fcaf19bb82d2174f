"""Orchestration of the sweep: idempotent per-point tasks, merging, resume after a hard kill,
Dask LocalCluster, the study-level rheology stage.

The engines are exercised by test_pipeline_engines.py; here the stages are small stand-ins
defined in this module (a Wyart–Cates flow generator for the simulation time series, a smooth
μ(φ, σ) for the theory) so that the scheduling logic is tested in seconds, whatever engines are
installed. Each stand-in appends a line to ``calls.log`` when it runs, so recomputation is
visible.
"""

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from forcespace import io as fio
from forcespace import pipeline as pl
from forcespace import rheology as rh
from forcespace.config import load_config

WC = rh.WyartCates(0.84, 0.78, 1.0, A=1.5)


def _log_call(ctx, stage):
    d = Path(os.environ["FS_TEST_LOG_DIR"])
    with open(d / "calls.log", "a") as fh:
        fh.write(f"{stage} {ctx['phi']:.4f} {ctx['sigma']:g} {ctx['run']}\n")


def stand_in_simulation(cfg, point, ctx):
    """A flow-curve generator: a stress-controlled time series whose mean γ̇ is σ/η_WC(φ, σ)."""
    _log_call(ctx, "simulation")
    flag = os.environ.get("FS_TEST_HANG_AT")
    if flag and abs(float(flag) - ctx["sigma"]) < 1e-12 and abs(ctx["phi"] - 0.77) < 1e-9:
        (Path(os.environ["FS_TEST_LOG_DIR"]) / "hanging").write_text("x")
        time.sleep(60)
    rng = np.random.default_rng(ctx["seed"] % 2**32)
    n = 80
    strain = np.linspace(0, cfg["simulation"]["strain"], n)
    eta = float(WC.viscosity(ctx["phi"], ctx["sigma"]))
    jammed = not np.isfinite(eta)
    gd = np.full(n, 0.0 if jammed else ctx["sigma"] / eta) * (1 + 0.02 * rng.standard_normal(n))
    p = ctx["sigma"] / (0.285 + 0.3 / np.sqrt(min(eta, 1e12)))
    dt = np.diff(strain) / np.where(gd[1:] > 0, gd[1:], 1.0)
    time_ = np.concatenate([[0.0], np.cumsum(dt)])
    sim = point.require_group("simulation")
    fio.write_table(
        sim,
        "timeseries",
        {
            "time": time_,
            "strain": strain,
            "shear_rate": gd,
            "sigma_xy": np.full(n, ctx["sigma"]),
            "particle_pressure": np.full(n, p),
        },
        {
            "time": "6*pi*eta0*a^2/F0",
            "strain": "1",
            "shear_rate": "F0/(6*pi*eta0*a^2)",
            "sigma_xy": "sigma0",
            "particle_pressure": "sigma0",
        },
    )
    fio.write_attrs(sim.require_group("summary"), {"jammed": bool(jammed)})
    return {"eta": eta}


def stand_in_theory(cfg, point, ctx):
    _log_call(ctx, "theory")
    mu = 0.29 + 0.1 * (0.80 - ctx["phi"]) / 0.04 + 0.02 / (1 + ctx["sigma"])
    fio.write_attrs(point.require_group("theory"), {"mu_theory": mu})
    return {"mu_theory": mu}


def _avail():
    return None


def _never():
    return "engine not installed (test)"


def _noop(cfg, point, ctx):  # pragma: no cover - never called: unavailable
    raise AssertionError("an unavailable stage ran")


def stand_in_stages(unavailable_tiling=False):
    return [
        pl.Stage("simulation", stand_in_simulation, _avail, ("simulation",)),
        pl.Stage("tiling", _noop, _never, ("tiling",), ("simulation",)) if unavailable_tiling else None,
        pl.Stage("theory", stand_in_theory, _avail, ("rheology",), ("simulation",)),
    ]


def _stages(**kw):
    return [s for s in stand_in_stages(**kw) if s is not None]


@pytest.fixture
def logdir(tmp_path, monkeypatch):
    monkeypatch.setenv("FS_TEST_LOG_DIR", str(tmp_path))
    return tmp_path


def _cfg(**over):
    base = {
        "study": {"phi": [0.74, 0.77, 0.80], "sigma": [0.3, 3.0, 100.0]},
        "simulation": {"strain": 2.0, "transient": 0.5},
        "execution": {"plots": False},
    }
    for k, v in over.items():
        base.setdefault(k, {}).update(v)
    return load_config(overrides=base)


def _calls(logdir):
    p = logdir / "calls.log"
    return p.read_text().splitlines() if p.exists() else []


def test_sweep_writes_every_point_and_the_rheology(logdir, tmp_path):
    out = tmp_path / "out"
    rep = pl.run_pipeline(_cfg(), out, stages=_stages(unavailable_tiling=True), progress=False, workers=1)
    assert not rep.interrupted
    with fio.open_results(out / "results.h5") as f:
        assert len(fio.list_points(f)) == 9
        st = pl.read_status(fio.point_group(f, 0.77, 3.0))
        assert st["simulation"]["status"] == "done"
        assert st["tiling"]["status"] == "unavailable" and "not installed" in st["tiling"]["reason"]
        assert st["theory"]["status"] == "done"
        r = pl.read_rheology(f)
    assert rep.unavailable == {"tiling": "engine not installed (test)"}
    flow = r["flow"]
    assert flow["phi"].size == 9
    # the time series were built so that η = σ/⟨γ̇⟩ = η_WC within the 2% noise
    ok = flow["jammed"] == 0
    np.testing.assert_allclose(flow["eta"][ok], WC.viscosity(flow["phi"][ok], flow["sigma"][ok]), rtol=0.02)
    assert set(r["diagrams"]) >= {"simulation", "theory"}
    assert r["theory"] is not None and r["theory"].mu_c == pytest.approx(0.29 + 0.02 / 101)  # μ(0.80, 100)


def test_rerun_recomputes_nothing_and_config_change_redoes_dependents(logdir, tmp_path):
    out = tmp_path / "out"
    cfg = _cfg()
    pl.run_pipeline(cfg, out, stages=_stages(), progress=False, workers=1)
    n1 = len(_calls(logdir))
    assert n1 == 18
    before = (out / "points" / f"{fio.point_name(0.74, 0.3)}.h5").read_bytes()
    pl.run_pipeline(cfg, out, stages=_stages(), progress=False, workers=1)
    assert len(_calls(logdir)) == n1  # nothing recomputed
    assert (out / "points" / f"{fio.point_name(0.74, 0.3)}.h5").read_bytes() == before
    # a changed [simulation] table redoes simulation and (downstream) theory everywhere
    pl.run_pipeline(_cfg(simulation={"strain": 2.5}), out, stages=_stages(), progress=False, workers=1)
    assert len(_calls(logdir)) == n1 + 18
    # a changed [rheology] table redoes only the theory stage
    pl.run_pipeline(
        _cfg(simulation={"strain": 2.5}, rheology={"method": "pchip"}), out, stages=_stages(), progress=False, workers=1
    )
    new = _calls(logdir)[n1 + 18 :]
    assert len(new) == 9 and all(c.startswith("theory") for c in new)


def test_local_process_pool_matches_serial_run(logdir, tmp_path):
    cfg = _cfg()
    pl.run_pipeline(cfg, tmp_path / "a", stages=_stages(), progress=False, workers=1)
    pl.run_pipeline(cfg, tmp_path / "b", stages=_stages(), progress=False, workers=2)
    with fio.open_results(tmp_path / "a" / "results.h5") as fa, fio.open_results(tmp_path / "b" / "results.h5") as fb:
        ta, tb = fio.read_table(fa["rheology"], "flow"), fio.read_table(fb["rheology"], "flow")
    for k in ta:
        np.testing.assert_array_equal(ta[k], tb[k])  # per-point seeds: order and pool do not matter


def test_hard_kill_midway_then_resume(logdir, tmp_path):
    out = tmp_path / "out"
    script = (
        "import sys; sys.path.insert(0, %r)\n"
        "import test_pipeline_orchestration as t\n"
        "from forcespace import pipeline as pl\n"
        "pl.run_pipeline(t._cfg(), %r, stages=t._stages(), progress=False, workers=1)\n"
    ) % (str(Path(__file__).parent), str(out))
    env = dict(os.environ, FS_TEST_HANG_AT="3.0")
    proc = subprocess.Popen([sys.executable, "-c", script], env=env)
    try:
        deadline = time.time() + 60
        while not (logdir / "hanging").exists():
            assert time.time() < deadline and proc.poll() is None, "the sweep did not reach the hanging point"
            time.sleep(0.05)
        proc.send_signal(signal.SIGKILL)
        proc.wait(10)
    finally:
        if proc.poll() is None:
            proc.kill()
    first = _calls(logdir)
    finished_before = {tuple(c.split()[1:3]) for c in first if c.startswith("theory")}
    assert len(finished_before) == 4  # φ = 0.74 (3 points) and (0.77, 0.3) finished before the kill
    with fio.open_results(out / "results.h5") as f:  # the study file is intact and holds them
        assert len(fio.list_points(f)) == 4
    pl.run_pipeline(_cfg(), out, stages=_stages(), progress=False, workers=1)
    rerun = _calls(logdir)[len(first) :]
    redone = {tuple(c.split()[1:3]) for c in rerun}
    assert not (redone & finished_before)  # finished points not recomputed
    assert len(redone) == 5
    with fio.open_results(out / "results.h5") as f:
        assert len(fio.list_points(f)) == 9
        assert all(
            pl.read_status(fio.point_group(f, p, s))["theory"]["status"] == "done" for p, s in fio.list_points(f)
        )


def test_dask_local_cluster(logdir, tmp_path):
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=1, threads_per_worker=2, processes=False, dashboard_address=None) as cl:
        rep = pl.run_pipeline(
            _cfg(), tmp_path / "out", stages=_stages(), progress=False, scheduler=cl.scheduler_address
        )
    assert len(rep.statuses) == 9
    assert all(s["theory"]["status"] == "done" for s in rep.statuses.values())
    with fio.open_results(tmp_path / "out" / "results.h5") as f:
        assert fio.read_table(f["rheology"], "flow")["phi"].size == 9


def test_unreachable_scheduler_is_a_clear_error(logdir, tmp_path):
    pytest.importorskip("distributed")
    with pytest.raises(pl.PipelineError, match="cannot reach the Dask scheduler at tcp://127.0.0.1:9"):
        pl.run_pipeline(_cfg(), tmp_path / "out", stages=_stages(), progress=False, scheduler="tcp://127.0.0.1:9")


def test_failing_stage_is_recorded_and_blocks_dependents(logdir, tmp_path):
    def _fail(cfg, point, ctx):
        raise RuntimeError("boom")

    stages = [
        pl.Stage("simulation", stand_in_simulation, _avail, ("simulation",)),
        pl.Stage("tiling", _fail, _avail, ("tiling",), ("simulation",)),
        pl.Stage("g2", _noop, _avail, ("g2",), ("tiling",)),
    ]
    st = pl.run_point(_cfg().data, 0.74, 0.3, tmp_path / "out", stages=stages)
    assert st["tiling"]["status"] == "failed" and "boom" in st["tiling"]["reason"]
    assert st["g2"]["status"] == "blocked" and "tiling" in st["g2"]["reason"]
    assert st["simulation"]["status"] == "done"


@pytest.mark.parametrize("workers", [1, 2])
def test_ctrl_c_stops_cleanly_keeping_finished_points(logdir, tmp_path, workers):
    out = tmp_path / "out"
    script = (
        "import sys; sys.path.insert(0, %r)\n"
        "import test_pipeline_orchestration as t\n"
        "from forcespace import pipeline as pl\n"
        "rep = pl.run_pipeline(t._cfg(), %r, stages=t._stages(), progress=False, workers=%d)\n"
        "sys.exit(130 if rep.interrupted else 0)\n"
    ) % (str(Path(__file__).parent), str(out), workers)
    env = dict(os.environ, FS_TEST_HANG_AT="3.0")
    proc = subprocess.Popen([sys.executable, "-c", script], env=env, start_new_session=True)
    try:
        deadline = time.time() + 90
        while not (logdir / "hanging").exists():
            assert time.time() < deadline and proc.poll() is None, "the sweep did not reach the hanging point"
            time.sleep(0.05)
        time.sleep(0.3)
        os.killpg(proc.pid, signal.SIGINT)  # Ctrl-C reaches the whole process group
        rc = proc.wait(60)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
    assert rc == 130
    with fio.open_results(out / "results.h5") as f:
        pts = fio.list_points(f)
        assert len(pts) >= 1 and (0.77, 3.0) not in pts
    assert not list((out / "points").glob(".*.tmp"))  # no temporary file left behind
