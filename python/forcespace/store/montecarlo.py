"""``<point>/montecarlo/``: the vertex-gas Monte Carlo (docs/results-file.md, "montecarlo/").

* The NPT run: table ``npt`` with columns ``sweep`` [1], ``energy`` [1] (k_B T), ``mu`` [1],
  ``area`` [<|f|>^2], and its summary as attributes of ``montecarlo/`` (``mean_mu``,
  ``mean_mu_err``, acceptances, ``pressure``, the stability check ``energy_second_virial``,
  ``energy_mean_second_half``, ``collapsing``; keys in docs/pipeline.md).
* ε scans (optional, e.g. several N_v for the Fig. 14 collapse): one subgroup per scan,
  ``eps_<method>_nv<N_v>`` with ``mu`` [1], ``eps``, ``err`` [1] (k_B T), attributes
  ``n_vertices``, ``method``, ``settings``; for Eq. 28 also ``convergence_n_mc`` and
  ``convergence_eps``. (The pipeline keeps its one Eq. 28 scan with the free energy, in
  ``theory/``.)
"""

from __future__ import annotations

import h5py
import numpy as np

from .. import io
from ..freeenergy import EpsilonScan

__all__ = ["write_npt", "read_npt", "write_epsilon_scan", "read_epsilon_scans", "write_montecarlo", "NPT_UNITS"]

#: Units of the columns of the ``npt`` table.
NPT_UNITS = {"sweep": "1", "energy": "1", "mu": "1", "area": "<|f|>^2"}


def write_npt(stage: h5py.Group, trace, summary: dict) -> None:
    """The NPT trace (a :class:`forcespace.vertexgas.Trace`) as table ``npt`` and ``summary`` as
    the attributes of the stage group."""
    io.write_table(
        stage,
        "npt",
        {"sweep": np.asarray(trace.sweep).astype(float), "energy": trace.energy, "mu": trace.mu, "area": trace.area},
        NPT_UNITS,
    )
    io.write_attrs(stage, summary)


def read_npt(stage: h5py.Group) -> tuple[dict, dict]:
    """``(columns of the npt table (empty if none), summary attributes)`` of ``stage``, the
    point's ``montecarlo/`` group (units: :data:`NPT_UNITS`)."""
    cols = io.read_table(stage, "npt") if "npt" in stage else {}
    return cols, io.read_attrs(stage)


def _scan_name(scan: EpsilonScan) -> str:
    return f"eps_{scan.method}_nv{scan.n_vertices}"


def write_epsilon_scan(stage: h5py.Group, scan: EpsilonScan) -> h5py.Group:
    """One ε scan ``scan`` as subgroup ``eps_<method>_nv<N_v>`` of ``stage`` (the point's
    ``montecarlo/`` group; replacing its datasets): ``mu`` [1], ``eps``, ``err`` [k_B T]."""
    g = stage.require_group(_scan_name(scan))
    io.write_array(g, "mu", scan.mus, "1")
    io.write_array(g, "eps", scan.eps, "1")
    io.write_array(g, "err", scan.err, "1")
    io.write_attrs(g, dict(n_vertices=scan.n_vertices, method=scan.method, settings=scan.settings))
    if scan.convergence is not None:
        io.write_array(g, "convergence_n_mc", np.asarray(scan.convergence[0]), "1")
        io.write_array(g, "convergence_eps", np.asarray(scan.convergence[1]), "1")
    return g


def read_epsilon_scans(stage: h5py.Group) -> list[EpsilonScan]:
    """Every ε scan of the stage group, by name."""
    out = []
    for name in sorted(stage):
        g = stage[name]
        if not (isinstance(g, h5py.Group) and name.startswith("eps_")):
            continue
        a = io.read_attrs(g)
        conv = None
        if "convergence_n_mc" in g:
            conv = (io.read_array(g, "convergence_n_mc")[0], io.read_array(g, "convergence_eps")[0])
        out.append(
            EpsilonScan(
                mus=io.read_array(g, "mu")[0],
                n_vertices=int(a["n_vertices"]),
                eps=io.read_array(g, "eps")[0],
                err=io.read_array(g, "err")[0],
                method=str(a["method"]),
                settings=dict(a.get("settings") or {}),
                convergence=conv,
            )
        )
    return out


def write_montecarlo(group: h5py.Group, scan: EpsilonScan, trace=None) -> None:
    """An ε scan ``scan`` and, optionally, an NPT ``trace`` (a
    :class:`forcespace.vertexgas.Trace`, with ``mean_mu`` and the acceptances as its summary;
    None: none) into ``group`` (the point's ``montecarlo/`` group): :func:`write_epsilon_scan`
    and :func:`write_npt` together (the former ``forcespace.freeenergy.write_montecarlo``)."""
    write_epsilon_scan(group, scan)
    if trace is not None:
        write_npt(
            group,
            trace,
            dict(
                mean_mu=trace.mean_mu,
                translate_acceptance=trace.translate_acceptance,
                box_acceptance=trace.box_acceptance,
            ),
        )
