#!/usr/bin/env python3
"""Draw report-only rig rotors blind for the diagnosis evaluation (issue 13): a seeded
base among (default, table1, calibrated), then each support's stiffness x U(0.6, 1.6)
and damping x U(0.6, 1.5), each disc's mass x U(0.85, 1.2) and eccentricity
x U(0.8, 1.25), each clearance U(15, 30) um and the friction U(0.1, 0.3), in that order,
3 significant digits (inertias as the base's). Prints the PARAMETER_SETS entries for
rotor_rub_sim/studies/diagnosis_eval.py; they are committed before any diagnosis runs
on them (round 11: ``--seed 20261222 --first 4``, fresh 4 - fresh 6).

    .venv/bin/python scripts/draw_fresh_rotors.py --seed 20261222 --first 4 --count 3
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from rotor_rub_sim.studies.diagnosis_eval import BASES  # noqa: E402

BASE_NAMES = ("default", "table1", "calibrated")


def _sig3(v: float) -> float:
    return float(f"{v:.3g}")


def draw(seed: int, count: int) -> list[tuple[str, dict]]:
    """[(base, overrides)] of ``count`` rotors from numpy's default_rng(seed)."""
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(count):
        base = BASE_NAMES[int(rng.integers(len(BASE_NAMES)))]
        p = BASES[base]()
        o = {}
        for i, s in enumerate(p["supports"]):
            o[f"supports.{i}.stiffness"] = _sig3(s["stiffness"] * rng.uniform(0.6, 1.6))
            o[f"supports.{i}.damping"] = _sig3(s["damping"] * rng.uniform(0.6, 1.5))
        for disc in ("compressor", "turbine"):
            d = p["discs"][disc]
            o[f"discs.{disc}.mass"] = _sig3(d["mass"] * rng.uniform(0.85, 1.2))
            o[f"discs.{disc}.eccentricity"] = _sig3(d["eccentricity"] * rng.uniform(0.8, 1.25))
        for j in range(len(p["contact"]["convex_points"])):
            o[f"contact.convex_points.{j}.clearance"] = _sig3(rng.uniform(15e-6, 30e-6))
        o["contact.friction"] = _sig3(rng.uniform(0.1, 0.3))
        out.append((base, o))
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--seed", type=int, required=True)
    ap.add_argument("--first", type=int, default=1, help="number of the first rotor's name")
    ap.add_argument("--count", type=int, default=3)
    args = ap.parse_args(argv)
    if args.count < 1:
        ap.error(f"--count {args.count}: at least 1")
    for k, (base, o) in enumerate(draw(args.seed, args.count)):
        print(f'    "fresh {args.first + k}": ({base!r}, {o!r}),'.replace("'", '"'))
    return 0


if __name__ == "__main__":
    sys.exit(main())
