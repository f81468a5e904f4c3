"""``rotor-rub-sim``: the command-line face of the core.

Subcommands print JSON with ``--json`` (a contract other tools parse: extend it,
don't change it) or a readable table. A bad parameter prints one line naming the
key, the value and the allowed range, and exits with code 2 before anything is
written.
"""
from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

import numpy as np

from .core.params import ParamError, apply_overrides, default_params_path, load_params

EXIT_BAD_INPUT = 2


def _floats(text: str) -> list[float]:
    try:
        return [float(s) for s in text.split(",") if s.strip()]
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r}: expected comma-separated numbers") from None


def _ints(text: str) -> list[int]:
    try:
        return [int(s) for s in text.split(",") if s.strip()]
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r}: expected comma-separated integers") from None


def _load(args) -> dict:
    p = load_params(args.params or default_params_path())
    if getattr(args, "set", None):
        p = apply_overrides(p, args.set)
    return p


def params_help() -> str:
    """The model parameters ``--set`` accepts, one line each, from the schema."""
    from .core.params import MODEL_SCHEMA, CONTAINERS
    from .core.schema import describe
    lines = ["model parameters (--set PATH=VALUE; * is "
             + ", ".join(f"{k}: {'/'.join(v) if isinstance(v, tuple) else f'0..{v - 1}'}"
                         for k, v in CONTAINERS.items()) + "):"]
    lines += [f"  {spec.path:<40} {describe(spec)}" for spec in MODEL_SCHEMA]
    return "\n".join(lines)


def _add_params_args(sp: argparse.ArgumentParser) -> None:
    sp.add_argument("--params", help="parameter YAML (default: the shipped calibrated.yaml)")
    sp.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                    help="override a parameter by its dotted path, e.g. "
                         "contact.coating.youngs_modulus=1e11 (repeatable; paths, units "
                         "and ranges below)")
    sp.formatter_class = argparse.RawDescriptionHelpFormatter
    sp.epilog = params_help()
    sp.add_argument("--elements-per-segment", type=int, default=1,
                    help="mesh refinement: shaft elements per segment (default 1, the paper's mesh)")


# ---- modes ---------------------------------------------------------------------------
def cmd_modes(args) -> int:
    from .core.fe import RotorModel
    from .core.modal import critical_speeds, modes, stability_onset
    p = _load(args)
    model = RotorModel.from_params(p, args.elements_per_segment)
    speeds = args.speeds
    if any(s < 0 or not math.isfinite(s) for s in speeds):
        raise ParamError("--speeds", speeds, "must be finite and >= 0 rad/s")
    result = {"speeds": speeds,
              "modes": [[m.as_dict() for m in modes(model, s, args.n_modes)] for s in speeds]}
    if args.critical:
        result["critical_speeds"] = critical_speeds(model, args.critical)
    if model.cross_coupling is not None:   # where the least damped mode's damping crosses 0
        lo, hi = p["speed_range"]
        result["stability_onset"] = stability_onset(model, 0.0, max(hi, 1.0) * 4)
    if args.json:
        print(json.dumps(result))
        return 0
    for s, ms in zip(speeds, result["modes"]):
        print(f"speed {s:g} rad/s")
        print(f"  {'#':>2} {'frequency rad/s':>16} {'Hz':>10} {'whirl':>9} {'damping ratio':>14}")
        for i, m in enumerate(ms, 1):
            print(f"  {i:>2} {m['frequency']:16.2f} {m['frequency'] / 2 / math.pi:10.2f} "
                  f"{m['whirl']:>9} {m['damping_ratio']:14.5f}")
    if args.critical:
        print("forward critical speeds (rad/s): "
              + ", ".join(f"{c:.2f}" for c in result["critical_speeds"]))
    if "stability_onset" in result:
        onset = result["stability_onset"]
        print("cross coupling: " + (f"stability onset {onset:.2f} rad/s" if onset is not None
                                    else "no stability onset up to 4x the sweep's top speed"))
    return 0


# ---- simulate ------------------------------------------------------------------------
def _measured(res, noise_std: float, seed: int):
    """What the probes read over the recorded part, and the ground-truth labels: the
    FrameBuilder's transducers and timeline on the node's 100 Hz block grid, so the
    file holds what ``--bag`` (and the node with the same seed) holds."""
    from rotor_rub_sim.bag.direct import DEFAULT_PUBLISH_RATE, block_samples, publish_blocks
    from .core.labels import FaultTimeline
    from .core.transducers import ProbeNoise, Transducers
    probes = Transducers(res.params["transducers"], res.sample_rate,
                         ProbeNoise(noise_std, seed))
    timeline = FaultTimeline(res.params)
    parts = []
    for piece in publish_blocks(res.block, block_samples(res.sample_rate, DEFAULT_PUBLISH_RATE),
                                res.sample_rate):
        parts.append(probes.apply(piece.t, piece.theta, piece.probes))
        timeline.at(float(piece.t[-1]))
    measured = np.concatenate(parts) if parts else res.block.probes.copy()
    return measured, timeline


def _write_history(path: Path, res, measured: np.ndarray, timeline) -> None:
    """Time history of the recorded part (.npz or .csv); columns documented in the README."""
    from .core.simulator import PROBE_CHANNELS
    b = res.block
    cols = {"t": b.t, "theta": b.theta, "speed": b.speed}
    for i, name in enumerate(PROBE_CHANNELS):
        cols[name] = measured[:, i]
    for i, name in enumerate(PROBE_CHANNELS):
        cols["true_" + name] = b.probes[:, i]
    for i, name in enumerate(PROBE_CHANNELS):
        cols["v" + name] = b.probe_velocities[:, i]
    for j in range(b.normal.shape[1]):
        cols[f"normal_{j + 1}"] = b.normal[:, j]
        cols[f"friction_{j + 1}"] = b.friction[:, j]
        cols[f"contact_{j + 1}"] = b.contact[:, j].astype(float)
    tmp = path.with_name(path.name + ".part")
    labels = timeline.to_json()
    if path.suffix == ".npz":
        with open(tmp, "wb") as fh:
            np.savez_compressed(fh, **cols, poincare_t=b.poincare_t, poincare_z=b.poincare_z,
                                events=b.events, keyphasor=b.keyphasor, faults=np.array(labels))
    elif path.suffix == ".csv":
        data = np.column_stack(list(cols.values()))
        np.savetxt(tmp, data, delimiter=",", header=",".join(cols), comments="", fmt="%.10g")
        side = path.with_name(path.stem + ".faults.json")
        side.write_text(labels + "\n", encoding="utf-8")
    else:
        raise ParamError("--out", str(path), "must end in .npz or .csv")
    tmp.replace(path)  # atomic: no half-written file


def cmd_simulate(args) -> int:
    from .core.simulator import simulate
    p = _load(args)
    if not (args.speed > 0 and math.isfinite(args.speed)):
        raise ParamError("--speed", args.speed, "must be > 0 rad/s")
    if args.settle < 0:
        raise ParamError("--settle", args.settle, "must be >= 0 revolutions")
    if not args.revolutions > 0:
        raise ParamError("--revolutions", args.revolutions, "must be > 0")
    if not args.sample_rate > 0:
        raise ParamError("--sample-rate", args.sample_rate, "must be > 0 Hz")
    if not (args.noise_std >= 0 and math.isfinite(args.noise_std)):
        raise ParamError("--noise-std", args.noise_std, "must be >= 0 m")
    out = Path(args.out) if args.out else None
    if out and out.suffix not in (".npz", ".csv"):
        raise ParamError("--out", str(out), "must end in .npz or .csv")
    res = simulate(p, args.speed, args.settle, args.revolutions, args.sample_rate,
                   elements_per_segment=args.elements_per_segment, max_step=args.max_step)
    if out:
        out.parent.mkdir(parents=True, exist_ok=True)
        _write_history(out, res, *_measured(res, args.noise_std, args.seed))
    if getattr(args, "bag", None):
        from rotor_rub_sim.bag.direct import write_run_bag
        write_run_bag(res, args.bag, noise_std=args.noise_std, seed=args.seed)
    summary = res.summary()
    if args.json:
        print(json.dumps(summary))
        return 0
    print(f"speed {res.speed:g} rad/s, settle {res.settle_revolutions:g} rev, "
          f"recorded {res.revolutions:g} rev at {res.sample_rate:g} Hz")
    for name, d in summary["discs"].items():
        y = np.array(d["poincare_y"]) * 1e6
        print(f"  {name:10s} Poincare y: {len(y)} points, mean {y.mean():9.3f} um, "
              f"spread {np.ptp(y):8.3f} um")
    for c in summary["contacts"]:
        print(f"  point {c['point']} ({c['disc']}): peak {c['peak_force']:9.2f} N, "
              f"mean {c['mean_force']:8.2f} N, in contact {100 * c['contact_fraction']:5.1f} %, "
              f"{c['impacts']} impacts")
    print(f"  wall {res.wall_time_s:.3f} s, {res.realtime_factor:.1f}x real time")
    if out:
        print(f"  time history -> {out}")
    return 0


# ---- sweep ---------------------------------------------------------------------------
def cmd_sweep(args) -> int:
    from rotor_rub_sim.studies.sweep import SweepDefinition, parse_axis, parse_speeds, run_sweep
    p = _load(args)
    out = Path(args.out)
    if out.suffix != ".npz":
        raise ParamError("--out", str(out), "must end in .npz")
    axes = tuple(parse_axis(a) for a in (args.param, args.param2) if a)
    definition = SweepDefinition(
        speeds=tuple(parse_speeds(args.speeds)), axes=axes, mode=args.mode,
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
    """Bode, polar and shaft-centreline plots of one sweep case, per branch."""
    from rotor_rub_sim.plots import figures as plots
    from rotor_rub_sim.plots.machinery import bode_figure, centreline_figure, polar_figure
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
                                                           title=f"shaft centreline, {label}"))):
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
        speeds=tuple(parse_speeds(args.speeds)), scenarios=tuple(args.scenarios.split(",")),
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


def _add_run_args(sp: argparse.ArgumentParser) -> None:
    sp.add_argument("--workers", type=int, default=None,
                    help="worker processes (default: all cores; 1 = in this process)")
    sp.add_argument("--scheduler", help="Dask scheduler address, e.g. tcp://host:8786")
    sp.add_argument("--restart", action="store_true",
                    help="discard the checkpoint of an interrupted run instead of resuming")
    sp.add_argument("--no-progress", action="store_true", help="no progress bar on stderr")
    sp.add_argument("--json", action="store_true")


# ---- recording: record-run, bag info / recover, analyze (issue 6) ---------------------
def _new_bag_dir(text: str) -> str:
    """argparse type of --bag: a directory that does not exist yet (checked before running)."""
    if Path(text).exists():
        raise argparse.ArgumentTypeError(f"{text!r} exists: a bag is written to a new directory")
    return text


def _bag_options(args) -> dict:
    return {"compression": args.compression, "chunk_size": args.chunk_size,
            "split_size": args.split_size or None, "split_duration": args.split_duration or None}


def cmd_record_run(args) -> int:
    """Simulate block by block like the node and write the blocks straight to a bag."""
    from rotor_rub_sim.bag.direct import SpeedProfile, record_run
    p = _load(args)
    if not args.ramp and args.speed is None:
        raise ParamError("--speed/--ramp", None, "give --speed RAD_S or --ramp FROM:TO:RATE")
    try:
        if args.ramp:
            profile = SpeedProfile.parse_ramp(args.ramp, hold=args.hold, lead=args.lead)
        else:
            profile = SpeedProfile.constant(args.speed, args.duration)
    except ValueError as exc:
        raise ParamError("--ramp" if args.ramp else "--speed", args.ramp or args.speed,
                         str(exc)) from None
    if args.settle < 0:
        raise ParamError("--settle", args.settle, "must be >= 0 revolutions")
    stats = record_run(p, args.bag, profile, settle_revolutions=args.settle,
                       sample_rate=args.sample_rate, publish_rate=args.publish_rate,
                       elements_per_segment=args.elements_per_segment,
                       noise_std=args.noise_std, seed=args.seed, **_bag_options(args))
    out = stats.as_dict()
    if args.json:
        print(json.dumps(out))
        return 0
    print(f"bag {out['path']}: {out['messages']} messages in {out['blocks']} blocks, "
          f"{out['simulated_s']:.3f} s simulated in {out['wall_s']:.2f} s wall")
    return 0


def cmd_bag_info(args) -> int:
    from rotor_rub_sim.bag.rosbag2 import BagError, bag_info, info_text
    try:
        if args.json:
            info = bag_info(args.bag)
            print(json.dumps({"path": str(info.path), "files": [f.path for f in info.files],
                              "size_bytes": info.size_bytes, "message_count": info.message_count,
                              "start_ns": info.start_ns, "end_ns": info.end_ns,
                              "duration_ns": info.duration_ns, "chunk_count": info.chunk_count,
                              "compression": list(info.compression),
                              "topics": [{"name": t.name, "type": t.type,
                                          "count": info.topic_counts[t.name],
                                          "offered_qos_profiles": list(t.offered_qos),
                                          "type_description_hash": t.type_hash}
                                         for t in info.topics]}))
        else:
            print(info_text(args.bag), end="")
    except (BagError, FileNotFoundError) as exc:
        print(f"rotor-rub-sim: error: {exc}", file=sys.stderr)
        return 1
    return 0


def cmd_bag_recover(args) -> int:
    from rotor_rub_sim.bag.rosbag2 import BagError, recover
    try:
        results = recover(args.bag)
    except (BagError, FileNotFoundError) as exc:
        print(f"rotor-rub-sim: error: {exc}", file=sys.stderr)
        return 1
    rows = [{"file": r.path.name, "messages": r.message_count, "rewritten": r.truncated,
             "dropped_bytes": r.dropped_bytes} for r in results]
    if args.json:
        print(json.dumps({"bag": str(args.bag), "files": rows}))
        return 0
    for r in rows:
        state = (f"rebuilt, {r['dropped_bytes']} torn bytes dropped" if r["rewritten"]
                 else "complete, untouched")
        print(f"{r['file']}: {r['messages']} messages ({state})")
    return 0


def cmd_analyze(args) -> int:
    """Offline analysis of a bag: JSON summary + PNG figures (no rclpy)."""
    from rotor_rub_sim.bag.analysis import summary_dict
    from rotor_rub_sim.bag.rosbag2 import BagError
    if args.skip < 0:
        raise ParamError("--skip", args.skip, "must be >= 0 s")
    if not args.window > 0:
        raise ParamError("--window", args.window, "must be > 0 s")
    try:
        summary, run = summary_dict(args.bag, skip_s=args.skip, window_s=args.window)
    except (BagError, FileNotFoundError, ValueError) as exc:
        print(f"rotor-rub-sim: error: {exc}", file=sys.stderr)
        return 1
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    figures = []
    if not args.no_plots:
        from rotor_rub_sim.plots.bag_figures import write_figures
        figures = [p.name for p in write_figures(run, out, summary)]
    summary["figures"] = figures
    tmp = out / "summary.json.part"
    tmp.write_text(json.dumps(summary, indent=1) + "\n", encoding="utf-8")
    tmp.replace(out / "summary.json")
    from rotor_rub_sim.bag.segments import analysis_markdown
    (out / "summary.md").write_text(analysis_markdown(summary) + "\n", encoding="utf-8")
    if args.json:
        print(json.dumps(summary))
        return 0
    sp = summary["speed"]
    print(f"{summary['bag']}: {summary['message_count']} messages, {summary['duration_s']:.3f} s "
          f"at {summary['sample_rate']:g} Hz, speed {sp['min']:.1f}..{sp['max']:.1f} rad/s"
          f"{'' if sp['steady'] else ' (speed change)'}, {len(summary['gaps'])} gap(s)")
    for disc, d in summary["discs"].items():
        m, one = d["motion"], d.get("one_x", {})
        if not sp["steady"]:
            print(f"  {disc:10s} orbit y p-p {d['orbit']['y_pp_um']:8.2f} um over the record; "
                  "motion and 1X per segment below")
            continue
        print(f"  {disc:10s} {m['label']:7s} (confidence {m['confidence']:.2f}), "
              f"1X y {one.get('amplitude_y_um', float('nan')):8.2f} um, "
              f"orbit y p-p {d['orbit']['y_pp_um']:8.2f} um")
    for c in summary["contacts"]:
        print(f"  point {c['point']} ({c['disc']}): peak {c['peak_normal_N']:9.2f} N, "
              f"in contact {100 * c['contact_fraction']:5.1f} %, {c['impacts']} impacts")
    if not sp["steady"]:
        from rotor_rub_sim.bag.segments import segments_markdown
        print(segments_markdown(summary["segments"]))
    print(f"  -> {out / 'summary.json'}, summary.md" + (f", {', '.join(figures)}" if figures else ""))
    return 0


def cmd_demo(args) -> int:
    """The whole rig on a scenario: nodes, live diagnosis lines, bag, figures, summary."""
    from .rig import Supervisor, summary_table
    from .scenario import available, load_scenario
    if args.list:
        for name in available():
            try:
                sc = load_scenario(name)
            except ParamError as exc:   # e.g. a fault this tree does not model
                print(f"{name:20s}   not runnable here: {exc}")
                continue
            print(f"{name:20s} {sc.duration:5.1f} s  {sc.description}")
        return 0
    sc = load_scenario(args.scenario).with_duration(args.duration)
    foxglove = (args.foxglove_address, args.foxglove_port) if args.foxglove else None
    if foxglove:
        print(f"rig: Foxglove live view on ws://{foxglove[0]}:{foxglove[1]} (Foxglove app: "
              "Open connection; layout msg_configs/foxglove_layout.json)")
    run = Supervisor(sc, Path(args.out), Path(args.bags), foxglove=foxglove).run()
    if not run.bag.exists():
        print(f"rotor-rub-sim: error: no bag was written ({run.bag}); see {run.out / 'logs'}",
              file=sys.stderr)
        return 1
    print(f"rig: analysing {run.bag}")
    rc = cmd_analyze(argparse.Namespace(bag=str(run.bag), out=str(run.out), skip=args.skip,
                                        window=0.2, no_plots=False, json=False))
    summary = None
    if (run.out / "summary.json").exists():
        summary = json.loads((run.out / "summary.json").read_text())
    table = summary_table(run, summary)
    (run.out / "summary.md").write_text(table + "\n", encoding="utf-8")
    print(table)
    codes = {k: c for k, c in run.returncodes.items() if c not in (0, None)}
    if codes:
        print(f"rotor-rub-sim: warning: node exit codes {codes}", file=sys.stderr)
    return rc if not run.interrupted else 130


def _add_bag_write_args(sp: argparse.ArgumentParser) -> None:
    sp.add_argument("--compression", choices=("zstd", "lz4", "none"), default="zstd",
                    help="MCAP chunk compression (default zstd)")
    sp.add_argument("--chunk-size", type=int, default=768 * 1024,
                    help="uncompressed bytes per MCAP chunk (default 786432)")
    sp.add_argument("--split-size", type=int, default=0,
                    help="bytes per .mcap file before a new one is started (0 = no split)")
    sp.add_argument("--split-duration", type=float, default=0.0,
                    help="s of simulated time per .mcap file (0 = no split)")


def _add_recording_parsers(sub) -> None:
    sp = sub.add_parser("record-run", help="simulate like the node (constant speed or a "
                        "run-up) and write a bag directly, no DDS")
    _add_params_args(sp)
    sp.add_argument("--bag", required=True, type=_new_bag_dir, help="bag directory to create")
    sp.add_argument("--speed", type=float, help="rad/s (constant-speed run)")
    sp.add_argument("--duration", type=float, default=2.0, help="s recorded at constant speed")
    sp.add_argument("--ramp", metavar="FROM:TO:RATE",
                    help="run-up/coast-down: rad/s, rad/s, rad/s^2 (replaces --speed)")
    sp.add_argument("--hold", type=float, default=0.0, help="s recorded at TO after a ramp")
    sp.add_argument("--lead", type=float, default=0.0,
                    help="s recorded at FROM before a ramp starts")
    sp.add_argument("--settle", type=float, default=100,
                    help="revolutions at the (start) speed before recording")
    sp.add_argument("--sample-rate", type=float, default=10_000.0, help="Hz")
    sp.add_argument("--publish-rate", type=float, default=100.0,
                    help="Hz of the node's blocks (block = sample-rate / publish-rate samples)")
    sp.add_argument("--noise-std", type=float, default=0.0, help="probe noise, m")
    sp.add_argument("--seed", type=int, default=0, help="probe-noise seed")
    _add_bag_write_args(sp)
    sp.add_argument("--json", action="store_true")
    sp.set_defaults(func=cmd_record_run)

    sp = sub.add_parser("bag", help="bag utilities: info, recover")
    bag_sub = sp.add_subparsers(dest="bag_command", required=True)
    bp = bag_sub.add_parser("info", help="ros2 bag info-style report from the MCAP summaries")
    bp.add_argument("bag", help="bag directory or .mcap file")
    bp.add_argument("--json", action="store_true")
    bp.set_defaults(func=cmd_bag_info)
    bp = bag_sub.add_parser("recover", help="rebuild summary/indexes/metadata.yaml of a bag "
                            "whose writer was killed")
    bp.add_argument("bag", help="bag directory or .mcap file")
    bp.add_argument("--json", action="store_true")
    bp.set_defaults(func=cmd_bag_recover)

    sp = sub.add_parser("analyze", help="offline analysis of a bag: orbits, Poincare, spectra, "
                        "cascade, impact forces (PNG) and a JSON summary")
    sp.add_argument("bag", help="bag directory or .mcap file")
    sp.add_argument("--out", required=True, help="output directory (summary.json, *.png)")
    sp.add_argument("--skip", type=float, default=0.0, help="s skipped at the start (transient)")
    sp.add_argument("--window", type=float, default=0.2,
                    help="s per window of the per-window table over a speed change")
    sp.add_argument("--no-plots", action="store_true", help="JSON summary only")
    sp.add_argument("--json", action="store_true")
    sp.set_defaults(func=cmd_analyze)


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="rotor-rub-sim", description=__doc__.splitlines()[0])
    sub = ap.add_subparsers(dest="command", required=True)

    sp = sub.add_parser("modes", help="damped natural frequencies, whirl, damping ratios")
    _add_params_args(sp)
    sp.add_argument("--speeds", type=_floats, default=[0.0], help="rad/s, comma-separated")
    sp.add_argument("--n-modes", type=int, default=6)
    sp.add_argument("--critical", type=int, default=0, metavar="N",
                    help="also compute the first N forward critical speeds")
    sp.add_argument("--json", action="store_true")
    sp.set_defaults(func=cmd_modes)

    sp = sub.add_parser("simulate", help="one constant-speed run: settle, then record")
    _add_params_args(sp)
    sp.add_argument("--speed", type=float, required=True, help="rad/s")
    sp.add_argument("--settle", type=float, default=100, help="revolutions to settle")
    sp.add_argument("--revolutions", type=float, default=50, help="revolutions recorded")
    sp.add_argument("--sample-rate", type=float, default=10_000.0, help="Hz")
    sp.add_argument("--max-step", type=float, default=1e-4, help="largest integrator step, s")
    sp.add_argument("--out", help="time history file (.npz or .csv): what the probes read, "
                    "the true displacements (true_*), forces and the fault labels")
    sp.add_argument("--noise-std", type=float, default=0.0,
                    help="probe noise, m (the transducer model's white noise)")
    sp.add_argument("--seed", type=int, default=0,
                    help="seed of the probe noise, glitches and dropouts")
    sp.add_argument("--bag", metavar="DIR", type=_new_bag_dir,
                    help="also write the recorded part as a rosbag2/MCAP "
                    "bag of the contract topics (as the node + recorder would; zstd)")
    sp.add_argument("--json", action="store_true")
    sp.set_defaults(func=cmd_simulate)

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

    sp = sub.add_parser("reproduce", help="the paper's Figs. 7-19, a Markdown + JSON report")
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
    sp.add_argument("--scenarios", default="unbalance,rub_compressor,rub_turbine,rub_both",
                    help="comma list of fault scenarios: unbalance (no rub), rub_compressor, "
                         "rub_turbine, rub_both (default: all four)")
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

    _add_recording_parsers(sub)
    sp = sub.add_parser("demo", help="the whole rig on a scenario: rotor_sim + rotor_diagnosis "
                                     "+ rotor_recorder, live status, bag, figures, summary")
    sp.add_argument("--scenario", default="run_up",
                    help="scenario name (msg_configs/scenarios) or YAML file (default run_up)")
    sp.add_argument("--duration", type=float, default=None,
                    help="stretch the scenario to this many simulated seconds")
    sp.add_argument("--out", default="out/demo", help="figures, summary and logs (default out/demo)")
    sp.add_argument("--bags", default="bags", help="where the bag goes (default bags/)")
    sp.add_argument("--skip", type=float, default=1.0,
                    help="s of the bag skipped by the analysis (start-up transient)")
    sp.add_argument("--list", action="store_true", help="list the shipped scenarios")
    sp.add_argument("--foxglove", action="store_true",
                    help="also start rotor_foxglove: a Foxglove WebSocket server relaying the "
                         "topics live (Foxglove app: Open connection, ws://localhost:PORT)")
    sp.add_argument("--foxglove-port", type=int, default=8765,
                    help="port of the Foxglove server (default 8765)")
    sp.add_argument("--foxglove-address", default="127.0.0.1",
                    help="address it listens on (default 127.0.0.1: this machine only)")
    sp.set_defaults(func=cmd_demo)
    return ap


def main(argv: list[str] | None = None) -> int:
    ap = build_parser()
    args = ap.parse_args(argv)
    try:
        return args.func(args)
    except ParamError as exc:
        print(f"rotor-rub-sim: error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        print("rotor-rub-sim: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
