"""The one list of contact laws: name, numba id, the parameters each reads, docs.

Pure data (no numba import), so ``core.params`` can take the allowed names from it
cheaply. A law's numba id is its position here; its code is the module of the same
name in this folder, exposing a numba-compiled ``normal_force(delta, delta_dot, y,
v_impact, k_h, c_e, k_lin)`` (the contract in ``contact/__init__.py``).

Adding a law: write ``core/contact/<name>.py`` and add one line to :data:`LAWS`.
Params (allowed ``contact.law`` values), the compiled dispatch, ``docs`` and the
all-laws test read this table.
"""
from __future__ import annotations

from dataclasses import dataclass

#: what every force law shares: the penetration's Hertz stiffness comes from these
HERTZ = ("contact.coating.youngs_modulus", "contact.coating.poisson_ratio",
         "discs.*.radius", "contact.convex_points.*.curvature_radius")


@dataclass(frozen=True)
class Law:
    """One contact law: ``name`` (the ``contact.law`` value and the module name),
    the model parameters its force reads beyond the clearance, a one-line doc."""

    name: str
    parameters: tuple[str, ...]
    doc: str


LAWS: tuple[Law, ...] = (
    Law("lankarani_nikravesh", HERTZ + ("contact.restitution", "contact.impact_velocity_floor"),
        "Lankarani-Nikravesh hysteresis damping on the penetration (default)"),
    Law("lankarani_nikravesh_printed",
        HERTZ + ("contact.restitution", "contact.impact_velocity_floor"),
        "the paper's Eq. 1 as printed (displacement, not penetration, to the power 1.5)"),
    Law("hunt_crossley", HERTZ + ("contact.restitution", "contact.impact_velocity_floor"),
        "Hunt-Crossley damping"),
    Law("flores", HERTZ + ("contact.restitution", "contact.impact_velocity_floor"),
        "Flores et al. (2011) damping, for low restitution"),
    Law("piecewise_linear", ("contact.linear_stiffness",),
        "linear spring k_lin delta, elastic (the older rub literature)"),
)

#: the allowed ``contact.law`` values, in numba-id order
NAMES: tuple[str, ...] = tuple(law.name for law in LAWS)


def law_id(name: str) -> int:
    """The compiled kernel's id of contact law ``name`` (its position in LAWS)."""
    try:
        return NAMES.index(name)
    except ValueError:
        raise ValueError(f"contact.law = {name!r}: must be one of {NAMES}") from None
