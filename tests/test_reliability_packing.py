"""Interrupts during the start-up packing and the size bound (issue 23, items 1 and 2), with real
processes and real signals: the packing delivers signals while it runs, and a size beyond what
the machine holds is refused before anything is allocated."""

from __future__ import annotations

import importlib
import signal
import subprocess
import sys
import threading
import time

import pytest

import forcespace as fs
from forcespace.errors import ParameterError

sim_mod = importlib.import_module("forcespace.run.size")  # the size bound (forcespace.simulate re-exports it)


def _forcespace(*args):
    return subprocess.Popen(
        [sys.executable, "-m", "forcespace.cli", *args], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE
    )


class _Stderr:
    """Collects a process's stderr on a thread (bytes, decoded on demand)."""

    def __init__(self, p):
        self.buf = bytearray()
        self.t = threading.Thread(target=self._read, args=(p.stderr,), daemon=True)
        self.t.start()

    def _read(self, f):
        for chunk in iter(lambda: f.read1(4096), b""):
            self.buf.extend(chunk)

    def text(self) -> str:
        return self.buf.decode(errors="replace")


def _wait_for_packing(p, err: _Stderr, timeout=60.0):
    """Blocks until the process has printed its packing progress (so the signal lands inside
    the packing)."""
    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout and p.poll() is None:
        if "packing N = " in err.text():
            return
        time.sleep(0.05)
    raise AssertionError(f"no packing progress seen: {err.text()!r}")


@pytest.mark.parametrize("sig, rc, word", [(signal.SIGINT, 130, "interrupted"), (signal.SIGTERM, 143, "SIGTERM")])
def test_a_signal_during_the_packing_stops_it_at_once(tmp_path, sig, rc, word):
    # N = 8000 at phi = 0.82: the packing takes tens of seconds on its own (it used to ignore
    # the signal until it ended, then panic).
    out = tmp_path / "x.h5"
    p = _forcespace("simulate", "--phi", "0.82", "--stress", "10", "--n", "8000", "--strain", "0.1", "--out", str(out))
    err = _Stderr(p)
    _wait_for_packing(p, err)
    t = time.monotonic()
    p.send_signal(sig)
    try:
        p.wait(timeout=20)
    except subprocess.TimeoutExpired:
        p.kill()
        raise AssertionError("the packing did not stop within 20 s of the signal") from None
    stopped = time.monotonic() - t
    err.t.join(timeout=5)
    err = err.text()
    assert p.returncode == rc, err
    assert word in err
    assert "Traceback" not in err and "PanicException" not in err and "panicked" not in err, err
    assert "20/20" not in err, "the packing ran to its end"
    assert stopped < 15.0, f"stopped {stopped:.1f} s after the signal"
    assert not out.exists()


def test_a_size_beyond_the_bound_is_one_line_and_allocates_nothing():
    p = _forcespace(
        "simulate", "--phi", "0.7", "--stress", "1", "--n", "10000000000", "--strain", "0.1", "--out", "never.h5"
    )
    _, err = p.communicate(timeout=60)
    err = err.decode()
    assert p.returncode in (1, 2), err
    assert "n = 10000000000" in err and "1000000" in err, err
    assert "Traceback" not in err and "panicked" not in err
    assert len(err.strip().splitlines()) <= 2, err


def test_the_size_check_refuses_what_memory_cannot_hold_and_announces_large_runs(monkeypatch, capsys):
    monkeypatch.setattr(sim_mod, "_available_memory", lambda: 2.0 * 2**30)
    with pytest.raises(ParameterError, match=r"n = 300000: a run needs about 2\.8 GiB"):
        fs.simulate(phi=0.7, n=300_000, strain=0.1, progress=False, check_only=True)
    monkeypatch.setattr(sim_mod, "_available_memory", lambda: 64.0 * 2**30)
    sim_mod.check_size(50_000)
    err = capsys.readouterr().err
    assert "n = 50000 needs about 0.47 GiB" in err and "s per step" in err
    sim_mod.check_size(1_000)
    assert capsys.readouterr().err == ""
