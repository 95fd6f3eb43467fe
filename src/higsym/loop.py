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
import warnings
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from scipy.linalg import expm
from scipy.optimize import minimize_scalar

from . import _params, orbits
from ._plotting import new_axes
from .architectures import GeneralizedHIGS
from .element import check_element
from .frd import ModelNeeded, check_frd, coarse_near, is_frd, refuse_time_domain, winding_number
from .linear import LinearElement, as_state_space, control, describe, evaluate, evaluate_with_error, is_linear_part
from .orbits.system import LinearSystem
from .response import frequency_response
from .timedomain.blocks import LoopFeed, feedback
from .timedomain.memory import MEMORIES

try:  # the linear loop's recurrence compiled (higsym[fast]); numpy otherwise
    import numba
except ImportError:  # pragma: no cover - the test extra installs numba
    numba = None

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


# --- the verdict: settled, still moving, diverging ----------------------------------------------

#: the settling band: "settled" when the last third of the record moves less than this fraction of the scale
SETTLE_BAND = 0.02
#: "diverging" when the envelope of the last third is more than this factor above the middle third's
GROWTH_FACTOR = 1.25
#: below this fraction of the record's scale the growth test is not made (round-off, not the loop)
GROWTH_FLOOR = 1e-8
#: with a period: a change over a period below this fraction of the last third's swing is the integration's
#: own (a record started on an orbit drifts to the discretized orbit by that much), not a growing envelope
PERIODIC_GROWTH_FLOOR = 1e-6
#: a record judged against the loop's time constant (``time_constant`` of :func:`judge_record`) must span at
#: least this many of them to be called diverging or still moving: the response from rest grows like a power
#: of ``t`` for a few time constants, which the thirds' envelopes cannot tell from an exponential
MIN_TIME_CONSTANTS = 5.0
VERDICTS = ("settled", "still moving", "diverging", "driven", "too short to judge")
#: the figures the step halving compares (:meth:`LoopResponse.refined_figures`)
REFINED = ("overshoot_pct", "rise_time_s", "settling_time_s", "peak_control", "rms_control", "rms_error", "max_error")
#: the figures of :data:`REFINED` that are about the final value
STEP_FIGURES = ("overshoot_pct", "rise_time_s", "settling_time_s")


class DivergenceWarning(RuntimeWarning):
    """A simulated loop's record grows: its metrics are not results (:class:`Verdict`).

    Examples
    --------
    >>> issubclass(DivergenceWarning, RuntimeWarning)
    True
    """


@dataclass(frozen=True)
class Verdict:
    """What a simulated record says about the loop at its horizon (:func:`judge_record`).

    ``state`` is one of :data:`VERDICTS`: ``"settled"`` (the last third of the record moves
    less than :data:`SETTLE_BAND` of the signal's scale: for constant inputs its range against
    the whole record's range, for a periodic input its change over one period against its swing),
    ``"diverging"`` (the envelope grew by more than :data:`GROWTH_FACTOR` from the middle third
    to the last, or the record is not finite), ``"still moving"`` (neither: not settled at the
    horizon, a slow transient or a sustained oscillation), ``"driven"`` (the inputs still vary
    and no period was given: only divergence is judged), ``"too short to judge"`` (a record judged
    against the loop's time constant that spans fewer than :data:`MIN_TIME_CONSTANTS` of them and
    has not settled: growth from rest over so short a record is not evidence of divergence; its
    metrics are kept and ``detail`` says why). ``rate`` [1/s] is the envelope's growth
    rate ``ln(growth)/(T/3)`` (negative: decaying), ``growth`` the envelope's ratio last/middle
    third, ``residual`` the last third's motion over the scale, ``signal`` the signal that decided.

    Examples
    --------
    >>> t = np.linspace(0, 30, 3001)
    >>> v = judge_record(t, {"y": np.exp(0.2 * t) * np.sin(t)})
    >>> v.state, round(v.rate, 2)
    ('diverging', 0.2)
    """

    state: str
    rate: float
    growth: float
    residual: float
    signal: str
    basis: str
    detail: str = ""

    @property
    def diverging(self) -> bool:
        """Whether the record grows."""
        return self.state == "diverging"

    @property
    def settled(self) -> bool:
        """Whether the record settled (to a constant, or to a periodic steady state)."""
        return self.state == "settled"

    def __str__(self) -> str:
        return f"{self.state}: {self.detail}" if self.detail else self.state


def _one_signal(name, t, x, mid, last, third, period, own):
    """``(state, rate, growth, residual, detail)`` for one signal (see :func:`judge_record`)."""
    if not np.all(np.isfinite(x)):
        bad = float(t[int(np.argmax(~np.isfinite(x)))])
        return "diverging", math.inf, math.inf, math.inf, f"{name} is not finite from t = {bad:.4g} s"
    with np.errstate(all="ignore"):
        scale = float(np.ptp(x))
        pieces = np.array_split(np.flatnonzero(mid | last), 4)  # the last two thirds in quarters
        if period is not None and t[mid][0] - t[0] >= period:  # period-to-period change
            change = np.abs(x - np.interp(t - period, t, x))
            e2, e3 = float(np.max(change[mid])), float(np.max(change[last]))
            steady = [float(np.max(change[p])) for p in pieces]
            scale = float(np.ptp(x[last]))
            what = "its change over a period"
        else:  # the range of each third (an oscillation's envelope, a monotone drift's extent)
            e2, e3 = float(np.ptp(x[mid])), float(np.ptp(x[last]))
            steady = [float(np.ptp(x[p])) for p in pieces]
            what = "its range"
        # growth that is an envelope's: every quarter's above the one before, or the last quarter's the
        # largest with the signal turning at least twice (a slow oscillation's flank, longer than the
        # record's thirds, can grow from a turning point: not divergence)
        signs = []
        for p in pieces:  # each quarter on 50 samples, steps below 1e-3 of its range ignored
            sub = x[p[np.linspace(0, p.size - 1, min(p.size, 50)).astype(int)]]
            d = np.diff(sub)
            signs.append(np.sign(d[np.abs(d) > 1e-3 * float(np.ptp(sub))]))
        signs = np.concatenate(signs)
        turns = int(np.count_nonzero(signs[1:] != signs[:-1]))
        monotone = all(b > a for a, b in zip(steady, steady[1:])) or (steady[-1] > max(steady[:-1]) and turns >= 2)
        growth = (e3 / e2 if e2 > 0 else (math.inf if e3 > 0 else math.nan)) / own
        rate = float(math.log(growth) / third) if 0 < growth < math.inf else (math.inf if growth > 0 else math.nan)
        residual = e3 / scale if scale > 0 else 0.0
        # the envelope's growth rate fitted to the four quarters (log-linear least squares): a divergence is an
        # exponential, so the fit must grow by GROWTH_FACTOR over the last two thirds too, not only their ends
        centres = np.array([float(np.mean(t[p])) for p in pieces])
        logs = np.log(np.maximum(np.array(steady), 1e-300))
        fitted = float(np.polyfit(centres - centres[0], logs, 1)[0]) if np.all(np.isfinite(logs)) else math.nan
        fitted_growth = math.exp(fitted * 2 * third) if math.isfinite(fitted) else math.nan
    floor = GROWTH_FLOOR * float(np.max(np.abs(x)))
    if period is not None and t[mid][0] - t[0] >= period:
        floor = max(floor, PERIODIC_GROWTH_FLOOR * scale)
    if e3 > floor and growth > GROWTH_FACTOR and monotone and fitted_growth > GROWTH_FACTOR:
        return ("diverging", rate, growth, residual,
                f"{name} grows: {what} x{growth:.3g} from the middle to the last third (rate {rate:.3g}/s)")
    if own != 1.0 or math.isinf(own):
        return "driven", rate, growth, residual, f"{name}: the inputs still vary; no growth beyond theirs"
    if residual <= SETTLE_BAND:
        return "settled", rate, growth, residual, f"{name}: {what} in the last third is {residual:.2g} of its scale"
    hint = "" if growth <= 1 else (
        "; growing, but " + (f"by less than x{GROWTH_FACTOR:g}" if growth <= GROWTH_FACTOR else "not steadily")
        + ": a longer horizon tells a limit cycle or a slow oscillation from divergence")
    return ("still moving", rate, growth, residual,
            f"{name} has not settled: {what} in the last third is {residual:.2g} of its scale (band {SETTLE_BAND:g}); "
            f"its envelope x{growth:.3g} from the middle third (rate {rate:.3g}/s){hint}")


def judge_record(t: np.ndarray, signals: dict, inputs: dict | None = None, period: float | None = None,
                 time_constant: float | None = None, steady_state: float | None = None) -> Verdict:
    """The :class:`Verdict` of a record: ``signals`` (name to array on ``t``) under ``inputs``.

    The record's middle and last thirds are compared, signal by signal. Constant inputs over the
    last two thirds (or none): each third's range is the envelope; ``"settled"`` when the last
    third's range is at most :data:`SETTLE_BAND` of the whole record's range. A ``period``
    (a periodic input; at least a third of the record): the envelope is the largest change over
    one period, ``|x(t) - x(t - P)|``; ``"settled"`` (periodic) when the last third's is at most
    :data:`SETTLE_BAND` of the last third's swing. ``"diverging"`` when a signal is not finite
    or its envelope grew by more than :data:`GROWTH_FACTOR` from the middle third to the last
    (above round-off, :data:`GROWTH_FLOOR`; with a period, above :data:`PERIODIC_GROWTH_FLOOR` of the
    swing) as an envelope grows: over the last two thirds in
    quarters, each quarter's above the one before, or the last quarter's the largest with the
    signal turning at least twice (a slow oscillation's flank, longer than the thirds, grows from
    a turning point and is not called diverging). A diverging signal decides, else the least
    settled one. Inputs that vary over the last two thirds with no period given: ``"driven"`` unless
    diverging, their own growth of range divided out of the signals'. A diverging envelope must
    also grow as an exponential does: the growth rate fitted (log-linear) to the four quarters'
    envelopes gives at least :data:`GROWTH_FACTOR` over the last two thirds.

    ``time_constant`` [s] (:meth:`Loop.time_constant`: the inverse of the fastest rate of the
    loop's linear part): a record that spans fewer than :data:`MIN_TIME_CONSTANTS` of it and is
    not settled is ``"too short to judge"`` (a response from rest grows like a power of ``t`` for
    the first few time constants, which looks like divergence to the envelopes); a record that
    is not finite is diverging whatever its length. ``steady_state``: the value ``y`` tends to, where
    known (a linear loop's DC response; a loop whose integral action forces ``e = 0`` at every
    equilibrium: the reference); a record whose last ``y`` is outside the :data:`SETTLE_BAND`
    about it has not settled (``"still moving"``), however little its last third moves (a
    fractional element's slow algebraic tail moves little over the record and far after it).

    Examples
    --------
    >>> t = np.linspace(0, 20, 2001)
    >>> judge_record(t, {"y": 1 - np.exp(-t)}).state, judge_record(t, {"y": 1 - np.exp(-0.1 * t)}).state
    ('settled', 'still moving')
    >>> judge_record(t, {"y": np.sin(2 * t) + np.exp(-t)}, period=np.pi).state   # periodic at the end
    'settled'
    >>> judge_record(t, {"y": t**3}).state, judge_record(t, {"y": t**3}, time_constant=10.0).state
    ('diverging', 'too short to judge')
    """
    t = np.asarray(t, dtype=float)
    if not signals:
        raise ValueError("judge_record needs at least one signal")
    if t.size < 9:
        return Verdict("still moving", math.nan, math.nan, math.nan, "", "too short", f"{t.size} samples: too few")
    third = (t[-1] - t[0]) / 3
    mid = (t >= t[0] + third) & (t < t[0] + 2 * third)
    last = t >= t[0] + 2 * third
    own, varying = 1.0, []
    for name, u in (inputs or {}).items():
        u = np.asarray(u, dtype=float)
        if np.ptp(u[mid | last]) > 1e-12 * max(1.0, float(np.max(np.abs(u)))):
            varying.append(name)
            if period is None:
                pm, pl = float(np.ptp(u[mid])), float(np.ptp(u[last]))
                own = max(own, pl / pm if pm > 0 else math.inf, 1.0 + 1e-12)
    basis = (f"period {period:.4g} s" if period is not None else
             "inputs varying (" + ", ".join(varying) + ")" if varying else "constant inputs")
    judged = [(*_one_signal(name, t, np.asarray(x, dtype=float), mid, last, third, period, own), name)
              for name, x in signals.items()]
    rank = {"diverging": 3, "still moving": 2, "driven": 1, "settled": 0}
    state, rate, growth, residual, detail, name = max(
        judged, key=lambda j: (rank[j[0]], j[1] if not math.isnan(j[1]) else -math.inf))
    if state == "settled" and steady_state is not None and "y" in signals and steady_state:
        y_end = float(np.asarray(signals["y"], dtype=float)[-1])
        off = abs(y_end - steady_state) / abs(steady_state)
        if off > SETTLE_BAND:
            state, name = "still moving", "y"
            detail = (f"y ends {off:.2g} of the steady state {steady_state:.6g} away from it (band {SETTLE_BAND:g}), "
                      f"though its last third moves little ({detail}): a slow tail")
    if time_constant is not None and state in ("diverging", "still moving") and math.isfinite(growth):
        tau = float(time_constant)
        span = float(t[-1] - t[0])
        if span < MIN_TIME_CONSTANTS * tau:
            detail = (f"the record spans {span:.4g} s, {span / tau:.3g} of the loop's time constants (tau = "
                      f"{tau:.4g} s) and at least {MIN_TIME_CONSTANTS:g} are needed to judge growth from rest; "
                      f"run to t_end >= {MIN_TIME_CONSTANTS * tau:.4g} s ({detail})")
            state = "too short to judge"
    return Verdict(state, rate, growth, residual, name, basis, detail)


def warn_if_diverging(response: LoopResponse, stacklevel: int = 2) -> None:
    """Warn (:class:`DivergenceWarning`) when ``response.verdict`` is diverging.

    Examples
    --------
    >>> import warnings
    >>> t = np.linspace(0, 30, 3001)
    >>> r = LoopResponse(t, *(np.zeros_like(t),) * 6, mode=np.ones(t.size), verdict=judge_record(t, {"y": np.exp(t)}))
    >>> with warnings.catch_warnings(record=True) as caught:
    ...     warnings.simplefilter("always")
    ...     warn_if_diverging(r)
    >>> caught[0].category.__name__
    'DivergenceWarning'
    """
    v = response.verdict
    if v is not None and v.diverging:
        warnings.warn(f"the loop diverges ({v.detail}); its metrics are not results (NaN in metrics())",
                      DivergenceWarning, stacklevel=stacklevel + 1)


# --- the loop's response -------------------------------------------------------------------------

@dataclass
class LoopResponse:
    """A simulated loop (:meth:`Loop.simulate`, :meth:`Loop.step`, :meth:`Loop.sine`, and
    :func:`higsym.closedloop.step_response`): signals on ``t``, the element's mode, and metrics.

    ``u`` is the plant input from the controller (without ``d``), ``v`` and ``w`` the element's
    input and output. The step metrics are properties with the definitions of python-control's
    ``step_info`` (and MATLAB's ``stepinfo``), all about the final value ``final``: the loop's
    ``steady_state`` where it is known (:meth:`Loop.step` of a linear loop: its exact DC response,
    as ``step_info`` takes a system's ``dcgain()``; the paper's PID loop: the reference, which its
    integrator enforces), else the record's last output (as ``step_info`` on data): ``overshoot`` and
    ``undershoot`` in percent of it, ``rise_time`` from 10 % to 90 % of it, ``settling_time``
    into the 2 % band about it for good, ``peak`` (``max|y|``) and ``peak_time``;
    ``tracking_error`` is the reference's last value minus ``final`` (what a loop without
    integral action, or an element stuck in a gain mode, leaves); ``peak_control`` is ``max|u|``.
    :meth:`figures` collects them with the RMS figures; :meth:`metrics` adds the verdict (NaN
    figures where the loop diverges).

    ``verdict`` (a :class:`Verdict`, from :func:`judge_record` on ``y`` and ``u``): ``"settled"``,
    ``"still moving"`` (at the horizon), ``"diverging"`` (with the envelope's growth rate in
    1/s; :meth:`Loop.simulate`, :meth:`Loop.step` and :meth:`Loop.sine` also warn,
    :class:`DivergenceWarning`) or ``"driven"`` (inputs varying with no period given). It is in
    the ``repr``. ``step_refinement`` (:meth:`Loop.step`, :meth:`Loop.sine`) is the record of the
    step halving: the steps compared, the metrics' relative changes, and whether they are within
    the tolerance (``"converged"``: the time step, not the loop). ``info`` says what was
    simulated (for the paper's PID loop: ``alpha``, ``variant``).

    Examples
    --------
    >>> import control as ct
    >>> from higsym import HIGS
    >>> s = ct.tf("s")
    >>> r = Loop(1 / (s * (s + 1)), HIGS(1, 2), pre=2.0).step(t_end=40.0)
    >>> round(r.overshoot, 1), bool(abs(r.tracking_error) < 1e-3), r.verdict.state
    (58.3, True, 'settled')
    """

    t: np.ndarray
    r: np.ndarray
    y: np.ndarray
    u: np.ndarray
    e: np.ndarray
    v: np.ndarray
    w: np.ndarray
    mode: np.ndarray = field(repr=False)
    step: float = 0.0
    step_refinement: dict | None = None
    final_state: tuple | None = field(default=None, repr=False)  # (x, element state) at t[-1]
    info: dict = field(default_factory=dict)
    verdict: Verdict | None = None
    steady_state: float | None = None

    def __repr__(self) -> str:
        span = f"t = {self.t[0]:g} to {self.t[-1]:g} s, {self.t.size} samples" if self.t.size else "no samples"
        verdict = str(self.verdict) if self.verdict is not None else "not judged"
        info = f", info={self.info}" if self.info else ""
        return f"LoopResponse({span}, step {self.step:.3g} s; {verdict}{info})"

    @property
    def final(self) -> float:
        """The final value the step metrics refer to: ``steady_state`` where known (``step_info``'s
        ``dcgain()`` of a system, or its ``final_output``), else the record's last output
        (``step_info``'s final value of a time series)."""
        return float(self.steady_state) if self.steady_state is not None else float(self.y[-1])

    @property
    def reference(self) -> float:
        """The reference's last value."""
        return float(self.r[-1])

    @property
    def tracking_error(self) -> float:
        """The reference's last value minus the final value (0 for a loop that tracks the step)."""
        return self.reference - self.final

    @property
    def overshoot(self) -> float:
        """Percent by which ``y`` exceeds the final value on its side (``step_info``'s ``Overshoot``;
        0 if it never does, NaN for a final value 0)."""
        f = self.final
        if not f or not math.isfinite(f):
            return math.nan
        with np.errstate(over="ignore", invalid="ignore"):
            over = float(np.max(math.copysign(1.0, f) * self.y)) - abs(f)
        return 100.0 * over / abs(f) if over > 0 else 0.0

    @property
    def undershoot(self) -> float:
        """Percent of the final value by which ``y`` goes to the other side of 0 (``step_info``'s
        ``Undershoot``; 0 if it never does, NaN for a final value 0)."""
        f = self.final
        if not f or not math.isfinite(f):
            return math.nan
        low = float(np.min(math.copysign(1.0, f) * self.y))
        return -100.0 * low / abs(f) if low < 0 else 0.0

    @property
    def rise_time(self) -> float:
        """From 10 % to 90 % of the final value, interpolated between samples."""
        return rise_time(self.t, self.y, self.final)

    @property
    def settling_time(self) -> float:
        """The time after which ``|y - final| <= 0.02*|final|`` for good, interpolated (``step_info``'s
        ``SettlingTime``; NaN for a final value 0)."""
        return settling_time(self.t, self.y, self.final)

    @property
    def peak(self) -> float:
        """``max|y|`` (``step_info``'s ``Peak``)."""
        return float(np.max(np.abs(self.y)))

    @property
    def peak_time(self) -> float:
        """The first time ``|y|`` is at its peak (``step_info``'s ``PeakTime``)."""
        return float(self.t[int(np.argmax(np.abs(self.y)))])

    @property
    def peak_control(self) -> float:
        """``max |u|``."""
        return float(np.max(np.abs(self.u)))

    def _step_like(self) -> bool:
        """Whether the record is a step response (constant inputs: :meth:`Loop.sine`'s and driven records are not)."""
        return self.verdict is None or self.verdict.basis in ("constant inputs", "too short")

    def figures(self, window: tuple[float, float] | None = None) -> dict:
        """The record's numbers, whatever the verdict: the step metrics about the final value (overshoot and
        undershoot [%], rise and settling time [s], peak and peak time, the final value and the tracking
        error; NaN for a record that is not a step response, with a period or varying inputs), peak and RMS
        control, RMS and max error in ``window``.

        Examples
        --------
        >>> t = np.linspace(0, 1, 11)
        >>> r = LoopResponse(t, np.ones(11), t, t, 1 - t, 1 - t, 0 * t, mode=np.ones(11))
        >>> r.figures()["max_error"], r.figures()["final_value"], r.figures()["tracking_error"]
        (1.0, 1.0, 0.0)
        """
        sel = slice(None) if window is None else (self.t >= window[0]) & (self.t <= window[1])
        err = self.e[sel]
        te = self.t[sel]
        with np.errstate(over="ignore", invalid="ignore"):
            rms = lambda x, tt: float(np.sqrt(np.trapezoid(x**2, tt) / (tt[-1] - tt[0])))  # noqa: E731
            step = {"overshoot_pct": self.overshoot, "undershoot_pct": self.undershoot,
                    "rise_time_s": self.rise_time, "settling_time_s": self.settling_time, "peak": self.peak,
                    "peak_time_s": self.peak_time, "final_value": self.final, "tracking_error": self.tracking_error}
            if not self._step_like():
                step = dict.fromkeys(step, math.nan)
            return {**step, "peak_control": self.peak_control, "rms_control": rms(self.u, self.t),
                    "rms_error": rms(err, te), "max_error": float(np.max(np.abs(err)))}

    def refined_figures(self) -> dict:
        """The figures the step halving compares (:meth:`Loop.step`): peak and RMS control, RMS and max error,
        and, where the final value is the loop's (``steady_state`` known, or the record settled),
        overshoot, rise and settling time. (The step metrics about the last sample of a record that is
        still moving follow that sample's phase, not the time step's resolution; undershoot, the tracking
        error and the peak time are left out: the first two are 0 or rounding for most loops, where a
        relative change means nothing, and the peak time jumps between two nearly equal peaks.)

        Examples
        --------
        >>> t = np.linspace(0, 1, 11)
        >>> sorted(LoopResponse(t, np.ones(11), t, t, 1 - t, 1 - t, 0 * t, mode=np.ones(11)).refined_figures())[:2]
        ['max_error', 'overshoot_pct']
        """
        f = self.figures()
        trusted = self.steady_state is not None or self.verdict is None or self.verdict.settled
        return {k: f[k] for k in REFINED if trusted or k not in STEP_FIGURES}

    def metrics(self, window: tuple[float, float] | None = None) -> dict:
        """:meth:`figures` with the verdict: ``"verdict"`` (the state), ``"verdict_rate_per_s"`` (the
        envelope's growth rate) and ``"verdict_note"`` (its detail); every figure NaN when the loop
        diverges (they are not results then); kept for every other state (``"too short to judge"``
        and ``"still moving"``: the record's numbers, not the loop's steady ones).

        Examples
        --------
        >>> t = np.linspace(0, 30, 3001)
        >>> y = np.exp(0.5 * t)
        >>> r = LoopResponse(t, np.ones(t.size), y, y, 1 - y, 1 - y, 0 * t, mode=np.ones(t.size),
        ...                  verdict=judge_record(t, {"y": y}))
        >>> m = r.metrics()
        >>> m["verdict"], round(m["verdict_rate_per_s"], 2), m["overshoot_pct"]
        ('diverging', 0.5, nan)
        """
        out = self.figures(window)
        v = self.verdict
        if v is not None and v.diverging:
            out = dict.fromkeys(out, math.nan)
        out["verdict"] = v.state if v is not None else None
        out["verdict_rate_per_s"] = v.rate if v is not None else math.nan
        out["verdict_note"] = v.detail if v is not None else ""
        return out

    def plot(self, ax=None) -> np.ndarray:
        """Output and reference, control effort, and the element's mode against time (three Axes)."""
        a0, a1, a2 = axes = new_axes(ax, 3, figsize=(7, 6), sharex=True, gridspec_kw={"height_ratios": [3, 2, 1]})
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
        change = {key: relative_change(m1[key], m2[key]) for key in m1 if key in m2}  # the figures both compare
        converged = all(c <= tol for c in change.values())
        if converged or k == refinements:
            break
        coarse, h = fine, h / 2
    return fine, h / 2, change, converged


#: floats a simulated loop holds per sample beside its linear parts' states (inputs, slopes, signals, outputs)
RECORD_FLOATS = 32
#: the largest record :meth:`Loop.step`, :meth:`Loop.sine` and :meth:`higsym.discrete.SampledLoop.step` allocate
MAX_RECORD_BYTES = 4 * 2**30


def check_record_size(t_end: float, step: float, samples: int, bytes_per_sample: int, what: str = "step",
                      runs: float = 1.0) -> None:
    """Refuse a simulation whose record would need more than :data:`MAX_RECORD_BYTES`, before allocating it.

    Examples
    --------
    >>> check_record_size(10.0, 0.01, 1001, 8 * 32)
    >>> check_record_size(1e9, 0.02, 5 * 10**10, 8 * 32)  # doctest: +NORMALIZE_WHITESPACE
    Traceback (most recent call last):
    ...
    ValueError: t_end = 1e+09 s at step = 0.02 s needs 5e+10 samples, about 1.19e+04 GiB
    (the limit is 4 GiB, MAX_RECORD_BYTES): shorten t_end or lengthen step

    ``runs``: how many such records are held at once (1.5 when the halving compares a run with one at
    half its step, ``3`` for the first comparison, counted at the first step).
    """
    need = float(samples) * bytes_per_sample * runs
    if need > MAX_RECORD_BYTES:
        held = " for the runs at it and at half of it" if runs > 1 else ""
        raise ValueError(f"t_end = {t_end:.6g} s at {what} = {step:.6g} s needs {float(samples):.3g} samples, about "
                         f"{need / 2**30:.3g} GiB{held} (the limit is {MAX_RECORD_BYTES / 2**30:g} GiB, "
                         f"MAX_RECORD_BYTES): shorten t_end or lengthen step")


def _crossing(t, y, level):
    i = int(np.argmax(y >= level))
    if y[i] < level:
        return math.inf
    if i == 0:
        return float(t[0])
    return float(t[i - 1] + (t[i] - t[i - 1]) * (level - y[i - 1]) / (y[i] - y[i - 1]))


def rise_time(t: np.ndarray, y: np.ndarray, final: float) -> float:
    """From 10 % to 90 % of ``final``, interpolated between samples (NaN for ``final = 0``): ``step_info``'s
    ``RiseTime``, whose first samples at or beyond each level this interpolates between.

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
    """Last time ``|y - final| > band*|final|``, interpolated (``step_info``'s ``SettlingTime``, which
    is the first sample after it); ``inf`` if ``y`` is outside the band at the end (it never is
    when ``final`` is the record's last value), NaN for ``final = 0``.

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


#: the last discretizations (:func:`_discretize`): ``expm``'s matrix, by the matrices' bytes and the step
_DISCRETIZED: dict = {}


def _discretize(A: np.ndarray, B: np.ndarray, h: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(Phi, Gamma, Lambda)``: ``x+ = Phi x + Gamma u_j + Lambda s_j`` for ``u = u_j + (t - t_j)*s_j``.

    The matrix exponential is kept for the 32 matrices and steps used last (a step study, both
    variants and every element in the same linear parts ask for it again); each call returns views
    of a fresh copy, laid out as without the cache."""
    n, m = A.shape[0], B.shape[1]
    key = (A.shape, B.shape, A.tobytes(), B.tobytes(), float(h))
    E = _DISCRETIZED.get(key)
    if E is None:
        M = np.zeros((n + 2 * m, n + 2 * m))
        M[:n, :n], M[:n, n:n + m], M[n:n + m, n + m:] = A * h, B * h, np.eye(m)
        E = expm(M)
        if len(_DISCRETIZED) >= 32:
            _DISCRETIZED.pop(next(iter(_DISCRETIZED)))
        _DISCRETIZED[key] = E
    E = E.copy()
    return E[:n, :n], E[:n, n:n + m], E[:n, n + m:] * h




#: rows per product in :func:`_rows_matmul`
_ROWS = 1024


def _rows_matmul(a: np.ndarray, B: np.ndarray) -> np.ndarray:
    """``a @ B`` for a long, narrow ``a``, in blocks of :data:`_ROWS` rows: the same numbers as one product (each
    row's sums are BLAS's either way), without the threads BLAS starts for the whole array, which on this
    kind of product spin for 5-10 times the arithmetic's CPU time."""
    out = np.empty((a.shape[0], B.shape[1]))
    for i in range(0, a.shape[0], _ROWS):
        np.matmul(a[i:i + _ROWS], B, out=out[i:i + _ROWS])
    return out


def _linear_states_python(Phi: np.ndarray, x0: np.ndarray, U: np.ndarray) -> np.ndarray:
    """``X[j]``, the state at sample ``j`` of ``x[j+1] = Phi x[j] + U[j]`` from ``x0`` (the linear loop)."""
    N = U.shape[0]
    X = np.empty((N, x0.size))
    x = x0.copy()
    for j in range(N):
        X[j] = x
        if j + 1 < N:
            x = Phi @ x + U[j]
    return X


def _advance_python(Phi, X, KX, g_w, l_w, c_v, z_v, j, w, dw):
    """``X[j+1] = Phi X[j] + KX[j] + g_w*w + l_w*dw``; returns the element's next input ``c_v X[j+1] + z_v[j+1]``."""
    x = Phi @ X[j] + KX[j] + g_w * w + l_w * dw
    X[j + 1] = x
    return float(c_v @ x) + z_v[j + 1]


if numba is not None:
    _linear_states_compiled = numba.njit(cache=True)(_linear_states_python)
    _advance_compiled = feedback  # the fused loop's own update (compiled), the same arithmetic
else:  # pragma: no cover - the test extra installs numba
    _linear_states_compiled = _advance_compiled = None

#: whether the loop's linear update runs compiled by default (numba installed)
COMPILED = numba is not None


def linear_states(Phi: np.ndarray, x0: np.ndarray, U: np.ndarray, compiled: bool = True) -> np.ndarray:
    """The linear loop's states on every sample, compiled (numba) where available and ``compiled``.

    Examples
    --------
    >>> X = linear_states(np.array([[0.5]]), np.array([1.0]), np.zeros((4, 1)))
    >>> X.ravel().tolist()
    [1.0, 0.5, 0.25, 0.125]
    """
    if compiled and _linear_states_compiled is not None and x0.size:
        return _linear_states_compiled(np.ascontiguousarray(Phi), np.ascontiguousarray(x0), np.ascontiguousarray(U))
    return _linear_states_python(Phi, x0, U)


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
        if is_linear_part(element) and not is_frd(element):  # before the wrapper does any algebra with it
            _params.check_finite_part("element", element)
        self.element = as_element(element)
        parts = {"plant": plant, "pre": 1.0 if pre is None else pre, "post": 1.0 if post is None else post,
                 "parallel": 0.0 if parallel is None else parallel}
        #: the parts given as measured data (FRD): the loop answers in the frequency domain only
        self.measured = tuple(name for name, part in parts.items() if is_frd(part))
        for name, part in parts.items():  # a NaN or inf coefficient, named by its place (before any algebra)
            if not is_frd(part):
                _params.check_finite_part(name, part)
        for name in self.measured:  # checked, and named after their place in the loop (in every error message)
            w, G = check_frd(parts[name], name)
            parts[name] = control().frd(G, w, name=name)
        self.plant, self.pre, self.post, self.parallel = (parts[k] for k in ("plant", "pre", "post", "parallel"))
        self.linear_element = self.element.linear_part()
        if self.linear_element is not None and is_frd(self.linear_element):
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
            out[k] = _relative(value, error)
        G, bound = _seen_with_error(self, ns * w)
        out["G"] = _relative(G, bound)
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
        (:func:`_measured_samples`: at most 2048, as for models, and ``samples/2`` harmonics of the
        highest ``omega`` inside the data), ``n_max`` clipped to ``samples/4`` with it; each frequency's
        ``notes`` entry names the highest harmonic covered, the estimated share of the rest
        (:func:`_uncovered_share`) and the interpolation's bound on ``G`` at the harmonics (or where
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
        samples, auto, top = _measured_samples(self, float(np.max(w)), samples)
        if auto and isinstance(n_max, (int, np.integer)) and not isinstance(n_max, bool) and n_max > samples // 4:
            n_max = samples // 4  # the highest harmonic a balance with these samples reports
        _params.check_integer("n_max", n_max, 1, samples // 4)

        def note(found, x: float) -> str:
            share = _uncovered_share(found, samples)
            return (f"harmonics up to k = {samples // 2} of omega (k*omega <= {samples // 2 * x:.6g} rad/s; "
                    f"the data reach {top:.6g} rad/s) in the balance; the harmonics above n = "
                    f"{samples // 4} hold an estimated {share:.2g} of the error's RMS (the top octave's "
                    "share: it bounds the rest if |S_n| falls at least as 1/n beyond); "
                    + _harmonics_bound(self, x, samples))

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
        Phi, Gam, Lam = _discretize(self.A, self.B, h)
        Cz, Dz = self.Cz, self.Dz
        if element_state is not None:
            self._check_continuable()
            impulse = 0.0
        else:  # the impulse k_d*(r0 - noise0)*delta in v: a jump of the linear states behind it
            impulse = self.k_d * (sig["r"][0] - sig["noise"][0])
            x = x + self.B[:, IN["rdot"]] * sig["r"][0] + self.B[:, IN["noisedot"]] * sig["noise"][0]
        # what the known signals contribute, for every sample at once (w enters below)
        known_z = _rows_matmul(inputs, Dz.T)
        known_x = _rows_matmul(inputs, Gam.T) + _rows_matmul(slopes, Lam.T)
        mode = np.ones(N, dtype=np.int8)
        if self.is_linear:
            X = linear_states(Phi, x, known_x, compiled)
            out = _rows_matmul(X, Cz.T) + known_z
            state = {}
        else:
            X, w, mode, state = self._run_element(t, x, h, N, Phi, Gam, Lam, known_z, known_x, variant, memory, hold,
                                                  impulse, element_state, compiled)
            out = _rows_matmul(X, Cz.T) + known_z + np.outer(w, Dz[:, IN["w"]])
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
        advance = _advance_compiled if compiled and _advance_compiled is not None else _advance_python
        w = np.empty(N)
        mode = np.empty(N, dtype=np.int8)
        step, finite = runner.step, math.isfinite
        v = float(c_v @ x) + z_v[0]
        fused = getattr(runner, "run_loop", None) if compiled and _advance_compiled is not None else None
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
        w_prev, split = 0.0, compiled and _advance_compiled is not None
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
        # judged again against the loop's own time constant: growth from rest over a few of them is no divergence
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



class HarmonicsNotCovered(UserWarning):
    """A measured loop's harmonic balance took fewer harmonics than the default, the data ending below them.

    Examples
    --------
    >>> issubclass(HarmonicsNotCovered, UserWarning)
    True
    """


#: the model's default number of samples per period in the harmonic balance
DEFAULT_SAMPLES = 2048


def _measured_samples(loop: Loop, omega: float, samples) -> tuple[int, bool, float]:
    """``(samples, chosen, top)``: the harmonic balance's samples per period for the measured loop at ``omega``.

    The balance needs every part at ``k*omega`` for ``k = 1 .. samples/2``; ``top`` is the highest
    frequency every measured part covers. ``samples=None`` takes the largest multiple of 4 up to
    :data:`DEFAULT_SAMPLES` with ``samples/2*omega <= top`` (``chosen`` True); a given ``samples`` is
    checked against ``top``, and either is refused below 64 with the options that answer.
    """
    tops = [float(np.asarray(getattr(loop, k).omega, dtype=float)[-1]) for k in loop.measured if k != "element"]
    if "element" in loop.measured:
        tops.append(float(np.asarray(loop.linear_element.omega, dtype=float)[-1]))
    top = min(tops)
    covered = int(math.floor(top / omega * (1 + 1e-12)))  # the harmonics k*omega inside the data
    fits = min(DEFAULT_SAMPLES, 4 * (covered // 2))
    if samples is None:
        if fits < 64:
            raise ValueError(f"the data reach {top:.6g} rad/s, harmonic {covered} of omega = {omega:.6g} rad/s; the "
                             f"harmonic balance needs harmonics up to at least 32 (samples >= 64): ask for omega <= "
                             f"{top / 32:.6g} rad/s, or extend the data")
        if fits < DEFAULT_SAMPLES:
            warnings.warn(f"the data reach {top:.6g} rad/s: the harmonic balance at omega = {omega:.6g} rad/s takes "
                          f"samples = {fits}, harmonics up to k = {fits // 2} (the highest covered), instead of "
                          f"{DEFAULT_SAMPLES}; the rest's estimated share is in the result's notes",
                          HarmonicsNotCovered, stacklevel=4)
        return fits, True, top
    samples = _params.check_integer("samples", samples, 64, multiple_of=4)
    if samples // 2 > covered:
        raise ValueError(f"samples = {samples} needs the parts at k*omega up to {samples // 2}*omega = "
                         f"{samples // 2 * omega:.6g} rad/s, beyond the data (to {top:.6g} rad/s); use samples <= "
                         f"{fits} (a multiple of 4 with samples/2*omega inside the data) or samples=None (chosen "
                         f"from the data)" + ("" if fits >= 64 else f", or omega <= {top / 32:.6g} rad/s"))
    return samples, False, top


def _harmonics_bound(loop: Loop, omega: float, samples: int) -> str:
    """The interpolation's bound on ``G`` at the balance's harmonics, in words (where the data do not resolve it)."""
    k = np.arange(1, samples // 2 + 1)
    bound = loop.interpolation_error(omega, k)["G"]
    if np.all(np.isfinite(bound)):
        return f"the interpolation's bound on G at those harmonics: at most {float(np.max(bound)):.2g} (relative)"
    unbounded = k[~np.isfinite(bound)] * omega
    near = [x for x in (coarse_near(getattr(loop, name), name) for name in loop.measured if name != "element")
            if x is not None]
    where = f"near {near[0]:.6g} rad/s" if near else f"at {unbounded[0]:.6g} rad/s"
    return (f"the data do not resolve G {where} ({unbounded.size} harmonics from {unbounded[0]:.6g} to "
            f"{unbounded[-1]:.6g} rad/s have no bound on the interpolation): the orbit rests on the spline there")


def _uncovered_share(found, samples: int) -> float:
    """The estimated share of the error's RMS above harmonic ``samples/4``: the top octave's.

    ``sqrt(sum |S_n|^2)`` over the odd ``n`` in ``(samples/8, samples/4]`` over that over all odd
    ``n <= samples/4``; if ``|S_n|`` falls at least as ``1/n`` beyond, the harmonics above
    ``samples/4`` (those the data do not cover among them) hold at most that.
    """
    n = np.arange(1, samples // 4 + 1, 2)
    S = np.abs(found.hosidf("e", n))
    total = float(np.sqrt(np.sum(S**2)))
    return float(np.sqrt(np.sum(S[n > samples // 8] ** 2))) / total if total > 0 else 0.0


# --- stability -----------------------------------------------------------------------------------

@dataclass
class CircleCriterion:
    """The circle criterion for the sector ``[0, k]`` of the element's nonlinear core.

    ``certified`` when the linear loop seen by the core, ``G``, is stable and
    ``Re(1 + k*G(j*omega)) > 0`` for every ``omega``; ``margin`` is the minimum of that real
    part (over the grid and ``omega`` to 0 and infinity), at ``worst_omega``. For an infinite
    sector (``k = inf``, e.g. a reset integrator: ``e*u >= 0``) the limit of that condition,
    ``Re(1/k + G) > 0``, i.e. ``Re G >= 0``, is taken in the form ``Re(1/G(j*omega)) > 0`` with a
    margin, i.e. ``Re G >= margin*|G|**2``: ``G`` output strictly passive, which with ``e*u >= 0``
    gives stability; ``margin`` is the minimum of ``Re(1/G)``. A ``G`` of relative degree 2 or more
    sends ``Re(1/G)`` to ``-inf`` as ``omega -> inf`` (its phase passes -90 degrees, no passivity):
    that is never certified, and ``margin`` is then ``Re(1/G)`` at the frequency where ``Re G`` is
    most negative (``worst_omega``, finite: where the curve is deepest in the forbidden half-plane
    ``Re <= 0``), with the reason in ``note``.

    From measured parts (FRD) every value of the criterion is the worst case over the plants within
    the interpolation's error bound (``G_error``, :func:`higsym.frd.interpolate`), on the data's
    frequencies and between them; where the data do not resolve the response the answer is not
    certified, ``too_coarse_near`` names the frequency and ``note`` says so.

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
    worst_G: complex = field(default=complex(math.nan, math.nan), repr=False)
    #: where ``stable_linear_part`` comes from: the model's poles, the user's statement, or the data's Nyquist curve
    stability_from: str = "the poles of the model"
    #: what the verdict rests on beyond the margin, in words ("" when nothing): an unbounded criterion, coarse data
    note: str = ""
    #: measured parts: the data frequency (rad/s) near which the data do not resolve the response, else None
    too_coarse_near: float | None = None
    #: measured parts: the bound on ``|G - G_true|`` at ``omega`` (0 on the data's frequencies), else None
    G_error: np.ndarray | None = field(default=None, repr=False)

    def __str__(self) -> str:
        if self.too_coarse_near is not None:
            return f"not certified: {self.note}"
        verdict = "certified" if self.certified else "not certified"
        text = f"{verdict}: margin {self.margin:.4g} at omega = {self.worst_omega:.4g} rad/s"
        if not self.stable_linear_part:
            text += "; the linear part seen by the core is unstable"
        return text + (f"; {self.note}" if self.note else "")

    def decisive_point(self) -> tuple[float, complex]:
        """``(omega, G(j*omega))``: the point of the curve that decides the verdict, to be shown.

        The worst frequency's point, unless that lies at an end of the grid (or beyond) far from
        the origin, the curve running off there (an integrator: ``G -> -c - j*inf`` as
        ``omega -> 0``); then the grid point nearest the origin whose criterion value is within
        5 % of ``max(1, |margin|)`` of the margin.

        Examples
        --------
        >>> import control as ct
        >>> from higsym import HIGS
        >>> s = ct.tf("s")
        >>> w, G = circle_criterion(Loop(1 / (s * (s + 1)), HIGS(1, 2), pre=2.0)).decisive_point()
        >>> bool(abs(G.real + 1.9) < 0.1 and abs(G) < 20)   # on the asymptote Re G = -2, not at omega = 1e-4
        True
        """
        G, w = self.G, self.omega
        finite = np.isfinite(G)
        interior = w.size and w[0] < self.worst_omega < w[-1]
        near = math.isfinite(abs(self.worst_G)) and abs(self.worst_G) <= 10 * self._scale()
        if interior or near or not finite.any():
            return self.worst_omega, self.worst_G
        value = _criterion(G, self.k)
        close = finite & (value <= self.margin + 0.05 * max(1.0, abs(self.margin)))
        if not close.any():
            return self.worst_omega, self.worst_G
        i = int(np.flatnonzero(close)[np.argmin(np.abs(G[close]))])
        return float(w[i]), complex(G[i])

    def _scale(self) -> float:
        """The size of the picture's decisive region: ``1/k``, or the curve's median modulus for ``k = inf``."""
        if math.isfinite(self.k) and self.k > 0:
            return 1 / self.k
        G = self.G[np.isfinite(self.G)]
        return max(float(np.median(np.abs(G))), 1e-12) if G.size else 1.0

    def view(self) -> tuple[tuple[float, float], tuple[float, float]]:
        """``(xlim, ylim)`` of :meth:`plot`: the forbidden edge ``-1/k``, the origin and the decisive point
        (:meth:`decisive_point`) with a margin around them, or the whole curve if it is not much larger.

        Examples
        --------
        >>> (x0, x1), (y0, y1) = circle_criterion(pid_loop(1.0)).view()
        >>> bool(x0 < -31.4 and y0 < -48.2 and x1 - x0 < 200)   # G(worst) = -31.4 - 48.2j; |G(j 1e-4)| = 6e5
        True
        """
        edge = -1 / self.k if math.isfinite(self.k) else 0.0
        _, Gd = self.decisive_point()
        pts = [complex(edge, 0.0), 0j] + ([Gd] if math.isfinite(abs(Gd)) else [])
        xs, ys = [p.real for p in pts], [p.imag for p in pts]
        span = max(max(xs) - min(xs), max(ys) - min(ys), 2 * self._scale())
        G = self.G[np.isfinite(self.G)]
        if G.size:  # the whole curve (both signs of omega) if it is not much larger than the decisive region
            curve = np.concatenate([G, np.conj(G)])
            cx = (float(curve.real.min()), float(curve.real.max()))
            cy = (float(curve.imag.min()), float(curve.imag.max()))
            if max(cx[1] - cx[0], cy[1] - cy[0]) <= 4 * span:
                xs += list(cx)
                ys += list(cy)
                span = max(max(xs) - min(xs), max(ys) - min(ys))
        half = 0.6 * span  # a square view around the points' box, 20 % margin
        xc, yc = (max(xs) + min(xs)) / 2, (max(ys) + min(ys)) / 2
        return (xc - half, xc + half), (yc - half, yc + half)

    def plot(self, ax=None) -> np.ndarray:
        """Nyquist plot of ``G`` with the forbidden half-plane ``Re(s) <= -1/k`` shaded (one Axes).

        The view (:meth:`view`) is the region that decides the verdict: the forbidden edge, the
        origin and the worst frequency's point (marked), whatever the loop's low-frequency gain;
        the whole curve when it is not much larger. A curve that runs off to infinity (an
        integrator in ``G``) leaves the view along its asymptote.

        Examples
        --------
        >>> axes = circle_criterion(pid_loop(0.68)).plot()
        >>> axes.shape, bool(axes[0].get_xlim()[1] - axes[0].get_xlim()[0] < 100)
        ((1,), True)
        """
        (axis,) = axes = new_axes(ax, 1, figsize=(5, 4.5))
        edge = -1 / self.k if math.isfinite(self.k) else 0.0
        finite = np.isfinite(self.G)
        G = self.G[finite]
        axis.plot(G.real, G.imag, color="C0", label=r"$G(j\omega)$")
        axis.plot(G.real, -G.imag, color="C0", ls=":", lw=0.8)
        (x0, x1), (y0, y1) = self.view()
        wd, Gd = self.decisive_point()
        if math.isfinite(abs(Gd)):
            at = "worst" if wd == self.worst_omega else f"near the worst ({self.worst_omega:.3g})"
            axis.plot([Gd.real], [Gd.imag], "o", color="C3", ms=5, label=rf"{at}: $\omega = {wd:.3g}$")
        label = (rf"forbidden: Re $\leq -1/k$, $k = {self.k:g}$" if math.isfinite(self.k)
                 else r"forbidden: Re $\leq 0$ ($k = \infty$)")
        axis.axvspan(min(x0, edge), edge, color="C3", alpha=0.15, label=label)
        axis.set_xlim(x0, x1)
        axis.set_ylim(y0, y1)
        axis.axhline(0, color="k", lw=0.5)
        axis.axvline(0, color="k", lw=0.5)
        axis.set_xlabel(r"Re $G(j\omega)$")
        axis.set_ylabel(r"Im $G(j\omega)$")
        verdict = "certified" if self.certified else "not certified"
        axis.set_title(f"circle criterion: {verdict}, margin {self.margin:.3g}", fontsize=10)
        axis.legend(fontsize=7)
        return axes


def circle_criterion(loop: Loop, omega=None, stable: bool | None = None) -> CircleCriterion:
    """Check the circle criterion for the loop's nonlinear core and its sector (the element's ``sector()``).

    The element declares the sector ``[0, k]`` of its nonlinear core and the linear filters
    around it (:class:`higsym.element.Sector`): inside architecture a, the complementary
    filter ``(1 + s/omega_r)**-(1-alpha)`` counts as part of the linear loop; in architecture b
    the core is ``beta*HIGS``, sector ``[0, beta*k_h]``, and the low-pass branch is closed
    around the loop. The criterion is sufficient, not necessary: a loop with an integrator
    behind the element (as the paper's PID loop) has a linear part that is not stable and is
    never certified.

    ``stable``: whether the linear loop seen by the core is stable, stated by the user; ``None``
    (the default) reads it from the model's poles, or, for a loop with measured parts (FRD),
    from the data (:func:`_measured_stability`: the model parts' poles counted, the measured
    parts assumed free of poles in the closed right half-plane but an integrator at the data's
    low end, and no encirclement of the origin by ``1 + pre*P*parallel`` on the data's Nyquist
    curve).
    ``result.stability_from`` says which. For measured parts the grid is the data's (the
    frequencies common to all measured parts) with :data:`BETWEEN` points between each adjacent
    pair, or ``omega`` inside them, and every value of the criterion is the worst case over the
    plants within the interpolation's error bound (:func:`higsym.frd.interpolate`: it holds under
    a stated assumption on the curvature between samples, and is ``inf`` where the data do not
    resolve the response). The verdict then holds for every such plant, or is "not certified: the
    data are too coarse near omega = ..." (``result.too_coarse_near``). Beyond the data's range
    nothing is checked (``result.note`` says so).

    Raises
    ------
    TypeError
        For an element that declares no sector (a linear loop among them).
    ValueError
        For ``omega`` outside a measured part's frequencies.

    Examples
    --------
    >>> import control as ct
    >>> from higsym import HIGS
    >>> s = ct.tf("s")
    >>> circle_criterion(Loop(1 / (s + 1), HIGS(1, 1))).certified   # Re(1 + 1/(1 + j w)) > 0
    True
    """
    sector = loop.element.sector()
    if sector is None:
        raise TypeError("the circle criterion needs a nonlinear element with a sector (element.sector()); "
                        + ("this loop is linear" if loop.is_linear else f"{loop.element!r} declares none"))
    if stable is not None and not isinstance(stable, (bool, np.bool_)):
        raise TypeError(f"stable must be True, False or None (read it from the model or the data); got {stable!r}")
    if loop.is_measured:
        return _measured_circle_criterion(loop, sector, omega, stable)
    w = np.logspace(-4, 6, 3000) if omega is None else np.asarray(_params.check_positive("omega", omega), float)
    G0 = loop.linear_system_seen_by_element()
    Gs = control().feedback(G0, sector.parallel) if sector.parallel is not None else G0
    k = float(sector.upper)
    infinite = not math.isfinite(k)

    def seen(x):
        x = np.atleast_1d(np.asarray(x, dtype=float))
        G = np.asarray(Gs(1j * x), dtype=complex).reshape(x.shape)
        return G * sector.after(x) if sector.after is not None else G

    def value(G):  # what must stay positive: Re(1 + k*G), or Re(1/G) for an infinite sector
        return _criterion(G, k)

    poles = Gs.poles()
    source = "the poles of the model"
    if stable is None:
        stable = bool(np.all(poles.real < 0)) if poles.size else True
    else:
        stable, source = bool(stable), "stated by the user"
    G = seen(w)
    re = value(G)
    i = int(np.argmin(re))
    margin, worst = float(re[i]), float(w[i])
    if omega is None and 0 < i < w.size - 1:  # refine the minimum between the neighbouring grid points
        best = minimize_scalar(lambda lw: float(value(seen(10.0**lw))[0]), bounds=(np.log10(w[i - 1]),
                               np.log10(w[i + 1])), method="bounded", options={"xatol": 1e-12})
        if best.fun < margin:
            margin, worst = float(best.fun), float(10.0**best.x)
    note = ""
    if infinite:  # the end: Re(1/G) far above the grid, finite for a relative degree of 0 or 1
        top = 1e3 * float(w[-1])
        far, farther = (float(value(seen(x))[0]) for x in (top, 10 * top))
        if farther < 0 and farther <= 10 * far:  # grows without bound (a relative degree of 2 or more)
            margin, worst, note = _unbounded_passivity(lambda x: seen(x), w, omega is None)
            ends = []
        else:
            ends = [(far, math.inf)]
    else:
        ends = [(1 + k * float(np.real(np.asarray(Gs.D).ravel()[0])), math.inf)]
    if stable:  # G(0) is finite only then
        at_zero = complex(np.asarray(Gs(0.0)).ravel()[0]) * (complex(sector.after(np.array([0.0]))[0])
                                                                if sector.after is not None else 1)
        if not note:
            ends.append((float(value(np.array([at_zero]))[0]), 0.0))
    for end_value, at in ends:
        if end_value < margin:
            margin, worst = end_value, at
    if worst == math.inf:
        worst_G = complex(seen(1e3 * float(w[-1]))[0])
    elif worst == 0.0:
        worst_G = at_zero
    else:
        worst_G = complex(seen(worst)[0])
    # strictly positive beyond round-off: a margin of 0 (the Nyquist curve touching -1/k) is not certified
    return CircleCriterion(certified=stable and margin > 1e-9 and not note, stable_linear_part=stable, margin=margin,
                           worst_omega=worst, k=k, omega=w, G=G, worst_G=worst_G, stability_from=source, note=note)


def _criterion(G: np.ndarray, k: float) -> np.ndarray:
    """What the circle criterion needs positive at each frequency: ``1 + k*Re G``, or ``Re(1/G)`` for ``k = inf``."""
    G = np.asarray(G, dtype=complex)
    if math.isfinite(k):
        return 1 + k * np.real(G)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.real(1 / G)


def _unbounded_passivity(seen, w: np.ndarray, refine: bool) -> tuple[float, float, str]:
    """``(margin, worst_omega, note)`` for ``k = inf`` when ``Re(1/G) -> -inf`` (relative degree 2 or more).

    The margin is ``Re(1/G)`` where ``Re G`` is most negative on the grid (refined between its neighbours):
    the point deepest in the forbidden half-plane ``Re <= 0``, a finite frequency.
    """
    G = np.asarray(seen(w), dtype=complex)
    re = np.real(G)
    i = int(np.argmin(re))
    worst = float(w[i])
    if refine and 0 < i < w.size - 1:
        best = minimize_scalar(lambda lw: float(np.real(seen(10.0**lw))[0]), bounds=(np.log10(w[i - 1]),
                               np.log10(w[i + 1])), method="bounded", options={"xatol": 1e-12})
        if best.fun < re[i]:
            worst = float(10.0**best.x)
    Gw = complex(np.asarray(seen(worst)).ravel()[0])
    note = (f"Re(1/G) -> -inf as omega -> inf (G has relative degree 2 or more: not output strictly passive), so the "
            f"infinite sector is never certified; Re G is most negative, {Gw.real:.4g}, at omega = {worst:.4g} rad/s "
            f"(the finite sector [0, k] is certified by the circle criterion at most for k < {-1 / Gw.real:.4g})"
            if Gw.real < 0 else
            "Re(1/G) -> -inf as omega -> inf (G has relative degree 2 or more: not output strictly passive), so the "
            "infinite sector is never certified")
    return float(_criterion(np.array([Gw]), math.inf)[0]), worst, note


def _measured_grid(loop: Loop) -> np.ndarray:
    """The frequencies of the first measured part inside every measured part's range."""
    grids = [np.asarray(getattr(loop, k).omega, dtype=float) for k in loop.measured
             if k != "element"] or [np.asarray(loop.linear_element.omega, dtype=float)]
    lo, hi = max(g[0] for g in grids), min(g[-1] for g in grids)
    w = grids[0]
    return w[(w >= lo) & (w <= hi)]


def _measured_stability(loop: Loop, w: np.ndarray) -> tuple[bool, str]:
    """Whether ``G = pre*P*post/(1 + pre*P*parallel)`` is stable, read from the data on ``w``.

    The parts given as models count with their poles (one in the closed right half-plane, an
    integrator among them, makes ``G`` not stable); the measured parts are assumed to have no
    poles in the closed right half-plane (data cannot show them), except an integrator (a pole at
    0), which shows at the data's low end as their product's magnitude rising with a log-log
    slope of -0.9 or steeper, and is reported as not stable. With a parallel branch, the inner
    loop ``1/(1 + pre*P*parallel)`` is stable when its Nyquist curve over the data (``omega`` and
    its mirror) does not encircle the origin, its ends closing: ``|pre*P*parallel|`` small at the
    data's ends or the curve's two ends meeting.
    """
    s = 1j * w
    names = ("plant", "pre", "post", "parallel")
    for k in names:
        part = getattr(loop, k)
        if k not in loop.measured and not isinstance(part, (int, float, np.integer, np.floating)):
            poles = np.asarray(part.poles())
            if poles.size and np.any(poles.real >= -1e-12 * np.maximum(1.0, np.abs(poles))):
                p0 = complex(poles[np.argmax(poles.real)])
                return False, f"{k} (a model) has a pole at s = {p0:.4g}, in the closed right half-plane; not stable"
    P, pre, post, par = (evaluate(getattr(loop, k), s, k) for k in names)
    data = np.ones(w.size)
    for k, value in zip(names, (P, pre, post, par)):
        if k in loop.measured and k != "parallel":
            data = data * np.abs(value)
    m = max(3, w.size // 50)
    slope = float(np.polyfit(np.log(w[:m]), np.log(np.maximum(data[:m], 1e-300)), 1)[0])
    if slope <= -0.9:
        return False, (f"the data's Nyquist curve: the measured parts' magnitude rises towards low frequencies "
                       f"with log-log slope {slope:.2f} (an integrator, a pole at s = 0); not stable")
    inner = pre * P * par
    if not np.any(inner):
        return True, ("the data, assuming the measured parts have no poles in the closed right half-plane "
                      "(no parallel branch: G = pre*P*post)")
    curve = 1 + np.concatenate([np.conj(inner[::-1]), inner])
    ends = max(abs(inner[0] - np.conj(inner[0])), abs(inner[-1])) if abs(inner[-1]) > 0.05 else abs(inner[0].imag)
    if ends > 0.05 * max(1.0, float(np.max(np.abs(inner)))):
        return False, ("the data's Nyquist curve of 1 + pre*P*parallel does not close at the data's ends; "
                       "not read as stable (state stable=True if it is)")
    turns = winding_number(curve)
    return turns == 0, (f"the data's Nyquist curve: 1 + pre*P*parallel encircles the origin {abs(turns)} times "
                        "(the measured parts assumed free of poles in the closed right half-plane)")


#: points placed between adjacent data frequencies (geometrically) where a criterion from data is evaluated
BETWEEN = 8


def _relative(value: np.ndarray, error: np.ndarray) -> np.ndarray:
    """``error/|value|``, 0 where there is no error (a part that is 0, e.g. no parallel branch)."""
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(error > 0, error / np.abs(value), 0.0)


def _product_error(*relative: np.ndarray) -> np.ndarray:
    """The relative error bound of a product from those of its factors: ``prod(1 + r) - 1``."""
    out = np.ones_like(relative[0])
    for r in relative:
        out = out * (1 + r)
    return out - 1


def _feedback_error(inner: np.ndarray, r_inner: np.ndarray) -> np.ndarray:
    """The relative error bound of ``1/(1 + inner)`` when ``inner`` has the relative error bound ``r_inner``.

    ``|d(1 + inner)| <= |inner|*r_inner``; ``1/(1 + inner)`` then moves by at most that over
    ``|1 + inner| - |inner|*r_inner`` relative to itself (``inf`` when the bound reaches 0).
    """
    with np.errstate(invalid="ignore"):  # no inner loop (0) has no error, whatever its factors' bounds
        shift = np.where(inner == 0, 0.0, np.abs(inner) * r_inner)
    room = np.abs(1 + inner) - shift
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(shift == 0, 0.0, np.where(room > 0, shift / room, math.inf))


def _seen_with_error(loop: Loop, w: np.ndarray, sector=None) -> tuple[np.ndarray, np.ndarray]:
    """``(G, bound)``: the loop seen by the element (or by the sector's core) at ``w`` and a bound on its error.

    Each measured part's interpolation error bound (:func:`higsym.frd.interpolate`; ``inf`` where
    the data do not resolve it) is carried through ``G = pre*P*post/(1 + pre*P*parallel)`` (and the
    sector's ``parallel`` closed around it, its ``after`` behind it, both models) exactly: products
    by ``prod(1 + r) - 1``, the feedbacks by :func:`_feedback_error`. The bound is absolute, on ``|G|``.
    """
    s = 1j * w
    values, rel = {}, {}
    for k in ("plant", "pre", "post", "parallel"):
        value, error = evaluate_with_error(getattr(loop, k), s, k)
        values[k], rel[k] = value, _relative(value, error)
    inner = values["pre"] * values["plant"] * values["parallel"]
    r_inner = _product_error(rel["pre"], rel["plant"], rel["parallel"])
    G = values["pre"] * values["plant"] * values["post"] / (1 + inner)
    r = _product_error(rel["pre"], rel["plant"], rel["post"], _feedback_error(inner, r_inner))
    if sector is not None and sector.parallel is not None:  # the branch beside the core, closed around G
        closed = G * evaluate(sector.parallel, s, "sector.parallel")
        r = _product_error(r, _feedback_error(closed, r))
        G = G / (1 + closed)
    if sector is not None and sector.after is not None:
        G = G * sector.after(w)
    return G, np.abs(G) * r


def _criterion_lower(G: np.ndarray, bound: np.ndarray, k: float) -> np.ndarray:
    """The least value of :func:`_criterion` over every ``G_true`` with ``|G_true - G| <= bound``.

    ``1 + k*(Re G - bound)``; for ``k = inf``, ``Re(1/G) - bound/(|G|*(|G| - bound))`` (``1/G`` moves by
    at most that), ``-inf`` when the bound reaches the origin.
    """
    if math.isfinite(k):
        return 1 + k * (np.real(G) - bound)
    room = np.abs(G) - bound
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(room > 0, _criterion(G, k) - bound / (np.abs(G) * room), -math.inf)


def _with_between(w: np.ndarray, between: int = BETWEEN) -> np.ndarray:
    """``w`` with ``between`` geometric points added in each interval (the data's own points kept exactly)."""
    if w.size < 2:
        return w
    t = np.arange(between + 1) / (between + 1)
    inner = np.exp(np.log(w[:-1])[:, None] + np.diff(np.log(w))[:, None] * t[None, :]).ravel()
    inner[::between + 1] = w[:-1]
    return np.concatenate([inner, w[-1:]])


def _measured_circle_criterion(loop: Loop, sector, omega, stable) -> CircleCriterion:
    """:func:`circle_criterion` from data: worst case over the interpolation's error bound (a loop with FRD parts).

    The criterion is evaluated on the data's frequencies and :data:`BETWEEN` points between each
    adjacent pair (or on ``omega``), each value the least over every ``G`` within the error bound
    (:func:`_seen_with_error`, :func:`_criterion_lower`). Where the data do not resolve a measured
    part (the bound is ``inf``), the answer is not certified and names the data frequency.
    """
    data = _measured_grid(loop)
    w = (_with_between(data) if omega is None
         else np.asarray(_params.check_positive("omega", omega), float).ravel())
    G, bound = _seen_with_error(loop, w, sector)
    k = float(sector.upper)
    lower = _criterion_lower(G, bound, k)
    if stable is None:
        stable, source = _measured_stability(loop, data if omega is None else w)
    else:
        stable, source = bool(stable), "stated by the user"
    coarse, note = None, ""
    if not np.all(np.isfinite(bound)):
        names = [name for name in loop.measured if name != "element"]
        near = [x for x in (coarse_near(getattr(loop, name), name) for name in names) if x is not None]
        j = int(np.flatnonzero(~np.isfinite(bound))[0])
        coarse = float(near[0]) if near else float(w[j])
        note = (f"the data are too coarse near omega = {coarse:.4g} rad/s (adjacent samples bend by "
                f"more than higsym.frd.MAX_BEND there: a resonance or a phase jump between them), so no bound on "
                f"the response between them holds; measure more densely there")
    i = int(np.argmin(np.where(np.isfinite(bound), lower, math.inf))) if np.any(np.isfinite(bound)) else 0
    margin = -math.inf if coarse is not None else float(lower[i])
    worst = coarse if coarse is not None else float(w[i])
    worst_G = complex(G[np.argmin(np.abs(w - worst))])
    if coarse is None:
        nominal = float(_criterion(G[i:i + 1], k)[0])
        note = (f"from the data on [{data[0]:.4g}, {data[-1]:.4g}] rad/s, the worst case over the interpolation's "
                f"error bound (largest {float(np.max(bound)):.3g}; the margin without it {nominal:.4g}); beyond "
                f"the data's range nothing is checked")
        if not math.isfinite(k) and margin < 0 and float(np.real(G[-1])) < 0:
            note += "; Re G < 0 at the data's end (a relative degree of 2 or more is never certified)"
    return CircleCriterion(certified=bool(stable) and margin > 1e-9, stable_linear_part=bool(stable), margin=margin,
                           worst_omega=worst, k=k, omega=w, G=G, worst_G=worst_G, stability_from=source, note=note,
                           too_coarse_near=coarse, G_error=bound)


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
