#!/usr/bin/env python3
"""Evaluate the live diagnosis (rotor_rub_sim.diagnosis.engine) against the
simulator's ground truth over a grid of speeds and parameter sets.

For every case: the core Simulator settles, then produces 2 x window_revolutions
of samples in 100-sample blocks (the sim node's 100 Hz blocks at 10 kHz),
optionally with probe noise (rotor_rub_sim.wire.frames.ProbeNoise); the engine
is fed probes, keyphasor marks and speed exactly as the node receives them, and
its result at the end (the last window_revolutions) is compared with

- rub ground truth: the core's contact flags over that analysed window (any
  sample in contact at the convex point facing a disc = rub at that disc);
- motion type: the shared classifier on the core's exact Poincaré points (y, y')
  of each disc over the same revolutions, as the sweeps call it
  (rotor_rub_sim.studies.sweep: scale = (delta, Omega delta) with the clearance
  delta of the disc's convex point, the y signal added in the aperiodic branch);
  a disc-case is "steady" when this offline label is the same on the revolutions
  before and the disc's y RMS differs by < 10 % between the two (the lightly
  damped sets can have a slowly growing whirl). A second reference classifies the
  exact (x, y) points at the keyphasor phase the way the live engine does
  (scale = orbit half-size): it separates the choice of coordinates from the live
  pipeline's own fidelity.

Usage:
    .venv/bin/python scripts/evaluate_diagnosis.py            # full grid, 2 processes
    .venv/bin/python scripts/evaluate_diagnosis.py --quick    # a small grid
Writes benchmarks/results/diagnosis_eval.json and docs/diagnosis_eval.md.
"""
from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")   # 2 shared cores: no BLAS threads

import argparse
import itertools
import json
import math
import sys
import time
from collections import Counter
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from rotor_rub_sim.signals.classify import ClassifierConfig, classify  # noqa: E402
from rotor_rub_sim.diagnosis.engine import DISCS, DiagnosisConfig, DiagnosisEngine, \
    feed_block  # noqa: E402
from rotor_rub_sim.core.fe import RotorModel  # noqa: E402
from rotor_rub_sim.core.params import apply_overrides, default_params, \
    table1_params  # noqa: E402
from rotor_rub_sim.core.simulator import PROBE_CHANNELS as PROBES  # noqa: E402
from rotor_rub_sim.core.simulator import Simulator, concat_blocks  # noqa: E402
from rotor_rub_sim.wire.frames import ProbeNoise  # noqa: E402

SAMPLE_RATE = 10_000.0
BLOCK = 100                 # samples per block (the sim node's default 100 Hz at 10 kHz)
SETTLE_REVOLUTIONS = 150
NO_RUB_CLEARANCE = 1.0e-3
STEADY_RMS_CHANGE = 0.10   # a disc whose y RMS changes more between the windows is not steady
CLEAN_NOISE_FLOOR = 1.0e-9  # noise_floor given to the engine for noise-free probes (1 nm)
EVAL_PERIOD_S = 0.5         # the engine evaluates every 0.5 s of data, as the node at 2 Hz

#: name -> (base set, overrides). "default" is the package default (data/calibrated.yaml,
#: docs/calibration.md), "table1" the reconstruction data/table1.yaml. The paper's parameter
#: studies (Sect. 3) on the default; table1 (1T everywhere) and a lightly damped table1
#: variant with more friction (quasi-periodic responses).
PARAMETER_SETS = {
    "default": ("default", {}),
    "xi=90deg": ("default", {"unbalance_phase_difference": math.pi / 2}),
    "xi=180deg": ("default", {"unbalance_phase_difference": math.pi}),
    "R_t1=12.7um": ("default", {"contact.convex_points.0.curvature_radius": 1.27e-5}),
    "delta_t2=30um": ("default", {"contact.convex_points.1.clearance": 3.0e-5}),
    "table1": ("table1", {}),
    "table1 c=600,mu=0.3": ("table1", {"supports.0.damping": 600.0,
                                        "supports.1.damping": 600.0,
                                        "contact.friction": 0.3}),
}
BASES = {"default": default_params, "table1": table1_params}
CONFIGS = {
    "no rub": {"contact.convex_points.0.clearance": NO_RUB_CLEARANCE,
               "contact.convex_points.1.clearance": NO_RUB_CLEARANCE},
    "compressor only": {"contact.convex_points.1.enabled": False},
    "turbine only": {"contact.convex_points.0.enabled": False},
    "both": {},
}
SPEEDS = tuple(range(200, 801, 50))
NOISE = (0.0, 0.5e-6)


def run_case(case: dict) -> dict:
    """Simulate one case, feed the engine, compare with the ground truth."""
    wall0 = time.perf_counter()
    base, pset = PARAMETER_SETS[case["pset"]]
    params = apply_overrides(BASES[base](), {**pset, **CONFIGS[case["config"]]})
    speed, noise_std = float(case["speed"]), float(case["noise"])
    window = int(case["window"])
    sim = Simulator(params, speed, SAMPLE_RATE)
    rev = 2 * math.pi / speed * SAMPLE_RATE
    sim.advance(int(round(SETTLE_REVOLUTIONS * rev)), record=False)
    # location_model 'rotor' (the node's default): the engine knows the rotor's structure
    # (its static compliance), not the contact parameters
    compliance = (tuple(map(tuple, RotorModel.from_params(params).disc_y_compliance()))
                  if case.get("location", "rotor") == "rotor" else None)
    cfg = DiagnosisConfig(window_revolutions=window,
                          noise_floor=noise_std if noise_std > 0 else CLEAN_NOISE_FLOOR,
                          compliance=compliance)
    engine = DiagnosisEngine(cfg)
    noise = ProbeNoise(noise_std, seed=case["seed"])
    blocks = []
    next_eval = EVAL_PERIOD_S
    for _ in range(int(math.ceil(2 * window * rev / BLOCK)) + 2):
        block = sim.advance(BLOCK)
        feed_block(engine, block, noise)
        blocks.append(block)
        if block.t[-1] - blocks[0].t[0] >= next_eval:   # the node's 2 Hz (persistence)
            engine.result()
            next_eval += EVAL_PERIOD_S
    res = engine.result()
    run = concat_blocks(blocks)
    inwin = (run.t >= res.t_start) & (run.t <= res.t_end)
    if not inwin.any():                       # no analysed window: score the whole record
        inwin = np.ones(len(run), dtype=bool)
    truth = [bool(run.contact[inwin, j].any()) for j in range(2)]
    contact_fraction = [float(run.contact[inwin, j].mean()) for j in range(2)]
    peak = float(np.abs(run.probes[:, [0, 1, 6, 7]]).max())
    before = run.poincare_t < res.t_start - 0.5 / SAMPLE_RATE
    now = (run.poincare_t >= res.t_start - 0.5 / SAMPLE_RATE) & (run.poincare_t < res.t_end)
    n = sim.model.ndof
    offline, offline_before, offline_xy, live, rms_change = {}, {}, {}, {}, {}
    t_before = run.t < res.t_start
    for disc in DISCS:
        ix, iy = sim.model.disc_dofs(disc)
        pts = np.stack([run.poincare_z[:, iy], run.poincare_z[:, n + iy]], axis=1)
        y_win = run.probes[inwin, PROBES.index(f"y_{disc}")]
        offline[disc] = sweep_label(pts[now][-window:], y_win, speed, clearance(params, disc))
        offline_before[disc] = sweep_label(pts[before][-window:], y_win, speed,
                                           clearance(params, disc))
        xy = np.stack([run.poincare_z[:, ix], run.poincare_z[:, iy]], axis=1)[now][-window:]
        size = tuple(max(float(np.ptp(run.probes[inwin, PROBES.index(f"{c}_{disc}")])) / 2,
                         1e-12) for c in "xy")
        offline_xy[disc] = classify(xy, config=ClassifierConfig(scale=size)).label
        y_all = run.probes[:, PROBES.index(f"y_{disc}")]
        rms_a = float(np.sqrt(np.mean(y_all[t_before][-int(inwin.sum()):] ** 2))) \
            if t_before.any() else math.nan
        rms_b = float(np.sqrt(np.mean(y_win ** 2)))
        rms_change[disc] = abs(rms_b / rms_a - 1.0) if rms_a > 0 else math.nan
        d = res.discs[disc]
        live[disc] = {"label": d.motion.label, "confidence": d.motion.confidence,
                      "harmonic_ratio": d.harmonic_ratio, "subharmonic_ratio": d.subharmonic_ratio,
                      "backward_harmonic_ratio": d.backward_harmonic_ratio,
                      "dc_shift": d.orbit.get("dc_shift"), "flattening": d.orbit.get("flattening"),
                      "amp_1x_um": d.orders["1X"].amplitude_y if d.orders else None,
                      "rub": d.rub, "rub_possible": d.rub_possible,
                      "rub_confidence": d.rub_confidence, "level": d.level,
                      "verdict": d.verdict, "window_class": d.fault,
                      "findings": [(f.cls, f.confidence) for f in d.findings],
                      "ratio_2x": d.ratio_2x, "ratio_3x": d.ratio_3x,
                      "reverse_fraction": d.reverse_fraction,
                      "ellipticity_1x": d.ellipticity_1x, "subsync": d.subsync,
                      "top_dwell": d.orbit.get("top_dwell"),
                      "bottom_dwell": d.orbit.get("bottom_dwell"),
                      "rub_evidence": d.rub_evidence,
                      "transducer": [c.text() for c in d.probes.values() if not c.ok]}
    return {**case, "truth": truth, "contact_fraction": contact_fraction,
            "peak_displacement_m": peak, "in_probe_range": peak < cfg.max_displacement,
            "flags": res.flags, "status": res.status, "revolutions": res.revolutions,
            "suspected": res.rub.suspected, "located": list(res.rub.discs),
            "location_certain": res.rub.location_certain, "confidence": res.rub.confidence,
            "evidence": res.rub.evidence,
            "window_rub": (list(res.window_rub.discs) if res.window_rub else None),
            "window_rub_evidence": (res.window_rub.evidence if res.window_rub else None),
            "offline": offline, "offline_before": offline_before,
            "offline_xy": offline_xy, "rms_change": rms_change,
            "live": live, "compute_ms": res.compute_s * 1e3,
            "wall_s": time.perf_counter() - wall0}


def clearance(params: dict, disc: str) -> float:
    """Clearance of the (first) convex point facing ``disc``, as the sweeps take it."""
    return next(cp["clearance"] for cp in params["contact"]["convex_points"]
                if cp["disc"] == disc)


def sweep_label(points: np.ndarray, y: np.ndarray, speed: float, delta: float) -> str:
    """The offline label as rotor_rub_sim.studies.sweep computes it."""
    cfg = ClassifierConfig(scale=(delta, speed * delta))
    c = classify(points, config=cfg)
    if c.kind != "periodic" and len(points) >= cfg.min_aperiodic_points:
        c = classify(points, signal=y, sample_rate=SAMPLE_RATE, speed=speed, config=cfg)
    return c.label


def grid(quick: bool, window: int, location: str = "rotor") -> list[dict]:
    psets = ("default", "table1 c=600,mu=0.3") if quick else tuple(PARAMETER_SETS)
    speeds = (250, 400, 550, 700) if quick else SPEEDS
    cases = []
    for i, (pset, config, speed, noise) in enumerate(
            itertools.product(psets, CONFIGS, speeds, NOISE)):
        cases.append({"pset": pset, "config": config, "speed": speed, "noise": noise,
                      "seed": i, "window": window, "location": location})
    return cases


# ----------------------------------------------------------------------------- summary


def _steady(r: dict, disc: str) -> bool:
    """Same offline label on the revolutions before, and y RMS within 10 %."""
    return (r["offline"][disc] == r["offline_before"][disc]
            and r["rms_change"][disc] < STEADY_RMS_CHANGE)


def _location(flags) -> str:
    c, t = flags
    return {(False, False): "none", (True, False): "compressor", (False, True): "turbine",
            (True, True): "both"}[(bool(c), bool(t))]


def summarise(rows: list[dict]) -> dict:
    """Confusion tables over the cases whose disc motion stays inside the probe range."""
    out = {}
    rows = [r for r in rows if r["in_probe_range"]]
    for name, sel in (("all", rows), ("clean", [r for r in rows if r["noise"] == 0]),
                      ("noise 0.5 um", [r for r in rows if r["noise"] > 0])):
        tp = sum(1 for r in sel if any(r["truth"]) and r["suspected"])
        fn = sum(1 for r in sel if any(r["truth"]) and not r["suspected"])
        fp = sum(1 for r in sel if not any(r["truth"]) and r["suspected"])
        tn = sum(1 for r in sel if not any(r["truth"]) and not r["suspected"])
        loc = Counter((_location(r["truth"]),
                       _location([d in r["located"] for d in DISCS])) for r in sel)
        per_disc = {}
        for j, disc in enumerate(DISCS):
            ptp = sum(1 for r in sel if r["truth"][j] and disc in r["located"])
            pfn = sum(1 for r in sel if r["truth"][j] and disc not in r["located"])
            pfp = sum(1 for r in sel if not r["truth"][j] and disc in r["located"])
            ptn = sum(1 for r in sel if not r["truth"][j] and disc not in r["located"])
            warned = sum(1 for r in sel if r["truth"][j] and disc not in r["located"]
                         and r["live"][disc]["rub_possible"])
            per_disc[disc] = {"tp": ptp, "fn": pfn, "fp": pfp, "tn": ptn,
                              "missed_but_warned_lifted": warned,
                              "recall": ptp / max(ptp + pfn, 1),
                              "false_alarm_rate": pfp / max(pfp + ptn, 1)}
        motion = Counter()
        steady = agree = agree_xy = 0
        for r in sel:
            for disc in DISCS:
                if not _steady(r, disc):
                    continue
                steady += 1
                live = r["live"][disc]["label"]
                motion[(r["offline"][disc], live)] += 1
                agree += live == r["offline"][disc]
                agree_xy += live == r["offline_xy"][disc]
        out[name] = {
            "cases": len(sel), "detection": {"tp": tp, "fn": fn, "fp": fp, "tn": tn,
                                             "recall": tp / max(tp + fn, 1),
                                             "false_alarm_rate": fp / max(fp + tn, 1)},
            "location": {f"{a} -> {b}": k for (a, b), k in sorted(loc.items())},
            "location_exact": sum(k for (a, b), k in loc.items() if a == b) / max(len(sel), 1),
            "per_disc": per_disc,
            "motion": {f"{a} -> {b}": k for (a, b), k in sorted(motion.items())},
            "motion_steady_disc_cases": steady,
            "motion_agreement": agree / max(steady, 1),
            "motion_agreement_exact_xy": agree_xy / max(steady, 1),
        }
    return out


def markdown(summary: dict, rows: list[dict], meta: dict) -> str:
    classes = ("none", "compressor", "turbine", "both")
    lines = ["# Diagnosis evaluation", "",
             f"Made by `{meta['command']}` ({meta['cases']} cases, {meta['wall_s']:.0f} s wall, "
             f"{meta['workers']} processes). Grid: parameter sets {', '.join(PARAMETER_SETS)}; "
             f"configurations {', '.join(CONFIGS)} (no rub: both clearances "
             f"{NO_RUB_CLEARANCE * 1e3:g} mm; one point disabled for the single-disc cases); "
             f"speeds {SPEEDS[0]}..{SPEEDS[-1]} rad/s step {SPEEDS[1] - SPEEDS[0]}; probe noise "
             "0 and 0.5 um RMS (noise_floor set to it; 1 nm for the clean probes). "
             f"Window {meta['window']} revolutions "
             f"after {SETTLE_REVOLUTIONS} settling revolutions, 10 kHz, 100-sample blocks. "
             "Ground truth: the core's contact flags in the analysed window. Motion reference: "
             "the shared classifier on the core's exact Poincaré points (y, y') of each disc "
             "as the sweeps call it (scale = the disc's clearance delta and Omega delta; the y "
             "signal in the aperiodic branch); steady = the same label on the revolutions "
             "before and the y RMS within 10 % of it.", ""]
    for name, s in summary.items():
        det = s["detection"]
        lines += [f"## {name} ({s['cases']} cases)", "",
                  "Rub detection (rotor level):", "",
                  "| truth \\ diagnosis | rub | no rub |", "|---|---|---|",
                  f"| rub | {det['tp']} | {det['fn']} |",
                  f"| no rub | {det['fp']} | {det['tn']} |", "",
                  f"Recall **{100 * det['recall']:.1f} %**, false alarms "
                  f"**{100 * det['false_alarm_rate']:.1f} %** of the no-rub cases.", "",
                  "Location (which discs rub; rows truth, columns diagnosis):", "",
                  "| truth \\ diagnosis | " + " | ".join(classes) + " |",
                  "|---|" + "---|" * len(classes)]
        for a in classes:
            cells = [str(s["location"].get(f"{a} -> {b}", 0)) for b in classes]
            lines.append(f"| {a} | " + " | ".join(cells) + " |")
        lines += ["", f"Exact location: {100 * s['location_exact']:.1f} % of cases. Per disc: "
                  + "; ".join(f"{d} recall {100 * v['recall']:.1f} %, false alarms "
                              f"{100 * v['false_alarm_rate']:.1f} % "
                              f"({v['missed_but_warned_lifted']}"
                              " of the missed flagged WARN 'centre lifted, may rub too')"
                              for d, v in s["per_disc"].items()) + ".", ""]
        labels = sorted({k.split(" -> ")[0] for k in s["motion"]}
                        | {k.split(" -> ")[1] for k in s["motion"]})
        lines += ["Motion type on steady disc-cases (rows offline, columns live):", "",
                  "| offline \\ live | " + " | ".join(labels) + " |",
                  "|---|" + "---|" * len(labels)]
        for a in labels:
            cells = [str(s["motion"].get(f"{a} -> {b}", 0)) for b in labels]
            lines.append(f"| {a} | " + " | ".join(cells) + " |")
        lines += ["", f"Agreement **{100 * s['motion_agreement']:.1f} %** of "
                  f"{s['motion_steady_disc_cases']} steady disc-cases with the sweeps' label "
                  "(exact y, y'); "
                  f"{100 * s['motion_agreement_exact_xy']:.1f} % with the same classification "
                  "of the exact (x, y) keyphasor points.", ""]
    outside = [r for r in rows if not r["in_probe_range"]]
    lines += ["## Cases beyond the probe range (not scored)", "",
              f"{len(outside)} cases move a disc further than the probes' "
              f"{DiagnosisConfig().max_displacement * 1e3:g} mm range (max_displacement): the "
              "samples beyond it are invalid, their long runs restart the window, and the "
              "engine reports that instead of a diagnosis (status, level WARN).", "",
              "| parameter set | configuration | speed | noise um | peak mm | status "
              "| first flag |",
              "|---|---|---|---|---|---|---|"]
    for r in outside:
        flag = r["flags"][0] if r["flags"] else ""
        lines.append(f"| {r['pset']} | {r['config']} | {r['speed']} | {r['noise'] * 1e6:g} | "
                     f"{r['peak_displacement_m'] * 1e3:.2f} | {r['status']} | {flag} |")
    lines.append("")
    rows = [r for r in rows if r["in_probe_range"]]
    wrong = [r for r in rows if any(r["truth"]) != r["suspected"]
             or _location(r["truth"]) != _location([d in r["located"] for d in DISCS])]
    lines += ["## Cases with a wrong detection or location", "",
              "| parameter set | configuration | speed | noise um | contact fraction c / t | "
              "diagnosis | live 2X,3X ratio c / t | centre shift c / t |",
              "|---|---|---|---|---|---|---|---|"]
    for r in wrong:
        lc, lt = r["live"]["compressor"], r["live"]["turbine"]
        lines.append(
            f"| {r['pset']} | {r['config']} | {r['speed']} | {r['noise'] * 1e6:g} | "
            f"{r['contact_fraction'][0]:.3f} / {r['contact_fraction'][1]:.3f} | "
            f"{_location([d in r['located'] for d in DISCS])}"
            f"{'' if r['location_certain'] else ' (uncertain)'} | "
            f"{lc['harmonic_ratio']:.4f} / {lt['harmonic_ratio']:.4f} | "
            f"{lc['dc_shift']:+.4f} / {lt['dc_shift']:+.4f} |")
    mism = [(r, d) for r in rows for d in DISCS
            if _steady(r, d) and r["live"][d]["label"] != r["offline"][d]]
    lines += ["", "## Steady disc-cases where the motion type differs", "",
              "| parameter set | configuration | speed | noise um | disc | offline (y, y') | "
              "exact (x, y) | live |", "|---|---|---|---|---|---|---|---|"]
    for r, d in mism:
        lines.append(f"| {r['pset']} | {r['config']} | {r['speed']} | {r['noise'] * 1e6:g} | "
                     f"{d} | {r['offline'][d]} | {r['offline_xy'][d]} | "
                     f"{r['live'][d]['label']} |")
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true", help="small grid (for a smoke run)")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--window", type=int, default=DiagnosisConfig().window_revolutions)
    ap.add_argument("--location", choices=("rotor", "centre_shift"), default="rotor",
                    help="the diagnosis node's location_model (default: rotor)")
    ap.add_argument("--json", default=str(ROOT / "benchmarks/results/diagnosis_eval.json"))
    ap.add_argument("--markdown", default=str(ROOT / "docs/diagnosis_eval.md"))
    args = ap.parse_args(argv)
    cases = grid(args.quick, args.window, args.location)
    wall0 = time.perf_counter()
    with ProcessPoolExecutor(max_workers=args.workers) as pool:
        rows = list(pool.map(run_case, cases, chunksize=4))
    wall = time.perf_counter() - wall0
    summary = summarise(rows)
    meta = {"command": "scripts/evaluate_diagnosis.py" + (" --quick" if args.quick else ""),
            "cases": len(rows), "wall_s": wall, "workers": args.workers, "window": args.window,
            "location_model": args.location}
    print(f"{sum(not r['in_probe_range'] for r in rows)} of {len(rows)} cases beyond the "
          "probe range (not scored)")
    for name, s in summary.items():
        det = s["detection"]
        print(f"{name:13s} cases {s['cases']:4d}  recall {100 * det['recall']:5.1f} %  "
              f"false alarms {100 * det['false_alarm_rate']:4.1f} %  exact location "
              f"{100 * s['location_exact']:5.1f} %  motion agreement "
              f"{100 * s['motion_agreement']:5.1f} % of {s['motion_steady_disc_cases']} "
              f"(exact x,y {100 * s['motion_agreement_exact_xy']:5.1f} %)")
    print(f"{len(rows)} cases in {wall:.1f} s")
    Path(args.json).parent.mkdir(parents=True, exist_ok=True)
    with open(args.json, "w", encoding="utf-8") as fh:
        json.dump({"meta": meta, "summary": summary, "cases": rows}, fh, indent=1, default=float)
    Path(args.markdown).write_text(markdown(summary, rows, meta), encoding="utf-8")
    print(f"wrote {args.json} and {args.markdown}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
