"""The switching angle gamma of the fractional-order HIGS (eqs. ``eq:gamma calc``, ``eq:gamma``).

In the half-angle form derived in :mod:`higsym.symbolic.switching`,
``tan(gamma/2) = Q/K`` with (normalized by ``k_h*e_hat``)

    ``rho = omega_h/(k_h*omega**alpha)``, ``K = rho*sin(pi*alpha/2)``, ``Q = 1 - rho*cos(pi*alpha/2)``.

The regimes of the model for a sine input (worked out from the regions in
:func:`higsym.symbolic.switching.gain_regime_condition`, confirmed by the simulator):

* ``"gain"`` (``Q <= 0``, i.e. ``omega <= omega_b``): the third condition of ``F_2`` holds at
  the zero crossing and ``F_2`` holds for the whole half-wave, so ``u = k_h*e``; the model's
  switching angle is 0 (eq. ``eq:gamma`` as printed returns a negative angle here);
* ``"integrator-gain"`` (``Q > 0``, ``alpha > 0``): eq. ``eq.Fr HIGS TD`` with
  ``0 < gamma < pi``;
* ``"integrator"`` (``alpha = 0`` and ``k_h > omega_h``): integrator mode throughout,
  ``u = omega_h*e``, ``gamma = pi``.

``gamma = 2*atan2(Q, K)`` and ``pi - gamma = 2*atan2(K, Q)`` are both evaluated directly, so
neither loses digits near 0 or pi; ``cos(pi*alpha/2)`` is evaluated as
``sin(pi*(1 - alpha)/2)`` so that it is exactly 0 at ``alpha = 1``.
"""

from __future__ import annotations

from types import SimpleNamespace
from typing import Any

import mpmath
import numpy as np

from . import _params
from ._context import FLOAT64, MP, pi

REGIMES = ("gain", "integrator-gain", "integrator")


def phase_terms(ctx: SimpleNamespace, alpha):
    """``(cos(pi*alpha/2), sin(pi*alpha/2))``, each without cancellation near alpha = 0 or 1."""
    half_pi = pi(ctx) / 2
    return ctx.sin(half_pi * (1 - alpha)), ctx.sin(half_pi * alpha)


def normalized_terms(ctx: SimpleNamespace, alpha, omega_h, k_h, omega):
    """``(rho*cos(phi), K, Q)`` of the module docstring, normalized by ``k_h*e_hat``.

    ``Q = 1 - rho*cos(phi)`` is evaluated as ``-expm1(log(rho*cos(phi)))`` so that it keeps
    its digits near the regime boundary (``rho*cos(phi)`` close to 1).
    """
    cphi, sphi = phase_terms(ctx, alpha)
    log_rho = ctx.log(omega_h / k_h) - alpha * ctx.log(omega)
    rho = ctx.exp(log_rho)
    if ctx is MP and cphi == 0:  # alpha = 1: Q = 1 exactly
        return 0 * rho, rho * sphi, rho / rho
    Q = ctx.where(cphi > 0, -ctx.expm1(log_rho + ctx.log(ctx.where(cphi > 0, cphi, 1.0))), 1.0 + 0 * rho)
    return rho * cphi, rho * sphi, Q


def angles(ctx: SimpleNamespace, K, Q):
    """``(gamma, delta = pi - gamma, regime code)``; ``gamma = delta = ...`` per regime.

    Regime code 0 is gain (``gamma = 0``, ``delta = pi``), 1 integrator-gain, 2 integrator
    (``K = 0``, ``Q > 0``: ``gamma = pi``, ``delta = 0``).
    """
    switching = Q > 0
    gamma = ctx.where(switching, 2 * ctx.atan2(Q, K), 0 * abs(Q))
    delta = ctx.where(switching, 2 * ctx.atan2(K, Q), pi(ctx) + 0 * abs(Q))
    code = ctx.where(switching, ctx.where(K > 0, 1, 2), 0)
    return gamma, delta, code


def switching_angle(alpha: Any, omega_h: Any, k_h: Any, omega: Any, dps: int | None = None):
    """The model's switching angle gamma in radians (0 in the gain regime).

    Parameters
    ----------
    alpha, omega_h, k_h : real
        Model parameters, ``0 <= alpha <= 1``, ``omega_h, k_h > 0``.
    omega : real or array_like
        Input frequency in rad/s, ``> 0``; broadcasts.
    dps : int, optional
        Decimal digits; ``None`` (default) computes in float64.

    Returns
    -------
    float, ndarray or mpmath.mpf

    Examples
    --------
    >>> round(float(switching_angle(1, 1, 1, 1.0)), 12)  # HIGS: 2*atan(k_h*omega/omega_h)
    1.570796326795
    """
    dps = _params.check_dps(dps)
    if dps is None:
        a, wh, kh = _params.check_model(alpha, omega_h, k_h)
        w = _params.check_positive("omega", omega)
        with np.errstate(over="ignore", invalid="ignore"):
            _, K, Q = normalized_terms(FLOAT64, a, wh, kh, w)
            gamma, _, _ = angles(FLOAT64, _params.finite_or_raise("rho", K), Q)
        return gamma[()] if np.ndim(gamma) == 0 else gamma
    return _map_mp(lambda a, wh, kh, w: angles(MP, *normalized_terms(MP, a, wh, kh, w)[1:])[0],
                   alpha, omega_h, k_h, omega, dps)


def regime(alpha: Any, omega_h: Any, k_h: Any, omega: Any):
    """The regime's name (see the module docstring), a str or an array of str."""
    a, wh, kh = _params.check_model(alpha, omega_h, k_h)
    w = _params.check_positive("omega", omega)
    with mpmath.workdps(30):
        # the regime is decided exactly enough with mpmath: Q = 1 - rho*cos(phi) may cancel in float64
        codes = np.vectorize(lambda x: int(angles(MP, *normalized_terms(
            MP, mpmath.mpf(a), mpmath.mpf(wh), mpmath.mpf(kh), mpmath.mpf(x))[1:])[2]), otypes=[int])(w)
    names = np.asarray(REGIMES)[np.asarray(codes)]
    return str(names) if names.ndim == 0 else names


def regime_boundary_frequency(alpha: Any, omega_h: Any, k_h: Any, dps: int | None = None):
    """``omega_b = (omega_h*cos(pi*alpha/2)/k_h)**(1/alpha)``: gain regime for ``omega <= omega_b``.

    At ``alpha = 0`` the regime does not depend on omega: ``inf`` when ``omega_h >= k_h``
    (gain at every frequency), ``0`` otherwise. At ``alpha = 1`` it is 0.
    Raises ``ValueError`` when float64 cannot represent ``omega_b`` (pass ``dps``).
    """
    dps = _params.check_dps(dps)
    a, wh, kh = _params.check_model(alpha, omega_h, k_h)
    if a == 0:
        return float("inf") if wh >= kh else 0.0
    if dps is None:
        cphi, _ = phase_terms(FLOAT64, a)
        if cphi == 0:
            return 0.0
        with np.errstate(over="ignore"):
            value = np.exp(np.log(wh * cphi / kh) / a)
        return float(_params.finite_or_raise("omega_b", np.asarray(value)))
    with mpmath.workdps(dps + 10):
        am = _params.to_mpf("alpha", alpha)
        cphi, _ = phase_terms(MP, am)
        value = mpmath.power(_params.to_mpf("omega_h", omega_h) * cphi / _params.to_mpf("k_h", k_h), 1 / am)
    with mpmath.workdps(dps):
        return +value


def switching_residual(ctx: SimpleNamespace, gamma, alpha, rho):
    """Eq. ``eq:gamma calc`` divided by ``k_h*e_hat``: ``rho*(sin(gamma - phi) + sin(phi)) - sin(gamma)``."""
    cphi, sphi = phase_terms(ctx, alpha)
    return rho * (ctx.sin(gamma) * cphi - ctx.cos(gamma) * sphi + sphi) - ctx.sin(gamma)


def switching_angle_by_root_finding(alpha: Any, omega_h: Any, k_h: Any, omega: Any, dps: int = 30) -> mpmath.mpf:
    """gamma from a bracketing root search on eq. ``eq:gamma calc`` itself (no closed form).

    The non-trivial root lies in ``(0, pi)``: the residual has slope ``-Q < 0`` at 0 and
    the value ``2*rho*sin(phi) > 0`` at pi. The left end of the bracket is halved until the
    residual is negative. Returns 0 in the gain regime and pi in the integrator regime,
    decided from the slope at 0 (the third condition of ``F_2``).
    """
    dps = _params.check_dps(dps)
    _params.check_model(alpha, omega_h, k_h)
    _params.check_positive_scalar("omega", omega)
    with mpmath.workdps(2 * dps + 20):
        a, wh, kh = _params.model_to_mpf(alpha, omega_h, k_h)
        w = _params.to_mpf("omega", omega)
        rho = (wh / kh) * mpmath.power(w, -a)
        cphi, sphi = phase_terms(MP, a)
        slope0 = rho * cphi - 1  # d(residual)/dgamma at 0, = -Q
        if slope0 >= 0:
            root = mpmath.mpf(0)
        elif sphi == 0:
            root = +mpmath.pi
        else:
            f = lambda g: switching_residual(MP, g, a, rho)  # noqa: E731
            lo = mpmath.pi / 2
            while f(lo) >= 0:
                lo /= 2
                if lo < mpmath.mpf(10) ** (-2 * dps - 10):
                    raise ArithmeticError("no sign change found for the switching equation")
            hi = mpmath.pi
            root = mpmath.findroot(f, (lo, hi), solver="anderson", tol=mpmath.mpf(10) ** (-2 * dps - 5))
    with mpmath.workdps(dps):
        return +root


def _map_mp(fn, alpha, omega_h, k_h, omega, dps: int, guard: int = 15):
    """Evaluate ``fn(alpha, omega_h, k_h, omega)`` in mpmath over a broadcast omega; round to dps."""
    _params.check_model(alpha, omega_h, k_h)
    with mpmath.workdps(dps + guard):
        a, wh, kh = _params.model_to_mpf(alpha, omega_h, k_h)
        w = _params.to_mpf_array("omega", omega)
        _params.guard_positive_mp("omega", w)
        out = np.vectorize(lambda x: fn(a, wh, kh, x), otypes=[object])(w)
    with mpmath.workdps(dps):
        out = np.vectorize(lambda x: +x, otypes=[object])(out)
    return out[()] if out.ndim == 0 else out


__all__ = [
    "REGIMES", "phase_terms", "normalized_terms", "angles", "switching_angle", "regime",
    "regime_boundary_frequency", "switching_residual", "switching_angle_by_root_finding",
]
