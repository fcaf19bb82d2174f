"""The stress-controlled path of :func:`forcespace.simulate` is pinned bitwise: a SHA-256 of every
time-series column and of the final checkpoint. The first stiffness rule's trajectory
(:data:`forcespace.params.FIRST_STIFFNESS_RULE`, the default until 2026-12-25) recorded from the
code before the shear protocols of issue 15 existed (commit e0ed0e8), and today's default
(implicit springs, overlaps in [0.5%, 1%]) recorded when it became the default. Same seed → same
trajectory, whatever was added."""

from __future__ import annotations

import hashlib

import numpy as np

import forcespace as fs
from forcespace.params import FIRST_STIFFNESS_RULE

#: The first rule, recorded at commit e0ed0e8 (before forcespace.protocols): (sha256, steps, rows).
PINNED = ("58ae8b073fb0a7d157c52eab484e9e00334348f4fc291b96e55919604e1293bc", 7161, 70)

#: Today's default, recorded when it became the default (2026-12-25): (sha256, steps, rows).
PINNED_DEFAULT = ("25d6add18d59751da66bfb05487d711459c0c616b872c792a99c920cdb3f482e", 1658, 70)

#: The columns that existed at that commit (later columns are not part of the pin).
PINNED_COLUMNS = (
    "N1",
    "coulomb_ratio",
    "contact_number",
    "dt",
    "frictional_fraction",
    "kn",
    "max_overlap",
    "min_gap",
    "mu",
    "particle_pressure",
    "shear_rate",
    "shear_stress",
    "sigma_xx",
    "sigma_yy",
    "solve_residual",
    "strain",
    "stress_error",
    "time",
    "viscosity",
    "viscosity_contact",
    "viscosity_dashpot",
    "viscosity_hydro",
    "viscosity_repulsion",
)


def _digest(r) -> str:
    h = hashlib.sha256()
    for k in sorted(PINNED_COLUMNS):
        h.update(k.encode())
        h.update(np.ascontiguousarray(r.timeseries[k], dtype=np.float64).tobytes())
    for k in ("positions", "contact_pairs", "contact_stretch"):
        h.update(np.ascontiguousarray(r.checkpoint[k]).tobytes())
    h.update(np.float64(r.checkpoint["strain"]).tobytes())
    h.update(np.float64(r.checkpoint["time"]).tobytes())
    return h.hexdigest()


def _run(**kw):
    return fs.simulate(phi=0.78, stress=10.0, n=40, strain=0.35, seed=3, progress=False, record_every=0.005, **kw)


def test_the_first_rules_stress_controlled_run_is_bitwise_that_of_before_the_protocols():
    r = _run(**FIRST_STIFFNESS_RULE)
    assert (int(r.checkpoint["step"]), len(r.timeseries["strain"])) == PINNED[1:]
    assert _digest(r) == PINNED[0]


def test_the_default_stress_controlled_run_is_bitwise_as_pinned():
    r = _run()
    assert r.params["integrator"] == "implicit" and r.params["max_overlap"] == 0.01
    assert (int(r.checkpoint["step"]), len(r.timeseries["strain"])) == PINNED_DEFAULT[1:]
    assert _digest(r) == PINNED_DEFAULT[0]
