"""Force space in the supplement's unit (issue 31): at a point of the shipped N = 500 study and
of ``data/n2000``, the tilings in ``force_unit="supplement"`` (σ_xy·L_2000/15: Γyy = 15·√(N/2000))
and ⟨|f|⟩, N_v and Γyy, the Eq. 18 fit (ring average over each bin, :func:`forcespace.fitting.fit_g2`)
on bins of 0.02, 0.01 and 0.005 (halved twice) beside the bin-centre fit, and the Monte Carlo
box of each ``[montecarlo] box`` at every N = 2000 point against the potential's range.

    python studies/supplement_units.py fit --phi 0.76 --sigma 10 --jackknife   # H, ξ, I at both N
    python studies/supplement_units.py boxes                             # the four N = 2000 points
    python studies/supplement_units.py pipeline --box data               # the Monte Carlo there
    python studies/supplement_units.py --smoke          # each subcommand on tiny data (CI)

Heights of the supplement's unit; H [1], ξ and I in that unit. The supplement (Fig. 7, N = 2000,
(0.76, 10σ0)): H = 45.35, ξ = 0.0595, I = 2.197, N_v ≈ 3000, σ = Γyy = 15.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import _smoke
import numpy as np

SUPPLEMENT = {"H": 45.35, "xi": 0.0595, "I": 2.197}


def _snapshots(n: int, phi: float, sigma: float):
    return _study(n, phi, sigma).snapshots(phi, sigma)


def _tilings(snaps, unit):
    from forcespace.tiling import tile

    return [tile(s, force_unit=unit) for s in snaps]


def _fmt(v, e):
    return f"{v:.4g} ± {e:.2g}"


def _jackknife(ts, h_max, bins, model):
    """Jackknife errors of (H, ξ, I) over the tilings (leave one snapshot out): the fit's own
    errors treat the bins as independent, which the snapshots' common fluctuations are not."""
    from forcespace.correlation import radial_g2
    from forcespace.fitting import fit_g2

    k = len(ts)
    vals = []
    for drop in range(k):
        sub = ts[:drop] + ts[drop + 1 :]
        s = fit_g2(radial_g2(sub, h_max=h_max, bins=bins), h_max=h_max, model=model).summary()
        vals.append((s["H"], s["xi"], s["I"]))
    v = np.array(vals)
    return np.sqrt((k - 1) / k * np.sum((v - v.mean(axis=0)) ** 2, axis=0))


def cmd_fit(a):
    from forcespace.correlation import radial_g2
    from forcespace.fitting import fit_g2

    print(f"(φ, σ) = ({a.phi:g}, {a.sigma:g}σ0); fit on |h| < {a.h_max} (bins wholly below it)")
    print("errors: the fit's (bins independent) / jackknife over snapshots [jk]\n")
    print("| N | unit | N_v | Γyy | bins | model | H | ξ | I | χ²/dof |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for n in a.n:
        snaps = _snapshots(n, a.phi, a.sigma)
        for unit in a.units:
            ts = _tilings(snaps, unit)
            nv = np.mean([t.n_vertices for t in ts])
            nv_e = np.std([t.n_vertices for t in ts], ddof=1) / np.sqrt(len(ts))
            gyy = np.mean([t.gamma_yy for t in ts])
            for width in (0.05, 0.02, 0.01, 0.005):
                nb = int(round(a.h_max / width))
                rad = radial_g2(ts, h_max=a.h_max, bins=nb)
                for model in ("ring", "centre") if width >= 0.02 or a.both else ("ring",):
                    try:
                        f = fit_g2(rad, h_max=a.h_max, model=model)
                    except ValueError as e:
                        print(f"| {n} | {unit} | | | {width} | {model} | failed: {e} |")
                        continue
                    s = f.summary()
                    try:
                        jk = _jackknife(ts, a.h_max, nb, model) if a.jackknife else None
                    except ValueError:
                        jk = None
                    cells = [
                        _fmt(s[k], s[k + "_err"]) + ("" if jk is None else f" [jk {jk[i]:.2g}]")
                        for i, k in enumerate(("H", "xi", "I"))
                    ]
                    print(
                        f"| {n} ({len(ts)} tilings) | {unit} | {nv:.0f} ± {nv_e:.0f} | {gyy:.3g} | {width} | {model} | "
                        + " | ".join(cells)
                        + f" | {s['chi2'] / max(s['dof'], 1):.2f} |"
                    )
    print(f"\nsupplement (N = 2000): H = {SUPPLEMENT['H']}, ξ = {SUPPLEMENT['xi']}, I = {SUPPLEMENT['I']}")


def cmd_boxes(a):
    """At each N = 2000 point: μ_obs, the potential's range (the pipeline's quick preset: the
    Cartesian g2 → V2, h_co + 5 capped by the table, ⟨|f|⟩) and the box half-width (the largest
    cut-off of Γ(μ_obs)) of the three boxes, all in ⟨|f|⟩ (the pipeline's unit)."""
    from forcespace import Cell
    from forcespace.config import load_config
    from forcespace.correlation import g2
    from forcespace.forcebox import gamma_box
    from forcespace.potential import PairPotential
    from forcespace.tiling import supplement_gamma_yy

    cfg = load_config(None, preset="quick")
    gc, pc, mc = cfg.g2, cfg.potential, cfg.montecarlo
    print("| point | μ_obs | range | σ / half-width: config (15) | data (σ_F) | supplement (Γyy) |")
    print("|---|---|---|---|---|---|")
    from _n2000 import n2000_points

    for phi, sig in sorted(n2000_points())[: 1 if getattr(a, "smoke", False) else None]:
        ts = _tilings(_snapshots(2000, phi, sig), "mean")
        reach = min(Cell.from_gamma(t.gamma).max_cutoff for t in ts) / np.sqrt(2)
        cart = g2(ts, grid="cartesian", h_max=float(min(gc.h_max, 0.999 * reach)), bins=gc.bins)
        pot = PairPotential.from_g2(
            cart, h_hc=pc.h_hc, h_co=pc.h_co, steepness=pc.fermi_steepness, range=pc.range if pc.range > 0 else None
        )
        rng_h = float(pot.range)
        mu = float(np.clip(np.mean([t.mu for t in ts]), mc.mu_min, mc.mu_max))
        cells = []
        for s in (mc.sigma_box, np.mean([t.sigma for t in ts]), np.mean([t.gamma_yy for t in ts])):
            hw = Cell.from_gamma(gamma_box(mu, float(s))).max_cutoff
            cells.append(f"{s:.3g} / {hw:.3g} {'fits' if hw >= rng_h else 'REFUSED'}")
        print(f"| ({phi:g}, {sig:g}σ0) | {mu:.3f} | {rng_h:.3g} | " + " | ".join(cells) + " |")
    print(f"\nsupplement box: σ = {supplement_gamma_yy(2000):g} in the supplement's unit = the tilings' Γyy in ⟨|f|⟩")


def cmd_pipeline(a):
    """``forcespace pipeline --preset quick`` (no live run) on every N = 2000 point packed so far
    (``data/n2000`` and the N = 2000 study, :mod:`_n2000`) with heights in ``--unit`` and
    ``[montecarlo] box = BOX``, the image sum on; prints each point's Monte Carlo outcome."""
    from _n2000 import assemble_n2000
    from _pipeline import run_quick, toml_text
    from forcespace import io, store

    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    smoke = getattr(a, "smoke", False)
    unit = getattr(a, "unit", "supplement")
    study = out / ("n2000-smoke.h5" if smoke else "n2000-study.h5")
    points = assemble_n2000(study)
    if smoke:
        points = points[:1]
    tag = f"{a.box}-{unit}"
    cfg = out / f"box-{tag}.toml"
    sections = {
        "study": {
            "name": f"issue31-{tag}",
            "phi": [points[0][0]] if smoke else [],
            "sigma": [points[0][1]] if smoke else [],
        },
        "input": {"file": str(study.resolve())},
        "simulation": {"n_particles": 2000},
        "tiling": {"force_unit": unit, **({"snapshots": 1} if smoke else {})},
        "live": {"strain": 0.0},
        "montecarlo": {
            "box": a.box,
            "images": True,
            **(dict(n_vertices=16, n_mu=5, n_mc=20, sweeps=20) if smoke else {}),
        },
        "execution": {"plots": False},
    }
    if smoke:
        sections["potential"] = {"n_boot": 2}
    cfg.write_text(toml_text(sections))
    res = out / f"box-{tag}{'-smoke' if smoke else ''}"
    run_quick(cfg, res)
    print("| point | unit | box | σ | μ_obs | NPT ⟨μ⟩ | collapsing |")
    print("|---|---|---|---|---|---|---|")
    with io.open_results(res / "results.h5", "r") as f:
        for phi, sig in sorted(io.list_points(f)):
            g = io.point_group(f, phi, sig)
            if "montecarlo" not in g or "npt" not in g["montecarlo"]:
                why = io.read_attrs(g["montecarlo"]).get("reason", "not run") if "montecarlo" in g else "not run"
                print(f"| ({phi:g}, {sig:g}σ0) | {unit} | {a.box} | — | — | {why} | |")
                continue
            _, m = store.read_npt(g["montecarlo"])
            print(
                f"| ({phi:g}, {sig:g}σ0) | {unit} | {m.get('box')} | {m['sigma_box']:.3g} | {m['mu_obs']:.3f} | "
                f"{m['mean_mu']:.3f} ± {m['mean_mu_err']:.3f} | {bool(m.get('collapsing'))} |"
            )


# ----------------------------------------------------------------------------- readings
#: The N = 500 points of the readings (the shipped study): the four (φ, σ) of data/n2000.
READING_POINTS_500 = ((0.76, 1.0), (0.76, 10.0), (0.78, 1.0), (0.78, 10.0))
#: The potentials of the readings: V = −ln g2 (Eqs. 22–23) and the anisotropy-only V = −ln[g2/ḡ2(|h|)].
POTENTIALS = ("g2", "aniso")


def _study(n: int, phi: float, sigma: float):
    """The reference study holding (φ, σ) at N: the shipped N = 500 file, or the N = 2000 point
    file of :mod:`_n2000` (``data/n2000`` or the N = 2000 study's points, the study's winning)."""
    import forcespace
    from _n2000 import n2000_points

    if n == 500:
        return forcespace.reference_study()
    return forcespace.reference_study(str(n2000_points()[(phi, sigma)]))


def _reading_points(n: int):
    """The points of the readings: :data:`READING_POINTS_500` at N = 500, every packed N = 2000
    point at N = 2000."""
    from _n2000 import n2000_points

    return list(READING_POINTS_500) if n == 500 else sorted(n2000_points())


def _point_readings(n, phi, sig, unit, a, seed, done=None):
    """Per point: the tilings in ``unit`` (≤ a.snapshots), V of each of :data:`POTENTIALS`, its
    spinodal, Eq. 28 with the images on μ ∈ [0.15, 0.85] in the box (unit "supplement": the
    supplement's literal σ = 15·√(N/2000); "mean": the point's own σ_F) at the data's ρ_v, the
    data's energies; with a.controlled the controlled route's per-point fit (images on).
    ``done``: a record of this point without the fit (only the fit is added)."""
    from forcespace import controlled as C

    study = _study(n, phi, sig)
    snaps = study.snapshots(phi, sig)
    pick = np.unique(np.linspace(0, len(snaps) - 1, min(a.snapshots, len(snaps))).round().astype(int))
    ts = _tilings([snaps[i] for i in pick], unit)
    if done is not None:
        rec = done
    else:
        rec = _paper_readings(n, phi, sig, unit, a, seed, study, ts)
    if a.controlled:
        t0 = time.time()
        fit = C.fit_point(ts, rec["xi"], n_iter=a.imc_iter, n_sweeps=a.imc_sweeps, seed=seed, images=True)
        fit.pop("s_last", None)
        rec["controlled"] = fit
        print(f"  controlled fit: {time.time() - t0:.0f} s, chi2 {fit['chi2_ii']:.2f}", flush=True)
    return rec


def _paper_readings(n, phi, sig, unit, a, seed, study, ts):
    """:func:`_point_readings` without the controlled fit."""
    from forcespace import Cell
    from forcespace import controlled as C
    from forcespace.cell import smallest_width
    from forcespace.correlation import g2, radial_g2
    from forcespace.fitting import fit_g2
    from forcespace.forcebox import box_area, gamma_box
    from forcespace.freeenergy import epsilon_uniform
    from forcespace.potential import PairPotential
    from forcespace.spinodal import diagnose
    from forcespace.tiling import supplement_gamma_yy

    rho = np.array([t.rho_v for t in ts])
    rec = {
        "n": n,
        "unit": unit,
        "n_tilings": len(ts),
        "mu_sim": float(study.summary(phi, sig)["mu"]),
        "mu_sim_err": float(study.summary(phi, sig).get("mu_err", float("nan"))),
        "mu_tiling": float(np.mean([t.mu for t in ts])),
        "n_vertices": float(np.mean([t.n_vertices for t in ts])),
        "sigma_F": float(np.mean([t.sigma for t in ts])),
        "gamma_yy": float(np.mean([t.gamma_yy for t in ts])),
        "rho_v": float(rho.mean()),
        "rho_v_err": float(rho.std(ddof=1) / np.sqrt(len(rho))) if len(rho) > 1 else 0.0,
        "area": float(np.mean([t.area for t in ts])),
    }
    try:
        rec["xi"] = float(fit_g2(radial_g2(ts, h_max=0.5, bins=50), h_max=0.5, model="ring").summary()["xi"])
    except ValueError:
        rec["xi"] = 0.0
    reach = min(smallest_width(t.gamma) for t in ts) / (2 * np.sqrt(2))
    cart = g2(ts, grid="cartesian", h_max=float(min(10.0, 0.999 * reach)), bins=40)
    sigma_box = supplement_gamma_yy(n) if unit == "supplement" else rec["sigma_F"]
    mus = np.linspace(0.15, 0.85, a.n_mu)
    nv = int(round(rec["rho_v"] * float(box_area(rec["mu_tiling"], sigma_box))))
    rec.update(sigma_box=float(sigma_box), n_vertices_eq28=nv, mu_grid=mus.tolist())
    for kind in POTENTIALS:
        make = PairPotential.from_g2 if kind == "g2" else PairPotential.from_g2_anisotropy
        pot = make(cart, h_hc=0.02, h_co=10.0, compile=True)
        sp = diagnose(pot, rec["rho_v"], rec["rho_v_err"], g2=cart, n_boot=a.n_boot, seed=seed, cell_area=rec["area"])
        t0 = time.time()
        sc = epsilon_uniform(
            pot,
            mus,
            nv,
            n_mc=a.n_mc,
            sigma_box=sigma_box,
            seed=seed,
            threads=a.threads,
            progress=False,
            keep_energies=True,
            images=True,
        )
        u = np.asarray(sc.energies)
        rec[kind] = {
            "range": float(pot.range),
            "half_width_at_mu_tiling": float(Cell.from_gamma(gamma_box(rec["mu_tiling"], sigma_box)).max_cutoff),
            "spinodal": sp.as_dict(),
            "eps": np.asarray(sc.eps).tolist(),
            "eq28_gap": np.abs(np.asarray(sc.eps) - (u.min(axis=1) + np.log(u.shape[1]))).tolist(),
            "n_mc": int(u.shape[1]),
            "eq28_seconds": time.time() - t0,
            "data_energy_max": float(np.max(C.data_energy(pot, ts, nonbonded=False))),
        }
        print(f"  {kind}: range {pot.range:.3g}, Eq. 28 {time.time() - t0:.0f} s", flush=True)
    return rec


def _study_rows(recs, a, cache):
    """The study-level part at one (N, unit): the null model and the paper's route at one
    leave-one-out pressure over these points, the paper's verdict; the controlled μ at the
    leave-one-out Π of the other points' Π_obs (its NPT chains cached in ``cache``)."""
    from forcespace import controlled as C
    from forcespace.forcebox import box_area
    from forcespace.freeenergy import loo_pressure_route
    from forcespace.spinodal import Spinodal
    from forcespace.verdict import paper_verdict

    names = list(recs)
    r = [recs[k] for k in names]
    null = C.null_model([x["rho_v"] for x in r], [x["n_vertices"] for x in r], [x["sigma_F"] for x in r])
    rows = {k: {"mu_null": float(null["mu_null"][i])} for i, k in enumerate(names)}
    for kind in POTENTIALS:
        pts = [
            dict(
                mus=np.asarray(x["mu_grid"]),
                eps=np.asarray(x[kind]["eps"]),
                n_vertices=x["n_vertices_eq28"],
                sigma=x["sigma_box"],
                mu_target=x["mu_tiling"],
            )
            for x in r
        ]
        loo = loo_pressure_route(pts)
        for i, (k, x) in enumerate(zip(names, r)):
            d = x[kind]
            sp = Spinodal(**{f: d["spinodal"][f] for f in Spinodal.__dataclass_fields__ if f in d["spinodal"]})
            summ = {
                "free_energy_route": "done" if np.isfinite(loo["pressure_loo"][i]) else "no leave-one-out pressure",
                "mu_F_min": float(loo["mu"][i]),
                "mu_F_at_grid_edge": bool(loo["at_edge"][i]),
                "data_energy_max": d["data_energy_max"],
                "eq28_gap": d["eq28_gap"],
                "n_mc": d["n_mc"],
            }
            mus = np.asarray(x["mu_grid"])
            pv = paper_verdict(summ, mus, box_area(mus, x["sigma_box"]), n_vertices=x["n_vertices_eq28"], spinodal=sp)
            rows[k][kind] = {
                "mu_F_min": float(loo["mu"][i]),
                "defined": pv["mu"] is not None,
                "failed": [f.split(")")[0] + ")" for f in pv["failed"]],
                "rho_v_B": d["spinodal"]["rho_v_B"],
                "rho_v_B_err": d["spinodal"]["rho_v_B_err"],
            }
    if all("controlled" in x for x in r):
        pobs = np.array([x["controlled"]["pressure_obs"]["pressure"] for x in r])
        pi = C.loo_means(pobs)
        for i, (k, x) in enumerate(zip(names, r)):
            key = f"{k}|{pi[i]:.6g}|{a.npt_equil}|{a.npt_sweeps}"
            if key not in cache:
                t0 = time.time()
                pred = C.predict_point(
                    x["controlled"], float(pi[i]), n_equil=a.npt_equil, n_sweeps=a.npt_sweeps, seed=7
                )
                cache[key] = {kk: pred[kk] for kk in ("mu", "mu_err", "failed", "starts")}
                print(f"  controlled {k}: {time.time() - t0:.0f} s", flush=True)
            rows[k]["controlled"] = cache[key]
    return rows


def cmd_readings(a):
    """The final table's readings at one N and unit: per point (cached in OUT/N<n>-<unit>/),
    then the study-level part over the points of that N (printed, and OUT/N<n>-<unit>/table.json)."""
    import json

    out = Path(a.out) / f"N{a.n}-{a.unit}"
    out.mkdir(parents=True, exist_ok=True)
    pts = [tuple(map(float, p.split(":"))) for p in a.points] if a.points else _reading_points(a.n)
    recs = {}
    for k, (phi, sig) in enumerate(pts):
        f = out / f"phi{phi:g}_sigma{sig:g}.json"
        done = json.loads(f.read_text()) if f.exists() else None
        if done is None or (a.controlled and "controlled" not in done):
            t0 = time.time()
            print(f"N = {a.n}, {a.unit}: ({phi:g}, {sig:g}σ0)", flush=True)
            rec = _point_readings(a.n, phi, sig, a.unit, a, seed=1000 + k, done=done)
            rec.setdefault("seconds", time.time() - t0)
            f.write_text(json.dumps(rec))
        recs[f"({phi:g}, {sig:g}σ0)"] = json.loads(f.read_text())
    cf = out / "controlled_predictions.json"
    cache = json.loads(cf.read_text()) if cf.exists() else {}
    rows = _study_rows(recs, a, cache)
    cf.write_text(json.dumps(cache, default=float))
    (out / "table.json").write_text(json.dumps(rows, indent=1, default=float))
    (out / "records.json").write_text(json.dumps(recs, default=float))
    print(
        "| point | N_v | σ_F | σ_box | range | μ_sim | μ_tiling | μ_null | reading | ρ_v·B | paper's route | controlled |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|---|---|")
    for k, x in recs.items():
        row = rows[k]
        ctl = row.get("controlled")
        if ctl is None:
            ctl_s = "not computed (--controlled off)"
        elif ctl["mu"] is not None:
            ctl_s = f"{ctl['mu']:.3f}"
        else:
            ctl_s = "undefined: " + ", ".join(f.split(")")[0] + ")" for f in ctl["failed"])
        for kind in POTENTIALS:
            p = row[kind]
            paper = (
                f"{p['mu_F_min']:.3f}"
                if p["defined"]
                else f"undefined: {', '.join(p['failed'])} (F-min {p['mu_F_min']:.3f})"
            )
            print(
                f"| {k} | {x['n_vertices']:.0f} | {x['sigma_F']:.3g} | {x['sigma_box']:.3g} | {x[kind]['range']:.3g} | "
                f"{x['mu_sim']:.3f} | {x['mu_tiling']:.3f} | {row['mu_null']:.3f} | {kind} | "
                f"{p['rho_v_B']:.2g} ± {p['rho_v_B_err']:.1g} | {paper} | {ctl_s if kind == 'g2' else '—'} |"
            )


def _rms(a, b):
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    ok = np.isfinite(a) & np.isfinite(b)
    return float(np.sqrt(np.mean((a[ok] - b[ok]) ** 2))) if ok.any() else float("nan")


def cmd_table(a):
    """The final table's computed rows from OUT/N<n>-<unit>/ (run ``readings`` first): per
    reading, route, unit and N the points, how many give a defined μ, its rms against μ_sim, the
    uncontrolled F-minimum's rms, the null model's rms and ρ_v·B > 1; then the per-point rows."""
    import json

    labels = {
        "g2": "V = −ln g2 (Eqs. 22–23)",
        "aniso": "4b: V = −ln[g2/ḡ2(|h|)]",
    }
    boxes = {"supplement": "literal σ = 15·√(N/2000), images", "mean": "each point's own σ_F, images"}
    summary, detail = [], []
    for n in (500, 2000):
        for unit in ("supplement", "mean"):
            d = Path(a.out) / f"N{n}-{unit}"
            if not (d / "records.json").exists():
                summary.append(f"| (all) | | {unit} | {n} | not computed (no {d}/records.json) |")
                continue
            rows = json.loads((d / "table.json").read_text())
            recs = json.loads((d / "records.json").read_text())
            sim = [recs[k]["mu_sim"] for k in rows]
            null = [rows[k]["mu_null"] for k in rows]
            rn = _rms(null, sim)
            for kind in POTENTIALS:
                fmin = [rows[k][kind]["mu_F_min"] for k in rows]
                dfd = [rows[k][kind]["mu_F_min"] if rows[k][kind]["defined"] else np.nan for k in rows]
                nd = int(np.sum(np.isfinite(dfd)))
                close = int(np.sum(np.abs(np.asarray(dfd) - np.asarray(sim)) < 0.03))
                b = [rows[k][kind]["rho_v_B"] for k in rows]
                name = ("4a: " if unit == "supplement" else "") + labels[kind] if kind == "g2" else labels[kind]
                summary.append(
                    f"| {name} | paper's (Eq. 28, LOO Π) | {unit}; {boxes[unit]} | {n} | {len(rows)} | {nd} | {close} | "
                    f"{_rms(dfd, sim) if nd else float('nan'):.3f} | {_rms(fmin, sim):.3f} | {rn:.3f} | "
                    f"{sum(x > 1 for x in b)} of {len(b)} |"
                )
            if all("controlled" in rows[k] for k in rows):
                mu = [rows[k]["controlled"]["mu"] if rows[k]["controlled"]["mu"] is not None else np.nan for k in rows]
                nd = int(np.sum(np.isfinite(mu)))
                close = int(np.sum(np.abs(np.asarray(mu, dtype=float) - np.asarray(sim)) < 0.03))
                summary.append(
                    f"| controlled (IMC, range 3, wall) | controlled (LOO Π, 3 NPT chains) | {unit}; the data's box, images | {n} | "
                    f"{len(rows)} | {nd} | {close} | {_rms(mu, sim) if nd else float('nan'):.3f} | — | {rn:.3f} | — |"
                )
            else:
                summary.append(
                    f"| controlled | controlled | {unit} | {n} | not computed (`readings --controlled` not run at this N and unit) |"
                )
            summary.append(
                f"| null model (ideal gas, LOO ρ*) | — | {unit} | {n} | {len(rows)} | {len(rows)} | "
                f"{int(np.sum(np.abs(np.asarray(null) - np.asarray(sim)) < 0.03))} | {rn:.3f} | — | {rn:.3f} | — |"
            )
            for k in rows:
                x, r = recs[k], rows[k]
                cells = []
                for kind in POTENTIALS:
                    p = r[kind]
                    v = (
                        f"{p['mu_F_min']:.3f}"
                        if p["defined"]
                        else f"undef. {','.join(p['failed'])} (F-min {p['mu_F_min']:.3f})"
                    )
                    cells.append(f"{v}; ρ_v·B {p['rho_v_B']:.2g} ± {p['rho_v_B_err']:.1g}")
                ctl = r.get("controlled")
                if ctl is None:
                    cs = "not computed"
                elif ctl["mu"] is not None:
                    cs = f"{ctl['mu']:.3f}"
                else:
                    cs = "undef. " + ",".join(f.split(")")[0] + ")" for f in ctl["failed"])
                detail.append(
                    f"| {n} | {unit} | {k} | {x['n_vertices']:.0f} | {x['gamma_yy']:.3g} | {x['sigma_box']:.3g} | "
                    f"{x['g2']['range']:.3g} / {x['g2']['half_width_at_mu_tiling']:.3g} | {x['mu_sim']:.3f} | "
                    f"{x['mu_tiling']:.3f} | {r['mu_null']:.3f} | {cells[0]} | {cells[1]} | {cs} |"
                )
    print(
        "| reading | route | unit; box | N | points | defined | within 0.03 of μ_sim | rms (defined) | rms F-min (uncontrolled) | null rms | ρ_v·B > 1 |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    print("\n".join(summary))
    print()
    print(
        "| N | unit | point | N_v | Γyy | σ_box | range / half-width at μ_tiling | μ_sim | μ_tiling | μ_null | V = −ln g2: paper's μ | 4b anisotropy-only: paper's μ | controlled μ |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    print("\n".join(detail))


def smoke() -> int:
    """Every subcommand on tiny data: ``fit`` at N = 500 in ⟨|f|⟩, ``boxes`` and ``pipeline`` on the
    first N = 2000 point (tiny Monte Carlo sizes), output in a temporary directory."""
    main(["fit", "--n", "500", "--units", "mean"])
    a = argparse.Namespace(smoke=True)
    cmd_boxes(a)
    cmd_pipeline(argparse.Namespace(smoke=True, box="data", out=str(_smoke.workdir() / "issue31")))
    return 0


def main(argv=None):
    argv = sys.argv[1:] if argv is None else argv
    if _smoke.requested(argv):
        return smoke()
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = ap.add_subparsers(dest="cmd", required=True)
    f = sub.add_parser("fit")
    f.add_argument("--phi", type=float, default=0.76)
    f.add_argument("--sigma", type=float, default=10.0)
    f.add_argument("--h-max", type=float, default=0.5, help="fit range (height units)")
    f.add_argument("--both", action="store_true", help="the centre fit at every bin width too")
    f.add_argument("--jackknife", action="store_true", help="jackknife errors over snapshots too")
    f.add_argument("--n", type=int, nargs="+", default=[2000, 500], choices=[2000, 500])
    f.add_argument("--units", nargs="+", default=["supplement", "mean"], choices=["supplement", "mean"])
    sub.add_parser("boxes")
    q = sub.add_parser("pipeline")
    q.add_argument("--box", default="data", choices=["config", "data", "supplement"])
    q.add_argument("--unit", default="supplement", choices=["supplement", "mean"], help="the heights' unit")
    q.add_argument("--out", default="runs/issue31")
    r = sub.add_parser("readings", help="the final table's readings at one N and unit (docs/theory-validation.md)")
    r.add_argument("--n", type=int, default=500, choices=[500, 2000])
    r.add_argument("--unit", default="supplement", choices=["supplement", "mean"])
    r.add_argument(
        "--points",
        nargs="*",
        default=None,
        help="phi:sigma ... (default: the four of data/n2000 at N = 500, every N = 2000 point)",
    )
    r.add_argument("--snapshots", type=int, default=6)
    r.add_argument("--n-mu", type=int, default=15)
    r.add_argument("--n-mc", type=int, default=100)
    r.add_argument("--n-boot", type=int, default=20)
    r.add_argument("--threads", type=int, default=1)
    r.add_argument("--controlled", action="store_true", help="the controlled route too (minutes per point)")
    r.add_argument("--imc-iter", type=int, default=3)
    r.add_argument("--imc-sweeps", type=int, default=300)
    r.add_argument("--npt-equil", type=int, default=300)
    r.add_argument("--npt-sweeps", type=int, default=800)
    r.add_argument("--out", default="runs/issue31-readings")
    t = sub.add_parser("table", help="the final table from the readings' records")
    t.add_argument("--out", default="runs/issue31-readings")
    a = ap.parse_args(argv)
    cmds = {"fit": cmd_fit, "boxes": cmd_boxes, "pipeline": cmd_pipeline, "readings": cmd_readings, "table": cmd_table}
    cmds[a.cmd](a)


if __name__ == "__main__":
    main()
