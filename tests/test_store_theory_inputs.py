"""The theory stage's inputs are read through the store (issue 33: the stage is an adapter):
``store.read_theory_inputs`` reads a point's Monte Carlo summary, tilings, fit ξ, spinodal and
potential as the stage did, keeping an unreadable tiling record as the reason, not an error."""

import numpy as np

from forcespace import io, store
from forcespace.potential import PairPotential


def _point_file(path, *, sigma_box=None, xi=None):
    x = np.linspace(-1.0, 1.0, 21)
    v = 0.3 * np.exp(-(x[:, None] ** 2 + 2 * x[None, :] ** 2))
    pot = PairPotential.from_table(x, x, v, h_hc=0.05, h_co=0.8)
    with io.open_results(path, "w") as f:
        point = io.point_group(f, 0.76, 10.0, create=True)
        npt = {"mean_mu": 0.41, "mean_mu_err": 0.01, "pressure": 3.2}
        if sigma_box is not None:
            npt["sigma_box"] = sigma_box
        io.write_attrs(io.stage_group(point, "montecarlo", create=True), npt)
        store.write_potential(io.stage_group(point, "potential", create=True), pot)
        if xi is not None:
            store.write_fit_summary(io.stage_group(point, "fit", create=True), {"xi": xi, "H": 40.0})
    return pot


def test_the_theory_inputs_are_the_points_records(tmp_path):
    path = tmp_path / "point.h5"
    pot = _point_file(path, sigma_box=12.5, xi=0.06)
    h = np.array([[0.1, 0.0], [0.2, 0.3], [0.04, 0.0], [0.5, -0.4]])
    with io.open_results(path) as f:
        point = io.point_group(f, 0.76, 10.0)
        inp = store.read_theory_inputs(point, default_sigma_box=7.0, with_xi=True)
        off = store.read_theory_inputs(point, default_sigma_box=7.0)
    assert inp.npt == {"mean_mu": 0.41, "mean_mu_err": 0.01, "pressure": 3.2, "sigma_box": 12.5}
    assert inp.sigma_box == 12.5  # the NPT run's box, not the default
    assert inp.xi == 0.06 and off.xi == 0.0  # ξ only for the controlled route
    assert inp.spinodal is None  # no potential/spinodal record
    assert inp.tilings is None and "tiling" in inp.why  # no tiling/ group: the reason, not an error
    np.testing.assert_array_equal(inp.potential(h), pot(h))


def test_a_record_without_the_box_or_a_fit_falls_back(tmp_path):
    path = tmp_path / "point.h5"
    _point_file(path)
    with io.open_results(path) as f:
        inp = store.read_theory_inputs(io.point_group(f, 0.76, 10.0), default_sigma_box=7.0, with_xi=True)
    assert inp.sigma_box == 7.0 and inp.xi == 0.0
