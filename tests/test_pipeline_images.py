"""The image sum through the pipeline and the controlled route (issue 31, item 4a): with
``[montecarlo] images = true`` a Monte Carlo box narrower than twice the potential's range runs
with the sum over every periodic image within the range instead of being refused — the NPT run
and the Eq. 28 scan of the theory stage (no μ dropped from its grid) and the controlled route's
inversion and NPT chains."""

import numpy as np
import pytest
from tiling_networks import delaunay_network

from forcespace import controlled as C
from forcespace import io, store
from forcespace.cell import Cell
from forcespace.config import load_config
from forcespace.errors import ParameterError
from forcespace.forcebox import gamma_box
from forcespace.pipeline import stages
from forcespace.potential import PairPotential
from forcespace.tiling import tile

RANGE = 5.0
SIGMA_BOX = 3.0  # Γ(μ) at σ = 3: half its smallest width is below RANGE at every μ of the grid
MU_GRID = {"mu_min": 0.3, "mu_max": 0.6, "n_mu": 4}


def _soft_lobes():
    """A tabulated anisotropic soft repulsion (k_BT), range 5 (height units)."""
    x = np.linspace(-6.0, 6.0, 61)
    hx, hy = np.meshgrid(x, x, indexing="ij")
    v = 0.8 * np.exp(-(hx**2) / 4.0 - hy**2 / 1.0)
    return PairPotential.from_table(x, x, v, h_hc=0.05, h_co=4.0, range=RANGE)


def _point(tmp_path, images):
    cfg = load_config(
        None,
        preset="smoke",
        overrides={
            "montecarlo": {
                "box": "config",
                "sigma_box": SIGMA_BOX,
                "n_vertices": 12,
                "sweeps": 20,
                "n_mc": 40,
                "images": images,
                **MU_GRID,
            }
        },
    )
    path = tmp_path / f"images-{images}.h5"
    with io.open_results(path, "a") as f:
        point = io.point_group(f, 0.76, 10.0, create=True)
        store.write_tiling_summary(io.stage_group(point, "tiling", create=True), {"mu": 0.45, "rho_v": 1.0})
        store.write_potential(io.stage_group(point, "potential", create=True), _soft_lobes())
    return cfg, path


def test_the_boxes_are_narrower_than_twice_the_range():
    for mu in np.linspace(MU_GRID["mu_min"], MU_GRID["mu_max"], MU_GRID["n_mu"]):
        assert Cell.from_gamma(gamma_box(mu, SIGMA_BOX)).max_cutoff < RANGE


def test_pipeline_monte_carlo_refused_without_images_runs_with_them(tmp_path):
    ctx = {"phi": 0.76, "sigma": 10.0, "seed": 7, "input_file": None}
    cfg, path = _point(tmp_path, False)
    with io.open_results(path, "a") as f, pytest.raises(ParameterError, match="exceeds half the smallest width"):
        stages.run_montecarlo(cfg, io.point_group(f, 0.76, 10.0), ctx)

    cfg, path = _point(tmp_path, True)
    with io.open_results(path, "a") as f:
        point = io.point_group(f, 0.76, 10.0)
        mc = stages.run_montecarlo(cfg, point, ctx)
        assert mc["images"] is True and np.isfinite(mc["mean_mu"]) and mc["sigma_box"] == SIGMA_BOX
        th = stages.run_theory(cfg, point, ctx)
        _, attrs = store.read_npt(io.stage_group(point, "montecarlo"))
        grid = np.asarray(io.read_array(io.stage_group(point, "theory"), "mu_grid")[0])
    assert attrs["images"] is True
    # Eq. 28 on the whole grid (without images every μ would be dropped: "not computed")
    assert th["images"] is True and th["free_energy_route"] == "done"
    np.testing.assert_allclose(grid, np.linspace(MU_GRID["mu_min"], MU_GRID["mu_max"], MU_GRID["n_mu"]))
    assert th["n_mc"] == 40 and np.all(np.isfinite(th["eq28_gap"]))


def test_pipeline_theory_without_images_drops_the_narrow_boxes(tmp_path):
    ctx = {"phi": 0.76, "sigma": 10.0, "seed": 7, "input_file": None}
    cfg, path = _point(tmp_path, True)  # the NPT record of an image run, then Eq. 28 without
    cfg_off = load_config(None, preset="smoke", overrides={"montecarlo": {**cfg.data["montecarlo"], "images": False}})
    with io.open_results(path, "a") as f:
        point = io.point_group(f, 0.76, 10.0)
        stages.run_montecarlo(cfg, point, ctx)
        th = stages.run_theory(cfg_off, point, ctx)
    assert th["images"] is False and th["free_energy_route"].startswith("not computed: fewer than 3 μ")


def _small_tilings():
    """Three balanced 50-particle networks (heights in ⟨|f|⟩): their force-space box is far
    narrower than twice the controlled potential's range 3."""
    g = np.array([[-2.0, -3.0], [4.0, 2.0]])
    out = []
    for s in range(3, 40):
        res = delaunay_network(50, seed=s, strain=0.0, gamma=g)
        if res is not None:
            out.append(tile(res[0]))
        if len(out) == 3:
            return out
    raise AssertionError("no non-degenerate network")


def test_controlled_route_refused_without_images_runs_with_them():
    ts = _small_tilings()
    sig, mu = np.mean([t.sigma for t in ts]), np.mean([t.mu for t in ts])
    assert Cell.from_gamma(gamma_box(mu, sig)).max_cutoff < C.PolarBasis().range
    with pytest.raises(ParameterError, match="exceeds half the smallest width"):
        C.fit_point(ts, 0.0, n_iter=0, n_sweeps=40, seed=1)
    fit = C.fit_point(ts, 0.0, n_iter=0, n_sweeps=40, seed=1, images=True)
    assert fit["images"] is True and np.isfinite(fit["pressure_obs"]["pressure"])
    # the chains of the prediction run with the images too (without them every start is refused)
    pred = C.predict_point(fit, fit["pressure_obs"]["pressure"], n_equil=20, n_sweeps=40, seed=2)
    assert all(np.isfinite(s["mu"]) for s in pred["starts"])
    no_images = C.predict_point(dict(fit, images=False), fit["pressure_obs"]["pressure"], n_equil=20, n_sweeps=40)
    assert all(not np.isfinite(s["mu"]) for s in no_images["starts"])


def test_the_images_key_is_validated_and_on_where_the_literal_box_is_used():
    from forcespace.config import ConfigError

    with pytest.raises(ConfigError, match=r"montecarlo\.images = 'yes' must be true or false"):
        load_config(None, preset="smoke", overrides={"montecarlo": {"images": "yes"}})
    on = {p: load_config(None, preset=p).montecarlo.images for p in ("smoke", "quick", "reference", "paper")}
    assert on == {"smoke": False, "quick": False, "reference": False, "paper": True}
    assert load_config(None, preset="reference-n2000").montecarlo.images
