"""Contract messages <-> CDR bytes, without rclpy.

Serialization goes through the rosbags typestore for ROS 2 Jazzy
(``Stores.ROS2_JAZZY``), except for the per-block messages the simulator sends
~900 times a second: those use fixed-layout templates (:mod:`.cdr`, one
``struct.pack`` per message), checked byte for byte against rosbags in
test/test_messages.py. The bytes are exactly what
``rclpy.serialization.serialize_message`` produces for the equivalent rclpy
message (4-byte CDR little-endian encapsulation header + payload; verified in
test/test_messages.py), so a node can hand them to ``Publisher.publish(bytes)``
and a bag writer can store them unchanged.

Units: stamps are integer nanoseconds of simulated time (``stamp_ns``);
everything else SI as in the contract (m, N, rad, rad/s, rad/s^2).

PointCloud2 blocks (``encode_block``/``decode_block``): one point per sample,
``height = 1``, ``width = n``, every field FLOAT64 (count 1) packed in the
contract's order, ``point_step = 8 * nfields``, little-endian, ``is_dense``.
The data field is the row-major ``(n, nfields)`` float64 array's bytes.

The full ``ros2msg`` definition text of a type as rosbag2 embeds it in a bag
(:func:`message_definition`) and its RIHS01 hash (:func:`type_hash`) live in
:mod:`.definitions` and are re-exported here.
"""

from __future__ import annotations

import json
import math
from functools import lru_cache
from typing import Iterable, Mapping, Sequence

import numpy as np

from rotor_rub_sim.wire.contract import Topic, load_contract
from rotor_rub_sim.wire import cdr
from rotor_rub_sim.wire.cdr import NS_PER_S
from rotor_rub_sim.wire.definitions import message_definition, type_hash, typestore  # noqa: F401

POINTCLOUD2 = "sensor_msgs/msg/PointCloud2"
TIME_REFERENCE = "sensor_msgs/msg/TimeReference"
JOINT_STATE = "sensor_msgs/msg/JointState"
POINT_STAMPED = "geometry_msgs/msg/PointStamped"
WRENCH_STAMPED = "geometry_msgs/msg/WrenchStamped"
CLOCK = "rosgraph_msgs/msg/Clock"
DIAGNOSTIC_ARRAY = "diagnostic_msgs/msg/DiagnosticArray"

FLOAT64 = 8  # sensor_msgs/msg/PointField.FLOAT64
TAU = 2.0 * math.pi
DIAGNOSTIC_LEVELS = {"OK": 0, "WARN": 1, "ERROR": 2, "STALE": 3}

# --------------------------------------------------------------------------- typestore


def _cls(msgtype: str):
    return typestore().types[msgtype]


def serialize(msg, msgtype: str) -> bytes:
    """CDR bytes (little-endian) of a rosbags message object."""
    return bytes(typestore().serialize_cdr(msg, msgtype))


def deserialize(data: bytes | memoryview, msgtype: str):
    """rosbags message object from CDR bytes."""
    return typestore().deserialize_cdr(data, msgtype)


def _msgtype(key_or_type: str) -> str:
    """Message type for a contract key, a ROS topic name or a type name."""
    if "/msg/" in key_or_type:
        return key_or_type
    return load_contract().resolve(key_or_type).type


def decode(key_or_type: str, data: bytes | memoryview):
    """Any contract message as a rosbags object (key, topic name or type)."""
    return deserialize(data, _msgtype(key_or_type))


# --------------------------------------------------------------------------- stamps


def seconds_to_ns(t: float) -> int:
    """Simulated time in s -> integer ns (rounded to the nearest ns)."""
    return int(round(float(t) * NS_PER_S))


def _time(stamp_ns: int):
    """builtin_interfaces/Time from ns (nanosec in [0, 1e9), sec may be negative)."""
    sec, nanosec = divmod(int(stamp_ns), NS_PER_S)
    return _cls("builtin_interfaces/msg/Time")(sec=sec, nanosec=nanosec)


def time_to_ns(stamp) -> int:
    """ns from a builtin_interfaces/Time-like object (``sec``, ``nanosec``)."""
    return int(stamp.sec) * NS_PER_S + int(stamp.nanosec)


def _sec_nanosec(stamp_ns: int) -> tuple[int, int]:
    return divmod(int(stamp_ns), NS_PER_S)


def _frame(frame_id: str | None) -> str:
    return load_contract().frame_id if frame_id is None else frame_id


def _header(stamp_ns: int, frame_id: str | None):
    if frame_id is None:
        frame_id = load_contract().frame_id
    return _cls("std_msgs/msg/Header")(stamp=_time(stamp_ns), frame_id=frame_id)


# --------------------------------------------------------------------------- PointCloud2 blocks


def _block_topic(topic_key: str | Topic) -> Topic:
    topic = topic_key if isinstance(topic_key, Topic) else load_contract().resolve(topic_key)
    if not topic.is_pointcloud:
        raise ValueError(f"{topic.key} is {topic.type}, not a PointCloud2 block topic")
    return topic


def pack_columns(names: Sequence[str], columns) -> np.ndarray:
    """Row-major (n, nfields) little-endian float64 array from columns.

    Args:
        names: field names in packing order.
        columns: mapping name -> 1-D array (length n, same for all; exactly
            the names, no more, no less) or an (n, nfields) array already in
            packing order.
    """
    if isinstance(columns, np.ndarray):
        packed = np.ascontiguousarray(columns, dtype="<f8")
        if packed.ndim != 2 or packed.shape[1] != len(names):
            raise ValueError(f"array shape {columns.shape} does not fit {len(names)} fields")
        return packed
    missing = [n for n in names if n not in columns]
    extra = [n for n in columns if n not in names]
    if missing or extra:
        raise ValueError(f"columns mismatch: missing {missing}, unexpected {extra}")
    first = np.asarray(columns[names[0]])
    packed = np.empty((first.shape[0], len(names)), dtype="<f8")
    for i, name in enumerate(names):
        col = np.asarray(columns[name], dtype=np.float64)
        if col.shape != (packed.shape[0],):
            raise ValueError(f"column {name!r} has shape {col.shape}, "
                             f"expected ({packed.shape[0]},)")
        packed[:, i] = col
    return packed


def encode_block(
    topic_key: str | Topic,
    stamp_ns: int,
    columns,
    frame_id: str | None = None,
    dense: bool = True,
) -> bytes:
    """PointCloud2 CDR bytes of one sample block of a contract block topic.

    Args:
        topic_key: contract key (``probes``), ROS name, or a Topic.
        stamp_ns: header stamp in ns (contract: time of the block's first sample).
        columns: mapping field -> 1-D array (units per contract), or an
            (n, nfields) array in contract field order.
        frame_id: header frame; default the contract's ``frame_id``.
        dense: ``is_dense``; False when a sample may be NaN (a probe dropout).
    """
    topic = _block_topic(topic_key)
    names = topic.field_names
    packed = pack_columns(names, columns)
    n, step = packed.shape[0], 8 * len(names)
    sec, nanosec = _sec_nanosec(stamp_ns)
    head = _block_template(_frame(frame_id), names)
    return b"".join((head(sec, nanosec, n, step * n, step * n), packed.tobytes(),
                     b"\x01" if dense else b"\x00"))


@lru_cache(maxsize=64)
def _block_template(frame_id: str, names: tuple[str, ...]):
    """PointCloud2 up to its data: slots sec, nanosec, width, row_step, data length;
    the data bytes and is_dense (uint8 1, no padding) follow."""
    lay = cdr.Layout()
    cdr.header(lay, frame_id)
    lay.const("I", 1)             # height
    lay.value("I")                # width
    lay.const("I", len(names))    # fields
    for i, name in enumerate(names):
        lay.string(name)
        lay.const("I", 8 * i)     # offset
        lay.const("B", FLOAT64)   # datatype
        lay.const("I", 1)         # count
    lay.const("?", False)         # is_bigendian
    lay.const("I", 8 * len(names))   # point_step
    lay.value("I")                # row_step
    lay.value("I")                # data: length, then the bytes
    return lay.compile()


_POINTFIELD_DTYPES = {1: "i1", 2: "u1", 3: "i2", 4: "u2", 5: "i4", 6: "u4", 7: "f4", 8: "f8"}


def _points_dtype(msg) -> np.dtype:
    """Structured numpy dtype of one point of a decoded PointCloud2."""
    order = ">" if msg.is_bigendian else "<"
    names, formats, offsets = [], [], []
    for f in msg.fields:
        base = order + _POINTFIELD_DTYPES[f.datatype]
        names.append(f.name)
        formats.append(base if f.count == 1 else (base, (f.count,)))
        offsets.append(f.offset)
    return np.dtype({"names": names, "formats": formats, "offsets": offsets,
                     "itemsize": msg.point_step})


def decode_block(topic_key_or_type: str | Topic, data: bytes | memoryview):
    """Decode PointCloud2 CDR bytes into (stamp_ns, {field: 1-D array}).

    With a contract key / name / Topic the field names and order are checked
    against the contract (ValueError on mismatch); with the type name
    ``sensor_msgs/msg/PointCloud2`` any layout is decoded. Arrays are
    native-endian copies of length height*width.
    """
    expected = None
    if isinstance(topic_key_or_type, Topic) or topic_key_or_type != POINTCLOUD2:
        expected = _block_topic(topic_key_or_type).field_names
    msg = deserialize(data, POINTCLOUD2)
    names = tuple(f.name for f in msg.fields)
    if expected is not None and names != expected:
        raise ValueError(f"fields {names} do not match the contract {expected}")
    n = int(msg.height) * int(msg.width)
    points = np.frombuffer(msg.data, dtype=_points_dtype(msg), count=n)
    columns = {name: points[name].astype(points[name].dtype.newbyteorder("=")) for name in names}
    return time_to_ns(msg.header.stamp), columns


# --------------------------------------------------------------------------- other contract types


def encode_keyphasor(stamp_ns: int, source: str = "keyphasor",
                     frame_id: str | None = None) -> bytes:
    """TimeReference: once-per-revolution mark; header.stamp = time_ref = mark time (ns)."""
    sec, nanosec = _sec_nanosec(stamp_ns)
    return _keyphasor_template(_frame(frame_id), source)(sec, nanosec, sec, nanosec)


@lru_cache(maxsize=8)
def _keyphasor_template(frame_id: str, source: str):
    lay = cdr.Layout()
    cdr.header(lay, frame_id)
    lay.value("i")   # time_ref
    lay.value("I")
    lay.string(source)
    return lay.compile()


def wrap_angle(angle: float) -> float:
    """Angle in rad wrapped to [0, 2pi)."""
    wrapped = float(angle) % TAU
    return 0.0 if wrapped >= TAU else wrapped


def encode_speed(
    stamp_ns: int,
    angle: float,
    speed: float,
    acceleration: float,
    name: str = "shaft",
    frame_id: str | None = None,
) -> bytes:
    """JointState of the shaft: position angle [rad, wrapped to [0, 2pi)],
    velocity speed [rad/s], effort angular acceleration [rad/s^2]."""
    sec, nanosec = _sec_nanosec(stamp_ns)
    return _speed_template(_frame(frame_id), name)(
        sec, nanosec, wrap_angle(angle), float(speed), float(acceleration))


@lru_cache(maxsize=8)
def _speed_template(frame_id: str, name: str):
    lay = cdr.Layout()
    cdr.header(lay, frame_id)
    lay.const("I", 1)     # name: one string
    lay.string(name)
    for _ in range(3):    # position, velocity, effort: one double each
        lay.const("I", 1)
        lay.value("d")
    return lay.compile()


def encode_orbit(stamp_ns: int, x: float, y: float, z: float = 0.0,
                 frame_id: str | None = None) -> bytes:
    """PointStamped: disc centre x, y [m] and its axial position z [m]."""
    sec, nanosec = _sec_nanosec(stamp_ns)
    return _stamped_doubles_template(_frame(frame_id), 3)(sec, nanosec, float(x), float(y),
                                                          float(z))


@lru_cache(maxsize=8)
def _stamped_doubles_template(frame_id: str, count: int):
    """Header then ``count`` doubles: PointStamped (3), WrenchStamped (6)."""
    lay = cdr.Layout()
    cdr.header(lay, frame_id)
    for _ in range(count):
        lay.value("d")
    return lay.compile()


def encode_wrench(stamp_ns: int, force: Sequence[float], torque: Sequence[float] = (0.0, 0.0, 0.0),
                  frame_id: str | None = None) -> bytes:
    """WrenchStamped: force (fx, fy, fz) [N] and torque (tx, ty, tz) [N m]."""
    fx, fy, fz = (float(v) for v in force)
    tx, ty, tz = (float(v) for v in torque)
    sec, nanosec = _sec_nanosec(stamp_ns)
    return _stamped_doubles_template(_frame(frame_id), 6)(sec, nanosec, fx, fy, fz, tx, ty, tz)


def encode_clock(stamp_ns: int) -> bytes:
    """rosgraph_msgs/Clock at ``stamp_ns``."""
    return _CLOCK(*_sec_nanosec(stamp_ns))


def _clock_template():
    lay = cdr.Layout()
    lay.value("i")
    lay.value("I")
    return lay.compile()


_CLOCK = _clock_template()


def _level(level) -> int:
    """Diagnostic level from 0..3 or 'OK'/'WARN'/'ERROR'/'STALE'."""
    if isinstance(level, str):
        return DIAGNOSTIC_LEVELS[level.upper()]
    if isinstance(level, (bytes, bytearray)):
        level = level[0]
    value = int(level)
    if value not in DIAGNOSTIC_LEVELS.values():
        raise ValueError(f"diagnostic level {level!r} not in 0..3")
    return value


def _status(entry: Mapping):
    """DiagnosticStatus from {name, hardware_id, level, message, values: dict}."""
    key_value = _cls("diagnostic_msgs/msg/KeyValue")
    values = [key_value(key=str(k), value=str(v)) for k, v in entry.get("values", {}).items()]
    return _cls("diagnostic_msgs/msg/DiagnosticStatus")(
        level=_level(entry.get("level", 0)), name=str(entry.get("name", "")),
        message=str(entry.get("message", "")), hardware_id=str(entry.get("hardware_id", "")),
        values=values)


def encode_diagnostics(stamp_ns: int, statuses: Iterable[Mapping],
                       frame_id: str | None = None) -> bytes:
    """DiagnosticArray from dicts {name, hardware_id, level, message, values: {key: value}}.

    Values are converted with ``str()``; level is 0..3 or its name.
    """
    msg = _cls(DIAGNOSTIC_ARRAY)(header=_header(stamp_ns, frame_id),
                                 status=[_status(s) for s in statuses])
    return serialize(msg, DIAGNOSTIC_ARRAY)


# Ground truth (/rotor/truth/faults): one DiagnosticStatus per active fault, name = kind,
# hardware_id = location, values = kind, location, onset_time and the parameters (JSON
# text; strings as they are). DiagnosticArray rather than std_msgs/String + JSON: it
# carries a header (the stamp every bag's log time comes from, wire.recording) and
# Foxglove, rqt and ros2 topic echo show its key values without a decoder.
FAULTS_HARDWARE_PREFIX = "truth"


def _label_text(value) -> str:
    return value if isinstance(value, str) else json.dumps(value)


def encode_faults(stamp_ns: int, labels: Iterable[Mapping], frame_id: str | None = None) -> bytes:
    """DiagnosticArray of ground-truth labels ``{kind, location, parameters, onset_time}``."""
    statuses = []
    for f in labels:
        params = dict(f.get("parameters", {}))
        values = {"kind": f["kind"], "location": f["location"],
                  "onset_time": repr(float(f["onset_time"]))}
        values.update({k: _label_text(v) for k, v in params.items()})
        summary = ", ".join(f"{k} {_label_text(v)}" for k, v in params.items())
        statuses.append({"name": f["kind"], "hardware_id": f["location"], "level": 0,
                         "message": f"{f['kind']} at {f['location']} since "
                                    f"{float(f['onset_time']):.4f} s: {summary}",
                         "values": values})
    return encode_diagnostics(stamp_ns, statuses, frame_id)


def decode_faults(data: bytes | memoryview) -> tuple[int, list[dict]]:
    """(stamp_ns, labels) from a /rotor/truth/faults message (inverse of encode_faults)."""
    msg = deserialize(data, DIAGNOSTIC_ARRAY)
    labels = []
    for st in msg.status:
        values = {kv.key: kv.value for kv in st.values}
        kind, location = values.pop("kind"), values.pop("location")
        onset = float(values.pop("onset_time"))
        params = {}
        for k, v in values.items():
            try:
                params[k] = json.loads(v)
            except ValueError:
                params[k] = v
        labels.append({"kind": kind, "location": location, "parameters": params,
                       "onset_time": onset})
    return time_to_ns(msg.header.stamp), labels


# ---------------------------------------------------------------------------- /tf_static

#: parent of the contract's frame ``rotor`` on /tf_static: REP 103's world frame (x
#: forward, y left, z up; right-handed)
WORLD_FRAME = "world"
#: orientation of ``rotor`` in ``world`` (x, y, z, w): rotor z (the shaft axis, from the
#: compressor disc towards the turbine disc) along world +x, rotor y (up, towards the convex
#: points) along world +z, rotor x = y cross z along world +y. Right-handed; seen from the
#: compressor end looking along the shaft, +x points to the left. A 120 deg turn about
#: (1, 1, 1) / sqrt(3): columns of R are (0,1,0), (0,0,1), (1,0,0).
ROTOR_IN_WORLD = (0.5, 0.5, 0.5, 0.5)


def encode_tf_static(stamp_ns: int = 0, frame_id: str | None = None) -> bytes:
    """tf2_msgs/msg/TFMessage CDR: ``world`` -> ``rotor`` (origin at the compressor disc
    centre line, no offset). Encoded with rosbags' typestore, so bags get it without a
    tf2_msgs install."""
    ts = typestore()
    T = ts.types
    sec, nanosec = divmod(int(stamp_ns), NS_PER_S)
    x, y, z, w = ROTOR_IN_WORLD
    tf = T["geometry_msgs/msg/TransformStamped"](
        header=T["std_msgs/msg/Header"](stamp=T["builtin_interfaces/msg/Time"](
            sec=sec, nanosec=nanosec), frame_id=WORLD_FRAME),
        child_frame_id=_frame(frame_id),
        transform=T["geometry_msgs/msg/Transform"](
            translation=T["geometry_msgs/msg/Vector3"](x=0.0, y=0.0, z=0.0),
            rotation=T["geometry_msgs/msg/Quaternion"](x=x, y=y, z=z, w=w)))
    return serialize(T["tf2_msgs/msg/TFMessage"](transforms=[tf]), "tf2_msgs/msg/TFMessage")


__all__ = [
    "POINTCLOUD2",
    "ROTOR_IN_WORLD",
    "WORLD_FRAME",
    "encode_tf_static",
    "decode",
    "decode_block",
    "decode_faults",
    "deserialize",
    "encode_block",
    "encode_clock",
    "encode_diagnostics",
    "encode_faults",
    "encode_keyphasor",
    "encode_orbit",
    "encode_speed",
    "encode_wrench",
    "message_definition",
    "pack_columns",
    "seconds_to_ns",
    "serialize",
    "time_to_ns",
    "type_hash",
    "typestore",
    "wrap_angle",
]
