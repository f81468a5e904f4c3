"""Repair a bag whose writer died (SIGKILL, power loss): :func:`recover`."""
from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path

from mcap.records import Channel, Chunk, DataEnd, Footer, Header, Message, Schema
from mcap.stream_reader import StreamReader, breakup_chunk
from mcap.writer import CompressionType
from mcap.writer import Writer as McapWriter

from rotor_rub_sim.bag.info import read_summary
from rotor_rub_sim.bag.metadata import (COMPRESSIONS, DEFAULT_CHUNK_SIZE, LIBRARY, PROFILE,
                                        BagError, FileStats, bag_metadata, dump_yaml,
                                        merge_specs, spec_from_channel, split_index,
                                        write_metadata)
from rotor_rub_sim.bag.writer import Sink


@dataclass
class RecoveredFile:
    """Outcome of :func:`recover` for one MCAP file."""

    path: Path
    message_count: int
    truncated: bool  # True if the file had no summary and was rewritten
    dropped_bytes: int = 0  # bytes after the last complete chunk (lost)


@dataclass
class _Scan:
    """What survives in a truncated MCAP file."""

    header: Header | None = None
    schemas: dict = field(default_factory=dict)  # id -> Schema
    channels: dict = field(default_factory=dict)  # id -> Channel
    messages: list = field(default_factory=list)  # Message records in file order
    compression: str = "zstd"
    good_end: int = 0  # file offset after the last fully usable record


def _take(scan: _Scan, record) -> None:
    """Account one record (top level or from a chunk) into the scan."""
    if isinstance(record, Schema):
        scan.schemas[record.id] = record
    elif isinstance(record, Channel):
        scan.channels[record.id] = record
    elif isinstance(record, Message):
        scan.messages.append(record)
    elif isinstance(record, Header):
        scan.header = record


def _scan_truncated(file: Path) -> _Scan:
    """Read every complete, CRC-valid record of a (possibly truncated) MCAP file.

    mcap's StreamReader stops with an exception at the torn end; a partially
    written chunk fails its CRC / decompression and is dropped whole.
    """
    scan = _Scan()
    with open(file, "rb") as raw:
        reader = StreamReader(raw, emit_chunks=True)
        records = reader.records
        while True:
            try:
                record = next(records)
                if isinstance(record, Chunk):
                    inner = breakup_chunk(record, validate_crc=True)
                    scan.compression = record.compression or "none"
                    for item in inner:
                        _take(scan, item)
                elif isinstance(record, (DataEnd, Footer)):
                    break
                else:
                    _take(scan, record)
                scan.good_end = raw.tell()
            except StopIteration:
                break
            except Exception:  # noqa: BLE001 - torn tail: EndOfFile, struct.error, zstd/lz4/CRC
                break
    return scan


def _rewrite(file: Path, scan: _Scan) -> int:
    """Write the scanned content as a complete MCAP file in place; returns messages kept."""
    tmp = file.with_name(file.name + ".recovering")
    tmp.unlink(missing_ok=True)
    sink = Sink(tmp)
    mcap = McapWriter(sink, compression=COMPRESSIONS.get(scan.compression, CompressionType.ZSTD),
                      chunk_size=DEFAULT_CHUNK_SIZE)
    header = scan.header
    mcap.start(profile=header.profile if header else PROFILE,
               library=header.library if header else LIBRARY)
    schema_ids = {sid: mcap.register_schema(s.name, s.encoding, s.data)
                  for sid, s in scan.schemas.items()}
    channel_ids, stats, specs = {}, FileStats(file.name), []
    for cid, c in scan.channels.items():
        channel_ids[cid] = mcap.register_channel(c.topic, c.message_encoding,
                                                 schema_ids.get(c.schema_id, 0), dict(c.metadata))
        specs.append(spec_from_channel(c, scan.schemas.get(c.schema_id)))
    kept = 0
    for m in scan.messages:
        if m.channel_id not in channel_ids:
            continue
        mcap.add_message(channel_ids[m.channel_id], log_time=m.log_time, data=m.data,
                         publish_time=m.publish_time, sequence=m.sequence)
        stats.add(scan.channels[m.channel_id].topic, m.log_time)
        kept += 1
    mcap.add_metadata("rosbag2", {"serialized_metadata": dump_yaml(bag_metadata(specs, [stats]))})
    mcap.finish()
    sink.close()
    os.replace(tmp, file)
    return kept


def _recover_file(file: Path) -> RecoveredFile:
    """Keep a complete file as is; rebuild a truncated one from its complete chunks."""
    try:
        return RecoveredFile(file, read_summary(file)[0].message_count, truncated=False)
    except BagError:
        pass
    size = file.stat().st_size
    scan = _scan_truncated(file)
    kept = _rewrite(file, scan)
    return RecoveredFile(file, kept, truncated=True, dropped_bytes=size - scan.good_end)


def recover(path) -> list[RecoveredFile]:
    """Repair a bag whose writer died (SIGKILL, power loss): no summary / no metadata.yaml.

    Every ``*.mcap`` of the directory (or the single file given) without a
    valid summary is rewritten in place with all messages of its complete
    chunks (in file order; the torn tail is dropped), then metadata.yaml is
    regenerated from the files' summaries. Complete files are left untouched.
    """
    path = Path(path)
    files = [path] if path.is_file() else sorted(path.glob("*.mcap"), key=split_index)
    if not files:
        raise BagError(f"no .mcap files at {path}")
    results = [_recover_file(f) for f in files]
    if path.is_dir():
        summaries = [read_summary(f) for f in files]
        write_metadata(path, bag_metadata(merge_specs(s[1] for s in summaries),
                                          [s[0] for s in summaries]))
    return results


__all__ = ["RecoveredFile", "recover"]
