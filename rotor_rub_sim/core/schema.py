"""One parameter schema: a row per parameter, from which everything else derives.

A :class:`Spec` row says what a parameter is (kind, default, unit, allowed range or
choices, one-line doc, whether it may change at run time). Validation
(:func:`validate_value`), the ROS parameter descriptors (``nodes/parameters.py``),
the CLI's ``--set`` help and ``scripts/make_params_file.py`` all read the same rows,
so a new parameter is one new row. The module is generic: the model parameters
(``core/params.py``) and the nodes' own parameters are tables of it.

Paths are dotted (``contact.restitution``); ``*`` stands for one path segment,
a list index or a disc name (``supports.*.stiffness``, ``discs.*.mass``).

>>> spec = Spec("contact.restitution", "float", 0.8, "1", 0.0, 1.0, low_open=True)
>>> validate_value(spec, 0.5)
0.5
>>> validate_value(spec, 2.0)
Traceback (most recent call last):
...
rotor_rub_sim.core.schema.ParamError: contact.restitution = 2.0: must be in (0, 1]
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Iterable

#: kinds of value a Spec may hold; "floats" is a list of floats (each entry checked)
KINDS = ("float", "int", "bool", "str", "floats")


class _Missing:
    def __repr__(self) -> str:
        return "REQUIRED"


#: the default of a parameter that has none (it must be given)
REQUIRED: Any = _Missing()


MAX_QUOTED = 80  # characters of a bad value quoted in an error (a whole file is not echoed)


def quoted(value: Any, limit: int = MAX_QUOTED) -> str:
    """``repr(value)``, cut to ``limit`` characters with the length said."""
    text = repr(value)
    return text if len(text) <= limit else f"{text[:limit]}... ({len(text)} characters)"


class ParamError(ValueError):
    """A parameter is missing, of the wrong type or out of range: one line naming
    the key, the value (at most :data:`MAX_QUOTED` characters of it) and what is allowed."""

    def __init__(self, key: str, value: Any, allowed: str):
        self.key, self.value, self.allowed = key, value, allowed
        super().__init__(f"{key} = {quoted(value)}: {allowed}" if value is not REQUIRED
                         else f"{key}: missing ({allowed})")


def _bound(v: float) -> str:
    """A range bound as text; multiples of pi as such ('2*pi')."""
    if isinstance(v, int):
        return str(v)
    k = v / math.pi
    if v != 0 and abs(k) <= 8 and k == round(k):
        k = int(round(k))
        return ("-" if k < 0 else "") + ("pi" if abs(k) == 1 else f"{abs(k)}*pi")
    return f"{v:g}"


@dataclass(frozen=True)
class Spec:
    """One parameter. ``low``/``high`` bound numbers (None: unbounded), ``*_open``
    makes a bound exclusive; ``choices`` lists the allowed strings; ``runtime``:
    may change while a node runs; ``length``: entries of a "floats" list."""

    path: str
    kind: str
    default: Any = REQUIRED
    unit: str = ""
    low: float | None = None
    high: float | None = None
    low_open: bool = False
    high_open: bool = False
    choices: tuple = ()
    doc: str = ""
    runtime: bool = True
    length: int | None = None

    def __post_init__(self):
        if self.kind not in KINDS:
            raise ValueError(f"Spec {self.path!r}: kind {self.kind!r} not in {KINDS}")

    @property
    def name(self) -> str:
        """Last path segment."""
        return self.path.rpartition(".")[2]

    @property
    def numeric(self) -> bool:
        return self.kind in ("float", "int", "floats")

    @property
    def bounded(self) -> bool:
        return self.low is not None or self.high is not None

    def range_text(self) -> str:
        """The allowed interval, ``(0, 1]``; '' if unbounded."""
        if not self.bounded:
            return ""
        left = "(" if self.low_open or self.low is None else "["
        right = ")" if self.high_open or self.high is None else "]"
        lo = "-inf" if self.low is None else _bound(self.low)
        hi = "inf" if self.high is None else _bound(self.high)
        return f"{left}{lo}, {hi}{right}"

    def allowed(self) -> str:
        """What is allowed, as the tail of a ParamError: 'must be > 0', 'must be in
        (0, 1] m', 'must be one of (...)' (a two-sided range ends in its unit, unless it is '1')."""
        if self.choices:
            return f"must be one of {tuple(self.choices)}"
        if not self.bounded:
            return f"must be {_KIND_TEXT[self.kind]}"
        if self.high is None:
            return f"must be {'>' if self.low_open else '>='} {_bound(self.low)}"
        if self.low is None:
            return f"must be {'<' if self.high_open else '<='} {_bound(self.high)}"
        unit = f" {self.unit}" if self.unit not in ("", "1") else ""
        return f"must be in {self.range_text()}{unit}"

    def contains(self, value: float) -> bool:
        """``value`` (a finite number) lies in the range."""
        if self.low is not None and (value <= self.low if self.low_open else value < self.low):
            return False
        if self.high is not None and (value >= self.high if self.high_open
                                      else value > self.high):
            return False
        return True

    def matches(self, path: str) -> bool:
        """``path`` is this row's path with every ``*`` filled by one segment."""
        want, got = self.path.split("."), path.split(".")
        return len(want) == len(got) and all(w in ("*", g) for w, g in zip(want, got))


_KIND_TEXT = {"float": "a number", "int": "an integer", "bool": "a boolean",
              "str": "a string", "floats": "a list of numbers"}


def _check_scalar(spec: Spec, key: str, value: Any, kind: str) -> Any:
    if kind == "bool":
        ok = isinstance(value, bool)
    elif kind == "str":
        ok = isinstance(value, str)
    elif kind == "int":
        ok = isinstance(value, int) and not isinstance(value, bool)
    else:
        ok = isinstance(value, (int, float)) and not isinstance(value, bool)
    if not ok:
        raise ParamError(key, value, f"must be {_KIND_TEXT[kind]}")
    if kind == "float":
        value = float(value)
        if not math.isfinite(value):
            raise ParamError(key, value, "must be finite")
    if kind in ("float", "int") and not spec.contains(value):
        raise ParamError(key, value, spec.allowed())
    if spec.choices and value not in spec.choices:
        raise ParamError(key, value, spec.allowed())
    return value


def validate_value(spec: Spec, value: Any, key: str | None = None) -> Any:
    """``value`` checked against ``spec`` and normalised (numbers of kind "float" as
    float). Raises :class:`ParamError` naming ``key`` (default: the spec's path)."""
    key = spec.path if key is None else key
    if value is REQUIRED:
        if spec.default is REQUIRED:
            raise ParamError(key, REQUIRED, f"required: a list of {spec.length}"
                             if spec.kind == "floats" and spec.length else "required")
        return spec.default
    if spec.kind != "floats":
        return _check_scalar(spec, key, value, spec.kind)
    if not isinstance(value, (list, tuple)) or (spec.length and len(value) != spec.length):
        raise ParamError(key, value, f"must be a list of {spec.length or 'numbers'}"
                         + (" entries" if spec.length else ""))
    return [_check_scalar(spec, f"{key}.{i}", v, "float") for i, v in enumerate(value)]


def find(specs: Iterable[Spec], path: str) -> Spec | None:
    """The first row of ``specs`` matching the concrete ``path``."""
    return next((s for s in specs if s.matches(path)), None)


def describe(spec: Spec) -> str:
    """One line: doc [unit], range or choices, default (``--set`` help, generated files)."""
    head = spec.doc + (f" [{spec.unit}]" if spec.unit and spec.unit != "1" else "")
    parts = [head] if head else []
    if spec.choices:
        parts.append("one of " + ", ".join(map(str, spec.choices)))
    elif spec.bounded:
        parts.append(f"in {spec.range_text()}")
    if spec.default is not REQUIRED:
        d = spec.default
        parts.append(f"default {d:g}" if isinstance(d, float) else f"default {d}")
    return ", ".join(parts)
