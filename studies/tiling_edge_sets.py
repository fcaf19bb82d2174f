"""Which part of the stress each edge set of the tiling leaves out (issue 22, reading (a)).

For every snapshot of the LF_DEM sample (tests/data/lfdem) and of the shipped study
(``forcespace.reference_study()``, at most ``--snapshots`` steady-state snapshots per point), and
for each edge set of :func:`forcespace.tiling.tile` ("all", "contact+repulsion",
{"threshold": 0.01}): N_v, σ_F, μ_tiling (Eq. 14; equal to the μ of the tiled forces' own
stress) against the simulation's μ_sim = σ_xy/P of the same strain (the recorded time series,
nearest row), and the shares of σ_xy and P carried by the pair forces of each kind (the pair
virial −Σ/(Lx Ly), in σ0 = F0/(6πa²)) of the total recorded stress. The remainder is what no pair
force carries (the hydrodynamic stresslets beyond the pair lubrication, the contact dashpot's
part where the recorded total counts it differently, …).

    nice -n 15 python studies/tiling_edge_sets.py [--snapshots 5] [--json OUT.json] [--smoke]

Prints one Markdown table (means over the snapshots of each point).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

import forcespace as fs
from forcespace.tiling import tile

EDGE_SETS = (("all", "all"), ("c+r", "contact+repulsion"), ("thr 0.01", {"threshold": 0.01}))
SIX_PI = 6 * np.pi


def _kind_stress(snap, kinds):
    """(σ_xy, P) in σ0 of the pair forces of ``kinds`` (tension-positive σ = −Σ/(Lx Ly),
    P = −(σ_xx + σ_yy)/2)."""
    present = [k for k in kinds if k in snap.forces]
    if not present:
        return 0.0, 0.0
    s = -(snap.pair_vectors().T @ snap.total_force(present)) / abs(np.linalg.det(snap.cell_matrix)) * SIX_PI
    return 0.5 * (s[0, 1] + s[1, 0]), -0.5 * (s[0, 0] + s[1, 1])


def _rows(label, snaps, ts):
    strain = np.asarray(ts["strain"])
    out = []
    for snap in snaps:
        k = int(np.argmin(np.abs(strain - snap.strain)))
        sxy, p = float(ts["shear_stress"][k]), float(ts["particle_pressure"][k])
        row = {"point": label, "strain": float(snap.strain), "mu_sim": sxy / p, "sxy_sim": sxy, "p_sim": p}
        for kind in ("contact_normal", "contact_tangential", "repulsion", "lubrication"):
            a, b = _kind_stress(snap, [kind])
            row[f"sxy_{kind}"], row[f"p_{kind}"] = a / sxy, b / p
        for name, edges in EDGE_SETS:
            try:
                t = tile(snap, edges=edges)
            except ValueError as e:
                row[name] = {"error": str(e)[:80]}
                continue
            s = t.stress * SIX_PI  # F0/a² → σ0 (the virial is in F0·a)
            row[name] = {
                "n_v": t.n_vertices,
                "sigma_f": t.sigma,
                "mu": t.mu,
                "mu_stress": t.mu_stress,
                "sxy_share": 0.5 * (s[0, 1] + s[1, 0]) / sxy,
                "p_share": -0.5 * (s[0, 0] + s[1, 1]) / p,
                "imbalance": t.summary()["imbalance_median"],
            }
        out.append(row)
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--snapshots", type=int, default=5, help="steady-state snapshots per study point (default 5)")
    ap.add_argument("--json", default="", help="write every row here")
    ap.add_argument("--smoke", action="store_true", help="one snapshot of two study points (seconds; CI)")
    args = ap.parse_args(argv)
    if args.smoke:
        args.snapshots = 1
    rows = []
    run = fs.read_lfdem(Path(__file__).resolve().parent.parent / "tests" / "data" / "lfdem")
    rows += _rows("lfdem (0.78, 10σ0)", run.snapshots, run.timeseries)
    study = fs.reference_study()
    for phi, sig in study.points[:2] if args.smoke else study.points:
        snaps = study.snapshots(phi, sig)
        pick = np.unique(np.linspace(0, len(snaps) - 1, min(args.snapshots, len(snaps))).round().astype(int))
        rows += _rows(f"({phi:g}, {sig:g}σ0)", [snaps[i] for i in pick], study.timeseries(phi, sig))
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(rows, fh, indent=1)
    head = ["point", "μ_sim", "pair-force share of σ_xy / P: contact, repulsion, lubrication"]
    for name, _ in EDGE_SETS:
        head.append(f"{name}: N_v, σ_F, μ_tiling (Δ vs μ_sim), share of σ_xy / P")
    print("| " + " | ".join(head) + " |")
    print("|" + "---|" * len(head))
    for label in dict.fromkeys(r["point"] for r in rows):
        rs = [r for r in rows if r["point"] == label]

        def m(key, rs=rs):
            return float(np.mean([r[key] for r in rs]))

        mu_sim = m("mu_sim")
        shares = (
            f"{m('sxy_contact_normal') + m('sxy_contact_tangential'):.3f} / "
            f"{m('p_contact_normal') + m('p_contact_tangential'):.3f}, "
            f"{m('sxy_repulsion'):.3f} / {m('p_repulsion'):.3f}, {m('sxy_lubrication'):.3f} / {m('p_lubrication'):.3f}"
        )
        cells = [label, f"{mu_sim:.4f}", shares]
        for name, _ in EDGE_SETS:
            ok = [r[name] for r in rs if "error" not in r[name]]
            if not ok:
                cells.append(rs[0][name]["error"])
                continue

            def e(key, ok=ok):
                return float(np.mean([x[key] for x in ok]))

            dmu = float(np.mean([x["mu"] / r["mu_sim"] - 1 for x, r in zip(ok, rs) if "error" not in r[name]]))
            cells.append(
                f"{e('n_v'):.0f}, {e('sigma_f'):.2f}, {e('mu'):.4f} ({100 * dmu:+.1f} %), "
                f"{e('sxy_share'):.3f} / {e('p_share'):.3f}" + ("" if len(ok) == len(rs) else f" ({len(ok)}/{len(rs)})")
            )
        print("| " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main()
