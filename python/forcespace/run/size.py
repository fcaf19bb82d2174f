"""The size bound of a run: the memory and time a run of ``n`` particles needs, estimated, and
a run refused before anything is allocated when the machine cannot hold it (docs/reliability.md,
"Size"). :class:`forcespace.run.RunDescription` checks it as it is built; the run announces the
estimate of a large run before it packs."""

from __future__ import annotations

from ..errors import ParameterError

__all__ = ["BYTES_PER_PARTICLE", "STEP_SECONDS_PER_PARTICLE", "size_estimate", "check_size", "announce_size"]


#: Memory a simulation holds per particle (bytes): its pattern pairs' blocks (~4 pairs per
#: particle, ~1 KB each) and the Cholesky factor (~12–20 3×3 blocks per particle), measured
#: at N = 500 and 2000 (docs/reliability.md, "Size").
BYTES_PER_PARTICLE = 10_000
#: Wall seconds of one step per particle on one core at N = 2000 (8.3 ms/step; the
#: factorization's fill grows it slowly with N: a lower bound for larger N).
STEP_SECONDS_PER_PARTICLE = 4.2e-6


def size_estimate(n: int) -> tuple[float, float]:
    """``(bytes, seconds per step)`` a run of ``n`` particles needs, roughly (lower bounds for
    n ≫ 2000)."""
    return BYTES_PER_PARTICLE * n, STEP_SECONDS_PER_PARTICLE * n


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
    avail = _available_memory()
    if avail is not None and mem > avail:
        raise ParameterError(
            f"n = {n}: a run needs about {mem / 2**30:.1f} GiB of memory and {avail / 2**30:.1f} GiB are available; "
            "use fewer particles"
        )
    if announce:
        announce_size(n)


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
