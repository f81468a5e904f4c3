"""``rotor_diagnosis``: live FFT / Poincaré fault diagnosis from the probe stream.

A thin adapter over :class:`rotor_rub_sim.diagnosis.engine.DiagnosisEngine`.
Subscribes (raw CDR, contract QoS) to the probes, the keyphasor and the speed
only -- never to the simulator's contact forces or wrenches -- and publishes at
``publish_rate``:

- ``/diagnostics``: one DiagnosticStatus per disc, named ``<node name>: <disc>``
  (``rotor_diagnosis: compressor``), hardware_id the rig's (parameter
  ``hardware_id``), level OK / WARN / ERROR, the figures as key values (keys in
  ``docs/diagnosis.md``);
- the contract's ``spectrum_<disc>`` and ``poincare_<disc>`` PointCloud2 topics.

The subscriptions are polled, not woken: they sit in a callback group the
executor never runs (so no executor wait per message, which cost ~0.45 ms of
CPU each at ~210 messages/s): a steady timer takes every queued message (raw
CDR), orders them by their middleware receive time, decodes them and feeds the
engine in one batch. Pacing: results are due every ``1 / publish_rate`` s of
steady (wall) time. The poll runs every 0.1 s between results and exactly at
a result's due time; that poll, or the next one 10 ms later if nothing had come,
has the engine evaluate the window and the node publish at once, so a result is
never older than one block plus the computation; a poll publishes anyway if
nothing arrived for half a period. Every status carries ``trigger`` (``data`` or
``timer``), ``new_data`` (the window changed since the last publish) and
``latency_ms``: publish time minus the middleware's receive time of the newest
probe block in the analysed data (the poll's wait included).
"""
from __future__ import annotations

import math
import os
import sys
import time

from diagnostic_msgs.msg import DiagnosticArray
from rcl_interfaces.msg import SetParametersResult
from rclpy.callback_groups import CallbackGroup
from rclpy.clock import Clock, ClockType
from rclpy.event_handler import PublisherEventCallbacks, SubscriptionEventCallbacks
from rclpy.node import Node
from sensor_msgs.msg import JointState, PointCloud2, TimeReference
from std_srvs.srv import Trigger

from rotor_rub_sim.diagnosis.baseline import BaselineStore
from rotor_rub_sim.core.schema import Spec
from rotor_rub_sim.diagnosis.config import SETTINGS, is_parameter, rotor_settings
from rotor_rub_sim.diagnosis.engine import DISCS, DiagnosisConfig, DiagnosisEngine
from rotor_rub_sim.wire import messages as msgs
from rotor_rub_sim.wire.contract import load_contract
from .executors import spin_node
from .identity import RIG_ID, status_prefix
from .node_help import ParamRow, print_help_if_asked
from .parameters import declare, rejection
from .qos import qos_profile

NODE_NAME = "rotor_diagnosis"
SPEED_HOLD_S = 2.0     # keep the speed subscription this long after (re)subscribing
POLL_IDLE_S = 0.1      # the receive poll between results: take and feed what is queued
POLL_WAIT_S = 0.01     # from a result's due time until data arrives (one probe block)


class PolledGroup(CallbackGroup):
    """A callback group the executor never runs. Its subscriptions stay out of every
    wait set; the node takes their messages itself on its poll timer (``_poll``). The
    contract's queue depths (probes 200, keyphasor 100, speed 50) hold seconds of
    messages, far more than one poll period."""

    def can_execute(self, entity) -> bool:
        return False

    def beginning_execution(self, entity) -> bool:
        return False

    def ending_execution(self, entity) -> None:
        pass


def _no_events() -> PublisherEventCallbacks:
    """No QoS-event handlers (rclpy's default incompatible-QoS / -type warnings): each one
    is polled in every executor wait, ~250 per second here, for ~2 % of a core. An input
    that never arrives still shows as a WARN status ("no data", "stale")."""
    return PublisherEventCallbacks(use_default_callbacks=False)


#: name -> schema row: the node's parameters, every row of the diagnosis settings table
#: (rotor_rub_sim.diagnosis.config.SETTINGS) but the engine-only ones, and the node's
#: identity
PARAMETERS: dict[str, Spec] = {s.path: s for s in SETTINGS if is_parameter(s)}
PARAMETERS["hardware_id"] = Spec(
    "hardware_id", "str", RIG_ID, doc="hardware_id of the statuses: the rig whose probes are "
    "diagnosed (status names are '<node name>: <disc>')")


def _rotor_model(path: str) -> dict:
    """The engine settings of the rotor in ``path`` ('' = default):
    ``diagnosis.config.rotor_settings`` (static compliance, disc and coupling receptance)."""
    from ..core.fe import RotorModel
    from ..core.params import ParamError, default_params, load_params
    try:
        params = load_params(path) if path else default_params()
    except (OSError, ParamError) as exc:
        raise ValueError(f"rotor_params_file = {path!r}: {exc}") from None
    return rotor_settings(RotorModel.from_params(params))


def _rotor_compliance(path: str) -> tuple:
    """Static compliance between the discs' y DOFs of the rotor in ``path`` ('' = default)."""
    return _rotor_model(path)["compliance"]


def _load_baselines(path: str) -> BaselineStore:
    """The baselines in ``path`` ('' or a file not written yet: none); ValueError naming
    the parameter if the file is unreadable."""
    if not path or not os.path.exists(path):
        return BaselineStore()
    return BaselineStore.load(path)


class DiagnosisNode(Node):
    """Probes, keyphasor, speed in; diagnostics, spectra, Poincaré points out."""

    def __init__(self, **node_kwargs):
        super().__init__(NODE_NAME, **node_kwargs)
        declare(self, [(spec.path, spec, spec.default) for spec in PARAMETERS.values()])
        self._engine = DiagnosisEngine(
            self._config(), baselines=_load_baselines(self.get_parameter("baseline_file").value))
        contract = load_contract()
        self._pub_diag = self.create_publisher(DiagnosticArray, contract["diagnostics"].name,
                                               qos_profile(contract["diagnostics"]),
                                               event_callbacks=_no_events())
        self._pub_spec = {d: self._publisher(contract[f"spectrum_{d}"]) for d in DISCS}
        self._pub_pc = {d: self._publisher(contract[f"poincare_{d}"]) for d in DISCS}
        self._contract = contract
        self._polled = PolledGroup()
        self._subs = {"probes": self._subscribe("probes", PointCloud2),
                      "keyphasor": self._subscribe("keyphasor", TimeReference)}
        self._feeds = {"probes": self._feed_probes, "keyphasor": self._feed_keyphasor,
                       "speed": self._feed_speed}
        self._speed_sub = self._subscribe("speed", JointState)
        self._speed_since = time.monotonic()
        self._period = 1.0 / self.get_parameter("publish_rate").value
        self._next_due = time.monotonic() + self._period
        self._steady = Clock(clock_type=ClockType.STEADY_TIME)
        self._timer = self.create_timer(POLL_IDLE_S, self._poll, clock=self._steady)
        self._poll_period = POLL_IDLE_S
        self.add_on_set_parameters_callback(self._on_parameters)
        # baselines on request: the window now becomes the baseline of its speed band, or
        # its vectors the slow-roll (runout) vectors; both written to baseline_file
        self.create_service(Trigger, "~/capture_baseline",
                            lambda req, resp: self._capture(resp, self._engine.capture_baseline))
        self.create_service(Trigger, "~/capture_slow_roll",
                            lambda req, resp: self._capture(resp,
                                                            self._engine.capture_slow_roll))
        self.published = 0
        self.get_logger().info(f"diagnosing {', '.join(DISCS)} at {1 / self._period:g} Hz, "
                               f"window {self._engine.config.window_revolutions} rev")

    def _subscribe(self, key: str, msg_type):
        """A polled raw subscription (never called back: see PolledGroup)."""
        topic = self._contract[key]
        return self.create_subscription(msg_type, topic.name, _never_called, qos_profile(topic),
                                        callback_group=self._polled, raw=True,
                                        event_callbacks=SubscriptionEventCallbacks(
                                            use_default_callbacks=False))   # see _no_events

    def _publisher(self, topic):
        return self.create_publisher(PointCloud2, topic.name, qos_profile(topic),
                                     event_callbacks=_no_events())

    def _config(self, overrides: dict | None = None) -> DiagnosisConfig:
        """Engine settings from the parameters; ValueError (naming the parameter) if the
        rotor of location_model 'rotor' cannot be loaded."""
        values = {n: self.get_parameter(n).value for n in PARAMETERS}
        values.update(overrides or {})
        if values["location_model"] == "rotor":
            values.update(_rotor_model(values["rotor_params_file"]))
        return DiagnosisConfig(**{k: v for k, v in values.items()
                                  if k in DiagnosisConfig.__dataclass_fields__})

    # ---- inputs: polled, decoded in a batch ----------------------------------------------
    def _take(self) -> list[tuple[int, str, bytes]]:
        """Every queued message of the subscriptions: (receive time ns, key, raw bytes)."""
        taken = []
        subs = dict(self._subs)
        if self._speed_sub is not None:
            subs["speed"] = self._speed_sub
        for key, sub in subs.items():
            with sub.handle:
                while (info := sub.handle.take_message(sub.msg_type, True)) is not None:
                    data, meta = info
                    taken.append((meta["received_timestamp"], key, data))
        taken.sort(key=lambda item: item[0])   # arrival order across the topics
        return taken

    def _drain(self) -> bool:
        """Take, decode and feed what arrived, in arrival order; True if any probe block
        or keyphasor mark came. A decode in a batch costs ~6x less CPU than one per
        callback on this kind of machine."""
        taken = self._take()
        if not taken:
            return False
        # receive times are the system clock's; the engine and the pacing use the steady one
        offset = time.monotonic() - time.time_ns() * 1e-9
        data_came = False
        for received_ns, key, data in taken:
            data_came |= key != "speed"
            try:
                self._feeds[key](data, received_ns * 1e-9 + offset)
            except Exception as exc:   # noqa: BLE001 -- counted by the engine, reported
                self._engine.reject(f"undecodable message ({exc.__class__.__name__})")
        return data_came

    def _feed_probes(self, data: bytes, wall: float) -> None:
        _, columns = msgs.decode_block("probes", data)
        self._engine.add_columns(columns, wall)

    def _feed_keyphasor(self, data: bytes, _wall: float) -> None:
        self._engine.add_keyphasor(msgs.time_to_ns(msgs.decode("keyphasor", data).time_ref)
                                   * 1e-9)

    def _feed_speed(self, data: bytes, _wall: float) -> None:
        msg = msgs.decode("speed", data)
        first = (lambda a: float(a[0]) if len(a) else math.nan)
        self._engine.add_speed(msgs.time_to_ns(msg.header.stamp) * 1e-9, first(msg.velocity),
                               first(msg.position), first(msg.effort))

    def _poll(self) -> None:
        data_came = self._drain()
        now = time.monotonic()
        if data_came and now >= self._next_due:
            self._publish("data")
        elif now >= self._next_due + self._period / 2:   # nothing arrived: publish
            self._publish("timer")
        self._manage_speed_subscription(now)
        self._schedule_poll(time.monotonic())

    def _schedule_poll(self, now: float) -> None:
        """The next poll: at the idle period while a result is not due before it, exactly
        at the due time when it is, then every block period until data has come. About
        six wakes per result at 2 Hz instead of one per message (~210 per second)."""
        to_due = self._next_due - now
        if to_due >= POLL_IDLE_S:
            period = POLL_IDLE_S
        elif to_due > 0.0:
            period = max(to_due, 1e-3)
        else:
            period = POLL_WAIT_S
        if period != self._poll_period or period < POLL_IDLE_S:
            self._timer.timer_period_ns = round(period * 1e9)
            self._timer.reset()                 # the next call `period` from now
            self._poll_period = period

    def _manage_speed_subscription(self, now: float) -> None:
        """The speed topic is redundant while the keyphasor is present (the engine takes
        the speed and its changes from the mark intervals), and its 100 messages/s cost
        ~40 % of the node's receive CPU: unsubscribe then, resubscribe when the marks stop
        (``speed_topic: always`` keeps it)."""
        if self.get_parameter("speed_topic").value == "always":
            active = False
        else:
            active = self._engine.keyphasor_active()
        if active and self._speed_sub is not None and now - self._speed_since > SPEED_HOLD_S:
            self.destroy_subscription(self._speed_sub)
            self._speed_sub = None
        elif not active and self._speed_sub is None:
            self._speed_sub = self._subscribe("speed", JointState)
            self._speed_since = now

    def _on_parameters(self, parameters) -> SetParametersResult:
        overrides = {p.name: p.value for p in parameters}
        try:
            reason = rejection(PARAMETERS, parameters)     # the schema's one line
            if reason:
                raise ValueError(reason)
            config = self._config(overrides)
        except ValueError as exc:
            self.get_logger().warning(f"rejected parameter update: {exc}")
            return SetParametersResult(successful=False, reason=str(exc))
        if "baseline_file" in overrides:
            try:
                store = _load_baselines(overrides["baseline_file"])
            except ValueError as exc:
                self.get_logger().warning(f"rejected parameter update: {exc}")
                return SetParametersResult(successful=False, reason=str(exc))
            self._engine.set_baselines(store)
        if "publish_rate" in overrides:
            self._period = 1.0 / float(overrides["publish_rate"])
            self._next_due = time.monotonic() + self._period
        self._engine.reconfigure(config)
        return SetParametersResult(successful=True)

    def _capture(self, response, capture):
        """Run a capture on the current window, persist the store, answer the Trigger."""
        self._drain()
        try:
            message = capture()
            path = self.get_parameter("baseline_file").value
            if path:
                self._engine.baselines.save(path)
                message += f", written to {path}"
            else:
                message += " (in memory only: baseline_file is '')"
            response.success = True
        except (ValueError, OSError) as exc:
            message = str(exc)
            response.success = False
        response.message = message
        self.get_logger().info(f"capture: {message}")
        return response

    # ---- output -----------------------------------------------------------------------
    def _publish(self, trigger: str) -> None:
        """Evaluate the window (fed by the poll that calls this) and publish the result."""
        fresh = self._engine.has_new_input()
        res = self._engine.result()
        now = time.monotonic()
        self._next_due = max(self._next_due + self._period, now + 0.5 * self._period)
        stale = (res.last_block_wall is None
                 or now - res.last_block_wall > self.get_parameter("stale_timeout").value)
        latency = (now - res.last_block_wall) * 1e3 if res.last_block_wall is not None \
            else math.nan
        statuses = res.statuses(self.get_parameter("hardware_id").value,
                                name_prefix=f"{status_prefix(self)}: ")
        for status in statuses:
            status["values"]["latency_ms"] = f"{latency:.4g}"
            status["values"]["stale"] = "true" if stale else "false"
            status["values"]["new_data"] = "true" if fresh else "false"
            status["values"]["trigger"] = trigger
            status["values"]["speed_subscribed"] = "true" if self._speed_sub else "false"
            if stale:
                status["level"] = max(int(status["level"]), 1)
                status["message"] += " [stale: no probe data]"
        stamp = res.stamp_ns
        try:
            self._pub_diag.publish(msgs.encode_diagnostics(stamp, statuses))
            for disc, d in res.discs.items():
                if d.analysed:
                    self._pub_spec[disc].publish(msgs.encode_block(f"spectrum_{disc}", stamp,
                                                                   d.spectrum))
                    self._pub_pc[disc].publish(msgs.encode_block(
                        f"poincare_{disc}", stamp, {"t": d.poincare_t, "x": d.poincare_x,
                                                    "y": d.poincare_y}))
        except Exception:   # noqa: BLE001
            # Ctrl-C / SIGTERM shuts the context down from the signal handler, possibly
            # while a callback of the backlog is publishing: nothing to publish to any more
            if self.context.ok():
                raise
            return
        self.published += 1


def _never_called(_data) -> None:
    raise AssertionError("a polled subscription is never called back (PolledGroup)")


def help_rows() -> list[ParamRow]:
    rows = []
    for spec in PARAMETERS.values():
        allowed = f"in {spec.range_text()}" if spec.bounded else (
            "one of " + ", ".join(spec.choices) if spec.choices else "")
        rows.append(ParamRow(spec.path, spec.default, spec.unit, spec.doc, allowed))
    return rows


def main(args: list[str] | None = None) -> int:
    """Console script ``rotor_diagnosis``: spin the node until Ctrl-C."""
    if print_help_if_asked(
            args, NODE_NAME, "Live FFT / Poincare fault diagnosis of the rotor from the probe "
            "stream, the keyphasor and the speed (never from the simulator's forces): one "
            "DiagnosticStatus per disc on /diagnostics and the spectra and Poincare points on "
            "/rotor/diagnosis/*, publish_rate times per second. Every parameter can be set "
            "while it runs.", help_rows(),
            ["rotor_diagnosis", "rotor_diagnosis --ros-args -p publish_rate:=5.0 "
             "-p window_revolutions:=64",
             "ros2 run rotor_rub_sim rotor_diagnosis --ros-args -p location_model:=centre_shift",
             "ros2 topic echo /diagnostics     # the result"]):
        return 0
    return spin_node(DiagnosisNode, args, bad_input=(ValueError,),
                     on_bad_input=lambda exc: print(f"{NODE_NAME}: error: {exc}",
                                                    file=sys.stderr))


if __name__ == "__main__":
    sys.exit(main())
