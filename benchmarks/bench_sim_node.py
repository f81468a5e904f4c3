#!/usr/bin/env python3
"""Benchmark of the ``rotor_sim`` node: CPU at real-time pacing, and how fast it can go.

    .venv/bin/python benchmarks/bench_sim_node.py [--repeats 3] [--seconds 20]

Prints a table and writes ``benchmarks/results/sim_node.json``. A script that
prints figures, not a timed test.

Set-up: the node as a subprocess (console script ``rotor_sim``) with
``msg_configs/rotor_sim.params.yaml`` and speed 550 rad/s (both convex points
rub), 10 kHz samples, 100 Hz blocks, on a private DDS domain (localhost); this
process subscribes to all of its topics, as a recorder would. Per repeat (a
fresh node process):

1. CPU at ``rate_factor`` 1: psutil ``cpu_times`` (user + system, all threads)
   of the node process over ``--seconds`` of wall time, after 3 s settling.
2. As fast as possible: ``rate_factor`` 0; simulated seconds per wall second
   from the node's own ``/diagnostics`` over ``--fast-seconds``.
3. Sustainable rate factor: ``rate_factor`` set to 90, 75, 60, 50, 35, 25 % of
   that ratio in turn, ``--fast-seconds`` each; the first with no slowdown
   reported and the requested factor achieved (within 2 %) counts.

Then, in this process, where a block's time goes (advance, messages, publish)
and what an rclpy executor waking a 100 Hz timer costs on its own.

Figures are medians over the repeats.
"""
from __future__ import annotations

import argparse
import json
import math
import os
import platform
import signal
import statistics
import subprocess
import sys
import threading
import time
from functools import partial
from pathlib import Path

os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"

import numpy as np  # noqa: E402
import psutil  # noqa: E402
import rclpy  # noqa: E402
from rclpy.executors import SingleThreadedExecutor  # noqa: E402
from rclpy.parameter import Parameter  # noqa: E402
from rclpy.parameter_client import AsyncParameterClient  # noqa: E402

from rotor_rub_sim.wire.contract import load_contract  # noqa: E402

from rotor_rub_sim.nodes.qos import qos_profile  # noqa: E402
from rotor_rub_sim.wire import messages as m  # noqa: E402
from rotor_rub_sim.wire.recording import message_class  # noqa: E402
from rotor_rub_sim.nodes.sim_node import NODE_NAME, SIM_TOPICS  # noqa: E402

REPO = Path(__file__).resolve().parents[1]
PARAMS_FILE = REPO / "msg_configs" / "rotor_sim.params.yaml"
RESULTS = REPO / "benchmarks" / "results" / "sim_node.json"
SPEED = 550.0
FRACTIONS = (0.9, 0.75, 0.6, 0.5, 0.35, 0.25)


class Listener:
    """Raw subscriptions to every topic of the node; keeps diagnostics and contact blocks."""

    def __init__(self, domain_id: int):
        self.context = rclpy.Context()
        rclpy.init(context=self.context, domain_id=domain_id)
        self.node = rclpy.create_node("bench_sim_node_listener", context=self.context)
        self.lock = threading.Lock()
        self.diagnostics: list[tuple[float, bytes]] = []
        self.forces: list[tuple[float, bytes]] = []
        contract = load_contract()
        for key in SIM_TOPICS:
            topic = contract[key]
            self.node.create_subscription(message_class(topic.type), topic.name,
                                          partial(self._store, key), qos_profile(topic),
                                          raw=True)
        self.params = AsyncParameterClient(self.node, NODE_NAME)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.stop = threading.Event()
        self.thread = threading.Thread(target=self._spin, daemon=True)
        self.thread.start()

    def _spin(self):
        while not self.stop.is_set():
            self.executor.spin_once(timeout_sec=0.02)

    def _store(self, key, raw):
        now = time.monotonic()
        with self.lock:
            if key == "diagnostics":
                self.diagnostics.append((now, raw))
            elif key == "contact_forces":
                self.forces.append((now, raw))

    def status_since(self, wall: float) -> list[tuple[float, dict]]:
        """(receive time, values) of the node's status reports received after ``wall``."""
        with self.lock:
            items = [(t, raw) for t, raw in self.diagnostics if t > wall]
        out = []
        for t, raw in items:
            for s in m.decode("diagnostics", raw).status:
                if s.name == "rotor_sim: simulator":
                    out.append((t, {kv.key: kv.value for kv in s.values}))
        return out

    def contact_fraction(self, wall0: float, wall1: float) -> list[float]:
        with self.lock:
            items = [raw for t, raw in self.forces if wall0 < t <= wall1]
        cols = [m.decode_block("contact_forces", raw)[1] for raw in items]
        return [float(np.mean(np.concatenate([c[f"contact_{j}"] for c in cols])))
                for j in (1, 2)]

    def set_rate_factor(self, value: float) -> None:
        deadline = time.monotonic() + 10
        while not self.params.services_are_ready():
            if time.monotonic() > deadline:
                raise RuntimeError("parameter services of rotor_sim not found")
            time.sleep(0.05)
        future = self.params.set_parameters([Parameter("rate_factor", value=float(value))])
        while not future.done():
            time.sleep(0.01)
        if not future.result().results[0].successful:
            raise RuntimeError(future.result().results[0].reason)

    def close(self):
        self.stop.set()
        self.thread.join(timeout=5)
        self.executor.remove_node(self.node)
        self.node.destroy_node()
        rclpy.shutdown(context=self.context)


def wait_for(predicate, timeout: float, what: str):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if predicate():
            return
        time.sleep(0.05)
    raise RuntimeError(f"timed out waiting for {what}")


def achieved(listener: Listener, wall0: float, wall1: float) -> tuple[float, int]:
    """Simulated s per wall s between the first and last status in (wall0, wall1], and
    the slowdowns counted meanwhile."""
    reports = [(t, v) for t, v in listener.status_since(wall0) if t <= wall1]
    if len(reports) < 2:
        raise RuntimeError("fewer than two status reports in the window")
    (t0, v0), (t1, v1) = reports[0], reports[-1]
    ratio = (float(v1["sim_time_s"]) - float(v0["sim_time_s"])) / (t1 - t0)
    return ratio, int(v1["slowdowns"]) - int(v0["slowdowns"])


def one_repeat(domain: int, seconds: float, fast_seconds: float) -> dict:
    cmd = [str(Path(sys.executable).with_name("rotor_sim")), "--ros-args", "--params-file",
           str(PARAMS_FILE), "-p", f"speed:={SPEED!r}"]
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain))
    listener = Listener(domain)
    proc = subprocess.Popen(cmd, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.STDOUT)
    try:
        wait_for(lambda: listener.status_since(0.0), 30, "the first status report")
        ps = psutil.Process(proc.pid)
        time.sleep(3.0)
        c0, w0 = ps.cpu_times(), time.monotonic()
        time.sleep(seconds)
        c1, w1 = ps.cpu_times(), time.monotonic()
        cpu = (c1.user + c1.system - c0.user - c0.system) / (w1 - w0)
        realtime, slow = achieved(listener, w0, w1)
        contact = listener.contact_fraction(w0, w1)

        listener.set_rate_factor(0.0)
        time.sleep(2.0)
        f0, c0 = time.monotonic(), ps.cpu_times()
        time.sleep(fast_seconds)
        f1, c1 = time.monotonic(), ps.cpu_times()
        fast, _ = achieved(listener, f0, f1)
        busy = [float(v["busy_fraction"]) for t, v in listener.status_since(f0) if t <= f1]
        fast_cpu = (c1.user + c1.system - c0.user - c0.system) / (f1 - f0)

        sustained, tried = None, []
        for fraction in FRACTIONS:
            factor = max(1.0, math.floor(fraction * fast))
            listener.set_rate_factor(factor)
            time.sleep(1.0)
            s0 = time.monotonic()
            time.sleep(fast_seconds)
            ratio, slowdowns = achieved(listener, s0, time.monotonic())
            ok = slowdowns == 0 and ratio >= 0.98 * factor
            tried.append({"rate_factor": factor, "achieved": ratio, "slowdowns": slowdowns,
                          "kept_up": ok})
            if ok:
                sustained = factor
                break
    finally:
        listener.close()
        proc.send_signal(signal.SIGINT)
        try:
            proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            proc.kill()
    return {"cpu_fraction_realtime": cpu, "realtime_factor": realtime,
            "slowdowns_realtime": slow, "contact_fraction": contact,
            "fast_ratio": fast, "cpu_fraction_fast": fast_cpu,
            "busy_fraction_fast": statistics.median(busy),
            "sustained_rate_factor": sustained, "tried": tried}


def breakdown(domain: int, blocks: int = 500) -> dict:
    """Mean and median wall ms per 10 ms block, in this process: Simulator.advance,
    FrameBuilder.messages, publishing the bytes; and the CPU share of an rclpy
    SingleThreadedExecutor that only wakes a 100 Hz timer (the executor's own cost)."""
    from rclpy.clock import Clock, ClockType

    from rotor_rub_sim.core.params import default_params
    from rotor_rub_sim.core.simulator import Simulator
    from rotor_rub_sim.bag.direct import disc_positions
    from rotor_rub_sim.wire.frames import FrameBuilder

    context = rclpy.Context()
    rclpy.init(context=context, domain_id=domain)
    node = rclpy.create_node("bench_sim_node_breakdown", context=context)
    try:
        contract = load_contract()
        pubs = {key: node.create_publisher(message_class(contract[key].type), contract[key].name,
                                           qos_profile(contract[key])) for key in SIM_TOPICS}
        sim = Simulator(default_params(), SPEED, 10_000.0)
        frames = FrameBuilder(10_000.0, disc_positions(sim.model))
        sim.advance(20_000)                     # settle into rubbing
        parts = np.empty((blocks, 3))
        for i in range(blocks):
            t0 = time.perf_counter()
            block = sim.advance(100)
            t1 = time.perf_counter()
            out = frames.messages(block)
            t2 = time.perf_counter()
            for key, _, data in out:
                pubs[key].publish(data)
            parts[i] = (t1 - t0, t2 - t1, time.perf_counter() - t2)
        node.create_timer(0.01, lambda: None, clock=Clock(clock_type=ClockType.STEADY_TIME))
        executor = SingleThreadedExecutor(context=context)
        executor.add_node(node)
        c0, w0 = time.process_time(), time.monotonic()
        while time.monotonic() - w0 < 5.0:
            executor.spin_once(timeout_sec=0.1)
        idle = (time.process_time() - c0) / (time.monotonic() - w0)
    finally:
        node.destroy_node()
        rclpy.shutdown(context=context)
    names = ("advance", "messages", "publish")
    return {"mean_ms": dict(zip(names, (1e3 * parts.mean(0)).tolist())),
            "median_ms": dict(zip(names, (1e3 * np.median(parts, 0)).tolist())),
            "idle_100hz_executor_cpu_fraction": idle}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--seconds", type=float, default=20.0, help="CPU window at real time (s)")
    ap.add_argument("--fast-seconds", type=float, default=8.0,
                    help="window of each rate-factor measurement (s)")
    args = ap.parse_args()
    domain0 = 1 + (os.getpid() + 97) % 200
    load_start = os.getloadavg()[0]
    runs = []
    for i in range(args.repeats):
        runs.append(one_repeat(1 + (domain0 + 7 * i) % 200, args.seconds, args.fast_seconds))
        r = runs[-1]
        print(f"repeat {i + 1}: cpu {100 * r['cpu_fraction_realtime']:.1f} % at "
              f"{r['realtime_factor']:.3f}x, as fast as possible {r['fast_ratio']:.1f}x, "
              f"sustained {r['sustained_rate_factor']}", flush=True)

    median = {key: statistics.median(r[key] for r in runs)
              for key in ("cpu_fraction_realtime", "realtime_factor", "fast_ratio",
                          "cpu_fraction_fast")}
    # a factor that was tried (median_low); 0 = none of the tried factors held
    median["sustained_rate_factor"] = statistics.median_low(
        r["sustained_rate_factor"] or 0.0 for r in runs)
    median["busy_fraction_fast"] = statistics.median(r["busy_fraction_fast"] for r in runs)
    median["contact_fraction"] = [statistics.median(r["contact_fraction"][j] for r in runs)
                                  for j in (0, 1)]
    parts = breakdown(1 + (domain0 + 7 * args.repeats) % 200)
    rows = [
        ("CPU at rate_factor 1 (% of one core)", f"{100 * median['cpu_fraction_realtime']:.1f}",
         "<= 20"),
        ("achieved realtime factor at rate_factor 1", f"{median['realtime_factor']:.3f}", "1"),
        ("contact fraction point 1 / point 2",
         f"{median['contact_fraction'][0]:.2f} / {median['contact_fraction'][1]:.2f}", "> 0"),
        ("rate_factor 0: simulated s per wall s", f"{median['fast_ratio']:.1f}", ""),
        ("rate_factor 0: CPU (% of one core)", f"{100 * median['cpu_fraction_fast']:.0f}", ""),
        ("rate_factor 0: busy share of wall time (%)",
         f"{100 * median['busy_fraction_fast']:.0f}", ""),
        ("highest sustained rate_factor tried", f"{median['sustained_rate_factor']:g}", ""),
    ]
    for stat in ("mean_ms", "median_ms"):
        rows.append((f"per 10 ms block, {stat[:-3]} ms: advance / messages / publish",
                     " / ".join(f"{parts[stat][k]:.3f}" for k in ("advance", "messages",
                                                                  "publish")), ""))
    rows.append(("idle rclpy executor, 100 Hz timer (% of one core)",
                 f"{100 * parts['idle_100hz_executor_cpu_fraction']:.1f}", ""))
    width = max(len(r[0]) for r in rows)
    print(f"\nrotor_sim, {SPEED:g} rad/s, 10 kHz, 100 Hz blocks; medians of {len(runs)}; "
          f"{os.cpu_count()} CPUs, load average {load_start:.1f} -> {os.getloadavg()[0]:.1f}")
    print(f"{'figure':<{width}}  {'value':>12}  target")
    for name, value, target in rows:
        print(f"{name:<{width}}  {value:>12}  {target}")
    result = {
        "command": "python benchmarks/bench_sim_node.py " + " ".join(sys.argv[1:]),
        "machine": {"platform": platform.platform(), "python": platform.python_version(),
                    "cpu_count": os.cpu_count(),
                    "load_average_1min_at_start": load_start,
                    "load_average_1min_at_end": os.getloadavg()[0]},
        "config": {"speed_rad_s": SPEED, "sample_rate_hz": 10_000.0, "publish_rate_hz": 100.0,
                   "params_file": str(PARAMS_FILE.relative_to(REPO)),
                   "cpu_window_s": args.seconds, "fast_window_s": args.fast_seconds},
        "median": median,
        "breakdown": parts,
        "repeats": runs,
    }
    RESULTS.parent.mkdir(parents=True, exist_ok=True)
    RESULTS.write_text(json.dumps(result, indent=2) + "\n")
    print(f"\nwritten {RESULTS.relative_to(REPO)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
