"""The paper figures of forcespace.plots.figures drawn from a results file: Fig. 12 draws only
the lobe angles whose jackknife error is below LOBE_ANGLE_MAX_ERR and counts the rest
(issue 21, item 4)."""

import matplotlib

matplotlib.use("Agg")

import numpy as np  # noqa: E402
import pytest  # noqa: E402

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


def _sized(path, xi_by_point, unit_name):
    """A results file with fit summaries (ξ) and a tiling summary naming the height unit."""
    with fio.open_results(path, "w") as f:
        for (phi, sig), xi in xi_by_point.items():
            pt = fio.point_group(f, phi, sig, create=True)
            store.write_fit_summary(fio.stage_group(pt, "fit", create=True), dict(xi=xi, xi_err=0.001))
            store.write_tiling_summary(
                fio.stage_group(pt, "tiling", create=True), dict(P=3.0, P_err=0.1, unit_name=unit_name)
            )
    return path


def test_size_figures_draw_every_file_in_its_own_style(tmp_path):
    small = _sized(tmp_path / "n500.h5", {(0.76, 1.0): 0.10, (0.76, 10.0): 0.06, (0.78, 10.0): 0.05}, "supplement")
    big = _sized(tmp_path / "n2000.h5", {(0.76, 10.0): 0.07}, "supplement")
    with fio.open_results(small, "r") as a, fio.open_results(big, "r") as b:
        fig, why = figures._scalar_figure([("N = 500", a), ("N = 2000", b)], 8)
        assert why == ""
        (ax,) = fig.axes
        lines = {c.get_label(): c.lines[0] for c in ax.containers}
        assert sorted(lines) == ["ξ, φ = 0.760, N = 2000", "ξ, φ = 0.760, N = 500", "ξ, φ = 0.780, N = 500"]
        assert list(lines["ξ, φ = 0.760, N = 500"].get_ydata()) == [0.10, 0.06]
        assert list(lines["ξ, φ = 0.760, N = 2000"].get_ydata()) == [0.07]
        assert lines["ξ, φ = 0.760, N = 500"].get_linestyle() == "-"
        assert lines["ξ, φ = 0.760, N = 2000"].get_linestyle() == "--"
        assert lines["ξ, φ = 0.760, N = 2000"].get_fillstyle() == "none"
        # the same φ has the same colour at both sizes
        assert lines["ξ, φ = 0.760, N = 500"].get_color() == lines["ξ, φ = 0.760, N = 2000"].get_color()
        # heights are labelled in the files' unit, not always in the mean edge force
        fig3, _ = figures._scalar_figure([("N = 500", a)], 3)
        assert "supplement's unit" in fig3.axes[0].get_ylabel()
    with fio.open_results(_sized(tmp_path / "mean.h5", {(0.76, 1.0): 0.1}, "mean"), "r") as m:
        fig3, _ = figures._scalar_figure(m, 3)
        assert fig3.axes[0].get_ylabel() == r"$\mathcal{P}$ (mean edge force)"
    written = figures.write_size_figures({"N = 500": small, "N = 2000": big}, tmp_path / "out", figures=[8, 9])
    assert [p.name for p in written] == ["fig08_xi_sizes.png"]  # no H in the files: Fig. 9 skipped
    with pytest.raises(ValueError, match="figures"):
        figures.write_size_figures({"N = 500": small}, tmp_path / "out", figures=[1])


def _rheology_file(path, phis):
    """A results file whose /rheology holds a flow table and the simulated phase diagram of a
    Wyart–Cates viscosity on the grid ``phis`` × 0.1–100σ0."""
    from forcespace import rheology as rh
    from forcespace.rheology.study import StudyRheology

    wc = rh.WyartCates(0.84, 0.78, 1.0, A=1.2)
    sig = np.logspace(-1, 2, 7)
    P, S = (a.ravel() for a in np.meshgrid(np.asarray(phis), sig, indexing="ij"))
    eta = wc.viscosity(P, S)
    flow = dict(phi=P, sigma=S, eta=eta, eta_err=0.02 * eta, mu=np.full(P.size, 0.4), mu_err=np.full(P.size, 0.01))
    flow |= dict(jammed=np.zeros(P.size), shear_rate=S / eta, pressure=S, contact_number=np.ones(P.size))
    flow["contact_number_err"] = np.zeros(P.size)
    d = rh.phase_diagram_from_curves(P, S, eta, phi_j_mu=wc.phi_mu, phi_j_0=wc.phi_0)
    with fio.open_results(path, "w") as f:
        store.write_rheology(f, StudyRheology(flow=flow, diagrams=[d]))
    return path


def test_fig2_of_several_sizes_is_one_panel_each_on_common_axes(tmp_path):
    small = _rheology_file(tmp_path / "n500.h5", [0.70, 0.76, 0.79])
    big = _rheology_file(tmp_path / "n2000.h5", [0.76, 0.77])
    with fio.open_results(small, "r") as a, fio.open_results(big, "r") as b:
        fig, why = figures._stacked_phase_diagrams([("N = 500", a), ("N = 2000", b)])
    assert why == ""
    top, bottom = fig.axes
    assert top.get_title().startswith("Fig. 2, N = 500:") and bottom.get_title().startswith("Fig. 2, N = 2000:")
    assert top.get_xlim() == bottom.get_xlim() and top.get_ylim() == bottom.get_ylim()
    assert top.get_xlim()[0] < 0.70 < 0.79 < top.get_xlim()[1]  # the union of both grids
    (png,) = figures.write_size_figures({"N = 500": small, "N = 2000": big}, tmp_path / "out", figures=[2])
    assert png.name == "fig02_phase_diagram_sizes.png"
    empty = _sized(tmp_path / "none.h5", {(0.76, 1.0): 0.1}, "mean")
    with fio.open_results(empty, "r") as e:
        assert figures._stacked_phase_diagrams([("N = 500", e)]) == (None, "no phase diagram in /rheology of any file")
