"""The one way the nodes declare ROS parameters: from schema rows (``core.schema.Spec``).

A row gives the descriptor (description with the unit, read-only unless the row is
``runtime``, a FloatingPointRange / IntegerRange from its bounds, the allowed
choices as ``additional_constraints``) and the check of a value. rclpy enforces
types, read-only and closed ranges; :func:`rejection` adds what a closed
FloatingPointRange cannot say (open bounds, choices, lengths) with the schema's
one-line ParamError text.
"""
from __future__ import annotations

import math
from typing import Any, Iterable

from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor
from rclpy.exceptions import InvalidParameterValueException
from rclpy.parameter import Parameter

from ..core.schema import ParamError, Spec, validate_value


def descriptor(spec: Spec) -> ParameterDescriptor:
    """The ROS descriptor of a schema row."""
    unit = f" [{spec.unit}]" if spec.unit else ""
    d = ParameterDescriptor(description=spec.doc + unit, read_only=not spec.runtime)
    if spec.kind == "float" and spec.bounded:
        d.floating_point_range = [FloatingPointRange(
            from_value=-math.inf if spec.low is None else float(spec.low),
            to_value=math.inf if spec.high is None else float(spec.high), step=0.0)]
        d.additional_constraints = f"in {spec.range_text()}"
    elif spec.kind == "int" and spec.bounded:
        d.integer_range = [IntegerRange(from_value=int(spec.low), to_value=int(spec.high),
                                        step=1)]
        d.additional_constraints = f"in {spec.range_text()}"
    elif spec.choices:
        d.additional_constraints = "one of " + ", ".join(map(repr, spec.choices))
    return d


def value_of(param: Parameter) -> Any:
    """A ROS parameter's value as the schema expects it (arrays as lists of float)."""
    if param.type_ == Parameter.Type.DOUBLE_ARRAY:
        return [float(v) for v in param.value]
    return param.value


def declare(node, rows: Iterable[tuple[str, Spec, Any]]) -> dict[str, Any]:
    """Declare ``(ROS name, row, default)`` for every row; return {name: start value}.

    A start value the schema refuses (rclpy let it through: an open bound, a choice)
    raises the row's ParamError, named by the ROS name.
    """
    values = {}
    for name, spec, default in rows:
        try:
            param = node.declare_parameter(name, default, descriptor(spec))
        except InvalidParameterValueException:
            # rclpy's range text ("out of range Min: 0.0, Max: ...") -> the schema's line
            override = getattr(node, "_parameter_overrides", {}).get(name)
            if override is not None:
                validate_value(spec, value_of(override), name)
            raise
        values[name] = validate_value(spec, value_of(param), name)
    return values


def rejection(specs: dict[str, Spec], parameters: Iterable[Parameter]) -> str | None:
    """The ParamError text of the first of ``parameters`` its row refuses, else None
    (names without a row in ``specs`` are left to the caller)."""
    for param in parameters:
        spec = specs.get(param.name)
        if spec is None:
            continue
        try:
            validate_value(spec, value_of(param), param.name)
        except ParamError as exc:
            return str(exc)
    return None
