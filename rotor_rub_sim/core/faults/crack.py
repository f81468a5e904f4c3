"""Breathing transverse crack in one shaft element (docs/faults.md).

Linear-fracture-mechanics crack as in ROSS 2.3's ``Crack`` (Gasch and Mayes models;
compliance coefficients of Papadopoulos & Dimarogonas): the crack adds local
compliance to the rotations at the element's right end. Seen as a cantilever from its
left node, the element's tip-deflection stiffness is k_o uncracked and k_e, k_n with
the crack fully open (bending along the crack front and across it). In the frame
turning with the shaft the stiffness breathes between them with the shaft angle theta:

    k_o - k_e(theta) = (k_o - k_ce) g(theta),   k_o - k_n(theta) = (k_o - k_cn) g(theta)
    Mayes (cosine):  g = (1 - cos theta) / 2
    Gasch (switch):  g = 1/2 - (2/pi) sum_{i<18} (-1)^i cos((2i+1) theta) / (2i+1)

(the square wave "closed for cos theta > 0, open otherwise" by the same 18-term series
as ROSS, so the force stays smooth for the integrator). Turned to the fixed frame, the
x and y planes keep only their direct terms (as in ROSS):

    delta_x = g (c^2 (k_o - k_ce) + s^2 (k_o - k_cn)),  delta_y = g (s^2 (k_o - k_ce) + c^2 (k_o - k_cn))

and the cracked element's stiffness is K_e - delta_p v v^T per plane, v = (-1, -L, 1, 0)
on (w_A, w'_A, w_B, w'_B): the tip deflection of node B relative to node A's tangent.
The simulator applies the loss as an input force f_p = delta_p(theta) v^T (u + u_s) v,
where u_s is the static sag under the rotor's weight (the crack breathes on the sag).
"""
from __future__ import annotations

import math
from functools import lru_cache

import numpy as np

from ..params import data_path

GASCH_TERMS = 18
GRAVITY = 9.8065   # m/s^2, along -y (as ROSS's gravitational_force)


@lru_cache(maxsize=1)
def _table() -> np.ndarray:
    return np.loadtxt(data_path("crack_compliance.csv"), delimiter=",", comments="#",
                      skiprows=4)


def compliance_coefficients(depth_ratio: float, E: float, nu: float, R: float):
    """(c44, c45, c55) (1/(N m)) of a crack of depth ``depth_ratio`` x diameter in a shaft
    of radius R (linear interpolation of the table in alpha = 2 depth_ratio; ROSS takes
    the first tabulated alpha at or above it, which agrees at the tabulated depths)."""
    tab = _table()
    alpha = 2.0 * depth_ratio
    scale = (1 - nu**2) / (E * R**3)
    return tuple(float(np.interp(alpha, tab[:, 0], tab[:, k])) * scale for k in (1, 2, 3))


def stiffness_drops(length: float, E: float, inertia: float, R: float, depth_ratio: float,
                    nu: float) -> tuple[float, float, float]:
    """(k_o, k_o - k_ce, k_o - k_cn) (N/m): the tip-deflection stiffness of the element and
    its two drops with the crack fully open (Euler-Bernoulli: no shear term)."""
    L = length
    co1, co2, co3 = L**3 / 3, L**2 / 2, L
    Co = np.array([[co1, 0, 0, co2], [0, co1, -co2, 0], [0, -co2, co3, 0],
                   [co2, 0, 0, co3]]) / (E * inertia)
    c44, c45, c55 = compliance_coefficients(depth_ratio, E, nu, R)
    Cc = Co.copy()
    Cc[2, 2] += c55
    Cc[2, 3] += c45
    Cc[3, 2] += c45
    Cc[3, 3] += c44
    Ko = np.linalg.inv(Co)
    Kc = np.linalg.inv(Cc)
    return float(Ko[0, 0]), float(Ko[0, 0] - Kc[0, 0]), float(Ko[0, 0] - Kc[1, 1])


def tip_vector(length: float) -> np.ndarray:
    """v = (-1, -L, 1, 0) on (w_A, w'_A, w_B, w'_B)."""
    return np.array([-1.0, -length, 1.0, 0.0])


def breathing(model: str, theta) -> np.ndarray:
    """g(theta) in [0, 1] (0 closed, 1 open)."""
    th = np.asarray(theta, float)
    if model == "mayes":
        return 0.5 * (1 - np.cos(th))
    s = sum((-1) ** i * np.cos((2 * i + 1) * th) / (2 * i + 1) for i in range(GASCH_TERMS))
    return 0.5 - 2 / math.pi * s


def plane_drops(model: str, drop_e: float, drop_n: float, theta):
    """(delta_x, delta_y) (N/m) at shaft angle theta."""
    th = np.asarray(theta, float)
    g = breathing(model, th)
    c2, s2 = np.cos(th) ** 2, np.sin(th) ** 2
    return g * (c2 * drop_e + s2 * drop_n), g * (s2 * drop_e + c2 * drop_n)


def gravity_load(M: np.ndarray) -> np.ndarray:
    """The rotor's weight on the DOFs: M times -g on every node's y (consistent load)."""
    a = np.zeros(M.shape[0])
    a[2::4] = -GRAVITY
    return M @ a
