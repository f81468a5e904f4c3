"""Split a speed history into steady holds and ramps (run-ups, coast-downs).

A recorded run whose speed changes is analysed per segment: the motion classifier
only means something at constant speed (holds), a ramp is described by its Bode /
polar / centreline data. The speed history is the running-speed samples (the
``/rotor/speed`` topic, 100 Hz). An interval between two speed samples is steady
when its acceleration is below ``accel_tol`` (rad/s²); runs of equal kind form
segments, ramps are also split where the direction changes (up / down); a segment
shorter than ``min_duration`` s is absorbed into its longer neighbour (a speed
command's corner is not a segment of its own). Pure numpy.

>>> import numpy as np
>>> t = np.linspace(0, 3, 301)
>>> w = np.interp(t, [0, 1, 2, 3], [200, 200, 300, 300])
>>> [(s.kind, round(s.t0, 2), round(s.t1, 2)) for s in speed_segments(t, w)]
[('hold', 0.0, 1.0), ('ramp', 1.0, 2.0), ('hold', 2.0, 3.0)]
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

ACCEL_TOL = 0.5        # rad/s²: below this the speed is held (the node ramps at >= 1 rad/s²)
MIN_DURATION = 0.1     # s: shorter segments are merged into a neighbour


@dataclass(frozen=True)
class SpeedSegment:
    """One hold or ramp: time span (s), speed at its ends and extremes (rad/s)."""

    kind: str            # "hold" or "ramp"
    t0: float
    t1: float
    speed0: float
    speed1: float
    speed_min: float
    speed_max: float

    @property
    def duration(self) -> float:
        return self.t1 - self.t0

    @property
    def direction(self) -> str:
        """"up" (run-up), "down" (coast-down) or "steady"."""
        if self.kind == "hold":
            return "steady"
        return "up" if self.speed1 > self.speed0 else "down"

    @property
    def rate(self) -> float:
        """Mean acceleration, rad/s²."""
        return (self.speed1 - self.speed0) / self.duration if self.duration > 0 else 0.0

    def as_dict(self) -> dict:
        return {"kind": self.kind, "direction": self.direction, "t0": self.t0, "t1": self.t1,
                "speed0": self.speed0, "speed1": self.speed1, "speed_min": self.speed_min,
                "speed_max": self.speed_max, "rate": self.rate}


def _runs(codes: np.ndarray) -> list[list[int]]:
    """[code, first interval, last interval + 1] of the runs of equal codes."""
    out = []
    for i, c in enumerate(codes):
        if out and out[-1][0] == c:
            out[-1][2] = i + 1
        else:
            out.append([int(c), i, i + 1])
    return out


def speed_segments(t: np.ndarray, speed: np.ndarray, accel_tol: float = ACCEL_TOL,
                   min_duration: float = MIN_DURATION) -> list[SpeedSegment]:
    """Holds and ramps of the speed history ``speed(t)`` (see the module docstring)."""
    t = np.asarray(t, float)
    w = np.asarray(speed, float)
    if len(t) < 2:
        if len(t) == 0:
            return []
        return [SpeedSegment("hold", float(t[0]), float(t[0]), *(float(w[0]),) * 4)]
    accel = np.diff(w) / np.maximum(np.diff(t), 1e-12)
    codes = np.where(np.abs(accel) <= accel_tol, 0, np.sign(accel)).astype(int)
    runs = _runs(codes)
    # absorb short runs into the longer neighbour, shortest first, until none is left
    while len(runs) > 1:
        dur = [t[r[2]] - t[r[1]] for r in runs]
        k = int(np.argmin(dur))
        if dur[k] >= min_duration:
            break
        if k == 0:
            j = 1
        elif k == len(runs) - 1:
            j = k - 1
        else:
            j = k - 1 if dur[k - 1] >= dur[k + 1] else k + 1
        lo, hi = min(runs[k][1], runs[j][1]), max(runs[k][2], runs[j][2])
        runs[min(k, j)] = [runs[j][0], lo, hi]
        del runs[max(k, j)]
        merged = [runs[0]]                      # neighbours of the same kind join
        for r in runs[1:]:
            if r[0] == merged[-1][0]:
                merged[-1][2] = r[2]
            else:
                merged.append(r)
        runs = merged
    out = []
    for code, i0, i1 in runs:
        seg = w[i0:i1 + 1]
        out.append(SpeedSegment("hold" if code == 0 else "ramp", float(t[i0]), float(t[i1]),
                                float(seg[0]), float(seg[-1]), float(seg.min()),
                                float(seg.max())))
    return out


__all__ = ["ACCEL_TOL", "MIN_DURATION", "SpeedSegment", "speed_segments"]
