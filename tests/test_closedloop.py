"""The PID example (Section IV): linear limit against python-control, convergence, the paper's claim."""

import math

import numpy as np
import pytest

from higsym import FractionalHIGS
from higsym.paper.closedloop import ALPHAS, DEFAULT_STEP, convergence_study, linear_reference, step_response
from higsym.timedomain.stepper import Stepper


@pytest.fixture(scope="module")
def responses():
    return {a: step_response(a) for a in ALPHAS}


@pytest.fixture(scope="module")
def projection_responses():
    return {a: step_response(a, variant="projection") for a in ALPHAS}


def test_alpha_0_matches_python_control_ideal_loop(responses):
    r = responses[0.0]
    ref = linear_reference(r.t)
    assert np.max(np.abs(r.y - ref)) <= 1e-3 * 1.0  # final value 1
    assert abs(r.overshoot - (ref.max() - 1) * 100) < 0.05


@pytest.mark.parametrize("variant", ["paper", "projection"])
@pytest.mark.parametrize("a", [0.3, 0.68, 1.0, 0.0])
def test_online_element_agrees_with_the_closed_form_in_open_loop(a, variant):
    """The stepper used in the loop, driven by a sine from rest, tends to eq. Df and the HOSIDFs."""
    w, M, periods = 2.0, 4096, 12
    k_h = 1.0 if a else 2.0
    h = 2 * np.pi / w / M
    H = Stepper(FractionalHIGS(a, 1.0, k_h), h, periods * M, variant=variant)
    t = np.arange(periods * M) * h
    u = np.array([H.step(np.sin(w * tj)) for tj in t])
    N = 2j * np.fft.rfft(u[-M:])[[1, 3, 5]] / M
    ref = FractionalHIGS(a, 1.0, k_h).hosidf(np.array([1, 3, 5]), w)
    assert np.max(np.abs(N - ref)) <= 1e-4 * abs(ref[0])


@pytest.mark.parametrize("variant", ["paper", "projection"])
@pytest.mark.parametrize("a", ALPHAS)
def test_halving_the_step_changes_the_metrics_by_less_than_0_1_percent(a, variant):
    c = convergence_study(a, DEFAULT_STEP, variant=variant)
    assert c["overshoot_change"] < 1e-3
    if math.isfinite(step_response(a, step=DEFAULT_STEP, variant=variant).settling_time):
        assert c["settling_time_change"] < 1e-3
    else:  # not settled within t_end at either step
        assert math.isinf(step_response(a, step=DEFAULT_STEP / 2, variant=variant).settling_time)


def test_metrics_and_the_papers_claim_with_the_projection_variant(projection_responses):
    os = {a: r.overshoot for a, r in projection_responses.items()}
    st = {a: r.settling_time for a, r in projection_responses.items()}
    # every nonlinear integrator has less overshoot than the linear one ...
    assert all(os[a] < os[0.0] for a in ALPHAS[1:])
    # ... but overshoot does not fall monotonically with alpha: it is least near alpha = 0.4
    assert min(os, key=os.get) == 0.4 and os[1.0] > os[0.4]
    # settling time: the HIGS (alpha = 1) settles fastest; small alphas settle slower than linear
    assert min(st, key=st.get) == 1.0 and st[0.1] > st[0.0]
    for r in projection_responses.values():  # the control peaks at t = 0+, the PD impulse through the lag
        assert r.peak_control == pytest.approx(r.u[0])


def test_metrics_and_the_papers_claim_with_the_paper_variant(responses):
    """The paper's regions keep H on u = k_h*v after the PD's impulse (second condition of F_2)."""
    os = {a: r.overshoot for a, r in responses.items()}
    st = {a: r.settling_time for a, r in responses.items()}
    # overshoot rises with alpha from 0.1 to 0.9 and exceeds the linear loop's from alpha = 0.7 on
    fractional = [0.1, 0.2, 0.4, 0.7, 0.9]
    assert all(os[a] < os[b] for a, b in zip(fractional, fractional[1:]))
    assert os[0.4] < os[0.0] < os[0.7]
    # the HIGS (the variants coincide at alpha = 1) settles fastest
    assert min(st, key=st.get) == 1.0
    # the control effort peaks later than t = 0+ where H stays on its gain face the longest
    assert responses[0.9].peak_control > responses[0.9].u[0]
    for r in responses.values():
        assert r.rise_time > 0 and r.t.shape == r.y.shape == r.u.shape


def test_the_variants_coincide_for_the_higs_and_the_linear_loop(responses, projection_responses):
    for a in (0.0, 1.0):
        np.testing.assert_allclose(responses[a].y, projection_responses[a].y, rtol=0, atol=1e-12)


@pytest.mark.parametrize("a", [0.4, 0.9])
def test_compressed_memory_matches_full_memory_in_the_loop(a):
    full = step_response(a, t_end=0.01, memory="full")
    fast = step_response(a, t_end=0.01, memory="compressed")
    assert np.max(np.abs(full.y - fast.y)) < 1e-8


def test_bad_input():
    for kwargs, word in [({"alpha": 1.5}, "alpha"), ({"alpha": 0.5, "t_end": -1}, "t_end"),
                         ({"alpha": 0.5, "step": 0}, "step"), ({"alpha": 0.5, "t_end": 1e-5}, "step")]:
        with pytest.raises(ValueError, match=word):
            step_response(**kwargs)


def test_a_slow_fractional_tail_is_still_moving_not_settled_with_an_infinite_settling_time():
    """alpha = 0.4, projection form, ideal PD: y(0.05 s) = 0.975, 2.5 % short of the steady state 1 that the
    integrator enforces, while its last third moves 0.1 % of its range. It was "settled" with settling time inf;
    it is still moving (a longer record, run independently here, is still creeping up to 1), and every settled
    row has a finite settling time."""
    r = step_response(0.4, 0.05, DEFAULT_STEP, variant="projection")
    assert r.final == 1.0 and r.verdict.state == "still moving" and math.isinf(r.settling_time)
    assert 0.97 < r.y[-1] < 0.98 and "steady state" in r.verdict.detail
    longer = step_response(0.4, 0.2, 4e-6, variant="projection")
    assert r.y[-1] < longer.y[-1] < 1.0 and longer.y[-1] > longer.y[int(0.75 * longer.y.size)]
    settled = step_response(1.0, 0.05, DEFAULT_STEP)
    assert settled.verdict.state == "settled" and math.isfinite(settled.settling_time)
