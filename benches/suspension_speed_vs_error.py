"""Speed against error of the simulator: φ = 0.76, σ = 10σ0 at several disp_max, Euler and
predictor–corrector. Tabulates wall time, steps/s and the change of the steady η_r and μ
relative to the finest setting, with their block-averaging errors.

Usage: python benches/suspension_speed_vs_error.py [--n 500] [--strain 10] [--transient 3]
Runs one simulation at a time (nice it: the machine is shared). Same seed for every setting.
"""

import argparse
import math
import time

import forcespace as fs

SETTINGS = [("pc", 2.5e-4), ("pc", 5e-4), ("pc", 1e-3), ("pc", 2e-3), ("euler", 5e-4), ("euler", 1e-3), ("euler", 2e-3)]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--n", type=int, default=500)
    ap.add_argument("--strain", type=float, default=10.0)
    ap.add_argument("--transient", type=float, default=3.0)
    ap.add_argument("--phi", type=float, default=0.76)
    ap.add_argument("--stress", type=float, default=10.0)
    ap.add_argument("--seed", type=int, default=0)
    a = ap.parse_args()
    rows = []
    for integ, dm in SETTINGS:
        t = time.perf_counter()
        r = fs.simulate(phi=a.phi, stress=a.stress, n=a.n, strain=a.strain, seed=a.seed, integrator=integ,
                        disp_max=dm, kn=1e4, transient=a.transient, progress=False)
        wall = time.perf_counter() - t
        s = r.summary
        rows.append((integ, dm, wall, s["steps"], s["steps_per_second"], s["viscosity"], s["viscosity_err"], s["mu"], s["mu_err"]))
        print(f"done {integ} {dm}: {wall:.1f}s, {s['steps']} steps, eta_r = {s['viscosity']:.2f} +- "
              f"{s['viscosity_err']:.2f}, mu = {s['mu']:.4f} +- {s['mu_err']:.4f}", flush=True)
    ref = rows[0]
    print(f"\nphi={a.phi} sigma={a.stress} N={a.n} strain={a.strain} transient={a.transient} kn=1e4 seed={a.seed}")
    print("| integrator | disp_max | wall (s) | steps | steps/s | η_r | Δη_r/η_r(ref) | μ | Δμ/μ(ref) |")
    print("|---|---|---|---|---|---|---|---|---|")
    for integ, dm, wall, steps, sps, eta, eta_e, mu, mu_e in rows:
        de = (eta - ref[5]) / ref[5]
        dmu = (mu - ref[7]) / ref[7]
        de_e = math.hypot(eta_e, ref[6]) / ref[5]
        dmu_e = math.hypot(mu_e, ref[8]) / ref[7]
        print(f"| {integ} | {dm:g} | {wall:.1f} | {steps} | {sps:.0f} | {eta:.2f} ± {eta_e:.2f} | {de:+.3f} ± {de_e:.3f} "
              f"| {mu:.3f} ± {mu_e:.3f} | {dmu:+.3f} ± {dmu_e:.3f} |")


if __name__ == "__main__":
    main()
