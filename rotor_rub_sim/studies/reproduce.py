"""Reproduce the paper's §3 (Figs. 7–19) with one command: sweeps, figures, report.

:func:`reproduce` runs one sweep whose parameter axis is the list of studies
(:data:`STUDIES`: Table 1, ξ = 90°, 180°, sharp convex points, wider
clearances), in run-up mode (state carried from one speed to the next, as the
jumps of a bifurcation diagram need), then continues the Table 1 run-up at the
paper's panel speeds (:data:`PANEL_SPEEDS`) on the same attractor to draw the
waveform / orbit / Poincaré / spectrum panels (Figs. 8–9) and the impact
forces (Figs. 10–11), and draws the Campbell diagram. It writes PNGs, a
Markdown report (``report.md``) and a JSON summary (``report.json``) holding
per study and disc the speed bands of each motion type and the peak forces,
next to the paper's own statements, and how long each stage took.
"""
from __future__ import annotations

import json
import math
import time
from pathlib import Path
from typing import Mapping, Sequence

import numpy as np

from rotor_rub_sim.studies.sweep import Axis, SweepDefinition, code_version, parse_speeds, run_sweep

#: (key, figure, title, overrides, what the paper reports)
STUDIES = (
    ("table1", "Fig. 7", "Table 1 (ξ = 0°, R_t = 1.27e-4 m, δ_t = 0.02 mm)", {},
     "1T below ~440 rad/s; jump at 440 rad/s into 2T; 450–480 rad/s 2T or QP; 1T again; "
     "550–610 rad/s QP; 2T at 650 rad/s; 4T from ~730 to 800 rad/s."),
    ("xi90", "Fig. 12", "ξ = 90°", {"unbalance_phase_difference": math.pi / 2},
     "jump speed changes slightly, compressor amplitude decreases; no jump on the turbine "
     "disc; mainly periodic or QP over 200–800 rad/s."),
    ("xi180", "Fig. 13", "ξ = 180°", {"unbalance_phase_difference": math.pi},
     "compressor amplitude smaller than at ξ = 0° and 90°; both discs stable 1T within "
     "670–800 rad/s."),
    ("Rt1", "Fig. 15", "R_t1 = 1.27e-5 m", {"contact.convex_points.0.curvature_radius": 1.27e-5},
     "jump at 420 rad/s; QP only in 545–575 rad/s; simple 1T at higher speeds (no 2T/3T/4T)."),
    ("Rt2", "Fig. 16", "R_t2 = 1.27e-5 m", {"contact.convex_points.1.curvature_radius": 1.27e-5},
     "jump at 440 rad/s; little change from Fig. 7."),
    ("dt1", "Fig. 18", "δ_t1 = 0.03 mm", {"contact.convex_points.0.clearance": 3.0e-5},
     "richer response in 280–330 rad/s; jump at 420 rad/s with a smaller amplitude; regular "
     "1T and 2T over a wide range; shorter QP range."),
    ("dt2", "Fig. 19", "δ_t2 = 0.03 mm", {"contact.convex_points.1.clearance": 3.0e-5},
     "complexity and amplitude change only slightly."),
)
PANEL_SPEEDS = (250.0, 470.0, 550.0, 650.0, 730.0, 800.0)   # Figs. 8–11
PAPER_FORCES = "250 rad/s: compressor ≈ 28 N, turbine 0; 470/550/650 rad/s: turbine > " \
               "compressor; 730/800 rad/s: compressor > turbine."

FULL = {"speeds": "200:800:1", "settle": 300, "settle_carry": 150, "revolutions": 300,
        "panel_revolutions": 200}
QUICK = {"speeds": "200:800:50", "settle": 60, "settle_carry": 30, "revolutions": 60,
         "panel_revolutions": 40}


def study_axis() -> Axis:
    return Axis.cases("study", {key: ov for key, _, _, ov, _ in STUDIES})


def reproduce(out_dir: str | Path, params: Mapping | None = None, *, quick: bool = False,
              speeds: Sequence[float] | None = None, mode: str = "runup",
              workers: int | None = None, scheduler: str | None = None,
              progress: bool = True, restart: bool = False) -> dict:
    """Make every figure, ``report.md`` and ``report.json`` in ``out_dir``; return the
    summary dict. The sweep is checkpointed in ``out_dir/sweep.npz.partial.jsonl``,
    so an interrupted reproduction resumes."""
    from rotor_rub_sim.core.fe import RotorModel
    from rotor_rub_sim.core.params import default_params, validate
    from rotor_rub_sim.plots import figures as plots
    t_start = time.perf_counter()
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    cfg = QUICK if quick else FULL
    base = validate(params if params is not None else default_params())
    grid = list(speeds) if speeds is not None else parse_speeds(cfg["speeds"])
    lo, hi = min(grid), max(grid)
    grid = sorted(set(grid) | {s for s in PANEL_SPEEDS if lo <= s <= hi})
    definition = SweepDefinition(speeds=tuple(grid), axes=(study_axis(),), mode=mode,
                                 settle=cfg["settle"], settle_carry=cfg["settle_carry"],
                                 revolutions=cfg["revolutions"])
    timing = {}
    t0 = time.perf_counter()
    result = run_sweep(definition, base, out / "sweep.npz", workers=workers,
                       scheduler=scheduler, progress=progress, restart=restart)
    timing["sweep_s"] = time.perf_counter() - t0

    t0 = time.perf_counter()
    figures = {}
    for i, (key, fig_no, title, _, _) in enumerate(STUDIES):
        fig = plots.bifurcation_figure(result, i1=i, title=f"{fig_no}: {title}",
                                       marker_size=1.0 if len(grid) > 100 else 6.0)
        figures[key] = plots.save(fig, out / f"bifurcation_{key}.png").name
    timing["bifurcation_plots_s"] = time.perf_counter() - t0

    t0 = time.perf_counter()
    sp = result.speeds
    panel = [s for s in PANEL_SPEEDS if lo <= s <= hi]
    runs = [result.continue_point(0, 0, 0, int(np.argmin(np.abs(sp - s))),
                                  cfg["panel_revolutions"]) for s in panel]
    timing["panel_runs_s"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    discs = result.discs if runs else []     # no panel speed inside a custom grid
    for k, disc in enumerate(discs):
        fig = plots.response_figure(runs, disc, title=f"Fig. {8 + k}: response of the {disc} "
                                                      f"disc (Table 1, run-up state)")
        figures[f"response_{disc}"] = plots.save(fig, out / f"response_{disc}.png").name
    for j, disc in enumerate(result.meta["points"] if runs else []):
        fig = plots.impact_force_figure(runs, j, title=f"Fig. {10 + j}: impact force at convex "
                                                       f"point {j + 1} ({disc} disc)")
        figures[f"impact_{disc}"] = plots.save(fig, out / f"impact_force_{disc}.png").name
    model = RotorModel.from_params(base)
    fig, camp = plots.campbell_figure(model, np.linspace(0.0, 1.125 * hi, 91),
                                      max_frequency=1.5 * hi)
    figures["campbell"] = plots.save(fig, out / "campbell.png").name
    timing["panel_plots_s"] = time.perf_counter() - t0
    timing["total_s"] = time.perf_counter() - t_start

    summary = _summary(result, runs, camp["critical_speeds"], figures, timing, quick, mode)
    (out / "report.json").write_text(json.dumps(summary, indent=1, ensure_ascii=False))
    (out / "report.md").write_text(_markdown(summary))
    return summary


def _summary(result, runs, critical, figures, timing, quick, mode) -> dict:
    studies = []
    sp = result.speeds
    for i, (key, fig_no, title, ov, paper) in enumerate(STUDIES):
        entry = {"key": key, "figure": fig_no, "title": title, "overrides": ov,
                 "paper": paper, "image": figures[key], "branches": {}}
        for b, branch in enumerate(result.branches):
            pk = result.data["peak_force"][b, i, 0]
            entry["branches"][branch] = {
                "bands": {d: [str(x) for x in result.bands(d, b, i, 0)] for d in result.discs},
                "peak_force_N": [{"point": j + 1, "disc": result.meta["points"][j],
                                  "max": float(pk[:, j].max()),
                                  "at_speed": float(sp[int(np.argmax(pk[:, j]))])}
                                 for j in range(pk.shape[1])]}
        studies.append(entry)
    panels = []
    for res in runs:
        cs = res.contact_summary()
        s = int(np.argmin(np.abs(sp - res.speed)))
        panels.append({"speed": res.speed,
                       "labels": {d: str(result.data["label"][0, 0, 0, s, k])
                                  for k, d in enumerate(result.discs)},
                       "peak_force_N": {c["disc"]: c["peak_force"] + 0.0 for c in cs},
                       "mean_force_N": {c["disc"]: c["mean_force"] + 0.0 for c in cs}})
    return {"quick": quick, "mode": mode, "code": code_version(),
            "definition": result.meta["definition"], "sweep_timing": result.meta["timing"],
            "timing": timing, "critical_speeds": critical, "studies": studies,
            "panels": panels, "paper_forces": PAPER_FORCES, "figures": figures}


def _markdown(s: dict) -> str:
    d = s["definition"]
    sp = d["speeds"]
    t = s["timing"]
    st = s["sweep_timing"]
    lines = [
        "# Reproduction of Yang et al. (2016) §3 with rotor_rub_sim", "",
        f"Code {s['code']['version']} ({s['code']['git']}); "
        f"{'quick' if s['quick'] else 'full'} grid: {len(sp)} speeds {sp[0]:g}–{sp[-1]:g} rad/s, "
        f"mode {s['mode']}, settle {d['settle']:g} rev (fresh) / {d['settle_carry']:g} rev "
        f"(carried), {d['revolutions']:g} rev recorded per point.", "",
        f"Time: total {t['total_s']:.1f} s (sweep {t['sweep_s']:.1f} s for {st['points']} "
        f"points, {st['points_per_s'] or 0:.1f} points/s, realtime factor per core "
        f"{st['realtime_factor_per_core']:.0f}; panel runs {t['panel_runs_s']:.1f} s; plots "
        f"{t['bifurcation_plots_s'] + t['panel_plots_s']:.1f} s).", "",
        "Forward critical speeds (no contact): "
        + ", ".join(f"{c:.1f}" for c in s["critical_speeds"]) + " rad/s.", "",
        f"![Campbell diagram]({s['figures']['campbell']})", "",
        "## Speed bands and peak forces per study", "",
        "| study | figure | branch | compressor disc | turbine disc | peak force point 1 / 2 (N) |",
        "|---|---|---|---|---|---|"]
    for e in s["studies"]:
        for branch, b in e["branches"].items():
            pk = " / ".join(f"{p['max']:.0f} @ {p['at_speed']:g}" for p in b["peak_force_N"])
            lines.append(f"| {e['title']} | {e['figure']} | {branch} | "
                         f"{'; '.join(b['bands']['compressor'])} | "
                         f"{'; '.join(b['bands']['turbine'])} | {pk} |")
    lines += [""]
    for e in s["studies"]:
        lines += [f"### {e['figure']}: {e['title']}", "", f"Paper: {e['paper']}", "",
                  f"![{e['figure']}]({e['image']})", ""]
    lines += ["## Figs. 8–11: responses and impact forces at the paper's speeds", "",
              "Each panel continues the Table 1 run-up from its stored state at that speed "
              "(same attractor as the bifurcation diagram).", "",
              f"Paper: {s['paper_forces']}", "",
              "| Ω (rad/s) | compressor | turbine | peak force compressor / turbine (N) "
              "| mean force (N) |", "|---|---|---|---|---|"]
    for p in s["panels"]:
        pk, mf = p["peak_force_N"], p["mean_force_N"]
        lines.append(f"| {p['speed']:g} | {p['labels']['compressor']} | "
                     f"{p['labels']['turbine']} | {pk.get('compressor', 0):.1f} / "
                     f"{pk.get('turbine', 0):.1f} | {mf.get('compressor', 0):.1f} / "
                     f"{mf.get('turbine', 0):.1f} |")
    lines += [""] + [f"![{k}]({v})" for k, v in s["figures"].items()
                     if k.startswith(("response_", "impact_"))] + [""]
    return "\n".join(lines)
