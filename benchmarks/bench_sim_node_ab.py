#!/usr/bin/env python3
"""A/B of ``rotor_sim``'s CPU at real time: another source tree against this one, interleaved.

    git archive main | tar -x -C /tmp/base          # the tree to compare against
    .venv/bin/python benchmarks/bench_sim_node_ab.py --base /tmp/base [--repeats 4]

On a shared, loaded machine a figure from one run says little; the ratio of two
variants measured in turns in the same minutes does. Variants, each a fresh node
process per repeat (speed 550 rad/s, both convex points rub, 10 kHz, 100 Hz blocks,
as benchmarks/bench_sim_node.py measures it: psutil user + system CPU of the node over
``--seconds`` after 3 s settling, this process subscribed to every topic):
``base`` (the --base tree), ``branch`` (this tree, transducers at their defaults) and
``branch+effects`` (this tree with API 670 mounting, runout and a scratch, glitches,
dropouts, a sensitivity error, quantisation and noise). Prints the table and writes
``benchmarks/results/sim_node_ab.json``.
"""
from __future__ import annotations

import argparse
import json
import os
import signal
import statistics
import subprocess
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
RESULTS = REPO / "benchmarks" / "results" / "sim_node_ab.json"
EFFECTS = ["transducers.stations.compressor.mounting_angles_deg:=[45.0, 135.0]",
           "transducers.stations.turbine.mounting_angles_deg:=[45.0, 135.0]",
           "transducers.stations.compressor.runout.mechanical:=[4.0e-6, 2.0e-6]",
           "transducers.stations.compressor.runout.notch_depth:=6.0e-6",
           "transducers.probes.x_compressor.glitch_rate:=2.0",
           "transducers.probes.y_compressor.dropout_rate:=0.5",
           "transducers.probes.y_turbine.sensitivity_error:=0.05",
           "transducers.quantisation_step:=0.002", "probe_noise_std:=2.0e-7"]


def one_run(bench, tree: Path, extra: list[str], domain: int, seconds: float) -> tuple:
    import psutil
    cmd = [sys.executable, "-m", "rotor_rub_sim.nodes.sim_node", "--ros-args", "--params-file",
           str(tree / "msg_configs" / "rotor_sim.params.yaml"), "-p", "speed:=550.0"]
    for item in extra:
        cmd += ["-p", item]
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain), PYTHONPATH=str(tree))
    listener = bench.Listener(domain)
    proc = subprocess.Popen(cmd, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.STDOUT)
    try:
        bench.wait_for(lambda: listener.status_since(0.0), 40, "the first status report")
        ps = psutil.Process(proc.pid)
        time.sleep(3.0)
        c0, w0 = ps.cpu_times(), time.monotonic()
        time.sleep(seconds)
        c1, w1 = ps.cpu_times(), time.monotonic()
        realtime, _ = bench.achieved(listener, w0, w1)
        return (c1.user + c1.system - c0.user - c0.system) / (w1 - w0), realtime
    finally:
        listener.close()
        proc.send_signal(signal.SIGINT)
        proc.wait(timeout=20)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--base", required=True, type=Path, help="source tree to compare against")
    ap.add_argument("--repeats", type=int, default=4)
    ap.add_argument("--seconds", type=float, default=10.0, help="CPU window per run (s)")
    ap.add_argument("--domain", type=int, default=1 + os.getpid() % 200)
    args = ap.parse_args()
    sys.path.insert(0, str(REPO / "benchmarks"))
    import bench_sim_node as bench   # rclpy and the node harness: only when measuring
    variants = {"base": (args.base.resolve(), []), "branch": (REPO, []),
                "branch+effects": (REPO, EFFECTS)}
    cpu = {k: [] for k in variants}
    load0 = os.getloadavg()
    for r in range(args.repeats):
        for key, (tree, extra) in variants.items():
            share, realtime = one_run(bench, tree, extra, args.domain, args.seconds)
            cpu[key].append(share)
            print(f"repeat {r}  {key:15s} CPU {100 * share:5.1f} %  real-time {realtime:.3f}",
                  flush=True)
    out = {"base": str(args.base), "seconds": args.seconds, "load_before": load0,
           "load_after": os.getloadavg(), "cpu": cpu,
           "median": {k: statistics.median(v) for k, v in cpu.items()}}
    for key, value in out["median"].items():
        print(f"{key:15s} median {100 * value:5.1f} % of a core")
    RESULTS.parent.mkdir(parents=True, exist_ok=True)
    RESULTS.write_text(json.dumps(out, indent=1) + "\n", encoding="utf-8")
    return 0


if __name__ == "__main__":
    sys.exit(main())
