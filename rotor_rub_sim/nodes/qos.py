"""rclpy QoS profiles from the contract (the one ROS-side piece of wire.contract)."""
from __future__ import annotations

from typing import Mapping

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from ..wire.contract import Topic, qos_settings


def qos_profile(qos: Topic | Mapping) -> QoSProfile:
    """rclpy ``QoSProfile`` for a Topic or a contract-style QoS dict; history is
    KEEP_LAST with the contract depth."""
    raw = qos_settings(qos)
    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST,
        depth=raw["depth"],
        reliability=ReliabilityPolicy[raw["reliability"].upper()],
        durability=DurabilityPolicy[raw["durability"].upper()],
    )
