"""Unbalance (change): the 1X vector outside its baseline acceptance region while the
2X stays inside its own and the orbit centre has not moved. Needs a baseline of the
speed band: residual unbalance is always there, only its change is a finding. A 2X
below ``harmonic_threshold`` of 1X is no part of the orbit: its change (a numerical or
noise-level 2X scaling with the 1X) says nothing (evaluation on the rig: an unbalance
step on table1 was missed because such a 2X "changed").

An unbalance change is the rotor's, not one station's: a mass moved at one disc changes
the 1X at every station through the shaft (its influence coefficients), less at the
other disc. A disc whose 1X moved by at least ``SHARED_EXCESS`` of its acceptance region
(but stayed inside it), with its 2X and centre unchanged as above, while another disc
with sound probes shows the unbalance change itself and no rub is found on the rotor,
is in the same change (evaluation on the rig, tuning rotors: at 700 rad/s the disc away
from the step moved 0.77-0.89 of its region and was read healthy); confidence
``SHARED_CONFIDENCE``."""
from __future__ import annotations

from .common import Finding, finite, strength

#: a 1X change of at least this share of the acceptance region joins another disc's
SHARED_EXCESS = 0.5
SHARED_CONFIDENCE = 0.5


def assess(cfg, d, res) -> Finding | None:
    return changed(cfg, d) or shared(cfg, d, res)


def _steady_rest(cfg, d) -> bool:
    """The 2X (above ``harmonic_threshold``) inside its region and the centre not moved."""
    b = d.baseline
    two_x = b.get("outside_2x") and finite(d.ratio_2x) and d.ratio_2x > cfg.harmonic_threshold
    return not (two_x or b.get("moved"))


def changed(cfg, d) -> Finding | None:
    """The disc's own 1X change (the first paragraph of the module docstring)."""
    b = d.baseline
    if not b or not b.get("outside_1x") or not _steady_rest(cfg, d):
        return None
    ev = [f"1X vector changed from the baseline: {b['change_1x']}"]
    return Finding("unbalance", strength(b["excess_1x"], 1.0), ev)


def shared(cfg, d, res) -> Finding | None:
    """The second paragraph of the module docstring: another disc's unbalance change,
    seen here as a smaller 1X change."""
    b = d.baseline
    if (res.rub.suspected or not b or b.get("outside_1x")
            or not b.get("excess_1x", 0.0) >= SHARED_EXCESS or not _steady_rest(cfg, d)):
        return None
    others = [o.disc for o in res.discs.values() if o is not d
              and all(c.ok for c in o.probes.values()) and changed(cfg, o) is not None]
    if not others:
        return None
    ev = [f"the rotor's unbalance changed (1X outside its region at {', '.join(others)}); "
          f"here the 1X moved {b['excess_1x']:.2f} of its acceptance region ({b['change_1x']})"]
    return Finding("unbalance", SHARED_CONFIDENCE, ev)
