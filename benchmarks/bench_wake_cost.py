#!/usr/bin/env python3
"""What a 10 ms sleep between calls costs on this machine (the sim node's situation).

The simulator node sleeps ~9 ms between 100 Hz blocks. On a VM whose vCPU idles in
between, the same work then costs more CPU than back to back (caches refilled after
the idle). This measures ``Simulator.advance(100)`` (default rotor, 550 rad/s, one
10 ms block) as thread CPU time, back to back and once every ``--period`` s, median
of ``--calls`` calls each, pinned to one core; plus the CPU of a thread that only
wakes at that period and does nothing. Writes benchmarks/results/wake_cost.json.

    .venv/bin/python benchmarks/bench_wake_cost.py [--calls 300] [--period 0.01]
"""
from __future__ import annotations

import argparse
import json
import os
import statistics
import time
from pathlib import Path

from rotor_rub_sim.core.params import default_params
from rotor_rub_sim.core.simulator import Simulator

RESULTS = Path(__file__).resolve().parent / "results" / "wake_cost.json"


def advance_cost(sim: Simulator, calls: int, period: float) -> float:
    """Median thread CPU (s) of advance(100), one call every ``period`` s (0: back to back)."""
    times = []
    next_t = time.monotonic()
    for _ in range(calls):
        t0 = time.thread_time()
        sim.advance(100)
        times.append(time.thread_time() - t0)
        if period > 0:
            next_t += period
            delay = next_t - time.monotonic()
            if delay > 0:
                time.sleep(delay)
    return statistics.median(times)


def idle_wake_cpu(period: float, seconds: float = 4.0) -> float:
    """CPU fraction of a loop that only sleeps to the next period."""
    c0, w0 = time.process_time(), time.monotonic()
    next_t = w0
    while time.monotonic() - w0 < seconds:
        next_t += period
        delay = next_t - time.monotonic()
        if delay > 0:
            time.sleep(delay)
    return (time.process_time() - c0) / (time.monotonic() - w0)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--calls", type=int, default=300)
    ap.add_argument("--period", type=float, default=0.01)
    args = ap.parse_args()
    try:
        os.sched_setaffinity(0, {sorted(os.sched_getaffinity(0))[0]})
    except (AttributeError, OSError):
        pass
    sim = Simulator(default_params(), 550.0)
    sim.advance(2000)
    hot = advance_cost(sim, args.calls, 0.0)
    cold = advance_cost(sim, args.calls, args.period)
    idle = idle_wake_cpu(args.period)
    print(f"advance(100), median thread CPU: back to back {hot * 1e6:.0f} us, "
          f"one call every {args.period * 1e3:g} ms {cold * 1e6:.0f} us "
          f"(+{(cold - hot) * 1e6:.0f} us); a thread that only wakes every "
          f"{args.period * 1e3:g} ms: {100 * idle:.1f} % of a core")
    RESULTS.parent.mkdir(parents=True, exist_ok=True)
    RESULTS.write_text(json.dumps({
        "command": f"python benchmarks/bench_wake_cost.py --calls {args.calls} "
                   f"--period {args.period:g}",
        "advance_100_back_to_back_s": hot, "advance_100_every_period_s": cold,
        "idle_wake_cpu_fraction": idle, "period_s": args.period,
        "load_average_1min": os.getloadavg()[0]}, indent=1))
    print(f"-> {RESULTS}")


if __name__ == "__main__":
    main()
