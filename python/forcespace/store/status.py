"""The pipeline's status of a point: the JSON attribute ``pipeline_status`` on the point group
(docs/pipeline.md, "Idempotence and resuming"): ``{stage: {status, hash, seconds, reason, run,
finished_utc, results}}``, status one of ``done``, ``imported``, ``started`` (the simulation
began: running, or interrupted), ``unavailable``, ``blocked``, ``not_applicable``, ``failed``.
"""

from __future__ import annotations

import json

import h5py

from .. import io

__all__ = ["STATUS_ATTR", "read_status", "write_status"]

#: Name of the attribute on the point group.
STATUS_ATTR = "pipeline_status"


def read_status(point: h5py.Group) -> dict:
    """The ``pipeline_status`` of an open point group (empty dict if none)."""
    raw = io.read_attr(point, STATUS_ATTR)
    if raw is None:
        return {}
    if isinstance(raw, str):  # written as plain JSON text before schema version 2
        return json.loads(raw)
    return dict(raw)


def write_status(point: h5py.Group, status: dict) -> None:
    """Replace the point's status (stored as a JSON attribute, like every structured attribute)."""
    io.write_attrs(point, {STATUS_ATTR: status})
