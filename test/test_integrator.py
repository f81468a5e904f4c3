"""The fast exponential integrator against independent references.

References: the closed-form frequency-domain steady state (contact off), SciPy's
Radau at rtol 1e-10 with contact events (contact on), energy conservation
(conservative contact), and explicit RK4 (which the stiff FE modes destabilise).
"""
import os

import numpy as np
import pytest

from rotor_rub_sim.core.fe import RotorModel
from rotor_rub_sim.core.frequency import steady_state
from rotor_rub_sim.core.params import apply_overrides, table1_params
from rotor_rub_sim.core.reference import reference_simulate
from rotor_rub_sim.core.simulator import Simulator, concat_blocks
from rotor_rub_sim.core.runs import simulate
from rotor_rub_sim.core.slots import GLOB_VELOCITY_FLOOR

NO_CONTACT = {"contact.convex_points.0.enabled": False, "contact.convex_points.1.enabled": False}


@pytest.mark.parametrize("speed", [250.0, 431.1, 700.0])
def test_contact_off_equals_frequency_domain(speed):
    """Frequency-domain steady state, to 0.1 % of the orbit amplitude (start from rest)."""
    p = apply_overrides(table1_params(), NO_CONTACT)
    res = simulate(p, speed, settle_revolutions=250, revolutions=5, record="all",
                   initial="rest")
    u_ref, v_ref = steady_state(res.model, speed, res.block.t)
    amp = np.abs(u_ref).max(axis=0)
    disc = [res.model.disc_dofs(d)[1] for d in ("compressor", "turbine")]
    err = np.abs(res.block.u[:, disc] - u_ref[:, disc]).max(axis=0) / amp[disc]
    assert np.all(err < 1e-3), err
    # the Poincare points: (y, y') of each disc at the sections, against the same solution
    u_pc, v_pc = steady_state(res.model, speed, res.block.poincare_t)
    for name, iy in zip(("compressor", "turbine"), disc):
        y, ydot = res.poincare(name)
        assert np.abs(y - u_pc[:, iy]).max() < 1e-3 * amp[iy]
        assert np.abs(ydot - v_pc[:, iy]).max() < 1e-3 * np.abs(v_pc[:, iy]).max()


def test_linear_start_is_on_the_steady_state_from_the_first_sample():
    """initial='linear' starts on the frequency-domain steady state at t = 0, so a run
    without contact has no transient (to 1e-6 of the orbit)."""
    p = apply_overrides(table1_params(), NO_CONTACT)
    sim = Simulator(p, 431.1, record="all", initial="linear")
    blk = sim.advance(300)
    u_ref, _ = steady_state(sim.model, 431.1, blk.t)
    amp = np.abs(u_ref).max()
    assert np.abs(blk.u - u_ref).max() < 1e-6 * amp


@pytest.fixture(scope="module")
def radau_cases():
    """Radau rtol 1e-10 references: 250 rad/s (compressor rubs), 550 rad/s (both rub)."""
    p = table1_params()
    out = {}
    for speed in (250.0, 550.0):
        ref = reference_simulate(p, speed, revolutions=8)
        fast = simulate(p, speed, settle_revolutions=0, revolutions=8, record="all")
        out[speed] = (ref, fast)
    return out


@pytest.mark.parametrize("speed", [250.0, 550.0])
def test_contact_on_matches_radau_peak_force(radau_cases, speed):
    """Peak normal force of each convex point within 1 % of Radau (same 10 kHz samples)."""
    ref, fast = radau_cases[speed]
    k = min(len(ref.t), len(fast.block.t))
    assert np.allclose(ref.t[:k], fast.block.t[:k], rtol=0, atol=1e-12)
    for j in range(2):
        pr, pf = ref.normal[:k, j].max(), fast.block.normal[:k, j].max()
        if pr == 0:
            assert pf == 0
        else:
            assert pf == pytest.approx(pr, rel=1e-2)
    if speed == 550.0:
        assert ref.normal[:, 1].max() > 0  # both discs rub here


@pytest.mark.parametrize("speed", [250.0, 550.0])
def test_radau_reference_samples_the_whole_run(radau_cases, speed):
    """The reference samples at k / fs for k = 1 .. floor(T fs), T = 8 revolutions, the last
    one less than a sample before T (a reference that dropped its last sample went unseen
    by the comparisons, which stop at the shorter record); the fast path records the same
    instants and one more past T when T fs is not whole."""
    ref, fast = radau_cases[speed]
    T = 8 * 2 * np.pi / speed
    n = int(np.floor(T * 10_000.0 + 1e-9))
    assert len(ref.t) == n and len(fast.block.t) in (n, n + 1)
    assert np.allclose(ref.t, np.arange(1, n + 1) / 10_000.0, rtol=0, atol=1e-15)
    assert 0 <= T - ref.t[-1] < 1e-4


@pytest.mark.parametrize("slip_in_vreg", [-0.5, 0.25, 0.9, 3.0, -40.0])
def test_radau_reference_friction_regularised_below_vreg(slip_in_vreg):
    """The reference's friction on a point in contact: -mu Fn sign(v_s), linear in the
    sliding speed v_s = x' - Omega R below contact.friction_regularisation (the same
    regularisation as the kernel's; no comparison with the kernel slides that slowly)."""
    from rotor_rub_sim.core.reference import _Rhs
    speed, vreg, mu = 300.0, 2e-6, 0.2
    p = apply_overrides(table1_params(), {"contact.friction_regularisation": vreg,
                                          "contact.friction": mu})
    rhs = _Rhs(p, speed, 1)
    n = rhs.n
    pt = rhs.points[0]
    y = np.zeros(2 * n)
    y[pt["iy"]] = pt["clear"] + 2e-6                  # 2 um into the convex point
    y[n + pt["ix"]] = speed * pt["R"] + slip_in_vreg * vreg
    rhs.mode[0] = True
    fn, ft, load = rhs.forces(y)
    assert fn[0] > 0 and fn[1] == 0 and ft[1] == 0
    want = -mu * fn[0] * (slip_in_vreg if abs(slip_in_vreg) < 1 else np.sign(slip_in_vreg))
    # rel 1e-6: v_s = x' - Omega R cancels 37.5 m/s down to ~1e-6 m/s (round-off ~1e-8)
    assert ft[0] == pytest.approx(want, rel=1e-6)
    assert load[pt["ix"]] == ft[0] and load[pt["iy"]] == -fn[0]


@pytest.mark.parametrize("law", ["hunt_crossley", "piecewise_linear"])
def test_radau_reference_jacobian_is_the_derivative_of_its_right_hand_side(law):
    """_Rhs.jac (Radau's Newton matrix) against central differences of _Rhs itself, at a
    state with both points 2 and 3 um in contact and moving inwards: the contact columns
    (y and y' of each point) to 1 % of the contact's part (the jac's own one-sided step),
    every other column the linear state matrix exactly."""
    from rotor_rub_sim.core.reference import _Rhs
    p = apply_overrides(table1_params(), {"contact.law": law, "contact.restitution": 0.6,
                                          "contact.linear_stiffness": 5e6})
    rhs = _Rhs(p, 400.0, 1)
    n = rhs.n
    y = np.zeros(2 * n)
    for j, pt in enumerate(rhs.points):
        y[pt["iy"]] = pt["clear"] + (2e-6 if j == 0 else 3e-6)
        y[n + pt["iy"]] = 0.01
        rhs.mode[j] = True
        rhs.vimp[j] = 0.02
    J = rhs.jac(0.0, y)
    contact_cols = [c for pt in rhs.points for c in (pt["iy"], n + pt["iy"])]
    for col in range(2 * n):
        if col not in contact_cols:
            assert np.array_equal(J[:, col], rhs.A[:, col]), col
            continue
        h = 1e-10 if col < n else 1e-6
        yp, ym = y.copy(), y.copy()
        yp[col] += h
        ym[col] -= h
        # the right-hand side's nonlinear (contact) part, the linear one taken out exactly
        fd = ((rhs(0.0, yp) - rhs.A @ yp) - (rhs(0.0, ym) - rhs.A @ ym)) / (2 * h)
        if col >= n and law == "piecewise_linear":    # no damping term: no y' column
            # (round-off only: the y columns' contact part is ~1e5 here)
            assert np.abs(fd).max() < 1e-6 and np.array_equal(J[:, col], rhs.A[:, col])
            continue
        assert np.abs(fd).max() > 0.0, col
        assert np.abs((J[:, col] - rhs.A[:, col]) - fd).max() <= 1e-2 * np.abs(fd).max(), col


def test_radau_reference_absolute_tolerance_is_as_documented(monkeypatch):
    """reference_simulate hands Radau atol = rtol * atol_scale * (1e-2 m for the
    displacements, 1e-2 m * speed for the velocities), as its docstring says, and the
    rtol given."""
    from rotor_rub_sim.core import reference

    class Seen(Exception):
        pass

    seen = {}

    def fake_solve_ivp(fun, span, y0, **kw):
        seen.update(kw)
        raise Seen

    monkeypatch.setattr(reference, "solve_ivp", fake_solve_ivp)
    with pytest.raises(Seen):
        reference.reference_simulate(table1_params(), 300.0, revolutions=1, rtol=1e-7,
                                     atol_scale=4.0)
    n = len(seen["atol"]) // 2
    assert seen["method"] == "Radau" and seen["rtol"] == 1e-7
    np.testing.assert_allclose(seen["atol"][:n], 1e-7 * 4.0 * 1e-2, rtol=1e-12)
    np.testing.assert_allclose(seen["atol"][n:], 1e-7 * 4.0 * 1e-2 * 300.0, rtol=1e-12)


@pytest.mark.parametrize("speed", [250.0, 550.0])
def test_contact_on_matches_radau_poincare(radau_cases, speed):
    """Poincare y of both discs within 1 % of the orbit amplitude of Radau's."""
    ref, fast = radau_cases[speed]
    for disc in ("compressor", "turbine"):
        iy = ref.model.disc_dofs(disc)[1]
        y_fast, _ = fast.poincare(disc)
        amp = np.abs(ref.u[:, iy]).max()
        assert len(y_fast) == len(ref.poincare_t)
        assert np.abs(y_fast - ref.poincare_u[:, iy]).max() < 1e-2 * amp


def test_contact_onsets_located_like_radau(radau_cases):
    """Event location: each onset lies within one finest sub-step (h / 2^12) of the true
    crossing (|y - clearance| <= |y'| h / 2^12); the first onsets of both points agree
    with Radau's event location to that tolerance; all later ones (the trajectories
    drift apart by ~1e-3 in this transient) to 2e-5 s, impact velocities to 1 %."""
    ref, fast = radau_cases[550.0]
    ev = fast.block.events
    onsets = ev[ev[:, 2] == 1]
    ref_on = np.array([(t, j, v) for t, j, v in ref.onsets])
    assert len(onsets) == len(ref_on) and set(onsets[:, 1]) == {0.0, 1.0}
    unit = fast.step / 2**12
    assert np.all(np.abs(onsets[:, 4]) <= np.abs(onsets[:, 3]) * unit * 1.01 + 1e-15)
    assert np.all(onsets[:, 4] <= 0)  # approached from below, as the paper's Eq. 13
    for j in (0, 1):
        first, first_ref = onsets[onsets[:, 1] == j][0], ref_on[ref_on[:, 1] == j][0]
        assert abs(first[0] - first_ref[0]) < unit + 1e-9
    assert np.allclose(onsets[:, 1], ref_on[:, 1])
    assert np.abs(onsets[:, 0] - ref_on[:, 0]).max() < 2e-5
    assert np.allclose(onsets[:, 3], ref_on[:, 2], rtol=1e-2)


def _conservative():
    return apply_overrides(table1_params(), {
        "supports.0.damping": 0.0, "supports.1.damping": 0.0, "contact.friction": 0.0,
        "contact.restitution": 1.0, "discs.compressor.eccentricity": 0.0,
        "discs.turbine.eccentricity": 0.0})


def _energy_deviation(max_step):
    sim = Simulator(_conservative(), 300.0, initial="rest", max_step=max_step)
    n = sim.model.ndof
    v = np.zeros(n)
    v[sim.model.disc_dofs("compressor")[1]] = 0.05
    v[sim.model.disc_dofs("turbine")[1]] = 0.04
    sim.set_state(np.zeros(n), v)
    e0 = sim.energy()
    dev = []
    for _ in range(100):
        sim.advance(100, record=False)
        dev.append(abs(sim.energy() - e0) / e0)
    return max(dev), sim.stats[0]


def test_energy_conserved_through_impacts():
    """No damping, no friction, c_e = 1, gyroscopics on: energy kept to 2e-3 over ~180
    impacts (1 s), and the error falls ~h^2 with the step."""
    dev1, events = _energy_deviation(1e-4)
    dev2, _ = _energy_deviation(5e-5)
    assert events > 300
    assert dev1 < 2e-3
    assert dev2 < dev1 / 3


@pytest.mark.parametrize("eps", [1, 4, 8])
def test_stable_under_mesh_refinement(eps):
    """3, 12 and 24 elements, same step (1e-4 s): bounded, and close to the 24-element answer."""
    p = table1_params()
    res = simulate(p, 250.0, settle_revolutions=60, revolutions=10, elements_per_segment=eps)
    y, _ = res.poincare("compressor")
    peak = res.contact_summary()[0]["peak_force"]
    assert np.all(np.isfinite(res.block.probes)) and np.abs(res.block.probes).max() < 1e-3
    fine = simulate(p, 250.0, settle_revolutions=60, revolutions=10, elements_per_segment=8)
    yf, _ = fine.poincare("compressor")
    pf = fine.contact_summary()[0]["peak_force"]
    tol = {1: 0.05, 4: 0.005, 8: 0.0}[eps]
    assert abs(peak - pf) <= tol * pf + 1e-12
    assert np.abs(y - yf).max() <= tol * np.abs(yf).max() + 1e-15


def test_explicit_rk4_is_unstable_at_the_same_step():
    """Why the exponential integrator: plain RK4 at h = 1e-4 s diverges on the 3-element
    model (highest mode ~44 000 rad/s, RK4 limit |lambda h| < 2.8)."""
    model = RotorModel.from_params(table1_params())
    A = model.state_matrix(200.0)
    rng = np.random.default_rng(0)
    z = rng.normal(size=A.shape[0]) * 1e-9
    h = 1e-4
    for _ in range(500):
        k1 = A @ z
        k2 = A @ (z + h / 2 * k1)
        k3 = A @ (z + h / 2 * k2)
        k4 = A @ (z + h * k3)
        z = z + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    assert not np.all(np.abs(z) < 1.0)


@pytest.mark.parametrize("ramp", [None, 50.0])
def test_block_partition_does_not_change_results(ramp):
    """Advancing in random block sizes equals one long advance bit for bit, at constant
    speed and during a ramp (the node and direct recording rely on it)."""
    p = table1_params()
    a = Simulator(p, 550.0)
    b = Simulator(p, 550.0)
    if ramp:
        a.set_speed(600.0, ramp)
        b.set_speed(600.0, ramp)
    whole = a.advance(6000)
    rng = np.random.default_rng(1)
    parts, n = [], 0
    while n < 6000:
        k = min(int(rng.integers(1, 250)), 6000 - n)
        parts.append(b.advance(k))
        n += k
    cut = concat_blocks(parts)
    for name in ("t", "theta", "speed", "u", "v", "normal", "friction", "contact",
                 "poincare_t", "poincare_z", "events"):
        assert np.array_equal(getattr(whole, name), getattr(cut, name)), name


def test_load_kernel_leaves_the_run_unchanged():
    """Simulator.load_kernel (simulate calls it before timing) does not move the state."""
    p = table1_params()
    a, b = Simulator(p, 550.0), Simulator(p, 550.0)
    first_a, first_b = a.advance(1500), b.advance(1500)
    assert b.load_kernel() >= 0.0
    rest_a, rest_b = a.advance(1500), b.advance(1500)
    for name in ("t", "u", "v", "normal", "contact", "poincare_z", "events"):
        assert np.array_equal(getattr(rest_a, name), getattr(rest_b, name)), name
    assert b.sample_index == a.sample_index == 3000


def test_a_truncated_modal_model_records_every_dof_on_the_steady_state():
    """keep_band 1500 rad/s keeps 12 modal coordinates of the 34 states, fewer than the
    32 rows record = "all" asks for: every DOF's u and v, contact off and started on the
    frequency-domain steady state, is on it to 1e-6 of the orbit (the static correction
    of the dropped modes in)."""
    p = apply_overrides(table1_params(), NO_CONTACT)
    sim = Simulator(p, 431.1, record="all", initial="linear", keep_band=1500.0)
    blk = sim.advance(300)
    assert len(sim._q) < 2 * sim.model.ndof
    u_ref, v_ref = steady_state(sim.model, 431.1, blk.t)
    assert blk.u.shape == u_ref.shape == (300, sim.model.ndof)
    assert np.abs(blk.u - u_ref).max() < 1e-6 * np.abs(u_ref).max()
    assert np.abs(blk.v - v_ref).max() < 1e-6 * np.abs(v_ref).max()


def test_a_fixed_point_that_does_not_converge_is_counted_with_all_its_iterations():
    """A piecewise-linear contact of 1e10 N/m (the schema's top) is too stiff for the
    sub-step's fixed point to contract: the non-convergences are counted, and the
    largest iteration count is then MAX_FP_ITER exactly (the loop ran out), never more;
    a 1e9 N/m contact converges every time, in fewer."""
    from rotor_rub_sim.core import slots
    from rotor_rub_sim.core.kernel import MAX_FP_ITER
    stats = {}
    for k in (1e9, 1e10):
        p = apply_overrides(table1_params(), {"contact.law": "piecewise_linear",
                                              "contact.linear_stiffness": k})
        sim = Simulator(p, 550.0)
        sim.advance(400)
        stats[k] = slots.stats_dict(sim.stats)
    assert stats[1e10]["fixed_point_failures"] > 0
    assert stats[1e10]["max_fixed_point_iterations"] == MAX_FP_ITER
    assert stats[1e9]["fixed_point_failures"] == 0 and stats[1e9]["contact_events"] > 0
    assert 1 < stats[1e9]["max_fixed_point_iterations"] < MAX_FP_ITER


def test_sample_grid_exact():
    """Sample k is at k / sample_rate; blocks join with no gap or overlap."""
    sim = Simulator(table1_params(), 400.0, sample_rate=7000.0)
    t = np.concatenate([sim.advance(k).t for k in (1, 333, 2, 700)])
    assert np.array_equal(t, np.arange(1, 1037) / 7000.0)


@pytest.mark.parametrize("phase", [1.0, 0.0, 7.0])
def test_poincare_at_exact_shaft_phase(phase):
    """Sections at every theta = phase + 2 pi k > 0 (phase taken modulo 2 pi, the start
    theta = 0 itself not one): times equal (phase + 2 pi k) / Omega."""
    sim = Simulator(table1_params(), 470.0, poincare_phase=phase)
    blk = sim.advance(5000)
    theta = phase + 2 * np.pi * np.arange(-5, 400)
    expect = theta[(theta > 0) & (theta <= 470.0 * blk.t[-1])] / 470.0
    assert len(blk.poincare_t) == len(expect)
    assert np.allclose(blk.poincare_t, expect, rtol=0, atol=1e-12)


def test_contact_laws_selectable_and_distinct():
    """Every law of the registry runs and reaches the kernel through its own id
    (core.contact.registry): each gives a different peak force."""
    from rotor_rub_sim.core.contact.registry import NAMES
    peaks = {}
    for law in NAMES:
        p = apply_overrides(table1_params(), {"contact.law": law})
        res = simulate(p, 250.0, settle_revolutions=40, revolutions=5)
        peaks[law] = res.contact_summary()[0]["peak_force"]
        assert peaks[law] > 0
    assert len({round(v, 6) for v in peaks.values()}) == len(NAMES)
    # the printed form jumps to k_h * clearance^1.5 at first touch
    assert peaks["lankarani_nikravesh_printed"] > peaks["lankarani_nikravesh"]


def test_dispatch_reaches_each_registry_law_by_its_id():
    """core/contact/dispatch.py, built from the registry: id i gives law i's force."""
    from rotor_rub_sim.core.contact import dispatch, get_law
    from rotor_rub_sim.core.contact.registry import NAMES, law_id
    args = (4e-6, 0.01, 2.4e-5, 0.02, 1e9, 0.8, 1e6)
    forces = []
    for name in NAMES:
        forces.append(dispatch.normal_force(law_id(name), *args))
        assert forces[-1] == get_law(name).normal_force(*args), name
    assert len(set(forces)) == len(NAMES)


def test_disabled_point_never_touches():
    """Fault injection: a disabled convex point gives no force and no contact."""
    p = apply_overrides(table1_params(), {"contact.convex_points.0.enabled": False})
    res = simulate(p, 250.0, settle_revolutions=20, revolutions=5)
    assert res.block.normal[:, 0].max() == 0 and not res.block.contact[:, 0].any()


def test_speed_ramp_tracks_quasi_static_response():
    """Slow run-up without contact: orbit amplitude follows the frequency-domain amplitude
    at the instantaneous speed (2 %), and theta is the integral of the speed."""
    p = apply_overrides(table1_params(), NO_CONTACT)
    sim = Simulator(p, 300.0)
    sim.set_speed(320.0, ramp_rate=10.0)
    blk = concat_blocks([sim.advance(1000) for _ in range(20)])
    assert blk.speed[-1] == pytest.approx(320.0, abs=1e-9)
    # theta: trapezoid integral of the (piecewise linear) speed
    theta = np.concatenate([[0.0], np.cumsum(np.diff(np.concatenate([[0.0], blk.t]))
                                             * (np.concatenate([[300.0], blk.speed[:-1]])
                                                + blk.speed) / 2)])[1:]
    assert np.allclose(blk.theta, theta, rtol=1e-9, atol=1e-9)
    model = sim.model
    ix, iy = model.disc_dofs("compressor")
    from rotor_rub_sim.core.frequency import disc_orbit_radius
    for i in (5000, 19000):
        r = np.hypot(blk.probes[i - 50:i + 50, 0], blk.probes[i - 50:i + 50, 1]).max()
        assert r == pytest.approx(disc_orbit_radius(model, blk.speed[i])["compressor"], rel=2e-2)


def test_keyphasor_marks_are_the_whole_turns_once_each():
    """Constant 550 rad/s from theta = 0: marks at t_n = 2 pi n / 550, n = 1, 2, ...,
    each once, also when the run is cut into blocks at arbitrary samples."""
    p = apply_overrides(table1_params(), NO_CONTACT)
    whole = Simulator(p, 550.0).advance(3000)
    n = np.arange(1, len(whole.keyphasor) + 1)
    np.testing.assert_allclose(whole.keyphasor, 2 * np.pi * n / 550.0, rtol=0, atol=1e-12)
    assert len(whole.keyphasor) == int(550.0 * 3000 / 10_000.0 / (2 * np.pi))
    sim = Simulator(p, 550.0)
    parts = [sim.advance(k).keyphasor for k in (1, 113, 114, 1000, 1772)]
    np.testing.assert_allclose(np.concatenate(parts), whole.keyphasor, rtol=0, atol=1e-12)


def test_recording_chosen_dofs():
    """record = DOF indices: those columns of 'all'; any index outside [0, ndof) refused."""
    p = apply_overrides(table1_params(), NO_CONTACT)
    full = Simulator(p, 550.0, record="all").advance(200)
    some = Simulator(p, 550.0, record=[1, 3]).advance(200)
    assert np.array_equal(some.u, full.u[:, [1, 3]]) and np.array_equal(some.v, full.v[:, [1, 3]])
    ndof = full.u.shape[1]
    for bad in ([-1, 2], [0, ndof], [], "bogus", "Probes", "", "zzz", "al", "reading"):
        with pytest.raises(ValueError, match="'probes', 'readings', 'all' or DOF indices"):
            Simulator(p, 550.0, record=bad)


def test_recording_readings_only_gives_the_same_readings_and_sections():
    """record = "readings" (what the sweeps use): the probe readings, contact forces,
    Poincare states and events of "probes" bit for bit, and no u, v or probe velocities."""
    p = table1_params()
    full = Simulator(p, 550.0, record="probes").advance(3000)
    lean = Simulator(p, 550.0, record="readings").advance(3000)
    assert full.contact.any()
    for f in ("t", "probes", "normal", "friction", "contact", "poincare_z", "events",
              "keyphasor", "theta"):
        assert np.array_equal(getattr(lean, f), getattr(full, f)), f
    assert lean.u.shape == lean.v.shape == lean.probe_velocities.shape == (3000, 0)


@pytest.mark.parametrize("rate", [-10_000.0, -1e-3, 0.0, float("inf"), float("nan")])
def test_a_sample_rate_not_positive_and_finite_is_refused(rate):
    with pytest.raises(ValueError, match="sample_rate = .*: must be > 0"):
        Simulator(table1_params(), 550.0, rate)


def test_run_summary_numbers_points_from_one_and_times_itself():
    import time
    t0 = time.perf_counter()
    r = simulate(table1_params(), 550.0, settle_revolutions=2, revolutions=3)
    elapsed = time.perf_counter() - t0
    assert [c["point"] for c in r.contact_summary()] == [1, 2]
    assert 0.0 < r.wall_time_s <= elapsed
    assert r.realtime_factor == pytest.approx(r.simulated_time_s / r.wall_time_s)


def test_standstill_gives_no_poincare_points_and_no_error():
    """At 0 rad/s with no ramp the shaft angle never reaches the next section: no Poincare
    point, no keyphasor mark, the probes still sampled (the shaft at rest settles)."""
    sim = Simulator(table1_params(), 0.0)
    block = sim.advance(500)
    assert len(block.poincare_t) == 0 and len(block.keyphasor) == 0
    assert block.probes.shape == (500, 8) and np.all(np.isfinite(block.probes))
    assert sim.theta == 0.0


def test_piecewise_linear_contact_force_is_k_lin_times_the_penetration():
    """The piecewise-linear law in the kernel (its own k_lin, not the Hertz stiffness or
    another contact constant): at every recorded sample in contact the normal force is
    k_lin (y - clearance) of the recorded state, the friction mu times it."""
    k_lin = 3.0e6
    p = apply_overrides(table1_params(), {"contact.law": "piecewise_linear",
                                          "contact.linear_stiffness": k_lin})
    sim = Simulator(p, 550.0, record="all")
    blk = concat_blocks([sim.advance(1000) for _ in range(3)])
    for j, cp in enumerate(p["contact"]["convex_points"]):
        iy = sim.model.disc_dofs(cp["disc"])[1]
        on = blk.contact[:, j]
        assert on.sum() > 20, j                  # both points rub at 550 rad/s
        delta = blk.u[on, iy] - cp["clearance"]
        np.testing.assert_allclose(blk.normal[on, j], k_lin * delta, rtol=1e-9, atol=1e-9)
        np.testing.assert_array_less(np.abs(blk.friction[on, j]),
                                     p["contact"]["friction"] * blk.normal[on, j] * (1 + 1e-9))
        assert np.all(blk.normal[~on, j] == 0.0)


def test_a_block_built_without_probes_or_accel_holds_none_and_still_joins():
    """SampleBlock's optional fields: a block made by hand (no probes, no acceleration)
    has zero rows of the 8 probe channels and no acceleration, and joins with another."""
    from rotor_rub_sim.core.blocks import SampleBlock
    from rotor_rub_sim.core.slots import PROBE_CHANNELS
    n, P = 3, 2
    blk = SampleBlock(t=np.arange(1, n + 1) / 1e4, theta=np.zeros(n), speed=np.full(n, 100.0),
                      u=np.zeros((n, 4)), v=np.zeros((n, 4)), normal=np.zeros((n, P)),
                      friction=np.zeros((n, P)), contact=np.zeros((n, P), bool),
                      poincare_t=np.zeros(0), poincare_z=np.zeros((0, 8)),
                      keyphasor=np.zeros(0), events=np.zeros((0, 5)))
    assert len(blk) == n
    for b in (blk, concat_blocks([blk, blk])):
        assert b.probes.shape == b.probe_velocities.shape == (0, len(PROBE_CHANNELS))
        assert b.accel.shape == (0,)
    assert len(concat_blocks([blk, blk])) == 2 * n


def test_integrator_counters_count_what_they_name():
    """The run's counters (stats_dict: the nodes' status keys): contact events are the
    event rows the blocks returned, no fixed-point solve failed on table 1, the most
    iterations of one solve is at least 1 (the contact sub-steps iterate) and at most the
    total, and sub-steps were taken."""
    from rotor_rub_sim.core.slots import stats_dict
    sim = Simulator(table1_params(), 550.0)
    blocks = [sim.advance(1000) for _ in range(3)]
    got = stats_dict(sim.stats)
    assert got["contact_events"] == sum(len(b.events) for b in blocks) > 0
    assert got["fixed_point_failures"] == 0
    assert 1 <= got["max_fixed_point_iterations"] < got["total_fixed_point_iterations"]
    assert got["substeps"] > 0
    assert all(isinstance(v, int) for v in got.values())


def test_an_unrecorded_advance_returns_empty_arrays_that_join_cleanly():
    """advance(n, record=False) and advance(0) return no samples in any per-sample field
    (advance's docstring: empty arrays), so joining them with recorded blocks keeps every
    field one row per sample."""
    sim = Simulator(table1_params(), 550.0)
    parts = [sim.advance(0), sim.advance(50), sim.advance(30, record=False), sim.advance(50)]
    for blk in (parts[0], parts[2]):
        assert len(blk) == 0
        for name in ("theta", "speed", "accel", "u", "v", "probes", "normal", "contact"):
            assert len(getattr(blk, name)) == 0, name
    joined = concat_blocks(parts)
    for name in ("t", "theta", "speed", "accel", "u", "probes", "normal", "contact"):
        assert len(getattr(joined, name)) == 100, name
    np.testing.assert_allclose(joined.theta, 550.0 * joined.t, rtol=1e-12)


# ---- the simulator's own bookkeeping, against hand-computed values --------------------
@pytest.mark.parametrize("rate, duration", [(10.0, 1.5), (1.0, 1.5), (10.0, 1.23456),
                                            (-10.0, 1.23456)])
def test_ramp_speed_is_the_closed_form_profile(rate, duration):
    """set_speed(target, ramp_rate): speed = w0 + rate t on every sample until the target
    (reached on the sample grid: a ramp that is not a whole number of segments ends on
    the sample after it), then constant with zero acceleration recorded; up and down."""
    p = apply_overrides(table1_params(), NO_CONTACT)
    sim = Simulator(p, 300.0)
    target = 300.0 + duration * rate
    sim.set_speed(target, ramp_rate=abs(rate))
    blk = sim.advance(20_000)                                 # 2 s
    k_reach = int(np.ceil(duration * 10_000 - 1e-9))          # the sample that reaches it
    reached = np.arange(1, 20_001) >= k_reach
    expect = np.where(reached, target, 300.0 + rate * blk.t)
    assert np.abs(blk.speed - expect)[:k_reach - 200].max() < 1e-9   # before the last piece
    assert np.abs(blk.speed[reached] - target).max() < 1e-9
    assert np.abs(blk.speed - target).max() <= abs(rate) * duration + 1e-9  # no overshoot
    assert np.all(np.sign(rate) * np.diff(blk.speed) >= -1e-12)            # monotonic
    ramping = ~reached | (np.arange(1, 20_001) == k_reach)  # a sample carries its step's accel
    assert np.allclose(blk.accel[:k_reach - 200], rate, rtol=1e-9)
    assert np.all(blk.accel[~ramping] == 0.0) and (~ramping).sum() == 20_000 - k_reach
    assert sim.time == 2.0 and sim.time == sim.sample_index / sim.sample_rate


def test_speed_step_and_ramp_rate_bounds():
    """No ramp rate (or 0): the speed jumps at once; a negative or non-finite rate is
    refused naming the field; a ramp segment is at least one sample long."""
    p = apply_overrides(table1_params(), NO_CONTACT)
    sim = Simulator(p, 300.0)
    for rate in (None, 0.0):
        sim.set_speed(310.0 if rate is None else 320.0, ramp_rate=rate)
        blk = sim.advance(10)
        assert np.all(blk.speed == (310.0 if rate is None else 320.0))
        assert np.all(blk.accel == 0.0)
    for bad in (-1.0, float("inf")):
        with pytest.raises(ValueError, match="ramp_rate = .*must be >= 0"):
            sim.set_speed(330.0, ramp_rate=bad)
    sim.set_speed(400.0, ramp_rate=1e5)       # 10 rad/s a sample: one-sample segments
    sim._new_segment()
    k0, _, _, accel, k_end = sim._seg
    assert k_end - k0 == 1 and accel == 1e5


def test_initial_rest_starts_at_rest_and_contact_modes_follow_the_state():
    p = table1_params()
    sim = Simulator(p, 250.0, record="all", initial="rest")
    assert not sim.z[:-2].any() and sim.z[-2] == 1.0 and sim.z[-1] == 0.0  # cos, sin of 0
    assert not sim.cstate.any()
    blk = sim.advance(1)                       # one sample of unbalance force from rest
    assert np.abs(blk.u).max() < 1e-6 and np.abs(blk.v).max() < 1e-2   # ~F t^2 / 2m, F t / m
    # a linear start: each enabled point in contact exactly where its disc's y is past
    # the clearance
    lin = Simulator(p, 250.0, initial="linear")
    y = lin.z[lin.pt_int[:, 1]]
    expect = (lin.pt_int[:, 0] != 0) & (y > lin.pt_real[:, 0])
    assert np.array_equal(lin.cstate[:, 0] == 1.0, expect) and not expect.all()


def test_initial_contact_only_at_enabled_points_past_their_clearance():
    """set_state: an enabled point starts in contact iff its disc's y is past its
    clearance (impact velocity floored); a disabled point never, wherever its disc is."""
    p = apply_overrides(table1_params(), {"contact.convex_points.1.enabled": False})
    sim = Simulator(p, 250.0)
    n = sim.model.ndof
    u, v = np.zeros(n), np.zeros(n)
    for j in range(2):
        u[sim.pt_int[j, 1]] = 1.5 * sim.pt_real[j, 0]        # both discs 1.5 clearances in
    sim.set_state(u, v)
    assert sim.cstate[0, 0] == 1.0 and sim.cstate[1, 0] == 0.0
    assert sim.cstate[0, 1] == sim.glob[GLOB_VELOCITY_FLOOR]
    u[sim.pt_int[0, 1]] = 0.5 * sim.pt_real[0, 0]            # inside the clearance
    sim.set_state(u, v)
    assert not sim.cstate.any()


def test_recording_dof_zero_and_the_bounds():
    sim = Simulator(table1_params(), 250.0, record=[0, 3])
    assert sim.advance(5).u.shape == (5, 2)
    n = sim.model.ndof
    for bad in ([-1], [n], []):
        with pytest.raises(ValueError, match=rf"record = .*DOF indices in \[0, {n - 1}\]"):
            Simulator(table1_params(), 250.0, record=bad)


def test_set_state_refuses_a_wrong_shape_naming_it():
    sim = Simulator(table1_params(), 250.0)
    n = sim.model.ndof
    for u, v in ((np.zeros(n - 1), np.zeros(n)), (np.zeros(n + 1), np.zeros(n)),
                 (np.zeros(n), np.zeros(n - 1))):
        with pytest.raises(ValueError, match=rf"state: u and v must have shape \({n},\)"):
            sim.set_state(u, v)


def test_disabling_a_point_in_contact_clears_its_contact_state():
    sim = Simulator(table1_params(), 250.0)    # the compressor point rubs from the start
    blk = sim.advance(500)
    assert blk.contact[:, 0].any()
    sim.update_params({"contact.convex_points.0.enabled": False})
    assert np.all(sim.cstate[0] == 0.0)
    blk = sim.advance(500)
    assert not blk.contact[:, 0].any() and np.all(blk.normal[:, 0] == 0.0)


def test_probe_velocities_are_the_probe_dofs_velocities():
    sim = Simulator(table1_params(), 550.0, record="all")
    blk = sim.advance(300)
    pd = sim.model.probe_dofs
    assert np.array_equal(blk.probes, blk.u[:, pd])
    assert np.array_equal(blk.probe_velocities, blk.v[:, pd])


def test_simulate_records_whole_revolutions_and_times_the_run():
    """simulate(): ceil(revolutions x samples per revolution) recorded samples at the
    default 10 kHz, settle samples rounded; simulated time (settle + record) 2 pi / speed
    per revolution; revolutions must be > 0."""
    res = simulate(table1_params(), 550.0, settle_revolutions=2, revolutions=3)
    per_rev = 2 * np.pi / 550.0 * 10_000.0
    assert res.sample_rate == 10_000.0
    assert len(res.block) == int(np.ceil(3 * per_rev))
    assert res.block.t[0] == pytest.approx((round(2 * per_rev) + 1) / 10_000.0, abs=1e-12)
    assert res.simulated_time_s == pytest.approx(5 * 2 * np.pi / 550.0, rel=1e-15)
    assert res.kernel_load_s >= 0.0
    for bad in (0, -1):
        with pytest.raises(ValueError, match="revolutions > 0"):
            simulate(table1_params(), 550.0, settle_revolutions=0, revolutions=bad)
    # the contact summary's means, by hand from the block
    b = res.block
    for row, j in zip(res.contact_summary(), range(2)):
        assert row["mean_force"] == pytest.approx(float(b.normal[:, j].mean()), rel=1e-12)
        onsets = b.events[(b.events[:, 1] == j) & (b.events[:, 2] == 1)]
        assert row["impacts"] == len(onsets) > 0
        assert row["mean_impact_velocity"] == pytest.approx(float(onsets[:, 3].mean()),
                                                            rel=1e-12)



def test_event_log_penetration_is_the_gap_at_the_located_unit():
    """Each logged event's last column is the penetration y - clearance at the start of
    the finest unit (h / 2^levels) that contains the crossing, where the mode switches:
    at an onset the disc has not touched yet (-|y'| unit <= pen <= 0), at a separation it
    still does (0 <= pen <= |y'| unit), y' the event's logged y-velocity (an allowance of
    1e-12 m for the acceleration over a unit, ~1e-14 m here)."""
    sim = Simulator(table1_params(), 550.0)
    sim.advance(3000)
    b = sim.advance(3000)
    unit = sim.h / 2 ** sim.levels
    ev = b.events
    assert (ev[:, 2] == 1).sum() > 5 and (ev[:, 2] == 0).sum() > 5
    slack = np.abs(ev[:, 3]) * unit * (1 + 1e-6) + 1e-12
    on, off = ev[:, 2] == 1, ev[:, 2] == 0
    assert np.all(ev[on, 4] <= 0.0) and np.all(ev[on, 4] >= -slack[on])
    assert np.all(ev[off, 4] >= 0.0) and np.all(ev[off, 4] <= slack[off])
    assert np.all(ev[on, 3] > 0.0) and np.all(ev[off, 3] < 0.0)   # moving in, moving out

def _overflowing(sim):
    """A state whose first step overflows: a velocity of 1e300 m/s at one dof."""
    n = sim.model.ndof
    v = np.zeros(n)
    v[0] = 1e300
    sim.set_state(np.zeros(n), v)


@pytest.mark.parametrize("record", [True, False])
def test_a_non_finite_state_is_a_divergence_error_not_nan_samples(record):
    """A run leaving the finite numbers raises DivergenceError at that kernel call, with the
    time of the first non-finite sample (recorded) or the call's end; every later advance
    raises until a finite state is set, and then the run goes on finite."""
    from rotor_rub_sim.core.simulator import DivergenceError
    sim = Simulator(table1_params(), 400.0)
    sim.advance(50)
    _overflowing(sim)
    with pytest.raises(DivergenceError, match="not finite at t = ") as exc:
        sim.advance(200, record=record)
    err = exc.value
    assert err.speed == 400.0 and 50 / sim.sample_rate < err.t <= 250 / sim.sample_rate
    if record:
        bad = ~np.isfinite(err.block.probes).all(axis=1)
        assert bad.any() and err.t == err.block.t[np.argmax(bad)]
        assert np.isfinite(err.block.probes[:np.argmax(bad)]).all()
        # every recorded row is a product over the whole state: u turns non-finite at
        # the probes' sample (what the divergence time's two masks rely on)
        assert err.block.u.shape[1] > 0
        np.testing.assert_array_equal(~np.isfinite(err.block.u).all(axis=1), bad)
    with pytest.raises(DivergenceError, match="diverged earlier"):
        sim.advance(1)
    n = sim.model.ndof
    sim.set_state(np.zeros(n), np.zeros(n))
    blk = sim.advance(100)
    assert np.isfinite(blk.probes).all() and np.isfinite(sim.z).all()


def test_restoring_a_state_captured_before_a_divergence_continues_bit_for_bit():
    from rotor_rub_sim.core.simulator import DivergenceError
    sim = Simulator(table1_params(), 550.0)
    sim.advance(300)
    saved = sim.capture_state()
    ref = sim.advance(200)
    sim.restore_state(saved)
    _overflowing(sim)
    with pytest.raises(DivergenceError):
        sim.advance(10)
    sim.restore_state(saved)
    assert np.array_equal(sim.advance(200).probes, ref.probes)


def test_each_slot_array_names_every_index_once():
    """slots.py's contract: the GLOB_* and STAT_* names of each array are its indices
    0..SIZE-1, each once (two names on one slot would make the kernel read one constant
    for another), and STAT_NAMES follows the STAT_* slots."""
    from rotor_rub_sim.core import slots
    for prefix, size in (("GLOB_", slots.GLOB_SIZE), ("STAT_", slots.STATS_SIZE)):
        idx = sorted(v for k, v in vars(slots).items()
                     if k.startswith(prefix) and k not in ("GLOB_SIZE", "STAT_NAMES"))
        assert idx == list(range(size)), prefix
    order = {slots.STAT_EVENTS: "contact_events", slots.STAT_FP_FAILURES: "fixed_point_failures",
             slots.STAT_FP_MAX: "max_fixed_point_iterations",
             slots.STAT_FP_TOTAL: "total_fixed_point_iterations",
             slots.STAT_SUBSTEPS: "substeps"}
    assert tuple(order[i] for i in range(slots.STATS_SIZE)) == slots.STAT_NAMES


def test_contact_constants_and_counters_land_in_their_own_slots():
    """Behaviour behind the slot names: the velocity floor and the friction
    regularisation set to distinct values are read back from their slots, and a contact
    run counts events, iterations and sub-steps with no failed solve: failures 0 while
    the largest solve took > 1 iteration (one slot for both would show them equal)."""
    from rotor_rub_sim.core import slots
    p = apply_overrides(table1_params(), {"contact.impact_velocity_floor": 3e-4,
                                          "contact.friction_regularisation": 7e-3})
    sim = Simulator(p, 550.0)
    assert sim.glob[slots.GLOB_VELOCITY_FLOOR] == 3e-4
    assert sim.glob[slots.GLOB_FRICTION_REG] == 7e-3
    sim.advance(3000)
    st = slots.stats_dict(sim.stats)
    assert st["contact_events"] > 0 and st["fixed_point_failures"] == 0
    assert 1 < st["max_fixed_point_iterations"] < st["total_fixed_point_iterations"]
    assert st["substeps"] >= 3000


@pytest.mark.parametrize("point", [0, 1])
def test_a_state_set_in_contact_starts_with_that_point_s_forces_in_its_slots(point):
    """set_state into a 1 um penetration of one convex point (piecewise-linear law,
    k_lin 2e6 N/m, disc at rest under a turning shaft): the input vector holds, at that
    point's pair only, the friction mu k_lin delta along x (the surface slides at
    -Omega R, so friction pushes +x) and -k_lin delta along y; the other pair is 0."""
    p = apply_overrides(table1_params(), {"contact.law": "piecewise_linear",
                                          "contact.linear_stiffness": 2e6})
    sim = Simulator(p, 400.0, initial="rest")
    n = sim.model.ndof
    u = np.zeros(n)
    u[sim.pt_int[point, 1]] = sim.pt_real[point, 0] + 1e-6
    sim.set_state(u, np.zeros(n))
    mu = p["contact"]["friction"]
    want = np.zeros(4)
    want[2 * point], want[2 * point + 1] = mu * 2e6 * 1e-6, -2e6 * 1e-6
    assert sim.cstate[point, 0] == 1.0 and sim.cstate[1 - point, 0] == 0.0
    assert sim.f[:4] == pytest.approx(want, rel=1e-12, abs=1e-15)


@pytest.mark.parametrize("point", [0, 1])
def test_a_state_set_in_contact_moving_inwards_starts_with_the_damped_force(point):
    """set_state into a 1 um penetration of one point moving into the stator at 0.02 m/s
    (Hunt-Crossley, restitution 0.5): the impact velocity taken is that y-velocity, so
    the normal force is k_h delta^1.5 (1 + 1.5 (1 - c_e)) by the law's formula, and the
    friction mu times it along +x (disc at rest under the turning shaft)."""
    p = apply_overrides(table1_params(), {"contact.law": "hunt_crossley",
                                          "contact.restitution": 0.5})
    sim = Simulator(p, 400.0, initial="rest")
    n = sim.model.ndof
    u, v = np.zeros(n), np.zeros(n)
    u[sim.pt_int[point, 1]] = sim.pt_real[point, 0] + 1e-6
    v[sim.pt_int[point, 1]] = 0.02
    sim.set_state(u, v)
    assert sim.cstate[point, 1] == 0.02
    fn = sim.pt_real[point, 1] * 1e-6 ** 1.5 * (1.0 + 1.5 * (1.0 - 0.5))
    want = np.zeros(4)
    want[2 * point], want[2 * point + 1] = p["contact"]["friction"] * fn, -fn
    assert sim.f[:4] == pytest.approx(want, rel=1e-12, abs=1e-15)


def test_record_refuses_dof_indices_outside_the_model():
    """record = a DOF list: every index must be in [0, ndof - 1]; ndof, ndof + 1 (which
    would read the velocity / shaft-angle rows of the state), 2 ndof, -1 and an empty
    list are refused by name with the range."""
    p = table1_params()
    n = Simulator(p, 300.0).model.ndof
    for bad in ([n], [0, n + 1], [2 * n], [-1], []):
        with pytest.raises(ValueError, match=rf"record = .*DOF indices in \[0, {n - 1}\]"):
            Simulator(p, 300.0, record=bad)
    assert list(Simulator(p, 300.0, record=[0, n - 1]).rec_rows[:4]) == [0, n - 1, n, 2 * n - 1]


def test_load_kernel_loads_the_compiled_kernel_once_in_a_fresh_process():
    """In a new process the jit engine's kernel is not loaded until used: load_kernel
    loads it, after which the dispatcher holds a signature and a second call has nothing
    to do (0.0); the python engine never loads it. The seconds it returns are the clock's
    difference across the load (a stand-in clock reading 1000.0 then 1002.5 s: 2.5)."""
    import subprocess
    import sys
    if os.environ.get("NUMBA_DISABLE_JIT", "0") != "0":
        pytest.skip("NUMBA_DISABLE_JIT: the kernel is interpreted, nothing to load")
    code = (
        "from rotor_rub_sim.core import jit\n"
        "from rotor_rub_sim.core.kernel import run_segment\n"
        "from rotor_rub_sim.core.params import table1_params\n"
        "from rotor_rub_sim.core.simulator import Simulator\n"
        "py = Simulator(table1_params(), 400.0, engine='python')\n"
        "assert py.load_kernel() == 0.0 and not jit.compiled(run_segment).signatures\n"
        "import types\n"
        "from rotor_rub_sim.core import simulator\n"
        "ticks = iter((1000.0, 1002.5))\n"
        "simulator.time = types.SimpleNamespace(perf_counter=lambda: next(ticks))\n"
        "sim = Simulator(table1_params(), 400.0)\n"
        "first = sim.load_kernel()\n"
        "assert first == 2.5 and jit.compiled(run_segment).signatures, first\n"
        "assert sim.load_kernel() == 0.0 and sim.sample_index == 0\n")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                       timeout=240)
    assert r.returncode == 0, r.stderr[-2000:]


def _hermite_value(y0, y1, d0, d1, s):
    """The cubic Hermite through (0, y0, d0) and (1, y1, d1), from its basis functions."""
    return ((2 * s**3 - 3 * s**2 + 1) * y0 + (s**3 - 2 * s**2 + s) * d0
            + (-2 * s**3 + 3 * s**2) * y1 + (s**3 - s**2) * d1)


def _hermite_cases(seed=11, n=1500):
    rng = np.random.default_rng(seed)
    cases = [tuple(c) for c in rng.normal(size=(n, 4))]
    # exactly a = 0 (a quadratic): p = s - s^2, interior max 1/4 at s = 1/2; and its mirror
    cases += [(0.0, 0.0, 1.0, -1.0), (0.0, 0.0, -1.0, 1.0), (1.0, 2.0, 1.0, 1.0)]
    return cases


def _single_extreme_substeps(s, seed, n):
    """(y0, y1, d0, d1, p, dp) of the random cubics with at most one interior extreme on
    the grid ``s`` (the sub-steps the event helpers are written for: a sub-step is far
    shorter than a whirl period), p the sampled cubic and dp its differences."""
    for y0, y1, d0, d1 in _hermite_cases(seed=seed, n=n):
        p = _hermite_value(y0, y1, d0, d1, s)
        dp = np.diff(p)
        if np.count_nonzero(np.diff(np.sign(dp[np.abs(dp) > 1e-12]))) <= 1:
            yield y0, y1, d0, d1, p, dp


def test_hermite_extreme_is_the_cubic_s_extreme_on_the_unit_interval():
    """kernel._hermite_extreme (the graze test's peak) against a 20001-point evaluation
    of the same cubic from its Hermite basis: never below the sampled max (above the
    sampled min), and within the grid's second-order error of it, for random cubics and
    the exact quadratic (a = 0) branch."""
    from rotor_rub_sim.core.kernel import _hermite_extreme
    s = np.linspace(0.0, 1.0, 20001)
    for y0, y1, d0, d1 in _hermite_cases():
        p = _hermite_value(y0, y1, d0, d1, s)
        scale = 1.0 + abs(y0) + abs(y1) + abs(d0) + abs(d1)
        hi = _hermite_extreme(y0, y1, d0, d1, True)
        lo = _hermite_extreme(y0, y1, d0, d1, False)
        assert p.max() - 1e-12 * scale <= hi <= p.max() + 1e-7 * scale
        assert p.min() - 1e-7 * scale <= lo <= p.min() + 1e-12 * scale
    assert _hermite_extreme(0.0, 0.0, 1.0, -1.0, True) == pytest.approx(0.25, rel=1e-15)
    assert _hermite_extreme(0.0, 0.0, -1.0, 1.0, False) == pytest.approx(-0.25, rel=1e-15)


def test_crosses_says_whether_the_gap_cubic_changes_side_within_the_step():
    """kernel._crosses against the sampled cubic, on the sub-steps it is written for
    (at most one interior extreme: a sub-step is far shorter than a whirl period): free,
    True iff the gap reaches >= 0 somewhere in (0, 1] (a graze entering and leaving
    within the step included); in contact, True iff it goes below 0."""
    from rotor_rub_sim.core.kernel import _crosses
    s = np.linspace(0.0, 1.0, 20001)
    seen = {"graze": 0, "dip": 0}
    for y0, y1, d0, d1, p, _ in _single_extreme_substeps(s, seed=5, n=4000):
        if y0 < 0.0:
            want = bool((p[1:] >= 0.0).any())
            margin = abs(p[1:].max())
            if margin > 1e-6:                          # not decided by the grid's resolution
                assert _crosses(y0, y1, d0, d1, False) == want, (y0, y1, d0, d1)
                seen["graze"] += want and y1 < 0.0
        if y0 >= 0.0:
            want = bool((p[1:] < 0.0).any())
            margin = abs(p[1:].min())
            if margin > 1e-6:
                assert _crosses(y0, y1, d0, d1, True) == want, (y0, y1, d0, d1)
                seen["dip"] += want and y1 >= 0.0
    assert seen["graze"] > 20 and seen["dip"] > 20    # both within-step branches exercised



@pytest.mark.parametrize("peak, opens", [(0.0, True), (-1e-12, False), (1e-12, True)])
def test_crosses_counts_a_graze_that_just_touches_as_contact(peak, opens):
    """The within-step graze test uses the end value's rule (y1 >= 0 opens): a gap cubic
    whose interior maximum is exactly the clearance opens a contact, one a hair below
    does not; in contact, a dip exactly to it does not separate (y1 < 0 separates)."""
    from rotor_rub_sim.core.kernel import _crosses
    # p(s) = -4 (s - 1/2)^2 + peak: y0 = y1 = peak - 1, slopes +-4, exact in binary
    assert _crosses(peak - 1.0, peak - 1.0, 4.0, -4.0, False) is opens
    # mirrored: in contact, p(s) = 4 (s - 1/2)^2 - peak dips to -peak
    assert _crosses(1.0 - peak, 1.0 - peak, -4.0, 4.0, True) is (peak > 0.0)

def test_hermite_first_root_is_the_first_zero_of_the_gap_cubic():
    """kernel._hermite_first_root (where a contact opens or closes within a sub-step)
    against the first grid point of the sampled cubic on the other side: rising from
    y0 < 0, the first s with p >= 0, falling from y0 >= 0 the first with p <= 0, on
    single-extreme sub-steps that do cross (a graze that turns back before s = 1
    included), and the quadratic (a = 0) graze in closed form."""
    from rotor_rub_sim.core.kernel import _hermite_first_root
    s = np.linspace(0.0, 1.0, 20001)
    seen = {"graze": 0, "through": 0}
    for y0, y1, d0, d1, p, dp in _single_extreme_substeps(s, seed=7, n=3000):
        rising = y0 < 0.0
        side = p if rising else -p
        if side[1:].max() < 1e-6:                     # no crossing, or a grid-scale touch
            continue
        k = int(np.argmax(side >= 0.0))
        if k == 0 or abs(dp[k - 1]) < 1e-9:
            continue
        root = _hermite_first_root(y0, y1, d0, d1, rising)
        assert s[k - 1] - 1e-9 <= root <= s[k] + 1e-9, (y0, y1, d0, d1, rising)
        seen["graze" if (y1 < 0.0) == rising else "through"] += 1
    assert seen["graze"] > 20 and seen["through"] > 200
    # p = -s^2 + s - 0.1 (a = 0): enters at (1 - sqrt(0.6)) / 2, leaves before s = 1
    assert _hermite_first_root(-0.1, -0.1, 1.0, -1.0, True) == pytest.approx(
        (1.0 - np.sqrt(0.6)) / 2.0, rel=1e-12)
    assert _hermite_first_root(0.1, 0.1, -1.0, 1.0, False) == pytest.approx(
        (1.0 - np.sqrt(0.6)) / 2.0, rel=1e-12)
    # p = -1/16 + s - 5/2 s^2 (a = 0 exactly, dyadic data): peak at s = 0.2, past which
    # p stays below 0 (p(1/2) < 0): enters at (1 - sqrt(3/8)) / 5; mirrored for falling
    root = (1.0 - np.sqrt(0.375)) / 5.0
    assert _hermite_first_root(-0.0625, -1.5625, 1.0, -4.0, True) == pytest.approx(root, rel=1e-12)
    assert _hermite_first_root(0.0625, 1.5625, -1.0, 4.0, False) == pytest.approx(root, rel=1e-12)


def test_poincare_time_is_the_first_time_the_ramped_angle_reaches_the_target():
    """kernel._poincare_time against the roots of theta0 + w tau + a tau^2 / 2 = target
    (numpy's): the smallest root in (0, h], else -1, for run-ups, coast-downs that stop
    short of the target, and constant speed (the speed stays >= 0 over the step: the
    angle never turns back, so a target behind theta0 is never reached)."""
    from rotor_rub_sim.core.kernel import _poincare_time
    rng = np.random.default_rng(3)
    found = 0
    for _ in range(3000):
        w = rng.uniform(0.0, 800.0)
        a = rng.choice([0.0, rng.uniform(-4e5, 4e5)])
        h = rng.uniform(1e-5, 2e-3)
        if w + a * h < 0.0:
            continue                                  # the shaft does not turn back in a step
        theta0 = rng.uniform(0.0, 6.0)
        dth = rng.uniform(-0.2, 1.2) * max(w * h, 1e-3)
        roots = np.roots([0.5 * a, w, -dth]) if a != 0.0 else (
            np.array([dth / w]) if w > 0.0 else np.array([]))
        real = [r.real for r in np.atleast_1d(roots) if abs(r.imag) <= 1e-12 * max(1.0, abs(r))]
        inside = [r for r in real if 0.0 < r <= h]
        if any(abs(r - h) < 1e-9 * h or abs(r) < 1e-9 * h for r in real):
            continue                                  # on the interval's edge: round-off decides
        got = _poincare_time(theta0, w, a, theta0 + dth, h)
        if inside:
            found += 1
            assert got == pytest.approx(min(inside), rel=1e-7), (w, a, h, dth)
        else:
            assert got == -1.0, (w, a, h, dth)
    assert found > 500
    assert _poincare_time(1.0, 100.0, 0.0, 1.0, 1e-3) == -1.0       # already there: not again
    assert _poincare_time(0.0, 0.0, 2.0, 1.0, 2.0) == pytest.approx(1.0, rel=1e-15)  # from rest


@pytest.mark.parametrize("levels", [4, 8, 12])
def test_largest_size_is_the_largest_tabled_sub_step_not_above_the_limit(levels):
    """kernel._largest_size against the table's sizes enumerated as propagator.build_tables
    lays them out (index 0 the main step of 2^levels units, 1 + (d-1) 15 + (j-1) j units of
    16^(D-d), D = levels / 4): the largest size <= limit and its index, every limit."""
    from rotor_rub_sim.core.kernel import _largest_size
    D = levels // 4
    table = {0: 2 ** levels}
    for d in range(1, D + 1):
        for j in range(1, 16):
            table[1 + (d - 1) * 15 + (j - 1)] = j * 16 ** (D - d)
    for limit in range(1, 2 ** levels + 40):
        size, index = _largest_size(limit, levels)
        want = max(v for v in table.values() if v <= limit)
        assert (size, table[index]) == (want, want), (limit, size, index)


@pytest.mark.parametrize("target", [480.0, 640.0])
def test_friction_opposes_the_slip_through_a_speed_ramp(target):
    """Coulomb's law in a coast-down and a run-up (2000 rad/s^2) with both points rubbing:
    the disc surface slides at x' - Omega R < 0 (Omega R ~ 50 m/s against x' of mm/s),
    so at every contact sample the friction along x is +mu times the normal force. The
    kernel takes Omega at each sub-step's end from the ramp (a wrong speed there, e.g.
    one that turns negative in a coast-down, flips the friction)."""
    p = table1_params()
    sim = Simulator(p, 560.0)
    sim.advance(2000)
    sim.set_speed(target, 2000.0)
    blk = sim.advance(400)
    assert blk.speed[0] != blk.speed[-1]
    mu = p["contact"]["friction"]
    on = blk.normal > 1e-3
    assert on[:, 0].any() and on[:, 1].any()
    assert blk.friction[on] == pytest.approx(mu * blk.normal[on], rel=1e-9)


# ------------------------------------------------ the Simulator's settings and its API

@pytest.mark.parametrize("kwargs,match", [
    (dict(max_step=0.0), r"max_step = 0.0: must be > 0 \(s\)"),
    (dict(max_step=float("nan")), r"max_step = nan: must be > 0"),
    (dict(speed=-1.0), r"speed = -1.0: must be >= 0 \(rad/s\)"),
    (dict(speed=float("inf")), r"speed = inf: must be >= 0"),
    (dict(initial="zero"), r"initial = 'zero': must be 'linear' or 'rest'"),
    (dict(keep_band=0.0), r"keep_band = 0.0: must be > 0 \(rad/s\)"),
    (dict(keep_band=-3.0), r"keep_band = -3.0: must be > 0"),
    (dict(record="velocities"), r"record = 'velocities': 'probes', 'readings', 'all'"),
])
def test_simulator_settings_out_of_range_are_refused_naming_them(kwargs, match):
    args = dict(speed=250.0)
    args.update(kwargs)
    with pytest.raises(ValueError, match=match):
        Simulator(table1_params(), **args)


def test_simulator_settings_at_their_bounds_are_taken():
    """speed 0 (standstill) and a tiny positive keep_band / max_step are in range."""
    assert Simulator(table1_params(), 0.0).speed == 0.0
    sim = Simulator(table1_params(), 250.0, keep_band=1e-3, max_step=2.5e-5)
    assert sim.keep_band == 1e-3 and sim.steps_per_sample == 4 and sim.h == 2.5e-5


def test_advance_refuses_negative_counts_and_empty_pieces():
    sim = Simulator(table1_params(), 250.0)
    with pytest.raises(ValueError, match="n_samples = -1: must be >= 0"):
        sim.advance(-1)
    with pytest.raises(ValueError, match="piece = 0: must be >= 1 sample"):
        sim.advance(5, piece=0)
    assert len(sim.advance(0)) == 0 and sim.sample_index == 0
    assert len(sim.advance(3, piece=1)) == 3 and sim.sample_index == 3


def test_advance_in_pieces_reports_progress_between_pieces_and_gives_the_same_samples():
    """piece = 5 over 23 samples: kernel calls of 5, 5, 5, 5, 3, progress after each
    (done, total); the samples bit for bit those of one call. advance_in_pieces(0)
    reports (0, 0) once; unrecorded it returns None."""
    from rotor_rub_sim.core.runs import advance_in_pieces
    a, b = Simulator(table1_params(), 550.0), Simulator(table1_params(), 550.0)
    calls = []
    pieced = a.advance(23, piece=5, progress=lambda d, n: calls.append((d, n)))
    whole = b.advance(23)
    assert calls == [(5, 23), (10, 23), (15, 23), (20, 23), (23, 23)]
    assert np.array_equal(pieced.t, whole.t) and np.array_equal(pieced.probes, whole.probes)
    assert np.array_equal(a.z, b.z)
    calls.clear()
    assert len(advance_in_pieces(a, 0, progress=lambda d, n: calls.append((d, n)))) == 0
    assert calls == [(0, 0)]
    assert advance_in_pieces(a, 4, record=False) is None and a.sample_index == 27


def test_a_transducer_only_update_keeps_the_rotor_model_and_its_tables():
    """Overrides that only touch transducers.* change what the probes read, not the
    rotor: the model and its cached tables are kept (the same objects); one rotor key
    among them rebuilds the model."""
    sim = Simulator(table1_params(), 550.0)
    sim.advance(10)
    model, tables = sim.model, dict(sim._tables)
    sim.update_params({"transducers.scale_factor": 7.0})
    assert sim.params["transducers"]["scale_factor"] == 7.0
    assert sim.model is model and sim._tables == tables and tables
    sim.update_params({"transducers.scale_factor": 8.0, "contact.friction": 0.2})
    assert sim.model is not model and sim.params["contact"]["friction"] == 0.2


def test_max_poincare_caps_the_sections_and_the_next_advance_keeps_the_phase():
    """advance(n, max_poincare=1) keeps the first section only; the next advance's
    sections are at the shaft phase again (the next target resynchronised past the
    sections not kept): the same times as one uncapped run's in that stretch."""
    capped, free = Simulator(table1_params(), 550.0), Simulator(table1_params(), 550.0)
    first = capped.advance(600, max_poincare=1)
    ref = free.advance(1200)
    assert len(first.poincare_t) == 1 and first.poincare_t[0] == ref.poincare_t[0]
    second = capped.advance(600)
    later = ref.poincare_t[ref.poincare_t > 600 / 10_000.0]
    assert len(later) == 5 and np.allclose(second.poincare_t, later, rtol=0, atol=1e-12)


def test_simulate_refuses_a_standstill_and_a_negative_settle():
    with pytest.raises(ValueError, match="speed = 0.0: must be > 0 rad/s"):
        simulate(table1_params(), 0.0, revolutions=1)
    with pytest.raises(ValueError, match="settle_revolutions must be >= 0"):
        simulate(table1_params(), 550.0, settle_revolutions=-1, revolutions=1)
    assert len(simulate(table1_params(), 550.0, settle_revolutions=0, revolutions=0.1).block) == \
        int(np.ceil(0.1 * 2 * np.pi / 550.0 * 10_000.0))


# ------------------------------------------ the Radau reference's own parts, by hand

def test_radau_reference_unbalance_is_each_disc_s_m_e_omega_squared_force():
    """_Rhs at rest (y = 0, contact off): M times its acceleration is the unbalance
    force alone, m e Omega^2 (cos, sin)(Omega t + phi) at each disc (phi = 0 at the
    compressor, the phase difference at the turbine), nothing elsewhere; no velocity
    change of the displacements."""
    from rotor_rub_sim.core.reference import _Rhs
    p = apply_overrides(table1_params(), NO_CONTACT)
    speed = 400.0
    rhs = _Rhs(p, speed, 1)
    n, m = rhs.n, rhs.model
    xi = p["unbalance_phase_difference"]
    for t in (0.0, 1.3e-3, 7.77e-3):
        dy = rhs(t, np.zeros(2 * n))
        assert np.array_equal(dy[:n], np.zeros(n))
        want = np.zeros(n)
        for disc, phi in (("compressor", 0.0), ("turbine", xi)):
            me = p["discs"][disc]["mass"] * p["discs"][disc]["eccentricity"]
            ix, iy = m.disc_dofs(disc)
            want[ix] = me * speed**2 * np.cos(speed * t + phi)
            want[iy] = me * speed**2 * np.sin(speed * t + phi)
        np.testing.assert_allclose(m.M @ dy[n:], want, rtol=0, atol=1e-9 * np.abs(want).max())


def test_radau_reference_with_contact_off_is_the_frequency_domain_steady_state():
    """Contact off, the reference starts on the linear steady state and stays on it: its
    samples (k / fs, k = 1 .. floor(T fs)) and its Poincare sections (2 pi k / Omega,
    k = 1 .. floor(revolutions)) are the closed-form frequency-domain solution at those
    times, to 1e-9 of the orbit (measured 1.2e-11 at rtol 1e-10); no onset, no force."""
    p = apply_overrides(table1_params(), NO_CONTACT)
    speed = 550.0
    ref = reference_simulate(p, speed, revolutions=2.5)
    T = 2.5 * 2 * np.pi / speed
    assert np.allclose(ref.t, np.arange(1, int(T * 10_000.0) + 1) / 10_000.0, rtol=0, atol=1e-15)
    np.testing.assert_allclose(ref.poincare_t, [2 * np.pi / speed, 4 * np.pi / speed],
                               rtol=1e-15)
    for times, u, v in ((ref.t, ref.u, ref.v), (ref.poincare_t, ref.poincare_u, ref.poincare_v)):
        u_ss, v_ss = steady_state(ref.model, speed, times)
        assert np.abs(u - u_ss).max() < 1e-9 * np.abs(u_ss).max()
        assert np.abs(v - v_ss).max() < 1e-9 * np.abs(v_ss).max()
    assert ref.onsets == [] and not ref.normal.any() and not ref.friction.any() and ref.nfev > 0
    # whole revolutions: the last section is at T (clamped there, never a hair past)
    two = reference_simulate(p, speed, revolutions=2)
    assert len(two.poincare_t) == 2 and two.poincare_t[-1] <= 2 * 2 * np.pi / speed
    assert two.poincare_t[-1] == pytest.approx(4 * np.pi / speed, rel=1e-15)


def test_radau_reference_events_watch_the_enabled_points_for_the_next_mode_change():
    """One terminal event per enabled convex point: the gap y - clearance, crossed upwards
    (+1) while out of contact, downwards (-1) while in contact; a disabled point has
    none."""
    from rotor_rub_sim.core.reference import _Rhs
    p = apply_overrides(table1_params(), {"contact.convex_points.1.enabled": False})
    rhs = _Rhs(p, 300.0, 1)
    (ev,) = rhs.events()
    pt = rhs.points[0]
    assert ev.point == 0 and ev.terminal and ev.direction == 1.0
    y = np.zeros(2 * rhs.n)
    y[pt["iy"]] = pt["clear"] + 3e-6
    assert ev(0.0, y) == pytest.approx(3e-6, rel=1e-9)
    rhs.mode[0] = True
    (ev,) = rhs.events()
    assert ev.direction == -1.0
    both = _Rhs(table1_params(), 300.0, 1)
    assert [e.point for e in both.events()] == [0, 1]


# ------------------------------------------- simulator@held-out4's survivors answered

def test_set_state_refuses_a_longer_or_two_dimensional_velocity():
    """The shape check is for equality: a v one longer, or (n, 1), is refused with the
    same message as a shorter one (not a numpy broadcasting error, nor taken)."""
    sim = Simulator(table1_params(), 250.0)
    n = sim.model.ndof
    for v in (np.zeros(n + 1), np.zeros((n, 1)), np.zeros((1, n))):
        with pytest.raises(ValueError, match=rf"state: u and v must have shape \({n},\)"):
            sim.set_state(np.zeros(n), v)


def test_default_poincare_sections_are_at_whole_turns_of_the_shaft():
    """poincare_phase defaults to 0: the sections are at theta = 2 pi k, t = 2 pi k / Omega."""
    blk = Simulator(table1_params(), 550.0).advance(1200)
    k = np.arange(1, len(blk.poincare_t) + 1)
    assert len(k) == int(1200 / 10_000.0 * 550.0 / (2 * np.pi))
    np.testing.assert_allclose(blk.poincare_t, 2 * np.pi * k / 550.0, rtol=0, atol=1e-12)


def test_max_poincare_caps_the_sections_only_not_the_contact_events():
    """max_poincare = 0 or 1 over a rubbing stretch (46 contact onsets and separations in
    1200 samples at 550 rad/s): the events are all recorded, the same as uncapped."""
    free = Simulator(table1_params(), 550.0).advance(1200)
    assert len(free.events) > 40
    for cap in (0, 1):
        blk = Simulator(table1_params(), 550.0).advance(1200, max_poincare=cap)
        assert len(blk.poincare_t) == cap
        assert np.array_equal(blk.events, free.events)


def test_max_poincare_leaves_room_for_every_contact_event_of_a_long_advance():
    """max_poincare = 0 over 4000 rubbing samples at 550 rad/s (~140 contact onsets and
    separations): every event the kernel located is in the block (its counter), as many as
    uncapped; the event rows once followed the capped section count (room for 128)."""
    from rotor_rub_sim.core.slots import STAT_EVENTS
    sim = Simulator(table1_params(), 550.0)
    blk = sim.advance(4000, max_poincare=0)
    assert len(blk.poincare_t) == 0
    assert len(blk.events) == sim.stats[STAT_EVENTS] > 130


@pytest.mark.parametrize("room", [(0, 0), (0, 3)])
def test_a_call_that_overflows_the_event_log_is_repeated_with_room_for_every_event(
        monkeypatch, room):
    """The event log's first room is only a guess: with none (or 3 rows) for ~140 contact
    events, every kernel call that fills it is repeated from its start with more room.
    The blocks (samples, forces, sections, events) and the counters are then the ones
    of the default room bit for bit, over several calls and a fault-free rub."""
    import rotor_rub_sim.core.simulator as simulator_module
    from rotor_rub_sim.core.slots import STAT_EVENTS

    def run():
        sim = Simulator(table1_params(), 550.0)
        return sim, [sim.advance(n, piece=700) for n in (1500, 2500)]

    ref_sim, ref = run()
    monkeypatch.setattr(simulator_module, "EVENT_ROOM_PER_TURN", room[0])
    monkeypatch.setattr(simulator_module, "EVENT_ROOM_MARGIN", room[1])
    sim, got = run()
    assert sum(len(b.events) for b in got) == sim.stats[STAT_EVENTS] > 130
    np.testing.assert_array_equal(sim.stats, ref_sim.stats)
    np.testing.assert_array_equal(sim.z, ref_sim.z)
    for b, r in zip(got, ref):
        for name in ("t", "u", "v", "probes", "normal", "friction", "contact",
                     "poincare_t", "poincare_z", "events", "keyphasor"):
            np.testing.assert_array_equal(getattr(b, name), getattr(r, name), err_msg=name)


@pytest.mark.parametrize("vx", [-0.05, 0.05])
def test_friction_at_standstill_opposes_the_disc_s_own_sliding(vx):
    """At 0 rad/s the sliding speed at a convex point is the disc's x velocity alone
    (v_s = x' - Omega R = x'): a disc 2 um into its point and moving at x' = vx feels
    friction -mu F_n sign(vx) (|vx| far above the regularisation), the other disc, out
    of contact, none."""
    p = apply_overrides(table1_params(), {"contact.law": "piecewise_linear"})
    sim = Simulator(p, 0.0, initial="rest")
    n = sim.model.ndof
    ix, iy = sim.model.disc_dofs("compressor")
    u, v = np.zeros(n), np.zeros(n)
    u[iy] = p["contact"]["convex_points"][0]["clearance"] + 2e-6
    v[ix] = vx
    sim.set_state(u, v)
    blk = sim.advance(1)
    fn = blk.normal[0, 0]
    assert fn > 0 and blk.normal[0, 1] == 0 and blk.friction[0, 1] == 0
    assert blk.friction[0, 0] == pytest.approx(-0.1 * fn * np.sign(vx), rel=1e-12)


# ------------------------------------------- simulator@held-out5's survivors answered

def test_keyphasor_marks_in_a_ramp_are_where_the_angle_makes_whole_turns():
    """Run-up 200 -> 260 rad/s at 1500 rad/s^2: each mark is the instant the shaft angle,
    quadratic between samples (theta_k + w_k tau + a tau^2 / 2 with the recorded angle,
    speed and acceleration of that interval), reaches 2 pi n: n = 1, 2, ... once each."""
    p = apply_overrides(table1_params(), NO_CONTACT)
    sim = Simulator(p, 200.0)
    sim.set_speed(260.0, 1500.0)
    blk = sim.advance(600)
    t = np.concatenate([[0.0], blk.t])
    th = np.concatenate([[0.0], blk.theta])
    w = np.concatenate([[200.0], blk.speed])
    marks = blk.keyphasor
    assert len(marks) == int(th[-1] / (2 * np.pi)) and blk.speed[-1] == 260.0
    k = np.searchsorted(t, marks, side="right") - 1
    tau = marks - t[k]
    angle = th[k] + w[k] * tau + 0.5 * blk.accel[k] * tau**2
    np.testing.assert_allclose(angle, 2 * np.pi * np.arange(1, len(marks) + 1), rtol=0, atol=1e-9)
    assert np.any(blk.accel[k] != 0)         # marks inside the ramp, not only after it


def test_a_hold_after_a_ramp_is_the_steady_run_at_the_target_bit_for_bit():
    """A ramp 300 -> 305 rad/s at 500 rad/s^2 ends on sample 100 exactly at the target;
    the hold after it is one constant-speed segment: the same samples, bit for bit, as a
    simulator given that state and the speed at once (no ramp)."""
    a = Simulator(table1_params(), 300.0)
    a.set_speed(305.0, 500.0)
    a.advance(100)
    assert a.speed == 305.0
    b = Simulator(table1_params(), 305.0)
    b.restore_state(a.capture_state())
    b.set_speed(305.0)
    ha, hb = a.advance(400), b.advance(400)
    for name in ("probes", "u", "normal", "theta", "poincare_t", "keyphasor", "events"):
        assert np.array_equal(getattr(ha, name), getattr(hb, name)), name


# ------------------------------- round 10: simulator / runs paths no test pinned yet
def test_the_run_summary_reports_the_block_s_own_figures():
    """SimulationResult.summary (the CLI's JSON) and contact_summary, by hand from the
    run's block and counters: each point's disc and enabled flag from the params, peak
    force and contact fraction of the recorded samples, the Poincare y and y' of each
    disc, the step 1 / (rate x steps per sample), the integrator's events (settle
    included) and fixed-point failures; a disabled point reports zeros; with no wall time
    the real-time factor is infinite."""
    from dataclasses import replace

    from rotor_rub_sim.core.slots import STAT_EVENTS
    p = apply_overrides(table1_params(), {"contact.convex_points.1.enabled": False})
    res = simulate(p, 250.0, settle_revolutions=2, revolutions=3, sample_rate=5000.0)
    b = res.block
    rows = res.contact_summary()
    assert [(r["disc"], r["enabled"]) for r in rows] == [
        (cp["disc"], cp["enabled"]) for cp in p["contact"]["convex_points"]]
    assert rows[0]["peak_force"] == float(b.normal[:, 0].max()) > 0.0
    assert rows[0]["contact_fraction"] == pytest.approx(float(b.contact[:, 0].mean()))
    assert 0.0 < rows[0]["contact_fraction"] < 1.0
    assert {k: rows[1][k] for k in ("peak_force", "mean_force", "contact_fraction", "impacts",
                                    "mean_impact_velocity")} == dict.fromkeys(
        ("peak_force", "mean_force", "contact_fraction", "impacts", "mean_impact_velocity"), 0)
    s = res.summary()
    assert (s["speed"], s["revolutions"], s["settle_revolutions"], s["sample_rate"]) == \
        (250.0, 3, 2, 5000.0)
    for disc in ("compressor", "turbine"):
        y, yd = res.poincare(disc)
        assert len(y) == 3 and s["discs"][disc] == {"poincare_y": y.tolist(),
                                                   "poincare_ydot": yd.tolist()}
    assert s["contacts"] == rows
    integ = s["integrator"]
    assert integ["step_s"] == res.step == 1.0 / 5000.0 / 2   # 2 steps a sample at 5 kHz
    assert integ["events"] == int(res.stats[STAT_EVENTS]) >= len(b.events) > 0
    assert integ["fixed_point_failures"] == 0
    assert s["realtime_factor"] == res.simulated_time_s / res.wall_time_s
    assert replace(res, wall_time_s=0.0).realtime_factor == float("inf")


def test_simulate_s_defaults_are_the_documented_ones():
    """simulate(params, speed) with every keyword left out is the run with the documented
    defaults written out (settle 100 and record 50 revolutions at 10 kHz, one element a
    segment, 1e-4 s steps, probes recorded, the linear steady state to start, sections
    at phase 0, all modes kept), sample for sample."""
    p = table1_params()
    got = simulate(p, 800.0)
    want = simulate(p, 800.0, settle_revolutions=100, revolutions=50, sample_rate=10_000.0,
                    elements_per_segment=1, max_step=1.0e-4, record="probes",
                    initial="linear", poincare_phase=0.0, keep_band=None, engine="auto")
    assert (got.revolutions, got.settle_revolutions, got.sample_rate, got.step) == \
        (50, 100, 10_000.0, 1.0e-4)
    assert len(got.block.t) == int(np.ceil(50 * 2 * np.pi / 800.0 * 10_000.0))
    assert got.model.ndof == want.model.ndof
    for name in ("t", "u", "v", "probes", "probe_velocities", "normal", "friction", "contact",
                 "poincare_t", "poincare_z",
                 "events", "keyphasor"):
        np.testing.assert_array_equal(getattr(got.block, name), getattr(want.block, name),
                                      err_msg=name)
    np.testing.assert_array_equal(got.stats, want.stats)


def test_simulate_refuses_params_that_are_not_the_given_simulator_s():
    """simulate(params, simulator=sim) runs sim's own model: params (or overrides) that
    validate to another model are refused, naming the field, before anything runs; the
    simulator's params given again unvalidated (a copy) are accepted."""
    import copy
    p = table1_params()
    sim = Simulator(p, 500.0, sample_rate=5000.0)
    state = sim.capture_state()
    other = apply_overrides(p, {"contact.friction": 0.2})
    for kwargs in ({"params": other}, {"params": p, "overrides": {"contact.friction": 0.2}}):
        with pytest.raises(ValueError, match="params .with overrides.: differ"):
            simulate(kwargs["params"], 550.0, settle_revolutions=1, revolutions=1,
                     overrides=kwargs.get("overrides"), simulator=sim)
    assert sim.capture_state() == state
    res = simulate(copy.deepcopy(sim.params), 550.0, settle_revolutions=0, revolutions=1,
                   simulator=sim)
    assert res.params == sim.params


def test_simulate_continues_a_given_simulator_at_its_rate_and_the_new_speed():
    """simulate(simulator=sim) (the sweeps' path): the simulator's own sample rate (not the
    argument), its speed set at once, settle unrecorded then the record, continuing its
    state and sample clock: the samples of the same steps done by hand on a copy; the
    params it was made with taken as they are (not validated again)."""
    p = table1_params()
    sim = Simulator(p, 500.0, sample_rate=5000.0)
    sim.advance(40)
    twin = Simulator(p, 500.0, sample_rate=5000.0)
    twin.restore_state(sim.capture_state())
    res = simulate(p, 550.0, settle_revolutions=1, revolutions=2, sample_rate=10_000.0,
                   simulator=sim)
    per_rev = 2 * np.pi / 550.0 * 5000.0
    settle, recorded = int(round(per_rev)), int(np.ceil(2 * per_rev))
    twin.set_speed(550.0)
    twin.advance(settle, record=False)
    ref = twin.advance(recorded)
    assert res.sample_rate == 5000.0 and sim.speed == 550.0
    assert len(res.block) == recorded
    assert res.block.t[0] == pytest.approx((40 + settle + 1) / 5000.0, abs=1e-12)
    assert np.array_equal(res.block.probes, ref.probes)
    assert np.array_equal(res.block.poincare_t, ref.poincare_t)
    assert res.params is sim.params and res.model is sim.model


def test_simulate_reports_its_progress_by_stage(monkeypatch):
    """simulate's progress(stage, done, total): the settle stage, then the record stage,
    after each kernel call of at most PIECE_SAMPLES samples (100 here); no settle
    reports (0, 0) once."""
    from rotor_rub_sim.core import runs
    monkeypatch.setattr(runs, "PIECE_SAMPLES", 100)
    per_rev = 2 * np.pi / 550.0 * 10_000.0
    for settle_revs, settle_calls in ((1, [(100, 114), (114, 114)]), (0, [(0, 0)])):
        calls = []
        res = simulate(table1_params(), 550.0, settle_revolutions=settle_revs, revolutions=2,
                       progress=lambda *a: calls.append(a))
        assert round(settle_revs * per_rev) == settle_calls[-1][1]
        n = len(res.block)
        assert n == int(np.ceil(2 * per_rev)) == 229
        assert calls == [("settle", *c) for c in settle_calls] + [
            ("record", 100, n), ("record", 200, n), ("record", n, n)]



def test_each_ramp_segment_ends_with_the_shaft_angle_states_on_the_closed_form_angle():
    """The tables of a ramp segment turn the shaft-angle states (cos, sin) at one speed,
    the segment's mean: over the segment that is exactly the angle theta0 + w0 T + a T^2 / 2
    of the constant acceleration (tables at its first or last speed would be a T^2 / 2 =
    1.25e-4 rad off here), so at each segment's end the propagated states are cos and sin of
    the closed-form angle (segments of 0.5 rad/s: 5 samples at 1000 rad/s^2)."""
    sim = Simulator(table1_params(), 300.0)
    sim.set_speed(310.0, 1000.0)
    for _ in range(4):
        sim.advance(5)
        assert sim.sample_index == sim._seg[4]   # at the segment's end
        assert sim.z[-2] == pytest.approx(np.cos(sim.theta), abs=1e-9)
        assert sim.z[-1] == pytest.approx(np.sin(sim.theta), abs=1e-9)
    assert sim.speed == pytest.approx(302.0, abs=1e-9)


def test_a_divergence_names_the_kernel_call_and_the_largest_finite_reading():
    """The DivergenceError of an advance in pieces whose second kernel call overflows (the
    state made to overflow between the calls, from the progress callback): its time is the
    first non-finite sample's, its text names that call's start, the speed and the largest
    probe reading (mm) of the finite samples before it, which its block holds."""
    from rotor_rub_sim.core.simulator import DivergenceError
    sim = Simulator(table1_params(), 400.0)
    sim.advance(50)
    with pytest.raises(DivergenceError) as exc:
        sim.advance(200, piece=10, progress=lambda done, n: _overflowing(sim))
    err = exc.value
    finite = np.isfinite(err.block.probes).all(axis=1)
    assert finite[:10].all() and not finite[10:].any() and len(finite) == 20
    assert err.t == pytest.approx(61 / 10_000.0, abs=1e-12)
    largest = np.abs(err.block.probes[:10]).max() * 1e3
    text = str(err)
    assert f"not finite at t = {61 / 10_000.0:.6g} s" in text
    assert f"(speed {400.0:.6g} rad/s; the kernel call from t = {60 / 10_000.0:.6g} s)" in text
    assert f"largest finite probe reading {largest:.4g} mm" in text
