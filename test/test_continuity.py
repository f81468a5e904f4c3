"""Gap accounting of sample blocks and keyphasor marks (rotor_rub_sim.wire.continuity)."""
import numpy as np

from rotor_rub_sim.wire import messages as m
from rotor_rub_sim.wire.continuity import Continuity, block_width, mark_time_ns

DT = 100_000  # ns per sample at 10 kHz
REV = 11_423_973  # ns per revolution at 550 rad/s


def _block(first_sample: int, n: int = 100) -> bytes:
    t = (first_sample + np.arange(n)) * DT / 1e9
    cols = {"t": t, **{k: np.zeros(n) for k in m.load_contract()["probes"].field_names[1:]}}
    return m.encode_block("probes", first_sample * DT, cols)


def test_cdr_fields():
    assert block_width(_block(7, 37)) == 37
    assert mark_time_ns(m.encode_keyphasor(123_456_789_012)) == 123_456_789_012


def test_block_gaps_count_missing_samples_and_survive_block_size_changes():
    c = Continuity("blocks")
    first = 0
    for n in (100, 100, 100, 1000, 1000, 100):  # rate factor 10 and back: not a gap
        c.add(_block(first, n))
        first += n
    assert c.gap_count == 0
    first += 300  # three blocks lost
    gap = c.add(_block(first))
    assert gap.missing == 300 and c.missing == 300 and c.count == 7


def test_mark_gap_and_an_outlier_do_not_poison_the_count():
    """A mark stamped +1000 s is an outlier (counted, withdrawn as a gap) and the real
    marks after it are accounted normally (issue 15 item 4/5)."""
    c = Continuity("marks")
    t = [k * REV for k in range(10)]
    for x in t:
        c.add(m.encode_keyphasor(x))
    c.add(m.encode_keyphasor(t[-1] + 1000 * 10**9))
    for k in range(10, 20):
        c.add(m.encode_keyphasor(k * REV))
    assert c.outliers == 1 and c.gap_count == 0 and c.missing == 0
    c.add(m.encode_keyphasor(23 * REV))  # marks 20..22 lost
    assert c.gap_count == 1 and c.missing == 3


def test_malformed_bytes_are_counted_not_raised():
    c = Continuity("blocks")
    assert c.add(b"\x00\x01") is None and c.malformed == 1
