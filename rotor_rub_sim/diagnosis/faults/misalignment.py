"""Misalignment: a forward 2X together with a preload (the orbit centre moved from its
reference in any direction, or a flattened 1X orbit: backward over forward 1X large).
Without the preload the same 2X is a crack's (crack.py). A preload alone (the centre
moved from the baseline, significant) with the 1X inside its baseline acceptance region
is a misalignment too: a coupling's static load moves the journal without changing the
unbalance response (evaluation on the rig: its misalignment gives a preload and a small,
mostly backward 2X, so the forward-2X route alone never saw it); confidence capped at
``PRELOAD_ONLY_CONFIDENCE``. A changed 2X (outside its baseline acceptance region, at
any level: that region already ignores amplitudes below 5 sigma of the noise, and
``harmonic_threshold`` is the level of a rub's impacts, not of a coupling's 2X) with a
centre moved by less than that (but
significantly, against its noise) is a misalignment too when the move is one no contact
makes (sideways of the convex point's direction by more than ``rub.LATERAL_LIMIT``, or
towards the point), the 1X inside its baseline acceptance region (a coupling's forces are
static and 2X; a crack changes the 1X too, crack.py), no rub is found on the rotor and
every probe of the other disc is sound (a rub there, unseen behind a faulty probe, would
lift this disc and add a 2X: found on the report rotors of the rig evaluation, where it
gave healthy discs beside a faulty probe a misalignment verdict), and the 2X whirl
rotates (:func:`line_2x` false: a coupling's reaction turns with the shaft; a 2X whirling
as a line is a force of fixed direction, a crack's under the weight, crack.py): the
coupling's preload and its 2X (the rig's misalignment, as ROSS's, whirls its 2X
backward); confidence capped at ``SMALL_PRELOAD_CONFIDENCE``. With the rotor's coupling
model, the discs' mean positions in the coupling's own pattern (``rub.coupled_reading``:
one disc's equivalent force pulling towards its convex point or dragging against the
friction while the other's pushes or drags the other way, beyond their limits, which no
contact and no crack's sag makes) are a misalignment at a disc not located as rubbing,
with a rub on the rotor or without; confidence capped at ``COUPLED_CONFIDENCE``."""
from __future__ import annotations

import math

from .common import Finding, finite, forward_2x, line_2x, no_contact_push, other_disc_unseen, \
    position_change, preloaded, strength


PRELOAD_ONLY_CONFIDENCE = 0.8
SMALL_PRELOAD_CONFIDENCE = 0.7
COUPLED_CONFIDENCE = 0.7


def assess(cfg, d, res) -> Finding | None:
    preload, dist, shift = preloaded(cfg, d)
    dx, dy = position_change(d)
    flat = math.isfinite(d.ellipticity_1x) and d.ellipticity_1x > cfg.ellipticity_threshold
    two_x = forward_2x(cfg, d)
    steady_1x = bool(d.baseline) and not d.baseline.get("outside_1x")
    if not ((two_x and (preload or flat)) or (preload and steady_1x)):
        return coupled(d) or small_preload(cfg, d, res)
    if two_x:
        ev = [f"forward 2X {d.ratio_2x:.3g} of 1X (backward share {d.reverse_fraction:.2f})"]
        conf = strength(d.ratio_2x, cfg.forward_2x_threshold)
    else:
        ev = ["1X inside its baseline acceptance region"]
        conf = min(PRELOAD_ONLY_CONFIDENCE, strength(shift, cfg.preload_threshold))
    if preload:
        ev.append(f"orbit centre moved {dist:.3g} um ({shift:.2g} of 1X, "
                  f"towards {math.degrees(math.atan2(dy, dx)):.0f} deg): a preload")
        conf = max(conf, strength(shift, cfg.preload_threshold)) if two_x else conf
    if flat:
        ev.append(f"flattened 1X orbit (backward/forward {d.ellipticity_1x:.2f})")
    return Finding("misalignment", conf, ev)


def small_preload(cfg, d, res) -> Finding | None:
    """The last route of the module docstring: a changed 2X with a small preload."""
    b = d.baseline
    if res.rub.suspected or other_disc_unseen(d, res) or not (
            b and b.get("outside_2x") and not b.get("outside_1x")
            and finite(d.ratio_2x) and d.ratio_2x > 0):
        return None
    dx, dy = position_change(d)
    dist = math.hypot(dx, dy) if finite(dx, dy) else math.nan
    if not (finite(dist) and dist > d.centre_noise_um):
        return None
    if not no_contact_push(dx, dy):
        return None                      # along a contact's push: a rub's or a crack's sag
    if line_2x(cfg, d):
        return None                      # a fixed-direction 2X force: a crack's (crack.py)
    ev = [f"2X {d.ratio_2x:.3g} of 1X changed from the baseline ({b['change_2x']}; backward "
          f"share {d.reverse_fraction:.2f}: a rotating 2X)",
          f"orbit centre moved {dist:.3g} um towards {math.degrees(math.atan2(dy, dx)):.0f} deg "
          "(no contact pushes it that way): a preload"]
    return Finding("misalignment", min(SMALL_PRELOAD_CONFIDENCE,
                                       strength(d.ratio_2x, cfg.harmonic_threshold)), ev)


def coupled(d) -> Finding | None:
    """The coupling route of the module docstring: the rub rule's coupled reading found the
    coupling's pattern in the discs' mean positions (it leaves its figures in the orbit)."""
    net = d.orbit.get("coupled_net_force_N")
    if net is None or d.rub:
        return None
    return Finding("misalignment", COUPLED_CONFIDENCE, [
        "orbit centres of both discs moved in the coupling's pattern (one pulled towards its "
        "convex point or dragged against the friction, the other pushed the other way): a "
        f"coupling's preload (net contact force beside it {net:.3g} N)"])
