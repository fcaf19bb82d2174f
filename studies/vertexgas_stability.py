"""Is the vertex gas stable? Second-virial ⟨U⟩ and ε against Metropolis chains (NVT) at two
step sizes, for a −2 k_BT g2-like well under a thin (h_HC = 0.02, the paper's) and a thicker
(0.15) hard core, N_v = 32, μ = 0.4 (docs/vertex-gas.md, "Stability").

    python studies/vertexgas_stability.py [--nv 32] [--mu 0.4] [--sweeps 100000]
    python studies/vertexgas_stability.py --results quick-out/results.h5   # the pipeline's potentials
    python studies/vertexgas_stability.py --smoke                          # tiny, seconds (CI)

A chain whose ⟨U⟩ runs far below the virial value is collapsing into one cluster.
"""

import argparse
import sys
import time

import _smoke
import numpy as np

from forcespace import freeenergy as fe
from forcespace.potential import PairPotential
from forcespace.vertexgas import VertexGas


def chain(pot, mu, nv, step, sweeps, seed=3):
    g = VertexGas(pot, mu, nv, box_every=0, step=step, seed=seed, mode="sequential")
    g.run(2000, progress=False)
    e = np.asarray(g.run(sweeps, sample_every=10, progress=False).energy)
    b = e[: len(e) // 20 * 20].reshape(20, -1).mean(axis=1)
    return e.mean(), b.std(ddof=1) / np.sqrt(20), e[-len(e) // 10 :].mean()


def report(name, pot, mu, nv, sweeps):
    v = fe.second_virial(pot, [mu], nv)
    print(f"{name}: second virial B = {v['B']:.4f}, <U> = {v['U'][0]:.3f}, eps = {v['eps'][0]:.4f}")
    for step in (0.1, 1.0):
        t = time.perf_counter()
        m, err, last = chain(pot, mu, nv, step, sweeps)
        print(
            f"  chain step {step}: <U> = {m:.3f} +- {err:.3f} (last tenth {last:.2f}; {time.perf_counter() - t:.1f} s)"
        )


def main(argv=None):
    argv = sys.argv[1:] if argv is None else argv
    if _smoke.requested(argv):  # both modes, short chains; the second on a one-point pipeline file
        main(["--nv", "16", "--sweeps", "400"])
        return main(["--results", str(_smoke.pipeline_results()), "--sweeps", "6000"])
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--nv", type=int, default=32)
    ap.add_argument("--mu", type=float, default=0.4)
    ap.add_argument("--sweeps", type=int, default=100_000)
    ap.add_argument("--results", help="a pipeline results file: check each point's potential at its mu_obs")
    a = ap.parse_args(argv)
    if a.results:
        from forcespace import io, store

        with io.open_results(a.results, "r") as f:
            for phi, sigma in io.list_points(f):
                point = io.point_group(f, phi, sigma)
                if "potential" not in point or "montecarlo" not in point:
                    continue
                # the pipeline's own reader (pipeline/stages.py), at the smoke preset's steepness
                pot = store.read_potential(io.stage_group(point, "potential"), steepness=3.0)
                mc = io.read_attrs(io.stage_group(point, "montecarlo"))
                mu = float(mc["mu_obs"])
                report(
                    f"{io.point_name(phi, sigma)} (mu_obs = {mu:.3f}, range {pot.range:.3g})",
                    pot,
                    mu,
                    int(mc["n_vertices"]),
                    a.sweeps // 30,
                )
        return
    for hc in (0.02, 0.15):
        pot = PairPotential.anisotropic_gaussian(-2.0, 0.6, 0.25, 0.6, 2.0, h_hc=hc, h_co=1.5)
        report(f"h_HC = {hc}", pot, a.mu, a.nv, a.sweeps)


if __name__ == "__main__":
    main()
