"""Stored bag-analysis summaries of two fixed recordings (a characterisation of
bag/direct.py, bag/analysis.py and bag/segments.py: test_bag_analysis_units compares
every figure against them, so a change of any figure shows; the hand-computed tests
there say the figures are right). After a deliberate change of the analysis, rewrite
the file and review its diff:

    .venv/bin/python test/bag_summary_golden.py
"""

from __future__ import annotations

import json
import math
import sys
import tempfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
GOLDEN = ROOT / "test" / "data" / "bag_summaries.json"

#: (name, params overrides, profile, record_run keywords): a steady rub at 550 rad/s on
#: table 1, and a noisy run-up 300 -> 450 rad/s with a lead and a hold on the default rotor
RUNS = (
    ("steady_rub", "table1", ("constant", 550.0, 0.3), {"settle_revolutions": 30}),
    ("ramp_noisy", "default", ("ramp", "300:450:1000", 0.25, 0.05),
     {"settle_revolutions": 20, "noise_std": 2e-7, "seed": 7}),
)


def _profile(spec):
    from rotor_rub_sim.bag.direct import SpeedProfile
    if spec[0] == "constant":
        return SpeedProfile.constant(spec[1], spec[2])
    return SpeedProfile.parse_ramp(spec[1], hold=spec[2], lead=spec[3])


def _plain(value):
    """JSON-ready, with the run-specific paths and the compressed size left out."""
    if isinstance(value, dict):
        return {k: _plain(v) for k, v in value.items()
                if k not in ("bag", "size_bytes", "path")}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    if isinstance(value, (np.floating, float)):
        return float(value)
    if isinstance(value, (np.integer,)):
        return int(value)
    if isinstance(value, np.ndarray):
        return _plain(value.tolist())
    return value


def summaries() -> dict:
    """{run name: {"stats", "summary", "cascade"}} of the fixed recordings."""
    from rotor_rub_sim.bag.analysis import cascade, summary_dict
    from rotor_rub_sim.bag.direct import record_run
    from rotor_rub_sim.core.params import default_params, table1_params
    out = {}
    with tempfile.TemporaryDirectory() as tmp:
        for name, base, spec, kwargs in RUNS:
            params = table1_params() if base == "table1" else default_params()
            bag = Path(tmp) / name
            stats = record_run(params, bag, _profile(spec), **kwargs)
            summary, run = summary_dict(bag)
            summary["files"] = [Path(f).name for f in summary["files"]]
            c = cascade(run, "compressor", window_s=0.05, overlap=0.5, max_hz=400.0)
            out[name] = _plain({
                "stats": {"blocks": stats.blocks, "samples": stats.samples,
                          "messages": stats.messages, "topic_counts": stats.topic_counts,
                          "simulated_s": stats.simulated_s},
                "summary": summary,
                "cascade": {"t": c.t, "speed": c.speed, "frequency_hz": c.frequency_hz,
                            "amplitude_um": c.amplitude_um}})
    return out


def differences(got, want, where="", rtol=1e-7, atol=1e-12) -> list[str]:
    """Where ``got`` and ``want`` differ: numbers to rtol / atol, the rest exactly."""
    if isinstance(want, dict) and isinstance(got, dict):
        out = [f"{where}: keys {sorted(set(got) ^ set(want))}"] if set(got) != set(want) else []
        for k in sorted(set(got) & set(want)):
            out += differences(got[k], want[k], f"{where}/{k}", rtol, atol)
        return out
    if isinstance(want, list) and isinstance(got, list):
        if len(got) != len(want):
            return [f"{where}: {len(got)} items, stored {len(want)}"]
        return [d for i, (g, w) in enumerate(zip(got, want))
                for d in differences(g, w, f"{where}[{i}]", rtol, atol)]
    if isinstance(want, float) and isinstance(got, (int, float)) and not isinstance(got, bool):
        if math.isnan(want) and math.isnan(got):
            return []
        if abs(got - want) <= atol + rtol * abs(want):
            return []
        return [f"{where}: {got!r}, stored {want!r}"]
    return [] if got == want and type(got) is type(want) else [f"{where}: {got!r}, stored {want!r}"]


def main() -> int:
    if len(sys.argv) > 1:
        print(__doc__)
        return 0 if sys.argv[1] in ("-h", "--help") else 2
    GOLDEN.write_text(json.dumps(summaries(), indent=1, sort_keys=True) + "\n",
                      encoding="utf-8")
    print(f"wrote {GOLDEN.relative_to(ROOT)}")
    return 0


if __name__ == "__main__":
    sys.path.insert(0, str(ROOT))
    sys.exit(main())
