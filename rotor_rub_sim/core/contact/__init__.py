"""Contact laws for the disc / convex-point impact, one small module each.

Every law module exposes a numba-compiled ``normal_force(delta, delta_dot, y,
v_impact, k_h, c_e, k_lin)`` returning the normal force magnitude F_N >= 0 (N),
which pushes the disc towards -y; ``delta = y - clearance`` is the penetration
(m, > 0 in contact), ``delta_dot`` its rate (m/s), ``y`` the disc displacement (m),
``v_impact`` the impact velocity of the current episode (m/s, already floored),
``k_h`` the Hertz stiffness (N/m^1.5), ``c_e`` the restitution coefficient and
``k_lin`` the stiffness of the piecewise-linear law (N/m).
A new law is a new module plus one line in ``LAWS``.
"""
from __future__ import annotations

from . import flores, hunt_crossley, lankarani_nikravesh, lankarani_nikravesh_printed, piecewise_linear
from .hertz import hertz_stiffness

LAWS = {
    "lankarani_nikravesh": lankarani_nikravesh,
    "lankarani_nikravesh_printed": lankarani_nikravesh_printed,
    "hunt_crossley": hunt_crossley,
    "flores": flores,
    "piecewise_linear": piecewise_linear,
}


def law_id(name: str) -> int:
    """The compiled kernel's id of contact law ``name``."""
    from .dispatch import LAW_IDS
    get_law(name)
    return LAW_IDS.index(name)


def get_law(name: str):
    """The module of contact law ``name`` (see ``LAWS``)."""
    try:
        return LAWS[name]
    except KeyError:
        raise ValueError(f"contact.law = {name!r}: must be one of {tuple(LAWS)}") from None


__all__ = ["LAWS", "get_law", "law_id", "hertz_stiffness"]
