"""Periodic orbits followed in frequency: continuation, folds, pitchforks, period doublings, subharmonics.

Issue 26 (docs/orbits.md). The harmonic balance of :mod:`higsym.orbit` (``R(V) = C*(V - F) +
G*W(V) = 0`` over the solved harmonics ``V`` of the element's input) is taken as a function of the
unknowns *and* the drive's frequency ``omega``:

* :func:`continue_orbit`: pseudo-arclength continuation of an orbit in ``omega``. In the scaled
  unknowns ``z = (x/|V_1|, omega/omega_0)`` (``x``: real and imaginary parts of the solved
  harmonics), the predictor steps ``ds`` along the branch's unit tangent ``t`` (the null vector
  of ``[dR/dx, dR/domega]``), the corrector is Newton on the system augmented by the arclength
  condition ``t . (z - z_pred) = 0``; the step grows after a corrector of at most 2 iterations,
  shrinks after 5 or more and is halved on a failure. ``dR/dx`` is the element's exact Jacobian
  (:mod:`higsym.periodic`), ``dR/domega`` central differences of the residual in ``omega`` (the
  loop's parts and the element's map at ``omega*(1 +- 1e-6)``). The switching structure is
  whatever the element's map simulates at each point (``switches`` per period), so the branch is
  followed across its changes; a change of the count is an event located by bisection.
* Along the branch (``stability=...``) the multipliers of each orbit's period map
  (:meth:`~higsym.orbit.PeriodicOrbit.stability`) are computed; a real multiplier through ``+1``
  where ``d omega/ds`` changes sign is a **fold**, through ``+1`` with ``omega`` going on a
  **symmetry-breaking pitchfork** on a half-wave symmetric branch (a branch point otherwise),
  through ``-1`` a **period doubling**, a complex pair through the unit circle a torus
  (Neimark-Sacker) bifurcation. Each is located by the secant method on the test function (the
  tangent's ``omega`` component for a fold, the crossing multiplier minus ``+-1`` otherwise) to
  ``locate_tol`` relative in ``omega`` (:class:`Branch`, :class:`BranchEvent`).
* :func:`subharmonic_orbit`: the harmonic balance on the base frequency ``omega/k`` with the drive
  at harmonic ``k`` (every harmonic of ``omega/k`` solved for; for odd ``k`` the half-wave
  symmetric ones of the base period first): a steady state of period ``k*T``
  (:class:`SubharmonicOrbit`, harmonics on its own base frequency, docs/conventions.md).
* :func:`steady_states`: every orbit found at one frequency, period-``T`` and subharmonic, with its
  period, stability verdict and how it was found.
* :func:`check_on_orbit`: an orbit against the loop's own sampled recurrence with the memory
  compressed (:class:`~higsym.orbits.periodmap.InfinitePastPeriodMap`, the route of
  :meth:`~higsym.orbit.PeriodicOrbit.stability`) iterated for many periods from the orbit's state:
  the FFT of the last period against the orbit, Richardson-extrapolated in the step, and the
  deviation's ratio per period (the approach rate).

:class:`PolynomialElement` (``w = c_1 v + c_2 v^2 + c_3 v^3``, with an exact periodic map) makes the
forced oscillators where these bifurcations are known (Duffing's hardening resonance with its two
folds; the quadratic oscillator's period doubling near twice its natural frequency and the
subharmonic born there), on which the tests check this module.
"""

from __future__ import annotations

import math
import time
import warnings
from typing import Any

import numpy as np

from .. import _params
from .balance import Balance, BranchPoint, multiplier_counts, switch_count
from .branch import Branch, BranchEvent, ContinuationWarning
from .orbit import PeriodicOrbit, periodic_orbit
from .solver import OrbitError


class Continuation:
    """Predictor and corrector of :func:`continue_orbit` in the scaled unknowns ``(x/scale, omega/omega0)``."""

    def __init__(self, balance: Balance, omega0: float, V0: np.ndarray, tol: float, max_iterations: int):
        self.b, self.omega0, self.tol, self.max_iterations = balance, omega0, tol, max_iterations
        lh, _ = balance.at(omega0)
        self.nb = balance.block(omega0, V0)
        self.sel = lh.odd[:self.nb]
        self.rest = lh.odd[self.nb:]
        first = np.flatnonzero(lh.odd == 1)
        drive = np.flatnonzero(lh.odd == balance.k)
        self.scale = max(float(np.max(np.abs(V0[lh.odd]))), float(np.abs(lh.F[drive[0]])) if drive.size else 0.0,
                         float(abs(V0[lh.odd[first[0]]])) if first.size else 0.0, 1e-300)

    def pack(self, V: np.ndarray, omega: float) -> np.ndarray:
        Vb = V[self.sel]
        return np.concatenate([Vb.real / self.scale, Vb.imag / self.scale, [omega / self.omega0]])

    def unpack(self, z: np.ndarray, V_rest: np.ndarray) -> tuple[np.ndarray, float]:
        omega = float(z[-1]) * self.omega0
        x = z[:-1] * self.scale
        V = self.b.full(omega, x[:self.nb] + 1j * x[self.nb:])
        if self.rest.size:
            V[self.rest] = V_rest
        if not self.b.symmetric:
            V[0] = V[0].real
        return V, omega

    def system(self, z, V_rest):
        """``(V, omega, R over all solved, W, real block residual / scale, [dR/dz] over the block)``."""
        V, omega = self.unpack(z, V_rest)
        R, W = self.b.residual(V, omega)
        Rb = R[:self.nb] / self.scale
        Jx = self.b.jacobian(V, omega, self.nb)
        Jw = self.b.d_omega(V, omega, self.nb) * (self.omega0 / self.scale)
        return V, omega, R, W, np.concatenate([Rb.real, Rb.imag]), np.column_stack([Jx, Jw])

    def tangent(self, J: np.ndarray, previous: np.ndarray) -> np.ndarray:
        t = np.linalg.solve(np.vstack([J, previous]), np.concatenate([np.zeros(J.shape[0]), [1.0]]))
        return t / np.linalg.norm(t)

    def correct(self, z_pred: np.ndarray, direction: np.ndarray, V_rest: np.ndarray, fixed_omega: bool = False,
                origin: np.ndarray | None = None):
        """Newton on ``R = 0`` with ``direction . (z - z_pred) = 0`` (``fixed_omega``: ``omega`` held instead).
        ``(point, J)`` or ``(None, None)``; with ``origin`` (the point the predictor stepped from), a corrected
        point farther from the prediction than the step is refused (it belongs to another piece of branch)."""
        z = z_pred.copy()
        row = np.zeros(z.size)
        row[-1] = 1.0
        constraint = row if fixed_omega else direction
        last = math.inf
        for it in range(self.max_iterations + 1):
            V, omega, R, W, Rb, J = self.system(z, V_rest)
            res = float(np.max(np.abs(R))) / self.scale
            if not np.isfinite(res):
                return None, None
            if res <= self.tol:
                if origin is not None and np.linalg.norm(z - z_pred) > np.linalg.norm(z_pred - origin):
                    return None, None  # the corrector left for another piece of the branch (or another branch)
                return BranchPoint(omega, V, W, res, it), J
            if it >= 3 and res > 0.5 * last or res > 1e3 * last:
                return None, None
            last = res
            if self.rest.size:  # the harmonics the loop attenuates: substitution V_k = F_k - G_k*W_k
                V_rest = V[self.rest] - R[self.nb:]
            lhs = np.vstack([J, constraint])
            rhs = -np.concatenate([Rb, [constraint @ (z - z_pred)]])
            try:
                z = z + np.linalg.solve(lhs, rhs)
            except np.linalg.LinAlgError:
                return None, None
        return None, None


def orbit_at(balance: Balance, point: BranchPoint, tol: float) -> PeriodicOrbit:
    """The :class:`~higsym.orbit.PeriodicOrbit` of a converged point (the solver started on it returns at once)."""
    b = balance
    start = PeriodicOrbit(loop=b.loop, omega=point.omega, source=b.source, amplitude=b.amplitude, variant=b.variant,
                          samples=b.samples, harmonics={"v": point.V}, t=np.zeros(0), signals={},
                          mode=np.zeros(0), half_wave_symmetric=b.symmetric)
    orbit = periodic_orbit(b.loop, point.omega, source=b.source, amplitude=b.amplitude, samples=b.samples,
                           variant=b.variant, starts=(start,), tol=max(tol, point.residual) * 1.0001,
                           all_starts=False, fallback=False, symmetry="auto")
    return orbit


def real_nearest(mu: np.ndarray, target: float) -> float:
    real = mu[np.abs(mu.imag) <= 1e-12 * np.maximum(np.abs(mu), 1e-300)].real
    return float(real[np.argmin(np.abs(real - target))]) if real.size else math.nan


def continue_orbit(orbit: PeriodicOrbit, omega_stop: float, ds: float = 0.01, ds_min: float = 1e-5,
                   ds_max: float = 0.05, max_points: int = 200, stability: Any = False, tol: float = 1e-11,
                   locate_tol: float = 1e-5, max_iterations: int = 8) -> Branch:
    """Follow ``orbit``'s branch in ``omega`` towards ``omega_stop`` by pseudo-arclength continuation.

    Parameters
    ----------
    orbit : PeriodicOrbit
        The start (:func:`~higsym.orbit.periodic_orbit`); its loop, source, amplitude, samples,
        variant and symmetry class (half-wave symmetric or not) are those of the branch.
    omega_stop : float
        ``> 0``, ``!= orbit.omega``; the continuation starts towards it and stops when ``omega``
        leaves the interval between ``orbit.omega`` and ``omega_stop`` (a branch that folds back
        is followed until it does).
    ds, ds_min, ds_max : float
        First, smallest and largest step in the scaled arclength (``0 < ds_min <= ds <= ds_max``);
        the branch ends (an ``"end"`` event) when the corrector fails at ``ds_min``.
    max_points : int
        At most this many points (``>= 2``).
    stability : bool or dict
        ``False``: no multipliers (folds and switching changes are still found); ``True`` or a
        dict of :meth:`~higsym.orbit.PeriodicOrbit.stability` options: the multipliers at every
        point and at every step of locating an event.
    tol : float
        Corrector tolerance, ``max|R_k| <= tol*scale`` (``scale``: the largest solved ``|V_k|``).
    locate_tol : float
        Events are located to this relative width in ``omega`` (at most 12 secant or bisection
        steps each).

    Returns
    -------
    Branch
        With ``stop_reason`` (:data:`STOP_REASONS`); a continuation that stops short of ``omega_stop``
        (points exhausted, the branch folded back past its start, the corrector failed) warns
        (:class:`ContinuationWarning`) with the reason and the last ``omega``.

    Raises
    ------
    ValueError
        For ``omega_stop`` not positive or equal to ``orbit.omega``, or bad step sizes.

    Examples
    --------
    >>> from higsym.orbits.polynomial import PolynomialElement
    >>> import control as ct
    >>> from higsym.loop import Loop
    >>> s = ct.tf("s")
    >>> duffing = Loop(1 / (s**2 + 0.1 * s + 1), PolynomialElement(c3=1.0), parallel=1.0)   # y'' + .1y' + 2y + y^3 = d
    >>> o = duffing.periodic_orbit(1.2, source="d", samples=64, starts=("df",), all_starts=False)
    >>> b = continue_orbit(o, 4.0, ds=0.05, ds_max=0.3)
    >>> [(e.kind, round(e.omega, 4)) for e in b.events], b.stop_reason
    ([('fold', 3.1279), ('fold', 1.9247)], 'reached omega_stop')
    """
    if not isinstance(orbit, PeriodicOrbit):
        raise TypeError(f"orbit must be a PeriodicOrbit (higsym.orbit.periodic_orbit); got {type(orbit).__name__}")
    w_stop = _params.check_positive_scalar("omega_stop", omega_stop)
    if w_stop == orbit.omega:
        raise ValueError(f"omega_stop must differ from the orbit's omega = {orbit.omega}; got {omega_stop!r}")
    for name, value in (("ds", ds), ("ds_min", ds_min), ("ds_max", ds_max), ("tol", tol), ("locate_tol", locate_tol)):
        _params.check_positive_scalar(name, value)
    if not ds_min <= ds <= ds_max:
        raise ValueError(f"the steps must satisfy 0 < ds_min <= ds <= ds_max; got ds_min={ds_min}, ds={ds}, "
                         f"ds_max={ds_max}")
    max_points = _params.check_integer("max_points", max_points, 2)
    max_iterations = _params.check_integer("max_iterations", max_iterations, 1)
    if not isinstance(stability, (bool, dict)):
        raise TypeError(f"stability must be True, False or a dict of PeriodicOrbit.stability options; got "
                        f"{stability!r}")
    t_start = time.perf_counter()
    sym = orbit.half_wave_symmetric
    bal = Balance(orbit.loop, orbit.samples, orbit.source, orbit.amplitude, orbit.variant, sym)
    lh, _ = bal.at(orbit.omega)
    V0 = np.zeros(lh.k.size, dtype=complex)
    V0[lh.odd] = orbit.harmonics["v"][lh.odd]
    cont = Continuation(bal, orbit.omega, V0, tol, max_iterations)
    lo, hi = sorted((orbit.omega, w_stop))
    direction = np.zeros(2 * cont.nb + 1)
    direction[-1] = 1.0 if w_stop > orbit.omega else -1.0
    first, J = cont.correct(cont.pack(V0, orbit.omega), direction, V0[cont.rest], fixed_omega=True)
    if first is None:
        raise OrbitError(f"the start orbit at omega = {orbit.omega} does not satisfy the harmonic balance to "
                         f"tol = {tol} (its residual: {orbit.residual:.3g}); solve it with a smaller tol")
    first.tangent = cont.tangent(J, direction)
    first.switches = switch_count(bal, first)
    points = [first]
    options = None if stability is False else ({} if stability is True else dict(stability))

    def describe(p: BranchPoint):
        o = orbit_at(bal, p, tol)
        if options is None:
            return o, np.zeros(0, dtype=complex), "unverified", 0.0
        st = o.stability(**options)
        return o, st.multipliers, st.verdict, st.margin

    infos = [describe(first)]
    points, infos, ended, reason = walk_branch(cont, bal, points, infos, describe, orbit.omega, w_stop, lo, hi, ds,
                                               ds_min, ds_max, max_points)
    branch = finish_branch(cont, bal, points, infos, describe, sym, locate_tol, ended, reason)
    branch.stop_detail = {
        "reached omega_stop": f"the next point lies beyond omega_stop = {w_stop:.6g}",
        "left the interval at the start": f"the branch folded back past its start, omega = {orbit.omega:.6g}",
        "max_points": f"max_points = {max_points} points used up",
        "corrector failed": ended or ""}[reason]
    branch.seconds = time.perf_counter() - t_start
    if reason != "reached omega_stop":
        warnings.warn(f"continue_orbit stopped at omega = {points[-1].omega:.6g} rad/s, short of omega_stop = "
                      f"{w_stop:.6g}: {reason} ({branch.stop_detail})", ContinuationWarning, stacklevel=2)
    return branch


def walk_branch(cont: Continuation, bal: Balance, points: list, infos: list, describe, w0: float, w_stop: float,
                lo: float, hi: float, ds: float, ds_min: float, ds_max: float, max_points: int):
    """:func:`continue_orbit`'s predictor-corrector steps from ``points[-1]`` until ``omega`` leaves ``[lo, hi]``,
    the corrector fails at ``ds_min`` or ``max_points`` are taken; ``(points, infos, ended, reason)``."""
    step = ds
    ended = None
    reason = "max_points"
    while len(points) < max_points:
        p = points[-1]
        z = cont.pack(p.V, p.omega)
        new, J = cont.correct(z + step * p.tangent, p.tangent, p.V[cont.rest], origin=z)
        if new is None:
            if step / 2 < ds_min:
                ended = (f"the corrector failed at the smallest step ds_min = {ds_min} after omega = {p.omega:.8g} "
                         f"({p.switches} switches per period): the branch cannot be followed further with "
                         f"{bal.samples} samples per period")
                reason = "corrector failed"
                break
            step /= 2
            continue
        new.tangent = cont.tangent(J, p.tangent)
        new.s = p.s + step
        new.switches = switch_count(bal, new)
        if not lo - 1e-12 * hi <= new.omega <= hi * (1 + 1e-12):
            # beyond omega_stop's side: done; beyond the start's: the branch folded back out of the interval
            reason = "reached omega_stop" if (new.omega - w0) * (w_stop - w0) > 0 else \
                "left the interval at the start"
            break
        points.append(new)
        infos.append(describe(new))
        step = min(step * 1.5, ds_max) if new.iterations <= 2 else max(step * 0.7, ds_min) if new.iterations >= 5 \
            else step
    return points, infos, ended, reason


def finish_branch(cont: Continuation, bal: Balance, points: list, infos: list, describe, sym: bool,
                  locate_tol: float, ended: str | None, reason: str) -> Branch:
    """The :class:`Branch` of ``points`` with the events located between each two (and its end, ``ended``)."""
    branch = Branch(symmetric=sym, omega=np.array([p.omega for p in points]), orbits=[i[0] for i in infos],
                    s=np.array([p.s for p in points]), d_omega=np.array([p.tangent[-1] for p in points]),
                    switches=np.array([p.switches for p in points]), multipliers=[i[1] for i in infos],
                    verdicts=[i[2] for i in infos], iterations=np.array([p.iterations for p in points]))
    for i in range(len(points) - 1):
        branch.events += events_between(cont, bal, points[i], points[i + 1], infos[i], infos[i + 1], describe,
                                         locate_tol, sym)
    if ended:
        branch.events.append(BranchEvent("end", points[-1].omega, complex(math.nan), 0.0, ended))
    branch.stop_reason = reason
    return branch


def point_between(cont: Continuation, a: BranchPoint, s: float):
    """The branch's point at arclength ``s`` between ``a`` and the next point (from ``a`` along its tangent)."""
    z0 = cont.pack(a.V, a.omega)
    p, J = cont.correct(z0 + (s - a.s) * a.tangent, a.tangent, a.V[cont.rest], origin=z0)
    if p is None:
        return None
    p.tangent = cont.tangent(J, a.tangent)
    p.s = s
    return p


def events_between(cont, bal, a: BranchPoint, b: BranchPoint, ia, ib, describe, locate_tol, sym) -> list:
    events = []
    fold = a.tangent[-1] * b.tangent[-1] < 0
    if fold:  # secant on d omega/ds
        lo, hi, flo, fhi = a, b, a.tangent[-1], b.tangent[-1]
        best = lo if abs(flo) < abs(fhi) else hi
        for _ in range(12):
            s = lo.s - flo * (hi.s - lo.s) / (fhi - flo)
            s = min(max(s, lo.s + 0.02 * (hi.s - lo.s)), hi.s - 0.02 * (hi.s - lo.s))
            p = point_between(cont, lo, s)
            if p is None:
                break
            best = p
            if p.tangent[-1] * flo > 0:
                lo, flo = p, p.tangent[-1]
            else:
                hi, fhi = p, p.tangent[-1]
            if abs(hi.omega - lo.omega) <= locate_tol * best.omega and abs(best.tangent[-1]) < 1e-3:
                break
        info = describe(best)
        mu = real_nearest(info[1], 1.0) if info[1].size else math.nan
        width = abs(hi.omega - lo.omega) / best.omega
        events.append(BranchEvent("fold", best.omega, complex(mu), width,
                                  f"d omega/ds changes sign ({a.tangent[-1]:+.3g} at {a.omega:.8g}, "
                                  f"{b.tangent[-1]:+.3g} at {b.omega:.8g}); {best.switches} switches per period"))
    if a.switches != b.switches:  # bisection on the switch count
        lo, hi = a, b
        for _ in range(30):
            if abs(hi.omega - lo.omega) <= locate_tol * lo.omega:
                break
            p = point_between(cont, lo, 0.5 * (lo.s + hi.s))
            if p is None:
                break
            if p.switches == a.switches:
                lo = p
            else:
                hi = p
        events.append(BranchEvent("switching", 0.5 * (lo.omega + hi.omega), complex(math.nan),
                                  abs(hi.omega - lo.omega) / lo.omega,
                                  f"{a.switches} -> {b.switches} switches per period between omega = {lo.omega:.8g} "
                                  f"and {hi.omega:.8g}"))
    if not ia[1].size or not ib[1].size:
        return events
    margin = max(ia[3], ib[3])
    ca, cb = multiplier_counts(ia[1], margin), multiplier_counts(ib[1], margin)
    for index, target, kind in ((0, 1.0, "pitchfork" if sym else "branch point"), (1, -1.0, "period doubling"),
                                (2, None, "torus")):
        if ca[index] == cb[index] or (index == 0 and fold):
            continue

        def test(info):
            if target is None:
                mu = info[1][np.abs(info[1].imag) > 1e-12 * np.abs(info[1])]
                m = mu[np.argmin(np.abs(np.abs(mu) - 1))] if mu.size else complex(math.nan)
                return float(abs(m) - 1), complex(m)
            mu = info[1]  # the two multipliers nearest the target: a complex pair gives |mu - target|**2 > 0
            near = mu[np.argsort(np.abs(mu - target))[:2]]
            m = real_nearest(near, target)
            return float(np.real(np.prod(near - target)) * (1 if target > 0 else 1)), complex(m)

        lo, hi, flo, fhi = a, b, test(ia)[0], test(ib)[0]
        best, best_mu = (lo, test(ia)[1]) if abs(flo) < abs(fhi) else (hi, test(ib)[1])
        for _ in range(12):
            if not (np.isfinite(flo) and np.isfinite(fhi)) or flo * fhi > 0:
                break
            s = lo.s - flo * (hi.s - lo.s) / (fhi - flo)
            s = min(max(s, lo.s + 0.02 * (hi.s - lo.s)), hi.s - 0.02 * (hi.s - lo.s))
            p = point_between(cont, lo, s)
            if p is None:
                break
            f, m = test(describe(p))
            best, best_mu = p, m
            if f * flo > 0:
                lo, flo = p, f
            else:
                hi, fhi = p, f
            if abs(hi.omega - lo.omega) <= locate_tol * p.omega:
                break
        events.append(BranchEvent(kind, best.omega, best_mu, abs(hi.omega - lo.omega) / best.omega,
                                  f"a multiplier crosses {'the unit circle' if target is None else f'{target:+.0f}'} "
                                  f"between omega = {a.omega:.8g} and {b.omega:.8g}; {best.switches} switches per "
                                  "period"))
    return events


__all__ = ["continue_orbit"]
