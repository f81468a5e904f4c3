"""rotor_replay: the bag's messages republished raw, in order, with the recorded
spacing (scaled by the rate factor), topic remaps, a generated /clock."""

import collections
import threading
import time

import numpy as np
import pytest

from recording_support import REFERENCE, NodeProcess, RosSession

from rotor_rub_sim.wire.contract import load_contract  # noqa: E402

from rotor_rub_sim.nodes.qos import qos_profile  # noqa: E402
from rotor_rub_sim.wire import messages as m  # noqa: E402
from rotor_rub_sim.bag.info import bag_info  # noqa: E402
from rotor_rub_sim.bag.reader import read_bag  # noqa: E402
from rotor_rub_sim.wire.recording import message_class  # noqa: E402
from rotor_rub_sim.nodes.replay_node import Schedule, parse_remaps  # noqa: E402

CONTRACT = load_contract()
BAG = REFERENCE / "steady_550"


def test_schedule_scales_recorded_spacing():
    """Deadline = wall0 + (stamp - stamp0) / rate."""
    s = Schedule(1_000_000_000, 2.0, wall0=10.0)
    assert s.due(1_000_000_000) == 10.0
    assert s.due(1_500_000_000) == pytest.approx(10.25)
    with pytest.raises(ValueError):
        Schedule(0, 0.0)


def test_schedule_shifts_instead_of_bursting():
    """A message found 0.2 s late moves the schedule: the next one keeps its spacing."""
    s = Schedule(0, 1.0, wall0=0.0, max_lag=0.05)
    stop = threading.Event()
    assert s.wait(10_000_000, stop, now=0.21)
    assert s.reanchors == 1 and s.due(20_000_000) == pytest.approx(0.22)
    assert s.wait(20_000_000, stop, now=0.23) and s.reanchors == 1  # 10 ms late: no shift


def test_parse_remaps():
    assert parse_remaps(["/rotor/probes:=/x/probes", ""]) == {"/rotor/probes": "/x/probes"}
    with pytest.raises(ValueError):
        parse_remaps(["/rotor/probes=/x"])


class _Listener:
    """Raw subscriptions recording (topic, bytes, monotonic receive time)."""

    def __init__(self, session, names_types):
        self.got = []
        self._lock = threading.Lock()
        for name, (msgtype, qos) in names_types.items():
            session.node.create_subscription(message_class(msgtype), name, self._cb(name),
                                             qos, raw=True)

    def _cb(self, name):
        def on(data):
            with self._lock:
                self.got.append((name, data, time.monotonic()))
        return on


def _contract_subs(keys, rename=None):
    rename = rename or {}
    return {rename.get(CONTRACT[k].name, CONTRACT[k].name):
            (CONTRACT[k].type, qos_profile({**CONTRACT[k].qos, "depth": 1000})) for k in keys}


def _expected(start_offset, duration, topics=None):
    info = bag_info(BAG)
    t0 = info.start_ns + int(start_offset * 1e9)
    t1 = t0 + int(duration * 1e9)
    return [x for x in read_bag(BAG, topics=topics) if t0 <= x.stamp_ns <= t1]


def _assert_spacing(t, s, rate, span=0.1):
    """Receive-time spans over ``span`` s = recorded spans / rate (median ratio within
    20 %), and the whole playback lasts the recorded time / rate (25 % + 50 ms).

    Loose on purpose: on a loaded 2-core machine either process stalls for tens of ms
    now and then (the replay absorbs a stall by shifting its schedule, tested exactly
    above); the bugs this catches -- a burst, the wrong rate, no pacing -- are off by
    far more."""
    lag = max(1, int(np.ceil(span / (np.median(np.diff(s)) / rate))))
    ratio = (t[lag:] - t[:-lag]) / ((s[lag:] - s[:-lag]) / rate)
    assert 0.8 < np.median(ratio) < 1.25, ratio
    expected = (s[-1] - s[0]) / rate
    assert abs((t[-1] - t[0]) - expected) <= 0.25 * expected + 0.1


def _replay(listener_keys, rename=None, timeout=30, bag=BAG, **params):
    session = RosSession("test_listener")
    try:
        listener = _Listener(session, _contract_subs(listener_keys, rename))
        session.spin_in_background()
        node = NodeProcess("replay_node", bag=str(bag), wait_for_subscribers=1, start_delay=0.5,
                           **params)
        try:
            assert node.wait(timeout) == 0, node.output
        finally:
            node.kill()
        time.sleep(0.2)
        return listener.got, node.output
    finally:
        session.close()


def test_replay_republishes_in_order_with_recorded_spacing():
    """Every message of the played span arrives (raw bytes equal), per-topic order as in
    the bag, and arrival times follow the recorded stamps at rate 1."""
    keys = list(CONTRACT.record_default)
    got, out = _replay(keys, start_offset=0.2, duration=0.6)
    want = _expected(0.2, 0.6)
    by_topic = collections.defaultdict(list)
    for name, data, _ in got:
        by_topic[name].append(data)
    for topic in {w.topic for w in want}:
        assert by_topic[topic] == [w.data for w in want if w.topic == topic], topic
    # spacing: receive time - first receive time vs stamp - first stamp (probes blocks)
    stamps = {w.data: w.stamp_ns for w in want if w.topic == "/rotor/probes"}
    rx = [(stamps[d], t) for n, d, t in got if n == "/rotor/probes"]
    s = np.array([r[0] for r in rx]) * 1e-9
    t = np.array([r[1] for r in rx])
    _assert_spacing(t, s, rate=1.0)


def test_replay_rate_remap_and_generated_clock():
    """rate 4, /rotor/probes remapped, only probes played: spacing / 4, messages on the new
    name, and a /clock generated from the bag time (the bag's own /clock not played)."""
    rename = {"/rotor/probes": "/replayed/probes"}
    got, out = _replay(["probes", "clock"], rename=rename, rate=4.0, start_offset=0.1,
                       duration=0.8, topics=["probes"], remap=["/rotor/probes:=/replayed/probes"],
                       clock_rate=50.0)
    want = _expected(0.1, 0.8, topics=["probes"])
    probes = [(d, t) for n, d, t in got if n == "/replayed/probes"]
    assert [d for d, _ in probes] == [w.data for w in want]
    _assert_spacing(np.array([t for _, t in probes]),
                    np.array([w.stamp_ns for w in want]) * 1e-9, rate=4.0)
    clock = [m.decode("clock", d).clock for n, d, _ in got if n == "/clock"]
    ns = np.array([c.sec * 1_000_000_000 + c.nanosec for c in clock])
    assert len(ns) >= 0.8 * 50 * 0.9
    assert np.all(np.diff(ns) == 20_000_000)  # 50 Hz of bag time
    assert ns[0] == bag_info(BAG).start_ns + 100_000_000



def test_replay_of_a_damaged_bag_names_the_damage_and_plays_the_rest(tmp_path):
    """16 flipped bytes in one chunk (issue 15): the replay warns with the byte range and
    log times of the damaged chunk and publishes every message of the other chunks
    (it used to stop silently at the damage and exit 0)."""
    import shutil

    from rotor_rub_sim.bag.scan import scan_file
    bag = tmp_path / "steady_550"
    shutil.copytree(BAG, bag)
    file = bag / "steady_550_0.mcap"
    data = bytearray(file.read_bytes())
    hit = scan_file(file).chunks[0]
    mid = (hit.offset + hit.end) // 2
    data[mid:mid + 16] = bytes(b ^ 0xFF for b in data[mid:mid + 16])
    file.write_bytes(bytes(data))
    want = list(read_bag(bag, topics=["probes"], on_damage=lambda *a: None))
    got, out = _replay(["probes"], bag=bag, rate=4.0, topics=["probes"])
    assert f"bytes {hit.offset}..{hit.end}" in out and "skipping damaged part" in out, out
    assert "1 damaged stretch(es) skipped" in out
    assert [d for n, d, _ in got if n == "/rotor/probes"] == [w.data for w in want]
    assert want and want[0].stamp_ns > hit.start_ns
