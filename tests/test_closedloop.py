"""The PID example (Section IV): linear limit against python-control, convergence, the paper's claim."""

import math

import numpy as np
import pytest

from higsym import FractionalHIGS
from higsym.closedloop import (ALPHAS, DEFAULT_STEP, OnlineFractionalHIGS, convergence_study, linear_reference,
                               step_response)


@pytest.fixture(scope="module")
def responses():
    return {a: step_response(a) for a in ALPHAS}


def test_alpha_0_matches_python_control_ideal_loop(responses):
    r = responses[0.0]
    ref = linear_reference(r.t)
    assert np.max(np.abs(r.y - ref)) <= 1e-3 * 1.0  # final value 1
    assert abs(r.overshoot - (ref.max() - 1) * 100) < 0.05


@pytest.mark.parametrize("a", [0.3, 0.68, 1.0, 0.0])
def test_online_element_agrees_with_the_closed_form_in_open_loop(a):
    """The projection form used in the loop, driven by a sine from rest, tends to eq. Df and the HOSIDFs."""
    w, M, periods = 2.0, 4096, 12
    k_h = 1.0 if a else 2.0
    h = 2 * np.pi / w / M
    H = OnlineFractionalHIGS(a, 1.0, k_h, h, periods * M)
    t = np.arange(periods * M) * h
    u = np.array([H.step(j, np.sin(w * tj)) for j, tj in enumerate(t)])
    N = 2j * np.fft.rfft(u[-M:])[[1, 3, 5]] / M
    ref = FractionalHIGS(a, 1.0, k_h).hosidf(np.array([1, 3, 5]), w)
    assert np.max(np.abs(N - ref)) <= 1e-4 * abs(ref[0])


@pytest.mark.parametrize("a", ALPHAS)
def test_halving_the_step_changes_the_metrics_by_less_than_0_1_percent(a):
    c = convergence_study(a, DEFAULT_STEP)
    assert c["overshoot_change"] < 1e-3
    if math.isfinite(step_response(a, step=DEFAULT_STEP).settling_time):
        assert c["settling_time_change"] < 1e-3
    else:  # not settled within t_end at either step
        assert math.isinf(step_response(a, step=DEFAULT_STEP / 2).settling_time)


def test_metrics_and_the_papers_claim(responses):
    os = {a: r.overshoot for a, r in responses.items()}
    st = {a: r.settling_time for a, r in responses.items()}
    # every nonlinear integrator has less overshoot than the linear one ...
    assert all(os[a] < os[0.0] for a in ALPHAS[1:])
    # ... but overshoot does not fall monotonically with alpha: it is least near alpha = 0.4
    assert min(os, key=os.get) == 0.4 and os[1.0] > os[0.4]
    # settling time: the HIGS (alpha = 1) settles fastest; small alphas settle slower than linear
    assert min(st, key=st.get) == 1.0 and st[0.1] > st[0.0]
    for r in responses.values():
        assert r.peak_control == pytest.approx(r.control[0]) and r.rise_time > 0
        assert r.t.shape == r.y.shape == r.control.shape


def test_bad_input():
    for kwargs, word in [({"alpha": 1.5}, "alpha"), ({"alpha": 0.5, "t_end": -1}, "t_end"),
                         ({"alpha": 0.5, "step": 0}, "step"), ({"alpha": 0.5, "t_end": 1e-5}, "step")]:
        with pytest.raises(ValueError, match=word):
            step_response(**kwargs)
