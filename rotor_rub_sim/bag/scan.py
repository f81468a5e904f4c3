"""Record-level, CRC-checked walk over one MCAP file, tolerant of damage.

The ``mcap`` readers trust a file: the summary's chunk indexes are followed
without checking the summary CRC, chunk CRCs are checked only on request, and a
damaged record header (a wrong length) ends the stream. Here every record is
checked where the format allows (chunk CRC of the uncompressed records, summary
CRC of the footer) and a damaged stretch is skipped by searching for the next
chunk record whose CRC is good, so everything that survived is found:

* :func:`read_summary` -- the summary section, only if its CRC is good;
* :func:`chunk_at` -- the records of the chunk at an offset, CRC-checked;
* :func:`scan_file` -- the walk: good chunks, damaged byte ranges (with the log
  times and per-topic message counts the chunk header, the message indexes after
  it or the summary still give), a torn tail, the schemas, channels, metadata and
  attachments found.

Only the standard library and ``mcap``'s record classes are used.
"""
from __future__ import annotations

import mmap
import struct
import zlib
from dataclasses import dataclass, field
from io import BytesIO
from pathlib import Path

from mcap.data_stream import ReadDataStream
from mcap.exceptions import EndOfFile, McapError
from mcap.opcode import Opcode
from mcap.records import (Attachment, Channel, Chunk, ChunkIndex, DataEnd, Footer, Header,
                          Message, MessageIndex, Metadata, Schema, Statistics)
from mcap.stream_reader import StreamReader, breakup_chunk

MAGIC = b"\x89MCAP0\r\n"
RECORD_HEAD = 9                      # opcode (u8) + content length (u64)
FOOTER_LENGTH = 8 + 8 + 4            # summary_start, summary_offset_start, summary_crc
CHUNK_FIXED = 8 + 8 + 8 + 4 + 4 + 8  # chunk fields besides the compression string and data
COMPRESSION_NAMES = ("", "zstd", "lz4")
MAX_UNCOMPRESSED = 1 << 32           # a chunk header claiming more is not a chunk
# anything a damaged record can make parsing raise
PARSE_ERRORS = (McapError, EOFError, ValueError, KeyError, IndexError, OverflowError,
                MemoryError, UnicodeDecodeError, struct.error, zlib.error, RuntimeError)
_KNOWN = {int(o) for o in Opcode}


@dataclass
class GoodChunk:
    """A chunk whose CRC is good: where it is and what it holds."""

    offset: int
    end: int
    start_ns: int
    end_ns: int
    compression: str
    counts: dict = field(default_factory=dict)  # channel id -> messages


@dataclass
class Damage:
    """A stretch of a file that could not be read.

    ``start_ns``/``end_ns``: log times of the messages lost there, when a chunk
    header or the summary's chunk index still says; ``counts``: channel id ->
    messages lost, when the message indexes after the chunk still say.
    """

    offset: int
    end: int
    reason: str
    start_ns: int | None = None
    end_ns: int | None = None
    counts: dict = field(default_factory=dict)

    @property
    def size(self) -> int:
        return self.end - self.offset

    def describe(self, file_name: str, topic_of=None) -> str:
        """'w_0.mcap bytes 3994290..4487202 (log time 4.610..5.170 s; 502 messages:
        /rotor/probes 56, ...): chunk fails its CRC / decompression'."""
        parts = []
        if self.start_ns is not None:
            parts.append(f"log time {self.start_ns * 1e-9:.3f}..{self.end_ns * 1e-9:.3f} s")
        if self.counts:
            name = topic_of or (lambda cid: f"<channel {cid}>")
            per_topic = ", ".join(f"{name(cid)} {n}" for cid, n in sorted(self.counts.items()))
            parts.append(f"{sum(self.counts.values())} messages: {per_topic}")
        where = f" ({'; '.join(parts)})" if parts else ""
        return f"{file_name} bytes {self.offset}..{self.end}{where}: {self.reason}"


@dataclass
class FileScan:
    """Everything :func:`scan_file` found in one MCAP file."""

    path: Path
    size: int
    magic_ok: bool = False
    header: Header | None = None
    schemas: dict = field(default_factory=dict)     # id -> Schema
    channels: dict = field(default_factory=dict)    # id -> Channel
    metadata: list = field(default_factory=list)    # Metadata records in file order
    attachments: list = field(default_factory=list)
    chunks: list = field(default_factory=list)      # GoodChunk in file order
    damage: list = field(default_factory=list)      # Damage in file order
    statistics: Statistics | None = None            # from a CRC-valid summary
    chunk_indexes: list = field(default_factory=list)
    summary_ok: bool = False
    torn_tail: int = 0                              # bytes after the last record (writer killed)

    @property
    def ok(self) -> bool:
        """Complete and undamaged: magic, summary with good CRC, every chunk CRC good."""
        return self.magic_ok and self.summary_ok and not self.damage and not self.torn_tail

    def salvaged_counts(self) -> dict[int, int]:
        """Channel id -> messages in good chunks."""
        out: dict[int, int] = {}
        for c in self.chunks:
            for cid, n in c.counts.items():
                out[cid] = out.get(cid, 0) + n
        return out

    def lost_counts(self) -> dict[int, int] | None:
        """Channel id -> messages lost (from the summary statistics or the message
        indexes of the damaged chunks); None when nothing says how many were there."""
        if self.statistics is not None:
            got = self.salvaged_counts()
            lost = {cid: n - got.get(cid, 0)
                    for cid, n in self.statistics.channel_message_counts.items()}
            return {cid: n for cid, n in lost.items() if n > 0}
        if any(d.counts for d in self.damage):
            lost: dict[int, int] = {}
            for d in self.damage:
                for cid, n in d.counts.items():
                    lost[cid] = lost.get(cid, 0) + n
            return lost
        return None if (self.damage or self.torn_tail) else {}

    def topic(self, channel_id: int) -> str:
        channel = self.channels.get(channel_id)
        return channel.topic if channel else f"<channel {channel_id}>"


def _stream(buf, start: int, end: int) -> ReadDataStream:
    return ReadDataStream(BytesIO(buf[start:end]))


def _head(buf, pos: int, limit: int) -> tuple[int, int] | None:
    """(opcode, end of record) of a plausible record at ``pos``, else None."""
    if pos + RECORD_HEAD > limit:
        return None
    opcode = buf[pos]
    (length,) = struct.unpack_from("<Q", buf, pos + 1)
    end = pos + RECORD_HEAD + length
    if opcode not in _KNOWN or end > limit:
        return None
    return opcode, end


def chunk_at(buf, pos: int, limit: int, resync: bool = False) -> tuple[Chunk, int, list] | None:
    """(chunk, end offset, its records) if a valid chunk starts at ``pos``, else None.

    A chunk written without a CRC (``uncompressed_crc`` 0: valid MCAP, "do not check")
    is accepted where a record is known to start (the record walk, an index offset) if
    it decompresses and parses; on a ``resync`` (a search through damaged bytes for the
    next chunk opcode) there is nothing to tell it from a look-alike, so it is not."""
    if pos + RECORD_HEAD + CHUNK_FIXED > limit or buf[pos] != Opcode.CHUNK:
        return None
    (length,) = struct.unpack_from("<Q", buf, pos + 1)
    end = pos + RECORD_HEAD + length
    if length < CHUNK_FIXED or end > limit:
        return None
    body = pos + RECORD_HEAD
    uncompressed_size, crc, name_len = struct.unpack_from("<QII", buf, body + 16)
    if name_len > 4 or uncompressed_size > MAX_UNCOMPRESSED:
        return None
    name = bytes(buf[body + 32: body + 32 + name_len])
    (data_len,) = struct.unpack_from("<Q", buf, body + 32 + name_len)
    if name.decode("latin-1") not in COMPRESSION_NAMES or 32 + name_len + 8 + data_len != length:
        return None
    if crc == 0 and resync:  # written without CRC: nothing to check a look-alike against
        return None
    try:
        chunk = Chunk.read(_stream(buf, body, end))
        records = breakup_chunk(chunk, validate_crc=True)
    except Exception:  # noqa: BLE001 - zstd / lz4 / CRC / parse errors of a damaged chunk
        return None
    return chunk, end, records


def _chunk_header_times(buf, pos: int, limit: int) -> tuple[int, int] | None:
    """Log-time range a chunk header at ``pos`` claims (damaged data, intact header)."""
    if pos + RECORD_HEAD + 16 > limit or buf[pos] != Opcode.CHUNK:
        return None
    start, end = struct.unpack_from("<QQ", buf, pos + RECORD_HEAD)
    return (start, end) if start <= end else None


def _next_chunk(buf, pos: int, limit: int):
    """The first CRC-valid chunk at or after ``pos``: (offset, chunk, end, records) or None."""
    chunk_opcode = bytes([Opcode.CHUNK])
    while True:
        pos = buf.find(chunk_opcode, pos, limit)
        if pos < 0:
            return None
        found = chunk_at(buf, pos, limit, resync=True)
        if found is not None:
            return (pos, *found)
        pos += 1


def read_summary(buf) -> tuple[int, list] | None:
    """(summary start, records) of a file whose footer and summary CRC are good, else None."""
    size = len(buf)
    footer_at = size - len(MAGIC) - RECORD_HEAD - FOOTER_LENGTH
    if footer_at < len(MAGIC) or bytes(buf[size - len(MAGIC):]) != MAGIC:
        return None
    if buf[footer_at] != Opcode.FOOTER:
        return None
    try:
        footer = Footer.read(_stream(buf, footer_at + RECORD_HEAD, size - len(MAGIC)))
    except PARSE_ERRORS:
        return None
    start = footer.summary_start
    if start == 0 or not len(MAGIC) <= start <= footer_at:
        return None
    if footer.summary_crc:
        crc = zlib.crc32(buf[start:footer_at + RECORD_HEAD + 16])
        if crc != footer.summary_crc:
            return None
    try:
        reader = StreamReader(BytesIO(buf[start:footer_at]), skip_magic=True)
        records = []
        iterator = reader.records
        while True:
            try:
                records.append(next(iterator))
            except (StopIteration, EndOfFile):
                break
    except PARSE_ERRORS:
        return None
    return start, records


def take_summary(scan: FileScan, buf) -> int:
    """Fill schemas/channels/statistics/chunk indexes from a good summary; returns where
    the data section ends (the summary start, or the file size without one)."""
    found = read_summary(buf)
    if found is None:
        return len(buf)
    start, records = found
    scan.summary_ok = True
    for r in records:
        if isinstance(r, Schema):
            scan.schemas[r.id] = r
        elif isinstance(r, Channel):
            scan.channels[r.id] = r
        elif isinstance(r, Statistics):
            scan.statistics = r
        elif isinstance(r, ChunkIndex):
            scan.chunk_indexes.append(r)
    return start


def _take_chunk(scan: FileScan, pos: int, chunk: Chunk, end: int, records: list) -> None:
    counts: dict[int, int] = {}
    for r in records:
        if isinstance(r, Schema):
            scan.schemas.setdefault(r.id, r)
        elif isinstance(r, Channel):
            scan.channels.setdefault(r.id, r)
        elif isinstance(r, Message):
            counts[r.channel_id] = counts.get(r.channel_id, 0) + 1
    scan.chunks.append(GoodChunk(pos, end, chunk.message_start_time, chunk.message_end_time,
                                 chunk.compression, counts))


_READERS = {Opcode.HEADER: Header, Opcode.SCHEMA: Schema, Opcode.CHANNEL: Channel,
            Opcode.METADATA: Metadata, Opcode.ATTACHMENT: Attachment,
            Opcode.MESSAGE_INDEX: MessageIndex, Opcode.DATA_END: DataEnd}


def _take_record(scan: FileScan, opcode: int, buf, pos: int, end: int, last: object) -> bool:
    """Parse a non-chunk record of the data section; False if it does not parse."""
    cls = _READERS.get(opcode)
    if cls is None:
        return True  # summary-section or unknown record type in the data section: skip it
    try:
        stream = _stream(buf, pos + RECORD_HEAD, end)
        record = cls.read(stream) if cls is not Message else None
    except PARSE_ERRORS:
        return False
    if isinstance(record, Header):
        scan.header = record
    elif isinstance(record, Schema):
        scan.schemas.setdefault(record.id, record)
    elif isinstance(record, Channel):
        scan.channels.setdefault(record.id, record)
    elif isinstance(record, Metadata):
        scan.metadata.append(record)
    elif isinstance(record, Attachment):
        scan.attachments.append(record)
    elif isinstance(record, MessageIndex) and isinstance(last, Damage):
        last.counts[record.channel_id] = last.counts.get(record.channel_id, 0) + len(record.records)
    return True


def _times_from_index(scan: FileScan, damage: Damage) -> None:
    """Log-time range and chunk count of the indexed chunks inside a damaged stretch."""
    inside = [ci for ci in scan.chunk_indexes
              if damage.offset <= ci.chunk_start_offset < damage.end]
    if inside:
        damage.start_ns = min(ci.message_start_time for ci in inside)
        damage.end_ns = max(ci.message_end_time for ci in inside)


def _add_damage(scan: FileScan, damage: Damage) -> Damage:
    """Append, or extend the previous damage if the two touch."""
    if scan.damage and scan.damage[-1].end == damage.offset:
        prev = scan.damage[-1]
        prev.end = damage.end
        if "torn" in damage.reason:
            prev.reason = damage.reason
        return prev
    scan.damage.append(damage)
    return damage


def scan_file(path) -> FileScan:
    """Walk one MCAP file record by record, checking every CRC (see module docstring)."""
    path = Path(path)
    size = path.stat().st_size
    scan = FileScan(path, size)
    if size == 0:
        return scan
    with open(path, "rb") as fh, mmap.mmap(fh.fileno(), 0, access=mmap.ACCESS_READ) as buf:
        scan.magic_ok = bytes(buf[:len(MAGIC)]) == MAGIC
        limit = take_summary(scan, buf)
        pos, last = len(MAGIC), None
        if not scan.magic_ok:
            scan.damage.append(Damage(0, len(MAGIC), "bad file magic"))
        while pos < limit:
            head = _head(buf, pos, limit)
            if head is not None and head[0] == Opcode.DATA_END:
                break
            found = chunk_at(buf, pos, limit) if head and head[0] == Opcode.CHUNK else None
            if found is not None:
                _take_chunk(scan, pos, *found)
                pos, last = found[1], None
                continue
            if head is not None and head[0] != Opcode.CHUNK:
                if _take_record(scan, head[0], buf, pos, head[1], last):
                    pos = head[1]
                    continue
            # damaged: a chunk failing its CRC (skip exactly that record, the message
            # indexes after it still say what it held), or no plausible record here
            # (resynchronise on the next CRC-valid chunk)
            nxt = None if head is not None else _next_chunk(buf, pos + 1, limit)
            if head is not None:
                stop = head[1]
                reason = ("chunk fails its CRC / decompression" if head[0] == Opcode.CHUNK
                          else f"unreadable {Opcode(head[0]).name.lower()} record")
            elif nxt is None and not scan.summary_ok:
                stop, reason = limit, "torn tail (the writer stopped mid-record)"
                scan.torn_tail = limit - pos
            else:
                stop = nxt[0] if nxt else limit
                reason = "unreadable record (damaged record header)"
            damage = _add_damage(scan, Damage(pos, stop, reason))
            times = _chunk_header_times(buf, pos, limit)
            if times and damage.start_ns is None:
                damage.start_ns, damage.end_ns = times
            if scan.summary_ok:
                _times_from_index(scan, damage)
            pos, last = stop, damage
            if nxt is not None:
                _take_chunk(scan, nxt[0], *nxt[1:])
                pos, last = nxt[2], None
    return scan


__all__ = ["Damage", "FileScan", "GoodChunk", "MAGIC", "chunk_at", "read_summary", "scan_file",
           "take_summary"]
