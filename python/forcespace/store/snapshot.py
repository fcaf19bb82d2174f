"""``simulation/snapshots/NNNN``: snapshot records (docs/results-file.md, "Snapshot").

A :class:`forcespace.Snapshot` (positions, radii, cell, pairs, force of i on j by kind, contact
states, optional velocities) as a group with ``record = "snapshot"``. Units: lengths ``a``,
forces ``F0``, velocities ``F0/(6πη0a)``, angular velocities and rates ``F0/(6πη0a²)``.
"""

from __future__ import annotations

import h5py
import numpy as np

from .. import io
from ..errors import ParameterError
from ..io import UNITS, ResultsFileError
from ..snapshot import FORCE_KINDS, Snapshot

__all__ = ["SNAPSHOT_SCALAR_UNITS", "write_snapshot", "read_snapshot", "list_snapshots", "read_snapshots"]

#: Units of the scalar attributes of a snapshot group.
SNAPSHOT_SCALAR_UNITS = {"strain": UNITS["dimensionless"], "shear_rate": UNITS["rate"], "stress": UNITS["stress"]}


def write_snapshot(group: h5py.Group, snapshot: Snapshot, name: str) -> h5py.Group:
    """Write ``snapshot`` as subgroup ``name`` of ``group`` (replacing an existing one).

    Layout: datasets ``positions`` (N, 2) [a], ``radii`` (N,) [a], ``cell_matrix`` (2, 2) [a]
    (columns are the lattice vectors), ``pairs`` (M, 2) [1], ``forces/<kind>`` (M, 2) [F0] (force
    of i on j, one dataset per kind present), ``contact_state`` (M,) [1], optional
    ``velocities`` (N, 2) [F0/(6πη0a)], ``angular_velocities`` (N,) [F0/(6πη0a²)] and
    ``contact_dashpot`` (M, 2) [F0] (the dashpot part of the contact forces);
    attributes ``strain`` [1], ``shear_rate`` [F0/(6πη0a²)], ``stress`` [σ0] (their units in
    attribute ``scalar_units``), ``meta`` (JSON) and ``record = "snapshot"``.
    """
    if not isinstance(snapshot, Snapshot):
        raise ParameterError(f"snapshot must be a forcespace.Snapshot, got {type(snapshot).__name__}")
    if name in group:
        del group[name]
    g = group.create_group(name)
    io.write_array(g, "positions", snapshot.positions, UNITS["length"])
    io.write_array(g, "radii", snapshot.radii, UNITS["length"])
    io.write_array(g, "cell_matrix", snapshot.cell_matrix, UNITS["length"])
    io.write_array(g, "pairs", np.asarray(snapshot.pairs, dtype=np.int64).reshape(-1, 2), UNITS["dimensionless"])
    fg = g.create_group("forces")
    for kind, arr in snapshot.forces.items():
        if kind not in FORCE_KINDS:
            raise ParameterError(f"unknown force kind {kind!r}; allowed: {sorted(FORCE_KINDS)}")
        io.write_array(
            fg, kind, np.asarray(arr, dtype=np.float64).reshape(-1, 2), UNITS["force"], convention="force of i on j"
        )
    io.write_array(
        g,
        "contact_state",
        np.asarray(snapshot.contact_state, dtype=np.int8),
        UNITS["dimensionless"],
        codes="0 none, 1 frictionless, 2 sticking, 3 sliding",
    )
    if snapshot.contact_dashpot is not None:
        io.write_array(g, "contact_dashpot", snapshot.contact_dashpot, "F0")
    if snapshot.velocities is not None:
        io.write_array(g, "velocities", snapshot.velocities, UNITS["velocity"])
    if snapshot.angular_velocities is not None:
        io.write_array(g, "angular_velocities", snapshot.angular_velocities, UNITS["angular_velocity"])
    g.attrs["strain"] = float(snapshot.strain)
    g.attrs["shear_rate"] = float(snapshot.shear_rate)
    g.attrs["stress"] = float(snapshot.stress)
    io.write_attrs(g, {"scalar_units": SNAPSHOT_SCALAR_UNITS, "meta": dict(snapshot.meta), "record": "snapshot"})
    return g


def read_snapshot(group: h5py.Group) -> Snapshot:
    """Read a snapshot group written by :func:`write_snapshot` (validated by
    :meth:`Snapshot.from_arrays`)."""
    fname = group.file.filename
    if not isinstance(group, h5py.Group) or io.record_kind(group) != "snapshot":
        raise ResultsFileError(f"{fname}: {group.name} is not a snapshot record")
    expected = {
        "positions": UNITS["length"],
        "radii": UNITS["length"],
        "cell_matrix": UNITS["length"],
        "pairs": UNITS["dimensionless"],
        "contact_state": UNITS["dimensionless"],
    }
    data = {}
    for key, unit in expected.items():
        arr, u = io.read_array(group, key)
        if u != unit:
            raise ResultsFileError(f"{fname}: {group.name}/{key} is in {u!r}, expected {unit!r}")
        data[key] = arr
    forces = {}
    if "forces" in group:
        for kind in group["forces"]:
            arr, u = io.read_array(group["forces"], kind)
            if u != UNITS["force"]:
                raise ResultsFileError(f"{fname}: {group.name}/forces/{kind} is in {u!r}, expected 'F0'")
            forces[kind] = arr
    opt = {}
    for key, unit in (
        ("velocities", UNITS["velocity"]),
        ("angular_velocities", UNITS["angular_velocity"]),
        ("contact_dashpot", "F0"),
    ):
        if key in group:
            arr, u = io.read_array(group, key)
            if u != unit:
                raise ResultsFileError(f"{fname}: {group.name}/{key} is in {u!r}, expected {unit!r}")
            opt[key] = arr
    try:
        return Snapshot.from_arrays(
            data["positions"],
            data["radii"],
            data["cell_matrix"],
            data["pairs"],
            forces,
            data["contact_state"],
            strain=float(group.attrs.get("strain", 0.0)),
            shear_rate=float(group.attrs.get("shear_rate", np.nan)),
            stress=float(group.attrs.get("stress", np.nan)),
            meta=io.read_attrs(group).get("meta", {}),
            **opt,
        )
    except ValueError as e:
        raise ResultsFileError(f"{fname}: snapshot {group.name} is invalid: {e}") from None


def list_snapshots(group: h5py.Group) -> list[str]:
    """Names of the snapshot records directly under ``group``, in order."""
    return sorted(k for k, v in group.items() if isinstance(v, h5py.Group) and io.record_kind(v) == "snapshot")


def read_snapshots(group: h5py.Group) -> list[tuple[str, Snapshot]]:
    """Every snapshot record directly under ``group`` as ``(name, Snapshot)``, in name order."""
    return [(name, read_snapshot(group[name])) for name in list_snapshots(group)]
