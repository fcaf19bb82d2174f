"""The write session of a results file, below :func:`forcespace.io.open_results`: what keeps a
failed write or a Ctrl-C from reaching HDF5 (docs/reliability.md).

* :class:`SessionFile` — the temporary file of a session as h5py's file object: writes go to the
  disk until it refuses one (no space, quota, file size limit, an I/O error), then to memory, so
  that HDF5 never sees a failed write. After one, HDF5 1.14 cannot close the file and the
  process crashes (a segfault in the next flush or at exit); instead the session ends with
  :class:`ResultsWriteError` and the file is deleted.
* :class:`SignalGuard` — Ctrl-C and SIGTERM held while HDF5 is calling that object.
* :func:`interrupted` — a ``KeyboardInterrupt`` that h5py reported as another error.
* :func:`check_writable` — a target checked before a long run.

No h5py here: these are plain file and signal objects that :mod:`forcespace.io` hands to h5py.
"""

from __future__ import annotations

import contextlib
import errno as _errno
import os
import shutil
import tempfile
from pathlib import Path

from .errors import ForcespaceError

__all__ = [
    "ResultsWriteError",
    "SessionFile",
    "SignalGuard",
    "interrupted",
    "write_error",
    "missing_directory",
    "check_writable",
    "check_output_directory",
    "empty_path",
    "note_failed_write",
    "failed_write",
    "clear_failed_write",
]


class ResultsWriteError(ForcespaceError, OSError):
    """A results file that could not be written: a full disk (or quota, or file size limit), a
    read-only or missing directory, an I/O error. The message names the file and says that it
    was left as it was. A :class:`~forcespace.errors.ForcespaceError` and an ``OSError``."""


class SessionFile:
    """The temporary file of a write session, handed to h5py as its file object.

    Writes go to the disk until the disk refuses one (no space, quota, file size limit, an I/O
    error); from then on they go to memory pages, so that HDF5 never sees a failed write: after
    one, HDF5 1.14 cannot close the file and the process crashes (a segfault in the next flush
    or at exit). :func:`forcespace.io.open_results` then raises :class:`ResultsWriteError` and deletes the
    file. ``repr`` is the target's path: h5py names the file by it (``File.filename``), so
    messages name the results file, not the temporary one."""

    _PAGE = 1 << 16

    def __init__(self, fd: int, label: str):
        self.fd = fd
        self.label = label
        self.pos = 0
        self.size = os.fstat(fd).st_size
        self.error: OSError | None = None
        self.pages: dict[int, bytearray] | None = None

    def __repr__(self) -> str:
        return self.label

    def seek(self, offset: int, whence: int = 0) -> int:
        self.pos = offset if whence == 0 else self.pos + offset if whence == 1 else self.size + offset
        return self.pos

    def tell(self) -> int:
        return self.pos

    def _disk(self, offset: int, n: int) -> bytes:
        out = bytearray()
        while len(out) < n:
            b = os.pread(self.fd, n - len(out), offset + len(out))
            if not b:
                break
            out += b
        return bytes(out)

    def _page(self, k: int) -> bytearray:
        page = self.pages.get(k)
        if page is None:
            page = bytearray(self._disk(k * self._PAGE, self._PAGE).ljust(self._PAGE, b"\0"))
            self.pages[k] = page
        return page

    def _pread(self, offset: int, n: int) -> bytes:
        n = max(0, min(n, self.size - offset))
        if self.pages is None:
            return self._disk(offset, n)
        out = bytearray()
        while len(out) < n:
            k, o = divmod(offset + len(out), self._PAGE)
            m = min(n - len(out), self._PAGE - o)
            page = self.pages.get(k)
            out += page[o : o + m] if page is not None else self._disk(offset + len(out), m).ljust(m, b"\0")
        return bytes(out)

    def read(self, n: int = -1) -> bytes:
        b = self._pread(self.pos, self.size - self.pos if n is None or n < 0 else n)
        self.pos += len(b)
        return b

    def readinto(self, buf) -> int:
        b = self._pread(self.pos, len(buf))
        memoryview(buf).cast("B")[: len(b)] = b
        self.pos += len(b)
        return len(b)

    def write(self, data) -> int:
        mv = memoryview(data).cast("B")
        if self.pages is None:
            try:
                done = 0
                while done < len(mv):
                    done += os.pwrite(self.fd, mv[done:], self.pos + done)
            except OSError as e:
                self.error = e
                self.pages = {}
        if self.pages is not None:
            done = 0
            while done < len(mv):
                k, o = divmod(self.pos + done, self._PAGE)
                m = min(len(mv) - done, self._PAGE - o)
                self._page(k)[o : o + m] = mv[done : done + m]
                done += m
        self.pos += len(mv)
        self.size = max(self.size, self.pos)
        return len(mv)

    def truncate(self, size: int | None = None) -> int:
        size = self.pos if size is None else size
        if self.pages is None:
            try:
                os.ftruncate(self.fd, size)
            except OSError as e:
                self.error = e
                self.pages = {}
        self.size = size
        return size

    def flush(self) -> None:
        pass


#: Code objects of the calls HDF5 makes into a session file (see :class:`SignalGuard`).
CALLBACK_CODES = frozenset(v.__code__ for v in vars(SessionFile).values() if hasattr(v, "__code__"))


class SignalGuard:
    """Ctrl-C (SIGINT) and SIGTERM during a write session, in the main thread: a signal that
    arrives while HDF5 is calling the session file (its read, write, seek, … methods: Python
    code, where signal handlers run) is held until HDF5 has returned — raised inside the call
    it would reach HDF5 as a failed I/O, which HDF5 cannot recover from — and then handled by
    the handler installed before (``KeyboardInterrupt`` by default): a timer re-raises it every
    20 ms until it lands outside those calls, or the session ends."""

    _SIGNALS = ("SIGINT", "SIGTERM")
    _RETRY_S = 0.02

    def __init__(self):
        import signal
        import threading

        self.old: dict = {}
        self.pending: set = set()
        self.lock = threading.Lock()
        self.timer = None
        self.active = False
        if threading.current_thread() is not threading.main_thread():
            return
        for name in self._SIGNALS:
            sig = getattr(signal, name)
            old = signal.getsignal(sig)
            if old is None:  # installed outside Python: leave it
                continue
            self.old[sig] = old
            signal.signal(sig, self._handler)
        self.active = bool(self.old)

    def _handler(self, signum, frame):
        import signal
        import threading

        f = frame
        while f is not None:
            if f.f_code in CALLBACK_CODES:
                with self.lock:
                    self.pending.add(signum)
                    if self.active and (self.timer is None or not self.timer.is_alive()):
                        self.timer = threading.Timer(self._RETRY_S, self._retry)
                        self.timer.daemon = True
                        self.timer.start()
                return
            f = f.f_back
        self.pending.discard(signum)
        old = self.old.get(signum)
        if callable(old):
            old(signum, frame)
        elif old == signal.SIG_DFL:  # the default action (SIGTERM: terminate)
            signal.signal(signum, signal.SIG_DFL)
            signal.raise_signal(signum)

    def _retry(self):
        import signal

        with self.lock:
            if not self.active:
                return
            pending = list(self.pending)
        for sig in pending:
            signal.raise_signal(sig)

    def release(self) -> None:
        """Put the handlers back; a signal still held is raised again for them."""
        import signal

        with self.lock:
            if not self.active:
                return
            self.active = False
            if self.timer is not None:
                self.timer.cancel()
        for sig, h in self.old.items():
            signal.signal(sig, h)
        pending, self.pending = self.pending, set()
        for sig in pending:
            signal.raise_signal(sig)


def interrupted(e: BaseException) -> bool:
    """Whether ``e`` is a ``KeyboardInterrupt`` raised inside one of h5py's own callbacks (an
    attribute or object iteration), which h5py reports as another error (``SystemError``)."""
    seen = 0
    while e is not None and seen < 8:
        if isinstance(e, KeyboardInterrupt):
            return True
        e = e.__cause__ or e.__context__
        seen += 1
    return False


def write_error(path: Path, directory: Path, e: OSError, existed: bool) -> ResultsWriteError:
    """The one-line error of a failed write session (the target is left as it was)."""
    what = e.strerror or str(e)
    if e.errno in (_errno.ENOSPC, _errno.EDQUOT):
        with contextlib.suppress(OSError):
            what += f" ({shutil.disk_usage(directory).free / 1024:.0f} KiB free in {directory})"
    elif e.errno == _errno.EFBIG:
        what += " (the file size limit, ulimit -f, was reached)"
    kept = "left unchanged" if existed else "not created"
    err = ResultsWriteError(f"{path}: cannot write: {what}; {path} was {kept}")
    err.errno = e.errno
    return err


def missing_directory(path: Path, directory: Path) -> ResultsWriteError:
    """The one-line error for a target whose directory is not a usable directory: absent, or a
    file (or anything else) in its place."""
    above = next((d for d in (directory, *directory.parents) if d.exists() or d.is_symlink()), None)
    if above is not None and not above.is_dir():
        what = f"{above} is a file, not a directory" if above.is_file() else f"{above} is not a directory"
    else:
        what = f"directory {directory} does not exist"
    return ResultsWriteError(f"{path}: cannot write: {what}")


def empty_path(path) -> bool:
    """Whether ``path`` is the empty string: ``Path("")`` is ``.``, the current directory, so an
    empty ``--out ""`` read as "``.``: not a regular file" (a pipeline ran in the current
    directory); callers refuse it, saying that it is empty."""
    return not isinstance(path, bool) and isinstance(path, (str, bytes, os.PathLike)) and os.fspath(path) in ("", b"")


def check_writable(path) -> None:
    """Refuse, before any work, a results file that could not be written: its directory must
    exist and take a new file (one is created and removed, so a read-only mount is found as well
    as a missing permission). Raises :class:`ResultsWriteError` naming the file."""
    if empty_path(path):
        raise ResultsWriteError("cannot write '': the path of the results file is empty (name a file, e.g. run.h5)")
    path = Path(os.fspath(path))
    directory = path.parent if str(path.parent) else Path(".")
    if not directory.is_dir():
        raise missing_directory(path, directory)
    if path.exists() and not path.is_file():
        raise ResultsWriteError(f"{path}: cannot write: not a regular file")
    try:
        fd, probe = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".h5.tmp", dir=directory)
    except OSError as e:
        raise ResultsWriteError(f"{path}: cannot write into {directory}: {e.strerror or e}") from None
    os.close(fd)
    os.unlink(probe)


def check_output_directory(path, *, dirs: tuple = (), files: tuple = ()) -> Path:
    """Refuse, before anything is created, an output directory that could not be used, with one
    line naming the path and the problem in words (not ``[Errno 17] File exists``): an empty
    path; a file (or anything else) in the place of the directory or of a directory above it;
    the deepest existing directory not taking a new entry (a read-only mount, a missing
    permission: a file is created and removed in it); one of ``dirs`` (directories the run
    creates inside it) or ``files`` there as something else. Returns the path; raises
    :class:`ResultsWriteError`. Nothing is left behind."""
    if empty_path(path):
        raise ResultsWriteError("cannot use '' as the output directory: the path is empty (name a directory, e.g. out)")
    out = Path(os.fspath(path))
    deepest = Path(".")
    try:
        for d in (out, *out.parents):
            if d.exists() or d.is_symlink():
                if not d.is_dir():
                    kind = "a file" if d.is_file() else ("a broken link" if not d.exists() else "not a directory")
                    where = "" if d == out else f" (above {out})"
                    raise ResultsWriteError(
                        f"cannot use {out} as the output directory: {d}{where} is {kind}, not a directory"
                    )
                deepest = d
                break
    except ResultsWriteError:
        raise
    except OSError as e:  # a directory above that cannot be searched
        raise ResultsWriteError(f"cannot use {out} as the output directory: {e.strerror or e}: {e.filename}") from None
    try:
        fd, probe = tempfile.mkstemp(prefix=".forcespace-probe.", dir=deepest)
    except OSError as e:
        what = "it" if deepest == out else f"{deepest}, where it would be created"
        raise ResultsWriteError(
            f"cannot use {out} as the output directory: cannot write into {what}: {e.strerror or e}"
        ) from None
    os.close(fd)
    os.unlink(probe)
    if deepest == out:
        for name in dirs:
            p = out / name
            if (p.exists() or p.is_symlink()) and not p.is_dir():
                raise ResultsWriteError(
                    f"cannot use {out} as the output directory: {p} is {'a file' if p.is_file() else 'in the way'}, "
                    "where a directory goes; move it away"
                )
        for name in files:
            p = out / name
            if p.exists() and not p.is_file():
                raise ResultsWriteError(
                    f"cannot use {out} as the output directory: {p} is {'a directory' if p.is_dir() else 'not a regular file'}, "
                    "where a file goes; move it away"
                )
    return out


# A run stopped by a failed write: its record ------------------------------------------------
#
# A run whose commit the disk refused leaves its results file as it was, so the file's last
# commit is a mid-run checkpoint (``running_process = {pid, host}``), exactly as a SIGKILL leaves
# it: from the file alone ``forcespace info`` called both "killed". Nothing more can go into the
# file (a commit needs a copy of it), but the failed session has freed its temporary file, so a
# line of JSON beside it fits: ``.<name>.write-failed.json``, written once the session is rolled
# back (best effort: none if even that fails) and removed by the next commit that succeeds.


def _failed_write_path(path) -> Path:
    path = Path(os.fspath(path))
    return path.with_name(f".{path.name}.write-failed.json")


def note_failed_write(path, error: OSError, **details) -> None:
    """Record beside results file ``path`` that this process stopped because a write to it
    failed (``error``: the :class:`ResultsWriteError`; ``details``: e.g. the strain): its PID
    and host, the errno, the reason in words, the time. Best effort: never raises."""
    import json
    import socket
    import time

    rec = {
        "pid": os.getpid(),
        "host": socket.gethostname(),
        "errno": getattr(error, "errno", None),
        "reason": os.strerror(error.errno) if getattr(error, "errno", None) else str(error),
        "time_utc": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
        **details,
    }
    with contextlib.suppress(OSError, TypeError, ValueError):
        _failed_write_path(path).write_text(json.dumps(rec) + "\n", encoding="utf-8")


def failed_write(path) -> dict | None:
    """The record of :func:`note_failed_write` beside ``path`` (None: none, or unreadable)."""
    import json

    try:
        rec = json.loads(_failed_write_path(path).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    return rec if isinstance(rec, dict) and "pid" in rec else None


def clear_failed_write(path) -> None:
    """Remove the record of a failed write beside ``path`` (a commit to it succeeded)."""
    with contextlib.suppress(OSError):
        _failed_write_path(path).unlink()
