# Parameters of the rotor_sim node (rotor_rub_sim.nodes.sim_node), with the
# defaults of the shipped table1 set (rotor_rub_sim/data/table1.yaml). Use:
#   rotor_sim --ros-args --params-file msg_configs/rotor_sim.params.yaml
#   ros2 run rotor_rub_sim rotor_sim --ros-args --params-file <share>/msg_configs/rotor_sim.params.yaml
# Names: the core's dotted paths, list items as support1/support2 and point1/point2
# (see docs/sim_node.md). Write floats with a decimal point (5.0e+06, not 5000000):
# ROS parameters are typed and the declared type is double.
rotor_sim:
  ros__parameters:
    # node: pacing, output, noise
    speed: 250.0  # rad/s
    speed_ramp_rate: 0.0  # rad/s^2
    sample_rate: 10000.0  # Hz
    publish_rate: 100.0  # Hz
    rate_factor: 1.0
    probe_noise_std: 0.0  # m
    seed: 0
    elements_per_segment: 1
    wait_for_subscribers: 0
    wait_timeout: 30.0  # s
    # model (rotor_rub_sim.core.params; all changeable at run time)
    shaft:
      youngs_modulus: 2.06e+11  # Pa
      density: 7850.0  # kg/m^3
      outer_radius: 0.02  # m
      inner_radius: 0.012  # m
      segment_lengths: [0.12, 0.4, 0.12]  # m
    discs:
      compressor:
        mass: 10.0  # kg
        diametral_inertia: 0.04  # kg m^2
        polar_inertia: 0.08  # kg m^2
        radius: 0.125  # m
        eccentricity: 1.0e-04  # m
      turbine:
        mass: 8.0  # kg
        diametral_inertia: 0.02  # kg m^2
        polar_inertia: 0.04  # kg m^2
        radius: 0.1  # m
        eccentricity: 1.0e-04  # m
    supports:
      support1:
        stiffness: 5.0e+06  # N/m
        damping: 1500.0  # N s/m
      support2:
        stiffness: 5.0e+06  # N/m
        damping: 1500.0  # N s/m
    unbalance_phase_difference: 0.0  # rad
    contact:
      law: lankarani_nikravesh
      restitution: 0.8
      friction: 0.1
      coating:
        youngs_modulus: 7.0e+10  # Pa
        poisson_ratio: 0.3
      convex_points:
        point1:
          disc: compressor
          curvature_radius: 1.27e-04  # m
          clearance: 2.0e-05  # m
          enabled: true
        point2:
          disc: turbine
          curvature_radius: 1.27e-04  # m
          clearance: 2.0e-05  # m
          enabled: true
      impact_velocity_floor: 1.0e-04  # m/s
      friction_regularisation: 1.0e-06  # m/s
      linear_stiffness: 2.0e+06  # N/m
    speed_range: [200.0, 800.0]  # rad/s
