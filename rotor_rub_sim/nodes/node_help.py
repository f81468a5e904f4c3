"""``--help`` of the node executables, from the parameter tables the nodes declare.

``rotor_sim --help`` (or ``ros2 run rotor_rub_sim rotor_sim --help``) prints the usage,
every ROS parameter with its default, unit and meaning, and examples, then exits 0
before ``rclpy.init``: no node, no DDS participant, no file.
"""
from __future__ import annotations

import enum
import sys
import textwrap
from dataclasses import dataclass

HELP_FLAGS = ("-h", "--help")


@dataclass(frozen=True)
class ParamRow:
    """One ROS parameter as the help lists it."""

    name: str
    default: object
    unit: str = ""
    description: str = ""
    allowed: str = ""          # range or choices, '' if none


def wants_help(argv: list[str] | None) -> bool:
    """True if -h/--help is among the executable's own arguments (before --ros-args:
    after it the arguments belong to rcl)."""
    args = list(sys.argv[1:] if argv is None else argv[1:])
    if "--ros-args" in args:
        args = args[:args.index("--ros-args")]
    return any(a in HELP_FLAGS for a in args)


def _default_text(value) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return repr(value)
    if isinstance(value, float):   # with a decimal point: ROS parameters are typed
        text = f"{value:g}"
        if float(text) != value:   # 6 digits would change the value (0.0872664626)
            text = repr(value)
        return text if any(c in text for c in ".ein") else text + ".0"
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_default_text(v) for v in value) + "]"
    if value is None:
        return "unset"
    return str(value)


def table_rows(parameters) -> list[ParamRow]:
    """Help rows of a node's ``{name: (default, unit, description)}`` table (the recorder's
    and replay's); a ``Parameter.Type`` default (a typed empty array) is listed as none."""
    return [ParamRow(name, None if isinstance(default, enum.Enum) else default, unit, text)
            for name, (default, unit, text) in parameters.items()]


def help_text(executable: str, summary: str, rows: list[ParamRow], examples: list[str],
              notes: str = "") -> str:
    width = max(len(r.name) for r in rows)
    lines = [f"usage: {executable} [-h] [--ros-args [-p NAME:=VALUE ...] "
             "[--params-file FILE] [-r FROM:=TO ...]]", "",
             textwrap.fill(summary, 88), "", "ROS parameters (name, default, unit, meaning):"]
    for r in rows:
        unit = f" [{r.unit}]" if r.unit and r.unit != "1" else ""
        allowed = f"; {r.allowed}" if r.allowed else ""
        head = f"  {r.name:<{width}}  {_default_text(r.default)}{unit}"
        lines.append(head)
        lines.extend(textwrap.wrap(f"{r.description}{allowed}", 84,
                                   initial_indent="      ", subsequent_indent="      "))
    if notes:
        lines += ["", textwrap.fill(notes, 88)]
    lines += ["", "examples:"] + [f"  {e}" for e in examples]
    lines += ["", "Write floats with a decimal point (-p speed:=300.0): ROS parameters are "
              "typed.", "SIGINT / SIGTERM (Ctrl-C, ros2 launch) end the node with exit code 0."]
    return "\n".join(lines) + "\n"


def print_help_if_asked(argv, executable: str, summary: str, rows, examples,
                        notes: str = "") -> bool:
    """Print the help and return True if asked for (the caller then returns 0)."""
    if not wants_help(argv):
        return False
    sys.stdout.write(help_text(executable, summary, list(rows), examples, notes))
    return True
