"""Ground truth: which faults are active, as labels every output can carry.

A label is a dict ``{"kind", "location", "parameters", "onset_time"}`` (parameters:
a flat mapping of numbers, strings or lists; onset_time in s of simulated time).
:func:`active_faults` lists them for a parameter set at time ``t``:

* the rotor faults of :func:`rotor_rub_sim.core.faults.active_faults` (unbalance,
  rub, misalignment, crack, cross coupling, unbalance steps) where that module
  exists; on a tree without it, the faults the model always had: an ``unbalance``
  per disc with a non-zero eccentricity and a ``rub`` per convex point present
  (``enabled``; whether it touches is in the contact forces);
* the transducer effects (:func:`rotor_rub_sim.core.transducers.transducer_faults`).

:class:`FaultTimeline` follows the labels through a run (the live node, direct
recording, ``simulate --out``): it is asked at each block's time, keeps the time a
fault first appeared as its onset (a convex point enabled at run time starts then,
not at 0) and says when the list changed, which is when the node republishes its
latched ground-truth topic. Pure Python, no ROS.
"""
from __future__ import annotations

import json
import math
from typing import Mapping

from .params import DISC_NAMES
from .transducers import transducer_faults

try:    # the fault models of the core (issue 12); absent on older trees
    from .faults import active_faults as _rotor_faults
except ImportError:   # pragma: no cover - depends on the tree
    _rotor_faults = None


def _present_faults(params: Mapping) -> list[dict]:
    """Unbalance per disc and the convex points, as the model has always had them, in
    the form of core.faults.active_faults (location of a rub: the disc it faces)."""
    out = []
    phase = {"compressor": 0.0, "turbine": float(params["unbalance_phase_difference"])}
    for disc in DISC_NAMES:
        d = params["discs"][disc]
        if d["eccentricity"] > 0:
            out.append({"kind": "unbalance", "location": disc, "onset_time": 0.0,
                        "parameters": {"eccentricity": d["eccentricity"], "phase": phase[disc],
                                       "mass_eccentricity": d["mass"] * d["eccentricity"]}})
    c = params["contact"]
    for j, cp in enumerate(c["convex_points"]):
        if cp["enabled"]:
            out.append({"kind": "rub", "location": cp["disc"], "onset_time": 0.0,
                        "parameters": {"convex_point": j, "clearance": cp["clearance"],
                                       "curvature_radius": cp["curvature_radius"],
                                       "law": c["law"], "friction": c["friction"],
                                       "restitution": c["restitution"]}})
    return out


def active_faults(params: Mapping, t: float) -> list[dict]:
    """Every label active at simulated time ``t`` s for the validated ``params``."""
    rotor = _rotor_faults(params, t) if _rotor_faults is not None else _present_faults(params)
    return [_plain(f) for f in rotor] + transducer_faults(params["transducers"], t)


def _plain(label: Mapping) -> dict:
    """A label with plain Python values (JSON- and message-ready)."""
    def plain(v):
        if isinstance(v, (list, tuple)):
            return [plain(x) for x in v]
        if hasattr(v, "item"):          # numpy scalars
            return v.item()
        return v
    return {"kind": str(label["kind"]), "location": str(label["location"]),
            "onset_time": float(label.get("onset_time", 0.0)),
            "parameters": {str(k): plain(v) for k, v in dict(label.get("parameters", {})).items()}}


class FaultTimeline:
    """The labels of a run over time; :meth:`at` says when they change.

    ``changes``: ``[(t, labels), ...]`` every list that was in force, from ``t`` on.
    """

    def __init__(self, params: Mapping):
        self.params = params
        self.current: list[dict] | None = None
        self._onsets: dict[tuple[str, str], float] = {}
        self._t_last = float("-inf")
        self._settled = False
        self.changes: list[tuple[float, list[dict]]] = []

    def set_params(self, params: Mapping) -> None:
        self.params = params
        self._settled = False

    def at(self, t: float) -> list[dict] | None:
        """The labels at ``t`` if they differ from the last ones, else None.

        Asked every block (100 Hz in the node), so once the labels at ``t`` are those
        of the far future (no onset pending) nothing is evaluated until the
        parameters change."""
        if self._settled:
            return None
        labels = active_faults(self.params, t)
        onsets = {}
        for f in labels:
            key = (f["kind"], f["location"], sum(k[:2] == (f["kind"], f["location"])
                                                 for k in onsets))   # two points, one disc
            onset = self._onsets.get(key)
            if onset is None:
                # new since the last call: by its own schedule (its onset lies after that
                # call), or switched on by a parameter change since (then: now)
                first = self.current is None or f["onset_time"] > self._t_last
                onset = f["onset_time"] if first else float(t)
            f["onset_time"] = onset
            onsets[key] = onset
        self._onsets = onsets
        self._t_last = float(t)
        self._settled = _same_faults(labels, active_faults(self.params, math.inf))
        if labels == self.current:
            return None
        self.current = labels
        self.changes.append((float(t), labels))
        return labels

    def to_json(self) -> str:
        """``[{"t": s, "faults": [labels]}, ...]``: what ``simulate --out`` stores."""
        return json.dumps([{"t": t, "faults": f} for t, f in self.changes])


def _same_faults(a: list[dict], b: list[dict]) -> bool:
    """Same faults and parameters (onset times aside)."""
    def key(f):
        return f["kind"], f["location"], json.dumps(f["parameters"], sort_keys=True)
    return sorted(map(key, a)) == sorted(map(key, b))


def labels_at(changes, t: float) -> list[dict]:
    """The labels in force at ``t`` from a timeline (``FaultTimeline.changes`` or its
    JSON form): label any window of data by its start and end."""
    if isinstance(changes, str):
        changes = [(c["t"], c["faults"]) for c in json.loads(changes)]
    current: list[dict] = []
    for t_change, labels in changes:
        if t_change > t:
            break
        current = labels
    return current


__all__ = ["FaultTimeline", "active_faults", "labels_at"]
