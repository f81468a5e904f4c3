"""Fluid-induced instability (oil whirl / whip): a forward sub-synchronous whirl line at
0.35-0.52X that is not the exact 1/2X of a period-2 motion, above ``subsync_threshold``
of 1X, forward at least twice its backward; or, nearly circular (forward at least
``CIRCULAR`` times its backward: the whirl of a destabilised forward mode, where a
rub's one-sided contact excites both directions), above ``ONSET_FRACTION`` of that
threshold (the whirl at its onset, still growing: evaluation on the rig, a whirl
just past its onset stayed under 0.05 of 1X for the whole record).

A self-excited whirl is one mode of the rotor going unstable: it whirls at one
frequency at every station, with the amplitudes of the mode shape. So a disc whose own
line is too small against its 1X (a station near a node of the mode, or a larger
unbalance response there) is in the same instability when another disc's line
qualifies and its own line is at the same order (within ``MODE_ORDER_BINS`` frequency
bins of the window) and forward at least twice its backward (:func:`mode_line`;
evaluation on the rig, tuning rotors: the whirl crossed the threshold at one disc
evaluations before the other, whose line at the same frequency was 0.17-0.6 of the
first's); confidence capped at ``MODE_CONFIDENCE``.

A qualifying whirl whose forward amplitude grows by more than ``GROWTH_LIMIT`` from the
first to the second half of the window (:func:`growing`) is a transient: the window's
means and harmonic ratios are not those of a steady motion (the static-compliance
relation K mean(u) = mean(f) and the 2X/1X ratios presume one), so the rub rule takes no
symptom from such a window (evaluation on the rig, tuning rotors: with the record long
enough for the persistence filter, a whirl growing 2.75 times per half window with open
clearances gave a centre shift, 2X and a one-sided dwell at once, and a rub verdict).
A rub limits the whirl (in the whirl-driven rubs there the line was gone, or too small to
qualify as a whirl, and every one still read rub on the tuning rotors)."""
from __future__ import annotations

from .common import Finding, strength

CIRCULAR = 10.0
ONSET_FRACTION = 0.4
#: the same mode: the two discs' lines within this many bins (1 / revolutions, in orders)
MODE_ORDER_BINS = 0.5
MODE_CONFIDENCE = 0.7
#: a whirl growing by more than this from the first to the second half of the window
GROWTH_LIMIT = 1.1


def assess(cfg, d, res) -> Finding | None:
    line = whirl_line(cfg, d)
    if line is None:
        return mode_line(cfg, d, res)
    f1 = d.whirl["1X"][0]
    ratio = line["forward"] / f1
    ev = [f"forward sub-synchronous whirl at {line['order']:.3f}X, {line['forward']:.3g} um "
          f"({ratio:.2g} of 1X; backward {line['backward']:.3g} um)"]
    return Finding("fluid-induced instability",
                   strength(ratio, ONSET_FRACTION * cfg.subsync_threshold), ev)


def whirl_line(cfg, d) -> dict | None:
    """The disc's sub-synchronous line if it qualifies as a forward fluid whirl."""
    line = d.subsync
    if not line or not d.whirl:
        return None
    f1 = d.whirl["1X"][0]
    fwd, bwd = line["forward"], line["backward"]
    if not f1 > 0:
        return None
    if fwd >= 2 * bwd and fwd > cfg.subsync_threshold * f1:
        return line
    if fwd >= CIRCULAR * bwd and fwd > ONSET_FRACTION * cfg.subsync_threshold * f1:
        return line
    return None


def mode_line(cfg, d, res) -> Finding | None:
    """The third route of the module docstring: this disc's forward line at the order of
    another disc's qualifying whirl (one unstable mode, seen at every station)."""
    own = d.subsync
    if not own or not own["forward"] >= 2 * own["backward"] or not own["forward"] > 0:
        return None
    tol = MODE_ORDER_BINS / max(res.revolutions, 1)
    for other in res.discs.values():
        if other is d or not all(c.ok for c in other.probes.values()):
            continue
        line = whirl_line(cfg, other)
        if line is None or abs(line["order"] - own["order"]) > tol:
            continue
        f1 = other.whirl["1X"][0]
        ev = [f"forward sub-synchronous whirl at {own['order']:.3f}X, {own['forward']:.3g} um "
              f"(backward {own['backward']:.3g} um): the mode whirling at {other.disc} "
              f"({line['forward'] / f1:.2g} of its 1X)"]
        conf = strength(line["forward"] / f1, ONSET_FRACTION * cfg.subsync_threshold)
        return Finding("fluid-induced instability", min(MODE_CONFIDENCE, conf), ev)
    return None


def growing(cfg, d) -> float | None:
    """The growth (second-half / first-half forward amplitude) of the disc's qualifying
    whirl line when above ``GROWTH_LIMIT``, else None."""
    line = whirl_line(cfg, d)
    g = line.get("growth") if line else None
    return g if g is not None and g > GROWTH_LIMIT else None
