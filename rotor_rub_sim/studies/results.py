"""A finished sweep: the arrays and metadata (:class:`SweepResult`, saved as ``.npz``),
speed bands of one motion label, continuing a stored point.

>>> [str(b) for b in speed_bands([200, 210, 220, 230], ["1T", "1T", "2T", "1T"])]
['200–210 rad/s: 1T', '220 rad/s: 2T', '230 rad/s: 1T']
"""
from __future__ import annotations

import json
import math
import os
import subprocess
import time
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Mapping, Sequence

import numpy as np

from rotor_rub_sim import __version__
from rotor_rub_sim.core.labels import active_faults
from rotor_rub_sim.core.params import DISC_NAMES, apply_overrides, validate
from rotor_rub_sim.core.simulator import Simulator
from rotor_rub_sim.core.runs import simulate
from rotor_rub_sim.core.slots import PROBE_CHANNELS
from rotor_rub_sim.studies.definition import SWEEP_FORMAT, SweepDefinition, SweepError
from rotor_rub_sim.studies.point import restore_state


@dataclass(frozen=True)
class Band:
    """Consecutive speeds [lo, hi] (rad/s) with one motion label."""

    lo: float
    hi: float
    label: str

    def __str__(self) -> str:
        span = f"{self.lo:g}" if self.lo == self.hi else f"{self.lo:g}–{self.hi:g}"
        return f"{span} rad/s: {self.label}"


def speed_bands(speeds: Sequence[float], labels: Sequence[str]) -> list[Band]:
    """Merge consecutive speeds (ascending) with the same label into bands."""
    order = np.argsort(np.asarray(speeds, float))
    out: list[Band] = []
    for i in order:
        s, lab = float(speeds[i]), str(labels[i])
        if out and out[-1].label == lab:
            out[-1] = replace(out[-1], hi=s)
        else:
            out.append(Band(s, s, lab))
    return out


_DISC_FIELDS_F = ("confidence", "y_min", "y_max", "radius_max")
_LINE_FIELDS = ("line_order", "line_frequency_hz", "line_amplitude_um")
_POINT_FIELDS = ("peak_force", "mean_force", "contact_fraction", "impact_velocity")


@dataclass
class SweepResult:
    """Arrays of a finished sweep, shape ``(branch, n_axis1, n_axis2, n_speeds, ...)``.

    ``data`` keys: poincare_y / poincare_ydot (.., disc, k) m, m/s (NaN padded),
    n_poincare (.., disc); label, kind (.., disc) str; period (.., disc) int (0 if
    not periodic); confidence, y_min, y_max, radius_max (.., disc) (m);
    line_order, line_frequency_hz, line_amplitude_um (.., disc, n_lines) (NaN if
    fewer lines); peak_force, mean_force (.., point) N; contact_fraction,
    impact_velocity (m/s), impacts (.., point); state_* (the simulator state after
    the point); simulated_s, sim_wall_s (integration), wall_s, cpu_s (the worker's
    CPU time, unaffected by other load) (..) s. Disc order: ``discs``.
    """

    meta: dict
    data: dict = field(default_factory=dict)

    # -- construction
    @classmethod
    def assemble(cls, plan: "SweepPlan", done: Mapping[int, dict],
                 sessions: list) -> "SweepResult":
        d = plan.definition
        shape = d.shape
        total = int(np.prod(shape))
        missing = [i for i in range(total) if i not in done]
        if missing:
            raise SweepError(f"{len(missing)} points missing")
        recs = [done[i]["record"] for i in range(total)]
        states = [done[i]["state"] for i in range(total)]
        D = len(DISC_NAMES)
        P = len(recs[0]["peak_force"])
        R = max(len(r["discs"][n]["poincare_y"]) for r in recs for n in DISC_NAMES)
        data = {}
        py = np.full((total, D, R), np.nan)
        pyd = np.full((total, D, R), np.nan)
        npc = np.zeros((total, D), np.int64)
        for i, r in enumerate(recs):
            for j, name in enumerate(DISC_NAMES):
                a, b = r["discs"][name]["poincare_y"], r["discs"][name]["poincare_ydot"]
                py[i, j, :len(a)], pyd[i, j, :len(b)], npc[i, j] = a, b, len(a)
        data.update(poincare_y=py, poincare_ydot=pyd, n_poincare=npc)
        for key in ("label", "kind"):
            data[key] = np.array([[r["discs"][n][key] for n in DISC_NAMES] for r in recs],
                                 dtype="U16")
        data["period"] = np.array([[r["discs"][n]["period"] for n in DISC_NAMES]
                                   for r in recs], np.int64)
        for key in _DISC_FIELDS_F + _LINE_FIELDS:
            data[key] = np.array([[r["discs"][n][key] for n in DISC_NAMES] for r in recs],
                                 float)
        for key in _POINT_FIELDS:
            data[key] = np.array([r[key] for r in recs], float).reshape(total, P)
        data["impacts"] = np.array([r["impacts"] for r in recs], np.int64).reshape(total, P)
        for key in ("simulated_s", "sim_wall_s", "wall_s", "cpu_s"):
            data[key] = np.array([r[key] for r in recs], float)
        for key in ("probe_1x_re", "probe_1x_im", "probe_mean"):
            data[key] = np.array([r[key] for r in recs], float).reshape(total, -1)
        data["full_spectrum"] = np.array([r["full_spectrum"] for r in recs], float)
        data["fixed_point_failures"] = np.array([r["fixed_point_failures"] for r in recs],
                                                np.int64)
        # simulated s at which a point's run diverged (label "diverged"), NaN elsewhere
        data["diverged_at_s"] = np.array([r.get("diverged_at_s", np.nan) for r in recs], float)
        for key in states[0]:
            if key in Simulator.NULLABLE_STATE_KEYS:    # may hold None: JSON text per point
                data["statejson_" + key] = np.array([json.dumps(s[key]) for s in states])
            else:
                data["state_" + key] = np.array([s[key] for s in states])
        data = {k: v.reshape(shape + v.shape[1:]) for k, v in data.items()}
        timed = [s for s in sessions if "wall_s" in s]      # a killed session has no end
        wall = sum(s["wall_s"] for s in timed)
        computed = sum(s.get("computed_points", 0) for s in timed)
        simulated = float(data["simulated_s"].sum())
        timing = {"wall_s": wall, "points": total, "computed_points_timed": computed,
                  "points_per_s": computed / wall if wall > 0 else None,
                  "simulated_s": simulated,
                  "realtime_factor_per_core": simulated / float(data["sim_wall_s"].sum()),
                  "realtime_factor_wall": simulated / wall if wall > 0 and computed == total
                  else None}
        meta = {"format": SWEEP_FORMAT, "key": plan.key, "definition": d.to_dict(),
                "params": plan.params, "discs": list(DISC_NAMES),
                "points": [cp["disc"] for cp in plan.params["contact"]["convex_points"]],
                "probes": list(PROBE_CHANNELS),
                # ground truth per case: the faults each point ran with (every onset passed)
                "faults": {f"{i1},{i2}": active_faults(p, math.inf)
                           for (i1, i2), p in plan.case_params.items()},
                "code": code_version(), "sessions": sessions, "timing": timing,
                "created": time.strftime("%Y-%m-%dT%H:%M:%S")}
        return cls(meta, data)

    # -- files
    def save(self, path: str | Path) -> Path:
        """One ``.npz``: the arrays plus ``meta`` (JSON text). Written atomically."""
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_name(path.name + ".tmp")
        with open(tmp, "wb") as fh:
            np.savez_compressed(fh, meta=np.array(json.dumps(self.meta)), **self.data)
        os.replace(tmp, path)
        return path

    @classmethod
    def load(cls, path: str | Path) -> "SweepResult":
        with np.load(path, allow_pickle=False) as f:
            meta = json.loads(str(f["meta"]))
            data = {k: f[k] for k in f.files if k != "meta"}
        return cls(meta, data)

    # -- views
    @property
    def definition(self) -> SweepDefinition:
        return SweepDefinition.from_dict(self.meta["definition"])

    @property
    def speeds(self) -> np.ndarray:
        return np.array(self.meta["definition"]["speeds"])

    @property
    def shape(self) -> tuple:
        return tuple(self.data["label"].shape[:4])

    @property
    def discs(self) -> list[str]:
        return list(self.meta["discs"])

    @property
    def branches(self) -> tuple:
        return self.definition.branches

    def one_x(self, branch: int = 0, i1: int = 0, i2: int = 0):
        """(speeds, complex 1X vectors (S, probes) m, mean positions (S, probes) m, probe
        names) of one case and branch, for Bode / polar / centreline plots."""
        if "probe_1x_re" not in self.data:
            raise SweepError("this sweep file has no 1X data (made before sweep format 2); "
                             "rerun the sweep")
        vec = self.data["probe_1x_re"][branch, i1, i2] + 1j * self.data["probe_1x_im"][branch,
                                                                                      i1, i2]
        return (self.speeds, vec, self.data["probe_mean"][branch, i1, i2],
                tuple(self.meta.get("probes", PROBE_CHANNELS)))

    def full_cascade(self, disc: str, branch: int = 0, i1: int = 0, i2: int = 0):
        """The full-spectrum cascade of one disc over the sweep's speeds, as a
        :class:`rotor_rub_sim.signals.tracking.FullCascade` (amplitude in m, signed Hz on
        a common grid up to 4X of the top speed; each point's order bins mapped to Hz)."""
        from rotor_rub_sim.signals.tracking import FullCascade
        from rotor_rub_sim.studies.point import FULL_SPECTRUM_MAX_ORDER, full_spectrum_orders
        if "full_spectrum" not in self.data:
            raise SweepError("this sweep file has no full spectra (made before sweep "
                             "format 3); rerun the sweep")
        orders = full_spectrum_orders()
        amp = self.data["full_spectrum"][branch, i1, i2, :, self.discs.index(disc)]
        speeds = self.speeds
        top = FULL_SPECTRUM_MAX_ORDER * float(np.max(speeds)) / (2 * math.pi)
        hz = np.linspace(-top, top, 2 * len(orders) - 1)
        rows = []
        for s, a in zip(speeds, amp):
            # nearest order bin of each Hz cell; cells beyond this point's 4X are empty
            o = hz * 2 * math.pi / s
            j = np.round((o - orders[0]) / (orders[1] - orders[0])).astype(np.int64)
            row = np.where((j >= 0) & (j < len(orders)), a[np.clip(j, 0, len(orders) - 1)], 0.0)
            rows.append(row)
        return FullCascade(np.zeros(len(speeds)), np.asarray(speeds, float), hz,
                           np.array(rows))

    def physics(self) -> dict:
        """The arrays that must not depend on workers or scheduling (no timings)."""
        return {k: v for k, v in self.data.items() if k not in ("sim_wall_s", "wall_s", "cpu_s")}

    def bands(self, disc: str, branch: int = 0, i1: int = 0, i2: int = 0) -> list[Band]:
        j = self.discs.index(disc)
        return speed_bands(self.speeds, self.data["label"][branch, i1, i2, :, j])

    def case_params(self, i1: int = 0, i2: int = 0) -> dict:
        d = self.definition
        ov = {}
        if len(d.axes) > 0:
            ov.update(d.axes[0].overrides[i1])
        if len(d.axes) > 1:
            ov.update(d.axes[1].overrides[i2])
        return apply_overrides(self.meta["params"], ov) if ov else validate(self.meta["params"])

    def state(self, branch: int, i1: int, i2: int, s: int) -> dict:
        """Simulator state after point (branch, i1, i2, s) (for :meth:`continue_point`)."""
        st = {k[6:]: self.data[k][branch, i1, i2, s].tolist()
              for k in self.data if k.startswith("state_")}
        st.update({k[10:]: json.loads(str(self.data[k][branch, i1, i2, s]))
                   for k in self.data if k.startswith("statejson_")})
        return st

    def continue_point(self, branch: int, i1: int, i2: int, s: int, revolutions: float,
                       settle: float = 0.0):
        """Record ``revolutions`` more at point s from its stored end state: the same
        attractor (branch of a hysteresis) the sweep was on. Returns a SimulationResult."""
        d = self.definition
        st = self.state(branch, i1, i2, s)
        st["sample_index"] = int(st["sample_index"])
        p = self.case_params(i1, i2)
        sim = Simulator(p, st["speed"], d.sample_rate, d.elements_per_segment, d.max_step,
                        initial="rest")
        restore_state(sim, st)
        return simulate(p, d.speeds[s], settle, revolutions, d.sample_rate,
                        max_step=d.max_step, elements_per_segment=d.elements_per_segment,
                        simulator=sim)

    def peak_forces(self, b: int, i1: int, i2: int) -> list[dict]:
        """Largest peak contact force of each convex point over the speeds of one branch
        and case, and the speed it is at (None for a point with no finite value: every
        speed diverged)."""
        pk = self.data["peak_force"][b, i1, i2]
        out = []
        for j in range(pk.shape[1]):
            col = pk[:, j]
            k = int(np.nanargmax(col)) if np.isfinite(col).any() else None
            out.append({"point": j + 1, "disc": self.meta["points"][j],
                        "max": None if k is None else float(col[k]),
                        "at_speed": None if k is None else float(self.speeds[k])})
        return out

    def summary(self) -> dict:
        """JSON-able digest: definition, timing, bands and peak forces per case."""
        d = self.definition
        cases = []
        B, N1, N2, S = self.shape
        for b in range(B):
            for i1 in range(N1):
                for i2 in range(N2):
                    case = {"branch": d.branches[b]}
                    for k, a in enumerate(d.axes):
                        case[a.name] = a.labels[(i1, i2)[k]]
                    case["bands"] = {disc: [str(x) for x in self.bands(disc, b, i1, i2)]
                                     for disc in self.discs}
                    if "faults" in self.meta:
                        case["faults"] = self.meta["faults"][f"{i1},{i2}"]
                    case["peak_force_N"] = self.peak_forces(b, i1, i2)
                    diverged = np.isfinite(self.data["diverged_at_s"][b, i1, i2]) \
                        if "diverged_at_s" in self.data else np.zeros(S, bool)
                    case["diverged_at_speeds"] = [float(v) for v in self.speeds[diverged]]
                    cases.append(case)
        return {"definition": self.meta["definition"], "code": self.meta["code"],
                "timing": self.meta["timing"], "shape": list(self.shape), "cases": cases}


def code_version() -> dict:
    """``rotor_rub_sim.__version__`` and ``git describe`` of the source tree (or None)."""
    git = None
    try:
        here = Path(__file__).resolve().parent
        git = subprocess.run(["git", "describe", "--always", "--dirty", "--tags"], cwd=here,
                             capture_output=True, text=True, timeout=5).stdout.strip() or None
    except (OSError, subprocess.SubprocessError):
        pass
    return {"version": __version__, "git": git}
