"""Eq. 1, η = Kμ(μ − μ_c)⁻², four ways on a study file (issue 30, item 4): on the frictional
branch (Z ≥ 1) and on the supplement's subset (φ ≥ 0.77, "the larger φ"), with μ_c free and with
μ_c = the lowest μ of that branch, each with the errors on μ and η together (orthogonal distance
regression, :func:`forcespace.rheology.fit_viscosity_from_mu` with ``mu_err``); then the pipeline's two
default fits (μ_c = the lowest μ observed, μ_c free). η in η0, μ dimensionless.

    python studies/eq1_variants.py                 # the shipped N = 500 study
    python studies/eq1_variants.py n2000           # the shipped N = 2000 study (or a file's path)
"""

from __future__ import annotations

import sys

import _smoke
import numpy as np

import forcespace as fs
from forcespace.rheology.study import analyse_study, eq1_variants, flow_row


def main(argv=None):
    argv = sys.argv[1:] if argv is None else argv
    if _smoke.requested(argv):  # the shipped N = 500 study (reading and fitting only)
        argv = []
    ref = fs.reference_study(argv[0] if argv else None)
    rows = []
    for r in ref.table():
        ts = ref.timeseries(r["phi"], r["sigma"])
        row = flow_row(
            r["phi"], r["sigma"], ts, transient=float(r.get("transient", 3.0)), jammed=r["outcome"] == "jammed"
        )
        if isinstance(row, dict):
            rows.append(row)
    flow = {k: np.array([x[k] for x in rows], dtype=float) for k in rows[0]}
    print("| branch | μ_c | μ_c fitted | K | χ²_red |\n|---|---|---|---|---|")
    for (subset, how), f in eq1_variants(flow).items():
        if isinstance(f, str):
            print(f"| {subset} | {how} | {f} | | |")
            continue
        mu_c = f"{f.mu_c:.4f} ± {f.mu_c_err:.3f}" if how == "free" else f"{f.mu_c:.4f}"
        print(f"| {f.branch} | {how} | {mu_c} | {f.K:.3g} ± {f.K_err:.2g} | {f.chi2_red:.3g} |")
    status = analyse_study(flow, {}, None).status
    for key in ("eq1", "eq1_free"):
        print(f"{key}: {status.get(key)}")


if __name__ == "__main__":
    main()
