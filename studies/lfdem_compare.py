"""Our simulator against LF_DEM at the conditions of the LF_DEM sample run
(shared/reference/lfdem-sample, copied to tests/data/lfdem): N = 500, φ = 0.78, σ = 10σ0,
Euler, disp_max = 1e-3, k_n = 1e4, k_t = 0.5 k_n, μ_f = 1, δ = 1e-3, λ = 0.02, from a fresh
random packing to strain 1.15 (the sample's length; it has not reached steady state).

The two codes start from different random packings, so only statistics can be compared: for a
strain window (default 0.3 … 1.15) the window means of η_r (rows are 0.01 strain apart in both
codes, so the row mean of σ/γ̇ is σ/⟨γ̇⟩_time, the rheometer's viscosity; the row mean of γ̇ gives
the less noisy σ/⟨γ̇⟩_γ), P, μ, N1 and Z of LF_DEM are set against the spread of the same window means over an
ensemble of our runs (different seeds). A quantity agrees when LF_DEM lies within two ensemble
standard deviations of the ensemble mean.

    python studies/lfdem_compare.py --seeds 1 2 3 4 5 --workers 2 --out runs/lfdem_compare
    python studies/lfdem_compare.py --smoke       # two seeds at N = 32, strain 0.1 (CI)

Each run takes ≈ 5–10 min of one core. Results files are kept in --out (a finished seed is not
rerun); the table is printed as Markdown.
"""

from __future__ import annotations

import argparse
import math
import sys
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import _smoke
import numpy as np

ROOT = Path(__file__).resolve().parent.parent
SAMPLE = ROOT / "tests" / "data" / "lfdem" / "D2N500VF0.78Bidi1.4_0.5Square_1__params_stress10r_shear"
QUANTITIES = ("eta_row_mean", "eta_rate_mean", "particle_pressure", "mu", "N1", "contact_number")
LABELS = {
    "eta_row_mean": "η_r = σ/⟨γ̇⟩_time (row mean of σ/γ̇)",
    "eta_rate_mean": "σ/⟨γ̇⟩_γ (row mean of γ̇)",
    "particle_pressure": "P/σ0",
    "mu": "μ = ⟨σ_xy⟩/⟨P⟩",
    "N1": "N1/σ0",
    "contact_number": "Z",
}


def window_means(strain, stress, shear_rate, pressure, n1, z, lo, hi) -> dict:
    """Window means over rows with lo ≤ strain ≤ hi (shear stress σ0, rate, pressure σ0, N1 σ0,
    contact number)."""
    m = (strain >= lo) & (strain <= hi + 1e-9)
    if m.sum() < 5:
        raise ValueError(f"only {int(m.sum())} rows in the strain window [{lo}, {hi}]")
    eta = stress[m] / shear_rate[m]
    return {
        "eta_row_mean": float(np.mean(eta)),
        "eta_rate_mean": float(np.mean(stress[m]) / np.mean(shear_rate[m])),
        "particle_pressure": float(np.mean(pressure[m])),
        "mu": float(np.mean(stress[m]) / np.mean(pressure[m])),
        "N1": float(np.mean(n1[m])),
        "contact_number": float(np.mean(z[m])),
        "rows": int(m.sum()),
    }


def lfdem_window(lo, hi) -> dict:
    from forcespace.lfdem import lfdem_files, read_lfdem_timeseries

    cols, _ = read_lfdem_timeseries(lfdem_files(SAMPLE))
    return window_means(
        cols["strain"],
        cols["shear_stress"],
        cols["shear_rate"],
        cols["particle_pressure"],
        cols["N1"],
        cols["contact_number"],
        lo,
        hi,
    )


def run_seed(args):
    import forcespace as fs

    seed, out, strain, n = args
    path = Path(out) / f"lfdem_case_seed{seed}.h5"
    done = path.with_suffix(".done")
    if not done.exists():
        fs.simulate(
            phi=0.78,
            stress=10.0,
            n=n,
            strain=strain,
            seed=seed,
            integrator="euler",
            disp_max=1e-3,
            kn=1e4,
            kt_ratio=0.5,
            mu_f=1.0,
            delta=1e-3,
            lambda_=0.02,
            results=str(path),
            resume=path.exists(),
            progress=False,
        )
        done.write_text("finished\n")
    return str(path)


def our_window(path, lo, hi) -> dict:
    from forcespace import io as fio

    with fio.open_results(path) as f:
        ((phi, s),) = fio.list_points(f)
        ts = fio.read_table(fio.point_group(f, phi, s)["simulation"], "timeseries")
    return window_means(
        ts["strain"],
        ts["shear_stress"],
        ts["shear_rate"],
        ts["particle_pressure"],
        ts["N1"],
        ts["contact_number"],
        lo,
        hi,
    )


def main(argv=None):
    argv = sys.argv[1:] if argv is None else argv
    if _smoke.requested(argv):  # two seeds at N = 32 to strain 0.1, the window [0.02, 0.1]
        argv = ["--seeds", "1", "2", "--workers", "2", "--n", "32", "--strain", "0.1", "--window", "0.02", "0.1"]
        argv += ["--out", str(_smoke.workdir() / "lfdem_compare")]
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, nargs="+", default=[1, 2, 3, 4, 5])
    ap.add_argument("--workers", type=int, default=1)
    ap.add_argument("--out", type=Path, default=Path("runs/lfdem_compare"))
    ap.add_argument("--window", type=float, nargs=2, default=(0.3, 1.15), metavar=("LO", "HI"))
    ap.add_argument("--strain", type=float, default=1.15)
    ap.add_argument("--n", type=int, default=500, help="particles (the LF_DEM case: 500)")
    a = ap.parse_args(argv)
    lo, hi = a.window
    a.out.mkdir(parents=True, exist_ok=True)
    jobs = [(s, str(a.out), a.strain, a.n) for s in a.seeds]
    with ProcessPoolExecutor(a.workers) as ex:
        paths = list(ex.map(run_seed, jobs))
    ref = lfdem_window(lo, hi)
    ours = [our_window(p, lo, hi) for p in paths]
    print(
        f"Strain window [{lo}, {hi}]: LF_DEM sample ({ref['rows']} rows) against {len(ours)} runs of ours "
        f"(seeds {', '.join(map(str, a.seeds))}), N = {a.n}, φ = 0.78, σ = 10σ0, Euler, disp_max = 1e-3, k_n = 1e4\n"
    )
    head = (
        "| quantity | LF_DEM | ours: "
        + " | ".join(f"seed {s}" for s in a.seeds)
        + " | ours: mean ± sd | (LF_DEM − mean)/sd |"
    )
    print(head)
    print("|" + "---|" * (4 + len(a.seeds)))
    for q in QUANTITIES:
        v = np.array([o[q] for o in ours])
        mean = float(v.mean())
        sd = float(v.std(ddof=1)) if len(v) > 1 else math.nan
        z = (ref[q] - mean) / sd if sd > 0 else math.nan
        cells = " | ".join(f"{x:.4g}" for x in v)
        print(f"| {LABELS[q]} | {ref[q]:.4g} | {cells} | {mean:.4g} ± {sd:.2g} | {z:+.2f} |")


if __name__ == "__main__":
    main()
