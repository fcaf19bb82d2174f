"""The resume check reads the physics table (issue 33): every parameter a resumed run must share
with its checkpoint is a physics parameter (or the system's n and seed), every physics parameter
is fixed except the starting stiffness and the freeze strain (the transient's), and a resume that
changes the stiffness rule's window is refused, naming it."""

import pytest

import forcespace as fs
from forcespace import _core
from forcespace.run.description import PHYSICS_KEYWORDS
from forcespace.run.results import RESUME_FIXED, RESUME_FREE_PHYSICS


def test_every_fixed_parameter_is_physics_and_every_physics_parameter_is_fixed_but_the_start():
    assert set(RESUME_FIXED) - {"n", "seed"} <= set(PHYSICS_KEYWORDS)
    assert set(PHYSICS_KEYWORDS) - set(RESUME_FIXED) == set(RESUME_FREE_PHYSICS)
    assert set(RESUME_FREE_PHYSICS) == {"kn_initial", "stiffness_freeze_strain"}
    assert len(set(RESUME_FIXED)) == len(RESUME_FIXED)


def test_every_field_the_resume_check_fixes_is_a_fixed_physics_parameter_of_the_engines_table():
    table = _core.simulator_parameters()
    # the seed is the packing's, not a parameter of the engine's table
    for k in set(RESUME_FIXED) - {"seed"}:
        assert (table[k]["kind"], table[k]["resume"]) == ("physics", "fixed"), k
    engine = {k for k, row in table.items() if row["home"] in ("params", "simulation")}
    fixed = {k for k in engine if (table[k]["kind"], table[k]["resume"]) == ("physics", "fixed")}
    assert set(RESUME_FIXED) == {"n", "seed"} | fixed
    assert set(PHYSICS_KEYWORDS) == {k for k in engine if table[k]["kind"] == "physics"}
    # the physics of the stiffness rule is all fixed but its start and its freeze (issue 33)
    assert {"stiffness_window", "min_overlap", "kn_min", "max_overlap"} <= set(RESUME_FIXED)


@pytest.mark.parametrize("key, value", [("stiffness_window", 0.5), ("kt_ratio", 0.4)])
def test_a_resume_that_changes_the_physics_is_refused(tmp_path, key, value):
    out = tmp_path / "s.h5"
    kw = dict(phi=0.78, stress=10.0, n=40, seed=2, results=out, progress=False)
    fs.simulate(strain=0.05, **kw)
    with pytest.raises(fs.ParameterError, match=key):
        fs.simulate(strain=0.1, resume=True, **{key: value}, **kw)
    r = fs.simulate(strain=0.1, resume=True, **kw)  # the same parameters resume
    assert r.summary["final_strain"] >= 0.1
