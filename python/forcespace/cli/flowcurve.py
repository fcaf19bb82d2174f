"""``forcespace flowcurve``: steady flow curves at one or more φ, the points in parallel (:mod:`forcespace.flowcurve`)."""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

from .registry import CommandError, arg, command, engine_arguments, engine_values, positive_int, resume_command


def _phi_list(text: str) -> list[float]:
    try:
        return [float(x) for x in text.replace(",", " ").split()]
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected area fractions, got {text!r}") from None


#: The engine parameters ``forcespace flowcurve`` offers as options (type, range, default and
#: help from the engine's table; ``--kn`` is the fixed stiffness ``kn_fixed``).
ENGINE_OPTIONS = ("mu_f", "integrator", "disp_max", "min_shear_rate")


@command(
    "flowcurve",
    help="steady flow curves eta_r(sigma), shear rate, mu, P, N1, Z with errors at one or more phi: the "
    "points in parallel (local processes or --scheduler for Dask), resumable, one figure with the DST "
    "criterion d ln(shear rate)/d ln(sigma) = 0 marked",
    arguments=[
        arg(
            "--phi",
            type=_phi_list,
            nargs="+",
            required=True,
            help="area fraction(s), e.g. 0.78 or 0.76,0.78 (at most 0.83, the packing's limit, which it reaches "
            "for most seeds from a few hundred particles; fewer pack less densely: the error says how far)",
        ),
        arg(
            "--stress",
            required=True,
            metavar="LO:HI:K|S1,S2,...",
            help="stresses in sigma0: K log-spaced from LO to HI, or a list",
        ),
        arg("--n", type=int, default=500, help="number of particles (checked like simulate's --n; default 500)"),
        arg("--strain", type=float, default=12.0, help="strain of each point (default 12)"),
        arg(
            "--transient",
            type=float,
            default=None,
            help="strain left out of the averages (default: the first third of each run: 0.1 for --strain 0.3)",
        ),
        arg("--seed", type=int, default=0, help="seed of the packing, the same for every point (default 0)"),
        arg(
            "--out", required=True, metavar="FILE", help="results file (.h5); point files go to FILE's stem + .points/"
        ),
        arg(
            "--workers",
            type=positive_int,
            default=None,
            metavar="N",
            help="local worker processes (default: one per point, <= CPUs)",
        ),
        arg(
            "--scheduler",
            default=None,
            metavar="ADDRESS",
            help="Dask scheduler (tcp://host:8786) instead of local processes",
        ),
        arg(
            "--max-wall-s",
            type=float,
            default=None,
            metavar="S",
            help="wall-clock limit of each point in this call, seconds (default 14400 = 4 h; 0: none); "
            "a point then ends as wall_limit, its checkpoint kept: rerun to continue",
        ),
        arg("--fresh", action="store_true", help="drop the point files and start every point afresh"),
        arg(
            "--yes",
            action="store_true",
            help="start without asking, even when the cost estimate is above 10 CPU hours",
        ),
        arg("--no-figure", action="store_true", help="do not write the figure (FILE with .png)"),
        arg("--kn", type=float, default=None, help="fixed normal stiffness k_n in F0/a (default: adapted)"),
        *engine_arguments(ENGINE_OPTIONS),
    ],
)
def _flowcurve(args) -> int:
    from ..flowcurve import FlowCurveInterrupted, flowcurve, format_value

    phis = sorted({p for group in args.phi for p in group})
    engine = {k: v for k, v in dict(kn=args.kn, **engine_values(args, ENGINE_OPTIONS)).items() if v is not None}
    try:
        fc = flowcurve(
            phis,
            args.stress,
            n=args.n,
            strain=args.strain,
            out=args.out,
            seed=args.seed,
            transient=args.transient,
            workers=args.workers,
            scheduler=args.scheduler,
            fresh=args.fresh,
            figure=not args.no_figure,
            **({} if args.max_wall_s is None else {"max_wall_s": args.max_wall_s or None}),
            log=lambda m: print(f"  {m}", file=sys.stderr, flush=True),
            confirm=lambda est: _confirm(args, est),
            **engine,
        )
    except FlowCurveInterrupted as e:
        return _flowcurve_interrupted(args, e)
    t = fc.table()
    if fc.rows:
        print("phi sigma/sigma0 outcome eta_r shear_rate mu P/sigma0 N1/sigma0 Z")
    for i in range(len(t["phi"])):

        def pm(k, i=i):
            if not math.isfinite(t[k][i]):
                return "n/a"  # a point stopped before its transient ended (wall_limit) has no steady value
            return format_value({k: t[k][i], k + "_err": t[k + "_err"][i]}, k)

        outcome = (
            "jammed"
            if t["jammed"][i]
            else ("finished" if t["finished"][i] else ("wall_limit" if t["wall_limit"][i] else "unfinished"))
        )
        print(
            f"{t['phi'][i]:.4g} {t['sigma'][i]:.4g} {outcome} {pm('viscosity')} {pm('shear_rate')} {pm('mu')} "
            f"{pm('particle_pressure')} {pm('N1')} {pm('contact_number')}"
        )
    for phi, d in fc.dst.items():
        print(_dst_line(phi, d, t["sigma"][t["phi"] == phi]))
    wrote = bool(fc.rows) and Path(args.out).is_file()
    if wrote:
        print(f"written to {args.out}")
    if fc.failed:
        for name, why in fc.failed.items():
            print(f"  failed: {name}: {why}", file=sys.stderr)
        kept = f"the others are in {args.out}" if wrote else f"nothing was written to {args.out}"
        print(
            f"forcespace flowcurve: {len(fc.failed)} of {len(fc.failed) + len(fc.rows)} point(s) failed "
            f"(listed above; {kept}): exit code 1",
            file=sys.stderr,
        )
        return 1
    return 0


def _dst_line(phi: float, d: dict, sigmas) -> str:
    """The DST summary of one φ: its crossings of d ln γ̇/d ln σ = 0, or that there is none in
    the stresses run."""
    span = f"sigma = {min(sigmas):g}-{max(sigmas):g}"
    on = ", ".join(f"{x:.3g}" for x in d["onset"])
    end = ", ".join(f"{x:.3g}" for x in d["end"])
    if not on and not end:
        what = f"no DST in {span} (d ln gdot/d ln sigma does not cross 0)"
    else:
        what = "DST (d ln gdot/d ln sigma = 0) " + (f"onset at sigma = {on}" if on else f"no onset in {span}")
        what += f", end at sigma = {end}" if end else ", no end in the range"
    return f"phi = {phi:g}: {what}; max d ln eta/d ln sigma = {d['max_slope']:.3g}"


def _confirm(args, est: dict) -> None:
    """Ask before a sweep estimated above the pipeline's 10 CPU hours unless ``--yes`` (without a
    terminal: refused), as ``forcespace pipeline`` does."""
    from .pipeline import _confirm_cost

    if not _confirm_cost(args, {"total_cpu_s": est["cpu_s"]}):
        raise CommandError("not started (pass --yes to start without asking)")


def _flowcurve_interrupted(args, e) -> int:
    """What an interrupted ``flowcurve`` kept, per point, and the command that resumes it."""
    term = e.signal == "SIGTERM" or getattr(getattr(args, "_term", None), "received", False)
    how = "terminated (SIGTERM)" if term else "interrupted"
    print(f"forcespace flowcurve: {how}; kept:", file=sys.stderr)
    for name, what in e.kept.items():
        print(f"  {name}: {what}", file=sys.stderr)
    if e.flowcurve.rows:
        print(f"  the finished points are in {args.out}", file=sys.stderr)
    print(f"resume with: {resume_command(args)}", file=sys.stderr)
    return 143 if term else 130
