"""Import an LF_DEM run into a results file: :func:`import_lfdem` (``forcespace import-lfdem``).

The reader, :mod:`forcespace.lfdem`, parses LF_DEM's text files into snapshots and time series
and never touches a results file (the analysis layer); this driver writes what it reads through
:mod:`forcespace.store` (the layer above the store, beside :mod:`forcespace.simulate`;
docs/architecture.md). Units as in :mod:`forcespace.lfdem`: lengths a, forces F0, stresses σ0.
"""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np

from . import io, store
from ._progress import show_progress
from .errors import ParameterError
from .lfdem import (
    LFDEMFormatError,
    LFDEMWarning,
    _first_header,
    _interaction_counts,
    iter_lfdem_snapshots,
    lfdem_files,
    read_lfdem_timeseries,
)

__all__ = ["import_lfdem"]


def import_lfdem(
    path_or_prefix,
    out,
    *,
    phi: float | None = None,
    stress: float | None = None,
    progress: bool | None = None,
    fresh: bool = False,
) -> str:
    """Convert the LF_DEM run at ``path_or_prefix`` (a run's prefix or one of its files, as for
    :func:`forcespace.lfdem.read_lfdem`) into the results file ``out`` (created or updated
    atomically): point ``(phi, stress)`` (default: the header's VF and the snapshots' target stress; σ in
    σ0), its ``simulation/snapshots/NNNN`` (streamed one at a time), ``simulation/timeseries``
    and the ``simulation`` attribute ``source``; a provenance record. A point of ``out`` that
    already holds simulation data (a run of the simulator or another import) is refused with a
    one-line :class:`~forcespace.errors.ParameterError` and ``out`` left as it was, unless
    ``fresh``: then its whole ``simulation/`` group is replaced and every stage derived from it
    (tilings, g2, …, their pipeline records) deleted (:mod:`forcespace.store.lineage`). Ctrl-C
    leaves ``out`` as it was. ``progress``: show a progress bar (tqdm) of the snapshots
    written (None, the default: only when stderr is a terminal; ``forcespace import-lfdem``
    shows it). Returns a one-paragraph summary."""
    from tqdm import tqdm

    if stress is not None and not (np.isfinite(float(stress)) and float(stress) > 0):
        raise ParameterError(f"stress = {float(stress):g} must be a finite number > 0 (the imposed stress, sigma0)")
    if phi is not None and not 0 < float(phi) < 1:
        raise ParameterError(f"phi = {float(phi):g} must be an area fraction in (0, 1)")
    files = lfdem_files(path_or_prefix)
    header = _first_header(files["par"])
    ts, units = read_lfdem_timeseries(files)
    snaps = iter_lfdem_snapshots(path_or_prefix, files, _interaction_counts(ts))
    first = next(snaps, None)
    if first is None:
        raise LFDEMFormatError(f"{files['par']}: no complete snapshot")
    phi = header.volume_fraction if phi is None else float(phi)
    if phi is None:
        raise LFDEMFormatError(f"{files['par']}: header has no VF; give phi")
    stress = first.stress if stress is None else float(stress)
    if not np.isfinite(stress):
        raise LFDEMFormatError(f"{files['par']}: no target stress in the snapshots; give stress")
    src = {"program": "LF_DEM", **header.as_dict(), "files": {k: str(v) if v else None for k, v in files.items()}}
    if not fresh and Path(out).is_file():  # refused before any work (write_import checks it again)
        with io.open_results(out, "r") as f:
            if "points" in f and io.point_name(phi, stress) in f["points"]:
                store.check_replace(io.point_group(f, phi, stress), fresh=False)
    bar = tqdm(desc="import-lfdem", unit="snapshot", disable=not show_progress(progress))

    def check(snap):
        if snap.stress != stress and np.isfinite(snap.stress):
            warnings.warn(
                f"{snap.meta['par_file']}:{snap.meta['par_line']}: snapshot target stress "
                f"{snap.stress:g} differs from the point's {stress:g}",
                LFDEMWarning,
                stacklevel=4,
            )
        bar.update()

    try:
        with io.open_results(out, "a") as f:
            point = io.point_group(f, phi, stress, create=True)
            n = store.write_import(point, _chain(first, snaps), ts, units, src, on_snapshot=check, fresh=fresh)
            io.write_provenance(
                f, {"import": "lfdem", "prefix": str(path_or_prefix), **header.as_dict()}, {}, stage="import-lfdem"
            )
    finally:
        bar.close()
    rows = len(next(iter(ts.values()))) if ts else 0
    return (
        f"imported {n} snapshots and a {rows}-row time series of LF_DEM run {files['par'].name} "
        f"into {out} at point {io.point_name(phi, stress)}"
    )


def _chain(first, rest):
    yield first
    yield from rest
