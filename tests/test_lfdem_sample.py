"""LF_DEM import on the real sample run (tests/data/lfdem): physics checks of the mapping."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import forcespace
from forcespace.lfdem import read_lfdem

DATA = Path(__file__).parent / "data" / "lfdem"
NAME = "D2N500VF0.78Bidi1.4_0.5Square_1__params_stress10r_shear"
L = 51.6458


@pytest.fixture(scope="module")
def run():
    return forcespace.read_lfdem(DATA / NAME)


def _net_force_and_drag(s):
    """Per particle: the sum of the pair forces acting on it (force of i on j acts on j, the
    opposite on i) and LF_DEM's one-body drag −a_i (U_i − γ̇ y_i x̂)."""
    total = s.total_force()
    net = np.zeros((s.n_particles, 2))
    np.add.at(net, s.pairs[:, 1], total)
    np.add.at(net, s.pairs[:, 0], -total)
    affine = np.c_[s.shear_rate * s.positions[:, 1], np.zeros(s.n_particles)]
    drag = -s.radii[:, None] * (s.velocities - affine)
    return net, drag


def test_every_way_of_naming_the_run_finds_it():
    for spec in (DATA / NAME, DATA, DATA / f"par_{NAME}.dat", DATA / f"st_{NAME}.dat", str(DATA / NAME)):
        assert read_lfdem(spec).files["int"] == DATA / f"int_{NAME}.dat"


def test_snapshots_hold_the_sample(run):
    assert [s.strain for s in run.snapshots] == [0.9, 1.0]
    assert [s.n_pairs for s in run.snapshots] == [1212, 1218]  # pair counts differ per snapshot
    assert run.header["np"] == 500 and run.header["VF"] == 0.78
    for s in run.snapshots:
        assert s.n_particles == 500
        assert sorted(np.unique(s.radii)) == [1.0, 1.4]
        assert np.sum(s.radii == 1.4) == 169
        assert s.stress == 10.0
        # centred box (LF_DEM origin_zero_flow), x–z mapped to x–y
        assert np.all(np.abs(s.positions) <= L / 2 + 1e-9)
        assert set(np.unique(s.forces["contact_normal"][s.contact_state == 0])) == {0.0}
    np.testing.assert_array_equal(run.snapshots[0].cell_matrix, [[L, 46.4813], [0.0, L]])
    assert run.snapshots[1].shear_rate == -0.00550131


def test_pair_normals_match_lees_edwards_minimum_image(run):
    """n from i to j in the file equals the minimum image of x_j − x_i in the sheared cell
    (to the 6 printed digits): checks the axis map and the sign of the shear displacement."""
    for s in run.snapshots:
        d = s.pair_vectors()
        r = np.hypot(d[:, 0], d[:, 1])
        n = s.forces["repulsion"] / np.hypot(*s.forces["repulsion"].T)[:, None]
        assert np.max(np.abs(d / r[:, None] - n)) < 2e-4
        gap = 2 * r / (s.radii[s.pairs[:, 0]] + s.radii[s.pairs[:, 1]]) - 2
        assert np.all(gap < 0.5 + 1e-3)  # lubrication range
        assert np.all(gap[s.contact_state > 0] < 1e-3)


def test_repulsion_and_contact_forces_push_j_away_from_i(run):
    for s in run.snapshots:
        d = s.pair_vectors()
        assert np.all(np.einsum("ma,ma->m", d, s.forces["repulsion"]) > 0)
        c = s.contact_state > 0
        assert np.all(np.einsum("ma,ma->m", d[c], s.forces["contact_normal"][c]) > 0)
        # tangential contact force is perpendicular to the pair vector
        t = s.forces["contact_tangential"]
        assert np.max(np.abs(np.einsum("ma,ma->m", d, t)) / np.hypot(*d.T)) < 1e-4 * np.max(np.abs(t))


def test_force_balance_closes_on_every_particle(run):
    """contact + repulsion + lubrication + drag = 0 per particle (overdamped, no inertia)."""
    for s in run.snapshots:
        net, drag = _net_force_and_drag(s)
        residual = np.hypot(*(net + drag).T)
        typical = np.median(np.hypot(*net.T))
        rel_median = np.median(residual) / typical
        rel_max = np.max(residual) / np.max(np.hypot(*drag.T))
        print(f"strain {s.strain}: median residual/median force {rel_median:.2e}, max residual/max drag {rel_max:.2e}")
        assert rel_median < 1e-4
        assert rel_max < 1e-3
        # without lubrication and drag the balance is far off (README: 15–60%)
        no_hydro = np.zeros_like(net)
        f = s.total_force(["contact_normal", "contact_tangential", "repulsion"])
        np.add.at(no_hydro, s.pairs[:, 1], f)
        np.add.at(no_hydro, s.pairs[:, 0], -f)
        assert np.median(np.hypot(*no_hydro.T)) / typical > 0.1


def test_pair_virial_gives_the_files_shear_stress_and_pressure(run):
    """−6π Σ_xy/(Lx Ly) of all pair forces plus the solvent's γ̇η0 equals the imposed
    σ_xy = 10σ0 in the st_ file; 6π (Σ_xx + Σ_yy)/(2 Lx Ly) its 2D particle pressure."""
    ts = run.timeseries
    for s in run.snapshots:
        k = int(np.argmin(np.abs(ts["strain"] - s.strain)))
        assert ts["strain"][k] == pytest.approx(s.strain)
        area = s.cell.area
        vir = s.virial()
        shear = -6 * np.pi * vir[0, 1] / area + s.shear_rate
        pressure = 6 * np.pi * (vir[0, 0] + vir[1, 1]) / (2 * area)
        print(
            f"strain {s.strain}: shear {shear:.5f} vs {ts['shear_stress'][k]}, "
            f"pressure {pressure:.5f} vs {ts['particle_pressure'][k]:.5f}"
        )
        assert shear == pytest.approx(ts["shear_stress"][k], rel=1e-2)
        assert pressure == pytest.approx(ts["particle_pressure"][k], rel=1e-2)
        assert ts["shear_stress"][k] == pytest.approx(10.0)


def test_spin_maps_to_our_z_axis(run):
    """Our angular velocity is −ω_y of LF_DEM: its mean has the sign of the affine spin −γ̇/2."""
    for s in run.snapshots:
        assert np.sign(np.mean(s.angular_velocities)) == np.sign(-s.shear_rate)


def test_timeseries_columns_and_units(run):
    ts, units = run.timeseries, run.timeseries_units
    assert set(ts) == set(units)
    assert len({len(v) for v in ts.values()}) == 1 and len(ts["time"]) == 116
    assert units["shear_stress"] == "sigma0" and units["viscosity"] == "eta0" and units["strain"] == "1"
    # σ = η γ̇ (viscosity in η0, stress in σ0, rate in F0/(6πη0a²))
    np.testing.assert_allclose(ts["viscosity"] * ts["shear_rate"], ts["shear_stress"], rtol=1e-4)
    # 2D pressure, not LF_DEM's 3D "particle pressure" column: first row −(−2.03612 − 1.16217)/2
    assert ts["particle_pressure"][0] == pytest.approx((2.03612 + 1.16217) / 2)
    np.testing.assert_array_equal(ts["n_interactions"][[90, 100]], [1212, 1218])
