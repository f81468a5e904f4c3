#!/usr/bin/env python3
"""Benchmark of the core integrator (issue 2 target: >= 100x real time).

Real-time factor of the simulation on table1 (data/table1.yaml) at 550 rad/s, both contacts active,
10 kHz output of the probe channels, pinned to one core; median over repeats.
Also the same run with every fault on (misalignment, crack, cross coupling below its
onset, an unbalance step; issue 12 target: still >= 100x), the accuracy of that run
against the Radau reference (rtol 1e-10) and the cost of mesh refinement. Prints a table and writes benchmarks/results/core.json.
Issue 16: the modal kernel against the dense propagation (``modal=False``, the old
kernel's arithmetic) measured alternately in the same run (ratios: the machine may be
loaded), the truncated fine meshes, and the floor: the bare block-diagonal step (no
contact, no output) against the full kernel with the contacts off and on.

    .venv/bin/python benchmarks/bench_core.py [--repeats 5] [--seconds 5]
"""
from __future__ import annotations

import argparse
import json
import os
import statistics
import time
from pathlib import Path

import numpy as np

from numba import njit

from rotor_rub_sim.core.params import apply_overrides, table1_params
from rotor_rub_sim.core.reference import reference_simulate
from rotor_rub_sim.core.simulator import Simulator
from rotor_rub_sim.core.runs import simulate
from rotor_rub_sim.core.slots import STAT_EVENTS, STAT_FP_FAILURES, STAT_SUBSTEPS


ALL_FAULTS = {   # every fault of docs/faults.md on, the rotor still stable at 550 rad/s
    "faults.misalignment.enabled": True,
    "faults.crack.enabled": True, "faults.crack.model": "gasch", "faults.crack.depth_ratio": 0.3,
    "faults.cross_coupling.enabled": True, "faults.cross_coupling.station": "compressor",
    "faults.cross_coupling.speed_coefficient": 200.0,
    "faults.unbalance_step.enabled": True, "faults.unbalance_step.onset_time": 2.0,
    "faults.unbalance_step.eccentricity": 1.5e-4,
}


def realtime_factor(params, speed, seconds, repeats, eps=1, record=True, **kw):
    sim = Simulator(params, speed, 10_000.0, elements_per_segment=eps, **kw)
    n = int(seconds * 10_000)
    sim.advance(n, record=record)  # untimed: JIT cache load, transient, first-touch of buffers
    out = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        blk = sim.advance(n, record=record)
        out.append(seconds / (time.perf_counter() - t0))
    both = bool(len(blk) and blk.contact[:, 0].any() and blk.contact[:, 1].any()) if record else None
    return statistics.median(out), out, both, sim.stats.copy()


def alternating(params, speed, seconds, repeats, variants):
    """Median real-time factor of each variant, ``name -> (elements_per_segment,
    Simulator keywords)``, measured in turn (A, B, A, B, ...) so a changing machine load
    hits all alike; ``seconds`` may be a number or ``name -> seconds``."""
    sims = {name: Simulator(params, speed, 10_000.0, elements_per_segment=eps, **kw)
            for name, (eps, kw) in variants.items()}
    span = seconds if isinstance(seconds, dict) else {name: seconds for name in sims}
    for name, sim in sims.items():
        sim.advance(int(span[name] * 10_000))          # untimed: cache load, transient
    runs = {name: [] for name in sims}
    for _ in range(repeats):
        for name, sim in sims.items():
            n = int(span[name] * 10_000)
            t0 = time.perf_counter()
            sim.advance(n)
            runs[name].append(span[name] / (time.perf_counter() - t0))
    return {name: statistics.median(r) for name, r in runs.items()}


@njit(cache=True, fastmath={"reassoc", "contract"})
def _bare_modal_steps(Pb, q, n_steps):
    """The floor: n_steps of the 2x2-block propagation alone (no input, no output)."""
    for _ in range(n_steps):
        for b in range(q.shape[0] // 2):
            a0 = q[2 * b]
            a1 = q[2 * b + 1]
            if abs(a0) < 1e-200:     # as the kernel: no subnormals
                a0 = 0.0
            if abs(a1) < 1e-200:
                a1 = 0.0
            q[2 * b] = Pb[0, b, 0] * a0 + Pb[0, b, 1] * a1
            q[2 * b + 1] = Pb[0, b, 2] * a0 + Pb[0, b, 3] * a1
    return q[0]


def floor(params, speed, seconds, repeats, eps=1):
    """Real-time factors of the bare modal step, the kernel with the contacts off, on."""
    sim = Simulator(params, speed, 10_000.0, elements_per_segment=eps)
    sim.advance(10)
    tab = next(iter(sim._tables.values()))
    q = sim._q.copy()
    n = int(seconds * 10_000) * sim.steps_per_sample
    _bare_modal_steps(tab.Pb, q, 10)
    bare = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        _bare_modal_steps(tab.Pb, q, n)
        bare.append(seconds / (time.perf_counter() - t0))
    off = apply_overrides(params, {"contact.convex_points.0.enabled": False,
                                   "contact.convex_points.1.enabled": False})
    free, _, _, _ = realtime_factor(off, speed, seconds, repeats, eps, record=False)
    free_rec, _, _, _ = realtime_factor(off, speed, seconds, repeats, eps)
    full, _, _, _ = realtime_factor(params, speed, seconds, repeats, eps)
    return {"bare_modal_step": statistics.median(bare), "kernel_contacts_off_no_record": free,
            "kernel_contacts_off": free_rec, "kernel_contacts_on": full,
            "modal_coordinates": int(q.shape[0])}


def accuracy(params, speed, revolutions):
    t0 = time.perf_counter()
    ref = reference_simulate(params, speed, revolutions)
    t_ref = time.perf_counter() - t0
    fast = simulate(params, speed, settle_revolutions=0, revolutions=revolutions, record="all")
    k = min(len(ref.t), len(fast.block.t))
    peak = [abs(fast.block.normal[:k, j].max() - ref.normal[:k, j].max())
            / max(ref.normal[:k, j].max(), 1e-300) for j in range(2)]
    pc = []
    for disc in ("compressor", "turbine"):
        iy = ref.model.disc_dofs(disc)[1]
        amp = np.abs(ref.u[:, iy]).max()
        pc.append(float(np.abs(fast.poincare(disc)[0] - ref.poincare_u[:, iy]).max() / amp))
    sim_time = revolutions * 2 * np.pi / speed
    return {"peak_force_rel_error": peak, "poincare_y_rel_error": pc,
            "reference_realtime_factor": sim_time / t_ref}


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--seconds", type=float, default=5.0, help="simulated seconds per repeat")
    ap.add_argument("--speed", type=float, default=550.0)
    args = ap.parse_args()
    try:
        os.sched_setaffinity(0, {sorted(os.sched_getaffinity(0))[0]})
        pinned = True
    except (AttributeError, OSError):
        pinned = False
    p = table1_params()
    med, runs, both, stats = realtime_factor(p, args.speed, args.seconds, args.repeats)
    print(f"realtime factor at {args.speed:g} rad/s, 10 kHz output, both contacts={both}, "
          f"one core={pinned}: median {med:.1f}x (runs {', '.join(f'{r:.0f}' for r in runs)})")
    fmed, fruns, fboth, _ = realtime_factor(apply_overrides(p, ALL_FAULTS), args.speed,
                                            args.seconds, args.repeats)
    print(f"  all faults on: median {fmed:.1f}x (runs {', '.join(f'{r:.0f}' for r in fruns)}), "
          f"both contacts={fboth}; {fmed / med:.2f} of the faults-off median in this run")
    # the truncated modal kernels of every mesh in one alternation (3 s runs), then each
    # mesh's dense kernel beside its modal one for the speed-up (short runs: the dense
    # 48-element kernel runs ~2x real time)
    meshes = (1, 4, 8, 16)
    nyquist = np.pi * 10_000.0      # keep_band = pi / h: the modes up to the step's Nyquist
    modal = alternating(p, args.speed, args.seconds, args.repeats,
                        {**{3 * eps: (eps, {}) for eps in meshes},
                         "24 band pi/h": (8, {"keep_band": nyquist})})
    mesh = {}
    for eps in meshes:
        r = alternating(p, args.speed, {"modal": 1.0, "dense": 1.0 if eps < 8 else 0.25}, 3,
                        {"modal": (eps, {}), "dense": (eps, {"modal": False})})
        mesh[3 * eps] = {"modal": modal[3 * eps], "dense": r["dense"],
                         "modal_beside_dense": r["modal"]}
        sim = Simulator(p, args.speed, 10_000.0, elements_per_segment=eps)
        sim.advance(1)
        kept = next(iter(sim._tables.values())).modes_kept
        print(f"  {3 * eps:2d} elements: modal ({kept}/{2 * sim.model.ndof} modes) "
              f"{modal[3 * eps]:8.1f}x real time ({modal[3 * eps] / modal[3]:.2f} of 3 "
              f"elements in the same alternation), dense {r['dense']:8.1f}x: modal / dense "
              f"{r['modal'] / r['dense']:.2f} in their own alternation")
    sim = Simulator(p, args.speed, 10_000.0, elements_per_segment=8, keep_band=nyquist)
    sim.advance(1)
    kept = next(iter(sim._tables.values())).modes_kept
    mesh["24 band pi/h"] = {"modal": modal["24 band pi/h"], "modes_kept": kept}
    print(f"  24 elements, keep_band = pi/h ({kept} modes): {modal['24 band pi/h']:8.1f}x real "
          f"time ({modal['24 band pi/h'] / modal[3]:.2f} of 3 elements in the same alternation)")
    fl = floor(p, args.speed, args.seconds, args.repeats)
    print(f"floor (3 elements, {fl['modal_coordinates']} modal coordinates): bare modal step "
          f"{fl['bare_modal_step']:.0f}x; kernel, contacts off, no output "
          f"{fl['kernel_contacts_off_no_record']:.0f}x; contacts off, 10 kHz output "
          f"{fl['kernel_contacts_off']:.0f}x; contacts on {fl['kernel_contacts_on']:.0f}x")
    acc = accuracy(p, args.speed, 8)
    print(f"accuracy vs Radau rtol 1e-10 over 8 revolutions: peak force "
          f"{100 * max(acc['peak_force_rel_error']):.3f} %, Poincare y "
          f"{100 * max(acc['poincare_y_rel_error']):.3f} % of the orbit amplitude; "
          f"Radau itself runs {acc['reference_realtime_factor']:.4f}x real time")
    out = {"speed": args.speed, "sample_rate": 10_000.0, "one_core": pinned,
           "both_contacts_active": both, "realtime_factor_median": med, "runs": runs,
           "all_faults": {"realtime_factor_median": fmed, "runs": fruns,
                          "both_contacts_active": fboth, "ratio_to_faults_off": fmed / med},
           "mesh_realtime_factor": mesh, "floor": fl, "accuracy": acc,
           "integrator_stats": {"events": int(stats[STAT_EVENTS]),
                                "fixed_point_failures": int(stats[STAT_FP_FAILURES]),
                                "substeps": int(stats[STAT_SUBSTEPS])}}
    path = Path(__file__).resolve().parent / "results" / "core.json"
    path.parent.mkdir(exist_ok=True)
    path.write_text(json.dumps(out, indent=2))
    print(f"-> {path}")


if __name__ == "__main__":
    main()
