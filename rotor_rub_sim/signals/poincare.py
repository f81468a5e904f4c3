"""Poincaré sections at an exact shaft phase, from a known speed law or from
sampled signals, and once-per-revolution keyphasor sampling.

The paper's section (and the spec's) is stroboscopic: points where the shaft
angle θ(t) passes ``phase`` (mod 2π), θ increasing, i.e. ``t_k = t_0 + 2πk/Ω``
at constant speed. Sampled signals are evaluated there by a cubic Hermite
interpolant when their time derivatives are known (error O(h⁴) with the
interpolant matching value and slope at every sample), else by a not-a-knot
cubic spline (also O(h⁴)); a linear interpolant (O(h²)) would put a visible
spurious spread on a 1T section.

>>> import numpy as np
>>> section_times(0.0, 2 * np.pi, 0.0, 3.0)
array([0., 1., 2., 3.])
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.interpolate import CubicHermiteSpline, CubicSpline

TWO_PI = 2.0 * np.pi


@dataclass(frozen=True)
class PoincareSection:
    """Points of a section: times (s), displacements and velocities there.

    ``y`` and ``ydot`` have shape ``(n_points,)`` or ``(n_points, n_channels)``
    like the sampled inputs, in their units (m, m/s).
    """

    t: np.ndarray
    y: np.ndarray
    ydot: np.ndarray


@dataclass(frozen=True)
class KeyphasorSamples:
    """Once-per-revolution samples: times (s) and signal values there."""

    t: np.ndarray
    values: np.ndarray


def _forward_interval(speed: float, accel: float, span: float) -> tuple[float, float] | None:
    """Sub-interval of ``[0, span]`` (time since t0, s) where Ω(τ) = speed + accel τ ≥ 0
    and θ advances; None if there is none."""
    if accel == 0.0:
        lo, hi = (0.0, span) if speed > 0.0 else (0.0, -1.0)
    elif accel > 0.0:
        lo, hi = max(-speed / accel, 0.0), span
    else:
        lo, hi = 0.0, min(-speed / accel, span)
    return (lo, hi) if hi > lo else None


def section_times(theta0: float, speed: float, t0: float, t1: float, phase: float = 0.0,
                  accel: float = 0.0) -> np.ndarray:
    """Times in ``[t0, t1]`` at which θ(t) ≡ ``phase`` (mod 2π), θ increasing.

    θ(t) = θ0 + Ω (t - t0) + ½ Ω̇ (t - t0)², the speed law of a constant-rate
    ramp. Crossings are taken only while the shaft turns forward (Ω(t) ≥ 0), so a
    coast-down that stops inside the interval gives the crossings before the
    stop, and a run-up from rest those after it.

    Args:
        theta0: shaft angle at ``t0``, rad (not necessarily wrapped).
        speed: Ω at ``t0``, rad/s.
        t0, t1: interval, s.
        phase: section phase, rad.
        accel: Ω̇, rad/s².

    Returns:
        Increasing array of times, s (closed-form roots, exact to rounding).
    """
    interval = _forward_interval(speed, accel, t1 - t0)
    if interval is None:
        return np.empty(0)
    lo, hi = interval
    theta_lo = theta0 + speed * lo + 0.5 * accel * lo**2
    theta_hi = theta0 + speed * hi + 0.5 * accel * hi**2
    m = np.arange(np.ceil((theta_lo - phase) / TWO_PI), np.floor((theta_hi - phase) / TWO_PI) + 1)
    d = phase + TWO_PI * m - theta_lo
    w_lo = speed + accel * lo
    denom = w_lo + np.sqrt(np.maximum(w_lo**2 + 2.0 * accel * d, 0.0))
    tau = np.divide(2.0 * d, denom, out=np.zeros_like(d), where=denom > 0.0)
    return t0 + lo + np.clip(tau, 0.0, hi - lo)


def sample_at(times: np.ndarray, t: np.ndarray, values: np.ndarray,
              dvalues: np.ndarray | None = None) -> np.ndarray:
    """Values of sampled signals at arbitrary times.

    Args:
        times: query times, s, inside ``[t[0], t[-1]]`` (outside: extrapolated).
        t: sample times, s, increasing, shape ``(n,)``.
        values: samples, shape ``(n,)`` or ``(n, n_channels)``.
        dvalues: time derivatives of ``values`` (same shape, unit/s). Given:
            piecewise cubic Hermite (matches value and slope at every sample).
            None: not-a-knot cubic spline through the values.

    Returns:
        Array of shape ``times.shape + values.shape[1:]``.
    """
    if dvalues is None:
        interp = CubicSpline(t, values, axis=0)
    else:
        interp = CubicHermiteSpline(t, values, dvalues, axis=0)
    return interp(np.asarray(times, dtype=float))


def _phase_crossings(t: np.ndarray, theta: np.ndarray, phase: float) -> np.ndarray:
    """Times where the sampled, unwrapped θ(t) passes phase + 2πm upward.

    Bracketed by samples, then located on the not-a-knot cubic spline of θ by
    Newton's method (exact for a constant-rate ramp, where θ is quadratic).
    """
    unwrapped = np.unwrap(theta)
    turns = np.floor((unwrapped - phase) / TWO_PI)
    spline = CubicSpline(t, unwrapped)
    i = np.flatnonzero(np.diff(turns) > 0)
    target = phase + TWO_PI * turns[i + 1]
    th0, th1 = spline(t[i]), spline(t[i + 1])
    tau = t[i] + (target - th0) / (th1 - th0) * (t[i + 1] - t[i])
    for _ in range(8):
        tau = np.clip(tau - (spline(tau) - target) / spline(tau, 1), t[i], t[i + 1])
    return tau


def poincare_from_samples(t: np.ndarray, theta: np.ndarray, y: np.ndarray,
                          ydot: np.ndarray | None = None, phase: float = 0.0) -> PoincareSection:
    """Poincaré points at the exact phase crossings of a sampled shaft angle.

    Args:
        t: sample times, s, increasing, shape ``(n,)``.
        theta: shaft angle at the samples, rad (wrapped or not: it is unwrapped,
            which needs less than π per sample).
        y: displacements, shape ``(n,)`` or ``(n, n_channels)``, m.
        ydot: velocities, same shape, m/s. Given: ``y`` by cubic Hermite and
            ``ydot`` by cubic spline; None: both from the cubic spline of ``y``
            (``ydot`` as its derivative, one order less accurate).
        phase: section phase, rad.

    Returns:
        :class:`PoincareSection` with the crossing times and (y, ẏ) there; only
        crossings strictly inside the record (one per upward pass).
    """
    times = _phase_crossings(np.asarray(t, float), np.asarray(theta, float), phase)
    if ydot is None:
        spline = CubicSpline(t, y, axis=0)
        return PoincareSection(times, spline(times), spline(times, 1))
    return PoincareSection(times, sample_at(times, t, y, ydot), sample_at(times, t, ydot))


def keyphasor_sample(t: np.ndarray, signal: np.ndarray, key_times: np.ndarray,
                     phase_offset: float = 0.0,
                     dsignal: np.ndarray | None = None) -> KeyphasorSamples:
    """Sample signals once per revolution, at (or a fraction after) each keyphasor mark.

    Args:
        t: sample times, s, increasing.
        signal: samples, shape ``(n,)`` or ``(n, n_channels)``.
        key_times: keyphasor times (θ ≡ 0), s, increasing.
        phase_offset: fraction of the revolution after the mark, in [0, 1):
            the sample time is ``key_k + phase_offset (key_{k+1} - key_k)``
            (so a non-zero offset needs the next mark and drops the last one).
        dsignal: time derivatives of ``signal`` for Hermite interpolation.

    Returns:
        :class:`KeyphasorSamples` for the sample times inside ``[t[0], t[-1]]``.
    """
    keys = np.asarray(key_times, dtype=float)
    if phase_offset != 0.0:
        keys = keys[:-1] + phase_offset * np.diff(keys)
    keys = keys[(keys >= t[0]) & (keys <= t[-1])]
    return KeyphasorSamples(keys, sample_at(keys, t, signal, dsignal))
