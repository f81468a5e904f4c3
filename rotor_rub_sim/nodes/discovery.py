"""The DDS discovery range a node starts with: this host only, unless the user chose.

ROS 2 Jazzy's default (``ROS_AUTOMATIC_DISCOVERY_RANGE`` unset = SUBNET) makes a
node discoverable by, and able to receive samples and parameter requests from,
every host on the subnet. The simulator's topics and parameters are not meant for
the network by default, so every node of this package (``ros2 run``, console
scripts, launch files) starts with ``LOCALHOST`` when the variable is unset. To
open it, set it before starting: ``ROS_AUTOMATIC_DISCOVERY_RANGE=SUBNET`` (or
``SYSTEM_DEFAULT``; ``ROS_STATIC_PEERS`` for given hosts). docs/security.md says
how to restrict who may talk to the nodes once they are reachable (SROS2).
"""
from __future__ import annotations

import os

VARIABLE = "ROS_AUTOMATIC_DISCOVERY_RANGE"
DEFAULT = "LOCALHOST"


def default_discovery_range() -> str:
    """Set the discovery range to LOCALHOST unless the user set one; returns the range.
    Call before ``rclpy.init`` (rmw reads the variable when the context starts)."""
    return os.environ.setdefault(VARIABLE, DEFAULT)


__all__ = ["DEFAULT", "VARIABLE", "default_discovery_range"]
