"""Sweeps: worker-count independence, resume, carried state, grids, files.

Reference for "identical": the arrays of ``SweepResult.physics()`` (everything
but wall times) compared bit for bit, NaN == NaN.
"""
import json

import numpy as np
import pytest

from rotor_rub_sim.studies.sweep import (Axis, SweepDefinition, SweepError, SweepResult,
                                          capture_state, checkpoint_path, parse_speeds,
                                          restore_state, run_sweep, speed_bands)
from rotor_rub_sim.core.params import ParamError, default_params
from rotor_rub_sim.core.simulator import Simulator
from rotor_rub_sim.core.runs import simulate

FAST = dict(settle=30, settle_carry=15, revolutions=24, n_lines=3)
RUNUP = SweepDefinition(speeds=(300.0, 450.0, 600.0), mode="runup",
                        axes=(Axis.parameter("contact.friction", [0.1, 0.2]),), **FAST)


def assert_same(a: SweepResult, b: SweepResult):
    pa, pb = a.physics(), b.physics()
    assert pa.keys() == pb.keys()
    for k in pa:
        assert pa[k].shape == pb[k].shape, k
        nan = pa[k].dtype.kind == "f"
        assert np.array_equal(pa[k], pb[k], equal_nan=nan), k


@pytest.fixture(scope="module")
def serial():
    return run_sweep(RUNUP, workers=1, progress=False)


def test_two_workers_same_numbers_as_one(serial):
    assert_same(serial, run_sweep(RUNUP, workers=2, progress=False))


def test_reused_simulator_gives_the_numbers_of_fresh_ones(serial, monkeypatch):
    """A chain's next point restores its state into the simulator of the previous one
    (point._REUSE) instead of building the model again: the same bits as a fresh
    simulator per point."""
    from rotor_rub_sim.studies import point
    made = []
    real = point.Simulator

    def fresh(*a, **kw):
        made.append(1)
        return real(*a, **kw)

    monkeypatch.setattr(point, "Simulator", fresh)
    point._REUSE.entries = []
    run_sweep(RUNUP, workers=1, progress=False)
    assert len(made) == 2            # one per chain (two friction values), not one per point
    made.clear()
    orig = point._new_simulator

    def no_reuse(task):
        point._REUSE.entries = []
        return orig(task)

    monkeypatch.setattr(point, "_new_simulator", no_reuse)
    assert_same(serial, run_sweep(RUNUP, workers=1, progress=False))
    assert len(made) == 6            # every point built its own


def test_dask_local_cluster_same_numbers_as_one(serial):
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(processes=False, n_workers=2, threads_per_worker=1,
                                  dashboard_address=None) as cluster, \
            distributed.Client(cluster) as client:
        assert_same(serial, run_sweep(RUNUP, client=client, progress=False))


def test_resume_after_interruption_equals_uninterrupted(serial, tmp_path):
    out = tmp_path / "s.npz"
    seen = []

    def stop_after_three(index, record):
        seen.append(index)
        if len(seen) == 3:
            raise KeyboardInterrupt("simulated interruption")

    with pytest.raises(KeyboardInterrupt):
        run_sweep(RUNUP, out=out, workers=2, progress=False, on_point=stop_after_three)
    ck = checkpoint_path(out)
    assert ck.exists() and not out.exists()
    with open(ck, "a") as fh:
        fh.write('{"index": 5, "record": {"disc')     # a torn line, as left by a kill
    resumed = []
    res = run_sweep(RUNUP, out=out, workers=2, progress=False,
                    on_point=lambda i, r: resumed.append(i))
    assert len(resumed) == 6 - 3 and not set(resumed) & set(seen)
    assert_same(serial, res)
    assert_same(serial, SweepResult.load(out))
    assert not ck.exists()
    assert res.meta["sessions"][-1]["resumed_points"] == 3
    first = res.meta["sessions"][-2]             # the interrupted session kept its timing
    assert first["computed_points"] == 3 and first["wall_s"] > 0
    assert res.meta["timing"]["computed_points_timed"] == 6


def test_checkpoint_of_another_definition_is_refused(tmp_path):
    out = tmp_path / "s.npz"
    d1 = SweepDefinition(speeds=(300.0,), **FAST)
    with pytest.raises(KeyboardInterrupt):
        run_sweep(d1, out=out, workers=1, progress=False,
                  on_point=lambda i, r: (_ for _ in ()).throw(KeyboardInterrupt()))
    d2 = SweepDefinition(speeds=(310.0,), **FAST)
    with pytest.raises(SweepError, match="another sweep definition"):
        run_sweep(d2, out=out, workers=1, progress=False)
    assert run_sweep(d2, out=out, workers=1, progress=False, restart=True).shape == (1, 1, 1, 1)


def test_runup_first_point_is_an_independent_run_later_ones_carry_state(serial):
    """Run-up: point 0 of a chain = independent run; point k continues point k-1
    (the same as one Simulator carried across the speeds in this process)."""
    indep = run_sweep(SweepDefinition(speeds=RUNUP.speeds, axes=RUNUP.axes, **FAST),
                      workers=1, progress=False)
    for k in serial.physics():
        a, b = serial.data[k][0, :, :, 0], indep.data[k][0, :, :, 0]
        assert np.array_equal(a, b, equal_nan=a.dtype.kind == "f"), k
    later = serial.data["poincare_y"][0, 0, 0, 1:]
    assert not np.array_equal(later, indep.data["poincare_y"][0, 0, 0, 1:], equal_nan=True)
    # manual run-up with one Simulator object
    p = serial.case_params(0, 0)
    sim = Simulator(p, 300.0)
    simulate(p, 300.0, FAST["settle"], FAST["revolutions"], simulator=sim)
    for s, speed in enumerate(RUNUP.speeds[1:], start=1):
        res = simulate(p, speed, FAST["settle_carry"], FAST["revolutions"], simulator=sim)
        y, yd = res.poincare("compressor")
        n = len(y)
        assert np.array_equal(serial.data["poincare_y"][0, 0, 0, s, 0, :n], y)
        assert np.array_equal(serial.data["poincare_ydot"][0, 0, 0, s, 0, :n], yd)
    # the sample counter runs on through the chain
    idx = serial.data["state_sample_index"][0, 0, 0]
    assert np.all(np.diff(idx) > 0)


def test_state_capture_restore_continues_bit_for_bit():
    p = default_params()
    a = Simulator(p, 550.0)
    a.advance(3000, record=False)
    b = Simulator(p, 550.0, initial="rest")
    restore_state(b, json.loads(json.dumps(capture_state(a))))
    ba, bb = a.advance(2000), b.advance(2000)
    assert np.array_equal(ba.probes, bb.probes)
    assert np.array_equal(ba.normal, bb.normal)
    assert np.array_equal(ba.poincare_z, bb.poincare_z)


def test_coastdown_runs_from_the_top_speed():
    res = run_sweep(SweepDefinition(speeds=(400.0, 500.0), mode="coastdown", **FAST),
                    workers=1, progress=False)
    idx = res.data["state_sample_index"][0, 0, 0]
    assert idx[1] < idx[0]            # 500 rad/s ran first
    assert res.branches == ("coastdown",)


def test_two_parameter_grid_shape():
    d = SweepDefinition(speeds=(350.0, 500.0), mode="independent",
                        axes=(Axis.parameter("unbalance_phase_difference", [0.0, 3.14159]),
                              Axis.parameter("contact.convex_points.1.clearance",
                                             [2e-5, 3e-5, 4e-5])), **FAST)
    res = run_sweep(d, workers=2, progress=False)
    assert res.shape == (1, 2, 3, 2)
    assert res.data["label"].shape == (1, 2, 3, 2, 2)
    assert res.data["peak_force"].shape == (1, 2, 3, 2, 2)
    assert res.data["poincare_y"].shape[:5] == (1, 2, 3, 2, 2)
    assert res.data["line_order"].shape == (1, 2, 3, 2, 2, 3)
    assert res.case_params(1, 2)["contact"]["convex_points"][1]["clearance"] == 4e-5
    assert res.case_params(1, 2)["unbalance_phase_difference"] == 3.14159
    assert len(res.summary()["cases"]) == 6


def test_updown_has_two_branches_and_bad_input_is_refused():
    d = SweepDefinition(speeds=(300.0, 400.0), mode="updown", **FAST)
    assert d.shape == (2, 1, 1, 2) and d.branches == ("runup", "coastdown")
    with pytest.raises(ParamError):
        run_sweep(SweepDefinition(speeds=(300.0,), axes=(Axis.parameter("contact.nope", [1]),),
                                  **FAST), workers=1, progress=False)
    with pytest.raises(ParamError):
        SweepDefinition(speeds=(400.0, 300.0))
    with pytest.raises(ParamError):
        parse_speeds("800:200:25")


def test_speed_grammar_and_bands():
    assert parse_speeds("200:800:25")[-1] == 800.0 and len(parse_speeds("200:800:25")) == 25
    assert parse_speeds("250, 470") == [250.0, 470.0]
    bands = speed_bands([200, 210, 220, 230, 240], ["1T", "1T", "2T", "2T", "QP"])
    assert [str(b) for b in bands] == ["200–210 rad/s: 1T", "220–230 rad/s: 2T",
                                       "240 rad/s: QP"]


def test_result_file_holds_definition_params_and_code_version(serial, tmp_path):
    path = serial.save(tmp_path / "r.npz")
    back = SweepResult.load(path)
    assert back.definition == RUNUP
    assert back.meta["params"] == serial.meta["params"]
    assert back.meta["code"]["version"]
    assert_same(serial, back)
    assert back.data["label"].dtype.kind == "U"


def test_resume_after_killing_the_cli(tmp_path):
    """SIGKILL a running `rotor-rub-sim sweep`, run it again: same result as serial."""
    import os
    import signal
    import subprocess
    import sys
    import time
    out = tmp_path / "k.npz"
    args = [sys.executable, "-m", "rotor_rub_sim.cli", "sweep", "--speeds", "300:600:25",
            "--mode", "runup", "--settle", "30", "--settle-carry", "15", "--revolutions", "24",
            "--workers", "1", "--no-progress", "--out", str(out), "--json"]
    proc = subprocess.Popen(args, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    ck = checkpoint_path(out)
    deadline = time.time() + 60
    while time.time() < deadline and proc.poll() is None:
        if ck.exists() and ck.read_text().count('"index"') >= 2:
            break
        time.sleep(0.02)
    if proc.poll() is None:
        os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    assert not out.exists(), "the sweep finished before it could be killed"
    done = subprocess.run(args, capture_output=True, text=True, check=True)
    summary = json.loads(done.stdout)
    assert summary["timing"]["points"] == 13
    d = SweepDefinition(speeds=tuple(parse_speeds("300:600:25")), mode="runup",
                        settle=30, settle_carry=15, revolutions=24)
    assert_same(run_sweep(d, workers=1, progress=False), SweepResult.load(out))
    assert SweepResult.load(out).meta["sessions"][-1]["resumed_points"] >= 2


def test_a_diverging_point_is_labelled_and_the_chain_goes_on_from_a_fresh_start(tmp_path):
    """A 0.4 D crack (Mayes) makes the default rotor unstable at 700 rad/s (its run leaves
    the finite numbers, core DivergenceError) and not at 0.1 D: the sweep labels that point
    'diverged' with NaN numbers and the time it happened, carries no NaN state on (the
    next speed starts as an independent point would, bit for bit), and
    the summary, the saved file and the plots take it."""
    from rotor_rub_sim.cli import main
    from rotor_rub_sim.core.params import apply_overrides
    params = apply_overrides(default_params(), {"faults.crack.enabled": True})
    d = SweepDefinition(speeds=(700.0, 720.0), mode="runup", settle=150, settle_carry=150,
                        revolutions=300, n_lines=3,
                        axes=(Axis.parameter("faults.crack.depth_ratio", [0.1, 0.4]),))
    res = run_sweep(d, params, workers=1, progress=False)
    lab, at = res.data["label"][0, :, 0], res.data["diverged_at_s"][0, :, 0]
    assert (lab[0] != "diverged").all() and np.isnan(at[0]).all()
    assert (lab[1, 0] == "diverged").all() and 2.0 < at[1, 0] < 4.0
    assert np.isnan(res.data["peak_force"][0, 1, 0, 0]).all()
    assert res.data["n_poincare"][0, 1, 0, 0].tolist() == [0, 0]
    # the next point: what an independent start at 720 rad/s with that crack gives
    indep = run_sweep(SweepDefinition(speeds=(720.0,), mode="independent", settle=150,
                                      settle_carry=150, revolutions=300, n_lines=3,
                                      axes=(Axis.parameter("faults.crack.depth_ratio", [0.4]),)),
                      params, workers=1, progress=False)
    assert res.data["label"][0, 1, 0, 1].tolist() == indep.data["label"][0, 0, 0, 0].tolist()
    assert np.array_equal(res.data["poincare_y"][0, 1, 0, 1], indep.data["poincare_y"][0, 0, 0, 0],
                          equal_nan=True)
    assert np.isfinite(res.data["peak_force"][0, 1, 0, 1]).all()
    case = res.summary()["cases"][1]
    assert case["diverged_at_speeds"] == [700.0]
    assert res.summary()["cases"][0]["diverged_at_speeds"] == []
    back = SweepResult.load(res.save(tmp_path / "r.npz"))
    assert (back.data["label"][0, 1, 0, 0] == "diverged").all()
    # the CLI's figures (bifurcation, Bode, polar, centreline, full cascade) with NaN rows
    assert main(["sweep", "--speeds", "700,720", "--mode", "runup", "--settle", "150",
                 "--revolutions", "300", "--set", "faults.crack.enabled=true", "--set",
                 "faults.crack.depth_ratio=0.4", "--out", str(tmp_path / "c.npz"), "--plot",
                 str(tmp_path / "png"), "--workers", "1", "--no-progress"]) == 0
    assert len(list((tmp_path / "png").glob("*.png"))) == 5
