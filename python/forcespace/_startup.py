"""A quiet start-up for the ``forcespace`` command (issue 32, item 10).

The command's first ≈ 2 s are imports (numpy, h5py, the engine), before any of its code can
catch a ``KeyboardInterrupt``: a Ctrl-C there printed the import chain's traceback (19–65
lines) and a SIGTERM killed the process without a word. :func:`begin`, the first thing the
package's ``__init__`` runs, makes either one line (``forcespace: interrupted`` /
``forcespace: terminated (SIGTERM)``) and exit code 130 / 143 — nothing has been written yet —
when the process is that command (its console script, or ``python -m forcespace.cli``) and
only then: a library import, a notebook, a test run or a worker the command spawns keep their
own handlers. :func:`end` (from :func:`forcespace.interrupts.end_quiet_start_up`, where
:func:`forcespace.cli.main` starts its own handling) puts Ctrl-C back to ``KeyboardInterrupt``.

Imports only the interpreter's built-in ``_signal``, ``os`` and ``sys`` (``signal`` itself takes
≈ 16 ms to import: enum, functools, collections), so that the window before it is the
interpreter's own start-up (≈ 50 ms).
"""

import _signal
import os
import sys

_LINES = {
    _signal.SIGINT: (b"forcespace: interrupted\n", 130),
    _signal.SIGTERM: (b"forcespace: terminated (SIGTERM)\n", 143),
}
#: The handlers :func:`begin` replaced (signal number -> handler).
_replaced: dict = {}


def _handler(signum, frame):
    line, code = _LINES[signum]
    os.write(2, line)
    os._exit(code)  # nothing to keep: the command has not started


def is_the_command() -> bool:
    """Whether this process is the ``forcespace`` command in its main module: its console script
    (``sys.argv[0]`` named ``forcespace``) or ``python -m forcespace.cli`` (``sys.orig_argv``);
    not a worker it spawned (their main module is ``__mp_main__``)."""
    main = sys.modules.get("__main__")
    if getattr(main, "__name__", None) != "__main__":
        return False
    name = os.path.basename(sys.argv[0]) if sys.argv and sys.argv[0] else ""
    if name in ("forcespace", "forcespace.exe"):
        return True
    argv = list(getattr(sys, "orig_argv", ()))
    return any(a == "-m" and b in ("forcespace.cli", "forcespace.cli.__main__") for a, b in zip(argv, argv[1:]))


def begin() -> None:
    """In the ``forcespace`` command (:func:`is_the_command`), until :func:`end`: a Ctrl-C or
    SIGTERM prints one line and exits 130 or 143. Handlers set by someone else are left alone."""
    if not is_the_command():
        return
    for signum in _LINES:
        try:
            if _signal.getsignal(signum) in (_signal.default_int_handler, _signal.SIG_DFL):
                _replaced[signum] = _signal.signal(signum, _handler)
        except (ValueError, OSError):  # not the main thread
            return


def end() -> None:
    """Ctrl-C back to its handler before :func:`begin` (``KeyboardInterrupt``); SIGTERM keeps the
    one-line handler until the command sets its own."""
    previous = _replaced.pop(_signal.SIGINT, None)
    if previous is not None and _signal.getsignal(_signal.SIGINT) is _handler:
        _signal.signal(_signal.SIGINT, previous)
