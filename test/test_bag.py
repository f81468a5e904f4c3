"""rosbag2/MCAP bags (rotor_rub_sim.bag: writer, reader, info, recover): round trips through three readers,
summaries, schemas, splitting, compression, signal-safe close, SIGKILL recovery."""

import collections
import json
import os
import signal
import subprocess
import sys
import textwrap
import threading
import time
from pathlib import Path

import numpy as np
import pytest
import yaml

REPO = Path(__file__).resolve().parents[1]
if str(REPO) not in sys.path:
    sys.path.insert(0, str(REPO))

from mcap.reader import make_reader  # noqa: E402
from mcap_ros2.decoder import DecoderFactory  # noqa: E402
from rosbags.rosbag2 import Reader as RosbagsReader  # noqa: E402
from rosbags.typesys import get_types_from_msg  # noqa: E402

from rotor_rub_sim.wire.contract import load_contract  # noqa: E402
from rotor_rub_sim import bag as B  # noqa: E402
from rotor_rub_sim.wire import messages as m  # noqa: E402

CONTRACT = load_contract()
SHARE = Path(sys.prefix) / "share"
BLOCK = 100  # samples per block
DT = 1_000_000_000 // 10_000 * BLOCK  # ns per block at 10 kHz


def _block_messages(i, rng):
    """All record_default messages of block i as (topic, type, stamp_ns, bytes)."""
    t0 = i * DT
    times = (t0 + np.arange(BLOCK) * 100_000) / 1e9
    probes = {"t": times, **{n: rng.standard_normal(BLOCK) * 1e-5
                             for n in CONTRACT["probes"].field_names[1:]}}
    forces = {"t": times, **{n: rng.random(BLOCK)
                             for n in CONTRACT["contact_forces"].field_names[1:]}}
    out = [
        ("probes", m.encode_block("probes", t0, probes)),
        ("contact_forces", m.encode_block("contact_forces", t0, forces)),
        ("speed", m.encode_speed(t0, 0.1 * i, 550.0, 0.0)),
        ("orbit_compressor", m.encode_orbit(t0, 1e-5, 2e-5, 0.0)),
        ("orbit_turbine", m.encode_orbit(t0, 3e-5, 4e-5, 0.9)),
        ("wrench_1", m.encode_wrench(t0, (1.0, -float(i), 0.0))),
        ("wrench_2", m.encode_wrench(t0, (2.0, -float(i), 0.0))),
        ("clock", m.encode_clock(t0 + DT)),
    ]
    if i % 3 == 0:
        out.append(("keyphasor", m.encode_keyphasor(t0 + 5_000)))
    if i % 10 == 0:
        out.append(("diagnostics", m.encode_diagnostics(
            t0, [{"name": "sim", "hardware_id": "rotor_sim", "level": 0, "message": "ok",
                  "values": {"block": i}}])))
    return [(CONTRACT[k].name, CONTRACT[k].type, t0, data) for k, data in out]


def _write_bag(path, blocks, seed=0, **options):
    """Write a bag, return the expected messages in write order."""
    rng = np.random.default_rng(seed)
    expected = []
    with B.BagWriter(path, **options) as writer:
        for i in range(blocks):
            for topic, msgtype, stamp, data in _block_messages(i, rng):
                assert writer.write(topic, stamp, data)
                expected.append((topic, msgtype, stamp, data))
    return expected


def _by_time(expected):
    """Expected read order: log time, ties in write order (stable sort)."""
    return sorted(expected, key=lambda x: x[2])


@pytest.fixture(scope="module")
def sample(tmp_path_factory):
    path = tmp_path_factory.mktemp("bags") / "sample"
    expected = _write_bag(path, 60, chunk_size=64 * 1024)
    return path, expected


# --------------------------------------------------------------------------- round trips


def test_round_trip_rosbags(sample):
    path, expected = sample
    store = m.typestore()
    with RosbagsReader(path) as reader:
        got = [(c.topic, c.msgtype, t, bytes(raw)) for c, t, raw in reader.messages()]
        assert reader.message_count == len(expected)
    assert got == _by_time(expected)
    for topic, msgtype, stamp, raw in got:
        msg = store.deserialize_cdr(raw, msgtype)  # every message decodes
        if msgtype == m.POINTCLOUD2:
            assert m.time_to_ns(msg.header.stamp) == stamp


def _plain(obj):
    """Nested plain-python view of a rosbags or mcap_ros2 message object."""
    if hasattr(obj, "__msgtype__"):  # rosbags: fields as the typestore defines them
        names = [name for name, _ in m.typestore().fielddefs[obj.__msgtype__][1]]
    elif hasattr(obj, "__slots__"):
        names = list(obj.__slots__)
    elif isinstance(obj, (list, tuple)):
        return [_plain(x) for x in obj]
    elif isinstance(obj, np.ndarray):
        return obj.tobytes() if obj.dtype == np.uint8 else obj.tolist()
    elif isinstance(obj, (bytes, bytearray)):
        return bytes(obj)
    else:
        return obj
    return {n: _plain(getattr(obj, n)) for n in names}


def test_round_trip_mcap_ros2(sample):
    path, expected = sample
    store = m.typestore()
    got = []
    with open(path / f"{path.name}_0.mcap", "rb") as stream:
        reader = make_reader(stream, validate_crcs=True, decoder_factories=[DecoderFactory()])
        for schema, channel, message, decoded in reader.iter_decoded_messages():
            got.append((channel.topic, schema.name, message.log_time, message.data))
            assert message.publish_time == message.log_time
            reference = _plain(store.deserialize_cdr(message.data, schema.name))
            assert _plain(decoded) == reference, channel.topic
    assert got == _by_time(expected)


def test_round_trip_own_reader_dir_file_and_filter(sample):
    path, expected = sample
    assert [tuple(x) for x in B.read_bag(path)] == _by_time(expected)
    single = list(B.read_bag(path / f"{path.name}_0.mcap"))
    assert [tuple(x) for x in single] == _by_time(expected)
    in_file_order = [tuple(x) for x in B.read_bag(path, log_time_order=False)]
    assert in_file_order == expected
    probes = list(B.read_bag(path, topics=["probes", "/clock"]))
    assert {x.topic for x in probes} == {"/rotor/probes", "/clock"}
    stamp, cols = m.decode_block("probes", probes[0].data)
    assert stamp == 0 and cols["t"][1] == pytest.approx(1e-4)


# --------------------------------------------------------------------------- summary / metadata


def test_summary_counts_match(sample):
    path, expected = sample
    counts = collections.Counter(x[0] for x in expected)
    info = B.bag_info(path)
    assert info.message_count == len(expected)
    assert {k: v for k, v in info.topic_counts.items() if v} == dict(counts)
    assert info.start_ns == 0 and info.end_ns == max(x[2] for x in expected)
    assert info.chunk_count > 3 and info.compression == ("zstd",)
    with open(path / f"{path.name}_0.mcap", "rb") as stream:
        summary = make_reader(stream).get_summary()
    by_channel = {summary.channels[c].topic: n
                  for c, n in summary.statistics.channel_message_counts.items()}
    assert by_channel == dict(counts)
    meta = yaml.safe_load((path / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert meta["version"] == 9 and meta["storage_identifier"] == "mcap"
    assert meta["ros_distro"] == "jazzy" and meta["relative_file_paths"] == [f"{path.name}_0.mcap"]
    assert meta["message_count"] == len(expected)
    assert meta["duration"]["nanoseconds"] == info.duration_ns
    for entry in meta["topics_with_message_count"]:
        topic = entry["topic_metadata"]
        assert entry["message_count"] == counts.get(topic["name"], 0)
        assert topic["type_description_hash"] == m.type_hash(topic["type"])
        qos = topic["offered_qos_profiles"][0]
        contract_qos = CONTRACT.by_name(topic["name"]).qos
        assert (qos["reliability"], qos["durability"], qos["depth"]) == (
            contract_qos["reliability"], contract_qos["durability"], contract_qos["depth"])
    with RosbagsReader(path) as reader:
        assert reader.duration == info.duration_ns + 1  # rosbags counts end inclusively
        qos = {c.topic: c.ext.offered_qos_profiles[0] for c in reader.connections}
    assert qos["/rotor/orbit/turbine"].reliability.name == "RELIABLE"


def test_info_text(sample):
    path, expected = sample
    text = B.info_text(path)
    assert f"Messages:          {len(expected)}" in text
    assert "Storage id:        mcap" in text
    assert "Topic: /rotor/probes | Type: sensor_msgs/msg/PointCloud2 | Count: 60 |" in text
    assert "Start:             Jan  1 1970 00:00:00.000000000 (0.000000000)" in text


def _installed(name):
    parts = name.split("/")
    return (SHARE / parts[0] / "msg" / f"{parts[-1]}.msg").read_text()


def test_schemas_are_installed_definitions(sample):
    path, _ = sample
    with open(path / f"{path.name}_0.mcap", "rb") as stream:
        summary = make_reader(stream).get_summary()
    assert {s.name for s in summary.schemas.values()} == {t.type for t in CONTRACT
                                                        if t.key in CONTRACT.record_default}
    delimiter = "\n" + "=" * 80 + "\n"
    store = m.typestore()
    for schema in summary.schemas.values():
        assert schema.encoding == "ros2msg"
        text = schema.data.decode()
        assert text == m.message_definition(schema.name)
        first, *deps = text.split(delimiter)
        assert first == _installed(schema.name)  # verbatim .msg text of the venv's share/
        for dep in deps:
            head, body = dep.split("\n", 1)
            assert head.startswith("MSG: ") and body == _installed(head[5:])
        parsed = get_types_from_msg(first, schema.name)
        assert parsed[schema.name][1] == store.fielddefs[schema.name][1]
    for channel in summary.channels.values():
        pkg, _, name = summary.schemas[channel.schema_id].name.split("/")
        hashes = json.loads((SHARE / pkg / "msg" / f"{name}.json").read_text())["type_hashes"]
        assert channel.metadata["topic_type_hash"] == hashes[0]["hash_string"]
        assert channel.message_encoding == "cdr"
        assert yaml.safe_load(channel.metadata["offered_qos_profiles"])[0]["history"] == "keep_last"


# What Jazzy's rosbag2 reads (rosbag2_storage/yaml.hpp decode for version 9, qos.cpp for
# the offered QoS): a missing key is a YAML exception in `ros2 bag info` / `play`.
JAZZY_BAG_KEYS = ["version", "storage_identifier", "duration", "starting_time", "message_count",
                  "topics_with_message_count", "compression_format", "compression_mode",
                  "relative_file_paths", "files", "custom_data", "ros_distro"]
JAZZY_TOPIC_KEYS = ["name", "type", "serialization_format", "offered_qos_profiles",
                    "type_description_hash"]
JAZZY_QOS_KEYS = {"history", "depth", "reliability", "durability", "deadline", "lifespan",
                  "liveliness", "liveliness_lease_duration", "avoid_ros_namespace_conventions"}


def _check_jazzy_metadata(info: dict, custom: dict) -> None:
    assert list(info) == JAZZY_BAG_KEYS
    assert info["version"] == 9 and info["storage_identifier"] == "mcap"
    assert set(info["duration"]) == {"nanoseconds"}
    assert set(info["starting_time"]) == {"nanoseconds_since_epoch"}
    for entry in info["topics_with_message_count"]:
        assert list(entry["topic_metadata"]) == JAZZY_TOPIC_KEYS
        assert isinstance(entry["message_count"], int)
        for qos in entry["topic_metadata"]["offered_qos_profiles"]:
            assert set(qos) == JAZZY_QOS_KEYS and set(qos["deadline"]) == {"sec", "nsec"}
    for f in info["files"]:
        assert set(f) == {"path", "starting_time", "duration", "message_count"}
    assert info["custom_data"] == custom and info["ros_distro"] == "jazzy"


def test_metadata_and_each_files_rosbag2_record_have_jazzys_fields(tmp_path):
    """metadata.yaml and every file's `rosbag2` metadata record decode with the keys
    Jazzy's rosbag2 requires; each record carries the bag's custom_data (Jazzy's writer
    stores the bag's metadata there) and each split file starts with the static
    messages (/tf_static), stamped with its first message."""
    custom = {"rotor_rub_sim.source": "test", "rotor_rub_sim.note": "two files"}
    tf = m.encode_tf_static()
    path = tmp_path / "jazzy"
    topics = list(CONTRACT.record_default) + ["tf_static"]
    expected = _write_bag(path, 40, topics=topics, split_duration=0.2, custom_data=custom,
                          static_messages={"tf_static": tf})
    meta = yaml.safe_load((path / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    _check_jazzy_metadata(meta, custom)
    assert len(meta["files"]) >= 2
    for f in meta["files"]:
        with open(path / f["path"], "rb") as stream:
            reader = make_reader(stream)
            records = [r for r in reader.iter_metadata() if r.name == "rosbag2"]
            assert len(records) == 1
            own = yaml.safe_load(records[0].metadata["serialized_metadata"])
            _check_jazzy_metadata(own, custom)
            assert own["relative_file_paths"] == [f["path"]]
            messages = [(c.topic, msg.log_time, msg.data) for _, c, msg in
                        reader.iter_messages(log_time_order=False)]
        assert messages[0] == ("/tf_static", f["starting_time"]["nanoseconds_since_epoch"], tf)
        assert [x for x in messages if x[0] == "/tf_static"] == [messages[0]]
    assert meta["message_count"] == len(expected) + len(meta["files"])


# --------------------------------------------------------------------------- split / compression


def test_split_by_size(tmp_path):
    path = tmp_path / "split"
    expected = _write_bag(path, 120, chunk_size=32 * 1024, split_size=150_000)
    meta = yaml.safe_load((path / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    files = meta["relative_file_paths"]
    assert len(files) >= 3 and files == [f"split_{i}.mcap" for i in range(len(files))]
    assert sorted(p.name for p in path.glob("*.mcap")) == sorted(files)
    assert [f["path"] for f in meta["files"]] == files
    assert sum(f["message_count"] for f in meta["files"]) == len(expected)
    got = []
    for name in files:
        info = B.bag_info(path / name)  # each file has its own summary
        assert info.message_count == next(f["message_count"] for f in meta["files"]
                                          if f["path"] == name)
        got += [tuple(x) for x in B.read_bag(path / name)]
    assert got == _by_time(expected)
    for name in files[:-1]:
        assert (path / name).stat().st_size >= 150_000
    with RosbagsReader(path) as reader:
        assert [bytes(raw) for _, _, raw in reader.messages()] == [x[3] for x in _by_time(expected)]


def test_split_by_duration(tmp_path):
    path = tmp_path / "dur"
    expected = _write_bag(path, 100, split_duration=0.25)  # 100 blocks of 10 ms = 1 s
    info = B.bag_info(path)
    assert len(info.files) == 4 and info.message_count == len(expected)
    for f in info.files:
        assert f.end_ns - f.start_ns < 250_000_000
    assert [f.start_ns for f in info.files] == [0, 250_000_000, 500_000_000, 750_000_000]


@pytest.mark.parametrize("compression", ["lz4", "none"])
def test_other_compressions(tmp_path, compression):
    path = tmp_path / compression
    expected = _write_bag(path, 20, compression=compression, chunk_size=16 * 1024)
    info = B.bag_info(path)
    assert info.compression == ("lz4",) if compression == "lz4" else ("",)
    with RosbagsReader(path) as reader:
        assert [bytes(raw) for _, _, raw in reader.messages()] == [x[3] for x in _by_time(expected)]
    assert [tuple(x) for x in B.read_bag(path)] == _by_time(expected)


def test_writer_rejects_bad_input(tmp_path):
    with pytest.raises(ValueError):
        B.BagWriter(tmp_path / "a", compression="gzip")
    for bad, field in (dict(split_size=0), "split_size"), (dict(chunk_size=0), "chunk_size"), \
            (dict(split_duration=0.0), "split_duration"):
        with pytest.raises(ValueError, match=field):
            B.BagWriter(tmp_path / "a", **bad)
        assert not (tmp_path / "a").exists()
    with B.BagWriter(tmp_path / "b", topics=["clock", ("/extra", "std_msgs/msg/String")]) as w:
        with pytest.raises(KeyError):
            w.write("/rotor/probes", 0, b"")
        assert w.write("/extra", 0, bytes(m.typestore().serialize_cdr(
            m.typestore().types["std_msgs/msg/String"](data="hi"), "std_msgs/msg/String")))
    with pytest.raises(FileExistsError):
        B.BagWriter(tmp_path / "b")
    assert [x.type for x in B.read_bag(tmp_path / "b")] == ["std_msgs/msg/String"]


# --------------------------------------------------------------------------- close


def test_close_from_signal_handler_inside_write(tmp_path):
    writer = B.BagWriter(tmp_path / "sig", topics=["clock"])
    previous = signal.signal(signal.SIGUSR1, lambda *_: writer.close())
    inner = writer._file.write

    def write_and_get_signalled(*args):
        os.kill(os.getpid(), signal.SIGUSR1)  # handler runs inside write()
        time.sleep(0.01)
        inner(*args)

    try:
        assert writer.write("clock", 0, m.encode_clock(0))
        writer._file.write = write_and_get_signalled
        assert writer.write("clock", 1, m.encode_clock(1))  # close deferred to the end
    finally:
        signal.signal(signal.SIGUSR1, previous)
    assert writer.closed and not writer.write("clock", 2, m.encode_clock(2))
    writer.close()  # idempotent
    assert [x.stamp_ns for x in B.read_bag(tmp_path / "sig")] == [0, 1]
    assert B.bag_info(tmp_path / "sig").message_count == 2


def test_close_from_signal_handler_inside_flush(tmp_path):
    """The recorder's flush timer holds the lock in the main thread; a SIGTERM handler
    closing the bag there must not deadlock (it did: CI run of stop 9)."""
    writer = B.BagWriter(tmp_path / "fl", topics=["clock"])
    previous = signal.signal(signal.SIGUSR1, lambda *_: writer.close())
    inner = writer._file.flush

    def flush_and_get_signalled():
        os.kill(os.getpid(), signal.SIGUSR1)  # handler runs inside flush()
        time.sleep(0.01)
        inner()

    try:
        assert writer.write("clock", 0, m.encode_clock(0))
        writer._file.flush = flush_and_get_signalled
        # a deadlock would hang the main thread (where signals are delivered): a
        # watchdog turns it into a failure instead of a suite timeout
        watchdog = threading.Timer(10.0, lambda: os.kill(os.getpid(), signal.SIGALRM))
        watchdog.start()
        try:
            writer.flush()  # close deferred to the end of the flush
        finally:
            watchdog.cancel()
    finally:
        signal.signal(signal.SIGUSR1, previous)
    assert writer.closed and not writer.write("clock", 1, m.encode_clock(1))
    assert B.bag_info(tmp_path / "fl").message_count == 1


def test_close_while_another_thread_writes(tmp_path):
    writer = B.BagWriter(tmp_path / "thr", topics=["clock"], chunk_size=4096)
    written = []

    def produce():
        for i in range(100_000):
            if not writer.write("clock", i, m.encode_clock(i)):
                return
            written.append(i)

    thread = threading.Thread(target=produce)
    thread.start()
    while len(written) < 2000:
        time.sleep(0.001)
    writer.close()
    thread.join(10)
    stamps = [x.stamp_ns for x in B.read_bag(tmp_path / "thr")]
    assert stamps == written  # nothing lost, nothing after close


# --------------------------------------------------------------------------- recovery

CHILD = textwrap.dedent("""
    import sys
    import numpy as np
    sys.path.insert(0, {repo!r})
    from rotor_rub_sim.bag.writer import BagWriter
    from rotor_rub_sim.wire.messages import encode_block, encode_clock
    writer = BagWriter({path!r}, topics=["probes", "clock"], chunk_size=16 * 1024)
    base = np.arange(900.0).reshape(100, 9)
    on_disk, count, i = 0, 0, 0
    while True:
        stamp = i * 10_000_000
        for topic, data in (("probes", encode_block("probes", stamp, base + i)),
                            ("clock", encode_clock(stamp))):
            writer.write(topic, stamp, data)
            count += 1
            if writer.bytes_on_disk != on_disk:  # a chunk with all `count` messages is out
                on_disk = writer.bytes_on_disk
                print(count, flush=True)
        i += 1
""")


def test_sigkill_recovery(tmp_path):
    path = tmp_path / "killed"
    env = dict(os.environ, PYTHONPATH=str(REPO))
    child = subprocess.Popen([sys.executable, "-c", CHILD.format(repo=str(REPO), path=str(path))],
                             stdout=subprocess.PIPE, text=True, env=env)
    reported = []
    deadline = time.monotonic() + 20
    try:
        while len(reported) < 8 and time.monotonic() < deadline:
            line = child.stdout.readline()
            if not line:
                break
            reported.append(int(line))
    finally:
        child.send_signal(signal.SIGKILL)
        child.wait(10)
    assert len(reported) >= 8, "child did not write chunks"
    assert not (path / "metadata.yaml").exists()
    with pytest.raises(B.BagError):
        B.bag_info(path)

    before = (path / "killed_0.mcap").read_bytes()
    result = B.recover(path)
    assert (path / "killed_0.mcap").read_bytes() == before and result.out != path
    assert len(result.files) == 1 and result.files[0].truncated
    assert result.files[0].torn_bytes > 0 or result.files[0].damage == []
    path = result.out
    got = list(B.read_bag(path, log_time_order=False))
    assert len(got) >= reported[-1]  # every message of a completed chunk survives
    base = np.arange(900.0).reshape(100, 9)
    for k, msg in enumerate(got):  # in order, nothing skipped, content intact
        i = k // 2
        assert msg.stamp_ns == i * 10_000_000
        if k % 2 == 0:
            _, cols = m.decode_block("probes", msg.data)
            np.testing.assert_array_equal(cols["x_compressor"], base[:, 1] + i)
        else:
            assert m.decode("clock", msg.data).clock.nanosec == (i * 10_000_000) % 10**9
    info = B.bag_info(path)
    assert info.message_count == len(got)
    with RosbagsReader(path) as reader:
        assert reader.message_count == len(got)
    again = B.recover(path)  # now complete: nothing written
    assert again.out is None and again.files[0].complete


def test_recover_any_truncation_point(sample, tmp_path):
    """Cut a complete file anywhere: recovery keeps a prefix of it, in order."""
    path, expected = sample
    source = (path / f"{path.name}_0.mcap").read_bytes()
    order = [x[3] for x in _by_time(expected)]  # == file order for this bag
    rng = np.random.default_rng(5)
    cuts = [3, 40, len(source) // 3, len(source) // 2, len(source) - 200, len(source) - 9]
    cuts += sorted(rng.integers(100, len(source), 6).tolist())
    kept = []
    for cut in cuts:
        bag = tmp_path / f"cut{cut}"
        bag.mkdir()
        (bag / f"cut{cut}_0.mcap").write_bytes(source[:cut])
        result = B.recover(bag).files[0]
        got = [x.data for x in B.read_bag(tmp_path / f"cut{cut}_recovered", log_time_order=False)]
        assert got == order[:len(got)] and result.message_count == len(got)
        kept.append(len(got))
    assert kept[0] == kept[1] == 0
    assert kept[4] == kept[5] == len(order)  # a cut in the summary section loses nothing
    assert 0 < kept[2] < kept[3] < len(order)
