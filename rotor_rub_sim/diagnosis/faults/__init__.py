"""Fault classes, one small module each: what the class needs, from the disc's features.

Each module has ``assess(cfg, d, res) -> Finding | None`` (``d`` a disc's
:class:`~rotor_rub_sim.diagnosis.results.DiscDiagnosis`, ``res`` the whole result for
what the other disc shows). The rub is the exception: its symptoms are pooled over the
rotor and located afterwards (:mod:`.rub`). :data:`MACHINE_CLASSES` is the order in
which ties are broken; the transducer verdict overrides them all on its disc.
"""
from . import crack, instability, misalignment, unbalance
from .common import Finding

#: the non-rub machine classes, assessed per disc (rub: see rub.py)
MACHINE_CLASSES = (instability, misalignment, crack, unbalance)
CLASS_NAMES = ("healthy", "unbalance", "rub", "misalignment", "crack",
               "fluid-induced instability", "transducer fault")

__all__ = ["CLASS_NAMES", "Finding", "MACHINE_CLASSES"]
