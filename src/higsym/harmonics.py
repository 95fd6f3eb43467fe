"""Harmonic coefficients ``a_n``, ``b_n``, the HOSIDF ``N_n`` and the describing function.

The closed form is the reduced one derived in :mod:`higsym.symbolic.harmonics`
(``coefficients_reduced``; equal to the paper's route, eq. ``eq:anbn`` with ``a1b1``,
corrected): for odd ``n``, normalized by ``k_h*e_hat``,

    ``a_n = (2/pi)*[K*(sigma_n - (sigma_{n-1} + sigma_{n+1})/2) - Q*(kappa_{n+1} - kappa_{n-1})/2]``
    ``b_n = [n = 1] + (2/pi)*[K*(kappa_n - (kappa_{n-1} + kappa_{n+1})/2) - Q*(sigma_{n-1} - sigma_{n+1})/2]``

with ``sigma_k = sin(k*gamma)/k``, ``kappa_k = (1 - cos(k*gamma))/k`` (``sigma_0 = gamma``,
``kappa_0 = 0``); even harmonics vanish (half-wave symmetry). For ``gamma > pi/2`` the
elementary integrals are evaluated from ``delta = pi - gamma`` (``sin(k*gamma) =
(-1)**(k+1)*sin(k*delta)``), and ``kappa_k = 2*sin(k*gamma/2)**2/k``, so no term loses digits
as gamma approaches 0 or pi; at ``n = 1`` the cancelling pair ``1 - Q*gamma/pi`` becomes
``rho*cos(phi) + Q*delta/pi``. ``import higsym`` never imports SymPy: this module is numbers only.
"""

from __future__ import annotations

import math
from types import SimpleNamespace
from typing import Any

import mpmath
import numpy as np

from . import _params
from ._context import FLOAT64, MP, pi
from .switching import angles, normalized_terms


def kernel(ctx: SimpleNamespace, n, pc, K, Q):
    """``(a_n, b_n)/(k_h*e_hat)`` for odd ``n`` from the normalized terms of :mod:`higsym.switching`.

    The half angles ``k*theta/2`` for ``k = n - 1, n + 1`` come from those of ``n`` and 1 by the
    addition theorems, so each ``(n, omega)`` costs two trigonometric evaluations; every
    ``kappa`` is a square of a half-angle sine or cosine, so none cancels for small angles.
    """
    gamma, delta, _ = angles(ctx, K, Q)
    half = pi(ctx) / 2
    flip = gamma > half
    theta = ctx.where(flip, delta, gamma)
    sn, cn = ctx.sin(n * theta / 2), ctx.cos(n * theta / 2)
    s1, c1 = ctx.sin(theta / 2), ctx.cos(theta / 2)
    sm, cm = sn * c1 - cn * s1, cn * c1 + sn * s1  # k = n - 1 (even)
    sp, cp = sn * c1 + cn * s1, cn * c1 - sn * s1  # k = n + 1 (even)
    one = n == 1
    m_safe = ctx.where(one, 1, n - 1)
    # sigma_k = sin(k*gamma)/k, with sin(k*gamma) = (-1)**(k+1)*sin(k*delta) when flipped
    even_sign = ctx.where(flip, -1, 1)
    s_n = 2 * sn * cn / n
    s_p = even_sign * 2 * sp * cp / (n + 1)
    s_m = ctx.where(one, gamma, even_sign * 2 * sm * cm / m_safe)  # sigma_0 = gamma
    # kappa_k = 2*sin(k*gamma/2)**2/k: for odd k and flipped, 2*cos(k*delta/2)**2/k
    k_n = ctx.where(flip, 2 * cn * cn, 2 * sn * sn) / n
    k_p = 2 * sp * sp / (n + 1)
    k_m = ctx.where(one, 0 * sm, 2 * sm * sm / m_safe)  # kappa_0 = 0
    two_over_pi = 1 / half
    a = two_over_pi * (K * (s_n - (s_m + s_p) / 2) - Q * (k_p - k_m) / 2)
    # b_1 = 1 - Q*gamma/pi + ...: rewritten near gamma = pi as rho*cos(phi) + Q*delta/pi
    base = ctx.where(flip, pc + Q * delta / pi(ctx), 1 - Q * gamma / pi(ctx))
    b_rest = two_over_pi * (K * (k_n - (k_m + k_p) / 2) + Q * s_p / 2)
    b = ctx.where(one, base + b_rest, b_rest - two_over_pi * Q * s_m / 2)
    return a, b


def coefficients(alpha: Any, omega_h: Any, k_h: Any, n: Any, omega: Any, e_hat: Any = 1.0,
                 dps: int | None = None):
    """Fourier coefficients ``(a_n, b_n)`` of the steady-state output for ``e = e_hat*sin(omega*t)``.

    DESIGN.md normalization: ``a_n = (1/pi) int_0^{2pi} u cos(n tau) dtau``. ``n`` and
    ``omega`` broadcast like numpy ufuncs. With ``dps`` the result is mpmath numbers (an
    object array for array input), correct to ``dps`` digits; parameters are then taken
    exactly as given (``"0.68"`` is the decimal 0.68).

    Raises
    ------
    ValueError, TypeError
        For parameters outside ``0 <= alpha <= 1``, ``omega_h, k_h, omega, e_hat > 0``
        finite, ``n`` a positive integer, ``dps`` a positive integer.

    Examples
    --------
    >>> a1, b1 = coefficients(1, 1, 1, 1, 1e9)   # HIGS far above its cut-off
    >>> round(math.degrees(math.atan2(a1, b1)), 2)
    -38.15
    """
    dps = _params.check_dps(dps)
    a_, wh, kh = _params.check_model(alpha, omega_h, k_h)
    n_arr = _params.check_harmonic(n)
    if dps is None:
        w = _params.check_positive("omega", omega)
        eh = _params.check_positive("e_hat", e_hat)
        with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
            # the per-frequency terms are computed once per omega, then broadcast against n
            pc, K, Q = normalized_terms(FLOAT64, a_, wh, kh, w)
            _params.finite_or_raise("rho = omega_h/(k_h*omega**alpha)", K)
            odd = (n_arr % 2) == 1
            a, b = kernel(FLOAT64, np.where(odd, n_arr, 1), pc, K, Q)
            scale = kh * eh
            a = np.where(odd, a * scale, 0.0)
            b = np.where(odd, b * scale, 0.0)
        _params.finite_or_raise("a_n, b_n", a)
        _params.finite_or_raise("a_n, b_n", b)
        return (a[()], b[()]) if a.ndim == 0 else (a, b)
    return _coefficients_mp(alpha, omega_h, k_h, n_arr, omega, e_hat, dps)


def _guard_digits(n_max: int, theta: float) -> int:
    """Guard digits: the elementary-integral combinations cancel like ``(n*theta)**2`` for small theta."""
    extra = 0
    nt = n_max * theta
    if 0 < nt < 1:
        extra = 2 * math.ceil(-math.log10(nt))
    return 15 + math.ceil(math.log10(n_max + 1)) + extra


def _coefficients_mp(alpha, omega_h, k_h, n_arr, omega, e_hat, dps):
    with mpmath.workdps(30):
        a0, wh0, kh0 = _params.model_to_mpf(alpha, omega_h, k_h)
        w0 = _params.to_mpf_array("omega", omega)
        e0 = _params.to_mpf_array("e_hat", e_hat)
        _params.guard_positive_mp("omega", w0)
        _params.guard_positive_mp("e_hat", e0)
    n_b, w_b, e_b = np.broadcast_arrays(n_arr, np.asarray(omega, dtype=object), np.asarray(e_hat, dtype=object))
    a_out = np.empty(n_b.shape, dtype=object)
    b_out = np.empty(n_b.shape, dtype=object)
    for idx in np.ndindex(n_b.shape):
        nn = int(n_b[idx])
        if nn % 2 == 0:
            with mpmath.workdps(dps):
                a_out[idx], b_out[idx] = mpmath.mpf(0), mpmath.mpf(0)
            continue
        with mpmath.workdps(30):
            _, K0, Q0 = normalized_terms(MP, a0, wh0, kh0, _params.to_mpf("omega", w_b[idx]))
            g0, d0, _ = angles(MP, K0, Q0)
        theta = float(min(g0, d0)) if g0 > 0 else 1.0
        with mpmath.workdps(dps + _guard_digits(nn, theta)):
            a_, wh, kh = _params.model_to_mpf(alpha, omega_h, k_h)
            w = _params.to_mpf("omega", w_b[idx])
            eh = _params.to_mpf("e_hat", e_b[idx])
            pc, K, Q = normalized_terms(MP, a_, wh, kh, w)
            a, b = kernel(MP, nn, pc, K, Q)
            a, b = a * kh * eh, b * kh * eh
        with mpmath.workdps(dps):
            a_out[idx], b_out[idx] = +a, +b
    if a_out.ndim == 0:
        return a_out[()], b_out[()]
    return a_out, b_out


def hosidf(alpha: Any, omega_h: Any, k_h: Any, n: Any, omega: Any, dps: int | None = None):
    """``N_n(omega) = (b_n + 1j*a_n)/e_hat``, the n-th harmonic gain (complex; broadcasts)."""
    a, b = coefficients(alpha, omega_h, k_h, n, omega, 1.0, dps)
    if dps is None:
        return b + 1j * a
    with mpmath.workdps(dps):
        if isinstance(a, np.ndarray):
            return np.vectorize(lambda x, y: mpmath.mpc(y, x), otypes=[object])(a, b)
        return mpmath.mpc(b, a)


def describing_function(alpha: Any, omega_h: Any, k_h: Any, omega: Any, dps: int | None = None):
    """``N_1(omega)``, eq. ``Df``: the describing function."""
    return hosidf(alpha, omega_h, k_h, 1, omega, dps)


__all__ = ["kernel", "coefficients", "hosidf", "describing_function"]
