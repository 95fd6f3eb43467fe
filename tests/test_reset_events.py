"""Reset elements in a loop, in time and in stability, against references written here without higsym.

The loop: the plant ``1/((s + 1)(s + 2))`` (companion form, ``y = x1``), the gain ``pre = K`` (``v = K*e``,
``e = r - y``) and the reset element ``dx_r/dt = -omega_r*x_r + v``, ``x_r -> gamma_r*x_r`` when ``v`` crosses
zero, ``u = k*x_r``. The references:

* an event-located simulation (``scipy.integrate.solve_ivp`` with the crossing of ``v`` as a terminal event,
  the reset applied there, DOP853 at ``rtol = 1e-12``);
* the closed-form monodromy of the orbit: the products of ``exp(A*dt)`` between its resets and, at each
  reset, the saltation matrix ``S = R + (f+ - R f-) n^T/(dv/dt)`` (``R`` the reset map, ``f-``, ``f+`` the
  flow just before and after it, ``n`` the gradient of ``v``, ``dv/dt`` its rate along ``f-``); the orbit
  itself by Newton on the event-located period map with that monodromy.

Three loops at 1 rad/s: the Clegg integrator behind ``pre = 10`` (its orbit attracts at 0.532 a period, a
complex pair) and ``pre = 2`` (0.0295), and ``GFORE(0.5, -0.3, 1)`` behind ``pre = 5`` (0.0948, real).
"""

from __future__ import annotations

import math
import warnings

import control as ct
import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.linalg import expm

from higsym.loop import Loop
from higsym.reset import GFORE, CleggIntegrator, ResetRunner
from higsym.timedomain.blocks import hold_response

S = ct.tf("s")
PLANT = 1 / ((S + 1) * (S + 2))
#: name: (element, pre, (K, omega_r, gamma_r, k)) for the loop of the module docstring
CASES = {"Clegg, pre 10": (CleggIntegrator(1.0), 10.0, (10.0, 0.0, 0.0, 1.0)),
         "Clegg, pre 2": (CleggIntegrator(1.0), 2.0, (2.0, 0.0, 0.0, 1.0)),
         "GFORE, pre 5": (GFORE(0.5, -0.3, 1.0), 5.0, (5.0, 0.5, -0.3, 1.0))}


class EventLoop:
    """The loop of the module docstring, state ``z = (x1, x2, x_r)``, driven by ``r(t)`` (``rdot`` its rate)."""

    def __init__(self, K, omega_r, gamma_r, k, r=math.sin, rdot=math.cos):
        self.K, self.R, self.r, self.rdot = K, np.diag([1.0, 1.0, gamma_r]), r, rdot
        self.A = np.array([[0.0, 1.0, 0.0], [-2.0, -3.0, k], [-K, 0.0, -omega_r]])
        self.b = np.array([0.0, 0.0, K])
        self.n = np.array([-K, 0.0, 0.0])  # v = K*(r - x1): its gradient in z

    def f(self, t, z):
        return self.A @ z + self.b * self.r(t)

    def v(self, t, z):
        return self.K * (self.r(t) - z[0])

    def run(self, z, t0, t1):
        """``(z(t1), [(t_i, z(t_i-)), ...])`` from ``z(t0) = z``, the resets located as events."""
        v = lambda t, zz: self.v(t, zz)  # noqa: E731
        v.terminal = True
        t, z, resets = t0, np.array(z, dtype=float), []
        while True:
            sol = solve_ivp(self.f, (t, t1), z, events=v, rtol=1e-12, atol=1e-14, method="DOP853")
            if sol.status != 1:
                return sol.y[:, -1], resets
            t, z = float(sol.t_events[0][0]), sol.y_events[0][0]
            resets.append((t, z.copy()))
            z = self.R @ z
            if t1 - t < 1e-9:
                return z, resets
            # off the event (where v = 0) before the next search, so that it is not found again
            sol = solve_ivp(self.f, (t, t + 1e-9), z, rtol=1e-13, atol=1e-15, method="DOP853")
            t, z = float(sol.t[-1]), sol.y[:, -1]

    def monodromy(self, z0, t0, T):
        """The period map's Jacobian at ``z0`` in closed form, and the map's value."""
        zT, resets = self.run(z0, t0, t0 + T)
        M, last = np.eye(3), t0
        for t, zm in resets:
            M = expm(self.A * (t - last)) @ M
            fm, fp = self.f(t, zm), self.f(t, self.R @ zm)
            rate = self.n @ fm + self.K * self.rdot(t)
            M = (self.R + np.outer(fp - self.R @ fm, self.n) / rate) @ M
            last = t
        return expm(self.A * (t0 + T - last)) @ M, zT

    def orbit(self, T):
        """The periodic orbit's state at ``t = 0``: Newton on the period map ``P(z) - z`` with the monodromy."""
        z = np.zeros(3)
        for _ in range(30):
            M, zT = self.monodromy(z, 0.0, T)
            dz = np.linalg.solve(np.eye(3) - M, zT - z)
            z = z + dz
            if np.max(np.abs(dz)) < 1e-13 * max(1.0, float(np.max(np.abs(z)))):
                return z
        raise AssertionError("the event-located orbit did not converge")  # pragma: no cover


def leading(mu):
    mu = np.asarray(mu)
    return mu[np.argsort(-np.abs(mu))]


def decay_multipliers(ev, z0, T, periods=5, size=1e-5):
    """The multipliers the perturbation's decay shows: the event-located loop started next to the orbit,
    ``d_p = z(p*T) - z0``; after the first period (where the fast third mode, below 1e-8, has gone) the
    perturbations follow ``d_(p+2) = c1*d_(p+1) + c0*d_p`` (two modes left), fitted by least squares; the
    roots of ``mu**2 - c1*mu - c0``. Also the mean per-period decay of ``|d_p|`` over the last periods."""
    z, d = z0 + size * np.array([1.0, 0.3, -0.5]), []
    for p in range(periods):
        z, _ = ev.run(z, p * T, (p + 1) * T)
        d.append(z - z0)
    rows = np.concatenate([np.stack([d[p + 1], d[p]], axis=1) for p in range(periods - 2)])
    rhs = np.concatenate([d[p + 2] for p in range(periods - 2)])
    (c1, c0), *_ = np.linalg.lstsq(rows, rhs, rcond=None)
    mean_decay = (np.linalg.norm(d[-1]) / np.linalg.norm(d[0])) ** (1 / (periods - 1))
    return leading(np.roots([1.0, -c1, -c0])), mean_decay


@pytest.mark.parametrize("case", list(CASES))
def test_stability_is_the_event_located_monodromy(case):
    """``stability()``'s multipliers are the orbit's true ones: those of the closed-form monodromy with the
    saltation matrices, and the decay of a perturbation in the event-located simulation; the verdict is
    right. (The simulated period map is second order in the step, its Jacobian first order at the resets:
    at 2000 steps per period the leading multiplier is within 1e-3 of the closed form, its magnitude 3e-5.)"""
    element, pre, params = CASES[case]
    T = 2 * math.pi
    ev = EventLoop(*params)
    z0 = ev.orbit(T)
    M, _ = ev.monodromy(z0, 0.0, T)
    exact = leading(np.linalg.eigvals(M))
    seen, mean_decay = decay_multipliers(ev, z0, T)
    # the two references agree with each other (the simulation's decay is the monodromy's)
    assert np.max(np.abs(seen - exact[:2])) < 1e-4 * abs(exact[0])
    assert abs(mean_decay - abs(exact[0])) < 0.1 * abs(exact[0])  # a complex pair beats: a loose check only
    orbit = Loop(PLANT, element, pre=pre).periodic_orbit(1.0)
    st = orbit.stability()
    mu = leading(st.multipliers)
    assert st.verdict == "attracting" and abs(exact[0]) < 1
    assert abs(abs(mu[0]) - abs(exact[0])) < 3e-5 * max(abs(exact[0]), 0.1)
    assert np.max(np.abs(mu[:2] - exact[:2])) < 2e-3 * abs(exact[0])
    assert abs(st.largest - abs(exact[0])) < 3e-5 * max(abs(exact[0]), 0.1)


def test_clegg_step_response_converges_at_second_order():
    """The Clegg loop's step response (``pre = 10``, its error crossing zero several times in 10 s) against the
    event-located simulation, as the step halves from 0.05: the observed order is 2 (the reset located
    inside the step and the linear parts' step split there), and the error at the finest step below 2e-5."""
    K, omega_r, gamma_r, k = CASES["Clegg, pre 10"][2]
    ev = EventLoop(K, omega_r, gamma_r, k, r=lambda t: 1.0, rdot=lambda t: 0.0)
    tt = np.linspace(0.0, 10.0, 201)
    z, ref, resets = np.zeros(3), [], 0
    for a, b in zip(tt, tt[1:]):
        ref.append(z[0])
        z, rs = ev.run(z, a, b)
        resets += len(rs)
    ref = np.array(ref + [z[0]])
    assert resets >= 4
    loop = Loop(PLANT, CleggIntegrator(1.0), pre=K)
    errors = []
    for n in (200, 400, 800, 1600, 3200):
        t = np.arange(n + 1) * (10.0 / n)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            y = loop.simulate(t, r=1.0).y
        errors.append(float(np.max(np.abs(y[:: n // 200] - ref))))
    orders = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    assert np.all((orders > 1.9) & (orders < 2.1)), orders
    assert errors[-1] < 2e-5


@pytest.mark.parametrize("case", ["Clegg, pre 10", "GFORE, pre 5"])
def test_the_sine_response_settles_on_the_orbit(case):
    """At 1000 steps per period the simulated steady state has the orbit's mean of ``e`` (0: half-wave
    symmetric) to rounding and its ``S_1`` to 1e-4 of it."""
    element, pre, _ = CASES[case]
    loop = Loop(PLANT, element, pre=pre)
    M = 1000
    t = np.arange(M * 60 + 1) * (2 * math.pi / M)
    res = loop.simulate(t, r=np.sin(t), period=2 * math.pi)
    e = res.e[-M - 1:-1]
    orbit = loop.periodic_orbit(1.0)
    assert abs(float(np.mean(e))) < 1e-12 and abs(orbit.mean("e")) < 1e-12
    S1 = 2j * np.fft.rfft(e)[1] / M  # X_1 = (1/M) sum e_n exp(-2j*pi*n/M), S_1 = 2j*X_1 (docs/conventions.md)
    assert abs(S1 - orbit.hosidf("e", 1)) < 1e-4 * abs(orbit.hosidf("e", 1))


def test_the_fused_loop_splits_at_the_resets_as_the_python_loop_does(monkeypatch):
    """The compiled sample loop (run_block) and the runner stepped from Python split the step at the same
    resets, bit for bit (the compiled update in both); the numpy update within rounding."""
    loop = Loop(PLANT, GFORE(0.5, -0.3, 1.0), pre=5.0)
    t = np.arange(4001) * 5e-3
    fused = loop.simulate(t, r=np.sin(t))
    with monkeypatch.context() as m:
        m.setattr(ResetRunner, "run_loop", None)
        stepped = loop.simulate(t, r=np.sin(t))
        slow = loop.simulate(t, r=np.sin(t), compiled=False)
    for name in ("y", "u", "w", "e", "v"):
        assert np.array_equal(getattr(fused, name), getattr(stepped, name)), name
    assert fused.final_state[1] == stepped.final_state[1]
    assert np.max(np.abs(fused.y - slow.y)) < 1e-12 * np.max(np.abs(fused.y))
    assert np.sum(np.diff(np.sign(fused.v)) != 0) >= 6  # resets did happen


def test_hold_response_is_the_augmented_exponential():
    """``hold_response`` against scipy's ``expm`` of ``[[A, b], [0, 0]]*tau``, with a non-normal ``A`` whose
    norm takes several squarings, and at ``tau = 0``."""
    rng = np.random.default_rng(3)
    for A, tau in ((np.array([[-1.0, 40.0], [0.0, -2.0]]), 0.3), (rng.normal(size=(4, 4)), 0.05),
                   (np.array([[-3.0]]), 0.0)):
        n = A.shape[0]
        b = np.arange(1.0, n + 1)
        M = np.zeros((n + 1, n + 1))
        M[:n, :n], M[:n, n] = A * tau, b * tau
        ref = expm(M)[:n, n]
        out = np.zeros(n)
        hold_response(A, b, tau, out)
        assert np.max(np.abs(out - ref)) <= 1e-14 * max(1.0, float(np.max(np.abs(ref))))
