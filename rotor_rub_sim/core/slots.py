"""Named slots of the arrays that cross a module boundary.

The simulator packs these arrays, the numba kernel reads them, and the nodes,
sweeps, frames and diagnosis read the results: each index has one name here.
numba folds module-level integer constants into the compiled code, so a name
costs nothing in the hot loop.
"""
from __future__ import annotations

# ---- glob (5,): contact constants, packed by Simulator._configure, read by the kernel
GLOB_RESTITUTION = 0          # c_e
GLOB_FRICTION = 1             # Coulomb coefficient mu
GLOB_LINEAR_STIFFNESS = 2     # k_lin of the piecewise-linear law, N/m
GLOB_VELOCITY_FLOOR = 3       # impact-velocity floor, m/s
GLOB_FRICTION_REG = 4         # friction regularisation speed, m/s
GLOB_SIZE = 5

# ---- stats (5,): integrator counters, accumulated by the kernel over a run
STAT_EVENTS = 0               # contact onsets and separations located
STAT_FP_FAILURES = 1          # fixed-point solves that did not converge
STAT_FP_MAX = 2               # most fixed-point iterations of one solve
STAT_FP_TOTAL = 3             # fixed-point iterations in all
STAT_SUBSTEPS = 4             # sub-steps taken, with those an event cut back
STATS_SIZE = 5
#: the counters by name (the nodes' status keys), in slot order
STAT_NAMES = ("contact_events", "fixed_point_failures", "max_fixed_point_iterations",
              "total_fixed_point_iterations", "substeps")

# ---- probe channels: columns of SampleBlock.probes (and the contract's probe fields)
PROBE_CHANNELS = ("x_compressor", "y_compressor", "x_support1", "y_support1",
                  "x_support2", "y_support2", "x_turbine", "y_turbine")
#: (x column, y column) of each disc's probes in PROBE_CHANNELS
DISC_PROBE_COLUMNS = {disc: (PROBE_CHANNELS.index(f"x_{disc}"),
                             PROBE_CHANNELS.index(f"y_{disc}"))
                      for disc in ("compressor", "turbine")}


def stats_dict(stats) -> dict[str, int]:
    """The integrator counters as ``{name: int}`` (STAT_NAMES)."""
    return {name: int(stats[i]) for i, name in enumerate(STAT_NAMES)}
