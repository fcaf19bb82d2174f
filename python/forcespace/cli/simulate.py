"""``forcespace simulate``: one run into a results file (:mod:`forcespace.run`); its options, defaults and help texts come from the engine's parameter table (:mod:`forcespace.params`)."""

from __future__ import annotations

import os

from .. import params as _params
from .registry import CommandError, arg, command, engine_arguments, engine_values

#: The engine parameters ``forcespace simulate`` offers as options (``--min-overlap`` for
#: ``min_overlap``; type, range, default and help from the engine's table; the others: the
#: dedicated options ``--kn``, ``--no-repulsion`` and the TOML configuration's
#: ``[simulation.extra]``).
ENGINE_OPTIONS = (
    "dashpot",
    "contact_relaxation_time",
    "dt_rule",
    "rotation_stresslet",
    "threads",
    "min_shear_rate",
    "factor_reuse_tol",
    "factor_reuse_max_iter",
    "factor_reuse_refactor_iter",
    "min_overlap",
    "kn_min",
    "integrator",
    "disp_max",
    "mu_f",
)


def _simulate_arguments() -> list:
    p = _params.PARAMETERS
    return [
        arg("--phi", type=float, default=None, help=f"area fraction ({p['phi'].range_text}); not with --from"),
        arg(
            "--stress",
            type=float,
            default=None,
            help="imposed shear stress sigma_xy in sigma0 (> 0); with --from, default: the snapshot's",
        ),
        arg(
            "--n",
            type=int,
            default=2000,
            help=f"number of particles ({p['n'].range_text}, and enough for the box to be wider than the "
            "interaction range at this phi; default 2000)",
        ),
        arg("--strain", type=float, default=20.0, help="total strain to reach (default 20)"),
        arg("--seed", type=int, default=0, help="seed of the initial packing (default 0)"),
        arg(
            "--out",
            required=True,
            metavar="FILE",
            help="results file (.h5); an existing checkpoint of the point is resumed",
        ),
        arg("--fresh", action="store_true", help="ignore a checkpoint in FILE and start from a new packing"),
        arg(
            "--from",
            dest="from_file",
            default=None,
            metavar="FILE",
            help="continue from a snapshot of this results file (ours or an imported LF_DEM run, "
            "forcespace import-lfdem; 'reference': the study shipped with the package); --strain is then the "
            "strain to add, --transient and --snapshot are on the series' strain, which starts at the snapshot's; "
            "the tangential springs' stretch is recovered from the snapshot's tangential contact forces; the "
            "stored run's physics (its k_n, fixed or the rule's at the snapshot, kept frozen if it was; contact "
            "model, lubrication, repulsion) is kept unless an option sets it",
        ),
        arg(
            "--from-snapshot",
            type=int,
            default=-1,
            metavar="K",
            help="which snapshot of --from FILE (index in strain order, default -1: the last)",
        ),
        arg(
            "--from-point",
            type=float,
            nargs=2,
            default=None,
            metavar=("PHI", "SIGMA"),
            help="the point of --from FILE holding the snapshot (needed if it has several)",
        ),
        *engine_arguments(ENGINE_OPTIONS),
        arg("--max-wall-s", type=float, default=None, help="end the run (resumable) after this many seconds"),
        arg(
            "--kn",
            type=float,
            default=None,
            help="fixed normal stiffness k_n in F0/a (default: adapted for the overlap "
            f"to stay <= max_overlap = {p['max_overlap'].default:g})",
        ),
        arg("--no-repulsion", action="store_true", help="switch the electrostatic repulsion off"),
        arg(
            "--snapshot",
            type=float,
            action="append",
            default=None,
            metavar="STRAIN",
            help="store a snapshot (contact network with forces) at this strain; repeatable",
        ),
        arg(
            "--transient",
            type=float,
            default=None,
            help="strain excluded from the steady-state summary, on the series' strain (default: the first third "
            "of the run, from its start: 0.1 for --strain 0.3; with --from, the first third of the strain added)",
        ),
        arg("--checkpoint-every", type=float, default=1.0, help="strain between checkpoints (default 1)"),
        arg("--quiet", action="store_true", help="no progress bar"),
        *_protocol_arguments(),
    ]


def _protocol_arguments() -> list:
    """The shear-protocol options of ``simulate`` (forcespace.protocols; docs/simulator.md)."""
    return [
        arg(
            "--protocol",
            choices=["stress", "rate", "reversal", "oscillation", "ramp"],
            default="stress",
            help="shear protocol: steady imposed stress (default), imposed shear rate, reversals, oscillatory "
            "shear, stress ramp; strains, snapshots, checkpoints and the transient then count the protocol "
            "strain (strain along the imposed direction) or, for oscillations, cycles",
        ),
        arg(
            "--shear-rate",
            type=float,
            default=None,
            help="imposed shear rate, F0/(6 pi eta0 a^2) (--protocol rate, or reversal under rate control); "
            "--stress is then nominal (the point's name and the k_n default)",
        ),
        arg(
            "--reverse-at",
            default=None,
            metavar="STRAINS",
            help="reversal strains, comma-separated protocol strains (--protocol reversal)",
        ),
        arg(
            "--control",
            choices=["rate", "stress"],
            default=None,
            help="reversal under rate or stress control (default: rate if --shear-rate is given)",
        ),
        arg(
            "--wave",
            choices=["strain", "stress"],
            default=None,
            help="oscillation: strain- (default) or stress-controlled",
        ),
        arg(
            "--amplitude",
            type=float,
            default=None,
            help="oscillation amplitude: strain, or stress in sigma0 (default 0.1)",
        ),
        arg("--omega", type=float, default=None, help="oscillation angular frequency, F0/(6 pi eta0 a^2) (default 1)"),
        arg("--cycles", type=float, default=None, help="oscillation cycles to run (default 5; --strain is not used)"),
        arg(
            "--ramp",
            default=None,
            metavar="STRESSES",
            help="ramp stresses in sigma0, comma-separated (--protocol ramp)",
        ),
        arg("--hold", type=float, default=None, help="ramp: protocol strain each step is held for (default 2)"),
        arg("--up-only", action="store_true", help="ramp: only up (default: up and back down)"),
    ]


def _from_snapshot(path, index: int, point):
    """Snapshot ``index`` (strain order) of the simulation stage of ``point`` in ``path``
    (``reference``: the shipped study), with its run's physics (:mod:`forcespace.run.stored`)."""
    from ..errors import ParameterError
    from ..run.stored import stored_snapshot

    try:
        return stored_snapshot(
            path, point, index, names=("--from-point PHI SIGMA", "--from-snapshot"), prefix=f"--from {path}"
        )
    except ParameterError as e:
        raise CommandError(str(e)) from None


def _description(args):
    """The run description of the command's options: :func:`forcespace.run.describe`, as
    :func:`forcespace.simulate` builds it (from the snapshot of ``--from``: as
    :func:`forcespace.continue_from`), so that an option the run does not use is an error."""
    from ..protocols import parse_protocol
    from ..run import continuation, describe

    protocol = parse_protocol(
        args.protocol,
        shear_rate=args.shear_rate,
        reverse_at=args.reverse_at,
        control=args.control,
        amplitude=args.amplitude,
        omega=args.omega,
        cycles=args.cycles,
        wave=args.wave,
        ramp=args.ramp,
        hold=args.hold,
        up_only=args.up_only,
    )
    if args.protocol == "reversal" and args.from_file is None and protocol.at[-1] >= args.strain:
        raise CommandError(
            f"--reverse-at: {protocol.at[-1]:g} is not before the end of the run (--strain {args.strain:g}, the "
            "protocol strain the run stops at): that reversal would never happen; give a larger --strain or "
            "reversals before it"
        )
    if args.stress is None and args.protocol == "ramp":
        args.stress = max(protocol.stresses)  # the point is named by the ramp's largest stress
    if args.stress is None and args.protocol == "oscillation" and protocol.wave == "stress":
        args.stress = protocol.amplitude
    common = dict(
        results=args.out,
        resume=not args.fresh and os.path.exists(args.out),
        fresh=bool(args.fresh),
        **engine_values(args, ENGINE_OPTIONS),
        kn=args.kn,
        repulsion=False if args.no_repulsion else None,
        snapshot_strains=args.snapshot or (),
        transient=args.transient,
        checkpoint_every=args.checkpoint_every,
        progress=not args.quiet,
        max_wall_s=args.max_wall_s,
        protocol=None if args.protocol == "stress" else protocol,
        n=args.n,
        seed=args.seed,
    )
    if args.from_file is None:
        if args.from_snapshot != -1 or args.from_point is not None:
            flag = "--from-snapshot" if args.from_snapshot != -1 else "--from-point"
            raise CommandError(f"{flag} chooses the snapshot of --from FILE, which is not given")
        if args.phi is None or args.stress is None:
            raise CommandError(
                "--phi and --stress are required (unless --from FILE; under rate control --stress is the "
                "nominal stress naming the point and setting the k_n default)"
            )
        return describe(phi=args.phi, stress=args.stress, strain=args.strain, **common)
    if args.phi is not None:
        raise CommandError("--phi cannot be given with --from (the snapshot fixes it)")
    snap = _from_snapshot(args.from_file, args.from_snapshot, args.from_point)
    if common["resume"]:
        raise CommandError(
            f"--out {args.out} exists: --from starts a new run; use --fresh to overwrite its point or another --out"
        )
    from ..run.start import continued_physics

    kw = continuation(snap, args.strain, stress=args.stress, protocol=common["protocol"])
    if args.transient is not None and 0 < args.transient < kw["start_strain"]:
        raise CommandError(
            f"--transient {args.transient:g} is before the start of the run (the snapshot's strain "
            f"{kw['start_strain']:.6g}): it is on the series' strain; to leave out the first {args.transient:g} of "
            f"the strain added, give --transient {kw['start_strain'] + args.transient:.6g}"
        )
    given = {k for k, v in common.items() if v is not None}
    common.update(continued_physics(snap, given))
    return describe(**kw, **common)


@command(
    "simulate",
    help="run one stress-controlled simulation (phi, sigma) into a results file; resumes from its "
    "checkpoint, Ctrl-C stops cleanly (exit code 130) keeping what was computed",
    arguments=_simulate_arguments(),
)
def _simulate(args) -> int:
    from ..run import Run

    desc = _description(args)
    r = Run(desc).execute()
    args.phi, args.stress, args.n = desc.phi, desc.stress, desc.n
    from ..flowcurve import format_value

    s = r.summary

    def pm(k, unit=""):
        text = format_value(s, k)
        return text.replace(" (no error", f"{unit} (no error") if " (no error" in text else text + unit

    if r.meta.get("unchanged"):
        print(
            f"phi = {args.phi:g}, sigma = {args.stress:g} sigma0, N = {args.n}: nothing run, {args.out} left "
            f"unchanged ({r.outcome} at {_clock_text(r)}, "
            f"{r.meta.get('why_unchanged', 'beyond the end asked for; see the warning above')})"
        )
        return 0
    print(
        f"phi = {args.phi:g}, sigma = {args.stress:g} sigma0, N = {args.n}: {r.outcome} at {_clock_text(r)} "
        f"({s['steps']} steps, {r.steps_per_second:.0f} steps/s this call)"
    )
    if args.protocol in ("stress", "rate"):
        for line in _steady_state_lines(r, desc, args, pm):
            print(line)
    for line in _protocol_lines(r):
        print(line)
    print(f"written to {args.out}")
    return 130 if r.outcome == "interrupted" else 0


def _steady_state_lines(r, desc, args, pm) -> list[str]:
    """The summary of a steady run (stress or rate control) as what it is: the steady state of a
    run that reached its end; the averages so far of one stopped before it (interrupted, wall
    limit); no steady state for one that jammed or stalled (its averages, in the file's summary,
    are of the approach to the jam, not of a flow: a jammed run's eta_r can be negative)."""
    s, p = r.summary, r.params
    if r.outcome in ("jammed", "stalled"):
        at = f"strain {float(s.get('final_strain', float('nan'))):.3f}"
        if r.outcome == "stalled":
            why = (
                f"its shear rate stayed below min_shear_rate = {p.get('min_shear_rate', float('nan')):g} for "
                f"{p.get('jam_steps')} steps"
            )
            return [f"no steady state: the run stalled at {at} ({why}); its averages are not those of a steady flow"]
        if s.get("jam_criterion") == "window mean":
            why = f"the mean shear rate of its last {p.get('jam_steps')} steps or more fell to sigma/jam_eta or below"
        else:
            why = f"eta_r above jam_eta = {p.get('jam_eta', float('nan')):g} or a shear rate <= 0 for {p.get('jam_steps')} steps in a row"
        return [
            f"no steady state: the suspension shear-jammed at {at} ({why}): it does not flow at this phi and sigma; "
            "the averages in the file's summary are of the approach to the jam, not of a flow"
        ]
    if s.get("n_rows", 0) <= 0:
        return []
    values = (
        f"eta_r = {pm('viscosity')}, mu = {pm('mu')}, P = {pm('particle_pressure', ' sigma0')}, "
        f"Z = {pm('contact_number')}, max overlap {100 * s['max_overlap']:.2f}% of a"
    )
    window = f"after strain {s['transient']:.2f} ({s['n_rows']} rows)"
    if r.outcome == "finished":
        out = [f"steady state {window}: {values}"]
    else:
        how = {"interrupted": "was interrupted", "wall_limit": "stopped at its wall limit"}.get(
            r.outcome, f"ended ({r.outcome})"
        )
        out = [
            f"not a steady state: the run {how} before its end (strain {desc.strain:g}; rerun the command to "
            f"resume it); averages so far {window}: {values}"
        ]
    if args.protocol == "rate":
        out.append(f"rate control at {args.shear_rate:g}: sigma_xy = {pm('shear_stress', ' sigma0')}")
    return out


def _clock_text(r) -> str:
    """Where run ``r`` stopped, on its protocol's clock: ``strain 3.000`` for a steady run,
    ``protocol strain 4.000`` under a protocol (the strain along the imposed direction: the
    cell's strain goes back after a reversal and oscillates), ``cycle 5.000`` for oscillatory
    shear."""
    s = r.summary
    if "final_clock" not in s:
        return f"strain {float(s.get('final_strain', float('nan'))):.3f}"
    kind = (r.params.get("protocol") or {}).get("kind")
    return f"{'cycle' if kind == 'oscillation' else 'protocol strain'} {float(s['final_clock']):.3f}"


def _protocol_lines(r) -> list[str]:
    """The protocol's own results in a few lines (forcespace.protocols)."""
    from ..flowcurve import format_value

    p = r.protocol
    kind = p.get("description", {}).get("kind")
    out = []
    if kind == "oscillation" and not p.get("n_cycles"):
        out.append(
            "0 cycles analysed (none whole after the transient cycles): G' = G'' = not measured; run more --cycles"
        )
    elif kind == "oscillation":

        def pm(k):
            return format_value(p, k, "one cycle")

        out.append(
            f"{p['n_cycles']} cycles analysed: G' = {pm('G_prime')}, G'' = {pm('G_double_prime')} sigma0, "
            f"eta' = G''/omega = {pm('eta_prime')}, I3/I1 = {p['I3_I1']:.3g}, I5/I1 = {p['I5_I1']:.3g}"
        )
    elif kind == "reversal":
        t = p["reversals"]
        for k in range(len(t["reversal"])):
            out.append(
                f"reversal at strain {t['protocol_strain'][k]:.3f}: eta_r {t['viscosity_before'][k]:.4g} before, "
                f"{t['viscosity_min_after'][k]:.4g} at its minimum (strain {t['strain_of_min'][k]:.3f} after), "
                f"{t['viscosity_recovered'][k]:.4g} recovered (half-way back after {t['half_recovery_strain'][k]:.3f})"
            )
    elif kind == "ramp":
        t = p["steps"]
        out.append("step branch sigma/sigma0 shear_rate eta_r mu Z")
        for k in range(len(t["step"])):
            out.append(
                f"{int(t['step'][k]):4d} {int(t['branch'][k]):+d} {t['stress'][k]:9.4g} {t['shear_rate'][k]:10.4g} "
                f"{format_value({'v': t['viscosity'][k], 'v_err': t['viscosity_err'][k]}, 'v', 'step too short')} "
                f"{t['mu'][k]:7.3g} {t['contact_number'][k]:6.3g}"
            )
    return out
