"""``<point>/tiling/NNNN``: one record per tiled snapshot (docs/results-file.md, "tiling/NNNN"),
and the stage summary the pipeline writes on ``tiling/`` (means ± standard errors over the
tilings, used by the figures).

Height units ``H``: ``<|f|>`` (the mean edge force, the default ``force_unit="mean"``),
``sigma_xy*L2000/15`` (the supplement's unit, ``force_unit="supplement"``: Γyy = 15·√(N/2000)),
``F0`` or ``<value>*F0``; the attribute ``unit_name`` names it (:data:`forcespace.tiling.FORCE_UNITS`)
and ``force_unit`` gives its value in F0; edge vectors in ``a``; imbalances in ``F0``.
"""

from __future__ import annotations

import h5py
import numpy as np

from .. import io
from ..errors import ParameterError
from ..io import ResultsFileError
from ..tiling import Tiling

__all__ = [
    "write_tiling",
    "read_tiling",
    "read_tilings",
    "clear_tilings",
    "write_tiling_summary",
    "read_tiling_summary",
]


def _height_units(unit: float, mean_unit: bool) -> str:
    if mean_unit:
        return "<|f|>"
    return "F0" if unit == 1.0 else f"{unit!r}*F0"


def _ragged(arrays, width=None):
    """Concatenate a list of arrays (None = empty) with CSR offsets."""
    lens = [0 if a is None else len(a) for a in arrays]
    offsets = np.concatenate([[0], np.cumsum(lens)]).astype(np.int64)
    parts = [np.asarray(a) for a in arrays if a is not None and len(a)]
    if width is None:
        flat = np.concatenate(parts).astype(np.int64) if parts else np.zeros(0, np.int64)
    else:
        flat = np.concatenate(parts) if parts else np.zeros((0, width))
    return flat, offsets


def write_tiling(
    group, tiling: Tiling, name: str | None = None, *, mean_unit: bool | None = None, snapshot_ref: str = "", kinds=None
):
    """Write ``tiling`` as record ``name`` (default: the next free ``NNNN``) of ``group`` (a
    point's ``tiling/`` stage group). Layout in docs/results-file.md (``tiling/NNNN``).
    ``mean_unit``: whether ``force_unit`` is the mean edge force (units ``<|f|>``); by default
    guessed from the edge forces (mean |f| = 1 in height units). ``snapshot_ref``: the path of
    the tiled snapshot within the point (e.g. ``simulation/snapshots/0003``), stored as the
    attribute ``snapshot``; ``kinds``: the force kinds that were tiled (stored as the attribute
    ``kinds``; None: the tiler's default)."""
    if not isinstance(tiling, Tiling):
        raise ParameterError(f"tiling must be a forcespace.tiling.Tiling, got {type(tiling).__name__}")
    if name is None:
        name = io.next_record_name(group)
    if mean_unit is None:
        mean_unit = bool(np.isclose(np.mean(np.linalg.norm(tiling.edge_forces, axis=1)), 1.0, rtol=1e-9))
    hu = "sigma_xy*L2000/15" if tiling.unit_name == "supplement" else _height_units(tiling.force_unit, mean_unit)
    if name in group:
        del group[name]
    g = group.create_group(name)
    w = io.write_array
    w(g, "heights", tiling.heights, hu)
    w(g, "gamma", tiling.gamma, hu, layout="columns are Gamma_x (along a), Gamma_y (along b)")
    w(g, "edges", tiling.edges, "1")
    w(g, "edge_index", tiling.edge_index, "1")
    w(g, "edge_vectors", tiling.edge_vectors, "a")
    w(g, "edge_forces", tiling.edge_forces, hu, convention="force of i on j")
    w(g, "edge_faces", tiling.edge_faces, "1", layout="left, right face seen along r_c")
    w(g, "edge_winding", tiling.edge_winding, "1")
    w(g, "residual", tiling.residual, hu)
    w(g, "imbalance", tiling.imbalance, "F0", convention="net force on the particle; NaN if removed")
    w(g, "imbalance_relative", tiling.imbalance_relative, "1")
    tv, to = _ragged(tiling.tiles, width=2)
    w(g, "tile_vertices", tv, hu)
    w(g, "tile_offsets", to, "1")
    w(g, "tile_areas", tiling.tile_areas, hu + "^2")
    fp, fo = _ragged(tiling.faces)
    w(g, "face_particles", fp, "1")
    w(g, "face_offsets", fo, "1")
    w(g, "removed", tiling.removed.astype(np.int64), "1")
    w(g, "virial", tiling.virial, "F0*a")
    w(g, "cell_matrix", tiling.cell_matrix, "a")
    io.write_attrs(
        g,
        {
            "record": "tiling",
            "convention": tiling.convention,
            "force_unit": float(tiling.force_unit),
            "force_unit_units": "F0",
            "unit_name": tiling.unit_name,
            "n_total": int(tiling.n_total),
            "snapshot": snapshot_ref,
            "kinds": None if kinds is None else list(kinds),
            "edges": tiling.edge_set,
            "summary": tiling.summary(),
        },
    )
    return g


def read_tiling(group) -> Tiling:
    """Read the ``tiling/NNNN`` record ``group`` (an h5py group) written by
    :func:`write_tiling` (``ResultsFileError`` if it is not one)."""
    attrs = io.read_attrs(group)
    if attrs.get("record") != "tiling":
        raise ResultsFileError(f"{group.file.filename}: {group.name} is not a tiling record")

    def r(key):
        return io.read_array(group, key)[0]

    tv, to = r("tile_vertices"), r("tile_offsets")
    tiles = [tv[to[k] : to[k + 1]] if to[k + 1] > to[k] else None for k in range(len(to) - 1)]
    fp, fo = r("face_particles"), r("face_offsets")
    faces = [list(map(int, fp[fo[k] : fo[k + 1]])) for k in range(len(fo) - 1)]
    return Tiling(
        heights=r("heights"),
        gamma=r("gamma"),
        force_unit=float(attrs["force_unit"]),
        convention=str(attrs["convention"]),
        edges=r("edges"),
        edge_index=r("edge_index"),
        edge_vectors=r("edge_vectors"),
        edge_forces=r("edge_forces"),
        edge_faces=r("edge_faces"),
        edge_winding=r("edge_winding"),
        residual=r("residual"),
        faces=faces,
        imbalance=r("imbalance"),
        imbalance_relative=r("imbalance_relative"),
        tiles=tiles,
        tile_areas=r("tile_areas"),
        removed=r("removed"),
        virial=r("virial"),
        cell_matrix=r("cell_matrix"),
        n_total=int(attrs["n_total"]),
        edge_set=str(attrs.get("edges", "all")),
        unit_name=str(attrs["unit_name"]) if "unit_name" in attrs else _unit_name_of(group),
    )


def _unit_name_of(group) -> str:
    """The unit name of a record written before ``unit_name`` was stored: from its heights' units."""
    hu = io.read_array(group, "heights")[1]
    return {"<|f|>": "mean", "F0": "F0"}.get(str(hu), "custom")


def clear_tilings(stage: h5py.Group) -> None:
    """Remove every record of a ``tiling/`` stage group (before a stage writes them anew)."""
    for k in list(stage):
        del stage[k]


def read_tilings(stage: h5py.Group) -> list[Tiling]:
    """Every tiling record of a point's ``tiling/`` stage group, in name order."""
    return [read_tiling(stage[n]) for n in sorted(stage) if isinstance(stage[n], h5py.Group)]


def write_tiling_summary(stage: h5py.Group, summary: dict) -> None:
    """The pipeline's ``summary`` written as attributes of ``stage`` (the point's ``tiling/``
    group): ``P``, ``N1``, ``rho_v``, ``mu``,
    ``sigma``, ``area``, ``n_vertices`` (means over the tilings) with ``<key>_err`` (standard
    errors), ``n_tilings``, ``failures`` (snapshot name → why it could not be tiled)."""
    io.write_attrs(stage, {"pipeline_summary": "means over the tilings ± standard errors", **summary})


def read_tiling_summary(stage: h5py.Group) -> dict:
    """The attributes :func:`write_tiling_summary` wrote on ``stage`` (the point's ``tiling/``
    group), decoded (empty dict if none)."""
    return io.read_attrs(stage)
