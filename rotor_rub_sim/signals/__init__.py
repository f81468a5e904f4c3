"""Signal processing of time histories: spectra, Poincaré sections, motion classification.

Pure numpy/scipy, no ROS import and no plotting, so the offline sweeps, the
command line and the live diagnosis all call the same code:

- :mod:`.spectrum` -- windowed amplitude spectrum, full (forward/backward whirl)
  spectrum, dominant lines, synchronous-order amplitude and phase;
- :mod:`.poincare` -- section times of the shaft angle, cubic / Hermite
  interpolation of sampled signals, Poincaré points, keyphasor sampling;
- :mod:`.tracking` -- keyphasor angle, 1X tracking filter (Bode / polar /
  centreline data), full-spectrum cascade;
- :mod:`.segments` -- holds and ramps of a speed history;
- :mod:`.classify` -- the one classifier (nT periodic / quasi-periodic /
  chaotic / unknown), described in ``docs/classification.md``.

Imports only :mod:`rotor_rub_sim.core` below it.
"""
