"""Loops that do not settle are said to (issue 23, items 1 and 5): the record's verdict, the
divergence warning, NaN metrics; and a circle-criterion plot that shows the region that decides."""

import math
import warnings

import control as ct
import numpy as np
import pytest

from higsym import HIGS, FractionalHIGS
from higsym.closedloop import converged_response, step_response
from higsym.loop import DivergenceWarning, Loop, circle_criterion, judge_record, pid_loop

s = ct.tf("s")
#: the issue's witness: a lightly damped plant behind a PI and the fractional HIGS
WITNESS = Loop(ct.tf([1], [1, 0.2, 1]), FractionalHIGS(0.5, 1, 1), pre=1 + 0.3 / s)
#: unstable even when linear: 5/(s (s + 1) (s + 0.5)) in unit feedback, poles 0.379 +- 1.439j and -2.26
UNSTABLE = Loop(1 / (s * (s + 1)), 5.0, post=1 / (s + 0.5))
UNSTABLE_RATE = float(np.max(ct.poles(ct.feedback(5 / (s * (s + 1) * (s + 0.5)))).real))


def test_divergence_warning_is_a_runtime_warning():
    """Under the suite's error::RuntimeWarning an unexpected divergence fails the test that ran into it."""
    assert issubclass(DivergenceWarning, RuntimeWarning)


def test_a_loop_unstable_when_linear_is_diverging_warned_and_its_metrics_are_nan():
    with pytest.warns(DivergenceWarning, match="diverges"):
        res = UNSTABLE.step(60.0)
    v = res.verdict
    assert v.state == "diverging" and v.diverging and not v.settled
    assert abs(v.rate - UNSTABLE_RATE) < 0.05 * UNSTABLE_RATE  # the envelope's rate: the poles' real part
    m = res.metrics()
    assert m["verdict"] == "diverging" and m["verdict_rate_per_s"] == v.rate
    assert all(math.isnan(m[k]) for k in res.figures())
    assert math.isfinite(res.overshoot)  # the record's own number stays readable, not presented as a result
    assert "diverging" in repr(res) and "rate" in repr(res)
    with pytest.warns(DivergenceWarning):  # simulate too, and the direct step response of closedloop
        UNSTABLE.simulate(np.linspace(0, 60, 6001), r=1.0)


def test_the_issues_oscillating_witness_is_not_settled():
    """391 % overshoot with 'converged' True before; now: not settled, its envelope still growing.
    Run long (1500 s, measured), the oscillation levels off at about 8.6 peak to peak: a limit
    cycle, so 'diverging' (growth above x1.25 per third) would overstate it."""
    res = WITNESS.step(150.0)
    v = res.verdict
    assert v.state == "still moving" and v.growth > 1 and v.rate > 0 and v.residual > 0.5
    assert res.step_refinement["converged"]  # the time step is resolved; the loop is not settled
    assert res.metrics()["verdict"] == "still moving" and "still moving" in repr(res)


@pytest.mark.parametrize("alpha", [0.0, 0.3, 0.68, 1.0])
def test_the_papers_pid_loop_settles(alpha):
    res = step_response(alpha, 0.05, 1e-5)  # the paper's horizon, a step coarser than the converged one
    assert res.verdict.state == "settled", res.verdict


def test_pid_rows_carry_the_verdict():
    assert pid_loop(1.0).step(0.05).verdict.state == "settled"
    row = converged_response(1.0, refinements=0)
    assert row["verdict"] == "settled" and math.isfinite(row["overshoot_pct"])


def test_the_readme_loops_settle_and_a_short_horizon_is_too_short_to_judge():
    loop = Loop(1 / (s * (s + 1)), FractionalHIGS(0.7, 1.0, 2.0), pre=2.0)
    assert loop.step(40.0).verdict.state == "settled"
    assert Loop(1 / ((s + 1) * (s + 2)), FractionalHIGS(0.7, 1.0, 2.0), pre=3.0).step(20.0).verdict.settled
    slow = Loop(1 / (s + 0.02), 0.03)  # one real pole at -0.05: 1 - exp(-0.05 t), time constant 20 s
    short, long_ = slow.step(20.0).verdict, slow.step(200.0).verdict
    assert short.state == "too short to judge" and short.rate < 0 and long_.state == "settled"
    assert slow.step(100.0).verdict.state == "still moving"  # 5 time constants, the last third still 3 % moving


def test_a_sine_input_settles_to_a_periodic_orbit():
    """Judged period to period: the range of each third (the constant-input rule) would never shrink."""
    loop = Loop(1 / (s * (s + 1)), HIGS(1.0, 2.0), pre=2.0)
    res = loop.sine(1.0, 90.0, source="d")
    assert res.verdict.state == "settled" and res.verdict.basis.startswith("period")
    assert judge_record(res.t, {"y": res.y}).state == "still moving"  # without the period: not constant
    assert loop.sine(1.0, 30.0, source="d").verdict.state == "still moving"  # decaying at 0.08/s: too short


def test_a_diverging_response_to_a_sine():
    with pytest.warns(DivergenceWarning):
        res = UNSTABLE.sine(3.0, 60.0)
    assert res.verdict.diverging and abs(res.verdict.rate - UNSTABLE_RATE) < 0.05 * UNSTABLE_RATE


def test_judge_record_rules():
    t = np.linspace(0, 30, 3001)
    assert judge_record(t, {"y": np.full(t.size, 2.0)}).state == "settled"  # nothing moves
    inf = np.where(t > 25, np.inf, 1.0)
    assert judge_record(t, {"y": inf}).state == "diverging"  # overflowed
    with np.errstate(all="ignore"):
        assert judge_record(t, {"y": np.exp(t) * 1e-300}).state == "diverging"  # growth far below the scale of 1
    # a slow oscillation's rising flank, longer than the record's thirds, is not an envelope
    assert judge_record(t[:1001], {"y": np.exp(-0.01 * t[:1001]) * np.sin(0.3 * t[:1001])}).state != "diverging"
    # inputs that vary with no period: only divergence beyond their own growth is judged
    ramp = 0.1 * t
    assert judge_record(t, {"y": ramp}, inputs={"r": ramp}).state == "driven"
    assert judge_record(t, {"y": np.exp(0.3 * t)}, inputs={"r": ramp}).state == "diverging"
    assert judge_record(t[:5], {"y": t[:5]}).detail.endswith("too few")
    with pytest.raises(ValueError, match="at least one signal"):
        judge_record(t, {})


def test_random_linear_loops_against_their_poles():
    """The verdict against the truth from python-control's closed-loop poles, at a horizon of eight
    time constants of the slowest mode: every unstable loop diverging, no stable one."""
    rng = np.random.default_rng(11)
    wrong, counted = [], 0
    while counted < 30:
        order = int(rng.integers(1, 5))
        den = np.real(np.poly([-(10 ** rng.uniform(-0.7, 0.7)) if rng.random() > 0.25 else 0.0
                               for _ in range(order)]))
        P, k = ct.tf([1.0], den), 10 ** rng.uniform(-1, 1.3)
        p = ct.poles(ct.feedback(k * P, 1))
        lam = float(np.max(p.real))
        if abs(lam) < 0.02 * max(float(np.max(np.abs(p))), 0.1):
            continue  # marginal: its truth needs an infinite horizon
        counted += 1
        T = min(8 / float(np.min(np.abs(p.real))), 400.0)
        loop = Loop(P, k)
        h = loop.default_step(T)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", DivergenceWarning)
            v = loop.simulate(np.arange(int(round(T / h)) + 1) * h, r=1.0).verdict
        if (lam > 0) != v.diverging or (lam > 0 and abs(v.rate - lam) > 0.35 * lam):
            wrong.append((den, k, p, v))
    assert not wrong, wrong


def test_the_step_refinement_has_one_name():
    res = Loop(1 / (s + 1), 1.0).step(10.0)
    assert res.step_refinement["converged"] and not hasattr(res, "convergence")


# --- item 5: the circle criterion's plot ------------------------------------------------------

@pytest.mark.parametrize("loop", [pid_loop(1.0), pid_loop(0.68), Loop(1 / (s * (s + 1)), HIGS(1.0, 2.0), pre=2.0),
                                  Loop(1 / ((s + 1) * (s + 2)), FractionalHIGS(0.7, 1.0, 2.0), pre=3.0)],
                         ids=["pid 1", "pid 0.68", "type-1 plant", "certified"])
def test_the_nyquist_view_shows_what_decides(loop):
    cc = circle_criterion(loop)
    axes = cc.plot()
    assert isinstance(axes, np.ndarray) and axes.ndim == 1 and axes.size == 1
    (x0, x1), (y0, y1) = axes[0].get_xlim(), axes[0].get_ylim()
    inside = lambda z: x0 < z.real < x1 and y0 < z.imag < y1  # noqa: E731
    assert inside(complex(-1 / cc.k, 0)) and inside(0j)
    w, G = cc.decisive_point()
    assert inside(G) and 1 + cc.k * G.real <= cc.margin + 0.05 * max(1.0, abs(cc.margin))
    if 0 < cc.worst_omega < math.inf and cc.omega[0] < cc.worst_omega < cc.omega[-1]:
        assert w == cc.worst_omega and inside(cc.worst_G)  # an interior worst frequency: its own point
    low = abs(cc.G[0])  # the low-frequency gain: 6e5 in the PID loops, 2e4 with the type-1 plant
    span = max(x1 - x0, y1 - y0)
    assert span <= 10 * max(abs(G), 1 / cc.k)  # the decisive region fills the view
    if low > 1e3:
        assert span < 1e-2 * low  # not dominated by the low-frequency gain
    axes[0].figure.clf()


def test_a_periodic_record_drifting_by_rounding_is_not_diverging():
    """Started on an orbit, a simulation drifts to its own discretized orbit: changes over a period of 1e-8 of
    the swing that grow are not divergence (they were, with the floor relative to max|x| only); real growth is."""
    t = np.linspace(0, 20 * np.pi, 20001)
    drift = np.sin(2 * t) + 2e-8 * np.exp(0.05 * t) * np.sin(2 * t)
    assert judge_record(t, {"u": drift}, period=np.pi).state == "settled"
    growing = np.sin(2 * t) + 1e-4 * np.exp(0.2 * t) * np.sin(2 * t)
    assert judge_record(t, {"u": growing}, period=np.pi).state == "diverging"


HIGS_LOOP = Loop(1 / (s * (s + 1)), HIGS(1.0, 2.0))  # LMI-certified; settles to 1 (the issue's witness)


def test_the_certified_higs_loop_is_too_short_to_judge_at_one_second_and_settled_later():
    """At t_end = 1 s (1.4 of its time constants, 1/sqrt(2) s: the gain mode's poles, s^2 + s + 2) the rise from
    rest grows x2.45 from the middle third to the last: not evidence of divergence. No warning; the metrics are
    the record's (finite), with the note. At 30 s: settled at 1, the metrics about it."""
    assert HIGS_LOOP.time_constant() == pytest.approx(1 / math.sqrt(2), rel=1e-12)
    poles = ct.poles(ct.feedback(2 / (s * (s + 1)), 1))
    assert np.allclose(np.sort_complex(HIGS_LOOP.gain_mode_poles()), np.sort_complex(poles))
    with warnings.catch_warnings():
        warnings.simplefilter("error", DivergenceWarning)
        short = HIGS_LOOP.step(t_end=1.0)
    m = short.metrics()
    assert short.verdict.state == m["verdict"] == "too short to judge" and not short.verdict.diverging
    assert "time constants" in m["verdict_note"] and "too short to judge" in repr(short)
    assert all(math.isfinite(m[k]) for k in short.figures())
    assert m["final_value"] == short.y[-1] and m["tracking_error"] == pytest.approx(1 - short.y[-1])
    long_ = HIGS_LOOP.step(t_end=30.0)
    assert long_.verdict.state == "settled" and abs(long_.tracking_error) < 1e-3
    assert 0 < long_.settling_time < 20 and long_.overshoot > 0


@pytest.mark.parametrize("t_end, state", [(3.0, "too short to judge"), (40.0, "diverging")])
def test_a_truly_unstable_loop_is_diverging_over_enough_time_constants_at_its_pole(t_end, state):
    """1/(s - 1) behind 0.5: the closed-loop pole at s = 0.5 (time constant 2 s); over 20 time constants the
    envelope's fitted rate is the pole's, within 1 %; over 1.5 the record is too short to say."""
    loop = Loop(1 / (s - 1), 0.5)
    pole = float(np.max(ct.poles(ct.feedback(0.5 / (s - 1), 1)).real))
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        res = loop.step(t_end)
    assert res.verdict.state == state
    assert any(w.category is DivergenceWarning for w in caught) == (state == "diverging")
    assert abs(res.verdict.rate - pole) < 0.01 * pole


def test_the_sampled_loops_are_judged_against_their_own_time_constants():
    from higsym.discrete import DiscreteHIGS, SampledLoop

    Ts = 1e-3
    higs = SampledLoop(1 / (s * (s + 1)), DiscreteHIGS(1.0, 1.0, 2.0, T_s=Ts), T_s=Ts)
    assert higs.time_constant() == pytest.approx(1 / math.sqrt(2), rel=1e-3)  # the continuous gain mode's
    with warnings.catch_warnings():
        warnings.simplefilter("error", DivergenceWarning)
        short = higs.step(1.0)
    assert short.verdict.state == "too short to judge" and math.isfinite(short.metrics()["overshoot_pct"])
    assert higs.step(30.0).verdict.state == "settled"
    T = 0.01
    unstable = SampledLoop(1 / (s - 1), 0.5, T_s=T)
    z = math.exp(T) - 0.5 * (math.exp(T) - 1)  # the ZOH loop's pole: y' = e^T y + (e^T - 1)*0.5*(1 - y)
    with pytest.warns(DivergenceWarning):
        res = unstable.step(40.0)
    assert res.verdict.state == "diverging" and abs(res.verdict.rate - math.log(z) / T) < 0.01 * math.log(z) / T


def test_growth_from_rest_needs_several_time_constants():
    t = np.linspace(0, 20, 2001)
    assert judge_record(t, {"y": t**3}).state == "diverging"  # the thirds alone: a power of t looks exponential
    assert judge_record(t, {"y": t**3}, time_constant=10.0).state == "too short to judge"
    assert judge_record(t, {"y": np.exp(t)}, time_constant=1.0).state == "diverging"
    y_nan = np.exp(t)
    y_nan[-5:] = np.nan
    assert judge_record(t, {"y": y_nan}, time_constant=100.0).state == "diverging"  # not finite: whatever the length
    assert judge_record(t, {"y": 1 - np.exp(-t)}, time_constant=100.0).state == "settled"
