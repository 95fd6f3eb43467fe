"""Reset elements: the Clegg integrator, FORE and the generalized FORE (GFORE), through the element contract.

The model of the reset-control literature (Clegg 1958; Horowitz and Rosenbaum's FORE; Guo, Wang and
Xie's generalized FORE), with the state ``x``, the input ``e`` and the output ``u``:

* between resets ``dx/dt = -omega_r*x + e`` (``omega_r = 0``: the Clegg integrator);
* when ``e`` crosses zero, ``x(t+) = gamma_r*x(t)`` (the reset ratio, or after-reset value;
  ``gamma_r = 0``: the full reset of Clegg and FORE; ``gamma_r = 1``: no reset, the base linear filter);
* ``u = k*x`` (the Clegg integrator's gain is ``omega_i``).

For ``e = e_hat*sin(omega*t)`` the periodic steady state is derived in :mod:`higsym.symbolic.reset` from
that model (the flow between resets by ``dsolve``, the state after a reset from both resets of a period)
and its harmonics ``N_n = (b_n + 1j*a_n)/e_hat`` (docs/conventions.md) reduce to the literature's form
(Saikumar, Heinen, HosseinNia 2021, eqs. (13)-(14); Guo, Wang, Xie's ``Theta_rho``), with
``rho = omega_r/omega`` and ``E = exp(-pi*rho)``:

    ``Theta = (2/pi)*(1 - gamma_r)*(1 + E)/((1 + gamma_r*E)*(1 + rho**2))``,
    ``N_1 = k*(1 + 1j*Theta)/(1j*omega + omega_r)``, ``N_n = k*1j*Theta/(1j*n*omega + omega_r)`` (odd ``n >= 3``),
    even ``N_n = 0``.

The Clegg integrator's ``N_1 = omega_i*(1 + 4j/pi)/(1j*omega)``: ``1.62*omega_i/omega`` at ``-38.15`` degrees.
Evaluated by the emitted code of :mod:`higsym._generated` (``reset_numpy``, ``reset_mpmath``) in float64 or
at ``dps`` digits; the emitted code passed the verification gate (:mod:`higsym.verification`).

The steady state exists at every ``omega > 0`` for the allowed reset ratios ``-1 < gamma_r <= 1``:
``1 + gamma_r*E > 0`` (it would vanish only for ``gamma_r <= -1``, where the state after a reset grows
without bound: ``|gamma_r*E| < 1`` is also the rate at which the steady state attracts).
"""

from __future__ import annotations

import copy
import importlib
import math
from typing import Any

import mpmath
import numpy as np

from . import _params
from ._mp import broadcast, guarded, rounded
from .element import ElementBase, Sector
from .periodic import SimulatedPeriodicMap
from .timedomain import _kernels
from .timedomain import blocks as B


def generated_kernels():
    """``(reset_numpy, reset_mpmath)`` of :mod:`higsym._generated`, imported on first use.

    Imported by name on first use (as :func:`higsym.harmonics.generated_kernels` imports the HIGS'
    kernels), so that ``import higsym`` works and the emitter can regenerate a missing or broken copy.

    Examples
    --------
    >>> numpy_kernel, mpmath_kernel = generated_kernels()
    >>> numpy_kernel.__name__
    'higsym._generated.reset_numpy'
    """
    return (importlib.import_module("higsym._generated.reset_numpy"),
            importlib.import_module("higsym._generated.reset_mpmath"))


def check_reset_ratio(value: Any) -> float:
    """``gamma_r`` as a float in ``(-1, 1]`` (the range of the GFORE literature; 1 is no reset).

    Examples
    --------
    >>> check_reset_ratio(0.5)
    0.5
    >>> check_reset_ratio(-1)
    Traceback (most recent call last):
    ...
    ValueError: gamma_r must be in (-1, 1] (-1 < gamma_r <= 1: the reset ratio of a GFORE); got -1
    """
    if np.ndim(value) != 0:
        raise TypeError(f"gamma_r must be a scalar; got {value!r}")
    x = float(_params.check_finite_scalar("gamma_r", value))
    if not (-1.0 < x <= 1.0):
        raise ValueError(f"gamma_r must be in (-1, 1] (-1 < gamma_r <= 1: the reset ratio of a GFORE); got {value!r}")
    return x


#: ``(exp(-z), p(z), g(z))``: ``p = (1 - exp(-z))/z``, ``g = (z - 1 + exp(-z))/z**2`` (``p(0) = 1``,
#: ``g(0) = 1/2``), without cancellation for small ``z``: the compiled kernel's own function, run by Python here
_exp_step = _kernels.python(B.exp_step)


class ResetRunner:
    """The reset element one sample at a time, exact for an input linear between samples.

    Between samples the flow ``dx/dt = -omega_r*x + v`` is integrated exactly for the linear input;
    where ``v`` crosses zero inside a step (or reaches it at the step's end) the crossing is located on
    that line, the state flows to it, is reset to ``gamma_r*x`` and flows on. ``jumps`` lists the output's
    jumps of the last step as ``(theta, size)`` (``theta`` the fraction of the step). In a loop the input at
    the step's end depends on that jump: :meth:`amend` takes the step again from the reset with the input
    the loop finds once it has split its own step there (:meth:`higsym.loop.Loop.simulate`).

    Examples
    --------
    >>> r = ResetRunner(0.0, 0.0, 1.0, 0.5)           # the Clegg integrator, step 0.5
    >>> [r.step(v) for v in (1.0, 1.0, -1.0)], r.jumps
    ([0.0, 0.5, -0.125], [(0.5, -0.625)])
    >>> r.amend(-3.0)                                 # the reset kept at theta = 0.5, the input -3 at the end
    -0.375
    """

    passed = 0.0
    mode = 1

    def __init__(self, omega_r: float, gamma_r: float, k: float, h: float, x: float = 0.0):
        self.omega_r, self.gamma_r, self.k, self.h = float(omega_r), float(gamma_r), float(k), float(h)
        self.x, self.v, self.jumps = float(x), None, []
        self.resets, self._after = 0, 0.0
        self._full = _exp_step(self.omega_r * self.h)

    def _flow(self, x: float, a: float, b: float, dt: float, coeffs=None) -> float:
        """The state after ``dt`` from ``x`` for the input going linearly from ``a`` to ``b``."""
        ez, p, g = coeffs if coeffs is not None else _exp_step(self.omega_r * dt)
        return ez * x + dt * (a * p + (b - a) * g)

    def step(self, v: float) -> float:
        """The next input sample; returns the output ``k*x`` at it."""
        self.jumps = []
        a, b = self.v, float(v)
        if a is not None:
            if a * b < 0 or (b == 0 and a != 0):  # v crosses zero at the fraction theta of the step
                theta = a / (a - b)
                before = self._flow(self.x, a, 0.0, theta * self.h)
                after = self.gamma_r * before
                self.jumps = [(theta, self.k * (after - before))]
                self.resets, self._after = self.resets + 1, after
                self.x = self._flow(after, 0.0, b, (1 - theta) * self.h)
            else:
                self.x = self._flow(self.x, a, b, self.h, self._full)
        self.v = b
        return self.k * self.x

    def amend(self, v: float) -> float:
        """The last step, if it reset, again with the input ``v`` at its end: the reset kept at the crossing
        :meth:`step` located, the state after it flowing on to ``v`` (a step without a reset is left as it
        was); returns the output ``k*x``. The compiled loop's :func:`~higsym.timedomain.blocks.reset_amend`.
        """
        if self.jumps:
            theta = self.jumps[0][0]
            self.x = self._flow(self._after, 0.0, float(v), (1 - theta) * self.h)
            self.v = float(v)
        return self.k * self.x

    def state(self) -> dict:
        """``{"x": x}``, the state after the last sample."""
        return {"x": self.x}

    def state_vector(self) -> np.ndarray:
        """``(x, v)``: the state and the input at the last sample (``v`` NaN before the first sample). The last
        step's jumps (for :meth:`amend`) and the count of resets are kept by :meth:`copy`, left by
        :meth:`load_state`.

        Examples
        --------
        >>> r = ResetRunner(0.0, 0.0, 1.0, 0.5)
        >>> _ = [r.step(v) for v in (1.0, 1.0)]
        >>> c = r.copy()
        >>> c.load_state([9.0, 9.0]); c.load_state(r.state_vector())
        >>> c.step(-1.0) == r.step(-1.0), r.state_vector().tolist()
        (True, [-0.125, -1.0])
        """
        return np.array([self.x, math.nan if self.v is None else self.v])

    def load_state(self, vector) -> None:
        """Set ``(x, v)`` (:meth:`state_vector`; ``v`` NaN: no sample taken yet)."""
        v = np.asarray(vector, dtype=float)
        if v.shape != (2,):
            raise ValueError(f"vector must hold 2 numbers (x, v: ResetRunner.state_vector); got shape {v.shape}")
        self.x, self.v = float(v[0]), None if math.isnan(v[1]) else float(v[1])

    def copy(self) -> "ResetRunner":
        """An independent runner in the same state."""
        new = copy.copy(self)
        new.jumps = list(self.jumps)
        return new

    def kernel_core(self, block) -> bool:
        """Lay the runner out as the core of a fused sample loop (:class:`higsym.timedomain.blocks.Block`)."""
        s = np.zeros(B.NR)
        s[B.R_WR], s[B.R_GAMMA], s[B.R_K], s[B.R_H] = self.omega_r, self.gamma_r, self.k, self.h
        s[B.R_EZ], s[B.R_P], s[B.R_G] = self._full
        s[B.R_X], s[B.R_RESETS], s[B.R_AFTER] = self.x, self.resets, self._after
        if self.jumps:
            s[B.R_THETA], s[B.R_SIZE], s[B.R_JUMPED] = self.jumps[0][0], self.jumps[0][1], 1.0
        if self.v is not None:
            s[B.R_V], s[B.R_HAS_V] = self.v, 1.0
        return block.set_reset(self, s)

    def load_slots(self, s: np.ndarray) -> None:
        """The state back from a fused sample loop's slots (:meth:`kernel_core`)."""
        self.x, self.resets, self._after = float(s[B.R_X]), int(s[B.R_RESETS]), float(s[B.R_AFTER])
        self.v = float(s[B.R_V]) if s[B.R_HAS_V] else None
        self.jumps = [(float(s[B.R_THETA]), float(s[B.R_SIZE]))] if s[B.R_JUMPED] else []

    def run_loop(self, feed) -> int | None:
        """The whole sample loop of ``feed`` (:class:`~higsym.timedomain.blocks.LoopFeed`) in one compiled call,
        the same samples and resets as :meth:`step` in a loop (and, in a loop, :meth:`amend` after each reset,
        the loop's step split there); ``None`` (nothing done) without numba.

        Examples
        --------
        >>> from higsym.timedomain.blocks import LoopFeed
        >>> feed = LoopFeed.open_loop(np.array([1.0, 1.0, -1.0]))
        >>> r = ResetRunner(0.0, 0.0, 1.0, 0.5)
        >>> r.run_loop(feed), feed.w.tolist(), r.jumps
        (3, [0.0, 0.5, -0.125], [(0.5, -0.625)])
        """
        if not _kernels.ENABLED:
            return None

        def make():
            block = B.Block.of_core(self)
            block.split_at_jumps()  # the block's output is this runner's: its jumps are the loop's to split at
            return block

        return B.drive(make, feed)


class ResetPeriodicMap(SimulatedPeriodicMap):
    """The reset element's periodic map, exact: the output's harmonics in closed form for a band-limited input.

    For the input ``v(t) = sum_k V_k exp(j*k*omega*t)`` (two-sided, :mod:`higsym.periodic`) the state is
    ``x = x_p + c_i*exp(-omega_r*(t - t_i))`` on ``[t_i, t_i+1)`` between the zero crossings ``t_i`` of ``v``
    (located on the trigonometric polynomial by safeguarded Newton), with ``x_p`` the base linear filter's
    periodic response ``X_k = V_k/(j*k*omega + omega_r)`` and the ``c_i`` from the resets
    ``x(t_i+) = gamma_r*x(t_i-)`` around the period (a cyclic recurrence, solved in closed form). Its
    Fourier coefficients are ``k*(X_k + (1/T)*sum_i c_i*exp(-j*k*omega*t_i)*(1 - exp(-z*Delta_i))/z)``,
    ``z = omega_r + j*k*omega``: exact at every ``k`` (no sampling, no aliasing). The Jacobian is by central
    exact too (:meth:`jacobian`: the crossings move by ``-dv(t_i)/v'(t_i)``, the reset constants follow).

    Examples
    --------
    >>> pm = CleggIntegrator().periodic(1.0, 256)
    >>> V = np.zeros(129, dtype=complex); V[1] = -0.5j            # v = sin(t)
    >>> W = pm(V)
    >>> bool(abs(W[1] / V[1] - CleggIntegrator().describing_function(1.0)) < 1e-14)
    True
    """

    def __init__(self, element: ResetElement, omega: float, samples: int, variant: str = "paper"):
        super().__init__(element, omega, samples, variant)
        self.omega_r, self.gamma_r, self.gain = element.float_parameters

    def crossings(self, V: np.ndarray) -> np.ndarray:
        """The sign changes of ``v`` in ``[0, T)``, sorted (``v`` from its harmonics ``V``)."""
        M, T, w = self.M, self.T, self.omega
        k = self.k
        v = np.fft.irfft(V * M, n=M)
        nxt = np.roll(v, -1)
        idx = np.flatnonzero((v * nxt < 0) | ((nxt == 0) & (v != 0)))
        h = T / M
        kw = 1j * k[1:] * w
        Vp = V[1:]
        lo, hi = idx * h, (idx + 1) * h
        fa = v[idx]
        t = lo + h * fa / (fa - nxt[idx])
        for _ in range(40):  # Newton on v(t) for all crossings at once, kept inside the brackets
            ph = np.exp(np.multiply.outer(t, kw))
            f = V[0].real + 2 * np.real(ph @ Vp)
            df = 2 * np.real(ph @ (kw * Vp))
            left = (f < 0) == (fa < 0)
            lo, fa, hi = np.where(left, t, lo), np.where(left, f, fa), np.where(left, hi, t)
            with np.errstate(divide="ignore", invalid="ignore"):
                t_new = t - f / df
            bad = ~((lo < t_new) & (t_new < hi))
            t_new = np.where(bad, 0.5 * (lo + hi), t_new)
            done = np.max(np.abs(t_new - t), initial=0.0) <= 1e-15 * T
            t = t_new
            if done:
                break
        return np.sort(np.mod(t, T))

    def __call__(self, V: np.ndarray) -> np.ndarray:
        V = np.asarray(V, dtype=complex)
        self._V = V.copy()
        M, T, w = self.M, self.T, self.omega
        k = self.k
        z = self.omega_r + 1j * k * w
        X = np.zeros(k.size, dtype=complex)
        if self.omega_r > 0:
            X = V / z
        else:
            X[1:] = V[1:] / z[1:]
        tc = self.crossings(V)
        m = tc.size
        W = X.copy()
        c = np.zeros(m)
        if m:
            xp = X[0].real + 2 * np.real(np.exp(1j * np.outer(tc, k[1:] * w)) @ X[1:])
            width = np.diff(np.concatenate([tc, [tc[0] + T]]))
            d = np.exp(-self.omega_r * width)  # decay over segment i
            g = self.gamma_r
            a = (g - 1) * xp
            # c_i = a_i + g*d_{i-1}*c_{i-1} around the cycle: c_{m-1} = alpha + beta*c_{m-1}
            alpha, beta = 0.0, 1.0
            for i in range(m):
                alpha, beta = a[i] + g * d[i - 1] * alpha, g * d[i - 1] * beta
            last = alpha / (1 - beta)
            prev = last
            for i in range(m):
                c[i] = a[i] + g * d[i - 1] * prev
                prev = c[i]
            zw = np.outer(width, z)  # segment integrals (1 - exp(-z*Delta))/z, Delta for z -> 0
            with np.errstate(invalid="ignore", divide="ignore"):
                seg = np.where(np.abs(z)[None, :] > 0, -np.expm1(-zw) / np.where(z == 0, 1, z)[None, :],
                               width[:, None])
            W = W + (c * 1.0) @ (np.exp(-1j * np.outer(tc, k * w)) * seg) / T
        W = self.gain * W
        # the samples (the core output the orbit reports) and the resets
        t = self.t
        xs = np.fft.irfft(X * M, n=M)
        if m:
            seg_of = (np.searchsorted(tc, t, side="right") - 1) % m
            since = np.mod(t - tc[seg_of], T)
            xs = xs + c[seg_of] * np.exp(-self.omega_r * since)
        self._tc, self._c, self._X = tc, c, X
        self.last = dict(v=np.fft.irfft(V * M, n=M), w=self.gain * xs, mode=np.ones(M, dtype=np.int8), switches=m,
                         jumps=[])
        return W

    def jacobian(self, ks: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``(A, B)`` with ``dW_k = sum_l A[k, l]*dV_l + B[k, l]*conj(dV_l)`` at the last call, in closed form.

        Every real quantity ``q`` of the map (a crossing time, a reset constant ``c_i``) moves as
        ``dq = sum_l g_l*dV_l + conj(g_l)*conj(dV_l)``: a crossing by ``dt_i = -dv(t_i)/v'(t_i)``, the
        constants through the recurrence (the same cyclic solve, on the gradients), ``W_k`` through ``X_k``
        and the segment integrals' ends.
        """
        ks = np.asarray(ks)
        w, T, g = self.omega, self.T, self.gamma_r
        V, X, tc, c = self._V, self._X, self._tc, self._c
        z = self.omega_r + 1j * ks * w
        A = np.diag(self.gain / z).astype(complex)
        B = np.zeros_like(A)
        m = tc.size
        if not m:
            return A, B
        k_all = self.k[1:]
        ph_all = np.exp(1j * np.outer(tc, k_all * w))
        dv = 2 * np.real(ph_all @ (1j * k_all * w * V[1:]))          # v'(t_i)
        dxp = 2 * np.real(ph_all @ (1j * k_all * w * X[1:]))         # x_p'(t_i)
        ph = np.exp(1j * np.outer(tc, ks * w))                       # e^{j l omega t_i}, (m, K)
        G_t = -ph / dv[:, None]                                      # gradients of t_i
        G_xp = ph / z[None, :] + dxp[:, None] * G_t                  # of x_p(t_i)
        width = np.diff(np.concatenate([tc, [tc[0] + T]]))
        d = np.exp(-self.omega_r * width)
        prev = np.roll(np.arange(m), 1)
        # c_i = (g - 1)*x_p(t_i) + g*d_{i-1}*c_{i-1}, d_{i-1} = exp(-omega_r*(t_i - t_{i-1}))
        r = (g - 1) * G_xp - (g * self.omega_r * d[prev] * c[prev])[:, None] * (G_t - G_t[prev])
        beta = g * d[prev]
        alpha_v, beta_p = np.zeros(ks.size, dtype=complex), 1.0
        for i in range(m):
            alpha_v, beta_p = r[i] + beta[i] * alpha_v, beta[i] * beta_p
        G_c = np.zeros((m, ks.size), dtype=complex)
        last = alpha_v / (1 - beta_p)
        for i in range(m):
            G_c[i] = r[i] + beta[i] * last
            last = G_c[i]
        # W_k += (gain/T)*sum_i c_i*F_ik, F_ik = exp(-j k w t_i)*(1 - exp(-z_k*Delta_i))/z_k
        e_i = np.exp(-1j * np.outer(tc, ks * w))                     # (m, K) over k
        decay = np.exp(-np.outer(width, z))
        F = e_i * (-np.expm1(-np.outer(width, z))) / z[None, :]
        dF_ti = -1j * ks[None, :] * w * F - e_i * decay             # dF_ik/dt_i
        dF_tn = e_i * decay                                         # dF_ik/dt_(i+1)
        nxt = np.roll(np.arange(m), -1)
        scale = self.gain / T
        for i in range(m):
            coef = [(F[i], G_c[i]), (c[i] * dF_ti[i], G_t[i]), (c[i] * dF_tn[i], G_t[nxt[i]])]
            for Ck, Gl in coef:
                A += scale * np.outer(Ck, Gl)
                B += scale * np.outer(Ck, np.conj(Gl))
        return A, B

    def state_at(self, index: int, V: np.ndarray, W: np.ndarray) -> dict:
        """``{"x": the state}`` at sample ``index`` of the orbit for ``V``."""
        self(np.asarray(V, dtype=complex))
        return {"x": float(self.last["w"][index] / self.gain)}


class ResetElement(ElementBase):
    """The generalized first-order reset element (module docstring); the base of the three classes.

    Parameters
    ----------
    omega_r : real
        The corner frequency, ``0 <= omega_r < inf`` (0: an integrator).
    gamma_r : real
        The reset ratio, ``-1 < gamma_r <= 1``.
    k : real
        The output gain, ``0 < k < inf``.

    Examples
    --------
    >>> R = ResetElement(1.0, 0.0, 1.0)
    >>> R.parameters
    {'omega_r': 1.0, 'gamma_r': 0.0, 'k': 1.0}
    """

    _names = ("omega_r", "gamma_r", "k")

    def __init__(self, omega_r: Any = 1.0, gamma_r: Any = 0.0, k: Any = 1.0):
        if np.ndim(omega_r) != 0 or not math.isfinite(float(_params.check_finite_scalar("omega_r", omega_r))) \
                or float(omega_r) < 0:
            raise ValueError(f"omega_r must be finite and 0 <= omega_r < inf; got {omega_r!r}")
        self._given = (omega_r, gamma_r, k)
        self._float = (float(omega_r), check_reset_ratio(gamma_r), _params.check_positive_scalar("k", k))

    def __repr__(self) -> str:
        return f"{type(self).__name__}({', '.join(f'{k}={v!r}' for k, v in self.parameters.items())})"

    def __eq__(self, other) -> bool:
        return type(self) is type(other) and self._float == other._float

    def __hash__(self) -> int:
        return hash((type(self).__name__, self._float))

    @property
    def parameters(self) -> dict:
        """The parameters as given (the :class:`~higsym.element.Element` contract)."""
        return dict(zip(("omega_r", "gamma_r", "k"), self._given))

    @property
    def float_parameters(self) -> tuple[float, float, float]:
        """``(omega_r, gamma_r, k)`` as float64."""
        return self._float

    # -- frequency domain ----------------------------------------------------------------------

    def _mp_parameters(self):
        omega_r, gamma_r, k = self._given
        return (_params.to_mpf("omega_r", omega_r), _params.to_mpf("gamma_r", gamma_r), _params.to_mpf("k", k))

    def coefficients(self, n: Any, omega: Any, e_hat: Any = 1.0, dps: int | None = None):
        """``(a_n, b_n)`` of the steady-state output for ``e = e_hat*sin(omega*t)`` (``n``, ``omega`` broadcast).

        Examples
        --------
        >>> a, b = CleggIntegrator().coefficients(1, 1.0)
        >>> round(float(a), 14), round(float(b), 14)   # a_1 = -1, b_1 = 4/pi
        (-1.0, 1.27323954473516)
        """
        ns = _params.check_harmonic(n)
        dps = _params.check_dps(dps)
        if dps is None:
            w = _params.check_positive("omega", omega)
            eh = _params.check_positive("e_hat", e_hat)
            kernel = generated_kernels()[0]
            omega_r, gamma_r, k = self._float
            ns, w, eh = np.broadcast_arrays(ns, w, eh)
            rho = omega_r / w
            if np.any(rho > 1e150):  # rho**2 would overflow: refuse rather than return a wrong 0
                _params.finite_or_raise("the reset element's harmonics at omega/omega_r < 1e-150", np.array(np.inf))
            m = -np.expm1(-math.pi * rho)
            odd = ns % 2 == 1
            with np.errstate(over="ignore", invalid="ignore", divide="ignore"):  # refused below, not returned
                a1, b1 = kernel.first(rho, gamma_r, 1.0 + gamma_r, m)
                ao, bo = kernel.odd(ns.astype(float), rho, gamma_r, 1.0 + gamma_r, m)
                scale = k * eh / w
                a = scale * np.where(ns == 1, a1, np.where(odd, ao, 0.0))
                b = scale * np.where(ns == 1, b1, np.where(odd, bo, 0.0))
            _params.finite_or_raise("the reset element's harmonics", np.stack([a, b]))
            return (a[()], b[()]) if a.ndim == 0 else (a, b)
        kernel = generated_kernels()[1]
        with guarded(dps):
            w = _params.to_mpf_array("omega", omega)
            eh = _params.to_mpf_array("e_hat", e_hat)
            _params.guard_positive_mp("omega", w)
            _params.guard_positive_mp("e_hat", eh)
            omega_r, gamma_r, k = self._mp_parameters()

            def one(nn, wv, ev):
                nn = int(nn)
                if nn % 2 == 0:
                    return (mpmath.mpf(0), mpmath.mpf(0))
                rho = omega_r / wv
                m = -mpmath.expm1(-mpmath.pi * rho)
                ab = kernel.first(rho, gamma_r, 1 + gamma_r, m) if nn == 1 else \
                    kernel.odd(mpmath.mpf(nn), rho, gamma_r, 1 + gamma_r, m)
                return tuple(k * ev / wv * c for c in ab)

            pairs = broadcast(lambda nn, wv, ev: one(nn, wv, ev), ns, w, eh)
        if isinstance(pairs, tuple):
            return rounded(pairs[0], dps), rounded(pairs[1], dps)
        a = np.vectorize(lambda z: z[0], otypes=[object])(pairs)
        b = np.vectorize(lambda z: z[1], otypes=[object])(pairs)
        return rounded(a, dps), rounded(b, dps)

    def hosidf(self, n: Any, omega: Any, dps: int | None = None):
        """``N_n(omega) = (b_n + 1j*a_n)/e_hat`` (complex, or ``mpc`` with ``dps``); ``n``, ``omega`` broadcast.

        Examples
        --------
        >>> N = GFORE(1.0, 0.5).hosidf([1, 2, 3], 2.0)
        >>> complex(N[1])   # even harmonics vanish
        0j
        """
        a, b = self.coefficients(n, omega, 1.0, dps)
        if dps is None:
            return b + 1j * a
        with mpmath.workdps(dps):
            return broadcast(lambda x, y: mpmath.mpc(y, x), a, b)

    def theta(self, omega: Any) -> np.ndarray:
        """The literature's ``Theta(omega)`` (module docstring): ``N_1*(1j*omega + omega_r)/k = 1 + 1j*Theta``.

        Examples
        --------
        >>> round(float(CleggIntegrator().theta(3.0)), 15)   # 4/pi for the Clegg integrator
        1.273239544735163
        """
        w = _params.check_positive("omega", omega)
        omega_r, gamma_r, k = self._float
        N1 = self.hosidf(1, w)
        return ((N1 * (1j * w + omega_r) / k - 1) / 1j).real

    def steady_state_output(self, tau: Any, omega: Any, e_hat: Any = 1.0) -> np.ndarray:
        """``u`` of the periodic steady state for ``e_hat*sin(omega*t)`` at the phases ``tau = omega*t`` (float64).

        ``u`` is the output just after the reset at ``tau = 0, pi`` (mod ``2*pi``); it is antiperiodic,
        ``u(tau + pi) = -u(tau)``.

        Examples
        --------
        >>> u = CleggIntegrator().steady_state_output([0.0, np.pi / 2], 1.0)   # 1 - cos(tau) on [0, pi)
        >>> [round(float(x), 15) for x in u]
        [0.0, 1.0]
        """
        tau = _params.as_float_array("tau", tau)
        w = _params.check_positive_scalar("omega", omega)
        eh = _params.check_positive_scalar("e_hat", e_hat)
        omega_r, gamma_r, k = self._float
        rho = omega_r / w
        half = np.floor(tau / math.pi)
        s = tau - half * math.pi
        sign = np.where(np.mod(half, 2) == 0, 1.0, -1.0)
        u = generated_kernels()[0].output(s, rho, gamma_r, 1.0 + gamma_r, -math.expm1(-math.pi * rho))
        return _params.finite_or_raise("the reset element's steady state", sign * k * eh / w * u)

    # -- time domain and stability -------------------------------------------------------------

    def runner(self, h: float, steps: int, variant: str = "paper", memory: str = "compressed", impulse: float = 0.0,
               state: dict | None = None) -> ResetRunner:
        """The exact kernel (:class:`ResetRunner`), from rest or from ``state`` (``{"x": ...}``).

        An impulse of weight ``impulse`` at ``t[0]`` in the input moves the state by ``impulse``.

        Examples
        --------
        >>> r = FORE(2.0).runner(1e-3, 10)
        >>> r.step(0.0), r.state()
        (0.0, {'x': 0.0})
        """
        h = _params.check_step(h)
        omega_r, gamma_r, k = self._float
        x = float((state or {}).get("x", 0.0)) + float(impulse)
        return ResetRunner(omega_r, gamma_r, k, h, x)

    def periodic(self, omega: float, samples: int, variant: str = "paper") -> ResetPeriodicMap:
        """The exact periodic map (:class:`ResetPeriodicMap`): closed-form harmonics, no simulation."""
        return ResetPeriodicMap(self, omega, samples, variant)

    def sector(self) -> Sector | None:
        """``Sector(upper=inf)`` (``e*u >= 0``) for ``-1 < gamma_r <= 0``; ``None`` for ``0 < gamma_r <= 1``.

        With ``gamma_r <= 0`` the state after a reset at a zero crossing has the sign of the new input
        (or is 0), and the flow cannot take it through zero while the input keeps its sign (at ``x = 0``,
        ``dx/dt = e``): from rest ``e*u >= 0`` always. With ``gamma_r > 0`` the state keeps the old
        input's sign after each reset, so ``e*u < 0`` until it has decayed through zero: no sector
        ``[0, k]`` holds and the circle criterion refuses the element.

        Examples
        --------
        >>> FORE(1.0).sector(), GFORE(1.0, 0.5).sector()
        (Sector(upper=inf, after=None, parallel=None), None)
        """
        return Sector(upper=math.inf) if self._float[1] <= 0 else None


class CleggIntegrator(ResetElement):
    """Clegg's reset integrator: ``dx/dt = e``, ``x = 0`` when ``e`` crosses zero, ``u = omega_i*x``.

    Parameters
    ----------
    omega_i : real
        The integrator gain, ``0 < omega_i < inf`` (the linear integrator ``omega_i/s``).

    Examples
    --------
    >>> C = CleggIntegrator(1.0)
    >>> N1 = complex(C.describing_function(2.0))
    >>> bool(abs(N1 - (1 + 4j / np.pi) / 2j) < 1e-15)                 # (1 + 4j/pi)/(j*omega)
    True
    >>> round(abs(N1) * 2.0, 4), round(float(np.degrees(np.angle(N1))), 2)
    (1.619, -38.15)
    """

    def __init__(self, omega_i: Any = 1.0):
        super().__init__(0.0, 0.0, _params.check_positive_scalar("omega_i", omega_i))
        self._given = (0.0, 0.0, omega_i)

    @property
    def parameters(self) -> dict:
        """``{"omega_i"}`` as given."""
        return {"omega_i": self._given[2]}


class FORE(ResetElement):
    """The first-order reset element: ``dx/dt = -omega_r*x + e``, ``x = 0`` when ``e`` crosses zero, ``u = k*x``.

    Parameters
    ----------
    omega_r : real
        The corner frequency of the base linear filter ``k/(s + omega_r)``, ``0 < omega_r < inf``.
    k : real
        The gain, ``0 < k < inf`` (``k = omega_r``: unit gain at low frequency).

    Examples
    --------
    >>> F = FORE(1.0)
    >>> N1 = complex(F.describing_function(1.0))
    >>> round(float(np.degrees(np.angle(N1))), 4)   # at the corner: the linear filter's -45 degrees less 18.4
    -26.6305
    """

    def __init__(self, omega_r: Any = 1.0, k: Any = 1.0):
        super().__init__(_params.check_positive_scalar("omega_r", omega_r), 0.0, k)
        self._given = (omega_r, 0.0, k)

    @property
    def parameters(self) -> dict:
        """``{"omega_r", "k"}`` as given."""
        return {"omega_r": self._given[0], "k": self._given[2]}


class GFORE(ResetElement):
    """The generalized FORE: ``dx/dt = -omega_r*x + e``, ``x(t+) = gamma_r*x(t)`` when ``e`` crosses zero, ``u = k*x``.

    Parameters
    ----------
    omega_r : real
        The corner frequency, ``0 < omega_r < inf``.
    gamma_r : real
        The reset ratio, ``-1 < gamma_r <= 1`` (0: FORE; 1: the linear filter ``k/(s + omega_r)``).
    k : real
        The gain, ``0 < k < inf``.

    Examples
    --------
    >>> G = GFORE(1.0, 1.0)                        # gamma_r = 1: no reset, the linear filter
    >>> complex(G.describing_function(2.0)) == 1 / (2j + 1), float(abs(G.hosidf(3, 2.0)))
    (True, 0.0)
    >>> GFORE(1.0, 1.5)
    Traceback (most recent call last):
    ...
    ValueError: gamma_r must be in (-1, 1] (-1 < gamma_r <= 1: the reset ratio of a GFORE); got 1.5
    """

    def __init__(self, omega_r: Any = 1.0, gamma_r: Any = 0.0, k: Any = 1.0):
        super().__init__(_params.check_positive_scalar("omega_r", omega_r), gamma_r, k)
        self._given = (omega_r, gamma_r, k)


__all__ = ["CleggIntegrator", "FORE", "GFORE", "ResetElement", "ResetPeriodicMap", "ResetRunner",
           "check_reset_ratio", "generated_kernels"]
