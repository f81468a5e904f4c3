"""One keyphasor mark stamped +1000 s must not make every later real mark rejected
(issue 15 item 4): rotor_rub_sim.diagnosis.marks.MarkGate in the engine."""
import numpy as np

from rotor_rub_sim.diagnosis.engine import DiagnosisConfig, DiagnosisEngine
from rotor_rub_sim.diagnosis.marks import ACCEPT, AHEAD, BEHIND, RESYNC, MarkGate

FS = 5000.0
F = 25.0  # Hz: a forward circular 1X orbit, 25 marks per second


def _feed(eng, t0: float, seconds: float, outlier_at: float | None = None):
    """Probes and marks block by block (0.02 s), an outlier mark after ``outlier_at``."""
    w = 2 * np.pi * F
    for start in np.arange(t0, t0 + seconds, 0.02):
        t = start + np.arange(100) / FS
        eng.add_probes(t, 20e-6 * np.stack([np.cos(w * t), np.sin(w * t)] * 2, axis=1))
        marks = np.arange(np.ceil(t[0] * F), np.floor(t[-1] * F) + 1) / F
        eng.add_keyphasor(marks)
        if outlier_at is not None and t[0] <= outlier_at < t[-1] + 1 / FS:
            eng.add_keyphasor(t[-1] + 1000.0)


def test_gate_rules():
    g = MarkGate(max_lead_s=1.0, resync_after=3)
    assert g.check(1.0, None, None) == ACCEPT
    assert g.check(5.0, 1.0, 2.0) == AHEAD
    assert g.check(0.5, 1000.0, None) == BEHIND
    assert g.check(0.6, 1000.0, None) == BEHIND
    assert g.check(0.7, 1000.0, None) == RESYNC
    assert g.check(0.8, 0.7, 0.9) == ACCEPT


def test_outlier_mark_with_probe_data_is_rejected_and_later_marks_count():
    ref = DiagnosisEngine(DiagnosisConfig(window_revolutions=16), sample_rate=FS)
    _feed(ref, 0.0, 2.0)
    eng = DiagnosisEngine(DiagnosisConfig(window_revolutions=16), sample_rate=FS)
    _feed(eng, 0.0, 2.0, outlier_at=1.0)
    res = eng.result()
    assert res.sampling == "keyphasor" and res.status == "ok", res.flags
    assert res.counters["keyphasor_marks"] == ref.result().counters["keyphasor_marks"] > 40
    assert res.counters["rejected_keyphasor"] == 1
    assert res.discs["compressor"].motion.label == "1T"


def test_outlier_before_any_probe_data_is_recovered_from():
    """No probe yet, so the +1000 s mark is accepted; the real marks that follow are
    behind it, and after three of them the engine resynchronises on them."""
    eng = DiagnosisEngine(DiagnosisConfig(window_revolutions=16), sample_rate=FS)
    eng.add_keyphasor(1000.0)
    _feed(eng, 0.0, 3.0)
    res = eng.result()
    assert res.sampling == "keyphasor" and res.status == "ok", res.flags
    assert res.counters["rejected_keyphasor"] == 2
    assert res.counters["keyphasor_marks"] > 2 * F  # the window restarted, then marks count
