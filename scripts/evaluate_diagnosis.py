#!/usr/bin/env python3
"""Evaluate the live diagnosis (rotor_rub_sim.diagnosis) against the simulator's ground
truth over a list of cases: by default the grid of parameter sets, rub configurations,
speeds and noise levels of rotor_rub_sim.studies.diagnosis_eval; ``--cases FILE`` takes
the cases from a JSON list instead (``--add-cases FILE``: after the grid).

Usage:
    .venv/bin/python scripts/evaluate_diagnosis.py            # full grid, 2 processes
    .venv/bin/python scripts/evaluate_diagnosis.py --quick    # a small grid
    .venv/bin/python scripts/evaluate_diagnosis.py --cases my_cases.json
Writes benchmarks/results/diagnosis_eval.json and docs/diagnosis_eval.md.
"""
from __future__ import annotations

import argparse
import json
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from rotor_rub_sim.diagnosis.config import DiagnosisConfig  # noqa: E402
from rotor_rub_sim.studies.diagnosis_eval import check_case, grid, run_case  # noqa: E402
from rotor_rub_sim.studies.diagnosis_report import markdown, summarise  # noqa: E402


def _load_cases(path: str) -> list[dict]:
    """The checked cases of a JSON file; ValueError naming the file and the problem."""
    try:
        data = json.loads(Path(path).read_text(encoding="utf-8"))
    except (OSError, ValueError) as exc:
        raise ValueError(f"--cases {path}: {exc}") from None
    if not isinstance(data, list):
        raise ValueError(f"--cases {path}: a JSON list of case dicts")
    try:
        return [check_case(c) for c in data]
    except ValueError as exc:
        raise ValueError(f"--cases {path}: {exc}") from None


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true", help="small grid (for a smoke run)")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--window", type=int, default=DiagnosisConfig().window_revolutions)
    ap.add_argument("--location", choices=("rotor", "centre_shift"), default="rotor",
                    help="the diagnosis node's location_model (default: rotor)")
    ap.add_argument("--engine", action="append", default=[], metavar="NAME=VALUE",
                    help="a diagnosis setting for every grid case (e.g. rub_symptoms=1)")
    ap.add_argument("--cases", metavar="FILE", help="JSON list of cases instead of the grid")
    ap.add_argument("--add-cases", metavar="FILE", help="JSON list of cases after the grid")
    ap.add_argument("--json", default=str(ROOT / "benchmarks/results/diagnosis_eval.json"))
    ap.add_argument("--markdown", default=str(ROOT / "docs/diagnosis_eval.md"))
    args = ap.parse_args(argv)
    if args.workers < 1:
        ap.error(f"--workers {args.workers}: at least 1")
    try:
        engine = {}
        for item in args.engine:
            name, sep, value = item.partition("=")
            if not sep:
                raise ValueError(f"--engine {item!r}: NAME=VALUE")
            engine[name] = json.loads(value) if value[:1] in "0123456789-." else value
        if args.cases:
            cases = _load_cases(args.cases)
        else:
            cases = grid(args.quick, args.window, args.location, engine)
        if args.add_cases:
            cases += _load_cases(args.add_cases)
    except ValueError as exc:
        ap.error(str(exc))
    wall0 = time.perf_counter()
    with ProcessPoolExecutor(max_workers=args.workers) as pool:
        rows = list(pool.map(run_case, cases, chunksize=4))
    wall = time.perf_counter() - wall0
    summary = summarise(rows)
    command = ("scripts/evaluate_diagnosis.py" + (" --quick" if args.quick else "")
               + "".join(f" --engine {e}" for e in args.engine))
    meta = {"command": command, "cases": len(rows), "wall_s": wall, "workers": args.workers,
            "window": args.window, "location_model": args.location}
    print(f"{sum(not r['in_probe_range'] for r in rows)} of {len(rows)} cases beyond the "
          "probe range (not scored)")
    for name, s in summary.items():
        det = s["detection"]
        fig = s["classes"]["figures"]
        print(f"{name:13s} cases {s['cases']:4d}  recall {100 * det['recall']:5.1f} %  "
              f"false alarms {100 * det['false_alarm_rate']:4.1f} %  exact location "
              f"{100 * s['location_exact']:5.1f} %  motion agreement "
              f"{100 * s['motion_agreement']:5.1f} % of {s['motion_steady_disc_cases']} "
              f"(exact x,y {100 * s['motion_agreement_exact_xy']:5.1f} %)  healthy false "
              f"alarms {_pct(fig['healthy_false_alarms'])}")
    print(f"{len(rows)} cases in {wall:.1f} s")
    Path(args.json).parent.mkdir(parents=True, exist_ok=True)
    with open(args.json, "w", encoding="utf-8") as fh:
        json.dump({"meta": meta, "summary": summary, "cases": rows}, fh, indent=1, default=float)
    Path(args.markdown).write_text(markdown(summary, rows, meta), encoding="utf-8")
    print(f"wrote {args.json} and {args.markdown}")
    return 0


def _pct(v) -> str:
    return "none" if v is None else f"{100 * v:.1f} %"


if __name__ == "__main__":
    sys.exit(main())
