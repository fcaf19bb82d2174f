"""``<point>/fit/<name>``: Eq. 18 fits of the radial g2 (docs/results-file.md, "fit/";
``record = "fit_eq18"``, the pipeline writes ``eq18``), and the stage summary the pipeline
writes on ``fit/`` (``C, a, b, H, xi, I`` and their ``_err``, used by Figs. 8–10).
Units: ``C``, ``a``, ``H`` [1], ``b`` [``<|f|>^-2``], ``xi``, ``I`` [``<|f|>``].
"""

from __future__ import annotations

import h5py
import numpy as np

from .. import io
from ..errors import ParameterError
from ..fitting import G2PeakFit
from ..io import ResultsFileError

__all__ = ["write_fit", "read_fit", "write_fit_summary", "read_fit_summary"]


def _fit_units(h: str) -> dict:
    """Units of the Eq. 18 parameters and derived measures for heights in units ``h``."""
    return {"C": "1", "a": "1", "b": f"{h}^-2", "H": "1", "xi": h, "I": h}


def write_fit(group, fit: G2PeakFit, name: str = "eq18", height_units: str = "<|f|>"):
    """Write an :class:`G2PeakFit` as subgroup ``name`` of a point's ``fit/`` stage group: a
    one-row table ``values`` (C, a, b, H, ξ, I and their ``*_err``, with units), the covariance
    ``cov`` (3×3, order C, a, b) and attributes ``chi2``, ``dof``, ``n_points``, ``record``.
    ``height_units``: the unit text of the heights the fit was made in (default ``"<|f|>"``,
    the mean edge-force magnitude): ``xi`` and ``I`` are in it, ``b`` in its inverse square."""
    if not isinstance(fit, G2PeakFit):
        raise ParameterError(f"fit must be a forcespace.fitting.G2PeakFit, got {type(fit).__name__}")
    if name in group:
        del group[name]
    g = group.create_group(name)
    s = fit.summary()
    u = _fit_units(height_units)
    cols, units = {}, {}
    for k in ("C", "a", "b", "H", "xi", "I"):
        cols[k], cols[k + "_err"] = np.array([s[k]]), np.array([s[k + "_err"]])
        units[k] = units[k + "_err"] = u[k]
    io.write_table(g, "values", cols, units)
    io.write_array(g, "cov", fit.cov, f"products of (1, 1, {height_units}^-2)", order="C, a, b")
    io.write_attrs(g, {"record": "fit_eq18", "chi2": fit.chi2, "dof": fit.dof, "n_points": fit.n_points})
    return g


def read_fit(group) -> G2PeakFit:
    """Read the ``fit/<name>`` record ``group`` (an h5py group) written by :func:`write_fit`
    (``ResultsFileError`` if it is not one)."""
    attrs = io.read_attrs(group)
    if attrs.get("record") != "fit_eq18":
        raise ResultsFileError(f"{group.file.filename}: {group.name} is not an Eq. 18 fit record")
    v = io.read_table(group, "values")
    cov, _ = io.read_array(group, "cov")
    return G2PeakFit(
        params=np.array([v["C"][0], v["a"][0], v["b"][0]]),
        cov=cov,
        chi2=float(attrs["chi2"]),
        dof=int(attrs["dof"]),
        n_points=int(attrs["n_points"]),
    )


def write_fit_summary(stage: h5py.Group, summary: dict) -> None:
    """The pipeline's ``summary`` written as attributes of ``stage`` (the point's ``fit/``
    group): ``C, a, b, H, xi, I`` and ``*_err``."""
    io.write_attrs(stage, summary)


def read_fit_summary(stage: h5py.Group) -> dict:
    """The attributes :func:`write_fit_summary` wrote on ``stage`` (the point's ``fit/``
    group), decoded."""
    return io.read_attrs(stage)
