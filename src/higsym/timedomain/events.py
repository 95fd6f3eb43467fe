"""The element's dynamics over one sampling interval: the one copy of the model's mode logic.

Every time-domain form of the fractional-order HIGS (the event-driven simulator of known
inputs, :mod:`higsym.timedomain.simulator`, and the streaming stepper of loops,
:mod:`higsym.timedomain.stepper`) advances its state with :func:`advance`, so both run one
model. The modes of eq. ``eq.FrHIGSSS``:

* ``INTEGRATOR`` (``F_1``): ``du/dt = r``, ``r = omega_h*D^{1-alpha}(e)``;
* ``UPPER_GAIN`` (``F_2``): ``u = k_h*e``; ``LOWER_GAIN`` (``F_3``): ``u = 0``.

Between two samples the input is a cubic Hermite interpolant ``E`` of ``(e, de/dt)`` and the
integrator's drive ``J`` (``dJ/dt = r``) a cubic Hermite interpolant of ``(J, r)`` plus
closed-form terms for what a cubic cannot follow (:class:`Interval`); ``de/dt`` and ``r``
inside the interval are their derivatives, so that the condition that decides whether the
output leaves a face is exactly the derivative of the distance to that face. The work per
interval is bounded, so no input can make the engine hang.

Two variants (``variant``), which differ only in when the output leaves the upper face:

* ``"paper"``: the regions as printed (eq. ``eq:zeroset2`` and the one after it). On
  ``u = k_h*e`` the element stays while ``omega_h*D*e > k_h*de/dt*e`` **or** ``D*e < 0``
  (the second condition of ``F_2``); on ``u = 0`` while ``D*e < 0``; at ``e = 0`` the
  conditions on ``de/dt`` decide.
* ``"projection"``: the projection-based integrator of the HIGS literature, ``du/dt`` the
  integrator rate projected onto the sector's tangent cone. It stays on ``u = k_h*e`` only
  while ``omega_h*D*e > k_h*de/dt*e``; elsewhere it equals ``"paper"``. The two differ only
  while the output sits on the upper face with the integrator rate pointing into the sector
  and against ``e`` (``D*e < 0``): the paper's model keeps ``u = k_h*e`` there (the gain
  regime of a sine, a PD's impulse), the projection lets the integrator take over. For a
  sine in the switching regime they give the same trajectory.

How each case is resolved (all within one interval, with a bounded number of sub-events):

* a mode ends where its condition fails, located by Brent's method on the interpolants;
* a zero crossing of ``e`` inside the interval is an event: the output is 0 there, and the
  ``e = 0`` conditions (the sign of ``r`` against ``[0, k_h*de/dt]``) pick the next mode;
* grazing and sliding: after leaving a face, the integrator must move farther than
  ``tol_u`` (and, for an input linear between samples, than its interpolation error,
  ``graze_tolerance``) into the sector before the departure counts; otherwise the output
  slides along the face for the rest of the interval, so a touch of the condition's zero
  never toggles the mode (the Zeno-like chattering of a literal implementation);
* after :data:`MAX_SUB_EVENTS` events in one interval the rest of it is taken by the
  catch-up rule (the update projected onto the sector at the interval's end); the count of
  such intervals is reported (``fallbacks``);
* the output is clipped to the sector at every sample, so it never leaves it by round-off.
"""

from __future__ import annotations

import functools
import math

from .._params import VARIANTS

INTEGRATOR, UPPER_GAIN, LOWER_GAIN = 1, 2, 3
#: events handled exactly within one sampling interval before the catch-up rule takes over
MAX_SUB_EVENTS = 8
_GRAZE_SAMPLES = (0.125, 0.25, 0.375, 0.5, 0.625, 0.75, 0.875, 1.0)


def _sign(x: float, tol: float) -> int:
    return 0 if abs(x) <= tol else (1 if x > 0 else -1)


def _upper_stay(s: float, r: float, edot: float, k_h: float, paper: bool) -> float:
    """Positive while the output stays on ``u = k_h*e`` (lobe sign ``s``): eq. ``eq:zeroset2``."""
    g = s * (r - k_h * edot)
    return max(g, _opposing(s, r)) if paper else g


def _opposing(s: float, r: float) -> float:
    """Positive while ``D^{1-alpha}(e)*e < 0`` (lobe sign ``s``, ``r = omega_h*D^{1-alpha}(e)``).

    The condition that keeps the output on ``u = 0`` (``F_3``), and the second condition of ``F_2``.
    """
    return -s * r


def _decide_at_zero(s: int, r: float, edot: float, k_h: float, tol_r: float) -> int:
    """The mode at ``e = 0`` (``u = 0`` there); ``s`` is the sign ``e`` takes next (0: stays 0).

    ``F_2`` if ``omega_h*D*de/dt > k_h*(de/dt)**2``, ``F_3`` if ``D*de/dt < 0`` or
    (``de/dt = 0`` and ``D != 0``), else ``F_1``: the rate ``r`` against ``[0, k_h*|de/dt|]``.
    Both variants agree here (the sector is a point).
    """
    if s == 0:
        return LOWER_GAIN if abs(r) > tol_r else INTEGRATOR
    x = s * r
    if x > s * k_h * edot and abs(x - s * k_h * edot) > tol_r:
        return UPPER_GAIN
    if x < -tol_r:
        return LOWER_GAIN
    return INTEGRATOR


def decide_initial_mode(e: float, edot: float, u: float, r: float, k_h: float, paper: bool,
                 tol_e: float, tol_u: float, tol_r: float) -> int:
    """The mode of the state ``(e, de/dt, u)`` with integrator rate ``r`` (``u`` in the sector)."""
    s = _sign(e, tol_e)
    if s == 0:
        return _decide_at_zero(_sign(edot, tol_r), r, edot, k_h, tol_r)
    if abs(u - k_h * e) <= tol_u and _upper_stay(s, r, edot, k_h, paper) > 0:
        return UPPER_GAIN
    if abs(u) <= tol_u and _opposing(s, r) > 0:
        return LOWER_GAIN
    return INTEGRATOR


def initial_output(alpha: float, omega_h: float, k_h: float, e0: float, u0, tol_u: float) -> float:
    """The output at the first sample: ``u0`` (``None``: at rest, 0), checked against the sector.

    For ``alpha = 0`` the integrator mode is algebraic (``x_h = omega_h*e``, eq. ``eq.FrHIGSSS``),
    so the output there is ``omega_h*e(t0)`` projected onto the sector; ``u0`` may be omitted
    or must equal it.
    """
    lo, hi = sorted((0.0, k_h * e0))
    if alpha == 0:
        own = min(max(omega_h * e0, lo), hi)
        if u0 is not None and abs(float(u0) - own) > tol_u:
            raise ValueError(f"u0 must be omitted or equal {own:.6g} for alpha = 0 (its integrator mode is the gain "
                             f"omega_h*e, projected onto the sector); got u0={float(u0):.6g}")
        return own
    u0 = 0.0 if u0 is None else float(u0)
    if not (lo - tol_u <= u0 <= hi + tol_u):
        raise ValueError(f"u0 must lie in the sector between 0 and k_h*e(t0) = {k_h * e0:.6g}; got u0={u0:.6g}")
    return min(max(u0, lo), hi)


class Interval:
    """The input and the integrator's drive on one interval ``[0, h]``.

    ``e`` is the cubic Hermite interpolant of ``(e, de/dt)`` at the ends. The drive ``J`` is a
    cubic Hermite interpolant of ``(J, r)`` plus ``terms``: each ``(C, p, offset)`` adds
    ``C*(offset + tau)**p`` to ``J`` (and its derivative to ``r``) in closed form, for what a
    cubic cannot follow: the ``tau**(1 + alpha)`` kink that a piecewise-linear input puts into
    ``I^alpha e`` at a sample, the ``tau**alpha`` of a step at ``t0``, the ``t**(alpha - 1)`` of
    an impulse. ``J0, J1, r0, r1`` are given without the terms; the attributes hold the totals.
    A term singular at ``tau = 0`` is read at ``floor = 1e-9*h`` there.

    Examples
    --------
    >>> iv = Interval(h=1.0, e0=1.0, e1=1.0, d0=0.0, d1=0.0, J0=0.0, J1=2.0, r0=2.0, r1=2.0)
    >>> iv.h
    1.0
    """

    __slots__ = ("h", "e0", "e1", "d0", "d1", "J0", "J1", "r0", "r1", "graze", "terms", "sJ0", "sJ1", "sr0",
                 "sr1", "floor")

    def __init__(self, h, e0, e1, d0, d1, J0, J1, r0, r1, graze=0.0, terms=()):
        self.h, self.e0, self.e1, self.d0, self.d1 = h, e0, e1, d0, d1
        self.graze = graze  # departures from a face smaller than this are slides (see graze_tolerance)
        if not math.isfinite(r0):  # a rate unbounded at t0 that no term carries: the secant
            r0 = (J1 - J0) / h
        self.sJ0, self.sJ1, self.sr0, self.sr1 = J0, J1, r0, r1
        self.terms = terms
        self.floor = 1e-9 * h
        if terms:
            J0, J1 = J0 + self._term(0.0), J1 + self._term(h)
            r0, r1 = r0 + self._rate(0.0), r1 + self._rate(h)
        self.J0, self.J1, self.r0, self.r1 = J0, J1, r0, r1

    def _at(self, off, q, tau):
        """``offset + tau``, kept off 0 where the power ``q`` is negative (a singular term)."""
        return off + (tau if (off or q >= 0) else max(tau, self.floor))

    def _term(self, tau):
        return sum(C * self._at(off, p, tau) ** p for C, p, off in self.terms)

    def _rate(self, tau):
        return sum(C * p * self._at(off, p - 1, tau) ** (p - 1) for C, p, off in self.terms)

    def _value(self, p0, p1, m0, m1, tau):
        x = tau / self.h
        x2 = x * x
        x3 = x2 * x
        return ((2 * x3 - 3 * x2 + 1) * p0 + (x3 - 2 * x2 + x) * self.h * m0
                + (3 * x2 - 2 * x3) * p1 + (x3 - x2) * self.h * m1)

    def _slope(self, p0, p1, m0, m1, tau):
        x = tau / self.h
        x2 = x * x
        return 6 * (x2 - x) * (p0 - p1) / self.h + (3 * x2 - 4 * x + 1) * m0 + (3 * x2 - 2 * x) * m1

    def E(self, tau):
        return self._value(self.e0, self.e1, self.d0, self.d1, tau)

    def Ed(self, tau):
        return self._slope(self.e0, self.e1, self.d0, self.d1, tau)

    def J(self, tau):
        v = self._value(self.sJ0, self.sJ1, self.sr0, self.sr1, tau)
        return v + self._term(tau) if self.terms else v

    def R(self, tau):
        v = self._slope(self.sJ0, self.sJ1, self.sr0, self.sr1, tau)
        return v + self._rate(tau) if self.terms else v


def causal_terms(alpha: float, omega_h: float, kink: float, step: float = 0.0) -> tuple:
    """The closed-form terms of an interval of a piecewise-linear input (``0 < alpha < 1``).

    ``kink``: the change of slope at the interval's start (the slope itself on the first
    interval, the input being at rest before it): ``omega_h*kink*tau**(1+alpha)/Gamma(2+alpha)``.
    ``step``: ``e(t0)`` on the first interval: ``omega_h*step*tau**alpha/Gamma(1+alpha)``.
    """
    terms = ((kink_coefficient(alpha, omega_h, kink), 1 + alpha, 0.0),) if kink else ()
    if step:
        terms += ((step_coefficient(alpha, omega_h, step), alpha, 0.0),)
    return terms


def kink_coefficient(alpha: float, omega_h: float, kink):
    """``C`` of the term ``C*tau**(1+alpha)`` that a change of slope ``kink`` puts into ``J`` (floats or arrays)."""
    return omega_h * kink * gamma_factors(alpha)[1]


def step_coefficient(alpha: float, omega_h: float, step):
    """``C`` of the term ``C*tau**alpha`` that a step ``e(t0)`` from rest puts into ``J``."""
    return omega_h * step * gamma_factors(alpha)[0]


@functools.lru_cache(maxsize=64)
def gamma_factors(alpha: float) -> tuple[float, float]:
    return 1 / math.gamma(1 + alpha), 1 / math.gamma(2 + alpha)


def terms_at_end(terms: tuple, h: float) -> tuple[float, float]:
    """``(J, r)`` of ``terms`` at ``tau = h`` (what a memory's totals include of them)."""
    return (sum(C * h**p for C, p, _ in terms), sum(C * p * h ** (p - 1) for C, p, _ in terms))


def graze_tolerance(k_h: float, e_prev: float, e0: float, e1: float, J_prev: float, J0: float, J1: float) -> float:
    """Departures from a face below this are slides, for an input linear between samples.

    The kinks of a piecewise-linear input make the integrator leave a face it would slide
    along for the smooth signal, by up to the interpolation error ``h**2*max|e''|/8``
    (likewise for ``J``): a departure that small is not told apart from that error. Estimated
    from the second differences at the interval's start, with a safety factor 2.
    """
    return (k_h * abs(e1 - 2 * e0 + e_prev) + abs(J1 - 2 * J0 + J_prev)) / 4


def _root(f, a: float, b: float) -> float:
    from scipy.optimize import brentq  # third-party, on first use: importing scipy.optimize costs a second

    return brentq(f, a, b, xtol=4e-16 * max(abs(a), abs(b), b - a) + 1e-300, rtol=1e-15)


def _first_negative(f, a: float, b: float, tol: float):
    """Where ``f`` (``f(b) < -tol``) first turns negative after rising above ``tol`` in ``(a, b]``.

    ``None`` if ``f`` never exceeds ``tol`` on ``(a, b)``: the departure from the face at ``a``
    is a graze, and the output slides along it.
    """
    if f(a) > tol:
        return _root(f, a, b)
    best, where = -math.inf, None
    for frac in _GRAZE_SAMPLES[:-1]:
        tau = a + frac * (b - a)
        v = f(tau)
        if v > best:
            best, where = v, tau
    if best <= tol:
        return None
    return _root(f, where, b)


def advance(mode: int, u: float, iv: Interval, k_h: float, paper: bool,
            tol_e: float, tol_u: float, tol_r: float, t0: float, events: list) -> tuple[int, float, bool]:
    """Advance the state ``(mode, u)`` across the interval ``iv`` that starts at time ``t0``.

    Returns ``(mode, u, fallback)`` at the interval's end; mode changes are appended to
    ``events`` as ``(time, new mode)``. ``fallback`` is ``True`` when the interval needed more
    than :data:`MAX_SUB_EVENTS` events and its end was taken by the catch-up rule.

    Examples
    --------
    >>> iv = Interval(1.0, 1.0, 1.0, 0.0, 0.0, 0.0, 2.0, 2.0, 2.0)   # e = 1, the integrator drive 2*tau
    >>> events = []
    >>> advance(INTEGRATOR, 0.0, iv, 1.0, True, 1e-12, 1e-11, 1e-12, 0.0, events)   # k_h = 1
    (2, 1.0, False)
    >>> events                             # u reached k_h*e at tau = 0.5: the gain mode F_2
    [(0.5, 2)]
    """
    e1 = iv.e1
    s1 = _sign(e1, tol_e)
    s0 = _sign(iv.e0, tol_e)
    # the quiet interval: no zero crossing and the mode's condition holds at both ends
    if s0 == s1 != 0:
        if mode == INTEGRATOR:
            w = u + iv.J1 - iv.J0
            if s1 * w > tol_u and s1 * (k_h * e1 - w) > tol_u:
                return mode, w, False
        elif mode == UPPER_GAIN:
            if _upper_stay(s1, iv.r1, iv.d1, k_h, paper) > 0 and _upper_stay(s1, iv.r0, iv.d0, k_h, paper) > 0:
                return mode, k_h * e1, False
        elif _opposing(s1, iv.r1) > 0 and _opposing(s1, iv.r0) > 0:
            return mode, 0.0, False
    return _advance_with_events(mode, u, iv, k_h, paper, tol_e, tol_u, tol_r, t0, events)


def _advance_with_events(mode, u, iv, k_h, paper, tol_e, tol_u, tol_r, t0, events):
    h = iv.h
    a = 0.0
    s1 = _sign(iv.e1, tol_e)
    zero_done_at = 0.0 if _sign(iv.e0, tol_e) == 0 else None  # decided by the previous interval

    def switch(tau, new):
        nonlocal mode
        if new == mode:
            return
        when = t0 + tau
        if events and events[-1][0] == when:  # a zero-length stay: the entry at this instant is void
            events.pop()
            if not events or events[-1][1] != new:
                events.append((when, new))
        else:
            events.append((when, new))
        mode = new

    for _ in range(MAX_SUB_EVENTS):
        if a >= h:
            break
        sa = _sign(iv.E(a), tol_e)
        if sa == 0 and zero_done_at != a:  # at a zero of e the output is 0; the e = 0 conditions decide
            u = 0.0
            switch(a, _decide_at_zero(s1 if s1 else _sign(iv.Ed(a), tol_r), iv.R(a), iv.Ed(a), k_h, tol_r))
            zero_done_at = a
        # the end of this lobe: a zero crossing of e inside (a, h], or h
        b = _root(iv.E, a, h) if sa * s1 < 0 else h
        s = sa if sa else (s1 if s1 else _sign(iv.E((a + b) / 2), tol_e))
        if s == 0:  # e = 0 throughout: the sector is the point u = 0
            u = 0.0
            switch(a, _decide_at_zero(0, iv.R(b), iv.Ed(b), k_h, tol_r))
            a = zero_done_at = b
            continue
        if mode == INTEGRATOR:
            ua, Ja = u, iv.J(a)
            f_up = lambda tau: s * (k_h * iv.E(tau) - ua - iv.J(tau) + Ja)  # noqa: E731
            f_lo = lambda tau: s * (ua + iv.J(tau) - Ja)  # noqa: E731
            contacts = []
            for face, f in ((UPPER_GAIN, f_up), (LOWER_GAIN, f_lo)):
                if f(b) < -tol_u:
                    tau = _first_negative(f, a, b, max(tol_u, iv.graze))
                    contacts.append((a if tau is None else tau, tau is None, face))
            if not contacts:
                u, a = ua + iv.J(b) - Ja, b
                continue
            tau, graze, face = min(contacts)
            if graze:  # never left the face: slide along it to the end of the lobe
                switch(a, face)
                u = k_h * iv.E(b) if face == UPPER_GAIN else 0.0
                a = b
                continue
            u = k_h * iv.E(tau) if face == UPPER_GAIN else 0.0
            stays = (_upper_stay(s, iv.R(tau), iv.Ed(tau), k_h, paper) if face == UPPER_GAIN
                     else _opposing(s, iv.R(tau))) > 0
            if stays:
                switch(tau, face)
            a = tau
            continue
        if mode == UPPER_GAIN:
            g = lambda tau: _upper_stay(s, iv.R(tau), iv.Ed(tau), k_h, paper)  # noqa: E731
            on_face = lambda tau: k_h * iv.E(tau)  # noqa: E731
        else:
            g = lambda tau: _opposing(s, iv.R(tau))  # noqa: E731
            on_face = lambda tau: 0.0  # noqa: E731
        ga, gb = g(a), g(b)
        if ga > 0 and gb > 0:
            u, a = on_face(b), b
            continue
        tau = _root(g, a, b) if ga > 0 else a
        u = on_face(tau)
        switch(tau, INTEGRATOR)
        a = tau
    else:
        if a < h:
            return _catch_up(mode, u, iv, a, k_h, paper, tol_e, tol_u, tol_r, switch)
    return _finish(mode, u, iv, k_h, tol_e, tol_r, switch)


def _finish(mode, u, iv, k_h, tol_e, tol_r, switch, fallback=False):
    """Clip to the sector at the interval's end; at ``e = 0`` the ``e = 0`` conditions decide."""
    e1 = iv.e1
    if _sign(e1, tol_e) == 0:
        mode = _decide_at_zero(_sign(iv.d1, tol_r), iv.r1, iv.d1, k_h, tol_r)
        switch(iv.h, mode)
        return mode, 0.0, fallback
    lo, hi = (0.0, k_h * e1) if e1 > 0 else (k_h * e1, 0.0)
    if mode == UPPER_GAIN:
        u = k_h * e1
    elif mode == LOWER_GAIN:
        u = 0.0
    return mode, min(max(u, lo), hi), fallback


def _catch_up(mode, u, iv, a, k_h, paper, tol_e, tol_u, tol_r, switch):
    """The rest of an interval with too many events: the update projected onto the sector at its end."""
    e1 = iv.e1
    cand = u + iv.J1 - iv.J(a) if mode == INTEGRATOR else (k_h * e1 if mode == UPPER_GAIN else 0.0)
    lo, hi = (0.0, k_h * e1) if e1 > 0 else (k_h * e1, 0.0)
    u = min(max(cand, lo), hi)
    mode = decide_initial_mode(e1, iv.d1, u, iv.r1, k_h, paper, tol_e, tol_u, tol_r)
    switch(iv.h, mode)
    return _finish(mode, u, iv, k_h, tol_e, tol_r, switch, fallback=True)


def region(e: float, edot: float, u: float, D: float, omega_h: float, k_h: float,
           tol_e: float = 0.0, tol_D: float = 0.0, tol_edot: float = 0.0) -> int:
    """The region of ``(e, de/dt, u)`` with ``D = D^{1-alpha}(e)``: 2 (``F_2``), 3 (``F_3``) or 1 (``F_1``).

    Literal transcription of eq. ``eq:zeroset2`` and the equation after it (the paper
    variant), used by the tests to check :func:`advance` against the printed regions. Every
    comparison is made on signs of factors, each taken as zero within its tolerance:
    ``omega_h*D*e > k_h*edot*e`` is ``sign(e)*sign(omega_h*D - k_h*edot) > 0``, and so on.

    Examples
    --------
    >>> region(1.0, 1.0, 1.0, 2.0, 1.0, 1.0)   # on u = k_h*e, integrator faster than the gain
    2
    >>> region(1.0, 1.0, 0.5, 2.0, 1.0, 1.0)   # inside the sector
    1
    >>> region(1.0, 1.0, 0.0, -1.0, 1.0, 1.0)  # on u = 0, integrator rate pointing out
    3
    """
    se = _sign(e, tol_e)
    sD = _sign(D, tol_D)
    sed = _sign(edot, tol_edot)
    s_rate = _sign(omega_h * D - k_h * edot, omega_h * tol_D + k_h * tol_edot)
    tol_u = k_h * tol_e
    on_upper = abs(u - k_h * e) <= tol_u
    on_lower = abs(u) <= tol_u
    if not (e * u >= u * u / k_h - 1e-12 * (abs(e * u) + u * u / k_h) - tol_u * tol_u / k_h):
        raise ValueError(f"state outside the sector F: e={float(e)}, u={float(u)}")
    if on_upper and (se * s_rate > 0 or sD * se < 0 or (se == 0 and sed * s_rate > 0)):
        return UPPER_GAIN
    if on_lower and (sD * se < 0 or (se == 0 and (sD * sed < 0 or (sed == 0 and sD != 0)))):
        return LOWER_GAIN
    return INTEGRATOR


__all__ = ["INTEGRATOR", "UPPER_GAIN", "LOWER_GAIN", "VARIANTS", "MAX_SUB_EVENTS", "Interval", "advance", "region"]
