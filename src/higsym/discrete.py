"""The HIGS and the fractional-order HIGS as they run in a digital controller, and sampled loops.

:class:`DiscreteHIGS` ``(alpha, omega_h, k_h, T_s, modes=3)`` is the element computed once per
sample at the sample time ``T_s``: at sample ``k`` it takes ``e_k`` and returns ``u_k``.

* The integrator: the candidate ``u~_k = u_{k-1} + (J_k - J_{k-1})`` with ``J = omega_h*I^alpha e``
  of the samples joined linearly (product integration, the interpolant of the continuous
  simulator and the stepper), at rest before the first sample (every sample before it 0, as
  for a discrete-time system: the first interval ramps from 0). For ``alpha = 1`` that is the
  trapezoidal (Tustin) integrator ``u~_k = u_{k-1} + omega_h*T_s*(e_k + e_{k-1})/2``
  (``integration="euler"``: the backward-Euler ``u_{k-1} + omega_h*T_s*e_k`` instead); for
  ``0 < alpha < 1`` the memory of ``I^alpha`` is the stepper's streaming memory
  (:mod:`higsym.timedomain.memory`: the last 16 intervals by the product rule, the older history
  as a sum of exponentials, ``O(1)`` per sample, ``memory="full"`` for the whole product sum).
  Why this discretization: it is exact for the linear interpolant of the samples at every
  ``alpha``, so it has one meaning from ``alpha = 1`` (where it is Tustin's rule) down, its
  error is the interpolation's (second order in ``T_s`` for a smooth input), and its periodic
  steady state has a closed form (below); a Grünwald-Letnikov difference would be first order
  and need its own memory.
* The modes (Shi and Petersen, arXiv 2403.16046, bimodal; Shi, Dadkhah, Petersen and Moheimani,
  arXiv 2604.10176, bimodal and trimodal): the candidate is kept when it lies in the sector
  ``0 <= u*e <= k_h*e**2`` (mode 1, integrator). Otherwise, trimodal (``modes=3``, the
  default): ``u_k = k_h*e_k`` when it lies beyond the gain line (mode 2), ``u_k = 0`` when it has
  the sign opposite to ``e_k`` (mode 3), i.e. the projection onto the sector; bimodal
  (``modes=2``): ``u_k = k_h*e_k`` in both cases (mode 2). ``variant="paper"`` adds the second
  condition of ``F_2`` (eq. ``eq:zeroset2``): after a gain-mode sample the element stays at
  ``u = k_h*e`` while ``D^{1-alpha}(e)*e < 0``; ``variant="projection"`` drops it (at
  ``alpha = 1`` the condition never holds and the two agree). (Only the two papers' abstracts
  could be read here; the sector logic above is the one both describe, the continuous HIGS's
  at the samples.)

Periodic steady state (:meth:`DiscreteHIGS.steady_state`, the HOSIDFs :meth:`DiscreteHIGS.hosidf`):
for ``e_k = e_hat*sin(omega*k*T_s)`` with a period of ``M = 2*pi/(omega*T_s)`` samples (an
integer: the sine's period must be a multiple of ``T_s``), the increments ``J_k - J_{k-1}`` and
the rate ``omega_h*D^{1-alpha}(e)`` at the samples with the lower terminal at minus infinity are
exact: their responses at the discrete frequency ``theta`` are, with ``q = theta/(2*pi)``,
``omega_h*T_s**alpha*(1 - exp(-j*theta))*4*sin(theta/2)**2*(2*pi)**(-2-alpha)*(exp(-j*pi*alpha/2)*
zeta(2+alpha, q) + exp(j*pi*alpha/2)*zeta(2+alpha, 1-q))`` (Hurwitz zeta; the sum over the
aliases of ``(j*w)**-alpha`` times the linear interpolant's ``sinc**2``) and likewise with
``zeta(1+alpha, .)`` for the rate. The mode logic is then run period after period from the
samples until two periods agree to rounding (the state is the output alone). ``N_n`` is the
DFT of the output samples over one period, ``2j*U_n/e_hat`` (docs/conventions.md), for
``n < M/2``.

Sampled loops (:class:`SampledLoop`): a continuous plant behind a zero-order hold and a
discrete controller (python-control discrete-time systems with ``dt = T_s``, or numbers)
around any element stepped once per sample, simulated exactly at the samples (the plant's
ZOH discretization, ``control.sample_system(plant, T_s, "zoh")``). :func:`sampled_pid_loop` is
the paper's PID loop (:func:`higsym.loop.pid_loop`) in a controller running at ``T_s``.

Examples
--------
>>> from higsym import HIGS
>>> H = DiscreteHIGS(1.0, 1.0, 1.0, T_s=2 * np.pi / 1000)      # 1000 samples per period of omega = 1
>>> N1, exact = complex(H.describing_function(1.0)), complex(HIGS().describing_function(1.0))
>>> bool(abs(N1 - exact) < 1e-2 * abs(exact))
True
"""

from __future__ import annotations

import copy
import math
from typing import Any

import numpy as np

from . import _params
from .element import ElementBase, Sector, joined_memories, joined_periodic_past, joined_state, load_joined_state
from .frd import is_frd
from .linear import control, is_number
from .loop import LoopResponse, check_record_size, judge_record, pid_loop, warn_if_diverging
from .timedomain.filters import StreamingLowPass
from .timedomain.memory import MEMORIES, MemoryHolder, make_memory

MODES = (2, 3)
INTEGRATIONS = ("trapezoidal", "euler")
#: relative tolerance on ``2*pi/(omega*T_s)`` being an integer, and on two sample times being equal
SAMPLE_TOL = 1e-9
#: bytes a sampled loop's record holds per sample (its signals, inputs, modes and times)
RECORD_BYTES = 10 * 8


def increment_response(alpha: float, theta: np.ndarray, T_s: float) -> np.ndarray:
    """The response ``H(theta)`` of the increment ``I^alpha(e)(t_k) - I^alpha(e)(t_{k-1})`` of the samples
    joined linearly, lower terminal minus infinity, at ``theta`` in ``(0, 2*pi)`` (module docstring).

    Examples
    --------
    >>> th = np.array([0.3])
    >>> bool(np.allclose(increment_response(1.0, th, 1.0), (1 + np.exp(-0.3j)) / 2))   # the trapezoid
    True
    """
    from scipy.special import zeta

    q = np.asarray(theta, dtype=float) / (2 * math.pi)
    pre = (1 - np.exp(-2j * math.pi * q)) * 4 * np.sin(math.pi * q) ** 2 * (2 * math.pi) ** (-2 - alpha) * T_s**alpha
    return pre * (np.exp(-0.5j * math.pi * alpha) * zeta(2 + alpha, q) + np.exp(0.5j * math.pi * alpha)
                  * zeta(2 + alpha, 1 - q))


def rate_response(alpha: float, theta: np.ndarray, T_s: float) -> np.ndarray:
    """The response of ``D^{1-alpha}(e)(t_k)`` (the samples joined linearly, lower terminal minus infinity).

    Examples
    --------
    >>> bool(np.allclose(rate_response(1.0, np.array([0.3]), 1.0), 1.0))   # D^0 e = e
    True
    """
    from scipy.special import zeta

    q = np.asarray(theta, dtype=float) / (2 * math.pi)
    b = 0.5 * math.pi * (1 - alpha)
    pre = 4 * np.sin(math.pi * q) ** 2 * (2 * math.pi) ** (-1 - alpha) * T_s ** (alpha - 1)
    return pre * (np.exp(1j * b) * zeta(1 + alpha, q) + np.exp(-1j * b) * zeta(1 + alpha, 1 - q))


def _periodic_hosidf(who: str, steady_output, n: Any, omega: Any, dps, weight=None) -> np.ndarray:
    """``N_n`` from the DFT of one period of ``steady_output(omega)`` (the output's samples), times
    ``weight(n, M)`` where given (a filter at the harmonic); ``n < M/2``, ``M`` the samples per period."""
    if dps is not None:
        raise ValueError(f"dps is not available for a {who} (float64 only); pass dps=None")
    n = _params.check_harmonic(n)
    w = _params.check_positive("omega", omega)
    n, w = np.broadcast_arrays(n, w)
    out = np.empty(n.shape, dtype=complex)
    cache = {}
    for idx in np.ndindex(n.shape):
        wi = float(w[idx])
        if wi not in cache:
            u = steady_output(wi)
            cache[wi] = np.fft.fft(u) / u.size
        U = cache[wi]
        M = U.size
        if 2 * n[idx] >= M:
            raise ValueError(f"n must be below M/2 = {M / 2:g} (the samples per period of omega = {wi:g}); "
                             f"got {int(n[idx])}")
        out[idx] = 2j * (1.0 if weight is None else weight(int(n[idx]), M)) * U[n[idx]]
    return out


def samples_per_period(omega: float, T_s: float, name: str = "omega") -> int:
    """``M = 2*pi/(omega*T_s)``, which must be an integer (the sine's period a multiple of ``T_s``).

    Examples
    --------
    >>> samples_per_period(2 * np.pi * 200, 1e-4)
    50
    >>> samples_per_period(1000.0, 1e-4)  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    ValueError: omega = 1000 rad/s has a period of 62.8319 samples of T_s = 0.0001 s; it must be a whole number ...
    """
    w = _params.check_positive_scalar(name, omega)
    x = 2 * math.pi / (w * T_s)
    M = int(round(x))
    if M < 4 or abs(x - M) > SAMPLE_TOL * x:
        lo, hi = max(math.floor(x), 4), max(math.ceil(x), 5)
        raise ValueError(f"{name} = {w:g} rad/s has a period of {x:g} samples of T_s = {T_s:g} s; it must be a "
                         f"whole number (omega = 2*pi/(M*T_s) for an integer M >= 4, e.g. "
                         f"{2 * math.pi / (lo * T_s):g} or {2 * math.pi / (hi * T_s):g})")
    return M


class DiscreteHIGS(ElementBase):
    """The (fractional-order) HIGS computed at the sample time ``T_s`` (module docstring).

    Parameters
    ----------
    alpha : float
        The order, ``0 < alpha <= 1`` (``alpha = 1``: the HIGS of eq. ``eq.HIGSSS``).
    omega_h, k_h : float
        The integrator frequency and the gain, ``> 0`` (eq. ``eq.FrHIGSSS``).
    T_s : float
        The sample time in s, ``> 0``.
    modes : {3, 2}
        Trimodal (the projection onto the sector) or bimodal (gain mode wherever the integrator
        would leave the sector).
    integration : {"trapezoidal", "euler"}
        The integrator (``"euler"``, backward Euler, for ``alpha = 1`` only).

    Examples
    --------
    >>> H = DiscreteHIGS(0.5, 1.0, 2.0, T_s=1e-3)
    >>> r = H.runner(1e-3, 5)
    >>> [round(r.step(1.0), 6) for _ in range(3)], r.mode
    ([0.023788, 0.043495, 0.056324], 1)
    """

    def __init__(self, alpha: float = 1.0, omega_h: float = 1.0, k_h: float = 1.0, T_s: float = 1e-4,
                 modes: int = 3, integration: str = "trapezoidal"):
        self.alpha = _params.check_fraction("alpha", alpha)
        if self.alpha == 0:
            raise ValueError("alpha must be in (0, 1] for a DiscreteHIGS; got 0 (alpha = 0 is a static "
                             "element: use a gain)")
        self.omega_h = _params.check_positive_scalar("omega_h", omega_h)
        self.k_h = _params.check_positive_scalar("k_h", k_h)
        self.T_s = _params.check_positive_scalar("T_s", T_s)
        if isinstance(modes, bool) or modes not in MODES:
            raise ValueError(f"modes must be 3 (trimodal) or 2 (bimodal); got {modes!r}")
        self.modes = int(modes)
        self.integration = _params.check_choice("integration", integration, INTEGRATIONS)
        if self.integration == "euler" and self.alpha != 1:
            raise ValueError(f"integration='euler' is for alpha = 1 only; got alpha = {self.alpha} "
                             "(use 'trapezoidal', the product rule)")

    def __repr__(self) -> str:
        return (f"DiscreteHIGS(alpha={self.alpha:g}, omega_h={self.omega_h:g}, k_h={self.k_h:g}, T_s={self.T_s:g}, "
                f"modes={self.modes}" + ("" if self.integration == "trapezoidal" else ", integration='euler'") + ")")

    def __eq__(self, other) -> bool:
        return isinstance(other, DiscreteHIGS) and self.parameters == other.parameters

    __hash__ = None

    @property
    def parameters(self) -> dict:
        """``alpha, omega_h, k_h, T_s, modes, integration``."""
        return {"alpha": self.alpha, "omega_h": self.omega_h, "k_h": self.k_h, "T_s": self.T_s,
                "modes": self.modes, "integration": self.integration}

    @property
    def has_memory(self) -> bool:
        """Whether the element keeps a fractional memory (``alpha < 1``)."""
        return self.alpha < 1

    def sector(self) -> Sector:
        """``[0, k_h]``: every output sample lies in the sector (by the mode logic)."""
        return Sector(self.k_h)

    # -- the mode logic, shared by the runner and the periodic steady state ------------------------

    def _update(self, u_prev: float, mode_prev: int, e: float, dJ: float, r: float, paper: bool) -> tuple[float, int]:
        k_h = self.k_h
        gain = k_h * e
        if paper and mode_prev == 2 and r * e < 0:  # the second condition of F_2: stay on the face
            return gain, 2
        cand = u_prev + dJ
        if e == 0.0:
            return 0.0, (3 if self.modes == 3 else 2)
        if cand * e < 0:
            return (0.0, 3) if self.modes == 3 else (gain, 2)
        if abs(cand) > abs(gain):
            return gain, 2
        return cand, 1

    def runner(self, h: float, steps: int, variant: str = "paper", memory: str = "compressed", impulse: float = 0.0,
               state: dict | None = None) -> DiscreteRunner:
        """The element sample by sample: ``h`` must be ``T_s`` (it runs at its own sample time).

        ``state``: ``{"u": output, "e": input, "mode": mode}`` at the sample before the first
        (``alpha = 1`` only); ``impulse`` must be 0 (a sampled element sees samples).
        """
        h = _params.check_positive_scalar("h", h)
        if abs(h - self.T_s) > SAMPLE_TOL * self.T_s:
            raise ValueError(f"the step h = {h:g} s differs from the element's sample time T_s = {self.T_s:g} s "
                             "(a DiscreteHIGS runs at T_s: step it once per sample, e.g. in a SampledLoop)")
        _params.check_variant(variant)
        _params.check_choice("memory", memory, MEMORIES)
        if impulse:
            raise ValueError(f"impulse must be 0 for a sampled element (it sees samples only); got {impulse}")
        return DiscreteRunner(self, int(steps), variant, memory, state)

    def steady_state(self, omega: float, e_hat: float = 1.0, variant: str = "paper"):
        """``(t, e, u, mode)`` over one period of the periodic steady state for ``e_hat*sin(omega*k*T_s)``.

        Raises
        ------
        ValueError
            When the period ``2*pi/omega`` is not a whole number of samples ``T_s`` (at least 4).

        Examples
        --------
        >>> t, e, u, mode = DiscreteHIGS(1.0, 1.0, 1.0, T_s=2 * np.pi / 100).steady_state(1.0)
        >>> t.size, bool(np.all(u * e >= 0) and np.all(np.abs(u) <= np.abs(e) + 1e-15))   # in the sector
        (100, True)
        """
        _params.check_variant(variant)
        eh = _params.check_positive_scalar("e_hat", e_hat)
        M = samples_per_period(omega, self.T_s)
        w = 2 * math.pi / (M * self.T_s)
        k = np.arange(M)
        t = k * self.T_s
        e = eh * np.sin(w * t)
        E = np.fft.fft(e)
        theta = 2 * math.pi * k[1:] / M
        if self.alpha == 1 and self.integration == "euler":
            dJ = self.omega_h * self.T_s * e
        elif self.alpha == 1:
            dJ = self.omega_h * self.T_s * 0.5 * (e + np.roll(e, 1))
        else:
            Hk = np.concatenate([[0], increment_response(self.alpha, theta, self.T_s)])
            dJ = self.omega_h * np.real(np.fft.ifft(Hk * E))
        if self.alpha == 1:
            r = self.omega_h * e
        else:
            Rk = np.concatenate([[0], rate_response(self.alpha, theta, self.T_s)])
            r = self.omega_h * np.real(np.fft.ifft(Rk * E))
        paper = variant == "paper"
        u_prev, m_prev = 0.0, 1
        previous = None
        for _ in range(1000):
            u = np.empty(M)
            mode = np.empty(M, dtype=np.int8)
            for j in range(M):
                u_prev, m_prev = self._update(u_prev, m_prev, float(e[j]), float(dJ[j]), float(r[j]), paper)
                u[j], mode[j] = u_prev, m_prev
            if previous is not None and np.array_equal(mode, previous[1]) and np.max(np.abs(u - previous[0])) <= (
                    1e-14 * max(float(np.max(np.abs(u))), 1e-300)):
                break
            previous = (u, mode)
        return t, e, u, mode

    def hosidf(self, n: Any, omega: Any, dps: int | None = None):
        """``N_n(omega) = 2j*U_n/e_hat`` from the DFT of the periodic steady state's samples (module docstring).

        ``omega`` must have a period of a whole number ``M`` of samples and ``n < M/2``.

        Examples
        --------
        >>> H = DiscreteHIGS(1.0, 1.0, 1.0, T_s=2 * np.pi / 400)
        >>> N = H.hosidf([1, 2, 3], 1.0)
        >>> bool(abs(N[1]) < 1e-14), bool(abs(N[2]) > 0.01)     # odd harmonics only
        (True, True)
        """
        return _periodic_hosidf("DiscreteHIGS", lambda w: self.steady_state(w)[2], n, omega, dps)

    def simulated_harmonics(self, omega: float, n_max: int, periods: int = 40, variant: str = "paper",
                            e_hat: float = 1.0, memory: str = "full"):
        """``N_n``, ``n = 1..n_max``, from the runner started at rest and run ``periods`` periods (the
        last one's DFT): the causal route, for comparison with :meth:`hosidf`.

        Examples
        --------
        >>> H = DiscreteHIGS(1.0, 1.0, 1.0, T_s=2 * np.pi / 200)
        >>> bool(np.allclose(H.simulated_harmonics(1.0, 5, periods=4), H.hosidf(np.arange(1, 6), 1.0)))
        True
        """
        M = samples_per_period(omega, self.T_s)
        eh = _params.check_positive_scalar("e_hat", e_hat)
        periods = _params.check_integer("periods", periods, 2)
        _params.check_integer("n_max", n_max, 1, M // 2, high_open=True)
        w = 2 * math.pi / (M * self.T_s)
        r = self.runner(self.T_s, periods * M, variant=variant, memory=memory)
        k = np.arange(periods * M)
        e = eh * np.sin(w * k * self.T_s)
        u = np.array([r.step(float(x)) for x in e])
        U = np.fft.fft(u[-M:]) / M
        return 2j * U[1:n_max + 1] / eh


def low_pass_response(order: float, omega_r: float, theta: np.ndarray, T_s: float, terms: int = 4000) -> np.ndarray:
    """The response at ``theta`` in ``(0, 2*pi)`` of ``(1 + s/omega_r)**-order`` applied to the samples joined
    linearly (product integration, :class:`~higsym.timedomain.filters.StreamingLowPass`), lower terminal
    minus infinity: ``4*sin(theta/2)**2*sum_l f(phi_l)/phi_l**2`` with ``phi_l = theta + 2*pi*l`` and
    ``f(phi) = (1 + j*phi/(omega_r*T_s))**-order``, the aliases ``|l| <= terms`` summed, the rest by
    the leading term of ``f`` in closed form (Hurwitz zeta; the remainder below ``terms**-(2+order)``).

    Examples
    --------
    >>> th = np.array([0.2])
    >>> bool(np.allclose(low_pass_response(0.0, 1.0, th, 0.01), 1.0))     # order 0: the identity
    True
    """
    from scipy.special import zeta

    nu = _params.check_fraction("order", order)
    c = _params.check_positive_scalar("omega_r", omega_r) * T_s
    q = np.asarray(theta, dtype=float).ravel() / (2 * math.pi)
    ls = np.arange(-terms, terms + 1)
    phi = 2 * math.pi * (q[:, None] + ls[None, :])
    total = np.sum((1 + 1j * phi / c) ** -nu / phi**2, axis=1)
    tail = (c**nu * (2 * math.pi) ** (-2 - nu)) * (np.exp(-0.5j * math.pi * nu) * zeta(2 + nu, terms + 1 + q)
                                                   + np.exp(0.5j * math.pi * nu) * zeta(2 + nu, terms + 1 - q))
    return (4 * np.sin(math.pi * q) ** 2 * (total + tail)).reshape(np.shape(theta))


class DiscreteGeneralizedHIGS(ElementBase):
    """Architecture a in a digital controller: :class:`DiscreteHIGS` followed by the complementary filter
    ``(1 + s/omega_r)**-(1-alpha)`` computed on the samples (product integration of the samples joined
    linearly, the stepper's streaming memory; at rest: every sample before the first is 0).

    ``hosidf``: the core's exact periodic steady state filtered by the filter's discrete response
    (:func:`low_pass_response`).

    Examples
    --------
    >>> from higsym import GeneralizedHIGS
    >>> H = DiscreteGeneralizedHIGS(0.68, 1.0, 1.0, 1.0, T_s=2 * np.pi / 400)
    >>> N1, exact = complex(H.describing_function(1.0)), complex(GeneralizedHIGS(0.68, 1.0).describing_function(1.0))
    >>> bool(abs(N1 - exact) < 1e-3 * abs(exact))
    True
    """

    def __init__(self, alpha: float, omega_h: float, k_h: float = 1.0, omega_r: float = 1.0, T_s: float = 1e-4,
                 modes: int = 3):
        self.core = DiscreteHIGS(alpha, omega_h, k_h, T_s, modes)
        self.omega_r = _params.check_positive_scalar("omega_r", omega_r)
        self.alpha, self.T_s, self.k_h = self.core.alpha, self.core.T_s, self.core.k_h

    def __repr__(self) -> str:
        return f"DiscreteGeneralizedHIGS({self.core!r}, omega_r={self.omega_r:g})"

    @property
    def parameters(self) -> dict:
        """The core's parameters and ``omega_r``."""
        return {**self.core.parameters, "omega_r": self.omega_r}

    @property
    def has_memory(self) -> bool:
        """Whether the core or the filter keeps a fractional memory (``alpha < 1``)."""
        return self.alpha < 1

    def sector(self) -> Sector:
        """The core's sector ``[0, k_h]`` with the (continuous) complementary filter behind it."""
        order, w_r = 1 - self.alpha, self.omega_r
        return Sector(self.k_h, after=lambda w: (1 + 1j * np.asarray(w, dtype=float) / w_r) ** -order)

    def runner(self, h: float, steps: int, variant: str = "paper", memory: str = "compressed", impulse: float = 0.0,
               state: dict | None = None) -> _FilteredRunner:
        """The core's runner, its output through the filter (``state`` refused for ``alpha < 1``)."""
        return _FilteredRunner(self.core.runner(h, steps, variant, memory, impulse, state), 1 - self.alpha,
                               self.omega_r, self.T_s, int(steps), memory)

    def hosidf(self, n: Any, omega: Any, dps: int | None = None):
        """``N_n`` of the filtered periodic steady state (``n < M/2``, ``M`` the samples per period)."""
        def through_filter(k: int, M: int) -> complex:
            return low_pass_response(1 - self.alpha, self.omega_r, np.array([2 * math.pi * k / M]), self.T_s)[0]

        return _periodic_hosidf("DiscreteGeneralizedHIGS", lambda w: self.core.steady_state(w)[2], n, omega, dps,
                                through_filter)


class _FilteredRunner:
    """A core runner with a :class:`~higsym.timedomain.filters.StreamingLowPass` behind it."""

    passed = 0.0

    def __init__(self, core, order: float, omega_r: float, T_s: float, steps: int, memory: str):
        self.core = core
        self.filter = StreamingLowPass(order, omega_r, T_s, steps + 2, memory=memory) if order > 0 else None
        if self.filter is not None:
            self.filter.push(0.0)  # the sample before the first: at rest

    @property
    def mode(self) -> int:
        return self.core.mode

    def step(self, v: float) -> float:
        w = self.core.step(v)
        return self.filter.push(w) if self.filter is not None else w

    def state(self) -> dict:
        return self.core.state()

    def state_vector(self) -> np.ndarray:
        """The core's and the filter's states, then their memories' (:func:`~higsym.element.joined_state`)."""
        return joined_state((self.core, self.filter))

    def load_state(self, vector) -> None:
        """Set the core's and the filter's states."""
        load_joined_state((self.core, self.filter), vector)

    def copy(self) -> "_FilteredRunner":
        """An independent runner in the same state."""
        new = copy.copy(self)
        new.core = self.core.copy()
        new.filter = self.filter.copy() if self.filter is not None else None
        return new

    def memories(self) -> tuple:
        """The core's and the filter's compressed fractional memories."""
        return joined_memories((self.core, self.filter))

    def set_periodic_past(self, records: list) -> list:
        """The memories set to their inputs' infinite periodic past."""
        return joined_periodic_past((self.core, self.filter), records)


class DiscreteRunner(MemoryHolder):
    """:class:`DiscreteHIGS` sample by sample (its :meth:`~DiscreteHIGS.runner`).

    Examples
    --------
    >>> r = DiscreteHIGS(1.0, 10.0, 1.0, T_s=0.01).runner(0.01, 3)
    >>> [round(r.step(1.0), 6) for _ in range(3)], r.mode, r.state()["mode"]   # Tustin: 0.05, then 0.1 per sample
    ([0.05, 0.15, 0.25], 1, 1)
    """

    passed = 0.0

    def __init__(self, element: DiscreteHIGS, steps: int, variant: str, memory: str, state: dict | None):
        self.el, self.paper = element, variant == "paper"
        self.u, self.e_prev, self._mode, self.k = 0.0, 0.0, 1, 0
        if state:
            if element.alpha < 1:
                raise ValueError("state is for alpha = 1 only: the history of a fractional element cannot be given")
            self.u, self.e_prev = float(state.get("u", 0.0)), float(state.get("e", 0.0))
            self._mode, self.k = int(state.get("mode", 1)), 1
        self.memory = None
        if element.alpha < 1:  # the sample before the first is 0 (at rest): the first interval ramps from it
            self.memory = make_memory(memory, element.alpha, 0.0, element.T_s, max(int(steps), 2) + 2)
            self.memory.push(0.0)
            self.J = 0.0

    @property
    def mode(self) -> int:
        return self._mode

    def step(self, v: float) -> float:
        el = self.el
        v = float(v)
        if self.memory is not None:
            value, rate = self.memory.push(v)
            J = el.omega_h * value
            dJ, self.J = J - self.J, J
            r = el.omega_h * rate if math.isfinite(rate) else 0.0
        else:
            if el.integration == "euler":
                dJ = el.omega_h * el.T_s * v
            else:
                dJ = el.omega_h * el.T_s * 0.5 * (v + self.e_prev)
            r = el.omega_h * v
        self.u, self._mode = el._update(self.u, self._mode, v, dJ, r, self.paper)
        self.e_prev, self.k = v, self.k + 1
        return self.u

    def state(self) -> dict:
        """``{"u", "e", "mode"}`` at the last sample."""
        return {"u": self.u, "e": self.e_prev, "mode": self._mode}

    def state_vector(self) -> np.ndarray:
        """``(u, e)`` at the last sample; for ``alpha < 1`` then the memory term ``J`` and the memory's states.
        The mode and the sample count are kept by :meth:`copy`, left by :meth:`load_state`.

        Examples
        --------
        >>> r = DiscreteHIGS(0.5, 10.0, 1.0, T_s=0.01).runner(0.01, 50)
        >>> _ = [r.step(1.0) for _ in range(30)]
        >>> c = r.copy()
        >>> c.load_state(np.zeros(r.state_vector().size)); c.load_state(r.state_vector())
        >>> c.step(0.5) == r.step(0.5)
        True
        """
        own = np.array([self.u, self.e_prev] + ([self.J] if self.memory is not None else []))
        return own if self.memory is None else np.concatenate([own, self.memory.state_vector()])

    def load_state(self, vector) -> None:
        """Set the state in :meth:`state_vector`'s layout."""
        v = np.asarray(vector, dtype=float)
        size = self.state_vector().size
        if v.shape != (size,):
            raise ValueError(f"vector must hold {size} numbers (DiscreteRunner.state_vector); got shape {v.shape}")
        self.u, self.e_prev = float(v[0]), float(v[1])
        if self.memory is not None:
            self.J = float(v[2])
            self.memory.load_state(v[3:])

    def set_periodic_past(self, records: list) -> list:
        """The memory set to its input's infinite periodic past, the memory term ``J`` moved with it."""
        dH, dK = self.memory.set_periodic_past(records[0])
        self.J += self.el.omega_h * float(self.memory.w_far @ dH)
        return [(dH, dK)]


# --- sampled loops ---------------------------------------------------------------------------------

def _discrete_part(part, name: str, T_s: float):
    """``(A, B, C, D)`` of a controller part: a number, or a SISO discrete-time system with ``dt = T_s``."""
    ct = control()
    if is_number(part):
        if not math.isfinite(float(part)):
            raise ValueError(f"{name} must be finite; got {part}")
        return np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)), np.array([[float(part)]])
    if is_frd(part) or not isinstance(part, (ct.TransferFunction, ct.StateSpace)):
        raise TypeError(f"{name} must be a discrete-time control.TransferFunction or StateSpace (dt = T_s) or a "
                        f"number; got {type(part).__name__}")
    _params.check_finite_part(name, part)
    if part.ninputs != 1 or part.noutputs != 1:
        raise ValueError(f"{name} must be SISO; got {part.ninputs} inputs and {part.noutputs} outputs")
    dt = part.dt
    if dt in (0, None) or dt is True:
        raise ValueError(f"{name} must be a discrete-time system with dt = T_s = {T_s:g} s; got dt = {dt} "
                         f"(discretize it, e.g. control.sample_system({name}, {T_s:g}, 'tustin'))")
    if abs(float(dt) - T_s) > SAMPLE_TOL * T_s:
        raise ValueError(f"{name} has dt = {float(dt):g} s; the loop samples at T_s = {T_s:g} s (they must agree)")
    ss = ct.ss(part)
    A, B, C, D = (np.atleast_2d(np.asarray(m, dtype=float)) for m in (ss.A, ss.B, ss.C, ss.D))
    if A.size == 0:
        A, B, C = np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0))
    return A, B, C, D


class SampledLoop:
    """A continuous plant with a zero-order hold, and a digital controller around an element, at ``T_s``.

    The loop of :class:`higsym.loop.Loop` at the samples ``t_k = k*T_s``: ``e_k = r_k - y_k``,
    ``v = pre(e)``, ``w_k = element(v_k)`` (its runner, one step per sample), ``u = post(w) +
    parallel(v)`` (discrete-time parts, ``dt = T_s``), and ``u_k + d_k`` held over
    ``[t_k, t_{k+1})`` into the plant, whose ZOH discretization gives ``y`` at the samples
    exactly (no computation delay: ``u_k`` acts from ``t_k``). The plant must be strictly proper.

    Parameters
    ----------
    plant : control.TransferFunction or control.StateSpace
        Continuous time (a model: measured data is refused).
    element : an element with a runner at ``T_s`` (a :class:`DiscreteHIGS`), or a number
    T_s : float
        The sample time in s.
    pre, post, parallel : discrete-time systems with ``dt = T_s``, or numbers

    Examples
    --------
    >>> import control as ct
    >>> s = ct.tf("s")
    >>> loop = SampledLoop(1 / (s + 1), 2.0, T_s=0.01)
    >>> res = loop.step(5.0)
    >>> bool(abs(res.y[-1] - 2 / 3) < 1e-6)      # the static gain 2/(1 + 2)
    True
    """

    def __init__(self, plant, element, T_s: float, pre=None, post=None, parallel=None):
        ct = control()
        self.T_s = _params.check_positive_scalar("T_s", T_s)
        if is_frd(plant):
            raise ValueError("plant is measured data (a control.FrequencyResponseData): a sampled loop's simulation "
                             "needs a model (fit one)")
        if not isinstance(plant, (ct.TransferFunction, ct.StateSpace)):
            raise TypeError(f"plant must be a continuous-time control.TransferFunction or StateSpace; got "
                            f"{type(plant).__name__}")
        if plant.dt not in (0, None):
            raise ValueError(f"plant must be continuous-time (dt = 0; the loop discretizes it with a ZOH); got "
                             f"dt = {plant.dt}")
        if plant.ninputs != 1 or plant.noutputs != 1:
            raise ValueError(f"plant must be SISO; got {plant.ninputs} inputs and {plant.noutputs} outputs")
        _params.check_finite_part("plant", plant)  # before the discretization's matrix exponential
        pd = ct.sample_system(ct.ss(plant), self.T_s, "zoh")
        self.Ap, self.Bp, self.Cp, self.Dp = (np.atleast_2d(np.asarray(m, dtype=float))
                                              for m in (pd.A, pd.B, pd.C, pd.D))
        if abs(self.Dp[0, 0]) > 0:
            raise ValueError("plant must be strictly proper (its output at t_k cannot depend on the input held "
                             "from t_k)")
        self.plant = plant
        self.linear_element = float(element) if is_number(element) else None
        if self.linear_element is None:
            if not hasattr(element, "runner"):
                raise TypeError(f"element must be an element with a runner (a DiscreteHIGS) or a number; got "
                                f"{type(element).__name__}")
            Ts = getattr(element, "T_s", None)
            if Ts is not None and abs(float(Ts) - self.T_s) > SAMPLE_TOL * self.T_s:
                raise ValueError(f"the element runs at T_s = {float(Ts):g} s; the loop samples at T_s = "
                                 f"{self.T_s:g} s (they must agree)")
        self.element = element
        self.parts = {name: _discrete_part(1.0 if p is None and name != "parallel" else (0.0 if p is None else p),
                                           name, self.T_s)
                      for name, p in (("pre", pre), ("post", post), ("parallel", parallel))}

    def __repr__(self) -> str:
        return f"SampledLoop(T_s={self.T_s:g}, element={self.element!r})"

    def transition(self, gain: float) -> np.ndarray:
        """The loop's state transition over one sample with the element replaced by ``gain`` (``r = d = 0``).

        The state is ``(pre, post, parallel, plant)``'s, stacked; its eigenvalues are the sampled
        loop's poles (``z``) with the element at that gain.

        Examples
        --------
        >>> import control as ct
        >>> Phi = SampledLoop(1 / (ct.tf("s") + 1), 2.0, T_s=0.01).transition(2.0)
        >>> bool(np.isclose(np.linalg.eigvals(Phi)[0], 1 + 3 * (np.exp(-0.01) - 1)))   # y' = a*y + (1 - a)*2*(-y)
        True
        """
        g = _params.check_finite_scalar("gain", gain)
        (A1, B1, C1, D1), (A2, B2, C2, D2), (A3, B3, C3, D3) = (self.parts[k] for k in ("pre", "post", "parallel"))
        sizes = [A1.shape[0], A2.shape[0], A3.shape[0], self.Ap.shape[0]]
        cuts = np.cumsum([0] + sizes)

        def advance(z):  # the sample loop of simulate, linear, at r = d = 0
            x1, x2, x3, xp = (z[cuts[i]:cuts[i + 1]] for i in range(4))
            e = -float(self.Cp[0] @ xp)
            v = (float(C1[0] @ x1) if x1.size else 0.0) + float(D1[0, 0]) * e
            w = g * v
            u = (float(C2[0] @ x2) if x2.size else 0.0) + float(D2[0, 0]) * w + \
                (float(C3[0] @ x3) if x3.size else 0.0) + float(D3[0, 0]) * v
            return np.concatenate([A1 @ x1 + B1[:, 0] * e, A2 @ x2 + B2[:, 0] * w, A3 @ x3 + B3[:, 0] * v,
                                   self.Ap @ xp + self.Bp[:, 0] * u])

        n = int(cuts[-1])
        return np.column_stack([advance(col) for col in np.eye(n)]) if n else np.zeros((0, 0))

    def time_constant(self) -> float | None:
        """The sampled loop's shortest time constant [s], ``T_s/max|ln z|`` over its poles ``z`` with the
        element's output held (gain 0) and at its gain mode (the sector's upper gain, a filter behind it at
        its DC gain; a number element: that gain), poles at ``z = 0`` (delays) left out; ``None`` when every
        pole is at ``z = 1``. As :meth:`higsym.loop.Loop.time_constant`, for :func:`~higsym.loop.judge_record`.

        Examples
        --------
        >>> import control as ct
        >>> from higsym import HIGS
        >>> s = ct.tf("s")
        >>> loop = SampledLoop(1 / (s * (s + 1)), DiscreteHIGS(1.0, 1.0, 2.0, T_s=0.01), T_s=0.01)
        >>> round(loop.time_constant(), 2)          # the continuous loop's 1/sqrt(2)
        0.71
        """
        gains = [0.0]
        if self.linear_element is not None:
            gains = [self.linear_element]
        else:
            sector = self.element.sector() if hasattr(self.element, "sector") else None
            if sector is not None and math.isfinite(float(sector.upper)):
                g = float(sector.upper)
                if sector.after is not None:
                    g *= float(np.real(np.asarray(sector.after(np.array([0.0])), dtype=complex).ravel()[0]))
                gains.append(g)
        z = np.concatenate([np.linalg.eigvals(self.transition(g)) for g in gains]) if self.Ap.size else np.zeros(0)
        z = z[np.abs(z) > 1e-12]
        rates = np.abs(np.log(z.astype(complex))) / self.T_s
        rho = float(np.max(rates)) if rates.size else 0.0
        return 1.0 / rho if rho > 1e-12 / self.T_s else None

    def loop_gain_df(self, omega: Any) -> np.ndarray:
        """``L_DF(e^{j*omega*T_s})``: the sampled loop's gain with the element replaced by its describing
        function, the plant by its ZOH equivalent (the hold's half-sample lag included), at
        frequencies whose period is a whole number of samples (a number element: its gain).

        Examples
        --------
        >>> import control as ct
        >>> loop = SampledLoop(1 / ct.tf("s"), 1.0, T_s=1e-3)
        >>> L = loop.loop_gain_df([2 * np.pi])           # ~ 1/(j*omega) delayed by T_s/2
        >>> bool(abs(L[0] * 2j * np.pi * np.exp(1j * np.pi * 1e-3) - 1) < 1e-5)
        True
        """
        w = np.atleast_1d(_params.check_positive("omega", omega)).astype(float).ravel()
        z = np.exp(1j * w * self.T_s)

        def response(A, B, C, D):
            if A.size == 0:
                return np.full(z.shape, complex(D[0, 0]))
            eye = np.eye(A.shape[0])
            return np.array([complex((C @ np.linalg.solve(zi * eye - A, B))[0, 0] + D[0, 0]) for zi in z])

        P = response(self.Ap, self.Bp, self.Cp, self.Dp)
        pre, post, par = (response(*self.parts[k]) for k in ("pre", "post", "parallel"))
        if self.linear_element is not None:
            N1 = np.full(z.shape, self.linear_element, dtype=complex)
        else:
            N1 = np.array([complex(self.element.describing_function(x)) for x in w])
        return P * (post * N1 + par) * pre

    def simulate(self, n: int, r=0.0, d=0.0, variant: str = "paper", memory: str = "compressed",
                 period: float | None = None) -> LoopResponse:
        """The loop over ``n`` samples from rest for ``r``, ``d`` (numbers or arrays of ``n`` samples).

        Examples
        --------
        >>> import control as ct
        >>> s = ct.tf("s")
        >>> res = SampledLoop(1 / s, 1.0, T_s=0.1).simulate(3, r=1.0)
        >>> np.round(res.y, 12).tolist()          # y_{k+1} = y_k + 0.1*(1 - y_k)
        [0.0, 0.1, 0.19]
        """
        n = _params.check_integer("n", n, 2)
        check_record_size(n * self.T_s, self.T_s, n, RECORD_BYTES, "T_s")
        sig = {}
        for name, x in (("r", r), ("d", d)):
            arr = np.full(n, float(x)) if np.ndim(x) == 0 else np.asarray(x, dtype=float)
            if arr.shape != (n,) or not np.all(np.isfinite(arr)):
                raise ValueError(f"{name} must be a finite number or {n} finite samples; got shape {arr.shape}")
            sig[name] = arr
        (A1, B1, C1, D1), (A2, B2, C2, D2), (A3, B3, C3, D3) = (self.parts[k] for k in ("pre", "post", "parallel"))
        x1, x2, x3 = np.zeros(A1.shape[0]), np.zeros(A2.shape[0]), np.zeros(A3.shape[0])
        xp = np.zeros(self.Ap.shape[0])
        runner = None
        if self.linear_element is None:
            runner = self.element.runner(self.T_s, n, variant=variant, memory=memory)
        out = {k: np.empty(n) for k in ("y", "e", "v", "w", "u")}
        mode = np.ones(n, dtype=np.int8)
        d1, d2, d3 = float(D1[0, 0]), float(D2[0, 0]), float(D3[0, 0])
        for k in range(n):
            y = float(self.Cp[0] @ xp)
            e = sig["r"][k] - y
            v = float(C1[0] @ x1) + d1 * e if x1.size else d1 * e
            if runner is None:
                w = self.linear_element * v
            else:
                w = _params.finite_output(self.element, runner.step(v), k * self.T_s, v)
                mode[k] = runner.mode
            u = (float(C2[0] @ x2) if x2.size else 0.0) + d2 * w + (float(C3[0] @ x3) if x3.size else 0.0) + d3 * v
            if x1.size:
                x1 = A1 @ x1 + B1[:, 0] * e
            if x2.size:
                x2 = A2 @ x2 + B2[:, 0] * w
            if x3.size:
                x3 = A3 @ x3 + B3[:, 0] * v
            xp = self.Ap @ xp + self.Bp[:, 0] * (u + sig["d"][k])
            for key, val in (("y", y), ("e", e), ("v", v), ("w", w), ("u", u)):
                out[key][k] = val
        t = np.arange(n) * self.T_s
        verdict = judge_record(t, {"y": out["y"], "u": out["u"]}, sig, period, time_constant=self.time_constant())
        res = LoopResponse(t=t, r=sig["r"], y=out["y"], u=out["u"], e=out["e"], v=out["v"], w=out["w"], mode=mode,
                           step=self.T_s, verdict=verdict, info={"T_s": self.T_s, "sampled": True})
        warn_if_diverging(res)
        return res

    def step(self, t_end: float, amplitude: float = 1.0, **options) -> LoopResponse:
        """The response to ``r = amplitude`` from ``t = 0`` over ``[0, t_end]``, at the samples.

        Examples
        --------
        >>> import control as ct
        >>> res = SampledLoop(1 / (ct.tf("s") + 1), 1.0, T_s=0.01).step(8.0)
        >>> res.verdict.state
        'settled'
        """
        T = _params.check_positive_scalar("t_end", t_end)
        n = int(math.floor(T / self.T_s + 1e-9)) + 1
        check_record_size(T, self.T_s, n, RECORD_BYTES, "T_s")
        return self.simulate(n, r=_params.check_finite_scalar("amplitude", amplitude), **options)


def sampled_pid_loop(T_s: float, alpha: float = 1.0, omega_c: float = 200 * math.pi, k_h: float = 1.0,
                     omega_r: float = 1.0, modes: int = 3) -> SampledLoop:
    """The PID loop of Section IV (:func:`higsym.loop.pid_loop`) with its controller running at ``T_s``.

    The plant (the unit mass) behind a zero-order hold; the PD ``1 + s/omega_d`` as the backward
    difference ``s -> (1 - 1/z)/T_s`` (the ideal PD needs no pole then); the lag and the
    integrator's ``1 + omega_r/s`` by Tustin's rule; the element as :class:`DiscreteHIGS`
    (``alpha = 1``) or :class:`DiscreteGeneralizedHIGS` (architecture a, ``alpha < 1``) with the
    continuous loop's (tuned) ``omega_h``, ``k_h`` and ``omega_r``.

    Examples
    --------
    >>> loop = sampled_pid_loop(1e-5)
    >>> res = loop.step(0.05)
    >>> bool(abs(res.overshoot - pid_loop(1.0).step(t_end=0.05).overshoot) < 1.0)   # 100 kHz: near the continuous
    True
    """
    Ts = _params.check_positive_scalar("T_s", T_s)
    a = _params.check_fraction("alpha", alpha)
    if a == 0:
        raise ValueError("alpha must be in (0, 1] for the sampled PID loop; got 0")
    ct = control()
    cont = pid_loop(a, omega_c=omega_c, k_h=k_h, omega_r=omega_r)
    core = cont.element.parameters
    w_d = omega_c / 1.8
    c = 1 / (Ts * w_d)
    pre = ct.tf([1 + c, -c], [1, 0], Ts)
    post = ct.sample_system(cont.post, Ts, "tustin")
    parallel = ct.sample_system(cont.parallel, Ts, "tustin")
    if a == 1:
        H = DiscreteHIGS(1.0, core["omega_h"], core["k_h"], T_s=Ts, modes=modes)
    else:
        H = DiscreteGeneralizedHIGS(a, core["omega_h"], core["k_h"], core["omega_r"], T_s=Ts, modes=modes)
    return SampledLoop(cont.plant, H, Ts, pre=pre, post=post, parallel=parallel)


__all__ = ["DiscreteGeneralizedHIGS", "DiscreteHIGS", "DiscreteRunner", "INTEGRATIONS", "MODES", "SAMPLE_TOL",
           "SampledLoop", "increment_response", "low_pass_response", "rate_response", "sampled_pid_loop",
           "samples_per_period"]
