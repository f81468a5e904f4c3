"""What the proximity probes read: a transducer model applied to the true displacements.

Pure numpy, no ROS. The simulator gives the true displacement (x, y) of the shaft at
four probe stations (both discs, both supports); :class:`Transducers` turns it into
what an eddy-current probe chain reports, probe by probe (eight probes, the
``PROBE_CHANNELS`` of :mod:`rotor_rub_sim.core.simulator`: an "X" and a "Y" probe per
station). All effects are off by default except the white noise that existed before
(``probe_noise_std``), and with everything off the reading is the true displacement
bit for bit.

The reading of probe i at station s, mounted at angle a_i (from +x towards +y, the
direction of rotation; positive when the shaft moves towards the probe):

    d_i(t)    = cos(a_i) x_s(t) + sin(a_i) y_s(t)                     (mounting)
    r_i(t)    = R_s(a_i - theta(t))                                   (runout)
    R_s(psi)  = sum_k M_k cos(k psi + phi_k) + sum_k E_k cos(k psi + chi_k)
                - D exp(-(wrap(psi - psi_n) / w)^2 / 2)               (slow-roll profile)
    g_i(t)    = gap_offset_i + drift_i (1 - exp(-t / tau_i))          (gap, thermal drift)
    m_i(t)    = (1 + eps_i) (d_i + r_i + g_i) + n_i(t)                (sensitivity, noise)

then quantised to ``quantisation_step / scale_factor`` (an ADC step in volts over the
nominal scale factor), with glitches (single-sample spikes of +-A at Poisson times),
dropouts (missing = NaN, stuck at the last value, or 0, for a given time at Poisson
times) and a failed probe (missing, stuck or 0 from ``failure_time`` on). The reading
stays in metres: the probe voltage divided by the nominal scale factor, as a monitoring
system displays it, so eps_i is the sensitivity error of the real probe against its
nominal 7.87 V/mm.

The runout profile is a property of the shaft surface: both probes of a station look
at the same track, 90 degrees apart (so runout looks like a 1X/2X orbit), locked to the
shaft angle theta; mechanical (M_k: out-of-roundness, bow of the track) and electrical
(E_k: conductivity / permeability variations) harmonics have phases drawn from
``transducers.seed`` (fixed for a given shaft), the notch (scratch) of depth D and
width w sits at shaft angle psi_n. Glitches and dropouts are drawn per sample from
the run's seed (``seed``, as the noise), so the result does not depend on how a run is
cut into blocks.

Parameters: the ``transducers`` section of the model parameters
(:data:`TRANSDUCER_SCHEMA`: rows of the model schema, core/params.py).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Mapping

import numpy as np

from .schema import ParamError, Spec

STATIONS = ("compressor", "support1", "support2", "turbine")
PROBES = tuple(f"{axis}_{s}" for s in STATIONS for axis in ("x", "y"))   # PROBE_CHANNELS
MODES = ("missing", "stuck", "zero")   # missing: NaN (a word, so YAML and rcl read a string)
MAX_HARMONICS = 8
NOMINAL_SCALE_FACTOR = 7870.0     # V/m = 7.87 V/mm = 200 mV/mil (API 670)


_S = "transducers.stations.*."
_P = "transducers.probes.*."
#: the ``transducers`` rows of the model schema (core.params.MODEL_SCHEMA); ``*`` is a
#: station (STATIONS) or a probe (PROBES)
TRANSDUCER_SCHEMA: tuple[Spec, ...] = (
    Spec("transducers.scale_factor", "float", NOMINAL_SCALE_FACTOR, "V/m", 0.0, 1e6, True,
         doc="nominal probe scale factor (7870 V/m = 7.87 V/mm); the reading is the voltage "
             "over this"),
    Spec("transducers.quantisation_step", "float", 0.0, "V", 0.0, 1.0,
         doc="ADC step of the probe voltage (0: off); a step in m is this over scale_factor"),
    Spec("transducers.seed", "int", 0, "", 0, 2**31 - 1,
         doc="seed of the runout profiles' harmonic phases (the shaft's own, fixed)",
         runtime=False),
    Spec(_S + "mounting_angles_deg", "floats", [0.0, 90.0], "deg", -360.0, 360.0, length=2,
         doc="angles of the X and Y probe from +x towards +y (API 670: [45, 135], 45 deg "
             "either side of vertical); each reads along its own axis"),
    Spec(_S + "runout.mechanical", "floats", [0.0], "m", 0.0, 1e-3,
         doc="mechanical runout: amplitudes of harmonics 1, 2, ... (1 to 8 entries) of the "
             "slow-roll profile"),
    Spec(_S + "runout.electrical", "floats", [0.0], "m", 0.0, 1e-3,
         doc="electrical runout: amplitudes of harmonics 1, 2, ... (1 to 8 entries)"),
    Spec(_S + "runout.notch_depth", "float", 0.0, "m", 0.0, 1e-3,
         doc="depth of a narrow notch / scratch in the probe track (0: none)"),
    Spec(_S + "runout.notch_width", "float", 0.02, "rad", 0.0, math.pi, True,
         doc="width (standard deviation) of the notch"),
    Spec(_S + "runout.notch_angle", "float", 0.0, "rad", -2 * math.pi, 2 * math.pi,
         doc="shaft angle of the notch (0: the keyphasor mark)"),
    Spec(_P + "sensitivity_error", "float", 0.0, "1", -0.5, 0.5,
         doc="relative error of the probe's sensitivity against the nominal scale factor"),
    Spec(_P + "gap_offset", "float", 0.0, "m", -2e-3, 2e-3,
         doc="static gap offset added to the reading (DC)"),
    Spec(_P + "drift", "float", 0.0, "m", -2e-3, 2e-3,
         doc="thermal drift: final value of drift (1 - exp(-t / drift_time_constant))"),
    Spec(_P + "drift_time_constant", "float", 600.0, "s", 0.0, 1e6, True,
         doc="time constant of the thermal drift"),
    Spec(_P + "glitch_rate", "float", 0.0, "1/s", 0.0, 1000.0,
         doc="mean rate of single-sample spikes (Poisson; 0: off)"),
    Spec(_P + "glitch_amplitude", "float", 5e-5, "m", 0.0, 1e-2,
         doc="height of a spike (random sign)"),
    Spec(_P + "dropout_rate", "float", 0.0, "1/s", 0.0, 1000.0,
         doc="mean rate of dropouts (Poisson; 0: off)"),
    Spec(_P + "dropout_duration", "float", 0.01, "s", 0.0, 10.0, True,
         doc="length of a dropout (at least one sample)"),
    Spec(_P + "dropout_mode", "str", "missing", choices=MODES,
         doc="reading during a dropout: missing (NaN), stuck (the last value) or zero"),
    Spec(_P + "failed", "bool", False,
         doc="the probe fails at failure_time (fault injection)"),
    Spec(_P + "failure_time", "float", 0.0, "s", 0.0, 1e9,
         doc="simulated time of the failure (a failure set later starts when it is set)"),
    Spec(_P + "failure_mode", "str", "missing", choices=MODES,
         doc="reading of a failed probe: missing (NaN), stuck (the last value) or zero"),
)

#: what the ``*`` of TRANSDUCER_SCHEMA stands for (core.params.CONTAINERS)
TRANSDUCER_CONTAINERS = {"transducers.stations": STATIONS, "transducers.probes": PROBES}


def check_transducers(section: Mapping) -> None:
    """What the rows cannot say: a runout list holds 1 to MAX_HARMONICS amplitudes."""
    for s in STATIONS:
        for kind in ("mechanical", "electrical"):
            amps = section["stations"][s]["runout"][kind]
            if not 1 <= len(amps) <= MAX_HARMONICS:
                raise ParamError(f"transducers.stations.{s}.runout.{kind}", amps,
                                 f"must hold 1 to {MAX_HARMONICS} amplitudes")


def default_transducers() -> dict:
    """The ``transducers`` section with every default (all effects off)."""
    from .params import validate_section   # params imports this module: no cycle
    return validate_section("transducers", {})


# ------------------------------------------------------------------------------- noise


@dataclass
class ProbeNoise:
    """White Gaussian probe noise of ``std`` metres, reproducible from ``seed``."""

    std: float = 0.0
    seed: int | None = None

    def __post_init__(self):
        if not (self.std >= 0 and np.isfinite(self.std)):
            raise ValueError(f"probe_noise_std = {self.std!r}: must be >= 0 (m)")
        self._rng = np.random.default_rng(self.seed)

    def apply(self, probes: np.ndarray) -> np.ndarray:
        if self.std == 0.0 or len(probes) == 0:
            return probes
        return probes + self._rng.normal(0.0, self.std, probes.shape)


# ------------------------------------------------------------------------------- model


def _exact_cos_sin(deg: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """cos, sin of angles in degrees, exact (0, +-1) at multiples of 90 degrees."""
    rad = np.radians(deg)
    c, s = np.cos(rad), np.sin(rad)
    quarter = np.isclose(np.mod(deg, 90.0), 0.0) | np.isclose(np.mod(deg, 90.0), 90.0)
    c = np.where(quarter, np.rint(c), c)
    s = np.where(quarter, np.rint(s), s)
    return c, s


def runout_phases(seed: int) -> np.ndarray:
    """(stations, 2, MAX_HARMONICS) phases of the mechanical [0] and electrical [1]
    harmonics: a fixed draw per station, so adding a harmonic keeps the others."""
    return np.stack([np.random.default_rng([int(seed), i]).uniform(0.0, 2 * np.pi,
                                                                   (2, MAX_HARMONICS))
                     for i in range(len(STATIONS))])


_MODE_ID = {m: i for i, m in enumerate(MODES)}


class Transducers:
    """The eight probes of the rig (see the module docstring for the model).

    Args:
        config: a validated ``transducers`` section (``params["transducers"]``).
        sample_rate: Hz of the sample blocks (times are ``k / sample_rate``).
        noise: the white noise, as before (``probe_noise_std``, run ``seed``); its seed
            also seeds the glitch and dropout draws.
    """

    def __init__(self, config: Mapping | None, sample_rate: float,
                 noise: ProbeNoise | None = None):
        self.sample_rate = float(sample_rate)
        self.noise = noise or ProbeNoise()
        seed = self.noise.seed
        self._events_rng = np.random.default_rng(None if seed is None else [int(seed), 1])
        n = len(PROBES)
        self._drop_end = np.zeros(n, np.int64)      # sample index a running dropout ends at
        self._drop_hold = np.full(n, np.nan)        # its stuck value
        self._fail_hold = np.full(n, np.nan)        # the stuck value of a failed probe
        self._failing = np.zeros(n, bool)
        self._prev_raw = np.full(n, np.nan)         # last pre-dropout reading of the last block
        self.configure(config if config is not None else default_transducers())

    def configure(self, config: Mapping) -> None:
        """Take a new (validated) configuration; running dropouts and failures go on
        while still configured."""
        self.config = config
        st, pr = config["stations"], config["probes"]
        deg = np.array([st[s]["mounting_angles_deg"] for s in STATIONS], float).reshape(-1)
        self._project = not np.array_equal(deg, np.tile([0.0, 90.0], len(STATIONS)))
        cos, sin = _exact_cos_sin(deg)
        # reading = true @ projection: probe i takes cos a_i of its station's x, sin a_i of y
        self._projection = np.zeros((len(PROBES), len(PROBES)))
        for i in range(len(PROBES)):
            self._projection[2 * (i // 2), i], self._projection[2 * (i // 2) + 1, i] = cos[i], sin[i]
        self._angle = np.radians(deg)
        phases = runout_phases(config["seed"])
        self._runout = []     # (station, harmonic orders, amplitudes, phases, notch) per station
        for i, name in enumerate(STATIONS):
            ro = st[name]["runout"]
            ks, amps, phs = [], [], []
            for j, kind in enumerate(("mechanical", "electrical")):
                for k, a in enumerate(ro[kind], start=1):
                    if a:
                        ks.append(k), amps.append(a), phs.append(phases[i, j, k - 1])
            if ks or ro["notch_depth"]:
                notch = ((ro["notch_depth"], ro["notch_angle"], ro["notch_width"])
                         if ro["notch_depth"] else None)
                self._runout.append((i, np.array(ks, float)[:, None, None],
                                     np.array(amps)[:, None, None],
                                     np.array(phs)[:, None, None], notch))
        col = lambda key: np.array([pr[p][key] for p in PROBES], float)   # noqa: E731
        self._gain = 1.0 + col("sensitivity_error")
        self._offset, self._drift, self._tau = col("gap_offset"), col("drift"), \
            col("drift_time_constant")
        self._p_glitch = np.minimum(col("glitch_rate") / self.sample_rate, 1.0)
        self._glitch_amp = col("glitch_amplitude")
        self._p_drop = np.minimum(col("dropout_rate") / self.sample_rate, 1.0)
        self._drop_len = np.maximum(1, np.rint(col("dropout_duration")
                                               * self.sample_rate)).astype(np.int64)
        self._drop_mode = np.array([_MODE_ID[pr[p]["dropout_mode"]] for p in PROBES])
        failed = np.array([pr[p]["failed"] for p in PROBES], bool)
        self._fail_time = np.where(failed, col("failure_time"), np.inf)
        self._fail_mode = np.array([_MODE_ID[pr[p]["failure_mode"]] for p in PROBES])
        self._failing &= failed                 # a repaired probe reads again
        self._drop_end[self._p_drop == 0] = 0   # dropouts switched off end now
        step = config["quantisation_step"]
        self._quantum = step / config["scale_factor"] if step else 0.0
        self._has_gain = bool(np.any(self._gain != 1.0))
        self._has_gap = bool(np.any(self._offset) or np.any(self._drift))
        self._linear = bool(self._project or self._runout or self._has_gain or self._has_gap)
        self._has_drop = bool(np.any(self._p_drop))
        self._events = bool(np.any(self._p_glitch) or self._has_drop)
        self._has_fail = bool(np.isfinite(self._fail_time).any() or self._failing.any())
        self.active = bool(self._linear or self._quantum or self._events or self._has_fail)

    # ---- the model -------------------------------------------------------------------
    def apply(self, t: np.ndarray, theta: np.ndarray, true: np.ndarray) -> np.ndarray:
        """Readings (n, 8) in m of the true station displacements ``true`` (n, 8; x, y per
        station in PROBE_CHANNELS order) at times ``t`` (s) and shaft angles ``theta``."""
        if not self.active:
            return self.noise.apply(true)
        out = self._linear_part(t, theta, true) if self._linear else true
        out = self.noise.apply(out)
        if self._quantum:
            out = np.rint(out / self._quantum) * self._quantum
        if out is true:
            out = true.copy()
        k0 = int(round(t[0] * self.sample_rate)) if len(t) else 0
        if self._events:
            draws = self._events_rng.random((len(t), 2 * len(PROBES)))
            glitch = draws[:, :len(PROBES)] < self._p_glitch
            if glitch.any():
                sign = np.where(draws[:, :len(PROBES)] < 0.5 * self._p_glitch, 1.0, -1.0)
                out = out + np.where(glitch, sign * self._glitch_amp, 0.0)
        raw_last = out[-1].copy() if len(out) else self._prev_raw
        if self._has_drop:
            self._dropouts(out, draws[:, len(PROBES):] < self._p_drop, k0)
        if self._has_fail or self._failing.any():
            self._failures(out, t)
        self._prev_raw = raw_last
        return out

    def _linear_part(self, t, theta, true) -> np.ndarray:
        d = true @ self._projection if self._project else true.copy()
        for s, ks, amps, phs, notch in self._runout:
            psi = self._angle[2 * s:2 * s + 2] - theta[:, None]           # (n, 2)
            r = (amps * np.cos(ks * psi + phs)).sum(axis=0) if len(ks) else 0.0
            if notch is not None:
                depth, angle, width = notch
                dpsi = np.mod(psi - angle + np.pi, 2 * np.pi) - np.pi
                r = r - depth * np.exp(-0.5 * (dpsi / width) ** 2)
            d[:, 2 * s:2 * s + 2] += r
        if self._has_gap:
            d += self._offset + self._drift * -np.expm1(-t[:, None] / self._tau)
        if self._has_gain:
            d *= self._gain
        return d

    def _dropouts(self, out: np.ndarray, starts: np.ndarray, k0: int) -> None:
        n = len(out)
        for i in np.flatnonzero(self._p_drop):
            begin = np.flatnonzero(starts[:, i])
            intervals = []
            if self._drop_end[i] > k0:                     # a dropout running on
                intervals.append((0, min(n, self._drop_end[i] - k0), self._drop_hold[i]))
            for b in begin:
                if intervals and b < intervals[-1][1]:    # a start inside a dropout extends it
                    s0, _, hold = intervals[-1]
                    intervals[-1] = (s0, min(n, b + self._drop_len[i]), hold)
                    end = b + self._drop_len[i]
                else:
                    hold = out[b - 1, i] if b > 0 else self._prev_raw[i]
                    if not np.isfinite(hold):
                        hold = out[b, i]
                    intervals.append((b, min(n, b + self._drop_len[i]), hold))
                    end = b + self._drop_len[i]
                self._drop_end[i] = max(self._drop_end[i], k0 + end)
            for s0, s1, hold in intervals:
                out[s0:s1, i] = _mode_value(self._drop_mode[i], hold)
                self._drop_hold[i] = hold

    def _failures(self, out: np.ndarray, t: np.ndarray) -> None:
        for i in np.flatnonzero(np.isfinite(self._fail_time) | self._failing):
            if self._failing[i]:
                first = 0
            else:
                hits = np.flatnonzero(t >= self._fail_time[i] - 0.5 / self.sample_rate)
                if not len(hits):
                    continue
                first = int(hits[0])
                hold = out[first - 1, i] if first > 0 else self._prev_raw[i]
                self._fail_hold[i] = hold if np.isfinite(hold) else out[first, i]
                self._failing[i] = True
            out[first:, i] = _mode_value(self._fail_mode[i], self._fail_hold[i])


def _mode_value(mode: int, hold: float) -> float:
    return (np.nan, hold, 0.0)[mode]


# ------------------------------------------------------------------------------- labels


def transducer_faults(config: Mapping, t: float) -> list[dict]:
    """Ground-truth labels of the transducer effects active at ``t`` (dicts: kind,
    location, parameters, onset_time), in the form of the rotor faults."""
    out = []
    for s in STATIONS:
        ro = config["stations"][s]["runout"]
        if any(ro["mechanical"]) or any(ro["electrical"]) or ro["notch_depth"]:
            out.append({"kind": "probe_runout", "location": s, "onset_time": 0.0,
                        "parameters": {"mechanical": list(ro["mechanical"]),
                                       "electrical": list(ro["electrical"]),
                                       "notch_depth": ro["notch_depth"],
                                       "notch_width": ro["notch_width"],
                                       "notch_angle": ro["notch_angle"],
                                       "seed": config["seed"]}})
    for p in PROBES:
        c = config["probes"][p]
        if c["sensitivity_error"]:
            out.append({"kind": "probe_sensitivity_error", "location": p, "onset_time": 0.0,
                        "parameters": {"sensitivity_error": c["sensitivity_error"]}})
        if c["gap_offset"] or c["drift"]:
            out.append({"kind": "probe_gap_offset", "location": p, "onset_time": 0.0,
                        "parameters": {"gap_offset": c["gap_offset"], "drift": c["drift"],
                                       "drift_time_constant": c["drift_time_constant"]}})
        if c["glitch_rate"] and c["glitch_amplitude"]:
            out.append({"kind": "probe_glitches", "location": p, "onset_time": 0.0,
                        "parameters": {"rate": c["glitch_rate"],
                                       "amplitude": c["glitch_amplitude"]}})
        if c["dropout_rate"]:
            out.append({"kind": "probe_dropouts", "location": p, "onset_time": 0.0,
                        "parameters": {"rate": c["dropout_rate"],
                                       "duration": c["dropout_duration"],
                                       "mode": c["dropout_mode"]}})
        if c["failed"] and t >= c["failure_time"]:
            out.append({"kind": "probe_failure", "location": p,
                        "onset_time": c["failure_time"],
                        "parameters": {"mode": c["failure_mode"]}})
    return out


__all__ = ["MODES", "NOMINAL_SCALE_FACTOR", "PROBES", "ProbeNoise", "STATIONS",
           "TRANSDUCER_CONTAINERS", "TRANSDUCER_SCHEMA", "Transducers", "check_transducers",
           "default_transducers", "runout_phases", "transducer_faults"]
