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

import math
import time
import warnings
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .. import _params
from .._plotting import new_axes
from .blas import with_blas_threads
from .periodmap import difference_steps, linear_state_on_orbit, period_map_multipliers
from .solver import DISTINCT, MAX_ITERATIONS, SOURCES, STARTS, TOL, CpuClock, LoopHarmonics, OrbitError, solve_balance
from .stability import OrbitStability, orbit_stability
from .starts import (
    ASYMMETRIC_SETTLE_PERIODS,
    FINE_STEP,
    FINE_STEPS,
    ODD_BELOW,
    SETTLE_PERIODS,
    SYMMETRIC_BELOW,
    SYMMETRIES,
    diagnosis_text,
    element_oddness,
    even_defect,
    orbit_start,
    simulated_start,
)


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
        return self.linear_state(float(self.t[index])), self.periodic_map.state_at(index, self.harmonics["v"],
                                                                                   self.harmonics["w"])

    def linear_state(self, t0: float) -> np.ndarray:
        """The linear parts' state on the orbit at time ``t0`` (:meth:`state`)."""
        return linear_state_on_orbit(self.loop, self.harmonics, self.omega, 1, self.source, self.amplitude,
                                      not self.half_wave_symmetric, t0)

    def stability(self, steps_per_period: int | None = None, delta: float = 1e-6, history: int = 200,
                  check_periods: int = 0, past: str = "infinite") -> OrbitStability:
        """Whether the orbit attracts: the multipliers of its period map (:class:`OrbitStability`).

        Without fractional memory: :meth:`floquet_multipliers` (default 2000 steps per period).
        With it (``0 < alpha < 1``, in the core or a filter): the loop with its memories
        compressed into sums of exponentials (:mod:`higsym.timedomain.memory`) is a
        finite-dimensional switched system; its period map (``steps_per_period``, default 1000) is
        differentiated by central differences in every state, the memories' exponentials included.
        With ``past="infinite"`` (the default) the memories hold the orbit's infinite periodic past
        (:class:`~higsym.orbits.periodmap.InfinitePastPeriodMap`; ``history`` periods of the
        orbit's input bring the local window on); with ``past="finite"`` only those ``history``
        periods from rest (:class:`~higsym.orbits.periodmap.CompressedPeriodMap`, a relative error
        of about ``history**(alpha - 2)`` in the memory, ``history**(alpha - 1)`` for an orbit with
        a mean). The multipliers that are the memory's own modes (``memory``) are set apart from the
        loop's (``loop``, by counting: each exponential has two, the rest are the loop's,
        :func:`~higsym.orbits.stability.memory_multipliers`); the error bound ``margin`` is
        ``max(100*delta, kernel_error)``. An element whose runner lacks the explicit state
        (:func:`~higsym.element.check_state_contract`) is refused here with a ``TypeError``.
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
        return orbit_stability(self, steps_per_period, delta, history, check_periods, past)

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
        index = self.integrator_midpoint()
        x0, st0 = self.state(index)
        keys = list(st0)
        z0 = np.concatenate([x0, [st0[key] for key in keys]])
        T = 2 * math.pi / self.omega
        t = self.t[index] + np.arange(steps_per_period + 1) * (T / steps_per_period)
        drive = {self.source: self.amplitude * np.sin(self.omega * t)}

        def period_map(z):
            state = dict(st0)
            state.update({key: float(z[loop.linear_system.nx + i]) for i, key in enumerate(keys)})
            with warnings.catch_warnings():  # one period is too short a record to judge divergence by
                warnings.simplefilter("ignore", RuntimeWarning)
                res = loop.simulate(t, variant=self.variant, element_state=state, x0=z[:loop.linear_system.nx], **drive)
            xf, sf = res.final_state
            return np.concatenate([xf, [sf[key] for key in keys]])

        self.size = size = difference_steps(z0, loop.linear_system.nx, self.linear_state, T, self.signals["w"], delta)
        return period_map_multipliers(period_map, z0, size)

    def integrator_midpoint(self) -> int:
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


def tried_text(tried: dict, tol: float) -> str:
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


def not_odd_text(loop, omega: float, defect: float | None) -> str:
    shown = "it says so" if defect is None else (f"its output at a half-wave antisymmetric input has a mean or even "
                                                 f"harmonics of {defect:.3g} of its odd ones")
    return (f"symmetry='half-wave' needs an odd element (w(-v) = -w(v)), and {loop.element!r} is not odd at omega = "
            f"{omega}: {shown}; use symmetry='auto' or 'none' (every harmonic, the mean and the even ones included)")


def cpu_text(clock: CpuClock) -> str:
    if clock.budget is None:
        return f"Newton {clock.used:.1f} CPU-s, no budget"
    return f"Newton {clock.used:.1f} of a budget of {clock.budget:g} CPU-s" + (" (spent)" if clock.spent() else "")


@with_blas_threads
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
        gives up (default :data:`BUDGET`, ``None``: no limit; :class:`CpuClock`: a start's first
        evaluation, where compiled kernels load, and the simulations that give starts, 0.1 to 1 s,
        are not charged): once spent, Newton stops at its next step and the starts not yet tried
        are skipped (listed as such in the error). Besides, each start gives
        up on evidence (:func:`newton`: the residual not contracting, no descent, or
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
    search = OrbitSearch(loop, element, w, source, a, samples, tol, max_iterations, budget, all_starts)
    search.run(starts, symmetry, fallback, variant)
    return search.orbit(variant)


class OrbitSearch:
    """One call of :func:`periodic_orbit`: the starts tried (``tried``), the distinct orbits converged (``found``,
    first the one returned) and what is known of the element's oddness (``parity``), the fallbacks in the order
    the function's docstring gives them."""

    def __init__(self, loop, element, w: float, source: str, a: float, samples: int, tol: float,
                 max_iterations: int, budget: float | None, all_starts: bool):
        self.loop, self.element, self.w, self.source, self.a, self.samples = loop, element, w, source, a, samples
        self.tol, self.max_iterations, self.budget, self.all_starts = tol, max_iterations, budget, all_starts
        self.found, self.tried = [], {}
        self.t_start = time.perf_counter()
        self.clock = CpuClock(budget)
        self.spent = self.clock.spent
        self.nonlinear = element.linear is None
        self.lh = LoopHarmonics(loop, w, samples, source, a)
        odd, defect = element_oddness(element, loop, self.lh)
        self.parity = {"odd": odd, "defect": defect}

    def attempt(self, lh, how, V0, continuation: bool = False, quick: bool = False) -> None:
        """Newton from ``V0`` on ``lh``'s harmonics; a converged, new orbit joins ``found``."""
        tried, parity, found = self.tried, self.parity, self.found
        if lh.symmetric and not parity["odd"]:
            tried[how] = {"converged": False, "iterations": 0, "residual": math.nan,
                          "note": "not tried: the element is not odd (no half-wave symmetric orbit)"}
            return
        if V0 is None:
            tried[how] = {"converged": False, "iterations": 0, "residual": math.nan,
                          "note": "this element has no such linear mode"}
            return
        if self.spent():
            tried[how] = {"converged": False, "iterations": 0, "residual": math.nan,
                          "note": f"not tried: the budget of {self.budget:g} CPU-s was spent"}
            return
        info = {}
        V, W, history, ok, steps = solve_balance(self.element, lh, V0, self.tol, self.max_iterations, continuation,
                                                 quick, self.clock, info)
        tried[how] = {"converged": ok, "iterations": steps, "residual": float(history[-1]), "history": history,
                      "note": info.get("reason", "")}
        if ok and lh.symmetric and parity["defect"] is not None and even_defect(W) > ODD_BELOW:
            # an element not known to be odd: the orbit solved on the odd harmonics must have an output without a
            # mean and even harmonics, else it is no orbit (those were never balanced) and the element is not odd
            parity["odd"], parity["defect"] = False, even_defect(W)
            tried[how].update(converged=False, note=f"the element's output on this half-wave symmetric solution "
                              f"has a mean or even harmonics ({parity['defect']:.3g} of its odd ones): the element "
                              "is not odd, this is no orbit")
            return
        if ok and not any(f[0] is lh and np.max(np.abs(V - f[2])) <= DISTINCT * abs(f[2][1]) for f in found):
            found.append((lh, how, V, W, history, steps))

    def given_orbits_on_every_harmonic(self, starts) -> None:
        """The orbits given as starts, on every harmonic (``symmetry="none"``)."""
        for how in starts:
            if self.found and not self.all_starts:
                break
            if isinstance(how, PeriodicOrbit):
                self.attempt(self.full, f"orbit at omega = {how.omega:.6g} (all harmonics)",
                             how.harmonics["v"][self.full.odd] * (self.a / how.amplitude))

    def not_odd_after_all(self, starts) -> None:
        """A half-wave symmetric solution showed that the element is not odd: every harmonic from here."""
        if self.symmetry == "half-wave":
            raise ValueError(not_odd_text(self.loop, self.w, self.parity["defect"]))
        self.found[:] = [f for f in self.found if not f[0].symmetric]
        self.symmetry, self.auto = "none", False
        self.given_orbits_on_every_harmonic(starts)

    def run(self, starts, symmetry: str, fallback: bool, variant: str) -> None:
        """Every start, then the fallbacks, until an orbit is found (or all of them, ``all_starts``)."""
        loop, w, a = self.loop, self.w, self.a
        if not self.parity["odd"] and symmetry == "half-wave":
            raise ValueError(not_odd_text(loop, w, self.parity["defect"]))
        if not self.parity["odd"]:  # no half-wave symmetric orbit: every harmonic, as symmetry="none"
            symmetry = "none"
        self.symmetry = symmetry
        self.auto = symmetry == "auto" and self.nonlinear and fallback and not self.all_starts  # may give up early
        self.full = LoopHarmonics(loop, w, self.samples, self.source, a, symmetric=False) \
            if symmetry != "half-wave" and self.nonlinear else None
        if self.symmetry == "none" and self.full is not None:
            self.given_orbits_on_every_harmonic(starts)
        if self.symmetry != "none" or not self.nonlinear:
            self.from_starts(starts)
        if not self.found and fallback and self.symmetry == "half-wave":  # the loop's own transient, then continuation
            lh, element = self.lh, self.element
            if "simulation" not in self.tried and not self.spent():
                self.attempt(lh, "simulation", simulated_start(loop, lh, element, SETTLE_PERIODS)[lh.odd])
            if not self.found:
                self.attempt(lh, "df, continued", orbit_start(loop, lh, element, "df"), continuation=True)
            if not self.parity["odd"]:
                self.not_odd_after_all(starts)
        if not self.found and self.full is not None and (fallback or self.symmetry == "none") \
                and (self.symmetry == "none" or not self.spent()):
            self.from_long_transients()
        if not self.found:
            raise OrbitError(f"no periodic orbit found at omega = {w}: Newton on the harmonic balance did not reach "
                             f"max|R_k| <= {self.tol}*|V_1| from any start ({tried_text(self.tried, self.tol)}; "
                             f"{time.perf_counter() - self.t_start:.1f} s, {cpu_text(self.clock)})"
                             + diagnosis_text(loop, w, self.source, a, variant, self.samples, self.symmetry))

    def from_starts(self, starts) -> None:
        """The starts given, in order (half-wave symmetric first, an asymmetric orbit given on every harmonic)."""
        loop, lh, full, element, a, auto = self.loop, self.lh, self.full, self.element, self.a, self.auto
        for how in starts:
            if self.found and not self.all_starts:
                break
            if isinstance(how, PeriodicOrbit):  # an orbit at a nearby frequency (a sweep's continuation)
                if how.half_wave_symmetric:
                    self.attempt(lh, f"orbit at omega = {how.omega:.6g}",
                                 how.harmonics["v"][lh.odd] * (a / how.amplitude), quick=auto)
                elif full is not None:
                    self.attempt(full, f"orbit at omega = {how.omega:.6g} (all harmonics)",
                                 how.harmonics["v"][full.odd] * (a / how.amplitude), quick=auto)
            elif how == "simulation":
                self.attempt(lh, how, None if self.spent() else
                             simulated_start(loop, lh, element, SETTLE_PERIODS)[lh.odd], quick=auto)
            else:
                self.attempt(lh, how, orbit_start(loop, lh, element, how), quick=auto)
        if not self.parity["odd"]:
            self.not_odd_after_all(starts)

    def from_long_transients(self) -> None:
        """A long transient from rest: is it half-wave symmetric? Newton on that structure first, then on the other.

        No quick give-up here (nothing follows but the error): the evidence of newton (no contraction over three
        steps, the Jacobians spent) and the budget bound them; the PID loop at alpha = 1, 85.39 rad/s, converges
        from there in 7 steps after 3 slow ones."""
        loop, lh, full, element, w = self.loop, self.lh, self.full, self.element, self.w
        Vs = simulated_start(loop, full, element, ASYMMETRIC_SETTLE_PERIODS)
        if self.symmetry == "auto":
            self.attempt(lh, f"simulation ({ASYMMETRIC_SETTLE_PERIODS} periods)", Vs[lh.odd])
        if not self.found:
            self.attempt(full, f"simulation ({ASYMMETRIC_SETTLE_PERIODS} periods, all harmonics)", Vs[full.odd])
        if not self.found and (self.symmetry == "none" or not self.spent()):  # the same at a four times finer step
            T = 2 * math.pi / w
            M = min(max(self.samples // 2, math.ceil(T * loop.fastest_rate() / FINE_STEP)), 1 << 16)
            periods = max(4, min(ASYMMETRIC_SETTLE_PERIODS, FINE_STEPS // M))
            Vf = simulated_start(loop, full, element, periods, FINE_STEP)
            name = f"simulation ({periods} periods, fine step"
            if self.symmetry == "auto":
                self.attempt(lh, name + ")", Vf[lh.odd])
            if not self.found:
                self.attempt(full, name + ", all harmonics)", Vf[full.odd])

    def orbit(self, variant: str) -> PeriodicOrbit:
        """The orbit found first as a :class:`PeriodicOrbit`, the others as its alternatives (with the mirror image
        of an orbit without half-wave symmetry)."""
        loop, w, a, samples, element, parity = self.loop, self.w, self.a, self.samples, self.element, self.parity
        lh, how, V, W, history, steps = self.found[0]
        if not lh.symmetric and parity["odd"] and max(abs(V[0]), float(np.max(np.abs(V[2:-1:2])))) \
                <= SYMMETRIC_BELOW * abs(V[1]) and even_defect(W) <= SYMMETRIC_BELOW:
            V, W = V.copy(), W.copy()  # every harmonic solved for, and the orbit is half-wave symmetric after all
            V[0::2], W[0::2] = 0.0, 0.0
            lh = LoopHarmonics(loop, w, samples, self.source, a)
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
        orbit = PeriodicOrbit(loop=loop, omega=w, source=self.source, amplitude=a, variant=variant, samples=M,
                              harmonics=X, t=t, signals=signals, mode=mode, core_output=core, start=how,
                              iterations=steps, residual=history[-1], history=history, tried=self.tried,
                              symmetry_defect=float(np.max(even) / max(abs(W[1]), 1e-300)),
                              switches_per_period=0 if last is None else last["switches"], periodic_map=element,
                              half_wave_symmetric=lh.symmetric)
        alternatives = [lh_b.signals(Vb, Wb) for lh_b, _, Vb, Wb, *_ in self.found[1:]]
        if not lh.symmetric and not parity["odd"]:
            shown = "" if parity["defect"] is None else f" (its output at a half-wave antisymmetric input has a " \
                f"mean or even harmonics of {parity['defect']:.3g} of its odd ones)"
            orbit.notes.append(f"the element is not odd{shown}, so no half-wave symmetric orbit exists: every "
                               f"harmonic is solved for; mean of e = {X['e'][0].real / a:.3g}*amplitude, max |S_n| "
                               f"over even n = {np.max(np.abs(2 * X['e'][2:-1:2])) / a:.3g} (no mirror image: the "
                               "loop is not odd)")
        elif not lh.symmetric:  # the mirror image -v(t + T/2) is an orbit too: the loop is odd, the drive antisymmetric
            flip = -((-1.0) ** lh.k)
            alternatives.insert(0, {name: flip * x for name, x in X.items()})
            orbit.notes.append(f"no half-wave symmetric orbit converged; this orbit has a mean and even harmonics "
                               f"(mean of e = {X['e'][0].real / a:.3g}*amplitude, max |S_n| over even n = "
                               f"{np.max(np.abs(2 * X['e'][2:-1:2])) / a:.3g}) and coexists with its mirror "
                               "image (alternatives[0]); see docs/orbits.md")
        orbit.alternatives = alternatives
        return orbit


__all__ = ["PeriodicOrbit", "BUDGET", "periodic_orbit"]
