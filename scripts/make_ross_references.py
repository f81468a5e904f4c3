#!/usr/bin/env python3
"""Reference numbers of ROSS 2.3 for the misalignment and crack faults (test/test_faults.py).

Builds table1's rotor (data/table1.yaml: 3 Euler-Bernoulli elements, shear off, rotary
inertia and gyroscopics on, discs at the ends, isotropic bearings at the inner nodes)
in ROSS and stores in test/data/ross_faults.json:
  - the flexible-coupling misalignment force against shaft angle (MisalignmentFlex),
    for the parallel, angular and combined types;
  - the crack's uncracked / open tip stiffnesses and the cracked element's stiffness
    against shaft angle (Crack, Mayes and Gasch);
  - the steady response of run_misalignment and run_crack (with gravity) at the four
    probe stations: mean, 1X, 2X and 3X of x and y, fitted over the last revolutions.
    ROSS's Newmark evaluates the crack force from the previous step's displacement (an
    explicit lag, first order in dt), so run_crack is run at dt = 1e-4, 5e-5 and
    2.5e-5 s and the tests compare against its Richardson extrapolation to dt -> 0.
ROSS is not a dependency of the package or of CI: run this in a scratch venv

    python3 -m venv /work/scratch/rossvenv
    /work/scratch/rossvenv/bin/pip install ross-rotordynamics==2.3.0 "plotly<6" "pandas<3" pyyaml
    /work/scratch/rossvenv/bin/python scripts/make_ross_references.py

(it reads data/table1.yaml with PyYAML only and does not import rotor_rub_sim).
"""
from __future__ import annotations

import argparse
import contextlib
import io
import json
from pathlib import Path

import numpy as np
import yaml

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "test" / "data" / "ross_faults.json"
POISSON = 0.3
HARMONICS = 3
DT = 1.0e-4
DURATION = 1.5      # s from rest: the slowest mode (zeta ~ 0.03 at 410 rad/s) settles
FIT_FROM = 1.0      # s: steady part that is fitted
PROBE_NODES = (0, 1, 2, 3)   # compressor, support1, support2, turbine

MISALIGNMENT = {"type": "combined", "element": 1, "offset_x": 2.0e-4, "offset_y": 2.0e-4,
                "angle": 0.0872664626, "radial_stiffness": 4.0e4, "bending_stiffness": 3.8e4}
CRACK = {"element": 1, "depth_ratio": 0.4}
SPEED = 300.0
CRACK_DTS = (1.0e-4, 5.0e-5, 2.5e-5)


def load_table1() -> dict:
    text = (ROOT / "rotor_rub_sim" / "data" / "table1.yaml").read_text()
    return yaml.safe_load(text)


def _f(v) -> float:
    return float(v) if not isinstance(v, str) else float(v.strip())


def build_rotor(p: dict):
    import ross as rs
    sh = p["shaft"]
    E = _f(sh["youngs_modulus"])
    mat = rs.Material(name="rig_shaft", rho=_f(sh["density"]), E=E, G_s=E / (2 * (1 + POISSON)))
    od, idd = 2 * _f(sh["outer_radius"]), 2 * _f(sh["inner_radius"])
    shaft = [rs.ShaftElement(L=_f(L), idl=idd, odl=od, material=mat, n=i, shear_effects=False,
                             rotary_inertia=True, gyroscopic=True)
             for i, L in enumerate(sh["segment_lengths"])]
    discs = [rs.DiskElement(n=n, m=_f(d["mass"]), Id=_f(d["diametral_inertia"]),
                            Ip=_f(d["polar_inertia"]))
             for n, d in ((0, p["discs"]["compressor"]), (3, p["discs"]["turbine"]))]
    bearings = [rs.BearingElement(n=n, kxx=_f(s["stiffness"]), cxx=_f(s["damping"]))
                for n, s in zip((1, 2), p["supports"])]
    return rs.Rotor(shaft, discs, bearings)


def unbalance(p: dict):
    me = [_f(p["discs"][d]["mass"]) * _f(p["discs"][d]["eccentricity"])
          for d in ("compressor", "turbine")]
    return [0, 3], me, [0.0, _f(p["unbalance_phase_difference"])]


def fit(t, y, speed):
    """Mean and complex harmonics A_k (y = mean + sum Re(A_k e^{i k Omega t}))."""
    cols = [np.ones_like(t)]
    for k in range(1, HARMONICS + 1):
        cols += [np.cos(k * speed * t), np.sin(k * speed * t)]
    coef, *_ = np.linalg.lstsq(np.array(cols).T, y, rcond=None)
    return coef[0], [complex(coef[2 * k - 1], -coef[2 * k]) for k in range(1, HARMONICS + 1)]


def response(rotor, yout, t, speed, offset=None) -> dict:
    sel = t >= FIT_FROM
    out = {}
    for node in PROBE_NODES:
        for axis, name in ((0, "x"), (1, "y")):
            dof = rotor.number_dof * node + axis
            y = yout[sel, dof] - (0.0 if offset is None else offset[dof])
            mean, harm = fit(t[sel], y, speed)
            out[f"{name}{node}"] = {"mean": mean, "harmonics": [[h.real, h.imag] for h in harm]}
    return out


def lateral_static(rotor, load) -> np.ndarray:
    """Static deflection under ``load`` from the lateral DOFs of K (axial and torsion
    have no support in this rotor)."""
    nd = rotor.number_dof
    lat = np.array([i for i in range(rotor.ndof) if i % nd in (0, 1, 3, 4)])
    K = rotor.K(0.0)
    u = np.zeros(rotor.ndof)
    u[lat] = np.linalg.solve(K[np.ix_(lat, lat)], load[lat])
    return u


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=str(OUT))
    args = ap.parse_args()
    import ross as rs
    from ross.faults.crack import Crack
    from ross.faults.misalignment import MisalignmentFlex
    p = load_table1()
    rotor = build_rotor(p)
    nodes, me, phase = unbalance(p)
    t = np.arange(0.0, DURATION, DT)
    angles = np.linspace(0.0, 2 * np.pi, 73)
    ref = {"ross_version": rs.__version__, "rotor": "data/table1.yaml", "poisson_ratio": POISSON,
           "speed": SPEED, "dt": DT, "duration": DURATION, "fit_from": FIT_FROM,
           "harmonics": HARMONICS, "probe_nodes": list(PROBE_NODES), "angles": angles.tolist(),
           "misalignment": {}, "crack": {}}
    m = MISALIGNMENT
    for kind in ("parallel", "angular", "combined"):
        fault = MisalignmentFlex(rotor, n=m["element"], mis_type=kind,
                                 mis_distance_x=m["offset_x"], mis_distance_y=m["offset_y"],
                                 mis_angle=m["angle"], radial_stiffness=m["radial_stiffness"],
                                 bending_stiffness=m["bending_stiffness"])
        F = fault.compute_reaction_force(angles)
        left = fault.dofs
        entry = {"params": {**m, "type": kind}, "force_x": F[left[0]].tolist(),
                 "force_y": F[left[1]].tolist()}
        if kind == "combined":
            with contextlib.redirect_stdout(io.StringIO()):
                res = rotor.run_misalignment(
                    coupling="flex", n=m["element"], mis_type=kind,
                    mis_distance_x=m["offset_x"], mis_distance_y=m["offset_y"],
                    mis_angle=m["angle"], radial_stiffness=m["radial_stiffness"],
                    bending_stiffness=m["bending_stiffness"], input_torque=0, load_torque=0,
                    node=nodes, unbalance_magnitude=me, unbalance_phase=phase, speed=SPEED, t=t)
            entry["response"] = response(rotor, res.yout, res.t, SPEED)
        ref["misalignment"][kind] = entry
    weight = rotor.gravitational_force()
    sag = lateral_static(rotor, weight)
    ref["static_sag"] = {f"y{n}": sag[rotor.number_dof * n + 1] for n in PROBE_NODES}
    for model in ("Mayes", "Gasch"):
        ck = Crack(rotor, n=CRACK["element"], depth_ratio=CRACK["depth_ratio"], crack_model=model)
        Kth = np.array([ck._crack_model(a) for a in angles])
        entry = {"params": {**CRACK, "model": model.lower(), "poisson_ratio": POISSON},
                 "k_o": float(ck.Ko[0, 0]), "k_ce": float(ck.Kc[0, 0]), "k_cn": float(ck.Kc[1, 1]),
                 # stiffness loss K_elem - K_crack(theta) at (x_A, x_B) and (y_A, y_B)
                 "loss_xAxA": (ck.K_elem[0, 0] - Kth[:, 0, 0]).tolist(),
                 "loss_yAyA": (ck.K_elem[1, 1] - Kth[:, 1, 1]).tolist()}
        entry["response_by_dt"] = {}
        for dt in CRACK_DTS:
            with contextlib.redirect_stdout(io.StringIO()):
                res = rotor.run_crack(n=CRACK["element"], depth_ratio=CRACK["depth_ratio"],
                                      node=nodes, unbalance_magnitude=me, unbalance_phase=phase,
                                      crack_model=model, speed=SPEED,
                                      t=np.arange(0.0, DURATION, dt))
            # probes read from the static position of the uncracked rotor
            entry["response_by_dt"][repr(dt)] = response(rotor, res.yout, res.t, SPEED,
                                                         offset=sag)
        ref["crack"][model.lower()] = entry
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    Path(args.out).write_text(json.dumps(ref, indent=1))
    print(f"-> {args.out}")


if __name__ == "__main__":
    main()
