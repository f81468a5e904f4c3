"""PNG figures of a recorded run (``rotor-rub-sim analyze``): orbits, Poincaré
maps, spectra, the cascade over a speed change, impact-force histories.

Built on the drawing primitives of :mod:`rotor_rub_sim.plots.figures` (Figure
objects, no pyplot) and on :mod:`rotor_rub_sim.bag.analysis` for the
data. Units on the axes: µm, mm/s, N, Hz / orders, rad/s.
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from matplotlib.colors import LogNorm

from rotor_rub_sim.bag.analysis import DISCS, BagRun, cascade, is_steady, poincare_points
from rotor_rub_sim.bag.segments import ramp_track
from rotor_rub_sim.signals.segments import SpeedSegment
from rotor_rub_sim.signals.spectrum import amplitude_spectrum
from rotor_rub_sim.signals.tracking import full_cascade
from rotor_rub_sim.plots.figures import (UM, label_color, new_figure, plot_force, plot_orbit,
                                         plot_poincare, plot_spectrum, save)
from rotor_rub_sim.plots.machinery import (bode_figure, centreline_figure, full_cascade_figure,
                                           plot_timebase, polar_figure)

TAIL_REVOLUTIONS = 10   # orbits and force zooms show the last revolutions of the record


def _tail(run: BagRun, revolutions: float) -> slice:
    speed = float(np.nanmean(run.speed)) if len(run.speed) else 2 * math.pi * 50
    n = int(round(revolutions * 2 * math.pi / speed * run.sample_rate))
    return slice(max(0, len(run) - n), len(run))


def _labels(summary: dict | None) -> dict:
    if not summary:
        return {}
    return {d: summary["discs"][d]["motion"]["label"] for d in summary.get("discs", {})}


def orbit_figure(run: BagRun, summary: dict | None = None,
                 revolutions: float = TAIL_REVOLUTIONS, labels: dict | None = None):
    """Orbit (y against x) of each disc over the last ``revolutions``, the clearance
    line and the keyphasor points of that span; below, the timebase (x, y against t)
    of the last 3 of those revolutions with the keyphasor marks."""
    fig = new_figure(10.0, 7.2)
    labels = labels if labels is not None else _labels(summary)
    tail = _tail(run, revolutions)
    grid = fig.subplots(2, 2, height_ratios=[2.2, 1.0])
    for c, disc in enumerate(DISCS):
        short = _tail(run, min(3.0, revolutions))
        plot_timebase(grid[1, c], run.t[short], run.channel(f"x_{disc}")[short],
                      run.channel(f"y_{disc}")[short], run.keyphasor)
        grid[1, c].set_title(f"{disc}: timebase, keyphasor marks", fontsize=9)
    for ax, disc in zip(grid[0], DISCS):
        x, y = run.channel(f"x_{disc}")[tail], run.channel(f"y_{disc}")[tail]
        plot_orbit(ax, x, y)
        pts = poincare_points(run, disc)
        sel = pts.t >= run.t[tail.start]
        if np.any(sel):
            xk = np.interp(pts.t[sel], run.t, run.channel(f"x_{disc}"))
            ax.plot(xk * UM, pts.y[sel] * UM, "o", ms=4, mfc="none",
                    color=label_color(labels.get(disc, "unknown")), label="keyphasor")
        clearance = run.clearance(disc)
        if clearance is not None:
            ax.axhline(clearance * UM, color="0.4", lw=0.7, ls="--", label="clearance δ")
        ax.legend(fontsize=7, loc="lower right", frameon=False)
        ax.set_title(f"{disc}: last {revolutions:g} rev" +
                     (f", {labels[disc]}" if disc in labels else ""), fontsize=9)
    return fig


def poincare_figure(run: BagRun, summary: dict | None = None):
    """Poincaré map (ẏ against y) per disc; over a speed change, y against speed."""
    fig = new_figure(10.0, 4.5)
    labels = _labels(summary)
    steady = is_steady(run)
    for ax, disc in zip(fig.subplots(1, 2), DISCS):
        pts = poincare_points(run, disc)
        color = label_color(labels.get(disc, "unknown"))
        if steady:
            span_y = 0.1 * float(np.ptp(run.channel(f"y_{disc}")))
            speed = float(np.mean(run.speed)) if len(run.speed) else 0.0
            plot_poincare(ax, pts.y, pts.ydot, color=color, min_span=(span_y, speed * span_y))
            ax.set_title(f"{disc}: {len(pts.t)} points, {labels.get(disc, '?')}", fontsize=9)
        else:
            ax.plot(run.speed_at(pts.t), pts.y * UM, ".", ms=2, color=color)
            ax.set_xlabel("Ω (rad/s)")
            ax.set_ylabel("Poincaré y (µm)")
            ax.set_title(f"{disc}: keyphasor samples over the speed change", fontsize=9)
    return fig


def spectrum_figure(run: BagRun, max_order: float = 6.0):
    """Hann amplitude spectra of x and y per disc, against orders of the running speed."""
    fig = new_figure(10.0, 4.5)
    speed = float(np.mean(run.speed)) if len(run.speed) else None
    for ax, disc in zip(fig.subplots(1, 2), DISCS):
        for ch in ("x", "y"):
            spec = amplitude_spectrum(run.channel(f"{ch}_{disc}"), run.sample_rate,
                                      speed=speed).in_micrometres()
            xs = spec.order if speed else spec.frequency_hz
            sel = xs <= (max_order if speed else xs[-1])
            ax.semilogy(xs[sel], np.maximum(spec.amplitude[sel], 1e-6), lw=0.7, label=ch)
        ax.set_xlabel("order (× Ω/2π)" if speed else "f (Hz)")
        ax.set_ylabel("amplitude (µm)")
        ax.set_xlim(0, max_order if speed else None)
        ax.legend(fontsize=7, frameon=False)
        title = f"{disc}" + (f", Ω = {speed:.1f} rad/s" if speed else "")
        if not is_steady(run):
            title += " (mean over a speed change)"
        ax.set_title(title, fontsize=9)
    return fig


def cascade_figure(run: BagRun, window_s: float = 0.1, max_hz: float | None = None,
                   orders=(0.5, 1.0, 2.0, 3.0)):
    """Cascade: amplitude of y (colour, log scale) against frequency and speed per disc,
    with order lines, and the speed history."""
    fig = new_figure(11.0, 5.0)
    axes = fig.subplots(1, 3, width_ratios=[1.0, 1.0, 0.6])
    top = max_hz
    if top is None and len(run.speed):
        top = 4.0 * float(np.max(run.speed)) / (2 * math.pi)
    for ax, disc in zip(axes[:2], DISCS):
        c = cascade(run, disc, window_s=window_s, max_hz=top)
        if len(c.speed) < 2:
            ax.text(0.5, 0.5, "record too short for a cascade", ha="center",
                    transform=ax.transAxes)
            continue
        amp = np.maximum(c.amplitude_um, 1e-4)
        mesh = ax.pcolormesh(c.frequency_hz, c.speed, amp, shading="nearest",
                             norm=LogNorm(vmin=max(amp.max() * 1e-4, 1e-4), vmax=amp.max()),
                             cmap="viridis", rasterized=True)
        for k in orders:
            ax.plot(k * c.speed / (2 * math.pi), c.speed, color="w", lw=0.6, ls=":")
            ax.text(k * c.speed[-1] / (2 * math.pi), c.speed[-1], f"{k:g}X", color="w",
                    fontsize=7, va="bottom", ha="center")
        ax.set_xlabel("f (Hz)")
        ax.set_ylabel("Ω (rad/s)")
        ax.set_title(f"{disc} y, {window_s:g} s windows", fontsize=9)
        fig.colorbar(mesh, ax=ax, label="amplitude (µm)")
    ax = axes[2]
    ax.plot(run.speed_t - run.t[0], run.speed, lw=0.8)
    ax.set_xlabel("t (s)")
    ax.set_ylabel("Ω (rad/s)")
    ax.set_title("speed", fontsize=9)
    return fig


def forces_figure(run: BagRun, revolutions: float = 5.0):
    """Impact (normal) force of each convex point: whole record and the last revolutions."""
    fig = new_figure(10.0, 6.0)
    full, zoom = fig.subplots(2, 1)
    tail = _tail(run, revolutions)
    discs = run.point_discs()
    for j in range(run.normal.shape[1]):
        label = f"point {j + 1} ({discs[j] if j < len(discs) else '?'})"
        plot_force(full, run.t, run.normal[:, j], label=label)
        plot_force(zoom, run.t[tail], run.normal[tail, j], label=label)
    full.set_title("normal force, whole record", fontsize=9)
    zoom.set_title(f"last {revolutions:g} revolutions (t from the zoom start)", fontsize=9)
    full.legend(fontsize=7, frameon=False)
    return fig


def hold_figure(run: BagRun, segment: dict, max_order: float = 6.0):
    """One hold: orbit + timebase with keyphasor marks, Poincaré map, spectrum (orders)
    per disc (columns), over the analysed part of the hold."""
    speed = segment["speed0"]
    labels = {d: v["motion"]["label"] for d, v in segment.get("discs", {}).items()}
    fig = new_figure(10.0, 11.0)
    axes = fig.subplots(4, 2, height_ratios=[2.0, 1.0, 1.6, 1.4])
    tail = _tail(run, TAIL_REVOLUTIONS)
    short = _tail(run, 3.0)
    for c, disc in enumerate(DISCS):
        x, y = run.channel(f"x_{disc}"), run.channel(f"y_{disc}")
        plot_orbit(axes[0, c], x[tail], y[tail])
        keys = run.keyphasor[run.keyphasor >= run.t[tail.start]]
        axes[0, c].plot(np.interp(keys, run.t, x) * UM, np.interp(keys, run.t, y) * UM, "o",
                        ms=4, mfc="none", color=label_color(labels.get(disc, "unknown")))
        clearance = run.clearance(disc)
        if clearance is not None:
            axes[0, c].axhline(clearance * UM, color="0.4", lw=0.7, ls="--")
        axes[0, c].set_title(f"{disc}: Ω = {speed:.1f} rad/s, {labels.get(disc, '?')}",
                             fontsize=9)
        plot_timebase(axes[1, c], run.t[short], x[short], y[short], run.keyphasor)
        pts = poincare_points(run, disc)
        span = 0.1 * max(float(np.ptp(y)), 1e-9)
        plot_poincare(axes[2, c], pts.y, pts.ydot, color=label_color(labels.get(disc, "unknown")),
                      min_span=(span, speed * span))
        spec = amplitude_spectrum(y, run.sample_rate, speed=speed).in_micrometres()
        plot_spectrum(axes[3, c], spec, orders=True, max_x=max_order)
        for r, what in ((1, "timebase, keyphasor marks"), (2, "Poincaré map (keyphasor)"),
                        (3, "spectrum of y")):
            axes[r, c].set_title(f"{disc}: {what}", fontsize=9)
    fig.suptitle(f"hold {segment['index']}: t = {segment['t0']:.2f}–{segment['t1']:.2f} s "
                 f"(analysed from {segment.get('analysed_from_s', segment['t0']):.2f} s)",
                 fontsize=10)
    return fig


def _station_clearances(run: BagRun) -> dict:
    return {d: run.clearance(d) for d in DISCS if run.clearance(d) is not None}


def ramp_figures(run: BagRun, segment: dict) -> dict:
    """Bode, polar and shaft-centreline figures of one ramp (per-revolution 1X); none
    when the ramp spans too few revolutions."""
    track = ramp_track(run, _segment(segment))
    if len(track) < 2:
        return {}              # too few revolutions on this ramp for a curve
    what = "run-up" if segment["direction"] == "up" else "coast-down"
    title = (f"ramp {segment['index']} ({what}, {segment['speed0']:.0f} → "
             f"{segment['speed1']:.0f} rad/s, {segment['rate']:+.0f} rad/s²)")
    return {"bode": bode_figure(track.speed, track.vector, track.channels,
                                title=f"Bode: {title}"),
            "polar": polar_figure(track.speed, track.vector, track.channels,
                                  title=f"polar 1X: {title}"),
            "centreline": centreline_figure(track.speed, track.mean, track.channels,
                                            _station_clearances(run),
                                            title=f"shaft centreline: {title}")}


def bag_full_cascade_figure(run: BagRun, window_s: float = 0.1):
    """Full-spectrum cascade of each disc's orbit over the record."""
    top = 4.0 * float(np.max(run.speed)) / (2 * math.pi) if len(run.speed) else None
    cascades = {d: full_cascade(run.t, run.channel(f"x_{d}"), run.channel(f"y_{d}"),
                                run.sample_rate, run.speed_at, window_s=window_s, max_hz=top)
                for d in DISCS}
    return full_cascade_figure(cascades, title=f"full-spectrum cascade, {window_s:g} s windows")


def write_figures(run: BagRun, out_dir, summary: dict | None = None, dpi: int = 110) -> list[Path]:
    """All figures of a run as PNG files in ``out_dir``; returns their paths.

    Steady record: orbit.png (with the timebase), poincare.png, spectrum.png,
    forces.png. Speed change: poincare.png (against speed), cascade.png,
    full_cascade.png, forces.png, and per segment ``hold<k>.png`` (orbit + timebase,
    Poincaré, spectrum) or ``ramp<k>_bode.png``, ``ramp<k>_polar.png``,
    ``ramp<k>_centreline.png`` (k = the segment's index in summary["segments"]).
    """
    from rotor_rub_sim.bag.segments import segments_summary
    out_dir = Path(out_dir)
    if is_steady(run):
        figures = {"orbit": orbit_figure(run, summary), "poincare": poincare_figure(run, summary),
                   "spectrum": spectrum_figure(run), "forces": forces_figure(run)}
        return [save(fig, out_dir / f"{name}.png", dpi=dpi) for name, fig in figures.items()]
    paths = [save(poincare_figure(run, summary), out_dir / "poincare.png", dpi=dpi),
             save(cascade_figure(run), out_dir / "cascade.png", dpi=dpi),
             save(bag_full_cascade_figure(run), out_dir / "full_cascade.png", dpi=dpi),
             save(forces_figure(run), out_dir / "forces.png", dpi=dpi)]
    segments = (summary or {}).get("segments") or segments_summary(run)
    for seg in segments:
        k = seg["index"]
        if seg["kind"] == "hold":
            w = run.window(seg.get("analysed_from_s", seg["t0"]), seg["t1"])
            if len(w) >= 16:
                paths.append(save(hold_figure(w, seg), out_dir / f"hold{k}.png", dpi=dpi))
        else:
            for name, fig in ramp_figures(run, seg).items():
                paths.append(save(fig, out_dir / f"ramp{k}_{name}.png", dpi=dpi))
    return paths


def _segment(seg: dict) -> SpeedSegment:
    return SpeedSegment(seg["kind"], seg["t0"], seg["t1"], seg["speed0"], seg["speed1"],
                        seg["speed_min"], seg["speed_max"])


__all__ = ["bag_full_cascade_figure", "cascade_figure", "forces_figure", "hold_figure",
           "orbit_figure", "poincare_figure", "ramp_figures", "spectrum_figure",
           "write_figures"]
