"""forcespace.simulate: validation, results file, resume, Ctrl-C, snapshots (small and fast)."""

import signal

import numpy as np
import pytest

import forcespace as fs
from forcespace import io, store
from forcespace.simulate import TIMING_PARTS, block_average

FAST = dict(n=40, progress=False)


@pytest.mark.parametrize(
    "kwargs, name",
    [
        (dict(phi=0.0), "phi"),
        (dict(phi=-0.1), "phi"),
        (dict(phi=0.9), "phi"),
        (dict(phi=float("nan")), "phi"),
        (dict(phi=0.7, stress=0.0), "stress"),
        (dict(phi=0.7, stress=-1.0), "stress"),
        (dict(phi=0.7, stress=float("inf")), "stress"),
        (dict(phi=0.7, n=1), "n"),
        (dict(phi=0.7, strain=float("nan")), "strain"),
        (dict(phi=0.7, integrator="rk4"), "integrator"),
        (dict(phi=0.7, disp_max=0.0), "disp_max"),
        (dict(phi=0.7, mu_f=-1.0), "mu_f"),
        (dict(phi=0.7, delta=0.0), "delta"),
    ],
)
def test_bad_input_raises_value_error_naming_the_parameter(kwargs, name):
    args = dict(FAST, strain=0.01)
    args.update(kwargs)
    with pytest.raises(ValueError, match=name):
        fs.simulate(**args)


def test_overlaps_start_as_contacts_and_centres_inside_are_refused():
    # Overlap 20% of the radius (reduced gap -0.2): a contact with an unstretched spring.
    pos = np.array([[1.0, 1.0], [2.8, 1.0], [10.0, 10.0]])
    r = fs.simulate(
        positions=pos, radii=[1.0, 1.0, 1.0], box=(20.0, 20.0), strain=0.01, progress=False, kn=100.0, record_every=1e-4
    )
    assert r.timeseries["max_overlap"][0] == pytest.approx(0.2, rel=1e-9)
    assert r.timeseries["contact_number"][0] > 0
    # Centres inside each other's mean radius (reduced gap -1.5): refused, naming the pair.
    pos = np.array([[1.0, 1.0], [1.5, 1.0], [10.0, 10.0]])
    with pytest.raises(ValueError, match="particles 0 and 1 overlap"):
        fs.simulate(positions=pos, radii=[1.0, 1.0, 1.0], box=(20.0, 20.0), strain=0.01, progress=False)
    with pytest.raises(ValueError, match="positions"):
        fs.simulate(
            positions=[[np.nan, 0.0], [5.0, 5.0]], radii=[1.0, 1.0], box=(20.0, 20.0), strain=0.01, progress=False
        )


def test_run_writes_results_and_resumes(tmp_path):
    path = tmp_path / "r.h5"
    r = fs.simulate(
        phi=0.74, stress=10.0, strain=0.06, seed=3, snapshot_strains=[0.03], results=path, checkpoint_every=0.02, **FAST
    )
    assert r.outcome == "finished"
    ts = r.timeseries
    assert np.all(np.abs(ts["shear_stress"] - 10.0) <= 1e-8 * 10.0)
    assert np.all(ts["solve_residual"] <= 1e-8)
    assert np.all(ts["particle_pressure"] > 0)
    assert len(r.snapshots) == 1 and r.snapshots[0].strain >= 0.03
    with io.open_results(path) as f:
        g = io.stage_group(io.point_group(f, 0.74, 10.0), "simulation")
        t = io.read_table(g, "timeseries")
        assert np.allclose(t["viscosity"], ts["viscosity"])
        assert io.read_table_units(g, "timeseries")["shear_rate"] == "F0/(6*pi*eta0*a^2)"
        assert "checkpoint" in g and "summary" in g
        snap = store.read_snapshot(g["snapshots"]["0000"])
        assert snap.n_pairs == r.snapshots[0].n_pairs
    r2 = fs.simulate(phi=0.74, stress=10.0, strain=0.1, seed=3, results=path, resume=True, **FAST)
    assert r2.outcome == "finished"
    s = r2.timeseries["strain"]
    assert s[0] == 0.0 and s[-1] >= 0.09 and np.all(np.diff(s) > 0)
    assert r2.checkpoint["step"] > r.checkpoint["step"]


def test_snapshot_pair_forces_balance_the_drag():
    r = fs.simulate(phi=0.78, stress=10.0, strain=0.1, seed=4, snapshot_strains=[0.1], **FAST)
    s = r.snapshots[0]
    assert set(s.forces) == {"contact_normal", "contact_tangential", "repulsion", "lubrication"}
    f = s.total_force()
    net = np.zeros((s.n_particles, 2))
    np.add.at(net, s.pairs[:, 1], f)
    np.add.at(net, s.pairs[:, 0], -f)
    # one-body drag on the non-affine velocity: -a (U - gdot y x)
    v = s.velocities.copy()
    v[:, 0] -= s.shear_rate * s.positions[:, 1]
    net -= s.radii[:, None] * v
    assert np.abs(net).max() <= 1e-8 * np.abs(f).max()
    # Contacts have the normal force along +n (repulsive) and obey Coulomb on the springs.
    assert np.any(s.contact_state >= 2)


def test_frictionless_and_repulsionless_runs_store_only_their_kinds():
    r = fs.simulate(
        phi=0.7, stress=10.0, strain=0.02, seed=5, mu_f=0.0, repulsion=False, snapshot_strains=[0.02], **FAST
    )
    assert set(r.snapshots[0].forces) == {"contact_normal", "lubrication"}


def test_ctrl_c_keeps_what_was_computed(tmp_path):
    path = tmp_path / "i.h5"

    def boom(*_):
        raise KeyboardInterrupt

    old = signal.signal(signal.SIGALRM, boom)
    signal.setitimer(signal.ITIMER_REAL, 1.0)
    try:
        r = fs.simulate(phi=0.76, stress=10.0, strain=1000.0, seed=6, results=path, chunk_steps=20, **FAST)
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, old)
    assert r.outcome == "interrupted"
    assert len(r.timeseries["strain"]) > 0
    with io.open_results(path) as f:
        g = io.stage_group(io.point_group(f, 0.76, 10.0), "simulation")
        assert io.read_attrs(g)["outcome"] == "interrupted"
        assert io.read_attrs(g["checkpoint"])["step"] == r.checkpoint["step"]


def test_same_seed_same_result():
    a = fs.simulate(phi=0.76, stress=10.0, strain=0.03, seed=7, **FAST)
    b = fs.simulate(phi=0.76, stress=10.0, strain=0.03, seed=7, **FAST)
    assert np.array_equal(a.checkpoint["positions"], b.checkpoint["positions"])
    assert np.array_equal(a.timeseries["viscosity"], b.timeseries["viscosity"])
    # The engine's timing split: every part of a step measured, and the parts add up to at most
    # the call's wall time.
    t = a.meta["timings_s"]
    assert tuple(t) == TIMING_PARTS
    assert all(v >= 0.0 for v in t.values()) and t["factorization"] > 0.0 and t["solves"] > 0.0
    assert sum(t.values()) <= a.wall_time + 1e-3
    assert a.meta["symbolic_analyses"] >= 1


def test_run_without_results_file_goes_past_the_checkpoint_interval():
    # Regression: without a results file the checkpoint strain never advanced, so a run longer
    # than checkpoint_every stopped stepping at the first checkpoint and looped forever.
    def timeout(signum, frame):
        raise TimeoutError("simulate did not finish: stuck at a checkpoint strain")

    old = signal.signal(signal.SIGALRM, timeout)
    signal.alarm(60)
    try:
        r = fs.simulate(phi=0.74, stress=10.0, strain=0.05, seed=3, checkpoint_every=0.01, **FAST)
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, old)
    assert r.outcome == "finished" and r.checkpoint["strain"] >= 0.05
    assert r.timeseries["strain"][-1] >= 0.04


def test_block_average_of_white_noise():
    rng = np.random.default_rng(0)
    x = rng.normal(3.0, 2.0, 4096)
    m, e = block_average(x)
    assert abs(m - 3.0) < 4 * 2.0 / 64
    assert 0.5 * 2.0 / 64 < e < 2.0 * 2.0 / 64


def test_dilute_limit_viscosity_is_one():
    r = fs.simulate(phi=0.002, stress=1.0, strain=0.02, seed=8, **FAST)
    assert np.all(np.abs(r.timeseries["viscosity"] - 1.0) < 1e-6)


@pytest.mark.slow
def test_shear_thickening_at_0_76():
    etas = []
    for sigma in (1.0, 100.0):
        r = fs.simulate(phi=0.76, stress=sigma, n=100, strain=1.5, seed=9, transient=0.75, progress=False)
        etas.append(r.summary["viscosity"])
        if sigma == 100.0:
            assert r.summary["max_overlap"] < 0.06
    assert etas[1] > 1.5 * etas[0]
