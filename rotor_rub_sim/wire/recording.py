"""What the live recorder, the replay node and direct recording share (no rclpy).

* :func:`header_stamp_ns`: the ``header.stamp`` (or ``clock``) of a serialized
  message read straight from its CDR bytes, without deserializing it: every
  contract type starts with a ``std_msgs/Header`` or a ``builtin_interfaces/Time``,
  whose ``sec`` (int32) and ``nanosec`` (uint32) are the first 8 payload bytes
  after the 4-byte encapsulation header.
* :func:`default_bag_path`: ``bags/rotor_<UTC date>_<time>`` (never an existing one).
* :func:`message_class`: the rclpy message class of ``pkg/msg/Type`` (imports the
  generated ROS package, so call it from nodes only).

Stamp policy of every bag this project writes (documented in docs/recording.md):
the MCAP ``log_time`` (= ``publish_time``) of a message is its header stamp,
i.e. **simulated time**, not the wall-clock receive time rosbag2 would store.
So a bag recorded live equals the bag written directly from the core, message
for message and stamp for stamp, and replay paces by simulated time. Bytes:
what DDS delivers to a raw subscription is the published CDR padded with zeros
to a multiple of 4 bytes (:func:`dds_padded`); direct recording stores the same
padded bytes, so the two bags are byte-identical.
"""
from __future__ import annotations

import importlib
import struct
from datetime import datetime, timezone
from functools import lru_cache
from pathlib import Path

from rotor_rub_sim.wire.cdr import NS_PER_S

_TIME = "builtin_interfaces/msg/Time"
_HEADER = "std_msgs/msg/Header"
STAMP_SOURCES = ("header", "receive")


@lru_cache(maxsize=256)
def has_leading_stamp(msgtype: str) -> bool:
    """True if the first field of ``msgtype`` is a Header or a Time (stamp at payload offset 0)."""
    from rotor_rub_sim.wire.messages import typestore

    try:
        fields = typestore().fielddefs[msgtype][1]
    except KeyError:
        return False
    if not fields:
        return False
    _, (_, sub) = fields[0]
    return sub in (_TIME, _HEADER)


def header_stamp_ns(data: bytes | memoryview, msgtype: str | None = None) -> int | None:
    """Header stamp (ns) of CDR ``data``; None if ``msgtype`` has no leading stamp.

    ``msgtype=None`` assumes a leading stamp (true for the whole contract).
    Handles both CDR endiannesses (encapsulation byte 1: 1 = little-endian).
    """
    if msgtype is not None and not has_leading_stamp(msgtype):
        return None
    if len(data) < 12:
        return None
    order = "<" if data[1] & 1 else ">"
    sec, nanosec = struct.unpack_from(order + "iI", data, 4)
    return sec * NS_PER_S + nanosec


def dds_padded(data: bytes) -> bytes:
    """``data`` with the zero padding DDS adds: RTPS carries a serialized payload in a
    multiple of 4 bytes, and a raw subscription (``ros2 bag record``, ``rotor_recorder``)
    receives it padded. Decoders ignore the padding (it is at most 3 bytes)."""
    pad = -len(data) % 4
    return data + b"\x00" * pad if pad else data


def restamp(data: bytes, stamp_ns: int) -> bytes:
    """Copy of little/big-endian CDR ``data`` with its leading stamp set to ``stamp_ns``."""
    order = "<" if data[1] & 1 else ">"
    out = bytearray(data)
    struct.pack_into(order + "iI", out, 4, *divmod(int(stamp_ns), NS_PER_S))
    return bytes(out)


def default_bag_path(root: str | Path = "bags", prefix: str = "rotor",
                     when: datetime | None = None) -> Path:
    """``<root>/<prefix>_<YYYYmmdd>_<HHMMSS>`` in UTC; ``_1``, ``_2``... if it exists."""
    when = when or datetime.now(timezone.utc)
    base = Path(root) / f"{prefix}_{when:%Y%m%d_%H%M%S}"
    path, i = base, 0
    while path.exists():
        i += 1
        path = base.with_name(f"{base.name}_{i}")
    return path


def with_tf_static(topics) -> tuple[list, dict]:
    """(topics + the contract's ``tf_static``, ``{"tf_static": TFMessage}``) for a
    BagWriter: every bag carries the static transform world -> rotor (written into each
    file before its first message), whether or not tf2_msgs is installed."""
    from rotor_rub_sim.wire.contract import load_contract
    from rotor_rub_sim.wire.messages import encode_tf_static
    tf = load_contract()["tf_static"]
    names = {getattr(t, "name", t) for t in topics}
    out = list(topics) if tf.name in names or tf.key in names else list(topics) + [tf]
    return out, {tf.key: dds_padded(encode_tf_static())}


def message_class(msgtype: str):
    """The generated Python class of ``pkg/msg/Type`` (ImportError/AttributeError if absent)."""
    package, namespace, name = msgtype.split("/")
    return getattr(importlib.import_module(f"{package}.{namespace}"), name)


__all__ = ["STAMP_SOURCES", "dds_padded", "default_bag_path", "has_leading_stamp",
           "header_stamp_ns",
           "message_class", "restamp", "with_tf_static"]
