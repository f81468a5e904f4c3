"""The faults' shaft-angle-dependent forces as input columns of the integrator.

Misalignment and crack forces depend on the shaft angle (and, for the crack, on the
state), so they cannot go into the exact linear propagation. They enter like the
contact forces: input columns after the contacts' (load pattern B), evaluated by the
kernel at each sub-step end (first-order hold, implicit for the crack). This module
builds the columns and the arrays the kernel reads (docs/faults.md):

  flt_int  (4,) int64: [misalignment columns (0 or 2), crack on (0/1),
                        crack model (0 mayes, 1 gasch), first fault column]
  mis_par  (misalignment.PARAM_LEN,): see misalignment.kernel_parameters
  crk_rows (2, 4) int64: z rows (displacements) of the cracked element, x and y plane
  crk_par  (12,): [k_o - k_ce, k_o - k_cn, q_s x, q_s y, v (x plane, 4), v (y plane, 4)]
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import crack, misalignment


@dataclass(frozen=True)
class FaultInputs:
    loads: np.ndarray | None   # (ndof, q) load patterns of the fault columns, None: none
    flt_int: np.ndarray
    mis_par: np.ndarray
    crk_rows: np.ndarray
    crk_par: np.ndarray

    @property
    def columns(self) -> int:
        return 0 if self.loads is None else self.loads.shape[1]

    def forces(self, z: np.ndarray) -> np.ndarray:
        """The fault inputs at state z (explicit; the kernel's start-of-step values)."""
        c, s = z[-2], z[-1]
        theta = np.arctan2(s, c)
        out = []
        if self.flt_int[0]:
            out += list(_mis_from_par(self.mis_par, c, s))
        if self.flt_int[1]:
            model = "gasch" if self.flt_int[2] else "mayes"
            dx, dy = crack.plane_drops(model, self.crk_par[0], self.crk_par[1], theta)
            qx = self.crk_par[4:8] @ z[self.crk_rows[0]] + self.crk_par[2]
            qy = self.crk_par[8:12] @ z[self.crk_rows[1]] + self.crk_par[3]
            out += [float(dx) * qx, float(dy) * qy]
        return np.array(out)


def _mis_from_par(p, c, s):
    """The kernel's evaluation of the misalignment force (same arithmetic)."""
    fx = fy = 0.0
    for i in range(3):
        al, be, sg, c4, s4 = p[7 + 5 * i:12 + 5 * i]
        sn = s * c4 + c * s4      # sin(theta + 4 a_i)
        cs = c * c4 - s * s4      # cos(theta + 4 a_i)
        if p[0]:
            r = np.sqrt(p[2] + p[3] * (al * c + be * s)) - p[4]
            fx += p[5] * sg * r * sn
            fy += p[5] * sg * r * cs
        if p[1]:
            fa = abs(p[6] * sn)
            fx -= fa * cs
            fy -= fa * sn
    return fx, fy


def static_sag(model) -> np.ndarray:
    """Static deflection (m, rad) of the uncracked rotor under its weight."""
    return np.linalg.solve(model.K, crack.gravity_load(model.M))


def coupling_pair_loads(model, element: int) -> np.ndarray:
    """(ndof, 2) load columns of a coupling's force pair across shaft element ``element``
    (x, then y): +F on the element's left node, -F on its right node, the form of the
    misalignment's reaction (docs/faults.md); the diagnosis takes the rotor's response to
    it (``core.frequency.coupling_receptance``)."""
    xs, ys = model.element_dofs(element)
    cols = np.zeros((model.ndof, 2))
    for j, (a, b) in enumerate(((xs[0], xs[2]), (ys[0], ys[2]))):
        cols[a, j], cols[b, j] = 1.0, -1.0
    return cols


def crack_loads(model, element: int) -> np.ndarray:
    """(ndof, 2) load columns of a breathing crack in shaft element ``element`` (x, then
    y): its tip vector v = (-1, -L, 1, 0) on the element's (w_A, w'_A, w_B, w'_B), the
    one shape every harmonic of the crack's force takes in each plane (the force is
    delta_p(theta) v^T (u + u_s) times it, docs/faults.md); the diagnosis takes the
    rotor's response to it (``core.frequency.crack_receptance``)."""
    v = crack.tip_vector(float(model.element_lengths[element]))
    cols = np.zeros((model.ndof, 2))
    for j, dofs in enumerate(model.element_dofs(element)):
        cols[dofs, j] = v
    return cols


def fault_inputs(model, first_column: int) -> FaultInputs:
    """Input columns of the enabled misalignment and crack of ``model.params``."""
    faults = model.params.get("faults", {})
    shaft = model.params["shaft"]
    ndof = model.ndof
    cols = []
    flt_int = np.array([0, 0, 0, first_column], np.int64)
    mis_par = np.zeros(misalignment.PARAM_LEN)
    crk_rows = np.zeros((2, 4), np.int64)
    crk_par = np.zeros(12)
    mis = faults.get("misalignment")
    if mis and mis["enabled"]:
        cols.extend(coupling_pair_loads(model, mis["element"]).T)
        flt_int[0] = 2
        mis_par = misalignment.kernel_parameters(mis, shaft["outer_radius"])
    ck = faults.get("crack")
    if ck and ck["enabled"]:
        e = ck["element"]
        L = float(model.element_lengths[e])
        R, r = shaft["outer_radius"], shaft["inner_radius"]
        inertia = np.pi * (R**4 - r**4) / 4.0
        _, drop_e, drop_n = crack.stiffness_drops(L, shaft["youngs_modulus"], inertia, R,
                                                  ck["depth_ratio"], ck["poisson_ratio"])
        v = crack.tip_vector(L)
        sag = static_sag(model)
        cols.extend(crack_loads(model, e).T)
        for p, dofs in enumerate(model.element_dofs(e)):
            crk_rows[p] = dofs
            crk_par[4 + 4 * p:8 + 4 * p] = v
            crk_par[2 + p] = v @ sag[dofs]
        crk_par[0], crk_par[1] = drop_e, drop_n
        flt_int[1] = 1
        flt_int[2] = 1 if ck["model"] == "gasch" else 0
    loads = np.array(cols).T if cols else None
    return FaultInputs(loads, flt_int, mis_par, crk_rows, crk_par)
