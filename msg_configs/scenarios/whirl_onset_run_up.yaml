# Needs the faults parameter group (branch faults): validates once it is merged. The
# onset speed (a forward mode's damping crossing zero) follows from `rotor-rub-sim modes`
# with these parameters.
name: whirl_onset_run_up
description: Run-up 200 -> 800 rad/s with speed-proportional cross-coupled stiffness (k_xy = -k_yx) at support 2, no rub - a forward sub-synchronous whirl appears past the onset speed.
duration: 30.0
speed: 200.0
params:
  contact.convex_points.0.enabled: false     # no convex points: no rub, and no rub label
  contact.convex_points.1.enabled: false
  faults.cross_coupling.enabled: true
  faults.cross_coupling.station: support2
  faults.cross_coupling.stiffness: 0.0
  faults.cross_coupling.speed_coefficient: 600.0     # N s/m: k_xy = 600 N/m per rad/s
events:
  - {at: 2.0, speed: 800.0, ramp: 25.0}
