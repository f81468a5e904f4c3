"""What the diagnosis says: result types of one window (per disc and rotor level).

Formatting for ``/diagnostics`` is in :mod:`.status`.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from rotor_rub_sim.signals.classify import Classification

from .status import status_values

LEVEL_OK, LEVEL_WARN, LEVEL_ERROR = 0, 1, 2


@dataclass(frozen=True)
class OrderFigures:
    """One synchronous order of a disc: amplitudes (µm) and phase lags (deg, 0..360)
    from the keyphasor mark to the positive peak of x and y (NaN if unreferenced)."""

    order: float
    amplitude_x: float
    amplitude_y: float
    phase_x: float
    phase_y: float


@dataclass(frozen=True)
class SpectralLine:
    """A non-synchronous line: frequency (Hz), order, amplitude (µm), channel (x/y)."""

    frequency_hz: float
    order: float
    amplitude: float
    channel: str


@dataclass
class DiscDiagnosis:
    """Everything the engine says about one disc over the window."""

    disc: str
    analysed: bool = False
    orders: dict = field(default_factory=dict)          # name -> OrderFigures
    lines: list = field(default_factory=list)           # [SpectralLine], strongest first
    spectrum: dict = field(default_factory=dict)        # contract spectrum fields -> arrays
    forward_1x: float = math.nan                        # µm, full spectrum at +1X
    backward_1x: float = math.nan                       # µm, full spectrum at -1X
    backward_harmonic_ratio: float = math.nan           # sqrt(B2² + B3²) / F1
    harmonic_ratio: float = math.nan                    # sqrt(2X² + 3X²) / 1X (y)
    subharmonic_ratio: float = math.nan                 # sqrt(½X² + ⅓X²) / 1X (y)
    orbit: dict = field(default_factory=dict)           # orbit-shape features
    vectors: dict = field(default_factory=dict)         # order -> (X, Y) complex µm
    raw_vectors: dict = field(default_factory=dict)     # the same before slow-roll compensation
    whirl: dict = field(default_factory=dict)           # order -> (forward, backward) µm
    ratio_2x: float = math.nan                          # (F2 + B2) / (F1 + B1)
    ratio_3x: float = math.nan                          # (F3 + B3) / (F1 + B1)
    reverse_fraction: float = math.nan                  # (B2 + B3) / (F2 + B2 + F3 + B3)
    ellipticity_1x: float = math.nan                    # B1 / F1
    subsync: dict | None = None                         # sub-synchronous whirl line
    probes: dict = field(default_factory=dict)          # probe -> transducer ProbeCheck
    baseline: dict = field(default_factory=dict)        # comparison with the baseline
    findings: list = field(default_factory=list)        # [Finding] of this window
    fault: str = "unknown"                              # class of this window
    verdict: str = "unknown"                            # persistent class (k windows)
    verdict_confidence: float = 0.0
    verdict_evidence: list = field(default_factory=list)
    pending: str = ""                                   # "class k/n" not yet confirmed
    poincare_t: np.ndarray = field(default_factory=lambda: np.zeros(0))
    poincare_x: np.ndarray = field(default_factory=lambda: np.zeros(0))
    poincare_y: np.ndarray = field(default_factory=lambda: np.zeros(0))
    motion: Classification = field(
        default_factory=lambda: Classification("unknown", None, 0.0, {"reason": "no data"}))
    steady: bool = True
    dc_significant: bool = False                        # |mean y| above 5 sigma of its noise
    centre_noise_um: float = math.inf                   # 5 sigma of a window mean, µm
    bad_samples: int = 0
    rub: bool = False
    rub_possible: bool = False                          # lifted towards its point by a rub
    rub_confidence: float = 0.0
    rub_evidence: list = field(default_factory=list)
    level: int = LEVEL_WARN
    message: str = "no data"


@dataclass
class RubDiagnosis:
    """Rotor-level rub verdict: suspected?, at which discs, confidence, evidence."""

    suspected: bool = False
    discs: tuple = ()
    confidence: float = 0.0
    evidence: list = field(default_factory=list)
    location_certain: bool = True


@dataclass
class DiagnosisResult:
    """One evaluation of the window (see :meth:`DiagnosisEngine.result`).

    ``status``: ``ok`` (full window), ``filling`` (analysed on fewer than
    ``window_revolutions``, or too few to analyse: then ``discs`` are empty
    shells), ``no data`` or ``error``. Times in s of the probe clock.
    """

    status: str
    t_start: float = math.nan
    t_end: float = math.nan
    revolutions: int = 0
    target_revolutions: int = 0
    n_samples: int = 0
    sample_rate: float = math.nan
    speed: float = math.nan
    sampling: str = "none"
    flags: list = field(default_factory=list)
    discs: dict = field(default_factory=dict)
    rub: RubDiagnosis = field(default_factory=RubDiagnosis)
    counters: dict = field(default_factory=dict)
    last_block_wall: float | None = None     # time.monotonic() when the newest block arrived
    t_last_sample: float = math.nan          # newest buffered sample, s (probe clock)
    compute_s: float = 0.0
    window_rub: RubDiagnosis | None = None   # the rub of this window alone (before persistence)

    @property
    def stamp_ns(self) -> int:
        """Stamp for the outputs: the window's last sample time, ns (0 if none)."""
        return int(round(self.t_end * 1e9)) if math.isfinite(self.t_end) else 0

    def statuses(self, hardware_id: str = "rotor_diagnosis", name_prefix: str = "") -> list[dict]:
        """One diagnostic status per disc ({name, hardware_id, level, message, values})
        for :func:`rotor_rub_sim.wire.messages.encode_diagnostics`."""
        prefix = name_prefix or f"{hardware_id}: "
        return [{"name": prefix + disc, "hardware_id": hardware_id, "level": d.level,
                 "message": d.message, "values": status_values(self, d)}
                for disc, d in self.discs.items()]
