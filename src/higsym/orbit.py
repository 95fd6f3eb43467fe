"""Exact periodic steady states of a loop driven by a sinusoid: harmonic balance solved by Newton.

A :class:`~higsym.loop.Loop` driven by ``r = amplitude*sin(omega*t)`` (or an input disturbance
``d``, ``source="d"``) settles, when it settles, on a periodic orbit. :func:`periodic_orbit`
computes that orbit without simulating the transient:

* Unknowns: the harmonics ``V_k`` of the element's input ``v`` (odd ``k`` below the Nyquist
  harmonic of ``samples`` points per period; the element is odd and the input half-wave
  antisymmetric, so the orbit sought is half-wave symmetric and its even harmonics vanish).
* The loop's linear parts act exactly, harmonic by harmonic: ``V_k = F_k - G_k*W_k`` with
  ``G`` the loop seen by the element (:meth:`~higsym.loop.Loop.linear_system_seen_by_element`)
  and ``F`` the drive from ``r`` or ``d``.
* The element's output harmonics ``W_k(V)`` come from the element's own periodic map
  (``element.periodic(omega, samples, variant)``, :mod:`higsym.periodic`): for the
  fractional-order HIGS and the architectures built on it, the event-driven simulator's
  periodic steady state (lower terminal minus infinity, so the fractional memory is exact) with
  the kinks of ``w`` removed from the FFT in closed form; for any other element, its runner
  simulated to a periodic steady state.
* Newton's method on ``R(V) = V - F + G*W(V)`` with the map's Jacobian: the exact
  linearization for the HIGS family (each integrator stretch's start moves with ``v``), dense
  over all harmonics, so the iteration converges quadratically; finite differences for other
  elements. Steps are halved while the residual grows. The linear systems are solved by GMRES
  preconditioned on the harmonics the loop feeds back strongly (a dense factorization where that
  does not pay), a step that contracted well is followed by a chord step on the same Jacobian, and
  the dense algebra runs on one BLAS thread (:data:`BLAS_THREADS`). A start is given up on evidence
  (the residual not contracting, no descent, :data:`JACOBIANS` spent) and the whole search on a CPU
  budget (``budget``, :data:`BUDGET`), so a frequency without an orbit is diagnosed in seconds.

Uniqueness: each start (``"df"``: the describing-function solution; ``"gain"``: the element
replaced by its gain mode; ``"integrator"``: by its integrator mode; ``"simulation"``: the loop's
own transient from rest) is iterated; the distinct converged orbits are reported in
:attr:`PeriodicOrbit.alternatives`. Where the switching sequence of the orbit differs from the
describing-function input's (many switches per period, at low frequencies), Newton from the
describing function may stall; the simulation start then lands in the orbit's basin (and, last, the
same simulation at a four times finer step, docs/orbits.md, Low frequencies). Where no
half-wave symmetric orbit converges (``symmetry="auto"``), every harmonic is solved for, the mean
and the even ones included (the PID loop's transition band, docs/orbits.md); subharmonic orbits
are not sought. No converged start raises :class:`OrbitError` with the residuals, the starts tried
and a diagnosis from a short simulation (:func:`diagnose`).

:meth:`PeriodicOrbit.stability` says whether the orbit attracts (:class:`OrbitStability`): the
multipliers of the loop's period map, for fractional memory with the memory compressed into
exponentials (a finite-dimensional switched system).

:func:`closed_loop_hosidf` turns orbits into the closed-loop HOSIDFs ``S_n``, ``T_n``, ``CS_n``
(:class:`ClosedLoopHOSIDF`), beside the describing-function prediction and the approximation
built from the open-loop ``N_n``.
"""

from __future__ import annotations

import contextlib
import ctypes
import functools
import math
import time
import warnings
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from scipy.linalg import expm, lu_factor, lu_solve

from . import _params, sweeps
from ._plotting import new_axes
from .element import ElementBase
from .linear import evaluate
from .tables import table_from_hosidf
from .timedomain.filters import StreamingLowPass
from .timedomain.memory import CompressedMemory
from .timedomain.stepper import Stepper

SOURCES = ("r", "d")
STARTS = ("df", "gain", "integrator", "simulation")
#: relative residual ``max|R_k|/|V_1|`` at which Newton stops
TOL = 1e-12
MAX_ITERATIONS = 30
#: harmonics whose loop gain ``|G_k|*(element's gain)`` is below this are updated by substitution
COUPLING = 1e-4
#: two orbits differ when their element-input harmonics differ by more than this, relative to ``|V_1|``
DISTINCT = 1e-6


#: the BLAS threads of the orbit solver's own process (``None``: as configured). Its dense algebra is of size
#: 1000 at most, where the OpenBLAS threads' spinning costs more CPU time than they save (measured 5x on a loaded
#: 2-core machine), and sweeps run one process per core anyway
BLAS_THREADS: int | None = 1


def _blas_libraries() -> list:
    """The OpenBLAS libraries loaded into this process (numpy's and scipy's) that set their threads per calling
    thread (``openblas_set_num_threads_local``); none where that cannot be found out (not Linux)."""
    global _BLAS
    if _BLAS is None:
        _BLAS = []
        try:
            with open("/proc/self/maps") as maps:
                paths = sorted({line.split()[-1] for line in maps if "openblas" in line.lower() and "/" in line})
            for path in paths:
                lib = ctypes.CDLL(path)
                setter = getattr(lib, "openblas_set_num_threads_local", None)
                if setter is not None:
                    setter.restype, setter.argtypes = ctypes.c_int, [ctypes.c_int]
                    _BLAS.append(setter)
        except OSError:
            _BLAS = []
    return _BLAS


_BLAS = None


def _with_blas_threads(function):
    """``function`` run within :func:`_blas_threads`."""
    @functools.wraps(function)
    def wrapper(*args, **kwargs):
        with _blas_threads():
            return function(*args, **kwargs)
    return wrapper


@contextlib.contextmanager
def _blas_threads(threads: int | None = None):
    """Within the block, the calling thread's BLAS calls use ``threads`` threads (default :data:`BLAS_THREADS`;
    ``None``: unchanged); the results are the same to rounding."""
    threads = BLAS_THREADS if threads is None else threads
    setters = _blas_libraries() if threads else []
    before = [setter(int(threads)) for setter in setters]
    try:
        yield
    finally:
        for setter, value in zip(setters, before):
            setter(value)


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

class _LoopHarmonics:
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


def _real_system(GA: np.ndarray, GB: np.ndarray, C: np.ndarray | None = None, mean: bool = False) -> np.ndarray:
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


def _jacobian(element, lh: _LoopHarmonics, V: np.ndarray, block: np.ndarray):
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
#: with the number of switches and harmonics (``budget=`` of :func:`_newton`; the CPU budget of a whole search is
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


class _LinearSolver:
    """``solve(b)``: the solution of ``matrix @ x = b`` (``_real_system``'s ``[Re, Im]`` layout over ``nb``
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


class _Clock:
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


def _newton(element, lh: _LoopHarmonics, V0: np.ndarray, tol: float, max_iterations: int,
            lam: float = 1.0, quick: bool = False, budget: int | None = None, chord: bool = True,
            clock: _Clock | None = None, info: dict | None = None):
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
    and when the ``clock``'s budget is spent (:class:`_Clock`, charged with each iteration's CPU time).
    ``info`` (a dict), if given, receives the
    reason Newton stopped (``info["reason"]``) and the Jacobians taken.
    """
    info = {} if info is None else info
    o = lh.odd
    first = int(np.flatnonzero(o == 1)[0])
    G = lh.G.copy()
    G[o > 1] *= lam
    gain = element.gain_bound(o)
    coupled = np.flatnonzero(np.abs(G) * gain >= COUPLING)
    nb = max(int(coupled[-1]) + 1 if coupled.size else 1, min(8, o.size))
    block = o[:nb]
    V = np.zeros(lh.k.size, dtype=complex)
    V[o] = V0
    scale = max(abs(V0[first]), abs(lh.F[first]), 1e-300)
    if not lh.symmetric:
        V[0] = V[0].real
    budget = JACOBIANS if budget is None else int(budget)

    def residual(Vfull):
        W = element(Vfull)
        return lh.C * (Vfull[o] - lh.F) + G * W[o], W

    strength = np.abs(G[:nb]) * gain[:nb]

    def direction(solver, R):
        x = solver.solve(-np.concatenate([R[:nb].real, R[:nb].imag]))
        return np.concatenate([x[:nb] + 1j * x[nb:], -R[nb:]])  # -R on the rest: V_k -> F_k - G_k*W_k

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
            if len(history) > 6 and history[-1] > 0.5 * history[-6]:  # stalled: linear at best, give up
                info["reason"] = "stalled (six steps shrank the residual by less than half)"
                return V, W, history, False
            # (not next to the tolerance, where the decrease is rounding's: the PID loop at alpha = 1, 57.28 rad/s,
            # stood at 1.6e-12 for a tolerance of 1e-12 and was given up; the stall test above still ends it)
            if quick and len(history) >= 4 and history[-1] > QUICK_RATIO * history[-2] and not near:
                info["reason"] = f"not quadratic (a step shrank the residual by less than {QUICK_RATIO})"
                return V, W, history, False
            if len(history) > CONTRACTION_STEPS and history[-1] > CONTRACTION * history[-1 - CONTRACTION_STEPS] \
                    and not near:
                info["reason"] = (f"not contracting ({CONTRACTION_STEPS} steps shrank the residual by less than "
                                  f"{CONTRACTION})")
                return V, W, history, False
            if clock is not None and clock.spent():
                info["reason"] = "the time budget is spent"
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
                # the residual is piecewise smooth: where a mode stretch appears or vanishes near V, a
                # Jacobian from a point nearby (on the other piece) may give the descent the local one does not
                for attempt in range(2 if quick else 4):
                    if attempt:
                        kick = np.zeros_like(V)
                        kick[o] = (rng.standard_normal(o.size) + 1j * rng.standard_normal(o.size)) * (
                            1e-6 * scale * 10**attempt / np.sqrt(o.size))
                        if not lh.symmetric:
                            kick[0] = kick[0].real
                        element(V + kick)
                    elif not at_V:
                        element(V)  # the map at V (a chord trial moved it)
                        at_V = True
                    A, B = _jacobian(element, lh, V + kick if attempt else V, block)
                    jacobians += 1
                    Gb = G[:nb, None]
                    try:
                        system = _real_system(Gb * A, Gb * B, lh.C[:nb], not lh.symmetric)
                        trial_factors = _LinearSolver(system, strength)
                        trial_step = direction(trial_factors, R)
                    except ValueError:
                        continue
                    if not np.all(np.isfinite(trial_step)):
                        continue
                    for _halving in range(10):
                        trial = V.copy()
                        trial[o] += trial_step
                        R_new, W_new = residual(trial)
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


def _solve(element, lh, V0, tol, max_iterations, continuation: bool = False, quick: bool = False,
           clock: _Clock | None = None, info: dict | None = None):
    """Newton at ``lam = 1``; failing that and with ``continuation``, continuation from ``lam = 0``
    (the harmonics cut off from the loop, the describing-function problem) to 1, the step halved
    on failure. Returns ``(V, W, residual history, converged, Newton steps taken)``; ``clock`` and ``info``
    as in :func:`_newton`."""
    V, W, history, ok = _newton(element, lh, V0, tol, max_iterations, quick=quick, clock=clock, info=info)
    steps = len(history) - 1
    if ok or not continuation or max_iterations == 0:
        return V, W, history, ok, steps
    lam, dlam, Vc, total = 0.0, 0.25, V0, list(history)
    while lam < 1 and dlam >= 1 / 256 and steps < 4 * max_iterations and not (clock is not None and clock.spent()):
        target = min(1.0, lam + dlam)
        V, W, hist, ok = _newton(element, lh, Vc, tol if target == 1 else max(tol, 1e-8), max_iterations, target,
                                 clock=clock, info=info)
        total += hist[1:]
        steps += len(hist) - 1
        if ok:
            lam, Vc, dlam = target, V[lh.odd], min(2 * dlam, 0.5)
        else:
            dlam /= 2
    return V, W, total, ok and lam == 1, steps


#: periods of the loop's simulation from rest that the "simulation" start runs
SETTLE_PERIODS = 20
#: periods of the simulation that starts the search for an orbit without half-wave symmetry (the
#: symmetry-breaking part of the transient grows or decays slowly near the bifurcation, docs/orbits.md)
ASYMMETRIC_SETTLE_PERIODS = 100
SYMMETRIES = ("auto", "half-wave", "none")
#: an orbit solved for on every harmonic whose mean and even harmonics are below this (relative to the first) is
#: half-wave symmetric (they are rounding)
SYMMETRIC_BELOW = 1e-9


#: an element whose periodic map gives a half-wave antisymmetric input an output with a mean or even harmonics above
#: this (relative to its largest odd harmonic) is not odd: its orbits are sought on every harmonic (:func:`_oddness`)
ODD_BELOW = SYMMETRIC_BELOW


def _even_defect(W: np.ndarray) -> float:
    """The largest of the mean and the even harmonics of ``W`` (``k = 0..samples/2``, the Nyquist one left out)
    over its largest odd harmonic: 0 for the output of an odd element at a half-wave antisymmetric input."""
    odd = float(np.max(np.abs(W[1:-1:2])))
    even = max(abs(W[0]), float(np.max(np.abs(W[2:-1:2]))) if W.size > 3 else 0.0)
    return even / odd if odd > 0 else (0.0 if even == 0 else math.inf)


def _oddness(element, loop, lh: _LoopHarmonics) -> tuple[bool, float | None]:
    """Whether ``loop``'s element is odd (``w(-v) = -w(v)``), which half-wave symmetric orbits need:
    ``(odd, defect)``.

    A periodic map that says so (its ``odd`` attribute, ``True`` or ``False``: the contract's, docs of
    :mod:`higsym.element`) is believed (``defect`` ``None``); otherwise the map is evaluated once at a half-wave
    antisymmetric input (the describing-function start's fundamental, or the drive's, with a third harmonic) and
    the element is odd when the output's mean and even harmonics are below :data:`ODD_BELOW` of its odd ones
    (``defect``: that ratio). One input does not prove oddness: each half-wave symmetric orbit found is checked
    the same way (:func:`periodic_orbit`)."""
    declared = _declared_oddness(element)
    if declared is not None:
        return declared, None
    V = np.zeros(lh.k.size, dtype=complex)
    V1 = complex(lh.F[0])
    with contextlib.suppress(Exception), warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        df = _start(loop, lh, element, "df")
        if df is not None and np.isfinite(df[0]) and abs(df[0]) > 0:
            V1 = complex(df[0])
    if not (math.isfinite(abs(V1)) and abs(V1) > 0):
        V1 = 1.0j
    V[1] = V1
    if V.size > 4:
        V[3] = 0.3 * abs(V1) * np.exp(0.7j)
    return _odd_at(element, V)


def _declared_oddness(element) -> bool | None:
    """What a periodic map says of its element's oddness: ``True`` for a linear one, its ``odd`` attribute
    otherwise (``None``: not said)."""
    if getattr(element, "linear", None) is not None:
        return True
    declared = getattr(element, "odd", None)
    return None if declared is None else bool(declared)


def _odd_at(element, V: np.ndarray) -> tuple[bool, float | None]:
    """``(odd, defect)`` of the periodic map ``element``: as it says (:func:`_declared_oddness`, ``defect``
    ``None``), else from its output at the half-wave antisymmetric input ``V`` (``defect``: the output's mean and
    even harmonics over its odd ones, odd below :data:`ODD_BELOW`). :func:`_oddness` and the subharmonic orbits
    of :mod:`higsym.bifurcation` share it."""
    declared = _declared_oddness(element)
    if declared is not None:
        return declared, None
    defect = _even_defect(element(V))
    return bool(defect <= ODD_BELOW), float(defect)


#: the fine simulation start (the last fallback): its step times the loop's fastest rate
FINE_STEP = 0.1
#: the fine simulation start's steps in all (its periods as many as fit, at most :data:`ASYMMETRIC_SETTLE_PERIODS`)
FINE_STEPS = 400_000


def _simulated_start(loop, lh: _LoopHarmonics, pe, periods: int, step: float = 0.4) -> np.ndarray:
    """All harmonics ``k = 0..samples/2`` of ``v`` over the last of ``periods`` periods of the loop simulated
    from rest (the element's memory compressed), ``step`` times the loop's fastest time constant a step (at
    least ``samples/2`` steps a period). The default step can settle on a spurious steady state where the
    orbit switches many times a period (the PID loop at alpha = 1, 30 rad/s: a period-2 oscillation that a
    four times finer step does not have, docs/orbits.md, Low frequencies)."""
    samples = pe.M
    M = int(min(max(samples // 2, math.ceil(pe.T * loop.fastest_rate() / step)), 1 << 16))
    M += M % 2
    t = np.arange(periods * M + 1) * (pe.T / M)
    amplitude = 2 * abs(lh.R[1] if abs(lh.R[1]) else lh.D[1])
    with warnings.catch_warnings():  # a start, not a result: a loop that diverges fails in Newton, with the reason
        warnings.simplefilter("ignore", RuntimeWarning)
        res = loop.simulate(t, variant=pe.variant, **{"r" if abs(lh.R[1]) else "d": amplitude * np.sin(pe.omega * t)})
    V = np.fft.rfft(res.v[-M - 1:-1]) / M
    V = V[:samples // 2 + 1]
    return np.concatenate([V, np.zeros(samples // 2 + 1 - V.size)])


def _start(loop, lh: _LoopHarmonics, pe, how: str) -> np.ndarray | None:
    """The first guess of ``V`` on the odd harmonics (:data:`STARTS`) for the periodic map ``pe`` of
    ``loop``'s element; ``None`` where the element has no such linear mode."""
    o = lh.odd
    omega = pe.omega
    if pe.linear is not None:  # the loop is linear: this is its solution
        return lh.F / (1 + lh.G * pe.linear[o])
    if how == "simulation":  # the last period of the loop simulated from rest
        return _simulated_start(loop, lh, pe, SETTLE_PERIODS)[o]
    V = np.zeros(o.size, dtype=complex)
    if how == "df":  # the fundamental from the describing function (the element is homogeneous)
        N1 = complex(np.asarray(loop.element.describing_function(omega)))
        V[0] = lh.F[0] / (1 + lh.G[0] * N1)
        return V
    N = pe.linearization(how, 1j * lh.k[o] * omega)
    return None if N is None else lh.F / (1 + lh.G * N)


#: periods of the simulation from rest that diagnoses a frequency without an orbit (:func:`diagnose`)
DIAGNOSIS_PERIODS = 80


def diagnose(loop, omega: float, source: str = "r", amplitude: float = 1.0, variant: str = "paper",
             periods: int = DIAGNOSIS_PERIODS) -> dict:
    """What the loop does at ``omega`` where no periodic orbit was found: a simulation from rest, judged.

    ``periods`` periods of the loop driven by ``amplitude*sin(omega*t)`` in ``source`` (at most
    about 2e5 steps, so a diagnosis costs about a second); from the error ``e`` of the last
    periods: ``verdict`` (the loop's :attr:`~higsym.loop.LoopResponse.verdict` state),
    ``change`` (``max|e(t) - e(t - T)|`` over the last period, relative to ``max|e|``: the
    transient left), ``period_two`` (``max|e(t) - e(t - 2T)|``, likewise: a period-2 subharmonic
    has ``period_two << change``), ``mean`` (mean of ``e`` over ``amplitude``) and ``even``
    (the largest even harmonic of ``e`` over ``amplitude``): a steady state without half-wave
    symmetry has ``mean`` or ``even`` above ``change``. ``reason``: these in one sentence.

    Examples
    --------
    >>> import control as ct
    >>> from higsym import HIGS
    >>> from higsym.loop import Loop
    >>> d = diagnose(Loop(1 / (ct.tf("s") * (ct.tf("s") + 1)), HIGS(1, 2), pre=2.0), 0.5)
    >>> d["kind"], bool(d["change"] < 1e-3)
    ('half-wave symmetric', True)
    """
    w = _params.check_positive_scalar("omega", omega)
    T = 2 * math.pi / w
    M = max(512, math.ceil(T * loop.fastest_rate() / 0.1))  # fine: near a bifurcation the step moves it
    M += M % 2
    periods = max(4, min(int(periods), 200_000 // M))
    t = np.arange(periods * M + 1) * (T / M)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        res = loop.simulate(t, variant=variant, period=T, **{source: amplitude * np.sin(w * t)})
    e = res.e[:-1].reshape(periods, M)
    scale = max(float(np.max(np.abs(e[-1]))), 1e-300)
    change = float(np.max(np.abs(e[-1] - e[-2]))) / scale
    period_two = float(np.max(np.abs(e[-1] - e[-3]))) / scale
    spectrum = np.fft.rfft(e[-1]) / M
    mean = float(spectrum[0].real) / amplitude
    even = float(np.max(np.abs(2 * spectrum[2:M // 4:2]))) / amplitude
    S1 = abs(2 * spectrum[1]) / amplitude
    state = res.verdict.state
    if res.verdict.diverging:
        kind = "diverging"
    elif period_two < 0.25 * change and change > 1e-6:
        kind = "period 2"
    elif max(abs(mean), even) > max(10 * change * S1, 1e-9 * S1):
        kind = "not half-wave symmetric"
    elif change > 1e-3:
        kind = "not settled"
    else:
        kind = "half-wave symmetric"
    reason = (f"a simulation from rest over {periods} periods ({state}): {kind}; period-to-period change "
              f"{change:.2g}, over two periods {period_two:.2g} (of max|e|), mean of e {mean:.3g}*amplitude, "
              f"largest even harmonic {even:.3g}*amplitude, |S_1| ~ {S1:.3g}")
    return dict(kind=kind, verdict=state, change=change, period_two=period_two, mean=mean, even=even, S1=S1,
                periods=periods, reason=reason)


def _diagnosis(loop, omega, source, amplitude, variant, samples, symmetry) -> str:
    """The sentence :class:`OrbitError` ends with: what a short simulation shows at ``omega``."""
    d = diagnose(loop, omega, source, amplitude, variant)
    hint = {"not half-wave symmetric": " (try symmetry='none' or more samples)" if symmetry == "half-wave" else "",
            "period 2": " (a subharmonic steady state: this solver seeks T-periodic orbits only)",
            "diverging": " (the loop does not settle on an orbit)",
            "not settled": " (the transient is slow; the steady state may be a slowly reached orbit)"
            }.get(d["kind"], "")
    return f". Diagnosis: {d['reason']}{hint}"


def _memory_multipliers(mu: np.ndarray, bare: np.ndarray, count: int, margin: float) -> np.ndarray:
    """Which of the compressed period map's multipliers ``mu`` are the memory's own (a boolean mask).

    The memory's ``count`` states are two per exponential (its value and slope parts, ``H`` and ``K``), whose
    multipliers lie next to that exponential's bare mode ``exp(-mu_i*T)`` (``bare``), and the local window's
    samples, flushed within a period (multipliers next to 0). Those are the slots: each claims one multiplier,
    by the assignment of least total distance (:func:`scipy.optimize.linear_sum_assignment`); the multipliers left
    over are the loop's. Being near a bare mode is not enough on its own: the bare modes of a kernel compressed
    to 1e-10 fill (0, 1) so densely that every real multiplier there is near one (the PID loop's slow mode,
    0.93 a period at 74-77 rad/s, was classed with the memory, and with it every multiplier); but each bare mode
    has only two multipliers to give. Multipliers outside ``1 + margin`` are never the memory's (its modes decay).
    """
    from scipy.optimize import linear_sum_assignment

    own = np.zeros(mu.size, dtype=bool)
    slots = np.concatenate([bare, bare, np.zeros(max(count - 2 * bare.size, 0))])[:count]
    if slots.size == 0:
        return own
    cost = np.abs(mu[None, :] - slots[:, None])
    cost[:, np.abs(mu) > 1 + margin] = 1e6  # a growing mode is the loop's
    _, claimed = linear_sum_assignment(cost)
    own[claimed] = True
    own &= np.abs(mu) <= 1 + margin
    return own


def _verdict(largest: float, margin: float) -> str:
    return "attracting" if largest < 1 - margin else "unstable" if largest > 1 + margin else "marginal"


# --- the period map with the fractional memory compressed -------------------------------------------

#: the states of a stepper (the last sample's output, input, drive, rate and the interval before)
_STEPPER_STATES = ("u", "e", "J", "r", "_e_prev", "_J_prev", "_slope")


def _reachable(obj, seen: set):
    """The runner and every higsym object it holds (steppers, memories, filters), depth first."""
    if id(obj) in seen or not hasattr(obj, "__dict__") or not type(obj).__module__.startswith("higsym") \
            or isinstance(obj, ElementBase):
        return
    seen.add(id(obj))
    yield obj
    for value in list(vars(obj).values()):
        yield from _reachable(value, seen)


class _CompressedPeriodMap:
    """The loop over one period as a finite-dimensional map: the linear parts' state, the element's output
    one sample before, and the element's runner with its fractional memories compressed (each a sum of
    exponentials, :class:`~higsym.timedomain.memory.CompressedMemory`): their exponentials' states (but
    the rate-0 node that lumps the history beyond the memory's horizon), the local window of samples,
    the steppers' last sample and the order-1 filters' states.

    The runner is brought onto the orbit by feeding it the orbit's ``v`` for ``history`` periods from
    a zero crossing (the history before is missing: a relative error of about ``history**(alpha-2)``
    in the memory); the loop's linear parts start from the orbit's state. One period is the loop's
    own sampled recurrence (as :meth:`~higsym.loop.Loop.simulate`: the linear parts exact for inputs
    linear between samples, the element's output held linearly with the previous interval's slope).
    """

    def __init__(self, orbit: "PeriodicOrbit", steps: int, history: int):
        loop, w = orbit.loop, orbit.omega
        self.loop, self.M = loop, int(steps)
        T = 2 * math.pi / w
        h = self.h = T / self.M
        V = np.zeros(self.M // 2 + 1, dtype=complex)
        n = min(V.size - 1, orbit.harmonics["v"].size - 1)
        V[:n] = orbit.harmonics["v"][:n]
        v = np.fft.irfft(V * self.M, n=self.M)
        s = int(round(orbit.t[orbit._integrator_midpoint()] / h)) % self.M  # mid integrator stretch: smooth
        crossings = np.flatnonzero(np.sign(v) != np.sign(np.roll(v, 1)))
        z = int(crossings[np.argmin((s - crossings) % self.M)]) if crossings.size else s
        z = z if abs(v[z]) <= abs(v[z - 1]) else z - 1
        count = history * self.M + (s - z) % self.M
        self.runner = loop.element.runner(h, (history + 64) * self.M, variant=orbit.variant, memory="compressed")
        w_prev = 0.0
        for j in range(count):  # the orbit's input, open loop: the memory's history
            w_prev = self.runner.step(float(v[(z + j) % self.M]))
        self.objects = list(_reachable(self.runner, set()))
        self.saved = [(o, {k: (x.copy() if isinstance(x, np.ndarray) else list(x) if isinstance(x, list) else x)
                           for k, x in vars(o).items()}) for o in self.objects]
        # the coordinates: (object, attribute, index or None) and the memories' rates
        self.coordinates, rates = [], []
        for o in self.objects:
            if isinstance(o, Stepper):
                self.coordinates += [(o, name, None) for name in _STEPPER_STATES]
            elif isinstance(o, CompressedMemory):
                mu = -np.log(o.E) / h
                rates.append(mu[1:])
                for name in ("H", "K"):
                    self.coordinates += [(o, name, i) for i in range(1, o.E.size)]  # not the lumped rate-0 node
                self.coordinates += [(o, name, i) for name in ("ring", "ring_slope")
                                     for i in range(getattr(o, name).size)]
                self.kernel_error = max(getattr(self, "kernel_error", 0.0), float(o.kernel_error))
            elif isinstance(o, StreamingLowPass) and o.order == 1:
                self.coordinates += [(o, "y", None), (o, "x", None)]
        self.rates = np.concatenate(rates) if rates else np.zeros(0)
        self.coordinates.sort(key=lambda c: isinstance(c[0], CompressedMemory))  # the loop's own states first
        self.kernel_error = getattr(self, "kernel_error", 0.0)
        # the loop's recurrence over one period from t_s = s*h
        A, B = loop.A, loop.B
        nx, m = A.shape[0], B.shape[1]
        Mexp = np.zeros((nx + 2 * m, nx + 2 * m))
        Mexp[:nx, :nx], Mexp[:nx, nx:nx + m], Mexp[nx:nx + m, nx + m:] = A * h, B * h, np.eye(m)
        E = expm(Mexp)
        self.Phi, Gam, Lam = E[:nx, :nx], E[:nx, nx:nx + m], E[:nx, nx + m:] * h
        IN, vi = loop.IN, loop.OUT["v"]
        tt = s * h + np.arange(-1, self.M + 2) * h
        drive = orbit.amplitude * np.sin(w * tt)
        inputs = np.zeros((tt.size, m))
        inputs[:, IN[orbit.source]] = drive
        if orbit.source == "r":
            inputs[1:-1, IN["rdot"]] = (drive[2:] - drive[:-2]) / (2 * h)  # as Loop.simulate: the mean slope
        inputs = inputs[1:-1]
        slopes = np.zeros_like(inputs)
        slopes[:-1] = np.diff(inputs, axis=0) / h
        self.known_x = inputs @ Gam.T + slopes @ Lam.T
        self.z_v = inputs @ loop.Dz[vi]
        self.c_v, self.g_w, self.l_w = loop.Cz[vi], Gam[:, IN["w"]], Lam[:, IN["w"]] / h
        self.base = np.concatenate([orbit._linear_state(s * h), [w_prev], self._read()])
        # each linear state's swing on the orbit: its difference step (the states' sizes differ by decades)
        swing = np.max(np.abs([orbit._linear_state(tk) for tk in np.arange(16) * (T / 16)]), axis=0)
        self.swing = np.maximum(swing, 1e-9 * max(float(np.max(swing)), 1e-300))
        self.nx = nx
        # the loop's own states: the linear parts, the element's output, the steppers' last sample, the filters'
        self.loop_states = nx + 1 + sum(1 for o, _, i in self.coordinates if not isinstance(o, CompressedMemory))

    def _restore(self) -> None:
        for o, saved in self.saved:
            for k, x in saved.items():
                cur = o.__dict__.get(k)
                if isinstance(x, np.ndarray) and isinstance(cur, np.ndarray) and cur.shape == x.shape:
                    cur[...] = x
                elif isinstance(x, (np.ndarray, list)):
                    o.__dict__[k] = x.copy()
                else:
                    o.__dict__[k] = x

    def _read(self) -> np.ndarray:
        return np.array([float(getattr(o, name)) if i is None else float(getattr(o, name)[i])
                         for o, name, i in self.coordinates])

    def _write(self, values: np.ndarray) -> None:
        for (o, name, i), x in zip(self.coordinates, values):
            if i is None:
                setattr(o, name, float(x))
            else:
                getattr(o, name)[i] = x

    def __call__(self, z: np.ndarray, periods: int = 1) -> np.ndarray:
        """The state after ``periods`` periods from ``z`` (the runner restored, then set to ``z``)."""
        self._restore()
        self._write(z[self.nx + 1:])
        x, w_prev = z[:self.nx].copy(), float(z[self.nx])
        step, Phi, KX, zv, cv, gw, lw = self.runner.step, self.Phi, self.known_x, self.z_v, self.c_v, self.g_w, self.l_w
        for _ in range(periods):
            for j in range(self.M):
                wj = step(float(cv @ x) + zv[j])
                x = Phi @ x + KX[j] + gw * wj + lw * (wj - w_prev)
                w_prev = wj
        return np.concatenate([x, [w_prev], self._read()])

    def jacobian(self, delta: float) -> np.ndarray:
        """Central differences of the period map at the orbit, each coordinate's step relative to its group's size."""
        z0 = self.base
        groups = np.arange(z0.size, dtype=float)
        for o in self.objects:  # a memory's states share one scale
            if isinstance(o, CompressedMemory):
                idx = [self.nx + 1 + i for i, c in enumerate(self.coordinates) if c[0] is o]
                groups[idx] = -1 - len(groups)
        size = np.empty(z0.size)
        for g in np.unique(groups):
            sel = groups == g
            size[sel] = delta * max(float(np.max(np.abs(z0[sel]))), 1e-300)
        size[:self.nx] = delta * self.swing
        self.size = size
        J = np.empty((z0.size, z0.size))
        for i in range(z0.size):
            dz = np.zeros(z0.size)
            dz[i] = size[i]
            J[:, i] = (self(z0 + dz) - self(z0 - dz)) / (2 * size[i])
        return J


@dataclass
class OrbitStability:
    """:meth:`PeriodicOrbit.stability`: whether the orbit attracts, from the multipliers of its period map.

    ``multipliers``: every eigenvalue of the period map's Jacobian, largest magnitude first. For an
    element with fractional memory (compressed: :class:`_CompressedPeriodMap`) they are split into
    ``memory`` (two next to each bare memory mode ``exp(-mu_i*T)`` of the compressed kernel's
    exponentials, which lie in (0, 1) and crowd towards 1, the memory's algebraic forgetting, and
    the local window's, next to 0: assigned by least total distance, :func:`_memory_multipliers`) and
    ``loop`` (the ones left over, as many as the loop has states: its own modes, coupled through the
    element).
    ``largest``: the largest ``|mu|`` of the loop multipliers and of any memory multiplier
    outside the unit circle; ``verdict``: ``"attracting"`` when it is below ``1 - margin``,
    ``"unstable"`` above ``1 + margin``, ``"marginal"`` between, with ``margin`` the error bound
    of the route (the differences' error, and for memory the kernel's relative error
    ``kernel_error`` and the missing history's ``history_error``). ``approach``: where checked,
    the ratio per period of the distance between two trajectories of the nonlinear period map
    started on the orbit and next to it along the dominant loop multiplier's eigenvector (it
    tends to that multiplier's magnitude); ``dimension``: the map's state size.

    Examples
    --------
    >>> import control as ct
    >>> from higsym import HIGS
    >>> from higsym.loop import Loop
    >>> s = ct.tf("s")
    >>> st = Loop(1 / (s * (s + 1)), HIGS(1, 2), pre=2.0).periodic_orbit(0.5, all_starts=False).stability()
    >>> st.verdict, bool(st.largest < 1)
    ('attracting', True)
    """

    multipliers: np.ndarray
    loop: np.ndarray
    memory: np.ndarray
    largest: float
    verdict: str
    margin: float
    kernel_error: float = 0.0
    history_error: float = 0.0
    approach: float = math.nan
    dimension: int = 0
    seconds: float = 0.0

    @property
    def stable(self) -> bool:
        """Whether the orbit attracts (``verdict == "attracting"``)."""
        return self.verdict == "attracting"

    def __repr__(self) -> str:
        lead = complex(self.multipliers[0]) if len(self.multipliers) else complex(math.nan)
        errors = f"kernel_error {self.kernel_error:.2g}, history_error {self.history_error:.2g}, " \
            if self.kernel_error or self.history_error else ""
        return (f"OrbitStability({self.verdict}: largest |mu| {self.largest:.6g} (margin {self.margin:.2g}), "
                f"leading multiplier {lead:.6g};\n"
                f"  {len(self.multipliers)} multipliers ({len(self.loop)} loop, {len(self.memory)} memory), dimension "
                f"{self.dimension}, {errors}approach {self.approach:.4g}; {self.seconds:.3g} s)")


# --- the orbit -----------------------------------------------------------------------------------

def _linear_state_on_orbit(loop, harmonics: dict, base: float, drive_harmonic: int, source: str, amplitude: float,
                           every_harmonic: bool, t0: float) -> np.ndarray:
    """The linear parts' state at ``t0`` on an orbit of base frequency ``base`` (harmonics ``harmonics`` of
    ``base``, the drive ``amplitude*sin`` at harmonic ``drive_harmonic``): ``X_k = (j*k*base - A)^-1 B U_k``
    over the odd harmonics or, with ``every_harmonic``, over all of them plus the mean state (``A x + B u = 0``
    with the loop's signals' means). :class:`PeriodicOrbit` (``drive_harmonic = 1``) and the subharmonic
    orbits of :mod:`higsym.bifurcation` (``base = omega/k``, the drive at harmonic ``k``) share it."""
    H = harmonics
    k = np.arange(H["e"].size)
    sel = k[((k % 2 == 1) | bool(every_harmonic)) & (k < k[-1]) & (k > 0)]
    IN = loop.IN
    x = np.zeros(loop.nx)
    if not loop.nx:
        return x
    U = np.zeros((loop.B.shape[1], sel.size), dtype=complex)
    R = np.zeros(k.size, dtype=complex)
    D = np.zeros(k.size, dtype=complex)
    (R if source == "r" else D)[drive_harmonic] = amplitude / 2j
    U[IN["r"]], U[IN["d"]], U[IN["rdot"]], U[IN["w"]] = R[sel], D[sel], 1j * sel * base * R[sel], H["w"][sel]
    X = np.stack([np.linalg.solve(1j * kk * base * np.eye(loop.nx) - loop.A, loop.B @ U[:, i])
                  for i, kk in enumerate(sel)], axis=1)
    x = 2 * np.real(X @ np.exp(1j * sel * base * t0))
    if every_harmonic:  # the mean state: A x + B u = 0 with the loop's signals' means
        u0 = np.zeros(loop.B.shape[1])
        u0[IN["w"]] = H["w"][0].real
        o = loop.OUT
        rows = [o[name] for name in ("e", "v", "u", "y")]
        z0 = np.array([H[name][0].real for name in ("e", "v", "u", "y")])
        lhs = np.vstack([loop.A, loop.Cz[rows]])
        rhs = np.concatenate([-loop.B @ u0, z0 - loop.Dz[rows] @ u0])
        x += np.linalg.lstsq(lhs, rhs, rcond=None)[0]
    return x


def _difference_steps(z0: np.ndarray, nx: int, linear_state, period: float, w: np.ndarray, delta: float) -> np.ndarray:
    """The central-difference steps of a period map's states: ``delta`` times each state's own swing on the
    orbit (the linear parts' from ``linear_state`` at 16 points of ``period``; the element's relative to its
    output ``w``'s). The PID loop's states differ by nine decades (swings 1e-7 to 77): one step of ``delta``
    times the largest state moved the smallest by hundreds of their swings, out of the linear range (alpha = 1,
    75.157 rad/s: a leading multiplier 0.9256 instead of 0.9471, which a simulation started along its
    eigenvector decays at)."""
    scale = np.abs(np.asarray(z0, dtype=float))
    if nx:
        scale[:nx] = np.max(np.abs([linear_state(tk) for tk in np.arange(16) * (period / 16)]), axis=0)
    scale[nx:] = np.maximum(scale[nx:], float(np.max(np.abs(w))))
    return delta * np.maximum(scale, 1e-9 * max(float(np.max(scale)), 1e-300))


def _period_map_multipliers(period_map, z0: np.ndarray, size: np.ndarray) -> np.ndarray:
    """The eigenvalues of ``period_map``'s Jacobian at ``z0`` (central differences of steps ``size``), largest
    magnitude first."""
    J = np.empty((z0.size, z0.size))
    for i in range(z0.size):
        dz = np.zeros(z0.size)
        dz[i] = size[i]
        J[:, i] = (period_map(z0 + dz) - period_map(z0 - dz)) / (2 * size[i])
    mu = np.linalg.eigvals(J)
    return mu[np.argsort(-np.abs(mu))]


@dataclass
class PeriodicOrbit:
    """One period of the loop's periodic steady state for ``amplitude*sin(omega*t)`` in ``source``.

    ``harmonics[name][k]`` are the two-sided Fourier coefficients (``x(t) = sum_k X_k
    exp(j k omega t)``) of ``e, y, u, v, w`` for ``k = 0..samples/2``; :meth:`hosidf` gives
    them in the convention of docs/conventions.md. ``t`` samples one period, ``signals`` the
    band-limited signals of the harmonics there; ``mode`` and ``core_output`` are the simulated
    mode and output of the element's core (the fractional-order HIGS inside an architecture).

    Examples
    --------
    >>> import control as ct
    >>> from higsym import HIGS
    >>> from higsym.loop import Loop
    >>> s = ct.tf("s")
    >>> orbit = Loop(1 / (s * (s + 1)), HIGS(1, 2), pre=2.0).periodic_orbit(0.5)
    >>> S = orbit.hosidf("e", [1, 3])
    >>> S.shape, bool(orbit.rms("e") > 0)
    ((2,), True)
    """

    loop: Any = field(repr=False)
    omega: float
    source: str
    amplitude: float
    variant: str
    samples: int
    harmonics: dict = field(repr=False)
    t: np.ndarray = field(repr=False)
    signals: dict = field(repr=False)
    mode: np.ndarray = field(repr=False)
    core_output: np.ndarray | None = field(default=None, repr=False)
    start: str = "df"
    iterations: int = 0
    residual: float = 0.0
    history: list = field(default_factory=list, repr=False)
    alternatives: list = field(default_factory=list, repr=False)
    tried: dict = field(default_factory=dict, repr=False)
    symmetry_defect: float = 0.0
    switches_per_period: int = 0
    periodic_map: Any = field(default=None, repr=False)
    half_wave_symmetric: bool = True
    notes: list = field(default_factory=list, repr=False)

    def mean(self, signal: str = "e") -> float:
        """The mean of ``signal`` over the period over ``amplitude`` (``S_0`` for ``e``, docs/conventions.md;
        0 on a half-wave symmetric orbit)."""
        _params.check_choice("signal", signal, self.harmonics)
        return float(self.harmonics[signal][0].real / self.amplitude)

    def hosidf(self, signal: str = "e", n: Any = 1) -> np.ndarray:
        """``(b_n + 1j*a_n)/amplitude`` of ``signal`` (``"e"``: ``S_n`` for ``source="r"``); even ``n`` are 0
        on a half-wave symmetric orbit (the mean, ``n = 0``, is :meth:`mean`)."""
        _params.check_choice("signal", signal, self.harmonics)
        ns = np.asarray(n)
        if np.any(ns < 1) or np.any(ns > self.samples // 4):
            raise ValueError(f"n must be in [1, samples/4 = {self.samples // 4}] (what {self.samples} samples per "
                             f"period resolve); got {n!r}")
        return 2j * self.harmonics[signal][ns] / self.amplitude

    def rms(self, signal: str = "e") -> float:
        """The RMS of ``signal`` over the period, from its harmonics (Parseval)."""
        X = self.harmonics[signal]
        return float(np.sqrt(abs(X[0]) ** 2 + 2 * np.sum(np.abs(X[1:]) ** 2)))

    def state(self, index: int = 0) -> tuple[np.ndarray, dict]:
        """The loop's state on the orbit at ``t[index]``: the linear parts' states (from the
        harmonics, ``X_k = (j*k*omega - A)^-1 B U_k``) and the element's (core and filter output),
        as :meth:`~higsym.loop.Loop.simulate` takes them (``x0``, ``element_state``)."""
        return self._linear_state(float(self.t[index])), self.periodic_map.state_at(index, self.harmonics["v"],
                                                                                   self.harmonics["w"])

    def _linear_state(self, t0: float) -> np.ndarray:
        """The linear parts' state on the orbit at time ``t0`` (:meth:`state`)."""
        return _linear_state_on_orbit(self.loop, self.harmonics, self.omega, 1, self.source, self.amplitude,
                                      not self.half_wave_symmetric, t0)

    def stability(self, steps_per_period: int | None = None, delta: float = 1e-6, history: int = 200,
                  check_periods: int = 0) -> OrbitStability:
        """Whether the orbit attracts: the multipliers of its period map (:class:`OrbitStability`).

        Without fractional memory: :meth:`floquet_multipliers` (default 2000 steps per period).
        With it (``0 < alpha < 1``, in the core or a filter): the loop with its memories
        compressed into sums of exponentials (:mod:`higsym.timedomain.memory`) is a
        finite-dimensional switched system; its period map (``steps_per_period``, default 1000,
        brought onto the orbit by ``history`` periods of the orbit's input) is differentiated by
        central differences in every state, the memories' exponentials included. The multipliers
        that are the memory's own modes (``memory``) are set apart from the loop's (``loop``, by
        counting: each exponential has two, the rest are the loop's, :func:`_memory_multipliers`);
        the error bound ``margin`` is ``max(100*delta, kernel_error, history**(alpha - 2))``.
        ``check_periods > 0`` also iterates the nonlinear map that many periods from the orbit and
        from next to it along the dominant loop multiplier's eigenvector (one difference step a
        coordinate at most) and measures their distance's ratio per period (``approach``), the check
        of the linearization against the nonlinear loop.

        Examples
        --------
        >>> from higsym.loop import pid_loop
        >>> orbit = pid_loop(0.68).periodic_orbit(1000.0, all_starts=False)
        >>> st = orbit.stability(steps_per_period=100, history=20)
        >>> st.verdict, st.dimension > 100, bool(st.largest < 1)
        ('attracting', True, True)
        """
        t0 = time.perf_counter()
        if not self.loop.has_memory():
            mu = self.floquet_multipliers(2000 if steps_per_period is None else steps_per_period, delta)
            margin = 100 * delta
            largest = float(np.max(np.abs(mu))) if mu.size else 0.0
            return OrbitStability(mu, mu, mu[:0], largest, _verdict(largest, margin), margin, dimension=mu.size,
                                  seconds=time.perf_counter() - t0)
        M = _params.check_integer("steps_per_period", 1000 if steps_per_period is None else steps_per_period, 16)
        history = _params.check_integer("history", history, 4)
        least = math.ceil(2 * (2 * math.pi / self.omega) * self.loop.fastest_rate())
        if M < least:
            raise ValueError(f"steps_per_period must resolve the loop's fastest pole (step times |lambda| <= 0.5): "
                             f"at least {least}; got {M}")
        pm = _CompressedPeriodMap(self, M, history)
        J = pm.jacobian(delta)
        mu, vecs = np.linalg.eig(J)
        order = np.argsort(-np.abs(mu))
        mu, vecs = mu[order], vecs[:, order]
        alpha = min((float(o.nu) for o in pm.objects if isinstance(o, CompressedMemory)), default=1.0)
        # the missing history's relative error: history**(alpha - 2) for an input without a mean; an orbit with one
        # (not half-wave symmetric) misses its mean's past too, which decays only as history**(alpha - 1)
        # (docs/orbits.md; higsym.bifurcation.check_on_orbit sets that past exactly)
        history_error = float(history ** (alpha - (2 if self.half_wave_symmetric else 1)))
        margin = max(100 * delta, pm.kernel_error)
        own = _memory_multipliers(mu, np.exp(-pm.rates * (2 * math.pi / self.omega)), mu.size - pm.loop_states,
                                  margin)
        loop_mu, memory_mu = mu[~own], mu[own]
        largest = float(np.max(np.abs(mu))) if mu.size else 0.0
        largest_loop = float(np.max(np.abs(loop_mu))) if loop_mu.size else 0.0
        verdict = "unstable" if largest > 1 + margin else _verdict(largest_loop, margin)
        result = OrbitStability(mu, loop_mu, memory_mu, largest_loop if verdict != "unstable" else largest, verdict,
                                margin, kernel_error=pm.kernel_error, history_error=history_error, dimension=mu.size)
        if check_periods:  # the nonlinear map from next to the orbit along the leading loop multiplier's eigenvector
            lead = np.flatnonzero(~own)
            vec = np.real(vecs[:, lead[0]]) if lead.size else np.ones(mu.size)
            dz = vec / max(float(np.max(np.abs(vec) / pm.size)), 1e-300)  # at most one difference step a coordinate
            a, b = pm(pm.base, int(check_periods)), pm(pm.base + dz, int(check_periods))
            d = float(np.linalg.norm((b - a) / pm.size) / np.linalg.norm(dz / pm.size))
            result.approach = d ** (1 / int(check_periods))
        result.seconds = time.perf_counter() - t0
        return result

    def floquet_multipliers(self, steps_per_period: int = 2000, delta: float = 1e-6) -> np.ndarray:
        """The orbit's Floquet multipliers, largest magnitude first: eigenvalues of the period map.

        The period map of the loop (:meth:`~higsym.loop.Loop.simulate` over one period from the
        orbit's :meth:`state` in the middle of an integrator stretch, ``steps_per_period`` steps) is
        differentiated by central differences of size ``delta`` (relative to each state's swing on
        the orbit; the element's states relative to its output's) in every state (linear parts, the
        core's output, the filter's). The orbit is locally
        asymptotically stable when all have magnitude below 1. A reset element's resets are located inside
        the steps and the loop's step is split at each (:meth:`~higsym.loop.Loop.simulate`), so a
        perturbation moves the reset times and the map's Jacobian has the saltation terms: the monodromy of
        the event-located loop (docs/reset.md: at 2000 steps per period the leading multipliers within
        ``1e-3`` of it, their magnitude ``1e-5``, first order in the step). For elements with fractional memory
        the memory is compressed into exponentials and the multipliers are those of that
        finite-dimensional system (:meth:`stability`, which also sets the memory's own modes apart).
        """
        loop = self.loop
        if loop.has_memory():
            return self.stability(min(steps_per_period, 1000), delta).multipliers
        index = self._integrator_midpoint()
        x0, st0 = self.state(index)
        keys = list(st0)
        z0 = np.concatenate([x0, [st0[key] for key in keys]])
        T = 2 * math.pi / self.omega
        t = self.t[index] + np.arange(steps_per_period + 1) * (T / steps_per_period)
        drive = {self.source: self.amplitude * np.sin(self.omega * t)}

        def period_map(z):
            state = dict(st0)
            state.update({key: float(z[loop.nx + i]) for i, key in enumerate(keys)})
            with warnings.catch_warnings():  # one period is too short a record to judge divergence by
                warnings.simplefilter("ignore", RuntimeWarning)
                res = loop.simulate(t, variant=self.variant, element_state=state, x0=z[:loop.nx], **drive)
            xf, sf = res.final_state
            return np.concatenate([xf, [sf[key] for key in keys]])

        self.size = size = _difference_steps(z0, loop.nx, self._linear_state, T, self.signals["w"], delta)
        return _period_map_multipliers(period_map, z0, size)

    def _integrator_midpoint(self) -> int:
        """The sample in the middle of the longest integrator stretch (the output inside the sector there)."""
        integ = np.concatenate([self.mode == 1, [False]])
        best, start, best_at = 0, None, 0
        for i, flag in enumerate(integ):
            if flag and start is None:
                start = i
            elif not flag and start is not None:
                if i - start > best:
                    best, best_at = i - start, (start + i) // 2
                start = None
        return best_at

    def plot(self, ax=None) -> np.ndarray:
        """``e`` and ``y`` against the reference or disturbance, the element's ``v`` and ``w``, its mode (3 Axes)."""
        a0, a1, a2 = axes = new_axes(ax, 3, figsize=(7, 6), sharex=True, gridspec_kw={"height_ratios": [3, 2, 1]})
        tt = self.t * self.omega / (2 * math.pi)
        src = self.amplitude * np.sin(self.omega * self.t)
        a0.plot(tt, src, color="0.5", lw=1, label=rf"${self.source}$")
        a0.plot(tt, self.signals["y"], color="C0", label=r"$y$")
        a0.plot(tt, self.signals["e"], color="C3", label=r"$e$")
        a0.legend(fontsize=8)
        a0.set_ylabel(r"$y$, $e$")
        a1.plot(tt, self.signals["v"], color="0.5", lw=1, label=r"$v$ (element input)")
        a1.plot(tt, self.signals["w"], color="C1", label=r"$w$ (element output)")
        a1.legend(fontsize=8)
        a1.set_ylabel(r"$v$, $w$")
        a2.step(tt, self.mode, where="post", color="C2")
        a2.set_yticks([1, 2, 3], [r"$\mathcal{F}_1$", r"$\mathcal{F}_2$", r"$\mathcal{F}_3$"])
        a2.set_ylabel("mode")
        a2.set_xlabel(r"$\omega t/2\pi$ (periods)")
        a0.set_title(rf"periodic orbit at $\omega = {self.omega:.4g}$ rad/s", fontsize=10)
        return axes


#: CPU seconds Newton's iterations may spend in the orbit search at one frequency (``budget=`` of
#: :func:`periodic_orbit`); the orbits of the paper's sweeps take 0.02 to 1 s each (benchmarks/orbit.py --search)
BUDGET = 3.0


def _tried_text(tried: dict, tol: float) -> str:
    """The starts tried, for :class:`OrbitError`: each one's residual history and why Newton stopped."""
    parts = []
    for how, v in tried.items():
        if "history" not in v:
            parts.append(f"{how}: {v.get('note', 'not tried')}")
            continue
        h = v["history"]
        shown = ", ".join(f"{x:.2g}" for x in (h if len(h) <= 8 else h[:3] + h[-4:]))
        parts.append(f"{how}: residual {v['residual']:.3g} after {v['iterations']} iterations ({shown}"
                     f"{'' if len(h) <= 8 else ', elided'}; {v['note'] or 'stopped'})")
    best = min((v["residual"] for v in tried.values() if "history" in v), default=math.inf)
    if best <= 100 * tol:
        parts.append(f"the closest start reached {best:.2g}: within 100 times the tolerance, where the element's "
                     "periodic map itself is this uncertain (its rounding grows with the switches per period; "
                     "docs/orbits.md, Low frequencies): an orbit is likely there, not certified")
    return "; ".join(parts)


def _not_odd_text(loop, omega: float, defect: float | None) -> str:
    shown = "it says so" if defect is None else (f"its output at a half-wave antisymmetric input has a mean or even "
                                                 f"harmonics of {defect:.3g} of its odd ones")
    return (f"symmetry='half-wave' needs an odd element (w(-v) = -w(v)), and {loop.element!r} is not odd at omega = "
            f"{omega}: {shown}; use symmetry='auto' or 'none' (every harmonic, the mean and the even ones included)")


def _cpu_text(clock: _Clock) -> str:
    if clock.budget is None:
        return f"Newton {clock.used:.1f} CPU-s, no budget"
    return f"Newton {clock.used:.1f} of a budget of {clock.budget:g} CPU-s" + (" (spent)" if clock.spent() else "")


@_with_blas_threads
def periodic_orbit(loop, omega: float, source: str = "r", amplitude: float = 1.0, samples: int = 2048,
                   variant: str = "paper", starts: Any = ("df", "gain", "integrator"), tol: float = TOL,
                   max_iterations: int = MAX_ITERATIONS, fallback: bool = True, all_starts: bool = True,
                   symmetry: str = "auto", budget: float | None = BUDGET) -> PeriodicOrbit:
    """The periodic orbit of ``loop`` for ``amplitude*sin(omega*t)`` in ``source`` (module docstring).

    Parameters
    ----------
    loop : Loop
    omega : float
        Frequency in rad/s, ``> 0``.
    source : {"r", "d"}
        The reference or the input disturbance.
    amplitude : float
        ``> 0``; the element is homogeneous, so the normalized harmonics do not depend on it.
    samples : int
        Samples per period of the element's simulation (a multiple of 4, at least 64); the
        harmonics up to ``samples/4`` are resolved.
    variant : {"paper", "projection"}
    starts : sequence of {"df", "gain", "integrator", "simulation"} or PeriodicOrbit
        The first guesses iterated; the first that converges is the orbit returned, the
        distinct others are in ``alternatives``. ``"simulation"``: the last period of the loop
        simulated from rest for :data:`SETTLE_PERIODS` periods. A :class:`PeriodicOrbit` (at a
        nearby frequency, same ``samples``) starts from its harmonics.
    all_starts : bool
        Iterate every start (the uniqueness check; default) or stop at the first that converges.
    fallback : bool
        When no start converges: try ``"simulation"`` (and, with ``symmetry="half-wave"``,
        continuation from the describing-function problem, the harmonics fed back gradually:
        slow) before giving up or, with ``symmetry="auto"``, looking for an orbit without
        half-wave symmetry; last (``symmetry`` ``"auto"`` or ``"none"``), both from a
        simulation at a four times finer step (:data:`FINE_STEP`).
    symmetry : {"auto", "half-wave", "none"}
        ``"half-wave"``: only half-wave symmetric orbits (odd harmonics; the element is odd and
        the drive antisymmetric); ``"none"``: every harmonic, the mean and the even ones
        included, from a simulation of :data:`ASYMMETRIC_SETTLE_PERIODS` periods (and
        asymmetric ``PeriodicOrbit`` starts); ``"auto"`` (default): the symmetric search, then,
        where no start converges, the one without symmetry. An orbit without half-wave symmetry
        has ``half_wave_symmetric=False``, a note in ``notes``, and its mirror image
        ``v(t + T/2) = -v(t)`` as ``alternatives[0]`` (docs/orbits.md: the PID loop's transition band).
    tol : float
        Newton stops at ``max|R_k| <= tol*|V_1|``.
    budget : float or None
        CPU seconds (``time.process_time``) Newton's iterations may spend in the search before it
        gives up (default :data:`BUDGET`, ``None``: no limit; :class:`_Clock`: a start's first
        evaluation, where compiled kernels load, and the simulations that give starts, 0.1 to 1 s,
        are not charged): once spent, Newton stops at its next step and the starts not yet tried
        are skipped (listed as such in the error). Besides, each start gives
        up on evidence (:func:`_newton`: the residual not contracting, no descent, or
        :data:`JACOBIANS` Jacobians spent), so a frequency without an orbit is diagnosed in a few
        seconds. The budget only limits the search: an orbit found is the same with any budget
        (the tolerance decides it); a loaded machine may need a larger one.

    Raises
    ------
    OrbitError
        When no start converges: the message lists the starts and their last residuals.
    ValueError
        For a non-positive or non-finite ``omega`` or ``amplitude``, bad ``samples``,
        ``source``, ``variant`` or ``starts``, a singular loop at a harmonic.

    Examples
    --------
    >>> import control as ct
    >>> from higsym import HIGS
    >>> from higsym.loop import Loop
    >>> s = ct.tf("s")
    >>> loop = Loop(plant=1 / (s * (s + 1)), element=HIGS(omega_h=1, k_h=2), pre=2.0)
    >>> orbit = loop.periodic_orbit(0.5)
    >>> orbit.residual < 1e-12, len(orbit.alternatives)
    (True, 0)
    """
    w = _params.check_positive_scalar("omega", omega)
    a = _params.check_positive_scalar("amplitude", amplitude)
    _params.check_choice("source", source, SOURCES)
    samples = _params.check_integer("samples", samples, 64, multiple_of=4)
    _params.check_variant(variant)
    _params.check_choice("symmetry", symmetry, SYMMETRIES)
    starts = (starts,) if isinstance(starts, (str, PeriodicOrbit)) else tuple(starts)
    if not starts or any(not isinstance(s, PeriodicOrbit) and s not in STARTS for s in starts):
        raise ValueError(f"starts must be a non-empty sequence of {STARTS} or PeriodicOrbit objects; got {starts!r}")
    for how in starts:
        if isinstance(how, PeriodicOrbit) and how.samples != samples:
            raise ValueError(f"a PeriodicOrbit start must have samples = {samples}; got {how.samples}")
    element = loop.element.periodic(w, samples, variant)
    if budget is not None:
        budget = _params.check_positive_scalar("budget", budget)
    found, tried = [], {}
    t_start = time.perf_counter()
    clock = _Clock(budget)
    spent = clock.spent

    def attempt(lh, how, V0, continuation: bool = False, quick: bool = False):
        if lh.symmetric and not parity["odd"]:
            tried[how] = {"converged": False, "iterations": 0, "residual": math.nan,
                          "note": "not tried: the element is not odd (no half-wave symmetric orbit)"}
            return
        if V0 is None:
            tried[how] = {"converged": False, "iterations": 0, "residual": math.nan,
                          "note": "this element has no such linear mode"}
            return
        if spent():
            tried[how] = {"converged": False, "iterations": 0, "residual": math.nan,
                          "note": f"not tried: the budget of {budget:g} CPU-s was spent"}
            return
        info = {}
        V, W, history, ok, steps = _solve(element, lh, V0, tol, max_iterations, continuation, quick, clock, info)
        tried[how] = {"converged": ok, "iterations": steps, "residual": float(history[-1]), "history": history,
                      "note": info.get("reason", "")}
        if ok and lh.symmetric and parity["defect"] is not None and _even_defect(W) > ODD_BELOW:
            # an element not known to be odd: the orbit solved on the odd harmonics must have an output without a
            # mean and even harmonics, else it is no orbit (those were never balanced) and the element is not odd
            parity["odd"], parity["defect"] = False, _even_defect(W)
            tried[how].update(converged=False, note=f"the element's output on this half-wave symmetric solution "
                              f"has a mean or even harmonics ({parity['defect']:.3g} of its odd ones): the element "
                              "is not odd, this is no orbit")
            return
        if ok and not any(f[0] is lh and np.max(np.abs(V - f[2])) <= DISTINCT * abs(f[2][1]) for f in found):
            found.append((lh, how, V, W, history, steps))

    nonlinear = element.linear is None
    lh = _LoopHarmonics(loop, w, samples, source, a)
    odd, defect = _oddness(element, loop, lh)
    parity = {"odd": odd, "defect": defect}
    if not odd and symmetry == "half-wave":
        raise ValueError(_not_odd_text(loop, w, defect))
    if not odd:  # no half-wave symmetric orbit: every harmonic, as symmetry="none"
        symmetry = "none"
    auto = symmetry == "auto" and nonlinear and fallback and not all_starts  # Newton may give up early
    full = _LoopHarmonics(loop, w, samples, source, a, symmetric=False) if symmetry != "half-wave" and nonlinear \
        else None
    def given_orbits_on_every_harmonic():  # the orbits given as starts, on every harmonic (symmetry="none")
        for how in starts:
            if found and not all_starts:
                break
            if isinstance(how, PeriodicOrbit):
                attempt(full, f"orbit at omega = {how.omega:.6g} (all harmonics)",
                        how.harmonics["v"][full.odd] * (a / how.amplitude))

    def not_odd_after_all():  # a half-wave symmetric solution showed that the element is not odd
        nonlocal symmetry, auto
        if symmetry == "half-wave":
            raise ValueError(_not_odd_text(loop, w, parity["defect"]))
        found[:] = [f for f in found if not f[0].symmetric]
        symmetry, auto = "none", False
        given_orbits_on_every_harmonic()

    if symmetry == "none" and full is not None:
        given_orbits_on_every_harmonic()
    if symmetry != "none" or not nonlinear:
        for how in starts:
            if found and not all_starts:
                break
            if isinstance(how, PeriodicOrbit):  # an orbit at a nearby frequency (a sweep's continuation)
                if how.half_wave_symmetric:
                    attempt(lh, f"orbit at omega = {how.omega:.6g}", how.harmonics["v"][lh.odd] * (a / how.amplitude),
                            quick=auto)
                elif full is not None:
                    attempt(full, f"orbit at omega = {how.omega:.6g} (all harmonics)",
                            how.harmonics["v"][full.odd] * (a / how.amplitude), quick=auto)
            elif how == "simulation":
                attempt(lh, how, None if spent() else _simulated_start(loop, lh, element, SETTLE_PERIODS)[lh.odd],
                        quick=auto)
            else:
                attempt(lh, how, _start(loop, lh, element, how), quick=auto)
        if not parity["odd"]:
            not_odd_after_all()
    if not found and fallback and symmetry == "half-wave":  # the loop's own transient, then continuation (slow)
        if "simulation" not in tried and not spent():
            attempt(lh, "simulation", _simulated_start(loop, lh, element, SETTLE_PERIODS)[lh.odd])
        if not found:
            attempt(lh, "df, continued", _start(loop, lh, element, "df"), continuation=True)
        if not parity["odd"]:
            not_odd_after_all()
    if not found and full is not None and (fallback or symmetry == "none") and (symmetry == "none" or not spent()):
        # a long transient from rest: is it half-wave symmetric? Newton on that structure first, then on the other.
        # No quick give-up here (nothing follows but the error): the evidence of _newton (no contraction over three
        # steps, the Jacobians spent) and the budget bound them; the PID loop at alpha = 1, 85.39 rad/s, converges
        # from there in 7 steps after 3 slow ones
        Vs = _simulated_start(loop, full, element, ASYMMETRIC_SETTLE_PERIODS)
        if symmetry == "auto":
            attempt(lh, f"simulation ({ASYMMETRIC_SETTLE_PERIODS} periods)", Vs[lh.odd])
        if not found:
            attempt(full, f"simulation ({ASYMMETRIC_SETTLE_PERIODS} periods, all harmonics)", Vs[full.odd])
        if not found and (symmetry == "none" or not spent()):  # the same at a four times finer step
            T = 2 * math.pi / w
            M = min(max(samples // 2, math.ceil(T * loop.fastest_rate() / FINE_STEP)), 1 << 16)
            periods = max(4, min(ASYMMETRIC_SETTLE_PERIODS, FINE_STEPS // M))
            Vf = _simulated_start(loop, full, element, periods, FINE_STEP)
            name = f"simulation ({periods} periods, fine step"
            if symmetry == "auto":
                attempt(lh, name + ")", Vf[lh.odd])
            if not found:
                attempt(full, name + ", all harmonics)", Vf[full.odd])
    if not found:
        raise OrbitError(f"no periodic orbit found at omega = {w}: Newton on the harmonic balance did not reach "
                         f"max|R_k| <= {tol}*|V_1| from any start ({_tried_text(tried, tol)}; "
                         f"{time.perf_counter() - t_start:.1f} s, {_cpu_text(clock)})"
                         + _diagnosis(loop, w, source, a, variant, samples, symmetry))
    lh, how, V, W, history, steps = found[0]
    if not lh.symmetric and parity["odd"] and max(abs(V[0]), float(np.max(np.abs(V[2:-1:2])))) \
            <= SYMMETRIC_BELOW * abs(V[1]) and _even_defect(W) <= SYMMETRIC_BELOW:
        V, W = V.copy(), W.copy()  # every harmonic solved for, and the orbit is half-wave symmetric after all
        V[0::2], W[0::2] = 0.0, 0.0
        lh = _LoopHarmonics(loop, w, samples, source, a)
    if element.linear is None:
        element(V)  # leave the map at the orbit returned (its last simulation: core output, modes, state)
    last = element.last
    X = lh.signals(V, W)
    M = samples
    t = np.arange(M) * (2 * math.pi / w / M)
    signals = {name: np.fft.irfft(X[name] * M, n=M) for name in X}
    mode = np.full(M, 2, dtype=np.int8)
    core = None
    if last is not None:
        core, mode = last["w"], last["mode"]
    even = np.abs(np.concatenate([X["e"][:1], W[2::2]])) if not loop.is_linear else np.zeros(1)
    orbit = PeriodicOrbit(loop=loop, omega=w, source=source, amplitude=a, variant=variant, samples=M, harmonics=X,
                          t=t, signals=signals, mode=mode, core_output=core, start=how, iterations=steps,
                          residual=history[-1], history=history, tried=tried,
                          symmetry_defect=float(np.max(even) / max(abs(W[1]), 1e-300)),
                          switches_per_period=0 if last is None else last["switches"], periodic_map=element,
                          half_wave_symmetric=lh.symmetric)
    alternatives = [lh_b.signals(Vb, Wb) for lh_b, _, Vb, Wb, *_ in found[1:]]
    if not lh.symmetric and not parity["odd"]:
        shown = "" if parity["defect"] is None else f" (its output at a half-wave antisymmetric input has a mean " \
            f"or even harmonics of {parity['defect']:.3g} of its odd ones)"
        orbit.notes.append(f"the element is not odd{shown}, so no half-wave symmetric orbit exists: every harmonic "
                           f"is solved for; mean of e = {X['e'][0].real / a:.3g}*amplitude, max |S_n| over even n = "
                           f"{np.max(np.abs(2 * X['e'][2:-1:2])) / a:.3g} (no mirror image: the loop is not odd)")
    elif not lh.symmetric:  # the mirror image -v(t + T/2) is an orbit too: the loop is odd, the drive antisymmetric
        flip = -((-1.0) ** lh.k)
        alternatives.insert(0, {name: flip * x for name, x in X.items()})
        orbit.notes.append(f"no half-wave symmetric orbit converged; this orbit has a mean and even harmonics (mean of "
                           f"e = {X['e'][0].real / a:.3g}*amplitude, max |S_n| over even n = "
                           f"{np.max(np.abs(2 * X['e'][2:-1:2])) / a:.3g}) and coexists with its mirror image "
                           "(alternatives[0]); see docs/orbits.md")
    orbit.alternatives = alternatives
    return orbit


# --- closed-loop HOSIDFs ---------------------------------------------------------------------------

BASES = ("incremental", "df")
#: what each signal's harmonics are called for each source (None: no conventional name)
NAMES = {"r": {"e": "S", "y": "T", "u": "CS"}, "d": {"e": "-PS", "y": "PS", "u": "-T"}}


def describing_function_prediction(loop, omega: float, source: str = "r", amplitude: float = 1.0,
                                   samples: int = 2048, base: str = "incremental", n_max: int = 101,
                                   variant: str = "paper") -> dict:
    """The closed-loop harmonics predicted from the open-loop HOSIDFs, without solving for the orbit.

    The fundamental is the describing-function loop, ``S_DF = 1/(1 + L_DF)``: the element's
    input is the sinusoid ``V_1 = F_1/(1 + G_1*N_1)``. Each odd harmonic ``n >= 3`` is generated
    by the element at that input, ``W_n = N_n(omega)*|V_1|*exp(j*n*phase(V_1))`` (in the two-sided
    normalization), and passed through the loop at ``n*omega`` with the element seen as the
    linear gain ``N_b``: ``V_n = -G_n*W_n/(1 + G_n*N_b)`` (the reset-control construction
    ``S_n = -L_n*S_bl(j*n*omega)*|S_1|*exp(j*n*phase(S_1))`` with the base-linear loop replaced by
    the element's gain at ``n*omega``). ``base="incremental"``: ``N_b`` is the element's
    incremental gain at ``n*omega`` along the describing-function input (the diagonal of the
    orbit solver's Jacobian); ``base="df"``: its describing function at ``n*omega``.

    Returns ``{"e", "y", "u"}``: normalized harmonics ``(b_n + 1j*a_n)/amplitude`` for odd
    ``n = 1..n_max``.

    Examples
    --------
    >>> import control as ct
    >>> from higsym.loop import Loop
    >>> s = ct.tf("s")
    >>> p = describing_function_prediction(Loop(1 / (s + 1), 2.0), 1.0, n_max=3)   # a linear loop: exact
    >>> bool(abs(p["e"][0] - 1 / (1 + 2 / (1 + 1j))) < 1e-12), bool(abs(p["e"][1]) < 1e-15)
    (True, True)
    """
    _params.check_choice("base", base, BASES)
    lh = _LoopHarmonics(loop, omega, samples, source, amplitude)
    o = lh.odd
    ns = np.arange(1, n_max + 1, 2)
    if ns[-1] > o[-1]:
        raise ValueError(f"n_max must be at most {o[-1]} with samples = {samples}; got {n_max}")
    idx = (ns - 1) // 2
    V = np.zeros(lh.k.size, dtype=complex)
    W = np.zeros_like(V)
    if loop.is_linear:
        pe = loop.element.periodic(omega, samples, variant)
        V[o] = lh.F / (1 + lh.G * pe.linear[o])
        W[o] = pe.linear[o] * V[o]
    else:
        N = np.asarray(loop.element.hosidf(ns, omega), dtype=complex)
        V1 = lh.F[0] / (1 + lh.G[0] * N[0])
        ehat = 2 * abs(V1)
        gen = -0.5j * N * ehat * (2j * V1 / ehat) ** ns if V1 else np.zeros(ns.size, dtype=complex)
        if base == "df":
            Nb = np.asarray(loop.element.describing_function(ns * omega), dtype=complex)
        else:
            pe = loop.element.periodic(omega, samples, variant)
            Vdf = np.zeros(lh.k.size, dtype=complex)
            Vdf[1] = V1
            pe(Vdf)
            Nb = np.diag(pe.jacobian(o[idx])[0]).copy()
        Gn = lh.G[idx]
        Vn = -Gn * gen / (1 + Gn * Nb)
        Vn[0], gen[0], Nb[0] = V1, N[0] * V1, 0.0
        V[o[idx]] = Vn
        W[o[idx]] = gen + Nb * Vn
    X = lh.signals(V, W)
    return {name: 2j * X[name][ns] / amplitude for name in ("e", "y", "u")}


@dataclass
class ClosedLoopHOSIDF:
    """Closed-loop HOSIDFs of a loop over frequency: ``e[i, j]`` is harmonic ``n[i]`` of the error at
    ``omega[j]``, normalized as ``(b_n + 1j*a_n)/amplitude`` (docs/conventions.md), likewise ``y``
    and ``u`` (the control effort).

    For ``source="r"`` these are ``S_n`` (:attr:`S`), ``T_n`` (:attr:`T`) and ``CS_n``
    (:attr:`CS`); for ``source="d"``, ``y`` is the process sensitivity ``PS_n`` (:attr:`PS`).
    ``*_df`` hold the prediction from the open-loop HOSIDFs
    (:func:`describing_function_prediction`; its first harmonic is ``S_DF = 1/(1 + L_DF)``).
    Frequencies where no orbit was found are NaN, their reasons (with a diagnosis) in ``failures``.
    ``symmetric[j]``: whether the orbit at ``omega[j]`` is half-wave symmetric; where it is not,
    ``mean[j]`` (``S_0``) and ``even[j]`` (the largest even ``|S_n|``, ``n <= n_max``) say by
    how much, and ``notes`` has the orbit's note (docs/conventions.md, docs/orbits.md).

    Figures of merit per frequency:

    * :attr:`sigma_2`: ``(sqrt(sum_n |S_n|^2) - |S_1|)/|S_1|``, how much the harmonics raise the
      RMS error above that of its first harmonic (the robustness factor of the reset-control
      literature);
    * :attr:`rms_excess_df`: ``sqrt(sum_n |S_n|^2)/|S_DF| - 1``, how much the exact RMS error
      exceeds the describing-function prediction;
    * :attr:`df_error`: ``|S_1 - S_DF|/|S_1|``; :attr:`prediction_error`: ``|S_n - S_n^pred|/|S_1|``.

    Examples
    --------
    >>> import control as ct
    >>> from higsym import HIGS
    >>> from higsym.loop import Loop
    >>> s = ct.tf("s")
    >>> r = Loop(1 / (s * (s + 1)), HIGS(1, 2), pre=2.0).closed_loop_hosidf([0.5, 1.0], n_max=5, progress=False)
    >>> r.n.tolist(), r.S.shape, bool(np.all(r.sigma_2 >= 0))
    ([1, 3, 5], (3, 2), True)
    """

    loop: Any = field(repr=False)
    source: str
    variant: str
    amplitude: float
    samples: int
    base: str
    omega: np.ndarray
    n: np.ndarray
    e: np.ndarray = field(repr=False)
    y: np.ndarray = field(repr=False)
    u: np.ndarray = field(repr=False)
    e_df: np.ndarray = field(repr=False)
    y_df: np.ndarray = field(repr=False)
    u_df: np.ndarray = field(repr=False)
    iterations: np.ndarray = field(repr=False)
    orbits_found: np.ndarray = field(repr=False)
    failures: dict = field(default_factory=dict)
    symmetric: np.ndarray | None = field(default=None, repr=False)
    mean: np.ndarray | None = field(default=None, repr=False)
    even: np.ndarray | None = field(default=None, repr=False)
    notes: dict = field(default_factory=dict, repr=False)
    stable: np.ndarray | None = field(default=None, repr=False)

    def _named(self, name: str, source: str) -> np.ndarray:
        if self.source != source:
            raise ValueError(f"{name} is defined for source={source!r}; these harmonics are for source="
                             f"{self.source!r} (use .e, .y, .u)")
        return {"S": self.e, "T": self.y, "CS": self.u, "PS": self.y}[name]

    @property
    def S(self) -> np.ndarray:
        return self._named("S", "r")

    @property
    def T(self) -> np.ndarray:
        return self._named("T", "r")

    @property
    def CS(self) -> np.ndarray:
        return self._named("CS", "r")

    @property
    def PS(self) -> np.ndarray:
        return self._named("PS", "d")

    @property
    def _e_total(self) -> np.ndarray:
        """``sqrt(sum_n |e_n|**2)`` per frequency: the error's harmonics taken together."""
        return np.sqrt(np.sum(np.abs(self.e) ** 2, axis=0))

    @property
    def sigma_2(self) -> np.ndarray:
        return (self._e_total - np.abs(self.e[0])) / np.abs(self.e[0])

    @property
    def rms_excess_df(self) -> np.ndarray:
        return self._e_total / np.abs(self.e_df[0]) - 1

    @property
    def df_error(self) -> np.ndarray:
        return np.abs(self.e[0] - self.e_df[0]) / np.abs(self.e[0])

    @property
    def prediction_error(self) -> np.ndarray:
        return np.abs(self.e - self.e_df) / np.abs(self.e[0])

    def _row(self, n: int) -> int:
        if n not in self.n:
            raise ValueError(f"n must be one of the computed harmonics (odd, 1..{int(self.n[-1])}); got {n!r}")
        return int(np.flatnonzero(self.n == n)[0])

    def signal(self, name: str) -> np.ndarray:
        return getattr(self, _params.check_choice("signal", name, ("e", "y", "u")))

    def plot(self, ax=None, n=(1, 3, 5), signal: str = "e", prediction: bool = True) -> np.ndarray:
        """Magnitude of the chosen harmonics against frequency, the prediction dashed beside each (one Axes)."""
        X, Xp = self.signal(signal), getattr(self, f"{signal}_df")
        result = new_axes(ax, 1, figsize=(6.4, 4))
        axes = result[0]
        sym = NAMES[self.source][signal]
        for i, k in enumerate(n):
            row = self._row(k)
            axes.loglog(self.omega, np.abs(X[row]), color=f"C{i}", label=rf"$|{sym}_{{{k}}}|$ (exact orbit)")
            if prediction:
                axes.loglog(self.omega, np.abs(Xp[row]), color=f"C{i}", ls="--", lw=1,
                            label=rf"$|{sym}_{{{k}}}|$ (from $N_n$, DF loop)")
        self._mark(axes, X[self._row(n[0])])
        axes.set_xlabel(r"$\omega$ (rad/s)")
        axes.set_ylabel(rf"$|{sym}_n(\omega)|$")
        axes.legend(fontsize=7)
        return result

    def _mark(self, axes, first: np.ndarray) -> None:
        """Markers on the first curve: orbits that are unstable, marginal, unverified or not half-wave
        symmetric; a grey line where no orbit was found."""
        stable = self.stable if self.stable is not None else np.full(self.omega.size, "unverified")
        symmetric = self.symmetric if self.symmetric is not None else np.ones(self.omega.size, dtype=bool)
        y = np.abs(first)
        for verdict, style in (("unstable", dict(marker="x", color="red", label="orbit unstable")),
                               ("marginal", dict(marker="^", color="orange", label="orbit marginal")),
                               ("unverified", dict(marker="o", mfc="none", color="0.4", ms=4,
                                                   label="stability not checked"))):
            at = stable == verdict
            if np.any(at):
                axes.plot(self.omega[at], y[at], ls="none", **style)
        asym = ~symmetric & np.isfinite(y)
        if np.any(asym):
            axes.plot(self.omega[asym], y[asym], ls="none", marker="s", mfc="none", color="C4", ms=7,
                      label="no half-wave symmetry")
        for j, x in enumerate(self.omega):
            if not np.isfinite(y[j]):
                axes.axvline(x, color="0.7", lw=0.8, ls=":", label="no orbit" if j == np.flatnonzero(~np.isfinite(y))[0]
                             else None)

    def to_table(self, signal: str = "e"):
        """A :class:`~higsym.tables.HarmonicTable` of one signal's harmonics (CSV, JSON, LaTeX, DataFrame)."""
        X = self.signal(signal)
        sym = NAMES[self.source][signal].lstrip("-")
        table = table_from_hosidf(self, list(self.omega), self.n, [X[:, j] for j in range(self.omega.size)],
                                  symbol=sym)
        table.metadata["convention"] = (f"{self.source} = amplitude*sin(omega*t); {signal} = sum_n a_n*cos(n*omega*t)"
                                        f" + b_n*sin(n*omega*t); {sym}_n = (b_n + 1j*a_n)/amplitude"
                                        + (" (with a minus sign: -PS for e, -T for u)"
                                           if NAMES[self.source][signal].startswith("-") else ""))
        return table

    @property
    def parameters(self) -> dict:
        return {"loop": repr(self.loop), "source": self.source, "variant": self.variant, "samples": self.samples}

    def to_frd(self, n: int = 1, signal: str = "e"):
        """Harmonic ``n`` of ``signal`` as a ``control.FrequencyResponseData`` (NaN frequencies dropped)."""
        import control

        X = self.signal(signal)[self._row(n)]
        ok = np.isfinite(X)
        return control.frd(X[ok], self.omega[ok], name=f"{NAMES[self.source][signal]}_{n}")


@_with_blas_threads
def _orbit_task(loop, omegas: list, options: dict) -> list:
    """Consecutive frequencies of :func:`closed_loop_hosidf`, each orbit started from its predecessor's
    (then from the describing function): per frequency ``(e, y, u, prediction, iterations, found, failure)``."""
    n_max, base = options["n_max"], options["base"]
    ns = np.arange(1, n_max + 1, 2)
    keys = ("source", "amplitude", "samples", "variant")
    out, previous = [], None
    for omega in omegas:
        pred = describing_function_prediction(loop, omega, base=base, n_max=n_max, **{k: options[k] for k in keys})
        starts = tuple(options["starts"]) if previous is None else (previous, *options["starts"])
        try:
            orbit = periodic_orbit(loop, omega, starts=starts, all_starts=options["all_starts"],
                                   symmetry=options["symmetry"], budget=options.get("budget", BUDGET),
                                   **{k: options[k] for k in keys})
        except OrbitError as exc:
            nan = np.full(ns.size, np.nan + 0j)
            out.append((nan, nan, nan, pred, 0, 0, str(exc), (True, math.nan, math.nan, None, "no orbit")))
            previous = None
            continue
        previous = orbit
        even = np.arange(2, n_max + 1, 2)
        verdict = "unverified"
        if options["stability"] is not None:
            try:
                verdict = orbit.stability(**options["stability"]).verdict
            except ValueError as exc:  # e.g. a period map that cannot resolve the loop's fastest pole
                orbit.notes.append(f"stability not checked: {exc}")
        shape = (orbit.half_wave_symmetric, orbit.mean("e"),
                 float(np.max(np.abs(orbit.hosidf("e", even)))) if even.size else 0.0,
                 "; ".join(orbit.notes) or None, verdict)
        out.append((orbit.hosidf("e", ns), orbit.hosidf("y", ns), orbit.hosidf("u", ns), pred, orbit.iterations,
                    1 + len(orbit.alternatives), None, shape))
    return out


def _warn_if_unstable_gain_mode(loop) -> None:
    """:class:`UnstableLoopWarning` when ``loop.gain_mode_poles()`` (:meth:`higsym.loop.Loop.gain_mode_poles`)
    has one in the open right half-plane (beyond rounding); nothing for a loop that has no such poles."""
    poles = loop.gain_mode_poles() if hasattr(loop, "gain_mode_poles") else None
    if poles is None or not len(poles):
        return
    poles = np.asarray(poles, dtype=complex)
    i = int(np.argmax(poles.real))
    if poles[i].real > 1e-9 * max(1.0, float(np.max(np.abs(poles)))):
        warnings.warn(f"the loop's linear part with the element at its gain mode has a pole at s = {poles[i]:.4g} "
                      f"(unstable): its closed-loop HOSIDFs describe orbits the loop need not reach; ask "
                      f"stability=True for each orbit's verdict", UnstableLoopWarning, stacklevel=3)


def closed_loop_hosidf(loop, omega: Any, n_max: int = 101, source: str = "r", amplitude: float = 1.0,
                       samples: int = 2048, variant: str = "paper", starts: Any = ("df",), base: str = "incremental",
                       executor: Any = "serial", progress: Any = None, chunk: int = 5,
                       all_starts: bool = False, symmetry: str = "auto", stability: Any = False,
                       budget: float | None = BUDGET) -> ClosedLoopHOSIDF:
    """The closed-loop HOSIDFs ``S_n``, ``T_n``, ``CS_n`` (odd ``n <= n_max``) of ``loop`` over ``omega``.

    One exact periodic orbit per frequency (:func:`periodic_orbit`), beside the prediction from
    the open-loop HOSIDFs (:func:`describing_function_prediction`). ``executor``: ``"serial"``
    (default), ``None`` (a process pool for the call) or any ``concurrent.futures.Executor``
    (``dask.distributed``'s ``client.get_executor()`` too); ``progress``: ``True`` for a tqdm
    bar, a callable called with ``(done, total)``, ``None`` for a bar when there are 10
    tasks or more and tqdm is installed, ``False`` for nothing. Each task takes ``chunk``
    consecutive frequencies and starts each orbit from the one before (continuation in
    frequency), then from the describing function; ``all_starts=True`` iterates every start at
    every frequency (``orbits_found`` then counts the distinct orbits). ``symmetry``: as in
    :func:`periodic_orbit`; where the orbit is not half-wave symmetric (``symmetric[j]`` False,
    its note in ``notes``), ``e``, ``y``, ``u`` still hold its odd harmonics, ``mean`` and
    ``even`` its mean ``S_0`` and largest even ``|S_n|``. A frequency without an orbit is NaN with
    its diagnosis (:func:`diagnose`) in ``failures``: never a NaN without a reason.
    ``stability``: ``False`` (default: ``stable[j]`` is ``"unverified"``), ``True`` or a dict of
    options for :meth:`PeriodicOrbit.stability` (with fractional memory about 3-10 s a frequency):
    ``stable[j]`` is then its verdict, ``"attracting"``, ``"unstable"`` or ``"marginal"``
    (``"no orbit"`` where none was found); :meth:`ClosedLoopHOSIDF.plot` marks the frequencies
    whose orbit is unstable, marginal, unverified or not half-wave symmetric. ``budget``: the CPU
    seconds of Newton's iterations each frequency's search may spend (:func:`periodic_orbit`).
    Without ``stability``, a loop whose linear part with the element at its gain mode is unstable
    (:meth:`higsym.loop.Loop.gain_mode_poles`: for the HIGS, ``k_h`` in its place) warns
    (:class:`UnstableLoopWarning`).

    Raises
    ------
    ValueError
        For non-positive or non-finite frequencies, ``n_max`` above ``samples/4`` (what the
        sampling resolves) or below 1, and the errors of :func:`periodic_orbit`.

    Examples
    --------
    >>> import control as ct
    >>> from higsym import HIGS
    >>> from higsym.loop import Loop
    >>> s = ct.tf("s")
    >>> r = closed_loop_hosidf(Loop(1 / (s * (s + 1)), HIGS(1, 2), pre=2.0), [0.5, 1.0], n_max=5, progress=False)
    >>> r.S.shape, r.failures
    ((3, 2), {})
    """
    w = np.atleast_1d(np.asarray(_params.check_positive("omega", omega), dtype=float)).ravel()
    if w.size == 0:
        raise ValueError("omega must hold at least one frequency (it is empty)")
    samples = _params.check_integer("samples", samples, 64, multiple_of=4)
    _params.check_integer("n_max", n_max, 1, samples // 4)  # what the samples per period resolve
    _params.check_choice("source", source, SOURCES)
    _params.check_choice("base", base, BASES)
    _params.check_variant(variant)
    _params.check_choice("symmetry", symmetry, SYMMETRIES)
    if not isinstance(stability, (bool, dict)):
        raise TypeError(f"stability must be True, False or a dict of PeriodicOrbit.stability options; got "
                        f"{stability!r}")
    options = dict(stability=({} if stability is True else stability) if stability is not False else None,
                   n_max=int(n_max), base=base, source=source, amplitude=_params.check_positive_scalar(
        "amplitude", amplitude), samples=samples, variant=variant, starts=starts, all_starts=bool(all_starts),
        symmetry=symmetry, budget=None if budget is None else _params.check_positive_scalar("budget", budget))
    if isinstance(chunk, bool) or not isinstance(chunk, (int, np.integer)) or chunk < 1:
        raise ValueError(f"chunk must be a positive integer; got {chunk!r}")
    if stability is False:
        _warn_if_unstable_gain_mode(loop)
    blocks = [[float(x) for x in w[i:i + chunk]] for i in range(0, w.size, chunk)]
    results = [r for block in sweeps.map_tasks(_orbit_task, [(loop, b, options) for b in blocks], executor, progress,
                                               "closed-loop HOSIDF") for r in block]
    ns = np.arange(1, n_max + 1, 2)
    cols = list(zip(*results))
    stack = [np.stack(c, axis=1) for c in cols[:3]]
    preds = cols[3]
    return ClosedLoopHOSIDF(loop=loop, source=source, variant=variant, amplitude=options["amplitude"],
                            samples=samples, base=base, omega=w, n=ns, e=stack[0], y=stack[1], u=stack[2],
                            e_df=np.stack([p["e"] for p in preds], axis=1),
                            y_df=np.stack([p["y"] for p in preds], axis=1),
                            u_df=np.stack([p["u"] for p in preds], axis=1),
                            iterations=np.array(cols[4]), orbits_found=np.array(cols[5]),
                            failures={float(x): msg for x, msg in zip(w, cols[6]) if msg},
                            symmetric=np.array([c[0] for c in cols[7]], dtype=bool),
                            mean=np.array([c[1] for c in cols[7]]), even=np.array([c[2] for c in cols[7]]),
                            notes={float(x): c[3] for x, c in zip(w, cols[7]) if c[3]},
                            stable=np.array([c[4] for c in cols[7]]))


# --- verification against a long simulation --------------------------------------------------------

@dataclass
class OrbitCheck:
    """:func:`verify_orbit`: the orbit against simulations of the loop (:meth:`~higsym.loop.Loop.simulate`).

    ``raw[i]``: ``|S_n(sim) - S_n(orbit)|/|S_1|`` for harmonic ``n[i]``, from the FFT of the last
    simulated period at the finest step; ``extrapolated``: the same after Richardson
    extrapolation in the step at the observed order ``step_order`` and, for elements with
    fractional memory, Aitken's extrapolation of the start-up tail over the periods
    ``periods/4, periods/2, periods``. Elements without memory start on the orbit
    (``started_on_orbit``: :meth:`PeriodicOrbit.state` at ``t = 0``), so only the step's error
    remains; elements with memory start from rest (their history cannot be given) and approach
    the orbit algebraically: ``approach`` is the ratio of successive period-to-period changes of
    the first harmonic over the last periods (NaN when started on the orbit). ``verdict``: the
    finest simulation's :attr:`~higsym.loop.LoopResponse.verdict` state (judged as a periodic
    record; the differences, not it, say whether the orbit is reached).

    Examples
    --------
    >>> import control as ct
    >>> from higsym import HIGS
    >>> from higsym.loop import Loop
    >>> s = ct.tf("s")
    >>> orbit = Loop(1 / (s * (s + 1)), HIGS(1, 2), pre=2.0).periodic_orbit(0.5)
    >>> check = verify_orbit(orbit, n_max=3, steps_per_period=(2000, 4000))
    >>> check.n.tolist(), check.started_on_orbit
    ([1, 3], True)
    """

    n: np.ndarray
    steps_per_period: tuple
    periods: int
    raw: np.ndarray
    extrapolated: np.ndarray
    step_order: float
    started_on_orbit: bool
    approach: float
    seconds: float
    verdict: str = ""


def verify_orbit(orbit: PeriodicOrbit, n_max: int = 25, steps_per_period: tuple = (1000, 2000, 4000),
                 periods: int | None = None, memory: str = "compressed") -> OrbitCheck:
    """Simulate the loop at each number of steps per period and compare the FFT of its last
    period with ``orbit`` (:class:`OrbitCheck`). ``periods``: default 4 for elements without
    memory (started on the orbit), 40 for elements with fractional memory (from rest).

    Examples
    --------
    >>> import control as ct
    >>> from higsym import HIGS
    >>> from higsym.loop import Loop
    >>> s = ct.tf("s")
    >>> orbit = Loop(1 / (s * (s + 1)), HIGS(1, 2), pre=2.0).periodic_orbit(0.5)
    >>> c = verify_orbit(orbit, n_max=5, steps_per_period=(2000, 4000))
    >>> c.started_on_orbit, bool(c.raw[0] < 1e-5)
    (True, True)
    """
    t_start = time.perf_counter()
    loop, w = orbit.loop, orbit.omega
    ns = np.arange(1, n_max + 1, 2)
    with_memory = loop.has_memory()
    periods = (40 if with_memory else 4) if periods is None else periods
    if isinstance(periods, bool) or not isinstance(periods, (int, np.integer)) or periods < 4 or periods % 4:
        raise ValueError(f"periods must be a multiple of 4, at least 4; got {periods!r}")
    if ns[-1] > orbit.samples // 4:
        raise ValueError(f"n_max must be at most samples/4 = {orbit.samples // 4} of the orbit; got {n_max}")
    exact = orbit.hosidf("e", ns)
    T = 2 * math.pi / w
    start = {} if with_memory else dict(zip(("x0", "element_state"), orbit.state(0)))
    values, changes, verdict = [], np.zeros(0), ""
    for M in steps_per_period:
        t = np.arange(periods * M + 1) * (T / M)
        drive = {orbit.source: orbit.amplitude * np.sin(w * t)}
        with warnings.catch_warnings():  # the record's verdict is kept (a few periods on an orbit can look diverging
            warnings.simplefilter("ignore", RuntimeWarning)  # to the judge when their change is rounding)
            res = loop.simulate(t, variant=orbit.variant, memory=memory, period=T, **drive, **start)
        verdict = res.verdict.state
        spectra = np.array([2j * np.fft.rfft(res.e[(p - 1) * M:p * M])[ns] / (M * orbit.amplitude)
                            for p in range(1, periods + 1)])
        value = spectra[-1]
        if with_memory:
            s0, s1, s2 = (spectra[p - 1] for p in (periods // 4, periods // 2, periods))
            d1, d2 = s1 - s0, s2 - s1
            with np.errstate(divide="ignore", invalid="ignore"):
                value = np.where(np.abs(d2 - d1) > 0, s2 - d2 * d2 / (d2 - d1), s2)
            changes = np.abs(np.diff(spectra[:, 0]))
        values.append((spectra[-1], value))
    final = [v[1] for v in values]
    order = 2.0
    if len(final) >= 3 and abs(final[-1][0] - final[-2][0]) > 0 and abs(final[-2][0] - final[-3][0]) > 0:
        order = float(np.log2(abs(final[-2][0] - final[-3][0]) / abs(final[-1][0] - final[-2][0])))
    best = final[-1]
    if len(final) >= 2:
        best = final[-1] + (final[-1] - final[-2]) / (2.0 ** min(max(order, 1.0), 4.0) - 1)
    approach = math.nan
    if with_memory:
        tail = changes[-max(periods // 4, 2):]
        tail = tail[tail > 1e-14 * abs(exact[0])]
        approach = float(np.median(tail[1:] / tail[:-1])) if tail.size > 2 else 0.0
    scale = abs(exact[0])
    return OrbitCheck(n=ns, steps_per_period=tuple(steps_per_period), periods=periods,
                      raw=np.abs(values[-1][0] - exact) / scale, extrapolated=np.abs(best - exact) / scale,
                      step_order=order, started_on_orbit=not with_memory, approach=approach,
                      seconds=time.perf_counter() - t_start, verdict=verdict)


__all__ = ["SOURCES", "STARTS", "SYMMETRIES", "BASES", "NAMES", "OrbitError", "PeriodicOrbit", "periodic_orbit",
           "describing_function_prediction", "ClosedLoopHOSIDF", "closed_loop_hosidf", "OrbitCheck", "verify_orbit",
           "diagnose", "OrbitStability", "UnstableLoopWarning"]
