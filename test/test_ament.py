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
import yaml

ROOT = Path(__file__).resolve().parents[1]
NODES = ("rotor_sim", "rotor_diagnosis", "rotor_recorder", "rotor_replay", "rotor_foxglove")

ROSDEP_COPY = ROOT / "test" / "data" / "rosdep_jazzy.yaml"   # scripts/extract_rosdep_entries.py
DEP_TAGS = ("depend", "exec_depend", "build_depend", "buildtool_depend", "test_depend")

# import name -> the Debian / PyPI names that provide it (a fact about the distributions;
# which rosdep key installs one of them is read from rosdistro's rules, not from here)
PROVIDERS = {"numpy": {"python3-numpy", "numpy"}, "scipy": {"python3-scipy", "scipy"},
             "yaml": {"python3-yaml", "pyyaml"}, "matplotlib": {"python3-matplotlib"},
             "numba": {"python3-numba", "numba"}, "psutil": {"python3-psutil", "psutil"},
             "tqdm": {"python3-tqdm", "tqdm"}, "rosbags": {"rosbags"},
             # mcap-ros2-support requires mcap (its wheel metadata): one key brings both
             "mcap": {"mcap", "mcap-ros2-support"}, "mcap_ros2": {"mcap-ros2-support"}}
# no rosdep key exists (test/data/rosdep_jazzy.yaml: absent); allowed only as imports inside
# a function, so that everything else works without them (pip install -r requirements.txt)
PIP_ONLY = {"dask", "distributed", "foxglove", "pyarrow", "cma"}


def _imports() -> dict[str, bool]:
    """{top-level import name: imported at module level somewhere} over the package."""
    names: dict[str, bool] = {}

    def visit(node, in_function: bool) -> None:
        for child in ast.iter_child_nodes(node):
            inner = in_function or isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef))
            found = []
            if isinstance(child, ast.Import):
                found = [a.name.split(".")[0] for a in child.names]
            elif isinstance(child, ast.ImportFrom) and child.level == 0 and child.module:
                found = [child.module.split(".")[0]]
            for name in found:
                names[name] = names.get(name, False) or not in_function
            visit(child, inner)

    for path in (ROOT / "rotor_rub_sim").rglob("*.py"):
        visit(ast.parse(path.read_text()), False)
    return names


def _package_xml_deps() -> set[str]:
    root = ET.parse(ROOT / "package.xml").getroot()
    assert root.get("format") == "3"
    return {e.text.strip() for e in root if e.tag in DEP_TAGS}


def _noble_names(ubuntu_rule) -> set[str]:
    """What rosdep installs on ubuntu:noble for a key's Ubuntu rule (apt or pip names)."""
    if isinstance(ubuntu_rule, list):
        return set(ubuntu_rule)
    if isinstance(ubuntu_rule, dict):
        if "pip" in ubuntu_rule:
            return set(ubuntu_rule["pip"]["packages"])
        if "apt" in ubuntu_rule:
            return set(ubuntu_rule["apt"]["packages"])
        for release in ("noble", "*"):
            if release in ubuntu_rule:
                return _noble_names(ubuntu_rule[release])
    return set()


@pytest.fixture(scope="module")
def rosdistro():
    return yaml.safe_load(ROSDEP_COPY.read_text())


def test_every_package_xml_key_exists_in_rosdistro(rosdistro):
    """`rosdep install --from-paths src` on Jazzy / ubuntu:noble resolves every key: each
    is a rosdep key with a noble rule, or a ROS package released in Jazzy (checked
    against the checked-in copy of rosdistro's entries)."""
    deps = _package_xml_deps()
    known = set(rosdistro["rosdep"]) | set(rosdistro["jazzy_packages"]) | set(rosdistro["absent"])
    assert deps <= known, (f"{sorted(deps - known)} not in {ROSDEP_COPY.name}: re-run "
                           "scripts/extract_rosdep_entries.py")
    assert not deps & set(rosdistro["absent"]), f"no such rosdep key: {deps & set(rosdistro['absent'])}"
    unresolved = [k for k in deps if k in rosdistro["rosdep"]
                  and not _noble_names(rosdistro["rosdep"][k]["ubuntu"])]
    assert not unresolved, f"no ubuntu:noble rule: {unresolved}"


def test_package_xml_declares_every_import(rosdistro):
    """Every third-party import of the package is installed by a declared key (by its
    rosdep rule), is a declared Jazzy ROS package, or is a lazily imported pip-only one."""
    deps = _package_xml_deps()
    installs = set()
    for key in deps & set(rosdistro["rosdep"]):
        installs |= _noble_names(rosdistro["rosdep"][key]["ubuntu"])
    stdlib = set(sys.stdlib_module_names) | {"rotor_rub_sim"}
    problems = []
    for name, top_level in sorted(_imports().items()):
        if name in stdlib:
            continue
        if name in PIP_ONLY:
            if top_level:
                problems.append(f"{name}: no rosdep key, so import it inside the function "
                                "that needs it")
        elif name in rosdistro["jazzy_packages"]:
            if name not in deps:
                problems.append(f"{name}: ROS package not declared")
        elif name in PROVIDERS:
            if not PROVIDERS[name] & installs:
                problems.append(f"{name}: no declared key installs one of {PROVIDERS[name]}")
        else:
            problems.append(f"{name}: unknown import (add it to PROVIDERS or PIP_ONLY, "
                            "its key to package.xml, and re-run the extraction script)")
    assert not problems, problems


def test_pip_only_imports_are_in_requirements():
    text = (ROOT / "requirements.txt").read_text().lower()
    for dist in ("dask", "distributed", "foxglove-sdk", "pyarrow"):
        assert f"\n{dist}==" in text, dist


def test_maintainer_and_license_agree_with_setup_py():
    root = ET.parse(ROOT / "package.xml").getroot()
    maintainer = root.find("maintainer")
    setup = (ROOT / "setup.py").read_text()
    assert f'maintainer_email="{maintainer.get("email")}"' in setup
    assert f'maintainer="{maintainer.text}"' in setup
    assert "example" not in maintainer.get("email")
    assert root.find("license").text == "Apache-2.0" and 'license="Apache-2.0"' in setup
    assert "Apache License" in (ROOT / "LICENSE").read_text()[:200]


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
    assert (share / "rotor_rub_sim" / "launch" / "rig.launch.py").exists()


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
