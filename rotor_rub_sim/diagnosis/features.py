"""Features of one disc over the window: synchronous orders, spectra, full spectrum,
non-synchronous lines, Poincaré points, motion type, orbit shape (docs/diagnosis.md,
"Features"). Pure functions of the window's arrays; no state, no decisions.
"""
from __future__ import annotations

import math
from dataclasses import replace
from functools import lru_cache

import numpy as np
from scipy.signal import butter, sosfiltfilt

from rotor_rub_sim.signals.classify import ClassifierConfig, classify
from rotor_rub_sim.signals.spectrum import dominant_lines, full_spectrum

from .config import LINE_DYNAMIC_RANGE, LINE_GUARD_BINS, NOISE_TOL_FACTOR, ORDERS, \
    SIGNIFICANCE, STEADY_DRIFT, TOP_BAND, TWO_PI, UM, DiagnosisConfig
from .results import DiscDiagnosis, OrderFigures, SpectralLine


def disc_features(cfg: DiagnosisConfig, disc: str, cols: tuple[int, int], n: int, lp, vd,
                  fs_d: float, speed: float, fits, spec, keyed, near_bad, nbad: int,
                  phase_ref: bool) -> DiscDiagnosis:
    """One disc's figures (``cols``: its x, y columns). ``n``: samples in the window at
    the probe rate (the noise formulas); ``lp``: the window low-passed at 12X, full rate;
    ``vd``: the same decimated to ``fs_d`` (orders ``fits`` and ``spec`` were computed on
    it)."""
    jx, jy = cols
    sigma_amp = cfg.noise_floor * math.sqrt(2.0 / n) * UM       # µm, LSQ amplitude noise
    floor = SIGNIFICANCE * sigma_amp
    d = DiscDiagnosis(disc, analysed=True, bad_samples=nbad)
    for (name, order), comp in zip(ORDERS.items(), fits):
        amp = np.asarray(comp.amplitude) * UM
        lag = np.degrees(-np.asarray(comp.phase)) % 360.0 if phase_ref else (math.nan,) * 4
        d.orders[name] = OrderFigures(order, float(amp[jx]), float(amp[jy]),
                                      float(lag[jx]), float(lag[jy]))
    a1 = d.orders["1X"].amplitude_y
    whirl_figures(d, fits, cols, floor)

    def sig(name):
        a = d.orders[name].amplitude_y
        return a if a > floor else 0.0
    d.harmonic_ratio = _ratio(math.hypot(sig("2X"), sig("3X")), a1)
    d.subharmonic_ratio = _ratio(math.hypot(sig("1/2X"), sig("1/3X")), a1)

    xd, yd = vd[:, jx], vd[:, jy]
    full = full_spectrum(xd, yd, fs_d, "hann", speed).in_micrometres()
    k1 = xd.size * (speed / TWO_PI) / fs_d                 # bin of 1X (fractional)
    fwd = full.forward.amplitude
    bwd = full.backward.amplitude
    bin_noise = cfg.noise_floor * math.sqrt(6.0 / n) * UM * SIGNIFICANCE
    d.forward_1x = _peak_near(fwd, k1)
    d.backward_1x = _peak_near(bwd, k1)
    b2, b3 = (_peak_near(bwd, k * k1) for k in (2.0, 3.0))
    b2, b3 = (b if b > bin_noise else 0.0 for b in (b2, b3))
    d.backward_harmonic_ratio = _ratio(math.hypot(b2, b3), d.forward_1x)
    d.subsync = subsynchronous_whirl(fwd, bwd, k1, bin_noise)
    if d.subsync:
        d.subsync["growth"] = whirl_growth(xd, yd, fs_d, d.subsync["order"] * speed)

    order_axis = spec.frequency_hz / (speed / TWO_PI)
    top = order_axis <= cfg.spectrum_max_order
    ax, ay = spec.amplitude[:, jx], spec.amplitude[:, jy]
    d.spectrum = {"frequency": spec.frequency_hz[top], "order": order_axis[top],
                  "amplitude_x": ax[top], "amplitude_y": ay[top],
                  "forward": fwd[top], "backward": bwd[top]}
    d.lines = non_synchronous_lines(cfg, spec.frequency_hz, ax, ay, k1, speed, bin_noise, spec)

    px, py = keyed.values[:, jx].copy(), keyed.values[:, jy].copy()
    px[near_bad], py[near_bad] = np.nan, np.nan
    d.poincare_t, d.poincare_x, d.poincare_y = keyed.t, px, py

    xl, yl = lp[:, jx], lp[:, jy]
    d.orbit = _orbit_features(xl, yl, d.orders["1X"])
    d.centre_noise_um = SIGNIFICANCE * cfg.noise_floor * UM / math.sqrt(n)
    d.dc_significant = abs(d.orbit["mean_y_um"]) > d.centre_noise_um
    size = (max(float(np.ptp(xl)) / 2, cfg.noise_floor, 1e-12),
            max(float(np.ptp(yl)) / 2, cfg.noise_floor, 1e-12))
    ccfg = ClassifierConfig(scale=size, abs_tol=(NOISE_TOL_FACTOR * cfg.noise_floor,) * 2)
    points = np.stack([px, py], axis=1)
    # the spectral vote (costly) only enters QP vs chaos: computed only if not periodic
    d.motion = classify(points, signal=lambda: (yd, fs_d), speed=speed, config=ccfg)
    d.steady = _steady(px, py, size)
    return d


def subtract_runout(v: np.ndarray, theta: np.ndarray, runout: dict) -> np.ndarray:
    """``v`` minus the slow-roll waveform of each column: sum_k Re(V_k e^{ik theta}) (V_k
    in m, of A cos(k theta + phi) as the order fits give it)."""
    out = v.copy()
    for col, vectors in runout.items():
        for k, vec in vectors.items():
            out[:, col] -= (vec * np.exp(1j * k * theta)).real
    return out


def with_runout(vectors: dict, runout: dict, cols: tuple[int, int]) -> dict:
    """The order vectors (µm) before the slow-roll compensation: the runout added back."""
    if not runout:
        return vectors
    out = {}
    for name, (X, Y) in vectors.items():
        k = {"1X": 1, "2X": 2, "3X": 3}.get(name)
        rx = runout.get(cols[0], {}).get(k, 0j) * UM
        ry = runout.get(cols[1], {}).get(k, 0j) * UM
        out[name] = (X + rx, Y + ry)
    return out


def whirl_figures(d: DiscDiagnosis, fits, cols: tuple[int, int], floor: float) -> None:
    """Forward / backward whirl of each fitted order from its x and y vectors, and the
    ratios the fault classes read. With x = Re(X e^{ik theta}), y = Re(Y e^{ik theta}):
    forward |X + iY| / 2, backward |conj(X) + i conj(Y)| / 2 (rotation +x -> +y).
    Orders whose x and y are both below ``floor`` (5 sigma, µm) count 0."""
    jx, jy = cols
    for (name, _order), comp in zip(ORDERS.items(), fits):
        amp = np.asarray(comp.amplitude) * UM
        ph = np.asarray(comp.phase)
        X, Y = amp[jx] * np.exp(1j * ph[jx]), amp[jy] * np.exp(1j * ph[jy])
        if name != "1X" and max(abs(X), abs(Y)) <= floor:
            X = Y = 0j
        d.vectors[name] = (complex(X), complex(Y))
        d.whirl[name] = (abs(X + 1j * Y) / 2, abs(np.conj(X) + 1j * np.conj(Y)) / 2)
    f1, b1 = d.whirl["1X"]
    size1 = f1 + b1                                   # semi-major axis of the 1X ellipse
    f2, b2 = d.whirl["2X"]
    f3, b3 = d.whirl["3X"]
    d.ratio_2x = _ratio(f2 + b2, size1)
    d.ratio_3x = _ratio(f3 + b3, size1)
    d.reverse_fraction = _ratio(b2 + b3, f2 + b2 + f3 + b3)
    d.ellipticity_1x = _ratio(b1, f1)


def subsynchronous_whirl(fwd: np.ndarray, bwd: np.ndarray, k1: float,
                         noise: float) -> dict | None:
    """The strongest full-spectrum line between 0.35X and 0.52X that is not the exact 1/2X
    (a period-2 motion): fluid-induced whirl tracks 0.4-0.5X and is non-synchronous.
    Returns {order, forward, backward} (µm) or None if nothing is above ``noise``."""
    lo, hi = int(math.floor(0.35 * k1)), int(math.ceil(0.52 * k1)) + 1
    if hi - lo < 3 or hi >= fwd.size:
        return None
    both = np.maximum(fwd[lo:hi], bwd[lo:hi])
    k = lo + int(np.argmax(both))
    if both.max() <= noise or k in (lo, hi - 1):
        return None
    a, b, c = (np.log(np.maximum(np.maximum(fwd[i], bwd[i]), 1e-300)) for i in (k - 1, k, k + 1))
    den = a - 2 * b + c
    peak = k + (0.5 * (a - c) / den if den < 0 else 0.0)
    if abs(peak - 0.5 * k1) < 0.6:                 # the exact 1/2X: synchronous, not a whirl
        return None
    return {"order": float(peak / k1), "forward": float(fwd[k]), "backward": float(bwd[k])}


def whirl_growth(x: np.ndarray, y: np.ndarray, fs: float, omega: float) -> float:
    """The forward whirl amplitude at ``omega`` (rad/s) over the second half of the window
    divided by that over the first half (Hann-weighted single-frequency transforms of
    x + iy): 1 for a steady whirl, above 1 for a growing one."""
    h = x.size // 2
    if h < 8:
        return math.nan
    w = np.hanning(h)
    t = np.arange(h) / fs
    kern = w * np.exp(-1j * omega * t)
    z = x + 1j * y
    a1 = abs(np.dot(kern, z[:h]))
    a2 = abs(np.dot(kern, z[h:2 * h]))
    return float(a2 / a1) if a1 > 0 else math.nan


def non_synchronous_lines(cfg: DiagnosisConfig, freq, ax, ay, k1: float, speed: float,
                          bin_noise: float, spec) -> list[SpectralLine]:
    """Strongest lines away from every k/1, k/2, k/3 order (non-synchronous), up to
    ``spectrum_max_order``; searched on the larger of x and y per bin (one search),
    each line named by its larger channel."""
    if cfg.n_lines == 0:
        return []
    idx = np.arange(freq.size)
    keep = freq <= cfg.spectrum_max_order * speed / TWO_PI
    for q in (1, 2, 3):
        keep &= _nearest_grid(idx, k1 / q) > LINE_GUARD_BINS
    both = np.maximum(ax, ay)
    level = max(bin_noise, LINE_DYNAMIC_RANGE * float(both[1:].max(initial=0.0)))
    amp = np.where(keep & (both > level), both, 0.0)
    if not amp.any():
        return []
    out = []
    for line in dominant_lines(replace(spec, amplitude=amp), n=cfg.n_lines,
                               min_rel=0.01):
        k = int(np.argmin(np.abs(freq - line.frequency_hz)))
        out.append(SpectralLine(line.frequency_hz, float(line.order), line.amplitude,
                                "x" if ax[k] >= ay[k] else "y"))
    return out


def _ratio(a: float, b: float) -> float:
    return a / b if b > 0 and math.isfinite(b) else math.nan


def near_invalid(times: np.ndarray, t: np.ndarray, bad: np.ndarray, reach: int = 2) -> np.ndarray:
    """True for query times within ``reach`` samples of an invalid sample."""
    if not bad.any() or times.size == 0:
        return np.zeros(times.size, dtype=bool)
    i = np.clip(np.searchsorted(t, times), 0, t.size - 1)
    cum = np.r_[0, np.cumsum(bad)]
    lo, hi = np.clip(i - reach, 0, t.size), np.clip(i + reach + 1, 0, t.size)
    return (cum[hi] - cum[lo]) > 0


def around(t: np.ndarray, times: np.ndarray, half_width: int) -> np.ndarray:
    """Indices of the samples within ``half_width`` samples of each query time, in order.

    The keyphasor spline is fitted on these segments only: a not-a-knot cubic spline
    is local (a sample's influence decays by ~0.27 per sample), so 12 samples either
    side reproduce the spline of the whole window to ~1e-7 relative, at a tenth of the
    cost; the wide gaps between segments are bridged by single cubics that no query
    falls in.
    """
    centre = np.searchsorted(t, times)
    idx = (centre[:, None] + np.arange(-half_width, half_width + 1)[None, :]).ravel()
    return np.unique(np.clip(idx, 0, t.size - 1))


def _peak_near(amp: np.ndarray, k: float) -> float:
    """Largest amplitude within one bin of fractional bin ``k``."""
    lo, hi = int(math.floor(k)) - 1, int(math.ceil(k)) + 2
    lo, hi = max(lo, 0), min(hi, amp.size)
    return float(amp[lo:hi].max()) if hi > lo else math.nan


def _nearest_grid(idx: np.ndarray, spacing: float) -> np.ndarray:
    r = idx / spacing
    return np.abs(r - np.rint(r)) * spacing


@lru_cache(maxsize=16)
def _butter_sos(cutoff_hz: float, fs: float) -> np.ndarray:
    return butter(8, cutoff_hz, fs=fs, output="sos")


def lowpass(v: np.ndarray, fs: float, cutoff_hz: float) -> np.ndarray:
    """Zero-phase 8th-order Butterworth low-pass of the columns (none above 0.4 fs):
    flat to 2 % at 10X for a 12X cutoff, -80 dB where decimation would fold into 10X.
    The design is cached on the cutoff rounded to 0.1 % (a steady speed reuses it)."""
    if cutoff_hz >= 0.4 * fs or v.shape[0] < 64:
        return v
    return sosfiltfilt(_butter_sos(float(f"{cutoff_hz:.3g}"), float(fs)), v, axis=0)


def _orbit_features(x: np.ndarray, y: np.ndarray, one_x: OrderFigures) -> dict:
    """Orbit-shape features of the (low-passed) y probe, µm or dimensionless.

    Extents are measured from the static position (probe zero), +y towards the
    convex point: ``flattening`` = (−y extent − +y extent) / (sum), > 0 when the
    convex-point side is flattened; ``dc_shift`` = mean y / 1X amplitude (< 0:
    pushed away from the convex point); ``clipping`` = how far the +y peak falls
    short of the mean + 1X sinusoid, minus the same at −y, over 1X (> 0: the top
    is clipped more than the bottom); ``top_dwell`` / ``bottom_dwell`` = time
    fraction in the upper / lower 10 % of the y range.
    """
    a1 = one_x.amplitude_y
    ymu, xmu = y * UM, x * UM
    mean = float(ymu.mean())
    top, bottom = float(ymu.max()), float(-ymu.min())
    span = top + bottom
    band = TOP_BAND * span
    return {
        "mean_y_um": mean,
        "mean_x_um": float(xmu.mean()),
        "dc_shift": _ratio(mean, a1),
        "extent_top_um": top,
        "extent_bottom_um": bottom,
        "extent_x_um": float(np.ptp(xmu)) / 2,
        "flattening": _ratio(bottom - top, span),
        "clipping": _ratio((mean + a1 - top) - (-bottom - (mean - a1)), a1),
        "top_dwell": float(np.mean(ymu >= top - band)) if span > 0 else math.nan,
        "bottom_dwell": float(np.mean(ymu <= -bottom + band)) if span > 0 else math.nan,
    }


def _steady(px: np.ndarray, py: np.ndarray, size: tuple[float, float]) -> bool:
    """False when the Poincaré points drift (first and second half means differ by more
    than STEADY_DRIFT of the orbit size): a transient, not a steady motion."""
    ok = np.isfinite(px) & np.isfinite(py)
    n = int(ok.sum())
    if n < 8:
        return True
    h = n // 2
    p = np.stack([px[ok] / size[0], py[ok] / size[1]], axis=1)
    return bool(np.linalg.norm(p[:h].mean(axis=0) - p[h:].mean(axis=0)) <= STEADY_DRIFT)
