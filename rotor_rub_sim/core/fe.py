"""Finite-element model of the overhung dual-disc rotor (paper section 2.2-2.3).

Layout along z (origin at the compressor disc, node 0)::

    compressor disc --- shaft --- support 1 --- shaft --- support 2 --- shaft --- turbine disc
        node 0         (n el.)     node n       (n el.)     node 2n     (n el.)     node 3n

with ``n = elements_per_segment`` (the paper's mesh is n = 1: 4 nodes, 16 DOF).
DOFs per node are ordered ``[x, theta_y, y, theta_x]`` as in the paper, where the
rotations are the slopes ``theta_y = dx/dz`` and ``theta_x = dy/dz`` so that both
bending planes use the same element matrices (Eqs. 5-7). Rotation is about +z,
from +x towards +y. With these slope coordinates the gyroscopic terms are
``+Jp*Omega*d(theta_x)/dt`` in the theta_y row and ``-Jp*Omega*d(theta_y)/dt`` in the
theta_x row (forward whirl stiffens), and an angular acceleration adds
``Omega_dot * G @ u`` (K_st = G).

Equation of motion (Eq. 12):  M u'' + (C + Omega G) u' + (K + Omega_dot G) u = Q.
All matrices in SI units (kg, kg m^2, N/m, N s/m).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .params import DISC_NAMES, ParamError

DOF_PER_NODE = 4
X, THETA_Y, Y, THETA_X = range(4)


def shaft_element(length: float, E: float, rho: float, R: float, r: float):
    """Planar 4x4 matrices of one Euler-Bernoulli shaft element, DOFs (w_A, w'_A, w_B, w'_B).

    Returns ``(mass, gyro_pattern, stiffness)``: the consistent translational plus
    rotary-inertia mass (Eq. 5), the gyroscopic coupling pattern (Eq. 6, the same
    pattern as the rotary inertia times m_b (R^2 + r^2) / (60 l)), and the bending
    stiffness (Eq. 7). m_b = rho pi (R^2 - r^2) (Eq. 8), I = pi (R^4 - r^4) / 4.
    """
    l = length
    m_b = rho * np.pi * (R**2 - r**2)
    inertia = np.pi * (R**4 - r**4) / 4.0
    trans = m_b * l / 420.0 * np.array([
        [156, 22 * l, 54, -13 * l],
        [22 * l, 4 * l**2, 13 * l, -3 * l**2],
        [54, 13 * l, 156, -22 * l],
        [-13 * l, -3 * l**2, -22 * l, 4 * l**2]])
    pattern = np.array([
        [36, 3 * l, -36, 3 * l],
        [3 * l, 4 * l**2, -3 * l, -l**2],
        [-36, -3 * l, 36, -3 * l],
        [3 * l, -l**2, -3 * l, 4 * l**2]], dtype=float)
    rot = m_b * (R**2 + r**2) / (120.0 * l) * pattern
    gyro = m_b * (R**2 + r**2) / (60.0 * l) * pattern
    stiff = E * inertia / l**3 * np.array([
        [12, 6 * l, -12, 6 * l],
        [6 * l, 4 * l**2, -6 * l, 2 * l**2],
        [-12, -6 * l, 12, -6 * l],
        [6 * l, 2 * l**2, -6 * l, 4 * l**2]])
    return trans + rot, gyro, stiff


def check_mesh(params: dict, elements_per_segment: int) -> None:
    """ParamError if a fault names a shaft element this mesh does not have."""
    n_el = 3 * elements_per_segment
    for group in ("misalignment", "crack"):
        g = params.get("faults", {}).get(group)
        if g and g["element"] >= n_el:
            raise ParamError(f"faults.{group}.element", g["element"],
                             f"must be < {n_el} (shaft elements of this mesh)")


@dataclass(frozen=True)
class RotorModel:
    """Assembled global matrices of the rotor; build with :meth:`from_params`.

    Attributes: ``M, K, C, G`` (ndof x ndof), ``node_z`` (m), ``disc_node``,
    ``support_node`` (node indices), ``params`` (the validated parameter dict).
    """

    M: np.ndarray
    K: np.ndarray
    C: np.ndarray
    G: np.ndarray
    node_z: np.ndarray
    disc_node: dict
    support_node: tuple
    elements_per_segment: int
    params: dict
    element_lengths: np.ndarray = None
    cross_coupling: np.ndarray = None   # pattern P: K(speed) = K + k_xy(speed) P (or None)

    @classmethod
    def from_params(cls, params: dict, elements_per_segment: int = 1) -> "RotorModel":
        if not isinstance(elements_per_segment, int) or elements_per_segment < 1:
            raise ValueError(f"elements_per_segment = {elements_per_segment!r}: must be an integer >= 1")
        n = elements_per_segment
        shaft = params["shaft"]
        lengths = np.repeat(np.asarray(shaft["segment_lengths"], float) / n, n)
        nodes = len(lengths) + 1
        ndof = DOF_PER_NODE * nodes
        M = np.zeros((ndof, ndof))
        K = np.zeros_like(M)
        C = np.zeros_like(M)
        G = np.zeros_like(M)
        for e, l in enumerate(lengths):
            me, ge, ke = shaft_element(l, shaft["youngs_modulus"], shaft["density"],
                                       shaft["outer_radius"], shaft["inner_radius"])
            base = DOF_PER_NODE * e
            xplane = [base + X, base + THETA_Y, base + 4 + X, base + 4 + THETA_Y]
            yplane = [base + Y, base + THETA_X, base + 4 + Y, base + 4 + THETA_X]
            for idx in (xplane, yplane):
                M[np.ix_(idx, idx)] += me
                K[np.ix_(idx, idx)] += ke
            G[np.ix_(xplane, yplane)] += ge
            G[np.ix_(yplane, xplane)] -= ge
        disc_node = {"compressor": 0, "turbine": nodes - 1}
        for name in DISC_NAMES:
            d = params["discs"][name]
            b = DOF_PER_NODE * disc_node[name]
            M[b + X, b + X] += d["mass"]
            M[b + Y, b + Y] += d["mass"]
            M[b + THETA_Y, b + THETA_Y] += d["diametral_inertia"]
            M[b + THETA_X, b + THETA_X] += d["diametral_inertia"]
            G[b + THETA_Y, b + THETA_X] += d["polar_inertia"]
            G[b + THETA_X, b + THETA_Y] -= d["polar_inertia"]
        support_node = (n, 2 * n)
        for node, s in zip(support_node, params["supports"]):
            b = DOF_PER_NODE * node
            for dof in (X, Y):
                K[b + dof, b + dof] += s["stiffness"]
                C[b + dof, b + dof] += s["damping"]
        node_z = np.concatenate([[0.0], np.cumsum(lengths)])
        check_mesh(params, n)
        faults = params.get("faults", {})
        pattern = None
        xc = faults.get("cross_coupling")
        if xc and xc["enabled"]:
            node = dict([("compressor", 0), ("support1", n), ("support2", 2 * n),
                         ("turbine", nodes - 1)])[xc["station"]]
            pattern = np.zeros_like(K)
            b = DOF_PER_NODE * node
            pattern[b + X, b + Y] = 1.0    # F_x = -k_xy y, F_y = +k_xy x: drives forward whirl
            pattern[b + Y, b + X] = -1.0
        return cls(M, K, C, G, node_z, disc_node, support_node, n, params, lengths, pattern)

    def stiffness_at(self, speed: float) -> np.ndarray:
        """K at running speed ``speed``: K itself unless a cross coupling acts, then
        K + (k_xy + c_xy speed) P with P the skew pattern at its station."""
        if self.cross_coupling is None:
            return self.K
        xc = self.params["faults"]["cross_coupling"]
        return self.K + (xc["stiffness"] + xc["speed_coefficient"] * speed) * self.cross_coupling

    def element_dofs(self, element: int) -> tuple[list[int], list[int]]:
        """Global DOFs (w_A, w'_A, w_B, w'_B) of a shaft element in the x and y planes."""
        b = DOF_PER_NODE * element
        return ([b + X, b + THETA_Y, b + 4 + X, b + 4 + THETA_Y],
                [b + Y, b + THETA_X, b + 4 + Y, b + 4 + THETA_X])

    @property
    def ndof(self) -> int:
        return self.M.shape[0]

    def dof(self, node: int, which: int) -> int:
        """Global index of DOF ``which`` (X, THETA_Y, Y, THETA_X) at ``node``."""
        return DOF_PER_NODE * node + which

    def disc_dofs(self, disc: str) -> tuple[int, int]:
        """(x, y) DOF indices of a disc centre."""
        node = self.disc_node[disc]
        return self.dof(node, X), self.dof(node, Y)

    def disc_y_compliance(self) -> np.ndarray:
        """Static compliance between the discs' y DOFs (m/N), [[c_cc, c_ct], [c_tc, c_tt]]:
        y_i = sum_j c_ij F_j for static forces F_j along y at disc j (compressor, turbine).
        For a periodic steady state K mean(u) = mean(f), so the discs' mean y through the
        inverse of this gives the mean contact forces (the diagnosis uses it)."""
        dofs = [self.disc_dofs(name)[1] for name in ("compressor", "turbine")]
        return np.linalg.solve(self.K, np.eye(self.ndof)[:, dofs])[dofs, :]

    @property
    def probe_nodes(self) -> list[tuple[str, int]]:
        """Probe stations in contract order: compressor, support1, support2, turbine."""
        return [("compressor", self.disc_node["compressor"]), ("support1", self.support_node[0]),
                ("support2", self.support_node[1]), ("turbine", self.disc_node["turbine"])]

    @property
    def probe_dofs(self) -> np.ndarray:
        """DOF indices of the probe channels [x_c, y_c, x_s1, y_s1, x_s2, y_s2, x_t, y_t]."""
        return np.array([self.dof(node, w) for _, node in self.probe_nodes for w in (X, Y)])

    def unbalance_loads(self) -> np.ndarray:
        """Complex unbalance load per unit Omega^2: F(t) = Re(F e^{i Omega t}) * Omega^2.

        Disc d carries m_d e_d [cos(theta + phi_d), sin(theta + phi_d)] Omega^2 with
        phi_compressor = 0 and phi_turbine = xi.
        """
        F = np.zeros(self.ndof, complex)
        for name, (me, phase) in self.unbalances().items():
            ix, iy = self.disc_dofs(name)
            F[ix] += me * np.exp(1j * phase)
            F[iy] += -1j * me * np.exp(1j * phase)
        return F

    def unbalance_phases(self) -> dict[str, float]:
        return {name: phase for name, (_, phase) in self.unbalances().items()}

    def unbalances(self) -> dict[str, tuple[float, float]]:
        """(mass x eccentricity kg m, phase rad) of each disc's unbalance; an enabled
        ``faults.unbalance_step`` (the simulator enables it from its onset) replaces its
        disc's eccentricity and phase."""
        out = {}
        for name, phase in (("compressor", 0.0),
                            ("turbine", float(self.params["unbalance_phase_difference"]))):
            d = self.params["discs"][name]
            out[name] = (d["mass"] * d["eccentricity"], phase)
        step = self.params.get("faults", {}).get("unbalance_step")
        if step and step["enabled"]:
            d = self.params["discs"][step["disc"]]
            out[step["disc"]] = (d["mass"] * step["eccentricity"], float(step["phase"]))
        return out

    def state_matrix(self, speed: float, accel: float = 0.0) -> np.ndarray:
        """First-order system matrix A for z = [u, u'] at running speed ``speed`` (rad/s)."""
        n = self.ndof
        Minv = np.linalg.inv(self.M)
        A = np.zeros((2 * n, 2 * n))
        A[:n, n:] = np.eye(n)
        A[n:, :n] = -Minv @ (self.stiffness_at(speed) + accel * self.G)
        A[n:, n:] = -Minv @ (self.C + speed * self.G)
        return A


def disc_positions(model: RotorModel) -> dict[str, float]:
    """Axial positions (m) of the discs of a RotorModel (the orbit messages' z)."""
    return {name: float(model.node_z[node]) for name, node in model.disc_node.items()}
