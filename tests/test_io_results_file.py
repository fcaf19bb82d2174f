"""The HDF5 results file: round trips of every record, refusal of bad files, atomic writes."""

from __future__ import annotations

import os

import h5py
import numpy as np
import pytest

import forcespace
from forcespace import io, store
from forcespace.snapshot import FORCE_KINDS, Snapshot


@pytest.fixture
def rng():
    return np.random.default_rng(20180912)


def _snapshot(rng, n=12, m=20, with_velocities=True) -> Snapshot:
    lx, ly, delta = 10.0, 8.0, 2.5
    pos = rng.uniform(0, 8, size=(n, 2))
    rad = rng.choice([1.0, 1.4], size=n)
    i = rng.integers(0, n, size=m)
    j = (i + 1 + rng.integers(0, n - 1, size=m)) % n
    forces = {k: rng.normal(size=(m, 2)) for k in FORCE_KINDS}
    return Snapshot.from_arrays(
        pos,
        rad,
        (lx, ly, delta),
        np.stack([i, j], axis=1),
        forces,
        rng.integers(0, 4, size=m),
        velocities=rng.normal(size=(n, 2)) if with_velocities else None,
        angular_velocities=rng.normal(size=n) if with_velocities else None,
        strain=0.9,
        shear_rate=0.0193,
        stress=10.0,
        meta={"source": "test", "nested": {"a": [1, 2]}},
    )


def _assert_snapshots_equal(a: Snapshot, b: Snapshot):
    np.testing.assert_array_equal(a.positions, b.positions)
    np.testing.assert_array_equal(a.radii, b.radii)
    np.testing.assert_array_equal(a.cell_matrix, b.cell_matrix)
    np.testing.assert_array_equal(a.pairs, b.pairs)
    assert set(a.forces) == set(b.forces)
    for k in a.forces:
        np.testing.assert_array_equal(a.forces[k], b.forces[k])
    np.testing.assert_array_equal(a.contact_state, b.contact_state)
    for attr in ("velocities", "angular_velocities"):
        x, y = getattr(a, attr), getattr(b, attr)
        assert (x is None) == (y is None)
        if x is not None:
            np.testing.assert_array_equal(x, y)
    np.testing.assert_array_equal([a.strain, a.shear_rate, a.stress], [b.strain, b.shear_rate, b.stress])
    assert a.meta == b.meta


def test_new_file_carries_schema_and_provenance(tmp_path):
    path = tmp_path / "study.h5"
    with io.open_results(path, "w"):
        pass
    with io.open_results(path) as f:
        attrs = io.read_attrs(f)
    assert attrs["schema_version"] == io.SCHEMA_VERSION
    assert attrs["file_kind"] == io.FILE_KIND
    assert attrs["package_version"] == forcespace.__version__
    assert attrs["numpy_version"] == np.__version__
    assert attrs["h5py_version"] == h5py.version.version
    for key in ("created_utc", "hostname", "python_version", "hdf5_version"):
        assert attrs[key]
    assert attrs["created_utc"].endswith("+00:00")


def test_provenance_appends_one_record_per_run(tmp_path):
    path = tmp_path / "study.h5"
    with io.open_results(path, "w") as f:
        io.write_provenance(f, {"phi": np.float64(0.78), "n": np.int64(500), "grid": [0.7, 0.8]}, {"sim": 7})
    with io.open_results(path, "a") as f:
        io.write_provenance(f, {"mu": 0.3}, {"mc": 11}, stage="montecarlo")
    with io.open_results(path) as f:
        runs = io.read_provenance(f)
    assert [r["params"] for r in runs] == [{"phi": 0.78, "n": 500, "grid": [0.7, 0.8]}, {"mu": 0.3}]
    assert [r["seeds"] for r in runs] == [{"sim": 7}, {"mc": 11}]
    assert runs[1]["stage"] == "montecarlo"
    assert all(r["package_version"] == forcespace.__version__ for r in runs)


def test_arrays_round_trip_with_units_and_attrs(tmp_path, rng):
    path = tmp_path / "a.h5"
    big = rng.normal(size=(100, 50))  # compressed
    small = np.arange(6, dtype=np.int32).reshape(2, 3)
    with io.open_results(path, "w") as f:
        g = io.point_group(f, 0.78, 10.0, create=True)
        io.write_array(g, "big", big, "F0", note="gaussian", shape_info={"rows": 100})
        io.write_array(g, "small", small, "1")
        io.write_array(g, "small", small * 2, "1")  # replaces
        io.write_array(g, "flag", np.array([True, False]), "1")
    with io.open_results(path) as f:
        g = io.point_group(f, 0.78, 10.0)
        arr, units = io.read_array(g, "big")
        np.testing.assert_array_equal(arr, big)
        assert units == "F0"
        assert io.read_attrs(g["big"])["shape_info"] == {"rows": 100}
        arr, units = io.read_array(g, "small")
        np.testing.assert_array_equal(arr, small * 2)
        assert arr.dtype == np.int32 and units == "1"
        np.testing.assert_array_equal(io.read_array(g, "flag")[0], [True, False])


@pytest.mark.parametrize("units", [None, "", "   ", 3])
def test_arrays_refuse_missing_units(tmp_path, units):
    with io.open_results(tmp_path / "a.h5", "w") as f:
        with pytest.raises(ValueError, match="units"):
            io.write_array(f, "x", np.zeros(3), units)


def test_array_without_units_attribute_is_refused_on_read(tmp_path):
    path = tmp_path / "a.h5"
    with io.open_results(path, "w") as f:
        f.create_dataset("raw", data=np.zeros(3))
    with io.open_results(path) as f:
        with pytest.raises(io.ResultsFileError, match="no units"):
            io.read_array(f, "raw")


def test_tables_round_trip_in_column_order(tmp_path, rng):
    path = tmp_path / "t.h5"
    cols = {"time": np.linspace(0, 1, 11), "strain": np.linspace(0, 0.1, 11), "n_contacts": np.arange(11)}
    units = {"time": io.UNITS["time"], "strain": "1", "n_contacts": "1"}
    with io.open_results(path, "w") as f:
        sim = io.stage_group(io.point_group(f, 0.8, 5.0, create=True), "simulation", create=True)
        io.write_table(sim, "timeseries", cols, units)
    with io.open_results(path) as f:
        sim = io.stage_group(io.point_group(f, 0.8, 5.0), "simulation")
        back = io.read_table(sim, "timeseries")
        assert list(back) == list(cols)
        for k in cols:
            np.testing.assert_array_equal(back[k], cols[k])
        assert io.read_table_units(sim, "timeseries") == units


def test_tables_refuse_unequal_lengths_missing_units_and_2d(tmp_path):
    with io.open_results(tmp_path / "t.h5", "w") as f:
        with pytest.raises(ValueError, match="equal lengths"):
            io.write_table(f, "t", {"a": np.zeros(3), "b": np.zeros(4)}, {"a": "1", "b": "1"})
        with pytest.raises(ValueError, match="no units"):
            io.write_table(f, "t", {"a": np.zeros(3), "b": np.zeros(3)}, {"a": "1"})
        with pytest.raises(ValueError, match="1D"):
            io.write_table(f, "t", {"a": np.zeros((3, 2))}, {"a": "1"})
        assert "t" not in f


def test_snapshot_round_trip_all_force_kinds(tmp_path, rng):
    path = tmp_path / "s.h5"
    snaps = [_snapshot(rng), _snapshot(rng, with_velocities=False)]
    with io.open_results(path, "w") as f:
        sim = io.stage_group(io.point_group(f, 0.78, 10.0, create=True), "simulation", create=True)
        shots = sim.require_group("snapshots")
        for s in snaps:
            store.write_snapshot(shots, s, io.next_record_name(shots))
    with io.open_results(path) as f:
        shots = f["points"][io.point_name(0.78, 10.0)]["simulation/snapshots"]
        assert store.list_snapshots(shots) == ["0000", "0001"]
        for name, s in zip(store.list_snapshots(shots), snaps):
            back = store.read_snapshot(shots[name])
            _assert_snapshots_equal(s, back)
        assert shots["0000/forces/repulsion"].attrs["units"] == "F0"
        assert shots["0000/positions"].attrs["units"] == "a"


def test_snapshot_with_no_pairs_round_trips(tmp_path):
    s = Snapshot.from_arrays(
        [[0.0, 0.0], [5.0, 5.0]], [1.0, 1.0], (10.0, 10.0), np.zeros((0, 2)), {"repulsion": np.zeros((0, 2))}
    )
    with io.open_results(tmp_path / "s.h5", "w") as f:
        store.write_snapshot(f, s, "only")
        _assert_snapshots_equal(s, store.read_snapshot(f["only"]))


def test_attrs_round_trip_nested_values(tmp_path):
    values = {
        "i": 3,
        "x": 0.25,
        "b": True,
        "s": "text",
        "tricky": "json:not-json",
        "none": None,
        "list": [1, 2.5, "a"],
        "nested": {"mu": [0.3, 0.5], "ok": False},
        "arr": np.arange(4.0),
        "np_scalar": np.float32(1.5),
    }
    with io.open_results(tmp_path / "a.h5", "w") as f:
        g = f.create_group("g")
        io.write_attrs(g, values)
        back = io.read_attrs(g)
    np.testing.assert_array_equal(back.pop("arr"), values["arr"])
    expected = {k: v for k, v in values.items() if k != "arr"}
    assert back == expected
    assert isinstance(back["i"], int) and isinstance(back["b"], bool)


def test_points_are_listed_and_collisions_refused(tmp_path):
    with io.open_results(tmp_path / "p.h5", "w") as f:
        for phi, s in [(0.8, 20.0), (0.78, 10.0), (0.78, 0.5)]:
            io.point_group(f, phi, s, create=True)
        assert io.list_points(f) == [(0.78, 0.5), (0.78, 10.0), (0.8, 20.0)]
        assert io.point_group(f, 0.78, 10.0).attrs["stress_units"] == "sigma0"
        with pytest.raises(KeyError, match="phi=0.7000_sigma=1"):
            io.point_group(f, 0.7, 1.0)
        with pytest.raises(io.ResultsFileError, match="differ"):
            io.point_group(f, 0.78000001, 10.0, create=True)
        with pytest.raises(ValueError, match="phi"):
            io.point_group(f, 1.5, 10.0, create=True)
        with pytest.raises(ValueError, match="stress"):
            io.point_group(f, 0.78, float("nan"), create=True)


def test_another_schema_version_is_refused(tmp_path):
    path = tmp_path / "old.h5"
    with io.open_results(path, "w") as f:
        f.attrs["schema_version"] = io.SCHEMA_VERSION + 1
    for mode in ("r", "a"):
        with pytest.raises(io.ResultsFileError, match=r"old\.h5.*schema version"):
            with io.open_results(path, mode):
                pass


def test_plain_hdf5_without_schema_is_refused(tmp_path):
    path = tmp_path / "plain.h5"
    with h5py.File(path, "w") as f:
        f["x"] = 1
    with pytest.raises(io.ResultsFileError, match="not a forcespace results file"):
        with io.open_results(path):
            pass


def test_truncated_file_is_refused(tmp_path, rng):
    path = tmp_path / "cut.h5"
    with io.open_results(path, "w") as f:
        io.write_array(f, "big", rng.normal(size=20000), "1")
        store.write_snapshot(f, _snapshot(rng), "snap")
    data = path.read_bytes()
    for keep in (len(data) // 2, len(data) - 100, 600):
        path.write_bytes(data[:keep])
        with pytest.raises(io.ResultsFileError, match=r"cut\.h5"):
            with io.open_results(path):
                pass


def test_damaged_bytes_are_refused(tmp_path, rng):
    path = tmp_path / "damaged.h5"
    with io.open_results(path, "w") as f:
        io.write_array(f, "big", rng.normal(size=20000), "1")
    with h5py.File(path, "r") as f:
        offset = f["big"].id.get_chunk_info(0).byte_offset
    data = bytearray(path.read_bytes())
    data[offset + 100 : offset + 140] = bytes(40)  # damage the data chunk
    path.write_bytes(bytes(data))
    with io.open_results(path) as f:  # metadata intact: opens, but the checksum catches the chunk
        with pytest.raises(io.ResultsFileError, match=r"damaged\.h5.*big is damaged"):
            io.read_array(f, "big")
    data[:8] = b"NOTHDF5!"  # the superblock signature
    path.write_bytes(bytes(data))
    with pytest.raises(io.ResultsFileError, match="not a readable HDF5"):
        with io.open_results(path):
            pass


def test_an_intact_file_is_walked_once_and_a_change_walks_it_again(tmp_path, rng, monkeypatch):
    """The metadata walk is skipped for a file this process wrote or checked and whose bytes did
    not change (the pipeline opens its input and study files once per point); a change in place,
    even of the same size within the file system's timestamp tick, is caught."""
    walks = []
    real = io._walk_metadata
    monkeypatch.setattr(io, "_walk_metadata", lambda f, p: (walks.append(p), real(f, p)))
    path = tmp_path / "c.h5"
    with io.open_results(path, "w") as f:
        io.write_array(f, "big", rng.normal(size=20000), "1")
    for _ in range(2):
        with io.open_results(path) as f:
            assert f["big"].shape == (20000,)
    assert walks == []  # written whole by this process
    data = bytearray(path.read_bytes())
    data[:8] = b"NOTHDF5!"  # same size, at once
    path.write_bytes(bytes(data))
    with pytest.raises(io.ResultsFileError, match="not a readable HDF5"):
        with io.open_results(path):
            pass
    other = tmp_path / "plain.h5"
    with h5py.File(other, "w") as f:  # not written through open_results: walked, then trusted
        f.attrs["schema_version"] = io.SCHEMA_VERSION
        f["x"] = 1
    for _ in range(2):
        with io.open_results(other):
            pass
    assert walks == [other]


def test_non_hdf5_and_missing_files_are_refused(tmp_path):
    path = tmp_path / "notes.h5"
    path.write_text("this is not HDF5\n" * 50)
    with pytest.raises(io.ResultsFileError, match=r"notes\.h5.*not a readable HDF5"):
        with io.open_results(path):
            pass
    with pytest.raises(io.ResultsFileError, match="no such file"):
        with io.open_results(tmp_path / "absent.h5"):
            pass
    with pytest.raises(ValueError, match="mode"):
        with io.open_results(tmp_path / "x.h5", "x"):
            pass


def _dir_listing(d):
    return sorted(os.listdir(d))


@pytest.mark.parametrize("exc", [RuntimeError("boom"), KeyboardInterrupt()])
def test_failed_update_leaves_original_byte_identical(tmp_path, rng, exc):
    path = tmp_path / "study.h5"
    with io.open_results(path, "w") as f:
        io.write_array(f, "x", rng.normal(size=100), "1")
    before = path.read_bytes()
    listing = _dir_listing(tmp_path)
    with pytest.raises(type(exc)):
        with io.open_results(path, "a") as f:
            io.write_array(f, "y", np.zeros(10), "1")
            del f["x"]
            raise exc
    assert path.read_bytes() == before
    assert _dir_listing(tmp_path) == listing


def test_failed_new_file_leaves_nothing_behind(tmp_path):
    with pytest.raises(RuntimeError):
        with io.open_results(tmp_path / "new.h5", "w") as f:
            io.write_array(f, "x", np.zeros(3), "1")
            raise RuntimeError("boom")
    assert _dir_listing(tmp_path) == []


def test_update_keeps_old_content_and_adds_new(tmp_path):
    path = tmp_path / "study.h5"
    with io.open_results(path, "w") as f:
        io.write_array(f, "x", np.arange(3), "1")
    with io.open_results(path, "a") as f:
        io.write_array(f, "y", np.arange(4), "a")
    with io.open_results(path) as f:
        assert io.read_array(f, "x")[0].tolist() == [0, 1, 2]
        assert io.read_array(f, "y")[1] == "a"
    assert _dir_listing(tmp_path) == ["study.h5"]
    # "a" on a missing file creates it with provenance
    with io.open_results(tmp_path / "fresh.h5", "a") as f:
        assert f.attrs["schema_version"] == io.SCHEMA_VERSION


def test_read_mode_is_read_only(tmp_path):
    path = tmp_path / "r.h5"
    with io.open_results(path, "w"):
        pass
    with io.open_results(path) as f:
        with pytest.raises((OSError, ValueError, KeyError)):
            f.create_group("nope")
