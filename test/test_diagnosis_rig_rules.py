"""The rules added after the rig-fault evaluation (docs/diagnosis_rig_eval.md), each at
its boundary (just inside / just outside), on hand-made arrays and features, not on the
simulator:

- spikes: the shape of one sample off the curve (its neighbours' residuals -1/2 of it)
  against an impact's kink; spikes repeating at one shaft phase (a notch) are the
  shaft's; a spike is remembered for ``probe_memory_s``;
- a rub's friction: the centre (and, with the rotor model, the mean lateral force) not
  pushed against the friction of a forward-turning shaft at a +y convex point;
- the model-based forces need the y probes only (a faulty x probe on one disc leaves the
  other disc's rub located);
- a crack's sag: a changed 2X with the centre sagged against the friction is a crack.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from rotor_rub_sim.diagnosis.config import DiagnosisConfig
from rotor_rub_sim.diagnosis.engine import DiagnosisEngine
from rotor_rub_sim.diagnosis.faults import crack
from rotor_rub_sim.diagnosis.faults import rub as rub_rule
from rotor_rub_sim.diagnosis.results import DiagnosisResult, DiscDiagnosis, OrderFigures
from rotor_rub_sim.diagnosis.transducer import NOTCH_MIN_TURNS, NOTCH_REPEAT, SPIKE_SHAPE_TOL, \
    ProbeCheck, check_probes, lone_sample, repeats_every_turn, shaft_locked, spike_memory_fault

CHANNELS = ("x_compressor", "y_compressor", "x_turbine", "y_turbine")
PAIRS = ((0, 1), (2, 3))


# ---- spikes -------------------------------------------------------------------------------
def _residual(v):
    r = np.zeros_like(v)
    r[1:-1] = v[1:-1] - 0.5 * (v[:-2] + v[2:])
    return r


@pytest.mark.parametrize("ratio, expect", [(-0.5 + 0.98 * SPIKE_SHAPE_TOL, True),
                                           (-0.5 - 0.98 * SPIKE_SHAPE_TOL, True),
                                           (-0.5 + 1.02 * SPIKE_SHAPE_TOL, False),
                                           (-0.5 - 1.02 * SPIKE_SHAPE_TOL, False)])
def test_lone_sample_shape_tolerance(ratio, expect):
    r = np.zeros(11)
    r[5], r[4], r[6] = 1.0, ratio, -0.5
    assert bool(lone_sample(r, np.array([5]))[0]) is expect


def test_a_spike_has_the_lone_sample_shape_and_a_kink_has_not():
    t = np.arange(200)
    spike = np.where(t == 100, 1.0, 0.0)
    kink = np.where(t > 100, 0.3 * (t - 100.4), 0.0)       # a change of slope between samples
    assert lone_sample(_residual(spike), np.array([100]))[0]
    k = int(np.argmax(np.abs(_residual(kink))))
    assert not lone_sample(_residual(kink), np.array([k]))[0]
    assert not lone_sample(_residual(kink), np.array([100, 101])).any()


def _orbit(n=12_000, a=460e-6, fs=10_000.0, f=80.0, seed=3):
    t = np.arange(n) / fs
    th = 2 * np.pi * f * t
    rng = np.random.default_rng(seed)
    v = np.stack([a * np.cos(th), a * np.sin(th)] * 2, axis=1)
    return v + 0.5e-6 * rng.standard_normal(v.shape)


def test_a_spike_small_against_the_orbit_is_found_by_its_shape():
    """50 um on a +-460 um orbit: below the quarter-orbit rule, found by its shape (the
    rig case table1/spike1 was missed before)."""
    v = _orbit()
    v[5000, 1] += 50e-6
    checks = check_probes(DiagnosisConfig(), CHANNELS, v, 96, {}, 50_000, PAIRS)
    assert [k for k, _ in checks["y_compressor"].faults] == ["spike"]
    assert checks["y_compressor"].spikes.tolist() == [5000]
    assert all(checks[p].ok for p in CHANNELS if p != "y_compressor")


def test_a_kink_of_a_like_residual_is_not_a_spike():
    """A short impact-like bump (a triangle: changes of slope between samples) whose
    residuals reach 30 um, far above the noise and below the quarter-orbit rule: its
    residuals beside each kink have one sign, not a spike's shape."""
    v = _orbit()
    k = np.arange(v.shape[0]) - 5000.4
    s = 30e-6 / 0.6                                # slope change 2s: residual 2s x 0.3
    v[:, 1] += s * np.maximum(0.0, 5.0 - np.abs(k))
    r = np.abs(_residual(v[:, 1]))
    assert r.max() > 25e-6
    checks = check_probes(DiagnosisConfig(), CHANNELS, v, 96, {}, 50_000, PAIRS)
    assert checks["y_compressor"].ok, checks["y_compressor"].text()


@pytest.mark.parametrize("dphi, expect", [(0.98, True), (1.02, False)])
def test_shaft_locked_spikes_tolerance(dphi, expect):
    tol = math.radians(3.0)
    locked = shaft_locked(np.array([0.10, 0.30]), np.array([1.0, 1.0 + dphi * tol]), tol, 1e-3)
    assert locked.tolist() == [expect, expect]


def test_shaft_locked_needs_another_revolution():
    tol = math.radians(3.0)
    assert not shaft_locked(np.array([0.1, 0.1001]), np.array([1.0, 1.0]), tol, 1e-3).any()
    assert not shaft_locked(np.array([0.1]), np.array([1.0]), tol, 1e-3).any()


@pytest.mark.parametrize("age, expect", [(4.99, True), (5.01, False)])
def test_spike_memory_span(age, expect):
    fault = spike_memory_fault("y_turbine", [10.0 - age], 10.0, 5.0)
    assert (fault is not None) is expect
    if expect:
        assert fault[0] == "spike" and "y_turbine" in fault[1]


def test_engine_remembers_a_spike_the_window_has_left_and_forgets_it_later():
    fs, f1 = 5000.0, 25.0
    cfg = DiagnosisConfig(window_revolutions=16, probe_memory_s=3.0)
    eng = DiagnosisEngine(cfg, sample_rate=fs)
    t = np.arange(int(6.0 * fs)) / fs
    th = 2 * np.pi * f1 * t
    v = np.stack([20e-6 * np.cos(th), 20e-6 * np.sin(th)] * 2, axis=1)
    v += 0.05e-6 * np.random.default_rng(1).standard_normal(v.shape)
    v[int(0.3 * fs), 3] += 10e-6                            # one spike at 0.3 s on y_turbine
    seen = {}
    for i in range(0, t.size, 500):
        eng.add_probes(t[i:i + 500], v[i:i + 500])
        eng.add_keyphasor(np.arange(np.ceil(t[i] * f1), np.floor(t[i + 499] * f1) + 1) / f1)
        res = eng.result()
        seen[round(float(t[i + 499]), 1)] = res.discs["turbine"].probes["y_turbine"].ok
    assert not seen[1.0] and not seen[3.2]          # the window (0.64 s) left it at ~1 s
    assert seen[3.5] and seen[5.9]                  # forgotten 3 s after it
    assert res.discs["compressor"].probes["y_compressor"].ok


@pytest.mark.parametrize("factor, expect", [(0.98, False), (1.02, True)])
def test_a_spike_the_other_turns_repeat_is_a_notch(factor, expect):
    """A lone sample of height 1 in one turn; the same shaft phase in every other turn
    holds a lone sample of ``factor`` x NOTCH_REPEAT of it (100 samples a turn): a notch
    only at or above the boundary."""
    n_turn, turns = 100, 12
    col = np.zeros(n_turn * turns)
    theta = 2 * np.pi * np.arange(col.size) / n_turn
    phase = 37
    col[phase + n_turn * np.arange(turns)] = factor * NOTCH_REPEAT
    col[phase + 5 * n_turn] = 1.0
    assert repeats_every_turn(col, np.array([phase + 5 * n_turn]), theta).tolist() == [expect]
    # a negative notch the same; the others of the opposite sign are no repeat
    assert repeats_every_turn(-col, np.array([phase + 5 * n_turn]), theta).tolist() == [expect]
    col2 = -col
    col2[phase + 5 * n_turn] = 1.0
    assert not repeats_every_turn(col2, np.array([phase + 5 * n_turn]), theta).any()


def test_a_notch_needs_enough_other_turns():
    n_turn = 100
    for turns, expect in ((NOTCH_MIN_TURNS + 1, True), (NOTCH_MIN_TURNS, False)):
        col = np.zeros(n_turn * turns)
        theta = 2 * np.pi * np.arange(col.size) / n_turn
        col[10 + n_turn * np.arange(turns)] = 0.5
        col[10] = 1.0
        assert repeats_every_turn(col, np.array([10]), theta).tolist() == [expect]


def _notched_engine(glitch: bool, seed: int):
    """The engine fed an orbit whose y_turbine carries a Gaussian notch (10 um deep, 0.02
    rad wide, below one sample's angle at 300 rad/s and 10 kHz, as the rig's electrical
    runout level 1) every turn with 0.5 um noise, plus (``glitch``) one 30 um lone-sample
    glitch on y_compressor."""
    fs, omega = 10_000.0, 300.0
    cfg = DiagnosisConfig(window_revolutions=60, noise_floor=0.5e-6)
    eng = DiagnosisEngine(cfg, sample_rate=fs)
    t = np.arange(int(1.5 * fs)) / fs
    th = omega * t
    v = np.stack([20e-6 * np.cos(th), 20e-6 * np.sin(th)] * 2, axis=1)
    v += 0.5e-6 * np.random.default_rng(seed).standard_normal(v.shape)
    dth = np.angle(np.exp(1j * (th - 1.0)))
    v[:, 3] -= 10e-6 * np.exp(-0.5 * (dth / 0.02) ** 2)
    if glitch:
        v[int(1.2 * fs), 1] += 30e-6
    marks = np.arange(0.0, t[-1], 2 * np.pi / omega)
    eng.add_probes(t, v)
    eng.add_keyphasor(marks)
    return eng.result()


@pytest.mark.parametrize("seed", range(12))
def test_a_notch_sampled_now_and_then_as_a_spike_is_no_transducer_fault(seed):
    """The notch passes the lone-sample test only in the turns where a sample falls near
    its centre and the noise helps; the turns around it repeat it, so it is the shaft's
    (the healthy false alarm of the immediate transducer verdict, report full grid,
    docs/diagnosis_eval.md; without the test seeds 4, 6 and 11 read a spike); a glitch in
    the same window still is a fault."""
    res = _notched_engine(False, seed)
    assert res.discs["turbine"].probes["y_turbine"].ok, \
        res.discs["turbine"].probes["y_turbine"].text()
    res = _notched_engine(True, seed)
    assert res.discs["turbine"].probes["y_turbine"].ok
    assert [k for k, _ in res.discs["compressor"].probes["y_compressor"].faults] == ["spike"]


# ---- friction, forces, crack sag --------------------------------------------------------
def _disc(name, dx, dy, a1=50.0, noise=0.1, ratio_2x=0.02, baseline=None, rf=0.5):
    d = DiscDiagnosis(name, analysed=True)
    d.orders["1X"] = OrderFigures(1.0, a1, a1, 0.0, 0.0)
    d.orbit = {"mean_x_um": dx, "mean_y_um": dy, "top_dwell": 0.2, "bottom_dwell": 0.2}
    d.centre_noise_um = noise
    d.dc_significant = abs(dy) > noise
    d.whirl = {"1X": (a1, 0.0), "2X": (0.0, 0.0), "3X": (0.0, 0.0)}
    d.ratio_2x, d.reverse_fraction = ratio_2x, rf
    d.baseline = baseline or {}
    d.probes = {p: ProbeCheck(p) for p in CHANNELS if p.endswith(name)}
    return d


@pytest.mark.parametrize("factor, expect", [(0.98, True), (1.02, False)])
def test_friction_side_boundary(factor, expect):
    """The centre pushed away from the convex point (-y) and sideways against the
    friction (-x) by just less / just more than its noise."""
    d = _disc("compressor", -factor * 0.1, -5.0)
    assert rub_rule.friction_side(d) is expect
    assert rub_rule.along_point(d) is expect


@pytest.mark.parametrize("lateral, expect", [(-0.98, True), (-1.02, False), (0.5 * 10 + 0.98, True),
                                             (0.5 * 10 + 1.02, False)])
def test_friction_force_boundary(lateral, expect):
    """normal 10 N, noise 1 N: the lateral force on the friction side (> -noise) and at
    most LATERAL_LIMIT (0.5) of the normal force (+ noise)."""
    assert rub_rule.LATERAL_LIMIT == 0.5
    assert rub_rule.friction_force_ok(10.0, lateral, 1.0) is expect


def _result(discs):
    res = DiagnosisResult("ok", n_samples=10_000, speed=300.0)
    res.discs = {d.disc: d for d in discs}
    return res


def _two_disc_window(comp, turb, dc=True, **models):
    """The window of the two discs (a 2X ratio of 2 %, the mean positions significant
    unless ``dc`` is False) and a rotor-model config: compliance 1 um/N in each plane,
    receptance H_UNIT per DOF, 1 nm noise, and the further model settings ``models``."""
    for d in (comp, turb):
        d.harmonic_ratio = 0.02
        if dc:
            d.dc_significant = True
    cfg = DiagnosisConfig(compliance=((1e-6, 0.0), (0.0, 1e-6)), noise_floor=1e-9,
                          receptance=lambda speed, omega: H_UNIT * np.eye(4), **models)
    return _result([comp, turb]), cfg


def test_forces_need_only_the_y_probes():
    """A rub at the compressor (mean y pushed 20 um, +x by friction). The turbine's x
    probe faulty: the forces still locate it (before, any faulty probe disabled them).
    The turbine's y probe faulty: no model-based force (model-free centre shifts only)."""
    cfg = DiagnosisConfig(compliance=((1e-6, 0.0), (0.0, 1e-6)), noise_floor=0.5e-6)

    def case(faulty):
        comp, turb = _disc("compressor", 2.0, -20.0), _disc("turbine", 0.0, 0.0)
        if faulty:
            turb.probes[faulty].faults.append(("stuck", f"probe {faulty} stuck"))
        res = _result([comp, turb])
        rub = rub_rule.assess(cfg, res, {"compressor": True, "turbine": not faulty})
        return comp, rub
    for faulty in (None, "x_turbine"):
        comp, rub = case(faulty)
        assert any("mean contact force at compressor" in e for e in comp.rub_evidence)
        assert ("mean_lateral_force_N" in comp.orbit) is (faulty is None)
    comp, rub = case("y_turbine")
    assert not any("mean contact force" in e for e in comp.rub_evidence)
    assert any("centre of compressor" in e for e in comp.rub_evidence)


def test_a_push_against_the_friction_is_no_contact_force():
    comp = _disc("compressor", -2.0, -20.0)                 # -x: against the friction
    turb = _disc("turbine", 0.0, 0.0)
    cfg = DiagnosisConfig(compliance=((1e-6, 0.0), (0.0, 1e-6)), noise_floor=0.5e-6)
    res = _result([comp, turb])
    assert rub_rule.contact_forces(cfg, res) == {}
    assert comp.orbit["mean_contact_force_N"] > 1.0 and comp.orbit["mean_lateral_force_N"] < 0


@pytest.mark.parametrize("factor, expect", [(0.98, False), (1.02, True)])
def test_crack_sag_against_the_friction_boundary(factor, expect):
    """A changed 2X with the centre sagged 5 um and moved to -x by just less / just more
    than its noise: a crack's sag only beyond it."""
    base = {"outside_2x": True, "change_2x": "y 0 -> 1 um", "outside_1x": False}
    d = _disc("turbine", -factor * 0.1, -5.0, baseline=base)
    found = crack.sag(DiagnosisConfig(), d)
    assert (found is not None) is expect
    if expect:
        assert found.cls == "crack" and found.confidence <= crack.SAG_CONFIDENCE
        assert any("against a rub's friction" in e for e in found.evidence)


@pytest.mark.parametrize("factor, expect", [(0.98, False), (1.02, True)])
def test_crack_sag_needs_a_2x_above_the_harmonic_threshold(factor, expect):
    base = {"outside_2x": True, "change_2x": "y 0 -> 1 um", "outside_1x": False}
    d = _disc("turbine", -1.0, -5.0, ratio_2x=factor * DiagnosisConfig().harmonic_threshold,
              baseline=base)
    assert (crack.sag(DiagnosisConfig(), d) is not None) is expect


# ---- misalignment, crack vector change, whirl onset, persistence, drift ---------------
from rotor_rub_sim.diagnosis.faults import instability, misalignment  # noqa: E402
from rotor_rub_sim.diagnosis.persistence import VerdictFilter  # noqa: E402
from rotor_rub_sim.diagnosis.results import RubDiagnosis  # noqa: E402
from rotor_rub_sim.diagnosis.transducer import check_drift  # noqa: E402

BASE_2X = {"outside_2x": True, "change_2x": "y 0 -> 0.1 um", "outside_1x": False,
           "change_1x": "inside", "excess_1x": 0.2}


def _res(rub=False):
    r = DiagnosisResult("ok", speed=300.0)
    r.rub = RubDiagnosis(rub)
    return r


@pytest.mark.parametrize("factor, expect", [(0.98, False), (1.02, True)])
def test_small_preload_misalignment_lateral_boundary(factor, expect):
    """A changed 2X, the 1X steady, the centre moved 2 um down and sideways by just
    less / just more than LATERAL_LIMIT of that: a coupling's preload only beyond it
    (along the convex point's direction it is a contact's push, or a crack's sag)."""
    d = _disc("compressor", factor * 0.5 * 2.0, -2.0, baseline=dict(BASE_2X), rf=0.9)
    found = misalignment.small_preload(DiagnosisConfig(), d, _res())
    assert (found is not None) is expect
    if expect:
        assert found.cls == "misalignment"
        assert found.confidence <= misalignment.SMALL_PRELOAD_CONFIDENCE


def test_small_preload_needs_no_rub_a_steady_1x_and_a_significant_move():
    cfg = DiagnosisConfig()
    d = _disc("compressor", 1.0, 1.0, baseline=dict(BASE_2X), rf=0.9)
    assert misalignment.small_preload(cfg, d, _res()) is not None      # lifted: towards the point
    assert misalignment.small_preload(cfg, d, _res(rub=True)) is None  # the rub lifts it
    d.baseline["outside_1x"] = True
    assert misalignment.small_preload(cfg, d, _res()) is None          # 1X changed: crack.py
    d = _disc("compressor", 0.098, 0.0, noise=0.1, baseline=dict(BASE_2X), rf=0.9)
    assert misalignment.small_preload(cfg, d, _res()) is None          # within its noise
    d = _disc("compressor", 0.102, 0.0, noise=0.1, baseline=dict(BASE_2X), rf=0.9)
    assert misalignment.small_preload(cfg, d, _res()) is not None


def test_crack_vector_change_needs_1x_and_2x_changed_and_no_rub():
    cfg = DiagnosisConfig()
    base = dict(BASE_2X, outside_1x=True, change_1x="y 20 -> 30 um")
    d = _disc("turbine", 0.0, 3.0, baseline=base)
    found = crack.vector_change(cfg, d, _res())
    assert found.cls == "crack" and found.confidence <= crack.VECTOR_CONFIDENCE
    assert crack.vector_change(cfg, d, _res(rub=True)) is None
    d.baseline["outside_2x"] = False
    assert crack.vector_change(cfg, d, _res()) is None                 # 1X alone: unbalance


@pytest.mark.parametrize("fwd, bwd, expect", [
    (0.98 * 0.05 * 20, 0.4, False),                 # below the threshold, not circular
    (1.02 * 0.05 * 20, 0.4, True),                  # above it, forward >= 2 x backward
    (0.98 * instability.ONSET_FRACTION * 0.05 * 20, 0.0, False),
    (1.02 * instability.ONSET_FRACTION * 0.05 * 20, 0.0, True),   # circular: from 0.4 of it
    (1.02 * instability.ONSET_FRACTION * 0.05 * 20,
     1.02 * instability.ONSET_FRACTION * 0.05 * 20 / (0.98 * instability.CIRCULAR), False)])
def test_whirl_line_boundaries(fwd, bwd, expect):
    d = _disc("compressor", 0.0, 0.0, a1=20.0)
    d.subsync = {"order": 0.45, "forward": fwd, "backward": bwd}
    assert (instability.whirl_line(DiagnosisConfig(), d) is not None) is expect


def _window(f, cls):
    from rotor_rub_sim.diagnosis.faults import Finding
    f.fault = cls
    f.findings = [] if cls == "healthy" else [Finding(cls, 0.8, [cls])]
    return f


def test_persistence_changing_fault_is_raised_after_k_windows():
    """healthy, then windows of instability / rub / instability (a growing whirl): after
    k = 3 of them the verdict is the class most of them had; one odd window changes
    nothing, and k windows of one class still do as before."""
    vf = VerdictFilter()
    d = DiscDiagnosis("turbine")
    vf.update(_window(d, "healthy"), 3)
    assert d.verdict == "healthy"
    for cls in ("fluid-induced instability", "rub"):
        vf.update(_window(d, cls), 3)
        assert d.verdict == "healthy"
    vf.update(_window(d, "fluid-induced instability"), 3)
    assert d.verdict == "fluid-induced instability"
    vf.update(_window(d, "rub"), 3)                          # one odd window
    vf.update(_window(d, "fluid-induced instability"), 3)    # agrees: the odd one forgotten
    vf.update(_window(d, "rub"), 3)
    vf.update(_window(d, "rub"), 3)
    assert d.verdict == "fluid-induced instability"
    vf.update(_window(d, "rub"), 3)
    assert d.verdict == "rub"


def test_persistence_mixed_windows_wait_for_a_majority_class():
    vf = VerdictFilter()
    d = DiscDiagnosis("turbine")
    vf.update(_window(d, "healthy"), 3)
    for cls in ("crack", "misalignment", "unbalance"):
        vf.update(_window(d, cls), 3)
    assert d.verdict == "unbalance"                 # a tie of the last 3: the latest


def test_drift_threshold_default_and_boundary():
    """The default drift_threshold (0.03 of the orbit half-size over the window): an
    offset ramp just below / above it on a +-100 um orbit, 30 samples a revolution."""
    assert DiagnosisConfig().drift_threshold == 0.03
    revs, per = 120, 30
    n = revs * per
    th = 2 * np.pi * np.arange(n) / per
    marks = np.arange(revs + 1) * per
    for factor, expect in ((0.95, False), (1.05, True)):
        lp = np.stack([100e-6 * np.cos(th), 100e-6 * np.sin(th)] * 2, axis=1)
        half = 0.5 * (np.ptp(lp[:, 3]) + factor * 0.03 * 100e-6)
        lp[:, 3] += factor * 0.03 * half * np.arange(n) / n
        checks = {p: ProbeCheck(p) for p in CHANNELS}
        check_drift(DiagnosisConfig(noise_floor=1e-9), checks, CHANNELS, lp, marks)
        assert (not checks["y_turbine"].ok) is expect, (factor, checks["y_turbine"].faults)
        assert all(checks[p].ok for p in CHANNELS[:3])


def test_small_preload_not_with_a_faulty_probe_on_the_other_disc():
    """The other disc's x probe faulty: a rub there would lift this disc and add a 2X,
    unseen; no misalignment is claimed from the small preload."""
    cfg = DiagnosisConfig()
    d = _disc("compressor", 1.0, 1.0, baseline=dict(BASE_2X), rf=0.9)
    other = _disc("turbine", 0.0, 0.0)
    res = _result([d, other])
    res.rub = RubDiagnosis(False)
    assert misalignment.small_preload(cfg, d, res) is not None
    other.probes["x_turbine"].faults.append(("stuck", "probe x_turbine stuck"))
    assert misalignment.small_preload(cfg, d, res) is None


def test_crack_sag_not_beside_a_rub():
    """A rub found on the rotor moves the other disc, sideways too: no sag reading."""
    base = {"outside_2x": True, "change_2x": "y 0 -> 1 um", "outside_1x": False}
    d = _disc("turbine", -1.0, -5.0, baseline=base)
    assert crack.sag(DiagnosisConfig(), d, _res()) is not None
    assert crack.sag(DiagnosisConfig(), d, _res(rub=True)) is None


# ---- one unstable mode at both discs ---------------------------------------------------
def _mode_pair(own_order, own_fwd=0.3, own_bwd=0.0, revs=120):
    """The turbine's whirl qualifies (forward 2 um at 0.45X on 20 um 1X, circular); the
    compressor's own line (0.3 um on 20 um: far below the onset fraction) at ``own_order``."""
    comp, turb = _disc("compressor", 0.0, 0.0, a1=20.0), _disc("turbine", 0.0, 0.0, a1=20.0)
    turb.subsync = {"order": 0.45, "forward": 2.0, "backward": 0.0}
    comp.subsync = {"order": own_order, "forward": own_fwd, "backward": own_bwd}
    res = _result([comp, turb])
    res.revolutions = revs
    return comp, turb, res


@pytest.mark.parametrize("bins, expect", [(0.98, True), (1.02, False)])
def test_mode_line_order_tolerance(bins, expect):
    """The other disc's line at the same order within MODE_ORDER_BINS bins (1/revolutions
    in orders): one mode; just beyond it another line."""
    cfg = DiagnosisConfig()
    off = bins * instability.MODE_ORDER_BINS / 120
    comp, turb, res = _mode_pair(0.45 + off)
    assert instability.whirl_line(cfg, comp) is None          # too small on its own
    found = instability.assess(cfg, comp, res)
    assert (found is not None) is expect
    if expect:
        assert found.cls == "fluid-induced instability"
        assert found.confidence <= instability.MODE_CONFIDENCE
        assert "turbine" in found.evidence[0]


@pytest.mark.parametrize("bwd_factor, expect", [(0.98, True), (1.02, False)])
def test_mode_line_own_line_forward(bwd_factor, expect):
    """The disc's own line must whirl forward (forward at least twice its backward)."""
    comp, turb, res = _mode_pair(0.45, own_fwd=0.3, own_bwd=bwd_factor * 0.15)
    assert (instability.mode_line(DiagnosisConfig(), comp, res) is not None) is expect


def test_mode_line_needs_a_qualifying_whirl_on_a_sound_disc():
    cfg = DiagnosisConfig()
    comp, turb, res = _mode_pair(0.45)
    assert instability.mode_line(cfg, comp, res) is not None
    turb.probes["y_turbine"].faults.append(("stuck", "probe y_turbine stuck"))
    assert instability.mode_line(cfg, comp, res) is None      # its line is not evidence
    comp, turb, res = _mode_pair(0.45)
    turb.subsync = {"order": 0.45, "forward": 0.3, "backward": 0.0}
    assert instability.mode_line(cfg, comp, res) is None      # no disc's whirl qualifies
    comp.subsync = None
    assert instability.mode_line(cfg, comp, res) is None


# ---- a 2X whirling as a line (a fixed-direction force) against a rotating one -------------
def test_the_rig_coupling_force_has_a_backward_2x():
    """The claim line_2x rests on, from the rig's coupling force itself (both grid levels):
    its 2X force vector turns backward (at -2X)."""
    from rotor_rub_sim.core.faults.misalignment import misalignment_force
    from rotor_rub_sim.core.params import default_params
    g0 = dict(default_params()["faults"]["misalignment"])
    th = np.linspace(0.0, 2 * np.pi, 1024, endpoint=False)
    for g in (dict(g0, offset_x=5e-5, offset_y=5e-5, angle=0.02), g0):
        fx, fy = misalignment_force(g, 0.01, th)
        X, Y = (2 * np.fft.rfft(f)[2] / th.size for f in (fx, fy))   # f = Re(X e^{2i theta})
        forward, backward = abs(X + 1j * Y) / 2, abs(np.conj(X) + 1j * np.conj(Y)) / 2
        assert backward > 1e3 * forward


@pytest.mark.parametrize("rf, expect", [(0.98 * 0.25, False), (1.02 * 0.25, True), (0.5, True),
                                        (1 - 1.02 * 0.25, True), (1 - 0.98 * 0.25, False)])
def test_line_2x_boundaries(rf, expect):
    """A line: the backward share of the 2X/3X whirl from reverse_fraction (0.25) to
    1 - reverse_fraction."""
    from rotor_rub_sim.diagnosis.faults.common import line_2x
    d = _disc("compressor", 0.0, 0.0, rf=rf)
    assert line_2x(DiagnosisConfig(), d) is expect


@pytest.mark.parametrize("rf, cls", [(0.5, "crack"), (0.9, "misalignment"),
                                     (1 - 0.98 * 0.25, "misalignment"),
                                     (1 - 1.02 * 0.25, "crack")])
def test_a_lifted_centre_with_a_new_2x_crack_or_misalignment_by_its_whirl(rf, cls):
    """The centre moved up and sideways (no contact's push), a new 2X, the 1X steady, no
    rub: a line 2X is a crack's, a rotating one a coupling's; never both."""
    cfg = DiagnosisConfig()
    d = _disc("compressor", 1.3, 0.8, baseline=dict(BASE_2X), rf=rf)
    res = _result([d, _disc("turbine", 0.0, 0.0)])
    res.rub = RubDiagnosis(False)
    found = [f for f in (misalignment.assess(cfg, d, res), crack.assess(cfg, d, res)) if f]
    assert [f.cls for f in found] == [cls]
    if cls == "crack":
        assert found[0].confidence <= crack.LINE_CONFIDENCE


def test_crack_moved_line_not_along_a_push_nor_beside_a_rub_or_a_faulty_probe():
    cfg = DiagnosisConfig()
    base = dict(BASE_2X)

    def find(dx, dy, rub=False, faulty=False, noise=0.1):
        d, other = _disc("turbine", dx, dy, baseline=base, noise=noise), _disc("compressor", 0, 0)
        if faulty:
            other.probes["x_compressor"].faults.append(("stuck", "probe stuck"))
        res = _result([other, d])
        res.rub = RubDiagnosis(rub)
        return crack.moved_line(cfg, d, res)
    assert find(2.0, 1.0) is not None
    assert find(0.98 * 0.5 * 2.0, -2.0) is None       # along the push: sag / rub, not here
    assert find(1.02 * 0.5 * 2.0, -2.0) is not None
    assert find(2.0, 1.0, rub=True) is None
    assert find(2.0, 1.0, faulty=True) is None
    assert find(0.098, 0.0) is None                   # within the centre's noise
    assert find(0.102, 0.0) is not None


# ---- a growing whirl is a transient: no rub symptom from it ------------------------------
def test_whirl_growth_of_a_steady_and_a_growing_forward_whirl():
    from rotor_rub_sim.diagnosis.features import whirl_growth
    fs, w, T = 2000.0, 2 * np.pi * 45.0, 1.0
    t = np.arange(int(T * fs)) / fs
    one_x = 20.0 * np.exp(1j * 2 * np.pi * 100.0 * t)             # a 1X beside it
    for rate in (0.0, 0.5, 2.0):                                     # 1/s
        z = np.exp(rate * t) * np.exp(1j * w * t) + one_x
        g = whirl_growth(z.real, z.imag, fs, w)
        assert g == pytest.approx(math.exp(rate * T / 2), rel=2e-3)
    z = np.exp(-1j * w * t) * np.exp(2.0 * t) + np.exp(1j * w * t)  # a growing backward one
    assert whirl_growth(z.real, z.imag, fs, w) == pytest.approx(1.0, abs=2e-3)


@pytest.mark.parametrize("factor, expect", [(0.98, False), (1.02, True)])
def test_growing_whirl_limit(factor, expect):
    d = _disc("turbine", 0.0, 0.0, a1=20.0)
    d.subsync = {"order": 0.45, "forward": 2.0, "backward": 0.0,
                 "growth": factor * instability.GROWTH_LIMIT}
    assert (instability.growing(DiagnosisConfig(), d) is not None) is expect


def test_no_rub_from_a_window_with_a_growing_whirl():
    """Position (5 um down on 50 um 1X) and backward-share 2X at the compressor: a rub,
    unless a disc's whirl line grows by more than GROWTH_LIMIT over the window."""
    cfg = DiagnosisConfig()

    def assess(growth):
        comp = _disc("compressor", 0.5, -5.0, baseline=dict(BASE_2X))
        comp.harmonic_ratio, comp.backward_harmonic_ratio = 0.02, 0.01
        turb = _disc("turbine", 0.0, 0.0, a1=20.0)
        turb.subsync = {"order": 0.45, "forward": 2.0, "backward": 0.0, "growth": growth}
        res = _result([comp, turb])
        res.revolutions = 120
        return rub_rule.assess(cfg, res, {"compressor": True, "turbine": True})
    assert assess(0.98 * instability.GROWTH_LIMIT).suspected
    rub = assess(1.02 * instability.GROWTH_LIMIT)
    assert not rub.suspected and "grew" in rub.evidence[0]


def test_small_preload_takes_a_rotating_2x_below_the_harmonic_threshold():
    """A coupling's new 2X need not reach a rub's impact level (harmonic_threshold): a
    rotating 2X of 0.3 of it, outside its baseline region, with a diagonal move of the
    centre, is a misalignment; the same 2X inside its region, or whirling as a line, is
    not (and a line that small is no crack either)."""
    cfg = DiagnosisConfig()
    small = 0.3 * cfg.harmonic_threshold
    res = _result([_disc("compressor", 0.3, 0.3, ratio_2x=small, baseline=dict(BASE_2X),
                         rf=0.95), _disc("turbine", 0.0, 0.0)])
    res.rub = RubDiagnosis(False)
    d = res.discs["compressor"]
    found = misalignment.assess(cfg, d, res)
    assert found is not None and found.cls == "misalignment" and found.confidence == 0.5
    d.baseline["outside_2x"] = False
    assert misalignment.assess(cfg, d, res) is None
    d.baseline["outside_2x"], d.reverse_fraction = True, 0.5
    assert misalignment.assess(cfg, d, res) is None and crack.assess(cfg, d, res) is None


# ---- round 6: the model's friction test, a shared unbalance change ------------------------
@pytest.mark.parametrize("factor, expect", [(0.98, True), (1.02, False)])
def test_a_force_against_the_friction_takes_the_centre_shift_position_away(factor, expect):
    """Compliance 1e-6 m/N on each disc (1 N per um), 10,000 samples, 0.5 um noise: the
    lateral-force noise is 5 x 0.005 N, and the model's error MODEL_TOL of the 20 N normal
    force (round 9). The compressor pushed 20 um down (20 N normal) and moved to -x by just
    less / just more than both (in N): its force locates it; beyond them the model says no
    contact moved the centre, and the model-free centre shift (whose own noise, 0.5 um
    here, the move is inside) gives no position symptom either (a crack's sag on the
    tuning rotors was read as the push of a rub this way)."""
    cfg = DiagnosisConfig(compliance=((1e-6, 0.0), (0.0, 1e-6)), noise_floor=0.5e-6)
    noise_n = 5 * 1e6 * 0.5e-6 / math.sqrt(10_000) + rub_rule.MODEL_TOL * 20.0
    comp = _disc("compressor", -factor * noise_n, -20.0, noise=0.5)
    assert rub_rule.friction_side(comp)                   # the centre test alone passes
    res = _result([comp, _disc("turbine", 0.0, 0.0)])
    rejected = set()
    forces = rub_rule.contact_forces(cfg, res, rejected)
    assert ("compressor" in forces) is expect and ("compressor" in rejected) is (not expect)
    rub_rule.assess(cfg, res, {"compressor": True, "turbine": True})
    assert any("mean contact force at compressor" in e for e in comp.rub_evidence) is expect
    assert not any("centre of compressor" in e for e in comp.rub_evidence)


def test_without_the_model_the_centre_shift_still_gives_the_position():
    """No compliance (location_model centre_shift): the same move is a position symptom."""
    comp = _disc("compressor", -0.1 * 0.5, -20.0)
    res = _result([comp, _disc("turbine", 0.0, 0.0)])
    rub_rule.assess(DiagnosisConfig(noise_floor=0.5e-6), res, {"compressor": True,
                                                                "turbine": True})
    assert any("centre of compressor" in e for e in comp.rub_evidence)


from rotor_rub_sim.diagnosis.faults import unbalance  # noqa: E402


def _unbalance_pair(excess_here, excess_there=3.0):
    def base(excess):
        return {"outside_1x": excess > 1.0, "excess_1x": excess, "change_1x": "y 20 -> 24 um",
                "outside_2x": False, "moved": False}
    here = _disc("compressor", 0.0, 0.0, baseline=base(excess_here))
    there = _disc("turbine", 0.0, 0.0, baseline=base(excess_there))
    res = _result([here, there])
    res.rub = RubDiagnosis(False)
    return here, there, res


@pytest.mark.parametrize("factor, expect", [(0.98, False), (1.02, True)])
def test_shared_unbalance_change_boundary(factor, expect):
    """The other disc's 1X outside its region (an unbalance change there); this disc's 1X
    moved just less / just more than SHARED_EXCESS of its own region: the same change."""
    here, _, res = _unbalance_pair(factor * unbalance.SHARED_EXCESS)
    found = unbalance.assess(DiagnosisConfig(), here, res)
    assert (found is not None) is expect
    if expect:
        assert found.cls == "unbalance" and found.confidence == unbalance.SHARED_CONFIDENCE
        assert "turbine" in found.evidence[0]


def test_shared_unbalance_needs_the_other_disc_change_sound_probes_and_no_rub():
    cfg = DiagnosisConfig()
    here, there, res = _unbalance_pair(0.8, excess_there=0.9)     # nobody outside: healthy
    assert unbalance.assess(cfg, here, res) is None
    here, there, res = _unbalance_pair(0.8)
    assert unbalance.assess(cfg, here, res) is not None
    there.probes["y_turbine"].faults.append(("stuck", "probe y_turbine stuck"))
    assert unbalance.assess(cfg, here, res) is None
    here, there, res = _unbalance_pair(0.8)
    res.rub = RubDiagnosis(True, ("turbine",))
    assert unbalance.assess(cfg, here, res) is None
    here, there, res = _unbalance_pair(0.8)
    here.baseline["moved"] = True                                # a preload: not unbalance
    assert unbalance.assess(cfg, here, res) is None


def test_a_transducer_fault_is_the_verdict_at_once_and_leaves_after_k_windows():
    """One window with a faulty probe: its disc's verdict is the transducer fault at once
    (the data cannot be trusted; a confirmed rub there does not stand); back to rub only
    after k windows of rub, as any other change."""
    from rotor_rub_sim.diagnosis.persistence import IMMEDIATE
    assert IMMEDIATE == ("transducer fault",)
    vf = VerdictFilter()
    d = DiscDiagnosis("compressor")
    for _ in range(3):
        vf.update(_window(d, "rub"), 3)
    assert d.verdict == "rub"
    vf.update(_window(d, "transducer fault"), 3)
    assert d.verdict == "transducer fault" and not d.pending
    for i in range(3):
        assert d.verdict == "transducer fault"
        vf.update(_window(d, "rub"), 3)
        assert d.pending == ("" if i == 2 else f"rub? {i + 1}/3")
    assert d.verdict == "rub"


@pytest.mark.parametrize("factor, expect", [(0.98, False), (1.02, True)])
def test_shared_crack_boundary(factor, expect):
    """The turbine a crack by its sag (2X changed, centre sagged against the friction);
    the compressor's 2X changed too, just below / above harmonic_threshold, its centre
    unmoved: the shaft's crack there only above it; never with a rub on the rotor or a
    faulty probe at the cracked disc."""
    cfg = DiagnosisConfig()
    base = {"outside_2x": True, "change_2x": "y 0 -> 1 um", "outside_1x": False}
    turb = _disc("turbine", -0.5, -5.0, baseline=dict(base))
    comp = _disc("compressor", 0.0, 0.0, baseline=dict(base),
                 ratio_2x=factor * cfg.harmonic_threshold)
    res = _result([comp, turb])
    res.rub = RubDiagnosis(False)
    assert crack.own(cfg, turb, res) is not None and crack.own(cfg, comp, res) is None
    found = crack.assess(cfg, comp, res)
    assert (found is not None) is expect
    if expect:
        assert found.confidence == crack.SHARED_CONFIDENCE and "turbine" in found.evidence[0]
        res.rub = RubDiagnosis(True, ("turbine",))
        assert crack.assess(cfg, comp, res) is None
        res.rub = RubDiagnosis(False)
        turb.probes["x_turbine"].faults.append(("stuck", "probe x_turbine stuck"))
        assert crack.assess(cfg, comp, res) is None


# ---- the 2X of a contact (receptance of the rotor) ---------------------------------------
H_UNIT = 1e-6            # receptance 1 um/N on each DOF, uncoupled: 2X force (N) = 2X um


def _contact_pair(n2, x2=None, mu=0.16, a1=50.0):
    """The compressor pushed by a 10 N mean contact force (1.6 N friction: mu 0.16) with
    a 1X of ``a1`` um along y (phase 0: the top of its orbit at the keyphasor) and a 2X
    normal force ``n2`` (complex, N, at the top) whose lateral 2X is ``x2`` (default the
    friction mu n2); the turbine quiet. Receptance H_UNIT on every DOF, compliance 1 um/N."""
    comp = _disc("compressor", 10.0 * mu, -10.0, a1=a1)
    turb = _disc("turbine", 0.0, 0.0)
    x2 = mu * n2 if x2 is None else x2
    comp.vectors = {"1X": (complex(a1), complex(a1)), "2X": (x2 * H_UNIT / 1e-6,
                                                             -n2 * H_UNIT / 1e-6)}
    turb.vectors = {"1X": (complex(a1), complex(a1)), "2X": (0j, 0j)}
    res, cfg = _two_disc_window(comp, turb, dc=False)
    forces = rub_rule.contact_forces(cfg, res)
    assert set(forces) == {"compressor"}
    return cfg, res, forces


def _noise(cfg, res):
    return 5 * cfg.noise_floor * math.sqrt(2.0 / res.n_samples) / H_UNIT


@pytest.mark.parametrize("factor, expect", [(0.98, True), (1.02, False)])
def test_contact_2x_pulse_bound(factor, expect):
    """|N_2| <= 2 (mean + its limit) + noise: a force that never pulls."""
    cfg, res, forces = _contact_pair(1.0)
    mean, limit = forces["compressor"]
    n2 = factor * (rub_rule.PULSE_BOUND * (mean + limit) + _noise(cfg, res)) / (
        1.0 - rub_rule.MODEL_TOL)                     # the model's allowance: of this 2X
    cfg, res, forces = _contact_pair(complex(n2))
    ok, why = rub_rule.contact_2x(cfg, res, forces)
    assert (ok == ["compressor"]) is expect
    assert ("never pulls" in why.get("compressor", "")) is (not expect)


def test_contact_2x_any_timing_within_the_floor():
    """The 2X at any angle from the orbit's top is a contact pulse's as long as its real
    part at the top is above the floor (the timing of a contact through a rotor is not
    fixed: a rub on the tuning rotors lagged the top by 41 deg, others led it by 5-91)."""
    for deg in (-150.0, -90.0, -41.0, 0.0, 45.0, 90.0, 135.0, 180.0):
        n2 = 3.0 * np.exp(1j * math.radians(deg))
        cfg, res, forces = _contact_pair(n2)
        assert rub_rule.contact_2x(cfg, res, forces)[0] == ["compressor"], deg


@pytest.mark.parametrize("factor, expect", [(0.98, True), (1.02, False)])
def test_contact_2x_pulse_floor(factor, expect):
    """A negative N_2 at the top (a contact longer than half a turn) down to
    PULSE_FLOOR (mean + limit) - noise; the floor is 2 min(sin x / x) = -0.4345."""
    assert rub_rule.PULSE_FLOOR == pytest.approx(-0.4345, abs=1e-4)
    cfg, res, forces = _contact_pair(1.0)
    mean, limit = forces["compressor"]
    n2 = -factor * (abs(rub_rule.PULSE_FLOOR) * (mean + limit) + _noise(cfg, res)) / (
        1.0 - rub_rule.MODEL_TOL)
    cfg, res, forces = _contact_pair(complex(n2))
    ok, why = rub_rule.contact_2x(cfg, res, forces)
    assert (ok == ["compressor"]) is expect
    assert ("at the orbit's top" in why.get("compressor", "")) is (not expect)


@pytest.mark.parametrize("factor, expect", [(0.98, True), (1.02, False)])
def test_contact_2x_friction_law(factor, expect):
    """The lateral 2X is the friction (mu of the mean forces) of the normal 2X, within
    FRICTION_LAW_TOL of the normal 2X plus the noise."""
    cfg, res, forces = _contact_pair(10.0)
    n2 = 10.0
    miss = factor * (rub_rule.FRICTION_LAW_TOL * n2 + _noise(cfg, res) * math.hypot(1, 0.16)
                     + rub_rule.MODEL_TOL * n2)           # the largest 2X force: n2
    cfg, res, forces = _contact_pair(complex(n2), x2=0.16 * n2 + 1j * miss)
    ok, why = rub_rule.contact_2x(cfg, res, forces)
    assert (ok == ["compressor"]) is expect
    assert ("not the friction" in why.get("compressor", "")) is (not expect)


def test_impact_harmonics_no_contacts_are_no_rub_symptom():
    """Position (a 10 N mean force) and a line 2X (impact harmonics): a rub when the 2X
    force is a contact's (or without the receptance: the rule needs the model); no rub when
    it is not (here 40 N of 2X, above twice the mean: a crack's 2X beside its sag)."""
    for n2, receptance, expect in ((10.0, True, True), (40.0, True, False),
                                   (40.0, False, True)):
        cfg, res, _ = _contact_pair(complex(n2))
        if not receptance:
            cfg = DiagnosisConfig(compliance=cfg.compliance, noise_floor=cfg.noise_floor)
        rub = rub_rule.assess(cfg, res, {"compressor": True, "turbine": True})
        assert rub.suspected is expect, rub.evidence
        if not expect:
            assert any("no contact's" in e for e in rub.evidence)
            assert "contact_2x_N" in res.discs["compressor"].orbit


@pytest.mark.parametrize("factor, expect", [(0.98, False), (1.02, True)])
def test_crack_no_contact_2x_boundary(factor, expect):
    """A changed line 2X beside a sag of just less / just more than its noise, whose 2X
    the receptance test judged no contact's: a crack only beyond the noise; never when the
    test passed it, was not run, or with a rub on the rotor."""
    base = {"outside_2x": True, "change_2x": "y 0 -> 1 um", "outside_1x": False}
    d = _disc("turbine", 0.05, -factor * 0.1, baseline=dict(base))    # +x: friction side
    d.orbit["contact_2x_ok"] = 0.0
    res = _result([d, _disc("compressor", 0.0, 0.0)])
    res.rub = RubDiagnosis(False)
    found = crack.no_contact_2x(DiagnosisConfig(), d, res)
    assert (found is not None) is expect
    if expect:
        assert found.cls == "crack" and found.confidence <= crack.NO_CONTACT_CONFIDENCE
        assert crack.own(DiagnosisConfig(), d, res) is not None
        for ok in (1.0, None):
            if ok is None:
                del d.orbit["contact_2x_ok"]
            else:
                d.orbit["contact_2x_ok"] = ok
            assert crack.no_contact_2x(DiagnosisConfig(), d, res) is None
        d.orbit["contact_2x_ok"] = 0.0
        res.rub = RubDiagnosis(True, ("turbine",))
        assert crack.no_contact_2x(DiagnosisConfig(), d, res) is None


def test_every_disc_with_a_contact_force_needs_a_contact_2x():
    """Both discs pushed by a mean contact force (10 N each): a rub at both only if both
    2X forces are contact pulses; one 2X above twice its mean (the turbine's here) and
    the impact harmonics are no contact's (a breathing crack's 2X reaches both discs
    through its element, a coincidence at one of them is no rub)."""
    for turb_n2, expect in ((12.0, True), (30.0, False)):
        cfg, res, _ = _contact_pair(complex(12.0))
        comp, turb = res.discs["compressor"], res.discs["turbine"]
        turb.orbit["mean_x_um"], turb.orbit["mean_y_um"] = 1.6, -10.0
        turb.dc_significant = True
        turb.vectors["2X"] = (0.16 * turb_n2 + 0j, -turb_n2 + 0j)
        forces = rub_rule.contact_forces(cfg, res)
        assert set(forces) == {"compressor", "turbine"}
        ok, why = rub_rule.contact_2x(cfg, res, forces)
        assert ("compressor" in ok) and (("turbine" in ok) is expect)
        rub = rub_rule.assess(cfg, res, {"compressor": True, "turbine": True})
        assert rub.suspected is expect, rub.evidence


def test_contact_2x_takes_the_change_from_the_baseline_2x():
    """A probe runout's 2X (in the baseline band too: the shaft's, not motion) under a
    contact's 2X: the contact's 2X is the change from the band, which passes; judged on
    the whole 2X (no baseline) the runout's 30 N-equivalent breaks the pulse bound."""
    runout = (20.0 + 5.0j, -30.0 + 10.0j)                   # um, 2X of x and y
    for with_band, expect in ((True, True), (False, False)):
        cfg, res, forces = _contact_pair(complex(10.0))
        comp = res.discs["compressor"]
        comp.vectors["2X"] = tuple(v + r for v, r in zip(comp.vectors["2X"], runout))
        if with_band:
            comp.baseline = {"ref_2x": runout, "mean_um": (0.0, 0.0)}
        ok, why = rub_rule.contact_2x(cfg, res, forces)
        assert (ok == ["compressor"]) is expect, why


# ---- a contact beside a coupling's preload (round 8: rub.coupled_reading) ---------------
#: the coupling of the synthetic rotor: a unit pair force moves the compressor by +1 um and
#: the turbine by -1 um along the force, at every frequency (b = C^-1 g = (1, -1))
COUPLING = np.array([[1, 0], [0, 1], [-1, 0], [0, -1]], dtype=complex) * H_UNIT


def _coupled_pair(p=(2.0, 2.0), n=(0.0, 0.0), mu=0.16, f2=1.0, n2=(0.0, 0.0), lateral=None,
                  a1=50.0, sense=1.0):
    """A coupling's preload P (N, x and y) and contacts of mean normal force ``n`` (N) at
    the compressor and turbine (friction mu n along +x, or ``lateral`` N at the compressor
    instead), with the coupling's 2X pair force ``f2`` rotating backward (sense +1: its y
    is +i its x; -1 forward) and 2X contact forces ``n2`` (N, at the orbit's top, friction
    mu n2). Compliance and receptance 1 um/N on every DOF, coupling COUPLING."""
    tc = mu * n[0] if lateral is None else lateral
    comp = _disc("compressor", p[0] + tc, p[1] - n[0], a1=a1)
    turb = _disc("turbine", -p[0] + mu * n[1], -p[1] - n[1], a1=a1)
    fy = sense * 1j * f2
    comp.vectors = {"1X": (complex(a1), complex(a1)), "2X": (f2 + mu * n2[0], fy - n2[0])}
    turb.vectors = {"1X": (complex(a1), complex(a1)), "2X": (-f2 + mu * n2[1], -fy - n2[1])}
    res, cfg = _two_disc_window(comp, turb, coupling=lambda speed, omega: COUPLING)
    return cfg, res


#: the force limits of _coupled_pair: dc_shift_threshold x 1X (0.002 x 50 um) through the
#: 1 um/N compliance is 0.1 N at each disc, and through w = (1, 1)/sqrt(2) 0.1 N net
LIMIT = 0.1


def test_the_synthetic_coupling_limits():
    cfg, res = _coupled_pair()
    out = rub_rule.coupled_reading(cfg, res)
    assert out["net_limit"] == pytest.approx(LIMIT)
    assert out["limit"] == pytest.approx({"compressor": LIMIT, "turbine": LIMIT})
    assert out["net"] == pytest.approx(0.0, abs=1e-9)
    assert out["n2"]["compressor"] == pytest.approx(0.0, abs=1e-9)
    assert out["located"] == [] and out["sense"] == "backward"


@pytest.mark.parametrize("factor, expect", [(0.98, False), (1.02, True)])
def test_coupled_reading_needs_the_coupling_pattern(factor, expect):
    """The discs' equivalent forces in the coupling's pattern (one pulled towards its
    point, the other pushed away; or one dragged against the friction, the other with
    it) by just less / just more than their limit: the coupling is seen only beyond it."""
    size = factor * LIMIT / (1.0 - rub_rule.MODEL_TOL)   # + MODEL_TOL of the largest
    for p in ((0.0, size), (size, 0.0)):
        cfg, res = _coupled_pair(p=p, f2=0.0)
        assert (rub_rule.coupled_reading(cfg, res) is not None) is expect, p


@pytest.mark.parametrize("factor, expect", [(0.98, False), (1.02, True)])
def test_a_pull_within_the_models_error_of_a_heavy_push_is_no_coupling(factor, expect):
    """A 1 kN push at the turbine and a pull at the compressor of just less / just more
    than its limit plus MODEL_TOL of the push (the model's own error; a heavy whirl-driven
    rub on a tuning rotor left -1.3 N there): the coupling's pattern only beyond it."""
    pull = factor * (LIMIT + rub_rule.MODEL_TOL * 1000.0)
    cfg, res = _coupled_pair(p=(0.0, 0.0), n=(-pull, 1000.0), mu=0.0, f2=0.0)
    assert (rub_rule.coupled_reading(cfg, res) is not None) is expect


def test_no_coupling_reading_without_its_model_or_a_probe():
    cfg, res = _coupled_pair()
    assert rub_rule.coupled_reading(DiagnosisConfig(compliance=cfg.compliance,
                                                    receptance=cfg.receptance), res) is None
    res.discs["turbine"].probes["x_turbine"].faults.append(("stuck", "probe x_turbine stuck"))
    assert rub_rule.coupled_reading(cfg, res) is None


@pytest.mark.parametrize("factor, expect", [(0.98, False), (1.02, True)])
def test_coupled_net_push_boundary(factor, expect):
    """A coupling's preload (2 N) and a contact at the compressor whose net push
    w . a = N / sqrt(2) is just below / above its limit, with a contact's 2X there: the
    position symptom (and so the rub, with the impact harmonics) only above it; the plain
    reading alone (no coupling model) takes the coupling's push at the turbine for a
    contact's and rejects it for its lateral force against the friction."""
    nc = factor * LIMIT * math.sqrt(2.0)
    cfg, res = _coupled_pair(n=(nc, 0.0), n2=(0.2, 0.0))
    out = rub_rule.coupled_reading(cfg, res)
    assert out["net"] == pytest.approx(nc / math.sqrt(2.0))
    assert out["located"] == ["compressor"] and out["pulse_ok"]
    rub = rub_rule.assess(cfg, res, {"compressor": True, "turbine": True})
    assert rub.suspected is expect, rub.evidence
    if expect:
        assert rub.discs == ("compressor",) and rub.location_certain
        assert any("net contact force" in e for e in res.discs["compressor"].rub_evidence)
        plain = DiagnosisConfig(compliance=cfg.compliance, noise_floor=cfg.noise_floor,
                                receptance=cfg.receptance)
        cfg, res = _coupled_pair(n=(nc, 0.0), n2=(0.2, 0.0))
        assert not rub_rule.assess(plain, res, {"compressor": True, "turbine": True}).suspected


def test_a_coupling_alone_is_no_rub_whatever_its_size():
    """A coupling's preload of 20 N and 2X pair force of 10 N (backward or forward: both
    senses are tried): no net push, no contact 2X, no rub."""
    for sense in (1.0, -1.0):
        cfg, res = _coupled_pair(p=(20.0, 20.0), f2=10.0, sense=sense)
        out = rub_rule.coupled_reading(cfg, res)
        assert out["net"] == pytest.approx(0.0, abs=1e-9) and out["located"] == []
        assert out["sense"] == ("backward" if sense > 0 else "forward")
        assert not rub_rule.assess(cfg, res, {"compressor": True, "turbine": True}).suspected


@pytest.mark.parametrize("factor, expect", [(0.98, True), (1.02, False)])
def test_coupled_reading_friction_boundary(factor, expect):
    """The net lateral force of the contacts (w . l) up to LATERAL_LIMIT of the net push
    plus its limit, and down to minus the limit: beyond either, no coupling with contacts
    moves the centres so and the plain reading stands (None)."""
    nc = 5.0
    net = nc / math.sqrt(2.0)
    for bound in (rub_rule.LATERAL_LIMIT * net + LIMIT, -LIMIT):
        tc = factor * bound * math.sqrt(2.0)
        cfg, res = _coupled_pair(n=(nc, 0.0), lateral=tc)
        assert (rub_rule.coupled_reading(cfg, res) is not None) is expect, bound


@pytest.mark.parametrize("factor, expect", [(0.98, False), (1.02, True)])
def test_coupled_2x_locates_beyond_its_allowance(factor, expect):
    """Beside the coupling's rotating 2X, a disc's 2X contact force locates the rub there
    only above MODEL_TOL of the largest (1 N at the compressor here) plus force_threshold
    (and 5 sigma of the probe noise through the fit, negligible at 1 nm)."""
    cfg, res = _coupled_pair(n=(5.0, 5.0))
    allow = rub_rule.MODEL_TOL * 1.0 + cfg.force_threshold
    cfg, res = _coupled_pair(n=(5.0, 5.0), n2=(1.0, factor * allow))
    out = rub_rule.coupled_reading(cfg, res)
    assert ("turbine" in out["located"]) is expect and "compressor" in out["located"]
    rub = rub_rule.assess(cfg, res, {"compressor": True, "turbine": True})
    assert rub.suspected and (("turbine" in rub.discs) is expect)


@pytest.mark.parametrize("factor, expect", [(0.98, True), (1.02, False)])
def test_coupled_2x_pulse_bound(factor, expect):
    """The located disc's 2X contact force at most PULSE_BOUND x (the most mean force the
    statics allow it, N_max, + its limit) + its allowance: else the 2X is no contact's and
    the impact harmonics are no symptom (the net push stays one)."""
    nc = 1.0                                  # N_max at the compressor = its push, 1 N
    n2 = factor * rub_rule.PULSE_BOUND * (nc + LIMIT) / (1.0 - rub_rule.MODEL_TOL)
    cfg, res = _coupled_pair(n=(nc, 0.0), n2=(n2, 0.0))
    out = rub_rule.coupled_reading(cfg, res)
    assert out["nmax"]["compressor"] == pytest.approx(nc)
    assert out["pulse_ok"] is expect
    rub = rub_rule.assess(cfg, res, {"compressor": True, "turbine": True})
    assert rub.suspected is expect
    assert any("net contact force" in e for e in res.discs["compressor"].rub_evidence)


@pytest.mark.parametrize("factor, expect", [(0.98, False), (1.02, True)])
def test_coupling_seen_by_a_drag_no_friction_makes(factor, expect):
    """No coupling preload in the pattern's size, a contact of 5 N at the compressor
    dragged sideways by just less / just more than LATERAL_LIMIT of it (+ 5 sigma): only
    the drag no friction makes shows a coupling's P_x (the friction of the contact hides
    the pattern's sign at that disc)."""
    cfg, res = _coupled_pair(p=(0.0, 0.0), n=(5.0, 0.0), lateral=0.0)
    noise = 5 * cfg.noise_floor / 1e-6 / math.sqrt(res.n_samples)
    tc = factor * (rub_rule.LATERAL_LIMIT * 5.0 + noise)
    cfg, res = _coupled_pair(p=(0.0, 0.0), n=(5.0, 0.0), lateral=tc)
    assert (rub_rule.coupled_reading(cfg, res) is not None) is expect


@pytest.mark.parametrize("factor, expect", [(0.98, False), (1.02, True)])
def test_coupling_seen_in_x_needs_a_drag_no_friction_nor_sag_makes(factor, expect):
    """The lateral forces in the coupling's sign pattern (compressor dragged to -x, the
    turbine to +x, both beyond their limits): a coupling only when the disc dragged
    against the friction is dragged by more than LATERAL_LIMIT of its push (1 N here)
    plus its limit (a crack's sag drags it to -x by a fraction of the sag; beside a rub's
    friction at the other disc that has the pattern's signs); dragged the same way as the
    compressor, the turbine shows no pattern at all."""
    drag = factor * (rub_rule.LATERAL_LIMIT * 1.0 + LIMIT)
    for turbine_x, seen in ((0.5, expect), (-0.5, False)):
        cfg, res = _coupled_pair(p=(0.0, 0.0), n=(1.0, 0.0), lateral=-drag, f2=0.0)
        res.discs["turbine"].orbit["mean_x_um"] = turbine_x
        assert (rub_rule.coupled_reading(cfg, res) is not None) is seen, turbine_x


def test_coupled_2x_locates_one_contact_whichever_way_the_coupling_turns():
    """A 40 N contact at the compressor beside a 10 N coupling 2X turning backward or
    forward: located at the compressor only (the wrong sense would put 2 x 10 N at both
    discs)."""
    for sense in (1.0, -1.0):
        cfg, res = _coupled_pair(p=(2.0, 2.0), n=(30.0, 0.0), f2=10.0, n2=(40.0, 0.0),
                                 sense=sense)
        out = rub_rule.coupled_reading(cfg, res)
        assert out["located"] == ["compressor"], sense
        assert abs(out["n2"]["compressor"]) == pytest.approx(40.0, rel=1e-6)


def test_the_coupling_pattern_is_a_misalignment_at_the_discs_not_rubbing():
    """The coupled reading's pattern is a misalignment (confidence COUPLED_CONFIDENCE) at
    both discs of a coupling alone, at the turbine beside a rub located at the compressor,
    nowhere when the pattern is not seen (a preload of less than the limit)."""
    cfg, res = _coupled_pair(p=(2.0, 2.0))
    res.rub = rub_rule.assess(cfg, res, {"compressor": True, "turbine": True})
    for d in res.discs.values():
        found = misalignment.assess(cfg, d, res)
        assert found.cls == "misalignment"
        assert found.confidence == misalignment.COUPLED_CONFIDENCE
    cfg, res = _coupled_pair(p=(2.0, 2.0), n=(5.0, 0.0), n2=(2.0, 0.0))
    res.rub = rub_rule.assess(cfg, res, {"compressor": True, "turbine": True})
    assert res.rub.discs == ("compressor",)
    assert misalignment.coupled(res.discs["compressor"]) is None
    assert misalignment.coupled(res.discs["turbine"]).cls == "misalignment"
    cfg, res = _coupled_pair(p=(0.98 * LIMIT, 0.98 * LIMIT), f2=0.0)
    res.rub = rub_rule.assess(cfg, res, {"compressor": True, "turbine": True})
    assert all(misalignment.coupled(d) is None for d in res.discs.values())


# ---- a crack's loads explain the window (round 9: rub.crack_reading) --------------------
#: the crack of the synthetic rotor: a unit crack load in x (y) moves the compressor by
#: 0.4 um and the turbine by 1 um along x (y), at every frequency (b_e = C^-1 g_e =
#: (0.4, 1): both discs pushed the same way, as the middle element of the default rotor)
CRACK_PATTERN = np.array([0.4, 1.0])
CRACK = np.array([[0.4, 0], [0, 0.4], [1, 0], [0, 1]], dtype=complex) * H_UNIT


def _cracked_pair(sag=5.0, drag=0.5, s2=(0.2, -2.0), extra=(0.0, 0.0), extra_x=(0.0, 0.0),
                  extra_2x=(0j, 0j, 0j, 0j), crack_model=True, a1=50.0):
    """A crack's mean loads ``sag`` (y, pushing both discs away from their points) and
    ``drag`` (x) and its 2X loads ``s2`` (x, y; N) through CRACK, plus ``extra`` normal and
    ``extra_x`` lateral forces (N) at the compressor and turbine and an ``extra_2x`` 2X
    force (N at x, y of both discs). Compliance and receptance 1 um/N on every DOF."""
    a = sag * CRACK_PATTERN + np.asarray(extra)
    lat = drag * CRACK_PATTERN + np.asarray(extra_x)
    comp = _disc("compressor", lat[0], -a[0], a1=a1)
    turb = _disc("turbine", lat[1], -a[1], a1=a1)
    u2 = CRACK @ np.asarray(s2, dtype=complex) / H_UNIT + np.asarray(extra_2x)   # um
    comp.vectors = {"1X": (complex(a1), complex(a1)), "2X": (u2[0], u2[1])}
    turb.vectors = {"1X": (complex(a1), complex(a1)), "2X": (u2[2], u2[3])}
    res, cfg = _two_disc_window(
        comp, turb, crack=(lambda speed, omega: CRACK[None]) if crack_model else None)
    return cfg, res


def test_a_crack_alone_is_read_as_a_crack_not_a_rub():
    """The discs pushed 2 / 5 N in the crack's pattern with its drag and a 2X of its
    shape (impact harmonics and the position both there): without the crack receptance
    a rub at both discs; with it, the crack's: no position, no impact harmonics, no rub,
    and crack at both discs (crack.fitted)."""
    cfg, res = _cracked_pair(crack_model=False)
    assert rub_rule.assess(cfg, res, {"compressor": True, "turbine": True}).suspected
    cfg, res = _cracked_pair()
    out = rub_rule.crack_reading(cfg, res)
    assert out["element"] == 0 and out["push"] == pytest.approx(5.0 * np.linalg.norm(
        CRACK_PATTERN))
    res.rub = rub_rule.assess(cfg, res, {"compressor": True, "turbine": True})
    assert not res.rub.suspected
    assert any("a crack's" in e for e in res.rub.evidence), res.rub.evidence
    for d in res.discs.values():
        found = crack.own(cfg, d, res)
        assert found.cls == "crack" and found.confidence == crack.FIT_CONFIDENCE
        assert "shaft element 0" in found.evidence[0]


#: the limits of _cracked_pair: dc_shift_threshold x 1X (0.002 x 50 um) through the 1 um/N
#: compliance is 0.1 N across the pattern (w unit)
CRACK_LIMIT = 0.1


def _across(extra_at_compressor):
    """|w . a| of an extra normal force at the compressor (w perpendicular to the crack's
    pattern)."""
    return abs(CRACK_PATTERN[1] * extra_at_compressor) / float(np.linalg.norm(CRACK_PATTERN))


@pytest.mark.parametrize("factor, expect", [(0.98, True), (1.02, False)])
def test_crack_reading_static_boundary(factor, expect):
    """A contact's push at the compressor beside the crack's sag, across the crack's
    pattern by just less / just more than its limit plus MODEL_TOL of the largest normal
    force: the crack alone explains the centres only within it; beyond, the rub reading
    stands (here the rub, with the impact harmonics)."""
    sag = 5.0
    for sign in (1.0, -1.0):
        # the largest normal force is the turbine's, sag x 1
        bound = CRACK_LIMIT + rub_rule.MODEL_TOL * sag * CRACK_PATTERN[1]
        extra = sign * factor * bound / _across(1.0)
        cfg, res = _cracked_pair(sag=sag, extra=(extra, 0.0))
        assert (rub_rule.crack_reading(cfg, res) is not None) is expect, sign
    cfg, res = _cracked_pair(sag=sag, extra=(factor * bound / _across(1.0), 0.0))
    assert rub_rule.assess(cfg, res, {"compressor": True, "turbine": True}).suspected is (
        not expect)


@pytest.mark.parametrize("factor, expect", [(0.98, True), (1.02, False)])
def test_crack_reading_lateral_boundary(factor, expect):
    """The same across the pattern in x: a drag at the compressor beyond the crack's
    pattern by just less / just more than the limit plus MODEL_TOL of the largest lateral
    force (the turbine's drag here)."""
    drag = 0.5
    bound = CRACK_LIMIT + rub_rule.MODEL_TOL * drag * CRACK_PATTERN[1]
    cfg, res = _cracked_pair(drag=drag, extra_x=(factor * bound / _across(1.0), 0.0))
    assert (rub_rule.crack_reading(cfg, res) is not None) is expect


@pytest.mark.parametrize("factor, expect", [(0.98, True), (1.02, False)])
def test_crack_reading_2x_boundary(factor, expect):
    """A 2X force at the discs that no crack load makes (orthogonal to the crack's span:
    +1 at the compressor y, -0.4 at the turbine y, times t), beside no crack 2X: within
    MODEL_TOL of the largest 2X force plus force_threshold (the noise is negligible at
    1 nm) the crack explains it; beyond, a contact's 2X is left and the reading is None."""
    cfg, _ = _cracked_pair()
    t = factor * cfg.force_threshold / (1.0 - rub_rule.MODEL_TOL)
    cfg, res = _cracked_pair(s2=(0.0, 0.0), extra_2x=(0j, complex(t), 0j, complex(-0.4 * t)))
    assert (rub_rule.crack_reading(cfg, res) is not None) is expect


@pytest.mark.parametrize("factor, expect", [(0.98, False), (1.02, True)])
def test_crack_reading_needs_a_push_to_explain(factor, expect):
    """The crack reading is asked only when a disc's normal force is above its limit
    (0.1 N here): a sag whose turbine force is just below it is left alone (no position
    symptom anyway)."""
    cfg, res = _cracked_pair(sag=factor * CRACK_LIMIT, drag=0.0, s2=(0.0, 0.0))
    assert (rub_rule.crack_reading(cfg, res) is not None) is expect


def test_no_crack_reading_without_its_model_a_probe_or_the_2x():
    cfg, res = _cracked_pair(crack_model=False)
    assert rub_rule.crack_reading(cfg, res) is None
    cfg, res = _cracked_pair()
    del res.discs["turbine"].vectors["2X"]
    assert rub_rule.crack_reading(cfg, res) is None
    cfg, res = _cracked_pair()
    res.discs["turbine"].probes["x_turbine"].faults.append(("stuck", "probe x_turbine stuck"))
    assert rub_rule.crack_reading(cfg, res) is None


def test_a_rub_at_one_disc_is_no_crack():
    """A contact at the compressor alone (5 N, friction 0.8 N, a contact's 2X): its push
    is across every crack pattern of both discs pushed the same way; the rub stands."""
    cfg, res = _cracked_pair(sag=0.0, drag=0.0, s2=(0.0, 0.0), extra=(5.0, 0.0),
                             extra_x=(0.8, 0.0), extra_2x=(0.16 * 3 + 0j, -3 + 0j, 0j, 0j))
    assert rub_rule.crack_reading(cfg, res) is None
    rub = rub_rule.assess(cfg, res, {"compressor": True, "turbine": True})
    assert rub.suspected and rub.discs == ("compressor",)


# ---- a contact's 2X beside a crack's (round 9: rub.contact_2x_beside_crack) -------------
def _rub_beside_crack(n2=3.0, s2=(0.0, 50.0), extra_2x=(0j, 0j, 0j, 0j), crack_model=True):
    """A 5 N contact at the compressor (friction 0.8 N: mu 0.16) with a 2X normal force
    ``n2`` (N, at the top) beside a crack's 2X loads ``s2`` (N, x and y, through CRACK; no
    crack mean: the push is across its pattern, so the crack alone explains nothing) and
    an ``extra_2x`` force (N at x, y of both discs)."""
    line = np.array([0.16 * n2, -n2, 0.0, 0.0], dtype=complex)
    return _cracked_pair(sag=0.0, drag=0.0, s2=s2, extra=(5.0, 0.0), extra_x=(0.8, 0.0),
                         extra_2x=tuple(line + np.asarray(extra_2x)), crack_model=crack_model)


def test_a_rub_beside_a_cracks_2x_keeps_its_impact_harmonics():
    """The crack's 2X (20 N at the compressor) breaks the plain contact test there (above
    twice the 5 N mean): without the crack receptance the impact harmonics are no symptom
    and the rub is missed (the position alone); with it the 2X is a crack's plus a 3 N
    contact pulse at the compressor: a rub there."""
    cfg, res = _rub_beside_crack(crack_model=False)
    assert not rub_rule.assess(cfg, res, {"compressor": True, "turbine": True}).suspected
    cfg, res = _rub_beside_crack()
    assert rub_rule.crack_reading(cfg, res) is None
    forces = rub_rule.contact_forces(cfg, res)
    assert set(forces) == {"compressor"} and rub_rule.contact_2x(cfg, res, forces)[1]
    out = rub_rule.contact_2x_beside_crack(cfg, res, forces)
    assert out["element"] == 0 and out["located"] == ["compressor"]
    assert out["n2"]["compressor"] == pytest.approx(3.0)
    rub = rub_rule.assess(cfg, res, {"compressor": True, "turbine": True})
    assert rub.suspected and rub.discs == ("compressor",)
    assert any("beside a crack's 2X" in e for e in rub.evidence), rub.evidence


@pytest.mark.parametrize("factor, expect", [(0.98, False), (1.02, True)])
def test_a_contacts_2x_beside_a_crack_must_be_significant(factor, expect):
    """The contact's N_2 beside the crack's 2X just below / above MODEL_TOL of it plus
    force_threshold (noise negligible): below, the 2X is the crack's alone and the impact
    harmonics are no symptom (no rub); above, a rub."""
    cfg, _ = _rub_beside_crack()
    n2 = factor * cfg.force_threshold / (1.0 - rub_rule.MODEL_TOL)
    cfg, res = _rub_beside_crack(n2=n2)
    forces = rub_rule.contact_forces(cfg, res)
    assert (rub_rule.contact_2x_beside_crack(cfg, res, forces) is not None) is expect
    assert rub_rule.assess(cfg, res, {"compressor": True, "turbine": True}).suspected is expect


@pytest.mark.parametrize("factor, expect", [(0.98, True), (1.02, False)])
def test_a_contacts_2x_beside_a_crack_pulse_bound(factor, expect):
    """The contact's N_2 at most PULSE_BOUND x (mean + limit) + its allowance (MODEL_TOL
    of it): beyond, no contact pulse (None)."""
    cfg, res = _rub_beside_crack()
    mean, limit = rub_rule.contact_forces(cfg, res)["compressor"]
    n2 = factor * rub_rule.PULSE_BOUND * (mean + limit) / (1.0 - rub_rule.MODEL_TOL)
    cfg, res = _rub_beside_crack(n2=n2)
    forces = rub_rule.contact_forces(cfg, res)
    assert (rub_rule.contact_2x_beside_crack(cfg, res, forces) is not None) is expect


@pytest.mark.parametrize("factor, expect", [(0.98, True), (1.02, False)])
def test_a_contacts_2x_beside_a_crack_residual_boundary(factor, expect):
    """A 2X force that neither the crack's loads nor the contact's line force makes
    (t (1, 0.16, -0.4, -0.064), orthogonal to all three) of just less / just more than
    MODEL_TOL of the largest 2X force plus force_threshold: beyond it no element explains
    the 2X (None)."""
    v = np.array([1.0, 0.16, -0.4, -0.064])
    cfg, _ = _rub_beside_crack()
    t = cfg.force_threshold
    for _ in range(50):              # the largest 2X force depends a little on t
        cfg, res = _rub_beside_crack(extra_2x=tuple(t * v + 0j))
        u = np.array([*res.discs["compressor"].vectors["2X"], *res.discs["turbine"].vectors["2X"]])
        t = rub_rule.MODEL_TOL * float(np.abs(u).max()) + cfg.force_threshold
    cfg, res = _rub_beside_crack(extra_2x=tuple(factor * t * v + 0j))
    forces = rub_rule.contact_forces(cfg, res)
    assert (rub_rule.contact_2x_beside_crack(cfg, res, forces) is not None) is expect


def test_a_crack_that_explains_the_centres_leaves_no_rub_even_with_period_n():
    """A deep crack's parametric sub-harmonics (period-n, 1/2X at 5 % of 1X) beside its
    sag: without the crack receptance a rub (period-n is an anchor); with it the crack's
    loads leave no contact's mean force at either disc, so no rub whatever else is left."""
    for crack_model, expect in ((False, True), (True, False)):
        cfg, res = _cracked_pair(crack_model=crack_model)
        res.discs["compressor"].subharmonic_ratio = 0.05
        rub = rub_rule.assess(cfg, res, {"compressor": True, "turbine": True})
        assert rub.suspected is expect, rub.evidence
        if not expect:
            assert "leave no contact force" in rub.evidence[0]


@pytest.mark.parametrize("factor, expect", [(0.98, True), (1.02, False)])
def test_the_friction_test_allows_the_models_error_of_a_heavy_push(factor, expect):
    """A 1 kN push (a deep crack driving the turbine into its clearance on a tuning rotor:
    1,048 N normal, -12 N lateral) dragged to -x by just less / just more than MODEL_TOL of
    it (+ 5 sigma of the noise, negligible at 1 nm): the static compliance's own error
    makes a lateral force that small no sign of a force against the friction."""
    cfg = DiagnosisConfig(compliance=((1e-6, 0.0), (0.0, 1e-6)), noise_floor=1e-9)
    noise_n = 5 * 1e6 * 1e-9 / math.sqrt(10_000)
    lateral = factor * (rub_rule.MODEL_TOL * 1000.0 + noise_n)
    comp = _disc("compressor", -lateral, -1000.0)
    res = _result([comp, _disc("turbine", 0.0, 0.0)])
    rejected = set()
    forces = rub_rule.contact_forces(cfg, res, rejected)
    assert ("compressor" in forces) is expect and ("compressor" in rejected) is (not expect)


def _crack_pull_beside_a_contact(crack_model=True, coupling_2x=0.0, crack_2x=1.0):
    """The compressor pushed by a 5 N contact (friction 0.8 N) with a 2 N contact 2X, the
    turbine pulled 1 N towards its point (a deep crack's mean load can pull): the
    coupling's sign pattern. The 2X: a crack's loads (0.5, 3 N through CRACK) beside the
    contact's (times ``crack_2x``), plus ``coupling_2x`` N of the coupling's rotating
    pair."""
    cfg, res = _coupled_pair(p=(0.0, 0.0), n=(5.0, -1.0), mu=0.16, f2=coupling_2x,
                             n2=(2.0, 0.0))
    extra = crack_2x * CRACK @ np.array([0.5, 3.0], dtype=complex) / H_UNIT
    comp, turb = res.discs["compressor"], res.discs["turbine"]
    comp.vectors["2X"] = (comp.vectors["2X"][0] + extra[0], comp.vectors["2X"][1] + extra[1])
    turb.vectors["2X"] = (turb.vectors["2X"][0] + extra[2], turb.vectors["2X"][1] + extra[3])
    turb.orbit["mean_x_um"] = 0.0
    if crack_model:
        import dataclasses
        cfg = dataclasses.replace(cfg, crack=lambda speed, omega: CRACK[None])
    return cfg, res


def test_a_cracks_pull_beside_one_contact_is_no_coupling():
    """One disc pushed, the other pulled (the coupling's pattern) with a 2X that a crack
    and the one contact make exactly: without the crack receptance the coupled reading
    takes it (a coupling's preload); with it the crack beside the contact leaves the
    smaller 2X residual, the coupling is not read past and the plain reading locates the
    pushed disc alone. A genuine coupling (its rotating 2X, no crack 2X) is still read."""
    cfg, res = _crack_pull_beside_a_contact(crack_model=False)
    assert rub_rule.coupled_reading(cfg, res) is not None
    cfg, res = _crack_pull_beside_a_contact()
    assert rub_rule.coupled_reading(cfg, res) is None
    assert "coupled_net_force_N" not in res.discs["turbine"].orbit
    rub = rub_rule.assess(cfg, res, {"compressor": True, "turbine": True})
    assert rub.suspected and rub.discs == ("compressor",)
    import dataclasses
    cfg, res = _coupled_pair(p=(2.0, 2.0), n=(5.0, 0.0), f2=3.0, n2=(1.0, 0.0))
    cfg = dataclasses.replace(cfg, crack=lambda speed, omega: CRACK[None])
    out = rub_rule.coupled_reading(cfg, res)
    assert out is not None and out["residual_2x"] == pytest.approx(0.0, abs=1e-6)


@pytest.mark.parametrize("side", ["coupling", "crack"])
def test_coupling_or_crack_by_the_smaller_2x_residual(side):
    """The comparison has no threshold of its own: the 2X is a mixture of the crack's loads
    and the coupling's rotating pair (weights 1 - t, t); the coupled reading stands exactly
    when its fit leaves the smaller residual. Either side of the crossing (found by
    bisection on the two residuals) the decision follows it."""
    from rotor_rub_sim.diagnosis.faults.rub import _crack_and_one_contact_2x

    def residuals(t):
        cfg, res = _crack_pull_beside_a_contact(coupling_2x=0.0)
        cfg2, res2 = _crack_pull_beside_a_contact(coupling_2x=3.0, crack_2x=0.0)
        for name in ("compressor", "turbine"):            # mix the two 2X vectors
            v1, v2 = res.discs[name].vectors["2X"], res2.discs[name].vectors["2X"]
            res.discs[name].vectors["2X"] = tuple((1 - t) * a + t * b
                                                  for a, b in zip(v1, v2))
        return cfg, res
    lo, hi = 0.0, 1.0
    for _ in range(40):
        mid = 0.5 * (lo + hi)
        cfg, res = residuals(mid)
        if rub_rule.coupled_reading(cfg, res) is None:
            lo = mid
        else:
            hi = mid
    assert 0.0 < lo < 1.0
    t = lo * 0.98 if side == "crack" else min(1.0, hi * 1.02)
    cfg, res = residuals(t)
    assert (rub_rule.coupled_reading(cfg, res) is None) is (side == "crack")


# ---- a contact beside a crack's drag against the friction (round 10) --------------------
def _rub_beside_crack_drag(n2=3.0, contact_lateral=0.8, push=5.0, drag=-3.0, sag=5.0,
                           crack_model=True):
    """A contact of ``push`` N at the compressor (lateral ``contact_lateral`` N, its 2X
    normal force ``n2`` at the top, mu = lateral / push) beside a crack's mean loads
    ``sag`` (y) and ``drag`` (x, against the friction: to -x) and its 2X loads (0.5, 3 N)
    through CRACK: the drag takes both discs' pushes to the friction side's wrong side."""
    mu = contact_lateral / push if push > 0 else 0.0
    line = np.array([mu * n2, -n2, 0.0, 0.0], dtype=complex)
    return _cracked_pair(sag=sag, drag=drag, s2=(0.5, 3.0), extra=(push, 0.0),
                         extra_x=(contact_lateral, 0.0), extra_2x=tuple(line),
                         crack_model=crack_model)


def test_a_rub_beside_a_cracks_drag_against_the_friction_is_a_rub_at_its_disc():
    """The crack drags both discs to -x: the friction test takes every position away and
    the plain reading leaves the impact harmonics alone (no rub, before this round, and
    still without the crack receptance). A crack in element 0 beside a contact at the
    compressor explains the four mean forces with the contact's 5 N push and 0.8 N
    friction, and the 2X with its 3 N pulse: a rub at the compressor."""
    cfg, res = _rub_beside_crack_drag(crack_model=False)
    assert not rub_rule.assess(cfg, res, {"compressor": True, "turbine": True}).suspected
    cfg, res = _rub_beside_crack_drag()
    assert rub_rule.crack_reading(cfg, res) is None
    rejected = set()
    assert rub_rule.contact_forces(cfg, res, rejected) == {}
    assert rejected == {"compressor", "turbine"}
    out = rub_rule.crack_beside_contact(cfg, res)
    assert out["disc"] == "compressor" and out["element"] == 0
    assert out["push"] == pytest.approx(5.0) and out["lateral"] == pytest.approx(0.8)
    assert out["n2"] == pytest.approx(3.0)
    res.rub = rub = rub_rule.assess(cfg, res, {"compressor": True, "turbine": True})
    assert rub.suspected and rub.discs == ("compressor",)
    assert any("beside a breathing crack's loads" in e for e in rub.evidence), rub.evidence
    found = crack.own(cfg, res.discs["turbine"], res)       # the crack's disc: in that crack
    assert found.cls == "crack" and found.confidence == crack.BESIDE_CONTACT_CONFIDENCE
    assert crack.beside_contact(res.discs["compressor"], res) is None   # the rubbing disc


def test_a_crack_alone_dragging_against_the_friction_is_no_rub():
    """The crack's drag alone (no contact: push 0, no contact 2X): the crack reading takes
    it, and the reading beside a contact finds no push either."""
    cfg, res = _rub_beside_crack_drag(push=0.0, contact_lateral=0.0, n2=0.0)
    assert rub_rule.crack_reading(cfg, res) is not None
    assert rub_rule.crack_beside_contact(cfg, res) is None
    assert not rub_rule.assess(cfg, res, {"compressor": True, "turbine": True}).suspected


@pytest.mark.parametrize("factor, expect", [(0.98, False), (1.02, True)])
def test_a_contact_beside_a_cracks_drag_needs_a_contacts_2x(factor, expect):
    """The contact's N_2 beside the crack's 2X just below / above its allowance (MODEL_TOL
    of it) plus force_threshold (noise negligible at 1 nm): below, the 2X is the crack's
    alone and no contact is read beside it (no rub); above, a rub at the compressor."""
    cfg, _ = _rub_beside_crack_drag()
    n2 = factor * cfg.force_threshold / (1.0 - rub_rule.MODEL_TOL)
    cfg, res = _rub_beside_crack_drag(n2=n2)
    assert (rub_rule.crack_beside_contact(cfg, res) is not None) is expect
    assert rub_rule.assess(cfg, res, {"compressor": True, "turbine": True}).suspected is expect


@pytest.mark.parametrize("factor, expect", [(0.98, True), (1.02, False)])
def test_a_contact_beside_a_cracks_drag_has_a_friction(factor, expect):
    """The contact's own lateral force (after the crack's drag) at most LATERAL_LIMIT of
    its push plus its tolerance (MODEL_TOL of the push; noise negligible): just within, a
    rub; just beyond, no friction makes it and no contact is read."""
    push = 5.0
    lateral = factor * (rub_rule.LATERAL_LIMIT + rub_rule.MODEL_TOL) * push
    cfg, res = _rub_beside_crack_drag(contact_lateral=lateral, push=push)
    assert (rub_rule.crack_beside_contact(cfg, res) is not None) is expect


@pytest.mark.parametrize("factor, expect", [(0.98, False), (1.02, True)])
def test_a_contact_beside_a_cracks_drag_must_push_above_its_limit(factor, expect):
    """The contact's push beside the crack just below / above the disc's force limit
    (the non-whole-period spread, 0.1 N here; its 2X 0.3 N, a pulse's beside it): below,
    no contact is read."""
    cfg, res = _rub_beside_crack_drag(push=1.0, contact_lateral=0.16, n2=0.5)
    limit = float(rub_rule._statics(cfg, res, ("compressor", "turbine")).limit[0])
    push = factor * limit
    cfg, res = _rub_beside_crack_drag(push=push, contact_lateral=0.16 * push, n2=0.3)
    out = rub_rule.crack_beside_contact(cfg, res)
    assert (out is not None) is expect


# ---- a graze's contact pulse (round 10: rub.contact_pulses) -----------------------------
def _graze(n2=0.04, angle_deg=0.0, mu=0.16, mean=0.02, turbine_2x=0j):
    """A graze at the compressor: a mean push of ``mean`` N (below its limit, 0.1 N: the
    non-whole-period spread) and a 2X normal force ``n2`` N turned by ``angle_deg`` from
    the orbit's top (Z's angle), its lateral 2X mu x the normal; the turbine untouched but
    for a 2X force ``turbine_2x`` (N, y) that is no pulse of its own."""
    z = n2 * np.exp(1j * math.radians(angle_deg))
    comp = _disc("compressor", 0.16 * mean, -mean)
    turb = _disc("turbine", 0.0, 0.0)
    comp.vectors = {"1X": (50j, 50 + 0j), "2X": (mu * z, -z)}
    turb.vectors = {"1X": (50j, 50 + 0j), "2X": (0j, complex(turbine_2x))}
    res, cfg = _two_disc_window(comp, turb)
    return cfg, res


def test_a_graze_is_a_rub_by_its_pulse():
    """A graze at the compressor: its mean push (0.02 N) below its limit and no
    model-free position either, only the impact harmonics (before this round: no rub).
    Its 2X is a contact pulse's at the top of its orbit (0.04 N, twice the mean, friction
    0.16): a rub there. Without the rotor model, none."""
    cfg, res = _graze()
    assert rub_rule.contact_forces(cfg, res) == {}
    out = rub_rule.contact_pulses(cfg, res)
    assert set(out) == {"compressor"} and out["compressor"]["n2"] == pytest.approx(0.04)
    rub = rub_rule.assess(cfg, res, {"compressor": True, "turbine": True})
    assert rub.suspected and rub.discs == ("compressor",), rub.evidence
    assert any("a contact pulse at compressor" in e for e in rub.evidence)
    cfg = DiagnosisConfig(noise_floor=1e-9)
    assert not rub_rule.assess(cfg, res, {"compressor": True, "turbine": True}).suspected


@pytest.mark.parametrize("factor, expect", [(0.98, True), (1.02, False)])
def test_a_grazes_pulse_is_timed_at_the_orbits_top(factor, expect):
    """Z's angle just within / beyond PULSE_TIMING_DEG of the top, either side."""
    for sign in (1.0, -1.0):
        cfg, res = _graze(angle_deg=sign * factor * rub_rule.PULSE_TIMING_DEG)
        assert ("compressor" in rub_rule.contact_pulses(cfg, res)) is expect, sign
        assert rub_rule.assess(cfg, res, {"compressor": True,
                                          "turbine": True}).suspected is expect


@pytest.mark.parametrize("factor, expect", [(0.98, True), (1.02, False)])
def test_a_grazes_pulse_has_the_friction_law(factor, expect):
    """The lateral 2X mu x the normal with mu beyond LATERAL_LIMIT by just less / more
    than FRICTION_LAW_TOL plus MODEL_TOL (of the largest 2X force, the normal one here)."""
    excess = factor * (rub_rule.FRICTION_LAW_TOL + rub_rule.MODEL_TOL)
    cfg, res = _graze(mu=rub_rule.LATERAL_LIMIT + excess)
    assert ("compressor" in rub_rule.contact_pulses(cfg, res)) is expect


@pytest.mark.parametrize("factor, expect", [(0.98, True), (1.02, False)])
def test_a_grazes_pulse_is_bounded_by_its_mean(factor, expect):
    """|N_2| at most PULSE_BOUND x (mean + limit) plus its allowance (MODEL_TOL of it):
    a force that never pulls."""
    cfg, res = _graze()
    limit = float(rub_rule._statics(cfg, res, ("compressor", "turbine")).limit[0])
    n2 = factor * rub_rule.PULSE_BOUND * (0.02 + limit) / (1.0 - rub_rule.MODEL_TOL)
    cfg, res = _graze(n2=n2)
    assert ("compressor" in rub_rule.contact_pulses(cfg, res)) is expect


@pytest.mark.parametrize("factor, expect", [(0.98, False), (1.02, True)])
def test_a_grazes_pulse_must_be_significant(factor, expect):
    """With 0.5 um probe noise the graze's N_2 just below / above 5 sigma of it through
    H^-1 (1e6 N/m here) plus MODEL_TOL of the largest 2X force (its own)."""
    import dataclasses
    cfg, _ = _graze()
    cfg = dataclasses.replace(cfg, noise_floor=0.5e-6)
    noise = rub_rule.SIGNIFICANCE * 0.5e-6 * math.sqrt(2.0 / 10_000) / H_UNIT
    _, res = _graze(n2=factor * noise / (1.0 - rub_rule.MODEL_TOL))
    out = rub_rule.contact_pulses(cfg, res)
    assert ("compressor" in out) is expect and "turbine" not in out


@pytest.mark.parametrize("factor, expect", [(0.98, True), (1.02, False)])
def test_every_2x_force_at_a_disc_must_be_a_pulse(factor, expect):
    """A 2X normal force at the turbine too, at its top, with no mean push there: within
    PULSE_BOUND x its limit (plus MODEL_TOL of it) it is a graze's pulse too (a rub at
    both discs); beyond, it is no contact's, and then neither disc's 2X is read as a
    pulse (a crack's 2X reaches both discs: no rub)."""
    cfg, res = _graze()
    limit = float(rub_rule._statics(cfg, res, ("compressor", "turbine")).limit[1])
    t = factor * rub_rule.PULSE_BOUND * limit / (1.0 - rub_rule.MODEL_TOL)
    cfg, res = _graze(turbine_2x=-t)
    out = rub_rule.contact_pulses(cfg, res)
    assert (set(out) == {"compressor", "turbine"}) is expect and (out == {}) is (not expect)
    rub = rub_rule.assess(cfg, res, {"compressor": True, "turbine": True})
    assert rub.suspected is expect


# ---- a graze beside a faulty probe at the other disc (round 11) -------------------------
def _graze_beside_faulty(faulty="y_turbine", cross=0.0, **kw):
    """The graze of :func:`_graze` at the compressor with the turbine's probe ``faulty``
    (stuck) and a static compliance with the cross term ``cross`` (um/N)."""
    import dataclasses
    cfg, res = _graze(**kw)
    cfg = dataclasses.replace(cfg, compliance=((1e-6, cross * 1e-6), (cross * 1e-6, 1e-6)))
    if faulty:
        res.discs["turbine"].probes[faulty].faults.append(("stuck", f"probe {faulty} stuck"))
    return cfg, res


@pytest.mark.parametrize("faulty", ["y_turbine", "x_turbine"])
def test_a_graze_beside_a_faulty_probe_is_read_at_its_disc_alone(faulty):
    """The turbine's probe faulty: before this round no model reading at all (the forces
    and the 2X inversion need both discs) and the graze's impact harmonics alone were no
    rub. Read at the compressor alone (its own rows of the model, the turbine's forces
    taken zero), its pulse is there: a rub at the compressor, the turbine left out (its
    verdict the transducer fault); the turbine's own 2X, faulty, is not asked, whatever it
    is (a 2X that is no pulse's there would veto the pulse with sound probes)."""
    valid = {"compressor": True, "turbine": False}
    for turbine_2x in (0j, -5.0):
        cfg, res = _graze_beside_faulty(faulty, turbine_2x=turbine_2x)
        out = rub_rule.contact_pulses(cfg, res, ("compressor",))
        assert set(out) == {"compressor"} and out["compressor"]["n2"] == pytest.approx(0.04)
        assert rub_rule.contact_pulses(cfg, res, ("turbine",)) == {}    # its probe faulty
        rub = rub_rule.assess(cfg, res, valid)
        assert rub.suspected and rub.discs == ("compressor",), rub.evidence
        assert any("the other disc's probes faulty" in e for e in rub.evidence)
        assert not res.discs["turbine"].rub
    cfg, res = _graze_beside_faulty(faulty, turbine_2x=-5.0)
    res.discs["turbine"].probes[faulty].faults.clear()       # sound: the turbine's 2X vetoes
    assert not rub_rule.assess(cfg, res, {"compressor": True, "turbine": True}).suspected
    cfg, res = _graze_beside_faulty(faulty)
    cfg = DiagnosisConfig(noise_floor=1e-9)                   # without the rotor model: none
    assert not rub_rule.assess(cfg, res, valid).suspected


def test_a_graze_beside_a_faulty_probe_needs_its_impact_harmonics():
    """The sound disc's own impact harmonics must be there (the pulse is the second
    family): with its 2X whirling forward (a coupling's or crack's), no rub."""
    cfg, res = _graze_beside_faulty()
    res.discs["compressor"].reverse_fraction = 0.98 * cfg.reverse_fraction
    assert not rub_rule.assess(cfg, res, {"compressor": True, "turbine": False}).suspected


@pytest.mark.parametrize("factor, expect", [(0.98, True), (1.02, False)])
def test_a_graze_beside_a_faulty_probe_is_bounded_by_its_own_mean(factor, expect):
    """Read alone, the disc's mean push and its limit come from its own direct compliance
    (the cross term, here -0.3 um/N, left out: the other disc's force is unknown); |N_2|
    at most PULSE_BOUND x (mean + limit) plus MODEL_TOL of it."""
    cfg, res = _graze_beside_faulty(cross=-0.3)
    st = rub_rule._statics(cfg, res, ("compressor",))
    assert st.a[0] == pytest.approx(0.02)          # mean y / direct compliance (1 um/N)
    n2 = factor * rub_rule.PULSE_BOUND * (0.02 + float(st.limit[0])) / (
        1.0 - rub_rule.MODEL_TOL)
    cfg, res = _graze_beside_faulty(cross=-0.3, n2=n2)
    assert ("compressor" in rub_rule.contact_pulses(cfg, res, ("compressor",))) is expect
    assert rub_rule.assess(cfg, res, {"compressor": True,
                                      "turbine": False}).suspected is expect


@pytest.mark.parametrize("factor, expect", [(0.98, True), (1.02, False)])
def test_a_graze_beside_a_faulty_probe_does_not_pull_its_centre(factor, expect):
    """Read alone, the other disc's forces are taken zero: a mean push below -limit (the
    centre pulled from its point: the other disc's force, e.g. its own rub hidden by the
    faulty probe, bending this disc away) breaks that premise, and the pulse is not read;
    just above -limit it is (the pulse bound then counts the mean as 0). Read with both
    discs the same mean is no premise and changes nothing."""
    cfg, res = _graze_beside_faulty()
    limit = float(rub_rule._statics(cfg, res, ("compressor",)).limit[0])
    cfg, res = _graze_beside_faulty(mean=-factor * limit)
    assert ("compressor" in rub_rule.contact_pulses(cfg, res, ("compressor",))) is expect
    assert rub_rule.assess(cfg, res, {"compressor": True,
                                      "turbine": False}).suspected is expect
    cfg, res = _graze_beside_faulty(faulty=None, mean=-1.02 * limit)
    assert "compressor" in rub_rule.contact_pulses(cfg, res)


@pytest.mark.parametrize("factor, expect", [(0.98, True), (1.02, False)])
def test_a_graze_beside_a_faulty_probe_is_timed_at_the_orbits_top(factor, expect):
    """Read alone, the same timing as with both discs: Z within PULSE_TIMING_DEG."""
    cfg, res = _graze_beside_faulty(angle_deg=factor * rub_rule.PULSE_TIMING_DEG)
    assert rub_rule.assess(cfg, res, {"compressor": True,
                                      "turbine": False}).suspected is expect


# ---- a second contact beside a drag (round 11: rub.dragged_contacts) ---------------------
def _second_contact_dragged(n2t=4.0, mu_t=0.1, lateral_t=-1.0, push_t=5.0, n2c=3.0,
                            push_c=10.0):
    """A contact at the compressor located by its mean push ``push_c`` (friction 0.16) with
    its 2X pulse ``n2c`` at the top; the turbine pushed ``push_t`` N but dragged to
    ``lateral_t`` N (against the friction: another force's drag), its 2X normal force
    ``n2t`` (complex: its angle from the top) with the lateral 2X mu_t x it. Compliance
    and receptance 1 um/N on every DOF, 1 nm noise."""
    comp = _disc("compressor", 0.16 * push_c, -push_c)
    turb = _disc("turbine", lateral_t, -push_t)
    comp.vectors = {"1X": (50j, 50 + 0j), "2X": (0.16 * n2c + 0j, -n2c + 0j)}
    turb.vectors = {"1X": (50j, 50 + 0j), "2X": (mu_t * complex(n2t), -complex(n2t))}
    res, cfg = _two_disc_window(comp, turb)
    return cfg, res


def test_a_second_contact_beside_a_drag_is_located_by_its_2x():
    """The turbine's push is dragged against the friction (rejected by the friction test:
    before this round the rub was located at the compressor alone); its 2X is a contact
    pulse's beside its push: located there too."""
    cfg, res = _second_contact_dragged()
    rejected = set()
    assert set(rub_rule.contact_forces(cfg, res, rejected)) == {"compressor"}
    assert rejected == {"turbine"}
    out = rub_rule.dragged_contacts(cfg, res, {"compressor": (10.0, 0.1)}, rejected)
    assert set(out) == {"turbine"} and out["turbine"]["n2"] == pytest.approx(4.0)
    assert out["turbine"]["mu"] == pytest.approx(0.1)
    rub = rub_rule.assess(cfg, res, {"compressor": True, "turbine": True})
    assert rub.suspected and set(rub.discs) == {"compressor", "turbine"}, rub.evidence
    assert any("another force's drag" in e for e in rub.evidence)


def test_a_drag_alone_beside_a_contact_is_not_located():
    """No 2X at the turbine (the drag's disc does not rub): the rub stays at the
    compressor; and a turbine's 2X without a located contact at the other disc is not
    asked here (the compressor's push zero: no located contact to stand beside)."""
    cfg, res = _second_contact_dragged(n2t=0.0)
    rub = rub_rule.assess(cfg, res, {"compressor": True, "turbine": True})
    assert rub.discs == ("compressor",)
    cfg, res = _second_contact_dragged(push_c=0.0, n2c=0.0)
    assert rub_rule.dragged_contacts(cfg, res, {}, {"turbine"}) == {}
    assert "turbine" not in rub_rule.assess(cfg, res, {"compressor": True,
                                                       "turbine": True}).discs


def test_a_second_contact_needs_the_first_ones_2x_a_contacts():
    """The compressor's 2X no contact's (above PULSE_BOUND x its mean): the impact
    harmonics are vetoed and no second contact is read from the 2X."""
    cfg, res = _second_contact_dragged(n2c=30.0)
    rub = rub_rule.assess(cfg, res, {"compressor": True, "turbine": True})
    assert "turbine" not in rub.discs


@pytest.mark.parametrize("factor, expect", [(0.98, False), (1.02, True)])
def test_a_second_contacts_2x_must_be_significant(factor, expect):
    """N_2 just below / above MODEL_TOL of the largest 2X force (the compressor's 3 N) plus
    force_threshold (noise negligible at 1 nm)."""
    cfg, _ = _second_contact_dragged()
    n2t = factor * (rub_rule.MODEL_TOL * 3.0 + cfg.force_threshold)
    cfg, res = _second_contact_dragged(n2t=n2t)
    out = rub_rule.dragged_contacts(cfg, res, {"compressor": (10.0, 0.1)}, {"turbine"})
    assert ("turbine" in out) is expect


@pytest.mark.parametrize("factor, expect", [(0.98, True), (1.02, False)])
def test_a_second_contacts_2x_is_bounded_by_its_push(factor, expect):
    """|N_2| at most PULSE_BOUND x (push + limit) plus MODEL_TOL of it (the largest)."""
    cfg, res = _second_contact_dragged()
    limit = float(rub_rule._statics(cfg, res, ("compressor", "turbine")).limit[1])
    n2t = factor * rub_rule.PULSE_BOUND * (5.0 + limit) / (1.0 - rub_rule.MODEL_TOL)
    cfg, res = _second_contact_dragged(n2t=n2t)
    out = rub_rule.dragged_contacts(cfg, res, {"compressor": (10.0, 0.1)}, {"turbine"})
    assert ("turbine" in out) is expect


@pytest.mark.parametrize("factor, expect", [(0.98, True), (1.02, False)])
def test_a_second_contacts_2x_has_a_pulses_floor(factor, expect):
    """N_2 at the bottom of the orbit (Z real negative): at most -PULSE_FLOOR x (push +
    limit) plus MODEL_TOL of the largest 2X force (the compressor's 3 N)."""
    cfg, res = _second_contact_dragged()
    limit = float(rub_rule._statics(cfg, res, ("compressor", "turbine")).limit[1])
    x = factor * (-rub_rule.PULSE_FLOOR * (5.0 + limit) + rub_rule.MODEL_TOL * 3.0)
    cfg, res = _second_contact_dragged(n2t=-x)
    out = rub_rule.dragged_contacts(cfg, res, {"compressor": (10.0, 0.1)}, {"turbine"})
    assert ("turbine" in out) is expect


@pytest.mark.parametrize("factor, expect", [(0.98, True), (1.02, False)])
def test_a_second_contacts_2x_has_the_friction_law(factor, expect):
    """The lateral 2X mu x the normal with mu beyond LATERAL_LIMIT by just less / more
    than FRICTION_LAW_TOL plus MODEL_TOL (of the largest 2X force, the turbine's)."""
    excess = factor * (rub_rule.FRICTION_LAW_TOL + rub_rule.MODEL_TOL)
    cfg, res = _second_contact_dragged(mu_t=rub_rule.LATERAL_LIMIT + excess)
    out = rub_rule.dragged_contacts(cfg, res, {"compressor": (10.0, 0.1)}, {"turbine"})
    assert ("turbine" in out) is expect


def _second_contact_beside_crack_2x(extra=0.0, crack_model=True):
    """:func:`_second_contact_dragged`, but the turbine's 2X is a crack's: loads
    (0.4, -4) N through CRACK (the compressor gets 0.4 of them), plus an ``extra`` 2X
    normal force (N) at the turbine alone."""
    import dataclasses
    cfg, res = _second_contact_dragged(n2t=4.0, mu_t=0.1)
    u2 = CRACK @ np.array([0.4, -4.0], dtype=complex) / H_UNIT
    comp, turb = res.discs["compressor"], res.discs["turbine"]
    comp.vectors["2X"] = (0.16 * 3.0 + u2[0], -3.0 + u2[1])
    turb.vectors["2X"] = (u2[2], u2[3] - extra)
    if crack_model:
        cfg = dataclasses.replace(cfg, crack=lambda speed, omega: CRACK[None])
    return cfg, res


def test_a_second_contact_is_not_read_where_a_crack_beside_the_first_explains_the_2x():
    """The turbine's pulse-like 2X is a crack's (beside the compressor's contact): without
    the crack receptance it reads as a second contact, with it the crack's two loads
    beside the compressor's line force explain every disc's 2X and the turbine is not
    read (a deep crack's 2X at the disc it drags: tuning rotors)."""
    forces, rejected = {"compressor": (10.0, 0.1)}, {"turbine"}
    cfg, res = _second_contact_beside_crack_2x(crack_model=False)
    assert set(rub_rule.dragged_contacts(cfg, res, forces, rejected)) == {"turbine"}
    cfg, res = _second_contact_beside_crack_2x()
    assert rub_rule.crack_reading(cfg, res) is None           # the pushes are no crack's
    assert rub_rule.dragged_contacts(cfg, res, forces, rejected) == {}
    assert rub_rule.assess(cfg, res, {"compressor": True, "turbine": True}).discs == (
        "compressor",)


def test_a_second_contact_beside_a_crack_needs_a_2x_the_crack_leaves():
    """A 2X normal force at the turbine alone on top of the crack's: the crack and the
    first contact explain it up to their residual allowance (found by bisection, between
    0 and 4 N: the crack's loads take most of a turbine force, the first contact's line
    the rest but for its friction); just beyond it a second contact is read, just within
    not, and there it is the crack's explanation that keeps it out (without the crack
    receptance it is read)."""
    forces, rejected = {"compressor": (10.0, 0.1)}, {"turbine"}

    def read(extra, crack_model=True):
        cfg, res = _second_contact_beside_crack_2x(extra, crack_model)
        return bool(rub_rule.dragged_contacts(cfg, res, forces, rejected))
    lo, hi = 0.0, 4.0
    assert not read(lo) and read(hi)
    for _ in range(40):
        mid = 0.5 * (lo + hi)
        lo, hi = (lo, mid) if read(mid) else (mid, hi)
    assert 0.0 < lo < 4.0
    assert not read(0.98 * lo) and read(1.02 * hi)
    assert read(0.98 * lo, crack_model=False)


@pytest.mark.parametrize("factor, expect", [(0.98, False), (1.02, True)])
def test_a_second_contacts_push_is_above_the_first_ones_model_error(factor, expect):
    """The dragged disc's push just below / above its limit plus MODEL_TOL of the larger
    push (the compressor's 10 N): within it, the push may be the compliance's error on the
    other disc's, and no second contact is read."""
    cfg, res = _second_contact_dragged()
    limit = float(rub_rule._statics(cfg, res, ("compressor", "turbine")).limit[1])
    push = factor * (limit + rub_rule.MODEL_TOL * 10.0)
    cfg, res = _second_contact_dragged(push_t=push, n2t=push)
    out = rub_rule.dragged_contacts(cfg, res, {"compressor": (10.0, 0.1)}, {"turbine"})
    assert ("turbine" in out) is expect


@pytest.mark.parametrize("lift, expect", [(0.5, False), (-0.5, True)])
def test_a_second_contacts_centre_is_pushed_away_from_its_point(lift, expect):
    """A cross compliance (-0.5 um/N) makes the turbine's mean force 6-7 N whether its
    centre is lifted 0.5 um (the lever of the compressor's push) or pushed 0.5 um down:
    lifted, no second contact is read; pushed, it is. Not significant, neither."""
    import dataclasses

    def case(significant=True):
        cfg, res = _second_contact_dragged()
        cfg = dataclasses.replace(cfg, compliance=((1e-6, -0.5e-6), (-0.5e-6, 1e-6)))
        turb = res.discs["turbine"]
        turb.orbit["mean_y_um"] = lift
        turb.dc_significant = significant
        rejected = set()
        forces = rub_rule.contact_forces(cfg, res, rejected)
        assert set(forces) == {"compressor"} and rejected == {"turbine"}
        return rub_rule.dragged_contacts(cfg, res, forces, rejected)
    assert ("turbine" in case()) is expect
    assert case(significant=False) == {}


# ---- a new 2X beside the band's (round 11: rub.changed_2x) -------------------------------
RUNOUT_2X = (1.0 + 0.5j, -0.5 + 1.0j)       # the band's 2X (um, x and y): a probe runout


def _beside_runout(dx, dy, a1=50.0, noise_floor=1e-9):
    """A disc whose 2X is the band's (RUNOUT_2X, inside its acceptance region) plus a
    change (dx, dy) um; 1X ``a1`` um."""
    import dataclasses
    d = _disc("compressor", 0.0, 0.0, a1=a1,
              baseline={"ref_2x": RUNOUT_2X, "outside_2x": False})
    d.vectors = {"1X": (1j * a1, a1 + 0j), "2X": (RUNOUT_2X[0] + dx, RUNOUT_2X[1] + dy)}
    cfg = dataclasses.replace(DiagnosisConfig(), noise_floor=noise_floor)
    return cfg, d


@pytest.mark.parametrize("factor, expect", [(0.98, False), (1.02, True)])
def test_a_new_2x_beside_the_bands_is_above_the_harmonic_threshold(factor, expect):
    """A line change along y (backward share 0.5) of just below / above
    harmonic_threshold x 1X; noise negligible at 1 nm."""
    cfg, d = _beside_runout(0j, factor * cfg_threshold() * 50.0)
    out = rub_rule.changed_2x(cfg, d, 10_000)
    assert (out is not None) is expect
    if expect:
        assert out[0] == pytest.approx(factor * cfg_threshold()) and out[1] == pytest.approx(0.5)


def cfg_threshold():
    return DiagnosisConfig().harmonic_threshold


@pytest.mark.parametrize("factor, expect", [(0.98, False), (1.02, True)])
def test_a_new_2x_beside_the_bands_is_outside_both_estimates_noise(factor, expect):
    """0.5 um probe noise: the change of the y probe just below / above 5 sigma x sqrt 2
    of sigma sqrt(2 / n) (the window's and the band's estimates), 1X 10 um (the change
    well above harmonic_threshold of it)."""
    noise = rub_rule.SIGNIFICANCE * math.sqrt(2.0) * 0.5e-6 * math.sqrt(2.0 / 10_000) * 1e6
    cfg, d = _beside_runout(0j, factor * noise, a1=10.0, noise_floor=0.5e-6)
    assert (rub_rule.changed_2x(cfg, d, 10_000) is not None) is expect


@pytest.mark.parametrize("factor, expect", [(0.98, False), (1.02, True)])
def test_a_new_2x_beside_the_bands_whirls_as_a_line(factor, expect):
    """A change of forward part f and backward part b (x = f + b, y = -i f + i b) whose
    backward share b / (f + b) is just below / above reverse_fraction: a coupling's or a
    crack's rotating 2X is mostly forward, a contact's line half backward."""
    share = factor * DiagnosisConfig().reverse_fraction
    f, b = 1.0 - share, share
    cfg, d = _beside_runout(f + b + 0j, -1j * f + 1j * b)
    out = rub_rule.changed_2x(cfg, d, 10_000)
    assert (out is not None) is expect
    if expect:
        assert out[1] == pytest.approx(share)


def test_a_graze_beside_a_runout_is_a_rub_by_its_2x_change_and_its_pulse():
    """The graze of :func:`_graze` on top of a runout's 2X that its band already has (the
    2X inside the band's acceptance region): before this round no impact harmonics, no
    rub; the change from the band's 2X is the impact harmonics, its pulse the position.
    The runout alone (no change): no rub. (N_2 0.1 N: 0.1 um of 2X, 0.002 of the 1X.)"""
    cfg, res = _graze(n2=0.1)
    for d in res.discs.values():
        d.baseline = {"ref_2x": RUNOUT_2X, "outside_2x": False}
        d.vectors["2X"] = (d.vectors["2X"][0] + RUNOUT_2X[0], d.vectors["2X"][1] + RUNOUT_2X[1])
    comp = res.discs["compressor"]
    assert "impact harmonics" in rub_rule.symptoms(cfg, comp, res)
    rub = rub_rule.assess(cfg, res, {"compressor": True, "turbine": True})
    assert rub.suspected and rub.discs == ("compressor",), rub.evidence
    assert any("changed from the baseline's" in e for e in rub.evidence)
    for d in res.discs.values():
        d.vectors["2X"] = RUNOUT_2X
    assert "impact harmonics" not in rub_rule.symptoms(cfg, comp, res)
    assert not rub_rule.assess(cfg, res, {"compressor": True, "turbine": True}).suspected
