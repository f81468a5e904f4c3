"""Verification of a parameter set on fine sweeps (run-up / coast-down, the paper's parameter
studies, response panels, figures), the one-knob sensitivity study, and the yaml writer."""
from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np

from rotor_rub_sim.core.fe import RotorModel
from rotor_rub_sim.core.modal import critical_speeds
from rotor_rub_sim.core.params import load_params, table1_params
from rotor_rub_sim.studies.calibration.scoring import PANEL_SPEEDS, evaluate, onset, sweep, table
from rotor_rub_sim.studies.calibration.space import LAWS, SPACE, knobs_of
from rotor_rub_sim.studies.calibration.verdicts import _amp, _bands, verdicts
from rotor_rub_sim.studies.sweep import parse_speeds

ROOT = Path(__file__).resolve().parents[3]
FIGURES = ROOT / "docs" / "figures"
DISCS = ("compressor", "turbine")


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
  friction_regularisation: {g(c['friction_regularisation'])}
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
    for k in ("shaft", "discs", "supports", "unbalance_phase_difference", "contact"):
        assert back[k] == p[k], k


def sensitivity(p: dict, factors=(0.8, 1.25)) -> list:
    """One knob at a time around the calibrated set: how each claim's penalty moves."""
    x0, law = knobs_of(p)
    base = table1_params()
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


