"""rotor_rub_sim: a dual-disc rotor with unbalance and fixed-point rub-impact, simulated.

The physics is Yang, Cao, Wang & Jiang, Nonlinear Dynamics (2016), "Response analysis
of a dual-disc rotor system with multi-unbalances-multi-fixed-point rubbing faults".
``rotor_rub_sim.core`` is the pure model and solver (no ROS); ``rotor_rub_sim.nodes``
the thin rclpy adapters; ``rotor_rub_sim.io`` files and messages.
"""

__version__ = "0.1.0"
