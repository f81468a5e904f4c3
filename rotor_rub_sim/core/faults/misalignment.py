"""Misalignment at a flexible coupling: the reaction force of a three-arm (hexangular)
flexible coupling whose halves are offset and/or tilted (docs/faults.md).

The form is ROSS 2.3's ``MisalignmentFlex`` (after Xia et al. 2019, whose sources are
Al-Hussain & Redmond and Xu & Marangoni): the force depends on the shaft angle theta
only, F_x(theta), F_y(theta), and acts +F on the element's left node and -F on its right
node (an internal force pair across the coupling element). Parallel part, coupling
radius R, offsets (d_x, d_y), radial stiffness k_r, phi = atan2(d_x, d_y) + theta:

    r_i(theta) = sqrt(R^2 + d^2 + 2 R d g_i(phi + a_i)) - R,  d = |(d_x, d_y)|
    F_x = k_r sum_i s_i r_i sin(theta + 4 a_i),  F_y = k_r sum_i s_i r_i cos(theta + 4 a_i)

with arms a = (0, pi/6, pi/3), g = (sin, cos, -sin), s = (+1, +1, -1). Angular part,
tilt alpha, bending stiffness k_b, A = k_b R sqrt(2 - 2 cos alpha) sin alpha:

    F_x = -sum_i |A sin(theta + 4 a_i)| cos(theta + 4 a_i)
    F_y = -sum_i |A sin(theta + 4 a_i)| sin(theta + 4 a_i)

Combined is the sum. Every term is a function of (cos theta, sin theta): the kernel
evaluates it from the exact shaft-angle states without a trigonometric call.
"""
from __future__ import annotations

import math

import numpy as np

ARMS = (0.0, math.pi / 6, math.pi / 3)
PARAM_LEN = 7 + 5 * len(ARMS)


def kernel_parameters(g: dict, radius: float) -> np.ndarray:
    """Flat array the kernel reads: [parallel on, angular on, R^2 + d^2, 2 R d, R, k_r, A,
    then per arm (alpha_i, beta_i, s_i, cos 4a_i, sin 4a_i)] with
    g_i(phi + a_i) = alpha_i cos(theta) + beta_i sin(theta)."""
    dx, dy = float(g["offset_x"]), float(g["offset_y"])
    d = math.hypot(dx, dy)
    phi0 = math.atan2(dx, dy)
    alpha = float(g["angle"])
    kind = g["type"]
    out = [1.0 if kind in ("parallel", "combined") else 0.0,
           1.0 if kind in ("angular", "combined") else 0.0,
           radius**2 + d**2, 2 * radius * d, radius, float(g["radial_stiffness"]),
           float(g["bending_stiffness"]) * radius * math.sqrt(2 - 2 * math.cos(alpha))
           * math.sin(alpha)]
    for a, (fn, sign) in zip(ARMS, ((0, 1.0), (1, 1.0), (2, -1.0))):
        c0 = phi0 + a   # g_i(theta + c0) expanded in cos theta, sin theta
        if fn == 0:     # sin(theta + c0)
            al, be = math.sin(c0), math.cos(c0)
        elif fn == 1:   # cos(theta + c0)
            al, be = math.cos(c0), -math.sin(c0)
        else:           # -sin(theta + c0)
            al, be = -math.sin(c0), -math.cos(c0)
        out += [al, be, sign, math.cos(4 * a), math.sin(4 * a)]
    return np.array(out)


def misalignment_force(g: dict, radius: float, theta) -> np.ndarray:
    """(F_x, F_y) (N), shape (2, len(theta)), straight from the formulas above with
    trigonometric calls (the reference the kernel's form is tested against)."""
    th = np.atleast_1d(np.asarray(theta, float))
    dx, dy = float(g["offset_x"]), float(g["offset_y"])
    d = math.hypot(dx, dy)
    phi = math.atan2(dx, dy) + th
    fx = np.zeros_like(th)
    fy = np.zeros_like(th)
    if g["type"] in ("parallel", "combined"):
        fns = (np.sin, np.cos, lambda x: -np.sin(x))
        for a, fn, s in zip(ARMS, fns, (1.0, 1.0, -1.0)):
            r = np.sqrt(radius**2 + d**2 + 2 * radius * d * fn(phi + a)) - radius
            fx += g["radial_stiffness"] * s * r * np.sin(th + 4 * a)
            fy += g["radial_stiffness"] * s * r * np.cos(th + 4 * a)
    if g["type"] in ("angular", "combined"):
        alpha = float(g["angle"])
        amp = g["bending_stiffness"] * radius * math.sqrt(2 - 2 * math.cos(alpha)) * math.sin(alpha)
        for a in ARMS:
            fa = np.abs(amp * np.sin(th + 4 * a))
            fx += fa * np.cos(th + math.pi + 4 * a)
            fy += fa * np.sin(th + math.pi + 4 * a)
    return np.array([fx, fy])
