# diagnostic_aggregator configuration for the rotor rig: /diagnostics -> /diagnostics_agg
#   ros2 run diagnostic_aggregator aggregator_node --ros-args --params-file \
#     $(ros2 pkg prefix rotor_rub_sim)/share/rotor_rub_sim/msg_configs/diagnostic_analyzers.yaml
# Status names are '<node name>: <component>' (rotor_rub_sim.nodes.identity): the
# simulator's 'rotor_sim: simulator', the diagnosis's 'rotor_diagnosis: compressor' and
# 'rotor_diagnosis: turbine'. Matching on the component keeps remapped or namespaced
# instances ('rig2/rotor_sim: simulator') in the same groups; test_ament.py checks that
# every status the nodes publish falls into exactly one analyzer.
analyzers:
  ros__parameters:
    path: RotorRig
    simulator:
      type: diagnostic_aggregator/GenericAnalyzer
      path: Simulator
      contains: [': simulator']
      timeout: 5.0
    diagnosis:
      type: diagnostic_aggregator/GenericAnalyzer
      path: Diagnosis
      contains: [': compressor', ': turbine']
      timeout: 5.0
