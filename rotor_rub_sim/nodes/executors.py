"""The executor the nodes spin in."""
from __future__ import annotations

from rclpy.executors import SingleThreadedExecutor

EXECUTORS = ("events", "single")


def make_executor(kind: str = "events"):
    """rclpy's EventsExecutor (C++ callback dispatch) or the SingleThreadedExecutor.

    Measured with raw subscriptions at 8.9k messages/s: ~27 us of CPU per message with
    the EventsExecutor, ~73 us with the SingleThreadedExecutor (whose wait-set rebuild
    per spin dominates), see docs/recording.md. rotor_sim stays on rclpy.spin: its
    steady-clock timer did not fire under the EventsExecutor (rclpy 7.1.6).
    """
    if kind == "events":
        try:
            from rclpy.experimental import EventsExecutor
            return EventsExecutor()
        except ImportError:  # rclpy without the experimental executor
            pass
    return SingleThreadedExecutor()
