"""The HDF5 results file: one file per study, a versioned schema, atomic writes, provenance.

The schema is documented in ``docs/results-file.md``. In short::

    /                               attrs: schema_version, file_kind, package_version, created_utc,
                                           hostname, python/numpy/h5py/hdf5 versions
    provenance/NNNN                 one group per run: params, seeds (JSON), time_utc, ...
    points/phi=0.7800_sigma=10      one group per (φ, σ) point, attrs phi (1), stress (σ0)
        simulation/                 timeseries (table), summary, snapshots/NNNN, checkpoint
        tiling/NNNN  g2/  fit/  potential/  montecarlo/  theory/
    rheology/                       study-level results

Every dataset carries a ``units`` attribute (``"1"`` for dimensionless); the unit strings of the
shared conventions (``docs/conventions.md``) are in :data:`UNITS`.

Writes are atomic: :func:`open_results` in mode ``"w"`` or ``"a"`` works on a temporary file in
the same directory (a copy of the existing file for ``"a"``) and renames it over the target only
when the ``with`` block exits cleanly, so a crash or Ctrl-C never leaves a half-written file.
Concurrent writers of one file are not merged: the last to finish wins (the pipeline writes one
file per task and merges them).
"""

from __future__ import annotations

import contextlib
import datetime as _dt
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

from .snapshot import FORCE_KINDS, Snapshot

#: Version of the layout described in docs/results-file.md. Files of another version are refused.
SCHEMA_VERSION = 1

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
STUDY_STAGES = ("rheology",)

_JSON_PREFIX = "json:"
_POINT_RE = re.compile(r"^phi=([0-9.]+)_sigma=(.+)$")


class ResultsFileError(ValueError):
    """A results file that cannot be used: missing, not HDF5, truncated or corrupt, of another
    schema version, or holding a record that breaks the schema. The message names the file."""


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
        raise ValueError(f"attribute {key!r}: value of type {type(value).__name__} cannot be stored ({e})") from None


def _decode_attr(value):
    if isinstance(value, bytes):
        value = value.decode("utf-8")
    if isinstance(value, str):
        return json.loads(value[len(_JSON_PREFIX):]) if value.startswith(_JSON_PREFIX) else value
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
            raise ValueError(f"attribute names must be non-empty strings, got {key!r}")
        group.attrs[key] = _encode_attr(key, value)


def read_attrs(group: h5py.Group | h5py.Dataset) -> dict:
    """All attributes of ``group`` as Python values (JSON ones decoded, numpy scalars unboxed)."""
    return {k: _decode_attr(v) for k, v in group.attrs.items()}


# --------------------------------------------------------------------------------------------
# Opening files
# --------------------------------------------------------------------------------------------


def _utc_now() -> str:
    return _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds")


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


def _check_readable(path: Path) -> None:
    """Refuse anything that is not an intact results file of this schema version."""
    if not path.exists():
        raise ResultsFileError(f"{path}: no such file")
    if not path.is_file():
        raise ResultsFileError(f"{path}: not a regular file")
    try:
        with h5py.File(path, "r") as f:
            _check_schema(f, path)
            _walk_metadata(f, path)
    except ResultsFileError:
        raise
    except OSError as e:
        raise ResultsFileError(f"{path}: not a readable HDF5 file (truncated, corrupt or not HDF5): {e}") from None


def _check_schema(f: h5py.File, path: Path) -> None:
    if "schema_version" not in f.attrs:
        raise ResultsFileError(f"{path}: not a forcespace results file (no 'schema_version' attribute)")
    try:
        version = int(f.attrs["schema_version"])
    except (TypeError, ValueError):
        raise ResultsFileError(f"{path}: invalid schema_version {f.attrs['schema_version']!r}") from None
    if version != SCHEMA_VERSION:
        raise ResultsFileError(
            f"{path}: schema version {version}, but this forcespace reads version {SCHEMA_VERSION}"
        )


def _walk_metadata(f: h5py.File, path: Path) -> None:
    """Touch every object header and attribute so that a damaged file fails here, not later."""

    def visit(name, obj):
        list(obj.attrs.keys())
        if isinstance(obj, h5py.Dataset):
            obj.shape, obj.dtype  # noqa: B018 (reads the header)

    try:
        list(f.attrs.keys())
        f.visititems(visit)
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
def open_results(path, mode: str = "r") -> Iterator[h5py.File]:
    """Open a results file; a context manager yielding an :class:`h5py.File`.

    ``mode``: ``"r"`` read-only; ``"w"`` a new file (replacing any existing one when the block
    exits cleanly); ``"a"`` update an existing file, or create it.

    Writes are atomic: the block works on a temporary file ``.<name>.<random>.h5.tmp`` in the same
    directory (a copy of the existing file for ``"a"``); on clean exit it is flushed, fsync'ed and
    renamed over ``path`` (``os.replace``); on any exception, ``KeyboardInterrupt`` included, the
    temporary file is deleted and ``path`` is untouched.

    Raises :class:`ResultsFileError` (naming the file and the reason) for a missing file in
    ``"r"`` mode, a non-HDF5, truncated or corrupt file, or a file of another schema version.
    New files get the provenance attributes of :func:`_file_provenance` (package version,
    creation time UTC, hostname, Python/numpy/h5py/HDF5 versions) and ``schema_version``.
    """
    if mode not in ("r", "w", "a"):
        raise ValueError(f"mode must be 'r', 'w' or 'a', got {mode!r}")
    path = Path(os.fspath(path))
    if mode == "r":
        _check_readable(path)
        with h5py.File(path, "r") as f:
            yield f
        return

    exists = path.exists()
    if mode == "a" and exists:
        _check_readable(path)
    directory = path.parent if str(path.parent) else Path(".")
    if not directory.is_dir():
        raise ResultsFileError(f"{path}: directory {directory} does not exist")
    fd, tmp_name = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".h5.tmp", dir=directory)
    os.close(fd)
    tmp = Path(tmp_name)
    f = None
    try:
        if mode == "a" and exists:
            shutil.copyfile(path, tmp)
            shutil.copymode(path, tmp)
            f = h5py.File(tmp, "r+")
        else:
            umask = os.umask(0)
            os.umask(umask)
            os.chmod(tmp, 0o666 & ~umask)
            f = h5py.File(tmp, "w")
            write_attrs(f, _file_provenance())
        yield f
        f.flush()
        f.close()
        f = None
        _fsync_path(tmp_name)
        os.replace(tmp, path)
        _fsync_path(str(directory), directory=True)
    except BaseException:
        if f is not None:
            with contextlib.suppress(Exception):
                f.close()
        with contextlib.suppress(FileNotFoundError):
            tmp.unlink()
        raise


# --------------------------------------------------------------------------------------------
# Provenance
# --------------------------------------------------------------------------------------------


def write_provenance(f: h5py.File, params: dict, seeds: dict, *, stage: str = "") -> h5py.Group:
    """Append one run's provenance: group ``provenance/NNNN`` with attributes ``params`` and
    ``seeds`` (JSON), ``stage`` (which part of the pipeline ran), ``time_utc``,
    ``package_version`` and ``hostname``. Returns the new group."""
    if not isinstance(params, Mapping):
        raise ValueError(f"params must be a dict, got {type(params).__name__}")
    if not isinstance(seeds, Mapping):
        raise ValueError(f"seeds must be a dict, got {type(seeds).__name__}")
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
    """The runs recorded by :func:`write_provenance`, oldest first, each a dict with keys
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
    """The group ``points/phi=<phi:.4f>_sigma=<stress:.6g>`` of the point (φ, σ).

    ``phi`` is the area fraction (0 < φ < 1), ``stress`` the imposed shear stress σ in σ0
    (finite). The group carries attributes ``phi`` and ``stress`` (exact values) and
    ``stress_units = "sigma0"``. With ``create=False`` a missing point raises ``KeyError``
    listing the points present; with ``create=True`` it is created. Two values that round to the
    same name but differ by more than 1e-12 are refused (``ResultsFileError``).
    """
    phi = float(phi)
    stress = float(stress)
    if not (0.0 < phi < 1.0):
        raise ValueError(f"phi must be an area fraction in (0, 1), got {phi}")
    if not np.isfinite(stress):
        raise ValueError(f"stress must be finite (in sigma0), got {stress}")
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
    """All (φ, σ) points of the file, sorted by φ then σ (σ in σ0)."""
    if "points" not in f:
        return []
    out = []
    for name, g in f["points"].items():
        if "phi" not in g.attrs or "stress" not in g.attrs:
            raise ResultsFileError(f"{f.filename}: point group {name} lacks its phi/stress attributes")
        out.append((float(g.attrs["phi"]), float(g.attrs["stress"])))
    return sorted(out)


def stage_group(point: h5py.Group, stage: str, create: bool = False) -> h5py.Group:
    """The stage group ``stage`` (one of :data:`POINT_STAGES`) under a point group."""
    if stage not in POINT_STAGES:
        raise ValueError(f"stage must be one of {POINT_STAGES}, got {stage!r}")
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
        raise ValueError(f"{what}: units must be a non-empty string ('1' for dimensionless), got {units!r}")
    return units


def write_array(group: h5py.Group, name: str, data, units: str, **attrs) -> h5py.Dataset:
    """Write ``data`` as dataset ``name`` of ``group`` (replacing an existing one) with attribute
    ``units`` (mandatory; ``"1"`` for dimensionless, see :data:`UNITS`) and extra ``attrs``
    (stored as by :func:`write_attrs`). Arrays of 4096 elements or more are chunked, gzip-compressed
    and Fletcher-32 checksummed (a damaged chunk raises on read instead of giving wrong numbers)."""
    _check_units(units, f"{group.name}/{name}")
    arr = np.asarray(data)
    if arr.dtype.kind not in "biuf":
        raise ValueError(f"{group.name}/{name}: only numeric or boolean arrays can be stored, got dtype {arr.dtype}")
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
        raise ResultsFileError(f"{group.file.filename}: dataset {ds.name} is damaged (checksum or read error): {e}") from None
    return data, str(_decode_attr(ds.attrs["units"]))


def write_table(group: h5py.Group, name: str, columns: Mapping, units: Mapping) -> h5py.Group:
    """Write a table (e.g. a time series) as group ``name``: one 1D dataset per column, all of
    the same length, each with its units (``units[column]``, mandatory). Column order is kept
    (attribute ``columns``); ``n_rows`` is stored. Replaces an existing table of that name."""
    if not columns:
        raise ValueError(f"{group.name}/{name}: a table needs at least one column")
    arrays = {}
    for col, data in columns.items():
        if not isinstance(col, str) or not col or "/" in col:
            raise ValueError(f"{group.name}/{name}: column names must be non-empty strings without '/', got {col!r}")
        if col not in units:
            raise ValueError(f"{group.name}/{name}: column {col!r} has no units (give units[{col!r}], '1' if dimensionless)")
        _check_units(units[col], f"{group.name}/{name}/{col}")
        arr = np.asarray(data)
        if arr.ndim != 1:
            raise ValueError(f"{group.name}/{name}: column {col!r} must be 1D, got shape {arr.shape}")
        arrays[col] = arr
    lengths = {c: len(a) for c, a in arrays.items()}
    if len(set(lengths.values())) > 1:
        raise ValueError(f"{group.name}/{name}: columns must have equal lengths, got {lengths}")
    extra = sorted(set(units) - set(arrays))
    if extra:
        raise ValueError(f"{group.name}/{name}: units given for missing columns {extra}")
    if name in group:
        del group[name]
    g = group.create_group(name)
    for col, arr in arrays.items():
        write_array(g, col, arr, units[col])
    g.attrs["columns"] = _JSON_PREFIX + _dumps(list(arrays))
    g.attrs["n_rows"] = next(iter(lengths.values()))
    g.attrs["record"] = "table"
    return g


def read_table(group: h5py.Group, name: str) -> dict[str, np.ndarray]:
    """Read a table written by :func:`write_table`: column name → 1D array, in column order."""
    return {c: a for c, (a, _) in _read_table_full(group, name).items()}


def read_table_units(group: h5py.Group, name: str) -> dict[str, str]:
    """Units of each column of the table ``name``."""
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


# --------------------------------------------------------------------------------------------
# Snapshots
# --------------------------------------------------------------------------------------------

#: Units of the scalar attributes of a snapshot group.
SNAPSHOT_SCALAR_UNITS = {"strain": UNITS["dimensionless"], "shear_rate": UNITS["rate"], "stress": UNITS["stress"]}


def write_snapshot(group: h5py.Group, snapshot: Snapshot, name: str) -> h5py.Group:
    """Write ``snapshot`` as subgroup ``name`` of ``group`` (replacing an existing one).

    Layout: datasets ``positions`` (N, 2) [a], ``radii`` (N,) [a], ``cell_matrix`` (2, 2) [a]
    (columns are the lattice vectors), ``pairs`` (M, 2) [1], ``forces/<kind>`` (M, 2) [F0] (force
    of i on j, one dataset per kind present), ``contact_state`` (M,) [1], optional
    ``velocities`` (N, 2) [F0/(6πη0a)] and ``angular_velocities`` (N,) [F0/(6πη0a²)];
    attributes ``strain`` [1], ``shear_rate`` [F0/(6πη0a²)], ``stress`` [σ0] (their units in
    attribute ``scalar_units``), ``meta`` (JSON) and ``record = "snapshot"``.
    """
    if not isinstance(snapshot, Snapshot):
        raise ValueError(f"snapshot must be a forcespace.Snapshot, got {type(snapshot).__name__}")
    if name in group:
        del group[name]
    g = group.create_group(name)
    write_array(g, "positions", snapshot.positions, UNITS["length"])
    write_array(g, "radii", snapshot.radii, UNITS["length"])
    write_array(g, "cell_matrix", snapshot.cell_matrix, UNITS["length"])
    write_array(g, "pairs", np.asarray(snapshot.pairs, dtype=np.int64).reshape(-1, 2), UNITS["dimensionless"])
    fg = g.create_group("forces")
    for kind, arr in snapshot.forces.items():
        if kind not in FORCE_KINDS:
            raise ValueError(f"unknown force kind {kind!r}; allowed: {sorted(FORCE_KINDS)}")
        write_array(fg, kind, np.asarray(arr, dtype=np.float64).reshape(-1, 2), UNITS["force"],
                    convention="force of i on j")
    write_array(g, "contact_state", np.asarray(snapshot.contact_state, dtype=np.int8), UNITS["dimensionless"],
                codes="0 none, 1 frictionless, 2 sticking, 3 sliding")
    if snapshot.velocities is not None:
        write_array(g, "velocities", snapshot.velocities, UNITS["velocity"])
    if snapshot.angular_velocities is not None:
        write_array(g, "angular_velocities", snapshot.angular_velocities, UNITS["angular_velocity"])
    g.attrs["strain"] = float(snapshot.strain)
    g.attrs["shear_rate"] = float(snapshot.shear_rate)
    g.attrs["stress"] = float(snapshot.stress)
    g.attrs["scalar_units"] = _JSON_PREFIX + _dumps(SNAPSHOT_SCALAR_UNITS)
    g.attrs["meta"] = _JSON_PREFIX + _dumps(dict(snapshot.meta))
    g.attrs["record"] = "snapshot"
    return g


def read_snapshot(group: h5py.Group) -> Snapshot:
    """Read a snapshot group written by :func:`write_snapshot` (validated by
    :meth:`Snapshot.from_arrays`)."""
    fname = group.file.filename
    if not isinstance(group, h5py.Group) or _decode_attr(group.attrs.get("record", "")) != "snapshot":
        raise ResultsFileError(f"{fname}: {group.name} is not a snapshot record")
    expected = {"positions": UNITS["length"], "radii": UNITS["length"], "cell_matrix": UNITS["length"],
                "pairs": UNITS["dimensionless"], "contact_state": UNITS["dimensionless"]}
    data = {}
    for key, unit in expected.items():
        arr, u = read_array(group, key)
        if u != unit:
            raise ResultsFileError(f"{fname}: {group.name}/{key} is in {u!r}, expected {unit!r}")
        data[key] = arr
    forces = {}
    if "forces" in group:
        for kind in group["forces"]:
            arr, u = read_array(group["forces"], kind)
            if u != UNITS["force"]:
                raise ResultsFileError(f"{fname}: {group.name}/forces/{kind} is in {u!r}, expected 'F0'")
            forces[kind] = arr
    opt = {}
    for key, unit in (("velocities", UNITS["velocity"]), ("angular_velocities", UNITS["angular_velocity"])):
        if key in group:
            arr, u = read_array(group, key)
            if u != unit:
                raise ResultsFileError(f"{fname}: {group.name}/{key} is in {u!r}, expected {unit!r}")
            opt[key] = arr
    try:
        return Snapshot.from_arrays(
            data["positions"], data["radii"], data["cell_matrix"], data["pairs"], forces,
            data["contact_state"],
            strain=float(group.attrs.get("strain", 0.0)),
            shear_rate=float(group.attrs.get("shear_rate", np.nan)),
            stress=float(group.attrs.get("stress", np.nan)),
            meta=_decode_attr(group.attrs.get("meta", _JSON_PREFIX + "{}")),
            **opt,
        )
    except ValueError as e:
        raise ResultsFileError(f"{fname}: snapshot {group.name} is invalid: {e}") from None


def next_record_name(group: h5py.Group) -> str:
    """The next free numbered name ``NNNN`` in ``group`` (for ``snapshots/NNNN``, ``tiling/NNNN``)."""
    taken = [int(k) for k in group if k.isdigit()]
    return f"{(max(taken) + 1) if taken else 0:04d}"


def list_snapshots(group: h5py.Group) -> list[str]:
    """Names of the snapshot records directly under ``group``, in order."""
    return sorted(k for k, v in group.items()
                  if isinstance(v, h5py.Group) and _decode_attr(v.attrs.get("record", "")) == "snapshot")


# --------------------------------------------------------------------------------------------
# Description (forcespace info)
# --------------------------------------------------------------------------------------------

_ROOT_KEYS = ("file_kind", "schema_version", "package_version", "created_utc", "hostname", "platform",
              "python_version", "numpy_version", "h5py_version", "hdf5_version")
_INTERNAL_ATTRS = {"record", "columns", "n_rows", "scalar_units", "units", "stress_units", "meta"}


def _fmt(value) -> str:
    if isinstance(value, float):
        return f"{value:.6g}"
    if isinstance(value, np.ndarray):
        return np.array2string(value, precision=4, threshold=6) if value.size <= 6 else f"array{value.shape}"
    text = str(value)
    return text if len(text) <= 100 else text[:97] + "..."


def _scalar_units(g) -> dict:
    units = {}
    if "scalar_units" in g.attrs:
        units.update(_decode_attr(g.attrs["scalar_units"]))
    for k in g.attrs:
        if k.endswith("_units"):
            units[k[: -len("_units")]] = str(_decode_attr(g.attrs[k]))
    return units


def _describe_attrs(g, indent: str) -> list[str]:
    units = _scalar_units(g)
    out = []
    for k, v in read_attrs(g).items():
        if k in _INTERNAL_ATTRS or k.endswith("_units"):
            continue
        u = f" [{units[k]}]" if k in units else ""
        out.append(f"{indent}{k} = {_fmt(v)}{u}")
    return out


def _describe_dataset(name: str, ds: h5py.Dataset, indent: str) -> str:
    units = _decode_attr(ds.attrs.get("units", "?"))
    if ds.size == 1:
        return f"{indent}{name} = {_fmt(ds[()].item() if ds.shape else ds[()])} [{units}]"
    return f"{indent}{name}: {ds.dtype} {ds.shape} [{units}]"


def _describe_table(name: str, g: h5py.Group, indent: str) -> list[str]:
    cols = _decode_attr(g.attrs["columns"])
    n = int(g.attrs.get("n_rows", 0))
    out = [f"{indent}{name}: table, {n} rows x {len(cols)} columns"]
    for c in cols:
        ds = g[c]
        line = f"{indent}  {c} [{_decode_attr(ds.attrs.get('units', '?'))}]"
        if n and ds.dtype.kind in "biuf":
            col = ds[()]
            line += f": {_fmt(float(np.min(col)))} .. {_fmt(float(np.max(col)))}"
            if n > 1:
                line += f" (mean {_fmt(float(np.mean(col)))}, last {_fmt(float(col[-1]))})"
        out.append(line)
    return out


def _describe_snapshots(name: str, g: h5py.Group, names: list[str], indent: str) -> list[str]:
    shots = [g[k] for k in names]
    n = sorted({s["positions"].shape[0] for s in shots})
    m = [s["pairs"].shape[0] for s in shots]
    strain = [float(s.attrs.get("strain", np.nan)) for s in shots]
    kinds = sorted({k for s in shots if "forces" in s for k in s["forces"]})
    contacts = [int(np.count_nonzero(s["contact_state"][()])) for s in shots]
    return [
        f"{indent}{name}: {len(shots)} snapshots, N = {', '.join(map(str, n))} particles, "
        f"{min(m)}..{max(m)} pairs, {min(contacts)}..{max(contacts)} contacts, strain {_fmt(min(strain))}..{_fmt(max(strain))} [1]",
        f"{indent}  force kinds (force of i on j) [F0]: {', '.join(kinds) or 'none'}",
    ]


def _describe_group(g: h5py.Group, indent: str, max_items: int, depth: int) -> list[str]:
    out = _describe_attrs(g, indent)
    snap_names = list_snapshots(g)
    if snap_names:
        out += _describe_snapshots("snapshots", g, snap_names, indent)
    children = [(k, v) for k, v in g.items() if k not in snap_names]
    for k, v in children[:max_items]:
        if isinstance(v, h5py.Dataset):
            out.append(_describe_dataset(k, v, indent))
        elif _decode_attr(v.attrs.get("record", "")) == "table":
            out += _describe_table(k, v, indent)
        elif _decode_attr(v.attrs.get("record", "")) == "snapshot":
            out += _describe_snapshots(k, g, [k], indent)
        elif list_snapshots(v) and len(list_snapshots(v)) == len(v):
            out += _describe_snapshots(k + "/", v, list_snapshots(v), indent)
        elif depth <= 0:
            out.append(f"{indent}{k}/: {len(v)} entries")
        else:
            out.append(f"{indent}{k}/")
            out += _describe_group(v, indent + "  ", max_items, depth - 1)
    if len(children) > max_items:
        out.append(f"{indent}... and {len(children) - max_items} more")
    return out


def describe(f: h5py.File, max_items: int = 8) -> list[str]:
    """Lines describing a results file (what ``forcespace info`` prints): provenance, schema,
    the recorded runs, and per point what each stage holds (counts, shapes, key scalars with
    units)."""
    attrs = read_attrs(f)
    out = [f"file: {f.filename}"]
    for k in _ROOT_KEYS:
        if k in attrs:
            out.append(f"  {k}: {attrs[k]}")
    runs = read_provenance(f)
    out.append(f"runs: {len(runs)}")
    for r in runs[-max_items:]:
        stage = f" {r['stage']}" if r.get("stage") else ""
        out.append(f"  {r.get('time_utc', '?')}{stage}: params {_fmt(_dumps(r['params']))}; seeds {_fmt(_dumps(r['seeds']))}")
    points = list_points(f)
    out.append(f"points: {len(points)}")
    for phi, stress in points:
        g = point_group(f, phi, stress)
        out.append(f"  phi = {phi:.4f}, sigma = {stress:.6g} [sigma0]")
        stages = [s for s in POINT_STAGES if s in g]
        others = [k for k in g if k not in POINT_STAGES]
        if not stages and not others:
            out.append("    (empty)")
        for s in stages + others:
            out.append(f"    {s}/")
            out += _describe_group(g[s], "      ", max_items, depth=2)
    for s in STUDY_STAGES:
        if s in f:
            out.append(f"{s}/")
            out += _describe_group(f[s], "  ", max_items, depth=2)
    return out
