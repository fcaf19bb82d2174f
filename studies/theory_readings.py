"""The decisive table of issue 22 for each reading of the supplement: on every point of the
shipped study (``forcespace.reference_study()``), for the readings

* ``today``: every interacting pair tiled (``edges="all"``), V2 = −ln g2 of all vertex pairs;
* ``(a)``: contact + repulsion edges only (``edges="contact+repulsion"``), g2 of all pairs;
* ``(b)``: every pair tiled, V2 from the **non-bonded** pairs (``g2(pairs="non-bonded")``)
  with the range ``--range-b`` (3 <|f|>, the controlled potential's);
* ``(a)+(b)``: both,

μ_sim, μ_tiling, μ_null (the ideal gas at the leave-one-out ρ*), the spinodal ρ_v·B at the
data's density (``forcespace.spinodal.diagnose``) and **the paper's route** on the paper's grid
μ ∈ [0.15, 0.85] with the potential's full range (``forcespace.forcebox.paper_mu_grid``: the box
grown, N_v scaled to the data's density ρ_v), Eq. 28 at that N_v, F(μ) at **one pressure for
the study by leave-one-out** (``forcespace.freeenergy.loo_pressure_route``, at the tilings' μ),
its verdict (``forcespace.verdict.paper_verdict``: (p1) interior minimum, (p2) finite data
energies, (p3) ≥ 10 configurations behind Eq. 28). The controlled route is not rerun here (its
cost: ≈ 5 min per point and reading); its standing verdict is in docs/theory-validation.md.

    nice -n 15 python studies/theory_readings.py [--out runs-readings] [--snapshots 10] \\
        [--n-mc 300] [--n-mu 15] [--n-boot 50] [--threads 2] [--doc docs/theory-validation.md]
    python studies/theory_readings.py --smoke     # 3 points, two readings, tiny sizes (CI)

Per-point work is cached in ``OUT/<today|a|b|a+b>/<point>.json``; the study part (null model, LOO
pressure, verdicts, the table) is redone every call and written between the ``readings``
markers of ``--doc``.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import _smoke
import numpy as np

READINGS = {
    "today": ("all", "all"),
    "(a)": ("contact+repulsion", "all"),
    "(b)": ("all", "non-bonded"),
    "(a)+(b)": ("contact+repulsion", "non-bonded"),
}
#: cache directory of each reading under ``--out``.
DIRS = {"today": "today", "(a)": "a", "(b)": "b", "(a)+(b)": "a+b"}
BEGIN, END = "<!-- readings:begin -->", "<!-- readings:end -->"


def _log(*a):
    print(time.strftime("%H:%M:%S"), *a, flush=True)


def point_record(study, phi, sig, edges, pairs, args, seed):
    """Per-point, per-reading work: tilings, g2, potential, spinodal, Eq. 28 on the paper's grid."""
    from forcespace.cell import smallest_width
    from forcespace.correlation import g2
    from forcespace.forcebox import box_area, paper_mu_grid
    from forcespace.potential import PairPotential
    from forcespace.spinodal import diagnose
    from forcespace.theory import DataEnergy, PaperRoute
    from forcespace.tiling import tile

    snaps = study.snapshots(phi, sig)
    pick = np.unique(np.linspace(0, len(snaps) - 1, min(args.snapshots, len(snaps))).round().astype(int))
    tilings = []
    for i in pick:
        try:
            tilings.append(tile(snaps[i], edges=edges))
        except ValueError as e:
            _log(f"  snapshot {i} not tiled: {e}")
    rec = {"n_tilings": len(tilings), "edges": edges, "pairs": pairs}
    rho = np.array([t.rho_v for t in tilings])
    rec.update(
        mu_tiling=float(np.mean([t.mu for t in tilings])),
        mu_tiling_err=float(np.std([t.mu for t in tilings], ddof=1) / np.sqrt(len(tilings))),
        n_vertices=float(np.mean([t.n_vertices for t in tilings])),
        sigma_F=float(np.mean([t.sigma for t in tilings])),
        rho_v=float(rho.mean()),
        rho_v_err=float(rho.std(ddof=1) / np.sqrt(len(rho))),
    )
    reach = min(smallest_width(t.gamma) for t in tilings) / (2 * np.sqrt(2))
    cart = g2(tilings, grid="cartesian", h_max=float(min(10.0, 0.999 * reach)), bins=40, pairs=pairs)
    rng = args.range_b if pairs == "non-bonded" else (args.range_all or None)
    pot = PairPotential.from_g2(cart, compile=True, range=rng)
    rec["range"] = float(pot.range)
    sp = diagnose(pot, rec["rho_v"], rec["rho_v_err"], g2=cart, n_boot=args.n_boot, seed=seed)
    rec["spinodal"] = sp.as_dict()
    mus, sigma = paper_mu_grid(pot.range, rec["sigma_F"], args.n_mu)
    nv = int(round(rec["rho_v"] * float(box_area(rec["mu_tiling"], sigma))))
    rec.update(mu_grid=mus.tolist(), sigma_box=sigma, n_vertices_eq28=nv)
    t0 = time.time()
    # ε by Eq. 28 and its diagnostics only: the pressure is the study's leave-one-out one (study_rows).
    sc = PaperRoute(nv, n_mc=args.n_mc, seed=seed, threads=args.threads).compute(pot, mus, sigma, None)
    rec.update(
        eps=sc.epsilon.tolist(),
        eq28_gap=sc.eq28_gap.tolist(),
        sd_U=sc.sd_energy.tolist(),
        n_mc=int(sc.energies.shape[1]),
        eq28_seconds=time.time() - t0,
    )
    rec["data_energy_max"] = DataEnergy(nonbonded=pairs == "non-bonded").compute(pot, tilings).max
    return rec


def study_rows(recs, summaries):
    """The study-level part for one reading: null model, LOO pressure route, verdicts."""
    from forcespace.forcebox import box_area
    from forcespace.freeenergy import loo_pressure_route
    from forcespace.spinodal import Spinodal
    from forcespace.theory import NullModel
    from forcespace.verdict import paper_verdict

    names = list(recs)  # the study's order (φ, then σ)
    r = [recs[n] for n in names]
    null = NullModel().compute([x["rho_v"] for x in r], [x["n_vertices"] for x in r], [x["sigma_F"] for x in r])
    pts = [
        dict(
            mus=np.asarray(x["mu_grid"]),
            eps=np.asarray(x["eps"]),
            n_vertices=x["n_vertices_eq28"],
            sigma=x["sigma_box"],
            mu_target=x["mu_tiling"],
        )
        for x in r
    ]
    loo = loo_pressure_route(pts)
    rows = []
    for k, (n, x) in enumerate(zip(names, r)):
        sp = Spinodal(**{kk: x["spinodal"][kk] for kk in Spinodal.__dataclass_fields__ if kk in x["spinodal"]})
        summ = {
            "free_energy_route": "done" if np.isfinite(loo["pressure_loo"][k]) else "no leave-one-out pressure",
            "mu_F_min": float(loo["mu"][k]),
            "mu_F_at_grid_edge": bool(loo["at_edge"][k]),
            "data_energy_max": x["data_energy_max"],
            "eq28_gap": x["eq28_gap"],
            "n_mc": x["n_mc"],
        }
        mus = np.asarray(x["mu_grid"])
        pv = paper_verdict(summ, mus, box_area(mus, x["sigma_box"]), n_vertices=x["n_vertices_eq28"], spinodal=sp)
        rows.append(
            {
                "name": n,
                "mu_sim": summaries[n]["mu"],
                "mu_sim_err": summaries[n].get("mu_err"),
                **{kk: x[kk] for kk in ("mu_tiling", "n_vertices", "sigma_F", "rho_v", "range", "n_vertices_eq28")},
                "sigma_box": x["sigma_box"],
                "mu_null": float(null.mu_null[k]),
                "rho_v_B": [x["spinodal"]["rho_v_B"], x["spinodal"]["rho_v_B_err"]],
                "pressure_obs": float(loo["pressure_obs"][k]),
                "pressure_loo": float(loo["pressure_loo"][k]),
                "mu_paper": float(loo["mu"][k]),
                "paper_defined": pv["mu"] is not None,
                "paper_failed": [f.split(")")[0] + ")" for f in pv["failed"]],
                "paper_verdict": pv["verdict"],
                "sd_U_mid": x["sd_U"][len(mus) // 2],
                "n_eff_min": float(np.exp(np.min(x["eq28_gap"]))),
            }
        )
    return rows


def predicts(rows) -> dict:
    """The criterion of issue 22: interior minima (a defined μ) with |μ − μ_sim| < 0.03 at ≥ 70 %
    of the points and an rms below the null model's."""
    mu = np.array([r["mu_paper"] if r["paper_defined"] else np.nan for r in rows])
    sim = np.array([r["mu_sim"] for r in rows])
    null = np.array([r["mu_null"] for r in rows])
    ok = np.isfinite(mu)
    close = ok & (np.abs(mu - sim) < 0.03)
    rms = float(np.sqrt(np.mean((mu[ok] - sim[ok]) ** 2))) if ok.any() else float("nan")
    rms_null = float(np.sqrt(np.nanmean((null - sim) ** 2)))
    # beside the criterion: the uncontrolled F-minimum (whatever its verdict) and the null
    # model against μ_sim and against the tilings' own μ (what the theory models)
    fmin = np.array([r["mu_paper"] for r in rows])
    til = np.array([r["mu_tiling"] for r in rows])

    def _rms(a, b):
        ok = np.isfinite(a) & np.isfinite(b)
        return float(np.sqrt(np.mean((a[ok] - b[ok]) ** 2))) if ok.any() else float("nan")

    extra = {
        "rms_fmin_sim": _rms(fmin, sim),
        "rms_fmin_tiling": _rms(fmin, til),
        "rms_null_tiling": _rms(null, til),
        "interior": int(sum(not r["paper_failed"] or "(p1)" not in r["paper_failed"] for r in rows)),
    }
    return {
        **extra,
        "defined": int(ok.sum()),
        "close": int(close.sum()),
        "n": len(rows),
        "rms": rms,
        "rms_null": rms_null,
        "predicts": bool(close.sum() >= 0.7 * len(rows) and ok.any() and rms < rms_null),
    }


def _name(p, s):
    return f"({p:g}, {s:g}σ0)"


def markdown(all_rows, settings):
    out = [
        "| reading | point | N_v | σ_F | μ_sim | μ_tiling | μ_null | ρ_v·B | paper's route (LOO Π; grid [0.15, 0.85]) |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    verdicts = []
    for reading, rows in all_rows.items():
        for r in rows:
            b, be = r["rho_v_B"]
            if r["paper_defined"]:
                paper = f"{r['mu_paper']:.3f}"
            else:
                paper = f"undefined: {', '.join(r['paper_failed'])} (F-min {r['mu_paper']:.3f})"
            out.append(
                f"| {reading} | {r['name']} | {r['n_vertices']:.0f} | {r['sigma_F']:.2f} | {r['mu_sim']:.3f} | "
                f"{r['mu_tiling']:.3f} | {r['mu_null']:.3f} | {b:.1f} ± {be:.1f} | {paper} |"
            )
        v = predicts(rows)
        b = [r["rho_v_B"][0] for r in rows]
        verdicts.append(
            f"- **{reading}**: paper's route defined at {v['defined']}/{v['n']} points, within 0.03 of μ_sim at "
            f"{v['close']}/{v['n']}; F has an interior minimum at {v['interior']}/{v['n']}, the uncontrolled "
            f"F-minimum's rms against μ_sim {v['rms_fmin_sim']:.3f}, against μ_tiling {v['rms_fmin_tiling']:.3f}; "
            f"rms(μ_null − μ_sim) = {v['rms_null']:.3f}, against μ_tiling {v['rms_null_tiling']:.3f}; ρ_v·B > 1 at "
            f"{sum(x > 1 for x in b)}/{len(b)} points ({min(b):.1f}–{max(b):.1f}): "
            + ("**predicts**" if v["predicts"] else "no prediction")
        )
    return "\n".join(out) + "\n\n" + "\n".join(verdicts) + "\n\n" + settings + "\n"


def main(argv=None):
    import forcespace

    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", default="runs-readings")
    ap.add_argument("--doc", default="docs/theory-validation.md")
    ap.add_argument("--snapshots", type=int, default=10)
    ap.add_argument("--n-mc", type=int, default=300)
    ap.add_argument("--n-mu", type=int, default=15)
    ap.add_argument("--n-boot", type=int, default=50)
    ap.add_argument("--range-b", type=float, default=3.0, help="range of the non-bonded potential (<|f|>)")
    ap.add_argument(
        "--range-all",
        type=float,
        default=0.0,
        help="range of the all-pair potential (<|f|>; 0: the table's reach, 5–6 here: N_v(Eq. 28) ∝ range²)",
    )
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--readings", default=",".join(READINGS))
    ap.add_argument("--smoke", action="store_true", help="3 points, two readings, tiny sizes, a temporary --out and --doc (CI)")
    args = ap.parse_args(argv)
    if args.smoke:
        w = _smoke.workdir()
        args.out, args.doc, args.readings = str(w / "readings"), str(w / "theory-validation.md"), "today,(b)"
        args.snapshots, args.n_mc, args.n_mu, args.n_boot, args.threads, args.range_all = 2, 10, 5, 2, 1, 3.0
        Path(args.doc).write_text("# a copy of the doc's markers\n")
    study = forcespace.reference_study()
    # points with a steady state to tile: a point that shear-jammed before its transient ended
    # has no snapshot (the theory has nothing to read there)
    points = [(p, s) for p, s in study.points if len(study.snapshots(p, s)) > 0]
    points = points[:3] if args.smoke else points
    skipped = [(p, s) for p, s in study.points if (p, s) not in points]
    if skipped:
        _log("no snapshot (jammed before the steady state): " + ", ".join(_name(p, s) for p, s in skipped))
    summaries = {_name(p, s): study.summary(p, s) for p, s in points}
    all_rows = {}
    for reading in args.readings.split(","):
        edges, pairs = READINGS[reading]
        d = Path(args.out) / DIRS[reading]
        d.mkdir(parents=True, exist_ok=True)
        recs = {}
        for k, (p, s) in enumerate(points):
            f = d / f"phi{p:g}_sigma{s:g}.json"
            if f.exists():
                recs[_name(p, s)] = json.loads(f.read_text())
                continue
            t0 = time.time()
            rec = point_record(study, p, s, edges, pairs, args, seed=1000 + k)
            rec["seconds"] = time.time() - t0
            f.write_text(json.dumps(rec))
            recs[_name(p, s)] = rec
            sp = rec["spinodal"]
            _log(
                f"{reading} {_name(p, s)}: N_v {rec['n_vertices']:.0f} sigma_F {rec['sigma_F']:.2f} "
                f"rho_v*B {sp['rho_v_B']:.2f} range {rec['range']:.2f} box sigma {rec['sigma_box']:.1f} "
                f"N_v(eq28) {rec['n_vertices_eq28']} ({rec['seconds']:.0f} s)"
            )
        all_rows[reading] = study_rows(recs, summaries)
    reach = f"{args.range_all:g}" if args.range_all else "the table's reach"
    settings = (
        f"Settings: {args.snapshots} steady-state snapshots per point (evenly spaced), Cartesian g2 of 40×40 bins "
        f"on |h| ≤ min(10, 0.999·reach), V2 = −ln g2 with Eqs. 22–23 (h_HC = 0.02, h_CO = 10), range: {reach} "
        f"(all pairs) or {args.range_b:g} (non-bonded); ρ_v·B with {args.n_boot} bootstrap resamples; Eq. 28 "
        f"with N_MC = {args.n_mc} on {args.n_mu} μ in [0.15, 0.85] at the data's ρ_v in the smallest box that holds "
        "the range at μ = 0.85 (N_v(Eq. 28) = ρ_v A(μ_tiling)), directly at that N_v (no Eq. 27 extrapolation); "
        "one pressure for the study by leave-one-out (Π at which each other point's F is stationary at its "
        "μ_tiling, averaged)."
    )
    (Path(args.out) / "table.json").write_text(json.dumps(all_rows, indent=1, default=float))
    text = markdown(all_rows, settings)
    p = Path(args.doc)
    body = p.read_text()
    if BEGIN not in body:
        body += f"\n{BEGIN}\n{END}\n"
    a, b = body.index(BEGIN) + len(BEGIN), body.index(END)
    stamp = time.strftime("%Y-%m-%d %H:%M")
    p.write_text(body[:a] + f"\n<!-- generated by studies/theory_readings.py, {stamp} -->\n" + text + body[b:])
    print(text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
