"""Contact laws and the Hertz stiffness, written from the publications.

Symbols: delta penetration (m, > 0 in contact), delta_dot its rate, v0 the
impact velocity of the episode (delta_dot at first touch), K the Hertz stiffness
(N/m^1.5), e the coefficient of restitution, n = 3/2. Every normal force is
clamped at 0 (a contact pushes, never pulls).
"""
from __future__ import annotations


def hertz_stiffness(E1, nu1, E2, nu2, R1, R2):
    """Eq. 2 of the paper (Hertz, two convex bodies of radii R1, R2):
    K = 4 / (3 (sigma_1 + sigma_2)) * (R1 R2 / (R1 + R2))^(1/2), sigma_i = (1 - nu_i^2) / E_i."""
    sigma1 = (1.0 - nu1 * nu1) / E1
    sigma2 = (1.0 - nu2 * nu2) / E2
    return 4.0 / (3.0 * (sigma1 + sigma2)) * (R1 * R2 / (R1 + R2)) ** 0.5


def _clamp(f):
    return f if f > 0.0 else 0.0


def lankarani_nikravesh(delta, delta_dot, y, v0, K, e, k_lin):
    """Lankarani & Nikravesh (1990), J. Mech. Des. 112: F = K delta^n + D delta^n delta_dot,
    hysteresis damping D = 3 K (1 - e^2) / (4 v0)."""
    if delta <= 0.0:
        return 0.0
    D = 3.0 * K * (1.0 - e**2) / (4.0 * v0)
    return _clamp(K * delta**1.5 + D * delta**1.5 * delta_dot)


def lankarani_nikravesh_printed(delta, delta_dot, y, v0, K, e, k_lin):
    """The paper's Eq. 1 as printed: the displacement y (not the penetration) to the 1.5,
    switched on by H(y - delta_0): F = K y^n [1 + 3 (1 - e^2) y_dot / (4 y_dot^-)]."""
    if delta <= 0.0:
        return 0.0
    return _clamp(K * y**1.5 * (1.0 + 3.0 * (1.0 - e**2) * delta_dot / (4.0 * v0)))


def hunt_crossley(delta, delta_dot, y, v0, K, e, k_lin):
    """Hunt & Crossley (1975), J. Appl. Mech. 42, with the linear e-relation
    lambda = 3 K (1 - e) / (2 v0): F = K delta^n + lambda delta^n delta_dot."""
    if delta <= 0.0:
        return 0.0
    lam = 3.0 * K * (1.0 - e) / (2.0 * v0)
    return _clamp(K * delta**1.5 + lam * delta**1.5 * delta_dot)


def flores(delta, delta_dot, y, v0, K, e, k_lin):
    """Flores, Machado, Silva & Martins (2011), Multibody Syst. Dyn. 25:
    chi = 8 K (1 - e) / (5 e v0): F = K delta^n + chi delta^n delta_dot."""
    if delta <= 0.0:
        return 0.0
    chi = 8.0 * K * (1.0 - e) / (5.0 * e * v0)
    return _clamp(K * delta**1.5 + chi * delta**1.5 * delta_dot)


def piecewise_linear(delta, delta_dot, y, v0, K, e, k_lin):
    """The elastic piecewise-linear rub spring of the older literature: F = k delta."""
    return k_lin * delta if delta > 0.0 else 0.0


LAWS = {"lankarani_nikravesh": lankarani_nikravesh,
        "lankarani_nikravesh_printed": lankarani_nikravesh_printed,
        "hunt_crossley": hunt_crossley, "flores": flores, "piecewise_linear": piecewise_linear}


def impact_velocity(delta_dot_at_touch, floor):
    """The episode's v0: the approach velocity at first touch, raised to the floor
    (a grazing touch has v0 -> 0, where every damping term above blows up)."""
    return delta_dot_at_touch if delta_dot_at_touch > floor else floor


def coulomb_friction(normal, sliding_velocity, mu, v_reg):
    """Friction on the disc along x: -mu F_N sign(v), linear below |v| < v_reg
    (regularised Coulomb), v = x' - Omega R the slip of the disc's top point."""
    if abs(sliding_velocity) < v_reg:
        s = sliding_velocity / v_reg
    else:
        s = 1.0 if sliding_velocity > 0 else -1.0
    return -mu * normal * s
