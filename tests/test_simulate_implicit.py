"""The implicit contact-spring step and the stiffness rule through :func:`forcespace.simulate`
(issue 20), and resumes that are bitwise the uninterrupted run (issue 23, item 13): the
checkpoint holds the step history and the matrix pattern."""

from __future__ import annotations

import h5py
import numpy as np
import pytest

import forcespace as fs

KW = dict(phi=0.76, stress=1.0, n=48, seed=3, progress=False, checkpoint_every=0.1)


@pytest.mark.parametrize("integrator", ["implicit", "euler"])
def test_a_resumed_run_is_bitwise_the_uninterrupted_one(tmp_path, integrator):
    # The transient is given: by default it is a third of the run's end, and the stiffness rule
    # freezes there, so a run to 0.2 continued to 0.4 would have frozen earlier than a run to 0.4.
    kw = dict(KW, integrator=integrator, transient=0.1)
    a = fs.simulate(strain=0.4, results=tmp_path / "a.h5", **kw)
    fs.simulate(strain=0.2, results=tmp_path / "b.h5", **kw)
    b = fs.simulate(strain=0.4, results=tmp_path / "b.h5", resume=True, **kw)
    assert set(a.timeseries) == set(b.timeseries)
    for k in a.timeseries:
        assert np.array_equal(np.asarray(a.timeseries[k]), np.asarray(b.timeseries[k])), k
    for k in ("positions", "contact_pairs", "contact_stretch", "pattern_pairs", "pattern_disp"):
        assert np.array_equal(a.checkpoint[k], b.checkpoint[k]), k
    assert a.checkpoint["carry"] == b.checkpoint["carry"]


def test_a_checkpoint_without_history_or_pattern_still_resumes(tmp_path):
    # Files written before the step history and pattern were stored: the resume rebuilds them
    # and continues (statistically, not bitwise, the uninterrupted run).
    path = tmp_path / "old.h5"
    fs.simulate(strain=0.2, results=path, integrator="implicit", **KW)
    with h5py.File(path, "a") as f:
        (sim,) = [g["simulation"] for g in f["points"].values()]
        c = sim["checkpoint"]
        for k in ("pattern_pairs", "pattern_disp"):
            del c[k]
        for k in [k for k in c.attrs if k.startswith("carry_") or k == "pattern_strain"]:
            del c.attrs[k]
    r = fs.simulate(strain=0.4, results=path, resume=True, integrator="implicit", **KW)
    assert r.outcome == "finished" and r.checkpoint["strain"] >= 0.4
    assert np.isfinite(r.summary["viscosity"])


def test_the_implicit_step_holds_the_stress_condition_and_coulombs_cone():
    r = fs.simulate(
        phi=0.78, stress=10.0, n=60, strain=0.4, seed=1, progress=False, integrator="implicit", disp_max=1e-3
    )
    ts = r.timeseries
    assert np.max(ts["stress_error"]) < 1e-8
    assert np.max(ts["solve_residual"]) < 1e-8
    assert np.max(ts["coulomb_ratio"]) <= 1 + 1e-12
    assert np.all(np.asarray(ts["shear_rate"]) > 0)
    # The viscosity's parts add up to the whole (the implicit increments are contact stress).
    parts = sum(
        np.asarray(ts[k]) for k in ("viscosity_hydro", "viscosity_contact", "viscosity_repulsion", "viscosity_dashpot")
    )
    assert np.allclose(parts, ts["viscosity"], rtol=1e-9)


def test_the_stiffness_rule_softens_then_freezes_over_the_averaging_window():
    # k_n starts 10x too stiff (1e4 at 1 sigma0 where ~1e2-1e3 keeps the overlap in the band);
    # min_overlap switches the rule's softening on; k_n is frozen from the transient on.
    r = fs.simulate(
        phi=0.76,
        stress=10.0,
        n=60,
        strain=1.2,
        seed=1,
        progress=False,
        integrator="implicit",
        disp_max=3e-3,
        kn_initial=1e5,
        min_overlap=0.015,
        max_overlap=0.03,
        stiffness_window=50,
        transient=0.8,
    )
    assert r.outcome == "finished", r.outcome
    assert r.params["stiffness_freeze_strain"] == 0.8
    kn = np.asarray(r.timeseries["kn"])
    assert kn[-1] < 0.3e5, kn[-1]
    assert r.summary["kn_changes_steady"] == 0
    assert r.summary["kn_steady"] == kn[-1]
    assert 0 < r.summary["max_overlap_steady"] <= np.max(r.timeseries["max_overlap"])


@pytest.mark.slow
@pytest.mark.parametrize("sigma", [10.0, 100.0])
def test_the_stiffness_rule_puts_the_steady_states_largest_overlap_in_its_band(sigma):
    # The stiffness rule as the default runs it (N = 500, phi = 0.76, from a packing; k_n
    # adapted over the transient, frozen after): the largest overlap over the averaging window
    # lies in the rule's band [min_overlap, max_overlap] = [0.5%, 1%] (docs/simulator.md).
    r = fs.simulate(phi=0.76, stress=sigma, n=500, strain=4.0, seed=1, transient=2.0, progress=False)
    assert r.outcome == "finished"
    assert r.summary["kn_changes_steady"] == 0
    assert 0.005 <= r.summary["max_overlap_steady"] <= 0.01, r.summary["max_overlap_steady"]
    assert r.summary["kn_steady"] < 1000.0 * sigma  # softer than the old start
