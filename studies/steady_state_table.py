"""Steady-state table of the simulator (issue 3): N = 500, φ ∈ {0.76, 0.78}, σ ∈ {1, 10, 100}σ0,
strain 10 (Euler, disp_max = 1e-3, the LF_DEM settings; k_n adapted for ≤ 3% overlap), one
results file per point, run on a process pool; then a Markdown table of η_r, μ, P, Z with
block-averaging errors after a transient of one third of the strain reached (≥ 1).

    python studies/steady_state_table.py --out runs/ --workers 2        # run (resumes), then tabulate
    python studies/steady_state_table.py --out runs/ --table-only       # tabulate what exists
    python studies/steady_state_table.py --smoke                        # N = 32, strain 0.05 (CI)

A point that is still running (or was stopped) is tabulated from the strain it reached, and the
table says so. Each N = 500, strain-10 run takes about 5–15 minutes of one core.
"""

from __future__ import annotations

import argparse
import os
import sys
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import _smoke

POINTS = [(0.76, 1.0), (0.76, 10.0), (0.76, 100.0), (0.78, 1.0), (0.78, 10.0), (0.78, 100.0)]


def run_point(args):
    import forcespace as fs

    phi, stress, out, strain, n = args
    path = Path(out) / f"table_phi{float(phi)}_s{float(stress)}.h5"
    resume = path.exists()
    fs.simulate(
        phi=phi,
        stress=stress,
        n=n,
        strain=strain,
        seed=1,
        integrator="euler",
        disp_max=1e-3,
        snapshot_strains=(0.6 * strain, 0.8 * strain, strain),
        results=str(path),
        resume=resume,
        progress=False,
    )
    return str(path)


def table(out: Path) -> str:
    from forcespace import io as fio
    from forcespace.simulate import steady_state_summary

    lines = [
        "| φ | σ/σ0 | outcome | strain reached | transient | η_r | μ | P/σ0 | Z |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for path in sorted(out.glob("table_phi*.h5")):
        with fio.open_results(path) as f:
            ((phi, s),) = fio.list_points(f)
            g = fio.point_group(f, phi, s)["simulation"]
            ts = fio.read_table(g, "timeseries")
            reached = float(ts["strain"][-1])
            tr = max(1.0, reached / 3.0)
            m = steady_state_summary(ts, tr)
            outcome = fio.read_attrs(g).get("outcome", "?")

        def v(k, d=3):
            return f"{m[k]:.{d}g} ± {m[k + '_err']:.2g}"

        lines.append(
            f"| {phi} | {s:g} | {outcome} | {reached:.2f} | {tr:.2f} | {v('viscosity', 4)} | {v('mu')} "
            f"| {v('particle_pressure')} | {v('contact_number')} |"
        )
    return "\n".join(lines)


def main(argv=None):
    argv = sys.argv[1:] if argv is None else argv
    if _smoke.requested(argv):  # the six points at N = 32 for a short strain
        argv = ["--out", str(_smoke.workdir() / "table"), "--n", "32", "--strain", "0.05", "--workers", "2"]
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=Path("runs"))
    ap.add_argument("--workers", type=int, default=max(1, (os.cpu_count() or 2)))
    ap.add_argument("--strain", type=float, default=10.0)
    ap.add_argument("--n", type=int, default=500)
    ap.add_argument("--table-only", action="store_true")
    a = ap.parse_args(argv)
    a.out.mkdir(parents=True, exist_ok=True)
    if not a.table_only:
        with ProcessPoolExecutor(a.workers) as ex:
            for p in ex.map(run_point, [(phi, s, str(a.out), a.strain, a.n) for phi, s in POINTS]):
                print("done:", p, flush=True)
    print(table(a.out))


if __name__ == "__main__":
    main()
