"""Elements composed of a nonlinear core and linear filters: ``w = after(weight*core(v)) + gain*parallel(v)``.

The generalized HIGS of Section III.C are such compositions (:mod:`higsym.architectures`):
architecture a is the fractional-order HIGS with ``after = (1 + s/omega_r)**-(1 - alpha)``;
architecture b is ``weight = beta`` times the HIGS with ``parallel = 1/(1 + s/omega_r)`` at gain
``1 - beta``. :class:`Composite` builds every member of the element contract from the core's and
the filters' (:class:`LowPass`): the runner (the core's runner, then the streaming filters; an
impulse that reaches an order-1 filter is taken in closed form), the periodic map (the core's,
filtered harmonic by harmonic: :class:`~higsym.periodic.FilteredPeriodicMap`), the sector (the
core's, scaled by ``weight``, with the filters counted in the linear loop) and the memory.
The core may be any element (a user's own too).
"""

from __future__ import annotations

import copy
import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from . import _params
from .element import (
    ElementBase,
    Sector,
    check_element,
    joined_memories,
    joined_periodic_past,
    joined_state,
    load_joined_state,
)
from .periodic import FilteredPeriodicMap
from .timedomain import _kernels as K
from .timedomain.blocks import C_GAIN, C_H, C_WEIGHT, Block, drive
from .timedomain.filters import StreamingLowPass


@dataclass(frozen=True)
class LowPass:
    """The linear filter ``(1 + s/omega_r)**-order``, ``0 <= order <= 1``.

    Examples
    --------
    >>> lp = LowPass(1.0, 2.0)
    >>> complex(lp.response(2.0)), lp.has_memory
    ((0.5-0.5j), False)
    """

    order: float
    omega_r: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "order", _params.check_fraction("order", self.order))
        object.__setattr__(self, "omega_r", _params.check_positive_scalar("omega_r", self.omega_r))

    @property
    def has_memory(self) -> bool:
        """A fractional order keeps the whole input history."""
        return 0 < self.order < 1

    def response(self, omega: Any) -> np.ndarray:
        """``(1 + j*omega/omega_r)**-order``."""
        return (1 + 1j * np.asarray(omega, dtype=float) / self.omega_r) ** -self.order

    def stream(self, h: float, steps: int, memory: str, y0: float = 0.0) -> StreamingLowPass:
        """The filter one sample at a time (:class:`~higsym.timedomain.filters.StreamingLowPass`)."""
        return StreamingLowPass(self.order, self.omega_r, h, steps, memory=memory, y0=y0)

    def impulse_response(self, c: float, t: float) -> float:
        """The response to ``c*delta(t)`` at ``t > 0`` (order 1: ``c*omega_r*exp(-omega_r*t)``; order 0 passes it)."""
        if c and self.order != 1:
            raise ValueError(f"an impulse reaches a low-pass of order {self.order}; only order 1 takes it in closed "
                             "form (give the part before it a pole)")
        return c * self.omega_r * math.exp(-self.omega_r * t) if c else 0.0

    def as_linear_part(self):
        """A python-control transfer function (order 1 or 0), or ``None`` for a fractional order."""
        import control

        if self.order == 0:
            return 1.0
        return control.tf([1.0], [1 / self.omega_r, 1.0]) if self.order == 1 else None


class CompositeRunner:
    """The runner of a :class:`Composite`: the core's runner, then the filters, one sample at a time.

    Examples
    --------
    >>> from higsym import HIGS
    >>> r = Composite(HIGS(), after=LowPass(1.0, 1.0)).runner(1e-2, 100)
    >>> [round(r.step(1.0), 6) for _ in range(3)], sorted(r.state())
    ([0.0, 5e-05, 0.000199], ['after', 'u'])
    """

    def __init__(self, composite: Composite, h: float, steps: int, variant: str, memory: str, impulse: float,
                 state: dict | None):
        state = dict(state or {})
        c = composite
        self.h, self.weight, self.gain = h, c.weight, c.parallel_gain
        self.core = c.core.runner(h, steps, variant=variant, memory=memory, impulse=impulse,
                                  state={k: v for k, v in state.items() if k not in ("after", "parallel")})
        self.after = c.after.stream(h, steps, memory, state.get("after", 0.0)) if c.after is not None else None
        self.parallel = (c.parallel.stream(h, steps, memory, state.get("parallel", 0.0))
                         if c.parallel is not None else None)
        # impulses: what the core passes goes through the filter after it; the input's through the parallel one
        core_passed = self.weight * self.core.passed
        self.after_impulse = core_passed if self.after is not None else 0.0
        self.parallel_impulse = impulse if self.parallel is not None else 0.0
        if self.after is not None:
            c.after.impulse_response(self.after_impulse, 1.0)  # refuses an impulse into a fractional filter
        if self.parallel is not None:
            c.parallel.impulse_response(self.parallel_impulse, 1.0)
        self.passed = (0.0 if self.after is not None else core_passed) + (
            0.0 if self.parallel is not None else self.gain * impulse)
        self.j = 0
        self._c = c

    @property
    def mode(self) -> int:
        return self.core.mode

    def step(self, v: float) -> float:
        w = self.weight * self.core.step(v)
        t = self.j * self.h
        if self.after is not None:
            w = self.after.push(w)
            if self.after_impulse:
                w += self._c.after.impulse_response(self.after_impulse, t)
        if self.parallel is not None:
            x = self.parallel.push(v)
            if self.parallel_impulse:
                x += self._c.parallel.impulse_response(self.parallel_impulse, t)
            w += self.gain * x
        elif self.gain:
            w += self.gain * v
        self.j += 1
        return w

    def kernel_block(self) -> Block | None:
        """The runner laid out for the fused sample loop (:class:`~higsym.timedomain.blocks.Block`), or ``None``
        when a part has no compiled form; a runner built around this one (a lead behind it) adds its part."""
        b = Block.of_core(self.core)
        if b is None:
            return None
        b.cp[C_WEIGHT], b.cp[C_GAIN], b.cp[C_H] = self.weight, self.gain, self.h
        b.count_samples(self)
        for name, impulse in (("after", self.after_impulse), ("parallel", self.parallel_impulse)):
            stream = getattr(self, name)
            if stream is not None and not b.set_filter(name, stream, impulse):
                return None
        return b

    def run_loop(self, feed) -> int | None:
        """The whole sample loop of ``feed`` (:class:`~higsym.timedomain.blocks.LoopFeed`) in one compiled call
        (:func:`higsym.timedomain.blocks.drive`), the same samples as :meth:`step` in a loop; ``None`` (nothing
        done) when numba is missing or the core has no compiled form (a core of your own).

        Examples
        --------
        >>> from higsym import GeneralizedHIGS
        >>> from higsym.timedomain.blocks import LoopFeed
        >>> v = np.sin(np.arange(500) * 0.02)
        >>> a, b = (GeneralizedHIGS(0.5).runner(0.01, 500) for _ in range(2))
        >>> feed = LoopFeed.open_loop(v)
        >>> a.run_loop(feed), bool(np.array_equal(feed.w, [b.step(x) for x in v]))
        (500, True)
        """
        if not K.ENABLED or self.kernel_block() is None:
            return None
        return drive(self.kernel_block, feed, first=self if self.j == 0 else None)

    def state_vector(self) -> np.ndarray:
        """The core's, the filter after it's and the parallel filter's states, then their memories'
        (:func:`~higsym.element.joined_state`)."""
        return joined_state((self.core, self.after, self.parallel))

    def load_state(self, vector) -> None:
        """Set the parts' states (:func:`~higsym.element.load_joined_state`)."""
        load_joined_state((self.core, self.after, self.parallel), vector)

    def copy(self) -> "CompositeRunner":
        """An independent runner in the same state (each part copied)."""
        new = copy.copy(self)
        new.core = self.core.copy()
        new.after = self.after.copy() if self.after is not None else None
        new.parallel = self.parallel.copy() if self.parallel is not None else None
        return new

    def memories(self) -> tuple:
        """The parts' compressed fractional memories, in order (core, after, parallel)."""
        return joined_memories((self.core, self.after, self.parallel))

    def set_periodic_past(self, records: list) -> list:
        """Each part's memories set to their inputs' infinite periodic past (one record a memory)."""
        return joined_periodic_past((self.core, self.after, self.parallel), records)

    def state(self) -> dict:
        """The core's state and the order-1 filters' outputs (``"after"``, ``"parallel"``)."""
        state = dict(self.core.state())
        for name in ("after", "parallel"):
            f = getattr(self, name)
            if f is not None and f.order == 1:
                state[name] = f.y
        return state


class Composite(ElementBase):
    """``w = after(weight*core(v)) + parallel_gain*parallel(v)``: a core element and linear filters.

    Parameters
    ----------
    core : Element
        Any element (a :class:`~higsym.FractionalHIGS`, or one of your own).
    weight : float
        The core's weight.
    after : LowPass, optional
        A filter behind the core.
    parallel : LowPass, optional
        A filter beside the core, on the element's input, at gain ``parallel_gain``.
    parallel_gain : float
        The parallel branch's gain (with ``parallel=None``: a plain gain on the input).

    Examples
    --------
    >>> from higsym import HIGS
    >>> b = Composite(HIGS(), weight=0.5, parallel=LowPass(1.0, 1.0), parallel_gain=0.5)
    >>> from higsym import ParallelHIGS
    >>> bool(abs(b.describing_function(3.0) - ParallelHIGS(0.5).describing_function(3.0)) < 1e-15)
    True
    """

    def __init__(self, core, weight: float = 1.0, after: LowPass | None = None, parallel: LowPass | None = None,
                 parallel_gain: float = 0.0):
        self.core = check_element(core, "core")
        self.weight = _params.check_finite_scalar("weight", weight)
        self.after, self.parallel = after, parallel
        self.parallel_gain = _params.check_finite_scalar("parallel_gain", parallel_gain)

    def __repr__(self) -> str:
        return (f"Composite({self.core!r}, weight={self.weight:g}, after={self.after!r}, parallel={self.parallel!r}, "
                f"parallel_gain={self.parallel_gain:g})")

    @property
    def parameters(self) -> dict:
        """The core's parameters and the composition's."""
        return {"core": self.core.parameters, "weight": self.weight, "after": self.after, "parallel": self.parallel,
                "parallel_gain": self.parallel_gain}

    @property
    def has_memory(self) -> bool:
        return bool(self.core.has_memory or (self.after is not None and self.after.has_memory)
                    or (self.parallel is not None and self.parallel.has_memory))

    def _parallel_response(self, omega):
        lp = self.parallel.response(omega) if self.parallel is not None else 1.0
        return self.parallel_gain * lp

    def hosidf(self, n: Any, omega: Any, dps: int | None = None):
        """``after(j*n*omega)*weight*N_n^core + [n = 1]*parallel_gain*parallel(j*omega)`` (float64)."""
        if dps is not None:
            raise ValueError("dps: a Composite evaluates in float64 (the architectures have their mpmath forms)")
        N = np.asarray(self.core.hosidf(n, omega), dtype=complex)
        after = self.after.response(np.multiply(n, omega)) if self.after is not None else 1.0
        return after * self.weight * N + np.where(np.asarray(n) == 1, self._parallel_response(omega), 0)

    def runner(self, h: float, steps: int, variant: str = "paper", memory: str = "compressed", impulse: float = 0.0,
               state: dict | None = None) -> CompositeRunner:
        """The core's runner followed by the streaming filters (:class:`CompositeRunner`)."""
        return CompositeRunner(self, h, steps, variant, memory, impulse, state)

    def periodic(self, omega: float, samples: int, variant: str = "paper") -> FilteredPeriodicMap:
        """The core's periodic map, filtered harmonic by harmonic (exact where the core's is)."""
        core = self.core.periodic(omega, samples, variant)
        k = np.arange(samples // 2 + 1)
        kw = k * float(omega)
        after = np.ones(k.size, dtype=complex)
        if self.after is not None:
            after[1:] = self.after.response(kw[1:])
        beside = np.zeros(k.size, dtype=complex)
        beside[1:] = self._parallel_response(kw[1:])

        def states(index, V, W, t0):
            odd = k[(k % 2 == 1) & (k < k[-1])]
            phase = np.exp(1j * odd * float(omega) * t0)
            out = {}
            if self.after is not None and self.after.order == 1:  # its output: w less the parallel branch
                out["after"] = float(2 * np.real((W[odd] - beside[odd] * V[odd]) @ phase))
            if self.parallel is not None and self.parallel.order == 1:
                out["parallel"] = float(2 * np.real((self.parallel.response(odd * float(omega)) * V[odd]) @ phase))
            return out

        return FilteredPeriodicMap(core, self.weight, after, beside, states)

    def sector(self) -> Sector | None:
        """The core's sector times ``weight``, the filters counted in the linear loop."""
        core = self.core.sector()
        if core is None:
            return None
        parallel = None
        if self.parallel_gain:
            part = self.parallel.as_linear_part() if self.parallel is not None else 1.0
            if part is None:
                return None  # a fractional parallel branch cannot be closed around the loop as a rational part
            parallel = self.parallel_gain * part
        after = None
        if self.after is not None or core.after is not None:
            def after(omega, _a=self.after, _c=core.after):
                return (_a.response(omega) if _a is not None else 1.0) * (_c(omega) if _c is not None else 1.0)
        return Sector(upper=self.weight * core.upper, after=after, parallel=parallel)


class ComposedElement(ElementBase):
    """An element defined by a :class:`Composite` (its ``composition``): the dynamics are the composition's.

    Subclasses (the architectures) keep their own closed forms for ``hosidf`` (with ``dps``) and
    their own ``simulate``; ``runner``, ``periodic``, ``sector`` and ``has_memory`` come from
    the composition.

    Examples
    --------
    >>> from higsym import GeneralizedHIGS
    >>> GeneralizedHIGS(0.5).composition.after
    LowPass(order=0.5, omega_r=1.0)
    """

    @property
    def composition(self) -> Composite:  # pragma: no cover - every subclass defines it
        raise NotImplementedError

    @property
    def has_memory(self) -> bool:
        return self.composition.has_memory

    def runner(self, h: float, steps: int, variant: str = "paper", memory: str = "compressed", impulse: float = 0.0,
               state: dict | None = None) -> CompositeRunner:
        """The composition's runner (:class:`CompositeRunner`)."""
        return self.composition.runner(h, steps, variant, memory, impulse, state)

    def periodic(self, omega: float, samples: int, variant: str = "paper") -> FilteredPeriodicMap:
        """The composition's periodic map (the core's, filtered)."""
        return self.composition.periodic(omega, samples, variant)

    def sector(self) -> Sector | None:
        """The composition's sector."""
        return self.composition.sector()


__all__ = ["ComposedElement", "Composite", "CompositeRunner", "LowPass"]
