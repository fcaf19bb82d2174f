"""LF_DEM reader on damaged copies of the sample: clear errors or warnings naming file and line."""

from __future__ import annotations

import re
import shutil
from pathlib import Path

import numpy as np
import pytest

from forcespace.lfdem import LFDEMFormatError, LFDEMWarning, iter_lfdem_snapshots, lfdem_files, read_lfdem

DATA = Path(__file__).parent / "data" / "lfdem"
NAME = "D2N500VF0.78Bidi1.4_0.5Square_1__params_stress10r_shear"


@pytest.fixture
def copy(tmp_path):
    for kind in ("par", "int", "data", "st"):
        shutil.copy(DATA / f"{kind}_{NAME}.dat", tmp_path / f"{kind}_{NAME}.dat")
    return tmp_path


def _path(d: Path, kind: str) -> Path:
    return d / f"{kind}_{NAME}.dat"


def _edit(d: Path, kind: str, fn) -> None:
    p = _path(d, kind)
    p.write_text(fn(p.read_text()))


def _lines(d: Path, kind: str) -> list[str]:
    return _path(d, kind).read_text().splitlines(keepends=True)


def _assert_messages(record, *patterns):
    messages = [str(w.message) for w in record]
    assert len(messages) == len(patterns), messages
    for pattern, message in zip(patterns, messages):
        assert re.search(pattern, message), (pattern, message)


def test_par_cut_off_mid_line_drops_the_last_snapshot(copy):
    text = _path(copy, "par").read_text()
    _path(copy, "par").write_text(text[: len(text) - 5000])  # mid-line inside the second snapshot
    with pytest.warns(LFDEMWarning) as record:
        run = read_lfdem(copy / NAME)
    _assert_messages(
        record, r"par_.*:521: last snapshot cut off \(446 of 500 particles", r"int_.*1 snapshot\(s\) beyond"
    )
    assert [s.strain for s in run.snapshots] == [0.9]


def test_par_cut_off_at_a_line_end_drops_the_last_snapshot(copy):
    lines = _lines(copy, "par")
    _path(copy, "par").write_text("".join(lines[:-7]))
    with pytest.warns(LFDEMWarning) as record:
        run = read_lfdem(copy / NAME)
    _assert_messages(
        record, r"par_.*:521: last snapshot cut off \(493 of 500 particles", r"int_.*1 snapshot\(s\) beyond"
    )
    assert len(run.snapshots) == 1


def test_par_cut_off_inside_a_snapshot_header(copy):
    lines = _lines(copy, "par")
    _path(copy, "par").write_text("".join(lines[:522]))  # "# cumulated strain" and "# shear disp" only
    with pytest.warns(LFDEMWarning) as record:
        run = read_lfdem(copy / NAME)
    _assert_messages(record, r"par_.*:521: last snapshot cut off \(a partial header\)", r"int_.*beyond")
    assert len(run.snapshots) == 1


def test_int_cut_off_mid_line_drops_the_last_snapshot(copy):
    text = _path(copy, "int").read_text()
    _path(copy, "int").write_text(text[:-30])
    with pytest.warns(LFDEMWarning, match=r"int_.*last snapshot cut off"):
        run = read_lfdem(copy / NAME)
    assert len(run.snapshots) == 1


def test_int_missing_whole_lines_is_caught_by_the_interaction_count(copy):
    lines = _lines(copy, "int")
    _path(copy, "int").write_text("".join(lines[:-10]))
    with pytest.warns(LFDEMWarning, match=r"1208 pairs, .*data_.* reports 1218 interactions"):
        run = read_lfdem(copy / NAME)
    assert len(run.snapshots) == 1


def test_int_missing_lines_mid_file_is_an_error(copy):
    lines = _lines(copy, "int")
    first = next(k for k, line in enumerate(lines) if not line.startswith("#") and line.strip())
    del lines[first + 3]
    _path(copy, "int").write_text("".join(lines))
    with pytest.raises(LFDEMFormatError, match=r"int_.*:\d+: snapshot at strain 0.9 lists 1211 pairs"):
        read_lfdem(copy / NAME)


def test_three_d_runs_are_refused(copy):
    _edit(copy, "par", lambda t: t.replace("# Ly 0\n", "# Ly 51.6458\n", 1))
    with pytest.raises(LFDEMFormatError, match=r"par_.*3D LF_DEM run.*only 2D"):
        read_lfdem(copy / NAME)


def test_nonzero_y_coordinates_are_refused(copy):
    lines = _lines(copy, "par")
    k = next(k for k, line in enumerate(lines) if line.startswith("5 1 "))
    tokens = lines[k].split()
    tokens[3] = "0.5"
    lines[k] = " ".join(tokens) + "\n"
    _path(copy, "par").write_text("".join(lines))
    with pytest.raises(LFDEMFormatError, match="3D run"):
        read_lfdem(copy / NAME)


def test_missing_companions(copy):
    _path(copy, "st").unlink()
    with pytest.warns(LFDEMWarning, match=r"st_.*missing"):
        run = read_lfdem(copy / NAME)
    assert "shear_stress" not in run.timeseries and "viscosity" in run.timeseries
    _path(copy, "int").unlink()
    with pytest.raises(LFDEMFormatError, match=r"missing required file.*int_"):
        lfdem_files(copy / NAME)
    (copy / "empty").mkdir()
    with pytest.raises(LFDEMFormatError, match="exactly one LF_DEM run"):
        lfdem_files(copy / "empty")


def test_wrong_column_layout_is_refused(copy):
    _edit(copy, "int", lambda t: t.replace("#17: Viscosity contribution of contact xF\n", "", 1))
    with pytest.raises(LFDEMFormatError, match=r"int_.*describes 16 columns, expected 17"):
        read_lfdem(copy / NAME)


def test_swapped_column_meaning_is_refused(copy):
    _edit(copy, "par", lambda t: t.replace("#2: radius", "#2: mass", 1))
    with pytest.raises(LFDEMFormatError, match=r"column #2 should be the radius"):
        read_lfdem(copy / NAME)


def test_extra_number_mid_file_names_the_line(copy):
    lines = _lines(copy, "par")
    k = next(k for k, line in enumerate(lines) if line.startswith("7 1 "))
    lines[k] = lines[k].rstrip("\n") + " 42\n"
    _path(copy, "par").write_text("".join(lines))
    with pytest.raises(LFDEMFormatError, match=rf"par_{NAME}\.dat:{k + 1}: expected 15 numbers"):
        read_lfdem(copy / NAME)


def test_garbage_number_mid_file_names_the_line(copy):
    lines = _lines(copy, "st")
    k = 40
    lines[k] = lines[k].replace(" 10 ", " ten ", 1)
    _path(copy, "st").write_text("".join(lines))
    with pytest.raises(LFDEMFormatError, match=rf"st_{NAME}\.dat:{k + 1}: expected 33 numbers"):
        read_lfdem(copy / NAME)


def test_timeseries_cut_off_keeps_the_complete_rows(copy):
    text = _path(copy, "st").read_text()
    _path(copy, "st").write_text(text[:-40])
    with pytest.warns(LFDEMWarning) as record:
        run = read_lfdem(copy / NAME)
    messages = " | ".join(str(w.message) for w in record)
    assert "last row cut off" in messages and "keeping the first 115" in messages
    assert len(run.timeseries["shear_stress"]) == len(run.timeseries["viscosity"]) == 115


def test_par_and_int_out_of_step_is_an_error(copy):
    _edit(copy, "int", lambda t: t.replace("# cumulated strain : 0.9\n", "# cumulated strain : 0.8\n", 1))
    with pytest.raises(LFDEMFormatError, match=r"int_.*strain 0.8 does not match .*par_"):
        list(iter_lfdem_snapshots(copy / NAME))


def test_data_before_snapshot_header_is_an_error(copy):
    lines = _lines(copy, "par")
    k = next(k for k, line in enumerate(lines) if line.startswith("# shear rate"))
    del lines[k]
    _path(copy, "par").write_text("".join(lines))
    with pytest.raises(
        LFDEMFormatError,
        match=rf"par_{NAME}\.dat:\d+: data line before a complete snapshot header \(missing shear_rate\)",
    ):
        read_lfdem(copy / NAME)


def test_header_without_box_is_refused(copy):
    _edit(copy, "par", lambda t: t.replace("# Lx 51.6458\n", "", 1))
    with pytest.raises(LFDEMFormatError, match=r"header lacks '# Lx'"):
        read_lfdem(copy / NAME)


def test_streaming_reader_yields_one_snapshot_at_a_time(copy):
    it = iter_lfdem_snapshots(copy / NAME)
    first = next(it)
    assert first.strain == 0.9 and first.meta["par_line"] == 17  # its "# cumulated strain" line
    second = next(it)
    assert second.meta["par_line"] == 521
    assert second.n_pairs == 1218 and np.isfinite(second.forces["lubrication"]).all()
    with pytest.raises(StopIteration):
        next(it)


def test_reader_streams_snapshots_before_reading_the_rest(copy):
    """Snapshots are yielded before the rest of the file is read (one snapshot of look-ahead):
    with a malformed fourth snapshot the first two arrive, then the error; a reader that loads
    everything first would fail at once."""
    for kind in ("par", "int"):
        text = _path(copy, kind).read_text()
        body = text[text.index("# cumulated strain") :]
        more = body.replace("strain : 0.9", "strain : 1.1", 1).replace("strain : 1\n", "strain : 1.2\n", 1)
        lines = more.splitlines(keepends=True)
        k = lines.index("# cumulated strain : 1.2\n")
        lines[k + 6] = "1 2 3\n"  # a short line in the fourth snapshot
        _path(copy, kind).write_text(text + "".join(lines))
    it = iter_lfdem_snapshots(copy / NAME)
    assert [next(it).strain, next(it).strain] == [0.9, 1.0]
    with pytest.raises(LFDEMFormatError, match=r"par_.*:\d+: expected 15 numbers"):
        list(it)
