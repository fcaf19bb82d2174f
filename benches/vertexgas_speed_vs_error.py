"""ε error against N_MC and wall time for both estimators (Eq. 28 and λ-staged BAR).

Usage: python benches/vertexgas_speed_vs_error.py [--nv 32] [--mu 0.4] [--threads 2]
       python benches/vertexgas_speed_vs_error.py --collapse   (Eq. 28 at N_v = 128…1024, ε/N_v³)
References: the second virial (`freeenergy.second_virial`, accurate to O(N_v³ (B/A)²) in this
dilute case) and a long staged (BAR) run. Prints a Markdown table: estimator, budget, ε,
bootstrap error, |ε − ε_virial|, |ε − ε_BAR ref|, wall time.

The potential is H-stable (hard core h_HC = 0.15 under a −2 k_BT well): with the paper's
h_HC = 0.02 the same well makes the equilibrium of 32 vertices one collapsed cluster, which no
estimator samples in reasonable time (docs/vertex-gas.md, "Stability").
"""

import argparse
import time

import numpy as np

from forcespace import freeenergy as fe
from forcespace.potential import PairPotential


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--nv", type=int, default=32)
    ap.add_argument("--mu", type=float, default=0.4)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--collapse", action="store_true")
    a = ap.parse_args()
    # g2-like attractive well with a hard core thick enough for H-stability, cut at 2.
    pot = PairPotential.anisotropic_gaussian(-2.0, 0.6, 0.25, 0.6, 2.0, h_hc=0.15, h_co=1.5)
    if a.collapse:
        mus = np.array([0.3, 0.35, 0.4, 0.45, 0.5])
        scans = []
        for nv in (128, 256, 512, 768, 1024):
            t = time.perf_counter()
            s = fe.epsilon_uniform(pot, mus, nv, n_mc=2000, threads=a.threads, progress=False)
            scans.append(s)
            print(
                nv,
                f"{time.perf_counter() - t:.1f}s",
                " ".join(f"{e / nv**3:.3e}+-{r / nv**3:.1e}" for e, r in zip(s.eps, s.err)),
            )
        print("extrapolated eps(3000):", *fe.extrapolate(scans, 3000))
        return
    lam = fe.default_lambdas(12, 2.0)
    vir = fe.second_virial(pot, [a.mu], a.nv)["eps"][0]
    t = time.perf_counter()
    ref = fe.epsilon_staged(
        pot,
        [a.mu],
        a.nv,
        lambdas=lam,
        n_equil=500,
        n_samples=20000,
        thin=2,
        step=1.0,
        threads=a.threads,
        progress=False,
    )
    t_ref = time.perf_counter() - t
    print(
        f"N_v = {a.nv}, mu = {a.mu}; second virial: eps = {vir:.4f}; reference (BAR, 13 stages x 20000 "
        f"samples): eps = {ref.eps[0]:.4f} +- {ref.err[0]:.4f} ({t_ref:.1f} s)\n"
    )
    print("| estimator | budget | eps | bootstrap err | abs(eps - virial) | abs(eps - BAR ref) | wall s |")
    print("|---|---|---|---|---|---|---|")

    def row(name, budget, s, w):
        e = s.eps[0]
        print(
            f"| {name} | {budget} | {e:.4f} | {s.err[0]:.4f} | {abs(e - vir):.4f} | {abs(e - ref.eps[0]):.4f} | {w:.2f} |"
        )

    for n_mc in (1000, 10000, 100000):
        t = time.perf_counter()
        s = fe.epsilon_uniform(pot, [a.mu], a.nv, n_mc=n_mc, threads=a.threads, progress=False)
        row("Eq. 28", f"N_MC = {n_mc}", s, time.perf_counter() - t)
    for n in (250, 1000, 4000):
        t = time.perf_counter()
        s = fe.epsilon_staged(
            pot,
            [a.mu],
            a.nv,
            lambdas=lam,
            n_equil=200,
            n_samples=n,
            thin=2,
            step=1.0,
            threads=a.threads,
            seed=11,
            progress=False,
        )
        row("BAR (13 stages)", f"{n} samples/stage", s, time.perf_counter() - t)


if __name__ == "__main__":
    main()
