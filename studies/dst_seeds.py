"""DST per φ on both seeds (issue 21, items 1–2): the local slope d ln η_r/d ln σ between
neighbouring stresses of the study's first seed (``data/reference-n500/points``) and of its
second (``data/reference-n500/points-seed2``, the points within a factor 3 of the DST onsets),
each with its error from the points' block errors, and DST (slope ≥ 1) stated per φ and seed,
and for the mean of the two seeds where both ran.

    python studies/dst_seeds.py [--first data/reference-n500/points] \\
        [--second data/reference-n500/points-seed2]

Error of a slope between (σ1, η1 ± e1) and (σ2, η2 ± e2): √((e1/η1)² + (e2/η2)²)/ln(σ2/σ1). The
slope is of the stress-controlled flow curve: ≥ 1 means γ̇ falls as σ rises (the S-shape's
unstable branch crossed under stress control), the criterion of docs/rheology.md.
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import _smoke


def _points(directory: Path) -> dict:
    from forcespace import io, store

    out = {}
    for f in sorted(Path(directory).glob("phi=*_sigma=*.h5")):
        with io.open_results(f, "r") as h:
            for name in h["points"]:
                g = h["points"][name]
                phi, sig = float(g.attrs["phi"]), float(g.attrs["stress"])
                s = store.read_summary(g)
                out[(round(phi, 4), sig)] = s
    return out


def slopes(points: dict, phi: float) -> list[tuple]:
    """``(σ1, σ2, slope, error)`` between neighbouring flowing stresses at ``phi``."""
    rows = sorted(
        (s, p["viscosity"], p["viscosity_err"])
        for (f, s), p in points.items()
        if f == round(phi, 4) and p.get("outcome") == "finished" and math.isfinite(p.get("viscosity", math.nan))
    )
    out = []
    for (s1, e1, d1), (s2, e2, d2) in zip(rows, rows[1:]):
        ln = math.log(s2 / s1)
        out.append((s1, s2, math.log(e2 / e1) / ln, math.hypot(d1 / e1, d2 / e2) / ln))
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--first", type=Path, default=Path("data/reference-n500/points"))
    ap.add_argument("--second", type=Path, default=Path("data/reference-n500/points-seed2"))
    argv = sys.argv[1:] if argv is None else argv
    if _smoke.requested(argv):  # the stored seeds of data/ (reading only)
        data = Path(__file__).resolve().parent.parent / "data" / "reference-n500"
        argv = ["--first", str(data / "points"), "--second", str(data / "points-seed2")]
    a = ap.parse_args(argv)
    first, second = _points(a.first), _points(a.second)
    print("| φ | σ/σ0 | η_r seed 1 | η_r seed 2 | Z seed 1 | Z seed 2 |")
    print("|---|---|---|---|---|---|")
    for key in sorted(second):
        p1, p2 = first.get(key, {}), second[key]
        print(
            f"| {key[0]:.2f} | {key[1]:g} | {p1.get('viscosity', math.nan):.4g} ± {p1.get('viscosity_err', math.nan):.2g} | "
            f"{p2.get('viscosity', math.nan):.4g} ± {p2.get('viscosity_err', math.nan):.2g} | "
            f"{p1.get('contact_number', math.nan):.3g} | {p2.get('contact_number', math.nan):.3g} |"
        )
    print()
    both = dict(first)
    for k, p2 in second.items():  # the two seeds' mean where both ran (their errors combined)
        p1 = first.get(k)
        if p1 and p1.get("outcome") == p2.get("outcome") == "finished":
            both[k] = dict(
                p1,
                viscosity=0.5 * (p1["viscosity"] + p2["viscosity"]),
                viscosity_err=0.5 * math.hypot(p1["viscosity_err"], p2["viscosity_err"]),
            )
    for phi in sorted({k[0] for k in second}):
        for label, pts in (("seed 1", first), ("seed 2", second), ("mean of the seeds", both)):
            s = slopes(pts, phi)
            txt = ", ".join(f"{a:g}→{b:g}: {m:.2f} ± {e:.2f}" for a, b, m, e in s)
            dst = [f"{a:g}–{b:g}σ0" for a, b, m, e in s if m >= 1.0]
            print(f"φ = {phi:.2f} {label}: {txt}; slope ≥ 1 at {', '.join(dst) or 'none'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
