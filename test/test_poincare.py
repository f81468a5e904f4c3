"""Section times, interpolation and Poincaré points on analytic signals made here."""
import numpy as np
import pytest

from rotor_rub_sim.signals.poincare import (keyphasor_sample, poincare_from_samples,
                                             sample_at, section_times)

OMEGA = 2 * np.pi * 5.0          # signal frequency, rad/s
FS = 20_000.0                    # Hz: ωh = 1.6e-3 per sample


def test_section_times_constant_speed_are_the_stroboscopic_grid():
    """Spec §'What the paper analyses': t_k = t0 + (phase + 2πk - θ0)/Ω, to rounding."""
    speed, theta0, phase = 550.0, 1.0, 0.3
    times = section_times(theta0, speed, 2.0, 3.0, phase=phase)
    first = 2.0 + (phase + 2 * np.pi - theta0) / speed
    assert np.allclose(times, first + 2 * np.pi / speed * np.arange(times.size), atol=1e-13, rtol=0)
    assert times.size == int((theta0 + speed - phase) // (2 * np.pi))


def test_section_times_on_a_ramp_hit_the_phase():
    """Closed-form roots of θ0 + Ωτ + ½Ω̇τ² = phase + 2πm: θ(t_k) ≡ phase to 1e-12 rad."""
    theta0, speed, accel, phase = 0.4, 200.0, 300.0, 1.1
    times = section_times(theta0, speed, 0.0, 2.0, phase=phase, accel=accel)
    theta = theta0 + speed * times + 0.5 * accel * times**2
    turns = (theta - phase) / (2 * np.pi)
    assert np.allclose(turns, np.round(turns), atol=1e-12 / (2 * np.pi), rtol=0)
    assert np.array_equal(np.round(turns), np.arange(times.size))   # θ0 < phase: m = 0 first


def test_section_times_stop_with_the_shaft():
    """Coast-down Ω = 100 - 200 t stops at t = 0.5 s: only crossings before the stop."""
    times = section_times(0.0, 100.0, 0.0, 2.0, accel=-200.0)
    assert times.max() < 0.5
    assert times.size == int((100.0 * 0.5 - 100.0 * 0.25) // (2 * np.pi)) + 1


def test_hermite_sample_at_exact_to_1e10():
    """Cubic Hermite with exact slopes on sin(ωt), ωh = 1.6e-3: error < 1e-10 at arbitrary times."""
    t = np.arange(0, 2.0, 1 / FS)
    query = np.random.default_rng(0).uniform(0.1, 1.9, 500)
    got = sample_at(query, t, np.sin(OMEGA * t), OMEGA * np.cos(OMEGA * t))
    assert np.max(np.abs(got - np.sin(OMEGA * query))) < 1e-10


def test_cubic_sample_at_is_fourth_order():
    """Not-a-knot cubic spline: halving h divides the error by ≈ 16 (O(h⁴)), unlike linear (4)."""
    query = np.linspace(0.3, 1.7, 300)

    def error(fs):
        t = np.arange(0, 2.0, 1 / fs)
        return np.max(np.abs(sample_at(query, t, np.sin(OMEGA * t)) - np.sin(OMEGA * query)))

    assert 12.0 < error(500.0) / error(1000.0) < 20.0


def test_sample_at_vectorised_over_channels():
    """(n, 3) input → (m, 3) output, each column as its own call."""
    t = np.arange(0, 1.0, 1e-3)
    values = np.stack([np.sin(t), np.cos(2 * t), t**2], axis=1)
    query = np.array([0.1234, 0.5, 0.777])
    got = sample_at(query, t, values)
    assert got.shape == (3, 3)
    assert np.allclose(got[:, 2], sample_at(query, t, values[:, 2]), rtol=0, atol=0)


@pytest.mark.parametrize("accel", [0.0, 80.0])
def test_poincare_from_samples_exact_to_1e10(accel):
    """Sampled wrapped θ (constant speed and a ramp), y = sin(ωt) with ẏ: crossing times
    against section_times and (y, ẏ) against the analytic values, all to 1e-10."""
    speed = 120.0
    t = np.arange(0, 2.0, 1 / FS)
    theta = np.mod(speed * t + 0.5 * accel * t**2, 2 * np.pi)
    y, ydot = np.sin(OMEGA * t), OMEGA * np.cos(OMEGA * t)
    sec = poincare_from_samples(t, theta, y, ydot, phase=0.7)
    exact = section_times(0.0, speed, 0.0, 2.0, phase=0.7, accel=accel)
    assert sec.t.size == exact.size
    assert np.max(np.abs(sec.t - exact)) < 1e-10
    assert np.max(np.abs(sec.y - np.sin(OMEGA * exact))) < 1e-10
    assert np.max(np.abs(sec.ydot - OMEGA * np.cos(OMEGA * exact))) < 1e-10 * OMEGA


def test_poincare_from_samples_without_velocity_uses_the_spline():
    """No ẏ given: (y, ẏ) from the cubic spline of y, still to 1e-9 at ωh = 1.6e-3."""
    t = np.arange(0, 1.0, 1 / FS)
    sec = poincare_from_samples(t, 90.0 * t, np.sin(OMEGA * t))
    exact = section_times(0.0, 90.0, 0.0, 1.0)[1:]   # t = 0 is a record end, not a crossing
    assert np.max(np.abs(sec.y - np.sin(OMEGA * exact))) < 1e-9
    assert np.max(np.abs(sec.ydot - OMEGA * np.cos(OMEGA * exact))) < 1e-6 * OMEGA


def test_keyphasor_sample_reads_the_phase():
    """Keyphasor at θ = 0: cos(θ + φ) reads cos φ; a quarter revolution later, cos(φ + π/2)."""
    speed, phi = 300.0, 0.6
    t = np.arange(0, 1.0, 1 / FS)
    x = np.cos(speed * t + phi)
    keys = section_times(0.0, speed, 0.0, 1.0)
    at_key = keyphasor_sample(t, x, keys)
    assert np.allclose(at_key.values, np.cos(phi), atol=1e-10)
    # no offset: every mark inside the record is a sample time, the last one too
    np.testing.assert_array_equal(at_key.t, keys[(keys >= t[0]) & (keys <= t[-1])])
    quarter = keyphasor_sample(t, x, keys, phase_offset=0.25)
    assert quarter.t.size == keys.size - 1
    assert np.allclose(quarter.values, np.cos(phi + np.pi / 2), atol=1e-9)


def test_section_times_of_a_run_up_through_zero_speed():
    """Ω = -10 + 20 τ: backwards until τ = 0.5 s (θ = -2.5 rad there), then forward;
    crossings of θ = 2πm only after the turn: τ_m = 0.5 + sqrt((2.5 + 2πm) / 10)
    (θ - θ_lo = 10 (τ - 0.5)²), m = 0 .. 9 up to τ = 3 s (θ = 60 rad)."""
    times = section_times(0.0, -10.0, 0.0, 3.0, accel=20.0)
    m = np.arange(10)
    np.testing.assert_allclose(times, 0.5 + np.sqrt((2.5 + 2 * np.pi * m) / 10.0),
                               rtol=0, atol=1e-12)


def test_section_of_a_record_with_negative_times():
    """The time origin is arbitrary: θ = Ω t sampled on [-0.5, 0.5] s crosses 2πm at
    t = 2πm / Ω, also before t = 0."""
    speed = 300.0
    t = np.arange(-0.5, 0.5, 1 / FS)
    x = np.cos(speed * t)
    sec = poincare_from_samples(t, speed * t, x)
    m = np.arange(np.ceil(speed * t[0] / (2 * np.pi)), np.floor(speed * t[-1] / (2 * np.pi)) + 1)
    m = m[(2 * np.pi * m / speed > t[0]) & (2 * np.pi * m / speed < t[-1])]
    np.testing.assert_allclose(sec.t, 2 * np.pi * m / speed, rtol=0, atol=1e-10)
    np.testing.assert_allclose(sec.y, 1.0, atol=1e-9)


def test_crossing_in_the_last_sample_interval_is_found():
    """θ = Ω t reaches 2π half a sample before the record ends: that crossing is found."""
    t = np.arange(0, 101) / FS                     # 0 .. 5 ms
    speed = 2 * np.pi / (t[-1] - 0.5 / FS)
    sec = poincare_from_samples(t, speed * t, np.sin(speed * t))
    np.testing.assert_allclose(sec.t, [2 * np.pi / speed], rtol=0, atol=1e-12)


def test_crossing_in_the_first_sample_interval_of_a_record_from_t0_is_found():
    """A record starting at t = 0 whose angle passes 2π between its first two samples
    (θ = θ0 + Ω t, θ0 a third of a sample's turn short of 2π): that crossing is at
    (2π - θ0) / Ω, the later ones 2π / Ω apart."""
    t = np.arange(0, 201) / FS                     # 0 .. 10 ms
    speed = 900.0
    theta0 = 2 * np.pi - speed / FS / 3.0
    sec = poincare_from_samples(t, theta0 + speed * t, np.sin(speed * t))
    want = (2 * np.pi - theta0) / speed + 2 * np.pi / speed * np.arange(2)
    assert t[0] < want[0] < t[1]
    np.testing.assert_allclose(sec.t, want, rtol=0, atol=1e-12)
    np.testing.assert_allclose(sec.y, np.sin(speed * want), atol=1e-7)   # spline at the end
