"""Why our Fig. 11 (g2(h_x, h_y) at φ = 0.77, σ = 1σ0) shows one central lobe where the
supplement shows a four-lobe "butterfly" (issue 21, item 4; docs/validation.md "Fig. 11/12").

Source: the supplement (paper/supplemental-material.txt, "Rotation of Pair Correlation
Patterns", Figs. 11–12): the lobes are "regions where the correlations are higher than that of an
ideal gas" (g2 > 1), four of them, with two angles θ1, θ2. Definitions used here: g2 of
``forcespace.correlation.g2`` (spec force-space §2, docs/force-tiling.md §2), tilings of
``forcespace.tiling.tile`` (docs/force-tiling.md §1 and §6), the supplement's box
Γyy = −Γxx = σ = 15 ("Monte Carlo Sampling of the Energy function"; spec §1 units, §4).

On the point file (all its steady-state snapshots) it tests, one at a time against the baseline
(every interacting pair tiled, all vertex pairs, heights in the mean edge force, colour 0–2,
the pipeline's reading):

  (a) the edge set: ``tile(edges="all")`` vs ``"contact+repulsion"``;
  (b) the pairs counted: ``g2(pairs="all")`` vs ``"non-bonded"``;
  (c) the height unit: mean edge force vs the supplement's (heights × 15/Γyy per snapshot, Γyy of
      the square cell, so that the box has Γyy = 15);
  (d) what is drawn: g2 on 0–2, g2 on 0.8–1.4, the angular part g2(h)/g2_radial(|h|), the range;
  (e) orientation: h_x ↔ h_y swapped, the shear direction mirrored (h_x → −h_x, the
      Lees–Edwards sign), the 90°-rotated height convention (``tile(convention="rotated")``).

For each reading it prints the folded angular profile g2(θ)/⟨g2⟩_shell − 1 on shells of |h|, the
lobes that stand above the noise (prominence > 2 standard errors over snapshots) and their
angles with jackknife errors (each jackknife sample's maxima matched to the nearest full-sample
lobe), the shipped ``lobe_angles`` on the same shells (its jackknife takes the two highest
maxima of each sample and sorts them by angle, so a noise maximum or a lobe near 0°/180° swaps
the columns), and a scan over narrow shells of |h|. Writes
``<out>/fig11_candidates_{ab,c,d,e}.png``.

    nice -n 10 python studies/fig11_candidates.py \\
        [--point data/reference-n500/points/phi=0.7700_sigma=1.h5] [--out docs/validation]
"""

from __future__ import annotations

import argparse
from pathlib import Path

import _smoke
import numpy as np

import forcespace as fs
from forcespace.correlation import g2, lobe_angles
from forcespace.tiling import tile

ROOT = Path(__file__).resolve().parent.parent

#: The supplement's force-box side (Γyy = −Γxx = σ = 15).
BOX_SIDE = 15.0
#: Shells of |h| (height units of the reading) for the angular profiles.
SHELLS = ((0.25, 2.0), (1.25, 2.75), (2.75, 5.0))
#: Sectors of the folded profile on [0°, 180°) and the circular smoothing (sectors).
N_THETA, SMOOTH = 36, 3
#: A lobe counts when its prominence exceeds this many standard errors.
SIGNIFICANCE = 2.0


def _scaled(tilings, factors):
    return [(t.heights * s, t.gamma * s) for t, s in zip(tilings, factors)]


def _smooth(p, k):
    if k <= 1:
        return p
    ext = np.concatenate([p[..., -k:], p, p[..., :k]], axis=-1)
    ker = np.ones(k) / k
    return np.apply_along_axis(lambda r: np.convolve(r, ker, mode="same"), -1, ext)[..., k:-k]


def folded_profiles(data, shell, pairs="all", n_theta=N_THETA, ring=0.05):
    """Per-snapshot folded profiles g2(θ)/⟨g2⟩_shell − 1 on ``n_theta`` sectors of [0°, 180°)
    for ``shell[0] ≤ |h| < shell[1]`` (rings of width ``ring``; polar g2 of the module)."""
    h0, h1 = shell
    bins = int(round(h1 / ring))
    r = g2(data, grid="polar", h_max=h1, bins=bins, n_theta=2 * n_theta, pairs=pairs)
    edges = r.edges[0]
    keep = edges[:-1] >= h0 - 1e-12
    w = (edges[1:] ** 2 - edges[:-1] ** 2)[keep]
    per = np.tensordot(r.per_snapshot[:, keep, :], w, axes=([1], [0])) / w.sum()  # (snap, 2 n_theta)
    fold = 0.5 * (per[:, :n_theta] + per[:, n_theta:])  # θ and θ + π (sectors start at −π)
    return fold / fold.mean(axis=1, keepdims=True) - 1.0


def lobes(profs, smooth=SMOOTH, significance=SIGNIFICANCE):
    """Lobes of the mean folded profile (degrees): each local maximum with its prominence (height
    above the higher of the lowest points that separate it from a higher maximum), the standard
    error, the significant ones, and their angles with matched jackknife errors."""
    sm = _smooth(profs, smooth)
    mean = sm.mean(axis=0)
    err = sm.std(axis=0, ddof=1) / np.sqrt(len(sm))
    n = len(mean)
    theta = (np.arange(n) + 0.5) * 180.0 / n
    peaks = [i for i in range(n) if mean[i] > mean[i - 1] and mean[i] >= mean[(i + 1) % n]]
    out = []
    for p in peaks:
        mins = []
        for step in (-1, 1):
            lo, k = mean[p], p
            for _ in range(n - 1):
                k = (k + step) % n
                if mean[k] > mean[p]:
                    break
                lo = min(lo, mean[k])
            mins.append(lo)
        base = max(mins)
        kmin = int(np.argmin(np.abs(mean - base)))
        prom = mean[p] - base
        sig = prom / np.hypot(err[p], err[kmin])
        out.append(dict(theta=theta[p], height=mean[p], prominence=prom, z=sig))
    out.sort(key=lambda d: -d["prominence"])
    good = [d for d in out if d["z"] > significance]
    # matched jackknife of the refined positions of the significant lobes
    k = len(profs)
    for d in good:
        jk = []
        for drop in range(k):
            m = np.delete(sm, drop, axis=0).mean(axis=0)
            c = int(round(d["theta"] / (180.0 / n) - 0.5))
            win = [(c + j) % n for j in range(-2, 3)]
            q = win[int(np.argmax(m[win]))]
            y0, y1, y2 = m[(q - 1) % n], m[q], m[(q + 1) % n]
            den = y0 - 2 * y1 + y2
            delta = 0.5 * (y0 - y2) / den if den != 0 else 0.0
            jk.append(((q + 0.5 + delta) * 180.0 / n) % 180.0)
        jk = np.array(jk)
        dev = (jk - d["theta"] + 90.0) % 180.0 - 90.0
        d["err"] = float(np.sqrt((k - 1) / k * np.sum((dev - dev.mean()) ** 2)))
        d["theta_refined"] = float((d["theta"] + dev.mean()) % 180.0)
    return dict(theta=theta, mean=mean, err=err, all=out, significant=good)


def angular_part(res):
    """g2(h)/g2_radial(|h|) on the Cartesian grid: each bin over the mean of the bins whose centre
    lies in the same ring (ring width = the bin width)."""
    cx, cy = res.centers
    rr = np.hypot(*np.meshgrid(cx, cy, indexing="ij"))
    dr = cx[1] - cx[0]
    idx = np.floor(rr / dr).astype(int)
    ring = np.bincount(idx.ravel(), weights=res.g2.ravel()) / np.bincount(idx.ravel())
    return res.g2 / ring[idx]


def _panel(ax, res, z, vmin, vmax, title, cmap="magma", unit="⟨|f|⟩", lim=None):
    m = ax.pcolormesh(res.edges[0], res.edges[1], z.T, shading="flat", cmap=cmap, vmin=vmin, vmax=vmax)
    ax.set_aspect("equal")
    ax.set_title(title, fontsize=8)
    ax.set_xlabel(f"h_x ({unit})", fontsize=7)
    ax.set_ylabel("h_y", fontsize=7)
    ax.tick_params(labelsize=6)
    if lim is not None:
        ax.set_xlim(-lim, lim)
        ax.set_ylim(-lim, lim)
    ax.figure.colorbar(m, ax=ax, shrink=0.8).ax.tick_params(labelsize=6)


def _profile_panel(ax, profs_by_shell, title):
    for (shell, lb), col in zip(profs_by_shell, ("k", "C0", "C3")):
        ax.errorbar(
            lb["theta"],
            lb["mean"],
            yerr=lb["err"],
            fmt="-",
            color=col,
            lw=0.9,
            elinewidth=0.5,
            label=f"{shell[0]:g} ≤ |h| < {shell[1]:g}: {len(lb['significant'])} lobe(s)",
        )
        for d in lb["significant"]:
            ax.plot(d["theta"], d["height"], "v", color=col, ms=4)
    ax.axhline(0, color="0.6", lw=0.5)
    ax.set_xlim(0, 180)
    ax.set_xticks([0, 45, 90, 135, 180])
    ax.set_xlabel("θ (deg, from +h_x)", fontsize=7)
    ax.set_ylabel("g2(θ)/⟨g2⟩_shell − 1 (folded)", fontsize=7)
    ax.tick_params(labelsize=6)
    ax.legend(fontsize=5.5, loc="upper left")
    ax.set_title(title, fontsize=8)


def analyse(label, data, pairs, shells, log):
    rows = []
    for shell in shells:
        lb = lobes(folded_profiles(data, shell, pairs))
        try:
            la = lobe_angles(data, h_shell=shell) if pairs == "all" else None
            shipped = (
                ""
                if la is None
                else f"; shipped lobe_angles θ1 = {la.theta1:.1f} ± {la.err1:.1f}, θ2 = {la.theta2:.1f} ± {la.err2:.1f}"
            )
        except ValueError as e:
            shipped = f"; shipped lobe_angles: {e}"
        sig = ", ".join(
            f"{d['theta_refined']:.1f} ± {d['err']:.1f}° (height {d['height']:+.3f}, prominence {d['prominence']:.3f}, {d['z']:.1f} SE)"
            for d in lb["significant"]
        )
        log(
            f"{label} | shell {shell}: profile {lb['mean'].min():+.3f} … {lb['mean'].max():+.3f}, SE ≈ {np.median(lb['err']):.3f}; "
            f"{len(lb['significant'])} significant lobe(s) [{sig}]{shipped}"
        )
        rows.append((shell, lb))
    return rows


#: Narrow overlapping shells for the scan of how the lobes move with |h| (mean-edge-force units).
SCAN = ((0.25, 1.0), (0.75, 1.5), (1.25, 2.0), (1.75, 2.5), (2.25, 3.0), (2.75, 3.5), (3.25, 4.0), (4.0, 5.0))


def shell_scan(label, tilings, log, n_theta=N_THETA, smooth=SMOOTH, ring=0.05):
    """Per shell of :data:`SCAN`: the absolute folded g2(θ) (min, max, standard error, the arcs of
    θ where g2 > 1 + 2 SE, i.e. the supplement's lobes "higher than an ideal gas", per half
    turn) and the significant lobes of the relative profile (:func:`lobes`)."""
    for shell in SCAN:
        h0, h1 = shell
        r = g2(tilings, grid="polar", h_max=h1, bins=int(round(h1 / ring)), n_theta=2 * n_theta)
        keep = r.edges[0][:-1] >= h0 - 1e-12
        w = (r.edges[0][1:] ** 2 - r.edges[0][:-1] ** 2)[keep]
        per = np.tensordot(r.per_snapshot[:, keep, :], w, axes=([1], [0])) / w.sum()
        fold = _smooth(0.5 * (per[:, :n_theta] + per[:, n_theta:]), smooth)
        m, se = fold.mean(axis=0), fold.std(axis=0, ddof=1) / np.sqrt(len(fold))
        above = (m - 1) > 2 * se
        arcs = "all θ" if above.all() else str(sum(1 for i in range(n_theta) if above[i] and not above[i - 1]))
        th = (np.arange(n_theta) + 0.5) * 180.0 / n_theta
        counts = r.counts[keep].sum(axis=0)
        lb = lobes(folded_profiles(tilings, shell))
        sig = ", ".join(f"{d['theta_refined']:.0f} ± {d['err']:.0f}° ({d['z']:.1f} SE)" for d in lb["significant"])
        log(
            f"{label} | {h0:g} ≤ |h| < {h1:g}: g2(θ) {m.min():.3f} at {th[m.argmin()]:.0f}° … {m.max():.3f} at "
            f"{th[m.argmax()]:.0f}°, SE {np.median(se):.3f}, counts per folded sector "
            f"{np.median(counts[:n_theta] + counts[n_theta:]):.0f}; arcs with g2 > 1 + 2 SE: {arcs}; lobes: {sig}"
        )


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--point", default=str(ROOT / "data/reference-n500/points/phi=0.7700_sigma=1.h5"))
    ap.add_argument("--phi", type=float, default=0.77)
    ap.add_argument("--sigma", type=float, default=1.0)
    ap.add_argument("--out", default="docs/validation")
    ap.add_argument("--h-max", type=float, default=5.0, help="half side of the maps, mean-edge-force units")
    ap.add_argument("--bins", type=int, default=40)
    ap.add_argument("--dpi", type=int, default=80)
    ap.add_argument("--smoke", action="store_true", help="2 snapshots, coarse bins, figures to a temporary directory (CI)")
    args = ap.parse_args(argv)
    if args.smoke:
        args.out, args.bins, args.dpi = str(_smoke.workdir() / "fig11"), 16, 30

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from forcespace.plots import save_png

    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    snaps = fs.reference_study(args.point).snapshots(args.phi, args.sigma)
    snaps = snaps[-2:] if args.smoke else snaps
    T = {e: [tile(s, edges=e) for s in snaps] for e in ("all", "contact+repulsion")}
    T_rot = [tile(s, convention="rotated") for s in snaps]
    log = print
    for e, ts in T.items():
        log(
            f"edges={e}: {len(ts)} snapshots, N_v = {np.mean([t.n_vertices for t in ts]):.0f}, "
            f"Γyy (square cell) = {np.mean([t.gamma_yy for t in ts]):.2f} ± {np.std([t.gamma_yy for t in ts]):.2f}, "
            f"σ_F = {np.mean([t.sigma for t in ts]):.2f}, A = {np.mean([t.area for t in ts]):.0f}"
        )
    for e, ts in T.items():
        shell_scan(f"edges={e}", ts, log)
    hm, nb = args.h_max, args.bins
    title = f"φ = {args.phi:g}, σ = {args.sigma:g}σ0, {len(snaps)} snapshots"

    # ---------------- (a) + (b): edge set × pairs
    fig, axes = plt.subplots(4, 4, figsize=(13, 12), constrained_layout=True)
    for r, (e, pairs) in enumerate(
        (("all", "all"), ("all", "non-bonded"), ("contact+repulsion", "all"), ("contact+repulsion", "non-bonded"))
    ):
        res = g2(T[e], grid="cartesian", h_max=hm, bins=nb, pairs=pairs)
        lab = f"edges={e}, pairs={pairs}"
        cx = res.centers[0]
        core = np.hypot(*np.meshgrid(cx, cx, indexing="ij")) > 1.5
        log(
            f"{lab}: per bin ({2 * hm / nb:.3g}²) median counts {np.median(res.counts):.0f}, "
            f"median SE {np.median(res.err):.3f}; g2 max {res.g2.max():.2f}, g2 at |h| > 1.5: "
            f"{np.percentile(res.g2[core], 1):.2f} … {np.percentile(res.g2[core], 99):.2f}"
        )
        _panel(axes[r, 0], res, res.g2, 0, 2, f"{lab}\ng2, 0–2 (the pipeline's scale)")
        _panel(axes[r, 1], res, res.g2, 0.8, 1.4, "g2, 0.8–1.4")
        _panel(axes[r, 2], res, angular_part(res), 0.8, 1.2, "g2(h)/g2_radial(|h|), 0.8–1.2", cmap="RdBu_r")
        _profile_panel(axes[r, 3], analyse(lab, T[e], pairs, SHELLS, log), "folded angular profile ± SE")
    fig.suptitle(f"Fig. 11 candidates (a) edge set, (b) pairs counted: {title}", fontsize=10)
    save_png(fig, out / "fig11_candidates_ab.png", args.dpi)

    # ---------------- (c): the supplement's unit (box Γyy = 15)
    fig, axes = plt.subplots(2, 4, figsize=(13, 6.2), constrained_layout=True)
    for r, e in enumerate(("all", "contact+repulsion")):
        fac = [BOX_SIDE / t.gamma_yy for t in T[e]]
        data = _scaled(T[e], fac)
        hc = min(hm * np.mean(fac), 0.999 * min(fs.Cell.from_gamma(g).max_cutoff for _, g in data) / np.sqrt(2))
        res = g2(data, grid="cartesian", h_max=hc, bins=nb)
        lab = f"edges={e}, h × 15/Γyy (× {np.mean(fac):.2f})"
        _panel(axes[r, 0], res, res.g2, 0, 2, f"{lab}\ng2, 0–2", unit="box Γyy = 15")
        _panel(axes[r, 1], res, res.g2, 0.8, 1.4, "g2, 0.8–1.4", unit="box Γyy = 15")
        _panel(
            axes[r, 2], res, angular_part(res), 0.8, 1.2, "angular part, 0.8–1.2", cmap="RdBu_r", unit="box Γyy = 15"
        )
        shells = tuple((a * np.mean(fac), b * np.mean(fac)) for a, b in SHELLS)
        shells = tuple((round(float(a), 2), round(float(min(b, hc)), 2)) for a, b in shells)
        _profile_panel(axes[r, 3], analyse(lab, data, "all", shells, log), "profile, shells scaled with h")
    fig.suptitle(f"Fig. 11 candidate (c) height unit: the supplement's box (Γyy = 15): {title}", fontsize=10)
    save_png(fig, out / "fig11_candidates_c.png", args.dpi)

    # ---------------- (d): what is drawn, and the range
    base = g2(T["all"], grid="cartesian", h_max=hm, bins=nb)
    fine = g2(T["all"], grid="cartesian", h_max=2.0, bins=40)
    fig, axes = plt.subplots(2, 3, figsize=(11, 7), constrained_layout=True)
    _panel(axes[0, 0], base, base.g2, 0, max(2.0, float(np.percentile(base.g2, 99))), "baseline: g2, 0–2 (pipeline)")
    _panel(axes[0, 1], base, base.g2, 0.8, 1.4, "g2, 0.8–1.4")
    _panel(axes[0, 2], base, base.g2, 0.9, 1.1, "g2, 0.9–1.1", cmap="RdBu_r")
    _panel(axes[1, 0], base, angular_part(base), 0.8, 1.2, "g2/g2_radial, 0.8–1.2", cmap="RdBu_r")
    _panel(axes[1, 1], fine, fine.g2, 0.5, 4, "|h| ≤ 2, bins 0.1: g2, 0.5–4")
    _panel(axes[1, 2], fine, angular_part(fine), 0.7, 1.3, "|h| ≤ 2: g2/g2_radial, 0.7–1.3", cmap="RdBu_r")
    log(f"(d) |h| ≤ 2, bins 0.1: median counts {np.median(fine.counts):.0f}, median SE {np.median(fine.err):.3f}")
    fig.suptitle(
        f"Fig. 11 candidate (d) colour scale, angular part, range (edges=all, pairs=all): {title}", fontsize=10
    )
    save_png(fig, out / "fig11_candidates_d.png", args.dpi)

    # ---------------- (e): orientation
    rot = g2(T_rot, grid="cartesian", h_max=hm, bins=nb)
    fig, axes = plt.subplots(2, 4, figsize=(13, 6.2), constrained_layout=True)
    views = (
        ("baseline", base.g2),
        ("h_x ↔ h_y", base.g2.T),
        ("h_x → −h_x (shear / Lees–Edwards sign)", base.g2[::-1, :]),
        ("tile(convention='rotated')", rot.g2),
    )
    for c, (lab, z) in enumerate(views):
        _panel(axes[0, c], base, z, 0.8, 1.4, f"{lab}: g2, 0.8–1.4")
        v = type(base)(base.grid, base.edges, z, base.err, base.counts, base.per_snapshot, base.n_vertices, base.areas)
        _panel(axes[1, c], v, angular_part(v), 0.8, 1.2, "g2/g2_radial, 0.8–1.2", cmap="RdBu_r")
    analyse("convention=rotated", T_rot, "all", SHELLS, log)
    fig.suptitle(f"Fig. 11 candidate (e) orientation conventions (edges=all): {title}", fontsize=10)
    save_png(fig, out / "fig11_candidates_e.png", args.dpi)
    for n in ("ab", "c", "d", "e"):
        p = out / f"fig11_candidates_{n}.png"
        log(f"wrote {p} ({p.stat().st_size / 1e3:.0f} kB)")


if __name__ == "__main__":
    main()
