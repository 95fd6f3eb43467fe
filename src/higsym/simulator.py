"""Route 3 of docs/conventions.md: a time-domain simulator of eq. ``eq.FrHIGSSS`` and its steady-state FFT.

The simulator starts from the input samples and the region definitions only; it never
calls the closed forms or gamma. The model (docs/conventions.md, "The model"):

* integrator mode ``F_1``: ``du/dt = omega_h*D^{1-alpha}(e)``;
* upper gain mode ``F_2``: ``u = k_h*e``; lower gain mode ``F_3``: ``u = 0``;
* the mode is decided by the regions exactly as printed (:func:`region`), including the
  second condition of ``F_2``, every condition of ``F_3`` and the ``e = 0`` cases.

It is event driven: within a mode the output is known in closed form from the input's
interpolant (``u = u_s + omega_h*(J(t) - J(t_s))`` with ``J`` an antiderivative of
``D^{1-alpha}(e)``), and each mode ends where the region condition that keeps it stops
holding, located by Brent's method on the continuous interpolant (not at the next
sample). Zero crossings of ``e`` are events too, where the ``e = 0`` conditions decide.

Two ways to obtain ``D^{1-alpha}(e)`` (``method``):

* ``"periodic"``: the samples are one period of a periodic input (lower terminal minus
  infinity), via :class:`higsym.fractional.PeriodicSignal`: exact for band-limited input;
* ``"causal"``: the input is at rest before ``t[0]``; Grünwald-Letnikov with FFT memory,
  linear interpolation between samples (first order in the step).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable

import numpy as np
from scipy.optimize import brentq

from .fractional import PeriodicSignal, check_samples, grunwald_letnikov

INTEGRATOR, UPPER_GAIN, LOWER_GAIN = 1, 2, 3


@dataclass
class Simulation:
    """Result of :func:`simulate`: arrays ``t``, ``e``, ``u``, ``mode`` (1, 2, 3) and the events."""

    t: np.ndarray
    e: np.ndarray
    u: np.ndarray
    mode: np.ndarray
    events: list = field(default_factory=list)  # (time, new mode)


def _sign(x: float, tol: float) -> int:
    """The sign of ``x``, with ``|x| <= tol`` counted as zero."""
    return 0 if abs(x) <= tol else (1 if x > 0 else -1)


def region(e: float, edot: float, u: float, D: float, omega_h: float, k_h: float,
           tol_e: float = 0.0, tol_D: float = 0.0, tol_edot: float = 0.0) -> int:
    """The region of ``(e, de/dt, u)`` with ``D = D^{1-alpha}(e)``: 2 (``F_2``), 3 (``F_3``) or 1 (``F_1``).

    Literal transcription of eq. ``eq:zeroset2`` and the equation after it. Every
    comparison is made on signs of factors, each taken as zero within its tolerance, so
    that round-off in a sampled signal cannot flip an ``e = 0`` or ``D = 0`` case:
    ``omega_h*D*e > k_h*edot*e`` is ``sign(e)*sign(omega_h*D - k_h*edot) > 0``, and so on.
    """
    se = _sign(e, tol_e)
    sD = _sign(D, tol_D)
    sed = _sign(edot, tol_edot)
    s_rate = _sign(omega_h * D - k_h * edot, omega_h * tol_D + k_h * tol_edot)
    tol_u = k_h * tol_e
    on_upper = abs(u - k_h * e) <= tol_u
    on_lower = abs(u) <= tol_u
    if not (e * u >= u * u / k_h - 1e-12 * (abs(e * u) + u * u / k_h) - tol_u * tol_u / k_h):
        raise ValueError(f"state outside the sector F: e={e!r}, u={u!r}")
    if on_upper and (se * s_rate > 0 or sD * se < 0 or (se == 0 and sed * s_rate > 0)):
        return UPPER_GAIN
    if on_lower and (sD * se < 0 or (se == 0 and (sD * sed < 0 or (sed == 0 and sD != 0)))):
        return LOWER_GAIN
    return INTEGRATOR


class _Input:
    """The input and ``D^{1-alpha}(e)`` on the grid and between samples."""

    def __init__(self, t, e, q: float, method: str, edot=None, period_samples: int | None = None):
        self.t = t
        self.q = q
        if method == "periodic":
            n = period_samples or t.size
            sig = PeriodicSignal(t[:n], e[:n])
            self.value = lambda s: sig.evaluate(s, 0.0)
            self.deriv = lambda s: sig.evaluate(s, 1.0)
            self.D = lambda s: sig.evaluate(s, q)
            self.J = lambda s: sig.integral_of_derivative(s, q)
            self.e = sig.evaluate(t, 0.0)
            self.edot, self.Dg, self.Jg = self.deriv(t), self.D(t), self.J(t)
        elif method == "causal":
            h = t[1] - t[0]
            self.e = e
            self.edot = np.gradient(e, h, edge_order=2) if edot is None else np.asarray(edot, float)
            self.Dg = grunwald_letnikov(e, h, q)
            # J: exact integral of the piecewise-linear interpolant of D
            self.Jg = np.concatenate([[0.0], np.cumsum((self.Dg[1:] + self.Dg[:-1]) * h / 2)])
            self.value = lambda s: np.interp(s, t, self.e)
            self.deriv = lambda s: np.interp(s, t, self.edot)
            self.D = lambda s: np.interp(s, t, self.Dg)

            def J(s):
                s = np.asarray(s, dtype=float)
                i = np.clip(np.searchsorted(t, s, side="right") - 1, 0, t.size - 2)
                x = s - t[i]
                slope = (self.Dg[i + 1] - self.Dg[i]) / h
                return self.Jg[i] + self.Dg[i] * x + slope * x * x / 2

            self.J = J
        else:
            raise ValueError(f"method must be 'periodic' or 'causal'; got {method!r}")


def simulate(model, t, e, method: str = "periodic", u0: float = 0.0, periods: int = 1,
             edot=None) -> Simulation:
    """Simulate the fractional-order HIGS ``model`` for the input ``e`` on the grid ``t``.

    Parameters
    ----------
    model : FractionalHIGS
    t : array_like
        Uniform, strictly increasing time grid. With ``method="periodic"`` it covers one
        period (the period is ``len(t)*dt``).
    e : array_like or callable
        Input samples on ``t``, or a callable ``e(t)``.
    method : {"periodic", "causal"}
        How ``D^{1-alpha}(e)`` is obtained (module docstring).
    u0 : float
        Output at ``t[0]``; must lie in the sector.
    periods : int
        With ``method="periodic"``: simulate this many periods.
    edot : array_like, optional
        ``de/dt`` on ``t`` for ``method="causal"`` (default: second-order differences).

    Returns
    -------
    Simulation
    """
    alpha, omega_h, k_h = model.float_params
    t = np.asarray(t, dtype=float)
    if callable(e):
        e = np.asarray(e(t), dtype=float)
    t, e, h = check_samples(t, e)
    if not (isinstance(periods, (int, np.integer)) and periods >= 1):
        raise ValueError(f"periods must be a positive integer; got {periods!r}")
    n_period = t.size
    if method == "periodic" and periods > 1:
        t = t[0] + h * np.arange(n_period * periods)
        e = np.tile(e, periods)
    sig = _Input(t, e, 1.0 - alpha, method, edot=edot, period_samples=n_period)
    return _run(sig, omega_h, k_h, float(u0))


def _run(sig: _Input, omega_h: float, k_h: float, u0: float) -> Simulation:
    t = sig.t
    scale = max(np.max(np.abs(sig.e)), 1e-300)
    tol_e = 1e-12 * scale
    tol_u = k_h * tol_e
    tol_D = 1e-12 * max(np.max(np.abs(sig.Dg)), 1e-300)
    tol_edot = 1e-12 * max(np.max(np.abs(sig.edot)), 1e-300)
    out_u = np.empty_like(t)
    out_mode = np.empty(t.size, dtype=np.int8)
    events: list = []

    def state_at(s: float, mode: int, ts: float, us: float, Js: float) -> float:
        if mode == UPPER_GAIN:
            return k_h * float(sig.value(s))
        if mode == LOWER_GAIN:
            return 0.0
        return us + omega_h * (float(sig.J(s)) - Js)

    def decide(s: float, u: float, at_zero: bool) -> int:
        e_s = 0.0 if at_zero else float(sig.value(s))
        return region(e_s, float(sig.deriv(s)), u, float(sig.D(s)), omega_h, k_h,
                      tol_e=tol_e, tol_D=tol_D, tol_edot=tol_edot)

    ts, us = float(t[0]), u0
    if not (sig.e[0] * u0 >= u0 * u0 / k_h - tol_u * tol_u):
        raise ValueError(f"u0 must lie in the sector 0 <= u0/e(t0) <= k_h; got u0={u0!r}, e(t0)={sig.e[0]!r}")
    at_crossing = abs(sig.e[0]) <= tol_e
    mode = decide(ts, us, at_crossing)
    events.append((ts, mode))
    i = 0  # first grid index at or after ts
    while True:
        Js = float(sig.J(ts))
        j = np.arange(i, t.size)
        tj = t[j]
        e_j, ed_j, D_j = sig.e[j], sig.edot[j], sig.Dg[j]
        if mode == INTEGRATOR:
            u_j = us + omega_h * (sig.Jg[j] - Js)
            guard = e_j * u_j - u_j * u_j / k_h  # the sector F
            bad = guard < -tol_u * scale
        else:
            s = np.sign(e_j)
            if mode == UPPER_GAIN:
                guard = np.maximum(s * (omega_h * D_j - k_h * ed_j), -s * D_j)
            else:
                guard = -s * D_j
            bad = guard <= 0
        # zero crossings of e (strict sign changes after ts) are events in every mode
        sgn = np.sign(e_j)
        cross = j[np.flatnonzero((sgn[1:] * sgn[:-1] < 0) | ((sgn[1:] == 0) & (sgn[:-1] != 0)))] + 1
        cross = cross[t[cross - 1] > ts] if at_crossing else cross  # the crossing just handled
        zc = int(cross[0]) if cross.size else None
        # the first violating sample strictly after ts (not the entry point itself)
        start = 1 if tj[0] <= ts else 0
        viol = np.flatnonzero(bad[start:] & (np.abs(e_j[start:]) > tol_e))
        vi = j[viol[0] + start] if viol.size else None
        if vi is None and zc is None:
            break
        g = _guard_fn(mode, sig, omega_h, k_h, ts, us, Js)
        crossing = False
        if zc is not None and (vi is None or zc <= vi):  # a zero crossing of e comes first
            t_z = _root(lambda s: float(sig.value(s)), t[zc - 1], t[zc]) if sig.e[zc] != 0 else t[zc]
            if abs(state_at(t_z, mode, ts, us, Js)) <= 1e-9 * scale * max(k_h, 1.0):
                t_ev, crossing = t_z, True
            elif mode == INTEGRATOR:  # the integrator left the sector between a sample and the crossing
                t_ev = _exit_time(g, max(t[zc - 1], ts), t_z)
            else:  # pragma: no cover - gain modes pass zero crossings with u = 0 by construction
                raise ArithmeticError(f"output not zero at a zero crossing of e (t={t_z!r})")
        else:  # the region condition of this mode stops holding
            t_ev = _exit_time(g, max(t[vi - 1], ts) if vi > i else ts, t[vi])
        if crossing:
            u_ev = 0.0
            new_mode = decide(t_ev, u_ev, True)
        else:
            u_ev = state_at(t_ev, mode, ts, us, Js)
            if mode == INTEGRATOR:  # on the sector boundary: snap to the bound that was hit
                e_ev = float(sig.value(t_ev))
                u_ev = k_h * e_ev if abs(u_ev - k_h * e_ev) < abs(u_ev) else 0.0
            new_mode = decide(t_ev, u_ev, False)
            if new_mode == mode:  # grazing: leave a gain mode whose condition failed
                new_mode = INTEGRATOR if mode != INTEGRATOR else mode
        end = np.searchsorted(t, t_ev, side="left")  # samples in [ts, t_ev) belong to this mode
        _fill(out_u, out_mode, t, i, end, mode, sig, ts, us, Js, omega_h, k_h)
        events.append((t_ev, new_mode))
        ts, us, mode, i = t_ev, u_ev, new_mode, end
        at_crossing = crossing
        if len(events) > 10 * t.size:  # pragma: no cover - defensive
            raise ArithmeticError("too many mode switches")
    _fill(out_u, out_mode, t, i, t.size, mode, sig, ts, us, float(sig.J(ts)), omega_h, k_h)
    return Simulation(t=t, e=sig.e, u=out_u, mode=out_mode, events=events)


def _root(f: Callable, a: float, b: float) -> float:
    """Brent's method to (nearly) full float64 resolution of the bracket."""
    return brentq(f, a, b, xtol=4e-16 * max(abs(a), abs(b), b - a), rtol=1e-15)


def _exit_time(g: Callable, lo: float, hi: float) -> float:
    """Where the guard ``g`` (``> 0`` while the mode holds) turns non-positive in ``(lo, hi]``.

    ``g`` may vanish at ``lo`` itself (a mode entered on a boundary, or at ``e = 0``): the
    bracket then starts just after ``lo``.
    """
    if g(hi) > 0:
        return hi
    a = lo
    for frac in (0.0, 1e-9, 1e-6, 1e-3):
        a = lo + frac * (hi - lo)
        if g(a) > 0:
            return _root(g, a, hi)
    return lo  # the condition fails at once


def _guard_fn(mode: int, sig: _Input, omega_h: float, k_h: float, ts: float, us: float, Js: float) -> Callable:
    """The continuous guard of ``mode``: positive while the mode's region condition holds."""
    if mode == INTEGRATOR:
        def g(s):
            u = us + omega_h * (float(sig.J(s)) - Js)
            e = float(sig.value(s))
            return e * u - u * u / k_h
    elif mode == UPPER_GAIN:
        def g(s):
            e, ed, D = float(sig.value(s)), float(sig.deriv(s)), float(sig.D(s))
            sg = np.sign(e)
            return max(sg * (omega_h * D - k_h * ed), -sg * D)
    else:
        def g(s):
            return -np.sign(float(sig.value(s))) * float(sig.D(s))
    return g


def _fill(u, modes, t, i0, i1, mode, sig, ts, us, Js, omega_h, k_h) -> None:
    if i1 <= i0:
        return
    sl = slice(i0, i1)
    modes[sl] = mode
    if mode == UPPER_GAIN:
        u[sl] = k_h * sig.e[sl]
    elif mode == LOWER_GAIN:
        u[sl] = 0.0
    else:
        u[sl] = us + omega_h * (sig.Jg[sl] - Js)


@dataclass
class SimulatedHarmonics:
    """``N_n`` for ``n = 1..n_max`` (index ``n - 1``) from the simulator, and its checks."""

    n: np.ndarray
    N: np.ndarray
    steady_state_change: float  # max |u(last period) - u(previous period)| / max |u|
    simulation: Simulation


def simulated_harmonics(model, omega: float, n_max: int, e_hat: float = 1.0, samples: int = 2**18,
                        periods: int = 2) -> SimulatedHarmonics:
    """HOSIDF ``N_n = (b_n + 1j*a_n)/e_hat`` from the simulator's periodic steady state (route 3).

    The input ``e_hat*sin(omega*t)`` is simulated from ``u = 0`` at ``t = 0`` for
    ``periods`` periods with the periodic (lower terminal minus infinity) fractional
    derivative; the steady state is checked by comparing the last two periods, and the FFT
    of the last period gives ``a_n, b_n`` in the convention of docs/conventions.md.
    """
    from . import _params

    w = float(_params.check_positive("omega", omega))
    eh = float(_params.check_positive("e_hat", e_hat))
    if not (isinstance(n_max, (int, np.integer)) and not isinstance(n_max, bool) and 1 <= n_max < samples // 2):
        raise ValueError(f"n_max must be an integer in [1, samples/2); got {n_max!r}")
    if periods < 2:
        raise ValueError(f"periods must be at least 2 (the steady-state check compares two); got {periods!r}")
    T = 2 * np.pi / w
    t = np.arange(samples) * (T / samples)
    sim = simulate(model, t, eh * np.sin(w * t), method="periodic", periods=periods)
    last = sim.u[-samples:]
    prev = sim.u[-2 * samples:-samples]
    change = float(np.max(np.abs(last - prev)) / max(np.max(np.abs(last)), 1e-300))
    X = np.fft.rfft(last)
    n = np.arange(1, n_max + 1)
    N = 2j * X[n] / (samples * eh)
    return SimulatedHarmonics(n=n, N=N, steady_state_change=change, simulation=sim)


__all__ = ["Simulation", "region", "simulate", "SimulatedHarmonics", "simulated_harmonics",
           "INTEGRATOR", "UPPER_GAIN", "LOWER_GAIN"]
