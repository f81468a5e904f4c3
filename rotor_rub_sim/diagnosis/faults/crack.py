"""Crack (breathing): a forward 2X (and often 3X) without a preload, strongest when the
speed is near half the first critical (the 2X resonance); with ``critical_speed`` unknown
the 2X alone says less (confidence capped at 0.7)."""
from __future__ import annotations

import math

from .common import Finding, forward_2x, preloaded, strength


def assess(cfg, d, res) -> Finding | None:
    if not forward_2x(cfg, d):
        return None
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
