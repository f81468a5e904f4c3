"""FE model and modal analysis against ROSS and against physics."""
import numpy as np
import pytest

from rotor_rub_sim.core.fe import RotorModel, shaft_element
from rotor_rub_sim.core.frequency import steady_state, unbalance_response
from rotor_rub_sim.core.modal import campbell, critical_speeds, modes
from rotor_rub_sim.core.params import apply_overrides, table1_params

# ROSS 2.3.0 on the same rotor (shear off, rotary inertia and gyroscopics on), rad/s
ROSS_0 = [409.9, 409.9, 539.0, 539.0, 1401.4, 1401.4]
ROSS_250 = [(396.7, "backward"), (422.4, "forward"), (528.0, "backward"),
            (548.7, "forward"), (1283.4, "backward"), (1531.6, "forward")]


@pytest.fixture(scope="module")
def model():
    return RotorModel.from_params(table1_params())


def test_matrices_symmetric_and_gyro_skew(model):
    """Mass and stiffness symmetric positive (semi)definite; gyroscopic skew-symmetric."""
    assert np.allclose(model.M, model.M.T) and np.all(np.linalg.eigvalsh(model.M) > 0)
    assert np.allclose(model.K, model.K.T) and np.all(np.linalg.eigvalsh(model.K) > -1e-6)
    assert np.allclose(model.G, -model.G.T)
    assert model.ndof == 16


def test_shaft_element_mass_is_total_mass():
    """Translational mass matrix sums to rho A l (rigid translation)."""
    E, rho, R, r, l = 2e11, 7850.0, 0.02, 0.012, 0.3
    me, _, ke = shaft_element(l, E, rho, R, r)
    w = np.array([1.0, 0.0, 1.0, 0.0])
    trans = rho * np.pi * (R**2 - r**2) * l
    assert w @ me @ w == pytest.approx(trans, rel=1e-12)
    assert np.allclose(ke @ w, 0.0)  # rigid motion is strain free


def test_natural_frequencies_match_ross_at_rest(model):
    """ROSS 2.3.0 modes at 0 rad/s, within 0.5 %."""
    f = [m.frequency for m in modes(model, 0.0, 6)]
    assert np.allclose(f, ROSS_0, rtol=5e-3)


def test_natural_frequencies_and_whirl_match_ross_at_250(model):
    """ROSS 2.3.0 modes at 250 rad/s with whirl direction, within 0.5 %."""
    ms = modes(model, 250.0, 6)
    for m, (f, whirl) in zip(ms, ROSS_250):
        assert m.frequency == pytest.approx(f, rel=5e-3)
        assert m.whirl == whirl


def test_forward_branches_rise_backward_fall(model):
    """Campbell diagram: gyroscopic stiffening of forward whirl (spec sign check)."""
    cd = campbell(model, [0.0, 200.0, 400.0, 600.0], 6)
    for k in range(6):
        whirls = set(cd["whirl"][1:, k])
        assert len(whirls) == 1
        d = np.diff(cd["frequency"][1:, k])
        assert np.all(d > 0) if whirls == {"forward"} else np.all(d < 0)


def test_critical_speeds(model):
    """First two forward critical speeds are the crossings of the 1X line (table1: 431, 559)."""
    cs = critical_speeds(model, 2)
    assert cs == pytest.approx([431.1, 559.2], abs=0.2)
    for c, k in zip(cs, (0, 1)):
        fwd = [m.frequency for m in modes(model, c) if m.whirl == "forward"]
        assert fwd[k] == pytest.approx(c, rel=1e-6)


def test_unbalance_excites_forward_whirl_only(model):
    """Isotropic rotor: an unbalance (forward force) gives a circular forward orbit."""
    U = unbalance_response(model, 300.0)
    for name in ("compressor", "turbine"):
        ix, iy = model.disc_dofs(name)
        fwd = abs(U[ix] + 1j * U[iy]) / 2
        bwd = abs(np.conj(U[ix]) + 1j * np.conj(U[iy])) / 2
        assert bwd < 1e-9 * fwd


def test_frequency_response_solves_the_equation_of_motion(model):
    """u = Re(U e^{i W t}) satisfies M u'' + (C + W G) u' + K u = unbalance load."""
    W = 350.0
    t = np.linspace(0, 0.05, 7)
    u, v = steady_state(model, W, t)
    U = unbalance_response(model, W)
    a = np.real(-(W**2) * U[None, :] * np.exp(1j * W * t)[:, None])
    load = np.real(model.unbalance_loads()[None, :] * W**2 * np.exp(1j * W * t)[:, None])
    res = a @ model.M.T + v @ (model.C + W * model.G).T + u @ model.K.T - load
    assert np.abs(res).max() < 1e-9 * np.abs(load).max()


def test_mesh_refinement_converges(model):
    """First four modes converge with elements per segment (3, 12, 24 elements)."""
    f = [np.array([m.frequency for m in modes(RotorModel.from_params(table1_params(), n),
                                              250.0, 6)]) for n in (1, 4, 8)]
    assert np.all(np.abs(f[1] - f[2]) <= np.abs(f[0] - f[2]) + 1e-9)
    assert np.allclose(f[1][:4], f[2][:4], rtol=1e-4)


def test_supports_set_the_first_mode():
    """Softer supports lower the first natural frequency."""
    soft = apply_overrides(table1_params(), {"supports.0.stiffness": 1.5e6,
                                              "supports.1.stiffness": 1.5e6})
    f_soft = modes(RotorModel.from_params(soft), 0.0, 1)[0].frequency
    assert f_soft < 409.9 * 0.8


def test_critical_speeds_scan_equals_a_full_scan_of_each_branch(model):
    """critical_speeds scans the grid once for every branch and stops when all have
    crossed: the same brackets, so the same roots, as scanning the whole grid branch by
    branch (written out here)."""
    from scipy.optimize import brentq
    grid = np.linspace(0.0, 3000.0, 200)

    def branch(s, k):
        return [m.frequency for m in modes(model, s) if m.whirl == "forward"][:k + 1][-1] - s

    want = []
    for k in range(3):
        g = [branch(s, k) for s in grid]
        for a, b, ga, gb in zip(grid[:-1], grid[1:], g[:-1], g[1:]):
            if ga > 0 >= gb:
                want.append(brentq(lambda s: branch(s, k), a, b, xtol=1e-9))
                break
    assert critical_speeds(model, 3, 3000.0) == want


def test_damping_ratio_sign_and_growth_rate_agree(model):
    """Damped supports: every mode decays, 0 < zeta < 1, and growth_rate is the largest
    Re(lambda) = -zeta omega / sqrt(1 - zeta^2) of those modes (negative); undamped
    supports (and no other damping): zeta = 0 to round-off."""
    from rotor_rub_sim.core.modal import growth_rate
    for speed in (0.0, 300.0, 800.0):
        ms = modes(model, speed)
        assert all(0.0 < m.damping_ratio < 1.0 for m in ms)
        rate, mode = growth_rate(model, speed)
        re = [-m.damping_ratio * m.frequency / np.sqrt(1 - m.damping_ratio**2) for m in ms]
        assert rate == pytest.approx(max(re), rel=1e-9) and rate < 0
        assert mode.frequency == pytest.approx(ms[int(np.argmax(re))].frequency, rel=1e-9)
    p = apply_overrides(table1_params(), {"supports.0.damping": 0.0, "supports.1.damping": 0.0})
    free = RotorModel.from_params(p)
    assert all(abs(m.damping_ratio) < 1e-9 for m in modes(free, 300.0))


def test_critical_speeds_default_is_the_first_two(model):
    assert critical_speeds(model) == pytest.approx(critical_speeds(model, 2), rel=1e-12)
    assert len(critical_speeds(model)) == 2


def test_growth_rate_counts_whirl_roots_only():
    """Very soft, heavily damped supports (1e4 N/m, 1e6 N s/m): at standstill the rigid-body
    pairs are overdamped, real roots near -k/c = -0.01 /s that decay slower than any whirl
    mode, and growth_rate leaves them out (whirl modes only, as documented); spinning at
    300 rad/s the gyroscopic moments turn such a pair into a precession of a few
    micro-rad/s, which is a whirl root and counts."""
    from rotor_rub_sim.core.modal import growth_rate
    p = apply_overrides(table1_params(), {"supports.0.damping": 1e6, "supports.1.damping": 1e6,
                                          "supports.0.stiffness": 1e4,
                                          "supports.1.stiffness": 1e4})
    soft = RotorModel.from_params(p)
    lam = np.linalg.eigvals(soft.state_matrix(0.0))
    real = lam[np.abs(lam.imag) <= 1e-6]
    whirl = lam[lam.imag > 1e-6]
    assert real.real.max() == pytest.approx(-0.01, rel=1e-5)
    assert real.real.max() > whirl.real.max()
    rate, mode = growth_rate(soft, 0.0)
    assert rate == pytest.approx(whirl.real.max(), rel=1e-9) and mode.frequency > 1.0
    lam = np.linalg.eigvals(soft.state_matrix(300.0))
    slow = lam[(lam.imag > 1e-6) & (lam.imag < 1e-3)]
    assert len(slow) and np.abs(lam).max() > 1e6
    rate, mode = growth_rate(soft, 300.0)
    assert rate == pytest.approx(slow.real.max(), rel=1e-9)
    assert rate == pytest.approx(-0.01, rel=1e-5) and 1e-6 < mode.frequency < 1e-3


def test_disc_receptance_static_limit_and_the_simulated_contact_forces():
    """The discs' receptance: at omega 0 its y-y block is the static compliance; through
    it the 2X of the disc probes of a simulated rub (both convex points, first-pass and
    table1 rotors) gives back the 2X of the simulator's own contact forces (normal along
    -y, friction along +x; zero at a point not touching) to 1 % of the largest normal 2X: the contact is a force external to
    the linear rotor, so U_2 = H(2 Omega) F_2 exactly for a periodic motion."""
    import math
    from rotor_rub_sim.core.frequency import disc_receptance, receptance_of
    from rotor_rub_sim.core.params import first_pass_params
    from rotor_rub_sim.core.simulator import Simulator
    m = RotorModel.from_params(table1_params())
    h0 = disc_receptance(m, 0.0, 0.0)
    np.testing.assert_allclose(h0[np.ix_([1, 3], [1, 3])].real, m.disc_y_compliance(),
                               rtol=1e-9)
    np.testing.assert_allclose(receptance_of(m)(250.0, 500.0), disc_receptance(m, 250.0, 500.0))
    for params, speed in ((first_pass_params(), 400.0), (table1_params(), 300.0)):
        sim = Simulator(params, speed, 10_000.0)
        rev = 2 * math.pi / speed * 10_000.0
        sim.advance(int(150 * rev), record=False)
        b = sim.advance(int(round(40 * rev)))
        ph = np.exp(-2j * b.theta)
        u2 = 2 * np.mean(b.probes[:, [0, 1, 6, 7]] * ph[:, None], axis=0)
        f2 = np.linalg.solve(disc_receptance(sim.model, speed, 2 * speed), u2)
        n2 = 2 * np.mean(b.normal * ph[:, None], axis=0)
        t2 = 2 * np.mean(b.friction * ph[:, None], axis=0)
        scale = np.abs(n2).max()
        assert scale > 5.0                                  # a rub, 2X of several N
        for j, cp in enumerate(params["contact"]["convex_points"]):
            d = ("compressor", "turbine").index(cp["disc"])
            assert abs(-f2[2 * d + 1] - n2[j]) < 0.01 * scale
            assert abs(f2[2 * d] - t2[j]) < 0.01 * scale
