"""``rotor_recorder``: record the contract's topics to a rosbag2 bag (MCAP storage).

Subscriptions are raw (``raw=True``): the CDR bytes go from DDS to the MCAP
chunk unchanged, never through Python message objects. Per topic the
subscription takes the contract's reliability and durability (what decides
compatibility with the publishers) and a local history of
``max(contract depth, queue_depth)``: history does not affect compatibility,
which is also why rosbag2 picks its own history for recording
(``Rosbag2QoS::adapt_request_to_offers``); a deep local queue rides out
scheduling stalls at 1 kHz message rates. The bag stores the contract QoS as
the topics' ``offered_qos_profiles``.

Stamps (parameter ``stamp_source``): ``header`` (default) stores each
message's ``header.stamp`` -- simulated time -- as MCAP log/publish time, so
the bag equals a direct recording of the same blocks and replays at the pace
of simulated time; ``receive`` stores the wall-clock receive time like
``ros2 bag record``. See docs/recording.md.

Shutdown: SIGINT and SIGTERM handlers close the writer (chunk, summary,
indexes, metadata.yaml) at once -- ``BagWriter.close`` is signal-safe -- then
the spin loop ends. A SIGKILL leaves the completed chunks on disk (the writer is
flushed every ``flush_period`` s); ``rotor-rub-sim bag recover DIR`` salvages
them into a new bag.

Continuity: the sample blocks (probes, contact forces) and the keyphasor marks are
checked for gaps as they arrive (``rotor_rub_sim.wire.continuity``, from the CDR
bytes); each status period a WARN lists the new gaps, and the totals per topic go
into ``custom_data["rotor_rub_sim.continuity"]`` and the final report line. Once a
second a WARN says when the last publisher of a topic is gone, or data that was
flowing stopped for ``stall_timeout`` s.

Parameters (all read once at start-up):
    output (str): bag directory; '' = ``<output_root>/rotor_<UTC time>``.
    output_root (str): parent of the default bag directory (``bags``).
    topics (str[]): contract keys or topic names; empty = the contract's ``record_default``.
    all (bool): record every contract topic (diagnosis outputs too).
    compression (str): ``zstd`` | ``lz4`` | ``none`` (MCAP chunk compression).
    chunk_size (int): uncompressed bytes per chunk (786432).
    split_size (int): start a new .mcap file after this many bytes (0 = never).
    split_duration (float): start a new file after this many seconds of bag time (0 = never).
    stamp_source (str): ``header`` | ``receive``.
    queue_depth (int): minimum subscription history depth (1000).
    flush_period (float): s of wall time between chunk flushes (1.0; 0 = only full chunks).
    status_period (float): s between progress log lines (10.0; 0 = off).
    stall_timeout (float): wall s without a message on a topic that had data before a
        WARN says the data stopped (3.0; 0 = off).
    executor (str): ``events`` (rclpy.experimental.EventsExecutor) | ``single``
        (``stamp_source:=receive`` always uses ``single``).
"""
from __future__ import annotations

import json
import sys
import time
from datetime import datetime, timezone

import rclpy
from rcl_interfaces.msg import ParameterDescriptor
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.signals import SignalHandlerOptions

from rotor_rub_sim.wire.contract import load_contract

from rotor_rub_sim.nodes.qos import qos_profile
from rotor_rub_sim.bag.metadata import COMPRESSIONS, DEFAULT_CHUNK_SIZE
from rotor_rub_sim.bag.writer import BagWriter
from rotor_rub_sim.wire.continuity import trackers
from .discovery import default_discovery_range
from .executors import EXECUTORS, StopOnSignal, make_executor, spin_until_stopped
from .node_help import print_help_if_asked, table_rows
from rotor_rub_sim.wire.recording import STAMP_SOURCES, default_bag_path, header_stamp_ns, \
    message_class, with_tf_static

NODE_NAME = "rotor_recorder"


#: name: (default, unit, description); all read once at start-up
PARAMETERS = {
    "output": ("", "", "bag directory ('' = <output_root>/rotor_<UTC time>)"),
    "output_root": ("bags", "", "parent directory of the default bag name"),
    "topics": (Parameter.Type.STRING_ARRAY, "",
               "contract keys or topic names (unset = the contract's record_default)"),
    "all": (False, "", "record every topic of the contract"),
    "compression": ("zstd", "", "MCAP chunk compression: zstd | lz4 | none"),
    "chunk_size": (DEFAULT_CHUNK_SIZE, "bytes", "uncompressed bytes per MCAP chunk"),
    "split_size": (0, "bytes", "bytes per .mcap file before splitting (0 = no split)"),
    "split_duration": (0.0, "s", "s of bag time per .mcap file (0 = no split)"),
    "stamp_source": ("header", "", "log time: header (simulated) | receive (wall clock)"),
    "queue_depth": (1000, "messages", "minimum subscription history depth (local, not "
                    "compatibility)"),
    "flush_period": (1.0, "s", "wall s between chunk flushes, bounds SIGKILL loss (0 = off)"),
    "status_period": (10.0, "s", "wall s between progress log lines (0 = off)"),
    "stall_timeout": (3.0, "s", "wall s without data on a topic that had data before a WARN "
                      "(0 = off)"),
    "executor": ("events", "", "events (rclpy's C++ EventsExecutor, ~3x less CPU per "
                 "message) | single (SingleThreadedExecutor)"),
}


def _describe(text: str, unit: str = "") -> ParameterDescriptor:
    return ParameterDescriptor(description=f"{text} [{unit}]" if unit else text,
                               read_only=True)


class RecorderNode(Node):
    """Raw subscriptions to contract topics -> :class:`BagWriter`."""

    def __init__(self, **kwargs):
        super().__init__(NODE_NAME, **kwargs)
        p = self._declare_parameters()
        contract = load_contract()
        if p["all"]:
            keys = [t.key for t in contract]
        elif p["topics"]:
            keys = [contract.resolve(k).key for k in p["topics"]]
        else:
            keys = list(contract.record_default)
        # /tf_static is written by the writer itself (with_tf_static), not subscribed to:
        # every bag gets the rig's frame whether or not tf2_msgs is installed
        self.topics = [contract[k] for k in keys if k != "tf_static"]
        bag_topics, static = with_tf_static(self.topics)
        self.stamp_source = p["stamp_source"]
        # the EventsExecutor of rclpy 7.1 fails on (message, info) callbacks, which the
        # receive-time mode needs for the middleware's receive timestamp
        self.executor_kind = "single" if self.stamp_source == "receive" else p["executor"]
        self.path = default_bag_path(p["output_root"]) if not p["output"] else p["output"]
        started = datetime.now(timezone.utc)
        self.writer = BagWriter(
            self.path, topics=bag_topics, static_messages=static, compression=p["compression"],
            chunk_size=p["chunk_size"], split_size=p["split_size"] or None,
            split_duration=p["split_duration"] or None,
            custom_data={"rotor_rub_sim.source": NODE_NAME,
                         "rotor_rub_sim.stamps": self.stamp_source,
                         "rotor_rub_sim.started_utc": started.isoformat()})
        self.received = dict.fromkeys((t.name for t in self.topics), 0)
        self.written = dict.fromkeys((t.name for t in self.topics), 0)
        self.continuity = trackers({t.name: t.key for t in self.topics})
        self._reported_gaps = dict.fromkeys(self.continuity, 0)
        self._watch = {t.name: {"publishers": 0, "count": 0, "since": 0.0, "stalled": False}
                       for t in self.topics}
        self.stall_timeout = p["stall_timeout"]
        self._closed = False
        self._subs = []
        for t in self.topics:
            qos = qos_profile({**t.qos, "depth": max(t.qos["depth"], p["queue_depth"])})
            self._subs.append(self.create_subscription(
                message_class(t.type), t.name, self._callback(t.name), qos, raw=True))
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        if p["flush_period"] > 0:
            self.create_timer(p["flush_period"], self.writer.flush, clock=steady)
        if p["status_period"] > 0:
            self.create_timer(p["status_period"], self._status, clock=steady)
        self.create_timer(1.0, self._check_sources, clock=steady)
        self.get_logger().info(
            f"recording {len(self.topics)} topics to {self.path} "
            f"({p['compression']}, stamps: {self.stamp_source})")

    def _declare_parameters(self) -> dict:
        values = {}
        for name, (default, unit, text) in PARAMETERS.items():
            values[name] = self.declare_parameter(name, default, _describe(text, unit)).value
        values["topics"] = [t for t in values["topics"] or () if t]
        if values["compression"] not in COMPRESSIONS:
            raise ValueError(f"compression {values['compression']!r} not in {sorted(COMPRESSIONS)}")
        if values["executor"] not in EXECUTORS:
            raise ValueError(f"executor {values['executor']!r} not in {EXECUTORS}")
        if values["stamp_source"] not in STAMP_SOURCES:
            raise ValueError(f"stamp_source {values['stamp_source']!r} not in {STAMP_SOURCES}")
        return values

    def _callback(self, name: str):
        writer, received, written = self.writer, self.received, self.written
        track = self.continuity[name].add if name in self.continuity else None
        if self.stamp_source == "receive":
            def on_message(data: bytes, info: dict) -> None:
                received[name] += 1
                if track is not None:
                    track(data)
                if writer.write(name, info["received_timestamp"], data):
                    written[name] += 1
        else:
            last = [0]

            def on_message(data: bytes) -> None:
                received[name] += 1
                if track is not None:
                    track(data)
                stamp = header_stamp_ns(data)
                if stamp is None:
                    stamp = last[0]
                last[0] = stamp
                if writer.write(name, stamp, data):
                    written[name] += 1
        return on_message

    def _status(self) -> None:
        self.get_logger().info(
            f"{sum(self.written.values())} messages, {len(self.writer.files)} file(s), "
            f"{self.writer.bytes_on_disk / 1e6:.1f} MB in the current file")
        self._report_gaps()

    def _report_gaps(self) -> None:
        """WARN with the gaps found since the last report."""
        for name, c in self.continuity.items():
            new = c.gap_count - self._reported_gaps[name]
            if new > 0:
                self._reported_gaps[name] = c.gap_count
                self.get_logger().warning(f"{new} new gap(s) in {c.describe(name)}")

    def _check_sources(self) -> None:
        """Once a second: WARN when the last publisher of a topic is gone, or data that
        was flowing stopped for ``stall_timeout`` s; INFO when it comes back."""
        now = time.monotonic()
        log = self.get_logger()
        for name, w in self._watch.items():
            publishers = self.count_publishers(name)
            if w["publishers"] > 0 and publishers == 0:
                w["gone"] = True
                log.warning(f"{name}: no publisher any more ({self.received[name]} messages "
                            "received)")
            elif publishers > 0 and w.get("gone"):
                w["gone"] = False
                log.info(f"{name}: publisher back")
            w["publishers"] = publishers
            count = self.received[name]
            if count != w["count"]:
                if w["stalled"]:
                    log.info(f"{name}: data resumed")
                w.update(count=count, since=now, stalled=False)
            elif (self.stall_timeout > 0 and count >= 2 and not w["stalled"]
                  and now - w["since"] > self.stall_timeout):
                w["stalled"] = True
                log.warning(f"{name}: no message for {now - w['since']:.1f} s "
                            f"({count} received; publishers: {publishers})")

    def close(self) -> None:
        """Finish the bag (idempotent; safe from a signal handler)."""
        if self._closed:
            return
        self._closed = True
        self.writer.custom_data["rotor_rub_sim.received"] = json.dumps(self.received)
        self.writer.custom_data["rotor_rub_sim.continuity"] = json.dumps(
            {name: c.as_dict() for name, c in self.continuity.items()})
        self.writer.close()

    def report(self) -> str:
        lost = {k: self.received[k] - self.written[k] for k in self.received
                if self.received[k] != self.written[k]}
        gaps = "; ".join(c.describe(name) for name, c in self.continuity.items() if c.gap_count)
        return (f"bag {self.path}: {sum(self.written.values())} messages written"
                + (f", {lost} received after close (not written)" if lost else "")
                + (f"; gaps: {gaps}" if gaps else ""))


def main(args=None) -> int:
    if print_help_if_asked(
            args, NODE_NAME, "Record the contract topics (raw CDR, contract QoS) into a "
            "rosbag2 bag with MCAP storage, stamped with simulated time; Ctrl-C / SIGTERM "
            "closes the bag (summary, metadata.yaml). Without --help it starts recording "
            "at once.",
            table_rows(PARAMETERS),
            ["rotor_recorder                       # -> bags/rotor_<UTC>/",
             "rotor_recorder --ros-args -p output:=bags/rub_550 -p compression:=lz4",
             "rotor_recorder --ros-args -p \"topics:=[probes, keyphasor, clock]\"",
             "ros2 run rotor_rub_sim rotor_recorder --ros-args -p all:=true"]):
        return 0
    default_discovery_range()  # LOCALHOST unless the user set a range
    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    holder: list[RecorderNode] = []
    # the handler closes the bag at once (BagWriter.close is signal-safe); the second and
    # later signals find it closed and only stop the loop again
    stop = StopOnSignal(on_signal=lambda _signum: holder and holder[0].close())
    node = None
    try:
        node = RecorderNode()
        holder.append(node)
        if stop.requested.is_set():   # signalled while the node was being built
            node.close()
        executor = make_executor(node.executor_kind)
        executor.add_node(node)
        spin_until_stopped(executor, stop)
    except (ValueError, KeyError, FileExistsError) as exc:
        print(f"{NODE_NAME}: error: {exc}", file=sys.stderr)
        return 2
    finally:
        if node is not None:
            node.close()
            print(f"{NODE_NAME}: {node.report()}", file=sys.stderr, flush=True)
            node.destroy_node()
        rclpy.try_shutdown()
        stop.ignore_from_now_on()
    return 0


if __name__ == "__main__":
    sys.exit(main())
