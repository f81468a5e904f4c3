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
                                    "replay_node", "foxglove_node"])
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


# --------------------------------------------------------------------------- SROS2 policy
# sros2 is not installable here (no PyPI wheel), so the shipped policy is checked for
# what sros2 needs: well-formed, format 0.2.0, one enclave per node, and for what the
# policy is for: every contract topic named, /rotor/* published only by its producers,
# parameters settable only from the operator enclave.

def _policy():
    import xml.etree.ElementTree as ET
    return ET.parse(REPO / "msg_configs" / "sros2" / "policy.xml").getroot()


def _grants(root):
    out = {}
    for enclave in root.iter("enclave"):
        g = {"publish": set(), "subscribe": set(), "reply": set(), "request": set()}
        for block in enclave.iter():
            for mode in g:
                if block.get(mode) == "ALLOW":
                    g[mode] |= {"/" + e.text for e in block}
        out[enclave.get("path").rsplit("/", 1)[1]] = g
    return out


def test_shipped_policy_is_generated_from_the_contract():
    r = subprocess.run([sys.executable, str(REPO / "scripts" / "make_sros2_policy.py"),
                        "--check"], capture_output=True, text=True, timeout=60)
    assert r.returncode == 0, r.stdout + r.stderr


def test_policy_names_every_topic_and_restricts_publishers_and_parameters():
    from rotor_rub_sim.wire.contract import load_contract
    contract = load_contract()
    root = _policy()
    assert root.tag == "policy" and root.get("version") == "0.2.0"
    grants = _grants(root)
    assert set(grants) == {"rotor_sim", "rotor_diagnosis", "rotor_recorder", "rotor_replay",
                           "rotor_foxglove", "operator"}
    named = set().union(*(g["publish"] | g["subscribe"] for g in grants.values()))
    assert {t.name for t in contract} <= named
    sim_keys = set(contract.record_default) | ({"tf_static"} & {t.key for t in contract})
    producers = {"rotor_sim": sim_keys,
                 "rotor_diagnosis": {"diagnostics", "spectrum_compressor", "spectrum_turbine",
                                     "poincare_compressor", "poincare_turbine"},
                 "rotor_replay": {t.key for t in contract}}
    for t in contract:
        allowed = {e for e, g in grants.items() if t.name in g["publish"]}
        assert allowed == {e for e, keys in producers.items() if t.key in keys}, t.name
    for enclave, g in grants.items():
        setters = {s for s in g["request"] if s.endswith(("/set_parameters",
                                                          "/set_parameters_atomically"))}
        assert bool(setters) == (enclave == "operator"), enclave
        assert not any(s.startswith("/rotor") for s in g["publish"]) or enclave in producers
    assert {"/rotor_sim/set_parameters", "/rotor_diagnosis/set_parameters"} <= \
        grants["operator"]["request"]
