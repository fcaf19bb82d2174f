"""The registry of the ``forcespace`` subcommands: :func:`command` registers a handler, :func:`arg`
describes one of its options, :class:`CommandError` is a failure reported as one line (exit code
1); and the option helpers the subcommands share (:func:`engine_arguments`,
:func:`engine_values`, :func:`engine_help`, :func:`choice` from the engine's parameter table,
:func:`positive_int`, :func:`resume_command`)."""

from __future__ import annotations

import argparse
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

from .. import params as _params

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


def engine_help(name: str, text: str) -> str:
    """Help text of an engine parameter with its range and default from the engine's table."""
    p = _params.PARAMETERS[name]
    if p.default is None or isinstance(p.default, bool):
        default = ""
    elif isinstance(p.default, float):
        default = f"; default {p.default:g}"
    else:
        default = f"; default {p.default}"
    return f"{text} ({p.range_text}{default})".replace("%", "%%")


def engine_arguments(names: Sequence[str]) -> list[_Arg]:
    """The options ``--name-with-dashes`` setting the engine parameters ``names`` (keywords of
    :data:`forcespace.params.ENGINE_KEYWORDS`): their type, choices, range, default and help
    (the parameter's description and units) from the engine's table; default None (the engine's
    own). An integer parameter whose range starts at 1 or above takes :func:`positive_int`."""
    out = []
    for name in names:
        p = _params.PARAMETERS[name]
        flag = "--" + name.replace("_", "-")
        text = p.doc if p.units in ("", "1", "steps", "iterations") else f"{p.doc}, {p.units}"
        if p.type == "str":
            out.append(arg(flag, **choice(name, text)))
        elif p.type == "int":
            kind = positive_int if p.min is not None and p.min >= 1 else int
            out.append(arg(flag, type=kind, default=None, help=engine_help(name, text)))
        elif p.type in ("float", "float or None"):
            out.append(arg(flag, type=float, default=None, help=engine_help(name, text)))
        else:
            raise ValueError(f"{name}: no command-line option for a parameter of type {p.type}")
    return out


def engine_values(args: argparse.Namespace, names: Sequence[str]) -> dict:
    """The values of the options of :func:`engine_arguments` (``names``) in ``args``, keyword →
    value (None: not given, the engine's default)."""
    return {name: getattr(args, name) for name in names}


def choice(name: str, text: str):
    """An option choosing among the engine's words for parameter ``name`` (default: the engine's)."""
    p = _params.PARAMETERS[name]
    return dict(choices=list(p.choices), default=None, help=f"{text} (default {p.default})")


def resume_command(args) -> str:
    """The command line that resumes this one (as typed, without ``--fresh``)."""
    import shlex

    argv = [a for a in (getattr(args, "_argv", None) or [args.command]) if a != "--fresh"]
    return shlex.join(["forcespace", *argv])
