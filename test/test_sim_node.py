"""The ``rotor_sim`` node (rotor_rub_sim.nodes.sim_node), launch-free.

The node runs as a subprocess through its console script (as ``ros2 run``
starts it) with the shipped params file, on a private DDS domain per run
(localhost discovery). The test subscribes raw and decodes with
rotor_rub_sim.wire.messages. References, named in each test: the offline
``Simulator.advance`` and ``FrameBuilder`` (the direct bag path), the topic
contract (msg_configs/topics.yaml), core.params validation, rcl's argument
parser, and the wall clock.
"""
from __future__ import annotations

import importlib.util
import itertools
import math
import os
import signal
import subprocess
import sys
import threading
import time
from contextlib import contextmanager
from functools import partial
from pathlib import Path

import numpy as np
import pytest
import yaml

os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"

import rclpy  # noqa: E402
from rclpy.executors import SingleThreadedExecutor  # noqa: E402
from rclpy.parameter import Parameter, parameter_value_to_python  # noqa: E402
from rclpy.parameter_client import AsyncParameterClient  # noqa: E402
from rclpy.qos import DurabilityPolicy, ReliabilityPolicy  # noqa: E402

from rotor_rub_sim.signals.spectrum import amplitude_spectrum, dominant_lines  # noqa: E402
from rotor_rub_sim.wire.contract import load_contract  # noqa: E402
from rotor_rub_sim.nodes.qos import qos_profile  # noqa: E402
from rotor_rub_sim.core.params import ParamError, apply_overrides, default_params, \
    flatten  # noqa: E402
from rotor_rub_sim.core.simulator import Simulator  # noqa: E402
from rotor_rub_sim.wire import messages as m  # noqa: E402
from rotor_rub_sim.bag.direct import disc_positions  # noqa: E402
from rotor_rub_sim.wire.frames import FrameBuilder, ProbeNoise  # noqa: E402
from rotor_rub_sim.wire.recording import message_class  # noqa: E402
from rotor_rub_sim.nodes import sim_node  # noqa: E402
from rotor_rub_sim.core.params import ros_name  # noqa: E402
from rotor_rub_sim.nodes.sim_node import NODE_NAME, SIM_TOPICS, Pacer  # noqa: E402

REPO = Path(__file__).resolve().parents[1]
PARAMS_FILE = REPO / "msg_configs" / "rotor_sim.params.yaml"
CONTRACT = load_contract()
FS = 10_000.0
SPEED = 250.0
_SCRIPT = Path(sys.executable).with_name("rotor_sim")
NODE_CMD = [str(_SCRIPT)] if _SCRIPT.exists() else [sys.executable, "-m",
                                                     "rotor_rub_sim.nodes.sim_node"]
# one private domain per node run, derived from the pid (test_messages uses offset 0)
DOMAINS = (1 + (os.getpid() + 53 * i) % 200 for i in itertools.count(1))


# --------------------------------------------------------------------------- harness


def _arg(value) -> str:
    """A -p value as rcl reads it (YAML)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    return value if isinstance(value, str) else repr(value)


@contextmanager
def running_node(domain_id: int, log_path: Path, **overrides):
    """The node as a subprocess; yields the Popen, then stops it with SIGINT."""
    cmd = NODE_CMD + ["--ros-args", "--params-file", str(PARAMS_FILE)]
    for key, value in overrides.items():
        cmd += ["-p", f"{key}:={_arg(value)}"]
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain_id), PYTHONUNBUFFERED="1",
               ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
    with open(log_path, "w") as log:
        proc = subprocess.Popen(cmd, env=env, stdout=log, stderr=subprocess.STDOUT)
        try:
            yield proc
        finally:
            if proc.poll() is None:
                proc.send_signal(signal.SIGINT)
                try:
                    proc.wait(timeout=10)
                except subprocess.TimeoutExpired:
                    proc.kill()
                    proc.wait()


class Listener:
    """Raw subscriptions to the node's topics on a private context, spun in a thread."""

    def __init__(self, domain_id: int):
        self.context = rclpy.Context()
        rclpy.init(context=self.context, domain_id=domain_id)
        self.node = rclpy.create_node("rotor_sim_test_listener", context=self.context)
        self._lock = threading.Lock()
        self._data = {key: [] for key in SIM_TOPICS}
        for key in SIM_TOPICS:
            topic = CONTRACT[key]
            self.node.create_subscription(message_class(topic.type), topic.name,
                                          partial(self._store, key), qos_profile(topic),
                                          raw=True)
        self.params = AsyncParameterClient(self.node, NODE_NAME)
        self._executor = SingleThreadedExecutor(context=self.context)
        self._executor.add_node(self.node)
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._spin, daemon=True)
        self._thread.start()

    def _spin(self):
        while not self._stop.is_set():
            self._executor.spin_once(timeout_sec=0.02)

    def _store(self, key, raw):
        with self._lock:
            self._data[key].append((time.monotonic(), raw))

    def received(self, key) -> list[tuple[float, bytes]]:
        with self._lock:
            return list(self._data[key])

    def last_index(self) -> int:
        """Sample index of the newest received probe sample."""
        probes = self.received("probes")
        return block_indices(probes[-1][1])[-1] if probes else -1

    def wait(self, predicate, timeout: float, what: str):
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            value = predicate()
            if value:
                return value
            time.sleep(0.02)
        raise AssertionError(f"timed out after {timeout} s waiting for {what}")

    def call(self, future, timeout: float = 10.0):
        self.wait(future.done, timeout, "a parameter service reply")
        return future.result()

    def set(self, params: dict, atomically: bool = False) -> list:
        """Set parameters on the node; the SetParametersResult list (one if atomically)."""
        self.wait(lambda: self.params.services_are_ready(), 10.0, "parameter services")
        plist = [Parameter(k, value=v) for k, v in params.items()]
        if atomically:
            return [self.call(self.params.set_parameters_atomically(plist)).result]
        return list(self.call(self.params.set_parameters(plist)).results)

    def get(self, names: list[str]) -> dict:
        values = self.call(self.params.get_parameters(names)).values
        return {n: parameter_value_to_python(v) for n, v in zip(names, values)}

    def close(self):
        self._stop.set()
        self._thread.join(timeout=5)
        self._executor.remove_node(self.node)
        self.node.destroy_node()
        rclpy.shutdown(context=self.context)


def block_indices(raw: bytes) -> np.ndarray:
    """Sample indices k (t = k / fs) of a /rotor/probes message."""
    _, cols = m.decode_block("probes", raw)
    return np.rint(cols["t"] * FS).astype(np.int64)


def concat(received, key) -> dict[str, np.ndarray]:
    """All decoded columns of a block topic, concatenated in arrival order."""
    cols = [m.decode_block(key, raw)[1] for _, raw in received]
    return {name: np.concatenate([c[name] for c in cols]) for name in cols[0]}


def offline_block(k_last: int, speed: float = SPEED):
    """The offline reference: samples 1..k_last of a fresh Simulator (table1 params)."""
    return Simulator(default_params(), speed, FS).advance(k_last)


def stop(proc) -> int:
    proc.send_signal(signal.SIGINT)
    return proc.wait(timeout=10)


# --------------------------------------------------------------------------- runs


@pytest.fixture(scope="module")
def realtime(tmp_path_factory):
    """Default params at rate_factor 1, noise off: 6 s of wall time."""
    domain = next(DOMAINS)
    log = tmp_path_factory.mktemp("realtime") / "node.log"
    listener = Listener(domain)
    try:
        with running_node(domain, log) as proc:
            listener.wait(lambda: len(listener.received("probes")) > 5, 30, "the first blocks")
            graph = {t.key: listener.node.get_publishers_info_by_topic(t.name)
                     for t in CONTRACT}
            time.sleep(6.0)
            returncode = stop(proc)
        data = {key: listener.received(key) for key in SIM_TOPICS}
    finally:
        listener.close()
    return {"data": data, "graph": graph, "returncode": returncode, "log": log.read_text()}


@pytest.fixture(scope="module")
def fast(tmp_path_factory):
    """Probe noise (seed 11): rate_factor 1, then 0 for 30 s simulated, then 1000."""
    domain = next(DOMAINS)
    log = tmp_path_factory.mktemp("fast") / "node.log"
    listener = Listener(domain)
    try:
        with running_node(domain, log, probe_noise_std=1e-7, seed=11):
            listener.wait(lambda: listener.received("probes"), 30, "the first block")
            to_fast = listener.set({"rate_factor": 0.0})
            wall0, k0 = time.monotonic(), listener.last_index()
            listener.wait(lambda: listener.last_index() >= k0 + 30.2 * FS, 60, "30 s simulated")
            k1 = listener.last_index()
            fast_ratio = (k1 - k0) / FS / (time.monotonic() - wall0)
            to_slow = listener.set({"rate_factor": 1000.0})
            n_diag = len(listener.received("diagnostics"))
            warn = listener.wait(lambda: [s for _, raw in listener.received("diagnostics")[n_diag:]
                                          for s in m.decode("diagnostics", raw).status
                                          if s.level == 1], 6, "a WARN status")
            time.sleep(0.2)
        data = {key: listener.received(key) for key in SIM_TOPICS}
    finally:
        listener.close()
    return {"data": data, "fast_ratio": fast_ratio, "k_fast": (k0, k1),
            "set_results": to_fast + to_slow, "warn": warn[0], "log": log.read_text()}


BAD_UPDATES = {  # ROS name -> value the node must refuse
    "contact.convex_points.point1.clearance": -1e-5,   # out of the descriptor range
    "contact.restitution": 2.0,                        # out of the descriptor range
    "contact.convex_points.point2.clearance": 0.0,     # open bound: core ParamError
    "shaft.inner_radius": 0.03,                        # >= outer radius: core ParamError
    "sample_rate": 20_000.0,                           # read-only
}


@pytest.fixture(scope="module")
def runtime(tmp_path_factory):
    """Rate_factor 1: a speed ramp 250 -> 400 rad/s at 300 rad/s^2, bad updates, then
    convex point 1 disabled (fault injection off)."""
    domain = next(DOMAINS)
    log = tmp_path_factory.mktemp("runtime") / "node.log"
    listener = Listener(domain)
    marks = {}
    try:
        with running_node(domain, log):
            listener.wait(lambda: listener.received("probes"), 30, "the first block")
            time.sleep(0.6)
            marks["ramp"] = listener.last_index()
            ramp = listener.set({"speed_ramp_rate": 300.0, "speed": 400.0}, atomically=True)
            listener.wait(lambda: m.decode("speed", listener.received("speed")[-1][1])
                          .velocity[0] == 400.0, 10, "speed 400 rad/s")
            time.sleep(0.7)
            marks["bad"] = listener.last_index()
            bad = {name: listener.set({name: value})[0] for name, value in BAD_UPDATES.items()}
            after_bad = listener.get(list(BAD_UPDATES))
            time.sleep(0.5)
            marks["disable"] = listener.last_index()
            disable = listener.set({"contact.convex_points.point1.enabled": False})
            time.sleep(0.2)
            marks["disabled"] = listener.last_index()
            time.sleep(0.5)
        data = {key: listener.received(key) for key in SIM_TOPICS}
    finally:
        listener.close()
    return {"data": data, "marks": marks, "ramp": ramp, "bad": bad, "after_bad": after_bad,
            "disable": disable, "log": log.read_text()}


# --------------------------------------------------------------------------- interfaces


def test_publishes_exactly_the_contract_topics(realtime):
    """Contract msg_configs/topics.yaml: rotor_sim has one publisher on each simulator
    topic (none on the diagnosis topics), of the contract type, reliability and durability."""
    for topic in CONTRACT:
        infos = [i for i in realtime["graph"][topic.key] if i.node_name == NODE_NAME]
        if topic.key == "tf_static":       # published where tf2_msgs is installed
            assert len(infos) == int(importlib.util.find_spec("tf2_msgs") is not None)
            continue
        if topic.key not in SIM_TOPICS:
            assert not infos, topic.key
            continue
        assert len(infos) == 1, (topic.key, realtime["graph"][topic.key])
        info = infos[0]
        assert info.topic_type == topic.type
        assert info.qos_profile.reliability == ReliabilityPolicy[topic.qos["reliability"].upper()]
        assert info.qos_profile.durability == DurabilityPolicy[topic.qos["durability"].upper()]


def test_publish_rate_within_5_percent(realtime):
    """Wall clock: /rotor/probes arrives at publish_rate (100 Hz) within 5 % over 6 s."""
    times = np.array([t for t, _ in realtime["data"]["probes"]])
    times = times[times > times[0] + 0.5]      # past start-up
    rate = (len(times) - 1) / (times[-1] - times[0])
    assert rate == pytest.approx(100.0, rel=0.05)


def test_simulated_time_follows_wall_clock(realtime):
    """Wall clock x rate_factor 1: simulated seconds per wall second within 2 %, and the
    diagnostics report it (status 'rotor_sim: simulator', hardware_id the rig's, level OK)."""
    probes = realtime["data"]["probes"]
    (w0, r0), (w1, r1) = probes[50], probes[-1]
    ratio = (block_indices(r1)[-1] - block_indices(r0)[-1]) / FS / (w1 - w0)
    assert ratio == pytest.approx(1.0, rel=0.02)
    statuses = [s for _, raw in realtime["data"]["diagnostics"]
                for s in m.decode("diagnostics", raw).status]
    assert len(statuses) >= 5 and {s.hardware_id for s in statuses} == {"rotor_rig"}
    assert {s.name for s in statuses} == {"rotor_sim: simulator"}
    values = {kv.key: kv.value for kv in statuses[-1].values}
    assert statuses[-1].level == 0
    assert float(values["realtime_factor"]) == pytest.approx(1.0, rel=0.05)
    for key in ("lag_s", "samples_produced", "contact_events", "fixed_point_failures"):
        assert key in values


def test_data_equals_offline_simulator(realtime):
    """Offline Simulator.advance of the same params (table1, 250 rad/s, noise off): the
    node's probes and contact forces agree to rtol 1e-8, contact flags exactly."""
    probes = concat(realtime["data"]["probes"], "probes")
    forces = concat(realtime["data"]["contact_forces"], "contact_forces")
    kp = np.rint(probes["t"] * FS).astype(np.int64)
    kf = np.rint(forces["t"] * FS).astype(np.int64)
    # each topic's samples are one unbroken run; the two subscriptions may match the
    # publisher a block or two apart at start-up (seen under load), so compare where both
    # have data, which must be nearly all of it
    for k in (kp, kf):
        np.testing.assert_array_equal(np.diff(k), 1)
    k = np.intersect1d(kp, kf)
    assert len(k) >= 0.9 * max(len(kp), len(kf)), (len(k), len(kp), len(kf))
    ip, jf = np.searchsorted(kp, k), np.searchsorted(kf, k)
    ref = offline_block(int(k[-1]))
    rows = k - 1
    for i, name in enumerate(CONTRACT["probes"].field_names[1:]):
        want = ref.probes[rows, i]
        np.testing.assert_allclose(probes[name][ip], want, rtol=1e-8,
                                   atol=1e-8 * np.abs(ref.probes).max(), err_msg=name)
    for j in range(2):
        scale = max(ref.normal[:, j].max(), 1e-300)
        np.testing.assert_allclose(forces[f"normal_{j + 1}"][jf], ref.normal[rows, j],
                                   rtol=1e-8, atol=1e-8 * scale)
        np.testing.assert_array_equal(forces[f"contact_{j + 1}"][jf], ref.contact[rows, j])
    assert ref.contact[rows, 0].any(), "the reference run must rub at 250 rad/s"


def test_stamps_are_simulated_time(realtime):
    """Contract: header stamps and /clock are simulated time; a block's stamp is its first
    sample, /clock the last sample of each block."""
    probes = realtime["data"]["probes"]
    clocks = [m.time_to_ns(m.decode("clock", raw).clock) for _, raw in realtime["data"]["clock"]]
    last = {}
    for _, raw in probes:
        stamp, cols = m.decode_block("probes", raw)
        ns = np.rint(cols["t"] * 1e9).astype(np.int64)
        assert stamp == ns[0]
        last[int(ns[-1])] = True
    assert clocks == sorted(clocks) and clocks[-1] < 60 * 10**9   # not the wall epoch
    assert sum(c in last for c in clocks) >= len(clocks) - 2      # edges may be cut off


def test_clean_exit_on_sigint(realtime):
    """ros2 run semantics: Ctrl-C (SIGINT) ends the node with exit code 0."""
    assert realtime["returncode"] == 0, realtime["log"]


# --------------------------------------------------------------------------- pacing


def test_30_s_of_blocks_without_gap_or_overlap(fast):
    """Sample grid t = k / fs (core.simulator): across 30 s of blocks (as fast as possible,
    then unable to keep up) the indices run k, k+1, ... with no gap or repeat, on both
    block topics."""
    for key in ("probes", "contact_forces"):
        k = np.rint(concat(fast["data"][key], key)["t"] * FS).astype(np.int64)
        assert k[-1] - k[0] >= 30 * FS
        np.testing.assert_array_equal(np.diff(k), 1)


def test_rate_factor_zero_runs_faster_than_real_time(fast):
    """rate_factor 0 = as fast as it can: well above real time (wall clock; set at run
    time)."""
    assert fast["set_results"][0].successful
    assert fast["fast_ratio"] > 3.0


def test_cannot_keep_up_is_reported_and_slows_time(fast):
    """rate_factor 1000 is beyond the CPU: a WARN status of rotor_sim and a log line say
    so, and the achieved factor is below the request (simulated time slowed)."""
    assert all(r.successful for r in fast["set_results"])
    status = fast["warn"]
    values = {kv.key: kv.value for kv in status.values}
    assert status.name == "rotor_sim: simulator" and "cannot keep up" in status.message
    assert 0.0 < float(values["realtime_factor"]) < 1000.0
    assert int(values["slowdowns"]) >= 1
    assert "cannot keep up" in fast["log"]


def test_same_seed_gives_the_same_noisy_data(fast):
    """FrameBuilder(ProbeNoise(1e-7, seed 11)) over the offline Simulator (the direct bag
    path): the node's noisy probes equal it (noise-free part to rtol 1e-8); seed 12 differs
    by the noise."""
    probes = concat(fast["data"]["probes"], "probes")
    k = np.rint(probes["t"] * FS).astype(np.int64)
    keep = k <= fast["k_fast"][1]                       # the first ~30 s received
    probes, k = {name: col[keep] for name, col in probes.items()}, k[keep]
    ref = offline_block(int(k[-1]))
    model = Simulator(default_params(), SPEED, FS).model

    def noisy(seed):
        builder = FrameBuilder(FS, disc_positions(model), ProbeNoise(1e-7, seed))
        raw = next(data for key, _, data in builder.messages(ref) if key == "probes")
        return m.decode_block("probes", raw)[1]

    same, other = noisy(11), noisy(12)
    atol = 1e-8 * np.abs(ref.probes).max()
    for name in CONTRACT["probes"].field_names[1:]:
        np.testing.assert_allclose(probes[name], same[name][k - 1], rtol=1e-8, atol=atol)
        assert np.abs(probes[name] - other[name][k - 1]).mean() > 0.5e-7


def test_pacer_counts_due_blocks_and_gives_up_a_debt():
    """Pacer (sim_node): block j is due j / publish_rate after the anchor and ends at
    sample floor(j * rate_factor * fs / publish_rate); a late tick gets every due block;
    beyond lag_limit behind it re-anchors at the current sample (a slowdown)."""
    pacer = Pacer(FS, 100.0, 2.0, now=100.0, index=0, lag_limit=0.25)
    assert pacer.next_block_end(100.001) is None          # nothing due yet
    ends = []
    while (end := pacer.next_block_end(100.031)) is not None:   # a tick 3 periods in
        ends.append(end)
        pacer.block_done()
    assert ends == [200, 400, 600]
    assert not pacer.settle(100.031, 600)
    assert pacer.settle(100.5, 600)                         # 0.47 s behind: give up
    assert pacer.slowdowns == 1 and pacer.next_block_end(100.51) == 800
    assert Pacer(FS, 100.0, 0.0, now=0.0).next_block_end(5.0) is None


# --------------------------------------------------------------------------- runtime changes


def test_speed_ramp_on_speed_topic(runtime):
    """Simulator.set_speed(400, 300 rad/s^2): /rotor/speed goes 250 -> 400 rad/s in 0.5 s
    of simulated time with effort (acceleration) 300 rad/s^2 in between."""
    assert runtime["ramp"][0].successful
    msgs = [m.decode("speed", raw) for _, raw in runtime["data"]["speed"]]
    v = np.array([x.velocity[0] for x in msgs])
    t = np.array([m.time_to_ns(x.header.stamp) for x in msgs]) / 1e9
    a = np.array([x.effort[0] for x in msgs])
    assert v[0] == SPEED and v[-1] == 400.0 and np.all(np.diff(v) >= 0)
    inside = (v > SPEED) & (v < 400.0)
    assert np.allclose(a[inside], 300.0)
    start, end = t[np.flatnonzero(v == SPEED)[-1]], t[np.flatnonzero(v == 400.0)[0]]
    assert end - start == pytest.approx(0.5, abs=0.015)   # within a block


def test_speed_ramp_in_probe_frequency(runtime):
    """1X line (analysis.spectrum.dominant_lines): x_compressor peaks at 250/2pi Hz before
    the ramp and at 400/2pi Hz after it, within 0.3 Hz."""
    probes = concat(runtime["data"]["probes"], "probes")
    k = np.rint(probes["t"] * FS).astype(np.int64)
    x = probes["x_compressor"]
    before = x[(k > runtime["marks"]["ramp"] - 5000) & (k <= runtime["marks"]["ramp"])]
    after = x[(k > runtime["marks"]["bad"] - 5000) & (k <= runtime["marks"]["bad"])]
    for signal_, speed in ((before, SPEED), (after, 400.0)):
        assert len(signal_) == 5000
        line = dominant_lines(amplitude_spectrum(signal_, FS), 1)[0]
        assert line.frequency_hz == pytest.approx(speed / (2 * math.pi), abs=0.3)


def test_bad_updates_are_rejected_with_their_reason(runtime):
    """rclpy descriptors (range, read-only) and core.params validation: each bad update
    is refused; a core rejection carries str(ParamError) as its reason."""
    bad = runtime["bad"]
    assert not any(r.successful for r in bad.values())
    for name in ("contact.convex_points.point1.clearance", "contact.restitution"):
        assert name in bad[name].reason and "out of range" in bad[name].reason
    for name, path in (("contact.convex_points.point2.clearance",
                        "contact.convex_points.1.clearance"),
                       ("shaft.inner_radius", "shaft.inner_radius")):
        with pytest.raises(ParamError) as exc:
            apply_overrides(default_params(), {path: BAD_UPDATES[name]})
        assert bad[name].reason == str(exc.value)
    assert "read-only" in bad["sample_rate"].reason


def test_node_keeps_running_unchanged_after_rejection(runtime):
    """After the refused updates the parameters keep their table1 values and the node
    keeps publishing contiguous blocks."""
    defaults = {ros_name(p): v for p, v in flatten(default_params()).items()}
    defaults["sample_rate"] = FS
    assert runtime["after_bad"] == {name: defaults[name] for name in BAD_UPDATES}
    k = np.rint(concat(runtime["data"]["probes"], "probes")["t"] * FS).astype(np.int64)
    np.testing.assert_array_equal(np.diff(k), 1)
    assert k[-1] - runtime["marks"]["bad"] > 0.5 * FS, (k[-1], runtime["marks"])


def test_disabling_a_convex_point_removes_its_force(runtime):
    """Fault injection (contact.convex_points.point1.enabled = false): normal force 1
    is zero from the change on; it was rubbing before."""
    assert runtime["disable"][0].successful
    forces = concat(runtime["data"]["contact_forces"], "contact_forces")
    k = np.rint(forces["t"] * FS).astype(np.int64)
    marks = runtime["marks"]
    assert forces["normal_1"][k <= marks["disable"]].max() > 0
    assert np.all(forces["normal_1"][k > marks["disabled"]] == 0)
    assert np.all(forces["contact_1"][k > marks["disabled"]] == 0)


# --------------------------------------------------------------------------- parameters


def test_numeric_tokens_fail_the_rcl_argument_parser_and_mapped_names_pass():
    """rcl arguments.c (-p rule): 'supports.0.stiffness' is refused ("Expecting token or
    wildcard"); every mapped model parameter name parses."""
    with pytest.raises(Exception, match="Expecting token"):
        rclpy.Context().init(["--ros-args", "-p", "supports.0.stiffness:=1.0"])
    args = ["--ros-args"]
    for path, value in flatten(default_params()).items():
        args += ["-p", f"{ros_name(path)}:={_arg(value)}"]
    context = rclpy.Context()
    context.init(args)
    context.try_shutdown()


def test_params_file_holds_the_table1_defaults():
    """data/table1.yaml (core.params.default_params) and NODE_PARAMETERS: the shipped
    msg_configs/rotor_sim.params.yaml holds exactly those values under rotor_sim."""
    with open(PARAMS_FILE) as fh:
        tree = yaml.safe_load(fh)["rotor_sim"]["ros__parameters"]
    got = flatten(tree)
    want = {ros_name(p): v for p, v in flatten(default_params()).items()}
    want.update({s.path: s.default for s in sim_node.NODE_PARAMETERS})
    assert got == want


def test_descriptor_ranges_agree_with_core_validation():
    """core.params validation: inside each declared range is accepted, beyond it refused,
    an open bound refused (that is why open bounds reach ParamError)."""
    base = default_params()
    paths = {ros_name(p): p for p in flatten(base)}
    for name, spec, default in sim_node.parameter_rows(base):
        if name not in paths or spec.kind != "float" or not spec.bounded:
            continue
        path = paths[name]
        apply_overrides(base, {path: default})
        if spec.low is not None:
            with pytest.raises(ParamError):
                apply_overrides(base, {path: spec.low - 1e-6 * max(1.0, abs(spec.low))})
            if spec.low_open:
                with pytest.raises(ParamError):
                    apply_overrides(base, {path: spec.low})
        if spec.high is not None:
            with pytest.raises(ParamError):
                apply_overrides(base, {path: spec.high + 1e-6 * max(1.0, abs(spec.high))})
            if spec.high_open:
                with pytest.raises(ParamError):
                    apply_overrides(base, {path: spec.high})


@pytest.fixture()
def context():
    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=next(DOMAINS))
    yield ctx
    ctx.try_shutdown()


def test_every_model_parameter_is_declared_with_a_descriptor(context):
    """core.params.flatten(table1): every leaf is a declared parameter of the node with a
    description, and a FloatingPointRange where a range applies."""
    node = sim_node.SimNode(context=context)
    try:
        for name, spec, _ in sim_node.parameter_rows(default_params()):
            d = node.describe_parameter(name)
            assert d.description and spec.unit in d.description
            assert bool(d.floating_point_range) == (spec.kind == "float" and spec.bounded), name
            assert d.read_only == (not spec.runtime), name
        assert node.describe_parameter("sample_rate").read_only
    finally:
        node.destroy_node()


def test_bad_start_parameter_is_refused(context):
    """core.params validation at start-up: inner radius >= outer radius raises ParamError
    (main() turns it into one line and exit code 2)."""
    with pytest.raises(ParamError, match="shaft.inner_radius"):
        sim_node.SimNode(context=context,
                         parameter_overrides=[Parameter("shaft.inner_radius", value=0.03)])


def test_fault_parameters_at_runtime(context):
    """The faults group through ROS parameters: a bad value is refused with the core's
    one-line ParamError (a crack element beyond the mesh included) and the node keeps its
    parameters; a good update switches the fault on in the running simulator."""
    node = sim_node.SimNode(context=context)
    try:
        bad = node.set_parameters([Parameter("faults.crack.depth_ratio", value=0.7)])[0]
        assert not bad.successful and "faults.crack.depth_ratio" in bad.reason   # descriptor
        bad = node.set_parameters([Parameter("faults.misalignment.type", value="diagonal")])[0]
        with pytest.raises(ParamError) as exc:
            apply_overrides(default_params(), {"faults.misalignment.type": "diagonal"})
        assert not bad.successful and bad.reason == str(exc.value)
        bad = node.set_parameters([Parameter("faults.crack.element", value=3)])[0]
        assert not bad.successful and "must be < 3" in bad.reason
        assert node.get_parameter("faults.crack.element").value == 1
        ok = node.set_parameters_atomically([
            Parameter("faults.crack.enabled", value=True),
            Parameter("faults.crack.depth_ratio", value=0.3),
            Parameter("faults.cross_coupling.enabled", value=True),
            Parameter("faults.cross_coupling.stiffness", value=1.0e4)])
        assert ok.successful
        crack = node._sim.params["faults"]["crack"]
        assert crack["enabled"] and crack["depth_ratio"] == 0.3
        assert node._sim.faults.columns == 2 and node._sim.model.cross_coupling is not None
    finally:
        node.destroy_node()


def test_a_diverged_run_holds_reports_error_and_restarts_on_an_update(context):
    """A crack of 0.4 D (Mayes) makes the default rotor parametrically unstable at
    700 rad/s: the response grows until the state is no longer finite (~2.6 s simulated).
    The node publishes no non-finite sample, holds simulated time, says ERROR with the
    core's DivergenceError text, keeps serving parameters, and a model update restarts
    the rotor from rest."""
    published = []
    node = sim_node.SimNode(context=context, parameter_overrides=[
        Parameter("speed", value=700.0), Parameter("rate_factor", value=0.0),
        Parameter("faults.crack.enabled", value=True),
        Parameter("faults.crack.depth_ratio", value=0.4)])
    try:
        publish = node._publish

        def checked(blocks):
            published.extend(bool(np.isfinite(b.probes).all()) for b in blocks)
            publish(blocks)
        node._publish = checked
        deadline = time.monotonic() + 60.0
        while node.diverged is None and time.monotonic() < deadline:
            time.sleep(0.05)
        assert node.diverged is not None and "diverged" in node.diverged
        assert node.failure is None and node._pacing.is_alive()
        held = node._sim.sample_index
        assert 2.0 < held / FS < 3.5
        time.sleep(0.3)
        assert node._sim.sample_index == held            # simulated time held
        assert published and all(published)             # nothing non-finite went out
        with node._lock:
            node._report()                               # the status says why (no crash)
        ok = node.set_parameters([Parameter("faults.crack.depth_ratio", value=0.1)])[0]
        assert ok.successful and node.diverged is None
        deadline = time.monotonic() + 30.0
        while node._sim.sample_index < held + 2000 and time.monotonic() < deadline:
            time.sleep(0.05)
        assert node._sim.sample_index >= held + 2000
        with node._lock:
            assert np.isfinite(node._sim.z).all()
        assert all(published)
    finally:
        node.destroy_node()
