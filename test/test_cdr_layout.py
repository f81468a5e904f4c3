"""CDR layout rules of wire/cdr.py worked out by hand: every primitive aligned to its
own size relative to the payload (after the 4-byte encapsulation header), constant
runs merged, the slot count enforced. test_messages.py checks whole messages
against rosbags; these pin each rule on its own."""
import struct

import pytest

from rotor_rub_sim.wire.cdr import ENCAPSULATION_CDR_LE, Layout

# struct code -> (size, a value)
PRIMITIVES = {"b": (1, -3), "B": (1, 250), "?": (1, True), "h": (2, -300), "H": (2, 60000),
              "i": (4, -70000), "I": (4, 4_000_000_000), "q": (8, -2**40), "Q": (8, 2**63 + 5),
              "d": (8, 0.1), "f": (4, 0.5)}


@pytest.mark.parametrize("code", sorted(PRIMITIVES))
def test_slot_aligned_to_its_size(code):
    """One byte, then the primitive: padded to its size (1 byte: no pad)."""
    size, v = PRIMITIVES[code]
    lay = Layout()
    lay.value("B")
    lay.value(code)
    want = ENCAPSULATION_CDR_LE + b"\x07" + b"\x00" * (size - 1) + struct.pack("<" + code, v)
    assert lay.compile()(7, v) == want


@pytest.mark.parametrize("code", sorted(PRIMITIVES))
def test_constant_aligned_to_its_size(code):
    """The same with constants, after a 3-byte string body (length 4 + 'ab\\0' = 7 bytes)."""
    size, v = PRIMITIVES[code]
    lay = Layout()
    lay.string("ab")
    lay.const(code, v)
    head = struct.pack("<I", 3) + b"ab\x00"
    want = ENCAPSULATION_CDR_LE + head + b"\x00" * (-len(head) % size) + struct.pack(
        "<" + code, v)
    assert lay.compile()() == want


def test_constants_first_and_between_slots():
    """A layout that starts with constants, then slot, constant, constant, slot."""
    lay = Layout()
    lay.const("H", 1)
    lay.string("x")
    lay.value("d")
    lay.const("B", 9)
    lay.const("I", 5)
    lay.value("b")
    enc = lay.compile()
    body = (struct.pack("<H", 1) + b"\x00\x00" + struct.pack("<I", 2) + b"x\x00"  # 0..9
            + b"\x00" * 6 + struct.pack("<d", 2.5)                               # 10..23
            + b"\x09" + b"\x00" * 3 + struct.pack("<I", 5) + struct.pack("<b", -1))
    assert enc(2.5, -1) == ENCAPSULATION_CDR_LE + body


@pytest.mark.parametrize("n", [0, 1, 3])
def test_wrong_number_of_values_is_refused(n):
    lay = Layout()
    lay.value("i")
    lay.value("I")
    with pytest.raises(TypeError, match=f"expected 2 values, got {n}"):
        lay.compile()(*range(n))
