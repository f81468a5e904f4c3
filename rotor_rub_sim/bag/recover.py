"""Salvage a damaged or unfinished bag into a NEW bag: :func:`recover`.

The original is never written to. Each ``.mcap`` is walked record by record
(:func:`rotor_rub_sim.bag.scan.scan_file`): every chunk whose CRC is good is
kept, also after a damaged stretch, a damaged file magic or summary (the scan
resynchronises on the next CRC-valid chunk), and copied message by message
into ``<out>/<same file name>`` with a fresh summary; then ``metadata.yaml``
is written for the new bag, keeping the original's ``custom_data``. What was
lost is reported per file: the damaged byte ranges with their log times, and
the messages per topic (from the summary statistics or the message indexes
that survived). A file that is not MCAP at all is refused, untouched.
"""
from __future__ import annotations

import contextlib
import mmap
from dataclasses import dataclass, field
from pathlib import Path

import yaml

from mcap.records import Message
from mcap.writer import CompressionType
from mcap.writer import Writer as McapWriter

from rotor_rub_sim.bag.metadata import (DEFAULT_CHUNK_SIZE, LIBRARY, OPEN_METADATA, PROFILE,
                                        BagError, FileStats, bag_metadata, dump_yaml,
                                        merge_specs, read_metadata, spec_from_channel,
                                        split_index, write_metadata)
from rotor_rub_sim.bag.scan import MAGIC, FileScan, chunk_at, scan_file
from rotor_rub_sim.bag.writer import Sink

ROSBAG2_METADATA = "rosbag2"  # the per-file metadata record, regenerated for the new file
_COMPRESSION = {"zstd": CompressionType.ZSTD, "lz4": CompressionType.LZ4, "": CompressionType.NONE}


@dataclass
class RecoveredFile:
    """Outcome of :func:`recover` for one MCAP file."""

    path: Path                      # the original file
    message_count: int              # messages salvaged
    complete: bool                  # the original was complete and CRC-valid
    salvaged: dict = field(default_factory=dict)  # topic -> messages kept
    lost: dict | None = None        # topic -> messages lost; None = not known (torn tail)
    damage: list = field(default_factory=list)    # one line per damaged stretch
    torn_bytes: int = 0             # bytes of an unfinished last record

    @property
    def truncated(self) -> bool:
        """True if anything of this file was damaged or missing."""
        return not self.complete


@dataclass
class Recovery:
    """Outcome of :func:`recover`: the new bag (None if nothing needed recovering)."""

    source: Path
    out: Path | None
    files: list[RecoveredFile]

    @property
    def message_count(self) -> int:
        return sum(f.message_count for f in self.files)


def _is_mcap(scan: FileScan) -> bool:
    """MCAP by its magic, summary or a valid chunk, or the first bytes of a magic (a
    writer killed within its first write)."""
    if scan.magic_ok or scan.summary_ok or scan.chunks:
        return True
    with open(scan.path, "rb") as fh:
        start = fh.read(len(MAGIC))
    return len(start) < len(MAGIC) and MAGIC.startswith(start)


def _write_salvage(src: Path, scan: FileScan, dst: Path) -> tuple[FileStats, list]:
    """Copy the good chunks' messages (file order) and the metadata records into ``dst``."""
    compression = _COMPRESSION.get(scan.chunks[0].compression if scan.chunks else "zstd",
                                   CompressionType.ZSTD)
    sink = Sink(dst)
    mcap = McapWriter(sink, compression=compression, chunk_size=DEFAULT_CHUNK_SIZE)
    header = scan.header
    mcap.start(profile=header.profile if header else PROFILE,
               library=header.library if header else LIBRARY)
    schema_ids = {sid: mcap.register_schema(s.name, s.encoding, s.data)
                  for sid, s in scan.schemas.items()}
    channel_ids, specs = {}, []
    for cid, c in scan.channels.items():
        channel_ids[cid] = mcap.register_channel(c.topic, c.message_encoding,
                                                 schema_ids.get(c.schema_id, 0), dict(c.metadata))
        specs.append(spec_from_channel(c, scan.schemas.get(c.schema_id)))
    stats = FileStats(dst.name)
    # (an empty file -- a writer killed before its first write -- has no chunk, and
    # mmap refuses a length of 0)
    with open(src, "rb") as fh, (mmap.mmap(fh.fileno(), 0, access=mmap.ACCESS_READ)
                                 if scan.chunks else contextlib.nullcontext(b"")) as buf:
        for chunk in scan.chunks:  # re-read one chunk at a time: memory stays bounded
            found = chunk_at(buf, chunk.offset, chunk.end)
            for m in (r for r in found[2] if isinstance(r, Message)):
                if m.channel_id not in channel_ids:
                    continue  # its channel record was in a lost chunk: the topic is unknown
                mcap.add_message(channel_ids[m.channel_id], log_time=m.log_time, data=m.data,
                                 publish_time=m.publish_time, sequence=m.sequence)
                stats.add(scan.channels[m.channel_id].topic, m.log_time)
    for a in scan.attachments:
        mcap.add_attachment(a.create_time, a.log_time, a.name, a.media_type, a.data)
    for md in scan.metadata:
        if md.name != ROSBAG2_METADATA:
            mcap.add_metadata(md.name, dict(md.metadata))
    mcap.add_metadata(ROSBAG2_METADATA,
                      {"serialized_metadata": dump_yaml(bag_metadata(specs, [stats]))})
    mcap.finish()
    sink.close()
    stats.size_bytes = dst.stat().st_size
    return stats, specs


def _outcome(src: Path, scan: FileScan, stats: FileStats | None) -> RecoveredFile:
    lost = scan.lost_counts()
    return RecoveredFile(
        path=src, message_count=stats.message_count if stats else 0, complete=scan.ok,
        salvaged=dict(stats.topic_counts) if stats else {},
        lost=None if lost is None else {scan.topic(cid): n for cid, n in lost.items()},
        damage=[d.describe(src.name, scan.topic) for d in scan.damage],
        torn_bytes=scan.torn_tail)


def default_out(path: Path) -> Path:
    """``<bag>_recovered`` beside a bag directory, ``<stem>_recovered.mcap`` for a file."""
    if path.is_file():
        return path.with_name(f"{path.stem}_recovered.mcap")
    return path.with_name(f"{path.name}_recovered")


def recover(path, out=None) -> Recovery:
    """Salvage the bag at ``path`` (directory or single .mcap) into ``out`` (a new
    directory, or a new .mcap for a single file; default :func:`default_out`).

    Nothing is written when every file is complete and CRC-valid and the directory
    has its metadata.yaml (``Recovery.out`` is None then). Raises :class:`BagError`
    (before writing anything) for a path without .mcap files, a file that is not
    MCAP, or an ``out`` that exists.
    """
    path = Path(path)
    if not path.exists():
        raise BagError(f"no bag at {path}")
    files = [path] if path.is_file() else sorted(path.glob("*.mcap"), key=split_index)
    if not files:
        raise BagError(f"no .mcap files in {path}")
    scans = [scan_file(f) for f in files]
    for f, s in zip(files, scans):
        if not _is_mcap(s):
            raise BagError(f"{f} is not an MCAP file (no MCAP magic, summary or valid chunk); "
                           "left untouched")
    has_metadata = path.is_file() or read_metadata(path) is not None
    if all(s.ok for s in scans) and has_metadata:
        return Recovery(path, None, [_outcome(f, s, _summary_stats(s)) for f, s in
                                     zip(files, scans)])
    out = Path(out) if out else default_out(path)
    if out.exists():
        raise BagError(f"{out} exists: recovery writes a new bag; give another --out")
    if path.is_file():
        stats, _ = _write_salvage(path, scans[0], out)
        return Recovery(path, out, [_outcome(path, scans[0], stats)])
    out.mkdir(parents=True)
    results, all_stats, all_specs = [], [], []
    for f, s in zip(files, scans):
        stats, specs = _write_salvage(f, s, out / f"{out.name}_{len(all_stats)}.mcap")
        results.append(_outcome(f, s, stats))
        all_stats.append(stats)
        all_specs.append(specs)
    original = read_metadata(path) or {}
    custom = dict(original.get("custom_data") or {}) or _custom_data_of_records(scans)
    custom["rotor_rub_sim.recovered_from"] = str(path)
    write_metadata(out, bag_metadata(merge_specs(all_specs), all_stats, custom))
    return Recovery(path, out, results)


def _custom_data_of_records(scans: list[FileScan]) -> dict:
    """The bag's custom_data from a file's ``rosbag2`` metadata record (each closed file
    carries it), for a bag whose metadata.yaml is gone or unreadable; failing that (one
    file SIGKILLed while being written), from the record the writer puts in every file
    when it opens it (:data:`OPEN_METADATA`: the custom_data known then)."""
    for scan in scans:
        for record in scan.metadata:
            if record.name != ROSBAG2_METADATA:
                continue
            try:
                info = yaml.safe_load(record.metadata.get("serialized_metadata", "")) or {}
            except yaml.YAMLError:
                continue
            if isinstance(info, dict) and isinstance(info.get("custom_data"), dict):
                return {str(k): str(v) for k, v in info["custom_data"].items()}
    for scan in scans:
        for record in scan.metadata:
            if record.name == OPEN_METADATA:
                return {str(k): str(v) for k, v in record.metadata.items()}
    return {}


def _summary_stats(scan: FileScan) -> FileStats:
    """FileStats of a complete file from what the scan counted."""
    stats = FileStats(scan.path.name, message_count=sum(scan.salvaged_counts().values()))
    stats.topic_counts = {scan.topic(cid): n for cid, n in scan.salvaged_counts().items()}
    return stats


def recovery_lines(result: Recovery) -> list[str]:
    """The human report of a recovery: per file, what was kept and what was lost."""
    lines = []
    if result.out is None:
        lines.append(f"{result.source}: complete, every chunk CRC-valid; nothing written")
    for r in result.files:
        if r.complete:
            lines.append(f"{r.path.name}: {r.message_count} messages, complete")
            continue
        lost = ("unknown number of messages lost" if r.lost is None else
                f"{sum(r.lost.values())} messages lost"
                + (f" ({', '.join(f'{t} {n}' for t, n in sorted(r.lost.items()))})"
                   if r.lost else ""))
        lines.append(f"{r.path.name}: {r.message_count} messages salvaged, {lost}")
        lines += [f"  damaged: {d}" for d in r.damage]
    if result.out is not None:
        lines.append(f"recovered bag -> {result.out} ({result.message_count} messages); "
                     f"the original {result.source} is unchanged")
    return lines


__all__ = ["Recovery", "RecoveredFile", "default_out", "recover", "recovery_lines"]
