"""forcespace: rheology of dense frictional suspensions, explained in force space.

Pipeline stages (one module each): ``simulate`` → ``tiling`` → ``correlation`` / ``fitting`` →
``potential`` → ``freeenergy`` (vertex-gas Monte Carlo) → ``rheology``; ``io`` is the HDF5
results file, ``pipeline`` and ``cli`` run the whole chain.
"""

from importlib.metadata import PackageNotFoundError, version as _version

try:
    __version__ = _version("forcespace")
except PackageNotFoundError:  # running from a source tree
    __version__ = "0.0.0+unknown"

from .cell import Cell  # noqa: E402
from .snapshot import FORCE_KINDS, Snapshot  # noqa: E402
from .simulate import simulate  # noqa: E402
from .lfdem import read_lfdem  # noqa: E402

__all__ = ["Cell", "FORCE_KINDS", "Snapshot", "__version__", "read_lfdem", "simulate"]
