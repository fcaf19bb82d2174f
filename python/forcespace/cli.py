"""The ``forcespace`` command.

Subcommands register themselves with :func:`command`; adding one (``pipeline``, ``plot``) is one
small function::

    @command("plot", help="draw the paper's figures from a results file",
             arguments=[arg("file", help="results file (.h5)"), arg("--out", default="figures")])
    def _plot(args) -> int:
        ...
        return 0

Exit codes: 0 success (also when the reader of the output goes away: ``forcespace info FILE |
head -1``), 1 the work failed (bad or refused file, invalid data or parameters, a full disk, a
:class:`~forcespace.errors.ForcespaceError`: the message says why; for ``pipeline``, any point
whose stage failed; for ``flowcurve``, any point that failed; for ``plot --fig``, none of the
figures asked for could be drawn), 2 bad usage (argparse: an unknown option, a value that is
not a number), 130 interrupted by Ctrl-C, 143 stopped by SIGTERM (handled like Ctrl-C: the run
stops cleanly and keeps what it computed). Set
``FORCESPACE_TRACEBACK=1`` to get the full traceback of a failure instead of the one-line
message.

Every handler lives here (the modules it calls take plain arguments and raise the package's
errors); the ``simulate`` options, their defaults and help texts come from the engine's
parameter table (:mod:`forcespace.params`).

Length: about 990 lines (formatted), one handler per command (``info``, ``import-lfdem``,
``simulate``, ``flowcurve``, ``pipeline``, ``plot``, ``migrate``) beside the registry and the
process-wide handling of SIGTERM, closed pipes and warnings: the handlers are the command line's only code,
kept together so that exit codes and messages stay uniform.
"""

from __future__ import annotations

import argparse
import os
import sys
import warnings
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

from . import params as _params
from .config import PRESETS
from .demo import DEMO_PARAMS, DEMO_SEED, demo_snapshots, write_demo  # noqa: F401 (forcespace info --demo)
from .errors import ForcespaceError

#: ``forcespace pipeline`` asks before sweeps estimated above this many CPU hours (--yes).
CONFIRM_CPU_HOURS_TEXT = "10"

#: Registered subcommands, in the order they appear in ``forcespace --help``.
COMMANDS: dict[str, _Command] = {}


@dataclass
class _Arg:
    flags: tuple[str, ...]
    kwargs: dict = field(default_factory=dict)


def arg(*flags: str, **kwargs) -> _Arg:
    """One argparse argument of a subcommand (same parameters as ``add_argument``)."""
    return _Arg(flags, kwargs)


@dataclass
class _Command:
    name: str
    help: str
    arguments: list[_Arg]
    run: Callable[[argparse.Namespace], int]


def command(name: str, *, help: str, arguments: Sequence[_Arg] = ()):
    """Register the decorated ``run(args) -> int`` as subcommand ``name``."""

    def deco(run):
        if name in COMMANDS:
            raise ValueError(f"subcommand {name!r} is registered twice")
        COMMANDS[name] = _Command(name, help, list(arguments), run)
        return run

    return deco


def positive_int(text: str) -> int:
    """argparse type: an integer >= 1 (bad values are usage errors, exit code 2)."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer >= 1, got {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"expected an integer >= 1, got {value}")
    return value


class CommandError(Exception):
    """A failure a subcommand reports as a one-line message (exit code 1), no traceback."""


def build_parser() -> argparse.ArgumentParser:
    from . import __version__

    parser = argparse.ArgumentParser(
        prog="forcespace",
        description="Dense frictional suspensions: simulation and force-space analysis.",
    )
    parser.add_argument("--version", action="version", version=f"forcespace {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for cmd in COMMANDS.values():
        p = sub.add_parser(cmd.name, help=cmd.help, description=cmd.help)
        for a in cmd.arguments:
            p.add_argument(*a.flags, **a.kwargs)
        p.set_defaults(_run=cmd.run)
    return parser


def _show_warning(message, category, filename, lineno, file=None, line=None):
    """Warnings as one line each, written above any progress bar (not glued onto it)."""
    text = f"forcespace: warning: {message}"
    try:
        from tqdm import tqdm

        tqdm.write(text, file=sys.stderr if file is None else file)
    except ImportError:  # pragma: no cover
        print(text, file=sys.stderr if file is None else file)


def _quiet_stdout() -> None:
    """The reader of stdout went away (``forcespace info FILE | head -1``): send the rest of
    the output nowhere, so that the interpreter's last flush does not fail either."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        os.close(devnull)
    except (OSError, ValueError):  # pragma: no cover
        pass


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``forcespace`` command; returns the exit code."""
    parser = build_parser()
    args = parser.parse_args(argv)
    args._argv = list(sys.argv[1:] if argv is None else argv)
    if getattr(args, "_run", None) is None:
        parser.print_usage(sys.stderr)
        print("forcespace: error: choose a command (see forcespace --help)", file=sys.stderr)
        return 2
    from . import interrupts

    interrupts.install()  # a Ctrl-C or SIGTERM swallowed by a destructor is delivered again
    from .interrupts import SigtermAsInterrupt

    term = SigtermAsInterrupt()
    args._term = term
    try:
        with warnings.catch_warnings(), term:
            warnings.showwarning = _show_warning
            rc = int(args._run(args) or 0)
            sys.stdout.flush()  # a closed pipe shows here, not at exit
        if term.received and rc == 130:
            print("forcespace: terminated (SIGTERM)", file=sys.stderr)
            return 143
        return rc
    except BrokenPipeError:
        _quiet_stdout()
        return 0
    except KeyboardInterrupt:
        if term.received:
            print("forcespace: terminated (SIGTERM)", file=sys.stderr)
            return 143
        print("forcespace: interrupted", file=sys.stderr)
        return 130
    except (CommandError, ForcespaceError, ValueError, KeyError, OSError) as e:
        if os.environ.get("FORCESPACE_TRACEBACK"):
            raise
        msg = e.args[0] if isinstance(e, KeyError) and e.args else e
        print(f"forcespace {args.command}: error: {msg}", file=sys.stderr)
        return 1


# --------------------------------------------------------------------------------------------
# info
# --------------------------------------------------------------------------------------------


@command(
    "info",
    help="summarise a results file (per point: what each stage holds, the pipeline's status); --all for everything",
    arguments=[
        arg("file", help="results file (.h5)"),
        arg(
            "--demo",
            action="store_true",
            help="first write a small demo file to FILE (a random packing with repulsion forces), then print it",
        ),
        arg("--all", action="store_true", help="everything the file holds, group by group (default: a summary)"),
        arg(
            "--max-items",
            type=positive_int,
            default=8,
            metavar="K",
            help="with --all: list at most K entries per group (default 8)",
        ),
    ],
)
def _info(args) -> int:
    from . import io
    from .store import describe, summarize

    if args.demo:
        if os.path.exists(args.file):
            raise CommandError(f"{args.file} exists: --demo writes a new file; remove it or choose another name")
        write_demo(args.file)
    with io.open_results(args.file) as f:
        lines = describe(f, max_items=args.max_items) if args.all else summarize(f)
        for line in lines:
            print(line)
    return 0


# --------------------------------------------------------------------------------------------
# import-lfdem
# --------------------------------------------------------------------------------------------


@command(
    "import-lfdem",
    help="convert an LF_DEM 2D run (par_/int_/data_/st_ files) into a results file",
    arguments=[
        arg("prefix", help="run prefix (directory/NAME for par_NAME.dat ...), one of its files, or its directory"),
        arg("--out", required=True, help="results file to write or update (.h5)"),
        arg("--phi", type=float, default=None, help="area fraction of the point (default: the files' VF)"),
        arg(
            "--stress", type=float, default=None, help="imposed stress σ in σ0 (default: the snapshots' target stress)"
        ),
    ],
)
def _import_lfdem(args) -> int:
    import math

    from .lfdem import import_lfdem

    if args.stress is not None and not (math.isfinite(args.stress) and args.stress > 0):
        raise CommandError(f"--stress = {args.stress:g} must be a finite number > 0 (the imposed stress, sigma0)")
    if args.phi is not None and not 0 < args.phi < 1:
        raise CommandError(f"--phi = {args.phi:g} must be an area fraction in (0, 1)")

    summary = import_lfdem(args.prefix, args.out, phi=args.phi, stress=args.stress, progress=True)
    print(summary)
    return 0


# --------------------------------------------------------------------------------------------
# simulate (python/forcespace/simulate.py)
# --------------------------------------------------------------------------------------------


def _engine_help(name: str, text: str) -> str:
    """Help text of an engine parameter with its range and default from the engine's table."""
    p = _params.PARAMETERS[name]
    if p.default is None or isinstance(p.default, bool):
        default = ""
    elif isinstance(p.default, float):
        default = f"; default {p.default:g}"
    else:
        default = f"; default {p.default}"
    return f"{text} ({p.range_text}{default})".replace("%", "%%")


def _choice(name: str, text: str):
    """An option choosing among the engine's words for parameter ``name`` (default: the engine's)."""
    p = _params.PARAMETERS[name]
    return dict(choices=list(p.choices), default=None, help=f"{text} (default {p.default})")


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
            "forcespace import-lfdem); --strain is then the strain to add; tangential springs start unstretched",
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
        arg(
            "--dashpot",
            **_choice(
                "dashpot", "contact dashpot: LF_DEM's relaxation-time model or the lubrication frozen at contact"
            ),
        ),
        arg(
            "--contact-relaxation-time",
            type=float,
            default=None,
            help=_engine_help("contact_relaxation_time", "contact relaxation time t_r of the relaxation dashpot"),
        ),
        arg(
            "--dt-rule",
            **_choice("dt_rule", "time-step rule: non-affine and sliding speeds (LF_DEM's) or rim speeds too"),
        ),
        arg(
            "--rotation-stresslet",
            **_choice(
                "rotation_stresslet",
                "rotation term of the lubrication stresslet: YH (reciprocal theorem) or YM (LF_DEM's)",
            ),
        ),
        arg(
            "--threads",
            type=positive_int,
            default=None,
            help=_engine_help("threads", "threads for the per-pair work (results identical)"),
        ),
        arg(
            "--min-shear-rate",
            type=float,
            default=None,
            help=_engine_help(
                "min_shear_rate", "end the run as 'stalled' when the shear rate stays below this, F0/(6 pi eta0 a^2)"
            ),
        ),
        arg("--max-wall-s", type=float, default=None, help="end the run (resumable) after this many seconds"),
        arg(
            "--min-overlap",
            type=float,
            default=None,
            help=_engine_help(
                "min_overlap",
                "lower end of the stiffness rule's overlap band: k_n is softened while the largest overlap "
                "stays below it (0: k_n only raised, the rule before 2026-12-21)",
            ),
        ),
        arg(
            "--integrator", **_choice("integrator", "explicit Euler, predictor-corrector, or implicit contact springs")
        ),
        arg(
            "--disp-max",
            type=float,
            default=None,
            help=_engine_help("disp_max", "largest non-affine displacement and strain per step, a"),
        ),
        arg(
            "--kn",
            type=float,
            default=None,
            help="fixed normal stiffness k_n in F0/a (default: adapted for the overlap "
            f"to stay <= max_overlap = {p['max_overlap'].default:g})",
        ),
        arg("--mu-f", type=float, default=None, help=_engine_help("mu_f", "friction coefficient (0: frictionless)")),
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
            help="strain excluded from the steady-state summary (default: a third, >= 1)",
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
    """Snapshot ``index`` (strain order) of the simulation stage of ``point`` in ``path``."""
    from . import io, store

    with io.open_results(path, "r") as f:
        points = io.list_points(f)
        if point is None:
            if len(points) != 1:
                raise CommandError(
                    f"--from {path}: it holds {len(points)} points {points}; choose one with --from-point PHI SIGMA"
                )
            point = points[0]
        try:
            g = io.stage_group(io.point_group(f, *point), "simulation")
            names = store.list_snapshots(g["snapshots"])
        except KeyError:
            raise CommandError(f"--from {path}: no simulation snapshots at point {tuple(point)}") from None
        if not names:
            raise CommandError(f"--from {path}: point {tuple(point)} has no snapshots")
        if not -len(names) <= index < len(names):
            raise CommandError(f"--from-snapshot = {index} is out of range: {-len(names)} <= K < {len(names)} ({path})")
        return store.read_snapshot(g["snapshots"][names[index]])


@command(
    "simulate",
    help="run one stress-controlled simulation (phi, sigma) into a results file; resumes from its "
    "checkpoint, Ctrl-C stops cleanly (exit code 130) keeping what was computed",
    arguments=_simulate_arguments(),
)
def _simulate(args) -> int:
    from .protocols import parse_protocol
    from .simulate import continue_from, simulate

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
        integrator=args.integrator,
        disp_max=args.disp_max,
        kn=args.kn,
        min_overlap=args.min_overlap,
        mu_f=args.mu_f,
        repulsion=False if args.no_repulsion else None,
        snapshot_strains=args.snapshot or (),
        transient=args.transient,
        checkpoint_every=args.checkpoint_every,
        progress=not args.quiet,
        dashpot=args.dashpot,
        contact_relaxation_time=args.contact_relaxation_time,
        dt_rule=args.dt_rule,
        rotation_stresslet=args.rotation_stresslet,
        threads=args.threads,
        min_shear_rate=args.min_shear_rate,
        max_wall_s=args.max_wall_s,
        protocol=None if args.protocol == "stress" else protocol,
    )
    if args.from_file is not None:
        if args.phi is not None:
            raise CommandError("--phi cannot be given with --from (the snapshot fixes it)")
        snap = _from_snapshot(args.from_file, args.from_snapshot, args.from_point)
        if common["resume"]:
            raise CommandError(
                f"--out {args.out} exists: --from starts a new run; use --fresh to overwrite its point or another --out"
            )
        r = continue_from(snap, args.strain, stress=args.stress, **common)
        args.phi, args.stress, args.n = r.params["phi"], r.params["stress"], r.params["n"]
    else:
        if args.phi is None or args.stress is None:
            raise CommandError(
                "--phi and --stress are required (unless --from FILE; under rate control --stress is the "
                "nominal stress naming the point and setting the k_n default)"
            )
        r = simulate(phi=args.phi, stress=args.stress, n=args.n, strain=args.strain, seed=args.seed, **common)
    from .flowcurve import format_value

    s = r.summary

    def pm(k, unit=""):
        text = format_value(s, k)
        return text.replace(" (no error", f"{unit} (no error") if " (no error" in text else text + unit

    if r.meta.get("unchanged"):
        print(
            f"phi = {args.phi:g}, sigma = {args.stress:g} sigma0, N = {args.n}: nothing run, {args.out} left "
            f"unchanged ({r.outcome} at {_clock_text(r)}, beyond the end asked for; see the warning above)"
        )
        return 0
    print(
        f"phi = {args.phi:g}, sigma = {args.stress:g} sigma0, N = {args.n}: {r.outcome} at {_clock_text(r)} "
        f"({s['steps']} steps, {r.steps_per_second:.0f} steps/s this call)"
    )
    if s.get("n_rows", 0) > 0 and args.protocol in ("stress", "rate"):
        print(
            f"steady state after strain {s['transient']:.2f} ({s['n_rows']} rows): eta_r = {pm('viscosity')}, "
            f"mu = {pm('mu')}, P = {pm('particle_pressure', ' sigma0')}, Z = {pm('contact_number')}, "
            f"max overlap {100 * s['max_overlap']:.2f}% of a"
        )
        if args.protocol == "rate":
            print(f"rate control at {args.shear_rate:g}: sigma_xy = {pm('shear_stress', ' sigma0')}")
    for line in _protocol_lines(r):
        print(line)
    print(f"written to {args.out}")
    return 130 if r.outcome == "interrupted" else 0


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
    from .flowcurve import format_value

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


# --------------------------------------------------------------------------------------------
# flowcurve (python/forcespace/flowcurve.py)
# --------------------------------------------------------------------------------------------


def _phi_list(text: str) -> list[float]:
    try:
        return [float(x) for x in text.replace(",", " ").split()]
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected area fractions, got {text!r}") from None


@command(
    "flowcurve",
    help="steady flow curves eta_r(sigma), shear rate, mu, P, N1, Z with errors at one or more phi: the "
    "points in parallel (local processes or --scheduler for Dask), resumable, one figure with the DST "
    "criterion d ln(shear rate)/d ln(sigma) = 0 marked",
    arguments=[
        arg("--phi", type=_phi_list, nargs="+", required=True, help="area fraction(s), e.g. 0.78 or 0.76,0.78"),
        arg(
            "--stress",
            required=True,
            metavar="LO:HI:K|S1,S2,...",
            help="stresses in sigma0: K log-spaced from LO to HI, or a list",
        ),
        arg("--n", type=int, default=500, help="number of particles (checked like simulate's --n; default 500)"),
        arg("--strain", type=float, default=12.0, help="strain of each point (default 12)"),
        arg("--transient", type=float, default=None, help="strain left out of the averages (default: a third, >= 1)"),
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
        arg("--fresh", action="store_true", help="drop the point files and start every point afresh"),
        arg("--no-figure", action="store_true", help="do not write the figure (FILE with .png)"),
        arg("--kn", type=float, default=None, help="fixed normal stiffness k_n in F0/a (default: adapted)"),
        arg("--mu-f", type=float, default=None, help="friction coefficient (default 1)"),
        arg(
            "--integrator", **_choice("integrator", "explicit Euler, predictor-corrector, or implicit contact springs")
        ),
        arg("--disp-max", type=float, default=None, help="largest non-affine displacement per step, a"),
        arg("--min-shear-rate", type=float, default=None, help="end a point as 'stalled' below this shear rate"),
    ],
)
def _flowcurve(args) -> int:
    from .flowcurve import FlowCurveInterrupted, flowcurve, format_value

    phis = sorted({p for group in args.phi for p in group})
    engine = {
        k: v
        for k, v in dict(
            kn=args.kn,
            mu_f=args.mu_f,
            integrator=args.integrator,
            disp_max=args.disp_max,
            min_shear_rate=args.min_shear_rate,
        ).items()
        if v is not None
    }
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
            log=lambda m: print(f"  {m}", file=sys.stderr, flush=True),
            **engine,
        )
    except FlowCurveInterrupted as e:
        return _flowcurve_interrupted(args, e)
    t = fc.table()
    print("phi sigma/sigma0 outcome eta_r shear_rate mu P/sigma0 N1/sigma0 Z")
    for i in range(len(t["phi"])):

        def pm(k, i=i):
            return format_value({k: t[k][i], k + "_err": t[k + "_err"][i]}, k)

        outcome = "jammed" if t["jammed"][i] else ("finished" if t["finished"][i] else "unfinished")
        print(
            f"{t['phi'][i]:.4g} {t['sigma'][i]:.4g} {outcome} {pm('viscosity')} {pm('shear_rate')} {pm('mu')} "
            f"{pm('particle_pressure')} {pm('N1')} {pm('contact_number')}"
        )
    for phi, d in fc.dst.items():
        on = ", ".join(f"{x:.3g}" for x in d["onset"]) or "none"
        end = ", ".join(f"{x:.3g}" for x in d["end"]) or "none"
        print(
            f"phi = {phi:g}: DST (d ln gdot/d ln sigma = 0) onset at sigma = {on}, end at {end}; max d ln eta/d ln sigma = {d['max_slope']:.3g}"
        )
    print(f"written to {args.out}")
    if fc.failed:
        for name, why in fc.failed.items():
            print(f"  failed: {name}: {why}", file=sys.stderr)
        print(
            f"forcespace flowcurve: {len(fc.failed)} of {len(fc.failed) + len(fc.rows)} point(s) failed "
            "(listed above; the others are in the file): exit code 1",
            file=sys.stderr,
        )
        return 1
    return 0


def _resume_command(args) -> str:
    """The command line that resumes this one (as typed, without ``--fresh``)."""
    import shlex

    argv = [a for a in (getattr(args, "_argv", None) or [args.command]) if a != "--fresh"]
    return shlex.join(["forcespace", *argv])


def _flowcurve_interrupted(args, e) -> int:
    """What an interrupted ``flowcurve`` kept, per point, and the command that resumes it."""
    term = e.signal == "SIGTERM" or getattr(getattr(args, "_term", None), "received", False)
    how = "terminated (SIGTERM)" if term else "interrupted"
    print(f"forcespace flowcurve: {how}; kept:", file=sys.stderr)
    for name, what in e.kept.items():
        print(f"  {name}: {what}", file=sys.stderr)
    if e.flowcurve.rows:
        print(f"  the finished points are in {args.out}", file=sys.stderr)
    print(f"resume with: {_resume_command(args)}", file=sys.stderr)
    return 143 if term else 130


# --------------------------------------------------------------------------------------------
# pipeline and plot (python/forcespace/pipeline.py, python/forcespace/plots/figures.py)
# --------------------------------------------------------------------------------------------


@command(
    "pipeline",
    help="run the whole chain over a (phi, sigma) grid (simulate → tiling → g2/fit → potential → "
    "Monte Carlo → mu_theory → rheology and figures); resumable",
    arguments=[
        arg(
            "--preset",
            choices=list(PRESETS),
            default=None,
            help="shipped configuration: quick (every analysis stage on the shipped N = 500 study, plus one "
            "live run), smoke (the tiny whole chain), reference, paper; default: smoke's values",
        ),
        arg("--config", default=None, metavar="FILE", help="TOML configuration laid over the preset"),
        arg(
            "--scheduler",
            default=None,
            metavar="ADDRESS",
            help="Dask scheduler (tcp://host:8786); default: local processes",
        ),
        arg("--workers", type=positive_int, default=None, metavar="N", help="local worker processes"),
        arg("--out", required=True, metavar="DIR", help="output directory (points/, results.h5, figures/)"),
        arg("--no-plots", action="store_true", help="do not write the figures"),
        arg(
            "--yes",
            action="store_true",
            help=f"start without asking, even when the cost estimate is above {CONFIRM_CPU_HOURS_TEXT} CPU hours",
        ),
    ],
)
def _pipeline(args) -> int:
    """``forcespace pipeline``: bad configuration, an unusable input file, ``OUT`` in use by
    another pipeline or an unreachable scheduler → a one-line message before anything runs
    (exit code 1); a point whose stage failed → the failures listed, exit code 1; Ctrl-C →
    what was kept, exit code 130 (SIGTERM: 143); rerun to resume."""
    from .config import ConfigError, load_config
    from .pipeline import (
        PipelineError,
        default_stages,
        estimate_cost,
        format_cost,
        format_live_check,
        points_for,
        run_pipeline,
        stage_availability,
    )

    try:
        cfg = load_config(args.config, preset=args.preset)
    except ConfigError as e:
        raise CommandError(str(e)) from None
    try:
        points = points_for(cfg)
    except PipelineError as e:
        raise CommandError(str(e)) from None
    est = estimate_cost(cfg)
    if args.workers:
        est["workers"] = args.workers
        est["wall_s_local"] = (est["total_cpu_s"] - est.get("live_s", 0.0)) / args.workers + est.get("live_s", 0.0)
    if cfg.input.file:
        phis, sigmas = sorted({p for p, _ in points}), sorted({s for _, s in points})
        print(
            f"forcespace pipeline: {cfg.study.name} ({cfg.source}); {len(points)} points imported from "
            f"{cfg.input_file} (φ = {phis}, σ = {sigmas} σ0) → {args.out}"
        )
    else:
        print(
            f"forcespace pipeline: {cfg.study.name} ({cfg.source}); {len(points)} points "
            f"φ = {cfg.phi}, σ = {cfg.sigma} σ0 → {args.out}"
        )
    print(format_cost(est))
    if not _confirm_cost(args, est):
        print("not started (pass --yes to start without asking)", file=sys.stderr)
        return 1
    for k, v in stage_availability(default_stages(imported=bool(cfg.input.file))).items():
        print(f"  stage {k:<10} {'ready' if v is None else 'UNAVAILABLE: ' + v}")
    sys.stdout.flush()
    try:
        rep = run_pipeline(
            cfg,
            args.out,
            scheduler=args.scheduler,
            workers=args.workers,
            plots=False if args.no_plots else None,
            progress=True,
            log=_log_line,
        )
    except PipelineError as e:
        raise CommandError(str(e)) from None
    print("per-stage results (points):")
    for stage, c in rep.counts().items():
        print(f"  {stage:<10} " + ", ".join(f"{n} {k}" for k, n in sorted(c.items())))
    for name, why in list(rep.failed.items())[:10]:
        print(f"  failed: {name}: {why}")
    if len(rep.failed) > 10:
        print(f"  ... and {len(rep.failed) - 10} more failed points (forcespace info {args.out}/results.h5)")
    if rep.live:
        for line in format_live_check(rep.live):
            print(line)
    if rep.live_error:
        print(f"live check failed: {rep.live_error}")
    if rep.study_file is not None and Path(rep.study_file).exists():
        print(f"study file: {rep.study_file}")
    else:
        print("study file: none yet (no point finished)")
    if rep.figures:
        print(f"figures: {len(rep.figures)} in {Path(rep.figures[0]).parent}")
    if rep.interrupted or rep.fatal:
        if rep.kept:
            print(f"kept in {Path(args.out) / 'points'} (every committed stage):")
            for name, what in list(rep.kept.items())[:20]:
                print(f"  {name}: {what}")
            if len(rep.kept) > 20:
                print(f"  ... and {len(rep.kept) - 20} more points")
        else:
            print("kept: nothing (no stage had been committed)")
    if rep.fatal:
        raise CommandError(f"stopped: {rep.fatal}; rerun the same command to resume once it is fixed")
    if rep.interrupted:
        how = "terminated (SIGTERM)" if rep.signal == "SIGTERM" else "interrupted"
        print(f"{how}: rerun the same command to resume", file=sys.stderr)
        return 143 if rep.signal == "SIGTERM" else 130
    if rep.failed:
        print(
            f"forcespace pipeline: {len(rep.failed)} point(s) failed (see above; their other stages are kept): "
            "exit code 1",
            file=sys.stderr,
        )
        return 1
    if rep.live_error:
        print("forcespace pipeline: the live check failed (see above): exit code 1", file=sys.stderr)
        return 1
    return 0


def _log_line(message: str) -> None:
    """A pipeline message on stderr, above the progress bars."""
    try:
        from tqdm import tqdm

        tqdm.write(f"  {message}", file=sys.stderr)
    except ImportError:  # pragma: no cover
        print(f"  {message}", file=sys.stderr)


#: Estimated CPU hours above which ``forcespace pipeline`` asks before it starts (``--yes``).
CONFIRM_CPU_HOURS = float(CONFIRM_CPU_HOURS_TEXT)


def _confirm_cost(args, est: dict) -> bool:
    """Ask before a sweep of more than :data:`CONFIRM_CPU_HOURS` CPU hours (the ``paper``
    preset: about 860 by the model) unless ``--yes``; without a terminal to ask, refuse."""
    hours = est["total_cpu_s"] / 3600.0
    if args.yes or hours <= CONFIRM_CPU_HOURS:
        return True
    question = f"this sweep is estimated at {hours:.0f} CPU hours; start it? [y/N] "
    if not sys.stdin or not sys.stdin.isatty():
        print(f"{question}(no terminal to answer: pass --yes)", file=sys.stderr)
        return False
    try:
        answer = input(question)
    except EOFError:
        return False
    return answer.strip().lower() in ("y", "yes")


@command(
    "plot",
    help="write the paper's figures (Figs. 1-15 where the data exist) from a results file as PNG; "
    "for one simulation's file (no rheology): its time series and snapshots",
    arguments=[
        arg("file", help="results file (.h5), e.g. OUT/results.h5 of a pipeline"),
        arg("--out", default=None, metavar="DIR", help="directory for the PNGs (default: figures/ beside FILE)"),
        arg(
            "--fig",
            action="append",
            default=None,
            metavar="N",
            help="only figure N (1-15, 'flow', 'verdict': the theory's verdict per point, or 'sim': each "
            "point's time series and snapshots); repeatable",
        ),
    ],
)
def _plot(args) -> int:
    """``forcespace plot FILE [--out DIR] [--fig N ...]``."""
    from .plots.figures import FIGURE_NAMES, write_figures

    figs = None
    if args.fig:
        figs = []
        for x in args.fig:
            if x in ("flow", "sim", "verdict"):
                figs.append(x)
                continue
            try:
                n = int(x)
            except ValueError:
                raise CommandError(f"--fig {x!r}: expected a figure number 1-15, 'flow', 'verdict' or 'sim'") from None
            if n not in FIGURE_NAMES:
                raise CommandError(f"--fig {n}: expected a figure number 1-15, 'flow', 'verdict' or 'sim'")
            figs.append(n)
    out = Path(args.out) if args.out else Path(args.file).resolve().parent / "figures"
    paths = write_figures(args.file, out, figures=figs, log=lambda m: print(f"  {m}", file=sys.stderr))
    print(f"wrote {len(paths)} figure(s) to {out}")
    if figs and not paths:
        asked = ", ".join(f"--fig {x}" for x in args.fig)
        raise CommandError(f"none of the figures asked for ({asked}) could be drawn from {args.file} (why: above)")
    return 0


# --------------------------------------------------------------------------------------------
# migrate
# --------------------------------------------------------------------------------------------


@command(
    "migrate",
    help="upgrade a results file of an older schema version in place (atomically)",
    arguments=[arg("file", help="results file (.h5)")],
)
def _migrate(args) -> int:
    from .store import migrate

    old, new = migrate(args.file)
    print(f"{args.file}: schema version {old}" + (" (current, unchanged)" if old == new else f" → {new}"))
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
