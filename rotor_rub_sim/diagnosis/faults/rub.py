"""Rub: more than one corroborating symptom, pooled over the rotor, then located.

Symptom families (docs/diagnosis.md, "Rub"):

- ``position``: a disc's orbit centre pushed away from its convex point (mean y below
  its reference by more than ``dc_shift_threshold`` of 1X, significant), or, with the
  rotor's static compliance, a mean contact force above ``force_threshold``;
- ``impact harmonics``: 2X/3X (or their backward whirl) above ``harmonic_threshold``
  of 1X with at least ``reverse_fraction`` of that whirl backward: one-sided impulses
  excite both directions, a coupling or a crack mostly forward;
- ``truncated orbit``: the orbit dwells longer near its convex-point side than the
  opposite side (top / bottom dwell above ``TRUNCATION_DWELL``);
- ``period-n``: 1/2X, 1/3X above ``subharmonic_threshold`` or a steady non-1T Poincaré
  section, unless a forward fluid whirl line explains it;
- ``1X change``: the 1X vector outside its baseline acceptance region.

A rub needs ``rub_symptoms`` (2) families or more, one of them ``position`` or
``period-n`` (the two that a probe runout, a coupling or a breathing crack do not make;
``rub_symptoms`` 1: any single family, the old rule); it is located at the
discs whose centre (or force) says so; if none does, at the disc with the lowest centre,
"location uncertain".
"""
from __future__ import annotations

import math

import numpy as np

from ..config import NON1T_CONFIDENCE, SIGNIFICANCE, UM
from ..results import RubDiagnosis
from . import instability
from .common import finite, position_change, strength

TRUNCATION_DWELL = 1.3    # top dwell / bottom dwell above this: flattened towards the point
ANCHORS = ("position", "period-n")


def symptoms(cfg, d, res) -> dict[str, tuple[str, float]]:
    """family -> (evidence text, strength 0.5..1) of one disc (the force is added by
    :func:`contact_forces`)."""
    out: dict[str, tuple[str, float]] = {}
    name = d.disc
    a1 = d.orders["1X"].amplitude_y if "1X" in d.orders else math.nan
    dy = position_change(d)[1]
    s = dy / a1 if a1 > 0 else math.nan
    if d.dc_significant and finite(s) and s < -cfg.dc_shift_threshold:
        out["position"] = (f"centre of {name} {dy:.3g} um from its reference ({s:+.3g} of 1X, "
                           "away from the convex point)", strength(-s, cfg.dc_shift_threshold))
    impact = finite(d.reverse_fraction) and d.reverse_fraction >= cfg.reverse_fraction
    for label, value in (("harmonics 2X/3X", d.harmonic_ratio),
                         ("backward whirl at 2X/3X", d.backward_harmonic_ratio)):
        if impact and finite(value) and value > cfg.harmonic_threshold:
            text = (f"{label} at {name}: {value:.3g} of 1X (> {cfg.harmonic_threshold:g}; "
                    f"backward share {d.reverse_fraction:.2f})")
            prev = out.get("impact harmonics")
            st = strength(value, cfg.harmonic_threshold)
            if prev is None or st > prev[1]:
                out["impact harmonics"] = (text, st)
    top, bottom = d.orbit.get("top_dwell", math.nan), d.orbit.get("bottom_dwell", math.nan)
    if finite(top, bottom) and bottom > 0 and top / bottom > TRUNCATION_DWELL:
        out["truncated orbit"] = (f"orbit of {name} flattened towards its convex point (dwell "
                                  f"top/bottom {top / bottom:.2f})",
                                  strength(top / bottom - 1, TRUNCATION_DWELL - 1))
    whirl = instability.whirl_line(cfg, d) is not None
    sub = d.subharmonic_ratio
    if not whirl and finite(sub) and sub > cfg.subharmonic_threshold:
        out["period-n"] = (f"sub-harmonics 1/2X, 1/3X at {name}: {d.subharmonic_ratio:.3g} of "
                           f"1X (> {cfg.subharmonic_threshold:g})",
                           strength(d.subharmonic_ratio, cfg.subharmonic_threshold))
    m = d.motion
    if (not whirl and m.kind != "unknown" and m.label != "1T"
            and m.confidence >= NON1T_CONFIDENCE and d.steady and res.status == "ok"
            and "period-n" not in out):
        out["period-n"] = (f"{m.label} Poincaré at {name} (confidence {m.confidence:.2f})",
                           m.confidence)
    if d.baseline.get("outside_1x"):
        out["1X change"] = (f"1X at {name} changed from the baseline: {d.baseline['change_1x']}",
                            strength(d.baseline["excess_1x"], 1.0))
    return out


def contact_forces(cfg, res) -> dict[str, tuple[float, float]]:
    """Mean normal force per convex point from the discs' mean y (from their reference)
    and the static compliance (``cfg.compliance``): f = -C^-1 mean(y), positive pushing
    the disc away from its point. Each estimate goes into the disc's orbit figures.
    Returns {disc: (force, limit)} of those above ``force_threshold``, 5 sigma of the probe
    noise and the spread a non-whole period of motion leaves in a window mean."""
    if cfg.compliance is None:
        return {}
    names = tuple(res.discs)
    ybar = np.array([position_change(res.discs[n])[1] for n in names]) / UM
    if not np.all(np.isfinite(ybar)):
        return {}
    cinv = np.linalg.inv(np.asarray(cfg.compliance))
    force = -cinv @ ybar
    n = max(res.n_samples, 1)
    sigma = np.sqrt((cinv ** 2).sum(axis=1)) * cfg.noise_floor / math.sqrt(n)
    a1 = np.array([(res.discs[n].orders["1X"].amplitude_y if "1X" in res.discs[n].orders
                    else 0.0) for n in names]) / UM
    spread = np.sqrt(((cinv * (cfg.dc_shift_threshold * a1)) ** 2).sum(axis=1))
    out = {}
    for j, name in enumerate(names):
        res.discs[name].orbit["mean_contact_force_N"] = float(force[j])
        limit = max(cfg.force_threshold, SIGNIFICANCE * sigma[j], spread[j])
        if force[j] > limit:
            out[name] = (float(force[j]), float(limit))
    return out


def assess(cfg, res, valid: dict[str, bool]) -> RubDiagnosis:
    """The rotor-level rub of this window; sets each valid disc's ``rub``,
    ``rub_possible``, ``rub_confidence`` and ``rub_evidence``. Discs with a faulty probe
    (``valid`` False) give no symptom and take no part in the model-based location."""
    discs = {n: d for n, d in res.discs.items() if valid.get(n, True)}
    fam = {n: symptoms(cfg, d, res) for n, d in discs.items()}
    forces = contact_forces(cfg, res) if len(discs) == len(res.discs) else {}
    for name, (f, limit) in forces.items():
        fam[name]["position"] = (f"mean contact force at {name} {f:.3g} N (static compliance "
                                 f"x mean centre positions; > {limit:.2g} N)",
                                 strength(f, limit))
    for name, d in res.discs.items():      # what locates it first, then by strength
        per = fam.get(name, {})
        d.rub_evidence = [t for f, (t, _) in sorted(per.items(), key=lambda e: (
            e[0] != "position", -e[1][1]))]
    pooled: dict[str, tuple[str, float]] = {}
    for per in fam.values():
        for family, (text, st) in per.items():
            if family not in pooled or st > pooled[family][1]:
                pooled[family] = (text, st)
    rub = RubDiagnosis()
    need = cfg.rub_symptoms
    anchored = need == 1 or any(a in pooled for a in ANCHORS)
    if len(pooled) < need or not anchored:
        if pooled:
            rub.evidence = [f"not a rub: only {', '.join(pooled)} (a rub needs {need} symptom "
                            "families, one of them position or period-n)"]
        return rub
    ranked = sorted(pooled.values(), key=lambda e: -e[1])
    rub.suspected = True
    every = sorted((e for per in fam.values() for e in per.values()), key=lambda e: -e[1])
    rub.evidence = [t for t, _ in every]
    rub.confidence = float(np.mean([st for _, st in ranked[:max(need, 1)]]))
    # with the model, the forces locate (a disc lifted or pushed by the other's rub is not
    # rubbing unless its own force says so); without it, the centre shifts do
    located = list(forces) or [n for n in discs if "position" in fam[n]]
    if not located:
        shift = {n: position_change(d)[1] for n, d in discs.items()}
        finite_shift = {n: v for n, v in shift.items() if math.isfinite(v)}
        located = [min(finite_shift, key=finite_shift.get)] if finite_shift else []
        rub.location_certain = False
    rub.discs = tuple(located)
    for name, d in discs.items():
        dy = position_change(d)[1]
        a1 = d.orders["1X"].amplitude_y if "1X" in d.orders else math.nan
        s = dy / a1 if a1 > 0 else math.nan
        if (name not in located and not forces and d.dc_significant and finite(s)
                and s > cfg.dc_shift_threshold):
            d.rub_possible = True
            d.rub_evidence.insert(0, f"centre lifted towards its convex point ({s:+.3g} of "
                                     f"1X) by the rub at {', '.join(located)}: it may rub too")
    for name in located:
        d = res.discs[name]
        d.rub = True
        d.rub_confidence = (rub.confidence * fam[name]["position"][1]
                            if rub.location_certain else 0.5 * rub.confidence)
    return rub
