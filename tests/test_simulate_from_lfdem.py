"""Continuing an imported LF_DEM run (the sample: N = 500, φ = 0.78, σ = 10σ0, k_n = 1e4,
t_r = 1e-3, Euler, disp_max = 1e-3) from its snapshot at strain 0.9 on LF_DEM's own settings.

The snapshot has no spring stretches; they are recovered from its tangential contact forces
(the dashpot's part recomputed at its velocities). Then the continued run starts in LF_DEM's
state — its first shear rate within a few % of LF_DEM's (six printed digits of the positions
limit: 1e-4 of overlap is 1 F0 of spring force) — and keeps its stress: the particle pressure and
μ over the first 0.5 strain agree with LF_DEM's over the rest of its run within two combined
standard errors. With unstretched springs the start is far off (friction lost)."""

import warnings

import numpy as np
import pytest
from lfdem_sample import run as sample_run

import forcespace as fs
from forcespace.averages import block_average

SETTINGS = dict(
    kn=1e4,
    integrator="euler",
    disp_max=1e-3,
    dashpot="relaxation",
    contact_relaxation_time=1e-3,
    rotation_stresslet="ym",
    progress=False,
)


@pytest.fixture(scope="module")
def sample():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return sample_run()


def test_continued_lfdem_run_starts_in_its_state_and_keeps_its_stress(sample):
    snap = sample.snapshots[0]
    assert snap.strain == pytest.approx(0.9)
    r = fs.continue_from(snap, 0.5, **SETTINGS)
    ours = r.timeseries
    assert ours["strain"][0] == pytest.approx(0.9, abs=1e-4)
    assert ours["shear_rate"][0] == pytest.approx(snap.shear_rate, rel=0.1)
    ts = sample.timeseries
    w = ts["strain"] >= 0.9 - 1e-9
    for key, lf in (
        ("particle_pressure", ts["particle_pressure"][w]),
        ("mu", ts["shear_stress"][w] / ts["particle_pressure"][w]),
    ):
        m_lf, e_lf = block_average(lf, 4)
        m, e = block_average(ours[key], 4)
        assert abs(m - m_lf) <= 2.0 * np.hypot(e, e_lf), (
            f"{key}: ours {m:.4g} ± {e:.2g}, LF_DEM {m_lf:.4g} ± {e_lf:.2g}"
        )


def test_without_the_stretches_the_friction_is_lost(sample):
    snap = sample.snapshots[0]
    r = fs.continue_from(snap, 0.002, stretch="zero", record_every=1e-4, **SETTINGS)
    assert r.timeseries["shear_rate"][0] > 3.0 * snap.shear_rate
