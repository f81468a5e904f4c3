"""Unbalance (change): the 1X vector outside its baseline acceptance region while the
2X stays inside its own and the orbit centre has not moved. Needs a baseline of the
speed band: residual unbalance is always there, only its change is a finding."""
from __future__ import annotations

from .common import Finding, strength


def assess(cfg, d, res) -> Finding | None:
    b = d.baseline
    if not b or not b.get("outside_1x"):
        return None
    if b.get("outside_2x") or b.get("moved"):
        return None
    ev = [f"1X vector changed from the baseline: {b['change_1x']}"]
    return Finding("unbalance", strength(b["excess_1x"], 1.0), ev)
