"""rosbag2 bags with MCAP storage: writer, reader, info, SIGKILL recovery.

A bag is a directory ``<name>/`` holding ``metadata.yaml`` (rosbag2 metadata
version 9, as ROS 2 Jazzy writes it) and ``<name>_0.mcap``, ``<name>_1.mcap``,
... (one per split). Each MCAP file follows the ``ros2`` profile:

* one Schema per message type: name ``pkg/msg/Type``, encoding ``ros2msg``,
  data = the full concatenated definition of the *installed* .msg files,
  exactly as ``ros2 bag record`` embeds it (``messages.message_definition``);
* one Channel per topic: message encoding ``cdr``, metadata
  ``offered_qos_profiles`` (YAML, v9 string enums) and ``topic_type_hash``
  (RIHS01), as rosbag2_storage_mcap writes them;
* messages in chunks (zstd by default, lz4 or none), with message indexes,
  chunk indexes, statistics and summary offsets; log_time = publish_time =
  the stamp given to :meth:`BagWriter.write` (ns);
* a ``rosbag2`` Metadata record (``serialized_metadata``: that file's own
  metadata with the bag's ``custom_data``, as Jazzy's writer stores the bag's
  metadata there) so that rosbag2 can read a single file with v9 QoS enums.

The MCAP files are written with the ``mcap`` library directly
(``mcap.writer.Writer``): rosbags' own MCAP writer has fixed 1 MiB chunks,
zstd only and no splitting. Reading for tests/analysis works with rosbags
(``rosbags.rosbag2.Reader``), ``mcap`` + ``mcap_ros2`` and this module.

Durability: the file is unbuffered at the Python level, so every completed
chunk is in the OS as soon as it is written; a SIGKILL loses at most the chunk
being filled (bounded by ``chunk_size`` or by calling :meth:`BagWriter.flush`)
and leaves a file without summary, which :func:`recover` repairs.
"""

from __future__ import annotations

import os
import re
import struct
import threading
from contextlib import contextmanager
from dataclasses import dataclass, field
from datetime import datetime, timezone
from pathlib import Path
from typing import Iterable, Iterator, NamedTuple

import yaml
from mcap.exceptions import McapError
from mcap.reader import make_reader
from mcap.records import Channel, Chunk, DataEnd, Footer, Header, Message, Schema
from mcap.stream_reader import StreamReader, breakup_chunk
from mcap.writer import LIBRARY_IDENTIFIER, CompressionType
from mcap.writer import Writer as McapWriter

from rotor_rub_sim.wire.contract import Topic, load_contract
from rotor_rub_sim.wire.messages import message_definition, type_hash

METADATA_VERSION = 9
ROS_DISTRO = "jazzy"
STORAGE_ID = "mcap"
PROFILE = "ros2"
SCHEMA_ENCODING = "ros2msg"
MESSAGE_ENCODING = "cdr"
LIBRARY = f"rotor_rub_sim.bag.rosbag2; {LIBRARY_IDENTIFIER}"
DEFAULT_CHUNK_SIZE = 768 * 1024  # bytes of uncompressed chunk data (rosbag2/libmcap default)
COMPRESSIONS = {"zstd": CompressionType.ZSTD, "lz4": CompressionType.LZ4,
                "none": CompressionType.NONE}
# rmw's "infinite" duration as Jazzy writes it into offered_qos_profiles
RMW_INFINITE = {"sec": 9223372036, "nsec": 854775807}
DEFAULT_QOS = {"reliability": "reliable", "durability": "volatile", "depth": 10}
# what a torn / summary-less MCAP file makes the mcap reader raise
_RECOVERABLE = (McapError, EOFError, ValueError, KeyError, IndexError, OSError, MemoryError,
                struct.error)


class BagError(RuntimeError):
    """A bag cannot be read or written as asked (message says why and what to do)."""


# --------------------------------------------------------------------------- topics and QoS


@dataclass(frozen=True)
class TopicSpec:
    """What a bag stores about one topic (also rebuilt from MCAP channels)."""

    name: str
    type: str
    offered_qos: tuple = ()  # rosbag2 v9 QoS dicts
    type_hash: str = ""
    serialization_format: str = MESSAGE_ENCODING


def offered_qos(qos: dict) -> dict:
    """One rosbag2 v9 ``offered_qos_profiles`` entry from a contract QoS dict.

    Deadline, lifespan and lease duration are rmw's infinite (the publisher
    defaults), liveliness automatic, history keep_last with the contract depth.
    """
    return {
        "history": "keep_last",
        "depth": int(qos.get("depth", 10)),
        "reliability": qos.get("reliability", "reliable"),
        "durability": qos.get("durability", "volatile"),
        "deadline": dict(RMW_INFINITE),
        "lifespan": dict(RMW_INFINITE),
        "liveliness": "automatic",
        "liveliness_lease_duration": dict(RMW_INFINITE),
        "avoid_ros_namespace_conventions": False,
    }


def _spec(name: str, msgtype: str, qos: dict | None) -> TopicSpec:
    return TopicSpec(name=name, type=msgtype, offered_qos=(offered_qos(qos or DEFAULT_QOS),),
                     type_hash=type_hash(msgtype))


def _resolve_topic(item) -> tuple[TopicSpec, str | None]:
    """(spec, contract key or None) from a key, ROS name, Topic or (name, type[, qos])."""
    if isinstance(item, Topic):
        return _spec(item.name, item.type, item.qos), item.key
    if isinstance(item, str):
        topic = load_contract().resolve(item)
        return _spec(topic.name, topic.type, topic.qos), topic.key
    if isinstance(item, (tuple, list)) and len(item) in (2, 3):
        qos = item[2] if len(item) == 3 else None
        return _spec(str(item[0]), str(item[1]), qos), None
    raise TypeError(f"cannot make a bag topic from {item!r}")


def _qos_yaml(profiles: Iterable[dict]) -> str:
    """``offered_qos_profiles`` channel metadata string (YAML list, as rosbag2 dumps it)."""
    return yaml.safe_dump(list(profiles), default_flow_style=False, sort_keys=False).strip()


# --------------------------------------------------------------------------- per-file statistics


@dataclass
class FileStats:
    """Statistics of one MCAP file of a bag (times in ns)."""

    path: str  # file name, relative to the bag directory
    start_ns: int = 0
    end_ns: int = 0
    message_count: int = 0
    topic_counts: dict = field(default_factory=dict)  # topic name -> count
    size_bytes: int = 0
    chunk_count: int = 0
    compression: tuple = ()

    @property
    def duration_ns(self) -> int:
        """Last minus first message stamp (0 for an empty file)."""
        return self.end_ns - self.start_ns if self.message_count else 0

    def add(self, topic: str, stamp_ns: int) -> None:
        """Account one message."""
        if self.message_count == 0 or stamp_ns < self.start_ns:
            self.start_ns = stamp_ns
        if self.message_count == 0 or stamp_ns > self.end_ns:
            self.end_ns = stamp_ns
        self.message_count += 1
        self.topic_counts[topic] = self.topic_counts.get(topic, 0) + 1


def _time_span(files: list[FileStats]) -> tuple[int, int]:
    """(start, end) ns over the non-empty files, (0, 0) without messages."""
    full = [f for f in files if f.message_count]
    if not full:
        return 0, 0
    return min(f.start_ns for f in full), max(f.end_ns for f in full)


def bag_metadata(topics: list[TopicSpec], files: list[FileStats],
                 custom_data: dict | None = None) -> dict:
    """The ``rosbag2_bagfile_information`` mapping (version 9, Jazzy key order)."""
    start, end = _time_span(files)
    counts = {t.name: sum(f.topic_counts.get(t.name, 0) for f in files) for t in topics}
    return {
        "version": METADATA_VERSION,
        "storage_identifier": STORAGE_ID,
        "duration": {"nanoseconds": end - start},
        "starting_time": {"nanoseconds_since_epoch": start},
        "message_count": sum(f.message_count for f in files),
        "topics_with_message_count": [
            {
                "topic_metadata": {
                    "name": t.name,
                    "type": t.type,
                    "serialization_format": t.serialization_format,
                    "offered_qos_profiles": [dict(q) for q in t.offered_qos],
                    "type_description_hash": t.type_hash,
                },
                "message_count": counts[t.name],
            }
            for t in topics
        ],
        "compression_format": "",  # chunk compression is internal to MCAP, as in rosbag2
        "compression_mode": "",
        "relative_file_paths": [f.path for f in files],
        "files": [
            {
                "path": f.path,
                "starting_time": {"nanoseconds_since_epoch": f.start_ns},
                "duration": {"nanoseconds": f.duration_ns},
                "message_count": f.message_count,
            }
            for f in files
        ],
        "custom_data": dict(custom_data) if custom_data else None,
        "ros_distro": ROS_DISTRO,
    }


def _dump_yaml(data) -> str:
    return yaml.safe_dump(data, default_flow_style=False, sort_keys=False)


def write_metadata(bag_dir: Path, info: dict) -> Path:
    """Write ``metadata.yaml`` atomically (tmp file + rename); returns its path."""
    path = Path(bag_dir) / "metadata.yaml"
    tmp = path.with_suffix(".yaml.tmp")
    tmp.write_text(_dump_yaml({"rosbag2_bagfile_information": info}), encoding="utf-8")
    os.replace(tmp, path)
    return path


# --------------------------------------------------------------------------- one MCAP file


class _Sink:
    """Unbuffered binary file for mcap.Writer: each write reaches the OS at once.

    mcap writes a whole chunk record in one call, so a SIGKILL leaves complete
    chunks on disk. Not a RawIOBase on purpose (mcap would wrap it in a buffer).
    """

    def __init__(self, path: Path):
        self._file = open(path, "xb", buffering=0)
        self.position = 0

    def write(self, data) -> int:
        view = memoryview(data)
        while view.nbytes:
            written = self._file.write(view)
            view = view[written:]
        self.position += len(data)
        return len(data)

    def tell(self) -> int:
        return self.position

    def flush(self) -> None:
        pass

    def close(self) -> None:
        self._file.close()


class _McapFile:
    """One MCAP file of a bag being written: schemas, channels, messages, statistics."""

    def __init__(self, path: Path, topics: list[TopicSpec], compression: str, chunk_size: int):
        self.path = path
        self.compression = compression
        self._sink = _Sink(path)
        self._mcap = McapWriter(self._sink, chunk_size=chunk_size,
                                compression=COMPRESSIONS[compression])
        self._mcap.start(profile=PROFILE, library=LIBRARY)
        self._channels = _register_topics(self._mcap, topics)
        self._sequence = dict.fromkeys(self._channels, 0)
        self.stats = FileStats(path.name)

    @property
    def size(self) -> int:
        """Bytes handed to the OS so far (completed chunks + header)."""
        return self._sink.position

    def write(self, topic: str, stamp_ns: int, data: bytes) -> None:
        seq = self._sequence[topic]
        self._mcap.add_message(self._channels[topic], log_time=stamp_ns, data=data,
                               publish_time=stamp_ns, sequence=seq)
        self._sequence[topic] = seq + 1
        self.stats.add(topic, stamp_ns)

    def flush(self) -> None:
        """End the current chunk and hand it to the OS."""
        self._mcap.flush()

    def close(self, topics: list[TopicSpec], custom_data: dict | None = None) -> FileStats:
        """Write the rosbag2 metadata record (this file's metadata with the bag's
        custom_data, as Jazzy's writer stores the bag's) and the summary; close the file."""
        own = bag_metadata(topics, [self.stats], custom_data)
        self._mcap.add_metadata("rosbag2", {"serialized_metadata": _dump_yaml(own)})
        self._mcap.finish()
        self._sink.close()
        self.stats.size_bytes = self.path.stat().st_size
        return self.stats


def _register_topics(mcap: McapWriter, topics: list[TopicSpec]) -> dict[str, int]:
    """Register one schema per type and one channel per topic; topic -> channel id."""
    schema_ids: dict[str, int] = {}
    channels: dict[str, int] = {}
    for t in topics:
        if t.type not in schema_ids:
            text = message_definition(t.type).encode("utf-8")
            schema_ids[t.type] = mcap.register_schema(t.type, SCHEMA_ENCODING, text)
        metadata = {"offered_qos_profiles": _qos_yaml(t.offered_qos),
                    "topic_type_hash": t.type_hash}
        channels[t.name] = mcap.register_channel(t.name, t.serialization_format,
                                                 schema_ids[t.type], metadata)
    return channels


# --------------------------------------------------------------------------- the writer


class BagWriter:
    """Write a rosbag2 bag directory with MCAP storage.

    Args:
        path: bag directory to create (must not exist); files are
            ``<dirname>_<i>.mcap``.
        topics: contract keys / ROS names / Topic objects / ``(name, type)`` or
            ``(name, type, qos dict)`` tuples; default the contract's
            ``record_default``.
        compression: chunk compression, ``"zstd"`` (default), ``"lz4"`` or ``"none"``.
        chunk_size: uncompressed bytes per chunk before it is closed (default 768 KiB).
        split_size: start a new file once the current one reached this many
            bytes on disk (checked before each write, so files end at a chunk
            boundary and may exceed it by up to one compressed chunk).
        split_duration: start a new file when a message stamp is at least this
            many seconds after the first stamp of the current file.
        custom_data: optional str -> str mapping stored in metadata.yaml (and in
            each file's ``rosbag2`` metadata record).
        static_messages: ``{topic: CDR bytes}`` written into every file just before its
            first message, with that message's stamp (``/tf_static``: each split file
            places its frames on its own).

    ``write`` may be called from several threads. ``close`` is idempotent and
    safe from a signal handler: when the handler interrupts a ``write`` of the
    same thread, the close is carried out at the end of that ``write``. So a
    recorder should install SIGINT/SIGTERM handlers that call ``close()``
    rather than let KeyboardInterrupt unwind through the mcap internals.
    ``flush()`` ends the current chunk early to bound what a SIGKILL loses.
    """

    def __init__(self, path, topics=None, compression: str = "zstd",
                 chunk_size: int = DEFAULT_CHUNK_SIZE, split_size: int | None = None,
                 split_duration: float | None = None, custom_data: dict | None = None,
                 static_messages: dict | None = None):
        _check_options(compression, chunk_size, split_size, split_duration)
        self.path = Path(path)
        self.compression = compression
        self.chunk_size = int(chunk_size)
        self.split_size = int(split_size) if split_size else None
        self.split_duration_ns = int(round(split_duration * 1e9)) if split_duration else None
        self.custom_data = {str(k): str(v) for k, v in (custom_data or {}).items()}
        self.topics, self._aliases = _topic_table(topics)
        self._static = {self._aliases[t]: bytes(d) for t, d in (static_messages or {}).items()}
        self._done: list[FileStats] = []
        self._lock = threading.Lock()
        self._local = threading.local()
        self._close_requested = False
        self._closed = False
        self.path.mkdir(parents=True, exist_ok=False)
        self._file: _McapFile | None = self._open_file()

    # ---- public API

    def write(self, topic: str, stamp_ns: int, data: bytes) -> bool:
        """Store one serialized message.

        Args:
            topic: ROS topic name (or its contract key) given at construction.
            stamp_ns: log/publish time of the message in ns.
            data: CDR bytes (e.g. from ``rotor_rub_sim.wire.messages``).

        Returns:
            False (and drops the message) once the bag is closed, True otherwise.
        """
        name = self._aliases.get(topic)
        if name is None:
            raise KeyError(f"topic {topic!r} not registered; known: {sorted(self._aliases)}")
        with self._holding_lock():
            if self._closed:
                return False
            self._maybe_split(int(stamp_ns))
            if self._file.stats.message_count == 0:
                for static_name, static_data in self._static.items():
                    self._file.write(static_name, int(stamp_ns), static_data)
            self._file.write(name, int(stamp_ns), data)
            return True

    def flush(self) -> None:
        """End the chunk being filled and hand it to the OS (bounds SIGKILL loss)."""
        with self._holding_lock():
            if not self._closed:
                self._file.flush()

    def close(self) -> None:
        """Finish the current file and write metadata.yaml. Idempotent, signal-safe."""
        if self._closed:
            return
        if getattr(self._local, "busy", False):
            self._close_requested = True  # interrupted our own write/flush: it closes on exit
            return
        with self._holding_lock():  # a second signal during the close defers, too
            if self._closed:
                return
            self._closed = True
            self._finish_file()
            write_metadata(self.path, self.metadata())

    def metadata(self) -> dict:
        """Current ``rosbag2_bagfile_information`` (closed files only while writing)."""
        return bag_metadata(self.topics, self._done, self.custom_data)

    @property
    def files(self) -> list[str]:
        """File names of the bag so far (including the one being written)."""
        current = [self._file.path.name] if self._file else []
        return [f.path for f in self._done] + current

    @property
    def message_count(self) -> int:
        """Messages written so far."""
        current = self._file.stats.message_count if self._file else 0
        return sum(f.message_count for f in self._done) + current

    @property
    def bytes_on_disk(self) -> int:
        """Bytes handed to the OS in the current file (grows once per completed chunk)."""
        return self._file.size if self._file else 0

    @property
    def closed(self) -> bool:
        return self._closed

    def __enter__(self) -> "BagWriter":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    # ---- internals

    @contextmanager
    def _holding_lock(self):
        """Take the lock, marked busy for this thread: a signal handler that calls
        ``close()`` while this thread holds the lock defers the close to the end of the
        block instead of deadlocking on the lock (write and flush both go through here)."""
        self._local.busy = True
        try:
            with self._lock:
                yield
        finally:
            self._local.busy = False
            if self._close_requested:
                self.close()

    def _open_file(self) -> _McapFile:
        name = f"{self.path.name}_{len(self._done)}.mcap"
        return _McapFile(self.path / name, self.topics, self.compression, self.chunk_size)

    def _finish_file(self) -> None:
        if self._file is not None:
            self._done.append(self._file.close(self.topics, self.custom_data))
            self._file = None

    def _maybe_split(self, stamp_ns: int) -> None:
        """Close the current file and open the next one if a split limit is reached."""
        stats = self._file.stats
        if stats.message_count == 0:
            return
        by_size = self.split_size is not None and self._file.size >= self.split_size
        by_time = (self.split_duration_ns is not None
                   and stamp_ns - stats.start_ns >= self.split_duration_ns)
        if by_size or by_time:
            self._finish_file()
            write_metadata(self.path, self.metadata())  # completed files stay discoverable
            self._file = self._open_file()


def _check_options(compression, chunk_size, split_size, split_duration) -> None:
    if compression not in COMPRESSIONS:
        raise ValueError(f"compression {compression!r} not in {sorted(COMPRESSIONS)}")
    if int(chunk_size) < 1:
        raise ValueError(f"chunk_size must be positive, got {chunk_size!r}")
    if split_size is not None and int(split_size) < 1:
        raise ValueError(f"split_size must be positive bytes, got {split_size!r}")
    if split_duration is not None and not split_duration > 0:
        raise ValueError(f"split_duration must be positive seconds, got {split_duration!r}")


def _topic_table(topics) -> tuple[list[TopicSpec], dict[str, str]]:
    """(specs in order, alias -> topic name) with aliases = names and contract keys."""
    items = load_contract().record_default if topics is None else topics
    specs: list[TopicSpec] = []
    aliases: dict[str, str] = {}
    for item in items:
        spec, key = _resolve_topic(item)
        if spec.name in aliases:
            raise ValueError(f"topic {spec.name} given twice")
        specs.append(spec)
        aliases[spec.name] = spec.name
        if key:
            aliases[key] = spec.name
    if not specs:
        raise ValueError("a bag needs at least one topic")
    return specs, aliases


# --------------------------------------------------------------------------- reading


class BagMessage(NamedTuple):
    """One stored message: topic name, type, stamp (log time, ns), CDR bytes."""

    topic: str
    type: str
    stamp_ns: int
    data: bytes


def _split_index(path: Path) -> tuple:
    match = re.search(r"_(\d+)\.mcap$", path.name)
    return (int(match.group(1)) if match else -1, path.name)


def mcap_files(path) -> list[Path]:
    """MCAP files of a bag: the file itself, those listed in metadata.yaml, or a glob."""
    path = Path(path)
    if path.is_file():
        return [path]
    if not path.is_dir():
        raise FileNotFoundError(f"no bag at {path}")
    meta = path / "metadata.yaml"
    if meta.is_file():
        info = yaml.safe_load(meta.read_text(encoding="utf-8"))["rosbag2_bagfile_information"]
        return [path / Path(p).name for p in info["relative_file_paths"]]
    return sorted(path.glob("*.mcap"), key=_split_index)


def _topic_filter(topics) -> list[str] | None:
    """Topic names from names or contract keys (None = all)."""
    if topics is None:
        return None
    if isinstance(topics, str):
        topics = [topics]
    contract = load_contract()
    return [t if t.startswith("/") else contract.resolve(t).name for t in topics]


def read_bag(path, topics=None, log_time_order: bool = True) -> Iterator[BagMessage]:
    """Yield the messages of a bag directory or a single .mcap file.

    Files are read in split order; within a file messages come in log-time
    order (ties in file order), or in pure file order with
    ``log_time_order=False``. ``topics``: names or contract keys to keep.
    """
    names = _topic_filter(topics)
    for file in mcap_files(path):
        with open(file, "rb") as stream:
            reader = make_reader(stream)
            for schema, channel, message in reader.iter_messages(
                    topics=names, log_time_order=log_time_order):
                yield BagMessage(channel.topic, schema.name if schema else "",
                                 message.log_time, message.data)


# --------------------------------------------------------------------------- info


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
        return _time_span(self.files)[0]

    @property
    def end_ns(self) -> int:
        return _time_span(self.files)[1]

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


def _spec_from_channel(channel: Channel, schema: Schema | None) -> TopicSpec:
    """TopicSpec rebuilt from an MCAP channel (QoS and hash from its metadata)."""
    qos = yaml.safe_load(channel.metadata.get("offered_qos_profiles", "") or "[]") or []
    return TopicSpec(name=channel.topic, type=schema.name if schema else "",
                     offered_qos=tuple(qos), type_hash=channel.metadata.get("topic_type_hash", ""),
                     serialization_format=channel.message_encoding)


def _read_summary(file: Path):
    """(FileStats, [TopicSpec]) of one complete MCAP file; BagError without summary."""
    with open(file, "rb") as stream:
        try:
            summary = make_reader(stream).get_summary()
        except _RECOVERABLE as exc:
            raise BagError(f"{file}: no readable MCAP summary ({exc}); run recover()") from exc
    if summary is None or summary.statistics is None:
        raise BagError(f"{file}: MCAP summary/statistics missing; run recover()")
    stats = summary.statistics
    specs = [_spec_from_channel(c, summary.schemas.get(c.schema_id))
             for c in summary.channels.values()]
    topic_of = {c.id: c.topic for c in summary.channels.values()}
    counts = {topic_of[cid]: n for cid, n in stats.channel_message_counts.items()}
    result = FileStats(path=file.name, start_ns=stats.message_start_time,
                       end_ns=stats.message_end_time, message_count=stats.message_count,
                       topic_counts=counts, size_bytes=file.stat().st_size,
                       chunk_count=stats.chunk_count,
                       compression=tuple(sorted({c.compression for c in summary.chunk_indexes})))
    return result, specs


def _merge_specs(spec_lists: Iterable[list[TopicSpec]]) -> list[TopicSpec]:
    """Union of topics in first-seen order."""
    merged: dict[str, TopicSpec] = {}
    for specs in spec_lists:
        for spec in specs:
            merged.setdefault(spec.name, spec)
    return list(merged.values())


def bag_info(path) -> BagInfo:
    """BagInfo of a bag directory or single .mcap, from the MCAP summaries."""
    path = Path(path)
    summaries = [_read_summary(f) for f in mcap_files(path)]
    return BagInfo(path=path, files=[s[0] for s in summaries],
                   topics=_merge_specs(s[1] for s in summaries))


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


# --------------------------------------------------------------------------- recovery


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
    sink = _Sink(tmp)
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
        specs.append(_spec_from_channel(c, scan.schemas.get(c.schema_id)))
    kept = 0
    for m in scan.messages:
        if m.channel_id not in channel_ids:
            continue
        mcap.add_message(channel_ids[m.channel_id], log_time=m.log_time, data=m.data,
                         publish_time=m.publish_time, sequence=m.sequence)
        stats.add(scan.channels[m.channel_id].topic, m.log_time)
        kept += 1
    mcap.add_metadata("rosbag2", {"serialized_metadata": _dump_yaml(bag_metadata(specs, [stats]))})
    mcap.finish()
    sink.close()
    os.replace(tmp, file)
    return kept


def _recover_file(file: Path) -> RecoveredFile:
    """Keep a complete file as is; rebuild a truncated one from its complete chunks."""
    try:
        return RecoveredFile(file, _read_summary(file)[0].message_count, truncated=False)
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
    files = [path] if path.is_file() else sorted(path.glob("*.mcap"), key=_split_index)
    if not files:
        raise BagError(f"no .mcap files at {path}")
    results = [_recover_file(f) for f in files]
    if path.is_dir():
        summaries = [_read_summary(f) for f in files]
        write_metadata(path, bag_metadata(_merge_specs(s[1] for s in summaries),
                                          [s[0] for s in summaries]))
    return results


__all__ = [
    "BagError",
    "BagInfo",
    "BagMessage",
    "BagWriter",
    "FileStats",
    "RecoveredFile",
    "TopicSpec",
    "bag_info",
    "bag_metadata",
    "info_text",
    "mcap_files",
    "offered_qos",
    "read_bag",
    "recover",
    "write_metadata",
]
