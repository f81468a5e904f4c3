"""Piecewise-linear spring of the older rub literature: F_N = k_lin delta for delta > 0.

Elastic (no dissipation): c_e and the Hertz stiffness are not used.
"""
from ..jit import njit



@njit(cache=True, fastmath=False)
def normal_force(delta, delta_dot, y, v_impact, k_h, c_e, k_lin):
    if delta <= 0.0:
        return 0.0
    return k_lin * delta
