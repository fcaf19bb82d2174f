"""forcespace: rheology of dense frictional suspensions, explained in force space.

Pipeline stages (one module each): ``simulate`` → ``tiling`` → ``correlation`` / ``fitting`` →
``potential`` → ``freeenergy`` (vertex-gas Monte Carlo) → ``rheology``; ``store`` writes and
reads every group of the HDF5 results file (on ``io``'s primitives), ``pipeline`` and ``cli``
run the whole chain. The layers and who owns what: docs/architecture.md.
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
from .fitting import fit_eq18, fit_g2  # noqa: E402
from .lfdem import read_lfdem  # noqa: E402
from .simulate import continue_from, simulate  # noqa: E402
from .snapshot import FORCE_KINDS, Snapshot  # noqa: E402
from .tiling import Tiling, tile  # noqa: E402

__all__ = ["Cell", "FORCE_KINDS", "Snapshot", "__version__", "read_lfdem"]
__all__ += ["ForcespaceError", "ParameterError", "NumericalError"]
__all__ += ["Tiling", "tile", "g2", "radial_g2", "lobe_angles", "fit_eq18", "fit_g2"]
__all__ += ["simulate", "continue_from"]
from .freeenergy import epsilon_eq28, epsilon_staged, free_energy, mu_theory  # noqa: E402
from .potential import PairPotential  # noqa: E402
from .vertexgas import VertexGas, gamma_box  # noqa: E402

__all__ += ["PairPotential", "VertexGas", "gamma_box", "epsilon_eq28", "epsilon_staged", "free_energy", "mu_theory"]
from .reference import reference_study  # noqa: E402

__all__ += ["reference_study"]
