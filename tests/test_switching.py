"""gamma: closed form against root finding, the limits, the regimes."""

import math

import mpmath
import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from strategies import params

from higsym import FractionalHIGS, regime, regime_boundary_frequency, switching_angle
from higsym.switching import switching_angle_by_root_finding


@pytest.mark.parametrize("dps", [15, 40, 200, 1000])
@pytest.mark.parametrize("case", [("0.68", "1", "1", "100"), ("0.3", "2", "0.5", "7"), ("1", "1", "3", "0.01")])
def test_closed_form_matches_root_finding(case, dps):
    g = switching_angle(*case, dps=dps)
    r = switching_angle_by_root_finding(*case, dps=dps)
    with mpmath.workdps(dps):
        assert abs(g - r) <= mpmath.mpf(10) ** (1 - dps) * abs(r)


@given(params)
def test_float64_gamma_matches_mpmath(p):
    alpha, wh, kh, w = p
    g = switching_angle(*p)
    ref = float(switching_angle(*p, dps=30))
    assert np.isfinite(g)
    # forward error bound: a few ulps of gamma plus the conditioning of gamma on log(rho),
    # |dgamma/dlog(rho)| = 2K/(K**2 + Q**2); float64 log(rho) carries an error ~ eps*(1 + |log terms|)
    rho = wh / kh * w ** -alpha
    K, Q = rho * np.sin(np.pi * alpha / 2), 1 - rho * np.sin(np.pi * (1 - alpha) / 2)
    with np.errstate(over="ignore"):  # Q/K overflows for subnormal K: the conditioning is then 0
        cond = 2 / (K + Q * (Q / K)) if K > 0 else 0.0  # 2K/(K^2 + Q^2) without underflow
    tol = 4 * np.finfo(float).eps * (abs(ref) + cond * (1 + abs(alpha * np.log(w)) + abs(np.log(wh / kh))))
    assert abs(g - ref) <= tol


def test_higs_reduction_alpha_1():
    w = np.logspace(-3, 3, 13)
    np.testing.assert_allclose(switching_angle(1, 2.0, 3.0, w), 2 * np.arctan(3.0 * w / 2.0), rtol=1e-15)


def test_limit_omega_to_infinity_keeps_pi_minus_gamma():
    # pi - gamma ~ 2*rho*sin(phi) = 2e-12 at alpha = 1, omega = 1e12: float64 keeps the digits of gamma
    g = switching_angle(1, 1, 1, 1e12)
    assert g < math.pi and abs(g - float(switching_angle(1, 1, 1, "1e12", dps=40))) < 1e-15


def test_regime_boundary_gamma_to_zero_without_nan():
    wb = regime_boundary_frequency(0.5, 1.0, 1.0)
    assert wb == pytest.approx(0.5, rel=1e-15)  # (cos(pi/4))**2
    w = wb * (1 + np.array([-1e-12, 0.0, 1e-12, 1e-6]))
    g = switching_angle(0.5, 1.0, 1.0, w)
    assert np.all(np.isfinite(g)) and np.all(g >= 0) and g[-1] > 0 and g[0] == 0


@pytest.mark.parametrize("alpha", [1e-9, 1e-6])
def test_alpha_to_zero(alpha):
    # k_h > omega_h: gamma -> pi (integrator regime at alpha = 0); omega_h > k_h: gain
    ref = float(switching_angle(alpha, 1, 2, 10, dps=30))
    assert switching_angle(alpha, 1, 2, 10.0) == pytest.approx(ref, rel=1e-15)
    assert switching_angle(alpha, 1, 2, 10.0) > 3.14
    assert switching_angle(alpha, 2, 1, 10.0) == 0
    assert regime(0.0, 1, 2, 10.0) == "integrator" and switching_angle(0.0, 1, 2, 10.0) == pytest.approx(math.pi)
    assert regime(0.0, 2, 1, 10.0) == "gain"


@pytest.mark.parametrize("dps", [15, 40])
@pytest.mark.parametrize("alpha", [1.66e-267, 5e-324, 1e-300, 1e-30, 0.0])
def test_root_finding_matches_the_closed_form_down_to_alpha_0(alpha, dps):
    # subnormal alpha included: pi - gamma = 2*atan(q/|c|) <= 2*q/|c| with q = rho*sin(pi*alpha/2) and
    # c = rho*cos(pi*alpha/2) - 1, far below pi's spacing at these digits
    for wh, kh, w in ((0.1, 1.0, 1.0), (1.0, 2.0, 1e3)):
        g = switching_angle(alpha, wh, kh, w, dps=dps)
        r = switching_angle_by_root_finding(alpha, wh, kh, w, dps=dps)
        with mpmath.workdps(dps + 20):
            rho = mpmath.mpf(wh) / kh * mpmath.power(w, -mpmath.mpf(alpha))
            bound = 2 * rho * mpmath.sin(mpmath.pi * alpha / 2) / (1 - rho * mpmath.cos(mpmath.pi * alpha / 2))
            assert abs(g - r) <= mpmath.mpf(10) ** (1 - dps) * abs(r)
            assert -mpmath.mpf(10) ** (1 - dps) <= mpmath.pi - g <= bound + mpmath.mpf(10) ** (1 - dps)


def test_alpha_to_one():
    a = 1 - 1e-9
    assert switching_angle(a, 1, 1, 3.0) == pytest.approx(float(switching_angle(a, 1, 1, 3, dps=30)), rel=1e-15)


def test_gain_regime_returns_zero_not_the_printed_negative_angle():
    m = FractionalHIGS(0.5, 1.0, 1.0)
    assert m.regime(0.1) == "gain" and m.switching_angle(0.1) == 0.0
    assert m.regime(1.0) == "integrator-gain"


def test_exact_decimal_parameters_at_dps():
    a = switching_angle("0.68", 1, 1, 100, dps=60)
    b = switching_angle(0.68, 1, 1, 100, dps=60)  # the double nearest 0.68
    with mpmath.workdps(60):
        assert abs(a - b) > mpmath.mpf("1e-20")


@pytest.mark.parametrize("kwargs,match", [
    (dict(alpha=1.5), "alpha must be in \\[0, 1\\]"),
    (dict(alpha=-0.1), "alpha"),
    (dict(alpha=float("nan")), "alpha"),
    (dict(omega_h=0), "omega_h must be positive"),
    (dict(k_h=-1), "k_h must be positive"),
    (dict(omega=float("inf")), "omega must be positive and finite"),
    (dict(omega=[1.0, float("nan")]), "omega"),
])
def test_bad_input(kwargs, match):
    args = dict(alpha=0.5, omega_h=1.0, k_h=1.0, omega=1.0) | kwargs
    with pytest.raises(ValueError, match=match):
        switching_angle(**args)


def test_bad_dps_and_types():
    with pytest.raises(ValueError, match="dps"):
        switching_angle(0.5, 1, 1, 1, dps=0)
    with pytest.raises(TypeError, match="dps"):
        switching_angle(0.5, 1, 1, 1, dps=2.5)
    with pytest.raises(TypeError, match="omega_h"):
        switching_angle(0.5, object(), 1, 1)


@given(st.floats(0.01, 1.0), st.floats(-3, 3))
def test_regime_boundary(alpha, logw):
    wb = regime_boundary_frequency(alpha, 1.0, 1.0)
    w = 10.0 ** logw
    if wb == 0:
        assert regime(alpha, 1.0, 1.0, w) == "integrator-gain"
    elif abs(w / wb - 1) > 1e-9:
        assert (regime(alpha, 1.0, 1.0, w) == "gain") == (w < wb)
