"""Fixed-layout CDR templates: the hot message encoders without a generic serializer.

The simulator node publishes ~900 messages a second, each of a fixed layout
(constant frame ids, names and field lists; only stamps, numbers and the
PointCloud2 payload change). A :class:`Layout` is written once, field by field
and aligned like Fast CDR (little-endian, alignment relative to the payload
after the 4-byte encapsulation header); it compiles to one ``struct.Struct``
whose constant parts are fixed byte strings, so encoding a message is a single
``pack`` call. rosbags' generic ``serialize_cdr`` (pure Python, ~20 us a
message, the node's largest cost) stays the reference: test/test_messages.py
checks these bytes against it.
"""
from __future__ import annotations

import struct

ENCAPSULATION_CDR_LE = b"\x00\x01\x00\x00"
NS_PER_S = 1_000_000_000   # builtin_interfaces/Time: sec + nanosec

_SIZES = {"b": 1, "B": 1, "?": 1, "h": 2, "H": 2, "i": 4, "I": 4, "q": 8, "Q": 8, "d": 8,
          "f": 4}


class Layout:
    """Builder of a fixed-layout CDR message: constants and value slots, in field order.

    >>> lay = Layout(); lay.value("i"); lay.value("I"); clock = lay.compile()
    >>> clock(3, 5).hex()
    '000100000300000005000000'
    """

    def __init__(self):
        self._parts: list[bytes | str] = []   # bytes: constant; str: struct code of a slot
        self._pos = 0                          # payload offset (after encapsulation)

    def _raw(self, data: bytes) -> None:
        if data:
            self._parts.append(bytes(data))
            self._pos += len(data)

    def _pad(self, size: int) -> None:
        self._raw(b"\x00" * (-self._pos % size))

    def value(self, code: str) -> None:
        """A slot for one primitive filled at encode time (struct code, e.g. 'd', 'I')."""
        size = _SIZES[code]
        self._pad(size)
        self._parts.append(code)
        self._pos += size

    def const(self, code: str, value) -> None:
        """A primitive that is the same in every message."""
        self._pad(_SIZES[code])
        self._raw(struct.pack("<" + code, value))

    def string(self, text: str) -> None:
        """A constant string (uint32 length with the NUL, bytes, NUL)."""
        data = text.encode() + b"\x00"
        self.const("I", len(data))
        self._raw(data)

    def compile(self):
        """``encode(*values) -> bytes``, the values in slot order."""
        merged: list[bytes | str] = [ENCAPSULATION_CDR_LE]
        for part in self._parts:
            if isinstance(part, bytes) and isinstance(merged[-1], bytes):
                merged[-1] += part
            else:
                merged.append(part)
        fmt = "<" + "".join(f"{len(p)}s" if isinstance(p, bytes) else p for p in merged)
        packer = struct.Struct(fmt).pack
        slots = [i for i, p in enumerate(merged) if isinstance(p, str)]

        def encode(*values) -> bytes:
            if len(values) != len(slots):
                raise TypeError(f"expected {len(slots)} values, got {len(values)}")
            args = list(merged)
            for i, v in zip(slots, values):
                args[i] = v
            return packer(*args)
        return encode


def header(lay: Layout, frame_id: str) -> None:
    """std_msgs/Header: stamp (sec, nanosec slots), then the constant frame id."""
    lay.value("i")
    lay.value("I")
    lay.string(frame_id)
