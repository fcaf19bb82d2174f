"""The per-point stages of the pipeline: each reads its inputs from the store, calls an engine and
writes through the store (docs/pipeline.md).

``simulation`` (:func:`forcespace.simulate`, or a copy of an input file's records) → ``tiling``
(:func:`forcespace.tiling.tile` of every steady-state snapshot) → ``g2`` (Cartesian and radial
g2, lobe angles) → ``fit`` (Eq. 18) → ``potential`` (V2 = −ln g2 + hard core + Fermi cut-off,
and its spinodal diagnosis ρ_v·B) → ``montecarlo`` (NPT vertex gas) → ``theory`` (the paper's
route, uncontrolled, with its diagnostics and verdict; optionally the controlled route's fit —
its μ is study-level: :func:`forcespace.pipeline.study.run_verdict_stage`; the science is
:class:`forcespace.theory.PointTheory`, the stage its adapter).

A :class:`Stage` is plain data (picklable: module-level functions only), so a stage list can be
sent to process-pool or Dask workers; tests pass stand-in stages of their own.

Length: about 490 lines, one adapter per stage (read the store → call the engine → write the
store) and the list that wires them; the Monte Carlo box (:func:`box_sigma`) is chosen here,
where the stages that need it read it.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from .. import io, store
from ..cell import smallest_width
from ..config import Config
from ..errors import NumericalError

__all__ = [
    "PipelineError",
    "NotApplicable",
    "Stage",
    "POINT_STAGES",
    "MC_BOXES",
    "box_sigma",
    "default_stages",
    "stage_availability",
]

#: Per-point stages in order (their groups are those of :data:`forcespace.io.POINT_STAGES`).
POINT_STAGES = ("simulation", "tiling", "g2", "fit", "potential", "montecarlo", "theory")


class PipelineError(NumericalError):
    """The sweep or a stage cannot go on (unreachable scheduler, unreadable input, nothing to
    tile, …); the message says why. A :class:`~forcespace.errors.NumericalError` (so a
    ``RuntimeError``)."""


class NotApplicable(PipelineError):
    """The stage has nothing to do at this point (e.g. the run shear jammed before its first
    snapshot: no flowing network to tile). Recorded ``not_applicable``, not ``failed``: an
    outcome of the physics, not a fault; the stages that need it are ``blocked``."""


@dataclass(frozen=True)
class Stage:
    """One per-point stage.

    ``run(cfg, point, ctx)`` computes the stage for the open point group ``point`` (an h5py
    group of the point's own file) and writes its records under ``point[name]``; it returns a
    small dict of key results (kept in the status). ``ctx`` has ``phi``, ``sigma``, ``seed``
    (this point's seed) and ``input_file``. ``available()`` returns None when the engine can be
    used, else the reason. ``tables`` are the configuration tables it reads; ``requires`` the
    stages whose records it reads. Module-level functions only (they are pickled to the
    workers). ``writes_file``: ``run(cfg, path, ctx)`` gets the point file's path and commits its
    own records (the simulator, which checkpoints into the file).
    """

    name: str
    run: Callable
    available: Callable
    tables: tuple = ()
    requires: tuple = ()
    writes_file: bool = False


# ----------------------------------------------------------------------------- availability
def _importable(module: str):
    """None if ``forcespace.<module>`` imports, else the reason (a broken installation)."""
    try:
        importlib.import_module(f"forcespace.{module}")
    except ImportError as e:
        return f"forcespace.{module} cannot be imported: {e}"
    return None


def _avail_simulation():
    return _importable("simulate")


def _avail_analysis():
    return _importable("tiling") or _importable("correlation") or _importable("fitting")


def _avail_vertexgas():
    return _importable("vertexgas") or _importable("freeenergy")


def _avail_always():
    return None


# ----------------------------------------------------------------------------- simulation
def run_simulation(cfg: Config, path, ctx: dict) -> dict:
    """Simulation stage (writes the point file itself: the simulator checkpoints into it, so a
    killed run resumes mid-way)."""
    if ctx.get("input_file"):
        return import_simulation(path, ctx)
    from ..flowcurve import run_point  # the same point code as forcespace flowcurve

    sim = cfg.simulation
    tr, st = sim.transient, sim.strain
    snaps = [tr + (st - tr) * (k + 1) / sim.snapshots for k in range(sim.snapshots)]
    res = run_point(
        ctx["phi"],
        ctx["sigma"],
        path=path,
        n=sim.n_particles,
        strain=st,
        seed=ctx["seed"] % 2**31,
        snapshot_strains=snaps,
        transient=tr,
        **sim.extra,
    )
    with io.open_results(path, "r") as f:
        g = io.stage_group(io.point_group(f, ctx["phi"], ctx["sigma"]), "simulation")
        n_snap = len(store.list_snapshots(g["snapshots"])) if "snapshots" in g else 0
    return {
        "outcome": res.get("outcome"),
        "viscosity": res.get("viscosity"),
        "mu": res.get("mu"),
        "snapshots": n_snap,
        "steps_per_second": res.get("steps_per_second"),
    }


def import_simulation(path, ctx: dict) -> dict:
    """Copy the input file's ``simulation/`` group of this point (an import: the pipeline starts
    at the tiling stage). A point file holding other simulation data (another run, written
    outside the pipeline) is refused, not replaced (:mod:`forcespace.store.lineage`)."""
    src_path = ctx["input_file"]
    name = io.point_name(ctx["phi"], ctx["sigma"])
    with io.open_results(src_path, "r") as src, io.open_results(path, "a") as f:
        if "points" not in src or name not in src["points"] or "simulation" not in src["points"][name]:
            raise PipelineError(f"{src_path}: no points/{name}/simulation to import")
        n = store.copy_simulation(
            src["points"][name],
            io.point_group(f, ctx["phi"], ctx["sigma"]),
            how=f"the pipeline replaces only data it wrote: move {path} away to import {src_path}'s",
        )
    return {"snapshots": n, "source": str(src_path), "_status": "imported"}


# ----------------------------------------------------------------------------- tiling
def _steady_snapshots(cfg: Config, point) -> list:
    sim = point["simulation"]
    if "snapshots" not in sim or not len(sim["snapshots"]):
        if store.read_outcome(point):
            raise NotApplicable("shear jammed before the first snapshot: no flowing network to tile")
        raise PipelineError("no simulation/snapshots to tile")
    tr = cfg.simulation.transient
    out = store.steady_snapshots(point, tr)
    if not out:
        raise PipelineError(f"no snapshot at strain ≥ simulation.transient = {tr}")
    k = cfg.tiling.snapshots
    if k and len(out) > k:  # at most k, evenly spaced in the list (first and last kept)
        idx = np.unique(np.round(np.linspace(0, len(out) - 1, k)).astype(int))
        out = [out[i] for i in idx]
    return out


_TILING_SUMMARY = (
    ("P", lambda t: t.p),
    ("N1", lambda t: t.n1),
    ("rho_v", lambda t: t.rho_v),
    ("mu", lambda t: t.mu),
    ("sigma", lambda t: t.sigma),
    ("area", lambda t: t.area),
    ("n_vertices", lambda t: t.n_vertices),
)


def run_tiling(cfg: Config, point, ctx: dict) -> dict:
    """Tile every steady-state snapshot (at most ``[tiling] snapshots`` of them, evenly spaced;
    0: all) with heights in ``[tiling] force_unit``; the summary: means ± standard errors over
    the tilings, and the unit (``unit_name``, ``force_unit`` [F0] per height unit, mean ± error
    over the tilings, and ``unit_length`` ℓ = L_2000/15 [a],
    :func:`forcespace.tiling.supplement_length`: the unit is σ_xy·ℓ for "supplement")."""
    from ..averages import mean_error
    from ..tiling import supplement_length, tile

    kinds = None if cfg.tiling.kinds is None else list(cfg.tiling.kinds)
    unit = getattr(cfg.tiling, "force_unit", "mean")
    grp = io.stage_group(point, "tiling", create=True)
    store.clear_tilings(grp)
    tilings, failures = [], {}
    for name, snap in _steady_snapshots(cfg, point):
        try:
            if cfg.tiling.edges == "all":
                t = tile(snap, kinds=kinds, remove_rattlers=cfg.tiling.remove_rattlers, force_unit=unit)
            else:
                t = tile(snap, edges=cfg.tiling.edges, remove_rattlers=cfg.tiling.remove_rattlers, force_unit=unit)
        except ValueError as e:
            failures[name] = str(e)
            continue
        store.write_tiling(grp, t, name, snapshot_ref=f"simulation/snapshots/{name}", kinds=kinds)
        tilings.append(t)
    if not tilings:
        raise PipelineError(f"no snapshot could be tiled: {failures}")
    summ = {"n_tilings": len(tilings), "failures": failures}
    for key, fn in _TILING_SUMMARY:
        summ[key], summ[key + "_err"] = mean_error([fn(t) for t in tilings])
    summ["unit_name"] = tilings[0].unit_name
    summ["force_unit"], summ["force_unit_err"] = mean_error([t.force_unit for t in tilings])
    summ["unit_length"] = supplement_length(tilings[0].n_total, abs(float(np.linalg.det(tilings[0].cell_matrix))))
    store.write_tiling_summary(grp, summ)
    return {k: v for k, v in summ.items() if not isinstance(v, dict)}


# ----------------------------------------------------------------------------- g2 and fit
def run_g2(cfg: Config, point, ctx: dict) -> dict:
    """Cartesian g2 on |h| ≤ h_max (clipped so that √2·h_max ≤ half the smallest width of every
    tiling's box), radial g2 on |h| ≤ radial_h_max, lobe angles."""
    from ..correlation import g2, lobe_angles, radial_g2

    gc = cfg.g2
    tilings = store.read_tilings(io.stage_group(point, "tiling"))
    grp = io.stage_group(point, "g2", create=True)
    reach = min(smallest_width(t.gamma) for t in tilings) / (2 * np.sqrt(2))
    h_max = float(min(gc.h_max, 0.999 * reach))
    cart = g2(tilings, grid="cartesian", h_max=h_max, bins=gc.bins)
    store.write_g2(grp, cart, "cartesian")
    rad = radial_g2(tilings, h_max=min(h_max, gc.radial_h_max), bins=gc.radial_bins)
    store.write_g2(grp, rad, "radial")
    out = {"n_snapshots": cart.n_snapshots, "h_max": h_max, "h_max_requested": gc.h_max}
    try:
        la = lobe_angles(tilings)
        out.update(theta1=la.theta1, theta1_err=la.err1, theta2=la.theta2, theta2_err=la.err2)
    except ValueError as e:
        out["lobe_angles"] = f"not determined: {e}"
    store.write_g2_summary(grp, out)
    return out


_FIT_KEYS = ("C", "C_err", "a", "a_err", "b", "b_err", "H", "H_err", "xi", "xi_err", "I", "I_err")


def run_fit(cfg: Config, point, ctx: dict) -> dict:
    """Eq. 18 fit of the radial g2 on |h| < fit_h_max: the ring average of Eq. 18 over each bin
    wholly below it (:func:`forcespace.fitting.fit_g2`, ``model="ring"``: no bin bias; issue
    31), recorded as ``fit_model``. H [1], ξ and I in the tilings' height unit (⟨|f|⟩)."""
    from ..fitting import fit_g2

    rad = store.read_g2(io.stage_group(point, "g2")["radial"])
    fit = fit_g2(rad, h_max=cfg.g2.fit_h_max, model="ring")
    grp = io.stage_group(point, "fit", create=True)
    store.write_fit(grp, fit, "eq18")
    s = fit.summary()
    keep = {k: s[k] for k in _FIT_KEYS}
    keep["fit_model"] = "ring"
    store.write_fit_summary(grp, keep)
    return keep


# ----------------------------------------------------------------------------- potential
def run_potential(cfg: Config, point, ctx: dict) -> dict:
    """V2 = −ln g2 of the Cartesian g2, with the hard core (Eq. 22) and the cut-off (Eq. 23);
    and its spinodal diagnosis (:func:`forcespace.spinodal.diagnose`, ``potential/spinodal``):
    ``B = ∫(e^{−V} − 1) d²h`` [<|f|>²] over the range (its disc's fraction of the tilings' mean
    cell, ``disc_fraction``, flagged above 25 %) and ρ_v·B at the tilings' mean ρ_v, its
    error from ``[potential] n_boot`` bootstrap resamples of the g2 over snapshots and the
    standard error of ρ_v."""
    from ..potential import PairPotential
    from ..spinodal import diagnose

    pc = cfg.potential
    cart = store.read_g2(io.stage_group(point, "g2")["cartesian"])
    if pc.pairs == "non-bonded":  # the g2 stage's grid, the bonded face pairs left out
        from ..correlation import g2

        tilings = store.read_tilings(io.stage_group(point, "tiling"))
        h_max = float(cart.edges[0][-1])
        cart = g2(tilings, grid="cartesian", h_max=h_max, bins=len(cart.edges[0]) - 1, pairs="non-bonded")
    pot = PairPotential.from_g2(
        cart,
        h_hc=pc.h_hc,
        h_co=pc.h_co,
        steepness=pc.fermi_steepness,
        range=pc.range if pc.range > 0 else None,
    )
    grp = io.stage_group(point, "potential", create=True)
    tsum = store.read_tiling_summary(io.stage_group(point, "tiling"))
    hu = "sigma_xy*L2000/15" if tsum.get("unit_name") == "supplement" else "<|f|>"  # as store.tiling
    store.write_potential(grp, pot, height_units=hu)
    if pc.pairs == "non-bonded":
        store.write_g2(grp, cart, "g2_nonbonded")
    sp = diagnose(
        pot,
        float(tsum["rho_v"]),
        float(tsum.get("rho_v_err", 0.0) or 0.0),
        g2=cart if pc.n_boot >= 2 else None,
        n_boot=max(pc.n_boot, 2),
        seed=ctx["seed"] % 2**32,
        cell_area=float(tsum["area"]) if float(tsum.get("area", 0.0) or 0.0) > 0 else None,
    )
    store.write_spinodal(grp, sp)
    return {
        "range": pot.description.get("range"),
        "g2_pairs": pc.pairs,
        "B": sp.B,
        "B_err": sp.B_err,
        "rho_v_B": sp.rho_v_B,
        "rho_v_B_err": sp.rho_v_B_err,
        "disc_fraction": sp.disc_fraction,
        "spinodal": sp.reason(),
    }


def _load_potential(cfg: Config, point):
    return store.read_potential(io.stage_group(point, "potential"), steepness=cfg.potential.fermi_steepness)


# ----------------------------------------------------------------------------- Monte Carlo
#: The values of ``[montecarlo] box`` (:func:`box_sigma`).
MC_BOXES = ("config", "data", "supplement")


def box_sigma(cfg: Config, point) -> tuple[float, str]:
    """σ = Γyy = −Γxx of the Monte Carlo box Γ(μ) at this point, in the tilings' height unit
    (⟨|f|⟩ in the pipeline), from ``[montecarlo] box`` — the one place the box is chosen; the
    Monte Carlo stage records it (``montecarlo`` attrs ``sigma_box``, ``box``) and the theory
    stage reads it from there.

    Parameters
    ----------
    cfg : forcespace.config.Config
        Its ``[montecarlo]`` table: ``box`` = ``"config"`` (σ = ``sigma_box``, read in the
        heights' unit: the behaviour before issue 31, the default), ``"data"`` (the point's own
        σ_F = (Γyy − Γxx)/2, mean over its tilings; with μ_obs its own Γ) or ``"supplement"``
        (the supplement's literal σ = 15 at N = 2000, 15·√(N/2000) at other N, in the
        supplement's unit (:data:`forcespace.tiling.FORCE_UNITS`): by that unit's definition the
        tilings' own Γyy, mean over them, expressed in their height unit).
    point : h5py.Group
        The point group (its ``tiling/`` summary and records).

    Returns
    -------
    (sigma, how) : (float, str)
        σ in height units, and one line saying where it came from.
    """
    mc = cfg.montecarlo
    box = getattr(mc, "box", "config")
    if box == "config":
        return float(mc.sigma_box), f"config: sigma_box = {mc.sigma_box:g} (heights' unit)"
    grp = io.stage_group(point, "tiling")
    if box == "data":
        sig = float(store.read_tiling_summary(grp)["sigma"])
        how = f"data: the point's σ_F = {sig:.4g} (mean over its tilings)"
    elif box == "supplement":
        from ..tiling import supplement_gamma_yy

        tilings = store.read_tilings(grp)
        sig = float(np.mean([t.gamma_yy for t in tilings]))
        n = tilings[0].n_total
        how = (
            f"supplement: σ = {supplement_gamma_yy(n):.4g} in the supplement's unit (15·√(N/2000), N = {n}) "
            f"= the tilings' mean Γyy = {sig:.4g} in theirs"
        )
    else:
        raise PipelineError(f"montecarlo.box = {box!r}: must be one of {list(MC_BOXES)}")
    if not (np.isfinite(sig) and sig > 0):
        raise PipelineError(f"montecarlo.box = {box!r} gives σ = {sig}: the tilings carry no positive shear stress")
    return sig, how


def run_montecarlo(cfg: Config, point, ctx: dict) -> dict:
    """NPT vertex-gas run (box moves in μ) with the point's potential; f_p* = 1/A(μ_obs) in the
    Monte Carlo box (μ_obs: the tilings' mean μ, clipped into [mu_min, mu_max]; σ from
    ``[montecarlo] box``, :func:`box_sigma`, recorded as ``sigma_box``, ``box``, ``box_how``;
    with ``[montecarlo] images`` the periodic-image sum, recorded as ``images``).
    Records the stability check of docs/vertex-gas.md: the dilute-gas ⟨U⟩ against the run's."""
    from ..averages import block_mean
    from ..forcebox import box_area
    from ..freeenergy import second_virial
    from ..vertexgas import VertexGas

    mc = cfg.montecarlo
    tsum = store.read_tiling_summary(io.stage_group(point, "tiling"))
    mu_obs = float(np.clip(tsum.get("mu", 0.3), mc.mu_min, mc.mu_max))
    pot = _load_potential(cfg, point)
    sigma, how = box_sigma(cfg, point)
    vg = VertexGas(
        pot,
        mu_obs,
        mc.n_vertices,
        sigma_box=sigma,
        a_obs=float(box_area(mu_obs, sigma)),
        seed=ctx["seed"] % 2**63,
        threads=mc.threads,
        images=bool(getattr(mc, "images", False)),
    )
    n = mc.sweeps
    vg.run(max(n // 2, 10), sample_every=10, tune=True, progress=False)
    tr = vg.run(n, sample_every=10, progress=False)
    m, e = block_mean(tr.mu)
    out = {
        "mean_mu": m,
        "mean_mu_err": e,
        "mu_obs": mu_obs,
        "translate_acceptance": tr.translate_acceptance,
        "box_acceptance": tr.box_acceptance,
        "n_vertices": mc.n_vertices,
        "sigma_box": sigma,
        "box": getattr(mc, "box", "config"),
        "box_how": how,
        "images": vg.images,
        "pressure": vg.pressure,
        "sweeps": n,
    }
    u_vir = float(second_virial(pot, [mu_obs], mc.n_vertices, sigma_box=sigma)["U"][0])
    half = np.asarray(tr.energy)[len(tr.energy) // 2 :]
    u_run = float(np.mean(half)) if half.size else float("nan")
    out.update(
        {
            "energy_second_virial": u_vir,
            "energy_mean_second_half": u_run,
            "collapsing": bool(u_vir < 0 and u_run < 3.0 * u_vir),
        }
    )
    store.write_npt(io.stage_group(point, "montecarlo", create=True), tr, out)
    return out


# ----------------------------------------------------------------------------- theory
def run_theory(cfg: Config, point, ctx: dict) -> dict:
    """The theory at this point, in ``<point>/theory`` (docs/theory-validation.md): the paper's
    route labelled uncontrolled with its diagnostics and verdict, the spinodal diagnosis it
    quotes and, when ``[theory] controlled``, the controlled route's per-point fit in
    ``theory/controlled`` — :class:`forcespace.theory.PointTheory` (its docstring lists what
    each is); ``mu_theory`` is NaN here: the controlled μ is study-level
    (:func:`forcespace.pipeline.study.run_verdict_stage`). The Monte Carlo box is the NPT run's
    (:func:`box_sigma`, recorded by the Monte Carlo stage)."""
    from ..theory import PointTheory

    inp = store.read_theory_inputs(
        point,
        steepness=cfg.potential.fermi_steepness,
        default_sigma_box=cfg.montecarlo.sigma_box,
        with_xi=cfg.theory.controlled,  # ξ only for the controlled route's criterion (ii)
    )
    th = PointTheory.from_config(cfg, ctx["seed"]).compute(
        inp.potential, inp.tilings, inp.npt, inp.sigma_box, spinodal=inp.spinodal, xi=inp.xi, why=inp.why
    )
    grp = io.stage_group(point, "theory", create=True)
    if "controlled" in grp:  # a fit of an earlier run (another configuration) never survives a rerun
        del grp["controlled"]
    if th.controlled_fit is not None:
        store.write_controlled(grp, th.controlled_fit)
    store.write_theory(grp, th.result)
    return th.summary


# ----------------------------------------------------------------------------- the list
def default_stages(*, imported: bool = False) -> list[Stage]:
    """The real stages, wired to the engines (``imported``: the simulation stage copies the
    input file's records instead of simulating)."""
    return [
        Stage(
            "simulation",
            run_simulation,
            _avail_always if imported else _avail_simulation,
            ("simulation", "input"),
            writes_file=True,
        ),
        Stage("tiling", run_tiling, _avail_analysis, ("tiling",), ("simulation",)),
        Stage("g2", run_g2, _avail_analysis, ("g2",), ("tiling",)),
        Stage("fit", run_fit, _avail_analysis, ("g2",), ("g2",)),
        Stage("potential", run_potential, _avail_vertexgas, ("potential",), ("g2", "tiling")),
        Stage("montecarlo", run_montecarlo, _avail_vertexgas, ("montecarlo",), ("potential", "tiling")),
        Stage(
            "theory",
            run_theory,
            _avail_always,
            ("montecarlo", "potential", "theory"),
            ("montecarlo", "potential"),
        ),
    ]


def stage_availability(stages: list[Stage] | None = None) -> dict[str, str | None]:
    """Stage name → None (engine usable) or the reason it is unavailable, for each of
    ``stages`` (:class:`Stage` objects, in their order; None or empty: :func:`default_stages`),
    from its ``available()``."""
    return {s.name: s.available() for s in (stages or default_stages())}
