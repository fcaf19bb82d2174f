"""Speed of the simulator on the reference code's case, in steady state: strain per wall-minute,
steps per second, steps per strain and the split of a step, for one and two threads and for
both time-step rules, measured in one run (alternating settings, so that the machine's load
affects all alike).

    python benches/lfdem_case_speed.py [--point data/reference-n500/points-v1/phi=0.7600_sigma=10.h5]
        [--strain 0.3] [--repeats 2] [--kn 1e4] [--json runs/speed.json]
    python benches/lfdem_case_speed.py --n 2000 --warmup 1.5 --strain 0.05   # a larger system

The case (issue 12): φ = 0.76, σ = 10σ0, Euler, disp_max = 1e-3, k_n = 1e4 fixed, k_t = 0.5 k_n,
δ = 1e-3, λ = 0.02, μ_f = 1, the relaxation dashpot t_r = 1e-3. With ``--point`` (a point file of
the reference study, N = 500) every setting continues its last snapshot (steady state, strain
12; springs recovered from the stored forces) for ``--strain`` strain units. With ``--n`` a
fresh packing of that size is sheared for ``--warmup`` strain first (the Z of the steady state
needs ≈ 1.5 strain at φ = 0.76) and every setting continues the state reached; with
``--warmup-file F`` the warm-up is stored in F (and reused when F exists), so that it can run
apart (``--warmup-only``, e.g. under ``nice``) from the timed part.

LF_DEM on this machine (issue 12's measurement, one core): ≈ 0.2 strain per wall-minute at
N = 500 (≈ 25k steps per strain) and 5–8 steps/s at N = 2000. The ratios printed use those.
"""

from __future__ import annotations

import argparse
import json
import os
import time
from pathlib import Path

LFDEM_STRAIN_PER_MIN_N500 = 0.2
LFDEM_STEPS_PER_S_N2000 = (5.0, 8.0)


def settings():
    """(label, keywords) of each setting; every one at disp_max = 1e-3, k_n fixed (``--kn``)."""
    return [
        ("implicit springs, 1 thread", {"integrator": "implicit", "dt_rule": "lfdem", "threads": 1}),
        ("explicit Euler, lfdem rule, 1 thread", {"integrator": "euler", "dt_rule": "lfdem", "threads": 1}),
        ("explicit Euler, lfdem rule, 2 threads", {"integrator": "euler", "dt_rule": "lfdem", "threads": 2}),
        ("explicit Euler, lagged rule, 1 thread", {"integrator": "euler", "dt_rule": "lfdem-lagged", "threads": 1}),
    ]


def start_snapshot(a):
    import forcespace as fs
    from forcespace.reference import reference_study

    if a.n is None:
        study = reference_study(a.point)
        (phi, sigma), *_ = study.points
        return study.snapshots(phi, sigma)[-1]
    if a.warmup_file is not None and a.warmup_file.exists():
        from forcespace import io, store

        with io.open_results(a.warmup_file, "r") as f:
            return store.read_simulation(io.point_group(f, 0.76, 10.0)).snapshots[-1]
    r = fs.simulate(
        phi=0.76,
        stress=10.0,
        n=a.n,
        strain=a.warmup,
        seed=a.seed,
        kn=a.kn,
        integrator="euler",
        disp_max=1e-3,
        snapshot_strains=[a.warmup],
        progress=True,
        results=a.warmup_file,
    )
    return r.snapshots[-1]


def measure(snap, label, kw, a):
    import forcespace as fs

    t0 = time.perf_counter()
    r = fs.continue_from(snap, a.strain, kn=a.kn, disp_max=1e-3, progress=False, **kw)
    wall = time.perf_counter() - t0
    steps = int(r.summary["steps"])  # a continued run counts its steps from 0
    timings = r.meta["timings_s"]
    eng = sum(timings.values())
    return {
        "setting": label,
        **kw,
        "wall_s": wall,
        "steps": steps,
        "strain": a.strain,
        "steps_per_s": steps / wall,
        "steps_per_strain": steps / a.strain,
        "strain_per_min": a.strain / wall * 60.0,
        "split": {k: v / max(eng, 1e-300) for k, v in timings.items()},
        "engine_s": eng,
    }


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--point", type=Path, default=Path("data/reference-n500/points-v1/phi=0.7600_sigma=10.h5"))
    ap.add_argument("--n", type=int, default=None)
    ap.add_argument("--warmup", type=float, default=1.5)
    ap.add_argument("--warmup-file", type=Path, default=None)
    ap.add_argument("--warmup-only", action="store_true")
    ap.add_argument("--seed", type=int, default=2)
    ap.add_argument("--kn", type=float, default=1e4)
    ap.add_argument("--strain", type=float, default=0.3)
    ap.add_argument("--repeats", type=int, default=2)
    ap.add_argument("--json", type=Path, default=None)
    a = ap.parse_args()
    snap = start_snapshot(a)
    if a.warmup_only:
        return
    n = len(snap.radii)
    rows = []
    for rep in range(a.repeats):
        for label, kw in settings():
            row = measure(snap, label, kw, a)
            row["repeat"] = rep
            rows.append(row)
            print(json.dumps({k: v for k, v in row.items() if k != "split"}), flush=True)
    print(f"\nN = {n}, from strain {snap.strain:.3f}, {a.strain} strain per setting, {os.cpu_count()} cores")
    print("| setting | steps/s | steps per strain | strain per min | vs LF_DEM | assembly | factor | solves | rest |")
    print("|---|---|---|---|---|---|---|---|---|")
    for label, _ in settings():
        rs = [r for r in rows if r["setting"] == label]
        sps = [r["steps_per_s"] for r in rs]
        spm = [r["strain_per_min"] for r in rs]
        sp = rs[-1]["split"]
        if n == 500:
            vs = f"{min(spm) / LFDEM_STRAIN_PER_MIN_N500:.1f}–{max(spm) / LFDEM_STRAIN_PER_MIN_N500:.1f}× (strain/min)"
        else:
            lo, hi = LFDEM_STEPS_PER_S_N2000
            vs = f"{min(sps) / hi:.0f}–{max(sps) / lo:.0f}× (steps/s)"
        print(
            f"| {label} | {' / '.join(f'{x:.0f}' for x in sps)} | {rs[0]['steps_per_strain']:.3g} | "
            f"{' / '.join(f'{x:.2f}' for x in spm)} | {vs} | {sp.get('assembly', 0):.2f} | "
            f"{sp.get('factorization', 0):.2f} | {sp.get('solves', 0):.2f} | "
            f"{1 - sp.get('assembly', 0) - sp.get('factorization', 0) - sp.get('solves', 0):.2f} |"
        )
    if a.json:
        a.json.parent.mkdir(parents=True, exist_ok=True)
        tmp = a.json.with_suffix(".tmp")
        tmp.write_text(json.dumps({"n": n, "rows": rows}, indent=1))
        tmp.replace(a.json)


if __name__ == "__main__":
    main()
