#!/usr/bin/env python3
"""Benchmark of the full bifurcation sweep (issue 3 target: < 120 s wall on 2 cores).

601 speeds, 200-800 rad/s in 1 rad/s steps, table1, both discs; each point records
300 revolutions after settling from the previous speed (state carried).

Designs (``--design``), for a machine with 2 cores:

``updown`` (default)  one run-up 200 -> 800 and one coast-down 800 -> 200, each a
                      single unbroken chain of 601 points, on one core each. The
                      wall time is that of one faithful run-up (a carried-state chain
                      is sequential by nature) and the second core buys the other
                      branch of any hysteresis instead of an artificial restart.
``chunks``            one run-up split into 2 contiguous chains (200-500, 501-800),
                      each starting fresh with ``--settle`` revolutions: half the
                      wall time, but the second chain does not inherit the state of
                      the first, so a jump near its start can land on another branch.

Prints wall time, points/s, the realtime factor and the CPU time of the longest
chain (the wall time on an idle machine: this one is shared, so the wall time
depends on the load, which is recorded); writes benchmarks/results/sweep.json
(one entry per design) and the bifurcation diagram to
docs/figures/bifurcation_default.png (updown; the package default rotor).

    .venv/bin/python benchmarks/bench_sweep.py [--design updown|chunks] [--workers 2]
"""
from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import time
from pathlib import Path

import numpy as np

from rotor_rub_sim.studies.sweep import SweepDefinition, parse_speeds, plan_sweep, run_sweep
from rotor_rub_sim.core.params import default_params, load_params
from rotor_rub_sim.plots import figures as plots

ROOT = Path(__file__).resolve().parent.parent


def branch_comparison(res) -> dict:
    """Run-up against coast-down: speeds where the label or the Poincaré mean differ."""
    if res.shape[0] < 2:
        return {}
    lab = res.data["label"][:, 0, 0]            # (2, S, disc)
    py = np.nanmean(res.data["poincare_y"][:, 0, 0], axis=-1)   # (2, S, disc)
    size = np.nanmax(np.abs(res.data["poincare_y"][:, 0, 0]))
    diff = np.abs(py[0] - py[1])
    sp = res.speeds
    return {"label_differs_at": [float(sp[s]) for s in np.flatnonzero((lab[0] != lab[1])
                                                                     .any(axis=1))],
            "poincare_mean_differs_by_more_than_1pct_at": [
                float(sp[s]) for s in np.flatnonzero((diff > 0.01 * size).any(axis=1))],
            "max_poincare_mean_difference_m": float(diff.max())}


def critical_path(res) -> dict:
    """CPU seconds of each chain (its points run one after the other): the longest is
    the wall time on an otherwise idle machine with a core per chain."""
    cpu = res.data["cpu_s"].ravel()
    chains = plan_sweep(res.definition, res.meta["params"]).chains
    per_chain = [float(cpu[c].sum()) for c in chains]
    return {"cpu_s_total": float(cpu.sum()), "cpu_s_per_chain": per_chain,
            "critical_path_cpu_s": max(per_chain),
            "realtime_factor_per_cpu_s": float(res.data["simulated_s"].sum() / cpu.sum())}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--design", choices=("updown", "chunks"), default="updown")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--speeds", default="200:800:1")
    ap.add_argument("--settle", type=float, default=300, help="revolutions at a fresh start")
    ap.add_argument("--settle-carry", type=float, default=150,
                    help="revolutions after each 1 rad/s step")
    ap.add_argument("--revolutions", type=float, default=300)
    ap.add_argument("--scheduler", help="Dask scheduler address instead of the process pool")
    ap.add_argument("--keep", help="also keep the sweep .npz here")
    ap.add_argument("--figure", help="bifurcation PNG (default docs/figures/bifurcation_default"
                                     ".png; benchmarks/results/..._chunks.png for chunks)")
    ap.add_argument("--results", default=str(ROOT / "benchmarks" / "results" / "sweep.json"))
    ap.add_argument("--params", help="parameter YAML (default: the package default; the "
                    "figures in the README were measured on data/calibrated_first_pass.yaml, "
                    "the default until issue 19)")
    args = ap.parse_args()
    if args.figure is None:
        args.figure = str(ROOT / "docs/figures/bifurcation_default.png" if args.design == "updown"
                          else ROOT / "benchmarks/results/bifurcation_table1_chunks.png")
    mode, chunks = ("updown", 1) if args.design == "updown" else ("runup", args.workers)
    d = SweepDefinition(speeds=tuple(parse_speeds(args.speeds)), mode=mode, chunks=chunks,
                        settle=args.settle, settle_carry=args.settle_carry,
                        revolutions=args.revolutions)
    load0 = os.getloadavg()[0]
    t0 = time.perf_counter()
    params = load_params(args.params) if args.params else default_params()
    res = run_sweep(d, params, args.keep, workers=args.workers,
                    scheduler=args.scheduler, restart=True)
    wall = time.perf_counter() - t0
    t = res.meta["timing"]
    n = int(np.prod(res.shape))
    chains = plan_sweep(res.definition, res.meta["params"]).chains
    print(f"design {args.design}: {n} points ({res.shape[0]} branch(es) x {res.shape[3]} speeds) "
          f"in {len(chains)} chains of {', '.join(str(len(c)) for c in chains)} points, "
          f"on {args.workers} workers")
    print(f"  wall {wall:.1f} s, {n / wall:.2f} points/s, simulated {t['simulated_s']:.0f} s: "
          f"realtime factor {t['realtime_factor_per_core']:.1f}x per core, "
          f"{t['simulated_s'] / wall:.1f}x aggregate")
    print(f"  analysis share of worker time "
          f"{1 - res.data['sim_wall_s'].sum() / res.data['wall_s'].sum():.1%}; "
          f"load average before {load0:.2f}, after {os.getloadavg()[0]:.2f}")
    cp = critical_path(res)
    print(f"  CPU time {cp['cpu_s_total']:.1f} s ({cp['realtime_factor_per_cpu_s']:.1f}x real "
          f"time per CPU second); longest chain {cp['critical_path_cpu_s']:.1f} CPU s = the wall "
          f"time on an idle machine with one core per chain")
    for b, branch in enumerate(res.branches):
        for disc in res.discs:
            print(f"  {branch:9s} {disc:10s} " + "; ".join(str(x) for x in res.bands(disc, b)))
    fig = plots.bifurcation_figure(res, title=f"table1, {args.design}: {res.shape[3]} speeds, "
                                               f"{args.revolutions:g} rev per point")
    plots.save(fig, args.figure)
    print(f"  figure -> {args.figure}")
    out = {"command": " ".join([Path(sys.executable).name] + sys.argv),
           "design": args.design, "workers": args.workers, "points": n,
           "wall_s": wall, "points_per_s": n / wall,
           "realtime_factor_per_core": t["realtime_factor_per_core"],
           "realtime_factor_aggregate": t["simulated_s"] / wall,
           "simulated_s": t["simulated_s"],
           "analysis_share": float(1 - res.data["sim_wall_s"].sum() / res.data["wall_s"].sum()),
           "target_wall_s": 120.0, "met": wall < 120.0, "cpu": cp,
           "met_on_idle_machine": cp["critical_path_cpu_s"] < 120.0,
           "machine": {"cpus": os.cpu_count(), "platform": platform.platform(),
                       "python": platform.python_version(),
                       "load_average_before": load0, "load_average_after": os.getloadavg()[0]},
           "definition": res.meta["definition"], "code": res.meta["code"],
           "bands": {res.branches[b]: {disc: [str(x) for x in res.bands(disc, b)]
                                       for disc in res.discs} for b in range(res.shape[0])},
           "peak_force_N": {res.branches[b]: [float(res.data["peak_force"][b, 0, 0, :, j].max())
                                              for j in range(2)] for b in range(res.shape[0])},
           "branches_compared": branch_comparison(res)}
    path = Path(args.results)
    path.parent.mkdir(parents=True, exist_ok=True)
    old = json.loads(path.read_text()) if path.exists() else {}
    runs = old.get("runs", {}) if isinstance(old, dict) else {}
    history = old.get("history", []) if isinstance(old, dict) else []
    runs[args.design] = out
    # the machine is shared: keep every run's wall time next to the load it ran under
    history.append({"design": args.design, "when": time.strftime("%Y-%m-%dT%H:%M:%S"),
                    "wall_s": round(wall, 1), "critical_path_cpu_s":
                    round(cp["critical_path_cpu_s"], 1), "load_before": round(load0, 2),
                    "load_after": round(os.getloadavg()[0], 2), "code": res.meta["code"]["git"]})
    path.write_text(json.dumps({"runs": runs, "history": history}, indent=1,
                               ensure_ascii=False))
    print(f"  -> {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
