"""Steady states of the simulator at N = 500 (or any N) under named settings, resumable, one
results file per (setting, φ, σ), and their Markdown table.

    python studies/steady_states.py run --out runs/ss --label default --point 0.76 10 --strain 12
    python studies/steady_states.py run --out runs/ss --label lfdem-kn --point 0.76 10 \\
        --set integrator=euler --set kn=1e4 --seed 2 --strain 14
    python studies/steady_states.py table --out runs/ss [--transient 3]
    python studies/steady_states.py --smoke          # run and table at N = 32, strain 0.05 (CI)

``--set key=value`` passes any keyword of ``forcespace.simulate`` (numbers are parsed; ``kn``
may be ``auto``); ``--kn-per-stress`` sets a fixed k_n = 1e4 at σ ≤ 10σ0 and 1e5 above (the
LF_DEM comparison settings). The same command resumes a point from its checkpoint (each
results file holds one run). ``--max-wall-s`` stops a point after that many seconds of this
call (resumable). The table gives per file: the settings, outcome, strain reached, the transient
discarded, η_r = σ/⟨γ̇⟩_time, μ, P, N1, Z with block-averaging errors, steps per strain and
wall seconds per strain (of the runs' processes, as recorded in the file).
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import _smoke


def parse_value(v: str):
    for cast in (int, float):
        try:
            return cast(v)
        except ValueError:
            pass
    return {"true": True, "false": False, "none": None, "auto": None}.get(v.lower(), v)


def path_for(out: Path, label: str, phi: float, stress: float) -> Path:
    return out / f"{label}_phi{float(phi)}_s{float(stress)}.h5"


def run_point(job):
    import forcespace as fs

    label, phi, stress, out, kwargs, max_wall_s = job
    path = path_for(Path(out), label, phi, stress)
    t0 = time.perf_counter()
    r = fs.simulate(
        phi=phi, stress=stress, results=str(path), resume=path.exists(), progress=False, max_wall_s=max_wall_s, **kwargs
    )
    wall = time.perf_counter() - t0
    side = path.with_suffix(".json")
    log = json.loads(side.read_text()) if side.exists() else {"calls": []}
    log["calls"].append(
        {
            "wall_s": wall,
            "outcome": r.outcome,
            "strain": r.summary["final_strain"],
            "steps": r.summary["steps"],
            "timings_s": r.meta["timings_s"],
        }
    )
    log["settings"] = {k: v for k, v in kwargs.items()}
    tmp = side.with_suffix(".json.tmp")
    tmp.write_text(json.dumps(log, indent=1))
    os.replace(tmp, side)
    return f"{path.name}: {r.outcome} at strain {r.summary['final_strain']:.3f} ({wall:.0f} s this call)"


def cmd_run(a):
    a.out.mkdir(parents=True, exist_ok=True)
    base = {k: parse_value(v) for k, v in (s.split("=", 1) for s in a.set)}
    jobs = []
    for phi, stress in a.point:
        kw = dict(base, n=a.n, seed=a.seed, strain=a.strain, snapshot_strains=tuple(a.snapshot))
        if a.kn_per_stress:
            kw["kn"] = 1e4 if stress <= 10 else 1e5
        jobs.append((a.label, phi, stress, str(a.out), kw, a.max_wall_s))
    with ProcessPoolExecutor(min(a.workers, len(jobs))) as ex:
        for msg in ex.map(run_point, jobs):
            print(msg, flush=True)


def summarize(path: Path, transient: float | None):
    from forcespace import io as fio
    from forcespace.simulate import steady_state_summary

    with fio.open_results(path) as f:
        ((phi, s),) = fio.list_points(f)
        g = fio.point_group(f, phi, s)["simulation"]
        ts = {k: v for k, v in fio.read_table(g, "timeseries").items()}
        attrs = fio.read_attrs(g)
    reached = float(ts["strain"][-1])
    tr = transient if transient is not None else max(1.0, reached / 4.0)
    m = steady_state_summary(ts, tr)
    side = path.with_suffix(".json")
    log = json.loads(side.read_text()) if side.exists() else {"calls": []}
    wall = sum(c["wall_s"] for c in log["calls"])
    steps = log["calls"][-1]["steps"] if log["calls"] else float("nan")
    strain0 = float(ts["strain"][0])
    return dict(
        phi=phi,
        stress=s,
        outcome=attrs.get("outcome", "?"),
        reached=reached,
        transient=tr,
        m=m,
        params=attrs.get("params", {}),
        steps_per_strain=steps / max(reached - strain0, 1e-12),
        wall_per_strain=wall / max(reached - strain0, 1e-12),
    )


def cmd_table(a):
    rows = [
        "| file | φ | σ/σ0 | outcome | strain | transient | η_r | μ | P/σ0 | N1/σ0 | Z | steps/strain | wall s/strain |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for path in sorted(a.out.glob("*.h5")):
        try:
            d = summarize(path, a.transient)
        except (OSError, KeyError, ValueError) as e:
            rows.append(f"| {path.name} | unreadable: {e} |")
            continue
        m = d["m"]

        def v(k, digits=3):
            return f"{m[k]:.{digits}g} ± {m[k + '_err']:.2g}"

        rows.append(
            f"| {path.stem} | {d['phi']} | {d['stress']:g} | {d['outcome']} | {d['reached']:.2f} | "
            f"{d['transient']:.2f} | {v('viscosity', 4)} | {v('mu')} | {v('particle_pressure')} | {v('N1', 2)} | "
            f"{v('contact_number')} | {d['steps_per_strain']:.3g} | {d['wall_per_strain']:.3g} |"
        )
    print("\n".join(rows))


def main(argv=None):
    argv = sys.argv[1:] if argv is None else argv
    if _smoke.requested(argv):  # run (with a --set) then table, N = 32 for a short strain
        out = str(_smoke.workdir() / "ss")
        main(["run", "--out", out, "--label", "smoke", "--point", "0.76", "10", "--set", "integrator=euler"]
             + ["--n", "32", "--strain", "0.05", "--snapshot", "0.05", "--workers", "1"])
        return main(["table", "--out", out])
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = ap.add_subparsers(dest="cmd", required=True)
    r = sub.add_parser("run")
    r.add_argument("--out", type=Path, required=True)
    r.add_argument("--label", required=True)
    r.add_argument("--point", nargs=2, type=float, action="append", required=True, metavar=("PHI", "SIGMA"))
    r.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    r.add_argument("--strain", type=float, default=12.0)
    r.add_argument("--n", type=int, default=500)
    r.add_argument("--seed", type=int, default=1)
    r.add_argument("--snapshot", type=float, action="append", default=[])
    r.add_argument("--kn-per-stress", action="store_true")
    r.add_argument("--max-wall-s", type=float, default=None)
    r.add_argument("--workers", type=int, default=max(1, os.cpu_count() or 1))
    t = sub.add_parser("table")
    t.add_argument("--out", type=Path, required=True)
    t.add_argument("--transient", type=float, default=None)
    a = ap.parse_args(argv)
    (cmd_run if a.cmd == "run" else cmd_table)(a)


if __name__ == "__main__":
    main()
