"""Route 2 (higsym.quadrature) against the closed form, per coefficient, next to the regime boundary and away
from it; its resolution flags; and the verification gate's handling of a point route 2 cannot decide."""

import mpmath
import pytest

from higsym import quadrature
from higsym.harmonics import coefficients as closed_form
from higsym.switching import switching_angle
from higsym.verification import VerificationUnresolved, verify

NS = [1, 3, 5, 25, 101]
ISSUE_POINT = "0.50000000000000000000000015"  # issue 25: 3e-25 above omega_b = 0.5, gamma = 3.0e-25


def near_boundary(distance: str, digits: int = 400) -> str:
    """omega = 0.5*(1 + distance) (alpha = 0.5, omega_h = k_h = 1: omega_b = 0.5), as a string of ``digits`` digits."""
    with mpmath.workdps(digits + 20):
        return mpmath.nstr(mpmath.mpf("0.5") * (1 + mpmath.mpf(distance)), digits)


POINTS = {
    "issue 25": ("0.5", "1", "1", ISSUE_POINT),
    **{f"boundary + {d}": ("0.5", "1", "1", near_boundary(d)) for d in ("2e-41", "2e-61", "2e-101", "2e-301")},
    "design point": ("0.68", "1", "1", "100"),
    "HIGS, gamma near pi": ("1", "1", "1", "1000"),
}


def assert_matches_closed_form(alpha, omega_h, k_h, omega, ns, dps, e_hat="1", ref_dps=None):
    """Route 2 at ``dps`` against the closed form at ``ref_dps`` (default ``dps + 20``) digits."""
    ref_dps = ref_dps or dps + 20
    q = quadrature.coefficients(alpha, omega_h, k_h, ns, omega, e_hat=e_hat, dps=dps)
    a, b = closed_form(alpha, omega_h, k_h, ns, omega, e_hat=e_hat, dps=ref_dps)
    with mpmath.workdps(ref_dps):
        n1 = abs(mpmath.mpc(b[0], a[0])) if ns[0] == 1 else q.n1
        tol = mpmath.mpf(10) ** -dps
        for k, (qa, qb), ca, cb, flags in zip(ns, q, a, b, q.resolved):
            for name, x, c, flag in (("a", qa, ca, flags[0]), ("b", qb, cb, flags[1])):
                err = abs(x - c)
                assert err <= tol * n1, (name, k, err)  # dps digits of |N_1|, everywhere
                assert c != 0 and flag, (name, k, c)  # every coefficient here is resolvable ...
                assert err <= tol * abs(c), (name, k, err / abs(c))  # ... and has dps digits of itself
    assert q.all_resolved and q.error_n1 <= 10.0 ** -dps
    return q


@pytest.mark.parametrize("dps", [50, 110])
@pytest.mark.parametrize("label", list(POINTS))
def test_route_2_has_dps_digits_of_every_coefficient(label, dps):
    assert_matches_closed_form(*POINTS[label], NS, dps)


def test_the_issue_point_against_the_independent_200_digit_reference():
    """The values of issue 25, from an independent closed form and quadrature at 200 digits."""
    q = quadrature.coefficients("0.5", 1, 1, [3, 5], ISSUE_POINT, dps=110)
    (a3, b3), (a5, b5) = q
    assert mpmath.nstr(a3, 12) == mpmath.nstr(a5, 12) == "-1.43239448783e-75"
    assert mpmath.nstr(b3, 12) == "-6.44577519522e-100"
    assert mpmath.nstr(b5, 12) == "-1.07429586587e-99"  # was -5.37e-86
    # at 40 digits the same coefficients, not noise of 1e-56
    low = quadrature.coefficients("0.5", 1, 1, [3, 5], ISSUE_POINT, dps=40)
    assert low.all_resolved
    for (x, y), (xr, yr) in zip(low, q):
        assert abs(x - xr) <= 1e-40 * abs(xr) and abs(y - yr) <= 1e-40 * abs(yr)


def test_exact_zeros_come_out_exact():
    # even harmonics (half-wave symmetry) and the gain regime (u = k_h*e): zero with zero error
    q = quadrature.coefficients("0.5", 1, 1, [1, 2, 3, 4], "2", dps=30)
    assert q[1] == (0, 0) and q[3] == (0, 0) and q.error[1] == (0, 0) and q.all_resolved
    g = quadrature.coefficients("0.5", 1, 1, [1, 3], "0.4", e_hat="2", dps=30)
    assert g == [(0, 2), (0, 0)] and g.all_resolved
    # the integrator regime at alpha = 0: u = omega_h*e
    i = quadrature.coefficients("0", "0.5", "1", [1, 3], "2", dps=30)
    assert i == [(0, mpmath.mpf("0.5")), (0, 0)] and i.all_resolved


def test_other_regimes_and_amplitudes_per_coefficient():
    for point in (("0.5", "0.3", "1", "1"), ("0.05", "1", "1", "10"), ("0.8", "3", "0.5", "7"), ("1", "1", "1", "1")):
        assert_matches_closed_form(*point, [1, 3, 7], 40, e_hat="0.7")


#: alpha -> 0, subnormal alpha included: 1.66e-267 is the example hypothesis found (issue 31), where the
#: root search on gamma had no sign change to find (pi - gamma ~ 6e-268, far below the spacing next to pi)
SMALL_ALPHAS = [1.66e-267, 5e-324, 1e-300, 1e-30, 0.0]


@pytest.mark.parametrize("alpha", SMALL_ALPHAS)
def test_route_2_down_to_alpha_0_against_the_alpha_0_answer_and_the_closed_form(alpha):
    wh, kh, w = 0.1, 1.0, 1.0  # k_h > omega_h: the integrator regime at alpha = 0, u = omega_h*e
    ns = list(range(1, 102, 2))
    q = quadrature.coefficients(alpha, wh, kh, ns, w, dps=40)
    a, b = closed_form(alpha, wh, kh, ns, w, dps=40)
    with mpmath.workdps(40):
        n1 = mpmath.mpf(wh)
        zero = [(0, n1 if k == 1 else 0) for k in ns]  # the alpha = 0 answer
        to_route_1 = max(max(abs(x - c), abs(y - d)) for (x, y), c, d in zip(q, a, b)) / n1
        to_alpha_0 = max(max(abs(x - c), abs(y - d)) for (x, y), (c, d) in zip(q, zero)) / n1
    assert q.error_n1 <= 1e-40 and to_route_1 <= 1e-40, (q.error_n1, to_route_1)
    # at omega = 1 the output departs from omega_h*e by at most omega_h*(2*sin(pi*alpha/2) + O(alpha**2)) on the
    # integrator intervals and by O(alpha) on the gain intervals of length pi - gamma ~ pi*alpha*rho/(1 - rho),
    # so every coefficient within 2*pi*alpha*omega_h (+ O(alpha**2)) of the alpha = 0 answer
    assert to_alpha_0 <= 2 * mpmath.pi * alpha + 1e-40, to_alpha_0
    if alpha == 0:
        assert q == zero and q.all_resolved


@pytest.mark.parametrize("alpha", [1.66e-267, 5e-324, 1e-30])
def test_route_2_keeps_the_digits_of_pi_minus_gamma_as_alpha_goes_to_0(alpha):
    # 400 digits resolve pi - gamma ~ 2*q/|c| (q = rho*sin(pi*alpha/2)) even for the smallest subnormal alpha
    g = quadrature.switching_angle(alpha, 0.1, 1.0, 1.0, dps=400)
    ref = switching_angle(alpha, 0.1, 1.0, 1.0, dps=400)
    with mpmath.workdps(400):
        delta, delta_ref = mpmath.pi - g, mpmath.pi - ref
        assert delta_ref > 0 and abs(delta - delta_ref) <= mpmath.mpf(10) ** -399
        assert abs(delta - delta_ref) <= mpmath.mpf(10) ** -70 * delta_ref  # 70 digits of it even at 5e-324
    assert quadrature.switching_angle(alpha, 0.1, 1.0, 1.0, dps=40) == switching_angle(alpha, 0.1, 1.0, 1.0, dps=40)


def zero_of_a3(digits: int) -> str:
    """omega in (0.97, 1.25) where the closed form's a_3 changes sign (alpha = 0.5, omega_h = k_h = 1)."""
    with mpmath.workdps(digits + 20):
        def a3(w):
            return closed_form("0.5", 1, 1, 3, w, dps=digits + 20)[0]
        root = mpmath.findroot(a3, (mpmath.mpf("0.97"), mpmath.mpf("1.25")), solver="anderson")
        return mpmath.nstr(root, digits)


def test_a_tiny_coefficient_is_resolved_by_raising_the_precision_or_flagged():
    # a_3 ~ 1e-70 |N_1|: route 2 raises its precision until it has 30 digits of it (the closed form, whose
    # contract is relative to |N_1|, needs 100 digits for that: at 50 it is wrong in the 8th digit of a_3)
    w = zero_of_a3(70)
    q = assert_matches_closed_form("0.5", 1, 1, w, [1, 3], 30, ref_dps=120)
    assert 1e-75 < abs(q[1][0]) < 1e-65 and q.working_dps > 30 + 70
    # a_3 ~ 1e-250 |N_1| is beyond its budget: flagged, and still within 10**-30 of |N_1|
    w = zero_of_a3(250)
    q = quadrature.coefficients("0.5", 1, 1, [1, 3], w, dps=30)
    assert q.resolved == [(True, True), (False, True)] and not q.all_resolved
    assert abs(q[1][0]) < 1e-30 * q.n1 and q.error[1][0] < 1e-30 * q.n1


def test_steady_state_output_is_what_the_coefficients_integrate():
    # route 2 integrates u - k_h*e_hat*sin(tau), on the integrator intervals; check it against u itself
    q = quadrature.coefficients("0.68", 1, 1, [1, 3], "100", e_hat="0.7", dps=40)
    with mpmath.workdps(40):  # u and its breakpoints are built at the caller's precision
        u, pts = quadrature.steady_state_output("0.68", 1, 1, "100", e_hat="0.7", dps=40)
        for k, (a, b) in zip((1, 3), q):
            ref = mpmath.quad(lambda t: u(t) * mpmath.expj(k * t), pts) / mpmath.pi
            assert abs(ref - mpmath.mpc(a, b)) < 1e-30


@pytest.mark.parametrize("kwargs, error, match", [
    ({"n": []}, ValueError, "n must hold"),
    ({"n": [0]}, ValueError, "n must be a positive integer"),
    ({"dps": 0}, ValueError, "dps must be an integer"),
    ({"dps": 2.5}, TypeError, "dps must be an integer"),
    ({"alpha": 2}, ValueError, "alpha must be in"),
    ({"omega": -1}, ValueError, "omega must be positive"),
    ({"omega": [1, 2]}, TypeError, "omega must be a scalar"),
    ({"e_hat": -1}, ValueError, "e_hat must be positive"),
    ({"k_h": "x"}, ValueError, "k_h"),
])
def test_bad_input_names_the_parameter(kwargs, error, match):
    args = {"alpha": 0.5, "omega_h": 1, "k_h": 1, "n": [1], "omega": 2, "dps": 30, **kwargs}
    with pytest.raises(error, match=match):
        quadrature.coefficients(**args)


GATE_POINT = [("0.5", "1", "1", "2", "gamma < pi/2")]


def test_gate_reports_a_point_route_2_cannot_decide_as_unresolved():
    # route 2 at 10 digits cannot check a 1e-13 (or 1e-35) claim: neither agreement nor disagreement
    report = verify(simulator=False, fail_fast=False, grid=GATE_POINT, quadrature_dps=10)
    assert not report.passed
    for name, c in report.checks.items():
        if not c["skipped"]:
            assert [u["covers"] for u in c["unresolved"]] == ["gamma < pi/2"], name
            assert c["worst"] == 0.0  # nothing decided, so nothing failed either
    assert "unresolved" in report.table() and "FAILED" not in report.table()
    with pytest.raises(VerificationUnresolved, match="unresolved at alpha=0.5"):
        verify(simulator=False, grid=GATE_POINT, quadrature_dps=10)
    # (at its usual 40 digits the recorded grid is decided and agrees: verify's doctest)
