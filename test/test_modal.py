"""Modal propagation (issue 16) against the dense propagator it replaces.

The block-diagonal modal form propagates the same linear system with the same ETD2 /
event-location scheme, so with every mode kept it must give the dense answer to
round-off (contacts rubbing, faults on); truncated with the static correction it
must stay within 0.5 % of the full model in peak force and Poincare y.
"""
import numpy as np
import pytest

from rotor_rub_sim.core.modal_tables import build_modal_tables, phi12
from rotor_rub_sim.core.params import apply_overrides, table1_params
from rotor_rub_sim.core.propagator import build_tables
from rotor_rub_sim.core.simulator import Simulator
from rotor_rub_sim.core.runs import simulate

ALL_FAULTS = {"faults.misalignment.enabled": True, "faults.crack.enabled": True,
              "faults.crack.model": "gasch", "faults.crack.depth_ratio": 0.3,
              "faults.cross_coupling.enabled": True,
              "faults.cross_coupling.station": "compressor",
              "faults.cross_coupling.speed_coefficient": 200.0}


def test_phi_functions_series_and_closed_form_agree():
    x = np.array([1e-12, 0.3 + 0.2j, 0.999, 1.001, -3.0 + 40j, -40.0])
    p1, p2 = phi12(x)
    ref1 = np.array([1 + x[0] / 2, *((np.exp(x[1:]) - 1) / x[1:])])
    assert np.allclose(p1, ref1, rtol=1e-12)
    # phi2 = (phi1 - 1) / x
    assert np.allclose(p2[1:], (p1[1:] - 1) / x[1:], rtol=1e-9)
    assert p2[0] == pytest.approx(0.5)


def _dense_and_modal_tables(sim):
    """The dense and the (untruncated) modal tables of ``sim``'s model at 550 rad/s and an
    acceleration of 3 rad/s^2."""
    dense = build_tables(sim.model, 550.0, 3.0, sim.h, sim.levels, sim.input_dofs,
                         sim.faults.loads)
    modal = build_modal_tables(sim.model, 550.0, 3.0, sim.h, sim.levels, sim.input_dofs,
                               sim.faults.loads, sim.out_rows)
    assert modal is not None and modal.modes_kept == 2 * sim.model.ndof
    return dense, modal


def test_modal_tables_reproduce_the_dense_tables():
    """T Phi_blocks T^-1 and T Gam are the dense tables at every tabled sub-step size."""
    p = apply_overrides(table1_params(), ALL_FAULTS)
    sim = Simulator(p, 550.0, modal=False)
    dense, modal = _dense_and_modal_tables(sim)
    nq = modal.T.shape[1]
    for lv in (0, 1, 17, len(dense.Phi) - 1):
        blocks = np.zeros((nq, nq))
        for b in range(nq // 2):
            blocks[2 * b:2 * b + 2, 2 * b:2 * b + 2] = modal.Pb[lv, b].reshape(2, 2)
        phi = modal.T @ blocks @ modal.Tinv
        scale = np.abs(dense.Phi[lv]).max(axis=1, keepdims=True)
        assert np.abs(phi - dense.Phi[lv]).max() / scale.max() < 1e-9
        for mine, ref in ((modal.T @ modal.Gd[lv], dense.Gd[lv]),
                          (modal.T @ modal.G1[lv], dense.Gam1[lv])):
            err = np.abs(mine - ref).max(axis=0) / np.abs(ref).max(axis=0)
            assert np.all(err < 1e-8), err


@pytest.mark.parametrize("faults", [False, True])
@pytest.mark.parametrize("speed", [250.0, 550.0])
def test_modal_run_equals_dense_run(speed, faults):
    """Contacts rubbing (both at 550 rad/s), faults on or off, 0.4 s: the same samples,
    the same contact events, probes and forces equal to round-off."""
    p = apply_overrides(table1_params(), ALL_FAULTS) if faults else table1_params()
    runs = []
    for modal in (False, True):
        sim = Simulator(p, speed, modal=modal)
        runs.append(sim.advance(4000))
        assert next(iter(sim._tables.values())).modal == int(modal)
    dense, modal = runs
    assert len(dense.events) == len(modal.events) > 10
    assert np.allclose(dense.events[:, :3], modal.events[:, :3], rtol=0, atol=1e-9)
    amp = np.abs(dense.probes).max()
    assert np.abs(dense.probes - modal.probes).max() < 1e-8 * amp
    assert np.abs(dense.normal - modal.normal).max() < 1e-8 * dense.normal.max()
    n = dense.u.shape[1]
    assert np.abs(dense.poincare_z[:, :n] - modal.poincare_z[:, :n]).max() < 1e-8 * amp
    assert np.array_equal(dense.contact, modal.contact)


@pytest.fixture(scope="module")
def truncation_runs():
    """12 and 24 elements at 250 and 550 rad/s: default band (2 pi / h) and every mode."""
    p = table1_params()
    out = {}
    for eps in (4, 8):
        for speed in (250.0, 550.0):
            out[eps, speed] = [simulate(p, speed, settle_revolutions=60, revolutions=10,
                                        elements_per_segment=eps, keep_band=band)
                               for band in (None, np.inf)]
    return out


@pytest.mark.parametrize("eps", [4, 8])
@pytest.mark.parametrize("speed", [250.0, 550.0])
def test_truncated_model_within_half_percent_of_the_full_one(truncation_runs, eps, speed):
    """Peak normal force of each point and Poincare y of both discs within 0.5 %."""
    _assert_within_half_percent(*truncation_runs[eps, speed])


def _assert_within_half_percent(cut, full):
    """Peak normal force of each point and Poincare y of both discs of the run ``cut``
    within 0.5 % of ``full``'s (the contacts rub)."""
    assert cut.stats[0] > 0
    for a, b in zip(cut.contact_summary(), full.contact_summary()):
        assert abs(a["peak_force"] - b["peak_force"]) <= 5e-3 * b["peak_force"] + 1e-12
    for disc in ("compressor", "turbine"):
        y, yf = cut.poincare(disc)[0], full.poincare(disc)[0]
        assert len(y) == len(yf) > 5
        assert np.abs(y - yf).max() <= 5e-3 * np.abs(yf).max()


def test_a_nyquist_band_on_24_elements_costs_the_coordinates_of_3_and_stays_accurate():
    """keep_band = pi / h (the step's Nyquist; docs/performance.md): 24 elements keep 32
    rotor modes, 34 coordinates like the 3-element model, and stay within the 0.5 % of the
    full model in peak force and Poincare y at 550 rad/s (measured ~1e-6 and ~3e-6)."""
    p = table1_params()
    sim = Simulator(p, 550.0, elements_per_segment=8, keep_band=np.pi / 1e-4)
    tab = sim.tables(550.0, 0.0)
    assert tab.modes_kept == 32 and tab.T.shape[1] == 34 and tab.truncated
    cut = simulate(p, 550.0, settle_revolutions=60, revolutions=10, elements_per_segment=8,
                   keep_band=np.pi / 1e-4)
    full = simulate(p, 550.0, settle_revolutions=60, revolutions=10, elements_per_segment=8,
                    keep_band=np.inf)
    _assert_within_half_percent(cut, full)


def test_truncation_keeps_the_band_and_corrects_statically():
    """24 elements: the modes above 2 pi / h are dropped; the static correction makes the
    static response to a contact force exact (R = K^-1 B minus the kept modes' part)."""
    p = table1_params()
    sim = Simulator(p, 300.0, elements_per_segment=8)
    tab = sim.tables(300.0, 0.0)
    assert tab.modal == 1 and tab.modes_kept < 2 * sim.model.ndof // 2
    n = sim.model.ndof
    # the static deflection under the unit inputs: from the kept modes (q = -Lambda^-1 w B)
    # plus R, it must equal K(300)^-1 b
    full = build_modal_tables(sim.model, 300.0, 0.0, sim.h, sim.levels, sim.input_dofs,
                              sim.faults.loads, sim.out_rows)
    lam_h = tab.h
    # the steady response to constant inputs after many main steps: q_inf = (I - Phi)^-1 Gam0
    nq = tab.T.shape[1]
    blocks = np.zeros((nq, nq))
    for b in range(nq // 2):
        blocks[2 * b:2 * b + 2, 2 * b:2 * b + 2] = tab.Pb[0, b].reshape(2, 2)
    gam0 = tab.Gd[0] + tab.G1[0]
    q_inf = np.linalg.solve(np.eye(nq) - blocks, gam0)
    u_static = (tab.T @ q_inf + tab.R)[:n]
    ref = np.linalg.solve(sim.model.stiffness_at(300.0), np.eye(n)[:, sim.input_dofs])
    u_ref = ref[:, :len(sim.input_dofs)]
    assert full.modes_kept == 2 * n and lam_h > 0
    assert np.abs(u_static[:, :len(sim.input_dofs)] - u_ref).max() < 1e-6 * np.abs(u_ref).max()


def test_modal_tables_of_an_overdamped_rotor_reproduce_the_dense_tables():
    """Soft (100 N/m), heavily damped (1e6 N s/m) supports: some modes are overdamped
    (real eigenvalues, the modal form's real-mode branch), and the modal tables still
    are the dense ones at every tabled sub-step size."""
    p = apply_overrides(table1_params(), {"supports.0.damping": 1e6, "supports.1.damping": 1e6,
                                          "supports.0.stiffness": 100.0,
                                          "supports.1.stiffness": 100.0})
    sim = Simulator(p, 550.0, modal=False)
    lam = np.linalg.eigvals(sim.model.state_matrix(550.0))
    assert np.sum(lam.imag == 0) >= 2
    dense, modal = _dense_and_modal_tables(sim)
    nq = modal.T.shape[1]
    assert modal.Pb.shape[1] == nq // 2
    for lv in (0, 1, len(dense.Phi) - 1):
        blocks = np.zeros((nq, nq))
        for b in range(nq // 2):
            blocks[2 * b:2 * b + 2, 2 * b:2 * b + 2] = modal.Pb[lv, b].reshape(2, 2)
        phi = modal.T @ blocks @ modal.Tinv
        assert np.abs(phi - dense.Phi[lv]).max() / np.abs(dense.Phi[lv]).max() < 1e-9
        for mine, ref in ((modal.T @ modal.Gd[lv], dense.Gd[lv]),
                          (modal.T @ modal.G1[lv], dense.Gam1[lv])):
            err = np.abs(mine - ref).max(axis=0) / np.abs(ref).max(axis=0)
            assert np.all(err < 1e-8), err


def _undamped(eccentricity=None):
    """Table 1 with undamped supports (and, if given, both discs' eccentricity): at a
    forward critical speed a rotor eigenvalue is the shaft angle's +-i Omega."""
    over = {"supports.0.damping": 0.0, "supports.1.damping": 0.0}
    if eccentricity is not None:
        over.update({"discs.compressor.eccentricity": eccentricity,
                     "discs.turbine.eccentricity": eccentricity})
    return apply_overrides(table1_params(), over)


def _phi_error(modal, dense):
    """Largest relative error of T Phi_blocks T^-1 against the dense Phi, all sub-steps."""
    nq = modal.T.shape[1]
    err = 0.0
    for lv in range(len(dense.Phi)):
        blocks = np.zeros((nq, nq))
        for b in range(nq // 2):
            blocks[2 * b:2 * b + 2, 2 * b:2 * b + 2] = modal.Pb[lv, b].reshape(2, 2)
        phi = modal.T @ blocks @ modal.Tinv
        err = max(err, np.abs(phi - dense.Phi[lv]).max() / np.abs(dense.Phi[lv]).max())
    return err


@pytest.mark.parametrize("eccentricity", [1e-7, 1e-6, None])
def test_a_defective_basis_at_an_undamped_critical_speed_takes_the_dense_path(eccentricity):
    """Undamped supports at a forward critical speed: a rotor mode's eigenvalue equals the
    shaft angle's i Omega and the unbalance drives it (resonance: a Jordan block, the
    response grows as t e^{i Omega t}), so A has no eigenbasis. The simulator's tables
    there are the dense ones (the documented fallback), equal to build_tables'."""
    from rotor_rub_sim.core.modal import critical_speeds
    from rotor_rub_sim.core.fe import RotorModel
    p = _undamped(eccentricity)
    sim = Simulator(p, 300.0)
    for c in critical_speeds(RotorModel.from_params(p), 2):
        assert build_modal_tables(sim.model, c, 0.0, sim.h, sim.levels, sim.input_dofs,
                                  sim.faults.loads, sim.out_rows) is None
        tab = sim.tables(c, 0.0)
        assert tab.modal == 0
        dense = build_tables(sim.model, c, 0.0, sim.h, sim.levels, sim.input_dofs,
                             sim.faults.loads)
        assert np.array_equal(tab.Pb, dense.Phi) and np.array_equal(tab.CG1,
                                                                     dense.Gam1[:, sim.out_rows])


def test_modal_tables_next_to_a_defective_basis_are_good_or_refused():
    """Approaching an undamped critical speed (within 1e-8..1e-6 rad/s, either side,
    unbalance 1e-7 m to Table 1's) the eigenbasis grows ill-conditioned and the angle
    modes' forced response grows without bound: build_modal_tables either refuses (the
    dense path) or gives tables whose Phi is the dense one to 1e-7 at every sub-step size,
    and whenever it gives tables it has told the angle modes from the rotor modes (every
    rotor mode kept, as no band is set)."""
    from rotor_rub_sim.core.modal import critical_speeds
    from rotor_rub_sim.core.fe import RotorModel
    refused = 0
    for ecc in (1e-7, 1e-6, None):
        p = _undamped(ecc)
        sim = Simulator(p, 300.0, modal=False)
        for c in critical_speeds(RotorModel.from_params(p), 2):
            for d in (1e-8, 3e-8, 1e-7, 1e-6):
                for s in (c - d, c + d):
                    modal = build_modal_tables(sim.model, s, 0.0, sim.h, sim.levels,
                                               sim.input_dofs, sim.faults.loads, sim.out_rows)
                    if modal is None:
                        refused += 1
                        continue
                    assert modal.modes_kept == 2 * sim.model.ndof
                    dense = build_tables(sim.model, s, 0.0, sim.h, sim.levels,
                                         sim.input_dofs, sim.faults.loads)
                    assert _phi_error(modal, dense) < 1e-7, (ecc, c, s)
    assert refused > 0     # the family does reach bases the modal form cannot take


def test_sub_step_lengths_are_the_documented_sizes():
    """h, then j h / 16^d for d = 1..levels/4, j = 1..15 (index 1 + 15 (d - 1) + j - 1)."""
    from rotor_rub_sim.core.modal_tables import sub_step_lengths
    h = 1e-4
    lens = sub_step_lengths(h, 8)
    assert len(lens) == 1 + 2 * 15 and lens[0] == h
    for d in (1, 2):
        for j in range(1, 16):
            assert lens[1 + 15 * (d - 1) + j - 1] == pytest.approx(j * h / 16.0**d, rel=1e-15)
    assert np.array_equal(sub_step_lengths(h, 4), lens[:16])


def _blocks(modal, lv):
    nq = modal.T.shape[1]
    blocks = np.zeros((nq, nq))
    for b in range(nq // 2):
        blocks[2 * b:2 * b + 2, 2 * b:2 * b + 2] = modal.Pb[lv, b].reshape(2, 2)
    return blocks


@pytest.mark.parametrize("speed, accel", [(0.0, 0.0), (0.0, 40.0), (550.0, -25.0)])
def test_modal_tables_are_the_dense_ones_at_standstill_and_under_acceleration(speed, accel):
    """At standstill the shaft-angle states have the double eigenvalue 0 (real modes, a
    2x2 block of their own) and an acceleration adds W' G to the stiffness and the W'
    terms to the unbalance load: the modal tables (faults on) are still the dense tables,
    with their own outputs C = T[out_rows], D = R[out_rows] = 0, CG1 = C G1 + D and the
    column-contiguous GdT, G1T."""
    p = apply_overrides(table1_params(), ALL_FAULTS)
    sim = Simulator(p, 300.0, modal=False)
    dense = build_tables(sim.model, speed, accel, sim.h, sim.levels, sim.input_dofs,
                         sim.faults.loads)
    modal = build_modal_tables(sim.model, speed, accel, sim.h, sim.levels, sim.input_dofs,
                               sim.faults.loads, sim.out_rows)
    assert modal is not None and modal.modal == 1 and not modal.truncated
    assert modal.modes_kept == 2 * sim.model.ndof
    assert (modal.speed, modal.accel, modal.h) == (speed, accel, sim.h)
    N = 2 * sim.model.ndof + 2
    nq = modal.T.shape[1]
    assert modal.T.shape == (N, nq) and nq >= N and nq % 2 == 0
    used = np.abs(modal.T).sum(axis=0) > 0      # all but a real mode's padding coordinate
    assert used.sum() == N
    assert np.allclose(modal.Tinv @ modal.T, np.diag(used.astype(float)), atol=1e-9)
    assert sim.faults.loads.shape[1] > 0      # the fault columns are in GdT, G1T too
    m = dense.Gd.shape[2]
    for lv in (0, 5, len(dense.Phi) - 1):
        phi = modal.T @ _blocks(modal, lv) @ modal.Tinv
        assert np.abs(phi - dense.Phi[lv]).max() < 1e-9 * np.abs(dense.Phi[lv]).max()
        for mine, ref in ((modal.T @ modal.Gd[lv], dense.Gd[lv]),
                          (modal.T @ modal.G1[lv], dense.Gam1[lv])):
            assert np.all(np.abs(mine - ref).max(axis=0) < 1e-8 * np.abs(ref).max(axis=0))
        assert np.array_equal(modal.GdT[lv], modal.Gd[lv].T)
        assert np.array_equal(modal.G1T[lv], modal.G1[lv].T)
    assert np.array_equal(modal.C, modal.T[sim.out_rows])
    assert np.array_equal(modal.D, np.zeros((len(sim.out_rows), m)))
    assert np.allclose(modal.CG1, np.einsum("oq,lqm->lom", modal.C, modal.G1), rtol=0,
                       atol=1e-15 * np.abs(modal.CG1).max())


@pytest.mark.parametrize("band", [600.0, 2000.0, 1e5])
def test_truncation_keeps_exactly_the_rotor_modes_in_the_band(band):
    """keep_band: the rotor eigenvalues with |lambda| <= band are kept (counted from the
    rotor's own state matrix), the angle modes always; the dropped modes' static response
    R is the full static response minus the kept modes' (-A^-1 B - sum_kept v w B /
    (-lambda)), seen by the kernel as D = R[out_rows] and in CG1 = C G1 + D."""
    p = table1_params()
    sim = Simulator(p, 300.0, elements_per_segment=2, modal=False)
    lam = np.linalg.eigvals(sim.model.state_matrix(300.0))
    inside = int(np.sum(np.abs(lam) <= band))
    tab = build_modal_tables(sim.model, 300.0, 0.0, sim.h, sim.levels, sim.input_dofs,
                             sim.faults.loads, sim.out_rows, keep_band=band)
    assert tab is not None and tab.modes_kept == inside
    assert tab.truncated == (inside < lam.size)
    assert tab.T.shape[1] >= inside + 2
    if tab.truncated:
        assert np.abs(tab.R).max() > 0
    else:
        assert not tab.R.any()
    assert np.array_equal(tab.D, tab.R[sim.out_rows])
    assert np.allclose(tab.CG1, np.einsum("oq,lqm->lom", tab.C, tab.G1) + tab.D[None],
                       rtol=0, atol=1e-15 * np.abs(tab.CG1).max())
    # static response to constant inputs: the kept modes' steady state plus R is -A^-1 B
    from rotor_rub_sim.core.propagator import augmented_system
    A, B = augmented_system(sim.model, 300.0, 0.0, sim.input_dofs, sim.faults.loads)
    n = sim.model.ndof
    nq = tab.T.shape[1]
    q_inf = np.linalg.solve(np.eye(nq) - _blocks(tab, 0), tab.Gd[0] + tab.G1[0])
    z_static = tab.T @ q_inf + tab.R
    ref = np.linalg.solve(A[:2 * n, :2 * n], -B[:2 * n])
    assert np.abs(z_static[:n] - ref[:n]).max() < 1e-6 * np.abs(ref[:n]).max()


def test_dense_tables_in_the_kernel_interface():
    """modal=False: T = Tinv = I, C the output rows of I, D = R = 0, CG1 the output rows
    of Gam1, Pb = Phi, every rotor mode counted as kept."""
    sim = Simulator(table1_params(), 300.0, modal=False)
    tab = sim.tables(300.0, 0.0)
    dense = build_tables(sim.model, 300.0, 0.0, sim.h, sim.levels, sim.input_dofs,
                         sim.faults.loads)
    N = dense.Phi.shape[1]
    assert tab.modal == 0 and tab.modes_kept == N - 2 and not tab.truncated
    assert np.array_equal(tab.T, np.eye(N)) and np.array_equal(tab.Tinv, np.eye(N))
    assert np.array_equal(tab.C, np.eye(N)[sim.out_rows]) and not tab.D.any() and not tab.R.any()
    assert np.array_equal(tab.Pb, dense.Phi) and np.array_equal(tab.G1, dense.Gam1)
    assert np.array_equal(tab.Gd, dense.Gd)
    assert np.array_equal(tab.CG1, dense.Gam1[:, sim.out_rows])
    assert (tab.h, tab.speed, tab.accel) == (sim.h, 300.0, 0.0)


_LAPACK_EIG = np.linalg.eig


def _doctored_eig(monkeypatch, doctor):
    """np.linalg.eig as build_modal_tables sees it: LAPACK's answer passed through
    ``doctor(lam, V)``; returns a dict that gets the matrix and the doctored answer."""
    seen = {}

    def eig(a):
        lam, v = doctor(*_LAPACK_EIG(a))
        seen.update(a=a, lam=lam, v=v)
        return lam, v

    monkeypatch.setattr(np.linalg, "eig", eig)
    return seen


def _first_pair(lam):
    return int(np.argmax(lam.imag > 0))


def test_an_ill_conditioned_eigenbasis_takes_the_dense_path(monkeypatch):
    """The eigen-solver's basis with one mode pair's eigenvectors scaled by s (still an
    exact eigenbasis: V D Lambda D^-1 V^-1 = A) has the 1-norm condition ||V||_1 ||V^-1||_1
    ~ s: above COND_LIMIT build_modal_tables refuses it (the dense path), below it the
    tables are the dense ones (the modal form does not depend on the eigenvectors'
    scale)."""
    from rotor_rub_sim.core.modal_tables import COND_LIMIT
    sim = Simulator(table1_params(), 550.0, modal=False)
    dense = build_tables(sim.model, 550.0, 0.0, sim.h, sim.levels, sim.input_dofs,
                         sim.faults.loads)

    def build(s):
        def doctor(lam, v):
            k = _first_pair(lam)
            v = v.copy()
            v[:, k:k + 2] *= s
            return lam, v
        seen = _doctored_eig(monkeypatch, doctor)
        tab = build_modal_tables(sim.model, 550.0, 0.0, sim.h, sim.levels, sim.input_dofs,
                                 sim.faults.loads, sim.out_rows)
        v = seen["v"]
        return tab, np.linalg.norm(v, 1) * np.linalg.norm(np.linalg.inv(v), 1)

    _, cond = build(1e4)
    outcomes = set()
    for target in (0.3 * COND_LIMIT, 0.7 * COND_LIMIT, 1.5 * COND_LIMIT, 10 * COND_LIMIT):
        tab, cond_s = build(1e4 * target / cond)
        assert cond_s == pytest.approx(target, rel=0.1)
        outcomes.add(tab is None)
        assert (tab is None) == (cond_s > COND_LIMIT), cond_s
        if tab is not None:
            assert _phi_error(tab, dense) < 1e-9
    assert outcomes == {True, False}


def test_an_inexact_eigen_decomposition_takes_the_dense_path(monkeypatch):
    """The eigen-solver's highest pair of eigenvalues off by a relative d: the modal form
    would propagate that mode at a wrong frequency, so where V Lambda V^-1 misses A by more
    than RECON_RTOL max|A| build_modal_tables refuses it (the dense path); round-off-sized
    errors are accepted."""
    from rotor_rub_sim.core.modal_tables import RECON_RTOL
    sim = Simulator(table1_params(), 550.0, modal=False)
    outcomes = set()
    for d in (1e-13, 1e-11, 1e-10, 5e-9, 1e-8, 1e-6):
        def doctor(lam, v, d=d):
            k = int(np.argmax(np.where(lam.imag > 0, np.abs(lam), 0.0)))
            lam = lam.copy()
            lam[k] *= 1 + d
            lam[k + 1] = np.conj(lam[k])
            return lam, v
        seen = _doctored_eig(monkeypatch, doctor)
        tab = build_modal_tables(sim.model, 550.0, 0.0, sim.h, sim.levels, sim.input_dofs,
                                 sim.faults.loads, sim.out_rows)
        a, lam, v = seen["a"], seen["lam"], seen["v"]
        miss = np.abs((v * lam) @ np.linalg.inv(v) - a).max() / np.abs(a).max()
        if 0.5 * RECON_RTOL < miss < 2 * RECON_RTOL:
            continue        # at the limit: round-off decides
        outcomes.add(tab is None)
        assert (tab is None) == (miss > RECON_RTOL), (d, miss)
    assert outcomes == {True, False}
