"""The decision of one window, from the features of both discs (docs/diagnosis.md,
"Fault classes"): the transducer verdict on any disc with a faulty probe, the rotor-level
rub (faults/rub.py) and the other machine classes per disc (one module each in
faults/), the class of the window per disc; then, after the persistence filter of the
engine, each disc's level and message.
"""
from __future__ import annotations

from .faults import MACHINE_CLASSES, Finding
from .faults import rub as rub_rule
from .results import LEVEL_ERROR, LEVEL_OK, LEVEL_WARN, DiagnosisResult, RubDiagnosis
from .config import DiagnosisConfig

#: level of a confirmed verdict
CLASS_LEVEL = {"healthy": LEVEL_OK, "unbalance": LEVEL_WARN, "rub": LEVEL_ERROR,
               "misalignment": LEVEL_WARN, "crack": LEVEL_ERROR,
               "fluid-induced instability": LEVEL_ERROR, "transducer fault": LEVEL_WARN,
               "unknown": LEVEL_WARN}


def decide(cfg: DiagnosisConfig, res: DiagnosisResult) -> None:
    """Findings and the class of this window (``fault``) for every disc; ``res.rub`` the
    rotor-level rub of this window."""
    valid = {name: all(c.ok for c in d.probes.values()) for name, d in res.discs.items()}
    res.rub = rub_rule.assess(cfg, res, valid)
    for name, d in res.discs.items():
        if not valid[name]:
            bad = [c for c in d.probes.values() if not c.ok]
            d.findings = [Finding("transducer fault", 1.0, [c.text() for c in bad])]
            d.fault = "transducer fault"
            continue
        found = [f for f in (m.assess(cfg, d, res) for m in MACHINE_CLASSES) if f is not None]
        found.sort(key=lambda f: -f.confidence)
        if d.rub:                  # the most urgent: first whatever else is found
            found.insert(0, Finding("rub", d.rub_confidence, list(d.rub_evidence),
                                    res.rub.location_certain))
        d.findings = found
        d.fault = found[0].cls if found else "healthy"


def confirmed_rub(res: DiagnosisResult, window_rub: RubDiagnosis) -> RubDiagnosis:
    """The rotor-level rub of the confirmed verdicts (persistence applied): the discs
    whose verdict is rub; confidence, evidence and location certainty from this window
    when it is a rub window too, else from the verdicts. No confirmed rub: not
    suspected, with this window's "not a rub: only ..." note if there is one."""
    discs = tuple(n for n, d in res.discs.items() if d.verdict == "rub")
    if not discs:
        return RubDiagnosis(evidence=[] if window_rub.suspected else list(window_rub.evidence))
    if window_rub.suspected:
        return RubDiagnosis(True, discs, window_rub.confidence, list(window_rub.evidence),
                            window_rub.location_certain)
    return RubDiagnosis(True, discs, max(res.discs[n].verdict_confidence for n in discs),
                        [e for n in discs for e in res.discs[n].verdict_evidence], True)


def levels(res: DiagnosisResult) -> None:
    """Each disc's level (OK / WARN / ERROR) and message from its confirmed verdict and
    the window's health."""
    rub = res.rub
    for name, d in res.discs.items():
        m1 = d.orders.get("1X")
        amp = f"1X {m1.amplitude_y:.3g} um" if m1 else ""
        tail = f"{d.motion.label}, {amp}"
        if d.verdict == "rub":
            where = "" if rub.location_certain else " (location uncertain)"
            d.level = LEVEL_ERROR if rub.location_certain else LEVEL_WARN
            d.message = f"rub at {name}{where}, confidence {d.verdict_confidence:.2f}: {tail}"
        elif d.verdict not in ("healthy", "unknown"):
            d.level = CLASS_LEVEL[d.verdict]
            first = d.verdict_evidence[0] if d.verdict_evidence else ""
            d.message = (f"{d.verdict} at {name}, confidence {d.verdict_confidence:.2f}: "
                         f"{first}; {tail}")
        elif rub.suspected:
            d.level = LEVEL_WARN if (d.rub_possible or not rub.location_certain) else LEVEL_OK
            lifted = ", centre lifted towards its convex point" if d.rub_possible else ""
            d.message = f"rub at {', '.join(rub.discs)} (not here{lifted}): {tail}"
        else:
            d.level = LEVEL_OK if d.verdict == "healthy" else LEVEL_WARN
            d.message = f"no rub: {tail}" if d.verdict == "healthy" else f"{d.verdict}: {tail}"
        notes = []
        if d.pending:
            notes.append(f"{d.pending} windows")
        if res.status != "ok":
            notes.append(res.status)
        if res.sampling != "keyphasor":
            notes.append(f"sampling: {res.sampling}")
        if d.bad_samples:
            notes.append(f"{d.bad_samples} invalid samples")
        if not d.steady:
            notes.append("not steady")
        if notes:
            d.level = max(d.level, LEVEL_WARN)
            d.message += " [" + ", ".join(notes) + "]"
