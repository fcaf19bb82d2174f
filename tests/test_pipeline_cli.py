"""`forcespace pipeline` / `forcespace plot` on the command line: clear messages, no tracebacks."""

import subprocess
import sys

import pytest

from forcespace.config import ConfigError, load_config


def _cli(*args, cwd=None):
    return subprocess.run(
        [sys.executable, "-m", "forcespace.cli", *args], capture_output=True, text=True, cwd=cwd, timeout=120
    )


@pytest.mark.parametrize(
    "toml,needle",
    [
        ("[study]\nphi = [0.76]\nfoo = 1\n", "unknown key study.foo"),
        ("[study]\nphi = [0.95]\n", "study.phi value 0.95 out of range"),
        ("[study]\nsigma = [-1.0]\n", "study.sigma value -1 σ0 out of range"),
        ("[montecarlo]\nn_vertices = 1.5\n", "montecarlo.n_vertices = 1.5 must be an integer"),
        ("[nonsense]\nx = 1\n", "unknown table [nonsense]"),
        ("[study\n", "not valid TOML"),
    ],
)
def test_bad_configuration_gives_a_clear_message(tmp_path, toml, needle):
    cfg = tmp_path / "bad.toml"
    cfg.write_text(toml)
    r = _cli("pipeline", "--config", str(cfg), "--out", str(tmp_path / "out"))
    assert r.returncode == 1
    assert needle in r.stderr
    assert "Traceback" not in r.stderr
    with pytest.raises(ConfigError, match="bad.toml"):
        load_config(cfg)


def test_unreachable_scheduler_gives_a_clear_message(tmp_path):
    r = _cli("pipeline", "--scheduler", "tcp://127.0.0.1:9", "--out", str(tmp_path / "out"), "--no-plots")
    assert r.returncode == 1
    assert "cannot reach the Dask scheduler at tcp://127.0.0.1:9" in r.stderr
    assert "Traceback" not in r.stderr


def test_paper_preset_prints_its_cost_and_presets_load():
    paper = load_config(preset="paper")
    assert paper["simulation"]["n_particles"] == 2000 and len(paper.points) == 110
    assert min(paper.phi) == 0.70 and max(paper.phi) == 0.80
    assert min(paper.sigma) == 0.1 and max(paper.sigma) == 100.0
    smoke = load_config(preset="smoke")
    assert smoke.data == load_config().data  # the smoke preset holds every default
    assert len(smoke.phi) == 3 and len(smoke.sigma) == 3 and smoke.simulation.n_particles == 48
    from forcespace.pipeline import estimate_cost, format_cost

    assert estimate_cost(paper)["total_cpu_s"] > 100 * estimate_cost(smoke)["total_cpu_s"]
    assert "estimated cost for 110 points" in format_cost(estimate_cost(paper))


def test_config_round_trips_through_toml(tmp_path):
    cfg = load_config(preset="paper", overrides={"simulation": {"extra": {"integrator": "euler"}}})
    p = tmp_path / "c.toml"
    p.write_text(cfg.to_toml())
    assert load_config(p).data == cfg.data


def test_plot_of_a_missing_file_is_a_clear_error(tmp_path):
    r = _cli("plot", str(tmp_path / "none.h5"))
    assert r.returncode == 1 and "no such file" in r.stderr and "Traceback" not in r.stderr
