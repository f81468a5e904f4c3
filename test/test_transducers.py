"""The transducer model (core/transducers.py) against its equations, effect by effect,
the ground-truth labels (core/labels.py) and what FrameBuilder / direct recording /
simulate --out make of them."""
from __future__ import annotations

import json
import math

import numpy as np
import pytest

from rotor_rub_sim.core.labels import FaultTimeline, active_faults, labels_at
from rotor_rub_sim.core.params import ParamError, apply_overrides, default_params
from rotor_rub_sim.core.simulator import PROBE_CHANNELS, Simulator
from rotor_rub_sim.core.transducers import (PROBES, STATIONS, ProbeNoise, Transducers,
                                            default_transducers, runout_phases)

FS = 10_000.0
BASE = default_params()


def _config(**overrides) -> dict:
    """A transducers section with ``{"probes.y_turbine.failed": True, ...}`` applied."""
    return apply_overrides(BASE, {f"transducers.{k}": v for k, v in overrides.items()}
                           )["transducers"]


def _signals(n=4000, speed=300.0, seed=1):
    """Times, shaft angles and a smooth random 'true' displacement (n, 8)."""
    t = np.arange(n) / FS
    theta = speed * t
    rng = np.random.default_rng(seed)
    amp, ph = rng.uniform(1e-5, 5e-5, 8), rng.uniform(0, 2 * np.pi, 8)
    true = amp * np.cos(theta[:, None] + ph) + rng.uniform(-1e-5, 1e-5, 8)
    return t, theta, true


def _read(config, t, theta, true, noise=None, block=None):
    model = Transducers(config, FS, noise)
    if block is None:
        return model.apply(t, theta, true)
    return np.concatenate([model.apply(t[i:i + block], theta[i:i + block], true[i:i + block])
                           for i in range(0, len(t), block)])


def test_defaults_are_the_true_displacements_bit_for_bit():
    t, theta, true = _signals()
    model = Transducers(default_transducers(), FS)
    assert not model.active
    assert _read(default_transducers(), t, theta, true) is true
    # noise only, as before: the same draws as ProbeNoise on the true signal
    got = _read(default_transducers(), t, theta, true, ProbeNoise(1e-7, 5))
    assert np.array_equal(got, ProbeNoise(1e-7, 5).apply(true))


def test_mounting_angles_read_along_each_probe_axis():
    t, theta, true = _signals()
    cfg = _config(**{"stations.compressor.mounting_angles_deg": [45.0, 135.0],
                     "stations.turbine.mounting_angles_deg": [-30.0, 60.0]})
    got = _read(cfg, t, theta, true)
    x, y = true[:, 0], true[:, 1]
    np.testing.assert_allclose(got[:, 0], (x + y) / math.sqrt(2), rtol=1e-14, atol=1e-19)
    np.testing.assert_allclose(got[:, 1], (-x + y) / math.sqrt(2), rtol=1e-14, atol=1e-19)
    a, b = math.radians(-30.0), math.radians(60.0)
    np.testing.assert_allclose(got[:, 6], math.cos(a) * true[:, 6] + math.sin(a) * true[:, 7],
                               rtol=1e-14, atol=1e-19)
    np.testing.assert_allclose(got[:, 7], math.cos(b) * true[:, 6] + math.sin(b) * true[:, 7],
                               rtol=1e-14, atol=1e-19)
    assert np.array_equal(got[:, 2:6], true[:, 2:6])   # the supports keep [0, 90]: exact


def test_sensitivity_error_gap_offset_and_thermal_drift():
    t, theta, true = _signals(n=20_000)
    cfg = _config(**{"probes.x_support1.sensitivity_error": 0.05,
                     "probes.y_support2.gap_offset": 2e-4,
                     "probes.x_turbine.drift": -1e-4,
                     "probes.x_turbine.drift_time_constant": 0.5})
    got = _read(cfg, t, theta, true)
    np.testing.assert_allclose(got[:, 2], 1.05 * true[:, 2], rtol=1e-15)
    np.testing.assert_allclose(got[:, 5], true[:, 5] + 2e-4, rtol=1e-15)
    np.testing.assert_allclose(got[:, 6], true[:, 6] - 1e-4 * (1 - np.exp(-t / 0.5)),
                               rtol=0, atol=1e-18)
    unchanged = [0, 1, 3, 4, 7]
    assert np.array_equal(got[:, unchanged], true[:, unchanged])


def test_runout_is_locked_to_the_shaft_angle_with_its_harmonics_and_notch():
    """True displacement 0: each probe reads R(a - theta); one revolution's spectrum has
    exactly the configured harmonic amplitudes; the X and Y probes see the same track
    90 deg apart; the notch reaches -depth where the scratch passes the probe."""
    n = 3600
    theta = np.linspace(0, 2 * np.pi, n, endpoint=False)
    t = np.arange(n) / FS
    cfg = _config(**{"stations.compressor.runout.mechanical": [3e-6, 1e-6],
                     "stations.compressor.runout.electrical": [0.0, 0.0, 0.5e-6],
                     "seed": 4})
    got = _read(cfg, t, theta, np.zeros((n, 8)))
    spec = np.abs(np.fft.rfft(got[:, 0])) * 2 / n
    phases = runout_phases(4)[0]
    expected_2x = abs(1e-6 * np.exp(1j * phases[0, 1]))   # M_2 alone: |1e-6|
    np.testing.assert_allclose(spec[1:4], [3e-6, expected_2x, 0.5e-6], rtol=1e-9)
    assert np.all(spec[4:] < 1e-15)
    # Y probe (90 deg) at shaft angle theta + 90 deg reads what X read at theta
    q = n // 4
    np.testing.assert_allclose(got[q:, 1], got[:-q, 0], rtol=0, atol=1e-18)
    assert np.array_equal(got[:, 2:], np.zeros((n, 6)))
    # notch: -depth at theta = a - psi_n, negligible half a turn away
    cfg = _config(**{"stations.turbine.runout.notch_depth": 4e-6,
                     "stations.turbine.runout.notch_width": 0.01,
                     "stations.turbine.runout.notch_angle": 1.0})
    got = _read(cfg, t, theta, np.zeros((n, 8)))
    at = np.argmin(got[:, 6])
    assert got[at, 6] == pytest.approx(-4e-6, rel=1e-3)
    assert (0.0 - theta[at]) % (2 * np.pi) == pytest.approx(1.0, abs=2 * np.pi / n)
    assert abs(got[(at + n // 2) % n, 6]) < 1e-20


def test_noise_statistics_and_seed():
    t, theta, true = _signals(n=50_000)
    cfg = _config(**{"probes.x_compressor.sensitivity_error": 0.0,
                     "stations.support1.mounting_angles_deg": [10.0, 100.0]})
    a = _read(cfg, t, theta, true, ProbeNoise(2e-7, 9))
    b = _read(cfg, t, theta, true, ProbeNoise(2e-7, 9), block=100)
    clean = _read(cfg, t, theta, true)
    assert np.array_equal(a, b)             # seeded, and independent of the block cut
    err = a - clean
    assert np.std(err) == pytest.approx(2e-7, rel=0.02)
    assert abs(np.mean(err)) < 5 * 2e-7 / math.sqrt(err.size)


def test_quantisation_to_the_adc_step():
    t, theta, true = _signals()
    cfg = _config(quantisation_step=0.005, scale_factor=7870.0)
    got = _read(cfg, t, theta, true)
    q = 0.005 / 7870.0
    np.testing.assert_allclose(got / q, np.rint(got / q), rtol=0, atol=1e-6)
    assert np.max(np.abs(got - true)) <= q / 2 * (1 + 1e-9)
    assert len(np.unique(got[:, 0])) < len(np.unique(true[:, 0]))


def test_glitches_are_poisson_spikes_of_the_given_height():
    n, rate, amp = 200_000, 20.0, 7e-5
    t, theta, true = _signals(n=n)
    cfg = _config(**{"probes.y_compressor.glitch_rate": rate,
                     "probes.y_compressor.glitch_amplitude": amp})
    got = _read(cfg, t, theta, true, ProbeNoise(0.0, 3), block=100)
    diff = got[:, 1] - true[:, 1]
    hits = np.flatnonzero(diff)
    expected = rate * n / FS                        # 400
    assert abs(len(hits) - expected) < 4 * math.sqrt(expected)
    np.testing.assert_allclose(np.abs(diff[hits]), amp, rtol=1e-9)
    assert 0.35 < np.mean(diff[hits] > 0) < 0.65    # random sign
    others = [i for i in range(8) if i != 1]
    assert np.array_equal(got[:, others], true[:, others])
    # block cut does not matter
    assert np.array_equal(got, _read(cfg, t, theta, true, ProbeNoise(0.0, 3), block=37))


@pytest.mark.parametrize("mode", ["missing", "stuck", "zero"])
def test_dropouts(mode):
    n, rate, dur = 200_000, 2.0, 0.02
    t, theta, true = _signals(n=n)
    cfg = _config(**{"probes.x_turbine.dropout_rate": rate,
                     "probes.x_turbine.dropout_duration": dur,
                     "probes.x_turbine.dropout_mode": mode})
    got = _read(cfg, t, theta, true, ProbeNoise(0.0, 11), block=100)
    assert np.array_equal(got, _read(cfg, t, theta, true, ProbeNoise(0.0, 11), block=333),
                          equal_nan=True)
    col = got[:, 6]
    out = ~(col == true[:, 6])
    # fraction of time out: 1 - exp(-rate * dur) for Poisson starts of fixed length
    frac = 1 - math.exp(-rate * dur)
    assert out.mean() == pytest.approx(frac, rel=0.35)
    # runs of the mode's value, each at least the duration long (or cut by the end)
    edges = np.flatnonzero(np.diff(np.r_[0, out.astype(int), 0]))
    starts, ends = edges[::2], edges[1::2]
    assert len(starts) >= 3
    assert np.all((ends - starts >= round(dur * FS)) | (ends == n))
    for s0, s1 in zip(starts, ends):
        seg = col[s0:s1]
        if mode == "missing":
            assert np.all(np.isnan(seg))
        elif mode == "zero":
            assert np.all(seg == 0.0)
        else:
            assert np.all(seg == true[s0 - 1, 6])
    assert np.array_equal(np.delete(got, 6, axis=1), np.delete(true, 6, axis=1))


@pytest.mark.parametrize("mode", ["missing", "stuck", "zero"])
def test_failed_probe(mode):
    t, theta, true = _signals(n=3000)
    cfg = _config(**{"probes.y_support1.failed": True, "probes.y_support1.failure_time": 0.1234,
                     "probes.y_support1.failure_mode": mode})
    got = _read(cfg, t, theta, true, block=100)
    k = 1234
    assert np.array_equal(got[:k, 3], true[:k, 3])
    tail = got[k:, 3]
    if mode == "missing":
        assert np.all(np.isnan(tail))
    elif mode == "zero":
        assert np.all(tail == 0.0)
    else:
        assert np.all(tail == true[k - 1, 3])
    # repaired at run time: reads again
    model = Transducers(cfg, FS)
    model.apply(t[:2000], theta[:2000], true[:2000])
    model.configure(_config())
    assert np.array_equal(model.apply(t[2000:], theta[2000:], true[2000:]), true[2000:])


@pytest.mark.parametrize("frac, first", [(0.3, 1234), (0.7, 1235), (-0.3, 1234)])
def test_a_failure_between_samples_starts_at_the_nearest_sample(frac, first):
    """failure_time a fraction of a sample period off sample 1234: the reading fails from
    the sample nearest that time on (the onset is off by at most half a sample), not from
    the next sample after it."""
    t, theta, true = _signals(n=3000)
    cfg = _config(**{"probes.y_support1.failed": True,
                     "probes.y_support1.failure_time": (1234 + frac) / FS,
                     "probes.y_support1.failure_mode": "zero"})
    got = _read(cfg, t, theta, true, block=100)
    assert np.array_equal(got[:first, 3], true[:first, 3])
    assert np.all(got[first:, 3] == 0.0)


@pytest.mark.parametrize("key, value, text", [
    ("transducers.probes.x_compressor.sensitivity_error", 0.7, "must be in [-0.5, 0.5]"),
    ("transducers.probes.y_turbine.glitch_rate", -1.0, "must be in [0, 1000] 1/s"),
    ("transducers.probes.y_turbine.dropout_duration", 0.0, "must be in (0, 10] s"),
    ("transducers.probes.y_turbine.failure_mode", "nan", "must be one of"),
    ("transducers.probes.y_turbine.failed", 1, "must be a boolean"),
    ("transducers.stations.compressor.mounting_angles_deg", [45.0], "list of 2 entries"),
    ("transducers.stations.compressor.mounting_angles_deg", [45.0, 400.0],
     "must be in [-360, 360] deg"),
    ("transducers.stations.compressor.runout.mechanical", [1e-6] * 9, "1 to 8 amplitudes"),
    ("transducers.stations.turbine.runout.notch_width", 0.0, "must be in (0, pi] rad"),
    ("transducers.scale_factor", 0.0, "must be in (0, 1e+06] V/m"),
    ("transducers.seed", 2.5, "must be an integer"),
])
def test_bad_transducer_parameters_are_one_line_errors(key, value, text):
    with pytest.raises(ParamError) as exc:
        apply_overrides(BASE, {key: value})
    message = str(exc.value)
    assert message.startswith(key) and text in message and "\n" not in message, message


def test_unknown_transducer_paths_are_refused_and_sections_default():
    with pytest.raises(ParamError, match="unknown parameter path"):
        apply_overrides(BASE, {"transducers.probes.z_turbine.failed": True})
    with pytest.raises(ParamError, match="unknown parameter path"):
        apply_overrides(BASE, {"transducers.probes.x_turbine.sensitivity": 0.1})
    with pytest.raises(ParamError, match="unknown parameter path"):
        apply_overrides(BASE, {"transducers.stations.rotor.mounting_angles_deg": [0.0, 90.0]})
    assert set(default_transducers()["probes"]) == set(PROBES) == set(PROBE_CHANNELS)
    assert set(default_transducers()["stations"]) == set(STATIONS)


# ------------------------------------------------------------------------------- labels


def _kinds(labels):
    return sorted((f["kind"], f["location"]) for f in labels)


def test_labels_of_the_present_faults_and_transducer_effects():
    p = apply_overrides(BASE, {"contact.convex_points.1.enabled": False,
                               "transducers.stations.support2.runout.mechanical": [1e-6],
                               "transducers.probes.x_support1.failed": True,
                               "transducers.probes.x_support1.failure_time": 3.0})
    early, late = active_faults(p, 1.0), active_faults(p, 3.0)
    assert ("rub", "turbine") not in _kinds(early)   # point 2 faces the turbine
    assert {("unbalance", "compressor"), ("unbalance", "turbine"), ("rub", "compressor"),
            ("probe_runout", "support2")} <= set(_kinds(early))
    assert ("probe_failure", "x_support1") not in _kinds(early)
    fail = [f for f in late if f["kind"] == "probe_failure"][0]
    assert fail["onset_time"] == 3.0 and fail["parameters"] == {"mode": "missing"}
    json.dumps(late)      # plain values only


def test_timeline_onsets_and_changes():
    p = apply_overrides(BASE, {"transducers.probes.y_turbine.failed": True,
                               "transducers.probes.y_turbine.failure_time": 0.05})
    line = FaultTimeline(p)
    first = line.at(0.0099)
    assert first is not None and all(f["onset_time"] == 0.0 for f in first)
    assert line.at(0.0199) is None
    changed = [line.at(k / 100 - 1e-4) for k in range(3, 8)]
    assert [c is not None for c in changed] == [False, False, False, True, False]
    assert [f for f in changed[3] if f["kind"] == "probe_failure"][0]["onset_time"] == 0.05
    # a convex point switched on at run time starts when the change is seen
    line.set_params(apply_overrides(p, {"contact.convex_points.0.enabled": False}))
    assert ("rub", "compressor") not in _kinds(line.at(0.1))
    line.set_params(p)
    back = line.at(0.2)
    assert [f for f in back if f["kind"] == "rub" and f["location"] == "compressor"
            ][0]["onset_time"] == 0.2
    assert line.at(0.3) is None
    # a window is labelled by what was in force
    assert _kinds(labels_at(line.to_json(), 0.15)) == _kinds(labels_at(line.changes, 0.15))
    assert ("rub", "compressor") not in _kinds(labels_at(line.to_json(), 0.15))
    assert ("probe_failure", "y_turbine") not in _kinds(labels_at(line.changes, 0.03))


def test_timeline_keeps_the_onsets_of_standing_faults_when_others_start():
    """Faults that start mid-run (a misalignment at 0.03 s, the turbine's unbalance growing
    from 28.1 to 50 um at 0.05 s) are reported when they start, with those onsets, and
    leave the labels present from t = 0 (unbalance, rubs, a station's runout) starting at
    0: each label is followed by its kind and location, not by its place in the list."""
    p = apply_overrides(BASE, {"faults.misalignment.enabled": True,
                               "faults.misalignment.onset_time": 0.03,
                               "faults.unbalance_step.enabled": True,
                               "faults.unbalance_step.onset_time": 0.05,
                               "faults.unbalance_step.disc": "turbine",
                               "faults.unbalance_step.eccentricity": 5e-5,
                               "transducers.stations.support2.runout.mechanical": [1e-6]})
    line = FaultTimeline(p)
    standing = {("unbalance", "compressor"), ("unbalance", "turbine"), ("rub", "compressor"),
                ("rub", "turbine"), ("probe_runout", "support2")}
    assert set(_kinds(line.at(0.01))) == standing
    expected = {0.04: {"misalignment": 0.03}, 0.06: {"misalignment": 0.03,
                                                     "unbalance_change": 0.05}}
    for t, started in expected.items():
        labels = line.at(t)
        assert labels is not None, t               # the list changed: reported
        onsets = {(f["kind"], f["location"]): f["onset_time"] for f in labels}
        assert {k for k, _ in onsets} == {k for k, _ in standing} | set(started)
        for (kind, location), onset in onsets.items():
            assert onset == started.get(kind, 0.0), (t, kind, location)
    turbine = [f for f in line.current if f["kind"] == "unbalance"
               and f["location"] == "turbine"][0]
    assert turbine["parameters"]["eccentricity"] == 5e-5
    assert line.at(0.5) is None                      # nothing else starts


def test_timeline_follows_two_convex_points_facing_one_disc():
    """Two rub labels on one disc are two labels: the second point switched on at run
    time starts then, the first keeps its onset."""
    both = apply_overrides(BASE, {"contact.convex_points.1.disc": "compressor"})
    one = apply_overrides(both, {"contact.convex_points.1.enabled": False})
    line = FaultTimeline(one)
    first = [f for f in line.at(0.01) if f["kind"] == "rub"]
    assert [(f["location"], f["onset_time"]) for f in first] == [("compressor", 0.0)]
    line.set_params(both)
    rubs = [f for f in line.at(0.1) if f["kind"] == "rub"]
    assert sorted((f["parameters"]["convex_point"], f["onset_time"]) for f in rubs) == \
        [(0, 0.0), (1, 0.1)]


def test_timeline_point_switched_on_after_a_first_call_at_zero_starts_at_the_switch():
    """A run's labels are first asked at t = 0; a convex point enabled afterwards (its
    label's own onset_time is 0, like every rub) starts when the change is seen."""
    off = apply_overrides(BASE, {"contact.convex_points.0.enabled": False})
    line = FaultTimeline(off)
    assert ("rub", "compressor") not in _kinds(line.at(0.0))
    line.set_params(BASE)
    rub = [f for f in line.at(0.1) if f["kind"] == "rub" and f["location"] == "compressor"]
    assert [f["onset_time"] for f in rub] == [0.1]


def test_labels_at_gives_the_list_in_force_from_each_change_on():
    p = apply_overrides(BASE, {"transducers.probes.y_turbine.failed": True,
                               "transducers.probes.y_turbine.failure_time": 0.05})
    line = FaultTimeline(p)
    got = {t: line.at(t) for t in (0.01, 0.02, 0.06, 0.07)}
    assert got[0.02] is None and got[0.07] is None
    for changes in (line.changes, line.to_json()):
        assert labels_at(changes, 0.005) == []                 # before the first
        assert labels_at(changes, 0.01) == got[0.01]           # at a change: the new list
        assert labels_at(changes, 0.03) == got[0.01]
        assert labels_at(changes, 0.06) == got[0.06]
        assert labels_at(changes, 9.0) == got[0.06]
    assert ("probe_failure", "y_turbine") in _kinds(got[0.06])


# ------------------------------------------------------------------------------- outputs


def test_framebuilder_publishes_measured_true_and_latched_labels():
    from rotor_rub_sim.bag.direct import disc_positions
    from rotor_rub_sim.wire import messages as msgs
    from rotor_rub_sim.wire.frames import FrameBuilder
    p = apply_overrides(BASE, {"transducers.stations.compressor.mounting_angles_deg":
                               [45.0, 135.0],
                               "transducers.probes.y_turbine.failed": True,
                               "transducers.probes.y_turbine.failure_time": 0.015})
    sim = Simulator(p, 550.0, FS)
    fb = FrameBuilder(FS, disc_positions(sim.model), params=p)
    ref = Transducers(p["transducers"], FS)
    faults = []
    for _ in range(4):
        blk = sim.advance(100)
        out = {k: (s, d) for k, s, d in fb.messages(blk)}
        _, meas = msgs.decode_block("probes", out["probes"][1])
        _, true = msgs.decode_block("probes_true", out["probes_true"][1])
        got_true = np.column_stack([true[c] for c in PROBE_CHANNELS])
        got_meas = np.column_stack([meas[c] for c in PROBE_CHANNELS])
        assert np.array_equal(got_true, blk.probes)
        np.testing.assert_array_equal(got_meas, ref.apply(blk.t, blk.theta, blk.probes))
        if "faults" in out:
            faults.append(msgs.decode_faults(out["faults"][1]))
        raw = out["probes"][1]
        assert raw[-1] == (0 if np.isnan(got_meas).any() else 1)   # is_dense
    assert len(faults) == 2                      # at the start and at the failure
    assert ("probe_failure", "y_turbine") in _kinds(faults[1][1])
    assert faults[1][0] == int(round(0.02 * 1e9))   # the block's last sample (k = 200)


def test_direct_recording_holds_both_channels_and_the_labels(tmp_path):
    from rotor_rub_sim.bag.direct import SpeedProfile, record_run
    from rotor_rub_sim.bag.reader import read_bag
    from rotor_rub_sim.wire import messages as msgs
    p = apply_overrides(BASE, {"transducers.probes.x_compressor.gap_offset": 1e-4})
    record_run(p, tmp_path / "bag", SpeedProfile.constant(400.0, 0.1), settle_revolutions=2)
    got = {}
    for m in read_bag(tmp_path / "bag", topics=["probes", "probes_true", "faults"]):
        got.setdefault(m.topic, []).append(m)
    assert len(got["/rotor/probes"]) == len(got["/rotor/truth/probes"]) == 10
    for a, b in zip(got["/rotor/probes"], got["/rotor/truth/probes"]):
        meas, true = msgs.decode_block("probes", a.data)[1], msgs.decode_block(
            "probes_true", b.data)[1]
        np.testing.assert_allclose(meas["x_compressor"], true["x_compressor"] + 1e-4,
                                   rtol=1e-12)
        assert np.array_equal(meas["y_turbine"], true["y_turbine"])
    (faults,) = got["/rotor/truth/faults"]
    labels = msgs.decode_faults(faults.data)[1]
    gap = [f for f in labels if f["kind"] == "probe_gap_offset"][0]
    assert gap["location"] == "x_compressor" and gap["parameters"]["gap_offset"] == 1e-4


def test_simulate_out_has_measured_true_and_labels(tmp_path):
    from rotor_rub_sim.cli import main
    out = tmp_path / "run.npz"
    assert main(["simulate", "--speed", "450", "--settle", "5", "--revolutions", "5",
                 "--out", str(out), "--seed", "2", "--noise-std", "1e-7",
                 "--set", "transducers.probes.y_compressor.sensitivity_error=0.1"]) == 0
    f = np.load(out)
    np.testing.assert_allclose(f["y_compressor"], 1.1 * f["true_y_compressor"],
                               rtol=0, atol=1e-6)
    assert 0.5e-7 < np.std(f["x_compressor"] - f["true_x_compressor"]) < 2e-7
    changes = json.loads(str(f["faults"]))
    assert ("probe_sensitivity_error", "y_compressor") in _kinds(changes[0]["faults"])
    csv = tmp_path / "run.csv"
    assert main(["simulate", "--speed", "450", "--settle", "5", "--revolutions", "2",
                 "--out", str(csv)]) == 0
    assert json.loads((tmp_path / "run.faults.json").read_text())[0]["faults"]
    assert "true_x_compressor" in csv.read_text().splitlines()[0]
    assert main(["simulate", "--speed", "450", "--out", str(tmp_path / "x.npz"),
                 "--set", "transducers.probes.y_compressor.glitch_rate=-2"]) == 2


def test_analyze_reads_the_truth_and_the_labels_of_a_bag_with_a_failed_probe(tmp_path):
    from rotor_rub_sim.bag.analysis import summary_dict
    from rotor_rub_sim.bag.direct import SpeedProfile, record_run
    p = apply_overrides(BASE, {"transducers.probes.y_compressor.failed": True,
                               "transducers.probes.y_compressor.failure_time": 0.5})
    record_run(p, tmp_path / "bag", SpeedProfile.constant(550.0, 0.5), settle_revolutions=20)
    summary, run = summary_dict(tmp_path / "bag")
    assert summary["probes_topic"] == "/rotor/truth/probes"
    assert np.all(np.isfinite(run.probes))
    assert [("probe_failure", "y_compressor") in _kinds(c["faults"])
            for c in summary["faults"]] == [False, True]


def test_sweep_stores_the_faults_of_each_case(tmp_path):
    from rotor_rub_sim.studies.sweep import SweepDefinition, parse_axis, run_sweep
    d = SweepDefinition(speeds=(300.0,), axes=(parse_axis(
        "contact.convex_points.1.enabled=true,false"),), settle=5, revolutions=8,
        line_revolutions=4)
    res = run_sweep(d, BASE, tmp_path / "s.npz", workers=1, progress=False)
    cases = res.summary()["cases"]
    assert [("rub", "turbine") in _kinds(c["faults"]) for c in cases] == [True, False]
    assert res.meta["faults"]["1,0"] == cases[1]["faults"]


def test_runout_phases_cover_the_whole_turn_and_keep_their_draw():
    """Runout harmonic phases: uniform over [0, 2 pi) (over 50 seeds the largest of 3200
    draws is within 1 % of a turn of 2 pi, the smallest of 0), one independent draw per
    station, the same for the same seed."""
    from rotor_rub_sim.core.transducers import MAX_HARMONICS, runout_phases
    ph = np.stack([runout_phases(seed) for seed in range(50)])
    assert ph.shape == (50, len(STATIONS), 2, MAX_HARMONICS)
    assert ph.min() >= 0.0 and ph.max() < 2 * np.pi
    assert ph.max() > 0.99 * 2 * np.pi and ph.min() < 0.01 * 2 * np.pi
    assert np.array_equal(runout_phases(7), runout_phases(7))
    assert not np.allclose(ph[0, 0], ph[0, 1])


@pytest.mark.parametrize("mode", ["missing", "stuck"])
def test_overlapping_dropouts_by_hand(mode):
    """Dropouts of 10 samples on x_turbine starting at 5 and 12 (the second inside the
    first: one dropout 5..22), at 30 and 35 (30..45) and at 45, where 30..45 has just
    ended (a new one, 45..55, stuck at the reading of sample 44). Stuck values are the
    reading just before each dropout began (samples 4, 29 and 44)."""
    cfg = _config(**{"probes.x_turbine.dropout_rate": 1.0,
                     "probes.x_turbine.dropout_duration": 10 / FS,
                     "probes.x_turbine.dropout_mode": mode})
    model = Transducers(cfg, FS)
    i = PROBES.index("x_turbine")
    raw = np.arange(80 * len(PROBES), dtype=float).reshape(80, len(PROBES))
    out = raw.copy()
    starts = np.zeros(out.shape, bool)
    starts[[5, 12, 30, 35, 45], i] = True
    model._dropouts(out, starts, 0)
    want = raw[:, i].copy()
    for s0, s1, before in ((5, 22, 4), (30, 45, 29), (45, 55, 44)):
        want[s0:s1] = np.nan if mode == "missing" else raw[before, i]
    np.testing.assert_array_equal(out[:, i], want)
    assert np.array_equal(np.delete(out, i, axis=1), np.delete(raw, i, axis=1))


def test_dropouts_and_failures_do_not_depend_on_the_block_size():
    """A dropout running over a block boundary continues for the rest of its length, and
    a probe whose failure time comes fails even while an earlier probe's is still ahead:
    the readings are the same whatever the block size."""
    t, theta, true = _signals(n=6000)
    cfg = _config(**{"probes.x_compressor.dropout_rate": 200.0,
                     "probes.x_compressor.dropout_duration": 0.004,
                     "probes.x_compressor.dropout_mode": "zero",
                     "probes.x_support1.failed": True, "probes.x_support1.failure_time": 100.0,
                     "probes.y_turbine.failed": True, "probes.y_turbine.failure_time": 0.25,
                     "probes.y_turbine.failure_mode": "zero"})
    whole = _read(cfg, t, theta, true, noise=ProbeNoise(0.0, seed=3))
    xc = PROBES.index("x_compressor")
    assert 0.2 < np.mean(whole[:, xc] == 0.0) < 0.9           # dropouts, many per 100 samples
    for block in (100, 37, 1):          # down to one-sample blocks
        got = _read(cfg, t, theta, true, noise=ProbeNoise(0.0, seed=3), block=block)
        assert np.array_equal(got, whole, equal_nan=True), block
    yt, xs = PROBES.index("y_turbine"), PROBES.index("x_support1")
    assert PROBES.index("x_support1") < yt                     # the later probe in the loop
    k = int(round(0.25 * FS))
    assert np.all(whole[k:, yt] == 0.0) and np.all(whole[:k, yt] == true[:k, yt])
    assert np.array_equal(whole[:, xs], true[:, xs])           # its failure time not reached
