"""The motion classifier on sequences made here: nT, quasi-periodic, chaotic, degenerate.

Noise, where added, is Gaussian with an RMS of 1e-3 of each coordinate's
standard deviation (NOISE), ten times below the default tolerance (1 % of the
attractor size).
"""
import numpy as np
import pytest
from scipy.integrate import solve_ivp

from rotor_rub_sim.signals.classify import (Classification, ClassifierConfig, classify,
                                             zero_one_test)

NOISE = 1e-3
OMEGA = 2 * np.pi        # running speed of the made-up flows, rad/s (1 revolution per s)


def _noisy(points, level, seed=7):
    points = np.asarray(points, float)
    noise = np.random.default_rng(seed).standard_normal(points.shape)
    return points + level * points.std(axis=0) * noise


def _distinct_points(n, count=240, seed=3):
    """A periodic sequence cycling through n random points of the unit square (2 coords)."""
    base = np.random.default_rng(seed).uniform(-1, 1, (n, 2))
    return base[np.arange(count) % n]


def _subharmonic_flow(n, count=240):
    """(y, ẏ) of y = cos Ωt + 0.5 cos(Ωt/n + 0.3) + 0.2 sin(2Ωt/n), sampled at t_k = 2πk/Ω."""
    t = 2 * np.pi * np.arange(count) / OMEGA
    w = OMEGA / n
    y = np.cos(OMEGA * t) + 0.5 * np.cos(w * t + 0.3) + 0.2 * np.sin(2 * w * t)
    ydot = -OMEGA * np.sin(OMEGA * t) - 0.5 * w * np.sin(w * t + 0.3) + 0.4 * w * np.cos(2 * w * t)
    return np.stack([y, ydot], axis=1)


def _two_tone(count=1000):
    """Section at t_k = 2πk of y = cos t + cos(√2 t): points on a closed curve (quasi-periodic)."""
    t = 2 * np.pi * np.arange(count)
    r2 = np.sqrt(2.0)
    return np.stack([np.cos(t) + np.cos(r2 * t), -np.sin(t) - r2 * np.sin(r2 * t)], axis=1)


def _henon(count=1000, a=1.4, b=0.3):
    x, y, out = 0.1, 0.1, []
    for k in range(count + 500):
        x, y = 1.0 - a * x * x + y, b * x
        if k >= 500:
            out.append((x, y))
    return np.array(out)


def _logistic(count=1000, r=4.0):
    x, out = 0.3, []
    for k in range(count + 100):
        x = r * x * (1.0 - x)
        if k >= 100:
            out.append(x)
    return np.array(out)


@pytest.fixture(scope="module")
def lorenz():
    """Lorenz (σ 10, ρ 28, β 8/3): (x, y) where z falls through ρ - 1, and x(t) at 20 Hz."""
    def rhs(_, u):
        return [10.0 * (u[1] - u[0]), u[0] * (28.0 - u[2]) - u[1], u[0] * u[1] - 8.0 / 3.0 * u[2]]

    def section(_, u):
        return u[2] - 27.0
    section.direction = -1
    sol = solve_ivp(rhs, (0.0, 330.0), [1.0, 1.0, 20.0], method="DOP853", events=section,
                    rtol=1e-6, atol=1e-6, dense_output=True)
    return sol.y_events[0][10:, :2], sol.sol(np.arange(10.0, 330.0, 0.05))[0]


@pytest.mark.parametrize("noise", [0.0, NOISE])
@pytest.mark.parametrize("n", range(1, 7))
def test_cycle_of_n_distinct_points_is_nT(n, noise):
    """A sequence repeating n distinct points (clean and noisy) is nT with n clusters."""
    result = classify(_noisy(_distinct_points(n), noise))
    assert (result.kind, result.period, result.label) == ("periodic", n, f"{n}T")
    assert result.evidence["clusters"] == n


@pytest.mark.parametrize("noise", [0.0, NOISE])
@pytest.mark.parametrize("n", range(1, 7))
def test_subharmonic_flow_is_nT(n, noise):
    """Stroboscopic section of a flow with Ω/n subharmonics (clean and noisy) is nT."""
    result = classify(_noisy(_subharmonic_flow(n), noise))
    assert result.label == f"{n}T"
    assert result.confidence > 0.5


def test_clean_periodic_more_confident_than_noisy():
    """Confidence = 1 - scatter/tol: ≈ 1 clean, lower with 1e-3 noise, lower still with 3e-3."""
    clean, noisy, noisier = (classify(_noisy(_subharmonic_flow(3), lvl)).confidence
                             for lvl in (0.0, NOISE, 3 * NOISE))
    assert clean > 0.999
    assert clean > noisy > noisier


def test_constant_1T_with_1e9_jitter_is_1T():
    """A fixed point (y 12 µm, ẏ 4 mm/s) with relative jitter 1e-9 is 1T, confidence ≈ 1."""
    points = np.tile([12e-6, 4e-3], (100, 1))
    points *= 1 + 1e-9 * np.random.default_rng(1).standard_normal(points.shape)
    result = classify(points)
    assert result.label == "1T"
    assert result.confidence > 0.999


def test_jitter_about_zero_needs_the_scale_parameter():
    """Points at the origin with 1e-12 m jitter have no size of their own: scale = 1 µm → 1T."""
    points = 1e-12 * np.random.default_rng(2).standard_normal((200, 2))
    assert classify(points).kind != "periodic"
    assert classify(points, config=ClassifierConfig(scale=1e-6)).label == "1T"


@pytest.mark.parametrize("noise", [0.0, NOISE])
def test_two_tone_section_is_quasi_periodic(noise):
    """cos t + cos √2 t sampled once per 2π (clean and noisy): QP, K < 0.1, closed-curve order."""
    result = classify(_noisy(_two_tone(), noise))
    assert result.label == "QP"
    assert result.evidence["K"] < 0.1
    assert result.evidence["rotation_order"] > 0.9


def test_two_tone_spectrum_votes_quasi_periodic():
    """With the signal: the √2 line is incommensurate with 1X and carries the non-1X power."""
    t = np.arange(0.0, 2 * np.pi * 500, 0.05)
    result = classify(_two_tone(), signal=np.cos(t) + np.cos(np.sqrt(2) * t),
                      sample_rate=20.0, speed=1.0)
    spectral = result.evidence["spectrum"]
    assert result.label == "QP"
    assert spectral["line_fraction"] > 0.95
    assert spectral["incommensurate_hz"] == pytest.approx([np.sqrt(2) / (2 * np.pi)], rel=1e-3)
    assert spectral["vote"] == -1.0


def test_quasi_periodic_on_two_loops():
    """QP around a 2T orbit (two closed curves visited in turn) is QP with loops = 2."""
    k = np.arange(1000)
    angle = 2 * np.pi * np.sqrt(2) * k
    side = (-1.0) ** k
    points = np.stack([2 * side + 0.3 * np.cos(angle), 0.5 * side + 0.3 * np.sin(angle)], axis=1)
    result = classify(points)
    assert (result.label, result.evidence["loops"]) == ("QP", 2)


@pytest.mark.parametrize("noise", [0.0, NOISE])
def test_henon_map_is_chaotic(noise):
    """Hénon map a = 1.4, b = 0.3 (clean and noisy): chaos, K > 0.9."""
    result = classify(_noisy(_henon(), noise))
    assert result.label == "chaos"
    assert result.evidence["K"] > 0.9


def test_logistic_map_is_chaotic():
    """Logistic map r = 4 (one coordinate): chaos, K > 0.9."""
    result = classify(_logistic())
    assert result.label == "chaos"
    assert result.evidence["K"] > 0.9


@pytest.mark.parametrize("noise", [0.0, NOISE])
def test_lorenz_section_is_chaotic(lorenz, noise):
    """Lorenz flow through the section z = 27 (clean and noisy): chaos, K > 0.9."""
    result = classify(_noisy(lorenz[0], noise))
    assert result.label == "chaos"
    assert result.evidence["K"] > 0.9


def test_lorenz_spectrum_votes_chaotic(lorenz):
    """x(t) of Lorenz is broadband: under half its power in lines, spectral vote > 0."""
    result = classify(lorenz[0], signal=lorenz[1], sample_rate=20.0)
    assert result.label == "chaos"
    assert result.evidence["spectrum"]["line_fraction"] < 0.5
    assert result.evidence["spectrum"]["vote"] > 0.0


def test_zero_one_test_is_reproducible_and_bounded():
    """Fixed seed: the same K twice; K ≈ 0 for a quasi-periodic, ≈ 1 for a chaotic sequence."""
    regular = np.cos(2 * np.pi * np.sqrt(2) * np.arange(1000))
    assert zero_one_test(regular) == zero_one_test(regular)
    assert zero_one_test(regular)[0] < 0.1
    assert zero_one_test(_logistic())[0] > 0.9


def test_too_few_points_is_unknown():
    """Five points: unknown with confidence 0 (min_points = 8)."""
    result = classify(_distinct_points(1, count=5))
    assert (result.kind, result.label, result.confidence) == ("unknown", "unknown", 0.0)


def test_short_aperiodic_sequence_is_unknown():
    """50 Hénon points: not periodic, too short for the 0-1 test (min 100) → unknown."""
    result = classify(_henon(50))
    assert (result.kind, result.confidence) == ("unknown", 0.0)
    assert "residual" in result.evidence


def test_nan_rows_are_skipped_and_counted():
    """NaN rows of a 2T sequence are dropped without breaking its period, and counted."""
    points = _distinct_points(2)
    points[[5, 17, 18], 0] = np.nan
    result = classify(points)
    assert result.label == "2T"
    assert result.evidence["n_nan"] == 3


@pytest.mark.parametrize("bad", ["abc", [], np.zeros((3, 3, 3)), np.full((50, 2), np.nan),
                                 [[1.0, np.inf]] * 3, np.empty((10, 0))])
def test_bad_input_gives_unknown_without_raising(bad):
    """Never raises on data: strings, empty, 3-D, all-NaN, inf, no columns → unknown, 0."""
    result = classify(bad)
    assert isinstance(result, Classification)
    assert (result.kind, result.confidence) == ("unknown", 0.0)


@pytest.mark.parametrize("signal, sample_rate", [([np.nan] * 100, 10.0), ([1.0] * 10, 10.0),
                                                 (np.ones(100), "fast"), (np.ones(100), -1.0)])
def test_bad_signal_is_ignored(signal, sample_rate):
    """A NaN, too short or badly sampled signal only drops the spectral evidence."""
    result = classify(_distinct_points(2), signal=signal, sample_rate=sample_rate)
    assert result.label == "2T"
    assert "spectrum" not in result.evidence


def test_bad_speed_is_ignored_by_the_spectrum():
    """A NaN running speed is dropped: the spectrum is still used, without orders."""
    t = np.arange(0.0, 2 * np.pi * 500, 0.05)
    result = classify(_two_tone(), signal=np.cos(t) + np.cos(np.sqrt(2) * t),
                      sample_rate=20.0, speed=float("nan"))
    assert result.label == "QP"
    assert result.evidence["spectrum"]["vote"] == -1.0


# --- the evidence against the documented rules (docs/classification.md) ----------

def test_zero_one_test_equals_the_direct_sums():
    """The FFT-based 0-1 test against the papers' sums written out with loops
    (test/independent/zero_one.py), same documented c draw: equal to round-off."""
    from independent.zero_one import zero_one
    sequences = {"logistic": _logistic(200), "two tone": _two_tone(200)[:, 0],
                 "sine + offset": 0.7 + np.cos(2.0 * np.arange(150))}
    for name, phi in sequences.items():
        for seed in (0, 5):
            got = zero_one_test(phi, n_c=12, seed=seed)
            want = zero_one(phi, n_c=12, seed=seed)
            assert got == pytest.approx(want, rel=1e-9, abs=1e-9), (name, seed)


@pytest.mark.parametrize("n", [1, 3])
def test_periodic_evidence_residual_clusters_and_confidence(n):
    """residual[m] = scatter_m / tol for every m tried; confidence = 1 - residual[n]
    when the cluster cross-check holds (n clusters, n distinct means)."""
    result = classify(_noisy(_distinct_points(n), 3 * NOISE))
    ev = result.evidence
    assert (result.period, ev["clusters"], ev["distinct_points"]) == (n, n, n)
    assert ev["cluster_check"] is True
    assert sorted(ev["residual"]) == list(range(1, n + 1))
    assert 0.0 < ev["residual"][n] < 1.0
    assert result.confidence == pytest.approx(1.0 - ev["residual"][n], rel=1e-12)
    assert all(ev["residual"][m] > 1.0 for m in range(1, n))


def test_min_points_is_eight():
    """Eight valid points are enough (a 1T sequence), seven are not."""
    assert classify(_distinct_points(1, count=8)).label == "1T"
    assert classify(_distinct_points(1, count=7)).kind == "unknown"


def _check_votes(result, spectrum: bool):
    """Votes, score and confidence of an aperiodic result by the documented rules:
    zero_one = clip((K - 0.5) / 0.4), curve = +0.3 at share <= 0.3 to -1 at >= 0.8,
    weights 1 / 1.5 / 1, confidence = |score| / largest score reachable on that side
    (chaos: the curve vote gives at most +0.3; quasi-periodic: 1)."""
    ev = result.evidence
    votes = ev["votes"]
    assert votes["zero_one"] == pytest.approx(min(1.0, max(-1.0, (ev["K"] - 0.5) / 0.4)))
    share = ev["rotation_order"]
    curve = 0.3 if share <= 0.3 else -1.0 if share >= 0.8 else 0.3 - 1.3 * (share - 0.3) / 0.5
    assert votes["curve"] == pytest.approx(curve)
    weights = {"zero_one": 1.0, "curve": 1.5, "spectrum": 1.0}
    assert set(votes) == ({"zero_one", "curve", "spectrum"} if spectrum
                          else {"zero_one", "curve"})
    if spectrum:
        assert votes["spectrum"] == ev["spectrum"]["vote"]
    total = sum(weights[k] for k in votes)
    score = sum(weights[k] * votes[k] for k in votes) / total
    assert ev["score"] == pytest.approx(score)
    reach = (1.0 + 1.5 * 0.3 + (1.0 if spectrum else 0.0)) / total if score > 0 else 1.0
    assert result.kind == ("chaotic" if score > 0 else "quasi-periodic")
    assert result.confidence == pytest.approx(min(1.0, abs(score) / reach))


def test_vote_arithmetic_quasi_periodic_with_and_without_spectrum():
    t = np.arange(0.0, 2 * np.pi * 500, 0.05)
    signal = np.cos(t) + np.cos(np.sqrt(2) * t)
    for kwargs in ({}, dict(signal=signal, sample_rate=20.0, speed=1.0)):
        result = classify(_two_tone(), **kwargs)
        assert result.evidence["votes"]["zero_one"] == -1.0        # K < 0.1: clipped
        _check_votes(result, spectrum=bool(kwargs))


def test_vote_arithmetic_chaotic_with_and_without_spectrum(lorenz):
    for kwargs in ({}, dict(signal=lorenz[1], sample_rate=20.0)):
        result = classify(lorenz[0], **kwargs)
        assert result.kind == "chaotic"
        _check_votes(result, spectrum=bool(kwargs))
    # the Hénon map: chaotic from the points alone
    _check_votes(classify(_henon()), spectrum=False)


def test_spectral_lines_in_metres_and_the_ten_percent_rule():
    """Two-tone in metres (10 µm): amplitudes far below 1 do not change the rule. An
    incommensurate line at 20 % of the strongest non-1X line is listed, one at 5 % is not."""
    t = np.arange(0.0, 2 * np.pi * 500, 0.05)
    signal = 1e-5 * (np.cos(t) + np.cos(np.sqrt(2) * t) + 0.2 * np.cos(np.sqrt(5) * t)
                     + 0.05 * np.cos(np.sqrt(3) * t))
    result = classify(_two_tone(), signal=signal, sample_rate=20.0, speed=1.0)
    spectral = result.evidence["spectrum"]
    assert spectral["incommensurate_hz"] == pytest.approx(
        [np.sqrt(2) / (2 * np.pi), np.sqrt(5) / (2 * np.pi)], rel=1e-3)
    assert spectral["vote"] == -1.0
    # nonsync share: the power off the 1X line, of the whole (amplitudes 1, 1, 0.2, 0.05)
    assert spectral["nonsync_fraction"] == pytest.approx(
        (1 + 0.04 + 0.0025) / (2 + 0.04 + 0.0025), rel=1e-2)


def test_constant_signal_has_no_spectral_evidence():
    """A constant probe (mean removed: no power at all) votes 0 with a share of 0, not NaN."""
    result = classify(_two_tone(), signal=np.full(256, 3e-5), sample_rate=20.0, speed=1.0)
    spectral = result.evidence["spectrum"]
    assert spectral["nonsync_fraction"] == 0.0 and spectral["vote"] == 0.0
    assert spectral["line_fraction"] == 0.0 and spectral["incommensurate_hz"] == []


def test_outliers_beyond_the_cluster_radius_are_counted_and_halve_confidence():
    """500 points at the origin and two at 0.05 and 0.1 (scale 1, max_period 1, so tol
    0.01, cluster radius 0.04): the RMS scatter 0.005 makes it 1T, but the points form
    3 clusters against 1 distinct mean, so the cross-check fails and the confidence
    1 - scatter / tol is halved (docs/classification.md)."""
    pts = np.zeros((502, 2))
    pts[500, 0], pts[501, 0] = 0.05, 0.1
    result = classify(pts, config=ClassifierConfig(max_period=1, scale=1.0))
    ev = result.evidence
    assert result.label == "1T"
    assert (ev["clusters"], ev["distinct_points"], ev["cluster_check"]) == (3, 1, False)
    mean = pts.mean(axis=0)
    scatter = np.sqrt(np.mean(np.sum((pts - mean) ** 2, axis=1)))
    assert ev["residual"][1] == pytest.approx(scatter / 0.01, rel=1e-12)
    assert result.confidence == pytest.approx(0.5 * (1 - scatter / 0.01), rel=1e-12)


def _lazy(signal, sample_rate):
    calls = []

    def get():
        calls.append(1)
        return signal, sample_rate
    return get, calls


def test_a_lazy_signal_gives_the_array_answer_and_is_read_only_when_aperiodic(lorenz):
    """A callable signal: the same Classification (kind, label, confidence, evidence with
    the spectrum in the same place) as the array for quasi-periodic and chaotic points;
    for periodic points it is never called and the answer is that without a signal."""
    t = np.arange(0.0, 2 * np.pi * 500, 0.05)
    cases = [(_two_tone(), np.cos(t) + np.cos(np.sqrt(2) * t), 20.0, 1.0),
             (lorenz[0], lorenz[1], 20.0, None)]
    for pts, sig, fs, speed in cases:
        eager = classify(pts, signal=sig, sample_rate=fs, speed=speed)
        get, calls = _lazy(sig, fs)
        lazy = classify(pts, signal=get, speed=speed)
        assert calls == [1] and lazy.kind == eager.kind != "periodic"
        assert lazy.label == eager.label and lazy.confidence == eager.confidence
        assert list(lazy.evidence) == list(eager.evidence)
        assert lazy.evidence["spectrum"] == eager.evidence["spectrum"]
        assert lazy.evidence["votes"] == eager.evidence["votes"]
    periodic = _distinct_points(3)
    get, calls = _lazy(np.cos(t), 20.0)
    lazy = classify(periodic, signal=get, speed=1.0)
    assert calls == [] and lazy == classify(periodic)
    # too few points to tell QP from chaos: unknown, the signal not read either
    get, calls = _lazy(np.cos(t), 20.0)
    short = classify(_two_tone()[:20], signal=get, speed=1.0)
    assert calls == [] and short.kind == "unknown"
    # a lazy signal that turns out unusable is ignored, as an unusable array is
    get, calls = _lazy(np.zeros(10), 20.0)
    assert classify(_two_tone(), signal=get).evidence.get("spectrum") is None
    assert classify(_two_tone(), signal=get).label == classify(_two_tone()).label


@pytest.mark.parametrize("order", [0.5, 1 / 3, 1.5, 2 / 5])
def test_commensurate_subharmonic_lines_vote_neither_way(order):
    """A 1X line plus a line at a simple fraction of it (the non-synchronous power all
    in that line): the line is commensurate (not listed as incommensurate) and the
    spectral vote is 0 -- neither quasi-periodic (an incommensurate line) nor chaotic
    (broadband). Written from the docstring's rule: the line's frequency divided by the
    running frequency within a quarter bin of a fraction with denominator <= 8."""
    from rotor_rub_sim.signals.classify import spectral_evidence
    speed, fs = 2 * np.pi * 10.0, 400.0          # 10 Hz running frequency
    t = np.arange(0.0, 40.0, 1.0 / fs)
    sig = np.cos(speed * t) + 0.5 * np.cos(order * speed * t + 0.3)
    ev = spectral_evidence(sig, fs, speed)
    assert ev["line_fraction"] > 0.95
    assert ev["incommensurate_hz"] == [] and ev["vote"] == 0.0
    odd = spectral_evidence(np.cos(speed * t) + 0.5 * np.cos(np.sqrt(2) / 3 * speed * t),
                            fs, speed)
    assert odd["incommensurate_hz"] == pytest.approx([10 * np.sqrt(2) / 3], rel=1e-3)
    assert odd["vote"] == -1.0
