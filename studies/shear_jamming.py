"""Shear jamming, finite size or protocol (issue 30, item 3): a stress ramp from the flowing
steady state one stress below a point that jams from a fresh packing, beside the fresh runs of the
studies (their outcome is each point's stored ``outcome``).

    # the ramp: the last snapshot of the flowing point (PHI, FROM) continued through the stresses
    # TO..., each held for HOLD strain (no way back down); the stored run's physics, its k_n adapted
    # by the stiffness rule through the ramp (--kn frozen: kept at the lower stress's)
    python studies/shear_jamming.py ramp --n 500 --phi 0.79 --from-sigma 3 --to 5 10 --hold 3
    python studies/shear_jamming.py ramp --n 2000 --phi 0.79 --from-sigma 5 --to 10 --hold 3
    python studies/shear_jamming.py table            # the ramps and the fresh runs at both N
    python studies/shear_jamming.py --smoke          # a tiny ramp (CI)

A ramp's flowing start is read from the shipped N = 500 study (N = 500) or from the N = 2000 point
files (:mod:`_n2000`). Each ramp is one results file ``OUT/n<N>_phi<φ>_from<σ>_to<σ...>_<adapt|frozen>.h5``,
resumable; its protocol record holds each step's means (η_r, μ, Z over the step's second half)
and the run's outcome says whether it jammed (η_r above ``jam_eta`` for ``jam_steps`` steps) and
at which protocol strain. The fresh runs' outcomes are read from the studies' point files.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import _smoke
from _n2000 import n2000_points

#: The points that jam from a fresh packing at N = 500 (first rule) and the flowing point one
#: stress below each, by issue 30 item 3: (φ, σ_jam) → σ_below.
CANDIDATES = {(0.78, 100.0): 30.0, (0.79, 10.0): 5.0, (0.79, 30.0): 10.0}


def _start(n: int, phi: float, sigma: float):
    """The results file and point holding the flowing state (φ, σ) at N."""
    if n == 500:
        return "reference", (phi, sigma)
    pts = n2000_points()
    if (phi, sigma) not in pts:
        raise SystemExit(f"no N = 2000 point ({phi:g}, {sigma:g}σ0) packed yet (data/reference-n2000/points)")
    return str(pts[(phi, sigma)]), (phi, sigma)


def _name(n, phi, frm, to, kn_mode) -> str:
    return f"n{n}_phi{phi:g}_from{frm:g}_to{'-'.join(f'{s:g}' for s in to)}_{kn_mode}"


def cmd_ramp(a):
    import forcespace as fs
    from forcespace.protocols import Ramp

    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    src, point = _start(a.n, a.phi, a.from_sigma)
    res = out / f"{_name(a.n, a.phi, a.from_sigma, a.to, a.kn)}.h5"
    ramp = Ramp(stresses=tuple(a.to), hold=a.hold, down=False, discard=0.5)
    extra = {}
    if a.kn == "adapt":  # the rule adapts k_n through the ramp, from the flowing point's k_n
        study = fs.reference_study() if src == "reference" else fs.reference_study(src)
        extra["kn_initial"] = float(study.summary(*point)["kn_steady"])
    print(
        f"ramp {res.name}: from the last snapshot of ({a.phi:g}, {a.from_sigma:g}σ0) in {src}, {ramp.sequence()}, "
        f"k_n {'adapted by the rule from ' + format(extra['kn_initial'], '.4g') if extra else 'frozen (the stored run)'}"
    )
    r = fs.continue_from(
        src,
        a.hold * len(ramp.sequence()),  # not used: the ramp ends the run
        point=point,
        protocol=ramp,
        results=str(res),
        resume=res.exists(),
        max_wall_s=a.max_wall_s,
        progress=False,
        **extra,
    )
    print(f"{res.name}: {r.outcome} at strain {r.timeseries['strain'][-1]:.3f}")


def _ramp_rows(out: Path) -> list:
    from forcespace import io, store

    rows = []
    for p in sorted(out.glob("n*_phi*_from*_to*_*.h5")):
        try:
            with io.open_results(p, "r") as f:
                (pt,) = io.list_points(f)
                g = io.point_group(f, *pt)
                attrs = io.read_attrs(g["simulation"])
                prot = store.read_protocol(g)
                ts = store.read_timeseries(g)
        except OSError:
            rows.append(dict(name=p.stem, outcome="running"))
            continue
        steps = prot.get("steps") or {}
        rows.append(
            dict(
                name=p.stem,
                outcome=attrs.get("outcome"),
                # protocol strain since the ramp's start (the series' strain starts at the snapshot's)
                end_strain=float(ts["protocol_strain"][-1]) - float((prot.get("description") or {}).get("start") or 0.0)
                if "protocol_strain" in ts
                else float("nan"),
                steps=json.loads(json.dumps(steps, default=lambda x: x.tolist() if hasattr(x, "tolist") else str(x))),
            )
        )
    return rows


def _fresh_rows() -> list:
    """The fresh runs of the candidates at both N: the studies' stored outcome per point."""
    import forcespace as fs
    from forcespace import io, store

    rows = []
    n500 = fs.reference_study()
    for (phi, sig), _ in sorted(CANDIDATES.items()):
        if (phi, sig) in n500.points:
            s = n500.summary(phi, sig)
            rows.append(dict(n=500, phi=phi, sigma=sig, outcome=s.get("outcome"), strain=s.get("final_strain")))
        p = n2000_points().get((phi, sig))
        if p is not None:
            with io.open_results(p, "r") as f:
                s = store.read_summary(io.point_group(f, phi, sig))
            rows.append(dict(n=2000, phi=phi, sigma=sig, outcome=s.get("outcome"), strain=s.get("final_strain")))
    return rows


def cmd_table(a):
    print("Fresh packings (the studies' points):\n")
    print("| N | φ | σ/σ0 | outcome | final strain |\n|---|---|---|---|---|")
    for r in _fresh_rows():
        print(f"| {r['n']} | {r['phi']:g} | {r['sigma']:g} | {r['outcome']} | {r['strain'] or float('nan'):.3g} |")
    print("\nRamps from the flowing state one stress below:\n")
    print("| ramp | outcome | strain since the ramp's start | per step: σ/σ0 → η_r, μ, Z |\n|---|---|---|---|")
    for r in _ramp_rows(Path(a.out)):
        st = r.get("steps") or {}
        per = []
        for k, s in enumerate(st.get("stress", [])):

            def col(name, k=k, st=st):
                v = st.get(name, [])
                return v[k] if k < len(v) else float("nan")

            per.append(f"{s:g} → {col('viscosity'):.4g}, {col('mu'):.3f}, {col('contact_number'):.2f}")
        print(f"| {r['name']} | {r['outcome']} | {r.get('end_strain', float('nan')):.3g} | {'; '.join(per) or '—'} |")


def smoke() -> int:
    """A ramp of the shipped N = 500 study's (0.79, 3σ0) to 5σ0 held for 0.02 strain, and the table."""
    w = _smoke.workdir() / "jam"
    main(["ramp", "--n", "500", "--phi", "0.79", "--from-sigma", "3", "--to", "5", "--hold", "0.02", "--out", str(w)])
    main(["table", "--out", str(w)])
    return 0


def main(argv=None):
    argv = sys.argv[1:] if argv is None else argv
    if _smoke.requested(argv):
        return globals()["smoke"]()
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = ap.add_subparsers(dest="cmd", required=True)
    r = sub.add_parser("ramp")
    r.add_argument("--n", type=int, default=500, choices=[500, 2000])
    r.add_argument("--phi", type=float, required=True)
    r.add_argument("--from-sigma", type=float, required=True, help="the flowing point's stress (σ0)")
    r.add_argument("--to", type=float, nargs="+", required=True, help="the ramp's stresses (σ0), in order")
    r.add_argument("--hold", type=float, default=3.0, help="strain per step (default 3)")
    r.add_argument("--max-wall-s", type=float, default=None)
    r.add_argument(
        "--kn",
        choices=["adapt", "frozen"],
        default="adapt",
        help="adapt: the stiffness rule adapts k_n through the ramp (as a fresh run's does before its "
        "freeze; default); frozen: the stored run's k_n, frozen at the lower stress (overlaps then grow "
        "with σ: 5.7%% at 30σ0 from (0.79, 3σ0))",
    )
    r.add_argument("--out", default="runs/shear-jamming")
    t = sub.add_parser("table")
    t.add_argument("--out", default="runs/shear-jamming")
    a = ap.parse_args(argv)
    {"ramp": cmd_ramp, "table": cmd_table}[a.cmd](a)
    return 0


if __name__ == "__main__":
    sys.exit(main())
