"""The calibrated parameter set (issue 7) loads, keeps what the paper states, and still
shows a few of its headline claims (docs/calibration.md), so a change to the model,
the integrator or the classifier that breaks the calibration is caught. < 20 s."""
from pathlib import Path

import numpy as np
import pytest

from rotor_rub_sim.signals.classify import ClassifierConfig, classify
from rotor_rub_sim.studies.sweep import SweepDefinition, run_sweep
from rotor_rub_sim.core.params import load_params
from rotor_rub_sim.core.runs import simulate

CALIBRATED = Path(__file__).resolve().parents[1] / "rotor_rub_sim" / "data" / "calibrated.yaml"
CLEARANCE = 2.0e-5


@pytest.fixture(scope="module")
def params():
    return load_params(CALIBRATED)


def _label(res, disc, speed):
    y, yd = res.poincare(disc)
    cfg = ClassifierConfig(scale=(CLEARANCE, speed * CLEARANCE))
    return classify(np.column_stack([y, yd]), config=cfg).label


def test_file_validates_and_keeps_what_the_paper_states(params):
    text = CALIBRATED.read_text()
    assert text.startswith("#") and "scripts/calibrate.py" in text.split("shaft:")[0]
    cps = params["contact"]["convex_points"]
    assert [c["disc"] for c in cps] == ["compressor", "turbine"]
    assert [c["curvature_radius"] for c in cps] == [1.27e-4, 1.27e-4]
    assert [c["clearance"] for c in cps] == [CLEARANCE, CLEARANCE]
    d = params["discs"]
    assert d["compressor"]["eccentricity"] == d["turbine"]["eccentricity"]
    assert params["speed_range"] == [200.0, 800.0]
    assert params["unbalance_phase_difference"] == 0.0
    assert params["contact"]["law"] == "lankarani_nikravesh"


def test_250_rad_s_only_the_compressor_disc_rubs_about_28_N(params):
    """Claim 2: at 250 rad/s only the compressor disc rubs, peak impact force ~28 N (1T)."""
    res = simulate(params, 250.0, settle_revolutions=300, revolutions=100)
    comp, turb = res.contact_summary()
    assert comp["disc"] == "compressor" and turb["disc"] == "turbine"
    assert 22.0 <= comp["peak_force"] <= 34.0, comp
    assert comp["impacts"] >= 90          # once per revolution
    assert turb["peak_force"] <= 0.0 and turb["impacts"] == 0, turb
    assert _label(res, "compressor", 250.0) == "1T"
    assert _label(res, "turbine", 250.0) == "1T"


def test_runup_jumps_from_1T_into_2T_near_450_then_1T_again(params):
    """Claims 1 and 3 on a short run-up (state carried speed to speed, as in the report):
    1T at 420 rad/s, both discs 2T at 460-480 rad/s, 1T again at 520 rad/s."""
    speeds = (380.0, 420.0, 440.0, 460.0, 470.0, 480.0, 500.0, 520.0)
    d = SweepDefinition(speeds=speeds, mode="runup", settle=200, settle_carry=100,
                        revolutions=100)
    res = run_sweep(d, params, workers=1, progress=False)
    lab = {s: tuple(res.data["label"][0, 0, 0, k]) for k, s in enumerate(speeds)}
    assert lab[380.0] == ("1T", "1T") and lab[420.0] == ("1T", "1T"), lab
    for s in (460.0, 470.0, 480.0):
        assert lab[s] == ("2T", "2T"), (s, lab)
    assert lab[520.0] == ("1T", "1T"), lab
    # claim 7 at 470 rad/s: both discs rub, the turbine disc harder
    k = speeds.index(470.0)
    fc, ft = res.data["peak_force"][0, 0, 0, k]
    assert 0.0 < fc < ft, (fc, ft)
