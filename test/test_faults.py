"""Faults in the physics (docs/faults.md) against independent references.

References: ROSS 2.3 (numbers in test/data/ross_faults.json, made by
scripts/make_ross_references.py; CI does not need ROSS), SciPy Radau with the faults
written in their direct form (core/reference.py), the complex eigenvalues (modes) for
the cross-coupling onset, and bit-for-bit identities for the runtime step.
"""
import json
from pathlib import Path

import numpy as np
import pytest

from rotor_rub_sim.core.faults import active_faults, crack
from rotor_rub_sim.core.faults.inputs import _mis_from_par, static_sag
from rotor_rub_sim.core.faults.misalignment import kernel_parameters, misalignment_force
from rotor_rub_sim.core.fe import RotorModel, shaft_element
from rotor_rub_sim.core.modal import growth_rate, stability_onset
from rotor_rub_sim.core.params import ParamError, apply_overrides, table1_params
from rotor_rub_sim.core.reference import reference_simulate
from rotor_rub_sim.core.simulator import Simulator
from rotor_rub_sim.core.runs import simulate

ROSS = json.loads((Path(__file__).parent / "data" / "ross_faults.json").read_text())
NO_CONTACT = {"contact.convex_points.0.enabled": False, "contact.convex_points.1.enabled": False}
CHANNELS = ["x0", "y0", "x1", "y1", "x2", "y2", "x3", "y3"]   # probe order of the simulator


def _group(prefix, values):
    return {f"faults.{prefix}.{k}": v for k, v in values.items()}


def _fit(t, y, speed, harmonics):
    cols = [np.ones_like(t)]
    for k in range(1, harmonics + 1):
        cols += [np.cos(k * speed * t), np.sin(k * speed * t)]
    c, *_ = np.linalg.lstsq(np.array(cols).T, y, rcond=None)
    return c[0], [complex(c[2 * k - 1], -c[2 * k]) for k in range(1, harmonics + 1)]


def _steady_response(overrides):
    """Mean and harmonics at the 8 probe channels, run from rest like ROSS's runs."""
    p = apply_overrides(table1_params(), {**NO_CONTACT, **overrides})
    sp = ROSS["speed"]
    res = simulate(p, sp, settle_revolutions=0, revolutions=ROSS["duration"] * sp / (2 * np.pi),
                   initial="rest")
    sel = res.block.t >= ROSS["fit_from"]
    return {ch: _fit(res.block.t[sel], res.block.probes[sel, c], sp, ROSS["harmonics"])
            for c, ch in enumerate(CHANNELS)}


# ---- parameters and ground truth --------------------------------------------------------
def test_faults_off_by_default_and_labels():
    p = table1_params()
    kinds = [f["kind"] for f in active_faults(p, 10.0)]
    assert kinds == ["unbalance", "unbalance", "rub", "rub"]
    q = apply_overrides(p, {"faults.crack.enabled": True, "faults.crack.onset_time": 2.0,
                            "faults.unbalance_step.enabled": True,
                            "faults.unbalance_step.onset_time": 1.0,
                            "faults.unbalance_step.disc": "turbine",
                            "faults.unbalance_step.eccentricity": 3e-4})
    assert [f["kind"] for f in active_faults(q, 0.5)] == kinds
    late = active_faults(q, 2.5)
    crack_label = [f for f in late if f["kind"] == "crack"][0]
    assert crack_label["location"] == "shaft_element_1" and crack_label["onset_time"] == 2.0
    assert crack_label["parameters"]["depth_ratio"] == 0.2
    change = [f for f in late if f["kind"] == "unbalance_change"][0]
    assert change["parameters"]["eccentricity_before"] == 1e-4
    turbine = [f for f in late if f["kind"] == "unbalance" and f["location"] == "turbine"][0]
    assert turbine["parameters"]["eccentricity"] == 3e-4 and turbine["onset_time"] == 1.0
    # the unbalance's mass-eccentricity product m e (kg m), from the disc's own mass
    m_t = q["discs"]["turbine"]["mass"]
    assert turbine["parameters"]["mass_eccentricity"] == pytest.approx(m_t * 3e-4, rel=1e-15)


@pytest.mark.parametrize("disc", ["compressor", "turbine"])
def test_unbalance_labels_carry_the_step_onset_on_the_stepped_disc_only(disc):
    """An unbalance step on one disc: before its onset both discs' unbalance entries are
    the original ones from t = 0; after it the stepped disc's entry has the step's values
    and onset, the other disc's is unchanged (onset 0)."""
    other = "turbine" if disc == "compressor" else "compressor"
    p = apply_overrides(table1_params(), {"faults.unbalance_step.enabled": True,
                                          "faults.unbalance_step.onset_time": 1.5,
                                          "faults.unbalance_step.disc": disc,
                                          "faults.unbalance_step.eccentricity": 5e-4,
                                          "faults.unbalance_step.phase": 0.3})

    def unbalance(t):
        return {f["location"]: f for f in active_faults(p, t) if f["kind"] == "unbalance"}

    before = unbalance(1.0)
    assert set(before) == {disc, other}
    for name, f in before.items():
        assert f["onset_time"] == 0.0
        assert f["parameters"]["eccentricity"] == p["discs"][name]["eccentricity"]
    after = unbalance(2.0)
    assert after[disc]["onset_time"] == 1.5
    assert after[disc]["parameters"]["eccentricity"] == 5e-4
    assert after[disc]["parameters"]["phase"] == 0.3
    assert after[other] == before[other]


@pytest.mark.parametrize("key,value,text", [
    ("faults.crack.depth_ratio", 0.7, "faults.crack.depth_ratio = 0.7: must be in (0, 0.5]"),
    ("faults.crack.element", 1.5, "faults.crack.element = 1.5: must be an integer"),
    ("faults.misalignment.type", "diagonal", "faults.misalignment.type = 'diagonal': must be "
                                             "one of ('parallel', 'angular', 'combined')"),
    ("faults.cross_coupling.station", "hub", "faults.cross_coupling.station = 'hub'"),
    ("faults.unbalance_step.onset_time", -1.0, "faults.unbalance_step.onset_time = -1.0: "
                                               "must be in [0, 1e+06] s"),
    ("faults.misalignment.angle", 2.0, "faults.misalignment.angle = 2.0: must be in [0, 1.5708)"),
    ("faults.crack.element", 500, "faults.crack.element = 500: must be in [0, 191]"),
])
def test_bad_fault_parameters_one_line(key, value, text):
    with pytest.raises(ParamError) as exc:
        apply_overrides(table1_params(), {key: value})
    assert str(exc.value).startswith(text) and "\n" not in str(exc.value)


def test_element_beyond_the_mesh_rejected_and_state_kept():
    sim = Simulator(table1_params(), 300.0)
    sim.advance(50)
    z = sim.z.copy()
    with pytest.raises(ParamError, match=r"faults.crack.element = 3: must be < 3"):
        sim.update_params({"faults.crack.element": 3})
    assert np.array_equal(sim.z, z) and sim.params["faults"]["crack"]["element"] == 1
    Simulator(apply_overrides(table1_params(), {"faults.crack.element": 3}), 300.0,
              elements_per_segment=2)   # six elements: fine


def test_disabled_faults_change_nothing():
    """Disabled fault groups with non-default values leave a run bit for bit unchanged."""
    p = table1_params()
    q = apply_overrides(p, {"faults.crack.depth_ratio": 0.45, "faults.misalignment.angle": 0.2,
                            "faults.cross_coupling.stiffness": 1e6,
                            "faults.unbalance_step.onset_time": 0.0})
    a, b = Simulator(p, 550.0).advance(3000), Simulator(q, 550.0).advance(3000)
    assert np.array_equal(a.probes, b.probes) and np.array_equal(a.normal, b.normal)


# ---- misalignment -------------------------------------------------------------------------
@pytest.mark.parametrize("kind", ["parallel", "angular", "combined"])
def test_misalignment_force_matches_ross(kind):
    """The coupling force against shaft angle: ROSS's MisalignmentFlex, and the kernel's
    trigonometry-free form, to round-off."""
    e = ROSS["misalignment"][kind]
    angles = np.array(ROSS["angles"])
    R = table1_params()["shaft"]["outer_radius"]
    F = misalignment_force(e["params"], R, angles)
    scale = np.abs(e["force_x"]).max()
    assert np.abs(F[0] - e["force_x"]).max() < 1e-9 * scale
    assert np.abs(F[1] - e["force_y"]).max() < 1e-9 * scale
    par = kernel_parameters(e["params"], R)
    Fk = np.array([_mis_from_par(par, np.cos(a), np.sin(a)) for a in angles]).T
    assert np.abs(Fk - F).max() < 1e-9 * scale


def test_misalignment_response_matches_ross():
    """run_misalignment on the same rotor (combined, 300 rad/s, from rest): mean, 1X, 2X and
    3X of the 8 probe channels within 1 % of ROSS's (and 0.01 rad in phase)."""
    e = ROSS["misalignment"]["combined"]
    ours = _steady_response({**_group("misalignment", e["params"]),
                             "faults.misalignment.enabled": True})
    for ch in CHANNELS:
        ref = e["response"][ch]
        mean, harm = ours[ch]
        one_x = abs(complex(*ref["harmonics"][0]))
        assert mean == pytest.approx(ref["mean"], rel=1e-2, abs=1e-3 * one_x)
        for k, (h, r) in enumerate(zip(harm, ref["harmonics"])):
            r = complex(*r)
            assert abs(h - r) < 1e-2 * abs(r) + 1e-3 * one_x, (ch, k + 1, h, r)
    assert abs(complex(*e["response"]["x3"]["harmonics"][1])) > 0.1 * abs(
        complex(*e["response"]["x3"]["harmonics"][0]))   # 2X is a real part of the signal


# ---- crack --------------------------------------------------------------------------------
@pytest.mark.parametrize("model", ["mayes", "gasch"])
def test_crack_stiffness_matches_ross(model):
    """Uncracked and open tip stiffnesses, and the element's stiffness loss against shaft
    angle at the (w_A, w_A) entries of both planes, as ROSS's Crack (tabulated depth)."""
    e = ROSS["crack"][model]
    sh = table1_params()["shaft"]
    L = sh["segment_lengths"][e["params"]["element"]]
    inertia = np.pi * (sh["outer_radius"]**4 - sh["inner_radius"]**4) / 4
    ko, de, dn = crack.stiffness_drops(L, sh["youngs_modulus"], inertia, sh["outer_radius"],
                                       e["params"]["depth_ratio"], e["params"]["poisson_ratio"])
    assert ko == pytest.approx(e["k_o"], rel=1e-10)
    assert ko - de == pytest.approx(e["k_ce"], rel=1e-10)
    assert ko - dn == pytest.approx(e["k_cn"], rel=1e-10)
    dx, dy = crack.plane_drops(model, de, dn, np.array(ROSS["angles"]))
    assert np.allclose(dx, e["loss_xAxA"], rtol=1e-9, atol=1e-6 * ko)
    assert np.allclose(dy, e["loss_yAyA"], rtol=1e-9, atol=1e-6 * ko)
    # the uncracked cantilever (tip deflection, tip slope) mapped to the element's DOFs is
    # our element stiffness, its first column being the crack's v
    EI = sh["youngs_modulus"] * inertia
    Ko = np.linalg.inv(np.array([[L**3 / 3, L**2 / 2], [L**2 / 2, L]]) / EI)
    T = np.array([crack.tip_vector(L), [0.0, -1.0, 0.0, 1.0]]).T
    Ke = shaft_element(L, sh["youngs_modulus"], sh["density"], sh["outer_radius"],
                       sh["inner_radius"])[2]
    assert np.allclose(T @ Ko @ T.T, Ke, rtol=1e-10, atol=1e-6 * np.abs(Ke).max())
    assert Ko[0, 0] == pytest.approx(ko, rel=1e-10)


@pytest.mark.parametrize("model", ["mayes", "gasch"])
def test_kernel_breathing_equals_direct_form(model):
    """The kernel's trigonometry-free breathing (Chebyshev recurrence) is the series."""
    from rotor_rub_sim.core.kernel import _crack_drops
    th = np.linspace(-7.0, 7.0, 401)
    dx, dy = crack.plane_drops(model, 2.0e5, 9.0e5, th)
    k = np.array([_crack_drops(np.cos(a), np.sin(a), 1 if model == "gasch" else 0, 2.0e5, 9.0e5)
                  for a in th]).T
    assert np.allclose(k[0], dx, rtol=1e-12, atol=1e-6) and np.allclose(k[1], dy, rtol=1e-12,
                                                                          atol=1e-6)


def test_static_sag_matches_ross():
    m = RotorModel.from_params(table1_params())
    sag = static_sag(m)
    for node in ROSS["probe_nodes"]:
        assert sag[m.dof(node, 2)] == pytest.approx(ROSS["static_sag"][f"y{node}"], rel=1e-9)


def _richardson(by_dt, ch):
    """ROSS's response extrapolated to dt -> 0 from its two finest steps (its crack force
    lags one step: first order in dt)."""
    dts = sorted(by_dt, key=float)
    fine, coarse = by_dt[dts[0]][ch], by_dt[dts[1]][ch]
    ratio = float(dts[0]) / (float(dts[1]) - float(dts[0]))
    mean = fine["mean"] + (fine["mean"] - coarse["mean"]) * ratio
    harm = [complex(*f) + (complex(*f) - complex(*c)) * ratio
            for f, c in zip(fine["harmonics"], coarse["harmonics"])]
    return mean, harm


@pytest.mark.parametrize("model", ["mayes", "gasch"])
def test_crack_response_matches_ross(model):
    """run_crack (gravity on, 300 rad/s, depth 0.4, from rest) against ours with probes
    read from the uncracked static position: ROSS's answer moves towards ours in
    proportion to its step (halving dt halves the difference), and its dt -> 0
    extrapolation agrees within 1 % in mean, 1X, 2X and 3X at all 8 channels."""
    e = ROSS["crack"][model]
    ours = _steady_response({**_group("crack", e["params"]), "faults.crack.enabled": True})
    by_dt = e["response_by_dt"]
    dts = sorted(by_dt, key=float, reverse=True)
    sag = max(abs(v["mean"]) for v in by_dt[dts[-1]].values())
    for ch in CHANNELS:
        mean, harm = ours[ch]
        diffs = [abs(harm[1] - complex(*by_dt[d][ch]["harmonics"][1])) for d in dts]
        assert diffs[0] > diffs[1] > diffs[2]
        assert diffs[2] / diffs[1] == pytest.approx(0.5, abs=0.1)
        r_mean, r_harm = _richardson(by_dt, ch)
        one_x = abs(r_harm[0])
        assert abs(mean - r_mean) < 1e-2 * abs(r_mean) + 1e-3 * sag, (ch, mean, r_mean)
        for k, (h, r) in enumerate(zip(harm, r_harm)):
            assert abs(h - r) < 1e-2 * abs(r) + 1e-3 * one_x, (ch, k + 1, h, r)
    y_turbine = ours["y3"]
    assert abs(y_turbine[1][1]) > 0.5 * abs(y_turbine[1][0])   # the crack's 2X is strong


# ---- the fast integrator against Radau with the faults -------------------------------------
RADAU_CASES = {   # (the Gasch breathing's kernel form is checked below and against ROSS)
    "crack_rub": (550.0, {"faults.crack.enabled": True, "faults.crack.depth_ratio": 0.3}),
    "misalignment_rub": (550.0, {"faults.misalignment.enabled": True}),
}


@pytest.mark.parametrize("case", sorted(RADAU_CASES))
def test_faults_match_radau(case):
    """Crack (implicit in the end state) and misalignment (explicit in the end shaft angle)
    through the contact forces' input path: disc y within 1 % of the orbit amplitude and
    peak contact forces within 1 % of Radau's (rtol 1e-9), over 4 revolutions."""
    speed, ov = RADAU_CASES[case]
    p = apply_overrides(table1_params(), ov)
    ref = reference_simulate(p, speed, revolutions=4, rtol=1e-9)
    fast = simulate(p, speed, settle_revolutions=0, revolutions=4, record="all")
    k = min(len(ref.t), len(fast.block.t))
    for disc in ("compressor", "turbine"):
        iy = ref.model.disc_dofs(disc)[1]
        amp = np.abs(ref.u[:k, iy]).max()
        assert np.abs(fast.block.u[:k, iy] - ref.u[:k, iy]).max() < 1e-2 * amp
    for j in range(2):
        pr, pf = ref.normal[:k, j].max(), fast.block.normal[:k, j].max()
        assert pf == pytest.approx(pr, rel=1e-2, abs=1e-9)
    if speed == 550.0:
        assert ref.normal[:k, 0].max() > 0 and ref.normal[:k, 1].max() > 0


# ---- cross coupling -----------------------------------------------------------------------
CROSS = {**NO_CONTACT, "discs.compressor.eccentricity": 0.0, "discs.turbine.eccentricity": 0.0,
         "faults.cross_coupling.enabled": True, "faults.cross_coupling.station": "compressor",
         "faults.cross_coupling.speed_coefficient": 500.0}


def _time_growth_rate(p, speed, seconds=1.0):
    """Growth rate (1/s) of the compressor's orbit radius from a kicked start: slope of the
    log of its 20 ms envelope over the second half (the least damped mode alone)."""
    sim = Simulator(p, speed, initial="rest")
    n = sim.model.ndof
    v = np.zeros(n)
    v[sim.model.disc_dofs("compressor")[0]] = 1e-3
    sim.set_state(np.zeros(n), v)
    blk = sim.advance(int(seconds * sim.sample_rate))
    r = np.hypot(blk.probes[:, 0], blk.probes[:, 1])
    w = 200
    env = r[: len(r) // w * w].reshape(-1, w).max(axis=1)
    tw = blk.t[: len(r) // w * w].reshape(-1, w)[:, 0]
    sel = tw >= seconds / 2
    return np.polyfit(tw[sel], np.log(env[sel]), 1)[0], blk


def test_cross_coupling_onset_from_eigenvalues_and_time_response():
    """k_xy = -k_yx = 500 N s/m x speed at the compressor disc: the least damped mode's
    damping crosses zero at the onset speed (complex eigenvalues); the time response's
    growth rate changes sign there too: onset from the time response within 1 % (it is
    ~1e-5 here, the propagation being exact), growth rates as the eigenvalues', and the
    whirl above onset is forward and sub-synchronous at the mode's frequency."""
    p = apply_overrides(table1_params(), CROSS)
    model = RotorModel.from_params(p)
    onset = stability_onset(model, 100.0, 2000.0)
    assert onset is not None and 600.0 < onset < 750.0
    speeds = onset * np.array([0.99, 1.01])
    rates = [_time_growth_rate(p, s)[0] for s in speeds]
    assert rates[0] < 0 < rates[1]
    for s, g in zip(speeds, rates):
        assert g == pytest.approx(growth_rate(model, s)[0], rel=1e-3)
    onset_time = speeds[0] + (speeds[1] - speeds[0]) * (-rates[0]) / (rates[1] - rates[0])
    assert onset_time == pytest.approx(onset, rel=1e-2)
    _, blk = _time_growth_rate(p, speeds[1])
    z = blk.probes[:, 0] + 1j * blk.probes[:, 1]
    spec = np.fft.fft(z * np.hanning(len(z)))
    freq = 2 * np.pi * np.fft.fftfreq(len(z), 1.0 / 10_000.0)
    peak = freq[np.argmax(np.abs(spec))]
    mode = growth_rate(model, speeds[1])[1]
    assert mode.whirl == "forward" and peak > 0   # forward: positive frequency of x + i y
    assert peak == pytest.approx(mode.frequency, abs=2 * np.pi / 1.0 * 1.5)
    assert peak < 0.8 * speeds[1]
    # K(speed) holds the skew pair at the compressor's node
    K = model.stiffness_at(700.0)
    ix, iy = model.disc_dofs("compressor")
    assert K[ix, iy] == pytest.approx(3.5e5) and K[iy, ix] == pytest.approx(-3.5e5)


# ---- unbalance step, onsets at runtime ----------------------------------------------------
STEP = {"faults.unbalance_step.enabled": True, "faults.unbalance_step.onset_time": 0.25,
        "faults.unbalance_step.disc": "turbine", "faults.unbalance_step.eccentricity": 4e-4,
        "faults.unbalance_step.phase": 1.0}


def test_unbalance_step_is_exact_at_the_sample_boundary():
    """A step at 0.25 s is the same, bit for bit, as stopping at sample 2500 and changing
    the disc's eccentricity and phase there; and the run is the same in any block sizes."""
    p = table1_params()
    sim = Simulator(apply_overrides(p, STEP), 550.0)
    a = sim.advance(5000)
    ref = Simulator(p, 550.0)
    b0 = ref.advance(2500)
    ref.update_params({"discs.turbine.eccentricity": 4e-4, "unbalance_phase_difference": 1.0})
    b1 = ref.advance(2500)
    assert np.array_equal(a.probes, np.concatenate([b0.probes, b1.probes]))
    assert np.array_equal(a.normal, np.concatenate([b0.normal, b1.normal]))
    cut = Simulator(apply_overrides(p, STEP), 550.0)
    parts = [cut.advance(n) for n in (1234, 1266, 1, 2499)]
    assert np.array_equal(a.probes, np.concatenate([q.probes for q in parts]))
    assert not np.array_equal(a.probes[2500:2600], Simulator(p, 550.0).advance(2600).probes[2500:])


def test_fault_onset_and_capture_restore():
    """A crack with an onset: nothing before it, the crack after; capture/restore across the
    onset continues bit for bit."""
    p = apply_overrides(table1_params(), {**NO_CONTACT, "faults.crack.enabled": True,
                                          "faults.crack.onset_time": 0.1,
                                          "faults.crack.depth_ratio": 0.4})
    plain = Simulator(apply_overrides(table1_params(), NO_CONTACT), 300.0).advance(2000)
    sim = Simulator(p, 300.0)
    first = sim.advance(500)
    state = sim.capture_state()
    rest = sim.advance(1500)
    assert np.array_equal(first.probes, plain.probes[:500])
    assert np.array_equal(rest.probes[:500], plain.probes[500:1000])   # onset at sample 1000
    assert not np.allclose(rest.probes[600:], plain.probes[1100:], rtol=0, atol=1e-7)
    again = Simulator(p, 300.0)
    again.restore_state(state)
    assert np.array_equal(again.advance(1500).probes, rest.probes)
    later = Simulator(p, 300.0)
    later.advance(1200)
    snap = later.capture_state()
    tail = later.advance(300)
    other = Simulator(p, 300.0)
    other.restore_state(snap)
    assert np.array_equal(other.advance(300).probes, tail.probes)
    # backwards: the simulator past the onset (crack acting) restored to before it
    later.restore_state(state)
    assert np.array_equal(later.advance(1500).probes, rest.probes)


def test_onset_between_samples_acts_from_the_next_sample():
    """An onset between two samples acts from the next sample boundary (0.10005 s at
    10 kHz: from sample 1001); the same as an onset exactly there."""
    base = apply_overrides(table1_params(), {**NO_CONTACT, "faults.misalignment.enabled": True})
    runs = [Simulator(apply_overrides(base, {"faults.misalignment.onset_time": t}), 300.0)
            .advance(1500).probes for t in (0.10005, 0.1001)]
    plain = Simulator(apply_overrides(table1_params(), NO_CONTACT), 300.0).advance(1500).probes
    assert np.array_equal(runs[0], runs[1])
    assert np.array_equal(runs[0][:1001], plain[:1001])
    assert not np.array_equal(runs[0][1001:1010], plain[1001:1010])


@pytest.mark.parametrize("model", ["mayes", "gasch"])
def test_python_fault_inputs_equal_the_kernels(model):
    """FaultInputs.forces (the Python evaluation used at the start of a run and after a
    fault change) against the kernel's own, carried from step to step: after 1234 steps
    with misalignment and a crack on, both give the same inputs at the same state (to
    round-off: the kernel sums in another order)."""
    p = apply_overrides(table1_params(), {
        "faults.misalignment.enabled": True, "faults.crack.enabled": True,
        "faults.crack.model": model, "faults.crack.depth_ratio": 0.3})
    sim = Simulator(p, 550.0)
    sim.advance(1234)
    mc = 2 * len(sim.points)
    kernel = sim.f[mc:].copy()
    assert kernel.shape == (4,) and np.all(np.abs(kernel) > 0)
    np.testing.assert_allclose(sim.faults.forces(sim.z), kernel, rtol=1e-9, atol=0)


@pytest.mark.parametrize("kind", ["parallel", "angular", "combined"])
def test_misalignment_kernel_parameters_have_the_documented_layout(kind):
    """FaultInputs.mis_par is (misalignment.PARAM_LEN,) with the fault on or off (one
    array shape for the kernel): [parallel on, angular on, R^2 + d^2, 2 R d, R, k_r, A]
    then five entries per arm."""
    from rotor_rub_sim.core.faults import misalignment
    from rotor_rub_sim.core.faults.inputs import fault_inputs
    off = fault_inputs(RotorModel.from_params(table1_params()), 4)
    p = apply_overrides(table1_params(), {"faults.misalignment.enabled": True,
                                          "faults.misalignment.type": kind})
    on = fault_inputs(RotorModel.from_params(p), 4)
    assert off.mis_par.shape == on.mis_par.shape == (misalignment.PARAM_LEN,)
    assert len(misalignment.kernel_parameters(p["faults"]["misalignment"], 0.02)) == \
        7 + 5 * len(misalignment.ARMS)
    assert list(on.mis_par[:2]) == [float(kind != "angular"), float(kind != "parallel")]
    assert on.mis_par[4] == p["shaft"]["outer_radius"]


def test_misalignment_inputs_during_a_rub_are_the_coupling_force_at_the_shaft_angle():
    """Misalignment with both discs rubbing (550 rad/s): after each sample that ends in
    contact (the implicit contact fixed point carries the fault columns along), the
    simulator's fault inputs are faults.misalignment's force (its direct trigonometric
    form) at the shaft angle reached, x and y each in its own column."""
    p = apply_overrides(table1_params(), {"faults.misalignment.enabled": True})
    sim = Simulator(p, 550.0)
    sim.advance(400)
    P = len(sim.points)
    seen = 0
    for _ in range(200):
        blk = sim.advance(1)
        if not blk.contact[-1].any():
            continue
        want = misalignment_force(sim.params["faults"]["misalignment"],
                                  p["shaft"]["outer_radius"], sim.theta)[:, 0]
        assert sim.f[2 * P:2 * P + 2] == pytest.approx(want, rel=1e-9, abs=1e-9 * abs(want).max())
        seen += 1
    assert seen > 20


def test_enabling_and_disabling_a_fault_mid_run_carries_the_contact_inputs():
    """update_params switching misalignment on while both discs rub: the input vector
    grows by the fault's two columns, the contact columns (forces and their rates) carry
    over unchanged, the new columns are faults.misalignment's force at the shaft angle
    (direct form) with rate 0; switching it off shrinks it back, the contact columns
    again carried."""
    sim = Simulator(table1_params(), 550.0)
    sim.advance(400)
    for _ in range(300):            # to a sample that ends in contact
        if sim.advance(1).contact[-1].any():
            break
    mc = 2 * len(sim.points)
    assert sim.f.shape == (mc,) and np.any(sim.f != 0) and np.any(sim._fdot != 0)
    f0, fdot0 = sim.f.copy(), sim._fdot.copy()
    sim.update_params({"faults.misalignment.enabled": True})
    want = misalignment_force(sim.params["faults"]["misalignment"],
                              sim.params["shaft"]["outer_radius"], sim.theta)[:, 0]
    assert sim.f.shape == sim._fdot.shape == (mc + 2,)
    assert np.array_equal(sim.f[:mc], f0) and np.array_equal(sim._fdot[:mc], fdot0)
    assert sim.f[mc:] == pytest.approx(want, rel=1e-9) and not sim._fdot[mc:].any()
    sim.advance(13)
    f1, fdot1 = sim.f[:mc].copy(), sim._fdot[:mc].copy()
    sim.update_params({"faults.misalignment.enabled": False})
    assert sim.f.shape == sim._fdot.shape == (mc,)
    assert np.array_equal(sim.f, f1) and np.array_equal(sim._fdot, fdot1)


def test_two_onsets_each_act_at_their_own_sample():
    """Misalignment from sample 300 and a crack from sample 700: up to sample 700 the run
    is, bit for bit, the one with the misalignment alone (its onset not delayed to the
    later one's), and it differs from the fault-free run from sample 301 on; after 700
    the crack acts too."""
    base = apply_overrides(table1_params(), NO_CONTACT)
    mis = {"faults.misalignment.enabled": True, "faults.misalignment.onset_time": 0.03}
    both = {**mis, "faults.crack.enabled": True, "faults.crack.onset_time": 0.07,
            "faults.crack.depth_ratio": 0.4}
    a = Simulator(apply_overrides(base, both), 300.0).advance(1000).probes
    b = Simulator(apply_overrides(base, mis), 300.0).advance(1000).probes
    plain = Simulator(base, 300.0).advance(1000).probes
    assert np.array_equal(a[:700], b[:700])
    assert np.array_equal(a[:300], plain[:300]) and not np.array_equal(a[300:310], plain[300:310])
    assert not np.allclose(a[750:], b[750:], rtol=0, atol=1e-7)
