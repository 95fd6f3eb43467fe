"""The one contract every element honours, from the frequency domain to the loop.

An element is anything with these members (:class:`Element`, a :class:`typing.Protocol`):

Frequency domain
    ``parameters`` (a ``dict``), ``hosidf(n, omega, dps=None)`` (``N_n`` in the conventions of
    docs/conventions.md), ``describing_function(omega, dps=None)``, ``hosidf_grid(ns, omegas,
    dps=None)`` (``N[i, j] = N_{ns[i]}(omegas[j])``) and ``frequency_response(omega, n=1)`` (a
    :class:`~higsym.response.HosidfResponse`).
Time domain
    ``runner(h, steps, variant, memory, impulse, state)``: the element's kernel, a :class:`Runner`
    that takes one input sample at a time (``step(v) -> w``; the input linear between samples)
    and reports its ``mode`` and ``state()``; it starts at rest or from a given ``state``.
    ``simulate(t, e, method, variant, periods)`` and ``simulated_harmonics(omega, n_max, ...)``
    run it on a known input (route 3). ``has_memory``: whether the state is infinite-dimensional
    (a fractional memory), so that it cannot be given at ``t[0]``.
The orbit solver
    ``periodic(omega, samples, variant)``: the element's periodic steady state as a map from the
    harmonics of its input to those of its output, with its Jacobian (a :class:`PeriodicMap`),
    exact where the element gives one, by simulation and finite differences otherwise
    (:class:`higsym.periodic.SimulatedPeriodicMap`). ``odd`` (optional, :class:`ElementBase`: ``None``):
    ``True`` for an element with ``w(-v) = -w(v)`` (every input history), ``False`` for one without; the
    solver seeks half-wave symmetric orbits only for odd elements and, where ``odd`` is ``None``, checks
    the periodic map numerically (:func:`higsym.orbit.periodic_orbit`).
Stability
    ``sector()``: the :class:`Sector` its nonlinear core lies in (for the circle criterion), or
    ``None``. ``linear_part()``: the element as a linear part if it is one (else ``None``).

:class:`ElementBase` gives every member but ``parameters``, ``hosidf`` and ``runner`` a default
built on those three, so a new element (a reset integrator, a saturation, a user's own) is a
subclass with three members and, where it knows them, a sector and an exact periodic map. Loops,
orbits, tables, sweeps, plots and the CLI reach elements only through this contract;
:func:`check_element` refuses an object that lacks a member with a ``TypeError`` naming it.

Examples
--------
>>> from higsym import HIGS, GeneralizedHIGS, ParallelHIGS
>>> all(isinstance(m, Element) for m in (HIGS(), GeneralizedHIGS(0.5), ParallelHIGS(0.5)))
True
>>> GeneralizedHIGS(0.5).parameters["omega_h_tuned"]
True
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Callable, Protocol, runtime_checkable

import numpy as np

from . import _params, periodic, response
from .timedomain.simulator import SimulatedHarmonics, Simulation

#: the members every element must define itself (the rest have defaults in :class:`ElementBase`)
REQUIRED = ("parameters", "hosidf", "runner")
#: every member of the contract
MEMBERS = REQUIRED + ("describing_function", "hosidf_grid", "frequency_response", "simulate",
                      "simulated_harmonics", "periodic", "sector", "linear_part", "has_memory")


@dataclass(frozen=True)
class Sector:
    """The sector ``[0, upper]`` that an element's nonlinear core lies in, and how the rest is linear.

    The element is ``w = after(core(v)) + parallel(v)`` with ``core`` in the sector
    (``0 <= core(v)*v <= upper*v**2``; ``upper`` may be ``inf``); ``after`` (a function of
    ``omega`` giving the frequency response of a linear filter behind the core, or ``None``) and
    ``parallel`` (a linear part beside it: a number or a python-control system, or ``None``) are
    counted in the linear loop by the circle criterion.

    Examples
    --------
    >>> Sector(2.0)
    Sector(upper=2.0, after=None, parallel=None)
    """

    upper: float
    after: Callable | None = None
    parallel: Any = None


@runtime_checkable
class Runner(Protocol):
    """An element's time-domain kernel, one input sample at a time (see :meth:`Element.runner`).

    ``step(v)`` takes the next input sample and returns the output at it; ``mode`` is the mode
    in force (1, 2, 3 for the HIGS' integrator, upper and lower gain modes; any int for other
    elements); ``state()`` the state after the last sample as a dict of floats (what
    ``runner(..., state=...)`` takes back); ``passed`` the weight of an impulse at ``t[0]`` that
    the element passes on to its output (0 for all but a static gain).

    The explicit state (:data:`STATE_METHODS`, optional: every built-in runner has it; the orbits'
    period maps need it, :func:`check_state_contract`): ``state_vector()`` the runner's finite state
    as a float array (its own states first, then its fractional memories'), ``load_state(vector)``
    sets it (what the vector leaves out, such as sample counters and tolerances' scales, is kept),
    ``copy()`` an independent runner in the same state. A runner with a compressed fractional memory
    also names it: ``memories()`` (default: none) and ``set_periodic_past(records)``, the memories set
    to the infinite periodic past of their inputs (docs/your_own_element.md).

    Examples
    --------
    >>> from higsym import HIGS
    >>> isinstance(HIGS().runner(1e-3, 10), Runner)
    True
    """

    passed: float

    @property
    def mode(self) -> int: ...

    def step(self, v: float) -> float: ...

    def state(self) -> dict: ...


#: the methods of a runner's explicit state (:class:`Runner`), on which the orbits' period maps are built
STATE_METHODS = ("state_vector", "load_state", "copy")


def check_state_contract(runner, purpose: str = "the period map of an orbit"):
    """``runner`` if it has the explicit state (:data:`STATE_METHODS`); else a ``TypeError`` naming what it lacks.

    Examples
    --------
    >>> from higsym import HIGS
    >>> r = HIGS().runner(1e-3, 10)
    >>> check_state_contract(r) is r
    True
    >>> check_state_contract(object())  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    TypeError: the runner object lacks state_vector, load_state, copy, which the period map of an orbit needs ...
    """
    missing = [name for name in STATE_METHODS if not callable(getattr(runner, name, None))]
    if missing:
        raise TypeError(
            f"the runner {type(runner).__name__} lacks {', '.join(missing)}, which {purpose} needs (the explicit "
            f"state of higsym.element.Runner, docs/your_own_element.md). Without them the loop still simulates, "
            f"its periodic orbits and closed-loop HOSIDFs are solved, and an orbit of an element without "
            f"fractional memory still has its Floquet multipliers (through state() and runner(state=...)); "
            f"the stability of an orbit with fractional memory and check_on_orbit need them")
    return runner


def runner_memories(runner) -> tuple:
    """The compressed fractional memories a runner names (``runner.memories()``; none when it has no such method).

    Examples
    --------
    >>> from higsym import FractionalHIGS
    >>> len(runner_memories(FractionalHIGS(0.5, 1, 1).runner(1e-2, 100))), runner_memories(object())
    (1, ())
    """
    memories = getattr(runner, "memories", None)
    return tuple(memories()) if callable(memories) else ()


def _memory_size(part) -> int:
    return sum(int(m.state_vector().size) for m in runner_memories(part))


def joined_state(parts) -> np.ndarray:
    """The explicit state of a runner made of ``parts`` (runners or filters, ``None`` skipped): every part's own
    states in order, then every part's memories' states in order (the layout of :class:`Runner`'s
    ``state_vector``).

    Examples
    --------
    >>> from higsym.timedomain.filters import StreamingLowPass
    >>> joined_state([StreamingLowPass(1.0, 1.0, 0.1, 10), None]).tolist()
    [0.0, 0.0]
    """
    own, memory = [], []
    for part in parts:
        if part is None:
            continue
        v = np.asarray(check_state_contract(part).state_vector(), dtype=float)
        m = _memory_size(part)
        own.append(v[:v.size - m])
        memory.append(v[v.size - m:])
    return np.concatenate(own + memory) if own else np.zeros(0)


def load_joined_state(parts, vector) -> None:
    """Each of ``parts`` set from its share of ``vector`` (the layout of :func:`joined_state`).

    Examples
    --------
    >>> from higsym.timedomain.filters import StreamingLowPass
    >>> f = StreamingLowPass(1.0, 1.0, 0.1, 10)
    >>> load_joined_state([f], [2.0, 1.0]); f.y
    2.0
    """
    parts = [p for p in parts if p is not None]
    v = np.asarray(vector, dtype=float)
    sizes = [(np.asarray(p.state_vector()).size, _memory_size(p)) for p in parts]
    total = sum(n for n, _ in sizes)
    if v.shape != (total,):
        raise ValueError(f"vector must hold {total} numbers (the runner's state_vector); got shape {v.shape}")
    own_at, memory_at = 0, sum(n - m for n, m in sizes)
    for part, (n, m) in zip(parts, sizes):
        part.load_state(np.concatenate([v[own_at:own_at + n - m], v[memory_at:memory_at + m]]))
        own_at, memory_at = own_at + n - m, memory_at + m


def joined_memories(parts) -> tuple:
    """The memories of ``parts`` in order (``None`` skipped; :func:`runner_memories` of each).

    Examples
    --------
    >>> from higsym.timedomain.filters import StreamingLowPass
    >>> len(joined_memories([StreamingLowPass(0.5, 1.0, 0.1, 10), None, StreamingLowPass(1.0, 1.0, 0.1, 10)]))
    1
    """
    return tuple(m for p in parts if p is not None for m in runner_memories(p))


def joined_periodic_past(parts, records: list) -> list:
    """``set_periodic_past`` of each of ``parts`` that has memories, with its share of ``records`` (one per memory,
    in :func:`joined_memories`' order); the changes ``[(dH, dK), ...]`` in the same order.

    Examples
    --------
    >>> from higsym.timedomain.filters import StreamingLowPass
    >>> f = StreamingLowPass(0.5, 1.0, 0.1, 100)
    >>> [dH.size == f.memory.E.size for dH, dK in joined_periodic_past([None, f], [np.zeros(5)])]
    [True]
    """
    changes, at = [], 0
    for part in parts:
        count = len(runner_memories(part)) if part is not None else 0
        if count:
            changes += part.set_periodic_past(records[at:at + count])
            at += count
    return changes


@runtime_checkable
class Element(Protocol):
    """What every element provides (module docstring); :class:`ElementBase` fills in the defaults.

    Examples
    --------
    >>> from higsym import HIGS, GeneralizedHIGS, ParallelHIGS
    >>> all(isinstance(m, Element) for m in (HIGS(), GeneralizedHIGS(alpha=0.5), ParallelHIGS(beta=0.5)))
    True
    """

    @property
    def parameters(self) -> dict: ...

    @property
    def has_memory(self) -> bool: ...

    def hosidf(self, n: Any, omega: Any, dps: int | None = None): ...

    def describing_function(self, omega: Any, dps: int | None = None): ...

    def hosidf_grid(self, ns: Any, omegas: Any, dps: int | None = None): ...

    def frequency_response(self, omega: Any, n: Any = 1): ...

    def runner(self, h: float, steps: int, variant: str = "paper", memory: str = "compressed", impulse: float = 0.0,
               state: dict | None = None) -> Runner: ...

    def simulate(self, t, e, method: str = "periodic", variant: str = "paper", periods: int = 1): ...

    def simulated_harmonics(self, omega: float, n_max: int, **options): ...

    def periodic(self, omega: float, samples: int, variant: str = "paper"): ...

    def sector(self) -> Sector | None: ...

    def linear_part(self): ...


def check_element(element: Any, where: str = "element") -> Any:
    """``element`` itself if it has every member of the contract, else a ``TypeError`` naming the missing ones.

    Examples
    --------
    >>> from higsym import HIGS
    >>> check_element(HIGS()) == HIGS()
    True
    >>> check_element(object())
    Traceback (most recent call last):
    ...
    TypeError: element must satisfy higsym.Element; object lacks parameters, hosidf, runner, ...
    """
    missing = [name for name in MEMBERS if not hasattr(type(element), name) and not hasattr(element, name)]
    if missing:
        shown = ", ".join(missing[:3]) + (", ..." if len(missing) > 3 else "")
        raise TypeError(f"{where} must satisfy higsym.Element; {type(element).__name__} lacks {shown} "
                        f"(subclass higsym.element.ElementBase and define {', '.join(REQUIRED)})")
    return element


def run(element: Any, t: np.ndarray, v: np.ndarray, variant: str = "paper", memory: str = "compressed",
        state: dict | None = None) -> tuple[np.ndarray, np.ndarray, Runner]:
    """The element's runner over the samples ``v`` on the uniform grid ``t``: ``(w, mode, runner)``.

    Examples
    --------
    >>> from higsym import HIGS
    >>> t = np.linspace(0, 1, 11)
    >>> w, mode, _ = run(HIGS(), t, np.ones(11))   # a unit step: the integrator ramps
    >>> round(float(w[-1]), 12)
    1.0
    """
    h = float(t[1] - t[0])
    r = element.runner(h, t.size, variant=variant, memory=memory, state=state)
    w = np.empty(t.size)
    mode = np.empty(t.size, dtype=np.int8)
    for j in range(t.size):
        w[j] = _params.finite_output(element, r.step(float(v[j])), float(t[j]), float(v[j]))
        mode[j] = r.mode
    return w, mode, r


class ElementBase:
    """Defaults for every member of the contract but ``parameters``, ``hosidf`` and ``runner``.

    Subclass it and define those three (and ``sector()`` where the element lies in a sector);
    the defaults are: ``describing_function`` is ``hosidf(1, ...)``; ``hosidf_grid`` broadcasts
    ``hosidf``; ``simulate``, ``simulated_harmonics`` and ``periodic`` run the runner
    (:mod:`higsym.periodic`); ``has_memory`` is ``False``; ``sector`` and ``linear_part`` are
    ``None``.

    Examples
    --------
    >>> class Gain(ElementBase):
    ...     parameters = {"k": 2.0}
    ...     def hosidf(self, n, omega, dps=None):
    ...         return np.where(np.asarray(n) == 1, 2.0 + 0j, 0j) + 0 * np.asarray(omega)
    ...     def runner(self, h, steps, variant="paper", memory="compressed", impulse=0.0, state=None):
    ...         return StaticRunner(lambda v: 2.0 * v)
    >>> g = Gain()
    >>> N = g.simulated_harmonics(1.0, 3).N
    >>> complex(g.describing_function(1.0)), bool(np.allclose(N, [2, 0, 0], atol=1e-12))
    ((2+0j), True)
    """

    #: periods the default periodic steady state runs at most before it gives up settling
    settle_periods = 400
    #: whether ``w(-v) = -w(v)``: ``None``, not known (the orbit solver checks the periodic map numerically)
    odd: bool | None = None

    @property
    def has_memory(self) -> bool:
        """Whether the element's state is infinite-dimensional (a fractional memory)."""
        return False

    def describing_function(self, omega: Any, dps: int | None = None):
        """``N_1``: ``hosidf(1, omega, dps)``."""
        return self.hosidf(1, omega, dps)

    def hosidf_grid(self, ns: Any, omegas: Any, dps: int | None = None) -> np.ndarray:
        """``N[i, j] = N_{ns[i]}(omegas[j])``: complex float64, or ``mpc`` objects with ``dps``."""
        ns = np.asarray(ns)
        if dps is None:
            w = np.asarray([float(x) for x in omegas])
            return np.asarray(self.hosidf(ns[:, None], w[None, :]), dtype=complex)
        return np.stack([np.asarray(self.hosidf(ns, w, dps=dps), dtype=object) for w in omegas], axis=1)

    def frequency_response(self, omega: Any, n: Any = 1):
        """``N_n(omega)`` as a :class:`~higsym.response.HosidfResponse`: ``.plot()``, ``.to_table()``, ``.to_frd()``."""
        return response.frequency_response(self, omega, n)

    def linear_part(self):
        """``None``: the element is not a linear part."""
        return None

    def sector(self) -> Sector | None:
        """``None``: no sector known (the circle criterion refuses the element)."""
        return None

    def periodic(self, omega: float, samples: int, variant: str = "paper"):
        """The periodic steady state by simulation, its Jacobian by finite differences."""
        return periodic.SimulatedPeriodicMap(self, omega, samples, variant, self.settle_periods)

    def simulate(self, t, e, method: str = "causal", variant: str = "paper", periods: int = 1) -> Simulation:
        """The runner over samples ``e`` on the uniform grid ``t``: from rest (``method="causal"``),
        or the periodic steady state with ``t`` one period (``"periodic"``: run until two periods
        agree, ``periods`` of them returned)."""
        _params.check_choice("method", method, ("periodic", "causal"))
        t, e, h = _params.check_samples(t, e, "e")
        if method == "causal":
            w, mode, _ = run(self, t, e, variant)
            return Simulation(t=t, e=e, u=w, mode=mode, method="causal", variant=variant)
        periods = _params.check_integer("periods", periods, 1)
        pm = periodic.SimulatedPeriodicMap(self, 2 * math.pi / (h * t.size), t.size, variant, self.settle_periods)
        w, mode, _ = pm.steady_state(e)
        M = t.size
        return Simulation(t=t[0] + h * np.arange(periods * M), e=np.tile(e, periods), u=np.tile(w, periods),
                          mode=np.tile(mode, periods), method="periodic", variant=variant)

    def simulated_harmonics(self, omega: float, n_max: int, samples: int = 4096, variant: str = "paper",
                            e_hat: float = 1.0) -> SimulatedHarmonics:
        """``N_n``, ``n = 1..n_max``, from the FFT of the simulated periodic steady state for ``e_hat*sin(omega*t)``."""
        w = _params.check_positive_scalar("omega", omega)
        eh = _params.check_positive_scalar("e_hat", e_hat)
        samples = _params.check_integer("samples", samples, 8)
        _params.check_integer("n_max", n_max, 1, samples // 2, high_open=True)
        t = np.arange(samples) * (2 * math.pi / w / samples)
        pm = periodic.SimulatedPeriodicMap(self, w, samples, variant, self.settle_periods)
        u, mode, jumps = pm.steady_state(eh * np.sin(w * t))
        n = np.arange(1, n_max + 1)
        sim = Simulation(t=t, e=eh * np.sin(w * t), u=u, mode=mode, method="periodic", variant=variant)
        return SimulatedHarmonics(n=n, N=2j * pm.spectrum(u, jumps)[n] / eh,
                                  steady_state_change=pm.steady_state_change, simulation=sim)


class StaticRunner:
    """The runner of a memoryless element ``w = f(v)`` (a gain, a saturation, a dead zone).

    Examples
    --------
    >>> r = StaticRunner(lambda v: min(max(v, -1.0), 1.0))
    >>> r.step(0.5), r.step(3.0), r.state()
    (0.5, 1.0, {})
    """

    passed = 0.0
    mode = 1

    def __init__(self, f: Callable[[float], float]):
        self.f = f

    def step(self, v: float) -> float:
        """``f(v)``."""
        return float(self.f(v))

    def state(self) -> dict:
        """No state."""
        return {}

    def state_vector(self) -> np.ndarray:
        """No state: an empty vector."""
        return np.zeros(0)

    def load_state(self, vector) -> None:
        """No state: ``vector`` must be empty."""
        if np.size(vector):
            raise ValueError(f"vector must be empty (a static runner has no state); got {np.size(vector)} numbers")

    def copy(self) -> "StaticRunner":
        """The same function, a runner of its own."""
        return StaticRunner(self.f)


def simulated_harmonics(element: Element, omega: float, n_max: int, **options):
    """``N_n``, ``n = 1..n_max``, of any element from its simulated periodic steady state (route 3).

    The element's own :meth:`Element.simulated_harmonics`; the options are its options
    (``samples``, ``periods``, ``variant`` for the fractional-order HIGS;
    ``samples_per_period``, ``settle``, ``variant`` for the architectures).

    Examples
    --------
    >>> from higsym import GeneralizedHIGS
    >>> H = GeneralizedHIGS(0.68)
    >>> r = simulated_harmonics(H, 100.0, 3, samples_per_period=1024)
    >>> N1 = H.describing_function(100.0)
    >>> bool(abs(r.N[0] - N1) < 1e-4 * abs(N1))
    True
    """
    return check_element(element).simulated_harmonics(omega, n_max, **options)


__all__ = ["Element", "ElementBase", "MEMBERS", "REQUIRED", "Runner", "STATE_METHODS", "Sector", "StaticRunner",
           "check_element", "check_state_contract", "joined_memories", "joined_periodic_past", "joined_state",
           "load_joined_state", "run", "runner_memories", "simulated_harmonics"]
