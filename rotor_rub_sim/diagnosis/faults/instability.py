"""Fluid-induced instability (oil whirl / whip): a forward sub-synchronous whirl line at
0.35-0.52X that is not the exact 1/2X of a period-2 motion, above ``subsync_threshold``
of 1X, forward at least twice its backward."""
from __future__ import annotations

from .common import Finding, strength


def assess(cfg, d, res) -> Finding | None:
    line = whirl_line(cfg, d)
    if line is None:
        return None
    f1 = d.whirl["1X"][0]
    ratio = line["forward"] / f1
    ev = [f"forward sub-synchronous whirl at {line['order']:.3f}X, {line['forward']:.3g} um "
          f"({ratio:.2g} of 1X; backward {line['backward']:.3g} um)"]
    return Finding("fluid-induced instability", strength(ratio, cfg.subsync_threshold), ev)


def whirl_line(cfg, d) -> dict | None:
    """The disc's sub-synchronous line if it qualifies as a forward fluid whirl."""
    line = d.subsync
    if not line or not d.whirl:
        return None
    f1 = d.whirl["1X"][0]
    if not (f1 > 0 and line["forward"] >= 2 * line["backward"]
            and line["forward"] > cfg.subsync_threshold * f1):
        return None
    return line
