"""The ``forcespace`` command.

Subcommands register themselves with :func:`~.registry.command`; adding one (``pipeline``, ``plot``) is one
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
stops cleanly and keeps what it computed; during the start-up's imports too, in one line:
:mod:`forcespace._startup`). Set
``FORCESPACE_TRACEBACK=1`` to get the full traceback of a failure instead of the one-line
message.

A module per subcommand registers its handler — :mod:`.info`, :mod:`.lfdem` (``import-lfdem``),
:mod:`.simulate`, :mod:`.flowcurve`, :mod:`.pipeline`, :mod:`.plot`, :mod:`.migrate` — on the
registry of :mod:`.registry` (the modules they call take plain arguments and raise the
package's errors); this module holds :func:`main`, the process-wide handling of SIGTERM, closed
pipes, warnings and errors that keeps exit codes and messages uniform. The ``simulate`` options,
their defaults and help texts come from the engine's parameter table (:mod:`forcespace.params`),
and the command builds the same run description as :func:`forcespace.simulate`
(:func:`forcespace.run.describe`): an option the run does not use is an error.
"""

from __future__ import annotations

import argparse
import os
import sys
import warnings
from collections.abc import Sequence

from ..demo import DEMO_PARAMS, DEMO_SEED, demo_snapshots, write_demo  # noqa: F401 (forcespace info --demo)
from ..errors import ForcespaceError
from . import flowcurve, info, lfdem, migrate, pipeline, plot, simulate  # noqa: F401 (they register)
from .pipeline import CONFIRM_CPU_HOURS, CONFIRM_CPU_HOURS_TEXT  # noqa: F401
from .registry import COMMANDS, CommandError, arg, command, positive_int  # noqa: F401
from .simulate import _simulate_arguments  # noqa: F401 (docs/architecture.md, "Adding things")

#: The order of the subcommands in ``forcespace --help`` (others after them).
HELP_ORDER = ("info", "import-lfdem", "simulate", "flowcurve", "pipeline", "plot", "migrate")


def build_parser() -> argparse.ArgumentParser:
    from .. import __version__

    parser = argparse.ArgumentParser(
        prog="forcespace",
        description="Dense frictional suspensions: simulation and force-space analysis.",
    )
    parser.add_argument("--version", action="version", version=f"forcespace {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for cmd in sorted(COMMANDS.values(), key=lambda c: HELP_ORDER.index(c.name) if c.name in HELP_ORDER else 99):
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
    from .. import interrupts

    interrupts.install()  # a Ctrl-C or SIGTERM swallowed by a destructor is delivered again
    from ..interrupts import SigtermAsInterrupt

    term = SigtermAsInterrupt()
    args._term = term
    try:
        interrupts.end_quiet_start_up()  # from here a Ctrl-C is a KeyboardInterrupt, handled below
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
