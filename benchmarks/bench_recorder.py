"""Recorder benchmark: does ``rotor_recorder`` keep up with N x the default data rate?

Default data rate = the simulator node at rate_factor 1: 100 Hz blocks of 100
samples (10 kHz) -> per block a probes PointCloud2 (100 x 9 float64), a contact
forces PointCloud2 (100 x 7), speed, two orbits, two wrenches, /clock, and a
keyphasor per revolution: ~8.9 messages and ~13 kB per block at 550 rad/s.

For each factor F a publisher process (contract QoS, raw CDR from FrameBuilder)
sends F x the default data for ``--seconds`` s of wall time to a recorder
process (the real node, default parameters); after SIGINT the bag is read back
and messages published vs recorded are counted per topic (loss = difference).
The CPU time of the recorder process is read from /proc. Two ways to go F x:

* ``blocks`` (what rotor_sim does at rate_factor F): 100 Hz messages, blocks
  of F x 100 samples -- F x the bytes, the same message rate;
* ``messages`` (stress; rotor_sim at publish_rate F x 100 Hz): blocks of 100
  samples at F x 100 Hz -- F x the bytes and F x the messages.

The publisher never bursts: if it falls behind by more than 20 ms (a stall of
its own on a busy machine) it shifts its schedule, as rotor_sim does, and the
rate it achieved is reported.

Bag size per simulated minute at default settings (zstd, 768 KiB chunks) is
measured on a direct recording of a 550 rad/s run (the same bytes the recorder
writes, see rotor_rub_sim.bag.direct).

    .venv/bin/python benchmarks/bench_recorder.py [--modes blocks,messages]
        [--factors 1,5,10,20] [--repeat 2] [--seconds 8] [--nice -10]

Prints a table and writes benchmarks/results/recorder.json (``--out`` to
change). Uses a private DDS domain (pid-derived ROS_DOMAIN_ID,
ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST).
"""
from __future__ import annotations

import argparse
import json
import math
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
CYCLE_SECONDS = 2.0   # simulated seconds pre-built, re-stamped cyclically
MAX_LAG_S = 0.02      # publisher behind by more than this: shift, don't burst
END_LINGER_S = 4.0    # > Fast DDS heartbeat period (3 s): time to repair the last samples
DEFAULT_BYTES_PER_S = 100 * (100 * 9 * 8 + 100 * 7 * 8)  # probe + force payload at 1x


def _env() -> dict:
    env = dict(os.environ)
    env.setdefault("ROS_DOMAIN_ID", str(1 + os.getpid() % 200))
    env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    env["PYTHONUNBUFFERED"] = "1"
    return env


# --------------------------------------------------------------------------- publisher process

def _cycle(factor: float, mode: str, speed: float):
    """(messages per block, sim seconds per block, blocks per wall second) of one cycle
    covering >= 2 s of simulated time, pre-built (re-stamped cyclically when replayed)."""
    from rotor_rub_sim.core.params import default_params
    from rotor_rub_sim.core.simulator import Simulator
    from rotor_rub_sim.bag.direct import disc_positions
    from rotor_rub_sim.wire.frames import FrameBuilder

    samples = int(round(100 * factor)) if mode == "blocks" else 100
    rate = 100.0 if mode == "blocks" else 100.0 * factor
    sim = Simulator(default_params(), speed, 10_000.0)
    frames = FrameBuilder(10_000.0, disc_positions(sim.model))
    n = max(4, int(math.ceil(CYCLE_SECONDS * 10_000.0 / samples)))
    return [frames.messages(sim.advance(samples)) for _ in range(n)], samples / 1e4, rate


def publisher(factor: float, seconds: float, speed: float, mode: str, out_json: str) -> None:
    """Publish FrameBuilder blocks at factor x the default data rate; counts to out_json."""
    import rclpy
    from rclpy.node import Node

    from rotor_rub_sim.wire.contract import load_contract

    from rotor_rub_sim.nodes.qos import qos_profile
    from rotor_rub_sim.wire.recording import message_class, restamp

    contract = load_contract()
    cycle, block_s, rate = _cycle(factor, mode, speed)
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
    n_blocks = int(round(seconds * rate))
    period = 1.0 / rate
    cycle_ns = int(round(len(cycle) * block_s * 1e9))
    t0 = start = time.perf_counter()
    shifts, late, nbytes = 0, 0.0, 0
    for i in range(n_blocks):
        offset = (i // len(cycle)) * cycle_ns
        for key, stamp, data in cycle[i % len(cycle)]:
            pubs[key].publish(restamp(data, stamp + offset) if offset else data)
            counts[key] += 1
            nbytes += len(data)
        due = t0 + (i + 1) * period
        wait = due - time.perf_counter()
        if wait > 0:
            time.sleep(wait)
        else:
            late = max(late, -wait)
            if -wait > MAX_LAG_S:  # no burst: shift the schedule like rotor_sim
                t0 -= wait
                shifts += 1
    elapsed = time.perf_counter() - start
    time.sleep(END_LINGER_S)  # reliable topics: a lost last sample is repaired after a heartbeat
    Path(out_json).write_text(json.dumps({
        "counts": counts, "elapsed_s": elapsed, "max_late_s": late, "schedule_shifts": shifts,
        "blocks": n_blocks, "samples_per_block": int(round(block_s * 1e4)),
        "blocks_per_s": rate, "bytes": nbytes}))
    node.destroy_node()
    rclpy.try_shutdown()


# --------------------------------------------------------------------------- one measurement

def _cpu_seconds(pid: int) -> float:
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def _priority(nice: int):
    """preexec_fn raising the scheduling priority of a child (negative nice needs root)."""
    if not nice:
        return None
    return lambda: os.nice(nice)


def run_factor(factor: float, seconds: float, speed: float, work: Path, nice: int = 0,
               mode: str = "blocks") -> dict:
    """Recorder + publisher at one rate factor; returns the counts and the loss."""
    from rotor_rub_sim.wire.contract import load_contract
    from rotor_rub_sim.bag.info import bag_info

    env = _env()
    tag = f"{mode}_x{factor:g}_{time.monotonic_ns()}"
    bag = work / f"bench_{tag}"
    counts_file = work / f"published_{tag}.json"
    rec = subprocess.Popen([sys.executable, "-m", "rotor_rub_sim.nodes.recorder_node",
                            "--ros-args", "-p", f"output:={bag}", "-p", "status_period:=0.0"],
                           env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                           preexec_fn=_priority(nice))
    try:
        pub = subprocess.run([sys.executable, __file__, "--publisher", str(factor),
                              "--seconds", str(seconds), "--speed", str(speed),
                              "--mode", mode, "--out", str(counts_file)], env=env, timeout=seconds * 3 + 60,
                             preexec_fn=_priority(nice))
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
    elapsed = published["elapsed_s"]
    return {
        "mode": mode,
        "factor": factor,
        "blocks_per_s": published["blocks"] / elapsed,
        "samples_per_block": published["samples_per_block"],
        "data_rate_factor": published["bytes"] / elapsed / DEFAULT_BYTES_PER_S,
        "mb_per_s": published["bytes"] / elapsed / 1e6,
        "messages_published": sent,
        "messages_recorded": info.message_count,
        "lost": sum(loss.values()),
        "lost_by_topic": {k: v for k, v in loss.items() if v},
        "messages_per_s": sent / elapsed,
        "publisher_elapsed_s": elapsed,
        "publisher_max_late_s": published["max_late_s"],
        "publisher_schedule_shifts": published["schedule_shifts"],
        "recorder_cpu_s": cpu,
        "recorder_cpu_fraction": cpu / elapsed,
        "bag_mb": data_mb,
        "simulated_s": info.duration_ns / 1e9,
        "recorder_log_tail": log.strip().splitlines()[-1:] if log else [],
        "nice": nice,
        "load_average_1min": os.getloadavg()[0],
    }


def bag_size_per_minute(speed: float, seconds: float, work: Path) -> dict:
    """Bytes per simulated minute of a direct recording at default bag settings."""
    import math

    from rotor_rub_sim.core.params import default_params
    from rotor_rub_sim.bag.info import bag_info
    from rotor_rub_sim.bag.direct import SpeedProfile, record_run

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


def _row_text(row: dict) -> str:
    return (f"{row['mode']:8s} x{row['factor']:<4g} {row['blocks_per_s']:5.0f} blocks/s of "
            f"{row['samples_per_block']:5d} samples {row['mb_per_s']:5.1f} MB/s "
            f"{row['messages_per_s']:6.0f} msg/s  published {row['messages_published']:6d} "
            f"recorded {row['messages_recorded']:6d}  lost {row['lost']:4d} "
            f"{row['lost_by_topic'] or ''}  recorder CPU "
            f"{100 * row['recorder_cpu_fraction']:5.1f} %  (load {row['load_average_1min']:.1f})")


def _no_loss_up_to(rows: list[dict], mode: str) -> float:
    """Largest factor with no loss in any repetition at it and at every smaller factor."""
    best = 0.0
    for factor in sorted({r["factor"] for r in rows if r["mode"] == mode}):
        if any(r["lost"] for r in rows if r["mode"] == mode and r["factor"] == factor):
            break
        best = factor
    return best


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--modes", default="blocks,messages",
                    help="blocks: 100 Hz, F x 100-sample blocks (rotor_sim at rate_factor F); "
                         "messages: F x 100 Hz of 100-sample blocks (stress); comma-separated")
    ap.add_argument("--factors", default="1,5,10,20",
                    help="rate factors (x default data rate), comma-separated")
    ap.add_argument("--repeat", type=int, default=1, help="repetitions of every measurement")
    ap.add_argument("--seconds", type=float, default=8.0, help="wall seconds per measurement")
    ap.add_argument("--speed", type=float, default=550.0, help="rad/s of the published run")
    ap.add_argument("--size-seconds", type=float, default=10.0,
                    help="simulated seconds of the bag-size measurement")
    ap.add_argument("--nice", type=int, default=0,
                    help="nice value of the recorder and publisher processes (e.g. -10 on a "
                         "shared machine; negative needs root)")
    ap.add_argument("--out", default=str(RESULTS), help="result JSON")
    ap.add_argument("--publisher", type=float, help=argparse.SUPPRESS)
    ap.add_argument("--mode", default="blocks", help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.publisher is not None:
        publisher(args.publisher, args.seconds, args.speed, args.mode, args.out)
        return 0
    modes = [m for m in args.modes.split(",") if m]
    if any(m not in ("blocks", "messages") for m in modes):
        ap.error(f"--modes {args.modes!r}: blocks and/or messages")
    work = Path(tempfile.mkdtemp(prefix="bench_recorder_"))
    try:
        rows = []
        for _ in range(args.repeat):
            for mode in modes:
                for factor in (float(f) for f in args.factors.split(",")):
                    row = run_factor(factor, args.seconds, args.speed, work, args.nice, mode)
                    rows.append(row)
                    print(_row_text(row), flush=True)
        sizes = bag_size_per_minute(args.speed, args.size_seconds, work)
        for comp, s in sizes.items():
            print(f"bag size at {args.speed:g} rad/s, {comp:4s}: "
                  f"{s['mb_per_simulated_minute']:6.1f} MB per simulated minute "
                  f"(direct recording {s['direct_realtime_factor']:.1f}x real time)")
        result = {
            "command": "benchmarks/bench_recorder.py " + " ".join(
                sys.argv[1:] if argv is None else argv),
            "host": {"cpus": os.cpu_count(), "machine": platform.machine(),
                     "python": platform.python_version(),
                     "load_average_1min_at_end": os.getloadavg()[0]},
            "seconds_per_measurement": args.seconds, "speed": args.speed, "nice": args.nice,
            "repeat": args.repeat, "rows": rows,
            "no_loss_up_to_factor": {m: _no_loss_up_to(rows, m) for m in modes},
            "bag_size": sizes,
        }
        out = Path(args.out)
        out.parent.mkdir(parents=True, exist_ok=True)
        out.write_text(json.dumps(result, indent=2) + "\n")
        for m in modes:
            print(f"{m}: no loss in {args.repeat} run(s) up to "
                  f"x{result['no_loss_up_to_factor'][m]:g} the default data rate")
        print(f"-> {out}")
    finally:
        shutil.rmtree(work, ignore_errors=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
