"""The live fault diagnosis: sliding windows of probe data -> features -> rules -> verdicts.

Pure numpy/scipy on top of :mod:`rotor_rub_sim.signals`; no ROS import. The
``rotor_diagnosis`` node, the evaluation script and the benchmarks call it.
"""
