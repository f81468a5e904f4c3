"""Every contact law and the paper's Eq. 2 against values worked out by hand.

Common inputs (chosen so the arithmetic is exact): penetration delta = 1e-6 m, so
delta^1.5 = 1e-9; k_h = 1e9 N/m^1.5, so k_h delta^1.5 = 1 N; delta_dot = 0.02 m/s
against an impact velocity v0 = 0.04 m/s (ratio 1/2); restitution c_e = 0.5.
"""
import numpy as np
import pytest

from rotor_rub_sim.core.contact import NAMES, get_law, hertz_stiffness, law_id
from rotor_rub_sim.core.contact.dispatch import normal_force as dispatched
from rotor_rub_sim.core.kernel import _point_force
from rotor_rub_sim.core.params import ParamError, apply_overrides, default_params
from rotor_rub_sim.core.simulator import Simulator

D, DDOT, V0, KH, CE, KLIN = 1e-6, 0.02, 0.04, 1e9, 0.5, 2e6
CLEAR = 3e-6          # so y = clearance + delta = 4e-6 and y^1.5 = 8e-9
Y = CLEAR + D

# law: force at the common inputs, by hand
HAND = {
    # 1 * [1 + 3 (1 - 0.25) (1/2) / 4] = 1 + 0.28125
    "lankarani_nikravesh": 1.28125,
    # k_h y^1.5 = 8 N, times the same bracket
    "lankarani_nikravesh_printed": 8 * 1.28125,
    # 1 * [1 + 3 (1 - 0.5) (1/2) / 2] = 1 + 0.375
    "hunt_crossley": 1.375,
    # 1 * [1 + 8 (1 - 0.5) (1/2) / (5 * 0.5)] = 1 + 0.8
    "flores": 1.8,
    # 2e6 N/m * 1e-6 m
    "piecewise_linear": 2.0,
}


def force(law, delta=D, ddot=DDOT, y=None, v0=V0, kh=KH, ce=CE, klin=KLIN):
    y = CLEAR + delta if y is None else y
    return get_law(law).normal_force(delta, ddot, y, v0, kh, ce, klin)


@pytest.mark.parametrize("law", sorted(HAND))
def test_force_at_hand_computed_point(law):
    assert force(law) == pytest.approx(HAND[law], rel=1e-12)
    assert dispatched(law_id(law), D, DDOT, Y, V0, KH, CE, KLIN) == pytest.approx(HAND[law],
                                                                                rel=1e-12)


@pytest.mark.parametrize("law", sorted(HAND))
@pytest.mark.parametrize("delta", [0.0, -1e-9, -1e-3])
def test_no_force_out_of_contact(law, delta):
    """At and below zero penetration no law pushes (the printed law included, although
    y > 0 there)."""
    assert force(law, delta=delta, y=CLEAR + delta) == 0.0


@pytest.mark.parametrize("law,sign_change", [
    # the bracket vanishes at delta_dot / v0 = -4 / (3 (1 - c_e^2)) = -16/9 (LN),
    # -2 / (3 (1 - c_e)) = -4/3 (HC), -5 c_e / (8 (1 - c_e)) = -5/8 (Flores)
    ("lankarani_nikravesh", -16 / 9), ("lankarani_nikravesh_printed", -16 / 9),
    ("hunt_crossley", -4 / 3), ("flores", -5 / 8)])
def test_dissipative_laws_clamp_at_zero_on_fast_separation(law, sign_change):
    """Just before the bracket's sign change the force is small and positive; past it
    the law gives 0, never a pull."""
    before = force(law, ddot=V0 * sign_change * 0.999)
    after = force(law, ddot=V0 * sign_change * 1.001)
    scale = 8.0 if law.endswith("printed") else 1.0
    assert 0.0 < before < 2e-3 * scale
    assert after == 0.0


@pytest.mark.parametrize("law", ["lankarani_nikravesh", "hunt_crossley", "flores"])
def test_perfect_restitution_is_pure_hertz(law):
    """c_e = 1: no damping, F = k_h delta^1.5 whatever the rate."""
    for ddot in (-0.5, 0.0, 0.3):
        assert force(law, ddot=ddot, ce=1.0) == pytest.approx(1.0, rel=1e-12)


@pytest.mark.parametrize("law", ["lankarani_nikravesh", "hunt_crossley", "flores"])
def test_damping_scales_with_rate_over_impact_velocity(law):
    """Halving v0 doubles the damping part; the elastic part is k_h delta^1.5 (1 N)."""
    elastic = force(law, ddot=0.0)
    assert elastic == pytest.approx(1.0, rel=1e-12)
    damping = force(law) - elastic
    assert force(law, v0=V0 / 2) - elastic == pytest.approx(2 * damping, rel=1e-12)
    assert force(law, delta=4 * D, y=CLEAR + 4 * D) == pytest.approx(8 * HAND[law], rel=1e-12)


def test_printed_law_jumps_at_first_touch_penetration_law_does_not():
    """At delta -> 0+ the printed Eq. 1 gives k_h clearance^1.5 (the jump), the
    penetration form gives 0."""
    tiny = 1e-15
    assert force("lankarani_nikravesh", delta=tiny, ddot=0.0) == pytest.approx(0.0, abs=1e-12)
    assert force("lankarani_nikravesh_printed", delta=tiny, ddot=0.0) == pytest.approx(
        KH * CLEAR**1.5, rel=1e-6)


def test_piecewise_linear_ignores_rate_restitution_and_hertz():
    assert force("piecewise_linear", ddot=-5.0, ce=0.1, kh=1.0) == pytest.approx(2.0, rel=1e-12)


def test_law_ids_follow_the_table():
    assert set(NAMES) == set(HAND)
    for i, name in enumerate(NAMES):
        assert law_id(name) == i
    with pytest.raises(ValueError, match="contact.law = 'hertz'"):
        get_law("hertz")


# ---- Eq. 2 ---------------------------------------------------------------------------
def test_hertz_equal_bodies_by_hand():
    """E1 = E2 = 3e9, nu = 0, R1 = R2 = 2e-4: E* = E / 2, R_eff = 1e-4, sqrt = 1e-2,
    k_h = 4/3 * 1.5e9 * 1e-2 = 2e7 N/m^1.5."""
    assert hertz_stiffness(3e9, 0.0, 3e9, 0.0, 2e-4, 2e-4) == pytest.approx(2e7, rel=1e-12)


def test_hertz_unequal_bodies_by_hand():
    """E1 = 2e11, nu1 = 0.3, E2 = 1e11, nu2 = 0: (1 - nu^2)/E = 4.55e-12 + 1e-11 = 1.455e-11;
    R1 = 3e-4, R2 = 6e-4: R_eff = 1.8e-7 / 9e-4 = 2e-4, sqrt = 0.01414213562;
    k_h = 4 / (3 * 1.455e-11) * 0.01414213562 = 1.2959574e9 N/m^1.5. Swapping the bodies'
    moduli (a common slip) gives 1.3373e9."""
    k = hertz_stiffness(2e11, 0.3, 1e11, 0.0, 3e-4, 6e-4)
    assert k == pytest.approx(4 / (3 * 1.455e-11) * 2e-4**0.5, rel=1e-12)
    assert k == pytest.approx(1.2959574e9, rel=1e-7)
    assert hertz_stiffness(1e11, 0.0, 2e11, 0.3, 6e-4, 3e-4) == pytest.approx(k, rel=1e-12)


def test_hertz_of_the_paper_rig():
    """Coating 7e10 Pa, nu 0.3 on both sides, disc R1 = 0.125 m, convex point 1.27e-4 m:
    E* = 7e10 / (2 * 0.91) = 3.8462e10, R_eff = 1.26871e-4 m, k_h = 5.7763e8 N/m^1.5."""
    assert hertz_stiffness(7e10, 0.3, 7e10, 0.3, 0.125, 1.27e-4) == pytest.approx(5.7763e8,
                                                                                 rel=1e-4)


# ---- friction and the impact-velocity floor ------------------------------------------
@pytest.mark.parametrize("slip,factor", [(3e-6, 1.0), (1e-6, 1.0), (5e-7, 0.5), (0.0, 0.0),
                                         (-2.5e-7, -0.25), (-1e-6, -1.0), (-0.2, -1.0)])
def test_coulomb_friction_and_its_regularisation(slip, factor):
    """F_x = -mu F_N sign(v) with v = x' - Omega R; linear below v_reg = 1e-6 m/s.
    mu = 0.2, F_N = 1.28125 N (the LN hand value), Omega R = 400 * 0.125 = 50 m/s."""
    fx, fy = _point_force(0, Y, DDOT, 50.0 + slip, CLEAR, KH, 0.125, V0, CE, 0.2, KLIN, 1e-6,
                          400.0)
    assert fy == pytest.approx(-1.28125, rel=1e-12)
    assert fx == pytest.approx(-0.2 * 1.28125 * factor, rel=1e-6, abs=1e-15)


def _touch(v_up):
    """A simulator whose compressor disc sits just below its convex point moving up at
    v_up (m/s), advanced until the first onset; returns (event y-velocity, stored v0)."""
    p = apply_overrides(default_params(), {"contact.convex_points.1.enabled": False,
                                           "discs.compressor.eccentricity": 0.0,
                                           "discs.turbine.eccentricity": 0.0})
    sim = Simulator(p, 300.0, initial="rest")
    n = sim.model.ndof
    iy = sim.model.disc_dofs("compressor")[1]
    # the static deflection shape under a load at the disc (a smooth shape: a single
    # displaced DOF would start the stiff FE modes ringing)
    shape = np.linalg.solve(sim.model.K, np.eye(n)[iy])
    shape /= shape[iy]
    sim.set_state(shape * (2e-5 - 1e-12), shape * v_up)
    for _ in range(200):
        blk = sim.advance(1)
        if len(blk.events):
            return blk.events[0][3], sim.cstate[0, 1]
    raise AssertionError("no onset")


def test_impact_velocity_is_the_velocity_at_first_touch():
    v_event, v0 = _touch(0.01)
    assert v_event == pytest.approx(0.01, rel=2e-2)
    assert v0 == v_event


def test_impact_velocity_floored_for_a_graze():
    """A touch at 2e-5 m/s (below the default floor 1e-4 m/s) stores the floor."""
    v_event, v0 = _touch(2e-5)
    assert 0 < v_event < 1e-4
    assert v0 == pytest.approx(1e-4, rel=1e-12)


def test_initial_penetration_starts_in_contact_with_the_floor():
    p = default_params()
    sim = Simulator(p, 300.0, initial="rest")
    n = sim.model.ndof
    u, v = np.zeros(n), np.zeros(n)
    u[sim.model.disc_dofs("compressor")[1]] = 2e-5 + 1e-7
    v[sim.model.disc_dofs("compressor")[1]] = -0.01     # moving away: floored
    u[sim.model.disc_dofs("turbine")[1]] = 2e-5 + 1e-7
    v[sim.model.disc_dofs("turbine")[1]] = 0.003
    sim.set_state(u, v)
    assert sim.cstate[0].tolist() == [1.0, 1e-4]
    assert sim.cstate[1].tolist() == [1.0, 0.003]


def test_floor_must_be_positive():
    with pytest.raises(ParamError, match="contact.impact_velocity_floor"):
        apply_overrides(default_params(), {"contact.impact_velocity_floor": 0.0})
