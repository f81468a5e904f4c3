#!/usr/bin/env python
"""Calibrate the reconstructed rotor parameters against the paper's §3 narrative (issue 7).

The paper's Table 1 is missing; ``rotor_rub_sim/data/table1.yaml`` is a
reconstruction on which every speed is 1T. This script moves the unknown
parameters (support stiffness and damping, coating modulus, restitution,
friction, eccentricity, disc masses/inertias, shaft radius, contact law) within
stated plausible ranges, keeps what the paper states (convex-point radii
1.27e-4 m, clearances 0.02 mm, 200–800 rad/s, equal eccentricities, one coating
on both sides), scores each candidate against the paper's claims 1–7 (ξ = 0)
on a run-up sweep, and verifies the chosen set on fine run-up / coast-down
sweeps plus the paper's parameter studies (claims 8–10).

    python scripts/calibrate.py                  # search + verification + figures
    python scripts/calibrate.py --quick          # a few minutes: tiny search, coarse grids
    python scripts/calibrate.py --verify-only    # verify rotor_rub_sim/data/calibrated.yaml

Search: (1) a seeded random sample of the box :data:`SPACE` (log-uniform where
the range spans decades), (2) a (1+1) evolution strategy from the best random
points and from :data:`SEEDS` (leads from the calibration notes and the
exploratory search recorded in docs/calibration.md), (3) the best set, rounded
to 3 significant digits, re-scored and written to ``calibrated.yaml``.
Everything is serial: one process (``workers=1``), as the shared machine asks.

Outputs: ``rotor_rub_sim/data/calibrated.yaml``,
``benchmarks/results/calibration_search.json`` (every candidate and its score),
``benchmarks/results/calibration.json`` (verification: bands, forces, claim
verdicts, timings), ``docs/figures/calibration_*.png``.
"""
from __future__ import annotations

import argparse
import json
import math
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from rotor_rub_sim.studies.sweep import SweepDefinition, parse_speeds, run_sweep  # noqa: E402
from rotor_rub_sim.core.fe import RotorModel  # noqa: E402
from rotor_rub_sim.core.modal import critical_speeds  # noqa: E402
from rotor_rub_sim.core.params import apply_overrides, default_params, load_params  # noqa: E402

CALIBRATED = ROOT / "rotor_rub_sim" / "data" / "calibrated.yaml"
RESULTS = ROOT / "benchmarks" / "results"
FIGURES = ROOT / "docs" / "figures"
DISCS = ("compressor", "turbine")
PANEL_SPEEDS = (250.0, 470.0, 550.0, 650.0, 730.0, 800.0)


# ----------------------------------------------------------------------------- knobs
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
    Knob("R", 0.014, 0.030, True, "shaft outer radius, m (hollow, inner radius 0.6 R)"),
    Knob("c2", 200.0, 3000.0, True, "support 2 damping when it differs from support 1, N s/m"),
    Knob("L1", 0.08, 0.20, True, "compressor overhang (disc to support 1), m; bearing span "
         "kept at 0.40 m"),
    Knob("L3", 0.08, 0.20, True, "turbine overhang (support 2 to disc), m"),
)
KNOB = {k.name: k for k in SPACE}
LAWS = ("lankarani_nikravesh", "lankarani_nikravesh_printed")

#: what the paper states; every candidate keeps it (and the checks below confirm it)
FIXED = {"contact.convex_points.0.curvature_radius": 1.27e-4,
         "contact.convex_points.1.curvature_radius": 1.27e-4,
         "contact.convex_points.0.clearance": 2.0e-5,
         "contact.convex_points.1.clearance": 2.0e-5,
         "unbalance_phase_difference": 0.0}

#: starting points of the local search besides the best random samples (see docstring)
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


def overrides(x: dict, law: str) -> dict:
    """Knob values -> dotted-path overrides of table1.yaml."""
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
          "shaft.outer_radius": x["R"], "shaft.inner_radius": 0.6 * x["R"],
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
             "L3": p["shaft"]["segment_lengths"][2]},
            p["contact"]["law"])


def round_sig(v: float, n: int = 3) -> float:
    return float(f"{v:.{n}g}")


# ----------------------------------------------------------------------------- sweeps
#: the search grid: the claim speeds plus a 20-50 rad/s grid around them
SEARCH_SPEEDS = (200, 250, 300, 350, 400, 420, 440, 460, 470, 480, 500, 520, 540, 550, 570,
                 590, 610, 630, 650, 670, 690, 710, 730, 750, 770, 800)
SEARCH_RUN = {"settle": 200, "settle_carry": 100, "revolutions": 100}


def sweep(params: dict, speeds, *, mode: str = "runup", axes=(), settle=300, settle_carry=150,
          revolutions=300):
    """One serial run-up (state carried speed to speed) through the project's sweep driver."""
    d = SweepDefinition(speeds=tuple(float(s) for s in speeds), axes=tuple(axes), mode=mode,
                        settle=settle, settle_carry=settle_carry, revolutions=revolutions)
    return run_sweep(d, params, workers=1, progress=False)


def table(result, b: int = 0, i1: int = 0) -> dict:
    """speed -> {label_c, label_t, F_c, F_t, ymax_c, ymax_t} of one branch / case."""
    sp = result.speeds
    lab = result.data["label"][b, i1, 0]
    pk = result.data["peak_force"][b, i1, 0]
    ym = result.data["y_max"][b, i1, 0]
    py = result.data["poincare_y"][b, i1, 0]
    out = {}
    for s in range(len(sp)):
        out[float(sp[s])] = {"c": str(lab[s, 0]), "t": str(lab[s, 1]),
                             "Fc": max(float(pk[s, 0]), 0.0), "Ft": max(float(pk[s, 1]), 0.0),
                             "ymax_c": float(ym[s, 0]), "ymax_t": float(ym[s, 1]),
                             "pmax_c": float(np.nanmax(np.abs(py[s, 0]))),
                             "pmax_t": float(np.nanmax(np.abs(py[s, 1])))}
    return out


# ----------------------------------------------------------------------------- score
HIGH_PERIOD = ("5T", "6T", "7T", "8T", "chaos")


def _near(tab: dict, s: float) -> dict:
    return tab[min(tab, key=lambda k: abs(k - s))]


def _miss(tab, s, ok, partial=()) -> float:
    """0.5 per disc whose label at speed s is not in ok (0.25 if in partial)."""
    r = _near(tab, s)
    return sum(0.0 if r[d] in ok else (0.25 if r[d] in partial else 0.5) for d in ("c", "t"))


def onset(tab: dict, lo: float = 300.0) -> float | None:
    """First speed >= lo where either disc leaves 1T (the jump of claim 1)."""
    for s in sorted(tab):
        if s >= lo and (tab[s]["c"] != "1T" or tab[s]["t"] != "1T"):
            return s
    return None


def score(tab: dict) -> tuple[float, dict]:
    """Penalty against claims 1-7 (0 = every checked item met). Per item and disc 0.5."""
    sp = sorted(tab)
    pen = {}
    pen["c1_low"] = sum(_miss(tab, s, ("1T",)) for s in sp if s < 440)
    on = onset(tab)
    pen["c1_onset"] = 2.0 if on is None else min(abs(on - 445.0) / 20.0, 2.0)
    pen["c1_2T"] = sum(_miss(tab, s, ("2T",)) for s in (460, 470))
    r = _near(tab, 250)
    pen["c2"] = min(abs(math.log(max(r["Fc"], 1e-3) / 28.0)), 3.0) + (1.0 if r["Ft"] > 0.5 else 0.0)
    pen["c3"] = _miss(tab, 480, ("2T", "QP")) + min(_miss(tab, s, ("1T",)) for s in (500, 520, 540))
    pen["c4"] = 0.5 * sum(_miss(tab, s, ("QP",), HIGH_PERIOD) for s in (550, 570, 590, 610))
    pen["c5"] = _miss(tab, 650, ("2T",)) + 0.5 * min(_miss(tab, s, ("1T",)) for s in (610, 630))
    pen["c6"] = 0.5 * sum(_miss(tab, s, ("4T",), ("8T",)) for s in (730, 750, 770, 800))
    c7 = 0.0
    for s in (470, 550, 650):
        r = _near(tab, s)
        c7 += 0.0 if (r["Ft"] > r["Fc"] > 0) else 0.5
    for s in (730, 800):
        r = _near(tab, s)
        c7 += 0.0 if (r["Fc"] > r["Ft"] > 0) else 0.5
    pen["c7"] = c7
    fmax = max(max(r["Fc"], r["Ft"]) for r in tab.values())
    pen["runaway"] = 3.0 if fmax > 5000.0 else 0.0   # friction-driven runaway, unphysical
    return float(sum(pen.values())), pen


def labels_line(tab: dict) -> str:
    return " ".join(f"{s:g}:{r['c']}/{r['t']}" for s, r in sorted(tab.items()))


def evaluate(x: dict, law: str, base: dict) -> dict:
    p = apply_overrides(base, overrides(x, law))
    t0 = time.perf_counter()
    res = sweep(p, SEARCH_SPEEDS, **SEARCH_RUN)
    tab = table(res)
    total, pen = score(tab)
    crit = critical_speeds(RotorModel.from_params(p), 2, 3000.0)
    return {"x": x, "law": law, "score": total, "penalties": pen, "labels": labels_line(tab),
            "forces": {f"{s:g}": [round(r["Fc"], 1), round(r["Ft"], 1)]
                       for s, r in sorted(tab.items()) if s in PANEL_SPEEDS},
            "critical_speeds": [round(c, 1) for c in crit], "wall_s": time.perf_counter() - t0}


# ----------------------------------------------------------------------------- search
def random_stage(n: int, rng, base, log: list) -> list:
    out = []
    for i in range(n):
        x = {k.name: k.from_unit(rng.uniform()) for k in SPACE}
        law = LAWS[0] if rng.uniform() < 0.6 else LAWS[1]
        try:
            rec = evaluate(x, law, base)
        except Exception as exc:   # noqa: BLE001 -- a bad corner of the box, skip it
            print(f"  random {i}: failed ({exc})", file=sys.stderr)
            continue
        rec["stage"] = "random"
        log.append(rec)
        out.append(rec)
        print(f"  random {i + 1}/{n}: {rec['score']:.2f}", file=sys.stderr)
    return out


def es_stage(start: dict, n: int, rng, base, log: list, tag: str) -> dict:
    """(1+1)-ES in the unit box: mutate 1-3 knobs, accept if not worse, 1/5th-like step."""
    u = {k: KNOB[k].to_unit(v) for k, v in start["x"].items()}
    best = start
    sigma = 0.08
    names = [k.name for k in SPACE]
    for i in range(n):
        sub = rng.choice(names, size=int(rng.integers(1, 4)), replace=False)
        v = dict(u)
        for k in sub:
            v[k] += sigma * rng.standard_normal()
        x = {k: KNOB[k].from_unit(val) for k, val in v.items()}
        try:
            rec = evaluate(x, best["law"], base)
        except Exception as exc:   # noqa: BLE001
            print(f"  {tag} {i}: failed ({exc})", file=sys.stderr)
            continue
        rec["stage"] = tag
        log.append(rec)
        if rec["score"] <= best["score"]:
            u = {k: KNOB[k].to_unit(val) for k, val in x.items()}
            best = rec
            sigma = min(sigma * 1.3, 0.3)
        else:
            sigma = max(sigma * 0.93, 0.01)
        print(f"  {tag} {i + 1}/{n}: {rec['score']:.2f} (best {best['score']:.2f})",
              file=sys.stderr)
    return best


def search(cfg: dict, seed: int) -> dict:
    base = default_params()
    rng = np.random.default_rng(seed)
    log: list = []
    t0 = time.perf_counter()
    rand = random_stage(cfg["random"], rng, base, log)
    starts = sorted(rand, key=lambda r: r["score"])[:cfg["es_starts"]]
    for x, law in SEEDS[:cfg["seeds"]]:
        rec = evaluate(x, law, base)
        rec["stage"] = "seed"
        log.append(rec)
        starts.append(rec)
    bests = [es_stage(s, cfg["es_evals"], rng, base, log, f"es{j}") for j, s in enumerate(starts)]
    best = min(bests, key=lambda r: r["score"])
    xr = {k: round_sig(v) for k, v in best["x"].items()}
    final = evaluate(xr, best["law"], base)
    final["stage"] = "rounded"
    log.append(final)
    wall = time.perf_counter() - t0
    return {"best": final, "unrounded": best, "log": log, "wall_s": wall, "seed": seed,
            "config": cfg}


# ----------------------------------------------------------------------------- yaml
def write_yaml(p: dict, path: Path, how: str) -> None:
    """calibrated.yaml in table1.yaml's layout, with a header saying how it was obtained."""
    s, d, sup, c = p["shaft"], p["discs"], p["supports"], p["contact"]
    def g(v) -> str:
        t = f"{float(v):.6g}"
        return t if any(ch in t for ch in ".en") else t + ".0"
    header = "".join(f"# {line}\n" if line else "#\n" for line in how.splitlines())
    body = f"""shaft:
  youngs_modulus: {g(s['youngs_modulus'])}
  density: {g(s['density'])}
  outer_radius: {g(s['outer_radius'])}
  inner_radius: {g(s['inner_radius'])}
  segment_lengths: [{', '.join(g(v) for v in s['segment_lengths'])}]
discs:
"""
    for name in DISCS:
        q = d[name]
        body += f"""  {name}:
    mass: {g(q['mass'])}
    diametral_inertia: {g(q['diametral_inertia'])}
    polar_inertia: {g(q['polar_inertia'])}
    radius: {g(q['radius'])}
    eccentricity: {g(q['eccentricity'])}
"""
    body += "supports:\n" + "".join(
        f"  - {{stiffness: {g(x['stiffness'])}, damping: {g(x['damping'])}}}\n" for x in sup)
    body += f"""unbalance_phase_difference: {g(p['unbalance_phase_difference'])}
contact:
  law: {c['law']}
  restitution: {g(c['restitution'])}
  friction: {g(c['friction'])}
  coating:
    youngs_modulus: {g(c['coating']['youngs_modulus'])}
    poisson_ratio: {g(c['coating']['poisson_ratio'])}
  convex_points:
"""
    for cp in c["convex_points"]:
        body += (f"    - {{disc: {cp['disc']}, curvature_radius: {g(cp['curvature_radius'])}, "
                 f"clearance: {g(cp['clearance'])}}}\n")
    body += f"speed_range: [{g(p['speed_range'][0])}, {g(p['speed_range'][1])}]\n"
    path.write_text(header + body)
    back = load_params(path)
    for k in ("shaft", "discs", "supports", "unbalance_phase_difference"):
        assert back[k] == p[k], k


# ----------------------------------------------------------------------------- verification
def _frac(tab, lo, hi, ok, both=True) -> float:
    sel = [s for s in tab if lo <= s <= hi]
    if not sel:
        return float("nan")
    good = [(tab[s]["c"] in ok and tab[s]["t"] in ok) if both else
            (tab[s]["c"] in ok or tab[s]["t"] in ok) for s in sel]
    return float(np.mean(good))


def _bands(tab, disc) -> str:
    out = []
    for s in sorted(tab):
        lab = tab[s][disc]
        if out and out[-1][2] == lab:
            out[-1][1] = s
        else:
            out.append([s, s, lab])
    return "; ".join(f"{a:g}" + ("" if a == b else f"–{b:g}") + f" {lab}" for a, b, lab in out)


def _agreement(a: dict, b: dict) -> float:
    common = [s for s in a if s in b]
    return float(np.mean([(a[s]["c"] == b[s]["c"]) and (a[s]["t"] == b[s]["t"]) for s in common]))


def _amp(tab, disc, lo=200.0, hi=800.0) -> float:
    """Largest y (m) of a disc over the speed range (the top of its bifurcation diagram)."""
    return max(r["ymax_" + disc] for s, r in tab.items() if lo <= s <= hi)


def _window(tab, lo, hi, lab="1T") -> list:
    return [s for s in sorted(tab) if lo < s < hi and tab[s]["c"] == lab and tab[s]["t"] == lab]


def verdicts(main: dict, studies: dict) -> list:
    """Claim-by-claim: the paper's statement, ours (numbers), match / partial / no."""
    out = []
    t = main
    on = onset(t)
    below = all(t[s]["c"] == "1T" and t[s]["t"] == "1T" for s in t if s < (on or 1e9))
    after = [s for s in sorted(t) if on is not None and on <= s <= on + 20]
    both2 = [s for s in after if t[s]["c"] == "2T" and t[s]["t"] == "2T"]
    v = "no"
    if on is not None and below:
        if abs(on - 440) <= 15 and both2:
            v = "match"
        elif abs(on - 440) <= 40:
            v = "partial"
    out.append({"claim": 1, "paper": "1T below ~450 rad/s; jump near 440 rad/s, both discs 2T",
                "ours": f"1T on both discs up to {on - 5 if on else 800:g} rad/s; first non-1T at "
                        f"{on} rad/s ({t[on]['c']}/{t[on]['t']} compressor/turbine)" if on else
                        "1T everywhere", "verdict": v})
    r = _near(t, 250)
    v = "match" if r["Ft"] == 0 and abs(r["Fc"] - 28) <= 6 else \
        ("partial" if r["Ft"] == 0 and 14 <= r["Fc"] <= 42 else "no")
    out.append({"claim": 2, "paper": "250 rad/s: only the compressor disc rubs, peak ≈ 28 N",
                "ours": f"compressor peak {r['Fc']:.1f} N, turbine {r['Ft']:.1f} N "
                        f"({r['c']}/{r['t']})", "verdict": v})
    f = _frac(t, 450, 480, ("2T", "QP"))
    w = _window(t, 480, 550)
    v = "match" if f >= 0.75 and w else ("partial" if f > 0 or w else "no")
    out.append({"claim": 3, "paper": "450–480 rad/s 2T or QP; then 1T again",
                "ours": f"{100 * f:.0f} % of 450–480 rad/s 2T/QP on both discs; 1T again at "
                        f"{w[0]:g}–{w[-1]:g} rad/s" if w else
                        f"{100 * f:.0f} % of 450–480 rad/s 2T/QP; no 1T window in 480–550",
                "verdict": v})
    fq = _frac(t, 550, 610, ("QP",))
    fa = _frac(t, 550, 610, ("QP",) + HIGH_PERIOD + ("3T", "4T"), both=False)
    v = "match" if fq >= 0.6 else ("partial" if fq > 0 or fa >= 0.3 else "no")
    out.append({"claim": 4, "paper": "550–610 rad/s quasi-periodic (closed curve)",
                "ours": f"QP on both discs at {100 * fq:.0f} % of 550–610 rad/s; non-1T/2T "
                        f"(QP, 3T+, chaos) on either disc at {100 * fa:.0f} %", "verdict": v})
    r = _near(t, 650)
    w = _window(t, 610, 650)
    ok650 = r["c"] == "2T" and r["t"] == "2T"
    v = "match" if ok650 and w else ("partial" if ok650 or (r["c"] == "2T" or r["t"] == "2T")
                                      else "no")
    out.append({"claim": 5, "paper": "650 rad/s 2T, after the QP and 1T windows",
                "ours": f"650 rad/s: {r['c']}/{r['t']}; 1T window in 610–650: "
                        + (f"{w[0]:g}–{w[-1]:g}" if w else "none"), "verdict": v})
    f4 = _frac(t, 730, 800, ("4T",))
    f4a = _frac(t, 730, 800, ("4T",), both=False)
    v = "match" if f4 >= 0.6 else ("partial" if f4a > 0 else "no")
    out.append({"claim": 6, "paper": "from ~730 rad/s 4T",
                "ours": f"4T on both discs at {100 * f4:.0f} % of 730–800 rad/s (either disc "
                        f"{100 * f4a:.0f} %); bands " + _bands({s: t[s] for s in t if s >= 700},
                                                              "c"), "verdict": v})
    n_ok, parts = 0, []
    for s, want in ((470, "t"), (550, "t"), (650, "t"), (730, "c"), (800, "c")):
        r = _near(t, s)
        ok = (r["Ft"] > r["Fc"] > 0) if want == "t" else (r["Fc"] > r["Ft"] > 0)
        n_ok += ok
        parts.append(f"{s}: {r['Fc']:.0f}/{r['Ft']:.0f} N {'✓' if ok else '✗'}")
    v = "match" if n_ok == 5 else ("partial" if n_ok >= 3 else "no")
    out.append({"claim": 7, "paper": "470/550/650: both rub, turbine stronger; 730/800: "
                                     "compressor stronger",
                "ours": "peak compressor/turbine " + "; ".join(parts), "verdict": v})
    if studies:
        out += _study_verdicts(main, studies)
    return out


def _study_verdicts(main: dict, st: dict) -> list:
    out = []
    base = st.get("table1", main)
    on0 = onset(base)
    a0 = _amp(base, "c")
    if "xi90" in st and "xi180" in st:
        t9, t18 = st["xi90"], st["xi180"]
        on9 = onset(t9)
        a9, a18 = _amp(t9, "c"), _amp(t18, "c")
        chaos9 = [s for s in t9 if "chaos" in (t9[s]["c"], t9[s]["t"])]
        ok9 = on9 is not None and on0 is not None and abs(on9 - on0) <= 30 and a9 < a0
        v = "match" if ok9 and not chaos9 else ("partial" if (a9 < a0) else "no")
        out.append({"claim": "8a", "paper": "ξ = 90°: jump speed moves slightly, amplitude falls; "
                                            "periodic or QP over 200–800",
                    "ours": f"first non-1T {on9} (ξ=0: {on0}) rad/s; compressor max y "
                            f"{a9 * 1e6:.1f} µm (ξ=0: {a0 * 1e6:.1f}); chaos at "
                            f"{len(chaos9)} speeds; compressor bands {_bands(t9, 'c')}",
                    "verdict": v})
        f1 = _frac(t18, 670, 800, ("1T",))
        smaller = a18 < a0 and a18 < a9
        v = "match" if smaller and f1 >= 0.9 else ("partial" if smaller or f1 >= 0.5 else "no")
        out.append({"claim": "8b", "paper": "ξ = 180°: smaller still; stable 1T over 670–800",
                    "ours": f"compressor max y {a18 * 1e6:.1f} µm (ξ=90: {a9 * 1e6:.1f}); 1T on "
                            f"both discs at {100 * f1:.0f} % of 670–800; bands "
                            f"{_bands(t18, 'c')}", "verdict": v})
    if "Rt1" in st:
        t = st["Rt1"]
        on = onset(t)
        qp = [s for s in t if "QP" in (t[s]["c"], t[s]["t"])]
        qp_in = [s for s in qp if 545 <= s <= 575]
        f1 = _frac(t, 650, 800, ("1T",))
        score9 = (on is not None and abs(on - 420) <= 15) + (bool(qp_in) and len(qp_in) == len(qp)) \
            + (f1 >= 0.8)
        out.append({"claim": "9a", "paper": "R_t1 = 1.27e-5 m: jump near 420, QP only 545–575, "
                                            "1T at high speed",
                    "ours": f"first non-1T {on} rad/s; QP at {len(qp)} speeds ({len(qp_in)} in "
                            f"545–575); 1T at {100 * f1:.0f} % of 650–800; bands {_bands(t, 'c')}",
                    "verdict": "match" if score9 == 3 else ("partial" if score9 else "no")})
    if "Rt2" in st:
        t = st["Rt2"]
        on = onset(t)
        ag = _agreement(t, base)
        ok = (on is not None and abs(on - 440) <= 15) + (ag >= 0.8)
        out.append({"claim": "9b", "paper": "R_t2 = 1.27e-5 m: jump near 440, little change",
                    "ours": f"first non-1T {on} rad/s; labels equal to ξ=0 at {100 * ag:.0f} % "
                            "of the speeds",
                    "verdict": "match" if ok == 2 else ("partial" if ok else "no")})
    if "dt1" in st:
        t = st["dt1"]
        on = onset(t, lo=350.0)
        rich = [s for s in t if 280 <= s <= 330 and (t[s]["c"], t[s]["t"]) != ("1T", "1T")]
        rich0 = [s for s in base if 280 <= s <= 330 and (base[s]["c"], base[s]["t"]) != ("1T", "1T")]
        f12 = _frac(t, 200, 800, ("1T", "2T"))
        nqp = sum("QP" in (t[s]["c"], t[s]["t"]) for s in t)
        nqp0 = sum("QP" in (base[s]["c"], base[s]["t"]) for s in base)
        jump_amp = t[on]["ymax_c"] if on else float("nan")
        jump_amp0 = base[on0]["ymax_c"] if on0 else float("nan")
        items = [len(rich) > len(rich0), on is not None and abs(on - 420) <= 15,
                 jump_amp < jump_amp0, f12 >= 0.8, nqp < nqp0 or nqp0 == 0]
        out.append({"claim": "10a", "paper": "δ_t1 = 0.03 mm: richer at 280–330, jump near 420 "
                                             "with smaller amplitude, mainly 1T/2T, shorter QP",
                    "ours": f"non-1T at {len(rich)} speeds in 280–330 (ξ=0: {len(rich0)}); first "
                            f"non-1T above 350: {on} rad/s, compressor y_max there "
                            f"{jump_amp * 1e6:.1f} µm (ξ=0 at {on0}: {jump_amp0 * 1e6:.1f}); 1T/2T "
                            f"at {100 * f12:.0f} %; QP at {nqp} speeds (ξ=0: {nqp0})",
                    "items": [bool(i) for i in items],
                    "verdict": "match" if all(items) else ("partial" if sum(items) >= 2 else "no")})
    if "dt2" in st:
        t = st["dt2"]
        ag = _agreement(t, base)
        da = _amp(t, "c") / a0 - 1
        on = onset(t)
        ok = (ag >= 0.8) + (abs(da) < 0.2) + (on is not None and on0 is not None
                                              and abs(on - on0) <= 20)
        out.append({"claim": "10b", "paper": "δ_t2 = 0.03 mm: little change",
                    "ours": f"labels equal to ξ=0 at {100 * ag:.0f} % of the speeds; compressor "
                            f"max y {100 * da:+.0f} %; first non-1T {on} (ξ=0: {on0}) rad/s",
                    "verdict": "match" if ok == 3 else ("partial" if ok else "no")})
    return out


def sensitivity(p: dict, factors=(0.8, 1.25)) -> list:
    """One knob at a time around the calibrated set: how each claim's penalty moves."""
    x0, law = knobs_of(p)
    base = default_params()
    rows = []
    ref = evaluate(x0, law, base)
    rows.append({"knob": "calibrated", "factor": 1.0, "score": ref["score"],
                 "penalties": ref["penalties"], "labels": ref["labels"],
                 "forces": ref["forces"]})
    for k in SPACE:
        for f in factors:
            x = dict(x0)
            x[k.name] = x0[k.name] * f if k.name not in ("ce",) else min(x0[k.name] * f, 0.99)
            rec = evaluate(x, law, base)
            rows.append({"knob": k.name, "factor": f, "score": rec["score"],
                         "penalties": rec["penalties"], "labels": rec["labels"],
                         "forces": rec["forces"]})
            print(f"  sensitivity {k.name} x{f:g}: {rec['score']:.2f}", file=sys.stderr)
    other = LAWS[1] if law == LAWS[0] else LAWS[0]
    rec = evaluate(x0, other, base)
    rows.append({"knob": "law=" + other, "factor": 1.0, "score": rec["score"],
                 "penalties": rec["penalties"], "labels": rec["labels"], "forces": rec["forces"]})
    return rows


CLAIM_GROUPS = {"1": ("c1_low", "c1_onset", "c1_2T"), "2": ("c2",), "3": ("c3",), "4": ("c4",),
                "5": ("c5",), "6": ("c6",), "7": ("c7",)}
MET_TOL = {"1": 0.25, "2": 0.2, "3": 0.0, "4": 0.5, "5": 0.0, "6": 0.5, "7": 0.0}


def claims_met(pen: dict) -> dict:
    """Which of claims 1-7 a search candidate meets (on the coarse search grid)."""
    return {c: sum(pen[k] for k in keys) <= MET_TOL[c] + 1e-9 for c, keys in CLAIM_GROUPS.items()}


def search_evidence(log: list, fig_dir: Path | None = None) -> dict:
    """Across all search candidates: how often each claim is met and which claims are met
    together (the evidence for claims that cannot be had at once); the 2T-onset speed
    against the first forward critical speed (figure)."""
    met = [claims_met(r["penalties"]) for r in log if r["penalties"].get("runaway", 0) == 0]
    keys = list(CLAIM_GROUPS)
    count = {c: int(sum(m[c] for m in met)) for c in keys}
    joint = {f"{a}&{b}": int(sum(m[a] and m[b] for m in met)) for i, a in enumerate(keys)
             for b in keys[i + 1:]}
    best_n = max((sum(m.values()) for m in met), default=0)
    combos: dict = {}
    for m in met:
        key = "+".join(c for c in keys if m[c]) or "none"
        combos[key] = combos.get(key, 0) + 1
    out = {"candidates": len(met), "met": count, "joint": joint, "most_claims_at_once": best_n,
           "combinations": dict(sorted(combos.items(), key=lambda kv: -kv[1]))}
    if fig_dir is not None:
        from rotor_rub_sim.plots import figures as plots
        on, w1, col = [], [], []
        for r in log:
            labs = {float(t.split(":")[0]): t.split(":")[1].split("/") for t in r["labels"].split()}
            tab = {s: {"c": v[0], "t": v[1]} for s, v in labs.items()}
            o = onset(tab)
            if o is not None and r["critical_speeds"]:
                on.append(o)
                w1.append(r["critical_speeds"][0])
                col.append("C1" if r["law"] == LAWS[1] else "C0")
        fig = plots.new_figure(6.0, 4.5)
        ax = fig.subplots()
        ax.scatter(w1, on, s=6, c=col)
        xs = np.linspace(100, 450, 2)
        for k, ls in ((2.0, "--"), (2.5, ":")):
            ax.plot(xs, k * xs, "k" + ls, lw=0.8, label=f"Ω = {k:g} ω₁")
        ax.axhline(440, color="0.5", lw=0.8)
        ax.set_xlabel("first forward critical speed ω₁ (no contact), rad/s")
        ax.set_ylabel("first non-1T speed on the run-up, rad/s")
        ax.set_title("Search candidates (blue: penetration LN, orange: Eq. 1 as printed)",
                     fontsize=9)
        ax.legend(fontsize=7, frameon=False)
        plots.save(fig, fig_dir / "calibration_search_onset.png")
    return out


#: verification run settings (full / quick)
VERIFY = {"full": {"grid": "200:800:5", "study_grid": "200:800:10", "settle": 300,
                   "settle_carry": 150, "revolutions": 300, "panel_revolutions": 200},
          "quick": {"grid": "200:800:25", "study_grid": "200:800:50", "settle": 150,
                    "settle_carry": 80, "revolutions": 100, "panel_revolutions": 60}}


def verify(p: dict, quick: bool, studies: bool = True, figures: bool = True,
           fig_dir: Path = FIGURES) -> dict:
    from rotor_rub_sim.plots import figures as plots
    from rotor_rub_sim.studies.reproduce import STUDIES, study_axis
    cfg = VERIFY["quick" if quick else "full"]
    timing = {}
    run = {k: cfg[k] for k in ("settle", "settle_carry", "revolutions")}
    grid = sorted(set(parse_speeds(cfg["grid"])) | set(PANEL_SPEEDS))
    t0 = time.perf_counter()
    res = sweep(p, grid, mode="updown", **run)
    timing["main_sweep_s"] = time.perf_counter() - t0
    up, down = table(res, 0), table(res, 1)
    out = {"settings": cfg, "grid": grid,
           "critical_speeds": critical_speeds(RotorModel.from_params(p), 3, 3000.0),
           "runup": {f"{s:g}": r for s, r in up.items()},
           "coastdown": {f"{s:g}": r for s, r in down.items()},
           "bands": {br: {d: _bands(tb, k) for d, k in (("compressor", "c"), ("turbine", "t"))}
                     for br, tb in (("runup", up), ("coastdown", down))}}
    stabs = {}
    sres = None
    if studies:
        sgrid = sorted(set(parse_speeds(cfg["study_grid"])) | set(PANEL_SPEEDS)
                       | {280.0, 290.0, 300.0, 310.0, 320.0, 330.0, 545.0, 575.0})
        t0 = time.perf_counter()
        sres = sweep(p, sgrid, mode="runup", axes=(study_axis(),), **run)
        timing["study_sweep_s"] = time.perf_counter() - t0
        for i, (key, *_rest) in enumerate(STUDIES):
            stabs[key] = table(sres, 0, i)
        out["studies"] = {key: {"overrides": ov, "paper": paper,
                                "bands": {d: _bands(stabs[key], k)
                                          for d, k in (("compressor", "c"), ("turbine", "t"))},
                                "max_y_um": {d: _amp(stabs[key], k) * 1e6
                                             for d, k in (("compressor", "c"), ("turbine", "t"))},
                                "onset": onset(stabs[key])}
                          for key, _, _, ov, paper in STUDIES}
    out["claims"] = verdicts(up, stabs)
    if figures:
        t0 = time.perf_counter()
        fig_dir.mkdir(parents=True, exist_ok=True)
        figs = {}
        fig = plots.bifurcation_figure(res, title="Calibrated set, ξ = 0: run-up and coast-down",
                                       marker_size=4.0 if len(grid) > 60 else 8.0)
        figs["bifurcation_xi0"] = plots.save(fig, fig_dir / "calibration_bifurcation_xi0.png")
        if sres is not None:
            for i, (key, fig_no, title, _, _) in enumerate(STUDIES):
                if key == "table1":
                    continue
                fig = plots.bifurcation_figure(sres, i1=i, title=f"Calibrated set, {title} "
                                               f"(paper {fig_no}), run-up",
                                               marker_size=5.0 if len(sgrid) > 60 else 8.0)
                figs[f"bifurcation_{key}"] = plots.save(
                    fig, fig_dir / f"calibration_bifurcation_{key}.png")
        sp = res.speeds
        t1 = time.perf_counter()
        runs = [res.continue_point(0, 0, 0, int(np.argmin(np.abs(sp - s))),
                                   cfg["panel_revolutions"]) for s in PANEL_SPEEDS]
        timing["panel_runs_s"] = time.perf_counter() - t1
        for disc in DISCS:
            fig = plots.response_figure(runs, disc, title=f"Calibrated set: {disc} disc "
                                        "(run-up state; cf. paper Figs. 8–9)")
            figs[f"response_{disc}"] = plots.save(fig, fig_dir / f"calibration_response_{disc}.png")
        for j, disc in enumerate(DISCS):
            fig = plots.impact_force_figure(runs, j, title=f"Calibrated set: impact force at "
                                            f"convex point {j + 1} ({disc}; cf. Figs. 10–11)")
            figs[f"impact_{disc}"] = plots.save(fig, fig_dir / f"calibration_impact_{disc}.png")
        out["panels"] = [{"speed": r.speed, "contacts": r.contact_summary()} for r in runs]
        fig, _ = plots.campbell_figure(RotorModel.from_params(p), np.linspace(0, 900, 91),
                                       max_frequency=1200)
        figs["campbell"] = plots.save(fig, fig_dir / "calibration_campbell.png")
        out["figures"] = {k: (str(Path(v).relative_to(ROOT)) if Path(v).is_relative_to(ROOT) else str(v))
                          for k, v in figs.items()}
        timing["figures_s"] = time.perf_counter() - t0
    out["timing"] = timing
    return out


HOW = """Calibrated model parameters of the dual-disc rotor (issue 7), SI units.
Same schema as table1.yaml; NOT the package default (the lead engineer
switches the default after review).

How it was obtained: scripts/calibrate.py ({mode}, seed {seed}) moved the
unknowns of table1.yaml within plausible ranges (docs/calibration.md), kept
what the paper states (convex-point radii 1.27e-4 m, clearances 0.02 mm,
200-800 rad/s, equal eccentricities, one coating on both sides), and scored
each candidate on a serial run-up sweep against the paper's section 3 claims
1-7 (xi = 0). Best score {score:.2f} ({n} candidates, {wall:.0f} s search).
Forward critical speeds (no contact): {crit} rad/s.
Claim-by-claim verification: docs/calibration.md,
benchmarks/results/calibration.json."""


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true", help="tiny search, coarse verification")
    ap.add_argument("--verify-only", action="store_true",
                    help="skip the search; verify the existing calibrated.yaml")
    ap.add_argument("--seed", type=int, default=7)
    ap.add_argument("--no-figures", action="store_true")
    ap.add_argument("--no-sensitivity", action="store_true")
    ap.add_argument("--output", type=Path, default=None,
                    help="write the yaml here instead of rotor_rub_sim/data/calibrated.yaml")
    args = ap.parse_args(argv)
    quick = args.quick
    t_all = time.perf_counter()
    RESULTS.mkdir(parents=True, exist_ok=True)
    suffix = "_quick" if quick else ""
    timing = {}
    # --quick exercises the whole pipeline without touching the shipped yaml / figures
    scratch = Path(tempfile.gettempdir()) / "rotor_rub_sim_calibration_quick"
    yaml_path = args.output or (scratch / "calibrated.yaml" if quick else CALIBRATED)
    yaml_path.parent.mkdir(parents=True, exist_ok=True)
    fig_dir = scratch / "figures" if quick else FIGURES
    if args.verify_only:
        p = load_params(args.output or CALIBRATED)
        search_info = None
        prev = RESULTS / f"calibration_search{suffix}.json"
        if prev.exists():   # keep the summary of the search that produced the yaml
            search_info = json.loads(prev.read_text())
    else:
        cfg = ({"random": 4, "es_starts": 1, "seeds": 1, "es_evals": 4} if quick else
               {"random": 240, "es_starts": 2, "seeds": len(SEEDS), "es_evals": 100})
        print(f"search: {cfg}", file=sys.stderr)
        s = search(cfg, args.seed)
        timing["search_s"] = s["wall_s"]
        best = s["best"]
        p = apply_overrides(default_params(), overrides(best["x"], best["law"]))
        crit = ", ".join(f"{c:.0f}" for c in best["critical_speeds"])
        write_yaml(p, yaml_path, HOW.format(mode="--quick" if quick else "full", seed=args.seed,
                                            score=best["score"], n=len(s["log"]),
                                            wall=s["wall_s"], crit=crit))
        search_info = {"best": best, "unrounded": s["unrounded"], "config": s["config"],
                       "seed": s["seed"], "wall_s": s["wall_s"],
                       "space": [k.__dict__ for k in SPACE], "fixed": FIXED,
                       "search_speeds": SEARCH_SPEEDS, "search_run": SEARCH_RUN,
                       "candidates": s["log"]}
        search_info["evidence"] = search_evidence(s["log"], fig_dir)
        (RESULTS / f"calibration_search{suffix}.json").write_text(
            json.dumps(search_info, indent=1, ensure_ascii=False))
        print(f"search done: score {best['score']:.2f} -> {yaml_path}", file=sys.stderr)
    t0 = time.perf_counter()
    ver = verify(p, quick, studies=True, figures=not args.no_figures, fig_dir=fig_dir)
    timing["verify_s"] = time.perf_counter() - t0
    if not quick:
        # the printed-Eq.-1 alternative (seed P, re-scored): evidence for the trade-off
        t0 = time.perf_counter()
        xp, lawp = SEEDS[1]
        pa = apply_overrides(default_params(), overrides(xp, lawp))
        cfg_v = VERIFY["full"]
        grid = sorted(set(parse_speeds(cfg_v["study_grid"])) | set(PANEL_SPEEDS))
        ra = sweep(pa, grid, mode="runup", settle=cfg_v["settle"],
                   settle_carry=cfg_v["settle_carry"], revolutions=cfg_v["revolutions"])
        ta = table(ra)
        ver["alternative_printed"] = {
            "knobs": xp, "law": lawp,
            "critical_speeds": critical_speeds(RotorModel.from_params(pa), 2, 3000.0),
            "bands": {d: _bands(ta, k) for d, k in (("compressor", "c"), ("turbine", "t"))},
            "claims": verdicts(ta, {})}
        if not args.no_figures:
            from rotor_rub_sim.plots import figures as plots
            fig = plots.bifurcation_figure(ra, title="Alternative set P (Eq. 1 as printed), "
                                           "ξ = 0, run-up", marker_size=5.0)
            plots.save(fig, fig_dir / "calibration_bifurcation_alt_printed.png")
        timing["alternative_s"] = time.perf_counter() - t0
    if not args.no_sensitivity and not quick:
        t0 = time.perf_counter()
        ver["sensitivity"] = sensitivity(p)
        timing["sensitivity_s"] = time.perf_counter() - t0
    timing["total_s"] = time.perf_counter() - t_all
    ver["timing_total"] = timing
    ver["params"] = p
    ver["search"] = None if search_info is None else {
        k: search_info[k] for k in ("best", "config", "seed", "wall_s")}
    (RESULTS / f"calibration{suffix}.json").write_text(
        json.dumps(ver, indent=1, ensure_ascii=False, default=float))
    for c in ver["claims"]:
        print(f"claim {c['claim']}: {c['verdict']:7s} {c['ours']}")
    print(f"total {timing['total_s']:.0f} s  {timing}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
