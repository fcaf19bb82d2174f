"""``/verdict/``: the theory's verdict per point (docs/results-file.md, "/verdict/"; written by the
pipeline's study stage, :mod:`forcespace.pipeline.study`; optional — files written before issue 22
have none and :func:`read_verdict` returns None, an additive record without a schema bump).

* table ``points``, one row per point with a theory record: ``phi`` [1], ``sigma`` [sigma0],
  ``mu_sim``, ``mu_sim_err``, ``mu_tiling``, ``mu_tiling_err`` [1], ``rho_v`` [<|f|>^-2],
  ``n_vertices`` [1], ``sigma_F`` [<|f|>], ``rho_star`` [<|f|>^-2] (the null model's
  leave-one-out density), ``mu_null``, ``mu_null_err``, ``mu_paper`` [1] (the paper route's
  F-minimum whatever its verdict), ``paper_defined`` [1] (0/1), ``mu_controlled``,
  ``mu_controlled_err`` [1] (NaN: undefined), ``rho_v_B``, ``rho_v_B_err`` [1], ``B``, ``B_err``
  [<|f|>^2] (NaN: no spinodal record);
* attribute ``verdicts`` (JSON list, one per row): ``{"paper", "controlled", "spinodal"}``, the
  one-line verdicts; attribute ``summary``: one line for the study.
"""

from __future__ import annotations

import h5py
import numpy as np

from .. import io
from ..spinodal import Spinodal
from ..verdict import PointVerdict

__all__ = ["VERDICT_UNITS", "write_verdict", "read_verdict"]

#: Columns of ``/verdict/points`` and their units.
VERDICT_UNITS = {
    "phi": "1",
    "sigma": "sigma0",
    "mu_sim": "1",
    "mu_sim_err": "1",
    "mu_tiling": "1",
    "mu_tiling_err": "1",
    "rho_v": "<|f|>^-2",
    "n_vertices": "1",
    "sigma_F": "<|f|>",
    "rho_star": "<|f|>^-2",
    "mu_null": "1",
    "mu_null_err": "1",
    "mu_paper": "1",
    "paper_defined": "1",
    "mu_controlled": "1",
    "mu_controlled_err": "1",
    "rho_v_B": "1",
    "rho_v_B_err": "1",
    "B": "<|f|>^2",
    "B_err": "<|f|>^2",
}

_SPINODAL_COLUMNS = ("rho_v_B", "rho_v_B_err", "B", "B_err")


def _num(x) -> float:
    return float("nan") if x is None else float(x)


def write_verdict(f: h5py.File, points: list[PointVerdict], summary: str) -> h5py.Group:
    """Replace ``/verdict`` of the open study file ``f`` with ``points`` (:class:`PointVerdict`
    list; columns and units :data:`VERDICT_UNITS`) and the study's one-line ``summary``."""
    if "verdict" in f:
        del f["verdict"]
    g = f.create_group("verdict")
    cols = {k: [] for k in VERDICT_UNITS}
    texts = []
    for p in points:
        for k in VERDICT_UNITS:
            if k in _SPINODAL_COLUMNS:
                cols[k].append(_num(getattr(p.spinodal, k)) if p.spinodal is not None else float("nan"))
            else:
                cols[k].append(_num(getattr(p, k)))
        texts.append(
            {"paper": p.paper, "controlled": p.controlled, "spinodal": p.spinodal.reason() if p.spinodal else ""}
        )
    if points:
        io.write_table(g, "points", {k: np.asarray(v, dtype=float) for k, v in cols.items()}, VERDICT_UNITS)
    io.write_attrs(g, {"verdicts": texts, "summary": summary})
    return g


def read_verdict(f: h5py.File) -> tuple[list[PointVerdict], str] | None:
    """``(points, summary)`` as :func:`write_verdict` wrote them in the open study file ``f``,
    or None without ``/verdict``.
    The spinodal of a row is rebuilt from its columns (its bootstrap count and range are not
    kept here: ``<point>/potential/spinodal`` has them)."""
    if "verdict" not in f:
        return None
    g = f["verdict"]
    a = io.read_attrs(g)
    texts = a.get("verdicts", [])
    if "points" not in g:
        return [], str(a.get("summary", ""))
    t = io.read_table(g, "points")
    out = []
    for k, txt in enumerate(texts):
        row = {c: float(t[c][k]) for c in t}
        sp = None
        if np.isfinite(row["rho_v_B"]):
            sp = Spinodal(
                B=row["B"],
                B_err=row["B_err"],
                rho_v=row["rho_v"],
                rho_v_err=float("nan"),
                rho_v_B=row["rho_v_B"],
                rho_v_B_err=row["rho_v_B_err"],
                n_boot=0,
                range=float("nan"),
            )
        mc = row["mu_controlled"]
        out.append(
            PointVerdict(
                **{c: row[c] for c in VERDICT_UNITS if c not in _SPINODAL_COLUMNS and c not in ("mu_controlled",)},
                mu_controlled=mc if np.isfinite(mc) else None,
                paper=txt.get("paper", ""),
                controlled=txt.get("controlled", ""),
                spinodal=sp,
            )
        )
    for p in out:
        p.paper_defined = bool(p.paper_defined)
        if p.mu_controlled is None:
            p.mu_controlled_err = None
    return out, str(a.get("summary", ""))
