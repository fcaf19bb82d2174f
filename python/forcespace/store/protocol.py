"""``<point>/simulation/protocol/``: a shear protocol's own results (:mod:`forcespace.protocols`,
docs/results-file.md): attributes ``kind``, ``description`` (JSON: the protocol and its
parameters, as in ``simulation/`` ``params["protocol"]``) and the scalar results (oscillation:
``G_prime``, ``G_double_prime``, ``eta_prime``, the harmonics ``I<k>_I1`` and their ``*_err``,
…); one table per tabular result: ``cycles`` and ``lissajous`` (oscillation), ``reversals``
(reversal), ``steps`` (ramp). Units per column from its name (:func:`column_units`)."""

from __future__ import annotations

import h5py
import numpy as np

from .. import io

__all__ = ["write_protocol", "read_protocol", "column_units"]

_RATE = "F0/(6*pi*eta0*a^2)"
_UNITS = {
    "G_prime": "sigma0",
    "G_double_prime": "sigma0",
    "stress_amplitude": "sigma0",
    "shear_stress": "sigma0",
    "stress": "sigma0",
    "particle_pressure": "sigma0",
    "N1": "sigma0",
    "shear_rate": _RATE,
}


def column_units(name: str) -> str:
    """Units of a protocol-table column: stresses and moduli ``sigma0``, viscosities ``eta0``,
    shear rates ``F0/(6*pi*eta0*a^2)``, everything else (strains, phases, ratios, counts) ``1``;
    ``<x>_err`` as ``<x>``."""
    base = name[:-4] if name.endswith("_err") else name
    if base.startswith("viscosity"):
        return "eta0"
    return _UNITS.get(base, "1")


def write_protocol(point: h5py.Group, results: dict) -> h5py.Group:
    """Write (replace) ``simulation/protocol/`` of the point group ``point`` from ``results``,
    a :attr:`SimulationResult.protocol`
    (``description`` and the protocol's results: dicts of 1D arrays become tables, numbers
    attributes)."""
    sim = io.stage_group(point, "simulation", create=True)
    if "protocol" in sim:
        del sim["protocol"]
    g = sim.create_group("protocol")
    desc = dict(results.get("description") or {})
    attrs = {"kind": str(desc.get("kind", "")), "description": desc}
    for key, value in results.items():
        if key == "description":
            continue
        if isinstance(value, dict):
            cols = {k: np.asarray(v, dtype=np.float64) for k, v in value.items()}
            if cols and all(c.size for c in cols.values()):
                io.write_table(g, key, cols, {k: column_units(k) for k in cols})
        elif isinstance(value, (int, float, np.integer, np.floating)):
            attrs[key] = float(value) if isinstance(value, (float, np.floating)) else int(value)
    io.write_attrs(g, attrs)
    return g


def read_protocol(point: h5py.Group) -> dict:
    """The protocol results of ``point`` as written by :func:`write_protocol` ({} if none):
    ``description``, the scalars, and each table as a dict of arrays."""
    sim = point.get("simulation")
    if sim is None or "protocol" not in sim:
        return {}
    g = sim["protocol"]
    out = io.read_attrs(g)
    out.pop("kind", None)
    for name in g:
        if isinstance(g[name], h5py.Group) and "columns" in g[name].attrs:
            out[name] = io.read_table(g, name)
    return out
