"""Misalignment: a forward 2X together with a preload (the orbit centre moved from its
reference in any direction, or a flattened 1X orbit: backward over forward 1X large).
Without the preload the same 2X is a crack's (crack.py). A preload alone (the centre
moved from the baseline, significant) with the 1X inside its baseline acceptance region
is a misalignment too: a coupling's static load moves the journal without changing the
unbalance response (evaluation on the rig: its misalignment gives a preload and a small,
mostly backward 2X, so the forward-2X route alone never saw it); confidence capped at
``PRELOAD_ONLY_CONFIDENCE``."""
from __future__ import annotations

import math

from .common import Finding, forward_2x, position_change, preloaded, strength


PRELOAD_ONLY_CONFIDENCE = 0.8


def assess(cfg, d, res) -> Finding | None:
    preload, dist, shift = preloaded(cfg, d)
    dx, dy = position_change(d)
    flat = math.isfinite(d.ellipticity_1x) and d.ellipticity_1x > cfg.ellipticity_threshold
    two_x = forward_2x(cfg, d)
    steady_1x = bool(d.baseline) and not d.baseline.get("outside_1x")
    if not ((two_x and (preload or flat)) or (preload and steady_1x)):
        return None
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
