"""`rotor-rub-sim dataset`: Parquet windows + long-form labels + manifest, read back and
checked against the truth: rubs against the impact-force channel, rotor faults against
the parameters, the stability onset and the fault's onset in the true signals, transducer
effects against the true probe channels; noise, resume, executors, bad grid values."""
import json

import numpy as np
import pytest

pa = pytest.importorskip("pyarrow")

from rotor_rub_sim import __version__  # noqa: E402
from rotor_rub_sim.cli import main  # noqa: E402
from rotor_rub_sim.core.fe import RotorModel  # noqa: E402
from rotor_rub_sim.core.modal import growth_rate, stability_onset  # noqa: E402
from rotor_rub_sim.core.params import apply_overrides, default_params, validate  # noqa: E402
from rotor_rub_sim.core.simulator import PROBE_CHANNELS  # noqa: E402
from rotor_rub_sim.core.runs import simulate
from rotor_rub_sim.studies.dataset import (DatasetDefinition, DatasetError,  # noqa: E402
                                           build_dataset, load_dataset, run_overrides)
from rotor_rub_sim.studies.dataset_grid import (CROSS_COUPLING_ONSET_RATIO,  # noqa: E402
                                                FAULT_SCENARIOS, FAULTY_PROBE,
                                                TRANSDUCER_SETUPS)

SPEED = 550.0
W = 1024
SMALL = DatasetDefinition(speeds=(SPEED,), faults=FAULT_SCENARIOS, rubs=("none", "both"),
                          transducers=TRANSDUCER_SETUPS, noise_std=(0.0, 1e-6), seeds=(1, 2),
                          window_samples=W, windows_per_run=2, settle=60)
ROTOR_KINDS = {"misalignment", "crack", "cross_coupling", "unbalance_change"}


@pytest.fixture(scope="module")
def serial(tmp_path_factory):
    out = tmp_path_factory.mktemp("ds") / "serial"
    build_dataset(SMALL, default_params(), out, workers=1, progress=False)
    return out


@pytest.fixture(scope="module")
def rows(serial):
    manifest, windows, labels = load_dataset(serial)
    by_window = {}
    for lab in labels.to_pylist():
        by_window.setdefault(lab["window_id"], []).append(lab)
    return manifest, {r["window_id"]: r for r in windows.to_pylist()}, by_window


def _channels(w, prefix=""):
    return np.column_stack([w[prefix + c] for c in PROBE_CHANNELS])


def _ideal(windows):
    return [w for w in windows.values() if w["transducers"] == "ideal" and w["noise_std"] == 0
            and w["seed"] == 1]


def test_grid_sizes(rows):
    manifest, windows, labels = rows
    runs = len(FAULT_SCENARIOS) * 2
    assert len(manifest["runs"]) == runs
    assert len(windows) == runs * 2 * len(TRANSDUCER_SETUPS) * 2 * 2 == manifest["windows"]
    assert set(labels) == set(windows)      # every window has labels (its unbalances)


def test_rub_labels_match_the_impact_force_truth(rows):
    """A rub row per enabled convex point, its measurements from the window's impact-force
    and contact channels (active = any contact, contact fraction = share of samples in
    contact, impacts = contact onsets, peak force); force only where in contact."""
    _, windows, labels = rows
    seen_active = set()
    for wid, labs in labels.items():
        w = windows[wid]
        rubs = [lab for lab in labs if lab["kind"] == "rub"]
        assert len(rubs) == (2 if w["rub"] == "both" else 0)
        for lab in rubs:
            j = json.loads(lab["parameters"])["convex_point"] + 1
            assert lab["location"] == ("compressor", "turbine")[j - 1]
            force = np.asarray(w[f"truth_normal_{j}"])
            touch = np.asarray(w[f"truth_contact_{j}"], bool)
            assert not np.any((force > 0) & ~touch) and np.all(force >= 0)
            assert lab["active"] == bool(touch.any())
            assert lab["contact_fraction"] == pytest.approx(float(np.mean(touch)))
            assert lab["peak_normal_N"] == pytest.approx(float(force.max()))
            edges = np.count_nonzero(touch[1:] & ~touch[:-1]) + int(touch[0])
            assert lab["impacts"] == edges and (edges > 0) == lab["active"]
            if lab["active"]:
                seen_active.add(j)
        if w["rub"] == "none":          # no rub row and no force
            assert not np.any(np.asarray(w["truth_normal_1"]) > 0)
            assert not np.any(np.asarray(w["truth_normal_2"]) > 0)
            assert not np.any(w["truth_contact_1"]) and not np.any(w["truth_contact_2"])
    assert seen_active == {1, 2}        # at 550 rad/s both discs touch


def _run_params(manifest, run_id):
    return apply_overrides(manifest["params"], manifest["runs"][run_id]["overrides"])


def test_fault_labels_follow_the_parameters_and_the_onset(rows):
    """Each scenario's rotor-fault rows say what its parameters hold; cross coupling runs
    past its stability onset (eigenvalues of the run's own rotor); the unbalance step's
    row appears in the window holding its onset, with the share of the window after it."""
    manifest, windows, labels = rows
    for wid, labs in labels.items():
        w = windows[wid]
        fault = w["fault"]
        kinds = {lab["kind"] for lab in labs} & ROTOR_KINDS
        rows_of = {lab["kind"]: lab for lab in labs}
        unb = [lab for lab in labs if lab["kind"] == "unbalance"]
        assert {lab["location"] for lab in unb} == {"compressor", "turbine"}
        par = {k: json.loads(v["parameters"]) for k, v in rows_of.items()}
        if fault == "none":
            assert not kinds
        elif fault.startswith("misalignment_"):
            assert kinds == {"misalignment"}
            assert par["misalignment"]["type"] == fault.split("_")[1]
            assert rows_of["misalignment"]["acting_fraction"] == 1.0
        elif fault.startswith("crack_"):
            assert kinds == {"crack"} and par["crack"]["model"] == fault.split("_")[1]
            assert rows_of["crack"]["severity"] == par["crack"]["depth_ratio"] > 0
        elif fault == "cross_coupling":
            assert kinds == {"cross_coupling"}
            assert rows_of["cross_coupling"]["onset_time"] == pytest.approx(
                windows[wid - w["window_index"]]["t0"], abs=1e-12)   # from the first window
            assert rows_of["cross_coupling"]["acting_fraction"] == 1.0
        elif fault == "unbalance_step":
            if w["window_index"] == 0:
                assert not kinds
            else:
                lab = rows_of["unbalance_change"]
                assert lab["onset_time"] == pytest.approx(w["t0"] + W // 2 / w["sample_rate"],
                                                          abs=1e-12)
                assert lab["acting_fraction"] == 0.5
                turbine = [json.loads(u["parameters"]) for u in unb
                           if u["location"] == "turbine"][0]
                assert turbine["eccentricity"] == pytest.approx(
                    3 * manifest["params"]["discs"]["turbine"]["eccentricity"])
    for run in manifest["runs"]:
        if run["fault"] == "cross_coupling":
            model = RotorModel.from_params(_run_params(manifest, run["run_id"]))
            onset = stability_onset(model, 1.0, 3000.0)
            assert onset == pytest.approx(CROSS_COUPLING_ONSET_RATIO * SPEED, rel=1e-6)
            assert growth_rate(model, SPEED)[0] > 0


def test_unbalance_step_acts_from_its_onset_sample(rows):
    """The step run's true probe signals equal the same rotor's without the step up to the
    onset sample, and differ after: the label's onset is where the physics changes."""
    _, windows, labels = rows
    ideal = _ideal(windows)
    for rub in ("none", "both"):
        step = [w for w in ideal if w["fault"] == "unbalance_step" and w["rub"] == rub]
        plain = {w["window_index"]: w for w in ideal if w["fault"] == "none" and w["rub"] == rub}
        for w in step:
            a, b = _channels(w, "true_"), _channels(plain[w["window_index"]], "true_")
            onset = [lab for lab in labels[w["window_id"]] if lab["kind"] == "unbalance_change"]
            k_on = (round((onset[0]["onset_time"] - w["t0"]) * w["sample_rate"]) if onset
                    else W)
            np.testing.assert_allclose(a[:k_on + 1], b[:k_on + 1], rtol=0, atol=1e-12)
            if onset:
                assert np.abs(a[k_on + 2:] - b[k_on + 2:]).max() > 1e-7


def _differing(w):
    """Probe channels whose reading differs from the truth anywhere in the window."""
    meas, true = _channels(w), _channels(w, "true_")
    return {c for i, c in enumerate(PROBE_CHANNELS) if not np.array_equal(meas[:, i], true[:, i])}


def test_transducer_windows_differ_from_the_truth_only_on_the_faulty_probe(rows):
    """Noise-free windows: ideal probes read the truth bit for bit; a per-probe effect
    changes that probe alone (and is labelled there); runout the compressor station's
    pair; 45-degree mountings read the projections of the true displacement."""
    _, windows, labels = rows
    hit = set()
    for wid, w in windows.items():
        if w["noise_std"] != 0:
            continue
        setup = w["transducers"]
        diff = _differing(w)
        probe_labels = {(lab["kind"], lab["location"]) for lab in labels[wid]
                        if lab["kind"].startswith("probe_")}
        if setup in ("ideal", "mounting_45"):
            assert not probe_labels
        if setup == "ideal":
            assert not diff
        elif setup == "mounting_45":
            true, meas = _channels(w, "true_"), _channels(w)
            c = np.cos(np.radians(45.0))
            np.testing.assert_allclose(meas[:, 0::2], c * (true[:, 0::2] + true[:, 1::2]),
                                       rtol=0, atol=1e-15)
            np.testing.assert_allclose(meas[:, 1::2], c * (true[:, 1::2] - true[:, 0::2]),
                                       rtol=0, atol=1e-15)
        elif setup == "runout":
            assert diff == {"x_compressor", "y_compressor"}
            assert probe_labels == {("probe_runout", "compressor")}
        else:
            probe = FAULTY_PROBE[setup]
            assert diff <= {probe}
            if diff:
                hit.add(setup)
            kinds = {k for k, loc in probe_labels if loc == probe}
            assert {loc for _, loc in probe_labels} <= {probe}
            if setup == "failed_probe":
                _check_failure(w, labels[wid], probe)
            else:
                assert kinds == {{"drift": "probe_gap_offset", "glitches": "probe_glitches",
                                  "dropouts": "probe_dropouts"}[setup]}
    assert hit == {"drift", "glitches", "dropouts", "failed_probe"}


def _check_failure(w, labs, probe):
    """A stuck probe reads the truth until its failure time, then its last value."""
    meas, true = np.asarray(w[probe]), np.asarray(w[f"true_{probe}"])
    fails = [lab for lab in labs if lab["kind"] == "probe_failure"]
    if not fails:
        np.testing.assert_array_equal(meas, true)
        return
    k = int(round((fails[0]["onset_time"] - w["t0"]) * w["sample_rate"]))
    assert 0 <= k < W and fails[0]["acting_fraction"] == pytest.approx((W - k) / W)
    np.testing.assert_array_equal(meas[:k], true[:k])
    assert np.all(meas[k:] == (meas[k - 1] if k else meas[0]))


def test_windows_are_the_run_plus_seeded_noise(rows):
    """The true channels are the core's run sample for sample; noisy ideal windows differ
    from them by white noise of the given std, different per seed."""
    manifest, windows, _ = rows
    run = [r for r in manifest["runs"] if r["fault"] == "crack_gasch" and r["rub"] == "both"][0]
    params = _run_params(manifest, run["run_id"])
    revs = 2 * W / SMALL.sample_rate * SPEED / (2 * np.pi)
    ref = simulate(params, SPEED, SMALL.settle, revs + 1.0, SMALL.sample_rate).block.probes
    mine = [w for w in windows.values() if w["run_id"] == run["run_id"]]
    for w in mine:
        k = w["window_index"]
        np.testing.assert_array_equal(_channels(w, "true_"), ref[k * W:(k + 1) * W])
    noisy = [w for w in mine if w["noise_std"] == 1e-6 and w["window_index"] == 0
             and w["transducers"] == "ideal"]
    diffs = [np.asarray(w["y_turbine"]) - np.asarray(w["true_y_turbine"]) for w in noisy]
    assert len(diffs) == 2 and not np.allclose(diffs[0], diffs[1])
    for d in diffs:
        assert np.std(d) == pytest.approx(1e-6, rel=0.1)
    assert all(len(w["keyphasor"]) >= 8 for w in mine)


def test_manifest_records_parameters_seeds_and_version(serial):
    manifest = json.loads((serial / "manifest.json").read_text())
    assert manifest["complete"] and manifest["package"]["version"] == __version__
    assert manifest["definition"]["seeds"] == [1, 2]
    assert manifest["params"] == validate(default_params())
    for r in manifest["runs"]:
        assert r["overrides"] == run_overrides(manifest["params"], r, SMALL)
        assert set(r["transducer_overrides"]) == set(TRANSDUCER_SETUPS)
        assert (serial / "windows" / r["part"]).exists()
    assert "kind" in manifest["label_schema"]


def _same(a, b):
    """Same tables, value for value (a missing probe's NaN equal to itself)."""
    ma, wa, la = load_dataset(a)
    mb, wb, lb = load_dataset(b)
    assert la.equals(lb) and wa.schema == wb.schema and wa.num_rows == wb.num_rows
    for name in wa.column_names:
        ca, cb = wa.column(name).combine_chunks(), wb.column(name).combine_chunks()
        if pa.types.is_fixed_size_list(ca.type):
            ca, cb = ca.flatten().to_numpy(zero_copy_only=False), \
                cb.flatten().to_numpy(zero_copy_only=False)
            assert np.array_equal(ca, cb, equal_nan=ca.dtype.kind == "f"), name
        else:
            assert ca.equals(cb), name
    assert any(np.isnan(np.asarray(w["x_support1"])).any()
               for w in wa.to_pylist() if w["transducers"] == "dropouts")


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


def test_cli_dataset(tmp_path, capsys):
    out = tmp_path / "cli"
    assert main(["dataset", "--out", str(out), "--speeds", "500", "--faults", "crack_mayes",
                 "--rubs", "both", "--transducers", "ideal,glitches", "--window", "512",
                 "--windows", "1", "--settle", "30", "--workers", "1", "--no-progress",
                 "--json"]) == 0
    info = json.loads(capsys.readouterr().out)
    assert info["windows"] == 2 and info["complete"]


@pytest.mark.parametrize("args, field", [
    (["--faults", "crack"], "faults"),
    (["--faults", "none,none"], "faults"),
    (["--rubs", "left"], "rubs"),
    (["--transducers", "noisy"], "transducers"),
    (["--speeds", "0"], "speeds"),
    (["--noise-std", "0.1"], "noise_std"),
    (["--window", "8"], "window_samples"),
    (["--seeds", "-1"], "seeds"),
])
def test_bad_grid_values_give_one_line_errors(tmp_path, capsys, args, field):
    argv = ["dataset", "--out", str(tmp_path / "x"), "--speeds", "500", "--workers", "1",
            "--no-progress", *args]
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and field in err, err
    assert not (tmp_path / "x").exists()


def test_a_diverging_run_stops_the_build_naming_the_run(tmp_path):
    """A base rotor the model cannot run (a 0.4 D crack at 700 rad/s: its response grows
    until the state is not finite): the build stops with a DatasetError naming the run
    and the time, the manifest says incomplete and no part is written for it."""
    base = apply_overrides(default_params(), {"faults.crack.enabled": True,
                                              "faults.crack.depth_ratio": 0.4})
    d = DatasetDefinition(speeds=(700.0,), faults=("none",), rubs=("both",),
                          transducers=("ideal",), noise_std=(0.0,), seeds=(1,),
                          window_samples=W, windows_per_run=1, settle=400)
    with pytest.raises(DatasetError, match=r"run 0 \(fault 'none'.*simulation diverged"):
        build_dataset(d, base, tmp_path / "ds", workers=1, progress=False)
    manifest = json.loads((tmp_path / "ds" / "manifest.json").read_text())
    assert not manifest["complete"]
    assert not list((tmp_path / "ds").glob("*/part-*.parquet"))
