"""``rotor_sim``: the dual-disc rotor simulator as a ROS 2 node.

A thin adapter over the core. The physics is
:class:`rotor_rub_sim.core.simulator.Simulator`; every message is built by
:class:`rotor_rub_sim.wire.frames.FrameBuilder` (the bytes direct bag recording
writes, published raw); topic names, types and QoS come from the contract
(``msg_configs/topics.yaml``). What lives here: pacing, ROS parameters and the
node's own ``/diagnostics`` status.

Pacing (:class:`Pacer`): simulated time follows the wall clock times
``rate_factor``. Block j is due ``j / publish_rate`` wall seconds after start and
holds the samples up to ``floor(j * rate_factor * sample_rate / publish_rate)``;
a timer at ``publish_rate`` simulates and publishes every block that is due, so
the message rate holds when a timer call comes late. ``rate_factor = 0`` makes
one block per timer call of what one period can simulate (as fast as it can).
A node more than :data:`LAG_LIMIT_S` of wall time behind schedule says so (log
and a WARN status) and gives up the debt: simulated time slows down. Samples
are never dropped or repeated; the sample grid is ``t = k / sample_rate``
exactly.

Parameter names (``core.params.ros_name``, the one place that maps them): model
parameters are the core's dotted paths (``rotor_rub_sim.core.params.flatten``)
with list indices written as 1-based item names, ``supports.0.stiffness`` ->
``supports.support1.stiffness`` and ``contact.convex_points.1.clearance`` ->
``contact.convex_points.point2.clearance``. rclpy and the ``--params-file``
parser accept numeric tokens, but rcl's ``-p name:=value`` rule parser does not
("Expecting token or wildcard"), and ``support1`` / ``point1`` match the
contract's names (``x_support1``, ``/rotor/contact/point1/wrench``).
"""
from __future__ import annotations

import math
import sys
import threading
import time

from rcl_interfaces.msg import SetParametersResult
from rclpy.clock import Clock, ClockType
from rclpy.exceptions import InvalidParameterTypeException, InvalidParameterValueException
from rclpy.logging import get_logger
from rclpy.node import Node
from rclpy.parameter import Parameter

from rotor_rub_sim.wire.contract import load_contract

from rotor_rub_sim.nodes.qos import qos_profile
from ..core.params import MAX_SPEED, ParamError, apply_overrides, default_params, flatten, \
    model_spec, ros_name
from ..core.schema import Spec
from ..core.fe import disc_positions
from ..core.simulator import DivergenceError, Simulator, concat_blocks
from ..core.slots import stats_dict
from rotor_rub_sim.wire import messages as msgs
from rotor_rub_sim.wire.frames import FrameBuilder, ProbeNoise, sample_stamp_ns
from rotor_rub_sim.wire.recording import message_class
from .executors import spin_node
from .identity import RIG_ID, status_prefix
from .node_help import ParamRow, print_help_if_asked
from .parameters import declare, rejection, value_of

NODE_NAME = "rotor_sim"
#: contract keys this node publishes (the FrameBuilder's keys plus its own status)
SIM_TOPICS = ("probes", "probes_true", "faults", "contact_forces", "keyphasor", "speed",
              "orbit_compressor", "orbit_turbine", "wrench_1", "wrench_2", "clock",
              "diagnostics")
TF_TOPIC = "tf_static"      # published too where tf2_msgs is installed
LAG_LIMIT_S = 0.25          # wall seconds behind schedule before simulated time is slowed
BUDGET_FRACTION = 0.8       # share of a publish period a paced tick may spend simulating
DIAGNOSTICS_PERIOD_S = 1.0

# ---------------------------------------------------------------------------- parameters

#: the node's own parameters (the model's are core.params.MODEL_SCHEMA). Every number has
#: a finite range (issue 15): an inf, a nan or a speed beyond MAX_SPEED is refused with
#: the reason, at start (exit 2) and at run time (a failed SetParametersResult).
NODE_PARAMETERS = (
    Spec("speed", "float", 250.0, "rad/s", 0.0, MAX_SPEED,
         doc="running speed; a change is ramped at speed_ramp_rate (the maximum: "
             "core.params.MAX_SPEED)"),
    Spec("speed_ramp_rate", "float", 0.0, "rad/s^2", 0.0, 10_000.0,
         doc="ramp rate of speed changes (0: step change)"),
    Spec("sample_rate", "float", 10_000.0, "Hz", 100.0, 1e6, doc="probe sample rate",
         runtime=False),
    Spec("publish_rate", "float", 100.0, "Hz", 1.0, 1000.0,
         doc="message rate (wall clock); each block carries the samples since the last",
         runtime=False),
    # above 1000 a block at 10 kHz / 100 Hz holds over 1e5 samples per channel
    Spec("rate_factor", "float", 1.0, "1", 0.0, 1000.0,
         doc="simulated seconds per wall second (0: as fast as it can)"),
    Spec("probe_noise_std", "float", 0.0, "m", 0.0, 1e-3,
         doc="white Gaussian probe noise (0: off)"),
    Spec("seed", "int", 0, "", -1, 2**31 - 1,
         doc="seed of the probe noise, glitches and dropouts (-1: from OS entropy)",
         runtime=False),
    Spec("elements_per_segment", "int", 1, "", 1, 64,
         doc="shaft elements per segment (mesh refinement)", runtime=False),
    Spec("wait_for_subscribers", "int", 0, "", 0, 100,
         doc="hold simulated time at 0 until the probe topic has this many subscribers "
             "(a recorder or diagnosis started alongside misses nothing)", runtime=False),
    Spec("wait_timeout", "float", 30.0, "s", 0.0, 3600.0, low_open=True,
         doc="start anyway after this long waiting for subscribers", runtime=False),
    Spec("hardware_id", "str", RIG_ID, doc="hardware_id of the /diagnostics status: the rig "
         "this node simulates (the status name is '<node name>: simulator')", runtime=False),
)


def parameter_rows(params: dict) -> list[tuple[str, Spec, object]]:
    """(ROS name, schema row, default) of every parameter of the node: its own, then
    every model parameter leaf of ``params`` (named by ``core.params.ros_name``)."""
    rows = [(spec.path, spec, spec.default) for spec in NODE_PARAMETERS]
    for path, value in flatten(params).items():
        if isinstance(value, list):
            value = [float(v) for v in value]
        rows.append((ros_name(path), model_spec(path), value))
    return rows


# ---------------------------------------------------------------------------- pacing


class Pacer:
    """The publish schedule: block j after the anchor is due at wall time
    ``wall0 + j / publish_rate`` and ends at sample ``index0 + floor(j * rate_factor *
    sample_rate / publish_rate)``.

    Counting due blocks rather than timer calls keeps the message rate at
    ``publish_rate`` when a timer call comes late (rcl skips missed periods), and
    makes every block the same length. ``rate_factor = 0`` (as fast as possible)
    has no schedule: nothing is due or late.
    """

    def __init__(self, sample_rate: float, publish_rate: float, rate_factor: float,
                 now: float, index: int = 0, lag_limit: float = LAG_LIMIT_S):
        self.sample_rate = float(sample_rate)
        self.publish_rate = float(publish_rate)
        self.lag_limit = lag_limit
        self.slowdowns = 0
        self.reset(rate_factor, now, index)

    def reset(self, rate_factor: float, now: float, index: int) -> None:
        """Restart the schedule at wall time ``now`` from sample ``index``."""
        self.rate_factor = float(rate_factor)
        self._wall0, self._index0, self._blocks = now, index, 0

    def next_block_end(self, now: float) -> int | None:
        """End sample index of the next block if it is due at ``now``, else None.
        (Blocks count as due half a period early, so timer jitter cannot split a period.)"""
        if self.rate_factor == 0.0:
            return None
        if self._blocks >= math.floor((now - self._wall0) * self.publish_rate + 0.5):
            return None
        return self._index0 + math.floor((self._blocks + 1) * self.rate_factor
                                         * self.sample_rate / self.publish_rate)

    def block_done(self) -> None:
        self._blocks += 1

    def lag(self, now: float) -> float:
        """Wall seconds the schedule is behind at ``now``."""
        if self.rate_factor == 0.0:
            return 0.0
        return max(0.0, now - self._wall0 - self._blocks / self.publish_rate)

    def settle(self, now: float, index: int) -> bool:
        """After a tick: if more than ``lag_limit`` behind, give the debt up (simulated
        time slows; no sample is skipped) and return True."""
        if self.lag(now) <= self.lag_limit:
            return False
        self.reset(self.rate_factor, now, index)
        self.slowdowns += 1
        return True


# ---------------------------------------------------------------------------- node


class SimNode(Node):
    """Publishes the simulated rotor on the contract's topics (see the module docstring)."""

    def __init__(self, **node_kwargs):
        super().__init__(NODE_NAME, **node_kwargs)
        base = default_params()
        values = declare(self, parameter_rows(base))
        self._node_specs = {spec.path: spec for spec in NODE_PARAMETERS}
        self._model_paths = {ros_name(path): path for path in flatten(base)}
        params = apply_overrides(base, {path: values[name]
                                        for name, path in self._model_paths.items()})

        self._sample_rate = float(values["sample_rate"])
        self._ramp_rate = float(values["speed_ramp_rate"])
        self._sim = Simulator(params, float(values["speed"]), self._sample_rate,
                              int(values["elements_per_segment"]))
        seed = int(values["seed"])
        self._frames = FrameBuilder(self._sample_rate, disc_positions(self._sim.model),
                                    ProbeNoise(float(values["probe_noise_std"]),
                                               None if seed < 0 else seed),
                                    params=self._sim.params)
        contract = load_contract()
        self._pubs = {key: self.create_publisher(message_class(contract[key].type),
                                                 contract[key].name,
                                                 qos_profile(contract[key]))
                      for key in SIM_TOPICS}
        self._publish_tf_static(contract[TF_TOPIC])
        self._warm_up(params, int(values["elements_per_segment"]))

        self._period = period = 1.0 / float(values["publish_rate"])
        self._chunk = max(1, round(self._sample_rate * period))   # samples per advance
        self._published = 0
        self._rejected = 0
        self._busy_s = 0.0
        now = time.monotonic()
        self._pacer = Pacer(self._sample_rate, float(values["publish_rate"]),
                            float(values["rate_factor"]), now)
        self._window = (now, 0, 0, 0.0)   # wall, sample, slowdowns, busy s at last report

        self._hardware_id = str(values["hardware_id"])
        self._status_name = f"{status_prefix(self)}: simulator"
        self._wait_for = int(values["wait_for_subscribers"])
        self._wait_until = now + float(values["wait_timeout"])

        self.add_on_set_parameters_callback(self._validate_parameters)
        self.add_post_set_parameters_callback(self._apply_parameters)
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        # Pacing runs in a thread of its own that sleeps between blocks: an rclpy timer at
        # 100 Hz costs 8-12 % of a core in executor wake-ups alone. The executor keeps the
        # parameter services and the 1 Hz status; the lock keeps updates out of a tick.
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self._diag_timer = self.create_timer(DIAGNOSTICS_PERIOD_S, self._locked(self._report),
                                             clock=steady)
        self.failure: str | None = None   # why the pacing thread died (the status says so)
        self.diverged: str | None = None  # why simulated time is held (a diverged run)
        self._pacing = threading.Thread(target=self._pace, name="rotor_sim_pacing", daemon=True)
        self._pacing.start()
        self.get_logger().info(
            f"simulating at {self._sample_rate:g} Hz, {values['publish_rate']:g} Hz blocks, "
            f"rate_factor {values['rate_factor']:g}, speed {values['speed']:g} rad/s")

    # ---- set-up ----------------------------------------------------------------------
    def _model_overrides(self, parameters) -> dict:
        return {self._model_paths[p.name]: value_of(p) for p in parameters
                if p.name in self._model_paths}

    def _publish_tf_static(self, topic) -> None:
        """world -> rotor on /tf_static (transient local: late joiners get it), where
        tf2_msgs is installed; bags carry it either way (recording.with_tf_static)."""
        try:
            cls = message_class(topic.type)
        except (ImportError, AttributeError):
            self.get_logger().info(f"{topic.type} not installed: no {topic.name}")
            return
        self._pubs[TF_TOPIC] = self.create_publisher(cls, topic.name, qos_profile(topic))
        self._pubs[TF_TOPIC].publish(msgs.encode_tf_static())

    def _warm_up(self, params: dict, elements_per_segment: int) -> None:
        """Load the numba kernel and the message typestore before the first tick
        (~0.3 s from a warm cache) on a throw-away simulator."""
        sim = Simulator(params, self._sim.speed, self._sample_rate, elements_per_segment)
        FrameBuilder(self._sample_rate, self._frames.disc_z,
                     params=params).messages(sim.advance(2))

    # ---- parameters ------------------------------------------------------------------
    def _validate_parameters(self, parameters: list[Parameter]) -> SetParametersResult:
        """Reject an update the schema or the core would reject, with its ParamError
        text. (Types, closed ranges and read-only were checked by rclpy before this.)"""
        reason = rejection(self._node_specs, parameters)
        overrides = self._model_overrides(parameters)
        if reason is None and overrides:
            try:
                self._sim.check_update(overrides)   # ranges, and the mesh for fault elements
            except ParamError as exc:
                reason = str(exc)
        if reason is not None:
            self._rejected += 1
            self.get_logger().warning(f"rejected parameter update: {reason}")
            return SetParametersResult(successful=False, reason=reason)
        return SetParametersResult(successful=True)

    def _locked(self, fn):
        def run(*args):
            with self._lock:
                return fn(*args)
        return run

    def _pace(self) -> None:
        """The pacing thread. Its death is never silent: an exception is logged, the
        status goes to ERROR and the context is shut down, so ``main()`` exits 1."""
        try:
            self._pace_loop()
        except Exception as exc:   # noqa: BLE001 -- reported below, then the node ends
            if not self.context.ok():
                return             # shutting down: a publish on a dead context
            self.failure = f"pacing thread failed: {type(exc).__name__}: {exc}"
            self.get_logger().fatal(self.failure)
            try:
                with self._lock:
                    self._report()
            finally:
                self.context.try_shutdown()

    def _pace_loop(self) -> None:
        """Tick every publish period (steady clock) until the node is destroyed."""
        next_t = time.monotonic()
        while not self._stop.is_set() and self.context.ok():
            with self._lock:
                self._tick()
            next_t += self._period
            delay = next_t - time.monotonic()
            if delay < -self._period:
                next_t = time.monotonic()   # far behind: the pacer slows simulated time
                delay = 0.0
            if delay > 0:
                self._stop.wait(delay)

    def destroy_node(self) -> None:
        self._stop.set()
        if self._pacing.is_alive() and self._pacing is not threading.current_thread():
            # the thread stops after its current tick; under load the first tick (the
            # kernel's cache load) can take seconds, and its publishers must outlive it
            self._pacing.join(timeout=10.0)
        super().destroy_node()

    def _apply_parameters(self, parameters: list[Parameter]) -> None:
        with self._lock:
            self._apply_parameters_unlocked(parameters)

    def _apply_parameters_unlocked(self, parameters: list[Parameter]) -> None:
        overrides = self._model_overrides(parameters)
        if overrides:
            self._sim.update_params(overrides)
            self._frames.disc_z = disc_positions(self._sim.model)
            self._frames.set_params(self._sim.params)
            if self.diverged:    # the model changed: start it again from rest
                n = self._sim.model.ndof
                self._sim.set_state([0.0] * n, [0.0] * n)
                self.diverged = None
                self._pacer.reset(self._pacer.rate_factor, time.monotonic(),
                                  self._sim.sample_index)
                self.get_logger().info("model parameters changed: simulation restarted "
                                       f"from rest at t = {self._sim.time:.6g} s")
        values = {p.name: p.value for p in parameters}
        if "speed_ramp_rate" in values:
            self._ramp_rate = float(values["speed_ramp_rate"])
        if "speed" in values or "speed_ramp_rate" in values:
            self._sim.set_speed(float(values.get("speed", self._sim.target_speed)),
                                self._ramp_rate)
        if "rate_factor" in values:
            self._pacer.reset(float(values["rate_factor"]), time.monotonic(),
                              self._sim.sample_index)
        if "probe_noise_std" in values:
            self._frames.noise.std = float(values["probe_noise_std"])

    # ---- timers ----------------------------------------------------------------------
    def _tick(self) -> None:
        """Simulate and publish the blocks that are due (rate_factor 0: one block of
        what one period allows). Out of time, a block is published in parts."""
        start = time.monotonic()
        if self.diverged:
            return                  # held until a model parameter update (see _diverge)
        if self._wait_for:
            if (self._pubs["probes"].get_subscription_count() < self._wait_for
                    and start < self._wait_until):
                return
            self.get_logger().info(f"{self._pubs['probes'].get_subscription_count()} probe "
                                   "subscriber(s): starting simulated time")
            self._wait_for = 0
            self._pacer.reset(self._pacer.rate_factor, start, self._sim.sample_index)
        if self._pacer.rate_factor == 0.0:
            self._publish(self._simulate(None, start + self._period))
        else:
            while (end := self._pacer.next_block_end(time.monotonic())) is not None:
                self._publish(self._simulate(end, start + BUDGET_FRACTION * self._period))
                if self.diverged or self._sim.sample_index < end:
                    break                      # the rest of this block next tick
                self._pacer.block_done()
        now = time.monotonic()
        self._busy_s += now - start
        if self._pacer.settle(now, self._sim.sample_index):
            self.get_logger().warning(
                f"cannot keep up with rate_factor {self._pacer.rate_factor:g}: "
                "slowing simulated time (no samples dropped)", throttle_duration_sec=5.0)

    def _simulate(self, end: int | None, deadline: float) -> list:
        """Advance in chunks towards sample ``end`` (None: no end) until the wall
        time ``deadline`` (at least one chunk)."""
        blocks = []
        while end is None or self._sim.sample_index < end:
            n = self._chunk if end is None else min(self._chunk, end - self._sim.sample_index)
            try:
                blocks.append(self._sim.advance(n))
            except DivergenceError as exc:
                self._diverge(exc)
                break
            if time.monotonic() >= deadline:
                break
        return blocks

    def _diverge(self, exc: DivergenceError) -> None:
        """A diverged run (non-finite state): nothing non-finite is published, simulated
        time is held, the status says ERROR, and the node keeps serving its parameters:
        an update of a model parameter restarts the rotor from rest."""
        self.diverged = (f"{exc} -- simulated time held; set a model parameter (e.g. "
                         "ros2 param set) to restart from rest")
        self.get_logger().error(self.diverged)

    def _publish(self, blocks: list) -> None:
        if not blocks:
            return
        block = blocks[0] if len(blocks) == 1 else concat_blocks(blocks)
        pubs = self._pubs
        try:
            for key, _, data in self._frames.messages(block):
                pubs[key].publish(data)
        except Exception:
            if not self.context.ok():
                return    # shutting down (SIGINT/SIGTERM arrived mid-tick): stop quietly
            raise
        self._published += 1

    def _report(self) -> None:
        """The node's own status on /diagnostics (1 Hz)."""
        if not self.context.ok():
            return
        now, index = time.monotonic(), self._sim.sample_index
        wall0, index0, slow0, busy0 = self._window
        self._window = (now, index, self._pacer.slowdowns, self._busy_s)
        span = max(now - wall0, 1e-9)
        achieved = (index - index0) / self._sample_rate / span
        requested = self._pacer.rate_factor
        behind = self._pacer.slowdowns > slow0
        if self.failure:
            level, message = "ERROR", self.failure
        elif self.diverged:
            level, message = "ERROR", self.diverged
        elif behind:
            level, message = "WARN", (f"cannot keep up with rate_factor {requested:g}: "
                                      f"achieved {achieved:.2f}, simulated time slowed")
        elif self._wait_for:
            level, message = "OK", (f"holding simulated time until {self._wait_for} probe "
                                    "subscriber(s)")
        elif requested == 0.0:
            level, message = "OK", f"as fast as possible: {achieved:.2f}x real time"
        else:
            level, message = "OK", f"running at {achieved:.2f}x real time"
        values = {
            "realtime_factor": f"{achieved:.4f}",
            "rate_factor": f"{requested:g}",
            "lag_s": f"{self._pacer.lag(now):.4f}",
            "sim_time_s": f"{self._sim.time:.4f}",
            "samples_produced": index,
            "blocks_published": self._published,
            "busy_fraction": f"{(self._busy_s - busy0) / span:.4f}",
            "slowdowns": self._pacer.slowdowns,
            "speed_rad_s": f"{self._sim.speed:.6g}",
            "target_speed_rad_s": f"{self._sim.target_speed:.6g}",
            "rejected_updates": self._rejected,
            **stats_dict(self._sim.stats),
        }
        stamp = int(sample_stamp_ns(index, self._sample_rate))
        self._pubs["diagnostics"].publish(msgs.encode_diagnostics(stamp, [{
            "name": self._status_name, "hardware_id": self._hardware_id, "level": level,
            "message": message, "values": values}]))


def help_rows() -> list[ParamRow]:
    """The --help table: the node's own parameters, then every model parameter."""
    rows = []
    for name, spec, default in parameter_rows(default_params()):
        allowed = f"in {spec.range_text()}" if spec.bounded else (
            "one of " + ", ".join(spec.choices) if spec.choices else "")
        if not spec.runtime:
            allowed = f"{allowed}, read-only" if allowed else "read-only"
        rows.append(ParamRow(name, default, spec.unit, spec.doc, allowed))
    return rows


HELP_EXAMPLES = [
    "rotor_sim --ros-args -p speed:=550.0",
    "rotor_sim --ros-args --params-file msg_configs/rotor_sim.params.yaml -p rate_factor:=0.0",
    "ros2 run rotor_rub_sim rotor_sim --ros-args "
    "-p contact.convex_points.point1.clearance:=1.0e-05",
    "ros2 param set /rotor_sim speed 400.0    # while it runs (ramped at speed_ramp_rate)",
]


def main(args: list[str] | None = None) -> int:
    """Console script ``rotor_sim``: spin the node until Ctrl-C (exit 2 on a bad parameter,
    1 if the pacing thread failed)."""
    if print_help_if_asked(args, NODE_NAME, "The dual-disc rotor with unbalance and rub-impact, "
                           "simulated in real time (rate_factor x wall clock) and published on "
                           "the contract topics of msg_configs/topics.yaml (probe blocks at "
                           "sample_rate, orbits, contact forces, keyphasor, speed, /clock, "
                           "/diagnostics). Parameters marked read-only are fixed at start-up; "
                           "the others can be set while it runs.", help_rows(), HELP_EXAMPLES):
        return 0
    return spin_node(SimNode, args,
                     (ParamError, InvalidParameterValueException, InvalidParameterTypeException),
                     lambda exc: get_logger(NODE_NAME).fatal(f"bad parameter: {exc}"))


if __name__ == "__main__":
    sys.exit(main())
