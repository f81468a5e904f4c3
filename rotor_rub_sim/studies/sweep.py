"""Speed and parameter sweeps of the rubbing rotor: bifurcation data, run-up / coast-down.

A sweep is a :class:`SweepDefinition` (speeds, up to two parameter axes, mode,
revolutions) run by :func:`run_sweep` over a base parameter set. Every point
settles, then records ``revolutions`` revolutions and keeps:

- the Poincaré points (y [m], ẏ [m/s] at shaft phase 0) of both discs,
- per convex point: peak and mean normal force [N], contact fraction, impacts,
  mean impact velocity [m/s],
- per disc: the dominant spectral lines of y (order, Hz, µm), the y range and
  the largest orbit radius [m], and the motion class from the project's one
  classifier (:func:`rotor_rub_sim.signals.classify.classify`, label such as
  ``1T``/``QP``/``chaos`` and confidence), with ``scale`` = (δ, Ω δ) of the
  disc's convex point,
- the simulator state after the point (so a point can be continued, e.g. to
  draw its waveform on the same branch).

Modes (``mode``):

``independent``  every point starts fresh (linear steady state, ``settle``
                 revolutions): all points in parallel.
``runup``        along the speed axis the state is carried from one speed to
                 the next (step change of Ω, then ``settle_carry`` revolutions);
                 ascending speeds. ``chunks`` > 1 splits the speed axis into that
                 many contiguous run-ups, each starting fresh.
``coastdown``    the same in descending speed order.
``updown``       a run-up and a coast-down (branch axis of length 2): the two
                 branches of any hysteresis, run in parallel.

Chains (one run-up chunk for one combination of the other parameters) run in
parallel with each other; inside a chain points are sequential. Each point is a
pure function of (parameters, speed, state carried in) and the chains are fixed
by the definition, not by the number of workers, so the numbers do not depend
on the worker count or the scheduler (serial, process pool, Dask).

Results are stored as one ``.npz`` (arrays of shape ``(branch, n_axis1,
n_axis2, n_speeds, ...)`` plus a JSON ``meta`` with the base parameters, the
definition, the code version and timings). While running, every finished point
is appended to ``<out>.partial.jsonl``; a restart with the same definition skips
the points found there and continues each chain from its stored state.

>>> parse_speeds("200:300:50")
[200.0, 250.0, 300.0]
>>> [str(b) for b in speed_bands([200, 210, 220, 230], ["1T", "1T", "2T", "1T"])]
['200–210 rad/s: 1T', '220 rad/s: 2T', '230 rad/s: 1T']
"""
from __future__ import annotations

import concurrent.futures as cf
import hashlib
import json
import math
import multiprocessing
import os
import subprocess
import sys
import time
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path
from typing import Callable, Mapping, Sequence

import numpy as np

from rotor_rub_sim import __version__
from rotor_rub_sim.core.params import DISC_NAMES, ParamError, apply_overrides, parse_value, validate
from rotor_rub_sim.core.simulator import DEFAULT_MAX_STEP, PROBE_CHANNELS, Simulator, simulate
from rotor_rub_sim.signals.classify import ClassifierConfig, classify
from rotor_rub_sim.signals.spectrum import amplitude_spectrum, dominant_lines

MODES = ("independent", "runup", "coastdown", "updown")
SWEEP_FORMAT = 1

# State keys that may hold None (the current speed segment): stored as JSON text per point.
_STATE_TUPLES = ("_seg",)


class SweepError(RuntimeError):
    """A sweep cannot start or resume (e.g. a checkpoint of another definition)."""


# ---------------------------------------------------------------------------- definition
@dataclass(frozen=True)
class Axis:
    """One parameter axis: a name, a readable label per value and its overrides.

    ``Axis.parameter("contact.friction", [0.1, 0.2])`` sets one dotted path;
    ``Axis.cases("study", {"xi=90°": {"unbalance_phase_difference": 1.5708}, ...})``
    a named set of arbitrary override dicts (used by ``reproduce``).
    """

    name: str
    labels: tuple
    overrides: tuple

    @classmethod
    def parameter(cls, path: str, values: Sequence) -> "Axis":
        vals = list(values)
        if not vals:
            raise ParamError(path, vals, "needs at least one value")
        return cls(path, tuple(f"{v:g}" if isinstance(v, float) else str(v) for v in vals),
                   tuple({path: v} for v in vals))

    @classmethod
    def cases(cls, name: str, cases: Mapping[str, Mapping]) -> "Axis":
        if not cases:
            raise ParamError(name, {}, "needs at least one case")
        return cls(name, tuple(cases), tuple(dict(v) for v in cases.values()))

    def __len__(self) -> int:
        return len(self.labels)

    def values(self) -> list:
        """The single parameter's values (one-override axes), else the labels."""
        if all(len(o) == 1 for o in self.overrides) and \
                len({next(iter(o)) for o in self.overrides}) == 1:
            return [next(iter(o.values())) for o in self.overrides]
        return list(self.labels)

    def to_dict(self) -> dict:
        return {"name": self.name, "labels": list(self.labels),
                "overrides": [dict(o) for o in self.overrides]}

    @classmethod
    def from_dict(cls, d: Mapping) -> "Axis":
        return cls(d["name"], tuple(d["labels"]), tuple(dict(o) for o in d["overrides"]))


@dataclass(frozen=True)
class SweepDefinition:
    """What a sweep computes (all that the result depends on, besides the parameters).

    speeds: rad/s, in increasing order. axes: up to two :class:`Axis`.
    mode: one of :data:`MODES`. settle: revolutions before recording at a fresh
    start (independent points, first point of each chain). settle_carry:
    revolutions after a speed step when the state is carried. revolutions:
    recorded revolutions per point. sample_rate: Hz. chunks: contiguous run-up
    (coast-down) chains the speed axis is split into. max_step: integrator step, s.
    elements_per_segment: FE mesh refinement.
    n_lines: dominant spectral lines kept per disc, taken from the last
    ``line_revolutions`` recorded revolutions after FIR decimation by
    ``decimation`` (anti-aliased; the classifier's spectral vote, used only
    for aperiodic points, gets the whole decimated record).
    """

    speeds: tuple
    axes: tuple = ()
    mode: str = "independent"
    settle: float = 300.0
    settle_carry: float = 150.0
    revolutions: float = 300.0
    sample_rate: float = 10_000.0
    chunks: int = 1
    max_step: float = DEFAULT_MAX_STEP
    n_lines: int = 5
    line_revolutions: float = 64.0
    decimation: int = 4
    elements_per_segment: int = 1

    def __post_init__(self):
        sp = np.asarray(self.speeds, float)
        if sp.ndim != 1 or sp.size == 0 or not np.all(np.isfinite(sp)) or np.any(sp <= 0):
            raise ParamError("speeds", list(self.speeds), "one or more finite speeds > 0 rad/s")
        if np.any(np.diff(sp) <= 0):
            raise ParamError("speeds", list(self.speeds), "must be strictly increasing")
        object.__setattr__(self, "speeds", tuple(float(s) for s in sp))
        object.__setattr__(self, "axes", tuple(self.axes))
        for key in ("settle", "settle_carry", "revolutions", "sample_rate", "max_step",
                    "line_revolutions"):
            object.__setattr__(self, key, float(getattr(self, key)))
        for key in ("chunks", "n_lines", "decimation", "elements_per_segment"):
            object.__setattr__(self, key, int(getattr(self, key)))
        if len(self.axes) > 2:
            raise ParamError("axes", len(self.axes), "at most two parameter axes")
        if self.mode not in MODES:
            raise ParamError("mode", self.mode, f"one of {MODES}")
        for key in ("settle", "settle_carry"):
            if not getattr(self, key) >= 0:
                raise ParamError(key, getattr(self, key), "must be >= 0 revolutions")
        if not self.revolutions >= 8:
            raise ParamError("revolutions", self.revolutions, "must be >= 8 (classification)")
        if not self.sample_rate > 0:
            raise ParamError("sample_rate", self.sample_rate, "must be > 0 Hz")
        if not 1 <= int(self.chunks) <= len(sp):
            raise ParamError("chunks", self.chunks, f"1 .. number of speeds ({len(sp)})")
        if self.decimation < 1 or self.n_lines < 0 or self.elements_per_segment < 1:
            raise ParamError("decimation/n_lines/elements_per_segment",
                             (self.decimation, self.n_lines, self.elements_per_segment),
                             ">= 1 / >= 0 / >= 1")

    @property
    def branches(self) -> tuple:
        return {"independent": ("independent",), "runup": ("runup",),
                "coastdown": ("coastdown",), "updown": ("runup", "coastdown")}[self.mode]

    @property
    def shape(self) -> tuple:
        """(branches, n_axis1, n_axis2, n_speeds)."""
        n = [len(a) for a in self.axes] + [1] * (2 - len(self.axes))
        return (len(self.branches), n[0], n[1], len(self.speeds))

    def to_dict(self) -> dict:
        d = asdict(self)
        d["speeds"] = list(self.speeds)
        d["axes"] = [a.to_dict() for a in self.axes]
        return d

    @classmethod
    def from_dict(cls, d: Mapping) -> "SweepDefinition":
        d = dict(d)
        d["axes"] = tuple(Axis.from_dict(a) for a in d.get("axes", ()))
        return cls(**d)


MAX_SPEEDS = 100_000  # speeds per sweep axis (the paper's grid: 601)


def parse_speeds(text: str) -> list[float]:
    """``"200:800:25"`` (start:stop:step, stop included) or ``"250,470,550"``, rad/s."""
    text = text.strip()
    try:
        if ":" in text:
            a, b, step = (float(s) for s in text.split(":"))
            if not step > 0 or b < a:
                raise ValueError
            if not (math.isfinite(a) and math.isfinite(b)):
                raise ValueError
            n = int(math.floor((b - a) / step + 1e-9)) + 1
            if n > MAX_SPEEDS:  # checked before the list is built: 1e-9 steps are 6e11 points
                raise ParamError("--speeds", text, f"gives {n:.3g} speeds, at most {MAX_SPEEDS}")
            return [round(a + k * step, 9) for k in range(n)]
        return [float(s) for s in text.split(",") if s.strip()]
    except ParamError:
        raise
    except ValueError:
        raise ParamError("--speeds", text, "START:STOP:STEP with STEP > 0 or a comma list") \
            from None


def parse_axis(text: str) -> Axis:
    """``"PATH=v1,v2,..."`` -> :class:`Axis` (values read as YAML: numbers, booleans)."""
    path, sep, vals = text.partition("=")
    if not sep or not path.strip() or not vals.strip():
        raise ParamError("--param", text, "PATH=v1,v2,...")
    return Axis.parameter(path.strip(), [parse_value(v) for v in vals.split(",") if v.strip()])


# ---------------------------------------------------------------------------- one point
def capture_state(sim: Simulator) -> dict:
    """The simulator's dynamic state as JSON-able values (see Simulator.capture_state)."""
    return sim.capture_state()


def restore_state(sim: Simulator, state: Mapping) -> None:
    """Put a :func:`capture_state` state into a Simulator of the same model."""
    sim.restore_state(dict(state))


def _new_simulator(task: Mapping) -> Simulator:
    kw = {"max_step": task["max_step"], "elements_per_segment": task["elements_per_segment"]}
    if task["state"] is None:
        return Simulator(task["params"], task["speed"], task["sample_rate"], **kw)
    sim = Simulator(task["params"], task["state"]["speed"], task["sample_rate"], initial="rest",
                    **kw)
    restore_state(sim, task["state"])
    return sim


def _decimate(x: np.ndarray, fs: float, q: int) -> tuple[np.ndarray, float]:
    """FIR anti-aliased decimation by q (x unchanged when too short): (x, new rate)."""
    if q <= 1 or len(x) < 64 * q:
        return x, fs
    from scipy.signal import decimate
    return decimate(x, q, ftype="fir", zero_phase=True), fs / q


def _disc_scales(params: Mapping) -> dict:
    """(δ of the disc's convex point) per disc, or None without one."""
    out = {d: None for d in DISC_NAMES}
    for cp in params["contact"]["convex_points"]:
        if out[cp["disc"]] is None:
            out[cp["disc"]] = cp["clearance"]
    return out


def _analyse_disc(res, disc: str, task: Mapping, scale: float | None) -> dict:
    speed, fs = task["speed"], task["sample_rate"]
    y_pc, yd_pc = res.poincare(disc)
    b = res.block
    y = b.probes[:, PROBE_CHANNELS.index(f"y_{disc}")]
    x = b.probes[:, PROBE_CHANNELS.index(f"x_{disc}")]
    q = int(task["decimation"])
    cfg = ClassifierConfig(scale=None if scale is None else (scale, speed * scale))
    pts = np.column_stack([y_pc, yd_pc])
    c = classify(pts, config=cfg)
    if c.kind != "periodic" and len(pts) >= cfg.min_aperiodic_points:
        # the spectral vote only enters the aperiodic branch: same answer, paid only here
        sig, fs_sig = _decimate(y, fs, q)
        c = classify(pts, signal=sig, sample_rate=fs_sig, speed=speed, config=cfg)
    L = int(task["n_lines"])
    order = np.full(L, np.nan)
    freq = np.full(L, np.nan)
    amp = np.full(L, np.nan)
    n_tail = min(len(y), int(round(task["line_revolutions"] * 2 * np.pi / speed * fs)))
    tail = y[len(y) - n_tail:]
    tail_dec, fs_tail = _decimate(tail, fs, q)
    if L and len(tail_dec) >= 16:
        spec = amplitude_spectrum(tail_dec, fs_tail, speed=speed).in_micrometres()
        for k, ln in enumerate(dominant_lines(spec, n=L)):
            order[k], freq[k], amp[k] = ln.order, ln.frequency_hz, ln.amplitude
    return {"poincare_y": y_pc.tolist(), "poincare_ydot": yd_pc.tolist(),
            "label": c.label, "kind": c.kind, "period": int(c.period or 0),
            "confidence": float(c.confidence),
            "y_min": float(y.min()), "y_max": float(y.max()),
            "radius_max": float(np.sqrt(x * x + y * y).max()),
            "line_order": order.tolist(), "line_frequency_hz": freq.tolist(),
            "line_amplitude_um": amp.tolist()}


def compute_point(task: Mapping) -> dict:
    """Run and analyse one sweep point (module level: picklable for pools / Dask).

    ``task``: params (validated dict), speed (rad/s), state (None = fresh start,
    else a :func:`capture_state` dict carried from the previous point), settle
    (revolutions), revolutions, sample_rate, max_step, n_lines, line_revolutions,
    decimation. Returns ``{"record": {...}, "state": {...}}``, JSON-able.
    """
    t0, c0 = time.perf_counter(), time.thread_time()
    sim = _new_simulator(task)
    res = simulate(task["params"], task["speed"], task["settle"], task["revolutions"],
                   task["sample_rate"], max_step=task["max_step"],
                   elements_per_segment=task["elements_per_segment"], simulator=sim)
    sim_wall = time.perf_counter() - t0
    scales = _disc_scales(task["params"])
    discs = {d: _analyse_disc(res, d, task, scales[d]) for d in DISC_NAMES}
    contacts = res.contact_summary()
    record = {"discs": discs,
              "peak_force": [c["peak_force"] + 0.0 for c in contacts],   # no -0.0
              "mean_force": [c["mean_force"] + 0.0 for c in contacts],
              "contact_fraction": [c["contact_fraction"] for c in contacts],
              "impacts": [c["impacts"] for c in contacts],
              "impact_velocity": [c["mean_impact_velocity"] for c in contacts],
              "fixed_point_failures": int(res.stats[1]),
              "simulated_s": float(res.simulated_time_s),
              "sim_wall_s": sim_wall, "wall_s": time.perf_counter() - t0,
              "cpu_s": time.thread_time() - c0}
    return {"record": record, "state": capture_state(sim)}


# ---------------------------------------------------------------------------- planning
@dataclass
class _Plan:
    definition: SweepDefinition
    params: dict
    case_params: dict            # (i1, i2) -> validated params
    chains: list                 # list of lists of flat indices
    key: str

    def task(self, flat: int, state: dict | None) -> dict:
        d = self.definition
        b, i1, i2, s = np.unravel_index(flat, d.shape)
        return {"params": self.case_params[(int(i1), int(i2))], "speed": d.speeds[s],
                "state": state, "settle": d.settle if state is None else d.settle_carry,
                "revolutions": d.revolutions, "sample_rate": d.sample_rate,
                "max_step": d.max_step, "n_lines": d.n_lines,
                "line_revolutions": d.line_revolutions, "decimation": d.decimation,
                "elements_per_segment": d.elements_per_segment}


def _canonical(obj) -> str:
    return json.dumps(obj, sort_keys=True, separators=(",", ":"))


def plan_sweep(definition: SweepDefinition, params: Mapping) -> _Plan:
    """Apply every axis combination's overrides (ParamError before anything runs)
    and lay out the chains."""
    base = validate(params)
    d = definition
    B, N1, N2, S = d.shape
    a1 = d.axes[0].overrides if len(d.axes) > 0 else ({},)
    a2 = d.axes[1].overrides if len(d.axes) > 1 else ({},)
    case_params = {}
    for i1 in range(N1):
        for i2 in range(N2):
            ov = {**a1[i1], **a2[i2]}
            case_params[(i1, i2)] = apply_overrides(base, ov) if ov else base
    chains = []
    for b, branch in enumerate(d.branches):
        for i1 in range(N1):
            for i2 in range(N2):
                idx = [int(np.ravel_multi_index((b, i1, i2, s), d.shape)) for s in range(S)]
                if branch == "independent":
                    chains += [[i] for i in idx]
                    continue
                for part in np.array_split(np.arange(S), d.chunks):
                    seq = [idx[s] for s in part]
                    chains.append(seq if branch == "runup" else seq[::-1])
    key = hashlib.sha256(_canonical({"definition": d.to_dict(), "params": base,
                                     "version": __version__, "format": SWEEP_FORMAT})
                         .encode()).hexdigest()[:16]
    return _Plan(d, base, case_params, chains, key)


# ---------------------------------------------------------------------------- checkpoint
class Checkpoint:
    """Append-only JSON-lines file of finished points: a header line, then one line
    per point ``{"index", "record", "state"}``. Floats are written with repr, so
    they read back exactly; a torn last line (killed while writing) is ignored."""

    def __init__(self, path: Path):
        self.path = Path(path)
        self._fh = None

    def load(self, key: str) -> dict:
        if not self.path.exists():
            return {}
        done = {}
        with open(self.path) as fh:
            lines = fh.read().split("\n")
        try:
            header = json.loads(lines[0])
        except (json.JSONDecodeError, IndexError):
            return {}
        if header.get("key") != key:
            raise SweepError(f"{self.path} is the checkpoint of another sweep definition "
                             f"(key {header.get('key')} != {key}); delete it or restart")
        self.sessions = header.get("sessions", [])
        for line in lines[1:]:
            try:
                item = json.loads(line)
            except json.JSONDecodeError:
                continue
            if isinstance(item, dict) and item.get("kind") == "session":
                self.sessions.append(item["session"])
            elif isinstance(item, dict) and item.get("kind") == "session_end":
                if self.sessions:
                    self.sessions[-1].update(item["session"])
            elif isinstance(item, dict) and "index" in item:
                done[int(item["index"])] = item
        return done

    def open(self, key: str, session: dict, fresh: bool) -> None:
        self.path.parent.mkdir(parents=True, exist_ok=True)
        if fresh or not self.path.exists():
            with open(self.path, "w") as fh:
                fh.write(_canonical({"key": key, "format": SWEEP_FORMAT}) + "\n")
        self._fh = open(self.path, "a")
        self._fh.write("\n")       # terminate a torn line left by a kill
        self.write({"kind": "session", "session": session})

    def write(self, item: dict) -> None:
        self._fh.write(json.dumps(item, separators=(",", ":")) + "\n")
        self._fh.flush()

    def close(self) -> None:
        if self._fh:
            self._fh.close()
            self._fh = None

    def remove(self) -> None:
        self.close()
        self.path.unlink(missing_ok=True)


def checkpoint_path(out: str | Path) -> Path:
    out = Path(out)
    return out.with_name(out.name + ".partial.jsonl")


# ---------------------------------------------------------------------------- executors
class _SerialExecutor:
    """Runs tasks in this process at submit time (workers=1)."""

    def submit(self, fn, *args):
        fut = cf.Future()
        try:
            fut.set_result(fn(*args))
        except BaseException as exc:   # noqa: BLE001 -- delivered through the future
            fut.set_exception(exc)
        return fut

    def shutdown(self):
        pass


class _PoolExecutor:
    def __init__(self, workers: int):
        methods = multiprocessing.get_all_start_methods()
        ctx = multiprocessing.get_context("fork" if "fork" in methods else "spawn")
        self.pool = cf.ProcessPoolExecutor(max_workers=workers, mp_context=ctx)

    def submit(self, fn, *args):
        return self.pool.submit(fn, *args)

    def shutdown(self):
        self.pool.shutdown(wait=True, cancel_futures=True)


class _DaskExecutor:
    def __init__(self, scheduler=None, client=None):
        from distributed import Client
        self.own = client is None
        self.client = client if client is not None else Client(scheduler)

    def submit(self, fn, *args):
        return self.client.submit(fn, *args, pure=False)

    def shutdown(self):
        if self.own:
            self.client.close()


def _wait_first(futs: set):
    if futs and not isinstance(next(iter(futs)), cf.Future):
        from distributed import wait
        done, _ = wait(list(futs), return_when="FIRST_COMPLETED")
        return set(done)
    done, _ = cf.wait(futs, return_when=cf.FIRST_COMPLETED)
    return done


def _make_executor(workers, scheduler, client):
    if client is not None or scheduler:
        return _DaskExecutor(scheduler, client)
    workers = (os.cpu_count() or 1) if workers is None else int(workers)
    if workers < 1:
        raise ParamError("--workers", workers, "must be >= 1")
    return _SerialExecutor() if workers == 1 else _PoolExecutor(workers)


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


# ---------------------------------------------------------------------------- run
def run_sweep(definition: SweepDefinition, params: Mapping | None = None,
              out: str | Path | None = None, *, workers: int | None = None,
              scheduler: str | None = None, client=None, progress: bool = True,
              restart: bool = False,
              on_point: Callable[[int, dict], None] | None = None) -> "SweepResult":
    """Run a sweep; save it to ``out`` (.npz) if given, resuming from its checkpoint.

    workers: processes (default: all cores; 1 = in this process). scheduler: a
    Dask scheduler address (``tcp://host:port``) or ``client`` a
    ``distributed.Client`` (then ``workers`` is ignored). progress: tqdm bar on
    stderr. restart: discard a checkpoint of the same ``out``. on_point(flat
    index, record): called after each point is checkpointed (a test hook; an
    exception from it stops the sweep, like an interruption).
    """
    from rotor_rub_sim.core.params import default_params
    plan = plan_sweep(definition, params if params is not None else default_params())
    d = definition
    total = int(np.prod(d.shape))
    ckpt = Checkpoint(checkpoint_path(out)) if out else None
    done: dict = {}
    sessions: list = []
    if ckpt is not None and not restart:
        done = ckpt.load(plan.key)
        sessions = list(getattr(ckpt, "sessions", []))
    session = {"code": code_version(), "started": time.strftime("%Y-%m-%dT%H:%M:%S"),
               "resumed_points": len(done)}
    if ckpt is not None:
        ckpt.open(plan.key, session, fresh=restart or not done)
    from tqdm import tqdm
    bar = tqdm(total=total, initial=len(done), file=sys.stderr, unit="pt", desc="sweep",
               disable=not progress, mininterval=0.5, dynamic_ncols=True)
    wall0 = time.perf_counter()
    ex = None
    try:
        ex = _make_executor(workers, scheduler, client)
        running = {}

        def submit_next(chain: list, pos: int):
            while pos < len(chain) and chain[pos] in done:
                pos += 1
            if pos == len(chain):
                return
            state = done[chain[pos - 1]]["state"] if pos > 0 else None
            fut = ex.submit(compute_point, plan.task(chain[pos], state))
            running[fut] = (chain, pos)

        for chain in plan.chains:
            submit_next(chain, 0)
        while running:
            for fut in _wait_first(set(running)):
                chain, pos = running.pop(fut)
                item = {"index": chain[pos], **fut.result()}
                done[chain[pos]] = item
                if ckpt is not None:
                    ckpt.write(item)
                bar.update(1)
                if on_point is not None:
                    on_point(chain[pos], item["record"])
                submit_next(chain, pos + 1)
    finally:
        bar.close()
        if ex is not None:
            ex.shutdown()
        session["wall_s"] = time.perf_counter() - wall0
        session["computed_points"] = len(done) - session["resumed_points"]
        if ckpt is not None:     # also when interrupted, so resumed timings add up
            ckpt.write({"kind": "session_end", "session": {
                "wall_s": session["wall_s"], "computed_points": session["computed_points"]}})
            ckpt.close()
    result = SweepResult.assemble(plan, done, sessions + [session])
    if out:
        result.save(out)
        ckpt.remove()
    return result


# ---------------------------------------------------------------------------- result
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
    def assemble(cls, plan: _Plan, done: Mapping[int, dict], sessions: list) -> "SweepResult":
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
        data["fixed_point_failures"] = np.array([r["fixed_point_failures"] for r in recs],
                                                np.int64)
        for key in states[0]:
            if key in _STATE_TUPLES:    # may hold None: JSON text per point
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
                    pk = self.data["peak_force"][b, i1, i2]
                    case["peak_force_N"] = [
                        {"point": j + 1, "disc": self.meta["points"][j],
                         "max": float(pk[:, j].max()),
                         "at_speed": float(self.speeds[int(np.argmax(pk[:, j]))])}
                        for j in range(pk.shape[1])]
                    cases.append(case)
        return {"definition": self.meta["definition"], "code": self.meta["code"],
                "timing": self.meta["timing"], "shape": list(self.shape), "cases": cases}
