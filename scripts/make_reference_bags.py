#!/usr/bin/env python3
"""Write the reference bags under bags/reference/<name>/ by direct recording.

Each bag is what ``rotor_recorder`` would record from ``rotor_sim`` with the
package default parameters (data/calibrated.yaml), probe noise off: the simulator is advanced in
100-sample blocks (10 kHz, 100 Hz publish rate) after settling 100 revolutions
at the start speed, and every block goes through the node's FrameBuilder into
a zstd-compressed rosbag2/MCAP bag (``rotor_rub_sim.bag.direct.record_run``).
The parameters, the settle length and the speed profile are stored in the
bags' custom_data, so the tests can re-run the same trajectory in the core.

    .venv/bin/python scripts/make_reference_bags.py [--only NAME ...] [--force]

Deterministic: the same code and parameters give the same messages.
"""
from __future__ import annotations

import argparse
import shutil
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from rotor_rub_sim.core.params import default_params  # noqa: E402
from rotor_rub_sim.bag.info import bag_info  # noqa: E402
from rotor_rub_sim.bag.direct import SpeedProfile, record_run  # noqa: E402

OUT = REPO / "bags" / "reference"
SETTLE_REVOLUTIONS = 100
STEADY_SECONDS = 1.0
#: name -> speed profile (rad/s; a ramp FROM:TO:RATE in rad/s^2)
REFERENCE = {
    "steady_250": SpeedProfile.constant(250.0, STEADY_SECONDS),
    "steady_470": SpeedProfile.constant(470.0, STEADY_SECONDS),
    "steady_550": SpeedProfile.constant(550.0, STEADY_SECONDS),
    "steady_650": SpeedProfile.constant(650.0, STEADY_SECONDS),
    "steady_730": SpeedProfile.constant(730.0, STEADY_SECONDS),
    "runup_200_800": SpeedProfile.parse_ramp("200:800:400"),
}


def make(name: str, force: bool = False) -> Path:
    """Write one reference bag (replacing it with ``force``)."""
    path = OUT / name
    if path.exists():
        if not force:
            print(f"{name}: exists (use --force to rewrite)")
            return path
        shutil.rmtree(path)
    OUT.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    stats = record_run(default_params(), path, REFERENCE[name],
                       settle_revolutions=SETTLE_REVOLUTIONS, compression="zstd",
                       custom_data={"rotor_rub_sim.reference": name})
    size = bag_info(path).size_bytes
    print(f"{name}: {stats.messages} messages, {stats.simulated_s:.2f} s simulated, "
          f"{size / 1e6:.2f} MB, {time.perf_counter() - t0:.1f} s")
    return path


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--only", nargs="*", choices=sorted(REFERENCE), help="bags to write")
    ap.add_argument("--force", action="store_true", help="rewrite existing bags")
    args = ap.parse_args(argv)
    for name in args.only or REFERENCE:
        make(name, args.force)
    total = sum(f.stat().st_size for f in OUT.rglob("*") if f.is_file())
    print(f"bags/reference: {total / 1e6:.2f} MB in all")
    return 0


if __name__ == "__main__":
    sys.exit(main())
