"""Propagation tables in real block-diagonal modal coordinates (issue 16).

The augmented first-order system z' = A z + B f of :mod:`propagator` is
diagonalised, A = V diag(lambda) V^-1. A complex-conjugate pair (lambda, v, w = row
of V^-1) becomes one real 2-vector q = (Re w z, Im w z) with z = 2 Re(v c); a real
eigenvalue one real coordinate (two of them share a 2x2 block). Over a step tau the
complex coordinate c = w z moves exactly as

    c(t + tau) = e^{lambda tau} c + tau (phi1 - phi2)(lambda tau) (w B) f(t)
                 + tau phi2(lambda tau) (w B) f(t + tau)

(phi1(x) = (e^x - 1)/x, phi2(x) = (e^x - 1 - x)/x^2: ETD2 with the first-order
hold, the same scheme as the dense tables), so each 2x2 block costs 4 multiplies
instead of a dense N x N row. Unbalance needs nothing extra: the shaft-angle states
are part of A, and the eigenvectors of their eigenvalues +-i Omega carry the rotor's
forced response. The kernel reads the contact/fault outputs (disc y, y', x', shaft
angle, crack element rows) through C = T[out_rows] and writes q; the simulator
maps q back to z = T q (+ R f, the static correction of truncated modes).

Truncation (``keep_band``): rotor modes with |lambda| above the band are dropped and
replaced by their quasi-static response to the inputs (residual flexibility /
mode acceleration): z ~ T q + R f, R = -sum_dropped v w B / lambda = -A^-1 B -
(kept part), which the kernel sees as a direct feed-through D = R[out_rows] of the
implicit end forces. The angle modes are always kept.

``None`` is returned where the modal form is not exact to round-off (a defective or
ill-conditioned eigenbasis, e.g. undamped repeated eigenvalues): the caller then
uses the dense tables.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .propagator import RADIX_BITS, augmented_system

COND_LIMIT = 1e8          # eigenbasis condition number beyond which the dense path is used
RECON_RTOL = 1e-9         # |V L V^-1 - A| / max|A| allowed (velocity-scaled A; ~ cond eps)


@dataclass(frozen=True)
class ModalTables:
    """Kernel tables of the block-diagonal form (shapes: L sub-step sizes, Nq modal
    coordinates, m inputs, o outputs; the index convention of :class:`propagator.Tables`)."""

    Pb: np.ndarray     # (L, Nq/2, 4) 2x2 block of each pair: [p00, p01, p10, p11]
    Gd: np.ndarray     # (L, Nq, m)
    G1: np.ndarray     # (L, Nq, m)
    GdT: np.ndarray    # (L, m, Nq) Gd with each input column contiguous (the kernel's)
    G1T: np.ndarray    # (L, m, Nq) the same of G1
    C: np.ndarray      # (o, Nq) outputs from q
    D: np.ndarray      # (o, m) outputs' direct feed-through (static correction)
    CG1: np.ndarray    # (L, o, m) C G1 + D: the end outputs' response to the end inputs
    T: np.ndarray      # (N, Nq) z = T q + R f
    Tinv: np.ndarray   # (Nq, N) q = Tinv (z - R f)
    R: np.ndarray      # (N, m)
    h: float
    speed: float
    accel: float
    modes_kept: int    # rotor modes (eigenvalues) kept of 2 ndof
    modal: int = 1
    truncated: bool = False   # modes dropped: R is not zero
    Crec: np.ndarray = None   # (r, Nq) the recorded distinct rows of T (set by the simulator)
    Drec: np.ndarray = None   # (r, m) the same of R


def sub_step_lengths(h: float, levels: int) -> np.ndarray:
    """Length of each table entry: h, then j h / 16^d (d = 1..levels/4, j = 1..15)."""
    digits = levels // RADIX_BITS
    out = [h]
    for d in range(1, digits + 1):
        out += [j * h / 16.0**d for j in range(1, 16)]
    return np.array(out)


def phi12(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """phi1(x) = (e^x - 1)/x and phi2(x) = (e^x - 1 - x)/x^2, complex x, full precision
    (Taylor series below |x| = 1, where the closed forms cancel)."""
    x = np.asarray(x, complex)
    small = np.abs(x) < 1.0
    p1 = np.empty_like(x)
    p2 = np.empty_like(x)
    xs = x[small]
    s1 = np.zeros_like(xs)
    s2 = np.zeros_like(xs)
    term = np.ones_like(xs)          # x^k / k!
    for k in range(0, 30):
        s1 += term / (k + 1)         # x^k / (k+1)!
        s2 += term / ((k + 1) * (k + 2))
        term = term * xs / (k + 1)
    p1[small], p2[small] = s1, s2
    xb = x[~small]
    e = np.exp(xb)
    p1[~small] = (e - 1.0) / xb
    p2[~small] = (e - 1.0 - xb) / (xb * xb)
    return p1, p2


def build_modal_tables(model, speed: float, accel: float, h: float, levels: int,
                       input_dofs, input_loads, out_rows, keep_band: float | None = None
                       ) -> ModalTables | None:
    """Modal tables at (speed, accel) or None if the eigenbasis is not good to round-off.

    ``out_rows``: rows of z the kernel reads (in its output order); ``keep_band``
    (rad/s): keep the rotor modes with |lambda| <= keep_band (None: all).
    """
    A, B = augmented_system(model, speed, accel, input_dofs, input_loads)
    N, m = B.shape
    # velocities scaled by the stiffest frequency: |A_s| ~ omega_max instead of
    # omega_max^2, so the fine meshes' eigenbases stay good to round-off
    n = (N - 2) // 2
    scale = np.ones(N)
    scale[n:2 * n] = 1.0 / np.sqrt(max(np.abs(A[n:2 * n, :n]).max(), 1e-300))
    As = A * scale[:, None] / scale[None, :]
    lam, Vs = np.linalg.eig(As)
    try:
        Ws = np.linalg.inv(Vs)
    except np.linalg.LinAlgError:
        return None
    if np.linalg.norm(Vs, 1) * np.linalg.norm(Ws, 1) > COND_LIMIT:   # 1-norm condition
        return None
    recon = (Vs * lam) @ Ws
    if not np.all(np.isfinite(recon)) or \
            np.abs(recon - As).max() > RECON_RTOL * max(np.abs(As).max(), 1e-300):
        return None
    V = Vs / scale[:, None]
    W = Ws * scale[None, :]
    # angle modes: eigenvectors with a shaft-angle component (the block-triangular A
    # gives the rotor modes none)
    ang = np.abs(V[N - 2:, :]).max(axis=0) > 1e-8 * np.abs(V).max(axis=0)
    if ang.sum() != 2:
        return None
    keep = ang | (np.abs(lam) <= keep_band if keep_band is not None else True)
    pairs, reals = [], []
    for k in range(N):
        if not keep[k]:
            continue
        if lam[k].imag > 0:
            # its conjugate must be the next one (LAPACK's order)
            if k + 1 >= N or lam[k + 1] != np.conj(lam[k]):
                return None
            pairs.append(k)
        elif lam[k].imag == 0:
            reals.append(k)
    if len(reals) % 2:
        reals.append(-1)                 # padding coordinate: no dynamics, no coupling
    nq = 2 * len(pairs) + len(reals)
    T = np.zeros((N, nq))
    Tinv = np.zeros((nq, N))
    WB = W @ B
    lens = sub_step_lengths(h, levels)
    L = len(lens)
    Pb = np.zeros((L, nq // 2, 4))
    Gd = np.zeros((L, nq, m))
    G1 = np.zeros((L, nq, m))
    if pairs:
        # all pairs at once (a sweep builds a table set per speed)
        kp = np.array(pairs)
        nb = len(pairs)
        T[:, 0:2 * nb:2] = 2.0 * V[:, kp].real
        T[:, 1:2 * nb:2] = -2.0 * V[:, kp].imag
        Tinv[0:2 * nb:2] = W[kp].real
        Tinv[1:2 * nb:2] = W[kp].imag
        x = lens[:, None] * lam[kp][None, :]                  # (L, nb)
        e = np.exp(x)
        p1, p2 = phi12(x.ravel())
        p1, p2 = p1.reshape(x.shape), p2.reshape(x.shape)
        Pb[:, :nb] = np.stack([e.real, -e.imag, e.imag, e.real], axis=2)
        gd = (lens[:, None] * (p1 - p2))[:, :, None] * WB[kp][None, :, :]   # (L, nb, m)
        g1 = (lens[:, None] * p2)[:, :, None] * WB[kp][None, :, :]
        Gd[:, 0:2 * nb:2], Gd[:, 1:2 * nb:2] = gd.real, gd.imag
        G1[:, 0:2 * nb:2], G1[:, 1:2 * nb:2] = g1.real, g1.imag
    off = 2 * len(pairs)
    for r, k in enumerate(reals):
        i = off + r
        if k < 0:
            continue
        T[:, i] = V[:, k].real
        Tinv[i] = W[k].real
        x = lam[k].real * lens
        p1, p2 = phi12(x)
        Pb[:, i // 2, 0 if r % 2 == 0 else 3] = np.exp(x)
        Gd[:, i] = (lens * (p1 - p2).real)[:, None] * WB[k].real[None, :]
        G1[:, i] = (lens * p2.real)[:, None] * WB[k].real[None, :]
    dropped = ~keep
    if dropped.any():
        # quasi-static response of the dropped modes: -sum v w B / lambda (real: pairs)
        R = np.ascontiguousarray(-((V[:, dropped] / lam[dropped]) @ WB[dropped]).real)
    else:
        R = np.zeros((N, m))
    rows = np.asarray(out_rows, np.int64)
    C = np.ascontiguousarray(T[rows])
    D = np.ascontiguousarray(R[rows])
    CG1 = np.ascontiguousarray(np.einsum("oq,lqm->lom", C, G1) + D[None])
    GdT = np.ascontiguousarray(Gd.transpose(0, 2, 1))
    G1T = np.ascontiguousarray(G1.transpose(0, 2, 1))
    return ModalTables(Pb, Gd, G1, GdT, G1T, C, D, CG1, T, Tinv, R, h, speed, accel,
                       int(keep[~ang].sum()), truncated=bool(dropped.any()))


def dense_as_kernel_tables(tab, out_rows) -> ModalTables:
    """The dense tables in the kernel's modal interface (T = I, C = selected rows of I)."""
    N = tab.Phi.shape[1]
    m = tab.Gd.shape[2]
    rows = np.asarray(out_rows, np.int64)
    C = np.ascontiguousarray(np.eye(N)[rows])
    D = np.zeros((len(rows), m))
    CG1 = np.ascontiguousarray(tab.Gam1[:, rows, :])
    return ModalTables(tab.Phi, tab.Gd, np.ascontiguousarray(tab.Gam1), tab.GdT, tab.G1T, C, D,
                       CG1, np.eye(N), np.eye(N), np.zeros((N, m)), tab.h, tab.speed,
                       tab.accel, N - 2, modal=0)
