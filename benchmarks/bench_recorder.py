"""Recorder benchmark: does ``rotor_recorder`` keep up with N x the default data rate?

Default data rate = the simulator node at rate_factor 1: 100 Hz blocks of 100
samples (10 kHz) -> per block a probes PointCloud2 (100 x 9 float64), a contact
forces PointCloud2 (100 x 7), speed, two orbits, two wrenches, /clock, and a
keyphasor per revolution: ~9.9 messages and ~13 kB per block at 550 rad/s.

For each factor F a publisher process (contract QoS, raw CDR from FrameBuilder)
sends F x 100 blocks per second of wall time for ``--seconds`` s to a recorder
process (the real node, default parameters); after SIGINT the bag is read back
and messages published vs recorded are counted per topic (loss = difference).
The CPU time of the recorder process is read from /proc.

Bag size per simulated minute at default settings (zstd, 768 KiB chunks) is
measured on a direct recording of a 550 rad/s run (the same bytes the recorder
writes, see rotor_rub_sim.io.direct) and on the recorder's own bags.

    .venv/bin/python benchmarks/bench_recorder.py [--factors 1,5,10,20] [--seconds 8]

Prints a table and writes benchmarks/results/recorder.json. Uses a private DDS
domain (pid-derived ROS_DOMAIN_ID, ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST).
"""
from __future__ import annotations

import argparse
import json
import os
import platform
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
RESULTS = REPO / "benchmarks" / "results" / "recorder.json"
BLOCK_PERIOD_NS = 10_000_000  # 100 Hz blocks of simulated time
CYCLE_BLOCKS = 200            # pre-built blocks (2 s simulated), re-stamped cyclically


def _env() -> dict:
    env = dict(os.environ)
    env.setdefault("ROS_DOMAIN_ID", str(1 + os.getpid() % 200))
    env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    env["PYTHONUNBUFFERED"] = "1"
    return env


# --------------------------------------------------------------------------- publisher process

def publisher(factor: float, seconds: float, speed: float, out_json: str) -> None:
    """Publish FrameBuilder blocks at factor x 100 Hz; write per-topic counts to out_json."""
    import rclpy
    from rclpy.node import Node

    from rotor_rub_sim.contract import load_contract, qos_profile
    from rotor_rub_sim.core.params import default_params
    from rotor_rub_sim.core.simulator import Simulator
    from rotor_rub_sim.io.direct import disc_positions
    from rotor_rub_sim.io.frames import FrameBuilder
    from rotor_rub_sim.io.recording import message_class, restamp

    contract = load_contract()
    sim = Simulator(default_params(), speed, 10_000.0)
    frames = FrameBuilder(10_000.0, disc_positions(sim.model))
    cycle = [frames.messages(sim.advance(100)) for _ in range(CYCLE_BLOCKS)]
    rclpy.init()
    node = Node("bench_publisher")
    keys = sorted({k for block in cycle for k, _, _ in block})
    pubs = {k: node.create_publisher(message_class(contract[k].type), contract[k].name,
                                     qos_profile(contract[k])) for k in keys}
    deadline = time.monotonic() + 20.0
    while any(p.get_subscription_count() == 0 for p in pubs.values()):
        if time.monotonic() > deadline:
            raise SystemExit("recorder never subscribed")
        time.sleep(0.05)
    time.sleep(1.0)  # let the recorder side match every writer too
    counts = dict.fromkeys(keys, 0)
    n_blocks = int(round(seconds * 100 * factor))
    period = 1.0 / (100.0 * factor)
    t0 = time.perf_counter()
    late = 0.0
    for i in range(n_blocks):
        offset = (i // CYCLE_BLOCKS) * CYCLE_BLOCKS * BLOCK_PERIOD_NS
        for key, stamp, data in cycle[i % CYCLE_BLOCKS]:
            pubs[key].publish(restamp(data, stamp + offset) if offset else data)
            counts[key] += 1
        due = t0 + (i + 1) * period
        wait = due - time.perf_counter()
        if wait > 0:
            time.sleep(wait)
        else:
            late = max(late, -wait)
    elapsed = time.perf_counter() - t0
    time.sleep(1.0)  # reliable topics: let the last samples be acknowledged
    Path(out_json).write_text(json.dumps({"counts": counts, "elapsed_s": elapsed,
                                          "max_late_s": late, "blocks": n_blocks}))
    node.destroy_node()
    rclpy.try_shutdown()


# --------------------------------------------------------------------------- one measurement

def _cpu_seconds(pid: int) -> float:
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def run_factor(factor: float, seconds: float, speed: float, work: Path) -> dict:
    """Recorder + publisher at one rate factor; returns the counts and the loss."""
    from rotor_rub_sim.contract import load_contract
    from rotor_rub_sim.io.bag import bag_info

    env = _env()
    bag = work / f"bench_x{factor:g}"
    counts_file = work / f"published_x{factor:g}.json"
    rec = subprocess.Popen([sys.executable, "-m", "rotor_rub_sim.nodes.recorder_node",
                            "--ros-args", "-p", f"output:={bag}", "-p", "status_period:=0.0"],
                           env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    try:
        pub = subprocess.run([sys.executable, __file__, "--publisher", str(factor),
                              "--seconds", str(seconds), "--speed", str(speed),
                              "--out", str(counts_file)], env=env, timeout=seconds * 3 + 60)
        if pub.returncode:
            raise RuntimeError(f"publisher failed ({pub.returncode})")
        cpu = _cpu_seconds(rec.pid)
        rec.send_signal(signal.SIGINT)
        log, _ = rec.communicate(timeout=30)
    finally:
        if rec.poll() is None:
            rec.kill()
    published = json.loads(counts_file.read_text())
    info = bag_info(bag)
    contract = load_contract()
    recorded = {contract.by_name(name).key: n for name, n in info.topic_counts.items()}
    loss = {k: n - recorded.get(k, 0) for k, n in published["counts"].items()}
    sent = sum(published["counts"].values())
    data_mb = info.size_bytes / 1e6
    return {
        "factor": factor,
        "blocks_per_s": 100.0 * factor,
        "messages_published": sent,
        "messages_recorded": info.message_count,
        "lost": sum(loss.values()),
        "lost_by_topic": {k: v for k, v in loss.items() if v},
        "messages_per_s": sent / published["elapsed_s"],
        "publisher_elapsed_s": published["elapsed_s"],
        "publisher_max_late_s": published["max_late_s"],
        "recorder_cpu_s": cpu,
        "recorder_cpu_fraction": cpu / published["elapsed_s"],
        "bag_mb": data_mb,
        "simulated_s": info.duration_ns / 1e9,
        "recorder_log_tail": log.strip().splitlines()[-1:] if log else [],
    }


def bag_size_per_minute(speed: float, seconds: float, work: Path) -> dict:
    """Bytes per simulated minute of a direct recording at default bag settings."""
    import math

    from rotor_rub_sim.core.params import default_params
    from rotor_rub_sim.io.bag import bag_info
    from rotor_rub_sim.io.direct import SpeedProfile, record_run

    out = {}
    for compression in ("zstd", "lz4", "none"):
        bag = work / f"size_{compression}"
        t0 = time.perf_counter()
        stats = record_run(default_params(), bag, SpeedProfile.constant(speed, seconds),
                           settle_revolutions=0, compression=compression)
        wall = time.perf_counter() - t0
        size = bag_info(bag).size_bytes
        out[compression] = {"bytes": size, "simulated_s": stats.simulated_s,
                            "mb_per_simulated_minute": size / stats.simulated_s * 60 / 1e6,
                            "direct_wall_s": wall,
                            "direct_realtime_factor": stats.simulated_s / wall}
        assert math.isfinite(out[compression]["mb_per_simulated_minute"])
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--factors", default="1,5,10,20",
                    help="rate factors (x default data rate), comma-separated")
    ap.add_argument("--seconds", type=float, default=8.0, help="wall seconds per factor")
    ap.add_argument("--speed", type=float, default=550.0, help="rad/s of the published run")
    ap.add_argument("--size-seconds", type=float, default=10.0,
                    help="simulated seconds of the bag-size measurement")
    ap.add_argument("--publisher", type=float, help=argparse.SUPPRESS)
    ap.add_argument("--out", help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.publisher is not None:
        publisher(args.publisher, args.seconds, args.speed, args.out)
        return 0
    work = Path(tempfile.mkdtemp(prefix="bench_recorder_"))
    try:
        rows = []
        for factor in (float(f) for f in args.factors.split(",")):
            row = run_factor(factor, args.seconds, args.speed, work)
            rows.append(row)
            print(f"x{factor:<4g} {row['blocks_per_s']:6.0f} blocks/s "
                  f"{row['messages_per_s']:7.0f} msg/s  published {row['messages_published']:6d} "
                  f"recorded {row['messages_recorded']:6d}  lost {row['lost']:4d} "
                  f"{row['lost_by_topic'] or ''}  recorder CPU "
                  f"{100 * row['recorder_cpu_fraction']:5.1f} %  bag {row['bag_mb']:.1f} MB",
                  flush=True)
        sizes = bag_size_per_minute(args.speed, args.size_seconds, work)
        for comp, s in sizes.items():
            print(f"bag size at {args.speed:g} rad/s, {comp:4s}: "
                  f"{s['mb_per_simulated_minute']:6.1f} MB per simulated minute "
                  f"(direct recording {s['direct_realtime_factor']:.1f}x real time)")
        ok = [r["factor"] for r in rows if r["lost"] == 0]
        result = {
            "command": "benchmarks/bench_recorder.py " + " ".join(argv or sys.argv[1:]),
            "host": {"cpus": os.cpu_count(), "machine": platform.machine(),
                     "python": platform.python_version(),
                     "load_average_1min": os.getloadavg()[0]},
            "seconds_per_factor": args.seconds, "speed": args.speed,
            "rows": rows, "no_loss_up_to_factor": max(ok) if ok else 0.0,
            "bag_size": sizes,
        }
        RESULTS.parent.mkdir(parents=True, exist_ok=True)
        RESULTS.write_text(json.dumps(result, indent=2) + "\n")
        print(f"no loss up to x{result['no_loss_up_to_factor']:g} the default data rate; "
              f"-> {RESULTS.relative_to(REPO)}")
    finally:
        shutil.rmtree(work, ignore_errors=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
