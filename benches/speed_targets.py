"""The speed targets of issue 20 on the decided defaults, each measured in steady state by
continuing a stored state (so no transient is timed), one core:

- **N = 2000, (0.76, 10σ0)**: the N = 2000 run of the point (``data/n2000/``, strain 8, the
  stiffness rule's frozen k_n), continued for ``--strain2000`` strain, explicit Euler (the
  default) and the implicit springs; strain per wall-minute against the reference code's
  ≈ 30 min per strain at this size (target ≥ 20×, i.e. ≤ 1.5 min per strain);
- **(0.78, 100σ0), N = 500**: the reference study's snapshot at ``--start78`` (the point
  shear-jams at strain 6.6 in the study, so "to strain 12" is measured as steps per second in
  its flowing stretch × the study's own steps per strain), continued for ``--strain500``;
  target ≤ 10 core-minutes to strain 12.

    python benches/speed_targets.py [--repeats 2] [--json runs/speed-targets.json]

Settings alternate within each repeat, so the machine's load affects all alike; stop other
jobs while it runs (the numbers are wall times).
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

LFDEM_MIN_PER_STRAIN_N2000 = 30.0


def _snapshot(path, phi, sigma, near=None):
    from forcespace.reference import reference_study

    study = reference_study(path)
    shots = study.snapshots(phi, sigma)
    snap = shots[-1] if near is None else min(shots, key=lambda s: abs(float(s.strain) - near))
    ts = study.timeseries(phi, sigma)
    return snap, float(ts["kn"][-1]), ts


def _run(snap, kn, strain, integrator, threads=1):
    import forcespace as fs

    t0 = time.perf_counter()
    r = fs.continue_from(snap, strain, kn=kn, integrator=integrator, threads=threads, progress=False)
    wall = time.perf_counter() - t0
    steps = int(r.summary["steps"])
    timings = r.meta["timings_s"]
    eng = sum(timings.values())
    return {
        "integrator": integrator,
        "threads": threads,
        "kn": kn,
        "start_strain": float(snap.strain),
        "strain": strain,
        "wall_s": wall,
        "steps": steps,
        "steps_per_s": steps / wall,
        "steps_per_strain": steps / strain,
        "min_per_strain": wall / strain / 60.0,
        "split": {k: v / max(eng, 1e-300) for k, v in timings.items()},
    }


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n2000", type=Path, default=Path("data/n2000/phi=0.7600_sigma=10.h5"))
    ap.add_argument("--study", type=Path, default=Path("data/reference-n500/points/phi=0.7800_sigma=100.h5"))
    ap.add_argument("--strain2000", type=float, default=0.2)
    ap.add_argument("--strain500", type=float, default=0.3)
    ap.add_argument("--start78", type=float, default=6.0)
    ap.add_argument("--repeats", type=int, default=2)
    ap.add_argument("--json", type=Path, default=None)
    ap.add_argument(
        "--threads2000",
        type=int,
        nargs="+",
        default=[1],
        help="thread counts of the N = 2000 case (default 1; the N = 500 case runs on one core)",
    )
    ap.add_argument("--only2000", action="store_true", help="run the N = 2000 case only")
    a = ap.parse_args()
    s2000, kn2000, _ = _snapshot(a.n2000, 0.76, 10.0)
    s78, kn78, ts78 = _snapshot(a.study, 0.78, 100.0, a.start78)
    # The study's own steps per strain over its flowing stretch (strain 3 to the snapshot):
    # the series is recorded every 0.01 strain, so steps per strain = the mean over those
    # samples of 1/(γ̇ dt) (each sample's own step).
    import numpy as np

    g = np.asarray(ts78["strain"], dtype=float)
    rate = np.asarray(ts78["shear_rate"], dtype=float) * np.asarray(ts78["dt"], dtype=float)
    sel = (g >= 3.0) & (g <= float(s78.strain)) & (rate > 0)
    study_sps = float(np.mean(1.0 / rate[sel])) if sel.sum() > 2 else None
    rows = []
    for rep in range(a.repeats):
        cases = [
            ("N=2000 (0.76, 10)", s2000, kn2000, a.strain2000, integ, th)
            for th in a.threads2000
            for integ in ("euler", "implicit")
        ]
        if not a.only2000:
            cases += [
                ("N=500 (0.78, 100)", s78, kn78, a.strain500, "euler", 1),
                ("N=500 (0.78, 100)", s78, kn78, a.strain500, "implicit", 1),
            ]
        for label, snap, kn, strain, integ, th in cases:
            row = {"case": label, "repeat": rep, **_run(snap, kn, strain, integ, th)}
            rows.append(row)
            print(json.dumps({k: v for k, v in row.items() if k != "split"}), flush=True)
    print(f"\n(0.78, 100σ0): the study's steps per strain over strain 3–{float(s78.strain):.1f}: {study_sps}")
    print("| case | integrator | threads | k_n | steps/s | steps per strain | min per strain | target |")
    print("|---|---|---|---|---|---|---|---|")
    for case, th, integ in sorted({(r["case"], r.get("threads", 1), r["integrator"]) for r in rows}):
        rs = [r for r in rows if r["case"] == case and r["integrator"] == integ and r.get("threads", 1) == th]
        sps = " / ".join(f"{r['steps_per_s']:.0f}" for r in rs)
        mps = " / ".join(f"{r['min_per_strain']:.2f}" for r in rs)
        if case.startswith("N=2000"):
            tgt = " / ".join(f"{LFDEM_MIN_PER_STRAIN_N2000 / r['min_per_strain']:.1f}× LF_DEM" for r in rs)
        else:
            per = study_sps if (study_sps and integ == "euler") else rs[0]["steps_per_strain"]
            tgt = " / ".join(f"{12 * per / r['steps_per_s'] / 60:.1f} core-min to strain 12" for r in rs)
        print(
            f"| {case} | {integ} | {th} | {rs[0]['kn']:.4g} | {sps} | {rs[0]['steps_per_strain']:.3g} | {mps} | {tgt} |"
        )
    if a.json:
        a.json.parent.mkdir(parents=True, exist_ok=True)
        tmp = a.json.with_suffix(".tmp")
        tmp.write_text(json.dumps({"rows": rows, "study_steps_per_strain_078_100": study_sps}, indent=1))
        tmp.replace(a.json)


if __name__ == "__main__":
    main()
