"""How the nodes name themselves on /diagnostics (diagnostic_aggregator groups by these).

* status name: ``<node's fully qualified name without '/'>: <component>``
  (``rotor_sim: simulator``, ``rotor_diagnosis: compressor``, ``rig2/rotor_sim:
  simulator``), as diagnostic_updater names a node's tasks: a remapped or second
  instance gives statuses of its own instead of overwriting the first one's;
* hardware_id: the rig, :data:`RIG_ID` unless the ``hardware_id`` parameter says
  otherwise, the same for every node of one rig.
"""
from __future__ import annotations

RIG_ID = "rotor_rig"


def status_prefix(node) -> str:
    """``rotor_sim`` for /rotor_sim, ``rig2/rotor_sim`` for /rig2/rotor_sim."""
    return node.get_fully_qualified_name().lstrip("/")
