"""The two ways the kernel runs (core/jit.py): numba's dispatchers and the same functions
interpreted. They must agree to round-off (the compiled kernel may reassociate and fuse
multiply-adds: not bit for bit), "auto" must interpret only short runs, and a short
``simulate`` must not import numba at all (that is what makes it start at once)."""
from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from rotor_rub_sim.core import jit
from rotor_rub_sim.core.kernel import run_segment
from rotor_rub_sim.core.params import default_params, table1_params
from rotor_rub_sim.core.runs import simulate
from rotor_rub_sim.core.simulator import (INTERPRET_MAX_STEPS, Simulator, choose_engine,
                                          steps_per_sample)

ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.parametrize("params, speed", [(table1_params(), 250.0),    # compressor rubs
                                           (default_params(), 550.0)])  # both points
def test_interpreted_kernel_agrees_with_the_compiled_one(params, speed):
    runs = {}
    for engine in ("python", "jit"):
        sim = Simulator(params, speed, engine=engine)
        runs[engine] = (sim.advance(300), sim.z.copy(), sim.stats.copy())
    (bp, zp, sp), (bj, zj, sj) = runs["python"], runs["jit"]
    assert bp.normal.max() > 10.0                       # a run with contact in it
    scale = np.abs(bj.probes).max()
    assert np.abs(bp.probes - bj.probes).max() <= 1e-9 * scale
    assert np.abs(bp.normal - bj.normal).max() <= 1e-9 * bj.normal.max()
    assert np.array_equal(bp.contact, bj.contact)
    assert len(bp.events) == len(bj.events) and np.array_equal(sp[:2], sj[:2])
    assert np.abs(zp - zj).max() <= 1e-9 * np.abs(zj).max()


def test_interpreted_and_compiled_continue_each_other():
    """A state captured under one engine continues under the other (same state layout)."""
    a = Simulator(default_params(), 550.0, engine="python")
    a.advance(150)
    b = Simulator(default_params(), 550.0, engine="jit")
    b.restore_state(a.capture_state())
    ref = Simulator(default_params(), 550.0, engine="jit")
    ref.advance(150)
    np.testing.assert_allclose(b.advance(150).probes, ref.advance(150).probes,
                               rtol=0, atol=1e-9 * 1e-3)


def test_auto_interprets_short_runs_only(monkeypatch):
    monkeypatch.setattr(jit, "_DISPATCHERS", {})         # as in a fresh process
    assert choose_engine("auto", INTERPRET_MAX_STEPS) == "python"
    assert choose_engine("auto", INTERPRET_MAX_STEPS + 1) == "jit"
    assert choose_engine("python", 10 ** 9) == "python"
    assert choose_engine("jit", 1) == "jit"
    monkeypatch.setattr(jit, "_DISPATCHERS", {run_segment: run_segment})
    assert choose_engine("auto", 1) == "jit"              # numba loaded: nothing to save
    with pytest.raises(ValueError, match="engine = 'numba'.*auto"):
        choose_engine("numba", 1)
    with pytest.raises(ValueError, match="engine = 'auto'.*jit, python"):
        Simulator(default_params(), 250.0, engine="auto")


def test_simulate_reports_the_engine_it_used():
    one_rev = 2 * np.pi / 550.0 * 10_000 * steps_per_sample(10_000.0, 1e-4)
    assert one_rev < INTERPRET_MAX_STEPS < 100 * one_rev
    res = simulate(default_params(), 550.0, 0, 1, engine="python")
    assert res.summary()["integrator"]["engine"] == "python" and res.kernel_load_s == 0.0
    res = simulate(default_params(), 550.0, 0, 1, engine="jit")
    assert res.summary()["integrator"]["engine"] == "jit"
    with pytest.raises(ValueError, match="engine"):
        simulate(default_params(), 550.0, 0, 1, engine="fast")


def test_compiled_refuses_a_function_it_does_not_know():
    with pytest.raises(ValueError, match="not an @njit function"):
        jit.compiled(simulate)


PROBE = r"""
import json, sys
from rotor_rub_sim.cli import main
sys.argv = ["rotor-rub-sim", "simulate", "--speed", "550", "--revolutions", "1",
            "--settle", "0", "--json"] + sys.argv[1:]
try:
    main()
except SystemExit:
    pass
print(json.dumps(sorted(m for m in ("numba", "llvmlite", "matplotlib", "dask", "rclpy", "scipy")
                        if m in sys.modules)))
"""


def _probe(*args: str) -> tuple[dict, list]:
    env = {k: v for k, v in os.environ.items() if not k.startswith("NUMBA_")}
    env["PYTHONPATH"] = str(ROOT)
    out = subprocess.run([sys.executable, "-c", PROBE, *args], cwd=ROOT, env=env, check=True,
                         capture_output=True, text=True, timeout=300).stdout.strip().splitlines()
    return json.loads("\n".join(out[:-1])), json.loads(out[-1])


def test_a_one_revolution_simulate_imports_no_numba():
    summary, heavy = _probe()
    assert summary["integrator"]["engine"] == "python"
    assert heavy == []        # no numba, llvmlite, matplotlib, Dask, rclpy or SciPy
    compiled_summary, heavy = _probe("--engine", "jit")
    assert "numba" in heavy and compiled_summary["integrator"]["engine"] == "jit"
    for disc in ("compressor", "turbine"):
        np.testing.assert_allclose(summary["discs"][disc]["poincare_y"],
                                   compiled_summary["discs"][disc]["poincare_y"], rtol=1e-9)
    assert summary["contacts"][1]["peak_force"] == pytest.approx(
        compiled_summary["contacts"][1]["peak_force"], rel=1e-9)


PROBE_MODULE = '''
from rotor_rub_sim.core.jit import njit


@njit
def callee(x):
    return 2.0 * x


def make(g):
    @njit
    def inner(x):
        return g(x) + 1.0          # g: a closure cell holding a recorded function
    return inner


inner = make(callee)


@njit
def caller(x):
    return inner(x) * 3.0 + callee(x)   # module names of recorded functions


def with_an_empty_cell():
    @njit
    def f(x):
        return a_gone(x) + b_callee(x)
    a_gone = None
    b_callee = callee
    del a_gone                     # f's first cell (by name) is empty
    return f


f_empty = with_an_empty_cell()
'''


def test_a_fresh_compilation_finds_compiled_callees(tmp_path, monkeypatch):
    """numba resolves callees from the module's names and the closure cells when it
    compiles (the package's kernel usually loads from the disk cache, so this needs
    functions that are compiled here: no cache)."""
    (tmp_path / "jit_probe_module.py").write_text(PROBE_MODULE)
    monkeypatch.syspath_prepend(str(tmp_path))
    import jit_probe_module as mod
    assert mod.caller(2.0) == 19.0                      # interpreted: (4 + 1) * 3 + 4
    fast = jit.compiled(mod.caller)
    assert fast(2.0) == 19.0 and len(fast.signatures) == 1      # compiled in nopython mode
    assert mod.callee is jit.compiled(mod.callee)       # the module's name now the dispatcher
    assert mod.inner.py_func.__closure__[0].cell_contents is mod.callee   # and the closure cell
    cells = mod.f_empty.py_func.__closure__
    assert cells[1].cell_contents is mod.callee         # swapped past the empty cell
    with pytest.raises(ValueError):
        cells[0].cell_contents
    assert jit.compiled(fast) is fast                    # a dispatcher it made: as it is


def test_compiled_is_a_lookup_once_built(monkeypatch):
    """The simulator asks for the dispatcher at every kernel call: no rebuild there."""
    jit.compiled(run_segment)
    monkeypatch.setattr(jit, "_build", lambda: pytest.fail("rebuilt"))
    assert jit.compiled(run_segment) is jit.compiled(run_segment)


def test_only_the_top_level_kernel_functions_use_the_disk_cache():
    """cache=True functions get numba's (source-keyed) disk cache; the dispatch chain's
    closures must not be disk-cached (a closure's entry is keyed on its cells, and a law
    could load another law's entry: contact/dispatch.py)."""
    from rotor_rub_sim.core.contact import dispatch
    from rotor_rub_sim.core.contact.lankarani_nikravesh import normal_force as law
    assert type(jit.compiled(run_segment)._cache).__name__ == "FunctionCache"
    assert type(jit.compiled(law)._cache).__name__ == "FunctionCache"
    assert type(jit.compiled(dispatch.normal_force)._cache).__name__ == "NullCache"


def test_threads_asking_at_once_get_one_dispatcher(monkeypatch):
    """Sweep threads may ask for the kernel at the same moment: one build, one dispatcher
    per function (a second build would leave names bound to another dispatcher)."""
    import threading
    built = dict(jit._DISPATCHERS)
    monkeypatch.setattr(jit, "_DISPATCHERS", {})
    calls = []
    real = jit._build

    def slow_build():
        calls.append(1)
        threading.Event().wait(0.2)      # both threads are inside compiled() by now
        jit._DISPATCHERS.update(built)   # what the real build made in this process
        if len(jit._DISPATCHERS) < len(jit._OPTIONS):
            real()
    monkeypatch.setattr(jit, "_build", slow_build)
    got = []
    threads = [threading.Thread(target=lambda: got.append(jit.compiled(run_segment)))
               for _ in range(2)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert len(calls) == 1 and got[0] is got[1]


def test_auto_counts_kernel_steps_not_samples(monkeypatch):
    """auto's limit is on kernel steps: samples x steps per sample (max_step 2.5e-5 s at
    10 kHz: 4 steps a sample)."""
    monkeypatch.setattr(jit, "loaded", lambda: False)     # as in a fresh process
    one = simulate(default_params(), 550.0, 0, 1, max_step=2.5e-5)    # 115 x 4 = 460 steps
    assert one.summary()["integrator"]["engine"] == "python"
    two = simulate(default_params(), 550.0, 0, 2, max_step=2.5e-5)    # 229 x 4 = 916 steps
    assert two.summary()["integrator"]["engine"] == "jit"
    assert steps_per_sample(10_000.0, 2.5e-5) == 4 and steps_per_sample(10_000.0, 1e-4) == 1


@pytest.mark.parametrize("rate, max_step, want", [
    (10_000.0, 1e-4, 1), (10_000.0, 2.5e-5, 4), (10_000.0, 3e-5, 4), (10_000.0, 1e-4 / 3, 3),
    (10_000.0, 1e-3, 1), (10_000.0, 1e6, 1), (1.0, 1e12, 1), (48_000.0, 1e-5, 3)])
def test_steps_per_sample_is_the_fewest_whole_steps_within_max_step(rate, max_step, want):
    """The kernel steps of a sample: the fewest n >= 1 with 1 / (rate n) <= max_step (to
    1e-9 of a step, so 1e-4 / 3 is 3, not 4); a max_step far above the sample period (even
    1e9 periods, where the ratio's ceiling would be 0) is one step a sample."""
    n = steps_per_sample(rate, max_step)
    assert n == want and isinstance(n, int)
    assert 1 / (rate * n) <= max_step * (1 + 1e-8)
    assert n == 1 or 1 / (rate * (n - 1)) > max_step
