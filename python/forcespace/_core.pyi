"""Type stub of the compiled core ``forcespace._core`` (the pyo3 bindings in ``rust/python``), for
editors and type checkers. The documented Python API is the package's modules
(:mod:`forcespace.cell`, :mod:`forcespace.simulate`, :mod:`forcespace.correlation`,
:mod:`forcespace.potential`, :mod:`forcespace.vertexgas`, :mod:`forcespace.freeenergy`,
:mod:`forcespace.params`); this is the layer underneath. Units: docs/conventions.md.
Every engine error is raised as :class:`ParameterError` or :class:`NumericalError`."""

from collections.abc import Callable
from typing import Any, Literal, TypedDict

import numpy as np
import numpy.typing as npt

__version__: str

#: Largest area fraction of the random packing generator (rust/suspension/src/packing.rs).
PHI_MAX: float

F64 = npt.NDArray[np.float64]
I64 = npt.NDArray[np.int64]
I32 = npt.NDArray[np.int32]

class ForcespaceError(Exception):
    """Any error raised by a forcespace engine; the message names the cause."""

class ParameterError(ForcespaceError, ValueError):
    """An input outside its allowed range, shape or kind."""

class NumericalError(ForcespaceError, RuntimeError):
    """A computation that could not go on (factorization, non-finite state, packing)."""

# ----------------------------------------------------------------------------- cell
class Cell:
    """Periodic parallelogram with lattice vectors a = (ax, ay), b = (bx, by)."""

    def __init__(self, ax: float, ay: float, bx: float, by: float) -> None: ...
    @staticmethod
    def lees_edwards(lx: float, ly: float, strain: float) -> Cell: ...
    def matrix(self) -> F64: ...
    @property
    def area(self) -> float: ...
    @property
    def max_cutoff(self) -> float: ...
    @property
    def widths(self) -> tuple[float, float]: ...
    def wrap(self, points: F64, box_domain: bool) -> tuple[F64, I32]: ...
    def minimum_image(self, d: F64) -> tuple[F64, I32]: ...
    def pairs_within(self, points: F64, cutoff: float) -> tuple[I64, I64, F64, F64, I32]:
        """(i, j, d, r, offsets) of every pair i < j closer than ``cutoff``."""

# ----------------------------------------------------------------------------- g2 kernel
def pair_histogram(
    gamma: F64, points: F64, grid: Literal["cartesian", "polar"], p0: float, n0: int, n1: int = 1
) -> tuple[I64, F64, float]:
    """Ordered-pair counts, bin areas and the cell area (forcespace-analysis::g2)."""

# ----------------------------------------------------------------------------- suspension
class ParameterRow(TypedDict):
    default: float | int | bool | str | None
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
    kind: Literal["physics", "numerics", "recording"]
    resume: Literal["fixed", "free"]
    home: Literal["params", "simulation", "stress", "packing"]

def simulator_parameters(stress: float = 1.0) -> dict[str, ParameterRow]:
    """The engine's parameter table (``param_table::PARAMETERS``) at ``Params::new(stress)``: per
    keyword its default, type (and ``choices``), range (constant ends ``min``/``max``, relational
    ends ``*_of``/``*_factor``, the words ``allowed``), units, doc, kind, resume rule and home."""

def random_packing(
    n: int, phi: float, seed: int, margin: float = 5e-3, progress: Callable[[int, int], Any] | None = None
) -> dict[str, Any]:
    """``{"positions": (n, 2), "radii": (n,), "l": box side}``; signals are delivered while it
    packs (a KeyboardInterrupt stops it), ``progress(stage, stages)`` is called per growth stage."""

class Suspension:
    """A running simulation (steady imposed stress, or a shear ``protocol`` dict of
    :mod:`forcespace.protocols`); ``**params``: the keywords of :func:`simulator_parameters`
    (absent or None: the engine's default).

    Two stiffnesses, two names: the parameter ``kn_fixed`` (``simulate(kn=...)``: a normal
    stiffness held for the whole run, F0/a; None: adapted) and the state's ``kn`` (this
    constructor's keyword and ``state()["kn"]``: the engine's *current* stiffness, F0/a, which
    an adapted run changes; a checkpoint carries it)."""

    def __init__(
        self,
        stress: float,
        positions: F64,
        radii: F64,
        lx: float,
        ly: float,
        *,
        strain: float = 0.0,
        time: float = 0.0,
        step: int = 0,
        kn: float | None = None,
        contact_pairs: I64 | None = None,
        contact_stretch: F64 | None = None,
        record_every: float | None = None,
        next_record: float | None = None,
        protocol: dict[str, Any] | None = None,
        protocol_strain: float | None = None,
        carry: dict[str, float] | None = None,
        pattern_pairs: I64 | None = None,
        pattern_disp: F64 | None = None,
        pattern_strain: float | None = None,
        **params: Any,
    ) -> None: ...
    def advance(self, target: float, max_steps: int) -> Literal["reached", "steps", "jammed", "stalled"]: ...
    def take_records(self) -> dict[str, F64]: ...
    def snapshot(self) -> dict[str, Any]: ...
    def state(self) -> dict[str, Any]: ...
    def set_stretch_from_forces(self, velocities: F64, gdot: float, pairs: I64, tangential: F64) -> int: ...
    @property
    def strain(self) -> float: ...
    @property
    def step(self) -> int: ...
    @property
    def time(self) -> float: ...
    @property
    def protocol_strain(self) -> float: ...
    @property
    def clock(self) -> float: ...
    def timings(self) -> tuple[list[float], int]: ...
    def solve_counts(self) -> dict[str, float]: ...

# ----------------------------------------------------------------------------- vertex gas
class VertexGasPotential:
    """Pair potential of the vertex gas (table or analytic V2, hard core, Fermi cut-off)."""

    @staticmethod
    def table(
        x0: float,
        dx: float,
        y0: float,
        dy: float,
        values: F64,
        range: float,
        h_hc: float | None = None,
        h_co: float | None = None,
        steepness: float = 3.0,
        wall: float | None = None,
        compile: bool = False,
        levels: list[tuple[float, float]] | None = None,
    ) -> VertexGasPotential: ...
    def compiled_info(self) -> tuple[list[tuple[float, float, float]], float, int] | None: ...
    @property
    def wall(self) -> float | None: ...
    @staticmethod
    def gaussian(
        amplitude: float,
        width: float,
        range: float,
        h_hc: float | None = None,
        h_co: float | None = None,
        steepness: float = 3.0,
    ) -> VertexGasPotential: ...
    @staticmethod
    def anisotropic_gaussian(
        amplitude: float,
        w1: float,
        w2: float,
        theta: float,
        range: float,
        h_hc: float | None = None,
        h_co: float | None = None,
        steepness: float = 3.0,
    ) -> VertexGasPotential: ...
    @staticmethod
    def zero(
        range: float = 0.0, h_hc: float | None = None, h_co: float | None = None, steepness: float = 3.0
    ) -> VertexGasPotential: ...
    def eval(self, h: F64) -> F64: ...
    @property
    def range(self) -> float: ...

class VertexGasSimulation:
    """NPT/NVT Metropolis of the vertex gas in the box Γ(μ)."""

    def __init__(
        self,
        potential: VertexGasPotential,
        mu: float,
        s: F64,
        sigma: float,
        pressure: float,
        lam: float,
        step: float,
        box_step: float,
        box_every: int,
        mode: Literal["checkerboard", "sequential"],
        seed: int,
        threads: int,
    ) -> None: ...
    def run(
        self,
        n_sweeps: int,
        sample_every: int,
        tune: bool,
        chunk: int,
        callback: Callable[[int], object] | None = None,
    ) -> dict[str, Any]: ...
    def scaled(self) -> F64: ...
    def heights(self) -> F64: ...
    def full_energy(self) -> float: ...
    def energy_at(self, mu: float) -> float: ...
    @property
    def mu(self) -> float: ...
    @property
    def energy(self) -> float: ...
    @property
    def step(self) -> float: ...
    @property
    def box_step(self) -> float: ...

def vg_gamma_box(mu: float, sigma: float) -> F64: ...
def vg_uniform_energies(
    potential: VertexGasPotential, mus: F64, sigma: float, nv: int, n_mc: int, seed: int, threads: int
) -> F64: ...
def vg_sample_stages(
    potential: VertexGasPotential,
    mus: F64,
    sigma: float,
    nv: int,
    lambdas: F64,
    n_equil: int,
    n_samples: int,
    thin: int,
    step: float,
    mode: Literal["checkerboard", "sequential"],
    seed: int,
    threads: int,
) -> npt.NDArray[np.float64]: ...
def vg_eps_eq28(u: F64, n_boot: int, seed: int) -> tuple[float, float]: ...
def vg_eps_staged(
    lambdas: F64, samples: F64, join: Literal["bar", "ti"], block: int, n_boot: int, seed: int
) -> tuple[float, float]: ...
