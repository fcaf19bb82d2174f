"""The simulator's cost model (issue 35, item 4): per point from the shipped N = 500 study's own
steps per strain (forcespace.pipeline.cost), the measured steps per second at N
(forcespace.run.size), and the pipeline's estimate as their sum."""

import math

import pytest

import forcespace as fs
from forcespace.config import load_config
from forcespace.pipeline import cost
from forcespace.pipeline.cost import estimate_cost
from forcespace.run import size


def test_step_seconds_passes_through_the_measured_rates_and_grows_with_n():
    for n, rate in size.STEPS_PER_SECOND:
        assert size.step_seconds(n) == pytest.approx(1.0 / rate, rel=1e-12)
    ts = [size.step_seconds(n) for n in (16, 64, 200, 500, 1000, 2000, 8000, 32000)]
    assert all(b > a for a, b in zip(ts, ts[1:]))
    # beyond the last measurement the last segment's power law goes on
    (n1, r1), (n2, r2) = size.STEPS_PER_SECOND[-2:]
    slope = math.log(r1 / r2) / math.log(n2 / n1)
    assert size.step_seconds(4 * n2) == pytest.approx(size.step_seconds(n2) * 4**slope, rel=1e-12)


def test_steps_ratio_is_one_at_500_and_the_measured_ratio_from_2000():
    assert size.steps_ratio(100) == size.steps_ratio(500) == 1.0
    assert size.steps_ratio(2000) == size.steps_ratio(8000) == size.STEPS_RATIO_N2000
    assert 1.0 < size.steps_ratio(1000) < size.STEPS_RATIO_N2000


def test_point_steps_are_the_studys_own_and_interpolated_between_its_points():
    study = fs.reference_study()
    rows = {(r["phi"], r["sigma"]): r for r in study.table()}
    a, b = rows[(0.78, 2.0)], rows[(0.78, 3.0)]
    assert a["outcome"] == b["outcome"] == "finished"
    ka, kb = (r["steps"] / r["final_strain"] for r in (a, b))
    assert cost.point_steps_per_strain(0.78, 2.0) == pytest.approx(ka, rel=1e-12)
    # between two stresses of one φ: log-linear in σ, so between the two counts
    mid = cost.point_steps_per_strain(0.78, math.sqrt(6.0))
    assert min(ka, kb) < mid < max(ka, kb)
    assert mid == pytest.approx(math.sqrt(ka * kb), rel=1e-9)
    # between two φ of the study at one stress: linear in φ between the two
    c = rows[(0.77, 2.0)]
    kc = c["steps"] / c["final_strain"]
    assert cost.point_steps_per_strain(0.775, 2.0) == pytest.approx(math.exp(0.5 * (math.log(ka) + math.log(kc))))
    # a point that jammed at N = 500 is interpolated from the flowing points, not its jammed
    # run's count: above the highest flowing stress of its φ that stress's count
    jammed = [k for k, r in rows.items() if r["outcome"] == "jammed"]
    assert jammed, "the N = 500 study shear-jams at φ = 0.79"
    phi, sig = max(jammed)
    top = max(s for (p, s), r in rows.items() if p == phi and r["outcome"] == "finished" and s < sig)
    if all(not (p == phi and s > top and r["outcome"] == "finished") for (p, s), r in rows.items()):
        assert cost.point_steps_per_strain(phi, sig) == pytest.approx(cost.point_steps_per_strain(phi, top))


def test_the_pipeline_estimate_is_the_sum_of_the_points():
    cfg = load_config(None, preset="reference-n2000")
    est = estimate_cost(cfg)
    n, strain = cfg.simulation.n_particles, cfg.simulation.strain
    want = sum(cost.point_seconds(p, s, n, strain) for p, s in cfg.points)
    assert est["simulation_s"] == pytest.approx(want, rel=1e-12)
    assert cost.point_seconds(0.78, 2.0, n, strain) == pytest.approx(
        strain * cost.point_steps_per_strain(0.78, 2.0) * size.STEPS_RATIO_N2000 / 100.0
    )
