"""The paper's Eq. 1 as printed: the displacement y itself (not y - clearance) raised to 1.5.

F_N = H(y - delta_0) k_h y^1.5 [1 + 3 (1 - c_e^2) y_dot / (4 y_dot^-)], >= 0.
The force jumps to k_h delta_0^1.5 at first touch; kept as a named option so the
two forms can be compared.
"""
import math

from ..jit import njit



@njit(cache=True, fastmath=False)
def normal_force(delta, delta_dot, y, v_impact, k_h, c_e, k_lin):
    if delta <= 0.0:
        return 0.0
    f = k_h * y * math.sqrt(y) * (1.0 + 3.0 * (1.0 - c_e * c_e) * delta_dot / (4.0 * v_impact))
    return f if f > 0.0 else 0.0
