"""Real file-system faults for the reliability tests: a small tmpfs that fills up (ENOSPC), a
read-only mount, and a file size limit (RLIMIT_FSIZE: writes past it fail with EFBIG, without
root). Mounting needs root (CAP_SYS_ADMIN); tests that need a mount skip where it is refused."""

from __future__ import annotations

import contextlib
import os
import resource
import shutil
import signal
import subprocess
import tempfile
from pathlib import Path

import pytest


@contextlib.contextmanager
def small_tmpfs(size_kib: int = 2048, *, read_only: bool = False):
    """A fresh tmpfs of ``size_kib`` KiB mounted on a temporary directory (skips the test if
    mounting is not permitted); unmounted and removed afterwards."""
    if shutil.which("mount") is None:
        pytest.skip("no mount command")
    where = Path(tempfile.mkdtemp(prefix="fs-tmpfs-"))
    opts = f"size={size_kib}k" + (",ro" if read_only else "")
    r = subprocess.run(["mount", "-t", "tmpfs", "-o", opts, "tmpfs", str(where)], capture_output=True, text=True)
    if r.returncode != 0:
        where.rmdir()
        pytest.skip(f"cannot mount a tmpfs here ({r.stderr.strip() or r.returncode}): needs root")
    try:
        yield where
    finally:
        subprocess.run(["umount", "-l", str(where)], capture_output=True)
        with contextlib.suppress(OSError):
            where.rmdir()


def fill(directory: Path, leave_kib: int) -> Path:
    """Write a filler file so that about ``leave_kib`` KiB stay free on ``directory``'s device."""
    free = shutil.disk_usage(directory).free
    filler = Path(directory) / "filler"
    with open(filler, "ab") as fh:
        fh.write(b"\0" * max(0, free - leave_kib * 1024))
    return filler


def free_kib(directory: Path) -> float:
    return shutil.disk_usage(directory).free / 1024


def file_size_limit(nbytes: int):
    """A ``preexec_fn`` limiting the size of every file the child writes to ``nbytes`` (writes
    past it fail with EFBIG; SIGXFSZ, which would kill the child, is ignored)."""

    def pre():
        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
        resource.setrlimit(resource.RLIMIT_FSIZE, (nbytes, nbytes))

    return pre


def is_root() -> bool:
    return os.geteuid() == 0
