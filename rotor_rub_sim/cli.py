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
import os
import sys
from pathlib import Path

import numpy as np

from . import cli_bag, cli_input, cli_studies
from .cli_common import EXIT_BAD_INPUT, EXIT_DIVERGED, _add_params_args, _floats, _load
from .core.params import ParamError
from .core.simulator import INTERPRET_MAX_STEPS, DivergenceError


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
    if path.suffix not in (".npz", ".csv"):
        raise ParamError("--out", str(path), "must end in .npz or .csv")
    tmp = path.with_name(path.name + ".part")
    labels = timeline.to_json()
    try:
        if path.suffix == ".npz":
            with open(tmp, "wb") as fh:
                np.savez_compressed(fh, **cols, poincare_t=b.poincare_t, poincare_z=b.poincare_z,
                                    events=b.events, keyphasor=b.keyphasor,
                                    faults=np.array(labels))
        else:
            data = np.column_stack(list(cols.values()))
            np.savetxt(tmp, data, delimiter=",", header=",".join(cols), comments="", fmt="%.10g")
            side = path.with_name(path.stem + ".faults.json")
            side.write_text(labels + "\n", encoding="utf-8")
        tmp.replace(path)  # atomic: no half-written file
    finally:
        tmp.unlink(missing_ok=True)  # interrupted or failed: leave nothing behind


def cmd_simulate(args) -> int:
    from .core.runs import simulate
    p = _load(args)
    cli_input.finite("--speed", args.speed, 0.0, low_open=True, unit="rad/s")
    cli_input.finite("--revolutions", args.revolutions, 0.0, low_open=True)
    cli_input.finite("--noise-std", args.noise_std, 0.0, unit="m")
    cli_input.recorded_samples(
        "--revolutions", args.revolutions, args.revolutions * 2 * math.pi / args.speed,
        args.sample_rate, "; record a long run to disk with `rotor-rub-sim record-run --bag DIR`")
    out = Path(args.out) if args.out else None
    if out and out.suffix not in (".npz", ".csv"):
        raise ParamError("--out", str(out), "must end in .npz or .csv")
    if out:
        cli_input.writable_file("--out", out)
    if getattr(args, "bag", None):
        cli_input.new_directory("--bag", Path(args.bag))
    res = simulate(p, args.speed, args.settle, args.revolutions, args.sample_rate,
                   elements_per_segment=args.elements_per_segment, max_step=args.max_step,
                   progress=cli_input.progress("simulate"), engine=args.engine)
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


# ---- recording: record-run, bag info / recover, analyze (issue 6) ---------------------
def _bag_options(args) -> dict:
    return {"compression": args.compression, "chunk_size": args.chunk_size,
            "split_size": args.split_size or None, "split_duration": args.split_duration or None}


def cmd_record_run(args) -> int:
    """Simulate block by block like the node and write the blocks straight to a bag."""
    from rotor_rub_sim.bag.direct import SpeedProfile, record_run
    p = _load(args)
    if not args.ramp and args.speed is None:
        raise ParamError("--speed/--ramp", None, "give --speed RAD_S or --ramp FROM:TO:RATE")
    cli_input.finite("--duration", args.duration, 0.0, low_open=True, unit="s")
    cli_input.finite("--hold", args.hold, 0.0, unit="s")
    try:
        if args.ramp:
            profile = SpeedProfile.parse_ramp(args.ramp, hold=args.hold, lead=args.lead)
        else:
            profile = SpeedProfile.constant(args.speed, args.duration)
    except ValueError as exc:
        raise ParamError("--ramp" if args.ramp else "--speed", args.ramp or args.speed,
                         str(exc)) from None
    cli_input.finite("--publish-rate", args.publish_rate, 0.0, args.sample_rate, low_open=True,
                     unit="Hz (at most --sample-rate)")
    cli_input.finite("--noise-std", args.noise_std, 0.0, unit="m")
    cli_input.new_directory("--bag", Path(args.bag),
                            profile.duration * args.sample_rate * cli_input.BAG_BYTES_PER_SAMPLE)
    stats = record_run(p, args.bag, profile, settle_revolutions=args.settle,
                       sample_rate=args.sample_rate, publish_rate=args.publish_rate,
                       elements_per_segment=args.elements_per_segment,
                       noise_std=args.noise_std, seed=args.seed,
                       progress=cli_input.progress("record-run"), **_bag_options(args))
    out = stats.as_dict()
    if args.json:
        print(json.dumps(out))
        return 0
    print(f"bag {out['path']}: {out['messages']} messages in {out['blocks']} blocks, "
          f"{out['simulated_s']:.3f} s simulated in {out['wall_s']:.2f} s wall")
    return 0


def cmd_analyze(args) -> int:
    """Offline analysis of a bag: JSON summary + PNG figures (no rclpy)."""
    from rotor_rub_sim.bag.analysis import summary_dict
    from rotor_rub_sim.bag.metadata import BagError
    if args.skip < 0:
        raise ParamError("--skip", args.skip, "must be >= 0 s")
    if not args.window > 0:
        raise ParamError("--window", args.window, "must be > 0 s")
    try:
        summary, run = summary_dict(args.bag, skip_s=args.skip, window_s=args.window)
    except (BagError, FileNotFoundError, ValueError) as exc:
        return cli_bag.bag_error(exc)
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
    sp.add_argument("--bag", required=True, help="bag directory to create")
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
    sp.set_defaults(func=cmd_record_run, exit_at_once=True)

    sp = sub.add_parser("bag", help="bag utilities: info, recover")
    bag_sub = sp.add_subparsers(dest="bag_command", required=True)
    bp = bag_sub.add_parser("info", help="ros2 bag info-style report from the MCAP summaries, "
                            "every chunk CRC checked (exit 2 if damaged)")
    bp.add_argument("bag", help="bag directory or .mcap file")
    bp.add_argument("--json", action="store_true")
    bp.set_defaults(func=cli_bag.cmd_bag_info)
    bp = bag_sub.add_parser("recover", help="salvage every CRC-valid chunk of a damaged or "
                            "unfinished bag into a NEW bag (the original is never written to)")
    bp.add_argument("bag", help="bag directory or .mcap file")
    bp.add_argument("--out", help="new bag directory (.mcap for a single file); default "
                    "<bag>_recovered beside it")
    bp.add_argument("--json", action="store_true")
    bp.set_defaults(func=cli_bag.cmd_bag_recover)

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
    sp.add_argument("--bag", metavar="DIR",
                    help="also write the recorded part as a rosbag2/MCAP "
                    "bag of the contract topics (as the node + recorder would; zstd)")
    sp.add_argument("--engine", choices=("auto", "jit", "python"), default="auto",
                    help="how the kernel runs: numba (jit), interpreted (python: no numba "
                    "import, for short runs), or auto: interpreted up to "
                    "%d kernel steps, else jit (default)" % INTERPRET_MAX_STEPS)
    sp.add_argument("--json", action="store_true")
    sp.set_defaults(func=cmd_simulate, exit_at_once=True)

    cli_studies.add_parsers(sub)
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
    except DivergenceError as exc:
        print(f"rotor-rub-sim: error: {exc}", file=sys.stderr)
        return EXIT_DIVERGED
    except KeyboardInterrupt:
        print("rotor-rub-sim: interrupted", file=sys.stderr)
        if getattr(args, "exit_at_once", False):
            # simulate / record-run hold no child process and have closed their files
            # by now; the interpreter's teardown of numba/LLVM would take another
            # 0.3-1.5 s, so leave at once (Ctrl-C must stop within a second)
            sys.stdout.flush()
            sys.stderr.flush()
            os._exit(130)
        return 130


if __name__ == "__main__":
    sys.exit(main())
