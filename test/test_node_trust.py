"""Trust on the DDS graph (issue 15 item 4): nodes started directly use
ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST unless the user set a range (each node's main()
is run up to rclpy.init); a rotor_params_file that is not a parameter file is rejected
quoting a short excerpt, not the whole file."""
import os
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
PROBE = """
import os, sys, rclpy
from importlib import import_module
def fake_init(*a, **k):
    print("RANGE=" + os.environ.get("ROS_AUTOMATIC_DISCOVERY_RANGE", "<unset>"), flush=True)
    os._exit(0)
rclpy.init = fake_init
import_module("rotor_rub_sim.nodes." + sys.argv[1]).main([])
"""


@pytest.mark.parametrize("module", ["sim_node", "diagnosis_node", "recorder_node",
                                    "replay_node"])
@pytest.mark.parametrize("preset", [None, "SUBNET"])
def test_default_discovery_range_is_localhost_unless_set(module, preset):
    env = {k: v for k, v in os.environ.items() if k != "ROS_AUTOMATIC_DISCOVERY_RANGE"}
    env["PYTHONPATH"] = str(REPO)
    if preset:
        env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = preset
    r = subprocess.run([sys.executable, "-c", PROBE, module], capture_output=True, text=True,
                       env=env, timeout=60)
    assert f"RANGE={preset or 'LOCALHOST'}" in r.stdout, r.stdout + r.stderr


def test_rotor_params_file_error_quotes_a_short_excerpt():
    from rotor_rub_sim.nodes.diagnosis_node import _rotor_compliance
    secret = Path("/etc/passwd").read_text()
    with pytest.raises(ValueError) as info:
        _rotor_compliance("/etc/passwd")
    text = str(info.value)
    assert "rotor_params_file" in text and len(text) < 300 and secret not in text
    assert secret.splitlines()[2] not in text  # an 80-character excerpt at most
