"""What a bag holds, from its MCAP summaries: :func:`bag_info`, :func:`info_text`."""
from __future__ import annotations

import mmap
from dataclasses import dataclass
from datetime import datetime, timezone
from pathlib import Path

from rotor_rub_sim.bag.metadata import (ROS_DISTRO, STORAGE_ID, BagError, FileStats, TopicSpec,
                                        mcap_files, merge_specs, spec_from_channel, time_span)

from rotor_rub_sim.bag.reader import read_bag, recover_hint
from rotor_rub_sim.bag.scan import MAGIC, FileScan, scan_file, take_summary
from rotor_rub_sim.wire.contract import load_contract
from rotor_rub_sim.wire.continuity import Continuity, trackers


@dataclass
class BagInfo:
    """Summary of a bag from its MCAP summaries (times in ns, sizes in bytes)."""

    path: Path
    files: list[FileStats]
    topics: list[TopicSpec]
    ros_distro: str = ROS_DISTRO
    storage_id: str = STORAGE_ID

    @property
    def message_count(self) -> int:
        return sum(f.message_count for f in self.files)

    @property
    def topic_counts(self) -> dict[str, int]:
        """Topic name -> messages over all files."""
        return {t.name: sum(f.topic_counts.get(t.name, 0) for f in self.files)
                for t in self.topics}

    @property
    def start_ns(self) -> int:
        return time_span(self.files)[0]

    @property
    def end_ns(self) -> int:
        return time_span(self.files)[1]

    @property
    def duration_ns(self) -> int:
        return self.end_ns - self.start_ns

    @property
    def size_bytes(self) -> int:
        return sum(f.size_bytes for f in self.files)

    @property
    def chunk_count(self) -> int:
        return sum(f.chunk_count for f in self.files)

    @property
    def compression(self) -> tuple:
        """Chunk compressions used ('' = uncompressed)."""
        return tuple(sorted({c for f in self.files for c in f.compression}))


def file_summary(file: Path) -> tuple[FileStats, list[TopicSpec]]:
    """(FileStats, [TopicSpec]) of one complete MCAP file from its summary, whose CRC
    must be good; BagError naming the file and the recover command otherwise."""
    file = Path(file)
    scan = FileScan(file, file.stat().st_size)
    if scan.size:
        with open(file, "rb") as fh, mmap.mmap(fh.fileno(), 0, access=mmap.ACCESS_READ) as buf:
            scan.magic_ok = bytes(buf[:len(MAGIC)]) == MAGIC
            take_summary(scan, buf)
    if not scan.summary_ok or scan.statistics is None:
        what = ("is not an MCAP file" if not scan.magic_ok and not scan.summary_ok else
                "has no valid MCAP summary (the writer was killed, or the file is damaged)")
        raise BagError(f"{file} {what}; {recover_hint(file)}")
    stats = scan.statistics
    specs = [spec_from_channel(c, scan.schemas.get(c.schema_id)) for c in scan.channels.values()]
    counts = {scan.topic(cid): n for cid, n in stats.channel_message_counts.items()}
    result = FileStats(path=file.name, start_ns=stats.message_start_time,
                       end_ns=stats.message_end_time, message_count=stats.message_count,
                       topic_counts=counts, size_bytes=scan.size, chunk_count=stats.chunk_count,
                       compression=tuple(sorted({c.compression for c in scan.chunk_indexes})))
    return result, specs


def bag_info(path) -> BagInfo:
    """BagInfo of a bag directory or single .mcap, from the MCAP summaries (summary CRCs
    checked; chunk CRCs are checked by :func:`verify_bag`)."""
    path = Path(path)
    summaries = [file_summary(f) for f in mcap_files(path)]
    return BagInfo(path=path, files=[s[0] for s in summaries],
                   topics=merge_specs(s[1] for s in summaries))


def verify_bag(path) -> list[FileScan]:
    """Walk every file of a bag checking every chunk CRC (:func:`scan_file`)."""
    return [scan_file(f) for f in mcap_files(path)]


def continuity(path) -> dict[str, Continuity]:
    """Gap accounting (:mod:`rotor_rub_sim.wire.continuity`) of the sample-block and
    keyphasor topics of a bag, in log-time order; damaged chunks are skipped (they are
    reported by :func:`damage_lines`), so their loss shows here as gaps too."""
    contract = load_contract()
    keys = {}
    for spec in merge_specs(_channel_specs(f) for f in mcap_files(path)):
        try:
            keys[spec.name] = contract.by_name(spec.name).key
        except KeyError:
            continue
    found = trackers(keys)
    if found:
        for m in read_bag(path, topics=list(found), on_damage=lambda *_: None):
            found[m.topic].add(m.data)
    return found


def _channel_specs(file: Path) -> list[TopicSpec]:
    scan = FileScan(Path(file), 0)
    with open(file, "rb") as fh:
        if fh.seek(0, 2) == 0:
            return []
        with mmap.mmap(fh.fileno(), 0, access=mmap.ACCESS_READ) as buf:
            take_summary(scan, buf)
    if not scan.summary_ok:
        scan = scan_file(file)
    return [spec_from_channel(c, scan.schemas.get(c.schema_id)) for c in scan.channels.values()]


def damage_lines(scans: list[FileScan]) -> list[str]:
    """One line per problem found by :func:`verify_bag` (empty if the bag is intact)."""
    lines = []
    for s in scans:
        if not s.magic_ok and not s.summary_ok and not s.chunks:
            lines.append(f"{s.path.name}: not an MCAP file")
            continue
        if not s.summary_ok:
            lines.append(f"{s.path.name}: no valid summary (writer killed, or damaged)")
        lines += [d.describe(s.path.name, s.topic) for d in s.damage]
        lost = s.lost_counts()
        if lost:
            lines.append(f"{s.path.name}: {sum(lost.values())} messages lost ("
                         + ", ".join(f"{s.topic(c)} {n}" for c, n in sorted(lost.items())) + ")")
    return lines


def _format_size(size: float) -> str:
    for unit in ("B", "KiB", "MiB", "GiB"):
        if size < 1024 or unit == "GiB":
            return f"{size:.1f} {unit}" if unit != "B" else f"{int(size)} B"
        size /= 1024
    return f"{size:.1f} GiB"


def _format_stamp(ns: int) -> str:
    """'Jan  1 1970 00:00:01.500000000 (1.500000000)' in UTC, as ros2 bag info prints it."""
    sec, nsec = divmod(ns, 1_000_000_000)
    when = datetime.fromtimestamp(sec, tz=timezone.utc)
    return f"{when:%b} {when.day:2d} {when:%Y %H:%M:%S}.{nsec:09d} ({sec}.{nsec:09d})"


def info_text(path, scans: list[FileScan] | None = None,
              gaps: dict[str, Continuity] | None = None) -> str:
    """A ``ros2 bag info``-style report of a bag (times UTC); with ``scans`` (from
    :func:`verify_bag`) also its integrity, with ``gaps`` (from :func:`continuity`) the
    gaps in sample blocks and keyphasor marks. A bag whose summaries are unreadable
    gives only those parts."""
    try:
        info = bag_info(path)
    except BagError:
        if scans is None:
            raise
        info = None
    lines = []
    if info is not None:
        pad = " " * 19
        compression = ", ".join(c or "none" for c in info.compression)
        topic_lines = [f"Topic: {t.name} | Type: {t.type} | Count: {info.topic_counts[t.name]} | "
                       f"Serialization Format: {t.serialization_format}" for t in info.topics]
        lines += [
            "Files:             " + f"\n{pad}".join(f.path for f in info.files),
            f"Bag size:          {_format_size(info.size_bytes)}",
            f"Storage id:        {info.storage_id}",
            f"ROS Distro:        {info.ros_distro}",
            f"Duration:          {info.duration_ns / 1e9:.9f}s",
            f"Start:             {_format_stamp(info.start_ns)}",
            f"End:               {_format_stamp(info.end_ns)}",
            f"Messages:          {info.message_count}",
            f"Chunks:            {info.chunk_count} ({compression})",
            "Topic information: " + f"\n{pad}".join(topic_lines),
        ]
    if scans is not None:
        problems = damage_lines(scans)
        chunks = sum(len(s.chunks) for s in scans)
        if problems:
            lines.append(f"Integrity:         DAMAGED ({chunks} chunks with a good CRC); "
                         f"{recover_hint(scans[0].path)}")
            lines += [f"  {p}" for p in problems]
        else:
            lines.append(f"Integrity:         OK ({chunks} chunks, every CRC good)")
    if gaps:
        pad = "\n" + " " * 19
        lines.append("Continuity:        " + pad.join(c.describe(name) for name, c in gaps.items()))
    return "\n".join(lines) + "\n"


__all__ = ["BagInfo", "bag_info", "continuity", "damage_lines", "file_summary", "info_text",
           "verify_bag"]
