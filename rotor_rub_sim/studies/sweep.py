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

import hashlib
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Callable, Mapping

import numpy as np

from rotor_rub_sim import __version__
from rotor_rub_sim.core.params import ParamError, apply_overrides, validate
from rotor_rub_sim.studies.checkpoint import Checkpoint, canonical_json, checkpoint_path
from rotor_rub_sim.studies.definition import (MODES, SWEEP_FORMAT, Axis, SweepDefinition,
                                              SweepError, parse_axis, parse_speeds)
from rotor_rub_sim.studies.executors import make_executor, wait_first
from rotor_rub_sim.studies.point import capture_state, compute_point, restore_state
from rotor_rub_sim.studies.results import Band, SweepResult, code_version, speed_bands

#: the sweep API, wherever each piece lives (definition, point, checkpoint, executors,
#: results: one concern per module of studies/)
__all__ = ["MODES", "Axis", "Band", "SweepDefinition", "SweepError", "SweepResult",
           "capture_state", "checkpoint_path", "code_version", "compute_point", "parse_axis",
           "parse_speeds", "plan_sweep", "SweepPlan", "restore_state", "run_sweep", "speed_bands"]

# ---------------------------------------------------------------------------- planning
@dataclass
class SweepPlan:
    """A definition laid out: the validated parameters of every case, the chains of
    points (run in order within, in parallel across) and the checkpoint key."""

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


def plan_sweep(definition: SweepDefinition, params: Mapping) -> SweepPlan:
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
    key = hashlib.sha256(canonical_json({"definition": d.to_dict(), "params": base,
                                     "version": __version__, "format": SWEEP_FORMAT})
                         .encode()).hexdigest()[:16]
    return SweepPlan(d, base, case_params, chains, key)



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
    from tqdm import tqdm
    plan = plan_sweep(definition, params if params is not None else default_params())
    ckpt, done, sessions = _resume(plan, out, restart)
    session = {"code": code_version(), "started": time.strftime("%Y-%m-%dT%H:%M:%S"),
               "resumed_points": len(done)}
    if ckpt is not None:
        ckpt.open(plan.key, session, fresh=restart or not done)
    bar = tqdm(total=int(np.prod(definition.shape)), initial=len(done), file=sys.stderr,
               unit="pt", desc="sweep", disable=not progress, mininterval=0.5,
               dynamic_ncols=True)
    wall0 = time.perf_counter()
    ex = None
    try:
        ex = make_executor(workers, scheduler, client)
        _run_chains(plan, ex, done, ckpt, bar, on_point)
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


def _resume(plan: SweepPlan, out, restart: bool) -> tuple:
    """(checkpoint or None, points already done {flat index: item}, earlier sessions)."""
    ckpt = Checkpoint(checkpoint_path(out)) if out else None
    if ckpt is None or restart:
        return ckpt, {}, []
    done = ckpt.load(plan.key)
    return ckpt, done, list(getattr(ckpt, "sessions", []))


def _run_chains(plan: SweepPlan, ex, done: dict, ckpt, bar, on_point) -> None:
    """Every chain's points in order, the chains in parallel on ``ex``: the next point
    of a chain is submitted when its predecessor (whose end state it starts from) is
    done. Each finished point goes into ``done`` and the checkpoint."""
    running = {}

    def submit_next(chain: list, pos: int):
        while pos < len(chain) and chain[pos] in done:
            pos += 1
        if pos == len(chain):
            return
        prev = done[chain[pos - 1]] if pos > 0 else None
        # after a diverged point the chain starts again as an independent point would
        state = None if prev is None or "diverged_at_s" in prev["record"] else prev["state"]
        running[ex.submit(compute_point, plan.task(chain[pos], state))] = (chain, pos)

    for chain in plan.chains:
        submit_next(chain, 0)
    while running:
        for fut in wait_first(set(running)):
            chain, pos = running.pop(fut)
            item = {"index": chain[pos], **fut.result()}
            done[chain[pos]] = item
            if ckpt is not None:
                ckpt.write(item)
            bar.update(1)
            if on_point is not None:
                on_point(chain[pos], item["record"])
            submit_next(chain, pos + 1)
