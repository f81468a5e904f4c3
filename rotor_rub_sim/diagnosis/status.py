"""The key/value pairs of a disc's ``/diagnostics`` status (keys in docs/diagnosis.md)."""
from __future__ import annotations

import math

import numpy as np

from .config import TWO_PI


def fmt(v, digits: int = 6) -> str:
    if isinstance(v, (bool, np.bool_)):
        return "true" if v else "false"
    if isinstance(v, (int, np.integer)):
        return str(int(v))
    try:
        f = float(v)
    except (TypeError, ValueError):
        return str(v)
    return "nan" if not math.isfinite(f) else f"{f:.{digits}g}"


def status_values(res, d) -> dict[str, str]:
    """The key/value pairs of a disc's /diagnostics status (keys in docs/diagnosis.md)."""
    v = {"status": res.status, "window_start_s": fmt(res.t_start, 10),
         "window_end_s": fmt(res.t_end, 10), "last_sample_s": fmt(res.t_last_sample, 10),
         "window_revolutions": fmt(res.revolutions),
         "target_revolutions": fmt(res.target_revolutions), "samples": fmt(res.n_samples),
         "sample_rate_hz": fmt(res.sample_rate), "speed_rad_s": fmt(res.speed),
         "running_frequency_hz": fmt(res.speed / TWO_PI if math.isfinite(res.speed) else math.nan),
         "sampling": res.sampling}
    for name, o in d.orders.items():
        key = name.replace("/", "_").replace("X", "x").lower()     # 1x, 2x, 1_2x, 1_3x
        v[f"amp_{key}_x_um"] = fmt(o.amplitude_x)
        v[f"amp_{key}_y_um"] = fmt(o.amplitude_y)
        if name == "1X":
            v["phase_1x_x_deg"] = fmt(o.phase_x, 5)
            v["phase_1x_y_deg"] = fmt(o.phase_y, 5)
    for i, line in enumerate(d.lines):
        v[f"line{i + 1}"] = (f"{line.frequency_hz:.4g} Hz ({line.order:.4g}X) "
                             f"{line.amplitude:.4g} um {line.channel}")
    v.update({"forward_1x_um": fmt(d.forward_1x), "backward_1x_um": fmt(d.backward_1x),
              "backward_harmonic_ratio": fmt(d.backward_harmonic_ratio),
              "harmonic_ratio": fmt(d.harmonic_ratio),
              "subharmonic_ratio": fmt(d.subharmonic_ratio)})
    for key, value in d.orbit.items():
        v[key] = fmt(value)
    v.update({"motion": d.motion.label, "motion_confidence": fmt(d.motion.confidence, 3),
              "poincare_points": fmt(len(d.poincare_t)), "steady": fmt(d.steady),
              "rub_suspected": fmt(res.rub.suspected), "rub_at_disc": fmt(d.rub),
              "rub_possible": fmt(d.rub_possible),
              "rub_confidence": fmt(d.rub_confidence, 3),
              "rub_rotor_confidence": fmt(res.rub.confidence, 3),
              "rub_discs": ",".join(res.rub.discs) or "none",
              "rub_evidence": "; ".join(d.rub_evidence) or "none",
              "rub_rotor_evidence": "; ".join(res.rub.evidence) or "none",
              "fault_class": d.verdict, "fault_confidence": fmt(d.verdict_confidence, 3),
              "fault_evidence": "; ".join(d.verdict_evidence) or "none",
              "fault_window": d.fault, "fault_pending": d.pending or "none",
              "findings": "; ".join(f"{f.cls} {f.confidence:.2f}" for f in d.findings) or "none",
              "transducer_ok": fmt(all(c.ok for c in d.probes.values())),
              "transducer_faults": "; ".join(c.text() for c in d.probes.values() if not c.ok)
              or "none",
              "ratio_2x": fmt(d.ratio_2x), "ratio_3x": fmt(d.ratio_3x),
              "reverse_fraction": fmt(d.reverse_fraction),
              "ellipticity_1x": fmt(d.ellipticity_1x),
              "subsync_order": fmt(d.subsync["order"] if d.subsync else math.nan),
              "subsync_forward_um": fmt(d.subsync["forward"] if d.subsync else math.nan),
              "baseline_speed_rad_s": fmt(d.baseline.get("speed_rad_s", math.nan)),
              "baseline_1x_change": d.baseline.get("change_1x", "no baseline"),
              "baseline_2x_change": d.baseline.get("change_2x", "no baseline"),
              "bad_samples_in_window": fmt(d.bad_samples),
              "flags": "; ".join(res.flags) or "none",
              "compute_ms": fmt(res.compute_s * 1e3, 4)})
    for key, value in sorted(res.counters.items()):
        v[f"count_{key}"] = fmt(value)
    return v
