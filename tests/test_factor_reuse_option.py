"""Factorization reuse (issue 20 item 2): the engine's ``factor_reuse_tol`` and its iteration
limits reach simulate and the CLI from the engine's parameter table, off by default, with bad
values refused as a ValueError naming the parameter and its range."""

from __future__ import annotations

import pytest

import forcespace as fs
from forcespace import cli, params


def test_the_option_is_in_the_table_and_off_by_default():
    t = params.PARAMETERS
    assert t["factor_reuse_tol"].default == 0.0
    assert (t["factor_reuse_tol"].min, t["factor_reuse_tol"].max) == (0.0, 1e-4)
    assert t["factor_reuse_max_iter"].type == "int" and t["factor_reuse_max_iter"].default >= 1
    assert t["factor_reuse_refactor_iter"].default <= t["factor_reuse_max_iter"].default


@pytest.mark.parametrize(
    ("kw", "name"),
    [
        (dict(factor_reuse_tol=-1e-10), "factor_reuse_tol"),
        (dict(factor_reuse_tol=1e-2), "factor_reuse_tol"),
        (dict(factor_reuse_tol="small"), "factor_reuse_tol"),
        (dict(factor_reuse_max_iter=0), "factor_reuse_max_iter"),
        (dict(factor_reuse_max_iter=2.5), "factor_reuse_max_iter"),
        (dict(factor_reuse_refactor_iter=0), "factor_reuse_refactor_iter"),
    ],
)
def test_bad_values_name_the_parameter_and_its_range(kw, name):
    with pytest.raises(ValueError, match=name):
        fs.simulate(phi=0.7, stress=10.0, n=40, strain=0.01, check_only=True, progress=False, **kw)


def test_a_refactor_limit_above_the_iteration_limit_is_refused_before_stepping():
    with pytest.raises(ValueError, match="factor_reuse_refactor_iter"):
        fs.simulate(
            phi=0.7,
            stress=10.0,
            n=40,
            strain=0.01,
            progress=False,
            factor_reuse_max_iter=2,
            factor_reuse_refactor_iter=3,
        )


def test_a_short_run_with_reuse_counts_its_solves(tmp_path, capsys):
    res = fs.simulate(phi=0.76, stress=10.0, n=40, strain=0.02, seed=1, progress=False, factor_reuse_tol=1e-10)
    c = res.meta["solve_counts"]
    assert c["pcg_solves"] > 0 and c["factorizations"] + c["pcg_solves"] == c["solves"]
    assert res.params["factor_reuse_tol"] == 1e-10
    assert max(res.timeseries["solve_residual"]) <= 1e-10
    off = fs.simulate(phi=0.76, stress=10.0, n=40, strain=0.02, seed=1, progress=False)
    assert off.meta["solve_counts"]["pcg_solves"] == 0
    path = str(tmp_path / "bad.h5")
    argv = ["simulate", "--phi", "0.7", "--stress", "10", "--n", "40", "--strain", "0.01", "--out", path, "--quiet"]
    assert cli.main([*argv, "--factor-reuse-tol", "1"]) == 1
    assert "factor_reuse_tol" in capsys.readouterr().err
