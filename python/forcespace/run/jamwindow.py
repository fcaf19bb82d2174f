"""Shear jamming on a window mean of the shear rate (issue 23, item 11).

The engine ends a stress-controlled run as ``jammed`` after ``jam_steps`` *consecutive* steps
with γ̇ ≤ σ/η_jam (``jam_eta``; γ̇ in 1/t0, σ in σ0, η in η0: η_r above ``jam_eta``). A crawl
near jamming has γ̇ of both signs around zero: one step above the threshold restarts the count,
and the run went on for millions of steps (7.8M at (0.78, 9.5σ0), N = 100; 1.08M at
(0.78, 100σ0), N = 500) with no strain to show for it. :class:`WindowedJam` adds the rule on the
*mean* rate: the strain advanced over the last ``jam_steps`` steps or more, divided by the time
they took,

    γ̄̇ = (γ(now) − γ(then)) / (t(now) − t(then)),    jammed if γ̄̇ ≤ σ / η_jam,

with ``then`` the latest sample at least ``jam_steps`` steps back. A flowing state is never
taken for jammed unless the viscosity averaged over the window exceeds ``jam_eta`` — the
definition of jammed that the consecutive rule applies step by step. Plain data; fed by
:class:`~forcespace.run.execute.Run` after each chunk of steps of a stress-controlled steady run.
"""

from __future__ import annotations

from collections import deque

__all__ = ["WindowedJam"]


class WindowedJam:
    """Window-mean jam test for an imposed shear stress ``stress`` (σ0 > 0), threshold viscosity
    ``jam_eta`` (η0, > 1) and window ``jam_steps`` (steps, ≥ 1). :meth:`feed` the run's
    ``(step, time, strain)`` (time in t0 = η0/σ0) as it advances; it returns True once the
    mean shear rate over a window of at least ``jam_steps`` steps is ≤ ``stress / jam_eta``.
    :attr:`window` is then ``(steps, time, strain)`` of that window, for the record."""

    def __init__(self, stress: float, jam_eta: float, jam_steps: int):
        if not stress > 0:
            raise ValueError(f"stress = {stress!r} is out of range: stress > 0 (sigma0)")
        if not jam_eta > 1:
            raise ValueError(f"jam_eta = {jam_eta!r} is out of range: jam_eta > 1 (eta0)")
        if not int(jam_steps) >= 1:
            raise ValueError(f"jam_steps = {jam_steps!r} is out of range: jam_steps >= 1")
        self.rate = float(stress) / float(jam_eta)
        self.steps = int(jam_steps)
        self.samples: deque = deque()
        self.window: tuple[int, float, float] | None = None

    def feed(self, step: int, time: float, strain: float) -> bool:
        """Add the sample at ``step``; True when the window ending here is jammed."""
        step, time, strain = int(step), float(time), float(strain)
        if self.samples and step <= self.samples[-1][0]:
            return False  # no step since the last sample
        self.samples.append((step, time, strain))
        # keep one sample at least jam_steps back (the window's start), drop the older ones
        while len(self.samples) > 1 and step - self.samples[1][0] >= self.steps:
            self.samples.popleft()
        s0, t0, g0 = self.samples[0]
        if step - s0 < self.steps or not time > t0:
            return False
        if (strain - g0) <= self.rate * (time - t0):
            self.window = (step - s0, time - t0, strain - g0)
            return True
        return False
