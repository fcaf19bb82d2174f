"""forcespace: rheology of dense frictional suspensions, explained in force space.

Pipeline stages (one module each): ``simulate`` → ``tiling`` → ``correlation`` / ``fitting`` →
``potential`` → ``freeenergy`` (vertex-gas Monte Carlo) → ``rheology``; ``store`` writes and
reads every group of the HDF5 results file (on ``io``'s primitives), ``pipeline`` and ``cli``
run the whole chain. The layers and who owns what: docs/architecture.md.

The names most scripts need are here (``import forcespace as fs``):

* simulate and read a run: :func:`simulate`, :func:`continue_from`, :class:`Snapshot`;
  LF_DEM output: :func:`read_lfdem` (in memory), :func:`import_lfdem` (into a results file);
* a results file: :func:`open_results` (a context manager yielding the h5py file, read-only by
  default), :func:`list_points` and :func:`point_group` (a point's group), every group's
  reader in :mod:`forcespace.store` (``fs.store.read_rheology(f)``,
  ``fs.store.read_theory(fs.point_group(f, phi, stress))``, …), and
  :func:`reference_study` (any results file's points, summaries, series and snapshots, by
  (φ, σ), without handling the file);
* force space: :func:`tile`, :func:`g2`, :func:`radial_g2`, :func:`fit_g2` and
  :func:`fit_g2_peak` (the small-h peak of the radial g2, Eq. 18: H, ξ, I),
  :class:`PairPotential`, :class:`VertexGas`, :func:`epsilon_uniform`, :func:`epsilon_staged`,
  :func:`free_energy`, :func:`mu_from_free_energy` (the paper route's μ of F(μ));
* the rheology: the subpackage :mod:`forcespace.rheology` (``fs.rheology.fit_viscosity_from_mu``,
  ``fs.rheology.steady_state``, …).

Conventions. Units: lengths in the small radius a, forces F0, stresses σ0 = F0/(6πa²),
viscosities η0, force-space heights in ⟨|f|⟩ (docs/conventions.md). Names: ``stress`` is the
imposed shear stress (σ0); ``sigma_box`` the vertex-gas box's Γ_yy (height units). Progress
bars: a library function's ``progress=None`` shows one only when stderr is a terminal; the
``forcespace`` command shows them. Results: compute functions return frozen dataclasses or
objects with documented attributes; the exceptions (dicts) are listed in docs/architecture.md,
"Result types". Renamed names keep their old spelling for one release with a
``DeprecationWarning`` (:mod:`forcespace.deprecation`).
"""

from . import _startup

_startup.begin()  # the ``forcespace`` command: a Ctrl-C or SIGTERM in the imports below is one line

from importlib.metadata import PackageNotFoundError  # noqa: E402
from importlib.metadata import version as _version  # noqa: E402

try:
    __version__ = _version("forcespace")
except PackageNotFoundError:  # running from a source tree
    __version__ = "0.0.0+unknown"

from .cell import Cell  # noqa: E402
from .correlation import g2, lobe_angles, radial_g2  # noqa: E402
from .errors import ForcespaceError, NumericalError, ParameterError  # noqa: E402
from .fitting import fit_g2, fit_g2_peak  # noqa: E402
from .lfdem import read_lfdem  # noqa: E402
from .simulate import continue_from, simulate  # noqa: E402
from .snapshot import FORCE_KINDS, Snapshot  # noqa: E402
from .tiling import Tiling, tile  # noqa: E402

__all__ = ["Cell", "FORCE_KINDS", "Snapshot", "__version__", "read_lfdem"]
__all__ += ["ForcespaceError", "ParameterError", "NumericalError"]
__all__ += ["Tiling", "tile", "g2", "radial_g2", "lobe_angles", "fit_g2_peak", "fit_g2"]
__all__ += ["simulate", "continue_from"]
from .freeenergy import epsilon_staged, epsilon_uniform, free_energy, mu_from_free_energy  # noqa: E402
from .potential import PairPotential  # noqa: E402
from .vertexgas import VertexGas, gamma_box  # noqa: E402

__all__ += ["PairPotential", "VertexGas", "gamma_box", "epsilon_uniform", "epsilon_staged", "free_energy"]
__all__ += ["mu_from_free_energy"]
from . import io, rheology, store  # noqa: E402, F401 (fs.io, fs.store, fs.rheology)
from .io import list_points, open_results, point_group  # noqa: E402
from .lfdem_import import import_lfdem  # noqa: E402
from .reference import reference_study  # noqa: E402

__all__ += ["reference_study", "open_results", "list_points", "point_group", "import_lfdem"]

# Deprecated top-level names (one release; forcespace.deprecation): the equation number alone,
# and ``mu_theory``, which read as the controlled μ_theory but is the paper route's minimum of F.
from .fitting import fit_eq18  # noqa: E402, F401
from .freeenergy import epsilon_eq28, mu_theory  # noqa: E402, F401
