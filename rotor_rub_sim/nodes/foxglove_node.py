"""``rotor_foxglove``: the contract topics, live, for the Foxglove app without a ROS install.

A Foxglove WebSocket server (``foxglove-sdk``, on ``address:port``, localhost by
default) with one channel per contract topic: schema encoding ``ros2msg`` with the
topic type's full ``.msg`` definition (the text ``ros2 bag record`` embeds), message
encoding ``cdr``. Raw subscriptions (contract QoS) hand the CDR bytes from DDS to the
channel unchanged; a client decodes them like a bag. ``/tf_static`` (world -> rotor,
REP 103) is sent by the node itself once per second, so the 3D panel can place the
orbits without tf2_msgs. Open the app, "Open connection" -> ``ws://localhost:8765``,
then import ``msg_configs/foxglove_layout.json``.

On a ROS 2 install ``ros2 run foxglove_bridge foxglove_bridge`` does the same for every
topic; this node is for the PyPI-only setup (``rotor-rub-sim demo --foxglove``).
"""
from __future__ import annotations

import sys

from rclpy.clock import Clock, ClockType
from rclpy.node import Node

from rotor_rub_sim.wire.contract import load_contract
from rotor_rub_sim.nodes.qos import qos_profile
from rotor_rub_sim.wire.messages import encode_tf_static, message_definition
from rotor_rub_sim.wire.recording import message_class
from ..core.schema import ParamError, Spec
from .executors import spin_node
from .node_help import ParamRow, print_help_if_asked
from .parameters import declare

NODE_NAME = "rotor_foxglove"
TF_KEY = "tf_static"
TF_PERIOD_S = 1.0        # /tf_static again for clients that subscribed since

PARAMETERS = (
    Spec("port", "int", 8765, "", 0, 65535, runtime=False,
         doc="TCP port of the WebSocket server (0: any free port, logged)"),
    Spec("address", "str", "127.0.0.1", runtime=False,
         doc="address to listen on (127.0.0.1: this machine only; 0.0.0.0: every interface)"),
    Spec("diagnosis_topics", "bool", True, runtime=False,
         doc="relay the diagnosis spectra and Poincare points too"),
)


class FoxgloveNode(Node):
    """Raw contract subscriptions -> foxglove-sdk channels."""

    def __init__(self, **kwargs):
        super().__init__(NODE_NAME, **kwargs)
        import foxglove   # pip-only (no rosdep key): imported where it is needed
        values = declare(self, [(s.path, s, s.default) for s in PARAMETERS])
        contract = load_contract()
        self._fox = foxglove.Context()
        self.server = foxglove.start_server(name="rotor_rub_sim", host=values["address"],
                                            port=values["port"], context=self._fox)
        self.channels = {}
        self._subs = []
        self.relayed = 0
        for topic in contract:
            if not values["diagnosis_topics"] and "/diagnosis/" in topic.name:
                continue
            schema = foxglove.Schema(name=topic.type, encoding="ros2msg",
                                     data=message_definition(topic.type).encode())
            channel = foxglove.Channel(topic.name, schema=schema, message_encoding="cdr",
                                       context=self._fox)
            self.channels[topic.key] = channel
            if topic.key == TF_KEY:
                continue          # sent by this node (tf2_msgs may not be installed)
            self._subs.append(self.create_subscription(
                message_class(topic.type), topic.name, self._relay(channel), qos_profile(topic),
                raw=True))
        self._tf = encode_tf_static()
        if TF_KEY in self.channels:
            self.create_timer(TF_PERIOD_S, self._send_tf,
                              clock=Clock(clock_type=ClockType.STEADY_TIME))
        self.url = f"ws://{values['address']}:{self.server.port}"
        self.get_logger().info(f"Foxglove WebSocket server on {self.url}: "
                               f"{len(self.channels)} channels")

    def _relay(self, channel):
        def on_message(data: bytes) -> None:
            channel.log(data)
            self.relayed += 1
        return on_message

    def _send_tf(self) -> None:
        self.channels[TF_KEY].log(self._tf)

    def destroy_node(self) -> None:
        self.server.stop()
        super().destroy_node()


def main(args: list[str] | None = None) -> int:
    """Console script ``rotor_foxglove``: serve until Ctrl-C."""
    if print_help_if_asked(
            args, NODE_NAME, "A Foxglove WebSocket server relaying the contract topics "
            "(ros2msg schemas, CDR messages) and /tf_static, for the Foxglove app without a "
            "ROS install. On a ROS 2 install foxglove_bridge does this.",
            [ParamRow(s.path, s.default, s.unit, s.doc,
                      f"in {s.range_text()}" if s.bounded else "") for s in PARAMETERS],
            ["rotor_foxglove                     # ws://127.0.0.1:8765",
             "rotor_foxglove --ros-args -p port:=9000",
             "rotor-rub-sim demo --foxglove      # the whole rig with it"]):
        return 0
    return spin_node(FoxgloveNode, args, bad_input=(ParamError, OSError, RuntimeError),
                     on_bad_input=lambda exc: print(f"{NODE_NAME}: error: {exc}",
                                                    file=sys.stderr))


if __name__ == "__main__":
    sys.exit(main())
