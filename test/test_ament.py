"""The ament side: colcon builds the package and installs the node executables where
`ros2 run` finds them; package.xml declares every dependency the code imports."""
import ast
import os
import shutil
import subprocess
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
NODES = ("rotor_sim", "rotor_diagnosis", "rotor_recorder", "rotor_replay")

# import name -> the rosdep key package.xml must carry
ROSDEP = {"numpy": "python3-numpy", "scipy": "python3-scipy", "yaml": "python3-yaml",
          "matplotlib": "python3-matplotlib", "numba": "python3-numba",
          "mcap": "python3-mcap", "mcap_ros2": "python3-mcap", "rosbags": "python3-rosbags",
          "tqdm": "python3-tqdm", "dask": "python3-dask", "distributed": "python3-distributed",
          "psutil": "python3-psutil", "pyarrow": "python3-pyarrow"}
ROS_PACKAGES = {"rclpy", "ament_index_python", "builtin_interfaces", "std_msgs", "sensor_msgs",
                "geometry_msgs", "diagnostic_msgs", "rosgraph_msgs", "rcl_interfaces"}


def _imports():
    names = set()
    for path in (ROOT / "rotor_rub_sim").rglob("*.py"):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Import):
                names |= {a.name.split(".")[0] for a in node.names}
            elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                names.add(node.module.split(".")[0])
    return names


def test_package_xml_declares_every_import():
    """Every third-party or ROS import of the package is an exec_depend of package.xml."""
    root = ET.parse(ROOT / "package.xml").getroot()
    assert root.get("format") == "3"
    deps = {e.text for e in root if e.tag in ("exec_depend", "depend")}
    stdlib = set(sys.stdlib_module_names) | {"rotor_rub_sim"}
    missing = []
    for name in sorted(_imports() - stdlib):
        key = ROSDEP.get(name, name if name in ROS_PACKAGES or name.endswith("_msgs")
                         or name.endswith("_srvs") else None)
        if key is None:
            missing.append(f"{name} (no rosdep key known: add it to ROSDEP and package.xml)")
        elif key not in deps:
            missing.append(f"{name} -> {key}")
    assert not missing, missing


@pytest.fixture(scope="module")
def colcon_install(tmp_path_factory):
    colcon = shutil.which("colcon") or str(Path(sys.executable).parent / "colcon")
    if not Path(colcon).exists():
        pytest.fail("colcon not installed (requirements.txt pins colcon-common-extensions)")
    ws = tmp_path_factory.mktemp("ws")
    src = ws / "src" / "rotor_rub_sim"
    src.mkdir(parents=True)
    for name in ("package.xml", "setup.py", "setup.cfg", "resource", "rotor_rub_sim",
                 "msg_configs"):
        p = ROOT / name
        (shutil.copytree if p.is_dir() else shutil.copy)(
            p, src / name, **({"ignore": shutil.ignore_patterns("__pycache__")} if p.is_dir() else {}))
    env = dict(os.environ, PATH=f"{Path(sys.executable).parent}:{os.environ.get('PATH', '')}")
    proc = subprocess.run([colcon, "build", "--packages-select", "rotor_rub_sim"], cwd=ws,
                          env=env, capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    return ws / "install" / "rotor_rub_sim"


def test_colcon_installs_node_executables(colcon_install):
    """`colcon build` puts every node under lib/rotor_rub_sim (what `ros2 run` looks in)."""
    lib = colcon_install / "lib" / "rotor_rub_sim"
    for node in NODES + ("rotor-rub-sim",):
        assert (lib / node).exists() and os.access(lib / node, os.X_OK), node
    share = colcon_install / "share"
    assert (share / "ament_index" / "resource_index" / "packages" / "rotor_rub_sim").exists()
    assert (share / "rotor_rub_sim" / "package.xml").exists()
    assert (share / "rotor_rub_sim" / "msg_configs" / "topics.yaml").exists()
    assert (share / "rotor_rub_sim" / "msg_configs" / "scenarios" / "run_up.yaml").exists()


def test_installed_cli_runs_from_the_install_tree(colcon_install):
    """The installed console script runs, importing the installed package and finding the
    contract through the ament index."""
    site = next(colcon_install.glob("lib/python3*/site-packages"))
    env = dict(os.environ, PYTHONPATH=str(site),
               AMENT_PREFIX_PATH=f"{colcon_install}:{os.environ.get('AMENT_PREFIX_PATH', '')}")
    code = ("import rotor_rub_sim, rotor_rub_sim.wire.contract as c; "
            "print(rotor_rub_sim.__file__); print(c.contract_path())")
    proc = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True,
                          cwd=colcon_install, timeout=120)
    assert proc.returncode == 0, proc.stderr
    mod, contract = proc.stdout.split()
    assert mod.startswith(str(site))
    assert contract.startswith(str(colcon_install / "share"))
    proc = subprocess.run([str(colcon_install / "lib" / "rotor_rub_sim" / "rotor-rub-sim"),
                           "modes", "--speeds", "0", "--json"], env=env, capture_output=True,
                          text=True, timeout=120, cwd=colcon_install)
    assert proc.returncode == 0, proc.stderr
    assert '"frequency"' in proc.stdout
