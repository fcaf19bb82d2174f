"""The Monte Carlo box from the data (issue 31, item 3): ``[montecarlo] box`` = "config"
(σ = sigma_box in the heights' unit, the default), "data" (each point's own σ_F) or
"supplement" (σ = 15·√(N/2000) in the supplement's unit, i.e. the tilings' Γyy)."""

import numpy as np
import pytest
from tiling_networks import delaunay_network

from forcespace import io, store
from forcespace.config import ConfigError, load_config
from forcespace.pipeline.stages import box_sigma
from forcespace.tiling import supplement_gamma_yy, tile

GAMMAS = (np.array([[-2.0, -3.0], [4.0, 2.0]]), np.array([[-2.6, -2.5], [4.5, 2.2]]))


def _point(tmp_path):
    tilings = []
    for k, g in enumerate(GAMMAS):
        for s in range(k, k + 20):
            res = delaunay_network(50, seed=s, strain=0.0, gamma=g)
            if res is not None:
                break
        tilings.append(tile(res[0]))  # heights in ⟨|f|⟩, as the pipeline's
    path = tmp_path / "r.h5"
    with io.open_results(path, "a") as f:
        grp = io.stage_group(io.point_group(f, 0.76, 10.0, create=True), "tiling", create=True)
        for t in tilings:
            store.write_tiling(grp, t)
        store.write_tiling_summary(grp, {"sigma": float(np.mean([t.sigma for t in tilings])), "mu": 0.4})
    return path, tilings


@pytest.mark.parametrize("box", ["config", "data", "supplement"])
def test_box_sigma_reads_the_chosen_box(tmp_path, box):
    path, tilings = _point(tmp_path)
    cfg = load_config(None, preset="smoke", overrides={"montecarlo": {"box": box, "sigma_box": 9.0}})
    with io.open_results(path, "r") as f:
        sigma, how = box_sigma(cfg, io.point_group(f, 0.76, 10.0))
    assert how.startswith(box)
    if box == "config":
        assert sigma == 9.0
    elif box == "data":  # σ_F = (Γyy − Γxx)/2 of each tiling, in ⟨|f|⟩, averaged
        want = np.mean([0.5 * (t.gamma[1, 1] - t.gamma[0, 0]) for t in tilings])
        assert sigma == pytest.approx(want, rel=1e-12)
        assert sigma != pytest.approx(9.0, rel=0.05)
    else:  # 15·√(N/2000) in the supplement's unit, converted back into each tiling's ⟨|f|⟩
        sup = [t.with_force_unit("supplement") for t in tilings]
        assert all(u.gamma_yy == pytest.approx(supplement_gamma_yy(50), rel=1e-9) for u in sup)
        want = np.mean([supplement_gamma_yy(50) * u.force_unit / t.force_unit for t, u in zip(tilings, sup)])
        assert sigma == pytest.approx(want, rel=1e-9)
        assert sigma == pytest.approx(np.mean([t.gamma[1, 1] for t in tilings]), rel=1e-9)


def test_unknown_box_is_refused_naming_the_key():
    with pytest.raises(ConfigError, match=r"montecarlo\.box = 'own' must be 'config'"):
        load_config(None, preset="smoke", overrides={"montecarlo": {"box": "own"}})
    assert load_config(None, preset="smoke").montecarlo.box == "config"
