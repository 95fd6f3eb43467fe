"""The SymPy derivation: each step checked symbolically, and numerically where SymPy cannot decide."""

import mpmath
import pytest
import sympy as sp

from higsym import harmonics
from higsym.symbolic import harmonics as sh
from higsym.symbolic import model, switching
from higsym.symbolic.symbols import K, P, Q, alpha, e_hat, gamma, k_h, n, omega, omega_h, phi, tau


def test_integrator_output_is_first_line_of_eq_Fr_HIGS_TD():
    printed = P * (sp.sin(tau - phi) + sp.sin(phi))
    assert sp.simplify(sp.expand_trig(model.integrator_output() - printed)) == 0


def test_half_wave_symmetry():
    assert model.half_wave_symmetry() == {"integrator": 0, "gain": 0}


def test_even_harmonics_vanish():
    assert sh.harmonics_vanish_for_even_n() == sp.zeros(2, 1)


def test_switching_roots_and_eq_gamma():
    roots = switching.solve_half_angle()
    assert 0 in roots and len(roots) == 2
    g = switching.gamma_closed_form()
    assert sp.simplify(sp.tan(g / 2) - sp.tan(switching.gamma_printed() / 2)) == 0
    assert sp.simplify(sp.tan(g / 2) - Q / K) == 0


def test_gain_regime_condition_is_Q_negative():
    cond = switching.gain_regime_condition()
    assert sp.simplify(cond.lhs * e_hat + Q) == 0


def test_regime_boundary_frequency_zeroes_Q():
    wb = switching.regime_boundary_frequency()
    assert sp.simplify(sp.powdenest(Q.subs(omega, wb), force=True)) == 0


def test_reduced_equals_direct_n1_symbolically():
    for direct, reduced in zip(sh.coefficients_direct(1), sh.coefficients_reduced(1)):
        assert sp.simplify(sh.evaluate_basis(reduced) - direct) == 0


@pytest.mark.parametrize("point", [
    dict(alpha=sp.Rational(3, 7), omega_h=sp.Rational(13, 10), k_h=sp.Rational(7, 10), omega=sp.Rational(5, 2),
         e_hat=sp.Rational(3, 2), gamma=sp.Rational(11, 10), n=7),
    dict(alpha=sp.Rational(9, 10), omega_h=3, k_h=sp.Rational(1, 3), omega=40, e_hat=1, gamma=3, n=101),
])
def test_reduced_equals_direct_general_n_numerically(point):
    args = (alpha, omega_h, k_h, omega, e_hat, gamma, n)
    vals = [point[str(s)] for s in args]
    with mpmath.workdps(40):
        vals = [mpmath.mpf(v.p) / v.q if isinstance(v, sp.Rational) else mpmath.mpf(v) for v in vals]
        for direct, reduced in zip(sh.coefficients_direct(), sh.coefficients_reduced()):
            d = sp.lambdify(args, direct, modules="mpmath")(*vals)
            r = sp.lambdify(args, sh.evaluate_basis(reduced), modules="mpmath")(*vals)
            assert abs(d - r) <= mpmath.mpf("1e-35") * (1 + abs(d))


def test_alpha1_reduces_to_corrected_HDF():
    diff = sh.describing_function_alpha1() - sh.hdf_corrected()
    assert sp.simplify(sp.expand_complex(sp.expand(diff))) == 0


@pytest.mark.parametrize("a,wh,kh,w,nn", [
    ("0.68", "1", "1", "100", 1), ("0.68", "1", "1", "100", 3), ("0.2", "0.5", "3", "0.7", 25),
    ("1", "2", "1", "0.3", 1), ("0.999", "0.01", "7", "1e4", 101),
])
def test_numeric_kernel_matches_lambdified_direct_derivation(a, wh, kh, w, nn):
    """The numeric kernel against the SymPy direct form, lambdified to mpmath, at 50 digits."""
    direct = sh.coefficients_direct(1 if nn == 1 else None)
    args = (alpha, omega_h, k_h, omega, e_hat, gamma, n)
    fns = [sp.lambdify(args, expr, modules="mpmath") for expr in direct]
    with mpmath.workdps(60):
        from higsym.switching import switching_angle
        g = switching_angle(a, wh, kh, w, dps=60)
        vals = (mpmath.mpf(a), mpmath.mpf(wh), mpmath.mpf(kh), mpmath.mpf(w), mpmath.mpf(1), g, nn)
        expected = [f(*vals) for f in fns]
    got = harmonics.coefficients(a, wh, kh, nn, w, dps=50)
    for e_, g_ in zip(expected, got):
        assert abs(e_ - g_) <= mpmath.mpf("1e-48") * (abs(e_) + mpmath.mpf("1e-10"))
