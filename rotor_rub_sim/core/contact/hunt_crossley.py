"""Hunt-Crossley: F_N = k_h delta^1.5 [1 + 3 (1 - c_e) delta_dot / (2 v_impact)], >= 0."""
import math

from ..jit import njit



@njit(cache=True, fastmath=False)
def normal_force(delta, delta_dot, y, v_impact, k_h, c_e, k_lin):
    if delta <= 0.0:
        return 0.0
    f = k_h * delta * math.sqrt(delta) * (1.0 + 1.5 * (1.0 - c_e) * delta_dot / v_impact)
    return f if f > 0.0 else 0.0
