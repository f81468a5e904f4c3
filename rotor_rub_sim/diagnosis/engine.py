"""Live fault diagnosis from the proximity probes: spectra, Poincaré points,
motion type, orbit shape and a rub diagnosis per disc.

:class:`DiagnosisEngine` is fed probe blocks (sample times and the disc probe
channels), keyphasor times and the running speed, keeps a sliding window of
the last ``window_revolutions`` whole revolutions and computes, on request
(:meth:`DiagnosisEngine.result`), per disc:

- the Hann amplitude spectrum of x and y and the full (forward / backward
  whirl) spectrum, in µm, on Hz and orders (:mod:`.spectrum`);
- the synchronous orders 1X, 2X, 3X, ½X, ⅓X (amplitude, and the phase lag from
  the keyphasor mark to the positive peak), fitted jointly on the keyphasor
  shaft angle; the strongest non-synchronous lines;
- keyphasor-synchronous (x, y) samples, interpolated (:mod:`.poincare`), and
  the motion type from the project's one classifier (:mod:`.classify`);
- orbit shape: centre shift, +y / −y extent from the static position,
  flattening, clipping and dwell on the convex-point side;
- the rub diagnosis from these features only (never from contact forces).

Everything is pure numpy / scipy (no ROS). No input makes it raise: bad blocks
are dropped and counted, NaN / out-of-range samples are interpolated or make
the window restart, a gap or a speed change restarts the window, a missing
keyphasor falls back to the speed topic's shaft angle (or, without that, to
the strongest spectral line), and every such event is reported in the
result's ``flags``. Features, thresholds and their calibration:
``docs/diagnosis.md``.

Units: inputs in SI (s, m, rad/s, rad); amplitudes in the results in µm,
phases in degrees, frequencies in Hz.

>>> import numpy as np
>>> eng = DiagnosisEngine(DiagnosisConfig(window_revolutions=16), sample_rate=5000.0)
>>> t = np.arange(5000) / 5000.0
>>> w = 2 * np.pi * 25.0                     # 25 Hz, a forward circular 1X orbit
>>> xy = 20e-6 * np.stack([np.cos(w * t), np.sin(w * t)] * 2, axis=1)
>>> eng.add_probes(t, xy)
[]
>>> eng.add_keyphasor(np.arange(25) / 25.0)
>>> res = eng.result()
>>> res.status, res.discs["compressor"].motion.label, res.rub.suspected
('ok', '1T', False)
>>> round(res.discs["compressor"].orders["1X"].amplitude_y, 3)
20.0
"""
from __future__ import annotations

import math
import time
from collections import Counter, deque
from dataclasses import dataclass, field, replace
from functools import lru_cache
from typing import Mapping

import numpy as np
from scipy.signal import butter, sosfiltfilt

from rotor_rub_sim.core.slots import DISC_PROBE_COLUMNS
from rotor_rub_sim.signals.classify import Classification, ClassifierConfig, classify
from rotor_rub_sim.diagnosis.marks import BEHIND, RESYNC, MarkGate
from rotor_rub_sim.signals.poincare import keyphasor_sample
from rotor_rub_sim.signals.spectrum import amplitude_spectrum, dominant_lines, full_spectrum, \
    synchronous_orders

TWO_PI = 2.0 * math.pi
UM = 1e6
#: probe channels the engine uses, in the contract's field names; columns of ``probes``
DISC_CHANNELS = {"compressor": ("x_compressor", "y_compressor"),
                 "turbine": ("x_turbine", "y_turbine")}
DISCS = tuple(DISC_CHANNELS)
_CHANNELS = tuple(c for pair in DISC_CHANNELS.values() for c in pair)
#: columns of the simulator's 8-channel probe array used for the 4 channels above
_PROBE8_COLUMNS = tuple(c for disc in DISC_CHANNELS for c in DISC_PROBE_COLUMNS[disc])
#: synchronous orders extracted (name -> order)
ORDERS = {"1X": 1.0, "2X": 2.0, "3X": 3.0, "1/2X": 0.5, "1/3X": 1.0 / 3.0}

# Fixed constants (not tuning knobs; see docs/diagnosis.md "Thresholds and why").
SIGNIFICANCE = 5.0        # an order or line counts only above 5 sigma of its noise estimate
NOISE_TOL_FACTOR = 2.0    # classifier abs_tol = 2 x noise floor per coordinate (one point)
GAP_FACTOR = 1.5          # next sample later than 1.5 sample periods: a gap
CLOCK_RESET_S = 1.0       # a block older than the newest sample by more than this: clock reset
LOWPASS_ORDER = 12.0      # orbit shape, lines, spectral vote: on x, y low-passed at 12X ...
DECIMATE_MARGIN = 2.5     # ... and decimated to >= 2.5 x that cutoff (docs: "Performance")
TOP_BAND = 0.1            # "near the top": within the upper 10 % of the y range
NON1T_CONFIDENCE = 0.5    # a non-1T motion type counts as rub evidence above this confidence
STEADY_DRIFT = 0.05       # Poincaré mean moving by > 5 % of the orbit between halves: not steady
MAX_BAD_FRACTION = 0.05   # more invalid samples than this in the window: no diagnosis
LINE_GUARD_BINS = 4       # bins around every k/1, k/2, k/3 order excluded from non-sync lines
LINE_DYNAMIC_RANGE = 1e-3  # lines below 1e-3 of the channel's largest bin (Hann leakage) ignored
KEY_SPLINE_HALF_WIDTH = 12  # samples either side of a mark fed to the keyphasor spline (below)
LEVEL_OK, LEVEL_WARN, LEVEL_ERROR = 0, 1, 2


@dataclass(frozen=True)
class DiagnosisConfig:
    """Settings of the engine (the node exposes each as a ROS parameter).

    Attributes:
        window_revolutions: revolutions in the analysis window (sliding).
        min_revolutions: fewest revolutions analysed while the window fills.
        settle_revolutions: revolutions discarded after a speed change (the
            transient of the step; gaps and bad samples need none).
        noise_floor: probe noise RMS, m; sets the significance of spectral
            figures and the classifier's ``abs_tol``.
        harmonic_threshold: rub evidence when ``sqrt(2X² + 3X²) / 1X`` of a
            disc's y probe (or the backward 2X/3X whirl over forward 1X) exceeds it
            (the rotor is linear without contact; on a machine with residual 2X
            set it above that baseline).
        subharmonic_threshold: rub evidence when ``sqrt(½X² + ⅓X²) / 1X`` exceeds it.
        dc_shift_threshold: a disc whose mean y is below the static position by
            more than this fraction of its 1X amplitude (pushed away from its
            convex point; significant against the noise) is rub evidence and
            locates the rub there.
        compliance: static compliance of the rotor between the y DOFs of the
            compressor and turbine discs, ((c_cc, c_ct), (c_tc, c_tt)) in m/N
            (``static_compliance`` of the rotor model), or None. Given it, the mean
            normal force at each convex point follows from the discs' mean y
            (exact for a periodic steady state: K mean(u) = mean(f), the unbalance
            has no mean), and a point whose force exceeds ``force_threshold`` is
            rub evidence and locates the rub there; without it, or when no force
            is significant, the centre-shift rule below locates it.
        force_threshold: N; smallest estimated mean contact force that counts.
        speed_tolerance: relative speed change that restarts the window.
        max_displacement: |sample| above this (m) is out of the probe range.
        spectrum_max_order: published spectra stop at this order.
        n_lines: non-synchronous lines reported per disc.
        max_bad_run: a run of more invalid samples than this restarts the
            window after it; shorter runs are interpolated.
        max_buffer_s: longest history kept, s (when the speed is unknown).
    """

    window_revolutions: int = 120
    min_revolutions: int = 16
    settle_revolutions: int = 10
    noise_floor: float = 0.5e-6
    harmonic_threshold: float = 0.001
    subharmonic_threshold: float = 0.01
    dc_shift_threshold: float = 0.002
    compliance: tuple | None = None
    force_threshold: float = 0.05
    speed_tolerance: float = 0.01
    max_displacement: float = 5e-3
    spectrum_max_order: float = 10.0
    n_lines: int = 5
    max_bad_run: int = 5
    max_buffer_s: float = 20.0

    def validated(self) -> "DiagnosisConfig":
        """A copy with every field forced into its sane range (never raises)."""
        def num(v, lo, default, hi=math.inf):
            try:
                v = float(v)
            except (TypeError, ValueError):
                return default
            return default if not math.isfinite(v) else min(max(v, lo), hi)
        d = DiagnosisConfig()
        win = int(num(self.window_revolutions, 4, d.window_revolutions, 10_000))
        return DiagnosisConfig(
            window_revolutions=win,
            min_revolutions=int(num(self.min_revolutions, 2, d.min_revolutions, win)),
            settle_revolutions=int(num(self.settle_revolutions, 0, d.settle_revolutions, 10_000)),
            noise_floor=num(self.noise_floor, 0.0, d.noise_floor),
            harmonic_threshold=num(self.harmonic_threshold, 1e-9, d.harmonic_threshold),
            subharmonic_threshold=num(self.subharmonic_threshold, 1e-9, d.subharmonic_threshold),
            dc_shift_threshold=num(self.dc_shift_threshold, 1e-9, d.dc_shift_threshold),
            compliance=_valid_compliance(self.compliance),
            force_threshold=num(self.force_threshold, 0.0, d.force_threshold),
            speed_tolerance=num(self.speed_tolerance, 1e-6, d.speed_tolerance, 0.5),
            max_displacement=num(self.max_displacement, 1e-9, d.max_displacement),
            spectrum_max_order=num(self.spectrum_max_order, 1.0, d.spectrum_max_order, 1000.0),
            n_lines=int(num(self.n_lines, 0, d.n_lines, 50)),
            max_bad_run=int(num(self.max_bad_run, 0, d.max_bad_run, 10_000)),
            max_buffer_s=num(self.max_buffer_s, 0.1, d.max_buffer_s, 3600.0))


def _valid_compliance(value) -> tuple | None:
    """A finite, invertible 2x2 compliance as nested tuples, else None (never raises)."""
    if value is None:
        return None
    try:
        c = np.asarray(value, dtype=float).reshape(2, 2)
        if not np.all(np.isfinite(c)) or abs(np.linalg.det(c)) < 1e-300:
            return None
    except (TypeError, ValueError):
        return None
    return tuple(tuple(float(v) for v in row) for row in c)


# ----------------------------------------------------------------------------- results


@dataclass(frozen=True)
class OrderFigures:
    """One synchronous order of a disc: amplitudes (µm) and phase lags (deg, 0..360)
    from the keyphasor mark to the positive peak of x and y (NaN if unreferenced)."""

    order: float
    amplitude_x: float
    amplitude_y: float
    phase_x: float
    phase_y: float


@dataclass(frozen=True)
class SpectralLine:
    """A non-synchronous line: frequency (Hz), order, amplitude (µm), channel (x/y)."""

    frequency_hz: float
    order: float
    amplitude: float
    channel: str


@dataclass
class DiscDiagnosis:
    """Everything the engine says about one disc over the window."""

    disc: str
    analysed: bool = False
    orders: dict = field(default_factory=dict)          # name -> OrderFigures
    lines: list = field(default_factory=list)           # [SpectralLine], strongest first
    spectrum: dict = field(default_factory=dict)        # contract spectrum fields -> arrays
    forward_1x: float = math.nan                        # µm, full spectrum at +1X
    backward_1x: float = math.nan                       # µm, full spectrum at -1X
    backward_harmonic_ratio: float = math.nan           # sqrt(B2² + B3²) / F1
    harmonic_ratio: float = math.nan                    # sqrt(2X² + 3X²) / 1X (y)
    subharmonic_ratio: float = math.nan                 # sqrt(½X² + ⅓X²) / 1X (y)
    orbit: dict = field(default_factory=dict)           # orbit-shape features
    poincare_t: np.ndarray = field(default_factory=lambda: np.zeros(0))
    poincare_x: np.ndarray = field(default_factory=lambda: np.zeros(0))
    poincare_y: np.ndarray = field(default_factory=lambda: np.zeros(0))
    motion: Classification = field(
        default_factory=lambda: Classification("unknown", None, 0.0, {"reason": "no data"}))
    steady: bool = True
    dc_significant: bool = False                        # |mean y| above 5 sigma of its noise
    bad_samples: int = 0
    rub: bool = False
    rub_possible: bool = False                          # lifted towards its point by a rub
    rub_confidence: float = 0.0
    rub_evidence: list = field(default_factory=list)
    level: int = LEVEL_WARN
    message: str = "no data"


@dataclass
class RubDiagnosis:
    """Rotor-level rub verdict: suspected?, at which discs, confidence, evidence."""

    suspected: bool = False
    discs: tuple = ()
    confidence: float = 0.0
    evidence: list = field(default_factory=list)
    location_certain: bool = True


@dataclass
class DiagnosisResult:
    """One evaluation of the window (see :meth:`DiagnosisEngine.result`).

    ``status``: ``ok`` (full window), ``filling`` (analysed on fewer than
    ``window_revolutions``, or too few to analyse: then ``discs`` are empty
    shells), ``no data`` or ``error``. Times in s of the probe clock.
    """

    status: str
    t_start: float = math.nan
    t_end: float = math.nan
    revolutions: int = 0
    target_revolutions: int = 0
    n_samples: int = 0
    sample_rate: float = math.nan
    speed: float = math.nan
    sampling: str = "none"
    flags: list = field(default_factory=list)
    discs: dict = field(default_factory=dict)
    rub: RubDiagnosis = field(default_factory=RubDiagnosis)
    counters: dict = field(default_factory=dict)
    last_block_wall: float | None = None     # time.monotonic() when the newest block arrived
    t_last_sample: float = math.nan          # newest buffered sample, s (probe clock)
    compute_s: float = 0.0

    @property
    def stamp_ns(self) -> int:
        """Stamp for the outputs: the window's last sample time, ns (0 if none)."""
        return int(round(self.t_end * 1e9)) if math.isfinite(self.t_end) else 0

    def statuses(self, hardware_id: str = "rotor_diagnosis", name_prefix: str = "") -> list[dict]:
        """One diagnostic status per disc ({name, hardware_id, level, message, values})
        for :func:`rotor_rub_sim.wire.messages.encode_diagnostics`."""
        prefix = name_prefix or f"{hardware_id}: "
        return [{"name": prefix + disc, "hardware_id": hardware_id, "level": d.level,
                 "message": d.message, "values": status_values(self, d)}
                for disc, d in self.discs.items()]


def _fmt(v, digits: int = 6) -> str:
    if isinstance(v, (bool, np.bool_)):
        return "true" if v else "false"
    if isinstance(v, (int, np.integer)):
        return str(int(v))
    try:
        f = float(v)
    except (TypeError, ValueError):
        return str(v)
    return "nan" if not math.isfinite(f) else f"{f:.{digits}g}"


def status_values(res: DiagnosisResult, d: DiscDiagnosis) -> dict[str, str]:
    """The key/value pairs of a disc's /diagnostics status (keys in docs/diagnosis.md)."""
    v = {"status": res.status, "window_start_s": _fmt(res.t_start, 10),
         "window_end_s": _fmt(res.t_end, 10), "last_sample_s": _fmt(res.t_last_sample, 10),
         "window_revolutions": _fmt(res.revolutions),
         "target_revolutions": _fmt(res.target_revolutions), "samples": _fmt(res.n_samples),
         "sample_rate_hz": _fmt(res.sample_rate), "speed_rad_s": _fmt(res.speed),
         "running_frequency_hz": _fmt(res.speed / TWO_PI if math.isfinite(res.speed) else math.nan),
         "sampling": res.sampling}
    for name, o in d.orders.items():
        key = name.replace("/", "_").replace("X", "x").lower()     # 1x, 2x, 1_2x, 1_3x
        v[f"amp_{key}_x_um"] = _fmt(o.amplitude_x)
        v[f"amp_{key}_y_um"] = _fmt(o.amplitude_y)
        if name == "1X":
            v["phase_1x_x_deg"] = _fmt(o.phase_x, 5)
            v["phase_1x_y_deg"] = _fmt(o.phase_y, 5)
    for i, line in enumerate(d.lines):
        v[f"line{i + 1}"] = (f"{line.frequency_hz:.4g} Hz ({line.order:.4g}X) "
                             f"{line.amplitude:.4g} um {line.channel}")
    v.update({"forward_1x_um": _fmt(d.forward_1x), "backward_1x_um": _fmt(d.backward_1x),
              "backward_harmonic_ratio": _fmt(d.backward_harmonic_ratio),
              "harmonic_ratio": _fmt(d.harmonic_ratio),
              "subharmonic_ratio": _fmt(d.subharmonic_ratio)})
    for key, value in d.orbit.items():
        v[key] = _fmt(value)
    v.update({"motion": d.motion.label, "motion_confidence": _fmt(d.motion.confidence, 3),
              "poincare_points": _fmt(len(d.poincare_t)), "steady": _fmt(d.steady),
              "rub_suspected": _fmt(res.rub.suspected), "rub_at_disc": _fmt(d.rub),
              "rub_possible": _fmt(d.rub_possible),
              "rub_confidence": _fmt(d.rub_confidence, 3),
              "rub_rotor_confidence": _fmt(res.rub.confidence, 3),
              "rub_discs": ",".join(res.rub.discs) or "none",
              "rub_evidence": "; ".join(d.rub_evidence) or "none",
              "rub_rotor_evidence": "; ".join(res.rub.evidence) or "none",
              "bad_samples_in_window": _fmt(d.bad_samples),
              "flags": "; ".join(res.flags) or "none",
              "compute_ms": _fmt(res.compute_s * 1e3, 4)})
    for key, value in sorted(res.counters.items()):
        v[f"count_{key}"] = _fmt(value)
    return v


# ----------------------------------------------------------------------------- engine


@dataclass
class _SpeedSample:
    t: float
    speed: float
    angle: float
    accel: float


class DiagnosisEngine:
    """Sliding-window diagnosis of the disc probes (see the module docstring).

    Args:
        config: :class:`DiagnosisConfig` (sanitised; never raises).
        sample_rate: probe sample rate, Hz; None infers it from the sample times.

    Feed it with :meth:`add_probes` (or :meth:`add_columns`), :meth:`add_keyphasor`
    and :meth:`add_speed` in arrival order; call :meth:`result` at any time.
    """

    def __init__(self, config: DiagnosisConfig | None = None, sample_rate: float | None = None):
        self.config = (config or DiagnosisConfig()).validated()
        fs = _finite_positive(sample_rate)
        self._fs_given = fs
        self.counters: Counter = Counter()
        self.events: deque = deque(maxlen=20)      # (t, reason) of the latest restarts / faults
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
        self._cached: tuple[int, DiagnosisResult] | None = None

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
            values = np.stack([np.asarray(columns[c], dtype=float).ravel() for c in _CHANNELS],
                              axis=1)
        except Exception as exc:   # noqa: BLE001 -- any malformed input is counted, never raised
            return self._garbage("probe block without the disc channels "
                                 f"({exc.__class__.__name__})")
        return self.add_probes(t, values, wall_time)

    def add_probes(self, t, probes, wall_time: float | None = None) -> list[str]:
        """A probe block: sample times ``t`` (s, (n,)) and ``probes`` (m), either the
        simulator's 8 columns (``PROBE_CHANNELS`` order) or the 4 disc columns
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
            v = v[:, _PROBE8_COLUMNS]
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
        bad = ~np.isfinite(v) | (np.abs(v) > self.config.max_displacement)
        if bad.any():
            v[bad] = np.nan
            nbad = int(bad.any(axis=1).sum())
            self.counters["invalid_samples"] += nbad
            problems.append(f"{nbad} invalid samples")
            cut = _end_of_last_long_run(bad.any(axis=1), self.config.max_bad_run)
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
    def result(self) -> DiagnosisResult:
        """Diagnosis of the current window (cached until new input arrives)."""
        if self._cached is not None and self._cached[0] == self._version:
            return self._cached[1]
        start = time.perf_counter()
        try:
            res = self._result()
        except Exception as exc:   # noqa: BLE001 -- reported, never raised
            res = DiagnosisResult("error", flags=[f"analysis failed: {exc.__class__.__name__}: "
                                                  f"{exc}"])
            res.discs = {d: DiscDiagnosis(d, message=f"analysis failed: {exc}") for d in DISCS}
            self.counters["analysis_errors"] += 1
        res.counters = dict(self.counters)
        res.last_block_wall = self._last_wall
        res.t_last_sample = self._last_t if self._last_t is not None else math.nan
        res.compute_s = time.perf_counter() - start
        self._cached = (self._version, res)
        return res

    def _result(self) -> DiagnosisResult:
        cfg = self.config
        flags = self._recent_events()
        if self._n == 0 or self._fs is None:
            res = DiagnosisResult("no data", flags=flags or ["waiting for probe data"])
            why = "no probe data" if not flags else f"no valid samples ({flags[-1]})"
            res.discs = {d: DiscDiagnosis(d, message=why) for d in DISCS}
            return res
        t = np.concatenate(self._t_chunks)
        v = np.concatenate(self._v_chunks)
        fs = self._fs
        marks, sampling, note = self._marks(t, v, fs)
        if note:
            flags.append(note)
        revs = max(len(marks) - 1, 0)
        base = DiagnosisResult("filling", t_start=float(t[0]), t_end=float(t[-1]),
                               revolutions=revs, target_revolutions=cfg.window_revolutions,
                               n_samples=int(t.size), sample_rate=fs, sampling=sampling,
                               flags=flags)
        if revs < cfg.min_revolutions:
            self._flag_restart(base.flags)
            base.flags.append(f"window filling: {revs}/{cfg.window_revolutions} revolutions "
                              f"(analysis from {cfg.min_revolutions})")
            base.discs = {d: DiscDiagnosis(d, message=f"window filling ({revs}/"
                                                       f"{cfg.window_revolutions} rev)")
                          for d in DISCS}
            return base
        marks = marks[-(cfg.window_revolutions + 1):]
        revs = len(marks) - 1
        i0, i1 = np.searchsorted(t, marks[0]), np.searchsorted(t, marks[-1])
        w0, w1 = max(i0 - 3, 0), min(i1 + 3, t.size)      # a few samples more for the splines
        t_wide, v_wide = t[w0:w1], v[w0:w1]
        tw, vw = t[i0:i1], v[i0:i1]
        speed = TWO_PI * revs / (marks[-1] - marks[0])
        res = replace(base, status="ok" if revs >= cfg.window_revolutions else "filling",
                      t_start=float(tw[0]), t_end=float(tw[-1]), revolutions=revs,
                      n_samples=int(tw.size), speed=speed)
        if res.status == "filling":
            res.flags.append(f"window filling: {revs}/{cfg.window_revolutions} revolutions")
            self._flag_restart(res.flags)
        bad = np.isnan(vw)
        if bad.any(axis=1).mean() > MAX_BAD_FRACTION:
            res.status = "error"
            res.flags.append(f"{int(bad.any(axis=1).sum())} invalid samples in the window: "
                             "no diagnosis")
            res.discs = {d: DiscDiagnosis(d, message="too many invalid samples") for d in DISCS}
            return res
        bad_wide = np.isnan(v_wide).any(axis=1)
        if bad.any():
            res.flags.append(f"{int(bad.any(axis=1).sum())} invalid samples interpolated")
            v_wide = _interpolate_nan(t_wide, v_wide)
            vw = v_wide[i0 - w0:i1 - w0]
        phase_ref = sampling != "spectrum" and "unreferenced" not in (note or "")
        # one zero-phase low-pass at 12X for all channels, then decimation (see "Performance"
        # in docs/diagnosis.md): orders, spectra, lines and the spectral vote on (td, vd)
        cutoff = LOWPASS_ORDER * speed / TWO_PI
        lp = _lowpass(vw, fs, cutoff)
        dec = max(1, int(fs // (DECIMATE_MARGIN * cutoff))) if cutoff < 0.4 * fs else 1
        td, vd, fs_d = tw[::dec], lp[::dec], fs / dec
        theta = np.interp(td, marks, TWO_PI * np.arange(revs + 1))
        fits = synchronous_orders(vd, fs_d, speed, tuple(ORDERS.values()), theta=theta)
        spec = amplitude_spectrum(vd, fs_d, "hann", speed).in_micrometres()
        local = _around(t_wide, marks[:-1], KEY_SPLINE_HALF_WIDTH)
        keyed = keyphasor_sample(t_wide[local], v_wide[local], marks[:-1])
        near_bad = _near(keyed.t, t_wide, bad_wide)
        res.discs = {}
        for j, disc in enumerate(DISCS):
            cols = (2 * j, 2 * j + 1)
            res.discs[disc] = self._disc(disc, cols, tw.size, lp, vd, fs_d, speed, fits, spec,
                                         keyed, near_bad, int(bad[:, cols].any(axis=1).sum()),
                                         phase_ref)
        self._decide(res)
        return res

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

    # ---- one disc ------------------------------------------------------------------------
    def _disc(self, disc, cols, n, lp, vd, fs_d, speed, fits, spec, keyed, near_bad, nbad,
              phase_ref) -> DiscDiagnosis:
        """One disc's figures. ``n``: samples in the window at the probe rate (the noise
        formulas); ``lp``: the window low-passed at 12X, full rate; ``vd``: the same
        decimated to ``fs_d`` (orders ``fits`` and ``spec`` were computed on it)."""
        cfg = self.config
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

        order_axis = spec.frequency_hz / (speed / TWO_PI)
        top = order_axis <= cfg.spectrum_max_order
        ax, ay = spec.amplitude[:, jx], spec.amplitude[:, jy]
        d.spectrum = {"frequency": spec.frequency_hz[top], "order": order_axis[top],
                      "amplitude_x": ax[top], "amplitude_y": ay[top],
                      "forward": fwd[top], "backward": bwd[top]}
        d.lines = self._lines(spec.frequency_hz, ax, ay, k1, speed, bin_noise, spec)

        px, py = keyed.values[:, jx].copy(), keyed.values[:, jy].copy()
        px[near_bad], py[near_bad] = np.nan, np.nan
        d.poincare_t, d.poincare_x, d.poincare_y = keyed.t, px, py

        xl, yl = lp[:, jx], lp[:, jy]
        d.orbit = _orbit_features(xl, yl, d.orders["1X"])
        d.dc_significant = abs(d.orbit["mean_y_um"]) > SIGNIFICANCE * cfg.noise_floor * UM \
            / math.sqrt(n)
        size = (max(float(np.ptp(xl)) / 2, cfg.noise_floor, 1e-12),
                max(float(np.ptp(yl)) / 2, cfg.noise_floor, 1e-12))
        ccfg = ClassifierConfig(scale=size, abs_tol=(NOISE_TOL_FACTOR * cfg.noise_floor,) * 2)
        points = np.stack([px, py], axis=1)
        d.motion = classify(points, config=ccfg)
        if d.motion.kind != "periodic":     # QP vs chaos: add the spectral vote (costly)
            d.motion = classify(points, signal=yd, sample_rate=fs_d, speed=speed, config=ccfg)
        d.steady = _steady(px, py, size)
        return d

    def _lines(self, freq, ax, ay, k1: float, speed: float, bin_noise: float,
               spec) -> list[SpectralLine]:
        """Strongest lines away from every k/1, k/2, k/3 order (non-synchronous), up to
        ``spectrum_max_order``; searched on the larger of x and y per bin (one search),
        each line named by its larger channel."""
        if self.config.n_lines == 0:
            return []
        idx = np.arange(freq.size)
        keep = freq <= self.config.spectrum_max_order * speed / TWO_PI
        for q in (1, 2, 3):
            keep &= _nearest_grid(idx, k1 / q) > LINE_GUARD_BINS
        both = np.maximum(ax, ay)
        level = max(bin_noise, LINE_DYNAMIC_RANGE * float(both[1:].max(initial=0.0)))
        amp = np.where(keep & (both > level), both, 0.0)
        if not amp.any():
            return []
        out = []
        for line in dominant_lines(replace(spec, amplitude=amp), n=self.config.n_lines,
                                   min_rel=0.01):
            k = int(np.argmin(np.abs(freq - line.frequency_hz)))
            out.append(SpectralLine(line.frequency_hz, float(line.order), line.amplitude,
                                    "x" if ax[k] >= ay[k] else "y"))
        return out

    # ---- the rub decision ---------------------------------------------------------------
    def _decide(self, res: DiagnosisResult) -> None:
        """Rub evidence per disc (nonlinearity, centre shift), rotor-level suspicion, then
        the location from the centre shift (docs/diagnosis.md, "Rub decision")."""
        cfg = self.config
        discs = res.discs
        rotor_ev: list[tuple[str, float]] = []     # (text, strength in 0.5..1)
        pushed = {}                                 # disc -> dc_shift, pushed off its point
        for name, d in discs.items():
            d.rub_evidence = []
            s = d.orbit.get("dc_shift", math.nan)
            if d.dc_significant and math.isfinite(s) and s < -cfg.dc_shift_threshold:
                pushed[name] = s
                text = (f"centre of {name} {d.orbit['mean_y_um']:.3g} um from the static "
                        f"position ({s:+.3g} of 1X, away from the convex point)")
                rotor_ev.append((text, _strength(-s, cfg.dc_shift_threshold)))
                d.rub_evidence.append(text)
            for label, value, thr in (
                    ("harmonics 2X/3X", d.harmonic_ratio, cfg.harmonic_threshold),
                    ("sub-harmonics 1/2X, 1/3X", d.subharmonic_ratio, cfg.subharmonic_threshold),
                    ("backward whirl at 2X/3X", d.backward_harmonic_ratio, cfg.harmonic_threshold)):
                if math.isfinite(value) and value > thr:
                    text = f"{label} at {name}: {value:.3g} of 1X (> {thr:g})"
                    rotor_ev.append((text, _strength(value, thr)))
                    d.rub_evidence.append(text)
            m = d.motion
            if (m.kind != "unknown" and m.label != "1T" and m.confidence >= NON1T_CONFIDENCE
                    and d.steady and res.status == "ok"):
                text = f"{m.label} Poincaré at {name} (confidence {m.confidence:.2f})"
                rotor_ev.append((text, m.confidence))
                d.rub_evidence.append(text)
            if d.orbit.get("flattening", 0.0) > 0.0 and d.rub_evidence:
                d.rub_evidence.append(f"orbit flattened on the convex-point side "
                                      f"({d.orbit['flattening']:+.3g})")
        forced = self._contact_forces(res, rotor_ev)   # disc -> mean normal force (N)
        rub = RubDiagnosis()
        res.rub = rub
        if rotor_ev:
            rub.suspected = True
            rub.evidence = [text for text, _ in sorted(rotor_ev, key=lambda e: -e[1])]
            rub.confidence = float(max(s for _, s in rotor_ev))
            located = list(forced) or list(pushed)
            if not located:     # nonlinear but no centre clearly pushed: the lowest centre
                shift = {n: d.orbit.get("dc_shift", math.nan) for n, d in discs.items()}
                finite = {n: v for n, v in shift.items() if math.isfinite(v)}
                located = [min(finite, key=finite.get)] if finite else []
                rub.location_certain = False
            rub.discs = tuple(located)
            for name, d in discs.items():       # lifted towards its own point by the rub
                s = d.orbit.get("dc_shift", math.nan)
                if (name not in located and not forced and d.dc_significant
                        and math.isfinite(s) and s > cfg.dc_shift_threshold):
                    d.rub_possible = True
                    d.rub_evidence.insert(0, f"centre lifted towards its convex point "
                                             f"({s:+.3g} of 1X) by the rub at "
                                             f"{', '.join(located)}: it may rub too")
            for name in located:
                d = discs[name]
                d.rub = True
                if name in forced:
                    d.rub_confidence = rub.confidence * _strength(forced[name],
                                                                  cfg.force_threshold)
                elif rub.location_certain:
                    d.rub_confidence = rub.confidence * _strength(-pushed[name],
                                                                  cfg.dc_shift_threshold)
                else:
                    d.rub_confidence = 0.5 * rub.confidence
        self._levels(res)

    def _contact_forces(self, res: DiagnosisResult, rotor_ev: list) -> dict[str, float]:
        """Mean normal force per convex point from the discs' mean y and the static
        compliance (``config.compliance``): f = -C^-1 mean(y), positive pushing the disc
        away from its point. Each estimate goes into the disc's orbit figures; those
        above ``force_threshold`` and 5 sigma of the probe noise are rub evidence.
        Returns {disc: force} of those."""
        cfg = self.config
        if cfg.compliance is None:
            return {}
        names = DISCS
        ybar = np.array([res.discs[n].orbit.get("mean_y_um", math.nan) for n in names]) / UM
        if not np.all(np.isfinite(ybar)):
            return {}
        cinv = np.linalg.inv(np.asarray(cfg.compliance))
        force = -cinv @ ybar
        n = max(res.n_samples, 1)
        sigma = np.sqrt((cinv ** 2).sum(axis=1)) * cfg.noise_floor / math.sqrt(n)
        # a window mean is not exactly the steady-state mean (a fraction of a period of
        # the motion left over): allow dc_shift_threshold of each disc's 1X in mean y
        a1 = np.array([(res.discs[n].orders["1X"].amplitude_y if "1X" in res.discs[n].orders
                        else 0.0) for n in names]) / UM
        spread = np.sqrt(((cinv * (cfg.dc_shift_threshold * a1)) ** 2).sum(axis=1))
        out = {}
        for j, name in enumerate(names):
            d = res.discs[name]
            d.orbit["mean_contact_force_N"] = float(force[j])
            limit = max(cfg.force_threshold, SIGNIFICANCE * sigma[j], spread[j])
            if force[j] > limit:
                out[name] = float(force[j])
                text = (f"mean contact force at {name} {force[j]:.3g} N (static compliance "
                        f"x mean centre positions; > {limit:.2g} N)")
                rotor_ev.append((text, _strength(force[j], limit)))
                d.rub_evidence.insert(0, text)
        return out

    def _levels(self, res: DiagnosisResult) -> None:
        rub = res.rub
        for name, d in res.discs.items():
            m1 = d.orders.get("1X")
            amp = f"1X {m1.amplitude_y:.3g} um" if m1 else ""
            if d.rub:
                where = "" if rub.location_certain else " (location uncertain)"
                d.level = LEVEL_ERROR if rub.location_certain else LEVEL_WARN
                d.message = (f"rub at {name}{where}, confidence {d.rub_confidence:.2f}: "
                             f"{d.motion.label}, {amp}")
            elif rub.suspected:
                d.level = LEVEL_WARN if (d.rub_possible or not rub.location_certain) \
                    else LEVEL_OK
                lifted = ", centre lifted towards its convex point" if d.rub_possible else ""
                d.message = (f"rub at {', '.join(rub.discs)} (not here{lifted}): "
                             f"{d.motion.label}, {amp}")
            else:
                d.level = LEVEL_OK
                d.message = f"no rub: {d.motion.label}, {amp}"
            notes = []
            if res.status != "ok":
                notes.append(res.status)
            if res.sampling != "keyphasor":
                notes.append(f"sampling: {res.sampling}")
            if d.bad_samples:
                notes.append(f"{d.bad_samples} invalid samples")
            if not d.steady:
                notes.append("not steady")
            if notes:
                d.level = max(d.level, LEVEL_WARN)
                d.message += " [" + ", ".join(notes) + "]"


# ----------------------------------------------------------------------------- helpers


def feed_block(engine: DiagnosisEngine, block, noise=None, wall_time: float | None = None) -> None:
    """Feed a simulator :class:`~rotor_rub_sim.core.simulator.SampleBlock` the way
    the node receives it: probes (with ``noise.apply`` if given), keyphasor marks,
    then the speed (angle, speed, acceleration at the last sample)."""
    if len(block) == 0:
        return
    probes = block.probes if noise is None else noise.apply(block.probes)
    engine.add_probes(block.t, probes, wall_time)
    engine.add_keyphasor(block.keyphasor)
    accel = float(block.accel[-1]) if len(block.accel) else 0.0
    engine.add_speed(float(block.t[-1]), float(block.speed[-1]),
                     float(block.theta[-1]) % TWO_PI, accel)


def _finite_positive(v) -> float | None:
    try:
        v = float(v)
    except (TypeError, ValueError):
        return None
    return v if math.isfinite(v) and v > 0 else None


def _ratio(a: float, b: float) -> float:
    return a / b if b > 0 and math.isfinite(b) else math.nan


def _strength(value: float, threshold: float) -> float:
    """0.5 at the threshold, 1 one decade above (log scale)."""
    if not (value > 0 and threshold > 0):
        return 0.5
    return float(min(1.0, max(0.5, 0.5 + 0.5 * math.log10(value / threshold))))


def _end_of_last_long_run(bad: np.ndarray, max_run: int) -> int | None:
    """Index just after the last run of more than ``max_run`` True values, or None."""
    if bad.sum() <= max_run:
        return None
    edges = np.flatnonzero(np.diff(np.r_[0, bad.astype(np.int8), 0]))
    starts, ends = edges[0::2], edges[1::2]
    long = (ends - starts) > max_run
    return int(ends[long][-1]) if long.any() else None


def _interpolate_nan(t: np.ndarray, v: np.ndarray) -> np.ndarray:
    out = v.copy()
    for j in range(v.shape[1]):
        bad = np.isnan(v[:, j])
        if bad.any() and (~bad).sum() >= 2:
            out[bad, j] = np.interp(t[bad], t[~bad], v[~bad, j])
        elif bad.any():
            out[:, j] = 0.0
    return out


def _near(times: np.ndarray, t: np.ndarray, bad: np.ndarray, reach: int = 2) -> np.ndarray:
    """True for query times within ``reach`` samples of an invalid sample."""
    if not bad.any() or times.size == 0:
        return np.zeros(times.size, dtype=bool)
    i = np.clip(np.searchsorted(t, times), 0, t.size - 1)
    cum = np.r_[0, np.cumsum(bad)]
    lo, hi = np.clip(i - reach, 0, t.size), np.clip(i + reach + 1, 0, t.size)
    return (cum[hi] - cum[lo]) > 0


def _around(t: np.ndarray, times: np.ndarray, half_width: int) -> np.ndarray:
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


def _lowpass(v: np.ndarray, fs: float, cutoff_hz: float) -> np.ndarray:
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


__all__ = ["DISCS", "DiagnosisConfig", "DiagnosisEngine", "DiagnosisResult", "DiscDiagnosis",
           "OrderFigures", "RubDiagnosis", "SpectralLine", "feed_block", "status_values"]
