"""Crack (breathing): a 2X (and often 3X) without a coupling's preload, strongest when
the speed is near half the first critical (the 2X resonance); with ``critical_speed``
unknown the 2X alone says less (confidence capped at 0.7). Two routes:

- a forward 2X (common.forward_2x) without a preload: the textbook crack near the 2X
  resonance, where the forward mode amplifies it;
- a sagging shaft: the weight breathes the crack open and shut once a turn, a 2X force
  of fixed (vertical) direction, so the 2X orbit is a line (about half of it backward)
  and the mean stiffness drops, so the centre sags. A 2X above ``harmonic_threshold``
  and outside its baseline acceptance region, with the centre moved away from the
  convex point (significant, at most ``rub.LATERAL_LIMIT`` sideways) but against a
  rub's friction (rub.friction_side false): the 2X and the sag of a crack, not the push
  of a contact. Confidence capped at ``SAG_CONFIDENCE`` (a rub with almost no friction
  would look the same);
- the 1X and the 2X vectors both outside their baseline acceptance regions (the 2X above
  ``harmonic_threshold``) with no rub found on the rotor: the stiffness asymmetry of a
  crack changes the unbalance response as well as adding the 2X (a coupling leaves the
  1X, an unbalance change the 2X); confidence capped at ``VECTOR_CONFIDENCE``;
- a changed 2X (above ``harmonic_threshold``) whirling as a line (common.line_2x) with
  the centre moved significantly in a direction no contact pushes it (sideways by more
  than ``rub.LATERAL_LIMIT`` of the vertical move, or towards the convex point), no rub
  on the rotor and the other disc's probes sound: a force of fixed direction twice a
  turn (the weight breathing the crack) that is no contact's; the mean of the breathing
  stiffness times the 1X response moves the centre in a direction set by the 1X phase
  lag, not only down (evaluation on the rig, tuning rotors: a crack above the critical
  lifted its centre sideways-up and was read as a misalignment's preload, whose 2X
  rotates); confidence capped at ``LINE_CONFIDENCE``;
- a changed 2X (outside its region, above ``harmonic_threshold``) whirling as a line with
  the centre pushed away from the convex point (significant), no rub on the rotor, and a
  2X force that the rotor's receptance says no contact pulse at the top of the orbit makes
  (rub.contact_2x: this disc judged and failed): the breathing crack's 2X, a force at the
  cracked element timed by the shaft angle, beside its sag; confidence capped at
  ``NO_CONTACT_CONFIDENCE`` (evaluation on the rig, tuning rotors at other speeds: such
  cracks read as a light rub before the 2X test, healthy after it);
- with the rotor's crack receptance (``cfg.crack``), the discs' mean positions and 2X
  are the response to a breathing crack's loads in one shaft element (the rub rule's
  ``rub.crack_reading``: the same pattern of push in both planes, the 2X in the span of
  that element's two load shapes, within the model's error and the noise), no rub on the
  rotor: crack at every disc (the crack is the shaft's), confidence ``FIT_CONFIDENCE``
  (evaluation on the rig, tuning rotors: cracks of depth 0.2 and 0.4 whose sag and 2X
  read as a light rub at one or both discs; every one fitted the cracked element, no
  rub did);
- with the crack receptance, the rub rule read a contact at the other disc beside a
  breathing crack's loads whose drag is against the friction (``rub.crack_beside_contact``:
  the crack's sag and drag and the contact's push explain the four mean forces, the
  crack's two 2X loads and the contact's pulse the 2X): crack at this disc, not rubbing,
  confidence ``BESIDE_CONTACT_CONFIDENCE`` (evaluation on the rig, tuning rotors: the
  crack's disc beside such a rub read healthy);
- the crack is the shaft's, not one station's: its breathing force reaches every station,
  so a disc whose 2X changed from its baseline (outside the region, above
  ``harmonic_threshold``) while another disc with sound probes is a crack by one of the
  routes above, no rub on the rotor, is in the same crack (evaluation on the rig, tuning
  rotors: with 0.5 um noise the disc whose sag was too small to tell from the friction
  side was read healthy beside the other disc's crack); confidence ``SHARED_CONFIDENCE``.
"""
from __future__ import annotations

import math

from .common import Finding, finite, forward_2x, line_2x, no_contact_push, other_disc_unseen, \
    position_change, preloaded, strength

SAG_CONFIDENCE = 0.7
VECTOR_CONFIDENCE = 0.6
LINE_CONFIDENCE = 0.6
SHARED_CONFIDENCE = 0.5
NO_CONTACT_CONFIDENCE = 0.6
FIT_CONFIDENCE = 0.8
BESIDE_CONTACT_CONFIDENCE = 0.6


def assess(cfg, d, res) -> Finding | None:
    return own(cfg, d, res) or shared(cfg, d, res)


def shared(cfg, d, res) -> Finding | None:
    """The last route of the module docstring: another disc's crack, a changed 2X here."""
    b = d.baseline
    if res.rub.suspected or not (b and b.get("outside_2x") and finite(d.ratio_2x)
                                 and d.ratio_2x > cfg.harmonic_threshold):
        return None
    others = [o.disc for o in res.discs.values() if o is not d
              and all(c.ok for c in o.probes.values()) and own(cfg, o, res) is not None]
    if not others:
        return None
    ev = [f"the shaft's crack (found at {', '.join(others)}): here the 2X {d.ratio_2x:.3g} of "
          f"1X changed from the baseline ({b['change_2x']})"]
    return Finding("crack", SHARED_CONFIDENCE, ev)


def own(cfg, d, res) -> Finding | None:
    """The disc's own crack signature (every route of the module docstring but the last)."""
    found = fitted(d, res) or beside_contact(d, res)
    if found is not None:
        return found
    if not forward_2x(cfg, d):
        return (sag(cfg, d, res) or vector_change(cfg, d, res) or moved_line(cfg, d, res)
                or no_contact_2x(cfg, d, res))
    if preloaded(cfg, d)[0]:
        return None                                   # preloaded: misalignment.py
    ev = [f"forward 2X {d.ratio_2x:.3g} of 1X without a preload"]
    conf = strength(d.ratio_2x, cfg.forward_2x_threshold)
    if math.isfinite(d.ratio_3x) and d.ratio_3x > cfg.forward_2x_threshold / 5:
        ev.append(f"3X {d.ratio_3x:.3g} of 1X")
    if cfg.critical_speed > 0 and math.isfinite(res.speed):
        r = res.speed / cfg.critical_speed
        if 0.4 <= r <= 0.6:
            ev.append(f"at {r:.2f} of the critical speed: the 2X resonance of a crack")
            return Finding("crack", min(1.0, conf + 0.2), ev)
        conf = min(conf, 0.7)
    else:
        conf = min(conf, 0.7)
    return Finding("crack", conf, ev)


def sag(cfg, d, res=None) -> Finding | None:
    """The second route of the module docstring: a changed 2X with a sag, no rub found on
    the rotor (a rub at one disc moves the other through the cross compliance, sideways
    too, so that disc's centre says nothing of friction)."""
    from .rub import LATERAL_LIMIT, friction_side
    b = d.baseline
    if res is not None and res.rub.suspected:
        return None
    if not (b and b.get("outside_2x") and finite(d.ratio_2x)
            and d.ratio_2x > cfg.harmonic_threshold):
        return None
    dx, dy = position_change(d)
    if not (finite(dx, dy) and dy < -d.centre_noise_um and abs(dx) <= LATERAL_LIMIT * abs(dy)
            and not friction_side(d)):
        return None
    ev = [f"2X {d.ratio_2x:.3g} of 1X changed from the baseline ({b['change_2x']}; backward "
          f"share {d.reverse_fraction:.2f})",
          f"centre sagged {dy:.3g} um, sideways {dx:+.3g} um: against a rub's friction"]
    return Finding("crack", min(SAG_CONFIDENCE, strength(d.ratio_2x, cfg.harmonic_threshold)),
                   ev)


def vector_change(cfg, d, res) -> Finding | None:
    """The third route of the module docstring: the 1X and the 2X changed together."""
    b = d.baseline
    if res.rub.suspected or not (b and b.get("outside_1x") and b.get("outside_2x")
                                 and finite(d.ratio_2x) and d.ratio_2x > cfg.harmonic_threshold):
        return None
    ev = [f"1X and 2X vectors changed from the baseline: 1X {b['change_1x']}; 2X "
          f"{b['change_2x']}",
          f"2X {d.ratio_2x:.3g} of 1X (backward share {d.reverse_fraction:.2f})"]
    return Finding("crack", min(VECTOR_CONFIDENCE, strength(d.ratio_2x, cfg.harmonic_threshold)),
                   ev)


def moved_line(cfg, d, res) -> Finding | None:
    """The fourth route of the module docstring: a line 2X with a move no contact makes."""
    b = d.baseline
    if res.rub.suspected or other_disc_unseen(d, res) or not (
            b and b.get("outside_2x") and finite(d.ratio_2x)
            and d.ratio_2x > cfg.harmonic_threshold and line_2x(cfg, d)):
        return None
    dx, dy = position_change(d)
    if not (finite(dx, dy) and math.hypot(dx, dy) > d.centre_noise_um
            and no_contact_push(dx, dy)):
        return None
    ev = [f"2X {d.ratio_2x:.3g} of 1X changed from the baseline ({b['change_2x']}), whirling "
          f"as a line (backward share {d.reverse_fraction:.2f}): a force of fixed direction",
          f"orbit centre moved {math.hypot(dx, dy):.3g} um towards "
          f"{math.degrees(math.atan2(dy, dx)):.0f} deg (no contact pushes it that way)"]
    return Finding("crack", min(LINE_CONFIDENCE, strength(d.ratio_2x, cfg.harmonic_threshold)),
                   ev)


def no_contact_2x(cfg, d, res) -> Finding | None:
    """The route of the module docstring before the last: a line 2X beside a sag that the
    receptance says is no contact's."""
    b = d.baseline
    if res.rub.suspected or d.orbit.get("contact_2x_ok") != 0.0 or not (
            b and b.get("outside_2x") and finite(d.ratio_2x)
            and d.ratio_2x > cfg.harmonic_threshold and line_2x(cfg, d)):
        return None
    dx, dy = position_change(d)
    if not (finite(dx, dy) and dy < -d.centre_noise_um):
        return None
    ev = [f"2X {d.ratio_2x:.3g} of 1X changed from the baseline ({b['change_2x']}), whirling "
          f"as a line (backward share {d.reverse_fraction:.2f}), and no contact's: its 2X "
          f"force {d.orbit.get('contact_2x_N', math.nan):.3g} N at "
          f"{d.orbit.get('contact_2x_deg', math.nan):+.0f} deg from the orbit's top",
          f"centre sagged {dy:.3g} um, sideways {dx:+.3g} um"]
    return Finding("crack", min(NO_CONTACT_CONFIDENCE,
                                strength(d.ratio_2x, cfg.harmonic_threshold)), ev)


def fitted(d, res) -> Finding | None:
    """The crack-receptance route of the module docstring: the rub rule found the discs'
    mean positions and 2X to be a crack's (it leaves its figures in the orbit)."""
    element = d.orbit.get("crack_element")
    if element is None or res.rub.suspected:
        return None
    return Finding("crack", FIT_CONFIDENCE, [
        f"orbit centres and 2X of both discs are the response to a breathing crack's loads "
        f"in shaft element {int(element)} ({d.orbit.get('crack_push_N', math.nan):.3g} N "
        f"along its pattern, 2X left over {d.orbit.get('crack_residual_2x_N', math.nan):.2g}"
        " N): the weight breathing a crack, not a contact"])


def beside_contact(d, res) -> Finding | None:
    """The crack-beside-a-contact route of the module docstring: the rub rule read the
    rub at the other disc beside a breathing crack's loads (``rub.crack_beside_contact``:
    the crack's sag and drag and its 2X fitted with the contact's); this disc, not
    rubbing, is in that crack."""
    element = d.orbit.get("beside_crack_element")
    if element is None or d.rub or not res.rub.suspected:
        return None
    return Finding("crack", BESIDE_CONTACT_CONFIDENCE, [
        f"a breathing crack's loads in shaft element {int(element)} beside the contact at "
        f"{', '.join(res.rub.discs)} explain the centres and the 2X of both discs (its drag "
        "against the rub's friction)"])
