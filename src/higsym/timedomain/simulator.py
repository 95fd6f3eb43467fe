"""Route 3 of docs/conventions.md: the event-driven simulator of a known input and its steady-state FFT.

The simulator starts from the input samples and the region definitions only; it never
calls the closed forms or gamma. The mode logic is :func:`higsym.timedomain.events.advance`,
the one shared with the streaming stepper; this module prepares, in ``O(N log N)``, what
that logic needs on the grid: ``e``, ``de/dt``, the integrator rate
``r = omega_h*D^{1-alpha}(e)`` and its antiderivative ``J``.

Two ways to obtain ``D^{1-alpha}(e)`` (``method``):

* ``"periodic"``: the samples are one period of a periodic input (lower terminal minus
  infinity, as in the steady state of the closed forms): the trigonometric interpolant of
  :class:`~higsym.timedomain.operators.PeriodicSignal`, every quantity by one inverse FFT.
  Exact for band-limited input; between samples, cubic Hermite interpolants with the exact
  derivatives (error ``O(h**4)`` in the event times).
* ``"causal"``: the input is at rest before ``t[0]`` (a nonzero ``e[0]`` is a step there) and
  linear between samples; ``J = omega_h*I^alpha e`` and ``r`` are exact for that interpolant
  (product integration, :func:`~higsym.timedomain.operators.causal_integral_and_rate`), so
  the simulation is that of the piecewise-linear input, second order in the step for a
  smooth one.

Cost: ``O(N log N)`` time and ``O(N)`` memory; events are located inside the interval where
they occur (no pass over the rest of the record).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .. import _params
from .._params import (
    check_choice,
    check_finite_scalar,
    check_fractional_higs,
    check_integer,
    check_samples,
    check_variant,
)
from . import _kernels
from .events import (
    INTEGRATOR,
    LOWER_GAIN,
    UPPER_GAIN,
    Interval,
    advance,
    decide_initial_mode,
    graze_tolerance,
    initial_output,
    kink_coefficient,
    step_coefficient,
)
from .operators import PeriodicSignal, causal_integral_and_rate

METHODS = ("periodic", "causal")
#: relative tolerances: e counted as zero, the sector's faces, the rates counted as equal
REL_TOL_E, REL_TOL_U, REL_TOL_R = 1e-12, 1e-11, 1e-12


@dataclass
class Simulation:
    """Result of :func:`simulate`: arrays ``t``, ``e``, ``u``, ``mode`` (1, 2, 3) and the events.

    ``events`` lists ``(time, new mode)``, the first entry at ``t[0]``. ``fallbacks`` counts
    the intervals whose end was taken by the catch-up rule (more than
    :data:`~higsym.timedomain.events.MAX_SUB_EVENTS` events in one interval).

    Examples
    --------
    >>> from higsym import HIGS
    >>> t = np.linspace(0, 2 * np.pi, 512, endpoint=False)
    >>> sim = simulate(HIGS(), t, np.sin(t))
    >>> sim.method, sim.variant, sim.events[0][0]
    ('periodic', 'paper', 0.0)
    """

    t: np.ndarray
    e: np.ndarray
    u: np.ndarray
    mode: np.ndarray
    events: list = field(default_factory=list)
    method: str = "periodic"
    variant: str = "paper"
    fallbacks: int = 0
    core_output: np.ndarray | None = field(default=None, repr=False)  # architectures: the core's output

    def plot(self, ax=None) -> np.ndarray:
        """The input ``e`` and the output ``u`` against time, the integrator-mode stretches shaded.

        ``ax``: an Axes, a sequence of one Axes, or ``None`` (a new figure). Returns the Axes
        drawn, as a 1-D numpy array (one panel).

        Examples
        --------
        >>> import matplotlib
        >>> matplotlib.use("Agg")
        >>> from higsym import HIGS
        >>> t = np.linspace(0, 2 * np.pi, 256, endpoint=False)
        >>> axes = simulate(HIGS(), t, np.sin(t)).plot()
        >>> axes.shape
        (1,)
        >>> import matplotlib.pyplot as plt
        >>> plt.close("all")
        """
        ax = _axes(ax, 1, (7, 3.2))[0]
        ax.plot(self.t, self.e, color="0.5", lw=1, label=r"$e$")
        ax.plot(self.t, self.u, color="C0", lw=1.5, label=r"$u$")
        integ = self.mode == INTEGRATOR
        ax.fill_between(self.t, 0, 1, where=integ, transform=ax.get_xaxis_transform(), color="C0", alpha=0.08,
                        label=r"integrator mode $\mathcal{F}_1$")
        ax.set_xlabel(r"$t$ (s)")
        ax.set_ylabel(r"$e$, $u$")
        ax.legend(loc="upper right", fontsize=8)
        return np.array([ax], dtype=object)


def _axes(ax, panels: int, figsize) -> list:
    """``ax`` (an Axes, a sequence of ``panels`` Axes, or ``None``: a new figure) as a list of Axes."""
    if ax is None:
        import matplotlib.pyplot as plt

        _, ax = plt.subplots(1, panels, figsize=figsize, squeeze=False)
        return list(ax.ravel())
    axes = list(np.ravel(np.asarray(ax, dtype=object))) if isinstance(ax, (list, tuple, np.ndarray)) else [ax]
    if len(axes) != panels:
        raise ValueError(f"ax must be an Axes or a sequence of {panels} Axes (one per panel); got {len(axes)}")
    return axes


def grid_data(alpha: float, omega_h: float, t: np.ndarray, e: np.ndarray, method: str, periods: int = 1) -> dict:
    """What the interval kernel needs on the grid, as arrays over the samples or the intervals.

    ``t, e, J`` on the samples; ``d0, d1, r0, r1`` (one-sided ``de/dt`` and ``r`` at each
    interval's ends) and ``J0, J1`` (the drive at the ends without the closed-form terms) on
    the intervals; for a causal ``0 < alpha < 1`` also ``kink`` (the coefficient of each
    interval's ``tau**(1+alpha)`` term) and ``step`` (that of the first interval's
    ``tau**alpha`` term), see ``causal_terms``.
    """
    h = float(t[1] - t[0])
    q = 1.0 - alpha
    if method == "periodic":
        sig = PeriodicSignal(t, e)
        eg, ed = sig.grid(0.0), sig.grid(1.0)
        r = omega_h * sig.grid(q)
        J = omega_h * sig.grid_integral_of_derivative(q)
        if periods > 1:
            n = t.size
            drift = omega_h * sig.mean * sig.period if q == 0 else 0.0
            t = t[0] + h * np.arange(n * periods)
            eg, ed, r = (np.tile(x, periods) for x in (eg, ed, r))
            J = np.tile(J, periods) + np.repeat(np.arange(periods) * drift, n)
        return dict(t=t, e=eg, J=J, J0=J[:-1], J1=J[1:], d0=ed[:-1], d1=ed[1:], r0=r[:-1], r1=r[1:])
    slope = np.diff(e) / h
    if alpha == 0:  # du/dt = omega_h*de/dt: J = omega_h*e, the rate one-sided on each interval
        J = omega_h * e
        return dict(t=t, e=e, J=J, J0=J[:-1], J1=J[1:], d0=slope, d1=slope, r0=omega_h * slope, r1=omega_h * slope)
    Jm, rm = causal_integral_and_rate(e, h, alpha)
    J, r = omega_h * Jm, omega_h * rm
    out = dict(t=t, e=e, J=J, J0=J[:-1], J1=J[1:].copy(), d0=slope, d1=slope, r0=r[:-1].copy(), r1=r[1:].copy())
    if alpha < 1:
        kink = kink_coefficient(alpha, omega_h, np.diff(slope, prepend=0.0))
        out["J1"] -= kink * h ** (1 + alpha)
        out["r1"] -= kink * (1 + alpha) * h**alpha
        step = step_coefficient(alpha, omega_h, float(e[0]))
        out["J1"][0] -= step * h**alpha
        out["r1"][0] -= step * alpha * h ** (alpha - 1)
        if step:
            out["r0"][0] = 0.0  # the step's unbounded rate at t0 is the term's
        out.update(kink=kink, step=step, power=1 + alpha)
    return out


def element_name(alpha: float, omega_h: float, k_h: float) -> str:
    """How an error names the element: ``FractionalHIGS(alpha=..., omega_h=..., k_h=...)``.

    Examples
    --------
    >>> element_name(0.5, 1.0, 2.0)
    'FractionalHIGS(alpha=0.5, omega_h=1.0, k_h=2.0)'
    """
    return f"FractionalHIGS(alpha={alpha!r}, omega_h={omega_h!r}, k_h={k_h!r})"


def non_finite_error(element: str, what: str, t: float, e: float) -> FloatingPointError:
    """The ``FloatingPointError`` of a kernel that produced a non-finite value (never a silent NaN).

    Examples
    --------
    >>> str(non_finite_error("FractionalHIGS(alpha=0.5, omega_h=1, k_h=1)", "output", 0.25, 1e308))
    'FractionalHIGS(alpha=0.5, omega_h=1, k_h=1): non-finite output at t = 0.25 (input e = 1e+308)'
    """
    return FloatingPointError(f"{element}: non-finite {what} at t = {t!r} (input e = {e!r})")


def _check_grid(data: dict, element: str) -> None:
    """Every grid quantity finite (a rate unbounded at ``t[0]`` excepted), else ``FloatingPointError``."""
    t, e = data["t"], data["e"]
    for key, offset in (("J", 0), ("d0", 0), ("d1", 1), ("r1", 1), ("r0", 1)):
        x = np.asarray(data[key])
        x = x[1:] if key == "r0" else x
        bad = ~np.isfinite(x)
        if bad.any():
            j = int(np.argmax(bad)) + offset + (1 if key == "r0" else 0)
            what = "drive J = omega_h*I^alpha(e)" if key == "J" else "rate (de/dt or omega_h*D^(1-alpha)(e))"
            raise non_finite_error(element, what, float(t[j]), float(e[j]))


def _raise_status(status: int, element: str, t: float, e: float) -> None:
    if status == _kernels.NON_FINITE:
        raise non_finite_error(element, "output", t, e)
    if status == _kernels.SIGN_ERROR:  # what scipy.optimize.brentq raises
        raise ValueError("f(a) and f(b) must have different signs")
    raise RuntimeError(f"{element}: an event's root search failed to converge after 100 iterations at t = {t!r}")


def simulate_intervals(data: dict, alpha: float, omega_h: float, k_h: float, variant: str, u0, linear: bool = False,
         compiled: bool | None = None, element: str | None = None):
    """The event loop over the intervals of :func:`grid_data`; returns ``(u, mode, events, fallbacks)``.

    ``linear``: the input is linear between samples (``method="causal"``), so departures from
    a face within its interpolation error are slides (``graze_tolerance``). ``compiled``: the
    loop compiled by numba (:func:`higsym.timedomain._kernels.run_intervals`; ``None``, the
    default, when numba is installed) or the Python loop over
    :func:`~higsym.timedomain.events.advance`; the two give the same trajectory. A non-finite
    grid quantity or output raises ``FloatingPointError`` naming ``element``, the time and the input.
    """
    paper = check_variant(variant)
    compiled = _kernels.use_compiled(compiled)
    element = element or element_name(alpha, omega_h, k_h)
    t, e, J = data["t"], data["e"], data["J"]
    _check_grid(data, element)
    d0, r0 = data["d0"], data["r0"]
    scale_e = max(float(np.max(np.abs(e))), 1e-300)
    finite_r = np.abs(r0[np.isfinite(r0)])
    scale_r = max(float(finite_r.max()) if finite_r.size else 0.0, k_h * float(np.max(np.abs(d0))), 1e-300)
    tol_e, tol_u, tol_r = REL_TOL_E * scale_e, REL_TOL_U * k_h * scale_e, REL_TOL_R * scale_r
    e0 = float(e[0])
    u = initial_output(alpha, omega_h, k_h, e0, u0, tol_u)
    n = t.size
    h = float(t[1] - t[0])
    kink = data.get("kink")
    power = data.get("power", 0.0)
    first_terms = () if kink is None else ((float(kink[0]), power, 0.0), (data["step"], alpha, 0.0))
    first_terms = tuple(term for term in first_terms if term[0])
    iv0 = Interval(h, e0, float(e[1]), float(d0[0]), float(data["d1"][0]), float(data["J0"][0]),
                   float(data["J1"][0]), float(r0[0]), float(data["r1"][0]), 0.0, first_terms)
    # a rate unbounded at t0 (a step into alpha < 1) is the first interval's step term, read near t0
    mode = decide_initial_mode(e0, iv0.d0, u, iv0.r0, k_h, paper, tol_e, tol_u, tol_r)
    u_out = np.empty(n)
    m_out = np.empty(n, dtype=np.int8)
    u_out[0], m_out[0] = u, mode
    gz = np.zeros(n - 1)
    if linear:
        gz[1:] = graze_tolerance(k_h, e[:-2], e[1:-1], e[2:], J[:-2], J[1:-1], J[2:])
    if compiled:
        arrays = [np.ascontiguousarray(data[k], dtype=float) for k in ("t", "e", "d0", "d1", "J0", "J1", "r0", "r1")]
        kinks = np.zeros(0) if kink is None else np.ascontiguousarray(kink, dtype=float)
        ev_t, ev_m, fallbacks, status, j = _kernels.run_intervals(
            *arrays, gz, kinks, float(power), np.array(first_terms, dtype=float).reshape(-1, 3), float(k_h),
            paper, tol_e, tol_u, tol_r, float(u), int(mode), u_out, m_out)
        if status:
            _raise_status(status, element, float(t[j]), float(e[j]))
        return u_out, m_out, list(zip(ev_t.tolist(), ev_m.tolist())), int(fallbacks)
    events = [(float(t[0]), mode)]
    lists = [np.asarray(data[k]).tolist() for k in ("t", "e", "d0", "d1", "J0", "J1", "r0", "r1")]
    tl, el, d0l, d1l, J0l, J1l, r0l, r1l = lists
    kl = kink.tolist() if kink is not None else None
    gzl = gz.tolist()
    fallbacks = 0
    isfinite = math.isfinite
    for j in range(n - 1):
        if j == 0:
            iv = iv0
        else:
            terms = ((kl[j], power, 0.0),) if kl is not None and kl[j] else ()
            iv = Interval(h, el[j], el[j + 1], d0l[j], d1l[j], J0l[j], J1l[j], r0l[j], r1l[j], gzl[j], terms)
        mode, u, fb = advance(mode, u, iv, k_h, paper, tol_e, tol_u, tol_r, tl[j], events)
        if not isfinite(u):
            raise non_finite_error(element, "output", tl[j + 1], el[j + 1])
        u_out[j + 1] = u
        m_out[j + 1] = mode
        fallbacks += fb
    return u_out, m_out, events, fallbacks


def simulate(element, t, e, method: str = "periodic", variant: str = "paper", u0: float | None = None,
             periods: int = 1, compiled: bool | None = None) -> Simulation:
    """Simulate the fractional-order HIGS ``element`` for the input ``e`` on the grid ``t``.

    Parameters
    ----------
    element : FractionalHIGS
    t : array_like
        Uniform, strictly increasing time grid of at least 4 samples. With
        ``method="periodic"`` it covers one period (the period is ``len(t)*dt``).
    e : array_like or callable
        Finite input samples on ``t``, or a callable ``e(t)``.
    method : {"periodic", "causal"}
        How ``D^{1-alpha}(e)`` is obtained (module docstring).
    variant : {"paper", "projection"}
        The regions as printed, or the projection-based integrator
        (:mod:`higsym.timedomain.events`).
    u0 : float, optional
        Output at ``t[0]``, in the sector between 0 and ``k_h*e(t[0])``; default 0 (at rest).
        For ``alpha = 0`` the integrator mode is the gain ``omega_h*e``, so the output at
        ``t[0]`` is ``omega_h*e(t[0])`` projected onto the sector (``u0`` omitted or equal).
    periods : int
        With ``method="periodic"``: simulate this many periods.
    compiled : bool, optional
        Run the interval loop compiled by numba (:mod:`higsym.timedomain._kernels`) or in
        Python; default: compiled when numba is installed (``_kernels.ENABLED``). Both give the
        same trajectory (the tests hold them to 1e-12, with the same events and modes).

    Returns
    -------
    Simulation

    Notes
    -----
    Any finite, uniformly sampled input runs: mode ends and zero crossings of ``e`` are located
    inside their interval, a departure from a face below the tolerance (for ``"causal"``, below
    the input's interpolation error) is a slide along it, not a toggle, an interval with more
    than :data:`~higsym.timedomain.events.MAX_SUB_EVENTS` events ends by the catch-up rule
    (counted in ``fallbacks``), and the output is clipped to the sector at every sample; see
    :mod:`higsym.timedomain.events` for each case.

    Raises
    ------
    TypeError
        If ``element`` is not a :class:`~higsym.FractionalHIGS`.
    ValueError
        For non-finite samples, a non-uniform or non-increasing ``t``, mismatched lengths,
        fewer than 4 samples, an unknown ``method`` or ``variant``, ``u0`` outside the sector.
    FloatingPointError
        If the simulation produces a non-finite value (an input so large that ``J`` or the
        output overflows), naming the element, the time and the input there.

    Examples
    --------
    >>> import numpy as np
    >>> from higsym import HIGS
    >>> t = np.linspace(0, 2 * np.pi, 512, endpoint=False)
    >>> sim = simulate(HIGS(), t, np.sin(t), periods=2)
    >>> bool(np.all(sim.u * sim.e >= 0)), sorted(set(sim.mode.tolist()))
    (True, [1, 2])
    """
    alpha, omega_h, k_h = check_fractional_higs(element)
    check_choice("method", method, METHODS)
    check_variant(variant)
    t = np.asarray(t, dtype=float)
    if callable(e):
        e = np.asarray(e(t), dtype=float)
    t, e, h = check_samples(t, e)
    check_integer("periods", periods, 1)
    if method == "causal" and periods != 1:
        raise ValueError(f"periods applies to method='periodic' only; got periods={periods} with method='causal'")
    if u0 is not None:
        u0 = check_finite_scalar("u0", u0)
    with np.errstate(over="ignore", invalid="ignore"):  # an overflow is reported by simulate_intervals, naming where
        data = grid_data(alpha, omega_h, t, e, method, periods)
    u, mode, events, fallbacks = simulate_intervals(data, alpha, omega_h, k_h, variant, u0, linear=method == "causal",
                                      compiled=compiled, element=repr(element))
    return Simulation(t=data["t"], e=data["e"], u=u, mode=mode, events=events, method=method, variant=variant,
                      fallbacks=fallbacks)


@dataclass
class SimulatedHarmonics:
    """``N_n`` for ``n = 1..n_max`` (index ``n - 1``) from the simulator, and its checks.

    Examples
    --------
    >>> from higsym import HIGS
    >>> r = simulated_harmonics(HIGS(), 1.0, 3, samples=2**12)
    >>> r.n.tolist(), bool(r.steady_state_change < 1e-12), bool(abs(r.N[1]) < 1e-12)   # even n vanish
    ([1, 2, 3], True, True)
    """

    n: np.ndarray
    N: np.ndarray
    steady_state_change: float  # max |u(last period) - u(previous period)| / max |u|
    simulation: Simulation

    def plot(self, ax=None) -> np.ndarray:
        """``|N_n|`` against ``n`` (a bar per harmonic; the even ones vanish for a sine).

        ``ax``: an Axes, a sequence of one Axes, or ``None`` (a new figure). Returns the Axes
        drawn, as a 1-D numpy array (one panel).

        Examples
        --------
        >>> import matplotlib
        >>> matplotlib.use("Agg")
        >>> from higsym import HIGS
        >>> axes = simulated_harmonics(HIGS(), 1.0, 5, samples=2**10).plot()
        >>> axes.shape
        (1,)
        >>> import matplotlib.pyplot as plt
        >>> plt.close("all")
        """
        ax = _axes(ax, 1, (6, 3.4))[0]
        ax.bar(self.n, np.abs(self.N), 0.6)
        ax.set_xlabel(r"harmonic $n$")
        ax.set_ylabel(r"$|N_n|$ (simulated)")
        ax.set_yscale("log")
        return np.array([ax], dtype=object)


def simulated_harmonics(element, omega: float, n_max: int, e_hat: float = 1.0, samples: int = 2**18,
                        periods: int = 2, variant: str = "paper") -> SimulatedHarmonics:
    """HOSIDF ``N_n = (b_n + 1j*a_n)/e_hat`` from the simulator's periodic steady state (route 3).

    The input ``e_hat*sin(omega*t)`` is simulated from ``u = 0`` at ``t = 0`` for
    ``periods`` periods with the periodic (lower terminal minus infinity) fractional
    derivative; the steady state is checked by comparing the last two periods, and the FFT
    of the last period gives ``a_n, b_n`` in the convention of docs/conventions.md.

    Examples
    --------
    >>> from higsym import HIGS
    >>> r = simulated_harmonics(HIGS(), 1.0, 3, samples=2**14)
    >>> bool(abs(r.N[0] - HIGS().describing_function(1.0)) < 1e-6)
    True
    """
    check_fractional_higs(element)
    w = _params.check_positive_scalar("omega", omega)
    eh = _params.check_positive_scalar("e_hat", e_hat)
    samples = _params.check_integer("samples", samples, 8)
    _params.check_integer("n_max", n_max, 1, samples // 2, high_open=True)
    _params.check_integer("periods", periods, 2)  # the steady-state check compares two
    T = 2 * np.pi / w
    t = np.arange(samples) * (T / samples)
    sim = simulate(element, t, eh * np.sin(w * t), method="periodic", variant=variant, periods=periods)
    last = sim.u[-samples:]
    prev = sim.u[-2 * samples:-samples]
    change = float(np.max(np.abs(last - prev)) / max(np.max(np.abs(last)), 1e-300))
    X = np.fft.rfft(last)
    n = np.arange(1, n_max + 1)
    N = 2j * X[n] / (samples * eh)
    return SimulatedHarmonics(n=n, N=N, steady_state_change=change, simulation=sim)


__all__ = ["METHODS", "Simulation", "SimulatedHarmonics", "simulate",
           "simulated_harmonics", "INTEGRATOR", "UPPER_GAIN", "LOWER_GAIN"]
