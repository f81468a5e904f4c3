"""What a sweep is: its axes (speed, up to two parameter axes), mode and record
lengths (:class:`SweepDefinition`), parsed from the CLI's texts.

>>> parse_speeds("200:300:50")
[200.0, 250.0, 300.0]
"""
from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import Mapping, Sequence

import numpy as np

from rotor_rub_sim.core.params import ParamError, parse_value
from rotor_rub_sim.core.simulator import DEFAULT_MAX_STEP


MODES = ("independent", "runup", "coastdown", "updown")
SWEEP_FORMAT = 3          # 2: 1X vector and mean position of every probe per point;
                          # 3: each disc's full spectrum per point (order bins)


class SweepError(RuntimeError):
    """A sweep cannot start or resume (e.g. a checkpoint of another definition)."""


# ---------------------------------------------------------------------------- definition
@dataclass(frozen=True)
class Axis:
    """One parameter axis: a name, a readable label per value and its overrides.

    ``Axis.parameter("contact.friction", [0.1, 0.2])`` sets one dotted path;
    ``Axis.cases("study", {"xi=90°": {"unbalance_phase_difference": 1.5708}, ...})``
    a named set of arbitrary override dicts (used by ``reproduce``).
    """

    name: str
    labels: tuple
    overrides: tuple

    @classmethod
    def parameter(cls, path: str, values: Sequence) -> "Axis":
        vals = list(values)
        if not vals:
            raise ParamError(path, vals, "needs at least one value")
        return cls(path, tuple(f"{v:g}" if isinstance(v, float) else str(v) for v in vals),
                   tuple({path: v} for v in vals))

    @classmethod
    def cases(cls, name: str, cases: Mapping[str, Mapping]) -> "Axis":
        if not cases:
            raise ParamError(name, {}, "needs at least one case")
        return cls(name, tuple(cases), tuple(dict(v) for v in cases.values()))

    def __len__(self) -> int:
        return len(self.labels)

    def values(self) -> list:
        """The single parameter's values (one-override axes), else the labels."""
        if all(len(o) == 1 for o in self.overrides) and \
                len({next(iter(o)) for o in self.overrides}) == 1:
            return [next(iter(o.values())) for o in self.overrides]
        return list(self.labels)

    def to_dict(self) -> dict:
        return {"name": self.name, "labels": list(self.labels),
                "overrides": [dict(o) for o in self.overrides]}

    @classmethod
    def from_dict(cls, d: Mapping) -> "Axis":
        return cls(d["name"], tuple(d["labels"]), tuple(dict(o) for o in d["overrides"]))


@dataclass(frozen=True)
class SweepDefinition:
    """What a sweep computes (all that the result depends on, besides the parameters).

    speeds: rad/s, in increasing order. axes: up to two :class:`Axis`.
    mode: one of :data:`MODES`. settle: revolutions before recording at a fresh
    start (independent points, first point of each chain). settle_carry:
    revolutions after a speed step when the state is carried. revolutions:
    recorded revolutions per point. sample_rate: Hz. chunks: contiguous run-up
    (coast-down) chains the speed axis is split into. max_step: integrator step, s.
    elements_per_segment: FE mesh refinement.
    n_lines: dominant spectral lines kept per disc, taken from the last
    ``line_revolutions`` recorded revolutions after FIR decimation by
    ``decimation`` (anti-aliased; the classifier's spectral vote, used only
    for aperiodic points, gets the whole decimated record).
    """

    speeds: tuple
    axes: tuple = ()
    mode: str = "independent"
    settle: float = 300.0
    settle_carry: float = 150.0
    revolutions: float = 300.0
    sample_rate: float = 10_000.0
    chunks: int = 1
    max_step: float = DEFAULT_MAX_STEP
    n_lines: int = 5
    line_revolutions: float = 64.0
    decimation: int = 4
    elements_per_segment: int = 1

    def __post_init__(self):
        sp = np.asarray(self.speeds, float)
        if sp.ndim != 1 or sp.size == 0 or not np.all(np.isfinite(sp)) or np.any(sp <= 0):
            raise ParamError("speeds", list(self.speeds), "one or more finite speeds > 0 rad/s")
        if np.any(np.diff(sp) <= 0):
            raise ParamError("speeds", list(self.speeds), "must be strictly increasing")
        object.__setattr__(self, "speeds", tuple(float(s) for s in sp))
        object.__setattr__(self, "axes", tuple(self.axes))
        for key in ("settle", "settle_carry", "revolutions", "sample_rate", "max_step",
                    "line_revolutions"):
            object.__setattr__(self, key, float(getattr(self, key)))
        for key in ("chunks", "n_lines", "decimation", "elements_per_segment"):
            object.__setattr__(self, key, int(getattr(self, key)))
        if len(self.axes) > 2:
            raise ParamError("axes", len(self.axes), "at most two parameter axes")
        if self.mode not in MODES:
            raise ParamError("mode", self.mode, f"one of {MODES}")
        for key in ("settle", "settle_carry"):
            if not getattr(self, key) >= 0:
                raise ParamError(key, getattr(self, key), "must be >= 0 revolutions")
        if not self.revolutions >= 8:
            raise ParamError("revolutions", self.revolutions, "must be >= 8 (classification)")
        if not self.sample_rate > 0:
            raise ParamError("sample_rate", self.sample_rate, "must be > 0 Hz")
        if not 1 <= int(self.chunks) <= len(sp):
            raise ParamError("chunks", self.chunks, f"1 .. number of speeds ({len(sp)})")
        if self.decimation < 1 or self.n_lines < 0 or self.elements_per_segment < 1:
            raise ParamError("decimation/n_lines/elements_per_segment",
                             (self.decimation, self.n_lines, self.elements_per_segment),
                             ">= 1 / >= 0 / >= 1")

    @property
    def branches(self) -> tuple:
        return {"independent": ("independent",), "runup": ("runup",),
                "coastdown": ("coastdown",), "updown": ("runup", "coastdown")}[self.mode]

    @property
    def shape(self) -> tuple:
        """(branches, n_axis1, n_axis2, n_speeds)."""
        n = [len(a) for a in self.axes] + [1] * (2 - len(self.axes))
        return (len(self.branches), n[0], n[1], len(self.speeds))

    def to_dict(self) -> dict:
        d = asdict(self)
        d["speeds"] = list(self.speeds)
        d["axes"] = [a.to_dict() for a in self.axes]
        return d

    @classmethod
    def from_dict(cls, d: Mapping) -> "SweepDefinition":
        d = dict(d)
        d["axes"] = tuple(Axis.from_dict(a) for a in d.get("axes", ()))
        return cls(**d)


MAX_SPEEDS = 100_000  # speeds per sweep axis (the paper's grid: 601)


def parse_speeds(text: str) -> list[float]:
    """``"200:800:25"`` (start:stop:step, stop included) or ``"250,470,550"``, rad/s."""
    text = text.strip()
    try:
        if ":" in text:
            a, b, step = (float(s) for s in text.split(":"))
            if not step > 0 or b < a:
                raise ValueError
            if not (math.isfinite(a) and math.isfinite(b)):
                raise ValueError
            n = int(math.floor((b - a) / step + 1e-9)) + 1
            if n > MAX_SPEEDS:  # checked before the list is built: 1e-9 steps are 6e11 points
                raise ParamError("--speeds", text, f"gives {n:.3g} speeds, at most {MAX_SPEEDS}")
            return [round(a + k * step, 9) for k in range(n)]
        return [float(s) for s in text.split(",") if s.strip()]
    except ParamError:
        raise
    except ValueError:
        raise ParamError("--speeds", text, "START:STOP:STEP with STEP > 0 or a comma list") \
            from None


def parse_axis(text: str) -> Axis:
    """``"PATH=v1,v2,..."`` -> :class:`Axis` (values read as YAML: numbers, booleans)."""
    path, sep, vals = text.partition("=")
    if not sep or not path.strip() or not vals.strip():
        raise ParamError("--param", text, "PATH=v1,v2,...")
    return Axis.parameter(path.strip(), [parse_value(v) for v in vals.split(",") if v.strip()])
