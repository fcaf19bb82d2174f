"""Pipeline configuration: TOML files and the shipped presets ``quick`` and ``paper``.

A configuration is a TOML document with the tables below (every key optional; defaults are the
``quick`` preset). Unknown tables or keys, wrong types and out-of-range values raise
:class:`ConfigError` (a ``ValueError``) whose message names the key, the value and the allowed
range — never a traceback from deep inside a stage. See docs/pipeline.md for every key.

``[study]``      ``name``, ``phi`` (list of area fractions), ``sigma`` (list of imposed shear
                 stresses, σ0), ``seed`` (the base seed; each point derives its own)
``[input]``      ``file``: an existing results file (e.g. ``forcespace import-lfdem``) whose points'
                 ``simulation/`` groups are used instead of simulating: the pipeline starts at
                 the tiling stage; ``[study] phi``/``sigma`` then select points (empty: all)
``[simulation]`` ``n_particles``, ``strain`` (total), ``transient`` (strain discarded),
                 ``snapshots`` (steady-state snapshots kept), ``extra`` (a table passed verbatim
                 to :func:`forcespace.simulate`)
``[tiling]``     ``kinds`` ("all" or a list of force kinds), ``remove_rattlers``
``[g2]``         ``h_max`` (largest |h|, mean-force units; clipped to what the box allows),
                 ``bins`` (per axis), ``radial_bins`` over ``radial_h_max``, ``fit_h_max`` (Eq. 18)
``[potential]``  ``h_hc`` (Eq. 22), ``h_co`` (Eq. 23), ``fermi_steepness``
``[montecarlo]`` ``n_vertices``, ``sigma_box`` (σ = Γ_yy of the box), ``mu_min``, ``mu_max``,
                 ``n_mu``, ``n_mc`` (configurations per μ), ``sweeps``, ``threads``
``[rheology]``   ``method`` (DST interpolation: spline | pchip | linear), ``mu_c`` ("theory"
                 or a number), ``K`` ("fit": from the Eq. 1 fit of the simulation, or a number)
``[execution]``  ``workers`` (local processes), ``scheduler`` (Dask address; empty: local),
                 ``plots`` (write the figures at the end)
"""

from __future__ import annotations

import copy
import hashlib
import json
import math
import tomllib
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

__all__ = ["ConfigError", "Config", "PRESETS", "load_config", "preset_text", "PHI_RANGE", "SIGMA_RANGE"]

#: Allowed area fractions: a dilute bound and the close packing of equal disks (π/√12).
PHI_RANGE = (0.05, 0.9069)
#: Allowed imposed shear stresses, σ0.
SIGMA_RANGE = (1e-4, 1e5)
#: Shipped presets (``python/forcespace/presets/<name>.toml``).
PRESETS = ("quick", "paper")

_FORCE_KINDS = ("contact_normal", "contact_tangential", "repulsion", "lubrication")


class ConfigError(ValueError):
    """A configuration that cannot be run; the message names the key and the allowed values."""


# schema: table -> key -> (type(s), validator or None, description of the allowed range)
def _pos(x):
    return x > 0


def _nonneg(x):
    return x >= 0


def _int_ge(n):
    return lambda x: x >= n


def _frac(x):
    return 0 < x < 1


_SCHEMA = {
    "study": {
        "name": (str, None, "a string"),
        "phi": (list, None, f"a list of area fractions in [{PHI_RANGE[0]}, {PHI_RANGE[1]})"),
        "sigma": (list, None, f"a list of stresses in [{SIGMA_RANGE[0]:g}, {SIGMA_RANGE[1]:g}] σ0"),
        "seed": (int, _nonneg, "an integer ≥ 0"),
    },
    "input": {
        "file": (str, None, "a path to a results file ('' for none)"),
    },
    "simulation": {
        "n_particles": (int, _int_ge(8), "an integer ≥ 8"),
        "strain": ((int, float), _pos, "a number > 0 (total strain)"),
        "transient": ((int, float), _nonneg, "a number ≥ 0, below strain"),
        "snapshots": (int, _int_ge(1), "an integer ≥ 1"),
        "extra": (dict, None, "a table of extra keyword arguments for forcespace.simulate"),
    },
    "tiling": {
        "kinds": ((str, list), None, f"'all' or a list among {_FORCE_KINDS}"),
        "remove_rattlers": (bool, None, "true or false"),
    },
    "g2": {
        "h_max": ((int, float), _pos, "a number > 0 (mean-force units)"),
        "bins": (int, _int_ge(4), "an integer ≥ 4"),
        "radial_bins": (int, _int_ge(4), "an integer ≥ 4"),
        "radial_h_max": ((int, float), _pos, "a number > 0 (reach of the radial g2)"),
        "fit_h_max": ((int, float), _pos, "a number > 0 (Eq. 18 fitted for |h| below it)"),
    },
    "potential": {
        "h_hc": ((int, float), _pos, "a number > 0"),
        "h_co": ((int, float), _pos, "a number > 0"),
        "fermi_steepness": ((int, float), _pos, "a number > 0"),
    },
    "montecarlo": {
        "n_vertices": (int, _int_ge(2), "an integer ≥ 2"),
        "sigma_box": ((int, float), _pos, "a number > 0"),
        "mu_min": ((int, float), _frac, "a number in (0, 1)"),
        "mu_max": ((int, float), _frac, "a number in (0, 1)"),
        "n_mu": (int, _int_ge(3), "an integer ≥ 3"),
        "n_mc": (int, _int_ge(1), "an integer ≥ 1"),
        "sweeps": (int, _int_ge(1), "an integer ≥ 1"),
        "threads": (int, _int_ge(1), "an integer ≥ 1"),
    },
    "rheology": {
        "method": (str, lambda m: m in ("spline", "pchip", "linear"), "one of spline, pchip, linear"),
        "mu_c": ((str, int, float), None, "'theory' or a number in (0, 1)"),
        "K": ((str, int, float), None, "'fit' or a number > 0"),
    },
    "execution": {
        "workers": (int, _int_ge(1), "an integer ≥ 1"),
        "scheduler": (str, None, "a Dask scheduler address like tcp://host:8786 ('' for local)"),
        "plots": (bool, None, "true or false"),
    },
}


def preset_text(name: str) -> str:
    """The TOML text of a shipped preset."""
    if name not in PRESETS:
        raise ConfigError(f"unknown preset {name!r}; available: {', '.join(PRESETS)}")
    return resources.files("forcespace.presets").joinpath(f"{name}.toml").read_text(encoding="utf-8")


def _parse(text: str, where: str) -> dict:
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise ConfigError(f"{where}: not valid TOML: {e}") from None


def _merge(base: dict, over: dict, where: str) -> dict:
    out = copy.deepcopy(base)
    for table, values in over.items():
        if table not in _SCHEMA:
            raise ConfigError(f"{where}: unknown table [{table}]; allowed: {', '.join('[' + t + ']' for t in _SCHEMA)}")
        if not isinstance(values, dict):
            raise ConfigError(f"{where}: {table} must be a table ([{table}]), got {type(values).__name__}")
        for key, v in values.items():
            if key not in _SCHEMA[table]:
                raise ConfigError(
                    f"{where}: unknown key {table}.{key}; allowed in [{table}]: {', '.join(_SCHEMA[table])}"
                )
            out.setdefault(table, {})[key] = copy.deepcopy(v)
    return out


def _check_types(d: dict, where: str) -> None:
    for table, keys in _SCHEMA.items():
        for key, (types, ok, allowed) in keys.items():
            if key not in d.get(table, {}):
                raise ConfigError(f"{where}: missing {table}.{key} ({allowed})")
            v = d[table][key]
            tt = types if isinstance(types, tuple) else (types,)
            if isinstance(v, bool) and bool not in tt:
                raise ConfigError(f"{where}: {table}.{key} = {v!r} must be {allowed}")
            if not isinstance(v, tt):
                raise ConfigError(f"{where}: {table}.{key} = {v!r} must be {allowed}")
            if ok is not None and not isinstance(v, (str, list, dict)) and not ok(v):
                raise ConfigError(f"{where}: {table}.{key} = {v!r} out of range: must be {allowed}")
            if ok is not None and isinstance(v, str) and not ok(v):
                raise ConfigError(f"{where}: {table}.{key} = {v!r} must be {allowed}")


def _numbers(v, key: str, where: str, lo: float, hi: float, hi_open: bool, unit: str) -> list[float]:
    if not isinstance(v, list):
        raise ConfigError(f"{where}: {key} must be a list")
    out = []
    for x in v:
        if isinstance(x, bool) or not isinstance(x, (int, float)) or not math.isfinite(x):
            raise ConfigError(f"{where}: {key} contains {x!r}; it must hold finite numbers")
        bad = x < lo or (x >= hi if hi_open else x > hi)
        if bad:
            rng = f"[{lo:g}, {hi:g}{')' if hi_open else ']'}"
            raise ConfigError(f"{where}: {key} value {x:g}{unit} out of range: allowed {rng}{unit}")
        out.append(float(x))
    if len(set(out)) != len(out):
        raise ConfigError(f"{where}: {key} has repeated values {v}")
    return sorted(out)


@dataclass(frozen=True)
class Config:
    """A validated configuration: ``data`` (table → key → value, every key present),
    ``source`` (where it came from), plus the grid ``phi`` and ``sigma`` (sorted)."""

    data: dict
    source: str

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
        return self.data[table]

    def stage_hash(self, *tables: str) -> str:
        """A short hash of the given tables (and the seed): a stage is redone when it changes."""
        sub = {t: self.data[t] for t in tables}
        sub["seed"] = self.data["study"]["seed"]
        return hashlib.sha256(json.dumps(sub, sort_keys=True).encode()).hexdigest()[:16]

    def to_toml(self) -> str:
        """The configuration as TOML text (round-trips through :func:`load_config`)."""
        lines = []
        for table, vals in self.data.items():
            simple = {k: v for k, v in vals.items() if not isinstance(v, dict)}
            lines.append(f"[{table}]")
            for k, v in simple.items():
                lines.append(f"{k} = {_toml_value(v)}")
            for k, v in vals.items():
                if isinstance(v, dict):
                    lines.append(f"[{table}.{k}]")
                    for kk, vv in v.items():
                        lines.append(f"{kk} = {_toml_value(vv)}")
            lines.append("")
        return "\n".join(lines)


def _toml_value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, (int, float)):
        return repr(v)
    if isinstance(v, list):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    raise ConfigError(f"cannot write {v!r} as TOML")


def load_config(path=None, *, preset: str | None = None, overrides: dict | None = None) -> Config:
    """Build a validated :class:`Config`.

    The ``quick`` preset gives every default; ``preset`` (``"quick"`` or ``"paper"``) is laid
    over it, then the TOML file at ``path``, then ``overrides`` (a nested dict, e.g. from the
    command line or a test). Raises :class:`ConfigError` naming the key and the allowed range.
    """
    base = _parse(preset_text("quick"), "preset quick")
    where = "preset quick"
    if preset is not None:
        base = _merge(base, _parse(preset_text(preset), f"preset {preset}"), f"preset {preset}")
        where = f"preset {preset}"
    if path is not None:
        p = Path(path)
        try:
            text = p.read_text(encoding="utf-8")
        except OSError as e:
            raise ConfigError(f"cannot read configuration file {p}: {e.strerror or e}") from None
        base = _merge(base, _parse(text, str(p)), str(p))
        where = str(p)
    if overrides:
        base = _merge(base, overrides, "overrides")
        where = f"{where} + overrides"
    _check_types(base, where)
    st = base["study"]
    has_input = bool(base["input"]["file"])
    st["phi"] = _numbers(st["phi"], "study.phi", where, PHI_RANGE[0], PHI_RANGE[1], True, "")
    st["sigma"] = _numbers(st["sigma"], "study.sigma", where, SIGMA_RANGE[0], SIGMA_RANGE[1], False, " σ0")
    if not has_input and (not st["phi"] or not st["sigma"]):
        raise ConfigError(f"{where}: study.phi and study.sigma must each hold at least one value")
    sim = base["simulation"]
    if sim["transient"] >= sim["strain"]:
        raise ConfigError(f"{where}: simulation.transient = {sim['transient']} must be below simulation.strain = {sim['strain']}")
    kinds = base["tiling"]["kinds"]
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
