# Calibrated model parameters of the dual-disc rotor, SI units (same schema as
# table1.yaml). The package default since the second calibration pass (issue 19):
# candidate r0g19i9 of the CMA-ES search (scripts/calibrate.py search), written by
# `scripts/calibrate.py export r0g19i9`. The first pass's set, default before it,
# is kept beside it as calibrated_first_pass.yaml; the reconstruction of Table 1
# as table1.yaml.
#
# What it meets (docs/calibration.md, benchmarks/results/calibration.json, from
# `scripts/calibrate.py verify`): the paper's section 3 claims 1, 2, 3 and 5 at
# xi = 0, partial 6 and 7; the parameter studies 8a, 10a, 10b partial, 8b, 9a, 9b
# not. Search-grid score 4.84 (first pass: 5.25, claims 1-3).
# Forward critical speeds (no contact): 161, 541 rad/s.
shaft:
  youngs_modulus: 2.06e+11
  density: 7850.0
  outer_radius: 0.0286111
  inner_radius: 0.0176587
  segment_lengths: [0.123953, 0.4, 0.117659]
discs:
  compressor:
    mass: 10.0429
    diametral_inertia: 0.0401718
    polar_inertia: 0.0803435
    radius: 0.125
    eccentricity: 3.18655e-05
  turbine:
    mass: 11.6095
    diametral_inertia: 0.0290238
    polar_inertia: 0.0580475
    radius: 0.1
    eccentricity: 3.18655e-05
supports:
  - {stiffness: 575831.0, damping: 923.13}
  - {stiffness: 6.50269e+06, damping: 703.399}
unbalance_phase_difference: 0.0
contact:
  law: lankarani_nikravesh
  restitution: 0.357062
  friction: 0.161886
  friction_regularisation: 1.52021e-06
  coating:
    youngs_modulus: 7.58215e+10
    poisson_ratio: 0.3
  convex_points:
    - {disc: compressor, curvature_radius: 0.000127, clearance: 2e-05}
    - {disc: turbine, curvature_radius: 0.000127, clearance: 2e-05}
speed_range: [200.0, 800.0]
