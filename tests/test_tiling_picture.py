"""The network + tiling picture is drawn and saved atomically as PNG."""

import os

import lfdem_sample
import numpy as np
import pytest

from forcespace.plots.tiling import plot_network_and_tiling, save_network_and_tiling
from forcespace.tiling import tile


def test_picture_of_the_lfdem_sample(tmp_path):
    snap = lfdem_sample.load(0)
    t = tile(snap, kinds=["contact_normal", "contact_tangential", "repulsion"], min_force=0.01)
    out = tmp_path / "tiling.png"
    save_network_and_tiling(out, snap, t, dpi=60, color_by="area")
    data = out.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 10_000
    assert os.listdir(tmp_path) == ["tiling.png"]  # no temporary file left
    fig = plot_network_and_tiling(snap, t)
    ax0, ax1 = fig.axes[:2]
    # the tiles fill one period of the force box: their total area is |det Γ|
    assert len(ax1.collections[0].get_paths()) == t.n_particles
    assert abs(t.tile_areas.sum()) == pytest.approx(abs(np.linalg.det(t.gamma)), rel=1e-9)
    with pytest.raises(ValueError, match="color_by"):
        plot_network_and_tiling(snap, t, color_by="pressure")
