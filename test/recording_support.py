"""Shared helpers of the recording tests (test_recorder, test_replay, test_analyze).

DDS isolation: one ROS_DOMAIN_ID per test run, derived from the pytest pid
(1..200), and ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST, set in os.environ at
import (before any rclpy.init) and passed to every subprocess; in-process
nodes use their own rclpy Context initialised with that domain id.
"""
from __future__ import annotations

import os
import re
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
if str(REPO) not in sys.path:
    sys.path.insert(0, str(REPO))

DOMAIN_ID = 1 + os.getpid() % 200
os.environ["ROS_DOMAIN_ID"] = str(DOMAIN_ID)
os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
REFERENCE = REPO / "bags" / "reference"


def ros_env() -> dict:
    env = dict(os.environ)
    env["ROS_DOMAIN_ID"] = str(DOMAIN_ID)
    env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    env["PYTHONUNBUFFERED"] = "1"
    return env


def node_command(module: str, **params) -> list[str]:
    """``python -m rotor_rub_sim.nodes.<module> --ros-args -p k:=v ...``."""
    cmd = [sys.executable, "-m", f"rotor_rub_sim.nodes.{module}", "--ros-args"]
    for key, value in params.items():
        if isinstance(value, bool):
            value = "true" if value else "false"
        elif isinstance(value, (list, tuple)):
            value = "[" + ", ".join(f"'{v}'" if isinstance(v, str) else str(v)
                                    for v in value) + "]"
        cmd += ["-p", f"{key}:={value}"]
    return cmd


class NodeProcess:
    """A node in a subprocess; output collected by a reader thread."""

    def __init__(self, module: str, **params):
        self.proc = subprocess.Popen(node_command(module, **params), env=ros_env(),
                                     stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
        self.lines: list[str] = []
        self._reader = threading.Thread(target=self._read, daemon=True)
        self._reader.start()

    def _read(self) -> None:
        for line in self.proc.stdout:
            self.lines.append(line)

    @property
    def output(self) -> str:
        return "".join(self.lines)

    def wait_for(self, text: str, timeout: float = 20.0) -> None:
        deadline = time.monotonic() + timeout
        while text not in self.output:
            if self.proc.poll() is not None or time.monotonic() > deadline:
                raise AssertionError(f"{text!r} not seen; output:\n{self.output}")
            time.sleep(0.02)

    def signal(self, sig=signal.SIGINT, timeout: float = 20.0) -> int:
        self.proc.send_signal(sig)
        return self.wait(timeout)

    def wait(self, timeout: float = 20.0) -> int:
        rc = self.proc.wait(timeout)
        self._reader.join(timeout=2.0)
        return rc

    def kill(self) -> None:
        if self.proc.poll() is None:
            self.proc.kill()
            self.proc.wait(5)


class RosSession:
    """An rclpy Context of its own on the test domain and one node.

    Publishing needs no executor; subscribers call :meth:`spin_in_background` once
    their subscriptions exist (no entities are created while the executor waits).
    """

    def __init__(self, name: str):
        import rclpy
        from rclpy.executors import SingleThreadedExecutor
        self.rclpy = rclpy
        self.context = rclpy.Context()
        rclpy.init(context=self.context, domain_id=DOMAIN_ID)
        self.node = rclpy.create_node(name, context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self._stop = threading.Event()
        self._thread = None

    def spin_in_background(self) -> None:
        self._thread = threading.Thread(target=self._spin, daemon=True)
        self._thread.start()

    def _spin(self) -> None:
        while not self._stop.is_set() and self.context.ok():
            self.executor.spin_once(timeout_sec=0.05)

    def close(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=5.0)
        self.executor.shutdown(timeout_sec=2.0)
        self.node.destroy_node()
        self.rclpy.try_shutdown(context=self.context)


def contract_publishers(node, keys):
    """{key: publisher} with the contract's names, types and QoS."""
    from rotor_rub_sim.wire.contract import load_contract
    from rotor_rub_sim.nodes.qos import qos_profile
    from rotor_rub_sim.wire.recording import message_class
    c = load_contract()
    return {k: node.create_publisher(message_class(c[k].type), c[k].name, qos_profile(c[k]))
            for k in keys}


def wait_matched(publishers, timeout: float = 15.0, settle: float = 0.5) -> None:
    """Until every publisher sees a subscriber, then ``settle`` s for the reverse match."""
    deadline = time.monotonic() + timeout
    while any(p.get_subscription_count() == 0 for p in publishers):
        if time.monotonic() > deadline:
            raise AssertionError("subscriber never matched")
        time.sleep(0.02)
    time.sleep(settle)


def simulated_blocks(speed: float = 550.0, n_blocks: int = 100, block: int = 100,
                     settle_blocks: int = 0, sample_rate: float = 10_000.0):
    """(blocks, disc_z): consecutive ``block``-sample SampleBlocks as the node makes them."""
    from rotor_rub_sim.core.params import default_params
    from rotor_rub_sim.core.simulator import Simulator
    from rotor_rub_sim.bag.direct import disc_positions
    sim = Simulator(default_params(), speed, sample_rate)
    if settle_blocks:
        sim.advance(settle_blocks * block, record=False)
    return [sim.advance(block) for _ in range(n_blocks)], disc_positions(sim.model)


def frame_messages(blocks, disc_z, sample_rate: float = 10_000.0):
    """[[(key, stamp_ns, bytes), ...] per block] from a fresh FrameBuilder (no noise)."""
    from rotor_rub_sim.wire.frames import FrameBuilder
    fb = FrameBuilder(sample_rate, disc_z)
    return [fb.messages(b) for b in blocks]


def wait_recorded(rec: "NodeProcess", sim: "NodeProcess", more_than: int,
                  timeout: float) -> None:
    """Wait until the recorder's status line reports more than ``more_than`` messages."""
    deadline = time.monotonic() + timeout
    while not any(int(n) > more_than for n in re.findall(r"\]: (\d+) messages", rec.output)):
        assert time.monotonic() < deadline, rec.output + sim.output
        time.sleep(0.1)


def stop_sim_then_recorder(sim: "NodeProcess", rec: "NodeProcess") -> None:
    """SIGINT the simulator, let its last messages arrive, then SIGINT the recorder,
    which must exit 0 (bag closed)."""
    sim.signal(signal.SIGINT)
    time.sleep(0.3)
    assert rec.signal(signal.SIGINT) == 0, rec.output
