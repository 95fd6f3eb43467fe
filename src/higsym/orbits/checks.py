"""Independent checks of an orbit: against the simulated loop (:func:`verify_orbit`) and against the loop's sampled
recurrence started on it with the memories' infinite periodic past (:func:`check_on_orbit`).
"""

from __future__ import annotations

import math
import time
import warnings
from dataclasses import dataclass, field

import numpy as np

from .. import _params
from ..linear import evaluate
from .orbit import PeriodicOrbit
from .periodmap import InfinitePastPeriodMap, RecordedPeriodMap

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
#: the linear states' move, relative to their swing on the orbit, of the start next to it (:func:`check_on_orbit`)
APPROACH_KICK = 1e-4


@dataclass
class OnOrbitCheck:
    """:func:`check_on_orbit`: the orbit against the loop's sampled recurrence started on it.

    ``n``: the harmonics compared (``0`` is the mean ``S_0``); every difference is ``|S_n(recurrence) -
    S_n(orbit)|/|S_1|`` over the last of ``periods`` periods: ``raw`` at the finest step, ``step_extrapolated``
    after Richardson's extrapolation in the step (observed order ``step_order``, from ``S_1``); ``extrapolated`` is
    the same (the memories hold the orbit's infinite periodic past, :class:`InfinitePastPeriodMap`, so nothing
    else is left to extrapolate). ``histories``: the finite histories (periods of the orbit's input from rest,
    the route of :meth:`~higsym.orbit.PeriodicOrbit.stability`) run at the coarsest step as an independent check
    of that past, ``history_differences`` their ``max_n`` difference from the infinite past's run and
    ``history_exponent`` its decay exponent in the time since rest (``H + periods - 1/2`` periods at the last
    period; ``1 - alpha`` when the element's input has a mean, ``2 - alpha`` otherwise); ``nan`` without them.
    ``memory_change``: the relative change of the memories' states in the last round of their steady state (at the
    finest step). ``deviation[p]``: ``max_n`` of the difference in period ``p`` (finest step); ``change[p]``: the
    period-to-period change of ``S_1``;
    ``approach``: the decay per period of the distance (``max_n``) between the recurrence started on the orbit and
    started next to it (the loop's linear states moved by ``APPROACH_KICK`` of their swing), ``2*periods`` periods
    at the coarsest step (a fit of its logarithm over the second half of the periods from the second on while it
    stands above 1e-4 of its start): the leading multiplier's magnitude.

    Examples
    --------
    >>> z = np.zeros(2)
    >>> c = OnOrbitCheck(np.arange(2), (100,), (4,), 4, z, z, z, 2.0, 0.3, np.zeros(4), np.zeros(3), 0.5, 1.0)
    >>> c.n.tolist()
    [0, 1]
    """

    n: np.ndarray
    steps_per_period: tuple
    histories: tuple
    periods: int
    raw: np.ndarray
    step_extrapolated: np.ndarray
    extrapolated: np.ndarray
    step_order: float
    history_exponent: float
    deviation: np.ndarray = field(repr=False)
    change: np.ndarray = field(repr=False)
    approach: float = math.nan
    seconds: float = 0.0
    history_differences: np.ndarray = field(default_factory=lambda: np.zeros(0), repr=False)
    memory_change: float = 0.0


def check_on_orbit(orbit: PeriodicOrbit, steps_per_period: tuple = (4000, 8000, 16000), history: int = 8,
                   periods: int = 20, n_max: int = 6, cross_check: tuple = ()) -> OnOrbitCheck:
    """Iterate the loop's sampled recurrence with the memory compressed (:class:`~higsym.orbit.CompressedPeriodMap`,
    the route of :meth:`~higsym.orbit.PeriodicOrbit.stability`) ``periods`` periods from the orbit's state and
    compare the harmonics ``n = 0..n_max`` of the error over the last period with the orbit's
    (:class:`OnOrbitCheck`), at each ``steps_per_period``, Richardson-extrapolated in the step. The memories hold
    the orbit's infinite periodic past (:class:`InfinitePastPeriodMap`: each exponential at the periodic steady
    state of the orbit's input, after ``history`` periods of it from rest that bring the rest of the element on);
    ``cross_check``: finite histories (periods from rest, no steady state) run at the coarsest step, whose
    difference from it must decay as ``H**(alpha - 1)`` (an input with a mean) or faster. ``e`` is taken from the
    element's input, ``E_n = V_n/pre(j*n*omega)``. For elements without memory the past is irrelevant.

    Examples
    --------
    >>> import control as ct
    >>> from higsym import FractionalHIGS
    >>> from higsym.loop import Loop
    >>> s = ct.tf("s")
    >>> o = Loop(ct.tf([1], [1, 0.2, 1]), FractionalHIGS(0.5, 1, 1), pre=1 + 0.3 / s).periodic_orbit(0.3)
    >>> c = check_on_orbit(o, steps_per_period=(100, 200), history=4, periods=4, n_max=3)
    >>> c.n.tolist(), bool(c.raw[1] < 1e-2)
    ([0, 1, 2, 3], True)
    """
    if not isinstance(orbit, PeriodicOrbit):
        raise TypeError(f"orbit must be a PeriodicOrbit; got {type(orbit).__name__}")
    periods = _params.check_integer("periods", periods, 2)
    history = _params.check_integer("history", history, 4)
    n_max = _params.check_integer("n_max", n_max, 1, orbit.samples // 4)
    steps = tuple(_params.check_integer("steps_per_period", M, 16) for M in steps_per_period)
    if not steps:
        raise ValueError("steps_per_period must hold at least one number of steps")
    cross = tuple(_params.check_integer("cross_check", H, 4) for H in cross_check)
    t0 = time.perf_counter()
    w = orbit.omega
    ns = np.arange(n_max + 1)
    pre = np.array([complex(np.ravel(evaluate(orbit.loop.pre, np.array([1j * w * max(n, 1e-9)])))[0]) for n in ns])
    exact = orbit.harmonics["v"][ns] / pre
    S1 = abs(exact[1])

    def run(pm, count=periods):
        start = int(round(orbit.t[orbit.integrator_midpoint()] / pm.h)) % pm.M
        return pm.record(count)[:, ns] * np.exp(-1j * ns * w * start * pm.h) / pre  # the record starts there

    records, memory_change = {}, 0.0
    for M in steps:
        pm = InfinitePastPeriodMap(orbit, M, history)
        records[M], memory_change = run(pm), pm.change
    finals = [records[M][-1] for M in steps]
    order = 2.0
    if len(finals) >= 3 and abs(finals[-1][1] - finals[-2][1]) > 0 and abs(finals[-2][1] - finals[-3][1]) > 0:
        order = float(np.log2(abs(finals[-2][1] - finals[-3][1]) / abs(finals[-1][1] - finals[-2][1])))
    stepped = finals[-1]
    if len(finals) >= 2:
        stepped = finals[-1] + (finals[-1] - finals[-2]) / (2.0 ** min(max(order, 1.0), 4.0) - 1)
    # the independent check of the infinite past: finite histories from rest at the coarsest step
    differences = np.array([float(np.max(np.abs(run(RecordedPeriodMap(orbit, steps[0], H))[-1] - finals[0]))) / S1
                            for H in cross])
    exponent = math.nan
    if differences.size >= 2 and np.all(differences > 0):
        # in the time since rest at the last period compared: the history and the periods recorded after it
        exponent = float(-np.polyfit(np.log(np.add(cross, periods - 0.5)), np.log(differences), 1)[0])
    E = records[steps[-1]]
    dev = np.max(np.abs(E - exact), axis=1) / S1
    change = np.abs(np.diff(E[:, 1])) / S1
    # the approach: the recurrence at the coarsest step started next to the orbit (its linear states moved by
    # APPROACH_KICK of their swing) against the one started on it, 2*periods periods; their distance's decay per
    # period (a least-squares fit of its logarithm over the second half, where the slowest mode leads, of the
    # periods from the second on while it stands above 1e-4 of its start)
    pm = InfinitePastPeriodMap(orbit, steps[0], history)
    on = run(pm, 2 * periods)
    kick = np.zeros(pm.base.size)
    kick[:pm.nx] = APPROACH_KICK * pm.swing
    pm.base = pm.base + kick
    distance = np.max(np.abs(run(pm, 2 * periods) - on), axis=1) / S1
    approach = math.nan
    c = distance[1:]
    c = c[:int(np.argmax(c < 1e-4 * distance[0])) if np.any(c < 1e-4 * distance[0]) else c.size]
    c = c[c.size // 2:]
    if c.size >= 3 and np.all(c > 0):
        approach = float(np.exp(np.polyfit(np.arange(c.size), np.log(c), 1)[0]))
    best = np.abs(stepped - exact) / S1
    return OnOrbitCheck(n=ns, steps_per_period=steps, histories=cross, periods=periods,
                        raw=np.abs(finals[-1] - exact) / S1, step_extrapolated=best, extrapolated=best.copy(),
                        step_order=order, history_exponent=exponent, deviation=dev, change=change, approach=approach,
                        seconds=time.perf_counter() - t0, history_differences=differences,
                        memory_change=memory_change)


__all__ = ["OrbitCheck", "verify_orbit", "APPROACH_KICK", "OnOrbitCheck", "check_on_orbit"]
