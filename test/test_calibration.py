"""The calibrated parameter sets load, keep what the paper states, and still show a few of
their headline claims (docs/calibration.md), so a change to the model, the integrator or
the classifier that breaks the calibration is caught: the default (second pass, issue 19:
claims 1, 2, 3 and 5) and the first pass's set (issue 7: claims 1-3; the diagnosis was
tuned on it). < 30 s."""
from pathlib import Path

import numpy as np
import pytest

from rotor_rub_sim.signals.classify import ClassifierConfig, classify
from rotor_rub_sim.studies.sweep import SweepDefinition, run_sweep
from rotor_rub_sim.core.params import load_params
from rotor_rub_sim.core.runs import simulate

DATA = Path(__file__).resolve().parents[1] / "rotor_rub_sim" / "data"
CALIBRATED = DATA / "calibrated.yaml"
FIRST_PASS = DATA / "calibrated_first_pass.yaml"
CLEARANCE = 2.0e-5
#: the short run-up of each set: speed -> (compressor, turbine) label, as the fine
#: verification (scripts/calibrate.py verify) has them
RUNUPS = {
    "default": {380.0: "1T", 420.0: "1T", 440.0: "2T", 460.0: "2T", 470.0: "2T", 480.0: "2T",
                500.0: "2T", 520.0: "2T", 560.0: "1T", 600.0: "1T", 620.0: "1T", 640.0: "1T",
                650.0: "2T"},
    "first pass": {380.0: "1T", 420.0: "1T", 440.0: None, 460.0: "2T", 470.0: "2T",
                   480.0: "2T", 500.0: None, 520.0: "1T"},   # None: not checked
}


@pytest.fixture(scope="module", params=["default", "first pass"])
def params(request):
    return request.param, load_params(CALIBRATED if request.param == "default" else FIRST_PASS)


def _label(res, disc, speed):
    y, yd = res.poincare(disc)
    cfg = ClassifierConfig(scale=(CLEARANCE, speed * CLEARANCE))
    return classify(np.column_stack([y, yd]), config=cfg).label


def test_file_validates_and_keeps_what_the_paper_states(params):
    name, params = params
    text = (CALIBRATED if name == "default" else FIRST_PASS).read_text()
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
    _, params = params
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
    1T at 420 rad/s, both discs 2T at 460-480 rad/s, 1T again after it (520 rad/s for the
    first pass, 560-640 for the default); for the default also claim 5: 2T at 650 rad/s
    after that 1T window."""
    name, params = params
    want = RUNUPS[name]
    speeds = tuple(want)
    d = SweepDefinition(speeds=speeds, mode="runup", settle=200, settle_carry=100,
                        revolutions=100)
    res = run_sweep(d, params, workers=1, progress=False)
    lab = {s: tuple(res.data["label"][0, 0, 0, k]) for k, s in enumerate(speeds)}
    for s, label in want.items():
        if label is not None:
            assert lab[s] == (label, label), (s, lab)
    # claim 7 at 470 rad/s: both discs rub, the turbine disc harder
    k = speeds.index(470.0)
    fc, ft = res.data["peak_force"][0, 0, 0, k]
    assert 0.0 < fc < ft, (fc, ft)
