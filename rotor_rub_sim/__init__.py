"""rotor_rub_sim: a dual-disc rotor with unbalance and fixed-point rub-impact, simulated.

The physics is Yang, Cao, Wang & Jiang, Nonlinear Dynamics (2016), "Response analysis
of a dual-disc rotor system with multi-unbalances-multi-fixed-point rubbing faults".
Layers, bottom up (every import points down; see docs/ARCHITECTURE.md): ``core`` the
pure model and solver, ``signals`` spectra / Poincare / classification, ``diagnosis``
the live fault diagnosis, ``wire`` the topic contract and its messages, ``bag`` rosbag2
files, ``plots`` figures, ``studies`` sweeps and the paper's figures, and on top the
thin rclpy ``nodes``, the ``cli`` and the demo ``rig``.
"""

import os as _os

# The matrices here are small (tens of rows): a multi-threaded BLAS only adds
# synchronisation, and under load it is 100x slower (scipy expm of 42x42: 0.17 ms on
# one thread, 17 ms on two busy cores). One thread per process; parallelism comes
# from processes (sweeps) instead. Set before numpy loads; a caller's setting wins.
for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    _os.environ.setdefault(_var, "1")

__version__ = "0.1.0"
