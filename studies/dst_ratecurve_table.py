"""Rate-controlled flow curves (issue 21, item 2) as a table: the rows of one or more
``studies/dst_bistability.py`` output directories (one rate per file), sorted by rate, with the
local slope s = d ln σ_xy / d ln γ̇ between neighbouring rates and its error (from the block errors
of σ_xy; rates are imposed, exact). An S-shaped curve has a branch with s < 0; DST in the
stress-controlled sense is s → ∞ (d ln η/d ln σ = 1 − 1/s ≥ 1 exactly when s < 0 or s = ∞).

    python studies/dst_ratecurve_table.py data/dst-ratecurve-076-kn308 data/dst-ratecurve-kn158 ...

Per directory: one markdown table (γ̇, σ_xy/σ0, μ, Z, s to the next rate) and one verdict line:
the largest slope with its error, and every negative slope with its significance.
"""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path

import _smoke


def curve(d: Path) -> list[dict]:
    """The rows of one directory, by rate."""
    return sorted((json.loads(p.read_text()) for p in d.glob("*.json")), key=lambda r: r["shear_rate"])


def slopes(rows: list[dict]) -> list[tuple[float, float]]:
    """``(s, s_err)`` between rows k and k+1: s = Δ ln σ / Δ ln γ̇, σ's relative errors added in
    quadrature."""
    out = []
    for a, b in zip(rows, rows[1:]):
        dl = math.log(b["shear_rate"] / a["shear_rate"])
        s = math.log(b["shear_stress"] / a["shear_stress"]) / dl
        e = math.hypot(a["shear_stress_err"] / a["shear_stress"], b["shear_stress_err"] / b["shear_stress"]) / dl
        out.append((s, e))
    return out


def table(d: Path) -> str:
    rows = curve(d)
    if not rows:
        return f"{d}: no rows\n"
    r0 = rows[0]
    sl = slopes(rows)
    out = [
        f"**{d.name}**: φ = {r0['phi']:.2f}, from the (φ, {r0['from_sigma']:g}σ0) state, k_n = {r0['kn']:g} fixed, "
        f"{r0['strain']:g} strain per rate (first {r0['transient']:g} discarded)",
        "",
        "| γ̇ | σ_xy/σ0 | μ | Z | s = d ln σ/d ln γ̇ (to the next rate) |",
        "|---|---|---|---|---|",
    ]
    for k, r in enumerate(rows):
        s = f"{sl[k][0]:.1f} ± {sl[k][1]:.1f}" if k < len(sl) else ""
        out.append(
            f"| {r['shear_rate']:g} | {r['shear_stress']:.3g} ± {r['shear_stress_err']:.2g} | {r['mu']:.3f} | "
            f"{r['z']:.2f} ± {r['z_err']:.2f} | {s} |"
        )
    k = max(range(len(sl)), key=lambda i: sl[i][0]) if sl else None
    neg = [(rows[i]["shear_rate"], rows[i + 1]["shear_rate"], *sl[i]) for i in range(len(sl)) if sl[i][0] < 0]
    line = (
        f"largest slope {sl[k][0]:.1f} ± {sl[k][1]:.1f} (γ̇ {rows[k]['shear_rate']:g}–{rows[k + 1]['shear_rate']:g})"
        if k is not None
        else "one rate: no slope"
    )
    if neg:
        line += "; negative: " + ", ".join(f"{a:g}–{b:g}: {s:.1f} ± {e:.1f} ({-s / e:.1f}σ)" for a, b, s, e in neg)
    else:
        line += "; no negative slope (monotonic)"
    out += ["", line, ""]
    return "\n".join(out)


def main(argv=None):
    argv = sys.argv[1:] if argv is None else argv
    if _smoke.requested(argv):  # one stored rate curve of data/
        argv = [str(Path(__file__).resolve().parent.parent / "data" / "dst-ratecurve-kn158")]
    dirs = [Path(a) for a in argv]
    if not dirs:
        print(__doc__)
        return 2
    for d in dirs:
        print(table(d))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
