"""Settings of the live diagnosis: one table of parameter-schema rows
(:class:`rotor_rub_sim.core.schema.Spec`), from which both the engine's
:class:`DiagnosisConfig` (defaults, sanitising) and the ``rotor_diagnosis`` node's ROS
parameters (descriptors, ranges, docs, the check of an update) are derived.

:data:`SETTINGS` holds every row; :data:`ENGINE_SETTINGS` are the fields of
:class:`DiagnosisConfig`, :data:`NODE_ONLY` the node's own (pacing, files,
subscriptions) and :data:`ENGINE_ONLY` the engine fields the node does not expose.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, fields

import numpy as np

from rotor_rub_sim.core.schema import ParamError, Spec, validate_value
from rotor_rub_sim.core.slots import DISC_PROBE_COLUMNS, PROBE_CHANNELS

TWO_PI = 2.0 * math.pi
UM = 1e6
#: probe channels the engine uses, in the contract's field names; columns of ``probes``
DISC_CHANNELS = {"compressor": ("x_compressor", "y_compressor"),
                 "turbine": ("x_turbine", "y_turbine")}
DISCS = tuple(DISC_CHANNELS)
CHANNELS = tuple(c for pair in DISC_CHANNELS.values() for c in pair)
#: columns of the simulator's 8-channel probe array used for the 4 channels above
PROBE8_COLUMNS = tuple(c for disc in DISC_CHANNELS for c in DISC_PROBE_COLUMNS[disc])
assert tuple(PROBE_CHANNELS[c] for c in PROBE8_COLUMNS) == CHANNELS
#: synchronous orders extracted (name -> order)
ORDERS = {"1X": 1.0, "2X": 2.0, "3X": 3.0, "1/2X": 0.5, "1/3X": 1.0 / 3.0}

# Fixed constants (not tuning knobs; see docs/diagnosis.md "Thresholds and why").
SIGNIFICANCE = 5.0        # an order or line counts only above 5 sigma of its noise estimate
NOISE_TOL_FACTOR = 2.0    # classifier abs_tol = 2 x noise floor per coordinate (one point)
GAP_FACTOR = 1.5          # next sample later than 1.5 sample periods: a gap
CLOCK_RESET_S = 1.0       # a block older than the newest sample by more than this: clock reset
LOWPASS_ORDER = 12.0      # orbit shape, lines, spectral vote: on x, y low-passed at 12X ...
DECIMATE_MARGIN = 2.5     # ... and decimated to >= 2.5 x that cutoff (docs: "Performance")
TOP_BAND = 0.1            # "near the top": within the upper 10 % of the y range
NON1T_CONFIDENCE = 0.5    # a non-1T motion type counts as rub evidence above this confidence
STEADY_DRIFT = 0.05       # Poincaré mean moving by > 5 % of the orbit between halves: not steady
MAX_BAD_FRACTION = 0.05   # more invalid samples than this in the window: no diagnosis
LINE_GUARD_BINS = 4       # bins around every k/1, k/2, k/3 order excluded from non-sync lines
LINE_DYNAMIC_RANGE = 1e-3  # lines below 1e-3 of the channel's largest bin (Hann leakage) ignored
KEY_SPLINE_HALF_WIDTH = 12  # samples either side of a mark fed to the keyphasor spline


#: the engine's settings: DiagnosisConfig's fields, in the node's declaration order
ENGINE_SETTINGS = (
    Spec("window_revolutions", "int", 120, "rev", 4, 10_000,
         doc="revolutions in the sliding analysis window"),
    Spec("min_revolutions", "int", 16, "rev", 2, 10_000,
         doc="fewest revolutions analysed while the window fills"),
    Spec("settle_revolutions", "int", 10, "rev", 0, 10_000,
         doc="revolutions discarded after a speed change (the step's transient)"),
    Spec("noise_floor", "float", 0.5e-6, "m", 0.0, 1e-3,
         doc="probe noise RMS: significance of spectral figures and the classifier's abs_tol"),
    Spec("harmonic_threshold", "float", 0.001, "1", 1e-6, 10.0,
         doc="rub evidence: sqrt(2X^2+3X^2)/1X of a disc's y probe (and backward 2X/3X over "
             "forward 1X) above this"),
    Spec("subharmonic_threshold", "float", 0.01, "1", 1e-6, 10.0,
         doc="rub evidence: sqrt(1/2X^2+1/3X^2)/1X above this"),
    Spec("dc_shift_threshold", "float", 0.002, "1", 1e-6, 10.0,
         doc="rub evidence and location: mean y below the static position by more than this "
             "fraction of 1X"),
    Spec("force_threshold", "float", 0.05, "N", 0.0, 1e6,
         doc="rub evidence and location with location_model 'rotor': estimated mean contact force "
             "above this"),
    Spec("speed_tolerance", "float", 0.01, "1", 1e-6, 0.5,
         doc="relative speed change that restarts the window"),
    Spec("max_displacement", "float", 0.005, "m", 1e-9, 1.0,
         doc="|sample| above this is out of the probe range (invalid)"),
    Spec("spectrum_max_order", "float", 10.0, "1", 1.0, 1000.0,
         doc="published spectra stop at this order"),
    Spec("n_lines", "int", 5, "", 0, 50, doc="non-synchronous lines reported per disc"),
    Spec("max_bad_run", "int", 5, "samples", 0, 10_000,
         doc="longer runs of invalid samples restart the window; shorter ones are interpolated"),
    Spec("max_buffer_s", "float", 20.0, "s", 0.1, 3600.0,
         doc="longest history kept (speed unknown)"),
    # fault classes (docs/diagnosis.md, "Decision: fault classes per disc")
    Spec("persistence_windows", "int", 3, "", 1, 100,
         doc="a new verdict must hold for this many consecutive evaluations of new data before it "
             "is reported"),
    Spec("rub_symptoms", "int", 2, "", 1, 5,
         doc="symptom families a rub needs (one of them position or period-n); 1 raises a rub on "
             "any single symptom"),
    Spec("forward_2x_threshold", "float", 0.05, "1", 1e-6, 10.0,
         doc="misalignment / crack evidence: 2X over 1X of the orbit above this, forward-dominant"),
    Spec("reverse_fraction", "float", 0.25, "1", 0.0, 0.5,
         doc="2X/3X whirl with more than this fraction backward is impact-like (rub); less is "
             "forward (misalignment, crack)"),
    Spec("preload_threshold", "float", 0.1, "1", 1e-6, 100.0,
         doc="misalignment evidence: orbit centre moved from its reference (baseline or probe "
             "zero) by more than this of 1X"),
    Spec("ellipticity_threshold", "float", 0.5, "1", 0.0, 1.0,
         doc="misalignment evidence: backward over forward 1X (a preloaded, flattened orbit) above"
             " this"),
    Spec("subsync_threshold", "float", 0.05, "1", 1e-6, 100.0,
         doc="fluid-induced instability: a forward sub-synchronous line at 0.35-0.52X, not 1/2X, "
             "above this fraction of 1X"),
    Spec("critical_speed", "float", 0.0, "rad/s", 0.0, 1e6,
         doc="first critical speed if known (0: unknown): a forward 2X near half of it points to a"
             " crack"),
    # baselines (docs/diagnosis.md, "Baselines and slow roll")
    Spec("baseline_band", "float", 0.05, "1", 0.001, 1.0,
         doc="relative width of a baseline speed band"),
    Spec("vector_change_amplitude", "float", 0.25, "1", 0.001, 100.0,
         doc="acceptance region of the 1X / 2X vectors: relative amplitude change from the "
             "baseline"),
    Spec("vector_change_phase", "float", 30.0, "deg", 0.1, 180.0,
         doc="acceptance region of the 1X / 2X vectors: phase change from the baseline"),
    # transducer validation (docs/diagnosis.md, "Transducer validation")
    Spec("gap_limit", "float", 2.5e-3, "m", 1e-9, 1.0,
         doc="OK limits: a probe whose mean reading is further than this from its zero is faulty"),
    Spec("stuck_samples", "int", 20, "samples", 2, 1_000_000,
         doc="this many identical readings in a row: the probe is stuck"),
    Spec("drift_threshold", "float", 0.03, "1", 0.0001, 100.0,
         doc="a probe offset moving linearly by more than this fraction of its orbit over the "
             "window, the orbit unchanged: drift"),
    Spec("probe_memory_s", "float", 5.0, "s", 0.0, 3600.0,
         doc="dropouts of the last this many seconds count against the probe (across window "
             "restarts)"),
)
#: the engine settings the node does not expose (fixed at their defaults there)
ENGINE_ONLY = ("settle_revolutions", "max_buffer_s")
#: the node's own parameters (pacing, files, subscriptions)
NODE_ONLY = (
    Spec("publish_rate", "float", 2.0, "Hz", 0.01, 100.0, doc="results per second (steady clock)"),
    Spec("location_model", "str", "rotor", choices=("rotor", "centre_shift"),
         doc="'rotor': locate the rub from the mean contact force at each convex point (discs' "
             "mean y through the static compliance of the rotor in rotor_params_file); "
             "'centre_shift': from the centre shifts alone"),
    Spec("rotor_params_file", "str", "",
         doc="rotor parameter YAML of location_model 'rotor' ('' = the package's default rotor, "
             "the one rotor_sim runs)"),
    Spec("baseline_file", "str", "",
         doc="JSON file of the baselines and slow-roll vectors: loaded at start, written by the "
             "capture services ('' = in memory)"),
    Spec("stale_timeout", "float", 2.0, "s", 0.01, 3600.0,
         doc="no probe data for this long (steady clock): WARN 'stale'"),
    Spec("speed_topic", "str", "auto", choices=("auto", "always"),
         doc="'auto': subscribe to the speed topic only while the keyphasor is missing (it is "
             "redundant otherwise); 'always'"),
)
#: every row of the diagnosis, engine and node
SETTINGS = ENGINE_SETTINGS + NODE_ONLY
SETTING = {s.path: s for s in SETTINGS}


def sanitise(spec: Spec, value):
    """``value`` forced into the row's range (the default if it is not a number, not
    finite or not one of the choices); never raises. The engine is fed by code, not only
    by the node's checked parameters, and must keep running."""
    if spec.kind == "str":
        ok = isinstance(value, str) and (not spec.choices or value in spec.choices)
        return value if ok else spec.default
    try:
        v = float(value)
    except (TypeError, ValueError):
        return spec.default
    if not math.isfinite(v):
        return spec.default
    lo = -math.inf if spec.low is None else spec.low
    hi = math.inf if spec.high is None else spec.high
    v = min(max(v, lo), hi)
    return int(v) if spec.kind == "int" else v


def check(spec: Spec, value) -> str | None:
    """The schema's one line naming the setting and what is allowed, if ``value`` is not
    (ints are accepted for floats), else None."""
    if spec.kind == "float" and isinstance(value, int) and not isinstance(value, bool):
        value = float(value)
    try:
        validate_value(spec, value)
    except ParamError as exc:
        return str(exc)
    return None


def _default(name: str):
    return SETTING[name].default


def is_parameter(spec: Spec) -> bool:
    """The row is a ROS parameter of the node."""
    return spec.path not in ENGINE_ONLY


@dataclass(frozen=True)
class DiagnosisConfig:
    """Settings of the engine (defaults, ranges and docs in :data:`SETTINGS`; the node
    exposes each ``parameter`` row as a ROS parameter).

    ``compliance`` is not a table row: the static compliance of the rotor between the y
    DOFs of the compressor and turbine discs, ((c_cc, c_ct), (c_tc, c_tt)) in m/N
    (``RotorModel.disc_y_compliance``), or None. Given it, the mean normal force at each
    convex point follows from the discs' mean y (exact for a periodic steady state:
    K mean(u) = mean(f), the unbalance has no mean), and a point whose force exceeds
    ``force_threshold`` is rub evidence and locates the rub there; without it, or when no
    force is significant, the centre-shift rule locates it.

    ``receptance`` is not a table row either: a callable (running speed, angular frequency,
    both rad/s) -> the rotor's (4, 4) complex receptance between the discs' x, y DOFs
    (compressor x, y, turbine x, y; ``core.frequency.disc_receptance``), or None. Given it
    with the compliance, the discs' 2X (less the baseline band's) is inverted to 2X forces
    and the impact harmonics count for a rub only if every disc with a mean contact force
    has a contact pulse's 2X (``faults.rub.contact_2x``).

    ``coupling`` is not a table row either: a callable (running speed, angular frequency)
    -> the (4, 2) complex response of the discs' x, y DOFs to a unit force pair (x, y)
    across the rotor's coupling (``core.frequency.coupling_receptance``), or None. Given
    it with the compliance and the receptance, a coupling's preload seen in the discs'
    mean positions (the two discs moved apart in its pattern) is taken out before the
    contact forces are read: the net push that no coupling makes decides the position
    symptom and the 2X contact forces left beside a rotating coupling 2X locate the rub
    (``faults.rub.coupled_reading``).

    ``crack`` is not a table row either: a callable (running speed, angular frequency)
    -> the (n_elements, 4, 2) complex response of the discs' x, y DOFs to a breathing
    crack's load (its tip vector, along x and along y) in each shaft element
    (``core.frequency.crack_receptance``), or None. Given it with the compliance and the
    receptance, a window whose discs' mean positions and 2X (less the band's) are, within
    the model's error and the noise, the response to a crack's loads in one element is a
    crack's, not a contact's: no position symptom, no impact harmonics
    (``faults.rub.crack_reading``).
    """

    window_revolutions: int = _default("window_revolutions")
    min_revolutions: int = _default("min_revolutions")
    settle_revolutions: int = _default("settle_revolutions")
    noise_floor: float = _default("noise_floor")
    harmonic_threshold: float = _default("harmonic_threshold")
    subharmonic_threshold: float = _default("subharmonic_threshold")
    dc_shift_threshold: float = _default("dc_shift_threshold")
    compliance: tuple | None = None
    receptance: object = None
    coupling: object = None
    crack: object = None
    force_threshold: float = _default("force_threshold")
    speed_tolerance: float = _default("speed_tolerance")
    max_displacement: float = _default("max_displacement")
    spectrum_max_order: float = _default("spectrum_max_order")
    n_lines: int = _default("n_lines")
    max_bad_run: int = _default("max_bad_run")
    max_buffer_s: float = _default("max_buffer_s")
    persistence_windows: int = _default("persistence_windows")
    rub_symptoms: int = _default("rub_symptoms")
    forward_2x_threshold: float = _default("forward_2x_threshold")
    reverse_fraction: float = _default("reverse_fraction")
    preload_threshold: float = _default("preload_threshold")
    ellipticity_threshold: float = _default("ellipticity_threshold")
    subsync_threshold: float = _default("subsync_threshold")
    critical_speed: float = _default("critical_speed")
    baseline_band: float = _default("baseline_band")
    vector_change_amplitude: float = _default("vector_change_amplitude")
    vector_change_phase: float = _default("vector_change_phase")
    gap_limit: float = _default("gap_limit")
    stuck_samples: int = _default("stuck_samples")
    drift_threshold: float = _default("drift_threshold")
    probe_memory_s: float = _default("probe_memory_s")

    def validated(self) -> "DiagnosisConfig":
        """A copy with every field forced into its range in :data:`SETTINGS` (never raises);
        ``min_revolutions`` at most ``window_revolutions``."""
        values = {}
        for f in fields(self):
            value = getattr(self, f.name)
            if f.name == "compliance":
                values[f.name] = _valid_compliance(value)
            elif f.name in ("receptance", "coupling", "crack"):
                values[f.name] = value if callable(value) else None
            else:
                values[f.name] = sanitise(SETTING[f.name], value)
        values["min_revolutions"] = min(values["min_revolutions"], values["window_revolutions"])
        return DiagnosisConfig(**values)


#: DiagnosisConfig's fields (the engine rows of SETTINGS plus ``compliance``,
#: ``receptance``, ``coupling`` and ``crack``)
ENGINE_FIELDS = tuple(f.name for f in fields(DiagnosisConfig))


def rotor_settings(model) -> dict:
    """The DiagnosisConfig fields that come from the rotor's model (a
    ``core.fe.RotorModel``; what ``location_model: rotor`` gives the engine): the static
    compliance between the discs' y DOFs, the disc receptance, the coupling's receptance
    and the crack receptance of every shaft element (``core.frequency``) as functions of
    (speed, frequency)."""
    from rotor_rub_sim.core.frequency import coupling_receptance_of, crack_receptance_of, \
        receptance_of
    return {"compliance": tuple(map(tuple, model.disc_y_compliance())),
            "receptance": receptance_of(model), "coupling": coupling_receptance_of(model),
            "crack": crack_receptance_of(model)}


def _valid_compliance(value) -> tuple | None:
    """A finite, invertible 2x2 compliance as nested tuples, else None (never raises)."""
    if value is None:
        return None
    try:
        c = np.asarray(value, dtype=float).reshape(2, 2)
        if not np.all(np.isfinite(c)) or abs(np.linalg.det(c)) < 1e-300:
            return None
    except (TypeError, ValueError):
        return None
    return tuple(tuple(float(v) for v in row) for row in c)
