"""Point masses against rigid walls: a system whose contact motion has a closed form,
written as the kernel's inputs (``rotor_rub_sim.core.kernel.run_segment``'s table and
array layout, its docstring) with no package code.

Mass j moves in the plane (x_j, y_j) on springs (kx_j, ky_j) with no damping; its
convex point touches a wall at y = clearance_j. The shaft angle theta only turns
(cos, sin states, no unbalance), so it times the Poincare sections and nothing else.
State z = (x_0, y_0, x_1, y_1, .., x'_0, y'_0, .., cos theta, sin theta). Inputs
f = (friction x, -normal y) per point, each a force on its own mass.

The exponential-integrator tables come from Van Loan's block exponential (SciPy's
``expm``) for an input linear over the step, f(s) = f0 + (f1 - f0) s / tau:
``z(tau) = Phi z0 + Gd f0 + G1 f1``.

Closed forms used by the tests (piecewise-linear wall, F_N = k_lin delta, free mass):
a mass reaching the wall at speed v stays in contact pi / w, w = sqrt(k_lin / m),
penetrates v / w sin(w s), leaves at -v; with the slip x' - Omega R < -v_reg all
along, friction mu F_N pushes it along +x: x'(s) = mu v (1 - cos w s).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.linalg import expm

RADIX_BITS = 4   # sub-steps j h / 16^d, j = 1..15, d = 1..levels / 4


def step_sizes(h: float, levels: int) -> np.ndarray:
    """Table entry sizes: the main step h, then j h / 16^d at index 1 + (d-1) 15 + (j-1)."""
    out = [h]
    for d in range(1, levels // RADIX_BITS + 1):
        out += [j * h / 16.0**d for j in range(1, 16)]
    return np.array(out)


def etd2(A: np.ndarray, B: np.ndarray, tau: float):
    """(Phi, Gd, G1) of z' = A z + B f(s) over tau, f linear from f0 to f1 (Van Loan)."""
    N, m = B.shape
    M = np.zeros((N + 2 * m, N + 2 * m))
    M[:N, :N] = A
    M[:N, N:N + m] = B
    M[N:N + m, N + m:] = np.eye(m) / tau
    E = expm(M * tau)
    return E[:N, :N], E[:N, N:N + m] - E[:N, N + m:], E[:N, N + m:]


@dataclass
class Masses:
    """P masses (kg), springs (N/m), walls (m), disc radii (m) for the friction slip."""

    mass: tuple
    kx: tuple
    ky: tuple
    clearance: tuple
    radius: tuple
    speed: float           # shaft speed Omega (rad/s), constant
    h: float = 1e-5
    levels: int = 8
    k_lin: float = 1e6
    mu: float = 0.0
    v_floor: float = 1e-4
    v_reg: float = 1e-6
    enabled: tuple | None = None

    @property
    def P(self) -> int:
        return len(self.mass)

    @property
    def ndof(self) -> int:
        return 2 * self.P

    def matrices(self):
        """(A, B) of the first-order system, shaft angle included."""
        n, P = self.ndof, self.P
        N = 2 * n + 2
        A = np.zeros((N, N))
        B = np.zeros((N, 2 * P))
        A[:n, n:2 * n] = np.eye(n)
        for j in range(P):
            ix, iy = 2 * j, 2 * j + 1
            A[n + ix, ix] = -self.kx[j] / self.mass[j]
            A[n + iy, iy] = -self.ky[j] / self.mass[j]
            B[n + ix, 2 * j] = 1.0 / self.mass[j]
            B[n + iy, 2 * j + 1] = 1.0 / self.mass[j]
        A[N - 2, N - 1] = -self.speed       # cos' = -Omega sin
        A[N - 1, N - 2] = self.speed        # sin' = Omega cos
        return A, B

    def kernel_inputs(self):
        """The dense-table arguments of run_segment as a dict (names as its parameters)."""
        n, P = self.ndof, self.P
        N, m = 2 * n + 2, 2 * P
        A, B = self.matrices()
        # outputs: y, y' of each point, x' of each point, cos, sin
        rows = [r for j in range(P) for r in (2 * j + 1, n + 2 * j + 1)]
        rows += [n + 2 * j for j in range(P)] + [N - 2, N - 1]
        Cout = np.eye(N)[rows]
        Dout = np.zeros((len(rows), m))
        sizes = step_sizes(self.h, self.levels)
        Phi = np.empty((len(sizes), N, N))
        GdT = np.empty((len(sizes), m, N))
        G1T = np.empty((len(sizes), m, N))
        CG1 = np.empty((len(sizes), len(rows), m))
        for i, tau in enumerate(sizes):
            Ph, Gd, G1 = etd2(A, B, tau)
            Phi[i], GdT[i], G1T[i], CG1[i] = Ph, Gd.T, G1.T, Cout @ G1 + Dout
        enabled = self.enabled or (1,) * P
        pt_int = np.array([[enabled[j], 2 * j, 2 * j + 1, 2 * P + j] for j in range(P)],
                          np.int64)
        pt_real = np.array([[self.clearance[j], 0.0, self.radius[j]] for j in range(P)])
        glob = np.array([1.0, self.mu, self.k_lin, self.v_floor, self.v_reg])
        return dict(Phi=Phi, GdT=GdT, G1T=G1T, Cout=Cout, Dout=Dout, CG1=CG1,
                    pt_int=pt_int, pt_real=pt_real, glob=glob,
                    Crec=np.eye(N)[:2 * n].copy(), Drec=np.zeros((2 * n, m)),
                    rec_inv=np.arange(2 * n, dtype=np.int64), Tz=np.eye(N),
                    Rz=np.zeros((N, m)))
