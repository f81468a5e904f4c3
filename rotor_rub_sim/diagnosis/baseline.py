"""Baselines per speed band and slow-roll (runout) vectors, captured on request and
persisted as JSON (docs/diagnosis.md, "Baselines").

A baseline band holds, per disc, the 1X and 2X vectors of x and y (amplitude µm, phase
lag deg from the keyphasor, as in the ``/diagnostics`` keys), the orbit centre (µm) and
its shape figures (1X ellipticity, 2X ratio) at the band's speed. A window is compared
with the band whose speed is within ``baseline_band`` (relative) of its own: each
vector must stay in its acceptance region (amplitude within a factor
1 + ``vector_change_amplitude``, phase within ``vector_change_phase``, amplitudes below
5 sigma of the noise not judged on phase), the centre must not have moved by more than
``preload_threshold`` of 1X.

The slow-roll vectors (1X, 2X, 3X of each probe, measured at a speed low enough for the
dynamic response to be negligible, or given) are the probe runout: shaft-angle locked,
the same at every speed. The engine subtracts their waveform from the probe samples
before any analysis.
"""
from __future__ import annotations

import cmath
import json
import math
from pathlib import Path

from .config import DISC_CHANNELS

FORMAT = "rotor_rub_sim diagnosis baseline 1"
VECTOR_ORDERS = ("1X", "2X")
SLOW_ROLL_ORDERS = {"1X": 1, "2X": 2, "3X": 3}


def _polar(v: complex) -> list[float]:
    """[amplitude, phase lag deg 0..360] of the vector A e^{i phi} (A cos(k theta + phi))."""
    return [abs(v), math.degrees(-cmath.phase(v)) % 360.0]


def _vector(p) -> complex:
    amp, lag = float(p[0]), float(p[1])
    return cmath.rect(amp, -math.radians(lag))


class BaselineStore:
    """Baseline bands and slow-roll vectors, with their JSON file."""

    def __init__(self, bands: list | None = None, slow_roll: dict | None = None):
        self.bands: list[dict] = list(bands or [])
        self.slow_roll: dict | None = slow_roll

    # ---- capture -----------------------------------------------------------------------
    def capture(self, res, band: float) -> str:
        """Store the window of ``res`` as the baseline of its speed band (replacing one
        within ``band``). Raises ValueError (with the reason) on a window unfit for it."""
        _fit_for_capture(res)
        entry = {"speed_rad_s": float(res.speed), "window_end_s": float(res.t_end),
                 "discs": {}}
        for name, d in res.discs.items():
            vec = {k: {"x": _polar(d.vectors[k][0]), "y": _polar(d.vectors[k][1])}
                   for k in VECTOR_ORDERS}
            entry["discs"][name] = {
                "vectors": vec,
                "mean_um": [float(d.orbit["mean_x_um"]), float(d.orbit["mean_y_um"])],
                "ellipticity_1x": float(d.ellipticity_1x), "ratio_2x": float(d.ratio_2x)}
        self.bands = [b for b in self.bands
                      if abs(b["speed_rad_s"] / res.speed - 1.0) > band] + [entry]
        self.bands.sort(key=lambda b: b["speed_rad_s"])
        return f"baseline captured at {res.speed:.4g} rad/s ({len(self.bands)} band(s))"

    def capture_slow_roll(self, res) -> str:
        """Store the 1X, 2X, 3X vectors of every probe of ``res`` as the slow-roll
        (runout) vectors. Raises ValueError on a window unfit for it."""
        _fit_for_capture(res)
        self.slow_roll = {"speed_rad_s": float(res.speed), "discs": {
            name: {k: {"x": _polar(d.raw_vectors[k][0]), "y": _polar(d.raw_vectors[k][1])}
                   for k in SLOW_ROLL_ORDERS} for name, d in res.discs.items()}}
        return f"slow-roll vectors captured at {res.speed:.4g} rad/s"

    # ---- use ---------------------------------------------------------------------------
    def band_for(self, speed: float, band: float) -> dict | None:
        """The baseline whose speed is nearest ``speed`` within the relative ``band``."""
        if not (self.bands and math.isfinite(speed) and speed > 0):
            return None
        best = min(self.bands, key=lambda b: abs(b["speed_rad_s"] / speed - 1.0))
        return best if abs(best["speed_rad_s"] / speed - 1.0) <= band else None

    def runout(self) -> dict[int, dict[int, complex]]:
        """{probe column (disc probe order): {order k: complex vector in m}} to subtract."""
        if not self.slow_roll:
            return {}
        out = {}
        for j, (disc, pair) in enumerate(DISC_CHANNELS.items()):
            vecs = self.slow_roll["discs"].get(disc, {})
            for axis, col in (("x", 2 * j), ("y", 2 * j + 1)):
                out[col] = {k: _vector(vecs[name][axis]) * 1e-6
                            for name, k in SLOW_ROLL_ORDERS.items() if name in vecs}
        return out

    # ---- file --------------------------------------------------------------------------
    def to_dict(self) -> dict:
        return {"format": FORMAT, "bands": self.bands, "slow_roll": self.slow_roll}

    def save(self, path: str) -> None:
        p = Path(path)
        p.parent.mkdir(parents=True, exist_ok=True)
        tmp = p.with_suffix(p.suffix + ".tmp")
        tmp.write_text(json.dumps(self.to_dict(), indent=1), encoding="utf-8")
        tmp.replace(p)                                 # never a half-written file

    @classmethod
    def load(cls, path: str) -> "BaselineStore":
        """The store in ``path``; ValueError naming the file and the problem."""
        try:
            data = json.loads(Path(path).read_text(encoding="utf-8"))
        except (OSError, ValueError) as exc:
            raise ValueError(f"baseline_file = {path!r}: {exc}") from None
        if not isinstance(data, dict) or data.get("format") != FORMAT:
            raise ValueError(f"baseline_file = {path!r}: not a {FORMAT!r} file")
        store = cls(data.get("bands") or [], data.get("slow_roll"))
        try:                                       # every vector must parse
            for b in store.bands:
                float(b["speed_rad_s"])
                for d in b["discs"].values():
                    for k in VECTOR_ORDERS:
                        _vector(d["vectors"][k]["x"]), _vector(d["vectors"][k]["y"])
            store.runout()
        except (KeyError, TypeError, ValueError, IndexError) as exc:
            raise ValueError(f"baseline_file = {path!r}: malformed entry "
                             f"({exc.__class__.__name__}: {exc})") from None
        return store


def _fit_for_capture(res) -> None:
    if res.status != "ok":
        raise ValueError(f"window not fit for a baseline: status {res.status}")
    if res.sampling == "spectrum":
        raise ValueError("window not fit for a baseline: no phase reference (no keyphasor, "
                         "no shaft angle)")
    for name, d in res.discs.items():
        bad = [c.text() for c in d.probes.values() if not c.ok]
        if bad:
            raise ValueError(f"window not fit for a baseline: {'; '.join(bad)}")


def compare(d, band: dict | None, cfg, noise_um: float) -> dict:
    """Figures of disc ``d`` against its baseline band (empty if none): per order the
    change in words, whether outside the acceptance region, and how far (1 = on it); the
    band's 2X vectors (x, y, complex um: ``ref_2x``)."""
    if band is None or d.disc not in band["discs"]:
        return {}
    b = band["discs"][d.disc]
    out = {"speed_rad_s": band["speed_rad_s"], "mean_um": tuple(b["mean_um"])}
    out["ref_2x"] = tuple(_vector(b["vectors"]["2X"][axis]) for axis in "xy")   # um
    for k in VECTOR_ORDERS:
        words, excess = [], 0.0
        for axis, now in zip("xy", d.vectors[k]):
            ref = _vector(b["vectors"][k][axis])
            a0, a1 = abs(ref), abs(now)
            if max(a0, a1) <= noise_um:
                continue
            ratio = (a1 + noise_um) / (a0 + noise_um)
            amp_excess = abs(math.log(ratio)) / math.log(1 + cfg.vector_change_amplitude)
            dphi = 0.0
            if min(a0, a1) > noise_um:
                dphi = abs((math.degrees(cmath.phase(now / ref)) + 180.0) % 360.0 - 180.0)
            ph_excess = dphi / cfg.vector_change_phase
            excess = max(excess, amp_excess, ph_excess)
            words.append(f"{axis} {a0:.3g} -> {a1:.3g} um, {dphi:.0f} deg")
        out[f"change_{k.lower()}"] = ", ".join(words) or "below the noise"
        out[f"excess_{k.lower()}"] = excess
        out[f"outside_{k.lower()}"] = excess > 1.0
    f1, b1 = d.whirl["1X"]
    dx = d.orbit["mean_x_um"] - b["mean_um"][0]
    dy = d.orbit["mean_y_um"] - b["mean_um"][1]
    out["moved"] = (f1 + b1) > 0 and math.hypot(dx, dy) / (f1 + b1) > cfg.preload_threshold
    return out
