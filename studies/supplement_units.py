"""Force space in the supplement's unit (issue 31): at a point of the shipped N = 500 study and
of ``data/n2000``, the tilings in ``force_unit="supplement"`` (σ_xy·L_2000/15: Γyy = 15·√(N/2000))
and ⟨|f|⟩, N_v and Γyy, the Eq. 18 fit (ring average over each bin, :func:`forcespace.fitting.fit_g2`)
on bins of 0.02, 0.01 and 0.005 (halved twice) beside the bin-centre fit, and the Monte Carlo
box of each ``[montecarlo] box`` at every N = 2000 point against the potential's range.

    python studies/supplement_units.py fit --phi 0.76 --sigma 10 --jackknife   # H, ξ, I at both N
    python studies/supplement_units.py boxes                             # the four N = 2000 points
    python studies/supplement_units.py pipeline --box data               # the Monte Carlo there
    python studies/supplement_units.py --smoke          # each subcommand on tiny data (CI)

Heights of the supplement's unit; H [1], ξ and I in that unit. The supplement (Fig. 7, N = 2000,
(0.76, 10σ0)): H = 45.35, ξ = 0.0595, I = 2.197, N_v ≈ 3000, σ = Γyy = 15.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import _smoke
import numpy as np

DATA = Path("data/n2000")
SUPPLEMENT = {"H": 45.35, "xi": 0.0595, "I": 2.197}


def _snapshots(n: int, phi: float, sigma: float):
    import forcespace

    if n == 500:
        return forcespace.reference_study().snapshots(phi, sigma)
    from forcespace import io

    path = DATA / f"{io.point_name(phi, sigma)}.h5"
    return forcespace.reference_study(str(path)).snapshots(phi, sigma)


def _tilings(snaps, unit):
    from forcespace.tiling import tile

    return [tile(s, force_unit=unit) for s in snaps]


def _fmt(v, e):
    return f"{v:.4g} ± {e:.2g}"


def _jackknife(ts, h_max, bins, model):
    """Jackknife errors of (H, ξ, I) over the tilings (leave one snapshot out): the fit's own
    errors treat the bins as independent, which the snapshots' common fluctuations are not."""
    from forcespace.correlation import radial_g2
    from forcespace.fitting import fit_g2

    k = len(ts)
    vals = []
    for drop in range(k):
        sub = ts[:drop] + ts[drop + 1 :]
        s = fit_g2(radial_g2(sub, h_max=h_max, bins=bins), h_max=h_max, model=model).summary()
        vals.append((s["H"], s["xi"], s["I"]))
    v = np.array(vals)
    return np.sqrt((k - 1) / k * np.sum((v - v.mean(axis=0)) ** 2, axis=0))


def cmd_fit(a):
    from forcespace.correlation import radial_g2
    from forcespace.fitting import fit_g2

    print(f"(φ, σ) = ({a.phi:g}, {a.sigma:g}σ0); fit on |h| < {a.h_max} (bins wholly below it)")
    print("errors: the fit's (bins independent) / jackknife over snapshots [jk]\n")
    print("| N | unit | N_v | Γyy | bins | model | H | ξ | I | χ²/dof |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for n in a.n:
        snaps = _snapshots(n, a.phi, a.sigma)
        for unit in a.units:
            ts = _tilings(snaps, unit)
            nv = np.mean([t.n_vertices for t in ts])
            nv_e = np.std([t.n_vertices for t in ts], ddof=1) / np.sqrt(len(ts))
            gyy = np.mean([t.gamma_yy for t in ts])
            for width in (0.05, 0.02, 0.01, 0.005):
                nb = int(round(a.h_max / width))
                rad = radial_g2(ts, h_max=a.h_max, bins=nb)
                for model in ("ring", "centre") if width >= 0.02 or a.both else ("ring",):
                    try:
                        f = fit_g2(rad, h_max=a.h_max, model=model)
                    except ValueError as e:
                        print(f"| {n} | {unit} | | | {width} | {model} | failed: {e} |")
                        continue
                    s = f.summary()
                    try:
                        jk = _jackknife(ts, a.h_max, nb, model) if a.jackknife else None
                    except ValueError:
                        jk = None
                    cells = [
                        _fmt(s[k], s[k + "_err"]) + ("" if jk is None else f" [jk {jk[i]:.2g}]")
                        for i, k in enumerate(("H", "xi", "I"))
                    ]
                    print(
                        f"| {n} ({len(ts)} tilings) | {unit} | {nv:.0f} ± {nv_e:.0f} | {gyy:.3g} | {width} | {model} | "
                        + " | ".join(cells)
                        + f" | {s['chi2'] / max(s['dof'], 1):.2f} |"
                    )
    print(f"\nsupplement (N = 2000): H = {SUPPLEMENT['H']}, ξ = {SUPPLEMENT['xi']}, I = {SUPPLEMENT['I']}")


def cmd_boxes(a):
    """At each N = 2000 point: μ_obs, the potential's range (the pipeline's quick preset: the
    Cartesian g2 → V2, h_co + 5 capped by the table, ⟨|f|⟩) and the box half-width (the largest
    cut-off of Γ(μ_obs)) of the three boxes, all in ⟨|f|⟩ (the pipeline's unit)."""
    from forcespace import Cell, io
    from forcespace.config import load_config
    from forcespace.correlation import g2
    from forcespace.forcebox import gamma_box
    from forcespace.potential import PairPotential
    from forcespace.tiling import supplement_gamma_yy

    cfg = load_config(None, preset="quick")
    gc, pc, mc = cfg.g2, cfg.potential, cfg.montecarlo
    print("| point | μ_obs | range | σ / half-width: config (15) | data (σ_F) | supplement (Γyy) |")
    print("|---|---|---|---|---|---|")
    for p in sorted(DATA.glob("*.h5"))[: 1 if getattr(a, "smoke", False) else None]:
        with io.open_results(p, "r") as f:
            phi, sig = io.list_points(f)[0]
        ts = _tilings(_snapshots(2000, phi, sig), "mean")
        reach = min(Cell.from_gamma(t.gamma).max_cutoff for t in ts) / np.sqrt(2)
        cart = g2(ts, grid="cartesian", h_max=float(min(gc.h_max, 0.999 * reach)), bins=gc.bins)
        pot = PairPotential.from_g2(
            cart, h_hc=pc.h_hc, h_co=pc.h_co, steepness=pc.fermi_steepness, range=pc.range if pc.range > 0 else None
        )
        rng_h = float(pot.range)
        mu = float(np.clip(np.mean([t.mu for t in ts]), mc.mu_min, mc.mu_max))
        cells = []
        for s in (mc.sigma_box, np.mean([t.sigma for t in ts]), np.mean([t.gamma_yy for t in ts])):
            hw = Cell.from_gamma(gamma_box(mu, float(s))).max_cutoff
            cells.append(f"{s:.3g} / {hw:.3g} {'fits' if hw >= rng_h else 'REFUSED'}")
        print(f"| ({phi:g}, {sig:g}σ0) | {mu:.3f} | {rng_h:.3g} | " + " | ".join(cells) + " |")
    print(f"\nsupplement box: σ = {supplement_gamma_yy(2000):g} in the supplement's unit = the tilings' Γyy in ⟨|f|⟩")


def cmd_pipeline(a):
    """``forcespace pipeline --preset quick`` (no live run) on the N = 2000 points of
    ``data/n2000`` with ``[montecarlo] box = BOX``; prints each point's Monte Carlo outcome."""
    import subprocess
    import sys

    from forcespace import io, store
    from forcespace.store.reference import assemble

    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    smoke = getattr(a, "smoke", False)
    files = sorted(DATA.glob("*.h5"))[: 1 if smoke else None]
    points = []
    for p in files:
        with io.open_results(p, "r") as f:
            points += [tuple(map(float, q)) for q in io.list_points(f)]
    study = out / ("n2000-smoke.h5" if smoke else "n2000-study.h5")
    if not study.exists():
        phis, sigs = sorted({p for p, _ in points}), sorted({s for _, s in points})
        assemble(files, study, {"name": "n2000", "phi": phis, "sigma": sigs})
    cfg = out / f"box-{a.box}.toml"
    cfg.write_text(
        f'[study]\nname = "issue31-{a.box}"\nphi = []\nsigma = []\n\n[input]\nfile = "{study.resolve()}"\n\n'
        f'[live]\nstrain = 0.0\n\n[montecarlo]\nbox = "{a.box}"\n\n[execution]\nplots = false\n'
        + ("\n[tiling]\nsnapshots = 1\n\n[potential]\nn_boot = 2\n" if smoke else "")
    )
    if smoke:  # tiny Monte Carlo sizes (appended: the [montecarlo] table above is reopened by key)
        cfg.write_text(
            cfg.read_text().replace(f'box = "{a.box}"', f'box = "{a.box}"\nn_vertices = 16\nn_mu = 5\nn_mc = 20\nsweeps = 20')
        )
    res = out / f"box-{a.box}{'-smoke' if smoke else ''}"
    exe = str(Path(sys.executable).with_name("forcespace"))
    rc = subprocess.run([exe, "pipeline", "--preset", "quick", "--config", str(cfg), "--out", str(res)]).returncode
    print(f"forcespace pipeline exited with {rc}")
    print("| point | box | σ | μ_obs | NPT ⟨μ⟩ | collapsing |")
    print("|---|---|---|---|---|---|")
    with io.open_results(res / "results.h5", "r") as f:
        for phi, sig in sorted(io.list_points(f)):
            g = io.point_group(f, phi, sig)
            if "montecarlo" not in g or "npt" not in g["montecarlo"]:
                print(f"| ({phi:g}, {sig:g}σ0) | {a.box} | — | — | not run | |")
                continue
            _, m = store.read_npt(g["montecarlo"])
            print(
                f"| ({phi:g}, {sig:g}σ0) | {m.get('box')} | {m['sigma_box']:.3g} | {m['mu_obs']:.3f} | "
                f"{m['mean_mu']:.3f} ± {m['mean_mu_err']:.3f} | {bool(m.get('collapsing'))} |"
            )


def smoke() -> int:
    """Every subcommand on tiny data: ``fit`` at N = 500 in ⟨|f|⟩, ``boxes`` and ``pipeline`` on the
    first N = 2000 point (tiny Monte Carlo sizes), output in a temporary directory."""
    main(["fit", "--n", "500", "--units", "mean"])
    a = argparse.Namespace(smoke=True)
    cmd_boxes(a)
    cmd_pipeline(argparse.Namespace(smoke=True, box="data", out=str(_smoke.workdir() / "issue31")))
    return 0


def main(argv=None):
    argv = sys.argv[1:] if argv is None else argv
    if _smoke.requested(argv):
        return smoke()
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = ap.add_subparsers(dest="cmd", required=True)
    f = sub.add_parser("fit")
    f.add_argument("--phi", type=float, default=0.76)
    f.add_argument("--sigma", type=float, default=10.0)
    f.add_argument("--h-max", type=float, default=0.5, help="fit range (height units)")
    f.add_argument("--both", action="store_true", help="the centre fit at every bin width too")
    f.add_argument("--jackknife", action="store_true", help="jackknife errors over snapshots too")
    f.add_argument("--n", type=int, nargs="+", default=[2000, 500], choices=[2000, 500])
    f.add_argument("--units", nargs="+", default=["supplement", "mean"], choices=["supplement", "mean"])
    sub.add_parser("boxes")
    q = sub.add_parser("pipeline")
    q.add_argument("--box", default="data", choices=["config", "data", "supplement"])
    q.add_argument("--out", default="runs/issue31")
    a = ap.parse_args(argv)
    {"fit": cmd_fit, "boxes": cmd_boxes, "pipeline": cmd_pipeline}[a.cmd](a)


if __name__ == "__main__":
    main()
