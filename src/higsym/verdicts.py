"""The verdict on a simulated loop's record and its step-response figures.

:func:`judge_record` judges a record (``"settled"``, ``"still moving"``, ``"diverging"``, ``"driven"``,
``"too short to judge"``: a :class:`Verdict`), :class:`LoopResponse` is the result of
:meth:`higsym.loop.Loop.simulate`, :meth:`~higsym.loop.Loop.step` and :meth:`~higsym.loop.Loop.sine`
(with ``step_info``'s figures, :func:`rise_time` and :func:`settling_time`), and
:func:`halve_until_converged` is the step halving those methods and the paper's PID study run.
All of them are also importable from :mod:`higsym.loop`.
"""
from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field

import numpy as np

from ._plotting import new_axes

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
    :meth:`record_metrics` collects them with the RMS figures; :meth:`metrics` adds the verdict (NaN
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
    >>> from higsym.loop import Loop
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

    def record_metrics(self, window: tuple[float, float] | None = None) -> dict:
        """The record's numbers, whatever the verdict (:meth:`metrics` adds the verdict): the step metrics
        about the final value (overshoot and undershoot [%], rise and settling time [s], peak and peak time,
        the final value and the tracking error; NaN for a record that is not a step response, with a period
        or varying inputs), peak and RMS control, RMS and max error in ``window``.

        Examples
        --------
        >>> t = np.linspace(0, 1, 11)
        >>> r = LoopResponse(t, np.ones(11), t, t, 1 - t, 1 - t, 0 * t, mode=np.ones(11))
        >>> m = r.record_metrics()
        >>> m["max_error"], m["final_value"], m["tracking_error"]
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

    def figures(self, window: tuple[float, float] | None = None) -> dict:
        """An alias of :meth:`record_metrics` (the same dict).

        Examples
        --------
        >>> t = np.linspace(0, 1, 11)
        >>> r = LoopResponse(t, np.ones(11), t, t, 1 - t, 1 - t, 0 * t, mode=np.ones(11))
        >>> r.figures() == r.record_metrics()
        True
        """
        return self.record_metrics(window)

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
        f = self.record_metrics()
        trusted = self.steady_state is not None or self.verdict is None or self.verdict.settled
        return {k: f[k] for k in REFINED if trusted or k not in STEP_FIGURES}

    def metrics(self, window: tuple[float, float] | None = None) -> dict:
        """:meth:`record_metrics` with the verdict: ``"verdict"`` (the state), ``"verdict_rate_per_s"`` (the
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
        out = self.record_metrics(window)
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



__all__ = ["Verdict", "judge_record", "warn_if_diverging", "LoopResponse", "DivergenceWarning", "relative_change",
           "halve_until_converged", "check_record_size", "rise_time", "settling_time", "SETTLE_BAND",
           "GROWTH_FACTOR", "GROWTH_FLOOR", "PERIODIC_GROWTH_FLOOR", "MIN_TIME_CONSTANTS", "VERDICTS", "REFINED",
           "STEP_FIGURES", "RECORD_FLOATS", "MAX_RECORD_BYTES"]
