"""The package's model against the independent reference in ``test/independent/``
(written from the textbook and the papers, no code shared with rotor_rub_sim).

Matrices and contact laws are compared term by term; the time response at constant
speed with contact on (each law) against SciPy Radau on the independent model. The
speed-change responses are in test_speed_change.py.
"""
import numpy as np
import pytest
from independent import beam, laws
from independent.integrate import SpeedProfile, run

from rotor_rub_sim.core.contact import NAMES, get_law, hertz_stiffness, law_id
from rotor_rub_sim.core.contact.dispatch import normal_force as dispatched_force
from rotor_rub_sim.core.fe import RotorModel, shaft_element
from rotor_rub_sim.core.frequency import unbalance_response
from rotor_rub_sim.core.kernel import _point_force
from rotor_rub_sim.core.params import (apply_overrides, default_params, first_pass_params,
                                       table1_params)
from rotor_rub_sim.core.propagator import augmented_system
from rotor_rub_sim.core.runs import simulate

PARAMS = {"default": default_params, "table1": table1_params}


def _rel(a, b):
    return np.abs(np.asarray(a) - np.asarray(b)).max() / np.abs(b).max()


@pytest.mark.parametrize("dims", [(0.3, 2e11, 7850.0, 0.02, 0.012), (0.123, 2.06e11, 7850.0,
                                                                     0.0264, 0.0),
                                  (0.05, 7e10, 2700.0, 0.01, 0.009)])
def test_shaft_element_matches_galerkin_integrals(dims):
    """Mass (translation + rotary inertia), gyroscopic and bending stiffness of one element."""
    mine = beam.element(*dims)
    pkg = shaft_element(*dims)
    for name, a, b in zip(("mass", "gyroscopic", "stiffness"), pkg, mine):
        assert _rel(a, b) < 1e-12, name


@pytest.mark.parametrize("which", PARAMS)
@pytest.mark.parametrize("n", [1, 3])
def test_assembled_matrices_match(which, n):
    """Global M, K, C, G: shaft, rigid discs, supports, gyroscopic signs."""
    p = PARAMS[which]()
    mine = beam.Rotor(p, n)
    pkg = RotorModel.from_params(p, n)
    for name in "MKCG":
        assert _rel(getattr(pkg, name), getattr(mine, name)) < 1e-12, name
    assert mine.disc_dofs("turbine") == pkg.disc_dofs("turbine")


@pytest.mark.parametrize("xi", [0.0, 1.3, -2.5])
def test_unbalance_steady_state_matches(xi):
    """Constant-speed linear response (frequency domain) with a phase between the discs."""
    p = apply_overrides(default_params(), {"unbalance_phase_difference": xi})
    mine = beam.Rotor(p)
    pkg = RotorModel.from_params(p)
    for speed in (150.0, 174.0, 507.0, 800.0):
        assert _rel(unbalance_response(pkg, speed), mine.steady_state(speed)) < 1e-9


@pytest.mark.parametrize("speed,accel", [(300.0, 0.0), (174.0, 2000.0), (507.0, -500.0)])
def test_augmented_system_is_the_equation_of_motion(speed, accel):
    """The fast path's first-order system at (Omega, Omega_dot), applied to a state with
    shaft angle theta, gives the independent model's acceleration: unbalance with its
    tangential (Omega_dot) terms, K + Omega_dot G, C + Omega G, contact input columns."""
    p = apply_overrides(default_params(), {"unbalance_phase_difference": 0.7})
    pkg = RotorModel.from_params(p)
    mine = beam.Rotor(p)
    n = mine.ndof
    inputs = [*mine.disc_dofs("compressor"), *mine.disc_dofs("turbine")]
    A, B = augmented_system(pkg, speed, accel, inputs)
    rng = np.random.default_rng(3)
    for theta in (0.0, 0.4, 2.0, 4.5):
        u = rng.normal(size=n) * 1e-5
        v = rng.normal(size=n) * 1e-3
        f = rng.normal(size=len(inputs)) * 10.0
        z = np.concatenate([u, v, [np.cos(theta), np.sin(theta)]])
        dz = A @ z + B @ f
        load = mine.unbalance(theta, speed, accel)
        load[inputs] += f
        acc = mine.Minv @ (load - (mine.C + speed * mine.G) @ v - (mine.K + accel * mine.G) @ u)
        assert np.allclose(dz[:n], v, rtol=0, atol=0)
        assert _rel(dz[n:2 * n], acc) < 1e-9
        assert dz[2 * n] == pytest.approx(-speed * np.sin(theta), abs=1e-9)
        assert dz[2 * n + 1] == pytest.approx(speed * np.cos(theta), abs=1e-9)


def test_hertz_stiffness_matches():
    for args in [(5.79e10, 0.3, 5.79e10, 0.3, 0.125, 1.27e-4),
                 (2e11, 0.29, 7e10, 0.33, 0.1, 1e-3), (1e9, 0.0, 3e11, 0.45, 2e-3, 5e-2)]:
        assert hertz_stiffness(*args) == pytest.approx(laws.hertz_stiffness(*args), rel=1e-13)


def _law_inputs():
    """Penetrations, rates (approach, separation, beyond the sign change), impact
    velocities and restitution values spanning the laws' branches."""
    rng = np.random.default_rng(7)
    cases = []
    for _ in range(300):
        delta = rng.choice([-1e-6, 0.0, 1e-9, 3e-7, 4e-6, 2e-5])
        clearance = rng.choice([2e-5, 1e-4])
        cases.append((delta, rng.normal() * 0.05, delta + clearance,
                      10 ** rng.uniform(-4, -1), 10 ** rng.uniform(7, 10), rng.uniform(0.05, 1.0),
                      10 ** rng.uniform(5, 7)))
    return cases


@pytest.mark.parametrize("law", NAMES)
def test_contact_law_matches_publication(law):
    """Each law module, and the kernel's dispatch on the law id, equal the published
    force over 300 states (in / out of contact, loading, unloading, clamped)."""
    module = get_law(law)
    ref = laws.LAWS[law]
    lid = law_id(law)
    for args in _law_inputs():
        want = ref(*args)
        assert module.normal_force(*args) == pytest.approx(want, rel=1e-12, abs=1e-300)
        assert dispatched_force(lid, *args) == pytest.approx(want, rel=1e-12, abs=1e-300)


@pytest.mark.parametrize("slip", [-0.3, -2e-6, -4e-7, 0.0, 5e-7, 1e-6, 3e-6, 0.25])
def test_kernel_point_force_is_hertz_normal_plus_coulomb_friction(slip):
    """The kernel's per-point force: (friction along x, -normal along y), the friction
    opposing the slip x' - Omega R of the disc's top point, regularised below v_reg."""
    R, speed, clearance, kh, v0, ce, mu, klin, vreg = 0.125, 400.0, 2e-5, 5.8e8, 0.03, 0.4, \
        0.16, 2e6, 1e-6
    y, ydot = clearance + 3e-6, 0.01
    xdot = speed * R + slip
    fx, fy = _point_force(0, y, ydot, xdot, clearance, kh, R, v0, ce, mu, klin, vreg, speed)
    fn = laws.lankarani_nikravesh(y - clearance, ydot, y, v0, kh, ce, klin)
    assert fy == pytest.approx(-fn, rel=1e-12)
    assert fx == pytest.approx(laws.coulomb_friction(fn, slip, mu, vreg), rel=1e-6, abs=1e-12)


@pytest.fixture(scope="module")
def law_runs():
    """Each law at 470 rad/s on the first calibration pass's rotor (both discs rub), 4
    revolutions from the linear steady state: the fast path and Radau on the independent
    model. A fixed rotor, not the default: the observed agreement in the docstring below was
    measured on it (and on the second pass's default the Radau reference once stopped with
    'step size less than spacing' in a full run, passing alone)."""
    out = {}
    speed = 470.0
    assert set(NAMES) == set(laws.LAWS)
    for law in NAMES:
        p = apply_overrides(first_pass_params(), {"contact.law": law})
        fast = simulate(p, speed, settle_revolutions=0, revolutions=4, record="all")
        ref = run(p, SpeedProfile(speed), 4 * 2 * np.pi / speed, rtol=1e-9)
        out[law] = fast, ref
    return out


@pytest.mark.parametrize("law", NAMES)
def test_contact_on_response_matches_independent_radau(law_runs, law):
    """Disc y orbits within 0.3 % of their amplitude, peak normal force of each point
    within 0.2 %, the same number of impacts (observed: <= 1.2e-3 and <= 3e-4)."""
    fast, ref = law_runs[law]
    k = min(len(ref.t), len(fast.block.t))
    assert np.allclose(fast.block.t[:k], ref.t[:k], rtol=0, atol=1e-12)
    for j, disc in enumerate(("compressor", "turbine")):
        iy = ref.rotor.disc_dofs(disc)[1]
        amp = np.abs(ref.u[:k, iy]).max()
        assert np.abs(fast.block.u[:k, iy] - ref.u[:k, iy]).max() < 3e-3 * amp, disc
        peak = ref.normal[:k, j].max()
        assert peak > 10.0   # both points rub here
        assert fast.block.normal[:k, j].max() == pytest.approx(peak, rel=2e-3)
    onsets = fast.block.events[fast.block.events[:, 2] == 1]
    assert len(onsets) == len(ref.onsets)


@pytest.mark.parametrize("n", [1, 2])
def test_assembled_model_accessors(n):
    """DOF numbering, probe stations, static compliance and first-order matrix of the
    package's model against the independent one."""
    p = default_params()
    mine = beam.Rotor(p, n)
    pkg = RotorModel.from_params(p, n)
    assert pkg.ndof == mine.ndof == 4 * (3 * n + 1)
    assert pkg.disc_dofs("compressor") == mine.disc_dofs("compressor") == (0, 2)
    assert pkg.support_node == mine.support_node == (n, 2 * n)
    assert [node for _, node in pkg.probe_nodes] == [0, n, 2 * n, 3 * n]
    assert pkg.probe_dofs.tolist() == [4 * k + w for k in (0, n, 2 * n, 3 * n) for w in (0, 2)]
    assert pkg.dof(2, 3) == 11
    assert np.allclose(pkg.node_z, np.concatenate([[0.0], np.cumsum(
        np.repeat(p["shaft"]["segment_lengths"], n) / n)]), rtol=1e-14)
    # static compliance between the disc y DOFs: y = K^-1 F
    ys = [mine.disc_dofs(d)[1] for d in ("compressor", "turbine")]
    want = np.linalg.inv(mine.K)[np.ix_(ys, ys)]
    assert _rel(pkg.disc_y_compliance(), want) < 1e-9
    assert np.array_equal(pkg.state_matrix(300.0), pkg.state_matrix(300.0, 0.0))
    for speed, accel in ((0.0, 0.0), (300.0, 0.0), (450.0, -800.0)):
        A = pkg.state_matrix(speed, accel)
        nd = mine.ndof
        assert np.array_equal(A[:nd, :nd], np.zeros((nd, nd)))
        assert np.array_equal(A[:nd, nd:], np.eye(nd))
        assert _rel(A[nd:, :nd], -mine.Minv @ (mine.K + accel * mine.G)) < 1e-9
        assert _rel(A[nd:, nd:], -mine.Minv @ (mine.C + speed * mine.G)) < 1e-9


@pytest.mark.parametrize("bad", [0, -1, 1.5, "2"])
def test_assembled_model_rejects_bad_mesh(bad):
    with pytest.raises(ValueError, match="elements_per_segment"):
        RotorModel.from_params(default_params(), bad)


@pytest.mark.parametrize("speed", [120.0, 174.0, 300.0, 507.0])
def test_unbalance_orbit_radius_is_the_peak_radial_displacement(speed):
    """frequency.disc_orbit_radius: the largest |(x, y)| of each disc centre over one
    period of the independent steady state (sampled finely)."""
    from rotor_rub_sim.core.frequency import disc_orbit_radius
    p = apply_overrides(default_params(), {"unbalance_phase_difference": 2.0})
    mine = beam.Rotor(p)
    U = mine.steady_state(speed)
    ph = np.exp(1j * np.linspace(0, 2 * np.pi, 2001))
    got = disc_orbit_radius(RotorModel.from_params(p), speed)
    assert set(got) == {"compressor", "turbine"}
    for disc in ("compressor", "turbine"):
        ix, iy = mine.disc_dofs(disc)
        r = np.hypot(np.real(U[ix] * ph), np.real(U[iy] * ph)).max()
        assert got[disc] == pytest.approx(r, rel=1e-6)
