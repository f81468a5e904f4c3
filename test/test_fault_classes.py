"""Fault classes, transducer validation, persistence and baselines of the diagnosis on
synthetic signals written from textbook descriptions (test/synthetic_signals.py), not
from the simulator: the diagnosis must tell a rub from its look-alikes.

Each case feeds the engine the way the node does (100-sample blocks at 10 kHz,
keyphasor, speed, 0.5 um noise, an evaluation every 0.5 s of data) and checks the
confirmed verdict of each disc. The healthy disc beside a faulty one must stay healthy.
"""
from __future__ import annotations

import cmath
import json
import math

import numpy as np
import pytest

import synthetic_signals as S
from rotor_rub_sim.diagnosis.baseline import BaselineStore
from rotor_rub_sim.diagnosis.engine import DiagnosisConfig, DiagnosisEngine

SPEED = 300.0                       # rad/s (47.7 Hz)
CFG = DiagnosisConfig(window_revolutions=48)


def _run(comp, turb, seconds=4.0, cfg=CFG, speed=SPEED, **kw):
    eng = DiagnosisEngine(cfg)
    return eng, S.run(eng, comp, turb, speed, seconds, **kw)


def _verdicts(res):
    return {name: d.verdict for name, d in res.discs.items()}


def test_healthy_rotor_is_healthy_at_both_discs():
    _, res = _run(S.healthy(), S.healthy(15 * S.UM))
    assert _verdicts(res) == {"compressor": "healthy", "turbine": "healthy"}
    assert all(d.level == 0 for d in res.discs.values())
    assert not res.rub.suspected


@pytest.mark.parametrize("preload", [(0.0, -8 * S.UM), (8 * S.UM, 0.0), (-6 * S.UM, 6 * S.UM)],
                         ids=["down (away from the convex point)", "sideways", "up-left"])
def test_misalignment_is_not_a_rub(preload):
    """2X with a preload, even one pushing the centre away from the convex point like a
    rub's mean contact force: misalignment, never a rub."""
    _, res = _run(S.misalignment(preload=preload), S.healthy())
    c = res.discs["compressor"]
    assert c.verdict == "misalignment", c.message
    assert any("forward 2X" in e for e in c.verdict_evidence)
    assert not res.rub.suspected and res.discs["turbine"].verdict == "healthy"


def test_probe_runout_is_not_a_rub_and_slow_roll_compensation_removes_it():
    """A shaft-angle-locked runout (1X, 2X, 3X of the shaft surface) adds 2X/3X but no
    rub symptom of its own. Captured at slow roll (the dynamic response negligible),
    its vectors are subtracted at speed: the 2X vanishes."""
    runout = S.runout()
    eng = DiagnosisEngine(CFG)
    res = S.run(eng, S.total(S.healthy(), runout), S.healthy(), SPEED, 4.0)
    assert not res.rub.suspected and res.discs["compressor"].verdict == "healthy"
    raw_2x = res.discs["compressor"].orders["2X"].amplitude_x
    assert raw_2x > 3.0                                     # the runout's 4 um 2X
    slow = DiagnosisEngine(CFG)
    S.run(slow, S.total(S.healthy(0.05 * S.UM), runout), S.healthy(0.05 * S.UM), 60.0, 6.0)
    slow.capture_slow_roll()
    eng = DiagnosisEngine(CFG, baselines=slow.baselines)
    res = S.run(eng, S.total(S.healthy(), runout), S.healthy(), SPEED, 4.0)
    c = res.discs["compressor"]
    assert "slow-roll vectors subtracted" in res.flags
    assert c.orders["2X"].amplitude_x < 0.05 * raw_2x and c.orders["3X"].amplitude_y < 0.2
    assert c.orders["1X"].amplitude_x == pytest.approx(20.0, rel=0.02)   # the orbit itself
    assert c.verdict == "healthy"


@pytest.mark.parametrize("ratio", [0.43, 0.46, 0.48])
def test_oil_whirl_is_a_fluid_induced_instability_not_a_rub(ratio):
    _, res = _run(S.oil_whirl(ratio=ratio), S.healthy())
    c = res.discs["compressor"]
    assert c.verdict == "fluid-induced instability", c.message
    assert abs(c.subsync["order"] - ratio) < 0.01 and c.level == 2
    assert not res.rub.suspected and res.discs["turbine"].verdict == "healthy"


def test_crack_2x_resonance_at_half_the_critical():
    """A breathing crack: forward 2X and 3X without a preload. With the 2X following its
    resonance at half the critical (600 rad/s), the crack shows near 300 rad/s and says
    so; far below it the 2X is small and the rotor reads healthy."""
    critical = 600.0
    cfg = DiagnosisConfig(window_revolutions=48, critical_speed=critical)
    seen = {}
    for speed in (150.0, 300.0):
        r2 = S.crack_2x_ratio(speed, critical)
        _, res = _run(S.crack(r2=r2, r3=r2 / 4), S.healthy(), cfg=cfg, speed=speed)
        seen[speed] = res.discs["compressor"]
        assert not res.rub.suspected
    assert seen[300.0].verdict == "crack", seen[300.0].message
    assert any("half" in e or "critical" in e for e in seen[300.0].verdict_evidence)
    assert seen[150.0].verdict == "healthy", seen[150.0].message
    _, res = _run(S.crack(), S.healthy())                 # critical speed unknown
    assert res.discs["compressor"].verdict == "crack"
    assert res.discs["compressor"].verdict_confidence <= 0.7


def test_rub_with_truncated_orbit_reverse_precession_and_subharmonics():
    """The textbook partial rub: truncated towards the convex point, centre pushed away,
    reverse precession, 1/2X: a rub at that disc, with more than one symptom family."""
    _, res = _run(S.rub(), S.healthy())
    c = res.discs["compressor"]
    assert c.verdict == "rub" and c.level == 2 and res.rub.discs == ("compressor",)
    assert res.discs["turbine"].verdict == "healthy"
    words = " ".join(c.rub_evidence)
    assert "away from the convex point" in words and "sub-harmonics" in words


@pytest.mark.parametrize("symptom", ["centre only", "2X only"])
def test_a_single_rub_symptom_is_not_a_rub(symptom):
    """A centre pushed away from the convex point alone (a load change), or a line 2X
    alone (runout-like), is one symptom: no rub."""
    if symptom == "centre only":
        comp = S.total(S.healthy(), S.offset(0.0, -4 * S.UM))
    else:
        def line_2x(th, t):
            return np.zeros_like(th), 3 * S.UM * np.cos(2 * th)
        comp = S.total(S.healthy(), line_2x)
    _, res = _run(comp, S.healthy())
    assert not res.rub.suspected, res.window_rub.evidence
    assert "not a rub: only" in res.window_rub.evidence[0]


@pytest.mark.parametrize("probe,fault,kind", [
    ("y_turbine", S.stuck_after(2.0), "stuck"),
    ("y_turbine", S.zeros_every(10), "0"),
    ("x_compressor", S.spikes_at(1.5, 2.2, 2.9, 3.6), "spike"),
    ("x_compressor", S.dropout_at(3.0), "drops out"),
    ("y_compressor", S.drift(8 * S.UM), "drifts"),
], ids=["stuck", "zeros", "spike", "dropout", "drift"])
def test_transducer_faults_give_a_transducer_verdict_on_that_probe(probe, fault, kind):
    """A stuck probe, zero readings, spikes, a dropout (NaN) and a drift: a transducer
    fault on that probe's disc, naming the probe, never a machine fault; the other disc
    stays healthy."""
    disc = probe.split("_")[1]
    other = "turbine" if disc == "compressor" else "compressor"
    _, res = _run(S.healthy(), S.healthy(), seconds=4.5, probe_faults={probe: fault})
    d = res.discs[disc]
    assert d.verdict == "transducer fault" and d.level == 1, d.message
    assert probe in " ".join(d.verdict_evidence) and kind in " ".join(d.verdict_evidence)
    assert res.discs[other].verdict == "healthy" and not res.rub.suspected


def test_transducer_fault_on_a_rubbing_rotor_is_not_a_machine_fault_on_that_disc():
    """A stuck probe on the rubbing disc: that disc reads transducer fault, not rub."""
    _, res = _run(S.rub(), S.healthy(), probe_faults={"y_compressor": S.stuck_after(1.0)})
    assert res.discs["compressor"].verdict == "transducer fault"
    assert res.discs["turbine"].verdict == "healthy"


def test_a_verdict_must_hold_for_k_windows():
    """persistence_windows 3: a rub that starts is pending for two evaluations (WARN,
    "rub? n/3"), confirmed at the third; one odd window never changes the verdict."""
    cfg = DiagnosisConfig(window_revolutions=16, min_revolutions=16, persistence_windows=3)
    eng = DiagnosisEngine(cfg)
    S.run(eng, S.healthy(), S.healthy(), SPEED, 1.0, eval_period=0.25)
    assert eng.result().discs["compressor"].verdict == "healthy"
    seen = []
    for i in range(5):
        res = S.run(eng, S.rub(), S.healthy(), SPEED, 0.4, t_start=1.0 + 0.4 * i,
                    eval_period=10.0, seed=10 + i)
        seen.append((res.discs["compressor"].fault, res.discs["compressor"].verdict,
                     res.discs["compressor"].level))
    faults = [s[0] for s in seen]
    first_rub = faults.index("rub")
    assert all(s[1] == "healthy" and s[2] == 1 for s in seen[first_rub:first_rub + 2])
    assert seen[first_rub + 2][1] == "rub" and seen[first_rub + 2][2] == 2


def test_baseline_capture_file_and_unbalance_change(tmp_path):
    """A baseline captured on the healthy rotor at 300 rad/s, saved and loaded: the same
    rotor stays healthy; a 1X 60 % larger (the unbalance changed) is outside the
    acceptance region: "unbalance". At another speed band there is no baseline."""
    eng, _ = _run(S.healthy(), S.healthy(15 * S.UM))
    message = eng.capture_baseline()
    assert "300" in message
    path = tmp_path / "baseline.json"
    eng.baselines.save(str(path))
    assert json.loads(path.read_text())["bands"][0]["speed_rad_s"] == pytest.approx(300, 1e-3)
    store = BaselineStore.load(str(path))
    for a, verdict in ((20 * S.UM, "healthy"), (32 * S.UM, "unbalance")):
        e2 = DiagnosisEngine(CFG, baselines=store)
        res = S.run(e2, S.healthy(a), S.healthy(15 * S.UM), SPEED, 4.0, seed=5)
        c = res.discs["compressor"]
        assert c.verdict == verdict, c.message
        assert c.baseline["speed_rad_s"] == pytest.approx(300, 1e-3)
        band = store.band_for(res.speed, CFG.baseline_band)["discs"]["compressor"]
        assert c.baseline["ref_2x"] == tuple(                # the band's 2X, complex um
            cmath.rect(band["vectors"]["2X"][a][0], -math.radians(band["vectors"]["2X"][a][1]))
            for a in "xy")
    e3 = DiagnosisEngine(CFG, baselines=store)
    res = S.run(e3, S.healthy(), S.healthy(), 400.0, 3.0)
    assert res.discs["compressor"].baseline == {}
    bad = tmp_path / "bad.json"
    bad.write_text('{"format": "something else"}')
    with pytest.raises(ValueError, match="baseline_file"):
        BaselineStore.load(str(bad))


def test_capture_refuses_an_unfit_window():
    eng = DiagnosisEngine(CFG)
    S.run(eng, S.healthy(), S.healthy(), SPEED, 0.3)       # still filling
    with pytest.raises(ValueError, match="filling"):
        eng.capture_baseline()
