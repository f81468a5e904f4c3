"""Run-up / coast-down diagnostics: 1X tracking against the linear frequency-domain
solution, the phase through the critical speed, hold/ramp segmentation of bags made
by the direct recorder with a known speed profile, and the figures `analyze` writes."""

import json
import subprocess
import sys

import numpy as np
import pytest

from recording_support import ros_env

from rotor_rub_sim.bag.analysis import PROBE_FIELDS, load_bag, summary_dict
from rotor_rub_sim.bag.direct import SpeedProfile, record_run
from rotor_rub_sim.bag.segments import ramp_track, run_segments
from rotor_rub_sim.core.fe import RotorModel
from rotor_rub_sim.core.frequency import unbalance_response
from rotor_rub_sim.core.modal import critical_speeds
from rotor_rub_sim.core.params import apply_overrides, default_params, first_pass_params
from rotor_rub_sim.signals.segments import speed_segments
from rotor_rub_sim.signals.tracking import keyphasor_angle, phase_lag_deg, track_1x

NO_CONTACT = {"contact.convex_points.0.enabled": False, "contact.convex_points.1.enabled": False}


@pytest.fixture(scope="module")
def linear_runup(tmp_path_factory):
    """The no-contact rotor run up slowly (25 rad/s²) through its second critical (a fixed
    rotor, the first calibration pass's, so the figures measured in docs/diagnostics.md
    stay valid when the default is recalibrated)."""
    bag = tmp_path_factory.mktemp("lin") / "runup"
    params = apply_overrides(first_pass_params(), NO_CONTACT)
    record_run(params, bag, SpeedProfile(330.0, 700.0, 25.0), settle_revolutions=50,
               compression="none")
    return load_bag(bag), RotorModel.from_params(params)


def test_tracked_1x_matches_frequency_domain_away_from_the_critical(linear_runup):
    """Per revolution, 1X amplitude within 2 % and phase lag within 3° of the
    frequency-domain steady state at the tracked speed, for every probe, wherever the
    speed is more than 40 rad/s from a critical (there the ramp delays the response)."""
    run, model = linear_runup
    track = track_1x(run.t, run.probes, run.keyphasor, PROBE_FIELDS)
    assert len(track) > 1000 and np.all(np.diff(track.speed) > 0)
    crit = critical_speeds(model, 2)
    far = np.min(np.abs(track.speed[:, None] - np.array(crit)[None, :]), axis=1) > 40
    assert far.sum() > 600
    ref = np.array([unbalance_response(model, w)[model.probe_dofs] for w in track.speed[far]])
    amp_err = track.amplitude[far] / np.abs(ref) - 1
    lag_err = (track.phase_lag_deg[far] - phase_lag_deg(ref) + 180) % 360 - 180
    # near the compressor's antiresonance (~440 rad/s) the amplitude is ~3 µm: skip tiny ones
    big = np.abs(ref) > 0.1 * np.abs(ref).max(axis=0)
    assert np.abs(amp_err[big]).max() < 0.02
    assert np.abs(lag_err[big]).max() < 3.0        # measured 2.5° (near the antiresonance)


def test_phase_lag_turns_through_90_degrees_at_the_critical(linear_runup):
    """On the turbine probes the 1X peaks near the critical speed (507 rad/s, a little
    later on a run-up) and the phase lag there is ~90° more than well below it and
    ~90° less than well above it (the 180° turn of a resonance)."""
    run, model = linear_runup
    crit = critical_speeds(model, 2)[1]
    track = ramp_track(run, run_segments(run)[0])
    lag = track.unwrapped_lag_deg()
    for name in ("x_turbine", "y_turbine"):
        i = track.column(name)
        k = int(np.argmax(track.amplitude[:, i]))
        assert abs(track.speed[k] - crit) < 15, name
        below = lag[np.argmin(np.abs(track.speed - (crit - 150))), i]
        above = lag[np.argmin(np.abs(track.speed - (crit + 180))), i]
        assert lag[k, i] - below == pytest.approx(90, abs=20), name
        assert above - below == pytest.approx(170, abs=20), name


def test_keyphasor_angle_and_a_synthetic_ramp():
    """1X of a synthetic run-up signal A cos(θ - φ) with θ quadratic in time: the
    keyphasor-interpolated angle recovers A to 1e-3 and φ within the stated bound."""
    fs, alpha, w0 = 10_000.0, 200.0, 300.0
    t = np.arange(int(2.0 * fs)) / fs
    theta = w0 * t + 0.5 * alpha * t * t
    keys = (-w0 + np.sqrt(w0 ** 2 + 2 * alpha * 2 * np.pi * np.arange(1, 200))) / alpha
    keys = keys[keys < t[-1]]
    np.testing.assert_allclose(keyphasor_angle(keys, keys), 2 * np.pi * np.arange(len(keys)))
    x = 5e-6 * np.cos(theta - np.radians(40.0)) + 1e-6
    tr = track_1x(t, x, keys)
    np.testing.assert_allclose(tr.amplitude[:, 0], 5e-6, rtol=1e-3)
    # the linear angle between marks errs by at most α T² / 8 (0.63° here, at 200 rad/s²)
    bound = np.degrees(alpha * (2 * np.pi / tr.speed) ** 2 / 8)
    assert np.all(np.abs(tr.phase_lag_deg[:, 0] - 40.0) < bound)
    np.testing.assert_allclose(tr.mean[:, 0], 1e-6, atol=2e-3 * 5e-6)   # sample-grid leakage
    np.testing.assert_allclose(tr.speed, w0 + alpha * tr.t, rtol=1e-4)


def test_speed_segments_merge_short_corners():
    t = np.arange(0, 4.0, 0.01)
    w = np.interp(t, [0, 1, 2, 2.05, 3, 4], [200, 200, 400, 400, 300, 300])
    segs = speed_segments(t, w)
    assert [(s.kind, s.direction) for s in segs] == [
        ("hold", "steady"), ("ramp", "up"), ("ramp", "down"), ("hold", "steady")]


@pytest.fixture(scope="module")
def hold_ramp_hold(tmp_path_factory):
    """1 s at 250 rad/s, a 100 rad/s² run-up to 450, 1.5 s hold (default rotor, rubbing)."""
    bag = tmp_path_factory.mktemp("hrh") / "bag"
    record_run(default_params(), bag, SpeedProfile(250.0, 450.0, 100.0, hold=1.5, lead=1.0),
               settle_revolutions=100)
    return bag


def test_analyze_segments_a_run_up_bag(hold_ramp_hold, tmp_path):
    """`analyze` on hold -> ramp -> hold: three segments with the known times and speeds,
    motion classes on the holds only (equal to a steady analysis of the same span),
    the ramp's 1X rising, Bode/polar/centreline PNGs for the ramp, hold PNGs, and the
    table in summary.md; the whole-bag motion is not one class."""
    r = subprocess.run([sys.executable, "-m", "rotor_rub_sim.cli", "analyze", str(hold_ramp_hold),
                        "--out", str(tmp_path)], capture_output=True, text=True, timeout=300,
                       env=ros_env())
    assert r.returncode == 0, r.stderr
    summary = json.loads((tmp_path / "summary.json").read_text())
    segs = summary["segments"]
    assert [s["kind"] for s in segs] == ["hold", "ramp", "hold"]
    t0 = summary["start_s"]
    assert segs[0]["speed0"] == pytest.approx(250) and segs[2]["speed0"] == pytest.approx(450)
    assert segs[1]["t0"] - t0 == pytest.approx(1.0, abs=0.02)
    assert segs[1]["t1"] - segs[1]["t0"] == pytest.approx(2.0, abs=0.02)
    assert segs[1]["rate"] == pytest.approx(100, rel=0.02) and segs[1]["direction"] == "up"
    for disc in ("compressor", "turbine"):
        assert summary["discs"][disc]["motion"]["label"] == "segmented"
        assert segs[0]["discs"][disc]["motion"]["label"] not in ("", "segmented")
        assert "motion" not in segs[1]["discs"][disc]
        bode = segs[1]["bode"]
        assert np.all(np.diff(bode["speed"]) > 0)
        assert bode["speed"][0] < 260 and bode["speed"][-1] > 440
    # hold 0 = a steady analysis of the same samples
    steady, _ = summary_dict(hold_ramp_hold)
    run = load_bag(hold_ramp_hold)
    from rotor_rub_sim.bag.analysis import analyze
    alone = analyze(run.window(segs[0]["t0"], segs[0]["t1"]))
    for disc in ("compressor", "turbine"):
        assert segs[0]["discs"][disc]["motion"] == alone["discs"][disc]["motion"]
        assert segs[0]["discs"][disc]["one_x"] == pytest.approx(alone["discs"][disc]["one_x"])
    for name in ("ramp1_bode", "ramp1_polar", "ramp1_centreline", "hold0", "hold2",
                 "full_cascade", "cascade"):
        png = tmp_path / f"{name}.png"
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and png.stat().st_size > 10_000
    md = (tmp_path / "summary.md").read_text()
    assert "ramp up (+100 rad/s²)" in md and md.count("| hold |") == 2


def test_sweep_1x_equals_frequency_domain_and_plots(tmp_path):
    """A carried-state run-up sweep of the no-contact rotor: the 1X vector of every probe
    at every point equals the frequency-domain solution (1e-5 relative, 0.01°), and
    `sweep --plot` writes the Bode, polar, centreline and full-cascade PNGs; the full
    spectrum of each point holds the forward and backward 1X whirl of the same solution."""
    from rotor_rub_sim.cli import main
    from rotor_rub_sim.studies.sweep import SweepResult
    out = tmp_path / "s.npz"
    rc = main(["sweep", "--speeds", "300:700:50", "--mode", "runup", "--settle", "100",
               "--settle-carry", "60", "--revolutions", "20", "--workers", "1", "--no-progress",
               "--set", "contact.convex_points.0.enabled=false",
               "--set", "contact.convex_points.1.enabled=false",
               "--out", str(out), "--plot", str(tmp_path / "figs")])
    assert rc == 0
    res = SweepResult.load(out)
    speeds, vec, mean, names = res.one_x(0)
    assert names == PROBE_FIELDS
    model = RotorModel.from_params(res.case_params())
    ref = np.array([unbalance_response(model, w)[model.probe_dofs] for w in speeds])
    assert np.abs(np.abs(vec) / np.abs(ref) - 1).max() < 1e-5
    assert np.abs(np.angle(vec / ref, deg=True)).max() < 0.01
    assert np.abs(mean).max() < 1e-3 * np.abs(ref).max()
    for kind in ("bode", "polar", "centreline", "full_cascade"):
        assert (tmp_path / "figs" / f"{kind}_runup.png").stat().st_size > 10_000
    # full spectrum per point: the forward 1X line is the disc's forward whirl radius
    # |X + iY| / 2 of the frequency-domain solution, the backward one |X* + iY*| / 2
    from rotor_rub_sim.core.slots import DISC_PROBE_COLUMNS
    from rotor_rub_sim.studies.point import full_spectrum_orders
    orders = full_spectrum_orders()
    fwd, bwd = np.argmin(np.abs(orders - 1.0)), np.argmin(np.abs(orders + 1.0))
    for j, disc in enumerate(res.discs):
        cx, cy = DISC_PROBE_COLUMNS[disc]
        spectra = res.data["full_spectrum"][0, 0, 0, :, j]
        want_f = np.abs(ref[:, cx] + 1j * ref[:, cy]) / 2
        want_b = np.abs(np.conj(ref[:, cx]) + 1j * np.conj(ref[:, cy])) / 2
        assert spectra[:, fwd] == pytest.approx(want_f, rel=2e-3)
        assert spectra[:, bwd] == pytest.approx(want_b, rel=2e-3, abs=1e-3 * want_f.max())
        cascade = res.full_cascade(disc)
        assert cascade.amplitude.shape == (len(speeds), len(cascade.frequency_hz))
        k = np.argmin(np.abs(cascade.frequency_hz - speeds[-1] / (2 * np.pi)))
        assert cascade.amplitude[-1, k] == pytest.approx(want_f[-1], rel=2e-3)


def test_coast_down_segments_and_figures(tmp_path):
    """A coast-down (direct recording, 500 -> 300 rad/s at 200 rad/s², 0.5 s hold): a
    "down" ramp whose tracked speeds fall, then a hold; the ramp's figures are written."""
    from rotor_rub_sim.plots.bag_figures import write_figures
    bag = tmp_path / "cd"
    record_run(default_params(), bag, SpeedProfile(500.0, 300.0, 200.0, hold=0.5),
               settle_revolutions=50)
    summary, run = summary_dict(bag)
    segs = summary["segments"]
    assert [(s["kind"], s["direction"]) for s in segs] == [("ramp", "down"), ("hold", "steady")]
    assert segs[0]["rate"] == pytest.approx(-200, rel=0.03)
    speeds = np.array(segs[0]["bode"]["speed"])
    # 4-revolution windows: their centres are ~2 revolutions (~5-8 rad/s here) inside the ramp
    assert np.all(np.diff(speeds) < 0) and speeds[0] > 485 and speeds[-1] < 315
    names = {p.name for p in write_figures(run, tmp_path / "out", summary)}
    assert {"ramp0_bode.png", "ramp0_polar.png", "ramp0_centreline.png", "hold1.png"} <= names


@pytest.mark.parametrize("n, speed", [(47_124, 400.0), (20_000, 800.0), (4_001, 30.0),
                                      (64, 2.0), (30_000, 1e4)])
def test_binned_full_spectrum_equals_binning_every_line(n, speed):
    """The point's binned full spectrum takes apart only the lines up to the grid's last
    order: bit for bit what binning every line of signals.spectrum.full_spectrum gives
    (long and short records, low speeds where the grid reaches the Nyquist, high ones)."""
    from rotor_rub_sim.signals.spectrum import full_spectrum
    from rotor_rub_sim.studies.point import binned_full_spectrum, full_spectrum_orders
    rng = np.random.default_rng(n)
    t = np.arange(n) / 1e4
    w = speed
    x = np.cos(w * t) + 0.3 * np.cos(2 * w * t + 1) + 0.05 * rng.standard_normal(n)
    y = 0.8 * np.sin(w * t) - 0.2 * np.sin(3.5 * w * t) + 0.05 * rng.standard_normal(n)
    fs = full_spectrum(x, y, 1e4, speed=speed)
    f = fs.forward.frequency_hz
    order = np.r_[-f[:0:-1], f] * (2 * np.pi / speed)
    amp = np.r_[fs.backward.amplitude[:0:-1], fs.forward.amplitude]
    centres = full_spectrum_orders()
    half = (centres[1] - centres[0]) / 2
    idx = np.round((order - centres[0]) / (2 * half)).astype(np.int64)
    keep = (idx >= 0) & (idx < len(centres))
    want = np.zeros(len(centres))
    np.maximum.at(want, idx[keep], amp[keep])
    got = binned_full_spectrum(x, y, 1e4, speed)
    assert np.array_equal(got, want)
    if n / 1e4 * speed > 4 * np.pi:    # two revolutions or more: the 1X whirl (~0.9) is there
        assert got.max() > 0.3
