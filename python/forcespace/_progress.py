"""The one rule of the library's progress bars: ``progress=None`` (every library function's
default) shows a bar only when stderr is a terminal; ``True`` or ``False`` force it on or off.
The command line asks for its bars explicitly (``progress=True``; ``simulate --quiet`` turns
them off), so a script, a notebook's captured output or a log file gets none unless it asks."""

from __future__ import annotations

import sys

__all__ = ["show_progress"]


def show_progress(progress: bool | None) -> bool:
    """Whether to show a progress bar: ``progress`` itself when it is a bool (or anything
    truthy or falsy), and for ``None`` whether ``sys.stderr`` is a terminal (``isatty``; False
    when stderr is missing or has no ``isatty``)."""
    if progress is None:
        isatty = getattr(sys.stderr, "isatty", None)
        try:
            return bool(isatty()) if isatty is not None else False
        except (ValueError, OSError):  # a closed or detached stream
            return False
    return bool(progress)
