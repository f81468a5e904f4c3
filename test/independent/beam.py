"""Finite-element rotor from first principles (Galerkin on the Hermite cubics).

Element matrices are integrals over the element of the cubic Hermite shape
functions N(s) (Friswell, Penny, Garvey & Lees, *Dynamics of Rotating Machines*,
2010, sec. 5.4, Euler-Bernoulli beam with rotary inertia):

    M_t = rho A  int N^T N dz,      M_r = rho I int N'^T N' dz,
    K   = E I    int N''^T N'' dz,  G   = rho I_p int N'^T N' dz,  I_p = 2 I,

evaluated here by 5-point Gauss-Legendre quadrature (exact for these degree <= 6
polynomials), not copied from a table. DOFs per node are (x, dx/dz, y, dy/dz),
rotation about +z from +x to +y.

Gyroscopic sign (from the angular momentum of a spinning section, H = I_p Omega n
with the spin axis n = (a, b, 1), a = dx/dz, b = dy/dz, tilt rate (-b', a', 0)):
    a-row:  I_d a'' + I_p Omega b' + I_p Omega_dot b = Q_a
    b-row:  I_d b'' - I_p Omega a' - I_p Omega_dot a = Q_b
so G[a, b] = +I_p, G[b, a] = -I_p and the speed change adds Omega_dot G to K.

Unbalance (mass m, eccentricity e, phase psi = theta + phi of the mass centre):
the inertia of the offset e (cos psi, sin psi) moved to the right-hand side,
    F_x = m e (psi'^2 cos psi + psi'' sin psi),
    F_y = m e (psi'^2 sin psi - psi'' cos psi).
"""
from __future__ import annotations

import numpy as np

DOF = 4                       # per node: x, dx/dz, y, dy/dz
_GAUSS_S, _GAUSS_W = np.polynomial.legendre.leggauss(5)


def hermite(s: float, l: float):
    """Shape functions N, dN/dz, d2N/dz2 at s = z / l in [0, 1] (w_A, w'_A, w_B, w'_B)."""
    N = np.array([1 - 3 * s**2 + 2 * s**3, l * (s - 2 * s**2 + s**3),
                  3 * s**2 - 2 * s**3, l * (-s**2 + s**3)])
    dN = np.array([-6 * s + 6 * s**2, l * (1 - 4 * s + 3 * s**2),
                   6 * s - 6 * s**2, l * (-2 * s + 3 * s**2)]) / l
    d2N = np.array([-6 + 12 * s, l * (-4 + 6 * s), 6 - 12 * s, l * (-2 + 6 * s)]) / l**2
    return N, dN, d2N


def element(l: float, E: float, rho: float, R: float, r: float):
    """(mass, gyroscopic, stiffness) 4x4 of one hollow circular element, one plane."""
    A = np.pi * (R**2 - r**2)
    I = np.pi * (R**4 - r**4) / 4.0
    M = np.zeros((4, 4))
    G = np.zeros((4, 4))
    K = np.zeros((4, 4))
    for sg, wg in zip(_GAUSS_S, _GAUSS_W):
        s = 0.5 * (sg + 1.0)
        w = 0.5 * wg * l          # dz = l ds, ds = d(sg) / 2
        N, dN, d2N = hermite(s, l)
        M += w * (rho * A * np.outer(N, N) + rho * I * np.outer(dN, dN))
        G += w * rho * 2.0 * I * np.outer(dN, dN)
        K += w * E * I * np.outer(d2N, d2N)
    return M, G, K


class Rotor:
    """Global M, K, C, G of the overhung dual-disc rotor from a parameter dict
    (the package's YAML schema, plain data), ``n`` elements per shaft segment."""

    def __init__(self, params: dict, n: int = 1):
        self.params = params
        sh = params["shaft"]
        lengths = [L / n for L in sh["segment_lengths"] for _ in range(n)]
        self.nodes = len(lengths) + 1
        nd = DOF * self.nodes
        self.ndof = nd
        M = np.zeros((nd, nd))
        K = np.zeros((nd, nd))
        C = np.zeros((nd, nd))
        G = np.zeros((nd, nd))
        for e, l in enumerate(lengths):
            me, ge, ke = element(l, sh["youngs_modulus"], sh["density"], sh["outer_radius"],
                                 sh["inner_radius"])
            xs = [DOF * e, DOF * e + 1, DOF * e + 4, DOF * e + 5]
            ys = [DOF * e + 2, DOF * e + 3, DOF * e + 6, DOF * e + 7]
            for a in range(4):
                for b in range(4):
                    M[xs[a], xs[b]] += me[a, b]
                    M[ys[a], ys[b]] += me[a, b]
                    K[xs[a], xs[b]] += ke[a, b]
                    K[ys[a], ys[b]] += ke[a, b]
                    # slopes: G couples the x-plane to the y-plane, skew
                    G[xs[a], ys[b]] += ge[a, b]
                    G[ys[a], xs[b]] -= ge[a, b]
        self.disc_node = {"compressor": 0, "turbine": self.nodes - 1}
        for name, node in self.disc_node.items():
            d = params["discs"][name]
            b = DOF * node
            M[b, b] += d["mass"]
            M[b + 2, b + 2] += d["mass"]
            M[b + 1, b + 1] += d["diametral_inertia"]
            M[b + 3, b + 3] += d["diametral_inertia"]
            G[b + 1, b + 3] += d["polar_inertia"]
            G[b + 3, b + 1] -= d["polar_inertia"]
        self.support_node = (n, 2 * n)
        for node, s in zip(self.support_node, params["supports"]):
            for w in (0, 2):
                K[DOF * node + w, DOF * node + w] += s["stiffness"]
                C[DOF * node + w, DOF * node + w] += s["damping"]
        self.M, self.K, self.C, self.G = M, K, C, G
        self.Minv = np.linalg.inv(M)

    def disc_dofs(self, name: str) -> tuple[int, int]:
        b = DOF * self.disc_node[name]
        return b, b + 2

    def unbalance(self, theta: float, speed: float, accel: float) -> np.ndarray:
        """Unbalance load vector at shaft angle theta, speed theta', acceleration theta''."""
        F = np.zeros(self.ndof)
        phases = {"compressor": 0.0, "turbine": self.params["unbalance_phase_difference"]}
        for name, phi in phases.items():
            d = self.params["discs"][name]
            me = d["mass"] * d["eccentricity"]
            psi = theta + phi
            ix, iy = self.disc_dofs(name)
            F[ix] += me * (speed**2 * np.cos(psi) + accel * np.sin(psi))
            F[iy] += me * (speed**2 * np.sin(psi) - accel * np.cos(psi))
        return F

    def steady_state(self, speed: float):
        """Complex amplitudes U of the constant-speed linear response u = Re(U e^{i Omega t}):
        the unbalance at theta = Omega t is Re(F e^{i Omega t}) Omega^2 with
        F_x = m e e^{i phi}, F_y = -i m e e^{i phi}."""
        F = np.zeros(self.ndof, complex)
        phases = {"compressor": 0.0, "turbine": self.params["unbalance_phase_difference"]}
        for name, phi in phases.items():
            d = self.params["discs"][name]
            ix, iy = self.disc_dofs(name)
            F[ix] += d["mass"] * d["eccentricity"] * np.exp(1j * phi)
            F[iy] += -1j * d["mass"] * d["eccentricity"] * np.exp(1j * phi)
        W = speed
        D = self.K - W**2 * self.M + 1j * W * (self.C + W * self.G)
        return np.linalg.solve(D, W**2 * F)
