"""The dense propagation tables (core/propagator.py) against their definition, computed
here another way: Phi = e^{A s} by scipy's expm of A s for each tabled length s, and
Gam0 = int_0^s e^{A (s - r)} B dr, Gam1 = int_0^s e^{A (s - r)} B r / s dr by the
Van Loan exponential of that whole length (the package builds the finest unit once and
composes every other size from it)."""
import numpy as np
import pytest
from scipy.linalg import expm

from rotor_rub_sim.core.modal_tables import sub_step_lengths
from rotor_rub_sim.core.params import apply_overrides, table1_params
from rotor_rub_sim.core.propagator import RADIX_BITS, augmented_system, build_tables
from rotor_rub_sim.core.simulator import Simulator

FAULTS = {"faults.misalignment.enabled": True, "faults.crack.enabled": True,
          "faults.crack.model": "gasch", "faults.crack.depth_ratio": 0.3}


def _reference(A, B, s):
    """(Phi, Gam0, Gam1) of one interval of length s: the block exponential of
    [[A, B, 0], [0, 0, I / s], [0, 0, 0]] s (first-order hold, Van Loan 1978)."""
    N, m = B.shape
    Z = np.zeros((N + 2 * m, N + 2 * m))
    Z[:N, :N] = A * s
    Z[:N, N:N + m] = B * s
    Z[N:N + m, N + m:] = np.eye(m)
    E = expm(Z)
    return E[:N, :N], E[:N, N:N + m], E[:N, N + m:]


@pytest.mark.parametrize("speed, accel", [(0.0, 0.0), (300.0, 0.0), (550.0, -40.0)])
def test_tables_are_the_exact_propagator_of_every_tabled_length(speed, accel):
    """Every entry (main step, then j h / 16^d): Phi, Gam0, Gam1 of that length, Gd =
    Gam0 - Gam1, GdT / G1T the same with each input column contiguous (faults' too)."""
    p = apply_overrides(table1_params(), FAULTS)
    sim = Simulator(p, 300.0, modal=False)
    loads = sim.faults.loads
    tab = build_tables(sim.model, speed, accel, sim.h, sim.levels, sim.input_dofs, loads)
    A, B = augmented_system(sim.model, speed, accel, sim.input_dofs, loads)
    N, m = B.shape
    lens = sub_step_lengths(sim.h, sim.levels)
    L = 1 + 15 * (sim.levels // RADIX_BITS)
    assert tab.Phi.shape == (L, N, N) and tab.Gam0.shape == tab.Gam1.shape == (L, N, m)
    assert (tab.h, tab.speed, tab.accel) == (sim.h, speed, accel)
    for lv in (0, 1, 7, 15, 16, 29, 30, L - 15, L - 1):
        phi, g0, g1 = _reference(A, B, lens[lv])
        assert np.abs(tab.Phi[lv] - phi).max() < 1e-10 * np.abs(phi).max(), lv
        for mine, ref in ((tab.Gam0[lv], g0), (tab.Gam1[lv], g1)):
            assert np.all(np.abs(mine - ref).max(axis=0) <= 1e-9 * np.abs(ref).max(axis=0)), lv
    assert np.array_equal(tab.Gd, tab.Gam0 - tab.Gam1)
    q = loads.shape[1]
    assert q > 0
    assert np.array_equal(tab.GdT, tab.Gd.transpose(0, 2, 1))
    assert np.array_equal(tab.G1T, tab.Gam1.transpose(0, 2, 1))
    assert tab.GdT.flags.c_contiguous and tab.G1T.flags.c_contiguous


def test_tables_without_fault_loads_have_only_the_contact_columns():
    sim = Simulator(table1_params(), 300.0, modal=False)
    tab = build_tables(sim.model, 300.0, 0.0, sim.h, 4, sim.input_dofs)
    m = len(sim.input_dofs)
    assert tab.Gam0.shape[2] == m and len(tab.Phi) == 16
    assert tab.GdT.shape == (16, m, tab.Phi.shape[1]) == tab.G1T.shape


@pytest.mark.parametrize("levels", [0, -4, 6, 3])
def test_levels_must_be_a_positive_multiple_of_four(levels):
    sim = Simulator(table1_params(), 300.0, modal=False)
    with pytest.raises(ValueError, match=f"levels = {levels}: must be a positive multiple of 4"):
        build_tables(sim.model, 300.0, 0.0, sim.h, levels, sim.input_dofs)


def test_fault_load_columns_enter_as_accelerations():
    """The input columns after the contact forces: a unit of load pattern j accelerates the
    rotor by M^-1 load_j (velocity rows only); the contact columns are M^-1's columns of
    the input DOFs."""
    p = apply_overrides(table1_params(), FAULTS)
    sim = Simulator(p, 300.0, modal=False)
    loads = sim.faults.loads
    A, B = augmented_system(sim.model, 300.0, 0.0, sim.input_dofs, loads)
    n = sim.model.ndof
    Minv = np.linalg.inv(sim.model.M)
    k = len(sim.input_dofs)
    assert B.shape == (2 * n + 2, k + loads.shape[1])
    assert not B[:n].any() and not B[2 * n:].any()
    for j, dof in enumerate(sim.input_dofs):
        assert np.allclose(B[n:2 * n, j], Minv[:, dof], rtol=1e-12, atol=0)
    for j in range(loads.shape[1]):
        assert np.allclose(B[n:2 * n, k + j], Minv @ loads[:, j], rtol=1e-12,
                           atol=1e-12 * np.abs(Minv @ loads[:, j]).max())
