"""The rigid limit where friction sets in (issue 30, item 0): at each (φ, σ) the steady state from
a **fresh packing** at the stiffness rule's k_n (``kn=None``: adapted, frozen at the transient),
at 10× and 100× the k_n the rule froze (fixed), and at LF_DEM's usual k_n = 1e4 (fixed); k_t =
k_n/2 throughout. Each row reports η_r = σ/⟨γ̇⟩ with its block error, μ, P, Z (contacts per
particle) with errors, the frictional fraction (the time series' mean; contacts whose friction
is active) and the contact-state fractions (sticking, sliding; from snapshots every 0.5
strain over the window), the largest overlap over the window, steps, steps per strain and wall
time. Every finished row is written at once to ``DIR/<phi>_<sigma>_seed<seed>_<setting>.json``
(resumable: finished rows are skipped; the 10×/100× rows wait for their rule row).

    nice python studies/rigid_limit.py --out data/rigid-limit --points 0.76:1 0.78:1 \\
        --settings rule x10 x100 kn1e4 --seeds 11 --strain 12 --transient 3
    python studies/rigid_limit.py --out data/rigid-limit --table      # markdown table
    python studies/rigid_limit.py --smoke      # two settings at N = 32, strain 0.6; tables (CI)

The settings run their own trajectories from the same packing, so they agree only statistically:
a difference within two combined errors is not a stiffness effect.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path

import _smoke
import numpy as np
from forcespace.params import FIRST_STIFFNESS_RULE
from _rows import fmt as _f
from _rows import mean_err, measured, read_rows, run_rows, state_fractions

SETTINGS = ("rule", "default", "x10", "x100", "kn1e3", "kn1e4")

#: ``rule``: the first stiffness rule (:data:`forcespace.params.FIRST_STIFFNESS_RULE`, the
#: engine's default until 2026-12-25): k_n softened until the largest overlap is in [1.5%, 3%].
#: Its rows, and the multiples ``xF`` of its frozen k_n, run explicit Euler unless
#: ``:INTEGRATOR`` says otherwise, so they keep their meaning whatever the engine's default is;
#: ``default`` runs the engine's defaults as they are.
RULE_V1 = {k: v for k, v in FIRST_STIFFNESS_RULE.items() if k != "integrator"}


def _known(base: str) -> bool:
    """A stiffness of :data:`SETTINGS`, or any multiple ``xF`` (F > 0) of the rule's frozen k_n."""
    if base in SETTINGS:
        return True
    try:
        return base.startswith("x") and float(base[1:]) > 0
    except ValueError:
        return False


def _setting(text):
    """``BASE[@DISP_MAX][:INTEGRATOR]``: a stiffness of :data:`SETTINGS`, optionally with its own
    ``disp_max`` (the engine's default 1e-3 otherwise) and integrator (explicit Euler otherwise)."""
    base, _, integ = text.partition(":")
    base, _, dm = base.partition("@")
    if not _known(base) or integ not in ("", "euler", "pc", "implicit"):
        raise argparse.ArgumentTypeError(f"expected one of {SETTINGS} or xFACTOR[@DISP_MAX][:euler|pc|implicit], got {text!r}")
    if dm:
        float(dm)
    return text


def _split(setting):
    """(stiffness, disp_max or None, integrator or None) of a setting's text."""
    base, _, integ = setting.partition(":")
    base, _, dm = base.partition("@")
    return base, (float(dm) if dm else None), (integ or None)


def _point(text):
    phi, _, sig = text.partition(":")
    return float(phi), float(sig)


def _name(phi, sig, seed, setting):
    return f"{phi:.2f}_{sig:g}_seed{seed}_{setting.replace(':', '_')}.json"


def _kn(out: Path, phi, sig, seed, setting):
    """The fixed k_n of ``setting`` (None for the rule); a multiple of the rule's frozen k_n reads
    the rule row of the same packing (which must exist)."""
    setting = _split(setting)[0]
    if setting in ("rule", "default"):
        return None
    if setting.startswith("kn"):
        return float(setting[2:])
    rule = json.loads((out / _name(phi, sig, seed, "rule")).read_text())
    return float(rule["kn"]) * float(setting[1:])


def run(out: Path, phi, sig, seed, setting, strain, transient, n) -> dict:
    """One row: ``forcespace.simulate`` from the seeded packing at ``setting``'s stiffness."""
    import forcespace as fs

    kn = _kn(out, phi, sig, seed, setting)
    base, disp_max, integrator = _split(setting)
    rule = RULE_V1 if base == "rule" else {}
    if base != "default":
        integrator = integrator or FIRST_STIFFNESS_RULE["integrator"]
    snaps = [transient + 0.5 * k for k in range(0, int((strain - transient) / 0.5) + 1)]
    t = time.perf_counter()
    r = fs.simulate(
        phi=phi,
        stress=sig,
        n=n,
        strain=strain,
        transient=transient,
        seed=seed,
        kn=kn,
        disp_max=disp_max,
        integrator=integrator,
        **rule,
        snapshot_strains=[s for s in snaps if s <= strain],
        progress=False,
    )
    wall = time.perf_counter() - t
    s = r.summary
    fr = state_fractions(r.snapshots, (2, 3), empty=0.0)  # a snapshot without contacts: 0
    stick, stick_e = mean_err(fr[2])
    slide, slide_e = mean_err(fr[3])
    return dict(
        phi=phi,
        sigma=sig,
        n=n,
        seed=seed,
        setting=setting,
        disp_max=disp_max if disp_max is not None else 1e-3,
        integrator=r.params.get("integrator", integrator or "euler"),
        kn=float(s.get("kn_steady", kn if kn is not None else float("nan"))),
        min_overlap=r.params.get("min_overlap"),
        max_overlap=r.params.get("max_overlap"),
        strain=strain,
        transient=transient,
        **measured(s, wall, 0.0, strain),
        frictional_fraction=s.get("frictional_fraction"),
        frictional_fraction_err=s.get("frictional_fraction_err"),
        sticking_fraction=stick,
        sticking_fraction_err=stick_e,
        sliding_fraction=slide,
        sliding_fraction_err=slide_e,
        max_overlap_steady=s.get("max_overlap_steady", float(np.max(r.timeseries["max_overlap"]))),
        contact_resolution=s.get("contact_resolution"),
        contact_step_ratio=s.get("contact_step_ratio"),
        outcome=r.outcome,
    )


def _resolution(r):
    """Overlap / disp_max of an explicit row (rows written before the summary carried it)."""
    if r.get("integrator", "euler") == "implicit":
        return None
    return r.get("contact_resolution") or r["max_overlap_steady"] / r.get("disp_max", 1e-3)


def _references(packing: list[dict]) -> list[dict]:
    """The rows of one packing that estimate its rigid limit, best first: the fine explicit
    step (disp_max < 1e-3: overlaps many steps deep and the step below the contact relaxation
    time at 10x the rule's k_n), else the implicit rows whose overlaps are at least a step deep
    (below that a step's tangential displacement, k_t·disp_max, exceeds the Coulomb limit μ_f·F_n
    and the frictional contacts are not resolved either), else every implicit row."""
    fine = [q for q in packing if q.get("integrator", "euler") != "implicit" and q.get("disp_max", 1e-3) < 1e-3]
    if fine:
        return fine
    implicit = [q for q in packing if q.get("integrator") == "implicit"]
    deep = [q for q in implicit if q["max_overlap_steady"] >= q.get("disp_max", 1e-3)]
    return deep or implicit


def table(rows: list[dict]) -> str:
    """Markdown: one line per (point, seed, setting), the setting's Δη_r against the rigid-limit
    estimate of the same packing — the stiffest of :func:`_references` — with the combined error; the explicit rows' step
    ratio (median dt / τ_c) and overlap / disp_max (``contact_resolution``; > 1 and < 10
    together: the contacts are not resolved)."""
    out = [
        "| φ | σ/σ0 | seed | setting | k_n | strain | η_r | Δη_r vs rigid limit | μ | P | Z | sticking | sliding | max overlap | overlap/disp_max | dt/τ_c | steps/strain | wall (min) |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    rows = sorted(rows, key=lambda r: (r["phi"], r["sigma"], r["seed"], r["kn"], -r.get("disp_max", 1e-3)))
    for r in rows:
        packing = [
            q
            for q in rows
            if (q["phi"], q["sigma"], q["seed"]) == (r["phi"], r["sigma"], r["seed"]) and q["outcome"] == "finished"
        ]
        same = _references(packing) or [r]
        ref = max(same, key=lambda q: q["kn"])
        if ref is r or r["outcome"] != "finished" or ref["outcome"] != "finished":
            d = "—"
        else:
            dv = r["viscosity"] / ref["viscosity"] - 1
            de = abs(r["viscosity"] / ref["viscosity"]) * math.hypot(
                r["viscosity_err"] / r["viscosity"], ref["viscosity_err"] / ref["viscosity"]
            )
            d = f"{100 * dv:+.1f}% ± {100 * de:.1f}%"
        out.append(
            f"| {r['phi']:.2f} | {r['sigma']:g} | {r['seed']} | {r['setting']} | {r['kn']:.3g} | {r['strain']:g} "
            f"| {_f(r['viscosity'], r['viscosity_err'])} | {d} | {_f(r['mu'], r['mu_err'])} "
            f"| {_f(r['pressure'], r['pressure_err'])} | {_f(r['z'], r['z_err'])} "
            f"| {_f(r['sticking_fraction'])} | {_f(r['sliding_fraction'])} "
            f"| {100 * r['max_overlap_steady']:.2f}% | {_f(_resolution(r), d=2)} "
            f"| {_f(r.get('contact_step_ratio'), d=2)} | {r['steps_per_strain']:.3g} | {r['wall_s'] / 60:.1f} |"
        )
    return "\n".join(out)


def smoke() -> int:
    """Two settings of one point at N = 32 for a short strain, then the table of them and of the
    stored data/rigid-limit, in a temporary directory."""
    out = str(_smoke.workdir() / "rigid")
    main(["--out", out, "--points", "0.76:1", "--settings", "rule", "x10", "--n", "32"]
         + ["--strain", "0.6", "--transient", "0.1"])
    main(["--out", out, "--table"])
    return main(["--out", str(Path(__file__).resolve().parent.parent / "data" / "rigid-limit"), "--table"])


def main(argv=None):
    argv = sys.argv[1:] if argv is None else argv
    if _smoke.requested(argv):
        return smoke()
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", type=Path, required=True, help="directory of the JSON rows")
    ap.add_argument("--points", type=_point, nargs="*", default=[], help="PHI:SIGMA (σ in σ0)")
    ap.add_argument(
        "--settings",
        nargs="*",
        type=_setting,
        default=["rule", "x10", "x100"],
        help="STIFFNESS[@DISP_MAX][:INTEGRATOR]",
    )
    ap.add_argument("--seeds", type=int, nargs="*", default=[11])
    ap.add_argument("--n", type=int, default=500, help="particles (default 500)")
    ap.add_argument("--strain", type=float, default=12.0, help="total strain (default 12)")
    ap.add_argument("--transient", type=float, default=3.0, help="strain before the window (default 3)")
    ap.add_argument("--table", action="store_true", help="print the markdown table and exit")
    a = ap.parse_args(argv)
    if a.table:
        print(table(read_rows(a.out)))
        return
    a.out.mkdir(parents=True, exist_ok=True)
    jobs = []
    for seed in a.seeds:
        for phi, sig in a.points:
            for setting in a.settings:
                jobs.append(
                    (
                        a.out / _name(phi, sig, seed, setting),
                        lambda phi=phi, sig=sig, seed=seed, setting=setting: run(
                            a.out, phi, sig, seed, setting, a.strain, a.transient, a.n
                        ),
                    )
                )
    run_rows(jobs)


if __name__ == "__main__":
    main()
