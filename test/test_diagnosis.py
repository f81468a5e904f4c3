"""The diagnosis engine (rotor_rub_sim.diagnosis.engine) without ROS.

References: the core Simulator's probe blocks and contact flags (ground truth),
the frequency-domain linear steady state (1X amplitude and phase without rub),
and the shared classifier on the core's exact Poincaré points (motion type).
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from rotor_rub_sim.signals.classify import ClassifierConfig, classify
from rotor_rub_sim.diagnosis.engine import DISCS, DiagnosisConfig, DiagnosisEngine, feed_block
from rotor_rub_sim.core import frequency
from rotor_rub_sim.core.params import apply_overrides, table1_params
from rotor_rub_sim.core.simulator import Simulator, concat_blocks
from rotor_rub_sim.wire import messages as msgs
from rotor_rub_sim.wire.frames import ProbeNoise

FS = 10_000.0
WINDOW = 48                      # revolutions (multiple of 2 and 3 for the 1/2X, 1/3X fits)
NO_RUB = {"contact.convex_points.0.clearance": 1e-3, "contact.convex_points.1.clearance": 1e-3}
COMPRESSOR_ONLY = {"contact.convex_points.1.enabled": False}
# one evaluation per test (persistence_windows 1): the persistence has its own tests
CONFIG = DiagnosisConfig(window_revolutions=WINDOW, min_revolutions=16, noise_floor=0.5e-6,
                         persistence_windows=1)


def _steady_sim(overrides: dict, speed: float, settle: int = 150) -> Simulator:
    sim = Simulator(apply_overrides(table1_params(), overrides), speed, FS)
    sim.advance(int(round(settle * 2 * math.pi / speed * FS)), record=False)
    return sim


def _blocks(sim: Simulator, revolutions: float, size: int = 100) -> list:
    n = int(math.ceil(revolutions * 2 * math.pi / sim.speed * FS / size))
    return [sim.advance(size) for _ in range(n)]


def _diagnose(blocks, noise_std: float = 0.5e-6, config: DiagnosisConfig = CONFIG, **feed):
    eng = DiagnosisEngine(config)
    noise = ProbeNoise(noise_std, seed=7)
    for b in blocks:
        feed_block(eng, b, noise, **feed)
    return eng, eng.result()


def _offline_label(sim: Simulator, blocks, disc: str) -> str:
    run = concat_blocks(blocks)
    iy, n = sim.model.disc_dofs(disc)[1], sim.model.ndof
    pts = np.stack([run.poincare_z[:, iy], run.poincare_z[:, n + iy]], axis=1)[-WINDOW:]
    return classify(pts, config=ClassifierConfig(scale=(2e-5, sim.speed * 2e-5))).label


@pytest.fixture(scope="module")
def compressor_rub_250():
    """Compressor-only rub at 250 rad/s: the simulator and WINDOW + 4 revolutions of blocks."""
    sim = _steady_sim(COMPRESSOR_ONLY, 250.0)
    return sim, _blocks(sim, WINDOW + 4)


# --------------------------------------------------------------------- the three reference cases

def test_no_rub_is_1T_pure_1X_matching_the_frequency_domain_steady_state():
    """Clearance 1 mm (no contact): no rub, 1T at both discs, 2X/3X/sub-harmonics at the
    noise level, circular orbit; 1X amplitude and phase lag equal the linear
    frequency-domain steady state (rotor_rub_sim.core.frequency) to 1 %, 1 deg."""
    sim = _steady_sim(NO_RUB, 250.0)
    blocks = _blocks(sim, WINDOW + 2)
    assert not concat_blocks(blocks).contact.any()
    _, res = _diagnose(blocks)
    assert res.status == "ok" and res.revolutions == WINDOW and res.sampling == "keyphasor"
    assert not res.rub.suspected and res.rub.discs == ()
    U = frequency.unbalance_response(sim.model, 250.0)
    for disc in DISCS:
        d = res.discs[disc]
        assert d.motion.label == "1T" and d.level == 0, d.message
        assert d.harmonic_ratio < 1e-3 and d.subharmonic_ratio < 1e-3
        assert d.backward_1x < 0.01 * d.forward_1x                 # isotropic supports: a circle
        assert abs(d.orbit["flattening"]) < 0.02 and abs(d.orbit["dc_shift"]) < 1e-3
        iy = sim.model.disc_dofs(disc)[1]
        assert d.orders["1X"].amplitude_y == pytest.approx(abs(U[iy]) * 1e6, rel=0.01)
        lag = (-math.degrees(np.angle(U[iy]))) % 360.0
        assert abs((d.orders["1X"].phase_y - lag + 180.0) % 360.0 - 180.0) < 1.0
        assert d.lines == []                                       # nothing non-synchronous


def test_compressor_only_rub_at_250_is_located_at_the_compressor(compressor_rub_250):
    """Point 2 disabled, 250 rad/s: the core has contact at point 1 only; the engine
    suspects a rub from the harmonics and the centre shift, locates it at the
    compressor (centre pushed away from the convex point) and not at the turbine,
    whose centre the rub lifts (WARN); motion type as offline (1T)."""
    sim, blocks = compressor_rub_250
    contact = concat_blocks(blocks).contact
    assert contact[:, 0].any() and not contact[:, 1].any()
    _, res = _diagnose(blocks)
    assert res.rub.suspected and res.rub.discs == ("compressor",) and res.rub.location_certain
    c, t = res.discs["compressor"], res.discs["turbine"]
    assert c.rub and c.level == 2 and c.rub_confidence >= 0.5, c.message
    assert not t.rub and t.level == 1 and t.rub_possible, t.message   # WARN: centre lifted
    assert c.harmonic_ratio > CONFIG.harmonic_threshold
    assert c.orbit["dc_shift"] < -CONFIG.dc_shift_threshold < 0 < t.orbit["dc_shift"]
    assert any("harmonics" in e for e in res.rub.evidence)
    for disc in DISCS:
        assert res.discs[disc].motion.label == _offline_label(sim, blocks, disc) == "1T"


def test_both_discs_rub_at_550():
    """Both convex points in contact at 550 rad/s (table1): rub at both discs, ERROR
    at both, motion types as offline."""
    sim = _steady_sim({}, 550.0)
    blocks = _blocks(sim, WINDOW + 2)
    contact = concat_blocks(blocks).contact
    assert contact[:, 0].any() and contact[:, 1].any()
    _, res = _diagnose(blocks)
    assert res.rub.suspected and set(res.rub.discs) == {"compressor", "turbine"}
    for disc in DISCS:
        d = res.discs[disc]
        assert d.rub and d.level == 2, d.message
        assert d.motion.label == _offline_label(sim, blocks, disc)
        assert d.orbit["flattening"] > 0 or disc == "turbine"     # the compressor's is flattened


def test_mean_contact_forces_from_the_static_compliance_locate_both_discs():
    """Default rotor at 550 rad/s, both points rub, but the compressor's centre is lifted
    towards its point by the turbine's rub: the centre-shift rule locates the turbine
    only; the static compliance turns the discs' mean y into the mean contact forces
    (K mean(u) = mean(f) in a steady state), equal to the core's to 1 %, and locates both.
    Without contact the estimate stays below its threshold."""
    from rotor_rub_sim.core.fe import RotorModel
    from rotor_rub_sim.core.params import default_params
    params = default_params()
    compliance = RotorModel.from_params(params).disc_y_compliance()
    np.testing.assert_allclose(compliance, compliance.T, rtol=1e-9)     # Maxwell-Betti
    window = 120
    for overrides, truth in (({}, {"compressor", "turbine"}), (NO_RUB, set())):
        sim = Simulator(apply_overrides(params, overrides), 550.0, FS)
        sim.advance(int(round(150 * 2 * math.pi / 550.0 * FS)), record=False)
        blocks = _blocks(sim, 2 * window + 2)
        run = concat_blocks(blocks)
        shift_only = DiagnosisConfig(window_revolutions=window, noise_floor=1e-9,
                                     persistence_windows=1)
        with_model = DiagnosisConfig(window_revolutions=window, noise_floor=1e-9,
                                     compliance=tuple(map(tuple, compliance)),
                                     persistence_windows=1)
        _, res0 = _diagnose(blocks, 0.0, shift_only)
        _, res = _diagnose(blocks, 0.0, with_model)
        assert set(res.rub.discs) == truth
        if not truth:
            assert not res.rub.suspected
            continue
        assert set(res0.rub.discs) == {"turbine"}      # what the centre shift alone says
        inwin = (run.t >= res.t_start) & (run.t <= res.t_end)
        for j, disc in enumerate(DISCS):
            est = res.discs[disc].orbit["mean_contact_force_N"]
            assert est == pytest.approx(run.normal[inwin, j].mean(), rel=0.01), disc
            assert res.discs[disc].level == 2 and "mean contact force" in \
                res.discs[disc].rub_evidence[0]


# --------------------------------------------------------------------- robustness


def test_nan_and_out_of_range_samples_are_flagged_interpolated_or_restart(compressor_rub_250):
    """Isolated NaN / 1 m samples are counted and interpolated (same verdict); a run of
    more than max_bad_run invalid samples restarts the window after it."""
    _, blocks = compressor_rub_250
    eng = DiagnosisEngine(CONFIG)
    for i, b in enumerate(blocks):
        probes = b.probes.copy()
        if i % 10 == 3:
            probes[17, 1] = np.nan
            probes[40, 6] = 1.0                      # 1 m: out of the probe range
            probes[41, 2:] = np.inf
        eng.add_probes(b.t, probes)
        eng.add_keyphasor(b.keyphasor)
        eng.add_speed(b.t[-1], b.speed[-1], b.theta[-1] % (2 * np.pi))
    res = eng.result()
    assert res.status == "ok" and res.rub.discs == ("compressor",)
    assert res.counters["invalid_samples"] > 0
    assert any("invalid samples interpolated" in f for f in res.flags)
    assert res.discs["compressor"].bad_samples > 0 and res.discs["compressor"].level == 2
    assert np.isnan(res.discs["turbine"].poincare_x).sum() <= 5   # points next to bad samples
    probes = blocks[-1].probes.copy()
    probes[10:30] = np.nan                          # 20 > max_bad_run = 5 in a row
    eng2 = DiagnosisEngine(CONFIG)
    for b in blocks[:-1]:
        feed_block(eng2, b)
    eng2.add_probes(blocks[-1].t, probes)
    res2 = eng2.result()
    assert res2.counters["restarts"] == 1 and res2.status == "filling"
    assert any("invalid samples in a row" in f for f in res2.flags)


def test_gap_and_late_blocks(compressor_rub_250):
    """Dropped blocks (a gap in the sample times) restart the window and say so; a late
    (already seen) block is dropped and counted; the window then refills."""
    _, blocks = compressor_rub_250
    eng = DiagnosisEngine(CONFIG)
    for i, b in enumerate(blocks):
        if i in (30, 31):                 # dropped
            continue
        feed_block(eng, b)
        if i == 40:
            feed_block(eng, blocks[20])   # late duplicate
    res = eng.result()
    assert res.counters["gaps"] == 1 and res.counters["late_blocks"] >= 1
    assert res.counters["restarts"] == 1
    assert any("gap of" in f for f in res.flags)
    assert res.t_start > blocks[31].t[-1]          # nothing from before the gap
    assert res.status == "filling" and res.revolutions < WINDOW


def test_missed_keyphasor_marks_are_filled_and_a_stop_restarts(compressor_rub_250):
    """Every 5th keyphasor mark lost: the marks are filled in, same 1X phase and verdict;
    a speed message of 0 rad/s (shaft stopped) restarts the window."""
    _, blocks = compressor_rub_250
    _, ref = _diagnose(blocks, 0.0)
    eng = DiagnosisEngine(CONFIG)
    k = 0
    for b in blocks:
        eng.add_probes(b.t, b.probes)
        for tk in b.keyphasor:
            k += 1
            if k % 5:
                eng.add_keyphasor(tk)
        eng.add_speed(b.t[-1], b.speed[-1], b.theta[-1] % (2 * np.pi), 0.0)
    res = eng.result()
    assert res.counters["missed_keyphasor_marks"] > 5 and res.sampling == "keyphasor"
    assert res.status == "ok" and res.rub.discs == ("compressor",)
    r1, s1 = ref.discs["compressor"].orders["1X"], res.discs["compressor"].orders["1X"]
    assert s1.amplitude_y == pytest.approx(r1.amplitude_y, rel=1e-6)
    eng.add_speed(blocks[-1].t[-1] + 1e-3, 0.0)
    stopped = eng.result()
    assert stopped.status == "no data" and any("not turning" in f for f in stopped.flags)


def test_clock_reset_restarts_and_refills(compressor_rub_250):
    """The source restarting (sample times jump back by more than a second) restarts the
    window instead of dropping every later block as late; the window refills."""
    _, blocks = compressor_rub_250
    eng = DiagnosisEngine(CONFIG)
    for b in blocks:
        feed_block(eng, b)
    assert blocks[-1].t[-1] - blocks[0].t[-1] > 1.0
    for b in blocks:                                  # the same run again, from its start
        feed_block(eng, b)
    res = eng.result()
    assert res.counters["restarts"] == 1 and res.counters.get("late_blocks", 0) == 0
    assert any("clock jumped back" in reason for _, reason in eng.events)
    assert res.status == "ok" and res.rub.discs == ("compressor",)


def test_no_keyphasor_falls_back_to_the_speed_topic_and_then_the_spectrum(compressor_rub_250):
    """Without keyphasor marks the shaft angle of the speed topic gives the same 1X
    amplitude and phase and the same verdict; without speed either, the strongest
    spectral line is taken as 1X (phase unreferenced). Both say so."""
    _, blocks = compressor_rub_250
    _, ref = _diagnose(blocks, 0.0)
    eng = DiagnosisEngine(CONFIG)
    eng_bare = DiagnosisEngine(CONFIG)
    for b in blocks:
        eng.add_probes(b.t, b.probes)
        eng.add_speed(b.t[-1], b.speed[-1], b.theta[-1] % (2 * np.pi), 0.0)
        eng_bare.add_probes(b.t, b.probes)
    res, bare = eng.result(), eng_bare.result()
    assert res.sampling == "speed" and any("no keyphasor" in f for f in res.flags)
    r1, s1 = ref.discs["compressor"].orders["1X"], res.discs["compressor"].orders["1X"]
    assert s1.amplitude_y == pytest.approx(r1.amplitude_y, rel=1e-3)
    assert abs(s1.phase_y - r1.phase_y) < 0.5
    assert res.rub.discs == ("compressor",) and res.discs["compressor"].motion.label == "1T"
    assert bare.sampling == "spectrum" and math.isnan(bare.discs["compressor"].orders["1X"].phase_y)
    assert bare.speed == pytest.approx(250.0, rel=2e-3)
    assert bare.rub.suspected and bare.discs["turbine"].level >= 1     # WARN: degraded sampling


def test_speed_change_restarts_the_window_without_false_alarm():
    """A no-rub run stepped from 250 to 300 rad/s: the window restarts (flagged), the
    result afterwards is at 300 rad/s, and the transient raises no rub."""
    sim = _steady_sim(NO_RUB, 250.0, settle=20)
    blocks = _blocks(sim, 20)
    sim.set_speed(300.0)
    blocks += _blocks(sim, 30)
    eng, res = _diagnose(blocks)
    assert res.counters["restarts"] >= 1
    assert any("speed change" in reason for _, reason in eng.events)
    assert any("speed change" in f for f in res.flags) and res.status == "filling"
    assert res.speed == pytest.approx(300.0, rel=1e-3)
    assert not res.rub.suspected, res.rub.evidence
    assert all(res.discs[d].motion.label == "1T" for d in DISCS)


def test_garbage_never_raises():
    """Nonsense of every kind is counted and reported, never raised; the engine still
    diagnoses good data that follows."""
    eng = DiagnosisEngine(DiagnosisConfig(window_revolutions="many", noise_floor=-1.0,
                                          speed_tolerance=float("nan")))
    assert eng.config.window_revolutions == DiagnosisConfig().window_revolutions
    assert eng.result().status == "no data"
    junk = [("t", "probes"), (None, None), ([1.0, 2.0], np.zeros((3, 8))),
            (np.arange(5.0), np.zeros((5, 3))), ([3.0, 2.0, 1.0], np.zeros((3, 8))),
            ([0.0, np.inf], np.zeros((2, 8))), ([], np.zeros((0, 8))), (np.zeros((2, 2)), 5),
            ([0.5], np.zeros((1, 8)))]
    for t, p in junk:
        eng.add_probes(t, p)
    eng.add_columns({"t": [0.0, 1e-4]})
    eng.add_columns(b"\x00\x01garbage")
    eng.add_keyphasor("soon")
    eng.add_keyphasor([np.nan, 1.0, 0.5])
    eng.add_speed(None, "fast")
    eng.add_speed(0.0, np.inf)
    eng.add_speed(0.0, -3.0)
    eng.reject("undecodable message")
    res = eng.result()
    assert res.status in ("no data", "filling")
    assert res.counters["rejected_blocks"] >= 8
    # good data afterwards is diagnosed
    sim = _steady_sim(NO_RUB, 400.0, settle=20)
    blocks = _blocks(sim, 24)
    for b in blocks:
        feed_block(eng, b)
    good = eng.result()
    assert good.status in ("ok", "filling") and good.revolutions >= 16
    assert not good.rub.suspected


def test_statuses_encode_to_diagnostics(compressor_rub_250):
    """One status per disc, hardware_id rotor_diagnosis, the documented keys, and the
    DiagnosticArray CDR round trip."""
    _, blocks = compressor_rub_250
    _, res = _diagnose(blocks)
    statuses = res.statuses("rotor_diagnosis")
    assert [s["name"] for s in statuses] == ["rotor_diagnosis: compressor",
                                             "rotor_diagnosis: turbine"]
    keys = {"speed_rad_s", "amp_1x_y_um", "phase_1x_y_deg", "amp_2x_y_um", "amp_3x_y_um",
            "amp_1_2x_y_um", "amp_1_3x_y_um", "forward_1x_um", "backward_1x_um", "motion",
            "motion_confidence", "harmonic_ratio", "subharmonic_ratio", "dc_shift",
            "flattening", "clipping", "top_dwell", "extent_top_um", "extent_bottom_um",
            "rub_suspected", "rub_at_disc", "rub_confidence", "rub_evidence", "flags",
            "sampling", "window_start_s", "window_end_s", "last_sample_s"}
    assert keys <= set(statuses[0]["values"])
    msg = msgs.decode("diagnostics", msgs.encode_diagnostics(res.stamp_ns, statuses))
    assert [st.level for st in msg.status] == [2, 1]
    assert {kv.key: kv.value for kv in msg.status[0].values}["rub_at_disc"] == "true"
    spec = res.discs["compressor"].spectrum
    stamp, cols = msgs.decode_block("spectrum_compressor",
                                    msgs.encode_block("spectrum_compressor", res.stamp_ns, spec))
    assert stamp == res.stamp_ns and cols["order"].max() <= CONFIG.spectrum_max_order


def test_one_settings_table_drives_the_config_and_the_node_parameters():
    """DiagnosisConfig's defaults and clamping and the node's parameter list come from the
    one table of schema rows (rotor_rub_sim.diagnosis.config.SETTINGS): an out-of-range
    value is forced to the row's bound, and the node declares exactly the table's rows
    but the engine-only ones (plus the node's hardware_id)."""
    from rotor_rub_sim.diagnosis.config import ENGINE_FIELDS, ENGINE_ONLY, ENGINE_SETTINGS, \
        SETTING, SETTINGS, check
    d = DiagnosisConfig()
    for s in ENGINE_SETTINGS:
        assert getattr(d, s.path) == s.default
        if s.kind != "str" and s.high is not None and s.path != "min_revolutions":
            hi = DiagnosisConfig(**{s.path: s.high * 10 + 1}).validated()
            lo = DiagnosisConfig(**{s.path: s.low - 1 - abs(s.low) * 10}).validated()
            assert getattr(hi, s.path) == s.high and getattr(lo, s.path) == s.low, s.path
            assert str(s.high * 10 + 1) in check(s, s.high * 10 + 1)
    assert set(ENGINE_FIELDS) - {"compliance", "receptance", "coupling", "crack"} == {
        s.path for s in ENGINE_SETTINGS}
    assert DiagnosisConfig(receptance=3).validated().receptance is None
    assert DiagnosisConfig(coupling=3).validated().coupling is None
    assert DiagnosisConfig(crack=3).validated().crack is None
    assert DiagnosisConfig(min_revolutions=500, window_revolutions=40).validated() \
        .min_revolutions == 40
    assert SETTING["window_revolutions"].default == 120
    assert check(SETTING["location_model"], "sideways").startswith("location_model = ")
    pytest.importorskip("rclpy")
    from rotor_rub_sim.nodes.diagnosis_node import PARAMETERS
    assert list(PARAMETERS) == [s.path for s in SETTINGS if s.path not in ENGINE_ONLY] \
        + ["hardware_id"]                                       # the node's identity


def test_evaluation_cases_are_data():
    """The evaluation's cases are plain dicts (scripts/evaluate_diagnosis.py --cases): a
    bad field is one clear error naming it (a rig_faults key outside faults.* /
    transducers.*), and one case runs to a per-disc truth and verdict."""
    from rotor_rub_sim.studies.diagnosis_eval import check_case, run_case
    from rotor_rub_sim.studies.diagnosis_report import class_summary
    for bad, word in (({"pset": "nope", "config": "both", "speed": 300}, "pset"),
                      ({"pset": "table1", "config": "both", "speed": 300, "colour": 1}, "colour"),
                      ({"pset": "table1", "config": "both", "speed": 300,
                        "rig_faults": {"misalignment": 1}}, "rig_faults"),
                      ({"pset": "table1", "config": "both", "speed": 300,
                        "engine": {"rub_symptoms": 0}}, "rub_symptoms")):
        with pytest.raises(ValueError, match=word):
            check_case(bad)
    row = run_case({"pset": "table1", "config": "compressor only", "speed": 250,
                    "noise": 5e-7, "window": WINDOW, "role": "report"})
    assert row["truth_class"] == {"compressor": "rub", "turbine": "healthy"}
    assert row["verdict_class"] == row["truth_class"] and row["role"] == "report"
    fig = class_summary([row])["figures"]
    assert fig["rub_recall"] == 1.0 and fig["transducer_recognised"] is None
