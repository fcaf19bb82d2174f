"""Rate control against stress control at one steady state (issue 15's check; docs/simulator.md,
"Shear protocols").

1. A stress-controlled run at (φ, σ) from a fresh packing (seed), to ``--strain``.
2. A rate-controlled run from the same packing at that run's mean shear rate ⟨γ̇⟩_time = σ/η_r
   (η_r = σ/⟨γ̇⟩_time is the stress-controlled viscosity), same k_n (the nominal stress is σ).
3. The table: η_r, μ, P, N1, Z of both steady states (after the same transient) and their
   differences in units of the combined error.

Both runs are resumable (rerun the same command); each writes its own results file under
``--out``. The N = 500, φ = 0.76, σ = 10σ0 check::

    nice -n 15 python studies/protocols_rate_vs_stress.py --phi 0.76 --stress 10 --n 500 --strain 8 --seed 1 \\
        --out runs/protocols
    python studies/protocols_rate_vs_stress.py --smoke     # N = 32, strain 0.3 (CI)

(~2–4 core-minutes per strain unit and run.)
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

import _smoke

import forcespace as fs
from forcespace.protocols import RateControl

KEYS = (
    ("viscosity", "eta_r"),
    ("mu", "mu"),
    ("particle_pressure", "P/sigma0"),
    ("shear_stress", "sigma_xy/sigma0"),
    ("shear_rate", "shear rate"),
    ("N1", "N1/sigma0"),
    ("contact_number", "Z"),
)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--phi", type=float, default=0.76)
    ap.add_argument("--stress", type=float, default=10.0)
    ap.add_argument("--n", type=int, default=500)
    ap.add_argument("--strain", type=float, default=8.0)
    ap.add_argument("--transient", type=float, default=None)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--out", default="runs/protocols")
    ap.add_argument("--quiet", action="store_true")
    argv = sys.argv[1:] if argv is None else argv
    if _smoke.requested(argv):  # N = 32, a short strain
        argv = ["--n", "32", "--stress", "1", "--strain", "0.3", "--transient", "0.1", "--quiet"]
        argv += ["--out", str(_smoke.workdir() / "protocols")]
    a = ap.parse_args(argv)
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    common = dict(phi=a.phi, stress=a.stress, n=a.n, strain=a.strain, seed=a.seed, transient=a.transient)
    common.update(progress=not a.quiet, checkpoint_every=0.25)
    sp = out / f"stress_phi{a.phi}_s{a.stress}_n{a.n}.h5"
    rs = fs.simulate(results=str(sp), resume=sp.exists(), **common)
    if rs.outcome != "finished":
        print(f"stress-controlled run: {rs.outcome} at strain {rs.summary['final_strain']:.3f}; rerun to resume")
        return 1
    gdot = a.stress / rs.summary["viscosity"]
    rp = out / f"rate_phi{a.phi}_s{a.stress}_n{a.n}.h5"
    rr = fs.simulate(results=str(rp), resume=rp.exists(), protocol=RateControl(gdot), **common)
    if rr.outcome != "finished":
        print(f"rate-controlled run: {rr.outcome} at strain {rr.summary['final_strain']:.3f}; rerun to resume")
        return 1
    s, r = rs.summary, rr.summary
    s = dict(s, shear_stress=a.stress, shear_stress_err=0.0)
    print(
        f"phi = {a.phi}, sigma = {a.stress} sigma0, N = {a.n}, seed {a.seed}, strain {a.strain}, "
        f"transient {s['transient']:.2f}; rate control at <gdot>_time = sigma/eta_r = {gdot:.6g}"
    )
    print("| quantity | stress control | rate control | difference / combined error |")
    print("|---|---|---|---|")
    rows = {}
    for k, name in KEYS:
        d = r[k] - s[k]
        e = math.hypot(s[k + "_err"], r[k + "_err"])
        rows[k] = dict(stress=s[k], stress_err=s[k + "_err"], rate=r[k], rate_err=r[k + "_err"], z=d / e if e else None)
        z = f"{d / e:+.2f}" if e else "—"
        print(f"| {name} | {s[k]:.4g} ± {s[k + '_err']:.2g} | {r[k]:.4g} ± {r[k + '_err']:.2g} | {z} |")
    print(
        f"wall: stress {rs.wall_time:.0f} s ({rs.summary['steps']} steps), rate {rr.wall_time:.0f} s "
        f"({rr.summary['steps']} steps) in the last call"
    )
    (out / f"rate_vs_stress_phi{a.phi}_s{a.stress}_n{a.n}.json").write_text(
        json.dumps({"args": vars(a), "shear_rate": gdot, "rows": rows}, indent=1), encoding="utf-8"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
