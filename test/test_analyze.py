"""Offline bag analysis (``rotor-rub-sim analyze``): PNGs + JSON without rclpy, motion
type equal to the one classifier on the core's own data, run-up cascade, and the
time histories a bag gives back."""

import json
import subprocess
import sys

import numpy as np
import pytest

from recording_support import REFERENCE, ros_env, simulated_blocks

from rotor_rub_sim.bag.analysis import (classifier_config, classify_points,  # noqa: E402
                                                 load_bag, summary_dict)
from rotor_rub_sim.core.simulator import Simulator, concat_blocks  # noqa: E402
from rotor_rub_sim.bag.info import bag_info  # noqa: E402
from rotor_rub_sim.bag.direct import write_run_bag  # noqa: E402

FS = 10_000.0
STEADY = ["steady_250", "steady_470", "steady_550", "steady_650", "steady_730"]

_RUN_CLI = """
import sys
from rotor_rub_sim.cli import main
rc = main(sys.argv[1:])
assert "rclpy" not in sys.modules, "analyze imported rclpy"
sys.exit(rc)
"""


def test_analyze_cli_writes_figures_and_summary_without_rclpy(tmp_path):
    """PNG figures and summary.json; message counts = the bag's MCAP summary; no rclpy."""
    bag = REFERENCE / "steady_550"
    r = subprocess.run([sys.executable, "-c", _RUN_CLI, "analyze", str(bag), "--out",
                        str(tmp_path)], capture_output=True, text=True, timeout=120, env=ros_env())
    assert r.returncode == 0, r.stderr
    for name in ("orbit", "poincare", "spectrum", "forces"):
        png = tmp_path / f"{name}.png"
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and png.stat().st_size > 10_000
    summary = json.loads((tmp_path / "summary.json").read_text())
    info = bag_info(bag)
    assert summary["message_counts"] == info.topic_counts
    assert summary["message_count"] == info.message_count
    assert summary["speed"]["steady"] and summary["speed"]["mean"] == pytest.approx(550, rel=1e-6)
    for disc in ("compressor", "turbine"):
        d = summary["discs"][disc]
        assert d["motion"]["label"] and d["poincare_points"] >= 80
        assert d["one_x"]["amplitude_y_um"] > 0
    c1, c2 = summary["contacts"]
    # at 550 rad/s the default's compressor disc stays on its convex point (in contact all
    # the time, no new impact); the turbine disc hits once a revolution
    assert c1["disc"] == "compressor" and c1["peak_normal_N"] > 0 and 0 < c1["contact_fraction"] <= 1
    assert c2["disc"] == "turbine" and c2["impacts"] > 0 and 0 < c2["contact_fraction"] < 1
    assert summary["figures"] == ["orbit.png", "poincare.png", "spectrum.png", "forces.png"]


def _core_run(bag):
    """The bag's trajectory re-run in the core from its stored params / settle / speed."""
    run = load_bag(bag)
    cd = run.custom_data
    speed = json.loads(cd["rotor_rub_sim.speed_profile"])["start"]
    sim = Simulator(run.params, speed, FS)
    sim.advance(int(cd["rotor_rub_sim.settle_samples"]), record=False)
    blk = concat_blocks([sim.advance(100) for _ in range(len(run) // 100)])
    return run, sim, blk, speed


@pytest.mark.parametrize("name", STEADY)
def test_motion_type_matches_classifier_on_core_data(name):
    """The JSON motion type per disc = classify() on the core's exact Poincaré section
    (state at shaft angle 0) of the same run, with the same settings."""
    bag = REFERENCE / name
    summary, _ = summary_dict(bag)
    run, sim, blk, speed = _core_run(bag)
    assert np.allclose(blk.t, run.t)  # the same samples
    n = sim.model.ndof
    for disc in ("compressor", "turbine"):
        _, iy = sim.model.disc_dofs(disc)
        pts = np.column_stack([blk.poincare_z[:, iy], blk.poincare_z[:, n + iy]])
        y = blk.probes[:, 1 if disc == "compressor" else 7]
        core = classify_points(pts, y, FS, speed, classifier_config(run.clearance(disc), speed))
        got = summary["discs"][disc]["motion"]
        assert (got["kind"], got["label"]) == (core.kind, core.label), disc


def test_runup_cascade_and_windows(tmp_path):
    """Over the run-up: not steady, per-window speeds increase 200 -> 800 rad/s, 1X grows
    towards the criticals, and cascade.png is written."""
    from rotor_rub_sim.plots.bag_figures import write_figures
    summary, run = summary_dict(REFERENCE / "runup_200_800")
    assert not summary["speed"]["steady"]
    assert summary["speed"]["min"] == pytest.approx(204, abs=1)  # end of the first block
    assert summary["speed"]["max"] == pytest.approx(800, abs=1)
    speeds = [w["speed"] for w in summary["windows"]]
    assert np.all(np.diff(speeds) > 0) and len(speeds) >= 6
    files = write_figures(run, tmp_path, summary)
    cascade = tmp_path / "cascade.png"
    assert cascade in files and cascade.stat().st_size > 10_000


def test_load_bag_gives_back_the_blocks(tmp_path):
    """load_bag of a direct recording returns the blocks' samples, forces, contact flags
    and keyphasor marks exactly."""
    blocks, disc_z = simulated_blocks(650.0, n_blocks=30, settle_blocks=20)
    write_run_bag(blocks, tmp_path / "b", sample_rate=FS, disc_z=disc_z)
    run = load_bag(tmp_path / "b")
    ref = concat_blocks(blocks)
    np.testing.assert_array_equal(run.t, np.rint(ref.t * FS) / FS)
    np.testing.assert_array_equal(run.probes, ref.probes)
    np.testing.assert_array_equal(run.normal, ref.normal)
    np.testing.assert_array_equal(run.friction, ref.friction)
    np.testing.assert_array_equal(run.contact, ref.contact)
    np.testing.assert_allclose(run.keyphasor, ref.keyphasor, atol=1e-9)
    assert run.sample_rate == pytest.approx(FS) and run.gaps == []


def _walk_layout(node):
    """Every message path string of a Foxglove layout config."""
    if isinstance(node, dict):
        for key, value in node.items():
            if key in ("value", "topicPath", "topicToRender") and isinstance(value, str):
                yield value
            else:
                yield from _walk_layout(value)
    elif isinstance(node, list):
        for item in node:
            yield from _walk_layout(item)


def test_foxglove_layout_paths_name_contract_fields():
    """msg_configs/foxglove_layout.json: every panel in the mosaic is configured, and every
    message path is a contract topic plus fields that exist in its message type."""
    import re

    from rotor_rub_sim.wire.contract import load_contract
    from rotor_rub_sim.wire.messages import typestore
    doc = json.loads((REFERENCE.parents[1] / "msg_configs" / "foxglove_layout.json").read_text())
    panels = set()

    def leaves(n):
        if isinstance(n, str):
            panels.add(n)
        else:
            leaves(n["first"])
            leaves(n["second"])
    leaves(doc["layout"])
    assert panels == set(doc["configById"])
    contract, fielddefs = load_contract(), typestore().fielddefs
    paths = list(_walk_layout(doc["configById"]))
    assert len(paths) >= 10
    for p in paths:
        topic, _, rest = p.partition(".")
        msgtype = contract.by_name(topic).type
        for part in [f for f in rest.split(".") if f]:
            name = re.sub(r"\[\d*:?\d*\]$", "", part)
            fields = dict(fielddefs[msgtype][1])
            assert name in fields, (p, name)
            kind, sub = fields[name]
            if kind.name in ("SEQUENCE", "ARRAY"):
                (kind, sub), _ = sub
            msgtype = sub if kind.name == "NAME" else None
