"""The calibration search (issue 19): the CMA-ES resumes bit for bit from its checkpoint, the
Pareto computations agree with hand-made examples, and the claim scoring is the first pass's
(re-scoring its stored candidates, and re-running the calibrated set)."""
import json
import pickle
import subprocess
import sys
from pathlib import Path

import pytest

from rotor_rub_sim.studies.calibration import optimiser, pareto
from rotor_rub_sim.studies.calibration.scoring import claim_scores, claims_met, score, table_from_record
from rotor_rub_sim.studies.calibration.space import KNOB, SEEDS, knobs_of, overrides
from rotor_rub_sim.studies.executors import make_executor

ROOT = Path(__file__).resolve().parents[1]
FIRST_PASS = ROOT / "benchmarks" / "results" / "calibration_search.json"
ITEMS = ("c1_low", "c1_onset", "c1_2T", "c2", "c3", "c4", "c5", "c6", "c7")


def quadratic(x, law):
    """A cheap deterministic stand-in for a sweep: distance from a point of the unit box,
    different for the two laws, split over the claim items."""
    target = 0.3 if law.endswith("printed") else 0.6
    v = float(sum((KNOB[k].to_unit(val) - target) ** 2 for k, val in x.items()))
    pen = {k: v / len(ITEMS) for k in ITEMS}
    pen["runaway"] = 0.0
    return {"x": x, "law": law, "score": v, "penalties": pen, "wall_s": 0.0}


def _candidates(d):
    recs = optimiser.read_candidates(d)
    return {k: {f: v for f, v in r.items() if f != "wall_s"} for k, r in sorted(recs.items())}


def _state(d):
    st = pickle.loads((Path(d) / optimiser.STATE).read_bytes())
    es = st["es"]
    return (st["restart"], st["gen"], st["pending"], st["np_random"][1].tolist(),
            None if es is None else (es.mean.tolist(), float(es.sigma), es.C.tolist(),
                                     int(es.countevals)))


def test_search_resumes_bit_for_bit(tmp_path):
    # restart_evals 24 with popsize 12: cma stops each restart after 3 generations (36), so
    # restarts 0 -> 1 -> 2 happen inside the 80 candidates
    kw = dict(evaluator=quadratic, log=lambda m: None, restart_evals=24, seed=3)
    one = tmp_path / "one"
    s = optimiser.run_search(one, 80, **kw)
    assert s["evaluated_total"] == 80 and s["restart"] == 2
    parts = tmp_path / "parts"
    for budget in (7, 13, 30, 36, 37, 73, 80):   # stops mid-generation and at restarts
        optimiser.run_search(parts, budget, **kw)
        assert len(optimiser.read_candidates(parts)) == budget
    assert _candidates(parts) == _candidates(one)
    assert _state(parts) == _state(one)
    # a kill mid-write: the torn line is skipped and its candidate run again
    with open(parts / optimiser.CANDIDATES, "a") as f:
        f.write('{"id": "r2g0i8", "score": 1')
    # a later resume continues the same sequence
    optimiser.run_search(one, 100, **kw)
    optimiser.run_search(parts, 100, **kw)
    assert _candidates(parts) == _candidates(one)
    # the restarts alternate the laws and start from the first pass's sets B and P
    recs = optimiser.read_candidates(one)
    assert {r["law"] for r in recs.values() if r["restart"] == 0} == {SEEDS[0][1]}
    assert {r["law"] for r in recs.values() if r["restart"] == 1} == {SEEDS[1][1]}


def test_search_numbers_do_not_depend_on_the_executor(tmp_path):
    kw = dict(evaluator=quadratic, log=lambda m: None, restart_evals=24, seed=3)
    optimiser.run_search(tmp_path / "serial", 20, **kw)
    pool = make_executor(2, None, None)
    try:
        optimiser.run_search(tmp_path / "pool", 20, executor=pool, workers=2, **kw)
    finally:
        pool.shutdown()
    assert _candidates(tmp_path / "pool") == _candidates(tmp_path / "serial")
    # Dask (an in-process cluster: the stand-in objective lives in this test module)
    from distributed import Client, LocalCluster
    with LocalCluster(n_workers=1, threads_per_worker=2, processes=False,
                      dashboard_address=":0") as cluster, Client(cluster) as client:
        optimiser.run_search(tmp_path / "dask", 20, executor=make_executor(None, None, client),
                             workers=2, **kw)
    assert _candidates(tmp_path / "dask") == _candidates(tmp_path / "serial")


def test_a_failed_evaluation_is_a_bad_score_not_a_crash(tmp_path):
    def broken(x, law):
        raise RuntimeError("diverged")
    s = optimiser.run_search(tmp_path, 3, evaluator=broken, log=lambda m: None)
    recs = list(optimiser.read_candidates(tmp_path).values())
    assert s["evaluated_total"] == 3
    assert all(r["score"] == optimiser.FAILED_SCORE and "diverged" in r["error"] for r in recs)
    assert not any(pareto.usable(r) for r in recs)


def test_nondominated_hand_made():
    pts = [[0, 2, 1],    # 0: front
           [1, 1, 1],    # 1: front
           [1, 2, 1],    # 2: dominated by 0 and 1
           [0, 2, 1],    # 3: equal to 0, dropped
           [2, 0, 3],    # 4: front
           [2, 1, 3]]    # 5: dominated by 4
    assert pareto.nondominated(pts) == [0, 1, 4]
    assert pareto.nondominated([[1.0]]) == [0]


def _rec(name, met, score=1.0):
    """A record whose penalties meet exactly the claims in ``met``."""
    pen = {k: (0.0 if k[1] in met else 1.0) for k in ITEMS}
    pen["runaway"] = 0.0
    return {"id": name, "law": "lankarani_nikravesh", "score": score, "penalties": pen,
            "x": {}, "critical_speeds": [170.0, 500.0]}


def test_met_front_hand_made():
    recs = [_rec("a", "123", 3.0), _rec("b", "123", 2.0), _rec("c", "12"), _rec("d", "47"),
            _rec("e", "4"), _rec("f", "567"), _rec("g", "")]
    run = dict(_rec("h", "1234567"), penalties={**_rec("h", "1234567")["penalties"],
                                                 "runaway": 3.0})
    assert {c for c, ok in claims_met(recs[0]["penalties"]).items() if ok} == {"1", "2", "3"}
    front = pareto.met_front([r for r in recs + [run] if pareto.usable(r)])
    assert [(f["claims"], f["count"], f["best"]["id"]) for f in front] == [
        (["1", "2", "3"], 2, "b"), (["5", "6", "7"], 1, "f"), (["4", "7"], 1, "d")]
    out = pareto.report(recs + [run])
    assert out["runaway"] == 1 and out["usable"] == 7
    assert out["evidence"]["met"] == {"1": 3, "2": 3, "3": 2, "4": 2, "5": 1, "6": 1, "7": 2}
    assert out["evidence"]["joint"]["1&4"] == 0 and "1&4" in out["evidence"]["never_together"]
    assert out["beats_default"] == [] and out["beats_first_pass"] == []
    # keeping 1-3 and one claim more than the first pass's 1, 2, 3; not more than the
    # default's four; 2347 has four claims but not claim 1
    more = pareto.report(recs + [_rec("i", "1237"), _rec("j", "2347")])
    assert [b["id"] for b in more["beats_first_pass"]] == ["i"] and more["beats_default"] == []
    five = pareto.report(recs + [_rec("k", "12357")])
    assert [b["id"] for b in five["beats_default"]] == ["k"]
    assert [b["id"] for b in pareto.report(recs, default_met=("1", "2", "3"))
            ["beats_default"]] == []


def test_scoring_unchanged_on_the_first_pass_candidates():
    """Re-score the 744 stored candidates from their labels and forces: every claim item is
    what the first pass logged. The stored forces are rounded to 0.1 N, so c2 agrees to that
    rounding, and a c7 or c2 difference is allowed only where the rounding decides it (a
    stored 0.0 that was a small contact, a turbine force at the 0.5 N threshold)."""
    cands = json.loads(FIRST_PASS.read_text())["candidates"]
    assert len(cands) == 744
    c7_speeds = ("470", "550", "650", "730", "800")
    exact = 0
    for r in cands:
        _, pen = score(table_from_record(r))
        for k in ITEMS:
            d = pen[k] - r["penalties"][k]
            if k == "c7" and d != 0:
                assert 0 < d and any(0.0 in r["forces"][s] for s in c7_speeds), (r, pen)
            elif k == "c2" and abs(d) > 0.05:
                assert abs(abs(d) - 1.0) <= 0.05 and abs(r["forces"]["250"][1] - 0.5) <= 0.05
            else:
                assert abs(d) <= (0.05 if k == "c2" else 1e-12), (r["stage"], k, pen, r)
        exact += all(abs(pen[k] - r["penalties"][k]) <= 1e-12 for k in ITEMS if k != "c2")
        assert claim_scores(r["penalties"])["1"] == pytest.approx(
            sum(r["penalties"][k] for k in ("c1_low", "c1_onset", "c1_2T")))
    assert exact >= 700   # the rounding decides only a few


def test_the_calibrated_set_scores_as_in_the_first_pass(monkeypatch):
    """One real evaluation: the first pass's chosen (rounded) set gives the same labels,
    forces, penalties and critical speeds as logged. The log was made with the dense
    propagator, so the evaluation runs on it (the search runs serially in this process);
    the modal propagator equals it to round-off (test_modal.py), which the sweep amplifies
    to ~1e-8 in a penalty. The same holds across CPUs: the log was made on one without
    AVX-512; on an AVX-512 machine numba's code and libm round differently and the 250 rad/s
    force (c2 = |log F/28|) moves by 2e-10 relative, so the penalties are held to 1e-9,
    the labels and the logged forces exactly."""
    import functools
    from rotor_rub_sim.core.simulator import Simulator
    from rotor_rub_sim.studies import point
    monkeypatch.setattr(point, "Simulator", functools.partial(Simulator, modal=False))
    best = json.loads(FIRST_PASS.read_text())["best"]
    rec = optimiser.evaluate_candidate(best["x"], best["law"])
    assert rec["labels"] == best["labels"]
    assert rec["forces"] == best["forces"]
    assert rec["penalties"] == pytest.approx(best["penalties"], abs=1e-9)
    assert rec["critical_speeds"] == best["critical_speeds"]


def _close(a, b, rel):
    """Nested params equal, floats to ``rel``."""
    if isinstance(a, dict):
        return isinstance(b, dict) and a.keys() == b.keys() and all(
            _close(a[k], b[k], rel) for k in a)
    if isinstance(a, list):
        return isinstance(b, list) and len(a) == len(b) and all(
            _close(u, v, rel) for u, v in zip(a, b))
    if isinstance(a, float) and not isinstance(b, bool):
        return b == pytest.approx(a, rel=rel, abs=0.0)
    return a == b


def test_space_round_trip(tmp_path):
    from rotor_rub_sim.core.params import apply_overrides, load_params, table1_params
    data = ROOT / "rotor_rub_sim" / "data"
    # the first pass's set was rounded on its knobs: exact
    p = load_params(data / "calibrated_first_pass.yaml")
    x, law = knobs_of(p)
    assert apply_overrides(table1_params(), overrides(x, law)) == p
    # the default was exported with each value to 6 significant digits (the disc inertias
    # too, which the space scales with the mass): equal to that rounding
    d = load_params(data / "calibrated.yaml")
    xd, lawd = knobs_of(d)
    back = apply_overrides(table1_params(), overrides(xd, lawd))
    assert _close(back, d, 1e-5)
    # a candidate with the later knobs moved writes out (export) and reads back the same
    from rotor_rub_sim.studies.calibration.verify import write_yaml
    q = apply_overrides(table1_params(), overrides(dict(x, Rr=0.45, vreg=3.3e-5), law))
    write_yaml(q, tmp_path / "q.yaml", "a test")
    assert load_params(tmp_path / "q.yaml") == q
    assert q["contact"]["friction_regularisation"] == 3.3e-5
    u = optimiser.knobs_to_unit(x)
    back = optimiser.unit_to_knobs(u)
    assert all(back[k] == pytest.approx(x[k], rel=1e-9) for k in x)


def test_cli_help_has_no_side_effects(tmp_path):
    for args in ([], ["search"], ["pareto"], ["export"], ["verify"]):
        r = subprocess.run([sys.executable, str(ROOT / "scripts" / "calibrate.py"), *args,
                            "--help"], capture_output=True, text=True, cwd=tmp_path)
        assert r.returncode == 0 and "usage" in r.stdout, r.stderr
    assert list(tmp_path.iterdir()) == []


def test_five_claim_sets_name_the_pair_never_met_together():
    """Each of the 21 sets of five claims: the most of it one candidate meets, and the
    smallest subset of it that no candidate meets together."""
    recs = [_rec("a", "1235"), _rec("b", "2467"), _rec("c", "347")]
    out = {tuple(x["claims"]): x for x in pareto.five_claim_sets(recs)}
    assert len(out) == 21
    x = out[("1", "2", "3", "4", "5")]
    assert x["most_met"] == 4 and x["best"] == "a" and x["never_together"] == "1&4"
    y = out[("2", "3", "4", "6", "7")]
    assert y["most_met"] == 4 and y["never_together"] == "3&6"   # 3 and 6: in no record
    # every pair of 1, 2, 3, 5, 7 met together somewhere, but never 1, 2 and 7
    tri = {tuple(x["claims"]): x for x in pareto.five_claim_sets(
        [_rec("a", "1235"), _rec("b", "17"), _rec("c", "27"), _rec("d", "357")])}
    assert tri[("1", "2", "3", "5", "7")]["never_together"] == "1&2&7"
    full = pareto.five_claim_sets(recs + [_rec("z", "1234567")])
    assert all(x["most_met"] == 5 and x["never_together"] is None for x in full)


def test_a_nan_peak_force_is_a_runaway_wherever_it_stands():
    """A diverged speed's NaN peak is scored as the runaway it is (max() would keep or drop
    a NaN by its position; the guard must not depend on that)."""
    base = {float(s): {"c": "1T", "t": "1T", "Fc": 1.0, "Ft": 2.0} for s in range(200, 820, 10)}
    assert score(base)[1]["runaway"] == 0.0
    for s in (200.0, 500.0, 810.0):
        for disc in ("Fc", "Ft"):
            tab = {k: dict(v) for k, v in base.items()}
            tab[s][disc] = float("nan")
            assert score(tab)[1]["runaway"] == 3.0, (s, disc)
    tab = {k: dict(v) for k, v in base.items()}
    tab[500.0]["Fc"] = 5000.0          # the bound itself is not a runaway, just above is
    assert score(tab)[1]["runaway"] == 0.0
    tab[500.0]["Fc"] = 5000.001
    assert score(tab)[1]["runaway"] == 3.0
