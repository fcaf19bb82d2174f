"""The demo results file of ``forcespace info --demo``: a small random bidisperse packing sheared
affinely, with repulsion forces, written through the store (units: lengths in ``a``, forces in
``F0``, stresses in ``σ0``)."""

from __future__ import annotations

import numpy as np

__all__ = ["DEMO_PARAMS", "DEMO_SEED", "demo_snapshots", "write_demo"]


#: Parameters of the demo file (``forcespace info --demo``).
DEMO_PARAMS = {
    "n_small": 24,
    "n_large": 16,
    "radius_large": 1.4,
    "phi": 0.45,
    "box_aspect": 1.0,
    "strains": [0.0, 0.05, 0.1],
    "repulsion_length": 0.2,
    "pair_range_gap": 0.5,
}
DEMO_SEED = 20180912


def _random_packing(rng, radii: np.ndarray, lx: float, ly: float, max_tries: int = 100000) -> np.ndarray:
    """Random sequential addition of non-overlapping disks in the periodic box [0, lx) × [0, ly)
    (largest first); brute-force minimum image, fine for a few dozen disks."""
    pos = np.zeros((len(radii), 2))
    placed = np.zeros(len(radii), dtype=bool)
    for k in np.argsort(-radii, kind="stable"):
        for _ in range(max_tries):
            x = rng.uniform((0.0, 0.0), (lx, ly))
            d = pos[placed] - x
            d -= np.round(d / (lx, ly)) * (lx, ly)
            if np.all(np.hypot(d[:, 0], d[:, 1]) > radii[placed] + radii[k]):
                break
        else:
            raise RuntimeError("random sequential addition failed: lower the area fraction")
        pos[k] = x
        placed[k] = True
    return pos


def demo_snapshots(seed: int = DEMO_SEED):
    """The demo's snapshots: one random non-overlapping bidisperse packing (radii 1 and 1.4, in
    ``a``), sheared affinely to each strain of ``DEMO_PARAMS["strains"]`` in its Lees–Edwards
    box, with every pair of surface gap below 0.5 and its repulsion ``F0 (a_i a_j/(a_i + a_j))
    exp(−g/λ)`` along +n (force of i on j, pushing j away from i; spec suspension-dynamics §4,
    with a demo λ = 0.2 a so that the forces are visible). Returns ``(snapshots, box)``."""
    from .cell import Cell
    from .snapshot import Snapshot

    p = DEMO_PARAMS
    rng = np.random.default_rng(seed)
    radii = np.r_[np.ones(p["n_small"]), np.full(p["n_large"], p["radius_large"])]
    area = np.pi * np.sum(radii**2) / p["phi"]
    ly = np.sqrt(area / p["box_aspect"])
    lx = area / ly
    base = _random_packing(rng, radii, lx, ly)
    snaps = []
    for strain in p["strains"]:
        cell = Cell.lees_edwards(lx, ly, strain)
        pos = base + np.c_[strain * base[:, 1], np.zeros(len(base))]
        pairs = cell.pairs_within(pos, 2 * p["radius_large"] + p["pair_range_gap"])
        gap = pairs.r - radii[pairs.i] - radii[pairs.j]
        keep = gap < p["pair_range_gap"]
        i, j, d, r, g = pairs.i[keep], pairs.j[keep], pairs.d[keep], pairs.r[keep], gap[keep]
        ai, aj = radii[i], radii[j]
        mag = ai * aj / (ai + aj) * np.exp(-np.maximum(g, 0.0) / p["repulsion_length"])
        snaps.append(
            Snapshot.from_arrays(
                pos,
                radii,
                cell,
                np.c_[i, j],
                {"repulsion": mag[:, None] * d / r[:, None]},
                strain=strain,
                meta={"source": "forcespace info --demo", "seed": seed},
            )
        )
    return snaps, (lx, ly)


def write_demo(path) -> None:
    """Write the demo results file: provenance, one point (φ = 0.45, σ = 0: a static packing
    sheared affinely), its snapshots under ``simulation/snapshots`` and a ``simulation/timeseries``
    table of the pair virial: shear stress ``−6πΣ_xy/(Lx Ly)`` and pressure
    ``6π(Σ_xx + Σ_yy)/(2 Lx Ly)`` in σ0, pair count, strain."""
    from . import io
    from .store import write_snapshot

    snaps, (lx, ly) = demo_snapshots()
    area = lx * ly
    vir = np.array([s.virial() for s in snaps])
    with io.open_results(path, "w") as f:
        io.write_provenance(f, dict(DEMO_PARAMS, lx=lx, ly=ly), {"packing": DEMO_SEED}, stage="demo")
        point = io.point_group(f, DEMO_PARAMS["phi"], 0.0, create=True)
        sim = io.stage_group(point, "simulation", create=True)
        io.write_attrs(sim, {"source": {"program": "forcespace info --demo"}})
        shots = sim.require_group("snapshots")
        for s in snaps:
            write_snapshot(shots, s, io.next_record_name(shots))
        io.write_table(
            sim,
            "timeseries",
            {
                "strain": [s.strain for s in snaps],
                "shear_stress": -6 * np.pi * vir[:, 0, 1] / area,
                "particle_pressure": 6 * np.pi * (vir[:, 0, 0] + vir[:, 1, 1]) / (2 * area),
                "n_pairs": [s.n_pairs for s in snaps],
            },
            {
                "strain": "1",
                "shear_stress": io.UNITS["stress"],
                "particle_pressure": io.UNITS["stress"],
                "n_pairs": "1",
            },
        )
