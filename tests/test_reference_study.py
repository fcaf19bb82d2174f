"""The reference study's packing (forcespace.store.reference) and reader (forcespace.reference):
a small point simulated into a results file, packed for shipping and assembled, reads back with
the summary of the full-resolution series, the steady-state snapshots in float32 precision and
the study's description; the shipped file, when installed, opens and holds its grid's points."""

import numpy as np
import pytest

import forcespace as fs
from forcespace.rheology.steady import steady_state
from forcespace.store import reference as ref
from forcespace.trajectory import steady_state_summary


@pytest.fixture(scope="module")
def point_file(tmp_path_factory):
    path = tmp_path_factory.mktemp("ref") / "raw.h5"
    fs.simulate(
        phi=0.76,
        stress=10.0,
        n=40,
        strain=0.4,
        seed=3,
        snapshot_strains=[0.2, 0.25, 0.3, 0.35, 0.4],
        results=path,
        progress=False,
    )
    return path


def test_pack_and_assemble_keep_the_full_resolution_summary_and_thin_the_rest(point_file, tmp_path):
    packed = tmp_path / "p.h5"
    s = ref.pack_point(point_file, packed, 0.76, 10.0, transient=0.2, stride=5, cost_s=12.5)
    from forcespace import io, store

    with io.open_results(point_file) as f:
        ts = store.read_timeseries(io.point_group(f, 0.76, 10.0))
    full = steady_state_summary(ts, 0.2)
    m, e = full["viscosity"], full["viscosity_err"]
    assert s["viscosity"] == pytest.approx(m) and s["viscosity_err"] == pytest.approx(e)
    assert s["n_snapshots"] == 5 and s["cost_s"] == 12.5 and s["outcome"] == "finished"
    out = tmp_path / "study.h5"
    assert ref.assemble([packed], out, {"name": "test", "regenerate": "none"}, max_snapshots=3) == 1
    study = fs.reference_study(out)
    assert study.points == [(0.76, 10.0)]
    assert study.info["name"] == "test"
    back = study.summary(0.76, 10.0)
    assert back["viscosity"] == pytest.approx(m) and back["n_snapshots"] == 3
    thin = study.timeseries(0.76, 10.0)
    sel = sorted({*range(0, ts["strain"].size, 5), int(np.argmax(ts["strain"] >= 0.2)), ts["strain"].size - 1})
    np.testing.assert_array_equal(thin["strain"], ts["strain"][sel])
    assert thin["viscosity"].dtype == np.float32
    # one point, one number: the rheology's estimator on the thinned series (strain and time
    # kept in float64, the window's first and last rows kept) gives the summary's η and μ
    ss = steady_state(thin, 10.0, transient=0.2)
    assert ss.eta == pytest.approx(m, rel=1e-9)
    assert ss.mu == pytest.approx(full["mu"], rel=0.05)
    snaps = study.snapshots(0.76, 10.0)
    assert [round(x.strain, 2) for x in snaps] == [0.2, 0.3, 0.4]
    with io.open_results(point_file) as f:
        orig = store.steady_snapshots(io.point_group(f, 0.76, 10.0), 0.2)[0][1]
    np.testing.assert_allclose(snaps[0].positions, orig.positions, rtol=1e-6)
    np.testing.assert_array_equal(snaps[0].pairs, orig.pairs)
    np.testing.assert_allclose(snaps[0].forces["lubrication"], orig.forces["lubrication"], rtol=1e-6, atol=1e-6)
    assert len(study.table()) == 1
    with pytest.raises(ValueError, match="not a point"):
        study.summary(0.5, 1.0)


def test_the_shipped_study_opens_when_installed():
    try:
        study = fs.reference_study()
    except FileNotFoundError:
        pytest.skip("the reference study file is not in this copy (assembled at the end of its runs)")
    info = study.info
    grid = {(p, s) for p in info["phi"] for s in info["sigma"]}
    assert set(study.points) <= grid and len(study.points) >= 5
    for row in study.table():
        assert row["outcome"] in ("finished", "jammed", "stalled")
        assert np.isfinite(row["viscosity"]) or row["outcome"] != "finished"


# ------------------------------------------------------------------ the N = 2000 study (issue 30)
N2000_POINTS = "data/n2000"  # two of the paper-size points shipped in the repository (issue 21)


def test_a_two_point_n2000_study_opens_by_path_with_its_summaries(tmp_path):
    from pathlib import Path

    here = Path(__file__).resolve().parent.parent / N2000_POINTS
    paths = [here / "phi=0.7800_sigma=10.h5", here / "phi=0.7600_sigma=1.h5"]
    out = tmp_path / "n2000.h5"
    assert ref.assemble(paths, out, {"name": "reference-n2000", "regenerate": "none"}, max_snapshots=4) == 2
    study = fs.reference_study(out)
    assert study.points == [(0.76, 1.0), (0.78, 10.0)]
    s = study.summary(0.78, 10)
    from forcespace import io, store

    with io.open_results(paths[0]) as f:
        packed = store.read_summary(io.point_group(f, 0.78, 10.0))
    assert s["viscosity"] == pytest.approx(packed["viscosity"]) and s["n_snapshots"] <= 4
    snaps = study.snapshots(0.78, 10)
    assert 1 <= len(snaps) <= 4 and all(x.n_particles == 2000 for x in snaps)
    assert all(x.strain >= s["transient"] for x in snaps)


def test_the_study_names_open_the_shipped_files_or_say_how_to_assemble_them():
    assert fs.reference_study("n500").path == fs.reference_study().path
    with pytest.raises(fs.ParameterError, match="study name 'n1000'"):
        fs.reference.reference_study_path("n1000")
    try:
        study = fs.reference_study("n2000")
    except FileNotFoundError as e:  # a source checkout before the file is assembled
        assert "--preset reference-n2000 assemble" in str(e)
    else:
        assert study.points and all(x.n_particles == 2000 for x in study.snapshots(*study.points[0]))
