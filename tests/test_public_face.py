"""The public face (issue 33, item 6): what a script reaches from ``import forcespace``, names
that say what they are (the old spellings warn for one release and give the same results), and
progress bars off by default in the library unless stderr is a terminal."""

from __future__ import annotations

import io as _stdio
import sys
import warnings

import numpy as np
import pytest
from lfdem_sample import DATA

import forcespace as fs
from forcespace import _progress
from forcespace import freeenergy as fe
from forcespace.freeenergy import TheoryResult
from forcespace.potential import PairPotential
from forcespace.vertexgas import VertexGas


def _pot():
    return PairPotential.anisotropic_gaussian(-2.5, 1.6, 0.7, 0.5, 4.0, h_hc=0.05, h_co=3.5)


class _Tty(_stdio.StringIO):
    def isatty(self):
        return True


# ------------------------------------------------------------------------------ the top level
def test_the_top_level_reads_results_files_the_rheology_and_imports_lfdem():
    from forcespace import io, lfdem_import, rheology, store

    assert fs.open_results is io.open_results
    assert fs.list_points is io.list_points and fs.point_group is io.point_group
    assert fs.import_lfdem is lfdem_import.import_lfdem
    assert fs.store is store and fs.rheology is rheology and fs.io is io
    assert fs.epsilon_uniform is fe.epsilon_uniform and fs.mu_from_free_energy is fe.mu_from_free_energy
    for name in ("open_results", "list_points", "point_group", "import_lfdem", "epsilon_uniform"):
        assert name in fs.__all__
    for old in ("epsilon_eq28", "mu_theory", "fit_eq18"):  # deprecated: importable, not advertised
        assert old not in fs.__all__ and callable(getattr(fs, old))
    assert "fit_g2_peak" in fs.__all__ and fs.fit_g2_peak is fs.fitting.fit_g2_peak


def test_an_import_read_back_through_the_top_level_shows_no_bar_off_a_terminal(tmp_path, capsys):
    out = tmp_path / "run.h5"
    summary = fs.import_lfdem(DATA, out)  # progress=None and stderr captured (not a terminal)
    assert "import-lfdem" not in capsys.readouterr().err
    assert summary.startswith("imported ")
    with fs.open_results(out) as f:
        (point,) = fs.list_points(f)
        group = fs.point_group(f, *point)
        ts = fs.store.read_timeseries(group)
        snaps = fs.store.read_snapshots(group["simulation/snapshots"])
    run = fs.read_lfdem(DATA)
    assert len(snaps) == len(run.snapshots)
    np.testing.assert_array_equal(ts["strain"], run.timeseries["strain"])
    fs.import_lfdem(DATA, tmp_path / "again.h5", progress=True)
    assert "import-lfdem" in capsys.readouterr().err


# ------------------------------------------------------------------------------ progress rule
def test_progress_none_follows_whether_stderr_is_a_terminal(monkeypatch):
    monkeypatch.setattr(sys, "stderr", _stdio.StringIO())
    assert _progress.show_progress(None) is False
    assert _progress.show_progress(True) is True and _progress.show_progress(False) is False
    monkeypatch.setattr(sys, "stderr", _Tty())
    assert _progress.show_progress(None) is True
    assert _progress.show_progress(False) is False
    monkeypatch.setattr(sys, "stderr", None)
    assert _progress.show_progress(None) is False


def test_simulate_records_no_bar_by_default_off_a_terminal_and_one_on_it(monkeypatch):
    from forcespace.run import describe

    kw = dict(phi=0.76, stress=1.0, n=40, strain=0.01)
    monkeypatch.setattr(sys, "stderr", _stdio.StringIO())
    assert describe(**kw).recording.progress is False
    assert describe(**kw, progress=True).recording.progress is True
    monkeypatch.setattr(sys, "stderr", _Tty())
    assert describe(**kw).recording.progress is True
    assert describe(**kw, progress=False).recording.progress is False


def test_the_vertex_gas_the_eq28_scan_and_the_tilings_show_no_bar_by_default(capsys):
    vg = VertexGas(_pot(), 0.4, 20, sigma_box=6.0, box_every=0, seed=1)
    vg.run(20, sample_every=5)
    fe.epsilon_uniform(_pot(), [0.4], 4, n_mc=50)
    fs.tiling.tile_all([])
    assert capsys.readouterr().err == ""
    vg.run(20, sample_every=5, progress=True)
    assert "vertex gas" in capsys.readouterr().err


# ------------------------------------------------------------------------------ renamed names
def test_the_old_names_of_the_eq28_scan_and_of_mu_warn_and_give_the_same_results():
    p = _pot()
    mus = np.array([0.4, 0.45, 0.5, 0.55])
    new = fe.epsilon_uniform(p, mus, 6, n_mc=400, sigma_box=8.0, seed=3, progress=False)
    with pytest.warns(
        DeprecationWarning, match="epsilon_eq28 is deprecated, use forcespace.freeenergy.epsilon_uniform"
    ):
        old = fs.epsilon_eq28(p, mus, 6, n_mc=400, sigma_box=8.0, seed=3, progress=False)
    np.testing.assert_array_equal(old.eps, new.eps)
    np.testing.assert_array_equal(old.err, new.err)
    F = fe.free_energy(mus, new.eps, 6, 0.05, 8.0)
    best = fe.mu_from_free_energy(mus, F, new.err, n_draws=10)
    assert isinstance(best, fe.FreeEnergyMinimum) and best.mu_min_err is not None
    with pytest.warns(
        DeprecationWarning, match="mu_theory is deprecated, use forcespace.freeenergy.mu_from_free_energy"
    ):
        legacy = fs.mu_theory(mus, F, new.err, n_draws=10)
    assert legacy == dict(
        mu_min=best.mu_min, mu_mean=best.mu_mean, mu_min_err=best.mu_min_err, mu_mean_err=best.mu_mean_err
    )


def test_the_equation_numbered_names_of_the_g2_peak_warn_and_give_the_same_results():
    from forcespace import fitting

    c, a, b = 5.17576, 0.438877, 43.8752  # Fig. 7
    edges = np.linspace(0.0, 0.4, 21)
    h = 0.5 * (edges[1:] + edges[:-1])
    y = fitting.g2_peak(h, c, a, b) * (1 + 0.02 * np.random.default_rng(4).standard_normal(h.size))
    err = 0.02 * y
    new = fitting.fit_g2_peak(h, y, err, edges=edges)
    for old in (fs.fit_eq18, fitting.fit_eq18):
        with pytest.warns(DeprecationWarning, match="fit_eq18 is deprecated, use forcespace.fitting.fit_g2_peak"):
            fit = old(h, y, err, edges=edges)
        np.testing.assert_array_equal(fit.params, new.params)
        np.testing.assert_array_equal(fit.cov, new.cov)
        assert fit.summary() == new.summary()
    with pytest.warns(DeprecationWarning, match="eq18 is deprecated, use forcespace.fitting.g2_peak"):
        np.testing.assert_array_equal(fitting.eq18(h, c, a, b), fitting.g2_peak(h, c, a, b))
    with pytest.warns(DeprecationWarning, match="use forcespace.fitting.g2_peak_ring_mean"):
        np.testing.assert_array_equal(fitting.eq18_ring_mean(edges, c, a, b), fitting.g2_peak_ring_mean(edges, c, a, b))
    with pytest.warns(
        DeprecationWarning, match="forcespace.fitting.Eq18Fit is deprecated, use forcespace.fitting.G2PeakFit"
    ):
        from forcespace.fitting import Eq18Fit
    assert Eq18Fit is fitting.G2PeakFit and isinstance(new, Eq18Fit)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        fitting.fit_g2_peak(h, y, err, edges=edges)  # the new names are silent
        fs.fit_g2_peak(h, y, err)


def test_the_equation_numbered_names_of_the_viscosity_law_warn_and_give_the_same_results():
    from forcespace import rheology as rh
    from forcespace.rheology import eq1

    mu = np.linspace(0.29, 0.45, 12)
    eta = rh.viscosity_from_mu(mu, 0.285, 1.3) * np.exp(0.05 * np.random.default_rng(5).standard_normal(mu.size))
    new = rh.fit_viscosity_from_mu(mu, eta, 0.05 * eta, mu_c="fit")
    for old in (rh.fit_eq1, eq1.fit_eq1):
        with pytest.warns(
            DeprecationWarning, match="fit_eq1 is deprecated, use forcespace.rheology.fit_viscosity_from_mu"
        ):
            assert old(mu, eta, 0.05 * eta, mu_c="fit") == new
    with pytest.warns(
        DeprecationWarning, match="eq1_viscosity is deprecated, use forcespace.rheology.viscosity_from_mu"
    ):
        np.testing.assert_array_equal(rh.eq1_viscosity(mu, 0.3, 2.0), rh.viscosity_from_mu(mu, 0.3, 2.0))
    for module in ("forcespace.rheology", "forcespace.rheology.eq1"):
        with pytest.warns(DeprecationWarning, match=f"{module}.Eq1Fit is deprecated, use {module}.ViscosityFromMuFit"):
            cls = __import__(module, fromlist=["Eq1Fit"]).Eq1Fit
        assert cls is rh.ViscosityFromMuFit and isinstance(new, cls)
    for name in ("fit_eq1", "eq1_viscosity", "Eq1Fit"):
        assert name not in rh.__all__
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        rh.fit_viscosity_from_mu(mu, eta)  # the new names are silent
        rh.viscosity_from_mu(mu, 0.3)


def test_the_free_energy_minimum_answers_as_the_old_dict_for_one_release_with_a_warning():
    mus = np.linspace(0.3, 0.7, 9)
    F = 40.0 * (mus - 0.52) ** 2
    r = fe.mu_from_free_energy(mus, F)  # no F_err: no errors, as the dict had no such keys
    assert r.mu_min == pytest.approx(0.52) and r.mu_min_err is None and r.mu_mean_err is None
    assert r.as_dict() == {"mu_min": r.mu_min, "mu_mean": r.mu_mean}
    with pytest.warns(DeprecationWarning, match="FreeEnergyMinimum: dict access is deprecated"):
        assert r["mu_min"] == r.mu_min
    with pytest.warns(DeprecationWarning):
        assert r.get("mu_min_err", -1.0) == -1.0
    with pytest.warns(DeprecationWarning):
        assert "mu_mean_err" not in r
    with pytest.raises(AttributeError):  # frozen
        r.mu_min = 0.0


def test_the_box_keyword_sigma_warns_and_means_sigma_box():
    p = _pot()
    mus = np.array([0.4, 0.5])
    with pytest.warns(DeprecationWarning, match=r"use sigma_box="):
        old = fe.epsilon_uniform(p, mus, 6, n_mc=200, sigma=8.0, seed=2, progress=False)
    new = fe.epsilon_uniform(p, mus, 6, n_mc=200, sigma_box=8.0, seed=2, progress=False)
    np.testing.assert_array_equal(old.eps, new.eps)
    assert new.settings["sigma"] == 8.0  # the stored settings keep their key
    with pytest.warns(DeprecationWarning):
        np.testing.assert_array_equal(
            fe.free_energy(mus, new.eps, 6, 0.1, sigma=8.0), fe.free_energy(mus, new.eps, 6, 0.1, sigma_box=8.0)
        )
    with pytest.warns(DeprecationWarning):
        a = VertexGas(p, 0.4, 20, sigma=6.0, box_every=0, seed=1)
    b = VertexGas(p, 0.4, 20, sigma_box=6.0, box_every=0, seed=1)
    assert a.sigma_box == b.sigma_box == 6.0
    ta, tb = a.run(30, sample_every=5, progress=False), b.run(30, sample_every=5, progress=False)
    np.testing.assert_array_equal(ta.energy, tb.energy)
    with pytest.warns(DeprecationWarning, match="VertexGas.sigma is deprecated"):
        assert a.sigma == 6.0
    with pytest.raises(TypeError, match="both 'sigma_box' and its deprecated name 'sigma'"):
        VertexGas(p, 0.4, 20, sigma=6.0, sigma_box=6.0)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        VertexGas(p, 0.4, 20, sigma_box=6.0)  # the new name is silent


def test_the_theory_result_names_its_two_mus():
    r = TheoryResult(summary={"mu_theory": 0.31, "mu_paper": 0.42})
    assert r.mu_controlled == 0.31 and r.mu_paper_route == 0.42
    with pytest.warns(DeprecationWarning, match="use TheoryResult.mu_controlled"):
        assert r.mu_theory == 0.31
    empty = TheoryResult(summary={})
    assert np.isnan(empty.mu_controlled) and np.isnan(empty.mu_paper_route)
