"""Scoring a candidate against the paper's §3 claims 1–7 (ξ = 0) on a run-up sweep.

A candidate is run as one serial run-up on :data:`SEARCH_SPEEDS` through the sweep driver;
:func:`score` gives a penalty per item of each claim (0.5 per disc and item), and
:func:`claim_scores` sums them per claim (0 = met exactly; :data:`MET_TOL` says when a
claim counts as met on this coarse grid). The same functions scored the first pass.
"""
from __future__ import annotations

import math
import time

import numpy as np

from rotor_rub_sim.core.fe import RotorModel
from rotor_rub_sim.core.modal import critical_speeds
from rotor_rub_sim.core.params import apply_overrides
from rotor_rub_sim.studies.calibration.space import overrides
from rotor_rub_sim.studies.sweep import SweepDefinition, run_sweep

PANEL_SPEEDS = (250.0, 470.0, 550.0, 650.0, 730.0, 800.0)
CLAIMS = ("1", "2", "3", "4", "5", "6", "7")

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
    peaks = [f for r in tab.values() for f in (r["Fc"], r["Ft"])]
    # friction-driven runaway, unphysical; a NaN peak (a diverged run) is one too, and
    # max() would drop it depending on where it stands
    runaway = any(not math.isfinite(f) for f in peaks) or max(peaks) > 5000.0
    pen["runaway"] = 3.0 if runaway else 0.0
    return float(sum(pen.values())), pen


def labels_line(tab: dict) -> str:
    return " ".join(f"{s:g}:{r['c']}/{r['t']}" for s, r in sorted(tab.items()))


CLAIM_GROUPS = {"1": ("c1_low", "c1_onset", "c1_2T"), "2": ("c2",), "3": ("c3",), "4": ("c4",),
                "5": ("c5",), "6": ("c6",), "7": ("c7",)}
MET_TOL = {"1": 0.25, "2": 0.2, "3": 0.0, "4": 0.5, "5": 0.0, "6": 0.5, "7": 0.0}


def claims_met(pen: dict) -> dict:
    """Which of claims 1-7 a search candidate meets (on the coarse search grid)."""
    return {c: sum(pen[k] for k in keys) <= MET_TOL[c] + 1e-9 for c, keys in CLAIM_GROUPS.items()}



def claim_scores(pen: dict) -> dict:
    """Penalty of each of claims 1-7 (the sum of its items; 0 = every item met)."""
    return {c: float(sum(pen[k] for k in CLAIM_GROUPS[c])) for c in CLAIMS}


def evaluate(x: dict, law: str, base: dict) -> dict:
    """Run and score one candidate (knob values ``x``, contact law) over ``base``."""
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


def table_from_record(rec: dict) -> dict:
    """The labels and the panel-speed forces of a stored record as a :func:`table`-like dict
    (forces elsewhere unknown: 0), enough to re-score every claim but the runaway guard."""
    tab = {}
    for item in rec["labels"].split():
        s, lab = item.split(":")
        c, t = lab.split("/")
        fc, ft = rec["forces"].get(s, [0.0, 0.0])
        tab[float(s)] = {"c": c, "t": t, "Fc": float(fc), "Ft": float(ft)}
    return tab
