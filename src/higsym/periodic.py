"""Periodic steady states of elements: the map from input harmonics to output harmonics, with its Jacobian.

The orbit solver (:mod:`higsym.orbit`) asks each element for ``element.periodic(omega, samples,
variant)``, a *periodic map*: ``pm(V)`` maps the harmonics ``V[k]``, ``k = 0..samples/2``, of a
band-limited periodic input (two-sided: ``v(t) = sum_k V_k exp(j k omega t)``, ``V_{-k} =
conj(V_k)``) to those of the element's periodic steady-state output, and ``pm.jacobian(ks)`` gives
``(A, B)`` with ``dW_k = sum_l A[k, l]*dV_l + B[k, l]*conj(dV_l)`` over the odd harmonics ``ks``
at the last call. Besides: ``gain_bound(ks)`` (a bound on ``|dW_k/dV_k|``, which decides the
harmonics that take Newton steps), ``linearization(how, s)`` (the element replaced by a linear
mode, ``"gain"`` or ``"integrator"``, for the solver's starts; ``None`` where it has none),
``linear`` (the response at ``k*omega`` for a linear element, else ``None``), ``last`` (the
simulated core output ``w``, its ``mode`` and ``switches`` of the last call) and
``state_at(index, V, W)`` (the element's state on the orbit at sample ``index``, as its runner
takes it) and ``odd`` (``True`` when the element is odd, ``w(-v) = -w(v)``, so that a half-wave
antisymmetric input gives a half-wave antisymmetric output; ``None`` where the map does not know: the
orbit solver then checks it numerically, :func:`higsym.orbit.periodic_orbit`).

* :class:`HIGSPeriodicMap`: the fractional-order HIGS, exact. Its periodic steady state for the
  band-limited input is the event-driven simulator (:func:`higsym.timedomain.simulator.simulate`,
  periodic method, lower terminal minus infinity: the fractional memory of a periodic input is
  exact), two periods from rest, the last one kept. Its Fourier coefficients are taken with the
  kinks of ``w`` at the mode switches removed in closed form (jumps of ``dw/dt`` and
  ``d2w/dt2``, periodic Bernoulli functions), so the FFT's aliasing error falls as
  ``samples**-4``. The Jacobian is the exact linearization: in gain mode ``dw = k_h*dv``; in
  integrator mode from ``t_s``, ``dw(t) = dJ(t) - dJ(t_s) + c*dv(t_s)`` with ``J =
  omega_h*I^alpha(v)`` and ``c = r(t_s)/v'(t_s)`` when the stretch starts at a zero crossing,
  ``c = k_h`` when it starts on the face ``u = k_h*v``, ``c = 0`` from ``u = 0``; dense over all
  harmonics (closed-form integrals of exponentials over each stretch).
* :class:`FilteredPeriodicMap`: a core's map composed with linear filters, ``W = after*weight*
  core(V) + beside*V`` (the generalized HIGS architectures, :mod:`higsym.composite`).
* :class:`LinearPeriodicMap`: a linear element, ``W_k = P(j k omega)*V_k``.
* :class:`SimulatedPeriodicMap`: any element, from its runner: the input's samples run period
  after period until two agree, the last period's FFT (the output's jumps, where the runner
  reports them, taken in closed form); the Jacobian by central differences.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ._params import finite_output
from .timedomain.blocks import periodic_steady_state
from .timedomain.operators import PeriodicSignal
from .timedomain.simulator import grid_data, simulate_intervals


def _bernoulli_kinks(x: np.ndarray, d1: np.ndarray, d2: np.ndarray, T: float) -> np.ndarray:
    """``sum_j d1_j*T*(-B_2(x_j)/2) + d2_j*T**2*(-B_3(x_j)/6)``: the periodic function whose ``k != 0``
    Fourier coefficients are ``(1/T) sum_j (d1_j/(j k w)**2 + d2_j/(j k w)**3) exp(-j k w tau_j)``."""
    B2 = x * x - x + 1 / 6
    B3 = x * (x - 0.5) * (x - 1)
    return (-(d1 * T / 2) * B2 - (d2 * T * T / 6) * B3).sum(axis=-1)


def _evaluate(sig: PeriodicSignal, t: np.ndarray, orders) -> list:
    """``[sig.evaluate(t, q) for q in orders]`` with the phases ``exp(j*k*w0*(t - t0))`` computed once (the same
    sums, so the same values)."""
    phase = np.exp(1j * np.multiply.outer(np.asarray(t, dtype=float) - sig.t0, sig.k * sig.w0))
    return [(phase @ (sig.c * sig._multiplier(q))).real for q in orders]


@dataclass
class _Stretch:
    """One mode stretch ``[a, b)`` of the element's core in the period kept; integrator stretches
    carry their start ``ts`` (possibly in the period before) and how the start moves with ``v``."""

    mode: int
    a: float
    b: float
    ts: float = 0.0
    c_v: float = 0.0  # coefficient of dv(ts)
    c_D: float = 0.0  # coefficient of dD^{1-alpha}v(ts)




class HIGSPeriodicMap:
    """The fractional-order HIGS ``(alpha, omega_h, k_h)``'s exact periodic map (module docstring).

    Examples
    --------
    >>> pm = HIGSPeriodicMap(1.0, 1.0, 1.0, 1.0, 256, "paper")
    >>> V = np.zeros(129, dtype=complex)
    >>> V[1] = -0.5j                      # v = sin(t) = (exp(jt) - exp(-jt))/(2j)
    >>> W = pm(V)
    >>> from higsym import HIGS
    >>> bool(abs(W[1] / V[1] - HIGS().describing_function(1.0)) < 1e-8)   # the describing function
    True
    """

    linear = None
    #: the regions and both variants are symmetric under ``(v, u) -> (-v, -u)``
    odd = True

    def __init__(self, alpha: float, omega_h: float, k_h: float, omega: float, samples: int, variant: str):
        self.alpha, self.omega_h, self.k_h = float(alpha), float(omega_h), float(k_h)
        self.omega, self.M, self.variant = float(omega), int(samples), variant
        self.T = 2 * math.pi / self.omega
        self.t = np.arange(self.M) * (self.T / self.M)
        self.k = np.arange(self.M // 2 + 1)
        self.last = None

    def __call__(self, V: np.ndarray) -> np.ndarray:
        return self._core(np.asarray(V, dtype=complex))

    def gain_bound(self, ks: np.ndarray) -> np.ndarray:
        """``k_h`` at every harmonic: the sector's slope bounds the element's incremental gain."""
        return np.full(np.size(ks), self.k_h)

    def linearization(self, how: str, s: np.ndarray):
        """The gain mode ``k_h`` or the integrator mode ``omega_h*s**-alpha`` at ``s``."""
        return np.full(s.shape, self.k_h, dtype=complex) if how == "gain" else self.omega_h * s ** (-self.alpha)

    def state_at(self, index: int, V: np.ndarray, W: np.ndarray) -> dict:
        """``{"u": the output}`` at sample ``index`` (none at ``alpha = 0``, where the element is static)."""
        return {} if self.alpha == 0 else {"u": float(self.last["w"][index])}

    def _core(self, V: np.ndarray) -> np.ndarray:
        M, T = self.M, self.T
        v = np.fft.irfft(V * M, n=M)
        data = grid_data(self.alpha, self.omega_h, self.t, v, "periodic", periods=2)
        u, mode, events, fallbacks = simulate_intervals(data, self.alpha, self.omega_h, self.k_h, self.variant, None)
        sig = PeriodicSignal(self.t, v)
        # the switches: (time, mode before, mode after), the stretch in force at T included
        times = np.array([ev[0] for ev in events])
        modes = [ev[1] for ev in events]
        first = int(np.searchsorted(times, T, side="right")) - 1  # the stretch in force at t = T
        switches = [(times[i], modes[i - 1], modes[i]) for i in range(max(first, 1), len(events))
                    if modes[i] != modes[i - 1] and times[i] >= T]
        tau = np.array([sw[0] for sw in switches]) - T
        d1 = np.zeros(tau.size)
        d2 = np.zeros(tau.size)
        q = 1 - self.alpha
        if tau.size:
            rate0, rate1, slope0, slope1 = _evaluate(sig, tau, (q, q + 1, 1.0, 2.0))
            rate = [self.omega_h * rate0, self.omega_h * rate1]
            slope = [self.k_h * slope0, self.k_h * slope1]
            zero = np.zeros(tau.size)
            before = np.array([sw[1] for sw in switches])
            after = np.array([sw[2] for sw in switches])
            for order, out in ((0, d1), (1, d2)):  # the jumps of dw/dt and d2w/dt2 at each switch
                by_mode = {1: rate[order], 2: slope[order]}
                out[:] = (np.select([after == 1, after == 2], [by_mode[1], by_mode[2]], zero)
                          - np.select([before == 1, before == 2], [by_mode[1], by_mode[2]], zero))
        w = u[M:]
        x = np.mod((self.t[:, None] - tau[None, :]) / T, 1.0)
        g = _bernoulli_kinks(x, d1, d2, T) if tau.size else np.zeros(M)
        W = np.fft.rfft(w - g) / M
        kw = 1j * self.k[1:] * self.omega
        phase = np.exp(-1j * np.multiply.outer(self.k[1:] * self.omega, tau))
        W[1:] += (phase @ d1 / kw**2 + phase @ d2 / kw**3) / T
        # the stretches of the kept period, for the linearization
        stretches, starts = [], []
        bounds = [T] + [sw[0] for sw in switches] + [2 * T]
        mode_at = [modes[first]] + [sw[2] for sw in switches]
        for i, m in enumerate(mode_at):
            a, b = bounds[i] - T, bounds[i + 1] - T
            if b <= a:
                continue
            st = _Stretch(m, a, b)
            if m == 1:
                if i > 0:
                    st.ts, before = bounds[i] - T, switches[i - 1][1]
                else:
                    st.ts, before = times[first] - T, (modes[first - 1] if first > 0 else 0)
                starts.append((st, before))
            stretches.append(st)
        if starts:  # v, v', v'', D^{1-alpha}v and its derivative at every integrator stretch's start, at once
            values = np.array(_evaluate(sig, np.array([st.ts for st, _ in starts]), (0.0, 1.0, 2.0, q, q + 1)))
            for (st, before), at in zip(starts, values.T):
                st.c_v, st.c_D = self._start_coefficients(at, before)
        self.last = dict(v=v, w=w, mode=mode[M:], stretches=stretches, fallbacks=fallbacks, switches=len(switches))
        return W

    def _start_coefficients(self, values, before: int) -> tuple[float, float]:
        """``(c_v, c_D)``: an integrator stretch starting at ``ts`` adds ``c_v*dv(ts) + c_D*dD^{1-alpha}v(ts)``;
        ``values``: ``v, v', v'', D^{1-alpha}v, D^{2-alpha}v`` at ``ts``.

        The start is where one condition changes sign: ``v = 0`` (a zero crossing), ``r = k_h*v'``
        (a tangential exit from the face ``u = k_h*v``) or ``r = 0`` (the second condition of
        ``F_2``, or ``F_3``, ends); the one nearest to a zero at ``ts`` (in time, ``|f/f'|``) is it.
        """
        v, v1, v2, D1, D2 = (float(x) for x in values)
        r, k_h = self.omega_h * D1, self.k_h

        def distance(f, df):
            return abs(f) / abs(df) if df else (0.0 if f == 0 else math.inf)

        candidates = {"zero": distance(v, v1), "opposing": distance(D1, D2)}
        if before == 2:
            candidates["tangential"] = distance(r - k_h * v1, self.omega_h * D2 - k_h * v2)
        cause = min(candidates, key=candidates.get)
        if before == 0:  # in force since the start of the record: no start to move
            return 0.0, 0.0
        if cause == "zero":  # the crossing moves by -dv/v'
            return (r / v1 if v1 else 0.0), 0.0
        if before == 3 or cause == "tangential":  # w(ts) = 0 and r(ts) = 0, or the rates agree at ts
            return (k_h if before == 2 else 0.0), 0.0
        # leaving u = k_h*v where D^{1-alpha}v changes sign: the start moves by -dD/D'
        return k_h, (-(k_h * v1 - r) / D2 if D2 else 0.0)

    def jacobian(self, ks: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``(A, B)`` with ``dW_k = sum_l A[k, l]*dV_l + B[k, l]*conj(dV_l)`` over the odd harmonics ``ks``.

        Each stretch contributes closed-form integrals ``int exp(j*mu*t) dt`` with ``mu = (l - k)*omega``
        (``A``) or ``-(l + k)*omega`` (``B``), functions of ``l - k`` (``l + k``) alone: their sums over the
        gain and the integrator stretches are one Toeplitz (Hankel) matrix each, gathered once, and the moving
        starts of the integrator stretches add a matrix of rank (number of stretches), one product. The cost is
        four gathers and one product, whatever the number of switches (it was four gathers per stretch).
        """
        w = self.omega
        kw = ks * w
        diff = ks[None, :] - ks[:, None]  # l - k
        summ = ks[None, :] + ks[:, None]  # l + k
        span = np.arange(-int(summ.max()), int(summ.max()) + 1)
        stretches = [st for st in self.last["stretches"] if st.mode != 3 and st.b > st.a]
        gain = [st for st in stretches if st.mode == 2]
        integ = [st for st in stretches if st.mode == 1]

        def symbol(group):
            """``sum_s width_s*sinc(d*w*width_s/2pi)*exp(j*d*w*mid_s)`` over ``d`` in ``span``: the integral of
            ``exp(j*d*w*t)`` over the group's stretches, with ``d = l - k`` (``A``: a Toeplitz matrix) or
            ``d = -(l + k)`` (``B``: a Hankel matrix)."""
            mid = np.array([0.5 * (st.a + st.b) for st in group])
            width = np.array([st.b - st.a for st in group])
            x = np.multiply.outer(span * w, width) / (2 * np.pi)
            return (width * np.sinc(x) * np.exp(1j * np.multiply.outer(span * w, mid))).sum(axis=1)

        gain_symbol = self.k_h * symbol(gain) if gain else None
        integ_symbol = symbol(integ) if integ else None
        if integ:
            mid = np.array([0.5 * (st.a + st.b) for st in integ])
            width = np.array([st.b - st.a for st in integ])
            ts = np.array([st.ts for st in integ])
            c_v = np.array([st.c_v for st in integ])
            c_D = np.array([st.c_D for st in integ])
            # int over the stretch of exp(-j*k*w*t): one column per stretch
            I_0 = width[None, :] * np.exp(-1j * np.multiply.outer(kw, mid)) * np.sinc(
                -np.multiply.outer(kw, width) / (2 * np.pi))
        A = np.zeros((ks.size, ks.size), dtype=complex)
        B = np.zeros_like(A)
        for sign, out, index in ((1, A, diff), (-1, B, -summ)):
            lam = sign * kw
            a_int = self.omega_h * (1j * lam) ** (-self.alpha)
            at = index + span[-1]
            if gain:
                out += gain_symbol[at]
            if integ:
                out += integ_symbol[at] * a_int[None, :]
                c = c_v[:, None] + c_D[:, None] * (1j * lam[None, :]) ** (1 - self.alpha)
                out += I_0 @ ((c - a_int[None, :]) * np.exp(1j * np.multiply.outer(ts, lam)))
        return A / self.T, B / self.T




class FilteredPeriodicMap:
    """A core's periodic map composed with linear filters: ``W_k = after_k*weight*core(V)_k + beside_k*V_k``.

    ``after``, ``beside``: the filters' responses at ``k*omega``, ``k = 0..samples/2``; ``states``:
    a function ``(index, V, W, t0) -> dict`` giving the filters' state on the orbit.

    Examples
    --------
    >>> core = HIGSPeriodicMap(1.0, 1.0, 1.0, 1.0, 64, "paper")
    >>> pm = FilteredPeriodicMap(core, 0.5, np.ones(33), np.zeros(33))
    >>> V = np.zeros(33, dtype=complex); V[1] = -0.5j
    >>> bool(np.allclose(pm(V), 0.5 * core(V)))
    True
    """

    linear = None

    def __init__(self, core, weight: float, after: np.ndarray, beside: np.ndarray, states=None):
        self.core, self.weight = core, float(weight)
        self.after, self.beside = np.asarray(after, dtype=complex), np.asarray(beside, dtype=complex)
        self.states = states
        self.omega, self.M, self.T, self.variant, self.k = core.omega, core.M, core.T, core.variant, core.k

    @property
    def last(self):
        return self.core.last

    @property
    def odd(self):
        """The core's ``odd`` (the filters are linear)."""
        return getattr(self.core, "odd", None)

    def __call__(self, V: np.ndarray) -> np.ndarray:
        V = np.asarray(V, dtype=complex)
        return self.after * self.weight * self.core(V) + self.beside * V

    def jacobian(self, ks: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The core's Jacobian with its rows filtered, plus the parallel branch on the diagonal."""
        A, B = self.core.jacobian(ks)
        scale = (self.after[ks] * self.weight)[:, None]
        return A * scale + np.diag(self.beside[ks]), B * scale

    def gain_bound(self, ks: np.ndarray) -> np.ndarray:
        return np.abs(self.after[ks]) * self.weight * self.core.gain_bound(ks) + np.abs(self.beside[ks])

    def linearization(self, how: str, s: np.ndarray):
        base = self.core.linearization(how, s)
        ks = np.rint(np.abs(s) / self.omega).astype(int)
        return None if base is None else self.after[ks] * self.weight * base + self.beside[ks]

    def state_at(self, index: int, V: np.ndarray, W: np.ndarray) -> dict:
        state = self.core.state_at(index, V, W)
        if self.states is not None:
            state.update(self.states(index, V, W, index * self.T / self.M))
        return state


class LinearPeriodicMap:
    """A linear element's periodic map, ``W_k = linear[k]*V_k`` (``linear``: its response at ``k*omega``).

    Examples
    --------
    >>> pm = LinearPeriodicMap(np.array([0, 2.0, 2.0]), 1.0, 4, "paper")
    >>> pm(np.array([0, 1j, 0])).tolist()
    [0j, 2j, 0j]
    """

    last = None
    odd = True

    def __init__(self, linear: np.ndarray, omega: float, samples: int, variant: str):
        self.linear = np.asarray(linear, dtype=complex)
        self.omega, self.M, self.variant = float(omega), int(samples), variant
        self.T = 2 * math.pi / self.omega
        self.k = np.arange(self.M // 2 + 1)

    def __call__(self, V: np.ndarray) -> np.ndarray:
        return self.linear * np.asarray(V, dtype=complex)

    def jacobian(self, ks: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return np.diag(self.linear[ks]), np.zeros((ks.size, ks.size), dtype=complex)

    def gain_bound(self, ks: np.ndarray) -> np.ndarray:
        return np.abs(self.linear[ks])

    def linearization(self, how: str, s: np.ndarray):
        return None

    def state_at(self, index: int, V: np.ndarray, W: np.ndarray) -> dict:
        return {}


class SimulatedPeriodicMap:
    """Any element's periodic map from its runner (module docstring): the generic fallback.

    The input's samples on one period are fed to ``element.runner`` period after period until
    the output's last two periods agree to ``1e-13`` of its magnitude (at most ``max_periods``;
    :attr:`steady_state_change` records the last difference); the output's FFT over the last
    period gives ``W``. The Jacobian is by central differences of the real and imaginary part of
    each input harmonic (``4*len(ks)`` periodic steady states).

    Examples
    --------
    >>> from higsym.element import ElementBase, StaticRunner
    >>> class Cube(ElementBase):
    ...     parameters = {}
    ...     def hosidf(self, n, omega, dps=None):
    ...         return np.where(np.asarray(n) == 1, 0.75, np.where(np.asarray(n) == 3, -0.25j * 1j, 0)) + 0j
    ...     def runner(self, h, steps, variant="paper", memory="compressed", impulse=0.0, state=None):
    ...         return StaticRunner(lambda v: v**3)
    >>> pm = SimulatedPeriodicMap(Cube(), 1.0, 64, "paper")
    >>> V = np.zeros(33, dtype=complex); V[1] = -0.5j         # sin(t); sin(t)**3 = (3 sin t - sin 3t)/4
    >>> W = pm(V)
    >>> bool(abs(W[1] - 0.75 * V[1]) < 1e-12), bool(abs(W[3] - 0.125j) < 1e-12)
    (True, True)
    """

    linear = None

    def __init__(self, element, omega: float, samples: int, variant: str, max_periods: int = 400,
                 delta: float = 1e-6):
        self.element, self.omega, self.M, self.variant = element, float(omega), int(samples), variant
        self.T = 2 * math.pi / self.omega
        self.t = np.arange(self.M) * (self.T / self.M)
        self.k = np.arange(self.M // 2 + 1)
        self.max_periods, self.delta = int(max_periods), float(delta)
        self.last = None
        self.steady_state_change = math.nan
        self._V = None

    def steady_state(self, v: np.ndarray, upto: int | None = None):
        """``(w, mode, jumps)`` of the periodic steady state for the samples ``v`` of one period
        (``jumps``: the output's discontinuities in the last period as the runner reports them,
        ``(j, theta, size)`` for a jump at the fraction ``theta`` of the interval that ends at
        sample ``j``); with ``upto``, the runner's state at sample ``upto`` instead."""
        M, h = self.M, self.T / self.M
        runner = self.element.runner(h, self.max_periods * M + 1, variant=self.variant)
        out = periodic_steady_state(self.element, runner, v, self.max_periods, h) if upto is None else None
        if out is not None:  # a period per compiled call (the runner's run_loop): the same numbers
            w, mode, jumps, self.steady_state_change = out
            return w, mode, jumps
        w_prev = None
        scale = max(float(np.max(np.abs(v))), 1e-300)
        for p in range(self.max_periods):
            w = np.empty(M)
            mode = np.empty(M, dtype=np.int8)
            jumps = []
            for j in range(M):
                w[j] = finite_output(self.element, runner.step(float(v[j])), (p * M + j) * h, float(v[j]))
                mode[j] = runner.mode
                for theta, size in getattr(runner, "jumps", ()):  # inside the interval that ends at sample j
                    jumps.append((j, float(theta), float(size)))
            if w_prev is not None:
                self.steady_state_change = float(np.max(np.abs(w - w_prev)) / max(float(np.max(np.abs(w))), scale))
                if self.steady_state_change <= 1e-13:
                    break
            w_prev = w
        if upto is not None:
            for j in range(upto + 1):
                runner.step(float(v[j]))
            return runner.state()
        return w, mode, jumps

    def spectrum(self, w: np.ndarray, jumps) -> np.ndarray:
        """``W_k``, ``k = 0..samples/2``, of the sampled output with its jumps taken in closed form.

        A jump ``J`` at ``t_i`` is removed from the samples as ``J*S((t - t_i)/T)`` with the
        sawtooth ``S(x) = 1/2 - frac(x)`` (which jumps by 1 at ``x = 0``; which samples lie after
        the jump is decided by their index, not by the rounded time), whose coefficients
        ``exp(-j*k*omega*t_i)/(2*pi*j*k)`` are added back: the remainder is continuous, so the
        spectrum does not alias as ``1/samples`` and moves continuously with the jump's time.
        """
        W = np.fft.rfft(w) / self.M
        if jumps:
            M = self.M
            j = np.array([jump[0] for jump in jumps])
            theta = np.array([jump[1] for jump in jumps])
            J = np.array([jump[2] for jump in jumps])
            ti = (j - 1 + theta) * (self.T / M)
            after = np.mod(np.arange(M)[:, None] - j[None, :], M)  # 0 at the first sample after the jump
            saw = 0.5 - (after + 1 - theta[None, :]) / M
            W = np.fft.rfft(w - saw @ J) / M
            k = self.k[1:]
            W[1:] += (np.exp(-1j * np.multiply.outer(k * self.omega, ti)) @ J) / (2j * np.pi * k)
        return W

    def __call__(self, V: np.ndarray) -> np.ndarray:
        V = np.asarray(V, dtype=complex)
        self._V = V.copy()
        v = np.fft.irfft(V * self.M, n=self.M)
        w, mode, jumps = self.steady_state(v)
        switches = int(np.count_nonzero(mode != np.roll(mode, 1)))
        self.last = dict(v=v, w=w, mode=mode, switches=switches, jumps=jumps)
        return self.spectrum(w, jumps)

    def jacobian(self, ks: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Central differences at the last call's ``V`` (``dV_l`` real and imaginary in turn)."""
        V0, last = self._V, self.last
        size = self.delta * max(float(np.max(np.abs(V0))), 1e-300)
        A = np.zeros((ks.size, ks.size), dtype=complex)
        B = np.zeros_like(A)
        for i, harmonic in enumerate(ks):
            D = []
            for unit in (1.0, 1j):
                dV = np.zeros_like(V0)
                dV[harmonic] = unit * size
                D.append((self(V0 + dV)[ks] - self(V0 - dV)[ks]) / (2 * size))
            A[:, i] = (D[0] - 1j * D[1]) / 2  # dW = A dV + B conj(dV): real dV gives A + B, imaginary j(A - B)
            B[:, i] = (D[0] + 1j * D[1]) / 2
        self._V, self.last = V0, last
        return A, B

    @property
    def odd(self):
        """The element's ``odd`` (:class:`~higsym.element.ElementBase`: ``None``, not known)."""
        return getattr(self.element, "odd", None)

    def gain_bound(self, ks: np.ndarray) -> np.ndarray:
        """The upper end of the element's sector (1 where it declares none, or an infinite one)."""
        sector = self.element.sector()
        k = 1.0 if sector is None or not math.isfinite(sector.upper) else float(sector.upper)
        return np.full(np.size(ks), k)

    def linearization(self, how: str, s: np.ndarray):
        """The sector's slope for ``"gain"`` where it is finite; nothing for ``"integrator"``."""
        sector = self.element.sector()
        if how != "gain" or sector is None or not math.isfinite(sector.upper):
            return None
        return np.full(s.shape, float(sector.upper), dtype=complex)

    def state_at(self, index: int, V: np.ndarray, W: np.ndarray) -> dict:
        """The runner's state at sample ``index`` of the periodic steady state for ``V``."""
        return self.steady_state(np.fft.irfft(np.asarray(V, dtype=complex) * self.M, n=self.M), upto=index)


__all__ = ["FilteredPeriodicMap", "HIGSPeriodicMap", "LinearPeriodicMap", "SimulatedPeriodicMap"]
