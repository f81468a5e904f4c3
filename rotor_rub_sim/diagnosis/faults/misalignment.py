"""Misalignment: a forward 2X together with a preload (the orbit centre moved from its
reference in any direction, or a flattened 1X orbit: backward over forward 1X large).
Without the preload the same 2X is a crack's (crack.py)."""
from __future__ import annotations

import math

from .common import Finding, forward_2x, position_change, preloaded, strength


def assess(cfg, d, res) -> Finding | None:
    if not forward_2x(cfg, d):
        return None
    preload, dist, shift = preloaded(cfg, d)
    dx, dy = position_change(d)
    flat = math.isfinite(d.ellipticity_1x) and d.ellipticity_1x > cfg.ellipticity_threshold
    if not (preload or flat):
        return None
    ev = [f"forward 2X {d.ratio_2x:.3g} of 1X (backward share {d.reverse_fraction:.2f})"]
    conf = strength(d.ratio_2x, cfg.forward_2x_threshold)
    if preload:
        ev.append(f"orbit centre moved {dist:.3g} um ({shift:.2g} of 1X, "
                  f"towards {math.degrees(math.atan2(dy, dx)):.0f} deg): a preload")
        conf = max(conf, strength(shift, cfg.preload_threshold))
    if flat:
        ev.append(f"flattened 1X orbit (backward/forward {d.ellipticity_1x:.2f})")
    return Finding("misalignment", conf, ev)
