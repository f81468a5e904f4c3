"""The scenarios a dataset is a grid of: rotor faults, rub conditions, transducer setups.

Each name maps to parameter overrides of the core's own parameter groups
(``faults.*``, ``contact.convex_points.*``, ``transducers.*``), so a dataset's labels
come from the same ground truth as every other output (:func:`core.labels.active_faults`).

Onsets are placed inside the recorded span so that a window sees the fault start:
the unbalance step and the probe failure in the middle of the run's middle window, the cross
coupling at the first window (an unstable whirl would otherwise have grown through
the whole settling time).
"""
from __future__ import annotations

import math
from typing import Mapping

from rotor_rub_sim.core.params import ParamError

#: rotor fault scenarios -> what the ``faults`` group gets (onsets filled in per run)
FAULT_SCENARIOS = ("none", "misalignment_parallel", "misalignment_angular", "crack_mayes",
                   "crack_gasch", "cross_coupling", "unbalance_step")
#: rub conditions -> which convex points are enabled (point 1 faces the compressor disc)
RUBS = {"none": (False, False), "compressor": (True, False), "turbine": (False, True),
        "both": (True, True)}
#: transducer setups (applied to the same simulated run: no new simulation)
TRANSDUCER_SETUPS = ("ideal", "runout", "drift", "glitches", "dropouts", "failed_probe",
                     "mounting_45")
#: the probe a per-probe transducer setup affects
FAULTY_PROBE = {"drift": "y_compressor", "glitches": "x_turbine", "dropouts": "x_support1",
                "failed_probe": "y_turbine"}
#: cross coupling: the speed coefficient is chosen so the stability onset lies at this
#: fraction of the run's speed (past the onset, growing slowly enough to be windowed)
CROSS_COUPLING_ONSET_RATIO = 0.9
CROSS_COUPLING_STATION = "compressor"
UNBALANCE_STEP_FACTOR = 3.0       # the turbine's eccentricity after the step / before
UNBALANCE_STEP_PHASE = 1.0        # rad


def check_names(field: str, names, allowed) -> tuple:
    names = tuple(names)
    bad = [n for n in names if n not in allowed]
    if bad or not names:
        raise ParamError(field, list(names), f"one or more of {', '.join(allowed)}")
    if len(set(names)) != len(names):
        raise ParamError(field, list(names), "each name once")
    return names


def recorded_span(settle: float, speed: float, sample_rate: float, window_samples: int,
                  windows: int):
    """(index of the first recorded sample, samples, sample rate, window samples) of a
    dataset run: the simulator settles round(settle revolutions) samples, then records
    from the next."""
    n_settle = int(round(settle * 2 * math.pi / speed * sample_rate))
    return n_settle + 1, int(window_samples * windows), float(sample_rate), int(window_samples)


def cross_coupling_coefficient(params: Mapping, onset_speed: float) -> float:
    """Speed coefficient (N s/m) of a cross coupling at CROSS_COUPLING_STATION whose
    stability onset (core.modal: the least damped mode's damping crossing zero) is
    ``onset_speed`` rad/s."""
    from scipy.optimize import brentq

    from rotor_rub_sim.core.fe import RotorModel
    from rotor_rub_sim.core.modal import growth_rate
    from rotor_rub_sim.core.params import apply_overrides

    def rate(c):
        p = apply_overrides(params, {"faults.cross_coupling.enabled": True,
                                     "faults.cross_coupling.station": CROSS_COUPLING_STATION,
                                     "faults.cross_coupling.stiffness": 0.0,
                                     "faults.cross_coupling.speed_coefficient": c})
        return growth_rate(RotorModel.from_params(p), onset_speed)[0]
    hi = 100.0
    while rate(hi) < 0:
        hi *= 2
        if hi > 1e7:
            raise ParamError("faults.cross_coupling.speed_coefficient", hi,
                             f"no coefficient up to 1e7 N s/m destabilises {onset_speed:g} rad/s")
    return float(brentq(rate, 0.0, hi, xtol=1e-6))


def fault_overrides(name: str, params: Mapping, speed: float, span: tuple) -> dict:
    """Overrides of the ``faults`` group for a fault scenario of a run recorded over
    ``span`` (from recorded_span)."""
    t0 = span[0] / span[2]
    if name == "none":
        return {}
    if name.startswith("misalignment_"):
        return {"faults.misalignment.enabled": True,
                "faults.misalignment.type": name.split("_", 1)[1]}
    if name.startswith("crack_"):
        return {"faults.crack.enabled": True, "faults.crack.model": name.split("_", 1)[1]}
    if name == "cross_coupling":
        c = cross_coupling_coefficient(params, CROSS_COUPLING_ONSET_RATIO * speed)
        return {"faults.cross_coupling.enabled": True,
                "faults.cross_coupling.station": CROSS_COUPLING_STATION,
                "faults.cross_coupling.stiffness": 0.0,
                "faults.cross_coupling.speed_coefficient": c,
                "faults.cross_coupling.onset_time": t0}
    if name == "unbalance_step":
        ecc = params["discs"]["turbine"]["eccentricity"] * UNBALANCE_STEP_FACTOR
        return {"faults.unbalance_step.enabled": True, "faults.unbalance_step.disc": "turbine",
                "faults.unbalance_step.eccentricity": ecc,
                "faults.unbalance_step.phase": UNBALANCE_STEP_PHASE,
                "faults.unbalance_step.onset_time": _middle(span)}
    raise ParamError("faults", name, f"one of {', '.join(FAULT_SCENARIOS)}")


def rub_overrides(name: str) -> dict:
    return {f"contact.convex_points.{j}.enabled": on for j, on in enumerate(RUBS[name])}


def transducer_overrides(name: str, span: tuple) -> dict:
    """Overrides of the ``transducers`` section for a transducer setup."""
    pr = "transducers.probes."
    if name == "ideal":
        return {}
    if name == "runout":      # the compressor station's track: 1X/2X bow, a scratch
        st = "transducers.stations.compressor.runout."
        return {st + "mechanical": [4e-6, 1.5e-6], st + "electrical": [0.0, 1e-6],
                st + "notch_depth": 3e-6}
    if name == "drift":       # a gap that drifts within the windows (tau of a tenth second)
        p = pr + FAULTY_PROBE[name] + "."
        return {p + "gap_offset": 1e-5, p + "drift": 2e-5, p + "drift_time_constant": 0.1}
    if name == "glitches":
        p = pr + FAULTY_PROBE[name] + "."
        return {p + "glitch_rate": 40.0, p + "glitch_amplitude": 3e-5}
    if name == "dropouts":
        p = pr + FAULTY_PROBE[name] + "."
        return {p + "dropout_rate": 20.0, p + "dropout_duration": 0.004,
                p + "dropout_mode": "missing"}
    if name == "failed_probe":
        p = pr + FAULTY_PROBE[name] + "."
        return {p + "failed": True, p + "failure_time": _middle(span), p + "failure_mode": "stuck"}
    if name == "mounting_45":  # API 670: 45 degrees either side of vertical, every station
        from rotor_rub_sim.core.transducers import STATIONS
        return {f"transducers.stations.{s}.mounting_angles_deg": [45.0, 135.0] for s in STATIONS}
    raise ParamError("transducers", name, f"one of {', '.join(TRANSDUCER_SETUPS)}")


def _middle(span: tuple) -> float:
    """The time of the sample in the middle of the middle window (a sample boundary:
    the fault acts from exactly that sample; that window holds before and after)."""
    first, samples, rate, window = span
    return (first + (samples // window // 2) * window + window // 2) / rate


__all__ = ["CROSS_COUPLING_ONSET_RATIO", "FAULTY_PROBE", "FAULT_SCENARIOS", "RUBS",
           "TRANSDUCER_SETUPS", "check_names", "cross_coupling_coefficient", "fault_overrides",
           "recorded_span", "rub_overrides", "transducer_overrides"]
