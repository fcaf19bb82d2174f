"""The N = 2000 point files the studies read (one home): ``data/n2000/`` (four points of
issue 21: strain 8, the first stiffness rule, explicit Euler) and ``data/reference-n2000/points/``
(the N = 2000 study of issue 30, docs/study-n2000.md). Where both hold a point the study's wins."""

from __future__ import annotations

from pathlib import Path

#: The N = 2000 point directories, later ones win for a point both hold.
N2000_SOURCES = (Path("data/n2000"), Path("data/reference-n2000/points"))


def n2000_points(sources=N2000_SOURCES) -> dict:
    """(φ, σ/σ0) → the packed point file at N = 2000 (the last source holding it wins)."""
    from forcespace import io

    found = {}
    for d in sources:
        for p in sorted(Path(d).glob("*.h5")):
            with io.open_results(p, "r") as f:
                for phi, sig in io.list_points(f):
                    found[(float(phi), float(sig))] = p
    return found


def assemble_n2000(dst: Path, sources=N2000_SOURCES, name: str = "n2000") -> list:
    """Every N = 2000 point of ``sources`` in one study file ``dst`` (written atomically);
    returns the points, sorted."""
    from forcespace.store.reference import assemble

    pts = n2000_points(sources)
    if not pts:
        raise SystemExit(f"no N = 2000 point files in {', '.join(map(str, sources))}")
    dst.parent.mkdir(parents=True, exist_ok=True)
    keys = sorted(pts)
    assemble(
        [pts[k] for k in keys],
        dst,
        {"name": name, "phi": sorted({p for p, _ in keys}), "sigma": sorted({s for _, s in keys})},
    )
    return keys
