"""Read the messages of a bag directory or a single .mcap file (:func:`read_bag`).

Every chunk is checked against its CRC as it is read. The chunks are found
through the summary's chunk indexes when the summary's own CRC is good, else by
a record-level scan of the file (:mod:`.scan`), so a file whose writer was
killed, or whose magic or summary is damaged, is still read. A damaged chunk is
reported to ``on_damage`` (default: raise :class:`BagError` naming the file, the
byte range, the log times and the messages lost there).
"""
from __future__ import annotations

import heapq
import mmap
from pathlib import Path
from typing import Callable, Iterator, NamedTuple

from mcap.records import Message

from rotor_rub_sim.bag.metadata import BagError, mcap_files
from rotor_rub_sim.bag.scan import (MAGIC, Damage, FileScan, GoodChunk, chunk_at, scan_file,
                                    take_summary)

from rotor_rub_sim.wire.contract import load_contract

#: ``on_damage(file, damage, scan)``: called once per damaged stretch of a file
DamageHandler = Callable[[Path, Damage, FileScan], None]


class BagMessage(NamedTuple):
    """One stored message: topic name, type, stamp (log time, ns), CDR bytes."""

    topic: str
    type: str
    stamp_ns: int
    data: bytes


def recover_hint(file: Path) -> str:
    """The command that salvages a damaged bag, for error messages."""
    # <name>/<name>_<i>.mcap: name the bag directory, else the file itself
    bag = file.parent if file.name.startswith(file.parent.name + "_") else file
    return f"salvage the rest with `rotor-rub-sim bag recover {bag}`"


def raise_on_damage(file: Path, damage: Damage, scan: FileScan) -> None:
    """Default ``on_damage``: a BagError naming what is damaged and how to salvage the rest."""
    raise BagError(f"damaged bag: {damage.describe(file.name, scan.topic)}; {recover_hint(file)}")


def _topic_filter(topics) -> list[str] | None:
    """Topic names from names or contract keys (None = all)."""
    if topics is None:
        return None
    if isinstance(topics, str):
        topics = [topics]
    contract = load_contract()
    return [t if t.startswith("/") else contract.resolve(t).name for t in topics]


def file_layout(file: Path, buf) -> FileScan:
    """Schemas, channels and chunk positions of a file: from a CRC-valid summary with
    chunk indexes (chunk CRCs checked later, as each chunk is read), else a full scan."""
    scan = FileScan(Path(file), len(buf))
    take_summary(scan, buf)
    if scan.summary_ok and (scan.chunk_indexes or not scan.statistics
                            or scan.statistics.message_count == 0):
        scan.magic_ok = bytes(buf[:len(MAGIC)]) == MAGIC
        scan.chunks = [GoodChunk(ci.chunk_start_offset, ci.chunk_start_offset + ci.chunk_length,
                                 ci.message_start_time, ci.message_end_time, ci.compression)
                       for ci in scan.chunk_indexes]
        return scan
    return scan_file(file)


def _messages(buf, chunk: GoodChunk) -> list[Message] | None:
    found = chunk_at(buf, chunk.offset, chunk.end)
    if found is None:
        return None
    return [r for r in found[2] if isinstance(r, Message)]


def _iter_file(file: Path, names, log_time_order: bool,
               on_damage: DamageHandler) -> Iterator[BagMessage]:
    with open(file, "rb") as fh:
        if fh.seek(0, 2) == 0:
            return
        with mmap.mmap(fh.fileno(), 0, access=mmap.ACCESS_READ) as buf:
            scan = file_layout(file, buf)
            for damage in scan.damage:
                on_damage(file, damage, scan)
            wanted = {cid for cid, c in scan.channels.items() if names is None or c.topic in names}
            kind = {cid: (c.topic, scan.schemas[c.schema_id].name if c.schema_id in scan.schemas
                          else "") for cid, c in scan.channels.items()}

            def load(chunk: GoodChunk) -> list[Message]:
                msgs = _messages(buf, chunk)
                if msgs is None:  # the summary listed it, the CRC disagrees
                    damage = Damage(chunk.offset, chunk.end, "chunk fails its CRC / decompression",
                                    chunk.start_ns, chunk.end_ns)
                    on_damage(file, damage, scan)
                    return []
                return [m for m in msgs if m.channel_id in wanted]

            def out(m: Message) -> BagMessage:
                topic, type_name = kind[m.channel_id]
                return BagMessage(topic, type_name, m.log_time, m.data)

            if not log_time_order:
                for chunk in sorted(scan.chunks, key=lambda c: c.offset):
                    for m in load(chunk):
                        yield out(m)
                return
            # k-way merge over chunks by start time: only chunks that may hold the next
            # message are decoded (memory: the chunks overlapping in time)
            pending = sorted(scan.chunks, key=lambda c: (c.start_ns, c.offset))
            heap: list = []
            i = 0
            while i < len(pending) or heap:
                while i < len(pending) and (not heap or pending[i].start_ns <= heap[0][0]):
                    chunk = pending[i]
                    for k, m in enumerate(load(chunk)):
                        heapq.heappush(heap, (m.log_time, chunk.offset, k, m))
                    i += 1
                if heap:
                    yield out(heapq.heappop(heap)[3])


def read_bag(path, topics=None, log_time_order: bool = True,
             on_damage: DamageHandler | None = None) -> Iterator[BagMessage]:
    """Yield the messages of a bag directory or a single .mcap file.

    Files are read in split order; within a file messages come in log-time
    order (ties in file order), or in pure file order with
    ``log_time_order=False``. ``topics``: names or contract keys to keep.
    ``on_damage(file, damage, scan)`` is called for each damaged stretch (a chunk
    whose CRC fails, an unreadable record, a torn tail); the default raises
    :class:`BagError` naming it. Pass a handler that logs to read what survived.
    """
    names = _topic_filter(topics)
    handler = on_damage or raise_on_damage
    for file in mcap_files(path):
        yield from _iter_file(Path(file), names, log_time_order, handler)


__all__ = ["BagMessage", "DamageHandler", "file_layout", "mcap_files", "raise_on_damage",
           "read_bag", "recover_hint"]
