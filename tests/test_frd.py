"""Measured plants (control.FrequencyResponseData) in the loop's frequency-domain methods (issue 24, items 1-2).

Every FRD answer is checked against the parametric route: the same loop with the plant as a
model (python-control's evaluation of the TransferFunction), for a mass, a mass-spring-damper
with a resonance and a delay plant (its exact exp(-s*tau) response against a high-order Padé
model).
"""

import inspect
import math
import re

import control as ct
import numpy as np
import pytest

from higsym import HIGS
from higsym.frd import check_frd, coarse_near, curvature_bounds, interpolate, winding_number
from higsym.linear import evaluate, evaluate_with_error
from higsym.loop import HarmonicsNotCovered, Loop, circle_criterion, pid_loop
from higsym.orbit import periodic_orbit

s = ct.tf("s")
TAU = 2e-5
PADE = ct.tf(*ct.pade(TAU, 16))
OMEGA = 2 * math.pi * 200  # the PID loop's crossover
SAMPLES = 256  # the harmonic balance evaluates the parts at k*OMEGA, k = 1..SAMPLES/2
# the model's orbit sought as the measured loop's is (half-wave symmetric), where the solver offers the choice
HALF_WAVE = {"symmetry": "half-wave"} if "symmetry" in inspect.signature(periodic_orbit).parameters else {}


def exact(name, w):
    """The plants' exact frequency responses (the delay's by its formula, not by a rational model)."""
    jw = 1j * np.asarray(w, dtype=float)
    return {"mass": 1 / jw**2, "resonance": 1 / (jw**2 + 2 * 0.05 * 300 * jw + 300**2),
            "delay": np.exp(-jw * TAU) / jw**2}[name]


MODELS = {"mass": 1 / s**2, "resonance": 1 / (s**2 + 30 * s + 300**2), "delay": PADE / s**2}


def measured(name, grid):
    return ct.frd(exact(name, grid), grid)


def log_grid():
    return np.logspace(0, 6, 2000)


def harmonic_grid():
    """A measured-like grid that contains every harmonic the harmonic balance needs."""
    return np.unique(np.concatenate([log_grid(), OMEGA * np.arange(1, SAMPLES // 2 + 1)]))


def with_plant(plant):
    """The paper's PID loop around the given plant (its controller a model: pid_loop's parts)."""
    base = pid_loop(1.0)
    return Loop(plant, base.element, pre=base.pre, post=base.post, parallel=base.parallel)


# --- interpolation ------------------------------------------------------------------------------

def test_interpolation_on_the_grid_is_the_datum_and_between_points_close_with_a_bounding_estimate():
    w = log_grid()
    data = measured("resonance", w)
    on = interpolate(data, w[[0, 500, 1999]])
    assert np.array_equal(on.value, exact("resonance", w[[0, 500, 1999]])) and np.all(on.error == 0)
    x = np.sqrt(w[:-1] * w[1:])  # midpoints in log frequency: the farthest from the data
    r = interpolate(data, x)
    truth = exact("resonance", x)
    actual = np.abs(r.value - truth) / np.abs(truth)
    assert np.max(actual) < 1e-5
    # the estimate (cubic against linear) is larger than the cubic's own error, wherever the error is above rounding
    big = actual > 1e-12
    assert np.all(r.error[big] / np.abs(truth[big]) >= actual[big])


def test_evaluate_takes_frd_parts_and_models_alike():
    w = log_grid()
    for name in MODELS:
        x = 1j * np.array([3.0, 777.7, 12345.6])
        got, err = evaluate_with_error(measured(name, w), x)
        assert np.allclose(got, exact(name, x.imag), rtol=1e-6)
        # the bound holds and, on 333 points per decade, says the value is good to 1e-4
        assert np.all(np.abs(got - exact(name, x.imag)) <= err) and np.all(err < 1e-4 * np.abs(got))
    assert np.array_equal(evaluate_with_error(MODELS["mass"], 1j * np.ones(2))[1], np.zeros(2))


@pytest.mark.parametrize("omega, values, match", [
    ([1.0, 1.0, 2.0], [1, 1, 1], "strictly increasing"),
    ([2.0, 1.0], [1, 1], "strictly increasing"),
    ([0.0, 1.0], [1, 1], "positive"),
    ([1.0, 2.0], [1, np.nan], "finite values"),
])
def test_bad_frd_is_refused_naming_the_part(omega, values, match):
    with pytest.raises(ValueError, match="plant.*" + match):
        Loop(ct.frd(np.asarray(values, dtype=complex), omega), HIGS())


def test_mimo_frd_and_extrapolation_are_refused():
    data = ct.frd(np.ones((2, 1, 3), dtype=complex), [1.0, 2.0, 3.0])
    with pytest.raises(ValueError, match="plant .*SISO"):
        check_frd(data, "plant")
    with pytest.raises(ValueError, match=r"plant \(an FRD\) is known on \[1, 100\] rad/s; it is needed at 200"):
        interpolate(ct.frd(np.ones(5), np.logspace(0, 2, 5)), [200.0], "plant")
    with pytest.raises(ValueError, match="imaginary axis"):
        evaluate(ct.frd(np.ones(5), np.logspace(0, 2, 5)), np.array([1 + 1j]))


def test_winding_number_counts_turns():
    z = np.exp(1j * np.linspace(0, 2 * np.pi, 100, endpoint=False))
    assert winding_number(z) == 1 and winding_number(np.conj(z)) == -1 and winding_number(z + 3) == 0


# --- the loop's frequency-domain methods -----------------------------------------------------------

@pytest.mark.parametrize("name", list(MODELS))
def test_describing_function_loop_gain_and_sensitivity_match_the_model(name):
    w = np.logspace(0.5, 5, 37)
    a, b = with_plant(measured(name, log_grid())), with_plant(MODELS[name])
    La, Lb = (np.squeeze(x.loop_gain_df(w).frdata) for x in (a, b))
    assert np.max(np.abs(La - Lb) / np.abs(Lb)) < 1e-5
    Sa, Sb = (np.squeeze(x.sensitivity_df(w).frdata) for x in (a, b))
    assert np.max(np.abs(Sa - Sb) / np.abs(Sb)) < 1e-5


@pytest.mark.parametrize("name", list(MODELS))
def test_closed_loop_harmonics_from_exact_data_on_the_harmonics_match_the_model(name):
    """Item 2: closed-loop S_n to 1e-6*|S_1| for exact data on a grid that contains the harmonics."""
    ns = np.arange(1, 10, 2)
    a = with_plant(measured(name, harmonic_grid())).periodic_orbit(OMEGA, samples=SAMPLES)
    b = with_plant(MODELS[name]).periodic_orbit(OMEGA, samples=SAMPLES, **HALF_WAVE)
    Sa, Sb = a.hosidf("e", ns), b.hosidf("e", ns)
    assert np.max(np.abs(Sa - Sb)) < 1e-6 * abs(Sb[0])
    assert np.max(np.abs(a.hosidf("y", ns) - b.hosidf("y", ns))) < 1e-6 * abs(b.hosidf("y", 1))


def test_interpolated_data_stays_close_and_the_error_estimate_says_so():
    loop = with_plant(measured("resonance", log_grid()))
    ns = [1, 3, 5]
    a = loop.periodic_orbit(OMEGA, samples=128).hosidf("e", ns)
    b = with_plant(MODELS["resonance"]).periodic_orbit(OMEGA, samples=128, **HALF_WAVE).hosidf("e", ns)
    est = loop.interpolation_error(OMEGA, ns)
    assert est["n"].tolist() == ns and np.all(est["pre"] == 0) and np.all(est["plant"] > 0)
    assert np.max(np.abs(a - b)) < 1e-4 * abs(b[0])
    assert np.max(np.abs(a - b)) / abs(b[0]) <= 10 * float(np.max(est["G"])) + 1e-10


def test_harmonic_balance_beyond_the_data_is_refused_naming_the_plant():
    loop = with_plant(measured("mass", np.logspace(0, 4, 300)))
    with pytest.raises(ValueError, match=r"plant \(an FRD\) is known on \[1, 10000\] rad/s"):
        loop.periodic_orbit(OMEGA, samples=SAMPLES)


def test_time_domain_methods_refuse_measured_parts():
    loop = with_plant(measured("mass", log_grid()))
    for call in (lambda: loop.step(0.01), lambda: loop.sine(OMEGA, 0.01), lambda: loop.simulate(np.linspace(0, 1, 11)),
                 loop.fastest_rate, loop.linear_system_seen_by_element):
        with pytest.raises(ValueError, match="plant is measured data .* needs a model"):
            call()
    assert loop.is_measured and loop.measured == ("plant",) and "frd(2000 points" in repr(loop)


# --- the circle criterion ----------------------------------------------------------------------------

def test_circle_criterion_from_data_matches_the_model_for_a_stable_loop():
    plant = 1 / (s**2 + 2 * s + 4)
    model = Loop(plant, HIGS(1.0, 2.0), pre=3.0)
    w = np.logspace(-3, 4, 2000)
    data = Loop(ct.frd(np.squeeze(plant(1j * w)), w), HIGS(1.0, 2.0), pre=3.0)
    a, b = circle_criterion(data), circle_criterion(model)
    assert a.certified == b.certified and a.stable_linear_part
    assert a.stability_from.startswith("the data") and b.stability_from == "the poles of the model"
    assert abs(a.margin - b.margin) < 1e-3 * max(1.0, abs(b.margin))
    stated = circle_criterion(data, stable=False)
    assert not stated.certified and stated.stability_from == "stated by the user"


def test_circle_criterion_reads_an_integrator_in_the_data_as_not_stable():
    c = circle_criterion(Loop(measured("mass", log_grid()), HIGS(1.0, 2.0), pre=1 + s / 10))
    assert not c.stable_linear_part and "integrator" in c.stability_from and not c.certified


def test_circle_criterion_counts_encirclements_of_the_inner_loop():
    """A parallel branch that destabilizes the inner loop 1 + pre*P*parallel (data: an encirclement)."""
    plant = 1 / (s + 1) ** 3
    w = np.logspace(-3, 3, 3000)
    data = ct.frd(np.squeeze(plant(1j * w)), w)
    for gain in (2.0, 20.0):  # the inner loop k/(s + 1)^3 is unstable for k > 8
        a = circle_criterion(Loop(data, HIGS(1.0, 1.0), parallel=gain))
        b = circle_criterion(Loop(plant, HIGS(1.0, 1.0), parallel=gain))
        assert a.stable_linear_part == b.stable_linear_part == (gain < 8)


def test_closed_loop_hosidf_sweeps_a_measured_loop_like_the_model():
    plant = 1 / (s * (s + 1))
    w = np.logspace(-2, 3, 2000)
    data = Loop(ct.frd(np.squeeze(plant(1j * w)), w), HIGS(1, 2), pre=2.0)
    a = data.closed_loop_hosidf([0.5, 1.0, 2.0], n_max=5, samples=256, progress=False)
    b = Loop(plant, HIGS(1, 2), pre=2.0).closed_loop_hosidf([0.5, 1.0, 2.0], n_max=5, samples=256, progress=False)
    assert not a.failures and a.S.shape == (3, 3)
    assert np.max(np.abs(a.S - b.S) / np.abs(b.S[0])) < 1e-6
    assert np.max(np.abs(a.e_df - b.e_df) / np.abs(b.e_df[0])) < 1e-6


def test_a_measured_linear_element_makes_a_measured_linear_loop():
    C = 2 * (1 + s / 3) / (1 + s / 30)
    w = np.logspace(-2, 4, 2000)
    data = Loop(1 / (s * (s + 1)), ct.frd(np.squeeze(C(1j * w)), w))
    model = Loop(1 / (s * (s + 1)), C)
    assert data.is_linear and data.measured == ("element",)
    x = np.logspace(-1, 2, 13)
    Sa, Sb = (np.squeeze(lp.sensitivity_df(x).frdata) for lp in (data, model))
    assert np.max(np.abs(Sa - Sb) / np.abs(Sb)) < 1e-6
    with pytest.raises(ValueError, match="element is measured data"):
        data.step(1.0)


def test_what_a_measured_sweep_cannot_do_is_refused():
    w = np.logspace(-2, 3, 200)
    data = Loop(ct.frd(1 / (1j * w * (1j * w + 1)), w), HIGS(1, 2), pre=2.0)
    if "symmetry" in inspect.signature(periodic_orbit).parameters:
        with pytest.raises(ValueError, match="symmetry='none' needs the loop's parts at s -> 0"):
            data.closed_loop_hosidf([1.0], n_max=3, samples=64, symmetry="none")
        with pytest.raises(ValueError, match="plant is measured data .* stability .* needs a model"):
            data.closed_loop_hosidf([1.0], n_max=3, samples=64, stability=True)


# --- coarse data: the bound and the decisions on it (issue 31) ---------------------------------------

W0 = 10**0.7  # a resonance midway between the samples 10**(j/5) of 5 points per decade (on the 50-per-decade grid)


def coarse_plant(zeta=0.05):
    return W0**2 / ((s + 1) * (s**2 + 2 * zeta * W0 * s + W0**2))


def per_decade(points):
    return np.logspace(-2, 3, 5 * points + 1)


@pytest.mark.parametrize("points", [5, 50])
def test_interpolation_bound_holds_at_every_harmonic_on_coarse_grids(points):
    """True error <= stated at 128 harmonics of three base frequencies; the bound is inf (unresolved) only near
    the resonance, and at 5 points per decade it is inf there."""
    plant = coarse_plant()
    w = per_decade(points)
    loop = Loop(ct.frd(np.squeeze(plant(1j * w)), w), HIGS(1.0, 1.0), pre=2.0)
    model = Loop(plant, HIGS(1.0, 1.0), pre=2.0)
    flagged = []
    for omega in (0.05, 0.1234, 1.0):
        k = np.arange(1, 129)
        k = k[k * omega <= w[-1]]
        stated = loop.interpolation_error(omega, k)["G"]
        true = np.abs(loop.seen_by_element(k * omega) - model.seen_by_element(k * omega))
        true = true / np.abs(model.seen_by_element(k * omega))
        assert np.all(true <= stated)
        flagged.extend((k * omega)[~np.isfinite(stated)])
    flagged = np.array(flagged)
    if points == 5:
        assert flagged.size and np.all((flagged > W0 / 10) & (flagged < W0 * 10))
        assert np.any(np.abs(np.log(flagged / W0)) < 0.2)
    else:
        assert flagged.size == 0


def test_a_phase_jump_between_samples_is_unresolved():
    """Damping 0.01 at 50 points per decade: the phase falls by most of 180 degrees within about one interval."""
    w = per_decade(50)
    K, resolved, bend = curvature_bounds(w, np.squeeze(coarse_plant(0.01)(1j * w)))
    lo, hi = w[:-1][~resolved], w[1:][~resolved]  # the unresolved intervals: within the stencils around W0
    spacing = math.log(10) / 50
    assert lo.size and np.all(np.log(lo / W0) > -3.01 * spacing) and np.all(np.log(hi / W0) < 3.01 * spacing)
    assert np.max(bend) > 1 and np.all(np.isfinite(K))
    assert coarse_near(ct.frd(np.squeeze(coarse_plant(0.01)(1j * w)), w)) == pytest.approx(W0, rel=0.05)


@pytest.mark.parametrize("k_h", [0.2, 1.0])
def test_circle_criterion_from_coarse_data_holds_for_the_true_plant_or_says_too_coarse(k_h):
    """5 points per decade: not certified, too coarse near the resonance (the spline alone would read the curve
    between the samples); 50 and 500: the margin from data is at most the model's (the worst case holds)."""
    plant = coarse_plant()
    reference = circle_criterion(Loop(plant, HIGS(1.0, k_h)))
    for points in (5, 50, 500):
        w = per_decade(points)
        c = circle_criterion(Loop(ct.frd(np.squeeze(plant(1j * w)), w), HIGS(1.0, k_h)))
        if points == 5:
            assert not c.certified and c.margin == -math.inf
            assert abs(math.log(c.too_coarse_near / W0)) < math.log(10) / 5
            assert str(c).startswith(f"not certified: the data are too coarse near omega = {c.too_coarse_near:.4g}")
        else:
            assert c.too_coarse_near is None and c.margin <= reference.margin
            assert not c.certified or reference.certified
    # the model's own check: certified at k_h = 0.2, not at 1 (a margin computed by python-control's evaluation)
    G = np.squeeze(plant(1j * np.logspace(-2, 3, 200001)))
    assert reference.certified == bool(1 + k_h * np.min(G.real) > 0)


# --- the harmonics the data cover (issue 31) -----------------------------------------------------------

def type1_measured(top):
    plant = 1 / (s * (s + 1))
    w = np.logspace(-2, math.log10(top), 1000)
    return Loop(ct.frd(np.squeeze(plant(1j * w)), w), HIGS(1, 2), pre=2.0), Loop(plant, HIGS(1, 2), pre=2.0)


@pytest.mark.parametrize("omega", [1.0, 10.0])
def test_measured_closed_loop_default_takes_the_harmonics_the_data_cover(omega):
    """Data to 1000 rad/s: the default balance takes samples/2 <= 1000/omega and agrees with the model's balance
    at 2048 samples; it warns (naming the highest covered harmonic) and notes the rest's estimated share."""
    data, model = type1_measured(1000.0)
    with pytest.warns(HarmonicsNotCovered, match=r"harmonics up to k = (\d+) \(the highest covered\)"):
        a = data.closed_loop_hosidf([omega], progress=False)
    assert a.samples // 2 * omega <= 1000.0 < (a.samples // 2 + 2) * omega and not a.failures
    assert a.n[-1] <= a.samples // 4
    b = model.closed_loop_hosidf([omega], n_max=int(a.n[-1]), samples=2048, progress=False, symmetry="half-wave")
    share = float(re.search(r"hold an estimated (\S+) of the error", a.notes[omega]).group(1))
    # what the model's finer balance adds is within the estimated share of the harmonics left out (plus the solver)
    assert np.max(np.abs(a.S - b.S)) / abs(b.S[0, 0]) <= max(share, 1e-9)
    assert f"harmonics up to k = {a.samples // 2} of omega" in a.notes[omega]


def test_measured_closed_loop_refusal_names_the_samples_that_answer():
    data, _ = type1_measured(1000.0)
    with pytest.raises(ValueError, match=r"samples = 2048 needs .* 1024 rad/s, beyond the data .* use samples <= 2000"):
        data.closed_loop_hosidf([1.0], samples=2048, progress=False)
    with pytest.raises(ValueError, match=r"harmonic 25 of omega = 40 rad/s.* ask for omega <= 31.25 rad/s"):
        data.closed_loop_hosidf([40.0], progress=False)


def test_measured_closed_loop_notes_where_the_data_do_not_resolve_the_harmonics():
    """The coarse resonance plant: the orbit is found from the spline, and the note says the data do not resolve G
    near the resonance; on dense data the note gives the bound, and it holds against the model's G."""
    plant = coarse_plant()
    w = per_decade(5)
    r = Loop(ct.frd(np.squeeze(plant(1j * w)), w), HIGS(1, 2), pre=2.0).closed_loop_hosidf(
        [1.0], n_max=5, samples=256, progress=False)
    where = float(re.search(r"do not resolve G near (\S+) rad/s", r.notes[1.0]).group(1))
    assert abs(math.log(where / W0)) < math.log(10) / 5
    w = per_decade(500)
    dense = Loop(ct.frd(np.squeeze(plant(1j * w)), w), HIGS(1, 2), pre=2.0)
    r = dense.closed_loop_hosidf([1.0], n_max=5, samples=256, progress=False)
    bound = float(re.search(r"bound on G at those harmonics: at most (\S+) \(relative\)", r.notes[1.0]).group(1))
    k = np.arange(1, 129)
    model = Loop(plant, HIGS(1, 2), pre=2.0)
    true = np.abs(dense.seen_by_element(k * 1.0) - model.seen_by_element(k * 1.0)) / np.abs(model.seen_by_element(k))
    assert np.max(true) <= bound * (1 + 0.05)  # the note rounds the bound to two digits
