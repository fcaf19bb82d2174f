"""The forcespace simulate command: a run into a results file, resume, --fresh, bad input."""

from __future__ import annotations

import numpy as np
import pytest

import forcespace as fs
from forcespace import cli, io, store

BASE = ["simulate", "--phi", "0.74", "--stress", "10", "--n", "40", "--seed", "3", "--quiet"]


def _series(path):
    with io.open_results(path) as f:
        g = io.stage_group(io.point_group(f, 0.74, 10.0), "simulation")
        return io.read_table(g, "timeseries"), io.read_attrs(g["checkpoint"]), len(store.list_snapshots(g["snapshots"]))


def test_simulate_writes_resumes_and_matches_the_api(tmp_path, capsys):
    path = str(tmp_path / "run.h5")
    assert cli.main(BASE + ["--strain", "0.05", "--snapshot", "0.03", "--out", path]) == 0
    out = capsys.readouterr().out
    assert "finished at strain 0.05" in out and "eta_r = " in out and f"written to {path}" in out
    ts, ck, nsnap = _series(path)
    assert nsnap == 1 and ck["strain"] >= 0.05
    # Same as the Python API with the same parameters (same seed: bitwise the same run).
    r = fs.simulate(phi=0.74, stress=10.0, n=40, strain=0.05, seed=3, progress=False)
    assert np.array_equal(ts["viscosity"], r.timeseries["viscosity"])
    # A longer target resumes from the checkpoint: the old rows are kept, new ones appended.
    assert cli.main(BASE + ["--strain", "0.08", "--out", path]) == 0
    ts2, ck2, _ = _series(path)
    assert ck2["strain"] >= 0.08 and ck2["step"] > ck["step"]
    assert np.array_equal(ts2["viscosity"][: len(ts["viscosity"])], ts["viscosity"])
    assert np.all(np.diff(ts2["strain"]) > 0)
    # --fresh starts again from the packing.
    assert cli.main(BASE + ["--strain", "0.02", "--fresh", "--out", path]) == 0
    ts3, ck3, _ = _series(path)
    assert ck3["step"] < ck["step"] and ts3["strain"][-1] < 0.03


def test_simulate_bad_input_names_the_parameter(tmp_path, capsys):
    path = str(tmp_path / "bad.h5")
    assert cli.main(["simulate", "--phi", "0.9", "--stress", "10", "--n", "40", "--out", path, "--quiet"]) == 1
    assert "phi" in capsys.readouterr().err
    assert cli.main(["simulate", "--phi", "0.7", "--stress", "-1", "--n", "40", "--out", path, "--quiet"]) == 1
    assert "stress" in capsys.readouterr().err
    # --n out of range is one line naming it, like --n 1 (issue 23.10: --n 0 printed the usage block)
    assert cli.main(["simulate", "--phi", "0.7", "--stress", "1", "--n", "0", "--out", path]) == 1
    assert "n = 0 is out of range" in capsys.readouterr().err
    with pytest.raises(SystemExit) as e:  # argparse exits by itself: a usage error (not a number)
        cli.main(["simulate", "--phi", "0.7", "--stress", "1", "--n", "many", "--out", path])
    assert e.value.code == 2


def test_resume_with_other_physics_is_refused(tmp_path, capsys):
    path = str(tmp_path / "run.h5")
    assert cli.main(BASE + ["--strain", "0.02", "--out", path]) == 0
    capsys.readouterr()
    assert (
        cli.main(
            [
                "simulate",
                "--phi",
                "0.74",
                "--stress",
                "10",
                "--n",
                "50",
                "--seed",
                "3",
                "--quiet",
                "--strain",
                "0.04",
                "--out",
                path,
            ]
        )
        == 1
    )
    err = capsys.readouterr().err
    assert "n = 50 (checkpoint: 40)" in err and "--fresh" in err
    # The numerics may change on resume (here the integrator); the physics may not.
    assert cli.main(BASE + ["--strain", "0.04", "--integrator", "pc", "--out", path]) == 0
    assert cli.main(BASE + ["--strain", "0.06", "--mu-f", "0.5", "--out", path]) == 1
    assert "mu_f = 0.5 (checkpoint: 1.0)" in capsys.readouterr().err
