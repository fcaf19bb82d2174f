"""Read LF_DEM's 2D text output into forcespace snapshots and time series (issue 7).

An LF_DEM run ``NAME`` writes four files side by side: ``par_NAME.dat`` (particles per snapshot),
``int_NAME.dat`` (interacting pairs per snapshot), ``data_NAME.dat`` and ``st_NAME.dat`` (time
series). Their format and conventions are described in the LF_DEM sample's README
(``tests/data/lfdem/README.md``). The mapping to ours (docs/conventions.md):

* **Axes**: LF_DEM's 2D runs lie in the x–z plane (x flow, z gradient, y unused); our x–y plane
  is its x–z: ``(x, y)_ours = (x, z)_LF``. Angular velocities: LF_DEM's ω_y about +y is
  ``−ω_z`` about our +z (the map x→x, z→y is right-handed with our z = −y_LF), so that the
  affine spin is ``−γ̇/2`` in both (spec suspension-dynamics §0).
* **Box**: LF_DEM centres the box on the zero-flow plane (``origin_zero_flow``: x, z in
  [−L/2, L/2]); positions are kept as they are (any periodic image is a valid snapshot
  position), so ``u∞ = γ̇ y x̂`` holds for the stored total velocities as in LF_DEM.
  The Lees–Edwards cell of each snapshot is ``(Lx, 0), (Δ, Lz)`` with Δ its "shear disp".
* **Forces**: LF_DEM lists the force on particle i of the pair (``n`` from i to j):
  contact ``−F_n n + F_t``, repulsion ``−F_rep n``, lubrication ``−F_lub,n n + F_lub,t``. We store
  the force of i on j (acting on j), the opposite: ``contact_normal = F_n n``,
  ``contact_tangential = −F_t``, ``repulsion = F_rep n``, ``lubrication = F_lub,n n − F_lub,t``.
* **Units** are LF_DEM's "repulsion units", the same as ours (lengths a, forces F0, velocities
  F0/(6πη0a), stresses σ0).
* **Stresses** (time series): ``shear_stress`` is LF_DEM's σ_xz (tension-positive convention,
  = η γ̇ > 0 for γ̇ > 0), ``N1 = σ_xx − σ_zz`` in the same convention, ``particle_pressure =
  −(σ_xx + σ_zz)/2`` (positive in compression; LF_DEM's own "particle pressure" column is the 3D
  formula and is not used). In terms of the pair virial of docs/conventions.md
  (``Σ = Σ r ⊗ f_ij``) the pair part of the shear stress is ``−6π Σ_xy/(Lx Ly)`` in σ0.

Reading is streaming (one snapshot in memory at a time with :func:`iter_lfdem_snapshots`) and
strict: a malformed file raises :class:`LFDEMFormatError` naming the file and line; a file cut
off in its last snapshot or row (a run killed while writing) drops that snapshot or row with an
:class:`LFDEMWarning` naming the file and line.

Length: about 640 lines, one foreign file format — four file kinds with their headers and
column layouts, the streaming block reader and the time-series columns are read together and
share their checks.
"""

from __future__ import annotations

import re
import warnings
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .deprecation import moved
from .errors import ParameterError
from .snapshot import Snapshot

__all__ = [
    "read_lfdem",
    "iter_lfdem_snapshots",
    "read_lfdem_timeseries",
    "lfdem_files",
    "LFDEMRun",
    "LFDEMHeader",
    "LFDEMFormatError",
    "LFDEMWarning",
]

_KINDS = ("par", "int", "data", "st")
_FILE_RE = re.compile(r"^(par|int|data|st)_(.+)\.dat$")
_COLUMN_RE = re.compile(r"^#\s*(\d+)(?:\s*-\s*(\d+))?\s*:\s*(.*)$")
_SNAP_RE = re.compile(r"^#\s*(cumulated strain|shear disp|shear rate|target stress)\s*:\s*(\S+)\s*$")
_SNAP_KEYS = {
    "cumulated strain": "strain",
    "shear disp": "shear_disp",
    "shear rate": "shear_rate",
    "target stress": "target_stress",
}

#: Expected column layout: (number of columns, {0-based column: word its description contains}).
PAR_COLUMNS = (15, {0: "index", 1: "radius", 2: "position", 5: "velocity", 8: "angular velocity"})
INT_COLUMNS = (
    17,
    {
        0: "label",
        1: "label",
        2: "contact state",
        3: "normal vector",
        6: "gap",
        7: "lubrication",
        8: "lubrication",
        11: "contact force",
        12: "contact force",
        15: "repulsive",
    },
)

#: data_ columns kept in the time series: LF_DEM description → (our name, units).
DATA_COLUMNS = {
    "time": ("time", "6*pi*eta0*a^2/F0"),
    "cumulated shear strain": ("strain", "1"),
    "shear rate": ("shear_rate", "F0/(6*pi*eta0*a^2)"),
    "viscosity": ("viscosity", "eta0"),
    "viscosity(contact)": ("viscosity_contact", "eta0"),
    "viscosity(dashpot)": ("viscosity_dashpot", "eta0"),
    "viscosity(hydro)": ("viscosity_hydro", "eta0"),
    "viscosity(repulsion)": ("viscosity_repulsion", "eta0"),
    "n1 viscosity": ("n1_viscosity", "eta0"),
    "min gap": ("min_gap", "1"),
    "max tangential displacement": ("max_tangential_displacement", "a"),
    "contact number": ("contact_number", "1"),
    "frictional contact number": ("frictional_contact_number", "1"),
    "number of interaction": ("n_interactions", "1"),
    "max velocity": ("max_velocity", "F0/(6*pi*eta0*a)"),
    "max angular velocity": ("max_angular_velocity", "F0/(6*pi*eta0*a^2)"),
    "dt": ("dt", "6*pi*eta0*a^2/F0"),
}
_ST_PARTS = ("total", "contact", "dashpot", "hydro", "repulsion")


class LFDEMFormatError(ParameterError):
    """An LF_DEM file that cannot be read; the message names the file and line."""


class LFDEMWarning(UserWarning):
    """Something dropped while reading LF_DEM output (a cut-off snapshot or row)."""


@dataclass
class LFDEMHeader:
    """The ``#`` header of an LF_DEM output file: ``path`` (the file), ``version`` (the text
    after ``# LF_DEM version``; "" if absent), ``n_particles`` (``# np``), ``volume_fraction``
    (``# VF``, the area fraction of a 2D run), ``lx``, ``ly``, ``lz`` (``# Lx`` …, the box
    lengths in a; a 2D run has ``ly = 0`` and lies in LF_DEM's x–z plane, so our box is
    ``lx`` × ``lz``), ``flow_type`` (``# flow_type``; only ``"shear"`` is read) and ``columns``
    (the header's description of each data column, one string per column in file order). None:
    the header does not give it."""

    path: Path
    version: str = ""
    n_particles: int | None = None
    volume_fraction: float | None = None
    lx: float | None = None
    ly: float | None = None
    lz: float | None = None
    flow_type: str = ""
    columns: list[str] = field(default_factory=list)  # one description per column

    def as_dict(self) -> dict:
        """The header under LF_DEM's own keys: ``version``, ``np``, ``VF``, ``Lx``, ``Ly``,
        ``Lz`` (in a), ``flow_type`` (part of an import's ``source`` attribute; no ``path`` or
        ``columns``)."""
        return {
            "version": self.version,
            "np": self.n_particles,
            "VF": self.volume_fraction,
            "Lx": self.lx,
            "Ly": self.ly,
            "Lz": self.lz,
            "flow_type": self.flow_type,
        }


@dataclass
class LFDEMRun:
    """A whole LF_DEM run (what :func:`read_lfdem` returns): ``files`` (:func:`lfdem_files`'s
    ``{"par", "int", "data", "st"} → Path``, None where missing), ``header`` (the ``par_``
    file's header, :meth:`LFDEMHeader.as_dict`), ``snapshots`` (:class:`forcespace.Snapshot`
    list, force of i on j, our x–y axes), ``timeseries`` (column → 1D array,
    :func:`read_lfdem_timeseries`; stresses in σ0, tension-positive, see the module docstring)
    and ``timeseries_units`` (column → unit text, e.g. ``"sigma0"``)."""

    files: dict[str, Path | None]
    header: dict
    snapshots: list[Snapshot]
    timeseries: dict[str, np.ndarray]
    timeseries_units: dict[str, str]


# --------------------------------------------------------------------------------------------
# Files and headers
# --------------------------------------------------------------------------------------------


def lfdem_files(path_or_prefix) -> dict[str, Path | None]:
    """The four files of a run: ``{"par", "int", "data", "st"} → Path`` (None where missing).

    ``path_or_prefix``: ``DIR/NAME`` (the files are ``DIR/par_NAME.dat`` ...), any one of the
    four files, or a directory holding exactly one run. ``par_`` and ``int_`` are required
    (:class:`LFDEMFormatError` otherwise); a missing ``data_`` or ``st_`` gives a warning.
    """
    p = Path(path_or_prefix)
    if p.is_dir():
        runs = sorted(p.glob("par_*.dat"))
        if len(runs) != 1:
            found = ", ".join(r.name for r in runs) or "none"
            raise LFDEMFormatError(
                f"{p}: expected exactly one LF_DEM run (par_*.dat) in the directory, found {found}; give the prefix"
            )
        p = runs[0]
    m = _FILE_RE.match(p.name)
    if m:
        directory, name = p.parent, m.group(2)
    else:
        directory, name = p.parent, p.name[:-4] if p.name.endswith(".dat") else p.name
    files = {k: directory / f"{k}_{name}.dat" for k in _KINDS}
    missing = [str(f) for k, f in files.items() if k in ("par", "int") and not f.is_file()]
    if missing:
        raise LFDEMFormatError(f"LF_DEM run {directory / name}: missing required file(s) {', '.join(missing)}")
    out: dict[str, Path | None] = {}
    for k, f in files.items():
        if f.is_file():
            out[k] = f
        else:
            warnings.warn(f"{f}: missing; the time series will lack its columns", LFDEMWarning, stacklevel=2)
            out[k] = None
    return out


def _header_line(h: LFDEMHeader, line: str, lineno: int) -> None:
    m = _COLUMN_RE.match(line)
    if m:
        lo = int(m.group(1))
        hi = int(m.group(2) or lo)
        if lo != len(h.columns) + 1 or hi < lo:
            raise LFDEMFormatError(
                f"{h.path}:{lineno}: column description #{m.group(1)} out of order (expected #{len(h.columns) + 1})"
            )
        h.columns += [m.group(3).strip()] * (hi - lo + 1)
        return
    tokens = line.lstrip("#").split()
    if not tokens:
        return
    key, rest = tokens[0], tokens[1:]
    try:
        if key == "LF_DEM" and rest[:1] == ["version"]:
            h.version = " ".join(rest[1:])
        elif key == "np":
            h.n_particles = int(rest[0])
        elif key == "VF":
            h.volume_fraction = float(rest[0])
        elif key in ("Lx", "Ly", "Lz"):
            setattr(h, key.lower(), float(rest[0]))
        elif key == "flow_type":
            h.flow_type = rest[0]
    except (IndexError, ValueError):
        raise LFDEMFormatError(f"{h.path}:{lineno}: cannot read header line {line.strip()!r}") from None


def _check_header(h: LFDEMHeader, ncols: int | None, words: dict[int, str]) -> None:
    for name in ("n_particles", "lx", "ly", "lz"):
        if getattr(h, name) is None:
            raise LFDEMFormatError(f"{h.path}: header lacks '# {dict(n_particles='np').get(name, name.capitalize())}'")
    if h.ly != 0.0:
        raise LFDEMFormatError(
            f"{h.path}: a 3D LF_DEM run (Ly = {h.ly:g}); only 2D runs (x–z plane, Ly = 0) are supported"
        )
    if h.flow_type and h.flow_type != "shear":
        raise LFDEMFormatError(f"{h.path}: flow_type {h.flow_type!r}; only simple shear is supported")
    if not (h.lx > 0 and h.lz > 0 and h.n_particles > 0):
        raise LFDEMFormatError(f"{h.path}: invalid header np = {h.n_particles}, Lx = {h.lx}, Lz = {h.lz}")
    if ncols is not None and len(h.columns) != ncols:
        raise LFDEMFormatError(
            f"{h.path}: header describes {len(h.columns)} columns, expected {ncols} (another LF_DEM output format?)"
        )
    for col, word in words.items():
        if col >= len(h.columns) or word not in h.columns[col].lower():
            got = h.columns[col] if col < len(h.columns) else "nothing"
            raise LFDEMFormatError(f"{h.path}: column #{col + 1} should be the {word}, the header says {got!r}")


# --------------------------------------------------------------------------------------------
# Streaming block reader
# --------------------------------------------------------------------------------------------


@dataclass
class _Block:
    meta: dict
    rows: np.ndarray
    first_line: int
    cut_off: bool = False


def _parse_rows(path: Path, lines: list[str], linenos: list[int], ncols: int, at_eof: bool):
    """Rows of ``ncols`` floats; returns ``(array, cut_off)``. A malformed last line of the file
    is a cut-off (left out, ``cut_off=True``); anywhere else it is an error."""
    if not lines:
        return np.empty((0, ncols)), False
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("error")  # a partial read (bad token) must not pass silently
            flat = np.fromstring(" ".join(lines), dtype=np.float64, sep=" ")
        if flat.size == len(lines) * ncols:
            return flat.reshape(len(lines), ncols), False
    except (ValueError, DeprecationWarning):
        pass
    for k, (line, lineno) in enumerate(zip(lines, linenos)):
        tokens = line.split()
        bad = len(tokens) != ncols
        if not bad:
            try:
                [float(t) for t in tokens]
            except ValueError:
                bad = True
        if bad:
            if at_eof and k == len(lines) - 1:
                rows, _ = _parse_rows(path, lines[:-1], linenos[:-1], ncols, False)
                return rows, True
            raise LFDEMFormatError(f"{path}:{lineno}: expected {ncols} numbers, got {line.strip()[:80]!r}")
    raise AssertionError("unreachable")  # pragma: no cover


def _read_file(path: Path, ncols: int | None, words: dict[int, str], blocks: bool):
    """Yield the header, then (``blocks=True``) one :class:`_Block` per snapshot or
    (``blocks=False``) one block of all rows. ``ncols=None``: the header's column count. A file
    that is not UTF-8 text is refused naming it."""
    try:
        yield from _read_text_file(path, ncols, words, blocks)
    except UnicodeDecodeError as e:
        raise LFDEMFormatError(
            f"{path}: not a text (UTF-8) file: {e.reason} (byte 0x{e.object[e.start]:02x})"
        ) from None


def _read_text_file(path: Path, ncols: int | None, words: dict[int, str], blocks: bool):
    header = LFDEMHeader(path)
    with open(path, encoding="utf-8") as fh:
        lineno = 0
        pending = None
        for line in fh:
            lineno += 1
            if not line.strip():
                continue
            if not line.startswith("#") or _SNAP_RE.match(line):
                pending = line
                break
            _header_line(header, line, lineno)
        _check_header(header, ncols, words)
        ncols = len(header.columns)
        yield header
        meta: dict = {}
        lines: list[str] = []
        linenos: list[int] = []
        start = lineno
        complete = len(_SNAP_KEYS)

        def finish(at_eof: bool) -> _Block:
            rows, cut = _parse_rows(path, lines, linenos, ncols, at_eof)
            return _Block(dict(meta), rows, start, cut)

        def feed(line: str, lineno: int):
            nonlocal meta, start
            m = _SNAP_RE.match(line)
            if m:
                if not blocks:
                    raise LFDEMFormatError(f"{path}:{lineno}: unexpected snapshot header in a time-series file")
                out = None
                if len(meta) == complete:  # the previous snapshot is over
                    out = finish(at_eof=False)
                    meta = {}
                    lines.clear()
                    linenos.clear()
                    start = lineno
                key = _SNAP_KEYS[m.group(1)]
                if key in meta:
                    raise LFDEMFormatError(f"{path}:{lineno}: repeated '{m.group(1)}' in one snapshot header")
                try:
                    meta[key] = float(m.group(2))
                except ValueError:
                    raise LFDEMFormatError(
                        f"{path}:{lineno}: cannot read {m.group(1)!r} value {m.group(2)!r}"
                    ) from None
                return out
            if line.startswith("#"):
                return None
            if blocks and len(meta) != complete:
                missing = sorted(set(_SNAP_KEYS.values()) - set(meta))
                raise LFDEMFormatError(
                    f"{path}:{lineno}: data line before a complete snapshot header (missing {', '.join(missing)})"
                )
            lines.append(line)
            linenos.append(lineno)
            return None

        if pending is not None:
            out = feed(pending, lineno)
            if out is not None:
                yield out
        ready = not blocks or len(meta) == complete
        append, append_no = lines.append, linenos.append
        for line in fh:
            lineno += 1
            if line[0] != "#" and ready:  # fast path: a data line
                if not line.isspace():
                    append(line)
                    append_no(lineno)
                continue
            if line.isspace():
                continue
            out = feed(line, lineno)
            ready = not blocks or len(meta) == complete
            if out is not None:
                yield out
        if not blocks or len(meta) == complete:
            yield finish(at_eof=True)
        elif meta:
            yield _Block(dict(meta), None, start, True)  # cut off inside the snapshot header


class _Peek:
    """An iterator with one element of look-ahead."""

    _END = object()

    def __init__(self, it):
        self._it = iter(it)
        self._next = next(self._it, self._END)

    def __iter__(self):
        return self

    def __next__(self):
        if self._next is self._END:
            raise StopIteration
        out, self._next = self._next, next(self._it, self._END)
        return out

    def at_end(self) -> bool:
        return self._next is self._END


# --------------------------------------------------------------------------------------------
# Snapshots
# --------------------------------------------------------------------------------------------


def _check_same_run(a: LFDEMHeader, b: LFDEMHeader) -> None:
    for name in ("n_particles", "lx", "lz"):
        if getattr(a, name) != getattr(b, name):
            raise LFDEMFormatError(
                f"{b.path}: {name} = {getattr(b, name)} differs from {a.path} ({getattr(a, name)}): not the same run"
            )


def _snapshot(par: _Block, inter: _Block, h: LFDEMHeader, files: dict) -> Snapshot:
    n = h.n_particles
    rows = par.rows
    where = f"{files['par']}:{par.first_line}"
    if not np.array_equal(rows[:, 0], np.arange(n)):
        raise LFDEMFormatError(f"{where}: particle indices are not 0..{n - 1} in order")
    if np.any(rows[:, 3] != 0.0) or np.any(rows[:, 6] != 0.0):
        raise LFDEMFormatError(
            f"{where}: non-zero y positions or velocities: a 3D run; only 2D (x–z plane) is supported"
        )
    for key in ("strain", "shear_disp"):
        if not np.isclose(par.meta[key], inter.meta[key], rtol=1e-9, atol=1e-9):
            raise LFDEMFormatError(
                f"{files['int']}:{inter.first_line}: snapshot {key} {inter.meta[key]} does not match "
                f"{where} ({par.meta[key]}): par_ and int_ files out of step"
            )
    radii = rows[:, 1]
    pos = rows[:, [2, 4]]
    vel = rows[:, [5, 7]]
    omega = -rows[:, 9]
    r = inter.rows
    iw = f"{files['int']}:{inter.first_line}"
    ij = r[:, :2]
    if np.any(ij != np.round(ij)) or (len(r) and (ij.min() < 0 or ij.max() >= n)):
        raise LFDEMFormatError(f"{iw}: pair labels must be integers in 0..{n - 1}")
    pairs = ij.astype(np.int64)
    state = r[:, 2]
    if np.any(~np.isin(state, (0, 1, 2, 3))):
        raise LFDEMFormatError(f"{iw}: contact states must be 0, 1, 2 or 3")
    if np.any(r[:, [4, 9, 13]] != 0.0):
        raise LFDEMFormatError(f"{iw}: non-zero y components of pair vectors: a 3D run; only 2D is supported")
    nvec = r[:, [3, 5]]
    f_lub_t, f_c_t = r[:, [8, 10]], r[:, [12, 14]]
    forces = {
        "contact_normal": r[:, 11, None] * nvec,
        "contact_tangential": -f_c_t,
        "repulsion": r[:, 15, None] * nvec,
        "lubrication": r[:, 7, None] * nvec - f_lub_t,
    }
    cell = np.array([[h.lx, par.meta["shear_disp"]], [0.0, h.lz]])
    snap = Snapshot.from_arrays(
        pos,
        radii,
        cell,
        pairs,
        forces,
        state.astype(np.int8),
        velocities=vel,
        angular_velocities=omega,
        strain=par.meta["strain"],
        shear_rate=par.meta["shear_rate"],
        stress=par.meta["target_stress"],
        meta={
            "source": "LF_DEM",
            "lfdem_version": h.version,
            "par_file": str(files["par"]),
            "par_line": par.first_line,
            "int_file": str(files["int"]),
            "int_line": inter.first_line,
            "volume_fraction": h.volume_fraction,
            "origin": "centred (LF_DEM origin_zero_flow)",
        },
    )
    if snap.n_pairs:
        d = snap.pair_vectors()
        dist = np.hypot(d[:, 0], d[:, 1])
        mismatch = float(np.max(np.abs(d / dist[:, None] - nvec)))
        if mismatch > 1e-3:
            k = int(np.argmax(np.abs(d / dist[:, None] - nvec).max(axis=1)))
            warnings.warn(
                f"{files['int']}: snapshot at line {inter.first_line}: pair {tuple(pairs[k])} normal differs from the "
                f"positions' minimum image by {mismatch:.3g} (geometry convention or data problem)",
                LFDEMWarning,
                stacklevel=3,
            )
    return snap


def iter_lfdem_snapshots(
    path_or_prefix, files: dict | None = None, n_interactions: dict[float, int] | None = None
) -> Iterator[Snapshot]:
    """Stream the snapshots of an LF_DEM run (par_ + int_ files), one :class:`Snapshot` at a
    time (see the module docstring for the mapping).

    ``path_or_prefix``: as for :func:`read_lfdem` (``DIR/NAME``, one of the run's files, or a
    directory holding one run); ``files``: the run's files as :func:`lfdem_files` gives them
    (None: found from ``path_or_prefix``).

    A last snapshot cut off in either file (a run killed while writing) is dropped with an
    :class:`LFDEMWarning`. ``n_interactions`` (strain → the ``data_`` file's "number of
    interaction", read automatically by :func:`read_lfdem`) detects an ``int_`` snapshot that
    lost whole lines: the last one is dropped with a warning, any other is an error.
    """
    files = files or lfdem_files(path_or_prefix)
    par_it = _Peek(_read_file(files["par"], *PAR_COLUMNS, blocks=True))
    int_it = _Peek(_read_file(files["int"], *INT_COLUMNS, blocks=True))
    hp, hi = next(par_it), next(int_it)
    _check_same_run(hp, hi)
    n = hp.n_particles
    for par in par_it:
        last = par_it.at_end()
        got = "a partial header" if par.rows is None else f"{len(par.rows)} of {n} particles"
        if par.cut_off or len(par.rows) < n:
            if last:
                warnings.warn(
                    f"{files['par']}:{par.first_line}: last snapshot cut off ({got}); dropped",
                    LFDEMWarning,
                    stacklevel=2,
                )
                break
            raise LFDEMFormatError(f"{files['par']}:{par.first_line}: snapshot has {got}")
        if len(par.rows) > n:
            raise LFDEMFormatError(
                f"{files['par']}:{par.first_line}: snapshot has {len(par.rows)} particles, expected {n}"
            )
        inter = next(int_it, None)
        if inter is None:
            warnings.warn(
                f"{files['int']}: ends before the snapshot at strain {par.meta['strain']:g} "
                f"({files['par']}:{par.first_line}); dropped",
                LFDEMWarning,
                stacklevel=2,
            )
            break
        int_last = int_it.at_end()
        if inter.cut_off:
            if not int_last:  # cannot happen: a malformed line before the end is an error
                raise LFDEMFormatError(f"{files['int']}:{inter.first_line}: malformed snapshot")  # pragma: no cover
            warnings.warn(
                f"{files['int']}:{inter.first_line}: last snapshot cut off; dropped", LFDEMWarning, stacklevel=2
            )
            break
        expected = None if n_interactions is None else _lookup(n_interactions, inter.meta["strain"])
        if expected is not None and expected != len(inter.rows):
            msg = (
                f"{files['int']}:{inter.first_line}: snapshot at strain {inter.meta['strain']:g} lists "
                f"{len(inter.rows)} pairs, {files['data']} reports {expected} interactions"
            )
            if int_last:
                warnings.warn(msg + " (file cut off?); dropped", LFDEMWarning, stacklevel=2)
                break
            raise LFDEMFormatError(msg)
        yield _snapshot(par, inter, hp, files)
    rest = sum(1 for _ in int_it)
    if rest:
        warnings.warn(
            f"{files['int']}: {rest} snapshot(s) beyond the last complete one of {files['par']}; dropped",
            LFDEMWarning,
            stacklevel=2,
        )


def _lookup(table: dict[float, int], strain: float) -> int | None:
    for g, v in table.items():
        if abs(g - strain) <= 1e-9 * max(1.0, abs(strain)):
            return v
    return None


# --------------------------------------------------------------------------------------------
# Time series
# --------------------------------------------------------------------------------------------


def _series(path: Path, required: dict[int, str]) -> tuple[LFDEMHeader, np.ndarray]:
    it = _read_file(path, None, required, blocks=False)
    h = next(it)
    blk = next(it)
    if blk.cut_off:
        warnings.warn(f"{path}: last row cut off; dropped", LFDEMWarning, stacklevel=3)
    return h, blk.rows


def _components(desc: str, path: Path, col: int) -> list[str]:
    m = re.search(r"\(([^)]*)\)", desc)
    if not m:
        raise LFDEMFormatError(f"{path}: column #{col + 1} {desc!r} does not name its tensor components")
    return [c.strip() for c in m.group(1).split(",")]


def read_lfdem_timeseries(files: dict) -> tuple[dict[str, np.ndarray], dict[str, str]]:
    """The time series of a run (``data_`` and ``st_`` files, whichever exist) as columns and
    units (see :data:`DATA_COLUMNS`; from ``st_``: ``shear_stress``, ``shear_stress_<part>`` for
    contact, dashpot, hydro and repulsion, ``N1``, ``particle_pressure``, ``particle_pressure_<part>``,
    all in σ0, see the module docstring for signs)."""
    cols: dict[str, np.ndarray] = {}
    units: dict[str, str] = {}
    lengths = {}
    if files.get("data") is not None:
        h, rows = _series(files["data"], {0: "time", 1: "strain", 2: "shear rate"})
        for k, desc in enumerate(h.columns):
            key = desc.strip().lower()
            if key in DATA_COLUMNS and DATA_COLUMNS[key][0] not in cols:
                name, unit = DATA_COLUMNS[key]
                cols[name], units[name] = rows[:, k], unit
                if name == "n_interactions":  # a count
                    cols[name] = rows[:, k].astype(np.int64)
        lengths["data"] = len(rows)
    if files.get("st") is not None:
        h, rows = _series(files["st"], {0: "time", 1: "strain", 2: "rate"})
        found = {}
        for k, desc in enumerate(h.columns):
            low = desc.lower()
            for part in _ST_PARTS:
                if low.startswith(part) and "stress" in low and part not in found:
                    comps = _components(desc, files["st"], k)
                    found[part] = {c: k + i for i, c in enumerate(comps)}
        missing = [p for p in _ST_PARTS if p not in found or not {"xx", "xz", "zz"} <= set(found[p])]
        if missing:
            raise LFDEMFormatError(f"{files['st']}: no (xx, xz, zz) columns for the {', '.join(missing)} stress")
        st = {}
        st["time"], st["strain"], st["shear_rate"] = rows[:, 0], rows[:, 1], rows[:, 2]
        for part, c in found.items():
            suffix = "" if part == "total" else f"_{part}"
            st[f"shear_stress{suffix}"] = rows[:, c["xz"]]
            st[f"particle_pressure{suffix}"] = -(rows[:, c["xx"]] + rows[:, c["zz"]]) / 2
            if part == "total":
                st["N1"] = rows[:, c["xx"]] - rows[:, c["zz"]]
        n_st = len(rows)
        if "data" in lengths:
            n = min(n_st, lengths["data"])
            if n_st != lengths["data"]:
                warnings.warn(
                    f"{files['data']} has {lengths['data']} rows, {files['st']} {n_st}: keeping the first {n}",
                    LFDEMWarning,
                    stacklevel=2,
                )
            if not np.allclose(cols["strain"][:n], st["strain"][:n], rtol=1e-6, atol=1e-9):
                k = int(np.flatnonzero(~np.isclose(cols["strain"][:n], st["strain"][:n], rtol=1e-6, atol=1e-9))[0])
                raise LFDEMFormatError(
                    f"{files['st']}: row {k + 1} is at strain {st['strain'][k]:g}, "
                    f"{files['data']} row {k + 1} at {cols['strain'][k]:g}: files out of step"
                )
            cols = {c: a[:n] for c, a in cols.items()}
            st = {c: a[:n] for c, a in st.items()}
        for name, arr in st.items():
            if name not in cols:
                cols[name] = arr
                units[name] = {
                    "time": DATA_COLUMNS["time"][1],
                    "strain": "1",
                    "shear_rate": DATA_COLUMNS["shear rate"][1],
                    "N1": "sigma0",
                }.get(name, "sigma0")
    return cols, units


# --------------------------------------------------------------------------------------------
# Entry points
# --------------------------------------------------------------------------------------------


def read_lfdem(path_or_prefix) -> LFDEMRun:
    """Read a whole LF_DEM 2D run: its snapshots (:class:`forcespace.Snapshot`, force of i on j
    by kind, our x–y axes, the Lees–Edwards cell per snapshot) and its time series.

    ``path_or_prefix``: ``DIR/NAME`` for ``DIR/par_NAME.dat`` etc., one of the run's files, or a
    directory holding one run. Raises :class:`LFDEMFormatError` (a ``ValueError``) naming file and
    line for malformed or 3D files and missing ``par_``/``int_`` files; warns
    (:class:`LFDEMWarning`) for cut-off last snapshots/rows and missing ``data_``/``st_`` files.
    For long runs use :func:`iter_lfdem_snapshots` (streaming) or
    :func:`forcespace.lfdem_import.import_lfdem`.
    """
    files = lfdem_files(path_or_prefix)
    ts, units = read_lfdem_timeseries(files)
    snaps = list(iter_lfdem_snapshots(path_or_prefix, files, _interaction_counts(ts)))
    header = _first_header(files["par"]).as_dict()
    return LFDEMRun(files, header, snaps, ts, units)


def _interaction_counts(ts: dict) -> dict[float, int] | None:
    if "strain" not in ts or "n_interactions" not in ts:
        return None
    return {float(g): int(k) for g, k in zip(ts["strain"], ts["n_interactions"])}


def _first_header(path: Path) -> LFDEMHeader:
    return next(_read_file(path, *PAR_COLUMNS, blocks=True))


# The importer writes a results file, so it lives a layer up (docs/architecture.md):
# forcespace.lfdem_import.import_lfdem, also forcespace.import_lfdem.
__getattr__ = moved(__name__, {"import_lfdem": "forcespace.lfdem_import"})
