"""Model parameters: load from YAML, validate, override by dotted path.

The schema mirrors ``table1.yaml`` (SI units). Validation fails on the first bad
entry with a :class:`ParamError` naming the key, the value and the allowed range,
so a CLI can print one line and exit 2, and a node can reject an update.

>>> p = default_params()
>>> p["contact"]["restitution"]
0.8
>>> apply_overrides(p, {"contact.restitution": 2.0})
Traceback (most recent call last):
...
rotor_rub_sim.core.params.ParamError: contact.restitution = 2.0: must be in (0, 1]
"""
from __future__ import annotations

import copy
import math
import re
from importlib import resources
from pathlib import Path
from typing import Any, Callable, Iterable, Mapping

import yaml

DISC_NAMES = ("compressor", "turbine")
CONTACT_LAWS = ("lankarani_nikravesh", "lankarani_nikravesh_printed", "hunt_crossley",
                "flores", "piecewise_linear")


class _Loader(yaml.SafeLoader):
    """SafeLoader that also reads ``2.06e11`` / ``1e-4`` as floats (YAML 1.2 style)."""


_Loader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"""^(?:[-+]?(?:[0-9][0-9_]*)\.[0-9_]*(?:[eE][-+]?[0-9]+)?
    |[-+]?(?:[0-9][0-9_]*)(?:[eE][-+]?[0-9]+)
    |\.[0-9_]+(?:[eE][-+]?[0-9]+)?
    |[-+]?\.(?:inf|Inf|INF)
    |\.(?:nan|NaN|NAN))$""", re.X),
    list("-+0123456789."))


MAX_QUOTED = 80  # characters of a bad value quoted in an error (a whole file is not echoed)


def quoted(value: Any, limit: int = MAX_QUOTED) -> str:
    """``repr(value)``, cut to ``limit`` characters with the length said."""
    text = repr(value)
    return text if len(text) <= limit else f"{text[:limit]}... ({len(text)} characters)"


class ParamError(ValueError):
    """A parameter is missing, of the wrong type or out of range."""

    def __init__(self, key: str, value: Any, allowed: str):
        self.key, self.value, self.allowed = key, value, allowed
        super().__init__(f"{key} = {quoted(value)}: {allowed}" if value is not _MISSING
                         else f"{key}: missing ({allowed})")


_MISSING = object()


# ---- checks: each returns None or the text of the allowed range -------------------
def _positive(v: float) -> str | None:
    return None if v > 0 else "must be > 0"


def _non_negative(v: float) -> str | None:
    return None if v >= 0 else "must be >= 0"


def _restitution(v: float) -> str | None:
    return None if 0 < v <= 1 else "must be in (0, 1]"


def _poisson(v: float) -> str | None:
    return None if -1 < v < 0.5 else "must be in (-1, 0.5)"


def _angle(v: float) -> str | None:
    return None if -2 * math.pi <= v <= 2 * math.pi else "must be in [-2*pi, 2*pi] rad"


def _any(v: float) -> str | None:
    return None


_NUMBER = (int, float)

# dotted path (list items as [i]) -> (type, check, default or _MISSING)
_DISC = {
    "mass": (_NUMBER, _positive, _MISSING),
    "diametral_inertia": (_NUMBER, _positive, _MISSING),
    "polar_inertia": (_NUMBER, _positive, _MISSING),
    "radius": (_NUMBER, _positive, _MISSING),
    "eccentricity": (_NUMBER, _non_negative, _MISSING),
}
_SUPPORT = {
    "stiffness": (_NUMBER, _positive, _MISSING),
    "damping": (_NUMBER, _non_negative, _MISSING),
}
_CONVEX = {
    "disc": (str, lambda v: None if v in DISC_NAMES else f"must be one of {DISC_NAMES}", _MISSING),
    "curvature_radius": (_NUMBER, _positive, _MISSING),
    "clearance": (_NUMBER, _positive, _MISSING),
    "enabled": (bool, lambda v: None, True),
}
_TOP = {
    "shaft.youngs_modulus": (_NUMBER, _positive, _MISSING),
    "shaft.density": (_NUMBER, _positive, _MISSING),
    "shaft.outer_radius": (_NUMBER, _positive, _MISSING),
    "shaft.inner_radius": (_NUMBER, _non_negative, _MISSING),
    "unbalance_phase_difference": (_NUMBER, _angle, _MISSING),
    "contact.law": (str, lambda v: None if v in CONTACT_LAWS else f"must be one of {CONTACT_LAWS}",
                    _MISSING),
    "contact.restitution": (_NUMBER, _restitution, _MISSING),
    "contact.friction": (_NUMBER, _non_negative, _MISSING),
    "contact.coating.youngs_modulus": (_NUMBER, _positive, _MISSING),
    "contact.coating.poisson_ratio": (_NUMBER, _poisson, _MISSING),
    # Guards the paper leaves open (documented in README "Physics"):
    # impact velocities below this floor are raised to it (grazing contacts), m/s
    "contact.impact_velocity_floor": (_NUMBER, _positive, 1.0e-4),
    # Coulomb friction is regularised linearly below this sliding speed, m/s
    "contact.friction_regularisation": (_NUMBER, _positive, 1.0e-6),
    # stiffness of the piecewise-linear law, N/m
    "contact.linear_stiffness": (_NUMBER, _positive, 2.0e6),
}


def _get(d: Mapping, path: str) -> Any:
    cur: Any = d
    for part in path.split("."):
        if not isinstance(cur, Mapping) or part not in cur:
            return _MISSING
        cur = cur[part]
    return cur


def _set(d: dict, path: str, value: Any) -> None:
    parts = path.split(".")
    cur = d
    for part in parts[:-1]:
        if isinstance(cur, list):
            cur = cur[int(part)]
        else:
            cur = cur.setdefault(part, {})
    last = parts[-1]
    if isinstance(cur, list):
        cur[int(last)] = value
    else:
        cur[last] = value


def _check_entry(key: str, value: Any, typ, check: Callable, default: Any,
                 container: dict, name: str) -> None:
    if value is _MISSING:
        if default is _MISSING:
            raise ParamError(key, _MISSING, "required")
        container[name] = default
        return
    if typ is bool:
        ok = isinstance(value, bool)
    elif typ is str:
        ok = isinstance(value, str)
    else:
        ok = isinstance(value, typ) and not isinstance(value, bool)
    if not ok:
        tname = {bool: "a boolean", str: "a string"}.get(typ, "a number")
        raise ParamError(key, value, f"must be {tname}")
    if typ is not bool and typ is not str:
        value = float(value)
        if not math.isfinite(value):
            raise ParamError(key, value, "must be finite")
        container[name] = value
    why = check(value)
    if why:
        raise ParamError(key, value, why)


def _check_mapping(prefix: str, d: Any, schema: Mapping) -> None:
    if not isinstance(d, dict):
        raise ParamError(prefix, d, "must be a mapping")
    for name, (typ, check, default) in schema.items():
        _check_entry(f"{prefix}.{name}", d.get(name, _MISSING), typ, check, default, d, name)


def _check_list(key: str, value: Any, length: int) -> list:
    if value is _MISSING:
        raise ParamError(key, _MISSING, f"required: a list of {length}")
    if not isinstance(value, list) or len(value) != length:
        raise ParamError(key, value, f"must be a list of {length} entries")
    return value


def validate(params: Mapping) -> dict:
    """Return a validated deep copy of ``params`` with defaults filled in.

    Raises :class:`ParamError` on the first problem found.
    """
    p = copy.deepcopy(dict(params))
    for key, (typ, check, default) in _TOP.items():
        head, _, name = key.rpartition(".")
        container = _get(p, head) if head else p
        if container is _MISSING:
            if default is _MISSING:
                raise ParamError(key, _MISSING, "required")
            _set(p, head, {})
            container = _get(p, head)
        _check_entry(key, _get(p, key), typ, check, default, container, name)
    shaft = p["shaft"]
    if shaft["inner_radius"] >= shaft["outer_radius"]:
        raise ParamError("shaft.inner_radius", shaft["inner_radius"],
                         f"must be < shaft.outer_radius ({shaft['outer_radius']})")
    seg = _check_list("shaft.segment_lengths", _get(p, "shaft.segment_lengths"), 3)
    for i, v in enumerate(seg):
        _check_entry(f"shaft.segment_lengths.{i}", v, _NUMBER, _positive, _MISSING, seg, i)
    discs = _get(p, "discs")
    if not isinstance(discs, dict):
        raise ParamError("discs", discs, f"must be a mapping with {DISC_NAMES}")
    for name in DISC_NAMES:
        _check_mapping(f"discs.{name}", discs.get(name, _MISSING), _DISC)
    for i, s in enumerate(_check_list("supports", _get(p, "supports"), 2)):
        _check_mapping(f"supports.{i}", s, _SUPPORT)
    cps = _check_list("contact.convex_points", _get(p, "contact.convex_points"), 2)
    for i, c in enumerate(cps):
        _check_mapping(f"contact.convex_points.{i}", c, _CONVEX)
    rng = _check_list("speed_range", _get(p, "speed_range"), 2)
    for i, v in enumerate(rng):
        _check_entry(f"speed_range.{i}", v, _NUMBER, _non_negative, _MISSING, rng, i)
    return p


def known_paths() -> list[str]:
    """Dotted paths a parameter file may hold (``*``: any list index or disc name)."""
    paths = list(_TOP) + ["shaft.segment_lengths.*", "speed_range.*"]
    paths += [f"discs.*.{k}" for k in _DISC] + [f"supports.*.{k}" for k in _SUPPORT]
    paths += [f"contact.convex_points.*.{k}" for k in _CONVEX]
    return paths


def unknown_keys(data: Any, known: Iterable[str], prefix: str = "") -> list[str]:
    """Dotted paths in ``data`` (nested mappings / lists) that no pattern of ``known``
    matches or leads to; ``*`` in a pattern stands for one mapping key or list index."""
    patterns = [k.split(".") for k in known]
    found: list[str] = []

    def walk(node: Any, parts: list[str]) -> None:
        items = (node.items() if isinstance(node, dict) else
                 enumerate(node) if isinstance(node, list) else ())
        for key, value in items:
            path = parts + [str(key)]
            fits = [p for p in patterns if len(p) >= len(path)
                    and all(a in ("*", b) for a, b in zip(p, path))]
            if not fits:
                found.append(".".join(path))
            elif not any(len(p) == len(path) for p in fits):
                walk(value, path)
    walk(data, prefix.split(".") if prefix else [])
    return found


def load_params(path: str | Path) -> dict:
    """Load and validate a YAML parameter file; a key the schema does not know is an
    error naming it (a typo would otherwise silently leave the default in place)."""
    try:
        with open(path, encoding="utf-8") as fh:
            data = yaml.load(fh, Loader=_Loader)
    except yaml.YAMLError as exc:
        raise ParamError(str(path), "<file>", f"is not valid YAML ({exc})") from None
    except (OSError, UnicodeDecodeError) as exc:
        why = exc.strerror if isinstance(exc, OSError) and exc.strerror else type(exc).__name__
        raise ParamError("--params", str(path), f"cannot be read as a YAML file ({why})") \
            from None
    if not isinstance(data, dict):
        raise ParamError(str(path), data, "must hold a mapping of parameters")
    unknown = unknown_keys(data, known_paths())
    if unknown:
        raise ParamError(str(path), ", ".join(unknown), "unknown parameter(s) (a typo? the "
                         "known ones are the keys of rotor_rub_sim/data/table1.yaml)")
    return validate(data)


DEFAULT_FILE = "calibrated.yaml"   # the package default (data/): table1 calibrated (docs/calibration.md)


def data_path(name: str) -> Path:
    """A parameter file shipped in the package's data/ folder."""
    return Path(str(resources.files("rotor_rub_sim") / "data" / name))


def default_params_path() -> Path:
    """The shipped default parameter file."""
    return data_path(DEFAULT_FILE)


def table1_params() -> dict:
    """The reconstruction of the paper's Table 1 (``data/table1.yaml``), validated."""
    return load_params(data_path("table1.yaml"))


def default_params() -> dict:
    """The shipped default parameter set, validated."""
    return load_params(default_params_path())


def parse_value(text: str) -> Any:
    """Parse a ``--set key=value`` value with YAML rules (numbers, booleans, lists)."""
    return yaml.load(text, Loader=_Loader)


def apply_overrides(params: Mapping, overrides: Mapping[str, Any] | Iterable[str]) -> dict:
    """Return a validated copy with dotted-path overrides applied.

    ``overrides`` is a mapping ``{"contact.friction": 0.2}`` or strings ``"key=value"``.
    List entries are addressed by index: ``supports.0.stiffness``.
    """
    if not isinstance(overrides, Mapping):
        pairs = {}
        for item in overrides:
            key, sep, text = item.partition("=")
            if not sep:
                raise ParamError(item, _MISSING, "override must be written key=value")
            pairs[key.strip()] = parse_value(text)
        overrides = pairs
    p = copy.deepcopy(dict(params))
    for key, value in overrides.items():
        if _resolve(p, key) is _MISSING:
            raise ParamError(key, value, "unknown parameter path")
        _set(p, key, value)
    return validate(p)


def _resolve(d: Any, path: str) -> Any:
    cur = d
    for part in path.split("."):
        if isinstance(cur, list):
            try:
                cur = cur[int(part)]
            except (ValueError, IndexError):
                return _MISSING
        elif isinstance(cur, Mapping) and part in cur:
            cur = cur[part]
        else:
            return _MISSING
    return cur


def get_param(params: Mapping, path: str) -> Any:
    """Value at a dotted path (``supports.0.stiffness``); KeyError if absent."""
    v = _resolve(params, path)
    if v is _MISSING:
        raise KeyError(path)
    return v


def flatten(params: Mapping, prefix: str = "") -> dict[str, Any]:
    """All leaves as ``{dotted.path: value}`` (used for ROS parameters)."""
    out: dict[str, Any] = {}
    items = params.items() if isinstance(params, Mapping) else enumerate(params)
    for k, v in items:
        key = f"{prefix}{k}"
        if isinstance(v, (Mapping, list)) and not (isinstance(v, list) and v
                                                   and not isinstance(v[0], (Mapping, list))):
            out.update(flatten(v, key + "."))
        else:
            out[key] = v
    return out
