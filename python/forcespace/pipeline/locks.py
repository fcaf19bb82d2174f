"""One running pipeline per study directory.

``OUT/.forcespace-pipeline.lock`` is held (``flock``, exclusive) by the main process of the
pipeline running on ``OUT`` and holds its owner: PID, host, start time, command line. A second
pipeline on the same ``OUT`` is refused with that owner. The kernel drops a ``flock`` when its
holder dies, however it dies (SIGKILL included), so a lock file whose owner is gone is stale: it
is taken over, with a message naming the former owner. Where the file system has no ``flock``
(some network file systems), the owner's PID is checked instead (same host: is it running?).

``OUT/.forcespace-workers.lock`` is held *shared* by every local worker process for its whole
life (:mod:`forcespace.pipeline.pool`). A new pipeline waits until it can take it exclusively,
i.e. until no worker of an earlier pipeline on ``OUT`` is left (they end within milliseconds of
their main process's death: the pool's parent-death watch), so no two runs ever write one point.
"""

from __future__ import annotations

import contextlib
import datetime as _dt
import errno
import json
import os
import socket
import sys
import time
from collections.abc import Callable
from pathlib import Path

from .stages import PipelineError

__all__ = ["LOCK_NAME", "WORKERS_LOCK_NAME", "StudyLock", "wait_for_workers", "hold_workers_lock", "remove_temporaries"]

#: The study directory's lock (the running pipeline's main process).
LOCK_NAME = ".forcespace-pipeline.lock"
#: Held shared by every local worker process of the running pipeline.
WORKERS_LOCK_NAME = ".forcespace-workers.lock"

try:  # POSIX
    import fcntl
except ImportError:  # pragma: no cover - Windows: PID check only
    fcntl = None


def _pid_running(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # someone else's process
        return True
    return True


def _owner_text(owner: dict) -> str:
    return (
        f"PID {owner.get('pid', '?')} on {owner.get('host', '?')}, since {owner.get('started_utc', '?')}: "
        f"{owner.get('command', '?')}"
    )


class StudyLock:
    """The lock of the study directory ``out_dir`` (module docstring; the file
    ``out_dir/.forcespace-pipeline.lock``); ``acquire()`` or
    :class:`~forcespace.pipeline.PipelineError` naming the pipeline that holds it. A context
    manager: leaving the ``with`` block releases it."""

    def __init__(self, out_dir):
        self.path = Path(out_dir) / LOCK_NAME
        self.fd: int | None = None

    def _read(self, fd: int) -> dict:
        try:
            text = os.pread(fd, 65536, 0).decode("utf-8", "replace")
            return json.loads(text) if text.strip() else {}
        except (OSError, ValueError):
            return {}

    def acquire(self, log: Callable[[str], None] | None = None) -> StudyLock:
        """Take the lock (an exclusive ``flock``; where the file system has none, the owner
        recorded in the file, if it is a live process on this host, refuses) and record this
        process as its owner (PID, host, start time, command); returns ``self``. Raises
        :class:`~forcespace.pipeline.PipelineError` naming the pipeline that holds it. ``log``
        is told when a stale lock of a pipeline no longer running is replaced."""
        log = log or (lambda s: None)
        fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o644)
        try:
            owner = self._read(fd)
            if fcntl is not None:
                try:
                    fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
                    locked = True
                except BlockingIOError:
                    raise PipelineError(
                        f"{self.path.parent} is in use by another forcespace pipeline ({_owner_text(owner)}); "
                        "wait for it to end or stop it (Ctrl-C in its terminal, or kill its PID), then rerun"
                    ) from None
                except OSError as e:
                    if e.errno not in (errno.ENOLCK, errno.EOPNOTSUPP, errno.ENOSYS, errno.EINVAL):
                        raise
                    locked = False
            else:  # pragma: no cover
                locked = False
            if not locked and owner.get("host") == socket.gethostname() and _pid_running(int(owner.get("pid", -1))):
                if int(owner["pid"]) != os.getpid():
                    raise PipelineError(
                        f"{self.path.parent} is in use by another forcespace pipeline ({_owner_text(owner)}); "
                        "wait for it to end or stop it, then rerun"
                    )
            if owner.get("pid") and owner.get("pid") != os.getpid():
                log(
                    f"a stale lock of a pipeline that is no longer running was replaced ({_owner_text(owner)}); "
                    "it may have been killed: its committed stages are kept and resumed"
                )
            me = {
                "pid": os.getpid(),
                "host": socket.gethostname(),
                "started_utc": _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds"),
                "command": " ".join([Path(sys.argv[0]).name, *sys.argv[1:]]) if sys.argv else "?",
            }
            os.ftruncate(fd, 0)
            os.pwrite(fd, (json.dumps(me) + "\n").encode(), 0)
        except BaseException:
            os.close(fd)
            raise
        self.fd = fd
        return self

    def release(self) -> None:
        """Give the lock up (the owner record is cleared); nothing when it is not held."""
        if self.fd is None:
            return
        with contextlib.suppress(OSError):
            os.ftruncate(self.fd, 0)
        os.close(self.fd)  # drops the flock
        self.fd = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.release()
        return False


def wait_for_workers(out_dir, timeout_s: float = 15.0) -> None:
    """Wait until no local worker of an earlier pipeline on ``out_dir`` is alive (they hold the
    workers' lock shared); :class:`~forcespace.pipeline.PipelineError` after ``timeout_s``."""
    if fcntl is None:  # pragma: no cover
        return
    path = Path(out_dir) / WORKERS_LOCK_NAME
    fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o644)
    try:
        deadline = time.monotonic() + timeout_s
        while True:
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
                fcntl.flock(fd, fcntl.LOCK_UN)
                return
            except BlockingIOError:
                if time.monotonic() > deadline:
                    raise PipelineError(
                        f"worker processes of an earlier pipeline on {Path(out_dir)} are still running "
                        f"(they hold {path}; `fuser {path}` lists them): wait for them or kill them, then rerun"
                    ) from None
                time.sleep(0.05)
            except OSError as e:  # no flock here: nothing to wait for
                if e.errno in (errno.ENOLCK, errno.EOPNOTSUPP, errno.ENOSYS, errno.EINVAL):
                    return
                raise
    finally:
        os.close(fd)


def hold_workers_lock(out_dir) -> int | None:
    """Take the workers' lock shared (a worker process, for its whole life); returns the file
    descriptor to keep open, or None where there is no ``flock``."""
    if fcntl is None:  # pragma: no cover
        return None
    fd = os.open(Path(out_dir) / WORKERS_LOCK_NAME, os.O_RDWR | os.O_CREAT, 0o644)
    try:
        fcntl.flock(fd, fcntl.LOCK_SH)
    except OSError:
        os.close(fd)
        return None
    return fd


def remove_temporaries(out_dir) -> int:
    """Delete the ``.<name>.<random>.h5.tmp`` files of write sessions that a killed run left in
    ``out_dir`` and ``out_dir/points`` (call it holding the lock, with no worker left: no
    session can be open). Returns how many were removed."""
    n = 0
    for d in (Path(out_dir), Path(out_dir) / "points"):
        if not d.is_dir():
            continue
        for p in d.glob(".*.h5.tmp"):
            with contextlib.suppress(FileNotFoundError):
                p.unlink()
                n += 1
    return n
