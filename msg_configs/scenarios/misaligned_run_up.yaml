# Needs the faults parameter group (branch faults): validates once it is merged.
name: misaligned_run_up
description: Run-up 200 -> 800 rad/s of a rotor with a combined (parallel + angular) coupling misalignment and no rub (no convex points) - the 2X look-alike.
duration: 30.0
speed: 200.0
params:
  contact.convex_points.0.enabled: false     # no convex points: no rub, and no rub label
  contact.convex_points.1.enabled: false
  faults.misalignment.enabled: true
  faults.misalignment.type: combined
  faults.misalignment.element: 1
  faults.misalignment.offset_x: 2.0e-4
  faults.misalignment.offset_y: 2.0e-4
  faults.misalignment.angle: 0.0087
events:
  - {at: 2.0, speed: 800.0, ramp: 25.0}
