"""Continuity of a stream of contract messages: gaps in sample blocks and keyphasor marks.

The contract carries no sequence numbers, but two topics have a time base that
says what should come next, read straight from the CDR bytes (no deserialization):

* sample blocks (``probes``, ``contact_forces``: PointCloud2, header stamp = time
  of the block's first sample, ``width`` = samples): the next block starts
  ``width`` sample periods after this one. The sample period is learned as the
  smallest stamp step per sample seen. A later start is a gap of
  ``round(step / period) - width`` samples.
* keyphasor marks (TimeReference, ``time_ref`` = the mark): one per revolution,
  so an interval longer than :data:`MARK_GAP_FACTOR` times the previous one is a
  gap of ``round(interval / previous) - 1`` marks (speed changes by far less per
  revolution). A mark that jumps ahead and is followed by one back in time was an
  outlier, not a gap: it is counted as such and the gap it opened is withdrawn.

One :class:`Continuity` per topic, fed in arrival order (live recorder) or log-time
order (``bag info``). The same code serves both.
"""
from __future__ import annotations

import struct
from dataclasses import dataclass, field

BLOCK_TOPICS = ("probes", "contact_forces")
MARK_TOPICS = ("keyphasor",)
MARK_GAP_FACTOR = 1.5
MAX_LISTED_GAPS = 100  # gaps kept with their times (all are counted)


def _after_frame_id(data, order: str) -> int:
    """Offset just after ``header.frame_id`` (CDR string at offset 12), 4-aligned."""
    (length,) = struct.unpack_from(order + "I", data, 12)
    end = 16 + length
    return end + (-end % 4)


def block_width(data) -> int:
    """``width`` (samples) of PointCloud2 CDR bytes."""
    order = "<" if data[1] & 1 else ">"
    pos = _after_frame_id(data, order)
    return struct.unpack_from(order + "I", data, pos + 4)[0]


def mark_time_ns(data) -> int:
    """``time_ref`` (ns) of TimeReference CDR bytes."""
    order = "<" if data[1] & 1 else ">"
    pos = _after_frame_id(data, order)
    sec, nanosec = struct.unpack_from(order + "iI", data, pos)
    return sec * 1_000_000_000 + nanosec


def _stamp_ns(data) -> int:
    order = "<" if data[1] & 1 else ">"
    sec, nanosec = struct.unpack_from(order + "iI", data, 4)
    return sec * 1_000_000_000 + nanosec


@dataclass
class Gap:
    """Missing data between two messages: times (ns) and how much (samples or marks)."""

    after_ns: int
    before_ns: int
    missing: int


@dataclass
class Continuity:
    """Gap accounting of one topic (``kind``: ``"blocks"`` or ``"marks"``)."""

    kind: str
    count: int = 0
    gap_count: int = 0
    missing: int = 0
    backwards: int = 0      # a message earlier than the one before (replay loop, restart)
    outliers: int = 0       # a mark far ahead of its neighbours (withdrawn as a gap)
    malformed: int = 0
    gaps: list = field(default_factory=list)
    _last: int | None = None
    _width: int = 0
    _period: float | None = None    # ns per sample (blocks) or per revolution (marks)
    _gap_opened_by_last: bool = False

    def add(self, data) -> Gap | None:
        """Account one message (CDR bytes); returns the gap it reveals, if any."""
        try:
            if self.kind == "blocks":
                t, width = _stamp_ns(data), block_width(data)
            else:
                t, width = mark_time_ns(data), 1
        except (struct.error, IndexError):
            self.malformed += 1
            return None
        self.count += 1
        last, self._last = self._last, t
        prev_width, self._width = self._width, width
        opened, self._gap_opened_by_last = self._gap_opened_by_last, False
        if last is None:
            return None
        step = t - last
        if step <= 0:
            if step < 0:
                self.backwards += 1
                if opened and self.kind == "marks":  # the previous mark was an outlier
                    self._withdraw_last_gap()
            return None
        return self._blocks(last, t, step, prev_width) if self.kind == "blocks" \
            else self._marks(last, t, step)

    def _blocks(self, last: int, t: int, step: int, prev_width: int) -> Gap | None:
        per_sample = step / max(prev_width, 1)
        if self._period is None or per_sample < self._period:
            self._period = per_sample
        if step <= (prev_width + 0.5) * self._period:
            return None
        return self._gap(last, t, int(round(step / self._period)) - prev_width)

    def _marks(self, last: int, t: int, step: int) -> Gap | None:
        period, self._period = self._period, step
        if period is None or step <= MARK_GAP_FACTOR * period:
            return None
        missing = int(round(step / period)) - 1
        self._period = step / (missing + 1)  # the revolution time, not the gap
        self._gap_opened_by_last = True
        return self._gap(last, t, missing)

    def _gap(self, last: int, t: int, missing: int) -> Gap | None:
        if missing <= 0:
            return None
        gap = Gap(last, t, missing)
        self.gap_count += 1
        self.missing += missing
        if len(self.gaps) < MAX_LISTED_GAPS:
            self.gaps.append(gap)
        return gap

    def _withdraw_last_gap(self) -> None:
        if self.gaps:
            gap = self.gaps.pop()
            self.gap_count -= 1
            self.missing -= gap.missing
        self.outliers += 1
        self._period = None  # learn the revolution time again from the next interval

    def as_dict(self) -> dict:
        return {"messages": self.count, "gaps": self.gap_count, "missing": self.missing,
                "backwards": self.backwards, "outliers": self.outliers,
                "malformed": self.malformed}

    def describe(self, topic: str, limit: int = 3) -> str:
        """'/rotor/keyphasor: 874 marks, 2 gaps (16 marks missing): after 1.234 s, ...'."""
        unit = "samples" if self.kind == "blocks" else "marks"
        what = "blocks" if self.kind == "blocks" else "marks"
        text = f"{topic}: {self.count} {what}, "
        if not self.gap_count:
            text += "no gap"
        else:
            text += f"{self.gap_count} gap(s) ({self.missing} {unit} missing): " + ", ".join(
                f"{g.after_ns * 1e-9:.4f}..{g.before_ns * 1e-9:.4f} s" for g in self.gaps[:limit])
            if self.gap_count > limit:
                text += ", ..."
        extra = [f"{n} {name}" for name, n in (("backwards", self.backwards),
                                                ("outlier(s)", self.outliers),
                                                ("malformed", self.malformed)) if n]
        return text + (f"; {', '.join(extra)}" if extra else "")


def trackers(topic_keys: dict[str, str]) -> dict[str, Continuity]:
    """{topic name: Continuity} for the names whose contract key has a time base;
    ``topic_keys``: topic name -> contract key."""
    out = {}
    for name, key in topic_keys.items():
        if key in BLOCK_TOPICS:
            out[name] = Continuity("blocks")
        elif key in MARK_TOPICS:
            out[name] = Continuity("marks")
    return out


__all__ = ["BLOCK_TOPICS", "Continuity", "Gap", "MARK_TOPICS", "block_width", "mark_time_ns",
           "trackers"]
