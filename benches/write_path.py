"""The results file's write path, before and after (issue 33.4): bytes written and wall time of a
run with frequent checkpoints.

Each measurement runs ``forcespace.simulate`` in a fresh subprocess with ``PYTHONPATH`` set to
one checkout's ``python/`` directory (``--code DIR``, repeatable; default: this checkout), so the
old write path is measured from a separate worktree of the old commit holding the same compiled
core::

    git worktree add /tmp/before <old commit>
    cp python/forcespace/_core*.so /tmp/before/python/forcespace/
    python benches/write_path.py --code /tmp/before/python --code python --n 500 --strain 20

Reported per code: ``wchar`` (bytes the process passed to write-like system calls, sendfile
included: ``/proc/self/io``; what the file system was asked to write, page cache or not),
``write_bytes`` (what reached the block layer; 0 on tmpfs), the final file size, the wall time of
the whole run and the time spent in the run's writer (checkpoints and the final write), and
whether the stored time series of the codes are bitwise equal (the write path must not change a
trajectory).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

CHILD = r"""
import json, os, sys, time
import numpy as np
import forcespace as fs
from forcespace.run import results as R

spent = {"checkpoint": 0.0, "final": 0.0, "n_checkpoints": 0}
for name in ("checkpoint", "final"):
    real = getattr(R.ResultsWriter, name)
    def timed(self, *a, _real=real, _name=name, **k):
        t = time.perf_counter()
        try:
            return _real(self, *a, **k)
        finally:
            spent[_name] += time.perf_counter() - t
            spent["n_checkpoints"] += _name == "checkpoint"
    setattr(R.ResultsWriter, name, timed)

def io_counters():
    with open("/proc/self/io") as fh:
        return {k: int(v) for k, v in (line.split(": ") for line in fh)}

cfg = json.loads(sys.argv[1])
snaps = tuple(np.arange(cfg["snapshot_every"], cfg["strain"] + 1e-9, cfg["snapshot_every"])) if cfg["snapshot_every"] else ()
before = io_counters()
t0 = time.perf_counter()
res = fs.simulate(phi=cfg["phi"], stress=cfg["stress"], n=cfg["n"], strain=cfg["strain"], seed=cfg["seed"],
                  results=cfg["out"], checkpoint_every=cfg["checkpoint_every"], snapshot_strains=snaps,
                  progress=False)
wall = time.perf_counter() - t0
after = io_counters()
ts = res.timeseries
print(json.dumps({
    "wall_s": wall, "writer_s": spent["checkpoint"] + spent["final"], "checkpoint_s": spent["checkpoint"],
    "n_checkpoints": spent["n_checkpoints"],
    "wchar": after["wchar"] - before["wchar"], "write_bytes": after["write_bytes"] - before["write_bytes"],
    "file_bytes": os.path.getsize(cfg["out"]), "rows": int(len(next(iter(ts.values())))),
    "forcespace": fs.__file__,
}))
"""


def _series(path: str) -> dict:
    import numpy as np

    import forcespace.io as fio
    from forcespace import store

    with fio.open_results(path, "r") as f:
        (p,) = fio.list_points(f)
        return {k: np.asarray(v) for k, v in store.read_timeseries(fio.point_group(f, *p)).items()}


def measure(code: str, cfg: dict, workdir: Path) -> dict:
    """One run of ``cfg`` with the package at ``code`` (a ``python/`` directory)."""
    out = workdir / f"run-{abs(hash(code)) % 10**8}.h5"
    env = {**os.environ, "PYTHONPATH": os.path.abspath(code)}
    r = subprocess.run(
        [sys.executable, "-c", CHILD, json.dumps({**cfg, "out": str(out)})],
        capture_output=True,
        text=True,
        env=env,
        check=False,
    )
    if r.returncode != 0:
        raise SystemExit(f"{code}: the run failed:\n{r.stderr[-3000:]}")
    rec = json.loads(r.stdout.strip().splitlines()[-1])
    rec["code"] = code
    rec["out"] = str(out)
    return rec


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--code", action="append", help="a checkout's python/ directory (repeatable)")
    ap.add_argument("--n", type=int, default=500)
    ap.add_argument("--strain", type=float, default=20.0)
    ap.add_argument("--checkpoint-every", type=float, default=0.25)
    ap.add_argument("--snapshot-every", type=float, default=0.25, help="0: no snapshots")
    ap.add_argument("--phi", type=float, default=0.78)
    ap.add_argument("--stress", type=float, default=10.0)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--dir", default=None, help="where the results files go (default: a temporary directory)")
    ap.add_argument("--json", default=None, help="also write the records to this file")
    args = ap.parse_args(argv)
    codes = args.code or [str(Path(__file__).resolve().parents[1] / "python")]
    cfg = {k: getattr(args, k) for k in ("n", "strain", "checkpoint_every", "snapshot_every", "phi", "stress", "seed")}
    workdir = Path(args.dir or tempfile.mkdtemp(prefix="write-path-"))
    workdir.mkdir(parents=True, exist_ok=True)
    recs = [measure(c, cfg, workdir) for c in codes]
    print(
        f"N = {args.n}, strain {args.strain:g}, checkpoint every {args.checkpoint_every:g}, "
        f"snapshot every {args.snapshot_every:g}; files in {workdir}"
    )
    print(
        f"{'code':40s} {'ckpts':>5s} {'wchar MB':>9s} {'write_bytes MB':>14s} {'file MB':>8s} "
        f"{'writer s':>9s} {'wall s':>8s}"
    )
    for r in recs:
        print(
            f"{r['code'][-40:]:40s} {r['n_checkpoints']:5d} {r['wchar'] / 1e6:9.2f} {r['write_bytes'] / 1e6:14.2f} "
            f"{r['file_bytes'] / 1e6:8.2f} {r['writer_s']:9.2f} {r['wall_s']:8.1f}"
        )
    if len(recs) > 1:
        import numpy as np

        base = _series(recs[0]["out"])
        for r in recs[1:]:
            other = _series(r["out"])
            same = base.keys() == other.keys() and all(
                base[k].dtype == other[k].dtype and base[k].tobytes() == other[k].tobytes() for k in base
            )
            r["series_bitwise_equal_to_first"] = bool(same)
            print(
                f"{r['code']}: time series bitwise equal to {recs[0]['code']}'s: {same} "
                f"({len(next(iter(other.values())))} rows)"
            )
        del np
    if args.json:
        Path(args.json).write_text(json.dumps({"config": cfg, "runs": recs}, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
