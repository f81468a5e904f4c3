"""Windowed amplitude spectra, full (whirl-direction) spectra, dominant lines and
synchronous-order (1X, 2X, 1/2X, ...) amplitude and phase.

Amplitude convention: every spectrum is coherent-gain corrected, so a sine of
amplitude ``A`` whose frequency falls on a bin reads ``A`` at that bin, in the
unit of the input (``Spectrum.in_micrometres()`` converts metres to µm). Off
bin, the raw bin reads low by the window's scalloping loss (Hann: at most
15.1 %, 1.42 dB); :func:`dominant_lines` removes that loss by refining each
peak on the window's own frequency response.

Orders: with a running speed ``speed`` (rad/s) the order of a frequency ``f``
(Hz) is ``f / (speed / 2π)``; 1X is the running frequency.

Whirl direction: the shaft turns about +z from +x toward +y, so with
``z = x + i y`` forward whirl is ``exp(+iωt)`` (positive frequency) and
backward whirl ``exp(-iωt)``.

>>> import numpy as np
>>> fs, f = 1000.0, 50.0
>>> t = np.arange(1000) / fs
>>> spec = amplitude_spectrum(2e-6 * np.cos(2 * np.pi * f * t), fs)
>>> round(float(spec.in_micrometres().amplitude[50]), 6)
2.0
"""
from __future__ import annotations

import cmath
import math
from dataclasses import dataclass, replace
from functools import lru_cache
from typing import Sequence, Union

import numpy as np
from scipy.optimize import brentq
from scipy.signal import find_peaks, get_window

WindowSpec = Union[str, tuple]
#: Orders extracted by :func:`synchronous_orders` unless told otherwise.
DEFAULT_ORDERS: tuple[float, ...] = (1.0, 2.0, 3.0, 1.0 / 2.0, 1.0 / 3.0)


@dataclass(frozen=True)
class Spectrum:
    """One-sided amplitude spectrum.

    Attributes:
        frequency_hz: bin frequencies, Hz, shape ``(n_freq,)``.
        amplitude: coherent-gain corrected amplitude in ``unit``, shape
            ``(n_freq,)`` or ``(n_freq, n_channels)``.
        window: the scipy window spec used (``"hann"``, ``"boxcar"``, ...).
        n_samples: samples in the transformed record (sets the bin width).
        speed: running speed, rad/s, or None.
        unit: unit of ``amplitude`` (``""`` = the unit of the input).
    """

    frequency_hz: np.ndarray
    amplitude: np.ndarray
    window: WindowSpec
    n_samples: int
    speed: float | None = None
    unit: str = ""

    @property
    def order(self) -> np.ndarray | None:
        """``frequency_hz / (speed / 2π)`` if a speed was given, else None."""
        return _orders(self.frequency_hz, self.speed)

    @property
    def resolution_hz(self) -> float:
        """Bin width, Hz."""
        return float(self.frequency_hz[1] - self.frequency_hz[0])

    def in_micrometres(self) -> "Spectrum":
        """The same spectrum with the amplitude of a metre input in µm."""
        return replace(self, amplitude=self.amplitude * 1e6, unit="um")


@dataclass(frozen=True)
class FullSpectrum:
    """Full spectrum of an orbit ``x + i y``: forward and backward whirl.

    ``forward.amplitude[k]`` is the radius of the circular orbit component
    turning +x → +y at ``frequency_hz[k]``, ``backward.amplitude[k]`` the one
    turning the other way. The static offset ``|mean(x + i y)|`` (zero when the
    mean is removed) is put in ``forward`` at 0 Hz; ``backward`` is 0 there.
    """

    forward: Spectrum
    backward: Spectrum

    def in_micrometres(self) -> "FullSpectrum":
        """Both halves converted from metres to µm."""
        return FullSpectrum(self.forward.in_micrometres(), self.backward.in_micrometres())


@dataclass(frozen=True)
class Line:
    """A spectral line: refined frequency (Hz), amplitude (spectrum unit), order."""

    frequency_hz: float
    amplitude: float
    order: float | None


@dataclass(frozen=True)
class OrderComponent:
    """Synchronous component ``amplitude * cos(order * θ + phase)``.

    ``θ`` is the shaft angle measured from the keyphasor (θ = 0 at the key
    time); ``amplitude`` is in the signal unit (an array for multi-channel
    input), ``phase`` in rad, wrapped to (-π, π].
    """

    order: float
    amplitude: float | np.ndarray
    phase: float | np.ndarray


@lru_cache(maxsize=32)
def _window_cached(window: WindowSpec, n: int) -> np.ndarray:
    w = get_window(window, n, fftbins=True)
    w.flags.writeable = False     # shared between calls
    return w


def _window(window: WindowSpec, n: int) -> np.ndarray:
    """Periodic (DFT-even) window, so that on-bin sines are read exactly (cached: sweeps
    and the live diagnosis ask for the same few lengths again and again)."""
    try:
        return _window_cached(window, n)
    except TypeError:            # an unhashable window spec (e.g. a list)
        return get_window(window, n, fftbins=True)


def _orders(frequency_hz, speed: float | None):
    """Order of a frequency (Hz) at running speed ``speed`` (rad/s); None without speed."""
    return None if speed is None else frequency_hz / (speed / (2.0 * np.pi))


def _prepare(signal: np.ndarray, window: WindowSpec, remove_mean: bool):
    data = np.asarray(signal)
    if data.ndim not in (1, 2) or data.shape[0] < 4:
        raise ValueError("signal must be (n_samples,) or (n_samples, n_channels), n_samples >= 4")
    if remove_mean:
        data = data - data.mean(axis=0)
    w = _window(window, data.shape[0])
    w_shaped = w if data.ndim == 1 else w[:, None]
    return data * w_shaped, w.sum()


def amplitude_spectrum(signal: np.ndarray, sample_rate: float, window: WindowSpec = "hann",
                       speed: float | None = None, *, remove_mean: bool = True) -> Spectrum:
    """One-sided amplitude spectrum of a real signal.

    Args:
        signal: samples along axis 0, shape ``(n,)`` or ``(n, n_channels)``, any unit.
        sample_rate: Hz.
        window: scipy window spec (periodic form is used), e.g. ``"hann"``, ``"boxcar"``.
        speed: running speed, rad/s, to fill ``order``.
        remove_mean: subtract the mean first (keeps a static offset out of the
            low bins).

    Returns:
        :class:`Spectrum`: ``amplitude = 2 |X_k| / Σw`` (``|X_k| / Σw`` at 0 Hz
        and at Nyquist), so a sine of amplitude ``A`` on a bin reads ``A``.
    """
    windowed, gain = _prepare(signal, window, remove_mean)
    n = windowed.shape[0]
    amplitude = 2.0 * np.abs(np.fft.rfft(windowed, axis=0)) / gain
    amplitude[0] /= 2.0
    if n % 2 == 0:
        amplitude[-1] /= 2.0
    freq = np.fft.rfftfreq(n, 1.0 / sample_rate)
    return Spectrum(freq, amplitude, window, n, speed)


def full_spectrum(x: np.ndarray, y: np.ndarray, sample_rate: float, window: WindowSpec = "hann",
                  speed: float | None = None, *, remove_mean: bool = True) -> FullSpectrum:
    """Forward / backward whirl amplitudes of the orbit ``x(t) + i y(t)``.

    Args:
        x, y: orbit coordinates, shape ``(n,)``, same unit.
        sample_rate: Hz.
        window, speed, remove_mean: as in :func:`amplitude_spectrum`.

    Returns:
        :class:`FullSpectrum` on the bins ``0 .. floor(n/2)``: a forward circle
        of radius ``R`` reads ``R`` in ``forward`` only; the ellipse
        ``(a cos ωt, b sin ωt)`` reads ``(a+b)/2`` forward and ``|a-b|/2`` backward.
    """
    z, n = orbit_dft(x, y, window, remove_mean=remove_mean)
    k = np.arange(n // 2 + 1)
    forward, backward = whirl_lines(z, k)
    freq = k * (sample_rate / n)
    return FullSpectrum(Spectrum(freq, forward, window, n, speed),
                        Spectrum(freq, backward, window, n, speed))


def orbit_dft(x: np.ndarray, y: np.ndarray, window: WindowSpec = "hann", *,
              remove_mean: bool = True) -> tuple[np.ndarray, int]:
    """(DFT of the windowed orbit x + i y divided by the window's sum, n): line k is the
    forward whirl at +k bins, line -k the backward (:func:`full_spectrum`)."""
    windowed, gain = _prepare(np.asarray(x) + 1j * np.asarray(y), window, remove_mean)
    return np.fft.fft(windowed) / gain, windowed.shape[0]


def whirl_lines(z: np.ndarray, k: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(forward, backward) whirl amplitudes at the bins ``k`` (0, 1, ...) of an orbit's
    DFT ``z`` (:func:`orbit_dft`): |z[k]| and |z[-k]|, no backward line at 0 Hz."""
    forward = np.abs(z[k])
    backward = np.abs(z[-k])
    backward[0] = 0.0
    return forward, backward


@lru_cache(maxsize=32)
def _window_lines(window: WindowSpec, n: int) -> tuple[tuple[float, complex], ...] | None:
    """The non-zero DFT bins (signed index k, value / W(0)) of a periodic window with few
    of them (the cosine-sum windows: boxcar 1, Hann 3, Blackman 5), else None."""
    w = _window(window, n)
    lines = np.fft.fft(w)
    keep = np.flatnonzero(np.abs(lines) > 1e-12 * np.abs(lines).max())
    if len(keep) > 16:
        return None
    k = np.where(keep > n // 2, keep - n, keep).astype(float)
    return tuple(zip(k.tolist(), (lines[keep] / w.sum()).tolist()))


def _window_gain(w: np.ndarray, delta: float, window: WindowSpec | None = None) -> float:
    """|W(δ)| / W(0): the window's response to a sine ``delta`` bins off centre.

    With ``window`` (its spec) a cosine-sum window is summed from its few DFT lines,
    W(δ) = 1/N Σ_k Ŵ_k D_N(δ - k) with the Dirichlet kernel D_N (the same value to
    round-off in O(1) instead of O(N)); otherwise the DTFT sum over the samples.
    """
    n = w.size
    lines = None
    if window is not None:
        try:
            lines = _window_lines(window, n)
        except TypeError:
            lines = None
    if lines is None:
        m = np.arange(n)
        return float(np.abs(np.sum(w * np.exp(-2j * np.pi * delta * m / n))) / w.sum())
    # D_N(x) = exp(-i pi x (N-1)/N) sin(pi x) / sin(pi x / N), N at x = 0; scalar
    # arithmetic: a handful of lines, called ~20 times per refined peak
    acc = 0j
    for k, c in lines:
        x = delta - k
        mag = float(n) if abs(x) < 1e-12 else math.sin(math.pi * x) / math.sin(math.pi * x / n)
        acc += c * mag * cmath.exp(-1j * math.pi * x * (n - 1) / n)
    return abs(acc) / n


def _refine_peak(amp: np.ndarray, k: int, w: np.ndarray,
                 window: WindowSpec | None = None) -> tuple[float, float]:
    """Offset (bins) and gain correction of the line peaking at bin ``k``.

    The ratio of the larger neighbour to the peak, ``|W(1-δ)| / |W(δ)|``, is
    inverted on the window's own transform, which is exact for an isolated
    sine (for Hann it reproduces δ = (2r-1)/(1+r)).
    """
    left, right = amp[k - 1] if k > 0 else 0.0, amp[k + 1] if k + 1 < amp.size else 0.0
    side = 1.0 if right >= left else -1.0
    ratio = max(right, left) / amp[k]

    def mismatch(d: float) -> float:
        return _window_gain(w, 1.0 - d, window) - ratio * _window_gain(w, d, window)

    if mismatch(0.0) >= 0.0:
        delta = 0.0
    elif mismatch(0.5) <= 0.0:
        delta = 0.5
    else:
        delta = brentq(mismatch, 0.0, 0.5, xtol=1e-12)
    return side * delta, _window_gain(w, delta, window)


def dominant_lines(spec: Spectrum, n: int = 5, min_rel: float = 0.05,
                   channel: int | None = None) -> list[Line]:
    """The ``n`` strongest spectral lines, strongest first.

    Peaks are local maxima at least ``min_rel`` times the largest amplitude
    (0 Hz excluded). Each is refined on the window's frequency response from
    the ratio of its two largest bins (see :func:`_refine_peak`): the frequency
    to a small fraction of a bin and the amplitude free of scalloping loss, for
    lines several bins apart.

    Args:
        spec: a :class:`Spectrum` (``full.forward`` / ``full.backward`` work too).
        n: maximum number of lines.
        min_rel: threshold relative to the largest amplitude.
        channel: column of a multi-channel spectrum.
    """
    amp = spec.amplitude if channel is None else spec.amplitude[:, channel]
    if amp.ndim != 1:
        raise ValueError("multi-channel spectrum: pass channel=")
    amp = amp.copy()
    amp[0] = 0.0
    if not np.any(amp > 0.0):
        return []
    peaks, _ = find_peaks(np.r_[0.0, amp, 0.0], height=min_rel * amp.max())
    peaks = peaks - 1
    peaks = peaks[np.argsort(amp[peaks])[::-1][:n]]
    w = _window(spec.window, spec.n_samples)
    df = spec.frequency_hz[1] - spec.frequency_hz[0]
    lines = []
    for k in peaks:
        delta, gain = _refine_peak(amp, int(k), w, spec.window)
        freq = spec.frequency_hz[k] + delta * df
        order = _orders(float(freq), spec.speed)
        lines.append(Line(float(freq), float(amp[k] / gain), order))
    return lines


def _shaft_angle(n: int, sample_rate: float, speed: float, t0: float, key_time: float,
                 theta: np.ndarray | None) -> np.ndarray:
    if theta is not None:
        return np.asarray(theta, dtype=float)
    return speed * (t0 + np.arange(n) / sample_rate - key_time)


def _fit(x: np.ndarray, theta: np.ndarray, orders: Sequence[float]) -> list[OrderComponent]:
    """Least squares of ``x`` on ``1, cos(kθ), sin(kθ)`` for each order ``k``."""
    columns = [np.ones_like(theta)]
    for k in orders:
        columns += [np.cos(k * theta), np.sin(k * theta)]
    A = np.stack(columns, axis=1)
    # normal equations: the columns are near-orthogonal on any record of a few periods
    # (cond(AᵀA) ~ 2), so this is the least-squares solution to round-off at a fraction
    # of an SVD's cost; short or degenerate records take the SVD
    AtA = A.T @ A
    if len(theta) >= 8 * A.shape[1] and np.linalg.cond(AtA) < 1e6:
        coef = np.linalg.solve(AtA, A.T @ x)
    else:
        coef = np.linalg.lstsq(A, x, rcond=None)[0]
    result = []
    for i, k in enumerate(orders):
        a, b = coef[1 + 2 * i], coef[2 + 2 * i]
        result.append(OrderComponent(float(k), _scalar(np.hypot(a, b)), _scalar(np.arctan2(-b, a))))
    return result


def _scalar(value: np.ndarray) -> float | np.ndarray:
    return float(value) if np.ndim(value) == 0 else value


def synchronous_orders(x: np.ndarray, sample_rate: float, speed: float,
                       orders: Sequence[float] = DEFAULT_ORDERS, *, t0: float = 0.0,
                       key_time: float = 0.0,
                       theta: np.ndarray | None = None) -> list[OrderComponent]:
    """Amplitude and phase of several synchronous orders, fitted jointly.

    Least squares fit of ``c + Σ_k [a_k cos(kθ) + b_k sin(kθ)]`` over the
    whole record; ``A_k = hypot(a_k, b_k)``, ``φ_k = atan2(-b_k, a_k)`` so that
    ``A cos(kθ + φ)`` returns ``(A, φ)``. Exact (to rounding) for a signal made
    of these orders and a constant, on any record of a few revolutions or more.

    Args:
        x: samples, shape ``(n,)`` or ``(n, n_channels)``, any unit.
        sample_rate: Hz; sample ``j`` is at ``t0 + j / sample_rate`` s.
        speed: running speed Ω, rad/s (constant; pass ``theta`` for a ramp).
        orders: orders to fit (1, 2, 3, 1/2, 1/3 by default).
        t0: time of the first sample, s.
        key_time: a keyphasor time, s (θ = Ω (t - key_time), θ ≡ 0 there).
        theta: shaft angle of each sample, rad, from the keyphasor; overrides
            ``speed`` / ``t0`` / ``key_time``.
    """
    data = np.asarray(x, dtype=float)
    th = _shaft_angle(data.shape[0], sample_rate, speed, t0, key_time, theta)
    return _fit(data, th, list(orders))


def order_amplitude(x: np.ndarray, sample_rate: float, speed: float, order: float = 1.0, *,
                    t0: float = 0.0, key_time: float = 0.0,
                    theta: np.ndarray | None = None) -> OrderComponent:
    """Amplitude and phase of one synchronous order (a tracking filter).

    Least squares fit of ``c + a cos(kθ) + b sin(kθ)`` over the record. The
    sampled cos/sin of distinct orders are orthogonal over a record spanning a
    whole number of periods of every component (whole revolutions for integer
    orders, multiples of n revolutions for 1/n), so the result is then exact
    whatever else the signal holds; on other records the other components leak
    in as in any finite-window estimate. Arguments as :func:`synchronous_orders`.

    >>> import numpy as np
    >>> fs, w = 1000.0, 2 * np.pi * 10.0
    >>> t = np.arange(1000) / fs
    >>> c = order_amplitude(3 * np.cos(w * t + 0.5) + np.cos(2 * w * t), fs, w)
    >>> round(c.amplitude, 9), round(c.phase, 9)
    (3.0, 0.5)
    """
    return synchronous_orders(x, sample_rate, speed, (order,), t0=t0, key_time=key_time,
                              theta=theta)[0]
