"""The shear-protocol figures of docs/simulator.md ("Shear protocols"): a shear reversal, two
oscillatory runs (small and large strain amplitude), a stress ramp up and down, each at
φ = 0.76, N = 100, seed 1 (Euler, the defaults). Every run is resumable (its results file in
``--out``); the figures go to ``--figures`` and the numbers quoted in the docs are printed.

    nice -n 15 python studies/protocols_figures.py --out runs/protocol-figures --figures docs

(A few core-minutes in all on the 2-core machine.) The flow-curve figure is ``forcespace
flowcurve``'s own (docs/simulator.md gives its command).
"""

from __future__ import annotations

import argparse
from pathlib import Path

import _smoke

import numpy as np

import forcespace as fs
from forcespace.plots.protocols import plot_oscillation, plot_ramp, plot_reversal
from forcespace.protocols import Oscillation, Ramp, Reversal

PHI, N, SEED = 0.76, 100, 1
#: The protocols of the figures; --smoke runs tiny ones at N = 24 (seconds).
FULL = dict(
    reversal=(Reversal(at=(3.0, 6.0), shear_rate=0.03), 9.0),
    oscillation=((0.05, 0.4, 4), (0.5, 0.04, 4)),
    ramp=Ramp(stresses=(0.3, 1.0, 3.0, 10.0, 30.0), hold=2.0),
)
SMOKE = dict(
    reversal=(Reversal(at=(0.1, 0.2), shear_rate=0.03), 0.3),
    oscillation=((0.02, 0.4, 2),),
    ramp=Ramp(stresses=(1.0, 3.0), hold=0.1),
)
CASES = FULL


def _run(out: Path, name: str, **kw):
    path = out / f"{name}.h5"
    return fs.simulate(phi=PHI, n=N, seed=SEED, results=str(path), resume=path.exists(), progress=False, **kw)


def reversal(out, figs):
    proto, strain = CASES["reversal"]
    r = _run(out, "reversal", stress=10.0, strain=strain, protocol=proto)
    t = r.protocol["reversals"]
    print(f"reversal (rate control 0.03, N = {N}, phi = {PHI}): outcome {r.outcome}, {r.summary['steps']} steps")
    for k in range(len(t["reversal"])):
        print(
            f"  at {t['protocol_strain'][k]:.3f}: eta before {t['viscosity_before'][k]:.1f} ± "
            f"{t['viscosity_before_err'][k]:.1f}, min {t['viscosity_min_after'][k]:.1f} at "
            f"{t['strain_of_min'][k]:.3f}, recovered {t['viscosity_recovered'][k]:.1f} ± "
            f"{t['viscosity_recovered_err'][k]:.1f}, half-recovery strain {t['half_recovery_strain'][k]:.2f}, "
            f"first row after {t['viscosity_first_after'][k]:.1f}"
        )
        g = r.timeseries["protocol_strain"]
        g0 = t["protocol_strain"][k]
        for a, b in ((-0.5, 0.0), (0.02, 0.3), (0.3, 0.6), (0.6, 1.0), (1.0, 2.0)):
            m = (g >= g0 + a) & (g < g0 + b)
            print(
                f"    [{a:+.2f}, {b:+.2f}): eta {np.abs(r.timeseries['viscosity'][m]).mean():.1f}, contact part "
                f"{r.timeseries['viscosity_contact'][m].mean():.1f}, Z {r.timeseries['contact_number'][m].mean():.2f}"
            )
    plot_reversal(r.timeseries, proto.at, figs / "protocol-reversal.png")


def oscillation(out, figs):
    for g0, w, cycles in CASES["oscillation"]:
        r = _run(out, f"oscillation_g{g0}", stress=1.0, protocol=Oscillation(amplitude=g0, omega=w, cycles=cycles))
        p = r.protocol
        print(
            f"oscillation gamma0 = {g0}, omega = {w}: {r.outcome}, {p['n_cycles']} cycles, G' = {p['G_prime']:.4g} ± "
            f"{p['G_prime_err']:.2g}, G'' = {p['G_double_prime']:.4g} ± {p['G_double_prime_err']:.2g}, "
            f"eta' = {p['eta_prime']:.4g} ± {p['eta_prime_err']:.2g}, I3/I1 = {p['I3_I1']:.3g}, I5/I1 = "
            f"{p['I5_I1']:.3g}, {r.summary['steps']} steps"
        )
        plot_oscillation(
            r.timeseries, p, figs / f"protocol-oscillation-{g0}.png", title=f"φ = {PHI}, γ0 = {g0}, ω = {w}:"
        )


def ramp(out, figs):
    proto = CASES["ramp"]
    r = _run(out, "ramp", stress=max(proto.stresses), protocol=proto)
    t = r.protocol["steps"]
    print(f"ramp: {r.outcome}, {r.summary['steps']} steps")
    for k in range(len(t["step"])):
        print(
            f"  {int(t['branch'][k]):+d} sigma {t['stress'][k]:g}: eta {t['viscosity'][k]:.1f} ± "
            f"{t['viscosity_err'][k]:.1f}, gdot {t['shear_rate'][k]:.4g}, mu {t['mu'][k]:.3f}, Z "
            f"{t['contact_number'][k]:.2f}"
        )
    plot_ramp(t, figs / "protocol-ramp.png", title=f"stress ramp, φ = {PHI}, N = {N}, each step held for 2 strain")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="runs/protocol-figures")
    ap.add_argument("--figures", default="docs")
    ap.add_argument("--only", choices=["reversal", "oscillation", "ramp"], action="append")
    ap.add_argument("--smoke", action="store_true", help="tiny protocols at N = 24 into a temporary directory (CI)")
    a = ap.parse_args(argv)
    out, figs = Path(a.out), Path(a.figures)
    if a.smoke:
        global N, CASES
        N, CASES = 24, SMOKE
        out = figs = _smoke.workdir() / "protocols"
    out.mkdir(parents=True, exist_ok=True)
    figs.mkdir(parents=True, exist_ok=True)
    for name, f in (("reversal", reversal), ("oscillation", oscillation), ("ramp", ramp)):
        if not a.only or name in a.only:
            f(out, figs)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
