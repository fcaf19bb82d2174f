"""The LF_DEM sample run as snapshots, for tests on real (not constructed) networks.

Uses ``forcespace.read_lfdem`` when it exists (branch io) on the copy under tests/data/, and until
then this small reader of the ``par_``/``int_`` files (format: the sample's README). Returns None
when the sample is not available.
"""

from __future__ import annotations

import glob
import os

import numpy as np

from forcespace import Snapshot

HERE = os.path.dirname(__file__)
CANDIDATES = [os.path.join(HERE, "data", "lfdem-sample"), os.path.join(HERE, "data"),
              "/work/shared/reference/lfdem-sample"]


def sample_dir():
    for d in CANDIDATES:
        if glob.glob(os.path.join(d, "par_*.dat")) and glob.glob(os.path.join(d, "int_*.dat")):
            return d
    return None


def _blocks(path):
    """Header dict and a list of (meta, rows) per snapshot."""
    head, blocks, meta, rows = {}, [], None, []
    with open(path) as fh:
        for line in fh:
            s = line.strip()
            if not s:
                continue
            if s.startswith("# cumulated strain"):
                if meta is not None:
                    blocks.append((meta, np.array(rows, dtype=float)))
                meta, rows = {"strain": float(s.split(":")[1])}, []
            elif s.startswith("# shear disp"):
                meta["shear_disp"] = float(s.split(":")[1])
            elif s.startswith("# shear rate"):
                meta["shear_rate"] = float(s.split(":")[1])
            elif s.startswith("# target stress"):
                meta["stress"] = float(s.split(":")[1])
            elif s.startswith("#"):
                parts = s[1:].split()
                if meta is None and len(parts) == 2:
                    try:
                        head[parts[0]] = float(parts[1])
                    except ValueError:
                        pass
            else:
                rows.append([float(x) for x in s.split()])
    if meta is not None:
        blocks.append((meta, np.array(rows, dtype=float)))
    return head, blocks


def load(k: int = -1):
    """Snapshot ``k`` of the sample (LF_DEM x–z plane → our x–y), or None if absent."""
    d = sample_dir()
    if d is None:
        return None
    try:
        import forcespace

        if hasattr(forcespace, "read_lfdem"):
            snaps = forcespace.read_lfdem(d)
            snaps = list(snaps) if not isinstance(snaps, list) else snaps
            return snaps[k]
    except Exception:  # the io reader's API may differ; fall back to the local reader
        pass
    par = glob.glob(os.path.join(d, "par_*.dat"))[0]
    inter = glob.glob(os.path.join(d, "int_*.dat"))[0]
    head, pb = _blocks(par)
    _, ib = _blocks(inter)
    meta, p = pb[k]
    _, c = ib[k]
    lx, lz = head["Lx"], head["Lz"]
    pos = p[:, [2, 4]]
    rad = p[:, 1]
    pairs = c[:, :2].astype(np.int64)
    n = c[:, [3, 5]]
    # Force of i on j (acting on j) = minus the force on i given in the README.
    fc = c[:, 11:12] * n - c[:, [12, 14]]
    frep = c[:, 15:16] * n
    flub = c[:, 7:8] * n - c[:, [8, 10]]
    return Snapshot.from_arrays(
        pos, rad, np.array([[lx, meta["shear_disp"]], [0.0, lz]]), pairs,
        {"contact_normal": c[:, 11:12] * n, "contact_tangential": -c[:, [12, 14]],
         "repulsion": frep, "lubrication": flub},
        c[:, 2].astype(np.int8), velocities=p[:, [5, 7]], strain=meta["strain"],
        shear_rate=meta["shear_rate"], stress=meta["stress"],
        meta={"source": "lfdem-sample", "unused_fc": fc.shape},
    )
