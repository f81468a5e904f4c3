"""Every console script answers --help without side effects: usage, every ROS parameter
the node declares (with its default), examples; exit 0, nothing written, no node."""
import re
import subprocess
import sys

import pytest

from recording_support import DOMAIN_ID, REFERENCE, REPO, ros_env

RCLPY_PARAMETERS = {"use_sim_time", "start_type_description_service"}  # every rclpy node
NODE_MODULES = {"rotor_sim": "sim_node", "rotor_diagnosis": "diagnosis_node",
                "rotor_recorder": "recorder_node", "rotor_replay": "replay_node",
                "rotor_foxglove": "foxglove_node"}


def _help(module: str, cwd, *extra) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", f"rotor_rub_sim.nodes.{module}", *extra],
                          cwd=cwd, env=dict(ros_env(), PYTHONPATH=str(REPO)),
                          capture_output=True, text=True, timeout=120)


def _declared(module: str, tmp_path) -> dict:
    """{name: value} of the parameters the node really declares (built in-process)."""
    import importlib

    import rclpy
    from rclpy.parameter import Parameter
    mod = importlib.import_module(f"rotor_rub_sim.nodes.{module}")
    cls = {"sim_node": "SimNode", "diagnosis_node": "DiagnosisNode",
           "recorder_node": "RecorderNode", "replay_node": "ReplayNode",
           "foxglove_node": "FoxgloveNode"}[module]
    overrides = {"recorder_node": [Parameter("output", value=str(tmp_path / "bag"))],
                 "replay_node": [Parameter("bag", value=str(REFERENCE / "steady_550"))],
                 "foxglove_node": [Parameter("port", value=0)]}
    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=DOMAIN_ID)
    try:
        node = getattr(mod, cls)(context=ctx, parameter_overrides=overrides.get(module, []))
        try:
            if hasattr(node, "close"):
                node.close()
            return {n: p.value for n, p in node._parameters.items() if n not in RCLPY_PARAMETERS}
        finally:
            node.destroy_node()
    finally:
        ctx.try_shutdown()


@pytest.mark.parametrize("executable", list(NODE_MODULES))
def test_node_help_lists_every_declared_parameter_and_has_no_side_effect(executable, tmp_path):
    module = NODE_MODULES[executable]
    run = tmp_path / "cwd"
    run.mkdir()
    proc = _help(module, run, "--help")
    assert proc.returncode == 0, proc.stderr
    assert list(run.iterdir()) == []                         # no bags/, no log, nothing
    out = proc.stdout
    assert out.startswith(f"usage: {executable}")
    assert "examples:" in out and f"{executable} --ros-args" in out
    listed = dict(re.findall(r"^  (\S+)\s+(.+)$", out.split("ROS parameters")[1]
                             .split("examples:")[0], re.M))
    declared = _declared(module, tmp_path)
    assert set(listed) == set(declared), set(listed) ^ set(declared)
    for name, value in declared.items():
        if name in ("output", "bag", "port"):          # overridden to build the node
            continue
        shown = listed[name].split(" [")[0]
        if isinstance(value, bool):
            assert shown == ("true" if value else "false"), name
        elif isinstance(value, float):
            assert float(shown) == value and "." in shown or "e" in shown, (name, shown)
        elif isinstance(value, int):
            assert int(shown) == value, name
        elif isinstance(value, str):
            assert shown == repr(value), name


def test_help_flag_after_ros_args_is_not_ours(tmp_path):
    """`--ros-args ... --help`-like tokens after --ros-args belong to rcl; only the
    executable's own arguments are looked at."""
    from rotor_rub_sim.nodes.node_help import wants_help
    assert wants_help(["rotor_sim", "--help"]) and wants_help(["rotor_sim", "-h", "--ros-args"])
    assert not wants_help(["rotor_sim", "--ros-args", "-p", "x:=1", "--help"])


@pytest.mark.parametrize("sub", ["", "demo", "record-run", "simulate", "bag"])
def test_cli_help_has_no_side_effect(sub, tmp_path):
    proc = subprocess.run([sys.executable, "-m", "rotor_rub_sim.cli", *sub.split(), "--help"],
                          cwd=tmp_path, env=dict(ros_env(), PYTHONPATH=str(REPO)),
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.startswith("usage:")
    assert list(tmp_path.iterdir()) == []


SCRIPTS = sorted(str(p.relative_to(REPO)) for d in ("scripts", "benchmarks")
                 for p in (REPO / d).glob("*.py"))


def _tree_state() -> dict:
    """mtime and size of every file under the repo's own folders (not .venv or caches, and
    not the calibration search's live state, which a search running beside the tests
    appends to)."""
    out = {}
    for d in ("scripts", "benchmarks", "msg_configs", "bags", "docs", "test/data",
              "rotor_rub_sim/data"):
        for p in (REPO / d).rglob("*"):
            if p.is_file() and "__pycache__" not in p.parts \
                    and "calibration_cmaes" not in p.parts:
                st = p.stat()
                out[str(p)] = (st.st_mtime_ns, st.st_size)
    return out


def test_every_script_answers_help_without_side_effects(tmp_path):
    """scripts/*.py and benchmarks/*.py: --help exits 0 with a usage line, writes nothing
    (neither in the repo nor in the working directory). make_params_file.py once wrote its
    file on --help."""
    assert len(SCRIPTS) >= 15
    before = _tree_state()
    failures = []
    for script in SCRIPTS:
        proc = subprocess.run([sys.executable, str(REPO / script), "--help"], cwd=tmp_path,
                              env=dict(ros_env(), PYTHONPATH=str(REPO)), capture_output=True,
                              text=True, timeout=120)
        if proc.returncode != 0 or not proc.stdout.startswith("usage:"):
            failures.append((script, proc.returncode, proc.stdout[:200], proc.stderr[-300:]))
    assert failures == []
    assert list(tmp_path.iterdir()) == []
    assert _tree_state() == before
