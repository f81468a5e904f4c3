"""Files and messages: CDR encoding of the contract's messages and rosbag2/MCAP bags.

``rotor_rub_sim.io.messages``  sample blocks and scalars <-> CDR bytes (rosbags typestore, no rclpy)
``rotor_rub_sim.io.bag``       rosbag2 directory (metadata.yaml + MCAP): write, read, info, recover

The names below are re-exported lazily so that importing ``rotor_rub_sim.io``
(e.g. for plotting) does not load rosbags or mcap.
"""

from importlib import import_module

_EXPORTS = {
    "encode_block": "messages",
    "decode_block": "messages",
    "encode_keyphasor": "messages",
    "encode_speed": "messages",
    "encode_orbit": "messages",
    "encode_wrench": "messages",
    "encode_clock": "messages",
    "encode_diagnostics": "messages",
    "decode": "messages",
    "message_definition": "messages",
    "BagWriter": "bag",
    "read_bag": "bag",
    "bag_info": "bag",
    "info_text": "bag",
    "recover": "bag",
}

__all__ = sorted(_EXPORTS)


def __getattr__(name):
    """Load the submodule that defines ``name`` on first use."""
    if name not in _EXPORTS:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    return getattr(import_module(f".{_EXPORTS[name]}", __name__), name)
