"""Write a rosbag2 bag directory with MCAP storage (:class:`BagWriter`).

The MCAP files are written with the ``mcap`` library directly
(``mcap.writer.Writer``): rosbags' own MCAP writer has fixed 1 MiB chunks,
zstd only and no splitting. The layout is described in :mod:`.metadata`.

Durability: the file is unbuffered at the Python level, so every completed
chunk is in the OS as soon as it is written; a SIGKILL loses at most the chunk
being filled (bounded by ``chunk_size`` or by calling :meth:`BagWriter.flush`)
and leaves a file without summary, which :func:`rotor_rub_sim.bag.recover.recover`
salvages.
"""
from __future__ import annotations

import threading
from contextlib import contextmanager
from pathlib import Path
from typing import Iterable

import yaml
from mcap.writer import Writer as McapWriter

from rotor_rub_sim.bag.metadata import (COMPRESSIONS, DEFAULT_CHUNK_SIZE, DEFAULT_QOS, LIBRARY,
                                        OPEN_METADATA, PROFILE, SCHEMA_ENCODING, FileStats, TopicSpec,
                                        bag_metadata, dump_yaml, offered_qos, write_metadata)
from rotor_rub_sim.wire.contract import Topic, load_contract
from rotor_rub_sim.wire.messages import message_definition, type_hash


# --------------------------------------------------------------------------- topics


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


# --------------------------------------------------------------------------- one MCAP file


class Sink:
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

    def __init__(self, path: Path, topics: list[TopicSpec], compression: str, chunk_size: int,
                 custom_data: dict | None = None):
        self.path = path
        self.compression = compression
        self._sink = Sink(path)
        self._mcap = McapWriter(self._sink, chunk_size=chunk_size,
                                compression=COMPRESSIONS[compression])
        self._mcap.start(profile=PROFILE, library=LIBRARY)
        self._channels = _register_topics(self._mcap, topics)
        if custom_data:
            # the custom_data known at open, on disk at once: the rosbag2 record comes only
            # at close, so a file SIGKILLed while being written keeps its parameters
            # (recover reads this record when neither metadata.yaml nor that one exists)
            self._mcap.add_metadata(OPEN_METADATA, dict(custom_data))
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
        self._mcap.add_metadata("rosbag2", {"serialized_metadata": dump_yaml(own)})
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
        return _McapFile(self.path / name, self.topics, self.compression, self.chunk_size,
                         self.custom_data)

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


__all__ = ["BagWriter", "Sink"]
