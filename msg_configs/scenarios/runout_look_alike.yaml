# What an instrumented healthy machine shows that is not the rotor: API 670 probe pairs,
# shaft runout (mechanical 1X/2X, electrical 3X, a scratch at the compressor), sensitivity
# errors, gap offsets, a thermal drift and a 16-bit-like ADC step. No rub (convex points removed):
# every 2X, sub-line or centre shift here is the transducers' doing.
name: runout_look_alike
description: Healthy rotor (no rub) with realistic probes - API 670 mounting, runout with a scratch, sensitivity and gap errors, thermal drift, quantisation; slow roll at 30 rad/s, then 470 rad/s.
duration: 20.0
speed: 30.0
params:
  contact.convex_points.0.enabled: false     # no convex points: no rub, and no rub label
  contact.convex_points.1.enabled: false
  transducers.quantisation_step: 0.002                       # V (ADC step)
  transducers.seed: 12
  transducers.stations.compressor.mounting_angles_deg: [45.0, 135.0]
  transducers.stations.support1.mounting_angles_deg: [45.0, 135.0]
  transducers.stations.support2.mounting_angles_deg: [45.0, 135.0]
  transducers.stations.turbine.mounting_angles_deg: [45.0, 135.0]
  transducers.stations.compressor.runout.mechanical: [4.0e-6, 2.0e-6]
  transducers.stations.compressor.runout.electrical: [0.0, 0.0, 1.0e-6]
  transducers.stations.compressor.runout.notch_depth: 6.0e-6
  transducers.stations.compressor.runout.notch_width: 0.03
  transducers.stations.turbine.runout.mechanical: [3.0e-6]
  transducers.stations.turbine.runout.electrical: [0.0, 1.5e-6]
  transducers.probes.x_compressor.sensitivity_error: 0.05
  transducers.probes.y_compressor.sensitivity_error: -0.04
  transducers.probes.y_turbine.gap_offset: 1.5e-5
  transducers.probes.x_turbine.drift: -1.0e-5
  transducers.probes.x_turbine.drift_time_constant: 8.0
sim:
  probe_noise_std: 2.0e-7
  seed: 3
events:
  - {at: 6.0, speed: 470.0, ramp: 100.0}
