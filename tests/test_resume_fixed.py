"""The resume check reads the physics table (issue 33): every parameter a resumed run must share
with its checkpoint is a physics parameter (or the system's n and seed), every physics parameter
is fixed except the starting stiffness and the freeze strain (the transient's), and a resume that
changes the stiffness rule's window is refused, naming it."""

import pytest

import forcespace as fs
from forcespace.run.description import PHYSICS_KEYWORDS
from forcespace.run.results import RESUME_FIXED, RESUME_FREE_PHYSICS


def test_every_fixed_parameter_is_physics_and_every_physics_parameter_is_fixed_but_the_start():
    assert set(RESUME_FIXED) - {"n", "seed"} <= set(PHYSICS_KEYWORDS)
    assert set(PHYSICS_KEYWORDS) - set(RESUME_FIXED) == set(RESUME_FREE_PHYSICS)
    assert set(RESUME_FREE_PHYSICS) == {"kn_initial", "stiffness_freeze_strain"}
    assert len(set(RESUME_FIXED)) == len(RESUME_FIXED)


@pytest.mark.parametrize("key, value", [("stiffness_window", 0.5), ("kt_ratio", 0.4)])
def test_a_resume_that_changes_the_physics_is_refused(tmp_path, key, value):
    out = tmp_path / "s.h5"
    kw = dict(phi=0.78, stress=10.0, n=40, seed=2, results=out, progress=False)
    fs.simulate(strain=0.05, **kw)
    with pytest.raises(fs.ParameterError, match=key):
        fs.simulate(strain=0.1, resume=True, **{key: value}, **kw)
    r = fs.simulate(strain=0.1, resume=True, **kw)  # the same parameters resume
    assert r.summary["final_strain"] >= 0.1
