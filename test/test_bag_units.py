"""Hand-computed checks of the bag layer's small parts: per-file statistics, the
metadata mapping, QoS entries, topic forms, the writer's bookkeeping and split rule,
the info formatting. Fast (no simulation), so the bag group's mutation run can use
them on every mutant."""
from pathlib import Path

import pytest
import yaml

from rotor_rub_sim.bag import info as I
from rotor_rub_sim.bag import metadata as M
from rotor_rub_sim.bag.reader import read_bag
from rotor_rub_sim.bag.writer import BagWriter

STRING = ("/extra", "std_msgs/msg/String")


def _string(text: str) -> bytes:
    """CDR of std_msgs/String by hand: encapsulation (CDR LE), uint32 length incl. NUL."""
    raw = text.encode() + b"\0"
    return b"\x00\x01\x00\x00" + len(raw).to_bytes(4, "little") + raw


# --------------------------------------------------------------------------- statistics

def test_file_stats_out_of_order_stamps():
    s = M.FileStats("b_0.mcap")
    assert s.duration_ns == 0
    for topic, stamp in (("/a", 50), ("/b", 30), ("/a", 90), ("/a", 70)):
        s.add(topic, stamp)
    assert (s.start_ns, s.end_ns, s.message_count, s.duration_ns) == (30, 90, 4, 60)
    assert s.topic_counts == {"/a": 3, "/b": 1}
    one = M.FileStats("c")
    one.add("/a", 7)
    assert (one.start_ns, one.end_ns, one.duration_ns) == (7, 7, 0)


def test_time_span_skips_empty_files():
    a, b, empty = M.FileStats("a"), M.FileStats("b"), M.FileStats("e")
    a.add("/x", 100)
    a.add("/x", 200)
    b.add("/x", 150)
    b.add("/x", 400)
    assert M.time_span([empty, a, b]) == (100, 400)
    assert M.time_span([empty]) == (0, 0) and M.time_span([]) == (0, 0)


def test_bag_metadata_counts_per_topic_over_files():
    a, b = M.FileStats("bag_0.mcap"), M.FileStats("bag_1.mcap")
    for stamp in (10, 20):
        a.add("/x", stamp)
    b.add("/y", 35)
    topics = [M.TopicSpec("/x", "t/msg/X"), M.TopicSpec("/y", "t/msg/Y"),
              M.TopicSpec("/z", "t/msg/Z")]
    meta = M.bag_metadata(topics, [a, b], {"k": "v"})
    counts = {e["topic_metadata"]["name"]: e["message_count"]
              for e in meta["topics_with_message_count"]}
    assert counts == {"/x": 2, "/y": 1, "/z": 0}
    assert meta["message_count"] == 3
    assert meta["duration"] == {"nanoseconds": 25}
    assert meta["starting_time"] == {"nanoseconds_since_epoch": 10}
    assert meta["relative_file_paths"] == ["bag_0.mcap", "bag_1.mcap"]
    assert [(f["path"], f["starting_time"]["nanoseconds_since_epoch"],
             f["duration"]["nanoseconds"], f["message_count"]) for f in meta["files"]] == [
        ("bag_0.mcap", 10, 10, 2), ("bag_1.mcap", 35, 0, 1)]
    assert meta["custom_data"] == {"k": "v"} and M.bag_metadata(topics, [a])["custom_data"] is None
    assert (meta["version"], meta["storage_identifier"], meta["ros_distro"]) == (9, "mcap", "jazzy")


def test_offered_qos_infinite_is_int64_max_ns():
    """rmw's infinite duration is INT64_MAX ns, written as sec / nsec."""
    q = M.offered_qos({"reliability": "best_effort", "depth": 3})
    for key in ("deadline", "lifespan", "liveliness_lease_duration"):
        assert q[key]["sec"] * 10**9 + q[key]["nsec"] == 2**63 - 1
        assert 0 <= q[key]["nsec"] < 10**9
    assert (q["reliability"], q["durability"], q["depth"], q["history"]) == (
        "best_effort", "volatile", 3, "keep_last")
    d = M.offered_qos({})
    assert (d["reliability"], d["durability"], d["depth"]) == ("reliable", "volatile", 10)
    assert d["liveliness"] == "automatic" and d["avoid_ros_namespace_conventions"] is False


def test_split_index_sorts_numerically():
    names = [Path(p) for p in ("b_10.mcap", "b_2.mcap", "other.mcap", "b_0.mcap")]
    assert [p.name for p in sorted(names, key=M.split_index)] == [
        "other.mcap", "b_0.mcap", "b_2.mcap", "b_10.mcap"]
    assert M.split_index(Path("b_3.mcap")) == (3, "b_3.mcap")


def test_mcap_files_without_metadata_and_errors(tmp_path):
    bag = tmp_path / "b"
    bag.mkdir()
    with pytest.raises(M.BagError, match="no .mcap files"):
        M.mcap_files(bag)
    with pytest.raises(FileNotFoundError):
        M.mcap_files(tmp_path / "missing")
    for name in ("b_10.mcap", "b_2.mcap"):
        (bag / name).write_bytes(b"")
    assert [p.name for p in M.mcap_files(bag)] == ["b_2.mcap", "b_10.mcap"]
    assert M.mcap_files(bag / "b_2.mcap") == [bag / "b_2.mcap"]
    (bag / "metadata.yaml").write_text(": not yaml : [")
    assert M.read_metadata(bag) is None
    assert [p.name for p in M.mcap_files(bag)] == ["b_2.mcap", "b_10.mcap"]
    (bag / "metadata.yaml").write_text(yaml.safe_dump(
        {"rosbag2_bagfile_information": {"relative_file_paths": ["x/b_10.mcap"]}}))
    assert M.mcap_files(bag) == [bag / "b_10.mcap"]


# --------------------------------------------------------------------------- writer

def test_topic_forms_and_their_qos(tmp_path):
    qos = {"reliability": "best_effort", "durability": "transient_local", "depth": 4}
    with BagWriter(tmp_path / "t", topics=[("/a", "std_msgs/msg/String", qos),
                                           ["/b", "std_msgs/msg/String"]]) as w:
        assert [t.name for t in w.topics] == ["/a", "/b"]
        a, b = w.topics
        assert (a.offered_qos[0]["reliability"], a.offered_qos[0]["durability"],
                a.offered_qos[0]["depth"]) == ("best_effort", "transient_local", 4)
        assert (b.offered_qos[0]["reliability"], b.offered_qos[0]["depth"]) == ("reliable", 10)
    meta = yaml.safe_load((tmp_path / "t" / "metadata.yaml").read_text())
    entries = meta["rosbag2_bagfile_information"]["topics_with_message_count"]
    assert entries[0]["topic_metadata"]["offered_qos_profiles"][0]["depth"] == 4
    for bad in [("/a",), ("/a", "std_msgs/msg/String", qos, "extra"), 42]:
        with pytest.raises(TypeError, match="cannot make a bag topic"):
            BagWriter(tmp_path / "bad", topics=[bad])
    with pytest.raises(ValueError, match="given twice"):
        BagWriter(tmp_path / "bad", topics=[STRING, STRING])
    with pytest.raises(ValueError, match="at least one topic"):
        BagWriter(tmp_path / "bad", topics=[])
    assert not (tmp_path / "bad").exists()


def test_writer_bookkeeping_across_a_duration_split(tmp_path):
    """split_duration 1 s: a stamp exactly 1 s after the file's first opens the next file,
    1 ns less does not."""
    w = BagWriter(tmp_path / "d", topics=[STRING], split_duration=1.0)
    assert (w.files, w.message_count, w.closed) == (["d_0.mcap"], 0, False)
    t0 = 5 * 10**9
    for stamp in (t0, t0 + 10**9 - 1):
        assert w.write("/extra", stamp, _string("a"))
    assert w.files == ["d_0.mcap"] and w.message_count == 2
    assert w.write("/extra", t0 + 10**9, _string("b"))        # exactly 1 s: new file
    assert w.files == ["d_0.mcap", "d_1.mcap"] and w.message_count == 3
    assert [f["message_count"] for f in w.metadata()["files"]] == [2]   # closed files only
    assert w.write("/extra", t0 + 2 * 10**9 - 1, _string("c"))
    assert w.files == ["d_0.mcap", "d_1.mcap"]
    w.close()
    assert w.closed and w.files == ["d_0.mcap", "d_1.mcap"] and w.message_count == 4
    assert w.bytes_on_disk == 0
    assert w.write("/extra", t0 + 3 * 10**9, _string("late")) is False
    w.close()                                                    # idempotent
    meta = yaml.safe_load((tmp_path / "d" / "metadata.yaml").read_text())
    files = meta["rosbag2_bagfile_information"]["files"]
    assert [(f["path"], f["message_count"], f["duration"]["nanoseconds"]) for f in files] == [
        ("d_0.mcap", 2, 10**9 - 1), ("d_1.mcap", 2, 10**9 - 1)]
    assert [m.stamp_ns for m in read_bag(tmp_path / "d")] == [
        t0, t0 + 10**9 - 1, t0 + 10**9, t0 + 2 * 10**9 - 1]


def test_writer_size_split_and_static_messages(tmp_path):
    """split_size 1 byte: every write after the first of a file (checked before the write,
    once the file has a message) opens a new file; the static message leads each file."""
    static = _string("frames")
    with BagWriter(tmp_path / "s", topics=[STRING, ("/static", "std_msgs/msg/String")],
                   split_size=1, chunk_size=1, static_messages={"/static": static}) as w:
        for k in range(3):
            w.write("/extra", 100 + k, _string(str(k)))
            assert w.bytes_on_disk > 0 and len(w.files) == k + 1
    msgs = [(m.topic, m.stamp_ns, bytes(m.data)) for m in read_bag(tmp_path / "s")]
    assert msgs == [x for k in range(3) for x in (("/static", 100 + k, static),
                                                  ("/extra", 100 + k, _string(str(k))))]
    assert w.files == ["s_0.mcap", "s_1.mcap", "s_2.mcap"] and w.message_count == 6


def test_close_from_another_thread_closes_at_once(tmp_path):
    """Only a close from inside this thread's own write is deferred: a close from a thread
    that never wrote finishes the bag before it returns."""
    import threading
    w = BagWriter(tmp_path / "c", topics=[STRING])
    w.write("/extra", 1, _string("x"))
    t = threading.Thread(target=w.close)
    t.start()
    t.join(10)
    assert w.closed and (tmp_path / "c" / "metadata.yaml").is_file()
    assert [m.stamp_ns for m in read_bag(tmp_path / "c")] == [1]


# --------------------------------------------------------------------------- info

@pytest.mark.parametrize("size, text", [
    (0, "0 B"), (1023, "1023 B"), (1024, "1.0 KiB"), (1536, "1.5 KiB"),
    (5 * 2**20, "5.0 MiB"), (3 * 2**30 + 2**29, "3.5 GiB"), (2**40, "1024.0 GiB")])
def test_format_size(size, text):
    assert I._format_size(size) == text


def test_format_stamp():
    assert I._format_stamp(1_500_000_000) == "Jan  1 1970 00:00:01.500000000 (1.500000000)"
    # 1 700 000 000 s = 2023-11-14 22:13:20 UTC
    assert I._format_stamp(1_700_000_000_123_456_789) == (
        "Nov 14 2023 22:13:20.123456789 (1700000000.123456789)")


def test_bag_info_totals_over_files():
    a = M.FileStats("b_0.mcap", 10, 40, 3, {"/x": 2, "/y": 1}, 1000, 2, ("zstd",))
    b = M.FileStats("b_1.mcap", 50, 90, 2, {"/x": 2}, 500, 1, ("", "zstd"))
    info = I.BagInfo(Path("b"), [a, b], [M.TopicSpec("/x", "T"), M.TopicSpec("/y", "T"),
                                         M.TopicSpec("/z", "T")])
    assert info.message_count == 5
    assert info.topic_counts == {"/x": 4, "/y": 1, "/z": 0}
    assert (info.start_ns, info.end_ns, info.duration_ns) == (10, 90, 80)
    assert (info.size_bytes, info.chunk_count, info.compression) == (1500, 3, ("", "zstd"))


# --------------------------------------------------------------------------- damage

from rotor_rub_sim.bag import BagError  # noqa: E402
from rotor_rub_sim.bag.reader import file_layout  # noqa: E402
from rotor_rub_sim.bag.recover import recover, recovery_lines  # noqa: E402
from rotor_rub_sim.bag.scan import MAGIC, scan_file  # noqa: E402

TOPICS = [STRING, ("/other", "std_msgs/msg/String")]


@pytest.fixture(scope="module")
def small_bag(tmp_path_factory):
    """120 messages on two topics (every third on /other), stamps 1000 + 10 k ns,
    uncompressed ~600-byte chunks: a dozen chunks; with its messages and a scan."""
    path = tmp_path_factory.mktemp("small") / "s"
    sent = []
    with BagWriter(path, topics=TOPICS, compression="none", chunk_size=600) as w:
        for k in range(120):
            topic = "/other" if k % 3 == 0 else "/extra"
            w.write(topic, 1000 + 10 * k, _string(f"message {k:03d}"))
            sent.append((topic, 1000 + 10 * k, _string(f"message {k:03d}")))
    return path, sent, scan_file(path / "s_0.mcap")


def _copy(small_bag, tmp_path, edit, truncate=None):
    src, _, _ = small_bag
    data = bytearray((src / "s_0.mcap").read_bytes())
    edit(data)
    bag = tmp_path / "d"
    bag.mkdir()
    (bag / "s_0.mcap").write_bytes(bytes(data[:truncate]))
    (bag / "metadata.yaml").write_bytes((src / "metadata.yaml").read_bytes())
    return bag


def _sent_in(chunk, sent):
    return [m for m in sent if chunk.start_ns <= m[1] <= chunk.end_ns]


def test_scan_of_an_intact_file(small_bag):
    path, sent, scan = small_bag
    assert scan.ok and scan.magic_ok and scan.summary_ok and not scan.damage
    assert scan.torn_tail == 0 and scan.lost_counts() == {}
    assert len(scan.chunks) >= 8
    assert scan.statistics.chunk_count == len(scan.chunks)
    by_topic = {scan.topic(c): n for c, n in scan.salvaged_counts().items()}
    assert by_topic == {"/other": 40, "/extra": 80}
    # the chunks partition the messages in order: consecutive stamp ranges
    assert scan.chunks[0].start_ns == 1000 and scan.chunks[-1].end_ns == 1000 + 10 * 119
    assert sum(len(_sent_in(c, sent)) for c in scan.chunks) == 120
    for c in scan.chunks:
        assert sum(c.counts.values()) == len(_sent_in(c, sent))
    assert scan.topic(999) == "<channel 999>"
    layout = file_layout(path / "s_0.mcap", (path / "s_0.mcap").read_bytes())
    assert layout.magic_ok and layout.summary_ok
    assert [(c.offset, c.end) for c in layout.chunks] == [(c.offset, c.end) for c in scan.chunks]


def test_flipped_chunk_data_loses_exactly_that_chunk(small_bag, tmp_path):
    _, sent, scan = small_bag
    bad = scan.chunks[3]
    bag = _copy(small_bag, tmp_path, lambda d: d.__setitem__(
        slice(bad.end - 20, bad.end - 4), bytes(b ^ 0xFF for b in d[bad.end - 20:bad.end - 4])))
    s = scan_file(bag / "s_0.mcap")
    (damage,) = s.damage
    assert (damage.offset, damage.end, damage.reason) == (
        bad.offset, bad.end, "chunk fails its CRC / decompression")
    assert (damage.start_ns, damage.end_ns) == (bad.start_ns, bad.end_ns)
    assert damage.counts == bad.counts                      # from its message indexes
    assert s.lost_counts() == {c: n for c, n in bad.counts.items()}
    assert not s.ok and s.summary_ok and s.torn_tail == 0
    lost = _sent_in(bad, sent)
    kept = [m for m in sent if m not in lost]
    with pytest.raises(BagError, match="damaged bag"):
        list(read_bag(bag))
    seen = []
    got = [(m.topic, m.stamp_ns, bytes(m.data)) for m in
           read_bag(bag, on_damage=lambda f, d, sc: seen.append((d.offset, d.end)))]
    assert got == kept and seen == [(bad.offset, bad.end)]
    result = recover(bag, tmp_path / "out")
    assert [(m.topic, m.stamp_ns, bytes(m.data)) for m in read_bag(tmp_path / "out")] == kept
    (f,) = result.files
    assert f.message_count == len(kept) and not f.complete and f.truncated
    assert f.lost == {t: sum(1 for m in lost if m[0] == t) for t in {m[0] for m in lost}}
    lines = recovery_lines(result)
    assert lines[0].startswith(f"s_0.mcap: {len(kept)} messages salvaged, {len(lost)} "
                               "messages lost (")
    assert lines[1].startswith(f"  damaged: s_0.mcap bytes {bad.offset}..{bad.end} (log time")
    assert lines[-1].startswith(f"recovered bag -> {tmp_path / 'out'} ({len(kept)} messages)")


def test_intact_bag_is_not_recovered(small_bag, tmp_path):
    path, _, _ = small_bag
    result = recover(path, tmp_path / "never")
    assert result.out is None and not (tmp_path / "never").exists()
    assert recovery_lines(result) == [f"{path}: complete, every chunk CRC-valid; nothing written",
                                      "s_0.mcap: 120 messages, complete"]


def test_damaged_record_header_resyncs_on_the_next_chunk(small_bag, tmp_path):
    """A chunk's opcode overwritten: no record there; the walk resumes at the next chunk
    whose CRC is good (the message indexes of the lost chunk are skipped with it)."""
    _, sent, scan = small_bag
    bad, nxt = scan.chunks[2], scan.chunks[3]
    bag = _copy(small_bag, tmp_path, lambda d: d.__setitem__(bad.offset, 0xEE))
    s = scan_file(bag / "s_0.mcap")
    (damage,) = s.damage
    assert (damage.offset, damage.end) == (bad.offset, nxt.offset)
    assert damage.reason == "unreadable record (damaged record header)"
    assert (damage.start_ns, damage.end_ns) == (bad.start_ns, bad.end_ns)   # chunk index
    assert [c.offset for c in s.chunks] == [c.offset for c in scan.chunks if c is not bad]


def test_cut_at_a_chunk_boundary_with_a_damaged_chunk_counts_from_its_indexes(small_bag,
                                                                             tmp_path):
    """No summary (the file ends where chunk 5 began), chunk 4 damaged: its message
    indexes still say what was lost; nothing is torn."""
    _, sent, scan = small_bag
    bad, cut = scan.chunks[4], scan.chunks[5].offset
    bag = _copy(small_bag, tmp_path, lambda d: d.__setitem__(bad.end - 10, d[bad.end - 10] ^ 1),
                truncate=cut)
    s = scan_file(bag / "s_0.mcap")
    assert not s.summary_ok and s.statistics is None and s.torn_tail == 0
    (damage,) = s.damage
    assert damage.counts == bad.counts and s.lost_counts() == bad.counts
    assert len(s.chunks) == 4


def test_flipped_magic_and_a_clean_cut_lose_an_unknown_number(small_bag, tmp_path):
    """No summary, no damaged chunk, only a bad magic: nothing says what the file held
    beyond the cut, so the loss is unknown (None), not zero."""
    _, sent, scan = small_bag
    cut = scan.chunks[5].offset
    bag = _copy(small_bag, tmp_path, lambda d: d.__setitem__(1, d[1] ^ 0xFF), truncate=cut)
    s = scan_file(bag / "s_0.mcap")
    assert [(d.offset, d.end, d.reason) for d in s.damage] == [(0, len(MAGIC), "bad file magic")]
    assert s.torn_tail == 0 and s.lost_counts() is None and len(s.chunks) == 5
    result = recover(bag, tmp_path / "out")
    assert result.files[0].lost is None
    assert "unknown number of messages lost" in recovery_lines(result)[0]
    kept = [m for c in scan.chunks[:5] for m in _sent_in(c, sent)]
    assert [(m.topic, m.stamp_ns, bytes(m.data)) for m in read_bag(tmp_path / "out")] == kept


def test_torn_tail(small_bag, tmp_path):
    _, sent, scan = small_bag
    mid = (scan.chunks[6].offset + scan.chunks[6].end) // 2
    bag = _copy(small_bag, tmp_path, lambda d: None, truncate=mid)
    s = scan_file(bag / "s_0.mcap")
    assert s.torn_tail == mid - scan.chunks[6].offset
    assert [(d.offset, d.end) for d in s.damage] == [(scan.chunks[6].offset, mid)]
    assert "torn tail" in s.damage[0].reason and s.lost_counts() is None


def test_record_shorter_than_a_chunk_header_is_damage_not_a_crash(tmp_path):
    """MAGIC, then a record with the chunk opcode and 39 content bytes (one fewer than a
    chunk's fixed fields) ending the file: a damaged record, the scan does not raise."""
    f = tmp_path / "x.mcap"
    f.write_bytes(MAGIC + b"\x06" + (39).to_bytes(8, "little") + bytes(39))
    s = scan_file(f)
    assert [(d.offset, d.end, d.reason) for d in s.damage] == [
        (8, 56, "chunk fails its CRC / decompression")]
    assert s.chunks == [] and s.torn_tail == 0


def test_empty_file_reads_nothing(tmp_path):
    f = tmp_path / "e_0.mcap"
    f.write_bytes(b"")
    assert list(read_bag(f)) == []
    assert scan_file(f).damage == [] and not scan_file(f).magic_ok


def test_log_time_order_across_overlapping_chunks(tmp_path):
    """Stamps written out of order (two interleaved clocks), so chunks overlap in time:
    read back in log-time order, ties in file order; file order on request."""
    stamps = [s for k in range(60) for s in (1000 + 10 * k, 1300 + 10 * k)]
    with BagWriter(tmp_path / "o", topics=[STRING], compression="none", chunk_size=400) as w:
        for i, s in enumerate(stamps):
            w.write("/extra", s, _string(f"{i:03d}"))
    assert len(scan_file(tmp_path / "o" / "o_0.mcap").chunks) >= 4
    got = [(m.stamp_ns, bytes(m.data)) for m in read_bag(tmp_path / "o")]
    want = sorted(((s, _string(f"{i:03d}")) for i, s in enumerate(stamps)),
                  key=lambda x: (x[0], x[1]))
    assert got == want
    assert [m.stamp_ns for m in read_bag(tmp_path / "o", log_time_order=False)] == stamps


def test_reading_decodes_chunks_only_as_needed(small_bag, monkeypatch):
    """The log-time merge decodes a chunk only when it may hold the next message: the
    first message of a bag whose chunks follow each other in time costs one chunk, the
    message after the first chunk's last one the second chunk, and so on."""
    import rotor_rub_sim.bag.reader as R
    path, sent, scan = small_bag
    decoded = []
    real = R._messages

    def counting(buf, chunk):
        decoded.append(chunk.offset)
        return real(buf, chunk)
    monkeypatch.setattr(R, "_messages", counting)
    it = read_bag(path)
    assert next(it).stamp_ns == 1000 and decoded == [scan.chunks[0].offset]
    per_chunk = sum(scan.chunks[0].counts.values())
    for _ in range(per_chunk):          # past the first chunk: the second is decoded
        next(it)
    assert decoded == [scan.chunks[0].offset, scan.chunks[1].offset]
    assert len(list(it)) == 120 - per_chunk - 1 and len(decoded) == len(scan.chunks)


def test_summary_without_crc_that_does_not_parse_is_ignored(small_bag, tmp_path):
    """Footer summary CRC 0 (none written) and a summary that does not decode (a byte of
    the schema name flipped to invalid UTF-8): no summary, the chunks are still found."""
    _, _, scan = small_bag
    summary_start = scan.chunks[-1].end

    def edit(d):
        size = len(d)
        d[size - 12:size - 8] = bytes(4)                 # footer's summary_crc
        start = int.from_bytes(d[size - 37 + 9: size - 37 + 17], "little")
        assert start >= summary_start
        d[start + 15] ^= 0xFF
    bag = _copy(small_bag, tmp_path, edit)
    s = scan_file(bag / "s_0.mcap")
    assert not s.summary_ok and s.statistics is None
    assert [c.offset for c in s.chunks] == [c.offset for c in scan.chunks]
    assert sum(s.salvaged_counts().values()) == 120


def test_damage_size_and_description():
    from rotor_rub_sim.bag.scan import Damage
    d = Damage(100, 350, "chunk fails its CRC / decompression", 1_500_000_000, 2_250_000_000,
               {2: 3, 1: 4})
    assert d.size == 250
    assert d.describe("w_0.mcap", {1: "/a", 2: "/b"}.get) == (
        "w_0.mcap bytes 100..350 (log time 1.500..2.250 s; 7 messages: /a 4, /b 3): "
        "chunk fails its CRC / decompression")
    assert Damage(0, 8, "bad file magic").describe("x.mcap") == "x.mcap bytes 0..8: bad file magic"
    assert Damage(5, 9, "r", counts={3: 1}).describe("x") == (
        "x bytes 5..9 (1 messages: <channel 3> 1): r")


def test_bag_info_errors_name_what_is_wrong(small_bag, tmp_path):
    _, _, scan = small_bag
    cut = _copy(small_bag, tmp_path, lambda d: None, truncate=scan.chunks[5].offset)
    with pytest.raises(M.BagError, match="has no valid MCAP summary.*bag recover"):
        I.bag_info(cut)
    text = tmp_path / "t" / "t_0.mcap"
    text.parent.mkdir()
    text.write_text("not a bag at all, just some text\n" * 3)
    with pytest.raises(M.BagError, match="is not an MCAP file"):
        I.bag_info(text.parent)


def test_channel_specs_of_complete_cut_and_empty_files(small_bag, tmp_path):
    path, _, scan = small_bag
    names = [("/extra", "std_msgs/msg/String"), ("/other", "std_msgs/msg/String")]
    assert [(s.name, s.type) for s in I._channel_specs(path / "s_0.mcap")] == names
    cut = _copy(small_bag, tmp_path, lambda d: None, truncate=scan.chunks[5].offset)
    assert [(s.name, s.type) for s in I._channel_specs(cut / "s_0.mcap")] == names
    empty = tmp_path / "e.mcap"
    empty.write_bytes(b"")
    assert I._channel_specs(empty) == []


def test_info_text_of_the_small_bag(small_bag):
    from rotor_rub_sim.wire.continuity import Continuity
    path, _, scan = small_bag
    size = (path / "s_0.mcap").stat().st_size
    text = I.info_text(path, scans=I.verify_bag(path),
                       gaps={"/a": Continuity("blocks"), "/b": Continuity("marks")})
    lines = text.splitlines()
    assert lines[0] == "Files:             s_0.mcap"
    assert lines[1] == f"Bag size:          {I._format_size(size)}"
    assert "Duration:          0.000001190s" in lines          # 119 × 10 ns
    assert "Start:             Jan  1 1970 00:00:00.000001000 (0.000001000)" in lines
    assert "Messages:          120" in lines
    assert f"Chunks:            {len(scan.chunks)} (none)" in lines
    assert "Topic information: Topic: /extra | Type: std_msgs/msg/String | Count: 80 | " \
           "Serialization Format: cdr" in lines
    assert " " * 19 + "Topic: /other | Type: std_msgs/msg/String | Count: 40 | " \
           "Serialization Format: cdr" in lines
    assert f"Integrity:         OK ({len(scan.chunks)} chunks, every CRC good)" in lines
    assert lines[-2:] == ["Continuity:        /a: 0 blocks, no gap",
                          " " * 19 + "/b: 0 marks, no gap"]
    assert text.endswith("\n")


def test_unreadable_metadata_record_is_named_as_such(small_bag, tmp_path):
    """The rosbag2 metadata record with its map length overwritten (2 GiB, past the
    record): damage named 'unreadable metadata record', spanning exactly that record."""
    needle = b"\x07\x00\x00\x00rosbag2"              # the record's name string
    spans = {}

    def edit(d):
        at = d.find(needle)
        spans["record"] = (at - 9, at + int.from_bytes(d[at - 8:at], "little"))
        d[at + 11:at + 15] = b"\xff\xff\xff\x7f"
    bag = _copy(small_bag, tmp_path, edit)
    s = scan_file(bag / "s_0.mcap")
    assert [(d.offset, d.end, d.reason) for d in s.damage] == [
        (*spans["record"], "unreadable metadata record")]
    assert len(s.chunks) == len(small_bag[2].chunks) and s.metadata == []


def test_file_shorter_than_the_magic(tmp_path):
    """A writer killed inside its first write: 5 bytes of the magic. Bad magic, nothing
    torn, no chunk; recover still takes it for MCAP (an empty salvage)."""
    f = tmp_path / "k_0.mcap"
    f.write_bytes(MAGIC[:5])
    s = scan_file(f)
    assert [(d.offset, d.end, d.reason) for d in s.damage] == [(0, 8, "bad file magic")]
    assert s.torn_tail == 0 and s.chunks == [] and not s.magic_ok
    result = recover(f, tmp_path / "k_rec.mcap")
    assert result.message_count == 0 and list(read_bag(tmp_path / "k_rec.mcap")) == []


def test_sequence_numbers_count_per_topic(small_bag):
    """Each channel's messages carry sequence 0, 1, 2, ... of that topic alone."""
    from mcap.reader import make_reader
    path, _, _ = small_bag
    seqs: dict = {}
    with open(path / "s_0.mcap", "rb") as f:
        for _, channel, message in make_reader(f).iter_messages(log_time_order=False):
            seqs.setdefault(channel.topic, []).append(message.sequence)
    assert seqs == {"/other": list(range(40)), "/extra": list(range(80))}


def test_chunk_header_with_an_absurd_name_length_is_damage_not_a_crash(tmp_path):
    """A chunk record whose compression-name length reads 4 GiB (a flipped header): the
    scan names the damage instead of reading past the file."""
    body = (0).to_bytes(8, "little") * 2 + (0).to_bytes(8, "little") \
        + (1).to_bytes(4, "little") + (0xFFFFFF00).to_bytes(4, "little") + bytes(8)
    f = tmp_path / "n.mcap"
    f.write_bytes(MAGIC + b"\x06" + len(body).to_bytes(8, "little") + body)
    s = scan_file(f)
    assert [(d.offset, d.end, d.reason) for d in s.damage] == [
        (8, 8 + 9 + 40, "chunk fails its CRC / decompression")]


def test_a_topic_lost_entirely_is_counted(tmp_path):
    """/rare has one message, in a chunk that is then damaged: lost 1 of /rare (none of it
    salvaged), besides the /extra messages of that chunk."""
    path = tmp_path / "r"
    with BagWriter(path, topics=[STRING, ("/rare", "std_msgs/msg/String")],
                   compression="none", chunk_size=600) as w:
        for k in range(100):
            w.write("/extra", 1000 + 10 * k, _string(f"message {k:03d}"))
            if k == 50:
                w.write("/rare", 1000 + 10 * k, _string("rare"))
    file = path / "r_0.mcap"
    scan = scan_file(file)
    (bad,) = [c for c in scan.chunks if c.start_ns <= 1500 <= c.end_ns]
    data = bytearray(file.read_bytes())
    data[bad.end - 10] ^= 1
    file.write_bytes(bytes(data))
    lost = scan_file(file).lost_counts()
    names = {scan.topic(c): n for c, n in lost.items()}
    assert names == {"/rare": 1, "/extra": sum(bad.counts.values()) - 1}


def test_empty_mcap_without_statistics_reads_as_empty(tmp_path):
    """Another writer's MCAP with a summary but no Statistics record and no chunk index
    (nothing was written): empty, no error."""
    from mcap.writer import Writer
    f = tmp_path / "e.mcap"
    with open(f, "wb") as fh:
        w = Writer(fh, use_statistics=False)
        w.start(profile="ros2", library="test")
        w.register_schema("std_msgs/msg/String", "ros2msg", b"string data")
        w.finish()
    assert list(read_bag(f)) == []
    assert file_layout(f, f.read_bytes()).chunks == []


def test_default_chunk_size_is_768_kib_of_uncompressed_data(tmp_path):
    """20 messages of 100 KiB, uncompressed, default chunk size: a chunk closes at the
    first message that takes it to >= 768 KiB, the 8th (800 KiB): chunks of 8, 8, 4."""
    payload = b"\x00\x01\x00\x00" + (100 * 1024 - 8).to_bytes(4, "little") \
        + b"x" * (100 * 1024 - 9) + b"\0"
    with BagWriter(tmp_path / "big", topics=[STRING], compression="none") as w:
        for k in range(20):
            w.write("/extra", k, payload)
    scan = scan_file(tmp_path / "big" / "big_0.mcap")
    assert [sum(c.counts.values()) for c in scan.chunks] == [8, 8, 4]


def test_tail_shorter_than_a_record_header_is_torn(small_bag, tmp_path):
    """The file cut 5 bytes into the record after chunk 3's indexes (fewer bytes than a
    record header): a 5-byte torn tail, no error."""
    _, _, scan = small_bag
    cut = scan.chunks[4].offset + 5
    bag = _copy(small_bag, tmp_path, lambda d: None, truncate=cut)
    s = scan_file(bag / "s_0.mcap")
    assert s.torn_tail == 5 and [(d.offset, d.end) for d in s.damage] == [(cut - 5, cut)]
    assert len(s.chunks) == 4


def test_footer_with_a_wrong_opcode_is_not_a_footer(small_bag, tmp_path):
    """The footer's opcode byte damaged (and no summary CRC to catch it): no summary is
    taken from it; the chunks are still all found."""
    _, _, scan = small_bag

    def edit(d):
        size = len(d)
        d[size - 12:size - 8] = bytes(4)                 # summary_crc: none
        d[size - 37] = 0x03                              # Footer (0x02) -> Schema
    bag = _copy(small_bag, tmp_path, edit)
    s = scan_file(bag / "s_0.mcap")
    assert not s.summary_ok and s.statistics is None
    assert [c.offset for c in s.chunks] == [c.offset for c in scan.chunks]


def test_times_are_not_read_from_a_record_that_is_not_a_chunk(small_bag, tmp_path):
    """No summary (cut after chunk 5) and chunk 2's opcode zeroed: the damaged stretch has
    no log times (nothing still says them), rather than times read from a non-chunk."""
    _, _, scan = small_bag
    bad, cut = scan.chunks[2], scan.chunks[5].offset
    bag = _copy(small_bag, tmp_path, lambda d: d.__setitem__(bad.offset, 0x00), truncate=cut)
    s = scan_file(bag / "s_0.mcap")
    (damage,) = s.damage
    assert (damage.offset, damage.end) == (bad.offset, scan.chunks[3].offset)
    assert damage.start_ns is None and damage.end_ns is None
    # the same stretch with its chunk opcode intact but a bad CRC: the header says
    (tmp_path / "2").mkdir()
    bag2 = _copy(small_bag, tmp_path / "2",
                 lambda d: d.__setitem__(bad.end - 10, d[bad.end - 10] ^ 1), truncate=cut)
    (d2,) = scan_file(bag2 / "s_0.mcap").damage
    assert (d2.start_ns, d2.end_ns) == (bad.start_ns, bad.end_ns)


def test_an_empty_bag_is_intact(tmp_path):
    """No message written: one file with magic and summary and no chunk, no damage line."""
    BagWriter(tmp_path / "e", topics=[STRING]).close()
    scans = I.verify_bag(tmp_path / "e")
    assert I.damage_lines(scans) == [] and scans[0].ok and scans[0].chunks == []
    assert I.bag_info(tmp_path / "e").message_count == 0


# ----------------------------------------------------- held-out sample's survivors (bag)

def _chunk_record(compression: bytes) -> bytes:
    """A chunk record by hand (MCAP spec): start, end, uncompressed size, CRC 0 (not
    checked), the compression name, no records."""
    body = (0).to_bytes(8, "little") * 3 + (0).to_bytes(4, "little") \
        + len(compression).to_bytes(4, "little") + compression + (0).to_bytes(8, "little")
    return b"\x06" + len(body).to_bytes(8, "little") + body


@pytest.mark.parametrize("name,ok", [(b"", True), (b"zstd", False), (b"lz4", False),
                                     (b"abcd", False), (b"zst", False), (b"none", False)])
def test_a_chunk_is_read_only_with_a_known_compression_name(name, ok):
    """chunk_at takes a chunk whose compression is one MCAP names ('', zstd, lz4) and
    which decompresses; a name outside them is refused, although mcap's reader would
    read such a chunk's bytes as uncompressed. (zstd / lz4 with no data do not
    decompress: refused too.)"""
    from rotor_rub_sim.bag.scan import chunk_at
    rec = _chunk_record(name)
    got = chunk_at(rec, 0, len(rec))
    assert (got is not None) == ok, name
    if ok:
        assert got[1] == len(rec) and got[2] == []


def test_damage_lines_name_a_file_that_is_not_mcap(tmp_path):
    """A text file: no magic, no summary, no chunk: one line 'not an MCAP file' and nothing
    else; a file with chunks but a damaged magic and no summary is damage, not 'not MCAP'."""
    text = tmp_path / "x.mcap"
    text.write_bytes(b"hello, this is not a bag at all\n" * 4)
    assert I.damage_lines([scan_file(text)]) == ["x.mcap: not an MCAP file"]
    chunked = tmp_path / "c.mcap"
    chunked.write_bytes(b"XXXXXXXX" + _chunk_record(b""))
    s = scan_file(chunked)
    assert s.chunks and not s.magic_ok
    lines = I.damage_lines([s])
    assert "c.mcap: not an MCAP file" not in lines
    assert "c.mcap: no valid summary (writer killed, or damaged)" in lines


def test_info_text_of_a_bag_without_summaries_gives_the_integrity_part(small_bag, tmp_path):
    """info_text with the scans of verify_bag: where bag_info cannot read the bag (a file
    torn before its summary, no metadata.yaml) the report is the integrity lines alone;
    without scans the BagError is raised."""
    from rotor_rub_sim.bag import bag_info, verify_bag
    src, _, _ = small_bag
    bag = tmp_path / "torn"
    bag.mkdir()
    data = (src / "s_0.mcap").read_bytes()
    (bag / "s_0.mcap").write_bytes(data[:len(data) // 2])
    with pytest.raises(BagError):
        bag_info(bag)
    with pytest.raises(BagError):
        I.info_text(bag)
    text = I.info_text(bag, verify_bag(bag))
    assert "no valid summary" in text and "Files:" not in text


def test_recovery_copies_the_other_metadata_records_and_writes_one_rosbag2_record(tmp_path):
    """A salvaged file keeps the metadata records other than the rosbag2 one (here the
    writer's open-time custom_data record) and carries exactly one, fresh, rosbag2 record;
    the recovered custom_data is the one the file's rosbag2 record holds (set after open),
    not the open-time record's."""
    from rotor_rub_sim.bag.metadata import OPEN_METADATA
    from rotor_rub_sim.bag.recover import ROSBAG2_METADATA
    path = tmp_path / "b"
    with BagWriter(path, topics=TOPICS, compression="none", chunk_size=600,
                   custom_data={"at_open": "1"}) as w:
        for k in range(30):
            w.write("/extra", 1000 + 10 * k, _string(f"m {k}"))
        w.custom_data["at_close"] = "2"
    (path / "metadata.yaml").unlink()                  # so recover acts
    result = recover(path, tmp_path / "out")
    names = [md.name for md in scan_file(result.out / "out_0.mcap").metadata]
    assert sorted(names) == sorted([OPEN_METADATA, ROSBAG2_METADATA])
    meta = yaml.safe_load((result.out / "metadata.yaml").read_text())
    custom = meta["rosbag2_bagfile_information"]["custom_data"]
    assert custom["at_open"] == "1" and custom["at_close"] == "2"


@pytest.mark.parametrize("content,is_mcap", [
    (b"", True), (b"\x89", True), (b"\x89MCAP0", True),    # a writer killed in its first write
    (b"ab", False), (b"\x89MX", False), (b"hello world, not a bag", False)])
def test_recover_takes_a_magic_prefix_as_mcap_and_refuses_other_short_files(tmp_path,
                                                                             content, is_mcap):
    bag = tmp_path / "b"
    bag.mkdir()
    (bag / "b_0.mcap").write_bytes(content)
    if is_mcap:
        result = recover(bag, tmp_path / "out")
        assert result.out is not None and result.message_count == 0
    else:
        with pytest.raises(BagError, match="is not an MCAP file"):
            recover(bag, tmp_path / "out")
        assert not (tmp_path / "out").exists()


def test_recover_hint_names_the_bag_directory_or_the_lone_file(tmp_path):
    from rotor_rub_sim.bag.reader import recover_hint
    # a split file of a bag directory <name>/<name>_<i>.mcap: recover the bag
    assert recover_hint(tmp_path / "run" / "run_3.mcap").endswith(
        f"bag recover {tmp_path / 'run'}`")
    # a file whose name is not <dir>_...: the file itself
    assert recover_hint(tmp_path / "run" / "other.mcap").endswith(
        f"bag recover {tmp_path / 'run' / 'other.mcap'}`")
    assert recover_hint(tmp_path / "run" / "runx.mcap").endswith("runx.mcap`")


def test_topic_filter_takes_one_key_or_name_and_keeps_only_those(small_bag):
    path, sent, _ = small_bag
    only = [(m.topic, m.stamp_ns, m.data) for m in read_bag(path, topics="/other")]
    assert only == [m for m in sent if m[0] == "/other"]
    assert [m.topic for m in read_bag(path, topics=[])] == []
    from rotor_rub_sim.bag.reader import _topic_filter
    assert _topic_filter("clock") == ["/clock"]
    assert _topic_filter(None) is None


def test_a_stray_byte_before_a_chunk_loses_that_byte_only(small_bag, tmp_path):
    """One byte that is no MCAP opcode inserted just before the second chunk (the
    offsets after it move, so the summary no longer checks out): the record walk
    resynchronises on the chunk one byte later, so the damage is exactly that byte and
    every message is still read."""
    src, sent, scan = small_bag
    at = scan.chunks[1].offset
    data = (src / "s_0.mcap").read_bytes()
    bad = tmp_path / "stray.mcap"
    bad.write_bytes(data[:at] + b"\xee" + data[at:])
    got = scan_file(bad)
    assert not got.summary_ok
    assert [(d.offset, d.end) for d in got.damage] == [(at, at + 1)]
    assert len(got.chunks) == len(scan.chunks)
    seen = []
    msgs = [(m.topic, m.stamp_ns, m.data)
            for m in read_bag(bad, on_damage=lambda f, d, s: seen.append(d))]
    assert msgs == sent and len(seen) == 1


def test_a_resync_does_not_take_a_crc_less_chunk_look_alike_inside_damaged_data(tmp_path):
    """A message whose payload holds the bytes of a valid chunk record written without a
    CRC (MCAP's "do not check", with a Message of channel 1 inside it): when the chunk
    carrying it has a damaged opcode, the search for the next chunk passes through that
    payload, and the look-alike must not be taken for a chunk: no message that was never
    written comes out; the chunks after the damaged one are read whole."""
    from mcap.data_stream import RecordBuilder
    from mcap.records import Chunk, Message
    b = RecordBuilder()
    Message(channel_id=1, log_time=5, publish_time=5, sequence=0, data=_string("ghost")).write(b)
    inner = b.end()
    b = RecordBuilder()
    Chunk(compression="", data=inner, message_start_time=5, message_end_time=5,
          uncompressed_crc=0, uncompressed_size=len(inner)).write(b)
    look_alike = b.end()
    path = tmp_path / "la"
    sent = []
    with BagWriter(path, topics=[STRING], compression="none", chunk_size=400) as w:
        for k in range(12):
            payload = _string(f"m{k:02d}") if k != 1 else b"\x00\x01\x00\x00" + look_alike
            w.write("/extra", 1000 + 10 * k, payload)
            sent.append(("/extra", 1000 + 10 * k, payload))
    file = path / "la_0.mcap"
    scan = scan_file(file)
    where = file.read_bytes().find(look_alike)
    (i,) = [i for i, c in enumerate(scan.chunks) if c.offset < where < c.end]
    first = scan.chunks[i]
    data = bytearray(file.read_bytes())
    data[first.offset] = 0xEE                   # not an opcode: the walk must resync
    file.write_bytes(bytes(data))
    got = scan_file(file)
    assert [(d.offset, d.end) for d in got.damage] == [(first.offset, scan.chunks[i + 1].offset)]
    msgs = [(m.topic, m.stamp_ns, m.data) for m in read_bag(path, on_damage=lambda *_: None)]
    lost = [m for m in sent if first.start_ns <= m[1] <= first.end_ns]
    assert ("/extra", 5, _string("ghost")) not in msgs
    assert msgs == [m for m in sent if m not in lost] and lost


ROSBAG2_DEFAULT_QOS_TEXT = """\
- history: keep_last
  depth: 10
  reliability: reliable
  durability: volatile
  deadline:
    sec: 9223372036
    nsec: 854775807
  lifespan:
    sec: 9223372036
    nsec: 854775807
  liveliness: automatic
  liveliness_lease_duration:
    sec: 9223372036
    nsec: 854775807
  avoid_ros_namespace_conventions: false"""


def test_channel_qos_metadata_is_block_yaml_as_rosbag2_writes_it(tmp_path):
    """The channels' ``offered_qos_profiles`` string, read back with mcap's own reader, is
    the block-style YAML rosbag2_storage_mcap (Jazzy, yaml-cpp) stores: one key a line,
    the durations nested, the keys in rosbag2's order (written out by hand here)."""
    from mcap.reader import make_reader
    with BagWriter(tmp_path / "q", topics=[STRING]) as w:
        w.write("/extra", 1, _string("x"))
    with open(tmp_path / "q" / "q_0.mcap", "rb") as fh:
        (channel,) = make_reader(fh).get_summary().channels.values()
    assert channel.metadata["offered_qos_profiles"] == ROSBAG2_DEFAULT_QOS_TEXT


def test_recovered_custom_data_comes_from_the_open_metadata_record_only():
    """Without a readable rosbag2 record, recover takes the custom_data from the record
    the writer wrote at open (``OPEN_METADATA``), by its exact name: a user's metadata
    record named otherwise, whatever it sorts before or after, is not it."""
    from types import SimpleNamespace as NS
    from rotor_rub_sim.bag.recover import _custom_data_of_records
    own = NS(name=M.OPEN_METADATA, metadata={"rotor_rub_sim.run": "7"})
    for other in ("calibration", "zz.notes", M.OPEN_METADATA + "x"):
        user = NS(name=other, metadata={"operator": "me"})
        assert _custom_data_of_records([NS(metadata=[user, own])]) == {"rotor_rub_sim.run": "7"}
        assert _custom_data_of_records([NS(metadata=[user])]) == {}


# ------------------------------------------- bag@held-out3's survivors: crafted files

def _record(opcode: int, body: bytes) -> bytes:
    """An MCAP record by hand (spec): opcode u8, content length u64, content."""
    return bytes([opcode]) + len(body).to_bytes(8, "little") + body


def _chunk_of(text: str, stamp: int, compression: str = "", claim: int | None = None) -> bytes:
    """A chunk record holding one Message (channel 1) with a good CRC of its records;
    ``claim``: the uncompressed size its header states (default the true one)."""
    import zlib
    from mcap.data_stream import RecordBuilder
    from mcap.records import Chunk, Message
    b = RecordBuilder()
    Message(channel_id=1, log_time=stamp, publish_time=stamp, sequence=0,
            data=_string(text)).write(b)
    inner = b.end()
    data = inner
    if compression == "zstd":
        import zstandard
        data = zstandard.ZstdCompressor().compress(inner)
    Chunk(compression=compression, data=data, message_start_time=stamp, message_end_time=stamp,
          uncompressed_crc=zlib.crc32(inner),
          uncompressed_size=len(inner) if claim is None else claim).write(b)
    return b.end()


def _header_record(library: str) -> bytes:
    def s(t):
        raw = t.encode("latin-1")
        return len(raw).to_bytes(4, "little") + raw
    return _record(0x01, s("ros2") + s(library))


def test_the_resync_search_starts_after_the_damaged_byte_not_inside_the_record_before(tmp_path):
    """A header record whose last byte happens to be the chunk opcode (0x06), followed by
    a chunk that lost its own opcode byte: read from the header's last byte on, the
    bytes ARE a CRC-valid chunk, but that byte belongs to the header, which the walk
    has read; the search for the next chunk starts after the damaged position, so the
    damage runs from the header's end to the next intact chunk (no stretch of negative
    size, no chunk overlapping a record already read) and the chunk without its
    opcode is lost."""
    from rotor_rub_sim.bag.scan import MAGIC as magic
    head = _header_record("rrs\x06")
    lost, kept = _chunk_of("lost", 10), _chunk_of("kept", 20)
    data = magic + head + lost[1:] + kept + _record(0x0F, bytes(4))   # + DataEnd (CRC 0)
    f = tmp_path / "r.mcap"
    f.write_bytes(data)
    s = scan_file(f)
    at = len(magic) + len(head)
    kept_at = at + len(lost) - 1
    assert s.header.library == "rrs\x06"
    assert [(d.offset, d.end, d.reason) for d in s.damage] == [
        (at, kept_at, "unreadable record (damaged record header)")]
    assert [(c.offset, c.end, c.start_ns, c.counts) for c in s.chunks] == [
        (kept_at, kept_at + len(kept), 20, {1: 1})]
    assert not s.torn_tail and not s.summary_ok


def test_an_empty_summary_section_starting_at_the_footer_is_a_complete_file(tmp_path):
    """A writer that writes no summary record may still point summary_start at the
    footer (the summary section is then empty) with a good summary CRC: by the spec
    that CRC covers the bytes from summary_start to the footer's summary_offset_start
    field, i.e. here the footer's first 25 bytes. The file is complete: read_summary
    gives (that offset, no record), the scan finds it intact."""
    import zlib
    from rotor_rub_sim.bag.scan import read_summary
    body = MAGIC + _header_record("rrs") + _chunk_of("only", 10) + _record(0x0F, bytes(4))
    footer_at = len(body)
    fields = footer_at.to_bytes(8, "little") + (0).to_bytes(8, "little")
    covered = bytes([0x02]) + (20).to_bytes(8, "little") + fields
    data = body + covered + zlib.crc32(covered).to_bytes(4, "little") + MAGIC
    assert read_summary(data) == (footer_at, [])
    f = tmp_path / "e.mcap"
    f.write_bytes(data)
    s = scan_file(f)
    assert s.summary_ok and s.ok and s.damage == [] and s.torn_tail == 0
    assert [(c.start_ns, c.counts) for c in s.chunks] == [(10, {1: 1})]
    # a summary_start one past the footer is outside the file's summary range: no summary
    fields = (footer_at + 1).to_bytes(8, "little") + (0).to_bytes(8, "little")
    covered = bytes([0x02]) + (20).to_bytes(8, "little") + fields
    assert read_summary(body + covered + zlib.crc32(covered).to_bytes(4, "little") + MAGIC) is None


@pytest.mark.parametrize("compression", ["", "zstd"])
@pytest.mark.parametrize("claim,ok", [(3 << 30, True), (1 << 32, True), ((1 << 32) + 1, False),
                                      (1 << 40, False)])
def test_a_chunk_header_may_claim_up_to_4_gib_uncompressed(compression, claim, ok):
    """The uncompressed size in a chunk header only sizes the decompression (the records
    are checked by their CRC): a CRC-valid chunk whose header claims up to 4 GiB
    (scan.MAX_UNCOMPRESSED; 3 GiB is past a signed 32-bit size) is read with its one
    message, one claiming more is taken for a look-alike and refused before anything
    is decompressed (no buffer of that size is made)."""
    from rotor_rub_sim.bag.scan import chunk_at
    rec = _chunk_of("big", 30, compression, claim)
    got = chunk_at(rec, 0, len(rec))
    assert (got is not None) == ok
    if ok:
        assert got[1] == len(rec)
        assert [(r.log_time, r.data) for r in got[2]] == [(30, _string("big"))]


# ------------------------------------ the scan's small parts at their exact boundaries

def test_record_heads_at_the_limit():
    """_head: a record whose header fits and whose end is exactly the limit is a record;
    one byte short of either, or an opcode MCAP does not define (0x00, 0x10), is not."""
    from rotor_rub_sim.bag.scan import _head
    empty = bytes([0x01]) + (0).to_bytes(8, "little")            # a Header, no content
    assert _head(empty, 0, 9) == (0x01, 9)
    assert _head(empty, 0, 8) is None                             # the header does not fit
    three = bytes([0x0F]) + (3).to_bytes(8, "little") + bytes(3)  # DataEnd (largest opcode)
    assert _head(three, 0, 12) == (0x0F, 12)
    assert _head(three, 0, 11) is None                            # ends past the limit
    assert _head(b"xx" + three, 2, 14) == (0x0F, 14)              # offsets from pos
    for op in (0x00, 0x10, 0xEE):
        assert _head(bytes([op]) + bytes(8), 0, 9) is None


def test_a_chunk_must_end_within_the_limit_and_fill_its_record():
    """chunk_at takes the chunk record that ends exactly at the limit, not one the limit
    cuts by a byte; a record whose length holds one byte more than its fields and data
    is no chunk (the data length must account for the rest of the record); a CRC-valid
    chunk is taken on a resync too."""
    from rotor_rub_sim.bag.scan import chunk_at
    rec = _chunk_of("c", 7)
    assert chunk_at(rec, 0, len(rec))[1] == len(rec)
    assert chunk_at(rec, 0, len(rec), resync=True)[1] == len(rec)
    assert chunk_at(rec, 0, len(rec) - 1) is None
    padded = bytearray(rec + b"\0")
    padded[1:9] = (len(rec) - 9 + 1).to_bytes(8, "little")
    assert chunk_at(bytes(padded), 0, len(padded)) is None
    assert chunk_at(b"\0" * 3 + rec, 3, 3 + len(rec))[1] == 3 + len(rec)


def test_chunk_header_times_need_an_ordered_range_and_a_chunk():
    """The log times a damaged chunk's header still gives: start <= end (a one-instant
    chunk gives start = end), none from a header claiming end < start, from a record
    that is not a chunk, or from a header cut before its two time fields end."""
    from rotor_rub_sim.bag.scan import _chunk_header_times
    def head(op, start, end):
        return bytes([op]) + bytes(8) + start.to_bytes(8, "little") + end.to_bytes(8, "little")
    assert _chunk_header_times(head(0x06, 5, 9), 0, 25) == (5, 9)
    assert _chunk_header_times(head(0x06, 7, 7), 0, 25) == (7, 7)
    assert _chunk_header_times(head(0x06, 9, 5), 0, 25) is None
    assert _chunk_header_times(head(0x07, 5, 9), 0, 25) is None
    assert _chunk_header_times(head(0x06, 5, 9), 0, 24) is None


def test_damage_stretches_merge_only_where_they_touch():
    """_add_damage: a stretch starting where the last one ended extends it (and a torn
    tail's reason wins); one starting a byte later is a stretch of its own."""
    from rotor_rub_sim.bag.scan import Damage, FileScan, _add_damage
    s = FileScan(Path("x"), 100)
    first = _add_damage(s, Damage(10, 20, "unreadable record (damaged record header)"))
    assert _add_damage(s, Damage(20, 30, "chunk fails its CRC / decompression")) is first
    assert [(d.offset, d.end, d.reason) for d in s.damage] == [
        (10, 30, "unreadable record (damaged record header)")]
    _add_damage(s, Damage(30, 40, "torn tail (the writer stopped mid-record)"))
    assert [(d.offset, d.end, d.reason) for d in s.damage] == [
        (10, 40, "torn tail (the writer stopped mid-record)")]
    _add_damage(s, Damage(41, 50, "r"))
    assert [(d.offset, d.end) for d in s.damage] == [(10, 40), (41, 50)]


def test_lost_counts_from_statistics_from_indexes_or_unknown():
    """FileScan.lost_counts: with summary statistics, per channel what they count minus
    what the good chunks hold, channels with nothing lost left out; else the damaged
    stretches' message-index counts added up over the stretches; else None when there
    is damage or a torn tail (nothing says), {} for an undamaged file."""
    from mcap.records import Statistics
    from rotor_rub_sim.bag.scan import Damage, FileScan, GoodChunk
    s = FileScan(Path("x"), 100)
    s.chunks = [GoodChunk(8, 50, 0, 1, "", {1: 3, 2: 4}), GoodChunk(50, 90, 2, 3, "", {1: 2})]
    assert s.salvaged_counts() == {1: 5, 2: 4}
    assert s.lost_counts() == {}
    s.torn_tail = 3
    assert s.lost_counts() is None
    s.torn_tail = 0
    s.damage = [Damage(90, 95, "r", counts={1: 2}), Damage(96, 99, "r", counts={1: 1, 3: 4})]
    assert s.lost_counts() == {1: 3, 3: 4}
    s.damage = [Damage(90, 95, "r")]
    assert s.lost_counts() is None
    s.statistics = Statistics(message_count=16, schema_count=1, channel_count=3,
                              attachment_count=0, metadata_count=0, chunk_count=3,
                              message_start_time=0, message_end_time=4,
                              channel_message_counts={1: 6, 2: 4, 3: 6})
    assert s.lost_counts() == {1: 1, 3: 6}


def test_times_of_a_damaged_stretch_from_the_chunk_indexes_inside_it():
    """_times_from_index: the chunk indexes whose chunk starts in [offset, end) of the
    stretch give its log-time range (min start, max end); a chunk starting at the
    stretch's end is the next one, not in it."""
    from mcap.records import ChunkIndex
    from rotor_rub_sim.bag.scan import Damage, FileScan, _times_from_index
    def ci(at, t0, t1):
        return ChunkIndex(message_start_time=t0, message_end_time=t1, chunk_start_offset=at,
                          chunk_length=10, message_index_offsets={}, message_index_length=0,
                          compression="", compressed_size=0, uncompressed_size=0)
    s = FileScan(Path("x"), 100)
    s.chunk_indexes = [ci(10, 5, 9), ci(30, 3, 12), ci(50, 1, 40), ci(9, 0, 99)]
    d = Damage(10, 50, "r")
    _times_from_index(s, d)
    assert (d.start_ns, d.end_ns) == (3, 12)
    none = Damage(60, 70, "r")
    _times_from_index(s, none)
    assert (none.start_ns, none.end_ns) == (None, None)
