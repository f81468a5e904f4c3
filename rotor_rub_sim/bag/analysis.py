"""Offline analysis of a recorded rotor bag (rosbag2 directory or .mcap; no rclpy).

:func:`load_bag` turns the contract topics of a bag back into time histories
(:class:`BagRun`): the probe and contact-force PointCloud2 blocks concatenated
on their sample times, the keyphasor marks and the speed samples.
:func:`analyze` computes, per disc, the Poincaré section at the keyphasor
(shaft angle 0, the simulator's default ``poincare_phase``), the motion type by
the project's one classifier (:func:`rotor_rub_sim.signals.classify.classify`,
with the settings the sweeps use: points (y, ẏ), scale = clearance of the
disc's convex point), the 1X component, the orbit extent and the dominant
spectral lines; per convex point the peak / mean impact force, the contact
fraction and the impacts; over a speed change, a cascade (amplitude spectra
of windows against speed); per hold and ramp of the speed history the segment
summaries of :mod:`rotor_rub_sim.bag.segments` (no whole-record motion class
when the speed changes). :func:`summary_dict` is the JSON summary
``rotor-rub-sim analyze`` writes.

Poincaré points from a bag: the recorded probes are sampled, the state is not,
so y and ẏ at each keyphasor time come from the not-a-knot cubic spline of the
probe signal (error O(h⁴) in y, O(h³) in ẏ; at 10 kHz and 550 rad/s this is
far below the classifier's 1 % tolerance; the core's own section is exact).

Units: SI inside (s, m, N, rad/s); the summary gives amplitudes in µm.
"""
from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from scipy.interpolate import CubicSpline

from rotor_rub_sim.wire.contract import load_contract
from rotor_rub_sim.bag.info import bag_info
from rotor_rub_sim.bag.metadata import mcap_files
from rotor_rub_sim.bag.reader import read_bag
from rotor_rub_sim.wire.messages import decode, decode_block, decode_faults, time_to_ns
from rotor_rub_sim.signals.classify import Classification, ClassifierConfig, classify
from rotor_rub_sim.signals.spectrum import amplitude_spectrum, dominant_lines, order_amplitude

NS = 1e-9
UM = 1e6
DISCS = ("compressor", "turbine")
PROBE_FIELDS = ("x_compressor", "y_compressor", "x_support1", "y_support1",
                "x_support2", "y_support2", "x_turbine", "y_turbine")
GAP_FACTOR = 1.5        # samples further apart than 1.5 periods: a gap
STEADY_TOL = 1e-6       # relative speed spread below which a record is one steady run
STEADY_ABS = 0.05       # rad/s, same in absolute terms


@dataclass
class BagRun:
    """Time histories recovered from a bag (SI units).

    Attributes:
        t: sample times (s), increasing, unique.
        probes: (n, 8) displacements in PROBE_FIELDS order (m).
        normal, friction: (n, P) convex-point forces (N); contact (n, P) bool.
        keyphasor: once-per-revolution mark times (s).
        speed_t, speed, theta, accel: the speed topic (block-end samples).
        sample_rate: Hz (from the sample times).
        gaps: [(t_before, t_after), ...] where samples are missing.
        custom_data: the bag's metadata custom_data (str -> str).
        params: the parameter set stored by direct recording, or None.
    """

    path: Path
    t: np.ndarray
    probes: np.ndarray
    normal: np.ndarray
    friction: np.ndarray
    contact: np.ndarray
    keyphasor: np.ndarray
    speed_t: np.ndarray
    speed: np.ndarray
    theta: np.ndarray
    accel: np.ndarray
    sample_rate: float
    gaps: list = field(default_factory=list)
    custom_data: dict = field(default_factory=dict)
    params: dict | None = None

    def __len__(self) -> int:
        return len(self.t)

    @property
    def duration(self) -> float:
        return float(self.t[-1] - self.t[0]) if len(self.t) else 0.0

    def channel(self, name: str) -> np.ndarray:
        """One probe channel by its contract field name (``y_compressor``...)."""
        return self.probes[:, PROBE_FIELDS.index(name)]

    def speed_at(self, times) -> np.ndarray:
        """Running speed (rad/s) at ``times``, linear in the speed topic."""
        if len(self.speed_t) == 0:
            return np.full(np.shape(times), np.nan)
        return np.interp(times, self.speed_t, self.speed)

    def clearance(self, disc: str) -> float | None:
        """Clearance (m) of the first convex point on ``disc``, from the stored params."""
        if not self.params:
            return None
        for cp in self.params.get("contact", {}).get("convex_points", []):
            if cp.get("disc") == disc:
                return float(cp["clearance"])
        return None

    def point_discs(self) -> list[str]:
        """Disc of each convex point (contract: point 1 compressor, point 2 turbine)."""
        if self.params:
            return [cp["disc"] for cp in self.params["contact"]["convex_points"]]
        return list(DISCS[: self.normal.shape[1]])

    def window(self, t0: float, t1: float) -> "BagRun":
        """The samples, marks and speed samples with t0 <= t <= t1."""
        s = (self.t >= t0) & (self.t <= t1)
        k = (self.keyphasor >= t0) & (self.keyphasor <= t1)
        v = (self.speed_t >= t0) & (self.speed_t <= t1)
        return BagRun(self.path, self.t[s], self.probes[s], self.normal[s], self.friction[s],
                      self.contact[s], self.keyphasor[k], self.speed_t[v], self.speed[v],
                      self.theta[v], self.accel[v], self.sample_rate,
                      [g for g in self.gaps if t0 <= g[0] <= t1], self.custom_data, self.params)


# --------------------------------------------------------------------------- loading


def _blocks(path, key: str):
    """(sample index-free) concatenated columns of a PointCloud2 topic, sorted, de-duplicated."""
    names = load_contract()[key].field_names
    parts = [decode_block(key, m.data)[1] for m in read_bag(path, topics=[key])]
    if not parts:
        return np.zeros(0), np.zeros((0, len(names) - 1))
    t = np.concatenate([p["t"] for p in parts])
    data = np.column_stack([np.concatenate([p[n] for p in parts]) for n in names[1:]])
    order = np.argsort(t, kind="stable")
    t, data = t[order], data[order]
    keep = np.r_[True, np.diff(t) > 0]  # a looped / overlapping recording repeats samples
    return t[keep], data[keep]


def _custom_data(path) -> dict:
    import yaml

    meta = Path(path) / "metadata.yaml"
    if not meta.is_file():
        return {}
    info = yaml.safe_load(meta.read_text(encoding="utf-8"))["rosbag2_bagfile_information"]
    return dict(info.get("custom_data") or {})


def probes_key(path) -> str:
    """The probe topic the analysis reads: the true displacements
    (``/rotor/truth/probes``, contract v2) when the bag has them, else ``/rotor/probes``
    (older bags, or ``ros2 bag record`` of the probes alone). The analysis describes the
    rotor's motion; what the transducers made of it is ``/rotor/probes``."""
    for m in read_bag(path, topics=["probes_true"]):
        return "probes_true"
    return "probes"


def fault_labels(path) -> list[dict]:
    """The ground-truth labels of a bag (``/rotor/truth/faults``), ``[{"t", "faults"}]``
    in stamp order: what was in force from each ``t`` on."""
    out = [{"t": stamp * NS, "faults": labels}
           for stamp, labels in sorted(decode_faults(m.data)
                                       for m in read_bag(path, topics=["faults"]))]
    return out


def load_bag(path) -> BagRun:
    """Read probes (the true ones where recorded, :func:`probes_key`), contact forces,
    keyphasor and speed of a bag into a :class:`BagRun`.

    Raises:
        ValueError: the bag has no probe samples.
    """
    path = Path(path)
    mcap_files(path)  # FileNotFoundError early for a wrong path
    t, probes = _blocks(path, probes_key(path))
    if len(t) < 2:
        raise ValueError(f"{path}: no /rotor/probes samples to analyse")
    tf, forces = _blocks(path, "contact_forces")
    n_points = forces.shape[1] // 3 if forces.size else 2
    normal = np.zeros((len(t), n_points))
    friction = np.zeros((len(t), n_points))
    contact = np.zeros((len(t), n_points), bool)
    if len(tf):
        # align on the probe times (identical sample grids; missing blocks stay 0)
        idx = np.searchsorted(t, tf)
        ok = (idx < len(t)) & (np.abs(t[np.minimum(idx, len(t) - 1)] - tf) < 1e-9)
        for j in range(n_points):
            normal[idx[ok], j] = forces[ok, 3 * j]
            friction[idx[ok], j] = forces[ok, 3 * j + 1]
            contact[idx[ok], j] = forces[ok, 3 * j + 2] > 0.5
    keys = np.unique([time_to_ns(decode("keyphasor", m.data).time_ref) * NS
                      for m in read_bag(path, topics=["keyphasor"])])
    speed_rows = []
    for m in read_bag(path, topics=["speed"]):
        js = decode("speed", m.data)
        speed_rows.append((time_to_ns(js.header.stamp) * NS, js.position[0], js.velocity[0],
                           js.effort[0] if len(js.effort) else 0.0))
    sp = np.array(sorted(set(speed_rows))) if speed_rows else np.zeros((0, 4))
    dt = np.diff(t)
    period = float(np.median(dt))
    gap_idx = np.flatnonzero(dt > GAP_FACTOR * period)
    custom = _custom_data(path)
    params = json.loads(custom["rotor_rub_sim.params"]) if "rotor_rub_sim.params" in custom \
        else None
    return BagRun(path, t, probes, normal, friction, contact, np.asarray(keys, float),
                  sp[:, 0], sp[:, 2], sp[:, 1], sp[:, 3], 1.0 / period,
                  [(float(t[i]), float(t[i + 1])) for i in gap_idx], custom, params)


# --------------------------------------------------------------------------- per disc


@dataclass(frozen=True)
class PoincarePoints:
    """Keyphasor-synchronous samples of one disc: times (s), y (m), ẏ (m/s)."""

    t: np.ndarray
    y: np.ndarray
    ydot: np.ndarray

    def as_points(self) -> np.ndarray:
        return np.column_stack([self.y, self.ydot])


def poincare_points(run: BagRun, disc: str) -> PoincarePoints:
    """y and ẏ of ``disc`` at the keyphasor marks strictly inside the record."""
    y = run.channel(f"y_{disc}")
    keys = run.keyphasor[(run.keyphasor > run.t[0]) & (run.keyphasor < run.t[-1])]
    if len(keys) == 0:
        return PoincarePoints(keys, keys.copy(), keys.copy())
    spline = CubicSpline(run.t, y)
    return PoincarePoints(keys, spline(keys), spline(keys, 1))


def classifier_config(clearance: float | None, speed: float,
                      noise_std: float = 0.0, sample_rate: float = 0.0) -> ClassifierConfig:
    """The sweeps' settings: (y, ẏ) points scaled by (δ, Ω δ); noise floor from the probe noise."""
    scale = None if clearance is None else (clearance, speed * clearance)
    abs_tol = 0.0 if noise_std <= 0 else (3.0 * noise_std, 3.0 * noise_std * sample_rate)
    return ClassifierConfig(scale=scale, abs_tol=abs_tol)


def classify_points(points: np.ndarray, signal: np.ndarray | None, sample_rate: float,
                    speed: float, config: ClassifierConfig) -> Classification:
    """Classify as the sweeps do: periodicity from the points; the spectral vote only
    for an aperiodic answer (same result, cheaper)."""
    return classify(points, signal=None if signal is None else (lambda: (signal, sample_rate)),
                    speed=speed, config=config)


def _mean_speed(run: BagRun) -> float:
    if len(run.keyphasor) >= 2:
        k = run.keyphasor
        return float(2 * math.pi * (len(k) - 1) / (k[-1] - k[0]))
    return float(np.mean(run.speed)) if len(run.speed) else float("nan")


def is_steady(run: BagRun) -> bool:
    """True if the recorded speed is constant (one steady-state run)."""
    if len(run.speed) == 0:
        return True
    spread = float(np.ptp(run.speed))
    return spread <= max(STEADY_ABS, STEADY_TOL * float(np.mean(run.speed)))


def _noise_std(run: BagRun) -> float:
    try:
        return float(run.custom_data.get("rotor_rub_sim.probe_noise_std", 0.0))
    except ValueError:
        return 0.0


SEGMENTED = {"kind": "segmented", "label": "segmented", "period": None, "confidence": 0.0}


def disc_summary(run: BagRun, disc: str, n_lines: int = 5, steady: bool = True) -> dict:
    """Motion type, 1X, orbit extent and dominant lines of one disc over ``run``.

    ``steady=False`` (the speed changes over ``run``): no motion class and no 1X of
    the whole record (both assume one speed; motion ``SEGMENTED``, see the segments).
    """
    x, y = run.channel(f"x_{disc}"), run.channel(f"y_{disc}")
    speed = _mean_speed(run)
    pts = poincare_points(run, disc)
    if steady:
        cfg = classifier_config(run.clearance(disc), speed, _noise_std(run), run.sample_rate)
        c = classify_points(pts.as_points(), y, run.sample_rate, speed, cfg)
        motion = {"kind": c.kind, "label": c.label, "period": c.period,
                  "confidence": float(c.confidence)}
    else:
        motion = dict(SEGMENTED)
    out = {"motion": motion,
           "poincare_points": int(len(pts.t)),
           "poincare_y_um": [float(v * UM) for v in pts.y],
           "poincare_ydot_mm_s": [float(v * 1e3) for v in pts.ydot]}
    if steady and len(run.keyphasor) and math.isfinite(speed):
        one_x = order_amplitude(np.column_stack([x, y]), run.sample_rate, speed, 1.0,
                                t0=float(run.t[0]), key_time=float(run.keyphasor[0]))
        amp, phase = np.atleast_1d(one_x.amplitude), np.atleast_1d(one_x.phase)
        out["one_x"] = {"amplitude_x_um": float(amp[0] * UM), "amplitude_y_um": float(amp[1] * UM),
                        "phase_x_deg": float(np.degrees(phase[0])),
                        "phase_y_deg": float(np.degrees(phase[1]))}
    spec = amplitude_spectrum(y, run.sample_rate, speed=speed).in_micrometres()
    out["lines_y"] = [{"frequency_hz": ln.frequency_hz, "order": ln.order,
                       "amplitude_um": ln.amplitude} for ln in dominant_lines(spec, n=n_lines)]
    clearance = run.clearance(disc)
    out["orbit"] = {"x_pp_um": float(np.ptp(x) * UM), "y_pp_um": float(np.ptp(y) * UM),
                    "y_max_um": float(y.max() * UM),
                    "radius_max_um": float(np.sqrt(x * x + y * y).max() * UM),
                    "clearance_um": None if clearance is None else clearance * UM}
    return out


def contact_summary(run: BagRun) -> list[dict]:
    """Per convex point: peak / mean normal force, peak friction, contact fraction, impacts."""
    revolutions = run.duration * _mean_speed(run) / (2 * math.pi) if run.duration else 0.0
    out = []
    for j, disc in enumerate(run.point_discs()[: run.normal.shape[1]]):
        fn, ff, on = run.normal[:, j], run.friction[:, j], run.contact[:, j]
        impacts = int(np.count_nonzero(on[1:] & ~on[:-1]) + (1 if len(on) and on[0] else 0))
        out.append({"point": j + 1, "disc": disc,
                    "peak_normal_N": float(fn.max()) if len(fn) else 0.0,
                    "mean_normal_N": float(fn.mean()) if len(fn) else 0.0,
                    "peak_friction_N": float(np.abs(ff).max()) if len(ff) else 0.0,
                    "contact_fraction": float(on.mean()) if len(on) else 0.0,
                    "impacts": impacts,
                    "impacts_per_revolution": impacts / revolutions if revolutions else 0.0})
    return out


# --------------------------------------------------------------------------- cascade


@dataclass(frozen=True)
class Cascade:
    """Amplitude spectra of consecutive windows: speed (w,), frequency (f,), amplitude (w, f) µm."""

    disc: str
    channel: str
    t: np.ndarray
    speed: np.ndarray
    frequency_hz: np.ndarray
    amplitude_um: np.ndarray


def cascade(run: BagRun, disc: str, window_s: float = 0.1, overlap: float = 0.5,
            channel: str = "y", max_hz: float | None = None) -> Cascade:
    """Hann spectra of ``window_s`` windows (``overlap`` fraction shared) of one probe."""
    sig = run.channel(f"{channel}_{disc}")
    n = max(16, int(round(window_s * run.sample_rate)))
    step = max(1, int(round(n * (1.0 - overlap))))
    starts = range(0, max(len(sig) - n + 1, 0), step)
    rows, speeds, times = [], [], []
    freq = np.fft.rfftfreq(n, 1.0 / run.sample_rate)
    for s in starts:
        seg = sig[s:s + n]
        rows.append(amplitude_spectrum(seg, run.sample_rate).amplitude * UM)
        mid = run.t[s + n // 2]
        times.append(mid)
        speeds.append(float(run.speed_at(mid)))
    amp = np.array(rows) if rows else np.zeros((0, len(freq)))
    if max_hz is not None:
        sel = freq <= max_hz
        freq, amp = freq[sel], amp[:, sel]
    return Cascade(disc, channel, np.array(times), np.array(speeds), freq, amp)


def windows_summary(run: BagRun, window_s: float = 0.2) -> list[dict]:
    """Per consecutive window: mean speed and, per disc, label and 1X amplitude (ramps)."""
    out = []
    t0 = float(run.t[0])
    while t0 + window_s <= run.t[-1] + 0.5 / run.sample_rate:
        w = run.window(t0, t0 + window_s)
        row = {"t0": t0, "t1": t0 + window_s, "speed": _mean_speed(w)}
        for disc in DISCS:
            d = disc_summary(w, disc, n_lines=1)
            row[disc] = {"label": d["motion"]["label"],
                         "one_x_y_um": d.get("one_x", {}).get("amplitude_y_um"),
                         "y_pp_um": d["orbit"]["y_pp_um"]}
        row["peak_normal_N"] = [float(v) for v in w.normal.max(axis=0)] if len(w) else []
        out.append(row)
        t0 += window_s
    return out


# --------------------------------------------------------------------------- the summary


def analyze(run: BagRun, window_s: float = 0.2) -> dict:
    """The analysis of a whole run as a JSON-ready dict (see :func:`summary_dict`)."""
    steady = is_steady(run)
    speed = {"mean": _mean_speed(run),
             "min": float(run.speed.min()) if len(run.speed) else None,
             "max": float(run.speed.max()) if len(run.speed) else None,
             "steady": steady}
    result = {"samples": int(len(run)), "sample_rate": run.sample_rate,
              "start_s": float(run.t[0]), "duration_s": run.duration,
              "keyphasor_marks": int(len(run.keyphasor)),
              "gaps": [{"after_s": a, "before_s": b} for a, b in run.gaps],
              "speed": speed,
              # over a speed change one motion class for the record means nothing:
              # the holds of "segments" carry the classes, the ramps the Bode data
              "discs": {disc: disc_summary(run, disc, steady=steady) for disc in DISCS},
              "contacts": contact_summary(run)}
    from rotor_rub_sim.bag.segments import segments_summary   # it builds on this module
    result["segments"] = segments_summary(run)
    if not steady:
        result["windows"] = windows_summary(run, window_s)
    return result


def summary_dict(path, run: BagRun | None = None, skip_s: float = 0.0,
                 window_s: float = 0.2) -> tuple[dict, BagRun]:
    """Full JSON summary of a bag: bag facts (message counts from the MCAP summaries,
    stored custom data) plus :func:`analyze` of the record after ``skip_s`` seconds."""
    info = bag_info(path)
    run = run or load_bag(path)
    if skip_s > 0:
        run = run.window(float(run.t[0]) + skip_s, float(run.t[-1]))
        if len(run) < 2:
            raise ValueError(f"--skip {skip_s} s leaves no samples")
    summary = {
        "bag": str(Path(path)),
        "files": [f.path for f in info.files],
        "size_bytes": info.size_bytes,
        "message_count": info.message_count,
        "message_counts": info.topic_counts,
        "bag_start_ns": info.start_ns,
        "bag_duration_s": info.duration_ns * NS,
        "custom_data": {k: v for k, v in run.custom_data.items() if k != "rotor_rub_sim.params"},
        "skip_s": skip_s,
        "probes_topic": load_contract()[probes_key(path)].name,
        "faults": fault_labels(path),
    }
    summary.update(analyze(run, window_s))
    return summary, run


__all__ = ["BagRun", "Cascade", "PoincarePoints", "analyze", "cascade", "classifier_config",
           "classify_points", "contact_summary", "disc_summary", "is_steady", "load_bag",
           "poincare_points", "summary_dict", "windows_summary"]
