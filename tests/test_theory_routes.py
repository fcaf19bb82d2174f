"""The theory's routes as compute objects (forcespace.theory): each returns what the kernels it
wraps return, bit for bit; the paper's route recovers the ideal gas's μ exactly; results read
before ``compute`` raise; the leave-one-out parts need two points; no library message sends a
user into ``benches/``."""

from pathlib import Path

import numpy as np
import pytest

import forcespace
from forcespace import controlled as C
from forcespace import freeenergy as fe
from forcespace.forcebox import box_area
from forcespace.potential import ENERGY_FINITE, PairPotential
from forcespace.theory import (
    METHOD_AT_POINT,
    ControlledPrediction,
    DataEnergy,
    NullModel,
    PaperRoute,
    PointTheory,
    mu_within_range,
)


def test_results_before_compute_raise_attribute_error():
    for obj, name in ((PaperRoute(8), "mu_min"), (DataEnergy(), "finite"), (NullModel(), "mu_null")):
        with pytest.raises(AttributeError, match="call compute"):
            getattr(obj, name)


def test_settings_out_of_range_are_refused_naming_the_parameter():
    with pytest.raises(ValueError, match="n_vertices"):
        PaperRoute(1)
    with pytest.raises(ValueError, match="n_mc"):
        PaperRoute(8, n_mc=0)
    with pytest.raises(ValueError, match="mu_grid"):
        PaperRoute(8).compute(PairPotential.gaussian(-1.0, 0.5, 2.0), [0.4, 0.5], 8.0, 1e-3)


def test_paper_route_is_eq28_free_energy_and_its_minimum_bit_for_bit():
    p = PairPotential.anisotropic_gaussian(-1.5, 1.2, 0.7, 0.5, 3.0, h_hc=0.05, h_co=2.5)
    mus, nv, f, sigma, seed = np.linspace(0.3, 0.6, 7), 8, 2e-3, 10.0, 2**40 + 17
    r = PaperRoute(nv, n_mc=300, seed=seed).compute(p, mus, sigma, f)
    scan = fe.epsilon_uniform(p, mus, nv, n_mc=300, sigma_box=sigma, seed=seed, progress=False, keep_energies=True)
    F = fe.free_energy(mus, scan.eps, nv, f, sigma)
    th = fe.mu_from_free_energy(mus, F, F_err=scan.err, seed=seed % 2**32)
    assert np.array_equal(r.epsilon, scan.eps) and np.array_equal(r.free_energy, F)
    assert (r.mu_min, r.mu_min_err, r.mu_mean, r.mu_mean_err) == (
        th.mu_min,
        th.mu_min_err,
        th.mu_mean,
        th.mu_mean_err,
    )
    u = np.asarray(scan.energies)
    assert np.array_equal(r.sd_energy, u.std(axis=1))
    # ε = −ln mean e^{−U} lies between min U and min U + ln N_MC: the gap in [0, ln N_MC].
    assert np.all(r.eq28_gap >= 0) and np.all(r.eq28_gap <= np.log(300) + 1e-12)
    assert r.at_grid_edge == (int(np.argmin(F)) in (0, len(F) - 1))


def test_paper_route_recovers_the_ideal_gas_stationary_mu():
    # V = 0: every uniform configuration has U = 0, so ε = 0 exactly and Eq. 28's average rests
    # on all N_MC configurations (gap = ln N_MC). F is stationary where N_v f_p* = N_v/A + 3μ²/(2σ²).
    ideal = PairPotential.gaussian(0.0, 1.0, 2.0)
    nv, sigma, mu_star = 6, 8.0, 0.5
    f = (nv / float(box_area(mu_star, sigma)) + 3 * mu_star**2 / (2 * sigma**2)) / nv
    mus = np.linspace(0.40, 0.60, 21)
    r = PaperRoute(nv, n_mc=50, error_draws=0).compute(ideal, mus, sigma, f)
    assert np.all(r.epsilon == 0.0) and np.allclose(r.eq28_gap, np.log(50), rtol=0, atol=1e-12)
    assert r.mu_min == pytest.approx(mu_star, abs=2e-4) and not r.at_grid_edge
    assert np.isnan(r.mu_min_err)  # no draws asked for
    # Given ε (Eq. 27's route): the same F without Monte Carlo, no Eq. 28 diagnostics.
    g = PaperRoute(nv).compute(ideal, mus, sigma, f, epsilon=np.zeros_like(mus))
    assert np.array_equal(g.free_energy, r.free_energy) and g.eq28_gap is None and g.energies is None


def test_mu_within_range_keeps_the_boxes_that_hold_the_range():
    from forcespace import Cell
    from forcespace.forcebox import gamma_box

    mus = np.linspace(0.1, 0.9, 17)
    kept = mu_within_range(mus, 6.0, 3.0)
    assert 0 < len(kept) < len(mus)
    for m in mus:
        fits = Cell.from_gamma(gamma_box(m, 6.0)).max_cutoff >= 3.0
        assert (m in kept) == fits


def test_data_energy_is_the_kernel_and_flags_a_pair_inside_the_wall():
    import forcespace as fs
    from forcespace.tiling import tile

    tilings = [tile(fs.read_lfdem("tests/data/lfdem").snapshots[-1])]
    basis = C.PolarBasis()
    data = C.pair_structure(basis, tilings, C.R_EDGES)
    free = basis.potential(np.zeros(basis.n_features), 0.5 * data.min_sep)
    d = DataEnergy(nonbonded=True).compute(free, tilings)
    assert np.array_equal(d.energies, C.data_energy(free, tilings, nonbonded=True)) and d.finite and d.max == 0.0
    walled = basis.potential(np.zeros(basis.n_features), 1.0001 * data.min_sep)
    d = DataEnergy(nonbonded=True).compute(walled, tilings)
    assert not d.finite and d.max >= ENERGY_FINITE


def test_null_model_object_is_the_kernel():
    rho, nv, sf = np.array([0.5, 0.6, 0.55, 0.7]), np.array([100, 120, 90, 110]), np.array([8.0, 9.0, 7.5, 8.5])
    n = NullModel().compute(rho, nv, sf)
    k = C.null_model(rho, nv, sf)
    for key in ("rho_star", "mu_null", "mu_null_err"):
        assert np.array_equal(getattr(n, key), k[key], equal_nan=True)


def test_controlled_prediction_of_a_single_fit_has_no_leave_one_out_pressure():
    fit = {"pressure_obs": {"pressure": 1.0}, "coef": [], "wall": 0.1, "mu_obs": 0.5, "sigma_F": 8.0}
    p = ControlledPrediction(n_sweeps=10).compute({3: fit})
    assert np.isnan(p.pressure_loo[3])
    assert p.predictions[3]["mu"] is None and "fewer than two points" in p.predictions[3]["failed"][0]


def test_point_theory_without_readable_tilings_says_why():
    pot = PairPotential.gaussian(-1.0, 0.5, 2.0)
    npt = {"mean_mu": 0.4, "mean_mu_err": 0.01, "pressure": 1e-3}
    th = PointTheory(16, mu_min=0.3, mu_max=0.5, n_mu=3, n_mc=20).compute(pot, None, npt, 12.0, why="no tiling/")
    s = th.summary
    assert s["method"] == METHOD_AT_POINT and np.isnan(s["mu_theory"])
    assert np.isnan(s["data_energy_max"]) and s["data_energy_note"] == "not computed: no tiling/"
    assert s["free_energy_route"] == "done" and "(p2)" in s["paper_verdict"]
    assert th.controlled_fit is None and s["controlled"].startswith("off")


def test_no_library_message_points_into_benches():
    package = Path(forcespace.__file__).resolve().parent
    hits = [
        f"{p.relative_to(package)}:{i}"
        for p in sorted(package.rglob("*.py"))
        for i, line in enumerate(p.read_text(encoding="utf-8").splitlines(), 1)
        if "benches/" in line
    ]
    assert hits == []


def test_point_theory_refuses_an_unknown_grid_and_an_empty_range():
    with pytest.raises(ValueError, match="mu_grid"):
        PointTheory(16, mu_min=0.3, mu_max=0.5, n_mu=3, n_mc=20, mu_grid="linear")
    with pytest.raises(ValueError, match="mu_min"):
        PointTheory(16, mu_min=0.5, mu_max=0.3, n_mu=3, n_mc=20)
