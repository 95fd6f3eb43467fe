"""The fractional-order HIGS model (eq. ``eq.FrHIGSSS``) and its steady-state output.

Everything here is derived with SymPy from the model's definition:

* the regions ``F``, ``F_2`` (eq. ``eq:zeroset2``) and ``F_3`` exactly as printed,
  as SymPy Booleans of ``(e, de/dt, u, D^{1-alpha} e)``;
* the integrator-mode output, by integrating the rate ``du/dt = omega_h*D^{1-alpha}(e)``
  from the zero crossing, with ``D`` of the sine from eq. ``Frsin``;
* the gain-mode output ``k_h*e``;
* the four-interval steady-state output of eq. ``eq.Fr HIGS TD`` and its half-wave
  symmetry ``u(tau + pi) = -u(tau)``.
"""

from __future__ import annotations

from functools import lru_cache

import sympy as sp

from .symbols import De_, K, Q, alpha, e_, e_hat, edot_, gamma, k_h, omega, omega_h, q, t, tau, u_


def sector_F() -> sp.Boolean:
    """The sector ``F = {e*u >= u**2/k_h}`` (the equation after ``eq:DomF2``).

    Examples
    --------
    >>> sector_F()
    e*u >= u**2/k_h
    """
    return sp.Ge(e_ * u_, u_**2 / k_h)


def region_F2() -> sp.Boolean:
    """The upper gain region ``F_2`` of eq. ``eq:zeroset2``, every condition as printed.

    Examples
    --------
    >>> from higsym.symbolic.symbols import e_ as e, u_ as u, k_h
    >>> region_F2().subs(u, k_h * e).subs(e, 0)   # at e = 0 only the third condition is left
    D*edot*omega_h > edot**2*k_h
    """
    return sp.And(
        sector_F(),
        sp.Eq(u_, k_h * e_),
        sp.Or(
            omega_h * De_ * e_ > k_h * edot_ * e_,
            De_ * e_ < 0,
            sp.And(sp.Eq(e_, 0), omega_h * De_ * edot_ > k_h * edot_**2),
        ),
    )


def region_F3() -> sp.Boolean:
    """The lower gain region ``F_3`` (the equation after ``eq:zeroset2``), as printed.

    Examples
    --------
    >>> from higsym.symbolic.symbols import u_
    >>> region_F3().subs(u_, 1)   # F_3 needs u = 0
    False
    """
    return sp.And(
        sector_F(),
        sp.Eq(u_, 0),
        sp.Or(
            De_ * e_ < 0,
            sp.And(sp.Eq(e_, 0), sp.Or(De_ * edot_ < 0, sp.And(sp.Eq(edot_, 0), sp.Ne(De_, 0)))),
        ),
    )


def fractional_derivative_of_sine(order: sp.Expr = q) -> sp.Expr:
    """``D^q[e_hat*sin(omega*t)] = e_hat*omega**q*sin(omega*t + pi*q/2)``, eq. ``Frsin``.

    Examples
    --------
    >>> fractional_derivative_of_sine(1)   # q = 1: the ordinary derivative
    e_hat*omega*cos(omega*t)
    """
    return e_hat * omega**order * sp.sin(omega * t + sp.pi * order / 2)


def integrator_rate() -> sp.Expr:
    """``du/dtau = (omega_h/omega)*D^{1-alpha}(e)`` in integrator mode, with ``tau = omega*t``.

    Examples
    --------
    >>> from higsym.symbolic.symbols import alpha
    >>> integrator_rate().subs(alpha, 1)   # the HIGS integrates omega_h*e
    e_hat*omega_h*sin(tau)/omega
    """
    rate_t = omega_h * fractional_derivative_of_sine(1 - alpha)
    return sp.simplify((rate_t / omega).subs(t, tau / omega))


def _integrate_rate(start: sp.Expr) -> sp.Expr:
    """Integrate the integrator-mode rate from a zero crossing at ``tau = start`` (u = 0)."""
    s_ = sp.Dummy("s", real=True)
    return sp.integrate(integrator_rate().subs(tau, s_), (s_, start, tau))


@lru_cache(maxsize=None)
def integrator_output() -> sp.Expr:
    """Integrator-mode output from the rising zero crossing (``u = 0`` at ``tau = 0``).

    Integrates :func:`integrator_rate` from 0 to ``tau``; the result equals the first
    line of eq. ``eq.Fr HIGS TD``, ``P*(sin(tau - pi*alpha/2) + sin(pi*alpha/2))``
    (checked in ``tests/test_symbolic.py``).
    """
    return _integrate_rate(sp.Integer(0))


def gain_output() -> sp.Expr:
    """Gain-mode output ``u = k_h*e = k_h*e_hat*sin(tau)`` (second line of ``eq.Fr HIGS TD``).

    Examples
    --------
    >>> gain_output()
    e_hat*k_h*sin(tau)
    """
    return k_h * e_hat * sp.sin(tau)


def integrator_minus_gain() -> sp.Expr:
    """``h(tau) = u_I - u_G = K*(1 - cos(tau)) - Q*sin(tau)``, with K, Q of ``symbols``.

    This rearrangement carries the numerically stable form of the harmonics: it is the
    integrator's excess over the gain branch, which vanishes at ``tau = 0`` and, through
    ``tan(gamma/2) = Q/K``, at ``tau = gamma``.

    Examples
    --------
    >>> from higsym.symbolic.symbols import tau
    >>> integrator_minus_gain().subs(tau, 0)   # both branches start from u = 0 at the zero crossing
    0
    """
    grouped = K * (1 - sp.cos(tau)) - Q * sp.sin(tau)
    if sp.expand(sp.expand_trig(integrator_output() - gain_output() - grouped)) != 0:
        raise ArithmeticError("u_I - u_G does not regroup as K*(1 - cos(tau)) - Q*sin(tau)")
    return grouped


def steady_state_output() -> sp.Piecewise:
    """The four-interval output of eq. ``eq.Fr HIGS TD`` over one period ``0 <= tau < 2*pi``.

    Valid in the integrator-gain regime ``0 < gamma < pi``; the second integrator branch
    is integrated from the falling zero crossing ``tau = pi``.

    Examples
    --------
    >>> from higsym.symbolic.symbols import tau
    >>> u_ss = steady_state_output()
    >>> len(u_ss.args)   # four intervals over one period
    4
    """
    return sp.Piecewise(
        (integrator_output(), tau < gamma),
        (gain_output(), tau < sp.pi),
        (_integrate_rate(sp.pi), tau < sp.pi + gamma),
        (gain_output(), True),
    )


def half_wave_symmetry() -> dict[str, sp.Expr]:
    """Show ``u(tau + pi) = -u(tau)`` branch by branch; returns the residuals (all zero).

    The falling-crossing integrator branch is the rate integrated from ``tau = pi`` with
    ``u(pi) = 0``; the gain branch flips sign with ``sin``. Hence every even harmonic
    vanishes.

    Examples
    --------
    >>> half_wave_symmetry()
    {'integrator': 0, 'gain': 0}
    """
    falling = _integrate_rate(sp.pi).subs(tau, tau + sp.pi)
    residual_integrator = sp.simplify(sp.expand_trig(falling + integrator_output()))
    residual_gain = sp.simplify(gain_output().subs(tau, tau + sp.pi) + gain_output())
    return {"integrator": residual_integrator, "gain": residual_gain}


__all__ = ["sector_F", "region_F2", "region_F3", "fractional_derivative_of_sine", "integrator_rate",
           "integrator_output", "gain_output", "integrator_minus_gain", "steady_state_output", "half_wave_symmetry"]
