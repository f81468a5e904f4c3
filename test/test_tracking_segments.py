"""Hand-computed checks of the speed segmentation (signals.segments) and of the
keyphasor angle, 1X tracking and full cascade (signals.tracking): each expected value
below is worked out from the input by hand, not by running the code. Fast (pure numpy),
so the mutation run of the signals group can afford them on every mutant."""
import numpy as np
import pytest

from rotor_rub_sim.signals.segments import SpeedSegment, speed_segments
from rotor_rub_sim.signals.tracking import (full_cascade, keyphasor_angle, phase_lag_deg,
                                            track_1x)

TWO_PI = 2.0 * np.pi


# --- speed segments ---------------------------------------------------------------

def _spans(segs):
    return [(s.kind, s.direction, round(s.t0, 6), round(s.t1, 6)) for s in segs]


def test_segment_times_speeds_and_rate_of_hold_ramp_hold():
    """200 rad/s for 1 s, 100 rad/s² to 300 over 1 s, 300 for 1 s (10 ms samples):
    the breakpoints are samples, so the segments end exactly there."""
    t = np.arange(301) * 0.01
    w = np.interp(t, [0, 1, 2, 3], [200, 200, 300, 300])
    segs = speed_segments(t, w)
    assert _spans(segs) == [("hold", "steady", 0.0, 1.0), ("ramp", "up", 1.0, 2.0),
                            ("hold", "steady", 2.0, 3.0)]
    hold, ramp, last = segs
    assert (hold.speed0, hold.speed1, hold.speed_min, hold.speed_max) == (200, 200, 200, 200)
    assert ramp.speed0 == pytest.approx(200) and ramp.speed1 == pytest.approx(300)
    assert (ramp.speed_min, ramp.speed_max) == (pytest.approx(200), pytest.approx(300))
    assert ramp.rate == pytest.approx(100.0) and ramp.duration == pytest.approx(1.0)
    assert hold.rate == 0.0 and last.speed0 == pytest.approx(300)
    d = ramp.as_dict()
    assert d["kind"] == "ramp" and d["direction"] == "up" and d["rate"] == pytest.approx(100)
    assert (d["t0"], d["t1"], d["speed_min"], d["speed_max"]) == (
        pytest.approx(1.0), pytest.approx(2.0), pytest.approx(200), pytest.approx(300))


def test_slow_ramp_is_judged_by_acceleration_not_speed_step():
    """1 rad/s² with 10 ms samples: each step is 0.01 rad/s, the acceleration 1 rad/s²
    > ACCEL_TOL 0.5, so a ramp; 0.4 rad/s² is a hold."""
    t = np.arange(201) * 0.01
    assert [s.kind for s in speed_segments(t, 300 + 1.0 * t)] == ["ramp"]
    assert [s.kind for s in speed_segments(t, 300 + 0.4 * t)] == ["hold"]
    assert [s.kind for s in speed_segments(t, 300 + 0.4 * t, accel_tol=0.3)] == ["ramp"]
    down = speed_segments(t, 300 - 2.0 * t)
    assert [(s.kind, s.direction) for s in down] == [("ramp", "down")]
    assert down[0].rate == pytest.approx(-2.0)
    assert (down[0].speed_min, down[0].speed_max) == (pytest.approx(296), pytest.approx(300))


def test_short_pause_inside_a_run_up_joins_the_two_ramps():
    """Up 0.5 s, a 50 ms pause (shorter than MIN_DURATION), up 0.5 s: the pause is
    absorbed and the two run-ups are one ramp from 0 to 1.05 s."""
    t = np.arange(106) * 0.01
    w = np.interp(t, [0, 0.5, 0.55, 1.05], [200, 250, 250, 300])
    segs = speed_segments(t, w)
    assert _spans(segs) == [("ramp", "up", 0.0, 1.05)]
    assert segs[0].speed0 == pytest.approx(200) and segs[0].speed1 == pytest.approx(300)
    # with the holds around it: hold, one ramp, hold
    t2 = np.arange(306) * 0.01
    w2 = np.interp(t2, [0, 1, 1.5, 1.55, 2.05, 3.05], [200, 200, 250, 250, 300, 300])
    assert _spans(speed_segments(t2, w2)) == [
        ("hold", "steady", 0.0, 1.0), ("ramp", "up", 1.0, 2.05), ("hold", "steady", 2.05, 3.05)]


def test_short_run_goes_to_its_longer_neighbour():
    """A 1 s hold, a 50 ms dip (down), a 0.5 s run-up: the dip joins the hold (the
    longer neighbour), so the hold ends at 1.05 s; reversed (the run-up longer) it
    joins the run-up, which then starts at 1.0 s."""
    t = np.arange(156) * 0.01
    w = np.interp(t, [0, 1, 1.05, 1.55], [200, 200, 199, 249])
    assert _spans(speed_segments(t, w)) == [("hold", "steady", 0.0, 1.05),
                                            ("ramp", "up", 1.05, 1.55)]
    t = np.arange(206) * 0.01
    w = np.interp(t, [0, 0.5, 0.55, 2.05], [200, 200, 199, 274])
    assert _spans(speed_segments(t, w)) == [("hold", "steady", 0.0, 0.5),
                                            ("ramp", "up", 0.5, 2.05)]
    # a short run at either end goes to its only neighbour
    t = np.arange(106) * 0.01
    w = np.interp(t, [0, 0.05, 1.05], [210, 200, 200])
    assert _spans(speed_segments(t, w)) == [("hold", "steady", 0.0, 1.05)]
    w = np.interp(t, [0, 1.0, 1.05], [200, 200, 190])
    assert _spans(speed_segments(t, w)) == [("hold", "steady", 0.0, 1.05)]


def test_min_duration_keeps_or_absorbs_a_run():
    t = np.arange(156) * 0.01
    w = np.interp(t, [0, 1, 1.05, 1.55], [200, 200, 199, 249])
    kept = speed_segments(t, w, min_duration=0.04)
    assert _spans(kept) == [("hold", "steady", 0.0, 1.0), ("ramp", "down", 1.0, 1.05),
                            ("ramp", "up", 1.05, 1.55)]
    assert _spans(speed_segments(t, w, min_duration=1.2)) == [("hold", "steady", 0.0, 1.55)]


def test_one_or_no_sample():
    assert speed_segments([], []) == []
    (seg,) = speed_segments([2.0], [300.0])
    assert seg == SpeedSegment("hold", 2.0, 2.0, 300.0, 300.0, 300.0, 300.0)
    assert seg.rate == 0.0 and seg.direction == "steady"
    two = speed_segments([0.0, 0.5], [300.0, 310.0])
    assert _spans(two) == [("ramp", "up", 0.0, 0.5)] and two[0].rate == pytest.approx(20.0)


# --- keyphasor angle and 1X tracking ------------------------------------------------

def test_keyphasor_angle_between_and_outside_the_marks():
    keys = np.array([1.0, 1.5, 2.5])               # revolutions of 0.5 s then 1 s
    t = np.array([0.5, 1.0, 1.25, 1.5, 2.0, 2.5, 3.0])
    # 0.5 s before the first mark at the first revolution's rate: -1 rev; after the
    # last, 0.5 s at the last revolution's rate: 2.5 rev
    rev = np.array([-1.0, 0.0, 0.5, 1.0, 1.5, 2.0, 2.5])
    np.testing.assert_allclose(keyphasor_angle(t, keys), TWO_PI * rev, rtol=0, atol=1e-12)
    with pytest.raises(ValueError, match="two keyphasor marks"):
        keyphasor_angle(t, [1.0])


def test_phase_lag_convention():
    """V = A e^{-i φ} has lag φ; a lag of 0 or 360 reads 0."""
    v = 2.0 * np.exp(-1j * np.radians([0.0, 30.0, 200.0, 359.0]))
    np.testing.assert_allclose(phase_lag_deg(v), [0.0, 30.0, 200.0, 359.0], atol=1e-9)


def test_track_1x_with_eight_samples_per_revolution():
    """10 Hz shaft, 8 samples per revolution; channel 0 = 3 cos(θ - 40°) + 0.5,
    channel 1 = 2 sin θ = 2 cos(θ - 90°) (lag 90°: its positive peak a quarter turn
    after the mark).
    Eight samples fit the three-term model exactly, so every window reads the
    amplitude, lag and mean to round-off."""
    period = 0.1
    t = np.arange(8 * 6 + 1) / 8 * period           # t[8 i] == keys[i] exactly
    keys = np.arange(7) * period
    th = TWO_PI * t / period
    data = np.column_stack([3.0 * np.cos(th - np.radians(40.0)) + 0.5, 2.0 * np.sin(th)])
    tr = track_1x(t, data, keys, channels=("a", "b"))
    assert len(tr) == 6 and tr.channels == ("a", "b") and tr.column("b") == 1
    np.testing.assert_allclose(tr.t, (np.arange(6) + 0.5) * period, atol=1e-12)
    np.testing.assert_allclose(tr.speed, TWO_PI / period, rtol=1e-12)
    np.testing.assert_allclose(tr.amplitude, [[3.0, 2.0]] * 6, rtol=1e-9)
    np.testing.assert_allclose(tr.phase_lag_deg, [[40.0, 90.0]] * 6, atol=1e-7)
    np.testing.assert_allclose(tr.vector[:, 0], 3.0 * np.exp(-1j * np.radians(40.0)),
                               atol=1e-9)
    np.testing.assert_allclose(tr.vector[:, 1], 2.0 * np.exp(-0.5j * np.pi), atol=1e-9)
    np.testing.assert_allclose(tr.mean, [[0.5, 0.0]] * 6, atol=1e-9)
    # two revolutions per window, stepping two marks: windows 0-2, 2-4, 4-6
    tr2 = track_1x(t, data, keys, revolutions=2, step=2)
    np.testing.assert_allclose(tr2.t, [0.1, 0.3, 0.5], atol=1e-12)
    np.testing.assert_allclose(tr2.speed, TWO_PI * 2 / 0.2, rtol=1e-12)
    np.testing.assert_allclose(tr2.amplitude[:, 0], 3.0, rtol=1e-9)
    # overlapping two-revolution windows: mid-times at marks 1..5
    tr3 = track_1x(t, data[:, 0], keys, revolutions=2)
    np.testing.assert_allclose(tr3.t, np.arange(1, 6) * period, atol=1e-12)
    assert tr3.channels == ("ch0",)


def test_track_1x_skips_windows_with_fewer_than_eight_samples():
    period = 0.1
    t = np.arange(7 * 4 + 1) / 7 * period    # 7 samples per revolution, t[7 i] == keys[i]
    keys = np.arange(5) * period
    assert len(track_1x(t, np.cos(TWO_PI * t / period), keys)) == 0
    assert len(track_1x(t, np.cos(TWO_PI * t / period), keys, revolutions=2)) == 3
    with pytest.raises(ValueError, match="revolutions and step"):
        track_1x(t, t, keys, revolutions=0)


def test_track_1x_unwrapped_lag_runs_past_360():
    """A lag growing 100° per revolution: the lag wraps, the unwrapped one does not."""
    period = 0.1
    n_rev = 6
    t = np.arange(16 * n_rev + 1) / 16 * period
    keys = np.arange(n_rev + 1) * period
    th = TWO_PI * t / period
    rev = np.floor(t / period + 1e-9)
    sig = np.cos(th - np.radians(100.0 * rev))
    tr = track_1x(t, sig, keys)
    lags = 100.0 * np.arange(n_rev)
    np.testing.assert_allclose(tr.phase_lag_deg[:, 0], np.mod(lags, 360.0), atol=1e-6)
    np.testing.assert_allclose(tr.unwrapped_lag_deg()[:, 0], lags, atol=1e-6)


# --- full cascade ------------------------------------------------------------------

def test_full_cascade_of_a_forward_then_backward_whirl():
    """0.4 s at 1 kHz: forward whirl of radius 2 at 50 Hz, then backward whirl of
    radius 1 at 50 Hz. 0.1 s windows (100 samples, 10 Hz bins: 50 Hz on a bin),
    half overlap: 7 windows, mid-times at 50, 100, ... 350 samples."""
    fs = 1000.0
    t = np.arange(400) / fs
    z = np.where(t < 0.2, 2.0 * np.exp(2j * np.pi * 50 * t), np.exp(-2j * np.pi * 50 * t))
    casc = full_cascade(t, z.real, z.imag, fs, lambda m: 100.0 + m)
    np.testing.assert_allclose(casc.t, (50 + 50 * np.arange(7)) / fs)
    np.testing.assert_allclose(casc.speed, 100.0 + casc.t)
    np.testing.assert_allclose(casc.frequency_hz, 10.0 * np.arange(-50, 51))
    assert casc.amplitude.shape == (7, 101)
    fwd, bwd = list(casc.frequency_hz).index(50.0), list(casc.frequency_hz).index(-50.0)
    np.testing.assert_allclose(casc.amplitude[:2, fwd], 2.0, rtol=1e-9)   # windows 0-0.15 s
    np.testing.assert_allclose(casc.amplitude[:2, bwd], 0.0, atol=1e-9)
    np.testing.assert_allclose(casc.amplitude[4:, bwd], 1.0, rtol=1e-9)   # from 0.2 s
    np.testing.assert_allclose(casc.amplitude[4:, fwd], 0.0, atol=1e-9)
    cut = full_cascade(t, z.real, z.imag, fs, lambda m: m, max_hz=60.0)
    np.testing.assert_allclose(cut.frequency_hz, 10.0 * np.arange(-6, 7))
    np.testing.assert_allclose(cut.amplitude, casc.amplitude[:, 44:57])
    short = full_cascade(t[:10], z.real[:10], z.imag[:10], fs, lambda m: m)
    assert short.amplitude.shape == (0, 0) and len(short.t) == 0 and len(short.speed) == 0
