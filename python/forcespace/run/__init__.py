"""One run of the suspension simulator, split the way the engine is (and as HOOMD-blue separates
a simulation's state, operations and writers):

* :mod:`~forcespace.run.description` — :class:`RunDescription`, what a run is: typed, frozen and
  checked as :func:`describe` builds it (:class:`Physics`, :class:`Numerics`, the protocol,
  :class:`Recording`, the start state), including the size bound and that every option given
  is one the run uses;
* :mod:`~forcespace.run.start` — the start states, :class:`Packing` and :class:`GivenState`;
* :mod:`~forcespace.run.size` — the size bound (:func:`size_estimate`, :func:`check_size`);
* :mod:`~forcespace.run.execute` — :class:`Run`, which executes a description: the start state
  or the resumed checkpoint, the record grid, the stepping loop with snapshots and checkpoints;
* :mod:`~forcespace.run.summary` — the summary of its records;
* :mod:`~forcespace.run.results` — the results file: the writer, and what a resume reads back.

:func:`forcespace.simulate` is ``Run(describe(...)).execute()``; ``forcespace simulate`` builds
the same description from its options.
"""

from .description import DEFAULTS, Numerics, Physics, Recording, RunDescription, describe, engine_options
from .execute import Run
from .results import RESUME_FIXED
from .size import check_size, size_estimate
from .start import GivenState, Packing, continuation

__all__ = [
    "RunDescription",
    "Physics",
    "Numerics",
    "Recording",
    "Packing",
    "GivenState",
    "DEFAULTS",
    "describe",
    "engine_options",
    "continuation",
    "Run",
    "RESUME_FIXED",
    "check_size",
    "size_estimate",
]
