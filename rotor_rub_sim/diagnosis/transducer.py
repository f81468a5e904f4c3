"""Transducer validation: is each proximity probe telling the truth?

A probe fault must give a "transducer fault" verdict on that probe, never a machine
fault (docs/diagnosis.md, "Transducer validation"). The checks run on the raw window of
one probe (invalid samples NaN) and look for what no shaft motion can produce:

- **gap / OK limits**: the mean reading (the DC gap, here measured from the probe zero)
  outside ``+-gap_limit``;
- **stuck / zeros**: a run of ``stuck_samples`` identical readings (a frozen converter,
  a probe reading 0), or more than ``ZERO_FRACTION`` of the samples exactly 0: a turning
  shaft never gives the same float reading for milliseconds;
- **spikes**: single-sample excursions from the neighbours' mean (second difference)
  larger than ``SPIKE_SIGMAS`` robust sigmas and either ``SPIKE_ORBIT_FRACTION`` of the
  orbit or of the shape of a lone sample off the curve (the neighbours' residuals
  -1/2 of it, within ``SPIKE_SHAPE_TOL``: an impact's kink, a change of slope, gives
  residuals of one sign on the one or two samples beside it, never this), few
  (sporadic, not once per revolution: a rub's impact kinks repeat) and not seen at the
  same instant on the disc's other probe; a spike is remembered for ``probe_memory_s``
  (sporadic spikes need not fall in the current window: :func:`spike_memory_fault`);
  spikes at the same shaft phase in different revolutions are the shaft's (a notch:
  runout), not the probe's (:func:`shaft_locked`), and so is a spike whose shaft phase
  the window's other revolutions repeat (:func:`repeats_every_turn`: a notch passes the
  probe every turn, sampled at a different offset each time, so it is found as a spike
  only now and then);
- **dropouts**: non-finite samples (NaN) of this probe in runs of ``DROPOUT_RUN`` or more,
  or more than ``DROPOUT_FRACTION`` of the window, counting those of the last
  ``probe_memory_s`` seconds (a long dropout restarts the window, the memory keeps it);
- **drift**: the mean (over groups of revolutions) moves linearly by more than
  ``drift_threshold`` of the probe's orbit over the window while the peak-to-peak stays
  the same: the offset moves, the motion does not.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .config import TWO_PI, UM, DiagnosisConfig

ZERO_FRACTION = 0.01        # more exact zeros than this: the probe reads zero
SPIKE_SIGMAS = 12.0         # spike: second difference above 12 robust sigmas ...
SPIKE_ORBIT_FRACTION = 0.25  # ... and above a quarter of the probe's orbit half-size
SPIKE_MAX_PER_REV = 0.25    # more spike events than 1 per 4 revolutions: periodic, not spikes
SPIKE_PARTNER_SIGMAS = 4.0  # the other probe of the disc quiet (below this) at the spike
SPIKE_SHAPE_TOL = 0.2       # lone-sample shape: each neighbour's residual -(0.5 +- 0.2) of it
SPIKE_LOCK_SAMPLES = 2.0    # spikes this many samples' shaft angle apart (>= 3 deg): one phase
NOTCH_REPEAT = 0.25         # the other revolutions repeat a spike by this (median): a notch
NOTCH_MIN_TURNS = 4         # ... judged on at least this many other revolutions
DROPOUT_RUN = 3             # a run of this many non-finite samples is a dropout ...
DROPOUT_FRACTION = 0.01     # ... and so is more than 1 % of the window non-finite
DRIFT_SHAPE_TOL = 0.03      # per-revolution peak-to-peak constant within 3 % for a drift
DRIFT_LINEARITY = 4.0       # drift >= 4 x the scatter of the per-revolution means about it
DRIFT_MEANS = 12            # ... of about this many means, each over whole revolutions


@dataclass
class ProbeCheck:
    """The validation of one probe over the window."""

    probe: str
    faults: list = field(default_factory=list)     # (kind, text) of each failed check
    spikes: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=int))  # sample idx

    @property
    def ok(self) -> bool:
        return not self.faults

    def text(self) -> str:
        return "; ".join(t for _, t in self.faults)


def _runs(mask: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Start and end (exclusive) indices of the runs of True in ``mask``."""
    edges = np.flatnonzero(np.diff(np.r_[0, mask.astype(np.int8), 0]))
    return edges[0::2], edges[1::2]


def _spike_residual(v: np.ndarray, signed: bool = False) -> np.ndarray:
    """|v[i] - (v[i-1] + v[i+1]) / 2| per column (0 at the ends, NaN next to an invalid
    sample): a single-sample excursion gives its full height (and -1/2 of it at either
    neighbour), a smooth motion only h^2 v'' / 2, a kink (an impact) |dv| h / 2 at the
    one or two samples beside it, of one sign. ``signed``: without the absolute value."""
    r = np.zeros_like(v)
    inner = r[1:-1]
    np.add(v[:-2], v[2:], out=inner)
    inner *= -0.5
    inner += v[1:-1]
    if not signed:
        np.abs(inner, out=inner)
    return r


def lone_sample(r: np.ndarray, hits: np.ndarray) -> np.ndarray:
    """For each index of ``hits`` in the signed residual ``r`` of one probe: True when
    both neighbours' residuals are -(0.5 +- SPIKE_SHAPE_TOL) of it (one sample off the
    curve, the shape of a spike; a kink gives residuals of one sign)."""
    ok = (hits > 0) & (hits < r.size - 1)
    out = np.zeros(hits.size, dtype=bool)
    h = hits[ok]
    if h.size:
        c = r[h]
        with np.errstate(divide="ignore", invalid="ignore"):
            left, right = r[h - 1] / c, r[h + 1] / c
        out[ok] = ((np.abs(left + 0.5) <= SPIKE_SHAPE_TOL)
                   & (np.abs(right + 0.5) <= SPIKE_SHAPE_TOL))
    return out


def _robust_sigma(r: np.ndarray) -> np.ndarray:
    """1.4826 x the median absolute value per column, on every 7th sample (enough for a
    scale, at a seventh of the cost)."""
    sub = r[::7]
    return 1.4826 * (np.median(sub, axis=0) if np.isfinite(sub).all()
                     else np.nanmedian(sub, axis=0))


def dropout_fault(name: str, memory, memory_samples: float) -> tuple | None:
    """The dropout fault of a probe from its (non-finite samples, longest run) of the last
    ``probe_memory_s`` (``memory_samples`` samples), or None."""
    if not memory:
        return None
    count, run = memory
    if run >= DROPOUT_RUN or count > DROPOUT_FRACTION * max(memory_samples, 1.0):
        return ("dropout", f"probe {name} drops out: {count} non-finite samples in the last "
                f"{memory_samples:.0f} samples, runs up to {run}")
    return None


def check_probes(cfg: DiagnosisConfig, names: tuple, v: np.ndarray, revs: int,
                 nan_memory: dict, memory_samples: float, pairs: tuple) -> dict[str, ProbeCheck]:
    """Validate each column of the raw window ``v`` ((n, k) m, invalid samples NaN):
    dropouts (from ``nan_memory``), gap, stuck / zeros, spikes. The drift needs the
    low-passed window: :func:`check_drift`.

    Args:
        names: probe name of each column.
        revs: revolutions in the window (spikes must be sporadic).
        nan_memory: probe -> (non-finite samples, longest non-finite run) over the last
            ``probe_memory_s`` s (``memory_samples`` samples), kept across restarts.
        pairs: (column, column) of each disc's x and y probes (the spike cross-check).
    """
    checks = {name: ProbeCheck(name) for name in names}
    n = v.shape[0]
    finite = np.isfinite(v)
    partner = {a: b for a, b in pairs} | {b: a for a, b in pairs}
    signed = _spike_residual(v, signed=True).T         # NaN next to invalid samples
    resid = np.abs(signed)
    sigma = np.nan_to_num(_robust_sigma(resid.T))
    revs = max(revs, 1)
    for j, name in enumerate(names):
        c = checks[name]
        col = v[:, j]
        good = col if finite[:, j].all() else col[finite[:, j]]
        dropout = dropout_fault(name, nan_memory.get(name), memory_samples)
        if dropout:
            c.faults.append(dropout)
        if good.size < 16:
            continue
        # gap / OK limits
        mean = float(good.mean())
        if abs(mean) > cfg.gap_limit:
            c.faults.append(("gap", f"probe {name} gap {mean * 1e3:+.3g} mm from its zero, "
                             f"outside the OK limits +-{cfg.gap_limit * 1e3:g} mm"))
        # stuck or zero readings
        same = np.r_[False, good[1:] == good[:-1]]
        s0, s1 = _runs(same) if same.any() else (np.zeros(0, int), np.zeros(0, int))
        stuck = int((s1 - s0).max()) + 1 if s0.size else 1
        zeros = float(np.mean(good == 0.0))
        if zeros > ZERO_FRACTION:
            c.faults.append(("zeros", f"probe {name} reads exactly 0 in {100 * zeros:.3g} % "
                             "of the samples"))
        elif stuck >= cfg.stuck_samples:
            c.faults.append(("stuck", f"probe {name} stuck: {stuck} identical readings in a "
                             f"row ({good[s0[np.argmax(s1 - s0)]] * UM:.4g} um)"))
        # spikes
        half = 0.5 * float(np.ptp(good))
        floor = max(SPIKE_SIGMAS * sigma[j], SPIKE_SIGMAS * 1.25 * cfg.noise_floor)
        hits = np.flatnonzero(resid[j] > floor)             # NaN compares False
        if hits.size:        # large against the orbit, or small with a spike's shape
            hits = hits[(resid[j][hits] > SPIKE_ORBIT_FRACTION * half)
                        | lone_sample(signed[j], hits)]
        if hits.size:
            k = partner.get(j)
            if k is not None:
                quiet = SPIKE_PARTNER_SIGMAS * max(sigma[k], 1.25 * cfg.noise_floor)
                lo, hi = np.clip(hits - 2, 0, n), np.clip(hits + 3, 0, n)
                other = np.array([np.nanmax(resid[k][a:b]) if b > a else 0.0
                                  for a, b in zip(lo, hi)])
                hits = hits[~(other > quiet)]
            events = np.unique(hits // 3)
            if 0 < events.size <= max(1.0, SPIKE_MAX_PER_REV * revs):
                c.spikes = hits
                peak = float(np.nanmax(resid[j][hits]))
                c.faults.append(("spike", f"probe {name}: {events.size} spike(s) up to "
                                 f"{peak * UM:.3g} um off its neighbours (orbit +-"
                                 f"{half * UM:.3g} um)"))
    return checks


def shaft_locked(times: np.ndarray, phases: np.ndarray, tol: float,
                 min_gap: float) -> np.ndarray:
    """True for each spike (sample time, keyphasor phase rad) that another one repeats at
    the same shaft phase (within ``tol`` rad) more than ``min_gap`` s apart: a notch or a
    scratch on the shaft (runout, in the baseline), not a glitch of the probe, which comes
    at random instants."""
    t = np.asarray(times, dtype=float)
    ph = np.asarray(phases, dtype=float)
    if t.size < 2:
        return np.zeros(t.size, dtype=bool)
    dph = np.abs(np.angle(np.exp(1j * (ph[:, None] - ph[None, :]))))
    apart = np.abs(t[:, None] - t[None, :]) > min_gap
    return ((dph <= tol) & apart).any(axis=1)


def repeats_every_turn(col: np.ndarray, hits: np.ndarray, theta: np.ndarray) -> np.ndarray:
    """True for each spike (sample index in ``hits``) of one probe's raw window ``col``
    (m, invalid samples NaN; ``theta`` the unwrapped keyphasor shaft angle of each sample)
    that the window's other revolutions repeat at its shaft phase: there the signed
    residual of the spike's sign (the largest of the two samples either side of that
    phase) has a median over the revolutions of at least ``NOTCH_REPEAT`` of the
    spike's own. A notch on the shaft passes the probe every turn: sampled at a different
    offset each time, its lone-sample shape passes the spike test only now and then, but
    it leaves about half its depth in every turn (a Gaussian notch of width below one
    sample's angle: 0.34-0.68 of it). A glitch comes once: the other turns hold only the
    noise (a median near one sigma, the spike is above ``SPIKE_SIGMAS`` of them) and the
    motion's own curvature, the same every turn and below 1/12 of a spike too (the robust
    sigma includes it)."""
    hits = np.asarray(hits, dtype=int)
    out = np.zeros(hits.size, dtype=bool)
    if hits.size == 0 or col.size < 8:
        return out
    r = _spike_residual(col[:, None], signed=True)[:, 0]
    n = col.size
    for i, s in enumerate(hits):
        own = r[s]
        if not (np.isfinite(own) and own != 0.0):
            continue
        turns = np.arange(math.ceil((theta[0] - theta[s]) / TWO_PI),
                          math.floor((theta[-1] - theta[s]) / TWO_PI) + 1)
        turns = turns[turns != 0]
        pos = np.searchsorted(theta, theta[s] + TWO_PI * turns)
        pos = pos[(pos >= 2) & (pos < n - 2)]
        if pos.size < NOTCH_MIN_TURNS:
            continue
        near = np.sign(own) * r[pos[:, None] + np.arange(-2, 2)[None, :]]
        best = np.nanmax(np.where(np.isfinite(near), near, -np.inf), axis=1)
        best = best[np.isfinite(best)]
        out[i] = best.size >= NOTCH_MIN_TURNS and np.median(best) >= NOTCH_REPEAT * abs(own)
    return out


def spike_memory_fault(name: str, times, now: float, memory_s: float) -> tuple | None:
    """The spike fault of a probe from the times of the spikes found on it (``times``)
    in the last ``memory_s`` before ``now``, or None: sporadic spikes need not fall in
    the current window, a probe that spiked a moment ago is still suspect."""
    recent = [t for t in times if now - memory_s <= t <= now]
    if not recent:
        return None
    return ("spike", f"probe {name}: {len(recent)} spike(s) in the last {memory_s:g} s "
            f"(latest {now - max(recent):.2g} s ago)")


def check_drift(cfg: DiagnosisConfig, checks: dict, names: tuple, lp: np.ndarray,
                marks_idx: np.ndarray) -> None:
    """Add the drift fault to ``checks``: over groups of revolutions (about
    ``DRIFT_MEANS`` of them; ``marks_idx``: sample index of each mark in ``lp``, the
    window low-passed at 12X, decimated or not: 30 or more samples per revolution keep
    the peak-to-peak within 0.6 %) the mean moves linearly
    by more than ``drift_threshold`` of the orbit half-size, at least
    ``DRIFT_LINEARITY`` times the scatter about the line, while the per-revolution
    peak-to-peak stays within ``DRIFT_SHAPE_TOL``: the offset moves, the motion does
    not."""
    seg = np.asarray(marks_idx, dtype=int)
    seg = seg[(seg >= 0) & (seg < lp.shape[0])]
    if seg.size < 9:
        return
    # means over groups of revolutions: a mean over whole revolutions cut at sample
    # boundaries errs by up to the orbit / samples per revolution, at each cut; a group
    # of g revolutions has the same error once, over g times the span
    g = max(1, (seg.size - 1) // DRIFT_MEANS)
    seg = seg[::g]
    k = np.arange(seg.size - 1, dtype=float)
    means = np.add.reduceat(lp, seg, axis=0)[:-1] / np.diff(seg)[:, None]
    ptp = (np.maximum.reduceat(lp, seg, axis=0) - np.minimum.reduceat(lp, seg, axis=0))[:-1]
    slope, icpt = np.polyfit(k, means, 1)
    total = slope * means.shape[0]
    scatter = np.std(means - (np.outer(k, slope) + icpt), axis=0)
    half = 0.5 * np.ptp(lp, axis=0)
    shape = np.ptp(ptp, axis=0) / np.maximum(ptp.mean(axis=0), 1e-300)
    for j, name in enumerate(names):
        if (abs(total[j]) > cfg.drift_threshold * max(half[j], 1e-300)
                and abs(total[j]) > DRIFT_LINEARITY * scatter[j] and shape[j] < DRIFT_SHAPE_TOL
                and abs(total[j]) > 10 * cfg.noise_floor):
            checks[name].faults.append(("drift", f"probe {name} drifts {total[j] * UM:+.3g} um "
                                        "over the window while its orbit stays the same "
                                        f"(+-{half[j] * UM:.3g} um)"))


def dropout_summary(history, now: float, memory_s: float, names: tuple) -> dict:
    """probe -> (non-finite samples, longest run) of the blocks in ``history`` newer than
    ``now - memory_s``; ``history``: (t, counts per probe, longest run per probe)."""
    out = {}
    for t, counts, runs in history:
        if t < now - memory_s:
            continue
        for name, c, r in zip(names, counts, runs):
            n0, r0 = out.get(name, (0, 0))
            out[name] = (n0 + int(c), max(r0, int(r)))
    return out


__all__ = ["ProbeCheck", "check_drift", "check_probes", "dropout_summary", "dropout_fault",
           "lone_sample", "repeats_every_turn", "shaft_locked", "spike_memory_fault"]
