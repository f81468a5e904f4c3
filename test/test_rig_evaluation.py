"""A small evaluation on the rig's own faults (rotor_rub_sim.studies.rig_cases): each
class reaches its expected verdict on the tuning rotor, so a regression of a rule, the
transducer checks or the evaluation's ground truth is caught. The full grid:
``scripts/evaluate_diagnosis.py --rig`` (docs/diagnosis_rig_eval.md)."""
from __future__ import annotations

from pathlib import Path

import pytest

from rotor_rub_sim.core.params import apply_overrides, default_params, first_pass_params
from rotor_rub_sim.studies.diagnosis_eval import CONFIGS, check_case, run_case
from rotor_rub_sim.studies.rig_cases import truth_classes, whirl_speed


def _case(fault, config, speed, level=0, probe="y_compressor", noise=0.0):
    spec = {} if fault == "healthy" else {"fault": fault, "level": level, "probe": probe}
    return {"pset": "default", "config": config, "speed": speed, "noise": noise,
            "seed": 7, "rig_faults": spec}


WHIRL = round(whirl_speed(apply_overrides(first_pass_params(), CONFIGS["no rub"])), 1)
#: (case, {disc: expected verdict}): "-" = anything but rub
CASES = [
    (_case("healthy", "no rub", 300), {"compressor": "healthy", "turbine": "healthy"}),
    (_case("healthy", "both", 500, noise=5e-7), {"compressor": "rub", "turbine": "rub"}),
    (_case("stuck", "no rub", 700), {"compressor": "transducer fault", "turbine": "healthy"}),
    (_case("failed probe", "no rub", 500, probe="x_turbine"),
     {"compressor": "healthy", "turbine": "transducer fault"}),
    (_case("dropout", "no rub", 300, level=1),
     {"compressor": "transducer fault", "turbine": "healthy"}),
    (_case("unbalance_step", "no rub", 700, level=1), {"compressor": "unbalance", "turbine": "-"}),
    (_case("misalignment", "no rub", 700, level=1), {"compressor": "misalignment", "turbine": "-"}),
    (_case("cross_coupling", "no rub", WHIRL),
     {"compressor": "-", "turbine": "fluid-induced instability"}),
    (_case("runout", "no rub", 500, level=1), {"compressor": "healthy", "turbine": "healthy"}),
]


@pytest.mark.parametrize("case,expected", CASES, ids=[
    f"{c['rig_faults'].get('fault', 'healthy')}-{c['config']}" for c, _ in CASES])
def test_rig_fault_reaches_its_verdict(case, expected):
    row = run_case(case)
    assert row["in_probe_range"] and row["baseline"] == "captured"
    for disc, verdict in expected.items():
        got = row["verdict_class"][disc]
        if verdict == "-":
            assert got != "rub", (disc, row["live"][disc]["rub_evidence"])
        else:
            assert got == verdict, (disc, got, row["live"][disc]["findings"])


def test_truth_comes_from_the_fault_labels():
    """A probe effect is its disc's transducer fault, runout is not a fault, a rotor
    fault is both discs', rub where the contact flags say."""
    p = default_params()
    tr = apply_overrides(p, {"transducers.probes.x_turbine.failed": True,
                             "transducers.stations.compressor.runout.mechanical": [1e-6]})
    assert truth_classes(tr, 1.0, [True, False], 500.0) == {
        "compressor": "rub", "turbine": "transducer fault"}
    cr = apply_overrides(p, {"faults.crack.enabled": True})
    assert truth_classes(cr, 1.0, [False, True], 500.0) == {
        "compressor": "crack", "turbine": "rub"}
    cc = apply_overrides(p, {"faults.cross_coupling.enabled": True,
                             "faults.cross_coupling.speed_coefficient": 1.0})
    assert truth_classes(cc, 1.0, [False, False], 500.0) == {
        "compressor": "healthy", "turbine": "healthy"}          # below its onset: stable


@pytest.mark.parametrize("age, expect", [(4.99, "transducer fault"), (5.01, "healthy")])
def test_a_random_probe_effect_counts_once_it_produced_an_event(age, expect):
    """Glitches (and dropouts) at Poisson instants: the probe is faulty once one came
    within the probe memory (5 s) before the end of the window; none: it reads true."""
    p = apply_overrides(default_params(), {
        "transducers.probes.y_compressor.glitch_rate": 0.5,
        "transducers.probes.y_compressor.glitch_amplitude": 1e-4})
    t = 10.0
    assert truth_classes(p, t, [False, False], 500.0)["compressor"] == "transducer fault"
    assert truth_classes(p, t, [False, False], 500.0, {}, 5.0)["compressor"] == "healthy"
    got = truth_classes(p, t, [False, False], 500.0, {"y_compressor": [t - age]}, 5.0)
    assert got == {"compressor": expect, "turbine": "healthy"}


def test_rig_fault_fields_are_checked():
    base = {"pset": "default", "config": "both", "speed": 300}
    for spec, word in (({"fault": "gremlin"}, "fault"), ({"fault": "crack", "level": 2}, "level"),
                       ({"fault": "stuck", "probe": "z_nowhere"}, "probe"),
                       ({"contact.friction": 0.2}, "transducers")):
        with pytest.raises(ValueError, match=word):
            check_case({**base, "rig_faults": spec})
    with pytest.raises(ValueError, match="truth"):
        check_case({**base, "rig_faults": {}, "truth": {"compressor": "rub",
                                                        "turbine": "rub"}})


def test_the_package_default_is_a_report_only_rig_rotor_after_the_others():
    """data/calibrated.yaml (the package default, never tuned on) is the last rig rotor,
    report-only, and adding it left every other rotor's cases (and seeds) as they were."""
    from rotor_rub_sim.core.params import default_params
    from rotor_rub_sim.studies.diagnosis_eval import BASES, RIG_ROTORS, ROLES
    from rotor_rub_sim.studies.rig_cases import rig_grid
    from rotor_rub_sim.studies.diagnosis_eval import FRESH_ROTORS
    n_fresh = len(FRESH_ROTORS)
    assert RIG_ROTORS[-1 - n_fresh] == "calibrated" and ROLES["calibrated"] == "report"
    assert BASES["calibrated"] is default_params
    assert [r for r in RIG_ROTORS if ROLES[r] == "tune"] == ["default", "table1"]
    before = rig_grid(RIG_ROTORS[:-1 - n_fresh], False, 120, ROLES)
    assert rig_grid(RIG_ROTORS, False, 120, ROLES)[:len(before)] == before


def test_the_fresh_rotors_come_last_report_only_and_leave_the_others_cases():
    """The rotors drawn blind in round 10 are report-only, after every other rig rotor
    (so the other rotors' cases and seeds are as before), valid parameter sets, and each
    differs from its base (an override the draw made is not lost)."""
    from rotor_rub_sim.core.params import apply_overrides, validate
    from rotor_rub_sim.studies.diagnosis_eval import (BASES, FRESH_ROTORS, PARAMETER_SETS,
                                                      RIG_ROTORS, ROLES)
    from rotor_rub_sim.studies.rig_cases import rig_grid
    assert RIG_ROTORS[-len(FRESH_ROTORS):] == FRESH_ROTORS
    assert all(ROLES[r] == "report" for r in FRESH_ROTORS)
    before = rig_grid(RIG_ROTORS[:-len(FRESH_ROTORS)], True, 120, ROLES)
    after = rig_grid(RIG_ROTORS, True, 120, ROLES)
    assert after[:len(before)] == before
    assert {c["pset"] for c in after[len(before):]} == set(FRESH_ROTORS)
    for rotor in FRESH_ROTORS:
        base, overrides = PARAMETER_SETS[rotor]
        params = validate(apply_overrides(BASES[base](), overrides))
        assert params != BASES[base]()
        assert params["contact"]["friction"] == overrides["contact.friction"]


def test_a_diverging_case_is_an_unscored_row_not_a_crash():
    """The calibrated rotor with the rig's deep crack (0.4 D) at 700 rad/s is unstable: the
    run leaves the finite numbers (core DivergenceError); the evaluation keeps going with
    a row beyond the probe range that says where, and the summary leaves it out."""
    from rotor_rub_sim.studies.diagnosis_report import summarise
    case = {**_case("crack", "no rub", 700, level=1), "pset": "calibrated"}
    row = run_case(case)
    assert not row["in_probe_range"] and row["peak_displacement_m"] == float("inf")
    assert row["status"].startswith("simulation diverged at t = ")
    ok = run_case(CASES[0][0])
    assert summarise([row, ok])["all"]["cases"] == 1


def test_a_part_of_the_grid_or_a_case_file_never_overwrites_the_committed_results():
    """evaluate_diagnosis.py's outputs: the whole grid writes the committed JSON and docs;
    --role and --cases FILE each write their own JSON beside it and no markdown unless
    asked (a --cases run once replaced docs/diagnosis_eval.md); given paths are kept."""
    import argparse
    import importlib.util
    root = Path(__file__).resolve().parents[1]
    spec = importlib.util.spec_from_file_location("evaluate_diagnosis",
                                                  root / "scripts/evaluate_diagnosis.py")
    script = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(script)

    def paths(**kw):
        args = argparse.Namespace(**{"rig": False, "role": None, "cases": None,
                                     "json": None, "markdown": None, **kw})
        j, m = script.output_paths(args)
        return (str(Path(j).relative_to(root)), m and str(Path(m).relative_to(root)))

    assert paths() == ("benchmarks/results/diagnosis_eval.json", "docs/diagnosis_eval.md")
    assert paths(rig=True) == ("benchmarks/results/diagnosis_rig_eval.json",
                               "docs/diagnosis_rig_eval.md")
    assert paths(rig=True, role="tune") == ("benchmarks/results/diagnosis_rig_eval_tune.json",
                                            None)
    assert paths(cases="benchmarks/cases/rig_crack_rub_tune.json") == (
        "benchmarks/results/diagnosis_eval_cases_rig_crack_rub_tune.json", None)
    assert paths(rig=True, role="tune", cases="x/my.json") == (
        "benchmarks/results/diagnosis_rig_eval_tune_cases_my.json", None)
    assert paths(cases="my.json", json=str(root / "a.json"), markdown=str(root / "b.md")) \
        == ("a.json", "b.md")


def test_the_round_11_fresh_rotors_are_the_seeded_draw():
    """fresh 4 - fresh 6 are scripts/draw_fresh_rotors.py's draw from default_rng(20261222)
    (so anyone can redo it), report-only, valid, after the round-10 ones."""
    import importlib.util
    from rotor_rub_sim.core.params import apply_overrides, validate
    from rotor_rub_sim.studies.diagnosis_eval import (BASES, FRESH_ROTORS_ROUND10,
                                                      FRESH_ROTORS_ROUND11, PARAMETER_SETS,
                                                      RIG_ROTORS, ROLES)
    root = Path(__file__).resolve().parents[1]
    spec = importlib.util.spec_from_file_location("draw_fresh_rotors",
                                                  root / "scripts/draw_fresh_rotors.py")
    script = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(script)
    assert [PARAMETER_SETS[r] for r in FRESH_ROTORS_ROUND11] == script.draw(20261222, 3)
    assert RIG_ROTORS[-6:] == FRESH_ROTORS_ROUND10 + FRESH_ROTORS_ROUND11
    for rotor in FRESH_ROTORS_ROUND11:
        base, overrides = PARAMETER_SETS[rotor]
        assert ROLES[rotor] == "report"
        assert validate(apply_overrides(BASES[base](), overrides)) != BASES[base]()
