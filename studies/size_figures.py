"""Figs. 7–10 and 12 in the supplement's unit at both sizes (issue 31): the main job's force-space
stages (tiling → g2 → the Eq. 18 fit → the lobe angles; the quick preset's settings, heights in
``force_unit = "supplement"``: σ_xy·L_2000/15, so Γyy = 15 at N = 2000 and 7.5 at N = 500) on the
shipped N = 500 study and on every N = 2000 point packed so far, drawn on one figure per number.

    python studies/size_figures.py run --out runs/size-figures        # both pipelines (resumable)
    python studies/size_figures.py figures --out runs/size-figures --to docs/validation
    python studies/size_figures.py table --out runs/size-figures      # H, ξ, I, θ1, θ2 per point and N
    python studies/size_figures.py --smoke      # tiny sizes on one point (CI)

The N = 2000 points are those of ``data/n2000/`` (strain 8, the first stiffness rule, explicit
Euler) and of ``data/reference-n2000/points/`` (the N = 2000 study); where both hold a point the
study's wins. Each point records its rule in its stored ``params``; the table names the source.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import _smoke
import numpy as np
from _n2000 import N2000_SOURCES, assemble_n2000
from _pipeline import run_quick, toml_text

#: Laid over the quick preset (both sizes): the supplement's unit, each point's own Monte Carlo
#: box with the image sum (the Monte Carlo is not drawn here, but the stages run as the main
#: job's), no live run. Section → keys; ``--smoke`` adds :data:`SMOKE`.
CONFIG = {
    "tiling": {"force_unit": "supplement"},
    "montecarlo": {"box": "data", "images": True},
    "live": {"strain": 0.0},
}

#: Laid over CONFIG by ``--smoke``: tiny Monte Carlo sizes (the point is chosen by the run).
SMOKE = {
    "potential": {"n_boot": 2},
    "montecarlo": {"n_vertices": 16, "n_mu": 5, "n_mc": 20, "sweeps": 20},
}


def _run_pipeline(out: Path, input_file, n: int, snapshots: int, workers: int, point=None) -> Path:
    """The quick preset's stages with :data:`CONFIG` on ``input_file`` (every point, or only
    ``point`` = (φ, σ) with :data:`SMOKE`'s sizes) into ``out/results``."""
    sections = {
        "study": {"name": f"size-figures-n{n}"},
        "input": {"file": str(input_file)},
        "simulation": {"n_particles": n},
        "tiling": {**CONFIG["tiling"], "snapshots": snapshots},
        "montecarlo": dict(CONFIG["montecarlo"]),
        "live": CONFIG["live"],
        "execution": {"workers": workers},
    }
    if point is not None:
        sections["study"].update(phi=[point[0]], sigma=[point[1]])
        sections["potential"] = SMOKE["potential"]
        sections["montecarlo"].update(SMOKE["montecarlo"])
    out.mkdir(parents=True, exist_ok=True)
    cfg = out / "config-size.toml"
    cfg.write_text(toml_text(sections))
    return run_quick(cfg, out / "results")


def cmd_run(a):
    out = Path(a.out)
    study = (out / "n2000" / "input.h5").resolve()
    pts = assemble_n2000(study, a.sources, name="n2000-size-figures")
    point = min(pts) if a.smoke else None  # a point both sizes hold
    _run_pipeline(out / "n2000", study, 2000, a.snapshots, a.workers, point)
    _run_pipeline(out / "n500", "reference", 500, a.snapshots, a.workers, point)


def _results(out: Path) -> dict:
    res = {f"N = {n}": out / f"n{n}" / "results" / "results.h5" for n in (500, 2000)}
    missing = [str(p) for p in res.values() if not p.exists()]
    if missing:
        raise SystemExit(f"no results file {', '.join(missing)}: run `size_figures.py run --out {out}` first")
    return res


def cmd_figures(a):
    from forcespace.plots.figures import write_size_figures

    for p in write_size_figures(_results(Path(a.out)), a.to):
        print(p)


def cmd_table(a):
    from forcespace import io, store

    res = _results(Path(a.out))
    keys = ("H", "xi", "I")
    print("| φ | σ/σ0 | N | N_v | Γyy | H | ξ | I | θ1 (°) | θ2 (°) |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    rows = {}
    for label, path in res.items():
        with io.open_results(path, "r") as f:
            for phi, sig in io.list_points(f):
                g = io.point_group(f, phi, sig)
                cells = []
                t = store.read_tiling_summary(g["tiling"]) if "tiling" in g else {}
                cells.append(f"{t['n_vertices']:.0f}" if "n_vertices" in t else "—")
                cells.append(f"{t['sigma']:.3g}" if "sigma" in t else "—")
                fit = store.read_fit_summary(g["fit"]) if "fit" in g else {}
                for k in keys:
                    cells.append(f"{fit[k]:.4g} ± {fit.get(k + '_err', np.nan):.2g}" if k in fit else "—")
                g2 = store.read_g2_summary(g["g2"]) if "g2" in g else {}
                for k in ("theta1", "theta2"):
                    cells.append(f"{g2[k]:.0f} ± {g2.get(k + '_err', np.nan):.1f}" if k in g2 else "—")
                rows[(float(phi), float(sig), label)] = cells
    for (phi, sig, label), cells in sorted(rows.items(), key=lambda kv: (kv[0][0], kv[0][1], len(kv[0][2]), kv[0][2])):
        print(f"| {phi:.2f} | {sig:g} | {label.removeprefix('N = ')} | " + " | ".join(cells) + " |")


def smoke() -> int:
    """Both pipelines on one point each at tiny Monte Carlo sizes, 2 snapshots, and the figures,
    in a temporary directory."""
    w = _smoke.workdir() / "size-figures"
    main(["run", "--out", str(w), "--snapshots", "2", "--workers", "1"], smoke=True)
    main(["figures", "--out", str(w), "--to", str(w / "figures")])
    main(["table", "--out", str(w)])
    return 0


def main(argv=None, smoke=False):
    argv = sys.argv[1:] if argv is None else argv
    if _smoke.requested(argv):
        return globals()["smoke"]()
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = ap.add_subparsers(dest="cmd", required=True)
    r = sub.add_parser("run")
    r.add_argument("--out", default="runs/size-figures")
    r.add_argument("--snapshots", type=int, default=10, help="steady-state snapshots tiled per point (default 10)")
    r.add_argument("--workers", type=int, default=2)
    r.add_argument("--sources", nargs="+", type=Path, default=list(N2000_SOURCES), help="N = 2000 point directories")
    fg = sub.add_parser("figures")
    fg.add_argument("--out", default="runs/size-figures")
    fg.add_argument("--to", default="docs/validation", help="the figures' directory")
    t = sub.add_parser("table")
    t.add_argument("--out", default="runs/size-figures")
    a = ap.parse_args(argv)
    a.smoke = smoke
    {"run": cmd_run, "figures": cmd_figures, "table": cmd_table}[a.cmd](a)
    return 0


if __name__ == "__main__":
    sys.exit(main())
