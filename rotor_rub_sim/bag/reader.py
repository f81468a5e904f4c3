"""Read the messages of a bag directory or a single .mcap file (:func:`read_bag`)."""
from __future__ import annotations

from pathlib import Path
from typing import Iterator, NamedTuple

from mcap.reader import make_reader

from rotor_rub_sim.bag.metadata import mcap_files
from rotor_rub_sim.wire.contract import load_contract


class BagMessage(NamedTuple):
    """One stored message: topic name, type, stamp (log time, ns), CDR bytes."""

    topic: str
    type: str
    stamp_ns: int
    data: bytes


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


__all__ = ["BagMessage", "mcap_files", "read_bag"]
