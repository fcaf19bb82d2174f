"""Issue 33.4: the write path updates a results file in place with a rollback journal
(forcespace.journal) instead of copying it whole, and ``kill -9`` at any moment still leaves the
last complete state readable: killed at random moments of a loop of commits, and at each step of
one commit (the journal half written, the pages half applied), and a run killed during its
checkpoints several times and resumed gives the uninterrupted run's series, bitwise."""

from __future__ import annotations

import random
import signal
import subprocess
import sys
import textwrap
import time

import numpy as np
import pytest

from forcespace import io, journal, store

#: A child that commits sessions k = start, start+1, ...: dataset v<k> (its own random numbers)
#: and attribute k; KILL_AT = "i" kills itself inside the i-th write of the first commit (half
#: of it written), an in-place write of a page or the journal's.
WRITER = textwrap.dedent(
    """
    import os, signal, sys
    import numpy as np
    from forcespace import io, journal
    path, start, kill_at = sys.argv[1], int(sys.argv[2]), int(sys.argv[3])
    if kill_at:
        real, calls = journal._pwrite_all, [0]
        def pwrite_all(fd, data, offset):
            calls[0] += 1
            if calls[0] == kill_at:
                data = memoryview(data).cast("B")
                os.pwrite(fd, data[: max(1, len(data) // 2)], offset)
                os.kill(os.getpid(), signal.SIGKILL)
            real(fd, data, offset)
        journal._pwrite_all = pwrite_all
    k = start
    while True:
        with io.open_results(path, "a") as f:
            io.write_array(f, f"v{k}", np.random.default_rng(k).random(3000 + 50 * k), "1")
            if "old" in f:
                del f["old"]  # space freed below the end, reused: pages written in place
            io.write_array(f, "old", np.full(2000, float(k)), "1")
            f.attrs["k"] = k
        print(k, flush=True)
        k += 1
        if kill_at and k > start + 3:
            break
    """
)


def _committed(path) -> int:
    """The last committed k of the writer's file, checked whole: every v<j> its own numbers."""
    with io.open_results(path) as f:
        k = int(f.attrs["k"])
        assert sorted(n for n in f if n.startswith("v")) == sorted(f"v{j}" for j in range(k + 1))
        for j in range(k + 1):
            assert np.array_equal(io.read_array(f, f"v{j}")[0], np.random.default_rng(j).random(3000 + 50 * j))
        assert np.all(io.read_array(f, "old")[0] == k)
    return k


def _start(path, start, kill_at=0):
    return subprocess.Popen(
        [sys.executable, "-c", WRITER, str(path), str(start), str(kill_at)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )


@pytest.fixture
def seeded(tmp_path):
    path = tmp_path / "w.h5"
    with io.open_results(path, "w") as f:
        io.write_array(f, "v0", np.random.default_rng(0).random(3000), "1")
        io.write_array(f, "old", np.zeros(2000), "1")
        f.attrs["k"] = 0
    return path


def test_kill_9_at_each_step_of_a_commit_rolls_back_to_the_last_commit(seeded):
    """The i-th journal-path write of a session half done, then SIGKILL (1: the journal's header
    at the start; 2: its records at the commit; 3, 5: pages written in place, the file itself
    half rewritten): the next open, read-only, rolls the file back to the last commit, byte for
    byte, and a writer goes on from there."""
    k = _committed(seeded)
    for kill_at in (1, 2, 3, 5):
        before = seeded.read_bytes()
        p = _start(seeded, k + 1, kill_at)
        p.communicate(timeout=60)
        assert p.returncode == -signal.SIGKILL
        assert journal.journal_path(seeded).exists()
        torn = seeded.read_bytes()
        assert (torn[: len(before)] != before) == (kill_at >= 3)  # in place: the old bytes overwritten
        assert _committed(seeded) == k  # rolled back by this (read-only) open
        assert seeded.read_bytes() == before and not journal.journal_path(seeded).exists()
        with io.open_results(seeded, "a") as f:
            k += 1
            io.write_array(f, f"v{k}", np.random.default_rng(k).random(3000 + 50 * k), "1")
            io.write_array(f, "old", np.full(2000, float(k)), "1")
            f.attrs["k"] = k
        assert _committed(seeded) == k


def test_kill_9_at_random_moments_of_a_loop_of_commits(seeded):
    rng = random.Random(33)
    k = _committed(seeded)
    for _ in range(4):
        p = _start(seeded, k + 1)
        first = p.stdout.readline()  # one commit done: it is well into its loop
        assert first.strip(), p.stderr.read()
        time.sleep(rng.uniform(0.0, 0.3))
        p.kill()
        p.communicate(timeout=30)
        now = _committed(seeded)
        assert now >= int(first) >= k + 1
        k = now
    assert [x.name for x in seeded.parent.iterdir()] == [seeded.name]


SIM = ["simulate", "--phi", "0.76", "--stress", "10", "--n", "48", "--seed", "3", "--quiet"]
#: The simulator, its commits slowed down (a sleep in each write of the journal's path) so that a
#: kill at a random moment often lands inside one.
SLOW_CLI = textwrap.dedent(
    """
    import sys, time
    from forcespace import journal
    real = journal._pwrite_all
    def slow(fd, data, offset):
        time.sleep(0.003)
        real(fd, data, offset)
    journal._pwrite_all = slow
    from forcespace.cli import main
    sys.exit(main(sys.argv[1:]))
    """
)


def _series(path):
    with io.open_results(path) as f:
        return store.read_timeseries(io.point_group(f, 0.76, 10))


def test_a_run_killed_during_its_checkpoints_resumes_to_the_uninterrupted_series(tmp_path):
    args = [*SIM, "--strain", "1.2", "--checkpoint-every", "0.01"]
    whole = tmp_path / "whole.h5"
    r = subprocess.run(
        [sys.executable, "-m", "forcespace.cli", *args, "--out", str(whole)], capture_output=True, text=True
    )
    assert r.returncode == 0, r.stderr
    path = tmp_path / "killed.h5"
    rng = random.Random(4)
    rows = 0
    for _ in range(3):
        p = subprocess.Popen(
            [sys.executable, "-c", SLOW_CLI, *args, "--out", str(path)], stdout=subprocess.PIPE, stderr=subprocess.PIPE
        )
        deadline = time.time() + 60
        while not path.exists() and time.time() < deadline and p.poll() is None:
            time.sleep(0.01)
        time.sleep(rng.uniform(0.2, 1.0))
        p.send_signal(signal.SIGKILL)
        p.communicate(timeout=30)
        ts = _series(path)  # the last complete checkpoint, readable
        assert len(ts["strain"]) >= rows
        rows = len(ts["strain"])
    r = subprocess.run(
        [sys.executable, "-m", "forcespace.cli", *args, "--out", str(path)], capture_output=True, text=True
    )
    assert r.returncode == 0, r.stderr
    a, b = _series(whole), _series(path)
    assert a.keys() == b.keys()
    for key in a:
        assert a[key].dtype == b[key].dtype and a[key].tobytes() == b[key].tobytes(), key
    assert sorted(x.name for x in tmp_path.iterdir()) == ["killed.h5", "whole.h5"]


def test_a_long_time_series_is_appended_not_rewritten(tmp_path):
    """io.append_table: from APPEND_MIN_ROWS rows on, a grown series adds its new rows to
    extendible columns; another series (not the start of the new one) is written whole."""
    path = tmp_path / "t.h5"
    rng = np.random.default_rng(5)
    full = {"strain": np.cumsum(rng.random(3 * io.APPEND_MIN_ROWS)), "n": np.arange(3 * io.APPEND_MIN_ROWS)}
    units = {"strain": "1", "n": "1"}
    sizes = []
    for end in (100, io.APPEND_MIN_ROWS, 2 * io.APPEND_MIN_ROWS, 3 * io.APPEND_MIN_ROWS):
        with io.open_results(path, "a") as f:
            io.append_table(f, "ts", {k: v[:end] for k, v in full.items()}, units)
        with io.open_results(path) as f:
            got = io.read_table(f, "ts")
            assert all(got[k].tobytes() == full[k][:end].tobytes() for k in full)
            assert f["ts"]["n"].maxshape == ((None,) if end >= io.APPEND_MIN_ROWS else (end,))
        sizes.append(path.stat().st_size)
    assert sizes[3] - sizes[2] < 2 * (sizes[2] - sizes[1])  # the new rows, not the whole series again
    other = {k: v[::-1].copy() for k, v in full.items()}
    with io.open_results(path, "a") as f:
        io.append_table(f, "ts", other, units)
    with io.open_results(path) as f:
        assert io.read_table(f, "ts")["n"].tobytes() == other["n"].tobytes()


LOOP = textwrap.dedent(
    """
    import sys
    import numpy as np
    from forcespace import io
    path, tag = sys.argv[1], sys.argv[2]
    for k in range(10):
        with io.open_results(path, "a") as f:
            io.write_array(f, f"{tag}{k}", np.full(3000, float(k)), "1")
    """
)


def test_two_writers_take_turns_and_a_reader_never_sees_half_a_commit(seeded):
    """Two processes committing to one file at once: every commit of both is kept (the journal
    is their lock); a reader meanwhile always finds a whole file."""
    procs = [subprocess.Popen([sys.executable, "-c", LOOP, str(seeded), tag], stderr=subprocess.PIPE) for tag in "ab"]
    reads = 0
    while any(p.poll() is None for p in procs):
        with io.open_results(seeded) as f:
            for name in f:
                f[name][()]
        reads += 1
        time.sleep(0.01)
    assert [p.wait() for p in procs] == [0, 0], [p.stderr.read() for p in procs]
    with io.open_results(seeded) as f:
        assert {f"{t}{k}" for t in "ab" for k in range(10)} <= set(f)
    assert reads > 0 and [x.name for x in seeded.parent.iterdir()] == [seeded.name]


def test_a_short_time_series_rewritten_at_each_checkpoint_costs_what_it_did(tmp_path):
    """Below APPEND_MIN_ROWS the table is written whole, as by write_table, and the file grows
    about as it did with write_table (no handle of the old table kept open while it is deleted, which
    kept HDF5 from reusing its space)."""
    rng = np.random.default_rng(2)
    cols = {f"c{j}": rng.random(2000) for j in range(10)}
    units = {c: "1" for c in cols}
    sizes = []
    for write in (io.write_table, io.append_table):
        path = tmp_path / f"{write.__name__}.h5"
        for end in range(100, 2001, 100):
            with io.open_results(path, "a") as f:
                write(f, "ts", {c: v[:end] for c, v in cols.items()}, units)
        sizes.append(path.stat().st_size)
    assert sizes[1] <= 1.05 * sizes[0]  # (it kept the old table open: 1.6 times)
