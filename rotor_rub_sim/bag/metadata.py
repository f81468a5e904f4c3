"""What a rosbag2 bag with MCAP storage is: constants, topics, per-file statistics,
``metadata.yaml``, and where the files of a bag are.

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
  the stamp given to ``BagWriter.write`` (ns);
* a ``rosbag2`` Metadata record (``serialized_metadata``: that file's own
  metadata with the bag's ``custom_data``, as Jazzy's writer stores the bag's
  metadata there) so that rosbag2 can read a single file with v9 QoS enums.

Modules: :mod:`.writer` (BagWriter), :mod:`.reader` (read_bag, CRC-checked),
:mod:`.scan` (record-level scan of damaged files), :mod:`.info` (bag_info,
info_text), :mod:`.recover` (salvage into a new bag).
"""
from __future__ import annotations

import os
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Iterable

import yaml
from mcap.well_known import MessageEncoding, Profile, SchemaEncoding
from mcap.writer import LIBRARY_IDENTIFIER, CompressionType

METADATA_VERSION = 9
ROS_DISTRO = "jazzy"
STORAGE_ID = "mcap"
PROFILE = Profile.ROS2
SCHEMA_ENCODING = SchemaEncoding.ROS2
MESSAGE_ENCODING = MessageEncoding.CDR
# the writer's name in every file header: the bag layer, not a module path, so that a
# module move does not change the bytes of a bag
LIBRARY = f"rotor_rub_sim.bag; {LIBRARY_IDENTIFIER}"
#: name of the MCAP metadata record holding the bag's custom_data as known when a file was
#: opened (written at once; Jazzy's own "rosbag2" record, with the final custom_data, only
#: at close): what a file SIGKILLed while being written still carries
OPEN_METADATA = "rotor_rub_sim.custom_data"
DEFAULT_CHUNK_SIZE = 768 * 1024  # bytes of uncompressed chunk data (rosbag2/libmcap default)
COMPRESSIONS = {"zstd": CompressionType.ZSTD, "lz4": CompressionType.LZ4,
                "none": CompressionType.NONE}
# rmw's "infinite" duration as Jazzy writes it into offered_qos_profiles
RMW_INFINITE = {"sec": 9223372036, "nsec": 854775807}
DEFAULT_QOS = {"reliability": "reliable", "durability": "volatile", "depth": 10}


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


def spec_from_channel(channel, schema) -> TopicSpec:
    """TopicSpec rebuilt from an MCAP channel (QoS and hash from its metadata)."""
    qos = yaml.safe_load(channel.metadata.get("offered_qos_profiles", "") or "[]") or []
    return TopicSpec(name=channel.topic, type=schema.name if schema else "",
                     offered_qos=tuple(qos), type_hash=channel.metadata.get("topic_type_hash", ""),
                     serialization_format=channel.message_encoding)


def merge_specs(spec_lists: Iterable[list[TopicSpec]]) -> list[TopicSpec]:
    """Union of topics in first-seen order."""
    merged: dict[str, TopicSpec] = {}
    for specs in spec_lists:
        for spec in specs:
            merged.setdefault(spec.name, spec)
    return list(merged.values())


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


def time_span(files: list[FileStats]) -> tuple[int, int]:
    """(start, end) ns over the non-empty files, (0, 0) without messages."""
    full = [f for f in files if f.message_count]
    if not full:
        return 0, 0
    return min(f.start_ns for f in full), max(f.end_ns for f in full)


# --------------------------------------------------------------------------- metadata.yaml


def bag_metadata(topics: list[TopicSpec], files: list[FileStats],
                 custom_data: dict | None = None) -> dict:
    """The ``rosbag2_bagfile_information`` mapping (version 9, Jazzy key order)."""
    start, end = time_span(files)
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


def dump_yaml(data) -> str:
    return yaml.safe_dump(data, default_flow_style=False, sort_keys=False)


def write_metadata(bag_dir: Path, info: dict) -> Path:
    """Write ``metadata.yaml`` atomically (tmp file + rename); returns its path."""
    path = Path(bag_dir) / "metadata.yaml"
    tmp = path.with_suffix(".yaml.tmp")
    tmp.write_text(dump_yaml({"rosbag2_bagfile_information": info}), encoding="utf-8")
    os.replace(tmp, path)
    return path


def read_metadata(bag_dir) -> dict | None:
    """The ``rosbag2_bagfile_information`` of a bag directory, None without a readable one."""
    meta = Path(bag_dir) / "metadata.yaml"
    if not meta.is_file():
        return None
    try:
        info = yaml.safe_load(meta.read_text(encoding="utf-8"))
        return info["rosbag2_bagfile_information"]
    except (yaml.YAMLError, UnicodeDecodeError, TypeError, KeyError):
        return None


# --------------------------------------------------------------------------- files of a bag


def split_index(path: Path) -> tuple:
    """Sort key of ``<name>_<i>.mcap``: the split number, then the name."""
    match = re.search(r"_(\d+)\.mcap$", path.name)
    return (int(match.group(1)) if match else -1, path.name)


def mcap_files(path) -> list[Path]:
    """MCAP files of a bag: the file itself, those listed in metadata.yaml, or a glob."""
    path = Path(path)
    if path.is_file():
        return [path]
    if not path.is_dir():
        raise FileNotFoundError(f"no bag at {path}")
    info = read_metadata(path)
    if info is not None and info.get("relative_file_paths"):
        files = [path / Path(p).name for p in info["relative_file_paths"]]
    else:
        files = sorted(path.glob("*.mcap"), key=split_index)
    if not files:
        raise BagError(f"{path} holds no .mcap files: not a bag directory")
    return files
