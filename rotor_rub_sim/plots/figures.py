"""Matplotlib figures of the rotor (PNG): bifurcation diagrams, response panels,
impact forces, Campbell diagram.

Figures are made with :class:`matplotlib.figure.Figure` directly (no pyplot, no
global backend switch): ``savefig`` renders PNG through Agg whatever backend the
caller uses, and figures can be built from threads.

Two layers: small ``plot_*(ax, ...)`` functions that draw one thing on one axes
(reusable, e.g. by the bag-analysis plots), and ``*_figure`` functions that lay
out the paper's figures from a sweep result or simulation results. Units: Ω in
rad/s, displacements in µm, velocities in mm/s, forces in N, frequencies in Hz
or orders (multiples of the running frequency Ω/2π).
"""
from __future__ import annotations

import textwrap
from pathlib import Path
from typing import Mapping, Sequence

import numpy as np
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from rotor_rub_sim.core.simulator import DIVERGED_LABEL
from rotor_rub_sim.signals.spectrum import Spectrum, amplitude_spectrum

UM = 1e6          # m -> µm
MM_S = 1e3        # m/s -> mm/s

LABEL_COLORS = {"1T": "#1f77b4", "2T": "#ff7f0e", "3T": "#2ca02c", "4T": "#d62728",
                "QP": "#9467bd", "chaos": "#000000", "unknown": "#aaaaaa",
                DIVERGED_LABEL: "#e377c2"}    # a sweep point whose run left the finite numbers
_HIGHER_PERIOD_COLOR = "#8c564b"   # 5T .. 12T


def label_color(label: str) -> str:
    """Colour of a motion label (1T..4T, higher nT, QP, chaos, unknown, diverged)."""
    if label in LABEL_COLORS:
        return LABEL_COLORS[label]
    return _HIGHER_PERIOD_COLOR if label.endswith("T") else LABEL_COLORS["unknown"]


def _label_key(label: str):
    if label.endswith("T") and label[:-1].isdigit():
        return (0, int(label[:-1]))
    others = ["QP", "chaos", "unknown", DIVERGED_LABEL]
    return (1, others.index(label) if label in others else 9)


def new_figure(width: float = 8.0, height: float = 5.0, layout: str | None = "constrained"
               ) -> Figure:
    """A Figure (no pyplot). ``layout=None`` for big grids: constrained layout costs
    seconds there; the caller spaces the axes with ``subplots_adjust``."""
    return Figure(figsize=(width, height), layout=layout)


def save(fig: Figure, path: str | Path, dpi: int = 110) -> Path:
    """Write ``fig`` as PNG (parent directories made)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=dpi, format="png")
    return path


# ------------------------------------------------------------------------- primitives
def plot_bifurcation(ax, speeds, y, labels, *, marker_size: float = 1.0, legend: bool = True,
                     clearance: float | None = None) -> None:
    """Poincaré y (m, shape (S, k), NaN padded) against Ω (rad/s), coloured by label (S,)."""
    speeds = np.asarray(speeds, float)
    y = np.asarray(y, float).reshape(len(speeds), -1) * UM
    labels = np.asarray(labels).astype(str)
    for lab in sorted(set(labels), key=_label_key):
        sel = labels == lab
        xs = np.repeat(speeds[sel], y.shape[1])
        ys = y[sel].ravel()
        ok = np.isfinite(ys)
        ax.scatter(xs[ok], ys[ok], s=marker_size, c=label_color(lab), marker=".",
                   linewidths=0, rasterized=True, label=lab)
    for s in speeds[labels == DIVERGED_LABEL]:   # no Poincare points: mark the speed itself
        ax.axvline(s, color=label_color(DIVERGED_LABEL), lw=0.8, alpha=0.6)
    if clearance is not None:
        ax.axhline(clearance * UM, color="0.5", lw=0.6, ls="--")
    ax.set_xlabel("Ω (rad/s)")
    ax.set_ylabel("Poincaré y (µm)")
    if legend and len(labels):
        handles = [Line2D([], [], ls="", marker="o", ms=4, color=label_color(lab), label=lab)
                   for lab in sorted(set(labels), key=_label_key)]
        if clearance is not None:
            handles.append(Line2D([], [], color="0.5", lw=0.6, ls="--", label="clearance δ"))
        ax.legend(handles=handles, fontsize=7, loc="best", ncol=2, frameon=False)


def plot_waveform(ax, t, y, *, ylabel: str = "y (µm)") -> None:
    """y (m) against t (s), time from the first sample shown."""
    t = np.asarray(t, float)
    ax.plot(t - t[0], np.asarray(y) * UM, lw=0.7)
    ax.set_xlabel("t (s)")
    ax.set_ylabel(ylabel)


def plot_orbit(ax, x, y) -> None:
    """Whirl orbit y against x (m), equal axes in µm."""
    ax.plot(np.asarray(x) * UM, np.asarray(y) * UM, lw=0.5)
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x (µm)")
    ax.set_ylabel("y (µm)")


def plot_poincare(ax, y, ydot, *, color: str | None = None,
                  min_span: tuple[float, float] | None = None) -> None:
    """Poincaré map ẏ (m/s) against y (m), in mm/s and µm.

    ``min_span`` (m, m/s): the smallest axis ranges shown, so that a 1T point whose
    jitter is far below the orbit size is drawn as a point, not magnified into a
    cloud (pass e.g. 10 % of the orbit's y range and Ω times that).
    """
    y = np.asarray(y, float) * UM
    yd = np.asarray(ydot, float) * MM_S
    ax.plot(y, yd, ".", ms=2.5, color=color)
    ax.ticklabel_format(useOffset=False)
    if min_span is not None and len(y):
        for vals, span, setter in ((y, min_span[0] * UM, ax.set_xlim),
                                   (yd, min_span[1] * MM_S, ax.set_ylim)):
            lo, hi = np.nanmin(vals), np.nanmax(vals)
            if hi - lo < span:
                mid = 0.5 * (lo + hi)
                setter(mid - 0.5 * span, mid + 0.5 * span)
    ax.set_xlabel("y (µm)")
    ax.set_ylabel("ẏ (mm/s)")


def plot_spectrum(ax, spec: Spectrum, *, orders: bool = False, max_x: float | None = None
                  ) -> None:
    """Amplitude spectrum (amplitude in ``spec.unit``; µm for ``in_micrometres()``),
    against Hz or, with ``orders`` (needs ``spec.speed``), against orders."""
    x = spec.order if orders else spec.frequency_hz
    if x is None:
        raise ValueError("orders=True needs a spectrum with a speed")
    amp = spec.amplitude
    sel = slice(None) if max_x is None else x <= max_x
    ax.plot(x[sel], amp[sel], lw=0.7)
    ax.set_xlabel("order (× Ω/2π)" if orders else "f (Hz)")
    unit = {"um": "µm", "": "input unit"}.get(spec.unit, spec.unit)
    ax.set_ylabel(f"amplitude ({unit})")
    ax.set_xlim(0, max_x if max_x is not None else x[-1])


def plot_force(ax, t, force, *, label: str | None = None) -> None:
    """Normal (impact) force (N) against t (s), time from the first sample."""
    t = np.asarray(t, float)
    ax.plot(t - t[0], force, lw=0.7, label=label)
    ax.set_xlabel("t (s)")
    ax.set_ylabel("impact force (N)")


def plot_campbell(ax, camp: dict, critical: Sequence[float] = (), *,
                  max_frequency: float | None = None) -> None:
    """Campbell diagram from :func:`rotor_rub_sim.core.modal.campbell`: forward (solid)
    and backward (dashed) branches in rad/s, the 1X line and the forward critical speeds."""
    sp = np.asarray(camp["speeds"], float)
    freq = np.asarray(camp["frequency"], float)
    whirl = np.asarray(camp["whirl"])
    for k in range(freq.shape[1]):
        fw = whirl[:, k] == "forward"
        for mask, style, name in ((fw, "-", "forward"), (~fw, "--", "backward")):
            f = np.where(mask, freq[:, k], np.nan)
            ax.plot(sp, f, style, color=f"C{k % 10}", lw=1.0)
    ax.plot(sp, sp, color="k", lw=1.0, label="1X (ω = Ω)")
    for c in critical:
        ax.axvline(c, color="0.4", lw=0.6, ls=":")
        ax.annotate(f"{c:.0f}", (c, c), textcoords="offset points", xytext=(4, -12), fontsize=7)
    ax.set_xlabel("Ω (rad/s)")
    ax.set_ylabel("natural frequency ω (rad/s)")
    ax.set_xlim(sp[0], sp[-1])
    if max_frequency is not None:
        ax.set_ylim(0, max_frequency)
    ax.legend(handles=[Line2D([], [], color="k", label="1X (ω = Ω)"),
                       Line2D([], [], color="0.3", ls="-", label="forward whirl"),
                       Line2D([], [], color="0.3", ls="--", label="backward whirl"),
                       Line2D([], [], color="0.4", ls=":", label="critical speed")],
              fontsize=7, loc="upper left", frameon=False)


# ------------------------------------------------------------------------- figures
def bifurcation_figure(result, *, branch: int | None = None, i1: int = 0, i2: int = 0,
                       title: str | None = None, marker_size: float = 1.0,
                       xlim: tuple[float, float] | None = None,
                       ylim: Mapping[str, tuple[float, float]] | None = None,
                       bands: Sequence[tuple[float, float]] = (),
                       side_text: Sequence[str] = (), side_chars: int = 78) -> Figure:
    """Fig. 7 style: Poincaré y of both discs against Ω; one column per branch
    (run-up / coast-down) unless ``branch`` picks one. ``result``: SweepResult.

    The paper's layout (``reproduce``): ``xlim`` (rad/s) and ``ylim`` (per disc, m)
    fix the axes ranges; ``bands`` (lo, hi) speed intervals are shaded alternately
    and numbered 1, 2, ... at the top of every panel; ``side_text`` paragraphs are
    wrapped to ``side_chars`` characters in a text column right of the panels (the
    description of the numbered bands).
    """
    branches = range(result.shape[0]) if branch is None else [branch]
    discs = result.discs
    nb = len(branches)
    fig = new_figure(5.5 * nb + 1.0 + (5.2 if side_text else 0.0), 6.5)
    if side_text:
        gs = fig.add_gridspec(len(discs), nb + 1, width_ratios=[5.5] * nb + [5.2])
        axes = np.array([[fig.add_subplot(gs[r, c]) for c in range(nb)]
                         for r in range(len(discs))])
        for r in range(1, len(discs)):
            for c in range(nb):
                axes[r, c].sharex(axes[0, c])
        side = fig.add_subplot(gs[:, nb])
        side.set_axis_off()
        side.text(0.0, 1.0, "\n".join(textwrap.fill(p, side_chars, subsequent_indent="   ")
                                      for p in side_text),
                  transform=side.transAxes, va="top", ha="left", fontsize=6.8,
                  linespacing=1.25)
    else:
        axes = fig.subplots(len(discs), nb, squeeze=False, sharex=True)
    clear = {}
    for cp in result.case_params(i1, i2)["contact"]["convex_points"]:
        clear.setdefault(cp["disc"], cp["clearance"])
    for c, b in enumerate(branches):
        for r, disc in enumerate(discs):
            ax = axes[r, c]
            plot_bifurcation(ax, result.speeds, result.data["poincare_y"][b, i1, i2, :, r],
                             result.data["label"][b, i1, i2, :, r], marker_size=marker_size,
                             legend=(c == 0 and r == 0), clearance=clear.get(disc))
            ax.set_title(f"{'(a)' if r == 0 else '(b)'} {disc} disc — {result.branches[b]}",
                         fontsize=9)
            if xlim is not None:
                ax.set_xlim(*xlim)
            if ylim is not None and disc in ylim:
                ax.set_ylim(ylim[disc][0] * UM, ylim[disc][1] * UM)
            _number_bands(ax, bands)
            if r < len(discs) - 1:
                ax.set_xlabel("")
    if title:
        fig.suptitle(title, fontsize=10)
    return fig


def _number_bands(ax, bands: Sequence[tuple[float, float]]) -> None:
    """Shade speed bands alternately and number them 1, 2, ... at the panel's top."""
    from matplotlib.transforms import blended_transform_factory
    trans = blended_transform_factory(ax.transData, ax.transAxes)
    for k, (lo, hi) in enumerate(bands):
        if k % 2 == 0:
            ax.axvspan(lo, hi, color="0.92", zorder=0, lw=0)
        ax.text(0.5 * (lo + hi), 0.985, str(k + 1), transform=trans, ha="center", va="top",
                fontsize=6.5, color="0.25")


def _tail(res, revolutions: float) -> slice:
    n = int(round(revolutions * 2 * np.pi / res.speed * res.sample_rate))
    return slice(max(0, len(res.block.t) - n), None)


def response_figure(runs: Sequence, disc: str, *, title: str | None = None,
                    waveform_revolutions: float = 20, orbit_revolutions: float = 50,
                    max_order: float = 5.0) -> Figure:
    """Figs. 8–9: per speed (rows) waveform, whirl orbit, Poincaré map, spectrum in Hz
    and in orders, of one disc. ``runs``: SimulationResult per speed."""
    from rotor_rub_sim.core.simulator import PROBE_CHANNELS
    ix, iy = PROBE_CHANNELS.index(f"x_{disc}"), PROBE_CHANNELS.index(f"y_{disc}")
    fig = new_figure(15.0, 2.4 * len(runs) + 0.6, layout=None)
    axes = fig.subplots(len(runs), 5, squeeze=False)
    fig.subplots_adjust(left=0.05, right=0.99, bottom=0.6 / fig.get_figheight(),
                        top=1 - 0.85 / fig.get_figheight(), wspace=0.38, hspace=0.55)
    for r, res in enumerate(runs):
        b = res.block
        x, y = b.probes[:, ix], b.probes[:, iy]
        w = _tail(res, waveform_revolutions)
        plot_waveform(axes[r, 0], b.t[w], y[w])
        o = _tail(res, orbit_revolutions)
        plot_orbit(axes[r, 1], x[o], y[o])
        py, pyd = res.poincare(disc)
        span = 0.1 * max(float(np.ptp(y)), 1e-9)
        plot_poincare(axes[r, 2], py, pyd, min_span=(span, res.speed * span))
        spec = amplitude_spectrum(y, res.sample_rate, speed=res.speed).in_micrometres()
        plot_spectrum(axes[r, 3], spec, max_x=max_order * res.speed / (2 * np.pi))
        plot_spectrum(axes[r, 4], spec, orders=True, max_x=max_order)
        axes[r, 0].set_title(f"({chr(97 + r)}) Ω = {res.speed:g} rad/s: waveform", fontsize=9,
                             loc="left")
    for c, name in enumerate(("whirl orbit", "Poincaré map", "spectrum", "spectrum (orders)")):
        axes[0, c + 1].set_title(name, fontsize=9)
    if title:
        fig.suptitle(title, fontsize=10)
    return fig


def impact_force_figure(runs: Sequence, point: int, *, title: str | None = None,
                        revolutions: float = 20, ncols: int = 3) -> Figure:
    """Figs. 10–11: normal force at convex point ``point`` (0-based) over the last
    ``revolutions`` revolutions, one panel per speed."""
    n = len(runs)
    rows = int(np.ceil(n / ncols))
    fig = new_figure(4.0 * ncols, 2.5 * rows + 0.6, layout=None)
    axes = fig.subplots(rows, ncols, squeeze=False)
    fig.subplots_adjust(left=0.07, right=0.98, bottom=0.5 / fig.get_figheight(),
                        top=1 - 0.8 / fig.get_figheight(), wspace=0.3, hspace=0.5)
    for k, res in enumerate(runs):
        ax = axes[k // ncols, k % ncols]
        w = _tail(res, revolutions)
        plot_force(ax, res.block.t[w], res.block.normal[w, point])
        pk = max(0.0, float(res.block.normal[:, point].max())) if len(res.block.t) else 0.0
        ax.set_title(f"({chr(97 + k)}) Ω = {res.speed:g} rad/s, peak {pk:.0f} N", fontsize=9)
    for k in range(n, rows * ncols):
        axes[k // ncols, k % ncols].set_visible(False)
    if title:
        fig.suptitle(title, fontsize=10)
    return fig


def campbell_figure(model, speeds, *, n_modes: int = 6, n_critical: int = 3,
                    max_frequency: float | None = None) -> tuple[Figure, dict]:
    """Campbell diagram of a RotorModel over ``speeds`` (rad/s) with the 1X line and
    the forward critical speeds; returns (figure, {"campbell", "critical_speeds"})."""
    from rotor_rub_sim.core.modal import campbell, critical_speeds
    camp = campbell(model, speeds, n_modes)
    crit = [c for c in critical_speeds(model, n_critical, max_speed=float(np.max(speeds)))]
    fig = new_figure(7.0, 5.0)
    ax = fig.subplots()
    plot_campbell(ax, camp, crit, max_frequency=max_frequency)
    ax.set_title("Campbell diagram (no contact)", fontsize=10)
    return fig, {"campbell": camp, "critical_speeds": crit}
