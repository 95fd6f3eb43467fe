"""Generalized HIGS (Section III.C): architectures a and b, cut-off tuning, design point, claims."""

import mpmath
import numpy as np
import pytest

from higsym import FractionalHIGS, simulated_harmonics
from higsym.architectures import (
    GeneralizedHIGS,
    ParallelHIGS,
    alpha_for_phase,
    beta_for_phase,
    complementary_filter,
    cutoff_omega_h,
    phase_range,
    third_harmonic_curves,
)
from higsym.symbolic import architectures as sa
from higsym.symbolic.symbols import alpha, k_h, omega_cf

PAPER_LIST = {0.1: "0.874", 0.2: "0.794", 0.4: "0.716", 0.7: "0.743", 0.9: "0.874", 1.0: "1"}


@pytest.mark.parametrize("a", sorted(PAPER_LIST))
def test_cutoff_tuning_reproduces_the_papers_list(a):
    printed = PAPER_LIST[a]
    digits = len(printed.split(".")[1]) if "." in printed else 0
    assert f"{cutoff_omega_h(a):.{max(digits, 0)}f}" == (printed if digits else f"{float(printed):.0f}")


def test_cutoff_closed_form_is_the_sympy_solution_and_puts_gamma_at_pi_over_2():
    expr = sa.cutoff_omega_h()
    for a, kh, wcf in [(0.3, 2.0, 5.0), (0.68, 1.0, 1.0), (1.0, 0.5, 3.0)]:
        ref = float(expr.subs({alpha: a, k_h: kh, omega_cf: wcf}))
        assert cutoff_omega_h(a, kh, wcf) == pytest.approx(ref, rel=1e-15)
        g = FractionalHIGS(a, cutoff_omega_h(a, kh, wcf), kh).switching_angle(wcf)
        assert g == pytest.approx(np.pi / 2, rel=1e-14)
    with mpmath.workdps(50):
        g = FractionalHIGS("0.4", cutoff_omega_h("0.4", dps=60), 1).switching_angle(1, dps=50)
        assert abs(g - mpmath.pi / 2) < mpmath.mpf("1e-48")
    # alpha = 0: the element is the linear gain min(omega_h, k_h) at every frequency, so no omega_h
    # gives it a cut-off (the paper's "-"); the formula's limit omega_h = k_h makes both modes coincide
    assert cutoff_omega_h(0, 2.5) == 2.5
    w = np.logspace(-3, 3, 7)
    for wh in (0.5, 1.0, 2.0):
        np.testing.assert_allclose(FractionalHIGS(0, wh, 1).describing_function(w), min(wh, 1.0), rtol=1e-15)


def test_architecture_a_is_the_fractional_higs_times_the_filter():
    H = GeneralizedHIGS(0.68, omega_r=2.0)
    n, w = np.arange(1, 10, 2)[:, None], np.logspace(-1, 3, 9)
    np.testing.assert_allclose(H.hosidf(n, w), H.core.hosidf(n, w) * (1 + 1j * n * w / 2.0) ** -0.32, rtol=1e-15)
    # far above omega_r the filter attenuates harmonic n by 1/n**(1 - alpha) (the text's claim)
    N = H.hosidf(np.array([1, 3, 5, 7]), 1e4) / H.core.hosidf(np.array([1, 3, 5, 7]), 1e4)
    np.testing.assert_allclose(np.abs(N / N[0]), np.array([1, 3, 5, 7.0]) ** -0.32, rtol=1e-6)
    assert GeneralizedHIGS(1.0).describing_function(7.0) == FractionalHIGS(1, 1, 1).describing_function(7.0)


def test_architecture_b_adds_the_low_pass_to_n1_only():
    B = ParallelHIGS(0.3, omega_h=2.0, k_h=1.5, omega_r=4.0)
    w = np.logspace(-1, 3, 9)
    higs = FractionalHIGS(1, 2.0, 1.5)
    np.testing.assert_allclose(B.describing_function(w), 0.3 * higs.describing_function(w) + 0.7 / (1 + 1j * w / 4.0),
                               rtol=1e-15)
    np.testing.assert_allclose(B.hosidf(5, w), 0.3 * higs.hosidf(5, w), rtol=1e-15)


@pytest.mark.parametrize("model", [GeneralizedHIGS("0.68"), ParallelHIGS("0.5")])
def test_mpmath_path_agrees_with_float64(model):
    n = np.array([1, 3, 5, 15])
    N64 = model.hosidf(n, 100.0)
    Nmp = model.hosidf(n, "100", dps=40)
    with mpmath.workdps(40):
        for a, b in zip(N64, Nmp):
            assert abs(complex(b) - a) <= 1e-14 * abs(N64[0])


def test_design_point_near_minus_57_degrees():
    pa = np.degrees(np.angle(GeneralizedHIGS(0.68).describing_function(100.0)))
    pb = np.degrees(np.angle(ParallelHIGS(0.5).describing_function(100.0)))
    assert -58 < pa < -56 and -58 < pb < -56  # "a phase lag of -57 deg": exact values in the docs
    a = alpha_for_phase(-57.0, 100.0)
    b = beta_for_phase(-57.0, 100.0)
    assert np.degrees(np.angle(GeneralizedHIGS(a).describing_function(100.0))) == pytest.approx(-57.0, abs=1e-9)
    assert np.degrees(np.angle(ParallelHIGS(b).describing_function(100.0))) == pytest.approx(-57.0, abs=1e-9)
    assert 0.65 < a < 0.70 and 0.49 < b < 0.52


def test_phase_ranges_and_unreachable_target():
    for kind in ("a", "b"):
        lo, hi = phase_range(kind, 100.0)
        assert lo == pytest.approx(np.degrees(-np.arctan(100.0)), abs=1e-9)  # the low-pass filter, param = 0
        assert hi == pytest.approx(np.degrees(np.angle(FractionalHIGS(1, 1, 1).describing_function(100.0))), abs=1e-9)
    with pytest.raises(ValueError, match=r"reachable range .* \[-89.4271, -37.7918\]"):
        alpha_for_phase(-20.0, 100.0)


def test_harmonics_of_both_architectures_at_the_design_point_fall_with_n():
    n = np.arange(1, 16, 2)
    Na = np.abs(GeneralizedHIGS(0.68).hosidf(n, 100.0))
    Nb = np.abs(ParallelHIGS(0.5).hosidf(n, 100.0))
    assert np.all(np.diff(Na) < 0) and np.all(np.diff(Nb) < 0)  # "decreasing for an increasing n"
    assert np.all(Na[1:] < Nb[1:])  # "smaller than those for architecture b"
    assert np.all(np.abs(ParallelHIGS(0.5).hosidf(np.arange(2, 16, 2), 100.0)) == 0)


def _n3_at_phase(phase, w):
    """|N_3| of both architectures tuned (by root finding, not interpolation) to the same phase of N_1."""
    a, b = alpha_for_phase(phase, w), beta_for_phase(phase, w)
    return abs(GeneralizedHIGS(a).hosidf(3, w)), abs(ParallelHIGS(b).hosidf(3, w))


@pytest.mark.parametrize("w", [1.0, 2.0, 10.0, 30.0, 100.0, 1000.0])
def test_third_harmonic_claim_where_it_holds(w):
    curves = third_harmonic_curves(w, samples=101)
    # the HIGS (alpha = beta = 1: "the green dot") has the largest third harmonic of all
    assert np.argmax(curves.n3_a) == len(curves.parameter) - 1 and np.argmax(curves.n3_b) == len(curves.parameter) - 1
    ph, n3a, n3b = curves.at_equal_phase()
    assert n3a[-1] == pytest.approx(n3b[-1], rel=1e-12) and n3a[0] == n3b[0] == 0  # both ends: same system
    upper = (ph > -75) & (ph > ph[0]) & (ph < ph[-1])  # down to -75 degrees the claim holds at every frequency
    assert np.all(n3a[upper] < n3b[upper])
    for phase in np.linspace(ph[0], ph[-1], 7)[1:-1]:
        na, nb = _n3_at_phase(phase, w)
        if w <= 30 or phase > -75:
            assert na < nb, (w, phase)


@pytest.mark.parametrize("w,phase", [(100.0, -88.0), (100.0, -85.0), (1000.0, -85.0), (1000.0, -80.0)])
def test_third_harmonic_claim_fails_near_the_low_pass_end_at_high_frequency(w, phase):
    """The paper: a's third harmonic "is always less" than b's. Not near the low-pass end for omega >> omega_r."""
    na, nb = _n3_at_phase(phase, w)
    assert na > nb


def test_phase_claims_of_section_III():
    w = np.logspace(-4, 8, 601)
    higs_limit = np.degrees(np.angle(FractionalHIGS(1, 1, 1).describing_function(1e12)))
    assert higs_limit == pytest.approx(-38.146, abs=5e-4)
    for a in np.linspace(0, 1, 11):
        ph = np.degrees(np.angle(FractionalHIGS(a, 1, 1).describing_function(w)))
        assert np.all(ph <= 0) and np.all(ph >= higs_limit - 1e-9)
        pa = np.degrees(np.angle(GeneralizedHIGS(a).describing_function(w)))
        assert np.all(pa <= 0) and np.all(pa >= -90)
        # between -38.15 and -90 only above the cut-off: at low frequency the FrHIGS is a gain and C ~ 1
        assert pa[0] > -0.01
        if a < 1:
            assert pa[-1] < higs_limit
    assert np.degrees(np.angle(GeneralizedHIGS(1.0).describing_function(1e6))) > higs_limit


@pytest.mark.parametrize("model,w", [(GeneralizedHIGS(0.68), 100.0), (ParallelHIGS(0.5), 100.0),
                                     (GeneralizedHIGS(0.3, omega_r=2.0), 3.0), (ParallelHIGS(0.8, 2, 1, 3), 3.0)])
def test_time_domain_simulation_agrees_with_the_hosidf(model, w):
    sim = simulated_harmonics(model, w, 7)
    ref = model.hosidf(np.arange(1, 8), w)
    assert np.max(np.abs(sim.N - ref)) <= 1e-5 * abs(ref[0])
    assert sim.steady_state_change < 1e-5


@pytest.mark.parametrize("model", [GeneralizedHIGS(0.68), ParallelHIGS(0.5)])
def test_architecture_simulate_periodic_and_causal(model):
    """simulate() of an architecture: the periodic steady state's FFT is the HOSIDF; causal tends to it."""
    w, M = 100.0, 4096
    t = np.arange(M) * (2 * np.pi / w / M)
    sim = model.simulate(t, np.sin(w * t), periods=2)
    N = 2j * np.fft.rfft(sim.u[-M:])[1:8] / M
    ref = model.hosidf(np.arange(1, 8), w)
    assert np.max(np.abs(N - ref)) <= 1e-5 * abs(ref[0])
    assert sim.core_output is not None and sim.core_output.shape == sim.u.shape


def test_bad_input():
    with pytest.raises(ValueError, match="beta"):
        ParallelHIGS(1.5)
    with pytest.raises(ValueError, match="omega_r"):
        GeneralizedHIGS(0.5, omega_r=0)
    with pytest.raises(ValueError, match="omega_r"):
        ParallelHIGS(0.5, omega_r=float("inf"))
    with pytest.raises(ValueError, match="alpha"):
        cutoff_omega_h(-0.1)
    with pytest.raises(ValueError, match="omega_cf"):
        cutoff_omega_h(0.5, omega_cf=-1)
    with pytest.raises(ValueError, match="reachable"):
        beta_for_phase(-95.0, 100.0)


def test_complementary_filter_limits():
    assert complementary_filter(1.0, 1.0, 5.0) == 1
    assert complementary_filter(0.0, 2.0, 2.0) == pytest.approx(1 / (1 + 1j))
