"""Sizes, the Monte Carlo's memory, the flow curve's messages and figure (issue 32: items 5, 6, 8,
11, 12, 13 and the smaller `plot fc.h5` and "onset at sigma = none"): every size a user can type
is estimated before work starts and refused above the machine's memory; a flow curve says what
is true about what it wrote; the advertised φ range says what the packing reaches."""

from __future__ import annotations

import importlib
import subprocess
import sys
import time

import numpy as np
import pytest

import forcespace.flowcurve as fcm
from forcespace import io
from forcespace.cli import main
from forcespace.config import ConfigError, load_config
from forcespace.errors import ParameterError

size = importlib.import_module("forcespace.run.size")


def _forcespace(*args, cwd, timeout):
    return subprocess.run(
        [sys.executable, "-m", "forcespace.cli", *args],
        cwd=cwd,
        stdin=subprocess.DEVNULL,
        capture_output=True,
        text=True,
        timeout=timeout,
    )


# ------------------------------------------------------------------ item 5: a huge point count
def test_a_huge_point_count_is_estimated_and_refused_at_once(tmp_path):
    """``--stress 1:100:1000000`` printed nothing for over 60 s: now the estimate at once, and
    without a terminal to ask (the sweep is far above the 10 CPU hours the pipeline asks
    about) one line, exit 1, nothing created."""
    t = time.monotonic()
    r = _forcespace(
        "flowcurve",
        *("--phi", "0.76", "--stress", "1:100:1000000", "--n", "48", "--strain", "0.05", "--out", "fc.h5"),
        cwd=tmp_path,
        timeout=90,
    )
    assert time.monotonic() - t < 60, r.stderr
    assert r.returncode == 1, r.stderr
    assert "1000000 point" in r.stderr and "CPU hours" in r.stderr, r.stderr
    assert "--yes" in r.stderr and "Traceback" not in r.stderr
    assert not list(tmp_path.iterdir())


def test_the_point_count_is_checked_against_memory_before_the_grid_exists(monkeypatch, tmp_path):
    monkeypatch.setattr(size, "_available_memory", lambda: 1.0 * 2**30)

    def no_grid(*a, **k):
        raise AssertionError("the stress grid was materialised before the size check")

    monkeypatch.setattr(np, "geomspace", no_grid)
    t = time.monotonic()
    with pytest.raises(ParameterError, match=r"1000000 points?.*GiB of memory.*1\.0 GiB are available"):
        fcm.flowcurve(0.76, "1:100:1000000", n=48, strain=0.05, out=tmp_path / "fc.h5", figure=False)
    assert time.monotonic() - t < 5
    assert not list(tmp_path.iterdir())


def test_the_flowcurve_estimate_counts_points_memory_and_time():
    est = fcm.flowcurve_estimate([0.7, 0.76], "1:100:5", n=500, strain=12, workers=2)
    assert est["points"] == 10 and est["workers"] == 2
    # two simulations at once, ~10 KB per particle, plus the worker processes
    assert 2 * 500 * size.BYTES_PER_PARTICLE < est["memory_bytes"] < 2**30
    assert est["cpu_s"] > 3600  # 10 points × 12 strain × 3e4 steps × 500 particles
    assert "10 points" in fcm.format_estimate(est)
    with pytest.raises(ParameterError, match="stresses"):
        fcm.flowcurve_estimate(0.7, "1:100:x", n=48, strain=1)


# ------------------------------------------------------------------ item 6: the Monte Carlo's memory
def test_the_monte_carlo_size_is_bounded_by_memory_in_the_configuration(monkeypatch):
    monkeypatch.setattr(size, "_available_memory", lambda: 2.0 * 2**30)
    with pytest.raises(ConfigError, match=r"montecarlo\.n_vertices = 100000000.*GiB of memory.*2\.0 GiB are"):
        load_config(None, preset="smoke", overrides={"montecarlo": {"n_vertices": 100_000_000}})
    load_config(None, preset="smoke")  # the shipped sizes pass


def test_the_vertex_gas_refuses_what_memory_cannot_hold_before_allocating(monkeypatch):
    from forcespace.freeenergy import epsilon_uniform
    from forcespace.potential import PairPotential
    from forcespace.vertexgas import VertexGas

    monkeypatch.setattr(size, "_available_memory", lambda: 2.0**20)  # 1 MiB
    pot = PairPotential.ideal()
    with pytest.raises(ParameterError, match=r"n_vertices = 100000: .*GiB of memory"):
        VertexGas(pot, 0.3, 100_000)
    with pytest.raises(ParameterError, match=r"n_vertices = 100000: .*GiB of memory"):
        epsilon_uniform(pot, [0.3], 100_000, n_mc=2, progress=False)
    VertexGas(pot, 0.3, 64)  # small ones still run


# ------------------------------------------------------------------ item 8: --scheduler without dask
def test_scheduler_without_dask_is_one_line_and_creates_nothing(monkeypatch, tmp_path, capsys):
    monkeypatch.setitem(sys.modules, "distributed", None)  # import distributed → ImportError
    out = tmp_path / "fc.h5"
    args = ["flowcurve", "--phi", "0.5", "--stress", "1", "--n", "24", "--strain", "0.1"]
    rc = main(args + ["--out", str(out), "--scheduler", "tcp://127.0.0.1:1"])
    err = capsys.readouterr().err
    assert rc == 1, err
    assert "dask" in err and "Traceback" not in err
    assert len(err.strip().splitlines()) == 1, err
    assert not list(tmp_path.iterdir())


# ------------------------------------------------------------------ items 11, 12: what the flow curve says
def _fake_point(outcome, monkeypatch, fail=None):
    """``run_point`` replaced by one that writes an empty point file and returns ``outcome``
    (no steady values), or raises ``fail``."""

    def fake(phi, sigma, *, path, **kw):
        if fail is not None:
            raise fail
        with io.open_results(path, "w") as f:
            io.point_group(f, phi, sigma, create=True)
        nan = float("nan")
        row = {k: nan for k in fcm.FLOW_KEYS} | {k + "_err": nan for k in fcm.FLOW_KEYS}
        return {"phi": float(phi), "sigma": float(sigma), "outcome": outcome, "final_strain": 0.01, **row}

    monkeypatch.setattr(fcm, "run_point", fake)


def test_every_point_at_its_wall_limit_prints_the_table_and_exits_0(monkeypatch, tmp_path, capsys):
    _fake_point("wall_limit", monkeypatch)
    out = tmp_path / "fc.h5"
    args = ["flowcurve", "--phi", "0.76", "--stress", "1,10", "--n", "48", "--strain", "0.3", "--workers", "1"]
    rc = main(args + ["--max-wall-s", "1", "--out", str(out)])
    cap = capsys.readouterr()
    assert rc == 0, cap.err
    assert cap.out.count("wall_limit") == 2 and "log-scaled" not in cap.err
    assert out.exists() and out.with_suffix(".png").exists()
    assert f"written to {out}" in cap.out


def test_a_flowcurve_figure_of_points_without_steady_values_is_drawn(tmp_path):
    from forcespace.plots.protocols import plot_flowcurve

    nan = float("nan")
    rows = [
        {"phi": 0.76, "sigma": s, "outcome": o, "viscosity": nan, "shear_rate": nan}
        for s, o in ((1.0, "wall_limit"), (10.0, "wall_limit"), (100.0, "jammed"))
    ]
    path = plot_flowcurve(fcm.FlowCurve(rows).analyse(), tmp_path / "f.png")
    assert path.exists()


def test_a_flowcurve_whose_points_all_failed_does_not_claim_a_file(monkeypatch, tmp_path, capsys):
    _fake_point("", monkeypatch, fail=ParameterError("phi = 0.83 could not be reached by the random packing"))
    out = tmp_path / "fc.h5"
    args = ["flowcurve", "--phi", "0.83", "--stress", "100", "--n", "48", "--strain", "0.3", "--workers", "1"]
    rc = main(args + ["--out", str(out)])
    cap = capsys.readouterr()
    assert rc == 1 and not out.exists()
    assert "written to" not in cap.out and "the others are in the file" not in cap.err, cap
    assert f"nothing was written to {out}" in cap.err, cap.err


def test_a_flowcurve_without_a_dst_crossing_says_so(monkeypatch, tmp_path, capsys):
    def fake(phi, sigma, *, path, **kw):
        with io.open_results(path, "w") as f:
            io.point_group(f, phi, sigma, create=True)
        eta = 2.0 + 0.1 * sigma  # shear thickening without DST: d ln eta / d ln sigma < 1
        return {"phi": phi, "sigma": sigma, "outcome": "finished", "viscosity": eta, "shear_rate": sigma / eta}

    monkeypatch.setattr(fcm, "run_point", fake)
    out = tmp_path / "fc.h5"
    args = ["flowcurve", "--phi", "0.7", "--stress", "1,3,10", "--n", "24", "--strain", "0.1", "--workers", "1"]
    assert main(args + ["--out", str(out), "--no-figure"]) == 0
    printed = capsys.readouterr().out
    assert "sigma = none" not in printed and "none" not in printed, printed
    assert "no DST" in printed, printed


# ------------------------------------------------------------------ item 13: the φ the packing reaches
def test_a_packing_that_falls_short_says_how_far_it_got_at_that_n():
    """φ = 0.83 is the generator's limit, reached by most seeds from a few hundred particles;
    n = 16 (seed 0) stops at 0.7659. The error says so and what to do, not "allowed range 0 <
    phi <= 0.83" as if 0.83 were in reach; the φ it names is reached."""
    import forcespace as fs
    from forcespace import _core

    with pytest.raises(ParameterError) as e:
        fs.simulate(0.83, 1.0, n=16, strain=0.01, seed=0, progress=False)
    msg = str(e.value)
    assert "n = 16" in msg and "seed 0" in msg and "0.7659" in msg, msg
    assert "allowed range 0 < phi <= 0.83" not in msg, msg
    _core.random_packing(16, 0.765, 0)  # the φ it names is within reach


# ------------------------------------------------------------------ smaller: `forcespace plot fc.h5`
def test_plot_of_a_flowcurve_file_draws_its_flow_curve(monkeypatch, tmp_path, capsys):
    def fake(phi, sigma, *, path, **kw):
        with io.open_results(path, "w") as f:
            io.point_group(f, phi, sigma, create=True)
        return {"phi": phi, "sigma": sigma, "outcome": "finished", "viscosity": 2.0, "shear_rate": sigma / 2.0}

    monkeypatch.setattr(fcm, "run_point", fake)
    out = tmp_path / "fc.h5"
    args = ["flowcurve", "--phi", "0.7", "--stress", "1,10", "--n", "24", "--strain", "0.1", "--workers", "1"]
    assert main(args + ["--out", str(out), "--no-figure"]) == 0
    capsys.readouterr()
    assert main(["plot", str(out), "--out", str(tmp_path / "figs")]) == 0
    assert (tmp_path / "figs" / "flow_curves.png").exists(), capsys.readouterr().err


# ------------------------------------------------------------------ the issue's commands, real runs
@pytest.mark.slow
def test_the_issues_wall_limit_command_exits_0_with_its_table(tmp_path):
    r = _forcespace(
        "flowcurve",
        *("--phi", "0.76", "--stress", "10", "--n", "48", "--strain", "0.3", "--disp-max", "1e-5"),
        *("--max-wall-s", "1", "--out", "fc.h5"),
        cwd=tmp_path,
        timeout=300,
    )
    assert r.returncode == 0, r.stderr
    assert "wall_limit" in r.stdout and "log-scaled" not in r.stderr


@pytest.mark.slow
def test_the_issues_unreachable_phi_command_says_what_is_true(tmp_path):
    r = _forcespace(
        "flowcurve",
        *("--phi", "0.83", "--stress", "100", "--n", "48", "--strain", "0.3", "--out", "fc.h5"),
        cwd=tmp_path,
        timeout=300,
    )
    assert r.returncode == 1, r.stderr
    assert not (tmp_path / "fc.h5").exists()
    assert "written to" not in r.stdout and "the others are in the file" not in r.stderr
    assert "0.8166" in r.stderr and "n = 48" in r.stderr, r.stderr
