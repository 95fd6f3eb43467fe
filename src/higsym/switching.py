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
from ._mp import GUARD, broadcast, guarded, rounded

REGIMES = ("gain", "integrator-gain", "integrator")
#: points within ``10**-MAX_BOUNDARY_DIGITS`` (relative) of the regime boundary count as on it
MAX_BOUNDARY_DIGITS = 400


def phase_terms(ctx: SimpleNamespace, alpha):
    """``(cos(pi*alpha/2), sin(pi*alpha/2))``, each without cancellation near alpha = 0 or 1.

    Examples
    --------
    >>> c, s = phase_terms(FLOAT64, 1.0)
    >>> float(c), float(s)
    (0.0, 1.0)
    """
    half_pi = pi(ctx) / 2
    return ctx.sin(half_pi * (1 - alpha)), ctx.sin(half_pi * alpha)


def normalized_terms(ctx: SimpleNamespace, alpha, omega_h, k_h, omega):
    """``(rho*cos(phi), K, Q)`` of the module docstring, normalized by ``k_h*e_hat``.

    ``Q = 1 - rho*cos(phi)`` is evaluated as ``-expm1(log(rho*cos(phi)))`` so that it keeps
    its digits near the regime boundary (``rho*cos(phi)`` close to 1).

    Examples
    --------
    >>> pc, K, Q = normalized_terms(FLOAT64, 1.0, 1.0, 1.0, 2.0)   # rho = omega_h/(k_h*omega) = 0.5
    >>> float(pc), float(K), float(Q)
    (0.0, 0.5, 1.0)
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

    Examples
    --------
    >>> gamma, delta, code = angles(FLOAT64, 0.5, 1.0)   # gamma = 2*atan(Q/K)
    >>> bool(abs(gamma - 2 * np.arctan(2.0)) < 1e-15), bool(abs(gamma + delta - np.pi) < 1e-15)
    (True, True)
    """
    switching = Q > 0
    gamma = ctx.where(switching, 2 * ctx.atan2(Q, K), 0 * abs(Q))
    delta = ctx.where(switching, 2 * ctx.atan2(K, Q), pi(ctx) + 0 * abs(Q))
    code = ctx.where(switching, ctx.where(K > 0, 1, 2), 0)
    return gamma, delta, code


def boundary_precision(alpha: Any, omega_h: Any, k_h: Any, omega: Any, dps: int, guard: int = GUARD):
    """``(digits, Q)``: working digits at which ``Q = 1 - rho*cos(pi*alpha/2)`` (the distance to the
    regime boundary, of which gamma ~ 2*Q/K near it) has ``dps + guard`` correct digits, and
    ``Q`` there; ``Q = 0`` for a point on the boundary (within ``10**-MAX_BOUNDARY_DIGITS``).

    ``Q`` is computed from ``log(rho*cos(phi))``, whose absolute error is ``10**-digits`` times
    its size, so ``-log10|Q|`` digits are lost to cancellation; the precision is raised by what
    is lost until ``Q`` is resolved. The inputs are read at the precision they carry (a string
    with more digits than ``dps`` keeps them all).

    Examples
    --------
    >>> digits, Q = boundary_precision("0.5", 1, 1, "0.5000000000000000000000000000000000000001", 30)
    >>> digits > 30 + 40, Q > 0
    (True, True)
    """
    p = dps + guard
    limit = p + MAX_BOUNDARY_DIGITS
    while True:
        with mpmath.workdps(p):
            a, wh, kh = _params.model_to_mpf(alpha, omega_h, k_h)
            w = _params.to_mpf("omega", omega)
            _, _, Q = normalized_terms(MP, a, wh, kh, w)
            size = 1 + abs(mpmath.log(wh / kh)) + abs(a * mpmath.log(w))
            lost = int(mpmath.ceil(mpmath.log10(size / abs(Q)))) if Q else p
        if lost <= p - dps - guard:
            return p, Q
        if p >= limit:
            return p, mpmath.mpf(0)
        p = min(limit, max(dps + guard + lost + 5, p + 10))


def switching_angle(alpha: Any, omega_h: Any, k_h: Any, omega: Any, dps: int | None = None):
    """The model's switching angle gamma in radians (0 in the gain regime).

    Parameters
    ----------
    alpha, omega_h, k_h : real
        Model parameters, ``0 <= alpha <= 1``, ``omega_h, k_h > 0``.
    omega : real or array_like
        Input frequency in rad/s, ``> 0``; broadcasts.
    dps : int, optional
        Decimal digits; ``None`` (default) computes in float64. With ``dps`` the result has
        ``dps`` correct digits for every exact input, also next to the regime boundary
        (:func:`boundary_precision`); on the boundary (it belongs to the gain regime) it is 0.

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
                   alpha, omega_h, k_h, omega, dps, on_boundary=0)


def regime(alpha: Any, omega_h: Any, k_h: Any, omega: Any):
    """The regime's name (see the module docstring), a str or an array of str.

    Decided in guarded arithmetic on the inputs as given (strings and mpmath numbers at the
    precision they carry, floats exactly), with :func:`boundary_precision`, so that it agrees
    with :func:`switching_angle` at any ``dps``; the boundary itself (``Q = 0``) belongs to the
    gain regime, as the regions say (``F_2`` holds at the zero crossing when ``Q <= 0``).

    Examples
    --------
    >>> regime("0.5", 1, 1, "0.4999999999999999999999"), regime("0.5", 1, 1, "0.5")
    ('gain', 'gain')
    """
    _params.check_model(alpha, omega_h, k_h)
    _params.check_positive("omega", omega)
    w = np.asarray(omega, dtype=object)

    def code(x):
        p, Q = boundary_precision(alpha, omega_h, k_h, x, 15)
        with mpmath.workdps(p):
            a, wh, kh = _params.model_to_mpf(alpha, omega_h, k_h)
            K = mpmath.exp(mpmath.log(wh / kh) - a * mpmath.log(_params.to_mpf("omega", x))) * phase_terms(MP, a)[1]
            return int(angles(MP, K, Q)[2])

    codes = np.vectorize(code, otypes=[int])(w)
    names = np.asarray(REGIMES)[np.asarray(codes)]
    return str(names) if names.ndim == 0 else names


def regime_boundary_frequency(alpha: Any, omega_h: Any, k_h: Any, dps: int | None = None):
    """``omega_b = (omega_h*cos(pi*alpha/2)/k_h)**(1/alpha)``: gain regime for ``omega <= omega_b``.

    At ``alpha = 0`` the regime does not depend on omega: ``inf`` when ``omega_h >= k_h``
    (gain at every frequency), ``0`` otherwise. At ``alpha = 1`` it is 0.
    Raises ``ValueError`` when float64 cannot represent ``omega_b`` (pass ``dps``).

    Examples
    --------
    >>> round(regime_boundary_frequency(0.5, 1.0, 1.0), 15)   # (cos(pi/4))**2
    0.5
    >>> regime_boundary_frequency(1, 1, 1)   # the HIGS has no gain regime
    0.0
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
    with guarded(dps):
        am = _params.to_mpf("alpha", alpha)
        cphi, _ = phase_terms(MP, am)
        value = mpmath.power(_params.to_mpf("omega_h", omega_h) * cphi / _params.to_mpf("k_h", k_h), 1 / am)
    return rounded(value, dps)


def switching_residual(ctx: SimpleNamespace, gamma, alpha, rho):
    """Eq. ``eq:gamma calc`` divided by ``k_h*e_hat``: ``rho*(sin(gamma - phi) + sin(phi)) - sin(gamma)``.

    Examples
    --------
    >>> g = switching_angle(0.5, 1, 1, 2.0)
    >>> rho = 1 / 2.0 ** 0.5
    >>> bool(abs(switching_residual(FLOAT64, g, 0.5, rho)) < 1e-15)
    True
    """
    cphi, sphi = phase_terms(ctx, alpha)
    return rho * (ctx.sin(gamma) * cphi - ctx.cos(gamma) * sphi + sphi) - ctx.sin(gamma)


def switching_angle_by_root_finding(alpha: Any, omega_h: Any, k_h: Any, omega: Any, dps: int = 30) -> mpmath.mpf:
    """gamma from a bracketing root search on eq. ``eq:gamma calc`` itself (no closed form).

    The non-trivial root lies in ``(0, pi)``: the residual has slope ``-Q < 0`` at 0 and
    the value ``2*rho*sin(phi) > 0`` at pi. The left end of the bracket is halved until the
    residual is negative. Returns 0 in the gain regime and pi in the integrator regime,
    decided from the slope at 0 (the third condition of ``F_2``).

    Examples
    --------
    >>> import mpmath
    >>> g = switching_angle_by_root_finding(0.5, 1, 1, 2, dps=40)
    >>> bool(abs(g - switching_angle(0.5, 1, 1, 2, dps=40)) < mpmath.mpf(10) ** -39)
    True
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
    return rounded(root, dps)


def _map_mp(fn, alpha, omega_h, k_h, omega, dps: int, guard: int = GUARD, on_boundary=None):
    """Evaluate ``fn(alpha, omega_h, k_h, omega)`` in mpmath over a broadcast omega, each point at the
    precision :func:`boundary_precision` gives it; round to ``dps``. ``on_boundary``: the value on
    the regime boundary (``None``: evaluate ``fn`` there too)."""
    _params.check_model(alpha, omega_h, k_h)
    with guarded(dps, guard):
        w = _params.to_mpf_array("omega", omega)
        _params.guard_positive_mp("omega", w)

    def one(x):
        p, Q = boundary_precision(alpha, omega_h, k_h, x, dps, guard)
        if Q == 0 and on_boundary is not None:
            return mpmath.mpf(on_boundary)
        with mpmath.workdps(p):
            a, wh, kh = _params.model_to_mpf(alpha, omega_h, k_h)
            value = fn(a, wh, kh, _params.to_mpf("omega", x))
        return rounded(value, dps)

    return broadcast(one, omega)


__all__ = [
    "REGIMES", "GUARD", "MAX_BOUNDARY_DIGITS", "boundary_precision", "phase_terms", "normalized_terms", "angles",
    "switching_angle", "regime",
    "regime_boundary_frequency", "switching_residual", "switching_angle_by_root_finding",
]
