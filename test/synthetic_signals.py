"""Synthetic probe signals written from textbook descriptions of each fault, independent
of the simulator (Bently & Hatch, "Fundamentals of Rotating Machinery Diagnostics";
Muszynska, "Rotordynamics"; ISO 13373-3), to test the diagnosis on signals it was not
tuned on.

Conventions: rotation from +x to +y (forward whirl = x + iy turning as e^{+i theta}), the
convex point of each disc at +y, displacements in m from the probe zero, shaft angle
theta = Omega t from the keyphasor mark (theta = 0 at t = 0). A signature is a function
``f(theta, t) -> (x, y)`` of one disc; :func:`run` samples two of them (compressor,
turbine) into probe blocks, keyphasor marks and speed, and feeds an engine the way the
node does, evaluating every ``eval_period`` s of data.
"""
from __future__ import annotations

import math

import numpy as np

UM = 1e-6
FS = 10_000.0


def forward(a: float, b: float | None = None, phase: float = 0.0, order: float = 1.0):
    """A forward elliptical whirl at ``order`` X: x = a cos(k theta + p), y = b sin(...)."""
    b = a if b is None else b
    return lambda th, t: (a * np.cos(order * th + phase), b * np.sin(order * th + phase))


def backward(a: float, phase: float = 0.0, order: float = 1.0):
    """A backward circular whirl at ``order`` X."""
    return lambda th, t: (a * np.cos(order * th + phase), -a * np.sin(order * th + phase))


def offset(dx: float, dy: float):
    """A static centre position (preload, a gap change)."""
    return lambda th, t: (np.full_like(th, dx), np.full_like(th, dy))


def total(*parts):
    def f(th, t):
        x = np.zeros_like(th)
        y = np.zeros_like(th)
        for p in parts:
            px, py = p(th, t)
            x, y = x + px, y + py
        return x, y
    return f


def healthy(a: float = 20 * UM):
    """Residual unbalance: a slightly elliptical forward 1X orbit about the probe zero."""
    return forward(a, 0.9 * a, phase=0.7)


def misalignment(a: float = 20 * UM, preload=(0.0, -8 * UM)):
    """Misalignment: the coupling preload moves the shaft centre (``preload``) and
    flattens the 1X orbit (strongly elliptical: backward 1X large), and the coupling adds
    a forward 2X (a banana / inner-loop orbit) of ~40 % of 1X."""
    return total(forward(a, 0.35 * a, phase=0.3), forward(0.4 * a, 0.3 * a, 1.1, order=2),
                 offset(*preload))


def runout(r1: float = 3 * UM, r2: float = 4 * UM, r3: float = 2 * UM):
    """Probe runout (mechanical/electrical): a shaft-angle-locked waveform of the shaft
    surface, the same at every speed. The y probe, 90 deg further on in rotation, reads
    the surface a quarter turn later."""
    def surface(th):
        return r1 * np.cos(th + 0.4) + r2 * np.cos(2 * th + 1.3) + r3 * np.cos(3 * th + 2.0)
    return lambda th, t: (surface(th), surface(th - math.pi / 2))


def oil_whirl(a: float = 20 * UM, ratio: float = 0.46, w: float = 10 * UM):
    """Oil whirl: a forward, nearly circular sub-synchronous whirl at 0.43-0.48X (below
    half the running speed: the mean fluid velocity in the bearing) beside the 1X."""
    return total(healthy(a), forward(w, 0.95 * w, 0.2, order=ratio))


def crack(a: float = 20 * UM, r2: float = 0.3, r3: float = 0.08):
    """A breathing transverse crack: the rotating stiffness asymmetry gives forward 2X
    (and 3X) besides 1X, without a preload; the 2X resonates at half the critical speed
    (``crack_2x_ratio``)."""
    return total(healthy(a), forward(r2 * a, 0.9 * r2 * a, 0.5, order=2),
                 forward(r3 * a, 0.9 * r3 * a, 1.5, order=3))


def crack_2x_ratio(speed: float, critical: float, at_resonance: float = 0.3,
                   damping: float = 0.05) -> float:
    """The crack's 2X over 1X against speed: a resonance of the 2X excitation at half the
    critical (single-degree-of-freedom amplification, normalised to ``at_resonance``)."""
    r = 2 * speed / critical
    amp = 1 / math.sqrt((1 - r * r) ** 2 + (2 * damping * r) ** 2)
    return at_resonance * amp * (2 * damping)


def rub(a: float = 20 * UM, clip: float = 0.75, sub: float = 0.06, reverse: float = 0.12):
    """A partial rub at the convex point (+y): the orbit is truncated on that side (the
    y excursion stops at ``clip`` of its free amplitude), the contact pushes the centre
    away (the truncation's mean), the friction adds reverse precession (a backward 1X
    of ``reverse``) and the intermittent contact a 1/2X sub-harmonic (``sub``)."""
    def f(th, t):
        x, y = a * np.cos(th), a * np.sin(th)
        y = np.minimum(y, clip * a)
        y = y - 0.5 * (1 - clip) * a                     # pushed away from the point
        bx, by = backward(reverse * a, 0.8)(th, t)
        sx, sy = forward(sub * a, sub * a, 0.3, order=0.5)(th, t)
        return x + bx + sx, y + by + sy
    return f


# ----------------------------------------------------------------------------- transducers

def stuck_after(t0: float):
    """The probe output freezes at its last value from ``t0`` on."""
    def fault(t, v):
        i = np.searchsorted(t, t0)
        out = v.copy()
        if 0 < i < v.size:
            out[i:] = v[i - 1]
        return out
    return fault


def zeros_every(k: int):
    """The probe reads exactly 0 at every ``k``-th sample (a loose connector)."""
    def fault(t, v):
        out = v.copy()
        n = np.arange(v.size)
        out[(np.rint(t * FS).astype(np.int64) % k) == 0] = 0.0
        return out if n.size else out
    return fault


def spikes_at(*times: float, height: float = 300 * UM):
    """Single-sample spikes at ``times`` (a loose connector, interference)."""
    def fault(t, v):
        out = v.copy()
        for t0 in times:
            out[np.abs(t - t0) < 0.5 / FS] += height
        return out
    return fault


def dropout_at(t0: float, duration: float = 0.005):
    """The probe signal is lost (NaN) for ``duration`` s from ``t0``."""
    def fault(t, v):
        out = v.copy()
        out[(t >= t0) & (t < t0 + duration)] = np.nan
        return out
    return fault


def drift(rate: float):
    """A thermal drift of the gap: ``rate`` m/s added to the reading."""
    return lambda t, v: v + rate * t


# ----------------------------------------------------------------------------- feeding

PROBES = ("x_compressor", "y_compressor", "x_turbine", "y_turbine")


def run(engine, compressor, turbine, speed: float, seconds: float, noise: float = 0.5 * UM,
        probe_faults: dict | None = None, t_start: float = 0.0, eval_period: float = 0.5,
        seed: int = 3, block: int = 100):
    """Feed ``engine`` ``seconds`` of the two discs' signatures at ``speed`` rad/s with
    white probe noise, probe faults ``{probe: fault(t, v)}`` applied to the noisy
    readings; evaluate every ``eval_period`` s of data. Returns the last result."""
    rng = np.random.default_rng(seed)
    n = int(round(seconds * FS))
    t = t_start + np.arange(n) / FS
    th = speed * t
    cols = [*compressor(th, t), *turbine(th, t)]
    v = np.stack(cols, axis=1) + rng.normal(0.0, noise, (n, 4))
    for name, fault in (probe_faults or {}).items():
        j = PROBES.index(name)
        v[:, j] = fault(t, v[:, j])
    period = 2 * math.pi / speed
    marks = np.arange(math.ceil(t[0] / period), math.floor(t[-1] / period) + 1) * period
    next_eval = t[0] + eval_period
    res = None
    for i in range(0, n, block):
        tb, vb = t[i:i + block], v[i:i + block]
        engine.add_probes(tb, vb)
        engine.add_keyphasor(marks[(marks >= tb[0]) & (marks <= tb[-1])])
        engine.add_speed(float(tb[-1]), speed, float(speed * tb[-1]) % (2 * math.pi), 0.0)
        if tb[-1] >= next_eval:
            res = engine.result()
            next_eval += eval_period
    return engine.result() if res is None or engine.has_new_input() else res
