"""A feedback loop with the user's own plant and controller around any element.

:class:`Loop` ``(plant, element, pre=None, post=None, parallel=None)`` is the loop::

    r --(+)-- e --> pre --v--> element --w--> post --(+)--u--(+)--> plant --y--+--> y
         ^(-)               \\----------> parallel --/       ^ d               |
         +------------------------------------(+)-- noise <-------------------+

``e = r - (y + noise)``, ``v = pre(e)``, ``u = post(w) + parallel(v)``, ``y = plant(u + d)``:
``r`` the reference, ``d`` an input disturbance, ``noise`` measurement noise. The paper's
arrangement of eqs. ``divid`` and ``I`` (lead, HIGS, lag) is ``pre`` = the PD, ``post`` = the lag
times ``omega_i*(1 + omega_r/s)``, ``parallel`` = the lag (:func:`pid_loop`).

Linear parts are python-control objects (``TransferFunction``, ``StateSpace``; continuous time,
SISO) or numbers (:mod:`higsym.linear`), or measured frequency responses
(``control.FrequencyResponseData``, :mod:`higsym.frd`). A loop with a measured part answers in
the frequency domain only (:meth:`Loop.loop_gain_df`, :meth:`Loop.sensitivity_df`,
:func:`circle_criterion`, :meth:`Loop.periodic_orbit`, :meth:`Loop.closed_loop_hosidf`, the
parts interpolated between the data's frequencies with :meth:`Loop.interpolation_error` per
harmonic, refused beyond them); its time-domain methods refuse it (a model is needed). The
element is anything that satisfies the :class:`~higsym.element.Element` contract (the loop
steps it through its ``runner``; the orbit solver takes its ``periodic`` map; the circle
criterion its ``sector``), or a linear part (then the loop is linear, the check against
python-control).

Improper parts. ``pre`` may be improper by one degree (an ideal PD, ``k_d*s`` plus a proper
rest), taken exactly: ``v`` contains ``k_d*de/dt`` with ``de/dt = dr/dt - dy/dt - dnoise/dt``,
where ``dy/dt`` is a state function (the plant must have relative degree 2 or more) and
``dr/dt`` is the slope of the samples; a jump of ``r`` at ``t[0]`` (a step from rest) is the
impulse ``k_d*r[0]*delta`` in ``v``, taken in closed form in the element (the runner's
``impulse``) and in the linear parts (a jump of their states). Anything else improper is
refused with a message that asks for a pole.

Time stepping (uniform step ``h``): the linear parts are one state-space system with the
element's output ``w`` as an input, discretized exactly for ``r, d, noise`` linear between
samples and ``w`` linearly extrapolated from its last two samples (``hold="linear"``, the
default, second order away from mode switches) or held over each step (``hold="zoh"``, first
order). The element must not see its own output without delay (no feedthrough from ``w`` to
``v``). The known inputs' contributions are computed for all samples at once; per sample only
the element's step and the state update that its output drives remain. With numba installed
both run in one compiled call when the element's runner offers ``run_loop(feed)`` (the runners
of the HIGS family, the architectures and the reset elements do: :mod:`higsym.timedomain.blocks`,
bit for bit the per-sample loop); a runner without it (an element of your own) is stepped from
Python with the state update compiled.
"""
from __future__ import annotations

import math
from typing import Any

import numpy as np

from . import _params, orbits
from .architectures import GeneralizedHIGS
from .circle import (
    BETWEEN,
    DEFAULT_SAMPLES,
    CircleCriterion,
    HarmonicsNotCovered,
    circle_criterion,
    harmonics_bound,
    measured_samples,
    relative_bound,
    seen_with_error,
    uncovered_share,
)
from .element import check_element
from .frd import ModelNeeded, check_frd, is_frd, refuse_time_domain
from .linear import LinearElement, as_state_space, control, describe, evaluate, evaluate_with_error, is_linear_part
from .orbits.system import LinearSystem
from .recurrence import COMPILED, advance_compiled, advance_python, discretize, linear_states, rows_matmul
from .response import frequency_response
from .timedomain.blocks import LoopFeed
from .timedomain.memory import MEMORIES

# the verdict and the step figures live in higsym.verdicts; every name this module has always offered is imported
# here too (higsym.discrete, closedloop and user code import them from higsym.loop), some beside its __all__
from .verdicts import (  # noqa: F401
    GROWTH_FACTOR,
    GROWTH_FLOOR,
    MAX_RECORD_BYTES,
    MIN_TIME_CONSTANTS,
    PERIODIC_GROWTH_FLOOR,
    RECORD_FLOATS,
    REFINED,
    SETTLE_BAND,
    STEP_FIGURES,
    VERDICTS,
    DivergenceWarning,
    LoopResponse,
    Verdict,
    check_record_size,
    halve_until_converged,
    judge_record,
    relative_change,
    rise_time,
    settling_time,
    warn_if_diverging,
)

HOLDS = ("zoh", "linear")


def as_element(element) -> Any:
    """A loop's element: a linear part wrapped as a :class:`~higsym.linear.LinearElement`, anything else
    checked against the :class:`~higsym.element.Element` contract (``TypeError`` naming what it lacks).

    Examples
    --------
    >>> as_element(2.0)
    LinearElement(2.0)
    """
    return LinearElement(element) if is_linear_part(element) else check_element(element)


class Loop:
    """The feedback loop of the module docstring.

    Parameters
    ----------
    plant : control.TransferFunction or control.StateSpace or number
    element : Element or a linear part
        Anything that satisfies :class:`higsym.element.Element` (a ``TypeError`` names what
        it lacks), or a linear part (the loop is then linear).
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

    # inputs of the linear system: r, d, noise, dr/dt, dnoise/dt, w; algebraic outputs: e, v, u, y, w
    IN = {"r": 0, "d": 1, "noise": 2, "rdot": 3, "noisedot": 4, "w": 5}
    OUT = {"e": 0, "v": 1, "u": 2, "y": 3, "w": 4}

    def __init__(self, plant, element, pre=None, post=None, parallel=None):
        # each part is asked once whether it is measured data (an FRD); the answers are kept for the checks below
        element_frd = is_linear_part(element) and is_frd(element)
        if is_linear_part(element) and not element_frd:  # before the wrapper does any algebra with it
            _params.check_finite_part("element", element)
        self.element = as_element(element)
        parts = {"plant": plant, "pre": 1.0 if pre is None else pre, "post": 1.0 if post is None else post,
                 "parallel": 0.0 if parallel is None else parallel}
        frd = {name: is_frd(part) for name, part in parts.items()}
        #: the parts given as measured data (FRD): the loop answers in the frequency domain only
        self.measured = tuple(name for name in parts if frd[name])
        for name, part in parts.items():  # a NaN or inf coefficient, named by its place (before any algebra)
            if not frd[name]:
                _params.check_finite_part(name, part)
        for name in self.measured:  # checked, and named after their place in the loop (in every error message)
            w, G = check_frd(parts[name], name)
            parts[name] = control().frd(G, w, name=name)
        self.plant, self.pre, self.post, self.parallel = (parts[k] for k in ("plant", "pre", "post", "parallel"))
        self.linear_element = self.element.linear_part()
        if self.linear_element is not None and (element_frd if self.linear_element is element
                                                else is_frd(self.linear_element)):
            self.measured += ("element",)
        if self.measured:
            self.k_d, self.nx = 0.0, 0
            self.linear_system = LinearSystem.unmodelled(self.IN, self.OUT)
        else:
            self._build()

    @property
    def is_measured(self) -> bool:
        """Whether a part is measured data (an FRD): then only the frequency-domain methods answer."""
        return bool(self.measured)

    def _require_model(self, what: str) -> None:
        if self.measured:
            raise refuse_time_domain(self.measured[0], what)

    @property
    def is_linear(self) -> bool:
        """Whether the element is a linear part (then the whole loop is linear)."""
        return self.linear_element is not None

    def __repr__(self) -> str:
        parts = ", ".join(f"{name}={describe(getattr(self, name))}" for name in ("plant", "pre", "post", "parallel"))
        return f"Loop({parts}, element={self.element!r})"

    def _build(self) -> None:
        parts = {"pre": as_state_space(self.pre, "pre", allow_improper=True), "post": as_state_space(self.post, "post"),
                 "parallel": as_state_space(self.parallel, "parallel"), "plant": as_state_space(self.plant, "plant")}
        if self.is_linear:
            parts["element"] = as_state_space(self.linear_element, "element")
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
        r, d, noise, rdot, noisedot, wi = (self.IN[k] for k in ("r", "d", "noise", "rdot", "noisedot", "w"))
        # e + y = r - noise
        M[e, y] = 1.0
        Ni[e, r], Ni[e, noise] = 1.0, -1.0
        # v = C1 x1 + D1 e + k_d (rdot - noisedot - C4 A4 x4)
        A1, B1, C1, D1, _ = parts["pre"]
        M[v, e] = -D1[0, 0]
        Nx[v, sl["pre"]] = C1
        if self.k_d:
            Nx[v, sl["plant"]] -= self.k_d * (C4 @ A4)[0]
            Ni[v, rdot], Ni[v, noisedot] = self.k_d, -self.k_d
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
        # w: the element's output, an input (a nonlinear element) or the linear element's output
        if self.is_linear:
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
        #: the linear parts as one typed object for the orbit code (higsym.orbits.system.LinearSystem)
        self.linear_system = LinearSystem.of(self.A, self.B, self.Cz, self.Dz, self.IN, self.OUT)
        # (rounding of the inverse leaves ~1e-16 where a part has no feedthrough: compare to the matrix's scale)
        if not self.is_linear and abs(self.Dz[v, wi]) > 1e-12 * max(1.0, float(np.max(np.abs(self.Dz)))):
            raise ValueError("the element sees its own output without delay (pre, plant and post all have direct "
                             "feedthrough); give one of them a pole")
        self.nx = nx

    # -- frequency domain -----------------------------------------------------------------------

    def loop_gain_df(self, omega: Any):
        """``L_DF(j*omega)``: the loop gain with the element replaced by its describing function.

        Returned as a ``control.FrequencyResponseData``; ``1/(1 + L_DF)`` is :meth:`sensitivity_df`.
        Measured parts are interpolated between their frequencies (:func:`higsym.frd.interpolate`)
        and refused beyond them.

        Examples
        --------
        >>> import control as ct
        >>> from higsym import HIGS
        >>> w = np.logspace(-1, 2, 300)
        >>> measured = Loop(ct.frd(1 / (1j * w) ** 2, w), HIGS(1, 2), pre=2.0)
        >>> model = Loop(1 / ct.tf("s") ** 2, HIGS(1, 2), pre=2.0)
        >>> a, b = (np.squeeze(x.loop_gain_df([0.5, 1.2345]).frdata) for x in (measured, model))
        >>> bool(np.allclose(a, b, rtol=1e-6))
        True
        """
        w = np.asarray(_params.check_positive("omega", omega), dtype=float).ravel()
        s = 1j * w
        N1 = np.asarray(self.element.describing_function(w), dtype=complex).reshape(w.shape)
        P, post, par, pre = (evaluate(getattr(self, k), s, k) for k in ("plant", "post", "parallel", "pre"))
        return control().frd(P * (post * N1 + par) * pre, w, name="L_DF")

    def sensitivity_df(self, omega: Any):
        """The pseudo-sensitivity ``1/(1 + L_DF(j*omega))`` as a ``control.FrequencyResponseData``.

        Examples
        --------
        >>> import control as ct
        >>> w = np.logspace(-1, 2, 300)
        >>> S = Loop(ct.frd(1 / (1j * w + 1), w), 1.0).sensitivity_df([1.0])   # 1/(1 + 1/(1 + j))
        >>> complex(np.round(np.squeeze(S.frdata), 8))   # interpolated between the data's points
        (0.6+0.2j)
        """
        L = self.loop_gain_df(omega)
        return control().frd(1 / (1 + np.squeeze(L.frdata)), L.omega, name="S_DF")

    def seen_by_element(self, omega: Any) -> np.ndarray:
        """``G(j*omega)`` with ``v = -G*w``: the loop seen by the element, ``pre*P*post/(1 + pre*P*parallel)``,
        from the parts' frequency responses (models or measured data).

        Examples
        --------
        >>> import control as ct
        >>> loop = Loop(1 / (ct.tf("s") + 1), 1.0, pre=2.0)
        >>> complex(loop.seen_by_element([1.0])[0])
        (1-1j)
        """
        w = np.asarray(_params.check_positive("omega", omega), dtype=float).ravel()
        s = 1j * w
        P, pre, post, par = (evaluate(getattr(self, k), s, k) for k in ("plant", "pre", "post", "parallel"))
        return pre * P * post / (1 + pre * P * par)

    def interpolation_error(self, omega: float, n: Any = (1, 3, 5)) -> dict:
        """The interpolation's error bound at the harmonics ``n*omega`` (measured parts; 0 for models).

        For each part, the bound on the relative error of its value at ``n*omega``
        (:func:`higsym.frd.interpolate`: it holds where the curvature of ``ln G`` in ``ln(omega)``
        between adjacent samples is at most :data:`higsym.frd.CURVATURE_SAFETY` times the data's own
        around them, 0 on the data's frequencies, ``inf`` where the data do not resolve the response:
        a resonance or a phase jump between samples); ``"G"``: the bound these give on the relative
        error of the loop seen by the element, ``G = pre*P*post/(1 + pre*P*parallel)`` (carried through
        the products and the feedback exactly, not to first order), which is what the harmonic balance
        takes at each harmonic. Returns ``{"n": n, "plant": ..., "pre": ..., "post": ..., "parallel": ...,
        "G": ...}``.

        Examples
        --------
        >>> import control as ct
        >>> w = np.logspace(-1, 3, 2000)
        >>> loop = Loop(ct.frd(1 / (1j * w) ** 2, w), 1.0)
        >>> est = loop.interpolation_error(1.0, [1, 3])
        >>> est["n"].tolist(), bool(np.all(est["G"] < 1e-8))
        ([1, 3], True)
        """
        w = _params.check_positive_scalar("omega", omega)
        ns = np.atleast_1d(np.asarray(_params.check_harmonic(n), dtype=int))
        s = 1j * ns * w
        out = {"n": ns}
        for k in ("plant", "pre", "post", "parallel"):
            value, error = evaluate_with_error(getattr(self, k), s, k)
            out[k] = relative_bound(value, error)
        G, bound = seen_with_error(self, ns * w)
        out["G"] = relative_bound(G, bound)
        return out

    def linear_system_seen_by_element(self):
        """``G`` with ``v = -G*w`` when ``r = d = noise = 0``: the loop seen by the element (a StateSpace)."""
        self._require_model("a state-space form of the loop")
        ls = self.linear_system
        vi, wi = ls.OUT["v"], ls.IN["w"]
        return control().ss(ls.A, ls.B[:, [wi]], -ls.Cz[[vi], :], -ls.Dz[[vi]][:, [wi]])

    def periodic_orbit(self, omega: float, source: str = "r", **options):
        """The exact periodic steady state for ``sin(omega*t)`` in ``source``: :func:`higsym.orbit.periodic_orbit`.

        With measured parts, only the half-wave symmetric orbit is sought: the mean's balance needs
        the parts at ``s -> 0``, below any data.
        """
        if self.measured and "symmetry" not in options:
            options["symmetry"] = "half-wave"
        try:
            return orbits.periodic_orbit(self, omega, source, **options)
        except ModelNeeded as exc:  # the solver's fallback start simulates the loop: not from data
            raise orbits.OrbitError(f"no periodic orbit found at omega = {omega} from the frequency-domain starts "
                                   f"{options.get('starts', ('df', 'gain', 'integrator'))}; the solver's fallback "
                                   f"(the loop simulated from rest) needs a model: {exc}") from exc

    def closed_loop_hosidf(self, omega: Any, n_max: int = 101, source: str = "r", **options):
        """``S_n``, ``T_n``, ``CS_n`` over ``omega`` from exact orbits: :func:`higsym.orbit.closed_loop_hosidf`.

        With measured parts (the solver's search for orbits without half-wave symmetry needs the
        parts at ``s -> 0``, below any data), the frequencies are taken here one after the other
        with :meth:`periodic_orbit` (half-wave symmetric orbits, each started from the one before,
        then from the describing function, the gain and the integrator mode: the simulation start
        needs a model), beside the same prediction.

        Examples
        --------
        >>> import control as ct
        >>> from higsym import HIGS
        >>> w = np.logspace(-2, 3, 2000)
        >>> data = Loop(ct.frd(1 / (1j * w * (1j * w + 1)), w), HIGS(1, 2), pre=2.0)
        >>> r = data.closed_loop_hosidf([0.5, 1.0], n_max=5, samples=256, progress=False)
        >>> r.S.shape, r.failures
        ((3, 2), {})
        """
        if self.measured:
            return self._measured_closed_loop_hosidf(omega, n_max, source, **options)
        return orbits.closed_loop_hosidf(self, omega, n_max, source, **options)

    def _measured_closed_loop_hosidf(self, omega, n_max=101, source="r", amplitude=1.0, samples=None,
                                     variant="paper", starts=("df", "gain", "integrator"), base="incremental",
                                     executor="serial", progress=None, chunk=5, all_starts=False, symmetry="auto",
                                     stability=False):
        """:meth:`closed_loop_hosidf` for a loop with measured parts: serial, half-wave symmetric orbits.

        ``samples=None`` (the default here) takes the harmonics the data cover
        (:func:`measured_samples`: at most 2048, as for models, and ``samples/2`` harmonics of the
        highest ``omega`` inside the data), ``n_max`` clipped to ``samples/4`` with it; each frequency's
        ``notes`` entry names the highest harmonic covered, the estimated share of the rest
        (:func:`uncovered_share`) and the interpolation's bound on ``G`` at the harmonics (or where
        the data do not resolve it), and a :class:`HarmonicsNotCovered` warning says so once when fewer
        than 2048 samples were taken.
        """
        _params.check_choice("symmetry", symmetry, ("auto", "half-wave", "none"))
        if symmetry == "none":
            raise ValueError("symmetry='none' needs the loop's parts at s -> 0 (the mean's balance); measured parts "
                             "are known on their data's frequencies only: use symmetry='auto' or 'half-wave'")
        if stability is not False:
            raise refuse_time_domain(self.measured[0], "the orbits' stability (the loop simulated around them)")
        w = np.atleast_1d(np.asarray(_params.check_positive("omega", omega), dtype=float)).ravel()
        if w.size == 0:
            raise ValueError("omega must hold at least one frequency (it is empty)")
        samples, auto, top = measured_samples(self, float(np.max(w)), samples)
        if auto and isinstance(n_max, (int, np.integer)) and not isinstance(n_max, bool) and n_max > samples // 4:
            n_max = samples // 4  # the highest harmonic a balance with these samples reports
        _params.check_integer("n_max", n_max, 1, samples // 4)

        def note(found, x: float) -> str:
            share = uncovered_share(found, samples)
            return (f"harmonics up to k = {samples // 2} of omega (k*omega <= {samples // 2 * x:.6g} rad/s; "
                    f"the data reach {top:.6g} rad/s) in the balance; the harmonics above n = "
                    f"{samples // 4} hold an estimated {share:.2g} of the error's RMS (the top octave's "
                    "share: it bounds the rest if |S_n| falls at least as 1/n beyond); "
                    + harmonics_bound(self, x, samples))

        return orbits.measured_closed_loop_hosidf(self, w, int(n_max), samples, note, source=source,
                                                  amplitude=amplitude, variant=variant, starts=starts, base=base,
                                                  all_starts=all_starts)

    # -- time domain ----------------------------------------------------------------------------

    def fastest_rate(self) -> float:
        """The largest ``|lambda|`` of the linear system (with the element's output held): sets the step."""
        self._require_model("the time domain (simulation)")
        return float(np.max(np.abs(np.linalg.eigvals(self.A)))) if self.nx else 0.0

    def simulate(self, t, r=0.0, d=0.0, noise=0.0, variant: str = "paper", memory: str = "compressed",
                 hold: str = "linear", x0=None, element_state: dict | None = None,
                 compiled: bool | None = None, period: float | None = None) -> LoopResponse:
        """Simulate the loop on the uniform grid ``t`` for the signals ``r``, ``d``, ``noise``.

        Signals are arrays on ``t`` or numbers (constants), linear between samples. ``x0``: the
        initial state of the linear parts (default 0). ``element_state``: ``None`` (the default)
        starts everything at rest before ``t[0]``, so a jump of ``r`` there is a step (an
        impulse through an ideal PD); a dict (the element runner's ``state()``, e.g.
        ``{"u": core output, "after": filter output}``) continues from that state at ``t[0]``
        instead (no impulse), for elements without fractional memory. The state at ``t[-1]`` is
        ``result.final_state = (x, element state)``. ``compiled``: the linear update compiled by
        numba, and the whole sample loop in one compiled call where the runner offers
        ``run_loop`` (:class:`~higsym.timedomain.blocks.LoopFeed`; the same numbers as stepping
        it), by default where numba is installed (:data:`COMPILED`); or the runner stepped from
        Python with the update in numpy (``False``); the two agree to rounding.

        ``result.verdict`` judges the record (:func:`judge_record` on ``y`` and ``u``): constant
        inputs over its last two thirds are judged against settling to a constant; ``period``
        (the inputs' period, if periodic) against a periodic steady state; other inputs only
        for divergence. A diverging record warns (:class:`DivergenceWarning`).

        Examples
        --------
        >>> import control as ct
        >>> s = ct.tf("s")
        >>> t = np.linspace(0, 40, 4001)
        >>> Loop(1 / (s + 1), 0.5).simulate(t, r=1.0).verdict.state         # stable
        'settled'
        >>> import warnings
        >>> import warnings
        >>> with warnings.catch_warnings():
        ...     warnings.simplefilter("ignore", DivergenceWarning)
        ...     v = Loop(1 / (s - 1), 0.5).simulate(t, r=1.0).verdict        # the pole at s = 0.5
        >>> v.state, round(v.rate, 3)
        ('diverging', 0.5)

        Raises
        ------
        ValueError
            For a non-uniform ``t``, mismatched or non-finite signals, an unknown ``variant``,
            ``memory`` or ``hold``, a step that does not resolve the fastest pole
            (``h*max|lambda| > 0.5``), measurement noise through an improper ``pre``.
        FloatingPointError
            When the element's runner returns a non-finite output (the element, time and input named).
        """
        res = self._simulate(t, r, d, noise, variant, memory, hold, x0, element_state, compiled, period)
        warn_if_diverging(res)
        return res

    def _simulate(self, t, r=0.0, d=0.0, noise=0.0, variant="paper", memory="compressed", hold="linear", x0=None,
                  element_state=None, compiled=None, period=None) -> LoopResponse:
        """:meth:`simulate` without the warning."""
        self._require_model("the time domain (simulation)")
        if period is not None:
            period = _params.check_positive_scalar("period", period)
        _params.check_variant(variant)
        _params.check_choice("hold", hold, HOLDS)
        compiled = COMPILED if compiled is None else bool(compiled)
        _params.check_choice("memory", memory, MEMORIES)
        t = np.asarray(t, dtype=float)
        sig = {}
        for name, x in (("r", r), ("d", d), ("noise", noise)):
            arr = np.full(t.shape, float(x)) if np.ndim(x) == 0 else np.asarray(x, dtype=float)
            t, sig[name], h = _params.check_samples(t, arr, name)
        lam = self.fastest_rate()
        if lam * h > 0.5:
            raise ValueError(f"the step {h:.3g} s does not resolve the fastest pole of the linear parts "
                             f"(|lambda| = {lam:.4g} rad/s): use a step below {0.5 / lam:.3g} s")
        if self.k_d and np.any(sig["noise"] != 0):
            raise ValueError("measurement noise would be differentiated by the improper pre (an ideal PD); "
                             "give pre a pole, e.g. (1 + s/omega_d)/(1 + s/omega_f)")
        N = t.size
        x = np.zeros(self.nx) if x0 is None else np.asarray(x0, dtype=float).copy()
        if x.shape != (self.nx,):
            raise ValueError(f"x0 must have {self.nx} entries (the linear parts' states); got shape {x.shape}")
        IN, o = self.IN, self.OUT
        inputs = np.zeros((N, 6))
        inputs[:, IN["r"]], inputs[:, IN["d"]], inputs[:, IN["noise"]] = sig["r"], sig["d"], sig["noise"]
        slopes = np.zeros((N, 6))
        slopes[:-1, :3] = np.diff(inputs[:, :3], axis=0) / h
        # dr/dt, dnoise/dt at a sample: the mean of the slopes on either side (one-sided at the ends), and
        # linear between samples like the signals, so that a smooth r is followed to second order
        for sig_name, dot in (("r", "rdot"), ("noise", "noisedot")):
            interval = slopes[:-1, IN[sig_name]]
            rate = np.empty(N)
            rate[0], rate[-1] = interval[0], interval[-1]
            rate[1:-1] = 0.5 * (interval[:-1] + interval[1:])
            inputs[:, IN[dot]] = rate
            slopes[:-1, IN[dot]] = np.diff(rate) / h
        Phi, Gam, Lam = discretize(self.A, self.B, h)
        Cz, Dz = self.Cz, self.Dz
        if element_state is not None:
            self._check_continuable()
            impulse = 0.0
        else:  # the impulse k_d*(r0 - noise0)*delta in v: a jump of the linear states behind it
            impulse = self.k_d * (sig["r"][0] - sig["noise"][0])
            x = x + self.B[:, IN["rdot"]] * sig["r"][0] + self.B[:, IN["noisedot"]] * sig["noise"][0]
        # what the known signals contribute, for every sample at once (w enters below)
        known_z = rows_matmul(inputs, Dz.T)
        known_x = rows_matmul(inputs, Gam.T) + rows_matmul(slopes, Lam.T)
        mode = np.ones(N, dtype=np.int8)
        if self.is_linear:
            X = linear_states(Phi, x, known_x, compiled)
            out = rows_matmul(X, Cz.T) + known_z
            state = {}
        else:
            X, w, mode, state = self._run_element(t, x, h, N, Phi, Gam, Lam, known_z, known_x, variant, memory, hold,
                                                  impulse, element_state, compiled)
            out = rows_matmul(X, Cz.T) + known_z + np.outer(w, Dz[:, IN["w"]])
        xf = X[-1].copy() if N else x
        y, u = out[:, o["y"]], out[:, o["u"]]
        verdict = judge_record(t, {"y": y, "u": u}, sig, period, time_constant=self.time_constant())
        return LoopResponse(t=t, r=sig["r"], y=y, u=u, e=out[:, o["e"]], v=out[:, o["v"]], w=out[:, o["w"]],
                            mode=mode, step=h, final_state=(xf, state), verdict=verdict)

    def _run_element(self, t, x, h, N, Phi, Gam, Lam, known_z, known_x, variant, memory, hold, impulse,
                     element_state, compiled):
        """The sample loop: the element's runner, and the state update its output drives (compiled); in one
        compiled call when the runner offers ``run_loop`` (:mod:`higsym.timedomain.blocks`).

        Where the runner reports a jump of its output inside the step that ends at a sample (``jumps``, a
        reset), the linear parts' step is split there: the state at the sample gains the jump's response over
        the rest of the step (:meth:`~higsym.timedomain.blocks.LoopFeed.split`, exact), the element's input
        is taken anew, the runner takes its step again from the jump with that input (``amend``, where it
        offers it), and the next step's slope of the output leaves the jump out: so the reset's time acts on
        the loop to first order (the period map's saltation term) and the loop is second order in the step
        with the linear hold (a jump taken at the next sample instead would make it first order)."""
        wi, vi = self.IN["w"], self.OUT["v"]
        runner = self.element.runner(h, N, variant=variant, memory=memory, impulse=impulse, state=element_state)
        x = x + self.B[:, wi] * runner.passed
        c_v, z_v = np.ascontiguousarray(self.Cz[vi]), np.ascontiguousarray(known_z[:, vi])
        g_w, l_w = np.ascontiguousarray(Gam[:, wi]), np.ascontiguousarray(Lam[:, wi] / h)
        if hold != "linear":
            l_w = np.zeros_like(l_w)
        X = np.empty((N, self.nx))
        X[0] = x
        KX, Phi = np.ascontiguousarray(known_x), np.ascontiguousarray(Phi)
        advance = advance_compiled if compiled and advance_compiled is not None else advance_python
        w = np.empty(N)
        mode = np.empty(N, dtype=np.int8)
        step, finite = runner.step, math.isfinite
        v = float(c_v @ x) + z_v[0]
        fused = getattr(runner, "run_loop", None) if compiled and advance_compiled is not None else None
        feed = LoopFeed(Phi, X, KX, g_w, l_w, c_v, z_v, w, mode, v, A=np.ascontiguousarray(self.A),
                        b_w=np.ascontiguousarray(self.B[:, wi]))
        if fused is not None:  # the whole sample loop in one compiled call (docs/your_own_element.md)
            done = fused(feed)
            if done is not None:
                if done < N or (N and not finite(w[N - 1])):
                    j = done - 1
                    _params.finite_output(self.element, float(w[j]), float(t[j]),
                                          float(c_v @ X[j]) + z_v[j] if j else v)
                return X, w, mode, runner.state()
        w_prev, split = 0.0, compiled and advance_compiled is not None
        amend = getattr(runner, "amend", None)
        for j in range(N):
            wj = step(v)
            jumped = 0.0
            jumps = getattr(runner, "jumps", None) if j and self.nx else None
            if jumps:  # the jumps inside the step that ends here: the linear parts' step split at each
                for theta, size in jumps:
                    v = feed.split(j, (1 - theta) * h, size, split)
                    jumped += size
                if amend is not None:
                    wj = amend(v)
            if not finite(wj):
                _params.finite_output(self.element, wj, float(t[j]), v)
            w[j] = wj
            mode[j] = runner.mode
            if j + 1 < N:
                v = advance(Phi, X, KX, g_w, l_w, c_v, z_v, j, wj, wj - w_prev - jumped if j else 0.0)
            w_prev = wj
        return X, w, mode, runner.state()

    def has_memory(self) -> bool:
        """Whether the element carries a fractional memory (its state cannot be given at ``t[0]``)."""
        return bool(self.element.has_memory)

    def _check_continuable(self) -> None:
        if self.has_memory():
            raise ValueError("element_state is for elements without fractional memory (alpha 0 or 1): the history "
                             "of a fractional element before t[0] cannot be given")

    def default_step(self, t_end: float) -> float:
        """``min(t_end/2000, 0.02/max|lambda|)``: the fastest pole resolved by 50 steps per time constant.

        Examples
        --------
        >>> import control as ct
        >>> round(Loop(1 / (ct.tf("s") + 100), 1.0).default_step(10.0), 12)     # the closed-loop pole at s = -101
        0.000198019802
        """
        lam = self.fastest_rate()
        return min(t_end / 2000, 0.02 / lam if lam else math.inf)

    def dc_response(self, r: float = 1.0) -> float | None:
        """The steady output ``y`` of a linear loop for the constant reference ``r`` (its DC gain times ``r``),
        or ``None`` for a nonlinear loop or one that is not stable (no steady state to tend to).

        Examples
        --------
        >>> import control as ct
        >>> s = ct.tf("s")
        >>> round(Loop(5 / (s**2 + 0.4 * s + 4), 1.0).dc_response(), 6)    # 5/(4 + 5)
        0.555556
        """
        self._require_model("the time domain (simulation)")
        if not self.is_linear:
            return None
        ri, yi = self.IN["r"], self.OUT["y"]
        if not self.nx:
            return float(self.Dz[yi, ri] * r)
        if not np.all(np.linalg.eigvals(self.A).real < 0):
            return None
        x = np.linalg.solve(self.A, -self.B[:, ri] * r)
        return float(self.Cz[yi] @ x + self.Dz[yi, ri] * r)

    def gain_mode_poles(self) -> np.ndarray | None:
        """The poles of the loop's linear part with the element at its gain mode, or ``None`` without one.

        The element is replaced by the upper gain of its sector (:meth:`~higsym.element.Element.sector`:
        ``k_h`` for the HIGS, the output ``k_h*e`` of its gain mode), with the linear parts the sector
        declares beside it (``parallel``, closed with it) and behind it (``after``, taken at its DC
        gain: a fractional filter has no poles to add). A linear loop: its own poles. ``None`` for an
        element without a finite sector (a reset element, or none declared) and for measured parts.

        Examples
        --------
        >>> import control as ct
        >>> from higsym import HIGS
        >>> s = ct.tf("s")
        >>> np.round(np.sort_complex(Loop(1 / (s * (s + 1)), HIGS(1.0, 2.0)).gain_mode_poles()), 4)  # s^2 + s + 2
        array([-0.5-1.3229j, -0.5+1.3229j])
        """
        if self.measured:
            return None
        if self.is_linear:
            return np.linalg.eigvals(self.A) if self.nx else np.zeros(0, dtype=complex)
        sector = self.element.sector()
        if sector is None or not math.isfinite(float(sector.upper)):
            return None
        g = float(sector.upper)
        if sector.after is not None:
            g *= float(np.real(np.asarray(sector.after(np.array([0.0])), dtype=complex).ravel()[0]))
        Bw = self.B[:, self.IN["w"]]
        Cv = self.Cz[self.OUT["v"]]
        Ap, Bp, Cp, Dp, _ = as_state_space(sector.parallel if sector.parallel is not None else 0.0, "sector.parallel")
        # w = (g + D_par)*v + C_par*x_par, v = C_v*x (the element sees no feedthrough of its own output)
        top = np.hstack([self.A + (g + float(Dp[0, 0])) * np.outer(Bw, Cv), np.outer(Bw, Cp[0])])
        bottom = np.hstack([np.outer(Bp[:, 0], Cv), Ap])
        A = np.vstack([top, bottom]) if Ap.size else top
        return np.linalg.eigvals(A) if A.size else np.zeros(0, dtype=complex)

    def time_constant(self) -> float | None:
        """The loop's shortest time constant ``1/max|lambda|`` [s] over the poles of its linear part with the
        element's output held (:meth:`fastest_rate`) and at its gain mode (:meth:`gain_mode_poles`); ``None``
        when every pole is at 0. A verdict of growth needs a record of several of them (:func:`judge_record`).

        Examples
        --------
        >>> import control as ct
        >>> from higsym import HIGS
        >>> s = ct.tf("s")
        >>> round(Loop(1 / (s * (s + 1)), HIGS(1.0, 2.0)).time_constant(), 4)    # 1/sqrt(2): the gain mode's
        0.7071
        """
        self._require_model("the time domain (simulation)")
        rates = [np.abs(np.linalg.eigvals(self.A))] if self.nx else []
        gain = self.gain_mode_poles()
        if gain is not None:
            rates.append(np.abs(gain))
        rates = np.concatenate(rates) if rates else np.zeros(0)
        rho = float(np.max(rates)) if rates.size else 0.0
        return 1.0 / rho if rho > 0 and math.isfinite(rho) else None

    def _checked(self, make_signals, t_end: float, step: float | None, tol: float, refinements: int = 4,
                 steady_state: float | None = None, **options) -> LoopResponse:
        """Simulate at ``h`` and ``h/2``; halve again (up to ``refinements`` times) until every figure
        changes by less than ``tol``; return the finer run with the record in ``step_refinement``
        (warning once if it diverges)."""
        self._require_model("the time domain (simulation)")
        T = _params.check_positive_scalar("t_end", t_end)
        h = self.default_step(T) if step is None else _params.check_positive_scalar("step", step)
        # the first comparison holds the runs at h and h/2 at once: refused before either is allocated
        check_record_size(T, h, int(round(T / h)) + 1, (RECORD_FLOATS + 2 * self.nx) * 8,
                          "step" if step is not None else "the default step (Loop.default_step)", runs=3)

        def run(hh):
            count = int(round(T / hh)) + 1
            if count < 11:
                raise ValueError(f"step must be at most t_end/10 = {T / 10}; got {hh}")
            check_record_size(T, hh, count, (RECORD_FLOATS + 2 * self.nx) * 8, "the halved step", runs=1.5)
            t = np.arange(count) * hh
            res = self._simulate(t, **make_signals(t), **options)
            res.steady_state = steady_state
            return res

        fine, hf, change, converged = halve_until_converged(run, h, LoopResponse.refined_figures, tol, refinements)
        fine.step_refinement = {"step": hf, "compared_with_step": 2 * hf, "relative_change": change,
                                "tolerance": tol, "converged": converged}
        # judged again with the steady state, where known: the runs compared above were judged without it (as
        # the step halving's trust in their final values has always been), the returned record is judged with it
        fine.verdict = judge_record(fine.t, {"y": fine.y, "u": fine.u}, make_signals(fine.t), options.get("period"),
                                    time_constant=self.time_constant(), steady_state=steady_state)
        warn_if_diverging(fine, stacklevel=3)
        return fine

    def step(self, t_end: float, amplitude: float = 1.0, step: float | None = None, tol: float = 1e-3,
             steady_state: float | None = None, **options) -> LoopResponse:
        """The response to ``r = amplitude`` from ``t = 0`` (a step from rest), the step chosen by halving.

        Starting from :meth:`default_step` (or ``step``), the step is halved until halving it
        changes every figure by less than ``tol`` (at most four times); ``result.step_refinement``
        holds the steps compared, the relative changes and whether they are within ``tol``.
        ``result.verdict`` says whether the loop settled within ``t_end`` (:class:`Verdict`); a
        diverging loop warns (:class:`DivergenceWarning`) and its ``metrics()`` are NaN.
        ``steady_state``: the output the loop tends to, if known (``step_info``'s ``final_output``;
        e.g. ``amplitude`` for a loop whose integral action forces ``e = 0`` at rest): the step
        metrics are about it and ``"settled"`` needs the record to end inside its 2 % band. By
        default a linear loop's exact DC response (:meth:`dc_response`), else the last sample.

        Examples
        --------
        >>> import control as ct
        >>> s = ct.tf("s")
        >>> res = Loop(1 / (s * (s + 1)), 1.0).step(t_end=30.0)
        >>> res.verdict.state, res.step_refinement["converged"]
        ('settled', True)
        >>> Loop(1 / (s * (s + 1)), 1.0).step(t_end=3.0).verdict.state          # 3 of its time constants, 1 s
        'too short to judge'
        >>> Loop(1 / (s * (s + 1)), 1.0).step(t_end=8.0).verdict.state          # a slow approach
        'still moving'
        """
        a = float(amplitude)
        if steady_state is None:
            steady_state = self.dc_response(a) if self.is_linear else None
        else:
            steady_state = _params.check_finite_scalar("steady_state", steady_state)
        return self._checked(lambda t: {"r": np.full(t.shape, a)}, t_end, step, tol, steady_state=steady_state,
                             **options)

    def sine(self, omega: float, t_end: float, amplitude: float = 1.0, source: str = "r", step: float | None = None,
             tol: float = 1e-3, **options) -> LoopResponse:
        """The response to ``amplitude*sin(omega*t)`` in ``r`` or ``d`` (``source``); the step as in :meth:`step`.

        ``result.verdict`` judges the record against a periodic steady state (period ``2*pi/omega``):
        ``"settled"`` when the last third of the record changes from one period to the next by at
        most :data:`SETTLE_BAND` of its swing (a record shorter than three periods cannot say).

        Examples
        --------
        >>> import control as ct
        >>> from higsym import HIGS
        >>> s = ct.tf("s")
        >>> loop = Loop(1 / (s * (s + 1)), HIGS(1.0, 2.0), pre=2.0)
        >>> loop.sine(1.0, 90.0, source="d").verdict.state, loop.sine(1.0, 30.0, source="d").verdict.state
        ('settled', 'still moving')
        """
        w = _params.check_positive_scalar("omega", omega)
        _params.check_choice("source", source, ("r", "d"))
        a = _params.check_finite_scalar("amplitude", amplitude)
        return self._checked(lambda t: {source: a * np.sin(w * t)}, t_end, step, tol, period=2 * math.pi / w,
                             **options)



def hosidf_frd(element, omega: Any, n: int = 1):
    """The n-th HOSIDF ``N_n(omega)`` of an element as a ``control.FrequencyResponseData`` (n = 1: the DF).

    Examples
    --------
    >>> from higsym import HIGS
    >>> frd = hosidf_frd(HIGS(), np.logspace(-1, 2, 5))
    >>> frd.ninputs, frd.noutputs
    (1, 1)
    """
    return frequency_response(as_element(element), omega, n).to_frd(n)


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
    >>> round(loop.step(t_end=0.05).overshoot, 1)
    47.6
    """
    s = control().tf("s")
    K_p, w_d, w_t, w_i = omega_c**2 / 1.8, omega_c / 1.8, 1.8 * omega_c, omega_c / 10
    lag = K_p / (1 + s / w_t)
    pd = 1 + s / w_d if omega_f is None else (1 + s / w_d) / (1 + s / _params.check_positive_scalar("omega_f", omega_f))
    H = GeneralizedHIGS(alpha, k_h=k_h, omega_r=omega_r)
    return Loop(plant=1 / s**2, element=H, pre=pd, post=lag * w_i * (1 + omega_r / s), parallel=lag)


__all__ = ["Loop", "LoopResponse", "CircleCriterion", "DivergenceWarning", "Verdict", "judge_record",
           "warn_if_diverging", "SETTLE_BAND", "GROWTH_FACTOR", "GROWTH_FLOOR", "VERDICTS", "as_element",
           "circle_criterion", "hosidf_frd", "linear_states", "pid_loop", "COMPILED", "HOLDS",
           "halve_until_converged", "relative_change", "rise_time", "settling_time"]
__all__ += ["BETWEEN", "DEFAULT_SAMPLES", "HarmonicsNotCovered"]
