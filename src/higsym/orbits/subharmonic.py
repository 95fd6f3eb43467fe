"""Subharmonic steady states (period ``k*T``, :func:`subharmonic_orbit`) and every steady state at one frequency
(:func:`steady_states`).
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .. import _params
from .balance import Balance
from .continuation import Continuation
from .orbit import not_odd_text, periodic_orbit
from .periodmap import difference_steps, linear_state_on_orbit, period_map_multipliers
from .solver import SOURCES, OrbitError
from .starts import ODD_BELOW, even_defect, odd_at

# --- subharmonic orbits ------------------------------------------------------------------------------------

#: an orbit solved on the base frequency omega/k whose harmonics off the multiples of k are below this (relative to
#: its largest) is the period-T orbit, not a subharmonic
SUBHARMONIC_BELOW = 1e-6
#: periods of the drive the "simulation" start of :func:`subharmonic_orbit` runs from rest
SUBHARMONIC_SETTLE = 200


@dataclass
class SubharmonicOrbit:
    """A periodic steady state of period ``k*T`` (``T = 2*pi/omega``), solved on its base frequency ``omega/k``.

    ``harmonics[name][n]``: two-sided Fourier coefficients of ``e, y, u, v, w`` on the base frequency
    (``x(t) = sum_n X_n exp(j*n*omega*t/k)``); the drive is harmonic ``k``. :meth:`hosidf` gives
    ``S_n^(k) = (b_n + 1j*a_n)/amplitude`` on the base frequency (docs/conventions.md, "subharmonic
    steady states"). ``genuine``: whether it is a subharmonic (harmonics off the multiples of ``k``
    above :data:`SUBHARMONIC_BELOW` of the largest) rather than the period-``T`` orbit seen on the
    longer period. ``start``: how it was found; ``notes``: what was asked and answered.

    Examples
    --------
    >>> from higsym.orbits.polynomial import PolynomialElement
    >>> import control as ct
    >>> from higsym.loop import Loop
    >>> s = ct.tf("s")
    >>> loop = Loop(1 / (s**2 + 0.1 * s + 1), PolynomialElement(c3=1.0), parallel=1.0)
    >>> o = subharmonic_orbit(loop, 1.0, 3, source="d", samples=96, start="simulation")
    >>> o.genuine, o.period_multiple, bool(abs(o.hosidf("e", 3)) > 0)   # far from 3x resonance: the period-T orbit
    (False, 3, True)
    """

    loop: Any = field(repr=False)
    omega: float
    period_multiple: int
    source: str
    amplitude: float
    variant: str
    samples: int
    harmonics: dict = field(repr=False)
    t: np.ndarray = field(repr=False)
    signals: dict = field(repr=False)
    residual: float = 0.0
    iterations: int = 0
    start: str = ""
    genuine: bool = True
    half_wave_symmetric: bool = False
    switches_per_period: int = 0
    notes: list = field(default_factory=list, repr=False)
    periodic_map: Any = field(default=None, repr=False)

    @property
    def base(self) -> float:
        """The orbit's own base frequency ``omega/k``."""
        return self.omega / self.period_multiple

    def hosidf(self, signal: str = "e", n: Any = 1, frequency: str = "base") -> np.ndarray:
        """``(b_n + 1j*a_n)/amplitude`` of ``signal`` on the base frequency ``omega/k`` (harmonic ``k`` is the
        drive's). ``frequency="drive"``, harmonics at the drive's frequency, is answered on the base frequency
        too, with a note in :attr:`notes` (the steady state has no period ``T``: docs/conventions.md)."""
        _params.check_choice("signal", signal, self.harmonics)
        _params.check_choice("frequency", frequency, ("base", "drive"))
        ns = np.asarray(n)
        if np.any(ns < 1) or np.any(ns > self.samples // 4):
            raise ValueError(f"n must be in [1, samples/4 = {self.samples // 4}]; got {n!r}")
        if frequency == "drive":
            note = (f"harmonics at the drive's frequency asked of a steady state of period {self.period_multiple}T: "
                    f"answered on its base frequency omega/{self.period_multiple} = {self.base:.6g} rad/s (harmonic "
                    f"{self.period_multiple} is the drive's)")
            if note not in self.notes:
                self.notes.append(note)
        return 2j * self.harmonics[signal][ns] / self.amplitude

    def mean(self, signal: str = "e") -> float:
        """The mean of ``signal`` over ``amplitude`` (``S_0``)."""
        return float(self.harmonics[signal][0].real / self.amplitude)

    def linear_state(self, t0: float) -> np.ndarray:
        return linear_state_on_orbit(self.loop, self.harmonics, self.base, self.period_multiple, self.source,
                                      self.amplitude, True, t0)

    def stability(self, steps_per_period: int = 2000, delta: float = 1e-6):
        """The multipliers of the loop's map over ``k*T`` (``steps_per_period`` steps per ``T``), by central
        differences of :meth:`~higsym.loop.Loop.simulate` from the orbit's state: ``(multipliers, verdict)``.
        Elements with fractional memory are refused (their state cannot be given to a simulation)."""
        loop = self.loop
        if loop.has_memory():
            raise ValueError("the stability of a subharmonic orbit needs an element without fractional memory "
                             "(alpha = 1 or a memoryless element); this loop's element has memory")
        steps = _params.check_integer("steps_per_period", steps_per_period, 16) * self.period_multiple
        pe = self.periodic_map
        pe(self.harmonics["v"])
        st0 = pe.state_at(0, self.harmonics["v"], self.harmonics["w"])
        keys = list(st0)
        z0 = np.concatenate([self.linear_state(0.0), [st0[k] for k in keys]])
        t = np.arange(steps + 1) * (2 * math.pi / self.base / steps)
        drive = {self.source: self.amplitude * np.sin(self.omega * t)}

        def period_map(z):
            state = {k: float(z[loop.linear_system.nx + i]) for i, k in enumerate(keys)}
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", RuntimeWarning)
                res = loop.simulate(t, variant=self.variant, x0=z[:loop.linear_system.nx], element_state=state, **drive)
            xf, sf = res.final_state
            return np.concatenate([xf, [sf[k] for k in keys]])

        # each state's step relative to its own swing on the orbit (as PeriodicOrbit.floquet_multipliers)
        size = difference_steps(z0, loop.linear_system.nx, self.linear_state, 2 * math.pi / self.base,
                                self.signals["w"], delta)
        mu = period_map_multipliers(period_map, z0, size)
        largest = float(np.max(np.abs(mu)))
        margin = 100 * delta
        verdict = "attracting" if largest < 1 - margin else "unstable" if largest > 1 + margin else "marginal"
        return mu, verdict


def simulated_subharmonic_start(loop, omega, k, samples, source, amplitude, variant, periods):
    """Harmonics on ``omega/k`` of ``v`` over the last ``k`` periods of the loop simulated from rest."""
    T = 2 * math.pi / omega
    M = int(min(max(samples // (2 * k), math.ceil(T * loop.fastest_rate() / 0.4)), 1 << 15))
    periods = k * max(1, int(periods) // k)
    t = np.arange(periods * M + 1) * (T / M)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        res = loop.simulate(t, variant=variant, **{source: amplitude * np.sin(omega * t)})
    V = np.fft.rfft(res.v[-k * M - 1:-1]) / (k * M)
    out = np.zeros(samples // 2 + 1, dtype=complex)
    n = min(out.size - 1, V.size)
    out[:n] = V[:n]
    return out


def subharmonic_orbit(loop, omega: float, k: int, source: str = "r", amplitude: float = 1.0,
                      samples: int | None = None, variant: str = "paper", start: Any = "simulation",
                      tol: float = 1e-11, max_iterations: int = 30, symmetry: str = "auto") -> SubharmonicOrbit:
    """The steady state of period ``k*T`` for ``amplitude*sin(omega*t)`` in ``source``: harmonic balance on the
    base frequency ``omega/k`` with the drive at harmonic ``k`` (every harmonic of ``omega/k`` solved for).

    Parameters
    ----------
    loop : Loop
    omega : float
        The drive's frequency (rad/s, ``> 0``).
    k : int
        The period multiple, ``>= 2``.
    samples : int, optional
        Samples per base period ``k*T`` (a multiple of 4, at least 64; default ``1024*k``).
    start : {"simulation"} or array or SubharmonicOrbit
        ``"simulation"``: the last ``k`` periods of the loop simulated from rest for
        :data:`SUBHARMONIC_SETTLE` periods; an array: the harmonics of ``v`` on the base frequency
        (``k = 0..samples/2``); a :class:`SubharmonicOrbit` (same ``k`` and ``samples``), e.g. at a
        nearby frequency.
    symmetry : {"auto", "half-wave", "none"}
        ``"half-wave"`` (odd ``k`` only): the half-wave symmetric orbits of the base period (odd base
        harmonics); ``"none"``: every harmonic; ``"auto"``: half-wave first for odd ``k``, then every
        harmonic.

    Raises
    ------
    OrbitError
        When Newton does not converge from the start.
    ValueError
        For bad ``omega``, ``k``, ``samples``, ``source``, ``variant``, ``symmetry`` or ``start``.

    Examples
    --------
    >>> from higsym.orbits.polynomial import PolynomialElement
    >>> import control as ct
    >>> from higsym.loop import Loop
    >>> s = ct.tf("s")
    >>> loop = Loop(1 / (s**2 + 0.02 * s + 1), PolynomialElement(c2=1.0, c3=1.0), parallel=1.0)
    >>> o = subharmonic_orbit(loop, 2.83, 2, source="d", amplitude=0.5, samples=128)
    >>> o.genuine, o.residual < 1e-11, round(float(abs(o.hosidf("y", 1))), 4)  # the period-2T orbit
    (True, True, 0.793)
    """
    w = _params.check_positive_scalar("omega", omega)
    k = _params.check_integer("k", k, 2)
    a = _params.check_positive_scalar("amplitude", amplitude)
    _params.check_choice("source", source, SOURCES)
    _params.check_variant(variant)
    _params.check_choice("symmetry", symmetry, ("auto", "half-wave", "none"))
    samples = _params.check_integer("samples", 1024 * k if samples is None else samples, 64, multiple_of=4)
    if k >= samples // 4:
        raise ValueError(f"k must be below samples/4 = {samples // 4}; got {k}")
    if symmetry == "half-wave" and k % 2 == 0:
        raise ValueError(f"symmetry='half-wave' needs an odd k (the drive at an odd harmonic of omega/k); got k = {k}")
    if isinstance(start, SubharmonicOrbit):
        if start.period_multiple != k or start.samples != samples:
            raise ValueError(f"a SubharmonicOrbit start must have k = {k} and samples = {samples}")
        V0, how = start.harmonics["v"] * (a / start.amplitude), f"subharmonic orbit at omega = {start.omega:.6g}"
    elif isinstance(start, str):
        _params.check_choice("start", start, ("simulation",))
        V0 = simulated_subharmonic_start(loop, w, k, samples, source, a, variant, SUBHARMONIC_SETTLE)
        how = f"simulation ({SUBHARMONIC_SETTLE} periods from rest)"
    else:
        V0 = np.asarray(start, dtype=complex)
        if V0.shape != (samples // 2 + 1,):
            raise ValueError(f"start as an array must hold the harmonics k = 0..samples/2 ({samples // 2 + 1}); got "
                             f"shape {V0.shape}")
        how = "given harmonics"
    tried = []
    classes = ([True] if symmetry == "half-wave" else [True, False] if symmetry == "auto" and k % 2 else [False])
    checked = None  # the half-wave class needs an odd element (as periodic_orbit): said by the map, or checked
    if True in classes:
        lh, pe = Balance(loop, samples, source, a, variant, True, k).at(w)
        probe = np.zeros(lh.k.size, dtype=complex)
        probe[lh.odd] = V0[lh.odd]
        odd, checked = odd_at(pe, probe)
        if not odd and symmetry == "half-wave":
            raise ValueError(not_odd_text(loop, w, checked))
        if not odd:
            classes = [False]
    for sym in classes:
        bal = Balance(loop, samples, source, a, variant, sym, k)
        lh, pe = bal.at(w)
        V = np.zeros(lh.k.size, dtype=complex)
        V[lh.odd] = V0[lh.odd]
        if not sym:
            V[0] = V[0].real
        cont = Continuation(bal, w, V, tol, max_iterations)
        point, _ = cont.correct(cont.pack(V, w), np.zeros(2 * cont.nb + 1), V[cont.rest], fixed_omega=True)
        if point is not None and sym and checked is not None and even_defect(point.W) > ODD_BELOW:
            if symmetry == "half-wave":
                raise ValueError(not_odd_text(loop, w, even_defect(point.W)))
            point = None  # the output has a mean or even harmonics there: the element is not odd, this is no orbit
        if point is None:
            tried.append("half-wave symmetric" if sym else "every harmonic")
            continue
        pe(point.V)
        X = lh.signals(point.V, point.W)
        off = np.array([n % k != 0 for n in lh.k])
        off[-1] = False
        size = float(np.max(np.abs(point.V)))
        genuine = bool(np.max(np.abs(point.V[off])) > SUBHARMONIC_BELOW * size)
        signals = {name: np.fft.irfft(X[name] * samples, n=samples) for name in X}
        orbit = SubharmonicOrbit(loop=loop, omega=w, period_multiple=k, source=source, amplitude=a, variant=variant,
                                 samples=samples, harmonics=X, t=np.arange(samples) * (2 * math.pi * k / w / samples),
                                 signals=signals, residual=point.residual, iterations=point.iterations, start=how,
                                 genuine=genuine, half_wave_symmetric=sym,
                                 switches_per_period=int((pe.last or {}).get("switches", 0)), periodic_map=pe)
        if not genuine:
            orbit.notes.append(f"the harmonics off the multiples of k = {k} are below {SUBHARMONIC_BELOW} of the "
                               f"largest: this is the period-T orbit, not a subharmonic")
        return orbit
    raise OrbitError(f"no orbit of period {k}T found at omega = {w} from the start '{how}' (Newton on the harmonic "
                     f"balance on omega/{k} did not reach {tol}; tried: {', '.join(tried)})")


@dataclass
class SteadyState:
    """One entry of :func:`steady_states`: an orbit, its period (in drive periods), stability verdict and how it
    was found.

    Examples
    --------
    >>> SteadyState(None, 1, "attracting", "df", False).period
    1
    """

    orbit: Any
    period: int
    verdict: str
    found_by: str
    symmetric: bool
    multipliers: np.ndarray = field(default_factory=lambda: np.zeros(0), repr=False)


@dataclass
class SteadyStates:
    """:func:`steady_states`: every orbit found at ``omega`` (``found``) and what each search gave (``attempts``).

    Examples
    --------
    >>> SteadyStates(1.0).summary()
    'omega = 1 rad/s: no orbit found'
    """

    omega: float
    found: list = field(default_factory=list)
    attempts: list = field(default_factory=list)

    def summary(self) -> str:
        """One line per orbit, then the attempts."""
        if not self.found:
            return f"omega = {self.omega:g} rad/s: no orbit found"
        lines = [f"omega = {self.omega:g} rad/s:"]
        lines += [f"  period {f.period}T, {'half-wave symmetric' if f.symmetric else 'not half-wave symmetric'}, "
                  f"{f.verdict} (found by {f.found_by})" for f in self.found]
        lines += [f"  tried: {a}" for a in self.attempts]
        return "\n".join(lines)


def steady_states(loop, omega: float, ks: Any = (2, 3), source: str = "r", amplitude: float = 1.0,
                  samples: int = 2048, variant: str = "paper", stability: Any = True) -> SteadyStates:
    """Every steady state found at ``omega``: the period-``T`` orbits (:func:`~higsym.orbit.periodic_orbit` from
    every start, the mirror image of an orbit without half-wave symmetry included), then the subharmonic ones of
    period ``k*T`` for each ``k`` in ``ks`` (:func:`subharmonic_orbit` from a simulation from rest, ``k*samples/2``
    samples per base period), each with its
    stability verdict (``stability``: ``True`` or a dict of options for the period-``T`` orbits'
    :meth:`~higsym.orbit.PeriodicOrbit.stability`; ``False``: ``"unverified"``). A subharmonic search that lands
    on the period-``T`` orbit, or fails, is reported in ``attempts``, not in ``found``.

    Examples
    --------
    >>> from higsym.orbits.polynomial import PolynomialElement
    >>> import control as ct
    >>> from higsym.loop import Loop
    >>> s = ct.tf("s")
    >>> loop = Loop(1 / (s**2 + 0.02 * s + 1), PolynomialElement(c2=1.0, c3=1.0), parallel=1.0)
    >>> r = steady_states(loop, 2.83, ks=(2,), source="d", amplitude=0.5, samples=64, stability=False)
    >>> [(f.period, f.found_by.split(" ")[0]) for f in r.found]   # not odd (c2): every harmonic, from a simulation
    [(1, 'simulation'), (2, 'simulation')]
    """
    w = _params.check_positive_scalar("omega", omega)
    ks = [_params.check_integer("ks", kk, 2) for kk in np.atleast_1d(ks)] if ks is not None else []
    if not isinstance(stability, (bool, dict)):
        raise TypeError(f"stability must be True, False or a dict of PeriodicOrbit.stability options; got "
                        f"{stability!r}")
    result = SteadyStates(w)
    try:
        o = periodic_orbit(loop, w, source=source, amplitude=amplitude, samples=samples, variant=variant)
    except OrbitError as exc:
        result.attempts.append(f"period T: {exc}")
    else:
        mu, verdict = np.zeros(0), "unverified"
        if stability is not False:
            st = o.stability(**({} if stability is True else stability))
            mu, verdict = st.multipliers, st.verdict
        result.found.append(SteadyState(o, 1, verdict, o.start, o.half_wave_symmetric, mu))
        for alt in o.alternatives:
            mirror = not o.half_wave_symmetric and alt is o.alternatives[0]
            result.found.append(SteadyState(alt, 1, verdict if mirror else "unverified",
                                            "mirror image -e(t + T/2)" if mirror else "another start",
                                            o.half_wave_symmetric))
        result.attempts.append(f"period T: {len(o.tried)} starts, {1 + len(o.alternatives)} orbits")
    for kk in ks:
        try:
            sub = subharmonic_orbit(loop, w, kk, source=source, amplitude=amplitude,
                                    samples=max(64, samples * kk // 8 * 4), variant=variant)
        except OrbitError as exc:
            result.attempts.append(f"period {kk}T: {exc}")
            continue
        if not sub.genuine:
            result.attempts.append(f"period {kk}T: Newton from {sub.start} converged (residual {sub.residual:.2g}) to "
                                   f"the period-T orbit (harmonics off the multiples of {kk} below "
                                   f"{SUBHARMONIC_BELOW} of the largest)")
            continue
        mu, verdict = np.zeros(0), "unverified"
        if stability is not False and not loop.has_memory():
            mu, verdict = sub.stability()
        result.found.append(SteadyState(sub, kk, verdict, sub.start, sub.half_wave_symmetric, mu))
        result.attempts.append(f"period {kk}T: a subharmonic orbit ({sub.start})")
    return result


__all__ = ["SUBHARMONIC_BELOW", "SUBHARMONIC_SETTLE", "SubharmonicOrbit", "subharmonic_orbit", "SteadyState",
           "SteadyStates", "steady_states"]
