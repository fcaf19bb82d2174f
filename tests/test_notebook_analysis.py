"""notebooks/analysis.ipynb runs top to bottom (nbclient): part 1 on the reference study shipped
with the package (``forcespace.reference_study()``, by default), part 2 on a small real results
file named by FORCESPACE_RESULTS, or found relative to the notebook itself
(../quick-out/results.h5) wherever Jupyter was started (issue 13: it used to work only from the
repository root), and skipped without one."""

import shutil
from pathlib import Path

import pytest

nbformat = pytest.importorskip("nbformat")
nbclient = pytest.importorskip("nbclient")

from lfdem_sample import DATA  # noqa: E402

from forcespace import pipeline as pl  # noqa: E402
from forcespace import reference_study  # noqa: E402
from forcespace.config import load_config  # noqa: E402

NOTEBOOK = Path(__file__).resolve().parent.parent / "notebooks" / "analysis.ipynb"


@pytest.fixture(scope="module")
def study_file(tmp_path_factory):
    from forcespace import import_lfdem

    tmp = tmp_path_factory.mktemp("notebook")
    src = tmp / "lfdem.h5"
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
    pl.run_pipeline(cfg, tmp / "out", progress=False, workers=1)
    return tmp / "out" / "results.h5"


def _execute(path: Path):
    nb = nbformat.read(NOTEBOOK, as_version=4)
    client = nbclient.NotebookClient(
        nb, timeout=300, kernel_name="python3", resources={"metadata": {"path": str(path)}}
    )
    client.execute()
    return "".join(o.get("text", "") for c in nb.cells if c.cell_type == "code" for o in c.get("outputs", []))


def test_analysis_notebook_executes_on_a_small_results_file(study_file, tmp_path, monkeypatch):
    monkeypatch.setenv("FORCESPACE_RESULTS", str(study_file))
    monkeypatch.setenv("FORCESPACE_FIGDIR", str(tmp_path / "figs"))
    out = _execute(tmp_path)
    assert "tiling=done" in out and "theory=done" in out
    assert f"{len(reference_study().points)} points" in out  # part 1: the shipped study's table
    for name in ("reference_flow_curves", "reference_mu", "reference_timeseries", "reference_snapshot"):
        assert (tmp_path / "figs" / f"{name}.png").stat().st_size > 5000
    assert (tmp_path / "figs" / "fig02.png").stat().st_size > 5000
    assert (tmp_path / "figs" / "g2.png").exists()
    assert any((tmp_path / "figs" / "all").glob("fig09_H.png"))


def test_the_notebook_finds_the_quick_study_relative_to_itself(study_file, tmp_path, monkeypatch):
    """No environment variable, the kernel in the notebook's directory (as Jupyter starts it),
    the study file at ../quick-out/results.h5 as the README's main job writes it."""
    monkeypatch.delenv("FORCESPACE_RESULTS", raising=False)
    monkeypatch.delenv("FORCESPACE_FIGDIR", raising=False)
    repo = tmp_path / "repo"
    (repo / "notebooks").mkdir(parents=True)
    (repo / "quick-out").mkdir()
    shutil.copy(study_file, repo / "quick-out" / "results.h5")
    out = _execute(repo / "notebooks")
    assert "tiling=done" in out
    assert (repo / "quick-out" / "notebook-figures" / "fig02.png").exists()


def test_without_a_results_file_the_notebook_shows_the_reference_study(tmp_path, monkeypatch):
    """Part 1 needs only the installed package: no results file → part 2 is skipped, not an error."""
    monkeypatch.setenv("FORCESPACE_RESULTS", str(tmp_path / "absent.h5"))
    monkeypatch.setenv("FORCESPACE_FIGDIR", str(tmp_path / "figs"))
    out = _execute(tmp_path)
    assert "part 2 is skipped" in out and "tiling=done" not in out
    first = reference_study().table()[0]
    assert f"phi={first['phi']:.3f} sigma={first['sigma']:g}: {first['outcome']}" in out
    assert (tmp_path / "figs" / "reference_flow_curves.png").stat().st_size > 5000
    assert not (tmp_path / "figs" / "fig02.png").exists()
