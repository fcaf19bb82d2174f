"""``forcespace migrate``: a results file of an older schema version upgraded in place (:mod:`forcespace.store.migration`)."""

from __future__ import annotations

from .registry import arg, command


@command(
    "migrate",
    help="upgrade a results file of an older schema version in place (atomically)",
    arguments=[arg("file", help="results file (.h5)")],
)
def _migrate(args) -> int:
    from ..store import migrate

    old, new = migrate(args.file)
    print(f"{args.file}: schema version {old}" + (" (current, unchanged)" if old == new else f" → {new}"))
    return 0
