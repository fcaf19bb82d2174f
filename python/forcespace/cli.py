"""The ``forcespace`` command.

Subcommands register themselves with :func:`command`; adding one (``pipeline``, ``plot``) is one
small function::

    @command("plot", help="draw the paper's figures from a results file",
             arguments=[arg("file", help="results file (.h5)"), arg("--out", default="figures")])
    def _plot(args) -> int:
        ...
        return 0

Exit codes: 0 success, 1 the work failed (bad or refused file, invalid data, a
:class:`~forcespace.errors.ForcespaceError`: the message says why), 2 bad usage (argparse), 130
interrupted by Ctrl-C. Set ``FORCESPACE_TRACEBACK=1`` to get the full traceback of a failure
instead of the one-line message.

Every handler lives here (the modules it calls take plain arguments and raise the package's
errors); the ``simulate`` options, their defaults and help texts come from the engine's
parameter table (:mod:`forcespace.params`).
"""

from __future__ import annotations

import argparse
import os
import sys
import warnings
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from . import params as _params
from .errors import ForcespaceError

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
    print(f"forcespace: warning: {message}", file=sys.stderr if file is None else file)


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``forcespace`` command; returns the exit code."""
    parser = build_parser()
    args = parser.parse_args(argv)
    if getattr(args, "_run", None) is None:
        parser.print_usage(sys.stderr)
        print("forcespace: error: choose a command (see forcespace --help)", file=sys.stderr)
        return 2
    try:
        with warnings.catch_warnings():
            warnings.showwarning = _show_warning
            return int(args._run(args) or 0)
    except KeyboardInterrupt:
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
    help="print what a results file holds (provenance, schema, per point what each stage holds)",
    arguments=[
        arg("file", help="results file (.h5)"),
        arg("--demo", action="store_true",
            help="first write a small demo file to FILE (a random packing with repulsion forces), then print it"),
        arg("--max-items", type=positive_int, default=8, metavar="K",
            help="list at most K entries per group (default 8)"),
    ],
)
def _info(args) -> int:
    from . import io
    from .store import describe

    if args.demo:
        write_demo(args.file)
    with io.open_results(args.file) as f:
        for line in describe(f, max_items=args.max_items):
            print(line)
    return 0


#: Parameters of the demo file (``forcespace info --demo``).
DEMO_PARAMS = {"n_small": 24, "n_large": 16, "radius_large": 1.4, "phi": 0.45, "box_aspect": 1.0,
               "strains": [0.0, 0.05, 0.1], "repulsion_length": 0.2, "pair_range_gap": 0.5}
DEMO_SEED = 20180912


def _random_packing(rng, radii: np.ndarray, lx: float, ly: float, max_tries: int = 100000) -> np.ndarray:
    """Random sequential addition of non-overlapping disks in the periodic box [0, lx) × [0, ly)
    (largest first); brute-force minimum image, fine for a few dozen disks."""
    pos = np.zeros((len(radii), 2))
    placed = np.zeros(len(radii), dtype=bool)
    for k in np.argsort(-radii, kind="stable"):
        for _ in range(max_tries):
            x = rng.uniform((0.0, 0.0), (lx, ly))
            d = pos[placed] - x
            d -= np.round(d / (lx, ly)) * (lx, ly)
            if np.all(np.hypot(d[:, 0], d[:, 1]) > radii[placed] + radii[k]):
                break
        else:
            raise RuntimeError("random sequential addition failed: lower the area fraction")
        pos[k] = x
        placed[k] = True
    return pos


def demo_snapshots(seed: int = DEMO_SEED):
    """The demo's snapshots: one random non-overlapping bidisperse packing (radii 1 and 1.4, in
    ``a``), sheared affinely to each strain of ``DEMO_PARAMS["strains"]`` in its Lees–Edwards
    box, with every pair of surface gap below 0.5 and its repulsion ``F0 (a_i a_j/(a_i + a_j))
    exp(−g/λ)`` along +n (force of i on j, pushing j away from i; spec suspension-dynamics §4,
    with a demo λ = 0.2 a so that the forces are visible). Returns ``(snapshots, box)``."""
    from .cell import Cell
    from .snapshot import Snapshot

    p = DEMO_PARAMS
    rng = np.random.default_rng(seed)
    radii = np.r_[np.ones(p["n_small"]), np.full(p["n_large"], p["radius_large"])]
    area = np.pi * np.sum(radii**2) / p["phi"]
    ly = np.sqrt(area / p["box_aspect"])
    lx = area / ly
    base = _random_packing(rng, radii, lx, ly)
    snaps = []
    for strain in p["strains"]:
        cell = Cell.lees_edwards(lx, ly, strain)
        pos = base + np.c_[strain * base[:, 1], np.zeros(len(base))]
        pairs = cell.pairs_within(pos, 2 * p["radius_large"] + p["pair_range_gap"])
        gap = pairs.r - radii[pairs.i] - radii[pairs.j]
        keep = gap < p["pair_range_gap"]
        i, j, d, r, g = pairs.i[keep], pairs.j[keep], pairs.d[keep], pairs.r[keep], gap[keep]
        ai, aj = radii[i], radii[j]
        mag = ai * aj / (ai + aj) * np.exp(-np.maximum(g, 0.0) / p["repulsion_length"])
        snaps.append(Snapshot.from_arrays(
            pos, radii, cell, np.c_[i, j], {"repulsion": mag[:, None] * d / r[:, None]},
            strain=strain, meta={"source": "forcespace info --demo", "seed": seed},
        ))
    return snaps, (lx, ly)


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
        arg("--stress", type=float, default=None, help="imposed stress σ in σ0 (default: the snapshots' target stress)"),
    ],
)
def _import_lfdem(args) -> int:
    from .lfdem import import_lfdem

    summary = import_lfdem(args.prefix, args.out, phi=args.phi, stress=args.stress, progress=True)
    print(summary)
    return 0


# --------------------------------------------------------------------------------------------
# simulate (python/forcespace/simulate.py)
# --------------------------------------------------------------------------------------------


def _engine_help(name: str, text: str) -> str:
    """Help text of an engine parameter with its range and default from the engine's table."""
    p = _params.PARAMETERS[name]
    default = "" if p.default is None else f"; default {p.default:g}" if isinstance(p.default, float) else f"; default {p.default}"
    return f"{text} ({p.range_text}{default})".replace("%", "%%")


def _simulate_arguments() -> list:
    p = _params.PARAMETERS
    return [
        arg("--phi", type=float, required=True, help=f"area fraction ({p['phi'].range_text})"),
        arg("--stress", type=float, required=True, help="imposed shear stress sigma_xy in sigma0 (> 0)"),
        arg("--n", type=positive_int, default=2000, help="number of particles (default 2000)"),
        arg("--strain", type=float, default=20.0, help="total strain to reach (default 20)"),
        arg("--seed", type=int, default=0, help="seed of the initial packing (default 0)"),
        arg("--out", required=True, metavar="FILE", help="results file (.h5); an existing checkpoint of the point is resumed"),
        arg("--fresh", action="store_true", help="ignore a checkpoint in FILE and start from a new packing"),
        arg("--integrator", choices=list(p["integrator"].choices), default=None,
            help=f"predictor-corrector or Euler (default {p['integrator'].default})"),
        arg("--disp-max", type=float, default=None,
            help=_engine_help("disp_max", "largest non-affine displacement and strain per step, a")),
        arg("--kn", type=float, default=None, help="fixed normal stiffness k_n in F0/a (default: adapted for the overlap "
                                                   f"to stay <= max_overlap = {p['max_overlap'].default:g})"),
        arg("--mu-f", type=float, default=None, help=_engine_help("mu_f", "friction coefficient (0: frictionless)")),
        arg("--no-repulsion", action="store_true", help="switch the electrostatic repulsion off"),
        arg("--snapshot", type=float, action="append", default=None, metavar="STRAIN",
            help="store a snapshot (contact network with forces) at this strain; repeatable"),
        arg("--transient", type=float, default=None, help="strain excluded from the steady-state summary (default: a third, >= 1)"),
        arg("--checkpoint-every", type=float, default=1.0, help="strain between checkpoints (default 1)"),
        arg("--quiet", action="store_true", help="no progress bar"),
    ]


@command(
    "simulate",
    help="run one stress-controlled simulation (phi, sigma) into a results file; resumes from its "
         "checkpoint, Ctrl-C stops cleanly (exit code 130) keeping what was computed",
    arguments=_simulate_arguments(),
)
def _simulate(args) -> int:
    from .simulate import simulate

    r = simulate(phi=args.phi, stress=args.stress, n=args.n, strain=args.strain, seed=args.seed,
                 results=args.out, resume=not args.fresh and os.path.exists(args.out),
                 integrator=args.integrator, disp_max=args.disp_max, kn=args.kn, mu_f=args.mu_f,
                 repulsion=False if args.no_repulsion else None, snapshot_strains=args.snapshot or (),
                 transient=args.transient, checkpoint_every=args.checkpoint_every, progress=not args.quiet)
    s = r.summary

    def pm(k, unit=""):
        return f"{s[k]:.4g} ± {s[k + '_err']:.2g}{unit}"

    print(f"phi = {args.phi:g}, sigma = {args.stress:g} sigma0, N = {args.n}: {r.outcome} at strain "
          f"{s['final_strain']:.3f} ({s['steps']} steps, {r.steps_per_second:.0f} steps/s this call)")
    if s.get("n_rows", 0) > 0:
        print(f"steady state after strain {s['transient']:.2f} ({s['n_rows']} rows): eta_r = {pm('viscosity')}, "
              f"mu = {pm('mu')}, P = {pm('particle_pressure', ' sigma0')}, Z = {pm('contact_number')}, "
              f"max overlap {100 * s['max_overlap']:.2f}% of a")
    print(f"written to {args.out}")
    return 130 if r.outcome == "interrupted" else 0


def write_demo(path) -> None:
    """Write the demo results file: provenance, one point (φ = 0.45, σ = 0: a static packing
    sheared affinely), its snapshots under ``simulation/snapshots`` and a ``simulation/timeseries``
    table of the pair virial: shear stress ``−6πΣ_xy/(Lx Ly)`` and pressure
    ``6π(Σ_xx + Σ_yy)/(2 Lx Ly)`` in σ0, pair count, strain."""
    from . import io
    from .store import write_snapshot

    snaps, (lx, ly) = demo_snapshots()
    area = lx * ly
    vir = np.array([s.virial() for s in snaps])
    with io.open_results(path, "w") as f:
        io.write_provenance(f, dict(DEMO_PARAMS, lx=lx, ly=ly), {"packing": DEMO_SEED}, stage="demo")
        point = io.point_group(f, DEMO_PARAMS["phi"], 0.0, create=True)
        sim = io.stage_group(point, "simulation", create=True)
        io.write_attrs(sim, {"source": {"program": "forcespace info --demo"}})
        shots = sim.require_group("snapshots")
        for s in snaps:
            write_snapshot(shots, s, io.next_record_name(shots))
        io.write_table(
            sim, "timeseries",
            {"strain": [s.strain for s in snaps],
             "shear_stress": -6 * np.pi * vir[:, 0, 1] / area,
             "particle_pressure": 6 * np.pi * (vir[:, 0, 0] + vir[:, 1, 1]) / (2 * area),
             "n_pairs": [s.n_pairs for s in snaps]},
            {"strain": "1", "shear_stress": io.UNITS["stress"], "particle_pressure": io.UNITS["stress"],
             "n_pairs": "1"},
        )


# --------------------------------------------------------------------------------------------
# pipeline and plot (python/forcespace/pipeline.py, python/forcespace/plots/figures.py)
# --------------------------------------------------------------------------------------------


@command(
    "pipeline",
    help="run the whole chain over a (phi, sigma) grid (simulate → tiling → g2/fit → potential → "
         "Monte Carlo → mu_theory → rheology and figures); resumable",
    arguments=[
        arg("--preset", choices=["quick", "paper"], default=None, help="shipped configuration (default quick)"),
        arg("--config", default=None, metavar="FILE", help="TOML configuration laid over the preset"),
        arg("--scheduler", default=None, metavar="ADDRESS", help="Dask scheduler (tcp://host:8786); default: local processes"),
        arg("--workers", type=positive_int, default=None, metavar="N", help="local worker processes"),
        arg("--out", required=True, metavar="DIR", help="output directory (points/, results.h5, figures/)"),
        arg("--no-plots", action="store_true", help="do not write the figures"),
    ],
)
def _pipeline(args) -> int:
    """``forcespace pipeline``: bad configuration or an unreachable scheduler → a one-line
    message (exit code 1); Ctrl-C → exit code 130 (rerun to resume)."""
    from .config import ConfigError, load_config
    from .pipeline import PipelineError, default_stages, estimate_cost, format_cost, run_pipeline, stage_availability

    try:
        cfg = load_config(args.config, preset=args.preset)
    except ConfigError as e:
        raise CommandError(str(e)) from None
    est = estimate_cost(cfg)
    if args.workers:
        est["workers"] = args.workers
        est["wall_s_local"] = est["total_cpu_s"] / args.workers
    n_points = len(cfg.points) if not cfg.input.file else "imported"
    print(f"forcespace pipeline: {cfg.study.name} ({cfg.source}); {n_points} points "
          f"φ = {cfg.phi}, σ = {cfg.sigma} σ0 → {args.out}")
    print(format_cost(est))
    for k, v in stage_availability(default_stages(imported=bool(cfg.input.file))).items():
        print(f"  stage {k:<10} {'ready' if v is None else 'UNAVAILABLE: ' + v}")
    sys.stdout.flush()
    try:
        rep = run_pipeline(cfg, args.out, scheduler=args.scheduler, workers=args.workers,
                           plots=False if args.no_plots else None, progress=True,
                           log=lambda m: print(f"  {m}", file=sys.stderr))
    except PipelineError as e:
        raise CommandError(str(e)) from None
    print("per-stage results (points):")
    for stage, c in rep.counts().items():
        print(f"  {stage:<10} " + ", ".join(f"{n} {k}" for k, n in sorted(c.items())))
    failed = [(p, st, r.get("reason", "")) for p, ss in rep.statuses.items() for st, r in ss.items()
              if r["status"] == "failed"]
    for p, st, why in failed[:10]:
        print(f"  failed: {p} {st}: {why}")
    print(f"study file: {rep.study_file}")
    if rep.figures:
        print(f"figures: {len(rep.figures)} in {Path(rep.figures[0]).parent}")
    if rep.interrupted:
        print("interrupted: rerun the same command to resume", file=sys.stderr)
        return 130
    return 0


@command(
    "plot",
    help="write the paper's figures (Figs. 1-15 where the data exist) from a results file as PNG",
    arguments=[
        arg("file", help="results file (.h5), e.g. OUT/results.h5 of a pipeline"),
        arg("--out", default=None, metavar="DIR", help="directory for the PNGs (default: figures/ beside FILE)"),
        arg("--fig", action="append", default=None, metavar="N", help="only figure N (1-15 or 'flow'); repeatable"),
    ],
)
def _plot(args) -> int:
    """``forcespace plot FILE [--out DIR] [--fig N ...]``."""
    from .plots.figures import FIGURE_NAMES, write_figures

    figs = None
    if args.fig:
        figs = []
        for x in args.fig:
            if x == "flow":
                figs.append(x)
                continue
            try:
                n = int(x)
            except ValueError:
                raise CommandError(f"--fig {x!r}: expected a figure number 1-15 or 'flow'") from None
            if n not in FIGURE_NAMES:
                raise CommandError(f"--fig {n}: expected a figure number 1-15 or 'flow'")
            figs.append(n)
    out = Path(args.out) if args.out else Path(args.file).resolve().parent / "figures"
    paths = write_figures(args.file, out, figures=figs, log=lambda m: print(f"  {m}", file=sys.stderr))
    print(f"wrote {len(paths)} figure(s) to {out}")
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
