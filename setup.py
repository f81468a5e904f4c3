"""ament_python package rotor_rub_sim (also pip-installable without ROS)."""
from glob import glob

from setuptools import find_packages, setup

package_name = "rotor_rub_sim"

setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test", "test.*"]),
    package_data={package_name: ["data/*.yaml", "data/*.csv"]},
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml"]),
        ("share/" + package_name + "/launch", glob("launch/*.launch.py")),
        ("share/" + package_name + "/msg_configs",
         [f for f in glob("msg_configs/*") if not f.endswith(("scenarios", "sros2"))]),
        ("share/" + package_name + "/msg_configs/scenarios", glob("msg_configs/scenarios/*.yaml")),
        ("share/" + package_name + "/msg_configs/sros2", glob("msg_configs/sros2/*.xml")),
    ],
    python_requires=">=3.10",
    install_requires=[
        "numpy>=1.26",
        "scipy>=1.11",
        "numba>=0.59",
        "matplotlib>=3.7",
        "PyYAML>=6.0",
        "mcap>=1.2",
        "rosbags>=0.10",
        "tqdm>=4.60",
        "dask>=2024.1",
        "distributed>=2024.1",
        "psutil>=5.9",
        "pyarrow>=14",
        "foxglove-sdk>=0.30",
        "cma>=4.6",
    ],
    zip_safe=True,
    maintainer="rotor_rub_sim maintainers",
    maintainer_email="maintainers@rotor-rub-sim.org",
    description="Real-time dual-disc rotor rub-impact simulator, live diagnosis and MCAP recording for ROS 2 Jazzy",
    license="Apache-2.0",
    tests_require=["pytest"],
    entry_points={
        "console_scripts": [
            "rotor-rub-sim = rotor_rub_sim.cli:main",
            "rotor_recorder = rotor_rub_sim.nodes.recorder_node:main",
            "rotor_replay = rotor_rub_sim.nodes.replay_node:main",
            "rotor_sim = rotor_rub_sim.nodes.sim_node:main",
            "rotor_diagnosis = rotor_rub_sim.nodes.diagnosis_node:main",
            "rotor_foxglove = rotor_rub_sim.nodes.foxglove_node:main",
        ],
    },
)
