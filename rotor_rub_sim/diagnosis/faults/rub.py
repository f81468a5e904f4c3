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
With the rotor's crack receptance as well (``cfg.crack``), a window whose discs' mean
positions and 2X are, within the model's error and the noise, the response to a breathing
crack's loads in one shaft element (:func:`crack_reading`) gives neither the position nor
the impact harmonics: a crack's loads act across its element, a contact's at its disc.
When the friction test took every disc's push away, a crack in one element beside a
contact at one disc (:func:`crack_beside_contact`: the four mean forces exactly, the 2X
with one complex residual and the contact's pulse) gives that disc its position back: a
deep crack's drag can be against the friction of the disc that rubs. When no disc has a
position at all beside the impact harmonics, a graze too light for its mean push to pass
the limit still shows its pulse (:func:`contact_pulses`): a 2X normal force at the top of
one disc's orbit with the friction law's lateral 2X and at most twice the mean push; that
is the position symptom there; with one disc's probes faulty, the sound disc's pulse read
through its own rows of the model alone (the faulty disc's forces taken zero). Beside a
contact located by its mean force, a disc whose push the friction test rejected (a crack's
or a coupling's drag) is located too when its own 2X is a contact's and no crack or
coupling beside the first contact explains the 2X (:func:`dragged_contacts`). With a
baseline band, the 2X change from the band's (a runout's), significant, above
``harmonic_threshold`` and a line, is the impact harmonics (:func:`changed_2x`).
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
    if "impact harmonics" not in out and not new_2x:
        change = changed_2x(cfg, d, res.n_samples)
        if change is not None:      # beside the band's own 2X (a runout): a new line 2X
            ratio, share = change
            out["impact harmonics"] = (
                f"2X at {name} changed from the baseline's by {ratio:.3g} of 1X (> "
                f"{cfg.harmonic_threshold:g}; backward share of the change {share:.2f})",
                strength(ratio, cfg.harmonic_threshold))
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


def changed_2x(cfg, d, n_samples: int) -> tuple[float, float] | None:
    """(|dY_2| / 1X, backward share of the change) of the disc's 2X change from its
    baseline band's 2X (``ref_2x``: the probes' runout or notch, which a healthy linear
    rotor adds nothing to), or None when there is no band, the change of the y probe is
    within its noise (5 sigma of the two estimates, the window's and the band's: sqrt 2 x
    sigma sqrt(2 / n) each), at most ``harmonic_threshold`` of the 1X, or whirls with less
    than ``reverse_fraction`` backward (a contact's pulses push along a line: half forward,
    half backward; a coupling's or a crack's rotating 2X forward). The band's acceptance
    region (``outside_2x``) is relative to the band's 2X: beside a runout's 1 um 2X a
    graze's 0.03 um change stays inside it (round 11, docs/diagnosis.md)."""
    if not d.baseline or "ref_2x" not in d.baseline or "2X" not in d.vectors:
        return None
    a1 = d.orders["1X"].amplitude_y if "1X" in d.orders else math.nan
    (x2, y2), (rx, ry) = d.vectors["2X"], d.baseline["ref_2x"]
    dx, dy = x2 - rx, y2 - ry
    noise = (SIGNIFICANCE * math.sqrt(2.0) * cfg.noise_floor
             * math.sqrt(2.0 / max(n_samples, 1)) * UM)
    if not (finite(a1) and a1 > 0) or abs(dy) <= noise:
        return None
    fwd = abs(dx + 1j * dy) / 2.0
    bwd = abs(dx.conjugate() + 1j * dy.conjugate()) / 2.0
    ratio, share = abs(dy) / a1, bwd / (fwd + bwd) if fwd + bwd > 0 else 0.0
    if ratio <= cfg.harmonic_threshold or share < cfg.reverse_fraction:
        return None
    return ratio, share


def probe_ok(d, axis: int) -> bool:
    """The disc's x (``axis`` 0) or y (1) probe passed the transducer checks."""
    check = d.probes.get(DISC_CHANNELS[d.disc][axis]) if d.disc in DISC_CHANNELS else None
    return check is None or check.ok


def y_valid(d) -> bool:
    """The disc's y probe (along its convex point) passed the transducer checks."""
    return probe_ok(d, 1)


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
    isotropic) is a friction's (:func:`friction_force_ok`, within 5 sigma of the noise
    plus ``MODEL_TOL`` of the disc's normal force, the compliance's own error; not
    checked with an x probe faulty). The lateral test is in forces, not centres: a disc
    lifted by the other's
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
            if friction is None or friction_force_ok(
                    force[j], friction[j], SIGNIFICANCE * sigma[j] + MODEL_TOL * force[j]):
                out[name] = (float(force[j]), float(limit))
            elif rejected is not None:
                rejected.add(name)
    return out


def _change_2x(res, names) -> np.ndarray | None:
    """The discs' 2X vectors (x, y at each disc in ``names`` order, m) less the baseline
    band's (``ref_2x``: the probes' runout or notch), or None if a disc lacks its 1X or 2X."""
    u = []
    for name in names:
        d = res.discs[name]
        if "2X" not in d.vectors or "1X" not in d.vectors:
            return None
        ref = d.baseline.get("ref_2x", (0j, 0j)) if d.baseline else (0j, 0j)
        u += [(d.vectors["2X"][0] - ref[0]) / UM, (d.vectors["2X"][1] - ref[1]) / UM]
    return np.asarray(u, dtype=complex)


def _pulse_test(n2: complex, d, mean: float, tol: float) -> tuple[complex, bool, bool]:
    """A contact pulse's 2X normal force beside its ``mean``: (the force turned to the top
    of the disc's 1X orbit, above PULSE_BOUND x mean + tol, below PULSE_FLOOR x mean - tol
    at the top)."""
    y1 = d.vectors["1X"][1]
    z = n2 * np.exp(-2j * np.angle(y1)) if abs(y1) > 0 else n2
    return z, abs(n2) > PULSE_BOUND * mean + tol, z.real < PULSE_FLOOR * mean - tol


def _veto_impact_harmonics(fam: dict, vetoed: list, why: dict) -> None:
    """The impact harmonics are no symptom at any disc: their 2X is no contact's."""
    for per in fam.values():
        per.pop("impact harmonics", None)
    vetoed.append("2X/3X no contact's: " + "; ".join(
        f"at {n}: {w}" for n, w in sorted(why.items())))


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
    u = _change_2x(res, names)
    if u is None:
        return [], {}
    try:
        H = np.asarray(rec(speed, 2.0 * speed), dtype=complex)
        hinv = np.linalg.inv(H)
    except (ValueError, TypeError, np.linalg.LinAlgError):
        return [], {}
    f2 = hinv @ u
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
        z, too_large, below_floor = _pulse_test(n2, d, mean + limit, noise)
        reasons = []
        if too_large:
            reasons.append(f"2X normal force {abs(n2):.3g} N above {PULSE_BOUND:g} x the mean "
                           f"{mean:.3g} N (a force that never pulls)")
        if below_floor:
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


def dragged_contacts(cfg, res, forces: dict, rejected: set) -> dict[str, dict]:
    """{disc: figures} of the discs whose push the friction test rejected (``rejected``)
    but whose 2X force is a contact's, beside a contact located by its mean force at the
    other disc (``forces``, whose 2X :func:`contact_2x` found a contact's); {} without the
    receptance, a speed, the 2X vectors or the discs' probes.

    A disc pushed away from its point whose mean lateral force is against a rub's friction
    was dragged sideways by something else: a breathing crack's sag, a coupling's preload.
    That takes its mean lateral force away as a friction's, not its contact: a second
    contact beside the drag still puts a line force at its own disc, once a turn (a crack's
    2X acts across its element, a coupling's turns with the shaft). The disc's 2X normal
    force N_2 (H(2 Omega)^-1 U_2, both discs, the change from the band) is read when the
    disc is pushed: its mean normal force above its limit plus ``MODEL_TOL`` of the larger
    push (the compliance's error on the other disc's: a turbine pushed 7.6 N "pushed" the
    lifted compressor 0.41 N through the inverse, tuning rotors) and its centre moved away
    from its point, significantly (the model-free sign of a push: the lever of the other
    disc's push lifts a disc that does not rub); and N_2 must be

    - significant: above 5 sigma of the probe noise through H^-1, ``MODEL_TOL`` of the
      largest 2X force and ``force_threshold``;
    - a contact pulse's beside the disc's mean push a (:func:`contact_2x`'s bound and
      floor, a + its limit: |N_2| <= PULSE_BOUND (a + limit), Re Z >= PULSE_FLOOR (a +
      limit), Z = N_2 turned to the top of the disc's 1X orbit);
    - a friction's in x: F_x2 = mu N_2 with mu in 0 .. ``LATERAL_LIMIT`` (within
      ``FRICTION_LAW_TOL`` of |N_2| and the noise; mu from the 2X itself, the mean lateral
      force being the drag's);
    - needed: the located contact beside a crack's two loads in any shaft element
      (``cfg.crack``) or beside the coupling's rotating pair (``cfg.coupling``) does not
      explain the discs' 2X within :func:`crack_reading`'s residual allowance
      (:func:`_one_contact_explains_2x`): the drag's own 2X, a crack's or a coupling's,
      reaches the dragged disc too (a deep crack that drove the turbine into its clearance
      put 235 N of pulse-like 2X at the compressor beside its 347 N sag: tuning rotors).

    Round 11 (docs/diagnosis.md, "A second contact beside a drag"): on the tuning rotors a
    two-disc rub beside a depth-0.2 crack (table1, 300 rad/s) had the turbine's 6 N push
    dragged to -0.16 N lateral, its 2X 7.1 N at 75 deg from the top, friction 0.08."""
    rec = getattr(cfg, "receptance", None)
    speed, names = res.speed, tuple(res.discs)
    asked = [n for n in names if n in rejected and n not in forces]
    if (rec is None or not asked or not forces or len(names) != 2 or cfg.compliance is None
            or not (math.isfinite(speed) and speed > 0)
            or not all(probe_ok(d, axis) for d in res.discs.values() for axis in (0, 1))):
        return {}
    st = _statics(cfg, res, names)
    u = _change_2x(res, names)
    if st is None or u is None:
        return {}
    try:
        H = np.asarray(rec(speed, 2.0 * speed), dtype=complex)
        hinv = np.linalg.inv(H)
    except (ValueError, TypeError, np.linalg.LinAlgError):
        return {}
    f2 = hinv @ u
    sigma_u = cfg.noise_floor * math.sqrt(2.0 / st.n)
    model = MODEL_TOL * float(np.abs(f2).max())
    if _one_contact_explains_2x(cfg, res, names, forces, u, H, hinv, st, sigma_u, model):
        return {}
    out = {}
    for name in asked:
        j = names.index(name)
        d = res.discs[name]
        fx, n2 = complex(f2[2 * j]), complex(-f2[2 * j + 1])
        allow = SIGNIFICANCE * sigma_u * float(np.linalg.norm(hinv[2 * j + 1])) + model
        noise_x = SIGNIFICANCE * sigma_u * float(np.linalg.norm(hinv[2 * j])) + model
        mean, limit = float(st.a[j]), float(st.limit[j])
        dy = position_change(d)[1]
        if (abs(n2) <= allow + cfg.force_threshold
                or mean <= limit + MODEL_TOL * float(np.abs(st.a).max())
                or not (d.dc_significant and finite(dy) and dy < 0)):
            continue
        mu = min(max((fx / n2).real, 0.0), LATERAL_LIMIT)
        z, too_large, below_floor = _pulse_test(n2, d, mean + limit, allow)
        if too_large or below_floor or abs(fx - mu * n2) > FRICTION_LAW_TOL * abs(n2) + noise_x:
            continue
        out[name] = {"n2": abs(n2), "deg": math.degrees(float(np.angle(z))), "mu": mu,
                     "mean": mean, "lateral": float(st.lat[j]), "limit": limit}
        d.orbit["dragged_contact_2x_N"] = abs(n2)
    return out


def _one_contact_explains_2x(cfg, res, names, forces, u, H, hinv, st, sigma_u, model) -> bool:
    """The discs' 2X ``u`` is, within :func:`crack_reading`'s residual allowance (5 sigma
    of the noise through the residual map, ``model`` and ``force_threshold`` at every disc
    DOF), the located contact's line force (at the one disc of ``forces``, mu its mean
    lateral / normal force) beside a breathing crack's two loads in one shaft element
    (``cfg.crack``) or beside the coupling's rotating 2X pair (``cfg.coupling``, either
    sense): then a second contact is not needed to explain it (:func:`dragged_contacts`)."""
    located = [n for n in names if n in forces]
    if len(located) != 1:
        return False
    j = names.index(located[0])
    mu = min(max(float(st.lat[j]) / float(st.a[j]), 0.0), LATERAL_LIMIT) if st.a[j] > 0 \
        else 0.0
    col = np.zeros(4, dtype=complex)
    col[2 * j], col[2 * j + 1] = mu, -1.0
    line = H @ col
    shapes = []
    crk, cpl = getattr(cfg, "crack", None), getattr(cfg, "coupling", None)
    try:
        if crk is not None:
            c2 = np.asarray(crk(res.speed, 2.0 * res.speed), dtype=complex)
            if c2.ndim == 3 and c2.shape[1:] == (4, 2):
                shapes += [np.column_stack([c2[e][:, 0], c2[e][:, 1], line])
                           for e in range(c2.shape[0])]
        if cpl is not None:
            hp = np.asarray(cpl(res.speed, 2.0 * res.speed), dtype=complex)
            shapes += [np.column_stack([hp @ np.array([1.0, sense * 1j]), line])
                       for sense in (1.0, -1.0)]
        for A in shapes:
            resid_map = hinv @ (np.eye(4) - A @ np.linalg.pinv(A))
            allow = (SIGNIFICANCE * sigma_u * np.linalg.norm(resid_map, axis=1) + model
                     + cfg.force_threshold)
            if np.all(np.abs(resid_map @ u) <= allow):
                return True
    except (ValueError, TypeError, IndexError, np.linalg.LinAlgError):
        return False
    return False


#: a graze's pulse (:func:`contact_pulses`): the 2X normal force turned to the top of the
#: orbit within this angle of the real axis (2 x the contact's angle from the top: a
#: contact within 22.5 degrees of the orbit's highest point)
PULSE_TIMING_DEG = 45.0


def contact_pulses(cfg, res, names=None) -> dict[str, dict]:
    """{disc: figures} of the discs whose 2X force is a graze's contact pulse, with the
    rotor's receptance and compliance (else {}): a contact too light for its mean push to
    pass the disc's limit (:func:`contact_forces`) still makes a pulse once a turn at the
    top of the orbit, whose 2X normal force N_2 (:func:`contact_2x`: H(2 Omega)^-1 U_2,
    the change from the band) is

    - significant: above 5 sigma of the probe noise through H^-1 and ``MODEL_TOL`` of the
      largest 2X force;
    - timed at the orbit's top: Z = N_2 exp(-2i arg Y_1) within ``PULSE_TIMING_DEG`` of
      the real positive axis (a short pulse centred on the top has Z = |N_2|, whatever
      its duration up to a quarter turn);
    - a friction's in x: the lateral 2X F_x2 = mu N_2 with mu in 0 .. ``LATERAL_LIMIT``
      (within ``FRICTION_LAW_TOL`` of |N_2| and the noise);
    - a pulse's beside the mean push: |N_2| <= ``PULSE_BOUND`` x (mean + limit) + its
      allowance (a force that never pulls; the mean below its limit is allowed).

    Every disc with a significant 2X force (normal or lateral) must pass, else {}: a
    contact puts its 2X at its own disc, while a crack's 2X acts across its element and
    reaches both discs at the timing of the shaft angle (a crack in the compressor's
    overhang put a pulse-like 2X at the compressor and 0.2 N of no pulse's at the turbine:
    tuning rotors), a coupling's turns (|F_x2| = |N_2|) and a runout's is the band's.

    ``names``: the discs read (default both). One disc alone (the other's probes faulty:
    round 11, docs/diagnosis.md "A graze beside a faulty probe") is read through its own
    rows of the model: its 2X through the inverse of its own 2 x 2 block of H(2 Omega) and
    its mean push through its own direct compliance, the other disc's forces taken zero
    (unknown: no probe to read them); that disc's probes must all be sound, and its mean
    must not pull beyond its limit (mean < -limit: the premise fails, the other disc
    carries a force, e.g. its own rub bending this disc away from its point)."""
    rec = getattr(cfg, "receptance", None)
    speed = res.speed
    every = tuple(res.discs)
    names = every if names is None else tuple(names)
    if (rec is None or cfg.compliance is None or len(every) != 2 or not names
            or any(n not in every for n in names)
            or not (math.isfinite(speed) and speed > 0)
            or not all(probe_ok(res.discs[n], axis) for n in names for axis in (0, 1))):
        return {}
    st = _statics(cfg, res, names)
    u = _change_2x(res, names)
    if st is None or u is None:
        return {}
    rows = [r for n in names for r in (2 * every.index(n), 2 * every.index(n) + 1)]
    alone = len(names) < len(every)
    try:
        hinv = np.linalg.inv(np.asarray(rec(speed, 2.0 * speed), dtype=complex)[
            np.ix_(rows, rows)])
    except (ValueError, TypeError, IndexError, np.linalg.LinAlgError):
        return {}
    f2 = hinv @ u
    sigma_u = cfg.noise_floor * math.sqrt(2.0 / st.n)
    model = MODEL_TOL * float(np.abs(f2).max())
    out = {}
    for j, name in enumerate(names):
        d = res.discs[name]
        fx, n2 = complex(f2[2 * j]), complex(-f2[2 * j + 1])
        allow = SIGNIFICANCE * sigma_u * float(np.linalg.norm(hinv[2 * j + 1])) + model
        noise_x = SIGNIFICANCE * sigma_u * float(np.linalg.norm(hinv[2 * j])) + model
        if abs(n2) <= allow and abs(fx) <= noise_x:
            continue                      # no 2X force at this disc
        y1 = d.vectors["1X"][1]
        z = n2 * np.exp(-2j * np.angle(y1)) if abs(y1) > 0 else n2
        mu = min(max((fx / n2).real, 0.0), LATERAL_LIMIT) if abs(n2) > 0 else 0.0
        mean, limit = float(st.a[j]), float(st.limit[j])
        if alone and mean < -limit:
            # read alone, the other disc's forces were taken zero; a centre pulled from
            # its point beyond the limit says they are not (its rub, seen through the
            # shaft, bends this disc away): a contact here only pushes
            return {}
        if (abs(n2) <= allow
                or z.real < math.cos(math.radians(PULSE_TIMING_DEG)) * abs(z)
                or abs(fx - mu * n2) > FRICTION_LAW_TOL * abs(n2) + noise_x
                or _pulse_test(n2, d, max(mean, 0.0) + limit, allow)[1]):
            return {}       # a 2X force at a disc that is no pulse's: (also) another force's
        out[name] = {"n2": abs(n2), "deg": math.degrees(float(np.angle(z))), "mu": mu,
                     "mean": mean, "limit": limit}
    for name, p in out.items():
        res.discs[name].orbit["contact_pulse_2x_N"] = p["n2"]
    return out


def _model_window(cfg, res, setting: str):
    """(the rotor-model setting ``setting`` of cfg, the disc receptance, speed, disc names,
    the statics) of a two-disc window at a positive speed whose probes are all valid, with
    the compliance known; else None (what coupled_reading and crack_reading both need)."""
    model, rec = getattr(cfg, setting, None), getattr(cfg, "receptance", None)
    speed, names = res.speed, tuple(res.discs)
    if (model is None or rec is None or cfg.compliance is None or len(names) != 2
            or not (math.isfinite(speed) and speed > 0) or not x_valid(res)
            or not all(y_valid(d) for d in res.discs.values())):
        return None
    st = _statics(cfg, res, names)
    return None if st is None else (model, rec, speed, names, st)


def coupled_reading(cfg, res) -> dict | None:
    """The contact forces read beside a coupling's preload (``cfg.coupling``: the rotor's
    response to a force pair across its coupling), or None when no coupling is seen (or
    the model, a speed, an x or y probe or the 2X vectors are missing).

    Statics: the discs' mean x and y (from their reference) through the inverse static
    compliance are the forces at the discs that would move them so, a = -C^-1 mean(y)
    (normal, positive away from the convex points) and l = C^-1 mean(x) (lateral). A
    coupling's static preload P = (P_x, P_y) is a force pair across its element, whose
    disc-equivalent forces are b P_y in y and b P_x in x, b = C^-1 g with g the discs'
    static y per unit pair force: the same pattern in both planes, and on an overhung
    rotor a pair of forces of *opposite* sign at the two discs (b_c b_t < 0: the pair
    tilts the shaft in its bearings). A contact pushes only away from its point (N >= 0
    at each disc) and drags the shaft by its friction (0 <= T <= LATERAL_LIMIT N). The
    coupling is *seen* when a (or l) has b's pattern: opposite signs at the two discs,
    each beyond the disc's force limit (as :func:`contact_forces`) plus ``MODEL_TOL`` of
    the plane's largest (a heavy rub's 1 kN push left -1.3 N at the other disc on a tuning
    rotor, a whirl-driven 2T rub: the model's error, no pull): no contact and no
    crack's sag (a weight-direction load across the bearing span, same sign at both
    discs) pulls one disc towards its point while pushing the other away (in x the disc
    dragged against the friction by more than LATERAL_LIMIT of its push as well: a crack's
    sag drags both discs the same way, but beside a rub's friction at the other disc a
    small drag to -x has the pattern's signs); or when a disc pushed away is dragged
    sideways more than a friction can (l > LATERAL_LIMIT a + 5 sigma): a contact's friction
    beside the coupling's P_x hides the pattern's sign at that disc.
    Then a = N - b P_y and l = T + b P_x with P unknown: the split of the push between
    the discs is not determined by the means (two equations, three unknowns per plane),
    but the *net push* s = w . a with w perpendicular to b (w . b = 0, w > 0) is: no
    coupling makes it, and s > 0 needs a contact (s = w . N). Its limit s_lim:
    ``force_threshold``, 5 sigma of the probe noise and the non-whole-period spread, both
    through w . C^-1. A coupling with contacts needs s >= -s_lim (no disc pulled) and a net
    lateral w . l (= w . T) that is a friction's, -s_lim <= w . l <= LATERAL_LIMIT max(s, 0)
    + s_lim; otherwise no coupling explains the move (a crack's sag beside a rub can give
    the opposite signs: its lateral is against the friction) and None is returned: the
    plain reading stands. mu = w . l / s is the contacts' friction coefficient. The most
    each disc can carry (the other at zero), N_max, bounds its 2X below.

    2X: the discs' 2X (less the baseline band's) is the receptance at 2X times the contact
    forces plus the coupling's response to its own 2X force pair, which turns with the
    shaft: a rotating vector F (1, +-i) (the rig's coupling's is backward, +i; a textbook
    one's forward), while a contact's is a line force, N_2 (mu, -1) at its disc. The three
    complex unknowns (F, N_2 at both discs) are fitted by least squares to the four 2X
    vectors for both senses of rotation; the sense that needs the fewest contacts, then
    the least contact force, is taken (a coupling alone needs none; the other sense puts
    twice the coupling's y part at both discs). A disc whose N_2 is above 5 sigma of the
    probe noise through the fit, ``MODEL_TOL`` of the largest and ``force_threshold`` has
    a contact there (only a contact puts a 2X force *at* a disc: the coupling's and a
    crack's act across their element); its N_2 must be a contact pulse's beside N_max
    (:func:`contact_2x`'s bound and floor), else the 2X is no contact's (``pulse_ok``).

    A crack's loads can make the same pattern (a deep crack's mean load, which follows
    the 1X it breathes on, can pull a disc towards its point beside a contact's push at the
    other, or drag it sideways more than a friction could): with the crack receptance
    (``cfg.crack``), when a crack in one element beside a contact at one disc (three
    complex unknowns, as the coupling's rotating pair with two contacts) leaves a smaller 2X
    residual than the coupling's fit, the pattern is the crack's and None is returned (the
    plain reading stands; evaluation on the rig, tuning rotors: every one of 334
    misaligned windows read this way fitted the coupling better, every one of 12 one-disc
    rubs beside a deep crack read as a coupling the crack better)."""
    got = _model_window(cfg, res, "coupling")
    if got is None:
        return None
    cpl, rec, speed, names, st = got
    try:
        g = np.real(np.asarray(cpl(speed, 0.0), dtype=complex))[[1, 3], 1]
    except (ValueError, TypeError, IndexError, np.linalg.LinAlgError):
        return None
    b = st.cinv @ g
    if not (np.all(np.isfinite(b)) and b[0] * b[1] < 0):
        return None                       # no opposite-sign pattern: nothing to separate
    a, lat, limit, n = st.a, st.lat, st.limit, st.n
    sb, noise = np.sign(b), SIGNIFICANCE * st.sigma

    def pattern(v, tol):        # + the model's error: MODEL_TOL of the plane's largest
        tol = tol + MODEL_TOL * float(np.abs(v).max())
        return bool(np.all(v * sb < -tol) or np.all(v * sb > tol))
    # in x, the disc dragged against the friction must be dragged more than a contact's
    # friction or a crack's sag-drag there can (LATERAL_LIMIT of its push): a crack's drag
    # to -x beside a rub's friction at the other disc has the pattern's signs too
    weak = lat > -(LATERAL_LIMIT * np.maximum(a, 0.0) + limit)
    excess = (a > limit) & (lat > LATERAL_LIMIT * a + noise)    # more drag than a friction's
    if not (pattern(a, limit) or (pattern(lat, limit) and not weak.all())
            or excess.any()):
        return None                       # the coupling's pattern is not seen
    w = np.array([-b[1], b[0]]) / float(np.linalg.norm(b))
    w = w if w.sum() > 0 else -w
    s_limit = _across_limit(cfg, st, w)
    net, net_lat = float(w @ a), float(w @ lat)
    if not (net >= -s_limit and -s_limit <= net_lat <= LATERAL_LIMIT * max(net, 0.0) + s_limit):
        return None         # no coupling with contacts moves the centres so: not a coupling
    mu = min(max(net_lat / net, 0.0), LATERAL_LIMIT) if net > 0 else 0.0
    nmax = {names[0]: float(a[0] - b[0] * a[1] / b[1]),
            names[1]: float(a[1] - b[1] * a[0] / b[0])}
    out = {"net": net, "net_limit": s_limit, "net_lateral": net_lat, "mu": mu, "nmax": nmax,
           "limit": dict(zip(names, limit.tolist())),
           "n2": {}, "located": [], "pulse_ok": True, "why": {}}
    for name in names:
        res.discs[name].orbit["coupled_net_force_N"] = net
        res.discs[name].orbit["coupled_max_force_N"] = nmax[name]
    u = _change_2x(res, names)
    if u is None:
        return out
    try:
        H = np.asarray(rec(speed, 2.0 * speed), dtype=complex)
        Hp = np.asarray(cpl(speed, 2.0 * speed), dtype=complex)
        line = [H @ np.array([mu, -1.0, 0.0, 0.0]), H @ np.array([0.0, 0.0, mu, -1.0])]
        fits = []
        sigma_u = cfg.noise_floor * math.sqrt(2.0 / n)
        for sense in (1.0, -1.0):
            A = np.stack([Hp @ np.array([1.0, sense * 1j])] + line, axis=1)
            sol = np.linalg.lstsq(A, u, rcond=None)[0]
            pinv = np.linalg.pinv(A)
            model = MODEL_TOL * float(np.abs(sol[1:]).max())
            allow = [SIGNIFICANCE * sigma_u * float(np.linalg.norm(pinv[1 + j])) + model
                     for j in range(2)]
            located = [nm for j, nm in enumerate(names)
                       if abs(sol[1 + j]) > allow[j] + cfg.force_threshold]
            fits.append((len(located), float(abs(sol[1]) + abs(sol[2])), sense, sol, allow,
                         located))
        # the sense that needs the fewest contacts, then the least contact force: a
        # coupling alone needs none; the other sense puts twice its y part at both discs
        _, _, sense, sol, allow, located = min(fits, key=lambda f: f[:2])
        hinv = np.linalg.inv(H)
        coupled_left = min(float(np.abs(hinv @ (u - f[3][0] * (Hp @ np.array([1.0, f[2] * 1j]))
                                               - f[3][1] * line[0] - f[3][2] * line[1])).max())
                           for f in fits)
    except (ValueError, TypeError, np.linalg.LinAlgError):
        return out
    crack_left = _crack_and_one_contact_2x(cfg, res, names, u, H, hinv, a, lat)
    out["residual_2x"] = coupled_left
    if crack_left is not None and crack_left < coupled_left:
        for name in names:                      # the crack's, not a coupling's: plain reading
            for key in ("coupled_net_force_N", "coupled_max_force_N"):
                res.discs[name].orbit.pop(key, None)
        return None
    for j, name in enumerate(names):
        d = res.discs[name]
        n2 = complex(sol[1 + j])
        out["n2"][name] = n2
        d.orbit["coupled_contact_2x_N"] = abs(n2)
        if name not in located:
            continue
        out["located"].append(name)
        _, too_large, below_floor = _pulse_test(
            n2, d, max(nmax[name], 0.0) + out["limit"][name], allow[j])
        if too_large or below_floor:
            out["pulse_ok"] = False
            out["why"][name] = (f"2X contact force {abs(n2):.3g} N beside the coupling's "
                                f"rotating 2X: no pulse of at most {max(nmax[name], 0.0):.3g} N "
                                "mean")
    out["sense"] = "backward" if sense > 0 else "forward"
    return out


def _crack_contact_fit(c2e, H, hinv, u, j: int, mu: float):
    """The discs' 2X ``u`` fitted by least squares as a crack's two loads across one
    element (``c2e``: its 4 x 2 response at 2X) beside a contact's line force N_2 (mu, -1)
    at disc ``j``: (the fitted loads (s_x, s_y, N_2), the pseudo-inverse, the residual
    force map H^-1 (I - A A^+))."""
    col = np.zeros(4, dtype=complex)
    col[2 * j], col[2 * j + 1] = mu, -1.0
    A = np.column_stack([c2e[:, 0], c2e[:, 1], H @ col])
    pinv = np.linalg.pinv(A)
    return pinv @ u, pinv, hinv @ (np.eye(4) - A @ pinv)


def _crack_and_one_contact_2x(cfg, res, names, u, H, hinv, a, lat) -> float | None:
    """The least 2X residual force (largest over the disc DOFs, N) of a crack in one shaft
    element (its two loads, :func:`crack_reading`) beside a contact's line force at one
    disc (mu of that disc's mean lateral / normal force, 0 .. ``LATERAL_LIMIT``), over the
    elements and both discs; None without the crack receptance."""
    crk = getattr(cfg, "crack", None)
    if crk is None:
        return None
    try:
        c2 = np.asarray(crk(res.speed, 2.0 * res.speed), dtype=complex)
        if c2.ndim != 3 or c2.shape[1:] != (4, 2):
            return None
        best = None
        for j in range(len(names)):
            mu = min(max(lat[j] / a[j], 0.0), LATERAL_LIMIT) if a[j] > 0 else 0.0
            for e in range(c2.shape[0]):
                _, _, resid_map = _crack_contact_fit(c2[e], H, hinv, u, j, mu)
                left = float(np.abs(resid_map @ u).max())
                best = left if best is None else min(best, left)
        return best
    except (ValueError, TypeError, np.linalg.LinAlgError):
        return None


class _Statics:
    """The discs' mean positions read as forces at the discs (``_statics``)."""

    def __init__(self, cinv, a, lat, limit, sigma, n, a1):
        self.cinv, self.a, self.lat, self.limit = cinv, a, lat, limit
        self.sigma, self.n, self.a1 = sigma, n, a1


def _statics(cfg, res, names) -> _Statics | None:
    """The discs' mean x and y (from their reference) through the inverse static
    compliance: a = -C^-1 mean(y) (normal, positive away from the convex points) and
    l = C^-1 mean(x) (lateral), with each disc's force limit (as :func:`contact_forces`:
    ``force_threshold``, 5 sigma of the probe noise, the non-whole-period spread), or None
    when a position is missing or the compliance singular. ``names``: the discs read, in
    the window's order (one disc alone: its own direct compliance, the other's force taken
    zero)."""
    moved = np.array([position_change(res.discs[k]) for k in names]) / UM   # (disc, x/y)
    if not np.all(np.isfinite(moved)):
        return None
    idx = [tuple(res.discs).index(k) for k in names]
    try:
        cinv = np.linalg.inv(np.asarray(cfg.compliance, dtype=float)[np.ix_(idx, idx)])
    except (ValueError, TypeError, IndexError, np.linalg.LinAlgError):
        return None
    n = max(res.n_samples, 1)
    a1 = np.array([(res.discs[k].orders["1X"].amplitude_y if "1X" in res.discs[k].orders
                    else 0.0) for k in names]) / UM
    sigma = np.sqrt((cinv ** 2).sum(axis=1)) * cfg.noise_floor / math.sqrt(n)
    spread = np.sqrt(((cinv * (cfg.dc_shift_threshold * a1)) ** 2).sum(axis=1))
    limit = np.maximum(np.maximum(cfg.force_threshold, SIGNIFICANCE * sigma), spread)
    return _Statics(cinv, -cinv @ moved[:, 1], cinv @ moved[:, 0], limit, sigma, n, a1)


def _across_limit(cfg, st: _Statics, w) -> float:
    """The limit of a combination w . a of the discs' static forces (unit w):
    ``force_threshold``, 5 sigma of the probe noise and the non-whole-period spread, both
    through w . C^-1."""
    wc = w @ st.cinv
    s_sigma = float(np.linalg.norm(wc)) * cfg.noise_floor / math.sqrt(st.n)
    return max(cfg.force_threshold, SIGNIFICANCE * s_sigma,
               float(np.sqrt(((wc * cfg.dc_shift_threshold * st.a1) ** 2).sum())))


def _crack_window(cfg, res, need_push: bool):
    """The crack setting's window for a 2X reading: (names, statics, the 2X change u, the
    crack loads' static and 2X shapes c0 (real) / c2, the receptance H at 2X and its
    inverse), or None (no model, no 2X change, a singular H; with ``need_push`` also when
    no disc's normal force is above its limit)."""
    got = _model_window(cfg, res, "crack")
    if got is None or (need_push and not np.any(got[4].a > got[4].limit)):
        return None
    crk, rec, speed, names, st = got
    u = _change_2x(res, names)
    if u is None:
        return None
    try:
        c0 = np.real(np.asarray(crk(speed, 0.0), dtype=complex))
        c2 = np.asarray(crk(speed, 2.0 * speed), dtype=complex)
        H = np.asarray(rec(speed, 2.0 * speed), dtype=complex)
        hinv = np.linalg.inv(H)
        if c0.ndim != 3 or c0.shape[1:] != (4, 2) or c2.shape != c0.shape:
            return None
    except (ValueError, TypeError, np.linalg.LinAlgError):
        return None
    return names, st, u, c0, c2, H, hinv


def crack_reading(cfg, res) -> dict | None:
    """A breathing crack that alone explains the discs' mean positions and 2X
    (``cfg.crack``: the rotor's response to a crack's loads in each shaft element), or
    None (no element does, no significant mean force to explain, or the model, a speed,
    a probe or the 2X vectors missing).

    A crack's force is delta_p(theta) v^T (u + u_s) along the cracked element's tip
    vector v in each plane p (docs/faults.md; the weight's sag u_s breathes it open and
    shut once a turn): whatever its depth, speed or timing, every harmonic of it has that
    one shape per plane, two complex unknowns per harmonic for the four disc DOFs. So
    statically the discs' equivalent forces (a normal, l lateral, as
    :func:`coupled_reading`) are a multiple of one pattern b_e = C^-1 g_e in both planes
    (g_e: the discs' static y per unit crack load; both discs pushed the same way, in the
    element's ratio: (0.09, 0.21) for the middle element of the default rotor), and the
    discs' 2X (less the band's) is H_e(2 Omega) s with s the crack's 2X loads in x and y.
    A contact acts *at* its disc (a force there, no moment): a rub at one disc leaves
    the push w_e . a (w_e perpendicular to b_e) that no crack in element e makes, and a
    contact's 2X at a disc leaves a residual beside the crack's 2X.

    The crack explains the window at element e when (1) |w_e . a| and |w_e . l| are within
    the limit of that combination (:func:`_across_limit`) plus ``MODEL_TOL`` of the
    plane's largest force, and (2) the residual 2X force H^-1 (U_2 - H_e s) at every disc
    DOF, s fitted by least squares, is within 5 sigma of the probe noise through the
    fit's residual map, ``MODEL_TOL`` of the largest 2X force and ``force_threshold``.
    It is only asked when some disc's normal force is above its limit (a position
    symptom to explain). The element with the smallest residual (relative to its
    allowances) is returned."""
    got = _crack_window(cfg, res, need_push=True)
    if got is None:
        return None
    names, st, u, c0, c2, _H, hinv = got
    f2 = hinv @ u
    sigma_u = cfg.noise_floor * math.sqrt(2.0 / st.n)
    model_2x = MODEL_TOL * float(np.abs(f2).max())
    tol_y = MODEL_TOL * float(np.abs(st.a).max())
    tol_x = MODEL_TOL * float(np.abs(st.lat).max())
    best = None
    for e in range(c0.shape[0]):
        b = st.cinv @ c0[e][[1, 3], 1]
        norm = float(np.linalg.norm(b))
        if not (math.isfinite(norm) and norm > 0):
            continue
        w = np.array([-b[1], b[0]]) / norm
        lim = _across_limit(cfg, st, w)
        ry, rx = float(w @ st.a), float(w @ st.lat)
        if abs(ry) > lim + tol_y or abs(rx) > lim + tol_x:
            continue
        hc = c2[e]
        try:
            resid_map = hinv @ (np.eye(4) - hc @ np.linalg.pinv(hc))
        except np.linalg.LinAlgError:
            continue
        r = resid_map @ u
        allow = (SIGNIFICANCE * sigma_u * np.linalg.norm(resid_map, axis=1) + model_2x
                 + cfg.force_threshold)
        if np.any(np.abs(r) > allow):
            continue
        score = max(abs(ry) / (lim + tol_y), abs(rx) / (lim + tol_x),
                    float(np.max(np.abs(r) / allow)))
        if best is None or score < best["score"]:
            best = {"element": e, "score": score, "push": float(b @ st.a) / norm,
                    "drag": float(b @ st.lat) / norm, "across": (ry, rx), "limit": lim,
                    "residual_2x": float(np.abs(r).max()), "force_2x": float(np.abs(f2).max())}
    if best is not None:
        for k in names:
            res.discs[k].orbit["crack_element"] = float(best["element"])
            res.discs[k].orbit["crack_push_N"] = best["push"]
            res.discs[k].orbit["crack_residual_2x_N"] = best["residual_2x"]
    return best


def crack_beside_contact(cfg, res) -> dict | None:
    """A contact at one disc beside a breathing crack whose mean load drags the discs
    against the friction (``cfg.crack``), when the plain reading lost every disc's
    position to the friction test: {"disc", "element", "push", "lateral", "limit", "n2",
    "sag", "residual_2x"} of the best fit, or None (no element and disc fit, the model,
    a speed, a probe or the 2X vectors missing).

    A deep crack's mean load moves both discs in its element's one pattern b_e in both
    planes (:func:`crack_reading`), sideways too: its drag can be against a rub's friction
    at the disc that rubs, and the friction test then takes that disc's push away. A crack
    in element e and a contact at disc j (N, T at j) explain the four mean forces exactly,
    a = b_e s_y + N e_j, l = b_e s_x + T e_j (s from the other disc k: s = a_k / b_k), so
    the statics test the contact alone: its push N above the disc's limit (as
    :func:`contact_forces`) and its lateral force T a friction's
    (:func:`friction_force_ok`, within 5 sigma of the noise plus ``MODEL_TOL`` of N).
    The 2X is what decides: the crack's two loads and the contact's line force
    N_2 (mu, -1) at j (mu = T / N) are three complex unknowns for the four 2X vectors, and
    the fit must leave a residual within :func:`crack_reading`'s allowance, an N_2 that is
    a contact pulse's beside N (:func:`contact_2x`'s bound and floor) and above its
    allowance plus ``force_threshold`` (a contact's 2X is there, not the crack's alone).
    Asked only when no disc has a position symptom and some disc's push was rejected by
    the friction test. The fit with the smallest residual (relative to its allowance)
    is returned."""
    got = _crack_window(cfg, res, need_push=False)
    if got is None:
        return None
    names, st, u, c0, c2, H, hinv = got
    sigma_u = cfg.noise_floor * math.sqrt(2.0 / st.n)
    model_2x = MODEL_TOL * float(np.abs(hinv @ u).max())
    best = None
    for e in range(c0.shape[0]):
        b = st.cinv @ c0[e][[1, 3], 1]
        for j, k in ((0, 1), (1, 0)):
            if not (math.isfinite(b[k]) and abs(b[k]) > 1e-9 * float(np.abs(b).max())):
                continue
            push = float(st.a[j] - b[j] * st.a[k] / b[k])
            lateral = float(st.lat[j] - b[j] * st.lat[k] / b[k])
            noise = SIGNIFICANCE * float(st.sigma[j]) * math.hypot(1.0, b[j] / b[k])
            limit = max(float(st.limit[j]), noise)
            if not (push > limit and friction_force_ok(push, lateral,
                                                       noise + MODEL_TOL * push)):
                continue
            mu = min(max(lateral / push, 0.0), LATERAL_LIMIT)
            try:
                sol, pinv, resid_map = _crack_contact_fit(c2[e], H, hinv, u, j, mu)
            except np.linalg.LinAlgError:
                continue
            r = resid_map @ u
            allow_r = (SIGNIFICANCE * sigma_u * np.linalg.norm(resid_map, axis=1) + model_2x
                       + cfg.force_threshold)
            if np.any(np.abs(r) > allow_r):
                continue
            n2 = complex(sol[2])
            allow = (SIGNIFICANCE * sigma_u * float(np.linalg.norm(pinv[2]))
                     + MODEL_TOL * abs(n2))
            _, too_large, below_floor = _pulse_test(n2, res.discs[names[j]], push + limit,
                                                    allow)
            if too_large or below_floor or abs(n2) <= allow + cfg.force_threshold:
                continue
            score = float(np.max(np.abs(r) / allow_r))
            if best is None or score < best["score"]:
                best = {"disc": names[j], "element": e, "score": score, "push": push,
                        "lateral": lateral, "limit": limit, "n2": n2,
                        "sag": float(st.a[k] / b[k]), "residual_2x": float(np.abs(r).max())}
    if best is not None:
        d = res.discs[best["disc"]]
        d.orbit["beside_crack_push_N"] = best["push"]
        d.orbit["beside_crack_2x_N"] = abs(best["n2"])
        for k in names:
            res.discs[k].orbit["beside_crack_element"] = float(best["element"])
    return best


def contact_2x_beside_crack(cfg, res, forces: dict) -> dict | None:
    """The discs' 2X as a crack's plus the contacts' (``forces``: {disc: (N, limit)}, the
    discs with a mean contact force), when :func:`contact_2x` found it no contact's alone:
    the element, each contact's N_2 and the discs whose N_2 is significant ("located"),
    or None (no element fits, no contact's 2X is significant, or the crack receptance,
    the receptance, a speed or the 2X vectors are missing).

    A rub beside a crack: the discs' 2X (less the band's) is the crack's, H_e(2 Omega) s
    (two complex loads across element e, :func:`crack_reading`), plus each contact's line
    force N_2 (mu, -1) at its disc (mu its mean lateral / normal force, within 0 ..
    ``LATERAL_LIMIT``), fitted by least squares for every element. An element explains it
    when the residual force H^-1 (U_2 - fit) is within the allowance of
    :func:`crack_reading` at every disc DOF (with two contacts the fit is exact), every
    N_2 is a contact pulse's beside its mean force (:func:`contact_2x`'s bound and floor;
    allowance 5 sigma of the noise through the fit and ``MODEL_TOL`` of the largest N_2),
    and at least one N_2 is above that allowance plus ``force_threshold`` (a contact's 2X
    is there, not the crack's alone). The element with the smallest residual is
    returned; then the impact harmonics stay a rub symptom (evaluation on the rig, tuning
    rotors: rubs beside a depth-0.2 crack near its 2X resonance, whose 2X is mostly the
    crack's, broke the plain test and were missed)."""
    crk, rec = getattr(cfg, "crack", None), getattr(cfg, "receptance", None)
    speed, names = res.speed, tuple(res.discs)
    if (crk is None or rec is None or not forces or len(names) != 2
            or not (math.isfinite(speed) and speed > 0)):
        return None
    u = _change_2x(res, names)
    if u is None:
        return None
    try:
        c2 = np.asarray(crk(speed, 2.0 * speed), dtype=complex)
        H = np.asarray(rec(speed, 2.0 * speed), dtype=complex)
        hinv = np.linalg.inv(H)
        if c2.ndim != 3 or c2.shape[1:] != (4, 2):
            return None
    except (ValueError, TypeError, np.linalg.LinAlgError):
        return None
    f2 = hinv @ u
    sigma_u = cfg.noise_floor * math.sqrt(2.0 / max(res.n_samples, 1))
    model_2x = MODEL_TOL * float(np.abs(f2).max())
    contacts = [k for k in names if k in forces]
    lines = []
    for k in contacts:
        j = names.index(k)
        mean = forces[k][0]
        lateral = res.discs[k].orbit.get("mean_lateral_force_N")
        mu = min(max(lateral / mean, 0.0), LATERAL_LIMIT) if (
            lateral is not None and mean > 0 and x_valid(res)) else 0.0
        col = np.zeros(4, dtype=complex)
        col[2 * j], col[2 * j + 1] = mu, -1.0
        lines.append(H @ col)
    best = None
    for e in range(c2.shape[0]):
        A = np.column_stack([c2[e][:, 0], c2[e][:, 1]] + lines)
        try:
            pinv = np.linalg.pinv(A)
        except np.linalg.LinAlgError:
            continue
        sol = pinv @ u
        resid_map = hinv @ (np.eye(4) - A @ pinv)
        r = resid_map @ u
        allow_r = (SIGNIFICANCE * sigma_u * np.linalg.norm(resid_map, axis=1) + model_2x
                   + cfg.force_threshold)
        if np.any(np.abs(r) > allow_r):
            continue
        n2 = sol[2:]
        model = MODEL_TOL * float(np.abs(n2).max())
        ok, located = True, []
        for i, k in enumerate(contacts):
            allow = SIGNIFICANCE * sigma_u * float(np.linalg.norm(pinv[2 + i])) + model
            mean, limit = forces[k]
            _, too_large, below_floor = _pulse_test(complex(n2[i]), res.discs[k],
                                                    mean + limit, allow)
            if too_large or below_floor:
                ok = False
                break
            if abs(n2[i]) > allow + cfg.force_threshold:
                located.append(k)
        if not ok or not located:
            continue
        score = float(np.max(np.abs(r) / allow_r))
        if best is None or score < best["score"]:
            best = {"element": e, "score": score, "located": located,
                    "n2": {k: complex(n2[i]) for i, k in enumerate(contacts)}}
    return best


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
    whole = len(discs) == len(res.discs)
    cracked = crack_reading(cfg, res) if whole else None
    if cracked is not None:     # a crack's loads alone moved the centres and made the 2X
        for per in fam.values():
            per.pop("position", None)
        forces, rejected = {}, set()
        vetoed.append(f"centres and 2X a crack's: the response to a breathing crack's loads "
                      f"in shaft element {cracked['element']} ({cracked['push']:.3g} N "
                      f"along its pattern; left over {cracked['across'][0]:+.2g} N across "
                      f"it, 2X {cracked['residual_2x']:.2g} N of {cracked['force_2x']:.3g} N)")
        if any("impact harmonics" in per for per in fam.values()):
            _veto_impact_harmonics(fam, vetoed, {n: "a crack's 2X" for n in fam})
    coupled = coupled_reading(cfg, res) if whole and cracked is None else None
    uncertain = False
    if coupled is not None:     # a coupling's preload moved the centres: read past it
        for per in fam.values():
            per.pop("position", None)
        forces, rejected = {}, set()
        text = (f"net contact force {coupled['net']:.3g} N (static compliance x mean centre "
                f"positions less a coupling's preload pattern; > {coupled['net_limit']:.2g} N), "
                f"lateral {coupled['net_lateral']:+.3g} N")
        if coupled["net"] > coupled["net_limit"]:
            where = coupled["located"]
            if not where:                    # no disc's 2X says which: the likelier one
                where, uncertain = [max(coupled["nmax"], key=coupled["nmax"].get)], True
            for name in where:
                fam[name]["position"] = (text, strength(coupled["net"], coupled["net_limit"]))
            if not uncertain:
                forces = {name: (coupled["nmax"][name], coupled["limit"][name])
                          for name in where}
        if not coupled["pulse_ok"] and any("impact harmonics" in per for per in fam.values()):
            _veto_impact_harmonics(fam, vetoed, coupled["why"])
    for name in sorted(rejected & set(fam)):   # the model's friction test (in forces) says
        if fam[name].pop("position", None) is not None:   # no contact moved this centre
            d = res.discs[name]
            vetoed.append(f"centre of {name} moved by {d.orbit['mean_contact_force_N']:.3g} N "
                          f"normal, {d.orbit['mean_lateral_force_N']:+.3g} N lateral: "
                          "against a rub's friction, no contact push")
    def no_position_but_harmonics() -> bool:
        # the window's model readings found nothing, and the impact harmonics are there
        return (whole and coupled is None and cracked is None
                and not any("position" in per for per in fam.values())
                and any("impact harmonics" in per for per in fam.values()))

    dragged = None
    if rejected and not forces and no_position_but_harmonics():
        dragged = crack_beside_contact(cfg, res)
    if dragged is not None:    # a contact's push and 2X beside a crack's drag
        name = dragged["disc"]
        fam[name]["position"] = (
            f"contact force at {name} {dragged['push']:.3g} N, lateral "
            f"{dragged['lateral']:+.3g} N, beside a breathing crack's loads in shaft element "
            f"{dragged['element']} (its sag {dragged['sag']:.3g} N drags the centres against "
            f"the friction); a contact's 2X {abs(dragged['n2']):.3g} N there; > "
            f"{dragged['limit']:.2g} N", strength(dragged["push"], dragged["limit"]))
        forces = {name: (dragged["push"], dragged["limit"])}
    for name, (f, limit) in (forces.items() if coupled is None and dragged is None else ()):
        fam[name]["position"] = (f"mean contact force at {name} {f:.3g} N (static compliance "
                                 f"x mean centre positions; > {limit:.2g} N)",
                                 strength(f, limit))
    def pulse_position(name: str, p: dict, why: str) -> tuple:
        # a graze's pulse as the disc's position symptom (both readings of contact_pulses)
        return (f"a contact pulse at {name}: 2X normal force {p['n2']:.3g} N at the orbit's "
                f"top ({p['deg']:+.0f} deg), friction {p['mu']:.2f}, beside a mean push of "
                f"{p['mean']:.3g} N ({why})", strength(p["n2"], 2.0 * p["limit"]))

    if not forces and not rejected and no_position_but_harmonics():
        for name, p in contact_pulses(cfg, res).items():   # a graze: its pulse, not its mean
            fam[name]["position"] = pulse_position(
                name, p, f"below its limit {p['limit']:.2g} N: a graze")
    sound = tuple(discs)
    if (not whole and len(sound) == 1 and not forces and sound[0] not in rejected
            and "position" not in fam[sound[0]] and "impact harmonics" in fam[sound[0]]):
        for name, p in contact_pulses(cfg, res, sound).items():   # the other's probes faulty
            fam[name]["position"] = pulse_position(
                name, p, f"read at {name} alone, the other disc's probes faulty: its forces "
                "taken zero")
    if (coupled is None and dragged is None and forces
            and any("impact harmonics" in per for per in fam.values())):
        ok, why = contact_2x(cfg, res, forces)
        beside = contact_2x_beside_crack(cfg, res, forces) if why else None
        if why and beside is None:     # a disc with a contact force whose 2X is no contact's
            _veto_impact_harmonics(fam, vetoed, why)
        elif not why:                  # a contact's 2X: a second one beside a drag?
            for name, p in dragged_contacts(cfg, res, forces, rejected).items():
                fam[name]["position"] = (
                    f"a contact's 2X at {name}: {p['n2']:.3g} N ({p['deg']:+.0f} deg from the "
                    f"orbit's top, friction {p['mu']:.2f}) beside its push {p['mean']:.3g} N, "
                    f"whose lateral {p['lateral']:+.3g} N is another force's drag",
                    strength(p["mean"], p["limit"]))
                forces[name] = (p["mean"], p["limit"])
        elif beside is not None:       # a contact's 2X beside a crack's: still a symptom
            for name in beside["located"]:
                if "impact harmonics" in fam.get(name, {}):
                    text, st = fam[name]["impact harmonics"]
                    fam[name]["impact harmonics"] = (
                        f"{text}; a contact's 2X {abs(beside['n2'][name]):.3g} N beside a "
                        f"crack's 2X in shaft element {beside['element']}", st)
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
    if cracked is not None and pooled:   # the crack leaves no contact's mean force: no rub
        rub.evidence = [f"not a rub: the crack's loads leave no contact force (only "
                        f"{', '.join(pooled)} left)"] + vetoed
        return rub
    if len(pooled) < need or not anchored:
        if pooled:
            rub.evidence = [f"not a rub: only {', '.join(pooled)} (a rub needs {need} symptom "
                            "families, one of them position or period-n)"] + vetoed
        elif cracked is not None:
            rub.evidence = ["not a rub: no symptom left"] + vetoed
        return rub
    ranked = sorted(pooled.values(), key=lambda e: -e[1])
    rub.suspected = True
    every = sorted((e for per in fam.values() for e in per.values()), key=lambda e: -e[1])
    rub.evidence = [t for t, _ in every]
    rub.confidence = float(np.mean([st for _, st in ranked[:max(need, 1)]]))
    # with the model, the forces locate (a disc lifted or pushed by the other's rub is not
    # rubbing unless its own force says so); without it, the centre shifts do
    located = (list(forces) or [n for n in discs if "position" in fam[n]]
               or (list(coupled["located"]) if coupled is not None else []))
    if uncertain:
        rub.location_certain = False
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
        d.rub_confidence = (rub.confidence * fam[name].get("position", ("", 0.5))[1]
                            if rub.location_certain else 0.5 * rub.confidence)
    return rub
