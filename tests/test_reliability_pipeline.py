"""Issue 13.2, 13.3 and 13.6 with real processes and signals: Ctrl-C of ``forcespace pipeline``
stops its workers within seconds and starts nothing new, a second Ctrl-C kills them, SIGKILL of
the main process takes the workers down with it, one pipeline per study directory (a lock with
the owner's PID, stale locks taken over), failed points give exit code 1, and everything is
validated before the first task (stand-in stages: tests/pipeline_standins.py)."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pipeline_standins as ps
import pytest

from forcespace import io as fio
from forcespace import pipeline as pl
from forcespace.config import load_config

HERE = Path(__file__).resolve().parent


def _start(args, env, **kw):
    """``forcespace ARGS`` with the stand-in stages, in a session of its own (its process group
    gets the terminal's Ctrl-C, and every process it starts can be found by its session)."""
    return subprocess.Popen(
        [sys.executable, str(HERE / "pipeline_standins.py"), *args],
        env={**os.environ, **env},
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,
        **kw,
    )


def _session_pids(sid: int) -> list[int]:
    """Every process of session ``sid`` (Linux /proc): workers, resource tracker, …"""
    out = []
    for d in Path("/proc").iterdir():
        if not d.name.isdigit():
            continue
        try:
            stat = (d / "stat").read_text()
        except OSError:
            continue
        fields = stat[stat.rindex(")") + 2 :].split()
        if fields[0] != "Z" and int(fields[3]) == sid:  # state, ppid, pgrp, session
            out.append(int(d.name))
    return out


def _assert_no_worker_left(sid: int) -> None:
    """At the main process's exit its workers are gone (joined); the only process it may leave
    for a moment is multiprocessing's resource tracker, which ends on its pipe's EOF (the main
    process's exit) — within seconds on a loaded machine, never a worker's lifetime."""
    left = {}
    for pid in _session_pids(sid):
        try:
            left[pid] = (Path("/proc") / str(pid) / "cmdline").read_bytes().replace(b"\0", b" ").decode()
        except OSError:
            continue
    workers = {pid: cmd for pid, cmd in left.items() if "resource_tracker" not in cmd}
    assert not workers, f"worker processes outlived the pipeline: {workers}"
    _wait_for(lambda: not _session_pids(sid), 5, None, "the resource tracker to end")


def _wait_for(cond, timeout, proc=None, what=""):
    deadline = time.time() + timeout
    while not cond():
        if proc is not None and proc.poll() is not None:
            raise AssertionError(f"the pipeline ended early ({what}): {proc.communicate()}")
        assert time.time() < deadline, f"timed out waiting for {what}"
        time.sleep(0.05)


def _kill_session(proc):
    for pid in _session_pids(proc.pid):
        try:
            os.kill(pid, signal.SIGKILL)
        except OSError:
            pass


@pytest.fixture
def study(tmp_path):
    log = tmp_path / "log"
    log.mkdir()
    cfg = ps.config_toml(tmp_path / "c.toml")
    return tmp_path, log, cfg


def _running(log, n):
    return lambda: len([c for c in ps.calls(log) if c[0] == "start"]) >= n


@pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="needs /proc")
def test_ctrl_c_stops_the_workers_within_seconds_and_starts_nothing_new(study):
    """13.2: a point queued at the moment of Ctrl-C used to start and run all its stages."""
    tmp, log, cfg = study
    out = tmp / "out"
    proc = _start(
        ["pipeline", "--config", str(cfg), "--out", str(out)], {"FS_TEST_LOG_DIR": str(log), "FS_TEST_SLEEP": "30"}
    )
    try:
        _wait_for(_running(log, 2), 60, proc, "two points running")
        t_int = time.time()
        os.killpg(proc.pid, signal.SIGINT)  # Ctrl-C: the terminal signals the whole process group
        out_text, err = proc.communicate(timeout=20)
        wall = time.time() - t_int
    finally:
        _kill_session(proc)
    assert proc.returncode == 130, err
    assert wall < 10
    starts = [c for c in ps.calls(log) if c[0] == "start"]
    assert len(starts) == 2 and all(float(c[5]) < t_int for c in starts)  # no point started after ^C
    _assert_no_worker_left(proc.pid)
    assert "study file: none yet (no point finished)" in out_text  # not a file that does not exist
    assert not (out / "results.h5").exists()
    assert "kept: nothing" in out_text or "kept in" in out_text
    assert "interrupted: rerun the same command to resume" in err
    assert not list((out / "points").glob(".*.tmp"))


@pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="needs /proc")
def test_ctrl_c_keeps_finished_points_and_says_what_was_kept(study):
    tmp, log, cfg = study
    out = tmp / "out"
    env = {"FS_TEST_LOG_DIR": str(log), "FS_TEST_SLEEP": "0"}
    assert (
        subprocess.run(
            [sys.executable, str(HERE / "pipeline_standins.py"), "pipeline", "--config", str(cfg), "--out", str(out)],
            env={**os.environ, **env},
            capture_output=True,
            timeout=120,
        ).returncode
        == 0
    )
    ps.config_toml(cfg, sigma=(0.3, 3.0, 100.0, 1000.0))  # three new points (σ = 1000)
    proc = _start(["pipeline", "--config", str(cfg), "--out", str(out)], {**env, "FS_TEST_SLEEP": "30"})
    try:
        _wait_for(_running(log, 9 * 2 + 2), 60, proc, "two new points running")
        os.killpg(proc.pid, signal.SIGINT)
        out_text, err = proc.communicate(timeout=20)
    finally:
        _kill_session(proc)
    assert proc.returncode == 130, err
    assert f"study file: {out / 'results.h5'}" in out_text
    assert "kept in" in out_text and "phi=0.7400_sigma=0.3: simulation done, theory done" in out_text
    with fio.open_results(out / "results.h5") as f:
        assert len(fio.list_points(f)) == 9


@pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="needs /proc")
def test_a_second_ctrl_c_kills_workers_that_do_not_stop(study):
    """13.2: the second Ctrl-C was ignored (the sweep waited for the whole point)."""
    tmp, log, cfg = study
    env = {"FS_TEST_LOG_DIR": str(log), "FS_TEST_SLEEP": "60", "FS_TEST_STUBBORN": "1"}
    proc = _start(["pipeline", "--config", str(cfg), "--out", str(tmp / "out")], env)
    try:
        _wait_for(_running(log, 2), 60, proc, "two points running")
        os.killpg(proc.pid, signal.SIGINT)
        time.sleep(1.0)
        assert proc.poll() is None  # the stubborn workers keep it waiting
        t2 = time.time()
        os.kill(proc.pid, signal.SIGINT)  # the second Ctrl-C
        out_text, err = proc.communicate(timeout=15)
        wall = time.time() - t2
    finally:
        _kill_session(proc)
    assert proc.returncode == 130 and wall < 5, err
    assert "killed the workers of 2 point(s)" in err
    _assert_no_worker_left(proc.pid)


@pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="needs /proc")
def test_sigkill_of_the_main_process_takes_its_workers_down(study):
    """13.3: workers (and the resource tracker) outlived a SIGKILL of the main process and went
    on writing their point files; a rerun raced with them."""
    tmp, log, cfg = study
    out = tmp / "out"
    env = {"FS_TEST_LOG_DIR": str(log), "FS_TEST_SLEEP": "30"}
    proc = _start(["pipeline", "--config", str(cfg), "--out", str(out)], env)
    try:
        _wait_for(_running(log, 2), 60, proc, "two points running")
        workers = {int(c[4]) for c in ps.calls(log)}
        assert proc.pid not in workers and len(workers) == 2
        proc.kill()
        proc.wait(10)
        _wait_for(lambda: not _session_pids(proc.pid), 5, None, "every process of the pipeline to end")
    finally:
        _kill_session(proc)
    assert not [c for c in ps.calls(log) if c[0] == "end"]  # no stand-in finished after the kill
    # a rerun resumes: the killed points from the start, the others not started yet
    r = subprocess.run(
        [sys.executable, str(HERE / "pipeline_standins.py"), "pipeline", "--config", str(cfg), "--out", str(out)],
        env={**os.environ, **env, "FS_TEST_SLEEP": "0"},
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert r.returncode == 0, r.stderr
    assert "a stale lock of a pipeline that is no longer running was replaced" in r.stderr
    with fio.open_results(out / "results.h5") as f:
        assert len(fio.list_points(f)) == 9


@pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="needs /proc")
def test_a_second_pipeline_on_the_same_directory_is_refused(study):
    """13.3: a second pipeline on the same --out recomputed everything and reported failures."""
    tmp, log, cfg = study
    out = tmp / "out"
    env = {"FS_TEST_LOG_DIR": str(log), "FS_TEST_SLEEP": "30"}
    first = _start(["pipeline", "--config", str(cfg), "--out", str(out)], env)
    try:
        _wait_for(_running(log, 2), 60, first, "the first pipeline running")
        second = subprocess.run(
            [sys.executable, str(HERE / "pipeline_standins.py"), "pipeline", "--config", str(cfg), "--out", str(out)],
            env={**os.environ, **env},
            capture_output=True,
            text=True,
            timeout=60,
        )
        assert second.returncode == 1
        assert f"{out} is in use by another forcespace pipeline (PID {first.pid} on" in second.stderr
        assert "Traceback" not in second.stderr
        assert first.poll() is None  # undisturbed
        assert len([c for c in ps.calls(log) if c[0] == "start"]) == 2  # the second started nothing
        os.killpg(first.pid, signal.SIGINT)
        first.communicate(timeout=20)
    finally:
        _kill_session(first)


def test_workers_left_by_a_killed_pipeline_hold_off_a_rerun(tmp_path, monkeypatch):
    """A rerun waits for workers of an earlier run on the same directory (here: a process that
    holds the workers' lock like a worker does), and refuses if they do not end."""
    out = tmp_path / "out"
    out.mkdir()
    holder = subprocess.Popen(
        [
            sys.executable,
            "-c",
            "import sys, time; from forcespace.pipeline.locks import hold_workers_lock; "
            f"fd = hold_workers_lock({str(out)!r}); print('held', flush=True); time.sleep(60)",
        ],
        stdout=subprocess.PIPE,
        text=True,
    )
    try:
        assert holder.stdout.readline().strip() == "held"
        cfg = load_config(overrides={"study": {"phi": [0.74], "sigma": [1.0]}, "execution": {"plots": False}})
        t0 = time.time()
        with pytest.raises(pl.PipelineError, match="worker processes of an earlier pipeline"):
            pl.run_pipeline(cfg, out, stages=ps.stages(), progress=False, workers=2, worker_wait_s=1.0)
        assert time.time() - t0 < 10
    finally:
        holder.kill()
        holder.wait()
    rep = pl.run_pipeline(cfg, out, stages=ps.stages(), progress=False, workers=2, worker_wait_s=1.0)
    assert not rep.failed and rep.statuses["phi=0.7400_sigma=1"]["theory"]["status"] == "done"


def test_a_worker_that_dies_is_recorded_and_the_sweep_goes_on(tmp_path, monkeypatch):
    monkeypatch.setenv("FS_TEST_DIE_AT", "3.0")
    cfg = load_config(overrides={"study": {"phi": [0.74, 0.77], "sigma": [0.3, 3.0]}, "execution": {"plots": False}})
    rep = pl.run_pipeline(cfg, tmp_path / "out", stages=ps.stages(), progress=False, workers=2)
    assert set(rep.failed) == {"phi=0.7400_sigma=3", "phi=0.7700_sigma=3"}
    for name in rep.failed:
        rec = rep.statuses[name]["simulation"]
        assert rec["status"] == "failed" and "the worker process died (killed by SIGKILL)" in rec["reason"]
    assert rep.statuses["phi=0.7700_sigma=0.3"]["theory"]["status"] == "done"


def test_failed_points_give_exit_code_1(study):
    """13.6: the pipeline exited 0 when points failed."""
    tmp, log, cfg = study
    r = subprocess.run(
        [sys.executable, str(HERE / "pipeline_standins.py"), "pipeline", "--config", str(cfg), "--out", str(tmp / "o")],
        env={**os.environ, "FS_TEST_LOG_DIR": str(log), "FS_TEST_FAIL_AT": "3.0"},
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert r.returncode == 1, r.stderr
    assert "failed: phi=0.7700_sigma=3: simulation: RuntimeError: stand-in failure" in r.stdout
    assert "3 point(s) failed" in r.stderr
    with fio.open_results(tmp / "o" / "results.h5") as f:  # the other points are there, and the study
        assert len(fio.list_points(f)) == 9 and "rheology" in f


def test_a_stale_lock_file_is_taken_over(tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    dead = subprocess.Popen([sys.executable, "-c", "pass"])
    dead.wait()
    (out / pl.LOCK_NAME).write_text(f'{{"pid": {dead.pid}, "host": "{os.uname().nodename}", "command": "x"}}')
    msgs = []
    cfg = load_config(overrides={"study": {"phi": [0.74], "sigma": [1.0]}, "execution": {"plots": False}})
    pl.run_pipeline(cfg, out, stages=ps.stages(), progress=False, workers=1, log=msgs.append)
    assert any("stale lock" in m and f"PID {dead.pid}" in m for m in msgs)
    assert (out / pl.LOCK_NAME).read_text() == ""  # released


@pytest.mark.parametrize(
    "over, needle",
    [
        ({"simulation": {"extra": {"checkpoint_every": -1.0}}}, "checkpoint_every"),
        ({"simulation": {"extra": {"chunk_steps": 0}}}, "chunk_steps"),
        ({"simulation": {"n_particles": 8}}, "box"),
        ({"simulation": {"extra": {"kn": 100.0, "kn_fixed": 200.0}}}, "kn"),
        ({"study": {"phi": [0.85]}}, "study.phi value 0.85 out of range"),
    ],
)
def test_everything_is_validated_before_the_first_task(tmp_path, over, needle):
    """13.6: [simulation.extra] values and a box too small for the interaction range passed the
    configuration and failed at run time (a stage failure per point)."""
    with pytest.raises(pl.ConfigError, match=needle):
        load_config(overrides=over)


def test_an_invalid_input_file_leaves_nothing_behind(tmp_path, capsys):
    """13.9: an invalid [input] file left OUT/points/ behind."""
    from forcespace import cli

    bad = tmp_path / "not-results.h5"
    bad.write_text("not hdf5")
    for inp in (tmp_path / "missing.h5", bad):
        cfg = tmp_path / "c.toml"
        cfg.write_text(f'[input]\nfile = "{inp}"\n[study]\nphi = []\nsigma = []\n')
        out = tmp_path / "out"
        assert cli.main(["pipeline", "--config", str(cfg), "--out", str(out)]) == 1
        assert str(inp) in capsys.readouterr().err
        assert not out.exists()


def test_the_paper_preset_asks_before_it_starts(tmp_path, monkeypatch):
    """Usability: --preset paper started 574 CPU-hours without asking."""
    r = subprocess.run(
        [sys.executable, "-m", "forcespace.cli", "pipeline", "--preset", "paper", "--out", str(tmp_path / "o")],
        stdin=subprocess.DEVNULL,
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert r.returncode == 1 and "pass --yes" in r.stderr and "CPU hours" in r.stderr
    assert not (tmp_path / "o").exists()
    import pty

    master, slave = pty.openpty()
    p = subprocess.Popen(
        [sys.executable, "-m", "forcespace.cli", "pipeline", "--preset", "paper", "--out", str(tmp_path / "o")],
        stdin=slave,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    os.close(slave)
    time.sleep(0.2)
    os.write(master, b"n\n")
    out_text, err = p.communicate(timeout=60)
    os.close(master)
    assert p.returncode == 1 and "not started" in err and not (tmp_path / "o").exists()
    from forcespace import cli

    called = {}

    def fake(cfg, out, **kw):
        called["points"] = len(cfg.points)
        return pl.SweepReport(None)

    monkeypatch.setattr(pl, "run_pipeline", fake)
    assert cli.main(["pipeline", "--preset", "paper", "--yes", "--out", str(tmp_path / "o")]) == 0
    assert called["points"] == 110


def test_a_full_disk_stops_the_sweep_with_one_clear_error(study):
    """Every write past 80 kB fails (RLIMIT_FSIZE, as a full disk): the study file cannot take
    the next point; the sweep stops, exit code 1, the files as they were, no traceback."""
    from fsfaults import file_size_limit

    tmp, log, cfg = study
    out = tmp / "out"
    r = subprocess.run(
        [sys.executable, str(HERE / "pipeline_standins.py"), "pipeline", "--config", str(cfg), "--out", str(out)],
        env={**os.environ, "FS_TEST_LOG_DIR": str(log)},
        capture_output=True,
        text=True,
        timeout=120,
        preexec_fn=file_size_limit(80_000),
    )
    assert r.returncode == 1, r.stderr[-2000:]
    assert "Traceback" not in r.stderr and "results.h5: cannot write: File too large" in r.stderr
    assert "stopped: " in r.stderr and "kept in" in r.stdout
    with fio.open_results(out / "results.h5") as f:  # intact, with the points merged before
        assert 1 <= len(fio.list_points(f)) < 9
    assert not list(out.glob(".*.tmp")) and not list((out / "points").glob(".*.tmp"))


def _jammed_simulation(cfg, point, ctx):
    fio.write_attrs(point.require_group("simulation").require_group("summary"), {"outcome": "jammed"})
    return {"outcome": "jammed"}


def test_a_point_jammed_before_its_first_snapshot_is_not_a_failure(tmp_path):
    """The tiling of a point that shear jammed before its first snapshot is ``not_applicable``
    (it used to be ``failed``, which the exit code now reports), the later stages ``blocked``."""
    real = {s.name: s for s in pl.default_stages()}
    stages = [pl.Stage("simulation", _jammed_simulation, ps._avail, ("simulation",)), real["tiling"], real["g2"]]
    cfg = load_config(overrides={"study": {"phi": [0.8], "sigma": [100.0]}, "execution": {"plots": False}})
    rep = pl.run_pipeline(cfg, tmp_path / "out", stages=stages, progress=False, workers=1)
    st = rep.statuses["phi=0.8000_sigma=100"]
    assert st["tiling"]["status"] == "not_applicable" and "shear jammed" in st["tiling"]["reason"]
    assert st["g2"]["status"] == "blocked" and not rep.failed
