"""HDF5 primitives of the results file: attributes, arrays, tables, points, provenance, atomic
writes and the schema version. The layout is in ``docs/results-file.md``; the records of each
stage (snapshots, tilings, g2, fits, …) are written and read by :mod:`forcespace.store`, one
module per group, on top of these primitives. In short::

    /                               attrs: schema_version, file_kind, package_version, created_utc,
                                           hostname, python/numpy/h5py/hdf5 versions
    provenance/NNNN                 one group per run: params, seeds (JSON), time_utc, ...
    points/phi=0.7800_sigma=10      one group per (φ, σ) point, attrs phi (1), stress (σ0)
        simulation/                 timeseries (table), summary, snapshots/NNNN, checkpoint
        tiling/NNNN  g2/  fit/  potential/  montecarlo/  theory/
    rheology/                       study-level results

Every dataset carries a ``units`` attribute (``"1"`` for dimensionless); the unit strings of the
shared conventions (``docs/conventions.md``) are in :data:`UNITS`.

Writes are atomic: :func:`open_results` in mode ``"w"`` (or ``"a"`` on a missing file) works on
a temporary file in the same directory and renames it over the target only when the ``with``
block exits cleanly; mode ``"a"`` on an existing file updates it in place under a rollback
journal (:mod:`forcespace.journal`: the original bytes of every page it overwrites are saved and
fsync'ed first, a later open rolls a killed session back), so a checkpoint writes what changed,
not a copy of the file, and a crash, ``kill -9`` or Ctrl-C never leaves a half-written file.
Concurrent writers of one file take turns (the journal is their lock), so no commit is lost;
readers never see a commit half applied. Which writer may replace a point's data:
:mod:`forcespace.store.lineage`.

Files of an older schema version are refused with the command that upgrades them
(``forcespace migrate FILE``, :func:`forcespace.store.migrate`); newer ones are refused.

Length: about 900 lines, one concern — the on-disk primitives every record relies on (atomic
writes and refusals, typed attributes, arrays with units and checksums, tables, points,
provenance); splitting them would scatter the rules of the format.
"""

from __future__ import annotations

import contextlib
import datetime as _dt
import hashlib
import json
import os
import platform
import re
import shutil
import socket
import sys
import tempfile
from collections.abc import Iterator, Mapping
from pathlib import Path

import h5py
import numpy as np

from . import journal
from .deprecation import moved
from .errors import ParameterError
from .writesession import (  # ResultsWriteError and check_writable are io's API too
    ResultsWriteError,  # noqa: F401
    SessionFile,
    SignalGuard,
    empty_path,
    interrupted,
    missing_directory,
    write_error,
)
from .writesession import check_writable as check_writable

__all__ = [
    "SCHEMA_VERSION",
    "FILE_KIND",
    "UNITS",
    "POINT_STAGES",
    "STUDY_STAGES",
    "ResultsFileError",
    "open_results",
    "schema_version",
    "write_attrs",
    "read_attrs",
    "read_attr",
    "to_json",
    "write_provenance",
    "read_provenance",
    "point_name",
    "point_group",
    "list_points",
    "copy_points",
    "stage_group",
    "write_array",
    "read_array",
    "write_table",
    "append_table",
    "read_table",
    "read_table_units",
    "next_record_name",
    "record_kind",
]

#: Version of the layout described in docs/results-file.md. Older files are refused with the
#: command that migrates them (``forcespace migrate``); newer ones are refused. Version 2: the
#: pipeline's status attribute is a JSON attribute like every other (``json:`` prefix), and
#: ``theory/`` has one layout (``mu_grid``, ``free_energy``, …).
SCHEMA_VERSION = 2

#: Value of the root attribute ``file_kind`` that marks a forcespace results file.
FILE_KIND = "forcespace-results"

#: Unit strings used in the file (docs/conventions.md). Lengths in the small radius ``a``, forces
#: in ``F0``, velocities in ``F0/(6πη0a)``, time in ``6πη0a²/F0``, stresses in ``σ0``.
UNITS = {
    "dimensionless": "1",
    "length": "a",
    "force": "F0",
    "velocity": "F0/(6*pi*eta0*a)",
    "angular_velocity": "F0/(6*pi*eta0*a^2)",
    "rate": "F0/(6*pi*eta0*a^2)",
    "time": "6*pi*eta0*a^2/F0",
    "stress": "sigma0",
    "viscosity": "eta0",
    "height": "<|f|>",
}

#: Stage groups under a point (docs/results-file.md has one section per stage).
POINT_STAGES = ("simulation", "tiling", "g2", "fit", "potential", "montecarlo", "theory")
#: Study-level groups at the root.
STUDY_STAGES = ("verdict", "rheology")

_JSON_PREFIX = "json:"
_POINT_RE = re.compile(r"^phi=([0-9.]+)_sigma=(.+)$")


class ResultsFileError(ParameterError):
    """A results file that cannot be used: missing, not HDF5, truncated or corrupt, of another
    schema version, or holding a record that breaks the schema. The message names the file.
    A :class:`~forcespace.errors.ParameterError` (so a ``ValueError``)."""


# --------------------------------------------------------------------------------------------
# JSON-able attributes
# --------------------------------------------------------------------------------------------


def _json_default(obj):
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, (Path, os.PathLike)):
        return os.fspath(obj)
    if isinstance(obj, (set, frozenset)):
        return sorted(obj)
    raise TypeError(f"{type(obj).__name__} is not JSON serialisable")


def _dumps(value) -> str:
    return json.dumps(value, default=_json_default, sort_keys=True)


def _encode_attr(key: str, value):
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        return float(value)
    if isinstance(value, str):
        # JSON-escape what a plain HDF5 string cannot hold or would read back as JSON
        return _JSON_PREFIX + _dumps(value) if value.startswith(_JSON_PREFIX) or "\x00" in value else value
    if isinstance(value, np.ndarray) and value.dtype.kind in "biuf":
        return value
    try:
        return _JSON_PREFIX + _dumps(value)
    except (TypeError, ValueError) as e:
        raise ParameterError(
            f"attribute {key!r}: value of type {type(value).__name__} cannot be stored ({e})"
        ) from None


def _decode_attr(value):
    if isinstance(value, bytes):
        value = value.decode("utf-8")
    if isinstance(value, str):
        return json.loads(value[len(_JSON_PREFIX) :]) if value.startswith(_JSON_PREFIX) else value
    if isinstance(value, np.generic):
        return value.item()
    return value


def write_attrs(group: h5py.Group | h5py.Dataset, mapping: Mapping) -> None:
    """Store ``mapping`` as attributes of ``group`` (or a dataset).

    Numbers, booleans, strings and numeric numpy arrays are stored natively; anything else
    (dicts, lists, tuples, None, nested values) as JSON text, decoded again by :func:`read_attrs`
    (tuples come back as lists). Existing attributes of the same name are replaced.
    """
    for key, value in mapping.items():
        if not isinstance(key, str) or not key:
            raise ParameterError(f"attribute names must be non-empty strings, got {key!r}")
        group.attrs[key] = _encode_attr(key, value)


def read_attrs(group: h5py.Group | h5py.Dataset) -> dict:
    """All attributes of ``group`` as Python values (JSON ones decoded, numpy scalars unboxed)."""
    return {k: _decode_attr(v) for k, v in group.attrs.items()}


def read_attr(group: h5py.Group | h5py.Dataset, name: str, default=None):
    """The attribute ``name`` of ``group`` (an h5py group or dataset) as :func:`read_attrs`
    decodes it, or ``default`` when absent."""
    return _decode_attr(group.attrs[name]) if name in group.attrs else default


def to_json(value) -> str:
    """``value`` as the JSON text the attributes use (sorted keys; numpy values as Python's)."""
    return _dumps(value)


# --------------------------------------------------------------------------------------------
# Opening files
# --------------------------------------------------------------------------------------------


def _utc_now() -> str:
    return _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds")


def _package_version() -> str:
    from . import __version__

    return __version__


def _file_provenance() -> dict:
    return {
        "file_kind": FILE_KIND,
        "schema_version": SCHEMA_VERSION,
        "package_version": _package_version(),
        "created_utc": _utc_now(),
        "hostname": socket.gethostname(),
        "platform": platform.platform(),
        "python_version": sys.version.split()[0],
        "numpy_version": np.__version__,
        "h5py_version": h5py.version.version,
        "hdf5_version": h5py.version.hdf5_version,
    }


#: Files this process has checked (or written) whole: resolved path → ((inode, size, mtime_ns,
#: ctime_ns), schema versions accepted, BLAKE2 digest of the bytes or None, whether this process
#: committed them). Opening one again whose identity and bytes are unchanged skips the walk over
#: every object header (:func:`_walk_metadata`: seconds for a study file of 35 points, which the
#: pipeline opens once per point and per merge; hashing its bytes takes a few hundredths of
#: that); any change walks it again. A writer (mode ``"a"``) re-opening a file it committed
#: itself trusts its identity without hashing it (a run's checkpoints: hashing the whole file at
#: each would make the run's I/O quadratic in its length); an in-place commit records no digest,
#: so the next read-only open walks the file once.
_VERIFIED: dict[str, tuple] = {}

#: How long a writer waits for another process's session of the same file before it works on a
#: copy instead (seconds; sessions are short: a checkpoint, a stage's records).
_WRITER_WAIT_S = 60.0


def _identity(path: Path) -> tuple[str, tuple] | None:
    try:
        st = os.stat(path)
    except OSError:
        return None
    return str(path.resolve()), (st.st_ino, st.st_size, st.st_mtime_ns, st.st_ctime_ns)


def _digest(path: Path) -> str | None:
    h = hashlib.blake2b(digest_size=16)
    try:
        with open(path, "rb") as fh:
            for chunk in iter(lambda: fh.read(1 << 20), b""):
                h.update(chunk)
    except OSError:
        return None
    return h.hexdigest()


def _remember_verified(path: Path, versions: tuple, ident=None, own: bool = False) -> None:
    ident = ident or _identity(path)
    if ident is None:
        return
    digest = _digest(path)
    if digest is not None and _identity(path) == ident:  # unchanged while it was hashed
        _VERIFIED[ident[0]] = (ident[1], tuple(versions), digest, own)


def _remember_committed(path: Path) -> None:
    """A file this process just committed in place (of this schema version): its identity,
    without hashing it."""
    ident = _identity(path)
    if ident is not None:
        _VERIFIED[ident[0]] = (ident[1], (SCHEMA_VERSION,), None, True)


def _remember_written(path: Path) -> None:
    """A file this process just wrote whole (renamed into place): remembered as intact when it
    is of this schema version (a writer may have set another one)."""
    try:
        with h5py.File(path, "r") as f:
            ok = schema_version(f) == SCHEMA_VERSION
    except (OSError, ResultsFileError):
        return
    if ok:
        _remember_verified(path, (SCHEMA_VERSION,), own=True)


def _known_intact(path: Path, versions: tuple, ident, own: bool = False) -> bool:
    if ident is None:
        return False
    rec = _VERIFIED.get(ident[0])
    if rec is None or rec[:2] != (ident[1], tuple(versions)):
        return False
    if own and rec[3]:  # a writer re-opening its own commit: its identity is unchanged
        return True
    return rec[2] is not None and _digest(path) == rec[2]


def _check_readable(path: Path, versions: tuple = (SCHEMA_VERSION,), own: bool = False) -> None:
    """Refuse anything that is not an intact results file of one of ``versions`` (a file this
    process checked or wrote and that has not changed since is not walked again; ``own``: a
    writer's open, which trusts the identity of a file this process committed)."""
    if not path.exists():
        raise ResultsFileError(f"{path}: no such file")
    if not path.is_file():
        raise ResultsFileError(f"{path}: not a regular file")
    ident = _identity(path)
    if _known_intact(path, versions, ident, own):
        return
    try:
        with h5py.File(path, "r") as f:
            _check_schema(f, path, versions)
            _walk_metadata(f, path)
    except ResultsFileError:
        raise
    except OSError as e:
        raise ResultsFileError(f"{path}: not a readable HDF5 file (truncated, corrupt or not HDF5): {e}") from None
    if ident is not None and _identity(path) == ident:  # unchanged while it was walked
        _remember_verified(path, versions, ident)


def schema_version(f: h5py.File) -> int:
    """The ``schema_version`` attribute of the open results file ``f`` (an ``h5py.File``), as
    an int (``ResultsFileError`` if it has none or it is not an integer)."""
    path = f.filename
    if "schema_version" not in f.attrs:
        raise ResultsFileError(f"{path}: not a forcespace results file (no 'schema_version' attribute)")
    try:
        return int(f.attrs["schema_version"])
    except (TypeError, ValueError):
        raise ResultsFileError(f"{path}: invalid schema_version {f.attrs['schema_version']!r}") from None


def _check_schema(f: h5py.File, path: Path, versions: tuple = (SCHEMA_VERSION,)) -> None:
    version = schema_version(f)
    if version in versions:
        return
    if version < SCHEMA_VERSION:
        raise ResultsFileError(
            f"{path}: schema version {version}, but this forcespace reads version {SCHEMA_VERSION}; "
            f"upgrade the file with `forcespace migrate {path}` (forcespace.store.migrate)"
        )
    raise ResultsFileError(
        f"{path}: schema version {version}, but this forcespace reads version {SCHEMA_VERSION} "
        "(written by a newer forcespace)"
    )


def _walk_metadata(f: h5py.File, path: Path) -> None:
    """Touch every object header and attribute so that a damaged file fails here, not later:
    each object reachable by hard links, once (as ``visititems`` visits them), the names of its
    attributes, a dataset's shape and type. On h5py's low-level API: the high-level walk (a
    Group or Dataset and its attribute manager built per object) took 3 s of the 3.7 s of
    ``forcespace info`` on the quick preset's study file (13,600 objects); this about a third."""
    from h5py import h5a, h5d, h5g, h5l, h5o

    def names(obj) -> None:
        if h5a.get_num_attrs(obj):
            h5a.iterate(obj, lambda name: None)

    try:
        root = f.id
        names(root)
        seen, groups = {h5o.get_info(root).addr}, [root]
        while groups:
            group, hard = groups.pop(), []

            def keep(name, info, hard=hard) -> None:
                if info.type == h5l.TYPE_HARD:  # not soft or external links (nor visititems)
                    hard.append(name)

            group.links.iterate(keep, info=True)
            for name in hard:
                obj = h5o.open(group, name)
                names(obj)
                if isinstance(obj, h5d.DatasetID):
                    obj.shape, obj.dtype  # noqa: B018 (reads the header)
                elif isinstance(obj, h5g.GroupID):
                    addr = h5o.get_info(obj).addr
                    if addr not in seen:  # a group linked twice (or into its own ancestors) is walked once
                        seen.add(addr)
                        groups.append(obj)
    except (OSError, RuntimeError, KeyError, ValueError) as e:
        raise ResultsFileError(f"{path}: corrupt HDF5 file: {e}") from None


def _fsync_path(path: str, directory: bool = False) -> None:
    flags = os.O_RDONLY | (getattr(os, "O_DIRECTORY", 0) if directory else 0)
    try:
        fd = os.open(path, flags)
    except OSError:
        if directory:  # some platforms cannot open directories; the rename is still atomic
            return
        raise
    try:
        os.fsync(fd)
    except OSError:
        if not directory:
            raise
    finally:
        os.close(fd)


@contextlib.contextmanager
def open_results(path, mode: str = "r", *, schema_versions: tuple | None = None) -> Iterator[h5py.File]:
    """Open a results file; a context manager yielding an :class:`h5py.File`.

    ``mode``: ``"r"`` read-only; ``"w"`` a new file (replacing any existing one when the block
    exits cleanly); ``"a"`` update an existing file, or create it.

    Writes are atomic. A new file (``"w"``, or ``"a"`` on a missing one) is written as a
    temporary file ``.<name>.<random>.h5.tmp`` in the same directory, flushed, fsync'ed and
    renamed over ``path`` (``os.replace``) on clean exit. ``"a"`` on an existing file updates it
    in place under the rollback journal ``.<name>.journal`` (:mod:`forcespace.journal`): on clean
    exit the original bytes of the pages it overwrites are saved and fsync'ed, the pages
    written, the file fsync'ed and the journal deleted (the commit point); a killed session is
    rolled back by the next open, byte for byte; another process's session of the file is waited
    for (then, after a minute, a copy renamed into place, as when a reader of this process holds
    the file). On any exception, ``KeyboardInterrupt`` included, ``path`` is left byte-identical
    and no temporary file or journal remains. A write the disk refuses (full disk,
    quota, file size limit, read-only directory) raises :class:`ResultsWriteError` when the block
    ends, naming ``path``, which is left as it was (HDF5 itself never sees the failed write:
    :class:`forcespace.writesession.SessionFile`); a Ctrl-C that arrives while HDF5 writes is raised when it is done
    (:class:`forcespace.writesession.SignalGuard`).

    Raises :class:`ResultsFileError` (naming the file and the reason) for a missing file in
    ``"r"`` mode, a non-HDF5, truncated or corrupt file, or a file of another schema version.
    New files get the provenance attributes of :func:`_file_provenance` (package version,
    creation time UTC, hostname, Python/numpy/h5py/HDF5 versions) and ``schema_version``.
    ``schema_versions``: the versions accepted (default: this one; the migration opens older
    files with it).
    """
    if mode not in ("r", "w", "a"):
        raise ParameterError(f"mode must be 'r', 'w' or 'a', got {mode!r}")
    versions = (SCHEMA_VERSION,) if schema_versions is None else tuple(schema_versions)
    if empty_path(path):  # Path("") is ".": it read as ".: not a regular file"
        raise (ResultsFileError if mode == "r" else ResultsWriteError)(
            "'': the path of the results file is empty (name a file, e.g. run.h5)"
        )
    path = Path(os.fspath(path))
    if mode == "r":
        try:
            _recover(path)
            with journal.reading(path):
                _check_readable(path, versions)
                with h5py.File(path, "r") as f:
                    yield f
        except Exception as e:
            if interrupted(e):
                raise KeyboardInterrupt from e
            raise
        return

    exists = path.exists()
    directory = path.parent if str(path.parent) else Path(".")
    if mode == "a" and exists:
        writer = None
        try:
            try:
                writer = journal.begin(path, _WRITER_WAIT_S)
            except OSError as e:
                _check_readable(path, versions)  # a damaged file is named as such first
                raise write_error(path, directory, e, exists) from None
            _check_readable(path, versions, own=writer is not None)
        except BaseException as e:
            if writer is not None:
                journal.abort(writer)
            if not isinstance(e, KeyboardInterrupt) and interrupted(e):
                raise KeyboardInterrupt from e
            raise
        if writer is not None:
            with _update_in_place(path, directory, writer) as f:
                yield f
            return
    if not directory.is_dir():
        raise missing_directory(path, directory)
    try:
        fd, tmp_name = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".h5.tmp", dir=directory)
    except OSError as e:
        raise write_error(path, directory, e, exists) from None
    os.close(fd)
    tmp = Path(tmp_name)
    f = None
    handle = None
    guard = SignalGuard()
    try:
        try:
            if mode == "a" and exists:  # another writer kept the file: a copy (no half-applied commit)
                with journal.reading(path):
                    shutil.copyfile(path, tmp)
                shutil.copymode(path, tmp)
            else:
                umask = os.umask(0)
                os.umask(umask)
                os.chmod(tmp, 0o666 & ~umask)
            handle = SessionFile(os.open(tmp, os.O_RDWR), str(path))
        except OSError as e:
            raise write_error(path, directory, e, exists) from None
        if mode == "a" and exists:
            f = h5py.File(handle, "r+")
        else:
            f = h5py.File(handle, "w")
            write_attrs(f, _file_provenance())
        yield f
        f.flush()
        f.close()
        f = None
        guard.release()  # HDF5 is done with the file: a signal held meanwhile is handled now
        if handle.error is not None:
            raise write_error(path, directory, handle.error, exists)
        try:
            os.fsync(handle.fd)
            os.close(handle.fd)
            handle = None
            os.replace(tmp, path)
        except OSError as e:
            raise write_error(path, directory, e, exists) from None
        _fsync_path(str(directory), directory=True)
        journal.discard_stale(path)  # a killed session's journal of the file replaced
        _remember_written(path)
    except BaseException as e:
        if f is not None:
            with contextlib.suppress(Exception):
                f.close()
        if handle is not None:
            with contextlib.suppress(OSError):
                os.close(handle.fd)
        with contextlib.suppress(FileNotFoundError):
            tmp.unlink()
        guard.release()
        if not isinstance(e, KeyboardInterrupt) and interrupted(e):
            raise KeyboardInterrupt from e
        raise


def _recover(path: Path) -> None:
    """Roll back what a killed write session left in ``path`` (:func:`forcespace.journal.recover`)."""
    try:
        journal.recover(path)
    except OSError as e:
        raise ResultsFileError(
            f"{path}: an interrupted write left {journal.journal_path(path)}, which cannot be rolled back "
            f"here ({e.strerror or e}); open the file once where it can be written"
        ) from None


@contextlib.contextmanager
def _update_in_place(path: Path, directory: Path, writer: journal.Writer) -> Iterator[h5py.File]:
    """Mode ``"a"`` on an existing file: h5py works on the file itself through a
    :class:`forcespace.journal.InPlaceFile`; a clean exit commits with the rollback journal
    (:func:`forcespace.journal.commit`; by a copy renamed into place when the file cannot be had
    alone), any exception leaves the file byte-identical (cut back to its length). Signals are
    held during the commit as during HDF5's calls."""
    handle = journal.InPlaceFile(writer.fd, str(path), writer.orig)
    guard = SignalGuard()
    f = None
    try:
        f = h5py.File(handle, "r+")
        yield f
        f.flush()
        ours = False
        with contextlib.suppress(ResultsFileError):
            ours = schema_version(f) == SCHEMA_VERSION
        f.close()
        f = None
        if handle.error is not None:
            raise write_error(path, directory, handle.error, True)
        try:
            if not journal.commit(writer, handle):
                journal.commit_by_copy(writer, handle)
        except OSError as e:
            raise write_error(path, directory, e, True) from None
        guard.release()
        if ours:
            _remember_committed(path)
    except BaseException as e:
        if f is not None:
            with contextlib.suppress(Exception):
                f.close()
        journal.abort(writer)
        guard.release()
        if not isinstance(e, KeyboardInterrupt) and interrupted(e):
            raise KeyboardInterrupt from e
        raise


# --------------------------------------------------------------------------------------------
# Provenance
# --------------------------------------------------------------------------------------------


def write_provenance(f: h5py.File, params: dict, seeds: dict, *, stage: str = "") -> h5py.Group:
    """Append one run's provenance to the open results file ``f`` (an ``h5py.File`` opened for
    writing): group ``provenance/NNNN`` with attributes ``params`` and
    ``seeds`` (JSON), ``stage`` (which part of the pipeline ran), ``time_utc``,
    ``package_version`` and ``hostname``. Returns the new group."""
    if not isinstance(params, Mapping):
        raise ParameterError(f"params must be a dict, got {type(params).__name__}")
    if not isinstance(seeds, Mapping):
        raise ParameterError(f"seeds must be a dict, got {type(seeds).__name__}")
    root = f.require_group("provenance")
    g = root.create_group(f"{len(root):04d}")
    g.attrs["params"] = _dumps(dict(params))
    g.attrs["seeds"] = _dumps(dict(seeds))
    g.attrs["stage"] = str(stage)
    g.attrs["time_utc"] = _utc_now()
    g.attrs["package_version"] = _package_version()
    g.attrs["hostname"] = socket.gethostname()
    return g


def read_provenance(f: h5py.File) -> list[dict]:
    """The runs recorded by :func:`write_provenance` in the open results file ``f``, oldest
    first (an empty list when it has none), each a dict with keys
    ``params``, ``seeds`` (decoded), ``stage``, ``time_utc``, ``package_version``, ``hostname``."""
    if "provenance" not in f:
        return []
    out = []
    for name in sorted(f["provenance"]):
        a = dict(f["provenance"][name].attrs)
        rec = {k: _decode_attr(v) for k, v in a.items()}
        rec["params"] = json.loads(rec.get("params", "{}"))
        rec["seeds"] = json.loads(rec.get("seeds", "{}"))
        out.append(rec)
    return out


# --------------------------------------------------------------------------------------------
# Points
# --------------------------------------------------------------------------------------------


def point_name(phi: float, stress: float) -> str:
    """Group name of a (φ, σ) point: ``phi=<phi:.4f>_sigma=<stress:.6g>``."""
    return f"phi={phi:.4f}_sigma={stress:.6g}"


def point_group(f: h5py.File, phi: float, stress: float, create: bool = False) -> h5py.Group:
    """The group ``points/phi=<phi:.4f>_sigma=<stress:.6g>`` of the point (φ, σ) in the open
    results file ``f``.

    ``phi`` is the area fraction (0 < φ < 1), ``stress`` the imposed shear stress σ in σ0
    (finite). The group carries attributes ``phi`` and ``stress`` (exact values) and
    ``stress_units = "sigma0"``. With ``create=False`` a missing point raises ``KeyError``
    listing the points present; with ``create=True`` it is created. Two values that round to the
    same name but differ by more than 1e-12 are refused (``ResultsFileError``).
    """
    phi = float(phi)
    stress = float(stress)
    if not (0.0 < phi < 1.0):
        raise ParameterError(f"phi must be an area fraction in (0, 1), got {phi}")
    if not np.isfinite(stress):
        raise ParameterError(f"stress must be finite (in sigma0), got {stress}")
    name = point_name(phi, stress)
    if "points" in f and name in f["points"]:
        g = f["points"][name]
        old_phi, old_stress = float(g.attrs["phi"]), float(g.attrs["stress"])
        if abs(old_phi - phi) > 1e-12 or abs(old_stress - stress) > 1e-12 * max(1.0, abs(stress)):
            raise ResultsFileError(
                f"{f.filename}: point {name} holds phi={old_phi!r}, stress={old_stress!r}, "
                f"which differ from the requested phi={phi!r}, stress={stress!r}"
            )
        return g
    if not create:
        have = ", ".join(point_name(p, s) for p, s in list_points(f)) or "none"
        raise KeyError(f"{f.filename}: no point {name} (points present: {have})")
    g = f.require_group("points").create_group(name)
    g.attrs["phi"] = phi
    g.attrs["stress"] = stress
    g.attrs["stress_units"] = UNITS["stress"]
    return g


def list_points(f: h5py.File) -> list[tuple[float, float]]:
    """All (φ, σ) points of the open results file ``f`` (from the ``phi`` and ``stress``
    attributes of its point groups), sorted by φ then σ (σ in σ0); empty when it has none."""
    if "points" not in f:
        return []
    out = []
    for name, g in f["points"].items():
        if "phi" not in g.attrs or "stress" not in g.attrs:
            raise ResultsFileError(f"{f.filename}: point group {name} lacks its phi/stress attributes")
        out.append((float(g.attrs["phi"]), float(g.attrs["stress"])))
    return sorted(out)


def copy_points(src: h5py.File, dst: h5py.File) -> None:
    """Copy every point group of ``src`` into ``dst``, replacing points of the same name (a raw
    copy: writers merge with :func:`forcespace.store.merge_points`, which refuses first to
    replace another run's data)."""
    if "points" not in src:
        return
    root = dst.require_group("points")
    for name in src["points"]:
        if name in root:
            del root[name]
        src.copy(src["points"][name], root, name=name)


def stage_group(point: h5py.Group, stage: str, create: bool = False) -> h5py.Group:
    """The stage group ``stage`` (one of :data:`POINT_STAGES`) under the point group ``point``.
    With ``create=False`` a missing stage raises ``KeyError``; with ``create=True`` it is
    created (an existing one is returned as it is)."""
    if stage not in POINT_STAGES:
        raise ParameterError(f"stage must be one of {POINT_STAGES}, got {stage!r}")
    if create:
        return point.require_group(stage)
    if stage not in point:
        raise KeyError(f"{point.file.filename}: {point.name} has no {stage}/ stage yet")
    return point[stage]


# --------------------------------------------------------------------------------------------
# Arrays and tables
# --------------------------------------------------------------------------------------------


def _check_units(units, what: str) -> str:
    if not isinstance(units, str) or not units.strip():
        raise ParameterError(f"{what}: units must be a non-empty string ('1' for dimensionless), got {units!r}")
    return units


def write_array(group: h5py.Group, name: str, data, units: str, **attrs) -> h5py.Dataset:
    """Write ``data`` as dataset ``name`` of ``group`` (replacing an existing one) with attribute
    ``units`` (mandatory; ``"1"`` for dimensionless, see :data:`UNITS`) and extra ``attrs``
    (stored as by :func:`write_attrs`). Arrays of 4096 elements or more are chunked, gzip-compressed
    and Fletcher-32 checksummed (a damaged chunk raises on read instead of giving wrong numbers)."""
    _check_units(units, f"{group.name}/{name}")
    arr = np.asarray(data)
    if arr.dtype.kind not in "biuf":
        raise ParameterError(
            f"{group.name}/{name}: only numeric or boolean arrays can be stored, got dtype {arr.dtype}"
        )
    if name in group:
        del group[name]
    kwargs = {}
    if arr.ndim >= 1 and arr.size >= 4096:
        kwargs = dict(compression="gzip", compression_opts=4, shuffle=True, fletcher32=True)
    ds = group.create_dataset(name, data=arr, **kwargs)
    ds.attrs["units"] = units
    write_attrs(ds, attrs)
    return ds


def read_array(group: h5py.Group, name: str) -> tuple[np.ndarray, str]:
    """Read dataset ``name`` of ``group``: ``(array, units)``."""
    if name not in group:
        raise KeyError(f"{group.file.filename}: {group.name} has no dataset {name!r}")
    ds = group[name]
    if not isinstance(ds, h5py.Dataset):
        raise ResultsFileError(f"{group.file.filename}: {ds.name} is a group, not a dataset")
    if "units" not in ds.attrs:
        raise ResultsFileError(f"{group.file.filename}: dataset {ds.name} has no units attribute")
    try:
        data = ds[()]
    except OSError as e:
        raise ResultsFileError(
            f"{group.file.filename}: dataset {ds.name} is damaged (checksum or read error): {e}"
        ) from None
    return data, str(_decode_attr(ds.attrs["units"]))


def write_table(group: h5py.Group, name: str, columns: Mapping, units: Mapping) -> h5py.Group:
    """Write a table (e.g. a time series) as group ``name``: one 1D dataset per column, all of
    the same length, each with its units (``units[column]``, mandatory). Column order is kept
    (attribute ``columns``); ``n_rows`` is stored. Replaces an existing table of that name."""
    if not columns:
        raise ParameterError(f"{group.name}/{name}: a table needs at least one column")
    arrays = {}
    for col, data in columns.items():
        if not isinstance(col, str) or not col or "/" in col:
            raise ParameterError(
                f"{group.name}/{name}: column names must be non-empty strings without '/', got {col!r}"
            )
        if col not in units:
            raise ParameterError(
                f"{group.name}/{name}: column {col!r} has no units (give units[{col!r}], '1' if dimensionless)"
            )
        _check_units(units[col], f"{group.name}/{name}/{col}")
        arr = np.asarray(data)
        if arr.ndim != 1:
            raise ParameterError(f"{group.name}/{name}: column {col!r} must be 1D, got shape {arr.shape}")
        arrays[col] = arr
    lengths = {c: len(a) for c, a in arrays.items()}
    if len(set(lengths.values())) > 1:
        raise ParameterError(f"{group.name}/{name}: columns must have equal lengths, got {lengths}")
    extra = sorted(set(units) - set(arrays))
    if extra:
        raise ParameterError(f"{group.name}/{name}: units given for missing columns {extra}")
    if name in group:
        del group[name]
    g = group.create_group(name)
    for col, arr in arrays.items():
        write_array(g, col, arr, units[col])
    g.attrs["columns"] = _JSON_PREFIX + _dumps(list(arrays))
    g.attrs["n_rows"] = next(iter(lengths.values()))
    g.attrs["record"] = "table"
    return g


#: Rows per chunk of a table written by :func:`append_table`, and the fewest rows it stores in
#: extendible columns (a shorter table is written whole, contiguous, as by :func:`write_table`:
#: a chunked column costs a few KiB of index, more than the rows of a short run).
APPEND_CHUNK_ROWS = 1024
APPEND_MIN_ROWS = 4096


def _appendable(g, columns: Mapping, units: Mapping) -> bool:
    """Whether the stored table ``g`` can take ``columns`` by appending rows: the same columns
    in the same order, extendible, of the same dtypes and units, no more rows than given, and its
    first and last rows bitwise those of ``columns`` (the same series, grown)."""
    if not isinstance(g, h5py.Group) or read_attr(g, "record") != "table":
        return False
    if read_attr(g, "columns") != list(columns):
        return False
    n_old = int(g.attrs.get("n_rows", -1))
    for col, data in columns.items():
        ds = g.get(col)
        arr = np.asarray(data)
        if not isinstance(ds, h5py.Dataset) or ds.maxshape != (None,) or ds.shape != (n_old,):
            return False
        if arr.ndim != 1 or arr.dtype != ds.dtype or len(arr) < n_old or read_attr(ds, "units") != units.get(col):
            return False
        if n_old and any(ds[i].tobytes() != arr[i].tobytes() for i in {0, n_old - 1}):
            return False
    return True


def append_table(group: h5py.Group, name: str, columns: Mapping, units: Mapping) -> h5py.Group:
    """Write the table ``name`` under ``group`` as :func:`write_table` does (``columns``: column
    → 1D array; ``units``: column → unit text, mandatory); from :data:`APPEND_MIN_ROWS` rows on
    with extendible columns (chunks of :data:`APPEND_CHUNK_ROWS` rows, gzip-compressed,
    Fletcher-32 checksummed), so that a later
    call with the same series grown writes only its new rows: when the stored table holds the
    first rows of ``columns`` (:func:`_appendable`) its columns are extended, else it is
    written whole. A run's checkpoints write their time series this way: each writes its new
    rows, not the whole series again. Read back by :func:`read_table` as any table."""
    if name in group and _appendable(group[name], columns, units):
        g = group[name]
        n_old = int(g.attrs["n_rows"])
        n_new = len(next(iter(columns.values())))
        if n_new > n_old:
            for col, data in columns.items():
                ds = g[col]
                ds.resize((n_new,))
                ds[n_old:] = np.asarray(data)[n_old:]
            g.attrs["n_rows"] = n_new
        return g
    lengths = {c: np.shape(d)[:1] for c, d in columns.items()}
    if len(set(lengths.values())) > 1:
        raise ParameterError(f"{group.name}/{name}: columns must have equal lengths, got {lengths}")
    if next(iter(lengths.values()), (0,)) < (APPEND_MIN_ROWS,):
        return write_table(group, name, columns, units)
    g = write_table(group, name, {c: np.asarray(d)[:0] for c, d in columns.items()}, units)
    for col, data in columns.items():
        arr = np.asarray(data)
        attrs = dict(g[col].attrs)
        del g[col]
        ds = g.create_dataset(
            col,
            data=arr,
            maxshape=(None,),
            chunks=(APPEND_CHUNK_ROWS,),
            compression="gzip",
            compression_opts=4,
            shuffle=True,
            fletcher32=True,
        )
        ds.attrs.update(attrs)
    g.attrs["n_rows"] = len(next(iter(columns.values())))
    return g


def read_table(group: h5py.Group, name: str) -> dict[str, np.ndarray]:
    """Read the table ``name`` under ``group`` written by :func:`write_table`: column name → 1D
    array, in column order (``KeyError`` if absent)."""
    return {c: a for c, (a, _) in _read_table_full(group, name).items()}


def read_table_units(group: h5py.Group, name: str) -> dict[str, str]:
    """Units of each column of the table ``name`` under ``group`` (column name → unit text, as
    :func:`write_table` recorded them, e.g. ``"sigma0"``, ``"1"``)."""
    return {c: u for c, (_, u) in _read_table_full(group, name).items()}


def _read_table_full(group: h5py.Group, name: str) -> dict[str, tuple[np.ndarray, str]]:
    if name not in group:
        raise KeyError(f"{group.file.filename}: {group.name} has no table {name!r}")
    g = group[name]
    if not isinstance(g, h5py.Group) or "columns" not in g.attrs:
        raise ResultsFileError(f"{group.file.filename}: {g.name} is not a table")
    cols = _decode_attr(g.attrs["columns"])
    out = {c: read_array(g, c) for c in cols}
    n = {len(a) for a, _ in out.values()}
    if len(n) > 1:
        raise ResultsFileError(f"{group.file.filename}: table {g.name} has columns of unequal lengths")
    return out


def next_record_name(group: h5py.Group) -> str:
    """The next free numbered name ``NNNN`` in ``group`` (for ``snapshots/NNNN``, ``tiling/NNNN``)."""
    taken = [int(k) for k in group if k.isdigit()]
    return f"{(max(taken) + 1) if taken else 0:04d}"


def record_kind(group) -> str:
    """The ``record`` attribute of a group (``"snapshot"``, ``"table"``, ``"tiling"``, …; "" if none)."""
    return str(read_attr(group, "record", ""))


# Records of the stages live in forcespace.store (one module per group); the old names here:
__getattr__ = moved(
    __name__,
    {
        "write_snapshot": "forcespace.store.snapshot",
        "read_snapshot": "forcespace.store.snapshot",
        "list_snapshots": "forcespace.store.snapshot",
        "SNAPSHOT_SCALAR_UNITS": "forcespace.store.snapshot",
        "describe": "forcespace.store.describe",
    },
)
