"""The rub decision from the features of both discs (docs/diagnosis.md, "Rub
decision"): evidence per disc, rotor-level suspicion, location from the mean contact
forces (static compliance) or the centre shifts, then each disc's level and message.
"""
from __future__ import annotations

import math

import numpy as np

from .config import DISCS, NON1T_CONFIDENCE, SIGNIFICANCE, UM, DiagnosisConfig
from .results import LEVEL_ERROR, LEVEL_OK, LEVEL_WARN, DiagnosisResult, RubDiagnosis


def decide(cfg: DiagnosisConfig, res: DiagnosisResult) -> None:
    """Rub evidence per disc (nonlinearity, centre shift), rotor-level suspicion, then
    the location from the centre shift (docs/diagnosis.md, "Rub decision")."""
    discs = res.discs
    rotor_ev: list[tuple[str, float]] = []     # (text, strength in 0.5..1)
    pushed = {}                                 # disc -> dc_shift, pushed off its point
    for name, d in discs.items():
        d.rub_evidence = []
        s = d.orbit.get("dc_shift", math.nan)
        if d.dc_significant and math.isfinite(s) and s < -cfg.dc_shift_threshold:
            pushed[name] = s
            text = (f"centre of {name} {d.orbit['mean_y_um']:.3g} um from the static "
                    f"position ({s:+.3g} of 1X, away from the convex point)")
            rotor_ev.append((text, _strength(-s, cfg.dc_shift_threshold)))
            d.rub_evidence.append(text)
        for label, value, thr in (
                ("harmonics 2X/3X", d.harmonic_ratio, cfg.harmonic_threshold),
                ("sub-harmonics 1/2X, 1/3X", d.subharmonic_ratio, cfg.subharmonic_threshold),
                ("backward whirl at 2X/3X", d.backward_harmonic_ratio, cfg.harmonic_threshold)):
            if math.isfinite(value) and value > thr:
                text = f"{label} at {name}: {value:.3g} of 1X (> {thr:g})"
                rotor_ev.append((text, _strength(value, thr)))
                d.rub_evidence.append(text)
        m = d.motion
        if (m.kind != "unknown" and m.label != "1T" and m.confidence >= NON1T_CONFIDENCE
                and d.steady and res.status == "ok"):
            text = f"{m.label} Poincaré at {name} (confidence {m.confidence:.2f})"
            rotor_ev.append((text, m.confidence))
            d.rub_evidence.append(text)
        if d.orbit.get("flattening", 0.0) > 0.0 and d.rub_evidence:
            d.rub_evidence.append(f"orbit flattened on the convex-point side "
                                  f"({d.orbit['flattening']:+.3g})")
    forced = contact_forces(cfg, res, rotor_ev)   # disc -> mean normal force (N)
    rub = RubDiagnosis()
    res.rub = rub
    if rotor_ev:
        rub.suspected = True
        rub.evidence = [text for text, _ in sorted(rotor_ev, key=lambda e: -e[1])]
        rub.confidence = float(max(s for _, s in rotor_ev))
        located = list(forced) or list(pushed)
        if not located:     # nonlinear but no centre clearly pushed: the lowest centre
            shift = {n: d.orbit.get("dc_shift", math.nan) for n, d in discs.items()}
            finite = {n: v for n, v in shift.items() if math.isfinite(v)}
            located = [min(finite, key=finite.get)] if finite else []
            rub.location_certain = False
        rub.discs = tuple(located)
        for name, d in discs.items():       # lifted towards its own point by the rub
            s = d.orbit.get("dc_shift", math.nan)
            if (name not in located and not forced and d.dc_significant
                    and math.isfinite(s) and s > cfg.dc_shift_threshold):
                d.rub_possible = True
                d.rub_evidence.insert(0, f"centre lifted towards its convex point "
                                         f"({s:+.3g} of 1X) by the rub at "
                                         f"{', '.join(located)}: it may rub too")
        for name in located:
            d = discs[name]
            d.rub = True
            if name in forced:
                d.rub_confidence = rub.confidence * _strength(forced[name],
                                                              cfg.force_threshold)
            elif rub.location_certain:
                d.rub_confidence = rub.confidence * _strength(-pushed[name],
                                                              cfg.dc_shift_threshold)
            else:
                d.rub_confidence = 0.5 * rub.confidence
    levels(res)


def contact_forces(cfg: DiagnosisConfig, res: DiagnosisResult,
                   rotor_ev: list) -> dict[str, float]:
    """Mean normal force per convex point from the discs' mean y and the static
    compliance (``cfg.compliance``): f = -C^-1 mean(y), positive pushing the disc
    away from its point. Each estimate goes into the disc's orbit figures; those
    above ``force_threshold`` and 5 sigma of the probe noise are rub evidence.
    Returns {disc: force} of those."""
    if cfg.compliance is None:
        return {}
    names = DISCS
    ybar = np.array([res.discs[n].orbit.get("mean_y_um", math.nan) for n in names]) / UM
    if not np.all(np.isfinite(ybar)):
        return {}
    cinv = np.linalg.inv(np.asarray(cfg.compliance))
    force = -cinv @ ybar
    n = max(res.n_samples, 1)
    sigma = np.sqrt((cinv ** 2).sum(axis=1)) * cfg.noise_floor / math.sqrt(n)
    # a window mean is not exactly the steady-state mean (a fraction of a period of
    # the motion left over): allow dc_shift_threshold of each disc's 1X in mean y
    a1 = np.array([(res.discs[n].orders["1X"].amplitude_y if "1X" in res.discs[n].orders
                    else 0.0) for n in names]) / UM
    spread = np.sqrt(((cinv * (cfg.dc_shift_threshold * a1)) ** 2).sum(axis=1))
    out = {}
    for j, name in enumerate(names):
        d = res.discs[name]
        d.orbit["mean_contact_force_N"] = float(force[j])
        limit = max(cfg.force_threshold, SIGNIFICANCE * sigma[j], spread[j])
        if force[j] > limit:
            out[name] = float(force[j])
            text = (f"mean contact force at {name} {force[j]:.3g} N (static compliance "
                    f"x mean centre positions; > {limit:.2g} N)")
            rotor_ev.append((text, _strength(force[j], limit)))
            d.rub_evidence.insert(0, text)
    return out


def levels(res: DiagnosisResult) -> None:
    """Each disc's level (OK / WARN / ERROR) and message from the rub verdict and the
    window's health."""
    rub = res.rub
    for name, d in res.discs.items():
        m1 = d.orders.get("1X")
        amp = f"1X {m1.amplitude_y:.3g} um" if m1 else ""
        if d.rub:
            where = "" if rub.location_certain else " (location uncertain)"
            d.level = LEVEL_ERROR if rub.location_certain else LEVEL_WARN
            d.message = (f"rub at {name}{where}, confidence {d.rub_confidence:.2f}: "
                         f"{d.motion.label}, {amp}")
        elif rub.suspected:
            d.level = LEVEL_WARN if (d.rub_possible or not rub.location_certain) \
                else LEVEL_OK
            lifted = ", centre lifted towards its convex point" if d.rub_possible else ""
            d.message = (f"rub at {', '.join(rub.discs)} (not here{lifted}): "
                         f"{d.motion.label}, {amp}")
        else:
            d.level = LEVEL_OK
            d.message = f"no rub: {d.motion.label}, {amp}"
        notes = []
        if res.status != "ok":
            notes.append(res.status)
        if res.sampling != "keyphasor":
            notes.append(f"sampling: {res.sampling}")
        if d.bad_samples:
            notes.append(f"{d.bad_samples} invalid samples")
        if not d.steady:
            notes.append("not steady")
        if notes:
            d.level = max(d.level, LEVEL_WARN)
            d.message += " [" + ", ".join(notes) + "]"


def _strength(value: float, threshold: float) -> float:
    """0.5 at the threshold, 1 one decade above (log scale)."""
    if not (value > 0 and threshold > 0):
        return 0.5
    return float(min(1.0, max(0.5, 0.5 + 0.5 * math.log10(value / threshold))))

