"""Upgrading results files of an older schema version (``forcespace migrate FILE``).

:data:`forcespace.io.SCHEMA_VERSION` is the one version this forcespace reads and writes; files
of an older version are refused by :func:`forcespace.io.open_results` with the command that
upgrades them. Each step below rewrites one version into the next, inside one atomic update.

* **1 → 2**: the pipeline's ``pipeline_status`` becomes a JSON attribute like every other
  (``json:`` text, :mod:`forcespace.store.status`); a ``theory/`` group of the former
  ``freeenergy.write_theory`` layout (``mu``, ``F``) gets the one layout (``mu_grid``,
  ``free_energy`` [kT]).
"""

from __future__ import annotations

import h5py

from .. import io
from .status import STATUS_ATTR, read_status, write_status

__all__ = ["migrate"]


def _v1_to_v2(f: h5py.File) -> None:
    for name in f.get("points", {}):
        point = f["points"][name]
        if STATUS_ATTR in point.attrs:
            write_status(point, read_status(point))
        th = point.get("theory")
        if th is not None and "mu" in th and "mu_grid" not in th and "F" in th:
            mu, _ = io.read_array(th, "mu")
            F, _ = io.read_array(th, "F")
            io.write_array(th, "mu_grid", mu, "1")
            io.write_array(th, "free_energy", F, "kT")
            del th["mu"], th["F"]


_STEPS = {1: _v1_to_v2}


def migrate(path) -> tuple[int, int]:
    """Upgrade the results file at ``path`` to :data:`forcespace.io.SCHEMA_VERSION` in place
    (atomically: on any error the file is left as it was). Returns ``(old version, new
    version)``; a file already at the current version is left untouched."""
    with io.open_results(path, "r", schema_versions=tuple(range(1, io.SCHEMA_VERSION + 1))) as f:
        old = io.schema_version(f)
    if old == io.SCHEMA_VERSION:
        return old, old
    with io.open_results(path, "a", schema_versions=(old,)) as f:
        for v in range(old, io.SCHEMA_VERSION):
            _STEPS[v](f)
            f.attrs["schema_version"] = v + 1
    return old, io.SCHEMA_VERSION
