"""The spinodal diagnosis (forcespace.spinodal, issue 22 item 1): B = ∫(e^{−V} − 1) d²h on the
package's tabulated potential against closed forms (hard disks, a square well, V = −ln g2 of a
Gaussian g2 bump), the bootstrap error against the analytic standard error, the mean-field
curvature that makes ρ_v·B = 1 the spinodal, and the record in potential/spinodal."""

from __future__ import annotations

import numpy as np
import pytest

from forcespace import io, store
from forcespace.correlation import G2
from forcespace.potential import PairPotential
from forcespace.spinodal import (
    Spinodal,
    bootstrap_b,
    diagnose,
    mean_field_curvature,
    quadrature,
    range_reason,
    second_virial_b,
)


def _grid(half, dx):
    n = int(round(half / dx))
    x = np.arange(-n, n + 1) * dx
    hx, hy = np.meshgrid(x, x, indexing="ij")
    return x, np.hypot(hx, hy)


@pytest.mark.parametrize("r_max", [0.05, 2.3, 11.7])
def test_the_quadrature_integrates_the_disk_area(r_max):
    h, w = quadrature(r_max)
    assert np.sum(w) == pytest.approx(np.pi * r_max**2, rel=1e-12)
    assert np.max(np.hypot(h[:, 0], h[:, 1])) < r_max


def test_hard_disks_have_b_minus_pi_d2_so_rho_b_is_negative():
    """Sign convention: B = ∫(e^{−V} − 1) d²h, so a hard disk of diameter d has B = −π d² and
    ρ_v·B = −π d² ρ_v < 0 (never past the spinodal)."""
    x, _ = _grid(2.0, 0.01)
    zero = np.zeros((len(x), len(x)))
    # the wall (V = 1e12 inside d): exact where d is a ring edge, else within one ring
    for d, tol in ((1.0, 1e-9), (0.7371, 2 * np.pi * 0.7371 * 0.05)):
        wall = PairPotential.from_table(x, x, zero, h_hc=None, h_co=None, wall=d)
        assert second_virial_b(wall) == pytest.approx(-np.pi * d * d, abs=tol)
    sp = diagnose(PairPotential.from_table(x, x, zero, h_hc=None, h_co=None, wall=1.0), rho_v=1.4)
    assert sp.rho_v_B == pytest.approx(-np.pi * 1.4, abs=1e-9)
    assert not sp.past and sp.reason().startswith("before its spinodal: ρ_v·B = -4.4 < 1")


def test_a_tabulated_hard_disk_is_off_by_at_most_its_bilinear_edge():
    """V2 = 20 k_BT (the empty-bin value) on the nodes inside d, 0 outside: bilinear between
    nodes smears the step over one cell, so |B + π d²| ≤ 2π d · √2 dx."""
    for dx in (0.02, 0.005):
        x, r = _grid(1.5, dx)
        pot = PairPotential.from_table(x, x, np.where(r < 0.8, 20.0, 0.0), h_hc=None, h_co=None)
        b = second_virial_b(pot)
        assert abs(b + np.pi * 0.64) <= 2 * np.pi * 0.8 * np.sqrt(2) * dx, (dx, b)
    assert abs(b + np.pi * 0.64) < 0.01  # the finer table is within 0.3 %


@pytest.mark.parametrize("eps", [0.5, 1.5])
def test_a_square_well_matches_its_closed_form_and_crosses_the_spinodal_at_1_over_b(eps):
    """V = ∞ (wall) for |h| < d, −ε for d < |h| < λd, 0 beyond:
    B = −π d² + (e^ε − 1) π d² (λ² − 1); tolerance: the bilinear outer edge of the table."""
    d, lam, dx = 0.5, 1.6, 0.0025
    x, r = _grid(1.2, dx)
    pot = PairPotential.from_table(x, x, np.where(r < lam * d, -eps, 0.0), h_hc=None, h_co=None, wall=d)
    exact = -np.pi * d * d + np.expm1(eps) * np.pi * d * d * (lam * lam - 1)
    b = second_virial_b(pot)
    assert b == pytest.approx(exact, abs=2 * np.pi * lam * d * np.sqrt(2) * dx * np.expm1(eps))
    assert b == pytest.approx(exact, rel=0.01)
    if b > 0:  # an attractive well: past the spinodal once ρ_v > 1/B
        below, above = diagnose(pot, 0.9 / b), diagnose(pot, 1.1 / b)
        assert not below.past and above.past
        assert above.reason() == "past its spinodal: ρ_v·B = 1.1 > 1, F(A) has no minimum"
    else:
        assert not diagnose(pot, 5.0).past


def _bump_g2(n_snap, amp_sd, seed=3, amp=2.0, w=0.3, dx=0.02, half=2.0):
    """A Cartesian G2 whose snapshots are g2_k = 1 + a_k exp(−|h|²/2w²), a_k ~ N(amp, amp_sd)."""
    edges = (np.arange(-int(half / dx), int(half / dx) + 1)) * dx
    c = 0.5 * (edges[1:] + edges[:-1])
    hx, hy = np.meshgrid(c, c, indexing="ij")
    bump = np.exp(-(hx**2 + hy**2) / (2 * w * w))
    a = np.random.default_rng(seed).normal(amp, amp_sd, n_snap)
    per = 1.0 + a[:, None, None] * bump
    g = G2(
        grid="cartesian",
        edges=(edges, edges),
        g2=per.mean(axis=0),
        err=per.std(axis=0, ddof=1) / np.sqrt(n_snap),
        counts=np.full(bump.shape, 1e6),
        per_snapshot=per,
        n_vertices=np.full(n_snap, 700),
        areas=np.full(bump.shape, dx * dx),
    )
    return g, a, 2 * np.pi * w * w


def test_v_minus_ln_g2_gives_b_equal_to_the_integral_of_g2_minus_1():
    """For V = −ln g2 (no core, no cut-off) e^{−V} − 1 = g2 − 1: B = ∫(g2 − 1) d²h = a·2πw² for
    a Gaussian bump; a g2 peak (clustering) is an attraction, B > 0."""
    g, a, area = _bump_g2(12, 0.3)
    pot = PairPotential.from_g2(g, h_hc=None, h_co=None)
    assert second_virial_b(pot) == pytest.approx(a.mean() * area, rel=2e-3)


def test_the_bootstrap_error_of_rho_b_is_the_standard_error_over_snapshots():
    """B is linear in the mean g2 here, so the bootstrap s.d. of B must equal
    2πw² · s.d.(a_k)/√n (× √((n−1)/n), the bootstrap's own factor), within its sampling error;
    the error of ρ_v adds in quadrature."""
    n = 20
    g, a, area = _bump_g2(n, 0.5)
    pot = PairPotential.from_g2(g, h_hc=None, h_co=None)
    boots = bootstrap_b(pot, g, n_boot=400, seed=1)
    expected = area * a.std(ddof=1) / np.sqrt(n) * np.sqrt((n - 1) / n)
    assert np.std(boots, ddof=1) == pytest.approx(expected, rel=0.15)
    assert np.mean(boots) == pytest.approx(a.mean() * area, abs=3 * expected / np.sqrt(400) + 2e-3 * area)
    sp = diagnose(pot, 1.5, 0.03, g2=g, n_boot=400, seed=1)
    assert sp.B_err == pytest.approx(np.std(boots, ddof=1))
    assert sp.rho_v_B_err == pytest.approx(np.hypot(1.5 * sp.B_err, sp.rho_v_B * 0.02))
    assert sp.n_boot == 400 and sp.past
    assert sp.reason().startswith("past its spinodal: ρ_v·B = ") and " ± " in sp.reason()
    # one snapshot: no bootstrap, no statistical error
    one = G2(**{**g.__dict__, "per_snapshot": g.per_snapshot[:1]})
    assert len(bootstrap_b(pot, one)) == 0 and np.isnan(diagnose(pot, 1.5, g2=one).B_err)


def test_the_mean_field_free_energy_is_concave_past_rho_b_1():
    """F(A) = −M ln(1 + B/A) − N ln A (+ N f A): the exact second derivative agrees with a finite
    difference, and its sign flips where (N − 1)B/A ≈ 1 (to O(B/A))."""
    n, b = 400, 2.0
    m = n * (n - 1) / 2

    def F(a):
        return -m * np.log1p(b / a) - n * np.log(a)

    for a in (300.0, 1200.0, 5000.0):
        h = 1e-3 * a
        fd = (F(a + h) - 2 * F(a) + F(a - h)) / h**2
        assert mean_field_curvature(a, n, b) == pytest.approx(fd, rel=1e-4)
    a_s = (n - 1) * b  # the spinodal area to leading order
    assert mean_field_curvature(0.95 * a_s, n, b) < 0 < mean_field_curvature(1.05 * a_s, n, b)
    assert range_reason(b, 128, [100.0, 200.0]).startswith("past its spinodal: ρ·B = 1.3–2.6")
    assert range_reason(b, 128, [100.0, 400.0]).startswith("crosses its spinodal")
    assert range_reason(-b, 128, [100.0]).startswith("before its spinodal")


def test_the_record_round_trips_and_is_optional(tmp_path):
    sp = Spinodal(B=3.2, B_err=0.4, rho_v=1.5, rho_v_err=0.02, rho_v_B=4.8, rho_v_B_err=0.6, n_boot=100, range=9.5)
    path = tmp_path / "r.h5"
    with io.open_results(path, "w") as f:
        pot = io.stage_group(io.point_group(f, 0.76, 1.0, create=True), "potential", create=True)
        assert store.read_spinodal(pot) is None  # files written before the record: None
        store.write_spinodal(pot, sp)
    with io.open_results(path) as f:
        grp = io.point_group(f, 0.76, 1.0)["potential"]
        back = store.read_spinodal(grp)
        attrs = io.read_attrs(grp["spinodal"])
    assert back == sp
    assert attrs["reason"] == "past its spinodal: ρ_v·B = 4.8 ± 0.6 > 1, F(A) has no minimum"
    assert attrs["past"] is True or attrs["past"] == 1
    assert attrs["scalar_units"]["B"] == "<|f|>^2" and attrs["convention"].startswith("B = integral of (exp(-V) - 1)")


def test_b_is_the_b_of_the_free_energy_routes_second_virial():
    """The same B as forcespace.freeenergy.second_virial (its Cartesian midpoint rule) on a
    g2-like attraction with the paper's hard core and Fermi cut-off: one convention throughout."""
    from forcespace.freeenergy import second_virial

    x, r = _grid(3.0, 0.02)
    v2 = -np.log1p(3.0 * np.exp(-(r**2) / (2 * 0.4**2)))  # V2 = −ln g2 of a bump, attractive
    pot = PairPotential.from_table(x, x, v2, h_hc=0.02, h_co=2.5, steepness=3.0)
    b = second_virial_b(pot)
    assert b > 0
    assert b == pytest.approx(second_virial(pot, [0.4], 64, n_grid=3001)["B"], rel=5e-3)


def test_the_disc_fraction_of_the_cell_is_recorded_and_flagged_above_a_quarter(tmp_path):
    # B over a disc that covers much of the cell is pulled towards 0 by g2's normalisation
    # (∫(g2 − 1) = 0 over the cell): the fraction π range²/A_cell is recorded, flagged > 25 %.
    x = np.linspace(-4, 4, 81)
    pot = PairPotential.from_table(x, x, np.zeros((81, 81)), h_hc=None, h_co=None, wall=0.5, range=3.0)
    small = diagnose(pot, 1.0, cell_area=4 * np.pi * 9.0)  # disc = 25 % of the cell: not flagged
    big = diagnose(pot, 1.0, cell_area=2 * np.pi * 9.0)  # 50 %
    assert small.disc_fraction == pytest.approx(0.25, rel=1e-12) and not small.disc_flagged
    assert big.disc_fraction == pytest.approx(0.5, rel=1e-12) and big.disc_flagged
    assert big.reason().endswith(
        "not a diagnosis: the disc |h| < range covers 50% of the cell (> 25%), g2's normalisation pulls B towards 0"
    )
    assert "not a diagnosis" not in small.reason()
    assert diagnose(pot, 1.0).disc_fraction is None
    with pytest.raises(ValueError, match="cell_area must be None or finite and > 0"):
        diagnose(pot, 1.0, cell_area=0.0)
    path = tmp_path / "r.h5"
    with io.open_results(path, "w") as f:
        grp = io.stage_group(io.point_group(f, 0.76, 1.0, create=True), "potential", create=True)
        store.write_spinodal(grp, big)
    with io.open_results(path) as f:
        back = store.read_spinodal(io.point_group(f, 0.76, 1.0)["potential"])
    assert (back.disc_fraction, back.cell_area, back.reason()) == (big.disc_fraction, big.cell_area, big.reason())
