"""The shear protocols of issue 15 (forcespace.protocols, simulate(protocol=...)), on small
systems: rate against stress control, reversal, dilute oscillation, ramps, the results file and
resume. Tolerances: "within errors" means within 3 combined standard errors."""

from __future__ import annotations

import math

import numpy as np
import pytest

import forcespace as fs
from forcespace import io, store
from forcespace.cli import main
from forcespace.errors import ParameterError
from forcespace.protocols import (
    Oscillation,
    Ramp,
    RateControl,
    Reversal,
    StressControl,
    from_description,
    harmonic,
    oscillation_moduli,
)


def _agree(a, ea, b, eb, n_sigma=3.0):
    return abs(a - b) <= n_sigma * math.hypot(ea, eb)


def test_rate_controlled_steady_state_matches_the_stress_controlled_one():
    # φ = 0.55, σ = 0.3σ0 (far from jamming): a rate-controlled run at the stress-controlled
    # run's ⟨γ̇⟩_time = σ/η_r gives the same η_r, μ and P within errors, and its measured σ_xy
    # is the imposed σ of the other run within errors.
    kw = dict(phi=0.55, stress=0.3, n=60, strain=6.0, seed=1, transient=2.0, progress=False)
    s = fs.simulate(**kw).summary
    gdot = 0.3 / s["viscosity"]
    r = fs.simulate(protocol=RateControl(gdot), **kw)
    q = r.summary
    assert r.outcome == "finished"
    assert np.all(r.timeseries["shear_rate"] == gdot)
    assert np.all(r.timeseries["imposed_shear_rate"] == gdot)
    assert np.max(r.timeseries["stress_error"]) <= 1e-8
    for k in ("viscosity", "mu", "particle_pressure"):
        assert _agree(s[k], s[k + "_err"], q[k], q[k + "_err"]), (k, s[k], s[k + "_err"], q[k], q[k + "_err"])
        assert q[k + "_err"] > 0 and s[k + "_err"] > 0
    assert _agree(q["shear_stress"], q["shear_stress_err"], 0.3, 0.0)
    assert np.all(r.timeseries["protocol_strain"] == r.timeseries["strain"])


def test_shear_reversal_flips_the_sign_drops_the_viscosity_and_it_recovers():
    # φ = 0.76, rate control: reversing the flow at strain 2 flips σ_xy with γ̇; the contact
    # network built by the forward flow opens (the contact viscosity all but vanishes), the
    # viscosity drops, and rebuilds over a strain of order 1 (Gadala-Maria & Acrivos 1980).
    r = fs.simulate(
        phi=0.76, stress=10.0, n=60, strain=3.5, seed=1, progress=False, protocol=Reversal(at=(2.0,), shear_rate=0.03)
    )
    ts = r.timeseries
    g, eta, sxy, gd = ts["protocol_strain"], ts["viscosity"], ts["shear_stress"], ts["shear_rate"]
    gr = g[np.argmax(g >= 2.0)]
    before, drop, rec = (g >= 1.0) & (g < gr), (g >= gr + 0.05) & (g < gr + 0.5), (g >= gr + 0.8)
    assert np.median(sxy[before]) > 0 and np.median(sxy[drop | rec]) < 0
    assert np.all(gd[before] == 0.03) and np.all(gd[g >= gr] == -0.03)
    assert np.all(eta[g >= gr + 0.05] > 0), "σ_xy follows γ̇: the viscosity stays positive"
    # the cell's strain goes back, the protocol strain keeps growing
    assert ts["strain"][-1] == pytest.approx(2 * gr - g[-1], abs=1e-9)
    assert np.all(np.diff(g) > 0)
    # the drop: the contacts open
    assert eta[drop].mean() < 0.6 * eta[before].mean()
    assert abs(ts["viscosity_contact"][drop].mean()) < 0.1 * ts["viscosity_contact"][before].mean()
    # the recovery: back to the forward viscosity within errors, well above the dip
    from forcespace.averages import block_average

    b, eb = block_average(eta[before])
    c, ec = block_average(eta[rec])
    assert _agree(b, eb, c, ec), (b, eb, c, ec)
    assert c > 1.5 * eta[drop].mean()
    t = r.protocol["reversals"]
    assert t["sign_stress_before"][0] == 1 and t["sign_stress_after"][0] == -1
    assert t["viscosity_min_after"][0] < t["viscosity_before"][0]
    # densely recorded after the reversal: every 0.002 of strain for 1 strain unit
    assert np.all(np.diff(g[(g > gr) & (g < gr + 0.9)]) < 0.003)
    assert np.median(np.diff(g[before])) > 0.009


def test_dilute_oscillation_is_purely_viscous():
    # φ = 0.05: G′ ≈ 0 and G″/ω equals the steady η_r within errors (over four packings; the
    # steady runs shear as far as the oscillations, the errors are over the packings), the
    # response is linear (higher harmonics ≪ the first).
    eta_p, eta_s = [], []
    for seed in range(1, 5):
        r = fs.simulate(
            phi=0.05,
            stress=1.0,
            n=60,
            seed=seed,
            progress=False,
            protocol=Oscillation(amplitude=4.0, omega=0.25, cycles=3),
        )
        p = r.protocol
        assert p["n_cycles"] == 2
        assert abs(p["G_prime"]) < 1e-2 * p["G_double_prime"]
        assert p["strain_amplitude"] == pytest.approx(4.0, rel=1e-3)
        assert max(p[f"I{k}_I1"] for k in range(2, 8)) < 1e-2
        eta_p.append(p["eta_prime"])
        s = fs.simulate(phi=0.05, stress=1.0, n=60, strain=48.0, seed=seed, transient=16.0, progress=False)
        eta_s.append(s.summary["viscosity"])
    a, b = np.mean(eta_p), np.mean(eta_s)
    ea, eb = np.std(eta_p, ddof=1) / 2, np.std(eta_s, ddof=1) / 2
    assert 1.0 < a < 1.05 and 1.0 < b < 1.05
    assert _agree(a, ea, b, eb), (a, ea, b, eb)


def test_harmonics_of_known_signals():
    t = np.linspace(0.0, 4 * np.pi, 2001)  # two cycles at ω = 1
    x = 2.0 * np.sin(t + 0.3) + 0.5 * np.sin(3 * t)
    assert harmonic(t, x, 1.0) == pytest.approx(2.0 * np.exp(0.3j), abs=1e-5)
    assert abs(harmonic(t, x, 1.0, 3)) == pytest.approx(0.5, abs=1e-5)
    # a Kelvin–Voigt response σ = G γ + η γ̇ sampled on an uneven clock
    om, g0, G, eta = 2.0, 0.1, 3.0, 0.7
    tt = np.sort(np.random.default_rng(1).uniform(0, 3 * np.pi, 3000))
    tt[0], tt[-1] = 0.0, 3 * np.pi
    ts = {
        "cycle": om * tt / (2 * np.pi),
        "time": tt,
        "strain": g0 * np.sin(om * tt),
        "shear_rate": g0 * om * np.cos(om * tt),
        "dt": np.zeros_like(tt),
        "shear_stress": G * g0 * np.sin(om * tt) + eta * g0 * om * np.cos(om * tt),
    }
    m = oscillation_moduli(ts, om, transient_cycles=0, euler=False)
    assert m["n_cycles"] == 3
    assert m["G_prime"] == pytest.approx(G, rel=1e-4)
    assert m["G_double_prime"] == pytest.approx(eta * om, rel=1e-4)
    assert m["eta_prime"] == pytest.approx(eta, rel=1e-4)


def test_stress_ramp_up_and_down_holds_each_step_and_thickens():
    # φ = 0.70: stresses 0.3 → 3 → 30 → 3 → 0.3σ0, each held for 1 strain unit; the stress is the
    # step's on every row, the viscosity at 30σ0 is well above that at 0.3σ0 on either branch
    # (shear thickening) and the contact number grows with σ on the way up.
    r = fs.simulate(phi=0.70, stress=30.0, n=40, seed=1, progress=False, protocol=Ramp(stresses=(0.3, 3, 30), hold=1.0))
    ts, t = r.timeseries, r.protocol["steps"]
    assert r.outcome == "finished" and r.summary["final_clock"] == pytest.approx(5.0, abs=2e-3)
    assert list(t["stress"]) == [0.3, 3.0, 30.0, 3.0, 0.3]
    assert list(t["branch"]) == [1, 1, 0, -1, -1]
    step = np.minimum(np.floor(ts["protocol_strain"] / 1.0).astype(int), 4)
    want = np.array([0.3, 3.0, 30.0, 3.0, 0.3])[step]
    assert np.all(ts["imposed_stress"] == want)
    assert np.all(np.abs(ts["shear_stress"] - want) <= 1e-8 * want)
    assert np.all(t["rows"] >= 45)
    eta, z = t["viscosity"], t["contact_number"]
    assert eta[2] > 2 * max(eta[0], eta[4])
    assert z[0] < z[1] < z[2]


def test_protocol_is_stored_and_resume_keeps_it_or_refuses(tmp_path):
    path = tmp_path / "rev.h5"
    proto = Reversal(at=(0.3,), shear_rate=0.05, dense_window=0.05)
    kw = dict(phi=0.7, stress=1.0, n=30, seed=2, progress=False, results=str(path), checkpoint_every=0.1)
    with pytest.warns(UserWarning, match="resumed to a larger strain"):  # the reversal is in the next segment
        a = fs.simulate(strain=0.2, protocol=proto, **kw)
    assert a.params["protocol"] == proto.describe()
    b = fs.simulate(strain=0.45, protocol=proto, resume=True, **kw)
    g = b.timeseries["protocol_strain"]
    assert g[0] == a.timeseries["protocol_strain"][0] and g[-1] > 0.44
    assert np.all(b.timeseries["imposed_shear_rate"][g >= 0.3] == -0.05)
    assert b.checkpoint["strain"] == pytest.approx(2 * g[np.argmax(g >= 0.3)] - b.summary["final_protocol_strain"])
    with io.open_results(path) as f:
        point = io.point_group(f, 0.7, 1.0)
        back = store.read_simulation(point)
        ck = store.read_checkpoint(point)
    assert from_description(back.params["protocol"]) == proto
    assert back.protocol["description"]["kind"] == "reversal"
    assert back.protocol["reversals"]["protocol_strain"][0] == pytest.approx(0.3, abs=1e-3)
    assert ck["protocol_strain"] == pytest.approx(b.summary["final_protocol_strain"])
    with pytest.raises(ParameterError, match="protocol"):
        fs.simulate(strain=0.6, protocol=RateControl(0.05), resume=True, **kw)
    with pytest.raises(ParameterError, match="protocol"):
        fs.simulate(strain=0.6, resume=True, **kw)  # the default (stress control) is another protocol
    plain = tmp_path / "plain.h5"
    fs.simulate(phi=0.7, stress=1.0, n=30, seed=2, progress=False, results=str(plain), strain=0.1)
    with pytest.raises(ParameterError, match="protocol"), pytest.warns(UserWarning, match="larger strain"):
        fs.simulate(
            phi=0.7,
            stress=1.0,
            n=30,
            seed=2,
            progress=False,
            results=str(plain),
            strain=0.2,
            resume=True,
            protocol=proto,
        )
    # an explicit StressControl is the default path
    fs.simulate(
        phi=0.7,
        stress=1.0,
        n=30,
        seed=2,
        progress=False,
        results=str(plain),
        strain=0.2,
        resume=True,
        protocol=StressControl(),
    )


def test_protocols_are_validated():
    with pytest.raises(ParameterError, match="shear_rate"):
        RateControl(-1.0)
    with pytest.raises(ParameterError, match="increasing"):
        Reversal(at=(2.0, 1.0), shear_rate=1.0)
    with pytest.raises(ParameterError, match="shear_rate"):
        Reversal(at=(1.0,))
    with pytest.raises(ParameterError, match="wave"):
        Oscillation(wave="shear")
    with pytest.raises(ParameterError, match="stresses"):
        Ramp(stresses=(1.0, -2.0))
    with pytest.raises(ParameterError, match="protocol"):
        fs.simulate(phi=0.5, stress=1.0, n=20, strain=0.1, protocol="rate", progress=False)


def test_cli_runs_each_protocol(tmp_path, capsys):
    base = ["simulate", "--phi", "0.6", "--n", "30", "--quiet", "--seed", "1"]
    cases = [
        (["--stress", "1", "--strain", "0.2", "--protocol", "rate", "--shear-rate", "0.05"], "rate", "sigma_xy"),
        (
            [
                "--stress",
                "1",
                "--strain",
                "0.3",
                "--protocol",
                "reversal",
                "--reverse-at",
                "0.15",
                "--shear-rate",
                "0.05",
            ],
            "reversal",
            "reversal at strain",
        ),
        (
            ["--stress", "1", "--protocol", "oscillation", "--amplitude", "0.05", "--omega", "1", "--cycles", "2"],
            "oscillation",
            "G' =",
        ),
        (["--protocol", "ramp", "--ramp", "0.5,2", "--hold", "0.1"], "ramp", "step branch"),
    ]
    for extra, kind, text in cases:
        out = tmp_path / f"{kind}.h5"
        assert main(base + extra + ["--out", str(out)]) == 0
        printed = capsys.readouterr().out
        assert text in printed, printed
        with io.open_results(out) as f:
            (point,) = io.list_points(f)
            res = store.read_simulation(io.point_group(f, *point))
        assert res.params["protocol"]["kind"] == kind
        assert res.protocol["description"]["kind"] == kind
    assert point == (0.6, 2.0)  # the ramp's point is named by its largest stress
    assert main(base + ["--strain", "0.1", "--protocol", "rate", "--out", str(tmp_path / "x.h5")]) == 1
    assert "--shear-rate" in capsys.readouterr().err
