"""Run the simulations of the reference study (the ``reference`` preset) point by point, with the
pipeline's own simulation stage (same seeds, same snapshot strains, same keywords as
``forcespace pipeline --preset reference``), resumably, and report each point's state.

    python studies/reference_study.py [--preset reference-n2000] run --out runs/ref [--workers 2] [--max-wall-s 3600] \\
        [--point 0.76 10 ...] [--order cost|grid]
    python studies/reference_study.py status --out runs/ref
    python studies/reference_study.py --preset reference-n2000 cost [--out runs/n2000-study]
    python studies/reference_study.py pack --out runs/ref [--to data/reference-n500/points]
    python studies/reference_study.py assemble [--points data/reference-n500/points] \
        [--to python/forcespace/data/reference-n500.h5] [--max-snapshots 10]
    python studies/reference_study.py --smoke      # every subcommand on tiny work (CI)

Each point is ``OUT/points/<point>.h5`` (the pipeline's layout) with a checkpoint every strain
unit; rerunning continues every unfinished point. ``--max-wall-s`` ends a call of one point
after that many seconds (outcome ``wall_limit``, resumable), so that no single slow point holds
a worker for the whole session; ``--point`` restricts the run to given points, in the order
given. The wall time, steps and outcome of every call are logged in ``OUT/log.jsonl``.

``pack`` converts every point that ended (finished, jammed, stalled) and is not packed yet into a
shipped point file (:func:`forcespace.store.reference.pack_point`: the series thinned to 0.05
strain, the summary from the full series, the steady-state snapshots in float32), kept in the
repository outside the package; ``assemble`` joins them into the package's study file with at
most ``--max-snapshots`` snapshots per point (the size budget of the wheel).
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path

import _smoke

# The study this call works on (``--preset``): the N = 500 reference study (the default) or the
# N = 2000 study of the DST region (issue 30); set by main() before any worker starts, and passed
# to the workers with each job.
PRESET = "reference"


def _cfg(preset=None):
    from forcespace.config import load_config

    return load_config(preset=preset or PRESET)


def _ctx(cfg, phi, sigma, seed_index=0):
    """The pipeline's context of one point; ``seed_index`` k > 0 is the point's (k+1)-th seed
    (the study seed + k through the same hash), for the second seeds near the DST onset."""
    from forcespace.pipeline.runner import point_seed

    seed = point_seed(cfg.study.seed + seed_index, phi, sigma)
    return {"phi": phi, "sigma": sigma, "seed": seed, "input_file": ""}


# Points beyond the preset's grid that the study runs too (issue 21): σ = 2 and 5σ0 where the
# viscosity thickens, at the three area fractions of the DST onset.
# The N = 2000 study adds φ = 0.70 at 1, 10, 100 σ0 (a dilute anchor of the flow curves).
EXTRA = {
    "reference": [(phi, s) for phi in (0.76, 0.77, 0.78) for s in (2.0, 5.0)],
    "reference-n2000": [(0.70, s) for s in (1.0, 10.0, 100.0)],
}
# Where each study's packed points (the repository) and assembled file (the package: the wheel
# ships both; forcespace.reference_study("n2000") opens the second) live.
POINTS = {"reference": Path("data/reference-n500/points"), "reference-n2000": Path("data/reference-n2000/points")}
ASSEMBLED = {
    "reference": Path("python/forcespace/data/reference-n500.h5"),
    "reference-n2000": Path("python/forcespace/data/reference-n2000.h5"),
}
# Snapshots per point in the assembled file (the wheel's size budget, ≤ 60 MB in all).
MAX_SNAPSHOTS = {"reference": None, "reference-n2000": 4}


def _all_points(cfg):
    grid = [(phi, s) for phi in cfg.study.phi for s in cfg.study.sigma]
    return grid + [p for p in EXTRA.get(cfg.study.name, []) if p not in grid]


def run_point(job):
    phi, sigma, out, max_wall_s, seed_index, preset = job
    import copy

    from forcespace import io
    from forcespace.config import Config
    from forcespace.pipeline.runner import point_path
    from forcespace.pipeline.stages import run_simulation

    cfg = _cfg(preset)
    if max_wall_s:  # a limit of this call, not part of the configuration (nor of its hash)
        data = copy.deepcopy(cfg.data)
        data["simulation"]["extra"]["max_wall_s"] = max_wall_s
        cfg = Config(data, cfg.source)
    path = point_path(out, phi, sigma)
    path.parent.mkdir(parents=True, exist_ok=True)
    with io.open_results(path, "a") as f:
        io.point_group(f, phi, sigma, create=True)
    t0 = time.perf_counter()
    res = run_simulation(cfg, path, _ctx(cfg, phi, sigma, seed_index))
    wall = time.perf_counter() - t0
    with io.open_results(path, "r") as f:
        g = io.point_group(f, phi, sigma)["simulation"]
        ck = g["checkpoint"].attrs
        strain, steps = float(ck["strain"]), int(ck["step"])
    rec = {
        "phi": phi,
        "sigma": sigma,
        "wall_s": wall,
        "outcome": res["outcome"],
        "strain": strain,
        "steps": steps,
        "seed_index": seed_index,
        "time": time.strftime("%Y-%m-%dT%H:%M:%S"),
    }
    with open(Path(out) / "log.jsonl", "a") as log:
        log.write(json.dumps(rec) + "\n")
    return rec


def _state(out, phi, sigma):
    from forcespace import io
    from forcespace.pipeline.runner import point_path

    path = point_path(out, phi, sigma)
    if not path.exists():
        return None
    try:
        with io.open_results(path, "r") as f:
            g = io.point_group(f, phi, sigma)["simulation"]
            return {"outcome": io.read_attrs(g).get("outcome", "?"), "strain": float(g["checkpoint"].attrs["strain"])}
    except (KeyError, OSError):
        return None


# Rough cost order (cheap first): stresses then area fractions ascending; the points of the
# simulator's steady-state table (issue 12) first of all. At N = 2000: the DST onset (2–5 σ0 at
# 0.77–0.78) and the shear-jamming candidates (0.79 at ≥ 10 σ0, 0.78 at 100 σ0) first.
FIRST = {
    "reference": [(0.76, 1.0), (0.76, 10.0), (0.78, 1.0), (0.78, 10.0), (0.76, 100.0), (0.78, 100.0)],
    "reference-n2000": [
        (0.78, 2.0),
        (0.78, 5.0),
        (0.77, 2.0),
        (0.77, 5.0),
        (0.79, 10.0),
        (0.78, 3.0),
        (0.77, 3.0),
        (0.77, 1.0),
        (0.77, 10.0),
        (0.76, 2.0),
        (0.76, 3.0),
        (0.76, 5.0),
        (0.79, 30.0),
    ],
}


def cmd_run(a):
    cfg = _cfg()
    points = [tuple(p) for p in a.point] if a.point else _all_points(cfg)
    if not a.point and a.order == "cost":
        first = FIRST.get(cfg.study.name, [])
        points = [p for p in first if p in points] + sorted(
            (p for p in points if p not in first), key=lambda p: (p[1], p[0])
        )
    todo = []
    for phi, s in points:
        st = _state(a.out, phi, s)
        if st and st["outcome"] in ("finished", "jammed", "stalled"):
            continue
        todo.append((phi, s, str(a.out), a.max_wall_s, a.seed_index, PRESET))
    print(f"{len(todo)} points to run", flush=True)
    with ProcessPoolExecutor(a.workers) as ex:
        futs = {ex.submit(run_point, j): j for j in todo}
        for fu in as_completed(futs):
            try:
                print(json.dumps(fu.result()), flush=True)
            except Exception as e:  # report and go on with the other points
                print(f"point {futs[fu][:2]} failed: {e!r}", flush=True)


def _costs(out) -> dict:
    cost = {}
    log = Path(out) / "log.jsonl"
    if log.exists():
        for line in log.read_text().splitlines():
            r = json.loads(line)
            cost[(r["phi"], r["sigma"])] = cost.get((r["phi"], r["sigma"]), 0.0) + r["wall_s"]
    return cost


def cmd_pack(a):
    from forcespace import io
    from forcespace.pipeline.runner import point_path
    from forcespace.store.reference import pack_point

    cfg = _cfg()
    a.to.mkdir(parents=True, exist_ok=True)
    cost = _costs(a.out)
    for phi, s in _all_points(cfg):
        st = _state(a.out, phi, s)
        dst = a.to / f"{io.point_name(phi, s)}.h5"
        if st is None or st["outcome"] not in ("finished", "jammed", "stalled") or dst.exists():
            continue
        ctx = _ctx(cfg, phi, s, a.seed_index)
        m = pack_point(
            point_path(a.out, phi, s),
            dst,
            phi,
            s,
            transient=cfg.simulation.transient,
            cost_s=cost.get((phi, s), float("nan")),
            seeds={"packing": ctx["seed"] % 2**31},
        )
        print(
            f"packed {dst.name}: {m['outcome']} at strain {m['final_strain']:.2f}, eta_r = "
            f"{m['viscosity']:.4g} ± {m['viscosity_err']:.2g}, mu = {m['mu']:.3f} ± {m['mu_err']:.3f}, "
            f"{m['n_snapshots']} snapshots, {dst.stat().st_size / 1e6:.2f} MB",
            flush=True,
        )


def cmd_assemble(a):
    import forcespace
    from forcespace.store.reference import assemble

    cfg = _cfg()
    study = {
        "name": cfg.study.name,
        "phi": sorted({p for p, _ in _all_points(cfg)}),
        "sigma": sorted({s for _, s in _all_points(cfg)}),
        "seed": cfg.study.seed,
        "simulation": cfg.data["simulation"],
        "package_version": forcespace.__version__,
        "regenerate": f"forcespace pipeline --preset {cfg.study.name} --out DIR  (docs/reference-study.md)",
    }
    a.to.parent.mkdir(parents=True, exist_ok=True)
    keep = a.max_snapshots if a.max_snapshots is not None else MAX_SNAPSHOTS.get(cfg.study.name)
    n = assemble(sorted(a.points.glob("*.h5")), a.to, study, max_snapshots=keep)
    print(f"{a.to}: {n} points, {a.to.stat().st_size / 1e6:.1f} MB")


def point_rule(path) -> str:
    """Which stiffness rule ran the point file ``path``: "first" (:data:`forcespace.params.
    FIRST_STIFFNESS_RULE`), "default" (today's defaults of its three keys) or the three values."""
    import json

    from forcespace import io
    from forcespace.params import FIRST_STIFFNESS_RULE, PARAMETERS

    with io.open_results(path, "r") as f:
        (pt,) = io.list_points(f)
        params = io.read_attrs(io.point_group(f, *pt)["simulation"]).get("params", {})
    if isinstance(params, str):
        params = json.loads(params.removeprefix("json:"))
    got = {k: params.get(k) for k in FIRST_STIFFNESS_RULE}
    if got == FIRST_STIFFNESS_RULE:
        return "first"
    if got == {k: PARAMETERS[k].default for k in FIRST_STIFFNESS_RULE}:
        return "default"
    return ", ".join(f"{k} {v}" for k, v in got.items())


def cmd_table(a):
    import forcespace as fs
    from forcespace import io
    from forcespace.store.reference import assemble

    paths = sorted(a.points.glob("*.h5"))
    rules = {}
    for p in paths:
        with io.open_results(p, "r") as f:
            (pt,) = io.list_points(f)
        rules[tuple(map(float, pt))] = point_rule(p)
    import tempfile

    tmp = Path(tempfile.mkdtemp()) / "all.h5"
    assemble(paths, tmp, {"name": "table"}, max_snapshots=0)
    rows = []
    for r in fs.reference_study(tmp).table():

        def v(k, d=3, r=r):
            return f"{r[k]:.{d}g} ± {r[k + '_err']:.2g}"

        cost = r.get("cost_s", float("nan")) / 60.0
        steps = r.get("steps", float("nan"))
        kn, ov = r.get("kn_steady", float("nan")), r.get("max_overlap_steady", float("nan"))
        rows.append(
            f"| {r['phi']:.2f} | {r['sigma']:g} | {r['outcome']} | {r['final_strain']:.2f} | {v('viscosity', 4)} | "
            f"{v('mu')} | {v('particle_pressure')} | {v('N1', 2)} | {v('contact_number')} | {kn:.4g} | "
            f"{100 * ov:.2f}% | {rules.get((float(r['phi']), float(r['sigma'])), '?')} | {r.get('seed', '—')} | "
            f"{steps / 1e3:.0f}k | {cost:.1f} |"
        )
    print(
        "| φ | σ/σ0 | outcome | strain | η_r | μ | P/σ0 | N1/σ0 | Z | k_n | largest overlap | rule | seed | steps | wall (core-min) |\n"
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"
    )
    print("\n".join(rows))
    if a.against:
        _against(fs.reference_study(tmp), fs.reference_study(a.against), _cfg().simulation.n_particles)


def _against(study, other, n_this) -> None:
    """Markdown: each point of ``study`` beside the same point of ``other`` (η_r, μ, P, Z) and
    their difference in combined errors (``study`` − ``other``)."""
    import math

    keys = (("viscosity", "η_r"), ("mu", "μ"), ("particle_pressure", "P/σ0"), ("contact_number", "Z"))
    n_other = other.info.get("simulation", {}).get("n_particles", "?")
    print(f"\n| φ | σ/σ0 | quantity | N = {n_this} | N = {n_other} | Δ (combined errors) |\n|---|---|---|---|---|---|")
    for phi, sig in study.points:
        try:
            o = other.summary(phi, sig)
        except Exception:
            continue
        t = study.summary(phi, sig)
        for k, name in keys:
            x, ex, y, ey = t[k], t[k + "_err"], o[k], o[k + "_err"]
            d = (x - y) / math.hypot(ex, ey) if ex > 0 or ey > 0 else float("nan")
            print(
                f"| {phi:.2f} | {sig:g} | {name} | {x:.4g} ± {ex:.2g} | {y:.4g} ± {ey:.2g} | {100 * (x / y - 1):+.1f}% ({d:+.1f}σ) |"
            )


def cmd_cost(a):
    """The study's cost before it runs (issue 35, item 4): per point the simulator's cost model,
    :func:`forcespace.pipeline.cost.point_seconds` (the N = 500 study's steps per strain at the point,
    interpolated where it has none or jammed, × the steps ratio of this preset's N × the measured
    seconds per step at N) × the preset's strain; two at a time × TWO_AT_A_TIME; and, for the
    points that ran (``OUT/log.jsonl``), the measured steps and wall. Markdown."""
    from forcespace.pipeline import cost as model
    from forcespace.run import size

    cfg = _cfg()
    n, strain = cfg.simulation.n_particles, cfg.simulation.strain
    cost = _costs(a.out) if a.out else {}
    steps_done = {}
    if a.out and (Path(a.out) / "log.jsonl").exists():
        for line in (Path(a.out) / "log.jsonl").read_text().splitlines():
            r = json.loads(line)
            if r["outcome"] != "wall_limit":
                steps_done[(r["phi"], r["sigma"])] = (r["steps"], r["strain"], r["outcome"])
    print(
        f"| φ | σ/σ0 | steps/strain (N = 500 study, model) | estimate at N = {n} (steps/strain, core-min) | "
        "measured steps/strain | measured wall (min) | outcome |"
    )
    print("|---|---|---|---|---|---|---|")
    total = 0.0
    for phi, sig in sorted(_all_points(cfg)):
        sps = model.point_steps_per_strain(phi, sig)
        est = model.point_seconds(phi, sig, n, strain) / 60.0
        total += est
        done = steps_done.get((phi, sig))
        meas = f"{done[0] / done[1]:.3g}" if done and done[1] > 0 else "—"
        wall = f"{cost[(phi, sig)] / 60:.1f}" if (phi, sig) in cost else "—"
        print(
            f"| {phi:.2f} | {sig:g} | {sps:.3g} | {sps * size.steps_ratio(n):.3g}, {est:.1f} | {meas} | {wall} | "
            f"{done[2] if done else '—'} |"
        )
    print(
        f"\nestimated total: {total:.0f} core-min ({total / 60:.1f} core-hours) over {len(_all_points(cfg))} points, "
        f"{1 / size.step_seconds(n):.0f} steps/s per core at N = {n}; two at a time on two cores ≈ "
        f"{total / 60 / 2 * size.TWO_AT_A_TIME:.1f} hours of wall (a point that jams stops early)"
    )


def cmd_status(a):
    cfg = _cfg()
    sigmas = sorted({s for _, s in _all_points(cfg)})
    print("      " + " | ".join(f"{s:>14g}" for s in sigmas))
    for phi in sorted({p for p, _ in _all_points(cfg)}):
        row = []
        for s in sigmas:
            st = _state(a.out, phi, s) if (phi, s) in _all_points(cfg) else None
            row.append("       -      " if st is None else f"{st['outcome'][:8]:>8} {st['strain']:5.2f}")
        print(f"{phi:.2f}: " + " | ".join(row))


def smoke() -> int:
    """Every subcommand on tiny work, in a temporary directory: ``run`` of one point stopped after
    a second of simulation (``--max-wall-s``, resumable), ``status``, ``cost``, ``pack`` (nothing
    ended yet), and ``assemble`` and ``table`` of two stored points of data/reference-n500."""
    import shutil

    w = _smoke.workdir()
    out = str(w / "ref")
    main(["run", "--out", out, "--point", "0.76", "1", "--max-wall-s", "1", "--workers", "1"])
    main(["status", "--out", out])
    main(["cost", "--out", out])
    main(["pack", "--out", out, "--to", str(w / "packed")])
    pts = w / "points"
    pts.mkdir()
    stored = Path(__file__).resolve().parent.parent / POINTS["reference"]
    for name in ("phi=0.7600_sigma=1.h5", "phi=0.7800_sigma=10.h5"):
        shutil.copy(stored / name, pts / name)
    main(["assemble", "--points", str(pts), "--to", str(w / "study.h5"), "--max-snapshots", "1"])
    main(["table", "--points", str(pts)])
    return 0


def main(argv=None):
    global PRESET
    argv = sys.argv[1:] if argv is None else argv
    if _smoke.requested(argv):
        return smoke()
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument(
        "--preset", choices=sorted(EXTRA), default="reference", help="the study (default: reference, N = 500)"
    )
    sub = ap.add_subparsers(dest="cmd", required=True)
    r = sub.add_parser("run")
    r.add_argument("--out", type=Path, required=True)
    r.add_argument("--workers", type=int, default=max(1, os.cpu_count() or 1))
    r.add_argument("--max-wall-s", type=float, default=None)
    r.add_argument("--point", nargs=2, type=float, action="append", default=[], metavar=("PHI", "SIGMA"))
    r.add_argument("--order", choices=["cost", "grid"], default="cost")
    r.add_argument("--seed-index", type=int, default=0, help="0: the study's seed; k > 0: a (k+1)-th seed (own --out)")
    c = sub.add_parser("cost")
    c.add_argument("--out", type=Path, default=None, help="the run directory (its log.jsonl: measured costs)")
    s = sub.add_parser("status")
    s.add_argument("--out", type=Path, required=True)
    p = sub.add_parser("pack")
    p.add_argument("--out", type=Path, required=True)
    p.add_argument("--to", type=Path, default=None, help="default: the preset's points directory")
    p.add_argument("--seed-index", type=int, default=0, help="the --seed-index the points ran with")
    m = sub.add_parser("assemble")
    m.add_argument("--points", type=Path, default=None, help="default: the preset's points directory")
    m.add_argument("--to", type=Path, default=None, help="default: the preset's study file")
    m.add_argument("--max-snapshots", type=int, default=None, help="default: all (N = 500), 4 (N = 2000)")
    t = sub.add_parser("table")
    t.add_argument("--points", type=Path, default=None, help="default: the preset's points directory")
    t.add_argument("--against", default=None, help="another study (a name of forcespace.reference.STUDIES or a path)")
    a = ap.parse_args(argv)
    PRESET = a.preset
    for key, table in (("to", ASSEMBLED if a.cmd == "assemble" else POINTS), ("points", POINTS)):
        if getattr(a, key, "") is None:
            setattr(a, key, table[PRESET])
    {
        "run": cmd_run,
        "cost": cmd_cost,
        "status": cmd_status,
        "pack": cmd_pack,
        "assemble": cmd_assemble,
        "table": cmd_table,
    }[a.cmd](a)


if __name__ == "__main__":
    main()
