"""The decisive table of issue 17: on every finished point of the reference study (and the LF_DEM
sample), μ_sim, μ_tiling, the null model μ_null (leave-one-out ρ*), the paper's route with its
diagnostics (uncontrolled) and the controlled route (or ``undefined`` and why), with errors.

    python studies/theory_validation.py [--points reference|STUDY.h5|DIR] [--lfdem tests/data/lfdem] \\
        [--out runs-theory] [--doc docs/theory-validation.md] [--threads 2] [--quick]
    python studies/theory_validation.py --readings [options of studies/theory_readings.py]
    python studies/theory_validation.py --smoke     # the LF_DEM sample and one point, tiny sizes (CI)

``--points``: ``reference`` (the default) is the study shipped with the package
(``forcespace.reference_study()``, every point of it); a results file uses every finished
point in it; a directory of full runs (one point per ``*.h5``, e.g. the reference preset's
``points/``) every finished one.

Resumable and incremental: each point's per-point work (tilings, the paper's route, the
inversion, Π_obs) is cached as ``OUT/points/<name>.json`` and only new points are computed;
the study-level part (leave-one-out ρ* and Π*, the NPT chains at Π*, criteria, the table) is
redone every call. The table is written between the markers of ``--doc`` (so rerunning when
more points land regenerates it) and as ``OUT/table.json``; figures go to ``OUT/figures``.
Every number comes from ``forcespace.controlled`` (the per-point fit, the leave-one-out null model
and prediction: the same functions the pipeline's theory stage and verdict use) and
``forcespace.freeenergy``.
"""

from __future__ import annotations

import argparse
import json
import shutil
import sys
import time
from pathlib import Path

import _smoke
import numpy as np

BEGIN, END = "<!-- table:begin -->", "<!-- table:end -->"


def _log(*a):
    print(time.strftime("%H:%M:%S"), *a, flush=True)


# ----------------------------------------------------------------------------- inputs
def _finished(g, io):
    return "simulation" in g and io.read_attrs(g["simulation"]).get("outcome") == "finished"


def reference_points(source, cache):
    """Finished points of a study: (name, phi, sigma, path). ``source``: "reference" (the
    shipped study, ``forcespace.reference_study()``), a results file (its points, read in
    place), or a directory of one-point runs (each copied into ``cache`` first, as they may be
    written while we read)."""
    from forcespace import io

    out = []
    if source == "reference" or Path(source).is_file():
        if source == "reference":
            import forcespace

            path = forcespace.reference_study().path
        else:
            path = Path(source)
        with io.open_results(path, "r") as f:
            for phi, sig in sorted(io.list_points(f)):
                if _finished(io.point_group(f, phi, sig), io):
                    out.append((io.point_name(phi, sig), float(phi), float(sig), path))
        return out
    for p in sorted(Path(source).glob("*.h5")):
        try:
            with io.open_results(p, "r") as f:
                pts = io.list_points(f)
                if len(pts) != 1:
                    continue
                phi, sig = pts[0]
                if not _finished(io.point_group(f, phi, sig), io):
                    continue
        except Exception as e:  # a file being written: skip this call
            _log(f"skip {p.name}: {e}")
            continue
        dst = Path(cache) / p.name
        if not dst.exists() or dst.stat().st_mtime < p.stat().st_mtime:
            shutil.copy2(p, dst)
        out.append((p.stem, float(phi), float(sig), dst))
    return out


def load_point(kind, src, phi, sig, edges="all"):
    """(tilings, mu_sim, mu_sim_err, viscosity, viscosity_err) of one point; ``edges`` is the
    tiling's edge set (``forcespace.tiling.tile``)."""
    from forcespace import io, store
    from forcespace.tiling import tile

    if kind == "lfdem":
        import forcespace as fs

        run = fs.read_lfdem(src)
        tilings = [tile(s, edges=edges) for s in run.snapshots]
        ms = [t.mu_stress for t in tilings]
        return tilings, float(np.mean(ms)), float(np.std(ms) / np.sqrt(len(ms))), float("nan"), float("nan")
    with io.open_results(src, "r") as f:
        g = io.point_group(f, phi, sig)
        summ = store.read_summary(g)
        snaps = store.steady_snapshots(g, float(summ.get("transient", 3.5)))
    tilings = []
    for _, s in snaps:
        try:
            tilings.append(tile(s, edges=edges))
        except ValueError as e:
            _log(f"  a snapshot could not be tiled: {e}")
    return (
        tilings,
        float(summ["mu"]),
        float(summ.get("mu_err", np.nan)),
        float(summ.get("viscosity", np.nan)),
        float(summ.get("viscosity_err", np.nan)),
    )


# ----------------------------------------------------------------------------- per point
def paper_route(tilings, args, seed):
    """The paper's route verbatim (uncontrolled) and its diagnostics."""
    from forcespace import controlled as C
    from forcespace.cell import smallest_width
    from forcespace.correlation import g2, radial_g2
    from forcespace.fitting import fit_g2
    from forcespace.forcebox import box_area
    from forcespace.potential import PairPotential
    from forcespace.theory import DataEnergy, PaperRoute, mu_within_range
    from forcespace.vertexgas import VertexGas

    sig = float(np.mean([t.sigma for t in tilings]))
    mu_obs = float(np.mean([t.mu for t in tilings]))
    nv = int(round(np.mean([t.n_vertices for t in tilings])))
    a_obs = float(np.mean([t.area for t in tilings]))
    reach = min(smallest_width(t.gamma) for t in tilings) / (2 * np.sqrt(2))
    cart = g2(tilings, grid="cartesian", h_max=float(min(10.0, 0.999 * reach)), bins=40)
    pot = PairPotential.from_g2(cart, compile=True)
    fit = fit_g2(radial_g2(tilings, h_max=min(2.0, reach), bins=40), h_max=1.0)
    xi = float(fit.summary()["xi"])
    out = {"sigma_F": sig, "mu_obs": mu_obs, "n_vertices": nv, "area_obs": a_obs, "xi": xi, "range": float(pot.range)}
    # The spinodal diagnosis at the data's density (forcespace.spinodal, as the pipeline's potential stage).
    from forcespace.spinodal import diagnose

    rho = np.array([t.rho_v for t in tilings])
    out["spinodal"] = diagnose(
        pot, float(rho.mean()), float(rho.std(ddof=1) / np.sqrt(len(rho))), g2=cart, n_boot=100, seed=seed
    ).as_dict()
    # f_p* = 1/A_obs (spec §4 verbatim: circular, see the findings).
    if args.paper_route == "skip":
        out["route"] = "skipped (--paper-route skip: the readings table has the paper's route)"
        return out, pot, xi
    pressure = 1.0 / a_obs
    grid = np.linspace(mu_obs - 0.15, mu_obs + 0.15, 11)
    grid = mu_within_range([m for m in grid if 0.05 < m < 0.95], sig, pot.range)
    out["mu_grid"] = grid.tolist()
    if len(grid) < 3:
        out["route"] = f"not computable: fewer than 3 mu of the grid fit the range {pot.range:.2f}"
        return out, pot, xi
    nvs = [64, 128, 256, 512, nv]
    scans, direct = {}, None
    for n in nvs:
        n_mc = args.n_mc if n >= 512 else 2 * args.n_mc
        sc = PaperRoute(n, n_mc=n_mc, seed=seed, threads=args.threads, error_draws=0)
        sc.compute(pot, grid, sig, pressure)
        u = sc.energies
        scans[n] = {
            "eps": sc.epsilon.tolist(),
            "err": sc.epsilon_err.tolist(),
            "sd_U": sc.sd_energy.tolist(),
            "min_U_plus_ln_NMC_gap": sc.eq28_gap.tolist(),
            "n_mc": int(u.shape[1]),
            "convergence_n_mc": np.asarray(sc.convergence[0]).tolist(),
            "convergence_eps": np.asarray(sc.convergence[1]).tolist(),
            "U_series_mid": u[len(grid) // 2, :500].tolist(),
        }
        direct = sc if n == nv else direct
        _log(
            f"  eq28 N_v = {n}: eps at mu_obs-ish {sc.epsilon[len(grid) // 2]:.3g}, sd U {sc.sd_energy[len(grid) // 2]:.3g}"
        )
    out["scans"] = {str(k): v for k, v in scans.items()}
    e = np.array([scans[n]["eps"] for n in nvs[:4]])
    # Local exponent d ln|eps| / d ln N_v between successive N_v (mean over the grid).
    with np.errstate(divide="ignore", invalid="ignore"):
        p = np.diff(np.log(np.abs(e)), axis=0) / np.diff(np.log(nvs[:4]))[:, None]
    out["local_exponent"] = np.nanmean(p, axis=1).tolist()
    # Eq. 27 verbatim: eps(N_v data) = N_v^3 * mean(eps/N_v^3 over 256 and 512).
    e27 = nv**3 * np.mean([np.asarray(scans[n]["eps"]) / n**3 for n in (256, 512)], axis=0)
    eq27 = PaperRoute(nv, error_draws=0).compute(pot, grid, sig, pressure, epsilon=e27)
    out["routes"] = {
        label: {"mu": r.mu_min, "F": r.free_energy.tolist(), "at_edge": r.at_grid_edge}
        for label, r in (("eq27", eq27), ("direct", direct))
    }
    # The data's configurations under this potential (every pair: the paper's gas has no bonds).
    out["data_energy"] = DataEnergy(nonbonded=False).compute(pot, tilings).energies.tolist()
    # The Monte Carlo's g2 against the data's (total g2, as the supplement compares): NVT at
    # mu_obs, steps of 0.01 (the supplement's variance 1e-4).
    basis = C.PolarBasis()
    r_edges = C.R_EDGES
    dat = C.configuration_structure(basis, [(t.heights, t.gamma) for t in tilings], r_edges)
    vg = VertexGas(pot, mu_obs, nv, sigma_box=sig, box_every=0, step=0.01, seed=seed, threads=args.threads)
    tr = vg.run(args.paper_sweeps, sample_every=10, snapshot_every=max(args.paper_sweeps // 20, 1), progress=False)
    mc = C.configuration_structure(basis, [(h, vg.gamma) for h in tr.snapshots], r_edges)
    out["mc_g2_chi2"] = C.g2_chi2(mc, dat, 2 * xi)
    sel = r_edges[:-1] < 0.25
    out["g2_small_data"] = float(dat.g2.mean(axis=0)[sel].mean())
    out["g2_small_mc"] = float(mc.g2.mean(axis=0)[sel].mean())
    out["mc_energy_first_last"] = [float(tr.energy[0]), float(tr.energy[-1])]
    out["route"] = "done"
    out["box_area_check"] = float(box_area(mu_obs, sig))
    return out, pot, xi


def controlled_point(tilings, xi, args, seed):
    """Per-point part of the controlled route (:class:`forcespace.theory.ControlledFit`)."""
    from forcespace.theory import ControlledFit

    return ControlledFit(
        n_iter=args.imc_iter,
        n_sweeps=args.imc_sweeps,
        seed=seed,
        progress=lambda i, h: _log(f"  IMC {i}: rms {h['rms']:.2f} chi2 {h['chi2']:.2f} <U> {h['energy']:.4g}"),
    ).compute(tilings, xi).fit


def point_record(kind, src, phi, sig, args):
    tilings, mu_sim, mu_sim_err, eta, eta_err = load_point(kind, src, phi, sig, args.edges)
    if len(tilings) < 2:
        raise RuntimeError("fewer than 2 tilings")
    seed = int(abs(hash((round(phi, 4), round(sig, 4)))) % 2**31)
    rec = {
        "kind": kind,
        "edges": args.edges,
        "phi": phi,
        "sigma": sig,
        "n_tilings": len(tilings),
        "mu_sim": mu_sim,
        "mu_sim_err": mu_sim_err,
        "viscosity": eta,
        "viscosity_err": eta_err,
        "mu_tiling": float(np.mean([t.mu for t in tilings])),
        "mu_tiling_err": float(np.std([t.mu for t in tilings], ddof=1) / np.sqrt(len(tilings))),
        "n_vertices": float(np.mean([t.n_vertices for t in tilings])),
        "sigma_F": float(np.mean([t.sigma for t in tilings])),
        "rho_v": float(np.mean([t.rho_v for t in tilings])),
        "area": float(np.mean([t.area for t in tilings])),
    }
    t0 = time.time()
    paper, _, xi = paper_route(tilings, args, seed)
    rec["paper"] = paper
    rec["paper_seconds"] = time.time() - t0
    _log(f"  paper route {rec['paper_seconds']:.0f} s")
    rec["controlled"] = controlled_point(tilings, xi, args, seed)
    return rec


# ----------------------------------------------------------------------------- study level
def study(records, args):
    """Leave-one-out ρ* and Π*, NPT chains at Π* from three starts, the criteria."""
    from forcespace.theory import ControlledPrediction, NullModel

    names = sorted(records)
    rho = np.array([records[n]["rho_v"] for n in names])
    null = NullModel().compute(rho, [records[n]["n_vertices"] for n in names], [records[n]["sigma_F"] for n in names])
    # NPT at Π*_{-k} from three starts (criterion i), the chains of a point in parallel threads.
    fits = {
        k: {
            "mu_obs": records[n]["mu_tiling"],
            "sigma_F": records[n]["sigma_F"],
            "n_vertices": int(round(records[n]["n_vertices"])),
            **records[n]["controlled"],
        }
        for k, n in enumerate(names)
    }
    pred = ControlledPrediction(n_equil=args.npt_equil, n_sweeps=args.npt_sweeps, seed=7)
    pred.compute(fits, mu_start={k: records[n]["mu_tiling"] for k, n in enumerate(names)})
    rows = []
    for k, n in enumerate(names):
        r = records[n]
        row = {"name": n, "phi": r["phi"], "sigma": r["sigma"], "kind": r["kind"]}
        row.update(
            {
                key: r[key]
                for key in (
                    "mu_sim",
                    "mu_sim_err",
                    "mu_tiling",
                    "mu_tiling_err",
                    "n_vertices",
                    "sigma_F",
                    "rho_v",
                    "viscosity",
                )
            }
        )
        row["rho_star_loo"] = float(null.rho_star[k])
        row["mu_null"] = float(null.mu_null[k])
        if np.isfinite(null.mu_null_err[k]):
            row["mu_null_err"] = float(null.mu_null_err[k])
        p = r["paper"]
        sp = p.get("spinodal")
        row["rho_v_B"] = None if sp is None else [sp["rho_v_B"], sp["rho_v_B_err"]]
        row["paper"] = {
            "mu_eq27": p.get("routes", {}).get("eq27", {}).get("mu"),
            "mu_direct": p.get("routes", {}).get("direct", {}).get("mu"),
            "at_edge": p.get("routes", {}).get("eq27", {}).get("at_edge"),
            "route": p.get("route"),
        }
        if p.get("route") == "done":
            nv = str(p["n_vertices"])
            mid = len(p["mu_grid"]) // 2
            row["paper"].update(
                {
                    "sd_U": p["scans"][nv]["sd_U"][mid],
                    "gap_minU": p["scans"][nv]["min_U_plus_ln_NMC_gap"][mid],
                    "local_exponent": p["local_exponent"],
                    "data_energy_max": float(np.max(p["data_energy"])),
                    "mc_g2_chi2": p["mc_g2_chi2"],
                    "g2_small": [p["g2_small_data"], p["g2_small_mc"]],
                    "n_mc": p["scans"][nv]["n_mc"],
                }
            )
        c = r["controlled"]
        row["pressure_obs"] = c["pressure_obs"]["pressure"]
        row["pressure_ideal"] = c["pressure_obs"]["ideal"]
        row["pressure_loo"] = pred.pressure_loo[k]
        row["chi2_ii"] = c["chi2_ii"]
        row["wall"] = c["wall"]
        pred_k = pred.predictions[k]
        row["criteria"] = {"failed": pred_k["failed"], **pred_k.get("criteria", {})}
        row["mu_controlled"] = pred_k["mu"]
        row["mu_controlled_err"] = pred_k.get("mu_err")
        if "starts" in pred_k:
            row["starts"] = pred_k["starts"]
            _log(f"{n}: starts {[round(s['mu'], 3) for s in pred_k['starts']]} failed {pred_k['failed']}")
        rows.append(row)
    return rows


def _f(x, e=None, d=3):
    if x is None or (isinstance(x, float) and not np.isfinite(x)):
        return "—"
    s = f"{x:.{d}f}"
    return s + (f" ± {e:.{d}f}" if e is not None and np.isfinite(e) else "")


def markdown(rows, failed=None):
    lines = [
        "| point | N_v | σ_F | μ_sim | μ_tiling | μ_null (LOO ρ*) | ρ_v·B | paper: μ (Eq. 27 / direct) | paper diagnostics | Π_obs (ideal N_v/A) | Π*_LOO | controlled μ |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        p = r["paper"]
        if p.get("route") == "done":
            le = ", ".join(f"{v:.2f}" for v in p["local_exponent"])
            diag = (
                f"sd U = {p['sd_U']:.3g}; abs(ε − (min U + ln N_MC)) = {p['gap_minU']:.3f} (N_MC = {p['n_mc']}); "
                f"p(N_v) = {le}; edge: {'yes' if p['at_edge'] else 'no'}; U_data ≤ {p['data_energy_max']:.2g}; "
                f"MC g2 χ²/dof = {p['mc_g2_chi2']:.1f} (g2 on h<0.25: data {p['g2_small'][0]:.1f}, MC {p['g2_small'][1]:.1f})"
            )
            pm = f"{_f(p['mu_eq27'])} / {_f(p['mu_direct'])} (uncontrolled)"
        else:
            diag, pm = str(p.get("route")), "—"
        if r.get("mu_controlled") is not None:
            ctrl = _f(r["mu_controlled"], r.get("mu_controlled_err"))
        else:
            ctrl = "undefined: " + "; ".join(r["criteria"]["failed"])
        lines.append(
            f"| φ = {r['phi']:.2f}, σ = {r['sigma']:g}σ0 ({r['kind']}) | {r['n_vertices']:.0f} | {r['sigma_F']:.2f} | "
            f"{_f(r['mu_sim'], r['mu_sim_err'])} | {_f(r['mu_tiling'], r['mu_tiling_err'])} | "
            f"{_f(r['mu_null'], r.get('mu_null_err'))} (ρ* = {r['rho_star_loo']:.3f}) | "
            f"{_f(*r['rho_v_B'], d=2) if r.get('rho_v_B') else '—'} | {pm} | {diag} | "
            f"{r['pressure_obs']:.3f} ({r['pressure_ideal']:.3f}) | {_f(r['pressure_loo'])} | {ctrl} |"
        )
    mus = np.array([r["mu_sim"] for r in rows])
    nul = np.array([r["mu_null"] for r in rows])
    ok = np.isfinite(nul)
    summary = []
    if ok.any():
        summary.append(
            f"Null model: rms(μ_null − μ_sim) = {np.sqrt(np.mean((nul[ok] - mus[ok]) ** 2)):.3f} over {ok.sum()} points."
        )
    ctrl = [r for r in rows if r.get("mu_controlled") is not None]
    if ctrl:
        d = np.array([r["mu_controlled"] - r["mu_sim"] for r in ctrl])
        summary.append(
            f"Controlled route: defined at {len(ctrl)} of {len(rows)} points, rms(μ − μ_sim) = {np.sqrt(np.mean(d**2)):.3f}."
        )
    else:
        summary.append(f"Controlled route: undefined at all {len(rows)} points (criteria above).")
    pap = [r for r in rows if r["paper"].get("mu_eq27") is not None]
    if pap:
        d = np.array([r["paper"]["mu_eq27"] - r["mu_sim"] for r in pap])
        summary.append(
            f"Paper's route (Eq. 27, uncontrolled): rms(μ − μ_sim) = {np.sqrt(np.mean(d**2)):.3f} over {len(pap)} points."
        )
    if failed:
        summary.append(
            f"Not computable at {len(failed)} more points (the per-point fit raised; the controlled route "
            "is undefined there): " + "; ".join(f"{n}: {why}" for n, why in sorted(failed.items())) + "."
        )
    return "\n".join(lines) + "\n\n" + " ".join(summary) + "\n"


def _markers(edges):
    """The doc's markers of the table of one edge set (the default set keeps the old ones)."""
    if edges == "all":
        return BEGIN, END
    return f"<!-- table-{edges}:begin -->", f"<!-- table-{edges}:end -->"


def write_doc(doc, text, edges="all"):
    begin, end = _markers(edges)
    p = Path(doc)
    body = p.read_text() if p.exists() else ""
    if begin not in body:  # a new table goes at the end of the doc
        body = body.rstrip("\n") + f"\n\n{begin}\n{end}\n"
    a, b = body.index(begin) + len(begin), body.index(end)
    stamp = time.strftime("%Y-%m-%d %H:%M")
    p.write_text(body[:a] + f"\n<!-- generated by studies/theory_validation.py, {stamp} -->\n" + text + body[b:])


def main(argv=None):
    argv = sys.argv[1:] if argv is None else list(argv)
    if argv[:1] == ["--readings"]:  # issue 22: the table per reading of the supplement
        sys.path.insert(0, str(Path(__file__).resolve().parent))
        import theory_readings

        return theory_readings.main(argv[1:])
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument(
        "--points",
        default="reference",
        help="'reference' (default: the shipped study, forcespace.reference_study()), a study file, "
        "or a directory of one-point runs",
    )
    ap.add_argument("--lfdem", default="tests/data/lfdem")
    ap.add_argument("--out", default="runs-theory")
    ap.add_argument("--doc", default="docs/theory-validation.md")
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--n-mc", type=int, default=1000)
    ap.add_argument("--paper-sweeps", type=int, default=300)
    ap.add_argument("--imc-iter", type=int, default=8)
    ap.add_argument("--imc-sweeps", type=int, default=1000)
    ap.add_argument("--npt-equil", type=int, default=1500)
    ap.add_argument("--npt-sweeps", type=int, default=3000)
    ap.add_argument("--max-points", type=int, default=0, help="compute at most this many new points this call")
    ap.add_argument("--table-only", action="store_true", help="no new point: the table from the cached ones")
    ap.add_argument(
        "--markdown-only",
        action="store_true",
        help="only rewrite the doc's table from OUT/table*.json (the last call's rows; no chain rerun)",
    )
    ap.add_argument(
        "--edges",
        default="all",
        choices=["all", "contact+repulsion"],
        help="the tilings' edge set (forcespace.tiling.tile): every interacting pair (default) or reading (a) "
        "of issue 22; its points are cached in OUT/points-<edges>/ and its table has markers of its own",
    )
    ap.add_argument(
        "--paper-route",
        default="full",
        choices=["full", "skip"],
        help="skip: per point only ξ, the spinodal and the controlled route (the paper's route of every "
        "reading is in the readings table, studies/theory_readings.py)",
    )
    ap.add_argument("--smoke", action="store_true", help="the LF_DEM sample and one study point at tiny sizes, a temporary --out and --doc (CI)")
    args = ap.parse_args(argv)
    if args.smoke:
        w = _smoke.workdir()
        args.out, args.doc, args.max_points, args.threads = str(w / "theory"), str(w / "theory-validation.md"), 2, 1
        args.lfdem = str(Path(__file__).resolve().parent.parent / "tests" / "data" / "lfdem")
        args.n_mc, args.paper_sweeps, args.imc_iter, args.imc_sweeps, args.npt_equil, args.npt_sweeps = 10, 20, 0, 40, 10, 20
    out = Path(args.out)
    pdir = out / ("points" if args.edges == "all" else f"points-{args.edges}")
    pdir.mkdir(parents=True, exist_ok=True)
    (out / "cache").mkdir(parents=True, exist_ok=True)
    todo = [("lfdem_phi0.78_sigma10", "lfdem", args.lfdem, 0.78, 10.0)] if args.lfdem else []
    todo += [(n, "reference", p, phi, s) for n, phi, s, p in reference_points(args.points, out / "cache")]
    _log(f"{len(todo)} points ({args.points!r} and the LF_DEM sample)")
    tname = "table.json" if args.edges == "all" else f"table-{args.edges}.json"
    if args.markdown_only:  # the doc's table from the last call's rows, nothing recomputed
        saved = json.loads((out / tname).read_text())
        rows, failed = (saved["rows"], saved["failed"]) if isinstance(saved, dict) else (saved, {})
        write_doc(args.doc, markdown(rows, failed), args.edges)
        return 0
    records, new, failed = {}, 0, {}
    for name, kind, src, phi, sig in todo:
        f = pdir / f"{name}.json"
        if f.exists():
            records[name] = json.loads(f.read_text())
            continue
        if args.table_only or (args.max_points and new >= args.max_points):
            continue
        _log(f"point {name}")
        try:
            rec = point_record(kind, src, phi, sig, args)
        except Exception as e:  # recorded, not hidden: the table says why
            _log(f"  failed: {e!r}")
            failed[name] = f"{type(e).__name__}: {e}"
            continue
        f.write_text(json.dumps(rec))
        records[name] = rec
        new += 1
    if not records:
        _log("no point")
        return 1
    rows = study(records, args)
    (out / tname).write_text(json.dumps({"rows": rows, "failed": failed}, indent=1, default=float))
    write_doc(args.doc, markdown(rows, failed), args.edges)
    _log(f"table: {len(rows)} points -> {args.doc}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
