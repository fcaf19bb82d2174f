"""The results store: every results group written and read by one module, each a ``write_X`` /
``read_X`` pair on open h5py groups that takes and returns the package's own objects (the layout:
docs/results-file.md; the HDF5 primitives underneath: :mod:`forcespace.io`).

=====================  ======================================  =================================
module                 group                                   objects
=====================  ======================================  =================================
``store.snapshot``     ``simulation/snapshots/NNNN``           :class:`forcespace.Snapshot`
``store.simulation``   ``<point>/simulation/``                 time series, summary, checkpoint,
                                                               :class:`~forcespace.trajectory.SimulationResult`
``store.protocol``     ``<point>/simulation/protocol/``        a shear protocol's results (dict)
``store.tiling``       ``<point>/tiling/NNNN``, summary        :class:`forcespace.tiling.Tiling`
``store.g2``           ``<point>/g2/<name>``, summary          :class:`forcespace.correlation.G2`
``store.fit``          ``<point>/fit/<name>``, summary         :class:`forcespace.fitting.G2PeakFit`
``store.potential``    ``<point>/potential/``, ``spinodal``    :class:`forcespace.potential.PairPotential`,
                                                               :class:`forcespace.spinodal.Spinodal`
``store.montecarlo``   ``<point>/montecarlo/``                 NPT trace and summary, ε scans
``store.theory``       ``<point>/theory/``                     :class:`forcespace.freeenergy.TheoryResult`
``store.rheology``     ``/rheology/``                          :class:`forcespace.rheology.StudyRheology`
``store.verdict``      ``/verdict/``                           :class:`forcespace.verdict.PointVerdict` list
``store.livecheck``    ``/live_check/``                        the pipeline's live check (dict)
``store.status``       ``<point>`` attr ``pipeline_status``    dict (the pipeline's status)
``store.lineage``      ``<point>/simulation/`` and its stages  the one rule of every writer: no
                                                               replacing without ``fresh``,
                                                               derived stages invalidated, digests
``store.reference``    the shipped reference study file        packing and assembling its points
``store.describe``     the whole file                          lines for ``forcespace info`` (``--all``)
``store.migration``    the whole file                          upgrades older schema versions
=====================  ======================================  =================================

Engines and analysis modules never open files (freud's rule); the pipeline's stages, the
simulator's driver, the importers and the plots read and write through here.
"""

from __future__ import annotations

from ..io import SCHEMA_VERSION
from . import reference
from .describe import describe, summarize
from .fit import read_fit, read_fit_summary, write_fit, write_fit_summary
from .g2 import read_g2, read_g2_summary, write_g2, write_g2_summary
from .lineage import check_replace, merge_points, replace_simulation, simulation_digest, simulation_held
from .livecheck import read_live_check, write_live_check
from .migration import migrate
from .montecarlo import read_epsilon_scans, read_npt, write_epsilon_scan, write_montecarlo, write_npt
from .potential import read_potential, read_spinodal, write_potential, write_spinodal
from .protocol import read_protocol, write_protocol
from .rheology import read_rheology, write_rheology
from .simulation import (
    copy_simulation,
    has_checkpoint,
    read_checkpoint,
    read_outcome,
    read_simulation,
    read_summary,
    read_timeseries,
    steady_snapshots,
    write_import,
    write_simulation,
)
from .snapshot import SNAPSHOT_SCALAR_UNITS, list_snapshots, read_snapshot, read_snapshots, write_snapshot
from .status import read_status, write_status
from .theory import (
    TheoryInputs,
    read_controlled,
    read_mu_theory,
    read_theory,
    read_theory_inputs,
    write_controlled,
    write_free_energy,
    write_theory,
    write_theory_verdicts,
)
from .tiling import clear_tilings, read_tiling, read_tiling_summary, read_tilings, write_tiling, write_tiling_summary
from .verdict import read_verdict, write_verdict

__all__ = [
    "SCHEMA_VERSION",
    "write_live_check",
    "read_live_check",
    "reference",
    "migrate",
    "describe",
    "summarize",
    "write_snapshot",
    "read_snapshot",
    "read_snapshots",
    "list_snapshots",
    "SNAPSHOT_SCALAR_UNITS",
    "write_simulation",
    "read_simulation",
    "read_checkpoint",
    "read_timeseries",
    "read_summary",
    "read_outcome",
    "has_checkpoint",
    "steady_snapshots",
    "write_import",
    "copy_simulation",
    "write_protocol",
    "read_protocol",
    "write_tiling",
    "read_tiling",
    "read_tilings",
    "clear_tilings",
    "write_tiling_summary",
    "read_tiling_summary",
    "write_g2",
    "read_g2",
    "write_g2_summary",
    "read_g2_summary",
    "write_fit",
    "read_fit",
    "write_fit_summary",
    "read_fit_summary",
    "write_potential",
    "read_potential",
    "write_spinodal",
    "read_spinodal",
    "write_npt",
    "read_npt",
    "write_epsilon_scan",
    "read_epsilon_scans",
    "write_montecarlo",
    "write_theory",
    "read_theory",
    "read_mu_theory",
    "write_controlled",
    "read_controlled",
    "TheoryInputs",
    "read_theory_inputs",
    "write_theory_verdicts",
    "write_free_energy",
    "write_rheology",
    "read_rheology",
    "write_verdict",
    "read_verdict",
    "write_status",
    "read_status",
    "check_replace",
    "replace_simulation",
    "merge_points",
    "simulation_digest",
    "simulation_held",
]
