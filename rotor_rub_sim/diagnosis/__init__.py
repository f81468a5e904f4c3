"""The live fault diagnosis: sliding windows of probe data -> features -> rules -> verdicts.

Pure numpy/scipy on top of :mod:`rotor_rub_sim.signals`; no ROS import. One concern per
module: ``config`` (the settings table, ``DiagnosisConfig``), ``window`` (buffering and
input faults), ``features`` (per-disc figures), ``rules`` (the decision), ``results``
(result types), ``status`` (``/diagnostics`` key values), ``engine`` (one evaluation
through them). The ``rotor_diagnosis`` node, the evaluation script and the benchmarks
call ``engine.DiagnosisEngine``.
"""
