"""The paper figures of forcespace.plots.figures drawn from a results file: Fig. 12 draws only
the lobe angles whose jackknife error is below LOBE_ANGLE_MAX_ERR and counts the rest
(issue 21, item 4)."""

import matplotlib

matplotlib.use("Agg")

import numpy as np  # noqa: E402

from forcespace import io as fio  # noqa: E402
from forcespace import store  # noqa: E402
from forcespace.plots import figures  # noqa: E402

# (φ, σ) → θ1, θ1_err, θ2, θ2_err (degrees): well identified, badly identified (the ±71° of
# docs/validation.md), unknown error (one snapshot), just below the threshold
ANGLES = {
    (0.76, 1.0): (129.0, 1.0, 145.0, 2.0),
    (0.78, 10.0): (40.0, 3.0, 167.0, 71.0),
    (0.78, 1.0): (20.0, float("nan"), 60.0, 9.99),
}


def _results(path):
    with fio.open_results(path, "w") as f:
        for (phi, sig), (t1, e1, t2, e2) in ANGLES.items():
            g = fio.stage_group(fio.point_group(f, phi, sig, create=True), "g2", create=True)
            store.write_g2_summary(g, dict(n_snapshots=5, theta1=t1, theta1_err=e1, theta2=t2, theta2_err=e2))
    return path


def test_fig12_leaves_out_badly_identified_lobe_angles(tmp_path):
    assert figures.LOBE_ANGLE_MAX_ERR == 10.0
    path = _results(tmp_path / "results.h5")
    with fio.open_results(path, "r") as f:
        fig, why = figures._scalar_figure(f, 12)
    assert why == ""
    (ax,) = fig.axes
    # the data line of each errorbar (the caps and bars are further lines)
    drawn = sorted(float(y) for c in ax.containers for y in np.atleast_1d(c.lines[0].get_ydata()))
    assert drawn == [40.0, 60.0, 129.0, 145.0]  # 167 ± 71 and 20 ± NaN are not drawn
    (note,) = [t for t in ax.texts if t.get_gid() == "left-out"]
    assert note.get_text() == "not drawn (error ≥ 10° or unknown): θ1 1 of 3, θ2 1 of 3"
    (png,) = figures.write_figures(path, tmp_path, figures=[12])
    assert png.name == "fig12_lobe_angles.png" and png.stat().st_size > 5_000
