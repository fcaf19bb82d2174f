"""``forcespace info``: a results file summarised (``--all``: everything), ``--demo`` to write a small one first."""

from __future__ import annotations

import os

from ..demo import write_demo
from .registry import CommandError, arg, command, positive_int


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
    from .. import io
    from ..store import describe, summarize

    if args.demo:
        if os.path.exists(args.file):
            raise CommandError(f"{args.file} exists: --demo writes a new file; remove it or choose another name")
        write_demo(args.file)
    with io.open_results(args.file) as f:
        if args.all:
            for line in describe(f, max_items=args.max_items):
                print(line)
        else:  # each line as it is made (a study file of many points takes seconds)
            summarize(f, emit=lambda line: print(line, flush=True))
    return 0
