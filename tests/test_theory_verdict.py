"""The theory's verdict in the main job (issue 22, items 2 and 4): the paper route's criteria,
the leave-one-out null model, the study's one line, the rheology's reason for having no theory
curve, and the pipeline on shipped points writing all of it (ρ_v·B, μ_null, each route's μ or
"undefined" with its criteria) with the controlled route switched on at tiny size."""

from __future__ import annotations

import numpy as np
import pytest

from forcespace import controlled as C
from forcespace import io, store
from forcespace.forcebox import box_area
from forcespace.rheology import analyse_study
from forcespace.spinodal import Spinodal
from forcespace.verdict import PointVerdict, paper_verdict, study_verdict, summary_line


def _sp(x, err=0.5, b=3.0):
    return Spinodal(B=b, B_err=0.3, rho_v=x / b, rho_v_err=0.0, rho_v_B=x, rho_v_B_err=err, n_boot=50, range=9.0)


def _gap(u):
    """The theory stage's gap |ε − (min U + ln N)| of Eq. 28 for energies ``u``."""
    u = np.asarray(u, dtype=float)
    eps = -np.log(np.mean(np.exp(-(u - u.min())))) + u.min()
    return abs(eps - (u.min() + np.log(len(u))))


def test_p3_counts_the_configurations_eq28_rests_on():
    """gap = ln Σ e^{−(U − min U)}: k configurations at the lowest energy and the rest far above
    give n_eff = k; all equal give N_MC."""
    mus = np.array([0.3, 0.4, 0.5])
    for k, passes in ((3, False), (40, True)):
        u = [0.0] * k + [80.0] * (1000 - k)
        summ = {
            "free_energy_route": "done",
            "mu_F_min": 0.41,
            "mu_F_at_grid_edge": False,
            "data_energy_max": 12.0,
            "eq28_gap": [np.log(1000.0), _gap(u), np.log(500.0)],
            "n_mc": 1000,
        }
        v = paper_verdict(summ, mus, box_area(mus, 15.0), n_vertices=128, spinodal=_sp(0.4))
        if passes:
            assert v["mu"] == 0.41 and v["verdict"] == "μ = 0.410 (uncontrolled; passes p1–p3)"
        else:
            assert v["mu"] is None
            assert v["failed"] == ["(p3) Eq. 28 rests on 3 of 1000 configurations at μ = 0.40 (needs ≥ 10)"]
    assert _gap([5.0] * 1000) == pytest.approx(np.log(1000))


def test_p1_quotes_the_spinodal_at_the_routes_gas_and_at_the_data():
    mus = np.linspace(0.2, 0.6, 9)
    areas = box_area(mus, 15.0)
    summ = {
        "free_energy_route": "done",
        "mu_F_min": 0.6,
        "mu_F_at_grid_edge": True,
        "data_energy_max": 1e12,
        "eq28_gap": [np.log(1000.0)] * 9,
    }
    sp = _sp(10.2, 1.4, b=5.8)
    v = paper_verdict(summ, mus, areas, n_vertices=128, spinodal=sp)
    p1, p2 = v["failed"]
    rho_b = 128 * 5.8 / areas
    assert p1.startswith("(p1) F(μ) has no minimum inside its μ grid [0.20, 0.60] (lowest at its edge); ")
    assert f"crosses its spinodal: ρ·B = {rho_b.min():.2g}–{rho_b.max():.2g} at the route's N_v = 128" in p1
    assert p1.endswith("at the data's ρ_v past its spinodal: ρ_v·B = 10.2 ± 1.4 > 1, F(A) has no minimum")
    assert p2.startswith("(p2) the data's configurations have U up to 1e+12 k_BT")
    assert v["verdict"].startswith("undefined: (p1)")
    nothing = paper_verdict({"free_energy_route": "not computed: fewer than 3 μ"}, spinodal=sp)
    assert nothing["failed"] == ["(p0) no free energy: not computed: fewer than 3 μ"]


def test_the_null_model_recovers_mu_when_the_study_density_is_uniform():
    """Ideal gas: A(μ) = σ_F²(1/μ² − 1), so with one ρ_v for every point (N_v = ρ A(μ_i)) the
    leave-one-out μ_null is each point's own μ exactly, with zero error; and point k's own ρ_v
    never enters its prediction."""
    mus = np.array([0.3, 0.45, 0.6, 0.72])
    sig = np.array([8.6, 11.9, 13.7, 13.8])
    rho = 1.4
    nv = rho * box_area(mus, sig)
    out = C.null_model(np.full(4, rho), nv, sig)
    np.testing.assert_allclose(out["mu_null"], mus, rtol=1e-12)
    np.testing.assert_allclose(out["mu_null_err"], 0.0, atol=1e-12)
    rho2 = np.array([1.4, 1.4, 1.4, 9.0])
    other = C.null_model(rho2, nv, sig)
    assert other["mu_null"][3] == pytest.approx(mus[3])  # its own ρ_v is left out
    assert other["rho_star"][0] == pytest.approx((1.4 * 2 + 9.0) / 3)


def test_the_study_line_says_why_no_route_gives_a_mu():
    pts = [
        PointVerdict(phi=0.76, sigma=s, rho_v=1.4, n_vertices=700, sigma_F=12.0, controlled="off: …", spinodal=_sp(x))
        for s, x in ((1.0, 2.2), (10.0, 10.0), (100.0, 0.8))
    ]
    study_verdict(pts, {})
    line = summary_line(pts)
    assert line.startswith("theory gives no μ at any point: past its spinodal at 2 of 3 (ρ_v·B 2.2–10)")
    assert "controlled route off ([theory] controlled = false)" in line
    study_verdict(pts, {0: {"mu": 0.5, "mu_err": 0.01}, 1: {"mu": None, "failed": ["(i) starts spread 0.1"]}})
    assert (
        pts[0].controlled.startswith("μ = 0.500 (controlled")
        and pts[1].controlled == "undefined: (i) starts spread 0.1"
    )
    assert summary_line(pts).startswith("controlled μ at 1 of 3 points")


def test_the_rheology_reports_the_theorys_reason_not_a_missing_stage():
    flow = {
        k: np.array([]) for k in ("phi", "sigma", "eta", "eta_err", "mu", "mu_err", "shear_rate", "pressure", "jammed")
    }
    why = "theory gives no μ at any point: past its spinodal at 7 of 8 (ρ_v·B 2.2–10)"
    st = analyse_study(flow, {}, None, theory_reason=why).status
    assert st["theory"] == why
    one = "controlled μ at 1 of 8 points; paper's route (uncontrolled) passes its criteria at 0 of 8"
    assert analyse_study(flow, {}, None, theory_reason=one).status["theory"] == "no μ_theory at ≥ 2 stresses: " + one
    assert "theory stage missing" not in analyse_study(flow, {}, None).status["theory"]


def _two_point_config(controlled: bool):
    from forcespace.config import load_config

    return load_config(
        preset="quick",
        overrides={
            "study": {"phi": [0.76], "sigma": [1.0, 10.0]},
            "tiling": {"snapshots": 4},
            "potential": {"n_boot": 20},
            "montecarlo": {"n_vertices": 64, "sweeps": 40, "n_mc": 200},
            "theory": {"controlled": controlled, "imc_iter": 1, "imc_sweeps": 30, "npt_equil": 20, "npt_sweeps": 40},
            "live": {"strain": 0.0},
            "execution": {"workers": 1, "plots": False},
        },
    )


@pytest.fixture(scope="module")
def two_points(tmp_path_factory):
    """The quick preset on two shipped points, the controlled route on at tiny size."""
    from forcespace.pipeline import run_pipeline

    out = tmp_path_factory.mktemp("verdict") / "out"
    logs = []
    rep = run_pipeline(_two_point_config(True), out, progress=False, log=logs.append)
    return out, rep, logs


def test_the_pipeline_stores_every_routes_verdict_and_rho_b(two_points):
    out, rep, logs = two_points
    with io.open_results(out / "results.h5") as f:
        pts, line = store.read_verdict(f)
        recs = {}
        for phi, sig in io.list_points(f):
            g = io.point_group(f, phi, sig)
            recs[sig] = (
                store.read_theory(g["theory"]).summary,
                store.read_spinodal(g["potential"]),
                store.read_controlled(g["theory"]),
                store.read_tiling_summary(g["tiling"]),
            )
        status = io.read_attrs(f["rheology"])["status"]
    assert [p.sigma for p in pts] == [1.0, 10.0]
    for p in pts:
        th, sp, fit, ts = recs[p.sigma]
        # ρ_v·B: the potential's record, at the tilings' ρ_v, with a bootstrap error, quoted by the theory
        assert sp.rho_v == pytest.approx(ts["rho_v"]) and sp.n_boot == 20 and sp.rho_v_B_err > 0
        assert th["rho_v_B"] == pytest.approx(sp.rho_v_B) and th["spinodal"] == sp.reason()
        assert p.spinodal.rho_v_B == pytest.approx(sp.rho_v_B)
        # the null model with two points: each at the other's ρ_v
        other = [q for q in pts if q is not p][0]
        assert p.mu_null == pytest.approx(float(C.mu_null(p.n_vertices, p.sigma_F, other.rho_v)))
        assert th["mu_null"] == pytest.approx(p.mu_null) and th["controlled_verdict"] == p.controlled
        # the paper route: a number whatever its verdict, the verdict with its criteria
        assert np.isfinite(p.mu_paper) and p.paper == th["paper_verdict"]
        assert p.paper.startswith("μ = ") or p.paper.startswith("undefined: (p")
        # the controlled route ran: its fit is stored, its verdict is a μ or the failed criteria
        assert fit is not None and len(fit["coef"]) == C.PolarBasis().n_features
        assert p.controlled.startswith("μ = ") or p.controlled.startswith("undefined: (")
        assert np.isfinite(p.mu_sim)
        if p.mu_controlled is None:
            assert np.isnan(th["mu_theory"])
    assert line == summary_line(pts)
    assert any(s.startswith("theory verdict: ") for s in logs)
    assert "theory stage missing" not in status["theory"]


def test_the_verdict_figure_is_drawn(two_points, tmp_path):
    from forcespace.plots.figures import write_figures

    out, _, _ = two_points
    (path,) = write_figures(out / "results.h5", tmp_path, figures=["verdict"])
    assert path.name == "theory_verdict.png" and path.stat().st_size > 10_000


def test_the_verdict_record_round_trips(tmp_path):
    pts = [
        PointVerdict(
            phi=0.76,
            sigma=1.0,
            mu_sim=0.58,
            mu_null=0.53,
            mu_paper=0.6,
            paper="undefined: (p2) …",
            controlled="undefined: (i) …",
            spinodal=_sp(10.2, 1.4),
        ),
        PointVerdict(
            phi=0.78,
            sigma=0.1,
            mu_sim=0.30,
            mu_null=0.36,
            mu_paper=0.3,
            paper_defined=True,
            paper="μ = 0.300 (uncontrolled; passes p1–p3)",
            mu_controlled=0.31,
            mu_controlled_err=0.01,
            controlled="μ = 0.310 (controlled; passes (i)–(iii))",
        ),
    ]
    with io.open_results(tmp_path / "v.h5", "w") as f:
        assert store.read_verdict(f) is None
        store.write_verdict(f, pts, "a line")
    with io.open_results(tmp_path / "v.h5") as f:
        back, line = store.read_verdict(f)
    assert line == "a line" and len(back) == 2
    a, b = back
    assert a.mu_controlled is None and a.spinodal.rho_v_B == 10.2 and a.spinodal.reason() == pts[0].spinodal.reason()
    assert b.spinodal is None and b.paper_defined and b.mu_controlled == 0.31 and b.mu_controlled_err == 0.01
    assert (a.phi, a.sigma, a.mu_sim, a.mu_null, a.paper, a.controlled) == (
        0.76,
        1.0,
        0.58,
        0.53,
        pts[0].paper,
        pts[0].controlled,
    )


def test_switching_the_controlled_route_off_reruns_the_theory_and_drops_its_fit(two_points, tmp_path):
    import shutil

    from forcespace.pipeline import run_pipeline

    out, _, _ = two_points
    copy = tmp_path / "out"
    shutil.copytree(out, copy)
    logs = []
    run_pipeline(_two_point_config(False), copy, progress=False, log=logs.append)
    with io.open_results(copy / "results.h5") as f:
        pts, line = store.read_verdict(f)
        for phi, sig in io.list_points(f):
            g = io.point_group(f, phi, sig)
            assert store.read_controlled(g["theory"]) is None
            assert (
                store.read_status(g)["potential"]["run"] != store.read_status(g)["theory"]["run"]
            )  # only theory reran
    assert all(p.controlled.startswith("off: [theory] controlled = false") for p in pts)
    assert "controlled route off ([theory] controlled = false)" in line
