"""Lankarani-Nikravesh hysteresis damping, written with the penetration (default law).

F_N = k_h delta^1.5 [1 + 3 (1 - c_e^2) delta_dot / (4 v_impact)], clamped at >= 0
(no pull on separation). Continuous at first touch (F_N = 0 at delta = 0).
"""
import math

from ..jit import njit



@njit(cache=True, fastmath=False)
def normal_force(delta, delta_dot, y, v_impact, k_h, c_e, k_lin):
    if delta <= 0.0:
        return 0.0
    f = k_h * delta * math.sqrt(delta) * (1.0 + 3.0 * (1.0 - c_e * c_e) * delta_dot / (4.0 * v_impact))
    return f if f > 0.0 else 0.0
