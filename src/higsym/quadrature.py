"""Route 2 of docs/conventions.md: harmonics by mpmath quadrature of the model's piecewise output.

The steady-state output is built piece by piece from the model, not from the closed form:
the integrator branch integrates the rate of eq. ``Frsin`` from each zero crossing, the gain
branch is ``k_h*e``, and the switching angle comes from route 2's own bracketing root search on
eq. ``eq:gamma calc`` (:func:`switching_angle`). The standard coefficients of docs/conventions.md
are integrated over the whole period ``[0, 2*pi]``, written as

    ``u(tau) = k_h*e_hat*sin(tau) + d(tau)``,

the gain branch continued over the period plus the integrator's departure from it. The first
term contributes ``b_1 = k_h*e_hat`` and nothing else (orthogonality of the sines); ``d`` vanishes
on the gain intervals, so only the two integrator intervals ``[0, gamma]`` and
``[pi, pi + gamma]`` are integrated, by Gauss-Legendre rules whose truncation error is bounded
(Bernstein-ellipse bound) below the working precision. On the integrator interval,
``d = c_1*sin(s) + 2*c_2*sin(s/2)**2`` with ``c_1 = omega_h*omega**-alpha*e_hat*cos(pi*alpha/2) -
k_h*e_hat`` (the only cancellation: ``-c_1/(k_h*e_hat)`` is the distance to the regime boundary)
and ``c_2 = omega_h*omega**-alpha*e_hat*sin(pi*alpha/2)``; the second interval is evaluated from its
own formula (the crossing at ``pi``) in ``s = tau - pi``, so that no digits of ``s`` are lost to
``pi``. Next to the regime boundary ``a_n ~ gamma**3`` and ``b_n ~ n*gamma**4`` (``n >= 3``) come out
of integrals of that size, not of the cancellation of ``O(1)`` pieces.

Precision: the working precision starts at :func:`higsym.switching.boundary_precision` (``dps`` +
guard + the digits ``c_1`` loses to cancellation); every result is computed twice, at that precision
and 10 digits above it, and the difference, plus the truncation bound and a rounding floor, is the
error estimate of each coefficient. Where a coefficient is not resolved to ``dps`` digits of its
own magnitude, the precision is raised by the missing digits (at most
:data:`MAX_EXTRA_DIGITS` above the start); what is still unresolved then is flagged on the result
(:class:`Coefficients`).
"""

from __future__ import annotations

from functools import lru_cache
from typing import Any, Sequence

import mpmath
from mpmath.calculus.quadrature import GaussLegendre

from . import _params
from ._context import MP
from ._mp import rounded
from .switching import boundary_precision, phase_terms

#: digits between an evaluation and the one that checks it
CHECK_DIGITS = 10
#: how far above its starting precision route 2 may raise the working precision to resolve a coefficient
MAX_EXTRA_DIGITS = 120
_MAX_ATTEMPTS = 4
_NODE_BUCKET_BITS = 256  # Gauss-Legendre nodes are computed at a multiple of this, and cached


@lru_cache(maxsize=16)
def _nodes_at(degree: int, prec: int) -> tuple:
    with mpmath.workprec(prec):
        return tuple(GaussLegendre(mpmath.mp).calc_nodes(degree, prec))


def _nodes(degree: int) -> tuple:
    """``3*2**(degree - 1)`` Gauss-Legendre nodes and weights on ``[-1, 1]`` at the working precision."""
    bucket = -(-(mpmath.mp.prec + 16) // _NODE_BUCKET_BITS) * _NODE_BUCKET_BITS
    return _nodes_at(degree, bucket)


def _newton_bracketed(f, df, lo, hi, digits: int):
    """The root of ``f`` in ``[lo, hi]`` (``f(lo)``, ``f(hi)`` of opposite signs, ``0 < lo < hi``):
    Newton steps kept inside the bracket, bisection where a step leaves it."""
    f_lo = f(lo)
    x = (lo + hi) / 2
    eps = mpmath.mpf(10) ** -digits
    for _ in range(400):
        fx = f(x)
        if fx == 0:
            return x
        if (fx < 0) == (f_lo < 0):
            lo, f_lo = x, fx
        else:
            hi = x
        d = df(x)
        step = fx / d if d else hi - lo
        if abs(step) <= eps * abs(x):
            return x - step
        if hi - lo <= eps * lo:
            return (lo + hi) / 2
        new = x - step
        if not (lo < new < hi):
            # the step left the bracket: the root is next to the end it passed; step from that end
            # instead (its residual has the right sign), bisect if that leaves too or repeats
            end = hi if new >= hi else lo
            f_end = f(end)
            if f_end == 0:
                return end
            d_end = df(end)
            new = end - f_end / d_end if d_end else x
            if not (lo < new < hi) or new == x:
                new = (lo + hi) / 2
        x = new
    raise ArithmeticError("the root search on eq. 'eq:gamma calc' did not converge")


def switching_angle(alpha: Any, omega_h: Any, k_h: Any, omega: Any, dps: int = 30) -> mpmath.mpf:
    """gamma from route 2's own bracketing root search on eq. ``eq:gamma calc`` (no closed form).

    The residual of eq. ``eq:gamma calc`` divided by ``k_h*e_hat``,
    ``rho*(sin(gamma - phi) + sin(phi)) - sin(gamma)``, is evaluated as
    ``c*sin(gamma) + 2*rho*sin(phi)*sin(gamma/2)**2`` with ``c = rho*cos(phi) - 1`` (its slope at 0),
    which loses no digits at small gamma beyond those of ``c``. ``c >= 0`` is the gain regime (0),
    ``sin(phi) = 0`` with ``c < 0`` the integrator regime (pi). Otherwise the residual is negative
    just above 0 and positive at pi, and its sign at ``pi/2`` says which half holds the root; the
    search runs on the smaller of ``gamma`` and ``pi - gamma`` (the latter on the residual written in
    ``pi - gamma``, exact at its end 0), so that ``pi - gamma`` keeps its digits as alpha goes to 0,
    subnormal alpha included, where it falls far below the spacing of the numbers next to pi. The
    bracket's moving end is divided by ``2, 4, 16, 256, ...`` from ``pi/2`` until the residual is
    negative, the bracket is bisected geometrically to a factor 2, and bracketed Newton steps finish.
    Computed at ``dps`` + 10 digits of the current inputs, so a caller near the regime boundary
    passes a ``dps`` that covers the digits ``c`` loses there.

    Examples
    --------
    >>> import math
    >>> import mpmath
    >>> from higsym.switching import switching_angle as closed_form
    >>> g = switching_angle(0.5, 1, 1, 2, dps=40)
    >>> bool(abs(g - closed_form(0.5, 1, 1, 2, dps=40)) < 1e-39)
    True
    >>> switching_angle("0.5", 1, 1, "0.4"), float(switching_angle(0, 1, 2, 1)) == math.pi  # gain, integrator
    (mpf('0.0'), True)
    >>> g, ref = switching_angle(1e-300, 1, 2, 1, dps=320), closed_form(1e-300, 1, 2, 1, dps=320)
    >>> with mpmath.workdps(320):   # pi - gamma = 2*atan(q/|c|) = pi*alpha here (rho = 1/2), all its digits
    ...     delta = mpmath.pi - g
    ...     bool(1e-301 < delta < 1e-299 and abs(delta - (mpmath.pi - ref)) < 1e-318 * delta)
    True
    """
    dps = _params.check_integer("dps", dps, 1, _params.MAX_DPS)
    _params.check_model(alpha, omega_h, k_h)
    _params.check_positive_scalar("omega", omega)
    with mpmath.workdps(dps + 10):
        a, wh, kh = _params.model_to_mpf(alpha, omega_h, k_h)
        rho = (wh / kh) * mpmath.power(_params.to_mpf("omega", omega), -a)
        cphi, sphi = phase_terms(MP, a)
        root, _ = _root(rho, cphi, sphi, dps + 5)
    return rounded(root, dps)


def _root(rho, cphi, sphi, digits: int):
    """``(gamma, regime)`` by the root search of :func:`switching_angle` at the working precision.

    The residual is ``f(g) = c*sin(g) + 2*q*sin(g/2)**2``; its root has ``tan(gamma/2) = -c/q``, so it
    lies below ``pi/2`` where ``c + q = f(pi/2) > 0`` and above it otherwise. Above, the search runs on
    ``delta = pi - gamma`` with ``h(d) = -f(pi - d) = -c*sin(d) - 2*q*cos(d/2)**2``: ``delta`` can be
    far below the spacing of the numbers next to pi (``delta ~ 2*q/|c|``, ``q ~ pi*alpha/2*rho`` as
    alpha goes to 0, subnormal alpha included), and there the sign of ``f`` at the number nearest pi
    is that of pi's rounding, not of ``2*q``: a search on gamma itself has no sign change to find.
    ``h`` is exact at ``d = 0`` (``-2*q < 0``), so the search on ``delta`` keeps its relative digits.
    """
    c = rho * cphi - 1
    if c >= 0:
        return mpmath.mpf(0), "gain"
    if sphi == 0:
        return +mpmath.pi, "integrator"
    q = rho * sphi
    half = mpmath.pi / 2
    middle = c + q  # f(pi/2)
    if middle == 0:
        return half, "integrator-gain"
    if middle > 0:  # gamma in (0, pi/2): f(g) < 0 just above 0, f(pi/2) > 0

        def f(g):
            return c * mpmath.sin(g) + 2 * q * mpmath.sin(g / 2) ** 2

        def df(g):
            return c * mpmath.cos(g) + q * mpmath.sin(g)

        ratio = -c / q
    else:  # delta = pi - gamma in (0, pi/2): h(d) < 0 just above 0, h(pi/2) = -(c + q) > 0

        def f(d):
            return -c * mpmath.sin(d) - 2 * q * mpmath.cos(d / 2) ** 2

        def df(d):
            return -c * mpmath.cos(d) + q * mpmath.sin(d)

        ratio = q / -c
    # the root x of the variable searched has tan(x/2) = ratio <= 1, so x >= pi*ratio/2 > ratio: the
    # residual is negative at ratio*2**-prec, where the search down from pi/2 stops (the divisors grow
    # as squares, so a step may pass far below the root: it stops there instead)
    floor = ratio * mpmath.mpf(2) ** -mpmath.mp.prec
    hi, lo, k = half, half / 2, 1
    while f(lo) >= 0:
        if lo <= floor:
            raise ArithmeticError("no sign change found for the switching equation")
        hi, lo, k = lo, max(mpmath.ldexp(lo, -k), floor), 2 * k
    while hi > 2 * lo:
        mid = mpmath.sqrt(lo * hi)
        if f(mid) < 0:
            lo = mid
        else:
            hi = mid
    x = _newton_bracketed(f, df, lo, hi, digits)
    return (x if middle > 0 else mpmath.pi - x), "integrator-gain"


def steady_state_output(alpha: Any, omega_h: Any, k_h: Any, omega: Any, e_hat: Any = 1, dps: int = 30):
    """The model's steady-state output ``u(tau)`` over one period, as an mpmath callable.

    Returns ``(u, breakpoints)``: ``u`` is valid on ``[0, 2*pi]``, ``breakpoints`` are the
    mode switches ``0, gamma, pi, pi + gamma, 2*pi`` (gamma from :func:`switching_angle`).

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
    gamma = switching_angle(alpha, omega_h, k_h, omega, dps=dps)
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

    if sphi == 0 and gamma > 0:  # integrator regime at alpha = 0: u = omega_h*e throughout
        return (lambda tau: amp * mpmath.sin(tau)), [mpmath.mpf(0), mpmath.pi, 2 * mpmath.pi]
    pts = [mpmath.mpf(0), gamma, mpmath.pi, mpmath.pi + gamma, 2 * mpmath.pi]
    return u, [p for i, p in enumerate(pts) if i == 0 or p > pts[i - 1]]


class Coefficients(list):
    """``[(a_n, b_n), ...]`` of :func:`coefficients`, with what route 2 knows of their accuracy.

    Attributes
    ----------
    n : list of int
        The harmonics, in the order of the list.
    dps : int
        The digits asked for; the values are rounded to them.
    error : list of (mpf, mpf)
        Estimated absolute error of each ``(a_n, b_n)`` before rounding to ``dps``.
    resolved : list of (bool, bool)
        Whether each coefficient has ``dps`` correct digits of its own magnitude
        (``error <= 10**-dps*|coefficient|``; an exact zero with zero error is resolved).
    n1 : mpf
        ``|b_1 + 1j*a_1|`` (``e_hat*|N_1|``), the scale of the absolute contract.
    working_dps : int
        The working precision of the last evaluation.

    Examples
    --------
    >>> c = coefficients(0.5, 1, 1, [1, 3], 2.0, dps=20)
    >>> len(c), c.n, c.all_resolved, bool(c.error_n1 < 1e-20)
    (2, [1, 3], True, True)
    """

    n: list
    dps: int
    error: list
    resolved: list
    n1: Any
    working_dps: int

    @property
    def all_resolved(self) -> bool:
        """Every coefficient has ``dps`` digits of its own magnitude."""
        return all(ra and rb for ra, rb in self.resolved)

    @property
    def error_n1(self):
        """The largest estimated error, relative to ``|b_1 + 1j*a_1|`` (0 when that is 0)."""
        worst = max((max(ea, eb) for ea, eb in self.error), default=mpmath.mpf(0))
        return worst / self.n1 if self.n1 else mpmath.mpf(0) * worst


def _pieces(length, k_max: int, degree: int, scale, target):
    """Sub-intervals of ``[0, length]`` for which the Gauss-Legendre truncation error of
    ``int d(s)*exp(1j*k*s) ds`` (every ``k <= k_max``) is below ``target``; returns
    ``(pieces, bound)``. ``scale(R, y)`` bounds ``|d|`` at ``|s| <= R``, ``|Im s| <= y``."""
    nodes = 3 * 2 ** (degree - 1)
    with mpmath.workdps(20):
        length, target = mpmath.mpf(length), mpmath.mpf(target)
        kk = max(k_max, 1)
        # the asymptotic optimum: (e*theta/(4*N))**(2*N) <= target, theta = kk*h
        per = 4 * nodes / mpmath.e * mpmath.power(target / (1 + abs(scale(length, 0)) * length), 1 / (2 * nodes))
        m = max(1, int(mpmath.ceil(kk * length / 2 / per)))
        for _ in range(60):
            h = length / (2 * m)
            best = mpmath.inf
            for f in (0.5, 1, 2, 4):
                rho = max(mpmath.mpf("1.5"), f * 4 * nodes / (kk * h))
                b, big_a = (rho - 1 / rho) / 2, (rho + 1 / rho) / 2
                big_m = h * scale(length - h + h * big_a, h * b) * mpmath.exp(kk * h * b)
                best = min(best, m * 64 * big_m / (15 * (rho**2 - 1) * rho ** (2 * nodes)))
            if best <= target:
                return m, best
            m = max(m + 1, int(m * 1.25))
    raise ArithmeticError("no Gauss-Legendre partition met the truncation bound")  # pragma: no cover


def _evaluate(alpha, omega_h, k_h, omega, e_hat, ks, p):
    """One evaluation at ``p`` digits: ``{k: sum}`` (``sum = pi*(a_k + 1j*b_k)``), the truncation
    bound and the rounding floor of the sums, per parity of ``k``."""
    with mpmath.workdps(p):
        a, wh, kh = _params.model_to_mpf(alpha, omega_h, k_h)
        w, eh = _params.to_mpf("omega", omega), _params.to_mpf("e_hat", e_hat)
        rho = (wh / kh) * mpmath.power(w, -a)
        cphi, sphi = phase_terms(MP, a)
        with mpmath.workdps(p + 10):
            gamma, regime = _root(rho, cphi, sphi, p + 5)
        gamma = +gamma
        amp = eh * wh * mpmath.power(w, -a)
        if regime == "integrator":  # integrator regime (alpha = 0): u = omega_h*e over the whole period
            sine, c1, c2 = amp, mpmath.mpf(0), mpmath.mpf(0)
        else:  # the gain branch continued over the period, and the integrator's departure from it
            sine, c1, c2 = kh * eh, amp * cphi - kh * eh, amp * sphi
        sums = {k: mpmath.mpc(0) for k in ks}
        floor = {0: mpmath.mpf(0), 1: mpmath.mpf(0)}
        trunc = mpmath.mpf(0)
        if gamma > 0 and (c1 or c2):
            ac1, ac2 = abs(c1), abs(c2)

            def scale(R, y):
                s1 = min(mpmath.sinh(R), mpmath.cosh(y))
                s2 = min(mpmath.sinh(R / 2), mpmath.cosh(y / 2))
                return ac1 * s1 + 2 * ac2 * s2**2

            target = mpmath.mpf(10) ** -(p + 3) * (abs(sine) + ac1 + ac2)
            # 48 nodes per piece, or 96 where that takes fewer evaluations (long intervals, many digits)
            degree, (m, trunc) = 5, _pieces(gamma, max(ks), 5, scale, target)
            if m > 2:
                m6, trunc6 = _pieces(gamma, max(ks), 6, scale, target)
                if 2 * m6 < 0.7 * m:
                    degree, m, trunc = 6, m6, trunc6
            nodes = _nodes(degree)
            groups = {par: sorted(k for k in ks if k % 2 == par) for par in (0, 1)}
            chains = {}
            for par, order in groups.items():
                if order:
                    steps = [order[0]] + [y - x for x, y in zip(order[:-1], order[1:])]
                    chains[par] = (order, steps)
            distinct = {d for _, steps in chains.values() for d in steps}
            width = gamma / m
            half = width / 2
            for j in range(m):
                mid = j * width + half
                for x, wgt in nodes:
                    s = mid + half * x
                    sin_s, hav = mpmath.sin(s), 2 * mpmath.sin(s / 2) ** 2
                    # tau = s: crossing at 0, u = amp*(sin*cphi - cos*sphi + sphi)
                    d0 = c1 * sin_s + c2 * hav
                    # tau = pi + s: crossing at pi, u = amp*(sin(tau)*cphi - cos(tau)*sphi - sphi) with
                    # sin(tau) = -sin(s), cos(tau) = -cos(s); the gain branch is sine*sin(tau) = -sine*sin(s)
                    d1 = (-c1) * sin_s - c2 * hav
                    fw = wgt * half
                    # exp(1j*k*tau) = (-1)**k*exp(1j*k*s): even k take d0 + d1, odd k d0 - d1
                    g = {0: fw * (d0 + d1), 1: fw * (d0 - d1)}
                    z = mpmath.expj(s)
                    zstep = {d: z if d == 1 else mpmath.expj(d * s) for d in distinct}
                    for par, (order, steps) in chains.items():
                        if not g[par]:
                            continue
                        floor[par] += abs(g[par])
                        zk = mpmath.mpc(g[par])
                        for k, d in zip(order, steps):
                            zk *= zstep[d]
                            sums[k] += zk
            trunc *= 2  # the two integrator intervals
        # a parity whose integrand vanished at every node (even k: d(pi + s) = -d(s)) is integrated exactly
        truncs = {par: trunc if floor[par] else mpmath.mpf(0) for par in (0, 1)}
        if 1 in sums:
            sums[1] += mpmath.mpc(0, mpmath.pi * sine)
        return sums, truncs, floor


def coefficients(alpha: Any, omega_h: Any, k_h: Any, n: Sequence[int], omega: Any, e_hat: Any = 1,
                 dps: int = 40) -> Coefficients:
    """``[(a_n, b_n) for n in n]`` by Gauss-Legendre quadrature at ``dps`` digits (route 2).

    Parameters
    ----------
    alpha, omega_h, k_h : real
        Model parameters, ``0 <= alpha <= 1``, ``omega_h, k_h > 0``.
    n : sequence of int
        Harmonics, ``>= 1`` (at least one).
    omega, e_hat : real
        Input frequency and amplitude, ``> 0`` (scalars; strings keep all their digits).
    dps : int
        Decimal digits, ``1 <= dps <= MAX_DPS``.

    Returns
    -------
    Coefficients
        A list of ``(a_n, b_n)`` (mpmath numbers rounded to ``dps``) that also carries the error
        estimate and the resolution flags of each coefficient.

    Notes
    -----
    The contract: every coefficient has an (estimated) absolute error of at most
    ``10**-dps*|b_1 + 1j*a_1|`` (``dps`` digits relative to ``e_hat*|N_1|``), and a coefficient flagged
    ``resolved`` has at most ``10**-dps`` of its own magnitude. Route 2 resolves every coefficient of
    the model whose magnitude it can separate from zero within :data:`MAX_EXTRA_DIGITS` extra
    digits: next to the regime boundary too (``a_n ~ gamma**3``, ``b_n ~ n*gamma**4``), and exact zeros
    (even ``n``; the gain regime, where ``u = k_h*e``) come out as exact zeros. A coefficient it cannot
    resolve is returned with ``resolved`` False (no warning, no error): its value still meets the
    absolute contract, unless ``error_n1`` says otherwise. The error estimate is the difference of
    two evaluations 10 digits apart plus a bound on the rule's truncation error and a rounding
    floor; it is an estimate, not a proof.

    Examples
    --------
    >>> from higsym.harmonics import coefficients as closed_form
    >>> c = coefficients(0.5, 1, 1, [1], 2.0, dps=30)
    >>> (a1, b1), = c
    >>> a, b = closed_form("0.5", 1, 1, 1, 2, dps=30)
    >>> bool(abs(a1 - a) < 1e-29 and abs(b1 - b) < 1e-29), c.all_resolved
    (True, True)
    """
    ns = [int(v) for v in _params.check_harmonic(list(n)).ravel()]
    if not ns:
        raise ValueError("n must hold at least one positive integer (n >= 1); got []")
    dps = _params.check_integer("dps", dps, 1, _params.MAX_DPS)
    _params.check_model(alpha, omega_h, k_h)
    _params.check_positive_scalar("omega", omega)
    _params.check_positive_scalar("e_hat", e_hat)
    ks = sorted(set(ns) | {1})
    p0, _ = boundary_precision(alpha, omega_h, k_h, omega, dps)
    with mpmath.workdps(30):  # gamma near pi: |N_1| ~ rho*k_h*e_hat, b_1 cancels to it
        a, wh, kh = _params.model_to_mpf(alpha, omega_h, k_h)
        rho = (wh / kh) * mpmath.power(_params.to_mpf("omega", omega), -a)
        p0 += max(0, int(mpmath.ceil(-mpmath.log10(rho)))) if rho < 1 else 0
    p = p0
    for attempt in range(_MAX_ATTEMPTS):
        lo, _, _ = _evaluate(alpha, omega_h, k_h, omega, e_hat, ks, p)
        hi, trunc, floor = _evaluate(alpha, omega_h, k_h, omega, e_hat, ks, p + CHECK_DIGITS)
        with mpmath.workdps(p + CHECK_DIGITS):
            pi = +mpmath.pi
            eps = mpmath.mpf(10) ** -(p + CHECK_DIGITS - 3)
            values, errors, missing = {}, {}, 0
            tol = mpmath.mpf(10) ** -dps
            for k in ks:
                diff = hi[k] - lo[k]
                extra = (trunc[k % 2] + eps * floor[k % 2]) / pi
                values[k] = (hi[k].real / pi, hi[k].imag / pi)
                errors[k] = (abs(diff.real) / pi + extra, abs(diff.imag) / pi + extra)
            n1 = abs(mpmath.mpc(values[1][1], values[1][0]))
            resolved = {}
            for k in ks:
                flags = []
                for v, e in zip(values[k], errors[k]):
                    ok = e <= tol * abs(v)
                    flags.append(bool(ok))
                    if not ok:
                        size = max(abs(v), e * mpmath.mpf(10) ** -20, tol * n1 * mpmath.mpf(10) ** -MAX_EXTRA_DIGITS)
                        missing = max(missing, int(mpmath.ceil(mpmath.log10(e / (tol * size)))) if size else 0)
                resolved[k] = tuple(flags)
        if missing == 0 or p + CHECK_DIGITS >= p0 + MAX_EXTRA_DIGITS or attempt == _MAX_ATTEMPTS - 1:
            break
        p = min(p0 + MAX_EXTRA_DIGITS - CHECK_DIGITS, p + missing + 5)
    out = Coefficients((rounded(values[k][0], dps), rounded(values[k][1], dps)) for k in ns)
    out.n, out.dps, out.working_dps = ns, dps, p + CHECK_DIGITS
    out.error = [tuple(rounded(e, 5) for e in errors[k]) for k in ns]
    out.resolved = [resolved[k] for k in ns]
    out.n1 = rounded(n1, dps)
    return out


__all__ = ["CHECK_DIGITS", "MAX_EXTRA_DIGITS", "Coefficients", "switching_angle", "steady_state_output",
           "coefficients"]
