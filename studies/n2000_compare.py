"""The paper's size (issue 21, item 6): four points of the reference study at N = 2000 against
the shipped N = 500 study, through the main job's own stages.

    # the runs (resumable; strain 8, transient 3, a fresh packing per point, the decided defaults)
    forcespace simulate --phi 0.76 --stress 1 --n 2000 --strain 8 --transient 3 --seed 2001 \\
        --snapshot 3.5 --snapshot 4 ... --snapshot 8 --out runs/n2000/phi0.76_s1.h5
    python studies/n2000_compare.py pack --runs runs/n2000          # → data/n2000/<point>.h5
    python studies/n2000_compare.py compare [--out runs/n2000-val]  # the table
    python studies/n2000_compare.py --smoke     # a tiny run packed and compared (CI)

``pack`` converts every finished run ``RUNS/*.h5`` (one point each) into a shipped point file
(:func:`forcespace.store.reference.pack_point`: the series thinned, the summary over strain ≥ the
transient from the full series, the steady-state snapshots in float32) in ``data/n2000/``.
``compare`` joins them into one study file, runs ``forcespace pipeline`` (the quick preset's
stages, no live run) on it and on the same points of the shipped N = 500 study, and prints one
markdown table: η_r (η0), μ, P (σ0), Z and the Eq. 18 fit's H [1], ξ and I [<|f|>] with their
errors, per point and N, and the difference N = 2000 − N = 500 in combined errors.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import _smoke
import numpy as np
from _pipeline import run_quick

DATA = Path("data/n2000")
#: Laid over the pipeline's configuration by ``--smoke``: tiny Monte Carlo sizes.
SMOKE_TOML = "\n[tiling]\nsnapshots = 2\n\n[potential]\nn_boot = 2\n\n[montecarlo]\nn_vertices = 16\nn_mu = 5\nn_mc = 20\nsweeps = 20\n\n[execution]\nworkers = 1\n"


def cmd_pack(a):
    from forcespace import io
    from forcespace.store.reference import pack_point

    data = Path(a.data)
    data.mkdir(parents=True, exist_ok=True)
    for src in sorted(Path(a.runs).glob("*.h5")):
        try:
            with io.open_results(src, "r") as f:
                pts = io.list_points(f)
                if len(pts) != 1:
                    continue
                phi, sig = pts[0]
                attrs = io.read_attrs(io.point_group(f, phi, sig)["simulation"])
        except OSError:  # being written by its run
            print(f"{src.name}: running")
            continue
        outcome, params = attrs.get("outcome"), attrs.get("params", {})
        if isinstance(params, str):
            params = json.loads(params.removeprefix("json:"))
        dst = data / f"{io.point_name(phi, sig)}.h5"
        if outcome not in ("finished", "jammed", "stalled") or dst.exists():
            print(f"{src.name}: {outcome or 'running'}{' (packed)' if dst.exists() else ''}")
            continue
        m = pack_point(src, dst, phi, sig, transient=a.transient, seeds={"packing": int(params.get("seed", -1))})
        print(
            f"packed {dst}: {m['outcome']} at strain {m['final_strain']:.2f}, η_r = {m['viscosity']:.4g} ± "
            f"{m['viscosity_err']:.2g}, μ = {m['mu']:.3f} ± {m['mu_err']:.3f}, {m['n_snapshots']} snapshots"
        )


def _pipeline(input_file, points, out: Path, extra: str = ""):
    """The quick preset's stages on ``points`` of ``input_file`` (no live run) into ``out``."""
    out.mkdir(parents=True, exist_ok=True)
    phis = sorted({p for p, _ in points})
    sigs = sorted({s for _, s in points})
    cfg = out / "n2000-config.toml"
    cfg.write_text(
        f'[study]\nname = "n2000-compare"\nphi = {phis}\nsigma = {sigs}\n\n'
        f'[input]\nfile = "{input_file}"\n\n[live]\nstrain = 0.0\n' + extra
    )
    # At N = 2000 the Monte Carlo stage may refuse a box (exit code 1): the other stages stand.
    return run_quick(cfg, out / "results", plots=not extra)


def _rows(results, points):
    from forcespace import io, store

    rows = {}
    with io.open_results(results, "r") as f:
        for phi, sig in points:
            if (phi, sig) not in {tuple(map(float, p)) for p in io.list_points(f)}:
                continue
            g = io.point_group(f, phi, sig)
            s = store.read_summary(g)
            r = {k: (s.get(k), s.get(f"{k}_err")) for k in ("viscosity", "mu", "particle_pressure", "contact_number")}
            if "fit" in g and "eq18" in g["fit"]:
                v = io.read_table(g["fit"]["eq18"], "values")
                for k in ("H", "xi", "I"):
                    r[k] = (float(v[k][0]), float(v[f"{k}_err"][0]))
            rows[(phi, sig)] = r
    return rows


def cmd_compare(a):
    from forcespace import io
    from forcespace.store.reference import assemble

    files = sorted(Path(a.data).glob("*.h5"))
    points = []
    for p in files:
        with io.open_results(p, "r") as f:
            points += [tuple(map(float, q)) for q in io.list_points(f)]
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    study = out / "n2000-study.h5"
    assemble(
        files, study, {"name": "n2000", "phi": sorted({p for p, _ in points}), "sigma": sorted({s for _, s in points})}
    )
    extra = SMOKE_TOML if getattr(a, "smoke", False) else ""
    big = _rows(_pipeline(study.resolve(), points, out / "n2000", extra), points)
    small = _rows(_pipeline("reference", points, out / "n500", extra), points)
    keys = [
        ("viscosity", "η_r", 4),
        ("mu", "μ", 3),
        ("particle_pressure", "P/σ0", 3),
        ("contact_number", "Z", 3),
        ("H", "H", 3),
        ("xi", "ξ", 3),
        ("I", "I", 3),
    ]
    print("| point | N | " + " | ".join(k[1] for k in keys) + " |")
    print("|---|---|" + "---|" * len(keys))
    for pt in sorted(points):
        for label, rows in (("2000", big), ("500", small)):
            r = rows.get(pt, {})
            cells = [f"{r[k][0]:.{d}g} ± {r[k][1]:.2g}" if k in r and r[k][0] is not None else "—" for k, _, d in keys]
            print(f"| ({pt[0]:g}, {pt[1]:g}σ0) | {label} | " + " | ".join(cells) + " |")
        cells = []
        for k, _, _ in keys:
            b, s = big.get(pt, {}).get(k), small.get(pt, {}).get(k)
            if b and s and None not in (*b, *s):
                z = (b[0] - s[0]) / np.hypot(b[1], s[1])
                cells.append(f"{(b[0] - s[0]) / abs(s[0]):+.1%} ({z:+.1f}σ)")
            else:
                cells.append("—")
        print(f"| ({pt[0]:g}, {pt[1]:g}σ0) | Δ | " + " | ".join(cells) + " |")


def smoke() -> int:
    """A tiny run (N = 32, strain 0.3) packed and compared with the shipped N = 500 point, at
    tiny Monte Carlo sizes, in a temporary directory."""
    import forcespace as fs

    w = _smoke.workdir()
    (w / "runs").mkdir(parents=True, exist_ok=True)
    fs.simulate(
        phi=0.76,
        stress=1.0,
        n=32,
        strain=0.3,
        transient=0.1,
        snapshot_strains=(0.2, 0.25, 0.3),
        seed=1,
        results=str(w / "runs" / "phi0.76_s1.h5"),
        progress=False,
    )
    main(["pack", "--runs", str(w / "runs"), "--transient", "0.1", "--data", str(w / "data")])
    main(["compare", "--out", str(w / "val"), "--data", str(w / "data")], smoke=True)
    return 0


def main(argv=None, smoke=False):
    argv = sys.argv[1:] if argv is None else argv
    if _smoke.requested(argv):
        return globals()["smoke"]()
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = ap.add_subparsers(dest="cmd", required=True)
    p = sub.add_parser("pack")
    p.add_argument("--runs", default="runs/n2000")
    p.add_argument("--transient", type=float, default=3.0, help="strain discarded (the runs' --transient)")
    p.add_argument("--data", default=str(DATA), help="the packed points' directory (default data/n2000)")
    c = sub.add_parser("compare")
    c.add_argument("--out", default="runs/n2000-val")
    c.add_argument("--data", default=str(DATA), help="the packed points' directory (default data/n2000)")
    a = ap.parse_args(argv)
    a.smoke = smoke
    {"pack": cmd_pack, "compare": cmd_compare}[a.cmd](a)


if __name__ == "__main__":
    main()
