"""The size bound of a run: the memory and time a run of ``n`` particles needs, estimated, and
a run refused before anything is allocated when the machine cannot hold it (docs/reliability.md,
"Size"). :class:`forcespace.run.RunDescription` checks it as it is built; the run announces the
estimate of a large run before it packs.

The one home of "memory available" (:func:`available_memory`) and of the refusal above it
(:func:`check_memory`): the simulator's ``n`` here, the vertex gas's ``n_vertices``
(:func:`check_vertex_gas`: ``forcespace.VertexGas``, the Eq. 28 scan, the ``[montecarlo]``
table) and a flow curve's point count (``forcespace.flowcurve.flowcurve_estimate``)."""

from __future__ import annotations

from ..errors import ParameterError

__all__ = [
    "BYTES_PER_PARTICLE",
    "STEP_SECONDS_PER_PARTICLE",
    "BYTES_PER_VERTEX",
    "STEPS_PER_STRAIN",
    "SWEEP_STEP_SECONDS_PER_PARTICLE",
    "STEPS_PER_SECOND",
    "STEPS_RATIO_N2000",
    "TWO_AT_A_TIME",
    "step_seconds",
    "steps_ratio",
    "run_seconds",
    "size_estimate",
    "check_size",
    "announce_size",
    "available_memory",
    "check_memory",
    "check_vertex_gas",
]


#: Memory a simulation holds per particle (bytes): its pattern pairs' blocks (~4 pairs per
#: particle, ~1 KB each) and the Cholesky factor (~12–20 3×3 blocks per particle), measured
#: at N = 500 and 2000 (docs/reliability.md, "Size").
BYTES_PER_PARTICLE = 10_000
#: Wall seconds of one step per particle on one core at N = 2000 (8.3 ms/step; the
#: factorization's fill grows it slowly with N: a lower bound for larger N).
STEP_SECONDS_PER_PARTICLE = 4.2e-6
#: Simulator steps per unit strain, a grid average (measured with the quick preset, N = 48–64:
#: 8 000 at σ = 1σ0 to 70 000–100 000 at σ = 100σ0), and one core's seconds per step and
#: particle at the sizes of a sweep (≈ 1 000 steps/s at N = 64, assumed linear in N; the per-step
#: overhead makes it 4× :data:`STEP_SECONDS_PER_PARTICLE`): the cost model of a sweep
#: (:func:`run_seconds`; ``forcespace.pipeline.COST_MODEL``, docs/pipeline.md, "Cost estimate").
STEPS_PER_STRAIN = 3.0e4
SWEEP_STEP_SECONDS_PER_PARTICLE = 1.0 / (1000.0 * 64.0)
#: Memory a vertex-gas Monte Carlo holds per vertex (bytes): its scaled coordinates, the
#: neighbour bins, a sweep's order and the start's copies; measured ≈ 90 B at N_v = 10⁵ through
#: the construction and sweeps (48 B for the construction alone at 10⁶–4·10⁶), rounded up.
BYTES_PER_VERTEX = 128


def size_estimate(n: int) -> tuple[float, float]:
    """``(bytes, seconds per step)`` a run of ``n`` particles needs, roughly (lower bounds for
    n ≫ 2000)."""
    return BYTES_PER_PARTICLE * n, STEP_SECONDS_PER_PARTICLE * n


#: One core's steps per second of the simulator with its defaults in steady states, measured on
#: the 2-core development machine (issue 35, item 4): N = 64 ≈ 1 000 (the smoke preset), N = 500
#: 630 (the median of the N = 500 study's 20 reruns at 1–10σ0, 2026-12-25, two runs at a time),
#: N = 2000 100 (the N = 2000 study's points two at a time; the steps_per_second example reads
#: 116 alone and 109 beside another run). :func:`step_seconds` interpolates log-log between them
#: and extends the last segment's slope beyond (N^1.33: the factor's fill grows with N; a lower
#: bound there).
STEPS_PER_SECOND = ((64, 1000.0), (500, 630.0), (2000, 100.0))
#: Steps per strain at N = 2000 over N = 500 at the same point and defaults, measured
#: 1.0–1.25 (four points of issue 21 and the N = 2000 study's (0.78, 2σ0): 10.6k against 8.9k):
#: :func:`steps_ratio` uses 1.2 at N ≥ 2000, 1 at N ≤ 500, log-linear between.
STEPS_RATIO_N2000 = 1.2
#: Wall time of two runs at once on two cores over one alone (each run's steps per second,
#: measured 116 → 109 with the steps_per_second example at N = 2000): memory bandwidth, not cores.
TWO_AT_A_TIME = 1.06


def step_seconds(n: int) -> float:
    """One core's seconds per simulator step at ``n`` particles (:data:`STEPS_PER_SECOND`)."""
    import math

    ns = [math.log(a) for a, _ in STEPS_PER_SECOND]
    ts = [-math.log(r) for _, r in STEPS_PER_SECOND]
    x = math.log(max(int(n), 2))
    k = 0 if x <= ns[1] else len(ns) - 2 if x >= ns[-2] else max(i for i in range(len(ns) - 1) if ns[i] <= x)
    slope = (ts[k + 1] - ts[k]) / (ns[k + 1] - ns[k])
    return math.exp(ts[k] + slope * (x - ns[k]))


def steps_ratio(n: int) -> float:
    """Steps per strain at ``n`` particles over N = 500 at the same point (:data:`STEPS_RATIO_N2000`)."""
    import math

    if n <= 500:
        return 1.0
    if n >= 2000:
        return STEPS_RATIO_N2000
    return math.exp(math.log(STEPS_RATIO_N2000) * math.log(n / 500) / math.log(4))


def run_seconds(n: int, strain: float) -> float:
    """One core's seconds a stress-controlled run of ``n`` particles over ``strain`` takes at the
    grid average :data:`STEPS_PER_STRAIN` steps per strain × :func:`steps_ratio` ×
    :func:`step_seconds` (good to a factor of a few: the steps per strain depend strongly on σ
    and φ; per point: :func:`forcespace.pipeline.cost.point_seconds`)."""
    return float(strain) * STEPS_PER_STRAIN * steps_ratio(n) * step_seconds(n)


def available_memory() -> float | None:
    """Bytes of memory available now (Linux: MemAvailable), or None where unknown: the one
    source of every size check (:func:`check_memory`)."""
    return _available_memory()


def _available_memory() -> float | None:
    """Bytes of memory available now (Linux: MemAvailable), or None where unknown."""
    try:
        with open("/proc/meminfo") as f:
            for line in f:
                if line.startswith("MemAvailable:"):
                    return float(line.split()[1]) * 1024
    except OSError:
        return None
    return None


def check_size(n: int, *, announce: bool = True) -> None:
    """Refuses (``ParameterError``) a run of ``n`` particles whose estimated memory exceeds the
    memory available now, and for ``n`` ≥ 20000 prints the estimate (memory, seconds per step)
    to stderr first when ``announce``."""
    mem, _ = size_estimate(n)
    check_memory(mem, f"n = {n}: a run", "use fewer particles")
    if announce:
        announce_size(n)


def check_memory(need: float, what: str, advice: str) -> None:
    """Refuses (``ParameterError``: ``"<what> needs about X GiB of memory and Y GiB are
    available; <advice>"``) a size whose estimated memory ``need`` (bytes) exceeds the memory
    available now (:func:`available_memory`); nothing where that is unknown."""
    avail = _available_memory()
    if avail is not None and need > avail:
        raise ParameterError(
            f"{what} needs about {need / 2**30:.1f} GiB of memory and {avail / 2**30:.1f} GiB are available; {advice}"
        )


def check_vertex_gas(n_vertices: int, copies: int = 1, *, name: str = "n_vertices", why: str = "") -> None:
    """Refuses (``ParameterError``) a vertex-gas Monte Carlo of ``n_vertices`` vertices, ``copies``
    of them at once (threads of an Eq. 28 scan, workers of a pipeline: ``why`` says which),
    whose memory (:data:`BYTES_PER_VERTEX` per vertex) exceeds the memory available now."""
    n, copies = int(n_vertices), max(int(copies), 1)
    at_once = f" ({copies} at once: {why})" if copies > 1 and why else (f" ({copies} at once)" if copies > 1 else "")
    check_memory(
        float(BYTES_PER_VERTEX) * n * copies,
        f"{name} = {n}: the Monte Carlo{at_once}",
        "use fewer vertices" + (" or fewer at once" if copies > 1 else ""),
    )


def announce_size(n: int) -> None:
    """For ``n`` ≥ 20000, the estimate of :func:`size_estimate` (memory, seconds per step) on
    stderr."""
    if n >= 20_000:
        import sys

        mem, per_step = size_estimate(n)
        print(
            f"forcespace: n = {n} needs about {mem / 2**30:.2f} GiB and {per_step:.2g} s per step "
            f"(~{per_step * 4e4 / 3600:.2g} h per strain unit at 4·10⁴ steps per strain)",
            file=sys.stderr,
        )
