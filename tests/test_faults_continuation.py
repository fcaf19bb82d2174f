"""Issue 32, items 4, 9, 10 and 14 and two help texts: a continuation counts its transient from
its own start and keeps the stored point's k_n and physics (``--from reference`` too);
``continue_from`` names what it accepts; a signal during the command's start-up is one line; a
jammed run is not reported as a steady state; the help of ``--from`` and ``--transient`` says
what the code does."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

import forcespace as fs
from forcespace import cli, io, store
from forcespace.errors import ParameterError
from forcespace.reference import reference_study_path
from forcespace.run import describe, start

POINT = (0.76, 10.0)  # of the shipped study: the rule's k_n went 1e4 -> 3.3e3, frozen from strain 3


def _stored_kn(phi=POINT[0], sigma=POINT[1]) -> float:
    """The k_n the rule froze at the shipped point (not the default start 1e3·σ = 1e4)."""
    kn = float(fs.reference_study().summary(phi, sigma)["kn_steady"])
    assert kn != 1e4
    return kn


def _stored(phi=POINT[0], sigma=POINT[1]):
    with io.open_results(reference_study_path(), "r") as f:
        pt = io.point_group(f, phi, sigma)
        return dict(io.read_attrs(pt["simulation"])["params"]), store.read_summary(pt)


def test_a_cli_continuation_of_the_reference_keeps_its_kn_and_counts_its_transient_from_its_start(tmp_path, capsys):
    """Item 4: ``--from <reference> --strain 0.05`` printed "steady state after strain 4.02" (a
    third of the absolute strain: nothing excluded) and P = 46 against the stored 20.7 (k_n 1e4
    where the stored point used the rule's 1e3); ``--from reference`` was "no such file"."""
    out = tmp_path / "c.h5"
    argv = ["simulate", "--from", "reference", "--from-point", "0.76", "10", "--strain", "0.05", "--quiet"]
    assert cli.main(argv + ["--out", str(out)]) == 0, capsys.readouterr().err
    text = capsys.readouterr().out
    with io.open_results(out, "r") as f:
        (point,) = io.list_points(f)  # phi from the float32 positions: 0.7599999870525859
        pt = io.point_group(f, *point)
        ts, summary = store.read_timeseries(pt), store.read_summary(pt)
        params = dict(io.read_attrs(pt["simulation"])["params"])
    g0 = float(ts["strain"][0])
    assert g0 == pytest.approx(12.0, abs=1e-3)
    assert summary["transient"] == pytest.approx(g0 + 0.05 / 3, abs=1e-9)
    assert f"steady state after strain {g0 + 0.05 / 3:.2f}" in text, text
    assert set(np.asarray(ts["kn"]).tolist()) == {_stored_kn()}  # the stored point's, frozen as it was
    stored_params, stored = _stored()
    for k in ("mu_f", "kt_ratio", "dashpot", "contact_relaxation_time", "rotation_stresslet", "min_overlap", "delta"):
        assert params[k] == stored_params[k], k
    assert (
        params["kn_initial"] == _stored_kn()
        and params["stiffness_freeze_strain"] == stored_params["stiffness_freeze_strain"]
    )
    # the first rows spiked to P = 147 with k_n = 1e4
    assert float(np.max(ts["particle_pressure"])) < 2.0 * stored["particle_pressure"]


def test_a_transient_before_the_snapshot_is_refused_with_the_value_meant(tmp_path, capsys):
    """``--transient`` is on the series' strain (as ``--snapshot``); with ``--from`` one below the
    snapshot's strain would exclude nothing, silently: refused, naming the value meant."""
    out = tmp_path / "c.h5"
    argv = ["simulate", "--from", "reference", "--from-point", "0.76", "10", "--strain", "0.05", "--quiet"]
    assert cli.main(argv + ["--transient", "0.02", "--out", str(out)]) == 1
    err = capsys.readouterr().err
    assert "--transient 0.02 is before the start of the run (the snapshot's strain 12" in err, err
    assert "give --transient 12.02" in err and len(err.strip().splitlines()) == 1 and not out.exists()


def test_continue_from_keeps_the_stored_physics_from_a_snapshot_or_a_path():
    """Item 4 through ``fs.continue_from``: the reference's snapshot and its file's path continue
    alike, at the stored k_n, the transient a third of the strain added."""
    snap = fs.reference_study().snapshots(*POINT)[-1]
    phys = start.continued_physics(snap)
    assert phys["kn_initial"] == _stored_kn() and phys["stiffness_freeze_strain"] == 3.0  # as stored: frozen
    a = fs.continue_from(snap, 0.01, progress=False)
    assert set(np.asarray(a.timeseries["kn"]).tolist()) == {_stored_kn()}
    assert a.summary["transient"] == pytest.approx(snap.strain + 0.01 / 3)
    b = fs.continue_from(reference_study_path(), 0.01, point=POINT, progress=False)
    c = fs.continue_from("reference", 0.01, point=POINT, index=-1, progress=False)
    for r in (b, c):
        for k in a.timeseries:
            assert np.array_equal(a.timeseries[k], r.timeseries[k]), k
    # told otherwise: the caller's k_n wins (and the rest of the stored physics stays)
    phys = start.continued_physics(snap, given={"kn"})
    assert not {"kn_fixed", "kn_initial", "stiffness_freeze_strain"} & set(phys) and phys["mu_f"] == 1.0
    d = describe(**start.continuation(snap, 0.01), **phys, kn=1e4, progress=False)
    assert d.physics.engine["kn_fixed"] == 1e4


def test_an_in_memory_continuation_counts_its_transient_from_its_start_and_keeps_its_kn():
    """Item 4 for a snapshot of a run in memory: the default transient was a third of the
    absolute end (0.083 for a continuation from 0.2 for 0.05) and k_n restarted at 1e3·σ."""
    r = fs.simulate(phi=0.78, stress=10.0, n=40, strain=0.3, seed=3, snapshot_strains=[0.2], progress=False)
    snap = r.snapshots[0]
    kn_then = float(r.timeseries["kn"][np.searchsorted(r.timeseries["strain"], snap.strain, "right") - 1])
    assert snap.meta["physics"]["kn"] == kn_then
    c = fs.continue_from(snap, 0.05, progress=False)
    assert c.summary["transient"] == pytest.approx(snap.strain + 0.05 / 3)
    assert c.params["kn_initial"] == kn_then and c.timeseries["kn"][0] == kn_then
    # the snapshot's k_n was frozen (at the run's transient 0.1): it stays frozen
    assert c.params["stiffness_freeze_strain"] == r.params["stiffness_freeze_strain"] == pytest.approx(0.1)
    assert set(np.asarray(c.timeseries["kn"]).tolist()) == {kn_then}


@pytest.mark.parametrize("bad", [None, [1, 2], 3.5, "no-such-file.h5"])
def test_continue_from_names_what_it_accepts(bad, tmp_path, monkeypatch):
    """Item 9: ``fs.continue_from(None | "path" | list)`` was an AttributeError on 'cell_matrix'."""
    monkeypatch.chdir(tmp_path)
    with pytest.raises(ParameterError) as e:
        fs.continue_from(bad, 0.1, progress=False)
    msg = str(e.value)
    assert "cell_matrix" not in msg
    if isinstance(bad, str):
        assert "no-such-file.h5" in msg
    else:
        assert msg.startswith("snapshot must be a forcespace.Snapshot") and "path of a results file" in msg


def test_continue_from_a_file_names_its_points_and_snapshots(tmp_path):
    path = tmp_path / "two.h5"
    for sigma in (1.0, 2.0):
        fs.simulate(phi=0.7, stress=sigma, n=30, strain=0.02, seed=1, snapshot_strains=[0.02], results=str(path),
                    progress=False)  # fmt: skip
    with pytest.raises(ParameterError, match=r"holds 2 points .*point=\(phi, sigma\)"):
        fs.continue_from(path, 0.01, progress=False)
    with pytest.raises(ParameterError, match=r"index = 5 is out of range: -1 <= index < 1"):
        fs.continue_from(path, 0.01, point=(0.7, 1.0), index=5, progress=False)
    r = fs.continue_from(path, 0.01, point=(0.7, 2.0), progress=False)
    assert r.params["stress"] == 2.0 and r.timeseries["strain"][0] == pytest.approx(0.02, abs=1e-3)


def _console_command() -> list[str]:
    script = Path(sys.executable).with_name("forcespace")
    return [str(script)] if script.exists() else [sys.executable, "-m", "forcespace.cli"]


def _numpy_loaded(pid: int) -> bool:
    try:
        return "numpy" in Path(f"/proc/{pid}/maps").read_text()
    except OSError:
        return False


@pytest.mark.skipif(not Path("/proc/self/maps").exists(), reason="needs /proc to see the start-up")
@pytest.mark.parametrize("launch", ["script", "module"])
@pytest.mark.parametrize(
    ("sig", "rc", "line"), [(signal.SIGINT, 130, "interrupted"), (signal.SIGTERM, 143, "terminated")]
)
def test_a_signal_during_the_start_up_is_one_line(tmp_path, launch, sig, rc, line):
    """Item 10: Ctrl-C during the ~2 s of imports printed a 19–65-line KeyboardInterrupt traceback
    (a SIGTERM killed the process silently). The signal is sent once numpy is loaded (the
    package's imports are under way); should it land later, in the run, the same holds."""
    cmd = _console_command() if launch == "script" else [sys.executable, "-m", "forcespace.cli"]
    out = tmp_path / "s.h5"
    argv = ["simulate", "--phi", "0.7", "--stress", "1", "--n", "40", "--strain", "100", "--quiet", "--out", str(out)]
    # a terminal's Ctrl-C: the default disposition, whatever this test process inherited (a
    # background job of a non-interactive shell, e.g. `cmd &` or nohup, ignores SIGINT, and the
    # command rightly keeps an ignored signal ignored)
    p = subprocess.Popen(
        cmd + argv,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        cwd=tmp_path,
        preexec_fn=lambda: [signal.signal(s, signal.SIG_DFL) for s in (signal.SIGINT, signal.SIGTERM)],
    )
    t0 = time.monotonic()
    while not _numpy_loaded(p.pid) and p.poll() is None and time.monotonic() - t0 < 60:
        time.sleep(0.002)
    os.kill(p.pid, sig)
    stdout, stderr = p.communicate(timeout=120)
    assert "Traceback" not in stderr and "KeyboardInterrupt" not in stderr, stderr
    assert p.returncode == rc, (p.returncode, stderr)
    if not out.exists():  # stopped in the start-up: one line, nothing else
        assert stderr.strip().splitlines() == [f"forcespace: {line}" + (" (SIGTERM)" if rc == 143 else "")], stderr
        assert stdout == ""


JAM = ["simulate", "--phi", "0.82", "--stress", "10", "--n", "40", "--seed", "0", "--strain", "0.1", "--quiet"]


def test_a_jammed_run_is_not_reported_as_a_steady_state(tmp_path, capsys):
    """Item 14: a jammed run printed "steady state after strain 0.03 (1 rows): eta_r = -5.367e+04"
    with no caveat."""
    assert cli.main(JAM + ["--out", str(tmp_path / "j.h5")]) == 0
    text = capsys.readouterr().out
    assert ": jammed at strain" in text, text
    assert "steady state after" not in text and "eta_r =" not in text, text
    assert "no steady state: the suspension shear-jammed at strain" in text, text


def test_a_run_stopped_before_its_end_says_its_averages_are_so_far(tmp_path, capsys):
    """Item 14, a run that did not reach its end (here its wall limit): not a steady state."""
    argv = ["simulate", "--phi", "0.7", "--stress", "1", "--n", "40", "--strain", "0.3", "--quiet"]
    assert cli.main(argv + ["--transient", "0", "--max-wall-s", "1e-6", "--out", str(tmp_path / "w.h5")]) == 0
    text = capsys.readouterr().out
    assert ": wall_limit at strain" in text, text
    assert "steady state after" not in text, text
    assert "not a steady state: the run stopped at its wall limit before its end (strain 0.3;" in text, text
    assert "averages so far after strain 0.00" in text, text


def test_the_help_of_from_and_transient_says_what_the_code_does(capsys):
    """The help said "tangential springs start unstretched" (they are recovered from the forces)
    and "default: a third, >= 1" (a strain-0.3 run excludes 0.1)."""
    with pytest.raises(SystemExit):
        cli.main(["simulate", "--help"])
    text = " ".join(capsys.readouterr().out.split())
    assert "start unstretched" not in text and ">= 1" not in text
    assert "recovered from the snapshot's tangential contact forces" in text
    assert "default: the first third of the run" in text
    # and the default is that: a third of the strain run, from the run's start
    assert fs.simulate(phi=0.7, stress=1.0, n=30, strain=0.03, progress=False).summary["transient"] == pytest.approx(
        0.01
    )
