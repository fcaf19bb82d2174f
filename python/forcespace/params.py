"""The simulator's parameters: one source of truth, the Rust engine's parameter table.

The table is ``rust/suspension/src/param_table.rs`` (``PARAMETERS``): for each parameter its
keyword, type, default (``Params::new(stress)``), allowed range (one rule that checks a value and
says what is allowed, ``Params::validate()`` and the packing's and ``Simulation::new``'s checks
use it), units, description, kind (``physics``, ``numerics``, ``recording``) and resume rule
(``fixed``: a resumed run must give the checkpoint's value; ``free``), read at import time through
the binding (``forcespace._core.simulator_parameters``) as data. :func:`forcespace.simulate`, its
split into physics, numerics and recording (:mod:`forcespace.run`), the resume check, the
``forcespace simulate`` command and the ``[simulation]`` table of the TOML configuration derive
their names, defaults, ranges and help texts from here, so a parameter the engine gains appears in
all of them without code here.

:data:`PARAMETERS` maps each parameter (the keywords of :func:`forcespace.simulate` that reach the
engine, :data:`ENGINE_KEYWORDS`; plus ``stress``, ``phi`` and ``n`` for their ranges) to a
:class:`Parameter`. Units as in docs/conventions.md.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass

from . import _core
from .errors import ParameterError

__all__ = [
    "Parameter",
    "PARAMETERS",
    "ENGINE_KEYWORDS",
    "PHI_MAX",
    "parameters",
    "check",
    "check_number",
    "defaults",
    "keywords_of",
    "packing_shortfall",
    "FIRST_STIFFNESS_RULE",
]

#: Largest area fraction of the random packing generator (``rust/suspension/src/packing.rs``):
#: its limit, not a promise. Whether a packing gets there depends on ``n`` and the seed (at
#: φ = 0.83, measured: n = 500, 6 seeds of 6; n = 300, 5 of 6; n = 150, 9 of 10; n = 100, 7 of
#: 13; n = 48, 0 of 3, stopping at 0.806–0.821; n = 16, at 0.74–0.80), so a packing that falls
#: short says how far it got at that ``n`` and seed (:func:`packing_shortfall`).
PHI_MAX: float = float(_core.PHI_MAX)

#: The simulator's stiffness rule and integrator until 2026-12-25 (the N = 500 study's points
#: and the N = 2000 study's first three were run with it): the supplement's own band, k_n softened
#: until the largest overlap is in [1.5%, 3%] (reduced), with explicit Euler. Not in the rigid
#: limit at φ = 0.78, 3σ0 (η_r 12% ± 3% low; docs/simulator.md, "The rigid limit where friction
#: sets in"), hence today's default ([0.5%, 1%], implicit springs). ``forcespace.simulate(...,
#: **FIRST_STIFFNESS_RULE)`` reruns a trajectory of that rule bitwise.
FIRST_STIFFNESS_RULE: dict = {"min_overlap": 0.015, "max_overlap": 0.03, "integrator": "euler"}


@dataclass(frozen=True)
class Parameter:
    """One parameter of the simulator, a row of the engine's table: ``name`` (the keyword of
    :func:`forcespace.simulate`), ``default`` (None: required, or chosen by the engine),
    ``allowed`` (the engine's range text, None if unbounded), ``min``/``max`` (constant ends;
    None: unbounded, or relational) with ``min_inclusive`` / ``max_inclusive`` (whether the end
    itself is allowed), ``min_of``/``max_of`` with ``min_factor``/``max_factor`` (a relational end:
    factor × the value of parameter ``of``, e.g. ``min_overlap < 0.9 max_overlap``; the engine
    checks it with the other parameter in force), ``units``, ``doc``, ``type`` (``float``,
    ``int``, ``bool``, ``str``, ``float or None``), ``kind`` (``physics``, ``numerics``,
    ``recording``), ``resume`` (``fixed`` or ``free`` on a resume), ``home`` (``params``,
    ``simulation``: a keyword of the engine; ``stress``; ``packing``: the random packing's) and
    ``choices`` (words, for ``str``)."""

    name: str
    default: object
    allowed: str | None
    min: float | None
    min_inclusive: bool
    min_of: str | None
    min_factor: float | None
    max: float | None
    max_inclusive: bool
    max_of: str | None
    max_factor: float | None
    units: str
    doc: str
    type: str
    kind: str
    resume: str
    home: str
    choices: tuple = ()

    def contains(self, value) -> bool:
        """Whether the number ``value`` (in the parameter's ``units``) is finite and lies in the
        allowed range ``min``/``max`` (bounds included as ``min_inclusive``/``max_inclusive``
        say); a relational end (``min_of``/``max_of``) is the engine's to check, with the other
        parameters of the run."""
        v = float(value)
        if not math.isfinite(v):
            return False
        if self.min is not None and (v < self.min or (v == self.min and not self.min_inclusive)):
            return False
        if self.max is not None and (v > self.max or (v == self.max and not self.max_inclusive)):
            return False
        return True

    @property
    def range_text(self) -> str:
        """The allowed range in words (the engine's text, or the choices)."""
        if self.choices:
            return "one of " + ", ".join(self.choices)
        return self.allowed or "any value"


def parameters(stress: float = 1.0) -> dict[str, Parameter]:
    """The table at imposed stress ``stress`` (σ0; only stress-dependent defaults differ, e.g.
    ``kn_initial`` = the engine's starting stiffness at that stress)."""
    return {
        name: Parameter(name=name, **{**row, "choices": tuple(row.get("choices", ()))})
        for name, row in _core.simulator_parameters(float(stress)).items()
    }


#: The table at σ = 1σ0.
PARAMETERS: dict[str, Parameter] = parameters()

#: Keywords of the engine, in its order (the table's parameters at home in the engine's ``Params``
#: or ``Simulation``; not the run's ``stress``, nor the packing's ``phi`` and ``n``).
ENGINE_KEYWORDS: tuple[str, ...] = tuple(k for k, p in PARAMETERS.items() if p.home in ("params", "simulation"))


def keywords_of(kind: str) -> tuple[str, ...]:
    """The engine keywords (:data:`ENGINE_KEYWORDS`, in the engine's order) of kind ``kind``
    (``physics``, ``numerics`` or ``recording``) in the engine's table."""
    if kind not in {p.kind for p in PARAMETERS.values()}:
        raise ParameterError(f"unknown kind of simulator parameter {kind!r}")
    return tuple(k for k in ENGINE_KEYWORDS if PARAMETERS[k].kind == kind)


def defaults(stress: float = 1.0) -> dict:
    """Engine keyword → default at imposed stress ``stress`` (None: the engine chooses)."""
    table = parameters(stress)
    return {k: table[k].default for k in ENGINE_KEYWORDS}


def _out_of_range(name: str, value, v: float, allowed: str) -> ParameterError:
    """The one-line error of a number outside its range; an infinite or NaN one is said to be
    not finite (``stress = inf`` is not "out of range: stress > 0")."""
    if not math.isfinite(v):
        allowed = "any finite value" if allowed == "any value" else f"a finite number, {allowed}"
        return ParameterError(f"{name} = {value!r} is not finite: {allowed}")
    return ParameterError(f"{name} = {value!r} is out of range: {allowed}")


def check(name: str, value, table: dict[str, Parameter] | None = None, *, label: str | None = None):
    """``value`` checked against the engine's type and range of parameter ``name``; returns it
    converted (float, int, bool, str). Raises :class:`~forcespace.errors.ParameterError`
    naming the parameter (``label``: the name the user gave it, e.g. ``kn`` for ``kn_fixed``)
    and the allowed range, before anything runs. ``table``: the parameter table to check
    against (name → :class:`Parameter`, e.g. ``parameters(stress)``); None: :data:`PARAMETERS`
    (the table at 1 σ0)."""
    p = (table or PARAMETERS).get(name)
    if p is None:
        raise ParameterError(f"unknown simulator parameter {name!r}; allowed: {', '.join(ENGINE_KEYWORDS)}")
    name = label or name
    if value is None:
        if p.type == "float or None":
            return None
        raise ParameterError(f"{name} must be given ({p.range_text})")
    if p.type == "bool":
        if not isinstance(value, (bool, int)) or isinstance(value, int) and value not in (0, 1):
            raise ParameterError(f"{name} must be true or false, got {value!r}")
        return bool(value)
    if p.type == "str":
        if value not in p.choices:
            raise ParameterError(f"{name} must be {p.range_text}, got {value!r}")
        return str(value)
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ParameterError(f"{name} must be a number ({p.range_text}), got {value!r}") from None
    if isinstance(value, bool):
        raise ParameterError(f"{name} must be a number ({p.range_text}), got {value!r}")
    if p.type == "int":
        if not math.isfinite(v):
            raise _out_of_range(name, value, v, p.range_text)
        if v != int(v):
            raise ParameterError(f"{name} must be an integer ({p.range_text}), got {value!r}")
        if not p.contains(v):
            raise _out_of_range(name, value, v, p.range_text)
        return int(v)
    if not p.contains(v):
        raise _out_of_range(name, value, v, p.range_text)
    return v


def check_number(name: str, value, ok, allowed: str) -> float:
    """``value`` as a finite float for which ``ok(value)`` holds, else a
    :class:`~forcespace.errors.ParameterError` naming ``name`` and the range ``allowed`` (in
    words): the check of the run's own numbers (``strain``, ``transient``, a protocol's
    ``shear_rate`` …) that are not in the engine's table."""
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ParameterError(f"{name} must be a number ({allowed}), got {value!r}") from None
    if not math.isfinite(v) or not ok(v):
        raise _out_of_range(name, value, v, allowed)
    return v


def packing_shortfall(error, n: int, phi: float, seed: int) -> ParameterError | None:
    """The error of a random packing of ``n`` particles (``seed``) that stopped short of ``phi``
    (the engine's "could not be reached … (reached X)"), said as what is true: how far it got
    at that ``n`` and seed, that :data:`PHI_MAX` is the generator's limit that small systems fall
    short of, and what to change; None for any other error. (The engine's own text gave the
    allowed range ``0 < phi <= 0.83`` as if 0.83 were in reach at every ``n``.)"""
    m = re.search(r"could not be reached by the random packing \(reached ([0-9.]+)\)", str(error))
    if m is None:
        return None
    return ParameterError(
        f"phi = {phi:g} could not be reached by the random packing of n = {n} particles (seed {seed}): it got to "
        f"phi ≈ {m.group(1)}. {PHI_MAX:g} is the generator's limit, which most seeds reach only from a few hundred "
        "particles (fewer pack less densely); use a smaller phi, more particles or another seed"
    )
