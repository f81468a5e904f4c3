"""Which keyphasor marks to believe: :class:`MarkGate`.

One bad mark must not decide about every later one. Two rules:

* a mark far ahead of the probe data (more than ``max_lead_s`` after the newest
  probe sample) is an outlier and rejected: marks are stamped inside the block
  they come with, so a real one is never far ahead;
* marks that keep arriving behind the last accepted one (``resync_after`` in a
  row, increasing among themselves) mean the last accepted one was the outlier
  (or the clock went back): the caller resynchronises on them.

Without probe data yet a mark cannot be judged ahead, so the second rule is
what recovers from an outlier accepted then.
"""
from __future__ import annotations

ACCEPT, AHEAD, BEHIND, RESYNC = "accept", "ahead", "behind", "resync"


class MarkGate:
    """Verdict per keyphasor mark: :data:`ACCEPT`, :data:`AHEAD` (reject: outlier),
    :data:`BEHIND` (reject: out of order or repeated) or :data:`RESYNC` (accept it and
    drop what was accepted after it)."""

    def __init__(self, max_lead_s: float = 1.0, resync_after: int = 3):
        self.max_lead_s = float(max_lead_s)
        self.resync_after = int(resync_after)
        self._behind: list[float] = []

    def check(self, tk: float, last_key: float | None, last_sample_t: float | None) -> str:
        if last_sample_t is not None and tk > last_sample_t + self.max_lead_s:
            return AHEAD
        if last_key is not None and tk <= last_key:
            if self._behind and tk <= self._behind[-1]:
                self._behind = []  # not even increasing among themselves: just noise
            self._behind.append(tk)
            if len(self._behind) >= self.resync_after:
                self._behind = []
                return RESYNC
            return BEHIND
        self._behind = []
        return ACCEPT


__all__ = ["ACCEPT", "AHEAD", "BEHIND", "RESYNC", "MarkGate"]
