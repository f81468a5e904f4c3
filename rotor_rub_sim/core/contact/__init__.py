"""Contact laws for the disc / convex-point impact, one small module each.

Every law module exposes a numba-compiled ``normal_force(delta, delta_dot, y,
v_impact, k_h, c_e, k_lin)`` returning the normal force magnitude F_N >= 0 (N),
which pushes the disc towards -y; ``delta = y - clearance`` is the penetration
(m, > 0 in contact), ``delta_dot`` its rate (m/s), ``y`` the disc displacement (m),
``v_impact`` the impact velocity of the current episode (m/s, already floored),
``k_h`` the Hertz stiffness (N/m^1.5), ``c_e`` the restitution coefficient and
``k_lin`` the stiffness of the piecewise-linear law (N/m).
A new law is a new module plus one line in ``registry.LAWS``.
"""
from __future__ import annotations

import importlib

from .hertz import hertz_stiffness
from .registry import LAWS, NAMES, law_id


def get_law(name: str):
    """The module of contact law ``name`` (see ``registry.LAWS``)."""
    law_id(name)   # ValueError naming the allowed laws
    return importlib.import_module(f"{__name__}.{name}")


__all__ = ["LAWS", "NAMES", "get_law", "law_id", "hertz_stiffness"]
