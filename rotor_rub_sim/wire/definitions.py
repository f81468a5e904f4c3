"""The full ``ros2msg`` definition text of a message type as rosbag2 embeds it in a bag
(:func:`message_definition`) and its RIHS01 type hash (:func:`type_hash`).

Built like rosbag2's LocalMessageDefinitionSource from the installed .msg files, with
rosbags' generated definition as the fallback where none are installed.
"""
from __future__ import annotations

import os
import re
import sys
from functools import lru_cache
from pathlib import Path

from rosbags.typesys import Stores, get_typestore


@lru_cache(maxsize=1)
def typestore():
    """The rosbags typestore of ROS 2 Jazzy (created once; messages.py uses it too)."""
    return get_typestore(Stores.ROS2_JAZZY)


# rosbag2 (LocalMessageDefinitionSource) finds dependencies with this regex on
# the raw .msg text; sorted (std::set), depth first, each type once.
_MSG_FIELD_TYPE_RE = re.compile(r"(?:^|\n)\s*([a-zA-Z0-9_/]+)(?:\[[^\]]*\])?\s+")
_PRIMITIVES = frozenset({"bool", "byte", "char", "float32", "float64", "int8", "uint8", "int16",
                         "uint16", "int32", "uint32", "int64", "uint64", "string"})
_DELIMITER = "=" * 80 + "\n"


def _share_dirs(package: str) -> list[Path]:
    """Candidate ``share/<package>`` directories: ament index, this venv, prefixes, /opt/ros."""
    dirs: list[Path] = []
    try:
        from ament_index_python.packages import get_package_share_directory
        dirs.append(Path(get_package_share_directory(package)))
    except (ImportError, LookupError, OSError, ValueError):
        pass
    prefixes = [sys.prefix] + os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep)
    prefixes.append("/opt/ros/jazzy")
    dirs.extend(Path(p) / "share" / package for p in prefixes if p)
    return dirs


def _split_type(msgtype: str) -> tuple[str, str, str]:
    """('pkg', 'msg', 'Type') from 'pkg/Type' or 'pkg/msg/Type'."""
    parts = msgtype.split("/")
    if len(parts) == 2:
        return parts[0], "msg", parts[1]
    if len(parts) == 3:
        return parts[0], parts[1], parts[2]
    raise ValueError(f"invalid message type {msgtype!r}")


@lru_cache(maxsize=128)
def _msg_text(msgtype: str) -> str:
    """Raw text of the installed .msg file of ``msgtype`` (FileNotFoundError if none)."""
    package, namespace, name = _split_type(msgtype)
    for share in _share_dirs(package):
        path = share / namespace / f"{name}.msg"
        if path.is_file():
            return path.read_text(encoding="utf-8")
    raise FileNotFoundError(f"no installed .msg for {msgtype}")


def _msg_dependencies(text: str, package: str) -> list[str]:
    """Sorted non-primitive field types of a .msg text, package-qualified."""
    deps = set()
    for match in _MSG_FIELD_TYPE_RE.finditer(text):
        name = match.group(1)
        if name in _PRIMITIVES:
            continue
        deps.add(name if "/" in name else f"{package}/{name}")
    return sorted(deps)


def _full_text_from_files(root: str) -> str:
    """rosbag2's concatenated ros2msg definition built from the installed .msg files."""
    seen: set[str] = set()

    def append(msgtype: str, depth: int) -> str:
        if depth <= 0:
            raise RecursionError(f"definition of {root} nests too deep")
        text = _msg_text(msgtype)
        result = text
        for dep in _msg_dependencies(text, _split_type(msgtype)[0]):
            if dep not in seen:
                seen.add(dep)
                result += "\n" + _DELIMITER + f"MSG: {dep}\n" + append(dep, depth - 1)
        return result

    return append(root, 50)


@lru_cache(maxsize=128)
def message_definition(msgtype: str) -> str:
    """Full ``ros2msg`` definition text of ``msgtype`` as ``ros2 bag record`` embeds it.

    Built like rosbag2's LocalMessageDefinitionSource from the installed
    ``share/<pkg>/msg/*.msg`` files (comments included). Without installed
    files it falls back to rosbags' generated definition (same types,
    no comments).
    """
    try:
        return _full_text_from_files(msgtype)
    except FileNotFoundError:
        return typestore().generate_msgdef(msgtype, ros_version=2)[0]


@lru_cache(maxsize=128)
def type_hash(msgtype: str) -> str:
    """RIHS01 type description hash of ``msgtype`` (as in Jazzy's metadata.yaml)."""
    return typestore().hash_rihs01(msgtype)
