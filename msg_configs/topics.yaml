# The topic contract of rotor_rub_sim: every node, the recorder, the direct
# bag writer and the offline analyser load this file (rotor_rub_sim.wire.contract).
# Standard common_interfaces types only, so any Jazzy install, Foxglove and
# rosbags read them without a custom interface package.
#
# Units: SI (m, m/s, N, rad, rad/s, s) unless a field name says otherwise.
# Stamps: simulated time. Frame ids: `rotor` is the casing-fixed frame with
# z along the shaft (origin at the compressor disc, +z towards the turbine
# disc), y up (towards the convex points), x = y cross z horizontal
# (right-handed: seen from the compressor end looking along the shaft, +x
# points left). /tf_static places it in REP 103's `world` (z up): rotor z along
# world +x, rotor y along world +z, rotor x along world +y
# (rotor_rub_sim.wire.messages.encode_tf_static).
#
# qos: reliability (reliable|best_effort), durability (volatile|transient_local),
# depth (keep_last). Every topic is reliable, as REP 2003 asks of drivers: a
# default (reliable) subscriber -- ros2 topic echo, RViz, a user's node --
# matches every publisher (a best-effort publisher would give it nothing and an
# incompatible-QoS event); best-effort subscribers still match.
# version 2: /rotor/probes is what the transducers read (transducer model), the true
# displacements moved to /rotor/truth/probes, the active faults latched on /rotor/truth/faults.
version: 2
frame_id: rotor

topics:
  probes:
    name: /rotor/probes
    type: sensor_msgs/msg/PointCloud2
    rate: publish_rate          # one message per publish period
    qos: {reliability: reliable, durability: volatile, depth: 200}
    description: >
      What the proximity probes read, at full sample rate, one "point" per
      sample (height 1, width = samples in the block): the transducer model
      (core/transducers.py: mounting angles, sensitivity error, gap offset and
      drift, runout locked to the shaft angle, noise, quantisation, glitches,
      dropouts, a failed probe) applied to the true displacements, in m as a
      monitoring system scales the probe voltage (over the nominal scale
      factor). x_<station> / y_<station> are the station's X and Y probe, each
      along its own mounting axis, positive towards the probe (defaults: along
      +x and +y, and equal to /rotor/truth/probes). NaN where a probe gives no
      reading (then is_dense is false). header.stamp is the time of the first
      sample; field t carries each sample's time, so the sample period is
      t[1]-t[0] (= 1/sample_rate).
    fields:                     # name: [datatype, unit]; all float64, packed in this order
      - [t, s]
      - [x_compressor, m]
      - [y_compressor, m]
      - [x_support1, m]
      - [y_support1, m]
      - [x_support2, m]
      - [y_support2, m]
      - [x_turbine, m]
      - [y_turbine, m]
  probes_true:
    name: /rotor/truth/probes
    type: sensor_msgs/msg/PointCloud2
    rate: publish_rate
    qos: {reliability: reliable, durability: volatile, depth: 200}
    description: >
      Ground truth at full sample rate: the true displacements of the shaft
      centre at the four probe stations (both discs, both supports) along the
      frame's x and y, whatever the probes read. Same layout and stamps as
      /rotor/probes.
    fields:
      - [t, s]
      - [x_compressor, m]
      - [y_compressor, m]
      - [x_support1, m]
      - [y_support1, m]
      - [x_support2, m]
      - [y_support2, m]
      - [x_turbine, m]
      - [y_turbine, m]
  faults:
    name: /rotor/truth/faults
    type: diagnostic_msgs/msg/DiagnosticArray
    rate: at start and whenever the active faults change
    qos: {reliability: reliable, durability: transient_local, depth: 1}
    description: >
      Ground truth, latched: the active faults, one DiagnosticStatus each
      (name = kind, hardware_id = location, level OK; values: kind, location,
      onset_time [s] and the fault's parameters, numbers and lists as JSON
      text). Kinds: the rotor faults (unbalance per disc, rub per convex point
      present, and those of core/faults) and the transducer effects
      (probe_runout, probe_sensitivity_error, probe_gap_offset, probe_glitches,
      probe_dropouts, probe_failure). Republished on every change, stamped at
      the last sample of the block it changed in; a late subscriber gets the
      current list.
  contact_forces:
    name: /rotor/contact/forces
    type: sensor_msgs/msg/PointCloud2
    rate: publish_rate
    qos: {reliability: reliable, durability: volatile, depth: 200}
    description: >
      Ground truth at full sample rate: normal force (>= 0, pushes the disc
      towards -y), friction force (along x, on the disc) and in-contact flag
      (1.0 or 0.0) of each convex point.
    fields:
      - [t, s]
      - [normal_1, N]
      - [friction_1, N]
      - [contact_1, "1"]
      - [normal_2, N]
      - [friction_2, N]
      - [contact_2, "1"]
  keyphasor:
    name: /rotor/keyphasor
    type: sensor_msgs/msg/TimeReference
    rate: once per revolution
    qos: {reliability: reliable, durability: volatile, depth: 100}
    description: >
      Once-per-revolution mark at shaft angle 0 (compressor unbalance along +x).
      time_ref and header.stamp are the simulated time of the mark; source is
      "keyphasor".
  speed:
    name: /rotor/speed
    type: sensor_msgs/msg/JointState
    rate: publish_rate
    qos: {reliability: reliable, durability: volatile, depth: 50}
    description: >
      Shaft state at the last sample of the block: name ["shaft"], position
      [shaft angle, rad, wrapped to [0, 2pi)], velocity [running speed, rad/s],
      effort [angular acceleration, rad/s^2].
  orbit_compressor:
    name: /rotor/orbit/compressor
    type: geometry_msgs/msg/PointStamped
    rate: publish_rate
    qos: {reliability: reliable, durability: volatile, depth: 10}
    description: True compressor disc centre (x, y in m; z its axial position) at the block's last sample.
  orbit_turbine:
    name: /rotor/orbit/turbine
    type: geometry_msgs/msg/PointStamped
    rate: publish_rate
    qos: {reliability: reliable, durability: volatile, depth: 10}
    description: Turbine disc centre at the block's last sample.
  wrench_1:
    name: /rotor/contact/point1/wrench
    type: geometry_msgs/msg/WrenchStamped
    rate: publish_rate
    qos: {reliability: reliable, durability: volatile, depth: 10}
    description: >
      Force of convex point 1 on the compressor disc at the block's sample of
      peak normal force (force.x friction, force.y = -normal); stamp of that sample.
  wrench_2:
    name: /rotor/contact/point2/wrench
    type: geometry_msgs/msg/WrenchStamped
    rate: publish_rate
    qos: {reliability: reliable, durability: volatile, depth: 10}
    description: Same for convex point 2 on the turbine disc.
  clock:
    name: /clock
    type: rosgraph_msgs/msg/Clock
    rate: publish_rate
    qos: {reliability: reliable, durability: volatile, depth: 10}
    description: Simulated time, at the end of each published block.
  diagnostics:
    name: /diagnostics
    type: diagnostic_msgs/msg/DiagnosticArray
    rate: 1 Hz (simulator), diagnosis publish_rate (diagnosis node)
    qos: {reliability: reliable, durability: volatile, depth: 50}
    description: >
      Simulator status ("rotor_sim: simulator": realtime factor, lag,
      samples) and one status per disc from the diagnosis node
      ("rotor_diagnosis: compressor", "rotor_diagnosis: turbine"). Status
      names start with the publishing node's own name (remapped or namespaced,
      without the leading /); hardware_id is the rig's ("rotor_rig" unless the
      nodes' hardware_id parameter says otherwise).
      msg_configs/diagnostic_analyzers.yaml groups them for diagnostic_aggregator.
  tf_static:
    name: /tf_static
    type: tf2_msgs/msg/TFMessage
    rate: once (latched)
    qos: {reliability: reliable, durability: transient_local, depth: 1}
    description: >
      The static transform world -> rotor (REP 103), so RViz and Foxglove's 3D
      panel can place the orbits and forces. rotor_sim publishes it where
      tf2_msgs is installed; the recorder and direct recording write it into
      every bag (encoded without tf2_msgs), stamped with the first message of
      each file.
  spectrum_compressor:
    name: /rotor/diagnosis/spectrum/compressor
    type: sensor_msgs/msg/PointCloud2
    rate: diagnosis publish_rate
    qos: {reliability: reliable, durability: volatile, depth: 10}
    description: Amplitude spectrum of the compressor disc probes, one point per frequency bin.
    fields:
      - [frequency, Hz]
      - [order, "1"]
      - [amplitude_x, um]
      - [amplitude_y, um]
      - [forward, um]
      - [backward, um]
  spectrum_turbine:
    name: /rotor/diagnosis/spectrum/turbine
    type: sensor_msgs/msg/PointCloud2
    rate: diagnosis publish_rate
    qos: {reliability: reliable, durability: volatile, depth: 10}
    description: Same for the turbine disc.
    fields:
      - [frequency, Hz]
      - [order, "1"]
      - [amplitude_x, um]
      - [amplitude_y, um]
      - [forward, um]
      - [backward, um]
  poincare_compressor:
    name: /rotor/diagnosis/poincare/compressor
    type: sensor_msgs/msg/PointCloud2
    rate: diagnosis publish_rate
    qos: {reliability: reliable, durability: volatile, depth: 10}
    description: Keyphasor-synchronous samples of the compressor disc in the window.
    fields:
      - [t, s]
      - [x, m]
      - [y, m]
  poincare_turbine:
    name: /rotor/diagnosis/poincare/turbine
    type: sensor_msgs/msg/PointCloud2
    rate: diagnosis publish_rate
    qos: {reliability: reliable, durability: volatile, depth: 10}
    description: Same for the turbine disc.
    fields:
      - [t, s]
      - [x, m]
      - [y, m]

# What the recorder takes by default (the simulator's output; the diagnosis
# topics are added with --all).
record_default: [probes, probes_true, faults, contact_forces, keyphasor, speed,
                 orbit_compressor, orbit_turbine, wrench_1, wrench_2, clock, diagnostics]
