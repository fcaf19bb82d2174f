"""Issue 13.4: a full disk (a real small tmpfs, and a file size limit), a read-only target and an
injected ENOSPC give one clear error naming the results file, exit code 1, and leave the file
as it was (no temporary file left behind); the output location is checked before the run."""

from __future__ import annotations

import errno
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from fsfaults import file_size_limit, fill, free_kib, is_root, small_tmpfs

import forcespace as fs
from forcespace import io

SIM = ["simulate", "--phi", "0.76", "--stress", "1", "--n", "48", "--seed", "2", "--quiet"]


def _cli(*args, preexec_fn=None, timeout=120):
    return subprocess.run(
        [sys.executable, "-m", "forcespace.cli", *args],
        capture_output=True,
        text=True,
        timeout=timeout,
        preexec_fn=preexec_fn,
    )


def _one_clear_error(r, *needles):
    assert r.returncode == 1, (r.returncode, r.stderr[-2000:])
    assert "Traceback" not in r.stderr and "Segmentation" not in r.stderr, r.stderr[-2000:]
    lines = [x for x in r.stderr.splitlines() if x.strip()]
    assert len(lines) == 1 and lines[0].startswith("forcespace simulate: error: "), lines
    for n in needles:
        assert n in lines[0], lines[0]
    return lines[0]


def test_full_disk_is_one_clear_error_and_creates_no_file():
    """The issue's case: a 2 MB tmpfs with little space left; the run used to segfault (rc 139)."""
    with small_tmpfs(2048) as fs_root:
        out = fs_root / "full"
        out.mkdir()
        fill(fs_root, leave_kib=30)
        r = _cli(*SIM, "--strain", "0.3", "--snapshot", "0.1", "--snapshot", "0.2", "--out", str(out / "new.h5"))
        msg = _one_clear_error(r, f"{out / 'new.h5'}: cannot write: No space left on device", "was not created")
        assert "KiB free" in msg and ".tmp" not in msg
        assert list(out.iterdir()) == []  # neither the file nor a temporary file


def test_full_disk_leaves_an_existing_file_byte_identical():
    with small_tmpfs(2048) as fs_root:
        path = fs_root / "run.h5"
        assert _cli(*SIM, "--strain", "0.05", "--out", str(path)).returncode == 0
        before = path.read_bytes()
        fill(fs_root, leave_kib=max(8, int(len(before) / 1024 / 2)))  # less than one copy of the file
        r = _cli(*SIM, "--strain", "0.3", "--out", str(path))  # resumes: the first checkpoint fails
        _one_clear_error(r, f"{path}: cannot write: No space left on device", "left unchanged")
        assert path.read_bytes() == before
        assert sorted(p.name for p in fs_root.iterdir()) == ["filler", "run.h5"]
        assert free_kib(fs_root) > 0


def test_file_size_limit_is_one_clear_error(tmp_path):
    """The same failure without root: every write past 30 kB fails (EFBIG), as on a full disk."""
    r = _cli(*SIM, "--strain", "0.3", "--snapshot", "0.1", "--out", str(tmp_path / "new.h5"))
    assert r.returncode == 0 and (tmp_path / "new.h5").stat().st_size > 30_000  # the file needs more
    (tmp_path / "new.h5").unlink()
    r = _cli(
        *SIM,
        "--strain",
        "0.3",
        "--snapshot",
        "0.1",
        "--out",
        str(tmp_path / "new.h5"),
        preexec_fn=file_size_limit(30_000),
    )
    _one_clear_error(r, "cannot write: File too large", "was not created")
    assert list(tmp_path.iterdir()) == []


def test_read_only_target_is_refused_before_the_run(tmp_path):
    """A read-only target used to fail after the whole run, naming the temporary file."""

    def run(directory: Path):
        t0 = time.perf_counter()
        r = _cli(*SIM, "--strain", "50", "--out", str(directory / "run.h5"))  # minutes if it ran
        return r, time.perf_counter() - t0

    if is_root():  # root writes through permission bits: a read-only mount it must be
        with small_tmpfs(256, read_only=True) as ro:
            r, wall = run(ro)
            where = ro
    else:
        ro = tmp_path / "ro"
        ro.mkdir()
        ro.chmod(0o555)
        r, wall = run(ro)
        where = ro
    msg = _one_clear_error(r, f"{where / 'run.h5'}: cannot write into {where}")
    assert ".tmp" not in msg and wall < 30


def test_injected_enospc_inside_a_session_leaves_the_file(tmp_path, monkeypatch):
    """ENOSPC injected into the writes of one session (os.pwrite): ResultsWriteError naming the
    file when the session ends, the file byte-identical, no temporary file; HDF5 never sees it."""
    path = tmp_path / "r.h5"
    with io.open_results(path, "w") as f:
        io.write_array(f, "x", np.arange(10.0), "1")
    before = path.read_bytes()
    real = os.pwrite
    calls = {"n": 0}

    def pwrite(fd, data, offset):
        calls["n"] += 1
        if calls["n"] > 3:
            raise OSError(errno.ENOSPC, "No space left on device")
        return real(fd, data, offset)

    monkeypatch.setattr(os, "pwrite", pwrite)
    with pytest.raises(io.ResultsWriteError, match=f"{path}: cannot write: No space left on device") as e:
        with io.open_results(path, "a") as f:
            for k in range(20):
                io.write_array(f, f"y{k}", np.random.default_rng(k).random(5000), "1")
            assert f.filename == str(path)
    assert isinstance(e.value, OSError) and isinstance(e.value, fs.ForcespaceError) and e.value.errno == errno.ENOSPC
    monkeypatch.setattr(os, "pwrite", real)
    assert path.read_bytes() == before
    assert [p.name for p in tmp_path.iterdir()] == ["r.h5"]
    with io.open_results(path) as f:
        assert list(f) == ["x"]
