"""Keyphasor-referenced 1X tracking, shaft centreline and full-spectrum cascades over
a speed change (run-ups, coast-downs): the data behind Bode, polar, centreline and
full-spectrum cascade plots (ISO 13373-3, API 684 conventions). Pure numpy.

Shaft angle: an instrument knows the shaft angle only through the once-per-rev
keyphasor, so the angle of a sample is interpolated linearly in time between the
two marks around it (θ = 0 at each mark, 2π per revolution). Over a ramp the
true angle is quadratic within a revolution; the error of the linear
interpolation is below α T² / 8 (α the acceleration, T the revolution period:
4e-4 rad at 20 rad/s² and 500 rad/s), far below a degree.

1X vector: over each window of ``revolutions`` whole revolutions (mark to mark),
the least-squares fit ``c + a cos θ + b sin θ`` per channel, i.e. a synchronous
tracking filter whose bandwidth is one bin of the window. The complex 1X vector
is ``V = a - i b`` (so that the 1X signal is ``Re(V e^{iθ})``), its amplitude
``|V|`` (zero-to-peak) and its **phase lag** ``φ = -arg V`` in degrees, in
[0, 360): the angle the shaft turns from the keyphasor mark to the next positive
peak of the 1X signal of that probe (``A cos(θ - φ)``), the Bently/API 684
convention. Over a resonance the lag grows by about 180°, 90° of it at the
critical speed. ``c`` is the mean position of the window: the shaft centreline.

Whirl direction: rotation about +z from +x to +y; with ``z = x + i y`` forward
whirl is a positive frequency (see :mod:`rotor_rub_sim.signals.spectrum`).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rotor_rub_sim.signals.spectrum import full_spectrum


def keyphasor_angle(t: np.ndarray, keys: np.ndarray) -> np.ndarray:
    """Shaft angle (rad, unwrapped, 0 at ``keys[0]``) of the times ``t``, linear in
    time between consecutive keyphasor marks; outside the marks the first / last
    revolution's rate is extrapolated. Needs at least two marks."""
    keys = np.asarray(keys, float)
    if len(keys) < 2:
        raise ValueError("keyphasor_angle needs at least two keyphasor marks")
    t = np.asarray(t, float)
    rev = np.interp(t, keys, np.arange(len(keys), dtype=float))
    lo, hi = t < keys[0], t > keys[-1]
    rev[lo] = (t[lo] - keys[0]) / (keys[1] - keys[0])
    rev[hi] = len(keys) - 1 + (t[hi] - keys[-1]) / (keys[-1] - keys[-2])
    return 2.0 * np.pi * rev


def phase_lag_deg(vector: np.ndarray) -> np.ndarray:
    """Phase lag (deg, [0, 360)) of complex 1X vectors ``V`` (signal ``Re(V e^{iθ})``)."""
    return np.mod(-np.degrees(np.angle(vector)), 360.0)


@dataclass(frozen=True)
class OneXTrack:
    """1X vectors and mean positions of several channels, one row per window.

    t: window mid-times (s); speed: 2π × revolutions / window duration (rad/s, from
    the keyphasor); vector: complex 1X vectors (w, channels), signal unit;
    mean: mean of each channel over the window (w, channels); channels: names.
    """

    t: np.ndarray
    speed: np.ndarray
    vector: np.ndarray
    mean: np.ndarray
    channels: tuple

    @property
    def amplitude(self) -> np.ndarray:
        """Zero-to-peak 1X amplitude (w, channels), signal unit."""
        return np.abs(self.vector)

    @property
    def phase_lag_deg(self) -> np.ndarray:
        """Phase lag (w, channels), deg in [0, 360)."""
        return phase_lag_deg(self.vector)

    def unwrapped_lag_deg(self) -> np.ndarray:
        """Phase lag unwrapped along the windows (continuous through 360°), deg."""
        lag = np.radians(self.phase_lag_deg)
        return np.degrees(np.unwrap(lag, axis=0)) if len(lag) else lag

    def column(self, name: str) -> int:
        return self.channels.index(name)

    def __len__(self) -> int:
        return len(self.t)


def track_1x(t: np.ndarray, signals: np.ndarray, keys: np.ndarray,
             channels: tuple | None = None, revolutions: int = 1,
             step: int = 1) -> OneXTrack:
    """1X vectors and mean positions over windows of ``revolutions`` whole revolutions.

    Args:
        t: sample times (s), increasing.
        signals: (n,) or (n, channels) samples.
        keys: keyphasor mark times (s); windows run from mark i to mark i + revolutions,
            stepping ``step`` marks; only windows fully inside the samples are used.
        channels: names of the columns (default ``ch0, ch1, ...``).
    """
    t = np.asarray(t, float)
    data = np.asarray(signals, float)
    data = data[:, None] if data.ndim == 1 else data
    names = tuple(channels) if channels is not None else \
        tuple(f"ch{i}" for i in range(data.shape[1]))
    keys = np.asarray(keys, float)
    keys = keys[(keys >= t[0]) & (keys <= t[-1])] if len(t) else keys
    if revolutions < 1 or step < 1:
        raise ValueError("revolutions and step must be >= 1")
    rows_t, rows_w, rows_v, rows_m = [], [], [], []
    if len(keys) > revolutions:
        theta = keyphasor_angle(t, keys)
        bounds = np.searchsorted(t, keys)
        for i in range(0, len(keys) - revolutions, step):
            s0, s1 = bounds[i], bounds[i + revolutions]
            if s1 - s0 < 8:
                continue
            th = theta[s0:s1]
            basis = np.column_stack([np.ones_like(th), np.cos(th), np.sin(th)])
            coef = np.linalg.lstsq(basis, data[s0:s1], rcond=None)[0]
            duration = keys[i + revolutions] - keys[i]
            rows_t.append(0.5 * (keys[i] + keys[i + revolutions]))
            rows_w.append(2.0 * np.pi * revolutions / duration)
            rows_v.append(coef[1] - 1j * coef[2])
            rows_m.append(coef[0])
    nc = data.shape[1]
    return OneXTrack(np.array(rows_t), np.array(rows_w),
                     np.array(rows_v).reshape(-1, nc), np.array(rows_m).reshape(-1, nc), names)


@dataclass(frozen=True)
class FullCascade:
    """Full spectra of consecutive windows of an orbit: frequency (f,) Hz signed
    (negative = backward whirl, positive = forward), amplitude (w, f) in the input unit
    (circle radius of each whirl component), t and speed (w,) of each window centre."""

    t: np.ndarray
    speed: np.ndarray
    frequency_hz: np.ndarray
    amplitude: np.ndarray


def full_cascade(t: np.ndarray, x: np.ndarray, y: np.ndarray, sample_rate: float,
                 speed_at, window_s: float = 0.1, overlap: float = 0.5,
                 max_hz: float | None = None) -> FullCascade:
    """Hann full spectra (forward and backward whirl) of ``window_s`` windows of the
    orbit ``x + i y``; ``speed_at(times)`` gives the running speed of the window centres."""
    n = max(16, int(round(window_s * sample_rate)))
    step = max(1, int(round(n * (1.0 - overlap))))
    rows, mids = [], []
    freq = None
    for s in range(0, max(len(x) - n + 1, 0), step):
        fs = full_spectrum(x[s:s + n], y[s:s + n], sample_rate)
        f = fs.forward.frequency_hz
        if freq is None:
            freq = np.r_[-f[:0:-1], f]
        rows.append(np.r_[fs.backward.amplitude[:0:-1], fs.forward.amplitude])
        mids.append(t[s + n // 2])
    if freq is None:
        freq = np.zeros(0)
    amp = np.array(rows) if rows else np.zeros((0, len(freq)))
    if max_hz is not None and len(freq):
        sel = np.abs(freq) <= max_hz
        freq, amp = freq[sel], amp[:, sel]
    mids = np.array(mids)
    return FullCascade(mids, np.asarray(speed_at(mids), float) if len(mids) else mids,
                       freq, amp)


__all__ = ["FullCascade", "OneXTrack", "full_cascade", "keyphasor_angle", "phase_lag_deg",
           "track_1x"]
