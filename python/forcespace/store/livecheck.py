"""``/live_check/``: the pipeline's live check (``[live]``, :mod:`forcespace.pipeline.live`) — one
short live run of the simulator continuing an input point, compared with that point's shipped
steady-state series.

Layout: the group's attributes hold the check's record (JSON where not scalar): ``phi``,
``sigma`` (σ0), ``strain`` (the live run's strain), ``start_strain``, ``source`` (the input
file), ``hash`` (of the configuration it ran with), ``wall_s``, ``steps``, ``outcome`` and, per
compared quantity ``q`` (``particle_pressure`` in σ0, ``mu`` dimensionless, ``viscosity`` in
η0): ``q_live`` (mean over the live run), ``q_shipped`` and ``q_shipped_err`` (the input's
steady-state mean and block error), ``q_window_sd`` (the standard deviation of the input's
means over windows of the live run's strain), ``q_z`` = (live − shipped)/window_sd and
``q_consistent`` (|z| ≤ ``z_max``); ``consistent`` (all of them). ``timeseries`` is the live
run's series (units of :data:`forcespace.trajectory.TIMESERIES_UNITS`).
"""

from __future__ import annotations

import h5py
import numpy as np

from .. import io
from ..trajectory import TIMESERIES_UNITS

__all__ = ["write_live_check", "read_live_check", "GROUP"]

#: Name of the group at the file's root.
GROUP = "live_check"


def write_live_check(f: h5py.File, record: dict, timeseries: dict) -> h5py.Group:
    """Replace ``/live_check`` of the open results file ``f`` with ``record`` (attributes) and the live
    run's ``timeseries`` (column → array). Open the file with :func:`forcespace.io.open_results`
    (``"a"``): the write is atomic."""
    if GROUP in f:
        del f[GROUP]
    g = f.create_group(GROUP)
    io.write_attrs(g, dict(record, record="live_check"))
    cols = {k: np.asarray(v) for k, v in timeseries.items()}
    if cols:
        io.write_table(g, "timeseries", cols, {k: TIMESERIES_UNITS.get(k, "1") for k in cols})
    return g


def read_live_check(f: h5py.File) -> tuple[dict, dict] | None:
    """``(record, timeseries)`` of ``/live_check`` of the open results file ``f``, or None when
    the file has none."""
    if GROUP not in f:
        return None
    g = f[GROUP]
    rec = io.read_attrs(g)
    rec.pop("record", None)
    ts = io.read_table(g, "timeseries") if "timeseries" in g else {}
    return rec, ts
