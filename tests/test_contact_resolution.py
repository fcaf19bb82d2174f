"""The explicit step's contact resolution (docs/simulator.md, "The rigid limit where friction sets
in"): the summary's ``contact_resolution`` = the window's largest overlap / disp_max, and a
RuntimeWarning where an explicit run's steady window has it below CONTACT_RESOLUTION_MIN."""

import warnings

import numpy as np
import pytest

import forcespace as fs
from forcespace.params import FIRST_STIFFNESS_RULE
from forcespace.run.summary import CONTACT_RESOLUTION_MIN, contact_resolution, contacts_unresolved


def test_the_ratio_is_the_largest_overlap_over_disp_max_for_explicit_steps_only():
    s = {"max_overlap_steady": 0.02, "contact_number": 1.5}
    assert contact_resolution({"integrator": "euler", "disp_max": 1e-3}, s) == {"contact_resolution": pytest.approx(20)}
    assert contact_resolution({"integrator": "pc", "disp_max": 2e-3}, s) == {"contact_resolution": pytest.approx(10)}
    assert contact_resolution({"integrator": "implicit", "disp_max": 1e-3}, s) == {}  # stable at any ratio
    assert contact_resolution({"integrator": "euler", "disp_max": 1e-3}, {**s, "contact_number": 0.0}) == {}
    assert (
        contact_resolution({"integrator": "euler", "disp_max": 1e-3}, {**s, "max_overlap_steady": float("nan")}) == {}
    )


def _run(stress=1.0, **kw):
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        r = fs.simulate(phi=0.78, stress=stress, n=48, strain=1.3, transient=0.2, seed=3, progress=False, **kw)
    return r, [w for w in caught if "does not resolve the contacts" in str(w.message)]


def test_the_overshooting_step_is_beyond_the_contact_relaxation_time():
    """dt > tau_c, tau_c = t_r + 1/(2 k_n): the median window step against the relaxation time
    (above it an Euler step overshoots the equilibrium overlap)."""
    ts = {"strain": np.array([0.0, 1.0, 2.0, 3.0]), "dt": np.array([9.0, 4e-3, 4e-3, 4e-3]), "kn": np.full(4, 100.0)}
    s = {"max_overlap_steady": 2e-3, "contact_number": 1.0, "transient": 0.5}
    got = contact_resolution({"integrator": "euler", "disp_max": 1e-3}, s, ts)
    assert got["contact_step_ratio"] == pytest.approx(4e-3 / (1e-3 + 0.5 / 100.0))
    assert not contacts_unresolved(got)  # monotone (ratio 2/3) though the overlap is only 2 steps
    stiff = contact_resolution({"integrator": "euler", "disp_max": 1e-3}, s, {**ts, "kn": np.full(4, 1e4)})
    assert stiff["contact_step_ratio"] > 1 and contacts_unresolved(stiff)


def test_stiff_explicit_springs_at_low_stress_chatter_and_are_flagged():
    """At 1 sigma0 and k_n = 1e5 the explicit step is unstable on the contact relaxation and the
    overlaps are a fraction of disp_max: Z reads a fraction of the implicit springs' at the same
    k_n, and the run says so. Soft springs at 1 sigma0, and the first rule (explicit) at 10 sigma0,
    are not flagged; nor is the default (implicit springs, stable at any step)."""
    stiff, flagged = _run(kn=1e5, integrator="euler")
    s = stiff.summary
    assert s["contact_step_ratio"] > 1 and s["contact_resolution"] < CONTACT_RESOLUTION_MIN and len(flagged) == 1
    implicit, none = _run(kn=1e5, integrator="implicit")
    assert "contact_resolution" not in implicit.summary and not none
    assert s["contact_number"] < 0.5 * implicit.summary["contact_number"]  # the chatter: contacts lost
    soft, none = _run(kn=60.0, integrator="euler")
    assert soft.summary["contact_resolution"] >= CONTACT_RESOLUTION_MIN and not none
    fast, none = _run(stress=10.0, **FIRST_STIFFNESS_RULE)
    assert fast.summary["contact_step_ratio"] < 1 and not none
    default, none = _run()
    assert default.params["integrator"] == "implicit" and "contact_resolution" not in default.summary and not none
