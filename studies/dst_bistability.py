"""Two branches at one shear rate (issue 21, item 2): rate-controlled runs at one γ̇, started from
the study's steady states of the same φ at a low and a high stress (the frictionless and the
frictional branch), at one fixed k_n. Where the stress-controlled flow curve is S-shaped
(d ln η/d ln σ > 1 between the two stresses), the two runs stay on different branches at the
same rate (different σ_xy, Z) if both are stable, or meet if only one is.

    python studies/dst_bistability.py --phi 0.78 --from-sigma 1 10 --rate 0.0105 --kn 1000 \\
        --strain 4 --out data/dst-bistability

Each run is written at once to ``OUT/<phi>_<sigma>_<rate>.json`` (η_r = ⟨σ_xy⟩/γ̇, μ, P, Z with
block errors over strain ≥ ``--transient`` of the run; steps). Resumable by file.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import _smoke
from _rows import run_rows


def run(phi, sig, rate, kn, strain, transient, study=None) -> dict:
    import forcespace as fs
    from forcespace.protocols import RateControl

    ref = fs.reference_study(study) if study else fs.reference_study()
    snap = ref.snapshots(phi, sig)[-1]
    g0 = float(snap.strain)
    t = time.perf_counter()
    r = fs.continue_from(
        snap, strain, protocol=RateControl(shear_rate=rate), kn=kn, transient=g0 + transient, progress=False
    )
    s = r.summary
    return dict(
        phi=phi,
        from_sigma=sig,
        shear_rate=rate,
        kn=kn,
        strain=strain,
        start_strain=g0,
        transient=transient,
        outcome=r.outcome,
        steps=int(s["steps"]),
        wall_s=time.perf_counter() - t,
        shear_stress=s.get("shear_stress"),
        shear_stress_err=s.get("shear_stress_err"),
        mu=s["mu"],
        mu_err=s["mu_err"],
        pressure=s["particle_pressure"],
        pressure_err=s["particle_pressure_err"],
        z=s["contact_number"],
        z_err=s["contact_number_err"],
    )


def main(argv=None):
    if _smoke.requested(sys.argv[1:] if argv is None else argv):  # one start, a few hundred steps
        out = _smoke.workdir() / "dst"
        return main(["--phi", "0.78", "--from-sigma", "3", "--rate", "0.004", "--kn", "157.8"]
                    + ["--strain", "0.04", "--transient", "0.01", "--out", str(out)])
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--phi", type=float, required=True)
    ap.add_argument("--from-sigma", type=float, nargs="+", required=True, help="start states (σ0) of the study")
    ap.add_argument("--rate", type=float, required=True, help="imposed shear rate, F0/(6πη0a²)")
    ap.add_argument("--kn", type=float, required=True, help="fixed k_n, F0/a (the same for every run)")
    ap.add_argument("--strain", type=float, default=4.0)
    ap.add_argument("--transient", type=float, default=1.0, help="strain discarded from the start of the run")
    ap.add_argument("--study", type=Path, default=None, help="a study file (default: the package's)")
    ap.add_argument("--out", type=Path, required=True)
    a = ap.parse_args(argv)
    a.out.mkdir(parents=True, exist_ok=True)
    run_rows(
        (
            a.out / f"{a.phi:.2f}_{sig:g}_{a.rate:g}.json",
            lambda sig=sig: run(a.phi, sig, a.rate, a.kn, a.strain, a.transient, a.study),
        )
        for sig in a.from_sigma
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
