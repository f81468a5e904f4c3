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

The parts, one concern each: :mod:`.config` (the settings table and
:class:`DiagnosisConfig`), :mod:`.window` (buffering and input faults),
:mod:`.features` (per-disc figures), :mod:`.rules` (the decision),
:mod:`.results` (result types), :mod:`.status` (``/diagnostics`` key values);
this module runs one evaluation through them. Everything is pure numpy / scipy
(no ROS); no input makes it raise. Features, thresholds and their calibration:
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

from __future__ import annotations

import math
import time
from dataclasses import replace

import numpy as np

from rotor_rub_sim.signals.poincare import keyphasor_sample
from rotor_rub_sim.signals.spectrum import amplitude_spectrum, synchronous_orders

from .baseline import BaselineStore, compare
from .config import CHANNELS, DECIMATE_MARGIN, DISC_CHANNELS, DISCS, KEY_SPLINE_HALF_WIDTH, \
    LOWPASS_ORDER, MAX_BAD_FRACTION, ORDERS, SIGNIFICANCE, TWO_PI, UM, DiagnosisConfig
from .faults import Finding
from .features import around, disc_features, lowpass, near_invalid, subtract_runout, \
    with_runout
from .persistence import VerdictFilter
from .results import LEVEL_WARN, DiagnosisResult, DiscDiagnosis, OrderFigures, RubDiagnosis, \
    SpectralLine
from .rules import confirmed_rub, decide, levels
from .status import status_values
from .transducer import SPIKE_LOCK_SAMPLES, ProbeCheck, check_drift, check_probes, \
    dropout_fault, dropout_summary, repeats_every_turn, shaft_locked, spike_memory_fault
from .window import ProbeWindow, interpolate_nan


class DiagnosisEngine(ProbeWindow):
    """Sliding-window diagnosis of the disc probes (see the module docstring).

    Args:
        config: :class:`DiagnosisConfig` (sanitised; never raises).
        sample_rate: probe sample rate, Hz; None infers it from the sample times.

    Feed it with :meth:`add_probes` (or :meth:`add_columns`), :meth:`add_keyphasor`
    and :meth:`add_speed` in arrival order; call :meth:`result` at any time.
    """

    def __init__(self, config: DiagnosisConfig | None = None, sample_rate: float | None = None,
                 baselines: BaselineStore | None = None):
        super().__init__(config, sample_rate)
        self.baselines = baselines or BaselineStore()
        self._verdicts = VerdictFilter()
        # probe -> sample times of the spikes found on it (kept across window restarts, as
        # the dropouts: a sporadic spike need not fall in the current window)
        self.spike_times: dict[str, dict] = {p: {} for p in CHANNELS}   # time -> phase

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
            return self._shells(res, why)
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
            return self._shells(base, f"window filling ({revs}/{cfg.window_revolutions} rev)")
        marks = marks[-(cfg.window_revolutions + 1):]
        revs = len(marks) - 1
        i0, i1 = np.searchsorted(t, marks[0]), np.searchsorted(t, marks[-1])
        w0, w1 = max(i0 - 3, 0), min(i1 + 3, t.size)      # a few samples more for the splines
        t_wide, v_wide = t[w0:w1], v[w0:w1].copy()
        tw = t[i0:i1]
        speed = TWO_PI * revs / (marks[-1] - marks[0])
        res = replace(base, status="ok" if revs >= cfg.window_revolutions else "filling",
                      t_start=float(tw[0]), t_end=float(tw[-1]), revolutions=revs,
                      n_samples=int(tw.size), speed=speed)
        if res.status == "filling":
            res.flags.append(f"window filling: {revs}/{cfg.window_revolutions} revolutions")
            self._flag_restart(res.flags)
        checks = self._check_probes(v_wide[i0 - w0:i1 - w0], revs, fs)
        self._shaft_locked_spikes(checks, tw, marks, speed, fs, v_wide[i0 - w0:i1 - w0])
        for c in checks.values():                  # spikes are not the shaft: drop them
            if c.spikes.size:
                v_wide[c.spikes + (i0 - w0), CHANNELS.index(c.probe)] = np.nan
        self._remembered_spikes(checks)
        faulty = [CHANNELS.index(c.probe) for c in checks.values() if not c.ok]
        if faulty:   # a faulty probe's disc gets the transducer verdict; its missing samples
            part = v_wide[:, faulty]          # must not stop the other disc's analysis
            v_wide[:, faulty] = np.where(np.isnan(part), 0.0, part)
        vw = v_wide[i0 - w0:i1 - w0]
        bad = np.isnan(vw)
        if bad.any(axis=1).mean() > MAX_BAD_FRACTION:
            res.status = "error"
            res.flags.append(f"{int(bad.any(axis=1).sum())} invalid samples in the window: "
                             "no diagnosis")
            return self._shells(res, "too many invalid samples", checks)
        bad_wide = np.isnan(v_wide).any(axis=1)
        if bad.any():
            res.flags.append(f"{int(bad.any(axis=1).sum())} invalid samples interpolated")
            v_wide = interpolate_nan(t_wide, v_wide)
        phase_ref = sampling != "spectrum" and "unreferenced" not in (note or "")
        runout = self.baselines.runout() if phase_ref else {}
        if runout:                                 # slow-roll compensation, before anything
            theta_wide = np.interp(t_wide, marks, TWO_PI * np.arange(revs + 1))
            v_wide = subtract_runout(v_wide, theta_wide, runout)
            res.flags.append("slow-roll vectors subtracted")
        vw = v_wide[i0 - w0:i1 - w0]
        # one zero-phase low-pass at 12X for all channels, then decimation (see "Performance"
        # in docs/diagnosis.md): orders, spectra, lines and the spectral vote on (td, vd)
        cutoff = LOWPASS_ORDER * speed / TWO_PI
        lp = lowpass(vw, fs, cutoff)
        dec = max(1, int(fs // (DECIMATE_MARGIN * cutoff))) if cutoff < 0.4 * fs else 1
        td, vd, fs_d = tw[::dec], lp[::dec], fs / dec
        check_drift(cfg, checks, CHANNELS, vd, np.searchsorted(td, marks))
        theta = np.interp(td, marks, TWO_PI * np.arange(revs + 1))
        fits = synchronous_orders(vd, fs_d, speed, tuple(ORDERS.values()), theta=theta)
        spec = amplitude_spectrum(vd, fs_d, "hann", speed).in_micrometres()
        local = around(t_wide, marks[:-1], KEY_SPLINE_HALF_WIDTH)
        keyed = keyphasor_sample(t_wide[local], v_wide[local], marks[:-1])
        near_bad = near_invalid(keyed.t, t_wide, bad_wide)
        band = self.baselines.band_for(speed, cfg.baseline_band)
        noise_um = SIGNIFICANCE * cfg.noise_floor * math.sqrt(2.0 / tw.size) * UM
        res.discs = {}
        for j, disc in enumerate(DISCS):
            cols = (2 * j, 2 * j + 1)
            d = disc_features(cfg, disc, cols, tw.size, lp, vd, fs_d, speed, fits, spec, keyed,
                              near_bad, int(bad[:, cols].any(axis=1).sum()), phase_ref)
            d.probes = {CHANNELS[c]: checks[CHANNELS[c]] for c in cols}
            d.raw_vectors = with_runout(d.vectors, runout, cols)
            d.baseline = compare(d, band, cfg, noise_um) if phase_ref else {}
            res.discs[disc] = d
        decide(cfg, res)
        self._confirm(res)
        return res

    def _check_probes(self, v: np.ndarray, revs: int, fs: float) -> dict:
        """Transducer checks of the raw window (invalid samples NaN) and the dropouts of
        the last ``probe_memory_s``."""
        cfg = self.config
        memory = dropout_summary(self.nan_history, self._last_t or 0.0, cfg.probe_memory_s,
                                 CHANNELS)
        pairs = tuple((2 * j, 2 * j + 1) for j in range(len(DISCS)))
        return check_probes(cfg, CHANNELS, v, revs, memory, cfg.probe_memory_s * fs, pairs)

    def _shaft_locked_spikes(self, checks: dict, tw, marks, speed: float, fs: float,
                             raw: np.ndarray) -> None:
        """Drop the spikes that the window's other revolutions repeat at their shaft phase
        (transducer.repeats_every_turn), remember the others (time -> keyphasor phase) and
        drop those another remembered one repeats at the same shaft phase (a notch: the
        shaft's, not the probe's). ``raw``: the window's probe columns (m) at ``tw``."""
        now, memory = self._last_t or 0.0, self.config.probe_memory_s
        tol = max(math.radians(3.0), SPIKE_LOCK_SAMPLES * speed / fs)
        theta = None
        for p, c in checks.items():
            mem = self.spike_times[p]
            for x in [x for x in mem if x < now - memory]:
                del mem[x]
            if not c.spikes.size:
                continue
            if theta is None:
                theta = np.interp(tw, marks, TWO_PI * np.arange(marks.size))
            notch = repeats_every_turn(raw[:, CHANNELS.index(p)], c.spikes, theta)
            if notch.any():
                c.spikes = c.spikes[~notch]
                if not c.spikes.size:
                    c.faults = [f for f in c.faults if f[0] != "spike"]
                    continue
            times = tw[c.spikes]
            phases = theta[c.spikes] % TWO_PI
            mem.update(zip(times.tolist(), phases.tolist()))
            keys = np.fromiter(mem, dtype=float)
            locked = dict(zip(keys.tolist(), shaft_locked(
                keys, np.fromiter(mem.values(), dtype=float), tol, 1.5 / fs).tolist()))
            keep = np.array([not locked[x] for x in times.tolist()], dtype=bool)
            if not keep.all():
                c.spikes = c.spikes[keep]
                if not c.spikes.size:
                    c.faults = [f for f in c.faults if f[0] != "spike"]

    def _remembered_spikes(self, checks: dict) -> None:
        """The spike fault of a probe whose spikes of the last ``probe_memory_s`` (not
        shaft-locked) are not in this window."""
        now, memory = self._last_t or 0.0, self.config.probe_memory_s
        fs = self._fs or 1.0
        for p, mem in self.spike_times.items():
            if not mem or any(k == "spike" for k, _ in checks[p].faults):
                continue
            keys = np.fromiter(mem, dtype=float)
            speed = self._ref_speed or 0.0
            tol = max(math.radians(3.0), SPIKE_LOCK_SAMPLES * speed / fs)
            locked = shaft_locked(keys, np.fromiter(mem.values(), dtype=float), tol, 1.5 / fs)
            fault = spike_memory_fault(p, keys[~locked], now, memory)
            if fault:
                checks[p].faults.append(fault)

    def _shells(self, res: DiagnosisResult, why: str, checks: dict | None = None
                ) -> DiagnosisResult:
        """Empty disc results of a window that cannot be analysed; a probe that keeps
        dropping out still gets its transducer verdict (from the dropout memory)."""
        cfg = self.config
        if checks is None:
            memory = dropout_summary(self.nan_history, self._last_t or 0.0,
                                     cfg.probe_memory_s, CHANNELS)
            fs = self._fs or 0.0
            checks = {p: ProbeCheck(p) for p in CHANNELS}
            for p in CHANNELS:
                fault = dropout_fault(p, memory.get(p), cfg.probe_memory_s * fs)
                if fault:
                    checks[p].faults.append(fault)
            self._remembered_spikes(checks)
        res.discs = {}
        for disc, pair in DISC_CHANNELS.items():
            d = DiscDiagnosis(disc, message=why)
            d.probes = {p: checks[p] for p in pair}
            bad = [c for c in d.probes.values() if not c.ok]
            if bad:
                d.fault = "transducer fault"
                d.findings = [Finding("transducer fault", 1.0, [c.text() for c in bad])]
            res.discs[disc] = d
        self._confirm(res, analysed=False)
        return res

    def _confirm(self, res: DiagnosisResult, analysed: bool = True) -> None:
        """Persistence over the evaluations (VerdictFilter), the confirmed rotor-level rub,
        then each disc's level and message."""
        k = self.config.persistence_windows
        for d in res.discs.values():
            if analysed or d.fault != "unknown":
                self._verdicts.update(d, k)
            else:
                self._verdicts.peek(d)
        if not analysed:
            for d in res.discs.values():
                if d.verdict == "transducer fault" or d.fault == "transducer fault":
                    d.level = LEVEL_WARN
                    words = d.verdict_evidence or (d.findings[0].evidence if d.findings else [])
                    d.message = (f"transducer fault at {d.disc}: {'; '.join(words)} "
                                 f"[{d.message}]")
            return
        window_rub = res.rub
        res.rub = confirmed_rub(res, window_rub)
        res.window_rub = window_rub
        levels(res)

    # ---- baselines -----------------------------------------------------------------------
    def capture_baseline(self) -> str:
        """Store the current window as the baseline of its speed band; the message says
        what was done. ValueError if the window is not fit for it (filling, a faulty
        probe, no phase reference)."""
        return self.baselines.capture(self.result(), self.config.baseline_band)

    def capture_slow_roll(self) -> str:
        """Store the current window's 1X/2X/3X vectors of every probe as the slow-roll
        (runout) vectors, subtracted from then on. ValueError if the window is not fit."""
        message = self.baselines.capture_slow_roll(self.result())
        self._cached = None
        return message

    def set_baselines(self, store: BaselineStore) -> None:
        """Use ``store`` (e.g. loaded from a file) from the next evaluation on."""
        self.baselines = store
        self._cached = None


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


__all__ = ["DISCS", "DiagnosisConfig", "DiagnosisEngine", "DiagnosisResult", "DiscDiagnosis",
           "OrderFigures", "RubDiagnosis", "SpectralLine", "feed_block", "status_values"]
