"""Model parameters: load from YAML, validate, override by dotted path.

The schema (:data:`MODEL_SCHEMA`, rows of :class:`rotor_rub_sim.core.schema.Spec`)
mirrors ``table1.yaml`` (SI units). Validation fails on the first bad entry with a
:class:`ParamError` naming the key, the value and the allowed range, so a CLI can
print one line and exit 2, and a node can reject an update.

>>> p = table1_params()
>>> p["contact"]["restitution"]
0.8
>>> apply_overrides(p, {"contact.restitution": 2.0})
Traceback (most recent call last):
...
rotor_rub_sim.core.schema.ParamError: contact.restitution = 2.0: must be in (0, 1]
"""
from __future__ import annotations

import copy
import math
import re
from importlib import resources
from pathlib import Path
from typing import Any, Iterable, Mapping

import yaml

from .contact.registry import NAMES as LAW_NAMES
from .schema import REQUIRED, ParamError, Spec, find, validate_value
from .transducers import TRANSDUCER_CONTAINERS, TRANSDUCER_SCHEMA, check_transducers

__all__ = ["MODEL_SCHEMA", "CONTAINERS", "DISC_NAMES", "CONTACT_LAWS", "ParamError",
           "validate", "load_params", "default_params", "table1_params", "apply_overrides",
           "parse_value", "get_param", "flatten", "model_spec", "ros_name"]

_MISSING = REQUIRED   # what a path lookup returns for an absent key

DISC_NAMES = ("compressor", "turbine")
CONTACT_LAWS = LAW_NAMES   # core/contact/registry.py: one line per law
STATIONS = ("compressor", "support1", "support2", "turbine")
MISALIGNMENT_TYPES = ("parallel", "angular", "combined")
CRACK_MODELS = ("mayes", "gasch")
MAX_ELEMENT = 3 * 64 - 1   # the finest mesh a node accepts (64 elements per segment)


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


#: Highest running speed anything accepts (node, sweeps), rad/s. 2000 rad/s is 2.5x the
#: paper's highest speed (800 rad/s) and 3.6x the highest of the two forward critical
#: speeds the model resolves (table1: 431, 559; calibrated: 174, 507 rad/s, converged to
#: 0.01 % under mesh refinement). It stays below the third forward critical speed
#: (2614-3044 rad/s for the shipped sets), which moves by 5 % between 1 and 4 elements
#: per segment: above it the paper's 3-element mesh is not a valid model.
MAX_SPEED = 2000.0


def _positive(path: str, unit: str, high: float, doc: str, **kw) -> Spec:
    return Spec(path, "float", unit=unit, low=0.0, high=high, low_open=True, doc=doc, **kw)


def _non_negative(path: str, unit: str, high: float, doc: str, **kw) -> Spec:
    return Spec(path, "float", unit=unit, low=0.0, high=high, doc=doc, **kw)


# Every number has a finite range (issue 15): the upper bounds are generous for a
# laboratory rotor rig (steel to diamond, a disc of a tonne, supports up to rigid) and
# keep the integrator away from values that freeze it or overflow (a clearance of
# metres, an eccentricity that throws the disc through the casing).
def _fault(group: str, onset: float = 0.0) -> tuple[Spec, ...]:
    return (Spec(f"faults.{group}.enabled", "bool", False, doc=f"{group} fault present"),
            _non_negative(f"faults.{group}.onset_time", "s", 1e6,
                          "simulated time from which the fault acts", default=onset))


#: the faults (docs/faults.md): each group off by default, acting from its onset_time
_FAULT_SCHEMA: tuple[Spec, ...] = (
    *_fault("misalignment"),
    Spec("faults.misalignment.type", "str", "combined", choices=MISALIGNMENT_TYPES,
         doc="misalignment of the coupling halves"),
    Spec("faults.misalignment.element", "int", 1, low=0, high=MAX_ELEMENT,
         doc="shaft element of the coupling, from the compressor disc (< 3 x "
             "elements_per_segment)"),
    Spec("faults.misalignment.offset_x", "float", 2.0e-4, "m", -0.01, 0.01,
         doc="parallel offset of the coupling halves along x"),
    Spec("faults.misalignment.offset_y", "float", 2.0e-4, "m", -0.01, 0.01,
         doc="parallel offset of the coupling halves along y"),
    Spec("faults.misalignment.angle", "float", 0.0872664626, "rad", 0.0, math.pi / 2,
         high_open=True, doc="angular misalignment of the coupling halves"),
    _non_negative("faults.misalignment.radial_stiffness", "N/m", 1e10,
                  "radial stiffness of the flexible coupling", default=4.0e4),
    _non_negative("faults.misalignment.bending_stiffness", "N/m", 1e10,
                  "bending stiffness of the flexible coupling (ROSS's force form)",
                  default=3.8e4),
    *_fault("crack"),
    Spec("faults.crack.element", "int", 1, low=0, high=MAX_ELEMENT,
         doc="cracked shaft element, from the compressor disc (< 3 x elements_per_segment)"),
    Spec("faults.crack.depth_ratio", "float", 0.2, "1", 0.0, 0.5, low_open=True,
         doc="crack depth / shaft diameter"),
    Spec("faults.crack.model", "str", "mayes", choices=CRACK_MODELS,
         doc="breathing: mayes (cosine) or gasch (switching)"),
    Spec("faults.crack.poisson_ratio", "float", 0.3, "1", -1.0, 0.5, low_open=True,
         high_open=True, doc="Poisson ratio of the shaft (crack compliance)"),
    *_fault("cross_coupling"),
    Spec("faults.cross_coupling.station", "str", "support2", choices=STATIONS,
         doc="where k_xy = -k_yx acts"),
    Spec("faults.cross_coupling.stiffness", "float", 0.0, "N/m", -1e10, 1e10,
         doc="cross-coupled stiffness k_xy at zero speed"),
    Spec("faults.cross_coupling.speed_coefficient", "float", 0.0, "N s/m", -1e7, 1e7,
         doc="growth of k_xy per rad/s of running speed"),
    *_fault("unbalance_step", onset=1.0),
    Spec("faults.unbalance_step.disc", "str", "turbine", choices=DISC_NAMES,
         doc="disc whose unbalance steps"),
    _non_negative("faults.unbalance_step.eccentricity", "m", 0.01,
                  "that disc's eccentricity after the step", default=0.0),
    Spec("faults.unbalance_step.phase", "float", 0.0, "rad", -2 * math.pi, 2 * math.pi,
         doc="that disc's unbalance phase after the step (shaft frame)"),
)

#: every model parameter, in validation order; ``*``: a disc name or a list index
MODEL_SCHEMA: tuple[Spec, ...] = (
    _positive("shaft.youngs_modulus", "Pa", 1e12, "Young's modulus of the shaft"),
    _positive("shaft.density", "kg/m^3", 25_000.0, "density of the shaft"),
    _positive("shaft.outer_radius", "m", 0.5, "outer radius of the shaft"),
    _non_negative("shaft.inner_radius", "m", 0.5,
                  "bore radius of the shaft (< outer_radius, 0: solid)"),
    Spec("unbalance_phase_difference", "float", unit="rad", low=-2 * math.pi, high=2 * math.pi,
         doc="turbine unbalance phase relative to the compressor's"),
    Spec("contact.law", "str", choices=CONTACT_LAWS, doc="contact law"),
    Spec("contact.restitution", "float", unit="1", low=0.0, high=1.0, low_open=True,
         doc="coefficient of restitution"),
    _non_negative("contact.friction", "1", 2.0, "Coulomb friction coefficient"),
    _positive("contact.coating.youngs_modulus", "Pa", 1e12, "Young's modulus of the coatings"),
    Spec("contact.coating.poisson_ratio", "float", unit="1", low=-1.0, high=0.5, low_open=True,
         high_open=True, doc="Poisson ratio of the coatings"),
    # Guards the paper leaves open (documented in README "Physics"):
    _positive("contact.impact_velocity_floor", "m/s", 1.0,
              "impact velocities below this are raised to it (grazing contacts)", default=1.0e-4),
    _positive("contact.friction_regularisation", "m/s", 1.0,
              "Coulomb friction is linear below this sliding speed", default=1.0e-6),
    _positive("contact.linear_stiffness", "N/m", 1e10, "stiffness of the piecewise_linear law",
              default=2.0e6),
    Spec("shaft.segment_lengths", "floats", unit="m", low=0.0, high=5.0, low_open=True, length=3,
         doc="overhang, bearing span, overhang from the compressor disc (3 lengths > 0)"),
    _positive("discs.*.mass", "kg", 1000.0, "disc mass"),
    _positive("discs.*.diametral_inertia", "kg m^2", 100.0, "disc diametral moment of inertia"),
    _positive("discs.*.polar_inertia", "kg m^2", 100.0, "disc polar moment of inertia"),
    _positive("discs.*.radius", "m", 2.0, "disc radius (contact curvature and friction lever)"),
    _non_negative("discs.*.eccentricity", "m", 0.01, "unbalance eccentricity"),
    _positive("supports.*.stiffness", "N/m", 1e10, "isotropic support stiffness"),
    _non_negative("supports.*.damping", "N s/m", 1e6, "isotropic support damping"),
    Spec("contact.convex_points.*.disc", "str", choices=DISC_NAMES,
         doc="disc the convex point faces"),
    _positive("contact.convex_points.*.curvature_radius", "m", 1.0,
              "convex point curvature radius"),
    _positive("contact.convex_points.*.clearance", "m", 0.01,
              "radial clearance to the disc (fault injection)"),
    Spec("contact.convex_points.*.enabled", "bool", True,
         doc="convex point present (fault injection)"),
    Spec("speed_range", "floats", unit="rad/s", low=0.0, high=MAX_SPEED, length=2,
         doc="[min, max] speed of sweeps"),
    *_FAULT_SCHEMA,
    *TRANSDUCER_SCHEMA,   # what the probes read (core/transducers.py), all off by default
)

#: what a ``*`` in MODEL_SCHEMA stands for: a mapping with these keys, or a list this long
CONTAINERS: dict[str, tuple[str, ...] | int] = {
    "discs": DISC_NAMES, "supports": 2, "contact.convex_points": 2, **TRANSDUCER_CONTAINERS}


def model_spec(path: str) -> Spec:
    """The schema row of a concrete model parameter path (``supports.0.stiffness``)."""
    spec = find(MODEL_SCHEMA, path)
    if spec is None:
        raise KeyError(f"model parameter {path!r} has no row in core.params.MODEL_SCHEMA")
    return spec


# ---- validation -------------------------------------------------------------------------
def _items(container: Any, key: str, create: bool = False) -> Iterable[tuple[Any, Any]]:
    """(name, item) of a ``*`` container at ``key``, after checking its shape; with
    ``create`` (rows with defaults) a missing named container or item starts empty."""
    shape = CONTAINERS[key]
    if isinstance(shape, int):
        if container is REQUIRED:
            raise ParamError(key, REQUIRED, f"required: a list of {shape}")
        if not isinstance(container, list) or len(container) != shape:
            raise ParamError(key, container, f"must be a list of {shape} entries")
        named = enumerate(container)
    else:
        if not isinstance(container, dict):
            raise ParamError(key, container, f"must be a mapping with {shape}")
        if create:
            for name in shape:
                container.setdefault(name, {})
        named = ((name, container.get(name, REQUIRED)) for name in shape)
    for name, item in named:
        if not isinstance(item, dict):
            raise ParamError(f"{key}.{name}", item, "must be a mapping")
        yield name, item


def _containers(tree: dict, parts: list[str], create: bool, done: str = ""):
    """(concrete parent path, parent mapping) of every leaf a schema path names."""
    head, rest = parts[0], parts[1:]
    key = f"{done}.{head}" if done else head
    if not rest:
        yield done, tree
        return
    if rest[0] == "*":
        if create and head not in tree:
            tree[head] = {}
        for name, item in _items(tree.get(head, REQUIRED), key, create):
            yield from _containers(item, rest[1:], create, f"{key}.{name}")
        return
    child = tree.get(head, REQUIRED)
    if child is REQUIRED:
        if not create:
            raise ParamError(f"{key}.{'.'.join(rest)}", REQUIRED, "required")
        child = tree[head] = {}
    if not isinstance(child, dict):
        raise ParamError(key, child, "must be a mapping")
    yield from _containers(child, rest, create, key)


def validate(params: Mapping) -> dict:
    """Return a validated deep copy of ``params`` with defaults filled in.

    Raises :class:`ParamError` on the first problem found.
    """
    p = copy.deepcopy(dict(params))
    for spec in MODEL_SCHEMA:
        for parent, container in _containers(p, spec.path.split("."),
                                             spec.default is not REQUIRED):
            name = spec.name
            key = f"{parent}.{name}" if parent else name
            container[name] = validate_value(spec, container.get(name, REQUIRED), key)
    shaft = p["shaft"]
    if shaft["inner_radius"] >= shaft["outer_radius"]:
        raise ParamError("shaft.inner_radius", shaft["inner_radius"],
                         f"must be < shaft.outer_radius ({shaft['outer_radius']})")
    check_transducers(p["transducers"])
    return p


def validate_section(name: str, section: Mapping) -> dict:
    """A validated copy of one optional section (every row of it has a default), e.g.
    ``validate_section("transducers", {})``: the section's defaults."""
    p = {name: copy.deepcopy(dict(section))}
    for spec in MODEL_SCHEMA:
        if spec.path.split(".")[0] != name:
            continue
        for parent, container in _containers(p, spec.path.split("."), True):
            container[spec.name] = validate_value(spec, container.get(spec.name, REQUIRED),
                                                  f"{parent}.{spec.name}")
    if name == "transducers":
        check_transducers(p[name])
    return p[name]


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


def unknown_keys(data: Any, known: Iterable[str], prefix: str = "") -> list[str]:
    """Dotted paths in ``data`` (nested mappings / lists) that no pattern of ``known``
    matches or leads to; ``*`` in a pattern stands for one mapping key or list index
    (the schema's path syntax)."""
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


def known_paths() -> list[str]:
    """Dotted paths a parameter file may hold: the rows of MODEL_SCHEMA."""
    return [spec.path for spec in MODEL_SCHEMA]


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


DEFAULT_FILE = "calibrated.yaml"   # the package default (data/): the second calibration pass (docs/calibration.md)
FIRST_PASS_FILE = "calibrated_first_pass.yaml"   # the default before it; the diagnosis was tuned on it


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


def first_pass_params() -> dict:
    """The first calibration pass's set (``data/calibrated_first_pass.yaml``), validated:
    the default until the second pass, and the diagnosis's main tuning rotor."""
    return load_params(data_path(FIRST_PASS_FILE))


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



#: list-of-mappings path -> item name stem (index i is written f"{stem}{i + 1}")
_LIST_ITEMS = {"supports": "support", "contact.convex_points": "point"}


def ros_name(path: str) -> str:
    """ROS parameter name of a core dotted path: list indices as 1-based item names.

    rcl's ``-p name:=value`` rule parser refuses numeric tokens ("Expecting token or
    wildcard"), and ``support1`` / ``point1`` match the contract's names.

    >>> ros_name("supports.0.damping"), ros_name("contact.convex_points.1.enabled")
    ('supports.support1.damping', 'contact.convex_points.point2.enabled')
    """
    parts = path.split(".")
    out = []
    for i, part in enumerate(parts):
        if part.isdigit():
            stem = _LIST_ITEMS.get(".".join(parts[:i]), "item")
            part = f"{stem}{int(part) + 1}"
        out.append(part)
    return ".".join(out)
