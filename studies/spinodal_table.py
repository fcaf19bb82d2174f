"""ρ_v·B per point of a pipeline results file (issue 22; forcespace.spinodal), as a markdown table:

    forcespace pipeline --preset quick --out quick-out      # the shipped study, ~1-2 min
    python studies/spinodal_table.py quick-out/results.h5

Columns: N_v, ρ_v [<|f|>^-2] (tilings' mean), B = ∫(e^{-V} − 1) d²h [<|f|>^2] over the potential's
range (attraction positive) with its bootstrap error, ρ_v·B and the one-line reason.
"""

from __future__ import annotations

import sys

import _smoke

from forcespace import io, store
from forcespace.averages import format_pm as _pm


def main(argv=None):
    argv = sys.argv[1:] if argv is None else argv
    if _smoke.requested(argv):  # a one-point pipeline results file
        argv = [str(_smoke.pipeline_results())]
    if len(argv) != 1:
        print(__doc__)
        return 2
    print("| point | N_v | ρ_v | B | ρ_v·B | reason |\n|---|---|---|---|---|---|")
    with io.open_results(argv[0]) as f:
        for phi, sig in sorted(io.list_points(f)):
            g = io.point_group(f, phi, sig)
            sp = store.read_spinodal(g["potential"]) if "potential" in g else None
            if sp is None:
                print(f"| φ = {phi:.2f}, σ = {sig:g}σ0 | — | — | — | — | no potential/spinodal record |")
                continue
            nv = store.read_tiling_summary(g["tiling"])["n_vertices"]
            print(
                f"| φ = {phi:.2f}, σ = {sig:g}σ0 | {nv:.0f} | {sp.rho_v:.2f} | {_pm(sp.B, sp.B_err)} | "
                f"{_pm(sp.rho_v_B, sp.rho_v_B_err)} | {sp.reason()} |"
            )
    return 0


if __name__ == "__main__":
    sys.exit(main())
