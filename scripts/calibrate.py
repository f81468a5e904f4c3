#!/usr/bin/env python
"""Calibrate the reconstructed rotor parameters against the paper's §3 claims (issues 7, 19).

    calibrate.py search [--budget N] [--workers N | --scheduler ADDR] [--hours H]
        resumable CMA-ES (IPOP restarts, both contact laws) over the plausible box;
        every candidate is appended to <state>/candidates.jsonl, the optimiser state
        to <state>/state.pkl; run it again to continue where it stopped
    calibrate.py pareto        per-claim scores -> Pareto front of claims met (json + PNG)
    calibrate.py export ID     write candidate ID of the search as a parameter yaml
    calibrate.py verify [--params YAML] [--quick]
        fine verification of one set (run-up / coast-down, parameter studies, panels,
        sensitivity, the printed-law alternative P) -> benchmarks/results/calibration.json

The search code is :mod:`rotor_rub_sim.studies.calibration`; docs/calibration.md says what
was found. Run long commands under ``nice -n 19`` on a shared machine.
"""
from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

CALIBRATED = ROOT / "rotor_rub_sim" / "data" / "calibrated.yaml"
RESULTS = ROOT / "benchmarks" / "results"
STATE_DIR = RESULTS / "calibration_cmaes"
FIGURES = ROOT / "docs" / "figures"

HOW = """Model parameters of the dual-disc rotor, SI units (same schema as table1.yaml):
candidate {cid} of the calibration search (scripts/calibrate.py search, issue 19),
written by `scripts/calibrate.py export {cid}`. Search-grid score {score:.2f}; claims met
on the search grid: {met}. Forward critical speeds (no contact): {crit} rad/s.
Verify it with `scripts/calibrate.py verify --params THIS_FILE` (docs/calibration.md)."""


def _executor(args):
    """A Dask client on a LocalCluster of --workers processes, or on --scheduler."""
    if args.workers <= 1 and not args.scheduler:
        return None, None
    from distributed import Client, LocalCluster
    from rotor_rub_sim.studies.executors import make_executor
    if args.scheduler:
        client = Client(args.scheduler)
        cluster = None
    else:
        # loopback only, and ports the OS picks (other clusters may run on this machine)
        cluster = LocalCluster(n_workers=args.workers, threads_per_worker=1, processes=True,
                               host="127.0.0.1", scheduler_port=0, dashboard_address=":0")
        client = Client(cluster)
    return make_executor(None, None, client), (client, cluster)


def cmd_search(args) -> int:
    import signal
    from rotor_rub_sim.studies.calibration.optimiser import run_search
    # a kill ends the run through the finally below (cluster closed); what was evaluated is
    # already in candidates.jsonl and the next run resumes from it
    signal.signal(signal.SIGTERM, lambda *_: sys.exit(143))
    executor, own = _executor(args)
    inflight = args.workers
    if args.scheduler:
        inflight = max(1, sum(w.get("nthreads", 1) for w in
                              own[0].scheduler_info()["workers"].values()))
    try:
        summary = run_search(args.state, args.budget, executor=executor, workers=inflight,
                             seed=args.seed, restart_evals=args.restart_evals,
                             stop_after=None if args.hours is None else 3600.0 * args.hours)
    finally:
        if own is not None:
            own[0].close()
            if own[1] is not None:
                own[1].close()
    print(json.dumps(summary, indent=1, default=str))
    return 0


def cmd_pareto(args) -> int:
    from rotor_rub_sim.studies.calibration import pareto
    from rotor_rub_sim.studies.calibration.optimiser import read_candidates
    recs = list(read_candidates(args.state).values())
    # the first pass (issue 7), ids "p1-<index>-<stage>" (its stages: random, seed, es0-es4)
    first = [dict(r, id=f"p1-{i}-{r['stage']}") for i, r in enumerate(
        json.loads((RESULTS / "calibration_search.json").read_text())["candidates"])]
    out = pareto.report(recs, first_pass=first)
    both = [r for r in recs if pareto.usable(r)] + [r for r in first if pareto.usable(r)]
    fig = pareto.figure(both, out["with_first_pass"]["met_front"], args.figure)
    out["figure"] = str(Path(fig).relative_to(ROOT)) if Path(fig).is_relative_to(ROOT) else fig
    args.output.write_text(json.dumps(out, indent=1, ensure_ascii=False))
    print(pareto.markdown_table(out))
    print()
    print(pareto.markdown_table(out["with_first_pass"]))
    print(f"-> {args.output}, {fig}", file=sys.stderr)
    return 0


def cmd_export(args) -> int:
    from rotor_rub_sim.core.params import apply_overrides, table1_params
    from rotor_rub_sim.studies.calibration.optimiser import read_candidates
    from rotor_rub_sim.studies.calibration.space import overrides
    from rotor_rub_sim.studies.calibration.verify import write_yaml
    recs = read_candidates(args.state)
    if args.id not in recs:
        print(f"export: no candidate {args.id!r} in {args.state / 'candidates.jsonl'}",
              file=sys.stderr)
        return 2
    r = recs[args.id]
    p = apply_overrides(table1_params(), overrides(r["x"], r["law"]))
    write_yaml(p, args.output, HOW.format(cid=args.id, score=r["score"],
                                          met=", ".join(r.get("met", [])) or "none",
                                          crit=", ".join(f"{c:.0f}" for c in
                                                         r.get("critical_speeds", []))))
    print(f"-> {args.output}", file=sys.stderr)
    return 0


def cmd_verify(args) -> int:
    from rotor_rub_sim.core.fe import RotorModel
    from rotor_rub_sim.core.modal import critical_speeds
    from rotor_rub_sim.core.params import apply_overrides, load_params, table1_params
    from rotor_rub_sim.studies.calibration.scoring import PANEL_SPEEDS, sweep, table
    from rotor_rub_sim.studies.calibration.space import SEEDS, overrides
    from rotor_rub_sim.studies.calibration.verdicts import _bands, verdicts
    from rotor_rub_sim.studies.calibration.verify import VERIFY, sensitivity, verify
    from rotor_rub_sim.studies.sweep import parse_speeds
    quick = args.quick
    t_all = time.perf_counter()
    suffix = "_quick" if quick else ""
    # --quick exercises the pipeline without touching the shipped figures
    fig_dir = Path(tempfile.gettempdir()) / "rotor_rub_sim_calibration_quick" if quick else FIGURES
    p = load_params(args.params)
    timing = {}
    t0 = time.perf_counter()
    ver = verify(p, quick, studies=True, figures=not args.no_figures, fig_dir=fig_dir)
    timing["verify_s"] = time.perf_counter() - t0
    if not quick:
        # the printed-Eq.-1 alternative (seed P): evidence for the trade-off
        t0 = time.perf_counter()
        xp, lawp = SEEDS[1]
        pa = apply_overrides(table1_params(), overrides(xp, lawp))
        cfg = VERIFY["full"]
        grid = sorted(set(parse_speeds(cfg["study_grid"])) | set(PANEL_SPEEDS))
        ta = table(sweep(pa, grid, mode="runup", settle=cfg["settle"],
                         settle_carry=cfg["settle_carry"], revolutions=cfg["revolutions"]))
        ver["alternative_printed"] = {
            "knobs": xp, "law": lawp,
            "critical_speeds": critical_speeds(RotorModel.from_params(pa), 2, 3000.0),
            "bands": {d: _bands(ta, k) for d, k in (("compressor", "c"), ("turbine", "t"))},
            "claims": verdicts(ta, {})}
        timing["alternative_s"] = time.perf_counter() - t0
        if not args.no_sensitivity:
            t0 = time.perf_counter()
            ver["sensitivity"] = sensitivity(p)
            timing["sensitivity_s"] = time.perf_counter() - t0
    timing["total_s"] = time.perf_counter() - t_all
    ver["timing_total"] = timing
    ver["params"] = p
    out = args.output or RESULTS / f"calibration{suffix}.json"
    out.write_text(json.dumps(ver, indent=1, ensure_ascii=False, default=float))
    for c in ver["claims"]:
        print(f"claim {c['claim']}: {c['verdict']:7s} {c['ours']}")
    print(f"total {timing['total_s']:.0f} s  {timing}  -> {out}")
    return 0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter,
                                 epilog=__doc__.split("\n\n", 1)[1])
    sub = ap.add_subparsers(dest="cmd", required=True)
    s = sub.add_parser("search", help="run or resume the CMA-ES search")
    s.add_argument("--budget", type=int, default=10000,
                   help="stop when this many candidates in all are evaluated (default 10000)")
    s.add_argument("--workers", type=int, default=1,
                   help="Dask LocalCluster worker processes (1: this process)")
    s.add_argument("--scheduler", default=None, help="a Dask scheduler address instead")
    s.add_argument("--hours", type=float, default=None,
                   help="stop submitting after this wall time (counted once the workers are "
                        "up; candidates in flight are finished)")
    s.add_argument("--seed", type=int, default=7, help="seed of a fresh search")
    s.add_argument("--restart-evals", type=int, default=300,
                   help="evaluations of the first restart of a fresh search (doubles with "
                        "the population)")
    s.set_defaults(fn=cmd_search)
    s = sub.add_parser("pareto", help="Pareto front of claims met over the search log")
    s.add_argument("--output", type=Path, default=RESULTS / "calibration_pareto.json")
    s.add_argument("--figure", type=Path, default=FIGURES / "calibration_pareto.png")
    s.set_defaults(fn=cmd_pareto)
    s = sub.add_parser("export", help="write one search candidate as a parameter yaml")
    s.add_argument("id", help="candidate id, e.g. r0g3i5")
    s.add_argument("--output", type=Path, required=True)
    s.set_defaults(fn=cmd_export)
    s = sub.add_parser("verify", help="fine verification of one parameter set")
    s.add_argument("--params", type=Path, default=CALIBRATED)
    s.add_argument("--quick", action="store_true", help="coarse grids (about a minute)")
    s.add_argument("--no-figures", action="store_true")
    s.add_argument("--no-sensitivity", action="store_true")
    s.add_argument("--output", type=Path, default=None)
    s.set_defaults(fn=cmd_verify)
    for s in sub.choices.values():
        s.add_argument("--state", type=Path, default=STATE_DIR,
                       help=f"search directory (default {STATE_DIR.relative_to(ROOT)})")
    args = ap.parse_args(argv)
    return args.fn(args)


if __name__ == "__main__":
    sys.exit(main())
