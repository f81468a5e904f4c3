"""Hertz contact stiffness of two coated curved bodies (paper Eq. 2)."""
from __future__ import annotations

import math


def hertz_stiffness(E1: float, nu1: float, E2: float, nu2: float, R1: float, R2: float) -> float:
    """k_h = 4 / (3 ((1-nu1^2)/E1 + (1-nu2^2)/E2)) * sqrt(R1 R2 / (R1 + R2)), in N/m^1.5.

    >>> round(hertz_stiffness(7e10, 0.3, 7e10, 0.3, 0.125, 1.27e-4) / 1e8, 3)
    5.776
    """
    e_star = 1.0 / ((1 - nu1**2) / E1 + (1 - nu2**2) / E2)
    return 4.0 / 3.0 * e_star * math.sqrt(R1 * R2 / (R1 + R2))
