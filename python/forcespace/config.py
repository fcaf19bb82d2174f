"""Pipeline configuration: TOML files, the shipped presets (``smoke``, ``quick``, ``reference``,
``paper``), and one frozen dataclass per TOML table.

A configuration is a TOML document with the tables below (every key optional; defaults are the
``smoke`` preset, ``python/forcespace/presets/smoke.toml``, which every other preset is laid
over). Each table is declared once, as a
frozen dataclass whose fields carry their type and allowed range (HOOMD's ``ParameterDict``
habit): :class:`Study`, :class:`Input`, :class:`Simulation`, :class:`Tiling`, :class:`G2`,
:class:`Potential`, :class:`MonteCarlo`, :class:`Theory`, :class:`Live`, :class:`Rheology`, :class:`Execution`. Unknown tables or
keys, wrong types and out-of-range values raise :class:`ConfigError` (a
:class:`~forcespace.errors.ParameterError`) whose message names the key, the value and the
allowed range — never a traceback from deep inside a stage. The simulator's limits (the largest
φ, the ranges of ``[simulation.extra]``) are the engine's own (:mod:`forcespace.params`).

``cfg.montecarlo.n_vertices`` is an ``int``, ``cfg.g2.h_max`` a ``float``, …: the stages read the
typed tables. ``cfg.data`` is the validated plain dict (table → key → value; picklable, hashed for
the stages' idempotence, written back as ``config.toml``); ``cfg["montecarlo"]`` is that plain
table.

``[study]``      ``name``, ``phi`` (area fractions), ``sigma`` (imposed shear stresses, σ0),
                 ``seed`` (the base seed; each point derives its own)
``[input]``      ``file``: an existing results file (e.g. ``forcespace import-lfdem``) whose points'
                 ``simulation/`` groups are used instead of simulating: the pipeline starts at
                 the tiling stage; ``[study] phi``/``sigma`` then select points (empty: all).
                 The special value ``"reference"`` is the study shipped with the package
                 (:func:`forcespace.reference.reference_study_path`; :data:`REFERENCE_INPUT`)
``[simulation]`` ``n_particles``, ``strain`` (total), ``transient`` (strain discarded),
                 ``snapshots`` (steady-state snapshots kept), ``extra`` (keyword arguments of
                 :func:`forcespace.simulate`, checked against the engine's ranges)
``[tiling]``     ``edges`` (the edge set: "all" | "contact+repulsion" | {threshold = F}, F a
                 fraction of the mean |f|; :func:`forcespace.tiling.tile`), ``kinds`` ("all" or a
                 list of force kinds; only with edges = "all"), ``remove_rattlers``, ``snapshots``
                 (steady-state snapshots tiled per point, evenly spaced in strain; 0: all),
                 ``force_unit`` (the height unit of every height below: "mean" = ⟨|f|⟩ |
                 "supplement" = σ_xy·L_2000/15; :data:`TILING_FORCE_UNITS`)
``[g2]``         ``h_max`` (largest |h|, in the tilings' height unit; clipped to what the box allows),
                 ``bins`` (per axis), ``radial_bins`` over ``radial_h_max``, ``fit_h_max`` (Eq. 18)
``[potential]``  ``h_hc`` (Eq. 22), ``h_co`` (Eq. 23), ``fermi_steepness``, ``n_boot`` (bootstrap
                 resamples of g2 for the error of the spinodal diagnosis ρ_v·B), ``pairs`` ("all"
                 | "non-bonded": the vertex pairs that enter g2), ``range`` (0: h_co + 5 capped)
``[montecarlo]`` ``n_vertices``, ``sigma_box`` (σ = Γ_yy of the box), ``box`` (where σ comes from:
                 "config" = sigma_box | "data" = the point's σ_F | "supplement" = 15·√(N/2000) in
                 the supplement's unit; :func:`forcespace.pipeline.stages.box_sigma`), ``mu_min``, ``mu_max``,
                 ``n_mu``, ``n_mc`` (configurations per μ), ``sweeps``, ``threads``, ``mu_grid``
                 ("config" | "paper": [0.15, 0.85] in a box that fits the full range)
``[theory]``     ``controlled`` (run the controlled route: minutes per point), ``imc_iter``,
                 ``imc_sweeps`` (its inversion), ``npt_equil``, ``npt_sweeps`` (its NPT chains)
``[live]``       ``strain`` (0: off), ``phi``, ``sigma``, ``threads``: one live run of the
                 simulator continuing the input file's point (φ, σ) from its last snapshot for
                 ``strain``, its mean P and μ compared with the input's steady-state series
                 (:mod:`forcespace.pipeline.live`; needs ``[input] file``)
``[rheology]``   ``method`` (DST interpolation: spline | pchip | linear), ``mu_c`` ("theory"
                 or a number), ``K`` ("fit": from the Eq. 1 fit of the simulation, or a number)
``[execution]``  ``workers`` (local processes), ``scheduler`` (Dask address; empty: local),
                 ``plots`` (write the figures at the end)

Length: about 570 lines, one dataclass per table with its keys' types and ranges, the preset
chain and the cross-table checks (the engine's parameters, the packing limit, the input file)
that must all pass before the first task; splitting them would split the one place a key is
defined.
"""

from __future__ import annotations

import copy
import dataclasses
import hashlib
import json
import math
import tomllib
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path

from . import params as _params
from .errors import ParameterError
from .snapshot import FORCE_KINDS

__all__ = [
    "ConfigError",
    "Config",
    "PRESETS",
    "load_config",
    "preset_text",
    "PHI_RANGE",
    "SIGMA_RANGE",
    "TABLES",
    "REFERENCE_INPUT",
    "REFERENCE_INPUTS",
    "TILING_FORCE_UNITS",
    "resolve_input",
    "Study",
    "Input",
    "Simulation",
    "Tiling",
    "G2",
    "Potential",
    "MonteCarlo",
    "Theory",
    "Live",
    "Rheology",
    "Execution",
]

#: Area fractions a simulated study may use: a dilute bound and the random packing's largest φ
#: (the engine's, :data:`forcespace.params.PHI_MAX`), both included.
PHI_RANGE = (0.05, _params.PHI_MAX)
#: Area fractions of points taken from an input file (any packing: open interval).
INPUT_PHI_RANGE = (0.0, 1.0)
#: Allowed imposed shear stresses, σ0.
SIGMA_RANGE = (1e-4, 1e5)
#: Shipped presets (``python/forcespace/presets/<name>.toml``); the first (``smoke``) holds every
#: default and the others are laid over it.
PRESETS = ("smoke", "quick", "quick-n2000", "reference", "reference-n2000", "paper")
#: The values of ``[tiling] force_unit``: the named units of :data:`forcespace.tiling.FORCE_UNITS`
#: whose heights are of order one (``"F0"`` is not offered: the heights of ``[g2]``,
#: ``[potential]`` and ``[montecarlo]`` are read in the tilings' unit).
TILING_FORCE_UNITS = ("mean", "supplement")
#: The value of ``[input] file`` that names the reference study shipped with the package.
REFERENCE_INPUT = "reference"
#: The ``[input] file`` values that name a shipped study (:data:`forcespace.reference.STUDIES`).
REFERENCE_INPUTS = {REFERENCE_INPUT: "n500", "reference-n2000": "n2000"}

_FORCE_KINDS = tuple(FORCE_KINDS)  # in the order of forcespace.snapshot.FORCE_KINDS
#: Keywords of :func:`forcespace.simulate` that ``[simulation.extra]`` may set besides the engine's.
EXTRA_RUN_KEYWORDS = ("kn", "checkpoint_every", "chunk_steps")


class ConfigError(ParameterError):
    """A configuration that cannot be run; the message names the key and the allowed values."""


# ----------------------------------------------------------------------------- declarations
def _edge_label(v) -> str:
    from .tiling import edge_set_label

    return edge_set_label(v)


def _key(types, allowed: str, ok=None, convert=None):
    """A TOML key: accepted Python ``types`` (booleans only where ``bool`` is listed), the
    allowed range in words, a range check ``ok(value)`` and the conversion to the typed field."""
    return field(
        metadata={
            "types": types if isinstance(types, tuple) else (types,),
            "allowed": allowed,
            "ok": ok,
            "convert": convert,
        }
    )


def _pos(x):
    return x > 0


def _nonneg(x):
    return x >= 0


def _int_ge(n):
    return lambda x: x >= n


def _frac(x):
    return 0 < x < 1


_NUM = (int, float)


@dataclass(frozen=True)
class Study:
    """``[study]``: the grid and its seed — ``name`` (the study's label, printed by
    ``forcespace pipeline``), ``phi`` (the area fractions, sorted, no repeats: in
    :data:`PHI_RANGE` for a simulated study; any in (0, 1) for the points of an ``[input] file``,
    where they select points and an empty list selects all), ``sigma`` (the imposed shear
    stresses σ_xy in σ0, within :data:`SIGMA_RANGE`, sorted, no repeats; empty with an input
    file: all) and ``seed`` (the base seed, an integer ≥ 0: each point's own is a hash of it and
    the point's name, :func:`forcespace.pipeline.point_seed`; changing it redoes every
    stage)."""

    name: str = _key(str, "a string")
    phi: tuple = _key(list, f"a list of area fractions in [{PHI_RANGE[0]}, {PHI_RANGE[1]}]", convert=tuple)
    sigma: tuple = _key(list, f"a list of stresses in [{SIGMA_RANGE[0]:g}, {SIGMA_RANGE[1]:g}] σ0", convert=tuple)
    seed: int = _key(int, "an integer ≥ 0", _nonneg)


@dataclass(frozen=True)
class Input:
    """``[input]``: a results file to start from at the tiling stage ("" = simulate)."""

    file: str = _key(str, "a path to a results file, 'reference' (the shipped study) or '' for none")


@dataclass(frozen=True)
class Simulation:
    """``[simulation]``: the simulator's run at each point (units: strains dimensionless) —
    ``n_particles`` (N, an integer ≥ 8; for a simulated study checked at every φ against the
    interaction range), ``strain`` (the total strain of the run, > 0), ``transient`` (the strain
    discarded, ≥ 0 and below ``strain``: the summary's window starts there, and the analysis
    stages use the snapshots at strain ≥ it, also for an ``[input] file``), ``snapshots`` (how
    many snapshots, an integer ≥ 1, taken at the strains
    ``transient + (strain − transient)·k/snapshots``, k = 1…snapshots) and ``extra`` (the ``[simulation.extra]`` table: keyword arguments of
    :func:`forcespace.simulate`, any engine parameter of :mod:`forcespace.params` in its units
    and range, and ``kn``, ``checkpoint_every``, ``chunk_steps``)."""

    n_particles: int = _key(int, "an integer ≥ 8", _int_ge(8))
    strain: float = _key(_NUM, "a number > 0 (total strain)", _pos, float)
    transient: float = _key(_NUM, "a number ≥ 0, below strain", _nonneg, float)
    snapshots: int = _key(int, "an integer ≥ 1", _int_ge(1))
    extra: dict = _key(dict, "a table of extra keyword arguments for forcespace.simulate", convert=dict)


@dataclass(frozen=True)
class Tiling:
    """``[tiling]``: which pair forces are tiled — ``edges``, the edge set of
    :func:`forcespace.tiling.tile` as its canonical label ("all", "contact+repulsion",
    "threshold=F"), or with ``edges = "all"`` the explicit ``kinds`` (None = all) — rattler
    removal (``remove_rattlers``: drop the particles with fewer than 2 edges, repeatedly, before
    tiling), ``snapshots`` (at most that many steady-state snapshots tiled per point, evenly
    spaced in the list, the first and last kept; 0: all) and ``force_unit``, the height unit of
    the tilings and so of every height of ``[g2]``, ``[potential]`` and ``[montecarlo]``: "mean"
    (⟨|f|⟩ of the tiled edges) or "supplement" (σ_xy·ℓ, ℓ = L_2000/15: every tiling has
    Γyy = 15·√(N/2000); :func:`forcespace.tiling.resolve_force_unit`), recorded per tiling
    (``unit_name``, ``force_unit`` in F0) and in the tiling stage's summary."""

    edges: str = _key(
        (str, dict),
        "'all', 'contact+repulsion' or {threshold = F} (F >= 0: fraction of the mean |f|)",
        convert=lambda v: _edge_label(v),
    )
    kinds: tuple | None = _key(
        (str, list), f"'all' or a list among {_FORCE_KINDS}", convert=lambda v: None if v == "all" else tuple(v)
    )
    remove_rattlers: bool = _key(bool, "true or false")
    snapshots: int = _key(int, "an integer ≥ 0 (snapshots tiled per point; 0: all)", _nonneg)
    #: the height unit of the tilings, and so of every height below ([g2], [potential],
    #: [montecarlo]): one of :data:`TILING_FORCE_UNITS` (:func:`forcespace.tiling.resolve_force_unit`).
    force_unit: str = _key(
        str,
        "'mean' (the mean edge force <|f|> of the tiled edges) or 'supplement' "
        "(sigma_xy*L_2000/15: Gamma_yy = 15*sqrt(N/2000), the supplement's unit)",
        lambda v: v in TILING_FORCE_UNITS,
    )


@dataclass(frozen=True)
class G2:
    """``[g2]``: the g2 histograms (heights in the tilings' unit, ``[tiling] force_unit``) —
    the Cartesian g2 on [−``h_max``, ``h_max``]² (> 0; clipped so that √2·h_max stays below half
    the smallest width of every tiling's box) in ``bins`` × ``bins`` squares (an integer ≥ 4),
    the radial g2 in ``radial_bins`` rings (≥ 4) on |h| < ``radial_h_max`` (> 0; at most the
    clipped h_max), and the Eq. 18 fit of the radial g2 on |h| < ``fit_h_max`` (> 0)."""

    h_max: float = _key(_NUM, "a number > 0 (the tilings' height unit)", _pos, float)
    bins: int = _key(int, "an integer ≥ 4", _int_ge(4))
    radial_bins: int = _key(int, "an integer ≥ 4", _int_ge(4))
    radial_h_max: float = _key(_NUM, "a number > 0 (reach of the radial g2)", _pos, float)
    fit_h_max: float = _key(_NUM, "a number > 0 (Eq. 18 fitted for |h| below it)", _pos, float)


@dataclass(frozen=True)
class Potential:
    """``[potential]``: V2 = −ln g2 (k_B T) with the hard core (Eq. 22) and the Fermi cut-off
    (Eq. 23), heights in the tilings' unit (``[tiling] force_unit``) — the hard-core height
    ``h_hc`` (> 0), the cut-off height ``h_co`` (> 0) and its ``fermi_steepness``
    (1/height unit, > 0) (:meth:`forcespace.potential.PairPotential.from_table`); ``n_boot``
    (bootstrap resamples of the g2 over snapshots for the error of the spinodal diagnosis
    ρ_v·B; 0 or 1: none); ``pairs`` (the vertex pairs that enter g2: "all", Eq. 17, or
    "non-bonded", the pairs of faces sharing an edge left out); ``range`` (the potential's range,
    ⟨|f|⟩, ≥ 0; 0: h_co + 5 capped by the g2 table)."""

    h_hc: float = _key(_NUM, "a number > 0", _pos, float)
    h_co: float = _key(_NUM, "a number > 0", _pos, float)
    fermi_steepness: float = _key(_NUM, "a number > 0", _pos, float)
    n_boot: int = _key(int, "an integer ≥ 0 (bootstrap resamples for the error of ρ_v·B; 0 or 1: none)", _nonneg)
    pairs: str = _key(
        str, "'all' or 'non-bonded' (the vertex pairs that enter g2)", lambda v: v in ("all", "non-bonded")
    )
    range: float = _key(
        _NUM, "a number >= 0 (the potential's range, <|f|>; 0: h_co + 5 capped by the table)", _nonneg, float
    )


@dataclass(frozen=True)
class MonteCarlo:
    """``[montecarlo]``: the vertex gas (NPT run and the Eq. 28 scan), heights in the tilings'
    unit (``[tiling] force_unit``) — ``n_vertices`` (N_v, an integer ≥ 2; checked against the memory available),
    ``sigma_box`` (σ = Γ_yy = −Γ_xx of the Monte Carlo box Γ(μ) when ``box = "config"``, in
    the heights' unit, > 0), ``box`` (where σ comes from,
    :func:`forcespace.pipeline.stages.box_sigma`: "config" = ``sigma_box``; "data" = the point's
    own σ_F = (Γ_yy − Γ_xx)/2, mean over its tilings; "supplement" = the supplement's
    15·√(N/2000) in its unit, i.e. the tilings' mean Γ_yy in theirs; the Monte Carlo stage
    records the σ used and the theory stage reads it there),
    ``mu_min`` < ``mu_max`` (in (0, 1): the NPT run starts at the tilings' mean μ clipped into
    [mu_min, mu_max], and with ``mu_grid = "config"`` the Eq. 28 grid spans them), ``n_mu`` (μ
    values of the Eq. 28 grid, ≥ 3), ``n_mc`` (uniform configurations per μ of Eq. 28, ≥ 1),
    ``sweeps`` (the NPT run's production sweeps, ≥ 1, after max(sweeps/2, 10) tuned
    equilibration sweeps), ``threads`` (of the NPT run and of the Eq. 28 scan, ≥ 1) and
    ``mu_grid`` ("config": ``n_mu`` μ on [mu_min, mu_max] in the box of that σ, the μ whose
    box is narrower than twice the potential's range dropped; "paper": ``n_mu`` μ on
    [0.15, 0.85], the box grown from that σ until every μ fits the full range and N_v scaled
    with its area,
    :func:`forcespace.forcebox.paper_mu_grid`) and ``images`` (false: the minimum image, a box
    narrower than twice the range refused and such μ dropped from the Eq. 28 grid; true: the sum
    over every periodic image within the range, :class:`forcespace.vertexgas.VertexGas`, in the
    NPT run, the Eq. 28 scan and the controlled route's runs — the supplement's literal box,
    σ = 15 and h_co = 10, needs it above μ ≈ 0.5)."""

    n_vertices: int = _key(int, "an integer ≥ 2", _int_ge(2))
    sigma_box: float = _key(_NUM, "a number > 0", _pos, float)
    #: where σ of the box comes from (:func:`forcespace.pipeline.stages.box_sigma`).
    box: str = _key(
        str,
        "'config' (σ = sigma_box, in the heights' unit), 'data' (each point's own σ_F of its tilings) or "
        "'supplement' (σ = 15·√(N/2000) in the supplement's unit: the tilings' Γ_yy)",
        lambda v: v in ("config", "data", "supplement"),
    )
    mu_min: float = _key(_NUM, "a number in (0, 1)", _frac, float)
    mu_max: float = _key(_NUM, "a number in (0, 1)", _frac, float)
    n_mu: int = _key(int, "an integer ≥ 3", _int_ge(3))
    n_mc: int = _key(int, "an integer ≥ 1", _int_ge(1))
    sweeps: int = _key(int, "an integer ≥ 1", _int_ge(1))
    threads: int = _key(int, "an integer ≥ 1", _int_ge(1))
    mu_grid: str = _key(
        str,
        "'config' (n_mu on [mu_min, mu_max] in the sigma_box box, μ whose box is narrower than twice the range "
        "dropped) or 'paper' (n_mu on [0.15, 0.85], the box grown until every μ fits the full range)",
        lambda v: v in ("config", "paper"),
    )
    #: the periodic-image sum of the vertex gas (``VertexGas(..., images=True)``) in every
    #: Monte Carlo of the pipeline (NPT run, Eq. 28 scan, the controlled route's runs).
    images: bool = _key(
        bool,
        "true or false (true: a box narrower than twice the potential's range runs with the sum over every "
        "periodic image within the range instead of being refused; false: the minimum image)",
    )


@dataclass(frozen=True)
class Theory:
    """``[theory]``: the routes of the theory stage (docs/theory-validation.md). ``controlled``:
    run the controlled route (per point: the inverse Monte Carlo at the data's N_v, ``imc_iter``
    iterations of ``imc_sweeps`` NVT sweeps; per study: NPT chains of ``npt_equil`` +
    ``npt_sweeps`` sweeps from three starts at the leave-one-out pressure) — about 5 min per
    point at N_v ≈ 700 on one core, so off in the ``quick`` preset."""

    controlled: bool = _key(bool, "true or false")
    imc_iter: int = _key(int, "an integer ≥ 0 (inverse Monte Carlo iterations)", _nonneg)
    imc_sweeps: int = _key(int, "an integer ≥ 10 (NVT sweeps per iteration)", _int_ge(10))
    npt_equil: int = _key(int, "an integer ≥ 1 (NPT equilibration sweeps per start)", _int_ge(1))
    npt_sweeps: int = _key(int, "an integer ≥ 10 (NPT production sweeps per start)", _int_ge(10))


@dataclass(frozen=True)
class Live:
    """``[live]``: one short live simulation continuing the input point (``phi``, ``sigma``)
    from its last snapshot for ``strain`` (0: none), checked against the input's time series:
    ``phi`` the point's area fraction, ``sigma`` its imposed shear stress (σ0), ``strain`` the
    strain added (in [0, 5]), ``threads`` the simulator's threads (≥ 1; results bitwise
    identical for any count)."""

    strain: float = _key(_NUM, "a number in [0, 5] (strain of the live run; 0: none)", lambda x: 0 <= x <= 5, float)
    phi: float = _key(_NUM, "an area fraction in (0, 1) (a point of the input file)", _frac, float)
    sigma: float = _key(
        _NUM,
        f"a stress in [{SIGMA_RANGE[0]:g}, {SIGMA_RANGE[1]:g}] σ0",
        lambda x: SIGMA_RANGE[0] <= x <= SIGMA_RANGE[1],
        float,
    )
    threads: int = _key(int, "an integer ≥ 1", _int_ge(1))


@dataclass(frozen=True)
class Rheology:
    """``[rheology]``: the study-level analysis — ``method`` (the interpolation of η(σ) that
    finds the DST points: "spline", "pchip" or "linear", :func:`forcespace.rheology.dst_crossings`),
    ``mu_c`` (Eq. 1's μ_c, dimensionless: "theory" or a number in (0, 1)) and ``K`` (Eq. 1's
    prefactor, η0: "fit", from the Eq. 1 fit of the simulation, or a number > 0)."""

    method: str = _key(str, "one of spline, pchip, linear", lambda m: m in ("spline", "pchip", "linear"))
    mu_c: float | str = _key((str, int, float), "'theory' or a number in (0, 1)")
    K: float | str = _key((str, int, float), "'fit' or a number > 0")


@dataclass(frozen=True)
class Execution:
    """``[execution]``: where the points run — ``workers`` (local processes, ≥ 1; 1: one after
    the other in this process; not used with a scheduler), ``scheduler`` (the address of a Dask
    scheduler, e.g. ``tcp://host:8786``; "": local) and ``plots`` (write the figures when the
    sweep ends)."""

    workers: int = _key(int, "an integer ≥ 1", _int_ge(1))
    scheduler: str = _key(str, "a Dask scheduler address like tcp://host:8786 ('' for local)")
    plots: bool = _key(bool, "true or false")


#: TOML table → its dataclass.
TABLES = {
    "study": Study,
    "input": Input,
    "simulation": Simulation,
    "tiling": Tiling,
    "g2": G2,
    "potential": Potential,
    "montecarlo": MonteCarlo,
    "theory": Theory,
    "live": Live,
    "rheology": Rheology,
    "execution": Execution,
}


def _typed(table: str, values: dict):
    cls = TABLES[table]
    kw = {}
    for f in dataclasses.fields(cls):
        conv = f.metadata["convert"]
        v = values[f.name]
        kw[f.name] = conv(v) if conv is not None else v
    return cls(**kw)


# ----------------------------------------------------------------------------- input file
def resolve_input(value: str) -> str:
    """The path that ``[input] file = value`` names: ``""`` → ``""`` (simulate),
    :data:`REFERENCE_INPUT` (``"reference"``) → the study shipped with the package
    (``forcespace/data/reference-n500.h5``, :func:`forcespace.reference.reference_study_path`),
    ``"reference-n2000"`` → the shipped N = 2000 study (:data:`REFERENCE_INPUTS`), anything
    else → itself (a path, relative to the working directory). Raises :class:`ConfigError`
    saying how to get the shipped study when it is not installed."""
    if value not in REFERENCE_INPUTS:
        return value
    from .reference import reference_study_path

    try:
        return str(reference_study_path(REFERENCE_INPUTS[value]))
    except FileNotFoundError as e:
        raise ConfigError(
            f"input.file = {value!r} names a study shipped with the package, but this copy of forcespace "
            f"has none: {e}; install a release wheel (it ships the file), or set [input] file to a study "
            "file's path, or use --preset smoke (simulates, needs no data)"
        ) from None


# ----------------------------------------------------------------------------- loading
def preset_text(name: str) -> str:
    """The TOML text of the shipped preset ``name`` (one of :data:`PRESETS`;
    ``python/forcespace/presets/<name>.toml``); another name raises :class:`ConfigError`."""
    if name not in PRESETS:
        raise ConfigError(f"unknown preset {name!r}; available: {', '.join(PRESETS)}")
    return resources.files("forcespace.presets").joinpath(f"{name}.toml").read_text(encoding="utf-8")


def _parse(text: str, where: str) -> dict:
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise ConfigError(f"{where}: not valid TOML: {e}") from None


def _keys(table: str) -> list[str]:
    return [f.name for f in dataclasses.fields(TABLES[table])]


def _merge(base: dict, over: dict, where: str) -> dict:
    out = copy.deepcopy(base)
    for table, values in over.items():
        if table not in TABLES:
            raise ConfigError(f"{where}: unknown table [{table}]; allowed: {', '.join('[' + t + ']' for t in TABLES)}")
        if not isinstance(values, dict):
            raise ConfigError(f"{where}: {table} must be a table ([{table}]), got {type(values).__name__}")
        for key, v in values.items():
            if key not in _keys(table):
                raise ConfigError(
                    f"{where}: unknown key {table}.{key}; allowed in [{table}]: {', '.join(_keys(table))}"
                )
            out.setdefault(table, {})[key] = copy.deepcopy(v)
    return out


def _check_types(d: dict, where: str) -> None:
    for table, cls in TABLES.items():
        for f in dataclasses.fields(cls):
            key, tt, ok, allowed = f.name, f.metadata["types"], f.metadata["ok"], f.metadata["allowed"]
            if key not in d.get(table, {}):
                raise ConfigError(f"{where}: missing {table}.{key} ({allowed})")
            v = d[table][key]
            if isinstance(v, bool) and bool not in tt:
                raise ConfigError(f"{where}: {table}.{key} = {v!r} must be {allowed}")
            if not isinstance(v, tt):
                raise ConfigError(f"{where}: {table}.{key} = {v!r} must be {allowed}")
            if ok is not None and not isinstance(v, (str, list, dict)) and not ok(v):
                raise ConfigError(f"{where}: {table}.{key} = {v!r} out of range: must be {allowed}")
            if ok is not None and isinstance(v, str) and not ok(v):
                raise ConfigError(f"{where}: {table}.{key} = {v!r} must be {allowed}")


def _numbers(v, key: str, where: str, lo: float, hi: float, lo_open: bool, hi_open: bool, unit: str) -> list[float]:
    if not isinstance(v, list):
        raise ConfigError(f"{where}: {key} must be a list")
    out = []
    for x in v:
        if isinstance(x, bool) or not isinstance(x, (int, float)) or not math.isfinite(x):
            raise ConfigError(f"{where}: {key} contains {x!r}; it must hold finite numbers")
        bad = (x <= lo if lo_open else x < lo) or (x >= hi if hi_open else x > hi)
        if bad:
            rng = f"{'(' if lo_open else '['}{lo:g}, {hi:g}{')' if hi_open else ']'}"
            raise ConfigError(f"{where}: {key} value {x:g}{unit} out of range: allowed {rng}{unit}")
        out.append(float(x))
    if len(set(out)) != len(out):
        raise ConfigError(f"{where}: {key} has repeated values {v}")
    return sorted(out)


def _check_extra(extra: dict, where: str) -> None:
    """``[simulation.extra]``: keywords of :func:`forcespace.simulate`, values in the engine's ranges."""
    allowed = _params.ENGINE_KEYWORDS + EXTRA_RUN_KEYWORDS
    for k, v in extra.items():
        if k not in allowed:
            raise ConfigError(f"{where}: unknown key simulation.extra.{k}; allowed: {', '.join(allowed)}")
        name = "kn_fixed" if k == "kn" else k
        if name in _params.PARAMETERS:
            try:
                _params.check(name, v, label=k)
            except ParameterError as e:
                raise ConfigError(f"{where}: simulation.extra.{k}: {e}") from None


def _check_simulation(d: dict, where: str) -> None:
    """Every point's simulation as the pipeline will run it, checked by the simulator itself
    (:func:`forcespace.simulate` with ``check_only=True``: its arguments, the engine's parameters
    together, the box of ``n_particles`` at each φ against the interaction range), so that a
    configuration that cannot run fails here, before the first task, not at each point."""
    from .simulate import simulate

    sim = d["simulation"]
    tr, st = float(sim["transient"]), float(sim["strain"])
    snaps = [tr + (st - tr) * (k + 1) / sim["snapshots"] for k in range(sim["snapshots"])]
    sigmas = sorted(d["study"]["sigma"])
    for phi in d["study"]["phi"]:
        for sigma in sigmas[:1] + sigmas[-1:] if len(sigmas) > 1 else sigmas:  # σ enters only via k_n
            try:
                simulate(
                    phi,
                    sigma,
                    n=sim["n_particles"],
                    strain=st,
                    seed=0,
                    snapshot_strains=snaps,
                    transient=tr,
                    progress=False,
                    check_only=True,
                    **sim["extra"],
                )
            except ParameterError as e:
                raise ConfigError(f"{where}: [simulation] at phi = {phi:g}, sigma = {sigma:g}: {e}") from None
            except TypeError as e:  # a keyword simulate takes twice (e.g. a table key and extra)
                raise ConfigError(f"{where}: [simulation.extra]: {e}") from None


def _check_montecarlo_size(mc: dict, ex: dict, where: str) -> None:
    """``[montecarlo] n_vertices`` against the memory available now
    (:func:`forcespace.run.size.check_vertex_gas`): each local worker runs one point's Monte
    Carlo, whose Eq. 28 scan holds one configuration per thread (``threads`` μ at once)."""
    from .run.size import check_vertex_gas

    workers = 1 if ex["scheduler"] else ex["workers"]
    per_point = min(mc["threads"], mc["n_mu"])
    why = f"{workers} worker(s) × {per_point} thread(s) of the Eq. 28 scan"
    try:
        check_vertex_gas(mc["n_vertices"], workers * per_point, name="montecarlo.n_vertices", why=why)
    except ParameterError as e:
        raise ConfigError(f"{where}: {e}") from None


@dataclass(frozen=True)
class Config:
    """A validated configuration: ``data`` (table → key → value, every key present; plain and
    picklable), ``source`` (where it came from), the grid ``phi``, ``sigma`` and ``points``
    (sorted), ``input_file`` (the input file's path, ``"reference"`` resolved; "" for none), and
    one typed table per TOML table: ``study``, ``input``, ``simulation``, ``tiling``, ``g2``,
    ``potential``, ``montecarlo``, ``live``, ``rheology``, ``execution``."""

    data: dict
    source: str
    _tables: dict = field(default_factory=dict, repr=False, compare=False)

    def __post_init__(self):
        object.__setattr__(self, "_tables", {t: _typed(t, self.data[t]) for t in TABLES})

    def __getattr__(self, name: str):
        tables = self.__dict__.get("_tables")
        if tables is not None and name in tables:
            return tables[name]
        raise AttributeError(f"{type(self).__name__!r} object has no attribute {name!r}")

    @property
    def input_file(self) -> str:
        """The path of ``[input] file`` (:func:`resolve_input`: ``"reference"`` is the shipped
        study); "" when the pipeline simulates."""
        return resolve_input(self.data["input"]["file"])

    @property
    def phi(self) -> list[float]:
        """Area fractions of the grid."""
        return list(self.data["study"]["phi"])

    @property
    def sigma(self) -> list[float]:
        """Imposed shear stresses of the grid, σ0."""
        return list(self.data["study"]["sigma"])

    @property
    def points(self) -> list[tuple[float, float]]:
        """All (φ, σ) points of the grid, sorted by φ then σ."""
        return [(p, s) for p in self.phi for s in self.sigma]

    def __getitem__(self, table: str) -> dict:
        """The plain validated table (``cfg["montecarlo"]["n_vertices"]``); prefer the typed
        attribute (``cfg.montecarlo.n_vertices``)."""
        return self.data[table]

    def stage_hash(self, *tables: str) -> str:
        """A short hash of the given tables (and the seed): a stage is redone when it changes."""
        sub = {t: self.data[t] for t in tables}
        sub["seed"] = self.data["study"]["seed"]
        return hashlib.sha256(json.dumps(sub, sort_keys=True).encode()).hexdigest()[:16]

    def to_toml(self) -> str:
        """The configuration as TOML text (round-trips through :func:`load_config`), written by
        ``tomli_w``. Raises :class:`ConfigError` for a value TOML cannot hold."""
        import tomli_w

        try:
            return tomli_w.dumps(self.data)
        except TypeError as e:
            raise ConfigError(f"cannot write the configuration as TOML: {e}") from None


def load_config(path=None, *, preset: str | None = None, overrides: dict | None = None) -> Config:
    """Build a validated :class:`Config`.

    The ``smoke`` preset gives every default; ``preset`` (one of :data:`PRESETS`) is laid over
    it, then the TOML file at ``path``, then ``overrides`` (a nested dict, e.g. from the command
    line or a test). Raises :class:`ConfigError` naming the key and the allowed range, and for
    ``[input] file = "reference"`` when the shipped study is not installed (how to get it).
    """
    base = _parse(preset_text("smoke"), "preset smoke")
    where = "preset smoke"
    if preset is not None:
        base = _merge(base, _parse(preset_text(preset), f"preset {preset}"), f"preset {preset}")
        where = f"preset {preset}"
    if path is not None:
        p = Path(path)
        try:
            text = p.read_text(encoding="utf-8")
        except OSError as e:
            raise ConfigError(f"cannot read configuration file {p}: {e.strerror or e}") from None
        except UnicodeDecodeError as e:
            raise ConfigError(
                f"{p}: not a text (UTF-8) file, so not TOML: {e.reason} (byte 0x{e.object[e.start]:02x})"
            ) from None
        base = _merge(base, _parse(text, str(p)), str(p))
        where = str(p)
    if overrides:
        base = _merge(base, overrides, "overrides")
        where = f"{where} + overrides"
    _check_types(base, where)
    st = base["study"]
    has_input = bool(base["input"]["file"])
    if has_input:
        try:
            resolve_input(base["input"]["file"])
        except ConfigError as e:
            raise ConfigError(f"{where}: {e}") from None
    if base["live"]["strain"] > 0 and not has_input:
        raise ConfigError(
            f"{where}: live.strain = {base['live']['strain']} needs [input] file (the live run continues one of "
            "its points); set live.strain = 0 or an input file"
        )
    lo, hi = INPUT_PHI_RANGE if has_input else PHI_RANGE
    st["phi"] = _numbers(st["phi"], "study.phi", where, lo, hi, has_input, has_input, "")
    st["sigma"] = _numbers(st["sigma"], "study.sigma", where, SIGMA_RANGE[0], SIGMA_RANGE[1], False, False, " σ0")
    if not has_input and (not st["phi"] or not st["sigma"]):
        raise ConfigError(f"{where}: study.phi and study.sigma must each hold at least one value")
    sim = base["simulation"]
    if sim["transient"] >= sim["strain"]:
        raise ConfigError(
            f"{where}: simulation.transient = {sim['transient']} must be below simulation.strain = {sim['strain']}"
        )
    _check_extra(sim["extra"], where)
    if not has_input:
        _check_simulation(base, where)
    try:
        _edge_label(base["tiling"]["edges"])
    except ParameterError as e:
        raise ConfigError(f"{where}: tiling.edges = {base['tiling']['edges']!r}: {e}") from None
    kinds = base["tiling"]["kinds"]
    if _edge_label(base["tiling"]["edges"]) != "all" and kinds != "all":
        raise ConfigError(
            f"{where}: tiling.edges = {base['tiling']['edges']!r} selects the force kinds itself; "
            f"tiling.kinds = {kinds!r} must then be 'all'"
        )
    if isinstance(kinds, str):
        if kinds != "all":
            raise ConfigError(f"{where}: tiling.kinds = {kinds!r} must be 'all' or a list among {_FORCE_KINDS}")
    else:
        bad = [k for k in kinds if k not in _FORCE_KINDS]
        if bad or not kinds:
            raise ConfigError(f"{where}: tiling.kinds has {bad or 'no kinds'}; allowed: {_FORCE_KINDS}")
    mc = base["montecarlo"]
    if not mc["mu_min"] < mc["mu_max"]:
        raise ConfigError(f"{where}: montecarlo.mu_min = {mc['mu_min']} must be below mu_max = {mc['mu_max']}")
    _check_montecarlo_size(mc, base["execution"], where)
    rh = base["rheology"]
    if isinstance(rh["mu_c"], str):
        if rh["mu_c"] != "theory":
            raise ConfigError(f"{where}: rheology.mu_c = {rh['mu_c']!r} must be 'theory' or a number in (0, 1)")
    elif isinstance(rh["mu_c"], bool) or not 0 < rh["mu_c"] < 1:
        raise ConfigError(f"{where}: rheology.mu_c = {rh['mu_c']!r} out of range: must be in (0, 1)")
    if isinstance(rh["K"], str):
        if rh["K"] != "fit":
            raise ConfigError(f"{where}: rheology.K = {rh['K']!r} must be 'fit' or a number > 0")
    elif isinstance(rh["K"], bool) or not rh["K"] > 0:
        raise ConfigError(f"{where}: rheology.K = {rh['K']!r} out of range: must be > 0")
    sched = base["execution"]["scheduler"]
    if sched and "://" not in sched and ":" not in sched:
        raise ConfigError(f"{where}: execution.scheduler = {sched!r} is not an address like tcp://host:8786")
    return Config(base, where)
