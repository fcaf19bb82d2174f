"""``<point>/g2/<name>``: vertex pair correlations (docs/results-file.md, "g2/"), one group per
histogram (``record = "g2"``; the pipeline writes ``cartesian`` and ``radial``), and the stage
summary the pipeline writes on ``g2/`` (``h_max`` used, lobe angles ``theta1``, ``theta2``).
Heights in units of the mean edge force (``<|f|>``), angles in radians.
"""

from __future__ import annotations

import h5py

from .. import io
from ..correlation import G2
from ..errors import ParameterError
from ..io import ResultsFileError

__all__ = ["write_g2", "read_g2", "write_g2_summary", "read_g2_summary"]


def write_g2(group, result: G2, name: str, height_units: str = "<|f|>"):
    """Write ``result`` (a :class:`~forcespace.correlation.G2`) as subgroup ``name`` of
    ``group``, a point's ``g2/`` stage group (replacing it); heights in ``height_units``
    (unit text, default ``"<|f|>"``, the mean edge-force magnitude):
    datasets ``g2``, ``err`` [1], ``counts`` [1], ``per_snapshot`` [1], ``edges0``, ``edges1``
    (h_x, h_y edges [heights], or |h| edges [heights] and θ edges [rad]), ``bin_areas``
    [heights²], ``n_vertices`` [1]; attributes ``record = "g2"``, ``grid``, ``pairs`` ("all" | "non-bonded")."""
    if not isinstance(result, G2):
        raise ParameterError(f"result must be a forcespace.correlation.G2, got {type(result).__name__}")
    if name in group:
        del group[name]
    g = group.create_group(name)
    io.write_array(g, "g2", result.g2, "1")
    io.write_array(g, "err", result.err, "1")
    io.write_array(g, "counts", result.counts, "1", counting="ordered pairs i != j")
    io.write_array(g, "per_snapshot", result.per_snapshot, "1")
    io.write_array(g, "edges0", result.edges[0], height_units)
    io.write_array(g, "edges1", result.edges[1], height_units if result.grid == "cartesian" else "rad")
    io.write_array(g, "bin_areas", result.areas, height_units + "^2")
    io.write_array(g, "n_vertices", result.n_vertices, "1")
    io.write_attrs(g, {"record": "g2", "grid": result.grid, "pairs": result.pairs})
    return g


def read_g2(group) -> G2:
    """Read the ``g2/<name>`` record ``group`` (an h5py group) written by :func:`write_g2`
    (``ResultsFileError`` if it is not one)."""
    attrs = io.read_attrs(group)
    if attrs.get("record") != "g2":
        raise ResultsFileError(f"{group.file.filename}: {group.name} is not a g2 record")

    def r(key):
        return io.read_array(group, key)[0]

    return G2(
        grid=str(attrs["grid"]),
        edges=(r("edges0"), r("edges1")),
        g2=r("g2"),
        err=r("err"),
        counts=r("counts"),
        per_snapshot=r("per_snapshot"),
        n_vertices=r("n_vertices"),
        areas=r("bin_areas"),
        pairs=str(attrs.get("pairs", "all")),
    )


def write_g2_summary(stage: h5py.Group, summary: dict) -> None:
    """The pipeline's ``summary`` written as attributes of ``stage`` (the point's ``g2/``
    group): ``n_snapshots``, ``h_max`` (used),
    ``h_max_requested``, ``theta1``, ``theta2`` and their ``_err`` (degrees), or
    ``lobe_angles`` (why not determined)."""
    io.write_attrs(stage, summary)


def read_g2_summary(stage: h5py.Group) -> dict:
    """The attributes :func:`write_g2_summary` wrote on ``stage`` (the point's ``g2/`` group),
    decoded."""
    return io.read_attrs(stage)
