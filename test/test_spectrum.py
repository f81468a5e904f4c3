"""Spectrum, full spectrum, dominant lines and synchronous orders on signals made here."""
import numpy as np
import pytest

from rotor_rub_sim.signals.spectrum import (amplitude_spectrum, dominant_lines, full_spectrum,
                                             order_amplitude, synchronous_orders)

FS = 2000.0      # Hz
N = 4000         # samples: 2 s, bin width 0.5 Hz
T = np.arange(N) / FS
HANN_SCALLOP = 0.8488  # Hann worst-case scalloping gain (-1.42 dB), Harris 1978 Table 1


def test_on_bin_sine_reads_its_amplitude():
    """Coherent-gain correction (Harris 1978): a 2.5 µm sine on bin 200 reads 2.5 µm (0.5 %)."""
    spec = amplitude_spectrum(2.5e-6 * np.cos(2 * np.pi * 100.0 * T + 0.7), FS).in_micrometres()
    assert spec.unit == "um"
    assert spec.amplitude[200] == pytest.approx(2.5, rel=5e-3)


@pytest.mark.parametrize("window", ["hann", "boxcar"])
def test_on_bin_sine_exact_for_any_window(window):
    """Periodic windows are exact on bin (DFT orthogonality): error below 1e-12."""
    spec = amplitude_spectrum(1.3 * np.sin(2 * np.pi * 150.0 * T), FS, window=window)
    assert spec.amplitude[300] == pytest.approx(1.3, rel=1e-12)


def test_off_bin_sine_within_scalloping_bound():
    """Half a bin off, the Hann peak bin reads between 0.8488 A (Harris 1978) and A."""
    spec = amplitude_spectrum(np.cos(2 * np.pi * 100.25 * T), FS)
    peak = spec.amplitude.max()
    assert HANN_SCALLOP * 0.999 <= peak <= 1.0
    assert peak == pytest.approx(HANN_SCALLOP, rel=2e-3)


def test_dominant_lines_refine_off_bin_lines():
    """Window-response refinement: off-bin lines to 1e-3 bin and 0.1 % in amplitude."""
    x = 2.0 * np.cos(2 * np.pi * 60.37 * T) + 0.5 * np.cos(2 * np.pi * 181.11 * T + 1.0)
    lines = dominant_lines(amplitude_spectrum(x, FS), n=5)
    assert len(lines) == 2
    assert lines[0].frequency_hz == pytest.approx(60.37, abs=5e-4)
    assert lines[0].amplitude == pytest.approx(2.0, rel=1e-3)
    assert lines[1].frequency_hz == pytest.approx(181.11, abs=5e-4)
    assert lines[1].amplitude == pytest.approx(0.5, rel=1e-3)


def test_orders_from_running_speed():
    """Order = f / (Ω/2π): lines at 1X and 2.5X of Ω = 2π·40 rad/s read orders 1 and 2.5."""
    speed = 2 * np.pi * 40.0
    x = np.cos(speed * T) + 0.4 * np.cos(2.5 * speed * T)
    spec = amplitude_spectrum(x, FS, speed=speed)
    assert spec.order[80] == pytest.approx(1.0)
    orders = sorted(line.order for line in dominant_lines(spec))
    assert orders == pytest.approx([1.0, 2.5], abs=1e-9)


def test_multichannel_matches_single_channel():
    """Axis-0 transform: each column of a 2-channel input equals its own spectrum."""
    x = np.stack([np.cos(2 * np.pi * 50 * T), 3 * np.sin(2 * np.pi * 70 * T)], axis=1)
    both = amplitude_spectrum(x, FS)
    assert np.allclose(both.amplitude[:, 1], amplitude_spectrum(x[:, 1], FS).amplitude)


def test_full_spectrum_forward_circle_is_forward_only():
    """z = R e^{+iωt} (turning +x → +y): forward R at ω, backward zero everywhere."""
    r, f = 3e-5, 45.0
    full = full_spectrum(r * np.cos(2 * np.pi * f * T), r * np.sin(2 * np.pi * f * T), FS)
    assert full.forward.amplitude[90] == pytest.approx(r, rel=1e-12)
    assert full.backward.amplitude.max() < 1e-12 * r


def test_full_spectrum_backward_circle_is_backward_only():
    """z = R e^{-iωt}: backward R at ω, forward zero everywhere."""
    r, f = 3e-5, 45.0
    full = full_spectrum(r * np.cos(2 * np.pi * f * T), -r * np.sin(2 * np.pi * f * T), FS)
    assert full.backward.amplitude[90] == pytest.approx(r, rel=1e-12)
    assert full.forward.amplitude.max() < 1e-12 * r


def test_full_spectrum_splits_an_ellipse():
    """(a cos ωt, b sin ωt) = (a+b)/2 e^{iωt} + (a-b)/2 e^{-iωt}: both halves read their share."""
    a, b, f = 5.0, 2.0, 45.0
    full = full_spectrum(a * np.cos(2 * np.pi * f * T), b * np.sin(2 * np.pi * f * T), FS)
    assert full.forward.amplitude[90] == pytest.approx((a + b) / 2, rel=1e-12)
    assert full.backward.amplitude[90] == pytest.approx((a - b) / 2, rel=1e-12)


def test_1x_amplitude_and_phase_exact_with_2x_present():
    """Least squares over 20 whole revolutions: A cos(Ωt+φ) + 0.3A cos(2Ωt+φ2) → (A, φ) to 1e-12."""
    speed, amp, phi = 2 * np.pi * 25.0, 4e-6, -2.1
    key = 0.013                                   # keyphasor mark: θ = Ω (t - key)
    theta = speed * (T[:1600] - key)              # 1600 samples = 20 revolutions
    x = amp * np.cos(theta + phi) + 0.3 * amp * np.cos(2 * theta + 0.4)
    one = order_amplitude(x, FS, speed, 1.0, key_time=key)
    assert one.amplitude == pytest.approx(amp, rel=1e-12)
    assert one.phase == pytest.approx(phi, abs=1e-12)
    two = order_amplitude(x, FS, speed, 2.0, key_time=key)
    assert (two.amplitude, two.phase) == pytest.approx((0.3 * amp, 0.4), rel=1e-12, abs=1e-12)


def test_joint_order_fit_exact_on_partial_revolutions():
    """Joint fit of 1, 2, 3, 1/2, 1/3X: exact for those orders on 13.37 revolutions."""
    speed = 2 * np.pi * 25.0
    theta = speed * T[:1070]
    truth = {1.0: (1.0, 0.3), 2.0: (0.2, -1.0), 3.0: (0.05, 2.0),
             0.5: (0.4, 1.2), 1 / 3: (0.1, -0.5)}
    x = 0.7 + sum(a * np.cos(k * theta + p) for k, (a, p) in truth.items())
    for comp in synchronous_orders(x, FS, speed):
        assert (comp.amplitude, comp.phase) == pytest.approx(truth[comp.order], abs=1e-10)


def test_order_fit_follows_a_speed_ramp_through_theta():
    """Order tracking on θ(t) = Ω0 t + ½ Ω̇ t²: A cos(θ + φ) → (A, φ) exactly."""
    theta = 150.0 * T + 0.5 * 40.0 * T**2
    comp = order_amplitude(2.0 * np.cos(theta + 0.9), FS, 150.0, theta=theta)
    assert (comp.amplitude, comp.phase) == pytest.approx((2.0, 0.9), abs=1e-12)


@pytest.mark.parametrize("window", ["hann", "boxcar", "blackman", "hamming", ("tukey", 0.3)])
def test_window_gain_from_its_lines_equals_the_dtft_sum(window):
    """Cosine-sum windows are summed from their few DFT lines (Dirichlet kernels); the
    value must be the DTFT over the samples to round-off, at every offset and length."""
    from rotor_rub_sim.signals.spectrum import _window, _window_gain, _window_lines
    for n in (64, 1001, 47_006):
        w = _window(window, n)
        m = np.arange(n)
        for d in (0.0, 0.13, 0.5, 0.77, 1.0, 1.5):
            direct = abs(np.sum(w * np.exp(-2j * np.pi * d * m / n))) / w.sum()
            assert _window_gain(w, d, window) == pytest.approx(direct, abs=1e-12)
    lines = _window_lines(window, 64)
    assert (lines is None) == (window == ("tukey", 0.3))   # not a short cosine sum
    if window == "hann":
        assert [k for k, _ in lines] == [0.0, 1.0, -1.0]


def test_order_fit_by_normal_equations_equals_least_squares():
    """The joint order fit solves the normal equations when they are well conditioned:
    the SVD least-squares answer to round-off, multi-channel too; short records take
    the SVD itself."""
    from rotor_rub_sim.signals.spectrum import synchronous_orders
    rng = np.random.default_rng(3)
    theta = np.cumsum(rng.uniform(0.01, 0.02, 20_000))
    x = rng.normal(size=(20_000, 4)) + 3 * np.cos(theta + 0.4)[:, None]
    orders = (1.0, 2.0, 0.5)
    A = np.column_stack([np.ones_like(theta)] + [f(k * theta) for k in orders
                                                  for f in (np.cos, np.sin)])
    coef = np.linalg.lstsq(A, x, rcond=None)[0]
    got = synchronous_orders(x, 1.0, 1.0, orders, theta=theta)
    for i, c in enumerate(got):
        a, b = coef[1 + 2 * i], coef[2 + 2 * i]
        np.testing.assert_allclose(c.amplitude, np.hypot(a, b), rtol=1e-10, atol=1e-13)
    short = synchronous_orders(x[:20], 1.0, 1.0, orders, theta=theta[:20])
    assert np.all(np.isfinite(short[0].amplitude))


def test_line_exactly_between_two_bins():
    """Two equal largest bins: the line is half-way between them and reads its amplitude
    divided by Hann's half-bin gain 8 / (3 pi) (Harris 1978), so 1 / 0.8488."""
    from rotor_rub_sim.signals.spectrum import Spectrum
    df = FS / N
    amp = np.zeros(N // 2 + 1)
    amp[119:123] = [0.2, 1.0, 1.0, 0.2]
    spec = Spectrum(np.arange(amp.size) * df, amp, "hann", N)
    (line,) = dominant_lines(spec, n=1)
    assert line.frequency_hz == pytest.approx(120.5 * df, abs=1e-9)
    assert line.amplitude == pytest.approx(3 * np.pi / 8, rel=1e-5)
    assert HANN_SCALLOP == pytest.approx(8 / (3 * np.pi), abs=1e-4)


def test_zero_hz_and_nyquist_bins_read_the_amplitude():
    """Boxcar, no mean removal: an offset c reads c at 0 Hz, A (-1)^n reads A at Nyquist
    (|X| = c N and A N there, the one-sided factor 2 not applied)."""
    n = np.arange(N)
    spec = amplitude_spectrum(0.7 + 0.3 * (-1.0) ** n, FS, window="boxcar", remove_mean=False)
    assert spec.amplitude[0] == pytest.approx(0.7, rel=1e-12)
    assert spec.amplitude[-1] == pytest.approx(0.3, rel=1e-12)
    assert spec.frequency_hz[-1] == FS / 2
    odd = amplitude_spectrum(0.7 + np.zeros(N - 1), FS, window="boxcar", remove_mean=False)
    assert odd.amplitude[0] == pytest.approx(0.7, rel=1e-12)


def test_order_fit_default_time_origin_is_zero():
    """Sample j at j / fs and the keyphasor at t = 0 unless told: 3 cos(Ωt + 0.5) reads
    phase 0.5 at 10.25 rev/s (an origin of 1 s would add 0.25 rev = π/2)."""
    w = 2 * np.pi * 10.25
    x = 3 * np.cos(w * T + 0.5)
    c = order_amplitude(x, FS, w)
    assert (c.amplitude, c.phase) == (pytest.approx(3.0, rel=1e-12), pytest.approx(0.5, abs=1e-12))
    (j,) = synchronous_orders(x, FS, w, (1.0,))
    assert j.phase == pytest.approx(0.5, abs=1e-12)
    shifted = order_amplitude(x, FS, w, t0=0.1, key_time=0.1)
    assert shifted.phase == pytest.approx(0.5, abs=1e-12)
    late = order_amplitude(x, FS, w, key_time=0.01)              # θ = Ω (t - 0.01)
    assert late.phase == pytest.approx(np.angle(np.exp(1j * (0.5 + w * 0.01))), abs=1e-12)
