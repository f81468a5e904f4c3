"""The sliding window of probe samples, keyphasor marks and speed, and everything that
can go wrong with them (gaps, late blocks, clock resets, invalid samples, speed changes,
missing keyphasor): :class:`ProbeWindow`, the input half of the diagnosis engine.

No input makes it raise: bad blocks are dropped and counted, NaN / out-of-range samples
are kept as NaN (interpolated by the analysis) or make the window restart, a gap or a
speed change restarts the window, and every such event is kept for the result's flags.
"""
from __future__ import annotations

import math
import time
from collections import Counter, deque
from dataclasses import dataclass
from typing import Mapping

import numpy as np

from rotor_rub_sim.signals.spectrum import amplitude_spectrum, dominant_lines

from .marks import BEHIND, RESYNC, MarkGate
from .config import CHANNELS, CLOCK_RESET_S, GAP_FACTOR, PROBE8_COLUMNS, TWO_PI, \
    DiagnosisConfig


@dataclass
class _SpeedSample:
    t: float
    speed: float
    angle: float
    accel: float


class ProbeWindow:
    """Buffered probe samples, keyphasor marks and speed of the current window.

    Args:
        config: :class:`DiagnosisConfig` (sanitised; never raises).
        sample_rate: probe sample rate, Hz; None infers it from the sample times.

    Feed it with :meth:`add_probes` (or :meth:`add_columns`), :meth:`add_keyphasor`
    and :meth:`add_speed` in arrival order.
    """

    def __init__(self, config: DiagnosisConfig | None = None, sample_rate: float | None = None):
        self.config = (config or DiagnosisConfig()).validated()
        fs = _finite_positive(sample_rate)
        self._fs_given = fs
        self.counters: Counter = Counter()
        self.events: deque = deque(maxlen=20)      # (t, reason) of the latest restarts / faults
        # (t, non-finite samples per probe, longest run per probe) of the blocks that had any:
        # a probe's dropouts are remembered across the window restarts they cause
        self.nan_history: deque = deque(maxlen=2000)
        self._reset_state()
        self._fs = fs

    # ---- state -----------------------------------------------------------------------
    def _reset_state(self) -> None:
        self._t_chunks: list[np.ndarray] = []
        self._v_chunks: list[np.ndarray] = []
        self._n = 0
        self._last_t: float | None = None
        self._fs: float | None = self._fs_given
        self._keys: deque = deque()
        self._last_key: float | None = None
        self._mark_gate = MarkGate()
        self._speed: _SpeedSample | None = None
        self._ref_speed: float | None = None
        self._window_start: float | None = None
        self._hold_until: float | None = None      # samples / marks before this are discarded
        self._last_restart: str | None = None
        self._last_wall: float | None = None
        self._version = 0
        self._cached: tuple | None = None          # (version, result) of the last evaluation

    def reconfigure(self, config: DiagnosisConfig) -> None:
        """New settings; the buffered data is kept (the next result uses them)."""
        self.config = config.validated()
        self._cached = None

    def _event(self, t: float | None, reason: str, counter: str) -> None:
        """Count an event; ``t`` None: dated by the first sample of the next window."""
        self.counters[counter] += 1
        self.events.append([t, reason])

    def restart(self, reason: str, at: float | None = None, settle_speed: float | None = None
                ) -> None:
        """Drop the window (all of it, or the samples and marks before ``at``); with
        ``settle_speed`` (rad/s) also the next ``settle_revolutions`` at that speed."""
        self._event(at, reason, "restarts")
        self._last_restart = reason if at is None else f"{reason} (t = {at:.6g} s)"
        if settle_speed and at is not None and self.config.settle_revolutions > 0:
            self._hold_until = at + self.config.settle_revolutions * TWO_PI / settle_speed
            self._event(at, f"settling: {self.config.settle_revolutions} revolutions after the "
                            "speed change discarded", "settling")
        if at is None:
            self._t_chunks, self._v_chunks, self._n = [], [], 0
            self._keys.clear()
            self._window_start = None
            self._last_t = None
        else:
            self._drop_before(at)
            self._window_start = at
        self._last_key = None
        self._version += 1

    def _drop_before(self, at: float) -> None:
        while self._t_chunks and self._t_chunks[0][-1] < at:
            self._n -= len(self._t_chunks.pop(0))
            self._v_chunks.pop(0)
        if self._t_chunks and self._t_chunks[0][0] < at:
            keep = self._t_chunks[0] >= at
            self._n -= int((~keep).sum())
            self._t_chunks[0] = self._t_chunks[0][keep]
            self._v_chunks[0] = self._v_chunks[0][keep]
        while self._keys and self._keys[0] < at:
            self._keys.popleft()

    # ---- inputs ----------------------------------------------------------------------
    def add_columns(self, columns: Mapping, wall_time: float | None = None) -> list[str]:
        """A decoded probes block ``{field: array}`` (contract field names, incl. ``t``)."""
        try:
            t = columns["t"]
            values = np.stack([np.asarray(columns[c], dtype=float).ravel() for c in CHANNELS],
                              axis=1)
        except Exception as exc:   # noqa: BLE001 -- any malformed input is counted, never raised
            return self._garbage("probe block without the disc channels "
                                 f"({exc.__class__.__name__})")
        return self.add_probes(t, values, wall_time)

    def add_probes(self, t, probes, wall_time: float | None = None) -> list[str]:
        """A probe block: sample times ``t`` (s, (n,)) and ``probes`` (m), either the
        simulator's 8 columns (``PROBECHANNELS`` order) or the 4 disc columns
        ``x_compressor, y_compressor, x_turbine, y_turbine``. ``wall_time``: when the
        block arrived (``time.monotonic()`` if None), for latency figures.

        Returns the list of problems found with this block (empty if none).
        """
        try:
            return self._add_probes(t, probes, wall_time)
        except Exception as exc:   # noqa: BLE001
            return self._garbage(f"probe block rejected ({exc.__class__.__name__}: {exc})")

    def reject(self, reason: str) -> None:
        """Count an input the caller could not even decode (it is reported in the flags)."""
        self._garbage(str(reason))

    def keyphasor_active(self) -> bool:
        """True while keyphasor marks arrive: three or more buffered, the newest within
        2.5 revolutions of the newest sample."""
        period = self._period()
        if len(self._keys) < 3 or self._last_t is None or period is None:
            return False
        return self._keys[-1] >= self._last_t - 2.5 * period

    def has_new_input(self) -> bool:
        """True if anything arrived since the last :meth:`result`."""
        return self._cached is None or self._cached[0] != self._version

    def _garbage(self, reason: str) -> list[str]:
        self._event(self._last_t, reason, "rejected_blocks")
        return [reason]

    def _add_probes(self, t, probes, wall_time) -> list[str]:
        t = np.asarray(t, dtype=float).ravel()
        v = np.asarray(probes, dtype=float)
        if v.ndim != 2 or v.shape[1] not in (4, 8) or v.shape[0] != t.size:
            return self._garbage(f"probe block of shape {v.shape} for {t.size} times")
        if t.size == 0:
            return []
        if v.shape[1] == 8:
            v = v[:, PROBE8_COLUMNS]
        if not np.all(np.isfinite(t)):
            return self._garbage("probe block with non-finite sample times")
        if t.size > 1 and not np.all(np.diff(t) > 0):
            return self._garbage("probe block with non-increasing sample times")
        problems: list[str] = []
        fs = self._fs
        if t.size > 1:
            block_fs = 1.0 / float(np.median(np.diff(t)))
            if fs is None:
                fs = self._fs = block_fs
            elif abs(block_fs / fs - 1.0) > 1e-3:
                self.restart(f"sample rate changed {fs:.6g} -> {block_fs:.6g} Hz")
                fs = self._fs = block_fs
                problems.append("sample rate changed: window restarted")
        if fs is None:
            return self._garbage("single-sample block before the sample rate is known")
        if self._last_t is not None and t[-1] < self._last_t - CLOCK_RESET_S:
            jump = self._last_t - t[0]
            self.restart(f"probe clock jumped back by {jump:.6g} s (source restarted?)")
            problems.append("clock jumped back: window restarted")
        if self._last_t is not None:
            step = (t[0] - self._last_t) * fs
            if step < 0.5:                                   # late, duplicate or overlapping
                keep = t > self._last_t + 0.5 / fs
                if not keep.any():
                    self._event(float(t[0]), "late or duplicate probe block dropped", "late_blocks")
                    return ["late or duplicate block dropped"]
                t, v = t[keep], v[keep]
                self._event(float(t[0]), "overlapping probe block trimmed", "late_blocks")
                problems.append("overlap trimmed")
            elif step > GAP_FACTOR:
                gap = t[0] - self._last_t
                self.counters["gaps"] += 1
                self.restart(f"gap of {gap:.6g} s ({step - 1:.0f} samples missing) "
                             f"before t = {t[0]:.6g} s", at=float(t[0]))
                problems.append("gap: window restarted")
        v = v.copy()
        nonfinite = ~np.isfinite(v)
        if nonfinite.any():
            self.nan_history.append((float(t[-1]), nonfinite.sum(axis=0).tolist(),
                                     [_longest_run(nonfinite[:, j]) for j in range(v.shape[1])]))
        bad = nonfinite | (np.abs(v) > self.config.max_displacement)
        if bad.any():
            v[bad] = np.nan
            nbad = int(bad.any(axis=1).sum())
            self.counters["invalid_samples"] += nbad
            problems.append(f"{nbad} invalid samples")
            # only a run with no valid probe at all restarts the window: one probe's long
            # dropout or failure is that probe's transducer fault (its disc's verdict), and
            # the other probes go on being analysed
            cut = _end_of_last_long_run(bad.all(axis=1), self.config.max_bad_run)
            if cut is not None:
                at = float(t[cut]) if cut < t.size else float(t[-1]) + 0.5 / fs
                self._append(t, v)
                self.restart(f"{self.config.max_bad_run + 1} or more invalid samples in a row "
                             f"before t = {at:.6g} s", at=at)
                problems.append("long run of invalid samples: window restarted")
                self._last_wall = time.monotonic() if wall_time is None else wall_time
                return problems
        self._append(t, v)
        self._last_wall = time.monotonic() if wall_time is None else wall_time
        return problems

    def _append(self, t: np.ndarray, v: np.ndarray) -> None:
        last = float(t[-1])
        if self._hold_until is not None:            # settling after a speed change
            keep = t >= self._hold_until
            t, v = t[keep], v[keep]
            if t.size == 0:
                self._last_t = last
                self._version += 1
                return
            self._hold_until = None
            self._window_start = float(t[0])
        if self._n == 0:
            if self._window_start is None:
                self._window_start = float(t[0])
            for event in self.events:
                if event[0] is None:
                    event[0] = float(t[0])
        self._t_chunks.append(t)
        self._v_chunks.append(v)
        self._n += t.size
        self._last_t = last
        self.counters["samples"] += t.size
        self._version += 1
        self._trim()

    def _trim(self) -> None:
        period = self._period()
        keep_s = self.config.max_buffer_s
        if period is not None:
            keep_s = min(keep_s, (self.config.window_revolutions + 3) * period)
        start = self._last_t - keep_s
        if self._t_chunks and self._t_chunks[0][0] < start:
            self._drop_before(start)

    def _period(self) -> float | None:
        speed = self._ref_speed
        return TWO_PI / speed if speed else None

    def add_keyphasor(self, t) -> None:
        """Keyphasor mark time(s), s (θ ≡ 0 mod 2π)."""
        try:
            for tk in np.atleast_1d(np.asarray(t, dtype=float)).ravel():
                self._add_key(float(tk))
        except Exception:   # noqa: BLE001
            self._event(self._last_t, "keyphasor input rejected", "rejected_keyphasor")

    def _add_key(self, tk: float) -> None:
        if not math.isfinite(tk):
            self._event(self._last_t, "non-finite keyphasor time", "rejected_keyphasor")
            return
        repeated = (self._last_key is not None and tk <= self._last_key
                    and any(abs(k - tk) <= 1e-9 for k in self._keys))
        verdict = self._mark_gate.check(tk, self._last_key, repeated)
        if verdict == BEHIND:
            self._event(tk, "keyphasor mark out of order or repeated", "rejected_keyphasor")
            return
        if verdict == RESYNC:  # the marks after the last accepted one say it was wrong
            self.restart("keyphasor marks behind the last accepted one: resynchronised", at=tk)
            self._keys = deque(k for k in self._keys if k < tk)
            self._hold_until = None
            self._ref_speed = None  # the outlier's interval set it
        if self._window_start is not None and tk < self._window_start:
            return
        if self._hold_until is not None and tk < self._hold_until:
            return
        if self._last_key is not None:
            interval = tk - self._last_key
            omega = TWO_PI / interval
            ref = self._ref_speed
            tol = self.config.speed_tolerance
            if ref is not None and abs(omega / ref - 1.0) > tol:
                turns = ref / omega
                if round(turns) >= 2 and abs(turns / round(turns) - 1.0) <= tol:
                    self.counters["missed_keyphasor_marks"] += int(round(turns)) - 1
                else:
                    self.restart(f"speed change {ref:.6g} -> {omega:.6g} rad/s "
                                 "(keyphasor interval)", at=tk, settle_speed=omega)
                    self._ref_speed = omega
            elif ref is None:
                self._ref_speed = omega
        self._keys.append(tk)
        self._last_key = tk
        self.counters["keyphasor_marks"] += 1
        self._version += 1

    def add_speed(self, t, speed, angle=math.nan, accel=math.nan) -> None:
        """Running speed (rad/s) at time ``t`` (s); optionally the shaft angle (rad)
        and the angular acceleration (rad/s²) there, as on the speed topic."""
        try:
            t, speed = float(t), float(speed)
            angle = float(angle) if angle is not None else math.nan
            accel = float(accel) if accel is not None else math.nan
        except (TypeError, ValueError):
            self._event(self._last_t, "speed input rejected", "rejected_speed")
            return
        if not (math.isfinite(t) and math.isfinite(speed)):
            self._event(self._last_t, "non-finite speed", "rejected_speed")
            return
        if speed <= 0.0:
            if self._ref_speed is not None or self._n:
                self.restart(f"shaft not turning (speed {speed:.6g} rad/s)", at=t)
            self._ref_speed = None
            self._speed = None
            return
        ref = self._ref_speed
        if ref is not None and abs(speed / ref - 1.0) > self.config.speed_tolerance:
            at = t + (0.5 / self._fs if self._fs else 0.0)
            self.restart(f"speed change {ref:.6g} -> {speed:.6g} rad/s", at=at,
                         settle_speed=speed)
        if ref is None or abs(speed / ref - 1.0) > self.config.speed_tolerance:
            self._ref_speed = speed
        self._speed = _SpeedSample(t, speed, angle, accel)
        self._version += 1

    # ---- output ----------------------------------------------------------------------

    def _flag_restart(self, flags: list) -> None:
        if self._last_restart and not any(self._last_restart.startswith(f) for f in flags):
            flags.insert(0, "window restarted: " + self._last_restart)

    def _recent_events(self) -> list[str]:
        """Events since the window started (restarts say why)."""
        first = float(self._t_chunks[0][0]) if self._t_chunks else None
        return [reason for t, reason in self.events
                if t is None or first is None or t >= first - 1e-9][-5:]

    # ---- phase reference ---------------------------------------------------------------
    def _marks(self, t: np.ndarray, v: np.ndarray, fs: float) -> tuple[np.ndarray, str, str]:
        """Revolution marks (θ = 2πk) covering the buffered samples, how they were
        obtained, and a note for the flags."""
        keys = np.array([k for k in self._keys if t[0] <= k <= t[-1]])
        period = self._period()
        if keys.size >= 2:
            period = period or float(np.median(np.diff(keys)))
            if keys[-1] >= t[-1] - 2.5 * period and keys[0] <= t[0] + 2.5 * period:
                return _fill_missing(keys, period), "keyphasor", ""
        sp = self._speed
        if sp is not None and sp.t >= t[0]:            # a speed sample inside the buffer
            angle = sp.angle if math.isfinite(sp.angle) else 0.0
            note = "no keyphasor: sampling from the speed topic's shaft angle"
            if not math.isfinite(sp.angle):
                note = "no keyphasor and no shaft angle: sampling on the speed, phase unreferenced"
            per = TWO_PI / sp.speed
            t0 = sp.t - angle / sp.speed
            m = np.arange(math.ceil((t[0] - t0) / per - 1e-9), math.floor((t[-1] - t0) / per) + 1)
            return t0 + m * per, "speed", note
        omega = _dominant_speed(v, fs)
        if omega is None:
            return np.zeros(0), "none", "no keyphasor, no speed and no spectral line"
        per = TWO_PI / omega
        return (t[0] + per * np.arange(math.floor((t[-1] - t[0]) / per) + 1), "spectrum",
                "no keyphasor and no speed: running speed from the strongest spectral line "
                "(taken as 1X), phase unreferenced")


def _finite_positive(v) -> float | None:
    try:
        v = float(v)
    except (TypeError, ValueError):
        return None
    return v if math.isfinite(v) and v > 0 else None


def _end_of_last_long_run(bad: np.ndarray, max_run: int) -> int | None:
    """Index just after the last run of more than ``max_run`` True values, or None."""
    if bad.sum() <= max_run:
        return None
    edges = np.flatnonzero(np.diff(np.r_[0, bad.astype(np.int8), 0]))
    starts, ends = edges[0::2], edges[1::2]
    long = (ends - starts) > max_run
    return int(ends[long][-1]) if long.any() else None


def _longest_run(mask: np.ndarray) -> int:
    if not mask.any():
        return 0
    edges = np.flatnonzero(np.diff(np.r_[0, mask.astype(np.int8), 0]))
    return int((edges[1::2] - edges[0::2]).max())


def interpolate_nan(t: np.ndarray, v: np.ndarray) -> np.ndarray:
    out = v.copy()
    for j in range(v.shape[1]):
        bad = np.isnan(v[:, j])
        if bad.any() and (~bad).sum() >= 2:
            out[bad, j] = np.interp(t[bad], t[~bad], v[~bad, j])
        elif bad.any():
            out[:, j] = 0.0
    return out


def _fill_missing(keys: np.ndarray, period: float) -> np.ndarray:
    """Insert evenly spaced marks where whole revolutions were missed."""
    gaps = np.diff(keys)
    turns = np.maximum(np.rint(gaps / period).astype(int), 1)
    if np.all(turns == 1):
        return keys
    pieces = [keys[:1]]
    for a, g, m in zip(keys[:-1], gaps, turns):
        pieces.append(a + g * np.arange(1, m + 1) / m)
    return np.concatenate(pieces)


def _dominant_speed(v: np.ndarray, fs: float) -> float | None:
    """Running speed (rad/s) from the strongest line of the compressor y probe."""
    seg = v[-min(len(v), 1 << 15):, 1]
    seg = seg[np.isfinite(seg)]
    if seg.size < 64:
        return None
    lines = dominant_lines(amplitude_spectrum(seg, fs), n=1)
    if not lines or not lines[0].frequency_hz > 0:
        return None
    return TWO_PI * lines[0].frequency_hz
