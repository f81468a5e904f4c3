#!/usr/bin/env python3
"""The README's "for ROS users" picture, from any bag of the rig (e.g. one recorded with
``ros2 launch rotor_rub_sim rig.launch.py record:=true``): disc orbits from the probe
blocks, convex-point normal forces, and the last /diagnostics status of each node.

    .venv/bin/python scripts/ros_figure.py BAG docs/figures/ros_launch_bag.png
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from rotor_rub_sim.bag import bag_info, read_bag  # noqa: E402
from rotor_rub_sim.wire import messages as m  # noqa: E402

LEVELS = {0: "OK", 1: "WARN", 2: "ERROR", 3: "STALE"}


def _columns(bag, key):
    blocks = [m.decode_block(key, x.data)[1] for x in read_bag(bag, topics=[key])]
    return {name: np.concatenate([b[name] for b in blocks]) for name in blocks[0]}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 epilog=__doc__.split("\n\n", 1)[1],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("bag", type=Path, help="a bag directory or .mcap file of the rig")
    ap.add_argument("out", type=Path, help="PNG to write")
    a = ap.parse_args(argv)
    bag, out = a.bag, a.out
    probes, forces = _columns(bag, "probes"), _columns(bag, "contact_forces")
    status = {}
    for x in read_bag(bag, topics=["diagnostics"]):
        for s in m.decode("diagnostics", x.data).status:
            level = s.level[0] if isinstance(s.level, (bytes, bytearray)) else int(s.level)
            status[s.name] = f"{s.name} [{s.hardware_id}]: {LEVELS.get(level, level)} {s.message}"
    info = bag_info(bag)
    fig = plt.figure(figsize=(11, 6.2))
    grid = fig.add_gridspec(2, 3, height_ratios=[3, 1.1])
    tail = probes["t"] > probes["t"][-1] - 0.5
    for i, disc in enumerate(("compressor", "turbine")):
        ax = fig.add_subplot(grid[0, i])
        ax.plot(probes[f"x_{disc}"][tail] * 1e6, probes[f"y_{disc}"][tail] * 1e6, lw=0.6)
        ax.set_title(f"{disc} disc orbit (last 0.5 s)\n/rotor/probes, frame rotor")
        ax.set_xlabel("x [um]")
        ax.set_ylabel("y [um]")
        ax.set_aspect("equal", "datalim")
    ax = fig.add_subplot(grid[0, 2])
    recent = forces["t"] > forces["t"][-1] - 0.1
    for j in (1, 2):
        ax.plot(forces["t"][recent], forces[f"normal_{j}"][recent], lw=0.8, label=f"point {j}")
    ax.set_title("convex-point normal force\n/rotor/contact/forces")
    ax.set_xlabel("simulated time [s]")
    ax.set_ylabel("N")
    ax.legend(fontsize=8)
    text = fig.add_subplot(grid[1, :])
    text.axis("off")
    lines = ["/diagnostics (last status of each):"] + [status[k] for k in sorted(status)]
    text.text(0.0, 1.0, "\n".join(lines), va="top", family="monospace", fontsize=8.5)
    fig.suptitle(f"{bag.name}: {info.message_count} messages, {info.duration_ns / 1e9:.1f} s, "
                 f"{len(info.topics)} topics incl. /tf_static", fontsize=11)
    fig.tight_layout()
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=90)
    print(f"-> {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
