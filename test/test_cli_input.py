"""Bad command-line values (issue 15 item 3): one line naming the option and exit 2
before any work starts, nothing written; long runs interruptible within a second with a
valid partial bag or no file; unknown keys of a params file named."""
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import yaml

from rotor_rub_sim.bag import bag_info, verify_bag
from rotor_rub_sim.core import runs as S
from rotor_rub_sim.core.params import (ParamError, data_path, default_params, known_paths,
                                       load_params, unknown_keys)

REPO = Path(__file__).resolve().parents[1]
CLI = [sys.executable, "-m", "rotor_rub_sim.cli"]
UNWRITABLE = "/proc/rotor_rub_sim_test"  # not writable even for root


def _cli(*args, timeout=60):
    return subprocess.run([*CLI, *map(str, args)], capture_output=True, text=True,
                          timeout=timeout, cwd=REPO)


@pytest.mark.parametrize("args,option", [
    (["simulate", "--speed", "550", "--params", "/nonexistent/p.yaml"], "--params"),
    (["simulate", "--speed", "550", "--params", "/tmp"], "--params"),
    (["simulate", "--speed", "550", "--revolutions", "inf"], "--revolutions"),
    (["simulate", "--speed", "550", "--revolutions", "1e6"], "--revolutions"),
    (["simulate", "--speed", "550", "--revolutions", "1e9"], "--revolutions"),
    (["simulate", "--speed", "550", "--settle", "nan"], "--settle"),
    (["simulate", "--speed", "550", "--settle", "1e9"], "--settle"),
    (["simulate", "--speed", "550", "--max-step", "0"], "--max-step"),
    (["simulate", "--speed", "550", "--sample-rate", "inf"], "--sample-rate"),
    (["simulate", "--speed", "550", "--elements-per-segment", "0"], "--elements-per-segment"),
    (["simulate", "--speed", "550", "--out", f"{UNWRITABLE}/h.npz"], "--out"),
    (["simulate", "--speed", "550", "--bag", f"{UNWRITABLE}/b"], "--bag"),
    (["sweep", "--speeds", "200:800:1e-9", "--out", "OUT/s.npz"], "--speeds"),
    (["sweep", "--speeds", "200:800:10", "--revolutions", "inf", "--out", "OUT/s.npz"],
     "--revolutions"),
    (["sweep", "--speeds", "200:800:10", "--out", f"{UNWRITABLE}/s.npz"], "--out"),
    (["record-run", "--speed", "550", "--duration", "inf", "--bag", "OUT/b"], "--duration"),
    (["record-run", "--speed", "550", "--duration", "1e9", "--bag", "OUT/b"], "--bag"),
    (["record-run", "--speed", "550", "--bag", f"{UNWRITABLE}/b"], "--bag"),
    (["modes", "--elements-per-segment", "0"], "--elements-per-segment"),
])
def test_bad_value_is_one_line_exit_2_before_work(tmp_path, args, option):
    args = [a.replace("OUT", str(tmp_path)) for a in args]
    t0 = time.monotonic()
    r = _cli(*args)
    lines = r.stderr.strip().splitlines()
    assert r.returncode == 2 and len(lines) == 1 and option in lines[0], r.stderr
    assert "Traceback" not in r.stderr
    assert time.monotonic() - t0 < 30  # refused up front, not after running
    assert list(tmp_path.iterdir()) == []


def test_params_file_quotes_a_short_excerpt_and_names_unknown_keys(tmp_path):
    r = _cli("simulate", "--speed", "550", "--params", "/etc/passwd")
    assert r.returncode == 2 and len(r.stderr) < 300 and "characters)" in r.stderr
    data = yaml.safe_load(data_path("table1.yaml").read_text())
    data["shaft"]["lenght"] = 0.5
    data["discs"]["compressor"]["mas"] = 2.0
    bad = tmp_path / "typo.yaml"
    bad.write_text(yaml.safe_dump(data))
    with pytest.raises(ParamError, match=r"discs\.compressor\.mas, shaft\.lenght"):
        load_params(bad)
    r = _cli("modes", "--params", bad)
    assert r.returncode == 2 and "shaft.lenght" in r.stderr


def test_unknown_keys_patterns():
    p = default_params()
    assert unknown_keys(p, known_paths()) == []
    p["contact"]["convex_points"][1]["x"] = 1
    p["extra"] = {"a": 1}
    assert unknown_keys(p, known_paths()) == ["contact.convex_points.1.x", "extra"]
    assert unknown_keys({"a": [{"b": 1, "c": 2}]}, ["a.*.b"]) == ["a.0.c"]


def test_advance_in_pieces_gives_the_same_samples():
    """simulate() advances in kernel calls of PIECE_SAMPLES (for Ctrl-C and progress):
    bit-identical to one call, events and Poincare points included."""
    p = default_params()
    old = S.PIECE_SAMPLES
    try:
        S.PIECE_SAMPLES = 10**9
        one = S.simulate(p, 550.0, 20, 250)
        S.PIECE_SAMPLES = 7_777
        pieces = S.simulate(p, 550.0, 20, 250)
    finally:
        S.PIECE_SAMPLES = old
    assert len(one.block) > 3 * 7_777
    for name in one.block.__dataclass_fields__:
        np.testing.assert_array_equal(getattr(one.block, name), getattr(pieces.block, name))


def test_advance_reports_progress_between_pieces_and_refuses_a_bad_piece():
    from rotor_rub_sim.core.simulator import Simulator
    sim = Simulator(default_params(), 550.0)
    seen = []
    block = sim.advance(12_000, piece=5_000, progress=lambda d, n: seen.append((d, n)))
    assert seen == [(5_000, 12_000), (10_000, 12_000), (12_000, 12_000)]
    assert len(block) == 12_000 and block.probes.flags.c_contiguous
    with pytest.raises(ValueError, match="piece = 0: must be >= 1"):
        sim.advance(10, piece=0)


@pytest.mark.parametrize("cmd", ["simulate", "record-run"])
def test_ctrl_c_stops_within_a_second(tmp_path, cmd):
    """A long run shows progress and stops within 1 s of SIGINT: simulate leaves no file,
    record-run a complete bag of the blocks written so far."""
    out = tmp_path / "h.npz"
    bag = tmp_path / "bag"
    args = (["simulate", "--speed", "550", "--settle", "1e6", "--out", out] if cmd == "simulate"
            else ["record-run", "--speed", "550", "--settle", "0", "--duration", "3000",
                  "--bag", bag])
    proc = subprocess.Popen([*CLI, *map(str, args)], stderr=subprocess.PIPE, text=True, cwd=REPO)
    try:
        progress = proc.stderr.readline()  # the first progress line (after ~2 s)
        assert "%" in progress and "Ctrl-C" in progress, progress
        t0 = time.monotonic()
        proc.send_signal(signal.SIGINT)
        proc.wait(20)
        assert time.monotonic() - t0 < 1.0
    finally:
        proc.kill()
    assert proc.returncode == 130
    if cmd == "simulate":
        assert list(tmp_path.iterdir()) == []
    else:
        assert all(s.ok for s in verify_bag(bag)) and bag_info(bag).message_count > 0
        info = _cli("bag", "info", bag)  # statistics agree with the chunks: nothing "lost"
        assert info.returncode == 0 and "Integrity:         OK" in info.stdout, info.stdout


def test_a_diverging_simulation_is_one_line_exit_3_and_nothing_written(tmp_path):
    """The default rotor with a 0.4 D crack (Mayes) at 700 rad/s grows without bound
    (parametric instability) until the state is not finite at ~2.6 s: `simulate` says so
    in one line naming the time and the speed and exits 3; no history, bag or JSON is
    written (was: NaN samples written silently)."""
    out, bag = tmp_path / "h.npz", tmp_path / "bag"
    r = _cli("simulate", "--speed", "700", "--set", "faults.crack.enabled=true",
             "--set", "faults.crack.depth_ratio=0.4", "--settle", "100",
             "--revolutions", "300", "--out", out, "--bag", bag, "--json", timeout=300)
    assert r.returncode == 3, r.stderr
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("rotor-rub-sim: error: simulation diverged")
    assert "speed 700 rad/s" in lines[0] and "not finite at t = 2." in lines[0]
    assert r.stdout == "" and not out.exists() and not bag.exists()


def test_a_diverging_record_run_keeps_a_complete_bag_up_to_the_divergence(tmp_path):
    """record-run of the same unstable case: one error line, exit 3, and the bag of the
    blocks before the divergence, closed properly (statistics agree with the chunks),
    every recorded probe sample finite, ending at the last whole block before the time the
    error names (~2.6 s: the growth is chaotic, so its last digits follow the round-off)."""
    from rotor_rub_sim.bag.analysis import load_bag
    bag = tmp_path / "bag"
    r = _cli("record-run", "--speed", "700", "--set", "faults.crack.enabled=true",
             "--set", "faults.crack.depth_ratio=0.4", "--settle", "10", "--duration", "5",
             "--bag", bag, timeout=300)
    assert r.returncode == 3, r.stderr
    assert "rotor-rub-sim: error: simulation diverged" in r.stderr.splitlines()[-1]
    assert all(s.ok for s in verify_bag(bag))
    info = _cli("bag", "info", bag)
    assert info.returncode == 0 and "Integrity:         OK" in info.stdout, info.stdout
    run = load_bag(bag)
    assert len(run.t) > 0 and np.isfinite(run.probes).all()
    t_div = float(re.search(r"not finite at t = ([0-9.]+) s", r.stderr).group(1))
    assert 2.0 < t_div < 3.0
    assert t_div - 0.1 < run.t[-1] <= t_div
