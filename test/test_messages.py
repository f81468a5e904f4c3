"""Contract loading and CDR encoding (rotor_rub_sim.wire.contract, rotor_rub_sim.wire.messages).

The reference for every byte is rclpy itself: ``serialize_message`` of the
equivalent rclpy message must equal our bytes, ``deserialize_message`` must
read them back, and a real DDS round trip (raw publish, raw and typed
subscriptions) must deliver them unchanged.
"""

import json
import os
import re
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

REPO = Path(__file__).resolve().parents[1]
if str(REPO) not in sys.path:
    sys.path.insert(0, str(REPO))

from rotor_rub_sim.wire import contract as contract_mod  # noqa: E402
from rotor_rub_sim.wire.contract import load_contract  # noqa: E402
from rotor_rub_sim.nodes.qos import qos_profile  # noqa: E402
from rotor_rub_sim.wire import messages as m  # noqa: E402

SHARE = Path(sys.prefix) / "share"
CONTRACT = load_contract()
BLOCK_KEYS = [t.key for t in CONTRACT if t.is_pointcloud]


def assert_same_cdr(ours, theirs, msgtype):
    """Our CDR bytes equal rclpy's, except where rclpy leaves alignment padding unset.

    rmw_fastrtps does not initialise CDR padding bytes (they carry stale
    memory), so byte equality can only hold off the padding. We check: same
    length; every differing byte is 0 in ours (zeroed padding); rclpy's bytes
    re-serialized canonically (rosbags, zero padding) are exactly ours.
    """
    assert len(ours) == len(theirs)
    diff = [i for i, (a, b) in enumerate(zip(ours, theirs)) if a != b]
    assert all(ours[i] == 0 for i in diff), diff
    assert m.serialize(m.deserialize(theirs, msgtype), msgtype) == ours


def _columns(key, n, seed=0):
    rng = np.random.default_rng(seed)
    return {name: rng.standard_normal(n) for name in CONTRACT[key].field_names}


# --------------------------------------------------------------------------- contract


def test_contract_is_typed_and_found_in_repo():
    path = contract_mod.contract_path()
    assert path.is_file() and path.name == "topics.yaml"
    probes = CONTRACT["probes"]
    assert probes.name == "/rotor/probes" and probes.type == m.POINTCLOUD2
    assert probes.qos == {"reliability": "reliable", "durability": "volatile", "depth": 200}
    assert probes.fields[0] == ("t", "s") and len(probes.fields) == 9
    assert CONTRACT.by_name("/clock").key == "clock"
    # REP 2003: reliable, so a default subscriber (ros2 topic echo, RViz) matches every topic
    assert {t.qos["reliability"] for t in CONTRACT} == {"reliable"}
    assert set(CONTRACT.record_default) <= set(CONTRACT.topics)
    assert CONTRACT.frame_id == "rotor"


def test_contract_env_override_and_validation(tmp_path, monkeypatch):
    bad = tmp_path / "topics.yaml"
    bad.write_text("topics:\n  x: {name: /x, type: std_msgs/msg/String, qos: {depth: 0}}\n")
    monkeypatch.setenv(contract_mod.ENV_OVERRIDE, str(bad))
    contract_mod.clear_cache()
    try:
        assert contract_mod.contract_path() == bad
        with pytest.raises(contract_mod.ContractError, match="depth"):
            load_contract()
    finally:
        monkeypatch.delenv(contract_mod.ENV_OVERRIDE)
        contract_mod.clear_cache()
    assert load_contract()["probes"].name == "/rotor/probes"


def test_qos_profile_maps_contract_qos():
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, ReliabilityPolicy

    profile = qos_profile({**CONTRACT["orbit_compressor"].qos, "reliability": "best_effort"})
    assert profile.history == HistoryPolicy.KEEP_LAST and profile.depth == 10
    assert profile.reliability == ReliabilityPolicy.BEST_EFFORT
    assert qos_profile(CONTRACT["orbit_compressor"]).reliability == ReliabilityPolicy.RELIABLE
    assert profile.durability == DurabilityPolicy.VOLATILE
    assert qos_profile(CONTRACT["probes"]).reliability == ReliabilityPolicy.RELIABLE


def test_modules_import_without_ros():
    code = ("import sys; import rotor_rub_sim.wire.contract, rotor_rub_sim.wire.messages, "
            "rotor_rub_sim.bag; "
            "bad = [k for k in sys.modules if k.split('.')[0] in ('rclpy', 'rpyutils')]; "
            "assert not bad, bad")
    env = dict(os.environ, PYTHONPATH=str(REPO))
    subprocess.run([sys.executable, "-c", code], check=True, env=env, timeout=60)


# --------------------------------------------------------------------------- PointCloud2 blocks


def _rclpy_cloud(key, stamp_ns, columns):
    from builtin_interfaces.msg import Time
    from sensor_msgs.msg import PointCloud2, PointField
    from std_msgs.msg import Header

    names = CONTRACT[key].field_names
    packed = np.column_stack([columns[n] for n in names]).astype("<f8")
    sec, nsec = divmod(stamp_ns, 10**9)
    return PointCloud2(
        header=Header(stamp=Time(sec=sec, nanosec=nsec), frame_id=CONTRACT.frame_id),
        height=1, width=packed.shape[0],
        fields=[PointField(name=n, offset=8 * i, datatype=PointField.FLOAT64, count=1)
                for i, n in enumerate(names)],
        is_bigendian=False, point_step=8 * len(names), row_step=8 * len(names) * packed.shape[0],
        data=packed.tobytes(), is_dense=True)


@pytest.mark.parametrize("key", BLOCK_KEYS)
def test_block_bytes_equal_rclpy_serialization(key):
    from rclpy.serialization import serialize_message

    stamp = 12_345_678_901
    columns = _columns(key, 100)
    ours = m.encode_block(key, stamp, columns)
    assert isinstance(ours, bytes)
    assert_same_cdr(ours, serialize_message(_rclpy_cloud(key, stamp, columns)), m.POINTCLOUD2)


def test_rclpy_deserializes_our_block():
    from rclpy.serialization import deserialize_message
    from sensor_msgs.msg import PointCloud2

    columns = _columns("probes", 100, seed=3)
    msg = deserialize_message(m.encode_block("probes", 1_500_000_000, columns), PointCloud2)
    assert (msg.header.stamp.sec, msg.header.stamp.nanosec) == (1, 500_000_000)
    assert msg.header.frame_id == "rotor"
    assert (msg.height, msg.width, msg.point_step, msg.row_step) == (1, 100, 72, 7200)
    assert msg.is_dense and not msg.is_bigendian
    assert [f.name for f in msg.fields] == list(CONTRACT["probes"].field_names)
    assert all(f.datatype == 8 and f.count == 1 for f in msg.fields)
    table = np.frombuffer(bytes(msg.data), dtype="<f8").reshape(100, 9)
    for i, name in enumerate(CONTRACT["probes"].field_names):
        np.testing.assert_array_equal(table[:, i], columns[name])


@pytest.mark.parametrize("key", BLOCK_KEYS)
def test_block_round_trip(key):
    columns = _columns(key, 37, seed=7)
    stamp, back = m.decode_block(key, m.encode_block(key, 42, columns))
    assert stamp == 42 and list(back) == list(CONTRACT[key].field_names)
    for name, col in columns.items():
        np.testing.assert_array_equal(back[name], col)
    stamp, generic = m.decode_block(m.POINTCLOUD2, m.encode_block(key, 42, columns))
    assert list(generic) == list(back)


def test_block_accepts_packed_array_and_empty_block():
    table = np.arange(900.0).reshape(100, 9)
    data = m.encode_block("probes", 0, table)
    _, back = m.decode_block("probes", data)
    np.testing.assert_array_equal(back["y_turbine"], table[:, 8])
    _, empty = m.decode_block("probes", m.encode_block("probes", 0, np.empty((0, 9))))
    assert all(v.shape == (0,) for v in empty.values())


def test_block_validation():
    columns = _columns("probes", 10)
    with pytest.raises(ValueError, match="missing"):
        m.encode_block("probes", 0, {k: v for k, v in columns.items() if k != "t"})
    with pytest.raises(ValueError, match="shape"):
        m.encode_block("probes", 0, dict(columns, t=np.zeros(11)))
    with pytest.raises(ValueError, match="not a PointCloud2"):
        m.encode_block("clock", 0, columns)
    with pytest.raises(ValueError, match="contract"):
        m.decode_block("contact_forces", m.encode_block("probes", 0, columns))


def test_block_encoding_is_fast():
    table = np.random.default_rng(1).standard_normal((100, 9))
    columns = {n: table[:, i] for i, n in enumerate(CONTRACT["probes"].field_names)}
    m.encode_block("probes", 0, columns)  # warm caches
    times = []
    for _ in range(300):
        t0 = time.perf_counter()
        m.encode_block("probes", 123, columns)
        times.append(time.perf_counter() - t0)
    median = float(np.median(times))
    print(f"encode_block 100x9 median {median * 1e6:.1f} us")
    assert median < 0.3e-3


# --------------------------------------------------------------------------- other types


def _stamp(ns):
    from builtin_interfaces.msg import Time
    sec, nsec = divmod(ns, 10**9)
    return Time(sec=sec, nanosec=nsec)


def _header(ns):
    from std_msgs.msg import Header
    return Header(stamp=_stamp(ns), frame_id=CONTRACT.frame_id)


def _rclpy_keyphasor(ns):
    from sensor_msgs.msg import TimeReference
    return TimeReference(header=_header(ns), time_ref=_stamp(ns), source="keyphasor")


def _rclpy_speed(ns):
    from sensor_msgs.msg import JointState
    return JointState(header=_header(ns), name=["shaft"], position=[1.25], velocity=[550.0],
                      effort=[-3.5])


def _rclpy_orbit(ns):
    from geometry_msgs.msg import Point, PointStamped
    return PointStamped(header=_header(ns), point=Point(x=1e-5, y=-2e-5, z=0.3))


def _rclpy_wrench(ns):
    from geometry_msgs.msg import Vector3, Wrench, WrenchStamped
    return WrenchStamped(header=_header(ns), wrench=Wrench(force=Vector3(x=12.0, y=-340.0, z=0.0),
                                                           torque=Vector3(x=0.0, y=0.0, z=0.0)))


def _rclpy_clock(ns):
    from rosgraph_msgs.msg import Clock
    return Clock(clock=_stamp(ns))


DIAG = [{"name": "rotor_sim: status", "hardware_id": "rotor_sim", "level": 1, "message": "lag",
         "values": {"realtime_factor": 0.97, "samples": 1000}},
        {"name": "compressor", "hardware_id": "rotor_diagnosis", "level": "OK", "message": "1T",
         "values": {}}]


def _rclpy_diagnostics(ns):
    from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
    return DiagnosticArray(header=_header(ns), status=[
        DiagnosticStatus(level=bytes([1]), name="rotor_sim: status", message="lag",
                         hardware_id="rotor_sim",
                         values=[KeyValue(key="realtime_factor", value="0.97"),
                                 KeyValue(key="samples", value="1000")]),
        DiagnosticStatus(level=bytes([0]), name="compressor", message="1T",
                         hardware_id="rotor_diagnosis", values=[])])


SCALARS = {
    "keyphasor": (lambda ns: m.encode_keyphasor(ns), _rclpy_keyphasor),
    "speed": (lambda ns: m.encode_speed(ns, 1.25 + 2 * np.pi, 550.0, -3.5), _rclpy_speed),
    "orbit": (lambda ns: m.encode_orbit(ns, 1e-5, -2e-5, 0.3), _rclpy_orbit),
    "wrench": (lambda ns: m.encode_wrench(ns, (12.0, -340.0, 0.0)), _rclpy_wrench),
    "clock": (lambda ns: m.encode_clock(ns), _rclpy_clock),
    "diagnostics": (lambda ns: m.encode_diagnostics(ns, DIAG), _rclpy_diagnostics),
}


@pytest.mark.parametrize("name", sorted(SCALARS))
def test_scalar_bytes_equal_rclpy_serialization(name):
    from rclpy.serialization import deserialize_message, serialize_message

    ours_fn, theirs_fn = SCALARS[name]
    stamp = 3_000_000_007
    ours, theirs = ours_fn(stamp), theirs_fn(stamp)
    msgtype = type(theirs).__module__.split(".")[0] + "/msg/" + type(theirs).__name__
    assert_same_cdr(ours, serialize_message(theirs), msgtype)
    assert deserialize_message(ours, type(theirs)) == theirs


def _rosbags_reference(kind, frame, ns, rng):
    """(our bytes, rosbags' generic serialization) of one message with random values."""
    cls = m.typestore().types
    sec, nsec = divmod(ns, 10**9)
    header = cls["std_msgs/msg/Header"](
        stamp=cls["builtin_interfaces/msg/Time"](sec=sec, nanosec=nsec), frame_id=frame)
    a, b, c, d, e, f = (float(v) for v in rng.standard_normal(6))
    v3 = cls["geometry_msgs/msg/Vector3"]
    if kind == "keyphasor":
        msg = cls[m.TIME_REFERENCE](header=header, time_ref=header.stamp, source="kp" * (ns % 5))
        return m.encode_keyphasor(ns, "kp" * (ns % 5), frame), msg, m.TIME_REFERENCE
    if kind == "speed":
        one = (lambda v: np.array([v]))
        msg = cls[m.JOINT_STATE](header=header, name=["shaft"], position=one(m.wrap_angle(a)),
                                 velocity=one(b), effort=one(c))
        return m.encode_speed(ns, a, b, c, frame_id=frame), msg, m.JOINT_STATE
    if kind == "orbit":
        msg = cls[m.POINT_STAMPED](header=header,
                                   point=cls["geometry_msgs/msg/Point"](x=a, y=b, z=c))
        return m.encode_orbit(ns, a, b, c, frame), msg, m.POINT_STAMPED
    if kind == "wrench":
        msg = cls[m.WRENCH_STAMPED](header=header, wrench=cls["geometry_msgs/msg/Wrench"](
            force=v3(x=a, y=b, z=c), torque=v3(x=d, y=e, z=f)))
        return m.encode_wrench(ns, (a, b, c), (d, e, f), frame), msg, m.WRENCH_STAMPED
    if kind == "clock":
        return m.encode_clock(ns), cls[m.CLOCK](clock=header.stamp), m.CLOCK
    key = kind
    names = CONTRACT[key].field_names
    n = int(rng.integers(0, 40))
    table = rng.standard_normal((n, len(names)))
    pf = cls["sensor_msgs/msg/PointField"]
    msg = cls[m.POINTCLOUD2](
        header=header, height=1, width=n,
        fields=[pf(name=x, offset=8 * i, datatype=8, count=1) for i, x in enumerate(names)],
        is_bigendian=False, point_step=8 * len(names), row_step=8 * len(names) * n,
        data=table.astype("<f8").reshape(-1).view(np.uint8), is_dense=True)
    return m.encode_block(key, ns, table, frame), msg, m.POINTCLOUD2


@pytest.mark.parametrize("kind", ["keyphasor", "speed", "orbit", "wrench", "clock"] + BLOCK_KEYS)
def test_template_encoders_equal_generic_serializer(kind):
    """The fixed-layout templates (io/cdr.py) against rosbags' generic CDR serializer:
    frame ids of every length mod 8 (every padding case), negative and large stamps."""
    rng = np.random.default_rng(11)
    for frame in ("", "r", "ro", "rot", "roto", "rotor", "rotor_", "rotor_r", "rotor_ri"):
        for ns in (0, 1, -1, 3_000_000_007, -2_500_000_001, 2**31 * 10**9 - 1):
            ours, msg, msgtype = _rosbags_reference(kind, frame, ns, rng)
            assert ours == m.serialize(msg, msgtype), (kind, frame, ns)


def test_template_rejects_wrong_value_count_and_range():
    from rotor_rub_sim.wire import cdr
    lay = cdr.Layout()
    lay.value("i")
    enc = lay.compile()
    with pytest.raises(TypeError, match="expected 1 values"):
        enc(1, 2)
    import struct
    with pytest.raises(struct.error, match="format requires"):
        m.encode_clock(2**31 * 10**9)   # sec beyond int32, as rclpy refuses it


def test_speed_wraps_angle_and_decode_by_key():
    msg = m.decode("speed", m.encode_speed(0, -0.5, 1.0, 0.0))
    assert 0.0 <= msg.position[0] < 2 * np.pi
    assert msg.position[0] == pytest.approx(2 * np.pi - 0.5)
    assert m.wrap_angle(-1e-20) == 0.0 or m.wrap_angle(-1e-20) < 2 * np.pi


def test_stamp_conversion():
    assert m.seconds_to_ns(1.5) == 1_500_000_000
    msg = m.decode("clock", m.encode_clock(-1))
    assert (msg.clock.sec, msg.clock.nanosec) == (-1, 999_999_999)
    assert m.time_to_ns(msg.clock) == -1


# --------------------------------------------------------------------------- definitions


CONTRACT_TYPES = sorted({t.type for t in CONTRACT})
# tf2_msgs is not on PyPI: where it is not installed, its definition is rosbags' own text
INSTALLED_TYPES = [t for t in CONTRACT_TYPES
                   if (SHARE / t.split("/")[0] / "msg" / f"{t.split('/')[-1]}.msg").exists()]


def _installed_msg(msgtype):
    parts = msgtype.split("/")
    pkg, name = parts[0], parts[-1]
    return (SHARE / pkg / "msg" / f"{name}.msg").read_text()


@pytest.mark.parametrize("msgtype", sorted(set(CONTRACT_TYPES) - set(INSTALLED_TYPES)))
def test_definition_of_a_type_not_installed_parses_to_the_typestore(msgtype):
    from rosbags.typesys import get_types_from_msg
    text = m.message_definition(msgtype)
    sections = text.split("\n" + "=" * 80 + "\n")
    parsed = dict(get_types_from_msg(sections[0], msgtype))
    for section in sections[1:]:
        head, body = section.split("\n", 1)
        dep = head[5:]
        parsed.update(get_types_from_msg(body, dep if "/msg/" in dep else dep.replace("/", "/msg/")))
    assert parsed[msgtype][1] == m.typestore().fielddefs[msgtype][1]
    assert "geometry_msgs/TransformStamped" in text or msgtype != "tf2_msgs/msg/TFMessage"


@pytest.mark.parametrize("msgtype", INSTALLED_TYPES)
def test_definition_is_the_installed_msg_text(msgtype):
    from rosbags.typesys import get_types_from_msg

    text = m.message_definition(msgtype)
    sections = text.split("\n" + "=" * 80 + "\n")
    assert sections[0] == _installed_msg(msgtype)
    names = [msgtype]
    for section in sections[1:]:
        head, body = section.split("\n", 1)
        assert head.startswith("MSG: ")
        dep = head[5:]
        assert body == _installed_msg(dep)
        names.append(dep)
    assert len(names) == len(set(names))
    # the text parses back into exactly the Jazzy typestore's definitions
    parsed = {}
    for name, section in zip(names, [sections[0]] + [s.split("\n", 1)[1] for s in sections[1:]]):
        full = name if "/msg/" in name else name.replace("/", "/msg/")
        parsed.update(get_types_from_msg(section, full))
    store = m.typestore()
    for full, (consts, fields) in parsed.items():
        ref_consts, ref_fields = store.fielddefs[full]
        assert [c[0] for c in consts] == [c[0] for c in ref_consts]
        assert fields == ref_fields, full


@pytest.mark.parametrize("msgtype", INSTALLED_TYPES)
def test_type_hash_matches_installed_type_description(msgtype):
    pkg, _, name = msgtype.split("/")
    info = json.loads((SHARE / pkg / "msg" / f"{name}.json").read_text())
    assert m.type_hash(msgtype) == info["type_hashes"][0]["hash_string"]


# --------------------------------------------------------------------------- DDS


@pytest.fixture(scope="module")
def ros_context():
    os.environ["ROS_DOMAIN_ID"] = str(1 + os.getpid() % 200)
    os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    import rclpy

    context = rclpy.Context()
    rclpy.init(context=context)
    yield context
    rclpy.shutdown(context=context)


def test_raw_publish_and_raw_subscription_over_dds(ros_context):
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from sensor_msgs.msg import PointCloud2

    topic = CONTRACT["probes"]
    qos = qos_profile(topic)
    node = rclpy.create_node("rotor_rub_sim_test_raw", context=ros_context)
    raw, typed = [], []
    pub = node.create_publisher(PointCloud2, topic.name, qos)
    node.create_subscription(PointCloud2, topic.name, raw.append, qos, raw=True)
    node.create_subscription(PointCloud2, topic.name, typed.append, qos)
    executor = SingleThreadedExecutor(context=ros_context)
    executor.add_node(node)
    columns = _columns("probes", 100, seed=11)
    data = m.encode_block("probes", 7_000_000_000, columns)
    try:
        with pytest.raises(TypeError):
            pub.publish(bytearray(data))  # rclpy checks isinstance(msg, bytes)
        deadline = time.monotonic() + 15.0
        while (not raw or not typed) and time.monotonic() < deadline:
            pub.publish(data)
            executor.spin_once(timeout_sec=0.05)
    finally:
        executor.remove_node(node)
        node.destroy_node()
    assert raw and typed, "no DDS delivery within 15 s"
    assert isinstance(raw[0], bytes) and raw[0] == data
    assert typed[0].width == 100 and typed[0].header.stamp.sec == 7
    table = np.frombuffer(bytes(typed[0].data), dtype="<f8").reshape(100, 9)
    np.testing.assert_array_equal(table[:, 1], columns["x_compressor"])


def test_block_with_missing_samples_is_not_dense_byte_for_byte():
    """A probe block holding NaN (a dropout) says is_dense false, as rosbags writes it."""
    rng = np.random.default_rng(5)
    cls = m.typestore().types
    names = CONTRACT["probes"].field_names
    table = rng.standard_normal((30, len(names)))
    table[4:9, 3] = np.nan
    pf = cls["sensor_msgs/msg/PointField"]
    header = cls["std_msgs/msg/Header"](stamp=cls["builtin_interfaces/msg/Time"](
        sec=2, nanosec=5), frame_id="rotor")
    msg = cls[m.POINTCLOUD2](
        header=header, height=1, width=30,
        fields=[pf(name=x, offset=8 * i, datatype=8, count=1) for i, x in enumerate(names)],
        is_bigendian=False, point_step=8 * len(names), row_step=8 * len(names) * 30,
        data=table.astype("<f8").reshape(-1).view(np.uint8), is_dense=False)
    assert m.encode_block("probes", 2_000_000_005, table, dense=False) == m.serialize(
        msg, m.POINTCLOUD2)


def test_fault_labels_round_trip():
    labels = [{"kind": "unbalance", "location": "turbine", "onset_time": 0.0,
               "parameters": {"eccentricity": 2.81e-05, "mass": 10.72, "phase": 0.5}},
              {"kind": "probe_runout", "location": "compressor", "onset_time": 1.25,
               "parameters": {"mechanical": [1e-6, 2e-7], "notch_depth": 0.0, "seed": 3}},
              {"kind": "probe_failure", "location": "y_turbine", "onset_time": 12.0,
               "parameters": {"mode": "stuck"}}]
    data = m.encode_faults(7_000_000_000, labels)
    assert m.decode_faults(data) == (7_000_000_000, labels)
    msg = m.decode("faults", data)
    assert [s.name for s in msg.status] == ["unbalance", "probe_runout", "probe_failure"]
    assert msg.status[2].hardware_id == "y_turbine"
    assert CONTRACT["faults"].qos["durability"] == "transient_local"


# --------------------------------------------------------------------------- by hand


def _rclpy_bytes_cloud(fields, point_format, points, bigendian=False):
    """PointCloud2 CDR made by rclpy from points packed by struct (no encoder of ours)."""
    import struct

    from rclpy.serialization import serialize_message
    from sensor_msgs.msg import PointCloud2, PointField

    fmt = (">" if bigendian else "<") + point_format
    data = b"".join(struct.pack(fmt, *p) for p in points)
    return serialize_message(PointCloud2(
        header=_header(5), height=1, width=len(points),
        fields=[PointField(name=n, offset=o, datatype=d, count=c) for n, o, d, c in fields],
        is_bigendian=bigendian, point_step=struct.calcsize(fmt), row_step=len(data),
        data=data, is_dense=True))


@pytest.mark.parametrize("bigendian", [False, True])
def test_decode_block_reads_every_pointfield_datatype(bigendian):
    """decode_block of any PointCloud2 layout: one field of each PointField datatype
    (rclpy's constants INT8 .. FLOAT64), packed without padding by struct, either byte
    order, a field of count 3 and one of count 0 (no element: an empty column, as
    sensor_msgs_py's read_points makes it); values and dtypes as packed."""
    from sensor_msgs.msg import PointField as PF

    fields = [("a", 0, PF.INT8, 1), ("b", 1, PF.UINT8, 1), ("c", 2, PF.INT16, 1),
              ("d", 4, PF.UINT16, 1), ("e", 6, PF.INT32, 1), ("f", 10, PF.UINT32, 1),
              ("g", 14, PF.FLOAT32, 1), ("h", 18, PF.FLOAT64, 1), ("v", 26, PF.FLOAT64, 3),
              ("z", 50, PF.FLOAT64, 0)]
    points = [(-5, 250, -3000, 60000, -70000, 4_000_000_000, 0.5, 0.1, 1.0, 2.0, 3.0),
              (7, 1, 3000, 1, 70000, 3, -0.25, -1e300, -1.0, 0.0, 9.5)]
    data = _rclpy_bytes_cloud(fields, "bBhHiIfdddd", points, bigendian)
    stamp, cols = m.decode_block(m.POINTCLOUD2, data)
    assert stamp == 5 and list(cols) == list("abcdefghvz")
    kinds = dict(zip("abcdefgh", ("i1", "u1", "i2", "u2", "i4", "u4", "f4", "f8")))
    for i, name in enumerate("abcdefgh"):
        assert cols[name].dtype == np.dtype(kinds[name]), name
        np.testing.assert_array_equal(cols[name], [p[i] for p in points])
    np.testing.assert_array_equal(cols["v"], [p[8:] for p in points])
    assert cols["z"].shape == (2, 0)


def test_diagnostic_levels_are_rclpys():
    """DIAGNOSTIC_LEVELS and a level given by name (any case), number or byte equal
    diagnostic_msgs' constants; other levels are refused, naming the level."""
    from diagnostic_msgs.msg import DiagnosticStatus as DS
    from rclpy.serialization import deserialize_message
    from diagnostic_msgs.msg import DiagnosticArray

    want = {"OK": DS.OK, "WARN": DS.WARN, "ERROR": DS.ERROR, "STALE": DS.STALE}
    assert {k: bytes([v]) for k, v in m.DIAGNOSTIC_LEVELS.items()} == want
    given = ["ok", "Warn", 2, b"\x03"]
    msg = deserialize_message(m.encode_diagnostics(0, [{"name": str(i), "level": v}
                                                        for i, v in enumerate(given)]),
                              DiagnosticArray)
    assert [s.level for s in msg.status] == [DS.OK, DS.WARN, DS.ERROR, DS.STALE]
    for bad in (4, -1, b"\x07"):
        with pytest.raises(ValueError, match=r"diagnostic level .* not in 0\.\.3"):
            m.encode_diagnostics(0, [{"name": "x", "level": bad}])


def test_a_status_given_only_its_name_is_rclpys_default():
    """A status dict with a name only: level OK, empty message and hardware id, no values,
    as rclpy's DiagnosticStatus(name=...) defaults."""
    from rclpy.serialization import serialize_message
    from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus

    ours = m.encode_diagnostics(0, [{"name": "rotor_sim"}])
    theirs = serialize_message(DiagnosticArray(header=_header(0),
                                               status=[DiagnosticStatus(name="rotor_sim")]))
    assert_same_cdr(ours, theirs, m.DIAGNOSTIC_ARRAY)


def test_fault_labels_are_level_ok_with_a_readable_message():
    """docs/sim_node.md: each label a DiagnosticStatus of level OK; its message says kind,
    location, onset (4 decimals) and the parameters."""
    from diagnostic_msgs.msg import DiagnosticStatus as DS
    labels = [{"kind": "rub", "location": "turbine", "onset_time": 0.5,
               "parameters": {"clearance": 2e-05, "mode": "stuck"}}]
    (st,) = m.decode("faults", m.encode_faults(0, labels)).status
    assert bytes([st.level]) == DS.OK
    assert st.message == "rub at turbine since 0.5000 s: clearance 2e-05, mode stuck"


def test_pack_columns_refuses_wrong_shapes_naming_them():
    names = CONTRACT["probes"].field_names
    for shape in ((10, 8), (10, 10), (9,), (10, 9, 1)):
        with pytest.raises(ValueError, match=re.escape(
                f"array shape {shape} does not fit 9 fields")):
            m.pack_columns(names, np.zeros(shape))
    columns = _columns("probes", 10)     # the first column (t) sets the row count
    for bad in (np.zeros(11), np.zeros(9), np.zeros((10, 1))):
        with pytest.raises(ValueError, match=re.escape(
                f"column 'y_turbine' has shape {bad.shape}, expected (10,)") + "$"):
            m.pack_columns(names, dict(columns, y_turbine=bad))
    with pytest.raises(ValueError, match=re.escape(
            "column 't' has shape (10, 1), expected (10,)") + "$"):
        m.pack_columns(names, dict(columns, t=np.zeros((10, 1))))
    with pytest.raises(ValueError, match=r"missing \[\], unexpected \['z'\]"):
        m.pack_columns(names, dict(columns, z=np.zeros(10)))


def test_tf_static_puts_the_rotor_frame_in_the_world_frame():
    """/tf_static: world -> rotor, no offset, at the stamp given; the rotation (from the
    quaternion by the textbook formula) takes rotor z (the shaft) to world +x, rotor y to
    world +z and rotor x to world +y: a proper rotation."""
    data = m.encode_tf_static(2_000_000_003)
    (tf,) = m.deserialize(data, "tf2_msgs/msg/TFMessage").transforms
    assert (tf.header.stamp.sec, tf.header.stamp.nanosec) == (2, 3)
    assert (tf.header.frame_id, tf.child_frame_id) == ("world", "rotor")
    tr, q = tf.transform.translation, tf.transform.rotation
    assert (tr.x, tr.y, tr.z) == (0.0, 0.0, 0.0)
    x, y, z, w = q.x, q.y, q.z, q.w
    R = np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                  [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                  [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])
    np.testing.assert_allclose(R @ [0, 0, 1], [1, 0, 0], atol=1e-15)
    np.testing.assert_allclose(R @ [0, 1, 0], [0, 0, 1], atol=1e-15)
    np.testing.assert_allclose(R @ [1, 0, 0], [0, 1, 0], atol=1e-15)
    assert x * x + y * y + z * z + w * w == pytest.approx(1.0, abs=1e-15)
    (tf,) = m.deserialize(m.encode_tf_static(frame_id="r2"), "tf2_msgs/msg/TFMessage").transforms
    assert tf.child_frame_id == "r2" and (tf.header.stamp.sec, tf.header.stamp.nanosec) == (0, 0)


def test_wrap_angle_is_the_angle_mod_two_pi_in_range():
    """wrap_angle(a) is in [0, 2 pi) and differs from a by whole turns (to round-off):
    also for a tiny negative angle, whose float remainder rounds up to 2 pi itself."""
    for a in (-1e-20, -1e-17, 0.0, 1.0, -1.0, 2 * np.pi, -2 * np.pi, 7.5, -7.5, 1e6):
        w = m.wrap_angle(a)
        assert 0.0 <= w < 2 * np.pi, a
        turns = (w - a) / (2 * np.pi)
        assert abs(turns - round(turns)) < 1e-9, a


def test_orbit_without_z_is_at_z_zero():
    msg = m.decode("orbit_compressor", m.encode_orbit(0, 1e-5, -2e-5))
    assert (msg.point.x, msg.point.y, msg.point.z) == (1e-5, -2e-5, 0.0)


def test_decode_block_checks_the_contract_of_every_key():
    """With a key the fields must be that topic's, whichever way they differ, and the key
    must be a block topic's (``speed`` is not)."""
    probes = m.encode_block("probes", 0, _columns("probes", 4))
    forces = m.encode_block("contact_forces", 0, _columns("contact_forces", 4))
    with pytest.raises(ValueError, match="do not match the contract"):
        m.decode_block("probes", forces)
    with pytest.raises(ValueError, match="do not match the contract"):
        m.decode_block("contact_forces", probes)
    with pytest.raises(ValueError, match="speed is sensor_msgs/msg/JointState, not a PointCloud2"):
        m.decode_block("speed", probes)
