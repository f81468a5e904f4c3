"""Damaged bags (issue 15 item 1): a flipped magic byte, 16 flipped bytes in a chunk or a
chunk header, a torn tail, a text file named like a bag file, an empty directory.

Wanted and checked here: ``bag recover`` never writes to the original and salvages every
chunk whose CRC is good (also after the damage), reports what was lost (log times,
messages per topic) and keeps custom_data; ``bag info`` checks every CRC and names the
damage (exit 2); ``analyze`` and :func:`read_bag` name the damaged range instead of a
ZstdError traceback; a handler reads everything that survived."""

import json
import shutil
import subprocess
import sys

import numpy as np
import pytest

from recording_support import REPO, ros_env

from rotor_rub_sim.bag import BagError, bag_info, read_bag, recover  # noqa: E402
from rotor_rub_sim.bag.direct import SpeedProfile, record_run  # noqa: E402
from rotor_rub_sim.bag.scan import scan_file  # noqa: E402
from rotor_rub_sim.core.params import default_params_path, load_params  # noqa: E402

CLI = [sys.executable, "-m", "rotor_rub_sim.cli"]


def _cli(*args):
    return subprocess.run([*CLI, *map(str, args)], capture_output=True, text=True, timeout=120,
                          cwd=REPO, env=ros_env())


@pytest.fixture(scope="module")
def intact(tmp_path_factory):
    """1 s at 550 rad/s in 64 KiB chunks (13+ chunks), with its messages in file order."""
    path = tmp_path_factory.mktemp("damage") / "w550"
    record_run(load_params(default_params_path()), path, SpeedProfile.constant(550.0, 1.0),
               settle_revolutions=5, chunk_size=64 * 1024)
    messages = [(x.topic, x.stamp_ns, x.data) for x in read_bag(path, log_time_order=False)]
    return path, messages, scan_file(path / "w550_0.mcap")


def _damaged(intact, tmp_path, name, edit):
    """Copy of the intact bag with ``edit(bytearray)`` applied to its file."""
    src, _, _ = intact
    bag = tmp_path / name
    shutil.copytree(src, bag)
    file = bag / "w550_0.mcap"
    data = bytearray((src / "w550_0.mcap").read_bytes())
    edit(data)
    (bag / "w550_0.mcap").unlink()
    file.write_bytes(bytes(data))
    return bag, file


def _flip(data, at, n=16):
    data[at:at + n] = bytes(b ^ 0xFF for b in data[at:at + n])


def _snapshot(bag):
    return {p.name: p.read_bytes() for p in bag.iterdir()}


def test_flipped_magic_byte_loses_nothing(intact, tmp_path):
    _, messages, _ = intact
    bag, _ = _damaged(intact, tmp_path, "magic", lambda d: d.__setitem__(1, d[1] ^ 0x01))
    before = _snapshot(bag)
    r = _cli("bag", "info", bag)
    assert r.returncode == 2 and "bad file magic" in r.stdout, r.stdout + r.stderr
    assert "Traceback" not in r.stderr and len(r.stderr.strip().splitlines()) == 1
    r = _cli("bag", "recover", bag, "--json")
    assert r.returncode == 0, r.stderr
    report = json.loads(r.stdout)
    assert _snapshot(bag) == before  # the original is never written to
    out = tmp_path / "magic_recovered"
    assert report["out"] == str(out) and report["files"][0]["lost"] == {}
    assert [(x.topic, x.stamp_ns, x.data) for x in read_bag(out, log_time_order=False)] \
        == messages
    assert _cli("bag", "info", out).returncode == 0
    meta = (out / "metadata.yaml").read_text()
    assert "rotor_rub_sim.params" in meta and "rotor_rub_sim.recovered_from" in meta


@pytest.mark.parametrize("where", ["chunk data", "chunk header"])
def test_sixteen_flipped_bytes_mid_file(intact, tmp_path, where):
    """Only the hit chunk is lost; every other chunk, before and after it, is salvaged;
    info/analyze/read_bag name the range; the loss per topic is reported."""
    _, messages, scan = intact
    hit = scan.chunks[len(scan.chunks) // 2]
    at = (hit.offset + hit.end) // 2 if where == "chunk data" else hit.offset
    bag, file = _damaged(intact, tmp_path, "mid", lambda d: _flip(d, at))
    before = _snapshot(bag)

    r = _cli("bag", "info", bag)
    assert r.returncode == 2 and "DAMAGED" in r.stdout and f"bytes {hit.offset}.." in r.stdout
    assert f"log time {hit.start_ns * 1e-9:.3f}" in r.stdout, r.stdout
    r = _cli("analyze", bag, "--out", tmp_path / "an", "--no-plots")
    assert r.returncode == 2 and "Traceback" not in r.stderr, r.stderr
    assert "damaged bag" in r.stderr and "rotor-rub-sim bag recover" in r.stderr
    with pytest.raises(BagError, match="damaged"):
        list(read_bag(bag))
    seen = []
    survived = list(read_bag(bag, log_time_order=False, on_damage=lambda f, d, s: seen.append(d)))
    assert len(seen) == 1 and seen[0].offset == hit.offset

    result = recover(bag)
    assert _snapshot(bag) == before
    lost = result.files[0].lost
    assert sum(lost.values()) == sum(hit.counts.values()) > 0
    got = [(x.topic, x.stamp_ns, x.data) for x in read_bag(result.out, log_time_order=False)]
    assert got == [(x.topic, x.stamp_ns, x.data) for x in survived]
    assert len(got) == len(messages) - sum(lost.values())
    assert set(got) <= set(messages)
    assert any(x[1] > hit.end_ns for x in got)  # chunks after the damage are salvaged
    assert bag_info(result.out).message_count == len(got)


def test_random_damage_never_loses_a_good_chunk(intact, tmp_path):
    """16 flipped bytes anywhere: recovery keeps exactly the chunks whose bytes are intact."""
    _, messages, scan = intact
    rng = np.random.default_rng(7)
    size = scan.size
    for k, at in enumerate(rng.integers(8, size - 16, 8).tolist()):
        bag, _ = _damaged(intact, tmp_path, f"r{k}", lambda d: _flip(d, at))
        result = recover(bag)
        untouched = [c for c in scan.chunks if c.end <= at or c.offset >= at + 16]
        got = result.files[0].message_count
        assert got >= sum(sum(c.counts.values()) for c in untouched), at


def test_torn_tail_reports_the_time_lost(intact, tmp_path):
    _, messages, scan = intact
    cut = scan.chunks[-3].offset + 100
    bag, _ = _damaged(intact, tmp_path, "torn", lambda d: d.__delitem__(slice(cut, None)))
    (bag / "metadata.yaml").unlink()  # as after a SIGKILL
    r = _cli("bag", "info", bag)
    assert r.returncode == 2 and "no valid summary" in r.stdout and "torn tail" in r.stdout
    result = recover(bag)
    kept = sum(sum(c.counts.values()) for c in scan.chunks[:-3])
    assert result.files[0].message_count == kept and result.files[0].lost is None
    assert result.files[0].torn_bytes == cut - scan.chunks[-3].offset
    assert f"log time {scan.chunks[-3].start_ns * 1e-9:.3f}" in result.files[0].damage[0]


def test_text_file_named_like_a_bag_is_refused_untouched(tmp_path):
    bag = tmp_path / "x"
    bag.mkdir()
    (bag / "x_0.mcap").write_text("not a bag\n")
    r = _cli("bag", "recover", bag)
    assert r.returncode == 2 and "not an MCAP file" in r.stderr and "Traceback" not in r.stderr
    assert (bag / "x_0.mcap").read_text() == "not a bag\n" and sorted(bag.iterdir()) == \
        [bag / "x_0.mcap"] and not (tmp_path / "x_recovered").exists()
    r = _cli("bag", "info", bag)
    assert r.returncode == 2 and "not an MCAP file" in r.stderr + r.stdout


def test_empty_dir_and_missing_bag_are_errors(tmp_path):
    for target in (tmp_path, tmp_path / "nothing"):
        for cmd in (("bag", "info"), ("bag", "recover")):
            r = _cli(*cmd, target)
            assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1, r.stderr


def test_complete_bag_is_not_rewritten(intact, tmp_path):
    src, _, _ = intact
    result = recover(src)
    assert result.out is None and result.files[0].complete
    assert not (src.parent / "w550_recovered").exists()


def test_damaged_summary_loses_nothing(intact, tmp_path):
    """16 flipped bytes in the summary section: its CRC fails, so nothing trusts it; the
    data section is walked instead and every message is salvaged."""
    _, messages, scan = intact
    at = scan.size - 200
    assert at > scan.chunks[-1].end
    bag, _ = _damaged(intact, tmp_path, "summary", lambda d: _flip(d, at))
    r = _cli("bag", "info", bag)
    assert r.returncode == 2 and "no valid summary" in r.stdout, r.stdout + r.stderr
    assert len(list(read_bag(bag, log_time_order=False))) == len(messages)
    result = recover(bag)
    assert result.files[0].message_count == len(messages) and result.files[0].lost == {}
    assert [(x.topic, x.stamp_ns, x.data) for x in read_bag(result.out, log_time_order=False)] \
        == messages


def test_custom_data_survives_without_metadata_yaml(intact, tmp_path):
    """metadata.yaml lost too: the custom_data comes from the file's rosbag2 record."""
    bag, _ = _damaged(intact, tmp_path, "nometa", lambda d: d.__setitem__(1, d[1] ^ 0x01))
    (bag / "metadata.yaml").unlink()
    result = recover(bag)
    meta = (result.out / "metadata.yaml").read_text()
    assert "rotor_rub_sim.params" in meta and "rotor_rub_sim.speed_profile" in meta


def test_a_file_killed_while_written_keeps_the_custom_data_known_at_open(tmp_path):
    """A SIGKILL leaves a file with no rosbag2 record and no metadata.yaml: the record the
    writer puts in every file at open still gives recover the custom_data of that moment
    (the parameters of a direct recording); what was added later is not claimed."""
    import os
    import signal
    code = ("import os, signal, sys\n"
            "from rotor_rub_sim.bag.writer import BagWriter\n"
            "from rotor_rub_sim.wire.messages import encode_clock\n"
            "w = BagWriter(sys.argv[1], topics=[('/clock', 'rosgraph_msgs/msg/Clock')],\n"
            "              chunk_size=4096, custom_data={'rotor_rub_sim.params': '{\"a\": 1}'})\n"
            "for k in range(2000):\n"
            "    w.write('/clock', k * 1000, encode_clock(k * 1000))\n"
            "w.custom_data['late'] = 'x'\n"
            "w.flush()\n"
            "os.kill(os.getpid(), signal.SIGKILL)\n")
    bag = tmp_path / "killed"
    r = subprocess.run([sys.executable, "-c", code, str(bag)], cwd=REPO, env=ros_env(),
                       capture_output=True, text=True, timeout=60)
    assert r.returncode == -signal.SIGKILL, r.stderr
    assert not (bag / "metadata.yaml").exists()
    result = recover(bag)
    assert result.files[0].message_count == 2000
    meta = (result.out / "metadata.yaml").read_text()
    assert "rotor_rub_sim.params" in meta and "late" not in meta
    assert os.path.exists(result.out)


def test_a_file_written_without_crcs_is_read_not_called_damaged(tmp_path):
    """MCAP lets a writer leave the CRCs out (0 = "do not check"): such a file is valid and
    is read in full; only the resync search through damaged bytes refuses CRC-less chunk
    look-alikes."""
    from mcap.writer import Writer
    from rotor_rub_sim.bag.scan import chunk_at
    from rotor_rub_sim.wire.messages import encode_clock, message_definition
    path = tmp_path / "nocrc.mcap"
    with open(path, "wb") as f:
        w = Writer(f, chunk_size=2048, enable_crcs=False)
        w.start(profile="ros2", library="test")
        sid = w.register_schema("rosgraph_msgs/msg/Clock", "ros2msg",
                                message_definition("rosgraph_msgs/msg/Clock").encode())
        cid = w.register_channel("/clock", "cdr", sid)
        for k in range(500):
            w.add_message(cid, log_time=k * 1000, data=encode_clock(k * 1000),
                          publish_time=k * 1000)
        w.finish()
    scan = scan_file(path)
    assert len(scan.chunks) > 5 and not scan.damage
    got = [x.stamp_ns for x in read_bag(path)]
    assert got == [k * 1000 for k in range(500)]
    buf = path.read_bytes()
    first = scan.chunks[0]
    assert chunk_at(buf, first.offset, first.end) is not None
    assert chunk_at(buf, first.offset, first.end, resync=True) is None
