"""Persistence: a disc's verdict changes only when the new class has been the class of
``persistence_windows`` consecutive evaluations of new data (an alarm delay, both ways,
so one odd window neither raises nor clears an alarm). The first verdict after start-up
is "healthy" at once if the first window is; any fault needs the k windows. Windows
that all disagree with the verdict but not with one another (a growing whirl: healthy,
then instability, then its rub) change it too after k of them: to the class most of the
last k had (ties: the latest), so a changing fault does not leave an alarm unraised.

A window whose class is one of :data:`IMMEDIATE` (a transducer fault: the disc's data
cannot be trusted) becomes the verdict at once, as a monitoring system's channel "not
OK" state does (it suppresses the machine alarms of that channel from the sample that
failed the check); leaving it needs the k windows as any other change (evaluation on
the rig, tuning rotors: spikes and dropouts that first came in the last evaluations of
a record were found in the window but left the disc's earlier verdict, healthy or rub,
standing).
"""
from __future__ import annotations

from dataclasses import dataclass, field

#: window classes that become the verdict without waiting for k windows
IMMEDIATE = ("transducer fault",)


@dataclass
class _DiscState:
    verdict: str = "unknown"
    confidence: float = 0.0
    evidence: tuple = ()
    candidate: str = ""
    count: int = 0
    recent: list = field(default_factory=list)   # classes of the windows unlike the verdict


def _majority(classes: list) -> str:
    """The class most of ``classes`` are; ties: the latest of them."""
    counts = {c: classes.count(c) for c in classes}
    top = max(counts.values())
    return next(c for c in reversed(classes) if counts[c] == top)


class VerdictFilter:
    """Per-disc persistence of the window classes."""

    def __init__(self) -> None:
        self._state: dict[str, _DiscState] = {}

    def update(self, d, k: int) -> None:
        """Fold this window's class of disc ``d`` (``d.fault``, ``d.findings``) into its
        state and set ``d.verdict``, ``verdict_confidence``, ``verdict_evidence``,
        ``pending``. A window whose class is "unknown" (no analysis) changes nothing."""
        st = self._state.setdefault(d.disc, _DiscState())
        finding = d.findings[0] if d.findings else None
        if d.fault != "unknown":
            if d.fault == st.verdict:
                st.candidate, st.count, st.recent = "", 0, []
                if finding is not None:
                    st.confidence, st.evidence = finding.confidence, tuple(finding.evidence)
            else:
                st.count = st.count + 1 if d.fault == st.candidate else 1
                st.candidate = d.fault
                st.recent = (st.recent + [d.fault])[-k:]
                first_healthy = st.verdict == "unknown" and d.fault == "healthy"
                mixed = len(st.recent) >= k and d.fault == _majority(st.recent)
                if st.count >= k or first_healthy or mixed or d.fault in IMMEDIATE:
                    st.verdict, st.candidate, st.count, st.recent = d.fault, "", 0, []
                    st.confidence = finding.confidence if finding else 1.0
                    st.evidence = tuple(finding.evidence) if finding else ()
        d.verdict = st.verdict
        d.verdict_confidence = st.confidence if st.verdict != "healthy" else 0.0
        d.verdict_evidence = list(st.evidence) if st.verdict != "healthy" else []
        d.pending = f"{st.candidate}? {st.count}/{k}" if st.candidate else ""

    def peek(self, d) -> None:
        """Set the verdict fields of ``d`` from the state without folding a window in (a
        re-published result, or a window that could not be analysed)."""
        st = self._state.get(d.disc, _DiscState())
        d.verdict = st.verdict
        d.verdict_confidence = st.confidence if st.verdict != "healthy" else 0.0
        d.verdict_evidence = list(st.evidence) if st.verdict != "healthy" else []
        d.pending = ""

    def reset(self) -> None:
        self._state.clear()
