"""The switching angle gamma: eq. ``eq:gamma calc``, its solution and the regimes.

* :func:`switching_equation` is eq. ``eq:gamma calc``: the integrator branch meets the
  sector bound ``u = k_h*e`` at ``tau = gamma``.
* :func:`solve_half_angle` solves it with ``T = tan(gamma/2)``: the roots are ``T = 0``
  (the zero crossing itself) and ``T = Q/K``, which is eq. ``eq:gamma``.
* :func:`gain_regime_condition` evaluates the third condition of ``F_2``
  (eq. ``eq:zeroset2``) at the rising zero crossing: it holds iff ``Q < 0``, and then the
  model stays in the upper gain mode, ``u = k_h*e`` (the printed eq. ``eq:gamma`` then
  returns a negative angle that the model never reaches).
"""

from __future__ import annotations

import sympy as sp

from .model import fractional_derivative_of_sine, gain_output, integrator_output, region_F2
from .symbols import De_, K, Q, T, alpha, e_, e_hat, edot_, gamma, k_h, omega, omega_h, phi, t, tau, u_


def switching_equation() -> sp.Eq:
    """Eq. ``eq:gamma calc``: ``u_I(gamma) = k_h*e_hat*sin(gamma)``.

    Examples
    --------
    >>> switching_equation().rhs
    e_hat*k_h*sin(gamma)
    """
    return sp.Eq(integrator_output().subs(tau, gamma), gain_output().subs(tau, gamma))


def solve_half_angle() -> list[sp.Expr]:
    """Roots ``T = tan(gamma/2)`` of :func:`switching_equation`, via the half-angle substitution.

    Examples
    --------
    >>> roots = solve_half_angle()
    >>> roots[0], len(roots)   # T = 0 (the trivial root at the crossing) and tan(gamma/2) = Q/K
    (0, 2)
    """
    eq = switching_equation()
    expr = sp.expand(sp.expand_trig(eq.lhs - eq.rhs))
    half = {sp.sin(gamma): 2 * T / (1 + T**2), sp.cos(gamma): (1 - T**2) / (1 + T**2)}
    numerator = sp.numer(sp.together(expr.subs(half)))
    return [sp.simplify(r) for r in sp.solve(numerator, T)]


def gamma_closed_form() -> sp.Expr:
    """``gamma = 2*atan(Q/K)``: the non-trivial root of :func:`solve_half_angle`.

    Examples
    --------
    >>> from higsym.symbolic.symbols import alpha, omega, omega_h, k_h
    >>> gamma_closed_form().subs({alpha: 1, omega: 2, omega_h: 1, k_h: 1})   # 2*atan(Q/K), Q = 1, K = 1/2
    2*atan(2)
    """
    roots = [r for r in solve_half_angle() if sp.simplify(r) != 0]
    (root,) = roots
    return 2 * sp.atan(root)


def gamma_printed() -> sp.Expr:
    """Eq. ``eq:gamma`` as printed.

    Examples
    --------
    >>> import sympy as sp
    >>> from higsym.symbolic.symbols import alpha, omega, omega_h, k_h
    >>> point = {alpha: sp.Rational(1, 2), omega: 3, omega_h: 1, k_h: 1}
    >>> sp.simplify(gamma_printed().subs(point) - gamma_closed_form().subs(point))   # where Q > 0 they agree
    0
    """
    return 2 * sp.atan((k_h * omega**alpha / omega_h - sp.cos(phi)) / sp.sin(phi))


def gain_regime_condition() -> sp.Boolean:
    """The third condition of ``F_2`` at the rising zero crossing ``t = 0``, simplified.

    With ``e = 0``, ``de/dt = omega*e_hat`` and ``D^{1-alpha}(e)`` from eq. ``Frsin``, the
    condition ``omega_h*D^{1-alpha}(e)*de/dt > k_h*(de/dt)**2`` reduces to ``Q < 0``.

    Examples
    --------
    >>> gain_regime_condition()
    -k_h + omega_h*cos(pi*alpha/2)/omega**alpha > 0
    """
    e_t = e_hat * sp.sin(omega * t)
    at_zero = {
        e_: 0,
        u_: 0,
        edot_: sp.diff(e_t, t).subs(t, 0),
        De_: fractional_derivative_of_sine(1 - alpha).subs(t, 0),
    }
    cond = region_F2().args[-1].args[-1].subs(at_zero)  # the e = 0 disjunct of F_2
    lhs = sp.simplify((cond.lhs - cond.rhs) / (omega**2 * e_hat**2 * sp.Integer(1)))
    # lhs = omega_h*omega**(-alpha)*cos(phi) - k_h = -Q/e_hat
    return sp.StrictGreaterThan(sp.simplify(lhs), 0)


def regime_boundary_frequency() -> sp.Expr:
    """``omega_b = (omega_h*cos(pi*alpha/2)/k_h)**(1/alpha)``: ``Q = 0``, ``gamma = 0``.

    Below ``omega_b`` the model is in the gain regime (``u = k_h*e``); above it, in the
    integrator-gain regime of eq. ``eq.Fr HIGS TD``. Defined for ``0 < alpha``.

    Examples
    --------
    >>> from higsym.symbolic.symbols import alpha, omega_h, k_h
    >>> regime_boundary_frequency().subs({alpha: 0.5, omega_h: 1, k_h: 1})
    0.500000000000000
    """
    (root,) = sp.solve(sp.Eq(Q, 0), omega)
    return sp.simplify(root)


__all__ = [
    "switching_equation", "solve_half_angle", "gamma_closed_form", "gamma_printed",
    "gain_regime_condition", "regime_boundary_frequency", "K", "Q",
]
