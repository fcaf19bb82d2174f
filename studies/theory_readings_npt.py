"""Reading (a)+(b) of issue 22 by NPT instead of Eq. 28: contact + repulsion tilings, the direct
non-bonded V2 = −ln g2_nb with Eqs. 22–23 and range 3 (no inversion), Π_obs (k_BT/<|f|>²) from
an NVT run at each point's own box (``controlled.pressure_at_data``), one leave-one-out pressure
(``controlled.loo_means``), NPT chains from μ_tiling − 0.1, μ_tiling, + 0.1
(``controlled.npt_starts``, 500 + 2000 sweeps) at the data's N_v and σ_F: does the gas land on
μ_tiling (and μ_sim)? Criterion (i) as the controlled route's (starts within 0.01, each ⟨U⟩ on a
plateau: production halves within 3 combined standard errors or 1 %); (ii) and (iii) are not
evaluated here.

    nice -n 15 python studies/theory_readings_npt.py      # ≈ 2 min; rows to /tmp/npt_ab.json
    python studies/theory_readings_npt.py [--out FILE] [--smoke]   # --smoke: 2 points, short chains
"""

import argparse
import json
import sys
import time

import _smoke
import numpy as np

import forcespace as fs
from forcespace import controlled as C
from forcespace.cell import smallest_width
from forcespace.correlation import g2
from forcespace.potential import PairPotential
from forcespace.tiling import tile
from forcespace.vertexgas import VertexGas

#: Sweeps and sizes of the full study; --smoke shrinks them (and takes the first 2 points).
FULL = dict(snapshots=6, nvt_equil=500, nvt_sweeps=1500, every=50, npt_equil=500, npt_sweeps=2000)
SMOKE = dict(snapshots=2, nvt_equil=20, nvt_sweeps=100, every=20, npt_equil=20, npt_sweeps=60)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", default="/tmp/npt_ab.json", help="the rows (JSON)")
    ap.add_argument("--smoke", action="store_true", help="2 points, short chains (seconds; CI)")
    a = ap.parse_args(sys.argv[1:] if argv is None else argv)
    z = SMOKE if a.smoke else FULL
    out_path = str(_smoke.workdir() / "npt_ab.json") if a.smoke else a.out
    st = fs.reference_study()
    points = st.points[:2] if a.smoke else st.points
    recs = []
    for k, (phi, sig) in enumerate(points):
        t0 = time.time()
        snaps = st.snapshots(phi, sig)
        pick = np.unique(np.linspace(0, len(snaps) - 1, min(z["snapshots"], len(snaps))).round().astype(int))
        tl = [tile(snaps[i], edges="contact+repulsion") for i in pick]
        reach = min(smallest_width(t.gamma) for t in tl) / (2 * np.sqrt(2))
        cart = g2(tl, grid="cartesian", h_max=float(min(10.0, 0.999 * reach)), bins=40, pairs="non-bonded")
        pot = PairPotential.from_g2(cart, compile=True, range=3.0)
        mu_t = float(np.mean([t.mu for t in tl]))
        sf = float(np.mean([t.sigma for t in tl]))
        nv = int(round(np.mean([t.n_vertices for t in tl])))
        vg = VertexGas(pot, mu_t, nv, sigma_box=sf, box_every=0, step=0.05, seed=11 + k, threads=2)
        vg.run(z["nvt_equil"], sample_every=10, tune=True, progress=False)
        tr = vg.run(z["nvt_sweeps"], sample_every=10, snapshot_every=z["every"], progress=False)
        pr = C.pressure_at_data(vg, tr, mu_t, sf)
        recs.append(
            dict(
                point=f"({phi:g}, {sig:g}σ0)",
                mu_tiling=mu_t,
                mu_sim=st.summary(phi, sig)["mu"],
                sigma_F=sf,
                n_v=nv,
                pot=pot,
                pressure=pr["pressure"],
                ideal=pr["ideal"],
            )
        )
        print(
            recs[-1]["point"],
            f"N_v {nv} σ_F {sf:.2f} μ_t {mu_t:.3f} Π_obs {pr['pressure']:.3f} (ideal {pr['ideal']:.3f}) {time.time() - t0:.0f}s",
            flush=True,
        )
    loo = C.loo_means([r["pressure"] for r in recs])
    out = []
    for k, r in enumerate(recs):
        t0 = time.time()
        starts = C.npt_starts(
            r["pot"],
            r["mu_tiling"],
            r["sigma_F"],
            r["n_v"],
            loo[k],
            n_equil=z["npt_equil"],
            n_sweeps=z["npt_sweeps"],
            seed=5 + k,
        )
        ms = [s["mu"] for s in starts]
        ok = [s for s in starts if np.isfinite(s["mu"])]
        spread = (max(ms) - min(ms)) if len(ok) == 3 else float("nan")
        plateau = all(abs(s["u1"] - s["u2"]) <= max(3 * s["u_err"] * np.sqrt(2), 0.01 * abs(s["u2"])) for s in ok)
        mu = float(np.mean([s["mu"] for s in ok])) if ok else float("nan")
        row = dict(
            point=r["point"],
            mu_sim=r["mu_sim"],
            mu_tiling=r["mu_tiling"],
            pressure_obs=r["pressure"],
            pressure_loo=float(loo[k]),
            starts=ms,
            errors=[s.get("error") for s in starts],
            spread=spread,
            plateau=plateau,
            mu=mu,
        )
        out.append(row)
        print(
            r["point"],
            f"Π_LOO {loo[k]:.3f} starts {np.round(ms, 3)} spread {spread:.3f} plateau {plateau} μ_t {r['mu_tiling']:.3f} μ_sim {r['mu_sim']:.3f} {time.time() - t0:.0f}s",
            [s.get("error", "")[:60] for s in starts if s.get("error")],
            flush=True,
        )
    with open(out_path, "w") as f:
        json.dump(out, f, indent=1, default=float)
    return 0


if __name__ == "__main__":
    sys.exit(main())
