"""Run-up and coast-down through the first critical speed (174 rad/s on the default
rotor) at constant angular acceleration, against Radau on the independent model
(test/independent), contact off and on.

The speed change enters twice: the tangential unbalance m e Omega_dot (sin psi,
-cos psi) and the gyroscopic stiffness Omega_dot G. Dropping the tangential terms
from the package (planted in a scratch copy) moves the 2000 rad/s^2 ramps by 5.1-8.5 %
of the peak orbit and the 500 rad/s^2 ones by 1.0-1.5 %: every case here fails then;
the fast path agrees to ~1e-5 (contact off) and ~1e-4 (on).
"""
import numpy as np
import pytest
from independent.integrate import SpeedProfile, run

from rotor_rub_sim.core.params import apply_overrides, first_pass_params
from rotor_rub_sim.core.simulator import Simulator

NO_CONTACT = {"contact.convex_points.0.enabled": False, "contact.convex_points.1.enabled": False}
# (start, end rad/s, |accel| rad/s^2, contact): through 174 rad/s both ways
RAMPS = [(130.0, 220.0, 2000.0, False), (220.0, 130.0, 2000.0, False),
         (130.0, 220.0, 500.0, False), (130.0, 220.0, 2000.0, True),
         (220.0, 130.0, 500.0, True)]
DWELL = 0.01   # s at the final speed after the ramp
# Radau tolerances: against rtol 1e-10 / atol 1e-14 m these move the disc orbits by
# 1e-9 of their amplitude and the forces by 7e-9 (measured), 2.5x faster
RTOL, ATOL = 1e-8, 1e-11
_cache = {}


def _pair(w0, w1, accel, contact):
    key = (w0, w1, accel, contact)
    if key not in _cache:
        # a fixed rotor (the first calibration pass's, critical 174 rad/s), not the default:
        # the measured agreement in the docs stays valid when the default is recalibrated
        p = first_pass_params() if contact else apply_overrides(first_pass_params(), NO_CONTACT)
        T = abs(w1 - w0) / accel + DWELL
        ref = run(p, SpeedProfile(w0, w1, np.copysign(accel, w1 - w0)), T, rtol=RTOL,
                  atol=ATOL)
        sim = Simulator(p, w0, record="all")
        sim.set_speed(w1, accel)
        _cache[key] = sim.advance(len(ref.t)), ref
    return _cache[key]


@pytest.mark.parametrize("w0,w1,accel,contact", RAMPS)
def test_ramp_through_critical_matches_independent_reference(w0, w1, accel, contact):
    """Disc y displacements within 0.1 % of the peak amplitude over the whole ramp and
    dwell (contact off, and with contact on as well); with contact, the same impacts,
    each peak normal force within 0.1 %."""
    blk, ref = _pair(w0, w1, accel, contact)
    assert np.allclose(blk.t, ref.t, rtol=0, atol=1e-12)
    assert blk.speed[-1] == pytest.approx(w1, abs=1e-9)
    for disc in ("compressor", "turbine"):
        iy = ref.rotor.disc_dofs(disc)[1]
        amp = np.abs(ref.u[:, iy]).max()
        err = np.abs(blk.u[:, iy] - ref.u[:, iy]).max() / amp
        assert err < 1e-3, (disc, err)
    if contact:
        onsets = blk.events[blk.events[:, 2] == 1]
        assert len(ref.onsets) >= 2 and len(onsets) == len(ref.onsets)
        assert np.allclose(onsets[:, 0], [o[0] for o in ref.onsets], rtol=0, atol=1e-5)
        assert ref.normal[:, 0].max() > 10.0
        for j in range(2):
            pr = ref.normal[:, j].max()
            assert blk.normal[:, j].max() == pytest.approx(pr, rel=1e-3, abs=1e-9)
    else:
        assert not blk.contact.any()


def test_ramp_differs_from_the_quasi_static_response():
    """The check above is not trivially met: at 2000 rad/s^2 the transient through the
    critical departs from the steady-state orbit at the instantaneous speed by > 5 %."""
    blk, ref = _pair(130.0, 220.0, 2000.0, False)
    iy = ref.rotor.disc_dofs("compressor")[1]
    quasi = np.array([np.abs(ref.rotor.steady_state(w)[iy]) for w in blk.speed])
    r = np.hypot(ref.u[:, iy - 2], ref.u[:, iy])
    assert np.abs(r - quasi).max() > 0.05 * quasi.max()
