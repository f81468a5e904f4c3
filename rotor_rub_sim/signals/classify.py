"""The motion classifier: nT periodic, quasi-periodic, chaotic or unknown.

One function, :func:`classify`, used by the offline sweeps and by the live
diagnosis node, so both name a response the same way. Method (full text and
the reasons for every threshold in ``docs/classification.md``):

1. Poincaré points (rows; columns e.g. y and ẏ of one or more discs) are
   normalised per column by the attractor size ``L = max(peak-to-peak, RMS
   about zero, scale)``; non-finite rows are dropped and counted.
2. Periodicity: the smallest n ≤ ``max_period`` for which every residue class
   ``k ≡ i (mod n)`` of the sequence is one point, i.e. its RMS scatter about
   the class mean is ≤ ``tol = rel_tol + |abs_tol / L|``. Cross-check: leader
   clustering of all points at radius 4 tol finds as many clusters as there
   are distinct class means. Confidence ``1 - scatter / tol`` (halved if the
   cross-check fails).
3. Otherwise three votes in [-1 (quasi-periodic), +1 (chaotic)] are averaged
   with weights: the 0-1 test for chaos (Gottwald & Melbourne, correlation
   method, median over 100 c drawn with a fixed seed from (π/5, 4π/5)) on the
   first principal component (weight 1); a closed-curve test (weight 1.5):
   points on an invariant circle sorted by angle about their centroid follow
   the three-gap order of a rotation, so the index steps between angular
   neighbours take at most three values; and, with a signal, the share of the
   non-synchronous power in discrete lines and their commensurability
   (weight 1). Sign of the score → kind; confidence = score / largest score
   reachable on that side.

Noise assumption: additive noise on the Poincaré coordinates with RMS below
``rel_tol`` of the attractor size (default 1 %), or below ``abs_tol`` given in
the coordinates' units. Stronger noise makes a periodic response look chaotic
(the 0-1 test reads noise as chaos), which is why the noise floor is a
parameter and not a guess.

>>> import numpy as np
>>> k = np.arange(200)
>>> pts = np.stack([np.cos(np.pi * k), np.sin(np.pi * k + 0.3)], axis=1)
>>> classify(pts).label
'2T'
"""
from __future__ import annotations

from dataclasses import dataclass, field, replace
from fractions import Fraction

import numpy as np

from rotor_rub_sim.signals.spectrum import amplitude_spectrum, dominant_lines

KINDS = ("periodic", "quasi-periodic", "chaotic", "unknown")
_VOTE_WEIGHTS = {"zero_one": 1.0, "curve": 1.5, "spectrum": 1.0}
_K_CENTRE, _K_HALF_RANGE = 0.5, 0.4    # K ≤ 0.1 → vote -1, K ≥ 0.9 → vote +1
_CURVE_SHARES = (0.3, 0.8)             # three-gap share: ≤ 0.3 fails, ≥ 0.8 is a closed curve
_CURVE_FAIL_VOTE = 0.3                 # a failed curve test is weak evidence of chaos
_LINE_HALF_WIDTH = 3      # bins either side of a line counted as the line (Hann main lobe ±2)
_N_LINES = 10             # lines tried when measuring the line share of a spectrum
_MIN_LOOP_POINTS = 30     # points per closed curve for the three-gap test


@dataclass(frozen=True)
class Classification:
    """Result of :func:`classify`.

    Attributes:
        kind: one of ``KINDS``.
        period: n of an nT periodic response, else None.
        confidence: 0..1 (0 for unknown).
        evidence: the numbers the decision was made from (see
            ``docs/classification.md`` for each key).
    """

    kind: str
    period: int | None
    confidence: float
    evidence: dict = field(default_factory=dict)

    @property
    def label(self) -> str:
        """``"1T"``, ``"2T"``, ..., ``"QP"``, ``"chaos"`` or ``"unknown"``."""
        if self.kind == "periodic":
            return f"{self.period}T"
        return {"quasi-periodic": "QP", "chaotic": "chaos"}.get(self.kind, "unknown")


@dataclass(frozen=True)
class ClassifierConfig:
    """Settings of :func:`classify` (defaults are the project's thresholds).

    Attributes:
        max_period: largest n tested for nT (≤ 12 is sensible: the paper sees ≤ 4).
        rel_tol: periodicity tolerance, fraction of the attractor size L.
        abs_tol: noise floor per coordinate, in its unit (scalar or per column).
        scale: characteristic size per coordinate, in its unit (scalar or per
            column), used when larger than the points' own peak-to-peak / RMS;
            e.g. the clearance, so that tiny 1T jitter is never the yardstick.
        min_points: fewer valid points → unknown.
        min_aperiodic_points: a non-periodic sequence shorter than this is
            unknown (the 0-1 test needs a few hundred points to converge).
        n_c: number of random c of the 0-1 test.
        seed: seed of the c draw (reproducible K).
    """

    max_period: int = 8
    rel_tol: float = 1e-2
    abs_tol: float | tuple[float, ...] = 0.0
    scale: float | tuple[float, ...] | None = None
    min_points: int = 8
    min_aperiodic_points: int = 100
    n_c: int = 100
    seed: int = 0


DEFAULT_CONFIG = ClassifierConfig()


# ----------------------------------------------------------------- input hygiene

def _as_points(points) -> tuple[np.ndarray, np.ndarray, int] | None:
    """(finite rows, their sequence indices, count of dropped rows) or None."""
    try:
        arr = np.asarray(points, dtype=float)
    except (TypeError, ValueError):
        return None
    if arr.ndim == 1:
        arr = arr[:, None]
    if arr.ndim != 2 or arr.shape[1] == 0:
        return None
    finite = np.all(np.isfinite(arr), axis=1)
    return arr[finite], np.flatnonzero(finite), int(arr.shape[0] - finite.sum())


def _normalise(p: np.ndarray, cfg: ClassifierConfig) -> tuple[np.ndarray, float]:
    """Points divided per column by the attractor size L, and the tolerance in those units."""
    size = np.maximum(np.ptp(p, axis=0), np.sqrt(np.mean(p**2, axis=0)))
    if cfg.scale is not None:
        size = np.maximum(size, np.broadcast_to(np.asarray(cfg.scale, float), size.shape))
    size = np.where(size > 0.0, size, 1.0)
    noise = np.broadcast_to(np.asarray(cfg.abs_tol, float), size.shape) / size
    return p / size, cfg.rel_tol + float(np.linalg.norm(noise))


# ------------------------------------------------------------------- periodicity

def _class_scatter(z: np.ndarray, idx: np.ndarray, n: int) -> tuple[float, np.ndarray] | None:
    """RMS distance of the points from their residue-class (k mod n) mean, and the means.

    None when some class has fewer than two points (n not testable).
    """
    classes = idx % n
    counts = np.bincount(classes, minlength=n)
    if counts.min() < 2:
        return None
    means = np.stack([z[classes == i].mean(axis=0) for i in range(n)])
    return float(np.sqrt(np.mean(np.sum((z - means[classes]) ** 2, axis=1)))), means


def _leader_clusters(z: np.ndarray, radius: float, limit: int) -> int:
    """Greedy leader clustering: number of clusters of radius ``radius`` (stops above ``limit``)."""
    remaining = z
    count = 0
    while remaining.shape[0] and count <= limit:
        near = np.linalg.norm(remaining - remaining[0], axis=1) <= radius
        remaining = remaining[~near]
        count += 1
    return count


def _periodic(z: np.ndarray, idx: np.ndarray, tol: float, cfg: ClassifierConfig,
              evidence: dict) -> Classification | None:
    """nT classification for the smallest n that fits, or None (evidence filled in)."""
    evidence["residual"] = {}
    for n in range(1, cfg.max_period + 1):
        fit = _class_scatter(z, idx, n)
        if fit is None:
            break
        scatter, means = fit
        evidence["residual"][n] = scatter / tol
        if scatter <= tol:
            radius = 4.0 * tol
            clusters = _leader_clusters(z, radius, 2 * cfg.max_period)
            distinct = _leader_clusters(means, radius, 2 * cfg.max_period)
            evidence.update(clusters=clusters, distinct_points=distinct,
                            cluster_check=clusters == distinct)
            confidence = (1.0 - scatter / tol) * (1.0 if clusters == distinct else 0.5)
            return Classification("periodic", n, float(confidence), evidence)
    return None


# ------------------------------------------------------------------ 0-1 test

def zero_one_test(phi: np.ndarray, n_c: int = 100, seed: int = 0) -> tuple[float, float]:
    """Gottwald-Melbourne 0-1 test for chaos on a scalar sequence.

    Translation variables ``P_c(n) = Σ_{j≤n} φ_j e^{ijc}``; mean square
    displacement ``M_c(n) = mean_j |P_c(j+n) - P_c(j)|²`` for n ≤ n_cut = N/10;
    modified ``D_c(n) = M_c(n) - (mean φ)² (1 - cos nc) / (1 - cos c)``.
    Correlation method: ``K_c = corr(n, D_c(n))``; regression method: ``K_c`` =
    slope of ``log M_c(n)`` on ``log n``. Both are the median over ``n_c``
    values of c uniform in (π/5, 4π/5), drawn with ``seed``.

    References: Gottwald & Melbourne, Proc. R. Soc. A 460 (2004) 603-611;
    SIAM J. Appl. Dyn. Syst. 8 (2009) 129-145.

    Returns:
        ``(K_correlation, K_regression)``: ≈ 0 regular, ≈ 1 chaotic.
    """
    phi = np.asarray(phi, dtype=float)
    if phi.size < 20 or np.ptp(phi) == 0.0:
        return 0.0, 0.0
    c = np.random.default_rng(seed).uniform(np.pi / 5.0, 4.0 * np.pi / 5.0, n_c)
    p = np.cumsum(phi * np.exp(1j * np.outer(c, np.arange(1, phi.size + 1))), axis=1)
    lags = np.arange(1, phi.size // 10 + 1)
    msd = _mean_square_displacement(p, lags)
    osc = phi.mean() ** 2 * (1.0 - np.cos(np.outer(c, lags))) / (1.0 - np.cos(c))[:, None]
    k_corr = _row_correlation(lags.astype(float), msd - osc)
    log_m = np.log(np.maximum(msd, np.finfo(float).tiny))
    k_reg = np.polyfit(np.log(lags), log_m.T, 1)[0]
    return float(np.median(k_corr)), float(np.median(k_reg))


def _mean_square_displacement(p: np.ndarray, lags: np.ndarray) -> np.ndarray:
    """``mean_j |p[j+n] - p[j]|²`` per row for each lag n, via FFT autocorrelation.

    ``Σ_j |p_{j+n} - p_j|² = Σ_{j≥n} |p_j|² + Σ_{j<N-n} |p_j|² - 2 Re Σ_j p_{j+n} p̄_j``.
    """
    n = p.shape[1]
    power = np.cumsum(np.abs(p) ** 2, axis=1)
    spectrum = np.fft.fft(p, 2 * n, axis=1)
    corr = np.fft.ifft(np.abs(spectrum) ** 2, axis=1)[:, lags]
    tail = power[:, -1:] - power[:, lags - 1]
    head = power[:, n - lags - 1]
    return (tail + head - 2.0 * corr.real) / (n - lags)


def _row_correlation(x: np.ndarray, rows: np.ndarray) -> np.ndarray:
    """Pearson correlation of ``x`` with each row (0 for a constant row)."""
    dx = x - x.mean()
    dr = rows - rows.mean(axis=1, keepdims=True)
    norm = np.linalg.norm(dx) * np.linalg.norm(dr, axis=1)
    return np.divide(dr @ dx, norm, out=np.zeros(rows.shape[0]), where=norm > 0.0)


# -------------------------------------------------------------- closed curve

def _three_gap_fraction(pts: np.ndarray, k: np.ndarray) -> float:
    """Share of angular-neighbour index steps taken by the three most common steps.

    Points ``x_k`` of an orbit on a closed curve around its centroid, on which
    the map is conjugate to a rotation, visited in angular order step their
    index by at most three distinct values (three-gap theorem): share 1.
    Scattered points give a share near 3/N.
    """
    rel = pts - pts.mean(axis=0)
    order = np.argsort(np.arctan2(rel[:, 1], rel[:, 0]))
    steps = np.diff(k[order], append=k[order][0])
    counts = np.unique(steps, return_counts=True)[1]
    return float(np.sort(counts)[-3:].sum() / steps.size)


def _plane(z: np.ndarray, idx: np.ndarray, pc1: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """2-D view of the points: first two principal axes, or (φ_k, φ_k+1) for one coordinate."""
    if z.shape[1] >= 2:
        centred = z - z.mean(axis=0)
        return centred @ np.linalg.svd(centred, full_matrices=False)[2][:2].T, idx
    pair = np.flatnonzero(np.diff(idx) == 1)
    return np.stack([pc1[pair], pc1[pair + 1]], axis=1), idx[pair]


def _curve_test(plane: np.ndarray, idx: np.ndarray, max_loops: int) -> tuple[float, int]:
    """Best three-gap share over 1..max_loops closed curves visited in turn (all must pass)."""
    best, loops = 0.0, 1
    for n in range(1, max_loops + 1):
        classes = idx % n
        if np.bincount(classes, minlength=n).min() < _MIN_LOOP_POINTS:
            break
        share = min(_three_gap_fraction(plane[classes == i], idx[classes == i] // n)
                    for i in range(n))
        if share > best:
            best, loops = share, n
    return best, loops


# ------------------------------------------------------------------ spectrum

def _is_commensurate(ratio: float, max_den: int, tol: float) -> bool:
    """Whether ``ratio`` is within ``tol`` of a fraction with denominator ≤ ``max_den``."""
    return abs(ratio - float(Fraction(ratio).limit_denominator(max_den))) <= tol


def _line_mask(freq: np.ndarray, df: float, speed: float | None) -> np.ndarray:
    """Bins at 0 Hz and (with a speed) at the integer orders, ± the line half width."""
    mask = freq <= _LINE_HALF_WIDTH * df
    if speed:
        f_rev = speed / (2.0 * np.pi)
        harmonic = np.round(freq / f_rev)
        mask |= (harmonic >= 1) & (np.abs(freq - harmonic * f_rev) <= _LINE_HALF_WIDTH * df)
    return mask


def spectral_evidence(signal: np.ndarray, sample_rate: float, speed: float | None,
                      max_den: int = 8) -> dict:
    """Line share and commensurability of the non-synchronous part of a spectrum.

    Hann spectrum, mean removed; bins near 0 Hz and near every integer order
    (if ``speed`` is given) are set aside. ``line_fraction`` is the share of
    the remaining power within ±3 bins of its ten strongest lines (≈ 1 for
    lines, small for a broadband spectrum); a line of at least 10 % of the
    strongest is incommensurate if its frequency, divided by the running
    frequency (or, without speed, by the strongest line), is farther than a
    quarter bin from every fraction with denominator ≤ ``max_den``.

    Returns:
        dict with ``nonsync_fraction``, ``line_fraction``,
        ``incommensurate_hz`` (list) and ``vote`` in [-1, 1] (-1 lines with
        incommensurate frequencies → quasi-periodic, +1 broadband → chaotic,
        0 commensurate lines or no non-synchronous power).
    """
    spec = amplitude_spectrum(signal, sample_rate, speed=speed)
    df = spec.resolution_hz
    mask = _line_mask(spec.frequency_hz, df, speed)
    power = spec.amplitude**2
    rest = power[~mask].sum()
    evidence = {"nonsync_fraction": float(rest / power.sum()) if power.sum() > 0 else 0.0}
    if rest <= 1e-12 * power.sum():
        return {**evidence, "line_fraction": 0.0, "incommensurate_hz": [], "vote": 0.0}
    lines = dominant_lines(replace(spec, amplitude=np.where(mask, 0.0, spec.amplitude)),
                           n=_N_LINES, min_rel=0.01)
    in_line = np.zeros(power.size, dtype=bool)
    for line in lines:
        in_line |= np.abs(spec.frequency_hz - line.frequency_hz) <= _LINE_HALF_WIDTH * df
    line_fraction = float(power[in_line & ~mask].sum() / rest)
    f_ref = speed / (2.0 * np.pi) if speed else dominant_lines(spec, n=1)[0].frequency_hz
    odd = [ln.frequency_hz for ln in lines if ln.amplitude >= 0.1 * lines[0].amplitude
           and not _is_commensurate(ln.frequency_hz / f_ref, max_den, 0.25 * df / f_ref)]
    if line_fraction < 0.5:
        vote = min(1.0, (0.5 - line_fraction) / 0.3)
    else:
        vote = -min(1.0, (line_fraction - 0.5) / 0.3) if odd else 0.0
    return {**evidence, "line_fraction": line_fraction, "incommensurate_hz": odd, "vote": vote}


def _usable_signal(signal, sample_rate, speed) -> tuple[np.ndarray, float, float | None] | None:
    """(signal, sample rate, speed or None) if the signal can give spectral evidence, else None."""
    try:
        arr, fs = np.asarray(signal, dtype=float), float(sample_rate)
        speed = None if speed is None else float(speed)
    except (TypeError, ValueError):
        return None
    if arr.ndim != 1 or arr.size < 64 or not fs > 0.0 or not np.all(np.isfinite(arr)):
        return None
    return arr, fs, speed if speed is not None and np.isfinite(speed) and speed > 0.0 else None


# ---------------------------------------------------------------- aperiodic

def _aperiodic(z: np.ndarray, idx: np.ndarray, cfg: ClassifierConfig, spectral: dict | None,
               evidence: dict) -> Classification:
    """Quasi-periodic vs chaotic from the weighted votes (module docstring, step 3)."""
    centred = z - z.mean(axis=0)
    pc1 = centred @ np.linalg.svd(centred, full_matrices=False)[2][0]
    k_corr, k_reg = zero_one_test(pc1, cfg.n_c, cfg.seed)
    plane, plane_idx = _plane(z, idx, pc1)
    share, loops = _curve_test(plane, plane_idx, cfg.max_period)
    votes = {"zero_one": float(np.clip((k_corr - _K_CENTRE) / _K_HALF_RANGE, -1.0, 1.0)),
             "curve": float(np.interp(share, _CURVE_SHARES, [_CURVE_FAIL_VOTE, -1.0]))}
    if spectral is not None:
        votes["spectrum"] = spectral["vote"]
    weights = {key: _VOTE_WEIGHTS[key] for key in votes}
    total = sum(weights.values())
    score = sum(weights[key] * votes[key] for key in votes) / total
    reach = {"chaotic": (weights["zero_one"] + _CURVE_FAIL_VOTE * weights["curve"]
                         + weights.get("spectrum", 0.0)) / total, "quasi-periodic": 1.0}
    kind = "chaotic" if score > 0.0 else "quasi-periodic"
    evidence.update(K=k_corr, K_regression=k_reg, rotation_order=share, loops=loops,
                    votes=votes, score=score)
    return Classification(kind, None, float(min(1.0, abs(score) / reach[kind])), evidence)


# ---------------------------------------------------------------- entry point

def _unknown(reason: str, evidence: dict) -> Classification:
    return Classification("unknown", None, 0.0, {**evidence, "reason": reason})


def classify(points, signal=None, sample_rate: float | None = None,
             speed: float | None = None,
             config: ClassifierConfig = DEFAULT_CONFIG) -> Classification:
    """Classify a response from its Poincaré points (and optionally a signal).

    Args:
        points: Poincaré points in sequence order, shape ``(n_points, n_coords)``
            (e.g. columns y [m] and ẏ [m/s] of one disc, or several discs side
            by side) or ``(n_points,)``. NaN / inf rows are skipped and counted.
        signal: optional time history (1-D, e.g. one probe, any unit) at
            ``sample_rate`` Hz for spectral evidence; ``speed`` (rad/s) lets it
            set the integer orders aside and test commensurability. Or a
            zero-argument callable returning ``(signal, sample_rate)``: called only
            when the points are not periodic, the one place the spectral vote counts
            (the same answer as passing the array, its cost -- e.g. a decimation, the
            spectrum -- paid only then; a periodic answer's evidence then has no
            ``"spectrum"``).
        config: thresholds (:class:`ClassifierConfig`).

    Returns:
        :class:`Classification`; never raises on bad data (unknown instead).
    """
    cleaned = _as_points(points)
    if cleaned is None:
        return _unknown("points are not a numeric (n_points, n_coords) array", {})
    p, idx, n_nan = cleaned
    evidence = {"n_points": int(p.shape[0]), "n_nan": n_nan, "n_coords": int(p.shape[1])}
    if p.shape[0] < config.min_points:
        return _unknown(f"fewer than {config.min_points} valid points", evidence)
    spectral = None
    if signal is not None and not callable(signal):
        spectral = _spectral(evidence, signal, sample_rate, speed, config)
    z, tol = _normalise(p, config)
    evidence["tolerance"] = tol
    with np.errstate(all="ignore"):
        periodic = _periodic(z, idx, tol, config, evidence)
        if periodic is not None:
            return periodic
        if p.shape[0] < config.min_aperiodic_points:
            return _unknown("not periodic, too few points to tell quasi-periodic from chaotic",
                            evidence)
        if callable(signal):
            spectral = _spectral(evidence, *signal(), speed, config)
        return _aperiodic(z, idx, config, spectral, evidence)


def _spectral(evidence: dict, signal, sample_rate, speed, config) -> dict | None:
    """The spectral evidence of a usable signal (None otherwise), put into ``evidence``
    after its point counts (where an array signal has always put it)."""
    usable = _usable_signal(signal, sample_rate, speed)
    if usable is None:
        return None
    spectral = spectral_evidence(*usable, max_den=config.max_period)
    head = {k: evidence.pop(k) for k in ("n_points", "n_nan", "n_coords")}
    rest = dict(evidence)
    evidence.clear()
    evidence.update(head, spectrum=spectral, **rest)
    return spectral

