"""Settings of the live diagnosis: one table, from which both the engine's
:class:`DiagnosisConfig` (defaults, sanitising) and the ``rotor_diagnosis`` node's
ROS parameters (descriptors, ranges, docs) are derived.

Each row of :data:`SETTINGS` says what a setting is (kind, default, unit, range or
choices, one line of doc) and who reads it: ``engine`` rows are fields of
:class:`DiagnosisConfig`, ``node`` rows are ROS parameters only (pacing, the rotor
file); ``parameter`` False keeps an engine field off the node's parameters.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, fields

import numpy as np

TWO_PI = 2.0 * math.pi
UM = 1e6
#: probe channels the engine uses, in the contract's field names; columns of ``probes``
DISC_CHANNELS = {"compressor": ("x_compressor", "y_compressor"),
                 "turbine": ("x_turbine", "y_turbine")}
DISCS = tuple(DISC_CHANNELS)
CHANNELS = tuple(c for pair in DISC_CHANNELS.values() for c in pair)
#: columns of the simulator's 8-channel probe array used for the 4 channels above
PROBE8_COLUMNS = (0, 1, 6, 7)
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


@dataclass(frozen=True)
class Setting:
    """One row of the settings table (field names as the parameter schema's ``Spec``)."""

    path: str
    kind: str                  # "int", "float", "str"
    default: object
    unit: str
    doc: str
    low: float | None = None
    high: float | None = None
    choices: tuple = ()
    engine: bool = True        # a DiagnosisConfig field
    parameter: bool = True     # a ROS parameter of rotor_diagnosis


#: every setting of the diagnosis, engine and node (the order is the node's declaration order)
SETTINGS = (
    Setting("window_revolutions", "int", 120, "rev",
            "revolutions in the sliding analysis window", 4, 10_000),
    Setting("min_revolutions", "int", 16, "rev",
            "fewest revolutions analysed while the window fills", 2, 10_000),
    Setting("settle_revolutions", "int", 10, "rev",
            "revolutions discarded after a speed change (the step's transient)", 0, 10_000,
            parameter=False),
    Setting("publish_rate", "float", 2.0, "Hz", "results per second (steady clock)",
            0.01, 100.0, engine=False),
    Setting("noise_floor", "float", 0.5e-6, "m", "probe noise RMS: significance of spectral "
            "figures and the classifier's abs_tol", 0.0, 1e-3),
    Setting("harmonic_threshold", "float", 0.001, "1", "rub evidence: sqrt(2X^2+3X^2)/1X of "
            "a disc's y probe (and backward 2X/3X over forward 1X) above this", 1e-6, 10.0),
    Setting("subharmonic_threshold", "float", 0.01, "1", "rub evidence: "
            "sqrt(1/2X^2+1/3X^2)/1X above this", 1e-6, 10.0),
    Setting("dc_shift_threshold", "float", 0.002, "1", "rub evidence and location: mean y "
            "below the static position by more than this fraction of 1X", 1e-6, 10.0),
    Setting("location_model", "str", "rotor", "", "'rotor': locate the rub from the mean "
            "contact force at each convex point (discs' mean y through the static compliance "
            "of the rotor in rotor_params_file); 'centre_shift': from the centre shifts alone",
            choices=("rotor", "centre_shift"), engine=False),
    Setting("rotor_params_file", "str", "", "", "rotor parameter YAML of location_model "
            "'rotor' ('' = the package's default rotor, the one rotor_sim runs)", engine=False),
    Setting("force_threshold", "float", 0.05, "N", "rub evidence and location with "
            "location_model 'rotor': estimated mean contact force above this", 0.0, 1e6),
    Setting("speed_tolerance", "float", 0.01, "1", "relative speed change that restarts the "
            "window", 1e-6, 0.5),
    Setting("max_displacement", "float", 5e-3, "m", "|sample| above this is out of the probe "
            "range (invalid)", 1e-9, 1.0),
    Setting("spectrum_max_order", "float", 10.0, "1", "published spectra stop at this order",
            1.0, 1000.0),
    Setting("n_lines", "int", 5, "", "non-synchronous lines reported per disc", 0, 50),
    Setting("max_bad_run", "int", 5, "samples", "longer runs of invalid samples restart the "
            "window; shorter ones are interpolated", 0, 10_000),
    Setting("max_buffer_s", "float", 20.0, "s", "longest history kept (speed unknown)",
            0.1, 3600.0, parameter=False),
    # fault classes (docs/diagnosis.md, "Fault classes")
    Setting("persistence_windows", "int", 3, "", "a new verdict must hold for this many "
            "consecutive evaluations of new data before it is reported", 1, 100),
    Setting("rub_symptoms", "int", 2, "", "symptom families a rub needs (one of them "
            "position or period-n); 1 raises a rub on any single symptom", 1, 5),
    Setting("forward_2x_threshold", "float", 0.05, "1", "misalignment / crack evidence: 2X "
            "over 1X of the orbit above this, forward-dominant", 1e-6, 10.0),
    Setting("reverse_fraction", "float", 0.25, "1", "2X/3X whirl with more than this "
            "fraction backward is impact-like (rub); less is forward (misalignment, crack)",
            0.0, 0.5),
    Setting("preload_threshold", "float", 0.1, "1", "misalignment evidence: orbit centre "
            "moved from its reference (baseline or probe zero) by more than this of 1X",
            1e-6, 100.0),
    Setting("ellipticity_threshold", "float", 0.5, "1", "misalignment evidence: backward "
            "over forward 1X (a preloaded, flattened orbit) above this", 0.0, 1.0),
    Setting("subsync_threshold", "float", 0.05, "1", "fluid-induced instability: a forward "
            "sub-synchronous line at 0.35-0.52X, not 1/2X, above this fraction of 1X",
            1e-6, 100.0),
    Setting("critical_speed", "float", 0.0, "rad/s", "first critical speed if known (0: "
            "unknown): a forward 2X near half of it points to a crack", 0.0, 1e6),
    # baselines (docs/diagnosis.md, "Baselines")
    Setting("baseline_band", "float", 0.05, "1", "relative width of a baseline speed band",
            1e-3, 1.0),
    Setting("vector_change_amplitude", "float", 0.25, "1", "acceptance region of the 1X / "
            "2X vectors: relative amplitude change from the baseline", 1e-3, 100.0),
    Setting("vector_change_phase", "float", 30.0, "deg", "acceptance region of the 1X / 2X "
            "vectors: phase change from the baseline", 0.1, 180.0),
    Setting("baseline_file", "str", "", "", "JSON file of the baselines and slow-roll "
            "vectors: loaded at start, written by the capture services ('' = in memory)",
            engine=False),
    # transducer validation (docs/diagnosis.md, "Transducer validation")
    Setting("gap_limit", "float", 2.5e-3, "m", "OK limits: a probe whose mean reading is "
            "further than this from its zero is faulty", 1e-9, 1.0),
    Setting("stuck_samples", "int", 20, "samples", "this many identical readings in a row: "
            "the probe is stuck", 2, 1_000_000),
    Setting("drift_threshold", "float", 0.1, "1", "a probe offset moving linearly by more "
            "than this fraction of its orbit over the window, the orbit unchanged: drift",
            1e-4, 100.0),
    Setting("probe_memory_s", "float", 5.0, "s", "dropouts of the last this many seconds "
            "count against the probe (across window restarts)", 0.0, 3600.0),
    Setting("stale_timeout", "float", 2.0, "s", "no probe data for this long (steady clock): "
            "WARN 'stale'", 0.01, 3600.0, engine=False),
    Setting("speed_topic", "str", "auto", "", "'auto': subscribe to the speed topic only while "
            "the keyphasor is missing (it is redundant otherwise); 'always'",
            choices=("auto", "always"), engine=False),
)
SETTING = {s.path: s for s in SETTINGS}


def sanitise(setting: Setting, value):
    """``value`` forced into the setting's range (the default if it is not a number or not
    one of the choices); never raises."""
    if setting.kind == "str":
        if setting.choices and value not in setting.choices:
            return setting.default
        return value if isinstance(value, str) else setting.default
    try:
        v = float(value)
    except (TypeError, ValueError):
        return setting.default
    if not math.isfinite(v):
        return setting.default
    lo = -math.inf if setting.low is None else setting.low
    hi = math.inf if setting.high is None else setting.high
    v = min(max(v, lo), hi)
    return int(v) if setting.kind == "int" else v


def check(setting: Setting, value) -> str | None:
    """One line naming the setting and its allowed range if ``value`` is outside it."""
    if setting.kind == "str":
        if setting.choices and value not in setting.choices:
            return f"{setting.path} = {value!r}: one of {', '.join(map(repr, setting.choices))}"
        return None
    try:
        v = float(value)
    except (TypeError, ValueError):
        return f"{setting.path} = {value!r}: a number"
    if not (math.isfinite(v) and (setting.low is None or v >= setting.low)
            and (setting.high is None or v <= setting.high)):
        return f"{setting.path} = {value!r}: in [{setting.low:g}, {setting.high:g}]"
    return None


def _default(name: str):
    return SETTING[name].default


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
    """

    window_revolutions: int = _default("window_revolutions")
    min_revolutions: int = _default("min_revolutions")
    settle_revolutions: int = _default("settle_revolutions")
    noise_floor: float = _default("noise_floor")
    harmonic_threshold: float = _default("harmonic_threshold")
    subharmonic_threshold: float = _default("subharmonic_threshold")
    dc_shift_threshold: float = _default("dc_shift_threshold")
    compliance: tuple | None = None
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
            values[f.name] = (_valid_compliance(value) if f.name == "compliance"
                              else sanitise(SETTING[f.name], value))
        values["min_revolutions"] = min(values["min_revolutions"], values["window_revolutions"])
        return DiagnosisConfig(**values)


#: DiagnosisConfig's fields (the engine rows of SETTINGS plus ``compliance``)
ENGINE_FIELDS = tuple(f.name for f in fields(DiagnosisConfig))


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
