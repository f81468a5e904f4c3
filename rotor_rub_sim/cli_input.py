"""Checks of command-line values before any work starts: finite ranges, the size of
what a run would hold in memory or write to disk, and outputs that can be written.

Each check raises :class:`ParamError` (one line naming the option, the value and
what is allowed; the CLI exits 2). The limits are documented in docs/toolkit.md:

* ``simulate`` keeps the recorded part in memory (~200 B per sample), so it
  records at most :data:`MAX_RECORDED_SAMPLES` samples (200 s at 10 kHz, ~0.4 GB);
  longer records stream to disk with ``record-run``.
* settling is not stored but takes time: at most :data:`MAX_SETTLE_REVOLUTIONS`.
* ``record-run`` streams to disk: its estimated size (zstd, 0.85 MB per simulated
  s at 10 kHz) must fit in the free space of the target file system.
"""
from __future__ import annotations

import math
import shutil
import sys
import tempfile
import time
from pathlib import Path

from rotor_rub_sim.core.params import ParamError

MAX_RECORDED_SAMPLES = 2_000_000
MAX_SETTLE_REVOLUTIONS = 1_000_000
MAX_SAMPLE_RATE = 1.0e6          # Hz
MAX_STEP_RANGE = (1.0e-8, 1.0e-3)  # s: contact episodes last ~1-5 ms
MAX_ELEMENTS_PER_SEGMENT = 50
BAG_BYTES_PER_SAMPLE = 85.0      # zstd bag of the record_default topics (docs/recording.md)


def finite(option: str, value: float, low: float, high: float = math.inf, *,
           low_open: bool = False, unit: str = "") -> float:
    """``value`` if finite and within [low, high] (``(low, high]`` with ``low_open``)."""
    lo = "(" if low_open else "["
    bounds = f"{lo}{low:g}, {high:g}]" if math.isfinite(high) else (
        f"> {low:g}" if low_open else f">= {low:g}")
    text = f"must be finite and {'in ' if math.isfinite(high) else ''}{bounds}" \
        + (f" {unit}" if unit else "")
    if not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ParamError(option, value, text)
    if value < low or (low_open and value == low) or value > high:
        raise ParamError(option, value, text)
    return value


def integer(option: str, value: int, low: int, high: int) -> int:
    if not low <= value <= high:
        raise ParamError(option, value, f"must be an integer in [{low}, {high}]")
    return value


def run_options(args) -> None:
    """Shared options of simulate / record-run: sample rate, max step, mesh, settle."""
    if getattr(args, "sample_rate", None) is not None:
        finite("--sample-rate", args.sample_rate, 0.0, MAX_SAMPLE_RATE, low_open=True, unit="Hz")
    if getattr(args, "max_step", None) is not None:
        finite("--max-step", args.max_step, *MAX_STEP_RANGE, unit="s")
    if getattr(args, "elements_per_segment", None) is not None:
        integer("--elements-per-segment", args.elements_per_segment, 1,
                MAX_ELEMENTS_PER_SEGMENT)
    if getattr(args, "settle", None) is not None:
        finite("--settle", args.settle, 0.0, MAX_SETTLE_REVOLUTIONS, unit="revolutions")
    if getattr(args, "settle_carry", None) is not None:
        finite("--settle-carry", args.settle_carry, 0.0, MAX_SETTLE_REVOLUTIONS,
               unit="revolutions")
    if getattr(args, "revolutions", None) is not None:
        finite("--revolutions", args.revolutions, 0.0, MAX_SETTLE_REVOLUTIONS, low_open=True)


def recorded_samples(option: str, value: float, seconds: float, sample_rate: float,
                     hint: str = "") -> int:
    """Samples a run would hold in memory; ParamError above MAX_RECORDED_SAMPLES."""
    n = seconds * sample_rate
    if n > MAX_RECORDED_SAMPLES:
        raise ParamError(option, value, f"would record {n:.3g} samples in memory, more than "
                         f"{MAX_RECORDED_SAMPLES:.0e}{hint}")
    return int(n)


def _existing_ancestor(path: Path) -> Path:
    path = path.absolute()
    while not path.exists():
        path = path.parent
    return path


def _writable_base(option: str, path: Path, verb: str) -> Path:
    """The first existing ancestor of ``path``, if a file can be created in it (tried:
    permissions alone say nothing for root or read-only / virtual file systems)."""
    base = _existing_ancestor(path.parent)
    try:
        if base.is_dir():
            with tempfile.TemporaryFile(dir=base):
                return base
    except OSError:
        pass
    raise ParamError(option, str(path), f"cannot be {verb} ({base} is not a writable directory)")


def writable_file(option: str, path: Path) -> Path:
    """A file that can be created: not a directory, its first existing ancestor a
    writable directory."""
    path = Path(path)
    if path.is_dir():
        raise ParamError(option, str(path), "is a directory, give a file name")
    _writable_base(option, path, "written")
    return path


def new_directory(option: str, path: Path, expected_bytes: float = 0.0) -> Path:
    """A directory to create (must not exist) in a writable place with room for
    ``expected_bytes``."""
    path = Path(path)
    if path.exists():
        raise ParamError(option, str(path), "exists: a bag is written to a new directory")
    base = _writable_base(option, path, "created")
    if expected_bytes:
        free = shutil.disk_usage(base).free
        if expected_bytes > free:
            raise ParamError(option, str(path), f"the run would write ~{expected_bytes / 1e9:.3g} "
                             f"GB, {base} has {free / 1e9:.3g} GB free")
    return path


def progress(label: str, every_s: float = 2.0):
    """A progress callback printing to stderr every ``every_s`` s of a long run (silent
    for runs shorter than that): ``(stage, done, total)`` or ``(done, total)``."""
    start = time.monotonic()
    last = [start]

    def show(*args) -> None:
        stage, done, total = args if len(args) == 3 else ("", *args)
        now = time.monotonic()
        if now - last[0] >= every_s and total:
            last[0] = now
            print(f"rotor-rub-sim: {label}{' ' + stage if stage else ''} "
                  f"{100.0 * done / total:5.1f} % ({now - start:.0f} s; Ctrl-C stops)",
                  file=sys.stderr, flush=True)
    return show


__all__ = ["progress", "BAG_BYTES_PER_SAMPLE", "MAX_RECORDED_SAMPLES", "MAX_SETTLE_REVOLUTIONS",
           "finite", "integer", "new_directory", "recorded_samples", "run_options",
           "writable_file"]
