"""Route 2 of docs/conventions.md: harmonics by mpmath quadrature of the model's piecewise output.

The steady-state output is built piece by piece from the model, not from the closed form:
the integrator branch integrates the rate of eq. ``Frsin`` from each zero crossing, the gain
branch is ``k_h*e``, and the switching angle comes from a root search on eq. ``eq:gamma calc``
(:func:`higsym.switching.switching_angle_by_root_finding`). The standard coefficients of
docs/conventions.md are then integrated over the whole period ``[0, 2*pi]`` (no symmetry assumed),
with Gauss-Legendre rules on sub-intervals short enough that the rule is exact to far
beyond the working precision for every harmonic requested.
"""

from __future__ import annotations

import math
from functools import lru_cache
from typing import Any, Sequence

import mpmath
from mpmath.calculus.quadrature import GaussLegendre

from . import _params
from ._context import MP
from ._mp import guarded, rounded
from .switching import phase_terms, switching_angle_by_root_finding

_GL_DEGREE = 5  # 3*2**(5-1) = 48 nodes per sub-interval
_PHASE_PER_INTERVAL = 12  # (n_max + 1)*half-length of a sub-interval


@lru_cache(maxsize=8)
def _nodes(prec: int) -> tuple:
    return tuple(GaussLegendre(mpmath.mp).calc_nodes(_GL_DEGREE, prec))


def steady_state_output(alpha: Any, omega_h: Any, k_h: Any, omega: Any, e_hat: Any = 1, dps: int = 30):
    """The model's steady-state output ``u(tau)`` over one period, as an mpmath callable.

    Returns ``(u, breakpoints)``: ``u`` is valid on ``[0, 2*pi]``, ``breakpoints`` are the
    mode switches ``0, gamma, pi, pi + gamma, 2*pi``.

    Examples
    --------
    >>> import mpmath
    >>> u, breakpoints = steady_state_output(1, 1, 1, 2.0, dps=30)
    >>> taus = [mpmath.mpf(k) / 7 for k in range(1, 21)]
    >>> all(u(x) * mpmath.sin(x) >= 0 for x in taus)   # the output stays in the sector
    True
    >>> with mpmath.workdps(30):   # u evaluates at the caller's precision
    ...     bool(max(abs(u(x + mpmath.pi) + u(x)) for x in taus) < 1e-25)   # half-wave symmetry
    True
    """
    gamma = switching_angle_by_root_finding(alpha, omega_h, k_h, omega, dps=dps)
    a, wh, kh = _params.model_to_mpf(alpha, omega_h, k_h)
    w, eh = _params.to_mpf("omega", omega), _params.to_mpf("e_hat", e_hat)
    cphi, sphi = phase_terms(MP, a)
    amp = eh * wh * mpmath.power(w, -a)  # (omega_h/omega)*omega**(1-alpha)*e_hat

    def u(tau):
        # integrator: u = int_{crossing}^{tau} amp*cos(s - phi) ds, crossing at 0 or pi
        if tau < gamma:
            return amp * (mpmath.sin(tau) * cphi - mpmath.cos(tau) * sphi + sphi)
        if tau < mpmath.pi:
            return kh * eh * mpmath.sin(tau)
        if tau < mpmath.pi + gamma:
            return amp * (mpmath.sin(tau) * cphi - mpmath.cos(tau) * sphi - sphi)
        return kh * eh * mpmath.sin(tau)

    if gamma == mpmath.pi:  # integrator regime at alpha = 0: u = omega_h*e throughout
        return (lambda tau: amp * mpmath.sin(tau)), [mpmath.mpf(0), mpmath.pi, 2 * mpmath.pi]
    pts = [mpmath.mpf(0), gamma, mpmath.pi, mpmath.pi + gamma, 2 * mpmath.pi]
    return u, [p for i, p in enumerate(pts) if i == 0 or p > pts[i - 1]]


def coefficients(alpha: Any, omega_h: Any, k_h: Any, n: Sequence[int], omega: Any, e_hat: Any = 1,
                 dps: int = 40) -> list[tuple[mpmath.mpf, mpmath.mpf]]:
    """``[(a_n, b_n) for n in n]`` by Gauss-Legendre quadrature at ``dps`` digits (route 2).

    Examples
    --------
    >>> from higsym.harmonics import coefficients as closed_form
    >>> (a1, b1), = coefficients(0.5, 1, 1, [1], 2.0, dps=30)
    >>> a, b = closed_form("0.5", 1, 1, 1, 2, dps=30)
    >>> bool(abs(a1 - a) < 1e-25 and abs(b1 - b) < 1e-25)
    True
    """
    ns = [int(v) for v in _params.check_harmonic(list(n)).ravel()]
    n_max = max(ns)
    with guarded(dps):
        u, pts = steady_state_output(alpha, omega_h, k_h, omega, e_hat, dps=mpmath.mp.dps)
        nodes = _nodes(mpmath.mp.prec)
        sums = {k: mpmath.mpc(0) for k in ns}
        order = sorted(sums)
        steps = [order[0]] + [b - a for a, b in zip(order[:-1], order[1:])]
        distinct_steps = set(steps)
        for lo, hi in zip(pts[:-1], pts[1:]):
            pieces = max(1, math.ceil(float(hi - lo) * (n_max + 1) / (2 * _PHASE_PER_INTERVAL)))
            width = (hi - lo) / pieces
            for j in range(pieces):
                a = lo + j * width
                half = width / 2
                mid = a + half
                for x, wgt in nodes:
                    tau = mid + half * x
                    f = wgt * half * u(tau)
                    z = mpmath.expj(tau)
                    zstep = {d: z**d for d in distinct_steps}
                    zk = f
                    for k, d in zip(order, steps):  # f*z**k, multiplied up through the sorted k
                        zk *= zstep[d]
                        sums[k] += zk
        out = [(s.real / mpmath.pi, s.imag / mpmath.pi) for s in (sums[k] for k in ns)]
    return [(rounded(a, dps), rounded(b, dps)) for a, b in out]


__all__ = ["steady_state_output", "coefficients"]
