"""The rub decision at its thresholds: for each rule of the diagnosis, a synthetic
probe signal just below (98 %) and just above (102 %) the default threshold.

Each case is a clean forward circular 1X orbit (25 Hz, 5 kHz, 130 revolutions, so a
full default window of 120), keyphasor at theta = 0, plus one feature sized
relative to the default threshold; everything goes through the public
``DiagnosisEngine`` / ``DiagnosisConfig`` API, and the thresholds are the defaults
documented in docs/diagnosis.md ("Thresholds and why"), written here as numbers so
a changed default fails too.

Each threshold decides whether one rub SYMPTOM is present. A rub verdict needs
``rub_symptoms`` (default 2) corroborating symptom families, confirmed over
``persistence_windows`` (default 3) evaluations, so the per-threshold cases run with
one symptom and one evaluation (``SINGLE``): that isolates each threshold. The
defaults' own boundary (one symptom is not a rub, two are) is pinned at the end.
"""
import numpy as np
import pytest

from rotor_rub_sim.diagnosis.engine import DiagnosisConfig, DiagnosisEngine

FS, F1, REVS = 5000.0, 25.0, 130
HARMONIC, SUBHARMONIC, DC_SHIFT, FORCE = 0.001, 0.01, 0.002, 0.05
#: one symptom suffices and a window's verdict is final: each threshold alone decides
SINGLE = dict(rub_symptoms=1, persistence_windows=1)


def _run(a1, extra_y, config=None):
    """Result after feeding the 1X orbit of amplitude a1 (m) on both discs, with
    ``extra_y(theta)`` (m) added to the compressor's y probe."""
    n = int(REVS * FS / F1)
    t = np.arange(n) / FS
    th = 2 * np.pi * F1 * t
    x, y = a1 * np.cos(th), a1 * np.sin(th)
    probes = np.stack([x, y + extra_y(th), x, y], axis=1)
    eng = DiagnosisEngine(config or DiagnosisConfig(**SINGLE), sample_rate=FS)
    for i in range(0, n, 500):
        eng.add_probes(t[i:i + 500], probes[i:i + 500])
        eng.add_keyphasor(np.arange(np.ceil(t[i] * F1), np.floor(t[min(i + 499, n - 1)] * F1) + 1)
                          / F1)
    res = eng.result()
    assert res.status == "ok" and res.revolutions == 120
    return res


def _evidence(res, words):
    return [e for e in res.rub.evidence if words in e]


def test_defaults_are_the_documented_ones():
    c = DiagnosisConfig()
    assert (c.harmonic_threshold, c.subharmonic_threshold, c.dc_shift_threshold,
            c.force_threshold) == (HARMONIC, SUBHARMONIC, DC_SHIFT, FORCE)
    assert (c.rub_symptoms, c.persistence_windows) == (2, 3)


def test_clean_orbit_is_no_rub():
    res = _run(100e-6, lambda th: 0.0 * th)
    assert not res.rub.suspected and res.rub.evidence == []
    assert res.discs["compressor"].level == 0


@pytest.mark.parametrize("factor,expect", [(0.98, False), (1.02, True)])
def test_harmonic_threshold(factor, expect):
    """2X on the y probe at 0.98 / 1.02 of 0.001 of 1X (100 um orbit, 2X 0.098 / 0.102 um)."""
    a1 = 100e-6
    res = _run(a1, lambda th: factor * HARMONIC * a1 * np.cos(2 * th))
    d = res.discs["compressor"]
    assert d.harmonic_ratio == pytest.approx(factor * HARMONIC, rel=5e-3)
    assert bool(_evidence(res, "harmonics 2X/3X at compressor")) is expect
    assert res.rub.suspected is expect
    if expect:
        assert res.rub.discs == ("compressor",) and not res.rub.location_certain


@pytest.mark.parametrize("factor,expect", [(0.98, False), (1.02, True)])
def test_harmonic_threshold_counts_3x_in_quadrature(factor, expect):
    """2X and 3X each at factor * 0.001 / sqrt(2): sqrt(2X^2 + 3X^2) = factor * 0.001."""
    a1 = 100e-6
    part = factor * HARMONIC * a1 / np.sqrt(2)
    res = _run(a1, lambda th: part * np.cos(2 * th) + part * np.sin(3 * th))
    assert res.discs["compressor"].harmonic_ratio == pytest.approx(factor * HARMONIC, rel=5e-3)
    assert bool(_evidence(res, "harmonics 2X/3X at compressor")) is expect


@pytest.mark.parametrize("factor,expect", [(0.98, False), (1.02, True)])
def test_subharmonic_threshold(factor, expect):
    """1/2X at 0.98 / 1.02 of 0.01 of 1X (30 um orbit), phased to vanish at the
    keyphasor (sin theta/2) so the Poincare section stays 1T: only this rule fires."""
    a1 = 30e-6
    res = _run(a1, lambda th: factor * SUBHARMONIC * a1 * np.sin(th / 2))
    d = res.discs["compressor"]
    assert d.motion.label == "1T"
    assert d.subharmonic_ratio == pytest.approx(factor * SUBHARMONIC, rel=5e-3)
    assert bool(_evidence(res, "sub-harmonics 1/2X, 1/3X at compressor")) is expect
    assert res.rub.suspected is expect


@pytest.mark.parametrize("factor,expect", [(0.98, False), (1.02, True)])
def test_centre_shift_threshold(factor, expect):
    """Mean y at -0.98 / -1.02 of 0.002 of 1X (100 um orbit: -0.196 / -0.204 um, far
    above the noise of a 24 000-sample mean): pushed away from its convex point."""
    a1 = 100e-6
    res = _run(a1, lambda th: -factor * DC_SHIFT * a1 + 0.0 * th)
    d = res.discs["compressor"]
    assert d.orbit["dc_shift"] == pytest.approx(-factor * DC_SHIFT, rel=5e-3)
    assert bool(_evidence(res, "centre of compressor")) is expect
    assert res.rub.suspected is expect
    if expect:   # the centre-shift rule locates the rub, with certainty
        assert res.rub.discs == ("compressor",) and res.rub.location_certain
        assert d.level == 2


def test_centre_lifted_is_not_evidence():
    """+1.02 of the threshold (towards the convex point) is not rub evidence by itself."""
    a1 = 100e-6
    res = _run(a1, lambda th: 1.02 * DC_SHIFT * a1 + 0.0 * th)
    assert not res.rub.suspected


@pytest.mark.parametrize("factor,expect", [(0.98, False), (1.02, True)])
def test_force_threshold(factor, expect):
    """With a static compliance of 1 um/N at each disc (no coupling), a mean y of
    -0.98 / -1.02 x 0.05 um is a mean contact force of 0.049 / 0.051 N against the 0.05 N
    threshold (10 um orbit: the allowance for the window mean, 0.002 x 1X through the
    compliance, is 0.02 N; 5 sigma of the noise 0.016 N; neither binds)."""
    a1 = 10e-6
    cfg = DiagnosisConfig(compliance=((1e-6, 0.0), (0.0, 1e-6)), **SINGLE)
    res = _run(a1, lambda th: -factor * FORCE * 1e-6 + 0.0 * th, cfg)
    d = res.discs["compressor"]
    assert d.orbit["mean_contact_force_N"] == pytest.approx(factor * FORCE, rel=5e-3)
    assert bool(_evidence(res, "mean contact force at compressor")) is expect
    assert res.discs["turbine"].orbit["mean_contact_force_N"] == pytest.approx(0.0, abs=1e-3)


def _both(a1, factor):
    """2X and a centre pushed away from the convex point, each at ``factor`` of its
    threshold (100 um orbit)."""
    return lambda th: factor * HARMONIC * a1 * np.cos(2 * th) - factor * DC_SHIFT * a1


@pytest.mark.parametrize("symptoms,expect", [(1, False), (2, True)])
def test_default_rule_needs_two_symptoms(symptoms, expect):
    """With the default rule (two families, one evaluation here), 2X at 1.02 of its
    threshold alone is not a rub; 2X plus a centre shift at 1.02 of theirs is."""
    a1 = 100e-6
    extra = (lambda th: 1.02 * HARMONIC * a1 * np.cos(2 * th)) if symptoms == 1 \
        else _both(a1, 1.02)
    res = _run(a1, extra, DiagnosisConfig(persistence_windows=1))
    assert res.rub.suspected is expect
    if expect:
        assert res.rub.discs == ("compressor",)


def test_two_symptoms_below_their_thresholds_are_no_rub():
    a1 = 100e-6
    res = _run(a1, _both(a1, 0.98), DiagnosisConfig(persistence_windows=1))
    assert not res.rub.suspected
