"""The fractional-order HIGS stepped one sample at a time: the element inside a loop.

A loop cannot hand the element its whole input in advance: each new sample of ``e``
depends on the output so far. :class:`Stepper` takes ``e`` sample by sample, linear between
samples and at rest before the first (as :func:`~higsym.timedomain.simulator.simulate` with
``method="causal"``), keeps the fractional memory of ``J = omega_h*I^alpha e`` and
``r = omega_h*D^{1-alpha} e`` in a streaming memory (:mod:`higsym.timedomain.memory`), and
advances the state across each interval with the same mode logic,
:func:`higsym.timedomain.events.advance`, as the simulator, in either variant. With
``memory="full"`` it reproduces ``simulate(..., method="causal")`` to rounding; with
``memory="compressed"`` each step costs ``O(1)`` in the record length.
"""

from __future__ import annotations

import math

import numpy as np

from .._params import (
    check_choice,
    check_finite_scalar,
    check_fractional_higs,
    check_integer,
    check_step,
    check_variant,
)
from . import _kernels as K
from .blocks import Block, drive
from .events import (
    INTEGRATOR,
    Interval,
    advance,
    causal_terms,
    decide_initial_mode,
    gamma_factors,
    graze_tolerance,
    initial_output,
    terms_at_end,
)
from .memory import MEMORIES, CompressedMemory, FullMemory, MemoryHolder, make_memory
from .operators import reciprocal_gamma
from .simulator import REL_TOL_E, REL_TOL_R, REL_TOL_U, non_finite_error


class Stepper(MemoryHolder):
    """The fractional-order HIGS ``element`` advanced one sample of its input at a time.

    Parameters
    ----------
    element : FractionalHIGS
    h : float
        The sampling step, ``> 0``.
    steps : int
        The number of samples the record will have (sizes the fractional memory).
    variant : {"paper", "projection"}
    memory : {"compressed", "full"}
        The fractional memory (:mod:`higsym.timedomain.memory`); immaterial for ``alpha`` 0 or 1.
    u0 : float, optional
        The output at the first sample (in the sector; default 0, at rest; for ``alpha = 0``
        ``omega_h*e`` projected, as in :func:`~higsym.timedomain.simulator.simulate`).
    scale : float, optional
        The input's expected magnitude, for the tolerances (default: the running maximum).
    impulse : float
        The weight ``c`` of an impulse ``c*delta(t - t0)`` in the input besides its samples
        (the step of an ideal PD, for example), taken in closed form. At ``t0+`` it drives
        the output onto the face in its direction. For ``0 < alpha < 1`` its memory term
        ``omega_h*c*t**(alpha-1)/Gamma(alpha)`` then falls at an unbounded rate: the
        ``"paper"`` variant stays on the upper face while ``D^{1-alpha}(e)*e < 0``, the
        ``"projection"`` variant falls to the lower face at once; the term enters every
        interval exactly (a closed-form term of :class:`~higsym.timedomain.events.Interval`). For ``alpha = 1``
        it is a jump ``omega_h*c`` of the integrator. ``alpha = 0`` is refused: that element
        passes an impulse to its output, which a sampled output cannot carry. This is the
        ideal impulse; a fast but finite pulse (a proper PD) widens the sector with it and
        gives another outcome (:func:`higsym.closedloop.pd_pole_study`).
    compiled : bool, optional
        Each step one call of the numba-compiled kernel
        (:func:`higsym.timedomain._kernels.stepper_step`: memory, closed-form terms and event
        logic) or the Python code; default: compiled when numba is installed
        (``_kernels.ENABLED``). Both give the same trajectory (the tests hold them to 1e-12, with
        the same events and modes).

    Raises
    ------
    FloatingPointError
        From :meth:`step`, when a step produces a non-finite output (naming the element, the
        time and the input).

    Examples
    --------
    >>> import numpy as np
    >>> from higsym import HIGS
    >>> st = Stepper(HIGS(), h=1e-2, steps=1000)
    >>> u = [st.step(np.sin(0.01 * j)) for j in range(1000)]
    >>> bool(max(u) <= 1.0), st.mode in (1, 2, 3)
    (True, True)
    """

    def __new__(cls, *args, **kwargs):
        compiled = kwargs.get("compiled", args[8] if len(args) > 8 else None)
        if cls is Stepper and K.use_compiled(compiled):
            cls = _CompiledStepper
        return object.__new__(cls)

    def __init__(self, element, h: float, steps: int, variant: str = "paper", memory: str = "compressed",
                 u0: float | None = None, scale: float | None = None, impulse: float = 0.0,
                 compiled: bool | None = None, **memory_options):
        self.alpha, self.omega_h, self.k_h = check_fractional_higs(element)
        self._element = repr(element)
        self.paper = check_variant(variant)
        self.variant = variant
        self.h = h = check_step(h)
        self.steps = check_integer("steps", steps, 2)
        check_choice("memory", memory, MEMORIES)
        self.memory = (make_memory(memory, self.alpha, 0.0, h, self.steps, compiled=compiled, **memory_options)
                       if 0 < self.alpha < 1 else None)
        self.impulse = check_finite_scalar("impulse", impulse)
        if self.impulse and self.alpha == 0:
            raise ValueError("impulse is not allowed for alpha = 0: that element passes an impulse to its output, "
                             "which a sampled output cannot carry; take it analytically in the linear part")
        self._C = (self.omega_h * self.impulse * reciprocal_gamma(self.alpha)
                   if self.impulse and self.alpha < 1 else 0.0)
        self.u0 = None if u0 is None else float(u0)
        self.scale_e = float(scale) if scale is not None else 0.0
        self.scale_r = 0.0
        self.j = -1
        self.u = self.e = self.J = self.r = 0.0
        self._e_prev = self._J_prev = self._slope = 0.0
        self.mode = INTEGRATOR
        self.events: list = []
        self.fallbacks = 0

    def _drive(self, e: float) -> tuple[float, float, float]:
        """``(J, r at the new sample, r at the start of the interval)``, both times ``omega_h``."""
        w = self.omega_h
        if self.alpha == 1:
            J = self.J + (self.h * (e + self.e) / 2) * w if self.j >= 0 else 0.0
            return J, w * e, w * self.e
        if self.alpha == 0:
            slope = (e - self.e) / self.h if self.j >= 0 else 0.0
            return w * e, w * slope, w * slope
        y, d = self.memory.push(e)
        return w * y, w * d, self.r

    def _first_state(self, iv: Interval, slope: float, tol_e: float, tol_u: float, tol_r: float) -> None:
        """The state at ``t0+`` (an impulse's kick first), its mode decided with de/dt = the first slope."""
        e0 = self.e
        lo, hi = sorted((0.0, self.k_h * e0))
        if self.impulse and self.alpha == 1:
            self.u = min(max(self.u + self.omega_h * self.impulse, lo), hi)
        elif self._C:
            near, far = (hi, lo) if self.impulse * e0 > 0 else (lo, hi)
            self.u = near
            if decide_initial_mode(e0, slope, near, iv.r0, self.k_h, self.paper, tol_e, tol_u, tol_r) == INTEGRATOR:
                self.u = far  # the memory term's unbounded fall carries the output across the sector at once
        self.mode = decide_initial_mode(e0, slope, self.u, iv.r0, self.k_h, self.paper, tol_e, tol_u, tol_r)
        self.events.append((0.0, self.mode))

    def step(self, e: float) -> float:
        """Take the next input sample ``e(t_j)``; return the output ``u(t_j)``."""
        e = float(e)
        if not math.isfinite(e):
            raise ValueError(f"e must be finite; got {e} at sample {self.j + 1}")
        J, r, r_prev = self._drive(e)
        self.scale_e = max(self.scale_e, abs(e))
        tol_e = REL_TOL_E * max(self.scale_e, 1e-300)
        tol_u = REL_TOL_U * self.k_h * max(self.scale_e, 1e-300)
        if self.j < 0:  # the first sample: the state starts here
            self.u = initial_output(self.alpha, self.omega_h, self.k_h, e, self.u0, tol_u)
        else:
            slope = (e - self.e) / self.h
            if math.isfinite(r):
                self.scale_r = max(self.scale_r, abs(r), self.k_h * abs(slope))
            tol_r = REL_TOL_R * max(self.scale_r, 1e-300)
            start = self.j * self.h
            graze = (graze_tolerance(self.k_h, self._e_prev, self.e, e, self._J_prev, self.J, J)
                     if self.j >= 1 else 0.0)
            J0, J1, r0, r1, terms = self.J, J, r_prev, r, ()
            if 0 < self.alpha < 1:  # the kink (and the step at t0) in closed form, as simulate does
                terms = causal_terms(self.alpha, self.omega_h, slope - self._slope,
                                     self.e if self.j == 0 else 0.0)
                dJ, dr = terms_at_end(terms, self.h)
                J1, r1 = J1 - dJ, r1 - dr
                if self.j == 0 and self.e:
                    r0 = 0.0
            if self._C:
                terms += ((self._C, self.alpha - 1, start),)
            iv = Interval(self.h, self.e, e, slope, slope, J0, J1, r0, r1, graze, terms)
            if self.j == 0:
                self._first_state(iv, slope, tol_e, tol_u, tol_r)
            self.mode, self.u, fb = advance(self.mode, self.u, iv, self.k_h, self.paper, tol_e, tol_u, tol_r,
                                            start, self.events)
            self.fallbacks += fb
            if not math.isfinite(self.u):
                raise non_finite_error(self._element, "output", (self.j + 1) * self.h, e)
        if self.j >= 0:
            self._slope = (e - self.e) / self.h
        self.j += 1
        self._e_prev, self._J_prev = self.e, self.J
        self.e, self.J, self.r = e, J, r
        return self.u

    #: the names of the stepper's own states in :meth:`state_vector`, in order
    STATES = ("u", "e", "J", "r", "e_prev", "J_prev", "slope")

    def state_vector(self) -> np.ndarray:
        """The stepper's finite state: :attr:`STATES` (the last sample's output, input, memory term ``J`` and rate
        ``r``, the input and ``J`` one sample before, the last interval's slope), then its compressed memory's
        (:meth:`~higsym.timedomain.memory.CompressedMemory.state_vector`). The sample count, the tolerances'
        scales, the mode and the events are its context: :meth:`copy` keeps them, :meth:`load_state` leaves them.

        Examples
        --------
        >>> from higsym import FractionalHIGS
        >>> st = Stepper(FractionalHIGS(0.5, 1, 1), h=1e-2, steps=100)
        >>> for x in np.sin(np.arange(40) * 0.1):
        ...     _ = st.step(x)
        >>> c = st.copy()
        >>> c.load_state(np.zeros(st.state_vector().size)); c.load_state(st.state_vector())
        >>> c.step(0.2) == st.step(0.2)
        True
        """
        own = np.array([self.u, self.e, self.J, self.r, self._e_prev, self._J_prev, self._slope], dtype=float)
        return own if self.memory is None else np.concatenate([own, self.memory.state_vector()])

    def load_state(self, vector) -> None:
        """Set the state in :meth:`state_vector`'s layout (the rest of the stepper kept)."""
        v = np.asarray(vector, dtype=float)
        size = len(self.STATES) + (self.memory.state_vector().size if self.memory is not None else 0)
        if v.shape != (size,):
            raise ValueError(f"vector must hold {size} numbers (Stepper.state_vector); got shape {v.shape}")
        self.u, self.e, self.J, self.r, self._e_prev, self._J_prev, self._slope = (float(x) for x in v[:7])
        if self.memory is not None:
            self.memory.load_state(v[7:])

    def copy(self) -> "Stepper":
        """An independent stepper in the same state (memory, counters and events its own)."""
        new = super().copy()
        new._own_copies()
        return new

    def _own_copies(self) -> None:
        self.events = list(self.events)

    def set_periodic_past(self, records: list) -> list:
        """The memory set to the infinite periodic past of its input
        (:meth:`~higsym.timedomain.memory.CompressedMemory.set_periodic_past` of ``records[0]``) and the memory
        term at the last two samples (``J``, ``J_prev``) and the rate ``r`` moved with it; returns
        ``[(dH, dK)]``, the changes of the memory's states.

        Examples
        --------
        >>> from higsym import FractionalHIGS
        >>> st = Stepper(FractionalHIGS(0.5, 1, 1), h=1e-2, steps=100)
        >>> for x in np.sin(np.arange(40) * 0.1):
        ...     _ = st.step(x)
        >>> [dH.size for dH, dK in st.set_periodic_past([np.zeros(11)])] == [st.memory.E.size]
        True
        """
        mem = self.memory
        x0 = mem.x0
        dH, dK = mem.set_periodic_past(records[0])
        w = self.omega_h
        self.J += w * float(mem.w_far @ dH)
        back = np.divide(dH, mem.E, out=np.zeros_like(dH), where=mem.E > 0)  # one sample before
        self._J_prev += w * float(mem.w_far @ back)
        self.r += w * (float(mem.w_far @ dK) - x0 * mem.kernel(mem.j * mem.h))
        return [(dH, dK)]


class _Slot:
    """An attribute of :class:`Stepper` kept in the compiled kernel's state arrays."""

    def __init__(self, array: str, index: int, kind: type):
        self.array, self.index, self.kind = array, index, kind

    def __get__(self, obj, owner=None):
        return self if obj is None else self.kind(getattr(obj, self.array)[self.index])

    def __set__(self, obj, value):
        getattr(obj, self.array)[self.index] = value


class _CompiledStepper(Stepper):
    """:class:`Stepper` whose steps run :func:`higsym.timedomain._kernels.stepper_step` (one call per sample)."""

    u, e, J, r = (_Slot("_fs", i, float) for i in (K.S_U, K.S_E, K.S_J, K.S_R))
    _e_prev, _J_prev, _slope = (_Slot("_fs", i, float) for i in (K.S_EPREV, K.S_JPREV, K.S_SLOPE))
    scale_e, scale_r = _Slot("_fs", K.S_SCALE_E, float), _Slot("_fs", K.S_SCALE_R, float)
    j, mode, fallbacks = (_Slot("_ist", i, int) for i in (K.I_J, K.I_MODE, K.I_FALLBACKS))

    def __init__(self, *args, **kwargs):
        self._fs = np.zeros(K.NFS)
        self._ist = np.zeros(K.NIS, dtype=np.int64)
        self._ev_t, self._ev_m = np.empty(256), np.empty(256, dtype=np.int64)
        super().__init__(*args, **kwargs)
        fs, ist = self._fs, self._ist
        fs[K.S_ALPHA], fs[K.S_WH], fs[K.S_KH], fs[K.S_H] = self.alpha, self.omega_h, self.k_h, self.h
        fs[K.S_C], fs[K.S_IMPULSE] = self._C, self.impulse
        if 0 < self.alpha < 1:
            fs[K.S_G1], fs[K.S_G2] = gamma_factors(self.alpha)
        ist[K.I_PAPER] = self.paper
        kind = {type(None): 0, FullMemory: 1, CompressedMemory: 2}[type(self.memory)]
        ist[K.I_MEM] = kind
        self._mem = self.memory._buf if kind else np.zeros(1)
        self._started = False

    def _own_copies(self) -> None:
        self._fs, self._ist = self._fs.copy(), self._ist.copy()
        self._ev_t, self._ev_m = self._ev_t.copy(), self._ev_m.copy()
        self._mem = self.memory._buf if self.memory is not None else np.zeros(1)

    @property
    def events(self) -> list:
        n = int(self._ist[K.I_NEV])
        return list(zip(self._ev_t[:n].tolist(), self._ev_m[:n].tolist()))

    @events.setter
    def events(self, value: list) -> None:
        if value:
            raise ValueError("the events of a compiled stepper are written by its steps only")
        self._ist[K.I_NEV] = 0

    def step(self, e: float) -> float:
        """Take the next input sample ``e(t_j)``; return the output ``u(t_j)``."""
        e = float(e)
        if not math.isfinite(e):
            raise ValueError(f"e must be finite; got {e} at sample {self.j + 1}")
        if not self._started:  # the first sample: the state starts here (u0 checked against the sector)
            scale_e = max(self.scale_e, abs(e))
            self.u = initial_output(self.alpha, self.omega_h, self.k_h, e, self.u0,
                                     REL_TOL_U * self.k_h * max(scale_e, 1e-300))
            self._started = True
        u = K.stepper_step(e, self._fs, self._ist, self._mem, self._ev_t, self._ev_m, REL_TOL_E, REL_TOL_U, REL_TOL_R)
        if u != u:
            return self._incomplete(e)
        return u

    def kernel_core(self, block) -> bool:
        """Lay the stepper out as the core of a fused sample loop (:class:`higsym.timedomain.blocks.Block`)."""
        return block.set_stepper(self)

    def run_loop(self, feed) -> int:
        """The whole sample loop of ``feed`` (a :class:`~higsym.timedomain.blocks.LoopFeed`) in one compiled call
        (:func:`higsym.timedomain.blocks.drive`): the same samples, modes and events as :meth:`step` in a loop.

        Examples
        --------
        >>> from higsym import HIGS
        >>> from higsym.timedomain.blocks import LoopFeed
        >>> feed = LoopFeed.open_loop(np.sin(0.01 * np.arange(1000)))
        >>> st = Stepper(HIGS(), h=1e-2, steps=1000)
        >>> st.run_loop(feed), bool(abs(feed.w[-1] - st.u) == 0)
        (1000, True)
        """
        return drive(lambda: Block.of_core(self), feed, first=None if self._started else self, element=self._element)

    def _grow_events(self) -> None:
        n = int(self._ist[K.I_NEV])
        self._ev_t = np.concatenate([self._ev_t[:n], np.empty(n + 256)])
        self._ev_m = np.concatenate([self._ev_m[:n], np.empty(n + 256, dtype=np.int64)])

    def _incomplete(self, e: float) -> float:
        status = int(self._ist[K.I_STAT])
        self._ist[K.I_STAT] = K.OK
        if status == K.NEED_ROOM:
            self._grow_events()
            return self.step(e)
        if status == K.MEMORY_FULL:
            raise ValueError(f"the memory was sized for steps={self.memory.steps} samples; give a larger steps")
        if status == K.NON_FINITE:
            raise non_finite_error(self._element, "output", self.j * self.h, e)
        if status == K.SIGN_ERROR:
            raise ValueError("f(a) and f(b) must have different signs")
        raise RuntimeError(f"{self._element}: an event's root search failed to converge at t = {self.j * self.h!r}")


__all__ = ["Stepper"]
