"""The closed form (route 1) against mpmath quadrature of the model's output (route 2)."""

import mpmath
import numpy as np
import pytest
from hypothesis import example, given, settings
from strategies import params

from higsym import FractionalHIGS, coefficients, describing_function, hosidf, quadrature

ODD_TO_101 = list(range(1, 102, 2))


@settings(max_examples=8)
@given(params)
@example((1.66e-267, 0.1, 1.0, 1.0))  # found by hypothesis (issue 31): route 2's root search at subnormal alpha
def test_closed_form_matches_quadrature_dps40(p):
    alpha, wh, kh, w = p
    quad = quadrature.coefficients(alpha, wh, kh, ODD_TO_101, w, dps=40)
    a, b = coefficients(alpha, wh, kh, ODD_TO_101, w, dps=40)
    with mpmath.workdps(40):
        n1 = mpmath.hypot(*quad[0])
        worst = max(max(abs(qa - ca), abs(qb - cb)) for (qa, qb), ca, cb in zip(quad, a, b)) / n1
    assert worst <= mpmath.mpf("1e-30"), (p, worst)


@pytest.mark.parametrize("p", [
    (1.0, 1.0, 1.0, 1.0), (0.68, 1.0, 1.0, 100.0), (0.0, 1.0, 2.0, 5.0), (0.0, 2.0, 1.0, 5.0),
    (0.5, 1.0, 1.0, 0.1), (1e-9, 1.0, 2.0, 1e3), (1 - 1e-9, 1e3, 1e-3, 1e-6), (0.3, 1e-3, 1e3, 1e6),
])
def test_closed_form_matches_quadrature_every_regime(p):
    test_closed_form_matches_quadrature_dps40.hypothesis.inner_test(p)


@given(params)
def test_float64_matches_mpmath(p):
    alpha, wh, kh, w = p
    n = np.arange(1, 102, 2)
    a, b = coefficients(alpha, wh, kh, n, w)
    am, bm = coefficients(alpha, wh, kh, n, w, dps=30)
    n1 = abs(complex(float(bm[0]), float(am[0])))
    err = max(np.max(np.abs(a - am.astype(float))), np.max(np.abs(b - bm.astype(float)))) / n1
    assert err <= 1e-12, (p, err)


def test_even_harmonics_vanish_and_broadcasting():
    m = FractionalHIGS(0.4, 1.5, 0.7)
    N = m.hosidf(np.arange(1, 9)[:, None], np.array([0.5, 2.0, 30.0]))
    assert N.shape == (8, 3)
    assert np.all(N[1::2] == 0)
    np.testing.assert_allclose(N[0], m.describing_function(np.array([0.5, 2.0, 30.0])), rtol=0, atol=0)


def test_coefficients_scale_with_e_hat():
    a1, b1 = coefficients(0.5, 1, 1, 3, 2.0, e_hat=1.0)
    a2, b2 = coefficients(0.5, 1, 1, 3, 2.0, e_hat=2.5)
    assert a2 == pytest.approx(2.5 * a1, rel=1e-15) and b2 == pytest.approx(2.5 * b1, rel=1e-15)


def test_gain_and_integrator_regimes_are_linear():
    assert describing_function(0.5, 1, 1, 0.1) == pytest.approx(1.0)  # gain: u = k_h*e
    assert describing_function(0.0, 1.0, 2.0, 5.0) == pytest.approx(1.0)  # integrator: u = omega_h*e
    assert hosidf(0.0, 1.0, 2.0, 3, 5.0) == 0


def test_higs_high_frequency_phase_is_minus_38_15_degrees():
    N = describing_function(1, 1, 1, 1e9)
    assert np.degrees(np.angle(N)) == pytest.approx(-np.degrees(np.arctan(np.pi / 4)) - 0.0, abs=1e-6)
    assert np.degrees(np.angle(N)) == pytest.approx(-38.146, abs=1e-3)


def test_mp_results_have_requested_precision_and_type():
    a, b = coefficients("0.68", 1, 1, 5, 100, dps=50)
    assert isinstance(a, mpmath.mpf)
    N = hosidf("0.68", 1, 1, [1, 3], 100, dps=50)
    assert N.dtype == object and isinstance(N[0], mpmath.mpc)


@pytest.mark.parametrize("n", [0, -1, 2.5, "3", True])
def test_bad_n(n):
    with pytest.raises((ValueError, TypeError), match="n must be a positive integer"):
        hosidf(0.5, 1, 1, n, 1.0)


def test_bad_e_hat():
    with pytest.raises(ValueError, match="e_hat"):
        coefficients(0.5, 1, 1, 1, 1.0, e_hat=0)


def test_parameter_types_int_float_str_fraction_mpf():
    from fractions import Fraction

    ref = coefficients(0.5, 1.0, 2.0, 3, 1.5)
    for a, wh, kh, w in [(Fraction(1, 2), 1, 2, Fraction(3, 2)), ("0.5", "1", "2", "1.5"),
                         (mpmath.mpf("0.5"), mpmath.mpf(1), 2, mpmath.mpf("1.5")), (np.float64(0.5), 1, 2.0, 1.5)]:
        got = coefficients(a, wh, kh, 3, w)
        np.testing.assert_allclose(got, ref, rtol=1e-14)
        exact = coefficients(a, wh, kh, 3, w, dps=40)
        with mpmath.workdps(40):
            assert abs(exact[0] - coefficients("0.5", "1", "2", 3, "1.5", dps=40)[0]) < mpmath.mpf("1e-39")


_CACHED = r"""
import numpy as np
import higsym
from higsym import _compiled
from higsym.harmonics import generated_kernels, harmonic_range
higsym.hosidf(0.5, 1, 1, [1, 3, 5], 10.0)
harmonic_range(0.5, 1, 1, np.arange(1, 102, 2), [1.0, 10.0], compiled=True)
loops = _compiled.harmonic_loops(generated_kernels()[2])
print(sum(len(f.stats.cache_hits) for f in loops), sum(len(f.stats.cache_misses) for f in loops))
"""


def test_compiled_loops_are_loaded_from_the_disk_cache_in_a_fresh_process():
    """numba's cache (``cache=True``): the second fresh process loads both loops, compiling neither."""
    import subprocess
    import sys

    from higsym.harmonics import compiled_available

    if not compiled_available():
        pytest.skip("numba is not installed")
    for _ in range(2):  # the first run fills the cache if it is empty
        out = subprocess.run([sys.executable, "-c", _CACHED], capture_output=True, text=True, check=True).stdout
    hits, misses = map(int, out.split())
    assert (hits, misses) == (2, 0)


def test_compiled_loops_are_keyed_on_the_kernel_source():
    """A regenerated ``kernel_scalar`` is a new cache key: the loops close over a stamp of its source."""
    from higsym import _compiled
    from higsym.harmonics import compiled_available, generated_kernels

    if not compiled_available():
        pytest.skip("numba is not installed")
    scalar = generated_kernels()[2]
    for loop in _compiled.harmonic_loops(scalar):
        cells = [c.cell_contents for c in loop.py_func.__closure__]
        assert cells == [_compiled.source_stamp(scalar)]
