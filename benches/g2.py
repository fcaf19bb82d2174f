"""g2 of 3000 vertices in the force box Γ(μ = 0.3), σ = 15 (docs/conventions.md), |h| ≤ 10:
the Rust kernel (forcespace.correlation.pair_counts: rayon, cell lists) against the numpy brute
force (pair_counts_numpy), radial (200 rings) and 2D (200 × 200 bins). Checks the counts agree
and prints the times and their ratio, measured in the same run.

Run: python benches/g2.py [--n 3000] [--repeat 3]
"""

import argparse
import os
import time

import numpy as np

from forcespace.correlation import pair_counts, pair_counts_numpy


def best_of(fun, repeat):
    ts = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fun()
        ts.append(time.perf_counter() - t0)
    return min(ts), out


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--n", type=int, default=3000)
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    sigma, mu = 15.0, 0.3
    gamma = np.array([[-sigma, sigma / mu], [-sigma / mu, sigma]])
    pts = np.random.default_rng(0).random((args.n, 2)) @ gamma.T
    print(
        f"N = {args.n}, mu = {mu}, sigma = {sigma}, |h| <= 10, RAYON_NUM_THREADS = "
        f"{os.environ.get('RAYON_NUM_THREADS', 'default')}, cpus = {os.cpu_count()}"
    )
    for name, grid, kw in (
        ("radial 200", "polar", dict(h_max=10.0, bins=200, n_theta=1)),
        ("2D 200x200", "cartesian", dict(h_max=10.0, bins=200)),
    ):
        tr, (cr, _, _) = best_of(lambda: pair_counts(pts, gamma, grid, **kw), args.repeat)
        tn, (cn, _, _) = best_of(lambda: pair_counts_numpy(pts, gamma, grid, **kw), max(1, args.repeat - 2))
        same = np.array_equal(cr, cn)
        print(
            f"{name:>11}: rust {tr * 1e3:8.2f} ms   numpy {tn * 1e3:9.1f} ms   ratio {tn / tr:7.1f}x   counts equal: {same}"
        )


if __name__ == "__main__":
    main()
