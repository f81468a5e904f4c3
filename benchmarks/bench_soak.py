#!/usr/bin/env python3
"""Soak benchmark (issue 8): the three nodes for 10 minutes at real-time pacing with
a speed profile and runtime fault injections (scenario ``soak``).

Reports: sample gaps in the recorded probe stream (must be 0), dropped blocks
(published by rotor_sim vs recorded) and late blocks (the simulator's slow-downs
and lag), diagnosis latency percentiles (as the node reports them), CPU and
resident memory of each node over time (memory must not grow after warm-up).
Writes benchmarks/results/soak.json and docs/figures/soak.png.

    .venv/bin/python benchmarks/bench_soak.py [--duration 600]
"""
from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import psutil

from rotor_rub_sim.bag.info import bag_info
from rotor_rub_sim.bag.reader import read_bag
from rotor_rub_sim.wire.messages import decode_block
from rotor_rub_sim.rig import Supervisor
from rotor_rub_sim.scenario import load_scenario

ROOT = Path(__file__).resolve().parents[1]


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=600.0, help="s of simulated time")
    ap.add_argument("--period", type=float, default=5.0, help="s between CPU/RSS samples")
    args = ap.parse_args()
    os.environ.setdefault("ROS_DOMAIN_ID", str(1 + os.getpid() % 200))
    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    sc = load_scenario("soak").with_duration(args.duration)
    work = Path(tempfile.mkdtemp(prefix="soak_"))
    samples = []   # (wall, sim t, node, cpu %, rss MB)
    handles = {}

    def monitor(sup, t_sim):
        now = time.monotonic()
        for key, p in sup.procs.items():
            if key not in handles:
                handles[key] = psutil.Process(p.pid)
                handles[key].cpu_percent(None)
                continue
            try:
                samples.append((now, t_sim, key, handles[key].cpu_percent(None),
                                handles[key].memory_info().rss / 2**20))
            except psutil.NoSuchProcess:
                pass

    sup = Supervisor(sc, work / "out", work / "bags", status_period=30.0, echo=print,
                     monitor=monitor, monitor_period=args.period)
    run = sup.run()

    # ---- the bag: every probe sample there exactly once, in order ---------------------
    t_all = []
    for m in read_bag(run.bag, topics=["/rotor/probes"]):
        _, cols = decode_block("probes", m.data)
        t_all.append(cols["t"])
    t = np.concatenate(t_all) if t_all else np.zeros(0)
    sim_status = next((v for k, v in run.node_status.items() if "simulator" in k), {})
    fs = 10_000.0
    k = np.rint(t * fs).astype(np.int64)
    steps = np.diff(k)
    gaps = int(np.sum(steps > 1))
    overlaps = int(np.sum(steps < 1))
    info = bag_info(run.bag)
    recorded_blocks = info.topic_counts.get("/rotor/probes", 0)
    lat = np.array(run.diagnosis_latency_ms)
    lat = lat[np.isfinite(lat)]

    # ---- per node CPU and memory over time ---------------------------------------------
    nodes = {}
    for key in ("sim", "diagnosis", "recorder"):
        rows = [(w, ts, c, r) for w, ts, n, c, r in samples if n == key]
        if not rows:
            continue
        w, ts, cpu, rss = (np.array(x) for x in zip(*rows))
        half = ts >= ts.max() / 2
        # memory growth: slope of RSS over the second half (after warm-up), MB per minute
        slope = float(np.polyfit(w[half] / 60.0, rss[half], 1)[0]) if half.sum() > 3 else 0.0
        nodes[key] = {"cpu_percent_median": float(np.median(cpu)),
                      "cpu_percent_p95": float(np.percentile(cpu, 95)),
                      "rss_mb_start": float(rss[0]), "rss_mb_end": float(rss[-1]),
                      "rss_mb_max": float(rss.max()),
                      "rss_growth_mb_per_min_second_half": slope}
    out = {
        "duration_sim_s": run.sim_time_s, "wall_s": run.wall_s,
        "samples_recorded": int(len(t)), "sample_gaps": gaps, "sample_overlaps": overlaps,
        "first_sample_index": int(k[0]) if len(k) else None,
        "blocks_recorded": int(recorded_blocks),
        # a lost block would be a gap in the sample sequence (every block carries the
        # samples since the last); the first block must be sample 1
        "blocks_dropped": gaps + (int(k[0]) != 1 if len(k) else 1),
        "simulator_slowdowns": int(sim_status.get("slowdowns", -1)),
        "simulator_lag_s_last": float(sim_status.get("lag_s", "nan")),
        "diagnosis_latency_ms": ({p: float(np.percentile(lat, p)) for p in (50, 90, 99)}
                                 | {"max": float(lat.max()), "n": int(len(lat))})
        if len(lat) else None,
        "nodes": nodes, "events_applied": len(run.events_applied),
        "returncodes": run.returncodes,
    }
    res = ROOT / "benchmarks" / "results" / "soak.json"
    res.parent.mkdir(exist_ok=True)
    res.write_text(json.dumps(out, indent=2))
    _plot(samples, ROOT / "docs" / "figures" / "soak.png")
    print(json.dumps(out, indent=2))
    print(f"-> {res}")
    return 0 if out["blocks_dropped"] == 0 and overlaps == 0 else 1


def _plot(samples, path: Path) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, (a, b) = plt.subplots(2, 1, figsize=(8, 5), sharex=True)
    for key in ("sim", "diagnosis", "recorder"):
        rows = [(ts, c, r) for _, ts, n, c, r in samples if n == key]
        if rows:
            ts, c, r = zip(*rows)
            a.plot(ts, c, label=key)
            b.plot(ts, r, label=key)
    a.set_ylabel("CPU (% of one core)")
    b.set_ylabel("RSS (MB)")
    b.set_xlabel("simulated time (s)")
    a.legend()
    a.grid(alpha=0.3)
    b.grid(alpha=0.3)
    fig.suptitle("Soak: rotor_sim + rotor_diagnosis + rotor_recorder, real-time pacing")
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)


if __name__ == "__main__":
    sys.exit(main())
