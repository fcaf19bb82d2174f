"""Checksum every dataset (bytes, dtype, shape) and every attribute of forcespace results files,
one line per object, to show that a change keeps results bitwise (issue 33: the main job's
results before and after a refactoring); wall-clock, timestamp and provenance fields are left
out (:data:`SKIP_ATTRS`, :data:`SKIP_JSON`). A helper of the tests, also a command:

    python tests/results_checksum.py OUT_BEFORE > before.txt      # a pipeline's --out, or files
    python tests/results_checksum.py OUT_AFTER > after.txt
    diff before.txt after.txt
"""

import hashlib
import json
import sys
from pathlib import Path

import h5py
import numpy as np

#: Attributes left out everywhere: the file's provenance (where and when it was written, with
#: which versions), measured wall-clock times, and every attribute named ``*_utc`` (timestamps).
SKIP_ATTRS = {
    "created_utc",
    "hostname",
    "platform",
    "h5py_version",
    "hdf5_version",
    "numpy_version",
    "python_version",
    "package_version",
    "wall_s",
}
#: Keys left out inside JSON attributes (the pipeline's status): timestamps, seconds, run ids.
SKIP_JSON = {"seconds", "run"}


def _clean(x):
    if isinstance(x, dict):
        return {k: _clean(v) for k, v in x.items() if k not in SKIP_JSON and not k.endswith("_utc")}
    if isinstance(x, list):
        return [_clean(v) for v in x]
    return x


def _attr_bytes(v):
    if isinstance(v, bytes):
        v = v.decode()
    if isinstance(v, str):
        if v.startswith("json:"):
            return ("json:" + json.dumps(_clean(json.loads(v[5:])), sort_keys=False)).encode()
        return v.encode()
    a = np.asarray(v)
    if a.dtype.kind in "OSU":
        return repr(a.tolist()).encode()
    return str(a.dtype).encode() + str(a.shape).encode() + a.tobytes()


def sums(path):
    """``"<object>[@<attribute>] <sha256 prefix>"`` lines of the results file ``path``, in a
    fixed order (HDF5's name order, attributes sorted)."""
    out = []
    with h5py.File(path, "r") as f:

        def one(name, obj):
            for k in sorted(obj.attrs):
                if k in SKIP_ATTRS or k.endswith("_utc"):
                    continue
                out.append(f"{name}@{k} {hashlib.sha256(_attr_bytes(obj.attrs[k])).hexdigest()[:16]}")
            if isinstance(obj, h5py.Dataset):
                a = obj[()]
                b = (
                    repr(a.tolist()).encode()
                    if isinstance(a, np.ndarray) and a.dtype.kind == "O"
                    else (
                        a.encode()
                        if isinstance(a, str)
                        else (
                            a
                            if isinstance(a, bytes)
                            else str(np.asarray(a).dtype).encode()
                            + str(np.asarray(a).shape).encode()
                            + np.asarray(a).tobytes()
                        )
                    )
                )
                out.append(f"{name} {hashlib.sha256(b).hexdigest()[:16]}")

        one("/", f)
        f.visititems(one)
    return out


if __name__ == "__main__":
    for arg in sys.argv[1:]:
        p = Path(arg)
        files = sorted(p.rglob("*.h5")) if p.is_dir() else [p]
        for fp in files:
            rel = fp.relative_to(p) if p.is_dir() else fp.name
            for line in sums(fp):
                print(f"{rel}:{line}")
