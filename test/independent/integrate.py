"""Time integration of the independent model with SciPy's Radau, contact events exact.

The speed follows theta(t) = theta_0 + Omega_0 t + alpha t^2 / 2 until it reaches the
target, then stays there (a run-up or coast-down at constant angular acceleration
alpha, or constant speed when alpha = 0). Each contact onset and separation is a
terminal event; the integration restarts there in the new mode, and an onset fixes
the episode's impact velocity (floored). The acceleration jump at the end of a ramp
is a restart too, so no step straddles a discontinuity of the right-hand side.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.integrate import solve_ivp

from .beam import Rotor
from .laws import LAWS, coulomb_friction, hertz_stiffness, impact_velocity


@dataclass
class SpeedProfile:
    """Constant acceleration ``accel`` (rad/s^2, signed) from ``speed0`` to ``target``."""

    speed0: float
    target: float | None = None
    accel: float = 0.0

    @property
    def t_reach(self) -> float:
        if self.accel == 0.0 or self.target is None:
            return np.inf
        return (self.target - self.speed0) / self.accel

    def at(self, t: float):
        """(theta, speed, accel) at time t."""
        tr = self.t_reach
        if t <= tr:
            return self.speed0 * t + 0.5 * self.accel * t * t, self.speed0 + self.accel * t, \
                self.accel
        th_r = self.speed0 * tr + 0.5 * self.accel * tr * tr
        return th_r + self.target * (t - tr), self.target, 0.0


@dataclass
class Result:
    t: np.ndarray
    u: np.ndarray            # (n, ndof)
    v: np.ndarray
    normal: np.ndarray       # (n, P) N
    friction: np.ndarray     # (n, P) N
    onsets: list = field(default_factory=list)   # (time, point, y-velocity at touch)
    rotor: Rotor | None = None


class _System:
    def __init__(self, params: dict, profile: SpeedProfile, n: int):
        self.rotor = r = Rotor(params, n)
        self.profile = profile
        c = params["contact"]
        self.law = LAWS[c["law"]]
        coat = c["coating"]
        self.e, self.mu = c["restitution"], c["friction"]
        self.k_lin = c.get("linear_stiffness", 2.0e6)
        self.v_floor = c.get("impact_velocity_floor", 1.0e-4)
        self.v_reg = c.get("friction_regularisation", 1.0e-6)
        self.points = []
        for cp in c["convex_points"]:
            ix, iy = r.disc_dofs(cp["disc"])
            R1 = params["discs"][cp["disc"]]["radius"]
            K = hertz_stiffness(coat["youngs_modulus"], coat["poisson_ratio"],
                                coat["youngs_modulus"], coat["poisson_ratio"], R1,
                                cp["curvature_radius"])
            self.points.append(dict(ix=ix, iy=iy, gap=cp["clearance"], K=K, R=R1,
                                    on=cp.get("enabled", True)))
        self.mode = [False] * len(self.points)
        self.v0 = [self.v_floor] * len(self.points)
        nd = r.ndof
        self.n = nd

    def contact(self, t, y):
        """(normal, friction) per point, and their load on the DOFs."""
        nd = self.n
        _, speed, _ = self.profile.at(t)
        load = np.zeros(nd)
        fn, ft = [], []
        for j, p in enumerate(self.points):
            N = T = 0.0
            if p["on"] and self.mode[j]:
                yy, yd, xd = y[p["iy"]], y[nd + p["iy"]], y[nd + p["ix"]]
                N = self.law(yy - p["gap"], yd, yy, self.v0[j], p["K"], self.e, self.k_lin)
                T = coulomb_friction(N, xd - speed * p["R"], self.mu, self.v_reg)
                load[p["iy"]] -= N      # the casing pushes the disc towards -y
                load[p["ix"]] += T
            fn.append(N)
            ft.append(T)
        return np.array(fn), np.array(ft), load

    def rhs(self, t, y):
        r = self.rotor
        nd = self.n
        th, w, a = self.profile.at(t)
        u, v = y[:nd], y[nd:]
        _, _, load = self.contact(t, y)
        acc = r.Minv @ (r.unbalance(th, w, a) + load - (r.C + w * r.G) @ v - (r.K + a * r.G) @ u)
        return np.concatenate([v, acc])

    def jac(self, t, y):
        r = self.rotor
        nd = self.n
        _, w, a = self.profile.at(t)
        J = np.zeros((2 * nd, 2 * nd))
        J[:nd, nd:] = np.eye(nd)
        J[nd:, :nd] = -r.Minv @ (r.K + a * r.G)
        J[nd:, nd:] = -r.Minv @ (r.C + w * r.G)
        if any(self.mode):
            _, _, l0 = self.contact(t, y)
            for j, p in enumerate(self.points):
                if not (p["on"] and self.mode[j]):
                    continue
                for col, eps in ((p["iy"], 1e-10), (nd + p["iy"], 1e-8), (nd + p["ix"], 1e-8)):
                    yp = y.copy()
                    yp[col] += eps
                    J[nd:, col] += r.Minv @ ((self.contact(t, yp)[2] - l0) / eps)
        return J

    def events(self):
        out = []
        for j, p in enumerate(self.points):
            if not p["on"]:
                continue

            def ev(t, y, p=p):
                return y[p["iy"]] - p["gap"]

            ev.terminal = True
            ev.direction = -1.0 if self.mode[j] else 1.0
            ev.point = j
            out.append(ev)
        return out


def run(params: dict, profile: SpeedProfile, duration: float, sample_rate: float = 10_000.0,
        n: int = 1, rtol: float = 1e-10, initial: str = "linear", atol: float = 1e-14) -> Result:
    """Integrate ``duration`` s from the constant-speed linear steady state at
    ``profile.speed0`` (``initial="linear"``) or from rest; samples at k / sample_rate, k >= 1."""
    s = _System(params, profile, n)
    nd = s.n
    if initial == "linear":
        U = s.rotor.steady_state(profile.speed0)
        y = np.concatenate([U.real, (1j * profile.speed0 * U).real])
    else:
        y = np.zeros(2 * nd)
    for j, p in enumerate(s.points):
        if p["on"] and y[p["iy"]] > p["gap"]:
            s.mode[j] = True
            s.v0[j] = impact_velocity(y[nd + p["iy"]], s.v_floor)
    t_samp = np.arange(1, int(np.floor(duration * sample_rate + 1e-9)) + 1) / sample_rate
    duration = max(duration, t_samp[-1])   # the last sample may round a hair past it
    atol = np.concatenate([np.full(nd, atol), np.full(nd, atol * max(profile.speed0, 100.0))])
    breaks = [b for b in (profile.t_reach,) if 0 < b < duration]
    t = 0.0
    pieces, onsets = [], []
    while t < duration - 1e-15:
        t_stop = min([b for b in breaks if b > t + 1e-15] + [duration])
        sol = solve_ivp(s.rhs, (t, t_stop), y, method="Radau", rtol=rtol, atol=atol,
                        jac=s.jac, events=s.events(), dense_output=True)
        if not sol.success:
            raise RuntimeError(sol.message)
        pieces.append((t, sol.t[-1], sol.sol, list(s.mode), list(s.v0)))
        y = sol.y[:, -1].copy()
        if sol.status == 1:
            for ev, te in zip(s.events(), sol.t_events):
                if len(te):
                    j = ev.point
                    s.mode[j] = not s.mode[j]
                    if s.mode[j]:
                        v_touch = y[nd + s.points[j]["iy"]]
                        s.v0[j] = impact_velocity(v_touch, s.v_floor)
                        onsets.append((sol.t[-1], j, v_touch))
        t = sol.t[-1]
    Y = np.full((len(t_samp), 2 * nd), np.nan)
    FN = np.zeros((len(t_samp), len(s.points)))
    FT = np.zeros_like(FN)
    for a, b, dense, mode, v0 in pieces:
        sel = (t_samp > a) & (t_samp <= b)
        if not sel.any():
            continue
        Y[sel] = dense(t_samp[sel]).T
        s.mode, s.v0 = mode, v0
        for i in np.nonzero(sel)[0]:
            FN[i], FT[i], _ = s.contact(t_samp[i], Y[i])
    return Result(t_samp, Y[:, :nd], Y[:, nd:], FN, FT, onsets, s.rotor)
