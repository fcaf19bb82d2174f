"""ε(μ) at N_v = 3000 on 20 μ values (issue 5's budget: ≤ 15 minutes on the 2-core machine), and
the N_v scaling behind Eq. 27: the same grid at smaller N_v, the N_v³ extrapolation to 3000 and a
fitted power law ε ∝ N_v^p, both against the direct N_v = 3000 result.

    python studies/vertexgas_eps_scan.py                       # defaults below, prints Markdown
    python studies/vertexgas_eps_scan.py --n-mc 1000 --small 256,512,1024 --threads 2

Potential: the benchmark case of `benches/benches/vertexgas.rs` (g2-like anisotropic well of
amplitude −2 k_BT, widths 0.15 / 0.06 along θ = 0.6, hard core h_HC = 0.02, Fermi cut-off
h_CO = 8, steepness 3, truncated at range 10), σ = 15. μ = 0.12, 0.14, …, 0.50 (at μ > 0.50 half
the box width is below the range 10). Estimator: Eq. 28 (uniform configurations, log-mean-exp,
bootstrap error); at N_v = 3000 the λ-staged estimator does not fit in the budget (one sweep of
3000 trials takes ~0.1 s, a converged BAR chain set needs ~10⁴ sweeps per μ).
"""

from __future__ import annotations

import argparse
import sys
import time

import _smoke

import numpy as np

from forcespace import freeenergy as fe
from forcespace.potential import PairPotential


def potential() -> PairPotential:
    return PairPotential.anisotropic_gaussian(-2.0, 0.15, 0.06, 0.6, 10.0, h_hc=0.02, h_co=8.0)


def main(argv=None):
    argv = sys.argv[1:] if argv is None else argv
    if _smoke.requested(argv):  # tiny N_v and N_MC
        argv = ["--nv", "64", "--n-mc", "20", "--small", "16,32", "--small-n-mc", "20", "--threads", "1"]
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--nv", type=int, default=3000)
    ap.add_argument("--n-mc", type=int, default=1000, help="uniform configurations per μ at --nv")
    ap.add_argument("--small", default="256,512,1024", help="smaller N_v for the scaling ('' = none)")
    ap.add_argument("--small-n-mc", type=int, default=2000)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--seed", type=int, default=0)
    a = ap.parse_args(argv)
    mus = np.round(np.arange(0.12, 0.5001, 0.02), 4)
    pot = potential()

    t0 = time.perf_counter()
    big = fe.epsilon_uniform(pot, mus, a.nv, n_mc=a.n_mc, threads=a.threads, seed=a.seed, progress=False)
    t_big = time.perf_counter() - t0
    print(
        f"N_v = {a.nv}, {len(mus)} μ values, N_MC = {a.n_mc} each, {a.threads} threads: "
        f"{t_big:.1f} s wall ({t_big / 60:.2f} min)\n"
    )

    small = []
    for nv in [int(x) for x in a.small.split(",") if x.strip()]:
        t = time.perf_counter()
        small.append(fe.epsilon_uniform(pot, mus, nv, n_mc=a.small_n_mc, threads=a.threads, seed=a.seed, progress=False))
        print(f"N_v = {nv}: {time.perf_counter() - t:.1f} s (N_MC = {a.small_n_mc})")

    head = "| μ | ε(3000) direct | ± |"
    rows = [[f"{m:.2f}", f"{e:.2f}", f"{r:.2f}"] for m, e, r in zip(mus, big.eps, big.err)]
    if len(small) >= 2:
        ex, ex_err = fe.extrapolate(small, a.nv)
        nvs = np.array([s.n_vertices for s in small] + [a.nv], dtype=float)
        # Power law from the small N_v only: log|ε| = p log N_v + c (ε < 0 for this well).
        p = np.empty(len(mus))
        pl = np.empty(len(mus))
        for k in range(len(mus)):
            y = np.array([s.eps[k] for s in small])
            if np.all(y < 0):
                c1, c0 = np.polyfit(np.log(nvs[:-1]), np.log(-y), 1)
                p[k], pl[k] = c1, -np.exp(c0 + c1 * np.log(a.nv))
            else:
                p[k] = pl[k] = np.nan
        head += " Eq. 27 (N_v³) from the two largest small N_v | ± | fitted p | power-law ε(3000) |"
        for k, r in enumerate(rows):
            r += [f"{ex[k]:.1f}", f"{ex_err[k]:.1f}", f"{p[k]:.3f}", f"{pl[k]:.1f}"]
        for s in small:
            head += f" ε({s.n_vertices}) |"
            for k, r in enumerate(rows):
                r.append(f"{s.eps[k]:.3f} ± {s.err[k]:.3f}")
    print()
    print(head)
    print("|" + "|".join(["---"] * (head.count("|") - 1)) + "|")
    for r in rows:
        print("| " + " | ".join(r) + " |")


if __name__ == "__main__":
    main()
