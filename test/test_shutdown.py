"""Shutdown the way ``ros2 launch`` does it: Ctrl-C reaches a node twice (the terminal's
process group, then launch's forwarding), and launch escalates to SIGTERM. Every node
exits 0 without a traceback however many signals arrive (the recorder's bag: see
test_recorder.py::test_double_signal_closes_the_bag_once)."""
import signal
import time

import pytest

from recording_support import REFERENCE, NodeProcess

# node module, its start-up line, parameters
NODES = {
    "sim_node": ("simulating at", {}),
    "diagnosis_node": ("diagnosing", {}),
    "replay_node": ("replaying", {"bag": str(REFERENCE / "steady_550"), "loop": True}),
}
# (signal, delay before it in s): the two SIGINTs of a terminal Ctrl-C under launch, then
# launch's SIGTERM while the node is cleaning up
SEQUENCES = {
    "SIGINT-SIGINT": [(signal.SIGINT, 0.0), (signal.SIGINT, 0.0)],
    "SIGINT-SIGINT-SIGTERM": [(signal.SIGINT, 0.0), (signal.SIGINT, 0.02),
                              (signal.SIGTERM, 0.1)],
    "SIGTERM-SIGTERM": [(signal.SIGTERM, 0.0), (signal.SIGTERM, 0.05)],
}


def send(proc: NodeProcess, sequence) -> int:
    for sig, delay in sequence:
        time.sleep(delay)
        if proc.proc.poll() is None:
            proc.proc.send_signal(sig)
    return proc.wait(20)


@pytest.mark.parametrize("sequence", list(SEQUENCES), ids=list(SEQUENCES))
@pytest.mark.parametrize("module", list(NODES))
def test_repeated_signals_exit_cleanly(module, sequence):
    ready, params = NODES[module]
    proc = NodeProcess(module, **params)
    try:
        proc.wait_for(ready, timeout=60)
        time.sleep(0.3)   # spinning, timers and threads running
        rc = send(proc, SEQUENCES[sequence])
    finally:
        proc.kill()
    assert rc == 0, proc.output
    assert "Traceback" not in proc.output and "KeyboardInterrupt" not in proc.output, \
        proc.output
