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

from .events import INTEGRATOR, Interval, advance, check_variant, initial_mode
from .memory import make_memory
from .simulator import REL_TOL_E, REL_TOL_R, REL_TOL_U, check_element


class Stepper:
    """The element ``model`` advanced one sample of its input at a time.

    Parameters
    ----------
    model : FractionalHIGS
    h : float
        The sampling step, ``> 0``.
    steps : int
        The number of samples the record will have (sizes the fractional memory).
    variant : {"paper", "projection"}
    memory : {"compressed", "full"}
        The fractional memory (:mod:`higsym.timedomain.memory`); immaterial for ``alpha`` 0 or 1.
    u0 : float
        The output at the first sample (in the sector).
    scale : float, optional
        The input's expected magnitude, for the tolerances (default: the running maximum).

    Examples
    --------
    >>> import numpy as np
    >>> from higsym import HIGS
    >>> st = Stepper(HIGS(), h=1e-2, steps=1000)
    >>> u = [st.step(np.sin(0.01 * j)) for j in range(1000)]
    >>> bool(max(u) <= 1.0), st.mode in (1, 2, 3)
    (True, True)
    """

    def __init__(self, model, h: float, steps: int, variant: str = "paper", memory: str = "compressed",
                 u0: float = 0.0, scale: float | None = None, **memory_options):
        self.alpha, self.omega_h, self.k_h = check_element(model)
        self.paper = check_variant(variant)
        self.variant = variant
        h = float(h)
        if not (math.isfinite(h) and h > 0):
            raise ValueError(f"h must be positive and finite; got {h}")
        if isinstance(steps, bool) or not isinstance(steps, (int, np.integer)) or steps < 2:
            raise ValueError(f"steps must be an integer >= 2; got {steps!r}")
        self.h, self.steps = h, int(steps)
        self.memory = (make_memory(memory, self.alpha, 0.0, h, self.steps, **memory_options)
                       if 0 < self.alpha < 1 else None)
        if self.memory is None and memory not in ("full", "compressed"):
            raise ValueError(f"memory must be one of ('full', 'compressed'); got {memory!r}")
        self.u0 = float(u0)
        self.scale_e = float(scale) if scale is not None else 0.0
        self.scale_r = 0.0
        self.j = -1
        self.t = 0.0
        self.u = self.e = self.J = self.r = 0.0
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
            lo, hi = sorted((0.0, self.k_h * e))
            if not (lo - tol_u <= self.u0 <= hi + tol_u):
                raise ValueError(f"u0 must lie in the sector between 0 and k_h*e(t0) = {self.k_h * e:.6g}; "
                                 f"got u0={self.u0:.6g}")
            self.u = min(max(self.u0, lo), hi)
        else:
            slope = (e - self.e) / self.h
            if math.isfinite(r):
                self.scale_r = max(self.scale_r, abs(r), self.k_h * abs(slope))
            tol_r = REL_TOL_R * max(self.scale_r, 1e-300)
            if self.j == 0:  # the mode at t0 needs de/dt there: the first interval's slope
                self.mode = initial_mode(self.e, slope, self.u, r_prev, self.k_h, self.paper, tol_e, tol_u, tol_r)
                self.events.append((0.0, self.mode))
            iv = Interval(self.h, self.e, e, slope, slope, self.J, J, r_prev, r)
            self.mode, self.u, fb = advance(self.mode, self.u, iv, self.k_h, self.paper, tol_e, tol_u, tol_r,
                                            self.t, self.events)
            self.fallbacks += fb
            self.t = (self.j + 1) * self.h
        self.j += 1
        self.e, self.J, self.r = e, J, r
        return self.u


__all__ = ["Stepper"]
