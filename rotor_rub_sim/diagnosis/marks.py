"""Which keyphasor marks to believe: :class:`MarkGate`.

One bad mark must not decide about every later one. A mark stamped far ahead
(+1000 s) used to become the reference every later real mark was compared with,
so all of them were rejected as out of order for good. Rule: marks that keep
arriving behind the last accepted one (``resync_after`` in a row, increasing among
themselves, none a repeat of a mark already held) mean that the last accepted one
was the outlier, or the clock went back: the caller resynchronises on them.

A repeated mark (a late duplicate block) never counts towards a resync. No
threshold on how far a mark may lead the probe data is used: both are simulated
time, and the simulator may run 1000 times faster than real time, so a small wall
lag between the two streams is any number of simulated seconds.
"""
from __future__ import annotations

ACCEPT, BEHIND, RESYNC = "accept", "behind", "resync"


class MarkGate:
    """Verdict per keyphasor mark: :data:`ACCEPT`, :data:`BEHIND` (reject: out of order
    or repeated) or :data:`RESYNC` (the last accepted mark was wrong: restart on this one)."""

    def __init__(self, resync_after: int = 3):
        self.resync_after = int(resync_after)
        self._behind: list[float] = []

    def check(self, tk: float, last_key: float | None, repeated: bool = False) -> str:
        if last_key is not None and tk <= last_key:
            if repeated:
                return BEHIND
            if self._behind and tk <= self._behind[-1]:
                self._behind = []  # not even increasing among themselves: just noise
            self._behind.append(tk)
            if len(self._behind) >= self.resync_after:
                self._behind = []
                return RESYNC
            return BEHIND
        self._behind = []
        return ACCEPT


__all__ = ["ACCEPT", "BEHIND", "RESYNC", "MarkGate"]
