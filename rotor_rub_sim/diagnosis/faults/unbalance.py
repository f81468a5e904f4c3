"""Unbalance (change): the 1X vector outside its baseline acceptance region while the
2X stays inside its own and the orbit centre has not moved. Needs a baseline of the
speed band: residual unbalance is always there, only its change is a finding. A 2X
below ``harmonic_threshold`` of 1X is no part of the orbit: its change (a numerical or
noise-level 2X scaling with the 1X) says nothing (evaluation on the rig: an unbalance
step on table1 was missed because such a 2X "changed")."""
from __future__ import annotations

from .common import Finding, finite, strength


def assess(cfg, d, res) -> Finding | None:
    b = d.baseline
    if not b or not b.get("outside_1x"):
        return None
    two_x = b.get("outside_2x") and finite(d.ratio_2x) and d.ratio_2x > cfg.harmonic_threshold
    if two_x or b.get("moved"):
        return None
    ev = [f"1X vector changed from the baseline: {b['change_1x']}"]
    return Finding("unbalance", strength(b["excess_1x"], 1.0), ev)
