"""The run description (issue 23, "the simulator's Python face"): :func:`forcespace.run.describe`
builds a typed, frozen :class:`~forcespace.run.RunDescription` that checks itself — an option
the run does not use is a ``ValueError`` naming it, the size bound is checked — and
:func:`forcespace.simulate` and ``forcespace simulate`` run the same description."""

from __future__ import annotations

import dataclasses
import importlib

import numpy as np
import pytest

import forcespace as fs
from forcespace import cli
from forcespace.errors import ParameterError
from forcespace.protocols import Oscillation, Ramp, RateControl
from forcespace.run import GivenState, Packing, Run, RunDescription, describe

SMALL = dict(phi=0.6, stress=1.0, n=30, seed=1, progress=False)


@pytest.mark.parametrize("protocol", [Ramp(stresses=(0.5, 2.0), hold=0.1), Oscillation(cycles=2)])
def test_the_description_refuses_an_option_its_protocol_does_not_use(protocol):
    # an oscillation or a ramp ends the run itself: a strain given would be ignored
    with pytest.raises(ValueError, match=rf"strain = 5 is not used by protocol '{protocol.kind}'") as e:
        describe(strain=5.0, protocol=protocol, **SMALL)
    assert isinstance(e.value, ParameterError)
    with pytest.raises(ParameterError, match="strain = 5 is not used"):
        fs.simulate(strain=5.0, protocol=protocol, check_only=True, **SMALL)
    d = describe(protocol=protocol, **SMALL)  # without it: fine
    assert d.protocol is protocol and not d.default_path
    # the protocols that do use it
    assert describe(strain=5.0, protocol=RateControl(0.05), **SMALL).strain == 5.0


def test_the_cli_refuses_a_strain_its_protocol_does_not_use(tmp_path, capsys):
    out = tmp_path / "r.h5"
    argv = ["simulate", "--phi", "0.6", "--n", "30", "--quiet", "--out", str(out)]
    assert cli.main(argv + ["--protocol", "ramp", "--ramp", "0.5,2", "--strain", "5"]) == 1
    err = capsys.readouterr().err
    assert "strain = 5 is not used by protocol 'ramp'" in err and len(err.strip().splitlines()) == 1, err
    assert cli.main(argv + ["--stress", "1", "--from-snapshot", "0"]) == 1
    assert "--from-snapshot chooses the snapshot of --from FILE" in capsys.readouterr().err
    assert not out.exists()


def test_the_description_is_frozen():
    d = describe(strain=0.5, **SMALL)
    assert isinstance(d, RunDescription) and isinstance(d.start, Packing)
    for obj, name in ((d, "strain"), (d.physics, "stress"), (d.recording, "record_every"), (d.start, "n")):
        with pytest.raises(dataclasses.FrozenInstanceError):
            setattr(obj, name, 1)
    with pytest.raises(TypeError):
        d.physics.engine["mu_f"] = 0.0
    with pytest.raises(TypeError):
        d.numerics.engine["integrator"] = "euler"
    pos = np.array([[2.0, 2.0], [8.0, 8.0], [14.0, 14.0]])
    g = describe(positions=pos, radii=[1.0, 1.0, 1.0], box=(20.0, 20.0), strain=0.01, progress=False)
    assert isinstance(g.start, GivenState) and g.n == 3 and g.phi == pytest.approx(3 * np.pi / 400)
    with pytest.raises(ValueError):
        g.start.positions[0, 0] = 1.0  # a read-only copy
    pos[0, 0] = 3.0  # the caller's array stays the caller's
    assert g.start.positions[0, 0] == 2.0


def test_the_parts_hold_every_engine_keyword_and_the_recorded_params():
    d = describe(strain=0.02, kn=1e3, integrator="euler", transient=0.01, **SMALL)
    assert d.physics.engine["kn_fixed"] == 1e3 and d.numerics.engine["integrator"] == "euler"
    assert set(d.physics.engine) | set(d.numerics.engine) | {"record_every"} == set(fs.params.ENGINE_KEYWORDS)
    assert not set(d.physics.engine) & set(d.numerics.engine)
    r = Run(d).execute()
    assert r.params == d.params()
    again = fs.simulate(strain=0.02, kn=1e3, integrator="euler", transient=0.01, **SMALL)
    np.testing.assert_array_equal(again.timeseries["strain"], r.timeseries["strain"])
    np.testing.assert_array_equal(again.checkpoint["positions"], r.checkpoint["positions"])


@pytest.mark.parametrize(
    "extra, name",
    [
        (dict(box=(20.0, 20.0)), "box"),
        (dict(radii=[1.0, 1.0]), "radii"),
        (dict(shear_offset=0.5), "shear_offset"),
        (dict(start_strain=0.1), "start_strain"),
    ],
)
def test_a_given_states_options_without_positions_are_refused(extra, name):
    with pytest.raises(ParameterError, match=rf"^{name} is an option of a given start state"):
        fs.simulate(strain=0.1, check_only=True, **SMALL, **extra)


def test_the_packings_options_with_positions_are_refused():
    pos = np.array([[2.0, 2.0], [8.0, 8.0], [14.0, 14.0]])
    kw = dict(positions=pos, radii=[1.0, 1.0, 1.0], box=(20.0, 20.0), strain=0.01, progress=False, check_only=True)
    with pytest.raises(ParameterError, match=r"^n = 500 is the size of the engine's packing"):
        fs.simulate(n=500, **kw)
    with pytest.raises(ParameterError, match=r"^seed = 4 is the seed of the engine's packing"):
        fs.simulate(seed=4, **kw)
    fs.simulate(n=3, **kw)  # their own size: fine


def test_the_description_checks_the_size_bound(monkeypatch):
    size = importlib.import_module("forcespace.run.size")
    monkeypatch.setattr(size, "_available_memory", lambda: 2.0 * 2**30)
    with pytest.raises(ParameterError, match=r"n = 300000: a run needs about 2\.8 GiB"):
        describe(phi=0.7, n=300_000, strain=0.1, progress=False)


def test_continue_from_under_a_protocol_that_ends_itself():
    r = fs.simulate(strain=0.02, snapshot_strains=(0.02,), **SMALL)
    osc = Oscillation(amplitude=0.01, omega=1.0, cycles=2)
    assert fs.continue_from(r.snapshots[-1], 0.5, protocol=osc, progress=False, check_only=True) is None


def test_kn_fixed_as_a_keyword_is_the_same_as_kn():
    import forcespace as fs

    a = fs.simulate(phi=0.7, stress=1.0, n=30, strain=0.01, seed=1, kn=500.0, progress=False)
    b = fs.simulate(phi=0.7, stress=1.0, n=30, strain=0.01, seed=1, kn_fixed=500.0, progress=False)
    assert np.all(a.timeseries["kn"] == 500.0) and np.array_equal(a.timeseries["kn"], b.timeseries["kn"])
    np.testing.assert_array_equal(a.timeseries["strain"], b.timeseries["strain"])
