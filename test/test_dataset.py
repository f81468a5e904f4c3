"""`rotor-rub-sim dataset`: Parquet windows + long-form labels + manifest, read back and
checked against the ground truth (the impact-force channel), noise, resume, executors."""
import json

import numpy as np
import pytest

pa = pytest.importorskip("pyarrow")

from rotor_rub_sim import __version__  # noqa: E402
from rotor_rub_sim.cli import main  # noqa: E402
from rotor_rub_sim.core.params import apply_overrides, default_params, validate  # noqa: E402
from rotor_rub_sim.core.simulator import PROBE_CHANNELS, simulate  # noqa: E402
from rotor_rub_sim.studies.dataset import (SCENARIOS, DatasetDefinition, DatasetError,  # noqa
                                           build_dataset, load_dataset, run_overrides)

SMALL = DatasetDefinition(speeds=(330.0, 550.0), scenarios=("unbalance", "rub_compressor",
                                                            "rub_both"),
                          noise_std=(0.0, 1e-6), seeds=(1, 2), window_samples=1024,
                          windows_per_run=2, settle=60)


@pytest.fixture(scope="module")
def serial(tmp_path_factory):
    out = tmp_path_factory.mktemp("ds") / "serial"
    build_dataset(SMALL, default_params(), out, workers=1, progress=False)
    return out


def _rows(out):
    manifest, windows, labels = load_dataset(out)
    return manifest, {r["window_id"]: r for r in windows.to_pylist()}, labels.to_pylist()


def test_labels_match_the_impact_force_truth(serial):
    """Every rub label row agrees with the window's ground-truth normal-force channel
    (active = any force, contact fraction = share of samples with force, peak force);
    present follows the scenario; each window has one row per fault (2 unbalance, 2 rub)."""
    manifest, windows, labels = _rows(serial)
    assert len(windows) == 3 * 2 * 2 * 2 * 2 == manifest["windows"]
    assert len(labels) == 4 * len(windows)
    seen_active = set()
    for lab in labels:
        w = windows[lab["window_id"]]
        if lab["kind"] == "unbalance":
            assert lab["present"] and lab["severity"] > 0 and lab["severity_unit"] == "kg m"
            assert lab["contact_fraction"] is None
            continue
        j = json.loads(lab["parameters"])["convex_point"] + 1
        assert lab["location"] == ("compressor", "turbine")[j - 1]
        force = np.asarray(w[f"truth_normal_{j}"])
        assert lab["present"] == SCENARIOS[w["scenario"]][j - 1]
        assert lab["active"] == bool(np.any(force > 0))
        assert lab["contact_fraction"] == pytest.approx(float(np.mean(force > 0)))
        assert lab["peak_normal_N"] == pytest.approx(float(force.max()))
        if not lab["present"]:
            assert not lab["active"] and lab["impacts"] == 0
        if lab["active"]:
            seen_active.add((w["scenario"], j))
    # at 550 rad/s the default rotor rubs wherever a convex point is enabled
    assert {("rub_compressor", 1), ("rub_both", 1), ("rub_both", 2)} <= seen_active


def test_windows_are_the_run_plus_seeded_noise(serial):
    """Noise-free windows are the core's run sample for sample; a noisy window differs by
    white noise of the given std, different per seed and reproducible."""
    manifest, windows, _ = _rows(serial)
    run = manifest["runs"][1 * 2 + 1]          # rub_compressor at 550 rad/s
    assert (run["scenario"], run["speed"]) == ("rub_compressor", 550.0)
    params = apply_overrides(default_params(), run["overrides"])
    W = SMALL.window_samples
    revs = 2 * W / SMALL.sample_rate * 550.0 / (2 * np.pi)
    ref = simulate(params, 550.0, SMALL.settle, revs + 1.0, SMALL.sample_rate).block.probes
    rows = [w for w in windows.values() if w["run_id"] == run["run_id"]]
    clean = {w["window_index"]: w for w in rows if w["noise_std"] == 0.0 and w["seed"] == 1}
    for k, w in clean.items():
        got = np.column_stack([w[c] for c in PROBE_CHANNELS])
        np.testing.assert_array_equal(got, ref[k * W:(k + 1) * W])
    noisy = [w for w in rows if w["noise_std"] == 1e-6 and w["window_index"] == 0]
    diffs = [np.asarray(w["y_turbine"]) - ref[:W, 7] for w in noisy]
    assert len(diffs) == 2 and not np.allclose(diffs[0], diffs[1])
    for d in diffs:
        assert np.std(d) == pytest.approx(1e-6, rel=0.1)
    assert all(len(w["keyphasor"]) >= 8 for w in rows)


def test_manifest_records_parameters_seeds_and_version(serial):
    manifest = json.loads((serial / "manifest.json").read_text())
    assert manifest["complete"] and manifest["package"]["version"] == __version__
    assert manifest["definition"]["seeds"] == [1, 2]
    assert manifest["params"] == validate(default_params())
    for r in manifest["runs"]:
        assert r["overrides"] == run_overrides(manifest["params"], r)
        assert (serial / "windows" / r["part"]).exists()
    assert "kind" in manifest["label_schema"]


def _same(a, b):
    ma, wa, la = load_dataset(a)
    mb, wb, lb = load_dataset(b)
    assert wa.equals(wb) and la.equals(lb)


def test_resume_after_interruption_equals_uninterrupted(serial, tmp_path):
    out = tmp_path / "ds"

    def stop(run_id):
        raise KeyboardInterrupt("simulated interruption")

    with pytest.raises(KeyboardInterrupt):
        build_dataset(SMALL, default_params(), out, workers=1, progress=False, on_run=stop)
    manifest = json.loads((out / "manifest.json").read_text())
    assert not manifest["complete"] and len(list((out / "windows").glob("*.parquet"))) == 1
    m = build_dataset(SMALL, default_params(), out, workers=1, progress=False)
    assert m["complete"] and m["sessions"][-1]["resumed_runs"] == 1
    _same(serial, out)
    other = DatasetDefinition(speeds=(400.0,), window_samples=1024, windows_per_run=1)
    with pytest.raises(DatasetError, match="another definition"):
        build_dataset(other, default_params(), out, workers=1, progress=False)


def test_dask_local_cluster_same_dataset(serial, tmp_path):
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(processes=False, n_workers=2, threads_per_worker=1,
                                  dashboard_address=None) as cluster, \
            distributed.Client(cluster) as client:
        build_dataset(SMALL, default_params(), tmp_path / "dask", client=client,
                      progress=False)
    _same(serial, tmp_path / "dask")


def test_cli_dataset_and_bad_input(tmp_path, capsys):
    out = tmp_path / "cli"
    assert main(["dataset", "--out", str(out), "--speeds", "500", "--scenarios", "rub_both",
                 "--window", "512", "--windows", "1", "--settle", "30", "--workers", "1",
                 "--no-progress", "--json"]) == 0
    info = json.loads(capsys.readouterr().out)
    assert info["windows"] == 1 and info["complete"]
    assert main(["dataset", "--out", str(tmp_path / "x"), "--speeds", "500",
                 "--scenarios", "crack", "--workers", "1"]) == 2
    assert "scenarios" in capsys.readouterr().err
