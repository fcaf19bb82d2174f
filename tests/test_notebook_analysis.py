"""notebooks/analysis.ipynb runs top to bottom (nbclient) on a small real results file."""

from pathlib import Path

import pytest

nbformat = pytest.importorskip("nbformat")
nbclient = pytest.importorskip("nbclient")

from lfdem_sample import DATA  # noqa: E402

from forcespace import pipeline as pl  # noqa: E402
from forcespace.config import load_config  # noqa: E402

NOTEBOOK = Path(__file__).resolve().parent.parent / "notebooks" / "analysis.ipynb"


def test_analysis_notebook_executes_on_a_small_results_file(tmp_path, monkeypatch):
    from forcespace.lfdem import import_lfdem

    src = tmp_path / "lfdem.h5"
    import_lfdem(DATA, src, progress=False)
    cfg = load_config(
        overrides={
            "input": {"file": str(src)},
            "study": {"phi": [], "sigma": []},
            "g2": {"bins": 24, "radial_bins": 30},
            "simulation": {"transient": 0.5},
            "montecarlo": {"n_vertices": 32, "sweeps": 40},
            "execution": {"plots": False},
        }
    )
    pl.run_pipeline(cfg, tmp_path / "out", progress=False, workers=1)
    monkeypatch.setenv("FORCESPACE_RESULTS", str(tmp_path / "out" / "results.h5"))
    monkeypatch.setenv("FORCESPACE_FIGDIR", str(tmp_path / "figs"))
    nb = nbformat.read(NOTEBOOK, as_version=4)
    client = nbclient.NotebookClient(
        nb, timeout=300, kernel_name="python3", resources={"metadata": {"path": str(tmp_path)}}
    )
    client.execute()
    out = "".join(o.get("text", "") for c in nb.cells if c.cell_type == "code" for o in c.get("outputs", []))
    assert "tiling=done" in out and "theory=done" in out
    assert (tmp_path / "figs" / "fig02.png").stat().st_size > 5000
    assert (tmp_path / "figs" / "g2.png").exists()
    assert any((tmp_path / "figs" / "all").glob("fig09_H.png"))
