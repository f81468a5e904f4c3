rosbag2_bagfile_information:
  version: 9
  storage_identifier: mcap
  duration:
    nanoseconds: 999900000
  starting_time:
    nanoseconds_since_epoch: 1340100000
  message_count: 977
  topics_with_message_count:
  - topic_metadata:
      name: /rotor/probes
      type: sensor_msgs/msg/PointCloud2
      serialization_format: cdr
      offered_qos_profiles:
      - history: keep_last
        depth: 200
        reliability: reliable
        durability: volatile
        deadline:
          sec: 9223372036
          nsec: 854775807
        lifespan:
          sec: 9223372036
          nsec: 854775807
        liveliness: automatic
        liveliness_lease_duration:
          sec: 9223372036
          nsec: 854775807
        avoid_ros_namespace_conventions: false
      type_description_hash: RIHS01_9198cabf7da3796ae6fe19c4cb3bdd3525492988c70522628af5daa124bae2b5
    message_count: 100
  - topic_metadata:
      name: /rotor/truth/probes
      type: sensor_msgs/msg/PointCloud2
      serialization_format: cdr
      offered_qos_profiles:
      - history: keep_last
        depth: 200
        reliability: reliable
        durability: volatile
        deadline:
          sec: 9223372036
          nsec: 854775807
        lifespan:
          sec: 9223372036
          nsec: 854775807
        liveliness: automatic
        liveliness_lease_duration:
          sec: 9223372036
          nsec: 854775807
        avoid_ros_namespace_conventions: false
      type_description_hash: RIHS01_9198cabf7da3796ae6fe19c4cb3bdd3525492988c70522628af5daa124bae2b5
    message_count: 100
  - topic_metadata:
      name: /rotor/truth/faults
      type: diagnostic_msgs/msg/DiagnosticArray
      serialization_format: cdr
      offered_qos_profiles:
      - history: keep_last
        depth: 1
        reliability: reliable
        durability: transient_local
        deadline:
          sec: 9223372036
          nsec: 854775807
        lifespan:
          sec: 9223372036
          nsec: 854775807
        liveliness: automatic
        liveliness_lease_duration:
          sec: 9223372036
          nsec: 854775807
        avoid_ros_namespace_conventions: false
      type_description_hash: RIHS01_5a8a36efb05fb25070fa0fb3810290c0e6cd4862b54a8fb975a1ee8dc55a333e
    message_count: 1
  - topic_metadata:
      name: /rotor/contact/forces
      type: sensor_msgs/msg/PointCloud2
      serialization_format: cdr
      offered_qos_profiles:
      - history: keep_last
        depth: 200
        reliability: reliable
        durability: volatile
        deadline:
          sec: 9223372036
          nsec: 854775807
        lifespan:
          sec: 9223372036
          nsec: 854775807
        liveliness: automatic
        liveliness_lease_duration:
          sec: 9223372036
          nsec: 854775807
        avoid_ros_namespace_conventions: false
      type_description_hash: RIHS01_9198cabf7da3796ae6fe19c4cb3bdd3525492988c70522628af5daa124bae2b5
    message_count: 100
  - topic_metadata:
      name: /rotor/keyphasor
      type: sensor_msgs/msg/TimeReference
      serialization_format: cdr
      offered_qos_profiles:
      - history: keep_last
        depth: 100
        reliability: reliable
        durability: volatile
        deadline:
          sec: 9223372036
          nsec: 854775807
        lifespan:
          sec: 9223372036
          nsec: 854775807
        liveliness: automatic
        liveliness_lease_duration:
          sec: 9223372036
          nsec: 854775807
        avoid_ros_namespace_conventions: false
      type_description_hash: RIHS01_dd66e84cf40bbb5d5a40472e6ecf2675a031334d4c426abdb2ad41801a8efc99
    message_count: 75
  - topic_metadata:
      name: /rotor/speed
      type: sensor_msgs/msg/JointState
      serialization_format: cdr
      offered_qos_profiles:
      - history: keep_last
        depth: 50
        reliability: reliable
        durability: volatile
        deadline:
          sec: 9223372036
          nsec: 854775807
        lifespan:
          sec: 9223372036
          nsec: 854775807
        liveliness: automatic
        liveliness_lease_duration:
          sec: 9223372036
          nsec: 854775807
        avoid_ros_namespace_conventions: false
      type_description_hash: RIHS01_a13ee3a330e346c9d87b5aa18d24e11690752bd33a0350f11c5882bc9179260e
    message_count: 100
  - topic_metadata:
      name: /rotor/orbit/compressor
      type: geometry_msgs/msg/PointStamped
      serialization_format: cdr
      offered_qos_profiles:
      - history: keep_last
        depth: 10
        reliability: reliable
        durability: volatile
        deadline:
          sec: 9223372036
          nsec: 854775807
        lifespan:
          sec: 9223372036
          nsec: 854775807
        liveliness: automatic
        liveliness_lease_duration:
          sec: 9223372036
          nsec: 854775807
        avoid_ros_namespace_conventions: false
      type_description_hash: RIHS01_4c0296af86e01e562e9e0405d138a01537247580076c58ea38d7923ac1045897
    message_count: 100
  - topic_metadata:
      name: /rotor/orbit/turbine
      type: geometry_msgs/msg/PointStamped
      serialization_format: cdr
      offered_qos_profiles:
      - history: keep_last
        depth: 10
        reliability: reliable
        durability: volatile
        deadline:
          sec: 9223372036
          nsec: 854775807
        lifespan:
          sec: 9223372036
          nsec: 854775807
        liveliness: automatic
        liveliness_lease_duration:
          sec: 9223372036
          nsec: 854775807
        avoid_ros_namespace_conventions: false
      type_description_hash: RIHS01_4c0296af86e01e562e9e0405d138a01537247580076c58ea38d7923ac1045897
    message_count: 100
  - topic_metadata:
      name: /rotor/contact/point1/wrench
      type: geometry_msgs/msg/WrenchStamped
      serialization_format: cdr
      offered_qos_profiles:
      - history: keep_last
        depth: 10
        reliability: reliable
        durability: volatile
        deadline:
          sec: 9223372036
          nsec: 854775807
        lifespan:
          sec: 9223372036
          nsec: 854775807
        liveliness: automatic
        liveliness_lease_duration:
          sec: 9223372036
          nsec: 854775807
        avoid_ros_namespace_conventions: false
      type_description_hash: RIHS01_8dc3deaf06b2ab281f9f9a742a8961c328ca7cec16e3fd6586d3a5c83fa78f77
    message_count: 100
  - topic_metadata:
      name: /rotor/contact/point2/wrench
      type: geometry_msgs/msg/WrenchStamped
      serialization_format: cdr
      offered_qos_profiles:
      - history: keep_last
        depth: 10
        reliability: reliable
        durability: volatile
        deadline:
          sec: 9223372036
          nsec: 854775807
        lifespan:
          sec: 9223372036
          nsec: 854775807
        liveliness: automatic
        liveliness_lease_duration:
          sec: 9223372036
          nsec: 854775807
        avoid_ros_namespace_conventions: false
      type_description_hash: RIHS01_8dc3deaf06b2ab281f9f9a742a8961c328ca7cec16e3fd6586d3a5c83fa78f77
    message_count: 100
  - topic_metadata:
      name: /clock
      type: rosgraph_msgs/msg/Clock
      serialization_format: cdr
      offered_qos_profiles:
      - history: keep_last
        depth: 10
        reliability: reliable
        durability: volatile
        deadline:
          sec: 9223372036
          nsec: 854775807
        lifespan:
          sec: 9223372036
          nsec: 854775807
        liveliness: automatic
        liveliness_lease_duration:
          sec: 9223372036
          nsec: 854775807
        avoid_ros_namespace_conventions: false
      type_description_hash: RIHS01_692f7a66e93a3c83e71765d033b60349ba68023a8c689a79e48078bcb5c58564
    message_count: 100
  - topic_metadata:
      name: /diagnostics
      type: diagnostic_msgs/msg/DiagnosticArray
      serialization_format: cdr
      offered_qos_profiles:
      - history: keep_last
        depth: 50
        reliability: reliable
        durability: volatile
        deadline:
          sec: 9223372036
          nsec: 854775807
        lifespan:
          sec: 9223372036
          nsec: 854775807
        liveliness: automatic
        liveliness_lease_duration:
          sec: 9223372036
          nsec: 854775807
        avoid_ros_namespace_conventions: false
      type_description_hash: RIHS01_5a8a36efb05fb25070fa0fb3810290c0e6cd4862b54a8fb975a1ee8dc55a333e
    message_count: 0
  - topic_metadata:
      name: /tf_static
      type: tf2_msgs/msg/TFMessage
      serialization_format: cdr
      offered_qos_profiles:
      - history: keep_last
        depth: 1
        reliability: reliable
        durability: transient_local
        deadline:
          sec: 9223372036
          nsec: 854775807
        lifespan:
          sec: 9223372036
          nsec: 854775807
        liveliness: automatic
        liveliness_lease_duration:
          sec: 9223372036
          nsec: 854775807
        avoid_ros_namespace_conventions: false
      type_description_hash: RIHS01_e369d0f05a23ae52508854b66f6aa0437f3449d652e8cbf22d5abe85d020f087
    message_count: 1
  compression_format: ''
  compression_mode: ''
  relative_file_paths:
  - steady_470_0.mcap
  files:
  - path: steady_470_0.mcap
    starting_time:
      nanoseconds_since_epoch: 1340100000
    duration:
      nanoseconds: 999900000
    message_count: 977
  custom_data:
    rotor_rub_sim.source: direct
    rotor_rub_sim.stamps: header
    rotor_rub_sim.sample_rate: '10000.0'
    rotor_rub_sim.publish_rate: '100.0'
    rotor_rub_sim.probe_noise_std: '0.0'
    rotor_rub_sim.seed: ''
    rotor_rub_sim.reference: steady_470
    rotor_rub_sim.speed_profile: '{"start": 470.0, "end": 470.0, "rate": 0.0, "hold":
      0.0, "lead": 0.0, "duration": 1.0}'
    rotor_rub_sim.settle_samples: '13400'
    rotor_rub_sim.params: '{"contact": {"coating": {"poisson_ratio": 0.3, "youngs_modulus":
      75821500000.0}, "convex_points": [{"clearance": 2e-05, "curvature_radius": 0.000127,
      "disc": "compressor", "enabled": true}, {"clearance": 2e-05, "curvature_radius":
      0.000127, "disc": "turbine", "enabled": true}], "friction": 0.161886, "friction_regularisation":
      1.52021e-06, "impact_velocity_floor": 0.0001, "law": "lankarani_nikravesh",
      "linear_stiffness": 2000000.0, "restitution": 0.357062}, "discs": {"compressor":
      {"diametral_inertia": 0.0401718, "eccentricity": 3.18655e-05, "mass": 10.0429,
      "polar_inertia": 0.0803435, "radius": 0.125}, "turbine": {"diametral_inertia":
      0.0290238, "eccentricity": 3.18655e-05, "mass": 11.6095, "polar_inertia": 0.0580475,
      "radius": 0.1}}, "faults": {"crack": {"depth_ratio": 0.2, "element": 1, "enabled":
      false, "model": "mayes", "onset_time": 0.0, "poisson_ratio": 0.3}, "cross_coupling":
      {"enabled": false, "onset_time": 0.0, "speed_coefficient": 0.0, "station": "support2",
      "stiffness": 0.0}, "misalignment": {"angle": 0.0872664626, "bending_stiffness":
      38000.0, "element": 1, "enabled": false, "offset_x": 0.0002, "offset_y": 0.0002,
      "onset_time": 0.0, "radial_stiffness": 40000.0, "type": "combined"}, "unbalance_step":
      {"disc": "turbine", "eccentricity": 0.0, "enabled": false, "onset_time": 1.0,
      "phase": 0.0}}, "shaft": {"density": 7850.0, "inner_radius": 0.0176587, "outer_radius":
      0.0286111, "segment_lengths": [0.123953, 0.4, 0.117659], "youngs_modulus": 206000000000.0},
      "speed_range": [200.0, 800.0], "supports": [{"damping": 923.13, "stiffness":
      575831.0}, {"damping": 703.399, "stiffness": 6502690.0}], "transducers": {"probes":
      {"x_compressor": {"drift": 0.0, "drift_time_constant": 600.0, "dropout_duration":
      0.01, "dropout_mode": "missing", "dropout_rate": 0.0, "failed": false, "failure_mode":
      "missing", "failure_time": 0.0, "gap_offset": 0.0, "glitch_amplitude": 5e-05,
      "glitch_rate": 0.0, "sensitivity_error": 0.0}, "x_support1": {"drift": 0.0,
      "drift_time_constant": 600.0, "dropout_duration": 0.01, "dropout_mode": "missing",
      "dropout_rate": 0.0, "failed": false, "failure_mode": "missing", "failure_time":
      0.0, "gap_offset": 0.0, "glitch_amplitude": 5e-05, "glitch_rate": 0.0, "sensitivity_error":
      0.0}, "x_support2": {"drift": 0.0, "drift_time_constant": 600.0, "dropout_duration":
      0.01, "dropout_mode": "missing", "dropout_rate": 0.0, "failed": false, "failure_mode":
      "missing", "failure_time": 0.0, "gap_offset": 0.0, "glitch_amplitude": 5e-05,
      "glitch_rate": 0.0, "sensitivity_error": 0.0}, "x_turbine": {"drift": 0.0, "drift_time_constant":
      600.0, "dropout_duration": 0.01, "dropout_mode": "missing", "dropout_rate":
      0.0, "failed": false, "failure_mode": "missing", "failure_time": 0.0, "gap_offset":
      0.0, "glitch_amplitude": 5e-05, "glitch_rate": 0.0, "sensitivity_error": 0.0},
      "y_compressor": {"drift": 0.0, "drift_time_constant": 600.0, "dropout_duration":
      0.01, "dropout_mode": "missing", "dropout_rate": 0.0, "failed": false, "failure_mode":
      "missing", "failure_time": 0.0, "gap_offset": 0.0, "glitch_amplitude": 5e-05,
      "glitch_rate": 0.0, "sensitivity_error": 0.0}, "y_support1": {"drift": 0.0,
      "drift_time_constant": 600.0, "dropout_duration": 0.01, "dropout_mode": "missing",
      "dropout_rate": 0.0, "failed": false, "failure_mode": "missing", "failure_time":
      0.0, "gap_offset": 0.0, "glitch_amplitude": 5e-05, "glitch_rate": 0.0, "sensitivity_error":
      0.0}, "y_support2": {"drift": 0.0, "drift_time_constant": 600.0, "dropout_duration":
      0.01, "dropout_mode": "missing", "dropout_rate": 0.0, "failed": false, "failure_mode":
      "missing", "failure_time": 0.0, "gap_offset": 0.0, "glitch_amplitude": 5e-05,
      "glitch_rate": 0.0, "sensitivity_error": 0.0}, "y_turbine": {"drift": 0.0, "drift_time_constant":
      600.0, "dropout_duration": 0.01, "dropout_mode": "missing", "dropout_rate":
      0.0, "failed": false, "failure_mode": "missing", "failure_time": 0.0, "gap_offset":
      0.0, "glitch_amplitude": 5e-05, "glitch_rate": 0.0, "sensitivity_error": 0.0}},
      "quantisation_step": 0.0, "scale_factor": 7870.0, "seed": 0, "stations": {"compressor":
      {"mounting_angles_deg": [0.0, 90.0], "runout": {"electrical": [0.0], "mechanical":
      [0.0], "notch_angle": 0.0, "notch_depth": 0.0, "notch_width": 0.02}}, "support1":
      {"mounting_angles_deg": [0.0, 90.0], "runout": {"electrical": [0.0], "mechanical":
      [0.0], "notch_angle": 0.0, "notch_depth": 0.0, "notch_width": 0.02}}, "support2":
      {"mounting_angles_deg": [0.0, 90.0], "runout": {"electrical": [0.0], "mechanical":
      [0.0], "notch_angle": 0.0, "notch_depth": 0.0, "notch_width": 0.02}}, "turbine":
      {"mounting_angles_deg": [0.0, 90.0], "runout": {"electrical": [0.0], "mechanical":
      [0.0], "notch_angle": 0.0, "notch_depth": 0.0, "notch_width": 0.02}}}}, "unbalance_phase_difference":
      0.0}'
  ros_distro: jazzy
