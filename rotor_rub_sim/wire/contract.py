"""The topic contract: ``msg_configs/topics.yaml`` as typed objects.

Every node, the recorder, the direct bag writer and the offline analyser get
topic names, message types, QoS and PointCloud2 field layouts from here, so
the YAML file is the single source of truth.

Where the file is found (:func:`contract_path`), first hit wins:

1. ``$ROTOR_RUB_SIM_CONTRACT`` if set (explicit override, e.g. for tests);
2. the installed share directory,
   ``<ament prefix>/share/rotor_rub_sim/msg_configs/topics.yaml``, located with
   ``ament_index_python.get_package_share_directory`` (needs
   ``AMENT_PREFIX_PATH``; setup.py installs the file there via ``data_files``);
3. the source checkout, ``<repo>/msg_configs/topics.yaml`` next to the
   ``rotor_rub_sim`` package directory (develop / editable installs, tests);
4. a package-data copy, ``rotor_rub_sim/data/topics.yaml`` (only if the
   packaging ships one; the canonical file stays ``msg_configs/topics.yaml``).

This module imports without ROS (no rclpy anywhere in wire/): the rclpy
``QoSProfile`` of a topic is ``rotor_rub_sim.nodes.qos.qos_profile``.
"""

from __future__ import annotations

import os
import re
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path
from typing import Any, Mapping

import yaml

PACKAGE = "rotor_rub_sim"
ENV_OVERRIDE = "ROTOR_RUB_SIM_CONTRACT"
RELATIVE_PATH = Path("msg_configs") / "topics.yaml"

RELIABILITY = ("reliable", "best_effort")
DURABILITY = ("volatile", "transient_local")
_TYPE_RE = re.compile(r"^[A-Za-z][A-Za-z0-9_]*/msg/[A-Z][A-Za-z0-9]*$")
_POINTCLOUD2 = "sensor_msgs/msg/PointCloud2"


class ContractError(ValueError):
    """The contract file is malformed (message names the topic key and the problem)."""


@dataclass(frozen=True)
class Topic:
    """One topic of the contract.

    Attributes:
        key: short contract key (``probes``, ``clock``, ...).
        name: fully qualified ROS topic name (``/rotor/probes``).
        type: ROS 2 message type (``sensor_msgs/msg/PointCloud2``).
        qos: ``{"reliability": str, "durability": str, "depth": int}``.
        fields: PointCloud2 layout, ``((name, unit), ...)`` in packing order
            (all float64); empty for the other types.
        rate: free-text publishing rate from the contract.
        description: free-text description from the contract.
    """

    key: str
    name: str
    type: str
    qos: dict = field(hash=False)
    fields: tuple[tuple[str, str], ...] = ()
    rate: str = ""
    description: str = ""

    @property
    def field_names(self) -> tuple[str, ...]:
        """Field names in packing order (empty for non-PointCloud2 topics)."""
        return tuple(name for name, _ in self.fields)

    @property
    def units(self) -> dict[str, str]:
        """Field name -> unit string."""
        return dict(self.fields)

    @property
    def is_pointcloud(self) -> bool:
        """True for the PointCloud2 block topics."""
        return self.type == _POINTCLOUD2


@dataclass(frozen=True)
class Contract:
    """The whole contract: topics by key plus global settings."""

    version: int
    frame_id: str
    topics: dict = field(hash=False)  # key -> Topic, in file order
    record_default: tuple[str, ...] = ()
    path: Path | None = None

    def __getitem__(self, key: str) -> Topic:
        """Topic by contract key (KeyError with the known keys if absent)."""
        try:
            return self.topics[key]
        except KeyError:
            raise KeyError(f"unknown topic key {key!r}; known: {sorted(self.topics)}") from None

    def __iter__(self):
        return iter(self.topics.values())

    def by_name(self, name: str) -> Topic:
        """Topic by ROS name (``/rotor/probes``)."""
        for topic in self.topics.values():
            if topic.name == name:
                return topic
        raise KeyError(f"no contract topic named {name!r}")

    def resolve(self, key_or_name: str) -> Topic:
        """Topic by contract key or by ROS name."""
        if key_or_name in self.topics:
            return self.topics[key_or_name]
        return self.by_name(key_or_name)


def _candidate_paths() -> list[Path]:
    """Contract locations in lookup order (see the module docstring)."""
    candidates: list[Path] = []
    override = os.environ.get(ENV_OVERRIDE)
    if override:
        candidates.append(Path(override))
    share = _share_directory()
    if share is not None:
        candidates.append(share / RELATIVE_PATH)
    package_dir = Path(__file__).resolve().parent.parent
    candidates.append(package_dir.parent / RELATIVE_PATH)  # a source checkout
    candidates.append(package_dir / "data" / "topics.yaml")
    return candidates


def _share_directory() -> Path | None:
    """The installed share directory of the package, or None without an ament index."""
    try:
        from ament_index_python.packages import get_package_share_directory
    except ImportError:
        return None
    try:
        return Path(get_package_share_directory(PACKAGE))
    except (LookupError, OSError, ValueError):
        # PackageNotFoundError is a KeyError; an unset AMENT_PREFIX_PATH is an OSError.
        return None


def contract_path() -> Path:
    """Path of the topic contract YAML (first existing candidate, see module docstring).

    Raises:
        FileNotFoundError: none of the candidates exists (lists what was tried).
    """
    tried = _candidate_paths()
    for path in tried:
        if path.is_file():
            return path
    raise FileNotFoundError(
        "topic contract not found; tried: " + ", ".join(str(p) for p in tried)
    )


def _parse_qos(key: str, raw: Any) -> dict:
    """Validated QoS dict {reliability, durability, depth}."""
    if not isinstance(raw, Mapping):
        raise ContractError(f"{key}: qos must be a mapping, got {raw!r}")
    qos = {
        "reliability": raw.get("reliability", "reliable"),
        "durability": raw.get("durability", "volatile"),
        "depth": raw.get("depth", 10),
    }
    if qos["reliability"] not in RELIABILITY:
        raise ContractError(f"{key}: reliability {qos['reliability']!r} not in {RELIABILITY}")
    if qos["durability"] not in DURABILITY:
        raise ContractError(f"{key}: durability {qos['durability']!r} not in {DURABILITY}")
    depth = qos["depth"]
    if not isinstance(depth, int) or isinstance(depth, bool) or depth < 1:
        raise ContractError(f"{key}: depth must be a positive integer, got {depth!r}")
    return qos


def _parse_fields(key: str, raw: Any) -> tuple[tuple[str, str], ...]:
    """Validated ((name, unit), ...) from the YAML list of [name, unit] pairs."""
    if raw is None:
        return ()
    fields = []
    for item in raw:
        if not (isinstance(item, (list, tuple)) and len(item) == 2):
            raise ContractError(f"{key}: field entry {item!r} is not [name, unit]")
        fields.append((str(item[0]), str(item[1])))
    names = [name for name, _ in fields]
    if len(set(names)) != len(names):
        raise ContractError(f"{key}: duplicate field names in {names}")
    return tuple(fields)


def _parse_topic(key: str, raw: Mapping) -> Topic:
    """One validated Topic from its YAML mapping."""
    for required in ("name", "type", "qos"):
        if required not in raw:
            raise ContractError(f"{key}: missing {required!r}")
    name, msgtype = str(raw["name"]), str(raw["type"])
    if not name.startswith("/"):
        raise ContractError(f"{key}: topic name {name!r} must be absolute")
    if not _TYPE_RE.match(msgtype):
        raise ContractError(f"{key}: type {msgtype!r} is not pkg/msg/Type")
    fields = _parse_fields(key, raw.get("fields"))
    if msgtype == _POINTCLOUD2 and not fields:
        raise ContractError(f"{key}: a PointCloud2 topic needs fields")
    return Topic(
        key=key,
        name=name,
        type=msgtype,
        qos=_parse_qos(key, raw["qos"]),
        fields=fields,
        rate=str(raw.get("rate", "")),
        description=" ".join(str(raw.get("description", "")).split()),
    )


def parse_contract(data: Mapping, path: Path | None = None) -> Contract:
    """Contract from an already loaded YAML mapping (validates everything)."""
    topics_raw = data.get("topics")
    if not isinstance(topics_raw, Mapping) or not topics_raw:
        raise ContractError("contract has no 'topics' mapping")
    topics = {str(k): _parse_topic(str(k), v) for k, v in topics_raw.items()}
    names = [t.name for t in topics.values()]
    if len(set(names)) != len(names):
        raise ContractError(f"duplicate topic names in {names}")
    record_default = tuple(str(k) for k in data.get("record_default", ()))
    unknown = [k for k in record_default if k not in topics]
    if unknown:
        raise ContractError(f"record_default names unknown keys {unknown}")
    return Contract(
        version=int(data.get("version", 1)),
        frame_id=str(data.get("frame_id", "")),
        topics=topics,
        record_default=record_default,
        path=path,
    )


@lru_cache(maxsize=8)
def _load_cached(path: str) -> Contract:
    with open(path, encoding="utf-8") as stream:
        data = yaml.safe_load(stream)
    if not isinstance(data, Mapping):
        raise ContractError(f"{path}: top level is not a mapping")
    return parse_contract(data, Path(path))


@lru_cache(maxsize=1)
def _default_path() -> str:
    return str(contract_path().resolve())


def load_contract(path: str | os.PathLike | None = None) -> Contract:
    """Load (and cache) the contract from ``path`` or from :func:`contract_path`.

    The default location is resolved once per process (hot paths call this
    per message); :func:`clear_cache` forgets it and the parsed files.
    """
    if path is None:
        return _load_cached(_default_path())
    return _load_cached(str(Path(path).resolve()))


def clear_cache() -> None:
    """Forget the resolved default path and all parsed contracts."""
    _default_path.cache_clear()
    _load_cached.cache_clear()


def topic(key_or_name: str, path: str | os.PathLike | None = None) -> Topic:
    """Shortcut: one Topic by contract key or ROS name."""
    return load_contract(path).resolve(key_or_name)


def qos_settings(qos: Topic | Mapping) -> dict:
    """The validated QoS dict {reliability, durability, depth} of a Topic or a
    contract-style QoS mapping (``nodes.qos.qos_profile`` makes the rclpy profile)."""
    return qos.qos if isinstance(qos, Topic) else _parse_qos("qos", qos)


__all__ = [
    "Contract",
    "ContractError",
    "Topic",
    "clear_cache",
    "contract_path",
    "load_contract",
    "parse_contract",
    "qos_settings",
    "topic",
]
