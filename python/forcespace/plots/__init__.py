"""The paper's figures (matplotlib), one module per analysis stage.

* :mod:`forcespace.plots.rheology`: Figs. 1, 2 (the DST phase diagram), 6, 13 and flow curves.
* :mod:`forcespace.plots.tiling`: the contact network beside its force tiling (tiling stage).
* :mod:`forcespace.plots.montecarlo`: vertex-gas Monte Carlo figures (Figs. 14, 15).
* :mod:`forcespace.plots.figures`: the ``forcespace plot FILE`` driver, Figs. 1–15 from a results
  file where the data exist.

The plotting functions take plain arrays or analysis objects and an optional matplotlib ``Axes``;
they never read files themselves (the driver does). Importing this package does not import
matplotlib's pyplot.
"""
