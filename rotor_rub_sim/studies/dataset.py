"""Labelled datasets for machine learning: windows of probe signals over a grid of
scenarios with their ground truth, written to Parquet with a manifest.

A :class:`DatasetDefinition` is a grid: fault scenarios (:data:`SCENARIOS`: which
convex points may rub), unbalance scales, speeds, probe-noise levels (the
transducer effect available today) and noise seeds. One **run** per (scenario,
unbalance scale, speed) is simulated at constant speed (settle, then
``windows_per_run`` consecutive windows of ``window_samples`` samples); every
(noise level, seed) of the grid adds its noise to the same run, so each run gives
``windows_per_run × len(noise_std) × len(seeds)`` windows. Runs are independent
tasks on the sweeps' executors (in process, process pool, Dask) and each is a pure
function of its parameters and seeds: the dataset does not depend on the worker
count or the scheduler.

Files in the output directory:

* ``manifest.json``: format, package version and ``git describe``, the definition,
  the base parameter set, every run with its parameter overrides and its part file,
  the noise seeds, the label schema (:data:`LABEL_SCHEMA`), the sessions that wrote it;
* ``windows/part-NNNNN.parquet``: one row per window: ids, scenario, speed, noise,
  seed, start time, the 8 probe channels (m, fixed-size float64 lists, noise
  added), the keyphasor marks inside the window (s from the window start), and the
  ground-truth impact-force channels ``truth_normal_1/2`` (N; not a measurement);
* ``labels/part-NNNNN.parquet``: the labels in long form, **one row per (window,
  fault)**: ``kind`` (``unbalance``, ``rub``; new fault kinds of the rig are new
  values with their own rows), ``location`` (the disc), ``present`` (from the
  run's parameters), ``active`` (measured in the window: the rub touched at least
  once), ``onset_time``, ``parameters`` (JSON; a rub's ``convex_point``),
  ``severity`` with ``severity_unit``, and for rubs the window's measured
  ``contact_fraction``, ``peak_normal_N``, ``impacts`` (:data:`LABEL_SCHEMA`).

Resume: a run is done when its windows part exists (each part is written to a
temporary name and renamed, labels first); running the same definition again skips
done runs. A manifest of another definition is refused unless ``restart``.
"""
from __future__ import annotations

import json
import math
import os
import sys
import time
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Callable, Mapping

import numpy as np

from rotor_rub_sim import __version__
from rotor_rub_sim.core.params import (DISC_NAMES, MAX_SPEED, ParamError, apply_overrides,
                                        validate)
from rotor_rub_sim.core.simulator import DEFAULT_MAX_STEP, simulate
from rotor_rub_sim.core.slots import PROBE_CHANNELS
from rotor_rub_sim.studies.checkpoint import canonical_json
from rotor_rub_sim.studies.executors import make_executor, wait_first
from rotor_rub_sim.studies.results import code_version

DATASET_FORMAT = 1
MAX_NOISE_STD = 1e-3      # m, the node's probe_noise_std limit
#: fault scenario -> which convex points are enabled (point 1 faces the compressor disc)
SCENARIOS = {"unbalance": (False, False), "rub_compressor": (True, False),
             "rub_turbine": (False, True), "rub_both": (True, True)}
LABEL_SCHEMA = {
    "window_id": "int64: the window (windows table)",
    "kind": "string: unbalance | rub (new fault kinds of the rig add values, one row each)",
    "location": "string: the disc (unbalance; rub: the disc its convex point faces)",
    "present": "bool: the fault is in the run's parameters",
    "active": "bool: measured in the window (rub: in contact at least one sample)",
    "onset_time": "float64: s of simulated time from which the fault acts (0: always)",
    "parameters": "string: JSON of the fault's parameters (rub: convex_point, clearance, ...)",
    "severity": "float64: unbalance m*e (kg m); rub: contact fraction of the window",
    "severity_unit": "string: kg m | fraction",
    "contact_fraction": "float64 or null: rub rows, fraction of samples in contact",
    "peak_normal_N": "float64 or null: rub rows, peak normal force in the window (N)",
    "impacts": "int64 or null: rub rows, contact onsets in the window",
}


class DatasetError(RuntimeError):
    """A dataset cannot start or resume (e.g. a manifest of another definition)."""


@dataclass(frozen=True)
class DatasetDefinition:
    """The grid and the windowing (all the dataset depends on, besides the parameters)."""

    speeds: tuple
    scenarios: tuple = ("unbalance", "rub_compressor", "rub_turbine", "rub_both")
    unbalance_scales: tuple = (1.0,)
    noise_std: tuple = (0.0,)
    seeds: tuple = (0,)
    window_samples: int = 4096
    windows_per_run: int = 4
    settle: float = 200.0
    sample_rate: float = 10_000.0
    max_step: float = DEFAULT_MAX_STEP

    def __post_init__(self):
        for key in ("speeds", "unbalance_scales", "noise_std"):
            vals = tuple(float(v) for v in getattr(self, key))
            object.__setattr__(self, key, vals)
            if not vals:
                raise ParamError(key, [], "needs at least one value")
        if any(not (0 < s <= MAX_SPEED) for s in self.speeds):
            raise ParamError("speeds", list(self.speeds), f"speeds in (0, {MAX_SPEED:g}] rad/s")
        if any(not (s >= 0 and math.isfinite(s)) for s in self.unbalance_scales):
            raise ParamError("unbalance_scales", list(self.unbalance_scales), "finite, >= 0")
        if any(not (0 <= s <= MAX_NOISE_STD) for s in self.noise_std):
            raise ParamError("noise_std", list(self.noise_std), f"in [0, {MAX_NOISE_STD:g}] m")
        object.__setattr__(self, "scenarios", tuple(self.scenarios))
        object.__setattr__(self, "seeds", tuple(int(s) for s in self.seeds))
        bad = [s for s in self.scenarios if s not in SCENARIOS]
        if bad or not self.scenarios:
            raise ParamError("scenarios", list(self.scenarios), f"one or more of {list(SCENARIOS)}")
        if not self.seeds or any(s < 0 for s in self.seeds):
            raise ParamError("seeds", list(self.seeds), "one or more integers >= 0")
        for key in ("window_samples", "windows_per_run"):
            object.__setattr__(self, key, int(getattr(self, key)))
        if not 64 <= self.window_samples <= 2 ** 20:
            raise ParamError("window_samples", self.window_samples, "in [64, 1048576]")
        if not 1 <= self.windows_per_run <= 10_000:
            raise ParamError("windows_per_run", self.windows_per_run, "in [1, 10000]")
        for key in ("settle", "sample_rate", "max_step"):
            object.__setattr__(self, key, float(getattr(self, key)))
        if not 0 <= self.settle <= 1e5:
            raise ParamError("settle", self.settle, "in [0, 100000] revolutions")
        if not (0 < self.sample_rate <= 1e6 and 0 < self.max_step <= 1e-2):
            raise ParamError("sample_rate/max_step", (self.sample_rate, self.max_step),
                             "in (0, 1e6] Hz / (0, 0.01] s")

    def runs(self) -> list[dict]:
        """One entry per simulated run: id, scenario, unbalance scale, speed."""
        out = []
        for sc in self.scenarios:
            for scale in self.unbalance_scales:
                for speed in self.speeds:
                    out.append({"run_id": len(out), "scenario": sc, "unbalance_scale": scale,
                                "speed": speed})
        return out

    @property
    def windows_per_run_total(self) -> int:
        """Windows one run contributes (all noise levels and seeds)."""
        return self.windows_per_run * len(self.noise_std) * len(self.seeds)

    def to_dict(self) -> dict:
        return {k: list(v) if isinstance(v, tuple) else v for k, v in asdict(self).items()}


def run_overrides(base: Mapping, run: Mapping) -> dict:
    """Parameter overrides of a run: enabled convex points, scaled eccentricities."""
    ov = {}
    for j, on in enumerate(SCENARIOS[run["scenario"]]):
        ov[f"contact.convex_points.{j}.enabled"] = bool(on)
    for disc in DISC_NAMES:
        ov[f"discs.{disc}.eccentricity"] = base["discs"][disc]["eccentricity"] * \
            run["unbalance_scale"]
    return ov


# ---------------------------------------------------------------------------- one run
def _noise(std: float, seed: int, run_id: int, shape) -> np.ndarray:
    """Reproducible white probe noise of one (run, seed): independent of worker order."""
    if std == 0.0:
        return np.zeros(shape)
    return np.random.default_rng([int(seed), int(run_id)]).normal(0.0, std, shape)


def compute_run(task: Mapping) -> dict:
    """Simulate one run and cut its windows and label rows (module level: picklable).

    Returns {"windows": {column: list}, "labels": {column: list}} (plain Python / numpy
    values, turned into Parquet by the caller)."""
    d = DatasetDefinition(**{k: tuple(v) if isinstance(v, list) else v
                             for k, v in task["definition"].items()})
    run, params = task["run"], task["params"]
    W, K = d.window_samples, d.windows_per_run
    speed = run["speed"]
    revs = K * W / d.sample_rate * speed / (2 * math.pi)
    res = simulate(params, speed, d.settle, revs + 1.0, d.sample_rate, max_step=d.max_step)
    b = res.block
    n = K * W
    if len(b.t) < n:
        raise DatasetError(f"run {run['run_id']}: {len(b.t)} samples < {n}")
    t, probes, normal, contact = b.t[:n], b.probes[:n], b.normal[:n], b.contact[:n]
    faults = fault_rows(params)
    win = {k: [] for k in ("window_id", "run_id", "scenario", "unbalance_scale", "speed",
                           "noise_std", "seed", "window_index", "t0", "sample_rate")}
    win.update({name: [] for name in PROBE_CHANNELS})
    win.update({"keyphasor": [], "truth_normal_1": [], "truth_normal_2": []})
    lab = {k: [] for k in LABEL_SCHEMA}
    wid = run["run_id"] * d.windows_per_run_total
    for ni, std in enumerate(d.noise_std):
        for seed in d.seeds:
            noisy = probes + _noise(std, seed, run["run_id"], probes.shape)
            for k in range(K):
                s = slice(k * W, (k + 1) * W)
                t0 = float(t[s][0])
                for key, val in (("window_id", wid), ("run_id", run["run_id"]),
                                 ("scenario", run["scenario"]),
                                 ("unbalance_scale", run["unbalance_scale"]),
                                 ("speed", speed), ("noise_std", std), ("seed", seed),
                                 ("window_index", k), ("t0", t0),
                                 ("sample_rate", d.sample_rate)):
                    win[key].append(val)
                for c, name in enumerate(PROBE_CHANNELS):
                    win[name].append(noisy[s, c])
                keys = b.keyphasor[(b.keyphasor >= t0) & (b.keyphasor <= float(t[s][-1]))]
                win["keyphasor"].append(keys - t0)
                for j in range(2):
                    win[f"truth_normal_{j + 1}"].append(normal[s, j])
                for f in faults:
                    row = {"window_id": wid, **f}
                    if f["kind"] == "rub":
                        j = json.loads(f["parameters"])["convex_point"]
                        c = contact[s, j]
                        frac = float(c.mean())
                        row.update(active=bool(c.any()), severity=frac, contact_fraction=frac,
                                   peak_normal_N=float(normal[s, j].max()) + 0.0,
                                   impacts=int(np.count_nonzero(c[1:] & ~c[:-1]) + int(c[0])))
                    for key in LABEL_SCHEMA:
                        lab[key].append(row.get(key))
                wid += 1
    return {"windows": win, "labels": lab, "simulated_s": float(res.simulated_time_s)}


def fault_rows(params: Mapping) -> list[dict]:
    """The run's faults as label rows before measurement: every disc's unbalance and
    every convex point's rub, present or not (absent ones are the negatives).

    Same vocabulary as the rig's ground truth (kind, location, parameters, onset_time);
    the faults of the ``faults`` parameter group (misalignment, crack, ...) are to be
    added here as further rows once the simulator has them.
    """
    rows = []
    for disc in DISC_NAMES:
        d = params["discs"][disc]
        me = float(d["mass"]) * float(d["eccentricity"])
        rows.append({"kind": "unbalance", "location": disc, "present": me > 0,
                     "active": me > 0, "onset_time": 0.0,
                     "parameters": json.dumps({"eccentricity": d["eccentricity"],
                                               "mass_eccentricity": me}),
                     "severity": me, "severity_unit": "kg m"})
    c = params["contact"]
    for j, cp in enumerate(c["convex_points"]):
        rows.append({"kind": "rub", "location": cp["disc"], "present": bool(cp["enabled"]),
                     "onset_time": 0.0,
                     "parameters": json.dumps({"convex_point": j, "clearance": cp["clearance"],
                                               "curvature_radius": cp["curvature_radius"],
                                               "law": c["law"], "friction": c["friction"],
                                               "restitution": c["restitution"]}),
                     "severity_unit": "fraction"})
    return rows


# ---------------------------------------------------------------------------- files
def _tables(result: dict, window_samples: int):
    import pyarrow as pa
    win = dict(result["windows"])
    arrays, names = [], []
    sample_list = pa.list_(pa.float64(), window_samples)
    for key, values in win.items():
        if key in PROBE_CHANNELS or key.startswith("truth_normal"):
            flat = np.concatenate(values) if values else np.zeros(0)
            arrays.append(pa.FixedSizeListArray.from_arrays(pa.array(flat), window_samples)
                          .cast(sample_list))
        elif key == "keyphasor":
            arrays.append(pa.array([np.asarray(v, float) for v in values],
                                   pa.list_(pa.float64())))
        else:
            arrays.append(pa.array(values))
        names.append(key)
    windows = pa.Table.from_arrays(arrays, names=names)
    lab = result["labels"]
    types = {"window_id": pa.int64(), "kind": pa.string(), "location": pa.string(),
             "present": pa.bool_(), "active": pa.bool_(), "onset_time": pa.float64(),
             "parameters": pa.string(), "severity": pa.float64(),
             "severity_unit": pa.string(), "contact_fraction": pa.float64(),
             "peak_normal_N": pa.float64(), "impacts": pa.int64()}
    labels = pa.Table.from_arrays([pa.array(lab[k], types[k]) for k in LABEL_SCHEMA],
                                  names=list(LABEL_SCHEMA))
    return windows, labels


def _write_parquet(table, path: Path) -> None:
    import pyarrow.parquet as pq
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".tmp")
    pq.write_table(table, tmp, compression="zstd")
    os.replace(tmp, path)


def part_name(run_id: int) -> str:
    return f"part-{run_id:05d}.parquet"


def _key(d: DatasetDefinition, base: dict) -> str:
    import hashlib
    return hashlib.sha256(canonical_json({"definition": d.to_dict(), "params": base,
                                      "version": __version__, "format": DATASET_FORMAT})
                          .encode()).hexdigest()[:16]


def _write_json(path: Path, obj) -> None:
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(json.dumps(obj, indent=1) + "\n", encoding="utf-8")
    os.replace(tmp, path)


# ---------------------------------------------------------------------------- run
def build_dataset(definition: DatasetDefinition, params: Mapping, out: str | Path, *,
                  workers: int | None = None, scheduler: str | None = None, client=None,
                  progress: bool = True, restart: bool = False,
                  on_run: Callable[[int], None] | None = None) -> dict:
    """Write (or resume) the dataset in ``out``; returns the manifest.

    workers / scheduler / client / progress / restart: as :func:`run_sweep`.
    on_run(run_id): called after a run's parts are written (a test hook; an exception
    from it stops the build like an interruption).
    """
    base = validate(params)
    d = definition
    runs = d.runs()
    run_params = {}
    for r in runs:        # every run validated before anything is simulated
        r["overrides"] = run_overrides(base, r)
        r["part"] = part_name(r["run_id"])
        run_params[r["run_id"]] = apply_overrides(base, r["overrides"])
    out = Path(out)
    key = _key(d, base)
    manifest_path = out / "manifest.json"
    sessions = []
    if manifest_path.exists() and not restart:
        old = json.loads(manifest_path.read_text())
        if old.get("key") != key:
            raise DatasetError(f"{out} holds a dataset of another definition (key "
                               f"{old.get('key')} != {key}); use --restart or another --out")
        sessions = old.get("sessions", [])
    if restart:
        for sub in ("windows", "labels"):
            for f in (out / sub).glob("part-*.parquet") if (out / sub).exists() else []:
                f.unlink()
    out.mkdir(parents=True, exist_ok=True)
    done = {r["run_id"] for r in runs if (out / "windows" / r["part"]).exists()}
    session = {"code": code_version(), "started": time.strftime("%Y-%m-%dT%H:%M:%S"),
               "resumed_runs": len(done)}
    manifest = {"format": DATASET_FORMAT, "key": key,
                "package": {"name": "rotor_rub_sim", **code_version()},
                "definition": d.to_dict(), "params": base, "runs": runs,
                "windows_per_run": d.windows_per_run_total,
                "windows": len(runs) * d.windows_per_run_total,
                "channels": list(PROBE_CHANNELS), "channel_unit": "m",
                "truth_channels": {"truth_normal_1": "N, convex point 1 (compressor)",
                                   "truth_normal_2": "N, convex point 2 (turbine)"},
                "noise": {"kind": "white Gaussian, added to every probe channel",
                          "rng": "numpy default_rng([seed, run_id])"},
                "label_schema": LABEL_SCHEMA, "complete": False,
                "sessions": sessions + [session]}
    _write_json(manifest_path, manifest)
    from tqdm import tqdm
    bar = tqdm(total=len(runs), initial=len(done), file=sys.stderr, unit="run", desc="dataset",
               disable=not progress, mininterval=0.5, dynamic_ncols=True)
    wall0 = time.perf_counter()
    ex = None
    try:
        ex = make_executor(workers, scheduler, client)
        running = {}
        for r in runs:
            if r["run_id"] not in done:
                task = {"definition": d.to_dict(), "run": r, "params": run_params[r["run_id"]]}
                running[ex.submit(compute_run, task)] = r
        while running:
            for fut in wait_first(set(running)):
                r = running.pop(fut)
                windows, labels = _tables(fut.result(), d.window_samples)
                _write_parquet(labels, out / "labels" / r["part"])
                _write_parquet(windows, out / "windows" / r["part"])
                done.add(r["run_id"])
                bar.update(1)
                if on_run is not None:
                    on_run(r["run_id"])
    finally:
        bar.close()
        if ex is not None:
            ex.shutdown()
        session["wall_s"] = time.perf_counter() - wall0
        session["computed_runs"] = len(done) - session["resumed_runs"]
        manifest["complete"] = len(done) == len(runs)
        _write_json(manifest_path, manifest)
    return manifest


def load_dataset(out: str | Path):
    """(manifest, windows table, labels table) of a dataset directory (pyarrow Tables)."""
    import pyarrow.parquet as pq
    out = Path(out)
    manifest = json.loads((out / "manifest.json").read_text())
    parts = [r["part"] for r in manifest["runs"] if (out / "windows" / r["part"]).exists()]
    if not parts:
        raise DatasetError(f"{out}: no finished runs")
    import pyarrow as pa
    windows = pa.concat_tables([pq.read_table(out / "windows" / p) for p in parts])
    labels = pa.concat_tables([pq.read_table(out / "labels" / p) for p in parts])
    return manifest, windows, labels


__all__ = ["DATASET_FORMAT", "LABEL_SCHEMA", "SCENARIOS", "DatasetDefinition", "DatasetError",
           "build_dataset", "compute_run", "fault_rows", "load_dataset", "part_name", "run_overrides"]
