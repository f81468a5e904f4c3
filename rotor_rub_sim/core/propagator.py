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
main step h and its fractions j h / 16^d used by event location (see build_tables).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .fe import RotorModel


@dataclass(frozen=True)
class Tables:
    """Propagation tables: entry 0 is the main step h, entry 1 + (d-1)*15 + (j-1) the
    sub-step of j units of h / 16^d (the kernel computes the index inline)."""

    Phi: np.ndarray    # (L, N, N)
    Gam0: np.ndarray   # (L, N, m)
    Gam1: np.ndarray   # (L, N, m)
    Gd: np.ndarray     # (L, N, m) Gam0 - Gam1, the kernel's free-response input term
    h: float
    speed: float
    accel: float
    GdT: np.ndarray = None   # (L, m, N) Gd with each input column contiguous (the kernel's)
    G1T: np.ndarray = None   # (L, m, N) the same of Gam1 (an input's term: one axpy)


def augmented_system(model: RotorModel, speed: float, accel: float, input_dofs,
                     input_loads=None) -> tuple:
    """(A, B) of the augmented first-order system at (speed, accel).

    ``input_dofs``: global DOF index of each contact-force input column;
    ``input_loads`` (ndof, q), optional: load patterns of further input columns after
    them (the faults' shaft-angle-dependent forces).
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
    A[n:2 * n, :n] = -Minv @ (model.stiffness_at(speed) + accel * model.G)
    A[n:2 * n, n:2 * n] = -Minv @ (model.C + speed * model.G)
    A[ic, is_] = -speed
    A[is_, ic] = speed
    load = np.zeros((n, 2))  # unbalance load per unit (c, s)
    for name, (me, phi) in model.unbalances().items():
        ix, iy = model.disc_dofs(name)
        cp, sp = np.cos(phi), np.sin(phi)
        load[ix] += me * np.array([speed**2 * cp + accel * sp, -speed**2 * sp + accel * cp])
        load[iy] += me * np.array([speed**2 * sp - accel * cp, speed**2 * cp + accel * sp])
    A[n:2 * n, ic:] = Minv @ load
    q = 0 if input_loads is None else input_loads.shape[1]
    B = np.zeros((N, len(input_dofs) + q))
    for j, dof in enumerate(input_dofs):
        B[n:2 * n, j] = Minv[:, dof]
    for j in range(q):
        B[n:2 * n, len(input_dofs) + j] = Minv @ input_loads[:, j]
    return A, B


RADIX_BITS = 4  # sub-step sizes are j * 16^-d of the main step: <= 3 sub-steps reach any unit


def _compose(first, second, a: float, b: float):
    """Tables of an interval of length a followed by one of length b (first-order hold
    across the whole interval): Phi = Phi_b Phi_a, Gam0 = Phi_b Gam0_a + Gam0_b,
    Gam1 = (a Phi_b Gam1_a + a Gam0_b + b Gam1_b) / (a + b)."""
    Pa, G0a, G1a = first
    Pb, G0b, G1b = second
    return (Pb @ Pa, Pb @ G0a + G0b, (a * (Pb @ G1a) + a * G0b + b * G1b) / (a + b))


def build_tables(model: RotorModel, speed: float, accel: float, h: float,
                 levels: int, input_dofs, input_loads=None) -> Tables:
    """Tables for the main step h and the sub-steps j h / 16^d (d = 1..levels/4, j = 1..15).

    Index 0 is the main step; 1 + (d-1)*15 + (j-1) is j units of 16^-d h. The finest unit h / 2^levels comes from one Van Loan
    exponential; every other size by exact composition of intervals (``_compose``).
    """
    if levels % RADIX_BITS or levels <= 0:
        raise ValueError(f"levels = {levels}: must be a positive multiple of {RADIX_BITS}")
    from scipy.linalg import expm   # here: scipy's import (~0.1 s) only where dense tables are built

    A, B = augmented_system(model, speed, accel, input_dofs, input_loads)
    N, m = B.shape
    digits = levels // RADIX_BITS
    tau = h / 2**levels
    Z = np.zeros((N + 2 * m, N + 2 * m))
    Z[:N, :N] = A * tau
    Z[:N, N:N + m] = B * tau
    Z[N:N + m, N + m:] = np.eye(m)
    E = expm(Z)
    L = 1 + 15 * digits
    Phi = np.empty((L, N, N))
    Gam0 = np.empty((L, N, m))
    Gam1 = np.empty((L, N, m))
    base = (E[:N, :N], E[:N, N:N + m], E[:N, N + m:])
    base_len = tau
    for d in range(digits, 0, -1):
        cur = base
        for j in range(1, 16):
            if j > 1:
                cur = _compose(cur, base, (j - 1) * base_len, base_len)
            Phi[1 + (d - 1) * 15 + j - 1], Gam0[1 + (d - 1) * 15 + j - 1], \
                Gam1[1 + (d - 1) * 15 + j - 1] = cur
        base = _compose(cur, base, 15 * base_len, base_len)
        base_len *= 16
    Phi[0], Gam0[0], Gam1[0] = base
    Gd = Gam0 - Gam1
    return Tables(Phi, Gam0, Gam1, Gd, h, speed, accel,
                  np.ascontiguousarray(Gd.transpose(0, 2, 1)),
                  np.ascontiguousarray(Gam1.transpose(0, 2, 1)))
