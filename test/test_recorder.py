"""rotor_recorder and direct recording: live round trip through DDS, readers,
schemas, summary counts, signal safety, SIGKILL recovery, splitting, and
direct recording == live recording of the same blocks (and of rotor_sim)."""

import collections
import json
import re
import signal
import subprocess
import sys
import threading
import time
from contextlib import contextmanager
from pathlib import Path

import numpy as np
import pytest
import yaml

from recording_support import (REPO, NodeProcess, RosSession, contract_publishers,
                               frame_messages, ros_env, simulated_blocks,
                               stop_sim_then_recorder, wait_matched, wait_recorded)

from mcap.reader import make_reader  # noqa: E402
from mcap_ros2.decoder import DecoderFactory  # noqa: E402
from rosbags.rosbag2 import Reader as RosbagsReader  # noqa: E402

from rotor_rub_sim.wire.contract import load_contract  # noqa: E402
from rotor_rub_sim.wire import messages as m  # noqa: E402
from rotor_rub_sim.bag.metadata import BagError  # noqa: E402
from rotor_rub_sim.bag.info import bag_info  # noqa: E402
from rotor_rub_sim.bag.reader import read_bag  # noqa: E402
from rotor_rub_sim.bag.direct import write_run_bag  # noqa: E402
from rotor_rub_sim.wire.recording import dds_padded, header_stamp_ns  # noqa: E402

CONTRACT = load_contract()
SHARE = Path(sys.prefix) / "share"
TF = "/tf_static"   # written by the recorder itself, once per file (not published here)
TF_BYTES = dds_padded(m.encode_tf_static())


def _published(messages):
    """The (topic, ...) tuples that were published: all but the writer's /tf_static."""
    return [x for x in messages if x[0] != TF]
FS = 10_000.0


def _diagnostics(stamp_ns):
    return m.encode_diagnostics(stamp_ns, [{"name": "test", "hardware_id": "rotor_sim",
                                            "level": "OK", "message": "ok",
                                            "values": {"k": "v"}}])


def _publish(session, per_block, period=0.01, stop=None, sent=None):
    """Publish the blocks' messages (one block per ``period`` s); returns what was sent."""
    keys = sorted({k for blk in per_block for k, _, _ in blk} | {"diagnostics"})
    pubs = contract_publishers(session.node, keys)
    wait_matched(pubs.values())
    sent = [] if sent is None else sent
    t0 = time.monotonic()
    for i, blk in enumerate(per_block):
        if stop is not None and stop.is_set():
            break
        msgs = list(blk)
        if i % 50 == 0:
            stamp = blk[0][1]
            msgs.append(("diagnostics", stamp, _diagnostics(stamp)))
        for key, stamp, data in msgs:
            pubs[key].publish(data)
            # what a raw subscriber receives: the CDR padded to 4 bytes by RTPS
            sent.append((CONTRACT[key].name, stamp, dds_padded(data)))
        delay = t0 + (i + 1) * period - time.monotonic()
        if delay > 0:
            time.sleep(delay)
    return sent


def _record(tmp, per_block, sig=signal.SIGINT, **params):
    """Recorder subprocess + in-process publisher; stop with ``sig``. (bag, sent, rc, out)."""
    bag = tmp / "live"
    rec = NodeProcess("recorder_node", output=str(bag), status_period=0.0, **params)
    session = None
    try:
        rec.wait_for("recording")
        session = RosSession("test_publisher")
        sent = _publish(session, per_block)
        time.sleep(0.5)
        rc = rec.signal(sig)
    finally:
        rec.kill()
        if session is not None:
            session.close()
    return bag, sent, rc, rec.output


def _key(msgs):
    return sorted(msgs, key=lambda x: (x[0], x[1], x[2]))


@pytest.fixture(scope="module")
def live(tmp_path_factory):
    """One second of 550 rad/s blocks (100 x 100 samples) published to the recorder."""
    blocks, disc_z = simulated_blocks(550.0, n_blocks=100)
    per_block = frame_messages(blocks, disc_z)
    tmp = tmp_path_factory.mktemp("live")
    bag, sent, rc, out = _record(tmp, per_block)
    assert rc == 0, out
    return {"bag": bag, "sent": sent, "blocks": blocks, "disc_z": disc_z, "tmp": tmp}


def test_header_stamp_is_the_framebuilder_stamp():
    """Recorder stamp = header.stamp parsed from the CDR bytes, for every contract message."""
    blocks, disc_z = simulated_blocks(470.0, n_blocks=5)
    for blk in frame_messages(blocks, disc_z):
        for key, stamp, data in blk:
            assert header_stamp_ns(data, CONTRACT[key].type) == stamp
    assert header_stamp_ns(_diagnostics(123_456_789)) == 123_456_789


def test_round_trip_rosbags_reader_message_for_message(live):
    """What was published == what rosbags reads back (topic, stamp, bytes), in per-topic order."""
    with RosbagsReader(live["bag"]) as reader:
        got = [(c.topic, t, bytes(raw)) for c, t, raw in reader.messages()]
    tf = [g for g in got if g[0] == TF]
    got = _published(got)
    assert [g[2] for g in tf] == [TF_BYTES] and tf[0][1] == min(s[1] for s in live["sent"])
    assert len(got) == len(live["sent"])
    assert _key(got) == _key(live["sent"])
    for topic in {s[0] for s in live["sent"]}:
        assert [g for g in got if g[0] == topic] == sorted(
            [s for s in live["sent"] if s[0] == topic], key=lambda s: s[1])


def test_round_trip_mcap_reader_and_installed_schemas(live):
    """mcap + mcap_ros2 decode every message with the embedded schema, which is the
    installed .msg definition; log time = publish time = header stamp."""
    sent = collections.Counter((s[0], s[1], s[2]) for s in live["sent"])
    got = collections.Counter()
    (file,) = sorted(live["bag"].glob("*.mcap"))
    with open(file, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        for schema, channel, message, decoded in reader.iter_decoded_messages():
            if channel.topic == TF:   # tf2_msgs is not installed here: rosbags' definition
                assert decoded.transforms[0].child_frame_id == "rotor"
                assert schema.data.decode() == m.message_definition(schema.name)
                continue
            got[(channel.topic, message.log_time, message.data)] += 1
            assert message.publish_time == message.log_time
            stamp = decoded.clock if schema.name == "rosgraph_msgs/msg/Clock" \
                else decoded.header.stamp
            assert stamp.sec * 1_000_000_000 + stamp.nanosec == message.log_time
            pkg, _, name = schema.name.split("/")
            installed = (SHARE / pkg / "msg" / f"{name}.msg").read_text()
            assert schema.encoding == "ros2msg"
            assert schema.data.decode().startswith(installed)
            assert schema.data.decode() == m.message_definition(schema.name)
    assert got == sent


def test_summary_counts_match_published(live):
    """metadata.yaml and the MCAP statistics count exactly the messages published."""
    published = collections.Counter(s[0] for s in live["sent"])
    meta = yaml.safe_load((live["bag"] / "metadata.yaml").read_text())
    meta = meta["rosbag2_bagfile_information"]
    counts = {t["topic_metadata"]["name"]: t["message_count"]
              for t in meta["topics_with_message_count"]}
    assert meta["message_count"] == len(live["sent"]) + 1 and counts.pop(TF) == 1
    assert {k: v for k, v in counts.items() if v} == dict(published)
    assert bag_info(live["bag"]).topic_counts == {**counts, TF: 1}
    assert meta["custom_data"]["rotor_rub_sim.stamps"] == "header"
    qos = {t["topic_metadata"]["name"]: t["topic_metadata"]["offered_qos_profiles"][0]
           for t in meta["topics_with_message_count"]}
    for key in CONTRACT.record_default:
        topic = CONTRACT[key]
        assert qos[topic.name]["reliability"] == topic.qos["reliability"]
        assert qos[topic.name]["depth"] == topic.qos["depth"]


def test_direct_recording_equals_live_recording(live):
    """write_run_bag(blocks) writes the same messages with the same stamps as the
    recorder records from a publisher of the same blocks (diagnostics aside)."""
    direct = live["tmp"] / "direct"
    write_run_bag(live["blocks"], direct, sample_rate=FS, disc_z=live["disc_z"])
    d = [(x.topic, x.stamp_ns, x.data) for x in read_bag(direct)]
    lv = [(x.topic, x.stamp_ns, x.data) for x in read_bag(live["bag"]) if x.topic != "/diagnostics"]
    assert _key(_published(d)) == _key(_published(lv))
    # both carry the static transform once, stamped with their first message
    assert [x[2] for x in d if x[0] == TF] == [x[2] for x in lv if x[0] == TF] == [TF_BYTES]
    assert bag_info(direct).topic_counts["/diagnostics"] == 0


def test_simulate_cli_bag_hook(tmp_path):
    """``rotor-rub-sim simulate --bag DIR`` writes contiguous 100-sample blocks on the node grid."""
    bag = tmp_path / "sim"
    r = subprocess.run([sys.executable, "-m", "rotor_rub_sim.cli", "simulate", "--speed", "550",
                        "--settle", "10", "--revolutions", "20", "--bag", str(bag), "--json"],
                       capture_output=True, text=True, env=ros_env(), timeout=120)
    assert r.returncode == 0, r.stderr
    t = np.concatenate([m.decode_block("probes", x.data)[1]["t"]
                        for x in read_bag(bag, topics=["probes"])])
    assert np.allclose(np.diff(t), 1 / FS)
    k = np.rint(t * FS).astype(int)
    starts = [int(round(m.decode_block("probes", x.data)[1]["t"][0] * FS))
              for x in read_bag(bag, topics=["probes"])]
    assert all((s - 1) % 100 == 0 for s in starts[1:])  # blocks start at samples 100 j + 1
    assert len(k) == int(np.ceil(20 * 2 * np.pi / 550 * FS))
    again = subprocess.run([sys.executable, "-m", "rotor_rub_sim.cli", "simulate", "--speed",
                            "550", "--bag", str(bag)], capture_output=True, text=True, timeout=60)
    assert again.returncode == 2 and "exists" in again.stderr


@contextmanager
def _recorder_while_publishing(bag, per_block, n_sent: int, **params):
    """A recorder subprocess and a publisher thread (one block per 5 ms); yields
    (recorder, sent) once ``n_sent`` messages are out (or 20 s passed) and the publisher
    keeps going; on exit stops the publisher and kills a recorder still running."""
    rec = NodeProcess("recorder_node", output=str(bag), status_period=0.0, **params)
    session, stop, sent, pub = None, threading.Event(), [], None
    try:
        rec.wait_for("recording")
        session = RosSession("test_publisher")
        pub = threading.Thread(target=_publish, args=(session, per_block),
                               kwargs={"period": 0.005, "stop": stop, "sent": sent})
        pub.start()
        deadline = time.monotonic() + 20
        while len(sent) < n_sent and time.monotonic() < deadline:
            time.sleep(0.02)
        yield rec, sent
    finally:
        stop.set()
        if pub is not None:
            pub.join()
        rec.kill()
        if session is not None:
            session.close()


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_signal_mid_run_leaves_complete_bag(tmp_path, sig):
    """SIGINT / SIGTERM while messages flow: exit 0, every file has its summary, counts agree."""
    blocks, disc_z = simulated_blocks(650.0, n_blocks=400)
    per_block = frame_messages(blocks, disc_z)
    bag = tmp_path / "sig"
    with _recorder_while_publishing(bag, per_block, 600) as (rec, sent):
        assert rec.signal(sig) == 0, rec.output
    info = bag_info(bag)  # raises BagError if a summary is missing
    assert 0 < info.message_count <= len(sent)
    meta = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert meta["message_count"] == info.message_count
    with RosbagsReader(bag) as reader:
        assert reader.message_count == info.message_count
        assert sum(1 for _ in reader.messages()) == info.message_count
    sent_set = {(s[0], s[2]) for s in sent}
    assert all((x.topic, x.data) in sent_set for x in read_bag(bag) if x.topic != TF)


def test_sigkill_leaves_recoverable_bag(tmp_path):
    """SIGKILL: no summary / metadata; ``rotor-rub-sim bag recover`` keeps every complete
    chunk (flushed every 0.2 s) and the bag reads again."""
    blocks, disc_z = simulated_blocks(550.0, n_blocks=300)
    per_block = frame_messages(blocks, disc_z)
    bag = tmp_path / "killed"
    with _recorder_while_publishing(bag, per_block, 1200, flush_period=0.2) as (rec, sent):
        time.sleep(0.3)  # at least one flush after that
        rec.proc.kill()
        rec.wait()
    assert not (bag / "metadata.yaml").exists()
    with pytest.raises(BagError):
        bag_info(bag)
    before = {p.name: p.read_bytes() for p in bag.iterdir()}
    r = subprocess.run([sys.executable, "-m", "rotor_rub_sim.cli", "bag", "recover", str(bag),
                        "--json"], capture_output=True, text=True, timeout=60)
    assert r.returncode == 0, r.stderr
    assert {p.name: p.read_bytes() for p in bag.iterdir()} == before  # original untouched
    report = json.loads(r.stdout)
    out = Path(report["out"])
    assert out == tmp_path / "killed_recovered"
    assert not report["files"][0]["complete"] and report["files"][0]["messages"] > 0
    info = bag_info(out)
    assert info.message_count == report["files"][0]["messages"]
    sent_set = {(s[0], s[1], s[2]) for s in sent}
    got = [(x.topic, x.stamp_ns, x.data) for x in read_bag(out)]
    assert all(g in sent_set for g in _published(got)) and [g for g in got if g[0] == TF]
    with RosbagsReader(out) as reader:
        assert reader.message_count == len(got)
    r = subprocess.run([sys.executable, "-m", "rotor_rub_sim.cli", "bag", "info", str(out)],
                       capture_output=True, text=True, timeout=60)
    assert r.returncode == 0 and f"Messages:          {len(got)}" in r.stdout


def test_split_by_duration_and_lz4(tmp_path):
    """split_duration: several complete .mcap files (lz4), nothing lost across the splits."""
    blocks, disc_z = simulated_blocks(470.0, n_blocks=60)
    bag, sent, rc, out = _record(tmp_path, frame_messages(blocks, disc_z),
                                 split_duration=0.2, compression="lz4")
    assert rc == 0, out
    info = bag_info(bag)
    assert len(info.files) >= 3
    assert info.compression == ("lz4",)
    got = [(x.topic, x.stamp_ns, x.data) for x in read_bag(bag)]
    assert _key(_published(got)) == _key(sent)
    assert len([g for g in got if g[0] == TF]) == len(info.files)   # one per file


SIM_NODE = REPO / "rotor_rub_sim" / "nodes" / "sim_node.py"


@pytest.mark.skipif(not SIM_NODE.exists(), reason="rotor_sim not written yet")
def test_recording_rotor_sim_equals_direct_simulation(tmp_path):
    """Recording the live rotor_sim node gives the samples, stamps and keyphasor marks the
    core gives for the same sample range (the node's block lengths follow its pacing,
    so blocks are compared sample by sample, not message by message)."""
    bag = tmp_path / "sim"
    rec = NodeProcess("recorder_node", output=str(bag), status_period=0.25,
                      topics=["probes", "contact_forces", "keyphasor", "clock"])
    sim = None
    try:
        rec.wait_for("recording")
        sim = NodeProcess("sim_node", speed=550.0, rate_factor=1.0)
        sim.wait_for("simulating")
        wait_recorded(rec, sim, 0, 20)  # discovery can take seconds on a loaded machine
        time.sleep(1.5)
        stop_sim_then_recorder(sim, rec)
    finally:
        rec.kill()
        if sim is not None:
            sim.kill()
    probes = [m.decode_block("probes", x.data) for x in read_bag(bag, topics=["probes"])]
    assert probes, rec.output + (sim.output if sim else "")
    t = np.concatenate([c["t"] for _, c in probes])
    k = np.rint(t * FS).astype(np.int64)
    assert np.all(np.diff(k) == 1)  # no gap, no overlap
    for stamp, cols in probes:
        assert stamp == int(round(cols["t"][0] * 1e9))
    from rotor_rub_sim.core.params import default_params
    from rotor_rub_sim.core.simulator import PROBE_CHANNELS, Simulator
    core = Simulator(default_params(), 550.0, FS)
    core.advance(int(k[0]) - 1, record=False)
    ref = core.advance(len(k))
    assert np.array_equal(np.rint(ref.t * FS).astype(np.int64), k)
    got = np.column_stack([np.concatenate([c[n] for _, c in probes]) for n in PROBE_CHANNELS])
    np.testing.assert_allclose(got, ref.probes, rtol=1e-7, atol=1e-12)
    # marks of the last block are published after its probes: a stop in between drops
    # them, so compare the marks up to the start of the last recorded block. Each topic
    # starts recording when DDS discovery has matched it (topic by topic, the keyphasor
    # can come a few blocks after the probes on a loaded machine): from the first
    # recorded mark on, every mark of the core must be there, none missing or extra
    lo, hi = (k[0] - 1) / FS * 1e9, (probes[-1][0] - 1)
    keys = [x.stamp_ns for x in read_bag(bag, topics=["keyphasor"]) if lo < x.stamp_ns <= hi]
    assert keys and keys[0] - lo < 2e9, (keys[:1], lo)    # matched within 2 s of the probes
    want = [int(round(v * 1e9)) for v in ref.keyphasor if keys[0] - 2 <= v * 1e9 <= hi]
    assert len(keys) == len(want) > 0
    np.testing.assert_allclose(keys, want, rtol=0, atol=2)


def test_stamp_source_receive_uses_wall_clock(tmp_path):
    """stamp_source:=receive stores the wall-clock receive time (as ros2 bag record does);
    the bytes are unchanged."""
    blocks, disc_z = simulated_blocks(550.0, n_blocks=20)
    before = time.time_ns()
    bag, sent, rc, out = _record(tmp_path, frame_messages(blocks, disc_z), stamp_source="receive")
    after = time.time_ns()
    assert rc == 0, out
    got = list(read_bag(bag))
    assert sorted(x.data for x in got if x.topic != TF) == sorted(s[2] for s in sent)
    assert all(before < x.stamp_ns < after for x in got)
    meta = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert meta["custom_data"]["rotor_rub_sim.stamps"] == "receive"


def test_double_signal_closes_the_bag_once(tmp_path):
    """SIGINT twice and a SIGTERM while messages flow (ros2 launch's Ctrl-C): exit 0, no
    traceback, one closed bag whose metadata.yaml agrees with the MCAP summaries."""
    blocks, disc_z = simulated_blocks(650.0, n_blocks=400)
    per_block = frame_messages(blocks, disc_z)
    bag = tmp_path / "twice"
    with _recorder_while_publishing(bag, per_block, 600) as (rec, sent):
        for sig, delay in ((signal.SIGINT, 0.0), (signal.SIGINT, 0.0), (signal.SIGTERM, 0.05)):
            time.sleep(delay)
            rec.proc.send_signal(sig)
        assert rec.wait(20) == 0, rec.output
    assert "Traceback" not in rec.output, rec.output
    assert rec.output.count("messages written") == 1, rec.output
    info = bag_info(bag)
    meta = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert 0 < meta["message_count"] == info.message_count <= len(sent)


def test_gaps_stalls_and_vanished_publishers_are_reported(tmp_path):
    """Issue 15 item 5: blocks and keyphasor marks missing from the stream are counted
    (recorder WARN, custom_data, final line and ``bag info``); data that stops and a
    publisher that disappears give a WARN."""
    blocks, disc_z = simulated_blocks(550.0, n_blocks=100)
    per_block = frame_messages(blocks, disc_z)
    dropped_marks = 0
    for i in (30, 31, 32):  # three probe blocks lost
        per_block[i] = [x for x in per_block[i] if x[0] != "probes"]
    for i in range(60, 64):  # the keyphasor marks of four blocks lost
        dropped_marks += sum(1 for x in per_block[i] if x[0] == "keyphasor")
        per_block[i] = [x for x in per_block[i] if x[0] != "keyphasor"]
    assert dropped_marks >= 3
    bag = tmp_path / "gaps"
    rec = NodeProcess("recorder_node", output=str(bag), status_period=1.0, stall_timeout=1.0)
    session = None
    try:
        rec.wait_for("recording")
        session = RosSession("test_publisher")
        _publish(session, per_block)
        rec.wait_for("/rotor/probes: no message for", timeout=10)
        session.close()
        session = None
        rec.wait_for("/rotor/probes: no publisher any more", timeout=10)
        assert rec.signal(signal.SIGINT) == 0, rec.output
    finally:
        rec.kill()
        if session is not None:
            session.close()
    out = rec.output
    assert re.search(r"WARN.*new gap\(s\) in /rotor/probes: \d+ blocks, 1 gap\(s\) "
                     r"\(300 samples missing\)", out), out
    assert "gaps: /rotor/probes: 97 blocks, 1 gap(s) (300 samples missing)" in out, out  # final
    assert "/rotor/keyphasor: " in out and f"({dropped_marks} marks missing)" in out
    meta = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    cont = json.loads(meta["custom_data"]["rotor_rub_sim.continuity"])
    assert cont["/rotor/probes"]["gaps"] == 1 and cont["/rotor/probes"]["missing"] == 300
    assert cont["/rotor/keyphasor"]["missing"] == dropped_marks
    assert cont["/rotor/contact/forces"]["gaps"] == 0
    r = subprocess.run([sys.executable, "-m", "rotor_rub_sim.cli", "bag", "info", str(bag),
                        "--json"], capture_output=True, text=True, timeout=60)
    assert r.returncode == 0, r.stderr
    info = json.loads(r.stdout)["continuity"]
    assert info["/rotor/probes"]["missing"] == 300
    assert len(info["/rotor/probes"]["gap_times_s"]) == 1
    assert info["/rotor/keyphasor"]["missing"] == dropped_marks
