"""fit/<name> records of the results file: an Eq. 18 fit survives the round trip."""

import numpy as np

from forcespace import io
from forcespace.fitting import fit_g2_peak, g2_peak
from forcespace.store import read_fit, write_fit


def test_fit_record_round_trip(tmp_path):
    rng = np.random.default_rng(0)
    h = np.linspace(0.0025, 0.5, 60)
    y = g2_peak(h, 5.17576, 0.438877, 43.8752)
    s = 0.02 * y + 0.05
    fit = fit_g2_peak(h, y + rng.normal(size=h.shape) * s, s)
    path = tmp_path / "r.h5"
    with io.open_results(path, "w") as f:
        st = io.stage_group(io.point_group(f, 0.76, 10.0, create=True), "fit", create=True)
        write_fit(st, fit)
    with io.open_results(path) as f:
        st = io.stage_group(io.point_group(f, 0.76, 10.0), "fit")
        back = read_fit(st["eq18"])
        units = io.read_table_units(st["eq18"], "values")
    np.testing.assert_array_equal(back.params, fit.params)
    np.testing.assert_array_equal(back.cov, fit.cov)
    assert back.summary() == fit.summary()
    assert units["b"] == "<|f|>^-2" and units["xi"] == "<|f|>"
