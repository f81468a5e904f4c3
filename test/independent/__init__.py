"""An independent reference for the rotor: the model written out again from the
published equations, sharing no model code with ``rotor_rub_sim``.

Nothing here imports ``rotor_rub_sim``. It is the yardstick the package's matrices,
contact laws and time responses are compared against (test_independent.py,
test_speed_change.py), so a sign or factor error in the package shows up as a
disagreement instead of being reproduced on both sides.

- :mod:`.beam`: Euler-Bernoulli shaft elements by Gauss quadrature of the Hermite
  shape functions (translational + rotary inertia, gyroscopic, bending), rigid
  discs, supports, assembly; unbalance loads with the speed-change terms.
- :mod:`.laws`: the contact laws and Hertz's Eq. 2, from the papers.
- :mod:`.integrate`: SciPy ``solve_ivp`` (Radau) at tight tolerance with contact
  events, constant speed or a constant-acceleration ramp.
- :mod:`.masses`: point masses against walls as the kernel's inputs (exponential
  tables by SciPy's block exponential), whose bounce has a closed form
  (test_kernel_masses.py).
"""
