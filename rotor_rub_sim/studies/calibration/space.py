"""The calibration search space: the unknown parameters of the reconstructed Table 1, their
plausible ranges, what the paper fixes, the seeds of the first pass, and the mapping from
knob values to dotted-path overrides of ``table1.yaml`` (docs/calibration.md)."""
from __future__ import annotations

import math
from dataclasses import dataclass

@dataclass(frozen=True)
class Knob:
    """One unknown: a name, its plausible range [lo, hi] and why, log or linear."""

    name: str
    lo: float
    hi: float
    log: bool
    why: str

    def to_unit(self, v: float) -> float:
        if self.log:
            return (math.log(v) - math.log(self.lo)) / (math.log(self.hi) - math.log(self.lo))
        return (v - self.lo) / (self.hi - self.lo)

    def from_unit(self, u: float) -> float:
        u = min(max(u, 0.0), 1.0)
        if self.log:
            return math.exp(math.log(self.lo) + u * (math.log(self.hi) - math.log(self.lo)))
        return self.lo + u * (self.hi - self.lo)


#: the first pass's box (issue 7); a record without the later knobs used their defaults
SPACE = (
    Knob("k1", 3e5, 1e7, True, "support 1 (compressor side) stiffness, N/m: squirrel-cage / "
         "elastic-ring supports of test rigs and engines are 1e5-1e7 N/m; a rolling bearing "
         "alone is stiffer (1e7-1e8), the reconstruction used 5e6"),
    Knob("k2", 3e5, 1e7, True, "support 2 (turbine side) stiffness, N/m: same range; the two "
         "supports of an engine rotor are usually different"),
    Knob("c", 200.0, 3000.0, True, "support 1 damping, N s/m: dry elastic supports ~1e2, "
         "squeeze-film dampers 1e3-1e4"),
    Knob("E", 1e10, 3e11, True, "coating Young's modulus (disc and casing), Pa: abradable and "
         "thermally sprayed coatings 10-100 GPa, hard metallic/ceramic coatings up to ~300 GPa"),
    Knob("ce", 0.3, 0.95, False, "coefficient of restitution: metal-metal impacts 0.5-0.95, "
         "soft coatings lower"),
    Knob("mu", 0.03, 0.3, False, "Coulomb friction coefficient: coated/metal dry contact "
         "0.1-0.3, lubricated or abradable lower"),
    Knob("e", 8e-6, 80e-6, True, "mass eccentricity (equal on both discs), m: balance grades "
         "G2.5-G40 at 200-800 rad/s give e = 3-200 um; tens of um is a test-rig unbalance"),
    Knob("mc", 0.5, 1.8, True, "compressor disc mass scale on 10 kg (5-18 kg); J_dd, J_dp "
         "scale with it (disc radius kept)"),
    Knob("mt", 0.5, 1.8, True, "turbine disc mass scale on 8 kg (4-14.4 kg); inertias scale"),
    Knob("R", 0.014, 0.030, True, "shaft outer radius, m (hollow, inner radius Rr R)"),
    Knob("c2", 200.0, 3000.0, True, "support 2 damping when it differs from support 1, N s/m"),
    Knob("L1", 0.08, 0.20, True, "compressor overhang (disc to support 1), m; bearing span "
         "kept at 0.40 m"),
    Knob("L3", 0.08, 0.20, True, "turbine overhang (support 2 to disc), m"),
    # knobs the first pass kept fixed (issue 19)
    Knob("Rr", 0.3, 0.8, False, "shaft inner / outer radius ratio: hollow aero-engine shafts "
         "0.5-0.85, rig shafts thick-walled or solid; the first pass kept 0.6"),
    Knob("vreg", 1e-6, 1e-3, True, "friction regularisation speed, m/s (Coulomb friction is "
         "linear below it): a numerical guard the paper leaves open; sliding speeds here are "
         "~10-100 m/s, so it matters only near stick; the first pass kept 1e-6"),
)
KNOB = {k.name: k for k in SPACE}
#: values of the later knobs in first-pass records (the package defaults then)
FIRST_PASS_DEFAULTS = {"Rr": 0.6, "vreg": 1.0e-6}
LAWS = ("lankarani_nikravesh", "lankarani_nikravesh_printed")

#: what the paper states; every candidate keeps it (and the checks below confirm it)
FIXED = {"contact.convex_points.0.curvature_radius": 1.27e-4,
         "contact.convex_points.1.curvature_radius": 1.27e-4,
         "contact.convex_points.0.clearance": 2.0e-5,
         "contact.convex_points.1.clearance": 2.0e-5,
         "unbalance_phase_difference": 0.0}

#: starting points from the first pass (docs/calibration.md): the first restarts begin there
SEEDS = (
    # B: best of the exploratory random search + (1+1)-ES (docs/calibration.md, "search")
    ({"k1": 6.39e5, "k2": 5.32e6, "c": 698.0, "E": 5.79e10, "ce": 0.367, "mu": 0.154,
      "e": 2.81e-5, "mc": 0.965, "mt": 1.34, "R": 0.0264, "c2": 688.0, "L1": 0.123, "L3": 0.12},
     "lankarani_nikravesh"),
    # P: Eq. 1 as printed; reproduces the high-speed narrative (claims 4-7), not claims 1-3
    ({"k1": 2.84e6, "k2": 2.08e6, "c": 710.0, "E": 5.17e10, "ce": 0.855, "mu": 0.142,
      "e": 2.1e-5, "mc": 1.62, "mt": 0.838, "R": 0.019, "c2": 710.0, "L1": 0.12, "L3": 0.12},
     "lankarani_nikravesh_printed"),
    # calibration_notes.md lead: supports 1.5e6, 200 GPa coating, e = 25 um
    ({"k1": 1.5e6, "k2": 1.5e6, "c": 1500.0, "E": 2.0e11, "ce": 0.8, "mu": 0.1, "e": 25e-6,
      "mc": 1.0, "mt": 1.0, "R": 0.020, "c2": 1500.0, "L1": 0.12, "L3": 0.12},
     "lankarani_nikravesh"),
)

#: the first pass's result (rotor_rub_sim/data/calibrated.yaml, the package default since
#: issue 7): B refined by its (1+1)-ES and rounded; search-grid score 5.25, claims 1-3 met
CALIBRATED_SET = ({"k1": 6.39e5, "k2": 5.32e6, "c": 692.0, "E": 5.79e10, "ce": 0.367,
                   "mu": 0.16, "e": 2.81e-5, "mc": 0.964, "mt": 1.34, "R": 0.0264, "c2": 688.0,
                   "L1": 0.123, "L3": 0.12}, "lankarani_nikravesh")


def overrides(x: dict, law: str) -> dict:
    """Knob values -> dotted-path overrides of table1.yaml."""
    x = {**FIRST_PASS_DEFAULTS, **x}
    ov = {"supports.0.stiffness": x["k1"], "supports.1.stiffness": x["k2"],
          "supports.0.damping": x["c"], "supports.1.damping": x["c2"],
          "contact.coating.youngs_modulus": x["E"], "contact.restitution": x["ce"],
          "contact.friction": x["mu"],
          "discs.compressor.eccentricity": x["e"], "discs.turbine.eccentricity": x["e"],
          "discs.compressor.mass": 10.0 * x["mc"],
          "discs.compressor.diametral_inertia": 0.04 * x["mc"],
          "discs.compressor.polar_inertia": 0.08 * x["mc"],
          "discs.turbine.mass": 8.0 * x["mt"],
          "discs.turbine.diametral_inertia": 0.02 * x["mt"],
          "discs.turbine.polar_inertia": 0.04 * x["mt"],
          "shaft.outer_radius": x["R"], "shaft.inner_radius": x["Rr"] * x["R"],
          "contact.friction_regularisation": x["vreg"],
          "shaft.segment_lengths": [x["L1"], 0.40, x["L3"]],
          "contact.law": law}
    ov.update(FIXED)
    # 6 significant digits: the yaml written from these reads back to the same floats
    return {k: (round_sig(v, 6) if isinstance(v, float) else
                [round_sig(a, 6) for a in v] if isinstance(v, list) else v) for k, v in ov.items()}


def knobs_of(p: dict) -> tuple[dict, str]:
    """Inverse of :func:`overrides` for a parameter set of this family."""
    return ({"k1": p["supports"][0]["stiffness"], "k2": p["supports"][1]["stiffness"],
             "c": p["supports"][0]["damping"], "E": p["contact"]["coating"]["youngs_modulus"],
             "ce": p["contact"]["restitution"], "mu": p["contact"]["friction"],
             "e": p["discs"]["compressor"]["eccentricity"],
             "mc": p["discs"]["compressor"]["mass"] / 10.0,
             "mt": p["discs"]["turbine"]["mass"] / 8.0, "R": p["shaft"]["outer_radius"],
             "c2": p["supports"][1]["damping"], "L1": p["shaft"]["segment_lengths"][0],
             "L3": p["shaft"]["segment_lengths"][2],
             "Rr": p["shaft"]["inner_radius"] / p["shaft"]["outer_radius"],
             "vreg": p["contact"]["friction_regularisation"]},
            p["contact"]["law"])


def round_sig(v: float, n: int = 3) -> float:
    return float(f"{v:.{n}g}")

