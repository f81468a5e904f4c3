"""The executor the nodes spin in, and how they stop on SIGINT / SIGTERM."""
from __future__ import annotations

import signal
import threading

from rclpy.executors import SingleThreadedExecutor

EXECUTORS = ("events", "single")
SHUTDOWN_SIGNALS = (signal.SIGINT, signal.SIGTERM)
SPIN_TIMEOUT_S = 0.1   # how soon the spin loop sees a stop request


def make_executor(kind: str = "events"):
    """rclpy's EventsExecutor (C++ callback dispatch) or the SingleThreadedExecutor.

    Measured with raw subscriptions at 8.9k messages/s: ~27 us of CPU per message with
    the EventsExecutor, ~73 us with the SingleThreadedExecutor (whose wait-set rebuild
    per spin dominates), see docs/recording.md. rotor_sim stays on the single-threaded
    one: its steady-clock timer did not fire under the EventsExecutor (rclpy 7.1.6).
    """
    if kind == "events":
        try:
            from rclpy.experimental import EventsExecutor
            return EventsExecutor()
        except ImportError:  # rclpy without the experimental executor
            pass
    return SingleThreadedExecutor()


class StopOnSignal:
    """SIGINT and SIGTERM, any number of them, set :attr:`requested` instead of raising.

    Ctrl-C under ``ros2 launch`` delivers SIGINT twice (the terminal's process group,
    then launch's own forwarding), and launch escalates to SIGTERM: with rclpy's
    handlers the second one raised KeyboardInterrupt inside ``destroy_node`` and the
    node died with a traceback (exit -2). Here a signal only sets an event (and calls
    ``on_signal``, which must be signal-safe); the spin loop sees it within
    :data:`SPIN_TIMEOUT_S` and the node is destroyed once, with further signals ignored.
    Use with ``rclpy.init(signal_handler_options=SignalHandlerOptions.NO)``.
    """

    def __init__(self, on_signal=None):
        self.requested = threading.Event()
        self.count = 0
        self._on_signal = on_signal
        self._previous = {s: signal.signal(s, self._handle) for s in SHUTDOWN_SIGNALS}

    def _handle(self, signum, _frame) -> None:
        self.count += 1
        self.requested.set()
        if self._on_signal is not None:
            self._on_signal(signum)

    def ignore_from_now_on(self) -> None:
        """For the end of ``main()``: the interpreter's finalization puts SIG_DFL back
        for Python-level handlers (not for SIG_IGN), so a late SIGTERM from launch would
        kill the exiting process (-15) after a clean shutdown."""
        for s in self._previous:
            signal.signal(s, signal.SIG_IGN)


def spin_until_stopped(executor, stop: StopOnSignal, done=None) -> None:
    """Spin until a stop signal, an rclpy shutdown or ``done()`` is true."""
    import rclpy
    from rclpy.executors import ExternalShutdownException
    try:
        while not stop.requested.is_set() and rclpy.ok() and not (done and done()):
            executor.spin_once(timeout_sec=SPIN_TIMEOUT_S)
    except ExternalShutdownException:
        pass


def spin_node(make_node, args=None, bad_input=(), on_bad_input=None) -> int:
    """The body of a node's ``main()``: init, build, spin until SIGINT / SIGTERM /
    shutdown, clean up once; 0 on a signal, however many arrive.

    ``bad_input``: exception types raised by ``make_node`` for bad parameters; they are
    reported through ``on_bad_input(exc)`` and give exit code 2. A node whose ``failure``
    attribute is set when spinning ends (it shut its context down) gives exit code 1.
    """
    import rclpy
    from rclpy.signals import SignalHandlerOptions

    from .discovery import default_discovery_range
    default_discovery_range()
    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    stop = StopOnSignal()
    node = None
    try:
        node = make_node()
        if not stop.requested.is_set():   # a signal during a slow start-up: just clean up
            executor = SingleThreadedExecutor()
            executor.add_node(node)
            spin_until_stopped(executor, stop)
    except tuple(bad_input) as exc:
        if on_bad_input:
            on_bad_input(exc)
        return 2
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
        stop.ignore_from_now_on()
    return 1 if getattr(node, "failure", None) else 0
