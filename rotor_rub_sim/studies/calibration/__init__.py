"""Calibration of the reconstructed Table 1 against the paper's §3 claims (docs/calibration.md):
``space`` (the knobs and their ranges), ``scoring`` (claims 1–7 on a run-up), ``optimiser``
(resumable CMA-ES with IPOP restarts on the sweep executors), ``pareto`` (the front of claims
met), ``verdicts`` / ``verify`` (fine verification of one set). CLI: scripts/calibrate.py."""
