"""Faults of the rotor (docs/faults.md) and the ground truth of which are active.

The ``faults:`` group of the parameter set holds one sub-group per fault, each off by
default (``enabled: false``) and acting from ``onset_time`` (s of simulated time, the
first sample boundary at or after it). :func:`active_faults` is the ground truth: a
pure function of the parameter set and the simulated time, so a publisher, a bag, a
sweep or ``simulate --out`` label the same window of data the same way.
"""
from __future__ import annotations

from typing import Mapping

FAULT_KINDS = ("unbalance", "rub", "misalignment", "crack", "cross_coupling",
               "unbalance_change")
_GROUP_KIND = (("misalignment", "misalignment"), ("crack", "crack"),
               ("cross_coupling", "cross_coupling"))


def _location(group: str, g: Mapping) -> str:
    if group in ("misalignment", "crack"):
        return f"shaft_element_{g['element']}"
    return str(g["station"])


def _group_parameters(g: Mapping) -> dict:
    return {k: v for k, v in g.items() if k not in ("enabled", "onset_time")}


def unbalance_after_step(params: Mapping, t: float) -> dict[str, tuple[float, float]]:
    """(eccentricity m, phase rad) of each disc's unbalance at simulated time ``t``."""
    out = {"compressor": (float(params["discs"]["compressor"]["eccentricity"]), 0.0),
           "turbine": (float(params["discs"]["turbine"]["eccentricity"]),
                       float(params["unbalance_phase_difference"]))}
    step = params.get("faults", {}).get("unbalance_step")
    if step and step["enabled"] and t >= step["onset_time"]:
        out[step["disc"]] = (float(step["eccentricity"]), float(step["phase"]))
    return out


def active_faults(params: Mapping, t: float) -> list[dict]:
    """Faults acting at simulated time ``t`` (s) under the validated ``params``.

    Each entry: ``{"kind", "location", "parameters", "onset_time"}`` with kind one of
    FAULT_KINDS. ``unbalance``: a disc with eccentricity > 0 (its values at ``t``, after
    a step); ``rub``: an enabled convex point facing a disc (the rub condition: whether
    it touches is the contact topic's business); ``unbalance_change``: a step that has
    happened (before and after values). Order: unbalance, rub, then the faults group.
    """
    faults = params.get("faults", {})
    out = []
    unb = unbalance_after_step(params, t)
    step = faults.get("unbalance_step")
    stepped = bool(step and step["enabled"] and t >= step["onset_time"])
    for disc, (ecc, phase) in unb.items():
        if ecc > 0:
            mass = float(params["discs"][disc]["mass"])
            onset = float(step["onset_time"]) if stepped and step["disc"] == disc else 0.0
            out.append({"kind": "unbalance", "location": disc,
                        "parameters": {"eccentricity": ecc, "phase": phase,
                                       "mass_eccentricity": mass * ecc},
                        "onset_time": onset})
    c = params["contact"]
    for j, cp in enumerate(c["convex_points"]):
        if cp["enabled"]:
            out.append({"kind": "rub", "location": cp["disc"],
                        "parameters": {"convex_point": j, "clearance": cp["clearance"],
                                       "curvature_radius": cp["curvature_radius"],
                                       "law": c["law"], "friction": c["friction"],
                                       "restitution": c["restitution"]},
                        "onset_time": 0.0})
    for group, kind in _GROUP_KIND:
        g = faults.get(group)
        if g and g["enabled"] and t >= g["onset_time"]:
            out.append({"kind": kind, "location": _location(group, g),
                        "parameters": _group_parameters(g),
                        "onset_time": float(g["onset_time"])})
    if stepped:
        before = unbalance_after_step(params, -1.0)[step["disc"]]
        out.append({"kind": "unbalance_change", "location": step["disc"],
                    "parameters": {"eccentricity_before": before[0], "phase_before": before[1],
                                   "eccentricity": float(step["eccentricity"]),
                                   "phase": float(step["phase"])},
                    "onset_time": float(step["onset_time"])})
    return out


SCHEDULED = ("misalignment", "crack", "cross_coupling", "unbalance_step")


def onset_samples(params: Mapping, sample_rate: float) -> dict[str, int]:
    """Sample index from which each enabled fault acts: the first sample boundary at or
    after its onset_time (a fault enabled at runtime with an onset in the past acts at
    once)."""
    import math
    faults = params.get("faults", {})
    return {g: max(0, math.ceil(faults[g]["onset_time"] * sample_rate - 1e-9))
            for g in SCHEDULED if g in faults and faults[g]["enabled"]}


def with_active(params: Mapping, active) -> dict:
    """A copy of ``params`` in which only the fault groups in ``active`` are enabled (what
    the physics sees at a given sample)."""
    import copy
    p = copy.deepcopy(dict(params))
    for g in SCHEDULED:
        if g in p.get("faults", {}):
            p["faults"][g]["enabled"] = bool(p["faults"][g]["enabled"] and g in active)
    return p
