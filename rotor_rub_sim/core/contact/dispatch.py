"""Compiled dispatch from a law id (index in ``LAW_IDS``) to the law's ``normal_force``.

Why an id and not a function argument: numba cannot cache a kernel that takes a
jitted function as an argument (the dispatcher type differs in every process), and
recompiling the hot loop costs ~3 s per process. The branch on a constant id is
free next to the law itself. A new law: its module, then one line here and one in
``LAW_IDS``.
"""
from numba import njit

from ..jit_cache import CACHE

from . import flores, hunt_crossley, lankarani_nikravesh, lankarani_nikravesh_printed, piecewise_linear

LAW_IDS = ("lankarani_nikravesh", "lankarani_nikravesh_printed", "hunt_crossley", "flores",
           "piecewise_linear")

_ln = lankarani_nikravesh.normal_force
_lnp = lankarani_nikravesh_printed.normal_force
_hc = hunt_crossley.normal_force
_fl = flores.normal_force
_pl = piecewise_linear.normal_force


@njit(cache=CACHE)
def normal_force(law_id, delta, delta_dot, y, v_impact, k_h, c_e, k_lin):
    if law_id == 0:
        return _ln(delta, delta_dot, y, v_impact, k_h, c_e, k_lin)
    if law_id == 1:
        return _lnp(delta, delta_dot, y, v_impact, k_h, c_e, k_lin)
    if law_id == 2:
        return _hc(delta, delta_dot, y, v_impact, k_h, c_e, k_lin)
    if law_id == 3:
        return _fl(delta, delta_dot, y, v_impact, k_h, c_e, k_lin)
    return _pl(delta, delta_dot, y, v_impact, k_h, c_e, k_lin)
