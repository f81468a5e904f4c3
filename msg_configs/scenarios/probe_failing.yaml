# Transducer faults on a rubbing disc: the compressor rubs at 250 rad/s while its probes
# misbehave. Ground truth (/rotor/truth/faults) names each effect and when it started.
name: probe_failing
description: Compressor rub at 250 rad/s seen by bad probes - glitches and dropouts on the compressor probes, the y_compressor probe fails (stuck) at 12 s, is replaced at 16 s.
duration: 20.0
speed: 250.0
params:
  transducers.probes.x_compressor.glitch_rate: 2.0          # spikes per second
  transducers.probes.x_compressor.glitch_amplitude: 8.0e-5  # m
  transducers.probes.y_compressor.dropout_rate: 0.5         # per second
  transducers.probes.y_compressor.dropout_duration: 0.02    # s
  transducers.probes.y_compressor.dropout_mode: missing     # NaN while out
sim:
  probe_noise_std: 2.0e-7
  seed: 5
events:
  - {at: 12.0, set: {transducers.probes.y_compressor.failure_mode: stuck,
                     transducers.probes.y_compressor.failed: true}}
  - {at: 16.0, set: {transducers.probes.y_compressor.failed: false,
                     transducers.probes.y_compressor.dropout_rate: 0.0}}
