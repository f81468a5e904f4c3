#!/usr/bin/env python3
"""Benchmark of the rotor_diagnosis node (issue 5 targets: latency <= 100 ms p99 from
the block that completes a window to the published result; CPU <= 20 % of one core).

The node runs as a subprocess at its default settings (window 120 revolutions,
2 Hz). This script publishes, in real time, the contract messages of a steady
run (FrameBuilder bytes: 100-sample probe blocks at 100 Hz from 10 kHz samples,
keyphasor marks, speed; 0.5 um probe noise), listens to /diagnostics and
measures per published result

- ``latency_ms`` as the node reports it: publish time minus the arrival of the
  newest probe block in the analysed data (steady clock);
- end to end: arrival of the status here minus the moment this script published
  the block holding the status' ``last_sample_s`` (both CLOCK_MONOTONIC, so
  across processes); includes both DDS hops;
- ``compute_ms``: the engine's evaluation of the window;

and the node's CPU time over the run (psutil) as a share of one core.
Scenarios: the package default set (data/calibrated.yaml) at 250 rad/s (the sim
node's default speed; compressor rub, 1T), at 200 rad/s (the longest window of
the speed range) and at 460 rad/s (2T, both discs rub), and a quasi-periodic
case (table1 with support damping 600 N s/m, friction 0.3, compressor rub,
700 rad/s: the classifier's costly aperiodic branch; amplitude steady over the run).

    .venv/bin/python benchmarks/bench_diagnosis.py [--seconds 40] [--quick]

Writes benchmarks/results/diagnosis.json.
"""
from __future__ import annotations

import os

os.environ.setdefault("ROS_DOMAIN_ID", str(1 + os.getpid() % 200))
os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import argparse  # noqa: E402
import bisect  # noqa: E402
import json  # noqa: E402
import math  # noqa: E402
import platform  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402
import psutil  # noqa: E402
import rclpy  # noqa: E402
import rclpy.executors  # noqa: E402
from diagnostic_msgs.msg import DiagnosticArray  # noqa: E402
from rclpy.node import Node  # noqa: E402
from sensor_msgs.msg import JointState, PointCloud2, TimeReference  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from rotor_rub_sim.wire.contract import load_contract  # noqa: E402

from rotor_rub_sim.nodes.qos import qos_profile  # noqa: E402
from rotor_rub_sim.core.params import apply_overrides, data_path, default_params, \
    table1_params  # noqa: E402
from rotor_rub_sim.core.simulator import Simulator  # noqa: E402
from rotor_rub_sim.wire import messages as msgs  # noqa: E402
from rotor_rub_sim.nodes.domains import quiet_domain  # noqa: E402
from rotor_rub_sim.wire.frames import FrameBuilder, ProbeNoise  # noqa: E402

FS = 10_000.0
BLOCK = 100                    # samples per probe message: 100 Hz, the sim node's default
WARMUP_RESULTS = 2             # first results excluded (first-call costs, window filling)
#: name -> (parameter set, overrides, speed); "default" = the package default
#: (data/calibrated.yaml), "table1" = data/table1.yaml
SCENARIOS = {
    "default set, 250 rad/s (sim node default speed)": ("default", {}, 250.0),
    "default set, 200 rad/s (longest window)": ("default", {}, 200.0),
    "default set, 460 rad/s (2T)": ("default", {}, 460.0),
    "table1 c=600 N s/m, mu=0.3, point 1 only, 700 rad/s (QP)": (
        "table1", {"supports.0.damping": 600.0, "supports.1.damping": 600.0,
                   "contact.friction": 0.3, "contact.convex_points.1.enabled": False}, 700.0),
}
BASES = {"default": default_params, "table1": table1_params}


def frames_for(base: str, overrides: dict, speed: float, seconds: float) -> list[list[tuple]]:
    """Contract messages, block by block, of ``seconds`` of a settled run."""
    sim = Simulator(apply_overrides(BASES[base](), overrides), speed, FS)
    sim.advance(int(200 * 2 * math.pi / speed * FS), record=False)     # settle 200 revolutions
    builder = FrameBuilder(FS, {"compressor": 0.0, "turbine": 0.64}, ProbeNoise(0.5e-6, seed=1))
    return [builder.messages(sim.advance(BLOCK)) for _ in range(int(seconds * FS / BLOCK))]


def stats(values) -> dict:
    a = np.asarray([v for v in values if math.isfinite(v)], dtype=float)
    if a.size == 0:
        return {"n": 0}
    return {"n": int(a.size), "p50": float(np.percentile(a, 50)),
            "p95": float(np.percentile(a, 95)), "p99": float(np.percentile(a, 99)),
            "max": float(a.max()), "mean": float(a.mean())}


class Bench(Node):
    def __init__(self, **kwargs):
        super().__init__("bench_diagnosis", **kwargs)
        self.foreign_seen = False
        c = load_contract()
        types = {"probes": PointCloud2, "keyphasor": TimeReference, "speed": JointState}
        self.pubs = {k: self.create_publisher(t, c[k].name, qos_profile(c[k]))
                     for k, t in types.items()}
        self.statuses: list[tuple[float, dict]] = []
        self.create_subscription(DiagnosticArray, c["diagnostics"].name, self._on_diag,
                                 qos_profile(c["diagnostics"]), raw=True)

    def check_domain(self) -> None:
        """Note any node but this one and a single rotor_diagnosis (another run's traffic)."""
        names = self.get_node_names()
        others = [n for n in names if n not in ("bench_diagnosis", "rotor_diagnosis")]
        if others or names.count("rotor_diagnosis") > 1:
            self.foreign_seen = True

    def _on_diag(self, data: bytes) -> None:
        now = time.monotonic()
        msg = msgs.decode("diagnostics", data)
        for st in msg.status:
            if st.name == "rotor_diagnosis: compressor":
                self.statuses.append((now, {kv.key: kv.value for kv in st.values}))


def in_domain(domain: int, body):
    """Run ``body(bench, executor)`` with a fresh context on ``domain``; None if another
    ROS node (anything but this bench and its one rotor_diagnosis) showed up meanwhile."""
    ctx = rclpy.context.Context()
    rclpy.init(context=ctx, domain_id=domain)
    bench = Bench(context=ctx)
    executor = rclpy.executors.SingleThreadedExecutor(context=ctx)
    executor.add_node(bench)
    try:
        result = body(bench, executor)
        return None if bench.foreign_seen else result
    finally:
        executor.shutdown()
        bench.destroy_node()
        rclpy.shutdown(context=ctx)


def run_scenario(bench: Bench, executor, name: str, base: str, overrides: dict, speed: float,
                 seconds: float, env: dict, node_args: list[str]) -> dict:
    blocks = frames_for(base, overrides, speed, seconds)
    ros_args = ["--ros-args"] + [a for p in node_args for a in ("-p", p)] if node_args else []
    node = subprocess.Popen([sys.executable, "-m", "rotor_rub_sim.nodes.diagnosis_node",
                             *ros_args], env=env, stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True)
    try:
        end = time.monotonic() + 30
        while not all(p.get_subscription_count() for p in bench.pubs.values()):
            executor.spin_once(timeout_sec=0.05)
            if time.monotonic() > end:
                raise RuntimeError("diagnosis node did not come up: " + node.stdout.read())
        bench.statuses.clear()
        proc = psutil.Process(node.pid)
        cpu0, wall0 = proc.cpu_times(), time.monotonic()
        sent_t, sent_wall = [], []
        for i, block in enumerate(blocks):
            due = wall0 + (i + 1) * BLOCK / FS
            while time.monotonic() < due:
                executor.spin_once(timeout_sec=max(0.0, min(0.005, due - time.monotonic())))
            for key, stamp, data in block:
                if key in bench.pubs:
                    bench.pubs[key].publish(data)
            if i % 100 == 0:
                bench.check_domain()
            # the probe block's last sample time, and when it was sent
            sent_t.append(msgs.decode_block("probes", block[0][2])[1]["t"][-1])
            sent_wall.append(time.monotonic())
        wall1 = time.monotonic()
        cpu1 = proc.cpu_times()
        settle = time.monotonic() + 1.0
        while time.monotonic() < settle:
            executor.spin_once(timeout_sec=0.05)
    finally:
        node.terminate()
        try:
            log = node.communicate(timeout=10)[0]
        except subprocess.TimeoutExpired:
            node.kill()
            log = node.communicate()[0]
    # full-window results published on arriving data (trigger "data"); the node's timer
    # also publishes when nothing arrives for half a period (trigger "timer"): those are
    # not window completions
    own = set(np.round(np.asarray(sent_t) * FS).astype(np.int64).tolist())
    ok = [(w, v) for w, v in bench.statuses
          if v.get("status") == "ok" and v.get("trigger") == "data"
          and round(float(v["last_sample_s"]) * FS) in own]     # this run's data only
    ok = ok[WARMUP_RESULTS:]
    internal = [float(v["latency_ms"]) for _, v in ok]
    if os.environ.get("BENCH_DEBUG"):
        print([(round(w - wall0, 3), v["latency_ms"], v["compute_ms"], v["last_sample_s"])
               for w, v in ok])
    compute = [float(v["compute_ms"]) for _, v in ok]
    e2e = []
    for w, v in ok:
        t_last = float(v["last_sample_s"])
        k = bisect.bisect_left(sent_t, t_last - 0.5 / FS)
        if k < len(sent_t) and abs(sent_t[k] - t_last) < 0.5 / FS:
            e2e.append((w - sent_wall[k]) * 1e3)
    cpu = (cpu1.user + cpu1.system - cpu0.user - cpu0.system) / (wall1 - wall0)
    span = (ok[-1][0] - ok[0][0]) if len(ok) > 1 else float("nan")
    last = ok[-1][1] if ok else {}
    return {"scenario": name, "parameter_set": base, "overrides": overrides,
            "speed_rad_s": speed, "seconds": wall1 - wall0,
            "results": len(ok), "publish_rate_hz": (len(ok) - 1) / span if len(ok) > 1 else None,
            "latency_ms": stats(internal), "end_to_end_ms": stats(e2e),
            "compute_ms": stats(compute), "cpu_fraction_of_one_core": cpu,
            "diagnosis": {k: last.get(k) for k in ("motion", "rub_at_disc", "rub_discs",
                                                    "window_revolutions", "amp_1x_y_um", "sampling",
                                                    "speed_subscribed")},
            "node_log_tail": log[-500:]}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seconds", type=float, default=40.0, help="per scenario (wall = simulated)")
    ap.add_argument("--quick", action="store_true", help="default scenario only, 15 s")
    ap.add_argument("--node-param", action="append", default=[], metavar="NAME:=VALUE",
                    help="extra node parameter (e.g. publish_rate:=0.01 for the receive-only "
                         "CPU baseline)")
    ap.add_argument("--scenario", action="append", default=[], metavar="TEXT",
                    help="run only the scenarios whose name contains TEXT (repeatable; "
                         "e.g. QP)")
    ap.add_argument("--out", default=str(ROOT / "benchmarks/results/diagnosis.json"))
    args = ap.parse_args(argv)
    scenarios = dict(list(SCENARIOS.items())[:1]) if args.quick else SCENARIOS
    if args.scenario:
        scenarios = {n: v for n, v in SCENARIOS.items() if any(t in n for t in args.scenario)}
        if not scenarios:
            ap.error(f"--scenario: no scenario name contains {args.scenario}; names: "
                     + "; ".join(SCENARIOS))
    seconds = 15.0 if args.quick else args.seconds
    load_before = os.getloadavg()
    domain = int(os.environ["ROS_DOMAIN_ID"])
    results, domains = [], []
    for name, (base, overrides, speed) in scenarios.items():
        for attempt in range(3):
            domain = quiet_domain(domain + 37 * (attempt > 0), probe_name="bench_domain_probe")
            os.environ["ROS_DOMAIN_ID"] = str(domain)
            # the node is told the rotor it watches (its static compliance locates the rub)
            node_args = list(args.node_param or []) + (
                [f"rotor_params_file:={data_path('table1.yaml')}"] if base == "table1" else [])
            r = in_domain(domain, lambda bench, executor: run_scenario(
                bench, executor, name, base, overrides, speed, seconds, dict(os.environ),
                node_args))
            if r is not None:
                break
            print(f"{name}: other ROS nodes joined domain {domain}: measuring again "
                  "elsewhere", flush=True)
        else:
            raise SystemExit("no quiet ROS domain found")
        domains.append(domain)
        results.append(r)
        print(f"{name}: {r['results']} results at {r['publish_rate_hz'] or 0:.2f} Hz; "
              f"latency p50/p99/max {r['latency_ms'].get('p50', math.nan):.1f}/"
              f"{r['latency_ms'].get('p99', math.nan):.1f}/"
              f"{r['latency_ms'].get('max', math.nan):.1f} ms; end to end p99 "
              f"{r['end_to_end_ms'].get('p99', math.nan):.1f} ms; compute p50/p99 "
              f"{r['compute_ms'].get('p50', math.nan):.1f}/"
              f"{r['compute_ms'].get('p99', math.nan):.1f} ms; CPU "
              f"{100 * r['cpu_fraction_of_one_core']:.1f} % of one core; "
              f"diagnosis {r['diagnosis']}", flush=True)
    out = {"command": "benchmarks/bench_diagnosis.py" + (" --quick" if args.quick
                                                          else f" --seconds {seconds:g}")
           + "".join(f" --node-param {p}" for p in args.node_param)
           + "".join(f" --scenario {t!r}" for t in args.scenario),
           "targets": {"latency_p99_ms": 100.0, "cpu_fraction_of_one_core": 0.20},
           "machine": {"cpus": os.cpu_count(), "load_average_1_5_15_before": load_before,
                       "load_average_1_5_15_after": os.getloadavg(),
                       "python": platform.python_version()},
           "ros_domain_ids": domains,
           "settings": "node defaults: window_revolutions 120, publish_rate 2 Hz, noise_floor "
                       "0.5 um; 100-sample blocks at 100 Hz, 10 kHz, 0.5 um probe noise",
           "scenarios": results}
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    Path(args.out).write_text(json.dumps(out, indent=1), encoding="utf-8")
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
