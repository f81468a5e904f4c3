# The onset speed (a forward mode's damping crossing zero) follows from `rotor-rub-sim
# modes` with these parameters: 666.5 rad/s. Past it the whirl grows exponentially (the
# model is linear but for the contacts): the convex points, moved out to 1 mm, are the
# casing that finally stops it, as on a machine.
name: whirl_onset_run_up
description: Run-up 200 -> 760 rad/s with speed-proportional cross-coupled stiffness (k_xy = -k_yx) at support 2 - a forward sub-synchronous whirl grows past the onset (666.5 rad/s) until the casing (1 mm clearance) stops it.
duration: 30.0
speed: 200.0
params:
  contact.convex_points.0.clearance: 1.0e-3
  contact.convex_points.1.clearance: 1.0e-3
  faults.cross_coupling.enabled: true
  faults.cross_coupling.station: support2
  faults.cross_coupling.stiffness: 0.0
  faults.cross_coupling.speed_coefficient: 600.0     # N s/m: k_xy = 600 N/m per rad/s
events:
  - {at: 2.0, speed: 760.0, ramp: 25.0}
