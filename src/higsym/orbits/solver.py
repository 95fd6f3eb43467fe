"""Harmonic balance solved by Newton: the loop's harmonics (:class:`LoopHarmonics`), the element's Jacobian in
the balance, the linear solves (GMRES or dense) and the damped Newton iteration with chord steps (:func:`newton`).
"""

from __future__ import annotations

import contextlib
import math
import time
import warnings

import numpy as np
from scipy.linalg import lu_factor, lu_solve

from ..linear import evaluate

SOURCES = ("r", "d")
STARTS = ("df", "gain", "integrator", "simulation")
#: relative residual ``max|R_k|/|V_1|`` at which Newton stops
TOL = 1e-12
MAX_ITERATIONS = 30
#: harmonics whose loop gain ``|G_k|*(element's gain)`` is below this are updated by substitution
COUPLING = 1e-4
#: two orbits differ when their element-input harmonics differ by more than this, relative to ``|V_1|``
DISTINCT = 1e-6


class UnstableLoopWarning(RuntimeWarning):
    """The loop's linear part with the element at its gain mode is unstable (:func:`closed_loop_hosidf`
    without ``stability``): an orbit found there need not be one the loop reaches.

    Examples
    --------
    >>> issubclass(UnstableLoopWarning, RuntimeWarning)
    True
    """


class OrbitError(ValueError):
    """The orbit solver did not converge; the message gives the residuals and what was tried.

    Examples
    --------
    >>> issubclass(OrbitError, ValueError)
    True
    """


# --- the loop in the harmonic domain --------------------------------------------------------------

class LoopHarmonics:
    """The loop's linear parts at ``k*omega``: ``V = F - G*W`` and the signals from ``(V, W)``."""

    def __init__(self, loop, omega: float, samples: int, source: str, amplitude: float, symmetric: bool = True):
        self.k = np.arange(samples // 2 + 1)
        self.symmetric = symmetric
        s = 1j * self.k[1:] * omega  # k = 0 (a pole at s = 0 is common) is taken as a limit below
        self.P, self.pre, self.post, self.par = (np.concatenate([[0], evaluate(p, s)]) for p in
                                                 (loop.plant, loop.pre, loop.post, loop.parallel))
        self.R = np.zeros(self.k.size, dtype=complex)
        self.D = np.zeros_like(self.R)
        (self.R if source == "r" else self.D)[1] = amplitude / 2j  # amplitude*sin(omega*t)
        solved = self.k % 2 == 1 if symmetric else self.k >= 0
        solved[-1] = False  # the Nyquist harmonic is not represented
        self.odd = np.flatnonzero(solved)  # the harmonics solved for (odd ones for a half-wave symmetric orbit)
        o = self.odd[self.odd > 0]
        den = 1 + self.pre[o] * self.P[o] * self.par[o]
        if not np.all(np.isfinite(den)) or np.any(np.abs(den) < 1e-300):
            raise ValueError("the loop's linear parts are singular at a harmonic of omega (1 + pre*plant*parallel "
                             "= 0 or a pole on the imaginary axis); choose another omega")
        G = self.pre[o] * self.P[o] * self.post[o] / den
        F = self.pre[o] * (self.R[o] - self.P[o] * self.D[o]) / den
        # the residual C_k*(V_k - F_k) + G_k*W_k: C = 1, except at k = 0 where the loop's integrators make G
        # infinite, so that row is divided by G: (V_0 - F_0)/G_0 + W_0 (with 1/G_0 = 0: the mean of w vanishes)
        self.C = np.ones(self.odd.size, dtype=complex)
        self.G, self.F = G, F
        if not symmetric:
            s0 = 1j * omega * 1e-9  # the loop at s -> 0 (the drive has no mean, F_0 = 0)
            pre0, P0, post0, par0 = (complex(np.ravel(evaluate(p, np.array([s0])))[0])
                                     for p in (loop.pre, loop.plant, loop.post, loop.parallel))
            inv = (1 + pre0 * P0 * par0) / (pre0 * P0 * post0) if pre0 * P0 * post0 != 0 else math.inf
            if not math.isfinite(abs(inv)) or abs(pre0) < 1e-12 or not math.isfinite(abs(pre0)):
                raise ValueError("the orbit without half-wave symmetry needs the loop's mean (k = 0) balance: pre "
                                 "finite and non-zero at s = 0 and the element's output fed back there")
            self.pre[0], self.P[0], self.post[0], self.par[0] = pre0, P0, post0, par0
            self.C = np.concatenate([[inv.real], self.C[1:]])
            self.G = np.concatenate([[1.0], G])
            self.F = np.concatenate([[0.0], F])

    def signals(self, V: np.ndarray, W: np.ndarray) -> dict:
        """Harmonics of ``e, y, u, v, w`` (two-sided, ``k = 0..samples/2``) on the orbit."""
        U = self.post * W + self.par * V
        Y = np.zeros_like(V)
        o = self.odd[self.odd > 0]
        Y[o] = self.P[o] * (U[o] + self.D[o])
        E = self.R - Y
        if not self.symmetric:  # the means: e from v through pre, u from y through the plant (a limit at s = 0)
            E[0] = V[0] / self.pre[0]
            Y[0] = -E[0]
            U[0] = Y[0] / self.P[0] if abs(self.P[0]) > 0 else self.post[0] * W[0] + self.par[0] * V[0]
        return {"e": E, "y": Y, "u": U, "v": V, "w": W}


def real_system(GA: np.ndarray, GB: np.ndarray, C: np.ndarray | None = None, mean: bool = False) -> np.ndarray:
    """The real form of ``C*dV + GA @ dV + GB @ conj(dV)`` acting on ``[Re dV, Im dV]`` (``C``: 1 by default);
    with ``mean``, the first unknown is the (real) mean ``V_0``: its imaginary part is held at 0."""
    n = GA.shape[0]
    eye = np.eye(n) if C is None else np.diag(C.real)
    out = np.block([[eye + GA.real + GB.real, -GA.imag + GB.imag],
                    [GA.imag + GB.imag, eye + GA.real - GB.real]])
    if mean:
        out[n, :], out[:, n] = 0.0, 0.0
        out[n, n] = 1.0
    return out


#: relative size of the mean's finite-difference step in the Jacobian of an orbit without half-wave symmetry
MEAN_STEP = 1e-7


def balance_jacobian(element, lh: LoopHarmonics, V: np.ndarray, block: np.ndarray):
    """``element.jacobian(block)``; with the mean ``k = 0`` among the unknowns (an orbit without half-wave
    symmetry), its column by central differences of the map (the closed form's integrator term has
    ``(j*0)**-alpha`` there: the mean does not move the rate ``D^{1-alpha}v``, only where the modes switch)."""
    if lh.symmetric:
        return element.jacobian(block)
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        A, B = element.jacobian(block)
    size = MEAN_STEP * max(float(np.max(np.abs(V))), 1e-300)
    Vp, Vm = V.copy(), V.copy()
    Vp[0] += size
    Vm[0] -= size
    A[:, 0] = (element(Vp)[block] - element(Vm)[block]) / (2 * size)
    B[:, 0] = 0.0
    return A, B


#: with a fallback to come, Newton gives up from the third step on when a step does not shrink the residual by this
QUICK_RATIO = 0.3
#: every start: Newton gives up when :data:`CONTRACTION_STEPS` steps together have not shrunk the residual by
#: this (a converging Newton shrinks it by orders of magnitude in three steps, its damped first steps by 0.3 to 0.7
#: each; a start outside the basin by a few per cent a step), unless it is within 100 times the tolerance
CONTRACTION = 0.5
#: the steps over which :data:`CONTRACTION` is asked for
CONTRACTION_STEPS = 3
#: the work budget of one start: at most this many Jacobians (each with its factorization), the cost that grows
#: with the number of switches and harmonics (``budget=`` of :func:`newton`; the CPU budget of a whole search is
#: :data:`BUDGET`)
JACOBIANS = 12
#: a step shrinking the residual by this reuses its Jacobian's factorization for the next (a chord step, kept
#: when it shrinks the residual by :data:`CHORD_RATIO` too; otherwise the Jacobian is taken anew)
CHORD_RATIO = 0.1


#: Newton's linear systems above this size (real unknowns) are solved by GMRES, preconditioned by the exact
#: solution on the harmonics where the loop gain ``|G_k|`` times the element's gain is at least
#: :data:`PRECONDITION` (the rest of the system is close to the identity there); the dense factorization
#: remains the fallback (where GMRES leaves more than ``1e-10`` of the right-hand side). The step's accuracy sets
#: how fast Newton converges, not where: the tolerance on the residual decides the orbit
DIRECT = 256
PRECONDITION = 0.05


class LinearSolver:
    """``solve(b)``: the solution of ``matrix @ x = b`` (``real_system``'s ``[Re, Im]`` layout over ``nb``
    harmonics), by GMRES (:data:`DIRECT`, :data:`PRECONDITION`) or, failing that or for small systems, by a
    dense LU factorization. Raises ``ValueError`` for a singular matrix."""

    def __init__(self, matrix: np.ndarray, strength: np.ndarray):
        self.matrix, self.lu = matrix, None
        nb = strength.size
        self.low = None
        if matrix.shape[0] > DIRECT:
            m = max(int(np.flatnonzero(strength >= PRECONDITION)[-1]) + 1 if np.any(strength >= PRECONDITION)
                    else 1, 1)
            if m < 0.7 * nb:
                self.low = np.concatenate([np.arange(m), nb + np.arange(m)])
                self.low_lu = self._factor(matrix[np.ix_(self.low, self.low)])
        if self.low is None:
            self.lu = self._factor(matrix)

    @staticmethod
    def _factor(matrix):
        with warnings.catch_warnings():
            warnings.simplefilter("error", RuntimeWarning)  # scipy's LinAlgWarning: (nearly) singular
            try:
                return lu_factor(matrix, check_finite=False)
            except (RuntimeWarning, np.linalg.LinAlgError) as exc:
                raise ValueError(f"singular Newton system: {exc}") from None

    def solve(self, b: np.ndarray) -> np.ndarray:
        if self.low is not None:
            from scipy.sparse.linalg import LinearOperator, gmres

            low, low_lu, n = self.low, self.low_lu, b.size

            def precondition(r):
                y = np.array(r, dtype=float).ravel()
                y[low] = lu_solve(low_lu, y[low], check_finite=False)
                return y

            x, info = gmres(self.matrix, b, M=LinearOperator((n, n), precondition, dtype=float), rtol=1e-12,
                            atol=0.0, restart=80, maxiter=3)
            bn = float(np.linalg.norm(b))
            if info == 0 and np.all(np.isfinite(x)) and np.linalg.norm(self.matrix @ x - b) <= 1e-10 * bn:
                return x
            if self.lu is None:  # GMRES did not get there: the dense factorization, kept for the chord steps
                self.lu = self._factor(self.matrix)
        return lu_solve(self.lu, b, check_finite=False)


class CpuClock:
    """The CPU seconds (``time.process_time``) left to Newton's iterations in one search (``budget`` of
    :func:`periodic_orbit`; ``None``: no limit). Only the iterations are charged: a start's first evaluation (where
    the compiled kernels load, seconds in a fresh environment) and the simulations that give starts are not."""

    def __init__(self, budget: float | None):
        self.budget, self.used = budget, 0.0

    def spent(self) -> bool:
        return self.budget is not None and self.used > self.budget

    @contextlib.contextmanager
    def charge(self):
        t0 = time.process_time()
        try:
            yield
        finally:
            self.used += time.process_time() - t0


def newton(element, lh: LoopHarmonics, V0: np.ndarray, tol: float, max_iterations: int,
            lam: float = 1.0, quick: bool = False, budget: int | None = None, chord: bool = True,
            clock: CpuClock | None = None, info: dict | None = None):
    """Newton on ``V - F + G_lam*W(V) = 0`` (``G_lam``: ``G`` with its harmonics above the first times
    ``lam``); ``(V, W, history, converged)``.

    The harmonics where the loop feeds the element back (``|G_k|`` times the element's gain
    above :data:`COUPLING`) take Newton steps with the exact Jacobian; the others, which the loop
    attenuates, are updated by substitution ``V_k = F_k - G_k*W_k`` in the same step. Steps are
    halved until the residual's 2-norm falls; where no halving helps (a mode stretch appears or
    vanishes next to ``V``, where the residual has a kink) the Jacobian is taken at up to three
    random points nearby instead. ``chord``: where the last step shrank the residual by
    :data:`CHORD_RATIO`, the next first tries the same factorized Jacobian (a chord step: one map
    evaluation and a triangular solve instead of a Jacobian and a factorization), kept when it
    shrinks the residual by :data:`CHORD_RATIO` too; the root is the same (the tolerance decides
    where Newton stops, not the steps). Gives up (``converged`` False) on evidence: when
    :data:`CONTRACTION_STEPS` steps have not shrunk the residual by :data:`CONTRACTION` or six
    steps by half (unless it is within 100 times ``tol``, where the decrease is rounding's), when
    ``budget`` Jacobians (default :data:`JACOBIANS`) are spent, and, with ``quick`` (a fallback
    follows), as soon as the convergence is visibly not quadratic (from the third step on, a step
    that shrinks the residual by less than :data:`QUICK_RATIO`), with one nearby Jacobian at most,
    and when the ``clock``'s budget is spent (:class:`CpuClock`, charged with each iteration's CPU time).
    ``info`` (a dict), if given, receives the
    reason Newton stopped (``info["reason"]``) and the Jacobians taken.
    """
    info = {} if info is None else info
    system = NewtonSystem(element, lh, lam)
    o = lh.odd
    first = int(np.flatnonzero(o == 1)[0])
    V = np.zeros(lh.k.size, dtype=complex)
    V[o] = V0
    scale = system.scale = max(abs(V0[first]), abs(lh.F[first]), 1e-300)
    if not lh.symmetric:
        V[0] = V[0].real
    budget = JACOBIANS if budget is None else int(budget)
    residual, direction = system.residual, system.direction
    R, W = residual(V)
    history = [float(np.max(np.abs(R)) / scale)]
    norm = float(np.linalg.norm(R))
    rng = np.random.default_rng(0)
    factors, jacobians, chord_ok, at_V = None, 0, False, True  # at_V: the map's last evaluation is at V
    tick = time.process_time()
    try:
        for _ in range(max_iterations):
            if clock is not None:  # the iteration before, charged
                now = time.process_time()
                clock.used, tick = clock.used + now - tick, now
            info["jacobians"] = jacobians
            if history[-1] <= tol:
                info["reason"] = "converged"
                return V, W, history, True
            near = history[-1] <= 100 * tol  # next to the tolerance the decrease is rounding's (the map's noise)
            reason = give_up_reason(history, near, quick, clock)
            if reason:
                info["reason"] = reason
                return V, W, history, False
            step = None
            if chord and factors is not None and chord_ok:  # the last step contracted well: its factorization again
                trial = V.copy()
                trial[o] += direction(factors, R)
                R_new, W_new = residual(trial)
                at_V = False
                if np.linalg.norm(R_new) < CHORD_RATIO * norm or (near and np.linalg.norm(R_new) < norm):
                    step = True
            if step is None:
                if jacobians >= budget:
                    element(V)
                    info["reason"] = f"the work budget ({budget} Jacobians) is spent"
                    return V, W, history, False
                step, trial, R_new, W_new, factors, jacobians, at_V = system.descend(V, R, norm, quick, rng, at_V,
                                                                                      jacobians, budget)
            if step is None:
                element(V)  # leave the element at V
                info["reason"] = "no descent (no step or halving of it shrank the residual)"
                return V, W, history, False
            V, R, W = trial, R_new, W_new
            at_V = True
            new_norm = float(np.linalg.norm(R))
            chord_ok = new_norm < CHORD_RATIO * norm
            norm = new_norm
            history.append(float(np.max(np.abs(R)) / scale))

    finally:
        if clock is not None:  # the last iteration, charged
            clock.used += time.process_time() - tick
    info["reason"] = "converged" if history[-1] <= tol else f"{max_iterations} iterations"
    return V, W, history, history[-1] <= tol


def give_up_reason(history: list, near: bool, quick: bool, clock: CpuClock | None) -> str:
    """Why :func:`newton` gives up after ``history`` (its residuals; ``near``: within 100 times the tolerance), or
    ``""`` to go on."""
    if len(history) > 6 and history[-1] > 0.5 * history[-6]:  # stalled: linear at best, give up
        return "stalled (six steps shrank the residual by less than half)"
    # (not next to the tolerance, where the decrease is rounding's: the PID loop at alpha = 1, 57.28 rad/s,
    # stood at 1.6e-12 for a tolerance of 1e-12 and was given up; the stall test above still ends it)
    if quick and len(history) >= 4 and history[-1] > QUICK_RATIO * history[-2] and not near:
        return f"not quadratic (a step shrank the residual by less than {QUICK_RATIO})"
    if len(history) > CONTRACTION_STEPS and history[-1] > CONTRACTION * history[-1 - CONTRACTION_STEPS] \
            and not near:
        return f"not contracting ({CONTRACTION_STEPS} steps shrank the residual by less than {CONTRACTION})"
    if clock is not None and clock.spent():
        return "the time budget is spent"
    return ""


class NewtonSystem:
    """:func:`newton`'s residual ``C*(V - F) + G_lam*W(V)`` and its linearized steps: the harmonics the loop feeds
    back (``block``, the first ``nb`` solved) by the exact Jacobian, the rest by substitution."""

    def __init__(self, element, lh: LoopHarmonics, lam: float):
        self.element, self.lh = element, lh
        o = self.o = lh.odd
        G = self.G = lh.G.copy()
        G[o > 1] *= lam
        gain = element.gain_bound(o)
        coupled = np.flatnonzero(np.abs(G) * gain >= COUPLING)
        nb = self.nb = max(int(coupled[-1]) + 1 if coupled.size else 1, min(8, o.size))
        self.block = o[:nb]
        self.strength = np.abs(G[:nb]) * gain[:nb]
        self.scale = 1.0

    def residual(self, Vfull):
        W = self.element(Vfull)
        return self.lh.C * (Vfull[self.o] - self.lh.F) + self.G * W[self.o], W

    def direction(self, solver, R):
        nb = self.nb
        x = solver.solve(-np.concatenate([R[:nb].real, R[:nb].imag]))
        return np.concatenate([x[:nb] + 1j * x[nb:], -R[nb:]])  # -R on the rest: V_k -> F_k - G_k*W_k

    def descend(self, V, R, norm: float, quick: bool, rng, at_V: bool, jacobians: int, budget: int):
        """A Newton step from ``V`` that shrinks the residual's norm below ``norm``, halved up to ten times; the
        residual is piecewise smooth: where a mode stretch appears or vanishes near ``V``, a Jacobian from a point
        nearby (on the other piece) may give the descent the local one does not. Returns ``(step or None, trial,
        R_new, W_new, factors, jacobians, at_V)`` (``factors``: the Jacobian's, for chord steps, when the local
        one's full step was taken)."""
        element, lh, o, nb = self.element, self.lh, self.o, self.nb
        step = trial = R_new = W_new = factors = None
        for attempt in range(2 if quick else 4):
            if attempt:
                kick = np.zeros_like(V)
                kick[o] = (rng.standard_normal(o.size) + 1j * rng.standard_normal(o.size)) * (
                    1e-6 * self.scale * 10**attempt / np.sqrt(o.size))
                if not lh.symmetric:
                    kick[0] = kick[0].real
                element(V + kick)
            elif not at_V:
                element(V)  # the map at V (a chord trial moved it)
                at_V = True
            A, B = balance_jacobian(element, lh, V + kick if attempt else V, self.block)
            jacobians += 1
            Gb = self.G[:nb, None]
            try:
                system = real_system(Gb * A, Gb * B, lh.C[:nb], not lh.symmetric)
                trial_factors = LinearSolver(system, self.strength)
                trial_step = self.direction(trial_factors, R)
            except ValueError:
                continue
            if not np.all(np.isfinite(trial_step)):
                continue
            for _halving in range(10):
                trial = V.copy()
                trial[o] += trial_step
                R_new, W_new = self.residual(trial)
                at_V = False
                if np.linalg.norm(R_new) < norm:
                    step = trial_step
                    break
                trial_step = trial_step / 2
            if step is not None:
                factors = trial_factors if not attempt and _halving == 0 else None
                break
            if jacobians >= budget:
                break
        return step, trial, R_new, W_new, factors, jacobians, at_V


def solve_balance(element, lh, V0, tol, max_iterations, continuation: bool = False, quick: bool = False,
           clock: CpuClock | None = None, info: dict | None = None):
    """Newton at ``lam = 1``; failing that and with ``continuation``, continuation from ``lam = 0``
    (the harmonics cut off from the loop, the describing-function problem) to 1, the step halved
    on failure. Returns ``(V, W, residual history, converged, Newton steps taken)``; ``clock`` and ``info``
    as in :func:`newton`."""
    V, W, history, ok = newton(element, lh, V0, tol, max_iterations, quick=quick, clock=clock, info=info)
    steps = len(history) - 1
    if ok or not continuation or max_iterations == 0:
        return V, W, history, ok, steps
    lam, dlam, Vc, total = 0.0, 0.25, V0, list(history)
    while lam < 1 and dlam >= 1 / 256 and steps < 4 * max_iterations and not (clock is not None and clock.spent()):
        target = min(1.0, lam + dlam)
        V, W, hist, ok = newton(element, lh, Vc, tol if target == 1 else max(tol, 1e-8), max_iterations, target,
                                 clock=clock, info=info)
        total += hist[1:]
        steps += len(hist) - 1
        if ok:
            lam, Vc, dlam = target, V[lh.odd], min(2 * dlam, 0.5)
        else:
            dlam /= 2
    return V, W, total, ok and lam == 1, steps


__all__ = ["SOURCES", "STARTS", "TOL", "MAX_ITERATIONS", "COUPLING", "DISTINCT", "UnstableLoopWarning", "OrbitError"]
