#!/usr/bin/env python3
"""In-process CPU time of one DiagnosisEngine.result() at the node's 2 Hz, without ROS
(for when benchmarks/bench_diagnosis.py cannot run the node on a shared machine).

``record FILE``: simulate 14 s of 10 kHz data after 150 settling revolutions (the first
calibration pass's rotor, data/calibrated_first_pass.yaml, on which the diagnosis was
tuned; both convex points active) at 250 and 460 rad/s and store the 100-sample blocks
(npz). ``measure FILE [--label L]``: feed them, with 0.5 um probe noise, to a default
DiagnosisEngine (noise_floor 0.5 um) of the tree on PYTHONPATH and print, per speed, the
CPU time (time.process_time) of the last 20 evaluations (p50, max) and 2 x their mean
(the share of a core the evaluations alone take at 2 Hz; not the node's receiving). Two
trees are compared by measuring the same FILE with each, interleaved.

    PYTHONPATH=. .venv/bin/python benchmarks/bench_diagnosis_inprocess.py record /tmp/b.npz
    PYTHONPATH=/path/to/tree .venv/bin/python benchmarks/bench_diagnosis_inprocess.py \\
        measure /tmp/b.npz --label new
"""
from __future__ import annotations

import argparse
import json
import math
import sys
import time

import numpy as np

SPEEDS = (250.0, 460.0)
FS = 10_000.0
BLOCKS = 1400                 # 14 s of 100-sample blocks
FIELDS = ("t", "probes", "keyphasor", "accel", "speed", "theta")


def record(path: str) -> None:
    from rotor_rub_sim.core.params import first_pass_params
    from rotor_rub_sim.core.simulator import Simulator
    out = {}
    for speed in SPEEDS:
        sim = Simulator(first_pass_params(), speed, FS)
        sim.advance(int(150 * 2 * math.pi / speed * FS), record=False)
        for i in range(BLOCKS):
            b = sim.advance(100)
            for f in FIELDS:
                out[f"{speed:g}/{i}/{f}"] = getattr(b, f)
    np.savez_compressed(path, **out)


class _Block:
    def __init__(self, fields: dict):
        self.__dict__.update(fields)

    def __len__(self) -> int:
        return len(self.t)


def measure(path: str) -> dict:
    from rotor_rub_sim.diagnosis.engine import DiagnosisConfig, DiagnosisEngine, feed_block
    from rotor_rub_sim.wire.frames import ProbeNoise
    data = np.load(path)
    out = {}
    for speed in SPEEDS:
        eng = DiagnosisEngine(DiagnosisConfig(noise_floor=0.5e-6))
        noise = ProbeNoise(0.5e-6, seed=1)
        cpu, t0, nxt, res = [], None, 0.5, None
        for i in range(BLOCKS):
            b = _Block({f: data[f"{speed:g}/{i}/{f}"] for f in FIELDS})
            feed_block(eng, b, noise)
            t0 = b.t[0] if t0 is None else t0
            if b.t[-1] - t0 >= nxt:
                c = time.process_time()
                res = eng.result()
                cpu.append(time.process_time() - c)
                nxt += 0.5
        last = np.array(cpu[-20:]) * 1e3
        out[f"{speed:g}"] = {"n": int(last.size), "p50_ms": float(np.median(last)),
                             "max_ms": float(last.max()),
                             "cpu_at_2hz": float(2 * last.mean() / 1e3),
                             "rub": list(res.rub.discs) if res else []}
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter,
                                 epilog=__doc__.split("\n\n", 1)[1])
    sub = ap.add_subparsers(dest="cmd", required=True)
    r = sub.add_parser("record", help="simulate and store the blocks")
    r.add_argument("file")
    m = sub.add_parser("measure", help="CPU per evaluation of the tree on PYTHONPATH")
    m.add_argument("file")
    m.add_argument("--label", default="")
    args = ap.parse_args(argv)
    if args.cmd == "record":
        record(args.file)
        print(f"wrote {args.file}")
    else:
        print(json.dumps({"label": args.label, "by_speed_rad_s": measure(args.file)}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
