"""One sweep point: settle, record, analyse (:func:`compute_point`, a pure function of
its task, so any executor may run it), and the simulator state carried between points.
"""
from __future__ import annotations

import threading
import time
from functools import lru_cache
from typing import Mapping

import numpy as np

from rotor_rub_sim.core.params import DISC_NAMES
from rotor_rub_sim.core.simulator import DIVERGED_LABEL, DivergenceError, Simulator
from rotor_rub_sim.core.runs import simulate
from rotor_rub_sim.core.slots import DISC_PROBE_COLUMNS, PROBE_CHANNELS, STAT_FP_FAILURES
from rotor_rub_sim.signals.classify import ClassifierConfig, classify
from rotor_rub_sim.signals.spectrum import (amplitude_spectrum, dominant_lines, orbit_dft,
                                            order_amplitude, whirl_lines)

#: the order grid of a point's full spectrum (signed: backward whirl < 0 < forward):
#: bins of 1/40 X up to 4X, each holding the largest line inside it, so points at
#: different speeds stack into one cascade (``SweepResult.full_cascade``)
FULL_SPECTRUM_MAX_ORDER = 4.0
FULL_SPECTRUM_BINS = 321


def full_spectrum_orders() -> np.ndarray:
    """Centres of the order bins of :func:`binned_full_spectrum`."""
    return np.linspace(-FULL_SPECTRUM_MAX_ORDER, FULL_SPECTRUM_MAX_ORDER, FULL_SPECTRUM_BINS)


def binned_full_spectrum(x: np.ndarray, y: np.ndarray, sample_rate: float,
                         speed: float) -> np.ndarray:
    """Full spectrum (whirl radius, input unit) of the orbit ``x + i y`` on the order
    grid: each bin the largest forward (order > 0) or backward (< 0) line in it.

    The lines of :func:`signals.spectrum.full_spectrum`, but only those up to the grid's
    last order are taken apart (magnitudes, orders, bins): ~5 % of a 10 kHz record at
    400 rad/s, the same values.
    """
    z, n = orbit_dft(x, y)
    centres = full_spectrum_orders()
    half = (centres[1] - centres[0]) / 2
    # last line whose order can round into the grid (one bin of margin: the rule below
    # decides, so a generous bound changes nothing)
    k_max = min(n // 2, int(np.ceil((centres[-1] + 4 * half) * speed / (2 * np.pi)
                                     / (sample_rate / n))) + 1)
    k = np.arange(k_max + 1)
    f = k * (sample_rate / n)
    forward, backward = whirl_lines(z, k)
    order = np.r_[-f[:0:-1], f] * (2 * np.pi / speed)
    amp = np.r_[backward[:0:-1], forward]
    idx = np.round((order - centres[0]) / (2 * half)).astype(np.int64)
    keep = (idx >= 0) & (idx < len(centres))
    out = np.zeros(len(centres))
    np.maximum.at(out, idx[keep], amp[keep])
    return out


def capture_state(sim: Simulator) -> dict:
    """The simulator's dynamic state as JSON-able values (see Simulator.capture_state)."""
    return sim.capture_state()


def restore_state(sim: Simulator, state: Mapping) -> None:
    """Put a :func:`capture_state` state into a Simulator of the same model."""
    sim.restore_state(dict(state))


#: the simulators this thread made, per model (a few: the serial executor interleaves the
#: chains of a parameter grid): a chain's next point restores its state into one instead
#: of building the model again (restore_state sets everything advance reads, so the
#: numbers are those of a fresh simulator: any executor gives the same bits)
_REUSE = threading.local()
REUSE_SLOTS = 8


def _new_simulator(task: Mapping) -> Simulator:
    # a point is analysed from the probe readings and the exact Poincare states only:
    # record nothing else (half the recorded rows of the default; the same readings)
    kw = {"max_step": task["max_step"], "elements_per_segment": task["elements_per_segment"],
          "record": "readings"}
    # what the simulator is built with, the factory included (a test may swap it for a
    # dense-propagator one: its simulators must not serve later sweeps)
    key = (Simulator, task["sample_rate"], kw["max_step"], kw["elements_per_segment"])
    slots = getattr(_REUSE, "entries", None)
    if slots is None:
        slots = _REUSE.entries = []
    if task["state"] is None:
        sim = Simulator(task["params"], task["speed"], task["sample_rate"], **kw)
    else:
        hit = next((i for i, (k, p, _) in enumerate(slots)
                    if k == key and p == task["params"]), None)
        if hit is not None:
            sim = slots.pop(hit)[2]
        else:
            sim = Simulator(task["params"], task["state"]["speed"], task["sample_rate"],
                            initial="rest", **kw)
        restore_state(sim, task["state"])
    slots[:] = [e for e in slots if not (e[0] == key and e[1] == task["params"])]
    slots.append((key, task["params"], sim))     # most recent last
    del slots[:-REUSE_SLOTS]
    return sim


def diverged_point(task: Mapping, exc: DivergenceError, t0: float, c0: float) -> dict:
    """The record of a point whose run left the finite numbers (the model past a
    stability limit at this speed): label ``DIVERGED_LABEL``, no Poincare points, every number
    NaN (counts 0), ``diverged_at_s`` the simulated time it happened. Its state is a fresh
    simulator's at this speed (JSON-able, finite); the sweep does not carry it on: the
    chain's next point starts as an independent point would (``settle`` revolutions)."""
    L = int(task["n_lines"])
    nan_lines = [float("nan")] * L
    disc = {"poincare_y": [], "poincare_ydot": [], "label": DIVERGED_LABEL,
            "kind": DIVERGED_LABEL,
            "period": 0, "confidence": 0.0, "y_min": float("nan"), "y_max": float("nan"),
            "radius_max": float("nan"), "line_order": nan_lines,
            "line_frequency_hz": nan_lines, "line_amplitude_um": nan_lines}
    P = len(task["params"]["contact"]["convex_points"])
    n_probes = len(PROBE_CHANNELS)
    nan = float("nan")
    record = {"discs": {d: dict(disc) for d in DISC_NAMES},
              "full_spectrum": [[nan] * FULL_SPECTRUM_BINS for _ in DISC_NAMES],
              "probe_1x_re": [nan] * n_probes, "probe_1x_im": [nan] * n_probes,
              "probe_mean": [nan] * n_probes,
              "peak_force": [nan] * P, "mean_force": [nan] * P,
              "contact_fraction": [nan] * P, "impacts": [0] * P, "impact_velocity": [nan] * P,
              "fixed_point_failures": 0, "diverged_at_s": float(exc.t),
              "simulated_s": float(exc.t), "sim_wall_s": time.perf_counter() - t0,
              "wall_s": time.perf_counter() - t0, "cpu_s": time.thread_time() - c0}
    fresh = Simulator(task["params"], task["speed"], task["sample_rate"],
                      max_step=task["max_step"],
                      elements_per_segment=task["elements_per_segment"])
    return {"record": record, "state": capture_state(fresh)}


@lru_cache(maxsize=8)
def _decimation_filter(q: int) -> np.ndarray:
    """scipy.signal.decimate's FIR (ftype="fir"): 20 q + 1 Hamming taps, cutoff 1/q,
    designed once per q instead of once per call."""
    from scipy.signal import firwin
    return firwin(20 * q + 1, 1.0 / q, window="hamming")


def _decimate(x: np.ndarray, fs: float, q: int) -> tuple[np.ndarray, float]:
    """FIR anti-aliased decimation by q (x unchanged when too short): (x, new rate).
    The same numbers as ``scipy.signal.decimate(x, q, ftype="fir", zero_phase=True)``."""
    if q <= 1 or len(x) < 64 * q:
        return x, fs
    from scipy.signal import resample_poly
    return resample_poly(x, 1, q, window=_decimation_filter(q)), fs / q


def _disc_scales(params: Mapping) -> dict:
    """(δ of the disc's convex point) per disc, or None without one."""
    out = {d: None for d in DISC_NAMES}
    for cp in params["contact"]["convex_points"]:
        if out[cp["disc"]] is None:
            out[cp["disc"]] = cp["clearance"]
    return out


def _analyse_disc(res, disc: str, task: Mapping, scale: float | None) -> dict:
    speed, fs = task["speed"], task["sample_rate"]
    y_pc, yd_pc = res.poincare(disc)
    b = res.block
    ix, iy = DISC_PROBE_COLUMNS[disc]
    y, x = b.probes[:, iy], b.probes[:, ix]
    q = int(task["decimation"])
    cfg = ClassifierConfig(scale=None if scale is None else (scale, speed * scale))
    pts = np.column_stack([y_pc, yd_pc])
    # the spectral vote only enters the aperiodic branch: the decimation paid only there
    c = classify(pts, signal=lambda: _decimate(y, fs, q), speed=speed, config=cfg)
    L = int(task["n_lines"])
    order = np.full(L, np.nan)
    freq = np.full(L, np.nan)
    amp = np.full(L, np.nan)
    n_tail = min(len(y), int(round(task["line_revolutions"] * 2 * np.pi / speed * fs)))
    tail = y[len(y) - n_tail:]
    tail_dec, fs_tail = _decimate(tail, fs, q)
    if L and len(tail_dec) >= 16:
        spec = amplitude_spectrum(tail_dec, fs_tail, speed=speed).in_micrometres()
        for k, ln in enumerate(dominant_lines(spec, n=L)):
            order[k], freq[k], amp[k] = ln.order, ln.frequency_hz, ln.amplitude
    return {"poincare_y": y_pc.tolist(), "poincare_ydot": yd_pc.tolist(),
            "label": c.label, "kind": c.kind, "period": int(c.period or 0),
            "confidence": float(c.confidence),
            "y_min": float(y.min()), "y_max": float(y.max()),
            "radius_max": float(np.sqrt(x * x + y * y).max()),
            "line_order": order.tolist(), "line_frequency_hz": freq.tolist(),
            "line_amplitude_um": amp.tolist()}


def compute_point(task: Mapping) -> dict:
    """Run and analyse one sweep point (module level: picklable for pools / Dask).

    ``task``: params (validated dict), speed (rad/s), state (None = fresh start,
    else a :func:`capture_state` dict carried from the previous point), settle
    (revolutions), revolutions, sample_rate, max_step, n_lines, line_revolutions,
    decimation. Returns ``{"record": {...}, "state": {...}}``, JSON-able.
    """
    t0, c0 = time.perf_counter(), time.thread_time()
    sim = _new_simulator(task)
    try:
        res = simulate(task["params"], task["speed"], task["settle"], task["revolutions"],
                       task["sample_rate"], max_step=task["max_step"],
                       elements_per_segment=task["elements_per_segment"], simulator=sim)
    except DivergenceError as exc:
        return diverged_point(task, exc, t0, c0)
    sim_wall = time.perf_counter() - t0
    scales = _disc_scales(task["params"])
    discs = {d: _analyse_disc(res, d, task, scales[d]) for d in DISC_NAMES}
    contacts = res.contact_summary()
    # 1X vector V (signal Re(V e^{iθ}), θ the exact shaft angle, 0 at the keyphasor) and
    # mean position of every probe: the Bode / polar / centreline data of the point
    one_x = order_amplitude(res.block.probes, task["sample_rate"], task["speed"],
                            theta=res.block.theta)
    vec = np.asarray(one_x.amplitude) * np.exp(1j * np.asarray(one_x.phase))
    full = {d: binned_full_spectrum(res.block.probes[:, cx], res.block.probes[:, cy],
                                    task["sample_rate"], task["speed"]).tolist()
            for d, (cx, cy) in DISC_PROBE_COLUMNS.items()}
    record = {"discs": discs,
              "full_spectrum": [full[d] for d in DISC_NAMES],
              "probe_1x_re": [float(v) for v in vec.real],
              "probe_1x_im": [float(v) for v in vec.imag],
              "probe_mean": [float(v) for v in res.block.probes.mean(axis=0)],
              "peak_force": [c["peak_force"] + 0.0 for c in contacts],   # no -0.0
              "mean_force": [c["mean_force"] + 0.0 for c in contacts],
              "contact_fraction": [c["contact_fraction"] for c in contacts],
              "impacts": [c["impacts"] for c in contacts],
              "impact_velocity": [c["mean_impact_velocity"] for c in contacts],
              "fixed_point_failures": int(res.stats[STAT_FP_FAILURES]),
              "simulated_s": float(res.simulated_time_s),
              "sim_wall_s": sim_wall, "wall_s": time.perf_counter() - t0,
              "cpu_s": time.thread_time() - c0}
    return {"record": record, "state": capture_state(sim)}
