"""The forcespace command: info, info --demo, import-lfdem, usage errors."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from forcespace import cli, io, store
from forcespace.lfdem import read_lfdem

DATA = Path(__file__).parent / "data" / "lfdem"
NAME = "D2N500VF0.78Bidi1.4_0.5Square_1__params_stress10r_shear"


def test_demo_file_is_written_and_described(tmp_path, capsys):
    path = tmp_path / "demo.h5"
    assert cli.main(["info", "--demo", "--all", str(path)]) == 0
    out = capsys.readouterr().out
    assert f"schema_version: {io.SCHEMA_VERSION}" in out
    assert "phi = 0.4500, sigma = 0 [sigma0]" in out
    assert "snapshots/: 3 snapshots, N = 40 particles" in out
    assert "timeseries: table, 3 rows x 4 columns" in out
    assert "shear_stress [sigma0]" in out
    assert "runs: 1" in out and "demo" in out
    # a second call on the existing file describes the same content
    assert cli.main(["info", "--all", str(path)]) == 0
    assert "snapshots/: 3 snapshots" in capsys.readouterr().out
    # without --all: a short summary
    assert cli.main(["info", str(path)]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert len(lines) < 10 and "forcespace info --all" in lines[-1]
    assert "phi = 0.4500, sigma = 0: forcespace info --demo import (3 snapshots, 3 rows)" in "\n".join(lines)


def test_demo_snapshots_are_a_real_repulsive_packing():
    snaps, (lx, ly) = cli.demo_snapshots()
    s0 = snaps[0]
    assert s0.cell.area == pytest.approx(lx * ly)
    assert np.pi * np.sum(s0.radii**2) / (lx * ly) == pytest.approx(cli.DEMO_PARAMS["phi"])
    # non-overlapping: brute-force minimum image over all pairs
    d = s0.positions[None, :, :] - s0.positions[:, None, :]
    d -= np.round(d / (lx, ly)) * (lx, ly)
    r = np.hypot(d[..., 0], d[..., 1]) + np.eye(s0.n_particles) * 1e9
    assert np.all(r > s0.radii[:, None] + s0.radii[None, :])
    for s in snaps:
        v = s.pair_vectors()
        f = s.forces["repulsion"]
        # force of i on j along +n, magnitude F0 a_i a_j/(a_i + a_j) exp(-g/λ)
        rr = np.hypot(*v.T)
        ai, aj = s.radii[s.pairs[:, 0]], s.radii[s.pairs[:, 1]]
        expected = ai * aj / (ai + aj) * np.exp(-np.maximum(rr - ai - aj, 0) / cli.DEMO_PARAMS["repulsion_length"])
        np.testing.assert_allclose(np.einsum("ma,ma->m", v, f) / rr, expected, rtol=1e-12)
        np.testing.assert_allclose(np.abs(v[:, 0] * f[:, 1] - v[:, 1] * f[:, 0]), 0, atol=1e-12)


def test_import_lfdem_round_trips_through_the_results_file(tmp_path, capsys):
    out = tmp_path / "lf.h5"
    for fresh in ([], ["--fresh"]):  # re-import (with --fresh: issue 32) replaces, does not duplicate
        assert cli.main(["import-lfdem", str(DATA / NAME), "--out", str(out)] + fresh) == 0
    assert "imported 2 snapshots and a 116-row time series" in capsys.readouterr().out
    run = read_lfdem(DATA / NAME)
    with io.open_results(out) as f:
        assert io.list_points(f) == [(0.78, 10.0)]
        sim = io.stage_group(io.point_group(f, 0.78, 10.0), "simulation")
        names = store.list_snapshots(sim["snapshots"])
        assert names == ["0000", "0001"]
        for name, s in zip(names, run.snapshots):
            back = store.read_snapshot(sim["snapshots"][name])
            np.testing.assert_array_equal(back.positions, s.positions)
            for kind in s.forces:
                np.testing.assert_array_equal(back.forces[kind], s.forces[kind])
            np.testing.assert_array_equal(back.virial(), s.virial())
        ts = io.read_table(sim, "timeseries")
        assert io.read_table_units(sim, "timeseries") == run.timeseries_units
        np.testing.assert_array_equal(ts["shear_stress"], run.timeseries["shear_stress"])
        assert len(io.read_provenance(f)) == 2
    assert cli.main(["info", "--all", str(out)]) == 0
    text = capsys.readouterr().out
    assert "phi = 0.7800, sigma = 10 [sigma0]" in text and "1212..1218 pairs" in text


def test_bad_files_give_a_message_and_exit_code_1(tmp_path, capsys):
    bad = tmp_path / "bad.h5"
    bad.write_text("not hdf5")
    assert cli.main(["info", str(bad)]) == 1
    err = capsys.readouterr().err
    assert "bad.h5" in err and "not a readable HDF5 file" in err and "Traceback" not in err
    assert cli.main(["import-lfdem", str(tmp_path / "nope"), "--out", str(tmp_path / "o.h5")]) == 1
    assert "missing required file" in capsys.readouterr().err


@pytest.mark.parametrize(
    "argv", [[], ["info"], ["info", "--max-items", "0", "x.h5"], ["frobnicate"], ["import-lfdem", "prefix"]]
)
def test_bad_usage_exits_with_code_2(argv, capsys):
    try:
        code = cli.main(argv)
    except SystemExit as e:  # argparse exits by itself
        code = e.code
    assert code == 2
    assert "usage" in capsys.readouterr().err


def test_console_script_runs_without_traceback(tmp_path):
    proc = subprocess.run(
        [sys.executable, "-m", "forcespace.cli", "info", str(tmp_path / "absent.h5")],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode == 1
    assert "no such file" in proc.stderr and "Traceback" not in proc.stderr


def test_import_warnings_are_one_line_messages(tmp_path, capsys):
    for kind in ("par", "int", "data", "st"):
        (tmp_path / f"{kind}_{NAME}.dat").write_bytes((DATA / f"{kind}_{NAME}.dat").read_bytes())
    par = tmp_path / f"par_{NAME}.dat"
    par.write_text(par.read_text()[:-3000])
    assert cli.main(["import-lfdem", str(tmp_path / NAME), "--out", str(tmp_path / "o.h5")]) == 0
    err = capsys.readouterr().err
    assert f"forcespace: warning: {par}:521: last snapshot cut off" in err
    assert "LFDEMWarning" not in err
