"""Issue 23, item 11: a crawl near jamming that the engine's consecutive-step rule misses ends as
jammed on the window mean of the shear rate (forcespace.run.jamwindow), and a flow-curve point
has a wall-clock limit of its own, reported as its own outcome."""

from __future__ import annotations

import numpy as np
import pytest

import forcespace as fs
from forcespace import flowcurve as fcm
from forcespace import io, store
from forcespace.params import FIRST_STIFFNESS_RULE
from forcespace.run.jamwindow import WindowedJam


def _feed(w: WindowedJam, steps, times, strains):
    for k, (s, t, g) in enumerate(zip(steps, times, strains)):
        if w.feed(s, t, g):
            return k
    return None


def test_a_steady_flow_is_never_jammed():
    """γ̇ = σ/η with η = jam_eta/2 on every step: the mean is twice the threshold."""
    sigma, jam_eta = 10.0, 1e4
    w = WindowedJam(sigma, jam_eta, 300)
    steps = np.arange(0, 100_000, 200)
    t = steps * 1e-3
    assert _feed(w, steps, t, t * sigma / (jam_eta / 2)) is None


def test_a_crawl_of_both_signs_is_jammed_when_the_window_first_spans_jam_steps():
    """γ̇ alternating ±10× the threshold (the consecutive rule restarts at every positive one)
    with zero net strain: jammed at the first sample at least jam_steps after the first one,
    and not before."""
    sigma, jam_eta, jam_steps = 100.0, 1e7, 5000
    thr = sigma / jam_eta
    steps = np.arange(0, 20_001, 200)  # chunks of 200 steps
    t = steps * 0.05
    strain = 6.0 + np.where((steps // 200) % 2 == 1, 10 * thr * 200 * 0.05, 0.0)  # up one chunk, back the next
    k = _feed(WindowedJam(sigma, jam_eta, jam_steps), steps, t, strain)
    assert k is not None and steps[k] == jam_steps


def test_a_slow_flow_just_above_the_threshold_is_not_jammed_and_just_below_it_is():
    sigma, jam_eta, jam_steps = 1.0, 1e3, 1000
    steps = np.arange(0, 50_001, 100)
    t = steps * 0.01
    assert _feed(WindowedJam(sigma, jam_eta, jam_steps), steps, t, t * 1.01 * sigma / jam_eta) is None
    w = WindowedJam(sigma, jam_eta, jam_steps)
    k = _feed(w, steps, t, t * 0.99 * sigma / jam_eta)
    assert k is not None and steps[k] == jam_steps
    n, dt, dg = w.window
    assert n == jam_steps and dg / dt == pytest.approx(0.99 * sigma / jam_eta)


def test_the_window_follows_the_run_a_flow_then_a_crawl():
    """Flow for 10k steps, then stop: jammed once the window holds jam_steps steps of the crawl
    (its start slides; the flow before does not count against it beyond the window)."""
    sigma, jam_eta, jam_steps = 10.0, 1e5, 2000
    steps = np.arange(0, 30_001, 100)
    t = steps * 0.01
    gdot = np.where(steps < 10_000, sigma / 100.0, 0.0)
    strain = np.concatenate([[0.0], np.cumsum(gdot[:-1] * np.diff(t))])
    k = _feed(WindowedJam(sigma, jam_eta, jam_steps), steps, t, strain)
    assert k is not None and steps[k] == 10_000 + jam_steps


@pytest.mark.parametrize(
    "kw, needle",
    [
        (dict(stress=0.0, jam_eta=1e7, jam_steps=5), "stress = 0.0 is out of range"),
        (dict(stress=1.0, jam_eta=1.0, jam_steps=5), "jam_eta = 1.0 is out of range: jam_eta > 1"),
        (dict(stress=1.0, jam_eta=1e7, jam_steps=0), "jam_steps = 0 is out of range: jam_steps >= 1"),
    ],
)
def test_bad_window_parameters_are_named(kw, needle):
    with pytest.raises(ValueError, match=needle):
        WindowedJam(**kw)


def test_a_crawl_the_consecutive_rule_misses_ends_as_jammed_on_the_window(tmp_path):
    """(0.82, 10σ0), N = 40: the consecutive rule (jam_steps = 300 steps with η_r > 1e4) ran it
    for 1.96M steps; the window ends it within a few thousand, recorded as such. The crawl is
    the first stiffness rule's trajectory (explicit Euler; under today's implicit springs the
    same packing jams on the consecutive rule)."""
    path = tmp_path / "r.h5"
    res = fs.simulate(
        0.82,
        10.0,
        n=40,
        seed=2,
        strain=20.0,
        jam_steps=300,
        jam_eta=1e4,
        progress=False,
        results=str(path),
        **FIRST_STIFFNESS_RULE,
    )
    assert res.outcome == "jammed" and res.summary["jam_criterion"] == "window mean"
    assert res.summary["steps"] < 50_000 and res.summary["final_strain"] < 20.0
    with io.open_results(path, "r") as f:
        stored = store.read_summary(io.point_group(f, 0.82, 10.0))
    assert stored["outcome"] == "jammed" and stored["jam_criterion"] == "window mean"


def test_a_flowing_run_has_no_jam_criterion():
    res = fs.simulate(0.6, 1.0, n=40, seed=1, strain=2.0, progress=False)
    assert res.outcome == "finished" and "jam_criterion" not in res.summary


def test_a_flowcurve_point_past_its_wall_limit_is_its_own_outcome_and_resumes(tmp_path):
    out = tmp_path / "fc.h5"
    kw = dict(n=40, strain=400.0, seed=1, workers=1, figure=False)
    lines = []
    fc = fcm.flowcurve(0.6, "1", out=out, max_wall_s=1.0, log=lines.append, **kw)
    (row,) = fc.rows
    assert row["outcome"] == "wall_limit" and 0 < row["final_strain"] < 400.0
    assert any("wall_limit: stopped after 1 s at strain" in x and "rerun to continue" in x for x in lines), lines
    t = fcm.read_flowcurve(out).table()
    assert t["wall_limit"].tolist() == [1.0] and t["finished"].tolist() == [0.0]
    assert fcm.read_flowcurve(out).rows[0]["outcome"] == "wall_limit"
    assert fc.dst == {} and fc.slopes == {}
    fc2 = fcm.flowcurve(0.6, "1", out=out, max_wall_s=1.0, **kw)  # continues from the checkpoint
    assert fc2.rows[0]["final_strain"] > row["final_strain"]


@pytest.mark.parametrize("bad", [0.0, -5.0, float("nan"), "soon"])
def test_a_bad_flowcurve_wall_limit_is_named(tmp_path, bad):
    with pytest.raises(fs.errors.ParameterError, match="max_wall_s = .* is out of range: max_wall_s > 0"):
        fcm.flowcurve(0.6, "1", out=tmp_path / "fc.h5", n=40, strain=1.0, workers=1, figure=False, max_wall_s=bad)
    assert not (tmp_path / "fc.h5").exists()
