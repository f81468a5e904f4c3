# Needs the faults parameter group (branch faults): validates once it is merged.
name: crack
description: Breathing transverse crack (depth ratio 0.3, Mayes model) on the bearing span, no rub - slow run-up through half the first critical speed (2X resonance) and the critical itself.
duration: 30.0
speed: 40.0
params:
  contact.convex_points.0.enabled: false     # no convex points: no rub, and no rub label
  contact.convex_points.1.enabled: false
  faults.crack.enabled: true
  faults.crack.element: 1
  faults.crack.depth_ratio: 0.3
  faults.crack.model: mayes
events:
  - {at: 2.0, speed: 300.0, ramp: 10.0}
