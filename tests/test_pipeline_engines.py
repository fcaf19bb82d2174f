"""The real pipeline on tiny inputs: every stage runs its engine and the results file is valid.

Starts from the LF_DEM sample (tests/data/lfdem, imported with forcespace.read_lfdem's
importer): tiling → g2 → fit → potential → Monte Carlo → μ_theory → rheology → figures. When the
simulator is installed, a tiny simulated point runs too.
"""

import numpy as np
import pytest
from lfdem_sample import DATA as SAMPLE_PREFIX  # tests/lfdem_sample.py (io engineer)

from forcespace import io as fio
from forcespace import pipeline as pl
from forcespace.config import load_config


@pytest.fixture(scope="module")
def imported(tmp_path_factory):
    from forcespace import import_lfdem

    d = tmp_path_factory.mktemp("lf")
    path = d / "lfdem.h5"
    import_lfdem(SAMPLE_PREFIX, path, progress=False)
    return path


TINY = {
    "g2": {"bins": 24, "radial_bins": 30},
    "montecarlo": {"n_vertices": 32, "sweeps": 60},
    "execution": {"plots": True},
    "simulation": {"transient": 0.5},
}


def _tiny(**extra):
    over = {k: dict(v) for k, v in TINY.items()}
    for k, v in extra.items():
        over.setdefault(k, {}).update(v)
    return load_config(overrides=over)


def test_pipeline_from_lfdem_import_runs_every_analysis_stage(imported, tmp_path):
    cfg = _tiny(input={"file": str(imported)}, study={"phi": [], "sigma": []})
    rep = pl.run_pipeline(cfg, tmp_path / "out", progress=False, workers=1)
    ((name, st),) = rep.statuses.items()
    assert st["simulation"]["status"] == "imported"
    for stage in ("tiling", "g2", "fit", "potential", "montecarlo", "theory"):
        assert st[stage]["status"] == "done", (stage, st[stage])
    with fio.open_results(tmp_path / "out" / "results.h5") as f:
        ((phi, sig),) = fio.list_points(f)
        assert (phi, sig) == (0.78, 10.0)
        g = fio.point_group(f, phi, sig)
        for stage in pl.POINT_STAGES:
            assert stage in g, stage
        t = fio.read_attrs(g["tiling"])
        assert t["n_tilings"] == 2 and 0 < t["mu"] < 1
        fit = fio.read_attrs(g["fit"])
        assert fit["xi"] > 0 and fit["H"] > 0
        th = fio.read_attrs(g["theory"])
        # a single point never reports a controlled μ (issue 17: the controlled route is
        # study-level); the paper's route is recorded, labelled uncontrolled, with diagnostics
        assert np.isnan(th["mu_theory"]) and th["method"].startswith("undefined")
        assert th["route_paper"] == "uncontrolled"
        # the free-energy route (Eq. 28 → F(μ)) ran on the μ grid; its minimum lies inside it
        assert th["free_energy_route"] == "done"
        grid = fio.read_array(g["theory"], "mu_grid")[0]
        assert grid.size >= 3 and grid[0] <= th["mu_F_min"] <= grid[-1]
        assert th["mu_paper"] == th["mu_F_min"]
        # its diagnostics: s.d. of U and abs(ε − (min U + ln N_MC)) per μ, the data's energy under V
        assert len(th["sd_U"]) == grid.size and len(th["eq28_gap"]) == grid.size
        assert all(x >= 0 for x in th["eq28_gap"])
        # the paper's hard core h_HC = 0.02 gives the data's own configurations an enormous energy
        assert th["data_energy_max"] > 1e6 and th["data_energy_finite"] is False
        assert 0 < th["mu_npt"] < 1
        m_attrs = fio.read_attrs(g["montecarlo"])
        assert m_attrs["energy_second_virial"] < 0 and isinstance(m_attrs["collapsing"], (bool, np.bool_))
        assert np.all(np.isfinite(fio.read_array(g["theory"], "free_energy")[0]))
        mc = fio.read_table(g["montecarlo"], "npt")
        assert mc["mu"].size > 0 and np.all((mc["mu"] > 0) & (mc["mu"] < 1))
        r = pl.read_rheology(f)
    # one simulated point: its steady-state η from the imported time series
    assert r["flow"]["phi"].tolist() == [0.78]
    assert r["flow"]["eta"][0] > 1
    assert any(p.endswith("fig02_phase_diagram.png") for p in rep.figures)
    assert any(p.endswith("fig09_H.png") for p in rep.figures)
    # Figs. 14-15 from the theory stage: ε/N_v³, F(μ) and Eq. 28's convergence with N_MC
    assert any(p.endswith("fig14_epsilon_collapse.png") for p in rep.figures)
    assert any(p.endswith("fig15_epsilon_convergence.png") for p in rep.figures)
    from forcespace.plots import montecarlo as pm

    ((label, scan, F, attrs),) = pm._theory_points(tmp_path / "out" / "results.h5")
    n_mc, conv = scan.convergence
    assert conv.shape == (scan.mus.size, n_mc.size) and n_mc[-1] == cfg["montecarlo"]["n_mc"]
    assert np.allclose(conv[:, -1], scan.eps)


def test_rerun_from_import_recomputes_nothing(imported, tmp_path):
    cfg = _tiny(input={"file": str(imported)}, study={"phi": [], "sigma": []}, execution={"plots": False})
    a = pl.run_pipeline(cfg, tmp_path / "out", progress=False, workers=1)
    b = pl.run_pipeline(cfg, tmp_path / "out", progress=False, workers=1)
    (sa,), (sb,) = a.statuses.values(), b.statuses.values()
    for stage in sa:
        assert sb[stage]["run"] == sa[stage]["run"], stage  # the second run redid nothing


def test_tiny_simulated_point_when_the_simulator_is_installed(tmp_path):
    if pl.stage_availability()["simulation"] is not None:
        pytest.skip(pl.stage_availability()["simulation"])
    cfg = _tiny(
        study={"phi": [0.70], "sigma": [10.0]},
        simulation={"n_particles": 24, "strain": 0.3, "transient": 0.1, "snapshots": 2},
        execution={"plots": False},
    )
    rep = pl.run_pipeline(cfg, tmp_path / "out", progress=False, workers=1)
    (st,) = rep.statuses.values()
    assert st["simulation"]["status"] == "done", st["simulation"]
    with fio.open_results(tmp_path / "out" / "results.h5") as f:
        g = fio.point_group(f, 0.70, 10.0)
        assert len(g["simulation"]["snapshots"]) == 2
