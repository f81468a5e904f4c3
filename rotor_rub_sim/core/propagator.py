"""Exact propagation tables of the linear part of the rotor equations.

The first-order state is ``z = [u, u', cos(theta), sin(theta)]``: the two shaft-angle
states make the unbalance load a *linear* function of z, so for a constant speed
(or a constant angular acceleration held over a segment) the whole linear part,
unbalance included, is propagated exactly by ``Phi = expm(A h)``. Stiff FE modes
(tens of kHz) cost nothing and cannot destabilise the step: the step size is set
by the contact physics and the output rate, not by the highest mode.

The contact forces f (2 per convex point: [friction along x, normal along y] on
its disc) enter through an input matrix B, held first-order (linear in time) over
a step (exponential time differencing, ETD2):

    z(t+h) = Phi z(t) + Gam0 f(t) + Gam1 (f(t+h) - f(t))

with Gam0 = int_0^h e^{A(h-s)} B ds and Gam1 = int_0^h e^{A(h-s)} B s/h ds,
obtained from one block matrix exponential (Van Loan). Tables are built for the
main step h and its binary fractions h/2^k (k = 1..levels) used by event location.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.linalg import expm

from .fe import RotorModel


@dataclass(frozen=True)
class Tables:
    """Propagation tables: level k advances by ``h / 2**k``."""

    Phi: np.ndarray    # (L, N, N)
    Gam0: np.ndarray   # (L, N, m)
    Gam1: np.ndarray   # (L, N, m)
    Gd: np.ndarray     # (L, N, m) Gam0 - Gam1, the kernel's free-response input term
    h: float
    speed: float
    accel: float


def augmented_system(model: RotorModel, speed: float, accel: float, input_dofs) -> tuple:
    """(A, B) of the augmented first-order system at (speed, accel).

    ``input_dofs``: global DOF index of each contact-force input column.
    Unbalance load of disc d with phase phi (c = cos theta, s = sin theta):
      F_x = m e [W^2 (c cos phi - s sin phi) + W' (s cos phi + c sin phi)]
      F_y = m e [W^2 (s cos phi + c sin phi) - W' (c cos phi - s sin phi)]
    """
    n = model.ndof
    N = 2 * n + 2
    ic, is_ = 2 * n, 2 * n + 1
    Minv = np.linalg.inv(model.M)
    A = np.zeros((N, N))
    A[:n, n:2 * n] = np.eye(n)
    A[n:2 * n, :n] = -Minv @ (model.K + accel * model.G)
    A[n:2 * n, n:2 * n] = -Minv @ (model.C + speed * model.G)
    A[ic, is_] = -speed
    A[is_, ic] = speed
    load = np.zeros((n, 2))  # unbalance load per unit (c, s)
    for name, phi in model.unbalance_phases().items():
        d = model.params["discs"][name]
        me = d["mass"] * d["eccentricity"]
        ix, iy = model.disc_dofs(name)
        cp, sp = np.cos(phi), np.sin(phi)
        load[ix] += me * np.array([speed**2 * cp + accel * sp, -speed**2 * sp + accel * cp])
        load[iy] += me * np.array([speed**2 * sp - accel * cp, speed**2 * cp + accel * sp])
    A[n:2 * n, ic:] = Minv @ load
    B = np.zeros((N, len(input_dofs)))
    for j, dof in enumerate(input_dofs):
        B[n:2 * n, j] = Minv[:, dof]
    return A, B


def build_tables(model: RotorModel, speed: float, accel: float, h: float,
                 levels: int, input_dofs) -> Tables:
    """Tables for steps h, h/2, ..., h/2**levels.

    The finest level comes from one Van Loan exponential; coarser levels by exact
    doubling: Phi(2t) = Phi(t)^2, Gam0(2t) = Phi Gam0 + Gam0,
    Gam1(2t) = (Phi Gam1 + Gam0 + Gam1) / 2.
    """
    A, B = augmented_system(model, speed, accel, input_dofs)
    N, m = B.shape
    tau = h / 2**levels
    Z = np.zeros((N + 2 * m, N + 2 * m))
    Z[:N, :N] = A * tau
    Z[:N, N:N + m] = B * tau
    Z[N:N + m, N + m:] = np.eye(m)
    E = expm(Z)
    Phi = np.empty((levels + 1, N, N))
    Gam0 = np.empty((levels + 1, N, m))
    Gam1 = np.empty((levels + 1, N, m))
    P, G0, G1 = E[:N, :N], E[:N, N:N + m], E[:N, N + m:]
    for k in range(levels, -1, -1):
        Phi[k], Gam0[k], Gam1[k] = P, G0, G1
        P, G0, G1 = P @ P, P @ G0 + G0, 0.5 * (P @ G1 + G0 + G1)
    return Tables(Phi, Gam0, Gam1, Gam0 - Gam1, h, speed, accel)
