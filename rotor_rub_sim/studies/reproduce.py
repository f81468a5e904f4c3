"""Reproduce the paper's §3 (Figs. 7–19) with one command: sweeps, figures, report.

:func:`reproduce` runs one sweep whose parameter axis is the list of studies
(:data:`STUDIES`: Table 1, ξ = 90°, 180°, sharp convex points, wider
clearances), in run-up mode (state carried from one speed to the next, as the
jumps of a bifurcation diagram need), then continues the Table 1 run-up at the
paper's panel speeds (:data:`PANEL_SPEEDS`) on the same attractor to draw the
waveform / orbit / Poincaré / spectrum panels (Figs. 8–9) and the impact
forces (Figs. 10–11), and draws the Campbell diagram. Each bifurcation figure is laid
out like the paper's (:func:`paper_bifurcation_figure`: (a) compressor and (b) turbine
disc, Poincaré y against Ω over 200–800 rad/s, one y range per disc for all studies)
with the paper's description band by band (:data:`PAPER_BANDS`, in our words) beside
what this run's classifier labels give in each band (:func:`band_rows`). It writes PNGs, a
Markdown report (``report.md``) and a JSON summary (``report.json``) holding
per study and disc the speed bands of each motion type and the peak forces,
next to the paper's own statements, and how long each stage took.
"""
from __future__ import annotations

import json
import math
import time
from dataclasses import dataclass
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

#: the speed range of every bifurcation diagram of the paper (rad/s, §3)
PAPER_SPEED_RANGE = (200.0, 800.0)


@dataclass(frozen=True)
class PaperBand:
    """One speed band of a bifurcation diagram as the paper describes it (our words).

    A speed s is in the band when lo <= s < hi (the top of the paper's range belongs to
    the last band). ``expect``: the motion labels the description allows; "nT" stands
    for any periodic label, "non-1T" for any label but 1T and unknown; empty when the
    paper does not describe the band (no verdict then). ``short``: a few characters for
    the figure's band strip.
    """

    lo: float
    hi: float
    paper: str
    expect: tuple = ()
    short: str = ""

    def contains(self, speed: float) -> bool:
        return self.lo <= speed < self.hi or speed == self.hi == PAPER_SPEED_RANGE[1]

    def allows(self, label: str) -> bool:
        periodic = label.endswith("T") and label[:-1].isdigit()
        return any(label == e or (e == "nT" and periodic)
                   or (e == "non-1T" and label not in ("1T", "unknown")) for e in self.expect)


_FIG7 = (
    PaperBand(200, 440, "1T: one Poincaré point per disc, regular waveform and orbit "
              "(shown at 250 rad/s).", ("1T",), "1T"),
    PaperBand(440, 450, "jump of both discs' amplitude at 440 rad/s; both discs go into 2T.",
              ("2T",), "jump"),
    PaperBand(450, 480, "2T or QP; two Poincaré points at 470 rad/s.", ("2T", "QP"), "2T/QP"),
    PaperBand(480, 550, "the 2T loses stability and 1T returns (band ends not given).",
              ("1T",), "1T"),
    PaperBand(550, 610, "QP: Poincaré points on a closed curve (window entered at 550).",
              ("QP",), "QP"),
    PaperBand(610, 650, "after the QP window, 1T again before the 650 rad/s 2T (band ends "
              "not given).", ("1T", "QP"), "1T"),
    PaperBand(650, 730, "2T with two attractors in the Poincaré map, stated at 650 rad/s "
              "(the rest of the band is not described).", ("2T",), "2T"),
    PaperBand(730, 800, "4T from about 730 rad/s (shown at 730 and 800).", ("4T",), "4T"),
)


def _as_fig7() -> tuple:
    """Fig. 7's bands, for the studies the paper finds little changed from it."""
    return tuple(PaperBand(b.lo, b.hi, f"as Fig. 7: {b.paper}", b.expect, b.short)
                 for b in _FIG7)


#: per study key: the paper's description of its bifurcation diagram, band by band (its
#: remarks on the whole figure, amplitudes and jump speeds, are the summary in STUDIES)
PAPER_BANDS = {
    "table1": _FIG7,
    "xi90": (
        PaperBand(200, 800, "mainly periodic or QP over the whole range; the compressor's jump "
                  "sits at about the Fig. 7 speed with a clearly smaller amplitude; the "
                  "turbine disc has no jump and about the Fig. 7 amplitude.",
                  ("nT", "QP"), "periodic/QP"),),
    "xi180": (
        PaperBand(200, 670, "not described band by band; the compressor's amplitude is smaller "
                  "than at ξ = 0° and 90°.", (), "–"),
        PaperBand(670, 800, "stable 1T on both discs.", ("1T",), "1T"),),
    "Rt1": (
        PaperBand(200, 420, "before the jump; 1T as in Fig. 7 (implied, not stated).", ("1T",),
                  "1T"),
        PaperBand(420, 545, "jump at 420 rad/s; what follows up to the QP window is not "
                  "described.", (), "jump"),
        PaperBand(545, 575, "QP, a much shorter window than in Fig. 7.", ("QP",), "QP"),
        PaperBand(575, 800, "simple 1T at the higher speeds instead of Fig. 7's 1T/2T/3T/4T "
                  "sequence; amplitudes change little.", ("1T",), "1T"),),
    "Rt2": _as_fig7(),
    "dt1": (
        PaperBand(200, 280, "not described.", (), "–"),
        PaperBand(280, 330, "a richer response than Fig. 7 in this range (more than 1T).",
                  ("non-1T",), "rich"),
        PaperBand(330, 420, "not described.", (), "–"),
        PaperBand(420, 800, "jump at 420 rad/s, smaller than Fig. 7's at 440; then regular 1T "
                  "and 2T over a wide range, with a shorter QP stretch.", ("1T", "2T"),
                  "1T/2T"),),
    "dt2": _as_fig7(),
}
AGREES, PARTLY = 0.75, 0.0      # share of a band's speeds with an allowed label: verdicts
PAPER_FORCES = "250 rad/s: compressor ≈ 28 N, turbine 0; 470/550/650 rad/s: turbine > " \
               "compressor; 730/800 rad/s: compressor > turbine."

FULL = {"speeds": "200:800:1", "settle": 300, "settle_carry": 150, "revolutions": 300,
        "panel_revolutions": 200}
QUICK = {"speeds": "200:800:50", "settle": 60, "settle_carry": 30, "revolutions": 60,
         "panel_revolutions": 40}


def study_axis() -> Axis:
    return Axis.cases("study", {key: ov for key, _, _, ov, _ in STUDIES})


# ---------------------------------------------------------------- paper vs ours, by band
def study_index(result, key: str) -> int:
    """Index of study ``key`` on the result's study axis (its first parameter axis)."""
    labels = list(result.definition.axes[0].labels) if result.definition.axes else []
    if key not in labels:
        raise KeyError(f"study {key!r} is not on this sweep's axis (has {labels})")
    return labels.index(key)


def _share_text(labels: Sequence[str]) -> dict:
    n = len(labels)
    counts = {}
    for lab in labels:
        counts[lab] = counts.get(lab, 0) + 1
    order = sorted(counts, key=lambda lab: (-counts[lab], lab))
    return {lab: counts[lab] / n for lab in order}


def _percent(f: float) -> str:
    return f"{100 * f:.0f} %" if f >= 0.005 else "<1 %"


def band_rows(result, key: str, branch: int = 0) -> list[dict]:
    """The paper's bands of study ``key`` (:data:`PAPER_BANDS`) against the labels of the
    sweep ``result`` (branch ``branch``): per band and disc the share of each label over
    the band's speeds, the share the paper's description allows, and a verdict
    ("agrees" >= 75 %, "partly" > 0, "no", "–" where the paper does not describe the
    band or no speed of the grid falls in it)."""
    i = study_index(result, key)
    sp = result.speeds
    labels = result.data["label"][branch, i, 0]
    rows = []
    for n, band in enumerate(PAPER_BANDS[key], 1):
        sel = [k for k, s in enumerate(sp) if band.contains(float(s))]
        row = {"band": n, "lo": band.lo, "hi": band.hi, "paper": band.paper,
               "expect": list(band.expect), "speeds": [float(sp[k]) for k in sel], "discs": {}}
        for j, disc in enumerate(result.discs):
            labs = [str(labels[k, j]) for k in sel]
            share = float(np.mean([band.allows(lab) for lab in labs])) \
                if labs and band.expect else None
            verdict = "–" if share is None else \
                ("agrees" if share >= AGREES else "partly" if share > PARTLY else "no")
            shares = _share_text(labs) if labs else {}
            row["discs"][disc] = {
                "labels": shares, "allowed_share": share, "verdict": verdict,
                "text": ", ".join(f"{lab} {_percent(f)}" for lab, f in shares.items())
                or "no speed in this band"}
        rows.append(row)
    return rows


def largest_y(result, key: str, branch: int = 0) -> dict:
    """Per disc the largest y (m) of the recorded responses over the paper's speed range:
    the top of a bifurcation diagram, the "vibration amplitude" the paper compares."""
    i = study_index(result, key)
    sel = (result.speeds >= PAPER_SPEED_RANGE[0]) & (result.speeds <= PAPER_SPEED_RANGE[1])
    y = result.data["y_max"][branch, i, 0][sel if sel.any() else slice(None)]
    return {d: float(np.nanmax(y[:, j])) for j, d in enumerate(result.discs)}


def bifurcation_ylim(result, branch: int = 0, pad: float = 0.05) -> dict:
    """Per disc one y range (m) for the diagrams of every study on the sweep, so that
    amplitudes compare across figures as the paper compares them (clearance included)."""
    out = {}
    for j, disc in enumerate(result.discs):
        y = result.data["poincare_y"][branch, :, :, :, j]
        clear = [cp["clearance"] for i1 in range(result.shape[1])
                 for cp in result.case_params(i1, 0)["contact"]["convex_points"]
                 if cp["disc"] == disc]
        lo = min(float(np.nanmin(y)), *clear) if np.isfinite(y).any() else min(clear)
        hi = max(float(np.nanmax(y)), *clear) if np.isfinite(y).any() else max(clear)
        span = max(hi - lo, 1e-6)
        out[disc] = (lo - pad * span, hi + pad * span)
    return out


def _side_text(result, key: str, branch: int, rows: list) -> list[str]:
    fig_no, summary = next((f, p) for k, f, _, _, p in STUDIES if k == key)
    n = len(result.speeds)
    step = float(np.median(np.diff(result.speeds))) if n > 1 else 0.0
    out = [f"Numbered bands: what the paper says of its {fig_no} (our words) and what this "
           f"run gives ({result.branches[branch]}, {n} speeds"
           + (f", {step:g} rad/s apart" if step else "") + "; share of the speeds of the band "
           "per label of the project classifier, and whether the paper's description "
           "allows it).", "", f"Paper, in short: {summary}", ""]
    for r in rows:
        ours = "; ".join(f"{d} {v['text']}" + (f" ({v['verdict']})" if v["verdict"] != "–"
                                              else "") for d, v in r["discs"].items())
        out += [f"{r['band']}. {r['lo']:g}–{r['hi']:g} rad/s. Paper: {r['paper']}",
                f"   Ours: {ours}.", ""]
    amp = largest_y(result, key, branch)
    ref = largest_y(result, "table1", branch) \
        if key != "table1" and "table1" in result.definition.axes[0].labels else None
    line = "Top of the orbits (largest y over the range): " + ", ".join(
        f"{d} {v * 1e6:.0f} µm" + (f" (Table 1: {ref[d] * 1e6:.0f})" if ref else "")
        for d, v in amp.items())
    first = first_off_1t(result, key, branch)
    ref1 = first_off_1t(result, "table1", branch) if ref else None

    def _speed(v):
        return "none" if v is None else f"{v:g} rad/s"
    off = "First speed off 1T: " + ", ".join(
        f"{d} {_speed(v)}" + (f" (Table 1: {_speed(ref1[d])})" if ref1 else "")
        for d, v in first.items())
    return out + [line + ".", off + "."]


def first_off_1t(result, key: str, branch: int = 0) -> dict:
    """Per disc the lowest speed (rad/s) whose label is not 1T, None if every one is 1T
    (where the paper's "jump" out of 1T would sit)."""
    i = study_index(result, key)
    lab = result.data["label"][branch, i, 0]
    out = {}
    for j, disc in enumerate(result.discs):
        off = [float(s) for s, x in zip(result.speeds, lab[:, j]) if str(x) != "1T"]
        out[disc] = off[0] if off else None
    return out


def paper_bifurcation_figure(result, key: str, branch: int = 0, ylim: Mapping | None = None):
    """The paper's bifurcation figure of study ``key``: (a) compressor and (b) turbine
    disc, Poincaré y (µm) against Ω over 200–800 rad/s on one branch, y ranges
    ``ylim`` (default :func:`bifurcation_ylim`), the paper's bands shaded and numbered,
    and beside them the paper's description per band with what this run gives."""
    from rotor_rub_sim.plots import figures as plots
    i = study_index(result, key)
    fig_no, title = next((f, t) for k, f, t, *_ in STUDIES if k == key)
    rows = band_rows(result, key, branch)
    sp = result.speeds
    xlim = (min(PAPER_SPEED_RANGE[0], float(sp.min())), max(PAPER_SPEED_RANGE[1], float(sp.max())))
    return plots.bifurcation_figure(
        result, branch=branch, i1=i, title=f"{fig_no}: bifurcation diagrams, {title}",
        marker_size=6.0 if len(sp) <= 30 else 3.0 if len(sp) <= 300 else 1.0, xlim=xlim,
        ylim=ylim if ylim is not None else bifurcation_ylim(result, branch),
        bands=[(b.lo, b.hi) for b in PAPER_BANDS[key]],
        side_text=_side_text(result, key, branch, rows))


def finished_sweep(path: Path, definition: SweepDefinition, params: Mapping):
    """The finished sweep at ``path`` if it is of this definition and these parameters
    (same plan key), else None: ``reproduce`` then redraws without recomputing."""
    if not path.exists():
        return None
    from rotor_rub_sim.studies.sweep import SweepResult, plan_sweep
    try:
        result = SweepResult.load(path)
    except (OSError, ValueError, KeyError):
        return None
    return result if result.meta.get("key") == plan_sweep(definition, params).key else None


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
    result = None if restart else finished_sweep(out / "sweep.npz", definition, base)
    reused = result is not None
    if result is None:
        result = run_sweep(definition, base, out / "sweep.npz", workers=workers,
                           scheduler=scheduler, progress=progress, restart=restart)
    timing["sweep_s"] = time.perf_counter() - t0

    t0 = time.perf_counter()
    figures = {}
    for b, branch in enumerate(result.branches):
        ylim = bifurcation_ylim(result, b)
        for key, *_ in STUDIES:
            name = f"bifurcation_{key}.png" if b == 0 else f"bifurcation_{key}_{branch}.png"
            fig = paper_bifurcation_figure(result, key, b, ylim)
            figures[key if b == 0 else f"{key}_{branch}"] = plots.save(fig, out / name).name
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
    summary["sweep_reused"] = reused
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
            entry["branches"][branch] = {
                "bands": {d: [str(x) for x in result.bands(d, b, i, 0)] for d in result.discs},
                "peak_force_N": result.peak_forces(b, i, 0),
                "paper_bands": band_rows(result, key, b),
                "largest_y_um": {d: v * 1e6 for d, v in largest_y(result, key, b).items()},
                "first_off_1T": first_off_1t(result, key, b)}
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
        f"Time: total {t['total_s']:.1f} s ("
        + (f"sweep reused from sweep.npz, which took {st['wall_s']:.1f} s"
           if s.get("sweep_reused") else f"sweep {t['sweep_s']:.1f} s")
        + f" for {st['points']} points, {st['points_per_s'] or 0:.1f} points/s, realtime "
        f"factor per core "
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
        for branch, b in e["branches"].items():
            lines += band_table(b["paper_bands"], branch) + [""]
            lines += [f"{branch}: top of the orbits " + ", ".join(
                f"{d} {v:.0f} µm" for d, v in b["largest_y_um"].items()) + "; first speed "
                "off 1T " + ", ".join(f"{d} {v:g} rad/s" if v is not None else f"{d} none"
                                      for d, v in b["first_off_1T"].items()) + ".", ""]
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


def band_table(rows: list, branch: str = "runup") -> list[str]:
    """Markdown lines: the 'paper says / we get' table of :func:`band_rows`."""
    discs = list(rows[0]["discs"]) if rows else []
    out = ["| band (rad/s) | paper says | " + " | ".join(f"{d}: we get ({branch})"
                                                      for d in discs) + " |",
           "|---|---|" + "---|" * len(discs)]
    for r in rows:
        cells = [v["text"] + (f" — **{v['verdict']}**" if v["verdict"] != "–" else "")
                 for v in r["discs"].values()]
        out.append(f"| {r['band']}. {r['lo']:g}–{r['hi']:g} | {r['paper']} | "
                   + " | ".join(cells) + " |")
    return out
