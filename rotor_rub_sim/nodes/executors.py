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


def spin_node(make_node, args=None, bad_input=(), on_bad_input=None) -> int:
    """The body of a node's ``main()``: init, build, spin until Ctrl-C / shutdown, clean up.

    ``bad_input``: exception types raised by ``make_node`` for bad parameters; they are
    reported through ``on_bad_input(exc)`` and give exit code 2. A node whose ``failure``
    attribute is set when spinning ends (it shut its context down) gives exit code 1.
    """
    import rclpy
    from rclpy.executors import ExternalShutdownException

    from .discovery import default_discovery_range
    default_discovery_range()
    rclpy.init(args=args)
    node = None
    try:
        node = make_node()
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except tuple(bad_input) as exc:
        if on_bad_input:
            on_bad_input(exc)
        return 2
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
    return 1 if getattr(node, "failure", None) else 0
