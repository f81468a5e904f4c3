"""Issue 15 item 2: no parameter value kills or freezes ``rotor_sim``.

Every bad value of the issue (``inf`` speed, ramp rate, rate_factor, probe noise;
``nan``; speed 1e6), at start (``-p name:=value``: one line, exit 2) and at run time
(a failed SetParametersResult with the reason; the node keeps simulating). And the
pacing thread's death is never silent: status ERROR, the process exits 1.
"""
from __future__ import annotations

import math
import os
import subprocess
import sys
import time

import pytest

rclpy = pytest.importorskip("rclpy")
from rclpy.parameter import Parameter  # noqa: E402

from rotor_rub_sim.core.params import MAX_SPEED  # noqa: E402
from rotor_rub_sim.nodes import sim_node  # noqa: E402
from rotor_rub_sim.wire import messages as msgs  # noqa: E402

BAD_VALUES = [("speed", math.inf), ("speed", math.nan), ("speed", 1e6),
              ("speed", -1.0), ("speed_ramp_rate", math.inf), ("rate_factor", math.inf),
              ("rate_factor", math.nan), ("probe_noise_std", math.inf),
              ("probe_noise_std", 1.0), ("contact.restitution", math.nan),
              ("supports.support1.stiffness", math.inf)]
DOMAIN = 1 + (os.getpid() + 17) % 200


def _rcl(value: float) -> str:
    """A float as rcl's -p parser (YAML) reads it."""
    if math.isnan(value):
        return ".nan"
    if math.isinf(value):
        return ".inf" if value > 0 else "-.inf"
    return repr(float(value))


def test_every_numeric_node_parameter_has_a_finite_range():
    for spec in sim_node.NODE_PARAMETERS:
        if spec.numeric:
            assert spec.low is not None and spec.high is not None, spec.path
            assert math.isfinite(spec.low) and math.isfinite(spec.high), spec.path
    assert dict((s.path, s.high) for s in sim_node.NODE_PARAMETERS)["speed"] == MAX_SPEED


@pytest.mark.parametrize("name,value", [("speed", math.inf), ("rate_factor", math.nan),
                                        ("speed", 1e6)])
def test_bad_start_value_is_one_line_and_exit_2(name, value):
    env = dict(os.environ, ROS_DOMAIN_ID=str(DOMAIN), ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
    proc = subprocess.run([sys.executable, "-m", "rotor_rub_sim.nodes.sim_node", "--ros-args",
                           "-p", f"{name}:={_rcl(value)}"], env=env, capture_output=True,
                          text=True, timeout=60)
    out = (proc.stdout + proc.stderr).strip()
    assert proc.returncode == 2, out
    assert len(out.splitlines()) == 1 and "Traceback" not in out, out
    assert f"bad parameter: {name} = " in out
    assert ("must be finite" if not math.isfinite(value) else "must be in [0, 2000]") in out


@pytest.fixture()
def context():
    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=DOMAIN)
    yield ctx
    ctx.try_shutdown()


@pytest.mark.parametrize("name,value", BAD_VALUES)
def test_bad_start_value_is_refused_in_process(context, name, value):
    with pytest.raises(ValueError, match=name.replace(".", r"\.")):
        sim_node.SimNode(context=context, parameter_overrides=[Parameter(name, value=value)])


def test_bad_runtime_values_are_refused_and_the_node_keeps_running(context):
    node = sim_node.SimNode(context=context)
    try:
        start = node._sim.sample_index
        for name, value in BAD_VALUES:
            before = node.get_parameter(name).value
            result = node.set_parameters([Parameter(name, value=value)])[0]
            assert not result.successful, (name, value)
            assert name in result.reason and "\n" not in result.reason, result.reason
            assert node.get_parameter(name).value == before
        deadline = time.monotonic() + 10
        while node._sim.sample_index < start + 2000 and time.monotonic() < deadline:
            time.sleep(0.05)
        assert node._pacing.is_alive() and node.failure is None
        assert node._sim.sample_index >= start + 2000, "the node stopped simulating"
        assert context.ok()
    finally:
        node.destroy_node()


class _Recorder:
    """Stands in for the /diagnostics publisher: keeps what was published."""

    def __init__(self):
        self.sent = []

    def publish(self, data):
        self.sent.append(data)


def test_pacing_thread_death_gives_an_error_status_and_ends_spinning(context, monkeypatch):
    def broken_tick(self):
        time.sleep(0.5)          # the test swaps the publisher in first
        raise RuntimeError("injected tick failure")
    monkeypatch.setattr(sim_node.SimNode, "_tick", broken_tick)
    node = sim_node.SimNode(context=context)
    diagnostics = node._pubs["diagnostics"] = _Recorder()
    try:
        node._pacing.join(timeout=10)
        assert not node._pacing.is_alive()
        assert node.failure == "pacing thread failed: RuntimeError: injected tick failure"
        status = msgs.decode("diagnostics", diagnostics.sent[-1]).status[0]
        assert status.level == 2 and status.message == node.failure   # ERROR
        assert not context.ok()          # rclpy.spin returns, main() exits 1
    finally:
        node.destroy_node()


def test_pacing_thread_death_exits_1():
    code = ("import sys\n"
            "from rotor_rub_sim.nodes import sim_node\n"
            "def broken(self):\n"
            "    raise RuntimeError('injected tick failure')\n"
            "sim_node.SimNode._tick = broken\n"
            "sys.exit(sim_node.main())\n")
    env = dict(os.environ, ROS_DOMAIN_ID=str(DOMAIN), ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
    proc = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True,
                          timeout=60)
    out = proc.stdout + proc.stderr
    assert proc.returncode == 1, out
    assert "pacing thread failed: RuntimeError: injected tick failure" in out
