"""Issue 23, "what a new user meets": flowcurve validates every point first and fails with a
non-zero exit code, says what each point does and what an interrupt kept (real SIGINTs, to the
process group and to the main process alone); protocol options without their protocol; plots of
protocol runs against their clock; a finished run rerun shorter is left alone; PNGs honour the
umask; the shipped study matched numerically; the smaller faults of item 10; progress bars in a
file."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

import forcespace as fs
from forcespace import cli, io, store
from forcespace import flowcurve as fcm
from forcespace.errors import ParameterError
from forcespace.protocols import Reversal

SIM = ["simulate", "--phi", "0.6", "--stress", "1", "--n", "30", "--seed", "1", "--quiet"]
FLOW = ["flowcurve", "--n", "40", "--seed", "1"]


def _cli(*args, **kw):
    return subprocess.run(
        [sys.executable, "-m", "forcespace.cli", *args], capture_output=True, text=True, timeout=180, **kw
    )


def _one_line_error(err: str, needle: str) -> None:
    lines = [x for x in err.splitlines() if x.strip()]
    assert len(lines) == 1 and needle in lines[0] and "Traceback" not in err and "usage:" not in err, err


# ------------------------------------------------------------------------------------ item 3
def test_flowcurve_refuses_a_bad_point_before_anything_is_created(tmp_path, capsys):
    """23.3: --phi 0.7,0.95 ran the sweep, reported the failed point and exited 0."""
    out = tmp_path / "fc.h5"
    assert cli.main(FLOW + ["--phi", "0.7,0.95", "--stress", "1", "--strain", "0.05", "--out", str(out)]) == 1
    _one_line_error(capsys.readouterr().err, "phi = 0.95 is out of range: 0 < phi <= 0.83")
    assert list(tmp_path.iterdir()) == []
    # the engine's own checks too (here the box of 2 particles against the interaction range)
    assert cli.main(FLOW[:1] + ["--n", "2", "--phi", "0.7", "--stress", "1", "--out", str(out)]) == 1
    _one_line_error(capsys.readouterr().err, "the smallest is n = ")
    assert list(tmp_path.iterdir()) == []


def test_flowcurve_exit_code_is_1_when_a_point_failed(tmp_path, capsys, monkeypatch):
    """23.3: a point failing at run time was reported and the command exited 0."""
    real = fcm.run_point

    def flaky(phi, sigma, **kw):
        if sigma > 1.5:
            raise RuntimeError("the engine gave up")
        return real(phi, sigma, **kw)

    monkeypatch.setattr(fcm, "run_point", flaky)
    out = tmp_path / "fc.h5"
    argv = FLOW + ["--phi", "0.6", "--stress", "1,2", "--strain", "0.05", "--workers", "1", "--out", str(out)]
    assert cli.main(argv + ["--no-figure"]) == 1
    cap = capsys.readouterr()
    assert "failed: phi=0.6000_sigma=2: RuntimeError: the engine gave up" in cap.err
    assert "1 of 2 point(s) failed" in cap.err
    assert "0.6 1 finished" in cap.out  # the other point is there
    assert list(fcm.read_flowcurve(out).table()["sigma"]) == [1.0]


# ------------------------------------------------------------------------------------ item 4
@pytest.mark.parametrize(
    "extra, flag",
    [
        (["--shear-rate", "0.05"], "--shear-rate"),
        (["--ramp", "0.5,2"], "--ramp"),
        (["--reverse-at", "0.1"], "--reverse-at"),
        (["--cycles", "3"], "--cycles"),
        (["--protocol", "rate", "--shear-rate", "0.05", "--hold", "1"], "--hold"),
    ],
)
def test_protocol_options_without_their_protocol_are_refused(tmp_path, capsys, extra, flag):
    """23.4: --shear-rate (and the others) without --protocol were ignored: a stress-controlled run."""
    out = tmp_path / "r.h5"
    assert cli.main(SIM + ["--strain", "0.05", "--out", str(out)] + extra) == 1
    _one_line_error(capsys.readouterr().err, f"{flag} is an option of --protocol")
    assert not out.exists()


def test_a_reversal_beyond_the_end_of_the_run_is_refused(tmp_path, capsys):
    """23.4: --reverse-at 0.5 with --strain 0.3 was accepted and never happened."""
    out = tmp_path / "r.h5"
    argv = SIM + ["--strain", "0.3", "--protocol", "reversal", "--reverse-at", "0.1,0.5", "--shear-rate", "0.05"]
    assert cli.main(argv + ["--out", str(out)]) == 1
    _one_line_error(capsys.readouterr().err, "--reverse-at: 0.5 is not before the end of the run (--strain 0.3")
    assert not out.exists()
    # simulate() may run in segments (resumed to a larger strain later): a warning there
    with pytest.warns(UserWarning, match="happen only if the run is resumed to a larger strain"):
        fs.simulate(phi=0.6, n=30, strain=0.3, protocol=Reversal(at=(0.3,), shear_rate=0.05), check_only=True)


# ------------------------------------------------------------------------------------ item 5
def _span_end(patch) -> float:
    """The right end of an ``axvspan`` (a Rectangle, or a Polygon in older matplotlib)."""
    if hasattr(patch, "get_width"):
        return float(patch.get_x() + patch.get_width())
    return float(np.max(np.asarray(patch.get_xy())[:, 0]))


def test_protocol_runs_are_plotted_against_their_clock_with_their_own_figure(tmp_path, capsys):
    """23.5: reversal and oscillation runs were drawn against the cell strain (curves fold), the
    oscillation's Lissajous and moduli were not drawn, its whole run shaded as transient, and
    the CLI said 'finished at strain 0.000'."""
    import matplotlib

    matplotlib.use("Agg")
    from forcespace.plots.simulation import plot_timeseries

    rev, osc = tmp_path / "rev.h5", tmp_path / "osc.h5"
    argv = SIM + ["--strain", "0.3", "--protocol", "reversal", "--reverse-at", "0.15", "--shear-rate", "0.05"]
    assert cli.main(argv + ["--out", str(rev)]) == 0
    assert "finished at protocol strain 0.300" in capsys.readouterr().out
    argv = SIM + ["--protocol", "oscillation", "--amplitude", "0.05", "--omega", "1", "--cycles", "3"]
    assert cli.main(argv + ["--out", str(osc)]) == 0
    assert "finished at cycle 3.0" in capsys.readouterr().out
    for path, clock, own in ((rev, "protocol_strain", "reversal"), (osc, "cycle", "lissajous")):
        with io.open_results(path) as f:
            point = io.point_group(f, *io.list_points(f)[0])
            ts, transient = store.read_timeseries(point), store.read_summary(point)["transient"]
        fig = plot_timeseries(ts, transient=transient)
        ax = fig.axes[-1]
        x = ax.lines[0].get_xdata()
        assert np.all(np.diff(x) >= 0) and x[-1] == pytest.approx(np.max(ts[clock]))  # no fold
        assert ax.patches and _span_end(ax.patches[0]) == pytest.approx(transient)
        assert transient < x[-1]  # the transient on the same clock: not the whole run shaded
        figs = tmp_path / f"figs_{own}"
        assert cli.main(["plot", str(path), "--out", str(figs)]) == 0
        names = sorted(p.name for p in figs.glob("*.png"))
        assert names == [f"sim_phi=0.6000_sigma=1_{own}.png", "sim_phi=0.6000_sigma=1_timeseries.png"], names
    capsys.readouterr()


# ------------------------------------------------------------------------------------ item 6
def test_a_finished_run_rerun_with_a_shorter_strain_is_left_untouched(tmp_path, capsys):
    """23.6: the rerun rewrote the stored summary (transient, eta_r, steps_per_second 0)."""
    out = tmp_path / "r.h5"
    assert cli.main(SIM + ["--strain", "0.2", "--out", str(out)]) == 0
    before = out.read_bytes()
    capsys.readouterr()
    assert cli.main(SIM + ["--strain", "0.1", "--out", str(out)]) == 0
    cap = capsys.readouterr()
    assert out.read_bytes() == before
    assert "already holds a run to strain 0.2" in cap.err and "left unchanged" in cap.err
    assert "nothing run" in cap.out and "left unchanged" in cap.out
    with pytest.warns(UserWarning, match="left unchanged"):
        r = fs.simulate(phi=0.6, stress=1.0, n=30, seed=1, strain=0.1, results=str(out), resume=True, progress=False)
    assert r.meta["unchanged"] and r.summary["final_strain"] >= 0.2 and out.read_bytes() == before
    # the same strain again (its last step passed 0.2 a little): nothing to compute, no warning, and
    # (issue 32.3) the file is left byte-identical too, its speed and parameters those of the run that ran
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        r = fs.simulate(phi=0.6, stress=1.0, n=30, seed=1, strain=0.2, results=str(out), resume=True, progress=False)
    assert r.meta.get("unchanged") and r.outcome == "finished" and out.read_bytes() == before


# ------------------------------------------------------------------------------------ item 7
def test_pngs_honour_the_umask(tmp_path, capsys):
    """23.7: every PNG was written with mode 0600 (the temporary file's) whatever the umask."""
    run = tmp_path / "r.h5"
    assert cli.main(SIM + ["--strain", "0.05", "--snapshot", "0.05", "--out", str(run)]) == 0
    old = os.umask(0o022)
    try:
        assert cli.main(["plot", str(run), "--out", str(tmp_path / "a")]) == 0
        fc = tmp_path / "fc.h5"
        assert (
            cli.main(FLOW + ["--phi", "0.6", "--stress", "1", "--strain", "0.05", "--workers", "1", "--out", str(fc)])
            == 0
        )
        os.umask(0o027)
        assert cli.main(["plot", str(run), "--out", str(tmp_path / "b")]) == 0
    finally:
        os.umask(old)
    capsys.readouterr()
    modes = {p: p.stat().st_mode & 0o777 for p in [*tmp_path.glob("a/*.png"), fc.with_suffix(".png")]}
    assert len(modes) == 3 and set(modes.values()) == {0o644}, modes
    assert {p.stat().st_mode & 0o777 for p in tmp_path.glob("b/*.png")} == {0o640}


# ------------------------------------------------------------------------------------ item 8
def _flowcurve_proc(tmp_path, *extra):
    out = tmp_path / "fc.h5"
    argv = [sys.executable, "-m", "forcespace.cli", *FLOW, "--phi", "0.6", "--stress", "1,2,3", "--workers", "2"]
    p = subprocess.Popen(
        argv + ["--strain", "200", "--out", str(out), *extra],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,
    )
    return p, out


def _children(pid: int, workers_only: bool = False) -> list[int]:
    """The child processes of ``pid``; ``workers_only``: its spawned multiprocessing workers (not,
    e.g., the ``uname -p`` that ``platform.processor()`` runs while h5py is imported)."""
    import psutil

    out = []
    try:
        for c in psutil.Process(pid).children(recursive=True):
            try:
                if not workers_only or "spawn_main" in " ".join(c.cmdline()):
                    out.append(c.pid)
            except psutil.Error:
                continue
    except psutil.NoSuchProcess:
        pass
    return out


@pytest.mark.parametrize(
    "sig, rc, how", [(signal.SIGINT, 130, "interrupted"), (signal.SIGTERM, 143, "terminated (SIGTERM)")]
)
def test_flowcurve_says_what_starts_and_a_sigint_to_the_main_process_alone_stops_everything(tmp_path, sig, rc, how):
    """23.8: nothing was printed until the first point ended; a SIGINT to the main process alone
    let the workers run on and merged nothing; the interrupt said only 'forcespace: interrupted'.
    SIGTERM: the same, exit code 143."""
    import psutil

    p, out = _flowcurve_proc(tmp_path)
    try:
        os.set_blocking(p.stderr.fileno(), False)
        err, deadline = "", time.time() + 90
        while err.count("started") < 2:  # a line per point as it starts, long before any ends
            assert time.time() < deadline and p.poll() is None, err
            time.sleep(0.1)
            try:
                err += p.stderr.read() or ""
            except TypeError:  # nothing to read yet (non-blocking text stream)
                pass
        assert "phi = 0.6, sigma = 1: started" in err and "finished" not in err
        workers = _children(p.pid)
        assert workers
        deadline = time.time() + 60
        while not any(fcm.point_file(out, 0.6, s).exists() for s in (1.0, 2.0)):  # a checkpoint is written
            assert time.time() < deadline, err
            time.sleep(0.1)
        p.send_signal(sig)  # the main process alone, not its group
        os.set_blocking(p.stderr.fileno(), True)
        rest, errtail = p.communicate(timeout=60)
    finally:
        if p.poll() is None:
            os.killpg(p.pid, signal.SIGKILL)
    err += errtail
    assert p.returncode == rc, err
    assert "Traceback" not in err and f"forcespace flowcurve: {how}; kept:" in err
    assert "kept:" in err and "checkpoint at strain" in err and "phi=0.6000_sigma=3: not started" in err
    assert "resume with: forcespace flowcurve --n 40 --seed 1 --phi 0.6 --stress 1,2,3" in err
    time.sleep(1.0)
    assert not [w for w in workers if psutil.pid_exists(w) and psutil.Process(w).status() != psutil.STATUS_ZOMBIE]
    # resuming continues the interrupted points from their checkpoints
    for s in (1.0, 2.0):
        path = fcm.point_file(out, 0.6, s)
        if path.exists():
            with io.open_results(path) as f:
                assert store.read_checkpoint(io.point_group(f, 0.6, s))["strain"] > 0


def test_flowcurve_on_workers_prints_the_progress_of_the_running_points(tmp_path, monkeypatch):
    """23.8: nothing was printed while the points ran."""
    monkeypatch.setattr(fcm, "PROGRESS_EVERY_S", 0.3)
    lines = []
    # long enough (a few seconds per point on a fast idle machine) for a 0.3 s poll to see a
    # checkpoint while the points run: at strain 3 an idle machine finished both within two polls
    kw = dict(n=40, strain=20.0, seed=1, workers=2, figure=False, log=lines.append)
    fc = fcm.flowcurve(0.6, "1,2", out=tmp_path / "fc.h5", **kw)
    assert len(fc.rows) == 2
    progress = [x for x in lines if x.startswith("running: ")]
    assert progress and all("phi=0.6000_sigma=" in x for x in progress), lines
    assert any(" of 20 (checkpoint)" in x for x in progress), progress
    assert lines.index(progress[0]) < max(i for i, x in enumerate(lines) if "finished" in x)


def test_ctrl_c_while_the_workers_start_is_quiet(tmp_path):
    """23.8: a Ctrl-C (SIGINT to the process group) while the workers started printed two tracebacks."""
    p, out = _flowcurve_proc(tmp_path)
    try:
        deadline = time.time() + 60
        while not _children(p.pid, workers_only=True):  # validated; the workers are being spawned (importing)
            assert time.time() < deadline and p.poll() is None
            time.sleep(0.005)
        os.killpg(p.pid, signal.SIGINT)
        _, err = p.communicate(timeout=60)
    finally:
        if p.poll() is None:
            os.killpg(p.pid, signal.SIGKILL)
    assert p.returncode == 130, err
    assert "Traceback" not in err and "KeyboardInterrupt" not in err, err
    assert "resume with: forcespace flowcurve" in err


# ------------------------------------------------------------------------------------ item 9
def test_the_reference_study_matches_points_numerically():
    """23.9: summary(np.float32(0.76), 10) raised a ResultsFileError blaming the shipped file."""
    ref = fs.reference_study()
    phi, sigma = ref.points[0]
    assert ref.summary(np.float32(phi), np.float32(sigma)) == ref.summary(phi, sigma)
    assert ref.summary(phi * (1 + 1e-9), sigma) == ref.summary(phi, sigma)
    with pytest.raises(ParameterError, match=r"phi = 0\.7612, sigma = 10 sigma0 is not a point of the reference study"):
        ref.summary(0.7612, 10.0)


# ------------------------------------------------------------------------------------ item 10
@pytest.mark.parametrize(
    "n, needle",
    [("0", "n = 0 is out of range: 2 <= n <= 1000000"), ("1", "n = 1 is out of range"), ("2", "the smallest is n = ")],
)
def test_bad_n_is_one_line_naming_the_minimum(tmp_path, capsys, n, needle):
    """23.10: --n 2 explained a cell cut-off; --n 0 printed the usage block (exit 2), --n 1 one line."""
    out = tmp_path / "r.h5"
    assert cli.main(["simulate", "--phi", "0.7", "--stress", "1", "--n", n, "--strain", "0.1", "--out", str(out)]) == 1
    err = capsys.readouterr().err
    _one_line_error(err, needle)
    assert "cutoff" not in err and not out.exists()


def test_info_tells_a_killed_run_from_a_running_one(tmp_path):
    """23.10: forcespace info called a run killed by SIGKILL 'running'."""
    path = tmp_path / "run.h5"
    argv = [sys.executable, "-m", "forcespace.cli", *SIM, "--strain", "50", "--checkpoint-every", "0.01"]
    p = subprocess.Popen(argv + ["--out", str(path)], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    try:
        deadline = time.time() + 60
        while not path.exists():
            assert time.time() < deadline and p.poll() is None
            time.sleep(0.05)
        running = _cli("info", str(path)).stdout
        p.kill()
        p.wait(30)
    finally:
        if p.poll() is None:
            p.kill()
    assert f"running (PID {p.pid})" in running, running
    killed = _cli("info", str(path)).stdout
    assert f"killed (its process {p.pid} is gone; rerun the command to resume)" in killed, killed


def test_a_short_run_says_it_has_no_error_estimate(tmp_path, capsys):
    """23.10: a short run printed 'eta_r = 12.3 ± nan'."""
    assert cli.main(SIM + ["--strain", "0.02", "--out", str(tmp_path / "r.h5")]) == 0
    out = capsys.readouterr().out
    assert "nan" not in out and "(no error estimate: run too short)" in out
    assert fcm.format_value({"x": 1.5, "x_err": 0.25}, "x") == "1.5 ± 0.25"
    # a protocol's results too: an oscillation of one analysed cycle, of none
    argv = SIM + ["--protocol", "oscillation", "--amplitude", "0.05", "--omega", "1"]
    assert cli.main(argv + ["--cycles", "3", "--out", str(tmp_path / "o3.h5")]) == 0
    out = capsys.readouterr().out
    assert "nan" not in out and "G' = 0." in out and "(no error estimate: one cycle)" in out
    assert cli.main(argv + ["--cycles", "2", "--out", str(tmp_path / "o2.h5")]) == 0
    out = capsys.readouterr().out
    assert "nan" not in out and "0 cycles analysed (none whole after the transient cycles)" in out


def test_phi_with_positions_and_complex_positions_are_refused():
    """23.10: phi= was silently ignored with positions=; complex positions were accepted."""
    pos = np.array([[2.0, 2.0], [8.0, 8.0], [14.0, 14.0]])
    kw = dict(radii=[1.0, 1.0, 1.0], box=(20.0, 20.0), strain=0.01, progress=False, check_only=True)
    with pytest.raises(ParameterError, match="phi = 0.5 disagrees with the positions"):
        fs.simulate(phi=0.5, positions=pos, **kw)
    fs.simulate(phi=3 * np.pi / 400, positions=pos, **kw)  # the same area fraction: fine
    with pytest.raises(ParameterError, match="positions must be real numbers"):
        fs.simulate(positions=pos + 1e-3j, **kw)


def test_unwritable_and_file_in_the_way_paths_are_one_line(tmp_path, capsys):
    """23.10: raw '[Errno 2]' / '[Errno 17]' for flowcurve and plot; 'directory ... does not
    exist' when the path's directory is a file."""
    afile = tmp_path / "afile"
    afile.write_text("x")
    run = tmp_path / "r.h5"
    assert cli.main(SIM + ["--strain", "0.02", "--out", str(run)]) == 0
    capsys.readouterr()
    cases = [
        (["simulate", *SIM[1:], "--strain", "0.02", "--out", f"{afile}/x.h5"], f"{afile} is a file, not a directory"),
        ([*FLOW, "--phi", "0.6", "--stress", "1", "--out", f"{afile}/x.h5"], f"{afile} is a file, not a directory"),
        (["plot", str(run), "--out", str(afile)], f"{afile} is a file, not a directory"),
        (["plot", str(run), "--out", f"{afile}/sub"], f"{afile} is a file, not a directory"),
    ]
    for argv, needle in cases:
        assert cli.main(argv) == 1, argv
        err = capsys.readouterr().err
        _one_line_error(err, needle)
        assert "Errno" not in err


def test_plot_fig_flow_of_a_flowcurve_file_draws_it(tmp_path, capsys):
    """23.10: plot --fig flow on a flowcurve file wrote 0 figures with exit code 0."""
    fc = tmp_path / "fc.h5"
    assert (
        cli.main(FLOW + ["--phi", "0.6", "--stress", "1,2", "--strain", "0.05", "--workers", "1", "--out", str(fc)])
        == 0
    )
    assert cli.main(["plot", str(fc), "--fig", "flow", "--out", str(tmp_path / "f")]) == 0
    assert "wrote 1 figure(s)" in capsys.readouterr().out
    assert (tmp_path / "f" / "flow_curves.png").stat().st_size > 10_000
    run = tmp_path / "r.h5"  # nothing to draw for what was asked: exit code 1, saying so
    assert cli.main(SIM + ["--strain", "0.02", "--out", str(run)]) == 0
    capsys.readouterr()
    assert cli.main(["plot", str(run), "--fig", "flow", "--out", str(tmp_path / "g")]) == 1
    assert "none of the figures asked for (--fig flow) could be drawn" in capsys.readouterr().err


# ------------------------------------------------------------------------------------ item 12
def test_a_progress_bar_in_a_file_shows_each_update_once(tmp_path):
    """23.12: a bar written to a file (not a terminal) printed every update twice."""
    log = tmp_path / "err.txt"
    with open(log, "w") as err:
        r = subprocess.run(
            [sys.executable, "-m", "forcespace.cli", *SIM[:-1], "--strain", "1.5", "--out", str(tmp_path / "r.h5")],
            stdout=subprocess.DEVNULL,
            stderr=err,
            timeout=180,
        )
    assert r.returncode == 0
    shown = [x.strip() for x in log.read_text().replace("\r", "\n").split("\n") if "strain " in x]
    assert len(shown) >= 2
    assert all(a != b for a, b in zip(shown, shown[1:])), shown
    positions = [x.split("strain ")[1].split(" ")[0] for x in shown]
    assert len(positions) == len(set(positions)), positions
