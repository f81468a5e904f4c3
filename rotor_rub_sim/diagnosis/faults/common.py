"""What a fault-class rule returns, and the confidence scale they share."""
from __future__ import annotations

import math
from dataclasses import dataclass, field


@dataclass
class Finding:
    """One fault class found at one disc: ``cls`` (a name of ``CLASS_NAMES``), confidence
    in 0.5..1 and the evidence in words, strongest first."""

    cls: str
    confidence: float
    evidence: list = field(default_factory=list)
    location_certain: bool = True


def strength(value: float, threshold: float) -> float:
    """0.5 at the threshold, 1 one decade above (log scale)."""
    if not (value > 0 and threshold > 0):
        return 0.5
    return float(min(1.0, max(0.5, 0.5 + 0.5 * math.log10(value / threshold))))


def finite(*values) -> bool:
    return all(v is not None and math.isfinite(v) for v in values)


def position_change(d) -> tuple[float, float]:
    """Orbit centre (x, y) in µm from its reference: the baseline's centre of this speed
    band when there is one, else the probe zero (the static position)."""
    ref = d.baseline.get("mean_um", (0.0, 0.0)) if d.baseline else (0.0, 0.0)
    return (d.orbit.get("mean_x_um", math.nan) - ref[0],
            d.orbit.get("mean_y_um", math.nan) - ref[1])


def preloaded(cfg, d) -> tuple[bool, float, float]:
    """(moved?, distance µm, fraction of the 1X orbit): the orbit centre away from its
    reference by more than ``preload_threshold`` of the 1X semi-major axis, significant
    against the noise of a window mean."""
    dx, dy = position_change(d)
    size1 = sum(d.whirl["1X"]) if d.whirl else math.nan
    dist = math.hypot(dx, dy)
    frac = dist / size1 if size1 > 0 else math.nan
    return (finite(frac) and frac > cfg.preload_threshold and dist > d.centre_noise_um,
            dist, frac)


def forward_2x(cfg, d) -> bool:
    """A 2X that is large (above ``forward_2x_threshold`` of 1X) and forward-dominant
    (less than ``reverse_fraction`` of the 2X/3X whirl backward): the harmonic of a
    rotating stiffness asymmetry or a coupling, not of one-sided impacts."""
    return (finite(d.ratio_2x, d.reverse_fraction) and d.ratio_2x > cfg.forward_2x_threshold
            and d.reverse_fraction < cfg.reverse_fraction)


def line_2x(cfg, d) -> bool:
    """The 2X/3X whirl is a line, not a rotation: its backward share between
    ``reverse_fraction`` and 1 - ``reverse_fraction`` (a line is half forward, half
    backward). A coupling's reaction turns with the shaft: the rig's coupling force
    (docs/faults.md, after Xia et al.) has a purely backward 2X (its 2X force vector
    turns at -2X), a textbook coupling's 2X is forward; either way the 2X whirl rotates.
    A force of fixed direction twice a turn (a crack breathing under the shaft's
    weight, a contact pushing along the convex point's line) whirls as a line."""
    rf = d.reverse_fraction
    return finite(rf) and cfg.reverse_fraction <= rf <= 1.0 - cfg.reverse_fraction


def other_disc_unseen(d, res) -> bool:
    """A probe of another disc than ``d`` is faulty: a rub there, unseen, could lift this
    disc and add a 2X (the small-preload and moved-line routes stand back then)."""
    return any(not c.ok for o in res.discs.values() if o is not d for c in o.probes.values())


def no_contact_push(dx: float, dy: float) -> bool:
    """A centre move no contact makes: sideways of the convex point's direction by more
    than ``rub.LATERAL_LIMIT`` of the vertical move, or towards the point (+y)."""
    from .rub import LATERAL_LIMIT
    return abs(dx) > LATERAL_LIMIT * abs(dy) or dy > 0
