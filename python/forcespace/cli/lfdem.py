"""``forcespace import-lfdem``: an LF_DEM 2D run converted into a results file (:mod:`forcespace.lfdem`)."""

from __future__ import annotations

from .registry import CommandError, arg, command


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
        arg(
            "--fresh",
            action="store_true",
            help="replace the point's simulation data if --out holds some (a run or an import), and the "
            "stages derived from it; without it such a point is refused",
        ),
    ],
)
def _import_lfdem(args) -> int:
    import math

    from ..lfdem_import import import_lfdem

    if args.stress is not None and not (math.isfinite(args.stress) and args.stress > 0):
        raise CommandError(f"--stress = {args.stress:g} must be a finite number > 0 (the imposed stress, sigma0)")
    if args.phi is not None and not 0 < args.phi < 1:
        raise CommandError(f"--phi = {args.phi:g} must be an area fraction in (0, 1)")

    summary = import_lfdem(args.prefix, args.out, phi=args.phi, stress=args.stress, progress=True, fresh=args.fresh)
    print(summary)
    return 0
