"""The LMI stability certificates (higsym.certificates), checked against independent routes: the Lyapunov
function's claims sampled point by point in numpy, the function evaluated along simulated trajectories,
the circle criterion (which one quadratic form contains), the exact linear answer at alpha = 0, and
simulations of random loops (no certified loop may fail to converge)."""

from __future__ import annotations

import importlib.util
import math
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest

from higsym import FORE, HIGS, CleggIntegrator, FractionalHIGS, ParallelHIGS
from higsym.certificates import OutOfScope, certify, hybrid_form, lmi_available, lmi_certificate
from higsym.loop import DivergenceWarning, Loop, circle_criterion, pid_loop

ct = pytest.importorskip("control")
s = ct.tf("s")
needs_lmi = pytest.mark.skipif(not lmi_available(), reason="cvxpy is not installed: pip install 'higsym[lmi]'")
ROOT = Path(__file__).resolve().parents[1]


def stable_loop():
    return Loop(1 / ((s + 1) * (s + 2)), HIGS(1, 2), pre=3.0)


def type1_loop():
    """A type-1 plant: the circle criterion cannot certify it (the linear part has a pole at 0)."""
    return Loop(1 / (s * (s + 1)), HIGS(1, 2), pre=2.0)


def sampled_claims(cert, rng, count=4000):
    """The worst of the certificate's claims on random states: V > 0 on each cone, dV/dt < 0 in integrator
    mode on each cone, dV/dt < 0 in gain mode where its flow condition holds (each relative to |z|^2*|P|)."""
    f = cert.form
    n, N, k = f.n, len(cert.P), f.k_h
    A1, Ag, T, Qg = f.A_integrator, f.A_gain, f.T, f.Q_gain
    worst_pos, worst_dec, worst_gain = math.inf, -math.inf, -math.inf
    for _ in range(count):
        z = rng.standard_normal(n + 1)
        e = float(-f.C[0] @ z[:n])
        z[n] = k * e * rng.uniform(0, 1)  # u in the sector
        i = min(int(z[n] / (k * e) * N), N - 1) if e else 0
        P = cert.P[i]
        scale = float(z @ z) * np.linalg.norm(P, 2)
        worst_pos = min(worst_pos, float(z @ P @ z) / scale)
        worst_dec = max(worst_dec, float(2 * z @ P @ (A1 @ z)) / scale)
        x = rng.standard_normal(n)
        if x @ Qg @ x >= 0:
            Pg = T.T @ cert.P[-1] @ T
            worst_gain = max(worst_gain, float(2 * x @ Pg @ (Ag @ x)) / (float(x @ x) * np.linalg.norm(Pg, 2)))
    return worst_pos, worst_dec, worst_gain


# --- scope: refusals with the reason --------------------------------------------------------------

@pytest.mark.parametrize("loop, words", [
    (lambda: pid_loop(0.5), "0 < alpha < 1"),
    (lambda: Loop(1 / (s + 1), FractionalHIGS(0.7, 1, 1)), "0 < alpha < 1"),
    (lambda: Loop(1 / (s + 1), 2.0), "linear"),
    (lambda: Loop(1 / (s + 1), CleggIntegrator()), "no HIGS core"),
    (lambda: Loop(1 / (s + 1), FORE(1.0)), "lmi certificate"),
    (lambda: pid_loop(0.0), "filter behind the core"),
])
def test_out_of_scope_is_refused_with_the_reason(loop, words):
    with pytest.raises(OutOfScope, match=words) as info:
        hybrid_form(loop())
    assert str(info.value).startswith("lmi certificate:")


def test_bad_arguments_name_the_parameter():
    with pytest.raises(ValueError, match="pieces"):
        lmi_certificate(stable_loop(), pieces=9)
    with pytest.raises(TypeError, match="loop must be a higsym.loop.Loop"):
        hybrid_form(HIGS())


def test_the_hybrid_form_is_the_loops_own_linear_part():
    loop = type1_loop()
    f = hybrid_form(loop)
    np.testing.assert_allclose(f.A, loop.A)  # the same coordinates as Loop.simulate's state
    G = loop.linear_system_seen_by_element()
    w = np.array([0.3, 1.0, 7.0])
    np.testing.assert_allclose(np.squeeze(G(1j * w)), (f.C @ np.linalg.solve(1j * w[:, None, None] * np.eye(f.n)
                                                                              - f.A, f.B))[..., 0, 0])


def test_without_cvxpy_the_message_names_the_extra(monkeypatch):
    monkeypatch.setitem(sys.modules, "cvxpy", None)
    assert not lmi_available()
    with pytest.raises(ImportError, match=r"higsym\[lmi\]"):
        lmi_certificate(stable_loop())
    c = certify(stable_loop())  # the circle criterion still answers
    assert c.by == ["circle"] and "higsym[lmi]" in c.reasons["lmi"]


def test_alpha_zero_is_the_linear_loop_exactly():
    for gain, expected_stable in ((0.5, True), (40.0, False)):
        plant = 1 / ((s + 1) ** 3)
        c = lmi_certificate(Loop(plant, FractionalHIGS(0, gain, 100.0)))
        poles = ct.feedback(plant * gain, 1).poles()  # python-control's closed loop with the gain min(omega_h, k_h)
        assert c.certified == bool(np.all(poles.real < 0)) == expected_stable
        assert c.margin == pytest.approx(-np.max(poles.real), rel=1e-9, abs=1e-12)


# --- certified loops: the claims hold, and the loops converge ---------------------------------------

@needs_lmi
@pytest.mark.parametrize("make", [stable_loop, lambda: Loop(1 / ((s + 1) * (s + 2)), ParallelHIGS(0.5, 1, 2), pre=3.0)])
def test_what_the_circle_criterion_certifies_one_quadratic_form_certifies(make):
    loop = make()
    assert circle_criterion(loop).certified
    c = lmi_certificate(loop, pieces=1)
    assert c.certified and c.status == "optimal" and all(v > 0 for v in c.eigenvalues.values())


@needs_lmi
def test_a_type1_loop_is_certified_where_the_circle_criterion_is_not():
    loop = type1_loop()
    assert not circle_criterion(loop).certified
    c = lmi_certificate(loop, pieces=4)
    assert c.certified, c.reason
    pos, dec, gain = sampled_claims(c, np.random.default_rng(0))
    assert pos > 0 and dec < 0 and gain < 0


@needs_lmi
def test_the_lyapunov_function_decreases_along_simulated_trajectories():
    loop = type1_loop()
    c = lmi_certificate(loop, pieces=4)
    assert c.certified
    k, N = c.form.k_h, len(c.P)
    rng = np.random.default_rng(1)
    t = np.linspace(0, 2.0, 2001)
    for _ in range(3):
        x, state = rng.standard_normal(loop.nx), {"u": 0.0}
        values = []
        for _chunk in range(15):
            e = float(-c.form.C[0] @ x)
            z = np.concatenate([x, [state["u"]]])
            i = min(int(state["u"] / (k * e) * N), N - 1) if abs(e) > 1e-12 else 0
            values.append(float(z @ c.P[i] @ z))
            with warnings.catch_warnings():  # a 2 s chunk of a transient can look like growth to the verdict
                warnings.simplefilter("ignore", DivergenceWarning)
                res = loop.simulate(t, r=0.0, x0=x, element_state=state)
            x, state = res.final_state
        assert all(b <= a * (1 + 1e-6) for a, b in zip(values, values[1:])), values
        assert values[-1] < 1e-2 * values[0]


@needs_lmi
def test_a_diverging_loop_is_not_certified():
    loop = Loop(1 / (s - 2), HIGS(1, 1), pre=1.0)  # unstable in gain mode (s - 1) and in integrator mode
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DivergenceWarning)
        assert loop.simulate(np.linspace(0, 30, 3001), r=0.0, x0=[1.0]).verdict.diverging
    c = lmi_certificate(loop)
    assert not c.certified and "infeasible" in c.reason
    assert not certify(loop).certified


@needs_lmi
def test_a_solver_that_does_not_converge_certifies_nothing(monkeypatch):
    import cvxpy

    original = cvxpy.Problem.solve

    def starved(self, *args, **kwargs):  # two iterations of SCS: no optimal solution
        return original(self, *args, **{**kwargs, "max_iters": 2})

    monkeypatch.setattr(cvxpy.Problem, "solve", starved)
    c = lmi_certificate(stable_loop(), solvers=("SCS",))
    assert not c.certified and c.status != "optimal" and "no certificate is read" in c.reason


@needs_lmi
def test_the_papers_pid_loop_is_not_certified_and_the_shortfall_is_measured():
    loop = pid_loop(1.0)
    c = lmi_certificate(loop, pieces=1, decay_rate=True)
    assert not c.certified and not circle_criterion(loop).certified
    # the best rate the form proves is negative (growth), and the LMI is feasible there: a certificate of growth
    assert -1.0 < c.decay_rate < 0
    from higsym.certificates import _passes, _solve_any

    status, _, t, eig, _ = _solve_any(c.form, 1, 1.01 * c.decay_rate, ("CLARABEL",))
    assert _passes(status, t, eig)


# --- random loops: no certified loop fails to converge ------------------------------------------------

def benchmark_module():
    spec = importlib.util.spec_from_file_location("stability_benchmark", ROOT / "benchmarks" / "stability.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def certified_not_converged(count, seed):
    rows = benchmark_module().study(count, seed, t_end=100.0, samples=5001)
    return rows, [r for r in rows if (r["circle"] or r["lmi"]) and not r["converged"]]


@needs_lmi
def test_random_loops_few():
    rows, bad = certified_not_converged(2, 3)  # a fractional loop (refused by the LMI) and a certified HIGS loop
    assert len(rows) == 2 and any(r["lmi"] for r in rows) and not bad, bad


@needs_lmi
@pytest.mark.slow
def test_random_loops_twenty_certified_ones_all_converge():
    rows, bad = certified_not_converged(20, 3)
    assert sum(bool(r["circle"] or r["lmi"]) for r in rows) >= 5  # the test sees certified loops
    assert not bad, bad


# --- each certificate on its own (issue 31) --------------------------------------------------------

def test_certify_a_measured_loop_gives_the_circle_verdict_from_data_and_the_lmi_refusal():
    """A loop with an FRD plant: the circle criterion answers from the data as the model's does; the LMI refuses."""
    model = stable_loop()
    w = np.logspace(-3, 4, 2000)
    data = Loop(ct.frd(np.squeeze(model.plant(1j * w)), w), HIGS(1, 2), pre=3.0)
    c = certify(data, lmi=True)
    reference = circle_criterion(model)
    assert c.circle is not None and c.circle.certified == reference.certified is True
    assert c.circle.margin <= reference.margin + 1e-12  # the worst case over the error bound
    assert c.lmi is None and c.by == ["circle"]
    assert c.reasons["lmi"].startswith("lmi certificate: refused: needs a model of the plant")
    assert c.reasons["circle"].startswith("certified: margin")
    with pytest.raises(OutOfScope, match="needs a model of the plant"):
        lmi_certificate(data)


def test_certify_a_coarse_measured_loop_names_the_frequency():
    w0 = 10**0.7
    plant = w0**2 / ((s + 1) * (s**2 + 0.1 * w0 * s + w0**2))  # damping 0.05, between 5-per-decade samples
    w = np.logspace(-2, 3, 26)
    c = certify(Loop(ct.frd(np.squeeze(plant(1j * w)), w), HIGS(1.0, 0.2)), lmi=False)
    assert not c.certified and c.circle.too_coarse_near is not None
    assert w0 / 10**0.2 <= c.circle.too_coarse_near <= w0 * 10**0.2
    assert c.reasons["circle"].startswith("not certified: the data are too coarse near omega = ")


@pytest.mark.parametrize("plant_of", [lambda: 1 / (s + 1) ** 2, lambda: 1 / ((s + 1) * (s + 2))])
def test_clegg_loop_infinite_sector_margin_is_finite_at_a_finite_frequency(plant_of):
    """Sector [0, inf): Re(1/G) -> -inf for a relative degree 2, so never certified; the margin is Re(1/G)
    where Re G is most negative, checked against that point found on a dense grid of the plant's own formula."""
    plant = plant_of()
    c = circle_criterion(Loop(plant, CleggIntegrator(1.0)))
    w = np.logspace(-3, 3, 600001)
    num, den = (np.asarray(x, dtype=float).ravel() for x in (plant.num[0][0], plant.den[0][0]))
    G = np.polyval(num, 1j * w) / np.polyval(den, 1j * w)
    i = int(np.argmin(G.real))
    assert not c.certified and math.isfinite(c.margin) and math.isfinite(c.worst_omega)
    assert abs(c.worst_omega - w[i]) < 1e-4 * w[i]
    at = complex(np.polyval(num, 1j * c.worst_omega) / np.polyval(den, 1j * c.worst_omega))
    assert at.real <= G[i].real + 1e-12 and abs(c.margin - (1 / at).real) < 1e-9 * abs(c.margin)
    assert "relative degree 2" in c.note and "never certified" in str(c)


def test_clegg_loop_of_relative_degree_one_is_certified_by_output_strict_passivity():
    """1/G = 1 + s: Re(1/G) = 1 at every frequency (the margin, independent of the grid)."""
    c = circle_criterion(Loop(1 / (s + 1), CleggIntegrator(1.0)))
    assert c.certified and abs(c.margin - 1) < 1e-9 and c.note == ""
