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
        least = ms[int(np.argmax(re))]
        assert mode.frequency == pytest.approx(least.frequency, rel=1e-9)
        # its mode is that one: the same damping ratio -Re / |lambda| and whirl
        assert mode.damping_ratio == pytest.approx(-rate / np.hypot(rate, mode.frequency),
                                                   rel=1e-9)
        assert mode.damping_ratio == pytest.approx(least.damping_ratio, rel=1e-7)
        assert mode.whirl == least.whirl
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


def _mass_scaled(f, first_critical=None):
    """Table 1 with every mass and inertia times f and the support damping times sqrt(f):
    M -> f M, G -> f G, C -> sqrt(f) C, so lambda -> lambda / sqrt(f) solves the scaled
    eigenproblem (lambda^2 f M + lambda (sqrt(f) C + Omega f G) + K with Omega -> Omega /
    sqrt(f) is f times the original at lambda sqrt(f), Omega sqrt(f)): every frequency,
    and so every critical speed, / sqrt(f), damping ratios and whirl unchanged."""
    p = table1_params()
    over = {"shaft.density": p["shaft"]["density"] * f}
    for d in ("compressor", "turbine"):
        for k in ("mass", "diametral_inertia", "polar_inertia"):
            over[f"discs.{d}.{k}"] = p["discs"][d][k] * f
    for i in (0, 1):
        over[f"supports.{i}.damping"] = p["supports"][i]["damping"] * np.sqrt(f)
    return RotorModel.from_params(apply_overrides(p, over))


def test_mass_scaling_scales_modes_and_critical_speeds(model):
    """Masses and inertias x 1/4 (damping x 1/2): frequencies and critical speeds x 2 at
    twice the speed, the same damping ratios and whirl directions (dimensional analysis)."""
    light = _mass_scaled(0.25)
    for speed in (0.0, 250.0, 600.0):
        for a, b in zip(modes(model, speed, 8), modes(light, 2 * speed, 8)):
            assert b.frequency == pytest.approx(2 * a.frequency, rel=1e-9)
            assert b.damping_ratio == pytest.approx(a.damping_ratio, rel=1e-7)
            assert b.whirl == a.whirl
    assert critical_speeds(light, 3, 6000.0) == pytest.approx(
        [2 * c for c in critical_speeds(model, 3, 3000.0)], rel=1e-9)


@pytest.mark.parametrize("first", [4999.5, 5000.5])
def test_critical_speeds_default_scan_ends_at_5000(model, first):
    """The default scan covers 0..5000 rad/s: a rotor scaled (masses, by the law above) to
    a first critical speed of 4999.5 rad/s reports it, one scaled to 5000.5 reports none
    (its second, ~6500 rad/s, is beyond the scan too)."""
    c1 = critical_speeds(model, 1)[0]
    scaled = _mass_scaled((c1 / first) ** 2)
    assert critical_speeds(scaled, 2, 8000.0)[0] == pytest.approx(first, abs=1e-6)
    want = [pytest.approx(first, abs=1e-6)] if first <= 5000.0 else []
    assert critical_speeds(scaled) == want


def test_whirl_direction_of_each_node():
    """A shape that moves one node only whirls as that node does (x = cos w t, y = sin w t
    is forward: y = -i x for e^{i w t}), at every node of a 4- and a 13-node mesh; with
    two nodes moving opposite ways, the larger orbit decides."""
    from rotor_rub_sim.core.fe import X, Y
    from rotor_rub_sim.core.modal import _whirl
    for eps in (1, 4):
        m = RotorModel.from_params(table1_params(), eps)
        nodes = m.ndof // 4
        assert nodes == 3 * eps + 1
        for j in range(nodes):
            for sign, word in ((-1j, "forward"), (1j, "backward")):
                v = np.zeros(m.ndof, complex)
                v[m.dof(j, X)], v[m.dof(j, Y)] = 1.0, sign
                assert _whirl(m, v) == word, (eps, j, word)
        first, last = 0, nodes - 1
        for big, small, word in ((last, first, "forward"), (first, last, "backward")):
            v = np.zeros(m.ndof, complex)
            v[m.dof(big, X)], v[m.dof(big, Y)] = 2.0, -2j if word == "forward" else 2j
            v[m.dof(small, X)], v[m.dof(small, Y)] = 1.0, 1j if word == "forward" else -1j
            assert _whirl(m, v) == word


@pytest.mark.parametrize("density, eps", [(7.85, 8), (0.785, 4)])
def test_growth_rate_ignores_round_off_whirl_of_stiff_models(density, eps):
    """A light shaft (7.85 or 0.785 kg/m^3), 24 or 12 elements, soft heavily damped
    supports (1e4 N/m, 1e6 N s/m): |lambda| reaches 5e9-5e10 /s, and the overdamped
    rigid-body roots near -k/c = -0.01 /s come out of the eigen-solution as near-double
    real roots, some with a round-off imaginary part (~1e-17 |lambda|max); at standstill
    there is no gyroscopic precession, so growth_rate (Im lambda above 1e-15 |lambda|max)
    sees whirl modes only, which all decay faster than 0.1 /s, and modes() lists no mode
    for those roots (only oscillatory modes, each with its conjugate: one per x-y pair of
    whirl roots)."""
    from rotor_rub_sim.core.modal import growth_rate
    p = apply_overrides(table1_params(), {"supports.0.damping": 1e6, "supports.1.damping": 1e6,
                                          "supports.0.stiffness": 1e4,
                                          "supports.1.stiffness": 1e4, "shaft.density": density})
    stiff = RotorModel.from_params(p, eps)
    lam = np.linalg.eigvals(stiff.state_matrix(0.0))
    assert np.abs(lam).max() > 5e9
    creep = lam[np.abs(lam + 0.01) < 1e-4]
    assert len(creep) >= 2 and np.all(np.abs(creep.imag) < 1e-15 * np.abs(lam).max())
    rate, mode = growth_rate(stiff, 0.0)
    assert rate < -0.1 and mode.frequency > 1.0
    ms = modes(stiff, 0.0)
    assert min(m.frequency for m in ms) > 1.0
    assert len(ms) == np.sum(lam.imag > 1.0)


def test_campbell_rows_are_the_modes_at_each_speed(model):
    """campbell's frequency, damping-ratio and whirl rows are modes() at each speed, the
    first n_modes ascending; Mode.as_dict carries the same three."""
    speeds = [0.0, 350.0, 900.0]
    cd = campbell(model, speeds, 5)
    assert np.array_equal(cd["speeds"], speeds)
    assert cd["frequency"].shape == cd["damping_ratio"].shape == cd["whirl"].shape == (3, 5)
    for i, s in enumerate(speeds):
        ms = modes(model, s)
        assert [m.frequency for m in ms] == sorted(m.frequency for m in ms)
        assert len(ms) == 2 * model.ndof // 2          # underdamped: every pair a mode
        for k, m in enumerate(ms[:5]):
            assert cd["frequency"][i, k] == m.frequency
            assert cd["damping_ratio"][i, k] == m.damping_ratio
            assert cd["whirl"][i, k] == m.whirl
            assert m.as_dict() == {"frequency": m.frequency, "whirl": m.whirl,
                                   "damping_ratio": m.damping_ratio}
            assert m.shape.shape == (model.ndof,)
        assert [m.frequency for m in modes(model, s, 3)] == [m.frequency for m in ms[:3]]


def test_stability_onset_none_without_a_sign_change(model):
    """Table 1 (no cross coupling) is stable at every speed: no onset in [0, 3000] rad/s;
    with one, the returned speed has zero growth rate, stable below, unstable above."""
    from rotor_rub_sim.core.modal import growth_rate, stability_onset
    assert stability_onset(model, 0.0, 3000.0) is None
    p = apply_overrides(table1_params(), {"faults.cross_coupling.enabled": True,
                                          "faults.cross_coupling.station": "compressor",
                                          "faults.cross_coupling.speed_coefficient": 500.0})
    cc = RotorModel.from_params(p)
    onset = stability_onset(cc, 100.0, 2000.0)
    assert onset is not None and 100.0 < onset < 2000.0
    assert abs(growth_rate(cc, onset)[0]) < 1e-6
    assert growth_rate(cc, 0.99 * onset)[0] < 0 < growth_rate(cc, 1.01 * onset)[0]
    assert stability_onset(cc, 100.0, 0.99 * onset) is None
    assert stability_onset(cc, 1.01 * onset, 2000.0) is None


@pytest.mark.parametrize("eps", [1, 2])
def test_element_dofs_reassemble_the_shaft(eps):
    """Each element's Galerkin matrices placed at element_dofs (x plane, y plane) and the
    discs' and supports' own terms rebuild the model's M, K, C and G: element_dofs is the
    assembly's DOF map (w_A, w'_A, w_B, w'_B at nodes e and e + 1)."""
    from rotor_rub_sim.core.fe import THETA_X, THETA_Y, X, Y
    p = table1_params()
    m = RotorModel.from_params(p, eps)
    sh = p["shaft"]
    M, K, G = (np.zeros_like(m.M) for _ in range(3))
    C = np.zeros_like(m.M)
    for e, length in enumerate(m.element_lengths):
        xs, ys = m.element_dofs(e)
        assert xs == [m.dof(e, X), m.dof(e, THETA_Y), m.dof(e + 1, X), m.dof(e + 1, THETA_Y)]
        assert ys == [m.dof(e, Y), m.dof(e, THETA_X), m.dof(e + 1, Y), m.dof(e + 1, THETA_X)]
        me, ge, ke = shaft_element(length, sh["youngs_modulus"], sh["density"],
                                   sh["outer_radius"], sh["inner_radius"])
        for idx in (xs, ys):
            M[np.ix_(idx, idx)] += me
            K[np.ix_(idx, idx)] += ke
        G[np.ix_(xs, ys)] += ge
        G[np.ix_(ys, xs)] -= ge
    for name, d in p["discs"].items():
        node = m.disc_node[name]
        for w in (X, Y):
            M[m.dof(node, w), m.dof(node, w)] += d["mass"]
        for w in (THETA_X, THETA_Y):
            M[m.dof(node, w), m.dof(node, w)] += d["diametral_inertia"]
        G[m.dof(node, THETA_Y), m.dof(node, THETA_X)] += d["polar_inertia"]
        G[m.dof(node, THETA_X), m.dof(node, THETA_Y)] -= d["polar_inertia"]
    for node, s in zip(m.support_node, p["supports"]):
        for w in (X, Y):
            K[m.dof(node, w), m.dof(node, w)] += s["stiffness"]
            C[m.dof(node, w), m.dof(node, w)] += s["damping"]
    for mine, theirs in ((M, m.M), (K, m.K), (C, m.C), (G, m.G)):
        assert np.allclose(mine, theirs, rtol=1e-12, atol=0)


@pytest.mark.parametrize("eps", [1, 3])
@pytest.mark.parametrize("station", ["compressor", "support1", "support2", "turbine"])
def test_cross_coupling_acts_at_its_station(eps, station):
    """K(speed) = K + (k_xy + c_xy speed) P, P the skew pair (x, y) = +1, (y, x) = -1 at the
    station's node only (discs at the shaft ends, supports at the span's ends)."""
    from rotor_rub_sim.core.fe import X, Y
    p = apply_overrides(table1_params(), {"faults.cross_coupling.enabled": True,
                                          "faults.cross_coupling.station": station,
                                          "faults.cross_coupling.stiffness": 2e4,
                                          "faults.cross_coupling.speed_coefficient": 30.0})
    m = RotorModel.from_params(p, eps)
    node = {"compressor": 0, "support1": eps, "support2": 2 * eps, "turbine": 3 * eps}[station]
    pattern = np.zeros_like(m.K)
    pattern[m.dof(node, X), m.dof(node, Y)] = 1.0
    pattern[m.dof(node, Y), m.dof(node, X)] = -1.0
    for speed in (0.0, 400.0):
        assert np.array_equal(m.stiffness_at(speed) - m.K, (2e4 + 30.0 * speed) * pattern)
    assert np.array_equal(m.K, RotorModel.from_params(table1_params(), eps).K)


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


def test_crack_receptance_spans_the_simulated_crack_response():
    """The crack receptance: a breathing crack (no contact) moves the discs' mean and
    gives their 2X as the rotor's response to loads along its element's tip vector
    (``core.faults.inputs.crack_loads``) in x and y, whatever the breathing does to their
    size and timing: the simulated mean and 2X at the discs lie in the span of that
    element's two columns of ``crack_receptance`` (least-squares residual under 2 % of
    the response; the diagnosis allows MODEL_TOL, 2 %), and not in another element's
    (over 10 %). Statically the cracked middle element's disc-equivalent pattern C^-1 g
    pushes both discs the same way, in x as in y (the pattern the diagnosis tests,
    docs/diagnosis.md)."""
    import math
    from rotor_rub_sim.core.frequency import crack_receptance, crack_receptance_of
    from rotor_rub_sim.core.params import apply_overrides, first_pass_params
    from rotor_rub_sim.core.simulator import Simulator
    m = RotorModel.from_params(table1_params())
    np.testing.assert_allclose(crack_receptance_of(m)(250.0, 500.0),
                               crack_receptance(m, 250.0, 500.0))
    assert crack_receptance(m, 250.0, 0.0).shape == (len(m.element_lengths), 4, 2)

    def residual(h, u):
        sol = np.linalg.lstsq(h, u, rcond=None)[0]
        return np.abs(u - h @ sol).max() / np.abs(u).max()
    for base, speed, element, depth in ((first_pass_params(), 400.0, 1, 0.3),
                                        (table1_params(), 400.0, 0, 0.2)):
        params = apply_overrides(base, {"faults.crack.enabled": True,
                                        "faults.crack.element": element,
                                        "faults.crack.depth_ratio": depth,
                                        "contact.convex_points.0.clearance": 1e-3,
                                        "contact.convex_points.1.clearance": 1e-3})
        healthy = RotorModel.from_params(base)
        c0 = crack_receptance(healthy, speed, 0.0)
        b = np.linalg.solve(healthy.disc_y_compliance(), c0[1].real[[1, 3], 1])
        assert b[0] * b[1] > 0
        np.testing.assert_allclose(np.linalg.solve(healthy.disc_y_compliance(),
                                                   c0[1].real[[0, 2], 0]), b)
        sim = Simulator(params, speed, 10_000.0)
        rev = 2 * math.pi / speed * 10_000.0
        sim.advance(int(150 * rev), record=False)
        blk = sim.advance(int(round(40 * rev)))
        u = blk.probes[:, [0, 1, 6, 7]]
        ph = np.exp(-2j * blk.theta)
        mean_u, u2 = u.mean(axis=0), 2 * np.mean(u * ph[:, None], axis=0)
        assert np.abs(mean_u).max() > 1e-7 and np.abs(u2).max() > 1e-8
        c2 = crack_receptance(healthy, speed, 2 * speed)
        assert residual(c0[element].real, mean_u) < 0.02        # the diagnosis' MODEL_TOL
        assert residual(c2[element], u2) < 0.02
        other = (element + 1) % len(healthy.element_lengths)
        assert max(residual(c0[other].real, mean_u), residual(c2[other], u2)) > 0.1


def test_coupling_receptance_gives_the_simulated_misalignment_response():
    """The coupling's receptance: the rig's misaligned coupling (no contact) moves the
    discs' mean by its static response to the mean of the coupling force pair and gives
    their 2X through its response at 2X to the pair's 2X (the force from the formulas of
    docs/faults.md, ``misalignment_force``), to 1 % of the largest: the coupling force is
    external to the linear rotor and depends on the shaft angle only. At omega 0 its
    disc-equivalent forces C^-1 g are of opposite sign at the two discs (the pair tilts
    the overhung rotor), the pattern the diagnosis takes out (docs/diagnosis.md)."""
    import math
    from rotor_rub_sim.core.faults.misalignment import misalignment_force
    from rotor_rub_sim.core.frequency import coupling_receptance, coupling_receptance_of
    from rotor_rub_sim.core.params import apply_overrides, first_pass_params
    from rotor_rub_sim.core.simulator import Simulator
    m = RotorModel.from_params(table1_params())
    np.testing.assert_allclose(coupling_receptance_of(m)(250.0, 500.0),
                               coupling_receptance(m, 250.0, 500.0))
    for base, speed in ((first_pass_params(), 400.0), (table1_params(), 300.0)):
        params = apply_overrides(base, {"faults.misalignment.enabled": True,
                                        "contact.convex_points.0.clearance": 1e-3,
                                        "contact.convex_points.1.clearance": 1e-3})
        model = RotorModel.from_params(params)
        g0 = model.disc_y_compliance()
        b = np.linalg.solve(g0, coupling_receptance(model, speed, 0.0).real[[1, 3], 1])
        assert b[0] * b[1] < 0
        sim = Simulator(params, speed, 10_000.0)
        rev = 2 * math.pi / speed * 10_000.0
        sim.advance(int(150 * rev), record=False)
        blk = sim.advance(int(round(40 * rev)))
        u = blk.probes[:, [0, 1, 6, 7]]
        f = misalignment_force(params["faults"]["misalignment"],
                               params["shaft"]["outer_radius"], blk.theta)
        ph = np.exp(-2j * blk.theta)
        mean_u, u2 = u.mean(axis=0), 2 * np.mean(u * ph[:, None], axis=0)
        mean_f, f2 = f.mean(axis=1), 2 * np.mean(f * ph[None, :], axis=1)
        pred0 = coupling_receptance(model, speed, 0.0).real @ mean_f
        pred2 = coupling_receptance(model, speed, 2 * speed) @ f2
        assert np.abs(mean_u).max() > 1e-6 and np.abs(u2).max() > 1e-7
        assert np.abs(mean_u - pred0).max() < 0.01 * np.abs(mean_u).max()
        assert np.abs(u2 - pred2).max() < 0.01 * np.abs(u2).max()
