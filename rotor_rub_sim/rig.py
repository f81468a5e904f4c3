"""The whole rig without a launch system: a small supervisor that starts
``rotor_sim``, ``rotor_diagnosis`` and ``rotor_recorder``, drives a scenario
(speed profile, fault injections) through the simulator's parameter service,
prints the diagnosis as it changes (one line per disc), and stops everything
cleanly at the end or on Ctrl-C. Afterwards it analyses the bag
(``rotor-rub-sim analyze``) and prints a summary table.

Children run as ``python -m rotor_rub_sim.nodes.<node>`` with this interpreter,
on a private DDS domain (ROS_DOMAIN_ID, LOCALHOST discovery) unless the caller
set one; their logs go to ``<out>/logs/``.
"""
from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import threading
import time
from dataclasses import dataclass, field
from datetime import datetime, timezone
from pathlib import Path

from .core.params import ros_name   # the one map from core paths to ROS names
from .scenario import Scenario

NODES = {"sim": "rotor_rub_sim.nodes.sim_node",
         "diagnosis": "rotor_rub_sim.nodes.diagnosis_node",
         "recorder": "rotor_rub_sim.nodes.recorder_node",
         "foxglove": "rotor_rub_sim.nodes.foxglove_node"}
STOP_ORDER = ("sim", "diagnosis", "recorder", "foxglove")   # the recorder after the producers
DISC_STATUSES = ("compressor", "turbine")   # '<diagnosis node>: <disc>' status names


@dataclass
class RigRun:
    scenario: Scenario
    bag: Path
    out: Path
    transitions: list = field(default_factory=list)   # (sim time, disc, level, message)
    events_applied: list = field(default_factory=list)
    returncodes: dict = field(default_factory=dict)
    node_status: dict = field(default_factory=dict)     # status name -> latest key values
    diagnosis_latency_ms: list = field(default_factory=list)
    wall_s: float = 0.0
    sim_time_s: float = 0.0
    interrupted: bool = False


def _ros_args(params: dict) -> list[str]:
    out = []
    for name, value in params.items():
        if isinstance(value, bool):
            text = "true" if value else "false"
        elif isinstance(value, float):
            text = repr(value)
        else:
            text = str(value)
        out += ["-p", f"{name}:={text}"]
    return out


def _child_env() -> dict:
    env = dict(os.environ)
    env.setdefault("ROS_DOMAIN_ID", str(1 + os.getpid() % 200))
    env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = env.get("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    env["PYTHONUNBUFFERED"] = "1"
    return env


class Supervisor:
    """Runs one scenario; ``run()`` returns a :class:`RigRun`."""

    def __init__(self, scenario: Scenario, out_dir: Path, bag_root: Path,
                 status_period: float = 1.0, echo=print, monitor=None,
                 monitor_period: float = 5.0, foxglove: tuple[str, int] | None = None):
        self.sc = scenario
        self.foxglove = foxglove            # (address, port) of a rotor_foxglove, or None
        stamp = datetime.now(timezone.utc).strftime("%Y%m%dT%H%M%SZ")
        self.run_info = RigRun(scenario, bag_root / f"{scenario.name}_{stamp}",
                               out_dir / f"{scenario.name}_{stamp}")
        self.status_period = status_period
        self.echo = echo
        self.procs: dict[str, subprocess.Popen] = {}
        self.monitor = monitor              # called as monitor(supervisor, sim_time) periodically
        self.monitor_period = monitor_period
        self._stop = threading.Event()

    # ---- children ----------------------------------------------------------------
    def _start_children(self) -> None:
        env = _child_env()
        logs = self.run_info.out / "logs"
        logs.mkdir(parents=True, exist_ok=True)
        # recorder + diagnosis (+ the Foxglove relay) subscribe to the probes: simulated
        # time starts when all of them do
        consumers = ["recorder", "diagnosis"] + (["foxglove"] if self.foxglove else [])
        sim_params = {"speed": float(self.sc.speed), "wait_for_subscribers": len(consumers)}
        sim_params.update({ros_name(k): v for k, v in self.sc.params.items()})
        sim_params.update(self.sc.sim)
        args = {
            "recorder": ["-p", f"output:={self.run_info.bag}"],
            "diagnosis": [],
            "sim": _ros_args(sim_params),
        }
        if self.foxglove:
            args["foxglove"] = _ros_args({"address": self.foxglove[0], "port": self.foxglove[1]})
        for key in consumers + ["sim"]:   # consumers first: nothing is missed
            cmd = [sys.executable, "-m", NODES[key], "--ros-args", *args[key]]
            log = open(logs / f"{key}.log", "w")
            self.procs[key] = subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT,
                                               env=env, start_new_session=True)

    def _stop_children(self) -> None:
        for key in STOP_ORDER:
            p = self.procs.get(key)
            if p is None or p.poll() is not None:
                continue
            p.send_signal(signal.SIGINT)
            try:
                p.wait(timeout=15)
            except subprocess.TimeoutExpired:
                p.terminate()
                try:
                    p.wait(timeout=5)
                except subprocess.TimeoutExpired:
                    p.kill()
                    p.wait()
        self.run_info.returncodes = {k: p.returncode for k, p in self.procs.items()}

    def _dead_child(self) -> str | None:
        for key, p in self.procs.items():
            if p.poll() is not None:
                return key
        return None

    # ---- the ROS side -----------------------------------------------------------
    def run(self) -> RigRun:
        """Start the nodes, drive the scenario to its end (or a signal, or a child's
        exit), stop the nodes; the run's record."""
        import rclpy
        from rcl_interfaces.srv import SetParameters
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.signals import SignalHandlerOptions

        self.run_info.out.mkdir(parents=True, exist_ok=True)
        env = _child_env()
        os.environ["ROS_DOMAIN_ID"] = env["ROS_DOMAIN_ID"]
        os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = env["ROS_AUTOMATIC_DISCOVERY_RANGE"]
        wall0 = time.monotonic()
        rclpy.init(signal_handler_options=SignalHandlerOptions.NO)
        node = rclpy.create_node("rotor_rig")
        state = {"t": 0.0, "speed": float("nan"), "status": {}}
        self._subscribe(node, state)
        client = node.create_client(SetParameters, "/rotor_sim/set_parameters")
        executor = SingleThreadedExecutor()
        executor.add_node(node)
        previous = signal.signal(signal.SIGINT, lambda *_: self._stop.set())
        signal.signal(signal.SIGTERM, lambda *_: self._stop.set())
        try:
            self._start_children()
            self.echo(f"rig: scenario '{self.sc.name}' ({self.sc.duration:g} s): "
                      f"{self.sc.description}")
            self.echo(f"rig: bag -> {self.run_info.bag}; logs -> {self.run_info.out / 'logs'}")
            self._supervise(executor, client, state)
            self.run_info.interrupted = self._stop.is_set()
        finally:
            signal.signal(signal.SIGINT, previous)
            self.echo("rig: stopping nodes (simulator, diagnosis, then recorder)")
            self._stop_children()
            self.run_info.sim_time_s = state["t"]
            executor.shutdown()
            node.destroy_node()
            rclpy.shutdown()
            self.run_info.wall_s = time.monotonic() - wall0
        return self.run_info

    def _subscribe(self, node, state: dict) -> None:
        """Simulated time, speed and the diagnosis statuses into ``state``."""
        from rotor_rub_sim.nodes.qos import qos_profile
        from rotor_rub_sim.wire.cdr import NS_PER_S
        from rotor_rub_sim.wire.contract import load_contract
        from rotor_rub_sim.wire.messages import decode, time_to_ns
        from rotor_rub_sim.wire.recording import message_class

        def on_clock(data):
            state["t"] = time_to_ns(decode("clock", data).clock) / NS_PER_S

        def on_speed(data):
            state["speed"] = float(decode("speed", data).velocity[0])

        def on_diag(data):
            for st in decode("diagnostics", data).status:
                self._on_status(st, state)

        topics = load_contract().topics
        for key, callback in (("clock", on_clock), ("speed", on_speed),
                              ("diagnostics", on_diag)):
            node.create_subscription(message_class(topics[key].type), topics[key].name,
                                     callback, qos_profile(topics[key]), raw=True)

    def _on_status(self, st, state: dict) -> None:
        """One DiagnosticStatus: kept per node; a diagnosis level or message change is a
        transition (recorded and echoed)."""
        values = {kv.key: kv.value for kv in st.values}
        self.run_info.node_status[st.name] = values
        if _short(st.name) not in DISC_STATUSES:   # the diagnosis's per-disc ones
            return
        key = st.name
        if "latency_ms" in values:
            try:
                self.run_info.diagnosis_latency_ms.append(float(values["latency_ms"]))
            except ValueError:
                pass
        level = _level_name(st.level)
        line = (level, st.message)
        if state["status"].get(key) != line:
            state["status"][key] = line
            self.run_info.transitions.append((state["t"], key, level, st.message))
            self.echo(f"[t={state['t']:6.2f} s] {_short(key)}: {level} {st.message}")

    def _supervise(self, executor, client, state: dict) -> None:
        """Spin until the scenario's end, a signal or a child's exit; apply each event
        when simulated time reaches it; echo a status line every status_period."""
        pending = list(self.sc.events)
        last_status = last_monitor = 0.0
        while not self._stop.is_set():
            executor.spin_once(timeout_sec=0.05)
            dead = self._dead_child()
            if dead:
                self.echo(f"rig: {dead} exited (code {self.procs[dead].returncode}); "
                          f"stopping; see {self.run_info.out / 'logs' / (dead + '.log')}")
                return
            while pending and state["t"] >= pending[0].at and client.service_is_ready():
                self._apply(client, pending.pop(0), state["t"])
            if state["t"] >= self.sc.duration:
                return
            now = time.monotonic()
            if self.monitor and now - last_monitor >= self.monitor_period:
                last_monitor = now
                self.monitor(self, state["t"])
            if now - last_status >= self.status_period and state["t"] > 0:
                last_status = now
                self.echo(self._status_line(state))

    def _status_line(self, state) -> str:
        parts = [f"t={state['t']:6.2f} s  speed {state['speed']:6.1f} rad/s"]
        for key, (level, message) in sorted(state["status"].items()):
            parts.append(f"{_short(key)}: {level} {message}")
        return " | ".join(parts)

    def _apply(self, client, ev, t_now) -> None:
        from rcl_interfaces.srv import SetParameters
        from rclpy.parameter import Parameter
        params = []
        if ev.ramp is not None:
            params.append(Parameter("speed_ramp_rate", value=float(ev.ramp)))
        if ev.speed is not None:
            params.append(Parameter("speed", value=float(ev.speed)))
        for path, value in ev.set.items():
            v = float(value) if isinstance(value, int) and not isinstance(value, bool) else value
            params.append(Parameter(ros_name(path), value=v))
        req = SetParameters.Request(parameters=[p.to_parameter_msg() for p in params])
        client.call_async(req)
        what = ", ".join(f"{p.name}={p.value}" for p in params)
        self.run_info.events_applied.append((t_now, what))
        self.echo(f"[t={t_now:6.2f} s] rig: set {what}")


def _level_name(level) -> str:
    """OK / WARN / ERROR / STALE of a DiagnosticStatus level (a byte or an int)."""
    from rotor_rub_sim.wire.messages import DIAGNOSTIC_LEVELS
    value = int.from_bytes(bytes(level), "little") if isinstance(level, (bytes, bytearray)) \
        else int(level)
    return next((name for name, v in DIAGNOSTIC_LEVELS.items() if v == value), "?")


def _short(name: str) -> str:
    return name.split(":")[-1].strip()


def summary_table(run: RigRun, analysis: dict | None) -> str:
    """Markdown summary of a rig run and of the analysis of its bag."""
    lines = [f"## Rig run '{run.scenario.name}'", "", run.scenario.description, "",
             f"- simulated {run.sim_time_s:.1f} s in {run.wall_s:.1f} s wall"
             f"{' (interrupted)' if run.interrupted else ''}",
             f"- bag: `{run.bag}`", f"- figures, logs and this summary: `{run.out}`", ""]
    if run.events_applied:
        lines += ["| t (s) | scenario event |", "|---|---|"]
        lines += [f"| {t:.2f} | {w} |" for t, w in run.events_applied] + [""]
    if run.transitions:
        lines += ["| t (s) | disc | live diagnosis |", "|---|---|---|"]
        lines += [f"| {t:.2f} | {_short(k)} | {lvl} {m} |" for t, k, lvl, m in run.transitions]
        lines += [""]
    if analysis:
        sp = analysis.get("speed", {})
        lines += [f"Bag analysis (`rotor-rub-sim analyze`): {analysis.get('duration_s', 0):.2f} s, "
                  f"speed {sp.get('min', float('nan')):.1f}-{sp.get('max', float('nan')):.1f} rad/s", ""]
        if sp.get("steady", True):      # over a speed change the segments table says it
            lines += ["| disc | motion | confidence | 1X y (um) | orbit y p-p (um) |",
                      "|---|---|---|---|---|"]
        for disc, d in analysis.get("discs", {}).items() if sp.get("steady", True) else ():
            m = d.get("motion", {})
            lines.append(f"| {disc} | {m.get('label', '?')} | {m.get('confidence', 0):.2f} | "
                         f"{d.get('one_x', {}).get('amplitude_y_um', float('nan')):.2f} | "
                         f"{d.get('orbit', {}).get('y_pp_um', float('nan')):.2f} |")
        lines += ([""] if sp.get("steady", True) else ["Over the whole record:", ""]) + [
                  "| convex point | disc | peak normal force (N) | in contact | impacts |",
                  "|---|---|---|---|---|"]
        for c in analysis.get("contacts", []):
            lines.append(f"| {c['point']} | {c['disc']} | {c['peak_normal_N'] + 0.0:.2f} | "
                         f"{100 * c['contact_fraction']:.1f} % | {c['impacts']} |")
        lines.append("")
        if analysis.get("segments"):
            from rotor_rub_sim.bag.segments import segments_markdown
            lines += ["Segments of the bag (motion class on holds; on ramps the 1X peak):", "",
                      segments_markdown(analysis["segments"]), ""]
    return "\n".join(lines)
