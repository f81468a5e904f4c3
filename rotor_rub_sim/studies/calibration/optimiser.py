"""A resumable CMA-ES search with IPOP restarts over the calibration box (``cma``).

The knobs of :data:`~rotor_rub_sim.studies.calibration.space.SPACE` are searched in the unit
box ([0, 1] per knob, log-scaled where the range spans decades); CMA-ES minimises the total
claim penalty (:func:`~rotor_rub_sim.studies.calibration.scoring.score`). The contact law is
categorical, so each restart searches one law and the restarts alternate between the two;
restart 0 starts at the first pass's calibrated set (penetration law, σ₀ = 0.03), restart 1
at its set P (Eq. 1 as printed), later ones at seeded random points (σ₀ = 0.3). The
population doubles every second restart (IPOP: one doubling per law), and a restart ends on
CMA's own termination or after its evaluation budget.

State lives in one directory:

``candidates.jsonl``  append-only, one line per evaluated candidate (id ``r<restart>g<gen>
                      i<index>``, unit vector, knobs, law, total score, per-item penalties,
                      per-claim scores, claims met, labels, forces, critical speeds, wall time);
``state.pkl``         the optimiser: the pickled ``CMAEvolutionStrategy``, the population
                      asked but not yet told, numpy's global random state (cma samples from
                      it), restart / generation counters; written atomically after every
                      ask and every tell.

A stopped run (budget, time limit, kill) resumes where it stopped: the candidates of the
pending generation found in ``candidates.jsonl`` are not run again, the others are, and
the next ``tell`` sees the same numbers. Evaluations run on the sweeps' executors (this
process, a process pool, or a Dask cluster); the numbers do not depend on which.
"""
from __future__ import annotations

import json
import math
import os
import pickle
import sys
import time
from pathlib import Path
from typing import Callable

import numpy as np

from rotor_rub_sim.studies.calibration.space import CALIBRATED_SET, KNOB, LAWS, SEEDS, SPACE

STATE_FORMAT = 1
#: the score given to a candidate whose run failed (worse than any real one, ~25 at most)
FAILED_SCORE = 100.0
CANDIDATES = "candidates.jsonl"
STATE = "state.pkl"


def unit_to_knobs(u) -> dict:
    return {k.name: k.from_unit(float(v)) for k, v in zip(SPACE, u)}


def knobs_to_unit(x: dict) -> list:
    from rotor_rub_sim.studies.calibration.space import FIRST_PASS_DEFAULTS
    x = {**FIRST_PASS_DEFAULTS, **x}
    return [min(max(KNOB[k.name].to_unit(x[k.name]), 0.0), 1.0) for k in SPACE]


def evaluate_candidate(x: dict, law: str) -> dict:
    """Score one candidate on the search grid (runs in a worker; table1.yaml is the base)."""
    from rotor_rub_sim.core.params import table1_params
    from rotor_rub_sim.studies.calibration.scoring import evaluate
    return evaluate(x, law, table1_params())


def _run_one(evaluator: Callable, x: dict, law: str) -> dict:
    """An evaluation that cannot take the search down: a failure is a scored record."""
    t0 = time.perf_counter()
    try:
        return evaluator(x, law)
    except Exception as exc:   # noqa: BLE001 -- a bad corner of the box is a bad score
        return {"x": x, "law": law, "score": FAILED_SCORE, "penalties": {},
                "error": f"{type(exc).__name__}: {exc}", "wall_s": time.perf_counter() - t0}


def read_candidates(state_dir: Path) -> dict:
    """id -> record of every evaluated candidate (a torn last line is ignored)."""
    path = Path(state_dir) / CANDIDATES
    out = {}
    if path.exists():
        for line in path.read_text().splitlines():
            try:
                rec = json.loads(line)
            except json.JSONDecodeError:
                continue
            out[rec["id"]] = rec
    return out


def _append(path: Path, rec: dict) -> None:
    with open(path, "a") as f:
        f.write(json.dumps(rec, ensure_ascii=False, sort_keys=True) + "\n")
        f.flush()
        os.fsync(f.fileno())


def _end_torn_line(path: Path) -> None:
    """A kill mid-write leaves a line without its newline: end it, so the next record starts
    on its own line (the torn one is skipped by :func:`read_candidates`; re-run on resume)."""
    if path.exists() and path.stat().st_size:
        with open(path, "rb+") as f:
            f.seek(-1, os.SEEK_END)
            if f.read(1) != b"\n":
                f.write(b"\n")


def _save(state_dir: Path, st: dict) -> None:
    tmp = Path(state_dir) / (STATE + ".tmp")
    tmp.write_bytes(pickle.dumps(st, protocol=4))
    os.replace(tmp, Path(state_dir) / STATE)


def load_state(state_dir: Path) -> dict | None:
    path = Path(state_dir) / STATE
    if not path.exists():
        return None
    st = pickle.loads(path.read_bytes())
    if st.get("format") != STATE_FORMAT:
        raise ValueError(f"{path}: state format {st.get('format')} (this code reads "
                         f"{STATE_FORMAT})")
    return st


def new_state(seed: int, popsize0: int | None = None, restart_evals: int = 300) -> dict:
    n = len(SPACE)
    return {"format": STATE_FORMAT, "seed": int(seed), "restart": 0,
            "popsize0": int(popsize0 or 4 + int(3 * math.log(n))),
            "restart_evals": int(restart_evals), "es": None, "law": None, "gen": 0,
            "pending": None, "np_random": None, "restarts": []}


def _start_restart(st: dict) -> None:
    import cma
    r = st["restart"]
    law = LAWS[r % 2]
    if r < 2:
        # the calibrated set (penetration law), P (printed law)
        x0 = knobs_to_unit((CALIBRATED_SET, SEEDS[1])[r][0])
        sigma0 = 0.03   # the first pass found these basins narrow (B: ±20 % of one knob
        #                 often loses a claim)
    else:
        x0 = list(np.random.default_rng([st["seed"], r]).uniform(0.1, 0.9, len(SPACE)))
        sigma0 = 0.3
    popsize = st["popsize0"] * 2 ** (r // 2)
    opts = {"bounds": [0.0, 1.0], "popsize": popsize, "seed": 1 + 1000 * st["seed"] + r,
            "maxfevals": st["restart_evals"] * 2 ** (r // 2), "tolflatfitness": 5,
            "verbose": -9, "verb_log": 0, "verb_disp": 0, "verb_filenameprefix": os.devnull}
    es = cma.CMAEvolutionStrategy(x0, sigma0, opts)   # seeds numpy's global generator
    st.update(es=es, law=law, gen=0, pending=None, np_random=np.random.get_state())


def _ask(st: dict) -> None:
    np.random.set_state(st["np_random"])
    st["pending"] = [list(map(float, x)) for x in st["es"].ask()]
    st["np_random"] = np.random.get_state()


def _tell(st: dict, fitness: list) -> None:
    np.random.set_state(st["np_random"])
    es = st["es"]
    es.tell([np.array(x) for x in st["pending"]], fitness)
    st["np_random"] = np.random.get_state()
    st["pending"] = None
    st["gen"] += 1
    if es.stop():
        st["restarts"].append({"restart": st["restart"], "law": st["law"],
                               "popsize": int(es.popsize), "evaluations": int(es.countevals),
                               "best": float(es.result.fbest), "stop": dict(es.stop())})
        st["restart"] += 1
        st["es"] = None


def _cid(st: dict, i: int) -> str:
    return f"r{st['restart']}g{st['gen']}i{i}"


def run_search(state_dir, budget: int, *, executor=None, workers: int = 1,
               seed: int = 7, stop_after: float | None = None,
               evaluator: Callable = evaluate_candidate, log: Callable | None = None,
               restart_evals: int = 300) -> dict:
    """Run (or resume) the search in ``state_dir`` until ``budget`` candidates in all have
    been evaluated or ``stop_after`` seconds have passed; returns a summary.

    executor: one of :mod:`rotor_rub_sim.studies.executors` (default: this process);
    ``workers`` is how many candidates are in flight at once on it. seed and
    restart_evals only count for a fresh directory (a resumed one keeps its own).
    """
    from rotor_rub_sim.studies.executors import make_executor, wait_first
    state_dir = Path(state_dir)
    state_dir.mkdir(parents=True, exist_ok=True)
    log = log or (lambda msg: print(msg, file=sys.stderr, flush=True))
    own = executor is None
    executor = make_executor(1, None, None) if own else executor
    st = load_state(state_dir) or new_state(seed, restart_evals=restart_evals)
    done = read_candidates(state_dir)
    _end_torn_line(state_dir / CANDIDATES)
    t0 = time.perf_counter()
    ran = 0
    try:
        while len(done) < budget:
            if st["es"] is None:
                _start_restart(st)
                log(f"restart {st['restart']}: law {st['law']}, popsize {st['es'].popsize}")
            if st["pending"] is None:
                _ask(st)
                _save(state_dir, st)
            todo = [i for i in range(len(st["pending"])) if _cid(st, i) not in done]
            running: dict = {}
            stopped = False
            while todo or running:
                out_of_time = stop_after is not None and time.perf_counter() - t0 >= stop_after
                while (todo and len(running) < max(1, workers) and not out_of_time
                       and len(done) + len(running) < budget):
                    i = todo.pop(0)
                    x = unit_to_knobs(st["pending"][i])
                    running[executor.submit(_run_one, evaluator, x, st["law"])] = i
                if not running:
                    stopped = bool(todo)
                    break
                for fut in wait_first(set(running)):
                    i = running.pop(fut)
                    rec = _record(st, i, fut.result())
                    _append(state_dir / CANDIDATES, rec)
                    done[rec["id"]] = rec
                    ran += 1
                    log(f"{rec['id']}: score {rec['score']:.2f}  claims met "
                        f"{''.join(rec.get('met', [])) or '-'}  ({rec.get('wall_s', 0):.1f} s; "
                        f"{len(done)} in all)")
            if stopped:
                break
            _tell(st, [done[_cid(st, i)]["score"] for i in range(len(st["pending"]))])
            _save(state_dir, st)
    finally:
        if own:
            executor.shutdown()
    return {"evaluated_now": ran, "evaluated_total": len(done), "wall_s": time.perf_counter() - t0,
            "restart": st["restart"], "generation": st["gen"], "restarts": st["restarts"]}


def _record(st: dict, i: int, res: dict) -> dict:
    from rotor_rub_sim.studies.calibration.scoring import claim_scores, claims_met
    rec = dict(res)
    rec.update(id=_cid(st, i), restart=st["restart"], gen=st["gen"], index=i, law=st["law"],
               u=st["pending"][i], x=unit_to_knobs(st["pending"][i]))
    pen = rec.get("penalties") or {}
    if not rec.get("error") and pen:
        rec["claims"] = claim_scores(pen)
        rec["met"] = [c for c, ok in claims_met(pen).items() if ok and not pen.get("runaway")]
    return rec
