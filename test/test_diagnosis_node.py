"""The rotor_diagnosis node on a private DDS domain.

Claims: fed the contract messages of a steady run, (1) from a small test
publisher (FrameBuilder bytes, 0.5 um probe noise) and (2) from the real
``rotor_sim`` node, the node's /diagnostics say what the offline reference says
for the same parameters: the motion type of each disc equals the shared
classifier's on the core's exact Poincaré points (simulate()), and the rub is
located at the disc whose convex point the core reports in contact. It also
publishes the spectra and Poincaré points on the contract topics.
"""
from __future__ import annotations

import os

os.environ["ROS_DOMAIN_ID"] = str(1 + os.getpid() % 200)        # private domain per run
os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"

import json  # noqa: E402
import math  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402
import pytest  # noqa: E402

rclpy = pytest.importorskip("rclpy")
import rclpy.executors  # noqa: E402
from rclpy.node import Node  # noqa: E402
from sensor_msgs.msg import JointState, PointCloud2, TimeReference  # noqa: E402
from diagnostic_msgs.msg import DiagnosticArray  # noqa: E402

from rotor_rub_sim.signals.classify import ClassifierConfig, classify  # noqa: E402
from rotor_rub_sim.wire.contract import load_contract  # noqa: E402
from rotor_rub_sim.nodes.qos import qos_profile  # noqa: E402
from rotor_rub_sim.core.params import default_params  # noqa: E402
from rotor_rub_sim.core.simulator import Simulator  # noqa: E402
from rotor_rub_sim.core.runs import simulate
from rotor_rub_sim.wire import messages as msgs  # noqa: E402
from rotor_rub_sim.wire.frames import FrameBuilder, ProbeNoise  # noqa: E402
from rotor_rub_sim.nodes.domains import quiet_domain  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
SIM_NODE = ROOT / "rotor_rub_sim" / "nodes" / "sim_node.py"
SPEED = 250.0          # rad/s: the compressor disc rubs, the turbine disc does not (table1)
FS = 10_000.0
WINDOW = 32            # revolutions (small, to keep the test short)
DELTA_REF = 2.0e-5


def _env() -> dict:
    env = dict(os.environ)
    env["OPENBLAS_NUM_THREADS"] = "1"
    return env


def _start(module: str, *params: str) -> subprocess.Popen:
    args = [sys.executable, "-m", module, "--ros-args"]
    for p in params:
        args += ["-p", p]
    return subprocess.Popen(args, env=_env(), stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                            text=True)


def _stop(proc: subprocess.Popen) -> str:
    if proc.poll() is None:
        proc.terminate()
        try:
            proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
    return proc.stdout.read() if proc.stdout else ""


def _offline(settle_revolutions: float):
    """Offline reference: simulate() over the same revolutions, classify the exact points."""
    res = simulate(default_params(), SPEED, settle_revolutions=settle_revolutions,
                   revolutions=WINDOW, sample_rate=FS)
    cfg = ClassifierConfig(scale=(DELTA_REF, SPEED * DELTA_REF))
    labels = {d: classify(np.stack(res.poincare(d), axis=1), config=cfg).label
              for d in ("compressor", "turbine")}
    rub = {c["disc"]: c["contact_fraction"] > 0 for c in res.contact_summary()}
    return labels, rub


@pytest.fixture(scope="module")
def domain():
    """This run's private domain (pid-derived unless taken), also for the subprocesses."""
    dom = quiet_domain(int(os.environ["ROS_DOMAIN_ID"]), listen_s=0.7,
                       probe_name="diagnosis_test_domain_probe")
    os.environ["ROS_DOMAIN_ID"] = str(dom)
    return dom


class _Listener:
    """Test-side node: the diagnosis node's outputs, and publishers of its inputs."""

    def __init__(self, domain_id: int):
        self.context = rclpy.context.Context()
        rclpy.init(context=self.context, domain_id=domain_id)
        self.node = Node("test_diagnosis_listener", context=self.context)
        self.executor = rclpy.executors.SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        contract = load_contract()
        self.diagnostics: list = []
        self.clouds: dict = {}
        self.node.create_subscription(DiagnosticArray, contract["diagnostics"].name,
                                      self._on_diag, qos_profile(contract["diagnostics"]),
                                      raw=True)
        for key in ("spectrum_compressor", "spectrum_turbine", "poincare_compressor",
                    "poincare_turbine"):
            self.node.create_subscription(PointCloud2, contract[key].name,
                                          lambda data, k=key: self.clouds.__setitem__(k, data),
                                          qos_profile(contract[key]), raw=True)
        types = {"probes": PointCloud2, "keyphasor": TimeReference, "speed": JointState}
        self.pubs = {k: self.node.create_publisher(t, contract[k].name, qos_profile(contract[k]))
                     for k, t in types.items()}

    def _on_diag(self, data: bytes) -> None:
        msg = msgs.decode("diagnostics", data)
        for st in msg.status:
            if st.name.startswith("rotor_diagnosis: "):
                values = {kv.key: kv.value for kv in st.values}
                self.diagnostics.append((st.name.split(": ")[-1], int(st.level), st.message,
                                         values))

    def spin(self, seconds: float) -> None:
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            self.executor.spin_once(timeout_sec=min(0.02, max(end - time.monotonic(), 0.0)))

    def wait_for(self, predicate, timeout: float) -> bool:
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            if predicate():
                return True
            self.executor.spin_once(timeout_sec=0.05)
        return predicate()

    def latest(self, condition) -> dict:
        """disc -> (level, message, values) of the newest statuses meeting ``condition``."""
        out = {}
        for disc, level, message, values in self.diagnostics:
            if condition(values):
                out[disc] = (level, message, values)
        return out

    def close(self) -> None:
        self.executor.shutdown()
        self.node.destroy_node()
        rclpy.shutdown(context=self.context)


@pytest.fixture
def listener(domain):
    lis = _Listener(domain)
    yield lis
    lis.close()


def _full_window(values: dict, after: float) -> bool:
    return (values.get("status") == "ok" and int(values.get("window_revolutions", 0)) == WINDOW
            and float(values.get("window_start_s", "nan")) >= after)


def _check(final: dict, labels: dict, rub: dict, sampling: str = "keyphasor") -> None:
    assert set(final) == {"compressor", "turbine"}, final
    for disc, (level, message, values) in final.items():
        assert values["motion"] == labels[disc], (disc, values["motion"], labels[disc], message)
        assert (values["rub_at_disc"] == "true") == rub[disc], (disc, message, values)
        assert values["sampling"] == sampling, values["flags"]
        if sampling == "keyphasor":         # degraded sampling is a WARN at both discs
            # ERROR at the rubbing disc; the other one is OK or WARN (centre lifted)
            assert level == 2 if rub[disc] else level <= 1, (disc, level, message)
        else:
            assert "no keyphasor" in values["flags"] and level >= 1
        assert float(values["amp_1x_y_um"]) > 5.0


SETTLE = 100           # revolutions before the published part (test publisher)


@pytest.fixture(scope="module")
def steady_frames():
    """FrameBuilder messages of table1 at 250 rad/s after SETTLE revolutions (0.5 um
    noise), the start time of the published part, and the offline reference."""
    labels, rub = _offline(SETTLE)
    assert rub == {"compressor": True, "turbine": False}       # the reference itself
    sim = Simulator(default_params(), SPEED, FS)
    rev = 2 * math.pi / SPEED * FS
    sim.advance(int(round(SETTLE * rev)), record=False)
    t_start = sim.time
    frames = FrameBuilder(FS, {"compressor": 0.0, "turbine": 0.64}, ProbeNoise(0.5e-6, seed=3))
    blocks = [frames.messages(sim.advance(100))
              for _ in range(int(math.ceil((WINDOW + 2) * rev / 100)))]
    return blocks, t_start, labels, rub


def _publish_frames(listener, blocks, keys) -> None:
    """Publish the blocks' messages of the given contract keys, 4x real time."""
    for block in blocks:                       # 100-sample blocks (10 ms) every 2.5 ms
        for key, _, data in block:
            if key in keys:
                listener.pubs[key].publish(data)
        listener.spin(0.0025)


@pytest.mark.parametrize("inputs", [("probes", "keyphasor", "speed"), ("probes", "speed")],
                         ids=["keyphasor", "no-keyphasor"])
def test_node_matches_offline_classification_from_test_publisher(listener, steady_frames,
                                                                 inputs):
    """FrameBuilder bytes of a steady table1 run at 250 rad/s (0.5 um noise) -> the
    node's motion types equal classify() on simulate()'s exact Poincaré points and
    the rub is at the compressor only, as the core's contact flags say; without the
    keyphasor the node samples on the speed topic's shaft angle and says so."""
    blocks, t_start, labels, rub = steady_frames
    # persistence_windows 1: a few results only at this pace (persistence: test_fault_classes)
    node = _start("rotor_rub_sim.nodes.diagnosis_node", f"window_revolutions:={WINDOW}",
                  "publish_rate:=5.0", "noise_floor:=5e-7", "persistence_windows:=1")
    try:
        assert listener.wait_for(lambda: all(listener.pubs[k].get_subscription_count() > 0
                                             for k in inputs), 20.0), \
            "diagnosis node did not come up:\n" + _stop(node)
        _publish_frames(listener, blocks, inputs)
        full = lambda v: _full_window(v, t_start - 1e-3)                # noqa: E731
        assert listener.wait_for(lambda: len(listener.latest(full)) == 2 and all(
            k in listener.clouds for k in ("spectrum_compressor", "poincare_turbine")), 10.0), \
            listener.diagnostics[-2:]
        listener.spin(0.3)
        final = listener.latest(full)
        sampling = "keyphasor" if "keyphasor" in inputs else "speed"
        _check(final, labels, rub, sampling)
        values = final["compressor"][2]
        assert values["stale"] in ("true", "false") and float(values["latency_ms"]) >= 0.0
        _, spec = msgs.decode_block("spectrum_compressor", listener.clouds["spectrum_compressor"])
        i1 = int(np.argmin(np.abs(spec["order"] - 1.0)))
        assert spec["amplitude_y"][i1] == pytest.approx(float(values["amp_1x_y_um"]), rel=0.1)
        _, pc = msgs.decode_block("poincare_turbine", listener.clouds["poincare_turbine"])
        assert WINDOW - 1 <= pc["t"].size <= WINDOW
    finally:
        log = _stop(node)
    assert "Traceback" not in log, log


@pytest.mark.skipif(not SIM_NODE.exists(),
                    reason="rotor_rub_sim/nodes/sim_node.py (the rotor_sim node) does not exist "
                           "yet")
def test_node_matches_offline_classification_from_rotor_sim(listener):
    """The real rotor_sim node (table1, 250 rad/s, 4x real time) -> the same verdict as
    simulate() over the revolutions after the settling time (a steady state: the node's
    first keyphasor-sampled window after it): motion types and rub at the compressor."""
    settle_s = 1.5
    labels, rub = _offline(settle_s * SPEED / (2 * math.pi))
    diag = _start("rotor_rub_sim.nodes.diagnosis_node", f"window_revolutions:={WINDOW}",
                  "publish_rate:=5.0", "persistence_windows:=1")
    sim = _start("rotor_rub_sim.nodes.sim_node", f"speed:={SPEED}", "rate_factor:=4.0")
    try:
        # a window sampled on the keyphasor: the topics match one by one in DDS discovery,
        # and windows analysed before the keyphasor's has matched fall back (documented)
        # to the speed topic's shaft angle; a keyphasor that never arrives fails here
        keyed = (lambda v: _full_window(v, settle_s) and v.get("sampling") == "keyphasor")
        ok = listener.wait_for(lambda: len(listener.latest(keyed)) == 2, 40.0)
        assert ok, ("no full keyphasor-sampled window after the settling time",
                    listener.diagnostics[-2:], _stop(sim)[-2000:], _stop(diag)[-2000:])
        _check(listener.latest(keyed), labels, rub)
    finally:
        sim_log, diag_log = _stop(sim), _stop(diag)
    assert "Traceback" not in diag_log, diag_log


def test_rotor_params_file_of_the_location_model(tmp_path):
    """location_model 'rotor': '' is the package's default rotor (the one rotor_sim runs);
    a file that cannot be read or is invalid is a ValueError naming the parameter."""
    from rotor_rub_sim.core.fe import RotorModel
    from rotor_rub_sim.core.frequency import coupling_receptance, crack_receptance, \
        disc_receptance
    from rotor_rub_sim.nodes.diagnosis_node import _rotor_compliance, _rotor_model
    model = RotorModel.from_params(default_params())
    expected = model.disc_y_compliance()
    np.testing.assert_allclose(_rotor_compliance(""), expected)
    settings = _rotor_model("")                           # the 2X test's, same rotor
    assert set(settings) == {"compliance", "receptance", "coupling", "crack"}
    np.testing.assert_allclose(settings["compliance"], expected)
    np.testing.assert_allclose(settings["receptance"](300.0, 600.0),
                               disc_receptance(model, 300.0, 600.0))
    np.testing.assert_allclose(settings["coupling"](300.0, 600.0),
                               coupling_receptance(model, 300.0, 600.0))
    np.testing.assert_allclose(settings["crack"](300.0, 600.0),
                               crack_receptance(model, 300.0, 600.0))
    bad = tmp_path / "bad.yaml"
    bad.write_text("discs: 3\n")
    for path in (str(tmp_path / "missing.yaml"), str(bad)):
        with pytest.raises(ValueError, match="rotor_params_file"):
            _rotor_compliance(path)


def test_capture_baseline_service_writes_the_file_the_node_loads(listener, steady_frames,
                                                                 tmp_path):
    """~/capture_baseline (std_srvs/Trigger) on a full window stores its speed band and
    writes baseline_file; a node started on that file compares with it (baseline keys);
    before a full window the service answers success false with the reason."""
    from std_srvs.srv import Trigger
    blocks, t_start, _, _ = steady_frames
    path = tmp_path / "baseline.json"
    node = _start("rotor_rub_sim.nodes.diagnosis_node", f"window_revolutions:={WINDOW}",
                  "publish_rate:=5.0", f"baseline_file:={path}")
    try:
        client = listener.node.create_client(Trigger, "/rotor_diagnosis/capture_baseline")
        assert listener.wait_for(lambda: client.service_is_ready(), 20.0), _stop(node)

        def call():
            future = client.call_async(Trigger.Request())
            assert listener.wait_for(future.done, 10.0)
            return future.result()
        early = call()
        assert not early.success and "not fit" in early.message and not path.exists()
        _publish_frames(listener, blocks, ("probes", "keyphasor", "speed"))
        full = lambda v: _full_window(v, t_start - 1e-3)                # noqa: E731
        assert listener.wait_for(lambda: len(listener.latest(full)) == 2, 10.0)
        answer = call()
        assert answer.success and str(path) in answer.message, answer.message
        band = json.loads(path.read_text())["bands"][0]
        assert band["speed_rad_s"] == pytest.approx(SPEED, rel=1e-3)
    finally:
        log = _stop(node)
    assert "Traceback" not in log, log
    listener.diagnostics.clear()
    node = _start("rotor_rub_sim.nodes.diagnosis_node", f"window_revolutions:={WINDOW}",
                  "publish_rate:=5.0", f"baseline_file:={path}")
    try:
        assert listener.wait_for(lambda: listener.pubs["probes"].get_subscription_count() > 0,
                                 20.0), _stop(node)
        _publish_frames(listener, blocks, ("probes", "keyphasor", "speed"))
        full = lambda v: _full_window(v, t_start - 1e-3)                # noqa: E731
        assert listener.wait_for(lambda: len(listener.latest(full)) == 2, 10.0)
        values = listener.latest(full)["compressor"][2]
        assert float(values["baseline_speed_rad_s"]) == pytest.approx(SPEED, rel=1e-3)
        assert values["baseline_1x_change"] != "no baseline"
    finally:
        log = _stop(node)
    assert "Traceback" not in log, log


def test_polled_receive_publishes_at_the_due_time_with_few_wakes(domain, steady_frames):
    """The node in this process beside a real-time publisher (100-sample blocks at
    100 Hz with the keyphasor and the speed, ~210 messages/s): its subscriptions are
    never called back by the executor (the callback raises), it still sees every block
    (the window fills), results come at publish_rate with trigger 'data' within one block
    plus the computation of their due time, and the poll timer wakes ~6 times per result
    at 2 Hz, not once per message. The schedule itself: idle period far from the due
    time, exactly the due time when it is nearer, the block period after it."""
    from rotor_rub_sim.nodes import diagnosis_node as dn
    blocks, _, _, _ = steady_frames
    lis = _Listener(domain)
    node = dn.DiagnosisNode(context=lis.context, parameter_overrides=[
        rclpy.parameter.Parameter("window_revolutions", value=WINDOW),
        rclpy.parameter.Parameter("publish_rate", value=2.0)])
    lis.executor.add_node(node)
    assert all(isinstance(s.callback_group, dn.PolledGroup) for s in node.subscriptions)
    wakes = []
    poll = node._timer.callback
    node._timer.callback = lambda: (wakes.append(time.monotonic()), poll())
    try:
        assert lis.wait_for(lambda: all(lis.pubs[k].get_subscription_count() > 0
                                        for k in ("probes", "keyphasor")), 20.0)
        lis.diagnostics.clear()
        start = time.monotonic()
        for i, block in enumerate(blocks):             # real time: one block per 10 ms
            for key, _, data in block:
                if key in lis.pubs:
                    lis.pubs[key].publish(data)
            due = start + (i + 1) * 0.01
            while time.monotonic() < due:
                lis.executor.spin_once(timeout_sec=max(0.0, due - time.monotonic()))
        elapsed = time.monotonic() - start
        lis.spin(0.8)           # one publish period and more: a result with every block
        results = [v for disc, _, _, v in lis.diagnostics if disc == "compressor"]
        assert results and results[-1]["status"] == "ok", results[-1:]
        assert int(results[-1]["window_revolutions"]) == WINDOW     # every block was taken
        data_results = [v for v in results if v["trigger"] == "data"]
        assert len(data_results) >= elapsed * 2.0 - 2, (len(results), elapsed)
        # one block (10 ms) plus the evaluation, with room for a loaded machine
        # (the first result may carry the window's fill; when the stream gave only one, it)
        latencies = sorted(float(v["latency_ms"]) for v in data_results[1:] or data_results)
        assert latencies[len(latencies) // 2] < 10.0 + 100.0, latencies
        rate = len([w for w in wakes if start <= w <= start + elapsed]) / elapsed
        print(f"poll wakes {rate:.1f}/s, latency p50 {latencies[len(latencies) // 2]:.1f} ms")
        assert 2.0 <= rate <= 25.0, rate              # ~7-13 per second at 2 Hz
        # the schedule, on a fixed clock
        now = 1000.0
        node._next_due = now + 0.35
        node._schedule_poll(now)
        assert node._poll_period == dn.POLL_IDLE_S
        node._next_due = now + 0.04
        node._schedule_poll(now)
        assert node._poll_period == pytest.approx(0.04)
        assert node._timer.timer_period_ns == pytest.approx(0.04e9, abs=1e3)
        node._next_due = now - 0.001
        node._schedule_poll(now)
        assert node._poll_period == dn.POLL_WAIT_S
    finally:
        lis.executor.remove_node(node)
        node.destroy_node()
        lis.close()
