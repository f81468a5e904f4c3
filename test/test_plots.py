"""Plots and `rotor-rub-sim reproduce --quick`: every figure and report file is made."""
import json

import numpy as np
import pytest

from rotor_rub_sim.signals.spectrum import amplitude_spectrum
from rotor_rub_sim.plots import figures as plots

PNG = b"\x89PNG\r\n\x1a\n"


def is_png(path) -> bool:
    with open(path, "rb") as fh:
        return fh.read(8) == PNG and path.stat().st_size > 2000


def test_primitives_draw_with_units(tmp_path):
    t = np.arange(2000) / 1e4
    x, y = 3e-5 * np.cos(300 * t), 2e-5 * np.sin(300 * t)
    fig = plots.new_figure(10, 6)
    ax = fig.subplots(2, 3).ravel()
    plots.plot_waveform(ax[0], t, y)
    plots.plot_orbit(ax[1], x, y)
    plots.plot_poincare(ax[2], y[::21], 300 * x[::21], min_span=(1e-6, 3e-4))
    spec = amplitude_spectrum(y, 1e4, speed=300.0).in_micrometres()
    plots.plot_spectrum(ax[3], spec, orders=True, max_x=5)
    plots.plot_force(ax[4], t, np.maximum(y, 0) * 1e6)
    plots.plot_bifurcation(ax[5], [200.0, 300.0], np.array([[1e-5, np.nan], [2e-5, -1e-5]]),
                           ["1T", "2T"], clearance=2e-5)
    assert ax[0].get_ylabel() == "y (µm)" and ax[3].get_xlabel().startswith("order")
    assert ax[5].get_xlabel() == "Ω (rad/s)" and ax[2].get_ylabel() == "ẏ (mm/s)"
    assert is_png(plots.save(fig, tmp_path / "p.png"))


def test_label_colors_distinguish_motion_types():
    cols = {plots.label_color(k) for k in ("1T", "2T", "3T", "4T", "QP", "chaos", "unknown")}
    assert len(cols) == 7
    assert plots.label_color("6T") == plots.label_color("7T")


@pytest.fixture(scope="module")
def quick_report(tmp_path_factory):
    from rotor_rub_sim.cli import main
    out = tmp_path_factory.mktemp("repro")
    assert main(["reproduce", "--quick", "--out", str(out), "--no-progress", "--json"]) == 0
    return out


def test_reproduce_quick_makes_every_figure_and_the_report(quick_report):
    out = quick_report
    expected = [f"bifurcation_{k}.png" for k in
                ("table1", "xi90", "xi180", "Rt1", "Rt2", "dt1", "dt2")] + \
               ["response_compressor.png", "response_turbine.png",
                "impact_force_compressor.png", "impact_force_turbine.png", "campbell.png"]
    for name in expected:
        assert is_png(out / name), name
    md = (out / "report.md").read_text()
    for name in expected:
        assert f"]({name})" in md
    s = json.loads((out / "report.json").read_text())
    assert [e["figure"] for e in s["studies"]] == ["Fig. 7", "Fig. 12", "Fig. 13", "Fig. 15",
                                                  "Fig. 16", "Fig. 18", "Fig. 19"]
    for e in s["studies"]:
        b = e["branches"]["runup"]
        assert set(b["bands"]) == {"compressor", "turbine"}
        assert all("rad/s:" in band for band in b["bands"]["compressor"])
        assert len(b["peak_force_N"]) == 2
    assert [p["speed"] for p in s["panels"]] == [250.0, 470.0, 550.0, 650.0, 730.0, 800.0]
    assert s["timing"]["total_s"] > 0 and s["sweep_timing"]["points"] == 7 * 15
    assert len(s["critical_speeds"]) >= 2
    assert (out / "sweep.npz").exists()
