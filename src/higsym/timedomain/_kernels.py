"""The time-domain kernels compiled by numba (``cache=True``): the event logic, the memories, the stepper.

Each function here is a line-by-line transcription of its pure-Python original, which stays
the reference and the fallback (numba not installed, or ``compiled=False``):

* :func:`advance` and what it calls: :func:`higsym.timedomain.events.advance` on one
  interval (the :class:`~higsym.timedomain.events.Interval` as a float array, its closed-form
  terms as rows ``(C, p, offset)``), Brent's method transcribed from scipy's ``brentq.c`` so that
  every event time is the one ``scipy.optimize.brentq`` finds;
* :func:`run_intervals`: the simulator's loop over the intervals
  (:func:`higsym.timedomain.simulator.simulate_intervals`);
* :func:`compressed_push`, :func:`full_push`: one sample into a
  :class:`~higsym.timedomain.memory.CompressedMemory` or
  :class:`~higsym.timedomain.memory.FullMemory` (their arrays, updated in place);
* :func:`stepper_step`: one sample of :class:`~higsym.timedomain.stepper.Stepper` (memory,
  closed-form terms, interval and event logic in one call).

The same floating-point operations in the same order (no ``fastmath``), so the compiled and
Python paths agree to rounding (the tests hold them to 1e-12 and to the same events and
modes). A non-finite state is reported by a status code, never passed on: the callers raise
``FloatingPointError``.

:data:`ENABLED` is the module-wide default (``True`` when numba is installed); every caller
also takes ``compiled=True/False``.
"""

from __future__ import annotations

import math

import numpy as np

try:  # optional: higsym[fast]
    import numba
except ImportError:  # pragma: no cover - exercised without numba only
    numba = None


def _jit(fn):
    return numba.njit(cache=True)(fn) if numba is not None else fn


#: the decorator of every compiled kernel (numba's ``njit(cache=True)``, or nothing without numba), for the kernel
#: modules beside this one (:mod:`higsym.timedomain.blocks`)
jit = _jit


def python(fn):
    """The pure-Python function behind a kernel (itself without numba).

    Examples
    --------
    >>> python(use_compiled) is use_compiled
    True
    """
    return getattr(fn, "py_func", fn)


#: the compiled kernels run by default (numba installed); set ``False`` for the pure-Python path everywhere
ENABLED = numba is not None

INTEGRATOR, UPPER_GAIN, LOWER_GAIN = 1, 2, 3
MAX_SUB_EVENTS = 8
# the interval as a float array (``events.Interval``'s attributes); STATUS carries a root finder's failure
(I_H, I_E0, I_E1, I_D0, I_D1, I_SJ0, I_SJ1, I_SR0, I_SR1, I_GRAZE, I_FLOOR, I_J0, I_J1, I_R0, I_R1,
 I_STATUS) = range(16)
NIV = 16
#: status codes: brentq's sign error (ValueError there), its non-convergence (RuntimeError), a non-finite state
OK, SIGN_ERROR, NO_CONVERGENCE, NON_FINITE = 0, 1, 2, 3
_GRAZE = np.array([0.125, 0.25, 0.375, 0.5, 0.625, 0.75, 0.875])
# the function a root is sought of
F_E, F_UP, F_LO, G_UP, G_LO = 0, 1, 2, 3, 4


def use_compiled(compiled) -> bool:
    """``compiled`` resolved: ``None`` is :data:`ENABLED`; ``True`` without numba is an ``ImportError``.

    Examples
    --------
    >>> use_compiled(False)
    False
    """
    if compiled is None:
        return ENABLED
    if compiled and numba is None:
        raise ImportError("compiled=True needs numba: pip install numba (or higsym[fast])")
    return bool(compiled)


@_jit
def _pymax(a, b):
    return b if b > a else a  # Python's max(a, b)


@_jit
def _pymin(a, b):
    return b if b < a else a  # Python's min(a, b)


@_jit
def _signbit(x):
    return math.copysign(1.0, x) < 0  # C's signbit (NaN's sign bit included)


@_jit
def _sign(x, tol):
    if abs(x) <= tol:
        return 0
    return 1 if x > 0 else -1


@_jit
def _upper_stay(s, r, edot, k_h, paper):
    g = s * (r - k_h * edot)
    return _pymax(g, -s * r) if paper else g


@_jit
def _decide_at_zero(s, r, edot, k_h, tol_r):
    if s == 0:
        return LOWER_GAIN if abs(r) > tol_r else INTEGRATOR
    x = s * r
    if x > s * k_h * edot and abs(x - s * k_h * edot) > tol_r:
        return UPPER_GAIN
    if x < -tol_r:
        return LOWER_GAIN
    return INTEGRATOR


@_jit
def initial_mode(e, edot, u, r, k_h, paper, tol_e, tol_u, tol_r):
    """:func:`higsym.timedomain.events.decide_initial_mode`."""
    s = _sign(e, tol_e)
    if s == 0:
        return _decide_at_zero(_sign(edot, tol_r), r, edot, k_h, tol_r)
    if abs(u - k_h * e) <= tol_u and _upper_stay(s, r, edot, k_h, paper) > 0:
        return UPPER_GAIN
    if abs(u) <= tol_u and -s * r > 0:
        return LOWER_GAIN
    return INTEGRATOR


@_jit
def _at(iv, off, q, tau):
    if off != 0 or q >= 0:
        return off + tau
    return off + _pymax(tau, iv[I_FLOOR])


@_jit
def _term(iv, terms, nt, tau):
    acc = 0.0
    for i in range(nt):
        C, p, off = terms[i, 0], terms[i, 1], terms[i, 2]
        acc += C * _at(iv, off, p, tau) ** p
    return acc


@_jit
def _rate(iv, terms, nt, tau):
    acc = 0.0
    for i in range(nt):
        C, p, off = terms[i, 0], terms[i, 1], terms[i, 2]
        acc += C * p * _at(iv, off, p - 1, tau) ** (p - 1)
    return acc


@_jit
def _set_samples(iv, h, e0, e1, d0, d1, J0, J1, r0, r1, graze):
    """The interval's samples into ``iv`` (its terms not yet added); returns ``r0``, the drive's slope over
    the interval where the rate at its start is unbounded."""
    iv[I_H], iv[I_E0], iv[I_E1], iv[I_D0], iv[I_D1] = h, e0, e1, d0, d1
    iv[I_GRAZE] = graze
    if not math.isfinite(r0):
        r0 = (J1 - J0) / h
    iv[I_SJ0], iv[I_SJ1], iv[I_SR0], iv[I_SR1] = J0, J1, r0, r1
    iv[I_FLOOR] = 1e-9 * h
    iv[I_STATUS] = OK
    return r0


@_jit
def set_interval(iv, terms, nt, h, e0, e1, d0, d1, J0, J1, r0, r1, graze):
    """Fill ``iv`` as :class:`~higsym.timedomain.events.Interval` does (``terms[:nt]`` its terms)."""
    r0 = _set_samples(iv, h, e0, e1, d0, d1, J0, J1, r0, r1, graze)
    if nt:
        J0, J1 = J0 + _term(iv, terms, nt, 0.0), J1 + _term(iv, terms, nt, h)
        r0, r1 = r0 + _rate(iv, terms, nt, 0.0), r1 + _rate(iv, terms, nt, h)
    iv[I_J0], iv[I_J1], iv[I_R0], iv[I_R1] = J0, J1, r0, r1


@_jit
def _set_kink_interval(iv, h, e0, e1, d0, d1, J0, J1, r0, r1, graze, C, p, hp, hq):
    """:func:`set_interval` for one term ``(C, p, 0)`` with ``p > 1``, given ``hp = h**p``, ``hq = h**(p - 1)``.

    The causal simulator's intervals after the first (the ``tau**(1 + alpha)`` kink term): the
    same values as :func:`set_interval`, bit for bit (the term and its rate vanish at ``tau = 0``),
    without its four powers per interval.
    """
    r0 = _set_samples(iv, h, e0, e1, d0, d1, J0, J1, r0, r1, graze)
    iv[I_J0], iv[I_J1] = J0 + (0.0 + C * 0.0), J1 + (0.0 + C * hp)
    iv[I_R0], iv[I_R1] = r0 + (0.0 + C * p * 0.0), r1 + (0.0 + C * p * hq)


@_jit
def _value(h, p0, p1, m0, m1, tau):
    x = tau / h
    x2 = x * x
    x3 = x2 * x
    return ((2 * x3 - 3 * x2 + 1) * p0 + (x3 - 2 * x2 + x) * h * m0
            + (3 * x2 - 2 * x3) * p1 + (x3 - x2) * h * m1)


@_jit
def _slope(h, p0, p1, m0, m1, tau):
    x = tau / h
    x2 = x * x
    return 6 * (x2 - x) * (p0 - p1) / h + (3 * x2 - 4 * x + 1) * m0 + (3 * x2 - 2 * x) * m1


@_jit
def _E(iv, tau):
    return _value(iv[I_H], iv[I_E0], iv[I_E1], iv[I_D0], iv[I_D1], tau)


@_jit
def _Ed(iv, tau):
    return _slope(iv[I_H], iv[I_E0], iv[I_E1], iv[I_D0], iv[I_D1], tau)


@_jit
def _J(iv, terms, nt, tau):
    v = _value(iv[I_H], iv[I_SJ0], iv[I_SJ1], iv[I_SR0], iv[I_SR1], tau)
    return v + _term(iv, terms, nt, tau) if nt else v


@_jit
def _R(iv, terms, nt, tau):
    v = _slope(iv[I_H], iv[I_SJ0], iv[I_SJ1], iv[I_SR0], iv[I_SR1], tau)
    return v + _rate(iv, terms, nt, tau) if nt else v


@_jit
def _f(kind, tau, iv, terms, nt, s, k_h, paper, ua, Ja):
    """The functions of ``events._advance_with_events`` whose roots are events (``kind``: ``F_E`` ... ``G_LO``)."""
    if kind == F_E:
        return _E(iv, tau)
    if kind == F_UP:
        return s * (k_h * _E(iv, tau) - ua - _J(iv, terms, nt, tau) + Ja)
    if kind == F_LO:
        return s * (ua + _J(iv, terms, nt, tau) - Ja)
    if kind == G_UP:
        return _upper_stay(s, _R(iv, terms, nt, tau), _Ed(iv, tau), k_h, paper)
    return -s * _R(iv, terms, nt, tau)


@_jit
def _root(kind, xa, xb, iv, terms, nt, s, k_h, paper, ua, Ja):
    """``scipy.optimize.brentq`` (its brentq.c, maxiter 100) with the tolerances of ``events._root``."""
    xtol = 4e-16 * max(abs(xa), abs(xb), xb - xa) + 1e-300
    rtol = 1e-15
    xpre, xcur = xa, xb
    xblk, fblk, spre, scur = 0.0, 0.0, 0.0, 0.0
    fpre = _f(kind, xpre, iv, terms, nt, s, k_h, paper, ua, Ja)
    fcur = _f(kind, xcur, iv, terms, nt, s, k_h, paper, ua, Ja)
    if fpre == 0:
        return xpre
    if fcur == 0:
        return xcur
    if _signbit(fpre) == _signbit(fcur):
        iv[I_STATUS] = SIGN_ERROR
        return 0.0
    for _ in range(100):
        if fpre != 0 and fcur != 0 and _signbit(fpre) != _signbit(fcur):
            xblk = xpre
            fblk = fpre
            spre = scur = xcur - xpre
        if abs(fblk) < abs(fcur):
            xpre = xcur
            xcur = xblk
            xblk = xpre
            fpre = fcur
            fcur = fblk
            fblk = fpre
        delta = (xtol + rtol * abs(xcur)) / 2
        sbis = (xblk - xcur) / 2
        if fcur == 0 or abs(sbis) < delta:
            return xcur
        if abs(spre) > delta and abs(fcur) < abs(fpre):
            if xpre == xblk:
                stry = -fcur * (xcur - xpre) / (fcur - fpre)
            else:
                dpre = (fpre - fcur) / (xpre - xcur)
                dblk = (fblk - fcur) / (xblk - xcur)
                stry = -fcur * (fblk * dblk - fpre * dpre) / (dblk * dpre * (fblk - fpre))
            if 2 * abs(stry) < min(abs(spre), 3 * abs(sbis) - delta):
                spre = scur
                scur = stry
            else:
                spre = sbis
                scur = sbis
        else:
            spre = sbis
            scur = sbis
        xpre = xcur
        fpre = fcur
        if abs(scur) > delta:
            xcur += scur
        else:
            xcur += delta if sbis > 0 else -delta
        fcur = _f(kind, xcur, iv, terms, nt, s, k_h, paper, ua, Ja)
    iv[I_STATUS] = NO_CONVERGENCE
    return xcur


@_jit
def _first_negative(kind, a, b, tol, iv, terms, nt, s, k_h, paper, ua, Ja):
    """``events._first_negative``; NaN for its ``None`` (a graze)."""
    if _f(kind, a, iv, terms, nt, s, k_h, paper, ua, Ja) > tol:
        return _root(kind, a, b, iv, terms, nt, s, k_h, paper, ua, Ja)
    best, where = -math.inf, math.nan
    for frac in _GRAZE:
        tau = a + frac * (b - a)
        v = _f(kind, tau, iv, terms, nt, s, k_h, paper, ua, Ja)
        if v > best:
            best, where = v, tau
    if best <= tol:
        return math.nan
    return _root(kind, where, b, iv, terms, nt, s, k_h, paper, ua, Ja)


@_jit
def _switch(mode, new, when, ev_t, ev_m, n):
    """The closure ``switch`` of ``events._advance_with_events``: returns ``(mode, event count)``."""
    if new == mode:
        return mode, n
    if n > 0 and ev_t[n - 1] == when:  # a zero-length stay: the entry at this instant is void
        n -= 1
        if n == 0 or ev_m[n - 1] != new:
            ev_t[n], ev_m[n] = when, new
            n += 1
    else:
        ev_t[n], ev_m[n] = when, new
        n += 1
    return new, n


@_jit
def _finish(mode, u, iv, terms, nt, k_h, tol_e, tol_r, t0, ev_t, ev_m, n):
    e1 = iv[I_E1]
    if _sign(e1, tol_e) == 0:
        new = _decide_at_zero(_sign(iv[I_D1], tol_r), iv[I_R1], iv[I_D1], k_h, tol_r)
        mode, n = _switch(mode, new, t0 + iv[I_H], ev_t, ev_m, n)
        return mode, 0.0, n
    if e1 > 0:
        lo, hi = 0.0, k_h * e1
    else:
        lo, hi = k_h * e1, 0.0
    if mode == UPPER_GAIN:
        u = k_h * e1
    elif mode == LOWER_GAIN:
        u = 0.0
    return mode, _pymin(_pymax(u, lo), hi), n


@_jit
def _catch_up(mode, u, iv, terms, nt, a, k_h, paper, tol_e, tol_u, tol_r, t0, ev_t, ev_m, n):
    e1 = iv[I_E1]
    if mode == INTEGRATOR:
        cand = u + iv[I_J1] - _J(iv, terms, nt, a)
    else:
        cand = k_h * e1 if mode == UPPER_GAIN else 0.0
    if e1 > 0:
        lo, hi = 0.0, k_h * e1
    else:
        lo, hi = k_h * e1, 0.0
    u = _pymin(_pymax(cand, lo), hi)
    new = initial_mode(e1, iv[I_D1], u, iv[I_R1], k_h, paper, tol_e, tol_u, tol_r)
    mode, n = _switch(mode, new, t0 + iv[I_H], ev_t, ev_m, n)
    return _finish(mode, u, iv, terms, nt, k_h, tol_e, tol_r, t0, ev_t, ev_m, n)


@_jit
def _advance_with_events(mode, u, iv, terms, nt, k_h, paper, tol_e, tol_u, tol_r, t0, ev_t, ev_m, n):
    h = iv[I_H]
    a = 0.0
    s1 = _sign(iv[I_E1], tol_e)
    zero_done_at = 0.0 if _sign(iv[I_E0], tol_e) == 0 else math.nan  # NaN: None
    for _ in range(MAX_SUB_EVENTS):
        if a >= h:
            break
        sa = _sign(_E(iv, a), tol_e)
        if sa == 0 and zero_done_at != a:
            u = 0.0
            nxt = s1 if s1 else _sign(_Ed(iv, a), tol_r)
            new = _decide_at_zero(nxt, _R(iv, terms, nt, a), _Ed(iv, a), k_h, tol_r)
            mode, n = _switch(mode, new, t0 + a, ev_t, ev_m, n)
            zero_done_at = a
        b = _root(F_E, a, h, iv, terms, nt, 0, k_h, paper, 0.0, 0.0) if sa * s1 < 0 else h
        if iv[I_STATUS]:
            return mode, u, False, n
        s = sa if sa else (s1 if s1 else _sign(_E(iv, (a + b) / 2), tol_e))
        if s == 0:
            u = 0.0
            new = _decide_at_zero(0, _R(iv, terms, nt, b), _Ed(iv, b), k_h, tol_r)
            mode, n = _switch(mode, new, t0 + a, ev_t, ev_m, n)
            a = zero_done_at = b
            continue
        if mode == INTEGRATOR:
            ua, Ja = u, _J(iv, terms, nt, a)
            tol = _pymax(tol_u, iv[I_GRAZE])
            have_up = have_lo = False
            tau_up = tau_lo = 0.0
            graze_up = graze_lo = False
            if _f(F_UP, b, iv, terms, nt, s, k_h, paper, ua, Ja) < -tol_u:
                x = _first_negative(F_UP, a, b, tol, iv, terms, nt, s, k_h, paper, ua, Ja)
                have_up, graze_up = True, math.isnan(x)
                tau_up = a if graze_up else x
            if _f(F_LO, b, iv, terms, nt, s, k_h, paper, ua, Ja) < -tol_u:
                x = _first_negative(F_LO, a, b, tol, iv, terms, nt, s, k_h, paper, ua, Ja)
                have_lo, graze_lo = True, math.isnan(x)
                tau_lo = a if graze_lo else x
            if iv[I_STATUS]:
                return mode, u, False, n
            if not (have_up or have_lo):
                u, a = ua + _J(iv, terms, nt, b) - Ja, b
                continue
            # min over the contacts (tau, graze, face), as tuples compare
            if have_up and (not have_lo or not (tau_lo < tau_up or (tau_lo == tau_up and graze_up and not graze_lo))):
                tau, graze, face = tau_up, graze_up, UPPER_GAIN
            else:
                tau, graze, face = tau_lo, graze_lo, LOWER_GAIN
            if graze:  # never left the face: slide along it to the end of the lobe
                mode, n = _switch(mode, face, t0 + a, ev_t, ev_m, n)
                u = k_h * _E(iv, b) if face == UPPER_GAIN else 0.0
                a = b
                continue
            u = k_h * _E(iv, tau) if face == UPPER_GAIN else 0.0
            if face == UPPER_GAIN:
                stay = _upper_stay(s, _R(iv, terms, nt, tau), _Ed(iv, tau), k_h, paper)
            else:
                stay = -s * _R(iv, terms, nt, tau)
            if stay > 0:
                mode, n = _switch(mode, face, t0 + tau, ev_t, ev_m, n)
            a = tau
            continue
        kind = G_UP if mode == UPPER_GAIN else G_LO
        ga = _f(kind, a, iv, terms, nt, s, k_h, paper, 0.0, 0.0)
        gb = _f(kind, b, iv, terms, nt, s, k_h, paper, 0.0, 0.0)
        if ga > 0 and gb > 0:
            u = k_h * _E(iv, b) if mode == UPPER_GAIN else 0.0
            a = b
            continue
        tau = _root(kind, a, b, iv, terms, nt, s, k_h, paper, 0.0, 0.0) if ga > 0 else a
        if iv[I_STATUS]:
            return mode, u, False, n
        u = k_h * _E(iv, tau) if mode == UPPER_GAIN else 0.0
        mode, n = _switch(mode, INTEGRATOR, t0 + tau, ev_t, ev_m, n)
        a = tau
    if a < h:
        mode, u, n = _catch_up(mode, u, iv, terms, nt, a, k_h, paper, tol_e, tol_u, tol_r, t0, ev_t, ev_m, n)
        return mode, u, True, n
    mode, u, n = _finish(mode, u, iv, terms, nt, k_h, tol_e, tol_r, t0, ev_t, ev_m, n)
    return mode, u, False, n


@_jit
def advance(mode, u, iv, terms, nt, k_h, paper, tol_e, tol_u, tol_r, t0, ev_t, ev_m, n):
    """:func:`higsym.timedomain.events.advance`: ``(mode, u, fallback, event count)``; ``iv[I_STATUS]`` a failure.

    The events go to ``ev_t[n:], ev_m[n:]``, which must have room for ``2*MAX_SUB_EVENTS + 2`` more.
    """
    w = quiet(mode, u, iv, k_h, paper, tol_e, tol_u)
    if not math.isnan(w):
        return mode, w, False, n
    return _advance_with_events(mode, u, iv, terms, nt, k_h, paper, tol_e, tol_u, tol_r, t0, ev_t, ev_m, n)


@_jit
def quiet(mode, u, iv, k_h, paper, tol_e, tol_u):
    """The output at the interval's end if the interval is quiet (no event can occur in it), else NaN.

    The first test of :func:`higsym.timedomain.events.advance`, on its own so that the loops call
    the (large) event logic only where an event may be: most intervals are quiet.
    """
    e1 = iv[I_E1]
    s1 = _sign(e1, tol_e)
    s0 = _sign(iv[I_E0], tol_e)
    if s0 == s1 and s1 != 0:
        if mode == INTEGRATOR:
            w = u + iv[I_J1] - iv[I_J0]
            if s1 * w > tol_u and s1 * (k_h * e1 - w) > tol_u:
                return w
        elif mode == UPPER_GAIN:
            if (_upper_stay(s1, iv[I_R1], iv[I_D1], k_h, paper) > 0
                    and _upper_stay(s1, iv[I_R0], iv[I_D0], k_h, paper) > 0):
                return k_h * e1
        elif -s1 * iv[I_R1] > 0 and -s1 * iv[I_R0] > 0:
            return 0.0
    return math.nan


_ROOM = 2 * MAX_SUB_EVENTS + 4


@_jit
def _grow(ev_t, ev_m, n):
    if n + _ROOM <= ev_t.size:
        return ev_t, ev_m
    t2 = np.empty(2 * ev_t.size + _ROOM)
    m2 = np.empty(2 * ev_m.size + _ROOM, dtype=np.int64)
    t2[:n] = ev_t[:n]
    m2[:n] = ev_m[:n]
    return t2, m2


@_jit
def run_intervals(t, e, d0, d1, J0, J1, r0, r1, graze, kink, power, first_terms, k_h, paper, tol_e, tol_u,
                  tol_r, u, mode, u_out, m_out):
    """The loop of :func:`higsym.timedomain.simulator.simulate_intervals` over every interval.

    ``kink`` (empty: none) gives the ``tau**power`` term of each interval after the first,
    ``first_terms`` the first interval's terms. Fills ``u_out[1:], m_out[1:]``; returns
    ``(event times, event modes, fallbacks, status, sample)``: ``status`` nonzero (a root
    finder's failure, a non-finite output) at interval ``sample - 1``.
    """
    n_int = t.size - 1
    h = t[1] - t[0]
    iv = np.empty(NIV)
    terms = np.zeros((3, 3))
    ev_t = np.empty(64 + n_int // 8)
    ev_m = np.empty(64 + n_int // 8, dtype=np.int64)
    ev_t[0], ev_m[0] = t[0], mode
    n = 1
    fallbacks = 0
    has_kink = kink.size > 0
    hp, hq = h**power, h ** (power - 1)
    for j in range(n_int):
        if j == 0:
            nt = first_terms.shape[0]
            terms[:nt] = first_terms
            set_interval(iv, terms, nt, h, e[j], e[j + 1], d0[j], d1[j], J0[j], J1[j], r0[j], r1[j], graze[j])
        elif has_kink and kink[j] != 0:
            nt = 1
            terms[0, 0], terms[0, 1], terms[0, 2] = kink[j], power, 0.0
            _set_kink_interval(iv, h, e[j], e[j + 1], d0[j], d1[j], J0[j], J1[j], r0[j], r1[j], graze[j], kink[j],
                               power, hp, hq)
        else:
            nt = 0
            set_interval(iv, terms, nt, h, e[j], e[j + 1], d0[j], d1[j], J0[j], J1[j], r0[j], r1[j], graze[j])
        w = quiet(mode, u, iv, k_h, paper, tol_e, tol_u)
        if not math.isnan(w):  # the common case, without the event logic's call
            u = w
        else:
            ev_t, ev_m = _grow(ev_t, ev_m, n)
            mode, u, fb, n = _advance_with_events(mode, u, iv, terms, nt, k_h, paper, tol_e, tol_u, tol_r, t[j],
                                                  ev_t, ev_m, n)
            if iv[I_STATUS]:
                return ev_t[:n], ev_m[:n], fallbacks, int(iv[I_STATUS]), j + 1
            fallbacks += fb
        if not math.isfinite(u):
            return ev_t[:n], ev_m[:n], fallbacks, NON_FINITE, j + 1
        u_out[j + 1] = u
        m_out[j + 1] = mode
    return ev_t[:n], ev_m[:n], fallbacks, OK, 0


@_jit
def far_moments(ca, cb, q, scale, k, A, B):
    """:func:`higsym.timedomain.operators._far_moments` in one pass per ``k``: ``A``, ``B`` filled in place.

    ``ca[m] = binom(q, m)/(m + 1)``, ``cb[m] = binom(q, m)/(m + 2)``, ``q = nu - 1``; the same Horner
    steps and the same products as the numpy lines there.
    """
    T = ca.size
    for i in range(k.size):
        inv = 1.0 / k[i]
        a = ca[T - 1]
        b = cb[T - 1]
        for m in range(T - 2, -1, -1):
            a = a * inv + ca[m]
            b = b * inv + cb[m]
        power = k[i] ** q * scale
        A[i] = a * power
        B[i] = b * power


# ---- the streaming memories: their state in one float array (``memory._Memory._buf``) ----------------------
#: header slots of a memory's buffer
M_J, M_X0, M_H, M_NU, M_DECAY, M_SCALE, M_SIZE, M_COUNT, M_RG = range(9)
M_HEADER = 9


@_jit
def compressed_views(buf):
    """``(A, B, E, a, b, c, w_far, H, K, ring, ring_slope)`` of a compressed memory's buffer."""
    L, M = int(buf[M_SIZE]), int(buf[M_COUNT])
    o = M_HEADER
    A = buf[o:o + L + 1]
    o += L + 1
    B = buf[o:o + L + 1]
    o += L + 1
    E, a, b = buf[o:o + M], buf[o + M:o + 2 * M], buf[o + 2 * M:o + 3 * M]
    c, w_far = buf[o + 3 * M:o + 4 * M], buf[o + 4 * M:o + 5 * M]
    H, K = buf[o + 5 * M:o + 6 * M], buf[o + 6 * M:o + 7 * M]
    o += 7 * M
    ring = buf[o:o + L + 1]
    ring_slope = buf[o + L + 1:o + 2 * L + 1]
    return A, B, E, a, b, c, w_far, H, K, ring, ring_slope


@_jit
def full_views(buf):
    """``(x, slope, A_all, c_all, tail)`` of a full memory's buffer."""
    S = int(buf[M_SIZE])
    o = M_HEADER
    return buf[o:o + S], buf[o + S:o + 2 * S], buf[o + 2 * S:o + 3 * S], buf[o + 3 * S:o + 4 * S], \
        buf[o + 4 * S:o + 5 * S]


@_jit
def _memory_kernel(buf, tau):
    if tau <= 0:
        return math.inf
    return buf[M_SCALE] * math.exp((buf[M_NU] - 1) * math.log(tau) - buf[M_DECAY] * tau) * buf[M_RG]


@_jit
def compressed_push(buf, value):
    """:meth:`higsym.timedomain.memory.CompressedMemory.push` on its buffer: ``(value, derivative)``."""
    A, B, E, a, b, c, w_far, H, K, ring, ring_slope = compressed_views(buf)
    j = int(buf[M_J]) + 1
    buf[M_J] = j
    L = int(buf[M_SIZE])
    h = buf[M_H]
    if j == 0:
        buf[M_X0] = value
        ring[0] = value
        return 0.0, (math.copysign(math.inf, value) if value else 0.0)
    if j >= L + 1:  # the sample pair leaving the local window enters the exponentials
        xa, xb = ring[L - 1], ring[L]
        for i in range(H.size):
            H[i] = H[i] * E[i] + (a[i] * xb + b[i] * xa)
            K[i] = K[i] * E[i] + c[i] * ((xa - xb) / h)
    slope = (value - ring[0]) / h
    for i in range(L, 0, -1):
        ring[i] = ring[i - 1]
    ring[0] = value
    for i in range(L - 1, 0, -1):
        ring_slope[i] = ring_slope[i - 1]
    ring_slope[0] = slope
    m = min(j, L)
    # np.dot as the Python push (the same BLAS call, so the same rounding)
    y = np.dot(A[:m] - B[:m], ring[:m]) + np.dot(B[:m], ring[1:m + 1])
    d = np.dot(A[:m], ring_slope[:m])
    if j > L:
        y += np.dot(w_far, H)
        d += np.dot(w_far, K)
    return y, d + buf[M_X0] * _memory_kernel(buf, j * h)


@_jit
def full_push(buf, value):
    """:meth:`higsym.timedomain.memory.FullMemory.push` on its buffer (room for the sample checked by the caller)."""
    x, slope, A_all, c_all, tail = full_views(buf)
    j = int(buf[M_J]) + 1
    buf[M_J] = j
    h = buf[M_H]
    x[j] = value
    if j == 0:
        buf[M_X0] = value
        return 0.0, (math.copysign(math.inf, value) if value else 0.0)
    slope[j - 1] = (value - x[j - 1]) / h
    # plain loops, not np.dot: numba's BLAS is threaded for long records, which on a shared machine costs 10-25x
    # (the sums then differ from numpy's by rounding, about 1e-15 relative)
    y = 0.0
    for i in range(j + 1):
        y += c_all[i] * x[j - i]
    d = 0.0
    for i in range(j):
        d += A_all[i] * slope[j - 1 - i]
    x0 = buf[M_X0]
    return y - x0 * tail[j], d + x0 * _memory_kernel(buf, j * h)


# ---- the stepper: one sample in one call ----------------------------------------------------------------------
#: float slots of the stepper's state
(S_ALPHA, S_WH, S_KH, S_H, S_C, S_IMPULSE, S_U, S_E, S_J, S_R, S_EPREV, S_JPREV, S_SLOPE, S_SCALE_E, S_SCALE_R,
 S_G1, S_G2, S_TOL_E, S_TOL_U, S_TOL_R, S_HP, S_HQ) = range(22)
NFS = 22
#: int slots: sample index, mode, paper, fallbacks, event count, status, memory kind (0 none, 1 full, 2 compressed)
I_J, I_MODE, I_PAPER, I_FALLBACKS, I_NEV, I_STAT, I_MEM = range(7)
NIS = 7
MEMORY_FULL, NEED_ROOM = 4, 5


@_jit
def stepper_step(e, fs, ist, mem, ev_t, ev_m, rel_e, rel_u, rel_r):
    """:meth:`higsym.timedomain.stepper.Stepper.step` for a finite ``e`` (the first sample's output preset).

    Returns the output; NaN with ``ist[I_STAT]`` set when the step did not complete (a full
    memory, no room for events: nothing changed) or produced a non-finite value.
    """
    return stepper_step_into(e, fs, ist, mem, ev_t, ev_m, rel_e, rel_u, rel_r, np.empty((3, 3)), np.empty(NIV))


@_jit
def stepper_step_into(e, fs, ist, mem, ev_t, ev_m, rel_e, rel_u, rel_r, terms, iv):
    """:func:`stepper_step` with its scratch arrays given (``terms`` 3 x 3, ``iv`` of :data:`NIV`), so that a
    loop of steps allocates them once (:func:`higsym.timedomain.blocks.run_block`)."""
    n = ist[I_NEV]
    if n + _ROOM > ev_t.size:
        ist[I_STAT] = NEED_ROOM
        return math.nan
    alpha, w, k_h, h = fs[S_ALPHA], fs[S_WH], fs[S_KH], fs[S_H]
    j = ist[I_J]
    kind = ist[I_MEM]
    paper = ist[I_PAPER] != 0
    e_old = fs[S_E]
    # the drive: (J, r at the new sample, r at the interval's start)
    if alpha == 1:
        J = fs[S_J] + (h * (e + e_old) / 2) * w if j >= 0 else 0.0
        r, r_prev = w * e, w * e_old
    elif alpha == 0:
        sl = (e - e_old) / h if j >= 0 else 0.0
        J, r, r_prev = w * e, w * sl, w * sl
    else:
        if kind == 1:
            if int(mem[M_J]) + 1 >= int(mem[M_SIZE]):
                ist[I_STAT] = MEMORY_FULL
                return math.nan
            y, d = full_push(mem, e)
        else:
            y, d = compressed_push(mem, e)
        J, r, r_prev = w * y, w * d, fs[S_R]
    scale_e = _pymax(fs[S_SCALE_E], abs(e))
    fs[S_SCALE_E] = scale_e
    tol_e = rel_e * _pymax(scale_e, 1e-300)
    tol_u = rel_u * k_h * _pymax(scale_e, 1e-300)
    u = fs[S_U]
    if j >= 0:
        slope = (e - e_old) / h
        if math.isfinite(r):
            fs[S_SCALE_R] = _pymax(_pymax(fs[S_SCALE_R], abs(r)), k_h * abs(slope))
        tol_r = rel_r * _pymax(fs[S_SCALE_R], 1e-300)
        start = j * h
        if j >= 1:
            graze = (k_h * abs(e - 2 * e_old + fs[S_EPREV]) + abs(J - 2 * fs[S_J] + fs[S_JPREV])) / 4
        else:
            graze = 0.0
        J0, J1, r0, r1 = fs[S_J], J, r_prev, r
        nt = 0
        if 0 < alpha < 1:  # the kink (and the step at t0) in closed form
            kink = slope - fs[S_SLOPE]
            if kink:
                terms[nt, 0], terms[nt, 1], terms[nt, 2] = w * kink * fs[S_G2], 1 + alpha, 0.0
                nt += 1
            step = e_old if j == 0 else 0.0
            if step:
                terms[nt, 0], terms[nt, 1], terms[nt, 2] = w * step * fs[S_G1], alpha, 0.0
                nt += 1
            dJ = 0.0
            dr = 0.0
            if nt == 1 and j > 0:  # the kink alone: its powers of h once per stepper (the same numbers)
                if fs[S_HP] == 0.0:
                    p = terms[0, 1]
                    fs[S_HP], fs[S_HQ] = h ** p, h ** (p - 1)
                dJ += terms[0, 0] * fs[S_HP]
                dr += terms[0, 0] * terms[0, 1] * fs[S_HQ]
            else:
                for i in range(nt):
                    dJ += terms[i, 0] * h ** terms[i, 1]
                for i in range(nt):
                    dr += terms[i, 0] * terms[i, 1] * h ** (terms[i, 1] - 1)
            J1, r1 = J1 - dJ, r1 - dr
            if j == 0 and e_old:
                r0 = 0.0
        kink_only = nt == 1 and j > 0 and not fs[S_C]
        if fs[S_C]:
            terms[nt, 0], terms[nt, 1], terms[nt, 2] = fs[S_C], alpha - 1, start
            nt += 1
        if kink_only:  # set_interval for the one term (C, 1 + alpha, 0) without its four powers, bit for bit
            _set_kink_interval(iv, h, e_old, e, slope, slope, J0, J1, r0, r1, graze, terms[0, 0], terms[0, 1],
                               fs[S_HP], fs[S_HQ])
        else:
            set_interval(iv, terms, nt, h, e_old, e, slope, slope, J0, J1, r0, r1, graze)
        mode = ist[I_MODE]
        if j == 0:  # the state at t0+ (an impulse's kick first)
            x = k_h * e_old
            lo, hi = (x, 0.0) if x < 0.0 else (0.0, x)
            if fs[S_IMPULSE] and alpha == 1:
                u = _pymin(_pymax(u + w * fs[S_IMPULSE], lo), hi)
            elif fs[S_C]:
                near, far = (hi, lo) if fs[S_IMPULSE] * e_old > 0 else (lo, hi)
                u = near
                if initial_mode(e_old, slope, near, iv[I_R0], k_h, paper, tol_e, tol_u, tol_r) == INTEGRATOR:
                    u = far
            mode = initial_mode(e_old, slope, u, iv[I_R0], k_h, paper, tol_e, tol_u, tol_r)
            ev_t[n], ev_m[n] = 0.0, mode
            n += 1
        mode, u, fb, n = advance(mode, u, iv, terms, nt, k_h, paper, tol_e, tol_u, tol_r, start, ev_t, ev_m, n)
        ist[I_MODE] = mode
        ist[I_NEV] = n
        ist[I_FALLBACKS] += fb
        fs[S_SLOPE] = slope
        if iv[I_STATUS]:
            ist[I_STAT] = int(iv[I_STATUS])
            return math.nan
    ist[I_J] = j + 1
    fs[S_EPREV], fs[S_JPREV] = e_old, fs[S_J]
    fs[S_E], fs[S_J], fs[S_R] = e, J, r
    fs[S_U] = u
    if not math.isfinite(u):
        ist[I_STAT] = NON_FINITE
        return math.nan
    return u
