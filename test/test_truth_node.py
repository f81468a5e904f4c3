"""Ground truth live: rotor_sim's latched /rotor/truth/faults (a subscriber that joins
late gets the current labels; a runtime change republishes them), transducer
parameters changed and refused at run time, and a live bag (rotor_recorder + rotor_sim)
holding what the probes read, the true displacements and the labels.

References: core.transducers.Transducers and core.simulator.Simulator offline (the
same samples), core.labels.active_faults, the contract's QoS."""
from __future__ import annotations

import time

import numpy as np

from test_sim_node import DOMAINS, Listener, running_node   # the node harness
from recording_support import NodeProcess, stop_sim_then_recorder, wait_recorded

import rclpy  # noqa: E402
from rclpy.executors import SingleThreadedExecutor  # noqa: E402

from rotor_rub_sim.bag.reader import read_bag  # noqa: E402
from rotor_rub_sim.core.params import apply_overrides, default_params  # noqa: E402
from rotor_rub_sim.core.simulator import PROBE_CHANNELS, Simulator  # noqa: E402
from rotor_rub_sim.core.transducers import Transducers  # noqa: E402
from rotor_rub_sim.wire import messages as m  # noqa: E402
from rotor_rub_sim.wire.contract import load_contract  # noqa: E402
from rotor_rub_sim.nodes.qos import qos_profile  # noqa: E402
from rotor_rub_sim.wire.recording import message_class  # noqa: E402

CONTRACT = load_contract()
FS = 10_000.0


def _kinds(labels):
    return sorted((f["kind"], f["location"]) for f in labels)


def _late_faults(domain: int, timeout: float = 15.0) -> list[bytes]:
    """Join now with the contract QoS and collect /rotor/truth/faults for a moment."""
    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=domain)
    node = rclpy.create_node("late_truth_subscriber", context=ctx)
    got: list[bytes] = []
    topic = CONTRACT["faults"]
    node.create_subscription(message_class(topic.type), topic.name, got.append,
                             qos_profile(topic), raw=True)
    ex = SingleThreadedExecutor(context=ctx)
    ex.add_node(node)
    deadline = time.monotonic() + timeout
    try:
        while time.monotonic() < deadline and not got:
            ex.spin_once(timeout_sec=0.05)
        end = time.monotonic() + 0.5        # anything else queued (there should be nothing)
        while time.monotonic() < end:
            ex.spin_once(timeout_sec=0.05)
    finally:
        ex.shutdown()
        node.destroy_node()
        rclpy.shutdown(context=ctx)
    return got


def test_truth_topic_is_latched_and_follows_runtime_changes(tmp_path):
    domain = next(DOMAINS)
    params = {"transducers.probes.y_turbine.failed": True,
              "transducers.probes.y_turbine.failure_mode": "zero"}
    with running_node(domain, tmp_path / "sim.log", speed=300.0, **params) as proc:
        listener = Listener(domain)
        try:
            listener.wait(lambda: len(listener.received("probes")) > 50, 30.0, "50 blocks")
            # a subscriber that joins seconds after the only message gets it
            late = _late_faults(domain)
            assert len(late) == 1, late
            stamp, labels = m.decode_faults(late[0])
            want = apply_overrides(default_params(), {
                "transducers.probes.y_turbine.failed": True,
                "transducers.probes.y_turbine.failure_mode": "zero"})
            from rotor_rub_sim.core.labels import active_faults
            assert _kinds(labels) == _kinds(active_faults(want, 1.0))
            assert ("probe_failure", "y_turbine") in _kinds(labels)
            assert stamp <= int(listener.last_index() / FS * 1e9)
            # the failed probe reads 0, its true channel does not
            _, meas = m.decode_block("probes", listener.received("probes")[-1][1])
            _, true = m.decode_block("probes_true", listener.received("probes_true")[-1][1])
            assert np.all(meas["y_turbine"] == 0.0) and np.all(true["y_turbine"] != 0.0)
            # runtime: repair the probe and remove a convex point -> republished
            n0 = len(listener.received("faults"))
            ok = listener.set({"transducers.probes.y_turbine.failed": False,
                               "contact.convex_points.point2.enabled": False}, atomically=True)
            assert ok[0].successful, ok[0].reason
            listener.wait(lambda: len(listener.received("faults")) > n0, 10.0, "new labels")
            _, now = m.decode_faults(listener.received("faults")[-1][1])
            assert ("probe_failure", "y_turbine") not in _kinds(now)
            assert len([f for f in now if f["kind"] == "rub"]) == 1
            # refused transducer updates: rclpy's range, then the schema's choices
            bad = listener.set({"transducers.probes.x_compressor.sensitivity_error": 0.9})
            assert not bad[0].successful and "sensitivity_error" in bad[0].reason
            bad = listener.set({"transducers.probes.x_compressor.dropout_mode": "nan"})
            assert not bad[0].successful and "must be one of" in bad[0].reason, bad[0].reason
            bad = listener.set({"transducers.seed": 3})
            assert not bad[0].successful      # read-only: the shaft's runout is fixed
            assert proc.poll() is None        # and the node keeps running
            n1 = len(listener.received("probes"))
            listener.wait(lambda: len(listener.received("probes")) > n1 + 5, 10.0, "more blocks")
        finally:
            listener.close()


def test_live_bag_holds_measured_true_and_labels(tmp_path):
    """rotor_recorder (default topics) of rotor_sim with API 670 probes on the compressor
    and a gap offset: the bag's /rotor/truth/probes are the offline Simulator's samples,
    its /rotor/probes the offline Transducers of them, and it holds the labels."""
    bag = tmp_path / "live"
    sets = {"transducers.stations.compressor.mounting_angles_deg": [45.0, 135.0],
            "transducers.probes.x_turbine.gap_offset": 1.0e-4}
    rec = NodeProcess("recorder_node", output=str(bag), status_period=0.25)
    sim = None
    try:
        rec.wait_for("recording")
        sim = NodeProcess("sim_node", speed=550.0, rate_factor=1.0, **sets)
        sim.wait_for("simulating")
        wait_recorded(rec, sim, 300, 25)
        stop_sim_then_recorder(sim, rec)
    finally:
        rec.kill()
        if sim is not None:
            sim.kill()
    msgs = {}
    for x in read_bag(bag, topics=["probes", "probes_true", "faults"]):
        msgs.setdefault(x.topic, []).append(x)
    meas = [m.decode_block("probes", x.data)[1] for x in msgs["/rotor/probes"]]
    true = [m.decode_block("probes_true", x.data)[1] for x in msgs["/rotor/truth/probes"]]
    t = np.concatenate([c["t"] for c in true])
    k = np.rint(t * FS).astype(np.int64)
    assert np.all(np.diff(k) == 1)
    p = apply_overrides(default_params(), sets)
    core = Simulator(p, 550.0, FS)
    core.advance(int(k[0]) - 1, record=False)
    ref = core.advance(len(k))
    got_true = np.column_stack([np.concatenate([c[n] for c in true]) for n in PROBE_CHANNELS])
    np.testing.assert_allclose(got_true, ref.probes, rtol=1e-7, atol=1e-12)
    # the two topics' subscriptions may match a block apart (discovery): compare the
    # samples both hold, by their sample index (these transducer effects hold no state)
    k_meas = np.rint(np.concatenate([c["t"] for c in meas]) * FS).astype(np.int64)
    both = np.isin(k_meas, k)
    assert both.sum() >= len(k) - 1000 and np.all(np.diff(k_meas) == 1)
    got = np.column_stack([np.concatenate([c[ch] for c in meas]) for ch in PROBE_CHANNELS])[both]
    rows = k_meas[both] - k[0]
    want = Transducers(p["transducers"], FS).apply(ref.t, ref.theta, ref.probes)[rows]
    np.testing.assert_allclose(got, want, rtol=1e-7, atol=1e-12)
    x, y = got_true[rows, 0], got_true[rows, 1]
    np.testing.assert_allclose(got[:, 0], (x + y) / np.sqrt(2), rtol=1e-6, atol=1e-12)
    (faults,) = msgs["/rotor/truth/faults"]
    labels = m.decode_faults(faults.data)[1]
    assert ("probe_gap_offset", "x_turbine") in _kinds(labels)
    assert ("unbalance", "compressor") in _kinds(labels)
