"""forcespace.flowcurve and ``forcespace flowcurve``: stresses, the table and its file, the DST
criterion, parallel points, resume, and the pipeline's simulation stage going through the same
point code."""

from __future__ import annotations

import numpy as np
import pytest

from forcespace import flowcurve as fcm
from forcespace import io, store
from forcespace.cli import main
from forcespace.errors import ParameterError


def test_stress_lists():
    assert fcm.parse_stresses("0.1:100:4") == pytest.approx([0.1, 1.0, 10.0, 100.0])
    assert fcm.parse_stresses("3,1, 10") == [1.0, 3.0, 10.0]
    assert len(fcm.parse_stresses("0.1:100:8")) == 8
    for bad in ("1:0:3", "a,b", "0,1", "1:10:0"):
        with pytest.raises(ParameterError):
            fcm.parse_stresses(bad)


def test_dst_criterion_on_an_s_shaped_curve():
    # γ̇(σ) rising, falling between σ = 2 and 5, rising again: the slope d ln γ̇/d ln σ crosses 0
    # once down (onset) and once up (end), between the data points that bracket them.
    sigma = np.array([0.5, 1.0, 2.0, 3.0, 5.0, 8.0, 12.0])
    gdot = np.array([0.05, 0.1, 0.15, 0.12, 0.1, 0.2, 0.3])
    rows = [dict(phi=0.8, sigma=s, viscosity=s / g, outcome="finished") for s, g in zip(sigma, gdot)]
    fc = fcm.FlowCurve(rows).analyse()
    d = fc.dst[0.8]
    assert len(d["onset"]) == 1 and len(d["end"]) == 1
    assert 1.0 < d["onset"][0] < 3.0 and 3.0 < d["end"][0] < 8.0
    sm, sl = fc.slopes[0.8]
    assert np.all(sl[2:4] < 0) and np.all(sl[:2] > 0) and np.all(sl[4:] > 0)


def test_flowcurve_runs_writes_and_resumes(tmp_path):
    out = tmp_path / "fc.h5"
    kw = dict(n=30, seed=1, out=out, workers=1)
    fc = fcm.flowcurve([0.55, 0.6], "0.5,2", strain=0.4, **kw)
    t = fc.table()
    assert list(t["phi"]) == [0.55, 0.55, 0.6, 0.6] and list(t["sigma"]) == [0.5, 2.0, 0.5, 2.0]
    assert np.all(t["finished"] == 1) and np.all(t["final_strain"] >= 0.4)
    assert np.all(t["shear_rate"] > 0) and np.all(t["viscosity"] > 1)
    assert out.with_suffix(".png").exists()
    with io.open_results(out) as f:
        assert sorted(io.list_points(f)) == [(0.55, 0.5), (0.55, 2.0), (0.6, 0.5), (0.6, 2.0)]
        steps = {p: store.read_summary(io.point_group(f, *p))["steps"] for p in io.list_points(f)}
    back = fcm.read_flowcurve(out)
    assert np.allclose(back.table()["viscosity"], t["viscosity"])
    # resume: the same call runs nothing; a longer strain continues every point from its checkpoint
    again = fcm.flowcurve([0.55, 0.6], "0.5,2", strain=0.4, figure=False, **kw)
    assert np.array_equal(again.table()["viscosity"], t["viscosity"])
    longer = fcm.flowcurve([0.55, 0.6], "0.5,2", strain=0.8, figure=False, **kw)
    assert np.all(longer.table()["final_strain"] >= 0.8)
    with io.open_results(out) as f:
        for p in io.list_points(f):
            pt = io.point_group(f, *p)
            assert store.read_summary(pt)["steps"] > steps[p]
            s = store.read_timeseries(pt)["strain"]
            assert s[0] == 0.0 and np.all(np.diff(s) > 0) and s[-1] > 0.79


def test_flowcurve_points_in_parallel(tmp_path):
    fc = fcm.flowcurve(0.5, "0.5,2", n=24, strain=0.2, seed=2, out=tmp_path / "p.h5", workers=2, figure=False)
    assert len(fc.rows) == 2 and all(r["outcome"] == "finished" for r in fc.rows)


def test_cli_flowcurve(tmp_path, capsys):
    out = tmp_path / "c.h5"
    args = ["flowcurve", "--phi", "0.5,0.55", "--stress", "0.5:2:2", "--n", "24", "--strain", "0.2"]
    assert main(args + ["--out", str(out), "--workers", "1"]) == 0
    printed = capsys.readouterr().out
    assert "DST" in printed and printed.count("finished") == 4
    assert out.with_suffix(".png").exists()


def test_pipeline_simulation_stage_uses_the_flowcurve_point(monkeypatch, tmp_path):
    from forcespace.config import load_config
    from forcespace.pipeline import stages

    calls = []

    def fake(phi, sigma, *, path, **kw):
        calls.append((phi, sigma, kw["n"], kw["strain"]))
        with io.open_results(path, "a") as f:
            io.stage_group(io.point_group(f, phi, sigma, create=True), "simulation", create=True)
        return {"outcome": "finished", "viscosity": 2.0, "mu": 0.5}

    monkeypatch.setattr(fcm, "run_point", fake)
    cfg = load_config(None, preset="smoke")
    path = tmp_path / "pt.h5"
    with io.open_results(path, "w") as f:
        io.point_group(f, 0.7, 1.0, create=True)
    r = stages.run_simulation(cfg, path, {"phi": 0.7, "sigma": 1.0, "seed": 5, "input_file": None})
    assert calls == [(0.7, 1.0, cfg.simulation.n_particles, cfg.simulation.strain)]
    assert r["outcome"] == "finished" and r["viscosity"] == 2.0
