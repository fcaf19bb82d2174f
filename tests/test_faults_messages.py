"""Issue 32, case 7 and the smaller faults: each message names what the user gave and says what
is wrong in words (a NaN in one coordinate, ``--kn``, an infinite stress, an empty path, a
string of snapshot strains, a results path that is not one, a pipeline output directory in the
way), a run stopped by a failed write is not called killed, the fit's optimizer does not leak
scipy's overflow warnings, a SIGTERM stop does not tell the user to press Ctrl-C, and
``forcespace info`` prints its summary as it goes."""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import sys
import threading
import time
import warnings
from pathlib import Path

import numpy as np
import pytest
from fsfaults import file_size_limit, is_root, small_tmpfs

import forcespace as fs
from forcespace import cli, io, store
from forcespace.errors import ParameterError

DATA = Path(__file__).parent / "data" / "lfdem"
NAME = "D2N500VF0.78Bidi1.4_0.5Square_1__params_stress10r_shear"
RUN = dict(phi=0.76, stress=10.0, n=48, strain=0.01, check_only=True)
SIM = ["simulate", "--phi", "0.76", "--stress", "1", "--n", "48", "--seed", "2", "--quiet"]


def _cli(*args, preexec_fn=None, timeout=180, cwd=None):
    return subprocess.run(
        [sys.executable, "-m", "forcespace.cli", *args],
        capture_output=True,
        text=True,
        timeout=timeout,
        preexec_fn=preexec_fn,
        cwd=cwd,
    )


# -------------------------------------------------------------------------- 7: a NaN in one coordinate
@pytest.mark.parametrize("row", [[np.nan, 1.0], [1.0, np.inf]])
def test_a_position_row_with_one_non_finite_coordinate_is_named(row):
    """``~np.isfinite(x).any(axis=1)`` negated the row's "any finite" (an IndexError for a row
    with one NaN): the row with a non-finite coordinate is named."""
    pos = np.array([[0.0, 0.0], row, [2.0, 2.0]])
    with pytest.raises(ParameterError, match=r"positions\[1\] is not finite"):
        fs.Snapshot.from_arrays(pos, np.ones(3), (10.0, 10.0), np.zeros((0, 2), dtype=np.int64), {})


def test_an_lfdem_position_with_one_nan_is_one_line(tmp_path):
    for kind in ("par", "int", "data", "st"):
        shutil.copy(DATA / f"{kind}_{NAME}.dat", tmp_path / f"{kind}_{NAME}.dat")
    par = tmp_path / f"par_{NAME}.dat"
    text = par.read_text()
    first = "0 1 -8.36009 0 -0.700047 "
    assert first in text
    par.write_text(text.replace(first, "0 1 nan 0 -0.700047 ", 1))  # x of particle 0; its z (our y) is finite
    r = _cli("import-lfdem", str(tmp_path / NAME), "--out", str(tmp_path / "imp.h5"))
    assert r.returncode == 1, r.stderr[-2000:]
    assert "Traceback" not in r.stderr and "IndexError" not in r.stderr, r.stderr[-2000:]
    assert "not finite" in r.stderr and "positions[0]" in r.stderr, r.stderr


# -------------------------------------------------------------------------- the names and words of errors
@pytest.mark.parametrize("kn", [0, -1.0, float("nan")])
def test_kn_errors_name_kn(kn):
    with pytest.raises(ParameterError) as e:
        fs.simulate(**RUN, kn=kn)
    assert str(e.value).startswith(f"kn = {kn!r} "), str(e.value)
    assert "kn_fixed" not in str(e.value)


def test_cli_kn_and_toml_kn_errors_name_kn(tmp_path, capsys):
    assert cli.main([*SIM, "--strain", "0.01", "--kn", "0", "--out", str(tmp_path / "k.h5")]) == 1
    err = capsys.readouterr().err
    assert "kn = 0.0 is out of range" in err and "kn_fixed" not in err, err
    from forcespace.config import ConfigError, load_config

    toml = tmp_path / "c.toml"
    toml.write_text("[simulation.extra]\nkn = 0.0\n")
    with pytest.raises(ConfigError) as e:
        load_config(toml, preset="smoke")
    assert "simulation.extra.kn: kn = 0.0 is out of range" in str(e.value) and "kn_fixed" not in str(e.value)


@pytest.mark.parametrize("value", [float("inf"), float("-inf"), float("nan")])
def test_a_non_finite_stress_is_said_to_be_not_finite(value):
    with pytest.raises(ParameterError) as e:
        fs.simulate(**dict(RUN, stress=value))
    msg = str(e.value)
    assert "not finite" in msg and "stress > 0" in msg, msg
    with pytest.raises(ParameterError, match="mu_f = inf is not finite"):
        fs.simulate(**RUN, mu_f=float("inf"))
    with pytest.raises(ParameterError, match="jam_steps = inf is not finite"):  # an int parameter: was OverflowError
        fs.simulate(**RUN, jam_steps=float("inf"))


def test_snapshot_strains_as_a_string_is_refused_as_a_whole():
    with pytest.raises(ParameterError) as e:
        fs.simulate(**RUN, snapshot_strains="0.005")
    msg = str(e.value)
    assert "'0.005'" in msg and "list" in msg and "'.'" not in msg, msg
    for one in (0.005, np.float64(0.005), np.array([0.005]), [0.005], None):  # one number is one strain
        fs.simulate(**RUN, snapshot_strains=one)


@pytest.mark.parametrize("bad", [5, 1.5, b"run.h5", ["run.h5"], ""])
def test_a_results_argument_that_is_not_a_path_is_a_parameter_error(bad):
    """``results=5`` passed the checks and reached ``os.fspath`` at the start of the run: a raw
    TypeError; ``""`` is not the current directory."""
    with pytest.raises(ParameterError, match="results") as e:
        fs.simulate(**RUN, results=bad)
    assert ("empty" in str(e.value)) == (bad == ""), str(e.value)


# -------------------------------------------------------------------------- an empty path
def test_an_empty_out_says_the_path_is_empty(tmp_path, capsys):
    assert cli.main([*SIM, "--strain", "0.01", "--out", ""]) == 1
    assert cli.main(["info", ""]) == 1
    assert cli.main(["import-lfdem", str(DATA / NAME), "--out", ""]) == 1
    lines = [x for x in capsys.readouterr().err.splitlines() if "error:" in x]
    assert len(lines) == 3, lines
    for line in lines:
        assert "empty" in line and "not a regular file" not in line and ". :" not in line, line
    with pytest.raises(io.ResultsFileError, match="empty"):
        with io.open_results(""):
            pass
    with pytest.raises(io.ResultsWriteError, match="empty"):
        io.check_writable("")


def test_an_empty_pipeline_out_is_refused_not_run_in_the_current_directory(tmp_path):
    r = _cli("pipeline", "--preset", "smoke", "--out", "", cwd=tmp_path)
    assert r.returncode == 1, (r.stdout[-2000:], r.stderr[-2000:])
    assert "empty" in r.stderr and "stage" not in r.stdout, (r.stdout, r.stderr)
    assert list(tmp_path.iterdir()) == []  # it ran the sweep in "." before


# -------------------------------------------------------------------------- the pipeline's output directory
def _pipeline(out, capsys):
    rc = cli.main(["pipeline", "--preset", "smoke", "--out", str(out)])
    cap = capsys.readouterr()
    return rc, cap.out, [x for x in cap.err.splitlines() if x.strip()]


def test_a_pipeline_out_in_the_way_is_one_line_before_the_stage_lines(tmp_path, capsys):
    afile = tmp_path / "afile"
    afile.write_text("x")
    taken = tmp_path / "taken"
    taken.mkdir()
    (taken / "points").write_text("not a directory")
    for out, words in (
        (afile, f"{afile} is a file, not a directory"),
        (afile / "sub", f"{afile} (above {afile / 'sub'}) is a file"),
        (taken, f"{taken / 'points'} is a file"),
    ):
        rc, stdout, err = _pipeline(out, capsys)
        assert rc == 1 and len(err) == 1, (stdout, err)
        assert words in err[0] and "Errno" not in err[0], err
        assert "stage " not in stdout, stdout  # refused before the work's first lines
    assert sorted(p.name for p in taken.iterdir()) == ["points"]  # nothing created (no lock, no config)


def test_a_read_only_pipeline_out_is_one_line_before_the_stage_lines(capsys):
    if not is_root():
        pytest.skip("a read-only mount needs root")
    with small_tmpfs(256, read_only=True) as ro:
        for out in (ro / "study", ro):
            rc, stdout, err = _pipeline(out, capsys)
            assert rc == 1 and len(err) == 1, (stdout, err)
            assert "Read-only file system" in err[0] and "Errno" not in err[0] and str(out) in err[0], err
            assert "stage " not in stdout, stdout


# -------------------------------------------------------------------------- a full disk is not a kill
def test_info_tells_a_run_stopped_by_a_failed_write_from_a_killed_one(tmp_path, capsys):
    """A commit the disk refuses leaves the file at its last mid-run checkpoint, as a SIGKILL
    does: the run records the failure beside the file (best effort), info says so, and the next
    commit that succeeds removes the record."""
    path = tmp_path / "run.h5"
    args = [*SIM, "--strain", "0.3", "--checkpoint-every", "0.02", "--out", str(path)]
    r = _cli(*args, preexec_fn=file_size_limit(40_000))
    assert r.returncode == 1 and "left unchanged" in r.stderr, r.stderr[-2000:]
    with io.open_results(path) as f:  # the file alone reads like a killed run
        assert io.read_attr(f["points"][next(iter(f["points"]))]["simulation"], "outcome") == "running"
    assert cli.main(["info", str(path)]) == 0
    out = capsys.readouterr().out
    assert "stopped by a failed write, not killed" in out and "File too large" in out, out
    assert "ulimit -f" in out and "killed (its process" not in out, out
    r = _cli(*args)  # resumed without the limit: the record goes
    assert r.returncode == 0, r.stderr[-2000:]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run.h5"]
    assert cli.main(["info", str(path)]) == 0
    assert "finished at strain" in capsys.readouterr().out


# -------------------------------------------------------------------------- the fit's overflow
def _synthetic_g2(trial: int):
    """The g2 of draw ``trial`` of a fixed sequence of noisy Eq. 18 curves (draw 69 made the
    optimizer try a step whose cost overflowed: "overflow encountered in dot"; draw 27 ends at
    a = 1e-6, its lower bound, where H = C(e^{1/a} - 1) is infinite)."""
    rng = np.random.default_rng(1)
    h = np.linspace(0.01, 0.5, 25)
    for _ in range(trial + 1):
        c, a, b = rng.uniform(0.01, 10), rng.uniform(0.05, 2), rng.uniform(1, 500)
        y = fs.fitting.g2_peak(h, c, a, b)
        err = 0.05 * np.abs(y) + rng.uniform(0.01, 0.5)
        y = y + err * rng.normal(size=h.size) * rng.uniform(0, 3)
    return h, y, err


def test_the_fit_does_not_leak_the_optimizers_overflow():
    h, y, err = _synthetic_g2(69)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # "overflow encountered in dot" (scipy's trf) was a RuntimeWarning
        fit = fs.fit_g2_peak(h, y, err)
        s = fit.summary()
    # The fit still reaches the least-squares minimum: the model's overflow is a step the
    # optimizer shortens, not an early stop. The minimum lies in a flat valley: its recorded
    # parameters (one platform's BLAS) and another platform's differ by 0.1-0.2% at a chi2
    # equal to 1e-7 relative (41.1920859 there, 41.1920818 on the 2-core EPYC VM), so the
    # chi2 is the check and the parameters are held to the valley's width.
    ref = np.array([4.46382472e-17, 2.55670130e-02, 2.20739803e-01])
    chi2 = lambda p: float(np.sum(((fs.fitting.g2_peak(h, *p) - y) / err) ** 2))  # noqa: E731
    assert fit.chi2 == pytest.approx(chi2(fit.params), rel=1e-12)
    assert fit.chi2 <= chi2(ref) * (1 + 1e-7)
    assert np.allclose(fit.params, ref, rtol=5e-3)
    assert np.isfinite(s["H"]) and np.isfinite(s["I"])


def test_a_fit_whose_peak_height_overflows_is_refused():
    h, y, err = _synthetic_g2(27)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with pytest.raises(ParameterError, match="degenerate.*peak height"):
            fs.fit_g2_peak(h, y, err)


# -------------------------------------------------------------------------- a SIGTERM is not a Ctrl-C
def _sleeping_job(phi, sigma, report, stop):
    report("simulation", "started")
    t0 = time.monotonic()
    while not stop() and time.monotonic() - t0 < 60:
        time.sleep(0.05)
    raise KeyboardInterrupt


def test_a_sigterm_stop_does_not_say_ctrl_c():
    from forcespace.workerpool import run_pool

    lines = []

    def on_start(point, stage):
        threading.Timer(0.2, os.kill, (os.getpid(), signal.SIGTERM)).start()

    out = run_pool(
        [(0.7, 1.0)],
        1,
        _sleeping_job,
        on_start=on_start,
        on_stage=lambda *a: None,
        on_done=lambda *a: None,
        log=lines.append,
        grace_s=20.0,
    )
    assert out.signals and out.signals[0] == "SIGTERM", out
    stop = [x for x in lines if "stopping" in x]
    assert stop and "SIGTERM" in stop[0] and "Ctrl-C" not in stop[0], lines
    assert "a second SIGTERM" in stop[0], stop


# -------------------------------------------------------------------------- info prints as it goes
def test_summarize_hands_each_line_over_as_it_is_made(tmp_path):
    path = tmp_path / "demo.h5"
    from forcespace.demo import write_demo

    write_demo(path)
    seen = []
    with io.open_results(path) as f:
        lines = store.summarize(f, emit=seen.append)
        assert store.summarize(f) == lines  # without emit: the same lines
    assert seen == lines and lines[0].startswith("file: ")
