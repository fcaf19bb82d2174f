"""Ctrl-C and SIGTERM as ``KeyboardInterrupt``, delivered for sure.

Python runs a signal handler between any two bytecodes of the main thread — also inside a
destructor, a weakref callback or a garbage-collector callback. An exception raised there is
"ignored": printed as ``Exception ignored in: ...`` and swallowed (``sys.unraisablehook``). So a
Ctrl-C can be lost, and a handler that raises only on the first signal (to let the clean-up of a
run finish undisturbed) would leave the process running for good, ignoring every later signal
(seen with SIGTERM during h5py's weakref clean-up). :func:`install` sets an unraisable hook that
delivers such a swallowed interrupt again, 10 ms later from a timer thread (``signal.raise_signal``):
the handler runs once more in the main thread, and :func:`redelivered` tells it that this one must
raise although it has already raised once.

Handlers that raise call :func:`raising` first. Standard library only (a foundation module).

The ``forcespace`` command's start-up (≈ 2 s of imports: numpy, h5py, the engine) runs before
any of its code could catch a ``KeyboardInterrupt``: :mod:`forcespace._startup` makes a Ctrl-C
or SIGTERM there one line and exit 130 / 143; :func:`end_quiet_start_up`, called by
:func:`forcespace.cli.main` where its own handling begins, puts Ctrl-C back to
``KeyboardInterrupt``.
"""

from __future__ import annotations

import signal
import sys
import threading

__all__ = ["install", "raising", "redelivered", "end_quiet_start_up"]

_state = {"signal": None, "redeliver": set(), "previous": None}
#: Delay of a delivery again (seconds).
_REDELIVER_S = 0.01


def raising(signum: int) -> None:
    """Call in a signal handler just before it raises ``KeyboardInterrupt`` for ``signum``."""
    _state["signal"] = signum


def redelivered(signum: int) -> bool:
    """Whether this call of the handler of ``signum`` delivers again an interrupt that was
    swallowed (it must raise even if it raised before); consumes the mark."""
    if signum in _state["redeliver"]:
        _state["redeliver"].discard(signum)
        return True
    return False


def _hook(unraisable) -> None:
    if unraisable.exc_type is not None and issubclass(unraisable.exc_type, KeyboardInterrupt):
        signum = _state["signal"] if _state["signal"] is not None else signal.SIGINT
        _state["redeliver"].add(signum)
        # raised from another thread a moment later: handled in the main thread at a bytecode
        # outside this hook and the callback (raised here, it would be handled inside the hook,
        # where it is swallowed for good)
        t = threading.Timer(_REDELIVER_S, signal.raise_signal, (signum,))
        t.daemon = True
        t.start()
        return
    previous = _state["previous"] or sys.__unraisablehook__
    previous(unraisable)


def install() -> None:
    """Set the unraisable hook (once per process; keeps the one installed before for every other
    exception)."""
    if sys.unraisablehook is not _hook:
        _state["previous"] = sys.unraisablehook
        sys.unraisablehook = _hook


def end_quiet_start_up() -> None:
    """Ctrl-C raises ``KeyboardInterrupt`` again (:mod:`forcespace._startup`); SIGTERM keeps the
    start-up's one-line handler until the command installs its own (:class:`SigtermAsInterrupt`,
    which restores it when it ends)."""
    from . import _startup

    _startup.end()


class SigtermAsInterrupt:
    """Context manager: a SIGTERM during the block stops it like Ctrl-C (a ``KeyboardInterrupt``:
    the run stops cleanly and writes what it computed); later ones are ignored while it does.
    ``received`` says whether one came (the CLI then exits 143 instead of 130). Installed only
    in the main thread; the previous handler is restored on exit."""

    def __init__(self):
        self.received = False
        self.old = None

    def __enter__(self):
        if threading.current_thread() is threading.main_thread():
            self.old = signal.signal(signal.SIGTERM, self._handler)
        return self

    def _handler(self, signum, frame):
        if self.received and not redelivered(signum):
            return
        self.received = True
        raising(signum)
        raise KeyboardInterrupt

    def __exit__(self, *exc):
        if self.old is not None:
            signal.signal(signal.SIGTERM, self.old)
        return False
