"""Segmented analysis of a recorded run whose speed changes: steady holds and ramps.

The speed history of the bag is split by :func:`rotor_rub_sim.signals.segments.speed_segments`.
A **hold** is analysed like a steady bag after ``settle_revolutions`` (the transient
of the speed change; at most half the hold): motion class by the one classifier,
1X, orbit, dominant lines, contact. A **ramp** (run-up or coast-down) gets no motion
class (the classifier assumes a constant speed); instead its 1X vector per probe
is tracked revolution by revolution against the keyphasor
(:func:`rotor_rub_sim.signals.tracking.track_1x`): the Bode, polar and shaft
centreline data, with the peak 1X of each disc and the speed where it occurs
(the critical speed seen by that probe on that ramp). Both carry the contact
figures of their span. :func:`segments_markdown` is the table of ``summary.md``.
"""
from __future__ import annotations

import math

import numpy as np

from rotor_rub_sim.bag.analysis import (DISCS, PROBE_FIELDS, UM, BagRun, contact_summary,
                                        disc_summary)
from rotor_rub_sim.signals.segments import SpeedSegment, speed_segments
from rotor_rub_sim.signals.tracking import OneXTrack, track_1x

HOLD_SETTLE_REVOLUTIONS = 20.0   # skipped at the start of a hold (transient of the step)
BODE_MAX_POINTS = 400            # per ramp in summary.json (the figures use every revolution)
#: 1X window on ramps, revolutions (stepped by one): over 4 whole revolutions the 1/2X and
#: 1/4X of a 2T / 4T rub response are orthogonal to 1X and do not leak into it (over one
#: revolution they do); at 50 rad/s² the window spans ~2 rad/s of speed.
RAMP_REVOLUTIONS = 4


def run_segments(run: BagRun) -> list[SpeedSegment]:
    """Holds and ramps of a bag; one hold over the record when it has no speed topic."""
    if len(run.speed_t) >= 2:
        segs = speed_segments(run.speed_t, run.speed)
        if segs:
            return segs
    w = float(np.mean(run.speed)) if len(run.speed) else float("nan")
    return [SpeedSegment("hold", float(run.t[0]), float(run.t[-1]), w, w, w, w)]


def hold_window(run: BagRun, seg: SpeedSegment,
                settle_revolutions: float = HOLD_SETTLE_REVOLUTIONS) -> BagRun:
    """The part of a hold that is analysed: after ``settle_revolutions`` (at most half)."""
    w = max(seg.speed_min, 1e-9)
    settle = min(settle_revolutions * 2 * math.pi / w, 0.5 * seg.duration)
    return run.window(seg.t0 + settle, seg.t1)


def ramp_track(run: BagRun, seg: SpeedSegment, revolutions: int = RAMP_REVOLUTIONS
               ) -> OneXTrack:
    """1X vectors and mean positions of the 8 probes over a ramp: windows of
    ``revolutions`` revolutions, one per revolution."""
    w = run.window(seg.t0, seg.t1)
    return track_1x(w.t, w.probes, w.keyphasor, PROBE_FIELDS, revolutions=revolutions)


def _bode_dict(track: OneXTrack) -> dict:
    step = max(1, int(math.ceil(len(track) / BODE_MAX_POINTS)))
    sel = slice(None, None, step)
    return {"speed": [float(v) for v in track.speed[sel]],
            "t": [float(v) for v in track.t[sel]],
            "channels": {name: {
                "amplitude_um": [float(v) for v in track.amplitude[sel, i] * UM],
                "phase_lag_deg": [float(v) for v in track.phase_lag_deg[sel, i]],
                "mean_um": [float(v) for v in track.mean[sel, i] * UM]}
                for i, name in enumerate(track.channels)}}


def _ramp_discs(track: OneXTrack) -> dict:
    out = {}
    for disc in DISCS:
        d = {}
        for ax in ("x", "y"):
            i = track.column(f"{ax}_{disc}")
            if len(track) == 0:
                continue
            k = int(np.argmax(track.amplitude[:, i]))
            d[f"peak_1x_{ax}_um"] = float(track.amplitude[k, i] * UM)
            d[f"peak_1x_{ax}_speed"] = float(track.speed[k])
            d[f"phase_lag_{ax}_deg_start"] = float(track.phase_lag_deg[0, i])
            d[f"phase_lag_{ax}_deg_end"] = float(track.phase_lag_deg[-1, i])
        out[disc] = d
    return out


def segment_summary(run: BagRun, seg: SpeedSegment, index: int,
                    settle_revolutions: float = HOLD_SETTLE_REVOLUTIONS) -> dict:
    """One segment as a JSON-ready dict (see the module docstring)."""
    out = {"index": index, **seg.as_dict(), "duration_s": seg.duration}
    span = run.window(seg.t0, seg.t1)
    out["contacts"] = contact_summary(span) if len(span) >= 2 else []
    if seg.kind == "hold":
        # a hold that opens the record was settled before recording (or is cut by
        # --skip); one after a ramp carries the step's transient
        w = hold_window(run, seg, settle_revolutions if index > 0 else 0.0)
        out["analysed_from_s"] = float(w.t[0]) if len(w) else seg.t1
        discs = {}
        for disc in DISCS:
            if len(w) < 16 or len(w.keyphasor) < 2:
                continue
            d = disc_summary(w, disc, n_lines=3)
            d.pop("poincare_y_um", None)
            d.pop("poincare_ydot_mm_s", None)
            discs[disc] = d
        out["discs"] = discs
    else:
        track = ramp_track(run, seg)
        out["revolutions"] = len(track)
        out["discs"] = _ramp_discs(track)
        out["bode"] = _bode_dict(track)
    return out


def segments_summary(run: BagRun, settle_revolutions: float = HOLD_SETTLE_REVOLUTIONS
                     ) -> list[dict]:
    """:func:`segment_summary` of every hold and ramp of ``run``."""
    return [segment_summary(run, s, k, settle_revolutions)
            for k, s in enumerate(run_segments(run))]


def _cell(d: dict, key: str, fmt: str = "{:.1f}") -> str:
    v = d.get(key)
    return "–" if v is None else fmt.format(v)


def segments_markdown(segments: list[dict]) -> str:
    """The per-segment table of summary.md: time and speed range, kind, motion class
    (holds), 1X of each disc's y probe (hold: the value; ramp: peak and where), contact."""
    head = ["| # | t (s) | speed (rad/s) | kind | " +
            " | ".join(f"{d} motion | {d} 1X y (µm)" for d in DISCS) + " | contact % (points) |",
            "|---" * (5 + 2 * len(DISCS)) + "|"]
    rows = []
    for s in segments:
        kind = "hold" if s["kind"] == "hold" else \
            f"ramp {s['direction']} ({s['rate']:+.0f} rad/s²)"
        speed = (f"{s['speed0']:.1f}" if s["kind"] == "hold"
                 else f"{s['speed0']:.1f} → {s['speed1']:.1f}")
        cells = [str(s["index"]), f"{s['t0']:.2f}–{s['t1']:.2f}", speed, kind]
        for disc in DISCS:
            d = s.get("discs", {}).get(disc, {})
            if s["kind"] == "hold":
                m = d.get("motion", {})
                cells.append(f"{m.get('label', '–')} ({m.get('confidence', 0):.2f})" if m else "–")
                cells.append(_cell(d.get("one_x", {}), "amplitude_y_um", "{:.2f}"))
            else:
                cells.append("– (ramp)")
                cells.append(f"peak {d['peak_1x_y_um']:.1f} at {d['peak_1x_y_speed']:.0f} rad/s"
                             if "peak_1x_y_um" in d else "–")
        cells.append(", ".join(f"{100 * c['contact_fraction']:.1f}"
                               for c in s.get("contacts", [])) or "–")
        rows.append("| " + " | ".join(cells) + " |")
    return "\n".join(head + rows)


def analysis_markdown(summary: dict) -> str:
    """summary.md of ``rotor-rub-sim analyze``: the bag, its speed, the segments table,
    and per convex point the contact over the whole record."""
    sp = summary["speed"]
    lines = [f"## Analysis of `{summary['bag']}`", "",
             f"- {summary['duration_s']:.3f} s at {summary['sample_rate']:g} Hz, "
             f"{summary['keyphasor_marks']} keyphasor marks, {len(summary['gaps'])} gap(s)",
             f"- speed {sp['min']:.1f}–{sp['max']:.1f} rad/s"
             + ("" if sp["steady"] else f", {len(summary['segments'])} segments (holds and ramps)"),
             "", "Segments (motion class on holds; on ramps the 1X peak and its speed):", "",
             segments_markdown(summary["segments"]), "",
             "| convex point | disc | peak normal force (N) | in contact | impacts |",
             "|---|---|---|---|---|"]
    for c in summary["contacts"]:
        lines.append(f"| {c['point']} | {c['disc']} | {c['peak_normal_N'] + 0.0:.2f} | "
                     f"{100 * c['contact_fraction']:.1f} % | {c['impacts']} |")
    if summary.get("figures"):
        lines += ["", "Figures: " + ", ".join(f"`{f}`" for f in summary["figures"])]
    return "\n".join(lines)


__all__ = ["HOLD_SETTLE_REVOLUTIONS", "RAMP_REVOLUTIONS", "analysis_markdown", "hold_window", "ramp_track", "run_segments",
           "segment_summary", "segments_markdown", "segments_summary"]
