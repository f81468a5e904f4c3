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
from rotor_rub_sim.core.simulator import Simulator, simulate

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


def test_modal_tables_reproduce_the_dense_tables():
    """T Phi_blocks T^-1 and T Gam are the dense tables at every tabled sub-step size."""
    p = apply_overrides(table1_params(), ALL_FAULTS)
    sim = Simulator(p, 550.0, modal=False)
    dense = build_tables(sim.model, 550.0, 3.0, sim.h, sim.levels, sim.input_dofs,
                         sim.faults.loads)
    modal = build_modal_tables(sim.model, 550.0, 3.0, sim.h, sim.levels, sim.input_dofs,
                               sim.faults.loads, sim.out_rows)
    assert modal is not None and modal.modes_kept == 2 * sim.model.ndof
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
