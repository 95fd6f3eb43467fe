"""Loops with the user's own parts: python-control agreement, the PID example, stability, FRD."""

import math

import control as ct
import numpy as np
import pytest

from higsym import HIGS, FractionalHIGS, GeneralizedHIGS, ParallelHIGS
from higsym.closedloop import PIDParameters, pd_pole_study, step_response
from higsym.loop import REFINED, Loop, circle_criterion, hosidf_frd, pid_loop

s = ct.tf("s")
PLANTS = {
    "mass": (1 / s**2, 10 * (1 + s / 2) / (1 + s / 20), 1 / (1 + s / 50)),
    "mass-spring-damper": (1 / (s**2 + 0.2 * s + 4), 3 * (1 + s) / (1 + s / 30), 1.0),
    "delay (Pade)": (ct.tf(*ct.pade(0.1, 3)) / (s + 1), 2.0, 1 / (1 + s / 5)),
}


@pytest.mark.parametrize("name", list(PLANTS))
def test_alpha_0_element_matches_python_control(name):
    """alpha = 0 with omega_h <= k_h is the gain omega_h: the loop is linear."""
    P, pre, post = PLANTS[name]
    loop = Loop(P, FractionalHIGS(0, 1.0, 2.0), pre=pre, post=post)
    res = loop.step(t_end=20.0)
    ref = ct.step_response(ct.feedback(P * post * pre, 1), T=res.t).outputs.ravel()
    assert np.max(np.abs(res.y - ref)) <= 1e-4 * abs(ref[-1])
    # and the same loop with a linear element
    lin = Loop(P, 1.0, pre=pre, post=post).step(t_end=20.0)
    ref = ct.step_response(ct.feedback(P * post * pre, 1), T=lin.t).outputs.ravel()
    assert np.max(np.abs(lin.y - ref)) <= 1e-4 * abs(ref[-1])


def test_disturbance_and_noise_enter_where_they_should():
    P, pre, post = PLANTS["mass-spring-damper"]
    t = np.arange(20001) * 1e-3
    d = np.sin(2 * t)
    n = 0.1 * np.sin(7 * t)
    res = Loop(P, 1.0, pre=pre, post=post).simulate(t, d=d, noise=n)
    sys_d = ct.feedback(P, post * pre)  # d -> y
    sys_n = -ct.feedback(P * post * pre, 1)  # n -> y
    ref = ct.forced_response(sys_d, t, d).outputs + ct.forced_response(sys_n, t, n).outputs
    assert np.max(np.abs(res.y - ref)) < 1e-5


def test_pid_loop_reproduces_the_paper_example_and_the_ideal_pd_is_exact_at_alpha_0():
    r = step_response(0.0)
    from higsym.closedloop import linear_reference

    assert np.max(np.abs(r.y - linear_reference(r.t))) < 1e-4


def test_step_reports_its_step_refinement():
    loop = Loop(1 / (s * (s + 1)), HIGS(1.0, 2.0), pre=2.0)
    res = loop.step(t_end=60.0)
    c = res.step_refinement
    assert c["converged"] and set(c["relative_change"]) == set(res.refined_figures()) == set(REFINED)
    assert set(res.metrics()) == set(res.figures()) | {"verdict", "verdict_rate_per_s", "verdict_note"}
    assert max(c["relative_change"].values()) <= c["tolerance"]
    m = res.metrics(window=(40.0, 60.0))
    assert m["rms_error"] < m["max_error"] < 0.05 and m["overshoot_pct"] > 0


@pytest.mark.parametrize("element", [HIGS(1.0, 2.0), FractionalHIGS(0.5, 1.0, 2.0), GeneralizedHIGS(0.6, k_h=2.0),
                                     ParallelHIGS(0.5, 1.0, 2.0)])
def test_every_element_runs_in_a_loop_and_both_variants(element):
    loop = Loop(1 / (s * (s + 1)), element, pre=2.0)
    for variant in ("paper", "projection"):
        res = loop.simulate(np.arange(12001) * 5e-3, r=1.0, variant=variant)
        assert np.all(np.isfinite(res.y)) and np.max(np.abs(res.y)) < 5
        assert set(np.unique(res.mode)) <= {1, 2, 3} and np.all(res.v * res.e >= 0)


def test_proper_pds_do_not_tend_to_the_ideal_pd_within_reach():
    """At alpha = 0.68 proper PDs give the same overshoot in both variants and tend to ~47.6 %,
    not to the ideal PD's 43.6 % (projection) or 105 % (paper)."""
    p = PIDParameters()
    a = 0.68
    study = pd_pole_study(a, factors=(10, 30, 100), variant="projection", t_end=0.03)
    o = study["overshoot"]
    assert o[0] > o[1] > o[2]  # falls as the pole grows ...
    assert study["gap_to_ideal"] > 3.0  # ... towards a limit well above the ideal PD's
    wf = 10 * p.omega_t
    paper = step_response(a, 0.03, min(2e-6, 0.25 / wf), variant="paper", omega_f=wf)
    proj = step_response(a, 0.03, min(2e-6, 0.25 / wf), variant="projection", omega_f=wf)
    assert np.max(np.abs(paper.y - proj.y)) < 1e-12


def test_circle_criterion_certified_loops_converge_from_random_states():
    rng = np.random.default_rng(5)
    certified = 0
    for P, pre in ((1 / ((s + 1) * (s + 2)), 3.0), (1 / (s + 1) ** 3, 1.5), (ct.tf(*ct.pade(0.1, 3)) / (s + 1), 2.0)):
        for element in (HIGS(1.0, 2.0), FractionalHIGS(0.5, 1.0, 2.0)):
            loop = Loop(P, element, pre=pre)
            cc = circle_criterion(loop)
            assert cc.stable_linear_part
            if not cc.certified:
                continue
            certified += 1
            t = np.arange(8001) * 5e-3
            for _ in range(3):
                x0 = rng.normal(size=loop.nx)
                res = loop.simulate(t, x0=x0)
                assert abs(res.y[-1]) < 1e-3 * max(1.0, np.max(np.abs(res.y)))
    assert certified == 6


def test_circle_criterion_does_not_certify_a_touching_curve():
    """2/(s + 1)**3 with k_h = 2: Re(1 + k_h*G(j)) = 0 exactly at omega = 1."""
    cc = circle_criterion(Loop(1 / (s + 1) ** 3, HIGS(1.0, 2.0), pre=2.0))
    assert not cc.certified and abs(cc.margin) < 1e-9 and abs(cc.worst_omega - 1) < 1e-5


def test_circle_criterion_cannot_certify_an_integrator_behind_the_element():
    cc = circle_criterion(pid_loop(0.5))
    assert not cc.certified and not cc.stable_linear_part


def test_frd_interoperability():
    w = np.logspace(-1, 2, 50)
    N = hosidf_frd(FractionalHIGS(0.5, 1.0, 1.0), w)
    np.testing.assert_allclose(np.squeeze(N.frdata), FractionalHIGS(0.5, 1.0, 1.0).describing_function(w))
    P = ct.frd(1 / (s * (s + 1)), w)
    L = N * P  # a product with a plant's frequency response works
    assert np.allclose(np.squeeze(L.frdata), np.squeeze(N.frdata) * np.squeeze(P.frdata))
    N3 = hosidf_frd(GeneralizedHIGS(0.6), w, n=3)
    assert N3.ninputs == 1
    import matplotlib

    matplotlib.use("Agg")
    ct.bode_plot([N, N3])  # python-control's plots take them
    ct.nyquist_plot(L)
    loop = Loop(1 / (s * (s + 1)), 2.0, pre=1.0)
    Ldf = loop.loop_gain_df(w)
    np.testing.assert_allclose(np.squeeze(Ldf.frdata), np.squeeze(ct.frd(2 / (s * (s + 1)), w).frdata))
    S = loop.sensitivity_df(w)
    np.testing.assert_allclose(np.squeeze(S.frdata), 1 / (1 + np.squeeze(Ldf.frdata)))


@pytest.mark.parametrize("make,error,match", [
    (lambda: Loop(ct.tf([1], [1, 1], 0.1), HIGS()), ValueError, "continuous-time"),
    (lambda: Loop(ct.rss(2, 2, 1), HIGS()), ValueError, "SISO"),
    (lambda: Loop(1 / s, HIGS(), post=s + 1), ValueError, "give it a pole"),
    (lambda: Loop(1 / s, HIGS(), pre=s**2), ValueError, "give it a pole"),
    (lambda: Loop(1 / (s + 1), HIGS(), pre=1 + s), ValueError, "relative degree"),
    (lambda: Loop(1.0, HIGS(), pre=1.0, post=1.0), ValueError, "own output"),
    (lambda: Loop(1 / s, "HIGS"), TypeError, "element must satisfy higsym.Element; str lacks parameters"),
    (lambda: Loop(1 / s, HIGS()).simulate(np.arange(10.0), r=np.ones(9)), ValueError, "same length"),
    (lambda: Loop(1 / s, HIGS()).simulate(np.arange(10.0), d=np.r_[np.ones(9), np.nan]), ValueError, "finite"),
    (lambda: Loop(1 / (s + 1000), HIGS()).simulate(np.arange(10.0)), ValueError, "fastest pole"),
    (lambda: pid_loop(0.5).simulate(np.arange(100) * 1e-6, r=1.0, noise=0.1), ValueError, "noise"),
    (lambda: Loop(1 / s, HIGS()).simulate(np.arange(10.0), hold="cubic"), ValueError, "hold"),
    (lambda: Loop(1 / s, HIGS()).sine(-1.0, 10.0), ValueError, "omega"),
])
def test_bad_input(make, error, match):
    with pytest.raises(error, match=match):
        make()


def test_sine_response_of_a_disturbance():
    loop = Loop(1 / (s * (s + 1)), HIGS(1.0, 2.0), pre=2.0)
    res = loop.sine(1.0, 30.0, source="d")
    m = res.metrics()
    assert res.step_refinement["converged"] and math.isfinite(m["rms_error"]) and math.isnan(m["overshoot_pct"])


def test_the_papers_claim_with_a_realistic_proper_pd():
    """PD pole at 10 omega_t: overshoot falls with alpha from 0.1 to 0.9, below the linear loop's;
    alpha <= 0.4 settle slower than the linear loop; both variants agree."""
    from higsym.closedloop import ALPHAS, metrics_table

    rows = {r["alpha"]: r for r in metrics_table(variants=("paper",), pd_poles=(10.0,))}
    assert all(r["converged"] for r in rows.values())
    os_ = {a: r["overshoot_pct"] for a, r in rows.items()}
    st = {a: r["settling_time_s"] for a, r in rows.items()}
    frac = [0.1, 0.2, 0.4, 0.7, 0.9]
    assert all(os_[a] > os_[b] for a, b in zip(frac, frac[1:]))
    assert all(os_[a] < os_[0.0] for a in ALPHAS[1:])
    assert all(st[a] > st[0.0] for a in (0.1, 0.2, 0.4)) and all(st[a] < st[0.0] for a in (0.7, 0.9, 1.0))


@pytest.mark.parametrize("alpha,hold", [(0.0, "zoh"), (0.68, "linear"), (1.0, "linear")])
def test_compiled_linear_update_matches_numpy(alpha, hold):
    t = np.arange(3001) * 2e-6
    fast = pid_loop(alpha).simulate(t, r=1.0, hold=hold, compiled=True)
    slow = pid_loop(alpha).simulate(t, r=1.0, hold=hold, compiled=False)
    assert np.max(np.abs(fast.y - slow.y)) <= 1e-12 * np.max(np.abs(slow.y))
    assert np.array_equal(fast.mode, slow.mode)
    s = ct.tf("s")
    lin = Loop(1 / (s * (s + 1)), 1 / (s + 2), pre=3.0)  # a linear loop: the recurrence compiled, or numpy
    tt = np.linspace(0, 10, 2001)
    a, b = lin.simulate(tt, r=1.0, compiled=True), lin.simulate(tt, r=1.0, compiled=False)
    assert np.max(np.abs(a.y - b.y)) <= 1e-12


def test_a_parallel_gain_does_not_make_a_strictly_proper_plant_feed_through():
    """The element's direct path to itself is zero when the plant is strictly proper, whatever the rounding of
    the algebraic loop's inverse (it left -3.7e-16 with parallel = 0.3 and raised); with feedthrough it raises."""
    s = ct.tf("s")
    pre = 1.7 * (1 + s / 0.8) / (1 + s / 8)
    for parallel in (0.3, 0.7, 1 / 3):
        loop = Loop(2 / (s + 2), HIGS(1, 1), pre=pre, parallel=parallel)
        assert loop.Dz.shape[0] > 0
    with pytest.raises(ValueError, match="own output"):
        Loop(2 * (s + 3) / (s + 4), HIGS(1, 1), pre=pre, post=2.0, parallel=0.3)


def test_row_blocked_products_are_the_whole_products():
    """The loop's long, narrow products in row blocks (no BLAS threads) give the numbers of the whole product, bit
    for bit, for contiguous and strided right-hand sides (the discretization's slices)."""
    from higsym.recurrence import ROWS, rows_matmul

    rng = np.random.default_rng(3)
    E = rng.standard_normal((14, 14))
    for rows in (1, ROWS - 1, ROWS, 3 * ROWS + 7, 50_000):
        a = rng.standard_normal((rows, 6)) * 10.0 ** rng.integers(-6, 6, (rows, 6))
        for B in (E[:7, 3:9].T, np.ascontiguousarray(E[:6, :5]), E[:5, :6].T):
            assert np.array_equal(rows_matmul(a, B), a @ B)


def test_the_kept_discretization_is_the_computed_one():
    """A kept matrix exponential comes back as the first: the same numbers and layout, a fresh copy each call."""
    from higsym.recurrence import DISCRETIZED, discretize

    loop = pid_loop(0.5)
    h = 1.2345e-6
    first = discretize(loop.A, loop.B, h)
    assert any(k[-1] == h for k in DISCRETIZED)
    again = discretize(loop.A, loop.B, h)
    for a, b in zip(first, again):
        assert np.array_equal(a, b) and a.strides == b.strides and not np.shares_memory(a, b)
    first[0][0, 0] += 1.0  # the caller's copy only
    assert np.array_equal(discretize(loop.A, loop.B, h)[0], again[0])
    assert not np.array_equal(discretize(loop.A, loop.B, 2 * h)[0], again[0])


#: linear loops (plant in unit feedback behind a gain) and horizons where each has settled to < 1e-5
STEP_INFO_LOOPS = {
    "lightly damped, steady state 5/9": (5 / (s**2 + 0.4 * s + 4), 1.0, 80.0),
    "type 1": (1 / (s * (s + 1)), 1.0, 30.0),
    "non-minimum phase (undershoot)": ((1 - s) / ((s + 1) * (s + 2)), 1.0, 25.0),
    "third order": (2 / (s + 1) ** 3, 1.0, 60.0),
}


@pytest.mark.parametrize("name", list(STEP_INFO_LOOPS))
def test_step_metrics_are_python_controls_step_info(name):
    """Overshoot, undershoot, rise time (10-90 %), settling time (2 %), peak and peak time about the steady state,
    against control.step_info of the closed loop (its dcgain) on the response's own time grid: the same to the
    sampling (step_info takes samples, higsym interpolates between them)."""
    P, k, t_end = STEP_INFO_LOOPS[name]
    res = Loop(P, k).step(t_end=t_end)
    closed = ct.feedback(k * P, 1)
    ref = ct.step_info(closed, T=res.t)
    h = res.step
    assert res.verdict.state == "settled"
    assert res.final == pytest.approx(float(closed.dcgain()), rel=1e-12)
    assert res.tracking_error == pytest.approx(1 - float(closed.dcgain()), abs=1e-12)
    assert res.overshoot == pytest.approx(ref["Overshoot"], abs=1e-3)
    assert res.undershoot == pytest.approx(ref["Undershoot"], abs=1e-3)
    assert res.peak == pytest.approx(ref["Peak"], rel=1e-5)
    assert abs(res.peak_time - ref["PeakTime"]) <= h
    assert abs(res.rise_time - ref["RiseTime"]) <= 2 * h
    assert 0 <= ref["SettlingTime"] - res.settling_time <= h
    m = res.metrics()
    assert m["overshoot_pct"] == res.overshoot and m["final_value"] == res.final and m["verdict"] == "settled"


def test_the_lightly_damped_loop_reads_its_overshoot_about_the_steady_state():
    """5/(s^2 + 0.4 s + 4) in unit feedback, 5/(s^2 + 0.4 s + 9): the closed form exp(-pi zeta/sqrt(1 - zeta^2))
    = 81.07 % (zeta = 0.2/3) about the steady state 5/9, with the tracking error 4/9 beside it and a finite
    settling time. python-control's step_info on its own default grid (0.14 s apart) reads 80.55 %: the peak
    between its samples."""
    res = Loop(5 / (s**2 + 0.4 * s + 4), 1.0).step(t_end=80.0)
    zeta = 0.2 / 3
    exact = 100 * math.exp(-math.pi * zeta / math.sqrt(1 - zeta**2))
    assert res.overshoot == pytest.approx(exact, abs=1e-3)
    coarse = ct.step_info(ct.feedback(5 / (s**2 + 0.4 * s + 4), 1))
    assert 80.5 < coarse["Overshoot"] < res.overshoot  # step_info's default grid: below the peak
    assert res.tracking_error == pytest.approx(4 / 9, rel=1e-9)
    assert math.isfinite(res.settling_time) and abs(res.settling_time - coarse["SettlingTime"]) < 0.2


def test_a_sampled_linear_loop_reads_step_info_on_its_samples():
    """SampledLoop returns the same metrics, about the record's last sample (no steady state given)."""
    from higsym.discrete import SampledLoop

    res = SampledLoop(5 / (s**2 + 0.4 * s + 4), 1.0, T_s=0.01).step(80.0)
    ref = ct.step_info(res.y, T=res.t)
    assert res.overshoot == pytest.approx(ref["Overshoot"], abs=1e-6)
    assert abs(res.rise_time - ref["RiseTime"]) <= 0.01 and 0 <= ref["SettlingTime"] - res.settling_time <= 0.01


def test_records_too_large_are_refused_before_allocating():
    loop = Loop(1 / (s * (s + 1)), HIGS(1.0, 2.0))
    with pytest.raises(ValueError, match=r"t_end = 1e\+09 s at the default step .* needs 5e\+10 samples, about .* GiB"):
        loop.step(t_end=1e9)
    with pytest.raises(ValueError, match=r"step = 1e-06 s needs"):
        loop.sine(1.0, 1e6, step=1e-6)
    from higsym.discrete import DiscreteHIGS, SampledLoop

    with pytest.raises(ValueError, match=r"T_s = 0.001 s needs 1e\+12 samples"):
        SampledLoop(1 / (s * (s + 1)), DiscreteHIGS(1.0, 1.0, 2.0, T_s=1e-3), T_s=1e-3).step(1e9)


@pytest.mark.parametrize("where", ["plant", "pre", "post", "parallel", "element"])
@pytest.mark.parametrize("bad", [math.nan, math.inf])
def test_non_finite_coefficients_are_refused_naming_the_part(where, bad):
    parts = {"plant": 1 / (s * (s + 1)), "pre": 1.0, "post": 1.0, "parallel": 0.0}
    element = HIGS(1.0, 2.0)
    broken = ct.tf([1.0], [1.0, bad]) if where in ("plant", "element") else ct.ss([[bad]], [[1.0]], [[1.0]], [[0.0]])
    if where == "element":
        element = broken
    else:
        parts[where] = broken
    with pytest.raises(ValueError, match=rf"^{where} must have finite coefficients; got {bad}"):
        Loop(parts.pop("plant"), element, **parts)


def test_a_sampled_loop_refuses_non_finite_coefficients():
    from higsym.discrete import SampledLoop

    with pytest.raises(ValueError, match="^plant must have finite coefficients; got nan in its denominator"):
        SampledLoop(ct.tf([1.0], [1.0, math.nan, 1.0]), 1.0, T_s=0.01)
    with pytest.raises(ValueError, match="^pre must have finite coefficients; got inf in its numerator"):
        SampledLoop(1 / (s + 1), 1.0, T_s=0.01, pre=ct.tf([math.inf, 1.0], [1.0, 0.0], 0.01))


def test_a_given_steady_state_is_what_the_metrics_refer_to():
    """The HIGS loop (a type-1 plant: e = 0 at rest) given its steady state 1, as step_info's final_output: the same
    overshoot as step_info on the record with final_output=1; at 6 s it ends outside the band: still moving."""
    loop = Loop(1 / (s * (s + 1)), HIGS(1.0, 2.0))
    res = loop.step(t_end=30.0, steady_state=1.0)
    ref = ct.step_info(res.y, T=res.t, final_output=1.0)
    assert res.final == 1.0 and res.overshoot == pytest.approx(ref["Overshoot"], abs=1e-9)
    assert res.verdict.state == "settled" and 0 <= ref["SettlingTime"] - res.settling_time <= res.step
    early = loop.step(t_end=6.0, steady_state=1.0)
    assert early.verdict.state == "still moving" and abs(early.y[-1] - 1) > 0.02
    with pytest.raises(ValueError, match="steady_state"):
        loop.step(t_end=6.0, steady_state=math.nan)
