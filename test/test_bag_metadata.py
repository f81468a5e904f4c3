"""metadata.yaml of a split bag, file by file, against what each file holds.

Every ``files`` entry (start, duration, message count) and the bag-level totals
(start, duration, message count, per-topic counts) are recomputed from the messages
read back from the MCAP files themselves, so a writer that gives every file the
bag's span (or the counts of another file) fails here. Public API only
(BagWriter, read_bag, bag_info).
"""
import collections

import pytest
import yaml

from rotor_rub_sim.bag import BagWriter, bag_info, read_bag
from rotor_rub_sim.wire import messages as m
from rotor_rub_sim.wire.contract import load_contract

CONTRACT = load_contract()
CLOCK, SPEED, KEY = (CONTRACT[k].name for k in ("clock", "speed", "keyphasor"))


def _write(path, n=400, **split):
    """n ticks of 2.5 ms starting at 3 s: clock every tick, speed every 2nd, keyphasor
    every 7th stamped 0.4 ms *earlier* than the tick (out of order within a file)."""
    t0 = 3_000_000_000
    with BagWriter(path, topics=["clock", "speed", "keyphasor"], chunk_size=4096, **split) as w:
        for i in range(n):
            t = t0 + i * 2_500_000
            w.write(CLOCK, t, m.encode_clock(t))
            if i % 2 == 0:
                w.write(SPEED, t, m.encode_speed(t, 0.01 * i, 300.0, 0.0))
            if i % 7 == 3:
                w.write(KEY, t - 400_000, m.encode_keyphasor(t - 400_000))


def _meta(path):
    return yaml.safe_load((path / "metadata.yaml").read_text())["rosbag2_bagfile_information"]


def _own_records(path, name):
    msgs = list(read_bag(path / name))
    stamps = [x.stamp_ns for x in msgs]
    return stamps, collections.Counter(x.topic for x in msgs)


@pytest.mark.parametrize("split", [{"split_duration": 0.2}, {"split_size": 6000}],
                         ids=["by_duration", "by_size"])
def test_each_file_entry_is_that_files_own_span_and_count(tmp_path, split):
    path = tmp_path / "bag"
    _write(path, **split)
    meta = _meta(path)
    files = meta["files"]
    assert len(files) >= 3
    assert [f["path"] for f in files] == meta["relative_file_paths"]
    all_stamps, all_counts = [], collections.Counter()
    for entry in files:
        stamps, counts = _own_records(path, entry["path"])
        assert stamps, entry["path"]
        assert entry["message_count"] == len(stamps), entry["path"]
        assert entry["starting_time"]["nanoseconds_since_epoch"] == min(stamps), entry["path"]
        assert entry["duration"]["nanoseconds"] == max(stamps) - min(stamps), entry["path"]
        info = bag_info(path / entry["path"])       # the file's own MCAP summary
        assert (info.start_ns, info.end_ns, info.message_count) == (min(stamps), max(stamps),
                                                                    len(stamps))
        assert info.topic_counts == {k: v for k, v in counts.items()} | {
            t.name: 0 for t in info.topics if t.name not in counts}
        all_stamps += stamps
        all_counts += counts
    # the files tile the bag: spans in order and disjoint
    starts = [f["starting_time"]["nanoseconds_since_epoch"] for f in files]
    ends = [s + f["duration"]["nanoseconds"] for s, f in zip(starts, files)]
    assert all(e < s for e, s in zip(ends, starts[1:]))
    # bag level
    assert meta["message_count"] == len(all_stamps) == 400 + 200 + 57
    assert meta["starting_time"]["nanoseconds_since_epoch"] == min(all_stamps)
    assert meta["duration"]["nanoseconds"] == max(all_stamps) - min(all_stamps)
    assert {t["topic_metadata"]["name"]: t["message_count"]
            for t in meta["topics_with_message_count"]} == dict(all_counts)
    whole = bag_info(path)
    assert (whole.start_ns, whole.duration_ns, whole.message_count) == (
        min(all_stamps), max(all_stamps) - min(all_stamps), len(all_stamps))


def test_unsplit_bag_has_one_entry_equal_to_the_bag(tmp_path):
    path = tmp_path / "one"
    _write(path, n=50)
    meta = _meta(path)
    (entry,) = meta["files"]
    stamps, _ = _own_records(path, entry["path"])
    assert entry["duration"] == meta["duration"] == {"nanoseconds": max(stamps) - min(stamps)}
    assert entry["starting_time"] == meta["starting_time"]
    assert entry["message_count"] == meta["message_count"] == 50 + 25 + 7
