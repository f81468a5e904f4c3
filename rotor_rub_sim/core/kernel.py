"""The hot loop: ETD2 exponential integrator with located contact events (numba).

One call advances main steps of size h within a speed segment. Within a main step
the state moves in sub-steps of j h / 16^d (tables from :mod:`propagator`, so any
point on the h / 2^levels grid is at most ``levels / 4`` sub-steps away). A
sub-step is accepted only if no contact opens or closes inside it. When one does,
the cubic Hermite interpolant of the rejected sub-step predicts the crossing and
the state is advanced to the finest unit (h / 2^levels) that contains it; there
the contact mode switches. Each onset is thus located to within h / 2^levels in
time, approached from below (the paper's Eqs. 13-15 do the same by linear
interpolation to a displacement tolerance); simultaneous onsets at both points
follow the same rule, the earliest one stopping the sub-step (Eq. 15). Should the
prediction miss, plain bisection takes over. The impact velocity of an episode
is the disc's y-velocity at that located first touch. Shaft-phase stops (Poincare
sections) are reached the same way, so they are exact, not interpolated.

Contact forces at the end of a sub-step depend on the end state (implicit): the
small system over the contact outputs is solved by fixed-point iteration from a
force-rate predictor, to FP_RTOL relative.

Why one long function: numba reference-counts the array arguments of every call
(an atomic increment and decrement each). With the sub-step, fixed point and
event test as array-taking helpers, that was ~40 % of the loop's time (perf), so
they are written once in ``run_segment`` and the helpers take scalars.

Arrays (N = 2 ndof + 2, P contact points, m = 2P inputs):
  pt_int  (P, 4) int64: enabled, y row, y' row, x' row (rows of z)
  pt_real (P, 3): clearance (m), Hertz stiffness (N/m^1.5), disc radius (m)
  glob    (5,): contact constants, slots GLOB_* of core/slots.py
  stats   (5,): integrator counters, slots STAT_* of core/slots.py
  cstate  (P, 2): in-contact flag (0/1), impact velocity of the episode (m/s)
"""
from __future__ import annotations

import numpy as np
from .jit import njit

from .contact.dispatch import normal_force
from .slots import (GLOB_FRICTION, GLOB_FRICTION_REG, GLOB_LINEAR_STIFFNESS, GLOB_RESTITUTION,
                    GLOB_VELOCITY_FLOOR, STAT_EVENTS, STAT_FP_FAILURES, STAT_FP_MAX,
                    STAT_FP_TOTAL, STAT_SUBSTEPS)

MAX_FP_ITER = 60
FP_RTOL = 1e-7   # relative tolerance of the implicit end force: far below the O(h^2) error
TINY = 1e-200    # |modal coordinate| flushed to zero (the states are ~1e-9..1e2 in SI units)


@njit(cache=True, fastmath={"reassoc", "contract"})
def _dot(a, x):
    """a . x (a at least as long as x). Reassociation lets LLVM vectorise the sum: a
    strict left-to-right sum is one chain of dependent adds, ~2x slower for the record
    map's 16 rows x 34 (measured); the order changes the result by round-off only."""
    acc = 0.0
    for i in range(x.shape[0]):
        acc += a[i] * x[i]
    return acc


@njit(cache=True)
def _point_force(law, y, ydot, xdot, clearance, k_h, radius, v_impact, c_e, mu, k_lin, v_reg,
                 speed_now):
    """(friction along x, -normal along y) on the disc of one convex point in contact.

    Scalars only: numba reference-counts array arguments of every call (an atomic
    increment and decrement each), which cost ~40 % of the loop when the helpers
    took arrays.
    """
    fn = normal_force(law, y - clearance, ydot, y, v_impact, k_h, c_e, k_lin)
    # Coulomb friction opposing the sliding velocity of the disc surface at the
    # contact point (top of the disc): v = x' - Omega R; regularised near v = 0.
    v = xdot - speed_now * radius
    sgn = v / v_reg if abs(v) < v_reg else (1.0 if v > 0 else -1.0)
    return -mu * fn * sgn, -fn


@njit(cache=True)
def _forces(law, o, pt_int, pt_real, glob, cstate, speed_now, f_out):
    """Contact inputs f (2 per point: friction x, -normal y) from outputs o (3 per point)."""
    for j in range(pt_int.shape[0]):
        f_out[2 * j] = 0.0
        f_out[2 * j + 1] = 0.0
        if pt_int[j, 0] == 0 or cstate[j, 0] == 0.0:
            continue
        f_out[2 * j], f_out[2 * j + 1] = _point_force(
            law, o[3 * j], o[3 * j + 1], o[3 * j + 2], pt_real[j, 0], pt_real[j, 1],
            pt_real[j, 2], cstate[j, 1], glob[GLOB_RESTITUTION], glob[GLOB_FRICTION],
            glob[GLOB_LINEAR_STIFFNESS], glob[GLOB_FRICTION_REG], speed_now)


@njit(cache=True)
def _misalignment(c, s, p):
    """(F_x, F_y) of the flexible-coupling misalignment from cos/sin of the shaft angle
    (faults/misalignment.py; p its kernel_parameters; no trigonometric call)."""
    fx = 0.0
    fy = 0.0
    for i in range(3):
        o = 7 + 5 * i
        sn = s * p[o + 3] + c * p[o + 4]     # sin(theta + 4 a_i)
        cs = c * p[o + 3] - s * p[o + 4]     # cos(theta + 4 a_i)
        if p[0] != 0.0:
            r = np.sqrt(p[2] + p[3] * (p[o] * c + p[o + 1] * s)) - p[4]
            fx += p[5] * p[o + 2] * r * sn
            fy += p[5] * p[o + 2] * r * cs
        if p[1] != 0.0:
            fa = abs(p[6] * sn)
            fx -= fa * cs
            fy -= fa * sn
    return fx, fy


@njit(cache=True)
def _crack_drops(c, s, gasch, drop_e, drop_n):
    """(delta_x, delta_y) stiffness loss of the cracked element's two planes (N/m) from
    cos/sin of the shaft angle (faults/crack.py: Mayes cosine or Gasch 18-term switch)."""
    if gasch == 0:
        g = 0.5 * (1.0 - c)
    else:
        # sum_i (-1)^i cos((2i+1) theta) / (2i+1), i < 18, by two interleaved Chebyshev
        # recurrences in cos(4 theta) (k = 1, 5, .., 33 added; k = 3, 7, .., 35
        # subtracted): independent chains halve the loop's latency
        c2 = 2.0 * c * c - 1.0
        c4 = 2.0 * c2 * c2 - 1.0
        a_prev = 2.0 * c2 * c - c        # cos(3 theta) = cos(-3 theta): seeds chain A
        a_cur = c                        # cos(theta)
        b_prev = c                       # cos(-theta): seeds chain B
        b_cur = a_prev                   # cos(3 theta)
        acc = a_cur - b_cur / 3.0
        for j in range(1, 9):
            a_nxt = 2.0 * c4 * a_cur - a_prev    # cos((4j + 1) theta)
            b_nxt = 2.0 * c4 * b_cur - b_prev    # cos((4j + 3) theta)
            a_prev = a_cur
            a_cur = a_nxt
            b_prev = b_cur
            b_cur = b_nxt
            acc += a_cur / (4 * j + 1) - b_cur / (4 * j + 3)
        g = 0.5 - 2.0 / np.pi * acc
    cc = c * c
    ss = s * s
    return g * (cc * drop_e + ss * drop_n), g * (ss * drop_e + cc * drop_n)


@njit(cache=True)
def _hermite_extreme(y0, y1, d0, d1, want_max):
    """Extreme over [0, 1] of the cubic Hermite through (0,y0,d0),(1,y1,d1) (slopes per unit s)."""
    # p(s) = a s^3 + b s^2 + d0 s + y0; interior extremes where p'(s) = 3a s^2 + 2b s + d0 = 0
    a = 2 * y0 - 2 * y1 + d0 + d1
    b = -3 * y0 + 3 * y1 - 2 * d0 - d1
    best = max(y0, y1) if want_max else min(y0, y1)
    r1 = -1.0
    r2 = -1.0
    if abs(a) < 1e-300:
        if abs(b) > 1e-300:
            r1 = -d0 / (2 * b)
    else:
        disc = 4 * b * b - 12 * a * d0
        if disc >= 0:
            sq = np.sqrt(disc)
            r1 = (-2 * b + sq) / (6 * a)
            r2 = (-2 * b - sq) / (6 * a)
    for s in (r1, r2):
        if 0.0 < s < 1.0:
            v = ((a * s + b) * s + d0) * s + y0
            if want_max and v > best:
                best = v
            if (not want_max) and v < best:
                best = v
    return best


@njit(cache=True)
def _hermite_first_root(y0, y1, d0, d1, rising):
    """First s in (0, 1] where the Hermite cubic reaches 0 (rising: from below).

    Bisection on the bracket [0, s_hi], s_hi = 1 or the interior extreme (grazing).
    """
    a = 2 * y0 - 2 * y1 + d0 + d1
    b = -3 * y0 + 3 * y1 - 2 * d0 - d1
    sgn = 1.0 if rising else -1.0
    hi = 1.0
    if sgn * y1 < 0.0:
        # grazing: the crossing lies before the interior extreme
        disc = 4 * b * b - 12 * a * d0
        if abs(a) > 1e-300 and disc >= 0.0:
            sq = np.sqrt(disc)
            r1 = (-2 * b + sq) / (6 * a)
            r2 = (-2 * b - sq) / (6 * a)
            hi = 1.0
            for r in (r1, r2):
                if 0.0 < r < hi:
                    v = ((a * r + b) * r + d0) * r + y0
                    if sgn * v >= 0.0:
                        hi = r
        elif abs(b) > 1e-300:
            hi = min(1.0, max(0.0, -d0 / (2 * b)))
    lo = 0.0
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        v = ((a * mid + b) * mid + d0) * mid + y0
        if sgn * v >= 0.0:
            hi = mid
        else:
            lo = mid
    return hi


@njit(cache=True)
def _event_hint(z, z1, tau, pt_int, pt_real, cstate, flags):
    """Earliest event position (fraction of the sub-step) from the Hermite interpolant."""
    best = 1.0
    for j in range(pt_int.shape[0]):
        if flags[j] == 0:
            continue
        yr = pt_int[j, 1]
        vr = pt_int[j, 2]
        c0 = pt_real[j, 0]
        s = _hermite_first_root(z[yr] - c0, z1[yr] - c0, z[vr] * tau, z1[vr] * tau,
                                cstate[j, 0] == 0.0)
        if s < best:
            best = s
    return best


@njit(cache=True)
def _crosses(y0, y1, d0, d1, in_contact):
    """True if a contact opens (free -> contact) or closes inside a sub-step.

    y0, y1: gap y - clearance at its ends; d0, d1: y' times the sub-step length.
    Between the ends the cubic Hermite interpolant decides (a graze that enters and
    leaves within one sub-step is caught).
    """
    if not in_contact:
        if y1 >= 0.0:
            return True
        return d0 > 0.0 and d1 < 0.0 and _hermite_extreme(y0, y1, d0, d1, True) >= 0.0
    if y1 < 0.0:
        return True
    return d0 < 0.0 and d1 > 0.0 and _hermite_extreme(y0, y1, d0, d1, False) < 0.0


@njit(cache=True)
def _poincare_time(theta0, speed, accel, target, h):
    """Smallest tau in (0, h] with theta0 + speed tau + accel tau^2/2 = target, else -1."""
    dth = target - theta0
    disc = speed * speed + 2.0 * accel * dth
    if disc < 0.0:
        return -1.0
    den = speed + np.sqrt(disc)   # stable form of the smaller positive root
    if den <= 0.0:
        return -1.0
    tau = 2.0 * dth / den
    if tau <= 0.0 or tau > h:
        return -1.0
    return tau


@njit(cache=True)
def _largest_size(limit, levels):
    """(size, table index) of the largest tabled sub-step <= limit units (limit >= 1).

    Tabled sizes: the main step (2^levels units) and j 16^(D-d) units, j = 1..15.
    """
    total = np.int64(1) << levels
    if limit >= total:
        return total, 0
    digits = levels // 4
    for d in range(1, digits + 1):
        base = np.int64(1) << (4 * (digits - d))
        j = limit // base
        if j >= 1:
            if j > 15:
                j = 15
            return j * base, 1 + (d - 1) * 15 + (j - 1)
    return np.int64(1), 1 + (digits - 1) * 15


@njit(cache=True)
def _switch_modes(z, flags, cstate, pt_int, pt_real, glob, t_ev, ev_buf, n_ev, stats):
    """Open / close the contacts flagged; log (time, point, kind, y-velocity) events."""
    for j in range(pt_int.shape[0]):
        if flags[j] == 0:
            continue
        v = z[pt_int[j, 2]]
        if cstate[j, 0] == 0.0:
            cstate[j, 0] = 1.0
            cstate[j, 1] = v if v > glob[GLOB_VELOCITY_FLOOR] else glob[GLOB_VELOCITY_FLOOR]
            kind = 1.0
        else:
            cstate[j, 0] = 0.0
            kind = 0.0
        if n_ev < ev_buf.shape[0]:
            ev_buf[n_ev, 0] = t_ev
            ev_buf[n_ev, 1] = j
            ev_buf[n_ev, 2] = kind
            ev_buf[n_ev, 3] = v
            ev_buf[n_ev, 4] = z[pt_int[j, 1]] - pt_real[j, 0]
            n_ev += 1
        stats[STAT_EVENTS] += 1
    return n_ev


@njit(cache=True, fastmath={"reassoc", "contract"})
def run_segment(law, step0, n_steps, steps_per_sample, levels, hstep, z, f, cstate, t0, theta0,
                speed, accel, next_target, modal, Phi, GdT, G1T, Cout, Dout, CG1, pt_int,
                pt_real, glob, Crec, Drec, rec_inv, Tz, Rz, rec, rec_force, rec_flag, n_rec0,
                pc_buf, pc_t, n_pc0, ev_buf, n_ev0, stats, step_counter, fdot, flt_int,
                mis_par, crk_rows, crk_par):
    """Advance ``n_steps`` main steps of size ``hstep`` (s) within a speed segment.

    The segment starts at time t0 (s) with shaft angle theta0, speed and constant accel;
    this call starts ``step0`` main steps into it. Every time and angle is computed from
    the integer step index in the segment (t = t0 + k hstep), so neither round-off nor
    the way a run is cut into calls changes the result.

    ``z`` is the propagated state: modal coordinates q with ``modal`` = 1 (Phi: (L, N/2, 4)
    2x2 blocks, modal_tables.py), the physical state with 0 (Phi: (L, N, N) dense). The
    kernel reads the physics through outputs o = Cout z + Dout f (order: y, y' of each
    point, x' of each point, cos and sin of the shaft angle, the crack element's x and y
    rows); CG1 = Cout G1 + Dout is the end outputs' response to the end inputs.
    pt_int columns 1-3 and crk_rows are output indices.

    A sample is recorded every ``steps_per_sample`` main steps (phase kept in the
    persistent ``step_counter[0]``): rec = (Crec z + Drec f)[rec_inv] (the recorded rows
    of the physical state, each distinct row computed once), rec_force = (normal,
    friction) per point, rec_flag = in-contact. Poincare stops
    where the shaft angle reaches ``next_target[0]`` (then it moves on by 2 pi): pc_t,
    pc_buf = the physical state Tz z + Rz f, the sub-unit remainder added to the
    positions to first order. Contact events go to ev_buf rows (time, point,
    kind 1 onset / 0 separation, y-velocity, penetration y - clearance at the event).
    stats: [events, fixed-point non-convergences, max fixed-point iterations,
    total fixed-point iterations, sub-steps]. ``fdot``: force rate of the last sub-step
    (persistent, so results do not depend on how a run is cut into calls).
    Fault inputs (faults/inputs.py: flt_int, mis_par, crk_rows, crk_par) are the columns
    of f after the contacts' (GdT, G1T: Gd and G1 with each input column contiguous, so
    an input's term is one axpy and an unloaded column costs nothing): misalignment
    explicit in the end shaft angle, the crack implicit in the end state (its 2x2 system
    solved exactly, alternated with the contact fixed point when both act).
    Returns (n_rec, n_pc, n_ev).
    """
    N = z.shape[0]
    m = f.shape[0]
    P = pt_int.shape[0]
    nout = Cout.shape[0]
    ang = 3 * P                 # output index of cos(theta); sin(theta) next
    unit_total = np.int64(1) << levels
    unit = hstep / unit_total
    c_e, mu = glob[GLOB_RESTITUTION], glob[GLOB_FRICTION]
    k_lin, v_reg = glob[GLOB_LINEAR_STIFFNESS], glob[GLOB_FRICTION_REG]
    n_mis = flt_int[0]
    crk_on = flt_int[1] != 0
    crk_gasch = flt_int[2]
    fc0 = flt_int[3]            # first fault column (= 2 P)
    ck = fc0 + n_mis            # the crack's two columns
    n_flt = n_mis + (2 if crk_on else 0)
    mc = m - n_flt              # contact columns
    has_d = False               # a direct feed-through (truncated modes' static correction)
    for r in range(nout):
        for k in range(m):
            if Dout[r, k] != 0.0:
                has_d = True
    has_drec = False            # the recorded rows' feed-through (zero if untruncated)
    for r in range(Drec.shape[0]):
        for k in range(m):
            if Drec[r, k] != 0.0:
                has_drec = True
    z1 = np.empty(N)
    f1 = np.empty(m)
    fnew = np.empty(m)
    ofree = np.empty(3 * P)
    o0 = np.empty(nout)         # outputs of the accepted state
    o1 = np.empty(nout)         # outputs of the sub-step end (rows < hi_row)
    for r in range(nout):
        o0[r] = _dot(Cout[r], z) + _dot(Dout[r], f)
    orec = np.empty(Crec.shape[0])
    flags = np.zeros(P, np.int64)
    n_rec = n_rec0
    n_pc = n_pc0
    n_ev = n_ev0
    # counters kept in locals (a store to an argument array in the loop makes LLVM
    # reload the other arrays after it)
    n_sub = 0
    n_fp = 0
    n_fp_fail = 0
    fp_max = stats[STAT_FP_MAX]
    for step in range(n_steps):
        t_rel0 = (step0 + step) * hstep
        t_start = t0 + t_rel0
        tau_s = _poincare_time(theta0 + speed * t_rel0 + 0.5 * accel * t_rel0 * t_rel0,
                               speed + accel * t_rel0, accel, next_target[0], hstep)
        stop_unit = np.int64(-1)
        if tau_s > 0.0:
            stop_unit = np.int64(np.floor(tau_s / unit))
        pos = np.int64(0)
        cap = unit_total
        ev_stop = np.int64(-1)   # predicted event position (Hermite hint)
        hinted = False           # one hint per event; then plain bisection
        switched = False         # modes just switched here: take this unit, no event check
        while pos < unit_total:
            if stop_unit == pos:
                # Poincare state; the sub-unit remainder is added to positions to first order
                rem = tau_s - pos * unit
                if n_pc < pc_buf.shape[0]:
                    nz = Tz.shape[0]
                    for r in range(nz):
                        pc_buf[n_pc, r] = _dot(Tz[r], z) + _dot(Rz[r], f)
                    nd = (nz - 2) // 2
                    for r in range(nd):
                        pc_buf[n_pc, r] += pc_buf[n_pc, nd + r] * rem
                    pc_t[n_pc] = t_start + tau_s
                    n_pc += 1
                next_target[0] += 2.0 * np.pi
                stop_unit = np.int64(-1)
                continue
            limit = unit_total - pos
            if stop_unit > pos and stop_unit - pos < limit:
                limit = stop_unit - pos
            if ev_stop > pos and ev_stop - pos < limit:
                limit = ev_stop - pos
            if cap < limit:
                limit = cap
            if ev_stop == pos:
                limit = 1
                ev_stop = np.int64(-1)
            size, lv = _largest_size(limit, levels)
            t_end = t_start + (pos + size) * unit
            tau = size * unit
            speed_end = speed + accel * (t_end - t0)
            n_sub += 1
            # ---- ETD2 sub-step (z, f) -> (z1, f1): z1 = Phi z + Gd f + G1 f1 (Gd = GdT^T)
            if modal != 0:
                for b in range(N // 2):
                    a0 = z[2 * b]
                    a1 = z[2 * b + 1]
                    # a decayed mode is flushed to zero before it turns subnormal: each
                    # subnormal operand costs ~100 cycles (the dense form mixes modes, so
                    # it never met them)
                    if abs(a0) < TINY:
                        a0 = 0.0
                    if abs(a1) < TINY:
                        a1 = 0.0
                    z1[2 * b] = Phi[lv, b, 0] * a0 + Phi[lv, b, 1] * a1
                    z1[2 * b + 1] = Phi[lv, b, 2] * a0 + Phi[lv, b, 3] * a1
            else:
                for i in range(N):
                    acc = 0.0
                    for k in range(N):
                        acc += Phi[lv, i, k] * z[k]
                    z1[i] = acc
            # one contiguous axpy per loaded input column (vectorised; a sum over the m
            # columns per state was a short horizontal reduction each)
            for k in range(m):
                fk = f[k]
                if fk != 0.0:
                    for i in range(N):
                        z1[i] += GdT[lv, k, i] * fk
            any_contact = False
            for j in range(P):
                if pt_int[j, 0] != 0 and cstate[j, 0] != 0.0:
                    any_contact = True
            # free end outputs C z1 of the rows this sub-step needs
            hi_row = 2 * P
            if crk_on:
                hi_row = nout
            elif n_flt > 0:
                hi_row = ang + 2
            elif any_contact:
                hi_row = ang
            for r in range(hi_row):
                o1[r] = _dot(Cout[r], z1)
            if any_contact or n_flt > 0:
                # implicit end forces: outputs o = o_free + CG1 f1, fixed point for f1
                # from the force-rate predictor f + fdot tau
                for j in range(P):
                    for c in range(3):
                        ofree[3 * j + c] = o1[pt_int[j, 1 + c]]
                if any_contact:
                    for k in range(mc):
                        f1[k] = f[k] + fdot[k] * tau
                else:
                    for k in range(mc):
                        f1[k] = 0.0
                if n_flt > 0:
                    # the angle states carry no input: the free end's are the end angle's
                    ce = o1[ang]
                    se = o1[ang + 1]
                    if n_mis > 0:
                        f1[fc0], f1[fc0 + 1] = _misalignment(ce, se, mis_par)
                        fnew[fc0] = f1[fc0]
                        fnew[fc0 + 1] = f1[fc0 + 1]
                    if crk_on:
                        dx, dy = _crack_drops(ce, se, crk_gasch, crk_par[0], crk_par[1])
                        f1[ck] = f[ck]
                        f1[ck + 1] = f[ck + 1]
                it = 0
                for it in range(MAX_FP_ITER):
                    if crk_on:
                        # f_p = delta_p (v_p . (u_end + u_sag)) with u_end linear in f1:
                        # the 2x2 system for the crack's own columns, solved exactly
                        qx = crk_par[2]
                        qy = crk_par[3]
                        sxx = 0.0
                        sxy = 0.0
                        syx = 0.0
                        syy = 0.0
                        for r4 in range(4):
                            rx = crk_rows[0, r4]
                            ry = crk_rows[1, r4]
                            wx = crk_par[4 + r4]
                            wy = crk_par[8 + r4]
                            ax = o1[rx]
                            ay = o1[ry]
                            for k in range(0 if any_contact else fc0, ck):
                                ax += CG1[lv, rx, k] * f1[k]
                                ay += CG1[lv, ry, k] * f1[k]
                            qx += wx * ax
                            qy += wy * ay
                            sxx += wx * CG1[lv, rx, ck]
                            sxy += wx * CG1[lv, rx, ck + 1]
                            syx += wy * CG1[lv, ry, ck]
                            syy += wy * CG1[lv, ry, ck + 1]
                        a11 = 1.0 - dx * sxx
                        a12 = -dx * sxy
                        a21 = -dy * syx
                        a22 = 1.0 - dy * syy
                        det = a11 * a22 - a12 * a21
                        fnew[ck] = (dx * qx * a22 - a12 * dy * qy) / det
                        fnew[ck + 1] = (a11 * dy * qy - a21 * dx * qx) / det
                        if not any_contact:
                            f1[ck] = fnew[ck]
                            f1[ck + 1] = fnew[ck + 1]
                            break
                    if not any_contact:
                        break
                    for j in range(P):
                        fnew[2 * j] = 0.0
                        fnew[2 * j + 1] = 0.0
                        if pt_int[j, 0] == 0 or cstate[j, 0] == 0.0:
                            continue
                        ry = pt_int[j, 1]
                        rv = pt_int[j, 2]
                        rx = pt_int[j, 3]
                        oy = ofree[3 * j]
                        ov = ofree[3 * j + 1]
                        ox = ofree[3 * j + 2]
                        for k in range(m):
                            oy += CG1[lv, ry, k] * f1[k]
                            ov += CG1[lv, rv, k] * f1[k]
                            ox += CG1[lv, rx, k] * f1[k]
                        fnew[2 * j], fnew[2 * j + 1] = _point_force(
                            law, oy, ov, ox, pt_real[j, 0], pt_real[j, 1], pt_real[j, 2],
                            cstate[j, 1], c_e, mu, k_lin, v_reg, speed_end)
                    err = 0.0
                    scale = 1e-9
                    for k in range(m):
                        d = abs(fnew[k] - f1[k])
                        if d > err:
                            err = d
                        if abs(fnew[k]) > scale:
                            scale = abs(fnew[k])
                        f1[k] = fnew[k]
                    if err <= FP_RTOL * scale + 1e-12:
                        break
                if any_contact:
                    n_fp += it + 1
                    if it == MAX_FP_ITER - 1:
                        n_fp_fail += 1
                    if it + 1 > fp_max:
                        fp_max = it + 1
                for k in range(0 if any_contact else fc0, m):
                    fk = f1[k]
                    if fk != 0.0:
                        for i in range(N):
                            z1[i] += G1T[lv, k, i] * fk
                # the end outputs: linear in f1
                for r in range(hi_row):
                    acc = o1[r]
                    for k in range(m):
                        acc += CG1[lv, r, k] * f1[k]
                    o1[r] = acc
            else:
                for k in range(m):
                    f1[k] = 0.0
            # ---- does a contact open or close inside the sub-step?
            if switched:
                switched = False
            else:
                found = False
                for j in range(P):
                    flags[j] = 0
                    if pt_int[j, 0] == 0:
                        continue
                    ry = pt_int[j, 1]
                    rv = pt_int[j, 2]
                    c0 = pt_real[j, 0]
                    if _crosses(o0[ry] - c0, o1[ry] - c0, o0[rv] * tau, o1[rv] * tau,
                                cstate[j, 0] != 0.0):
                        flags[j] = 1
                        found = True
                if found:
                    if size > 1:
                        if not hinted:
                            # jump to the unit the cubic Hermite puts the event in
                            hinted = True
                            s = _event_hint(o0, o1, tau, pt_int, pt_real, cstate, flags)
                            ev_stop = pos + min(size - 1, np.int64(np.floor(s * size)))
                        else:
                            cap = size >> 1   # bisect: the event lies in this sub-step
                        continue
                    # finest unit: switch modes at its start, then take it in the new mode
                    t_ev = t_start + pos * unit
                    for r in range(nout):
                        o0[r] = _dot(Cout[r], z) + _dot(Dout[r], f)
                    n_ev = _switch_modes(o0, flags, cstate, pt_int, pt_real, glob, t_ev, ev_buf,
                                         n_ev, stats)
                    speed_ev = speed + accel * (t_ev - t0)
                    for j in range(P):
                        f[2 * j] = 0.0
                        f[2 * j + 1] = 0.0
                        if pt_int[j, 0] != 0 and cstate[j, 0] != 0.0:
                            f[2 * j], f[2 * j + 1] = _point_force(
                                law, o0[pt_int[j, 1]], o0[pt_int[j, 2]], o0[pt_int[j, 3]],
                                pt_real[j, 0], pt_real[j, 1], pt_real[j, 2], cstate[j, 1],
                                c_e, mu, k_lin, v_reg, speed_ev)
                    if has_d:
                        # the feed-through sees the new forces
                        for r in range(nout):
                            o0[r] = _dot(Cout[r], z) + _dot(Dout[r], f)
                    for k in range(m):
                        fdot[k] = 0.0
                    cap = unit_total
                    hinted = False
                    ev_stop = pos      # -> limit 1: the same unit again
                    switched = True
                    continue
            # ---- accept
            for i in range(N):
                z[i] = z1[i]
            for r in range(hi_row):
                o0[r] = o1[r]
            for k in range(m):
                fdot[k] = (f1[k] - f[k]) / tau
                f[k] = f1[k]
            pos += size
        step_counter[0] += 1
        if step_counter[0] >= steps_per_sample:
            step_counter[0] = 0
            if n_rec < rec.shape[0]:
                for r in range(Crec.shape[0]):
                    orec[r] = _dot(Crec[r], z)
                    if has_drec:
                        orec[r] += _dot(Drec[r], f)
                for c in range(rec_inv.shape[0]):
                    rec[n_rec, c] = orec[rec_inv[c]]
                for j in range(P):
                    rec_force[n_rec, 2 * j] = -f[2 * j + 1]
                    rec_force[n_rec, 2 * j + 1] = f[2 * j]
                    rec_flag[n_rec, j] = cstate[j, 0]
                n_rec += 1
    stats[STAT_FP_FAILURES] += n_fp_fail
    stats[STAT_FP_MAX] = fp_max
    stats[STAT_FP_TOTAL] += n_fp
    stats[STAT_SUBSTEPS] += n_sub
    return n_rec, n_pc, n_ev

