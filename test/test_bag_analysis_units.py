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
