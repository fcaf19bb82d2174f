"""The quick preset on the shipped reference study (issue 16): ``[input] file = "reference"``
resolves to the package's study file, its points are the pipeline's, a missing data file is a
clear error, the live check continues a shipped point and stores its numbers, and
``[tiling] snapshots`` caps the snapshots tiled per point."""

from pathlib import Path

import numpy as np
import pytest

import forcespace
from forcespace import cli, io, store
from forcespace import reference as fref
from forcespace.config import REFERENCE_INPUT, ConfigError, load_config, resolve_input
from forcespace.pipeline import PipelineError, compare_to_series, points_for, run_pipeline

REF = forcespace.reference_study()


def test_the_reference_input_resolves_to_the_package_file():
    path = Path(resolve_input(REFERENCE_INPUT))
    assert path == fref.reference_study_path()
    assert path.parent == Path(forcespace.__file__).parent / "data" and path.name == fref.REFERENCE_FILE
    assert resolve_input("some/where.h5") == "some/where.h5" and resolve_input("") == ""
    cfg = load_config(preset="quick")
    assert cfg.data["input"]["file"] == "reference"  # the configuration keeps the name, not the path
    assert Path(cfg.input_file) == path
    assert 'file = "reference"' in cfg.to_toml()


def test_the_quick_preset_lists_every_shipped_point_at_n500():
    cfg = load_config(preset="quick")
    pts = points_for(cfg)
    assert pts == REF.points and len(pts) >= 4
    assert REF.info["simulation"]["n_particles"] == cfg.simulation.n_particles == 500
    assert REF.snapshots(*pts[0])[0].positions.shape == (500, 2)
    # the steady state the analysis reads is the study's own
    assert cfg.simulation.transient == REF.info["simulation"]["transient"]
    assert (cfg.live.phi, cfg.live.sigma) in pts and cfg.live.strain > 0
    # a real path works the same; a φ selection keeps only those points
    sel = load_config(preset="quick", overrides={"input": {"file": str(REF.path)}, "study": {"phi": [0.76]}})
    assert points_for(sel) == [p for p in pts if p[0] == 0.76]


def test_a_missing_data_file_is_a_clear_error(monkeypatch, capsys, tmp_path):
    monkeypatch.setitem(fref.STUDIES, "n500", "absent-study.h5")
    with pytest.raises(ConfigError, match="assemble --max-snapshots") as e:
        load_config(preset="quick")
    assert "input.file = 'reference'" in str(e.value) and "--preset smoke" in str(e.value)
    assert cli.main(["pipeline", "--preset", "quick", "--out", str(tmp_path / "o")]) == 1
    err = capsys.readouterr().err
    assert "assemble --max-snapshots" in err and "Traceback" not in err
    assert not (tmp_path / "o").exists()
    load_config(preset="smoke")  # the simulating presets need no data


def test_a_live_run_needs_an_input_file():
    with pytest.raises(ConfigError, match="live.strain"):
        load_config(overrides={"live": {"strain": 0.1}})
    with pytest.raises(ConfigError, match=r"live.strain = 9 out of range"):
        load_config(preset="quick", overrides={"live": {"strain": 9}})


def test_compare_to_series_measures_the_live_mean_in_window_deviations():
    rng = np.random.default_rng(1)
    g = np.arange(0, 60, 0.05)  # long: ~110 independent windows for the s.d.
    stored = {"strain": g, "mu": 0.5 + 0.02 * rng.standard_normal(g.size)}
    stored["particle_pressure"] = 2.0 + 0.1 * rng.standard_normal(g.size)
    summary = {"mu": 0.5, "mu_err": 0.002, "particle_pressure": 2.0, "particle_pressure_err": 0.01}
    gl = 60 + np.arange(0, 0.51, 0.01)
    live = {"strain": gl, "mu": np.full(gl.size, 0.505), "particle_pressure": np.full(gl.size, 2.5)}
    r = compare_to_series(live, stored, summary, 3.0, 0.5)
    # windows of 10 independent rows: s.d. ≈ 0.02/√10 and 0.1/√10
    assert r["mu_window_sd"] == pytest.approx(0.02 / np.sqrt(10), rel=0.25)
    assert r["mu_z"] == pytest.approx(0.005 / r["mu_window_sd"]) and r["mu_consistent"]
    assert r["particle_pressure_z"] > 10 and not r["particle_pressure_consistent"] and not r["consistent"]
    with pytest.raises(ValueError, match="strain"):
        compare_to_series(live, stored, summary, 3.0, 0.0)


@pytest.fixture(scope="module")
def one_point_run(tmp_path_factory):
    """The quick preset on one shipped point, small Monte Carlo, a 0.05-strain live check."""
    out = tmp_path_factory.mktemp("quick") / "out"
    toml = out.parent / "small.toml"
    toml.write_text(
        "[study]\nphi = [0.76]\nsigma = [1.0]\n[tiling]\nsnapshots = 3\n"
        "[montecarlo]\nn_vertices = 32\nsweeps = 40\nn_mc = 50\n[live]\nstrain = 0.05\n"
        "[execution]\nworkers = 1\nplots = false\n",
        encoding="utf-8",
    )
    return out, toml


def test_the_live_check_is_stored_and_reported(one_point_run, capsys):
    out, toml = one_point_run
    assert cli.main(["pipeline", "--preset", "quick", "--config", str(toml), "--out", str(out)]) == 0
    text = capsys.readouterr().out
    assert "1 points imported from" in text and "live check: (0.76, 1σ0), N = 500" in text
    with io.open_results(out / "results.h5", "r") as f:
        rec, ts = store.read_live_check(f)
        tiles = store.read_tiling_summary(io.stage_group(io.point_group(f, 0.76, 1.0), "tiling"))
    shipped = REF.summary(0.76, 1.0)
    snap = REF.snapshots(0.76, 1.0)[-1]
    assert rec["start_strain"] == pytest.approx(snap.strain) and rec["n_particles"] == 500
    assert ts["strain"][0] == pytest.approx(snap.strain)
    assert ts["strain"][-1] >= snap.strain + 0.05 - 0.0101  # rows every 0.01 strain up to the end
    for q in ("particle_pressure", "mu", "viscosity"):
        assert rec[f"{q}_live"] == pytest.approx(np.mean(ts[q][1:]))  # the stored series' own mean
        assert rec[f"{q}_shipped"] == pytest.approx(shipped[q])
        assert rec[f"{q}_window_sd"] > 0 and np.isfinite(rec[f"{q}_z"])
        assert f"live {rec[q + '_live']:.4g}" in text
    # physics: a continued steady state stays in it (springs recovered from the forces; with them
    # unstretched μ would drop by far more than the window scatter)
    assert rec["consistent"], rec
    assert tiles["n_tilings"] == 3  # [tiling] snapshots = 3 of the shipped 10
    # a rerun keeps the stored check (same configuration hash) instead of running it again
    assert cli.main(["pipeline", "--preset", "quick", "--config", str(toml), "--out", str(out)]) == 0
    with io.open_results(out / "results.h5", "r") as f:
        again, _ = store.read_live_check(f)
    assert again["wall_s"] == rec["wall_s"]


def test_a_live_point_missing_from_the_input_fails_clearly(tmp_path):
    cfg = load_config(
        preset="quick",
        overrides={
            "study": {"phi": [0.70]},
            "live": {"phi": 0.71, "strain": 0.05},
            "montecarlo": {"n_vertices": 16, "sweeps": 20, "n_mc": 20},
        },
    )
    rep = run_pipeline(cfg, tmp_path / "o", progress=False, workers=1, plots=False, study=False)
    assert "phi = 0.71" in rep.live_error and "not a point of the input file" in rep.live_error
    assert not rep.failed and not rep.live
    with pytest.raises(PipelineError, match="does not exist"):
        run_pipeline(load_config(overrides={"input": {"file": str(tmp_path / "none.h5")}}), tmp_path / "p")
