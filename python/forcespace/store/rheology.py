"""``/rheology/``: the study-level results (docs/results-file.md, "/rheology/"; docs/rheology.md).

* ``flow`` — table, one row per simulated point (:data:`forcespace.rheology.FLOW_UNITS`);
* ``eq1/`` and ``eq1_free/`` — attributes of the Eq. 1 fits on the frictional branch, μ_c the
  lowest observed μ and μ_c fitted (``K``, ``K_err`` [η0], ``mu_c``, ``mu_c_err``, ``n_used``,
  ``chi2_red``, ``dof``, ``errors_scaled``, ``mu_c_mode``, ``branch``, ``drawn``,
  ``why_not_drawn``: forcespace.rheology.fitquality);
* ``wyart_cates/`` — attributes of the Wyart–Cates fit (``phi_0``, ``phi_mu``, ``sigma_star``
  [σ0], ``A`` [η0], ``alpha``, ``stretch``, ``errors``, ``chi2_red``, ``n_used``,
  ``errors_scaled``, ``branch``; written only when drawn) and dataset
  ``covariance`` (4×4, order φ_0, φ_μ, σ*, A);
* ``phase_diagram/<simulation|theory|wyart-cates>/`` — ``phi`` [1], ``sigma_dst_onset``,
  ``sigma_dst_end``, ``sigma_sj``, ``sigma_sj_bracket`` [σ0], ``max_slope`` [1]; attributes
  ``phi_dst``, ``phi_j_mu``, ``phi_j_0``, ``source``, ``meta``;
* ``theory/`` — ``phi_grid``, ``sigma_grid``, ``mu_grid`` (μ_theory per point) and on a fine
  stress grid ``phi``, ``sigma`` [σ0], ``mu`` [1], ``eta`` [η0]; attributes ``mu_c``, ``K``;
* attribute ``status`` (JSON): which parts ran and why the others did not; skipped points.
"""

from __future__ import annotations

import dataclasses
import json

import h5py

from .. import io
from ..rheology import FLOW_UNITS, PhaseDiagram, StudyRheology, TheoryFlow, ViscosityFromMuFit, WyartCates

__all__ = ["write_rheology", "read_rheology"]

_DIAGRAM_UNITS = {
    "phi": "1",
    "max_slope": "1",
    "sigma_dst_onset": "sigma0",
    "sigma_dst_end": "sigma0",
    "sigma_sj": "sigma0",
    "sigma_sj_bracket": "sigma0",
}


def _write_diagram(g: h5py.Group, d: PhaseDiagram) -> None:
    sub = g.require_group(d.source)
    for k in ("phi", "max_slope"):
        io.write_array(sub, k, getattr(d, k), "1")
    for k in ("sigma_dst_onset", "sigma_dst_end", "sigma_sj", "sigma_sj_bracket"):
        io.write_array(sub, k, getattr(d, k), "sigma0")
    io.write_attrs(
        sub, {"phi_dst": d.phi_dst, "phi_j_mu": d.phi_j_mu, "phi_j_0": d.phi_j_0, "source": d.source, "meta": d.meta}
    )


def write_rheology(f: h5py.File, result: StudyRheology) -> h5py.Group:
    """Replace ``/rheology`` of the open study file ``f`` with ``result`` (a
    :class:`~forcespace.rheology.StudyRheology`); parts that are None are not written."""
    if "rheology" in f:
        del f["rheology"]
    g = f.create_group("rheology")
    flow = result.flow
    if flow["phi"].size:
        io.write_table(g, "flow", flow, FLOW_UNITS)
    for name, fit in (("eq1", result.eq1), ("eq1_free", result.eq1_free)):
        if fit is not None:
            io.write_attrs(
                g.create_group(name),
                {
                    "K": fit.K,
                    "K_err": fit.K_err,
                    "mu_c": fit.mu_c,
                    "mu_c_err": fit.mu_c_err,
                    "n_used": fit.n_used,
                    "chi2_red": fit.chi2_red,
                    "mu_c_mode": fit.mu_c_mode,
                    "dof": fit.dof,
                    "errors_scaled": fit.errors_scaled,
                    "weighted": fit.weighted,
                    "errors_in_mu": fit.errors_in_mu,
                    "branch": fit.branch,
                    "drawn": fit.drawn,
                    "why_not_drawn": fit.why_not_drawn(),
                    "units": json.dumps({"K": "eta0", "mu_c": "1"}),
                },
            )
    wc = result.wyart_cates
    if wc is not None:
        w = g.create_group("wyart_cates")
        m = wc.model
        io.write_attrs(
            w,
            {
                "phi_0": m.phi_0,
                "phi_mu": m.phi_mu,
                "sigma_star": m.sigma_star,
                "A": m.A,
                "alpha": m.alpha,
                "stretch": m.stretch,
                "errors": wc.errors,
                "chi2_red": wc.chi2_red,
                "n_used": wc.n_used,
                "errors_scaled": wc.errors_scaled,
                "branch": wc.branch,
                "units": json.dumps({"sigma_star": "sigma0", "A": "eta0"}),
            },
        )
        io.write_array(w, "covariance", wc.covariance, "1", order="phi_0, phi_mu, sigma_star, A")
    pd = g.create_group("phase_diagram")
    for d in result.diagrams:
        _write_diagram(pd, d)
    tf = result.theory
    if tf is not None:
        t = g.create_group("theory")
        io.write_array(t, "phi", tf.phi, "1")
        io.write_array(t, "sigma", tf.sigma, "sigma0")
        io.write_array(t, "mu", tf.mu, "1")
        io.write_array(t, "eta", tf.eta, "eta0")
        grid = result.theory_grid
        io.write_array(t, "phi_grid", grid[0], "1")
        io.write_array(t, "sigma_grid", grid[1], "sigma0")
        io.write_array(t, "mu_grid", grid[2], "1")
        io.write_attrs(t, {"mu_c": tf.mu_c, "K": tf.K})
    io.write_attrs(g, {"status": result.status})
    return g


def _fields(cls, values: dict) -> dict:
    """The entries of ``values`` that are fields of the dataclass ``cls``."""
    names = {f.name for f in dataclasses.fields(cls)}
    return {k: v for k, v in values.items() if k in names}


def read_rheology(f: h5py.File) -> dict:
    """The ``/rheology`` group of the open study file ``f`` as analysis objects.

    Keys: ``flow`` (dict of columns, or None), ``eq1`` and ``eq1_free``
    (:class:`~forcespace.rheology.ViscosityFromMuFit` or None), ``wyart_cates`` (:class:`~forcespace.rheology.WyartCates` or None) and
    ``wyart_cates_errors``, ``diagrams`` (source → PhaseDiagram), ``theory``
    (:class:`~forcespace.rheology.TheoryFlow` or None), ``status``.
    """
    out = {
        "flow": None,
        "eq1": None,
        "eq1_free": None,
        "wyart_cates": None,
        "wyart_cates_errors": None,
        "diagrams": {},
        "theory": None,
        "status": {},
    }
    if "rheology" not in f:
        return out
    g = f["rheology"]
    out["status"] = io.read_attrs(g).get("status", {})
    if "flow" in g:
        out["flow"] = io.read_table(g, "flow")
    for name in ("eq1", "eq1_free"):
        if name in g:
            a = io.read_attrs(g[name])
            a["n_used"] = int(a["n_used"])
            a["dof"] = int(a.get("dof", max(a["n_used"] - 1, 0)))
            a["errors_scaled"] = bool(a.get("errors_scaled", False))
            a["weighted"] = bool(a.get("weighted", True))
            a["errors_in_mu"] = bool(a.get("errors_in_mu", False))
            out[name] = ViscosityFromMuFit(**_fields(ViscosityFromMuFit, a))
    if "wyart_cates" in g:
        a = io.read_attrs(g["wyart_cates"])
        out["wyart_cates"] = WyartCates(**_fields(WyartCates, a))
        out["wyart_cates_errors"] = a["errors"]
    if "phase_diagram" in g:
        for name, sub in g["phase_diagram"].items():
            a = io.read_attrs(sub)
            arr = {k: io.read_array(sub, k)[0] for k in sub}
            out["diagrams"][name] = PhaseDiagram(
                **_fields(
                    PhaseDiagram,
                    {
                        **arr,
                        "source": a.get("source", name),
                        "phi_dst": a["phi_dst"],
                        "phi_j_mu": a["phi_j_mu"],
                        "phi_j_0": a["phi_j_0"],
                        "meta": a.get("meta", {}),
                    },
                )
            )
    if "theory" in g and "theory" in out["diagrams"]:
        t = g["theory"]
        a = io.read_attrs(t)
        arr = {k: io.read_array(t, k)[0] for k in t}
        out["theory"] = TheoryFlow(
            **_fields(TheoryFlow, {**arr, "mu_c": a["mu_c"], "K": a["K"], "diagram": out["diagrams"]["theory"]})
        )
    return out
