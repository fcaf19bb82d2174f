"""One source of truth for the simulator's parameters: the engine's Params::new and validate(),
read through the binding; simulate, the CLI and the configuration derive theirs from it."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

import forcespace as fs
from forcespace import _core, params
from forcespace.config import ConfigError, load_config


def test_table_holds_every_engine_keyword_with_default_range_and_units():
    t = params.PARAMETERS
    for k in (
        "delta",
        "h_max",
        "repulsion",
        "lambda_",
        "mu_f",
        "kt_ratio",
        "kn_fixed",
        "kn_initial",
        "max_overlap",
        "stiffness_window",
        "integrator",
        "disp_max",
        "dt_max",
        "skin",
        "jam_eta",
        "jam_steps",
        "record_every",
        "dashpot",
        "contact_relaxation_time",
        "dt_rule",
        "rotation_stresslet",
        "min_shear_rate",
        "threads",
    ):
        assert k in params.ENGINE_KEYWORDS and t[k].units is not None and t[k].doc
    assert t["delta"].default == 1e-3 and t["delta"].allowed == "0 < delta < 1"
    assert (t["h_max"].min, t["h_max"].min_inclusive, t["h_max"].max, t["h_max"].max_inclusive) == (
        0.0,
        False,
        2.0,
        True,
    )
    assert t["integrator"].choices == ("pc", "euler", "implicit") and t["integrator"].default == "implicit"
    assert t["kn_fixed"].default is None and t["kn_fixed"].type == "float or None"


def test_stress_dependent_default_comes_from_the_engine():
    assert params.parameters(10.0)["kn_initial"].default == 1000.0 * 10.0
    assert params.parameters(0.1)["kn_initial"].default == 1000.0


def test_the_packing_limit_is_the_engines():
    assert params.PHI_MAX == _core.PHI_MAX == fs.simulate.__globals__["PHI_MAX"]
    assert params.PARAMETERS["phi"].allowed == f"0 < phi <= {params.PHI_MAX:g}"


def test_check_names_the_parameter_and_the_engines_range():
    assert params.check("disp_max", 1e-3) == 1e-3
    with pytest.raises(fs.ParameterError, match=r"disp_max = 0.5 is out of range: 0 < disp_max <= 0.1"):
        params.check("disp_max", 0.5)
    with pytest.raises(fs.ParameterError, match="integrator must be one of pc, euler"):
        params.check("integrator", "rk4")
    with pytest.raises(fs.ParameterError, match="jam_steps must be an integer"):
        params.check("jam_steps", 2.5)
    with pytest.raises(fs.ParameterError, match="unknown simulator parameter 'warp_drive'"):
        params.check("warp_drive", 1.0)


@pytest.mark.parametrize(
    "name, words",
    [
        ("integrator", "pc, euler, implicit"),
        ("dashpot", "relaxation, lubrication"),
        ("dt_rule", "lfdem, rim, lfdem-lagged"),
        ("rotation_stresslet", "yh, ym"),
    ],
)
def test_the_engines_setter_refuses_an_unknown_word_naming_the_parameter_and_its_words(name, words):
    # the engine's own setter (the binding passes the word on): no fallback to a default
    x, radii = np.array([[5.0, 5.0], [20.0, 20.0]]), np.ones(2)
    assert ", ".join(params.PARAMETERS[name].choices) == words
    for w in words.split(", "):
        _core.Suspension(10.0, x, radii, 50.0, 50.0, **{name: w})
    for bogus in ("bogus", "", words.split(", ")[0].upper()):
        with pytest.raises(ValueError) as e:
            _core.Suspension(10.0, x, radii, 50.0, 50.0, **{name: bogus})
        assert isinstance(e.value, fs.ParameterError)
        assert str(e.value) == f'{name} must be one of {words}, got "{bogus}"'


def test_simulate_refuses_an_unknown_integrator_before_running():
    with pytest.raises(ValueError, match="integrator must be one of pc, euler, implicit, got 'bogus'"):
        fs.simulate(phi=0.74, stress=10.0, n=40, strain=0.01, progress=False, integrator="bogus")


def test_simulate_records_the_engines_defaults_and_refuses_unknown_keywords():
    from forcespace.simulate import NOT_RECORDED

    r = fs.simulate(phi=0.74, stress=10.0, n=40, strain=0.01, seed=3, progress=False)
    for k, p in params.PARAMETERS.items():
        if k in params.ENGINE_KEYWORDS and k not in NOT_RECORDED:
            want = None if p.type == "float or None" else p.default
            if k == "stiffness_freeze_strain":
                # simulate() freezes the stiffness rule at the transient (a third of 0.01 here).
                want = r.summary["transient"]
            assert r.params[k] == want, k
    with pytest.raises(fs.ParameterError, match="unknown simulator parameter"):
        fs.simulate(phi=0.74, stress=10.0, n=40, strain=0.01, progress=False, warp_drive="on")


def test_configuration_limits_follow_the_engine():
    with pytest.raises(ConfigError, match=r"study.phi value 0.85 out of range: allowed \[0.05, 0.83\]"):
        load_config(overrides={"study": {"phi": [0.85]}})
    assert load_config(overrides={"study": {"phi": [0.83]}}).study.phi == (0.83,)
    with pytest.raises(ConfigError, match=r"simulation.extra.disp_max: disp_max = 1.0 is out of range"):
        load_config(overrides={"simulation": {"extra": {"disp_max": 1.0}}})
    with pytest.raises(ConfigError, match="unknown key simulation.extra.nonsense"):
        load_config(overrides={"simulation": {"extra": {"nonsense": 1}}})
    # imported data may hold any packing
    cfg = load_config(overrides={"input": {"file": "x.h5"}, "study": {"phi": [0.85], "sigma": []}})
    assert cfg.study.phi == (0.85,)


def test_typed_tables_replace_conversions_at_each_use():
    cfg = load_config()
    assert isinstance(cfg.montecarlo.n_vertices, int) and isinstance(cfg.simulation.strain, float)
    assert cfg.tiling.kinds is None and cfg["tiling"]["kinds"] == "all"
    assert cfg.study.phi == tuple(cfg.phi)


def test_cli_help_shows_the_engines_ranges_and_defaults():
    out = subprocess.run(
        [sys.executable, "-m", "forcespace.cli", "simulate", "--help"], capture_output=True, text=True, timeout=60
    ).stdout
    assert f"0 < phi <= {params.PHI_MAX:g}" in out and "0 < disp_max <= 0.1; default 0.001" in " ".join(out.split())
