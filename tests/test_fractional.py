"""Fractional operators: eq. Frsin, mpmath.differint, the Grünwald-Letnikov convergence order."""

import mpmath
import numpy as np
import pytest

from higsym.timedomain.operators import PeriodicSignal, grunwald_letnikov, spectral_derivative


@pytest.mark.parametrize("q", [0.0, 0.05, 0.32, 0.5, 0.9, 1.0])
def test_spectral_derivative_of_sine_is_eq_Frsin(q):
    w = 3.0
    h = 2 * np.pi / w / 512
    t = np.arange(512) * h
    d = spectral_derivative(np.sin(w * t), h, q)
    np.testing.assert_allclose(d, w**q * np.sin(w * t + np.pi * q / 2), atol=1e-12 * w)


def test_periodic_signal_between_samples_and_antiderivative():
    t = np.arange(64) * (2 * np.pi / 64)
    x = np.sin(t) + 0.7 * np.sin(3 * t)
    sig = PeriodicSignal(t, x)
    s = np.array([0.1234, 2.5, 5.9])
    q = 0.4
    exact = np.sin(s + np.pi * q / 2) + 0.7 * 3**q * np.sin(3 * s + np.pi * q / 2)
    np.testing.assert_allclose(sig.evaluate(s, q), exact, atol=1e-13)
    # d/dt of the antiderivative is the derivative: compare with a central difference
    eps = 1e-6
    fd = (sig.integral_of_derivative(s + eps, q) - sig.integral_of_derivative(s - eps, q)) / (2 * eps)
    np.testing.assert_allclose(fd, exact, atol=1e-8)


def _f(s):
    return s**2 * np.exp(-s) * np.sin(2 * s)


def _reference(x, q):
    with mpmath.workdps(25):
        return float(mpmath.differint(lambda s: s**2 * mpmath.exp(-s) * mpmath.sin(2 * s), x, q))


@pytest.mark.parametrize("q", [0.3, 0.6, 0.85])
def test_grunwald_letnikov_against_mpmath_differint_first_order(q):
    ref = _reference(2.0, q)
    errs = []
    for M in (400, 800, 1600, 3200):
        h = 2.0 / M
        t = np.arange(M + 1) * h
        errs.append(abs(grunwald_letnikov(_f(t), h, q)[-1] - ref))
    orders = np.log2(np.array(errs[:-1]) / np.array(errs[1:]))
    assert errs[-1] < 2e-3
    np.testing.assert_allclose(orders, 1.0, atol=0.05)


def test_grunwald_letnikov_order_zero_and_one():
    h = 1e-3
    t = np.arange(2001) * h
    x = _f(t)
    np.testing.assert_array_equal(grunwald_letnikov(x, h, 0.0), x)
    d1 = grunwald_letnikov(x, h, 1.0)  # backward difference
    np.testing.assert_allclose(d1[1:], np.diff(x) / h)


@pytest.mark.parametrize("bad", [
    lambda: spectral_derivative(np.ones(8), 0.1, 1.5),
    lambda: grunwald_letnikov(np.array([0.0, np.nan, 1.0]), 0.1, 0.5),
    lambda: grunwald_letnikov(np.ones(4), -1.0, 0.5),
    lambda: PeriodicSignal(np.array([0.0, 1.0, 1.0, 2.0]), np.ones(4)),
    lambda: PeriodicSignal(np.array([0.0, 1.0, 3.0, 4.0]), np.ones(4)),
    lambda: PeriodicSignal(np.arange(5.0), np.ones(4)),
])
def test_bad_input(bad):
    with pytest.raises(ValueError):
        bad()


def test_product_integration_is_exact_for_piecewise_linear_input():
    """I^nu of x(t) = t (linear, so its interpolant is exact) is t**(1 + nu)/Gamma(2 + nu)."""
    from math import gamma

    from higsym.timedomain.operators import hat_weights, product_weights

    h, count = 1e-2, 400
    t = np.arange(count) * h
    for nu in (0.3, 0.68, 1.0):
        A, B = product_weights(nu, 0.0, h, count)
        y = np.convolve(t, hat_weights(A, B))[:count] - t[0] * (A - B)
        np.testing.assert_allclose(y[1:], t[1:] ** (1 + nu) / gamma(2 + nu), rtol=1e-12)


@pytest.mark.parametrize("order", [1.0, 0.32, 0.5])
def test_fractional_low_pass_converges_to_its_frequency_response_at_second_order(order):
    from higsym.timedomain.filters import fractional_low_pass

    w, wr = 10.0, 1.0
    errs = []
    for M in (256, 1024):
        T = 2 * np.pi / w
        periods = int(40 / T) + 1
        h = T / M
        t = np.arange(periods * M) * h
        y = fractional_low_pass(np.sin(w * t), h, order, wr)[-M:]
        N1 = 2j * np.fft.rfft(y)[1] / M
        ref = (1 + 1j * w / wr) ** -order
        errs.append(abs(N1 - ref) / abs(ref))
    assert errs[1] < 5e-6 and 14 < errs[0] / errs[1] < 18  # order 2: a factor 16 for 4x the samples


def test_fractional_low_pass_bad_input():
    from higsym.timedomain.filters import fractional_low_pass

    with pytest.raises(ValueError, match="omega_r"):
        fractional_low_pass(np.ones(8), 0.1, 0.5, 0.0)
    with pytest.raises(ValueError, match="order"):
        fractional_low_pass(np.ones(8), 0.1, 1.5, 1.0)
