"""Sample blocks: what :meth:`Simulator.advance` returns, and the buffers it fills.

Sample k of a run is at t = k / sample_rate exactly; consecutive blocks join with no
gap or overlap (:func:`concat_blocks`).
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


@dataclass
class SampleBlock:
    """Samples from one :meth:`Simulator.advance` call (n samples).

    t (n,) s; theta (n,) rad (unwrapped); speed (n,) rad/s; u, v (n, n_rec) the recorded
    DOF displacements (m, rad) and velocities (``record``: "probes" (default), "all" or a
    list of DOF indices; "readings": none); probes, probe_velocities (n, 8) in
    PROBE_CHANNELS order (``record`` "readings": probes only, probe_velocities (n, 0));
    normal, friction (n, 2) N; contact (n, 2) bool; poincare_t (k,), poincare_z (k, N) the
    full state at the shaft phase; keyphasor (j,) times of theta = 0 mod 2 pi;
    events (e, 5): time, point, kind (1 onset, 0 separation), y-velocity (m/s),
    penetration y - clearance at the located event (m).
    """

    t: np.ndarray
    theta: np.ndarray
    speed: np.ndarray
    u: np.ndarray
    v: np.ndarray
    normal: np.ndarray
    friction: np.ndarray
    contact: np.ndarray
    poincare_t: np.ndarray
    poincare_z: np.ndarray
    keyphasor: np.ndarray
    events: np.ndarray
    probes: np.ndarray = field(default_factory=lambda: np.zeros((0, 8)))
    probe_velocities: np.ndarray = field(default_factory=lambda: np.zeros((0, 8)))
    accel: np.ndarray = field(default_factory=lambda: np.zeros(0))

    def __len__(self) -> int:
        return len(self.t)


def concat_blocks(blocks: list[SampleBlock]) -> SampleBlock:
    """Join consecutive blocks into one."""
    names = [f for f in SampleBlock.__dataclass_fields__]
    return SampleBlock(**{n: np.concatenate([getattr(b, n) for b in blocks]) for n in names})


@dataclass
class Buffers:
    """What one :meth:`Simulator.advance` fills: the kernel's output arrays and fill
    counts, and the per-segment parts of the closed-form columns."""

    record: bool
    rec: np.ndarray          # (samples, recorded rows of z)
    rec_force: np.ndarray    # (samples, 2P) normal, friction per point
    rec_flag: np.ndarray     # (samples, P) in contact
    pc_buf: np.ndarray       # (crossings, N) state at the Poincare phase
    pc_t: np.ndarray         # (crossings,)
    ev_buf: np.ndarray       # (events, 5)
    n_rec: int = 0
    n_pc: int = 0
    n_ev: int = 0
    theta: list = field(default_factory=list)
    speed: list = field(default_factory=list)
    accel: list = field(default_factory=list)
    keys: list = field(default_factory=list)
    probes: np.ndarray = None             # (samples, 8) the block's contiguous copies
    probe_velocities: np.ndarray = None   # (samples, 8 or 0)


def cat(parts: list) -> np.ndarray:
    """Concatenation of a block's per-segment parts (usually one: no copy)."""
    if len(parts) == 1:
        return parts[0]
    return np.concatenate(parts) if parts else np.zeros(0)
