"""The evaluation of the live diagnosis against the simulator's ground truth: the case
list (as data) and one case's run (``scripts/evaluate_diagnosis.py`` is the command).

A case is a dict; the grid of :func:`grid` is the default list and ``--cases FILE``
(JSON, a list of such dicts) adds or replaces cases without code:

- ``pset``: a name of :data:`PARAMETER_SETS` (a rotor: base parameter set + overrides);
  ``overrides``: more dotted-path overrides on top (a new rotor as data);
- ``config``: a name of :data:`CONFIGS` (which convex points can rub);
- ``speed`` rad/s, ``noise`` m RMS, ``seed``, ``window`` revolutions, ``location``
  (``rotor`` | ``centre_shift``, the node's location_model);
- ``role``: ``tune`` (thresholds were chosen looking at it) or ``report`` (never used
  for tuning); default: the parameter set's;
- ``truth``: ``contact`` (rub where the core's contact flags say, else healthy) or
  ``{"compressor": class, "turbine": class}``;
- ``engine``: diagnosis settings for this case ({name: value} of the settings table);
- ``rig_faults``: the rig faults / transducer effects of the case
  (:mod:`rotor_rub_sim.studies.rig_cases`: dotted ``faults.*`` / ``transducers.*``
  overrides or a named fault with its level); such a case gets a healthy baseline of its
  speed band and its truth from the core's fault labels (``truth`` must be ``contact``).

For every case the core Simulator settles, then produces 2 x window_revolutions of
samples (a rig case at least the window plus ``persistence_windows`` evaluation periods:
:func:`record_samples`) in 100-sample blocks (the sim node's 100 Hz blocks at
10 kHz), optionally with probe noise; the engine is fed probes, keyphasor marks and
speed as the node receives them and evaluated every 0.5 s of data (the node's 2 Hz:
the persistence filter sees the same sequence), and its result at the end (the last
window_revolutions) is compared with the ground truth over that window and the offline
motion label:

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
"""
from __future__ import annotations

import itertools
import math
import time

import numpy as np

from rotor_rub_sim.core.fe import RotorModel
from rotor_rub_sim.core.params import apply_overrides, default_params, first_pass_params, \
    table1_params
from rotor_rub_sim.core.simulator import PROBE_CHANNELS as PROBES
from rotor_rub_sim.core.simulator import DivergenceError, Simulator, concat_blocks
from rotor_rub_sim.diagnosis.config import ENGINE_SETTINGS, SETTING, check, rotor_settings
from rotor_rub_sim.diagnosis.engine import DISCS, DiagnosisConfig, DiagnosisEngine, feed_block
from rotor_rub_sim.diagnosis.faults import CLASS_NAMES as CLASSES
from rotor_rub_sim.diagnosis.faults.common import position_change
from rotor_rub_sim.signals.classify import ClassifierConfig, classify
from rotor_rub_sim.studies.rig_cases import baseline_store, check_rig_faults, measured_probes
from rotor_rub_sim.studies.rig_cases import truth_classes, whirl_kick
from rotor_rub_sim.studies.rig_cases import overrides as rig_overrides
from rotor_rub_sim.wire.frames import ProbeNoise

SAMPLE_RATE = 10_000.0
BLOCK = 100                 # samples per block (the sim node's default 100 Hz at 10 kHz)
SETTLE_REVOLUTIONS = 150
NO_RUB_CLEARANCE = 1.0e-3
STEADY_RMS_CHANGE = 0.10   # a disc whose y RMS changes more between the windows is not steady
CLEAN_NOISE_FLOOR = 1.0e-9  # noise_floor given to the engine for noise-free probes (1 nm)
EVAL_PERIOD_S = 0.5         # the engine evaluates every 0.5 s of data, as the node at 2 Hz


def record_samples(window_samples: float, persistence: int, rig: bool) -> int:
    """Samples recorded after settling: two windows; for a rig case at least one window
    plus ``persistence`` evaluation periods, so that a fault seen from the first full
    window can be confirmed by the persistence filter (at the whirl speeds of the
    cross-coupling cases, 1036-1272 rad/s, two windows are 1.2-1.5 s: fewer evaluations
    than the filter's 3 at 2 Hz after the window has filled, and no verdict could change;
    the rub grid's steady cases keep their two windows)."""
    n = 2 * window_samples
    if rig:
        n = max(n, window_samples + persistence * EVAL_PERIOD_S * SAMPLE_RATE)
    return int(math.ceil(n / BLOCK)) * BLOCK


#: name -> (base set, overrides). "default" is the first calibration pass's set
#: (data/calibrated_first_pass.yaml, the package default while the thresholds were tuned;
#: kept fixed so the tune/report split stays as it was, docs/calibration.md), "table1" the
#: reconstruction data/table1.yaml. The paper's parameter studies (Sect. 3) on that set;
#: table1 (1T everywhere) and a lightly damped table1 variant with more friction
#: (quasi-periodic responses).
PARAMETER_SETS = {
    "default": ("default", {}),
    "xi=90deg": ("default", {"unbalance_phase_difference": math.pi / 2}),
    "xi=180deg": ("default", {"unbalance_phase_difference": math.pi}),
    "R_t1=12.7um": ("default", {"contact.convex_points.0.curvature_radius": 1.27e-5}),
    "delta_t2=30um": ("default", {"contact.convex_points.1.clearance": 3.0e-5}),
    "table1": ("table1", {}),
    "table1 c=600,mu=0.3": ("table1", {"supports.0.damping": 600.0, "supports.1.damping": 600.0,
                                       "contact.friction": 0.3}),
    # report-only rotors (issue 13): never looked at while a threshold or rule was chosen
    "soft supports": ("default", {"supports.0.stiffness": 4.5e5, "supports.1.stiffness": 3.7e6,
                                  "supports.0.damping": 450.0, "supports.1.damping": 450.0}),
    "heavy discs": ("default", {"discs.compressor.mass": 12.05, "discs.turbine.mass":
                                13.4, "contact.convex_points.0.clearance": 2.5e-5}),
    "table1 stiff,wide": ("table1", {"supports.0.stiffness": 8.0e6, "supports.1.stiffness": 8.0e6,
                                     "contact.convex_points.0.clearance": 3.0e-5,
                                     "contact.convex_points.1.clearance": 1.5e-5}),
    # the package default since the second calibration pass (data/calibrated.yaml): it
    # came after every threshold was chosen and was never looked at while tuning
    "calibrated": ("calibrated", {}),
    # fresh report-only rotors (round 10): the report rotors above had been run once a
    # round since round 5, and their misses chose what the next round worked on; these
    # were drawn blind, before any diagnosis ran on them, by numpy's default_rng(20261221):
    # a base among (default, table1, calibrated), each support's stiffness x U(0.6, 1.6)
    # and damping x U(0.6, 1.5), each disc's mass x U(0.85, 1.2) and eccentricity
    # x U(0.8, 1.25), each clearance U(15, 30) um, friction U(0.1, 0.3), 3 significant
    # digits (inertias as the base's)
    "fresh 1": ("calibrated", {"supports.0.stiffness": 442000.0, "supports.0.damping": 1200.0,
                               "supports.1.stiffness": 5220000.0, "supports.1.damping": 463.0,
                               "discs.compressor.mass": 11.2,
                               "discs.compressor.eccentricity": 3.71e-05,
                               "discs.turbine.mass": 11.2, "discs.turbine.eccentricity": 3.84e-05,
                               "contact.convex_points.0.clearance": 1.79e-05,
                               "contact.convex_points.1.clearance": 2.2e-05,
                               "contact.friction": 0.173}),
    "fresh 2": ("calibrated", {"supports.0.stiffness": 536000.0, "supports.0.damping": 972.0,
                               "supports.1.stiffness": 4530000.0, "supports.1.damping": 465.0,
                               "discs.compressor.mass": 11.6,
                               "discs.compressor.eccentricity": 3.76e-05,
                               "discs.turbine.mass": 10.7, "discs.turbine.eccentricity": 3.22e-05,
                               "contact.convex_points.0.clearance": 2.3e-05,
                               "contact.convex_points.1.clearance": 1.89e-05,
                               "contact.friction": 0.261}),
    "fresh 3": ("default", {"supports.0.stiffness": 525000.0, "supports.0.damping": 633.0,
                            "supports.1.stiffness": 4600000.0, "supports.1.damping": 680.0,
                            "discs.compressor.mass": 10.2,
                            "discs.compressor.eccentricity": 2.94e-05,
                            "discs.turbine.mass": 10.1, "discs.turbine.eccentricity": 3.34e-05,
                            "contact.convex_points.0.clearance": 1.91e-05,
                            "contact.convex_points.1.clearance": 1.51e-05,
                            "contact.friction": 0.11}),
    # round 11: three more drawn blind the same way, by scripts/draw_fresh_rotors.py
    # --seed 20261222 --first 4 (the recipe in code; tested), committed before any
    # diagnosis ran on them
    "fresh 4": ("default", {"supports.0.stiffness": 753000.0, "supports.0.damping": 440.0,
                            "supports.1.stiffness": 7610000.0, "supports.1.damping": 701.0,
                            "discs.compressor.mass": 8.89,
                            "discs.compressor.eccentricity": 2.71e-05, "discs.turbine.mass": 12.4,
                            "discs.turbine.eccentricity": 3.02e-05,
                            "contact.convex_points.0.clearance": 2.65e-05,
                            "contact.convex_points.1.clearance": 2.78e-05,
                            "contact.friction": 0.197}),
    "fresh 5": ("table1", {"supports.0.stiffness": 7500000.0, "supports.0.damping": 2100.0,
                           "supports.1.stiffness": 7800000.0, "supports.1.damping": 1530.0,
                           "discs.compressor.mass": 9.16,
                           "discs.compressor.eccentricity": 9.24e-05, "discs.turbine.mass": 7.18,
                           "discs.turbine.eccentricity": 0.00011,
                           "contact.convex_points.0.clearance": 2.98e-05,
                           "contact.convex_points.1.clearance": 2.09e-05,
                           "contact.friction": 0.16}),
    "fresh 6": ("calibrated", {"supports.0.stiffness": 385000.0, "supports.0.damping": 607.0,
                               "supports.1.stiffness": 8770000.0, "supports.1.damping": 434.0,
                               "discs.compressor.mass": 11.5,
                               "discs.compressor.eccentricity": 3.13e-05,
                               "discs.turbine.mass": 11.8, "discs.turbine.eccentricity": 3.52e-05,
                               "contact.convex_points.0.clearance": 1.84e-05,
                               "contact.convex_points.1.clearance": 2.82e-05,
                               "contact.friction": 0.277}),
}
#: the rotors drawn blind in round 10 and in round 11 (above), report-only
FRESH_ROTORS_ROUND10 = ("fresh 1", "fresh 2", "fresh 3")
FRESH_ROTORS_ROUND11 = ("fresh 4", "fresh 5", "fresh 6")
FRESH_ROTORS = FRESH_ROTORS_ROUND10 + FRESH_ROTORS_ROUND11
#: the report-only rotors; every other set was looked at while the thresholds were chosen
REPORT_ROTORS = ("soft supports", "heavy discs", "table1 stiff,wide", "calibrated") + FRESH_ROTORS
ROLES = {name: "report" if name in REPORT_ROTORS else "tune" for name in PARAMETER_SETS}
#: the rotors of the rig-fault grid: the two tuning bases and the report-only ones (each
#: added rotor after the others: the other rotors' cases keep their seeds)
RIG_ROTORS = ("default", "table1") + REPORT_ROTORS
BASES = {"default": first_pass_params, "table1": table1_params, "calibrated": default_params}
CONFIGS = {
    "no rub": {"contact.convex_points.0.clearance": NO_RUB_CLEARANCE,
               "contact.convex_points.1.clearance": NO_RUB_CLEARANCE},
    "compressor only": {"contact.convex_points.1.enabled": False},
    "turbine only": {"contact.convex_points.0.enabled": False},
    "both": {},
}
SPEEDS = tuple(range(200, 801, 50))
NOISE = (0.0, 0.5e-6)

CASE_KEYS = {"pset", "overrides", "config", "speed", "noise", "seed", "window", "location",
             "role", "truth", "rig_faults", "name", "engine"}


def check_case(case: dict) -> dict:
    """The case with its defaults, or ValueError naming the field and what is allowed."""
    if not isinstance(case, dict):
        raise ValueError(f"case {case!r}: a mapping of {', '.join(sorted(CASE_KEYS))}")
    unknown = set(case) - CASE_KEYS
    if unknown:
        raise ValueError(f"case field(s) {', '.join(sorted(unknown))}: allowed "
                         f"{', '.join(sorted(CASE_KEYS))}")
    if "rig_faults" in case:
        check_rig_faults(case["rig_faults"])
        if case.get("truth", "contact") != "contact":
            raise ValueError("case truth: 'contact' for a rig_faults case (its truth comes "
                             "from the fault labels)")
    out = {"overrides": {}, "noise": 0.0, "seed": 0, "window": 120, "location": "rotor",
           "truth": "contact", "engine": {}, **case}
    for key, value in out["engine"].items():
        setting = SETTING.get(key)
        if setting is None or setting not in ENGINE_SETTINGS:
            raise ValueError(f"case engine setting {key!r}: one of "
                             f"{', '.join(s.path for s in ENGINE_SETTINGS)}")
        problem = check(setting, value)
        if problem:
            raise ValueError(f"case engine {problem}")
    if out.get("pset") not in PARAMETER_SETS:
        raise ValueError(f"case pset = {out.get('pset')!r}: one of {', '.join(PARAMETER_SETS)}")
    if out.get("config") not in CONFIGS:
        raise ValueError(f"case config = {out.get('config')!r}: one of {', '.join(CONFIGS)}")
    truth = out["truth"]
    if truth != "contact" and not (isinstance(truth, dict) and set(truth) == set(DISCS)
                                   and set(truth.values()) <= set(CLASSES)):
        raise ValueError(f"case truth = {truth!r}: 'contact' or {{disc: class}} for "
                         f"{', '.join(DISCS)} with classes from {', '.join(CLASSES)}")
    out.setdefault("role", ROLES[out["pset"]])
    if out["role"] not in ("tune", "report"):
        raise ValueError(f"case role = {out['role']!r}: 'tune' or 'report'")
    if not (float(out.get("speed", 0)) > 0):
        raise ValueError(f"case speed = {out.get('speed')!r}: > 0 rad/s")
    return out


def run_case(case: dict) -> dict:
    """Simulate one case, feed the engine, compare with the ground truth. A case whose run
    diverges (the model past a stability limit: no signal a probe could give) is a row
    beyond the probe range, not scored, its status saying where."""
    wall0 = time.perf_counter()
    case = check_case(case)
    try:
        return _run_case(case, wall0)
    except DivergenceError as exc:
        return {**case, "truth_spec": case["truth"], "truth": [False, False],
                "truth_class": {disc: None for disc in DISCS},
                "verdict_class": {disc: None for disc in DISCS},
                "peak_displacement_m": math.inf, "in_probe_range": False,
                "status": f"simulation diverged at t = {exc.t:.4g} s (not scored)",
                "flags": [], "wall_s": time.perf_counter() - wall0}


def _run_case(case: dict, wall0: float) -> dict:
    base, pset = PARAMETER_SETS[case["pset"]]
    params = apply_overrides(BASES[base](), {**pset, **case["overrides"],
                                             **CONFIGS[case["config"]]})
    speed, noise_std = float(case["speed"]), float(case["noise"])
    window = int(case["window"])
    rig = "rig_faults" in case
    if rig:
        healthy_params = params
        params = apply_overrides(params, rig_overrides(case["rig_faults"], params, speed))
    sim = Simulator(params, speed, SAMPLE_RATE)
    rev = 2 * math.pi / speed * SAMPLE_RATE
    sim.advance(int(round(SETTLE_REVOLUTIONS * rev)), record=False)
    if rig and params["faults"]["cross_coupling"]["enabled"]:
        whirl_kick(sim)
    # location_model 'rotor' (the node's default): the engine knows the rotor's structure
    # (its static compliance), not the contact parameters
    by_model = case.get("location", "rotor") == "rotor"
    model = (rotor_settings(RotorModel.from_params(healthy_params if rig else params))
             if by_model else {})
    cfg = DiagnosisConfig(**{"window_revolutions": window,
                             "noise_floor": noise_std if noise_std > 0 else CLEAN_NOISE_FLOOR,
                             **model, **case["engine"]})
    store = (baseline_store(healthy_params | {"transducers": params["transducers"]}, speed,
                            noise_std, case["seed"], window) if rig else None)
    engine = DiagnosisEngine(cfg, baselines=store)
    noise = ProbeNoise(noise_std, seed=case["seed"])
    probes = measured_probes(params, noise) if rig else None
    blocks = []
    next_eval = EVAL_PERIOD_S
    n_record = record_samples(window * rev, cfg.persistence_windows, rig)
    for _ in range(n_record // BLOCK + 2):
        block = sim.advance(BLOCK)
        feed_block(engine, block, probes.for_block(block) if rig else noise)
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
                      "baseline_excess": {k: d.baseline.get(k) for k in (
                          "excess_1x", "excess_2x", "moved")},
                      "rub_evidence": d.rub_evidence,
                      "centre_change_um": list(position_change(d)),
                      "model_forces": {k: v for k, v in d.orbit.items() if k.endswith(
                          ("_force_N", "_2x_N", "_2x_deg", "_2x_ok", "_push_N"))
                          or k == "crack_element"},
                      "vectors_um": {k: [[v.real, v.imag] for v in d.vectors[k]]
                                     for k in ("1X", "2X") if k in d.vectors},
                      "ref_2x_um": ([[v.real, v.imag] for v in d.baseline["ref_2x"]]
                                    if d.baseline and "ref_2x" in d.baseline else None),
                      "transducer": [c.text() for c in d.probes.values() if not c.ok]}
    if rig:
        truth_class = truth_classes(params, float(run.t[inwin][-1]), truth, speed,
                                    probes.events, cfg.probe_memory_s)
        unseen = truth_class != truth_classes(params, float(run.t[inwin][-1]), truth, speed)
        truth = [truth_class[disc] == "rub" for disc in DISCS]
    elif case["truth"] == "contact":
        truth_class = {disc: "rub" if truth[j] else "healthy" for j, disc in enumerate(DISCS)}
    else:                                     # given classes: the rub flags follow them
        truth_class = dict(case["truth"])
        truth = [truth_class[disc] == "rub" for disc in DISCS]
    return {**case, "truth_spec": case["truth"], "truth": truth, "truth_class": truth_class,
            "transducer_effect_unseen": bool(rig and unseen),
            "verdict_class": {disc: res.discs[disc].verdict for disc in DISCS},
            "contact_fraction": contact_fraction,
            "peak_displacement_m": peak, "in_probe_range": peak < cfg.max_displacement,
            "baseline": (None if store is None else getattr(store, "refused", "captured")),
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
    return classify(points, signal=lambda: (y, SAMPLE_RATE), speed=speed, config=cfg).label


def grid(quick: bool, window: int, location: str = "rotor", engine: dict | None = None
         ) -> list[dict]:
    psets = (("default", "table1 c=600,mu=0.3") if quick
             else tuple(p for p in PARAMETER_SETS if ROLES[p] == "tune"))
    speeds = (250, 400, 550, 700) if quick else SPEEDS
    cases = []
    for i, (pset, config, speed, noise) in enumerate(
            itertools.product(psets, CONFIGS, speeds, NOISE)):
        cases.append(check_case({"pset": pset, "config": config, "speed": speed,
                                 "noise": noise, "seed": i, "window": window,
                                 "location": location, "engine": dict(engine or {})}))
    return cases
