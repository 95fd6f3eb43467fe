"""The PID loop's transition band (issue 26, docs/orbits.md): the orbit without half-wave symmetry at
alpha = 0.68, the symmetric orbits of alpha = 1 checked against simulations started on them, and orbit
stability with fractional memory (issue 23) against the approach measured in simulations of the loop."""

import math
import re
import time
import warnings

import control as ct
import numpy as np
import pytest

from higsym import HIGS, FractionalHIGS
from higsym.loop import Loop, pid_loop
from higsym.orbit import OrbitError, closed_loop_hosidf, diagnose, periodic_orbit, verify_orbit

s = ct.tf("s")
#: the frequency of the paper's PID sweep (40 log-spaced from 50 to 1e4 rad/s) where the symmetric orbit fails
BAND = float(np.logspace(np.log10(50.0), 4, 40)[3])


def simulated_periods(loop, omega, periods, steps):
    """The error's harmonics 0..6 over each period of the loop simulated from rest (independent of the solver)."""
    T = 2 * math.pi / omega
    t = np.arange(periods * steps + 1) * (T / steps)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        res = loop.simulate(t, r=np.sin(omega * t))
    e = res.e[:-1].reshape(periods, steps)
    return np.fft.rfft(e, axis=1)[:, :7] / steps


@pytest.fixture(scope="module")
def band_orbit():
    """The orbit on every harmonic directly (``symmetry="none"``) at 1024 samples per period: the fast route (the
    mean agrees with 2048 samples to 1e-7 of itself); the default search at 2048 is in the slow tests."""
    return periodic_orbit(pid_loop(0.68), BAND, samples=1024, symmetry="none")


def test_the_band_orbit_has_a_mean_and_even_harmonics_and_newton_converges_on_it(band_orbit):
    o = band_orbit
    assert abs(BAND - 75.157) < 1e-3
    assert not o.half_wave_symmetric and o.residual <= 1e-12 and "half-wave symmetric" in o.notes[0]
    S = o.hosidf("e", [1, 2, 3, 4])
    assert abs(o.mean("e")) > 0.05 * abs(S[0]) and abs(S[1]) > 1e-3 * abs(S[0])
    # its mirror image -e(t + T/2) is the other orbit: the same odd harmonics, the even ones and the mean negated
    mirror = o.alternatives[0]["e"]
    assert np.allclose(mirror[1::2], o.harmonics["e"][1::2]) and np.allclose(mirror[0::2], -o.harmonics["e"][0::2])
    # the loop's mean balance: the integrators take no mean, so the element's output has none (its row of the
    # residual is the mean of w, held to the tolerance relative to |V_1|)
    assert abs(o.harmonics["w"][0]) <= 1e-12 * abs(o.harmonics["v"][1])
    assert abs(o.signals["e"].mean() - o.mean("e")) < 1e-12


def test_a_long_simulation_from_rest_settles_next_to_the_band_orbit(band_orbit):
    """Independent route: the loop simulated from rest (compressed memory) for 300 periods. Its mean and its
    harmonics, the even ones included, approach the orbit's; near the symmetry-breaking bifurcation the
    approach is slow (docs/orbits.md), so the bound is loose, but a half-wave symmetric steady state would
    have no mean and no even harmonics at all."""
    o = band_orbit
    X = simulated_periods(pid_loop(0.68), BAND, 300, 1000)
    last = X[-1]
    assert abs(last[0].real - o.harmonics["e"][0].real) < 0.05 * abs(o.harmonics["e"][0])
    for k in (1, 3):
        assert abs(last[k] - o.harmonics["e"][k]) < 2e-3 * abs(o.harmonics["e"][1])
    assert abs(last[2]) > 0.5 * abs(o.harmonics["e"][2])
    # settling toward the orbit: the distance of the mean falls over the record
    d = np.abs(X[:, 0].real - o.harmonics["e"][0].real)
    assert d[-1] < d[50]


@pytest.mark.slow
def test_the_band_orbit_attracts_and_diagnose_sees_the_asymmetry(band_orbit):
    st = band_orbit.stability(steps_per_period=400, history=100)
    assert st.verdict == "attracting" and np.max(np.abs(st.multipliers)) <= 1 + st.margin
    d = diagnose(pid_loop(0.68), BAND)
    assert d["kind"] == "not half-wave symmetric" and abs(d["mean"]) > 0.5 * abs(band_orbit.mean("e"))


@pytest.mark.slow
def test_the_paper_sweep_has_a_value_at_every_frequency_of_the_band(band_orbit):
    """The default search (symmetric first, then every harmonic) at the sweep's 2048 samples per period."""
    r = closed_loop_hosidf(pid_loop(0.68), [BAND], n_max=11, progress=False)
    assert not r.failures and np.all(np.isfinite(r.S)) and not r.symmetric[0] and BAND in r.notes
    assert abs(r.mean[0] - band_orbit.mean("e")) < 1e-6 * abs(r.mean[0]) and r.even[0] > 0
    assert abs(r.S[0, 0] - band_orbit.hosidf("e", 1)) < 1e-6 * abs(r.S[0, 0])


def test_a_frequency_without_an_orbit_is_diagnosed_quickly():
    """alpha = 0.68 at 30 rad/s (docs/orbits.md, Low frequencies): no start converges (the fine simulation start's
    Newton converges linearly and stalls), and the error lists every start with its residual history and why it
    gave up, the CPU spent against the budget, and what a short simulation shows (a slowly settling steady state
    whose even harmonics are still there). The budget (1 CPU-s of Newton here) bounds the search."""
    t0 = time.perf_counter()
    with pytest.raises(OrbitError, match="Diagnosis: .*not half-wave symmetric") as info:
        periodic_orbit(pid_loop(0.68), 30.0, starts=("df",), all_starts=False, budget=1.0)
    assert time.perf_counter() - t0 < 30  # about 2 s on an idle machine
    text = str(info.value)
    assert "df: residual" in text and "simulation (100 periods): residual" in text
    assert re.search(r"after \d+ iterations \([0-9.e, -]+; (not quadratic|not contracting|no descent|stalled)", text)
    assert "of a budget of 1 CPU-s" in text


def test_the_band_orbit_at_512_samples_is_found_from_the_fine_simulation_start(band_orbit):
    """At 512 samples per period the 100-period simulation start does not lead Newton to the band's orbit; the start
    simulated at a four times finer step does, and the orbit agrees with the 1024-sample one to the sampling's
    error (the mean to 1e-5 of itself, S_1 to 1e-6)."""
    o = periodic_orbit(pid_loop(0.68), BAND, samples=512, starts=("df",), all_starts=False)
    assert "fine step" in o.start and not o.half_wave_symmetric and o.residual <= 1e-12
    assert abs(o.mean("e") - band_orbit.mean("e")) < 1e-5 * abs(band_orbit.mean("e"))
    assert abs(o.hosidf("e", 1) - band_orbit.hosidf("e", 1)) < 1e-6 * abs(band_orbit.hosidf("e", 1))


@pytest.mark.slow
@pytest.mark.parametrize("omega", [float(x) for x in np.logspace(np.log10(50.0), 4, 40)[2:5]])
def test_alpha_one_band_orbits_agree_with_simulations_started_on_them(omega):
    """alpha = 1 has no memory: the loop's simulation starts on the orbit. The orbit at 4096 samples per period
    (the band's 20 switches per period need them for 1e-6) against steps 32000/64000/128000 per period."""
    o = pid_loop(1.0).periodic_orbit(omega, samples=4096, starts=("df",), all_starts=False)
    with warnings.catch_warnings():  # loop.py's judge of a 4-period record can call it diverging (a false alarm)
        warnings.simplefilter("ignore", RuntimeWarning)
        c = verify_orbit(o, n_max=25, steps_per_period=(32000, 64000, 128000, 256000))
    assert c.started_on_orbit and c.extrapolated[0] < 1e-6 and np.max(c.extrapolated[1:]) < 1e-6
    st = o.stability()
    assert st.verdict == "attracting"


def test_stability_with_fractional_memory_matches_the_approach_of_a_simulation():
    """The loop of issue 23 with a fractional-order HIGS: its orbit at 0.3 rad/s attracts. The compressed period
    map's largest loop multiplier against the ratio per period of the first harmonic's distance to the orbit in a
    simulation of the loop from rest (Loop.simulate, compressed memory: an independent route)."""
    loop = Loop(ct.tf([1], [1, 0.2, 1]), FractionalHIGS(0.5, 1, 1), pre=1 + 0.3 / s)
    o = loop.periodic_orbit(0.3)
    st = o.stability(steps_per_period=400, history=100, check_periods=8)
    assert st.verdict == "attracting" and st.loop.size >= 1
    X = simulated_periods(loop, 0.3, 40, 400)[:, 1]
    d = np.abs(X - X[-1])[:30]
    ratio = float((d[20] / d[8]) ** (1 / 12))
    assert abs(st.largest - ratio) < 0.15 * ratio
    assert abs(st.approach - st.largest) < 0.15 * st.largest


def test_an_unstable_orbit_is_flagged_and_a_simulation_leaves_it():
    """The same loop with the HIGS (alpha = 1): the orbit exists but repels (a multiplier outside the unit circle);
    a simulation started on it moves away."""
    loop = Loop(ct.tf([1], [1, 0.2, 1]), HIGS(1, 1), pre=1 + 0.3 / s)
    o = loop.periodic_orbit(0.3)
    st = o.stability()
    assert st.verdict == "unstable" and st.largest > 1.2
    x0, state = o.state(o.integrator_midpoint())
    T = 2 * math.pi / 0.3
    t = o.t[o.integrator_midpoint()] + np.arange(6 * 400 + 1) * (T / 400)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        res = loop.simulate(t, r=np.sin(0.3 * t), x0=x0, element_state=state)
    e = res.e[:-1].reshape(6, 400)
    drift = np.max(np.abs(e - e[0]), axis=1)
    growth = float((drift[5] / drift[2]) ** (1 / 3))  # per period, once the start's own error has faded
    assert drift[-1] > 4 * drift[1] and abs(growth - st.largest) < 0.3 * st.largest
    r = closed_loop_hosidf(loop, [0.3], n_max=5, progress=False, stability=True)
    assert r.stable.tolist() == ["unstable"]
    assert closed_loop_hosidf(loop, [0.3], n_max=5, progress=False).stable.tolist() == ["unverified"]
    assert r.plot()[0].get_legend_handles_labels()[1][-1] == "orbit unstable"


# --- the loop's multipliers set apart from the memory's (the band, alpha = 0.68) --------------------------------

def test_memory_multipliers_are_counted_out_of_a_dense_bare_spectrum():
    """Each exponential of the compressed kernel gives two multipliers next to its bare mode, the local window
    some next to 0; a loop multiplier inside the bare modes' range (where each real value is near some bare mode)
    is the one left over."""
    from higsym.orbits.stability import memory_multipliers

    T = 2 * math.pi / 75.0
    bare = np.exp(-np.geomspace(1e-8, 1e4, 120) * T)
    loop = np.array([0.931, 0.0044, -2.3e-5, 0.5 + 0.2j, 0.5 - 0.2j])
    memory = np.concatenate([bare, bare + 0.02 * (1 - bare) * bare, np.full(30, 1e-12)])
    mu = np.concatenate([memory, loop])
    own = memory_multipliers(mu, bare, memory.size, 1e-4)
    assert sorted(mu[~own].tolist(), key=abs) == sorted(loop.tolist(), key=abs)
    # a multiplier just outside the unit circle, among the memory's crowding at 1, is the loop's
    mu = np.concatenate([mu, [1 + 2e-4]])
    own = memory_multipliers(mu, bare, memory.size, 1e-4)
    assert not own[-1] and np.count_nonzero(~own) == loop.size + 1


def test_the_band_orbits_loop_multiplier_is_the_approach_of_the_recurrence_started_next_to_it(band_orbit):
    """The PID loop's slow mode (0.93 a period; the orbit at alpha = 1 has 0.926 there, exact) is the loop's, not
    the memory's, whose modes crowd at 1: before, every multiplier was classed with the memory (the largest
    1.000000, the loop's set empty, the verdict "attracting" whatever the loop did). Checked by the compressed
    period map iterated from the orbit and from next to it along that multiplier's eigenvector."""
    st = band_orbit.stability(steps_per_period=400, history=100, check_periods=10)
    assert st.verdict == "attracting" and st.loop.size >= 1 and np.all(np.abs(st.memory) <= 1 + st.margin)
    assert 0.9 < st.largest < 0.97 and abs(st.loop[0].imag) < 1e-9
    assert abs(st.approach - st.largest) < 1e-3 * st.largest
    assert np.count_nonzero(np.abs(st.multipliers) > st.largest + 1e-9) > 10  # the memory's, above it


@pytest.mark.slow
@pytest.mark.parametrize("omega", [74.0, 76.9])
def test_the_asymmetric_branch_attracts_across_the_band(band_orbit, omega):
    """At both ends of the band the orbit without half-wave symmetry attracts by its multipliers (0.931 and
    0.935 a period). At 76.9 rad/s the recurrence started next to it approaches at that rate (to 6e-4): the
    loop started on the orbit there leaves it (docs/orbits.md) not by an instability, its start is off. At
    74.0 rad/s that start is off the most (the mean of e of the other sign after one period) and the two
    trajectories, far from the orbit for their first periods, approach at 0.918 (10 periods), 0.926 (30): not
    the orbit's linearization, so not compared here (docs/orbits.md)."""
    o = band_orbit
    for w in np.linspace(BAND, omega, 4)[1:]:
        o = periodic_orbit(pid_loop(0.68), float(w), samples=1024, starts=(o,), all_starts=False, fallback=False)
    assert not o.half_wave_symmetric
    st = o.stability(steps_per_period=400, history=100, check_periods=10)
    assert st.verdict == "attracting" and 0.9 < st.largest < 0.97
    if omega > BAND:
        assert abs(st.approach - st.largest) < 3e-3 * st.largest


def test_alpha_one_floquet_multipliers_are_the_decay_of_a_simulation_started_next_to_the_orbit():
    """Without memory the multipliers are those of the simulated period map: a simulation started next to the
    orbit (Loop.simulate, an independent route) decays at the leading one once the fast modes (0.004 a period) are
    gone. The difference step was one for all states, 1e-6 of the largest (the plant's velocity, 77), hundreds of
    swings of the smallest (1e-7): 0.9256 instead of 0.9471 here."""
    loop = pid_loop(1.0)
    o = periodic_orbit(loop, BAND, samples=2048, all_starts=False)
    st = o.stability()
    assert st.verdict == "attracting" and 0.9 < st.largest < 0.99
    idx = o.integrator_midpoint()
    x0, state = o.state(idx)
    T, M, P = 2 * math.pi / BAND, 2000, 16
    t = o.t[idx] + np.arange(P * M + 1) * (T / M)
    runs = []
    for factor in (1.0, 1.0 + 1e-4):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            runs.append(loop.simulate(t, r=np.sin(BAND * t), x0=x0 * factor, element_state=state).e[:-1])
    d = np.max(np.abs((runs[1] - runs[0]).reshape(P, M)), axis=1)
    ratio = float((d[-1] / d[4]) ** (1 / (P - 5)))
    assert abs(ratio - st.largest) < 2e-3 * st.largest
