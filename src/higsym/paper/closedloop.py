"""The PID example of Section IV: a unit mass ``P = 1/s^2`` with the generalized-HIGS integrator.

Controller, eq. ``Cpid``: ``C_pid = K_p*(1 + s/omega_d)/(1 + s/omega_t)*(1 + omega_i*I)`` with
``I = H*(1 + omega_r/s)`` (eq. ``I``), ``H`` the generalized HIGS of architecture a
(:class:`higsym.GeneralizedHIGS`, cut-off tuned, ``k_h = 1``, ``omega_r = omega_cf = 1``).
Arranged as eq. ``divid`` and the text say, lead, HIGS, lag::

    e --> PD (1 + s/omega_d) --v--+--------------------------+--> K_p/(1 + s/omega_t) --u--> 1/s^2 --y-->
                                  +--> H --> (1 + omega_r/s) --> omega_i --^

``I`` applies ``H`` first and then ``(1 + omega_r/s)`` (eq. ``I`` read left to right; for the
linear alpha = 0 the order is immaterial). ``omega_c = 200*pi``, ``K_p = omega_c**2/1.8``,
``omega_d = omega_c/1.8``, ``omega_t = 1.8*omega_c``, ``omega_i = omega_c/10``.

By default the PD is the ideal one of eq. ``Cpid`` (``omega_f=None``): since ``e = r - y``
and the plant's velocity is a state, ``v = e + de/dt/omega_d = 1 - y - (dy/dt)/omega_d`` for
``t > 0`` exactly, and the impulse ``delta(t)/omega_d`` that the unit step puts into ``v`` is
taken analytically: into the lag it gives ``u(0+) = K_p*omega_t/omega_d``; into ``H`` it
gives, through the fractional integral of the integrator mode, the term
``t**(alpha-1)/(Gamma(alpha)*omega_d)`` of ``I^alpha v``, which drives the output onto the
upper face and then falls at an unbounded rate (alpha < 1: the ``"paper"`` variant stays on
``u_H = k_h*v`` while ``D^{1-alpha}(v)*v < 0``, the ``"projection"`` variant drops to ``u_H = 0``;
alpha = 1: a jump of ``omega_h/omega_d`` of the integrator state; alpha = 0: ``H`` is the gain
1 and passes it). A number ``omega_f`` gives the proper PD ``(1 + s/omega_d)/(1 + s/omega_f)``;
proper PDs with realistic poles do not approach the ideal-PD results (:func:`pd_pole_study`).

The loop is :func:`higsym.loop.pid_loop` (a :class:`higsym.loop.Loop`), simulated with the
element of :mod:`higsym.timedomain` in either variant (``variant="paper"``, the regions as
printed, or ``"projection"``) and full or compressed fractional memory; this module keeps the
paper's parameters, the step-response metrics and the reference checks.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from .. import _params
from ..loop import LoopResponse, halve_until_converged, judge_record, pid_loop
from ..model import ALPHAS

OMEGA_C = 200 * math.pi
#: the converged step (see ``benchmarks/run.py`` and tests/test_closedloop.py for the study)
DEFAULT_STEP = 2e-6


@dataclass(frozen=True)
class PIDParameters:
    """Section IV's controller: all derived from ``omega_c``.

    Examples
    --------
    >>> p = PIDParameters()
    >>> round(p.omega_c / (2 * math.pi), 9), round(p.omega_t / p.omega_d, 3)
    (100.0, 3.24)
    """

    omega_c: float = OMEGA_C
    k_h: float = 1.0
    omega_r: float = 1.0

    @property
    def K_p(self) -> float:
        return self.omega_c**2 / 1.8

    @property
    def omega_d(self) -> float:
        return self.omega_c / 1.8

    @property
    def omega_t(self) -> float:
        return 1.8 * self.omega_c

    @property
    def omega_i(self) -> float:
        return self.omega_c / 10


def step_response(alpha: Any, t_end: Any = 0.05, step: Any = DEFAULT_STEP,
                  params: PIDParameters = PIDParameters(), variant: str = "paper",
                  memory: str = "compressed", omega_f: Any = None, hold: str = "zoh") -> LoopResponse:
    """Unit-step response of the loop of the module docstring for the generalized HIGS of order alpha.

    A :class:`~higsym.loop.LoopResponse` (the one step-response result: ``overshoot``,
    ``rise_time``, ``settling_time``, ``peak_control``, ``metrics()``; ``u`` the plant input, ``w``
    the generalized HIGS's output), with ``info = {"alpha", "variant", "omega_f"}``. Its steady state
    is the reference 1 (at an equilibrium the integrator behind H stops, so ``H``'s output and
    with it ``v = e`` are 0): the metrics are about it, and the verdict is ``"settled"`` only
    with ``y`` inside the 2 % band about it at ``t_end`` (the fractional elements' slow tails
    leave some loops outside it at 0.05 s: ``"still moving"``).

    Parameters
    ----------
    alpha : real, ``0 <= alpha <= 1`` (0: linear PID; 1: HIGS-based)
    t_end : real, ``> 0``, seconds
    step : real, ``> 0``, the time step (the default is the converged one)
    variant : {"paper", "projection"}
        The element's regions (:mod:`higsym.timedomain.events`).
    memory : {"compressed", "full"}
        The fractional memories (:mod:`higsym.timedomain.memory`).
    omega_f : real, optional
        The PD's pole: ``None`` is the ideal PD of eq. ``Cpid``; a number the proper PD
        ``(1 + s/omega_d)/(1 + s/omega_f)``.
    hold : {"zoh", "linear"}
        How the element's output is held over a step (:meth:`higsym.loop.Loop.simulate`).
        ``"zoh"`` here: at :data:`DEFAULT_STEP` it is converged (step halving changes the
        metrics by < 1e-3) for every alpha in both variants, which the extrapolated hold is not
        for the paper variant at alpha = 0.7.

    Raises
    ------
    ValueError
        For alpha outside [0, 1], ``t_end`` or ``step`` not positive and finite, fewer than
        10 steps, an unknown ``variant`` or ``memory``, a step that does not resolve the loop.

    Examples
    --------
    >>> r = step_response(0.5, t_end=0.01, step=1e-5)
    >>> bool(r.y[0] == 0.0), bool(r.overshoot > 0), r.info["variant"]
    (True, True, 'paper')
    """
    a = _params.check_alpha(alpha)
    T = _params.check_positive_scalar("t_end", t_end)
    h = _params.check_positive_scalar("step", step)
    count = int(round(T / h)) + 1
    if count < 11:
        raise ValueError(f"step must be at most t_end/10 = {T / 10}; got {h}")
    p = params
    loop = pid_loop(a, omega_f=omega_f, omega_c=p.omega_c, k_h=p.k_h, omega_r=p.omega_r)
    r = loop.simulate(np.arange(count) * h, r=1.0, variant=variant, memory=memory, hold=hold)
    r.info = {"alpha": a, "variant": variant, "omega_f": omega_f}
    # the steady state is the reference: at an equilibrium the integrator behind H stops, so H's output is 0,
    # which a HIGS (of any alpha) has at a constant input only for v = 0, and v = e at rest (the PD)
    r.steady_state = 1.0
    r.verdict = judge_record(r.t, {"y": r.y, "u": r.u}, {"r": r.r}, time_constant=loop.time_constant(),
                             steady_state=1.0)
    return r


def linear_reference(t: np.ndarray, params: PIDParameters = PIDParameters()) -> np.ndarray:
    """python-control's step response of the ideal linear loop: eq. ``Cpid`` with ``I = 1/s``, ``P = 1/s^2``.

    Examples
    --------
    >>> t = np.linspace(0, 0.05, 501)
    >>> y = linear_reference(t)
    >>> bool(y[0] == 0), round(float(y.max()), 2)
    (True, 1.61)
    """
    import control as ct

    p = params
    s = ct.tf("s")
    C = p.K_p * (1 + s / p.omega_d) / (1 + s / p.omega_t) * (1 + p.omega_i / s)
    L = C / s**2
    return np.asarray(ct.step_response(ct.feedback(L, 1), T=t).outputs).ravel()


def convergence_study(alpha: Any, step: float = DEFAULT_STEP, t_end: float = 0.05, variant: str = "paper",
                      memory: str = "compressed") -> dict:
    """Relative change of overshoot and settling time when the step is halved.

    Examples
    --------
    >>> c = convergence_study(1.0, step=1e-5, t_end=0.05)
    >>> bool(c["overshoot_change"] < 1e-4)
    True
    """
    _, _, change, _ = halve_until_converged(
        lambda hh: step_response(alpha, t_end, hh, variant=variant, memory=memory), step, _compared, 0.0, 0)
    return {"alpha": float(alpha), "step": step, "variant": variant,
            "overshoot_change": change["overshoot"], "settling_time_change": change["settling_time"]}


def _compared(r: LoopResponse) -> dict:
    """The metrics a step study compares."""
    return {"overshoot": r.overshoot, "settling_time": r.settling_time}


def proper_pd_step(omega_f: float) -> float:
    """The step for a proper PD with pole ``omega_f``: ``DEFAULT_STEP``, or ``0.25/omega_f`` if smaller.

    Examples
    --------
    >>> proper_pd_step(1e3) == DEFAULT_STEP, proper_pd_step(1e6)
    (True, 2.5e-07)
    """
    return min(DEFAULT_STEP, 0.25 / omega_f)


def pd_pole_study(alpha: Any, factors=(10, 30, 100, 300, 1000), variant: str = "paper", t_end: float = 0.05,
                  params: PIDParameters = PIDParameters()) -> dict:
    """Overshoot with the proper PD ``(1 + s/omega_d)/(1 + s/omega_f)``, ``omega_f = factor*omega_t``.

    Returns the overshoots, the ideal-PD overshoot, and from the last three (geometric) factors
    the Aitken estimate of the limit as ``omega_f`` grows and the rate ``p`` of
    ``|overshoot - limit| ~ omega_f**-p``; ``gap_to_ideal`` is ``limit - ideal``.

    Examples
    --------
    >>> study = pd_pole_study(0.0, factors=(10, 30, 100), t_end=0.01)
    >>> bool(study["overshoot"][0] > study["overshoot"][-1] > study["ideal"])   # the proper PD tends to the ideal
    True
    """
    fs = [float(f) for f in factors]
    if len(fs) < 3:
        raise ValueError(f"factors must have at least 3 entries; got {len(fs)}")
    os_ = [step_response(alpha, t_end, proper_pd_step(f * params.omega_t), params, variant=variant,
                         omega_f=f * params.omega_t).overshoot for f in fs]
    ideal = step_response(alpha, t_end, DEFAULT_STEP, params, variant=variant).overshoot
    d1, d2 = os_[-2] - os_[-3], os_[-1] - os_[-2]
    ratio = d1 / d2 if d2 else math.inf
    limit = os_[-1] + d2 / (ratio - 1) if math.isfinite(ratio) and ratio != 1 else os_[-1]  # geometric tail
    rate = math.log(abs(ratio)) / math.log(fs[-1] / fs[-2]) if math.isfinite(ratio) and ratio else math.inf
    return {"alpha": float(alpha), "variant": variant, "factors": fs, "overshoot": os_, "ideal": ideal,
            "limit": limit, "rate": rate, "gap_to_ideal": limit - ideal}


def converged_response(alpha: Any, variant: str = "paper", omega_f: Any = None, t_end: float = 0.05,
                       tol: float = 1e-3, refinements: int = 4, params: PIDParameters = PIDParameters()) -> dict:
    """One row of :func:`metrics_table`: the step halved until overshoot and settling time change by < ``tol``.

    Starts at :data:`DEFAULT_STEP` (ideal PD) or :func:`proper_pd_step`; at most ``refinements``
    halvings; the row reports the changes at the last halving and whether they are within ``tol``
    (``converged``: the time step's refinement), and the loop's own verdict on the finer run
    (``verdict``, ``verdict_rate_per_s``: :class:`higsym.loop.Verdict`). The step metrics are
    python-control's ``step_info``'s, about the final value (:class:`higsym.loop.LoopResponse`):
    ``overshoot_pct``, ``undershoot_pct``, ``rise_time_s`` (10-90 %), ``settling_time_s`` (2 %
    band), ``peak``, ``peak_time_s``, with ``final_value`` (the steady state, 1) and
    ``tracking_error`` (0 then). A diverging loop's metrics are NaN in the row (they are not
    results); ``"still moving"`` keeps them, flagged (a fractional element's slow tail leaves
    ``y(0.05 s)`` 0.975 for alpha = 0.4 in the projection form: still moving, no settling time).

    Examples
    --------
    >>> row = converged_response(1.0, t_end=0.01, refinements=1)
    >>> row["step_s"], round(row["overshoot_pct"], 2), row["converged"], row["verdict"]
    (1e-06, 47.58, True, 'still moving')
    >>> converged_response(1.0, refinements=0)["verdict"]      # 0.05 s: the paper's horizon
    'settled'
    """
    wf = None if omega_f is None else float(omega_f)
    h = DEFAULT_STEP if wf is None else proper_pd_step(wf)
    fine, hf, change, converged = halve_until_converged(
        lambda hh: step_response(alpha, t_end, hh, params, variant=variant, omega_f=wf), h, _compared, tol,
        refinements)
    v = fine.verdict
    shown = (lambda x: math.nan) if v.diverging else (lambda x: x)  # noqa: E731 - a diverging loop's are no results
    return {"alpha": float(alpha), "variant": variant,
            "pd": "ideal" if wf is None else f"{wf / params.omega_t:g} omega_t", "step_s": hf,
            "overshoot_pct": shown(fine.overshoot), "undershoot_pct": shown(fine.undershoot),
            "rise_time_s": shown(fine.rise_time), "settling_time_s": shown(fine.settling_time),
            "peak": shown(fine.peak), "peak_time_s": shown(fine.peak_time), "final_value": shown(fine.final),
            "tracking_error": shown(fine.tracking_error), "peak_control": shown(fine.peak_control),
            "overshoot_change": change["overshoot"], "settling_time_change": change["settling_time"],
            "converged": converged, "verdict": v.state, "verdict_rate_per_s": v.rate}


def metrics_table(alphas=ALPHAS, variants=("paper", "projection"), pd_poles=(None, 10.0, 100.0),
                  params: PIDParameters = PIDParameters(), t_end: float = 0.05, executor=None,
                  progress=None) -> list[dict]:
    """The PID example's metrics for every alpha, variant and PD (``None``: ideal; a factor of ``omega_t``).

    Each row is :func:`converged_response`; ``executor`` (any ``concurrent.futures.Executor``)
    runs the rows in parallel; ``progress`` is called with each row as it is done.

    Examples
    --------
    >>> rows = metrics_table(alphas=(1.0,), variants=("paper",), pd_poles=(None,), t_end=0.01)
    >>> rows[0]["pd"], rows[0]["converged"]
    ('ideal', True)
    """
    jobs = [(a, v, None if f is None else float(f) * params.omega_t) for a in alphas for v in variants
            for f in pd_poles]
    rows = []
    if executor is None:
        for a, v, wf in jobs:
            rows.append(converged_response(a, v, wf, t_end, params=params))
            if progress:
                progress(rows[-1])
        return rows
    futures = [executor.submit(converged_response, a, v, wf, t_end, params=params) for a, v, wf in jobs]
    for fut in futures:
        rows.append(fut.result())
        if progress:
            progress(rows[-1])
    return rows


__all__ = ["OMEGA_C", "ALPHAS", "DEFAULT_STEP", "PIDParameters", "step_response",
           "pd_pole_study", "metrics_table", "converged_response", "proper_pd_step",
           "linear_reference", "convergence_study"]
