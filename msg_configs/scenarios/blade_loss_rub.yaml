# Needs the faults parameter group (branch faults): validates once it is merged.
name: blade_loss_rub
description: Both discs rub at 550 rad/s; at 8 s the turbine loses a blade (its unbalance steps to 3x at a new phase) during the rub.
duration: 20.0
speed: 550.0
params:
  faults.unbalance_step.enabled: true
  faults.unbalance_step.onset_time: 8.0
  faults.unbalance_step.disc: turbine
  faults.unbalance_step.eccentricity: 8.4e-5
  faults.unbalance_step.phase: 1.2
events: []
