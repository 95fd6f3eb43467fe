"""The generalized architectures' linear filters in the time domain (Section III.C).

* :func:`fractional_low_pass`: the causal filter ``(1 + s/omega_r)**-order`` of a signal at
  rest before ``t[0]``: the complementary filter of architecture a (``order = 1 - alpha``)
  and, at ``order = 1``, the first-order low-pass filter of architecture b. Exact for the
  piecewise-linear interpolant of the samples (product integration), so second order in the step.
* :class:`StreamingLowPass`: the same filter one sample at a time, for loops.
"""

from __future__ import annotations

import numpy as np

from .._params import check_causal, check_fraction, check_positive_scalar
from . import blocks
from .memory import FullMemory, MemoryHolder, make_memory
from .operators import fft_convolve, hat_weights, product_weights


def fractional_low_pass(x, h: float, order: float, omega_r: float) -> np.ndarray:
    """``(1 + s/omega_r)**-order`` applied causally to samples ``x(t0 + j*h)`` (at rest before ``t0``).

    ``y_j = int_0^{t_j - t_0} g(t) x(t_j - t) dt`` with ``x`` linear between samples: with the
    moments of :func:`product_weights` (``g`` times ``omega_r**order``),
    ``y_j = sum_k x_{j-k}*(A_k - B_k) + x_{j-k-1}*B_k``
    (``k < j``), applied at once by FFT convolution. ``order = 0`` is the identity, ``order = 1``
    the first-order low-pass filter ``1/(1 + s/omega_r)``.

    Examples
    --------
    >>> y = fractional_low_pass(np.ones(2001), 1e-2, 1.0, 1.0)   # 1/(1 + s) on a unit step
    >>> bool(abs(y[-1] - (1 - np.exp(-20.0))) < 1e-12)
    True
    """
    q = check_fraction("order", order)
    x = check_causal(x, h)
    omega_r = check_positive_scalar("omega_r", omega_r)
    if q == 0:
        return x.copy()
    A, B = product_weights(q, float(omega_r), float(h), x.size)
    # the sums stop at k < j: remove the k = j term of A - B (x_0 at lag j)
    y = fft_convolve(x, hat_weights(A, B))[: x.size] - x[0] * (A - B)
    return y * float(omega_r) ** q



class StreamingLowPass(MemoryHolder):
    """``(1 + s/omega_r)**-order`` applied one sample at a time (the signal at rest before ``t0``).

    ``0 < order < 1``: a fractional memory (:mod:`higsym.timedomain.memory`, ``memory="full"``
    or ``"compressed"``) with the kernel ``omega_r**order*t**(order-1)*exp(-omega_r*t)/Gamma(order)``;
    ``order = 1``: the exact update of ``dy/dt = omega_r*(x - y)`` for an input linear between
    samples; ``order = 0``: the identity. Agrees with :func:`fractional_low_pass` on the same samples.
    ``memory_options`` go to the memory, ``compiled=False`` among them for its pure-Python push
    (default: numba-compiled when installed, :mod:`higsym.timedomain._kernels`).

    Examples
    --------
    >>> x = np.sin(0.01 * np.arange(500))
    >>> f = StreamingLowPass(0.32, 2.0, 0.01, 500, memory="full")
    >>> y = [f.push(v) for v in x]
    >>> bool(np.max(np.abs(np.array(y) - fractional_low_pass(x, 0.01, 0.32, 2.0))) < 1e-13)
    True
    """

    def __init__(self, order: float, omega_r: float, h: float, steps: int, memory: str = "compressed",
                 y0: float = 0.0, **memory_options):
        self.order = check_fraction("order", order)
        self.omega_r = check_positive_scalar("omega_r", omega_r)
        self.h = check_positive_scalar("h", h)
        self.memory = (make_memory(memory, self.order, self.omega_r, self.h, steps, self.omega_r**self.order,
                                   **memory_options) if 0 < self.order < 1 else None)
        z = self.omega_r * self.h
        self._E = float(np.exp(-z))
        phi1 = float(-np.expm1(-z) / z)
        psi = float((z + np.expm1(-z)) / (z * z)) if z > 1e-4 else 0.5 - z / 6 + z * z / 24
        self._a, self._b = z * (phi1 - psi), z * psi
        if y0 and self.order != 1:
            raise ValueError(f"y0 (a state before t0) needs order 1; the order {self.order} filter has "
                             + ("no state" if self.order == 0 else "a fractional memory of the input's history"))
        self.y, self.x = float(y0), 0.0
        self.started = False

    def push(self, x: float) -> float:
        """Take the next input sample; return the output at that sample."""
        x = float(x)
        if self.order == 0:
            return x
        if self.memory is not None:
            return self.memory.push(x)[0]
        if self.started:
            self.y = self._E * self.y + self._a * self.x + self._b * x
        self.started, self.x = True, x
        return self.y

    def state_vector(self) -> np.ndarray:
        """The filter's finite state: ``(y, x)``, the output and input at the last sample, for order 1; the
        compressed memory's (:meth:`~higsym.timedomain.memory.CompressedMemory.state_vector`) for a fractional
        order; nothing for order 0.

        Examples
        --------
        >>> f = StreamingLowPass(1.0, 2.0, 0.01, 10)
        >>> _ = [f.push(1.0) for _ in range(3)]
        >>> g = f.copy()
        >>> g.load_state([0.0, 0.0]); g.load_state(f.state_vector())
        >>> g.push(0.5) == f.push(0.5)
        True
        """
        if self.memory is not None:
            return self.memory.state_vector()
        return np.array([self.y, self.x]) if self.order == 1 else np.zeros(0)

    def load_state(self, vector) -> None:
        """Set the state in :meth:`state_vector`'s layout (whether a sample was taken is kept)."""
        v = np.asarray(vector, dtype=float)
        if self.memory is not None:
            self.memory.load_state(v)
            return
        size = 2 if self.order == 1 else 0
        if v.shape != (size,):
            raise ValueError(f"vector must hold {size} numbers (StreamingLowPass.state_vector of order "
                             f"{self.order}); got shape {v.shape}")
        if size:
            self.y, self.x = float(v[0]), float(v[1])

    def set_periodic_past(self, records: list) -> list:
        """The memory set to the infinite periodic past of its input (``records[0]``, as
        :meth:`~higsym.timedomain.memory.CompressedMemory.set_periodic_past`); returns ``[(dH, dK)]``."""
        return [self.memory.set_periodic_past(records[0])] if self.memories() else []

    def kernel_filter(self):
        """``(code, array)`` for a fused sample loop (:mod:`higsym.timedomain.blocks`): the order-1 state as a
        fresh array (written back by :meth:`load_kernel_filter`), a compiled memory's own buffer, or
        ``(None, None)`` for a memory with its Python push.

        Examples
        --------
        >>> StreamingLowPass(1.0, 2.0, 0.01, 10).kernel_filter()[0] == blocks.FILTER_ORDER1
        True
        """
        if self.order == 0:
            return blocks.FILTER_IDENTITY, np.zeros(1)
        if self.memory is None:
            f = np.zeros(blocks.NF)
            f[blocks.F_Y], f[blocks.F_X], f[blocks.F_STARTED] = self.y, self.x, float(self.started)
            f[blocks.F_E], f[blocks.F_A], f[blocks.F_B] = self._E, self._a, self._b
            return blocks.FILTER_ORDER1, f
        if not self.memory.compiled:
            return None, None
        kind = blocks.FILTER_FULL if isinstance(self.memory, FullMemory) else blocks.FILTER_COMPRESSED
        return kind, self.memory._buf

    def load_kernel_filter(self, f: np.ndarray) -> None:
        """The order-1 state back from a fused sample loop's array (:meth:`kernel_filter`)."""
        self.y, self.x, self.started = float(f[blocks.F_Y]), float(f[blocks.F_X]), bool(f[blocks.F_STARTED])


__all__ = ["fractional_low_pass", "StreamingLowPass"]
