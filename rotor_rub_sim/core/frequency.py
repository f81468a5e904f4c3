"""Closed-form steady state of the linear rotor under unbalance (frequency domain).

For constant speed Omega the unbalance load is Re(F Omega^2 e^{i Omega t}) and the
linear response is u(t) = Re(U e^{i Omega t}) with
(K - Omega^2 M + i Omega (C + Omega G)) U = Omega^2 F. This is the reference the
time-domain integrator is checked against when contact is off.
"""
from __future__ import annotations

import functools

import numpy as np

from .fe import RotorModel


def unbalance_response(model: RotorModel, speed: float) -> np.ndarray:
    """Complex displacement amplitudes U (m, rad) at running speed ``speed`` (rad/s)."""
    w = float(speed)
    return np.linalg.solve(_dynamic_stiffness(model, w, w), w**2 * model.unbalance_loads())


def steady_state(model: RotorModel, speed: float, t: np.ndarray):
    """Displacements and velocities (len(t), ndof) of the linear steady state at times t."""
    U = unbalance_response(model, speed)
    ph = np.exp(1j * speed * np.asarray(t, float))[:, None]
    return np.real(U[None, :] * ph), np.real(1j * speed * U[None, :] * ph)


def disc_orbit_radius(model: RotorModel, speed: float) -> dict[str, float]:
    """Peak radial displacement (m) of each disc centre in the linear steady state."""
    U = unbalance_response(model, speed)
    out = {}
    for name in model.disc_node:
        ix, iy = model.disc_dofs(name)
        fwd = abs(U[ix] + 1j * U[iy]) / 2  # forward-whirl half of the ellipse
        bwd = abs(np.conj(U[ix]) + 1j * np.conj(U[iy])) / 2
        out[name] = fwd + bwd
    return out


def disc_receptance(model: RotorModel, speed: float, omega: float) -> np.ndarray:
    """(4, 4) complex receptance between the disc centres' lateral DOFs, in the order
    (compressor x, compressor y, turbine x, turbine y): the displacement amplitudes U (m)
    per unit force amplitude F (N) at those DOFs, u = Re(U e^{i omega t}), while the rotor
    turns at ``speed`` (rad/s; its gyroscopic and speed-dependent stiffness terms):
    (K(speed) - omega^2 M + i omega (C + speed G)) U = F. At ``omega`` 0 its y-y block is
    ``RotorModel.disc_y_compliance``. A periodic force at the discs (a contact's, once a
    turn) gives its k-th harmonic of displacement through the receptance at k x speed:
    the diagnosis inverts the 2X of a rub this way (docs/diagnosis.md, "Rub")."""
    D, dofs = _dynamic_stiffness(model, speed, omega), _disc_lateral_dofs(model)
    return np.linalg.solve(D, np.eye(model.ndof)[:, dofs])[dofs, :]


def coupling_receptance(model: RotorModel, speed: float, omega: float,
                        element: int | None = None) -> np.ndarray:
    """(4, 2) complex: the disc centres' lateral displacement amplitudes (compressor x, y,
    turbine x, y; m) per unit amplitude (N) of a coupling's force pair along x and along y
    across shaft element ``element`` (+F on its left node, -F on its right node: the form
    of the rig's misalignment reaction, ``core.faults.inputs.coupling_pair_loads``), at
    angular frequency ``omega`` while the rotor turns at ``speed``; at ``omega`` 0 the
    static response to the coupling's preload. ``element`` None: the coupling of the
    rotor's parameters (``faults.misalignment.element``, where the coupling is, whether
    or not it is misaligned). The diagnosis separates a coupling's static and 2X forces
    from a contact's with it (docs/diagnosis.md, "Rub")."""
    from .faults.inputs import coupling_pair_loads
    if element is None:
        element = int(model.params.get("faults", {}).get("misalignment", {}).get("element", 1))
    D, dofs = _dynamic_stiffness(model, speed, omega), _disc_lateral_dofs(model)
    return np.linalg.solve(D, coupling_pair_loads(model, element))[dofs, :]


def crack_receptance(model: RotorModel, speed: float, omega: float) -> np.ndarray:
    """(n_elements, 4, 2) complex: for every shaft element, the disc centres' lateral
    displacement amplitudes (compressor x, y, turbine x, y; m) per unit amplitude of a
    breathing crack's load there along x and along y (its tip vector,
    ``core.faults.inputs.crack_loads``), at angular frequency ``omega`` while the rotor
    turns at ``speed``; at ``omega`` 0 the static response. Every harmonic of a crack's
    force has that shape in each plane, so a cracked rotor's mean and 2X change at the
    discs lie in the span of its element's two columns; the diagnosis tests whether a
    window's are a crack's with it (docs/diagnosis.md, "Rub")."""
    from .faults.inputs import crack_loads
    n_el = len(model.element_lengths)
    loads = np.concatenate([crack_loads(model, e) for e in range(n_el)], axis=1)
    D, dofs = _dynamic_stiffness(model, speed, omega), _disc_lateral_dofs(model)
    resp = np.linalg.solve(D, loads)[dofs, :]
    return resp.reshape(4, n_el, 2).transpose(1, 0, 2)


def _dynamic_stiffness(model: RotorModel, speed: float, omega: float) -> np.ndarray:
    """K(speed) - omega^2 M + i omega (C + speed G): forced response at ``omega`` while the
    rotor turns at ``speed``."""
    w = float(omega)
    return model.stiffness_at(speed) - w**2 * model.M + 1j * w * (model.C + speed * model.G)


def _disc_lateral_dofs(model: RotorModel) -> list[int]:
    """The disc centres' x, y DOFs: compressor x, y, turbine x, y."""
    return [i for name in ("compressor", "turbine") for i in model.disc_dofs(name)]


def coupling_receptance_of(model: RotorModel):
    """:func:`coupling_receptance` of ``model``'s coupling as a function of (speed, omega):
    the form the diagnosis takes it in (``DiagnosisConfig.coupling``)."""
    return functools.partial(coupling_receptance, model)


def crack_receptance_of(model: RotorModel):
    """:func:`crack_receptance` of ``model`` as a function of (speed, omega): the form the
    diagnosis takes it in (``DiagnosisConfig.crack``)."""
    return functools.partial(crack_receptance, model)


def receptance_of(model: RotorModel):
    """:func:`disc_receptance` of ``model`` as a function of (speed, omega): the form the
    diagnosis takes it in (``DiagnosisConfig.receptance``)."""
    return functools.partial(disc_receptance, model)
