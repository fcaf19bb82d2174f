"""Issue 13, usability: ``forcespace plot`` of one simulation's file draws its time series and
snapshots; ``forcespace info`` is a short summary with the pipeline's status (``--all`` for
everything); a Snapshot's repr is one line; simulate's progress bar shows rounded strains,
stays at the end and never warns; import warnings are lines of their own, not glued onto the
bar."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pipeline_standins as ps
from lfdem_sample import DATA

import forcespace as fs
from forcespace import cli
from forcespace import pipeline as pl
from forcespace.config import load_config

NAME = next(Path(DATA).glob("par_*.dat")).name[len("par_") : -len(".dat")]


def test_plot_of_a_single_simulation_draws_its_time_series_and_snapshots(tmp_path, capsys):
    """``forcespace plot`` wrote 0 figures for a results file of one simulation."""
    path = tmp_path / "run.h5"
    argv = ["simulate", "--phi", "0.76", "--stress", "1", "--n", "40", "--strain", "0.1", "--quiet"]
    assert cli.main(argv + ["--snapshot", "0.05", "--snapshot", "0.1", "--out", str(path)]) == 0
    capsys.readouterr()
    assert cli.main(["plot", str(path), "--out", str(tmp_path / "figs")]) == 0
    assert "wrote 3 figure(s)" in capsys.readouterr().out
    pngs = sorted(p.name for p in (tmp_path / "figs").glob("*.png"))
    assert pngs == [
        "sim_phi=0.7600_sigma=1_snapshot_0000.png",
        "sim_phi=0.7600_sigma=1_snapshot_0001.png",
        "sim_phi=0.7600_sigma=1_timeseries.png",
    ]
    assert all((tmp_path / "figs" / p).stat().st_size > 10_000 for p in pngs)
    # an LF_DEM import too (its own columns)
    lf = tmp_path / "lf.h5"
    assert cli.main(["import-lfdem", DATA, "--out", str(lf)]) == 0
    assert cli.main(["plot", str(lf), "--out", str(tmp_path / "lf")]) == 0
    assert len(list((tmp_path / "lf").glob("sim_*.png"))) == 3


def test_info_is_a_short_summary_with_the_pipeline_status(tmp_path, capsys):
    """``forcespace info`` of the smoke study printed 1600 lines and not the pipeline status."""
    cfg = load_config(overrides={"study": {"phi": [0.74, 0.77, 0.8], "sigma": [0.3, 3.0, 100.0]}})
    pl.run_pipeline(cfg, tmp_path / "out", stages=ps.stages(), progress=False, workers=1, plots=False)
    study = str(tmp_path / "out" / "results.h5")
    assert cli.main(["info", study]) == 0
    short = capsys.readouterr().out.splitlines()
    assert cli.main(["info", "--all", study]) == 0
    full = capsys.readouterr().out.splitlines()
    assert len(short) <= 20 < len(full)
    text = "\n".join(short)
    assert "pipeline (points per stage):" in text and "simulation 9 done" in text and "theory     9 done" in text
    assert "phi = 0.7700, sigma = 3: " in text and "2/2 stages done" in text
    assert short[-1].startswith("(forcespace info --all")


def test_snapshot_repr_is_one_short_line():
    snap = fs.read_lfdem(DATA).snapshots[0]
    text = repr(snap)
    assert "\n" not in text and len(text) < 400
    assert text.startswith("Snapshot(500 particles, ") and "strain 0.9" in text
    assert "array(" not in text


def test_simulate_progress_bar_shows_rounded_strains_stays_and_does_not_warn(tmp_path):
    """The bar showed raw floats (0.17178100000000002/0.3), a clamping warning, and vanished."""
    r = subprocess.run(
        [sys.executable, "-m", "forcespace.cli", "simulate", "--phi", "0.76", "--stress", "1", "--n", "40"]
        + ["--strain", "0.3", "--snapshot", "0.1", "--out", str(tmp_path / "r.h5")],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert r.returncode == 0, r.stderr
    assert "clamping" not in r.stderr and "warning" not in r.stderr
    frames = [f for f in re.split(r"[\r\n]", r.stderr) if f.strip()]
    assert frames and all(not re.search(r"\d\.\d{7,}", f) for f in frames), frames
    assert "100%" in frames[-1] and "strain 0.300/0.300" in frames[-1]  # the last state stays
    assert r.stderr.endswith("\n")


def test_import_warnings_are_lines_of_their_own(tmp_path):
    """Warnings of import-lfdem were glued onto its progress bar ('...snapshot/s]forcespace: warning')."""
    for kind in ("par", "int", "data", "st"):
        (tmp_path / f"{kind}_{NAME}.dat").write_bytes((Path(DATA) / f"{kind}_{NAME}.dat").read_bytes())
    par = tmp_path / f"par_{NAME}.dat"
    par.write_text(par.read_text()[:-3000])
    r = subprocess.run(
        [sys.executable, "-m", "forcespace.cli", "import-lfdem", str(tmp_path / NAME), "--out", str(tmp_path / "o.h5")],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert r.returncode == 0, r.stderr
    assert "forcespace: warning: " in r.stderr
    for m in re.finditer("forcespace: warning: ", r.stderr):
        assert m.start() == 0 or r.stderr[m.start() - 1] in "\r\n", r.stderr[max(0, m.start() - 40) : m.end()]
