"""Fluid-induced instability (oil whirl / whip): a forward sub-synchronous whirl line at
0.35-0.52X that is not the exact 1/2X of a period-2 motion, above ``subsync_threshold``
of 1X, forward at least twice its backward; or, nearly circular (forward at least
``CIRCULAR`` times its backward: the whirl of a destabilised forward mode, where a
rub's one-sided contact excites both directions), above ``ONSET_FRACTION`` of that
threshold (the whirl at its onset, still growing: evaluation on the rig, a whirl
just past its onset stayed under 0.05 of 1X for the whole record)."""
from __future__ import annotations

from .common import Finding, strength

CIRCULAR = 10.0
ONSET_FRACTION = 0.4


def assess(cfg, d, res) -> Finding | None:
    line = whirl_line(cfg, d)
    if line is None:
        return None
    f1 = d.whirl["1X"][0]
    ratio = line["forward"] / f1
    ev = [f"forward sub-synchronous whirl at {line['order']:.3f}X, {line['forward']:.3g} um "
          f"({ratio:.2g} of 1X; backward {line['backward']:.3g} um)"]
    return Finding("fluid-induced instability",
                   strength(ratio, ONSET_FRACTION * cfg.subsync_threshold), ev)


def whirl_line(cfg, d) -> dict | None:
    """The disc's sub-synchronous line if it qualifies as a forward fluid whirl."""
    line = d.subsync
    if not line or not d.whirl:
        return None
    f1 = d.whirl["1X"][0]
    fwd, bwd = line["forward"], line["backward"]
    if not f1 > 0:
        return None
    if fwd >= 2 * bwd and fwd > cfg.subsync_threshold * f1:
        return line
    if fwd >= CIRCULAR * bwd and fwd > ONSET_FRACTION * cfg.subsync_threshold * f1:
        return line
    return None
