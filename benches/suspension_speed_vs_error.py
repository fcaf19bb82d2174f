"""Speed against error of the simulator: φ = 0.76, σ = 10σ0 at several disp_max, Euler and
predictor–corrector. Tabulates wall time, steps/s and the change of the steady η_r and μ
relative to the finest setting (predictor–corrector at the smallest disp_max), with their
block-averaging errors. Rows are recorded every 0.01 strain, so the row mean of σ/γ̇ (the
summary's η_r) is σ·Δt/Δγ = σ/⟨γ̇⟩_time, the viscosity a constant-stress rheometer measures; slow
episodes dominate it and its error. The row mean of γ̇ is the rate averaged per unit strain,
σ/⟨γ̇⟩_γ ≤ σ/⟨γ̇⟩_time: not the rheometer's viscosity, but a less noisy statistic of the same
steady state, so the setting-to-setting differences are given for it (and for μ). The table
also counts rows with γ̇ ≤ 0 (momentary backward flow: an integration failure here).

    python benches/suspension_speed_vs_error.py [--n 500] [--strain 10] [--transient 3]
    python benches/suspension_speed_vs_error.py --n 100 --strain 3 --transient 1 --json runs/sve \\
        --settings pc:5e-4 euler:1e-3          # some settings only, one JSON file each
    python benches/suspension_speed_vs_error.py --json runs/sve --table-only   # table of the JSONs

Each setting runs on its own (the same seed for every setting: the same initial packing); with
--json each finished setting is written to DIR/<integrator>_<disp_max>.json at once, so that
settings can be spread over processes or machines and the table assembled afterwards. Wall
times are only comparable between settings run on equally loaded cores.
"""

import argparse
import json
import math
import time
from pathlib import Path

# disp_max ≥ 2.5e-4 all sit at the stability limit of the contact springs at (0.76, 10σ0): dt saturates
# at ≈ 6.5e-4; only disp_max ≤ 1e-4 is accuracy-controlled (dt ≈ 3.3 disp_max), hence the reference.
SETTINGS = [
    ("pc", 3e-5),
    ("pc", 1e-4),
    ("pc", 2.5e-4),
    ("pc", 5e-4),
    ("pc", 1e-3),
    ("pc", 2e-3),
    ("euler", 3e-5),
    ("euler", 1e-4),
    ("euler", 5e-4),
    ("euler", 1e-3),
    ("euler", 2e-3),
]
KEYS = ("integrator", "disp_max", "wall", "steps", "steps_per_second", "viscosity", "viscosity_err", "mu", "mu_err")


def setting(text):
    integ, _, dm = text.partition(":")
    if integ not in ("pc", "euler") or not dm:
        raise argparse.ArgumentTypeError(f"expected pc:DISP_MAX or euler:DISP_MAX, got {text!r}")
    return integ, float(dm)


def run(a, integ, dm) -> dict:
    import forcespace as fs

    t = time.perf_counter()
    r = fs.simulate(
        phi=a.phi,
        stress=a.stress,
        n=a.n,
        strain=a.strain,
        seed=a.seed,
        integrator=integ,
        disp_max=dm,
        kn=1e4,
        transient=a.transient,
        progress=False,
    )
    wall = time.perf_counter() - t
    s = r.summary
    import numpy as np

    keep = np.asarray(r.timeseries["strain"]) >= a.transient
    rate = np.asarray(r.timeseries["shear_rate"])
    return {
        "integrator": integ,
        "disp_max": dm,
        "wall": wall,
        "steps": int(s["steps"]),
        "eta_rate": a.stress / s["shear_rate"],
        "eta_rate_err": a.stress * s["shear_rate_err"] / s["shear_rate"] ** 2,
        "rows_nonpositive_rate": int(np.sum(rate[keep] <= 0.0)),
        "steps_per_second": float(s["steps_per_second"]),
        "viscosity": float(s["viscosity"]),
        "viscosity_err": float(s["viscosity_err"]),
        "mu": float(s["mu"]),
        "mu_err": float(s["mu_err"]),
        "case": {
            "phi": a.phi,
            "stress": a.stress,
            "n": a.n,
            "strain": a.strain,
            "transient": a.transient,
            "seed": a.seed,
            "kn": 1e4,
        },
    }


def table(rows, case) -> str:
    nan = float("nan")
    for r in rows:  # JSON files written before σ/⟨γ̇⟩_γ and the γ̇ ≤ 0 count were recorded
        for k in ("eta_rate", "eta_rate_err"):
            r.setdefault(k, nan)
        r.setdefault("rows_nonpositive_rate", "?")
    order = {s: k for k, s in enumerate(SETTINGS)}
    rows = sorted(rows, key=lambda r: (order.get((r["integrator"], r["disp_max"]), 99), r["disp_max"]))
    ref = min((r for r in rows if r["integrator"] == "pc"), key=lambda r: r["disp_max"], default=rows[0])
    out = [
        f"phi={case['phi']} sigma={case['stress']} N={case['n']} strain={case['strain']} "
        f"transient={case['transient']} kn=1e4 seed={case['seed']}; reference: {ref['integrator']} at disp_max {ref['disp_max']:g}",
        "| integrator | disp_max | wall (s) | steps | steps/s | η_r = σ/⟨γ̇⟩_time | σ/⟨γ̇⟩_γ | Δ(σ/⟨γ̇⟩_γ)/ref | μ | Δμ/μ(ref) | rows γ̇ ≤ 0 |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        de = (r["eta_rate"] - ref["eta_rate"]) / ref["eta_rate"]
        dmu = (r["mu"] - ref["mu"]) / ref["mu"]
        de_e = (0.0 if r is ref else math.hypot(r["eta_rate_err"], ref["eta_rate_err"])) / ref["eta_rate"]
        dmu_e = (0.0 if r is ref else math.hypot(r["mu_err"], ref["mu_err"])) / ref["mu"]
        out.append(
            f"| {r['integrator']} | {r['disp_max']:g} | {r['wall']:.1f} | {r['steps']} | {r['steps_per_second']:.0f} "
            f"| {r['viscosity']:.1f} ± {r['viscosity_err']:.1f} | {r['eta_rate']:.1f} ± {r['eta_rate_err']:.1f} "
            f"| {de:+.3f} ± {de_e:.3f} | {r['mu']:.3f} ± {r['mu_err']:.3f} | {dmu:+.3f} ± {dmu_e:.3f} "
            f"| {r['rows_nonpositive_rate']} |"
        )
    return "\n".join(out)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=500)
    ap.add_argument("--strain", type=float, default=10.0)
    ap.add_argument("--transient", type=float, default=3.0)
    ap.add_argument("--phi", type=float, default=0.76)
    ap.add_argument("--stress", type=float, default=10.0)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument(
        "--settings",
        type=setting,
        nargs="+",
        default=None,
        metavar="INTEGRATOR:DISP_MAX",
        help="run only these settings (default: all of SETTINGS)",
    )
    ap.add_argument("--json", type=Path, default=None, metavar="DIR", help="write each finished setting to DIR/*.json")
    ap.add_argument("--table-only", action="store_true", help="only tabulate the JSON files in --json DIR")
    a = ap.parse_args()
    rows = []
    if not a.table_only:
        for integ, dm in a.settings or SETTINGS:
            r = run(a, integ, dm)
            rows.append(r)
            print(
                f"done {integ} {dm}: {r['wall']:.1f}s, {r['steps']} steps, eta_r = {r['viscosity']:.2f} +- "
                f"{r['viscosity_err']:.2f} (sigma/<rate> {r['eta_rate']:.2f} +- {r['eta_rate_err']:.2f}), "
                f"mu = {r['mu']:.4f} +- {r['mu_err']:.4f}, rows with rate <= 0: {r['rows_nonpositive_rate']}",
                flush=True,
            )
            if a.json is not None:
                a.json.mkdir(parents=True, exist_ok=True)
                path = a.json / f"{integ}_{dm:g}.json"
                tmp = path.with_suffix(".tmp")
                tmp.write_text(json.dumps(r, indent=1))
                tmp.replace(path)
    if a.json is not None and a.json.exists():
        case = {
            "phi": a.phi,
            "stress": a.stress,
            "n": a.n,
            "strain": a.strain,
            "transient": a.transient,
            "seed": a.seed,
        }
        found = [json.loads(p.read_text()) for p in sorted(a.json.glob("*.json"))]
        rows = [r for r in found if all(r["case"][k] == case[k] for k in case)]
        if len(rows) < len(found):
            print(f"({len(found) - len(rows)} JSON files in {a.json} are of another case: left out)")
    if not rows:
        raise SystemExit("no results to tabulate")
    print()
    print(table(rows, rows[0]["case"]))


if __name__ == "__main__":
    main()
