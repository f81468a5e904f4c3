"""The rig-fault cases of the diagnosis evaluation (issue 13): the rig's own faults and
transducer effects (``faults.*`` and ``transducers.*`` parameters, docs/faults.md), alone
and with rub, on twelve rotors, with their ground truth from the core's labels.

A case's ``rig_faults`` is a mapping of dotted ``faults.*`` / ``transducers.*``
overrides (validated by the parameter schema), or ``{"fault": NAME, ...}`` naming an
entry of :data:`RIG_FAULTS` with its ``level`` (0 or 1: the smaller or larger amplitude);
``cross_coupling`` sizes its speed coefficient from the rotor's own stability onset
(:func:`rotor_rub_sim.core.modal.stability_onset`) so that the case speed lies just past
it. Ground truth per disc (:func:`truth_classes`): a transducer effect on one of the
disc's probes (:func:`rotor_rub_sim.core.labels.active_faults`, probe_runout excepted:
shaft-locked and in the baseline, see below) = "transducer fault"; else rub where the
contact flags say; else the machine fault of the labels (misalignment, crack,
cross_coupling past its onset = "fluid-induced instability", unbalance_change =
"unbalance") on both discs (a shaft or a stage fault moves both); else healthy.
Glitches and dropouts come at random (Poisson) instants: such an effect is a fault of
the probe only once it has produced an event within the engine's probe memory
(``probe_memory_s``) before the end of the analysed window; before that the probe reads
true and the case is scored as without it (the report counts these cases).

The engine gets a healthy baseline of the case's speed band, as a condition-monitoring
engineer takes one on the new machine: the same rotor at the same speed with its
clearances open (no rub), no machine fault, its probe runout (the shaft's own), and the
case's probe noise, captured after settling (:func:`baseline_store`).
"""
from __future__ import annotations

import functools
import math

import numpy as np

from rotor_rub_sim.core.fe import RotorModel
from rotor_rub_sim.core.labels import active_faults
from rotor_rub_sim.core.modal import critical_speeds, stability_onset

DISCS = ("compressor", "turbine")
#: the probe the transducer cases act on, alternating between the discs by case
TRANSDUCER_PROBES = ("y_compressor", "x_turbine")
_P = "transducers.probes.{probe}."
#: name -> (level 0 overrides, level 1 overrides); "{probe}" filled per case
RIG_FAULTS = {
    "misalignment": (
        {"faults.misalignment.enabled": True, "faults.misalignment.offset_x": 5e-5,
         "faults.misalignment.offset_y": 5e-5, "faults.misalignment.angle": 0.02},
        {"faults.misalignment.enabled": True}),        # the schema's 0.2 mm, 5 deg
    "crack": ({"faults.crack.enabled": True, "faults.crack.depth_ratio": 0.2},
              {"faults.crack.enabled": True, "faults.crack.depth_ratio": 0.4}),
    "cross_coupling": ({"faults.cross_coupling.enabled": True},
                       {"faults.cross_coupling.enabled": True}),
    "unbalance_step": (
        {"faults.unbalance_step.enabled": True, "faults.unbalance_step.disc": "turbine",
         "faults.unbalance_step.phase": 1.5},
        {"faults.unbalance_step.enabled": True, "faults.unbalance_step.disc": "compressor",
         "faults.unbalance_step.phase": 3.0}),
    "runout": (
        {"transducers.stations.compressor.runout.mechanical": [2e-6, 1e-6],
         "transducers.stations.turbine.runout.mechanical": [2e-6, 1e-6]},
        {"transducers.stations.compressor.runout.electrical": [3e-6, 2e-6, 1e-6],
         "transducers.stations.turbine.runout.notch_depth": 1e-5}),
    # a thermal drift of the gap during the analysed window (time constant of seconds),
    # and a gap far outside the OK limits (a loose probe)
    "drift": ({_P + "drift": 2e-4, _P + "drift_time_constant": 5.0},
              {_P + "gap_offset": 1.5e-3, _P + "drift": 1.5e-3, _P + "drift_time_constant": 1.0}),
    "spike": ({_P + "glitch_rate": 0.5, _P + "glitch_amplitude": 1e-4},
              {_P + "glitch_rate": 3.0, _P + "glitch_amplitude": 5e-5}),
    "dropout": ({_P + "dropout_rate": 0.5, _P + "dropout_duration": 0.005},
                {_P + "dropout_rate": 2.0, _P + "dropout_duration": 0.02}),
    "stuck": ({_P + "failed": True, _P + "failure_mode": "stuck"},) * 2,
    "zeros": ({_P + "failed": True, _P + "failure_mode": "zero"},) * 2,
    "failed probe": ({_P + "failed": True, _P + "failure_mode": "missing"},) * 2,
}
#: the eccentricity factor of the unbalance step per level (of the disc's own)
STEP_FACTOR = (2.0, 3.0)
#: the case speed of a cross-coupling case: the first critical / this (oil-whirl ratio)
WHIRL_RATIO = 0.45
#: ... and the onset placed at this fraction of the case speed, per level (just past it)
ONSET_FRACTION = (0.95, 0.85)
#: the disturbance that starts a self-excited whirl (m, largest translation of its mode)
KICK = 5.0e-6
MACHINE_CLASS = {"misalignment": "misalignment", "crack": "crack",
                 "cross_coupling": "fluid-induced instability",
                 "unbalance_change": "unbalance"}
NOT_A_FAULT = ("unbalance", "rub", "probe_runout")


def check_rig_faults(spec) -> None:
    """ValueError naming the field when ``spec`` is not a rig-fault spec."""
    if not isinstance(spec, dict):
        raise ValueError(f"case rig_faults = {spec!r}: a mapping")
    if "fault" in spec:
        if spec["fault"] not in RIG_FAULTS:
            raise ValueError(f"case rig_faults.fault = {spec['fault']!r}: one of "
                             f"{', '.join(RIG_FAULTS)}")
        if spec.get("level", 0) not in (0, 1):
            raise ValueError(f"case rig_faults.level = {spec.get('level')!r}: 0 or 1")
        if spec.get("probe", TRANSDUCER_PROBES[0]) not in _probe_names():
            raise ValueError(f"case rig_faults.probe = {spec.get('probe')!r}: one of "
                             f"{', '.join(_probe_names())}")
        extra = set(spec) - {"fault", "level", "probe"}
        if extra:
            raise ValueError(f"case rig_faults field(s) {', '.join(sorted(extra))}: "
                             "allowed fault, level, probe")
        return
    bad = [k for k in spec if not str(k).startswith(("faults.", "transducers."))]
    if bad:
        raise ValueError(f"case rig_faults key(s) {', '.join(bad)}: faults.* or "
                         "transducers.* parameters")


def _probe_names():
    from rotor_rub_sim.core.transducers import PROBES
    return PROBES


def overrides(spec: dict, params: dict, speed: float) -> dict:
    """The dotted parameter overrides of a rig-fault spec on ``params`` at ``speed``."""
    if "fault" not in spec:
        return dict(spec)
    name, level = spec["fault"], int(spec.get("level", 0))
    probe = spec.get("probe", TRANSDUCER_PROBES[0])
    out = {k.replace("{probe}", probe): v for k, v in RIG_FAULTS[name][level].items()}
    if name == "unbalance_step":
        disc = out["faults.unbalance_step.disc"]
        out["faults.unbalance_step.eccentricity"] = (
            STEP_FACTOR[level] * float(params["discs"][disc]["eccentricity"]))
    if name == "cross_coupling":
        out["faults.cross_coupling.speed_coefficient"] = whirl_coefficient(
            params, speed, ONSET_FRACTION[level])
    return out


def whirl_coefficient(params: dict, speed: float, fraction: float = ONSET_FRACTION[0]
                      ) -> float:
    """The cross-coupling speed coefficient (N s/m) whose stability onset is
    ``fraction * speed`` on this rotor (the onset scales as 1 / coefficient)."""
    from rotor_rub_sim.core.params import apply_overrides
    key = "faults.cross_coupling."
    target = fraction * speed
    coef = 1.0e3
    for _ in range(6):
        p = apply_overrides(params, {key + "enabled": True, key + "speed_coefficient": coef})
        onset = stability_onset(RotorModel.from_params(p), 0.2 * target, 5.0 * target)
        if onset is None:
            coef *= 3.0
            continue
        if abs(onset / target - 1.0) < 2e-3:
            break
        coef *= onset / target
    return float(coef)


def whirl_speed(params: dict) -> float:
    """A cross-coupling case's speed: the frequency of the mode the cross coupling
    destabilises over the oil-whirl ratio (fixed point from the first critical)."""
    from rotor_rub_sim.core.modal import growth_rate
    from rotor_rub_sim.core.params import apply_overrides
    speed = float(critical_speeds(RotorModel.from_params(params), n=1)[0]) / WHIRL_RATIO
    key = "faults.cross_coupling."
    for _ in range(4):
        p = apply_overrides(params, {key + "enabled": True,
                                     key + "speed_coefficient": whirl_coefficient(params, speed)})
        mode = growth_rate(RotorModel.from_params(p), speed)[1]
        speed = mode.frequency / WHIRL_RATIO
    return float(speed)


def whirl_kick(sim, amplitude: float = KICK) -> None:
    """Start the self-excited whirl: add the least stable mode's shape (largest
    translation ``amplitude`` m) to the settled displacements, as a disturbance would
    (the simulator otherwise starts on the exact unbalance orbit, and a mode growing
    from round-off would need minutes to be seen)."""
    from rotor_rub_sim.core.modal import growth_rate
    n = sim.model.ndof
    shape = np.real(growth_rate(sim.model, sim.speed)[1].shape)
    scale = amplitude / max(float(np.abs(shape).max()), 1e-300)
    sim.set_state(sim.z[:n] + scale * shape, sim.z[n:2 * n].copy())


#: transducer effects of random events: a fault of the probe only once an event happened
POISSON_KINDS = ("probe_glitches", "probe_dropouts")


def truth_classes(params: dict, t: float, contact: list[bool], speed: float,
                  events: dict | None = None, memory_s: float = math.inf) -> dict:
    """{disc: class} of the ground truth at ``t`` (see the module's docstring). With
    ``events`` (probe -> sample times of its glitches / dropped samples, from
    :class:`measured_probes`), a glitch or dropout effect counts only if it produced an
    event in the ``memory_s`` before ``t``: a probe whose random fault has not shown yet
    reads true, and no method could tell (the engine's own memory of dropouts and
    spikes, ``probe_memory_s``, is the same span)."""
    labels = active_faults(params, t)
    if events is not None:
        labels = [f for f in labels if f["kind"] not in POISSON_KINDS
                  or any(t - memory_s <= e <= t for e in events.get(f["location"], ()))]
    probe_disc = {f"{a}_{d}": d for d in DISCS for a in "xy"}
    machine = None
    for f in labels:
        kind = f["kind"]
        if kind == "cross_coupling" and not _unstable(params, speed):
            continue
        if kind in MACHINE_CLASS:
            machine = machine or MACHINE_CLASS[kind]
    out = {}
    for j, disc in enumerate(DISCS):
        transducer = any(f["kind"].startswith("probe_") and f["kind"] not in NOT_A_FAULT
                         and probe_disc.get(f["location"]) == disc for f in labels)
        out[disc] = ("transducer fault" if transducer else "rub" if contact[j]
                     else machine or "healthy")
    return out


def _unstable(params: dict, speed: float) -> bool:
    from rotor_rub_sim.core.modal import growth_rate
    return growth_rate(RotorModel.from_params(params), speed)[0] > 0


@functools.lru_cache(maxsize=64)
def _baseline_cached(key: str):
    import json
    return _capture(**json.loads(key))


def baseline_store(params: dict, speed: float, noise: float, seed: int, window: int):
    """A BaselineStore with the healthy baseline of this rotor at ``speed`` (cached per
    process: the cases of one rotor and speed share it)."""
    import json
    healthy = _healthy(params)
    return _baseline_cached(json.dumps({"params": healthy, "speed": speed, "noise": noise,
                                        "seed": seed, "window": window}, sort_keys=True,
                                       default=float))


def _healthy(params: dict) -> dict:
    """The new machine: clearances open, no machine fault, no transducer effect but the
    shaft's runout."""
    import copy
    from rotor_rub_sim.core.transducers import default_transducers
    p = copy.deepcopy(params)
    for cp in p["contact"]["convex_points"]:
        cp["clearance"] = 1.0e-3
    for g in p.get("faults", {}).values():
        g["enabled"] = False
    tr = default_transducers()
    tr["stations"] = copy.deepcopy(params["transducers"]["stations"])
    tr["seed"] = params["transducers"]["seed"]
    p["transducers"] = tr
    return p


class measured_probes:
    """What the probes read (core.transducers: the case's effects and probe noise, as
    the sim node publishes them), in the form ``feed_block`` takes as its noise.
    ``events``: probe -> sample times of the glitches and dropped samples its Poisson
    effects produced (a glitch: the reading off the true one by half the glitch
    amplitude or more; a dropout: a non-finite reading), for :func:`truth_classes`."""

    def __init__(self, params: dict, noise):
        from rotor_rub_sim.core.transducers import PROBES, Transducers
        from .diagnosis_eval import SAMPLE_RATE
        self.transducers = Transducers(params["transducers"], SAMPLE_RATE, noise)
        self._block = None
        probes = params["transducers"]["probes"]
        self._glitch = np.array([0.5 * probes[p]["glitch_amplitude"] if probes[p]["glitch_rate"]
                                 else np.inf for p in PROBES])
        self._names = PROBES
        self.events = {p: [] for p in PROBES}

    def for_block(self, block):
        self._block = block
        return self

    def apply(self, true):
        out = self.transducers.apply(self._block.t, self._block.theta, true)
        hit = ~np.isfinite(out) | (np.abs(out - true) >= self._glitch)
        for j in np.flatnonzero(hit.any(axis=0)):
            self.events[self._names[j]].extend(self._block.t[hit[:, j]].tolist())
        return out


def _capture(params, speed, noise, seed, window):
    from rotor_rub_sim.core.params import apply_overrides
    from rotor_rub_sim.core.simulator import Simulator
    from rotor_rub_sim.diagnosis.baseline import BaselineStore
    from rotor_rub_sim.diagnosis.engine import DiagnosisConfig, DiagnosisEngine, feed_block
    from rotor_rub_sim.wire.frames import ProbeNoise
    from .diagnosis_eval import BLOCK, CLEAN_NOISE_FLOOR, SAMPLE_RATE, SETTLE_REVOLUTIONS
    params = apply_overrides(params, {})
    sim = Simulator(params, speed, SAMPLE_RATE)
    rev = 2 * math.pi / speed * SAMPLE_RATE
    sim.advance(int(round(SETTLE_REVOLUTIONS * rev)), record=False)
    engine = DiagnosisEngine(DiagnosisConfig(
        window_revolutions=window, noise_floor=noise if noise > 0 else CLEAN_NOISE_FLOOR))
    probes = measured_probes(params, ProbeNoise(noise, seed=seed + 7919))
    for _ in range(int(math.ceil(window * rev / BLOCK)) + 2):
        block = sim.advance(BLOCK)
        feed_block(engine, block, probes.for_block(block))
    store = BaselineStore()
    engine.baselines = store
    try:
        engine.capture_baseline()
    except ValueError as exc:      # the engine refuses the window: the case runs without
        store.refused = str(exc)   # a baseline, as the node would, and the row says why
    return store


def rig_grid(rotors, full: bool, window: int, roles: dict, configs=("no rub", "both"),
             speeds=(300.0, 500.0, 700.0), noise=(0.0, 0.5e-6)) -> list[dict]:
    """Cases of every rig fault (both levels), alone and with rub, on ``rotors``: the
    full product of speeds and noise levels when ``full``, else one speed and noise per
    case, turning through them (every combination still appears across the cases)."""
    from .diagnosis_eval import BASES, CONFIGS, PARAMETER_SETS
    from rotor_rub_sim.core.params import apply_overrides
    cases, i = [], 0
    faults = ("healthy",) + tuple(RIG_FAULTS)
    for rotor in rotors:
        base, pset = PARAMETER_SETS[rotor]
        params = apply_overrides(BASES[base](), pset)
        combos = [(s, n) for s in speeds for n in noise]
        for fault in faults:
            for level in ((0,) if fault in ("healthy", "stuck", "zeros", "failed probe")
                          else (0, 1)):
                for config in configs:
                    picks = combos if full else [combos[i % len(combos)]]
                    for speed, nz in picks:
                        if fault == "cross_coupling":
                            speed = round(whirl_speed(apply_overrides(
                                params, CONFIGS["no rub"])), 1)
                        spec = ({} if fault == "healthy" else
                                {"fault": fault, "level": level,
                                 "probe": TRANSDUCER_PROBES[i % 2]})
                        cases.append({"pset": rotor, "config": config, "speed": speed,
                                      "noise": nz, "seed": 1000 + i, "window": window,
                                      "rig_faults": spec, "role": roles[rotor],
                                      "name": f"{rotor}/{fault}{level}/{config}"})
                        i += 1
    return cases


__all__ = ["RIG_FAULTS", "baseline_store", "check_rig_faults", "overrides", "rig_grid",
           "truth_classes", "whirl_coefficient", "whirl_kick", "whirl_speed"]
