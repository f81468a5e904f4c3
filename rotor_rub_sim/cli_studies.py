"""``rotor-rub-sim sweep``, ``reproduce`` and ``dataset``: the studies on the core
(speed / parameter sweeps, the paper's figures, labelled datasets)."""
from __future__ import annotations

import json
import math
import sys
from pathlib import Path

from . import cli_input
from .cli_common import _add_params_args, _add_run_args, _floats, _ints, _load, _names
from .core.params import ParamError
from .studies.dataset_grid import FAULT_SCENARIOS, RUBS, TRANSDUCER_SETUPS


# ---- sweep ---------------------------------------------------------------------------
def cmd_sweep(args) -> int:
    from rotor_rub_sim.studies.sweep import SweepDefinition, parse_axis, parse_speeds, run_sweep
    p = _load(args)
    out = Path(args.out)
    if out.suffix != ".npz":
        raise ParamError("--out", str(out), "must end in .npz")
    cli_input.writable_file("--out", out)
    speeds = parse_speeds(args.speeds)
    if speeds and all(math.isfinite(v) and v > 0 for v in speeds):
        cli_input.recorded_samples("--revolutions", args.revolutions,
                                   args.revolutions * 2 * math.pi / min(speeds),
                                   args.sample_rate, " per sweep point")
    axes = tuple(parse_axis(a) for a in (args.param, args.param2) if a)
    definition = SweepDefinition(
        speeds=tuple(speeds), axes=axes, mode=args.mode,
        settle=args.settle, settle_carry=args.settle_carry if args.settle_carry is not None
        else min(args.settle, 150.0), revolutions=args.revolutions,
        sample_rate=args.sample_rate, chunks=args.chunks,
        elements_per_segment=args.elements_per_segment)
    res = run_sweep(definition, p, out, workers=args.workers, scheduler=args.scheduler,
                    progress=not args.no_progress, restart=args.restart)
    plots_made = []
    if args.plot:
        from rotor_rub_sim.plots import figures as plots
        B, N1, N2, _ = res.shape
        for i1 in range(N1):
            for i2 in range(N2):
                tag = "".join(f"_{a.name}={a.labels[i]}" for a, i in zip(axes, (i1, i2)))
                fig = plots.bifurcation_figure(res, i1=i1, i2=i2, title=tag.strip("_") or None,
                                               marker_size=1.0 if res.shape[3] > 100 else 6.0)
                path = Path(args.plot) / f"bifurcation{tag.replace('/', '_')}.png"
                plots_made.append(str(plots.save(fig, path)))
                plots_made += [str(p) for p in _sweep_machinery_plots(res, i1, i2, tag,
                                                                      Path(args.plot))]
    summary = res.summary()
    summary["out"] = str(out)
    summary["plots"] = plots_made
    if args.json:
        print(json.dumps(summary, ensure_ascii=False))
        return 0
    t = summary["timing"]
    print(f"{t['points']} points in {t['wall_s']:.1f} s ({t['points_per_s'] or 0:.2f} points/s, "
          f"realtime factor {t['realtime_factor_per_core']:.0f} per core) -> {out}")
    for case in summary["cases"]:
        name = ", ".join(f"{k}={v}" for k, v in case.items()
                         if k not in ("bands", "peak_force_N", "faults"))
        print(f"  {name}")
        for disc, bands in case["bands"].items():
            print(f"    {disc:10s} " + "; ".join(bands))
        for pk in case["peak_force_N"]:
            print(f"    point {pk['point']} ({pk['disc']}): peak {pk['max']:.1f} N "
                  f"at {pk['at_speed']:g} rad/s")
    for path in plots_made:
        print(f"  plot -> {path}")
    return 0


def _sweep_machinery_plots(res, i1: int, i2: int, tag: str, out: Path) -> list:
    """Bode, polar, shaft-centreline and full-spectrum cascade plots of one sweep case,
    per branch."""
    from rotor_rub_sim.plots import figures as plots
    from rotor_rub_sim.plots.machinery import (bode_figure, centreline_figure,
                                               full_cascade_figure, polar_figure)
    if res.shape[3] < 2:
        return []
    clear = {}
    for cp in res.case_params(i1, i2)["contact"]["convex_points"]:
        clear.setdefault(cp["disc"], cp["clearance"])
    made = []
    for b, branch in enumerate(res.branches):
        speeds, vec, mean, names = res.one_x(b, i1, i2)
        label = f"{branch}{tag.replace('_', ' ')}"
        name = f"{branch}{tag.replace('/', '_')}"
        for kind, fig in (("bode", bode_figure(speeds, vec, names, title=f"Bode, {label}")),
                          ("polar", polar_figure(speeds, vec, names, title=f"polar 1X, {label}")),
                          ("centreline", centreline_figure(speeds, mean, names, clear,
                                                           title=f"shaft centreline, {label}")),
                          ("full_cascade", full_cascade_figure(
                              {d: res.full_cascade(d, b, i1, i2) for d in res.discs},
                              title=f"full-spectrum cascade, {label}"))):
            made.append(plots.save(fig, out / f"{kind}_{name}.png"))
    return made


# ---- reproduce -----------------------------------------------------------------------
def cmd_reproduce(args) -> int:
    from rotor_rub_sim.studies.sweep import parse_speeds
    from rotor_rub_sim.studies.reproduce import reproduce
    p = _load(args)
    speeds = parse_speeds(args.speeds) if args.speeds else None
    summary = reproduce(args.out, p, quick=args.quick, speeds=speeds, mode=args.mode,
                        workers=args.workers, scheduler=args.scheduler,
                        progress=not args.no_progress, restart=args.restart)
    if args.json:
        print(json.dumps(summary, ensure_ascii=False))
        return 0
    for e in summary["studies"]:
        for branch, b in e["branches"].items():
            print(f"{e['figure']:8s} {e['title']} [{branch}]")
            for disc, bands in b["bands"].items():
                print(f"    {disc:10s} " + "; ".join(bands))
    print(f"report -> {Path(args.out) / 'report.md'} ({summary['timing']['total_s']:.1f} s)")
    return 0


# ---- dataset -------------------------------------------------------------------------
def cmd_dataset(args) -> int:
    from rotor_rub_sim.studies.dataset import DatasetDefinition, DatasetError, build_dataset
    from rotor_rub_sim.studies.sweep import parse_speeds
    p = _load(args)
    definition = DatasetDefinition(
        speeds=tuple(parse_speeds(args.speeds)), faults=_names(args.faults),
        rubs=_names(args.rubs), transducers=_names(args.transducers),
        unbalance_scales=tuple(args.unbalance_scales), noise_std=tuple(args.noise_std),
        seeds=tuple(args.seeds), window_samples=args.window,
        windows_per_run=args.windows, settle=args.settle, sample_rate=args.sample_rate)
    try:
        manifest = build_dataset(definition, p, args.out, workers=args.workers,
                                 scheduler=args.scheduler, progress=not args.no_progress,
                                 restart=args.restart)
    except DatasetError as exc:
        print(f"rotor-rub-sim: error: {exc}", file=sys.stderr)
        return 1
    s = manifest["sessions"][-1]
    info = {"out": str(args.out), "runs": len(manifest["runs"]), "windows": manifest["windows"],
            "complete": manifest["complete"], "computed_runs": s["computed_runs"],
            "resumed_runs": s["resumed_runs"], "wall_s": s["wall_s"]}
    if args.json:
        print(json.dumps(info))
        return 0
    print(f"{info['windows']} windows from {info['runs']} runs ({info['computed_runs']} "
          f"computed, {info['resumed_runs']} resumed) in {info['wall_s']:.1f} s -> {args.out} "
          "(manifest.json, windows/, labels/)")
    return 0


def add_parsers(sub) -> None:
    """The sweep, reproduce and dataset subcommands."""
    sp = sub.add_parser("sweep", help="speed / parameter sweep (bifurcation data), resumable")
    _add_params_args(sp)
    sp.add_argument("--speeds", required=True,
                    help="rad/s: START:STOP:STEP (STOP included) or a comma list")
    sp.add_argument("--param", metavar="PATH=v1,v2,...",
                    help="first parameter axis, a dotted path and its values")
    sp.add_argument("--param2", metavar="PATH=v1,v2,...", help="second parameter axis")
    sp.add_argument("--mode", choices=("independent", "runup", "coastdown", "updown"),
                    default="independent",
                    help="independent points, or state carried along the speed axis "
                         "(runup, coastdown, or both: updown)")
    sp.add_argument("--settle", type=float, default=300,
                    help="revolutions to settle from a fresh start")
    sp.add_argument("--settle-carry", type=float, default=None,
                    help="revolutions to settle after a speed step with carried state "
                         "(default min(settle, 150))")
    sp.add_argument("--revolutions", type=float, default=300, help="revolutions recorded")
    sp.add_argument("--sample-rate", type=float, default=10_000.0, help="Hz")
    sp.add_argument("--chunks", type=int, default=1,
                    help="split the run-up into this many contiguous chains (each starts "
                         "fresh), to use more cores on a single speed axis")
    sp.add_argument("--out", required=True, help="result file (.npz)")
    sp.add_argument("--plot", metavar="DIR", help="also write bifurcation diagrams (PNG) here")
    _add_run_args(sp)
    sp.set_defaults(func=cmd_sweep)

    sp = sub.add_parser("reproduce", help="the paper's Figs. 7-19, a Markdown + JSON report",
                        description="One run-up sweep over the paper's studies, then its "
                        "figures: per study the two bifurcation diagrams (compressor and "
                        "turbine disc, Poincaré y against 200-800 rad/s) beside the paper's "
                        "description of each speed band and the labels this run gives there; "
                        "responses, impact forces, Campbell diagram; report.md / report.json. "
                        "A finished OUT/sweep.npz of the same grid and parameters is reused "
                        "(figures and report redrawn, nothing recomputed; --restart "
                        "recomputes).")
    _add_params_args(sp)
    sp.add_argument("--out", required=True, help="output directory")
    sp.add_argument("--quick", action="store_true",
                    help="coarse grid, few revolutions (tests/CI); default: 200-800 rad/s "
                         "in 1 rad/s steps")
    sp.add_argument("--speeds", help="override the speed grid (START:STOP:STEP or list)")
    sp.add_argument("--mode", choices=("runup", "coastdown", "updown", "independent"),
                    default="runup")
    _add_run_args(sp)
    sp.set_defaults(func=cmd_reproduce)

    sp = sub.add_parser("dataset", help="labelled windows over a grid of scenarios "
                        "(Parquet + manifest), resumable")
    _add_params_args(sp)
    sp.add_argument("--out", required=True, help="dataset directory")
    sp.add_argument("--speeds", required=True,
                    help="rad/s: START:STOP:STEP (STOP included) or a comma list")
    sp.add_argument("--faults", default=",".join(FAULT_SCENARIOS),
                    help=f"comma list of rotor fault scenarios: {', '.join(FAULT_SCENARIOS)} "
                         "(default: all)")
    sp.add_argument("--rubs", default="none,both",
                    help=f"comma list of rub conditions, each with every fault: "
                         f"{', '.join(RUBS)} (default: none,both)")
    sp.add_argument("--transducers", default="ideal",
                    help=f"comma list of transducer setups: {', '.join(TRANSDUCER_SETUPS)} "
                         "(default: ideal)")
    sp.add_argument("--unbalance-scales", type=_floats, default=[1.0],
                    help="factors on both discs' eccentricity, comma-separated (default 1)")
    sp.add_argument("--noise-std", type=_floats, default=[0.0],
                    help="probe noise levels, m, comma-separated (default 0)")
    sp.add_argument("--seeds", type=_ints, default=[0],
                    help="probe-noise seeds, comma-separated integers (default 0)")
    sp.add_argument("--window", type=int, default=4096, help="samples per window")
    sp.add_argument("--windows", type=int, default=4, help="windows per run and noise/seed")
    sp.add_argument("--settle", type=float, default=200, help="revolutions before the windows")
    sp.add_argument("--sample-rate", type=float, default=10_000.0, help="Hz")
    _add_run_args(sp)
    sp.set_defaults(func=cmd_dataset)
