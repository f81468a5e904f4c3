"""The rotor rig under ros2 launch: simulator, live diagnosis, optionally the recorder.

    ros2 launch rotor_rub_sim rig.launch.py
    ros2 launch rotor_rub_sim rig.launch.py record:=true bag:=bags/rub_550 speed:=550.0
    ros2 launch rotor_rub_sim rig.launch.py params_file:=my_rotor.params.yaml diagnosis:=false
    ros2 launch rotor_rub_sim rig.launch.py --show-args

Ctrl-C stops every node with exit code 0 and the recorder with a closed bag.
Scenario timelines (speed ramps, fault injections at given times) are driven by
``rotor-rub-sim demo``; here the simulator runs at the parameters given, changed
at run time with ``ros2 param set /rotor_sim ...``.
"""
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, OpaqueFunction, SetEnvironmentVariable
from launch.substitutions import LaunchConfiguration, PathJoinSubstitution
from launch_ros.actions import Node
from launch_ros.substitutions import FindPackageShare

PACKAGE = "rotor_rub_sim"
BOOLEANS = ["true", "false"]


def _is_true(context, name: str) -> bool:
    return LaunchConfiguration(name).perform(context).lower() == "true"


def _nodes(context):
    """The node actions for the chosen arguments (evaluated at launch time)."""
    record = _is_true(context, "record")
    diagnosis = _is_true(context, "diagnosis")
    foxglove = _is_true(context, "foxglove")
    consumers = int(record) + int(diagnosis) + int(foxglove)   # probe subscribers alongside
    sim_overrides = {"wait_for_subscribers": consumers}
    for name in ("speed", "rate_factor"):
        value = LaunchConfiguration(name).perform(context)
        if value:
            sim_overrides[name] = float(value)
    actions = [Node(package=PACKAGE, executable="rotor_sim", name="rotor_sim", output="screen",
                    parameters=[LaunchConfiguration("params_file"), sim_overrides])]
    if diagnosis:
        actions.append(Node(package=PACKAGE, executable="rotor_diagnosis",
                            name="rotor_diagnosis", output="screen"))
    if record:
        rec = {"all": _is_true(context, "record_all")}
        bag = LaunchConfiguration("bag").perform(context)
        if bag:
            rec["output"] = bag
        actions.append(Node(package=PACKAGE, executable="rotor_recorder", name="rotor_recorder",
                            output="screen", parameters=[rec]))
    if foxglove:
        actions.append(Node(package=PACKAGE, executable="rotor_foxglove", name="rotor_foxglove",
                            output="screen", parameters=[{
                                "port": int(LaunchConfiguration("foxglove_port").perform(context)),
                                "address": LaunchConfiguration("foxglove_address").perform(context),
                            }]))
    return actions


def generate_launch_description() -> LaunchDescription:
    share = FindPackageShare(PACKAGE)
    return LaunchDescription([
        DeclareLaunchArgument(
            "params_file",
            default_value=PathJoinSubstitution([share, "msg_configs", "rotor_sim.params.yaml"]),
            description="rotor_sim parameters (rotor_sim: ros__parameters: layout; "
                        "the shipped file holds the table1 rotor)"),
        DeclareLaunchArgument("speed", default_value="",
                              description="running speed in rad/s ('' = the params file's)"),
        DeclareLaunchArgument("rate_factor", default_value="",
                              description="simulated s per wall s, 0 = as fast as it can "
                                          "('' = the params file's)"),
        DeclareLaunchArgument("diagnosis", default_value="true", choices=BOOLEANS,
                              description="start rotor_diagnosis"),
        DeclareLaunchArgument("record", default_value="false", choices=BOOLEANS,
                              description="start rotor_recorder (MCAP bag)"),
        DeclareLaunchArgument("record_all", default_value="false", choices=BOOLEANS,
                              description="record the diagnosis topics too"),
        DeclareLaunchArgument("bag", default_value="",
                              description="bag directory ('' = bags/rotor_<UTC time>)"),
        DeclareLaunchArgument("foxglove", default_value="false", choices=BOOLEANS,
                              description="start rotor_foxglove, a Foxglove WebSocket server "
                                          "relaying the contract topics"),
        DeclareLaunchArgument("foxglove_port", default_value="8765",
                              description="port of the Foxglove WebSocket server"),
        DeclareLaunchArgument("foxglove_address", default_value="127.0.0.1",
                              description="address the Foxglove server listens on"),
        DeclareLaunchArgument(
            "discovery_range", default_value="LOCALHOST",
            choices=["LOCALHOST", "SUBNET", "OFF", "SYSTEM_DEFAULT"],
            description="ROS_AUTOMATIC_DISCOVERY_RANGE of the nodes (LOCALHOST: this "
                        "machine only)"),
        SetEnvironmentVariable("ROS_AUTOMATIC_DISCOVERY_RANGE",
                               LaunchConfiguration("discovery_range")),
        OpaqueFunction(function=_nodes),
    ])
