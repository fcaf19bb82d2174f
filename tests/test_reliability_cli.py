"""Issue 13.8 and 13.9: the command line's smaller faults — info --demo over an existing file, a
seed beyond 64 bits, import-lfdem's stress, undecodable files, a closed pipe, snapshots and
transients beyond the run, SIGTERM of simulate (a real signal)."""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from lfdem_sample import DATA

import forcespace as fs
from forcespace import cli, io, store

SIM = ["simulate", "--phi", "0.74", "--stress", "10", "--n", "40", "--quiet"]


def _cli(*args, **kw):
    return subprocess.run(
        [sys.executable, "-m", "forcespace.cli", *args], capture_output=True, text=True, timeout=120, **kw
    )


def test_info_demo_does_not_overwrite_an_existing_file(tmp_path, capsys):
    """13.8: ``info --demo FILE`` replaced an existing results file without a word."""
    path = tmp_path / "run.h5"
    assert cli.main(SIM + ["--strain", "0.01", "--out", str(path)]) == 0
    before = path.read_bytes()
    capsys.readouterr()
    assert cli.main(["info", "--demo", str(path)]) == 1
    err = capsys.readouterr().err
    assert f"{path} exists" in err and "--demo" in err
    assert path.read_bytes() == before


def test_seed_beyond_64_bits_is_a_clear_error(tmp_path, capsys):
    """13.9: a seed ≥ 2⁶⁴ gave an OverflowError traceback."""
    for seed in (2**64, 2**70):
        assert cli.main(SIM + ["--strain", "0.01", "--seed", str(seed), "--out", str(tmp_path / "s.h5")]) == 1
        err = capsys.readouterr().err
        assert "seed" in err and "2^64" in err and "Traceback" not in err
    with pytest.raises(fs.ParameterError, match="seed"):
        fs.simulate(phi=0.7, n=20, strain=0.01, seed=2**64, progress=False)
    assert not (tmp_path / "s.h5").exists()


@pytest.mark.parametrize("value", ["-5", "0", "nan", "inf"])
def test_import_lfdem_refuses_a_bad_stress(tmp_path, capsys, value):
    """13.9: --stress -5 was accepted (a point sigma=-5) and --stress nan said 'no target stress'."""
    out = tmp_path / "lf.h5"
    assert cli.main(["import-lfdem", DATA, "--out", str(out), "--stress", value]) == 1
    err = capsys.readouterr().err
    assert f"--stress = {value}" in err and "finite number > 0" in err
    assert not out.exists()


def test_import_lfdem_refuses_a_bad_phi(tmp_path, capsys):
    assert cli.main(["import-lfdem", DATA, "--out", str(tmp_path / "lf.h5"), "--phi", "1.5"]) == 1
    assert "--phi = 1.5" in capsys.readouterr().err


def test_undecodable_files_are_named(tmp_path, capsys):
    """13.9: a binary TOML or LF_DEM file gave 'utf-8 codec can't decode ...' without its name."""
    bad = tmp_path / "bad.toml"
    bad.write_bytes(b"[study]\nphi = [0.7\xff]\n")
    assert cli.main(["pipeline", "--config", str(bad), "--out", str(tmp_path / "o")]) == 1
    err = capsys.readouterr().err
    assert f"{bad}: not a text (UTF-8) file" in err
    prefix = tmp_path / "run" / "x"
    prefix.parent.mkdir()
    for kind in ("par", "int", "data", "st"):
        src = next(Path(DATA).glob(f"{kind}_*.dat"))
        shutil.copy(src, prefix.parent / f"{kind}_x.dat")
    par = prefix.parent / "par_x.dat"
    par.write_bytes(par.read_bytes()[:2000] + b"\xff\xfe garbage \x00\x81" + par.read_bytes()[2000:])
    assert cli.main(["import-lfdem", str(prefix), "--out", str(tmp_path / "lf.h5")]) == 1
    err = capsys.readouterr().err
    assert f"{par}" in err and "not a text (UTF-8) file" in err


def test_info_into_a_closed_pipe_is_quiet(tmp_path):
    """13.9: ``forcespace info FILE | head -1`` ended with 'Broken pipe', exit code 1."""
    path = tmp_path / "demo.h5"
    assert cli.main(["info", "--demo", str(path)]) == 0
    for argv in (["info", str(path)], ["info", "--all", str(path)]):
        p = subprocess.Popen(
            [sys.executable, "-m", "forcespace.cli", *argv], stdout=subprocess.PIPE, stderr=subprocess.PIPE
        )
        p.stdout.close()  # the reader is gone before the first line (head -1 after one line)
        err = p.stderr.read().decode()
        assert p.wait(60) == 0 and err == ""
    r = subprocess.run(
        f"{sys.executable} -m forcespace.cli info {path} | head -1", shell=True, capture_output=True, text=True
    )
    assert r.stdout.startswith("file: ") and r.stderr == ""


@pytest.mark.parametrize(
    "extra, needle",
    [
        (["--snapshot", "0.5"], "snapshot_strains: 0.5 is beyond the end of the run"),
        (["--snapshot", "-1"], "snapshot_strains"),
        (["--transient", "0.2"], "transient = 0.2 must be below the end of the run"),
        (["--transient", "-0.1"], "transient"),
    ],
)
def test_snapshots_and_transient_beyond_the_run_are_refused(tmp_path, capsys, extra, needle):
    """13.9: --snapshot and --transient beyond the run were silently accepted."""
    path = tmp_path / "s.h5"
    assert cli.main(SIM + ["--strain", "0.1", "--out", str(path)] + extra) == 1
    assert needle in capsys.readouterr().err
    assert not path.exists()


def test_sigterm_stops_simulate_like_ctrl_c(tmp_path):
    """13.9: SIGTERM ended simulate without a message and without writing what it computed."""
    path = tmp_path / "run.h5"
    argv = [sys.executable, "-m", "forcespace.cli", *SIM, "--strain", "50", "--checkpoint-every", "0.01"]
    p = subprocess.Popen(argv + ["--out", str(path)], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.time() + 60
        while not path.exists():  # the first checkpoint is written: the run is under way
            assert time.time() < deadline and p.poll() is None, p.stderr.read() if p.poll() is not None else ""
            time.sleep(0.05)
        p.send_signal(signal.SIGTERM)
        out, err = p.communicate(timeout=30)
    finally:
        if p.poll() is None:
            p.kill()
    assert p.returncode == 143, (p.returncode, err)
    assert "terminated (SIGTERM)" in err and "Traceback" not in err
    assert "interrupted at strain" in out and f"written to {path}" in out
    with io.open_results(path) as f:
        assert store.read_summary(io.point_group(f, 0.74, 10.0))["outcome"] == "interrupted"
    assert os.path.getsize(path) > 0
