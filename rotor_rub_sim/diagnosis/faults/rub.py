"""Rub: more than one corroborating symptom, pooled over the rotor, then located.

Symptom families (docs/diagnosis.md, "Rub"):

- ``position``: a disc's orbit centre pushed away from its convex point (mean y below
  its reference by more than ``dc_shift_threshold`` of 1X, significant), or, with the
  rotor's static compliance, a mean contact force above ``force_threshold``;
- ``impact harmonics``: 2X/3X (or their backward whirl) above ``harmonic_threshold``
  of 1X with at least ``reverse_fraction`` of that whirl backward: one-sided impulses
  excite both directions, a coupling or a crack mostly forward; with a baseline of the
  speed band, only with the 2X outside its acceptance region (harmonics the healthy
  machine had, a runout or a notch, are not a rub's);
- ``truncated orbit``: the orbit dwells longer near its convex-point side than the
  opposite side (top / bottom dwell above ``TRUNCATION_DWELL``);
- ``period-n``: 1/2X, 1/3X above ``subharmonic_threshold`` or a steady non-1T Poincaré
  section, unless a forward fluid whirl line explains it;
- ``1X change``: the 1X vector outside its baseline acceptance region.

A rub needs ``rub_symptoms`` (2) families or more, one of them ``position`` or
``period-n`` (the two that a probe runout, a coupling or a breathing crack do not make;
``rub_symptoms`` 1: any single family, the old rule); it is located at the
discs whose centre (or force) says so; if none does, at the disc with the lowest centre,
"location uncertain". With the rotor model, a disc whose mean normal force is above its
limit but whose lateral force is no friction's (:func:`contact_forces`, the friction test
in forces) gets no position symptom from its centre shift either: the model says no
contact moved that centre (a crack's sag on the tuning rotors of the rig evaluation, read
as the push of a light rub through the model-free centre test, whose noise tolerance is
wider). With the rotor's receptance as well (``cfg.receptance``), the impact harmonics
must be a contact's: the discs' 2X through the inverse of the receptance at 2X is the
2X force at each disc, and at every disc with a mean contact force that force must be
what a contact pulse at the top of the disc's orbit makes (:func:`contact_2x`); else the
2X is (also) another force's (a breathing crack's under the weight) and gives no symptom.
No symptom is taken from a window whose whirl line grows
(instability.growing: a transient). The model-based forces need the y probes only: with an x probe
faulty the other disc keeps them; with a y probe faulty the discs left fall back to the
model-free centre shifts.
"""
from __future__ import annotations

import math

import numpy as np

from ..config import DISC_CHANNELS, NON1T_CONFIDENCE, SIGNIFICANCE, UM
from ..results import RubDiagnosis
from . import instability
from .common import finite, position_change, strength

TRUNCATION_DWELL = 1.3    # top dwell / bottom dwell above this: flattened towards the point
#: a rub's normal force acts along the convex point's direction (y) and its friction
#: across it (mu <= 0.5): a centre moved more sideways than this, |dx| / |dy|, is pushed by
#: something else (a misalignment preload: evaluation on the rig, docs/diagnosis_eval.md)
LATERAL_LIMIT = 0.5
ANCHORS = ("position", "period-n")
#: a contact pulse's 2X (:func:`contact_2x`): a force that never pulls (N(t) >= 0) has
#: |N_k| <= 2 mean(N) for every harmonic k (single-sided amplitudes) ...
PULSE_BOUND = 2.0
#: ... and one centred on the top of the orbit and unimodal (a mixture of flat pulses
#: |phi| <= w about the top, each with N_2 / mean = 2 sin(2w) / 2w) has Re(N_2) >= this
#: x mean(N) at the top, whatever its duration: 2 min(sin x / x) = -0.4345
PULSE_FLOOR = 2.0 * float(np.min(np.sinc(np.linspace(0.0, 2.0, 20001))))
#: Coulomb friction: the tangential force is mu x the normal force at every instant, so
#: the 2X's is mu x the normal 2X with the mu of the mean forces; allowed mismatch of the
#: coefficient (the evaluation's rubs: < 0.03; a rub beside a crack: up to 0.5)
FRICTION_LAW_TOL = 0.2
#: the receptance's error: it gives the simulator's 2X contact forces back to 1 % of the
#: largest (test); each disc's allowances add this fraction of the largest 2X force
MODEL_TOL = 0.02


def symptoms(cfg, d, res) -> dict[str, tuple[str, float]]:
    """family -> (evidence text, strength 0.5..1) of one disc (the force is added by
    :func:`contact_forces`)."""
    out: dict[str, tuple[str, float]] = {}
    name = d.disc
    a1 = d.orders["1X"].amplitude_y if "1X" in d.orders else math.nan
    dy = position_change(d)[1]
    s = dy / a1 if a1 > 0 else math.nan
    if d.dc_significant and finite(s) and s < -cfg.dc_shift_threshold and along_point(d):
        out["position"] = (f"centre of {name} {dy:.3g} um from its reference ({s:+.3g} of 1X, "
                           "away from the convex point)", strength(-s, cfg.dc_shift_threshold))
    # with a baseline of the band, harmonics it already had (a runout, a notch) are not new
    new_2x = not d.baseline or bool(d.baseline.get("outside_2x"))
    impact = (finite(d.reverse_fraction) and d.reverse_fraction >= cfg.reverse_fraction
              and new_2x)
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


def y_valid(d) -> bool:
    """The disc's y probe (along its convex point) passed the transducer checks."""
    check = d.probes.get(DISC_CHANNELS[d.disc][1]) if d.disc in DISC_CHANNELS else None
    return check is None or check.ok


def along_point(d) -> bool:
    """The disc's centre moved along its convex point's direction (at most
    ``LATERAL_LIMIT`` sideways) and not against the friction (:func:`friction_side`),
    as a contact force moves it."""
    dx, dy = position_change(d)
    return finite(dx, dy) and abs(dx) <= LATERAL_LIMIT * abs(dy) and friction_side(d)


def friction_side(d) -> bool:
    """The centre did not move sideways against a rub's friction. The shaft turns
    forward (+x towards +y, the whirl convention of the features): at a convex point on
    +y its surface slides towards -x, so the friction on the shaft pushes it to +x (the
    whirl of the centre, forward, slides the same way there). A centre pushed away from
    the point must therefore not have moved to -x by more than its noise
    (``centre_noise_um``); one that did was pushed by something else: a breathing crack's
    sag under the weight, a coupling's preload (evaluation on the rig, tuning rotors:
    every crack's centre moved to -x, every rub's to +x by about the friction
    coefficient times the push; on two report-only rotors cracks moved to +x: the
    crack's sign is not fixed, docs/diagnosis_eval.md)."""
    dx = position_change(d)[0]
    return finite(dx) and dx > -d.centre_noise_um


def contact_forces(cfg, res, rejected: set | None = None) -> dict[str, tuple[float, float]]:
    """Mean normal force per convex point from the discs' mean y (from their reference)
    and the static compliance (``cfg.compliance``): f = -C^-1 mean(y), positive pushing
    the disc away from its point. Each estimate goes into the disc's orbit figures.
    Returns {disc: (force, limit)} of those above ``force_threshold``, 5 sigma of the probe
    noise and the spread a non-whole period of motion leaves in a window mean, whose
    lateral force (the same compliance applied to the mean x: the supports taken
    isotropic) is a friction's (:func:`friction_force_ok`; not checked with an x probe
    faulty). The lateral test is in forces, not centres: a disc lifted by the other's
    rub moves sideways through the cross compliance too. ``rejected`` (if given) gets the
    discs whose normal force is above its limit but whose lateral force is no friction's:
    the model says their centres were moved by something that is not a contact."""
    if cfg.compliance is None:
        return {}
    names = tuple(res.discs)
    ybar = np.array([position_change(res.discs[n])[1] for n in names]) / UM
    if not np.all(np.isfinite(ybar)):
        return {}
    cinv = np.linalg.inv(np.asarray(cfg.compliance))
    force = -cinv @ ybar
    xbar = np.array([position_change(res.discs[n])[0] for n in names]) / UM
    friction = cinv @ xbar if x_valid(res) and np.all(np.isfinite(xbar)) else None
    n = max(res.n_samples, 1)
    sigma = np.sqrt((cinv ** 2).sum(axis=1)) * cfg.noise_floor / math.sqrt(n)
    a1 = np.array([(res.discs[n].orders["1X"].amplitude_y if "1X" in res.discs[n].orders
                    else 0.0) for n in names]) / UM
    spread = np.sqrt(((cinv * (cfg.dc_shift_threshold * a1)) ** 2).sum(axis=1))
    out = {}
    for j, name in enumerate(names):
        res.discs[name].orbit["mean_contact_force_N"] = float(force[j])
        limit = max(cfg.force_threshold, SIGNIFICANCE * sigma[j], spread[j])
        if friction is not None:
            res.discs[name].orbit["mean_lateral_force_N"] = float(friction[j])
        if force[j] > limit:
            if friction is None or friction_force_ok(force[j], friction[j],
                                                     SIGNIFICANCE * sigma[j]):
                out[name] = (float(force[j]), float(limit))
            elif rejected is not None:
                rejected.add(name)
    return out


def contact_2x(cfg, res, forces: dict) -> tuple[list, dict]:
    """Which discs with a mean contact force (``forces``: {disc: (N, limit)}) have a 2X
    force that a contact pulse at the top of their orbit makes: (those discs, {disc: why
    not} of the others); ([], {}) without the receptance, a speed or the 2X vectors.

    The rotor is linear and a contact force external to it, so for a periodic motion the
    discs' 2X displacements U_2 (x, y at both discs, after the slow-roll compensation, less
    the 2X of the baseline band when there is one: a healthy linear rotor has no 2X motion,
    the band's 2X is the probes' runout or notch) are the receptance at 2X times the 2X
    contact forces: F_2 = H(2 Omega)^-1 U_2 (test:
    equal to the simulator's contact forces to 1 %). At a +y convex point the normal force
    is N(t) = -F_y(t) >= 0 and the friction +mu N(t) along x; with Z = N_2 turned to the
    top of the disc's 1X orbit (N_2 exp(-2i arg Y_1)) a contact's 2X has
    |N_2| <= PULSE_BOUND mean(N), Re(Z) >= PULSE_FLOOR mean(N) and F_x2 = -mu F_y2 with
    mu = the mean lateral / normal force
    (within FRICTION_LAW_TOL; not checked without the lateral force). Each allowance adds
    5 sigma of the probe noise through H^-1, MODEL_TOL of the largest 2X force (the
    receptance's own error) and the mean force's limit. The impact harmonics are a
    contact's only if every disc with a mean contact force passes: a breathing crack's 2X
    reaches both discs from its element, and a coincidence at one of them is no contact
    (evaluation on the rig, tuning rotors at other speeds: both-disc rubs passed at both
    discs, cracks read as a rub at both failed at one or both). A breathing
    crack's 2X is a force at the cracked element, timed by the shaft angle, not by the
    orbit: inverted to the discs it breaks these (evaluation on the rig, tuning rotors
    at other speeds: most cracks read as a light rub broke one)."""
    rec = getattr(cfg, "receptance", None)
    speed = res.speed
    names = tuple(res.discs)
    if rec is None or not (math.isfinite(speed) and speed > 0) or len(names) != 2:
        return [], {}
    u = []
    for n in names:
        d = res.discs[n]
        v = d.vectors
        if "2X" not in v or "1X" not in v:
            return [], {}
        ref = d.baseline.get("ref_2x", (0j, 0j)) if d.baseline else (0j, 0j)
        u += [(v["2X"][0] - ref[0]) / UM, (v["2X"][1] - ref[1]) / UM]
    try:
        H = np.asarray(rec(speed, 2.0 * speed), dtype=complex)
        hinv = np.linalg.inv(H)
    except (ValueError, TypeError, np.linalg.LinAlgError):
        return [], {}
    f2 = hinv @ np.asarray(u, dtype=complex)
    sigma_u = cfg.noise_floor * math.sqrt(2.0 / max(res.n_samples, 1))
    model = MODEL_TOL * float(np.abs(f2).max())
    ok, why = [], {}
    for j, name in enumerate(names):
        if name not in forces:
            continue
        d = res.discs[name]
        mean, limit = forces[name]
        fx, fy = f2[2 * j], f2[2 * j + 1]
        n2 = -fy
        noise = SIGNIFICANCE * sigma_u * float(np.linalg.norm(hinv[2 * j + 1])) + model
        y1 = d.vectors["1X"][1]
        z = n2 * np.exp(-2j * np.angle(y1)) if abs(y1) > 0 else n2
        reasons = []
        if abs(n2) > PULSE_BOUND * (mean + limit) + noise:
            reasons.append(f"2X normal force {abs(n2):.3g} N above {PULSE_BOUND:g} x the mean "
                           f"{mean:.3g} N (a force that never pulls)")
        if z.real < PULSE_FLOOR * (mean + limit) - noise:
            reasons.append(f"2X normal force {z.real:+.3g} N at the orbit's top (a pulse "
                           f"there: >= {PULSE_FLOOR:.2f} x the mean)")
        lateral = d.orbit.get("mean_lateral_force_N")
        if lateral is not None and mean > 0 and x_valid(res):
            mu = lateral / mean
            resid = abs(fx + mu * fy)
            noise_x = SIGNIFICANCE * sigma_u * float(np.linalg.norm(hinv[2 * j] +
                                                                    mu * hinv[2 * j + 1])) + model
            if resid > FRICTION_LAW_TOL * abs(fy) + noise_x:
                reasons.append(f"2X lateral force {abs(fx):.3g} N not the friction "
                               f"({mu:+.2f}) of the normal {abs(fy):.3g} N")
        d.orbit["contact_2x_N"] = float(abs(n2))
        d.orbit["contact_2x_deg"] = float(math.degrees(np.angle(z)))
        d.orbit["contact_2x_ok"] = 0.0 if reasons else 1.0
        if reasons:
            why[name] = "; ".join(reasons)
        else:
            ok.append(name)
    return ok, why


def friction_force_ok(normal: float, lateral: float, noise: float) -> bool:
    """The mean lateral (x) force that goes with a normal force at a convex point is a
    rub's friction: on the friction side (+x, :func:`friction_side`, within ``noise``)
    and at most ``LATERAL_LIMIT`` of the normal force."""
    return -noise < lateral <= LATERAL_LIMIT * normal + noise


def x_valid(res) -> bool:
    """Every disc's x probe passed the transducer checks (the lateral forces need them)."""
    for d in res.discs.values():
        check = d.probes.get(DISC_CHANNELS[d.disc][0]) if d.disc in DISC_CHANNELS else None
        if check is not None and not check.ok:
            return False
    return True


def assess(cfg, res, valid: dict[str, bool]) -> RubDiagnosis:
    """The rotor-level rub of this window; sets each valid disc's ``rub``,
    ``rub_possible``, ``rub_confidence`` and ``rub_evidence``. Discs with a faulty probe
    (``valid`` False) give no symptom and take no part in the model-based location."""
    discs = {n: d for n, d in res.discs.items() if valid.get(n, True)}
    transient = {n: instability.growing(cfg, d) for n, d in discs.items()}
    transient = {n: g for n, g in transient.items() if g is not None}
    if transient:          # a growing whirl: no steady motion to take symptoms from
        name, g = max(transient.items(), key=lambda e: e[1])
        for d in res.discs.values():
            d.rub_evidence = []
        return RubDiagnosis(evidence=[f"not a rub: the sub-synchronous whirl at {name} grew "
                                      f"{g:.2f} times over the window (a transient, not a "
                                      "steady motion)"])
    fam = {n: symptoms(cfg, d, res) for n, d in discs.items()}
    # the forces need only the y probes (the contact's normal direction): a faulty x probe
    # does not take the model-based estimate away from the other disc; its own disc is
    # neither located nor given a symptom (its verdict is the transducer fault)
    rejected: set = set()
    forces = (contact_forces(cfg, res, rejected) if all(y_valid(d) for d in res.discs.values())
              else {})
    forces = {n: f for n, f in forces.items() if n in discs}
    vetoed = []
    for name in sorted(rejected & set(fam)):   # the model's friction test (in forces) says
        if fam[name].pop("position", None) is not None:   # no contact moved this centre
            d = res.discs[name]
            vetoed.append(f"centre of {name} moved by {d.orbit['mean_contact_force_N']:.3g} N "
                          f"normal, {d.orbit['mean_lateral_force_N']:+.3g} N lateral: "
                          "against a rub's friction, no contact push")
    for name, (f, limit) in forces.items():
        fam[name]["position"] = (f"mean contact force at {name} {f:.3g} N (static compliance "
                                 f"x mean centre positions; > {limit:.2g} N)",
                                 strength(f, limit))
    if forces and any("impact harmonics" in per for per in fam.values()):
        ok, why = contact_2x(cfg, res, forces)
        if why:              # a disc with a contact force whose 2X is no contact's
            for per in fam.values():
                per.pop("impact harmonics", None)
            vetoed.append("2X/3X no contact's: " + "; ".join(
                f"at {n}: {w}" for n, w in sorted(why.items())))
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
                            "families, one of them position or period-n)"] + vetoed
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
