"""Demo scenarios: speed profile, faults and duration of a rig run (no ROS import).

A scenario file (``msg_configs/scenarios/*.yaml``)::

    name: run_up
    description: ...
    duration: 30.0            # s of simulated time
    speed: 200.0              # rad/s at start
    params:                   # model overrides at start (dotted core paths)
      contact.convex_points.0.clearance: 2.0e-5
    sim:                      # rotor_sim node parameters (rate_factor, probe_noise_std, seed, ...)
      probe_noise_std: 2.0e-7
    events:                   # in simulated time
      - {at: 3.0, speed: 800.0, ramp: 25.0}                  # ramp to 800 rad/s at 25 rad/s^2
      - {at: 10.0, set: {contact.convex_points.1.enabled: false}}   # fault injection

Errors name the field and the allowed values (ParamError), before anything starts.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import yaml

from rotor_rub_sim.wire.contract import contract_path
from .core.params import ParamError, apply_overrides, default_params


@dataclass
class Event:
    at: float
    speed: float | None = None
    ramp: float | None = None
    set: dict = field(default_factory=dict)


@dataclass
class Scenario:
    name: str
    description: str
    duration: float
    speed: float
    params: dict
    sim: dict
    events: list[Event]
    path: Path | None = None

    def with_duration(self, duration: float | None) -> "Scenario":
        """The same scenario stretched to ``duration`` s (event times scaled alike)."""
        if duration is None:
            return self
        if not duration > 0:
            raise ParamError("--duration", duration, "must be > 0 s")
        k = duration / self.duration
        ev = [Event(e.at * k, e.speed, e.ramp / k if e.ramp else e.ramp, dict(e.set))
              for e in self.events]
        return Scenario(self.name, self.description, duration, self.speed, self.params,
                        self.sim, ev, self.path)


def scenarios_dir() -> Path:
    return contract_path().parent / "scenarios"


def available() -> list[str]:
    return sorted(p.stem for p in scenarios_dir().glob("*.yaml"))


def _number(key, v, lo=0.0, strict=False):
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        raise ParamError(key, v, "must be a number")
    if (v <= lo) if strict else (v < lo):
        raise ParamError(key, v, f"must be {'>' if strict else '>='} {lo:g}")
    return float(v)


def load_scenario(name_or_path: str | Path) -> Scenario:
    """Load a scenario by name (``run_up``) or path; validate it against the model."""
    path = Path(name_or_path)
    if not path.suffix:
        path = scenarios_dir() / f"{name_or_path}.yaml"
    if not path.exists():
        raise ParamError("--scenario", str(name_or_path), f"must be a file or one of {available()}")
    data = yaml.safe_load(path.read_text()) or {}
    if not isinstance(data, dict):
        raise ParamError(str(path), data, "must be a mapping")
    duration = _number("duration", data.get("duration", 30.0), strict=True)
    speed = _number("speed", data.get("speed", 250.0))
    params = data.get("params") or {}
    sim = data.get("sim") or {}
    if not isinstance(params, dict):
        raise ParamError("params", params, "must be a mapping of dotted parameter paths")
    if not isinstance(sim, dict):
        raise ParamError("sim", sim, "must be a mapping of rotor_sim parameters")
    base = apply_overrides(default_params(), params)  # names and ranges checked here
    events = []
    for i, e in enumerate(data.get("events") or []):
        if not isinstance(e, dict) or "at" not in e:
            raise ParamError(f"events.{i}", e, "must be a mapping with 'at'")
        ev = Event(_number(f"events.{i}.at", e["at"]),
                   _number(f"events.{i}.speed", e["speed"]) if "speed" in e else None,
                   _number(f"events.{i}.ramp", e["ramp"]) if "ramp" in e else None,
                   dict(e.get("set") or {}))
        if ev.at > duration:
            raise ParamError(f"events.{i}.at", ev.at, f"must be <= duration ({duration:g} s)")
        unknown = set(e) - {"at", "speed", "ramp", "set"}
        if unknown:
            raise ParamError(f"events.{i}", sorted(unknown), "allowed keys: at, speed, ramp, set")
        base = apply_overrides(base, ev.set)
        events.append(ev)
    events.sort(key=lambda e: e.at)
    return Scenario(str(data.get("name", path.stem)), str(data.get("description", "")), duration,
                    speed, params, sim, events, path)
