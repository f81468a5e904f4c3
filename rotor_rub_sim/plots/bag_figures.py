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
from rotor_rub_sim.signals.spectrum import amplitude_spectrum
from rotor_rub_sim.plots.figures import UM, label_color, new_figure, plot_force, plot_orbit, plot_poincare, save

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
                 revolutions: float = TAIL_REVOLUTIONS):
    """Orbit (y against x) of each disc over the last ``revolutions``, the clearance
    line and the Poincaré points of that span."""
    fig = new_figure(10.0, 4.8)
    labels = _labels(summary)
    tail = _tail(run, revolutions)
    for ax, disc in zip(fig.subplots(1, 2), DISCS):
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


def write_figures(run: BagRun, out_dir, summary: dict | None = None, dpi: int = 110) -> list[Path]:
    """All figures of a run as PNG files in ``out_dir``; returns their paths.

    orbit.png, poincare.png, spectrum.png, forces.png, and cascade.png when the
    speed changes over the record.
    """
    out_dir = Path(out_dir)
    figures = {"orbit": orbit_figure(run, summary), "poincare": poincare_figure(run, summary),
               "spectrum": spectrum_figure(run), "forces": forces_figure(run)}
    if not is_steady(run):
        figures["cascade"] = cascade_figure(run)
    return [save(fig, out_dir / f"{name}.png", dpi=dpi) for name, fig in figures.items()]


__all__ = ["cascade_figure", "forces_figure", "orbit_figure", "poincare_figure",
           "spectrum_figure", "write_figures"]
