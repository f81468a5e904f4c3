"""Reference path: the same equations through SciPy's ``solve_ivp`` (Radau) with
contact events. Slow and tight; used by the tests and the accuracy benchmark to
measure the error of the fast exponential integrator.

Constant speed only (theta = Omega t). Faults enabled in ``params`` act from t = 0
(their onset_time is ignored): cross coupling and an unbalance step through the
model's K and unbalance, misalignment and crack as forces written here in their
direct form (trigonometric calls; the crack as the full element stiffness matrix
built as ROSS does), independent of the kernel's evaluation. Each contact onset / separation is a
terminal event: the integration restarts there with the new contact mode, and the
impact velocity of the episode is the y-velocity at the located onset.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.integrate import solve_ivp

from . import frequency
from .contact import get_law, hertz_stiffness
from .faults import crack as crack_model
from .faults.inputs import static_sag
from .faults.misalignment import misalignment_force
from .fe import RotorModel
from .params import validate


@dataclass
class ReferenceResult:
    t: np.ndarray            # sample times (s)
    u: np.ndarray            # (n, ndof) displacements
    v: np.ndarray            # (n, ndof) velocities
    normal: np.ndarray       # (n, P) normal force (N)
    friction: np.ndarray     # (n, P)
    poincare_t: np.ndarray
    poincare_u: np.ndarray   # (k, ndof)
    poincare_v: np.ndarray
    onsets: list             # (time, point, impact velocity)
    model: RotorModel
    nfev: int


class _Rhs:
    def __init__(self, params: dict, speed: float, elements_per_segment: int):
        self.p = params
        self.model = m = RotorModel.from_params(params, elements_per_segment)
        self.speed = speed
        self.n = n = m.ndof
        self.A = m.state_matrix(speed)
        self.Minv = np.linalg.inv(m.M)
        self.F = m.unbalance_loads() * speed**2
        c = params["contact"]
        coat = c["coating"]
        self.law = get_law(c["law"]).normal_force
        self.points = []
        for cp in c["convex_points"]:
            ix, iy = m.disc_dofs(cp["disc"])
            R1 = params["discs"][cp["disc"]]["radius"]
            kh = hertz_stiffness(coat["youngs_modulus"], coat["poisson_ratio"],
                                 coat["youngs_modulus"], coat["poisson_ratio"], R1,
                                 cp["curvature_radius"])
            self.points.append(dict(ix=ix, iy=iy, clear=cp["clearance"], kh=kh, R=R1,
                                    enabled=cp["enabled"]))
        self.ce, self.mu = c["restitution"], c["friction"]
        self.klin, self.vfloor = c["linear_stiffness"], c["impact_velocity_floor"]
        self.vreg = c["friction_regularisation"]
        self.mode = [False] * len(self.points)
        self.vimp = [self.vfloor] * len(self.points)
        self._init_faults(params)

    def _init_faults(self, params: dict) -> None:
        faults = params["faults"]
        m = self.model
        shaft = params["shaft"]
        self.mis = faults["misalignment"] if faults["misalignment"]["enabled"] else None
        if self.mis:
            self.mis_dofs = [d for pl in m.element_dofs(self.mis["element"]) for d in pl]
        ck = faults["crack"]
        self.crack = ck if ck["enabled"] else None
        if self.crack:
            e = ck["element"]
            L = float(m.element_lengths[e])
            R, r = shaft["outer_radius"], shaft["inner_radius"]
            inertia = np.pi * (R**4 - r**4) / 4.0
            ko, de, dn = crack_model.stiffness_drops(L, shaft["youngs_modulus"], inertia, R,
                                                     ck["depth_ratio"], ck["poisson_ratio"])
            E_I = shaft["youngs_modulus"] * inertia
            # uncracked cantilever stiffness of (tip deflection, tip slope) and the map
            # to (w_A, w'_A, w_B, w'_B), as ROSS's _compute_crack_stiffness_gasch_mayes
            self.ck_Ko = np.linalg.inv(np.array([[L**3 / 3, L**2 / 2], [L**2 / 2, L]]) / E_I)
            self.ck_T = np.array([[-1, 0], [-L, -1], [1, 0], [0, 1]], float)
            self.ck_kc = (ko - de, ko - dn)
            self.ck_dofs = m.element_dofs(e)
            self.ck_sag = static_sag(m)

    def fault_load(self, t, y):
        """Misalignment and crack forces on the DOFs at time t, state y."""
        n = self.n
        load = np.zeros(n)
        th = self.speed * t
        if self.mis:
            fx, fy = misalignment_force(self.mis, self.p["shaft"]["outer_radius"], th)[:, 0]
            xs, ys = self.model.element_dofs(self.mis["element"])
            load[xs[0]] += fx
            load[xs[2]] -= fx
            load[ys[0]] += fy
            load[ys[2]] -= fy
        if self.crack:
            u = y[:n] + self.ck_sag
            for dofs, dK in zip(self.ck_dofs, self._crack_loss(t)):
                load[dofs] += dK @ u[dofs]
        return load

    def _crack_loss(self, t):
        """K_intact - K_cracked of the element's x and y planes at time t (4x4 each)."""
        th = self.speed * t
        ko = self.ck_Ko[0, 0]
        g = float(crack_model.breathing(self.crack["model"], th))
        ke = ko - (ko - self.ck_kc[0]) * g
        kn = ko - (ko - self.ck_kc[1]) * g
        c, s = np.cos(th), np.sin(th)
        Tm = np.array([[c, s], [-s, c]])
        Krot = Tm.T @ np.diag([ke, kn]) @ Tm    # rotating frame -> fixed frame
        K_intact = self.ck_T @ self.ck_Ko @ self.ck_T.T
        out = []
        for plane in (0, 1):
            k = self.ck_Ko.copy()
            k[0, 0] = Krot[plane, plane]
            out.append(K_intact - self.ck_T @ k @ self.ck_T.T)
        return out

    def forces(self, y):
        """(normal, friction) per point and the load vector on the DOFs."""
        n = self.n
        load = np.zeros(n)
        fn_all, ft_all = [], []
        for j, pt in enumerate(self.points):
            fn = ft = 0.0
            if pt["enabled"] and self.mode[j]:
                yy, yd, xd = y[pt["iy"]], y[n + pt["iy"]], y[n + pt["ix"]]
                fn = self.law(yy - pt["clear"], yd, yy, self.vimp[j], pt["kh"], self.ce, self.klin)
                vs = xd - self.speed * pt["R"]
                sgn = vs / self.vreg if abs(vs) < self.vreg else np.sign(vs)
                ft = -self.mu * fn * sgn
                load[pt["iy"]] -= fn
                load[pt["ix"]] += ft
            fn_all.append(fn)
            ft_all.append(ft)
        return np.array(fn_all), np.array(ft_all), load

    def __call__(self, t, y):
        n = self.n
        dy = self.A @ y
        unb = np.real(self.F * np.exp(1j * self.speed * t))
        _, _, load = self.forces(y)
        if self.mis or self.crack:
            load = load + self.fault_load(t, y)
        dy[n:] += self.Minv @ (unb + load)
        return dy

    def jac(self, t, y):
        """Linear part plus a finite-difference contact stiffness / damping."""
        J = self.A.copy()
        n = self.n
        if self.crack:   # the crack's stiffness loss at this angle (linear in u)
            for dofs, dK in zip(self.ck_dofs, self._crack_loss(t)):
                J[n:, dofs] += self.Minv[:, dofs] @ dK
        for j, pt in enumerate(self.points):
            if not (pt["enabled"] and self.mode[j]):
                continue
            for col in (pt["iy"], n + pt["iy"]):
                eps = 1e-9 if col < n else 1e-7
                yp = y.copy()
                yp[col] += eps
                _, _, lp = self.forces(yp)
                _, _, l0 = self.forces(y)
                J[n:, col] += self.Minv @ ((lp - l0) / eps)
        return J

    def events(self):
        evs = []
        for j, pt in enumerate(self.points):
            if not pt["enabled"]:
                continue

            def ev(t, y, pt=pt):
                return y[pt["iy"]] - pt["clear"]

            ev.terminal = True
            ev.direction = -1.0 if self.mode[j] else 1.0
            ev.point = j
            evs.append(ev)
        return evs


def reference_simulate(params: dict, speed: float, revolutions: float,
                       sample_rate: float = 10_000.0, rtol: float = 1e-10,
                       atol_scale: float = 1e-3, elements_per_segment: int = 1
                       ) -> ReferenceResult:
    """Integrate ``revolutions`` from the linear steady state at t = 0 (as the fast path).

    Samples at k / sample_rate (k >= 1) and Poincare points at theta = 2 pi k.
    atol is ``rtol * atol_scale`` times the state's natural scale: 1e-2 m for the
    displacements, 1e-2 m times ``speed`` (rad/s) for the velocities.
    """
    p = validate(params)
    rhs = _Rhs(p, speed, elements_per_segment)
    n = rhs.n
    m = rhs.model
    u0, v0 = frequency.steady_state(m, speed, np.array([0.0]))
    y = np.concatenate([u0[0], v0[0]])
    for j, pt in enumerate(rhs.points):
        if pt["enabled"] and y[pt["iy"]] > pt["clear"]:
            rhs.mode[j] = True
            rhs.vimp[j] = max(y[n + pt["iy"]], rhs.vfloor)
    T = revolutions * 2 * np.pi / speed
    t_samp = np.arange(1, int(np.floor(T * sample_rate + 1e-9)) + 1) / sample_rate
    t_pc = 2 * np.pi * np.arange(1, int(np.floor(revolutions + 1e-9)) + 1) / speed
    t_pc = np.minimum(t_pc, T)  # the last section may round a hair past T
    scale = np.concatenate([np.full(n, 1e-5), np.full(n, 1e-5 * speed)])
    atol = rtol * atol_scale * scale * 1e3
    t = 0.0
    pieces = []
    onsets = []
    nfev = 0
    while t < T - 1e-15:
        sol = solve_ivp(rhs, (t, T), y, method="Radau", rtol=rtol, atol=atol,
                        jac=rhs.jac, events=rhs.events(), dense_output=True)
        nfev += sol.nfev
        t_end = sol.t[-1]
        pieces.append((t, t_end, sol.sol, list(rhs.mode), list(rhs.vimp)))
        y = sol.y[:, -1].copy()
        if sol.status == 1:
            for ev, te in zip(rhs.events(), sol.t_events):
                if len(te):
                    j = ev.point
                    rhs.mode[j] = not rhs.mode[j]
                    if rhs.mode[j]:
                        rhs.vimp[j] = max(y[n + rhs.points[j]["iy"]], rhs.vfloor)
                        onsets.append((t_end, j, y[n + rhs.points[j]["iy"]]))
        t = t_end

    def sample(times):
        Y = np.full((len(times), 2 * n), np.nan)
        FN = np.zeros((len(times), len(rhs.points)))
        FT = np.zeros_like(FN)
        saved = (list(rhs.mode), list(rhs.vimp))
        for a, b, dense, mode, vimp in pieces:
            sel = (times > a) & (times <= b) if a > 0 else (times >= a) & (times <= b)
            if not sel.any():
                continue
            Y[sel] = dense(times[sel]).T
            rhs.mode, rhs.vimp = mode, vimp
            for i in np.nonzero(sel)[0]:
                FN[i], FT[i], _ = rhs.forces(Y[i])
        rhs.mode, rhs.vimp = saved
        return Y, FN, FT

    Y, FN, FT = sample(t_samp)
    Yp, _, _ = sample(t_pc)
    return ReferenceResult(t_samp, Y[:, :n], Y[:, n:], FN, FT, t_pc, Yp[:, :n], Yp[:, n:],
                           onsets, m, nfev)
