"""higsym.bifurcation (issue 26): continuation in omega, folds, period doublings, subharmonic orbits, and the PID
loop's band checked against the loop's recurrence started on the orbit.

Reference systems with known bifurcations (PolynomialElement, memoryless, exact periodic map):

* Duffing's hardening resonance ``y'' + 0.1 y' + 2 y + y^3 = sin(omega t)``: two folds; checked against the folds
  of the one-harmonic balance (the discriminant of its cubic in ``Y^2``, an independent closed form) and against
  the multipliers of the simulated period map (``Loop.simulate``, not the harmonic balance) at the located folds.
* The quadratic oscillator ``y'' + 0.02 y' + 2 y - y^2 + y^3 = 0.5 sin(omega t)``: its period-T orbit doubles near
  twice the natural frequency; the period-2T orbit born there is solved by the subharmonic harmonic balance and
  checked against a simulation of the loop started on it and one from rest.
"""

import math
import warnings

import control as ct
import numpy as np
import pytest

from higsym.bifurcation import (
    STOP_REASONS,
    Branch,
    ContinuationWarning,
    PolynomialElement,
    continue_orbit,
    steady_states,
    subharmonic_orbit,
)
from higsym.loop import Loop, pid_loop
from higsym.orbit import PeriodicOrbit, periodic_orbit

s = ct.tf("s")
BAND = float(np.logspace(np.log10(50.0), 4, 40)[3])  # 75.157 rad/s, docs/orbits.md


def duffing():
    return Loop(1 / (s**2 + 0.1 * s + 1), PolynomialElement(c3=1.0), parallel=1.0)


def quadratic():
    return Loop(1 / (s**2 + 0.02 * s + 1), PolynomialElement(c2=1.0, c3=1.0), parallel=1.0)


def one_harmonic_folds():
    """Frequencies where the cubic 0.5625 z^3 + 1.5 a z^2 + (a^2 + b^2) z - 1 = 0 (z = Y^2, a = 2 - w^2, b = 0.1 w)
    changes its number of positive roots: the folds of the one-harmonic balance of Duffing's equation."""
    def roots(w):
        a, b = 2 - w * w, 0.1 * w
        r = np.roots([0.5625, 1.5 * a, a * a + b * b, -1.0])
        return int(np.sum((np.abs(r.imag) < 1e-9) & (r.real > 0)))

    grid = np.linspace(1.5, 3.5, 2001)
    counts = np.array([roots(w) for w in grid])
    folds = []
    for i in np.flatnonzero(np.diff(counts)):
        lo, hi = grid[i], grid[i + 1]
        for _ in range(50):
            mid = 0.5 * (lo + hi)
            lo, hi = (mid, hi) if roots(mid) == counts[i] else (lo, mid)
        folds.append(0.5 * (lo + hi))
    return sorted(folds)


@pytest.fixture(scope="module")
def duffing_branch():
    o = duffing().periodic_orbit(1.2, source="d", samples=64, starts=("df",), all_starts=False)
    return continue_orbit(o, 4.0, ds=0.05, ds_max=0.3, stability={"steps_per_period": 1000})


def test_duffing_folds_agree_with_the_one_harmonic_balance_and_the_simulated_multipliers(duffing_branch):
    b = duffing_branch
    folds = [e for e in b.events if e.kind == "fold"]
    assert [e.kind for e in b.events] == ["fold", "fold"]
    upper, lower = folds[0].omega, folds[1].omega
    ref_lower, ref_upper = one_harmonic_folds()
    # the one-harmonic balance lacks the third harmonic (|Y_3/Y_1| ~ 1e-2 here): the folds agree to about that
    assert abs(upper - ref_upper) < 1e-2 * ref_upper and abs(lower - ref_lower) < 1e-2 * ref_lower
    assert abs(upper - ref_upper) > 1e-6  # and they are not the same computation
    for e in folds:  # the multiplier at the fold, from the simulated period map (2000 steps per period)
        assert abs(e.multiplier - 1) < 3e-3 and e.tolerance < 1e-5
    # between the folds the branch runs back (d omega/ds < 0) and repels: one real multiplier above 1
    back = b.d_omega < 0
    assert np.any(back) and all(v == "unstable" for v, m in zip(b.verdicts, back) if m)
    assert all(v == "attracting" for v, m in zip(b.verdicts, back) if not m)
    assert np.all(b.omega[back] < upper) and np.all(b.omega[back] > lower)


def test_duffing_hysteresis_in_a_simulation(duffing_branch):
    """Independent of the continuation: inside the fold interval a simulation started on the upper orbit stays
    there, just above the upper fold it falls to the lower branch."""
    loop = duffing()
    b = duffing_branch
    upper = b.events[0].omega
    i = int(np.flatnonzero(b.d_omega > 0)[np.argmax(b.omega[b.d_omega > 0] * (b.omega[b.d_omega > 0] < upper))])
    o = b.orbits[i]  # the last point of the upper branch before the fold (within 2e-3 of it)
    assert upper - 2e-3 * upper < o.omega < upper
    x0, _ = o.state(0)
    for w, stays in ((o.omega, True), (upper * 1.005, False)):
        T = 2 * math.pi / w
        t = np.arange(150 * 400 + 1) * (T / 400)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            res = loop.simulate(t, d=np.sin(w * t), x0=x0)
        swing = float(np.max(np.abs(res.y[-400:])))
        assert (swing > 2.0) == stays, (w, swing)


@pytest.mark.slow
def test_period_doubling_and_the_subharmonic_born_there():
    loop = quadratic()
    o = loop.periodic_orbit(2.2, source="d", amplitude=0.5, samples=64, starts=("df",), all_starts=False,
                            symmetry="none")
    assert not o.half_wave_symmetric  # v**2 gives the orbit a mean and even harmonics
    b = continue_orbit(o, 3.2, ds=0.02, ds_max=0.02, stability=True)
    pds = [e for e in b.events if e.kind == "period doubling"]
    assert len(pds) == 2 and [e.kind for e in b.events] == ["period doubling"] * 2
    for e in pds:
        assert abs(e.multiplier + 1) < 1e-3 and e.tolerance < 1e-4
    lo, hi = pds[0].omega, pds[1].omega
    inside = (b.omega > lo) & (b.omega < hi)
    assert np.any(inside) and all(b.verdicts[i] == "unstable" for i in np.flatnonzero(inside))
    # the period-2T orbit inside the tongue: genuine, attracting, and the subharmonic is born at the doubling
    w = 0.5 * (lo + hi)
    sub = subharmonic_orbit(loop, w, 2, source="d", amplitude=0.5, samples=128)
    assert sub.genuine and sub.residual < 1e-11
    mu, verdict = sub.stability()
    assert verdict == "attracting"
    # checked against the loop simulated from its state for 20 periods of 2T (fine steps, memoryless element)
    T2 = 2 * 2 * math.pi / w
    M = 4000
    t = np.arange(20 * M + 1) * (T2 / M)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        res = loop.simulate(t, d=0.5 * np.sin(w * t), x0=sub.linear_state(0.0))
    Y = np.fft.rfft(res.y[-M - 1:-1]) / M
    scale = abs(sub.harmonics["y"][1])
    assert np.max(np.abs(Y[:8] - sub.harmonics["y"][:8])) < 1e-5 * scale
    # near the doubling the subharmonic's amplitude vanishes as sqrt(omega - omega_pd) (a supercritical doubling)
    near = subharmonic_orbit(loop, lo + 0.01, 2, source="d", amplitude=0.5, samples=128, start=sub)
    ratio = (abs(sub.harmonics["y"][1]) / abs(near.harmonics["y"][1])) ** 2
    assert near.genuine and abs(ratio - (w - lo) / 0.01) < 0.3 * (w - lo) / 0.01
    # the drive's frequency is answered on the base frequency, with a note
    assert np.allclose(sub.hosidf("e", 2, frequency="drive"), sub.hosidf("e", 2)) and "base frequency" in sub.notes[0]


def test_steady_states_lists_both_orbits_in_the_tongue():
    loop = quadratic()
    r = steady_states(loop, 2.83, ks=(2,), source="d", amplitude=0.5, samples=64)
    periods = [(f.period, f.verdict) for f in r.found]
    assert periods == [(1, "unstable"), (2, "attracting")], r.summary()


def test_branch_table_export(duffing_branch, tmp_path, monkeypatch):
    b = duffing_branch
    import csv
    import sys

    monkeypatch.setitem(sys.modules, "pandas", None)  # the CSV needs no pandas (no runtime extra installs it)
    b.write(tmp_path / "b.csv")
    monkeypatch.undo()
    b.write(tmp_path / "b.json")
    rows = list(csv.DictReader((tmp_path / "b.csv").open()))
    assert [r["kind"] for r in rows].count("fold") == 2 and [r["kind"] for r in rows].count("point") == b.omega.size
    assert (tmp_path / "b.csv").read_text().startswith("kind,omega")
    assert [float(r["omega"]) for r in rows if r["kind"] == "point"] == b.omega.tolist()  # round-trip repr digits
    df = b.to_dataframe()
    assert (df["kind"] == "fold").sum() == 2
    with pytest.raises(ValueError, match="path"):
        b.write(tmp_path / "b.txt")
    axes = b.plot()
    assert len(axes) == 2
    assert isinstance(Branch(symmetric=True).to_rows(), list)


def test_bad_input_is_refused():
    o = duffing().periodic_orbit(1.2, source="d", samples=64, starts=("df",), all_starts=False)
    with pytest.raises(ValueError, match="omega_stop"):
        continue_orbit(o, 1.2)
    with pytest.raises(ValueError, match="omega_stop"):
        continue_orbit(o, -1.0)
    with pytest.raises(ValueError, match="ds_min <= ds <= ds_max"):
        continue_orbit(o, 2.0, ds=1.0, ds_max=0.1)
    with pytest.raises(TypeError, match="orbit must be a PeriodicOrbit"):
        continue_orbit("orbit", 2.0)
    with pytest.raises(TypeError, match="stability"):
        continue_orbit(o, 2.0, stability="yes")
    with pytest.raises(ValueError, match="k must be"):
        subharmonic_orbit(duffing(), 1.0, 1)
    with pytest.raises(ValueError, match="odd k"):
        subharmonic_orbit(duffing(), 1.0, 2, symmetry="half-wave")
    with pytest.raises(ValueError, match="start"):
        subharmonic_orbit(duffing(), 1.0, 2, samples=64, start=np.zeros(3))
    with pytest.raises(ValueError, match="start must be one of"):
        subharmonic_orbit(duffing(), 1.0, 2, samples=64, start="rest")
    with pytest.raises(ValueError, match="samples must be"):
        subharmonic_orbit(duffing(), 1.0, 2, samples=66)
    with pytest.raises(TypeError, match="stability"):
        steady_states(duffing(), 1.0, stability="yes")
    from higsym.bifurcation import check_on_orbit

    with pytest.raises(TypeError, match="orbit must be a PeriodicOrbit"):
        check_on_orbit(None)
    with pytest.raises(ValueError, match="history"):
        check_on_orbit(o, history=1)


@pytest.mark.slow
def test_pid_band_search_returns_the_period_t_asymmetric_orbit():
    """docs/orbits.md: at 75.157 rad/s the steady state is the period-T orbit without half-wave symmetry; the
    period-2T search from a simulation from rest lands on it (no subharmonic)."""
    r = steady_states(pid_loop(0.68), BAND, ks=(2,), stability={"steps_per_period": 400, "history": 100})
    assert [f.period for f in r.found] == [1, 1] and not r.found[0].symmetric, r.summary()
    assert r.found[0].verdict == "attracting"
    assert any("period 2T" in a and ("period-T orbit" in a or "no orbit" in a) for a in r.attempts), r.summary()


def test_check_on_orbit_with_fractional_memory_agrees_to_1e6_and_approaches_at_the_leading_multiplier():
    """The loop of issue 23 (a fractional-order HIGS, alpha = 0.5, half-wave symmetric orbit at 0.3 rad/s): the
    compressed period map iterated from the orbit's state, extrapolated in the step, reproduces the orbit's
    harmonics to 1e-6 |S_1|; the deviation decays per period at the leading multiplier of the stability route."""
    from higsym import FractionalHIGS
    from higsym.bifurcation import check_on_orbit

    o = Loop(ct.tf([1], [1, 0.2, 1]), FractionalHIGS(0.5, 1, 1), pre=1 + 0.3 / s).periodic_orbit(0.3)
    c = check_on_orbit(o, steps_per_period=(200, 400, 800), history=25, periods=20)
    assert np.max(c.step_extrapolated) < 1e-6 and np.max(c.raw) > 1e-6  # the step's error is what is removed
    assert abs(c.step_order - 2) < 0.2
    st = o.stability(steps_per_period=400, history=100)
    assert abs(c.approach - st.largest) < 0.15 * st.largest, (c.approach, st.largest)


def test_infinite_periodic_past_of_a_memory_is_the_limit_of_long_histories():
    """The compressed memory (alpha = 0.68, no decay) set to the infinite periodic past of a periodic input with a
    mean (check_on_orbit's route) against an independent one: the full memory (product integration over the whole
    history) fed the mean-free part for H periods from rest (the mean's infinite past adds nothing to the
    derivative or to the value's increments). Their difference falls as H**(alpha - 2) (by 2**-1.32 = 0.40 a
    doubling) and Richardson's extrapolation in H takes it to the kernel's and the extrapolation's error; the
    compressed memory fed the input with its mean from rest falls only as H**(alpha - 1) (0.80 a doubling)."""
    from higsym.orbits.periodmap import SLOW_MODES
    from higsym.timedomain.memory import CompressedMemory, FullMemory

    nu, M = 0.68, 128
    T = 2 * math.pi / 75.0
    h = T / M
    t = np.arange(M) * h
    x = 1.3e-3 + 0.014 * np.sin(75 * t) + 0.002 * np.cos(150 * t + 0.3) + 0.002 * np.sin(225 * t)

    def period(mem, signal):  # the value's increments and the derivative, each over its largest on the orbit
        out = np.array([mem.push(signal[j % M]) for j in range(M)])
        return np.stack([np.diff(out[:, 0]), out[1:, 1]])

    cm = CompressedMemory(nu, 0.0, h, 400 * M)
    cm.lump_slow_modes(T, SLOW_MODES)
    for j in range(7 * M):
        cm.push(x[j % M])
    q = [cm.ring[cm.local]]
    for j in range(M):
        cm.push(x[j % M])
        q.append(cm.ring[cm.local])
    cm.set_periodic_past(np.array(q))
    H0, K0 = cm.H.copy(), cm.K.copy()
    past = period(cm, x)
    assert np.max(np.abs(cm.H - H0) / np.maximum(np.abs(H0), 1e-300)) < 1e-12  # a period later: the same states
    assert np.max(np.abs(cm.K - K0)) < 1e-12 * np.max(np.abs(K0))
    scale = np.max(np.abs(past), axis=1, keepdims=True)
    full, rest = [], []
    for H in (16, 32, 64):
        fm = FullMemory(nu, 0.0, h, (H + 1) * M + 2)
        for j in range(H * M):
            fm.push(x[j % M] - x.mean())
        full.append(period(fm, x - x.mean()))
        cr = CompressedMemory(nu, 0.0, h, 400 * M)
        for j in range(H * M):
            cr.push(x[j % M])
        rest.append(period(cr, x))
    d_full = [np.max(np.abs(f - past) / scale) for f in full]
    d_rest = [np.max(np.abs(r - past) / scale) for r in rest]
    assert all(0.35 < b / a < 0.45 for a, b in zip(d_full, d_full[1:])), d_full
    assert all(0.75 < b / a < 0.85 for a, b in zip(d_rest, d_rest[1:])), d_rest
    p = 2 ** (2 - nu) - 1
    extrapolated = [np.max(np.abs(b + (b - a) / p - past) / scale) for a, b in zip(full, full[1:])]
    assert extrapolated[1] < 0.3 * extrapolated[0] and extrapolated[1] < 4e-6, extrapolated


@pytest.mark.slow
def test_band_orbit_agrees_with_the_recurrence_started_on_it_with_the_infinite_past():
    """Issue 26 part 3 (docs/orbits.md): the PID loop's band orbit at 75.157 rad/s (alpha = 0.68, not half-wave
    symmetric: the element's input has a mean) against the compressed recurrence started on it with the memory's
    infinite periodic past: 1e-6 |S_1| in S_0..S_6 after the step's extrapolation (measured 8.5e-8; the finest
    step, 16000 a period, alone is off by 1.1e-6). Independent check of that past: the recurrence whose memory had
    32 and 64 periods from rest differs from it by about 1e-2 |S_1|, falling as (time since rest)**(alpha - 1); the
    approach per period is the loop's slow mode (0.94, below 1)."""
    from higsym.bifurcation import check_on_orbit

    o = periodic_orbit(pid_loop(0.68), BAND, symmetry="none")
    c = check_on_orbit(o, cross_check=(32, 64))
    assert np.max(c.extrapolated) < 1e-6 and np.max(c.raw) > 3 * np.max(c.extrapolated), (c.extrapolated, c.raw)
    assert abs(c.step_order - 2) < 0.3
    assert np.all(np.diff(c.history_differences) < 0) and c.history_differences[-1] > 1e-3
    assert abs(c.history_exponent - 0.32) < 0.05, c.history_exponent
    assert 0.5 < c.approach < 1 and c.memory_change < 1e-10


def test_symmetry_breaking_pitchfork_of_the_double_well_oscillator():
    """y'' + 0.2 y' - y + y^3 = sin(omega t) (a double well): the symmetric cross-well orbit, followed down from
    1 rad/s, regains stability through a multiplier +1 with omega going on (a pitchfork), then folds. Independent
    check: the orbits without half-wave symmetry, solved on every harmonic from a start with a mean and followed
    in omega, meet the symmetric branch at the located pitchfork (their mean passes through 0 there, as
    sqrt(omega - omega_pf): the pair +-S_0)."""
    loop = Loop(1 / (s**2 + 0.2 * s + 1), PolynomialElement(c3=1.0), parallel=-2.0)
    o = loop.periodic_orbit(1.0, source="d", samples=128, starts=("df",), all_starts=False, symmetry="half-wave")
    with pytest.warns(ContinuationWarning, match="short of omega_stop = 0.84: left the interval at the start"):
        b = continue_orbit(o, 0.84, ds=0.05, ds_max=0.1, stability=True, max_points=25)  # it folds back past 1
    assert b.stop_reason == "left the interval at the start" and b.omega[0] == 1.0 > b.omega[-1] > b.omega.min() > 0.84
    assert b.symmetric and [e.kind for e in b.events][:2] == ["pitchfork", "fold"]
    pf, fold = b.events[0], b.events[1]
    assert abs(pf.multiplier - 1) < 1e-3 and pf.tolerance < 1e-5 and fold.omega < pf.omega
    upper = np.flatnonzero((b.d_omega < 0) & (b.omega > 1.01 * pf.omega))
    sym = b.orbits[int(upper[-1])]  # the symmetric orbit just above the pitchfork (unstable there)
    assert b.verdicts[int(upper[-1])] == "unstable"
    V = sym.harmonics["v"].copy()
    V[0] += 0.3 * abs(V[1])  # a mean and a second harmonic: off the symmetric orbit
    V[2] += 0.3 * abs(V[1])
    start = PeriodicOrbit(loop=loop, omega=sym.omega, source="d", amplitude=1.0, variant="paper", samples=128,
                          harmonics={"v": V}, t=np.zeros(0), signals={}, mode=np.zeros(0), half_wave_symmetric=False)
    asym = periodic_orbit(loop, sym.omega, source="d", samples=128, starts=(start,), all_starts=False, fallback=False)
    assert not asym.half_wave_symmetric and abs(asym.mean("e")) > 1e-2
    with pytest.warns(ContinuationWarning, match="left the interval at the start"):  # it turns at the pitchfork
        a = continue_orbit(asym, 0.8, ds=0.01, ds_max=0.02, max_points=40)
    turn = [e for e in a.events if e.kind == "fold"]  # omega(s) is least where the pair meets the symmetric branch
    assert len(turn) == 1 and abs(turn[0].omega - pf.omega) < 1e-4 * pf.omega
    m, w = a.mean(), a.omega
    assert m[0] * m[-1] < 0  # through zero mean
    near = (np.abs(m) > 0.005) & (np.abs(m) < 0.05)
    slope = m[near] ** 2 / (w[near] - pf.omega)  # mean**2 proportional to omega - omega_pf
    assert np.ptp(slope) < 0.1 * np.mean(slope)


def test_a_subharmonic_of_a_non_odd_element_is_not_sought_half_wave_symmetric():
    """As periodic_orbit: for odd k the half-wave symmetric class needs an odd element. ``v^2 + v^3`` is not (its
    output has a mean and even harmonics), so the default solves every harmonic and ``"half-wave"`` is refused;
    Duffing's ``v^3`` is, checked numerically (PolynomialElement's map does not say), and keeps that class."""
    loop = quadratic()
    with pytest.raises(ValueError, match="symmetry='half-wave'.*not odd"):
        subharmonic_orbit(loop, 2.8, 3, source="d", amplitude=0.5, samples=192, symmetry="half-wave")
    o = subharmonic_orbit(loop, 2.8, 3, source="d", amplitude=0.5, samples=192)
    assert not o.half_wave_symmetric and o.residual < 1e-11 and abs(o.harmonics["v"][0]) > 1e-4
    assert subharmonic_orbit(duffing(), 3.0, 3, source="d", samples=192).half_wave_symmetric


def test_continuation_says_why_it_stopped_and_warns_short_of_omega_stop(duffing_branch):
    b = duffing_branch
    assert b.stop_reason == "reached omega_stop" and b.stop_reason in STOP_REASONS
    assert b.omega[-1] <= 4.0 and "stopped: reached omega_stop" in repr(b)
    o = duffing().periodic_orbit(1.2, source="d", samples=64, starts=("df",), all_starts=False)
    with pytest.warns(ContinuationWarning, match=r"stopped at omega = 1\.\d+ rad/s, short of omega_stop = 1000: "
                                                 r"max_points"):
        short = continue_orbit(o, 1000.0, max_points=10)
    assert short.stop_reason == "max_points" and short.omega.size == 10 and short.omega[-1] < 2.0
    text = repr(short)
    assert len(text.splitlines()) <= 10 and "10 points" in text and "max_points" in text


def test_branch_repr_is_a_short_summary(duffing_branch):
    text = repr(duffing_branch)
    lines = text.splitlines()
    assert len(lines) <= 10 and f"{duffing_branch.omega.size} points" in lines[0]
    assert "2 events: fold at 3.12786, fold at 1.92469" in text and "attracting" in text and "largest |mu|" in text
    assert repr(Branch(symmetric=False)) == "Branch(symmetric=False, no points)"
