# First calibrated parameter set of the dual-disc rotor (issue 7), SI units.
# The package default from issue 7 until the second calibration pass (issue 19)
# replaced it with calibrated.yaml; kept because the diagnosis thresholds were
# tuned on it (it is the "default" tune rotor of studies/diagnosis_eval.py) and
# for comparison (docs/calibration.md, "Second pass").
#
# How it was obtained: scripts/calibrate.py (first pass, seed 7) moved the
# unknowns of table1.yaml within plausible ranges, kept what the paper states
# (convex-point radii 1.27e-4 m, clearances 0.02 mm, 200-800 rad/s, equal
# eccentricities, one coating on both sides), and scored each candidate on a
# run-up sweep against the paper's section 3 claims 1-7 (xi = 0). Best score 5.25.
# Claims met: 1, 2, 3; partial 5, 7. Forward critical speeds (no contact): 174, 507 rad/s.
shaft:
  youngs_modulus: 2.06e+11
  density: 7850.0
  outer_radius: 0.0264
  inner_radius: 0.01584
  segment_lengths: [0.123, 0.4, 0.12]
discs:
  compressor:
    mass: 9.64
    diametral_inertia: 0.03856
    polar_inertia: 0.07712
    radius: 0.125
    eccentricity: 2.81e-05
  turbine:
    mass: 10.72
    diametral_inertia: 0.0268
    polar_inertia: 0.0536
    radius: 0.1
    eccentricity: 2.81e-05
supports:
  - {stiffness: 639000.0, damping: 692.0}
  - {stiffness: 5.32e+06, damping: 688.0}
unbalance_phase_difference: 0.0
contact:
  law: lankarani_nikravesh
  restitution: 0.367
  friction: 0.16
  coating:
    youngs_modulus: 5.79e+10
    poisson_ratio: 0.3
  convex_points:
    - {disc: compressor, curvature_radius: 0.000127, clearance: 2e-05}
    - {disc: turbine, curvature_radius: 0.000127, clearance: 2e-05}
speed_range: [200.0, 800.0]
