"""Machinery-diagnostics plots of run-ups and coast-downs (ISO 13373-3, API 684 style):
Bode, polar, shaft centreline, full-spectrum cascade, orbit + timebase with
keyphasor marks.

Data come from the analysis layer (:mod:`rotor_rub_sim.signals.tracking`: 1X
vectors per revolution of a bag's ramp, or the steady 1X of each sweep point),
so one drawing serves live bags and sweeps. Conventions, as on the usual
instruments:

* amplitude: 1X zero-to-peak, µm;
* phase: **lag** in degrees (0–360), the shaft angle from the keyphasor mark to
  the next positive peak of the probe's 1X signal; it grows with speed, by about
  180° through a critical speed (90° at the peak);
* polar plot: the 1X vector at angle = phase lag measured from the top (the
  transducer's direction) **against** the rotation (the shaft turns
  counter-clockwise seen from +z: x right, y up), radius = amplitude, speeds
  annotated along the curve;
* shaft centreline: the mean position of each revolution (x right, y up, µm),
  coloured by speed, with the convex point (0, δ) and a circle of radius δ for
  scale (the rotor has no casing circle: it rubs at the fixed convex points);
* full-spectrum cascade: forward whirl at positive, backward at negative
  frequencies, one Hann window per row, against speed.
"""
from __future__ import annotations

import math

import numpy as np
from matplotlib.colors import LogNorm
from matplotlib.patches import Circle

from rotor_rub_sim.plots.figures import UM, new_figure

STATIONS = ("compressor", "support1", "support2", "turbine")
_COLORS = {"x": "C0", "y": "C3"}


def _columns(channels) -> dict:
    return {name: i for i, name in enumerate(channels)}


# ------------------------------------------------------------------------- primitives
def plot_bode(amp_ax, phase_ax, speed, amplitude, lag_deg, *, label: str | None = None,
              color: str | None = None) -> None:
    """1X amplitude (m, drawn in µm) and phase lag (deg, 0–360) against speed (rad/s)."""
    speed = np.asarray(speed, float)
    order = np.argsort(speed)
    amp_ax.plot(speed[order], np.asarray(amplitude)[order] * UM, lw=0.9, color=color,
                label=label)
    # dots, not a line: the wrap at 360° would draw a vertical stroke
    phase_ax.plot(speed[order], np.asarray(lag_deg)[order], ".", ms=1.8, color=color)
    amp_ax.set_ylabel("1X amplitude (µm 0-pk)")
    phase_ax.set_ylabel("phase lag (°)")
    phase_ax.set_ylim(0, 360)
    phase_ax.set_yticks([0, 90, 180, 270, 360])
    phase_ax.set_xlabel("Ω (rad/s)")


def plot_polar(ax, vector, speed, *, label: str | None = None, color: str | None = None,
               n_labels: int = 5) -> None:
    """1X vectors (complex, m) on a polar axes: angle = phase lag from the top against
    the rotation, radius in µm; ``n_labels`` speeds annotated."""
    vector = np.asarray(vector)
    speed = np.asarray(speed, float)
    ax.set_theta_zero_location("N")
    ax.set_theta_direction(-1)          # lag grows clockwise: against the rotation
    lag = np.radians(np.mod(-np.degrees(np.angle(vector)), 360.0))
    r = np.abs(vector) * UM
    ax.plot(lag, r, lw=0.9, color=color, label=label)
    if len(r):
        ax.plot(lag[:1], r[:1], "o", ms=3, color=color)
        for k in np.linspace(0, len(r) - 1, min(n_labels, len(r))).astype(int):
            ax.annotate(f"{speed[k]:.0f}", (lag[k], r[k]), fontsize=6, color=color,
                        textcoords="offset points", xytext=(3, 3))


def plot_centreline(ax, mean_x, mean_y, speed, *, clearance: float | None = None,
                    cmap: str = "viridis"):
    """Mean shaft position per revolution (m, drawn in µm) coloured by speed; the
    convex point at (0, δ) and a circle of radius δ when ``clearance`` is given."""
    mx, my = np.asarray(mean_x) * UM, np.asarray(mean_y) * UM
    ax.plot(mx, my, lw=0.4, color="0.6")
    sc = ax.scatter(mx, my, c=speed, s=5, cmap=cmap, zorder=3)
    # at least ±1 µm: do not magnify nanometre round-off of a centred shaft into a path
    # (nanmax: a sweep point that diverged has no mean position)
    lim = max(1.1 * float(np.nanmax(np.abs(np.r_[mx, my, 0.0]))), 1.0)
    if clearance is not None:
        d = clearance * UM
        ax.add_patch(Circle((0, 0), d, fill=False, ls="--", lw=0.7, color="0.4"))
        ax.plot([0], [d], marker="v", ms=7, color="k", ls="", label="convex point")
        ax.legend(fontsize=6, loc="lower right", frameon=False)
        lim = max(lim, 1.15 * d)
    ax.set_xlim(-lim, lim)      # square, centred on the bearing centre line
    ax.set_ylim(-lim, lim)
    ax.plot([0], [0], "+", color="0.3")
    ax.set_aspect("equal", adjustable="box")
    ax.set_xlabel("mean x (µm)")
    ax.set_ylabel("mean y (µm)")
    return sc


def plot_full_cascade(ax, cascade, *, orders=(1.0, 2.0), unit_scale: float = UM):
    """A :class:`rotor_rub_sim.signals.tracking.FullCascade` (amplitude in m, drawn in µm,
    log colour): forward at f > 0, backward at f < 0, ±kX lines."""
    amp = np.maximum(cascade.amplitude * unit_scale, 1e-4)   # NaN rows (diverged) stay blank
    top = float(np.nanmax(np.r_[amp.ravel(), 1e-4]))
    mesh = ax.pcolormesh(cascade.frequency_hz, cascade.speed, amp, shading="nearest",
                         norm=LogNorm(vmin=max(top * 1e-4, 1e-4), vmax=top),
                         cmap="viridis", rasterized=True)
    for k in orders:
        for sign in (1, -1):
            ax.plot(sign * k * cascade.speed / (2 * math.pi), cascade.speed, color="w", lw=0.5,
                    ls=":")
        ax.text(k * cascade.speed[-1] / (2 * math.pi), cascade.speed[-1], f"{k:g}X", color="w",
                fontsize=7, va="bottom", ha="center")
    ax.axvline(0, color="w", lw=0.5)
    ax.set_xlabel("f (Hz): backward < 0 < forward")
    ax.set_ylabel("Ω (rad/s)")
    return mesh


def plot_timebase(ax, t, x, y, keys) -> None:
    """x and y (m, drawn in µm) against time with the keyphasor marks (dots on each trace
    at the mark times, and thin vertical lines)."""
    t = np.asarray(t, float)
    t0 = t[0] if len(t) else 0.0
    keys = np.asarray(keys, float)
    keys = keys[(keys >= t[0]) & (keys <= t[-1])] if len(t) else keys
    for name, sig in (("x", x), ("y", y)):
        ax.plot(t - t0, np.asarray(sig) * UM, lw=0.7, color=_COLORS[name], label=name)
        ax.plot(keys - t0, np.interp(keys, t, sig) * UM, "o", ms=3.5, mfc="none",
                color=_COLORS[name])
    for k in keys:
        ax.axvline(k - t0, color="0.75", lw=0.5, zorder=0)
    ax.set_xlabel("t (s)")
    ax.set_ylabel("displacement (µm)")
    ax.legend(fontsize=7, frameon=False, loc="upper right")


# ------------------------------------------------------------------------- figures
def bode_figure(speed, vector, channels, *, title: str | None = None):
    """Bode plot per probe station (columns): phase lag (top) and 1X amplitude (bottom)
    of its x and y probes against speed. ``vector`` (n, channels) complex 1X (m)."""
    col = _columns(channels)
    stations = [s for s in STATIONS if f"x_{s}" in col]
    fig = new_figure(3.2 * len(stations) + 0.8, 5.6)
    axes = fig.subplots(2, len(stations), squeeze=False, sharex=True)
    vector = np.asarray(vector)
    for c, st in enumerate(stations):
        for ax_name in ("x", "y"):
            v = vector[:, col[f"{ax_name}_{st}"]]
            plot_bode(axes[1, c], axes[0, c], speed, np.abs(v),
                      np.mod(-np.degrees(np.angle(v)), 360.0), label=ax_name,
                      color=_COLORS[ax_name])
        axes[0, c].set_title(st, fontsize=9)
        axes[0, c].set_xlabel("")
        axes[1, c].legend(fontsize=7, frameon=False)
    if title:
        fig.suptitle(title, fontsize=10)
    return fig


def polar_figure(speed, vector, channels, *, title: str | None = None):
    """Polar plot of the 1X vector of the x and y probes of each station."""
    col = _columns(channels)
    stations = [s for s in STATIONS if f"x_{s}" in col]
    fig = new_figure(3.3 * len(stations) + 0.4, 3.9)
    vector = np.asarray(vector)
    for c, st in enumerate(stations):
        ax = fig.add_subplot(1, len(stations), c + 1, projection="polar")
        for ax_name in ("x", "y"):
            plot_polar(ax, vector[:, col[f"{ax_name}_{st}"]], speed, label=ax_name,
                       color=_COLORS[ax_name])
        ax.set_title(f"{st} (µm, lag °)", fontsize=9)
        ax.tick_params(labelsize=6)
        if c == 0:
            ax.legend(fontsize=7, frameon=False, loc="lower left", bbox_to_anchor=(-0.2, -0.15))
    if title:
        fig.suptitle(title, fontsize=10)
    return fig


def centreline_figure(speed, mean, channels, clearances: dict | None = None, *,
                      title: str | None = None):
    """Shaft centreline plot per station: mean (x, y) per revolution against speed."""
    col = _columns(channels)
    stations = [s for s in STATIONS if f"x_{s}" in col]
    fig = new_figure(3.2 * len(stations) + 1.2, 3.8)
    axes = fig.subplots(1, len(stations), squeeze=False)[0]
    mean = np.asarray(mean)
    sc = None
    for ax, st in zip(axes, stations):
        sc = plot_centreline(ax, mean[:, col[f"x_{st}"]], mean[:, col[f"y_{st}"]], speed,
                             clearance=(clearances or {}).get(st))
        ax.set_title(st, fontsize=9)
    if sc is not None:
        fig.colorbar(sc, ax=list(axes), label="Ω (rad/s)", shrink=0.8)
    if title:
        fig.suptitle(title, fontsize=10)
    return fig


def full_cascade_figure(cascades: dict, *, title: str | None = None):
    """Full-spectrum cascades, one panel per disc: ``{disc: FullCascade}``."""
    fig = new_figure(5.5 * len(cascades) + 0.5, 5.0)
    axes = fig.subplots(1, len(cascades), squeeze=False)[0]
    for ax, (disc, c) in zip(axes, cascades.items()):
        if len(c.speed) < 2:
            ax.text(0.5, 0.5, "record too short for a cascade", ha="center",
                    transform=ax.transAxes)
            continue
        mesh = plot_full_cascade(ax, c)
        ax.set_title(f"{disc}: full spectrum (x + iy)", fontsize=9)
        fig.colorbar(mesh, ax=ax, label="whirl radius (µm)")
    if title:
        fig.suptitle(title, fontsize=10)
    return fig


__all__ = ["STATIONS", "bode_figure", "centreline_figure", "full_cascade_figure",
           "plot_bode", "plot_centreline", "plot_full_cascade", "plot_polar", "plot_timebase",
           "polar_figure"]
