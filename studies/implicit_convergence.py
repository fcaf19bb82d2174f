"""Speed against error of the integrators on the hard points (issue 20): every setting continues
the same steady state — the shipped reference study's last snapshot (strain 12, N = 500) of the
point — for ``--strain`` strain units at the study's k_n (fixed), and reports η_r = σ/⟨γ̇⟩_time
with its block error (the study's estimator: the summary of :func:`forcespace.simulate`), μ, P,
Z, the fraction of contacts that slide (contact state 3, from snapshots every 0.25 strain),
steps per strain and wall time. Each finished setting is written at once to
``DIR/<phi>_<sigma>_<integrator>_<disp_max>.json`` (resumable: finished settings are skipped).

    python studies/implicit_convergence.py --out data/convergence --points 0.76:10 0.76:100 \\
        --settings euler:1e-4 euler:1e-3 implicit:1e-3 implicit:3e-3 implicit:1e-2 --strain 4
    python studies/implicit_convergence.py --out data/convergence --table     # markdown table
    python studies/implicit_convergence.py --out data/convergence --figure docs/implicit-convergence.png
    python studies/implicit_convergence.py --smoke      # two settings, tiny strain; table and figure (CI)

The settings follow their own trajectories from the common start, so they agree only
statistically: a difference within two combined errors is not a discretisation error. Wall
times compare only between settings run on equally loaded cores.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

import _smoke
import numpy as np
from _rows import fmt as _f
from _rows import mean_err, measured, read_rows, run_rows, state_fractions


def _point(text):
    phi, _, sig = text.partition(":")
    return float(phi), float(sig)


def _setting(text):
    integ, _, dm = text.partition(":")
    if integ not in ("euler", "pc", "implicit") or not dm:
        raise argparse.ArgumentTypeError(f"expected euler|pc|implicit:DISP_MAX, got {text!r}")
    return integ, float(dm)


def _name(phi, sig, integ, dm, kn_factor=1.0, start=None):
    tail = "" if kn_factor == 1.0 else f"_kn{kn_factor:g}x"
    if start is not None:
        tail += f"_from{start:g}"
    return f"{phi:.2f}_{sig:g}_{integ}_{dm:g}{tail}.json"


def _study(path):
    """The study the settings start from: the package's file (None), a study file, or a directory
    of packed points (``data/reference-n500/points``), assembled into a temporary file."""
    import tempfile

    import forcespace as fs

    if path is None:
        return fs.reference_study()
    path = Path(path)
    if path.is_dir():
        from forcespace.store.reference import assemble

        tmp = Path(tempfile.mkdtemp()) / "study.h5"
        assemble(sorted(path.glob("*.h5")), tmp, {"name": "convergence start states"}, max_snapshots=None)
        path = tmp
    return fs.reference_study(path)


def run(phi, sig, integ, dm, strain, transient, study=None, kn_factor=1.0, start=None) -> dict:
    """One setting from the last snapshot of (phi, sig) of ``study`` (see :func:`_study`) — or,
    with ``start``, the snapshot nearest that strain — at that point's last k_n (the stiffness
    the rule froze, fixed after the study's transient) times ``kn_factor`` (k_t = k_n/2), fixed;
    returns its row."""
    import forcespace as fs

    ref = _study(study)
    shots = ref.snapshots(phi, sig)
    snap = shots[-1] if start is None else min(shots, key=lambda s: abs(float(s.strain) - start))
    kn = float(ref.timeseries(phi, sig)["kn"][-1]) * kn_factor
    g0 = float(snap.strain)
    snaps = [g0 + 0.25 * k for k in range(1, int(strain / 0.25) + 1) if 0.25 * k <= strain]
    t = time.perf_counter()
    r = fs.continue_from(
        snap,
        strain,
        kn=kn,
        integrator=integ,
        disp_max=dm,
        transient=g0 + transient,
        snapshot_strains=snaps,
        progress=False,
    )
    wall = time.perf_counter() - t
    sliding, sliding_err = mean_err(state_fractions(r.snapshots, (3,))[3])  # snapshots with contacts
    return dict(
        phi=phi,
        sigma=sig,
        integrator=integ,
        disp_max=dm,
        kn=kn,
        kn_factor=kn_factor,
        start_strain=g0,
        strain=strain,
        transient=transient,
        **measured(r.summary, wall, g0, strain),
        sliding_fraction=sliding,
        sliding_fraction_err=sliding_err,
        max_overlap=float(np.max(r.timeseries["max_overlap"])),
        median_dt=float(np.median(r.timeseries["dt"])),
        outcome=r.outcome,
    )


def _start(row) -> float:
    """The strain of the row's start state (rows written before ``--start-strain`` started from
    the study's last snapshot, strain 12)."""
    return round(float(row.get("start_strain", 12.0)), 1)


def _ran(row) -> str:
    """The strain a row ran: its ``--strain``, or what it ran before it shear-jammed."""
    if row.get("outcome") == "jammed":
        end = row.get("final_strain")
        return f"{end - row['start_strain']:.2g} (jammed)" if end is not None else "? (jammed)"
    return f"{row['strain']:g}"


def _base(row) -> bool:
    """A row at the start state's own k_n (not a ``--kn-factor`` check)."""
    return row.get("kn_factor", 1.0) == 1.0


def table(rows: list[dict]) -> str:
    """Markdown: one line per (point, start, setting); Δη is against the point's finest explicit
    row from the same start at the start state's k_n (a ``--kn-factor`` row's Δ is then the
    stiffness's effect)."""
    out = [
        "| φ | σ/σ0 | start | k_n | integrator | disp_max | strain | η_r | Δη_r/η_ref | μ | Δμ | P | Z | sliding | steps/strain | median dt | wall (s) |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    rows = sorted(
        rows,
        key=lambda r: (
            r["phi"],
            r["sigma"],
            _start(r),
            not _base(r),
            r["integrator"] != "euler",
            r["integrator"],
            r["disp_max"],
        ),
    )
    for r in rows:
        same = [
            q
            for q in rows
            if q["phi"] == r["phi"]
            and q["sigma"] == r["sigma"]
            and q["integrator"] == "euler"
            and _base(q)
            and _start(q) == _start(r)
        ]
        ref = min(same, key=lambda q: q["disp_max"]) if same else None
        if ref is not None and "jammed" in (r.get("outcome"), ref.get("outcome")):
            # A window that ends in shear jamming has no steady η_r to compare.
            d1 = d2 = "— (jammed)"
        elif ref is not None and ref is not r:
            de = r["viscosity"] / ref["viscosity"] - 1
            dee = math.hypot(
                r["viscosity_err"] / ref["viscosity"], ref["viscosity_err"] * r["viscosity"] / ref["viscosity"] ** 2
            )
            dmu, dmue = r["mu"] - ref["mu"], math.hypot(r["mu_err"], ref["mu_err"])
            d1, d2 = f"{de:+.3f} ± {dee:.3f}", f"{dmu:+.3f} ± {dmue:.3f}"
        else:
            d1 = d2 = "(ref)" if ref is r else "—"
        out.append(
            f"| {r['phi']:.2f} | {r['sigma']:g} | {_start(r):g} | {r['kn']:.3g} | {r['integrator']} | {r['disp_max']:g} | {_ran(r)} | "
            f"{_f(r['viscosity'], r['viscosity_err'])} | {d1} | {_f(r['mu'], r['mu_err'])} | {d2} | "
            f"{_f(r['pressure'], r['pressure_err'])} | {_f(r['z'], r['z_err'])} | {_f(r['sliding_fraction'], r['sliding_fraction_err'])} | "
            f"{r['steps_per_strain']:.3g} | {r['median_dt']:.2g} | {r['wall_s']:.0f} |"
        )
    return "\n".join(out)


def _pool(rs: list[dict]) -> tuple:
    """(n, mean η_r, its error, mean μ, its error, starts) of one setting over the rows ``rs``
    (equal weights). The error is the larger of the block errors added in quadrature over n and,
    from three starts on, the standard error of the starts' scatter (sd/√n): next to DST the
    state wanders between more and less frictional configurations over several strain units,
    so one window's block error can understate how far its mean is from another window's."""
    n = len(rs)

    def err(key, ekey):
        block = math.sqrt(sum(r[ekey] ** 2 for r in rs)) / n
        if n < 3:
            return block
        return max(block, float(np.std([r[key] for r in rs], ddof=1)) / math.sqrt(n))

    return (
        n,
        sum(r["viscosity"] for r in rs) / n,
        err("viscosity", "viscosity_err"),
        sum(r["mu"] for r in rs) / n,
        err("mu", "mu_err"),
        sorted(_start(r) for r in rs),
    )


def _pooled_stats(rows: list[dict]) -> dict:
    """Per point run from several starts: ``{(phi, sigma): (stats, ref, against)}`` with
    ``stats[(integrator, disp_max)] = (n, η_r, err, μ, err, starts, steps per strain)`` pooled
    over the starts (see :func:`pooled`), ``ref`` the finest explicit setting's key (None if no
    explicit setting has two starts) and ``against[key]`` the reference pooled over the starts
    that both have (the Δ of ``key`` compares like with like)."""
    base = [r for r in rows if _base(r)]
    out = {}
    for phi, sig in sorted({(r["phi"], r["sigma"]) for r in base}):
        same = [r for r in base if (r["phi"], r["sigma"]) == (phi, sig)]
        if len({_start(r) for r in same}) < 2:
            continue
        groups = {}
        for r in same:
            groups.setdefault((r["integrator"], r["disp_max"]), []).append(r)
        stats = {key: _pool(rs) + (float(np.mean([r["steps_per_strain"] for r in rs])),) for key, rs in groups.items()}
        exp = [k for k in stats if k[0] == "euler" and stats[k][0] >= 2]
        ref = min(exp, key=lambda k: k[1]) if exp else None
        against = {}
        if ref is not None:
            # Compare like with like: every setting and the reference pooled over the starts
            # both have (a start one of them has not finished would otherwise bias the Δ).
            for key, rs in groups.items():
                common = set(stats[ref][5]) & {_start(r) for r in rs}
                rs = [r for r in rs if _start(r) in common]
                if rs and key != ref:
                    stats[key] = _pool(rs) + (float(np.mean([r["steps_per_strain"] for r in rs])),)
                    against[key] = _pool([r for r in groups[ref] if _start(r) in common])
        out[(phi, sig)] = (stats, ref, against)
    return out


def _delta(eta, eta_e, e0, e0e) -> tuple[float, float]:
    """η/η0 − 1 and its error."""
    return eta / e0 - 1, math.hypot(eta_e / e0, e0e * eta / e0**2)


def pooled(rows: list[dict]) -> str:
    """Markdown, for points run from several starts: per setting (at the start states' own k_n)
    the equal-weight mean over the starts of η_r and μ (error: :func:`_pool`'s, the larger of the
    block errors in quadrature and the starts' scatter — the starts are independent trajectories,
    and weighting by block errors would trust most the window that fluctuated least), and Δ
    against the finest explicit
    setting's mean over the same starts (the starts both have). Empty when no point has two
    starts."""
    out = []
    for (phi, sig), (stats, ref, against) in _pooled_stats(rows).items():
        if not out:
            out += [
                "| φ | σ/σ0 | integrator | disp_max | starts | η_r (mean of starts) | Δη_r/η_ref | μ | Δμ | steps/strain |",
                "|---|---|---|---|---|---|---|---|---|---|",
            ]
        for key in sorted(stats, key=lambda k: (k[0] != "euler", k[0], k[1])):
            n, eta, eta_e, mu, mu_e, starts, sps = stats[key]
            if ref is not None and key != ref and n >= 2:
                _, e0, e0e, m0, m0e, _ = against[key]
                de, dee = _delta(eta, eta_e, e0, e0e)
                d1, d2 = f"{de:+.3f} ± {dee:.3f}", f"{mu - m0:+.3f} ± {math.hypot(mu_e, m0e):.3f}"
            else:
                d1 = d2 = "(ref)" if key == ref else "—"
            out.append(
                f"| {phi:.2f} | {sig:g} | {key[0]} | {key[1]:g} | {', '.join(f'{x:g}' for x in starts)} | "
                f"{_f(eta, eta_e)} | {d1} | {_f(mu, mu_e)} | {d2} | {sps:.3g} |"
            )
    return "\n".join(out)


#: Evaluations (assembly + factorization + solves) per step of each integrator: the
#: predictor–corrector evaluates twice; the implicit springs' rare redone solves are not counted.
EVALS_PER_STEP = {"euler": 1, "implicit": 1, "pc": 2}


def figure(rows: list[dict], path: Path) -> None:
    """Cost (evaluations per strain) against Δη_r/η_ref with its error bar, one marker per
    scheme: pooled over the starts where a point has several (:func:`_pooled_stats`), else
    against the finest explicit row from the same start at the start's k_n. Jammed rows are
    left out."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.4, 4.4))
    rows = [r for r in rows if r.get("outcome") != "jammed"]
    points = sorted({(r["phi"], r["sigma"]) for r in rows})
    colors = dict(zip(points, ["C0", "C1", "C2", "C3", "C4", "C5"]))
    marker = {"euler": "s", "implicit": "o", "pc": "^"}
    pooled_pts = _pooled_stats(rows)
    for phi, sig in points:
        c = colors[(phi, sig)]
        marks = []  # (integrator, disp_max, evaluations per strain, Δ, err)
        if (phi, sig) in pooled_pts and pooled_pts[(phi, sig)][1] is not None:
            stats, ref, against = pooled_pts[(phi, sig)]
            ref_cost = stats[ref][6]
            for key, (n, eta, eta_e, _, _, _, sps) in stats.items():
                if key != ref and n >= 2:
                    _, e0, e0e, *_ = against[key]
                    marks.append((key[0], key[1], sps * EVALS_PER_STEP[key[0]], *_delta(eta, eta_e, e0, e0e)))
            label = f"φ = {phi:.2f}, σ = {sig:g}σ0 (pooled over starts)"
        else:
            same = [r for r in rows if (r["phi"], r["sigma"]) == (phi, sig) and _base(r)]
            exp = [r for r in same if r["integrator"] == "euler"]
            if not exp:
                continue
            start = _start(min(exp, key=lambda q: q["disp_max"]))
            same = [r for r in same if _start(r) == start]
            ref = min((r for r in same if r["integrator"] == "euler"), key=lambda q: q["disp_max"])
            ref_cost = ref["steps_per_strain"]
            for r in same:
                if r is not ref:
                    d = _delta(r["viscosity"], r["viscosity_err"], ref["viscosity"], ref["viscosity_err"])
                    marks.append(
                        (r["integrator"], r["disp_max"], r["steps_per_strain"] * EVALS_PER_STEP[r["integrator"]], *d)
                    )
            label = f"φ = {phi:.2f}, σ = {sig:g}σ0 (start {start:g})"
        for integ, dm, cost, de, dee in marks:
            ax.errorbar(cost, de, yerr=dee, fmt=marker[integ], color=c, capsize=3)
            ax.annotate(f"{dm:g}", (cost, de), fontsize=7, xytext=(3, 3), textcoords="offset points")
        ax.axvline(ref_cost, color=c, ls=":", lw=1)
        ax.plot([], [], color=c, ls="-", label=label)
    ax.axhspan(-0.05, 0.05, color="0.9", zorder=0)
    ax.set_xscale("log")
    ax.set_xlabel("evaluations per strain (steps × 2 for the predictor–corrector)")
    ax.set_ylabel("η_r / η_r(finest explicit) − 1")
    ax.set_title(
        "squares: explicit Euler; circles: implicit springs; triangles: predictor–corrector\n"
        "(label: disp_max; dotted: the finest explicit setting's cost)",
        fontsize=8,
    )
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=120)


def smoke() -> int:
    """Two settings of one point for a tiny strain, then the table and the figure of them and of
    the stored data/convergence, in a temporary directory."""
    out = str(_smoke.workdir() / "convergence")
    main(["--out", out, "--points", "0.76:10", "--settings", "euler:1e-3", "implicit:1e-2"]
         + ["--strain", "0.01", "--transient", "0.002"])
    main(["--out", out, "--table", "--figure", str(_smoke.workdir() / "convergence.png")])
    stored = Path(__file__).resolve().parent.parent / "data" / "convergence"
    return main(["--out", str(stored), "--table", "--figure", str(_smoke.workdir() / "stored.png")])


def main(argv=None):
    argv = sys.argv[1:] if argv is None else argv
    if _smoke.requested(argv):
        return smoke()
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", type=Path, required=True, help="directory of the per-setting JSON files")
    ap.add_argument("--points", type=_point, nargs="*", default=[], help="PHI:SIGMA of the shipped study")
    ap.add_argument("--settings", type=_setting, nargs="*", default=[], help="INTEGRATOR:DISP_MAX")
    ap.add_argument("--strain", type=float, default=4.0, help="strain units per setting (default 4)")
    ap.add_argument("--transient", type=float, default=0.3, help="strain discarded at the start (default 0.3)")
    ap.add_argument(
        "--study",
        type=Path,
        default=None,
        help="start states: a study file or a directory of packed points (default: the package's study file)",
    )
    ap.add_argument(
        "--kn-factor",
        type=float,
        default=1.0,
        help="k_n = this times the start state's (the stiffness rule's check at 10x, issue 20 item 3)",
    )
    ap.add_argument(
        "--start-strain",
        type=float,
        default=None,
        help="start from the study's snapshot nearest this strain (default: its last); a second start "
        "of the same settings, for points whose slow fluctuations outlast one window (rows named _from<strain>)",
    )
    ap.add_argument("--table", action="store_true", help="print the markdown table of DIR and exit")
    ap.add_argument("--figure", type=Path, help="draw cost against error of DIR into this PNG and exit")
    a = ap.parse_args(argv)
    a.out.mkdir(parents=True, exist_ok=True)
    if a.table or a.figure:
        rows = read_rows(a.out)
        if a.table:
            print(table(rows))
            pool = pooled(rows)
            if pool:
                print("\nPooled over the starts of points run from several:\n")
                print(pool)
        if a.figure:
            figure(rows, a.figure)
        return 0
    run_rows(
        (
            a.out / _name(phi, sig, integ, dm, a.kn_factor, a.start_strain),
            lambda phi=phi, sig=sig, integ=integ, dm=dm: run(
                phi, sig, integ, dm, a.strain, a.transient, a.study, a.kn_factor, a.start_strain
            ),
        )
        for phi, sig in a.points
        for integ, dm in a.settings
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
