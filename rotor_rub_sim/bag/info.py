"""What a bag holds, from its MCAP summaries: :func:`bag_info`, :func:`info_text`."""
from __future__ import annotations

import struct
from dataclasses import dataclass
from datetime import datetime, timezone
from pathlib import Path

from mcap.exceptions import McapError
from mcap.reader import make_reader

from rotor_rub_sim.bag.metadata import (ROS_DISTRO, STORAGE_ID, BagError, FileStats, TopicSpec,
                                        mcap_files, merge_specs, spec_from_channel, time_span)

# what a torn / summary-less MCAP file makes the mcap reader raise
_RECOVERABLE = (McapError, EOFError, ValueError, KeyError, IndexError, OSError, MemoryError,
                struct.error)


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


def read_summary(file: Path):
    """(FileStats, [TopicSpec]) of one complete MCAP file; BagError without summary."""
    with open(file, "rb") as stream:
        try:
            summary = make_reader(stream).get_summary()
        except _RECOVERABLE as exc:
            raise BagError(f"{file}: no readable MCAP summary ({exc}); run recover()") from exc
    if summary is None or summary.statistics is None:
        raise BagError(f"{file}: MCAP summary/statistics missing; run recover()")
    stats = summary.statistics
    specs = [spec_from_channel(c, summary.schemas.get(c.schema_id))
             for c in summary.channels.values()]
    topic_of = {c.id: c.topic for c in summary.channels.values()}
    counts = {topic_of[cid]: n for cid, n in stats.channel_message_counts.items()}
    result = FileStats(path=file.name, start_ns=stats.message_start_time,
                       end_ns=stats.message_end_time, message_count=stats.message_count,
                       topic_counts=counts, size_bytes=file.stat().st_size,
                       chunk_count=stats.chunk_count,
                       compression=tuple(sorted({c.compression for c in summary.chunk_indexes})))
    return result, specs


def bag_info(path) -> BagInfo:
    """BagInfo of a bag directory or single .mcap, from the MCAP summaries."""
    path = Path(path)
    summaries = [read_summary(f) for f in mcap_files(path)]
    return BagInfo(path=path, files=[s[0] for s in summaries],
                   topics=merge_specs(s[1] for s in summaries))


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


def info_text(path) -> str:
    """A ``ros2 bag info``-style report of a bag (times UTC)."""
    info = bag_info(path)
    pad = " " * 19
    compression = ", ".join(c or "none" for c in info.compression)
    topic_lines = [f"Topic: {t.name} | Type: {t.type} | Count: {info.topic_counts[t.name]} | "
                   f"Serialization Format: {t.serialization_format}" for t in info.topics]
    lines = [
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
    return "\n".join(lines) + "\n"


__all__ = ["BagInfo", "bag_info", "info_text", "read_summary"]
