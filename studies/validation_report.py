"""The numbers behind docs/validation.md (issue 21 item 4): per figure of the supplement, what the
main job's results file holds, printed as markdown; with ``--figures DIR`` the job's figures
are copied to DIR (docs/validation/) for the page.

    forcespace pipeline --preset quick --out runs/val      # the main job on the shipped study
    python studies/validation_report.py runs/val/results.h5 [--figures docs/validation]

Supplement values compared: Fig. 7 at (0.76, 10σ0) H = 45.35, ξ = 0.0595, I = 2.197
(spec/reference-values.md, N = 2000); μ_c = 0.285 (Fig. 1, the lowest μ observed).
"""

from __future__ import annotations

import argparse
import json
import shutil
import sys
from pathlib import Path

import _smoke

import numpy as np

SUPPLEMENT_FIG7 = {"H": 45.352, "xi": 0.059500, "I": 2.1969}
FIGURES = ["fig01", "fig02", "fig03", "fig04", "fig05", "fig06", "fig07", "fig11", "fig12", "flow_curves"]


def _attrs(g) -> dict:
    from forcespace import io

    return io.read_attrs(g)


def report(path: Path) -> str:
    import h5py

    from forcespace import store

    out = []
    with h5py.File(path, "r") as f:
        r = store.read_rheology(f)
        flow = r["flow"]
        out.append("## Flow table (the study's estimator)\n")
        out.append("| φ | σ/σ0 | η_r | μ | Z | jammed |\n|---|---|---|---|---|---|")
        for i in np.argsort(flow["phi"] * 1e4 + flow["sigma"]):
            out.append(
                f"| {flow['phi'][i]:.2f} | {flow['sigma'][i]:g} | {flow['eta'][i]:.4g} ± {flow['eta_err'][i]:.2g} | "
                f"{flow['mu'][i]:.3f} ± {flow['mu_err'][i]:.3f} | {flow.get('contact_number', np.full(1, np.nan))[i]:.3g} | "
                f"{int(flow['jammed'][i])} |"
            )
        out.append("\n## Fits and diagrams (status of /rheology)\n")
        for k, v in r["status"].items():
            if k != "skipped_points":
                out.append(f"- **{k}**: {v}")
        for name, d in r["diagrams"].items():
            out.append(
                f"- diagram **{name}**: φ_DST = {d.phi_dst:.4g}, φ_J^μ = {d.phi_j_mu:.4g}, φ_J^0 = {d.phi_j_0:.4g}"
            )
            for p, on, end, ms in zip(d.phi, d.sigma_dst_onset, d.sigma_dst_end, d.max_slope):
                out.append(f"  - φ = {p:.3f}: DST onset σ = {on:.3g}, end {end:.3g}, max d ln η/d ln σ = {ms:.3g}")
        out.append("\n## Per point: tiling, g2 fit (Eq. 18), lobe angles\n")
        out.append(
            "| φ | σ/σ0 | μ_sim | μ_tiling | ρ_v | H | ξ | I | θ1 (°) | θ2 (°) |\n|---|---|---|---|---|---|---|---|---|---|"
        )
        for name in sorted(f["points"]):
            p = f["points"][name]
            sim = store.read_summary(p) if "simulation" in p else {}
            t = _attrs(p["tiling"]) if "tiling" in p else {}
            fit = _attrs(p["fit"]) if "fit" in p else {}
            g2 = _attrs(p["g2"]) if "g2" in p else {}

            def pm(d, k, fmt=".3g"):
                if k not in d or d[k] is None or not np.isfinite(float(d[k])):
                    return "—"
                e = d.get(k + "_err")
                return f"{float(d[k]):{fmt}}" + (
                    f" ± {float(e):.2g}" if e is not None and np.isfinite(float(e)) else ""
                )

            phi, sig = name.split("_")
            out.append(
                f"| {phi.split('=')[1]} | {sig.split('=')[1]} | {pm(sim, 'mu')} | {pm(t, 'mu')} | {pm(t, 'rho_v')} | "
                f"{pm(fit, 'H')} | {pm(fit, 'xi')} | {pm(fit, 'I')} | {pm(g2, 'theta1')} | {pm(g2, 'theta2')} |"
            )
        out.append(f"\nSupplement, Fig. 7 at (0.76, 10σ0), N = 2000: {json.dumps(SUPPLEMENT_FIG7)}")
    return "\n".join(out)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("results", type=Path)
    ap.add_argument("--figures", type=Path, default=None)
    argv = sys.argv[1:] if argv is None else argv
    if _smoke.requested(argv):  # a one-point pipeline results file
        argv = [str(_smoke.pipeline_results()), "--figures", str(_smoke.workdir() / "figures")]
    a = ap.parse_args(argv)
    print(report(a.results))
    if a.figures:
        a.figures.mkdir(parents=True, exist_ok=True)
        src = a.results.parent / "figures"
        for png in sorted(src.glob("*.png")):
            if any(png.name.startswith(k) for k in FIGURES):
                shutil.copy(png, a.figures / png.name)
                print(f"copied {png.name}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
