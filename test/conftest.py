"""Shared test set-up: the package from this checkout, DDS traffic isolated per run."""
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

# A private DDS domain for this test run (tests that start nodes may pick their own).
os.environ.setdefault("ROS_DOMAIN_ID", str(1 + os.getpid() % 200))
os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
os.environ.setdefault("MPLBACKEND", "Agg")


@pytest.fixture(scope="session")
def colcon_install(tmp_path_factory):
    """`colcon build` of this checkout in a temporary workspace; its install prefix."""
    colcon = shutil.which("colcon") or str(Path(sys.executable).parent / "colcon")
    if not Path(colcon).exists():
        pytest.fail("colcon not installed (requirements.txt pins colcon-common-extensions)")
    ws = tmp_path_factory.mktemp("ws")
    src = ws / "src" / "rotor_rub_sim"
    src.mkdir(parents=True)
    for name in ("package.xml", "setup.py", "setup.cfg", "resource", "rotor_rub_sim",
                 "msg_configs", "launch", "LICENSE"):
        p = ROOT / name
        (shutil.copytree if p.is_dir() else shutil.copy)(
            p, src / name, **({"ignore": shutil.ignore_patterns("__pycache__")} if p.is_dir() else {}))
    env = dict(os.environ, PATH=f"{Path(sys.executable).parent}:{os.environ.get('PATH', '')}")
    proc = subprocess.run([colcon, "build", "--packages-select", "rotor_rub_sim"], cwd=ws,
                          env=env, capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    return ws / "install" / "rotor_rub_sim"
