"""The paper's figures (matplotlib), one module per analysis stage.

* :mod:`forcespace.plots.rheology`: Figs. 1, 2 (the DST phase diagram), 6, 13 and flow curves.
* :mod:`forcespace.plots.tiling`: the contact network beside its force tiling (tiling stage).
* :mod:`forcespace.plots.montecarlo`: vertex-gas Monte Carlo figures (Figs. 14, 15).
* :mod:`forcespace.plots.simulation`: one simulation's time series and snapshots.
* :mod:`forcespace.plots.verdict`: the theory's verdict per point (μ of every route beside μ_sim,
  ρ_v·B against the spinodal).
* :mod:`forcespace.plots.figures`: the ``forcespace plot FILE`` driver, Figs. 1–15 from a results
  file where the data exist.

The plotting functions take plain arrays or analysis objects and an optional matplotlib ``Axes``;
they never read files themselves (the driver does). Importing this package does not import
matplotlib's pyplot.
"""

import os
import tempfile


def save_png(fig, path, dpi: int = 150):
    """Save ``fig`` as PNG at ``path`` atomically (a temporary file in the same directory,
    renamed over ``path``; removed if saving fails, Ctrl-C included) and close the figure.
    The file gets the permissions of any new file, ``0o666 & ~umask`` (the temporary file's
    0600 would otherwise stay). Returns ``path``."""
    import matplotlib.pyplot as plt

    d = os.path.dirname(os.path.abspath(path))
    fd, tmp = tempfile.mkstemp(prefix=".forcespace-", suffix=".png", dir=d)
    os.close(fd)
    try:
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)
        fig.savefig(tmp, dpi=dpi, format="png")
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.remove(tmp)
        raise
    finally:
        plt.close(fig)
    return path
