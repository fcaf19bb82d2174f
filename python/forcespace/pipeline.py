"""The whole chain over a (φ, σ) grid: one point = one task, local process pool or Dask.

Per point, in order (spec/architecture.md): ``simulation`` → ``tiling`` → ``g2`` → ``fit`` →
``potential`` → ``montecarlo`` → ``theory``; then, once for the study, ``rheology`` (Eq. 1 fit,
Wyart–Cates fit, flow curves, the DST phase diagram) and the figures.

Files (``OUT`` is ``--out``)::

    OUT/points/phi=<φ>_sigma=<σ>.h5   one results file per point: the durable store of a task
    OUT/results.h5                    the study file: every point merged in, plus /rheology
    OUT/config.toml                   the configuration that ran
    OUT/figures/*.png                 the paper's figures (``forcespace plot``)

Idempotence: each stage of a point is committed atomically to the point's file
(:func:`forcespace.io.open_results`, mode ``"a"``) together with its status, recorded in the
point group's JSON attribute ``pipeline_status``: ``{stage: {"status", "hash", "seconds",
"reason", "run", "finished_utc"}}``. ``status`` is ``done``, ``imported``, ``unavailable`` (the
engine is not installed: nothing is invented), ``blocked`` (an upstream stage did not finish) or
``failed`` (the exception message). ``hash`` covers the configuration tables the stage and its
upstream stages read: a rerun skips every stage that is ``done`` with the same hash and redoes
the others, so an interrupted sweep loses at most the stage that was running. A finished point
file is merged into the study file atomically (its group replaced as a whole).

Starting from imported data: ``[input] file = "lfdem.h5"`` (from ``forcespace import-lfdem``, or
any file with ``points/*/simulation/snapshots``) copies each point's ``simulation/`` group and
starts at the tiling stage.

Execution: a local :class:`concurrent.futures.ProcessPoolExecutor` (``spawn`` context,
``[execution] workers``) by default, or a Dask distributed cluster given a scheduler address
(``--scheduler tcp://host:8786``; dask-jobqueue clusters expose one). Workers must see ``OUT``
(a shared file system) and have forcespace installed. Progress: one tqdm bar per stage and one
overall; Ctrl-C cancels pending points, keeps every committed stage and merges finished points.
"""

from __future__ import annotations

import datetime as _dt
import json
import math
import multiprocessing
import os
import time
import traceback
import uuid
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

import numpy as np

from . import io as fio
from .config import Config, ConfigError, load_config

__all__ = [
    "PipelineError",
    "Stage",
    "POINT_STAGES",
    "default_stages",
    "stage_availability",
    "run_point",
    "merge_point",
    "run_pipeline",
    "estimate_cost",
    "read_status",
    "SweepReport",
]

#: Per-point stages in order (their groups are those of :data:`forcespace.io.POINT_STAGES`).
POINT_STAGES = ("simulation", "tiling", "g2", "fit", "potential", "montecarlo", "theory")
STATUS_ATTR = "pipeline_status"
FINISHED = ("done", "imported")


class PipelineError(RuntimeError):
    """The sweep cannot run (unreachable scheduler, unreadable input, …); the message says why."""


@dataclass(frozen=True)
class Stage:
    """One per-point stage.

    ``run(cfg, point, ctx)`` computes the stage for the open point group ``point`` (an h5py
    group of the point's own file) and writes its records under ``point[name]``; it returns a
    small dict of key results (kept in the status). ``ctx`` has ``phi``, ``sigma``, ``seed``
    (this point's seed) and ``input_file``. ``available()`` returns None when the engine is
    installed, else the reason. ``tables`` are the configuration tables it reads;
    ``requires`` the stages whose records it reads. Module-level functions only (they are
    pickled to the workers). ``writes_file``: ``run(cfg, path, ctx)`` gets the point file's
    path and commits its own records (the simulator, which checkpoints into the file).
    """

    name: str
    run: Callable
    available: Callable
    tables: tuple = ()
    requires: tuple = ()
    writes_file: bool = False


# ----------------------------------------------------------------------------- engines
def _missing(module: str, attrs: tuple, branch: str):
    """None if ``forcespace.<module>`` has every attribute, else the reason (which branch)."""
    import importlib

    try:
        m = importlib.import_module(f"forcespace.{module}")
    except ImportError as e:
        return f"engine forcespace.{module} is not installed ({e.msg}; it comes from branch {branch})"
    lack = [a for a in attrs if not hasattr(m, a)]
    if lack:
        return f"forcespace.{module} lacks {', '.join(lack)} (branch {branch} not merged yet)"
    return None


def _avail_simulation():
    return _missing("simulate", ("simulate",), "sim")


def _avail_tiling():
    return _missing("tiling", ("tile", "write_tiling", "read_tiling"), "tile")


def _avail_g2():
    return _missing("correlation", ("g2", "radial_g2", "lobe_angles", "write_g2"), "tile")


def _avail_fit():
    return _missing("fitting", ("fit_g2", "write_fit"), "tile")


def _avail_potential():
    return _missing("potential", ("PairPotential", "write_potential"), "vg")


def _avail_montecarlo():
    return _missing("vertexgas", ("VertexGas", "box_area"), "vg")


def _avail_always():
    return None


# Each adapter below calls an engine's public API and its results-file writer; the records
# are the engine's (docs/results-file.md). Summary attributes the pipeline adds to a stage group
# for the figures are listed in docs/pipeline.md.
def _run_simulation(cfg: Config, path, ctx: dict) -> dict:
    """Simulation stage (writes the point file itself: the simulator checkpoints into it, so a
    killed run resumes mid-way)."""
    if ctx.get("input_file"):
        return _import_simulation(path, ctx)
    from .simulate import simulate

    sim = cfg["simulation"]
    n_snap = sim["snapshots"]
    tr, st = float(sim["transient"]), float(sim["strain"])
    snaps = [tr + (st - tr) * (k + 1) / n_snap for k in range(n_snap)]
    resume = False
    with fio.open_results(path, "r") as f:
        g = fio.point_group(f, ctx["phi"], ctx["sigma"])
        resume = "simulation" in g and "checkpoint" in g["simulation"]
    res = simulate(ctx["phi"], ctx["sigma"], n=int(sim["n_particles"]), strain=st, seed=ctx["seed"] % 2**31,
                   snapshot_strains=snaps, results=str(path), resume=resume, transient=tr, progress=False,
                   **sim["extra"])
    if res.outcome == "interrupted":
        raise KeyboardInterrupt
    return {"outcome": res.outcome, "viscosity": res.summary.get("viscosity"), "mu": res.summary.get("mu"),
            "snapshots": len(res.snapshots), "steps_per_second": res.steps_per_second}


def _import_simulation(path, ctx: dict) -> dict:
    src_path = ctx["input_file"]
    name = fio.point_name(ctx["phi"], ctx["sigma"])
    with fio.open_results(src_path, "r") as src, fio.open_results(path, "a") as f:
        if "points" not in src or name not in src["points"] or "simulation" not in src["points"][name]:
            raise PipelineError(f"{src_path}: no points/{name}/simulation to import")
        point = fio.point_group(f, ctx["phi"], ctx["sigma"])
        if "simulation" in point:
            del point["simulation"]
        src.copy(src["points"][name]["simulation"], point, name="simulation")
        n = len(point["simulation"].get("snapshots", {}))
    return {"snapshots": n, "source": str(src_path), "_status": "imported"}


def _steady_snapshots(cfg, point):
    sim = point["simulation"]
    if "snapshots" not in sim or not len(sim["snapshots"]):
        outcome = fio.read_attrs(sim["summary"]).get("outcome") if "summary" in sim else None
        if outcome == "jammed":
            raise PipelineError("shear jammed before the first snapshot: no flowing network to tile")
        raise PipelineError("no simulation/snapshots to tile")
    tr = float(cfg["simulation"]["transient"])
    out = []
    for name in fio.list_snapshots(sim["snapshots"]):
        snap = fio.read_snapshot(sim["snapshots"][name])
        if not (snap.strain >= tr):
            continue
        out.append((name, snap))
    if not out:
        raise PipelineError(f"no snapshot at strain ≥ simulation.transient = {tr}")
    return out


def _mean_err(x):
    x = np.asarray(x, dtype=float)
    return float(np.mean(x)), (float(np.std(x, ddof=1) / np.sqrt(x.size)) if x.size > 1 else float("nan"))


def _run_tiling(cfg, point, ctx):
    from .tiling import tile, write_tiling

    tc = cfg["tiling"]
    kinds = None if tc["kinds"] == "all" else list(tc["kinds"])
    grp = fio.stage_group(point, "tiling", create=True)
    for k in list(grp):
        del grp[k]
    tilings, failures = [], {}
    for name, snap in _steady_snapshots(cfg, point):
        try:
            t = tile(snap, kinds=kinds, remove_rattlers=bool(tc["remove_rattlers"]))
        except ValueError as e:
            failures[name] = str(e)
            continue
        write_tiling(grp, t, name, snapshot_ref=f"simulation/snapshots/{name}", kinds=kinds)
        tilings.append(t)
    if not tilings:
        raise PipelineError(f"no snapshot could be tiled: {failures}")
    summ = {"n_tilings": len(tilings), "failures": failures}
    for key, fn in (("P", lambda t: t.p), ("N1", lambda t: t.n1), ("rho_v", lambda t: t.rho_v),
                    ("mu", lambda t: t.mu), ("sigma", lambda t: t.sigma), ("area", lambda t: t.area),
                    ("n_vertices", lambda t: t.n_vertices)):
        summ[key], summ[key + "_err"] = _mean_err([fn(t) for t in tilings])
    fio.write_attrs(grp, {"pipeline_summary": "means over the tilings ± standard errors", **summ})
    return {k: v for k, v in summ.items() if not isinstance(v, dict)}


def _read_tilings(point):
    from .tiling import read_tiling

    grp = fio.stage_group(point, "tiling")
    return [read_tiling(grp[n]) for n in sorted(grp) if isinstance(grp[n], type(grp))]


def _run_g2(cfg, point, ctx):
    from .correlation import g2, lobe_angles, radial_g2, write_g2

    gc = cfg["g2"]
    tilings = _read_tilings(point)
    grp = fio.stage_group(point, "g2", create=True)
    # the histogram must fit the box: √2·h_max ≤ half the smallest width of every tiling's box
    reach = min(_smallest_width(t.gamma) for t in tilings) / (2 * np.sqrt(2))
    h_max = float(min(gc["h_max"], 0.999 * reach))
    cart = g2(tilings, grid="cartesian", h_max=h_max, bins=int(gc["bins"]))
    write_g2(grp, cart, "cartesian")
    rad = radial_g2(tilings, h_max=min(h_max, float(gc["radial_h_max"])), bins=int(gc["radial_bins"]))
    write_g2(grp, rad, "radial")
    out = {"n_snapshots": cart.n_snapshots, "h_max": h_max, "h_max_requested": float(gc["h_max"])}
    try:
        la = lobe_angles(tilings)
        out.update(theta1=la.theta1, theta1_err=la.err1, theta2=la.theta2, theta2_err=la.err2)
    except ValueError as e:
        out["lobe_angles"] = f"not determined: {e}"
    fio.write_attrs(grp, out)
    return out


def _smallest_width(gamma) -> float:
    """Smallest width of the periodic parallelogram spanned by the columns of ``gamma``
    (Lagrange–Gauss reduced basis: area over the longer reduced vector)."""
    a, b = np.asarray(gamma, dtype=float)[:, 0].copy(), np.asarray(gamma, dtype=float)[:, 1].copy()
    for _ in range(100):
        if a @ a > b @ b:
            a, b = b, a
        m = np.round((a @ b) / (a @ a))
        if m == 0:
            break
        b = b - m * a
    area = abs(a[0] * b[1] - a[1] * b[0])
    return float(area / max(np.linalg.norm(a), np.linalg.norm(b)))


def _run_fit(cfg, point, ctx):
    from .correlation import read_g2
    from .fitting import fit_g2, write_fit

    rad = read_g2(fio.stage_group(point, "g2")["radial"])
    fit = fit_g2(rad, h_max=float(cfg["g2"]["fit_h_max"]))
    grp = fio.stage_group(point, "fit", create=True)
    write_fit(grp, fit, "eq18")
    s = fit.summary()
    keep = {k: s[k] for k in ("C", "C_err", "a", "a_err", "b", "b_err", "H", "H_err", "xi", "xi_err", "I", "I_err")}
    fio.write_attrs(grp, keep)
    return keep


def _run_potential(cfg, point, ctx):
    from .correlation import read_g2
    from .potential import PairPotential, write_potential

    pc = cfg["potential"]
    cart = read_g2(fio.stage_group(point, "g2")["cartesian"])
    pot = PairPotential.from_g2(cart.edges[0], cart.edges[1], cart.g2, cart.counts, h_hc=float(pc["h_hc"]), h_co=float(pc["h_co"]),
                                steepness=float(pc["fermi_steepness"]))
    grp = fio.stage_group(point, "potential", create=True)
    write_potential(grp, pot)
    return {"range": pot.description.get("range")}


def _load_potential(point, cfg):
    from .potential import PairPotential

    g = fio.stage_group(point, "potential")
    x = fio.read_array(g, "x_nodes")[0]
    y = fio.read_array(g, "y_nodes")[0]
    v = fio.read_array(g, "v2")[0]
    a = fio.read_attrs(g)
    return PairPotential.from_table(x, y, v, h_hc=a.get("h_hc"), h_co=a.get("h_co"),
                                    steepness=a.get("steepness", cfg["potential"]["fermi_steepness"]),
                                    range=a.get("range"))


def _run_montecarlo(cfg, point, ctx):
    """NPT vertex-gas run (box moves in μ) with the point's potential; f_p* = 1/A(μ_obs) in
    the Monte Carlo box (μ_obs: the tilings' mean μ, clipped into [mu_min, mu_max])."""
    from .vertexgas import VertexGas, box_area

    mc = cfg["montecarlo"]
    tsum = fio.read_attrs(fio.stage_group(point, "tiling"))
    mu_obs = float(np.clip(tsum.get("mu", 0.3), mc["mu_min"], mc["mu_max"]))
    pot = _load_potential(point, cfg)
    sigma = float(mc["sigma_box"])
    vg = VertexGas(pot, mu_obs, int(mc["n_vertices"]), sigma=sigma, a_obs=float(box_area(mu_obs, sigma)),
                   seed=ctx["seed"] % 2**63, threads=int(mc["threads"]))
    n = int(mc["sweeps"])
    vg.run(max(n // 2, 10), sample_every=10, tune=True, progress=False)
    tr = vg.run(n, sample_every=10, progress=False)
    grp = fio.stage_group(point, "montecarlo", create=True)
    fio.write_table(grp, "npt", {"sweep": tr.sweep.astype(float), "energy": tr.energy, "mu": tr.mu, "area": tr.area},
                    {"sweep": "1", "energy": "1", "mu": "1", "area": "<|f|>^2"})
    m, e = _block_mean(tr.mu)
    out = {"mean_mu": m, "mean_mu_err": e, "mu_obs": mu_obs, "translate_acceptance": tr.translate_acceptance,
           "box_acceptance": tr.box_acceptance, "n_vertices": int(mc["n_vertices"]), "sigma_box": sigma,
           "pressure": vg.pressure, "sweeps": n}
    # Stability diagnostic (docs/vertex-gas.md, "Stability"): the dilute-gas ⟨U⟩ against the run's.
    from .freeenergy import second_virial

    u_vir = float(second_virial(pot, [mu_obs], int(mc["n_vertices"]), sigma=sigma)["U"][0])
    half = np.asarray(tr.energy)[len(tr.energy) // 2:]
    u_run = float(np.mean(half)) if half.size else float("nan")
    out.update({"energy_second_virial": u_vir, "energy_mean_second_half": u_run,
                "collapsing": bool(u_vir < 0 and u_run < 3.0 * u_vir)})
    fio.write_attrs(grp, out)
    return out


def _block_mean(x, n_blocks: int = 8):
    x = np.asarray(x, dtype=float)
    if x.size < 2 * n_blocks:
        return float(np.mean(x)), float("nan")
    b = np.array([c.mean() for c in np.array_split(x, n_blocks)])
    return float(x.mean()), float(b.std(ddof=1) / np.sqrt(n_blocks))


def _run_theory(cfg, point, ctx):
    """μ_theory at this point, by both routes of spec §5, in ``<point>/theory``:

    * the free-energy route (the paper's, and the driver of Eq. 1 downstream: ``mu_theory``):
      ε(μ, N_v) by Eq. 28 on ``n_mu`` μ values in ``[mu_min, mu_max]`` with ``n_mc`` uniform
      configurations each, ``F(μ)`` (spec §5 [choice], f_p* = the NPT run's pressure), its
      minimum ``mu_F_min`` (= ``mu_theory``) and ⟨μ⟩ under e^{−F} ``mu_F_mean``, with resampling
      errors. Eq. 28 is well defined for any potential: it averages over uniform configurations,
      i.e. it describes the (possibly metastable) vertex *gas*;
    * ``mu_npt`` = ⟨μ⟩ of the NPT vertex-gas run, recorded beside it (and used only when fewer
      than 3 μ allow the free-energy route). With V2 = −ln g2 attractive at small h and the
      paper's thin hard core the gas is not H-stable and a long chain collapses into one cluster
      (``montecarlo/`` attribute ``collapsing``; docs/vertex-gas.md), so ⟨μ⟩_NPT is not a
      controlled estimate there.
    """
    from .cell import Cell
    from .freeenergy import epsilon_eq28, free_energy, mu_theory
    from .vertexgas import gamma_box

    mc = cfg["montecarlo"]
    a = fio.read_attrs(fio.stage_group(point, "montecarlo"))
    out = {"mu_npt": float(a["mean_mu"]), "mu_npt_err": float(a["mean_mu_err"]),
           "npt_collapsing": bool(a.get("collapsing", False)),
           "mu_theory": float(a["mean_mu"]), "mu_theory_err": float(a["mean_mu_err"]),
           "method": "NPT Monte Carlo <mu> (free-energy route not computable)"}
    pot = _load_potential(point, cfg)
    sigma = float(mc["sigma_box"])
    mus = np.linspace(float(mc["mu_min"]), float(mc["mu_max"]), int(mc["n_mu"]))
    # Eq. 28 needs the potential's range within half the box width: drop the μ where it is not.
    rng_h = float(pot.range() if callable(pot.range) else pot.range)
    mus = np.array([m for m in mus if Cell.from_gamma(gamma_box(m, sigma)).max_cutoff >= rng_h])
    grp = fio.stage_group(point, "theory", create=True)
    if len(mus) < 3:
        out["free_energy_route"] = (f"not computed: fewer than 3 μ in [{mc['mu_min']}, {mc['mu_max']}] "
                                    f"have a box wider than twice the potential range {rng_h:.3g}")
        fio.write_attrs(grp, out)
        return out
    scan = epsilon_eq28(pot, mus, int(mc["n_vertices"]), n_mc=int(mc["n_mc"]), sigma=sigma,
                        seed=ctx["seed"] % 2**63, threads=int(mc["threads"]), progress=False)
    F = free_energy(mus, scan.eps, int(mc["n_vertices"]), float(a["pressure"]), sigma)
    fe = mu_theory(mus, F, F_err=np.asarray(scan.err), seed=ctx["seed"] % 2**32)
    out["free_energy_route"] = "done"
    edge = bool(np.argmin(F) in (0, len(F) - 1))
    out.update({"mu_theory": fe["mu_min"], "mu_theory_err": fe.get("mu_min_err", float("nan")),
                "method": "minimum of F(mu), epsilon by Eq. 28"
                + (" (at the edge of the mu grid: the minimum may lie outside [mu_min, mu_max])" if edge else ""),
                "mu_F_at_grid_edge": edge})
    out.update({"mu_F_min": fe["mu_min"], "mu_F_min_err": fe.get("mu_min_err", float("nan")),
                "mu_F_mean": fe["mu_mean"], "mu_F_mean_err": fe.get("mu_mean_err", float("nan")),
                "free_energy_estimator": f"Eq. 28, N_MC = {int(mc['n_mc'])}"})
    fio.write_array(grp, "mu_grid", mus, "1")
    fio.write_array(grp, "epsilon", np.asarray(scan.eps), "kT")
    fio.write_array(grp, "epsilon_err", np.asarray(scan.err), "kT")
    fio.write_array(grp, "free_energy", F, "kT")
    if scan.convergence is not None:
        ch, conv = scan.convergence
        fio.write_array(grp, "convergence_n_mc", np.asarray(ch, dtype=float), "1")
        fio.write_array(grp, "convergence_epsilon", np.asarray(conv), "kT")
    fio.write_attrs(grp, out)
    return out


def default_stages(*, imported: bool = False) -> list[Stage]:
    """The real stages, wired to the engines (``imported``: the simulation stage copies the
    input file's records instead of simulating)."""
    return [
        Stage("simulation", _run_simulation, _avail_always if imported else _avail_simulation,
              ("simulation", "input"), writes_file=True),
        Stage("tiling", _run_tiling, _avail_tiling, ("tiling",), ("simulation",)),
        Stage("g2", _run_g2, _avail_g2, ("g2",), ("tiling",)),
        Stage("fit", _run_fit, _avail_fit, ("g2",), ("g2",)),
        Stage("potential", _run_potential, _avail_potential, ("potential",), ("g2",)),
        Stage("montecarlo", _run_montecarlo, _avail_montecarlo, ("montecarlo",), ("potential", "tiling")),
        Stage("theory", _run_theory, _avail_always, ("montecarlo", "potential"), ("montecarlo", "potential")),
    ]


def stage_availability(stages: list[Stage] | None = None) -> dict[str, str | None]:
    """Stage name → None (engine installed) or the reason it is unavailable."""
    return {s.name: s.available() for s in (stages or default_stages())}


# ----------------------------------------------------------------------------- one point
def _utc() -> str:
    return _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds")


def point_seed(base: int, phi: float, sigma: float) -> int:
    """This point's seed: a hash of the study seed and the point's name (stable across runs,
    independent of the grid and of the order the points run in)."""
    import hashlib

    h = hashlib.sha256(f"{int(base)}:{fio.point_name(phi, sigma)}".encode()).digest()
    return int.from_bytes(h[:8], "little") >> 1


def point_path(out_dir, phi: float, sigma: float) -> Path:
    """``OUT/points/<point name>.h5``."""
    return Path(out_dir) / "points" / f"{fio.point_name(phi, sigma)}.h5"


def read_status(point) -> dict:
    """The ``pipeline_status`` of an open point group (empty dict if none)."""
    raw = point.attrs.get(STATUS_ATTR)
    if raw is None:
        return {}
    if isinstance(raw, bytes):
        raw = raw.decode()
    return json.loads(raw)


def _write_status(point, status: dict) -> None:
    point.attrs[STATUS_ATTR] = json.dumps(status, sort_keys=True)


def _stage_hashes(cfg: Config, stages: list[Stage]) -> dict[str, str]:
    by = {s.name: s for s in stages}
    out = {}

    def tables(name, seen=()):
        s = by.get(name)
        if s is None or name in seen:
            return set()
        t = set(s.tables)
        for r in s.requires:
            t |= tables(r, seen + (name,))
        return t

    for s in stages:
        out[s.name] = cfg.stage_hash(*sorted(tables(s.name)))
    return out


def _jsonable(d: dict) -> dict:
    out = {}
    for k, v in (d or {}).items():
        if k.startswith("_"):
            continue
        if isinstance(v, (np.generic,)):
            v = v.item()
        if isinstance(v, float) and not math.isfinite(v):
            v = repr(v)
        if isinstance(v, (str, int, float, bool)) or v is None:
            out[k] = v
    return out


def run_point(config_data: dict, phi: float, sigma: float, out_dir, *, stages: list[Stage] | None = None,
              run_id: str = "", reporter: Callable | None = None) -> dict:
    """Run (or resume) every stage of one (φ, σ) point; returns its final status dict.

    ``config_data`` is :attr:`Config.data` (plain, picklable). Stages already ``done`` with the
    current configuration hash are skipped. Each stage commits atomically; a failing stage is
    recorded as ``failed`` with its message and blocks its dependents (the sweep goes on).
    ``reporter(point_name, stage, status)`` is called after each stage (progress bars).
    """
    cfg = Config(config_data, "task")
    imported = bool(cfg["input"]["file"])
    stages = stages if stages is not None else default_stages(imported=imported)
    hashes = _stage_hashes(cfg, stages)
    path = point_path(out_dir, phi, sigma)
    path.parent.mkdir(parents=True, exist_ok=True)
    name = fio.point_name(phi, sigma)
    if not path.exists():
        with fio.open_results(path, "w") as f:
            fio.point_group(f, phi, sigma, create=True)
            fio.write_provenance(f, cfg.data, {"study": cfg["study"]["seed"]}, stage="pipeline: point created")
    with fio.open_results(path, "r") as f:
        status = read_status(fio.point_group(f, phi, sigma))
    ctx = {"phi": float(phi), "sigma": float(sigma), "seed": point_seed(cfg["study"]["seed"], phi, sigma),
           "input_file": cfg["input"]["file"] or None, "run": run_id}
    for st in stages:
        prev = status.get(st.name, {})
        up_ok = all(status.get(r, {}).get("status") in FINISHED for r in st.requires)
        if prev.get("status") in FINISHED and prev.get("hash") == hashes[st.name] and up_ok:
            if reporter:
                reporter(name, st.name, "skipped")
            continue
        rec = {"hash": hashes[st.name], "run": run_id, "finished_utc": _utc()}
        reason = None if up_ok else "needs " + ", ".join(
            r for r in st.requires if status.get(r, {}).get("status") not in FINISHED)
        if reason:
            rec.update(status="blocked", reason=reason, seconds=0.0)
        else:
            why = st.available()
            if why:
                rec.update(status="unavailable", reason=why, seconds=0.0)
        if "status" in rec:
            status[st.name] = rec
            with fio.open_results(path, "a") as f:
                _write_status(fio.point_group(f, phi, sigma), status)
            if reporter:
                reporter(name, st.name, rec["status"])
            continue
        t0 = time.perf_counter()
        try:
            pre = st.run(cfg, path, ctx) or {} if st.writes_file else None
            with fio.open_results(path, "a") as f:
                g = fio.point_group(f, phi, sigma)
                result = pre if pre is not None else (st.run(cfg, g, ctx) or {})
                rec.update(status=result.get("_status", "done"), seconds=round(time.perf_counter() - t0, 3),
                           results=_jsonable(result), finished_utc=_utc())
                status[st.name] = rec
                _write_status(g, status)
                fio.write_provenance(f, {k: cfg.data[k] for k in st.tables if k in cfg.data},
                                     {"point": ctx["seed"]}, stage=st.name)
        except KeyboardInterrupt:
            raise
        except Exception as e:  # recorded, the sweep goes on
            rec.update(status="failed", reason=f"{type(e).__name__}: {e}", seconds=round(time.perf_counter() - t0, 3),
                       traceback=traceback.format_exc(limit=6)[-2000:])
            status[st.name] = rec
            with fio.open_results(path, "a") as f:
                _write_status(fio.point_group(f, phi, sigma), status)
        if reporter:
            reporter(name, st.name, status[st.name]["status"])
    return status


class _DeferSigint:
    """Hold Ctrl-C (SIGINT) during a short critical section (a merge into the study file:
    an interrupt inside h5py's callbacks surfaces as SystemError) and re-raise it after."""

    def __enter__(self):
        import signal
        import threading

        self.got = False
        self.old = None
        if threading.current_thread() is threading.main_thread():
            self.old = signal.getsignal(signal.SIGINT)

            def handler(signum, frame):
                self.got = True

            signal.signal(signal.SIGINT, handler)
        return self

    def __exit__(self, *exc):
        import signal

        if self.old is not None:
            signal.signal(signal.SIGINT, self.old)
        if self.got and exc[0] is None:
            raise KeyboardInterrupt
        return False


def merge_point(study_path, point_file) -> None:
    """Copy the point group of ``point_file`` into the study file (replacing it), atomically."""
    study_path = Path(study_path)
    mode = "a" if study_path.exists() else "w"
    with fio.open_results(point_file, "r") as src, fio.open_results(study_path, mode) as dst:
        pts = src["points"]
        for name in pts:
            root = dst.require_group("points")
            if name in root:
                del root[name]
            src.copy(pts[name], root, name=name)


# ----------------------------------------------------------------------------- cost
#: Constants of :func:`estimate_cost` (rough, stated in docs/pipeline.md): simulator steps per unit
#: strain (measured with the quick preset, N = 48–64: 8 000 at σ = 1σ0 to 70 000–100 000 at
#: σ = 100σ0; 3e4 as a grid average) and seconds per step per particle (measured ≈ 1 000
#: steps/s at N = 64 on one core, assumed linear in N); Monte Carlo seconds per pair evaluation
#: of a vertex move (measured: 0.25 s for 300 sweeps of 64 vertices).
COST_MODEL = {"steps_per_strain": 3.0e4, "step_seconds_per_particle": 1.0 / (1000.0 * 64.0),
              "mc_seconds_per_move": 2.0e-7, "tiling_seconds_per_particle": 2.0e-5}


def estimate_cost(cfg: Config) -> dict:
    """Rough CPU-time estimate (seconds) per stage and in total, from :data:`COST_MODEL`.

    Simulation: points × strain × steps_per_strain × N × step_seconds_per_particle. Tiling and
    g2: points × snapshots × N × tiling_seconds_per_particle. Monte Carlo (the NPT run: 1.5 ×
    sweeps): points × 1.5 sweeps × N_v moves × neighbours within h_co (at A(μ = 0.3)) ×
    mc_seconds_per_move (per pair evaluation). Divide by the number of workers for wall time. A model, not a measurement: docs/pipeline.md says how it was calibrated.
    """
    c = COST_MODEL
    n_pts = len(cfg.points)
    sim = cfg["simulation"]
    mc = cfg["montecarlo"]
    t_sim = n_pts * sim["strain"] * c["steps_per_strain"] * sim["n_particles"] * c["step_seconds_per_particle"]
    if cfg["input"]["file"]:
        t_sim = 0.0
    t_tile = n_pts * sim["snapshots"] * sim["n_particles"] * c["tiling_seconds_per_particle"]
    nv = mc["n_vertices"]
    area = mc["sigma_box"] ** 2 * (1 / 0.3**2 - 1)  # A(μ = 0.3), Eq. 16
    neighbours = min(nv, nv * np.pi * cfg["potential"]["h_co"] ** 2 / area)
    t_mc = n_pts * 1.5 * mc["sweeps"] * nv * neighbours * c["mc_seconds_per_move"] / max(mc["threads"], 1)
    total = t_sim + t_tile + t_mc
    workers = cfg["execution"]["workers"]
    return {"points": n_pts, "simulation_s": t_sim, "tiling_g2_s": t_tile, "montecarlo_s": t_mc,
            "total_cpu_s": total, "wall_s_local": total / max(workers, 1), "workers": workers}


def format_cost(est: dict) -> str:
    """One paragraph for the terminal."""
    def hms(s):
        h, r = divmod(int(s), 3600)
        return f"{h}h{r // 60:02d}m" if h else f"{r // 60}m{r % 60:02d}s"

    return (f"estimated cost for {est['points']} points: simulation {hms(est['simulation_s'])}, "
            f"tiling+g2 {hms(est['tiling_g2_s'])}, Monte Carlo {hms(est['montecarlo_s'])}; "
            f"total {hms(est['total_cpu_s'])} CPU, about {hms(est['wall_s_local'])} wall on "
            f"{est['workers']} local worker(s) (rough model, see docs/pipeline.md)")


# ----------------------------------------------------------------------------- sweep
@dataclass
class SweepReport:
    """What a sweep did: ``statuses`` point name → stage → status record, ``study_file``,
    ``interrupted`` (Ctrl-C), ``unavailable`` stage → reason, ``rheology`` (the study-level
    summary or the reason it could not run), ``figures`` (PNG paths)."""

    study_file: Path
    statuses: dict = field(default_factory=dict)
    interrupted: bool = False
    unavailable: dict = field(default_factory=dict)
    rheology: dict = field(default_factory=dict)
    figures: list = field(default_factory=list)

    def counts(self) -> dict:
        """stage → {status: number of points}."""
        out: dict = {}
        for st in self.statuses.values():
            for stage, rec in st.items():
                d = out.setdefault(stage, {})
                d[rec["status"]] = d.get(rec["status"], 0) + 1
        return out


class _QueueReporter:
    """Picklable progress reporter: puts (point, stage, status) on a queue."""

    def __init__(self, q):
        self.q = q

    def __call__(self, point, stage, status):
        try:
            self.q.put((point, stage, status))
        except Exception:  # progress is best effort; never fail a task for it
            pass


class _Bars:
    def __init__(self, stage_names, n_points, enabled):
        self.enabled = enabled
        self.bars = {}
        if not enabled:
            return
        from tqdm.auto import tqdm

        self.overall = tqdm(total=n_points, desc="points", position=0, unit="pt")
        for k, s in enumerate(stage_names):
            self.bars[s] = tqdm(total=n_points, desc=f"  {s}", position=k + 1, unit="pt", leave=True)

    def stage(self, stage, status):
        if self.enabled and stage in self.bars:
            b = self.bars[stage]
            b.update(1)
            if status not in ("done", "skipped", "imported"):
                b.set_postfix_str(status)

    def point(self):
        if self.enabled:
            self.overall.update(1)

    def close(self):
        if self.enabled:
            for b in self.bars.values():
                b.close()
            self.overall.close()


def _points_for(cfg: Config) -> list[tuple[float, float]]:
    inp = cfg["input"]["file"]
    if not inp:
        return cfg.points
    try:
        with fio.open_results(inp, "r") as f:
            pts = fio.list_points(f)
    except fio.ResultsFileError as e:
        raise PipelineError(f"input file: {e}") from None
    want_phi, want_sig = cfg.phi, cfg.sigma
    sel = [(p, s) for p, s in pts if (not want_phi or any(abs(p - q) < 1e-9 for q in want_phi))
           and (not want_sig or any(abs(s - q) < 1e-9 * max(1, q) for q in want_sig))]
    if not sel:
        raise PipelineError(f"input file {inp} has no points matching the configured φ/σ (it holds {pts})")
    return sel


def _dask_client(address: str):
    try:
        from distributed import Client
    except ImportError:
        raise PipelineError("--scheduler needs dask.distributed: pip install 'forcespace[dask]'") from None
    try:
        return Client(address, timeout="5s")
    except (OSError, TimeoutError) as e:
        raise PipelineError(f"cannot reach the Dask scheduler at {address}: {e}") from None
    except ValueError as e:
        raise PipelineError(f"bad Dask scheduler address {address!r}: {e}") from None


def _sigint_once(signum, frame):
    """Worker SIGINT handler: the first Ctrl-C raises KeyboardInterrupt, later ones (the
    terminal's and the forwarded one) are ignored so that the clean-up is not interrupted."""
    import signal

    signal.signal(signal.SIGINT, signal.SIG_IGN)
    raise KeyboardInterrupt


def _worker_init() -> None:
    import signal

    signal.signal(signal.SIGINT, _sigint_once)


def _interrupt_workers(pool) -> None:
    """Forward Ctrl-C to the pool's worker processes (a terminal sends it to the whole process
    group; ``kill -INT`` of the main process alone does not): each stops its stage cleanly
    (the simulator keeps its checkpoint, open results files roll back)."""
    import signal

    for proc in list(getattr(pool, "_processes", {}).values()):
        try:
            os.kill(proc.pid, signal.SIGINT)
        except (OSError, AttributeError):
            pass


def run_pipeline(cfg: Config, out_dir, *, stages: list[Stage] | None = None, scheduler: str | None = None,
                 progress: bool = True, workers: int | None = None, study: bool = True,
                 plots: bool | None = None, log: Callable[[str], None] | None = None) -> SweepReport:
    """Run the sweep of ``cfg`` into ``out_dir`` (see the module docstring).

    ``scheduler`` (or ``[execution] scheduler``): a Dask address; otherwise a local process pool
    of ``workers`` (or ``[execution] workers``; 1 runs in this process). Finished points are
    merged into ``OUT/results.h5`` as they complete; then the study-level rheology stage runs
    (``study=True``) and the figures are written (``plots``, default ``[execution] plots``).
    Raises :class:`PipelineError` for a sweep that cannot start; a stage failing at one point is
    recorded in that point's status instead.
    """
    log = log or (lambda s: None)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    (out / "points").mkdir(exist_ok=True)
    imported = bool(cfg["input"]["file"])
    if imported and not Path(cfg["input"]["file"]).exists():
        raise PipelineError(f"input.file {cfg['input']['file']} does not exist")
    stages = stages if stages is not None else default_stages(imported=imported)
    points = _points_for(cfg)
    (out / "config.toml").write_text(cfg.to_toml(), encoding="utf-8")
    study_path = out / "results.h5"
    report = SweepReport(study_path)
    report.unavailable = {k: v for k, v in stage_availability(stages).items() if v}
    for k, v in report.unavailable.items():
        log(f"stage {k} unavailable: {v}")
    run_id = uuid.uuid4().hex[:12]
    scheduler = scheduler if scheduler is not None else (cfg["execution"]["scheduler"] or None)
    n_workers = workers if workers is not None else cfg["execution"]["workers"]
    bars = _Bars([s.name for s in stages], len(points), progress)
    data = cfg.data
    done_points = []

    def finished(p, s, status):
        report.statuses[fio.point_name(p, s)] = status
        with _DeferSigint():
            merge_point(study_path, point_path(out, p, s))
        done_points.append((p, s))
        bars.point()

    def drain(q):
        while True:
            try:
                _, stage, st = q.get_nowait()
            except Exception:
                return
            bars.stage(stage, st)

    try:
        if scheduler:
            client = _dask_client(scheduler)
            try:
                from distributed import as_completed

                # per-stage bars advance when a point's task returns its statuses
                futs = {client.submit(run_point, data, p, s, str(out.resolve()), stages=stages, run_id=run_id,
                                      key=f"forcespace-{fio.point_name(p, s)}-{run_id}", pure=False): (p, s)
                        for p, s in points}
                for fut in as_completed(futs):
                    p, s = futs[fut]
                    status = fut.result()
                    for stage, rec in status.items():
                        bars.stage(stage, rec["status"] if rec.get("run") == run_id else "skipped")
                    finished(p, s, status)
            finally:
                client.close()
        elif n_workers <= 1:
            for p, s in points:
                status = run_point(data, p, s, out, stages=stages, run_id=run_id,
                                   reporter=lambda _n, stage, st: bars.stage(stage, st))
                finished(p, s, status)
        else:
            ctx = multiprocessing.get_context("spawn")
            with ctx.Manager() as mgr:
                q = mgr.Queue()
                rep = _QueueReporter(q)
                with ProcessPoolExecutor(max_workers=n_workers, mp_context=ctx, initializer=_worker_init) as pool:
                    futs = {pool.submit(run_point, data, p, s, out, stages=stages, run_id=run_id, reporter=rep): (p, s)
                            for p, s in points}
                    pending = set(futs)
                    try:
                        while pending:
                            done, pending = wait(pending, timeout=0.2, return_when=FIRST_COMPLETED)
                            drain(q)
                            for fut in done:
                                p, s = futs[fut]
                                finished(p, s, fut.result())
                    except KeyboardInterrupt:
                        for fut in pending:
                            fut.cancel()
                        _interrupt_workers(pool)
                        raise
                drain(q)
    except KeyboardInterrupt:
        report.interrupted = True
        log("interrupted: finished points are merged; rerun the same command to resume")
    finally:
        bars.close()
    if report.interrupted:
        return report
    if study:
        report.rheology = run_study_stage(study_path, cfg, log=log)
        if plots if plots is not None else cfg["execution"]["plots"]:
            from .plots.figures import write_figures

            report.figures = [str(p) for p in write_figures(study_path, out / "figures", log=log)]
    return report


__all__ += ["point_seed", "point_path", "format_cost", "COST_MODEL", "ConfigError", "load_config"]


# ----------------------------------------------------------------------------- study stage
_FLOW_UNITS = {"phi": "1", "sigma": "sigma0", "eta": "eta0", "eta_err": "eta0", "mu": "1", "mu_err": "1",
               "shear_rate": "F0/(6*pi*eta0*a^2)", "pressure": "sigma0", "jammed": "1"}


def collect_flow(f, transient: float) -> tuple[dict, dict]:
    """Steady-state flow data of every point of an open study file.

    Per point with ``simulation/timeseries`` (the simulator's or an import's): η, μ and their
    block errors and the jammed flag (:func:`forcespace.rheology.steady_state`; the flag from
    ``simulation/summary`` attribute ``jammed`` when the simulator wrote one). Returns
    ``(columns, skipped)``: columns as in ``/rheology/flow``; skipped point name → reason.
    """
    from . import rheology as rh

    cols = {k: [] for k in _FLOW_UNITS}
    skipped = {}
    for phi, sig in fio.list_points(f):
        g = fio.point_group(f, phi, sig)
        name = fio.point_name(phi, sig)
        if "simulation" not in g or "timeseries" not in g["simulation"]:
            skipped[name] = "no simulation/timeseries"
            continue
        sim = g["simulation"]
        table = fio.read_table(sim, "timeseries")
        jam = None
        if "summary" in sim:
            a = fio.read_attrs(sim["summary"])
            if "jammed" in a:
                jam = bool(a["jammed"])
            elif "outcome" in a:  # the simulator: "finished" | "jammed" | "interrupted"
                jam = a["outcome"] == "jammed"
        try:
            ss = rh.steady_state(table, sig, transient=transient, jammed=jam)
        except (ValueError, KeyError) as e:
            if not jam:
                skipped[name] = f"no steady state: {e}"
                continue
            # shear jammed before the transient ended: a jammed state point without averages
            nan = float("nan")
            ss = rh.SteadyState(float("inf"), nan, nan, nan, 0.0, nan, (nan, nan), 0, True,
                                f"jammed before the transient: {e}")
        for k, v in (("phi", phi), ("sigma", sig), ("eta", ss.eta), ("eta_err", ss.eta_err), ("mu", ss.mu),
                     ("mu_err", ss.mu_err), ("shear_rate", ss.shear_rate), ("pressure", ss.pressure),
                     ("jammed", float(ss.jammed))):
            cols[k].append(v)
    return {k: np.asarray(v, dtype=float) for k, v in cols.items()}, skipped


def collect_theory(f) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
    """The theory's μ(φ, σ) on the study grid from ``<point>/theory`` (attribute ``mu_theory``),
    as (phi, sigma, mu[φ, σ]) with NaN where a point has none (e.g. shear jammed: no snapshot
    to tile); None when no point has it or fewer than 2 stresses."""
    vals = {}
    for phi, sig in fio.list_points(f):
        g = fio.point_group(f, phi, sig)
        if "theory" in g:
            a = fio.read_attrs(g["theory"])
            if "mu_theory" in a and np.isfinite(float(a["mu_theory"])):
                vals[(phi, sig)] = float(a["mu_theory"])
    if not vals:
        return None
    phis = np.array(sorted({p for p, _ in vals}))
    sigs = np.array(sorted({s for _, s in vals}))
    if sigs.size < 2:
        return None
    mu = np.array([[vals.get((p, s), np.nan) for s in sigs] for p in phis])
    return phis, sigs, mu


def _write_diagram(g, d) -> None:
    sub = g.require_group(d.source)
    for k in ("phi", "max_slope"):
        fio.write_array(sub, k, getattr(d, k), "1")
    for k in ("sigma_dst_onset", "sigma_dst_end", "sigma_sj", "sigma_sj_bracket"):
        fio.write_array(sub, k, getattr(d, k), "sigma0")
    fio.write_attrs(sub, {"phi_dst": d.phi_dst, "phi_j_mu": d.phi_j_mu, "phi_j_0": d.phi_j_0,
                          "source": d.source, "meta": d.meta})


def run_study_stage(study_path, cfg: Config, *, log: Callable[[str], None] | None = None) -> dict:
    """The study-level rheology stage: reads every point of the study file, writes ``/rheology``.

    ``/rheology/flow`` (table: φ, σ, η, μ with errors, γ̇, P, jammed), ``eq1`` (attrs of the
    Eq. 1 fit, μ_c = lowest observed μ), ``wyart_cates`` (fit attrs and ``covariance``),
    ``phase_diagram/<simulation|theory|wyart-cates>`` (DST onset/end, shear jamming, φ_DST,
    φ_J^μ, φ_J^0), ``theory`` (Eq. 1 driven by μ_theory: fine σ grid, μ and η per φ). A part
    whose data are missing is not written; ``/rheology`` attribute ``status`` (JSON) says which
    parts ran and why the others did not. Returns that status.
    """
    from . import rheology as rh

    log = log or (lambda s: None)
    rc = cfg["rheology"]
    status: dict = {}
    with fio.open_results(study_path, "r") as f:
        flow, skipped = collect_flow(f, cfg["simulation"]["transient"])
        theory_grid = collect_theory(f)
    status["skipped_points"] = skipped
    n_flow = int(np.sum(flow["jammed"] == 0)) if flow["phi"].size else 0
    eq1 = wc = None
    if n_flow >= 2:
        try:
            eq1 = rh.fit_eq1(flow["mu"], flow["eta"], flow["eta_err"] if np.all(np.isfinite(flow["eta_err"][flow["jammed"] == 0])) else None)
            status["eq1"] = "done"
        except ValueError as e:
            status["eq1"] = f"not fitted: {e}"
    else:
        status["eq1"] = f"not fitted: {n_flow} flowing points (needs 2)"
    if n_flow >= 5 and np.unique(flow["phi"][flow["jammed"] == 0]).size >= 2:
        try:
            err = flow["eta_err"]
            use_err = np.all(np.isfinite(err[flow["jammed"] == 0]) & (err[flow["jammed"] == 0] > 0))
            wc = rh.fit_wyart_cates(flow["phi"], flow["sigma"], flow["eta"], err if use_err else None)
            status["wyart_cates"] = "done"
        except ValueError as e:
            status["wyart_cates"] = f"not fitted: {e}"
    else:
        status["wyart_cates"] = f"not fitted: {n_flow} flowing points at ≥ 2 φ needed ≥ 5"
    diagrams = []
    if flow["phi"].size:
        jam = flow["jammed"] > 0
        d = rh.phase_diagram_from_curves(flow["phi"], flow["sigma"], np.where(jam, np.inf, flow["eta"]), jam,
                                         method=rc["method"],
                                         phi_j_mu=wc.model.phi_mu if wc else float("nan"),
                                         phi_j_0=wc.model.phi_0 if wc else float("nan"))
        diagrams.append(d)
        status["phase_diagram_simulation"] = "done"
    else:
        status["phase_diagram_simulation"] = "no simulated flow data"
    tf = None
    if theory_grid is not None:
        phis, sigs, mu = theory_grid
        K = rc["K"]
        if K == "fit":
            K = eq1.K if eq1 is not None else 1.0
            status["theory_K"] = "from the Eq. 1 fit" if eq1 is not None else "1 (no Eq. 1 fit available)"
        mu_c = rc["mu_c"]
        if mu_c == "theory":
            try:
                rh.theory_flow(phis, sigs, mu, mu_c="theory", K=1.0, n_fine=10)
            except ValueError as e:
                mu_c = float(np.nanmin(mu))
                status["theory_mu_c"] = f"lowest μ_theory of the grid, {mu_c:.4g} ({e})"
        try:
            tf = rh.theory_flow(phis, sigs, mu, mu_c=mu_c, K=float(K), method=rc["method"],
                                phi_j_0=wc.model.phi_0 if wc else float("nan"))
            diagrams.append(tf.diagram)
            status["theory"] = "done"
        except ValueError as e:
            status["theory"] = f"not computed: {e}"
    else:
        status["theory"] = "no μ_theory at ≥ 2 stresses (theory stage missing)"
    if wc is not None:
        diagrams.append(wc.model.phase_diagram(np.unique(flow["phi"])))
    with fio.open_results(study_path, "a") as f:
        if "rheology" in f:
            del f["rheology"]
        g = f.create_group("rheology")
        if flow["phi"].size:
            fio.write_table(g, "flow", flow, _FLOW_UNITS)
        if eq1 is not None:
            e = g.create_group("eq1")
            fio.write_attrs(e, {"K": eq1.K, "K_err": eq1.K_err, "mu_c": eq1.mu_c, "mu_c_err": eq1.mu_c_err,
                                "n_used": eq1.n_used, "chi2_red": eq1.chi2_red, "mu_c_mode": eq1.mu_c_mode,
                                "units": json.dumps({"K": "eta0", "mu_c": "1"})})
        if wc is not None:
            w = g.create_group("wyart_cates")
            m = wc.model
            fio.write_attrs(w, {"phi_0": m.phi_0, "phi_mu": m.phi_mu, "sigma_star": m.sigma_star, "A": m.A,
                                "alpha": m.alpha, "stretch": m.stretch, "errors": wc.errors,
                                "chi2_red": wc.chi2_red, "n_used": wc.n_used,
                                "units": json.dumps({"sigma_star": "sigma0", "A": "eta0"})})
            fio.write_array(w, "covariance", wc.covariance, "1", order="phi_0, phi_mu, sigma_star, A")
        pd = g.create_group("phase_diagram")
        for d in diagrams:
            _write_diagram(pd, d)
        if tf is not None:
            t = g.create_group("theory")
            fio.write_array(t, "phi", tf.phi, "1")
            fio.write_array(t, "sigma", tf.sigma, "sigma0")
            fio.write_array(t, "mu", tf.mu, "1")
            fio.write_array(t, "eta", tf.eta, "eta0")
            fio.write_array(t, "phi_grid", theory_grid[0], "1")
            fio.write_array(t, "sigma_grid", theory_grid[1], "sigma0")
            fio.write_array(t, "mu_grid", theory_grid[2], "1")
            fio.write_attrs(t, {"mu_c": tf.mu_c, "K": tf.K})
        fio.write_attrs(g, {"status": status})
    for k, v in status.items():
        if k != "skipped_points":
            log(f"rheology {k}: {v}")
    return status


def read_rheology(f) -> dict:
    """The ``/rheology`` group of an open study file as analysis objects.

    Keys: ``flow`` (dict of columns, or None), ``eq1`` (:class:`~forcespace.rheology.Eq1Fit` or
    None), ``wyart_cates`` (:class:`~forcespace.rheology.WyartCates` or None) and
    ``wyart_cates_errors``, ``diagrams`` (source → PhaseDiagram), ``theory``
    (:class:`~forcespace.rheology.TheoryFlow` or None), ``status``.
    """
    from . import rheology as rh

    out = {"flow": None, "eq1": None, "wyart_cates": None, "wyart_cates_errors": None, "diagrams": {},
           "theory": None, "status": {}}
    if "rheology" not in f:
        return out
    g = f["rheology"]
    out["status"] = fio.read_attrs(g).get("status", {})
    if "flow" in g:
        out["flow"] = fio.read_table(g, "flow")
    if "eq1" in g:
        a = fio.read_attrs(g["eq1"])
        out["eq1"] = rh.Eq1Fit(a["K"], a["K_err"], a["mu_c"], a["mu_c_err"], int(a["n_used"]), a["chi2_red"],
                               a["mu_c_mode"])
    if "wyart_cates" in g:
        a = fio.read_attrs(g["wyart_cates"])
        out["wyart_cates"] = rh.WyartCates(a["phi_0"], a["phi_mu"], a["sigma_star"], a["A"], a["alpha"], a["stretch"])
        out["wyart_cates_errors"] = a["errors"]
    if "phase_diagram" in g:
        for name, sub in g["phase_diagram"].items():
            a = fio.read_attrs(sub)
            arr = {k: fio.read_array(sub, k)[0] for k in sub}
            out["diagrams"][name] = rh.PhaseDiagram(a.get("source", name), arr["phi"], arr["sigma_dst_onset"],
                                                    arr["sigma_dst_end"], arr["max_slope"], arr["sigma_sj"],
                                                    arr["sigma_sj_bracket"], a["phi_dst"], a["phi_j_mu"], a["phi_j_0"],
                                                    a.get("meta", {}))
    if "theory" in g and "theory" in out["diagrams"]:
        t = g["theory"]
        a = fio.read_attrs(t)
        arr = {k: fio.read_array(t, k)[0] for k in t}
        out["theory"] = rh.TheoryFlow(arr["phi"], arr["sigma"], arr["mu"], arr["eta"], a["mu_c"], a["K"],
                                      out["diagrams"]["theory"])
    return out


__all__ += ["run_study_stage", "read_rheology", "collect_flow", "collect_theory"]


# ----------------------------------------------------------------------------- command line
def cli_pipeline(args, command_error) -> int:
    """``forcespace pipeline``: see :mod:`forcespace.cli`. Bad configuration or an unreachable
    scheduler → ``command_error`` (a one-line message, exit code 1); Ctrl-C → exit code 130."""
    import sys

    try:
        cfg = load_config(args.config, preset=args.preset)
    except ConfigError as e:
        raise command_error(str(e)) from None
    est = estimate_cost(cfg)
    if args.workers:
        est["workers"] = args.workers
        est["wall_s_local"] = est["total_cpu_s"] / args.workers
    print(f"forcespace pipeline: {cfg['study']['name']} ({cfg.source}); {len(cfg.points) if not cfg['input']['file'] else 'imported'} points "
          f"φ = {cfg.phi}, σ = {cfg.sigma} σ0 → {args.out}")
    print(format_cost(est))
    for k, v in stage_availability(default_stages(imported=bool(cfg["input"]["file"]))).items():
        print(f"  stage {k:<10} {'ready' if v is None else 'UNAVAILABLE: ' + v}")
    sys.stdout.flush()
    try:
        rep = run_pipeline(cfg, args.out, scheduler=args.scheduler, workers=args.workers,
                           plots=False if args.no_plots else None, progress=True,
                           log=lambda m: print(f"  {m}", file=sys.stderr))
    except PipelineError as e:
        raise command_error(str(e)) from None
    print("per-stage results (points):")
    for stage, c in rep.counts().items():
        print(f"  {stage:<10} " + ", ".join(f"{n} {k}" for k, n in sorted(c.items())))
    failed = [(p, st, r.get("reason", "")) for p, ss in rep.statuses.items() for st, r in ss.items()
              if r["status"] == "failed"]
    for p, st, why in failed[:10]:
        print(f"  failed: {p} {st}: {why}")
    print(f"study file: {rep.study_file}")
    if rep.figures:
        print(f"figures: {len(rep.figures)} in {Path(rep.figures[0]).parent}")
    if rep.interrupted:
        print("interrupted: rerun the same command to resume", file=sys.stderr)
        return 130
    return 0


__all__ += ["cli_pipeline"]
