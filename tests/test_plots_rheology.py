"""The rheology figures draw what they are given (checked on the artists) and render to PNG."""

import matplotlib

matplotlib.use("Agg")

import numpy as np  # noqa: E402
import pytest  # noqa: E402

from forcespace import rheology as rh  # noqa: E402
from forcespace.plots import rheology as pr  # noqa: E402

WC = rh.WyartCates(0.84, 0.78, 1.0, A=1.2)


@pytest.fixture(scope="module")
def data():
    rng = np.random.default_rng(1)
    phis = np.array([0.72, 0.76, 0.77, 0.79])
    sig = np.logspace(-1, 2, 8)
    P, S = (a.ravel() for a in np.meshgrid(phis, sig, indexing="ij"))
    eta = WC.viscosity(P, S) * np.exp(0.03 * rng.standard_normal(P.size))
    return P, S, eta


def test_phase_diagram_draws_closed_forms_and_points(data, tmp_path):
    P, S, eta = data
    d = rh.phase_diagram_from_curves(P, S, eta, phi_j_mu=WC.phi_mu, phi_j_0=WC.phi_0)
    ax = pr.plot_phase_diagram(d, None, WC)
    lines = {ln.get_label(): ln for ln in ax.get_lines()}
    wc_dst = lines["Wyart–Cates: DST"]
    np.testing.assert_allclose(wc_dst.get_xdata(), WC.dst_phi(wc_dst.get_ydata()))
    onset = lines["simulation: DST onset"]
    np.testing.assert_allclose(onset.get_ydata(), d.sigma_dst_onset[np.isfinite(d.sigma_dst_onset)])
    assert any(lab.startswith("φ_J^μ") for lab in lines) and any(lab.startswith("φ_J^0") for lab in lines)
    out = tmp_path / "fig2.png"
    ax.figure.savefig(out)
    assert out.stat().st_size > 10_000


def test_eq1_figure_curve_is_the_fit(data):
    P, S, eta = data
    mu = 0.285 + 0.5 / np.sqrt(np.where(np.isfinite(eta), eta, np.nan))
    fit = rh.fit_viscosity_from_mu(mu, eta)
    ax = pr.plot_eq1(P, mu, eta, fit)
    line = [ln for ln in ax.get_lines() if ln.get_label().startswith("Eq. 1")][0]
    np.testing.assert_allclose(line.get_ydata(), fit.viscosity(line.get_xdata()))


def test_theory_and_flow_curve_figures_render(data, tmp_path):
    P, S, eta = data
    phis = np.array([0.76, 0.78, 0.80])
    sig = np.logspace(-1, 2, 7)
    mu = 0.45 - 0.08 * (phis[:, None] - 0.76) / 0.04 - 0.03 * np.log10(sig)[None, :] / 2
    tf = rh.theory_flow(phis, sig, mu)
    ax = pr.plot_theory_viscosity(tf)
    ax.figure.savefig(tmp_path / "fig13.png")
    ax = pr.plot_mu(P, S, 0.3 + 0 * P, theory=tf)
    ax.figure.savefig(tmp_path / "fig6.png")
    fig = pr.plot_flow_curves(P, S, eta, wyart_cates=WC)
    fig.savefig(tmp_path / "flow.png")
    for name in ("fig13.png", "fig6.png", "flow.png"):
        assert (tmp_path / name).stat().st_size > 10_000
