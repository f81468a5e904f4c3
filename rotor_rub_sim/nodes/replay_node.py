"""``rotor_replay``: republish a recorded bag at its recorded pace, with /clock.

Messages are read from the bag (``rotor_rub_sim.bag.reader.read_bag``, log-time
order) and published as the stored CDR bytes (``Publisher.publish(bytes)``, no
deserialization) with the contract's QoS for contract topics, else the first
``offered_qos_profiles`` entry recorded for the topic. A message stamped ``s``
goes out at wall time ``W0 + (s - S0) / rate`` where S0 is the bag start plus
``start_offset`` and W0 the moment playback starts: the recorded spacing,
scaled by ``rate``. Bags of this project are stamped with simulated time, so
this is the simulated-time pace (see docs/recording.md).

/clock: a recorded ``/clock`` topic is republished like any other (it is the
simulator's own clock); a bag without one gets a ``/clock`` generated from the
bag time at ``clock_rate`` Hz, so ``use_sim_time`` consumers run either way.

Parameters (read once at start-up):
    bag (str): bag directory or .mcap file (required).
    rate (float): playback speed factor (1.0 = recorded pace).
    loop (bool): start over at the end.
    start_offset (float): s of bag time skipped at the start.
    duration (float): s of bag time played from the offset (0 = to the end).
    topics (str[]): topic names or contract keys to play (unset = all in the bag).
    remap (str[]): ``"FROM:=TO"`` topic renames (ROS ``-r FROM:=TO`` works too).
    clock (bool): publish /clock (recorded or generated).
    clock_rate (float): Hz of a generated /clock.
    wait_for_subscribers (int): before playing, wait until every publisher has this
        many subscribers (0 = don't wait), at most ``wait_timeout`` s.
    wait_timeout (float): s.
    start_delay (float): s of wall time between the wait and the first message.
    exit_on_end (bool): end the process after the last message (not with ``loop``).
"""
from __future__ import annotations

import sys
import threading
import time

import rclpy
from rcl_interfaces.msg import ParameterDescriptor
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.signals import SignalHandlerOptions

from rotor_rub_sim.wire.contract import load_contract

from rotor_rub_sim.nodes.qos import qos_profile
from rotor_rub_sim.wire import messages as msgs
from rotor_rub_sim.bag.info import bag_info
from rotor_rub_sim.bag.metadata import BagError
from rotor_rub_sim.bag.reader import read_bag
from rotor_rub_sim.wire.recording import message_class
from .executors import StopOnSignal, spin_until_stopped
from .node_help import print_help_if_asked, table_rows

from .discovery import default_discovery_range

NODE_NAME = "rotor_replay"
CLOCK_TOPIC = "/clock"
CLOCK_TYPE = "rosgraph_msgs/msg/Clock"
LINGER_S = 0.5   # after the last message: time for reliable samples to be acknowledged
MAX_LAG_S = 0.05  # later than this behind schedule: shift the schedule, don't burst


#: name: (default, unit, description); all read once at start-up
PARAMETERS = {
    "bag": ("", "", "bag directory or .mcap file (required)"),
    "rate": (1.0, "1", "playback speed factor"),
    "loop": (False, "", "start over at the end"),
    "start_offset": (0.0, "s", "s of bag time skipped at the start"),
    "duration": (0.0, "s", "s of bag time played (0 = to the end)"),
    "topics": (Parameter.Type.STRING_ARRAY, "", "topics or contract keys to play (unset = all)"),
    "remap": (Parameter.Type.STRING_ARRAY, "", "FROM:=TO topic renames"),
    "clock": (True, "", "publish /clock (recorded, else generated)"),
    "clock_rate": (100.0, "Hz", "rate of a generated /clock"),
    "wait_for_subscribers": (0, "", "subscribers per publisher to wait for (0 = none)"),
    "wait_timeout": (10.0, "s", "longest wait for subscribers"),
    "start_delay": (0.0, "s", "wall time between the wait and the first message"),
    "exit_on_end": (True, "", "end the process after the last message (not with loop)"),
}


def _describe(text: str, unit: str = "") -> ParameterDescriptor:
    return ParameterDescriptor(description=f"{text} [{unit}]" if unit and unit != "1" else text,
                               read_only=True)


def parse_remaps(items) -> dict[str, str]:
    """{"FROM": "TO"} from ``["FROM:=TO", ...]`` (ValueError on a malformed entry)."""
    out = {}
    for item in items or ():
        if not item:
            continue
        src, sep, dst = item.partition(":=")
        if not sep or not src or not dst:
            raise ValueError(f"remap {item!r}: expected FROM:=TO")
        out[src] = dst
    return out


class Schedule:
    """Wall-clock deadlines for bag stamps: ``wall0 + (stamp - stamp0) / rate``.

    A message found more than ``max_lag`` s late (a stalled publish, e.g. the first
    write to a new shared-memory reader, or a busy machine) moves ``wall0`` by the
    delay instead of sending the backlog in a burst: the recorded spacing is kept,
    the replay just runs that much later (counted in ``reanchors``).
    """

    def __init__(self, stamp0_ns: int, rate: float, wall0: float | None = None,
                 max_lag: float = MAX_LAG_S):
        if not rate > 0:
            raise ValueError(f"rate = {rate!r}: must be > 0")
        self.stamp0_ns = int(stamp0_ns)
        self.rate = float(rate)
        self.wall0 = time.monotonic() if wall0 is None else wall0
        self.max_lag = float(max_lag)
        self.reanchors = 0

    def due(self, stamp_ns: int) -> float:
        return self.wall0 + (stamp_ns - self.stamp0_ns) * 1e-9 / self.rate

    def wait(self, stamp_ns: int, stop: threading.Event, now: float | None = None) -> bool:
        """Sleep until the stamp is due; False if ``stop`` was set meanwhile."""
        now = time.monotonic() if now is None else now
        delay = self.due(stamp_ns) - now
        if delay > 0:
            return not stop.wait(delay)
        if -delay > self.max_lag:
            self.wall0 -= delay
            self.reanchors += 1
        return not stop.is_set()


class ReplayNode(Node):
    """Publishers for the bag's topics and a playback thread."""

    def __init__(self, **kwargs):
        super().__init__(NODE_NAME, **kwargs)
        p = self._declare_parameters()
        self.p = p
        info = bag_info(p["bag"])
        self.start_ns = info.start_ns + int(round(p["start_offset"] * 1e9))
        self.end_ns = (self.start_ns + int(round(p["duration"] * 1e9)) if p["duration"] > 0
                       else info.end_ns)
        contract = load_contract()
        wanted = None
        if p["topics"]:
            wanted = {t if t.startswith("/") else contract.resolve(t).name for t in p["topics"]}
        remap = parse_remaps(p["remap"])
        self.pubs = {}
        for spec in info.topics:
            if wanted is not None and spec.name not in wanted:
                continue
            if spec.name == CLOCK_TOPIC and not p["clock"]:
                continue
            try:
                cls = message_class(spec.type)
            except (ImportError, AttributeError, ValueError):
                self.get_logger().warning(f"skipping {spec.name}: type {spec.type} not installed")
                continue
            try:
                qos = qos_profile(contract.by_name(spec.name))
            except KeyError:
                qos = qos_profile(spec.offered_qos[0] if spec.offered_qos else {})
            self.pubs[spec.name] = self.create_publisher(cls, remap.get(spec.name, spec.name), qos)
        self.generate_clock = p["clock"] and CLOCK_TOPIC not in self.pubs
        if self.generate_clock:
            self.clock_pub = self.create_publisher(
                message_class(CLOCK_TYPE), remap.get(CLOCK_TOPIC, CLOCK_TOPIC),
                qos_profile(contract["clock"]))
            msgs.encode_clock(0)  # load the typestore now, not at the first tick (~0.1 s)
        self.published = 0
        self.loops = 0
        self.reanchors = 0
        self.damaged = 0
        self.error: str | None = None
        self.stop = threading.Event()
        self.done = threading.Event()
        self.get_logger().info(
            f"replaying {len(self.pubs)} topics of {p['bag']} at rate {p['rate']:g}"
            f"{', looping' if p['loop'] else ''}"
            f"{', generated /clock' if self.generate_clock else ''}")

    def _declare_parameters(self) -> dict:
        values = {name: self.declare_parameter(name, default, _describe(text, unit)).value
                  for name, (default, unit, text) in PARAMETERS.items()}
        if not values["bag"]:
            raise ValueError("parameter 'bag' is required (-p bag:=DIR)")
        if not values["rate"] > 0:
            raise ValueError(f"rate = {values['rate']!r}: must be > 0")
        if values["start_offset"] < 0 or values["duration"] < 0:
            raise ValueError("start_offset and duration must be >= 0 s")
        if values["clock"] and not values["clock_rate"] > 0:
            raise ValueError(f"clock_rate = {values['clock_rate']!r}: must be > 0 Hz")
        values["topics"] = [t for t in values["topics"] or () if t]
        values["remap"] = [t for t in values["remap"] or () if t]
        return values

    # ---- playback (own thread) ----------------------------------------------------------
    def _wait_for_subscribers(self) -> None:
        need = int(self.p["wait_for_subscribers"])
        if need <= 0:
            return
        pubs = list(self.pubs.values()) + ([self.clock_pub] if self.generate_clock else [])
        deadline = time.monotonic() + self.p["wait_timeout"]
        while any(pub.get_subscription_count() < need for pub in pubs):
            if time.monotonic() > deadline:
                self.get_logger().warning("wait_for_subscribers timed out; playing anyway")
                return
            if self.stop.wait(0.02):
                return

    def _play_once(self) -> bool:
        """One pass over [start, end]; False if stopped."""
        clock_period = int(round(1e9 / self.p["clock_rate"])) if self.generate_clock else 0
        next_clock = self.start_ns
        sched = None
        for m in read_bag(self.p["bag"], topics=list(self.pubs), on_damage=self._on_damage):
            if m.stamp_ns < self.start_ns:
                continue
            if m.stamp_ns > self.end_ns:
                break
            if sched is None:  # the clock starts once the bag is open and the first chunk read
                sched = Schedule(self.start_ns, self.p["rate"])
            while clock_period and next_clock <= m.stamp_ns:
                if not sched.wait(next_clock, self.stop):
                    return False
                self.clock_pub.publish(msgs.encode_clock(next_clock))
                next_clock += clock_period
            if not sched.wait(m.stamp_ns, self.stop):
                return False
            self.pubs[m.topic].publish(m.data)
            self.published += 1
        if sched is not None:
            self.reanchors += sched.reanchors
        return True

    def _on_damage(self, file, damage, scan) -> None:
        """A damaged stretch of the bag: say which, skip it, play the rest."""
        self.damaged += 1
        self.get_logger().warning(f"skipping damaged part of the bag: "
                                  f"{damage.describe(file.name, scan.topic)}")

    def play(self) -> None:
        """Run the playback thread: wait, delay, replay the bag (looping if asked), signal done."""
        try:
            self._wait_for_subscribers()
            if self.p["start_delay"] > 0 and self.stop.wait(self.p["start_delay"]):
                return
            while not self.stop.is_set():
                if not self._play_once():
                    break
                self.loops += 1
                if not self.p["loop"]:
                    break
            self.stop.wait(LINGER_S)
        except Exception as exc:  # noqa: BLE001 - the process must not end as if the bag were done
            self.error = f"{type(exc).__name__}: {exc}"
            self.get_logger().error(f"playback failed: {self.error}")
        finally:
            damaged = f", {self.damaged} damaged stretch(es) skipped" if self.damaged else ""
            self.get_logger().info(f"published {self.published} messages ({self.loops} pass(es), "
                                   f"schedule shifted {self.reanchors} time(s){damaged})")
            self.done.set()


def main(args=None) -> int:
    if print_help_if_asked(
            args, NODE_NAME, "Republish a recorded bag (the stored CDR bytes, contract QoS) at "
            "its recorded pace scaled by rate, with /clock (recorded or generated), so "
            "use_sim_time consumers and the diagnosis run on it as on the live simulator.",
            table_rows(PARAMETERS),
            ["rotor_replay --ros-args -p bag:=bags/reference/steady_550",
             "rotor_replay --ros-args -p bag:=bags/w550 -p rate:=0.1 -p loop:=true",
             "ros2 run rotor_rub_sim rotor_replay --ros-args -p bag:=bags/w550 "
             "-r /rotor/probes:=/replay/probes"]):
        return 0
    default_discovery_range()  # LOCALHOST unless the user set a range
    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    stop = StopOnSignal()
    node = None
    thread = None
    try:
        node = ReplayNode()
        thread = threading.Thread(target=node.play, name="replay", daemon=True)
        thread.start()
        executor = SingleThreadedExecutor()
        executor.add_node(node)
        spin_until_stopped(executor, stop,
                           done=lambda: node.done.is_set() and node.p["exit_on_end"])
    except (ValueError, KeyError, FileNotFoundError, BagError) as exc:
        print(f"{NODE_NAME}: error: {exc}", file=sys.stderr)
        return 2
    finally:
        if node is not None:
            node.stop.set()
            if thread is not None:
                thread.join(timeout=2.0)
            node.destroy_node()
        rclpy.try_shutdown()
        stop.ignore_from_now_on()
    return 1 if node is not None and node.error else 0


if __name__ == "__main__":
    sys.exit(main())
