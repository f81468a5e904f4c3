"""The bag layer above the file format, piece by piece (bag/direct.py, bag/analysis.py,
bag/segments.py) against hand-made inputs and hand-computed values: what the speed
profile refuses, what a direct recording's statistics count, the 1X of a record with a
single keyphasor mark, and the segments table. The whole chain (record, load, analyse)
is tested on simulated runs in test_analyze.py and test_machinery.py."""

import math
from pathlib import Path

import numpy as np
import pytest

from recording_support import simulated_blocks

from rotor_rub_sim.bag.analysis import PROBE_FIELDS, BagRun, disc_summary  # noqa: E402
from rotor_rub_sim.bag.direct import SpeedProfile, write_run_bag  # noqa: E402
from rotor_rub_sim.bag.reader import read_bag  # noqa: E402
from rotor_rub_sim.wire.contract import load_contract  # noqa: E402

FS = 10_000.0


@pytest.mark.parametrize("bad", [-100.0, 0.0, math.inf, -math.inf, math.nan])
def test_speed_profile_refuses_a_speed_that_is_not_positive_and_finite(bad):
    """Each of start and end must be > 0 and finite (the field is named in the error; a
    NaN constant speed is called a ramp's start, as NaN != NaN)."""
    with pytest.raises(ValueError, match=r"speed = .*must be > 0 rad/s"):
        SpeedProfile.constant(bad, 1.0)
    with pytest.raises(ValueError, match=r"^ramp start speed = .*must be > 0 rad/s"):
        SpeedProfile(bad, 500.0, 100.0)
    with pytest.raises(ValueError, match=r"^ramp end speed = .*must be > 0 rad/s"):
        SpeedProfile(300.0, bad, 100.0)


def test_speed_profile_durations_by_hand():
    """A ramp records lead + |end - start| / rate + hold s; a constant run its duration."""
    assert SpeedProfile(200.0, 800.0, 100.0, hold=0.5, lead=0.25).duration == 6.75
    assert SpeedProfile(500.0, 300.0, 200.0, hold=0.5).duration == 1.5
    assert SpeedProfile.constant(550.0, 2.0).duration == 2.0
    assert not SpeedProfile.constant(550.0, 2.0).is_ramp
    assert SpeedProfile.parse_ramp("200:800:100", hold=1.0) == SpeedProfile(200.0, 800.0,
                                                                            100.0, 1.0)


def test_direct_recording_statistics_count_what_the_bag_holds(tmp_path):
    """RecordingStats of three 100-sample blocks: 3 blocks, 300 samples, 0.03 s, and per
    topic the messages a reader finds in the bag (the writer's /tf_static apart)."""
    blocks, disc_z = simulated_blocks(550.0, n_blocks=3, settle_blocks=1)
    stats = write_run_bag(blocks, tmp_path / "b", sample_rate=FS, disc_z=disc_z)
    contract = load_contract()
    read: dict[str, int] = {}
    for m in read_bag(tmp_path / "b"):
        key = contract.by_name(m.topic).key
        if key != "tf_static":
            read[key] = read.get(key, 0) + 1
    assert (stats.blocks, stats.samples) == (3, 300)
    assert stats.simulated_s == pytest.approx(0.03, rel=1e-12)
    assert read["probes"] == 3
    assert stats.topic_counts == read
    assert stats.messages == sum(read.values())
    assert stats.as_dict()["messages"] == stats.messages


def test_a_recording_that_wrote_nothing_counts_nothing(tmp_path):
    from rotor_rub_sim.bag.direct import DirectRecorder
    _, disc_z = simulated_blocks(550.0, n_blocks=1)
    rec = DirectRecorder(tmp_path / "e", FS, disc_z)
    assert rec.stats.as_dict() == {"path": str(tmp_path / "e"), "blocks": 0, "samples": 0,
                                   "messages": 0, "topic_counts": {}, "simulated_s": 0.0,
                                   "wall_s": 0.0}
    assert rec.close().simulated_s == 0.0


def test_write_run_bag_of_blocks_needs_sample_rate_and_disc_positions(tmp_path):
    blocks, disc_z = simulated_blocks(550.0, n_blocks=1)
    with pytest.raises(ValueError, match="sample_rate and disc_z are required"):
        write_run_bag(blocks, tmp_path / "a", sample_rate=FS)
    with pytest.raises(ValueError, match="sample_rate and disc_z are required"):
        write_run_bag(blocks, tmp_path / "b", disc_z=disc_z)


def _synthetic_run(t, probes, keyphasor, speed):
    n = len(t)
    zeros = np.zeros((n, 2))
    st = t[::100]
    return BagRun(Path("synthetic"), t, probes, zeros, zeros.copy(), zeros.astype(bool),
                  np.asarray(keyphasor, float), st, np.full(len(st), speed),
                  np.zeros(len(st)), np.zeros(len(st)), FS)


def test_one_x_of_a_record_with_a_single_keyphasor_mark():
    """1.5 revolutions at 50 Hz holding one keyphasor mark at t_k: the 1X of
    y = A cos(W (t - t_k) + phi) + c is A and phi (least squares of a pure tone, any
    window), x a quarter turn behind at half the amplitude; the speed comes from the speed
    topic (one mark gives no period)."""
    w = 2 * np.pi * 50.0
    t = 0.2 + np.arange(300) / FS
    tk = 0.2123
    a, phi = 7e-6, 0.6
    probes = np.zeros((len(t), 8))
    probes[:, PROBE_FIELDS.index("y_compressor")] = a * np.cos(w * (t - tk) + phi) + 1e-6
    probes[:, PROBE_FIELDS.index("x_compressor")] = 0.5 * a * np.cos(w * (t - tk) + phi - np.pi / 2)
    d = disc_summary(_synthetic_run(t, probes, [tk], w), "compressor")
    one_x = d["one_x"]
    assert one_x["amplitude_y_um"] == pytest.approx(7.0, rel=1e-9)
    assert one_x["amplitude_x_um"] == pytest.approx(3.5, rel=1e-9)
    assert one_x["phase_y_deg"] == pytest.approx(math.degrees(0.6), abs=1e-7)
    assert one_x["phase_x_deg"] == pytest.approx(math.degrees(0.6) - 90.0, abs=1e-7)
    assert d["poincare_points"] == 1


def _hold_run(t0, t1, speed):
    """A record at a constant ``speed`` from t0 to t1 (whole samples), keyphasor every turn."""
    t = np.arange(round(t0 * FS), round(t1 * FS) + 1) / FS
    probes = np.zeros((len(t), 8))
    probes[:, PROBE_FIELDS.index("y_compressor")] = 5e-6 * np.cos(speed * t)
    probes[:, PROBE_FIELDS.index("y_turbine")] = 5e-6 * np.cos(speed * t)
    keys = np.arange(math.ceil(t0 * speed / (2 * np.pi)), t1 * speed / (2 * np.pi)) \
        * 2 * np.pi / speed
    return _synthetic_run(t, probes, keys, speed)


def test_a_hold_after_a_ramp_skips_its_first_20_revolutions_at_most_half():
    """docs/diagnostics.md: a hold after a ramp is analysed from 20 revolutions in (at
    250 rad/s: 20 * 2 pi / 250 = 0.50265 s), a short one from its middle, the hold that
    opens the record from its start."""
    from rotor_rub_sim.bag.segments import hold_window, segment_summary
    from rotor_rub_sim.signals.segments import SpeedSegment
    run = _hold_run(1.0, 3.0, 250.0)
    long_hold = SpeedSegment("hold", 1.0, 3.0, 250.0, 250.0, 250.0, 250.0)
    settle = 20 * 2 * np.pi / 250.0
    assert hold_window(run, long_hold).t[0] == pytest.approx(1.0 + settle, abs=1 / FS)
    after_ramp = segment_summary(run, long_hold, index=1)
    assert after_ramp["analysed_from_s"] == pytest.approx(1.0 + settle, abs=1 / FS)
    assert segment_summary(run, long_hold, index=0)["analysed_from_s"] == 1.0
    short_hold = SpeedSegment("hold", 1.0, 1.6, 250.0, 250.0, 250.0, 250.0)
    assert hold_window(run, short_hold).t[0] == pytest.approx(1.3, abs=1 / FS)


def test_segments_table_gives_contact_in_percent():
    """The contact column of summary.md's table: each convex point's contact fraction in
    per cent, one decimal; the hold's motion class and 1X, the ramp's 1X peak."""
    from rotor_rub_sim.bag.segments import segments_markdown
    hold = {"index": 0, "kind": "hold", "direction": "steady", "t0": 0.0, "t1": 1.0,
            "speed0": 250.0, "speed1": 250.0, "rate": 0.0,
            "contacts": [{"contact_fraction": 0.25}, {"contact_fraction": 0.0125}],
            "discs": {"compressor": {"motion": {"label": "1T", "confidence": 0.9},
                                     "one_x": {"amplitude_y_um": 12.345}}}}
    ramp = {"index": 1, "kind": "ramp", "direction": "up", "t0": 1.0, "t1": 3.0,
            "speed0": 250.0, "speed1": 450.0, "rate": 100.0, "contacts": [],
            "discs": {"turbine": {"peak_1x_y_um": 40.04, "peak_1x_y_speed": 401.4}}}
    rows = segments_markdown([hold, ramp]).splitlines()
    assert rows[2] == ("| 0 | 0.00–1.00 | 250.0 | hold | 1T (0.90) | 12.35 | – | – "
                       "| 25.0, 1.2 |")
    assert rows[3] == ("| 1 | 1.00–3.00 | 250.0 → 450.0 | ramp up (+100 rad/s²) | – (ramp) "
                       "| – | – (ramp) | peak 40.0 at 401 rad/s | – |")


def test_a_simulation_result_is_recorded_with_its_own_parameters(tmp_path):
    """write_run_bag of a SimulationResult (``simulate --bag``) without ``params`` stores
    the result's parameters: the bag's clearances are the run's (the defaults', 20 um),
    its labels are the run's faults (rub at both discs), its speed 550 rad/s."""
    from rotor_rub_sim.bag.analysis import fault_labels, load_bag
    from rotor_rub_sim.core.params import default_params
    from rotor_rub_sim.core.runs import simulate
    p = default_params()
    res = simulate(p, 550.0, settle_revolutions=2, revolutions=2)
    write_run_bag(res, tmp_path / "b")
    run = load_bag(tmp_path / "b")
    for cp in p["contact"]["convex_points"]:
        assert run.clearance(cp["disc"]) == cp["clearance"]
    assert run.custom_data["rotor_rub_sim.speed"] == repr(550.0)
    (first, *_) = fault_labels(tmp_path / "b")
    rubs = {(f["kind"], f["location"]) for f in first["faults"] if f["kind"] == "rub"}
    assert rubs == {("rub", "compressor"), ("rub", "turbine")}


def test_cascade_windows_by_hand():
    """cascade of 1 s at 10 kHz, 0.1 s windows sharing half: 1000-sample Hann spectra
    (10 Hz bins) starting every 500 samples (19 of them), each centred at its middle
    sample's time and speed; a 5 um tone on the 50 Hz bin reads 5 um in every window."""
    from rotor_rub_sim.bag.analysis import cascade
    t = np.arange(10_000) / FS
    probes = np.zeros((len(t), 8))
    probes[:, PROBE_FIELDS.index("y_turbine")] = 5e-6 * np.sin(2 * np.pi * 50.0 * t)
    run = _synthetic_run(t, probes, [], 300.0)
    run.speed[:] = 300.0 + 100.0 * run.speed_t          # a 100 rad/s^2 ramp on the topic
    c = cascade(run, "turbine", window_s=0.1, overlap=0.5, max_hz=200.0)
    assert c.amplitude_um.shape == (19, 21)
    np.testing.assert_allclose(c.frequency_hz, np.arange(21) * 10.0)
    np.testing.assert_allclose(c.t, (np.arange(19) * 500 + 500) / FS)
    np.testing.assert_allclose(c.speed, 300.0 + 100.0 * c.t, rtol=1e-12)
    np.testing.assert_allclose(c.amplitude_um[:, 5], 5.0, rtol=1e-9)


def test_a_record_without_speed_topic_is_one_hold_over_the_whole_record():
    from rotor_rub_sim.bag.segments import run_segments
    t = 0.5 + np.arange(2000) / FS
    run = _synthetic_run(t, np.zeros((len(t), 8)), [], 300.0)
    run.speed_t, run.speed = np.zeros(0), np.zeros(0)
    (seg,) = run_segments(run)
    assert (seg.kind, seg.t0, seg.t1) == ("hold", 0.5, float(t[-1]))
    assert math.isnan(seg.speed0)


def test_a_record_whose_speed_changes_has_no_whole_record_motion_class():
    """docs/diagnostics.md: over a speed change the whole-record motion is "segmented",
    with no period and no confidence (0, the bottom of the classifier's [0, 1]), and no
    whole-record 1X."""
    t = np.arange(3000) / FS
    probes = np.zeros((len(t), 8))
    probes[:, PROBE_FIELDS.index("y_compressor")] = 5e-6 * np.cos(300.0 * t)
    keys = np.arange(1, 14) * 2 * np.pi / 300.0
    d = disc_summary(_synthetic_run(t, probes, keys, 300.0), "compressor", steady=False)
    assert d["motion"] == {"kind": "segmented", "label": "segmented", "period": None,
                           "confidence": 0.0}
    assert "one_x" not in d


def test_classifier_settings_scale_by_clearance_and_speed():
    """The sweeps' settings: points (y, y') scaled by (delta, W delta), a noise floor of
    3 sigma in y and 3 sigma fs in y' (a sample-to-sample step of the noise)."""
    from rotor_rub_sim.bag.analysis import classifier_config
    cfg = classifier_config(2e-5, 500.0, noise_std=1e-7, sample_rate=FS)
    assert cfg.scale == pytest.approx((2e-5, 1e-2), rel=1e-12)
    assert cfg.abs_tol == pytest.approx((3e-7, 3e-3), rel=1e-12)
    plain = classifier_config(None, 500.0)
    assert plain.scale is None and plain.abs_tol == 0.0


def _forces_run():
    """1 s at 10 kHz (t = 0.5 .. 1.5, both ends sampled), keyphasor every 0.02 s, point 1
    pressing 3 N for t in [0.55, 0.65), point 2 7 N for t in [0.75, 0.80)."""
    t = 0.5 + np.arange(10_001) / FS
    probes = np.zeros((len(t), 8))
    run = _synthetic_run(t, probes, 0.5 + 0.02 * np.arange(51), 2 * np.pi / 0.02)
    run.normal[(t >= 0.55) & (t < 0.65), 0] = 3.0
    run.normal[(t >= 0.75) & (t < 0.80), 1] = 7.0
    return run


def test_window_duration_and_marks_by_hand():
    """BagRun.duration = t[-1] - t[0]; window(t0, t1) keeps the samples and the marks with
    t0 <= t <= t1, a mark on either end included."""
    run = _forces_run()
    assert run.duration == pytest.approx(1.0, abs=1e-12)
    w = run.window(0.6, 0.7)
    assert (w.t[0], w.t[-1], len(w)) == (0.6, 0.7, 1001)
    np.testing.assert_allclose(w.keyphasor, [0.6, 0.62, 0.64, 0.66, 0.68, 0.7])
    assert w.duration == pytest.approx(0.1, abs=1e-12)


def test_windows_summary_covers_the_record_in_whole_windows():
    """0.2 s windows over a 1 s record: 5 (the last ends on the last sample), each with
    its mean speed from the marks (2 pi / 0.02 s) and its peak normal force per point."""
    from rotor_rub_sim.bag.analysis import windows_summary
    rows = windows_summary(_forces_run(), window_s=0.2)
    np.testing.assert_allclose([r["t0"] for r in rows], [0.5, 0.7, 0.9, 1.1, 1.3])
    np.testing.assert_allclose([r["speed"] for r in rows], 2 * np.pi / 0.02, rtol=1e-9)
    assert [r["peak_normal_N"] for r in rows] == [[3.0, 0.0], [0.0, 7.0], [0.0, 0.0],
                                                  [0.0, 0.0], [0.0, 0.0]]
    short = _forces_run().window(0.5, 1.4999)          # one sample short of 1 s: 4 windows
    np.testing.assert_allclose([r["t0"] for r in windows_summary(short, 0.2)],
                               [0.5, 0.7, 0.9, 1.1])


def test_analysis_markdown_lists_the_figures_only_when_there_are_some():
    from rotor_rub_sim.bag.segments import analysis_markdown
    summary = {"bag": "b", "duration_s": 1.0, "sample_rate": FS, "keyphasor_marks": 50,
               "gaps": [], "speed": {"min": 300.0, "max": 300.0, "steady": True},
               "segments": [], "contacts": [{"point": 1, "disc": "compressor",
                                             "peak_normal_N": 3.0, "contact_fraction": 0.1,
                                             "impacts": 5}]}
    md = analysis_markdown(summary)
    assert "Figures" not in md
    assert "| 1 | compressor | 3.00 | 10.0 % | 5 |" in md.splitlines()
    md = analysis_markdown(dict(summary, figures=["orbit.png", "forces.png"]))
    assert md.splitlines()[-1] == "Figures: `orbit.png`, `forces.png`"


def test_contact_summary_by_hand_and_of_an_empty_span():
    """Per convex point over the 1 s record: peak and mean normal force, contact fraction
    and impacts (each pressing spell one impact; a spell on the first sample counts);
    a span without samples gives zeros, not NaN."""
    from rotor_rub_sim.bag.analysis import contact_summary
    run = _forces_run()
    run.contact[:] = run.normal > 0
    run.contact[0, 1] = True
    c1, c2 = contact_summary(run)
    assert (c1["point"], c1["disc"], c2["point"], c2["disc"]) == (1, "compressor", 2, "turbine")
    assert c1["peak_normal_N"] == 3.0 and c2["peak_normal_N"] == 7.0
    assert c1["mean_normal_N"] == pytest.approx(3.0 * 1000 / 10_001, rel=1e-12)
    assert c1["contact_fraction"] == pytest.approx(1000 / 10_001, rel=1e-12)
    assert (c1["impacts"], c2["impacts"]) == (1, 2)
    assert c2["impacts_per_revolution"] == pytest.approx(2 / 50, rel=1e-9)   # 50 turns
    empty = contact_summary(run.window(5.0, 6.0))
    assert [(c["point"], c["disc"]) for c in empty] == [(1, "compressor"), (2, "turbine")]
    for c in empty:
        assert {k: c[k] for k in ("peak_normal_N", "mean_normal_N", "peak_friction_N",
                                  "contact_fraction", "impacts", "impacts_per_revolution")} \
            == dict.fromkeys(("peak_normal_N", "mean_normal_N", "peak_friction_N",
                              "contact_fraction", "impacts", "impacts_per_revolution"), 0)


def test_cascade_of_a_record_shorter_than_one_window_has_no_window():
    from rotor_rub_sim.bag.analysis import cascade
    t = np.arange(500) / FS
    run = _synthetic_run(t, np.zeros((len(t), 8)), [], 300.0)
    c = cascade(run, "compressor", window_s=0.1)
    assert c.amplitude_um.shape == (0, 501) and len(c.t) == len(c.speed) == 0
    assert len(c.frequency_hz) == 501


def test_summary_skips_the_start_of_the_record(tmp_path):
    """summary_dict(skip_s=0.02) of 5 blocks recorded from t0: analysed from t0 + 0.02 s
    (200 samples fewer); a skip past the end is refused."""
    from rotor_rub_sim.bag.analysis import summary_dict
    blocks, disc_z = simulated_blocks(550.0, n_blocks=5, settle_blocks=2)
    write_run_bag(blocks, tmp_path / "b", sample_rate=FS, disc_z=disc_z)
    whole, run = summary_dict(tmp_path / "b")
    t0 = float(run.t[0])
    assert whole["samples"] == 500 and whole["skip_s"] == 0.0
    cut, _ = summary_dict(tmp_path / "b", run=run, skip_s=0.02)
    assert cut["start_s"] == pytest.approx(t0 + 0.02, abs=0.5 / FS)
    assert cut["samples"] == 300 and cut["skip_s"] == 0.02
    with pytest.raises(ValueError, match="--skip 1.0 s leaves no samples"):
        summary_dict(tmp_path / "b", run=run, skip_s=1.0)


def test_parse_ramp_without_hold_or_lead_is_the_ramp_alone():
    p = SpeedProfile.parse_ramp("200:800:100")
    assert (p.start, p.end, p.rate, p.hold, p.lead) == (200.0, 800.0, 100.0, 0.0, 0.0)
    assert p.duration == 6.0 and p.is_ramp
    with pytest.raises(ValueError, match="expected FROM:TO:RATE"):
        SpeedProfile.parse_ramp("200:800")


def test_orbit_extents_by_hand():
    """disc_summary's orbit: x and y peak to peak, the largest y and the largest radius of
    x = 3 um sin, y = 5 um cos + 1 um (um), and the clearance (none without params)."""
    t = np.arange(2000) / FS
    w = 2 * np.pi * 50.0
    probes = np.zeros((len(t), 8))
    probes[:, PROBE_FIELDS.index("x_turbine")] = 3e-6 * np.sin(w * t)
    probes[:, PROBE_FIELDS.index("y_turbine")] = 5e-6 * np.cos(w * t) + 1e-6
    run = _synthetic_run(t, probes, np.arange(1, 10) * 0.02, w)
    orbit = disc_summary(run, "turbine")["orbit"]
    assert orbit["x_pp_um"] == pytest.approx(6.0, rel=1e-9)
    assert orbit["y_pp_um"] == pytest.approx(10.0, rel=1e-9)
    assert orbit["y_max_um"] == pytest.approx(6.0, rel=1e-9)
    assert orbit["radius_max_um"] == pytest.approx(6.0, rel=1e-9)   # at y = 6, x = 0
    assert orbit["clearance_um"] is None


def test_record_run_reports_progress_in_simulated_seconds(tmp_path):
    """progress(done, total) after each block: 0.01 s steps of 100 samples up to the
    0.05 s recorded, the total 0.05 s every time."""
    from rotor_rub_sim.bag.direct import record_run
    from rotor_rub_sim.core.params import default_params
    calls = []
    record_run(default_params(), tmp_path / "b", SpeedProfile.constant(400.0, 0.05),
               settle_revolutions=2, progress=lambda done, total: calls.append((done, total)))
    np.testing.assert_allclose(calls, [(0.01 * (j + 1), 0.05) for j in range(5)], rtol=1e-12)


def test_slice_block_keeps_the_events_of_its_span():
    """A hand-made 10-sample block cut at sample 5: each piece holds the keyphasor marks,
    Poincare points and contact events of its span (t[i0] - 1/fs, t[i1 - 1]], events
    selected by their time (column 0), not by their point."""
    from rotor_rub_sim.bag.direct import slice_block
    from rotor_rub_sim.core.blocks import SampleBlock
    n = 10
    t = np.arange(1, n + 1) / FS
    rows = {name: np.zeros((n, 8)) for name in ("u", "v", "probes", "probe_velocities")}
    events = np.array([[2.5e-4, 1, 1, 0.0, 0.0], [4.9e-4, 2, 0, 0.0, 0.0],
                       [7.0e-4, 1, 0, 0.0, 0.0]])
    block = SampleBlock(t=t, theta=t * 300.0, speed=np.full(n, 300.0), normal=np.zeros((n, 2)),
                        friction=np.zeros((n, 2)), contact=np.zeros((n, 2), bool),
                        poincare_t=np.array([3.3e-4, 8.8e-4]),
                        poincare_z=np.arange(4.0).reshape(2, 2),
                        keyphasor=np.array([0.5e-4, 6.1e-4]), events=events,
                        accel=np.zeros(n), **rows)
    first, second = slice_block(block, 0, 5, FS), slice_block(block, 5, 10, FS)
    np.testing.assert_array_equal(first.t, t[:5])
    np.testing.assert_array_equal(first.keyphasor, [0.5e-4])
    np.testing.assert_array_equal(second.keyphasor, [6.1e-4])
    np.testing.assert_array_equal(first.poincare_z, [[0.0, 1.0]])
    np.testing.assert_array_equal(second.poincare_t, [8.8e-4])
    np.testing.assert_array_equal(first.events, events[:2])
    np.testing.assert_array_equal(second.events, events[2:])


# ------------------------------------------- bag_rest@fifth's survivors, by class
def test_publish_blocks_end_each_piece_on_the_absolute_grid():
    """A 200-sample block from sample index 37 (t = k / fs) cut for B = 50: pieces end
    after k = 50, 100, 150, 200 and the rest, so 14, 50, 50, 50 and 36 samples, in order,
    every sample once; a block already on the grid gives whole pieces."""
    from rotor_rub_sim.bag.direct import publish_blocks
    from rotor_rub_sim.core.blocks import SampleBlock
    n, k0 = 200, 37
    t = (k0 + np.arange(n)) / FS
    rows = {name: np.zeros((n, 8)) for name in ("u", "v", "probes", "probe_velocities")}
    block = SampleBlock(t=t, theta=t * 300.0, speed=np.full(n, 300.0), normal=np.zeros((n, 2)),
                        friction=np.zeros((n, 2)), contact=np.zeros((n, 2), bool),
                        poincare_t=np.zeros(0), poincare_z=np.zeros((0, 2)),
                        keyphasor=np.zeros(0), events=np.zeros((0, 5)), accel=np.zeros(n),
                        **rows)
    pieces = list(publish_blocks(block, 50, FS))
    assert [len(p) for p in pieces] == [14, 50, 50, 50, 36]
    assert [round(p.t[-1] * FS) for p in pieces] == [50, 100, 150, 200, 236]
    np.testing.assert_array_equal(np.concatenate([p.t for p in pieces]), t)
    on_grid = SampleBlock(**{**block.__dict__, "t": (51 + np.arange(n)) / FS})
    assert [len(p) for p in publish_blocks(on_grid, 50, FS)] == [50, 50, 50, 50]


def test_a_speed_profile_is_an_immutable_value():
    """SpeedProfile is frozen (a recording keeps the profile it was given, and it can be a
    dict key); constant(speed, duration) is that speed, no ramp, no hold, no lead."""
    import dataclasses
    p = SpeedProfile.constant(550.0, 2.0)
    assert (p.start, p.end, p.rate, p.hold, p.duration_s, p.lead) == (550.0, 550.0, 0.0, 0.0,
                                                                     2.0, 0.0)
    with pytest.raises(dataclasses.FrozenInstanceError):
        p.start = 600.0
    assert {p: 1}[SpeedProfile.constant(550.0, 2.0)] == 1


def test_record_run_settles_whole_blocks_of_the_given_revolutions(tmp_path):
    """record_run settles round(revolutions x 2 pi / speed x fs / B) whole blocks: 2
    revolutions at 400 rad/s are 314.2 samples, 3 blocks of 100, so the recorded samples
    start at index 301 (t = 0.0301 s) and the bag says 300 settle samples."""
    from rotor_rub_sim.bag.analysis import load_bag
    from rotor_rub_sim.bag.direct import record_run
    from rotor_rub_sim.core.params import default_params
    record_run(default_params(), tmp_path / "b", SpeedProfile.constant(400.0, 0.02),
               settle_revolutions=2)
    run = load_bag(tmp_path / "b")
    assert run.custom_data["rotor_rub_sim.settle_samples"] == "300"
    assert run.t[0] == pytest.approx(301 / FS, abs=1e-9)
    assert len(run.t) == 200


def test_fault_labels_are_stamped_in_seconds():
    """fault_labels' t is the labels message's stamp in s: a bag of a simulate run
    recorded from 0.0229 s has its labels with the first published block, whose last
    sample is on the 100 Hz grid at 0.03 s."""
    import tempfile
    from rotor_rub_sim.bag.analysis import fault_labels, load_bag
    from rotor_rub_sim.core.params import default_params
    from rotor_rub_sim.core.runs import simulate
    res = simulate(default_params(), 550.0, settle_revolutions=2, revolutions=2)
    with tempfile.TemporaryDirectory() as d:
        write_run_bag(res, Path(d) / "b")
        labels = fault_labels(Path(d) / "b")
        run = load_bag(Path(d) / "b")
    assert run.t[0] == pytest.approx(0.0229, abs=1e-12)
    assert [f["t"] for f in labels] == [pytest.approx(0.03, abs=1e-12)]


def test_disc_summary_poincare_points_in_um_and_mm_per_s():
    """disc_summary's Poincare lists are poincare_points' y in um and y' in mm/s: a 50 Hz
    tone y = 5 um sin(W t) with marks at each turn's quarter reads 5 um and 0 mm/s there,
    marks at each turn's start 0 um and 5e-6 W m/s = 1.5708 mm/s."""
    from rotor_rub_sim.bag.analysis import poincare_points
    w = 2 * np.pi * 50.0
    t = np.arange(2000) / FS
    probes = np.zeros((len(t), 8))
    probes[:, PROBE_FIELDS.index("y_turbine")] = 5e-6 * np.sin(w * t)
    for offset, y_um, ydot in ((0.25, 5.0, 0.0), (0.0, 0.0, 5e-6 * w * 1e3)):
        keys = (np.arange(1, 9) + offset) / 50.0
        run = _synthetic_run(t, probes, keys, w)
        d = disc_summary(run, "turbine")
        pts = poincare_points(run, "turbine")
        assert d["poincare_points"] == len(pts.t) == 8
        np.testing.assert_allclose(d["poincare_y_um"], pts.y * 1e6, rtol=1e-12)
        np.testing.assert_allclose(d["poincare_ydot_mm_s"], pts.ydot * 1e3, rtol=1e-12)
        np.testing.assert_allclose(d["poincare_y_um"], y_um, atol=1e-3)
        np.testing.assert_allclose(d["poincare_ydot_mm_s"], ydot, atol=2e-3)


def test_cascade_windows_step_one_sample_when_they_overlap_wholly():
    """overlap 1 (or so close to it that the step rounds to 0): the windows move one
    sample at a time, never zero: 120 samples of 100-sample windows give 21 windows."""
    from rotor_rub_sim.bag.analysis import cascade
    t = np.arange(120) / FS
    run = _synthetic_run(t, np.zeros((len(t), 8)), [], 300.0)
    for overlap in (1.0, 0.996):
        c = cascade(run, "turbine", window_s=0.01, overlap=overlap)
        np.testing.assert_allclose(c.t, (np.arange(21) + 50) / FS)


def test_ramp_disc_figures_by_hand():
    """_ramp_discs of a hand-made 1X track: per disc and axis the largest 1X (um) and its
    speed, and the phase lag of the first and of the last window (deg)."""
    from rotor_rub_sim.bag.segments import _ramp_discs
    from rotor_rub_sim.signals.tracking import OneXTrack
    channels = tuple(PROBE_FIELDS)
    amp = np.array([1.0, 4.0, 2.0])[:, None] * (1.0 + np.arange(8))[None, :] * 1e-6
    lag = np.array([10.0, 50.0, 80.0])[:, None] + 3.0 * np.arange(8)[None, :]
    track = OneXTrack(t=np.array([0.1, 0.2, 0.3]), speed=np.array([300.0, 350.0, 400.0]),
                      vector=amp * np.exp(-1j * np.radians(lag)), mean=np.zeros((3, 8)),
                      channels=channels)
    got = _ramp_discs(track)
    for disc in ("compressor", "turbine"):
        for ax in "xy":
            i = channels.index(f"{ax}_{disc}")
            d = got[disc]
            assert d[f"peak_1x_{ax}_um"] == pytest.approx(4.0 * (1 + i), rel=1e-12)
            assert d[f"peak_1x_{ax}_speed"] == 350.0
            assert d[f"phase_lag_{ax}_deg_start"] == pytest.approx(10.0 + 3 * i, abs=1e-9)
            assert d[f"phase_lag_{ax}_deg_end"] == pytest.approx(80.0 + 3 * i, abs=1e-9)


def test_the_bag_summaries_of_two_fixed_recordings_are_the_stored_ones():
    """A characterisation of the whole bag layer above the file format: a steady rub
    (table 1, 550 rad/s) and a noisy run-up with a lead and a hold (default rotor,
    300 -> 450 rad/s) recorded by record_run, then summary_dict (bag facts, discs,
    contacts, segments with their Bode data, windows) and a cascade: every figure equal
    to test/data/bag_summaries.json to 1e-7 (the tests above say the figures are right;
    this says none moved). After a deliberate change: `python test/bag_summary_golden.py`
    rewrites it, and its diff is the change to review."""
    import json
    from bag_summary_golden import GOLDEN, differences, summaries
    want = json.loads(GOLDEN.read_text(encoding="utf-8"))
    got = json.loads(json.dumps(summaries()))
    diff = differences(got, want)
    assert not diff, f"{len(diff)} figures differ from {GOLDEN.name}:\n" + "\n".join(diff[:20])


# ------------------------------------------- bag_rest@sixth's survivors, by class
def _bag_with_gap_and_repeat(tmp_path, topics=None):
    """Blocks 0 1 3 3 4 of five 100-sample blocks at 550 rad/s: block 2 missing (a gap of
    its 100 samples) and block 3 written twice (a looped recording repeats samples)."""
    blocks, disc_z = simulated_blocks(550.0, n_blocks=5, settle_blocks=1)
    kw = {} if topics is None else {"topics": topics}
    write_run_bag([blocks[i] for i in (0, 1, 3, 3, 4)], tmp_path / "b", sample_rate=FS,
                  disc_z=disc_z, **kw)
    return blocks


def test_load_bag_drops_repeated_samples_and_names_the_gap(tmp_path):
    """load_bag of a bag with a missing block and a repeated one: the samples once each,
    increasing (the repeats dropped, the forces aligned on them), the sample rate of the
    grid, and one gap from the missing block's neighbours' samples."""
    from rotor_rub_sim.bag.analysis import load_bag
    blocks = _bag_with_gap_and_repeat(tmp_path)
    run = load_bag(tmp_path / "b")
    want_t = np.concatenate([blocks[i].t for i in (0, 1, 3, 4)])
    np.testing.assert_allclose(run.t, want_t, rtol=0, atol=1e-12)
    np.testing.assert_allclose(run.normal, np.concatenate([blocks[i].normal
                                                           for i in (0, 1, 3, 4)]), atol=1e-9)
    assert run.sample_rate == pytest.approx(FS, rel=1e-9)
    assert len(run.gaps) == 1
    assert run.gaps[0] == pytest.approx((blocks[1].t[-1], blocks[3].t[0]), abs=1e-12)


def test_a_window_keeps_the_speed_samples_marks_and_gaps_inside_it(tmp_path):
    """BagRun.window(t0, t1): every sample, keyphasor mark and speed sample with
    t0 <= t <= t1 (the ones at both ends included), and the gaps starting within it, the
    one starting exactly at t1 too."""
    from rotor_rub_sim.bag.analysis import load_bag
    _bag_with_gap_and_repeat(tmp_path)
    run = load_bag(tmp_path / "b")
    t0, t1 = float(run.speed_t[0]), run.gaps[0][0]      # ~0.02 s and 0.03 s: block ends
    w = run.window(t0, t1)
    for times, got in ((run.t, w.t), (run.keyphasor, w.keyphasor), (run.speed_t, w.speed_t)):
        np.testing.assert_array_equal(got, times[(times >= t0) & (times <= t1)])
    np.testing.assert_array_equal(w.speed, run.speed[:len(w.speed_t)])
    assert len(w.speed_t) >= 1 and len(w.keyphasor) == 1 and w.t[-1] == t1
    assert w.gaps == run.gaps
    assert run.window(t0, t1 - 1e-6).gaps == []


def test_a_topic_the_bag_lacks_reads_as_no_rows_of_its_fields(tmp_path):
    """_blocks of a topic not recorded: no times and (0, fields - 1) data (its fields but
    the time); load_bag then gives zero forces and no contact at every sample."""
    from rotor_rub_sim.bag.analysis import _blocks, load_bag
    from rotor_rub_sim.wire.contract import load_contract
    _bag_with_gap_and_repeat(tmp_path, topics=["probes", "keyphasor", "speed"])
    t, data = _blocks(tmp_path / "b", "contact_forces")
    assert t.shape == (0,)
    assert data.shape == (0, len(load_contract()["contact_forces"].field_names) - 1)
    run = load_bag(tmp_path / "b")
    assert run.normal.shape == (len(run.t), 2) and not run.normal.any()
    assert not run.contact.any()


def test_a_speed_profile_takes_any_positive_speed():
    """Slow-roll speeds below 1 rad/s are speeds: 0.5 rad/s constant, a 0.2 -> 0.8 ramp."""
    assert SpeedProfile.constant(0.5, 1.0).start == 0.5
    assert SpeedProfile(0.2, 0.8, 0.1).duration == pytest.approx(6.0)


def test_contact_summary_of_a_single_sample_has_no_rate_per_revolution():
    """One sample in contact: one impact, no duration, so no revolutions and an impact
    rate of 0 (not a negative or infinite one)."""
    from rotor_rub_sim.bag.analysis import contact_summary
    t = np.array([0.1])
    run = _synthetic_run(t, np.zeros((1, 8)), [], 300.0)
    run.contact[0, 0] = True
    run.normal[0, 0] = 2.0
    (first, second) = contact_summary(run)
    assert (first["impacts"], first["impacts_per_revolution"]) == (1, 0.0)
    assert (second["impacts"], second["impacts_per_revolution"]) == (0, 0.0)
    assert first["peak_normal_N"] == first["mean_normal_N"] == 2.0


# ------------------------------------------- bag_rest@seventh's survivors, by class
def test_the_bag_layers_results_are_immutable_values():
    """The value types the bag layer returns are frozen dataclasses (a caller cannot
    change a result another holds): SpeedProfile, PoincarePoints, Cascade."""
    import dataclasses
    from rotor_rub_sim.bag.analysis import Cascade, PoincarePoints
    for cls in (SpeedProfile, PoincarePoints, Cascade):
        assert dataclasses.is_dataclass(cls) and cls.__dataclass_params__.frozen, cls
    c = Cascade("turbine", "y", np.zeros(1), np.zeros(1), np.zeros(2), np.zeros((1, 2)))
    with pytest.raises(dataclasses.FrozenInstanceError):
        c.disc = "compressor"


def test_force_samples_beyond_the_last_probe_sample_are_dropped(tmp_path, monkeypatch):
    """load_bag aligns the contact forces on the probe times: a force sample after the
    last probe sample (a recording whose probe topic lost its last block) is left out,
    the others land on their probe samples."""
    import rotor_rub_sim.bag.analysis as analysis
    _bag_with_gap_and_repeat(tmp_path)
    real = analysis._blocks
    t_probe = real(tmp_path / "b", analysis.probes_key(tmp_path / "b"))[0]

    def fewer_probes(path, key):
        t, data = real(path, key)
        return (t[:-100], data[:-100]) if key != "contact_forces" else (t, data)

    monkeypatch.setattr(analysis, "_blocks", fewer_probes)
    run = analysis.load_bag(tmp_path / "b")
    tf, forces = real(tmp_path / "b", "contact_forces")
    assert len(run.t) == len(t_probe) - 100 and tf[-1] > run.t[-1]
    np.testing.assert_allclose(run.normal[:, 0], forces[:len(run.t), 0], atol=1e-12)


# ------------------------------------------- bag_rest@eighth's survivors, by class
@pytest.mark.parametrize("bad", [0.0, -0.5, -100.0, math.inf, math.nan])
def test_block_samples_refuses_a_publish_rate_that_is_not_positive_and_finite(bad):
    """The samples per published block need a publish rate > 0 and finite: each other
    value is a ValueError naming the field (not a division by zero, nor a block of one
    sample from a negative rate)."""
    from rotor_rub_sim.bag.direct import block_samples
    with pytest.raises(ValueError, match=r"publish_rate = .*must be > 0 Hz"):
        block_samples(FS, bad)
    assert block_samples(FS, 100.0) == 100 and block_samples(FS, 3e4) == 1


def test_classify_points_hands_the_classifier_the_signal_lazily(monkeypatch):
    """classify_points passes the points, speed and settings, and the y signal as a
    callable giving (signal, sample rate) (the spectral vote asks for it only for an
    aperiodic answer); without a signal, None."""
    import rotor_rub_sim.bag.analysis as analysis
    seen = []
    monkeypatch.setattr(analysis, "classify",
                        lambda points, signal, speed, config: seen.append(
                            (points, signal, speed, config)) or "label")
    pts, y, cfg = np.zeros((3, 2)), np.arange(5.0), analysis.ClassifierConfig()
    assert analysis.classify_points(pts, y, FS, 300.0, cfg) == "label"
    points, signal, speed, config = seen[-1]
    assert points is pts and speed == 300.0 and config is cfg
    got_signal, got_rate = signal()
    assert got_signal is y and got_rate == FS
    analysis.classify_points(pts, None, FS, 300.0, cfg)
    assert seen[-1][1] is None


def test_poincare_points_take_every_mark_strictly_inside_the_record():
    """Marks strictly between the first and the last sample, the one in the last sample
    interval too; none at or outside the ends. y = 5 um sin(W t) at each."""
    from rotor_rub_sim.bag.analysis import poincare_points
    w = 2 * np.pi * 50.0
    t = np.arange(1000) / FS
    probes = np.zeros((len(t), 8))
    probes[:, PROBE_FIELDS.index("y_turbine")] = 5e-6 * np.sin(w * t)
    keys = np.array([t[0], 0.5 * (t[0] + t[1]), 0.05, 0.5 * (t[-2] + t[-1]), t[-1], 1.0])
    pts = poincare_points(_synthetic_run(t, probes, keys, w), "turbine")
    np.testing.assert_array_equal(pts.t, keys[1:4])
    np.testing.assert_allclose(pts.y, 5e-6 * np.sin(w * keys[1:4]), atol=1e-10)


def test_poincare_points_of_a_one_sample_window_are_empty():
    """A window holding one sample has no mark strictly inside it: empty times, y and
    y' (no spline through a single point is asked for)."""
    from rotor_rub_sim.bag.analysis import poincare_points
    t = np.arange(100) / FS
    run = _synthetic_run(t, np.zeros((100, 8)), [t[50]], 300.0).window(t[50], t[50])
    assert len(run) == 1
    pts = poincare_points(run, "turbine")
    assert pts.t.shape == pts.y.shape == pts.ydot.shape == (0,)


# ------------------------------------------- bag_rest@ninth's survivors, by class
@pytest.mark.parametrize("n, step", [(10, 1), (None, 1), ("max+1", 2), ("3max+1", 4)])
def test_bode_data_is_decimated_to_at_most_its_point_budget(n, step):
    """_bode_dict keeps every ceil(len / BODE_MAX_POINTS)-th window: a track within the
    budget whole, one window over it every second, 3 budgets + 1 every fourth; the
    first window always kept."""
    from rotor_rub_sim.bag.segments import BODE_MAX_POINTS, _bode_dict
    from rotor_rub_sim.signals.tracking import OneXTrack
    size = {None: BODE_MAX_POINTS, "max+1": BODE_MAX_POINTS + 1,
            "3max+1": 3 * BODE_MAX_POINTS + 1}.get(n, n)
    channels = tuple(PROBE_FIELDS)
    track = OneXTrack(t=np.arange(size) * 0.01, speed=200.0 + np.arange(size),
                      vector=np.ones((size, 8), complex), mean=np.zeros((size, 8)),
                      channels=channels)
    d = _bode_dict(track)
    np.testing.assert_array_equal(d["speed"], (200.0 + np.arange(size))[::step])
    assert len(d["t"]) == len(d["channels"]["y_turbine"]["amplitude_um"]) <= BODE_MAX_POINTS


def test_a_bags_clearance_is_its_own_discs_whatever_the_point_order():
    """BagRun.clearance(disc) is the clearance of the first convex point on that disc,
    also when the stored params list the turbine's point first; None without params or
    without a point on the disc."""
    t = np.arange(10) / FS
    run = _synthetic_run(t, np.zeros((10, 8)), [], 300.0)
    assert run.clearance("compressor") is None
    run.params = {"contact": {"convex_points": [{"disc": "turbine", "clearance": 3e-5},
                                                {"disc": "compressor", "clearance": 2e-5}]}}
    assert (run.clearance("compressor"), run.clearance("turbine")) == (2e-5, 3e-5)
    run.params = {"contact": {"convex_points": [{"disc": "turbine", "clearance": 3e-5}]}}
    assert run.clearance("compressor") is None


def test_a_bag_without_a_speed_topic_has_no_speed_samples(tmp_path):
    """load_bag of a bag recorded without /rotor/speed: no speed samples (not a phantom
    one at t = 0), so the running speed is unknown (NaN) at any time."""
    from rotor_rub_sim.bag.analysis import load_bag
    _bag_with_gap_and_repeat(tmp_path, topics=["probes", "keyphasor"])
    run = load_bag(tmp_path / "b")
    for a in (run.speed_t, run.speed, run.theta, run.accel):
        assert a.shape == (0,)
    assert np.isnan(run.speed_at(0.02))
