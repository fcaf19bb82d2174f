"""The rollback journal of a results file updated in place (below :func:`forcespace.io.open_results`,
mode ``"a"`` on an existing file): a checkpoint writes what changed, not a copy of the whole file,
and ``kill -9`` at any moment still leaves the last complete state readable
(docs/results-file.md, "Atomic writes").

A session hands h5py an :class:`InPlaceFile` on the results file itself: bytes past the file's
original end go to the disk (HDF5 reads a file only up to the end its superblock records, so the
old file stays intact behind them), bytes below it to memory pages (copy on write). The commit
(:func:`commit`) writes the original contents of those pages to the journal
``.<name>.journal`` beside the file and fsyncs it, writes the pages in place, truncates and
fsyncs the file, and deletes the journal: the deletion is the commit point. A journal that a
killed session left is rolled back by the next open (:func:`recover`, :func:`begin`): its pages
are written back and the file is cut to its original length, which is the file as it was before
that session, byte for byte. A journal without its end record (killed while writing it) means
no byte below the original end was touched: the file is only cut back.

Locks (``flock``, released by the kernel when a process dies): the journal file is the writers'
lock, held for a whole session (a second writer of the file waits for it, so no commit is lost);
the in-place writes of a commit hold an exclusive lock on the results file itself, which HDF5
holds shared on every file it opens read-only (this package's readers take it too, and wait), so
no reader sees a half-applied commit. A commit that cannot have the file to itself (a reader
keeps it open, or the file was replaced meanwhile) writes the new state to a temporary copy and
renames it into place instead (:func:`commit_by_copy`), as every session did before.

No h5py here: plain files and locks that :mod:`forcespace.io` hands to h5py.

Length: about 520 lines, one concern — the journal's file format, its commit and roll back, and
the locks that order them; split, the argument that a kill at any moment is safe would be spread
over several files.
"""

from __future__ import annotations

import contextlib
import errno as _errno
import fcntl
import hashlib
import os
import stat
import struct
import tempfile
import time
from collections import Counter
from pathlib import Path

from . import writesession as _ws
from .writesession import SessionFile

__all__ = [
    "PAGE",
    "journal_path",
    "InPlaceFile",
    "Writer",
    "begin",
    "commit",
    "commit_by_copy",
    "abort",
    "recover",
    "discard_stale",
    "reading",
]

#: Granularity of the copy on write and of the journal's records (bytes).
PAGE = 1 << 12

_MAGIC = b"FSJRNL01"
_END = b"FSJEND01"
_HEAD = struct.Struct("<8sQQQ")  # magic, original length, device, inode of the results file
_REC = struct.Struct("<QI")  # offset, length; then the original bytes
_TAIL = struct.Struct("<8sQ16s")  # end magic, number of records, BLAKE2b of the records

#: Read-only opens of this process per file (device, inode): a commit of the same file waits for
#: none of them (it would wait for itself) but renames a copy into place.
_READERS: Counter = Counter()
#: Journals (absolute paths) of this process's open sessions: a second session of the same file
#: in this process does not wait for the first (it would wait for itself) but copies the file.
_SESSIONS: set = set()


def journal_path(path: Path) -> Path:
    """The journal of results file ``path``: ``.<name>.journal`` in the same directory."""
    path = Path(path)
    return path.with_name(f".{path.name}.journal")


def _flock(fd: int, kind: int, timeout: float) -> bool:
    """Take ``flock`` lock ``kind`` on ``fd``, waiting up to ``timeout`` seconds; False when not
    taken in time. A file system without flock (ENOLCK, EINVAL) counts as taken."""
    deadline = time.monotonic() + timeout
    delay = 0.001
    while True:
        try:
            fcntl.flock(fd, kind | fcntl.LOCK_NB)
            return True
        except OSError as e:
            if e.errno not in (_errno.EAGAIN, _errno.EWOULDBLOCK, _errno.EACCES):
                return True
        if time.monotonic() >= deadline:
            return False
        time.sleep(delay)
        delay = min(2 * delay, 0.05)


def _fsync_dir(directory: Path) -> None:
    with contextlib.suppress(OSError):
        fd = os.open(directory, os.O_RDONLY | getattr(os, "O_DIRECTORY", 0))
        try:
            os.fsync(fd)
        finally:
            os.close(fd)


def _pwrite_all(fd: int, data, offset: int) -> None:
    mv = memoryview(data).cast("B")
    done = 0
    while done < len(mv):
        done += os.pwrite(fd, mv[done:], offset + done)


def _read_all(fd: int) -> bytes:
    out, pos = bytearray(), 0
    while True:
        b = os.pread(fd, 1 << 20, pos)
        if not b:
            return bytes(out)
        out += b
        pos += len(b)


class InPlaceFile(SessionFile):
    """h5py's file object for an in-place session of a results file of ``orig`` bytes: writes
    below the original end (rounded up to a :data:`PAGE`) go to memory pages, copied from the
    disk on first touch (they reach the file only in :func:`commit`); writes past it go to the
    disk, until the disk refuses one (then to memory too, and the session fails as a
    :class:`~forcespace.writesession.SessionFile` does). Reads see the session's writes."""

    def __init__(self, fd: int, label: str, orig: int):
        super().__init__(fd, label)
        self.orig = orig
        self.cow_end = -(-orig // PAGE) * PAGE
        self.mem: dict[int, bytearray] = {}

    def _mem_page(self, k: int) -> bytearray:
        page = self.mem.get(k)
        if page is None:
            page = bytearray(self._disk(k * PAGE, PAGE).ljust(PAGE, b"\0"))
            self.mem[k] = page
        return page

    def _pread(self, offset: int, n: int) -> bytes:
        n = max(0, min(n, self.size - offset))
        end, out = offset + n, bytearray()
        while len(out) < n:
            pos = offset + len(out)
            k, o = divmod(pos, PAGE)
            page = self.mem.get(k)
            if page is not None:
                m = min(n - len(out), PAGE - o)
                out += page[o : o + m]
                continue
            j = k + 1
            while j * PAGE < end and j not in self.mem:
                j += 1
            m = min(end, j * PAGE) - pos
            out += self._disk(pos, m).ljust(m, b"\0")
        return bytes(out)

    def write(self, data) -> int:
        mv = memoryview(data).cast("B")
        done, n = 0, len(mv)
        while done < n:
            pos = self.pos + done
            k, o = divmod(pos, PAGE)
            if pos < self.cow_end or self.error is not None:
                m = min(n - done, PAGE - o)
                self._mem_page(k)[o : o + m] = mv[done : done + m]
                done += m
                continue
            try:
                done += os.pwrite(self.fd, mv[done:], pos)
            except OSError as e:
                self.error = e
        self.pos += n
        self.size = max(self.size, self.pos)
        return n

    def truncate(self, size: int | None = None) -> int:
        size = self.pos if size is None else size
        if size >= self.cow_end and self.error is None:
            try:
                os.ftruncate(self.fd, size)
            except OSError as e:
                self.error = e
        self.size = size
        return size


class Writer:
    """One in-place session of results file ``path``: the journal's descriptor ``jfd`` (the
    writers' lock), the file's ``fd``, its original length ``orig`` and identity ``dev``,
    ``ino``."""

    def __init__(self, path: Path, jfd: int, fd: int, orig: int, dev: int, ino: int):
        self.path, self.jfd, self.fd, self.orig, self.dev, self.ino = path, jfd, fd, orig, dev, ino
        self.journal = journal_path(path)
        self.directory = path.parent if str(path.parent) else Path(".")
        self.closed = False
        _SESSIONS.add(os.path.abspath(self.journal))

    def close(self, *, keep_journal: bool = False) -> None:
        """Delete the journal (unless ``keep_journal``: a roll-back is still owed) and release
        the locks (once; later calls do nothing)."""
        if self.closed:
            return
        self.closed = True
        _SESSIONS.discard(os.path.abspath(self.journal))
        if not keep_journal:
            with contextlib.suppress(OSError):
                os.unlink(self.journal)
        for fd in (self.fd, self.jfd):
            with contextlib.suppress(OSError):
                os.close(fd)


def _records(data: bytes) -> list[tuple[int, bytes]] | None:
    """The (offset, original bytes) records of a journal's contents, or None when its end
    record is missing or does not match (the session was killed before it finished the journal,
    so before any byte below the original end was written)."""
    pos, recs, h = _HEAD.size, [], hashlib.blake2b(digest_size=16)
    while pos + 8 <= len(data):
        if data[pos : pos + 8] == _END:
            if pos + _TAIL.size > len(data):
                return None
            _, count, digest = _TAIL.unpack_from(data, pos)
            return recs if count == len(recs) and digest == h.digest() else None
        if pos + _REC.size > len(data):
            return None
        off, n = _REC.unpack_from(data, pos)
        body = data[pos + _REC.size : pos + _REC.size + n]
        if len(body) < n:
            return None
        h.update(data[pos : pos + _REC.size + n])
        recs.append((off, body))
        pos += _REC.size + n
    return None


def _roll_back(path: Path, jfd: int) -> None:
    """Undo the session a journal (open, locked, on ``jfd``) records: its original pages back,
    the file cut to its original length, fsync'ed. Nothing when it has no header or belongs to
    another file (the results file was replaced since)."""
    data = _read_all(jfd)
    if len(data) < _HEAD.size:
        return
    magic, orig, dev, ino = _HEAD.unpack_from(data)
    try:
        st = os.stat(path)
    except FileNotFoundError:
        return
    if magic != _MAGIC or (st.st_dev, st.st_ino) != (dev, ino):
        return
    fd = os.open(path, os.O_RDWR)
    try:
        _flock(fd, fcntl.LOCK_EX, 30.0)  # readers of a torn file let go of it (reading())
        for off, body in _records(data) or ():
            _pwrite_all(fd, body, off)
        if os.fstat(fd).st_size != orig:
            os.ftruncate(fd, orig)
        os.fsync(fd)
    finally:
        os.close(fd)


def _lock_journal(jpath: Path, timeout: float) -> int | None:
    """Open (creating it) and lock the journal ``jpath``, waiting up to ``timeout`` s for another
    writer; the descriptor, or None when not locked in time."""
    deadline = time.monotonic() + timeout
    while True:
        jfd = os.open(jpath, os.O_RDWR | os.O_CREAT, 0o644)
        try:
            if not _flock(jfd, fcntl.LOCK_EX, max(0.0, deadline - time.monotonic())):
                os.close(jfd)
                return None
            try:
                same = os.stat(jpath).st_ino == os.fstat(jfd).st_ino
            except FileNotFoundError:
                same = False
            if same:  # not a journal its writer deleted while we waited
                return jfd
        except BaseException:
            os.close(jfd)
            raise
        os.close(jfd)


def begin(path: Path, timeout: float) -> Writer | None:
    """Start an in-place session of the existing results file ``path``: take the writers' lock
    (waiting up to ``timeout`` s for another writer's session), roll back what a killed session
    left, open the file and write the journal's header. None when another writer kept the lock
    (the caller copies the file instead). ``OSError`` when the journal or the file cannot be
    opened for writing (a read-only directory or file), nothing left behind."""
    jpath = journal_path(path)
    if os.path.abspath(jpath) in _SESSIONS:
        return None
    jfd = _lock_journal(jpath, timeout)
    if jfd is None:
        return None
    fd, stale = None, False
    try:
        if os.fstat(jfd).st_size:
            stale = True
            _roll_back(path, jfd)
            stale = False
        fd = os.open(path, os.O_RDWR)
        st = os.fstat(fd)
        os.ftruncate(jfd, 0)
        _pwrite_all(jfd, _HEAD.pack(_MAGIC, st.st_size, st.st_dev, st.st_ino), 0)
    except BaseException:
        if fd is not None:
            os.close(fd)
        if not stale:
            with contextlib.suppress(OSError):
                os.unlink(jpath)
        os.close(jfd)
        raise
    return Writer(path, jfd, fd, st.st_size, st.st_dev, st.st_ino)


def _owned(w: Writer, lock_timeout: float) -> bool:
    """Whether the commit may write the file in place: it is still the file at ``w.path``, no
    reader of this process holds it, and no other reader does within ``lock_timeout`` s (then
    it is locked exclusively until the session's descriptor closes)."""
    try:
        st = os.stat(w.path)
    except OSError:
        return False
    if (st.st_dev, st.st_ino) != (w.dev, w.ino) or _READERS[(w.dev, w.ino)]:
        return False
    return _flock(w.fd, fcntl.LOCK_EX, lock_timeout)


def commit(w: Writer, handle: InPlaceFile, lock_timeout: float = 10.0) -> bool:
    """Commit an in-place session whose h5py file is closed: journal the original pages, write
    the session's pages in place, truncate, fsync, delete the journal. False (nothing done) when
    the file cannot be had alone (:func:`_owned`): the caller commits by copy. An error after
    the journal is complete restores the file from it; if even that fails, the journal is kept
    for the next open to roll back."""
    if not _owned(w, lock_timeout):
        return False
    final = handle.size
    pages = {k for k in handle.mem if k * PAGE < w.orig}
    if final < w.orig:
        pages |= set(range(final // PAGE, -(-w.orig // PAGE)))
    originals = [(k * PAGE, handle._disk(k * PAGE, min(PAGE, w.orig - k * PAGE))) for k in sorted(pages)]
    body = b"".join(_REC.pack(off, len(b)) + b for off, b in originals)
    _pwrite_all(
        w.jfd, body + _TAIL.pack(_END, len(originals), hashlib.blake2b(body, digest_size=16).digest()), _HEAD.size
    )
    os.fsync(w.jfd)
    _fsync_dir(w.directory)  # the journal is on the disk before the first byte in place
    try:
        for k in sorted(handle.mem):
            off = k * PAGE
            if off < final:
                _pwrite_all(w.fd, handle.mem[k][: min(PAGE, final - off)], off)
        if os.fstat(w.fd).st_size != final:
            os.ftruncate(w.fd, final)
        os.fsync(w.fd)
    except BaseException:
        try:
            for off, b in originals:
                _pwrite_all(w.fd, b, off)
            os.ftruncate(w.fd, w.orig)
            os.fsync(w.fd)
        except BaseException:
            w.close(keep_journal=True)
            raise
        w.close()
        raise
    w.close()  # the commit point: the journal is gone
    _fsync_dir(w.directory)
    return True


def commit_by_copy(w: Writer, handle: InPlaceFile) -> None:
    """Commit a session that could not write in place: the file as the session left it is
    written to a temporary file beside it, fsync'ed and renamed over ``w.path`` (its readers
    keep the old one); the old file is cut back to its length and the journal deleted. On an
    error the temporary file is removed, the old file left as it was."""
    fd, tmp = tempfile.mkstemp(prefix=f".{w.path.name}.", suffix=".h5.tmp", dir=w.directory)
    try:
        try:
            os.fchmod(fd, stat.S_IMODE(os.fstat(w.fd).st_mode))
            for off in range(0, handle.size, 1 << 20):
                _pwrite_all(fd, handle._pread(off, 1 << 20), off)
            os.fsync(fd)
        finally:
            os.close(fd)
        os.replace(tmp, w.path)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        abort(w)
        raise
    _fsync_dir(w.directory)
    abort(w)


def abort(w: Writer) -> None:
    """End a session without committing it: the file cut back to its original length (nothing
    below it was written), the journal deleted; kept when the cut fails (the next open rolls
    the session back)."""
    if w.closed:
        return
    try:
        if os.fstat(w.fd).st_size != w.orig:
            os.ftruncate(w.fd, w.orig)
    except OSError:
        w.close(keep_journal=True)
        return
    w.close()


def recover(path: Path) -> None:
    """Roll back what a killed session left in ``path`` (a journal no writer holds); nothing
    when there is no journal or its session is alive (a live session's file is the last
    committed one outside its commit, which readers wait out). ``OSError`` when the journal is
    there but cannot be rolled back here (a read-only directory)."""
    jpath = journal_path(path)
    if not os.path.lexists(jpath):
        return
    try:
        jfd = os.open(jpath, os.O_RDWR)
    except FileNotFoundError:
        return
    try:
        if not _flock(jfd, fcntl.LOCK_EX, 0.0):
            return
        try:
            if os.stat(jpath).st_ino != os.fstat(jfd).st_ino:
                return
        except FileNotFoundError:
            return
        _roll_back(path, jfd)
        os.unlink(jpath)
        _fsync_dir(jpath.parent if str(jpath.parent) else Path("."))
    finally:
        os.close(jfd)


def discard_stale(path: Path) -> None:
    """Delete a journal that a killed session left for the file that ``path`` named before a
    new file was renamed into its place (it would otherwise wait for a file of the same inode
    number); a live session's journal is left alone."""
    jpath = journal_path(path)
    if not os.path.lexists(jpath):
        return
    try:
        jfd = os.open(jpath, os.O_RDWR)
    except OSError:
        return
    try:
        if _flock(jfd, fcntl.LOCK_EX, 0.0) and os.stat(jpath).st_ino == os.fstat(jfd).st_ino:
            os.unlink(jpath)
    except OSError:
        pass
    finally:
        os.close(jfd)


def _torn(path: Path) -> bool:
    """Whether ``path`` may be half rewritten: a complete journal of it is there, while no
    commit holds the file (a killed commit's, or one being rolled back)."""
    jpath = journal_path(path)
    if not os.path.lexists(jpath):
        return False
    try:
        with open(jpath, "rb") as fh:
            data = fh.read()
        st = os.stat(path)
    except OSError:
        return False
    if len(data) < _HEAD.size:
        return False
    magic, _, dev, ino = _HEAD.unpack_from(data)
    return magic == _MAGIC and (st.st_dev, st.st_ino) == (dev, ino) and _records(data) is not None


@contextlib.contextmanager
def reading(path: Path, timeout: float = 30.0):
    """Hold a shared lock on results file ``path`` while it is read: an in-place commit waits
    for it, and it for a commit under way (up to ``timeout`` s; then the read goes on and HDF5's
    own lock refuses a file being committed). A file a killed commit left half rewritten is
    rolled back first (or its roll back waited for)."""
    deadline = time.monotonic() + timeout
    while True:
        try:
            fd = os.open(path, os.O_RDONLY)
        except OSError:
            yield
            return
        _flock(fd, fcntl.LOCK_SH, max(0.0, deadline - time.monotonic()))
        if not _torn(path) or time.monotonic() >= deadline:
            break
        os.close(fd)
        with contextlib.suppress(OSError):
            recover(path)
        time.sleep(0.01)
    try:
        st = os.fstat(fd)
        key = (st.st_dev, st.st_ino)
        _READERS[key] += 1
        try:
            yield
        finally:
            _READERS[key] -= 1
            if _READERS[key] <= 0:
                del _READERS[key]
    finally:
        os.close(fd)


# Signals arriving in these calls are held until they return, as in the session file's own
# (forcespace.writesession.SignalGuard): an interrupted commit is safe (the journal), but whole.
_ws.CALLBACK_CODES = _ws.CALLBACK_CODES | frozenset(
    f.__code__
    for f in (*(v for v in vars(InPlaceFile).values() if hasattr(v, "__code__")), commit, commit_by_copy, _pwrite_all)
)
