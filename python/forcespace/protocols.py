"""Shear protocols (issue 15): what a run imposes — a stress or a shear rate — and how, and the
analysis of what each records. Pass one to :func:`forcespace.simulate` as ``protocol=``:

* :class:`RateControl` — steady shear at an imposed γ̇ (LF_DEM's ``-r``); the stress is measured
  and shear jamming shows as a diverging stress (outcome ``"jammed"`` once η_r = σ_xy/γ̇ stays
  above ``jam_eta`` for ``jam_steps`` steps).
* :class:`Reversal` — steady shear (rate or stress control) reversed at given strains; the
  transient after each reversal is recorded densely; :func:`reversal_transients`.
* :class:`Oscillation` — strain- or stress-controlled oscillatory shear; :func:`oscillation_moduli`
  gives G′, G″ from the first harmonic, the higher harmonics and the Lissajous data.
* :class:`Ramp` — stress steps up (and down), each held for a given strain; :func:`ramp_steps`
  gives the flow curve of each branch (the hysteresis).
* :class:`StressControl` — the default (what ``simulate`` does without a protocol).

**Strain.** The Lees–Edwards cell's strain γ (the time series' ``strain``) is the signed
deformation: it goes back after a reversal and oscillates under oscillatory shear. Schedules
(reversal strains, ramp steps), records, snapshots, checkpoints, ``transient`` and the end of the
run count the **protocol strain** Γ = ∫ d(t) γ̇ dt, the strain along the imposed direction
d = ±1 (column ``protocol_strain``): it keeps growing through a reversal, and equals γ for a
steady run. Oscillatory shear counts **cycles** ω(t − t0)/2π instead (column ``cycle``).

Units: stresses in σ0, rates and ω in F0/(6πη0a²), time in 6πη0a²/F0, moduli in σ0 (per unit
strain), viscosities in η0. Protocol objects are frozen dataclasses validated on construction;
``describe()`` is what the results file stores (``params["protocol"]``) and
:func:`from_description` reads it back. This module computes and never opens files.

Length: about 520 lines — the five protocols and the three analyses share the descriptions,
the checks and the clock conventions above; split they would each repeat them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from .averages import block_average, block_ranges, mean_error
from .errors import ParameterError
from .params import check_number as _num

__all__ = [
    "StressControl",
    "RateControl",
    "Reversal",
    "Oscillation",
    "Ramp",
    "PROTOCOL_KINDS",
    "from_description",
    "ends_itself",
    "parse_protocol",
    "oscillation_moduli",
    "reversal_transients",
    "ramp_steps",
    "harmonic",
]

#: The ``kind`` of every protocol's description.
PROTOCOL_KINDS = ("stress", "rate", "reversal", "oscillation", "ramp")


class _Protocol:
    kind = ""

    def describe(self) -> dict:
        """The protocol as stored in the results file: ``kind`` and every parameter."""
        d = {"kind": self.kind}
        for k in self.__dataclass_fields__:
            v = getattr(self, k)
            d[k] = list(v) if isinstance(v, tuple) else v
        return d

    def end(self, strain: float) -> float:
        """The clock value the run ends at, for ``simulate(strain=...)``."""
        return strain

    def resolved(self, start_time: float, start_strain: float):
        """This protocol with the run's start (time of phase zero, start of a ramp) filled in
        where it was left None (what is stored, so a resumed run keeps it)."""
        return self

    def default_transient(self, end: float, start: float = 0.0) -> float:
        """The clock left out of the summary when ``transient`` is not given: the first third
        of the run from its ``start`` (a continuation's counts from its own start)."""
        from .trajectory import default_transient

        return default_transient(end, start)

    def clock_column(self) -> str:
        """The time-series column of the protocol's clock."""
        return "protocol_strain"

    def default_record_every(self):
        """Clock between rows when ``record_every`` is not given (None: the engine's)."""
        return None

    def engine(self, *, stress: float) -> dict | None:
        """The dict ``forcespace._core.Suspension(protocol=...)`` takes (None: the default path);
        call it on a :meth:`resolved` protocol."""
        raise NotImplementedError

    def analyse(self, timeseries: dict, transient: float, integrator: str = "euler") -> dict:
        """Protocol-specific results from the time series ({} if none); ``integrator``: the
        run's (``"euler"`` or ``"pc"``)."""
        return {}


@dataclass(frozen=True)
class StressControl(_Protocol):
    """Steady shear at the imposed stress of :func:`forcespace.simulate` (the default). The run
    takes exactly the path it takes without a protocol (bitwise)."""

    kind = "stress"

    def engine(self, *, stress):
        """None: the engine's default path, steady shear at the imposed ``stress`` (σ0) that
        :func:`forcespace.simulate` passes itself."""
        return None


@dataclass(frozen=True)
class RateControl(_Protocol):
    """Steady shear at imposed rate ``shear_rate`` γ̇ (F0/(6πη0a²), > 0). The ``stress`` of
    :func:`forcespace.simulate` is then only nominal: it names the results-file point and sets
    the defaults derived from it (the starting k_n, 1000·max(σ, 1))."""

    shear_rate: float
    kind = "rate"

    def __post_init__(self):
        _num("shear_rate", self.shear_rate, lambda v: v > 0, "shear_rate > 0 (F0/(6*pi*eta0*a^2))")

    def engine(self, *, stress):
        """``{"kind": "rate", "shear_rate": γ̇}`` (F0/(6πη0a²)) for the engine; the nominal
        ``stress`` (σ0) is not used."""
        return {"kind": "rate", "shear_rate": float(self.shear_rate)}


@dataclass(frozen=True)
class Reversal(_Protocol):
    """Steady shear reversed at protocol strains ``at`` (Γ, increasing; counted like
    ``simulate``'s ``strain``, from the run's start strain). ``control``: ``"rate"`` (imposed
    ``shear_rate``) or ``"stress"`` (the ``stress`` of :func:`forcespace.simulate`, or
    ``value``). Rows every ``dense_every`` of Γ for ``dense_window`` after each reversal (and at
    the reversal), every ``record_every`` elsewhere."""

    at: tuple = ()
    control: str = "rate"
    shear_rate: float | None = None
    stress: float | None = None
    dense_every: float = 0.002
    dense_window: float = 1.0
    kind = "reversal"

    def __post_init__(self):
        try:
            at = tuple(float(x) for x in np.atleast_1d(self.at))
        except (TypeError, ValueError):
            raise ParameterError(f"at must be a list of strains, got {self.at!r}") from None
        if not at or any(not math.isfinite(x) or x <= 0 for x in at) or any(b <= a for a, b in zip(at, at[1:])):
            raise ParameterError(f"at = {self.at!r}: reversal strains must be increasing, finite and > 0")
        object.__setattr__(self, "at", at)
        if self.control not in ("rate", "stress"):
            raise ParameterError(f"control must be 'rate' or 'stress', got {self.control!r}")
        if self.control == "rate":
            if self.shear_rate is None:
                raise ParameterError("Reversal(control='rate') needs shear_rate")
            _num("shear_rate", self.shear_rate, lambda v: v > 0, "shear_rate > 0")
        elif self.shear_rate is not None:
            raise ParameterError("Reversal(control='stress') takes stress, not shear_rate")
        if self.stress is not None:
            if self.control != "stress":
                raise ParameterError("Reversal(control='rate') takes shear_rate, not stress")
            _num("stress", self.stress, lambda v: v > 0, "stress > 0 (sigma0)")
        _num("dense_every", self.dense_every, lambda v: v > 0, "dense_every > 0")
        _num("dense_window", self.dense_window, lambda v: v >= 0, "dense_window >= 0")

    def engine(self, *, stress):
        """The engine's reversal dict: ``control``, ``value`` (``shear_rate`` in F0/(6πη0a²)
        under rate control; under stress control the protocol's ``stress``, else the run's
        ``stress``, in σ0), ``at``, ``dense_every``, ``dense_window``."""
        value = self.shear_rate if self.control == "rate" else (self.stress if self.stress is not None else stress)
        return {
            "kind": "reversal",
            "control": self.control,
            "value": float(value),
            "at": [float(x) for x in self.at],
            "dense_every": float(self.dense_every),
            "dense_window": float(self.dense_window),
        }

    def analyse(self, timeseries, transient, integrator="euler"):
        """``{"reversals": ...}``: :func:`reversal_transients` of ``timeseries`` at the reversal
        strains ``at`` (``transient`` and ``integrator`` are not used)."""
        return {"reversals": reversal_transients(timeseries, self.at)}


@dataclass(frozen=True)
class Oscillation(_Protocol):
    """Oscillatory shear: ``wave="strain"``: γ(t) − γ(t0) = ``amplitude``·sin ω(t − t0) (imposed
    through the rate γ0ω cos ω(t − t0)); ``wave="stress"``: σ(t) = ``amplitude``·sin ω(t − t0)
    (σ0). ``omega`` ω in F0/(6πη0a²); ``cycles`` to run (the run's end; ``simulate``'s ``strain``
    is not used); ``points_per_cycle`` rows per cycle; every cycle resolved by at least
    ``steps_per_cycle`` steps; the first ``transient_cycles`` are left out of the moduli.
    ``start_time``: time of phase zero (None: the run's start). Snapshots, checkpoints and
    ``transient`` count cycles, from 0 at ``start_time``."""

    amplitude: float = 0.1
    omega: float = 1.0
    cycles: float = 5.0
    wave: str = "strain"
    points_per_cycle: int = 200
    steps_per_cycle: float = 1000.0
    transient_cycles: float = 1.0
    start_time: float | None = None
    kind = "oscillation"

    def __post_init__(self):
        if self.wave not in ("strain", "stress"):
            raise ParameterError(f"wave must be 'strain' or 'stress', got {self.wave!r}")
        _num("amplitude", self.amplitude, lambda v: v > 0, "amplitude > 0")
        _num("omega", self.omega, lambda v: v > 0, "omega > 0 (F0/(6*pi*eta0*a^2))")
        _num("cycles", self.cycles, lambda v: v > 0, "cycles > 0")
        _num("points_per_cycle", self.points_per_cycle, lambda v: v >= 8 and v == int(v), "an integer >= 8")
        _num(
            "steps_per_cycle",
            self.steps_per_cycle,
            lambda v: v >= self.points_per_cycle,
            "steps_per_cycle >= points_per_cycle",
        )
        _num(
            "transient_cycles", self.transient_cycles, lambda v: 0 <= v < self.cycles, "0 <= transient_cycles < cycles"
        )

    def end(self, strain):
        """The run ends at ``cycles`` plus half a row (so the last cycle's closing row is
        recorded); ``simulate``'s ``strain`` is not used."""
        # half a row past the last cycle: its closing row is recorded too
        return float(self.cycles) + 0.5 / int(self.points_per_cycle)

    def resolved(self, start_time, start_strain):
        """This oscillation with ``start_time`` (time of phase zero, 6πη0a²/F0) set to the
        run's ``start_time`` where it was None (``start_strain`` is not used)."""
        return self if self.start_time is not None else replace(self, start_time=float(start_time))

    def clock_column(self):
        """``"cycle"``: the clock is ω(t − t0)/2π, not the protocol strain."""
        return "cycle"

    def default_transient(self, end, start=0.0):
        """``transient_cycles`` (cycles of this run, its clock starting at 0; ``end`` and
        ``start`` are not used)."""
        return float(self.transient_cycles)  # cycles of this run (its clock starts at 0)

    def default_record_every(self):
        """One row every ``1/points_per_cycle`` cycle."""
        return 1.0 / int(self.points_per_cycle)

    def engine(self, *, stress):
        """The engine's oscillation dict: ``wave``, ``amplitude`` (strain, or σ0 for
        ``wave="stress"``), ``omega`` (F0/(6πη0a²)), ``start_time`` (6πη0a²/F0; call on a
        :meth:`resolved` protocol), ``steps_per_cycle``; the run's ``stress`` is not used."""
        return {
            "kind": "oscillation",
            "wave": self.wave,
            "amplitude": float(self.amplitude),
            "omega": float(self.omega),
            "start_time": float(self.start_time),
            "steps_per_cycle": float(self.steps_per_cycle),
        }

    def analyse(self, timeseries, transient, integrator="euler"):
        """:func:`oscillation_moduli` of ``timeseries`` at ``omega``, leaving out the first
        max(``transient``, ``transient_cycles``) cycles; ``integrator``: the run's
        (``"euler"`` or ``"pc"``): under Euler each row's strain is moved to the row's time by
        γ̇ dt/2 (see :func:`oscillation_moduli`)."""
        return oscillation_moduli(
            timeseries, self.omega, transient_cycles=max(transient, self.transient_cycles), euler=integrator == "euler"
        )


@dataclass(frozen=True)
class Ramp(_Protocol):
    """Stress steps ``stresses`` (σ0, > 0), each held for ``hold`` of protocol strain; with
    ``down=True`` the ramp comes back down through the same stresses (σ_1 … σ_n … σ_1, the peak
    once). The run's end is the ramp's (``simulate``'s ``strain`` is not used). Each step's
    first ``discard`` fraction is left out of its means (:func:`ramp_steps`). ``start``: the
    protocol strain the first step starts at (None: the run's start)."""

    stresses: tuple = ()
    hold: float = 2.0
    down: bool = True
    discard: float = 0.5
    start: float | None = None
    kind = "ramp"

    def __post_init__(self):
        try:
            s = tuple(float(x) for x in np.atleast_1d(self.stresses))
        except (TypeError, ValueError):
            raise ParameterError(f"stresses must be a list of stresses, got {self.stresses!r}") from None
        if not s or any(not math.isfinite(x) or x <= 0 for x in s):
            raise ParameterError(f"stresses = {self.stresses!r}: at least one, each finite and > 0 (sigma0)")
        object.__setattr__(self, "stresses", s)
        _num("hold", self.hold, lambda v: v > 0, "hold > 0 (strain)")
        _num("discard", self.discard, lambda v: 0 <= v < 1, "0 <= discard < 1")

    def sequence(self) -> tuple:
        """The stresses in the order they are imposed."""
        return self.stresses + (self.stresses[-2::-1] if self.down else ())

    def end(self, strain):
        """The protocol strain the ramp ends at: ``start`` + ``hold`` × the number of steps
        (``simulate``'s ``strain`` is not used)."""
        return (self.start or 0.0) + self.hold * len(self.sequence())

    def resolved(self, start_time, start_strain):
        """This ramp with ``start`` set to the run's ``start_strain`` (protocol strain) where
        it was None (``start_time`` is not used)."""
        return self if self.start is not None else replace(self, start=float(start_strain))

    def engine(self, *, stress):
        """The engine's ramp dict: ``stresses`` (:meth:`sequence`, σ0), ``hold`` (protocol
        strain), ``start`` (call on a :meth:`resolved` protocol); the run's ``stress`` is not
        used."""
        return {"kind": "ramp", "stresses": list(self.sequence()), "hold": float(self.hold), "start": float(self.start)}

    def analyse(self, timeseries, transient, integrator="euler"):
        """``{"steps": ...}``: :func:`ramp_steps` of ``timeseries`` over :meth:`sequence`
        (``transient`` and ``integrator`` are not used; each step drops its ``discard``
        fraction instead)."""
        return {"steps": ramp_steps(timeseries, self.sequence(), self.hold, self.start or 0.0, self.discard)}


_CLASSES = {
    "stress": StressControl,
    "rate": RateControl,
    "reversal": Reversal,
    "oscillation": Oscillation,
    "ramp": Ramp,
}


def from_description(d: dict | None):
    """The protocol object of a stored description ``d`` (the dict :meth:`describe` gave, as
    ``params["protocol"]`` of the results file; None or {}: :class:`StressControl`)."""
    if not d:
        return StressControl()
    d = dict(d)
    kind = d.pop("kind", None)
    if kind not in _CLASSES:
        raise ParameterError(f"unknown protocol kind {kind!r}; known: {', '.join(PROTOCOL_KINDS)}")
    cls = _CLASSES[kind]
    try:
        return cls(**{k: v for k, v in d.items() if k in cls.__dataclass_fields__})
    except TypeError as e:
        raise ParameterError(f"protocol {kind!r}: {e}") from None


def ends_itself(protocol) -> bool:
    """Whether ``protocol`` ends the run at an end of its own (an :class:`Oscillation`'s cycles, a
    :class:`Ramp`'s last step), so that ``simulate``'s ``strain`` is not used."""
    return isinstance(protocol, (Oscillation, Ramp))


def _floats(text: str) -> list[float]:
    try:
        return [float(x) for x in text.replace(",", " ").split()]
    except ValueError:
        raise ParameterError(f"expected numbers separated by commas, got {text!r}") from None


#: The protocols that take each option of :func:`parse_protocol`.
_OPTION_PROTOCOLS = {
    "shear_rate": ("rate", "reversal"),
    "reverse_at": ("reversal",),
    "control": ("reversal",),
    "amplitude": ("oscillation",),
    "omega": ("oscillation",),
    "cycles": ("oscillation",),
    "wave": ("oscillation",),
    "ramp": ("ramp",),
    "hold": ("ramp",),
    "up_only": ("ramp",),
}


def parse_protocol(
    kind: str | None,
    *,
    shear_rate=None,
    reverse_at=None,
    control=None,
    amplitude=None,
    omega=None,
    cycles=None,
    wave=None,
    ramp=None,
    hold=None,
    up_only=False,
):
    """The protocol of the command line's options (``forcespace simulate --protocol KIND``).

    ``kind``: ``"stress"`` or None (steady stress control), ``"rate"``, ``"reversal"``,
    ``"oscillation"`` or ``"ramp"``. Options (None: not given, the protocol's default):
    ``shear_rate`` (γ̇, F0/(6πη0a²); rate and reversal), ``reverse_at`` (text of the protocol
    strains of the reversals, separated by commas or spaces), ``control`` (a reversal's
    ``"rate"`` or ``"stress"``; default rate if ``shear_rate`` is given, else stress),
    ``amplitude`` (strain for ``wave="strain"``, σ0 for ``wave="stress"``), ``omega``
    (F0/(6πη0a²)), ``cycles``, ``wave`` (``"strain"`` or ``"stress"``) of an oscillation;
    ``ramp`` (text of the step stresses in σ0), ``hold`` (protocol strain each step is held
    for) and ``up_only`` (no way back down) of a ramp.

    An option of another protocol than ``kind`` (``--shear-rate``, ``--reverse-at``, ``--ramp``,
    … without ``--protocol``, which is a steady stress-controlled run) is refused with a
    :class:`~forcespace.errors.ParameterError` naming it and the protocols that take it: it
    would be silently ignored otherwise."""
    given = dict(
        shear_rate=shear_rate,
        reverse_at=reverse_at,
        control=control,
        amplitude=amplitude,
        omega=omega,
        cycles=cycles,
        wave=wave,
        ramp=ramp,
        hold=hold,
        up_only=up_only or None,
    )
    name = "stress" if kind is None else kind
    for option, value in given.items():
        takers = _OPTION_PROTOCOLS[option]
        if value is not None and name in PROTOCOL_KINDS and name not in takers:
            flag = "--" + option.replace("_", "-")
            also = " or ".join(f"--protocol {t}" for t in takers)
            what = "a steady stress-controlled run (no --protocol)" if name == "stress" else f"--protocol {name}"
            raise ParameterError(f"{flag} is an option of {also}, not of {what}, which would ignore it")
    if kind in (None, "stress"):
        return StressControl()
    if kind == "rate":
        if shear_rate is None:
            raise ParameterError("--protocol rate needs --shear-rate")
        return RateControl(shear_rate)
    if kind == "reversal":
        if not reverse_at:
            raise ParameterError("--protocol reversal needs --reverse-at STRAINS")
        ctl = control or ("rate" if shear_rate is not None else "stress")
        return Reversal(at=tuple(_floats(reverse_at)), control=ctl, shear_rate=shear_rate)
    if kind == "oscillation":
        kw = {
            k: v for k, v in dict(amplitude=amplitude, omega=omega, cycles=cycles, wave=wave).items() if v is not None
        }
        return Oscillation(**kw)
    if kind == "ramp":
        if not ramp:
            raise ParameterError("--protocol ramp needs --ramp STRESSES")
        kw = {"hold": hold} if hold is not None else {}
        return Ramp(stresses=tuple(_floats(ramp)), down=not up_only, **kw)
    raise ParameterError(f"unknown protocol {kind!r}; known: {', '.join(PROTOCOL_KINDS)}")


# --------------------------------------------------------------------------------------------
# analysis
# --------------------------------------------------------------------------------------------


def harmonic(t, x, omega: float, k: int = 1) -> complex:
    """Complex amplitude of the k-th harmonic of ``x(t)`` over whole cycles: ĉ_k = i (2/T) ∫ x
    e^{−ikωt} dt (trapezoidal on the given, not necessarily uniform, times), so that x = A sin(kωt
    + φ) gives ĉ_k = A e^{iφ}. ``t`` should span whole cycles; ``omega`` ω is the angular
    frequency in the inverse units of ``t`` (F0/(6πη0a²) for the simulator's time); ĉ_k is in
    the units of ``x``."""
    t = np.asarray(t, dtype=float)
    x = np.asarray(x, dtype=float)
    w = x * np.exp(-1j * k * omega * t)
    integral = np.sum(0.5 * (w[1:] + w[:-1]) * np.diff(t))
    return complex(1j * 2.0 * integral / (t[-1] - t[0]))


def oscillation_moduli(
    timeseries: dict, omega: float, *, transient_cycles: float = 1.0, harmonics: int = 7, euler: bool = True
) -> dict:
    """G′, G″ and the higher harmonics of an oscillatory run's records ``timeseries`` (columns
    ``cycle``, ``time``, ``strain``, ``shear_stress`` [σ0], ``shear_rate``, ``dt``) at angular
    frequency ``omega`` (F0/(6πη0a²)), one value per whole cycle
    after ``transient_cycles``: G* = ĉ_1(σ_xy)/ĉ_1(γ) (:func:`harmonic`), G′ = Re G*,
    G″ = Im G* (σ0; with γ = γ0 sin ωt, σ = γ0 (G′ sin ωt + G″ cos ωt)); η′ = G″/ω (η0); the
    harmonics |ĉ_k(σ)|/|ĉ_1(σ)| for k = 2 … ``harmonics``. Means and standard errors over the
    cycles. γ is the cell's strain as integrated (what deformed the suspension); a row holds the
    state at the start of its step, and under Euler (``euler``) the strain at the row's time to
    second order is γ + γ̇ dt/2 (the left Riemann sum's half-step bias, which would otherwise
    shift the phase by ω dt/2 and give G′ ≈ −G″ ω dt/2 for a purely viscous suspension). Each
    cycle's window runs from phase m to m + 1 exactly (values interpolated linearly at both
    ends).

    Returns ``{"cycles": table (cycle, G_prime, G_double_prime, strain_amplitude,
    stress_amplitude, I2/I1 …), "lissajous": table of the last whole cycle (cycle phase, strain
    about its mean, shear_rate, shear_stress), and the means: G_prime, G_prime_err,
    G_double_prime, G_double_prime_err, eta_prime, eta_prime_err, tan_delta, I<k>_I1 (+ _err),
    strain_amplitude, stress_amplitude, omega, n_cycles}``.
    """
    c = np.asarray(timeseries["cycle"], dtype=float)
    t = np.asarray(timeseries["time"], dtype=float)
    gam = np.asarray(timeseries["strain"], dtype=float)
    if euler:
        gam = gam + 0.5 * np.asarray(timeseries["shear_rate"], dtype=float) * np.asarray(timeseries["dt"], dtype=float)
    sig = np.asarray(timeseries["shear_stress"], dtype=float)
    first = int(math.ceil(transient_cycles - 1e-9))
    last = int(math.floor(c[-1])) if c.size else 0
    rows: dict[str, list] = {
        "cycle": [],
        "G_prime": [],
        "G_double_prime": [],
        "strain_amplitude": [],
        "stress_amplitude": [],
    }
    for k in range(2, harmonics + 1):
        rows[f"I{k}_I1"] = []
    for m in range(first, last):
        inner = np.nonzero((c > m) & (c < m + 1))[0]
        if inner.size < 8 or c[0] > m or c[-1] < m + 1:
            continue
        # the window [m, m + 1] exactly: the inner rows and values interpolated at both ends
        tt = np.r_[np.interp(m, c, t), t[inner], np.interp(m + 1, c, t)]

        def cut(x):
            return np.r_[np.interp(m, c, x), x[inner], np.interp(m + 1, c, x)]  # noqa: B023

        g1 = harmonic(tt, cut(gam), omega)
        s_h = [harmonic(tt, cut(sig), omega, k) for k in range(1, harmonics + 1)]
        gs = s_h[0] / g1
        rows["cycle"].append(float(m))
        rows["G_prime"].append(gs.real)
        rows["G_double_prime"].append(gs.imag)
        rows["strain_amplitude"].append(abs(g1))
        rows["stress_amplitude"].append(abs(s_h[0]))
        for k in range(2, harmonics + 1):
            rows[f"I{k}_I1"].append(abs(s_h[k - 1]) / abs(s_h[0]))
    table = {k: np.asarray(v, dtype=float) for k, v in rows.items()}
    out: dict = {"cycles": table, "omega": float(omega), "n_cycles": int(table["cycle"].size)}
    for k in rows:
        if k == "cycle":
            continue
        m, e = mean_error(table[k]) if table[k].size else (float("nan"), float("nan"))
        out[k], out[k + "_err"] = m, e
    out["eta_prime"] = out["G_double_prime"] / omega
    out["eta_prime_err"] = out["G_double_prime_err"] / omega
    out["tan_delta"] = out["G_double_prime"] / out["G_prime"] if out["G_prime"] != 0 else float("inf")
    if table["cycle"].size:
        m = int(table["cycle"][-1])
        sel = (c >= m - 1e-9) & (c <= m + 1 + 1e-9)
        out["lissajous"] = {
            "phase": c[sel] - m,
            "strain": gam[sel] - np.mean(gam[sel]),
            "shear_rate": np.asarray(timeseries["shear_rate"], dtype=float)[sel],
            "shear_stress": sig[sel],
        }
    return out


def _running_mean(g, x, width):
    """Mean of ``x`` over the rows within ``width``/2 of each row's ``g``."""
    lo = np.searchsorted(g, g - 0.5 * width, side="left")
    hi = np.searchsorted(g, g + 0.5 * width, side="right")
    c = np.r_[0.0, np.cumsum(x)]
    return (c[hi] - c[lo]) / (hi - lo)


def reversal_transients(
    timeseries: dict, at, *, before: float = 1.0, settle: float = 0.5, recoil: float = 0.02
) -> dict:
    """From ``timeseries`` (the run's columns ``protocol_strain``, ``viscosity`` [η0],
    ``shear_stress`` [σ0], ``shear_rate`` [F0/(6πη0a²)]), one row per reversal (``at``: the
    protocol strains Γ_r; the reversal is the first row at
    or past each): the viscosity η = σ_xy/γ̇ (positive when the stress follows the flow)
    before it (mean ± block error over the ``before`` strain preceding it), on the first row
    after it (the elastic recoil of the contact springs: σ_xy still has the old sign, so η < 0
    there), its minimum (of the running mean over 0.05 strain, after the first ``recoil``
    strain and within 1 strain), its recovered value (mean ± block error over the last
    ``settle`` of strain before the next reversal or the end), and the half-recovery strain:
    the first Γ − Γ_r past the minimum at which the running mean over 0.2 strain is back
    halfway from the minimum to the recovered value; and the signs (medians) of σ_xy and γ̇
    over the ``before`` strain and the first 0.2 strain after. Columns: reversal,
    protocol_strain, viscosity_before (+_err), viscosity_first_after, viscosity_min_after,
    strain_of_min, viscosity_recovered (+_err), half_recovery_strain, sign_stress_before,
    sign_stress_after, sign_rate_before, sign_rate_after."""
    g = np.asarray(timeseries["protocol_strain"], dtype=float)
    eta = np.asarray(timeseries["viscosity"], dtype=float)
    sxy = np.asarray(timeseries["shear_stress"], dtype=float)
    gd = np.asarray(timeseries["shear_rate"], dtype=float)
    at = [float(x) for x in at]
    ends = at[1:] + [float(g[-1]) + 1e-12 if g.size else 0.0]
    cols = (
        "reversal", "protocol_strain", "viscosity_before", "viscosity_before_err", "viscosity_first_after",
        "viscosity_min_after", "strain_of_min", "viscosity_recovered", "viscosity_recovered_err",
        "half_recovery_strain", "sign_stress_before", "sign_stress_after", "sign_rate_before", "sign_rate_after",
    )  # fmt: skip
    rows: dict[str, list] = {k: [] for k in cols}
    for k, (gr, ge) in enumerate(zip(at, ends)):
        pre = (g >= gr - before) & (g < gr)
        post = np.nonzero((g >= gr) & (g < ge))[0]
        if not pre.any() or post.size < 4:
            continue
        gp, ep = g[post], eta[post]
        grr = gp[0]
        b, be = block_average(eta[pre])
        fine = _running_mean(gp, ep, 0.05)
        win = np.nonzero((gp - grr >= recoil) & (gp - grr <= 1.0))[0]
        if not win.size:
            continue
        kmin = win[np.argmin(fine[win])]
        late = gp >= ge - settle
        rec, rec_e = block_average(ep[late]) if late.any() else (float("nan"), float("nan"))
        coarse = _running_mean(gp, ep, 0.2)
        half = fine[kmin] + 0.5 * (rec - fine[kmin])
        back = np.nonzero((np.arange(gp.size) >= kmin) & (coarse >= half))[0]
        after = post[gp - grr <= 0.2]
        vals = dict(
            reversal=k,
            protocol_strain=grr,
            viscosity_before=b,
            viscosity_before_err=be,
            viscosity_first_after=ep[0],
            viscosity_min_after=fine[kmin],
            strain_of_min=gp[kmin] - grr,
            viscosity_recovered=rec,
            viscosity_recovered_err=rec_e,
            half_recovery_strain=float(gp[back[0]] - grr) if back.size else float("nan"),
            sign_stress_before=np.sign(np.median(sxy[pre])),
            sign_stress_after=np.sign(np.median(sxy[after])),
            sign_rate_before=np.sign(np.median(gd[pre])),
            sign_rate_after=np.sign(np.median(gd[after])),
        )
        for c_ in cols:
            rows[c_].append(float(vals[c_]))
    return {k: np.asarray(v, dtype=float) for k, v in rows.items()}


#: Quantities averaged per ramp step (time-series columns; the first two as time averages).
RAMP_KEYS = ("shear_rate", "viscosity", "mu", "particle_pressure", "N1", "contact_number")


def _time_rate(t, g, idx, n_blocks: int = 8) -> tuple[float, float]:
    """⟨γ̇⟩_time = Δγ/Δt over the rows ``idx`` (consecutive), and the standard error of the
    same ratio over ``n_blocks`` consecutive blocks (NaN with fewer than 2 rows per block)."""
    if idx.size < 2:
        return float("nan"), float("nan")
    rate = float((g[idx[-1]] - g[idx[0]]) / (t[idx[-1]] - t[idx[0]]))
    if idx.size < 2 * n_blocks:
        return rate, float("nan")
    b = []
    for blk in block_ranges(idx, n_blocks):
        j = np.r_[blk, min(blk[-1] + 1, idx[-1])]
        b.append((g[j[-1]] - g[j[0]]) / (t[j[-1]] - t[j[0]]))
    return rate, float(np.std(b, ddof=1) / np.sqrt(n_blocks))


def ramp_steps(timeseries: dict, stresses, hold: float, start: float = 0.0, discard: float = 0.5) -> dict:
    """From ``timeseries`` (the run's columns, with ``protocol_strain`` and ``time``), one row
    per ramp step of ``stresses`` (σ0, in the order imposed), each held for ``hold`` of
    protocol strain from ``start`` (the protocol strain of the first step): its stress, branch
    (+1 up, −1 down, 0 the peak), and over the
    step's rows after its first ``discard`` fraction: the time-averaged shear rate ⟨γ̇⟩_time =
    Δγ/Δt and the viscosity σ/⟨γ̇⟩_time (what a stress-controlled rheometer measures; a row
    mean of σ/γ̇ would be ruined by the momentary backward flow near jamming), with errors of
    the same ratios over 8 blocks; and the means ± block errors of the other
    :data:`RAMP_KEYS` (rows evenly spaced in strain). Columns: step, branch, stress, rows, and
    ``<key>``, ``<key>_err``."""
    g = np.asarray(timeseries["protocol_strain"], dtype=float)
    t = np.asarray(timeseries["time"], dtype=float)
    stresses = [float(s) for s in stresses]
    peak = int(np.argmax(stresses))
    rows: dict[str, list] = {"step": [], "branch": [], "stress": [], "rows": []}
    for k in RAMP_KEYS:
        rows[k], rows[k + "_err"] = [], []
    for i, s in enumerate(stresses):
        lo = start + i * hold
        idx = np.nonzero((g >= lo + discard * hold) & (g < lo + hold))[0]
        rows["step"].append(i)
        rows["branch"].append(0 if i == peak else (1 if i < peak else -1))
        rows["stress"].append(s)
        rows["rows"].append(int(idx.size))
        rate, rate_e = _time_rate(t, g, idx)
        rows["shear_rate"].append(rate)
        rows["shear_rate_err"].append(rate_e)
        rows["viscosity"].append(s / rate if rate else float("nan"))
        rows["viscosity_err"].append(s * rate_e / rate**2 if rate else float("nan"))
        for k in RAMP_KEYS[2:]:
            m, e = block_average(np.asarray(timeseries[k], dtype=float)[idx]) if idx.size else (float("nan"),) * 2
            rows[k].append(m)
            rows[k + "_err"].append(e)
    return {k: np.asarray(v, dtype=float) for k, v in rows.items()}
