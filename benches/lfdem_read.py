"""Throughput of the streaming LF_DEM reader (issue 7: a 2000-particle, 50-strain run has ~10⁶
lines). Replicates the sample run (tests/data/lfdem) into a long run in a temporary directory and
streams it with forcespace.lfdem.iter_lfdem_snapshots.

    python benches/lfdem_read.py [--copies 200]
"""

from __future__ import annotations

import argparse
import tempfile
import time
import warnings
from pathlib import Path

from forcespace.lfdem import iter_lfdem_snapshots

DATA = Path(__file__).resolve().parent.parent / "tests" / "data" / "lfdem"
NAME = "D2N500VF0.78Bidi1.4_0.5Square_1__params_stress10r_shear"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--copies", type=int, default=200, help="copies of the sample's two snapshots")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as d:
        lines = 0
        for kind in ("par", "int"):
            text = (DATA / f"{kind}_{NAME}.dat").read_text()
            k = text.index("# cumulated strain")
            out = text[:k] + text[k:] * args.copies
            lines += out.count("\n")
            (Path(d) / f"{kind}_{NAME}.dat").write_text(out)
        wall, cpu = time.perf_counter(), time.process_time()
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # no data_/st_ companions here
            n = sum(1 for _ in iter_lfdem_snapshots(Path(d) / NAME))
        wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
    print(
        f"{n} snapshots, {lines} lines (par_ + int_): wall {wall:.2f} s, cpu {cpu:.2f} s, "
        f"{lines / cpu:.3g} lines per cpu second"
    )


if __name__ == "__main__":
    main()
