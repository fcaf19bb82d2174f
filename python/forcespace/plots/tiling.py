"""The picture of a force tiling: a snapshot's contact network beside its Maxwell–Cremona
tiling, as people in the field draw it (supplement/main text, Fig. 1-style).

Left panel: the particles (disks of their radii, in the Lees–Edwards box, units of a) and the
tiled edges as segments from i to i + r_c (and from j − r_c to j where they cross the boundary),
line width ∝ |f_c|. Right panel: every particle's tile (polygon of the forces exerted on it,
h_R − h_L = f_c, heights in units of ``tiling.force_unit``) and the force box spanned by Γx, Γy.
"""

from __future__ import annotations

import numpy as np

__all__ = ["plot_network_and_tiling", "save_network_and_tiling"]


def plot_network_and_tiling(snapshot, tiling, *, color_by="radius", linewidth=2.5, figsize=(13, 6.2), title=None):
    """Return a matplotlib Figure with the network (left) and its tiling (right).

    ``color_by``: ``"radius"`` (small/large particles in two colours, the same on both panels)
    or ``"area"`` (tiles coloured by their area, heights²). ``linewidth``: width of the
    strongest edge (points)."""
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt
    from matplotlib.collections import LineCollection, PatchCollection, PolyCollection
    from matplotlib.patches import Circle, Polygon

    if color_by not in ("radius", "area"):
        raise ValueError(f"color_by must be 'radius' or 'area', got {color_by!r}")
    cell = snapshot.cell
    pos, _ = cell.wrap(snapshot.positions, domain="box")
    rad = np.asarray(snapshot.radii)
    small = rad <= np.median(rad)
    fig, (ax0, ax1) = plt.subplots(1, 2, figsize=figsize)

    # network
    used = np.ones(len(pos), dtype=bool)
    used[tiling.removed] = False
    face = np.where(small, "#9ecae1", "#fdae6b")
    disks = [Circle(p, r) for p, r in zip(pos, rad)]
    ax0.add_collection(
        PatchCollection(disks, facecolor=np.where(used, face, "#eeeeee"), edgecolor="#777777", linewidth=0.3)
    )
    i, j = tiling.edges[:, 0], tiling.edges[:, 1]
    r = tiling.edge_vectors
    segs = np.concatenate([np.stack([pos[i], pos[i] + r], axis=1), np.stack([pos[j] - r, pos[j]], axis=1)])
    fm = np.linalg.norm(tiling.edge_forces, axis=1)
    lw = np.concatenate([fm, fm]) / max(fm.max(), 1e-300) * linewidth
    ax0.add_collection(LineCollection(segs, linewidths=lw, colors="k"))
    m = cell.matrix
    # the drawing box: the rectangle [0, Lx) × [0, Ly) of a Lees–Edwards cell (where the
    # particles are wrapped), else the parallelogram
    u, v = (m[:, 0], np.array([0.0, m[1, 1]])) if m[1, 0] == 0 else (m[:, 0], m[:, 1])
    box = np.array([[0, 0], u, u + v, v, [0, 0]])
    ax0.plot(box[:, 0], box[:, 1], color="0.4", lw=0.8, ls="--")
    ax0.set_xlim(box[:, 0].min() - 2, box[:, 0].max() + 2)
    ax0.set_ylim(box[:, 1].min() - 2, box[:, 1].max() + 2)
    ax0.set_aspect("equal")
    ax0.set_xlabel("x / a")
    ax0.set_ylabel("y / a")
    ax0.set_title(f"contact network: N = {tiling.n_particles} particles, {tiling.n_edges} edges")

    # tiling
    polys = [t for t in tiling.tiles if t is not None]
    idx = [k for k, t in enumerate(tiling.tiles) if t is not None]
    if color_by == "radius":
        pc = PolyCollection(polys, facecolors=face[idx], edgecolors="k", linewidths=0.4)
    else:
        pc = PolyCollection(polys, array=tiling.tile_areas[idx], cmap="viridis", edgecolors="k", linewidths=0.4)
        fig.colorbar(pc, ax=ax1, label="tile area")
    ax1.add_collection(pc)
    # the image of the drawing box in height space (Γ C⁻¹ u, Γ C⁻¹ v): one period of the
    # tiling, area |det Γ|, centred on the tiles
    gu, gv = tiling.gamma @ np.linalg.solve(m, u), tiling.gamma @ np.linalg.solve(m, v)
    allv = np.vstack(polys)
    o = allv.mean(axis=0) - 0.5 * (gu + gv)
    fb = o + np.array([[0, 0], gu, gu + gv, gv, [0, 0]])
    ax1.add_patch(Polygon(fb[:4], closed=True, fill=False, ls="--", ec="C3", lw=1.0, label="force box (one period)"))
    pts = np.vstack([allv, fb])
    pad = 0.03 * np.ptp(pts, axis=0).max()
    ax1.set_xlim(pts[:, 0].min() - pad, pts[:, 0].max() + pad)
    ax1.set_ylim(pts[:, 1].min() - pad, pts[:, 1].max() + pad)
    ax1.set_aspect("equal")
    unit = (
        "⟨|f|⟩"
        if np.isclose(np.mean(np.linalg.norm(tiling.edge_forces, axis=1)), 1.0)
        else f"{tiling.force_unit:.3g} F0"
    )
    ax1.set_xlabel(f"h_x / {unit}")
    ax1.set_ylabel(f"h_y / {unit}")
    ax1.set_title(f"force tiling: N_v = {tiling.n_vertices}, σ = {tiling.sigma:.3g}, μ = {tiling.mu:.3f}")
    ax1.legend(loc="upper right", fontsize=8)
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    return fig


def save_network_and_tiling(path, snapshot, tiling, dpi=150, **kw):
    """Draw :func:`plot_network_and_tiling` and save it as PNG at ``path`` atomically
    (:func:`forcespace.plots.save_png`)."""
    from . import save_png

    return save_png(plot_network_and_tiling(snapshot, tiling, **kw), path, dpi)
