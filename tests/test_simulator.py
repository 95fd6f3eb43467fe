"""Route 3: the simulator against the closed forms, and its own properties."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.optimize import brentq

from higsym import FractionalHIGS, simulate, simulated_harmonics
from higsym.timedomain.events import INTEGRATOR, LOWER_GAIN, UPPER_GAIN
from higsym.timedomain.operators import spectral_derivative

GRID = [(a, w, wh, kh) for a in (0.05, 0.2, 0.5, 0.8, 1.0) for w in (1e-3, 1e-1, 1.0, 10.0, 1e3)
        for wh, kh in ((1.0, 1.0), (3.0, 0.5))]


@pytest.mark.parametrize("alpha,omega,omega_h,k_h", GRID)
def test_closed_form_matches_simulated_fft(alpha, omega, omega_h, k_h):
    m = FractionalHIGS(alpha, omega_h, k_h)
    r = simulated_harmonics(m, omega, 25, samples=2**20)
    N = m.hosidf(np.arange(1, 26), omega)
    assert r.steady_state_change < 1e-10
    err = np.max(np.abs(r.N - N)) / abs(N[0])
    assert err <= 1e-8, (m.regime(omega), err)


def test_every_regime_is_on_the_grid():
    regimes = {FractionalHIGS(a, wh, kh).regime(w) for a, w, wh, kh in GRID}
    assert regimes >= {"gain", "integrator-gain"}
    # and the integrator regime (alpha = 0) is checked here
    m = FractionalHIGS(0.0, 1.0, 2.0)
    r = simulated_harmonics(m, 5.0, 9, samples=2**12)
    np.testing.assert_allclose(r.N, m.hosidf(np.arange(1, 10), 5.0), atol=1e-13)


def test_gain_regime_stays_in_upper_gain_mode():
    """Eq. gamma < 0 here: the printed F_2 keeps u = k_h*e for the whole period."""
    m = FractionalHIGS(0.5, 1.0, 1.0)
    w = 0.1
    assert m.regime(w) == "gain"
    t = np.arange(4096) * (2 * np.pi / w / 4096)
    sim = simulate(m, t, np.sin(w * t), periods=2)
    assert set(np.unique(sim.mode)) == {UPPER_GAIN}
    np.testing.assert_allclose(sim.u, sim.e, atol=1e-15)


def _multisine(draw_amps, draw_phases, odd_only):
    ks = np.array([1, 3, 5, 7]) if odd_only else np.array([1, 2, 3, 5])
    return ks, np.asarray(draw_amps), np.asarray(draw_phases)


@settings(max_examples=30)
@given(alpha=st.floats(0.0, 1.0), omega_h=st.floats(0.1, 10.0), k_h=st.floats(0.1, 10.0),
       amps=st.lists(st.floats(0.0, 1.0), min_size=4, max_size=4),
       phases=st.lists(st.floats(0.0, 6.283), min_size=4, max_size=4), odd_only=st.booleans())
def test_multisine_sector_continuity_symmetry(alpha, omega_h, k_h, amps, phases, odd_only):
    ks, amps, phases = _multisine(amps, phases, odd_only)
    amps[0] = max(amps[0], 0.2)
    n = 2048
    t = np.arange(n) * (2 * np.pi / n)
    e = sum(a * np.sin(k * t + p) for k, a, p in zip(ks, amps, phases))
    sim = simulate(FractionalHIGS(alpha, omega_h, k_h), t, e, periods=2)
    scale = np.max(np.abs(e))
    tol = 1e-9 * scale * max(k_h, 1)
    u, ee = sim.u, sim.e
    assert np.all(u * ee >= -tol * scale)  # same sign as e
    assert np.all(np.abs(u) <= k_h * np.abs(ee) + tol)  # |u| <= k_h |e|
    # continuity: no step larger than the largest rate of either mode allows
    h = t[1] - t[0]
    rate = max(k_h * np.max(np.abs(spectral_derivative(e, h, 1.0))),
               omega_h * np.max(np.abs(spectral_derivative(e, h, 1.0 - alpha))))
    assert np.max(np.abs(np.diff(u))) <= 1.05 * rate * h + tol
    if odd_only:  # half-wave symmetric input: u(t + T/2) = -u(t) in the second period
        second = u[n:]
        np.testing.assert_allclose(second[n // 2:], -second[: n // 2], atol=1e-9 * scale * max(k_h, 1))


def test_fig_HIGS_multisine_mode_trace():
    """Paper's Fig. fig.HIGS: HIGS (alpha = 1, omega_h = k_h = 1), e = sin t + 0.7 sin 3t."""
    m = FractionalHIGS(1, 1.0, 1.0)
    n = 8192
    t = np.arange(n) * (2 * np.pi / n)
    e = np.sin(t) + 0.7 * np.sin(3 * t)
    sim = simulate(m, t, e, periods=2)
    modes = set(np.unique(sim.mode))
    assert LOWER_GAIN not in modes and modes == {INTEGRATOR, UPPER_GAIN}  # Remark: F_3 never at alpha = 1
    ev = [(ts, md) for ts, md in sim.events if ts >= 2 * np.pi]
    prim = lambda s: -np.cos(s) - 0.7 / 3 * np.cos(3 * s)  # noqa: E731  antiderivative of e
    for (ts, md), (te, _) in zip(ev, ev[1:] + [(4 * np.pi, None)]):
        sel = (sim.t >= ts) & (sim.t < te)
        if md == UPPER_GAIN:
            np.testing.assert_allclose(sim.u[sel], sim.e[sel], atol=1e-14)
        else:
            u_s = np.interp(ts, sim.t, sim.u) if ts > sim.t[0] else 0.0
            u_s = 0.0 if abs(np.sin(ts) + 0.7 * np.sin(3 * ts)) < 1e-12 else u_s
            exact = u_s + prim(sim.t[sel]) - prim(ts)
            np.testing.assert_allclose(sim.u[sel], exact, atol=1e-4)  # u_s read off the grid
    # the integrator catches the sector at each switch to gain mode: continuity at the event
    for ts, md in ev:
        if md == UPPER_GAIN:
            i = np.searchsorted(sim.t, ts)
            assert abs(sim.u[i - 1] - sim.e[i - 1]) < 5e-3


@pytest.mark.parametrize("omega,omega_h,k_h", [(1.0, 1.0, 1.0), (0.2, 2.0, 0.5), (30.0, 1.0, 3.0)])
def test_alpha1_against_exact_piecewise_higs(omega, omega_h, k_h):
    """Exact HIGS solution: u = (omega_h/omega)(1 - cos(omega t)) until it meets k_h sin(omega t)."""
    g = brentq(lambda x: (omega_h / omega) * (1 - np.cos(x)) - k_h * np.sin(x), 1e-9, np.pi - 1e-12)
    n = 4096
    t = np.arange(n) * (2 * np.pi / omega / n)
    sim = simulate(FractionalHIGS(1, omega_h, k_h), t, np.sin(omega * t), periods=2)
    tau = (omega * sim.t) % (2 * np.pi)
    half = tau % np.pi
    sgn = np.where(tau < np.pi, 1.0, -1.0)
    exact = sgn * np.where(half < g, (omega_h / omega) * (1 - np.cos(half)), k_h * np.sin(half))
    np.testing.assert_allclose(sim.u, exact, atol=1e-12 * max(k_h, omega_h / omega))


def test_causal_method_at_alpha1_equals_periodic():
    """D^0 e = e, so the causal simulation from rest equals the periodic one (up to interpolation)."""
    m = FractionalHIGS(1, 1.0, 1.0)
    n = 4000
    t = np.arange(2 * n) * (2 * np.pi / n)
    e = np.sin(t)
    causal = simulate(m, t, e, method="causal")
    periodic = simulate(m, t[:n], e[:n], periods=2)
    assert np.max(np.abs(causal.u - periodic.u)) < 1e-5


def test_causal_method_approaches_periodic_steady_state():
    m = FractionalHIGS(0.5, 1.0, 1.0)
    n = 1000
    periods = 12
    t = np.arange(periods * n) * (2 * np.pi / n)
    e = np.sin(t)
    causal = simulate(m, t, e, method="causal")
    periodic = simulate(m, t[:n], e[:n], periods=periods)
    d = np.abs(causal.u - periodic.u).reshape(periods, n).max(axis=1)
    assert d[-1] < 0.5 * d[1] and d[-1] < 0.05  # the causal memory transient decays


@pytest.mark.parametrize("bad,match", [
    (lambda m: simulate(m, np.arange(8.0), np.r_[np.ones(7), np.nan]), "finite"),
    (lambda m: simulate(m, np.r_[0.0, 2.0, 1.0, 3.0, 4.0], np.ones(5)), "increasing"),
    (lambda m: simulate(m, np.r_[0.0, 1.0, 3.0, 4.0, 5.0], np.ones(5)), "uniform"),
    (lambda m: simulate(m, np.arange(8.0), np.ones(7)), "same length"),
    (lambda m: simulated_harmonics(m, 1.0, 0), "n_max"),
    (lambda m: simulate(m, np.arange(8.0), np.ones(8), method="euler"), "method"),
    (lambda m: simulate(m, np.arange(8.0), np.ones(8), u0=5.0), "u0"),
])
def test_bad_input(bad, match):
    with pytest.raises(ValueError, match=match):
        bad(FractionalHIGS(0.5, 1.0, 1.0))
