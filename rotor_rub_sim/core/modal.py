"""Modal analysis: damped natural frequencies, damping ratios, whirl direction,
Campbell diagram and critical speeds of the linear rotor (no contact).

>>> from rotor_rub_sim.core.params import table1_params
>>> from rotor_rub_sim.core.fe import RotorModel
>>> m = RotorModel.from_params(table1_params())
>>> [round(md.frequency, 1) for md in modes(m, 0.0)[:2]]
[409.9, 409.9]
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import brentq

from .fe import RotorModel


@dataclass(frozen=True)
class Mode:
    frequency: float      # damped natural frequency, rad/s
    damping_ratio: float  # -Re(lambda)/|lambda|
    whirl: str            # "forward" | "backward"
    shape: np.ndarray     # complex eigenvector, displacement DOFs

    def as_dict(self) -> dict:
        return {"frequency": self.frequency, "whirl": self.whirl,
                "damping_ratio": self.damping_ratio}


def _whirl(model: RotorModel, vec: np.ndarray) -> str:
    """Forward if the disc/node orbits turn from +x to +y (x = cos, y = sin).

    For the e^{+i w t} eigenvector, forward whirl has y = -i x at every node, so
    Im(conj(x) y) < 0; the sign is summed over nodes, weighted by amplitude.
    """
    nodes = model.ndof // 4
    x = vec[0::4][:nodes]
    y = vec[2::4][:nodes]
    s = np.sum(np.imag(np.conj(x) * y))
    return "forward" if s < 0 else "backward"


def modes(model: RotorModel, speed: float, n_modes: int | None = None) -> list[Mode]:
    """Lateral modes at running speed ``speed`` (rad/s), ascending by frequency.

    Only oscillatory modes (Im lambda > 0) are returned; overdamped roots are dropped.
    """
    A = model.state_matrix(speed)
    lam, vecs = np.linalg.eig(A)
    keep = lam.imag > 1e-6 * max(1.0, np.abs(lam).max() * 1e-9)
    lam, vecs = lam[keep], vecs[:, keep]
    order = np.argsort(lam.imag)
    out = []
    n = model.ndof
    for k in order[: n_modes or len(order)]:
        v = vecs[:n, k]
        out.append(Mode(float(lam[k].imag), float(-lam[k].real / abs(lam[k])),
                        _whirl(model, v), v))
    return out


def campbell(model: RotorModel, speeds, n_modes: int = 6) -> dict:
    """Frequencies (rad/s) of the first ``n_modes`` modes over ``speeds``.

    Returns ``{"speeds": (S,), "frequency": (S, n), "whirl": (S, n) str, "damping_ratio"}``.
    """
    speeds = np.asarray(speeds, float)
    freq = np.zeros((len(speeds), n_modes))
    zeta = np.zeros_like(freq)
    whirl = np.empty(freq.shape, dtype=object)
    for i, w in enumerate(speeds):
        ms = modes(model, w, n_modes)
        freq[i] = [m.frequency for m in ms]
        zeta[i] = [m.damping_ratio for m in ms]
        whirl[i] = [m.whirl for m in ms]
    return {"speeds": speeds, "frequency": freq, "whirl": whirl, "damping_ratio": zeta}


def _forward_frequencies(model: RotorModel, speed: float, n: int) -> np.ndarray:
    return np.array([m.frequency for m in modes(model, speed) if m.whirl == "forward"][:n])


def critical_speeds(model: RotorModel, n: int = 2, max_speed: float = 5000.0,
                    grid: int = 200) -> list[float]:
    """Forward synchronous critical speeds (rad/s): Omega with omega_k(Omega) = Omega.

    Each forward branch k is followed on a grid up to ``max_speed`` and the crossing
    refined by Brent's method.
    """
    speeds = np.linspace(0.0, max_speed, grid)
    found: dict[int, float] = {}
    prev = None
    # one eigen-solution per grid speed serves every branch; the scan stops once each
    # branch has crossed (branch k: the (k+1)-th forward frequency, or the highest there is)
    for s in speeds:
        f = _forward_frequencies(model, s, n)
        g = [f[min(k, len(f) - 1)] - s for k in range(n)]
        if prev is not None:
            for k in range(n):
                if k not in found and prev[1][k] > 0 >= g[k]:
                    found[k] = brentq(lambda x, k=k: _forward_frequencies(model, x, k + 1)[-1]
                                      - x, prev[0], s, xtol=1e-9)
        if len(found) == n:
            break
        prev = (s, g)
    return [found[k] for k in range(n) if k in found]


def growth_rate(model: RotorModel, speed: float) -> tuple[float, Mode]:
    """Largest real part of the whirl eigenvalues (1/s; > 0: unstable) at ``speed`` and
    its mode.

    Whirl eigenvalues are those with Im(lambda) > 1e-6 rad/s (and above 1e-15 |lambda|max,
    the round-off of the eigen-solution): overdamped roots (real lambda) are left out,
    as they decay for every admissible rotor (support stiffness and damping >= 0; cross
    coupling drives whirl modes), even when one of them decays the slowest; a slow
    gyroscopic precession of such a pair (Im lambda of a few micro-rad/s) counts.
    """
    A = model.state_matrix(speed)
    lam, vecs = np.linalg.eig(A)
    keep = lam.imag > 1e-6 * max(1.0, np.abs(lam).max() * 1e-9)
    lam, vecs = lam[keep], vecs[:, keep]
    k = int(np.argmax(lam.real))
    v = vecs[:model.ndof, k]
    return float(lam[k].real), Mode(float(lam[k].imag), float(-lam[k].real / abs(lam[k])),
                                    _whirl(model, v), v)


def stability_onset(model: RotorModel, low: float, high: float) -> float | None:
    """Speed (rad/s) in [low, high] where the least damped mode's damping crosses zero
    (cross coupling: the onset of self-excited whirl), or None if it does not."""
    g_lo, g_hi = growth_rate(model, low)[0], growth_rate(model, high)[0]
    if g_lo * g_hi > 0:
        return None
    return brentq(lambda s: growth_rate(model, s)[0], low, high, xtol=1e-9)
