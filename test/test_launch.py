"""launch/rig.launch.py under the launch API (what `ros2 launch` runs): arguments, the
rig's nodes from the colcon install, and Ctrl-C. Needs `launch` and `launch_ros`, which
are not on PyPI: skipped where they are not importable (see docs/sim_node.md,
"ros2 launch", for how it was run against the ros2/launch sources)."""
import importlib.util
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

pytest.importorskip("launch.actions", reason="ros2 launch's `launch` package is not importable")
pytest.importorskip("launch_ros", reason="`launch_ros` is not importable")

ROOT = Path(__file__).resolve().parents[1]
LAUNCH_FILE = ROOT / "launch" / "rig.launch.py"
ARGUMENTS = {"params_file", "speed", "rate_factor", "diagnosis", "record", "record_all", "bag",
             "foxglove", "foxglove_port", "foxglove_address", "discovery_range"}

# what `ros2 launch FILE ARGS` does (ros2launch.api.launch_a_launch_file), without ros2cli
RUNNER = """
import sys
import launch
from launch.launch_description_sources import PythonLaunchDescriptionSource
service = launch.LaunchService(argv=sys.argv[2:])
service.include_launch_description(launch.actions.IncludeLaunchDescription(
    PythonLaunchDescriptionSource(sys.argv[1]),
    launch_arguments=[tuple(a.split(':=', 1)) for a in sys.argv[2:]]))
sys.exit(service.run())
"""


def _description():
    spec = importlib.util.spec_from_file_location("rig_launch", LAUNCH_FILE)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module.generate_launch_description()


def test_launch_file_declares_its_arguments():
    names = {a.name for a in _description().get_launch_arguments()}
    assert names == ARGUMENTS


def test_installed_launch_file_runs_the_rig_and_ctrl_c_stops_it_cleanly(colcon_install,
                                                                       tmp_path):
    """ros2 launch rotor_rub_sim rig.launch.py record:=true, then Ctrl-C (SIGINT to the
    process group, as a terminal sends it): every node "finished cleanly", launch exits 0,
    the bag is closed and holds the simulator's messages."""
    from rotor_rub_sim.bag.info import bag_info
    installed = colcon_install / "share" / "rotor_rub_sim" / "launch" / "rig.launch.py"
    assert installed.is_file()
    site = next(colcon_install.glob("lib/python3*/site-packages"))
    env = dict(os.environ, PYTHONUNBUFFERED="1",
               AMENT_PREFIX_PATH=f"{colcon_install}:{os.environ.get('AMENT_PREFIX_PATH', '')}",
               PYTHONPATH=os.pathsep.join([str(site), os.environ.get("PYTHONPATH", "")]))
    bag = tmp_path / "launched"
    log = tmp_path / "launch.log"
    with open(log, "w") as out:
        proc = subprocess.Popen([sys.executable, "-c", RUNNER, str(installed), "record:=true",
                                 f"bag:={bag}"], env=env, stdout=out, stderr=subprocess.STDOUT,
                                cwd=tmp_path, start_new_session=True)
        try:
            deadline = time.monotonic() + 90
            while "starting simulated time" not in log.read_text():
                assert proc.poll() is None and time.monotonic() < deadline, log.read_text()
                time.sleep(0.2)
            time.sleep(3.0)
            os.killpg(proc.pid, signal.SIGINT)          # Ctrl-C in the terminal
            rc = proc.wait(timeout=60)
        finally:
            if proc.poll() is None:
                os.killpg(proc.pid, signal.SIGKILL)
                proc.wait()
    text = log.read_text()
    assert rc == 0, text
    for node in ("rotor_sim", "rotor_diagnosis", "rotor_recorder"):
        assert f"[INFO] [{node}-" in text and "process has finished cleanly" in text, text
    assert text.count("process has finished cleanly") == 3, text
    assert "Traceback" not in text and "process has died" not in text, text
    info = bag_info(bag)
    assert info.topic_counts["/rotor/probes"] > 100
