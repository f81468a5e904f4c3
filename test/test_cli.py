"""The `rotor-rub-sim` command-line contract (other tools parse it)."""
import json
import subprocess
import sys

import numpy as np
import pytest

from rotor_rub_sim.cli import main
from rotor_rub_sim.core.params import data_path


def run(capsys, *argv):
    rc = main(list(argv))
    out, err = capsys.readouterr()
    return rc, out, err


def test_modes_json_contract(capsys):
    """modes --json: speeds and per-speed lists of {frequency, whirl, damping_ratio}."""
    rc, out, _ = run(capsys, "modes", "--params", str(data_path("table1.yaml")), "--speeds",
                     "0,250,500", "--json")
    assert rc == 0
    d = json.loads(out)
    assert d["speeds"] == [0.0, 250.0, 500.0]
    assert len(d["modes"]) == 3
    for ms in d["modes"]:
        f = [m["frequency"] for m in ms]
        assert f == sorted(f)
        assert {m["whirl"] for m in ms} <= {"forward", "backward"}
        assert all(set(m) == {"frequency", "whirl", "damping_ratio"} for m in ms)
    assert d["modes"][1][1]["frequency"] == pytest.approx(422.4, rel=5e-3)
    assert d["modes"][1][1]["whirl"] == "forward"


def test_simulate_json_contract_and_history(capsys, tmp_path):
    """simulate --json prints the documented keys; --out writes the time history."""
    out_file = tmp_path / "run.npz"
    rc, out, _ = run(capsys, "simulate", "--speed", "250", "--settle", "20", "--revolutions",
                     "5", "--out", str(out_file), "--json",
                     "--set", "contact.coating.youngs_modulus=1e11")
    assert rc == 0
    d = json.loads(out)
    for key in ("speed", "revolutions", "discs", "contacts", "wall_time_s", "realtime_factor",
                "kernel_load_s"):
        assert key in d
    assert d["kernel_load_s"] >= 0 and d["realtime_factor"] > 0
    assert set(d["discs"]) == {"compressor", "turbine"}
    assert len(d["discs"]["compressor"]["poincare_y"]) == 5
    assert [c["disc"] for c in d["contacts"]] == ["compressor", "turbine"]
    assert d["contacts"][0]["peak_force"] > 0 and 0 < d["contacts"][0]["contact_fraction"] < 1
    h = np.load(out_file)
    assert h["t"].size == h["y_compressor"].size > 0
    assert np.all(np.diff(h["t"]) > 0)


def test_simulate_csv(capsys, tmp_path):
    out_file = tmp_path / "run.csv"
    rc, _, _ = run(capsys, "simulate", "--speed", "300", "--settle", "2", "--revolutions", "2",
                   "--out", str(out_file))
    assert rc == 0
    header = out_file.read_text().splitlines()[0].split(",")
    assert header[:5] == ["t", "theta", "speed", "x_compressor", "y_compressor"]


@pytest.mark.parametrize("override,key", [
    ("contact.restitution=2", "contact.restitution"),
    ("contact.convex_points.0.clearance=-1e-5", "contact.convex_points.0.clearance"),
    ("shaft.inner_radius=0.05", "shaft.inner_radius"),
    ("discs.compressor.mass=-3", "discs.compressor.mass"),
])
def test_bad_parameter_exit_2_one_line_nothing_written(tmp_path, override, key):
    """A bad parameter: exit code 2, one error line naming the key, no output file."""
    out_file = tmp_path / "never.npz"
    proc = subprocess.run([sys.executable, "-m", "rotor_rub_sim.cli", "simulate", "--speed",
                           "250", "--set", override, "--out", str(out_file)],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and key in lines[0]
    assert not out_file.exists()


def test_bad_params_file_missing_key(tmp_path, capsys):
    bad = tmp_path / "bad.yaml"
    bad.write_text("shaft: {youngs_modulus: 2e11}\n")
    rc, _, err = run(capsys, "modes", "--params", str(bad))
    assert rc == 2 and "shaft.density" in err


def test_modes_reports_the_cross_coupling_onset(capsys):
    """modes --set faults.cross_coupling...: the speed where the least damped mode's damping
    crosses zero (core.modal.stability_onset), also in --json."""
    args = ["modes", "--params", str(data_path("table1.yaml")), "--speeds", "500", "--set",
            "faults.cross_coupling.enabled=true", "--set",
            "faults.cross_coupling.station=compressor", "--set",
            "faults.cross_coupling.speed_coefficient=500", "--json"]
    rc, out, _ = run(capsys, *args)
    assert rc == 0 and json.loads(out)["stability_onset"] == pytest.approx(676.90, abs=0.01)
    rc, out, _ = run(capsys, *args[:-1])
    assert "stability onset 676.90 rad/s" in out
