"""The controlled route (forcespace.controlled): the polar basis is exact for the ideal gas and
linear in its coefficients, the null model and the leave-one-out means are exact, the pressure
at the data's box is the ideal gas's N/A (+ the Jacobian) for V = 0, NPT chains of the ideal gas
from three starts agree (criterion i passes), and the criteria report "undefined" with the failed
criterion otherwise; the compiled table and the wall through the Python API."""

import numpy as np
import pytest

from forcespace import controlled as C
from forcespace.forcebox import box_area, mu_of_area
from forcespace.potential import PairPotential
from forcespace.vertexgas import VertexGas


def test_basis_features_of_the_ideal_gas_are_the_integrals_of_the_basis():
    basis = C.PolarBasis(np.array([0.0, 0.5, 1.0, 2.0]))
    ideal = basis.ideal(n_grid=1201).reshape(basis.n_radial, -1)
    # Monopole hats: ∫ φ_i d²h = 2π ∫ φ_i(r) r dr (exact for piecewise-linear hats).
    k = basis.knots

    def hat_integral(i):
        from scipy.integrate import quad

        lo, hi = k[max(i - 1, 0)], k[i + 1]
        f = lambda r: np.interp(r, k, np.eye(len(k))[i]) * r  # noqa: E731
        return 2 * np.pi * quad(f, lo, hi, points=[k[i]])[0]

    for i in range(basis.n_radial):
        assert ideal[i, 0] == pytest.approx(hat_integral(i), rel=2e-3)
    # Harmonics integrate to zero over the angle.
    assert np.all(np.abs(ideal[:, 1:]) < 2e-3 * ideal[:, :1])


def test_potential_is_the_coefficients_times_the_features_of_one_pair():
    basis = C.PolarBasis()
    rng = np.random.default_rng(1)
    coef = rng.normal(size=basis.n_features)
    h = rng.uniform(-3.2, 3.2, size=(400, 2))
    direct = basis.value(coef, h)
    via_features = np.array([coef @ basis.features(x[None, :]) for x in h])
    np.testing.assert_allclose(direct, via_features, atol=1e-12)
    assert np.all(direct[np.hypot(h[:, 0], h[:, 1]) >= basis.range] == 0.0)


def test_null_model_and_leave_one_out_are_exact():
    sigma, mu, n = 11.0, 0.42, 640
    rho = n / box_area(mu, sigma)
    assert C.mu_null(n, sigma, rho) == pytest.approx(mu, abs=1e-14)
    assert C.mu_null(n, sigma, rho) == pytest.approx(mu_of_area(n / rho, sigma), abs=1e-14)
    v = np.array([1.0, 2.0, 4.0, np.nan])
    np.testing.assert_allclose(C.loo_means(v)[:3], [3.0, 2.5, 1.5])
    assert C.loo_means(v)[3] == pytest.approx(7 / 3)


def test_pressure_at_the_data_box_is_the_ideal_gas_law_for_v_zero():
    basis = C.PolarBasis(np.array([0.0, 0.5, 1.0]))
    pot = basis.potential(np.zeros(basis.n_features), wall=1e-6)
    sigma, mu, n = 8.0, 0.4, 120
    vg = VertexGas(pot, mu, n, sigma_box=sigma, box_every=0, step=0.3, seed=3)
    tr = vg.run(200, sample_every=20, snapshot_every=20, progress=False)
    p = C.pressure_at_data(vg, tr, mu, sigma)
    assert p["dUdA"] == 0.0
    assert p["pressure"] == pytest.approx(n / box_area(mu, sigma) + 3 * mu**2 / (2 * sigma**2), rel=1e-12)


def test_ideal_gas_npt_starts_agree_and_pass_criterion_i():
    basis = C.PolarBasis(np.array([0.0, 0.5, 1.0]))
    pot = basis.potential(np.zeros(basis.n_features), wall=1e-6)
    sigma, n, mu_target = 8.0, 150, 0.45
    pressure = n / box_area(mu_target, sigma)
    starts = C.npt_starts(pot, mu_target, sigma, n, pressure, n_equil=600, n_sweeps=1500, seed=5)
    mus = [s["mu"] for s in starts]
    assert max(mus) - min(mus) <= 0.01, mus
    crit = C.criteria(starts, chi2=1.0, data_energies=[0.0, 0.0])
    assert crit["i"] and crit["ii"] and crit["iii"], crit["failed"]
    # The ideal gas's mode of μ: p(A) ∝ A^N e^{−ΠA} |dA/dμ| peaks within 0.01 of μ(N/Π).
    assert crit["mu"] == pytest.approx(mu_target, abs=0.01)


def test_criteria_say_undefined_and_name_the_failed_criterion():
    class T:
        mu = np.array([0.3, 0.31])

    starts = [
        {"mu": 0.30, "u1": -10.0, "u2": -10.0, "u_err": 0.1, "trace": T},
        {"mu": 0.36, "u1": -10.0, "u2": -30.0, "u_err": 0.1, "trace": T},
    ]
    crit = C.criteria(starts, chi2=9.0, data_energies=[1e12])
    assert crit["mu"] is None
    assert [f[:5] for f in crit["failed"]] == ["(i) s", "(ii) ", "(iii)"]


def test_a_start_whose_box_cannot_hold_the_range_fails_criterion_i_instead_of_raising():
    # Range 3 at sigma_F = 8: the box at mu = 0.85 is narrower than 6 (twice the range), at 0.45
    # it is not. The high start is reported (mu NaN, the engine's reason), the others run, and
    # (i) fails naming it: "undefined", never an exception out of the study.
    basis = C.PolarBasis()
    pot = basis.potential(np.zeros(basis.n_features), wall=1e-6)
    sigma, n = 8.0, 150
    starts = C.npt_starts(
        pot, 0.75, sigma, n, n / box_area(0.75, sigma), offsets=(-0.3, 0.1), n_equil=50, n_sweeps=100, seed=5
    )
    assert np.isfinite(starts[0]["mu"]) and starts[0]["trace"] is not None
    assert np.isnan(starts[1]["mu"]) and "range" in starts[1]["error"]
    crit = C.criteria(starts, chi2=1.0, data_energies=[0.0])
    assert not crit["i"] and crit["mu"] is None
    assert "cannot run" in crit["failed"][0] and "0.850" in crit["failed"][0]


def test_wall_from_the_data_keeps_the_data_energy_finite():
    import forcespace as fs
    from forcespace.tiling import tile

    run = fs.read_lfdem("tests/data/lfdem")
    tilings = [tile(run.snapshots[-1])]
    basis = C.PolarBasis()
    data = C.pair_structure(basis, tilings, np.arange(0, 3.0001, 0.1))
    wall = C.data_core(data)
    assert 0 < wall < data.min_sep
    pot = basis.potential(np.zeros(basis.n_features), wall)
    assert np.all(C.data_energy(pot, tilings) == 0.0)
    # The same wall just above the smallest non-bonded separation excludes that pair.
    pot2 = basis.potential(np.zeros(basis.n_features), data.min_sep * 1.0001)
    assert np.all(C.data_energy(pot2, tilings) >= 1e12)
    # Most pairs closer than 0.066 are bonded faces (the h → 0 peak of g2).
    assert data.bonded_fraction_small > 0.5


def test_compiled_table_and_wall_through_the_python_api():
    x = np.linspace(-2.0, 2.0, 21)
    hx, hy = np.meshgrid(x, x, indexing="ij")
    v = -np.exp(-(hx**2 + 2 * hy**2))
    plain = PairPotential.from_table(x, x, v, h_hc=None, h_co=None)
    fast = PairPotential.from_table(x, x, v, h_hc=None, h_co=None, compile=True)
    walled = PairPotential.from_table(x, x, v, h_hc=None, h_co=None, wall=0.05, compile=True)
    rng = np.random.default_rng(2)
    h = rng.uniform(-1.8, 1.8, size=(5000, 2))
    np.testing.assert_allclose(fast(h), plain(h), atol=1e-12)
    r = np.hypot(h[:, 0], h[:, 1])
    assert np.all(walled(h)[r < 0.05] == 1e12)
    np.testing.assert_allclose(walled(h)[r >= 0.05], plain(h)[r >= 0.05], atol=1e-12)
    vg = VertexGas(walled, 0.4, 200, sigma_box=6.0, box_every=0, seed=1)
    vg.run(30, progress=False)
    assert vg.trace.pairs > 0
    # energy_at(mu) is the energy of the same scaled configuration in the box Γ(mu).
    other = VertexGas(walled, 0.38, s=vg.scaled, sigma_box=6.0, box_every=0)
    assert vg.energy_at(0.38) == pytest.approx(other.full_energy(), rel=1e-12, abs=1e-12)
