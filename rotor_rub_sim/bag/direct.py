"""Direct recording: core -> FrameBuilder -> rosbag2/MCAP bag, no DDS, no rclpy.

The simulator node publishes ``FrameBuilder.messages(block)`` for each block of
``sample_rate / publish_rate`` samples (100 at 10 kHz and 100 Hz). Direct
recording cuts a run on the same absolute sample grid (block j holds samples
``j*B + 1 .. (j+1)*B`` of the run, as successive ``Simulator.advance(B)`` calls
return them), passes each block through the same :class:`FrameBuilder` and
writes the messages with their header stamps as log times and padded as DDS
delivers them, which is exactly what ``rotor_recorder`` stores from the live
stream (see ``rotor_rub_sim.wire.recording`` for the stamp and padding policy).
So a bag written here is message-for-message the bag the recorder makes of the
node publishing the same blocks, only much faster than real time.

Two entry points:

* :func:`write_run_bag` -- a finished :class:`SimulationResult` (``rotor-rub-sim
  simulate --bag DIR``) or any iterable of consecutive :class:`SampleBlock`.
* :func:`record_run` -- drive a :class:`Simulator` block by block, like the
  node, at constant speed or along a speed ramp (``rotor-rub-sim record-run``),
  streaming to disk (memory stays bounded for long run-ups).

With the run's parameters the bag also holds the ground truth: ``/rotor/truth/probes``
(true displacements; ``/rotor/probes`` is what the transducers read) and the latched
``/rotor/truth/faults`` labels (first block and every change).

Not written here: ``/diagnostics`` (the node's wall-clock status; the topic is
registered with zero messages, like a recording where it was silent).
"""
from __future__ import annotations

import json
import math
import signal
import threading
import time
from contextlib import contextmanager
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Iterable, Iterator

import numpy as np

from rotor_rub_sim.wire.contract import load_contract
from rotor_rub_sim.core.params import validate
from rotor_rub_sim.core.fe import disc_positions
from rotor_rub_sim.core.simulator import SampleBlock, Simulator
from rotor_rub_sim.core.runs import SimulationResult, advance_in_pieces
from rotor_rub_sim.bag.metadata import DEFAULT_CHUNK_SIZE
from rotor_rub_sim.bag.writer import BagWriter
from rotor_rub_sim.wire.frames import FrameBuilder, ProbeNoise
from rotor_rub_sim.wire.recording import dds_padded, with_tf_static

DEFAULT_PUBLISH_RATE = 100.0  # Hz: one block per publish period (the node's default)
_HELD_SIGNALS = {signal.SIGINT, signal.SIGTERM}


@contextmanager
def interrupts_deferred():
    """Hold SIGINT/SIGTERM (main thread) while the block inside writes to the bag:
    a KeyboardInterrupt in the middle of mcap's ``add_message`` would leave the file
    statistics counting a message its chunk does not hold. A signal that came in
    meanwhile is delivered when the block ends, so Ctrl-C still stops the run."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.pthread_sigmask(signal.SIG_BLOCK, _HELD_SIGNALS)
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, previous)


def block_samples(sample_rate: float, publish_rate: float = DEFAULT_PUBLISH_RATE) -> int:
    """Samples per published block: ``round(sample_rate / publish_rate)`` (>= 1)."""
    if not (publish_rate > 0 and math.isfinite(publish_rate)):
        raise ValueError(f"publish_rate = {publish_rate!r}: must be > 0 Hz")
    return max(1, int(round(sample_rate / publish_rate)))


#: SampleBlock fields that hold timed events rather than one row per sample
_TIMED = {"poincare_t": "poincare_t", "poincare_z": "poincare_t", "keyphasor": "keyphasor",
          "events": "events"}


def slice_block(block: SampleBlock, i0: int, i1: int, sample_rate: float) -> SampleBlock:
    """Samples ``i0:i1`` of ``block`` with the keyphasor marks, Poincare points and events
    of their time span ``(t[i0] - 1/fs, t[i1-1]]`` (the span one ``advance`` call covers).

    Per-sample fields (every field with one row per sample) are sliced; fields of
    another length (e.g. an empty ``accel``) are kept as they are.
    """
    n = len(block)
    t = block.t[i0:i1]
    lo, hi = t[0] - 1.0 / sample_rate, t[-1]
    masks = {}
    for name in set(_TIMED.values()):
        times = getattr(block, name)
        times = times[:, 0] if times.ndim == 2 else times
        masks[name] = (times > lo) & (times <= hi)
    out = {}
    for f in fields(block):
        value = getattr(block, f.name)
        if f.name in _TIMED:
            out[f.name] = value[masks[_TIMED[f.name]]]
        elif isinstance(value, np.ndarray) and value.ndim and value.shape[0] == n:
            out[f.name] = value[i0:i1]
        else:
            out[f.name] = value
    return SampleBlock(**out)


def publish_blocks(block: SampleBlock, samples_per_block: int,
                   sample_rate: float) -> Iterator[SampleBlock]:
    """Cut ``block`` on the absolute grid: each piece ends at a sample index k = m*B.

    Sample index k = round(t * fs) (sample k at t = k / fs). A block that starts
    or ends off the grid (e.g. after a settle of N*B + r samples) gives a shorter
    first or last piece; nothing is dropped.
    """
    n = len(block)
    if n == 0:
        return
    k = np.rint(block.t * sample_rate).astype(np.int64)
    ends = np.flatnonzero(k % samples_per_block == 0) + 1  # piece ends after these samples
    start = 0
    for end in list(ends) + [n]:
        if end > start:
            yield slice_block(block, start, int(end), sample_rate)
            start = int(end)


@dataclass
class RecordingStats:
    """What a direct recording wrote."""

    path: Path
    blocks: int = 0
    samples: int = 0
    messages: int = 0
    topic_counts: dict = field(default_factory=dict)
    simulated_s: float = 0.0
    wall_s: float = 0.0

    def as_dict(self) -> dict:
        return {"path": str(self.path), "blocks": self.blocks, "samples": self.samples,
                "messages": self.messages, "topic_counts": dict(self.topic_counts),
                "simulated_s": self.simulated_s, "wall_s": self.wall_s}


class DirectRecorder:
    """A BagWriter fed with FrameBuilder messages of successive blocks.

    Args:
        bag_dir: bag directory to create (must not exist).
        sample_rate: Hz of the blocks.
        disc_z: disc axial positions (m), see :func:`disc_positions`.
        publish_rate: Hz, sets the block length (``sample_rate / publish_rate``).
        noise_std, seed: probe noise (m) as the node's ``probe_noise_std`` / ``seed``
            (the seed also draws the glitches and dropouts).
        params: the validated model parameters: what the probes read (their
            ``transducers`` section) and the ground-truth labels (``faults``). Without
            them: ideal probes and no labels.
        topics, compression, chunk_size, split_size, split_duration, custom_data:
            as :class:`rotor_rub_sim.bag.writer.BagWriter`.
    """

    def __init__(self, bag_dir, sample_rate: float, disc_z: dict[str, float], *,
                 publish_rate: float = DEFAULT_PUBLISH_RATE, noise_std: float = 0.0,
                 seed: int | None = None, topics=None, compression: str = "zstd",
                 chunk_size: int = DEFAULT_CHUNK_SIZE, split_size: int | None = None,
                 split_duration: float | None = None, custom_data: dict | None = None,
                 params: dict | None = None):
        self.sample_rate = float(sample_rate)
        self.samples_per_block = block_samples(self.sample_rate, publish_rate)
        self.frames = FrameBuilder(self.sample_rate, disc_z, ProbeNoise(noise_std, seed),
                                   params=params)
        meta = {"rotor_rub_sim.source": "direct", "rotor_rub_sim.stamps": "header",
                "rotor_rub_sim.sample_rate": repr(self.sample_rate),
                "rotor_rub_sim.publish_rate": repr(float(publish_rate)),
                "rotor_rub_sim.probe_noise_std": repr(float(noise_std)),
                "rotor_rub_sim.seed": "" if seed is None else str(seed)}
        meta.update(custom_data or {})
        topics, static = with_tf_static(list(load_contract().record_default) if topics is None
                                        else topics)
        self.writer = BagWriter(bag_dir, topics=topics, static_messages=static,
                                compression=compression,
                                chunk_size=chunk_size, split_size=split_size,
                                split_duration=split_duration, custom_data=meta)
        self.stats = RecordingStats(Path(bag_dir))
        self._wall0 = time.perf_counter()
        names = {t.name for t in self.writer.topics}
        self._recorded = {t.key for t in load_contract() if t.name in names}

    def add_block(self, block: SampleBlock) -> None:
        """Write one block's messages, cut on the publish grid first. A Ctrl-C waits
        until the block is written (:func:`interrupts_deferred`)."""
        with interrupts_deferred():
            self._write_block(block)

    def _write_block(self, block: SampleBlock) -> None:
        for piece in publish_blocks(block, self.samples_per_block, self.sample_rate):
            for key, stamp, data in self.frames.messages(piece):
                if key not in self._recorded:
                    continue
                self.writer.write(key, stamp, dds_padded(data))
                self.stats.messages += 1
                self.stats.topic_counts[key] = self.stats.topic_counts.get(key, 0) + 1
            self.stats.blocks += 1
            self.stats.samples += len(piece)

    def close(self) -> RecordingStats:
        """Finish the bag (summary, metadata.yaml); returns the statistics."""
        with interrupts_deferred():
            self.writer.close()
        self.stats.simulated_s = self.stats.samples / self.sample_rate
        self.stats.wall_s = time.perf_counter() - self._wall0
        return self.stats

    def __enter__(self) -> "DirectRecorder":
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def _params_json(params: dict | None) -> dict:
    return {"rotor_rub_sim.params": json.dumps(params, sort_keys=True)} if params else {}


def write_run_bag(result_or_blocks, bag_dir, *, sample_rate: float | None = None,
                  disc_z: dict[str, float] | None = None, params: dict | None = None,
                  publish_rate: float = DEFAULT_PUBLISH_RATE, noise_std: float = 0.0,
                  seed: int | None = None, **bag_options) -> RecordingStats:
    """Write a run as a bag of the contract's topics, as the node + recorder would.

    Args:
        result_or_blocks: a :class:`SimulationResult` (its recorded block; sample
            rate, disc positions and parameters are taken from it), one
            :class:`SampleBlock`, or an iterable of consecutive SampleBlocks
            (then ``sample_rate`` and ``disc_z`` are required).
        bag_dir: bag directory to create (must not exist).
        params: parameter set stored in the bag's custom_data (JSON), optional.
        publish_rate, noise_std, seed, **bag_options: see :class:`DirectRecorder`.

    Returns:
        :class:`RecordingStats` (path, blocks, messages per topic, ...).
    """
    custom = dict(bag_options.pop("custom_data", None) or {})
    if isinstance(result_or_blocks, SimulationResult):
        res = result_or_blocks
        sample_rate = res.sample_rate
        disc_z = disc_positions(res.model)
        params = params or res.params
        custom.setdefault("rotor_rub_sim.speed", repr(float(res.speed)))
        custom.setdefault("rotor_rub_sim.settle_revolutions", repr(float(res.settle_revolutions)))
        blocks: Iterable[SampleBlock] = [res.block]
    elif isinstance(result_or_blocks, SampleBlock):
        blocks = [result_or_blocks]
    else:
        blocks = result_or_blocks
    if sample_rate is None or disc_z is None:
        raise ValueError("sample_rate and disc_z are required for blocks (not for a result)")
    custom.update(_params_json(params))
    with DirectRecorder(bag_dir, sample_rate, disc_z, publish_rate=publish_rate,
                        noise_std=noise_std, seed=seed, custom_data=custom,
                        params=validate(params) if params else None, **bag_options) as rec:
        for block in blocks:
            rec.add_block(block)
    return rec.stats


@dataclass(frozen=True)
class SpeedProfile:
    """Constant speed, or ``lead`` s at ``start``, a ramp ``start -> end`` at ``rate``
    rad/s^2, then ``hold`` s at ``end``.

    ``duration`` (s) is the recorded time at constant speed; for a ramp it is
    ``lead + |end - start| / rate + hold``.
    """

    start: float
    end: float
    rate: float = 0.0
    hold: float = 0.0
    duration_s: float | None = None
    lead: float = 0.0

    @classmethod
    def constant(cls, speed: float, duration: float) -> "SpeedProfile":
        return cls(speed, speed, 0.0, 0.0, duration)

    @classmethod
    def parse_ramp(cls, text: str, hold: float = 0.0, lead: float = 0.0) -> "SpeedProfile":
        """``"FROM:TO:RATE"`` (rad/s, rad/s, rad/s^2), e.g. ``"200:800:100"``."""
        try:
            start, end, rate = (float(v) for v in text.split(":"))
        except ValueError:
            raise ValueError(f"ramp {text!r}: expected FROM:TO:RATE "
                             "(rad/s:rad/s:rad/s^2)") from None
        return cls(start, end, rate, hold, lead=lead)

    def __post_init__(self):
        for name in ("start", "end"):
            v = getattr(self, name)
            if not (v > 0 and math.isfinite(v)):
                what = f"ramp {name} speed" if self.start != self.end else "speed"
                raise ValueError(f"{what} = {v!r}: must be > 0 rad/s")
        if self.start != self.end and not (self.rate > 0 and math.isfinite(self.rate)):
            raise ValueError(f"ramp rate = {self.rate!r}: must be > 0 rad/s^2")
        if self.hold < 0:
            raise ValueError(f"hold = {self.hold!r}: must be >= 0 s")
        if self.lead < 0:
            raise ValueError(f"lead = {self.lead!r}: must be >= 0 s")
        if self.start == self.end and not (self.duration_s and self.duration_s > 0):
            raise ValueError("a constant-speed run needs a duration > 0 s")

    @property
    def is_ramp(self) -> bool:
        return self.start != self.end

    @property
    def duration(self) -> float:
        """Recorded simulated time, s."""
        if self.is_ramp:
            return self.lead + abs(self.end - self.start) / self.rate + self.hold
        return float(self.duration_s)


def record_run(params: dict, bag_dir, profile: SpeedProfile, *,
               settle_revolutions: float = 100.0, sample_rate: float = 10_000.0,
               publish_rate: float = DEFAULT_PUBLISH_RATE, elements_per_segment: int = 1,
               max_step: float | None = None, noise_std: float = 0.0, seed: int | None = None,
               progress=None, **bag_options) -> RecordingStats:
    """Run the simulator block by block (like the node) and record the blocks directly.

    The rotor settles ``settle_revolutions`` at ``profile.start`` (rounded to
    whole blocks, so recorded blocks sit on the node's grid), then, for a ramp,
    ``Simulator.set_speed(end, rate)`` and ``profile.duration`` seconds are
    recorded in blocks of ``sample_rate / publish_rate`` samples (a ramp after
    ``profile.lead`` s of them at the start speed, rounded to whole blocks).
    ``progress(done_s, total_s)`` is called after each block if given.
    """
    kwargs = {} if max_step is None else {"max_step": max_step}
    sim = Simulator(params, profile.start, sample_rate, elements_per_segment, **kwargs)
    B = block_samples(sample_rate, publish_rate)
    settle = int(round(settle_revolutions * 2 * math.pi / profile.start * sample_rate / B)) * B
    advance_in_pieces(sim, settle, record=False)  # Ctrl-C lands between kernel calls
    lead_blocks = int(round(profile.lead * sample_rate / B)) if profile.is_ramp else 0
    if profile.is_ramp and lead_blocks == 0:
        sim.set_speed(profile.end, profile.rate)
    n_blocks = int(math.ceil(profile.duration * sample_rate / B - 1e-9))
    custom = dict(bag_options.pop("custom_data", None) or {})
    custom.update({"rotor_rub_sim.speed_profile": json.dumps(
        {"start": profile.start, "end": profile.end, "rate": profile.rate, "hold": profile.hold,
         "lead": profile.lead, "duration": profile.duration}),
        "rotor_rub_sim.settle_samples": str(settle)})
    custom.update(_params_json(params))
    with DirectRecorder(bag_dir, sample_rate, disc_positions(sim.model),
                        publish_rate=publish_rate, noise_std=noise_std, seed=seed,
                        custom_data=custom, params=sim.params, **bag_options) as rec:
        for j in range(n_blocks):
            if profile.is_ramp and lead_blocks and j == lead_blocks:
                sim.set_speed(profile.end, profile.rate)
            rec.add_block(sim.advance(B))
            if progress is not None:
                progress((j + 1) * B / sample_rate, n_blocks * B / sample_rate)
    return rec.stats


__all__ = ["DEFAULT_PUBLISH_RATE", "DirectRecorder", "RecordingStats", "SpeedProfile",
           "block_samples", "disc_positions", "publish_blocks", "record_run", "slice_block",
           "write_run_bag"]
