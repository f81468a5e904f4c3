#!/usr/bin/env python3
"""Start-up benchmark (issue 16 target: a whole 1-revolution ``simulate --json`` <= 0.35 s).

Runs ``rotor-rub-sim simulate --speed 550 --revolutions 1 --settle 0 --json`` as a
fresh process, repeatedly, with the default engine (auto: interpreted, no numba) and
with ``--engine jit`` (numba imported, the cached kernel loaded), interleaved, next to
``python -c pass`` and ``python -c "import numpy"`` as the floors a Python process
with NumPy cannot go below. Reports the medians of wall time and of CPU time
(user + system of the child) and writes benchmarks/results/startup.json. The first
round is untimed (it may compile the numba cache after an edit, and it writes the
bytecode caches: the children run without PYTHONDONTWRITEBYTECODE, as an installed
package has its .pyc files).

    .venv/bin/python benchmarks/bench_startup.py [--repeats 9]
"""
from __future__ import annotations

import argparse
import json
import os
import resource
import statistics
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SIMULATE = [sys.executable, "-m", "rotor_rub_sim.cli", "simulate", "--speed", "550",
            "--revolutions", "1", "--settle", "0", "--json"]
CASES = {
    "python -c pass": [sys.executable, "-c", "pass"],
    "python -c 'import numpy'": [sys.executable, "-c", "import numpy"],
    "simulate (auto: interpreted)": SIMULATE,
    "simulate --engine jit": SIMULATE + ["--engine", "jit"],
}


ENV = {**{k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"},
       "PYTHONPATH": str(ROOT)}


def timed(cmd: list[str]) -> tuple[float, float]:
    """(wall s, CPU s of the child) of one run of ``cmd``."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    subprocess.run(cmd, cwd=ROOT, check=True, stdout=subprocess.DEVNULL, env=ENV)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return wall, (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter,
                                 epilog=__doc__.split("\n\n", 1)[1])
    ap.add_argument("--repeats", type=int, default=9, help="timed rounds (each runs every case)")
    args = ap.parse_args()
    if args.repeats < 1:
        ap.error(f"--repeats = {args.repeats}: must be >= 1")
    for cmd in CASES.values():
        timed(cmd)                       # untimed: caches, a possible numba compile
    runs = {name: [] for name in CASES}
    for k in range(args.repeats):
        for name, cmd in CASES.items():
            runs[name].append(timed(cmd))
        print(f"round {k + 1}/{args.repeats}", file=sys.stderr)
    load = os.getloadavg()[0]
    out = {"repeats": args.repeats, "load_average_1min": load, "target_s": 0.35, "cases": {}}
    print(f"| case | wall s (median) | CPU s (median) |  (load {load:.1f})")
    print("|---|---|---|")
    for name, values in runs.items():
        wall = statistics.median(v[0] for v in values)
        cpu = statistics.median(v[1] for v in values)
        out["cases"][name] = {"wall_s": wall, "cpu_s": cpu, "runs": values}
        print(f"| {name} | {wall:.3f} | {cpu:.3f} |")
    path = ROOT / "benchmarks" / "results" / "startup.json"
    path.write_text(json.dumps(out, indent=1) + "\n", encoding="utf-8")
    print(f"-> {path.relative_to(ROOT)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
