#!/usr/bin/env python3
"""A/B of the core integrator: another source tree against this one, in turns.

    git archive main | tar -x -C /tmp/base          # the tree to compare against
    .venv/bin/python benchmarks/bench_core_ab.py --base /tmp/base [--rounds 3]

On a shared, loaded 2-core machine one figure says little; the ratio of two trees
measured in turns in the same minutes does. Each round runs, for the base tree and
then this one, a fresh process per variant (the numba cache of each tree its own)
that advances ``--seconds`` simulated seconds ``--repeats`` times after a settling
advance and reports the median CPU-time (``time.process_time``) real-time factor of
``Simulator.advance`` (table1 at ``--speed``, 10 kHz, the default ``record="probes"``):

- ``3 el.``: both convex points rub (the issue-16 target row);
- ``24 el.``: the same on the 24-element mesh (truncated modal basis, default band);
- ``3 el. contacts off``, ``... no output``: the floor rows (no contact work; no
  recorded samples either).

Prints per-round figures and the median ratio this/base per variant, and writes
``benchmarks/results/core_ab.json``.
"""
from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
RESULTS = REPO / "benchmarks" / "results" / "core_ab.json"
VARIANTS = {"3 el.": (1, True, True), "24 el.": (8, True, True),
            "3 el. contacts off": (1, False, True),
            "3 el. contacts off, no output": (1, False, False)}

# run in the measured tree's process (PYTHONPATH = that tree): prints one number
_CHILD = r"""
import statistics, sys, time
from rotor_rub_sim.core.params import apply_overrides, table1_params
from rotor_rub_sim.core.simulator import Simulator
eps, contacts, record, speed, seconds, repeats = (int(sys.argv[1]), sys.argv[2] == "1",
    sys.argv[3] == "1", float(sys.argv[4]), float(sys.argv[5]), int(sys.argv[6]))
p = table1_params()
if not contacts:
    p = apply_overrides(p, {"contact.convex_points.0.enabled": False,
                            "contact.convex_points.1.enabled": False})
sim = Simulator(p, speed, 10_000.0, elements_per_segment=eps)
n = int(seconds * 10_000)
sim.advance(n, record=record)        # untimed: cache load, transient, first touch
runs = []
for _ in range(repeats):
    t0 = time.process_time()
    sim.advance(n, record=record)
    runs.append(seconds / (time.process_time() - t0))
print(statistics.median(runs))
"""


def measure(tree: Path, variant: tuple, args) -> float:
    eps, contacts, record = variant
    env = dict(os.environ, PYTHONPATH=str(tree))
    out = subprocess.run([sys.executable, "-c", _CHILD, str(eps), "1" if contacts else "0",
                          "1" if record else "0", str(args.speed), str(args.seconds),
                          str(args.repeats)], env=env, capture_output=True, text=True,
                         check=True, cwd=tree)
    return float(out.stdout.strip().splitlines()[-1])


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter,
                                 epilog="\n\n".join(__doc__.split("\n\n")[1:]))
    ap.add_argument("--base", type=Path, required=True, help="source tree to compare against")
    ap.add_argument("--rounds", type=int, default=3, help="base/this turns (default 3)")
    ap.add_argument("--repeats", type=int, default=5, help="timed advances per process")
    ap.add_argument("--seconds", type=float, default=2.0, help="simulated s per advance")
    ap.add_argument("--speed", type=float, default=550.0, help="rad/s (default 550)")
    ap.add_argument("--out", type=Path, default=RESULTS)
    args = ap.parse_args()
    if not (args.base / "rotor_rub_sim" / "core" / "kernel.py").is_file():
        ap.error(f"--base {args.base}: not a rotor_rub_sim source tree")
    if args.rounds < 1 or args.repeats < 1 or not 0.1 <= args.seconds <= 60:
        ap.error("--rounds, --repeats >= 1 and --seconds in [0.1, 60]")
    trees = {"base": args.base.resolve(), "this": REPO}
    figures = {name: {t: [] for t in trees} for name in VARIANTS}
    for r in range(args.rounds):
        for name, variant in VARIANTS.items():
            for label, tree in trees.items():
                figures[name][label].append(measure(tree, variant, args))
            print(f"round {r + 1}/{args.rounds} {name:32s} base {figures[name]['base'][-1]:7.0f}x"
                  f"  this {figures[name]['this'][-1]:7.0f}x", flush=True)
    summary = {}
    print(f"\n{'variant':32s} {'base':>8s} {'this':>8s}  ratio this/base (per round)")
    for name, f in figures.items():
        ratios = [b and t / b for b, t in zip(f["base"], f["this"])]
        summary[name] = {"base_x": statistics.median(f["base"]),
                         "this_x": statistics.median(f["this"]),
                         "ratio_median": statistics.median(ratios), "ratios": ratios,
                         "base_runs": f["base"], "this_runs": f["this"]}
        print(f"{name:32s} {summary[name]['base_x']:7.0f}x {summary[name]['this_x']:7.0f}x  "
              f"{summary[name]['ratio_median']:.2f} ({', '.join(f'{x:.2f}' for x in ratios)})")
    load = os.getloadavg()
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps({"base": str(args.base), "speed": args.speed,
                                    "seconds": args.seconds, "repeats": args.repeats,
                                    "rounds": args.rounds, "loadavg_at_end": load,
                                    "variants": summary}, indent=1) + "\n")
    print(f"load average at the end {load[0]:.1f}; wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
