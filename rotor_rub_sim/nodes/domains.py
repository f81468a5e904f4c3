"""Picking a quiet ROS_DOMAIN_ID for tests and benchmarks (isolation from other runs)."""
from __future__ import annotations

import time


def quiet_domain(first: int, tries: int = 8, listen_s: float = 1.0,
                 probe_name: str = "rotor_rub_sim_domain_probe") -> int:
    """The first domain from ``first`` on (steps of 37, in 1..200) where no other ROS node
    shows up within ``listen_s``: a pid-derived domain can collide with another run's, and
    its traffic would corrupt a measurement. Returns the last one tried if none is quiet."""
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.node import Node
    dom = first
    for k in range(tries):
        dom = 1 + (first - 1 + 37 * k) % 200
        ctx = rclpy.context.Context()
        rclpy.init(context=ctx, domain_id=dom)
        node = Node(probe_name, context=ctx)
        executor = SingleThreadedExecutor(context=ctx)
        executor.add_node(node)
        end, busy = time.monotonic() + listen_s, False
        while time.monotonic() < end and not busy:
            executor.spin_once(timeout_sec=0.05)
            busy = len(node.get_node_names()) > 1
        executor.shutdown()
        node.destroy_node()
        rclpy.shutdown(context=ctx)
        if not busy:
            break
    return dom
