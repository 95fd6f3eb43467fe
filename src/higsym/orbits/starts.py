"""Where Newton starts and which symmetry the orbit has: the describing-function, gain, integrator and simulation
starts, the element's oddness (declared or measured), and the diagnosis of a frequency without an orbit.
"""

from __future__ import annotations

import contextlib
import math
import warnings

import numpy as np

from .. import _params
from .solver import LoopHarmonics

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
#: this (relative to its largest odd harmonic) is not odd: its orbits are sought on every harmonic
#: (:func:`element_oddness`)
ODD_BELOW = SYMMETRIC_BELOW


def even_defect(W: np.ndarray) -> float:
    """The largest of the mean and the even harmonics of ``W`` (``k = 0..samples/2``, the Nyquist one left out)
    over its largest odd harmonic: 0 for the output of an odd element at a half-wave antisymmetric input."""
    odd = float(np.max(np.abs(W[1:-1:2])))
    even = max(abs(W[0]), float(np.max(np.abs(W[2:-1:2]))) if W.size > 3 else 0.0)
    return even / odd if odd > 0 else (0.0 if even == 0 else math.inf)


def element_oddness(element, loop, lh: LoopHarmonics) -> tuple[bool, float | None]:
    """Whether ``loop``'s element is odd (``w(-v) = -w(v)``), which half-wave symmetric orbits need:
    ``(odd, defect)``.

    A periodic map that says so (its ``odd`` attribute, ``True`` or ``False``: the contract's, docs of
    :mod:`higsym.element`) is believed (``defect`` ``None``); otherwise the map is evaluated once at a half-wave
    antisymmetric input (the describing-function start's fundamental, or the drive's, with a third harmonic) and
    the element is odd when the output's mean and even harmonics are below :data:`ODD_BELOW` of its odd ones
    (``defect``: that ratio). One input does not prove oddness: each half-wave symmetric orbit found is checked
    the same way (:func:`periodic_orbit`)."""
    declared = declared_oddness(element)
    if declared is not None:
        return declared, None
    V = np.zeros(lh.k.size, dtype=complex)
    V1 = complex(lh.F[0])
    with contextlib.suppress(Exception), warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        df = orbit_start(loop, lh, element, "df")
        if df is not None and np.isfinite(df[0]) and abs(df[0]) > 0:
            V1 = complex(df[0])
    if not (math.isfinite(abs(V1)) and abs(V1) > 0):
        V1 = 1.0j
    V[1] = V1
    if V.size > 4:
        V[3] = 0.3 * abs(V1) * np.exp(0.7j)
    return odd_at(element, V)


def declared_oddness(element) -> bool | None:
    """What a periodic map says of its element's oddness: ``True`` for a linear one, its ``odd`` attribute
    otherwise (``None``: not said)."""
    if getattr(element, "linear", None) is not None:
        return True
    declared = getattr(element, "odd", None)
    return None if declared is None else bool(declared)


def odd_at(element, V: np.ndarray) -> tuple[bool, float | None]:
    """``(odd, defect)`` of the periodic map ``element``: as it says (:func:`declared_oddness`, ``defect``
    ``None``), else from its output at the half-wave antisymmetric input ``V`` (``defect``: the output's mean and
    even harmonics over its odd ones, odd below :data:`ODD_BELOW`). :func:`element_oddness` and the subharmonic orbits
    of :mod:`higsym.orbits.subharmonic` share it."""
    declared = declared_oddness(element)
    if declared is not None:
        return declared, None
    defect = even_defect(element(V))
    return bool(defect <= ODD_BELOW), float(defect)


#: the fine simulation start (the last fallback): its step times the loop's fastest rate
FINE_STEP = 0.1
#: the fine simulation start's steps in all (its periods as many as fit, at most :data:`ASYMMETRIC_SETTLE_PERIODS`)
FINE_STEPS = 400_000


def simulated_start(loop, lh: LoopHarmonics, pe, periods: int, step: float = 0.4) -> np.ndarray:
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


def orbit_start(loop, lh: LoopHarmonics, pe, how: str) -> np.ndarray | None:
    """The first guess of ``V`` on the odd harmonics (:data:`STARTS`) for the periodic map ``pe`` of
    ``loop``'s element; ``None`` where the element has no such linear mode."""
    o = lh.odd
    omega = pe.omega
    if pe.linear is not None:  # the loop is linear: this is its solution
        return lh.F / (1 + lh.G * pe.linear[o])
    if how == "simulation":  # the last period of the loop simulated from rest
        return simulated_start(loop, lh, pe, SETTLE_PERIODS)[o]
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


def diagnosis_text(loop, omega, source, amplitude, variant, samples, symmetry) -> str:
    """The sentence :class:`OrbitError` ends with: what a short simulation shows at ``omega``."""
    d = diagnose(loop, omega, source, amplitude, variant)
    hint = {"not half-wave symmetric": " (try symmetry='none' or more samples)" if symmetry == "half-wave" else "",
            "period 2": " (a subharmonic steady state: this solver seeks T-periodic orbits only)",
            "diverging": " (the loop does not settle on an orbit)",
            "not settled": " (the transient is slow; the steady state may be a slowly reached orbit)"
            }.get(d["kind"], "")
    return f". Diagnosis: {d['reason']}{hint}"


__all__ = ["SYMMETRIES", "diagnose"]
