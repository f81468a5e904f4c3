"""The kernel (``core.kernel.run_segment``, interpreted) on point masses against walls,
whose motion has a closed form (test/independent/masses.py: the tables from SciPy's
block exponential, no package code).

Two points: point 0's mass rests on its springs pressed into its wall (clearance < 0),
in contact at its equilibrium from the start; point 1's mass flies freely at speed v
into its wall (piecewise-linear law k_lin), bounces off in pi / w with friction pushing
it along x (slip x' - Omega R < 0 throughout), and flies away. What is checked: the
event log (times to the located unit, kinds, velocities), the episode's impact velocity
and its floor, the motion and forces in and out of contact, the resting point left
exactly at rest by the other point's mode switches, the recorded rows and samples, the
Poincare sections (times, states with the sub-unit remainder) and the sub-step count.
"""
import math

import numpy as np
import pytest
from independent.masses import Masses

from rotor_rub_sim.core.contact import law_id
from rotor_rub_sim.core.kernel import run_segment
from rotor_rub_sim.core.slots import (STAT_EVENTS, STAT_FP_FAILURES, STAT_FP_MAX, STAT_FP_TOTAL,
                                      STAT_SUBSTEPS)

# the interpreted function even where another test built numba's dispatchers
RUN = getattr(run_segment, "py_func", run_segment)
LAW = law_id("piecewise_linear")
V = 0.05              # m/s, point 1's approach speed
Y1 = -3.3e-7          # m, point 1's start
C1 = 1e-4             # m, point 1's clearance: it touches at t = (C1 - Y1) / V = 2.0066 ms
K_LIN = 1e6           # N/m; w = 1000 rad/s with m = 1 kg: pi ms in contact
MU = 0.2
C0, KY0 = -1e-4, 1e6  # point 0: pressed into its wall, equilibrium y = k_lin C0 / (ky + k_lin)
Y0_EQ = K_LIN * C0 / (KY0 + K_LIN)
OMEGA = 2 * np.pi * 1000.0   # shaft: 1 ms a turn (sections in and out of contact)
PHASE = 0.3


def _system(**kw):
    args = dict(mass=(1.0, 1.0), kx=(1e6, 0.0), ky=(KY0, 0.0), clearance=(C0, C1),
                radius=(0.0, 0.01), speed=OMEGA, k_lin=K_LIN, mu=MU)
    args.update(kw)
    return Masses(**args)


def _run(sys_, z, n_steps, steps_per_sample=2, in_contact=(1.0, 0.0), target=PHASE, law=LAW,
         rows=(None, 64, 64)):
    """run_segment from t = 0, theta = 0 over n_steps main steps; what it returns and
    leaves in its arrays (rows: of the sample, section and event buffers; None: every
    sample)."""
    k = sys_.kernel_inputs()
    n, P = sys_.ndof, sys_.P
    N, m = 2 * n + 2, 2 * P
    z = np.array(z, float)
    f = np.zeros(m)
    cstate = np.array([[c, sys_.v_floor] for c in in_contact])
    for j in range(P):
        if cstate[j, 0]:
            f[2 * j + 1] = -sys_.k_lin * (z[2 * j + 1] - sys_.clearance[j])
    n_rec = n_steps // steps_per_sample if rows[0] is None else rows[0]
    out = dict(rec=np.zeros((n_rec, 2 * n)), rec_force=np.zeros((n_rec, 2 * P)),
               rec_flag=np.zeros((n_rec, P)), pc_buf=np.zeros((rows[1], N)),
               pc_t=np.zeros(rows[1]), ev_buf=np.zeros((rows[2], 5)),
               stats=np.zeros(5, np.int64))
    next_target = np.array([target])
    step_counter = np.zeros(1, np.int64)
    fdot = np.zeros(m)
    counts = RUN(law, 0, n_steps, steps_per_sample, sys_.levels, sys_.h, z, f, cstate, 0.0,
                 0.0, sys_.speed, 0.0, next_target, 0, k["Phi"], k["GdT"], k["G1T"],
                 k["Cout"], k["Dout"], k["CG1"], k["pt_int"], k["pt_real"], k["glob"],
                 k["Crec"], k["Drec"], k["rec_inv"], k["Tz"], k["Rz"], out["rec"],
                 out["rec_force"], out["rec_flag"], 0, out["pc_buf"], out["pc_t"], 0,
                 out["ev_buf"], 0, out["stats"], step_counter, fdot,
                 np.array([0, 0, 0, m], np.int64), np.zeros(22), np.zeros((2, 4), np.int64),
                 np.zeros(12))
    out.update(n_rec=counts[0], n_pc=counts[1], n_ev=counts[2], z=z, f=f, cstate=cstate,
               next_target=next_target[0], step_counter=step_counter[0])
    out["t"] = np.arange(1, counts[0] + 1) * steps_per_sample * sys_.h
    return out


def _start(y1=Y1, v=V):
    """x0, y0 (at rest on the wall), x1, y1 (flying at v) and the shaft at theta = 0."""
    return [0.0, Y0_EQ, 0.0, y1, 0.0, 0.0, 0.0, v, 1.0, 0.0]


def _bounce(t):
    """Point 1's closed form: (x, y, x', y', normal force) at times t."""
    w = math.sqrt(K_LIN / 1.0)
    t_on = (C1 - Y1) / V
    t_off = t_on + np.pi / w
    s = np.clip(t - t_on, 0.0, np.pi / w)
    inside = (t > t_on) & (t < t_off)
    after = np.maximum(t - t_off, 0.0)
    y = np.where(t <= t_on, Y1 + V * t, np.where(inside, C1 + V / w * np.sin(w * s),
                                                  C1 - V * after))
    yd = np.where(t <= t_on, V, np.where(inside, V * np.cos(w * s), -V))
    x = MU * V * (s - np.sin(w * s) / w) + 2 * MU * V * after
    xd = np.where(t >= t_off, 2 * MU * V, MU * V * (1 - np.cos(w * s)))
    fn = np.where(inside, K_LIN * V / w * np.sin(w * s), 0.0)
    return x, y, xd, yd, fn, t_on, t_off


@pytest.fixture(scope="module")
def bounce():
    sys_ = _system()
    return sys_, _run(sys_, _start(), 620)


def test_the_bounce_logs_one_onset_and_one_separation_at_the_located_units(bounce):
    """Onset: the unit (h / 2^levels) that contains the exact touch, its start logged,
    with the approach velocity (free flight: exact) and the gap there (<= 0); separation
    at pi / w later with the leaving velocity; nothing for the resting point."""
    sys_, r = bounce
    unit = sys_.h / 2**sys_.levels
    *_, t_on, t_off = _bounce(np.zeros(1))
    assert r["n_ev"] == 2 and r["stats"][STAT_EVENTS] == 2
    on, off = r["ev_buf"][0], r["ev_buf"][1]
    assert (on[1], on[2], off[1], off[2]) == (1.0, 1.0, 1.0, 0.0)
    assert t_on - unit * (1 + 1e-9) < on[0] <= t_on * (1 + 1e-12)
    assert on[3] == pytest.approx(V, rel=1e-12)
    assert on[4] == pytest.approx(V * (on[0] - t_on), rel=1e-6, abs=1e-18)
    assert -V * unit <= on[4] <= 0.0
    assert off[0] == pytest.approx(t_off, abs=1e-3 * np.pi / 1000.0)
    assert off[3] == pytest.approx(-V, rel=1e-4)
    assert 0.0 <= off[4] <= V * unit * 1.01
    assert r["stats"][STAT_FP_FAILURES] == 0


def test_the_episode_keeps_its_impact_velocity_raised_to_the_floor():
    """cstate's impact velocity: the approach velocity at the touch, or the floor where
    that is smaller (the point is out of contact again at the end, the value kept)."""
    for floor, want in ((1e-4, V), (0.2, 0.2)):
        r = _run(_system(v_floor=floor), _start(y1=9e-5), 60)
        assert r["n_ev"] == 1 and r["cstate"][1, 0] == 1.0
        assert r["cstate"][1, 1] == pytest.approx(want, rel=1e-12)
        assert tuple(r["cstate"][0]) == (1.0, floor)   # point 0: no switch, as set


def test_the_bouncing_mass_follows_the_closed_form(bounce):
    """Samples every second step: point 1's (x, y, x', y') against the closed form (in
    contact to 1e-4 of its scale: the ETD2 error at w h = 0.01), exact in free flight
    before the touch; leaves at -v with x' = 2 mu v (the friction impulse mu 2 m v)."""
    sys_, r = bounce
    x, y, xd, yd, fn, t_on, t_off = _bounce(r["t"])
    rec = r["rec"]
    assert len(rec) == 310 and np.allclose(r["t"][[0, -1]], [2e-5, 6.2e-3], rtol=1e-12)
    free = r["t"] < t_on - 1e-5
    assert np.allclose(rec[free, 3], y[free], rtol=0, atol=1e-17)
    assert np.allclose(rec[free, 7], V, rtol=1e-13, atol=0)
    assert np.abs(rec[:, 3] - y).max() < 1e-4 * V / 1000.0
    assert np.abs(rec[:, 7] - yd).max() < 1e-4 * V
    assert np.abs(rec[:, 2] - x).max() < 1e-4 * MU * V / 1000.0
    assert np.abs(rec[:, 6] - xd).max() < 1e-4 * MU * V
    assert rec[-1, 7] == pytest.approx(-V, rel=1e-4)
    assert rec[-1, 6] == pytest.approx(2 * MU * V, rel=1e-4)
    assert r["z"][7] == rec[-1, 7] and r["step_counter"] == 0


def test_recorded_forces_and_flags_are_the_laws_at_each_sample(bounce):
    """rec_force per point (normal, friction): point 1's normal k_lin delta of the closed
    form, its friction +mu times it (the slip is negative); point 0's k_lin times its
    equilibrium penetration and no friction (no slip); the in-contact flags."""
    sys_, r = bounce
    *_, fn, t_on, t_off = _bounce(r["t"])
    F = r["rec_force"]
    assert np.abs(F[:, 2] - fn).max() < 1e-4 * fn.max()
    assert np.allclose(F[:, 3], MU * F[:, 2], rtol=1e-12, atol=0)
    assert np.allclose(F[:, 0], K_LIN * (Y0_EQ - C0), rtol=1e-12) and np.all(F[:, 1] == 0.0)
    inside = (r["t"] > t_on + 1e-5) & (r["t"] < t_off - 1e-5)
    near = (np.abs(r["t"] - t_on) < 1e-5) | (np.abs(r["t"] - t_off) < 1e-5)
    assert np.all(r["rec_flag"][:, 0] == 1.0)
    assert np.all(r["rec_flag"][inside, 1] == 1.0)
    assert np.all(r["rec_flag"][~inside & ~near, 1] == 0.0)
    assert inside.sum() > 100


def test_a_point_resting_in_contact_stays_at_rest_through_the_other_point_s_events(bounce):
    """Point 0 sits at its equilibrium in contact (its springs and the wall balance), so
    its force is constant and the exact step keeps it there to round-off, whatever the
    other point does: each mode switch restarts the forces of every point in contact
    (a switch that dropped point 0's force for one unit would set it oscillating)."""
    sys_, r = bounce
    rec = r["rec"]
    assert r["n_ev"] == 2
    assert np.abs(rec[:, 1] - Y0_EQ).max() < 1e-12 * abs(Y0_EQ)
    assert np.abs(rec[:, 5]).max() < 1e-12
    assert np.all(rec[:, [0, 4]] == 0.0)
    assert r["f"][1] == pytest.approx(-K_LIN * (Y0_EQ - C0), rel=1e-12)


def test_the_mirrored_pair_keeps_the_resting_point_1_at_rest_through_point_0_s_events():
    """The same with the roles swapped (point 1 at rest in contact, point 0 bouncing): a
    mode switch restarts the forces of point 1's slots too (kernel@main10: a force
    written to another point's slot, for the unit after the switch, moved only point 1)."""
    sys_ = _system(kx=(0.0, 1e6), ky=(0.0, KY0), clearance=(C1, C0), radius=(0.01, 0.0))
    r = _run(sys_, [0.0, Y1, 0.0, Y0_EQ, 0.0, V, 0.0, 0.0, 1.0, 0.0], 620,
             in_contact=(0.0, 1.0))
    rec = r["rec"]
    assert r["n_ev"] == 2
    assert np.abs(rec[:, 3] - Y0_EQ).max() < 1e-12 * abs(Y0_EQ)
    assert np.abs(rec[:, 7]).max() < 1e-12
    assert np.all(rec[:, [2, 6]] == 0.0)
    assert r["f"][3] == pytest.approx(-K_LIN * (Y0_EQ - C0), rel=1e-12)
    assert r["f"][2] == 0.0
    # and point 0 bounces as point 1 did (the closed form, mirrored)
    x, y, xd, yd, fn, t_on, t_off = _bounce(r["t"])
    assert np.abs(rec[:, 1] - y).max() < 1e-9


def test_poincare_sections_are_at_the_shaft_phase_with_the_state_there(bounce):
    """Sections at theta = 0.3 + 2 pi k: times exact; positions carried from the unit's
    start to the section by the velocity (exact in free flight before the touch, to the
    integrator's error after it), velocities and the angle states as at the unit's start
    (one unit before at most); the next target 2 pi past the last section."""
    sys_, r = bounce
    unit = sys_.h / 2**sys_.levels
    n = r["n_pc"]
    theta = PHASE + 2 * np.pi * np.arange(n)
    assert n == int((OMEGA * 6.2e-3 - PHASE) / (2 * np.pi)) + 1 == 7
    assert np.allclose(r["pc_t"][:n], theta / OMEGA, rtol=0, atol=1e-15)
    assert r["next_target"] == pytest.approx(PHASE + 2 * np.pi * n, rel=1e-15)
    pc = r["pc_buf"][:n]
    x, y, xd, yd, fn, t_on, t_off = _bounce(r["pc_t"][:n])
    free = r["pc_t"][:n] < t_on
    assert free.sum() >= 2 and (~free).sum() >= 4
    assert np.allclose(pc[free, 3], y[free], rtol=0, atol=1e-12 * C1)
    assert np.allclose(pc[:, 3], y, rtol=0, atol=1e-4 * V / 1000.0)
    assert np.allclose(pc[:, 1], Y0_EQ, rtol=1e-12) and np.all(pc[:, [0, 4]] == 0.0)
    assert np.allclose(pc[free, 7], yd[free], rtol=1e-4)
    # the angle states: those of the unit's start, not moved on
    lag = np.arctan2(np.sin(theta) * pc[:, 8] - np.cos(theta) * pc[:, 9],
                     np.cos(theta) * pc[:, 8] + np.sin(theta) * pc[:, 9])
    assert np.all(lag >= -1e-12) and np.all(lag < OMEGA * unit)
    assert np.any(lag > 0.01 * OMEGA * unit)


def _hex_digits(k):
    return sum(1 for d in np.base_repr(int(k), 16) if d != "0") if k else 0


def test_sub_steps_are_the_main_steps_plus_the_hexadecimal_pieces_of_each_section():
    """No contact (point 1 flies away from its wall, point 0 disabled): every main step is
    one sub-step, except those a section cuts at unit s: the tabled sizes j 16^d reach s
    and then the step's end in one piece per non-zero hexadecimal digit of s and of
    2^levels - s."""
    sys_ = _system(enabled=(0, 1))
    n_steps = 500
    r = _run(sys_, _start(v=-V), n_steps, in_contact=(0.0, 0.0))
    assert r["n_ev"] == 0
    units = 2**sys_.levels
    pieces = 0
    for t in r["pc_t"][:r["n_pc"]]:
        k = math.floor(t / sys_.h)
        s = math.floor((t - k * sys_.h) / (sys_.h / units))
        pieces += _hex_digits(s) + _hex_digits(units - s) - 1 if s else 0
    assert r["n_pc"] == 5
    assert r["stats"][STAT_SUBSTEPS] == n_steps + pieces
    assert np.allclose(r["rec"][:, 3], Y1 - V * r["t"], rtol=1e-12)


def test_friction_in_a_speed_ramp_follows_the_sub_step_s_speed():
    """Point 0 rests in contact with a slip x' - Omega(t) R inside the regularisation band,
    so its friction mu F_N (Omega(t) R - x') / v_reg is a damper plus a drive linear in time
    while the shaft accelerates. On its x spring the mass then moves on the straight line
    x = a + b t with k_x b = c R alpha, k_x a = c R Omega(t0) - c b (c = mu F_N / v_reg),
    which the exponential step follows exactly (its inputs are linear over each step),
    also through point 1's touch and separation meanwhile (each mode switch restarts point
    0's friction at the speed of the switch's own time). The call starts 100 steps into a
    segment begun at t0 = 0.5 s (so every speed is Omega0 + alpha (t - t0) of the absolute
    time), and its sections are where the ramped angle reaches each target."""
    R, v_reg, alpha, w0 = 1e-4, 2.0, 4.0e4, 3000.0
    sys_ = _system(radius=(R, 0.01), v_reg=v_reg)
    k = sys_.kernel_inputs()
    fn = K_LIN * (Y0_EQ - C0)
    c = MU * fn / v_reg
    b = c * R * alpha / 1e6
    t0, step0, n_steps = 0.5, 100, 500
    t_first = step0 * sys_.h
    a = (c * R * w0 - c * b) / 1e6
    z = np.array([a + b * t_first, Y0_EQ, 0.0, C1 - V * 1e-3, b, 0.0, 0.0, V, 1.0, 0.0])
    f = np.array([c * (R * (w0 + alpha * t_first) - b), -fn, 0.0, 0.0])
    cstate = np.array([[1.0, 1e-4], [0.0, 1e-4]])
    theta0 = 0.25
    th_first = theta0 + w0 * t_first + 0.5 * alpha * t_first**2
    target = np.array([th_first + 0.1])
    rec = np.zeros((n_steps, 8))
    forces = np.zeros((n_steps, 4))
    pc_buf, pc_t = np.zeros((16, 10)), np.zeros(16)
    n_rec, n_pc, n_ev = RUN(
        LAW, step0, n_steps, 1, sys_.levels, sys_.h, z, f, cstate, t0, theta0, w0, alpha,
        target, 0, k["Phi"], k["GdT"], k["G1T"], k["Cout"], k["Dout"], k["CG1"],
        k["pt_int"], k["pt_real"], k["glob"], k["Crec"], k["Drec"], k["rec_inv"], k["Tz"],
        k["Rz"], rec, forces, np.zeros((n_steps, 2)), 0, pc_buf, pc_t, 0, np.zeros((8, 5)), 0,
        np.zeros(5, np.int64), np.zeros(1, np.int64), np.zeros(4), np.array([0, 0, 0, 4]),
        np.zeros(22), np.zeros((2, 4), np.int64), np.zeros(12))
    assert (n_rec, n_ev) == (n_steps, 2)
    t_rel = (step0 + np.arange(1, n_steps + 1)) * sys_.h
    assert np.allclose(rec[:, 0], a + b * t_rel, rtol=1e-6, atol=0)
    assert np.allclose(rec[:, 4], b, rtol=1e-6, atol=0)
    assert np.allclose(forces[:, 1], c * (R * (w0 + alpha * t_rel) - b), rtol=1e-6)
    # sections: theta0 + w0 T + alpha T^2 / 2 = target + 2 pi k, T = t - t0
    th_end = theta0 + w0 * t_rel[-1] + 0.5 * alpha * t_rel[-1]**2
    want = target[0] - 2 * np.pi * n_pc + 2 * np.pi * np.arange(n_pc)
    assert n_pc == int((th_end - want[0]) / (2 * np.pi)) + 1 >= 2
    T = (-w0 + np.sqrt(w0**2 + 2 * alpha * (want - theta0))) / alpha
    assert np.allclose(pc_t[:n_pc], t0 + T, rtol=0, atol=1e-14)


def test_the_touch_costs_the_sub_steps_of_an_exact_hint(bounce):
    """The main step that holds the touch: its full sub-step is rejected (the gap crosses
    zero), the Hermite cubic of the straight free flight puts the crossing in its exact
    unit u, the step goes there in one piece per non-zero hexadecimal digit of u, takes
    that unit (rejected: the crossing is in it), switches the mode, takes the unit again
    in contact, and ends in one piece per digit of 2^levels - u - 1. Sub-steps count every
    one taken, the rejected included; the fixed point (point 0 is always in contact)
    solves once per sub-step at least."""
    sys_ = bounce[0]
    unit = sys_.h / 2**sys_.levels
    *_, t_on, t_off = _bounce(np.zeros(1))
    k = math.floor(t_on / sys_.h)
    u = math.floor((t_on - k * sys_.h) / unit)
    assert 0 < u < 2**sys_.levels - 1
    before, after = (_run(sys_, _start(), n)["stats"] for n in (k, k + 1))
    assert before[STAT_EVENTS] == 0 and after[STAT_EVENTS] == 1
    want = 1 + _hex_digits(u) + 2 + _hex_digits(2**sys_.levels - u - 1)
    assert after[STAT_SUBSTEPS] - before[STAT_SUBSTEPS] == want
    assert after[STAT_FP_TOTAL] - before[STAT_FP_TOTAL] >= want


def test_the_force_rate_predictor_makes_the_fixed_point_converge_in_two_iterations(bounce):
    """The end force of a sub-step is a fixed point with contraction k_lin tau^2 / (6 m)
    <= 1.7e-5 here; started from f + f' tau, whose error is O((w h)^2) = 1e-4 of the force,
    one iteration lands within FP_RTOL (1e-7) and the second confirms it: no solve takes
    more than two, none fails, and the resting point's (exact start) takes one."""
    sys_, r = bounce
    st = r["stats"]
    assert st[STAT_FP_MAX] == 2 and st[STAT_FP_FAILURES] == 0
    assert st[STAT_SUBSTEPS] < st[STAT_FP_TOTAL] < 2 * st[STAT_SUBSTEPS]


def test_full_buffers_keep_their_first_rows_and_the_run_goes_on_the_same(bounce):
    """Buffers of 100 samples, 2 sections and 1 event for the 620-step bounce: each keeps
    its first rows, the events are all counted, the section target moves on past every
    section, and the state at the end is the full run's."""
    sys_, full = bounce
    r = _run(sys_, _start(), 620, rows=(100, 2, 1))
    assert (r["n_rec"], r["n_pc"], r["n_ev"]) == (100, 2, 1)
    assert r["stats"][STAT_EVENTS] == 2
    assert np.array_equal(r["rec"], full["rec"][:100])
    assert np.array_equal(r["rec_force"], full["rec_force"][:100])
    assert np.array_equal(r["pc_buf"], full["pc_buf"][:2])
    assert np.array_equal(r["ev_buf"], full["ev_buf"][:1])
    assert r["next_target"] == full["next_target"]
    assert np.array_equal(r["z"], full["z"]) and np.array_equal(r["cstate"], full["cstate"])
