# Soak: speed profile and runtime fault injections, 10 minutes of simulated time.
name: soak
description: Ten-minute soak - speed cycles 250-750 rad/s with ramps, convex points and clearances changed at run time.
duration: 600.0
speed: 250.0
sim:
  probe_noise_std: 2.0e-7
  seed: 7
events:
  - {at: 30, speed: 470.0, ramp: 20.0}
  - {at: 90, speed: 650.0, ramp: 10.0}
  - {at: 120, set: {contact.convex_points.1.enabled: false}}
  - {at: 160, set: {contact.convex_points.1.enabled: true}}
  - {at: 200, speed: 750.0, ramp: 5.0}
  - {at: 260, set: {contact.convex_points.0.clearance: 3.0e-5}}
  - {at: 300, speed: 300.0, ramp: 25.0}
  - {at: 340, set: {contact.convex_points.0.clearance: 2.0e-5}}
  - {at: 380, speed: 550.0, ramp: 50.0}
  - {at: 420, set: {contact.convex_points.0.enabled: false}}
  - {at: 460, set: {contact.convex_points.0.enabled: true}}
  - {at: 500, speed: 250.0, ramp: 10.0}
  - {at: 560, set: {unbalance_phase_difference: 3.14159}}
