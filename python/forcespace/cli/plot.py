"""``forcespace plot``: the paper's figures (or one simulation's time series and snapshots) from a results file (:mod:`forcespace.plots`)."""

from __future__ import annotations

import sys
from pathlib import Path

from .registry import CommandError, arg, command


@command(
    "plot",
    help="write the paper's figures (Figs. 1-15 where the data exist) from a results file as PNG; "
    "for one simulation's file (no rheology): its time series and snapshots, and for a flowcurve file its flow "
    "curve too",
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
    from ..plots.figures import FIGURE_NAMES, write_figures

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
