"""Labelled datasets for machine learning: windows of probe signals over a grid of
scenarios with their ground truth, written to Parquet with a manifest.

A :class:`DatasetDefinition` is a grid (names in :mod:`.dataset_grid`): rotor fault
scenarios (``faults``: none, misalignment parallel / angular, crack Mayes / Gasch,
cross coupling past its stability onset, unbalance step), rub conditions (``rubs``:
which convex points are enabled), transducer setups (``transducers``: ideal, runout,
drift, glitches, dropouts, a failed probe, 45-degree mountings), unbalance scales,
speeds, probe-noise levels and seeds. One **run** per (fault, rub, unbalance scale,
speed) is simulated at constant speed (settle, then ``windows_per_run`` consecutive
windows of ``window_samples`` samples); every (transducer setup, noise level, seed)
reads the same run through :class:`core.transducers.Transducers` (the model the
nodes' FrameBuilder uses), so each run gives ``windows_per_run × len(transducers) ×
len(noise_std) × len(seeds)`` windows. Runs are independent tasks on the sweeps'
executors (in process, process pool, Dask) and each is a pure function of its
parameters and seeds: the dataset does not depend on the worker count or the scheduler.

Files in the output directory:

* ``manifest.json``: format, package version and ``git describe``, the definition,
  the base parameter set, every run with its parameter overrides (model and per
  transducer setup) and its part file, the label schema (:data:`LABEL_SCHEMA`), the
  sessions that wrote it;
* ``windows/part-NNNNN.parquet``: one row per window: ids, fault, rub, transducer
  setup, speed, noise, seed, start time, the 8 probe channels as the probes read them
  (m, fixed-size float64 lists; NaN where a probe is missing), the same 8 true
  displacements ``true_<channel>``, the keyphasor marks inside the window (s from the
  window start), the impact-force channels ``truth_normal_1/2`` (N) and the contact
  flags ``truth_contact_1/2`` (penetration > 0: a contact law clips a pulling force to 0
  while still in contact, so the flag, not the force, says when a rub touches);
* ``labels/part-NNNNN.parquet``: the labels in long form, **one row per (window,
  label)**, the labels being :func:`core.labels.active_faults` at the window's last
  sample (the ground truth the node publishes: rotor faults and transducer effects; a
  fault without a row is absent from the window):
  ``kind``, ``location``, ``onset_time``, ``parameters`` (JSON), ``active`` and
  ``acting_fraction`` (the share of the window at or after the onset), ``severity``
  with ``severity_unit``, and for rubs the window's measured ``contact_fraction``,
  ``peak_normal_N``, ``impacts`` (a rub is ``active`` when it touched).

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
from rotor_rub_sim.core.labels import active_faults
from rotor_rub_sim.core.simulator import DEFAULT_MAX_STEP, DivergenceError
from rotor_rub_sim.core.runs import simulate
from rotor_rub_sim.core.slots import PROBE_CHANNELS
from rotor_rub_sim.core.transducers import ProbeNoise, Transducers
from rotor_rub_sim.studies.dataset_grid import (FAULT_SCENARIOS, RUBS, TRANSDUCER_SETUPS,
                                                check_names, fault_overrides, recorded_span,
                                                rub_overrides, transducer_overrides)
from rotor_rub_sim.studies.checkpoint import canonical_json
from rotor_rub_sim.studies.executors import make_executor, wait_first
from rotor_rub_sim.studies.results import code_version

DATASET_FORMAT = 2
MAX_NOISE_STD = 1e-3      # m, the node's probe_noise_std limit
LABEL_SCHEMA = {
    "window_id": "int64: the window (windows table)",
    "kind": "string: core.labels kinds: unbalance, rub, misalignment, crack, cross_coupling, "
            "unbalance_change, probe_runout, probe_gap_offset, probe_glitches, "
            "probe_dropouts, probe_failure, ...",
    "location": "string: disc, shaft element, station or probe (core.labels)",
    "active": "bool: rub: in contact at least one sample; others: acts in the window",
    "onset_time": "float64: s of simulated time from which the fault acts (0: always)",
    "acting_fraction": "float64: share of the window's samples at or after the onset",
    "parameters": "string: JSON of the label's parameters (core.labels)",
    "severity": "float64 or null: unbalance m*e (kg m); rub: contact fraction; "
                "crack: depth ratio",
    "severity_unit": "string or null: kg m | fraction | 1",
    "contact_fraction": "float64 or null: rub rows, fraction of samples in contact",
    "peak_normal_N": "float64 or null: rub rows, peak normal force in the window (N)",
    "impacts": "int64 or null: rub rows, contact onsets in the window",
}
_LABEL_TYPES = {"window_id": "int64", "kind": "string", "location": "string",
                "active": "bool_", "onset_time": "float64", "acting_fraction": "float64",
                "parameters": "string", "severity": "float64", "severity_unit": "string",
                "contact_fraction": "float64", "peak_normal_N": "float64", "impacts": "int64"}


class DatasetError(RuntimeError):
    """A dataset cannot start or resume (e.g. a manifest of another definition)."""


@dataclass(frozen=True)
class DatasetDefinition:
    """The grid and the windowing (all the dataset depends on, besides the parameters)."""

    speeds: tuple
    faults: tuple = FAULT_SCENARIOS
    rubs: tuple = ("none", "both")
    transducers: tuple = ("ideal",)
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
            try:
                vals = tuple(float(v) for v in getattr(self, key))
            except (TypeError, ValueError):
                raise ParamError(key, getattr(self, key), "numbers") from None
            object.__setattr__(self, key, vals)
            if not vals:
                raise ParamError(key, [], "needs at least one value")
        if any(not (0 < s <= MAX_SPEED) for s in self.speeds):
            raise ParamError("speeds", list(self.speeds), f"speeds in (0, {MAX_SPEED:g}] rad/s")
        if any(not (s >= 0 and math.isfinite(s)) for s in self.unbalance_scales):
            raise ParamError("unbalance_scales", list(self.unbalance_scales), "finite, >= 0")
        if any(not (0 <= s <= MAX_NOISE_STD) for s in self.noise_std):
            raise ParamError("noise_std", list(self.noise_std), f"in [0, {MAX_NOISE_STD:g}] m")
        object.__setattr__(self, "faults", check_names("faults", self.faults, FAULT_SCENARIOS))
        object.__setattr__(self, "rubs", check_names("rubs", self.rubs, tuple(RUBS)))
        object.__setattr__(self, "transducers", check_names("transducers", self.transducers,
                                                            TRANSDUCER_SETUPS))
        object.__setattr__(self, "seeds", tuple(int(s) for s in self.seeds))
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
        """One entry per simulated run: id, fault scenario, rub, unbalance scale, speed."""
        out = []
        for fault in self.faults:
            for rub in self.rubs:
                for scale in self.unbalance_scales:
                    for speed in self.speeds:
                        out.append({"run_id": len(out), "fault": fault, "rub": rub,
                                    "unbalance_scale": scale, "speed": speed})
        return out

    def span(self, speed: float) -> tuple:
        """(first sample index, samples, rate, window samples) a run at ``speed`` records."""
        return recorded_span(self.settle, speed, self.sample_rate, self.window_samples,
                             self.windows_per_run)

    @property
    def windows_per_run_total(self) -> int:
        """Windows one run contributes (all transducer setups, noise levels and seeds)."""
        return self.windows_per_run * len(self.transducers) * len(self.noise_std) * \
            len(self.seeds)

    def to_dict(self) -> dict:
        return {k: list(v) if isinstance(v, tuple) else v for k, v in asdict(self).items()}


def run_overrides(base: Mapping, run: Mapping, definition: DatasetDefinition) -> dict:
    """Parameter overrides of a run: scaled eccentricities, enabled convex points, the
    fault scenario's ``faults`` group."""
    ov = {f"discs.{disc}.eccentricity": base["discs"][disc]["eccentricity"] *
          run["unbalance_scale"] for disc in DISC_NAMES}
    ov.update(rub_overrides(run["rub"]))
    scaled = apply_overrides(base, ov)
    ov.update(fault_overrides(run["fault"], scaled, run["speed"],
                              definition.span(run["speed"])))
    return ov


# ---------------------------------------------------------------------------- one run
def _seed(seed: int, run_id: int) -> int:
    """One integer seed per (noise seed, run): the noise, glitch and dropout draws do not
    depend on worker order."""
    return int(np.random.SeedSequence([int(seed), int(run_id)]).generate_state(1)[0])


def _label_rows(labels: list, t: np.ndarray, rate: float, normal, contact) -> list[dict]:
    """Label rows of one window from core.labels.active_faults at its last sample, with
    the rub measurements of the window (a fault acts on the samples at or after its
    onset: the same half-sample tolerance as core.transducers' failure time)."""
    rows = []
    for f in labels:
        on = f["onset_time"]
        acting = t >= on - 0.5 / rate
        row = {"kind": f["kind"], "location": f["location"],
               "active": bool(acting.any()), "onset_time": on,
               "acting_fraction": float(acting.mean()),
               "parameters": json.dumps(f["parameters"], sort_keys=True)}
        if f["kind"] == "unbalance":
            row.update(severity=f["parameters"]["mass_eccentricity"], severity_unit="kg m")
        elif f["kind"] == "crack":
            row.update(severity=f["parameters"]["depth_ratio"], severity_unit="1")
        elif f["kind"] == "rub":
            j = f["parameters"]["convex_point"]
            c = contact[:, j]
            frac = float(c.mean())
            row.update(active=bool(c.any()), severity=frac, severity_unit="fraction",
                       contact_fraction=frac, peak_normal_N=float(normal[:, j].max()) + 0.0,
                       impacts=int(np.count_nonzero(c[1:] & ~c[:-1]) + int(c[0])))
        rows.append(row)
    return rows


def compute_run(task: Mapping) -> dict:
    """Simulate one run, read it through every transducer setup, cut its windows and
    label rows (module level: picklable).

    Returns {"windows": {column: list}, "labels": {column: list}} (plain Python / numpy
    values, turned into Parquet by the caller)."""
    d = DatasetDefinition(**{k: tuple(v) if isinstance(v, list) else v
                             for k, v in task["definition"].items()})
    run, params = task["run"], task["params"]
    W, K = d.window_samples, d.windows_per_run
    speed = run["speed"]
    first, n, rate, _ = span = d.span(speed)
    revs = n / d.sample_rate * speed / (2 * math.pi)
    try:
        res = simulate(params, speed, d.settle, revs + 1.0, d.sample_rate, max_step=d.max_step)
    except DivergenceError as exc:   # the run named: the grid holds a case the model cannot
        raise DatasetError(f"run {run['run_id']} (fault {run['fault']!r}, rub {run['rub']!r}, "
                           f"unbalance scale {run['unbalance_scale']:g}): {exc}") from None
    b = res.block
    if len(b.t) < n or round(b.t[0] * rate) != first:
        raise DatasetError(f"run {run['run_id']}: recorded {len(b.t)} samples from "
                           f"{b.t[0] if len(b.t) else None} s, expected {n} from {first / rate} s")
    t, true, theta = b.t[:n], b.probes[:n], b.theta[:n]
    normal, contact = b.normal[:n], b.contact[:n]
    win = {k: [] for k in ("window_id", "run_id", "fault", "rub", "transducers",
                           "unbalance_scale", "speed", "noise_std", "seed", "window_index",
                           "t0", "sample_rate")}
    win.update({name: [] for name in PROBE_CHANNELS})
    win.update({f"true_{name}": [] for name in PROBE_CHANNELS})
    win.update({"keyphasor": [], "truth_normal_1": [], "truth_normal_2": [],
                "truth_contact_1": [], "truth_contact_2": []})
    lab = {k: [] for k in LABEL_SCHEMA}
    wid = run["run_id"] * d.windows_per_run_total
    for setup in d.transducers:
        p = apply_overrides(params, transducer_overrides(setup, span))
        for std in d.noise_std:
            for seed in d.seeds:
                # the model FrameBuilder uses, over the whole run at once (its draws are
                # per sample, so this equals reading it block by block)
                probes = Transducers(p["transducers"], rate,
                                     ProbeNoise(std, _seed(seed, run["run_id"])))
                measured = probes.apply(t, theta, true)
                for k in range(K):
                    s = slice(k * W, (k + 1) * W)
                    t0 = float(t[s][0])
                    for key, val in (("window_id", wid), ("run_id", run["run_id"]),
                                     ("fault", run["fault"]), ("rub", run["rub"]),
                                     ("transducers", setup),
                                     ("unbalance_scale", run["unbalance_scale"]),
                                     ("speed", speed), ("noise_std", std), ("seed", seed),
                                     ("window_index", k), ("t0", t0), ("sample_rate", rate)):
                        win[key].append(val)
                    for c, name in enumerate(PROBE_CHANNELS):
                        win[name].append(measured[s, c])
                        win[f"true_{name}"].append(true[s, c])
                    keys = b.keyphasor[(b.keyphasor >= t0) & (b.keyphasor <= float(t[s][-1]))]
                    win["keyphasor"].append(keys - t0)
                    for j in range(2):
                        win[f"truth_normal_{j + 1}"].append(normal[s, j])
                        win[f"truth_contact_{j + 1}"].append(contact[s, j])
                    for row in _label_rows(active_faults(p, float(t[s][-1])), t[s], rate,
                                           normal[s], contact[s]):
                        row["window_id"] = wid
                        for key in LABEL_SCHEMA:
                            lab[key].append(row.get(key))
                    wid += 1
    return {"windows": win, "labels": lab, "simulated_s": float(res.simulated_time_s)}


# ---------------------------------------------------------------------------- files
def _tables(result: dict, window_samples: int):
    import pyarrow as pa
    win = dict(result["windows"])
    arrays, names = [], []
    for key, values in win.items():
        if key in PROBE_CHANNELS or key.startswith(("true_", "truth_")):
            flags = key.startswith("truth_contact")
            flat = np.concatenate(values) if values else np.zeros(0, bool if flags else float)
            sample_list = pa.list_(pa.bool_() if flags else pa.float64(), window_samples)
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
    types = {k: getattr(pa, v)() for k, v in _LABEL_TYPES.items()}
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
        r["overrides"] = run_overrides(base, r, d)
        r["transducer_overrides"] = {name: transducer_overrides(name, d.span(r["speed"]))
                                     for name in d.transducers}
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
                "truth_channels": {**{f"true_{c}": "m, the true displacement probe "
                                      f"{c} reads" for c in PROBE_CHANNELS},
                                   "truth_normal_1": "N, convex point 1 (compressor)",
                                   "truth_normal_2": "N, convex point 2 (turbine)",
                                   "truth_contact_1": "bool, convex point 1 in contact "
                                                      "(penetration > 0; the force is 0 "
                                                      "where the law's damping would pull)",
                                   "truth_contact_2": "bool, convex point 2 in contact"},
                "noise": {"kind": "core.transducers.Transducers (white noise, glitches, "
                                  "dropouts drawn from the seed)",
                          "rng": "SeedSequence([seed, run_id])"},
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


__all__ = ["DATASET_FORMAT", "LABEL_SCHEMA", "DatasetDefinition", "DatasetError",
           "build_dataset", "compute_run", "load_dataset", "part_name", "run_overrides"]
