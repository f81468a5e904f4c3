"""From simulator sample blocks to the contract's messages (CDR bytes).

One implementation used by the live simulator node (which publishes the bytes
raw) and by direct bag recording (``rotor-rub-sim simulate --bag``), so a bag made
either way holds the same topics with the same stamps and the same data.

What the probes read (:class:`rotor_rub_sim.core.transducers.Transducers`: mounting,
sensitivity, gap and drift, runout, noise, quantisation, glitches, dropouts, failure;
a sensor property, not physics) is computed here from seeded generators, so the
same parameters and seed give the same data on both paths. The true displacements
go out beside it (``probes_true``), and the ground-truth labels
(:class:`rotor_rub_sim.core.labels.FaultTimeline`) whenever they change (``faults``).
"""
from __future__ import annotations

from typing import Mapping

import numpy as np

from rotor_rub_sim.core.labels import FaultTimeline
from rotor_rub_sim.core.simulator import SampleBlock
from rotor_rub_sim.core.slots import DISC_PROBE_COLUMNS, PROBE_CHANNELS
from rotor_rub_sim.core.transducers import ProbeNoise, Transducers
from rotor_rub_sim.wire.contract import load_contract
from rotor_rub_sim.wire import messages as msgs
from rotor_rub_sim.wire.cdr import NS_PER_S


def sample_stamp_ns(sample_index: np.ndarray | int, sample_rate: float) -> np.ndarray:
    """Exact integer-ns stamp of sample k at t = k / sample_rate."""
    k = np.asarray(sample_index, dtype=np.int64)
    return np.rint(k * (NS_PER_S / sample_rate)).astype(np.int64)


class FrameBuilder:
    """Turns each :class:`SampleBlock` into ``[(topic_key, stamp_ns, cdr_bytes), ...]``.

    ``disc_z``: axial positions (m) of the compressor and turbine discs, for the
    orbit messages. Sample stamps come from the block's sample times. ``params``: the
    validated model parameters; their ``transducers`` section sets what the probes
    read, and with them the builder emits the ground-truth labels (``faults``) at the
    first block and whenever they change. Without params: ideal probes (plus
    ``noise``) and no labels.
    """

    def __init__(self, sample_rate: float, disc_z: dict[str, float],
                 noise: ProbeNoise | None = None, params: Mapping | None = None):
        self.sample_rate = float(sample_rate)
        self.disc_z = disc_z
        self.noise = noise or ProbeNoise()
        self.transducers = Transducers(params["transducers"] if params else None,
                                       self.sample_rate, self.noise)
        self.timeline = FaultTimeline(params) if params else None
        contract = load_contract()
        for key, names in (("probes", ("t",) + PROBE_CHANNELS),
                           ("probes_true", ("t",) + PROBE_CHANNELS),
                           ("contact_forces", ("t", "normal_1", "friction_1", "contact_1",
                                               "normal_2", "friction_2", "contact_2"))):
            if contract[key].field_names != names:
                raise ValueError(f"contract {key} fields {contract[key].field_names} are not "
                                 f"the order FrameBuilder packs: {names}")

    def set_params(self, params: Mapping) -> None:
        """New model parameters (a runtime update): transducers and labels follow."""
        self.transducers.configure(params["transducers"])
        if self.timeline is None:
            self.timeline = FaultTimeline(params)
        else:
            self.timeline.set_params(params)

    def stamps(self, block: SampleBlock) -> np.ndarray:
        return sample_stamp_ns(np.rint(block.t * self.sample_rate), self.sample_rate)

    def messages(self, block: SampleBlock) -> list[tuple[str, int, bytes]]:
        n = len(block)
        if n == 0:
            return []
        stamps = self.stamps(block)
        first = int(stamps[0])
        out: list[tuple[str, int, bytes]] = []
        true = block.probes
        # the blocks packed straight into the contract's field order (checked in __init__)
        table = np.empty((n, 1 + len(PROBE_CHANNELS)))
        table[:, 0] = stamps / NS_PER_S
        table[:, 1:] = self.transducers.apply(block.t, block.theta, true)
        dense = not (self.transducers.active and np.isnan(table[:, 1:]).any())
        out.append(("probes", first, msgs.encode_block("probes", first, table, dense=dense)))
        table[:, 1:] = true
        out.append(("probes_true", first, msgs.encode_block("probes_true", first, table)))
        P = block.normal.shape[1]
        forces = np.empty((n, 1 + 3 * P))
        forces[:, 0] = table[:, 0]
        forces[:, 1::3] = block.normal
        forces[:, 2::3] = block.friction
        forces[:, 3::3] = block.contact
        out.append(("contact_forces", first, msgs.encode_block("contact_forces", first, forces)))
        for tk in block.keyphasor:
            ns = int(round(tk * NS_PER_S))
            out.append(("keyphasor", ns, msgs.encode_keyphasor(ns)))
        last = int(stamps[-1])
        accel = float(block.accel[-1]) if len(block.accel) else 0.0
        out.append(("speed", last, msgs.encode_speed(last, float(block.theta[-1]),
                                                      float(block.speed[-1]), accel)))
        for disc, (cx, cy) in DISC_PROBE_COLUMNS.items():
            out.append((f"orbit_{disc}", last,
                        msgs.encode_orbit(last, true[-1, cx], true[-1, cy],
                                          self.disc_z[disc])))
        for j in range(block.normal.shape[1]):
            k = int(np.argmax(block.normal[:, j]))
            ns = int(stamps[k])
            out.append((f"wrench_{j + 1}", ns,
                        msgs.encode_wrench(ns, (block.friction[k, j], -block.normal[k, j], 0.0))))
        if self.timeline is not None:
            labels = self.timeline.at(last / NS_PER_S)
            if labels is not None:
                out.append(("faults", last, msgs.encode_faults(last, labels)))
        out.append(("clock", last, msgs.encode_clock(last)))
        return out

