"""A feedback loop with the user's own plant and controller around a (fractional, generalized) HIGS.

:class:`Loop` ``(plant, element, pre=None, post=None, parallel=None)`` is the loop::

    r --(+)-- e --> pre --v--> element --w--> post --(+)--u--(+)--> plant --y--+--> y
         ^(-)               \\----------> parallel --/       ^ d               |
         +------------------------------------(+)-- n <-----------------------+

``e = r - (y + n)``, ``v = pre(e)``, ``u = post(w) + parallel(v)``, ``y = plant(u + d)``: ``r``
the reference, ``d`` an input disturbance, ``n`` measurement noise. The paper's arrangement of
eqs. ``divid`` and ``I`` (lead, HIGS, lag) is ``pre`` = the PD, ``post`` = the lag times
``omega_i*(1 + omega_r/s)``, ``parallel`` = the lag (:func:`pid_loop`).

Linear parts are python-control objects (``TransferFunction``, ``StateSpace``; continuous time,
SISO) or numbers. The element is a :class:`~higsym.FractionalHIGS`,
:class:`~higsym.GeneralizedHIGS`, :class:`~higsym.ParallelHIGS` (stepped by
:mod:`higsym.timedomain`, either variant, full or compressed fractional memory) or a linear
part (then the loop is linear, the check against python-control).

Improper parts. ``pre`` may be improper by one degree (an ideal PD, ``k_d*s`` plus a proper
rest), taken exactly: ``v`` contains ``k_d*de/dt`` with ``de/dt = dr/dt - dy/dt - dn/dt``, where
``dy/dt`` is a state function (the plant must have relative degree 2 or more) and ``dr/dt``,
``dn/dt`` are the slopes of the samples; a jump of ``r - n`` at ``t[0]`` (a step from rest) is the
impulse ``k_d*(r[0] - n[0])*delta`` in ``v``, taken in closed form in the element (its
``impulse``) and in the linear parts (a jump of their states). Anything else improper is
refused with a message that asks for a pole.

Time stepping (uniform step ``h``): the linear parts are one state-space system with the
element's output ``w`` as an input, discretized exactly for ``r, d, n`` linear between samples
and ``w`` linearly extrapolated from its last two samples (``hold="linear"``, the default,
second order away from mode switches) or held over each step (``hold="zoh"``, first order). The element must
not see its own output without delay (no feedthrough from ``w`` to ``v``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from . import _params

HOLDS = ("zoh", "linear")


# --- the linear parts ----------------------------------------------------------------------------

def _control():
    import control

    return control


def _as_ss(part, name: str, allow_improper: bool = False):
    """``(A, B, C, D, k_d)`` of a SISO continuous-time part; ``k_d`` the coefficient of ``s`` if improper."""
    ct = _control()
    if part is None:
        raise TypeError(f"{name} must be given")  # pragma: no cover - callers substitute defaults
    if isinstance(part, (int, float, np.integer, np.floating)) and not isinstance(part, bool):
        if not math.isfinite(float(part)):
            raise ValueError(f"{name} must be finite; got {part}")
        return np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)), np.array([[float(part)]]), 0.0
    if not isinstance(part, (ct.TransferFunction, ct.StateSpace)):
        raise TypeError(f"{name} must be a control.TransferFunction, control.StateSpace or a number; "
                        f"got {type(part).__name__}")
    if part.ninputs != 1 or part.noutputs != 1:
        raise ValueError(f"{name} must be SISO; got {part.ninputs} inputs and {part.noutputs} outputs")
    if part.dt not in (0, None):
        raise ValueError(f"{name} must be a continuous-time system (dt = 0); got dt = {part.dt}")
    k_d = 0.0
    if isinstance(part, ct.TransferFunction):
        num = np.atleast_1d(np.squeeze(np.asarray(part.num[0][0], dtype=float)))
        den = np.atleast_1d(np.squeeze(np.asarray(part.den[0][0], dtype=float)))
        num = np.trim_zeros(num, "f") if np.any(num) else np.zeros(1)
        excess = num.size - den.size
        if excess > 0:
            if not allow_improper or excess > 1:
                raise ValueError(f"{name} is improper (numerator degree exceeds the denominator's by {excess}); "
                                 "give it a pole, e.g. multiply by 1/(1 + s/omega_f)"
                                 + ("" if allow_improper else f" ({name} must be proper)"))
            q, rem = np.polydiv(num, den)  # pre = q[0]*s + q[1] + rem/den
            k_d = float(q[0])
            part = ct.tf(np.polyadd(rem, q[1] * den) if rem.size else [q[1]], den)
        part = ct.ss(part)
    A, B, C, D = (np.atleast_2d(np.asarray(m, dtype=float)) for m in (part.A, part.B, part.C, part.D))
    if A.size == 0:
        A, B, C = np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0))
    return A, B, C, D, k_d


def _describe(part) -> str:
    """A one-line description of a linear part: ``tf([num], [den])``, ``ss(n states)`` or the number."""
    ct = _control()
    if isinstance(part, ct.TransferFunction) and part.ninputs == part.noutputs == 1:
        def poly(c):
            return "[" + ", ".join(f"{float(x):.6g}" for x in np.atleast_1d(np.squeeze(c))) + "]"

        return f"tf({poly(part.num[0][0])}, {poly(part.den[0][0])})"
    if isinstance(part, ct.StateSpace):
        return f"ss({part.nstates} states)"
    return repr(part)


def _evaluate(part, s: np.ndarray) -> np.ndarray:
    """The frequency response of a part (a number, a TransferFunction or a StateSpace) at ``s``."""
    if part is None:
        return np.zeros_like(s)
    if isinstance(part, (int, float, np.integer, np.floating)):
        return np.full_like(s, float(part))
    return np.asarray(part(s), dtype=complex).reshape(s.shape)


# --- the element ---------------------------------------------------------------------------------

def _element_kind(element) -> str:
    from .architectures import GeneralizedHIGS, ParallelHIGS
    from .model import FractionalHIGS

    ct = _control()
    if isinstance(element, FractionalHIGS):
        return "fractional"
    if isinstance(element, GeneralizedHIGS):
        return "generalized"
    if isinstance(element, ParallelHIGS):
        return "parallel"
    if isinstance(element, (ct.TransferFunction, ct.StateSpace)) or (
            isinstance(element, (int, float, np.integer, np.floating)) and not isinstance(element, bool)):
        return "linear"
    raise TypeError(f"element must be a FractionalHIGS, GeneralizedHIGS, ParallelHIGS or a linear part "
                    f"(control.TransferFunction/StateSpace or a number); got {type(element).__name__}")


class _ElementRunner:
    """The nonlinear element stepped sample by sample (linear elements live in the linear system).

    ``impulse`` is the weight of an impulse in ``v`` at ``t0``; :attr:`passed` is the weight of
    the impulse the element passes on to ``w`` (its linear part at ``alpha = 0``), which the
    loop turns into a jump of the states behind the element.
    """

    def __init__(self, element, kind: str, h: float, steps: int, variant: str, memory: str, impulse: float,
                 state: dict | None = None):
        from .timedomain.filters import StreamingLowPass
        from .timedomain.stepper import Stepper

        self.kind, self.h = kind, h
        self.passed = 0.0
        core = element if kind == "fractional" else element.core
        self.weight = float(element.beta) if kind == "parallel" else 1.0
        alpha, omega_h, k_h = core.float_params
        state = state or {}
        self.core = Stepper(core, h, steps, variant=variant, memory=memory, impulse=impulse if alpha > 0 else 0.0,
                            u0=state.get("u"))
        core_passes = impulse * min(omega_h, k_h) if alpha == 0 else 0.0
        # architecture a filters the core's output, b its own input beside beta*core: a low-pass of order 1 - alpha
        # or 1 (order 1 whenever an impulse reaches it); its response to that impulse is taken in closed form
        self.filter, self.filter_impulse, self.omega_r = None, 0.0, 0.0
        if kind == "fractional":
            self.passed = core_passes
        else:
            self.omega_r = float(element.omega_r)
            order = 1 - float(element.alpha) if kind == "generalized" else 1.0
            self.filter = StreamingLowPass(order, self.omega_r, h, steps, memory=memory, y0=state.get("filter", 0.0))
            self.filter_impulse = core_passes if kind == "generalized" else (1 - self.weight) * impulse

    def state(self) -> dict:
        """The element's state after the last sample: the core's output and the filter's."""
        return {"u": self.core.u, "filter": self.filter.y if self.filter is not None else 0.0}

    @property
    def mode(self) -> int:
        return self.core.mode

    def step(self, j: int, v: float) -> float:
        w = self.weight * self.core.step(v)
        if self.kind == "generalized":
            w = self.filter.push(w)
        elif self.kind == "parallel":
            w += (1 - self.weight) * self.filter.push(v)
        if self.filter_impulse:  # (1 + s/omega_r)**-1 of the impulse c: c*omega_r*exp(-omega_r*t)
            w += self.filter_impulse * self.omega_r * math.exp(-self.omega_r * j * self.h)
        return w


# --- the loop ------------------------------------------------------------------------------------

@dataclass
class LoopResponse:
    """A simulated loop: signals on ``t``, the element's mode trace, and metrics (:meth:`metrics`).

    Examples
    --------
    >>> import control as ct
    >>> from higsym import HIGS
    >>> s = ct.tf("s")
    >>> r = Loop(1 / (s * (s + 1)), HIGS(1, 2), pre=2.0).step(t_end=20.0)
    >>> round(r.overshoot(), 1), sorted(r.metrics())[:3]
    (58.4, ['max_error', 'overshoot_pct', 'peak_control'])
    """

    t: np.ndarray
    r: np.ndarray
    y: np.ndarray
    u: np.ndarray  # the plant input from the controller (without d)
    e: np.ndarray
    v: np.ndarray  # the element's input
    w: np.ndarray  # the element's output
    mode: np.ndarray = field(repr=False)
    step: float = 0.0
    convergence: dict | None = None
    final_state: tuple | None = field(default=None, repr=False)  # (x, element state) at t[-1]

    def overshoot(self, final: float | None = None) -> float:
        """Percent above the final value (default: the reference's last value; NaN if it is 0)."""
        f = float(self.r[-1]) if final is None else final
        return max(0.0, (float(np.max(self.y)) - f) / abs(f) * 100) if f else math.nan

    def rise_time(self, final: float | None = None) -> float:
        """From 10 % to 90 % of the final value, interpolated between samples."""
        return rise_time(self.t, self.y, float(self.r[-1]) if final is None else final)

    def settling_time(self, band: float = 0.02, final: float | None = None) -> float:
        """Last time ``|y - final| > band*|final|``; ``inf`` if not settled by the end."""
        return settling_time(self.t, self.y, float(self.r[-1]) if final is None else final, band)

    def metrics(self, window: tuple[float, float] | None = None) -> dict:
        """Overshoot [%], rise and settling time [s], peak and RMS control, RMS and max error in ``window``."""
        sel = slice(None) if window is None else (self.t >= window[0]) & (self.t <= window[1])
        err = self.e[sel]
        te = self.t[sel]
        rms = lambda x, tt: float(np.sqrt(np.trapezoid(x**2, tt) / (tt[-1] - tt[0])))  # noqa: E731
        return {"overshoot_pct": self.overshoot(), "rise_time_s": self.rise_time(),
                "settling_time_s": self.settling_time(), "peak_control": float(np.max(np.abs(self.u))),
                "rms_control": rms(self.u, self.t), "rms_error": rms(err, te), "max_error": float(np.max(np.abs(err)))}

    def plot(self, axes=None):
        """Output and reference, control effort, and the element's mode against time."""
        import matplotlib.pyplot as plt

        if axes is None:
            _, axes = plt.subplots(3, 1, figsize=(7, 6), sharex=True, gridspec_kw={"height_ratios": [3, 2, 1]})
        a0, a1, a2 = axes
        a0.plot(self.t, self.r, color="0.5", lw=1, label=r"$r$")
        a0.plot(self.t, self.y, color="C0", label=r"$y$")
        a0.set_ylabel(r"$y$, $r$")
        a0.legend(fontsize=8)
        a1.plot(self.t, self.u, color="C1")
        a1.set_ylabel(r"$u$")
        a2.step(self.t, self.mode, where="post", color="C2")
        a2.set_yticks([1, 2, 3], [r"$\mathcal{F}_1$", r"$\mathcal{F}_2$", r"$\mathcal{F}_3$"])
        a2.set_ylabel("mode")
        a2.set_xlabel(r"$t$ (s)")
        return axes


def relative_change(a: float, b: float) -> float:
    """``|a - b|/|b|``: 0 where both are equal (both inf or both NaN too), inf where ``b`` is 0 or not finite.

    Examples
    --------
    >>> relative_change(1.01, 1.0) < 0.0101, relative_change(float("inf"), float("inf")), relative_change(1.0, 0.0)
    (True, 0.0, inf)
    """
    if a == b or (math.isnan(a) and math.isnan(b)):
        return 0.0
    return abs(a - b) / abs(b) if b and math.isfinite(b) else math.inf


def halve_until_converged(run, h: float, metrics, tol: float, refinements: int):
    """Run at ``h`` and ``h/2``, halving again (at most ``refinements`` times) until every entry of
    ``metrics(result)`` changes by at most ``tol``; returns ``(finer result, its step, changes, converged)``.

    Examples
    --------
    >>> run = lambda h: 1.0 + h        # a result whose error is first order in the step
    >>> result, h, changes, converged = halve_until_converged(run, 0.1, lambda r: {"value": r}, 1e-2, 4)
    >>> h, converged                   # 0.1 -> 0.00625: the last halving changed it by 0.6 %
    (0.00625, True)
    """
    coarse = run(h)
    for k in range(refinements + 1):
        fine = run(h / 2)
        m1, m2 = metrics(coarse), metrics(fine)
        change = {key: relative_change(m1[key], m2[key]) for key in m1}
        converged = all(c <= tol for c in change.values())
        if converged or k == refinements:
            break
        coarse, h = fine, h / 2
    return fine, h / 2, change, converged


def _crossing(t, y, level):
    i = int(np.argmax(y >= level))
    if y[i] < level:
        return math.inf
    if i == 0:
        return float(t[0])
    return float(t[i - 1] + (t[i] - t[i - 1]) * (level - y[i - 1]) / (y[i] - y[i - 1]))


def rise_time(t: np.ndarray, y: np.ndarray, final: float) -> float:
    """From 10 % to 90 % of ``final``, interpolated between samples (NaN for ``final = 0``).

    Examples
    --------
    >>> t = np.linspace(0, 1, 101)
    >>> round(rise_time(t, t, 1.0), 12)   # a ramp: from 0.1 to 0.9
    0.8
    """
    if not final:
        return math.nan
    return _crossing(t, y / final, 0.9) - _crossing(t, y / final, 0.1)


def settling_time(t: np.ndarray, y: np.ndarray, final: float, band: float = 0.02) -> float:
    """Last time ``|y - final| > band*|final|``, interpolated; ``inf`` if not settled by the end.

    Examples
    --------
    >>> t = np.linspace(0, 1, 1001)
    >>> round(settling_time(t, 1 - np.exp(-10 * t), 1.0), 3)   # exp(-10 t) = 0.02 at t = ln(50)/10
    0.391
    """
    if not final:
        return math.nan
    out = np.abs(y - final) > band * abs(final)
    if out[-1]:
        return math.inf
    if not out.any():
        return 0.0
    i = int(np.flatnonzero(out)[-1])
    y0, y1 = y[i] - final, y[i + 1] - final
    level = band * abs(final) * (1 if y0 > 0 else -1)
    return float(t[i] + (t[i + 1] - t[i]) * (y0 - level) / (y0 - y1))


def _discretize(A: np.ndarray, B: np.ndarray, h: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(Phi, Gamma, Lambda)``: ``x+ = Phi x + Gamma u_j + Lambda s_j`` for ``u = u_j + (t - t_j)*s_j``."""
    from scipy.linalg import expm

    n, m = A.shape[0], B.shape[1]
    M = np.zeros((n + 2 * m, n + 2 * m))
    M[:n, :n], M[:n, n:n + m], M[n:n + m, n + m:] = A * h, B * h, np.eye(m)
    E = expm(M)
    return E[:n, :n], E[:n, n:n + m], E[:n, n + m:] * h


class Loop:
    """The feedback loop of the module docstring.

    Parameters
    ----------
    plant : control.TransferFunction or control.StateSpace or number
    element : FractionalHIGS, GeneralizedHIGS, ParallelHIGS or a linear part
    pre, post, parallel : linear parts, optional
        Defaults: ``pre = 1``, ``post = 1``, ``parallel = 0``.

    Examples
    --------
    >>> import control as ct
    >>> from higsym import HIGS
    >>> s = ct.tf("s")
    >>> loop = Loop(plant=1 / (s * (s + 1)), element=HIGS(omega_h=1, k_h=2), pre=2.0)
    >>> res = loop.step(t_end=20.0)
    >>> bool(abs(res.y[-1] - 1) < 0.05)
    True
    """

    # inputs of the linear system: r, d, n, dr/dt, dn/dt, w; algebraic outputs: e, v, u, y, w
    IN = {"r": 0, "d": 1, "n": 2, "rdot": 3, "ndot": 4, "w": 5}
    OUT = {"e": 0, "v": 1, "u": 2, "y": 3, "w": 4}

    def __init__(self, plant, element, pre=None, post=None, parallel=None):
        self.plant, self.element = plant, element
        self.pre = 1.0 if pre is None else pre
        self.post = 1.0 if post is None else post
        self.parallel = 0.0 if parallel is None else parallel
        self.kind = _element_kind(element)
        self._build()

    def __repr__(self) -> str:
        parts = ", ".join(f"{name}={_describe(getattr(self, name))}" for name in ("plant", "pre", "post", "parallel"))
        return f"Loop({parts}, element={self.element!r})"

    def _build(self) -> None:
        parts = {"pre": _as_ss(self.pre, "pre", allow_improper=True), "post": _as_ss(self.post, "post"),
                 "parallel": _as_ss(self.parallel, "parallel"), "plant": _as_ss(self.plant, "plant")}
        if self.kind == "linear":
            parts["element"] = _as_ss(self.element, "element")
        self.k_d = parts["pre"][4]
        A4, B4, C4, D4, _ = parts["plant"]
        if self.k_d and (D4[0, 0] != 0 or (A4.size and float((C4 @ B4)[0, 0]) != 0)):
            raise ValueError("pre is improper (an ideal PD) and the plant's relative degree is below 2, so dy/dt "
                             "depends on the plant input; give pre a pole, e.g. (1 + s/omega_d)/(1 + s/omega_f)")
        names = list(parts)
        sizes = [parts[k][0].shape[0] for k in names]
        offs = np.concatenate([[0], np.cumsum(sizes)])
        nx = int(offs[-1])
        sl = {k: slice(int(offs[i]), int(offs[i + 1])) for i, k in enumerate(names)}
        nz, ni = 5, 6
        M = np.eye(nz)
        Nx = np.zeros((nz, nx))
        Ni = np.zeros((nz, ni))
        Ax = np.zeros((nx, nx))
        Bz = np.zeros((nx, nz))
        Bi = np.zeros((nx, ni))
        e, v, u, y, w = (self.OUT[k] for k in ("e", "v", "u", "y", "w"))
        r, d, n, rdot, ndot, wi = (self.IN[k] for k in ("r", "d", "n", "rdot", "ndot", "w"))
        # e + y = r - n
        M[e, y] = 1.0
        Ni[e, r], Ni[e, n] = 1.0, -1.0
        # v = C1 x1 + D1 e + k_d (rdot - ndot - C4 A4 x4)
        A1, B1, C1, D1, _ = parts["pre"]
        M[v, e] = -D1[0, 0]
        Nx[v, sl["pre"]] = C1
        if self.k_d:
            Nx[v, sl["plant"]] -= self.k_d * (C4 @ A4)[0]
            Ni[v, rdot], Ni[v, ndot] = self.k_d, -self.k_d
        Ax[sl["pre"], sl["pre"]], Bz[sl["pre"], e] = A1, B1[:, 0]
        # u = C2 x2 + D2 w + C3 x3 + D3 v
        A2, B2, C2, D2, _ = parts["post"]
        A3, B3, C3, D3, _ = parts["parallel"]
        M[u, w], M[u, v] = -D2[0, 0], -D3[0, 0]
        Nx[u, sl["post"]], Nx[u, sl["parallel"]] = C2, C3
        Ax[sl["post"], sl["post"]], Bz[sl["post"], w] = A2, B2[:, 0]
        Ax[sl["parallel"], sl["parallel"]], Bz[sl["parallel"], v] = A3, B3[:, 0]
        # y = C4 x4 + D4 (u + d)
        M[y, u] = -D4[0, 0]
        Nx[y, sl["plant"]] = C4
        Ni[y, d] = D4[0, 0]
        Ax[sl["plant"], sl["plant"]], Bz[sl["plant"], u] = A4, B4[:, 0]
        Bi[sl["plant"], d] = B4[:, 0]
        # w: the element's output, an input (nonlinear element) or the linear element's output
        if self.kind == "linear":
            A5, B5, C5, D5, _ = parts["element"]
            M[w, v] = -D5[0, 0]
            Nx[w, sl["element"]] = C5
            Ax[sl["element"], sl["element"]], Bz[sl["element"], v] = A5, B5[:, 0]
        else:
            Ni[w, wi] = 1.0
        if abs(np.linalg.det(M)) < 1e-12:
            raise ValueError("the loop's linear parts form an ill-posed algebraic loop (1 + D_pre*D_parallel*D_plant "
                             "= 0); give one of them a pole")
        Minv = np.linalg.inv(M)
        self.Cz, self.Dz = Minv @ Nx, Minv @ Ni
        self.A = Ax + Bz @ self.Cz
        self.B = Bi + Bz @ self.Dz
        if self.kind != "linear" and abs(self.Dz[v, wi]) > 0:
            raise ValueError("the element sees its own output without delay (pre, plant and post all have direct "
                             "feedthrough); give one of them a pole")
        self.nx = nx

    # -- frequency domain -----------------------------------------------------------------------

    def loop_gain_df(self, omega: Any):
        """``L_DF(j*omega)``: the loop gain with the element replaced by its describing function.

        Returned as a ``control.FrequencyResponseData``; ``1/(1 + L_DF)`` is :meth:`sensitivity_df`.
        """
        ct = _control()
        w = np.asarray(_params.check_positive("omega", omega), dtype=float).ravel()
        s = 1j * w
        N1 = _evaluate(self.element, s) if self.kind == "linear" else np.asarray(
            self.element.describing_function(w), dtype=complex)
        L = _evaluate(self.plant, s) * (_evaluate(self.post, s) * N1 + _evaluate(self.parallel, s)) * _evaluate(
            self.pre, s)
        return ct.frd(L, w, name="L_DF")

    def sensitivity_df(self, omega: Any):
        """The pseudo-sensitivity ``1/(1 + L_DF(j*omega))`` as a ``control.FrequencyResponseData``."""
        ct = _control()
        L = self.loop_gain_df(omega)
        return ct.frd(1 / (1 + np.squeeze(L.frdata)), L.omega, name="S_DF")

    def linear_system_seen_by_element(self):
        """``G`` with ``v = -G*w`` when ``r = d = n = 0``: the loop seen from the element, as ``control.StateSpace``."""
        ct = _control()
        vi, wi = self.OUT["v"], self.IN["w"]
        return ct.ss(self.A, self.B[:, [wi]], -self.Cz[[vi], :], -self.Dz[[vi]][:, [wi]])

    def periodic_orbit(self, omega: float, source: str = "r", **options):
        """The exact periodic steady state for ``sin(omega*t)`` in ``source``: :func:`higsym.orbit.periodic_orbit`."""
        from .orbit import periodic_orbit

        return periodic_orbit(self, omega, source, **options)

    def closed_loop_hosidf(self, omega: Any, n_max: int = 101, source: str = "r", **options):
        """``S_n``, ``T_n``, ``CS_n`` over ``omega`` from exact orbits: :func:`higsym.orbit.closed_loop_hosidf`."""
        from .orbit import closed_loop_hosidf

        return closed_loop_hosidf(self, omega, n_max, source, **options)

    # -- time domain ----------------------------------------------------------------------------

    def fastest_rate(self) -> float:
        """The largest ``|lambda|`` of the linear system (with the element's output held): sets the step."""
        return float(np.max(np.abs(np.linalg.eigvals(self.A)))) if self.nx else 0.0

    def simulate(self, t, r=0.0, d=0.0, n=0.0, variant: str = "paper", memory: str = "compressed",
                 hold: str = "linear", x0=None, element_state: dict | None = None) -> LoopResponse:
        """Simulate the loop on the uniform grid ``t`` for the signals ``r``, ``d``, ``n``.

        Signals are arrays on ``t`` or numbers (constants), linear between samples. ``x0``: the
        initial state of the linear parts (default 0). ``element_state``: ``None`` (the default)
        starts everything at rest before ``t[0]``, so a jump of ``r - n`` there is a step (an
        impulse through an ideal PD); a dict ``{"u": core output, "filter": filter output}``
        continues from that state at ``t[0]`` instead (no impulse), for elements without
        fractional memory (``alpha`` 0 or 1, and no fractional filter). The state at ``t[-1]`` is
        ``result.final_state = (x, element state)``.

        Raises
        ------
        ValueError
            For a non-uniform ``t``, mismatched or non-finite signals, an unknown ``variant``,
            ``memory`` or ``hold``, a step that does not resolve the fastest pole
            (``h*max|lambda| > 0.5``), measurement noise through an improper ``pre``.
        """
        from .timedomain.memory import MEMORIES

        _params.check_variant(variant)
        _params.check_choice("hold", hold, HOLDS)
        _params.check_choice("memory", memory, MEMORIES)
        t = np.asarray(t, dtype=float)
        sig = {}
        for name, x in (("r", r), ("d", d), ("n", n)):
            arr = np.full(t.shape, float(x)) if np.ndim(x) == 0 else np.asarray(x, dtype=float)
            t, sig[name], h = _params.check_samples(t, arr, name)
        lam = self.fastest_rate()
        if lam * h > 0.5:
            raise ValueError(f"the step {h:.3g} s does not resolve the fastest pole of the linear parts "
                             f"(|lambda| = {lam:.4g} rad/s): use a step below {0.5 / lam:.3g} s")
        if self.k_d and np.any(sig["n"] != 0):
            raise ValueError("measurement noise n would be differentiated by the improper pre (an ideal PD); "
                             "give pre a pole, e.g. (1 + s/omega_d)/(1 + s/omega_f)")
        N = t.size
        x = np.zeros(self.nx) if x0 is None else np.asarray(x0, dtype=float).copy()
        if x.shape != (self.nx,):
            raise ValueError(f"x0 must have {self.nx} entries (the linear parts' states); got shape {x.shape}")
        IN = self.IN
        inputs = np.zeros((N, 6))
        inputs[:, IN["r"]], inputs[:, IN["d"]], inputs[:, IN["n"]] = sig["r"], sig["d"], sig["n"]
        slopes = np.zeros((N, 6))
        slopes[:-1, :3] = np.diff(inputs[:, :3], axis=0) / h
        # dr/dt, dn/dt at a sample: the mean of the slopes on either side (one-sided at the ends), and
        # linear between samples like the signals, so that a smooth r is followed to second order
        for sig_name, dot in (("r", "rdot"), ("n", "ndot")):
            interval = slopes[:-1, IN[sig_name]]
            rate = np.empty(N)
            rate[0], rate[-1] = interval[0], interval[-1]
            rate[1:-1] = 0.5 * (interval[:-1] + interval[1:])
            inputs[:, IN[dot]] = rate
            slopes[:-1, IN[dot]] = np.diff(rate) / h
        Phi, Gam, Lam = _discretize(self.A, self.B, h)
        Cz, Dz = self.Cz, self.Dz
        o = self.OUT
        if element_state is not None:
            self._check_continuable()
            impulse = 0.0
        else:  # the impulse k_d*(r0 - n0)*delta in v: a jump of the linear states behind it
            impulse = self.k_d * (sig["r"][0] - sig["n"][0])
            x = x + self.B[:, IN["rdot"]] * sig["r"][0] + self.B[:, IN["ndot"]] * sig["n"][0]
        runner = None
        if self.kind != "linear":
            runner = _ElementRunner(self.element, self.kind, h, N, variant, memory, impulse, element_state)
            x = x + self.B[:, IN["w"]] * runner.passed
        out = np.zeros((N, 5))
        mode = np.ones(N, dtype=np.int8)
        w_prev = w_cur = 0.0
        for j in range(N):
            inp = inputs[j].copy()
            inp[IN["w"]] = 0.0
            z = Cz @ x + Dz @ inp
            if runner is not None:
                w_cur = runner.step(j, z[o["v"]])
                mode[j] = runner.mode
                inp[IN["w"]] = w_cur
                z = z + Dz[:, IN["w"]] * w_cur
            out[j] = z
            if j + 1 < N:
                s = slopes[j].copy()
                if runner is not None and hold == "linear" and j > 0:
                    s[IN["w"]] = (w_cur - w_prev) / h
                x = Phi @ x + Gam @ inp + Lam @ s
            w_prev = w_cur
        return LoopResponse(t=t, r=sig["r"], y=out[:, o["y"]], u=out[:, o["u"]], e=out[:, o["e"]],
                            v=out[:, o["v"]], w=out[:, o["w"]], mode=mode, step=h,
                            final_state=(x, runner.state() if runner is not None else {}))

    def has_memory(self) -> bool:
        """Whether the element carries a fractional memory (``0 < alpha < 1`` in its core or filter)."""
        if self.kind == "linear":
            return False
        core = self.element if self.kind == "fractional" else self.element.core
        alpha = core.float_params[0]
        return 0 < alpha < 1 or (self.kind == "generalized" and 0 < float(self.element.alpha) < 1)

    def _check_continuable(self) -> None:
        if self.has_memory():
            raise ValueError("element_state is for elements without fractional memory (alpha 0 or 1): the history "
                             "of a fractional element before t[0] cannot be given")

    def default_step(self, t_end: float) -> float:
        """``min(t_end/2000, 0.02/max|lambda|)``: the fastest pole resolved by 50 steps per time constant."""
        lam = self.fastest_rate()
        return min(t_end / 2000, 0.02 / lam if lam else math.inf)

    def _checked(self, make_signals, t_end: float, step: float | None, tol: float, refinements: int = 4,
                 **options) -> LoopResponse:
        """Simulate at ``h`` and ``h/2``; halve again (up to ``refinements`` times) until every metric
        changes by less than ``tol``; return the finer run with the record in ``convergence``."""
        T = _params.check_positive_scalar("t_end", t_end)
        h = self.default_step(T) if step is None else _params.check_positive_scalar("step", step)

        def run(hh):
            count = int(round(T / hh)) + 1
            if count < 11:
                raise ValueError(f"step must be at most t_end/10 = {T / 10}; got {hh}")
            t = np.arange(count) * hh
            return self.simulate(t, **make_signals(t), **options)

        fine, hf, change, converged = halve_until_converged(run, h, LoopResponse.metrics, tol, refinements)
        fine.convergence = {"step": hf, "compared_with_step": 2 * hf, "relative_change": change, "tolerance": tol,
                            "converged": converged}
        return fine

    def step(self, t_end: float, amplitude: float = 1.0, step: float | None = None, tol: float = 1e-3,
             **options) -> LoopResponse:
        """The response to ``r = amplitude`` from ``t = 0`` (a step from rest), the step chosen by halving.

        Starting from :meth:`default_step` (or ``step``), the step is halved until halving it
        changes every metric by less than ``tol`` (at most four times); ``result.convergence``
        holds the steps compared, the relative changes and whether they are within ``tol``.
        """
        a = float(amplitude)
        return self._checked(lambda t: {"r": np.full(t.shape, a)}, t_end, step, tol, **options)

    def sine(self, omega: float, t_end: float, amplitude: float = 1.0, source: str = "r", step: float | None = None,
             tol: float = 1e-3, **options) -> LoopResponse:
        """The response to ``amplitude*sin(omega*t)`` in ``r`` or ``d`` (``source``); the step as in :meth:`step`."""
        w = _params.check_positive_scalar("omega", omega)
        _params.check_choice("source", source, ("r", "d"))
        a = _params.check_finite_scalar("amplitude", amplitude)
        return self._checked(lambda t: {source: a * np.sin(w * t)}, t_end, step, tol, **options)


# --- stability -----------------------------------------------------------------------------------

@dataclass
class CircleCriterion:
    """The circle criterion for the sector ``[0, k]`` of the element's nonlinear core.

    ``certified`` when the linear loop seen by the core, ``G``, is stable and
    ``Re(1 + k*G(j*omega)) > 0`` for every ``omega``; ``margin`` is the minimum of that real
    part (over the grid and ``omega`` to 0 and infinity), at ``worst_omega``.

    Examples
    --------
    >>> import control as ct
    >>> from higsym import FractionalHIGS
    >>> s = ct.tf("s")
    >>> c = circle_criterion(Loop(1 / ((s + 1) * (s + 2)), FractionalHIGS(0.7, 1.0, 2.0), pre=3.0))
    >>> c.certified, c.k, round(c.margin, 6)
    (True, 2.0, 0.656854)
    """

    certified: bool
    stable_linear_part: bool
    margin: float
    worst_omega: float
    k: float
    omega: np.ndarray = field(repr=False)
    G: np.ndarray = field(repr=False)

    def plot(self, ax=None):
        """Nyquist plot of ``G`` with the forbidden half-plane ``Re(s) <= -1/k`` shaded."""
        import matplotlib.pyplot as plt

        if ax is None:
            _, ax = plt.subplots(figsize=(5, 4.5))
        ax.plot(self.G.real, self.G.imag, color="C0", label=r"$G(j\omega)$")
        ax.plot(self.G.real, -self.G.imag, color="C0", ls=":", lw=0.8)
        lim = max(np.max(np.abs(self.G.real)), np.max(np.abs(self.G.imag)), 2 / self.k) * 1.1
        ax.axvspan(-lim, -1 / self.k, color="C3", alpha=0.15, label=rf"forbidden: Re $\leq -1/k$, $k = {self.k:g}$")
        ax.set_xlim(-lim, lim)
        ax.set_ylim(-lim, lim)
        ax.axhline(0, color="k", lw=0.5)
        ax.axvline(0, color="k", lw=0.5)
        ax.set_xlabel(r"Re $G(j\omega)$")
        ax.set_ylabel(r"Im $G(j\omega)$")
        verdict = "certified" if self.certified else "not certified"
        ax.set_title(f"circle criterion: {verdict}, margin {self.margin:.3g}", fontsize=10)
        ax.legend(fontsize=7)
        return ax


def circle_criterion(loop: Loop, omega=None) -> CircleCriterion:
    """Check the circle criterion for the loop's nonlinear core and its sector ``[0, k_h]``.

    The core is the fractional-order HIGS (inside architecture a, its complementary filter
    ``(1 + s/omega_r)**-(1-alpha)`` counts as part of the linear loop; in architecture b the
    core is ``beta*HIGS``, sector ``[0, beta*k_h]``, and the low-pass branch is linear). The
    criterion is sufficient, not necessary: a loop with an integrator behind the element (as the
    paper's PID loop) has a linear part that is not stable and is never certified.

    Examples
    --------
    >>> import control as ct
    >>> from higsym import HIGS
    >>> s = ct.tf("s")
    >>> circle_criterion(Loop(1 / (s + 1), HIGS(1, 1))).certified   # Re(1 + 1/(1 + j w)) > 0
    True
    """
    ct = _control()
    if loop.kind == "linear":
        raise TypeError("the circle criterion needs a nonlinear element (FractionalHIGS, GeneralizedHIGS, "
                        "ParallelHIGS); this loop is linear")
    w = np.logspace(-4, 6, 3000) if omega is None else np.asarray(_params.check_positive("omega", omega), float)
    G0 = loop.linear_system_seen_by_element()
    el = loop.element
    if loop.kind == "fractional":
        k = float(el.float_params[2])
        Gs = G0
        extra = np.ones_like(w, dtype=complex)
    elif loop.kind == "generalized":
        from .architectures import complementary_filter

        k = float(el.core.float_params[2])
        Gs = G0
        extra = complementary_filter(float(el.alpha), float(el.omega_r), w)
    else:
        k = float(el.beta) * float(el.core.float_params[2])
        lp = ct.tf([1.0], [1 / float(el.omega_r), 1.0])
        Gs = ct.feedback(G0, (1 - float(el.beta)) * lp)  # the low-pass branch closed around G0
        extra = np.ones_like(w, dtype=complex)
    poles = Gs.poles()
    stable = bool(np.all(poles.real < 0)) if poles.size else True
    G = np.asarray(Gs(1j * w), dtype=complex).ravel() * extra
    re = 1 + k * G.real
    i = int(np.argmin(re))
    margin, worst = float(re[i]), float(w[i])
    if omega is None and 0 < i < w.size - 1:  # refine the minimum between the neighbouring grid points
        from scipy.optimize import minimize_scalar

        def real_part(logw):
            x = 10.0**logw
            if loop.kind == "generalized":
                return 1 + k * float(np.real(np.asarray(Gs(1j * x)).ravel()[0]
                                             * complementary_filter(float(el.alpha), float(el.omega_r), x)))
            ext = extra[i]
            return 1 + k * float(np.real(np.asarray(Gs(1j * x)).ravel()[0] * ext))

        best = minimize_scalar(real_part, bounds=(np.log10(w[i - 1]), np.log10(w[i + 1])), method="bounded",
                               options={"xatol": 1e-12})
        if best.fun < margin:
            margin, worst = float(best.fun), float(10.0**best.x)
    ends = [(1 + k * float(np.real(np.asarray(Gs.D).ravel()[0])), math.inf)]
    if stable:  # G(0) is finite only then
        ends.append((1 + k * float(np.real(Gs(0.0))), 0.0))
    for value, at in ends:
        if value < margin:
            margin, worst = value, at
    # strictly positive beyond round-off: a margin of 0 (the Nyquist curve touching -1/k) is not certified
    return CircleCriterion(certified=stable and margin > 1e-9, stable_linear_part=stable, margin=margin,
                           worst_omega=worst, k=k, omega=w, G=G)


def hosidf_frd(element, omega: Any, n: int = 1):
    """The n-th HOSIDF ``N_n(omega)`` of an element as a ``control.FrequencyResponseData`` (n = 1: the DF).

    Examples
    --------
    >>> from higsym import HIGS
    >>> import numpy as np
    >>> frd = hosidf_frd(HIGS(), np.logspace(-1, 2, 5))
    >>> frd.ninputs, frd.noutputs
    (1, 1)
    """
    from .response import frequency_response

    return frequency_response(element, omega, n).to_frd(n)


# --- the paper's loop ----------------------------------------------------------------------------

def pid_loop(alpha: Any, omega_f: float | None = None, omega_c: float = 200 * math.pi, k_h: float = 1.0,
             omega_r: float = 1.0) -> Loop:
    """The PID example of Section IV as a :class:`Loop`: unit mass, eq. ``Cpid`` with ``I = H*(1 + omega_r/s)``.

    ``omega_f=None`` is the ideal PD ``1 + s/omega_d`` of eq. ``Cpid`` (improper, taken exactly);
    a number gives the proper PD ``(1 + s/omega_d)/(1 + s/omega_f)``.

    Examples
    --------
    >>> loop = pid_loop(1.0)
    >>> loop.element
    GeneralizedHIGS(alpha=1.0, omega_h=None, k_h=1.0, omega_r=1.0)
    >>> round(loop.step(t_end=0.01).overshoot(), 1)
    47.6
    """
    from .architectures import GeneralizedHIGS

    ct = _control()
    s = ct.tf("s")
    K_p, w_d, w_t, w_i = omega_c**2 / 1.8, omega_c / 1.8, 1.8 * omega_c, omega_c / 10
    lag = K_p / (1 + s / w_t)
    pd = 1 + s / w_d if omega_f is None else (1 + s / w_d) / (1 + s / _params.check_positive_scalar("omega_f", omega_f))
    H = GeneralizedHIGS(alpha, k_h=k_h, omega_r=omega_r)
    return Loop(plant=1 / s**2, element=H, pre=pd, post=lag * w_i * (1 + omega_r / s), parallel=lag)


__all__ = ["Loop", "LoopResponse", "CircleCriterion", "circle_criterion", "hosidf_frd", "pid_loop", "HOLDS",
           "halve_until_converged", "relative_change", "rise_time", "settling_time"]
