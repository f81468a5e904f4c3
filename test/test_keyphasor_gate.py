"""One keyphasor mark stamped +1000 s must not make every later real mark rejected
(issue 15 item 4): rotor_rub_sim.diagnosis.marks.MarkGate in the engine."""
import numpy as np

from rotor_rub_sim.diagnosis.engine import DiagnosisConfig, DiagnosisEngine
from rotor_rub_sim.diagnosis.marks import ACCEPT, BEHIND, RESYNC, MarkGate

FS = 5000.0
F = 25.0  # Hz: a forward circular 1X orbit, 25 marks per second


def _feed(eng, t0: float, seconds: float, outlier_at: float | None = None, repeat=()):
    """Probes and marks block by block (0.02 s); an outlier mark after ``outlier_at``;
    the blocks starting at the times in ``repeat`` are sent twice (late duplicates)."""
    w = 2 * np.pi * F
    for start in np.arange(t0, t0 + seconds, 0.02):
        t = start + np.arange(100) / FS
        marks = np.arange(np.ceil(t[0] * F), np.floor(t[-1] * F) + 1) / F
        for _ in range(2 if any(abs(start - r) < 1e-9 for r in repeat) else 1):
            eng.add_probes(t, 20e-6 * np.stack([np.cos(w * t), np.sin(w * t)] * 2, axis=1))
            eng.add_keyphasor(marks)
        if outlier_at is not None and t[0] <= outlier_at < t[-1] + 1 / FS:
            eng.add_keyphasor(t[-1] + 1000.0)


def _engine():
    return DiagnosisEngine(DiagnosisConfig(window_revolutions=16), sample_rate=FS)


def test_gate_rules():
    g = MarkGate(resync_after=3)
    assert g.check(1.0, None) == ACCEPT
    assert g.check(0.5, 1000.0) == BEHIND
    assert g.check(0.6, 1000.0) == BEHIND
    assert g.check(0.7, 1000.0) == RESYNC
    assert g.check(0.8, 0.7) == ACCEPT
    for _ in range(5):  # repeats of held marks never resynchronise
        assert g.check(0.7, 0.8, repeated=True) == BEHIND


def test_outlier_mark_is_recovered_from_with_probe_data():
    """The +1000 s mark is taken (it cannot be told from a jump yet); the next three
    real marks are behind it, the engine resynchronises on them and samples on the
    keyphasor again."""
    eng = _engine()
    _feed(eng, 0.0, 3.0, outlier_at=1.0)
    res = eng.result()
    assert res.sampling == "keyphasor" and res.status == "ok", res.flags
    assert res.counters["rejected_keyphasor"] == 2
    assert res.discs["compressor"].motion.label == "1T"
    assert any("resynchronised" in f for f in res.flags) or res.counters["restarts"] >= 1


def test_outlier_before_any_probe_data_is_recovered_from():
    eng = _engine()
    eng.add_keyphasor(1000.0)
    _feed(eng, 0.0, 3.0)
    res = eng.result()
    assert res.sampling == "keyphasor" and res.status == "ok", res.flags
    assert res.counters["rejected_keyphasor"] == 2


def test_late_duplicate_blocks_do_not_resynchronise():
    ref = _engine()
    _feed(ref, 0.0, 2.0)
    eng = _engine()
    _feed(eng, 0.0, 2.0, repeat=(0.6, 0.62, 0.64, 0.66, 0.68))
    res = eng.result()
    assert res.sampling == "keyphasor" and res.status == "ok", res.flags
    assert res.counters["keyphasor_marks"] == ref.result().counters["keyphasor_marks"]
    assert res.counters.get("restarts", 0) == ref.result().counters.get("restarts", 0)
