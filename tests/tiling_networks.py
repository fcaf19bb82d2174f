"""Constructed networks for the tiling tests (helpers, no tests here).

* :func:`triangular_lattice`: a triangular lattice with equal repulsive forces (its tiling is a
  honeycomb of side |f|).
* :func:`delaunay_network`: a random periodic Delaunay triangulation in a (sheared) Lees–Edwards
  cell, with balanced forces built from random face heights and a chosen Γ:
  f_c = h_right − h_left (docs/conventions.md), computed from the geometric triangles of the replicated plane, without
  any of the tiling code.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import Delaunay

from forcespace import Cell, Snapshot


def triangular_lattice(nx: int = 6, ny: int = 6, f: float = 1.0, spacing: float = 2.0):
    """nx × ny triangular lattice (ny even) in a rectangle Lx = nx·s, Ly = ny·s·√3/2; every
    nearest-neighbour bond carries a repulsive force of magnitude ``f`` (force of i on j along
    +r_ij). Returns the snapshot."""
    s = spacing
    pts = []
    for r in range(ny):
        for c in range(nx):
            pts.append(((c + 0.5 * (r % 2)) * s, r * s * np.sqrt(3) / 2))
    pts = np.array(pts)
    lx, ly = nx * s, ny * s * np.sqrt(3) / 2
    cell = Cell.lees_edwards(lx, ly, 0.0)
    pr = cell.pairs_within(pts, 1.01 * s)
    pairs = np.stack([pr.i, pr.j], axis=1)
    force = f * pr.d / pr.r[:, None]
    return Snapshot.from_arrays(pts, np.full(len(pts), 0.5 * s), (lx, ly), pairs, {"contact_normal": force})


def _periodic_delaunay(pts, cell_matrix):
    """Delaunay triangles of the 3×3 replicated points. Returns (all points, image index,
    image offsets (n_a, n_b) per replicated point, simplices)."""
    n = len(pts)
    allp, img = [], []
    for na in (-1, 0, 1):
        for nb in (-1, 0, 1):
            allp.append(pts + na * cell_matrix[:, 0] + nb * cell_matrix[:, 1])
            img.append(np.tile([na, nb], (n, 1)))
    allp, img = np.vstack(allp), np.vstack(img)
    return allp, img, Delaunay(allp).simplices


def delaunay_network(
    n: int, seed: int, strain: float = 0.0, lx: float = 10.0, ly: float = 10.0, gamma=None, height_scale: float = 1.0
):
    """A random balanced network on the torus from random face heights.

    Returns ``(snapshot, gamma, face_heights_by_particle)`` where ``face_heights_by_particle[i]``
    is the (k, 2) array of heights of the triangles around the home image of particle i, and
    ``gamma`` (columns Γx, Γy) the imposed height lattice. Returns None when the random points
    give a degenerate periodic triangulation (an edge that is not the minimum image, or a pair
    joined through two images).
    """
    rng = np.random.default_rng(seed)
    cell = Cell.lees_edwards(lx, ly, strain)
    m = cell.matrix
    s = rng.random((n, 2))
    pts = s @ m.T
    if gamma is None:
        gamma = rng.normal(size=(2, 2)) * 3.0
    gamma = np.asarray(gamma, dtype=float)
    allp, img, simp = _periodic_delaunay(pts, m)
    base = np.arange(len(allp)) % n
    # Canonical copy of each torus triangle: sorted base vertices + the image of its centroid.
    cent = allp[simp].mean(axis=1)
    wrapped, off = cell.wrap(cent, domain="parallelogram")
    key = {}
    tri_h = np.empty((len(simp), 2))
    for t in range(len(simp)):
        k = (tuple(sorted(base[simp[t]])), tuple(np.round(wrapped[t], 9)))
        if k not in key:
            key[k] = rng.normal(size=2) * height_scale
        # This copy sits at lattice offset −off from the canonical one.
        tri_h[t] = key[k] + gamma @ (-off[t])
    # Edges with their first endpoint in the central copy (image 0): one per torus edge.
    central = np.flatnonzero((img == 0).all(axis=1))
    is_central = np.zeros(len(allp), dtype=bool)
    is_central[central] = True
    edge_tris: dict = {}
    for t, tri in enumerate(simp):
        for a, b in ((0, 1), (1, 2), (2, 0)):
            p, q = tri[a], tri[b]
            edge_tris.setdefault((min(p, q), max(p, q)), []).append(t)
    pairs, forces, seen = [], [], set()
    for (p, q), ts in edge_tris.items():
        for u, v in ((p, q), (q, p)):
            if not is_central[u]:
                continue
            i, j = base[u], base[v]
            if i > j:
                continue  # take each torus edge once, oriented i < j, from the central i
            if len(ts) != 2:
                return None
            d = allp[v] - allp[u]
            dm, _ = cell.minimum_image(d)
            if not np.allclose(dm, d):
                return None
            if (i, j) in seen:
                return None
            seen.add((i, j))
            # Left face: the triangle whose third vertex is left of u → v.
            left = right = None
            for t in ts:
                w = [x for x in simp[t] if x != u and x != v][0]
                r = allp[w] - allp[u]
                if d[0] * r[1] - d[1] * r[0] > 0:
                    left = t
                else:
                    right = t
            if left is None or right is None:
                return None
            pairs.append((i, j))
            forces.append(tri_h[right] - tri_h[left])  # h_R − h_L = f_c
    pairs = np.array(pairs)
    around = []
    for i in range(n):
        u = central[i]
        ts = [t for t in range(len(simp)) if u in simp[t]]
        around.append(tri_h[ts])
    snap = Snapshot.from_arrays(pts, np.full(n, 0.1), m, pairs, {"contact_normal": np.array(forces)})
    return snap, gamma, around
