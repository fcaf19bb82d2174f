"""The supplement's height unit (issue 31, item 1): ``force_unit="supplement"`` is σ_xy·L_2000/15,
so a tiling of N particles has Γyy = 15·√(N/2000) (15 at the supplement's N = 2000, 7.5 at
N = 500) and its heights are those in F0 divided by that unit; ⟨|f|⟩ stays available."""

import numpy as np
import pytest
from tiling_networks import delaunay_network

from forcespace import ParameterError, Snapshot
from forcespace.tiling import SUPPLEMENT_GAMMA_YY, resolve_force_unit, supplement_gamma_yy, tile

# Imposed Γ in F0 (columns Γx, Γy): shear Γyy = −Γxx = 2 (σ_xy > 0), pressure 𝒫 = Γyx − Γxy = 7.
GAMMA = np.array([[-2.0, -3.0], [4.0, 2.0]])


def _network(n, seed=3):
    """A balanced 50-particle network with Γ = GAMMA (F0), padded with ``n − 50`` rattlers (no
    pairs: removed by the tiling, but counted in N, which sets L_2000 = L·√(2000/N))."""
    side = 10.0
    for s in range(seed, seed + 20):
        res = delaunay_network(50, seed=s, strain=0.0, lx=side, ly=side, gamma=GAMMA)
        if res is not None:
            break
    else:
        raise AssertionError("no non-degenerate network")
    snap = res[0]
    extra = np.random.default_rng(seed).random((n - 50, 2)) * side
    pos = np.vstack([snap.positions, extra])
    rad = np.concatenate([snap.radii, np.full(n - 50, float(np.min(snap.radii)))])
    forces = {k: np.asarray(v) for k, v in snap.forces.items()}
    return Snapshot.from_arrays(pos, rad, (side, side), np.asarray(snap.pairs), forces), side


def _sigma_xy(snap, side):
    """Tension-positive shear stress of the pair forces, −Σ_xy/L², computed from the snapshot."""
    pos = np.asarray(snap.positions)
    pairs = np.asarray(snap.pairs)
    r, _ = snap.cell.minimum_image(pos[pairs[:, 1]] - pos[pairs[:, 0]])
    f = snap.total_force(None)
    return -float(np.sum(r[:, 0] * f[:, 1])) / side**2


@pytest.mark.parametrize("n, expected", [(50, 15 * np.sqrt(50 / 2000)), (500, 7.5), (2000, 15.0)])
def test_supplement_unit_gives_gamma_yy_15_at_n2000_and_scales_with_the_box_side(n, expected):
    snap, side = _network(n)
    f0 = tile(snap, force_unit="F0")
    t = tile(snap, force_unit="supplement")
    # the known factor: σ_xy·ℓ with ℓ = L_2000/15 = L·√(2000/N)/15, from the stress of the forces
    factor = _sigma_xy(snap, side) * side * np.sqrt(2000 / n) / 15.0
    assert factor == pytest.approx(GAMMA[1, 1] / expected, rel=1e-9)
    assert t.force_unit == pytest.approx(factor, rel=1e-9)
    assert t.unit_name == "supplement"
    assert supplement_gamma_yy(n) == pytest.approx(expected, rel=1e-12)
    assert t.gamma_yy == pytest.approx(expected, rel=1e-9)
    np.testing.assert_allclose(t.gamma, GAMMA / factor, rtol=1e-8, atol=1e-10)
    np.testing.assert_allclose(t.heights, f0.heights / factor, rtol=1e-8, atol=1e-9)
    np.testing.assert_allclose(t.edge_forces, f0.edge_forces / factor, rtol=1e-8, atol=1e-9)
    assert t.tile_areas.sum() == pytest.approx(np.linalg.det(t.gamma), rel=1e-8)
    # unit-free quantities do not change
    assert t.mu == pytest.approx(f0.mu, rel=1e-10)
    assert t.n_vertices == f0.n_vertices
    assert t.area * factor**2 == pytest.approx(f0.area, rel=1e-9)


def test_supplement_unit_is_stress_based_and_mean_unit_stays_available():
    snap, _ = _network(50)
    t = tile(snap, force_unit="supplement")
    m = tile(snap)  # the default: ⟨|f|⟩
    assert m.unit_name == "mean"
    assert np.mean(np.linalg.norm(m.edge_forces, axis=1)) == pytest.approx(1.0, rel=1e-12)
    assert t.gamma_yy != pytest.approx(m.gamma_yy, rel=1e-3)
    # the conversion of a stored tiling equals tiling in that unit, both ways
    conv = m.with_force_unit("supplement")
    np.testing.assert_allclose(conv.heights, t.heights, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(conv.gamma, t.gamma, rtol=1e-9, atol=1e-12)
    assert conv.unit_name == "supplement" and conv.force_unit == pytest.approx(t.force_unit, rel=1e-12)
    back = t.with_force_unit("mean")
    np.testing.assert_allclose(back.heights, m.heights, rtol=1e-9, atol=1e-12)
    assert back.unit_name == "mean"


def test_supplement_unit_refuses_a_network_without_positive_shear_stress():
    res = delaunay_network(40, seed=2, strain=0.0, gamma=np.array([[2.0, -3.0], [4.0, -2.0]]))  # Γyy < 0
    with pytest.raises(ParameterError, match="force_unit='supplement' needs a positive shear stress"):
        tile(res[0], force_unit="supplement")
    with pytest.raises(ParameterError, match="force_unit must be one of"):
        tile(res[0], force_unit="sigma")
    with pytest.raises(ParameterError, match="n_particles must be an integer >= 1"):
        supplement_gamma_yy(0)
    with pytest.raises(ParameterError, match="force_unit must be > 0"):
        resolve_force_unit(-1.0, mean_force=1.0, gamma_yy=1.0, n_particles=10)
    assert SUPPLEMENT_GAMMA_YY == 15.0


# ----------------------------------------------------------------------------- the pipeline's key
def _tiled_point(tmp_path, unit):
    """The tiling stage of the pipeline (``[tiling] force_unit = unit``, 2 snapshots) on the
    shipped N = 500 point (0.76, 10σ0); returns its tilings and summary."""
    import forcespace
    from forcespace import io, store
    from forcespace.config import load_config
    from forcespace.pipeline import stages

    ref = forcespace.reference_study()
    path = tmp_path / f"{unit}.h5"
    ctx = {"phi": 0.76, "sigma": 10.0, "seed": 1, "input_file": str(ref.path)}
    with io.open_results(path, "a") as f:
        io.point_group(f, 0.76, 10.0, create=True)
    stages.import_simulation(path, ctx)
    cfg = load_config(None, preset="quick", overrides={"tiling": {"force_unit": unit, "snapshots": 2}})
    with io.open_results(path, "a") as f:
        point = io.point_group(f, 0.76, 10.0)
        stages.run_tiling(cfg, point, ctx)
        grp = io.stage_group(point, "tiling")
        return store.read_tilings(grp), store.read_tiling_summary(grp)


def test_the_pipeline_tiles_in_the_configured_unit_and_records_it(tmp_path):
    mean, s_mean = _tiled_point(tmp_path, "mean")
    sup, s_sup = _tiled_point(tmp_path, "supplement")
    assert [t.unit_name for t in mean] == ["mean"] * 2 and [t.unit_name for t in sup] == ["supplement"] * 2
    assert s_mean["unit_name"] == "mean" and s_sup["unit_name"] == "supplement"
    for m, s in zip(mean, sup):
        assert s.gamma_yy == pytest.approx(7.5, rel=1e-9)  # 15·√(500/2000)
        # the same tiling, heights scaled by the ratio of the units
        np.testing.assert_allclose(s.heights, m.heights * m.force_unit / s.force_unit, rtol=1e-8, atol=1e-9)
        assert s.mu == pytest.approx(m.mu, rel=1e-10) and s.n_vertices == m.n_vertices
    # the recorded unit [F0] is σ_xy·ℓ: ℓ = L_2000/15 from the box, σ_xy = Γyy[F0]/L of each tiling
    side = np.sqrt(abs(np.linalg.det(sup[0].cell_matrix)))
    assert s_sup["unit_length"] == pytest.approx(side * np.sqrt(2000 / 500) / 15, rel=1e-12)
    assert s_mean["unit_length"] == pytest.approx(s_sup["unit_length"], rel=1e-12)
    sigma_xy = [t.gamma_yy * t.force_unit / side for t in mean]  # Γyy in F0 over L
    assert s_sup["force_unit"] == pytest.approx(np.mean(sigma_xy) * s_sup["unit_length"], rel=1e-9)
    assert s_mean["force_unit"] == pytest.approx(np.mean([t.force_unit for t in mean]), rel=1e-12)
    # unit-free summaries agree; heights-based ones scale (Γyy: 7.5 against the ⟨|f|⟩ tilings')
    assert s_sup["mu"] == pytest.approx(s_mean["mu"], rel=1e-10)
    assert s_sup["n_vertices"] == s_mean["n_vertices"]


def test_the_pipeline_unit_key_is_validated():
    from forcespace.config import TILING_FORCE_UNITS, ConfigError, load_config

    assert TILING_FORCE_UNITS == ("mean", "supplement")
    with pytest.raises(ConfigError, match=r"tiling\.force_unit = 'F0' must be 'mean'.*or 'supplement'"):
        load_config(None, preset="smoke", overrides={"tiling": {"force_unit": "F0"}})
    with pytest.raises(ConfigError, match=r"tiling\.force_unit = 2\.0 must be"):
        load_config(None, preset="smoke", overrides={"tiling": {"force_unit": 2.0}})
    # the presets that compare with the supplement at its size use its unit; the others ⟨|f|⟩
    units = {p: load_config(None, preset=p).tiling.force_unit for p in ("smoke", "quick", "reference", "paper")}
    assert units == {"smoke": "mean", "quick": "mean", "reference": "mean", "paper": "supplement"}
    assert load_config(None, preset="reference-n2000").tiling.force_unit == "supplement"
