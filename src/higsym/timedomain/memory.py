"""Streaming fractional memories: ``int_0^t k(t - s) x(s) ds`` and its derivative, one sample at a time.

The kernel is ``k(tau) = tau**(nu - 1)*exp(-decay*tau)/Gamma(nu)`` (``0 < nu < 1``): with
``decay = 0`` the value is the Riemann-Liouville integral ``I^nu x`` and the derivative
``D^{1-nu} x``; with ``decay = omega_r`` (times ``omega_r**nu``) the value is the filter
``(1 + s/omega_r)**-nu``. The signal is at rest before ``t_0`` and linear between samples;
both memories below are exact for that interpolant up to the stated error.

* :class:`FullMemory`: product integration over the whole history
  (:func:`~higsym.timedomain.operators.product_weights`), ``O(j)`` work at step ``j``;
* :class:`CompressedMemory`: the last :attr:`local` intervals by the same product rule, the
  older history by a sum of exponentials ``k(tau) ~ sum_i w_i*exp(-mu_i*tau)`` on
  ``[local*h, horizon]``, each exponential a recursively updated state, so a step costs
  ``O(1)`` in the record length. The exponentials come from the trapezoidal rule applied to
  ``tau**(nu-1)/Gamma(nu) = sin(pi*nu)/pi * int exp((1-nu)*x - exp(x)*tau) dx``; the nodes far
  to the left (rates far below ``1/horizon``) are lumped into one zero-rate node. The
  constructor measures the kernel's relative error on a dense logarithmic grid of
  ``[local*h, horizon]`` and refines until it is below ``rel_tol`` (:attr:`kernel_error`).
  The history term is then within ``rel_tol*int_0^t |k(t - s)*x(s)| ds`` of the full memory.
"""

from __future__ import annotations

import copy
import functools
import math

import numpy as np

from .._params import check_choice, check_finite_scalar, check_fraction, check_integer, check_step
from . import _kernels
from .operators import hat_weights, product_weights, reciprocal_gamma


def _check(nu: float, decay: float, h: float, steps: int) -> tuple[float, float, float, int]:
    nu = check_fraction("order", nu)
    if not (0.0 < nu < 1.0):
        raise ValueError(f"order must be in (0, 1) for a fractional memory; got {nu}")
    decay = check_finite_scalar("decay", decay)
    if decay < 0:
        raise ValueError(f"decay must be finite and >= 0; got {decay}")
    return nu, decay, check_step(h), check_integer("steps", steps, 2)


class _Memory:
    """What both memories share: the kernel, the local product-rule weights and the start term.

    The state lives in one float array ``_buf`` (a header, then every array as a view into it),
    so that the compiled push (:mod:`higsym.timedomain._kernels`) and the Python one work on
    the same memory; ``compiled`` selects the push (``None``: compiled when numba is installed).
    """

    def __init__(self, nu: float, decay: float, h: float, steps: int, local: int, scale: float, size: int,
                 count: int, length: int, compiled: bool | None = None):
        self.nu, self.decay, self.h, self.steps = _check(nu, decay, h, steps)
        self.scale = float(scale)
        self.compiled = _kernels.use_compiled(compiled)
        self._buf = np.zeros(_kernels.M_HEADER + length)
        self._buf[:_kernels.M_HEADER] = (-1, 0.0, self.h, self.nu, self.decay, self.scale, size, count,
                                         reciprocal_gamma(self.nu))
        A, B = product_weights(self.nu, self.decay, self.h, local + 1)
        self.A = A * self.scale
        self.B = B * self.scale

    @property
    def j(self) -> int:
        """The index of the last sample taken (-1: none yet)."""
        return int(self._buf[_kernels.M_J])

    @j.setter
    def j(self, value: int) -> None:
        self._buf[_kernels.M_J] = value

    @property
    def x0(self) -> float:
        """The first sample (the step at ``t0``)."""
        return float(self._buf[_kernels.M_X0])

    @x0.setter
    def x0(self, value: float) -> None:
        self._buf[_kernels.M_X0] = value

    def copy(self):
        """An independent memory in the same state (its own buffer; the next pushes of both agree bit for bit)."""
        new = copy.copy(self)
        new._buf = self._buf.copy()
        new._views()
        return new

    def _views(self) -> None:  # pragma: no cover - each memory names its own views
        raise NotImplementedError

    def kernel(self, tau: float) -> float:
        if tau <= 0:
            return math.inf
        return self.scale * math.exp((self.nu - 1) * math.log(tau) - self.decay * tau) * reciprocal_gamma(self.nu)


class FullMemory(_Memory):
    """Exact product integration over the whole history (``O(j)`` per step).

    Examples
    --------
    >>> m = FullMemory(0.5, 0.0, 0.01, 101)
    >>> v = [m.push(1.0) for _ in range(101)][-1]     # I^0.5 of a unit step at t = 1
    >>> round(v[0], 12) == round(2 / math.sqrt(math.pi), 12)
    True
    """

    def __init__(self, nu: float, decay: float, h: float, steps: int, scale: float = 1.0,
                 compiled: bool | None = None):
        steps = check_integer("steps", steps, 2)
        super().__init__(nu, decay, h, steps, 0, scale, steps, 0, 5 * steps, compiled)
        A, B = product_weights(self.nu, self.decay, self.h, self.steps)
        self._views()
        self.A_all[:] = A * self.scale
        self.c_all[:] = hat_weights(A, B) * self.scale
        self.tail[:] = (A - B) * self.scale

    def _views(self) -> None:
        self.x, self.slope, self.A_all, self.c_all, self.tail = _kernels.python(_kernels.full_views)(self._buf)

    def state_vector(self) -> np.ndarray:
        """The samples and slopes taken so far (``x`` then ``slope``, each ``steps`` long: the whole history).

        Examples
        --------
        >>> m = FullMemory(0.5, 0.0, 0.01, 4)
        >>> _ = m.push(1.0)
        >>> m.state_vector().tolist()
        [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
        """
        return np.concatenate([self.x, self.slope])

    def load_state(self, vector) -> None:
        """Set the history from :meth:`state_vector`'s layout (the sample count ``j`` is kept)."""
        v = np.asarray(vector, dtype=float)
        n = self.x.size
        if v.shape != (2 * n,):
            raise ValueError(f"vector must hold {2 * n} numbers (FullMemory.state_vector); got shape {v.shape}")
        self.x[:], self.slope[:] = v[:n], v[n:]
        self.x0 = float(self.x[0])

    def push(self, value: float) -> tuple[float, float]:
        """Take ``x(t_j)`` for the next ``j``; return ``(value, derivative)`` of the memory at ``t_j``."""
        if self.compiled:
            if self.j + 1 >= self.steps:
                raise ValueError(f"the memory was sized for steps={self.steps} samples; give a larger steps")
            return _kernels.full_push(self._buf, float(value))
        j = self.j = self.j + 1
        if j >= self.steps:
            raise ValueError(f"the memory was sized for steps={self.steps} samples; give a larger steps")
        self.x[j] = value
        if j == 0:
            self.x0 = value
            return 0.0, (math.copysign(math.inf, value) if value else 0.0)
        self.slope[j - 1] = (value - self.x[j - 1]) / self.h
        y = float(np.dot(self.c_all[: j + 1], self.x[j::-1])) - self.x0 * self.tail[j]
        d = float(np.dot(self.A_all[:j], self.slope[j - 1::-1])) + self.x0 * self.kernel(j * self.h)
        return float(y), float(d)


def exponential_sum(nu: float, tau_min: float, tau_max: float, rel_tol: float = 1e-10,
                    points: int = 4000) -> tuple[np.ndarray, np.ndarray, float]:
    """Rates ``lam`` and weights ``w`` with ``|sum w*exp(-lam*tau) - tau**(nu-1)/Gamma(nu)|`` below
    ``rel_tol`` times the kernel on ``[tau_min, tau_max]``; returns ``(lam, w, measured error)``.

    The fit (4000 kernel values against each trial sum, about 10 ms) is kept per process for the
    64 argument sets used last (a step study and both variants of a loop ask for the same memory
    again); the arrays returned are copies.

    Examples
    --------
    >>> lam, w, err = exponential_sum(0.4, 1e-4, 1e2)
    >>> bool(err < 1e-10), lam.size < 200
    (True, True)
    """
    lam, w, err = _exponential_sum(float(nu), float(tau_min), float(tau_max), float(rel_tol), int(points))
    return lam.copy(), w.copy(), err


@functools.lru_cache(maxsize=64)
def _exponential_sum(nu: float, tau_min: float, tau_max: float, rel_tol: float, points: int):
    """:func:`exponential_sum` itself (cached)."""
    c = math.sin(math.pi * nu) / math.pi
    taus = np.geomspace(tau_min, tau_max, points)
    exact = np.exp((nu - 1) * np.log(taus)) * reciprocal_gamma(nu)
    step, margin = 0.6, 12.0
    for _ in range(40):
        x_hi = math.log(50.0 / tau_min)
        x_lo = -math.log(tau_max) - margin
        k = np.arange(math.floor(x_lo / step), math.ceil(x_hi / step) + 1)
        x = k * step
        lam = np.exp(x)
        w = c * step * np.exp((1 - nu) * x)
        # every node left of x[0] (rates far below 1/tau_max) acts as rate 0: one lumped node
        lumped = c * step * math.exp((1 - nu) * (x[0] - step)) / -math.expm1(-(1 - nu) * step)
        lam = np.concatenate([[0.0], lam])
        w = np.concatenate([[lumped], w])
        approx = np.exp(-np.multiply.outer(taus, lam)) @ w
        err = float(np.max(np.abs(approx - exact) / exact))
        if err <= rel_tol:
            return lam, w, err
        step *= 0.85
        margin += 3.0
    raise ArithmeticError(f"no exponential sum reached rel_tol={rel_tol} (last error {err:.3g})")  # pragma: no cover


class CompressedMemory(_Memory):
    """The last ``local`` intervals exact, the older history as a sum of exponentials (``O(1)`` per step).

    Parameters
    ----------
    nu, decay, h : the kernel and the step (module docstring)
    steps : int
        The record's length in samples (the exponential sum is valid up to ``steps*h``).
    rel_tol : float
        The kernel's relative error bound on ``[local*h, steps*h]``.
    local : int
        Intervals taken by the exact product rule.

    Examples
    --------
    >>> full, fast = FullMemory(0.3, 0.0, 1e-3, 3000), CompressedMemory(0.3, 0.0, 1e-3, 3000)
    >>> x = np.sin(np.arange(3000) * 1e-2)
    >>> d = max(abs(a[0] - b[0]) for a, b in zip(map(full.push, x), map(fast.push, x)))
    >>> bool(d < 1e-9)
    True
    """

    def __init__(self, nu: float, decay: float, h: float, steps: int, scale: float = 1.0,
                 rel_tol: float = 1e-10, local: int = 16, compiled: bool | None = None):
        local = check_integer("local", local, 1)
        nu, _, h, steps = _check(nu, decay, h, steps)
        lam, w, kernel_error = exponential_sum(nu, local * h, max(steps, local + 2) * h, rel_tol)
        M = lam.size
        super().__init__(nu, decay, h, steps, local, scale, local, M, 2 * (local + 1) + 7 * M + 2 * local + 1,
                         compiled)
        self.local = local
        self.kernel_error = kernel_error
        mu = lam + self.decay
        z = mu * self.h
        E = np.exp(-z)
        small = z < 1e-4
        zs = np.where(small, 1.0, z)
        phi1 = np.where(small, 1 - z / 2 + z * z / 6, -np.expm1(-zs) / zs)
        psi = np.where(small, 0.5 - z / 6 + z * z / 24, (zs + np.expm1(-zs)) / (zs * zs))
        A, B = self.A, self.B
        self._views()
        self.A[:], self.B[:] = A, B
        self.E[:] = E
        self.a[:], self.b[:] = self.h * (phi1 - psi), self.h * psi  # H <- E*H + a*x_k + b*x_{k+1}
        self.c[:] = self.h * phi1  # K <- E*K + c*slope_k
        self.w_far[:] = w * np.exp(-mu * local * self.h) * self.scale
        self.cw = hat_weights(self.A[:local].copy(), self.B[:local].copy())  # local value weights (lags < local)

    def _views(self) -> None:
        # every array a view into the state buffer: H, K the exponentials' states, ring the local window
        (self.A, self.B, self.E, self.a, self.b, self.c, self.w_far, self.H, self.K, self.ring,
         self.ring_slope) = _kernels.python(_kernels.compressed_views)(self._buf)

    @property
    def state_size(self) -> int:
        """The length of :meth:`state_vector`."""
        return 2 * (self.E.size - 1) + self.ring.size + self.ring_slope.size

    def state_vector(self) -> np.ndarray:
        """The memory's finite state: the exponentials' ``H[1:]``, ``K[1:]`` (all but the lumped rate-0 node
        ``H[0]``, ``K[0]``, the history beyond the horizon, which does not decay), the local window ``ring``
        and its slopes ``ring_slope``. The rate-0 node, the first sample ``x0`` and the count ``j`` are the
        memory's context: :meth:`copy` keeps them, :meth:`load_state` leaves them.

        Examples
        --------
        >>> m = CompressedMemory(0.5, 0.0, 0.01, 100)
        >>> for x in np.sin(np.arange(50) * 0.1):
        ...     _ = m.push(x)
        >>> c = m.copy()
        >>> c.load_state(np.zeros(m.state_size)); c.load_state(m.state_vector())
        >>> c.push(0.3) == m.push(0.3)
        True
        """
        return np.concatenate([self.H[1:], self.K[1:], self.ring, self.ring_slope])

    def load_state(self, vector) -> None:
        """Set the state in :meth:`state_vector`'s layout (the rest of the memory kept)."""
        v = np.asarray(vector, dtype=float)
        if v.shape != (self.state_size,):
            raise ValueError(f"vector must hold {self.state_size} numbers (CompressedMemory.state_vector); "
                             f"got shape {v.shape}")
        n, L = self.E.size - 1, self.ring.size
        self.H[1:], self.K[1:] = v[:n], v[n:2 * n]
        self.ring[:], self.ring_slope[:] = v[2 * n:2 * n + L], v[2 * n + L:]

    @property
    def rates(self) -> np.ndarray:
        """The decay rates ``mu_i`` of the exponentials in :meth:`state_vector` (``H[1:]``; ``inf``: idle)."""
        with np.errstate(divide="ignore"):
            return -np.log(self.E[1:]) / self.h

    @property
    def leaving(self) -> float:
        """The sample that leaves the local window at the next push (``ring[local]``)."""
        return float(self.ring[self.local])

    def lump_slow_modes(self, period: float, threshold: float) -> None:
        """The exponentials slower than ``threshold/period`` (the rate-0 node among them) made one decaying mode,
        at the fastest of their rates with the sum of their weights; the others idle (``E = 0``, no weight).

        Over an infinite past whose input has a mean, a rate-0 node would add the mean forever where the
        exponentials it stands for forget it; in the periodic steady state every mode with
        ``rate*period << 1`` adds its weight times the same mean-free signal, to first order in
        ``rate*period``, so lumping them moves the memory's value by about ``threshold`` of their share
        (:func:`higsym.orbits.pastmap.SLOW_MODES`).

        Examples
        --------
        >>> m = CompressedMemory(0.5, 0.0, 0.01, 10000)
        >>> m.lump_slow_modes(1.0, 1e-3)
        >>> bool(m.E[0] < 1.0)
        True
        """
        h = self.h
        with np.errstate(divide="ignore"):
            rate = -np.log(self.E) / h  # the rate-0 node: 0
        slow = np.flatnonzero(rate * period < threshold)
        if slow.size == 0:
            return
        keep = int(slow[np.argmax(rate[slow])])
        z = float(rate[keep]) * h
        if z == 0.0:  # nothing but the rate-0 node: a rate below the slowest exponential's and the threshold
            fast = rate[rate > 0]
            z = min(threshold / period, float(np.min(fast)) / 2 if fast.size else math.inf) * h
        phi1, psi = 1 - z / 2 + z * z / 6, 0.5 - z / 6 + z * z / 24  # as the constructor for z < 1e-4
        self.w_far[keep] = float(np.sum(self.w_far[slow]))
        self.E[keep], self.a[keep], self.b[keep], self.c[keep] = math.exp(-z), h * (phi1 - psi), h * psi, h * phi1
        others = slow[slow != keep]
        self.w_far[others] = self.E[others] = self.a[others] = self.b[others] = self.c[others] = 0.0  # idle
        self.H[others] = self.K[others] = 0.0

    def set_periodic_past(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The exponentials set to the infinite periodic past of the input: ``q`` holds the sample that left the
        local window (:attr:`leaving`) before one period of pushes and after each; ``H`` and ``K`` become the
        periodic steady states of their recursions (:func:`periodic_steady_state`), the start's step ``x0`` is
        removed. Returns the changes of ``H`` and ``K``.

        Examples
        --------
        >>> m = CompressedMemory(0.5, 0.0, 0.01, 1000)
        >>> q = np.ones(11)
        >>> dH, dK = m.set_periodic_past(q)
        >>> bool(np.all(dK == 0)), m.x0
        (True, 0.0)
        """
        H0, K0 = self.H.copy(), self.K.copy()
        fH = np.outer(self.a, q[:-1]) + np.outer(self.b, q[1:])
        fK = np.outer(self.c, np.diff(q) / self.h)
        self.H[:] = periodic_steady_state(self.E.copy(), fH, False)
        self.K[:] = periodic_steady_state(self.E.copy(), fK, True)
        self.x0 = 0.0
        return self.H - H0, self.K - K0

    def push(self, value: float) -> tuple[float, float]:
        """Take ``x(t_j)`` for the next ``j``; return ``(value, derivative)`` of the memory at ``t_j``."""
        if self.compiled:
            return _kernels.compressed_push(self._buf, float(value))
        j = self.j = self.j + 1
        L = self.local
        if j == 0:
            self.x0 = value
            self.ring[0] = value
            return 0.0, (math.copysign(math.inf, value) if value else 0.0)
        if j >= L + 1:  # the sample pair leaving the local window enters the exponentials
            xa, xb = self.ring[L - 1], self.ring[L]  # x_{j-L}, x_{j-L-1} before the shift
            self.H *= self.E
            self.H += self.a * xb + self.b * xa
            self.K *= self.E
            self.K += self.c * ((xa - xb) / self.h)
        slope = (value - self.ring[0]) / self.h
        self.ring[1:] = self.ring[:-1]
        self.ring[0] = value
        self.ring_slope[1:] = self.ring_slope[:-1]
        self.ring_slope[0] = slope
        m = min(j, L)
        # value: sum_{lags < m} (A - B)*x_{j-lag} + B*x_{j-lag-1}
        y = float(np.dot(self.A[:m] - self.B[:m], self.ring[:m]) + np.dot(self.B[:m], self.ring[1:m + 1]))
        d = float(np.dot(self.A[:m], self.ring_slope[:m]))
        if j > L:
            y += float(np.dot(self.w_far, self.H))
            d += float(np.dot(self.w_far, self.K))
        return float(y), float(d + self.x0 * self.kernel(j * self.h))


def periodic_steady_state(E: np.ndarray, f: np.ndarray, mean_free: bool) -> np.ndarray:
    """The state after the last of ``f`` (``f[:, k]``, ``k = 0..M-1``, oldest first) of ``S <- E*S + f`` (per row)
    for ``f`` repeated forever: ``sum_m E**m f[-1-m]/(1 - E**M)``, written as ``mean(f)/(1 - E)`` (0 when
    ``mean_free``: the slopes of a periodic signal) plus ``sum_m (E**m - 1) f~[-1-m]/(1 - E**M)`` of the mean-free
    part ``f~`` (whose plain sum is 0), so that rows with ``E`` next to 1 lose no digits; ``E == 1`` takes the limit
    ``-m/M`` of the factor (the mean-free part of a pure sum).

    Examples
    --------
    >>> E, f = np.array([0.5]), np.array([[1.0, 1.0]])
    >>> periodic_steady_state(E, f, False).tolist()   # 1/(1 - 0.5)
    [2.0]
    """
    M = f.shape[1]
    m = np.arange(M)
    near = E > 0.5
    lE = np.log1p(np.where(near, E, 1.0) - 1.0)  # E - 1 is exact
    one = E >= 1.0
    power = np.where(near[:, None], np.expm1(np.multiply.outer(lE, m)), np.power.outer(E, m) - 1.0)  # E**m - 1
    with np.errstate(divide="ignore", invalid="ignore"):
        factor = np.where(one[:, None], -m[None, :] / M,
                          power / np.where(near, -np.expm1(M * lE), 1.0 - E ** M)[:, None])
        base = np.where(one | mean_free, 0.0, f.mean(axis=1) / (1.0 - E))
    tilde = f - f.mean(axis=1, keepdims=True)
    return base + np.sum(factor * tilde[:, ::-1], axis=1)


MEMORIES = {"full": FullMemory, "compressed": CompressedMemory}


def make_memory(kind: str, nu: float, decay: float, h: float, steps: int, scale: float = 1.0, **options):
    """A :class:`FullMemory` (``kind="full"``) or :class:`CompressedMemory` (``"compressed"``).

    Examples
    --------
    >>> m = make_memory("full", 0.5, 0.0, 1e-3, 1001)   # I^{1/2} streamed on h = 1e-3
    >>> for _ in range(1000):
    ...     value, rate = m.push(1.0)
    >>> bool(abs(value - 2 * np.sqrt(0.999 / np.pi)) < 1e-6)   # a unit step: 2 sqrt(t/pi)
    True
    """
    return MEMORIES[check_choice("memory", kind, MEMORIES)](nu, decay, h, steps, scale, **options)


class MemoryHolder:
    """A runner or filter whose fractional memory, if any, is its ``memory`` attribute: the part of the explicit
    runner state (:class:`~higsym.element.Runner`) every such holder shares.

    :meth:`copy` is an independent holder in the same state (the memory copied, the rest shallow);
    :meth:`memories` the compressed memory whose states end the holder's ``state_vector()``.

    Examples
    --------
    >>> class Holder(MemoryHolder):
    ...     def __init__(self, memory):
    ...         self.memory = memory
    >>> h = Holder(make_memory("compressed", 0.5, 0.0, 1e-2, 100))
    >>> c = h.copy()
    >>> c.memory is not h.memory, h.memories() == (h.memory,), Holder(None).copy().memories()
    (True, True, ())
    """

    memory: FullMemory | CompressedMemory | None

    def copy(self):
        """An independent holder in the same state (its memory copied)."""
        new = copy.copy(self)
        new.memory = self.memory.copy() if self.memory is not None else None
        return new

    def memories(self) -> tuple:
        """The compressed fractional memory whose states end ``state_vector()`` (none without one)."""
        return (self.memory,) if isinstance(self.memory, CompressedMemory) else ()


__all__ = ["FullMemory", "CompressedMemory", "MemoryHolder", "MEMORIES", "exponential_sum", "make_memory",
           "periodic_steady_state"]
