#!/usr/bin/env python3
"""Evaluate the live diagnosis (rotor_rub_sim.diagnosis) against the simulator's ground
truth over a list of cases: by default the grid of parameter sets, rub configurations,
speeds and noise levels of rotor_rub_sim.studies.diagnosis_eval; ``--cases FILE`` takes
the cases from a JSON list instead (``--add-cases FILE``: after the grid).

``--rig``: the rig-fault grid instead (rotor_rub_sim.studies.rig_cases: every fault
and transducer effect of the rig at two levels, alone and with rub, on the twelve rotors
of RIG_ROTORS; tuning rotors default and table1, report-only the others, the package
default "calibrated" and three rotors drawn blind in round 10 and three in round 11
among them), one speed and noise level per case in turn (480 cases, a few minutes);
``--rig --full``: every
case at every speed and noise level (6 x more, for a quiet machine). ``--role tune``
(or ``report``): only the cases of that role's rotors, the same cases as in the whole
grid (a fast loop while tuning: look only at the tune rotors); the results then go to
``..._tune.json`` and no markdown unless ``--markdown`` is given; so do the results of
``--cases FILE`` (``..._cases_<FILE's stem>.json``).

Usage:
    .venv/bin/python scripts/evaluate_diagnosis.py            # full rub grid, 2 processes
    .venv/bin/python scripts/evaluate_diagnosis.py --quick    # a small rub grid
    nice .venv/bin/python scripts/evaluate_diagnosis.py --rig # the rig-fault grid
    .venv/bin/python scripts/evaluate_diagnosis.py --cases my_cases.json
Writes benchmarks/results/diagnosis_eval.json and docs/diagnosis_eval.md (with --rig:
benchmarks/results/diagnosis_rig_eval.json and docs/diagnosis_rig_eval.md).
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
from rotor_rub_sim.studies.diagnosis_eval import (  # noqa: E402
    RIG_ROTORS, ROLES, check_case, grid, run_case)
from rotor_rub_sim.studies.rig_cases import rig_grid  # noqa: E402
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


def output_paths(args) -> tuple[str, str | None]:
    """(json, markdown or None) of a run: the given ones, else the committed results of
    the whole grid; a part of the grid (``--role``) or a case file (``--cases``) is not
    the committed results: its own JSON beside them and no docs unless asked."""
    stem = "diagnosis_rig_eval" if args.rig else "diagnosis_eval"
    part = (f"_{args.role}" if args.role else "") + (
        f"_cases_{Path(args.cases).stem}" if args.cases else "")
    json_path = args.json or str(ROOT / f"benchmarks/results/{stem}{part}.json")
    markdown_path = args.markdown or (None if part else str(ROOT / f"docs/{stem}.md"))
    return json_path, markdown_path


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true", help="small grid (for a smoke run)")
    ap.add_argument("--rig", action="store_true",
                    help="the rig-fault grid (faults and transducer effects, twelve rotors)")
    ap.add_argument("--full", action="store_true",
                    help="with --rig: every case at every speed and noise level")
    ap.add_argument("--role", choices=("tune", "report"),
                    help="only the cases of this role (the same cases as in the whole grid)")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--window", type=int, default=DiagnosisConfig().window_revolutions)
    ap.add_argument("--location", choices=("rotor", "centre_shift"), default="rotor",
                    help="the diagnosis node's location_model (default: rotor)")
    ap.add_argument("--engine", action="append", default=[], metavar="NAME=VALUE",
                    help="a diagnosis setting for every grid case (e.g. rub_symptoms=1)")
    ap.add_argument("--cases", metavar="FILE", help="JSON list of cases instead of the grid")
    ap.add_argument("--add-cases", metavar="FILE", help="JSON list of cases after the grid")
    ap.add_argument("--json", help="output (default benchmarks/results/diagnosis_eval.json, "
                    "with --rig diagnosis_rig_eval.json)")
    ap.add_argument("--markdown", help="output (default docs/diagnosis_eval.md, with --rig "
                    "docs/diagnosis_rig_eval.md; none with --role or --cases)")
    args = ap.parse_args(argv)
    args.json, args.markdown = output_paths(args)
    if args.full and not args.rig:
        ap.error("--full: only with --rig (the rub grid is full without --quick)")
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
        elif args.rig:
            cases = [check_case({**c, "engine": dict(engine), "location": args.location})
                     for c in rig_grid(RIG_ROTORS, args.full, args.window, ROLES)]
        else:
            cases = grid(args.quick, args.window, args.location, engine)
        if args.add_cases:
            cases += _load_cases(args.add_cases)
        if args.role:
            cases = [c for c in cases if c["role"] == args.role]
    except ValueError as exc:
        ap.error(str(exc))
    wall0 = time.perf_counter()
    with ProcessPoolExecutor(max_workers=args.workers) as pool:
        rows = list(pool.map(run_case, cases, chunksize=4))
    wall = time.perf_counter() - wall0
    summary = summarise(rows)
    command = ("scripts/evaluate_diagnosis.py" + (" --quick" if args.quick else "")
               + (" --rig" if args.rig else "") + (" --full" if args.full else "")
               + (f" --role {args.role}" if args.role else "")
               + (f" --cases {args.cases}" if args.cases else "")
               + (f" --add-cases {args.add_cases}" if args.add_cases else "")
               + "".join(f" --engine {e}" for e in args.engine))
    meta = {"command": command, "cases": len(rows), "wall_s": wall, "workers": args.workers,
            "window": args.window, "location_model": args.location,
            "grid": "rig" if args.rig else ("cases" if args.cases else "rub")}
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
    if args.markdown:
        Path(args.markdown).write_text(markdown(summary, rows, meta), encoding="utf-8")
    print(f"wrote {args.json}" + (f" and {args.markdown}" if args.markdown else ""))
    return 0


def _pct(v) -> str:
    return "none" if v is None else f"{100 * v:.1f} %"


if __name__ == "__main__":
    sys.exit(main())
