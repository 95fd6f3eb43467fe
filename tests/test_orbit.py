"""Exact periodic orbits of loops and closed-loop HOSIDFs (higsym.orbit), checked by independent routes:
linear loops against python-control, orbits against simulations of the loop, Floquet multipliers
against the closed-loop poles of a linear loop."""

import re
from concurrent.futures import ThreadPoolExecutor

import control as ct
import numpy as np
import pytest

from higsym import HIGS, FractionalHIGS, GeneralizedHIGS, ParallelHIGS
from higsym.loop import Loop, pid_loop
from higsym.orbit import OrbitError, closed_loop_hosidf, periodic_orbit, verify_orbit
from higsym.orbits import solver as solver_module
from higsym.orbits import starts as starts_module
from higsym.orbits import sweep as sweep_module

s = ct.tf("s")


def higs_loop(element=None):
    return Loop(1 / (s * (s + 1)), HIGS(omega_h=1, k_h=2) if element is None else element, pre=2.0)


def resonant_loop(element):
    return Loop(1 / (s**2 + 0.2 * s + 4), element, pre=3 * (1 + s) / (1 + s / 30))


@pytest.mark.parametrize("source", ["r", "d"])
def test_a_linear_loop_has_the_linear_closed_loop_response(source):
    """alpha = 0 with omega_h <= k_h is the gain omega_h: the orbit is python-control's response."""
    P, C = 1 / (s**2 + 0.2 * s + 4), 3 * (1 + s) / (1 + s / 30)
    w = 1.7
    for element, gain in ((FractionalHIGS(0, 1.5, 2.0), 1.5), (0.7, 0.7)):
        o = Loop(P, element, pre=C).periodic_orbit(w, source=source)
        L = complex(np.squeeze((P * C * gain)(1j * w)))
        S = 1 / (1 + L)
        expected = S if source == "r" else -complex(np.squeeze(P(1j * w))) * S  # e for r, or for d
        assert abs(complex(o.hosidf("e", 1)) - expected) < 1e-12 * abs(expected)
        assert np.max(np.abs(o.hosidf("e", np.arange(3, 100, 2)))) < 1e-12 * abs(expected)


def test_newton_converges_quadratically_and_every_start_finds_the_same_orbit():
    o = higs_loop().periodic_orbit(0.5, starts=("df", "gain", "integrator", "simulation"))
    converged = [k for k, v in o.tried.items() if v["converged"]]
    assert o.residual <= 1e-12 and len(converged) >= 3 and "simulation" in converged
    assert o.alternatives == []  # every converged start found this orbit
    h = o.history
    assert h[-1] <= 1e-12 and h[-2] < 1e-5 and h[-3] < 1e-2  # the last steps square the residual
    assert o.symmetry_defect < 1e-12
    assert o.switches_per_period >= 4


@pytest.mark.parametrize("alpha", [1.0, 0.68, 0.3])
def test_the_orbit_converges_with_the_samples_per_period(alpha):
    loop = pid_loop(alpha)
    a, b = (loop.periodic_orbit(628.0, samples=m).hosidf("e", [1, 3, 5, 25]) for m in (2048, 4096))
    assert np.max(np.abs(a - b)) < 1e-9 * abs(b[0])


@pytest.mark.parametrize("variant", ["paper", "projection"])
@pytest.mark.parametrize("case", ["higs", "pid"])
def test_orbit_agrees_with_a_simulation_of_the_loop_started_on_it(case, variant):
    """Elements without memory: the simulation starts on the orbit; what remains is its step error."""
    loop, w = (higs_loop(), 0.5) if case == "higs" else (pid_loop(1.0), 1000.0)
    o = loop.periodic_orbit(w, variant=variant)
    c = verify_orbit(o, n_max=25, steps_per_period=(8000, 16000, 32000))
    assert c.started_on_orbit
    assert c.raw[0] < 1.5e-7 and np.max(c.raw[1:]) < 1e-6
    coarse = verify_orbit(o, n_max=25, steps_per_period=(4000,))
    assert coarse.raw[0] > 4 * c.raw[0]  # the difference is the simulation's: it falls with its step


@pytest.mark.parametrize("case", ["fractional", "pid"])
def test_orbit_agrees_with_a_long_simulation_from_rest_for_a_fractional_element(case):
    loop, w = ((resonant_loop(FractionalHIGS(0.5, 1.0, 2.0)), 1.5) if case == "fractional"
               else (pid_loop(0.68), 1000.0))
    o = loop.periodic_orbit(w)
    c = verify_orbit(o, n_max=25, steps_per_period=(2000, 4000), periods=40)
    assert not c.started_on_orbit and 0 < c.approach < 1
    assert c.extrapolated[0] < 2e-6 and np.max(c.extrapolated[1:]) < 2e-6


def test_floquet_multipliers_of_a_linear_loop_are_its_closed_loop_poles():
    P, C = 1 / (s**2 + 0.2 * s + 4), 3 * (1 + s) / (1 + s / 30)
    loop = Loop(P, FractionalHIGS(0, 1.5, 2.0), pre=C)
    w = 10.0
    mu = loop.periodic_orbit(w).floquet_multipliers(steps_per_period=4000)
    poles = ct.feedback(P * C * 1.5, 1).poles()
    expected = np.exp(poles * 2 * np.pi / w)
    expected = expected[np.argsort(-np.abs(expected))]
    assert mu.size == expected.size
    assert np.allclose(mu[np.argsort(-np.abs(mu))], expected, rtol=1e-6) or np.allclose(
        np.sort_complex(mu), np.sort_complex(expected), rtol=1e-6)


def test_floquet_multipliers_of_higs_loops_are_inside_the_unit_circle():
    mu = higs_loop().periodic_orbit(0.5).floquet_multipliers()
    assert 0 < np.abs(mu[0]) < 1
    mu = pid_loop(1.0).periodic_orbit(1000.0).floquet_multipliers()
    assert 0.99 < np.abs(mu[0]) < 1  # the slow pole of the integrator's zero at omega_r = 1 rad/s
    with pytest.raises(ValueError, match="steps_per_period"):  # with memory: the compressed period map's step
        pid_loop(0.5).periodic_orbit(1000.0).stability(steps_per_period=8)


@pytest.mark.parametrize("element", [GeneralizedHIGS(0.0, omega_r=2.0), ParallelHIGS(0.5, omega_r=2.0)])
def test_architectures_with_a_filter_state_start_on_the_orbit(element):
    loop = resonant_loop(element)
    o = loop.periodic_orbit(1.5)
    c = verify_orbit(o, n_max=9, steps_per_period=(4000, 8000))
    # the simulation converges to the orbit at its order 2: its error extrapolates away
    assert c.started_on_orbit and c.raw[0] < 3e-6 and c.extrapolated[0] < 1e-7
    assert np.max(np.abs(o.floquet_multipliers())) < 1


def test_closed_loop_hosidf_names_tables_frd_and_the_prediction():
    loop = pid_loop(0.5)
    w = np.array([300.0, 1000.0, 5000.0])
    r = closed_loop_hosidf(loop, w, n_max=101, progress=False)
    assert r.S.shape == (51, 3) and r.n[-1] == 101 and not r.failures
    # S_DF is the loop's pseudo-sensitivity, and the prediction is exact for a linear loop
    assert np.allclose(r.e_df[0], np.squeeze(loop.sensitivity_df(w).frdata), rtol=1e-12)
    assert np.all(r.df_error < 0.05) and r.df_error[-1] < r.df_error[0]
    assert np.all(r.sigma_2 >= 0)
    assert np.allclose(r.T[0] + r.S[0], 1, atol=1e-12)  # y = r - e at the first harmonic
    lin = closed_loop_hosidf(Loop(1 / (s + 1), 2.0, pre=1.0), [1.0], n_max=5, progress=False)
    assert np.max(lin.prediction_error) < 1e-12
    t = r.to_table()
    assert t.columns[:4] == ("omega", "n", "a_n", "b_n") and "abs_S_n" in t.columns
    assert r"$|S_n|$" in t.to_latex() and "S_n = (b_n + 1j*a_n)/amplitude" in t.to_csv()
    frd = r.to_frd(3)
    assert np.allclose(np.squeeze(frd.frdata), r.S[1])
    assert r.plot(n=(1, 3)) is not None
    with pytest.raises(ValueError, match="source='d'"):
        _ = r.PS
    d = closed_loop_hosidf(loop, [1000.0], n_max=5, source="d", progress=False)
    assert np.allclose(d.PS, d.y) and np.allclose(d.e, -d.y)


def test_closed_loop_hosidf_runs_on_an_executor_and_reports_failures(monkeypatch):
    loop = higs_loop()
    w = [0.3, 0.5, 1.0]
    serial = closed_loop_hosidf(loop, w, n_max=11, progress=False)
    with ThreadPoolExecutor(2) as pool:
        pooled = closed_loop_hosidf(loop, w, n_max=11, executor=pool, progress=False)
    assert np.array_equal(serial.S, pooled.S)
    calls = []
    closed_loop_hosidf(loop, w, n_max=11, chunk=1, progress=lambda done, total: calls.append((done, total)))
    assert calls[-1] == (3, 3)
    closed_loop_hosidf(loop, w, n_max=11, chunk=1, progress=True)  # a tqdm bar
    chunked = closed_loop_hosidf(loop, w, n_max=11, chunk=2, progress=False)  # started from the neighbour's orbit
    assert np.allclose(chunked.S, serial.S, rtol=0, atol=1e-10)

    real = sweep_module.periodic_orbit

    def failing(loop, omega, **kw):
        if omega == 0.5:
            raise OrbitError("no periodic orbit found at omega = 0.5: test")
        return real(loop, omega, **kw)

    monkeypatch.setattr(sweep_module, "periodic_orbit", failing)
    r = closed_loop_hosidf(loop, w, n_max=11, progress=False)
    assert set(r.failures) == {0.5} and np.all(np.isnan(r.S[:, 1])) and np.all(np.isfinite(r.S[:, [0, 2]]))
    assert r.to_frd(1).omega.size == 2


def test_bad_input_is_refused_with_the_parameter_named():
    loop = higs_loop()
    for bad in (0.0, -1.0, np.nan, np.inf):
        with pytest.raises(ValueError, match="omega"):
            periodic_orbit(loop, bad)
    with pytest.raises(ValueError, match="samples"):
        periodic_orbit(loop, 1.0, samples=1000 + 2)
    with pytest.raises(ValueError, match="source"):
        periodic_orbit(loop, 1.0, source="n")
    with pytest.raises(ValueError, match="starts"):
        periodic_orbit(loop, 1.0, starts=("guess",))
    with pytest.raises(ValueError, match="n_max"):
        closed_loop_hosidf(loop, [1.0], n_max=513, samples=2048)
    with pytest.raises(OrbitError, match=r"residual .* after 0 iterations"):
        periodic_orbit(loop, 0.5, max_iterations=0, starts="df")


# --- the fast paths (issue 26 part 4): the same orbit as the full Newton, and a quick diagnosed failure -----------

def _jacobian_per_stretch(pm, ks):
    """The element's Jacobian stretch by stretch (the formula before the symbols were summed): a reference."""
    w, kw = pm.omega, ks * pm.omega
    diff, summ = ks[None, :] - ks[:, None], ks[None, :] + ks[:, None]
    span = np.arange(-int(summ.max()), int(summ.max()) + 1)
    A, B = np.zeros((ks.size, ks.size), dtype=complex), np.zeros((ks.size, ks.size), dtype=complex)
    for sign, out, index in ((1, A, diff), (-1, B, -summ)):
        lam = sign * kw
        a_int = pm.omega_h * (1j * lam) ** (-pm.alpha)
        for st in pm.last["stretches"]:
            if st.mode == 3 or st.b <= st.a:
                continue
            mid, width = 0.5 * (st.a + st.b), st.b - st.a
            sinc = width * np.sinc(span * (w * width / (2 * np.pi)))
            I_lam = np.outer(np.exp(-1j * kw * mid), np.exp(1j * lam * mid)) * sinc[index + span[-1]]
            if st.mode == 2:
                out += pm.k_h * I_lam
                continue
            I_0 = width * np.exp(-1j * kw * mid) * np.sinc(-kw * width / (2 * np.pi))
            c = st.c_v + st.c_D * (1j * lam) ** (1 - pm.alpha)
            out += a_int[None, :] * I_lam + np.outer(I_0, (c - a_int) * np.exp(1j * lam * st.ts))
    return A / pm.T, B / pm.T


@pytest.mark.parametrize("alpha", [1.0, 0.68])
def test_the_element_jacobian_is_its_stretches_sum_and_the_maps_derivative(alpha):
    """The summed Toeplitz/Hankel form against the stretch-by-stretch formula, and both against central
    differences of the periodic map itself (an independent route)."""
    from higsym.periodic import HIGSPeriodicMap

    pm = HIGSPeriodicMap(alpha, 1.0, 1.0, 1.0, 256, "paper")
    V = np.zeros(129, dtype=complex)
    V[1], V[3], V[5] = -0.5j, 0.2 + 0.1j, -0.05j  # a few switches per period
    pm(V)
    assert len(pm.last["stretches"]) >= 4
    ks = np.arange(1, 40, 2)
    A, B = pm.jacobian(ks)
    A0, B0 = _jacobian_per_stretch(pm, ks)
    scale = np.max(np.abs(A0))
    assert np.max(np.abs(A - A0)) < 1e-12 * scale and np.max(np.abs(B - B0)) < 1e-12 * scale
    h = 1e-6
    for col in (0, 1, 4):
        for unit in (1.0, 1j):
            dV = np.zeros_like(V)
            dV[ks[col]] = unit * h
            fd = (pm(V + dV)[ks] - pm(V - dV)[ks]) / (2 * h)
            exact = A[:, col] * unit + B[:, col] * np.conj(unit)
            assert np.linalg.norm(fd - exact) < 1e-5 * np.linalg.norm(fd)


@pytest.mark.parametrize("alpha, omega", [(1.0, 300.0), (0.68, 1000.0)])
def test_chord_steps_and_gmres_give_the_orbit_of_the_full_newton(monkeypatch, alpha, omega):
    """The fast paths (chord steps on a reused Jacobian, the preconditioned GMRES solve) against Newton with a new
    Jacobian and a dense solve at every step: the same orbit to 1e-10 (the tolerance, not the steps, decides it)."""
    loop = pid_loop(alpha)
    n = np.arange(1, 52, 2)
    fast = loop.periodic_orbit(omega, starts=("df",), all_starts=False)
    lh = solver_module.LoopHarmonics(loop, omega, 2048, "r", 1.0)
    pm = loop.element.periodic(omega, 2048, "paper")
    info = {}
    solver_module.newton(pm, lh, starts_module.orbit_start(loop, lh, pm, "df"), 1e-12, 30, info=info)
    steps = len(fast.history) - 1
    assert info["reason"] == "converged" and info["jacobians"] < steps  # chord steps were taken
    monkeypatch.setattr(solver_module, "CHORD_RATIO", 0.0)  # never a chord step
    monkeypatch.setattr(solver_module, "DIRECT", 10**9)  # always the dense factorization
    full = loop.periodic_orbit(omega, starts=("df",), all_starts=False)
    S_fast, S_full = fast.hosidf("e", n), full.hosidf("e", n)
    assert fast.residual <= 1e-12 and full.residual <= 1e-12
    assert np.max(np.abs(S_fast - S_full)) < 1e-10 * abs(S_full[0])


def test_a_spent_budget_still_ends_in_a_diagnosis_with_the_starts_and_their_histories():
    """The CPU budget (``budget=``): once spent, Newton stops (the first start's first evaluation is not charged) and
    the other starts are skipped, and the error (and a sweep's ``failures`` entry) says so and what a simulation
    shows."""
    loop = pid_loop(1.0)
    with pytest.raises(OrbitError) as info:
        periodic_orbit(loop, 30.0, budget=1e-6)
    text = str(info.value)
    assert re.search(r"df: residual \S+ after [01] iterations \([^;]*; the time budget is spent\)", text)
    for how in ("gain", "integrator"):
        assert f"{how}: not tried: the budget of 1e-06 CPU-s was spent" in text
    assert "(spent)" in text and "Diagnosis: a simulation from rest" in text
    r = closed_loop_hosidf(loop, [30.0], n_max=5, progress=False, budget=1e-6)
    assert np.all(np.isnan(r.S)) and "Diagnosis" in r.failures[30.0] and "budget" in r.failures[30.0]
    with pytest.raises(ValueError, match="budget"):
        periodic_orbit(loop, 30.0, budget=0.0)


@pytest.mark.slow
def test_a_low_frequency_orbit_at_the_rounding_floor_is_reported_not_certified():
    """alpha = 1 at 30 rad/s (34 switches per period): Newton from the gain mode converges quadratically to about
    1e-11 and stops at the periodic map's rounding (docs/orbits.md, Low frequencies); the error says the closest
    start is within 100 times the tolerance, every start's history and why it stopped, within the budget."""
    with pytest.raises(OrbitError) as info:
        periodic_orbit(pid_loop(1.0), 30.0)
    text = str(info.value)
    assert "within 100 times the tolerance" in text and "not contracting" in text
    assert "Diagnosis:" in text and "half-wave symmetric" in text.split("Diagnosis:")[1]


# --- half-wave symmetry only for odd elements ------------------------------------------------------------------

def quadratic_loop():
    """``y'' + 0.02 y' + 2 y - y^2 + y^3 = 0.5 sin(omega t)``: the element ``v^2 + v^3`` is not odd."""
    from higsym.bifurcation import PolynomialElement

    return Loop(1 / (s**2 + 0.02 * s + 1), PolynomialElement(c2=1.0, c3=1.0), parallel=1.0)


def test_a_non_odd_element_gets_every_harmonic_and_half_wave_symmetry_is_refused():
    """``w = v^2 + v^3`` turns a sinusoid into a mean and even harmonics: the default search must not return a
    half-wave symmetric orbit (odd harmonics only, the even ones never balanced) but the orbit on every harmonic,
    the one ``symmetry="none"`` finds, with no mirror image (the loop is not odd)."""
    loop = quadratic_loop()
    options = dict(source="d", amplitude=0.5, samples=64)
    auto = periodic_orbit(loop, 2.2, **options)
    none = periodic_orbit(loop, 2.2, symmetry="none", **options)
    assert not auto.half_wave_symmetric and auto.alternatives == [] and "not odd" in auto.notes[0]
    for name in ("v", "w", "y"):
        assert np.max(np.abs(auto.harmonics[name] - none.harmonics[name])) <= 1e-10 * abs(none.harmonics[name][1])
    H = auto.harmonics
    assert abs(H["y"][0]) > 1e-2 * abs(H["y"][1]) and abs(H["y"][2]) > 1e-3 * abs(H["y"][1])
    # the balance holds on every harmonic, the mean included: y'' + 0.02 y' + y = d + u with u = w + v, v = -y
    k = np.arange(16)
    d = np.zeros(k.size, dtype=complex)
    d[1] = 0.5 / 2j
    lhs = (1 - (k * 2.2) ** 2 + 0.02j * k * 2.2) * H["y"][k]
    assert np.max(np.abs(H["v"][k] + H["y"][k])) <= 1e-11 * abs(H["v"][1])  # to the tolerance solved to
    assert np.max(np.abs(lhs - (d + H["w"][k] + H["v"][k]))) < 1e-10
    with pytest.raises(ValueError, match="symmetry='half-wave'.*not odd"):
        periodic_orbit(loop, 2.2, symmetry="half-wave", **options)


def test_odd_elements_keep_the_half_wave_path_and_the_check_agrees(monkeypatch):
    """The built-in elements say they are odd (no extra evaluation: the orbit is that of before, bit for bit);
    the numerical check, made where the map does not say, finds them odd and gives the same orbit."""
    from higsym.periodic import FilteredPeriodicMap, HIGSPeriodicMap

    loop = pid_loop(0.68)
    assert loop.element.periodic(1000.0, 64).odd is True and FractionalHIGS(0.5).periodic(1.0, 64).odd is True
    said = periodic_orbit(loop, 1000.0, samples=512, all_starts=False)
    monkeypatch.setattr(HIGSPeriodicMap, "odd", None)
    assert FilteredPeriodicMap.odd.fget(loop.element.periodic(1000.0, 64)) is None
    checked = periodic_orbit(loop, 1000.0, samples=512, all_starts=False)
    assert said.half_wave_symmetric and checked.half_wave_symmetric and said.start == checked.start == "df"
    assert np.array_equal(said.harmonics["v"], checked.harmonics["v"])


def test_closed_loop_hosidf_warns_when_the_gain_mode_loop_is_unstable():
    """Loop(1/(s - 1), HIGS, pre=0.1): with the HIGS at its gain k_h = 1 the loop 0.1/(s - 1) in unit feedback
    has its pole at s = 0.9 (python-control); closed_loop_hosidf says so unless stability was asked. A stable
    gain-mode loop (s^2 + s + 4) gives no warning (the suite's error::RuntimeWarning would fail it)."""
    from higsym.orbit import UnstableLoopWarning

    s = ct.tf("s")
    unstable = Loop(1 / (s - 1), HIGS(1.0, 1.0), pre=0.1)
    pole = complex(ct.poles(ct.feedback(0.1 / (s - 1), 1))[0])
    assert np.allclose(unstable.gain_mode_poles(), [pole]) and pole.real == pytest.approx(0.9)
    with pytest.warns(UnstableLoopWarning, match=r"pole at s = 0\.9"):
        closed_loop_hosidf(unstable, [0.5], n_max=5, progress=False)
    stable = Loop(1 / (s * (s + 1)), HIGS(1, 2), pre=2.0)
    assert np.allclose(np.sort_complex(stable.gain_mode_poles()),
                       np.sort_complex(ct.poles(ct.feedback(4 / (s * (s + 1)), 1))))
    closed_loop_hosidf(stable, [0.5], n_max=5, progress=False)


def test_orbit_stability_repr_is_a_short_summary():
    s = ct.tf("s")
    st = Loop(1 / (s * (s + 1)), HIGS(1, 2), pre=2.0).periodic_orbit(0.5, all_starts=False).stability()
    text = repr(st)
    assert len(text.splitlines()) <= 10 and text.startswith(f"OrbitStability({st.verdict}: largest |mu| ")
    assert f"leading multiplier {complex(st.multipliers[0]):.6g}" in text
    assert f"{len(st.multipliers)} multipliers" in text
