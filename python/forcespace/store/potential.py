"""``<point>/potential/``: the tabulated pair potential V2 of the vertex gas (docs/results-file.md,
"potential/"; docs/vertex-gas.md): datasets ``x_nodes``, ``y_nodes`` [<|f|>] (uniform,
symmetric about 0), ``v2`` [1] (V2 = −ln g2 in k_B T at the nodes, axis 0 = h_x); attributes
``h_hc``, ``h_co``, ``steepness`` (Eqs. 22–23; None = off), ``range`` (V = 0 beyond, heights),
``wall`` (hard wall radius or None), ``compiled`` (evaluated through the engine's compiled table),
``interpolation = "bilinear"``, ``height_units``.

``<point>/potential/spinodal`` (optional: written by the pipeline's potential stage since issue
22; absent in files written before, where :func:`read_spinodal` returns None — no schema bump,
as for other optional records): the spinodal diagnosis of :mod:`forcespace.spinodal` as
attributes ``B``, ``B_err`` [<|f|>^2] (convention ``B = ∫ (e^{−V} − 1) d²h``, attraction > 0),
``rho_v``, ``rho_v_err`` [<|f|>^-2], ``rho_v_B``, ``rho_v_B_err`` [1], ``n_boot``, ``range``
[<|f|>], ``convention``, ``past`` (ρ_v·B > 1), ``reason`` (the one-line verdict).
"""

from __future__ import annotations

import h5py

from .. import io
from ..errors import ParameterError
from ..potential import STEEPNESS, PairPotential
from ..spinodal import Spinodal

__all__ = ["write_potential", "read_potential", "write_spinodal", "read_spinodal"]

#: Units of the spinodal record's scalars (stored as the JSON attribute ``scalar_units``).
SPINODAL_UNITS = {
    "B": "<|f|>^2",
    "B_err": "<|f|>^2",
    "rho_v": "<|f|>^-2",
    "rho_v_err": "<|f|>^-2",
    "rho_v_B": "1",
    "rho_v_B_err": "1",
    "disc_fraction": "1",
    "cell_area": "<|f|>^2",
    "range": "<|f|>",
}


def write_potential(group, potential: PairPotential, *, height_units: str = "<|f|>") -> None:
    """Write a tabulated potential to a ``<point>/potential`` group (docs/results-file.md):
    datasets ``x_nodes``, ``y_nodes`` [``height_units``], ``v2`` [1] (k_B T), attrs h_hc, h_co,
    steepness, range (height units), g2_pairs ("all" | "non-bonded": which vertex pairs entered
    g2), interpolation = "bilinear", height_units. ``height_units``: the tilings' height unit
    (``"<|f|>"``, or ``"sigma_xy*L2000/15"`` for the supplement's, :mod:`forcespace.store.tiling`)."""
    if potential.table is None:
        raise ParameterError("only tabulated potentials can be written (got an analytic one)")
    x, y, v = potential.table
    io.write_array(group, "x_nodes", x, height_units)
    io.write_array(group, "y_nodes", y, height_units)
    io.write_array(group, "v2", v, "1")
    d = potential.description
    io.write_attrs(
        group,
        dict(
            h_hc=d.get("h_hc"),
            h_co=d.get("h_co"),
            steepness=d.get("steepness"),
            range=d.get("range"),
            wall=d.get("wall"),
            compiled=bool(d.get("compiled", False)),
            g2_pairs=d.get("g2_pairs", "all"),
            interpolation="bilinear",
            height_units=height_units,
        ),
    )


def read_potential(group: h5py.Group, *, steepness: float = STEEPNESS) -> PairPotential:
    """The tabulated potential written by :func:`write_potential` into ``group`` (heights in
    ``<|f|>``, energies in k_B T; ``steepness``: the Fermi
    steepness when the record has none, as files written before it was stored)."""
    x = io.read_array(group, "x_nodes")[0]
    y = io.read_array(group, "y_nodes")[0]
    v = io.read_array(group, "v2")[0]
    a = io.read_attrs(group)
    pot = PairPotential.from_table(
        x,
        y,
        v,
        h_hc=a.get("h_hc"),
        h_co=a.get("h_co"),
        steepness=a.get("steepness", steepness),
        range=a.get("range"),
        wall=a.get("wall"),
        compile=bool(a.get("compiled", False)),
    )
    pot.description["g2_pairs"] = str(a.get("g2_pairs", "all"))
    return pot


def write_spinodal(stage: h5py.Group, spinodal: Spinodal) -> None:
    """Write ``spinodal`` (a :class:`forcespace.spinodal.Spinodal`) into ``stage``, the point's
    ``potential/`` group, as ``<point>/potential/spinodal`` (replacing it): attributes of
    :meth:`Spinodal.as_dict` and ``scalar_units``."""
    if "spinodal" in stage:
        del stage["spinodal"]
    g = stage.create_group("spinodal")
    io.write_attrs(g, dict(spinodal.as_dict(), record="spinodal", scalar_units=SPINODAL_UNITS))


def read_spinodal(stage: h5py.Group) -> Spinodal | None:
    """The record :func:`write_spinodal` wrote in ``stage`` (the point's ``potential/`` group),
    or None where the potential has none (a file written before the record existed)."""
    if "spinodal" not in stage:
        return None
    return Spinodal.from_dict(io.read_attrs(stage["spinodal"]))
