"""The compiled kernels (numba, :mod:`higsym.timedomain._kernels`) against the pure-Python path they transcribe."""

import numpy as np
import pytest
from scipy.signal import butter, lfilter

from higsym import FractionalHIGS
from higsym.timedomain import _kernels, simulator
from higsym.timedomain.simulator import grid_data, simulate, simulate_intervals

pytestmark = pytest.mark.skipif(not _kernels.ENABLED, reason="numba is not installed: no compiled path to check")


def _broadband(n, h=1e-2, seed=1):
    rng = np.random.default_rng(seed)
    b, a = butter(2, 0.05)
    t = np.arange(n) * h
    return t, lfilter(b, a, rng.standard_normal(n)) + 0.3 * np.sin(0.5 * t)


def _same(a, b):
    """Same trajectory: outputs to 1e-12 of their scale, the same modes, the same events (times to 1e-12)."""
    scale = max(float(np.max(np.abs(b.u))), 1e-300)
    assert float(np.max(np.abs(a.u - b.u))) <= 1e-12 * scale
    assert np.array_equal(a.mode, b.mode)
    assert [m for _, m in a.events] == [m for _, m in b.events]
    assert np.allclose([t for t, _ in a.events], [t for t, _ in b.events], rtol=0, atol=1e-12 * a.t[-1])
    assert a.fallbacks == b.fallbacks


@pytest.mark.parametrize("alpha, omega_h, k_h", [(0.6, 1.3, 0.9), (1, 1, 1), (0, 1, 2), (0.3, 30, 0.7),
                                                 (0.95, 0.2, 3.0)])
@pytest.mark.parametrize("method", ["periodic", "causal"])
@pytest.mark.parametrize("variant", ["paper", "projection"])
def test_compiled_simulation_is_the_python_one(alpha, omega_h, k_h, method, variant):
    t, e = _broadband(2**11)
    m = FractionalHIGS(alpha, omega_h, k_h)
    _same(simulate(m, t, e, method=method, variant=variant, compiled=True),
          simulate(m, t, e, method=method, variant=variant, compiled=False))


@pytest.mark.parametrize("variant", ["paper", "projection"])
def test_compiled_simulation_of_a_step_and_a_sine(variant):
    """A step at t0 (the closed-form tau**alpha term), a sine over two periods, a PD-like ramp."""
    m = FractionalHIGS(0.68, 30, 0.7)
    t = np.linspace(0, 40, 4001)
    e = np.tanh(t - 5) + 0.3 * np.sin(2 * t) + 1.0
    _same(simulate(m, t, e, "causal", variant, compiled=True), simulate(m, t, e, "causal", variant, compiled=False))
    t = np.linspace(0, 2 * np.pi, 1024, endpoint=False)
    for p in [(0.7, 1.5, 0.8), (0.5, 1.0, 1.0), (1.0, 1.0, 1.0)]:
        m = FractionalHIGS(*p)
        _same(simulate(m, t, np.sin(t), periods=2, variant=variant, compiled=True),
              simulate(m, t, np.sin(t), periods=2, variant=variant, compiled=False))


def test_run_of_the_orbit_solver_keeps_its_interface():
    t = np.linspace(0, 2 * np.pi, 256, endpoint=False)
    data = grid_data(0.5, 1.0, t, np.sin(t) + 0.3 * np.sin(3 * t), "periodic", periods=2)
    out_c = simulate_intervals(data, 0.5, 1.0, 1.0, "paper", None)
    out_p = simulate_intervals(data, 0.5, 1.0, 1.0, "paper", None, compiled=False)
    assert len(out_c) == 4 and out_c[1].dtype == np.int8 and isinstance(out_c[2], list)
    assert np.max(np.abs(out_c[0] - out_p[0])) <= 1e-12 and out_c[2] == out_p[2] and out_c[3] == out_p[3]


def test_the_module_switch_selects_the_python_path(monkeypatch):
    t, e = _broadband(64)
    called = []
    monkeypatch.setattr(_kernels, "run_intervals", lambda *a: called.append(1))
    monkeypatch.setattr(_kernels, "ENABLED", False)
    simulate(FractionalHIGS(0.5), t, e)
    assert not called


@pytest.mark.parametrize("compiled", [True, False])
def test_a_non_finite_grid_value_is_a_floating_point_error(compiled):
    t = np.arange(64) * 1e-2
    with pytest.raises(FloatingPointError, match=r"FractionalHIGS\(alpha=0.5.*non-finite .* at t = .*input e ="):
        simulate(FractionalHIGS(0.5, 1e10, 1), t, 1e300 * np.sin(t + 1), method="causal", compiled=compiled)


@pytest.mark.parametrize("compiled", [True, False])
def test_a_non_finite_output_of_the_kernel_is_a_floating_point_error(compiled, monkeypatch):
    """Even past the grid check, the kernel never passes a NaN on: it stops with the element, time and input."""
    t = np.arange(64) * 1e-2
    data = grid_data(0.5, 1.0, t, np.sin(t) + 0.5, "causal")
    data["J1"][20:] = np.nan
    monkeypatch.setattr(simulator, "_check_grid", lambda data, element: None)
    with pytest.raises(FloatingPointError, match=r"non-finite output at t = 0.21 \(input e = "):
        simulate_intervals(data, 0.5, 1.0, 1.0, "paper", None, linear=True, compiled=compiled,
                           element="FractionalHIGS(alpha=0.5)")


@pytest.mark.parametrize("alpha, omega_h, k_h", [(0.6, 1.3, 0.9), (1, 1, 1), (0, 1, 2), (0.3, 30, 0.7)])
@pytest.mark.parametrize("memory", ["full", "compressed"])
@pytest.mark.parametrize("variant", ["paper", "projection"])
def test_compiled_stepper_is_the_python_one(alpha, omega_h, k_h, memory, variant):
    from higsym.timedomain.stepper import Stepper

    h, n = 1e-3, 1500
    t = h * np.arange(n)
    e = np.sin(3 * t) + 0.4 * np.sin(17 * t) + 0.2
    out = []
    for compiled in (True, False):
        impulse = 0.01 if alpha > 0 else 0.0
        s = Stepper(FractionalHIGS(alpha, omega_h, k_h), h, n, variant=variant, memory=memory, impulse=impulse,
                    compiled=compiled)
        out.append((np.array([s.step(x) for x in e]), s.events, s.fallbacks, s.mode, s.u))
    (a, ea, fa, ma, ua), (b, eb, fb, mb, ub) = out
    assert float(np.max(np.abs(a - b))) <= 1e-12 * float(np.max(np.abs(b)))
    assert [m for _, m in ea] == [m for _, m in eb] and np.allclose([x for x, _ in ea], [x for x, _ in eb], atol=1e-12)
    assert (fa, ma, ua) == (fb, mb, ub)


@pytest.mark.parametrize("kind", ["full", "compressed"])
@pytest.mark.parametrize("nu, decay", [(0.3, 0.0), (0.6, 2.0)])
def test_compiled_memory_push_is_the_python_one(kind, nu, decay):
    from higsym.timedomain.memory import make_memory

    x = np.sin(np.arange(600) * 1e-2) + 0.5
    a, b = (make_memory(kind, nu, decay, 1e-3, 600, compiled=c) for c in (True, False))
    ra, rb = np.array([a.push(v) for v in x]), np.array([b.push(v) for v in x])
    assert np.array_equal(ra[0], rb[0])  # the step's unbounded rate at t0
    assert float(np.max(np.abs(ra[1:] - rb[1:]))) <= 1e-12 * float(np.max(np.abs(rb[1:])))
    assert a.j == b.j == 599


def test_compiled_streaming_low_pass_is_the_python_one():
    from higsym.timedomain.filters import StreamingLowPass, fractional_low_pass

    x = np.sin(0.01 * np.arange(500))
    for memory in ("full", "compressed"):
        ya, yb = ([f.push(v) for v in x] for f in (StreamingLowPass(0.32, 2.0, 0.01, 500, memory=memory,
                                                                      compiled=c) for c in (True, False)))
        assert float(np.max(np.abs(np.array(ya) - yb))) <= 1e-12
    assert float(np.max(np.abs(np.array(ya) - fractional_low_pass(x, 0.01, 0.32, 2.0)))) < 1e-9


@pytest.mark.parametrize("compiled", [True, False])
def test_stepper_memory_overflow_and_non_finite_output(compiled):
    from higsym.timedomain.stepper import Stepper

    s = Stepper(FractionalHIGS(0.5), 1e-2, 3, memory="full", compiled=compiled)
    for _ in range(3):
        s.step(1.0)
    with pytest.raises(ValueError, match="sized for steps=3"):
        s.step(1.0)
    s = Stepper(FractionalHIGS(0.5, 1e300, 1.0), 1e-2, 10, compiled=compiled)
    with pytest.raises(FloatingPointError, match=r"FractionalHIGS\(alpha=0.5.*non-finite output at t = .*input e ="):
        for _ in range(10):
            s.step(1e300)


@pytest.mark.parametrize("nu", [0.05, 0.4, 0.6, 0.999])
def test_compiled_far_moments_are_the_python_ones_and_the_integrals(nu):
    """The product rule's far moments: compiled = numpy lines to 1e-15, and both the integrals they stand for."""
    import mpmath

    from higsym.timedomain.operators import _far_moments

    h = 1e-2
    k = np.array([64.0, 65.0, 1000.0, 123456.0, 2.0**20])
    Ac, Bc = _far_moments(nu, h, k, compiled=True)
    Ap, Bp = _far_moments(nu, h, k, compiled=False)
    assert np.allclose(Ac, Ap, rtol=1e-15, atol=0) and np.allclose(Bc, Bp, rtol=1e-15, atol=0)
    with mpmath.workdps(30):  # int over [k h, (k+1) h] of t**(nu-1)/Gamma(nu), and of it times (t/h - k)
        for kk, a, b in zip(k, Ac, Bc):
            g = [mpmath.quad(lambda s: s**j * (mpmath.mpf(h) * (kk + s)) ** (nu - 1), [0, 1]) * h / mpmath.gamma(nu)
                 for j in (0, 1)]
            assert abs(a - float(g[0])) <= 1e-14 * a and abs(b - float(g[1])) <= 1e-14 * b


# --- the fused sample loop (timedomain/blocks.py) against the per-sample loop ---------------------------------------

def _per_sample(monkeypatch):
    """Hide every runner's run_loop: the loop then steps the runner in Python (its compiled steps)."""
    from higsym.composite import CompositeRunner
    from higsym.reset import ResetRunner
    from higsym.timedomain.stepper import _CompiledStepper

    for cls in (CompositeRunner, ResetRunner, _CompiledStepper):
        monkeypatch.setattr(cls, "run_loop", None)


def _both(monkeypatch, loop, t, **options):
    fused = loop.simulate(t, **options)
    with monkeypatch.context() as m:
        _per_sample(m)
        stepped = loop.simulate(t, **options)
    return fused, stepped


def _identical(a, b):
    """The fused loop is the per-sample loop bit for bit: outputs, modes, final states."""
    for name in ("y", "u", "w", "e", "v"):
        assert np.array_equal(getattr(a, name), getattr(b, name)), name
    assert np.array_equal(a.mode, b.mode)
    assert np.array_equal(a.final_state[0], b.final_state[0]) and a.final_state[1] == b.final_state[1]


@pytest.mark.parametrize("alpha", [0.0, 0.5, 1.0])
@pytest.mark.parametrize("variant", ["paper", "projection"])
@pytest.mark.parametrize("memory", ["full", "compressed"])
@pytest.mark.parametrize("omega_f", [None, 10 * 1.8 * 200 * np.pi])
def test_fused_pid_loop_is_the_per_sample_loop(alpha, variant, memory, omega_f, monkeypatch):
    """The paper's PID loop (a Composite: the generalized HIGS, its fractional filter, both memories), the ideal
    PD's impulse into the stepper or the proper PD's ramp, both holds."""
    from higsym.loop import pid_loop

    t = np.arange(4001) * 2e-6
    for hold in ("zoh", "linear"):
        _identical(*_both(monkeypatch, pid_loop(alpha, omega_f=omega_f), t, r=1.0, variant=variant, memory=memory,
                          hold=hold))


@pytest.mark.parametrize("element", ["FractionalHIGS", "ParallelHIGS", "Clegg", "GFORE", "CgLp"])
def test_fused_loop_for_each_runner_kind(element, monkeypatch):
    """The bare FractionalHIGS (its Stepper, through HIGSRunner), architecture b (an order-1 filter beside the core,
    the PD's impulse into it), the reset runners, and a runner without run_loop (the CgLp's lead: stepped in
    Python either way)."""
    import control as ct

    from higsym import ParallelHIGS
    from higsym.cglp import higs_cglp
    from higsym.loop import Loop
    from higsym.reset import GFORE, CleggIntegrator

    s = ct.tf("s")
    make = {"FractionalHIGS": lambda: FractionalHIGS(0.6, 2.0, 1.5), "ParallelHIGS": lambda: ParallelHIGS(0.5),
            "Clegg": lambda: CleggIntegrator(2.0), "GFORE": lambda: GFORE(1.0, -0.5, 2.0),
            "CgLp": lambda: higs_cglp(0.7, 1.0)}[element]
    loop = Loop(1 / (s * (s + 1)), make(), pre=1 + s / 3, post=3.0, parallel=0.5)
    t = np.arange(6001) * 2e-3
    for source in ("r", "d"):
        signals = {source: 0.7 + np.sin(2.0 * t)}
        for variant in ("paper", "projection"):
            _identical(*_both(monkeypatch, loop, t, variant=variant, **signals))


def test_fused_open_loop_runs_and_event_growth(monkeypatch):
    """run_loop on an open-loop feed equals step in a loop, also past the stepper's first 256 events (the record
    grown and the block resumed) and across a Python step before and after a block."""
    from higsym import GeneralizedHIGS
    from higsym.timedomain.blocks import LoopFeed

    v = np.sin(np.arange(20000) * 0.05) + 0.1 * np.sin(np.arange(20000) * 0.71)
    a, b = (GeneralizedHIGS(0.6).runner(1e-2, v.size, variant="projection") for _ in range(2))
    ref = np.array([b.step(x) for x in v])
    first = a.step(v[0])
    feed = LoopFeed.open_loop(v[1:15000])
    assert a.run_loop(feed) == 14999
    rest = [a.step(x) for x in v[15000:]]
    assert np.array_equal(np.concatenate([[first], feed.w, rest]), ref)
    assert len(a.core.stepper.events) > 300 and a.core.stepper.events == b.core.stepper.events
    assert a.state() == b.state() and a.j == b.j


def test_fused_loop_errors_are_the_python_ones(monkeypatch):
    """A memory sized too small and a non-finite output raise as the per-sample loop does."""
    import control as ct

    from higsym import GeneralizedHIGS
    from higsym.loop import Loop
    from higsym.timedomain.blocks import LoopFeed

    r = GeneralizedHIGS(0.5).runner(1e-2, 50, memory="full")
    with pytest.raises(ValueError, match="sized for"):
        r.run_loop(LoopFeed.open_loop(np.ones(80)))
    s = ct.tf("s")
    for fused in (True, False):
        with monkeypatch.context() as m:
            if not fused:
                _per_sample(m)
            loop = Loop(1 / (s - 50), FractionalHIGS(1.0, 1e300, 1e300), pre=1e300)
            with pytest.raises(FloatingPointError, match=r"FractionalHIGS\(alpha=1.*non-finite output at t = "):
                loop.simulate(np.arange(2000) * 1e-3, r=1.0)


def test_without_numba_the_loop_steps_in_python(monkeypatch):
    """With the compiled kernels switched off (as without numba) every runner declines run_loop, and
    ``compiled=False`` never asks for it: the Python path, within rounding of the fused one."""
    from higsym.loop import pid_loop
    from higsym.timedomain import blocks

    t = np.arange(3001) * 2e-6
    fused = pid_loop(0.5).simulate(t, r=1.0)
    monkeypatch.setattr(blocks, "drive", lambda *a, **k: pytest.fail("the fused loop ran"))
    slow = pid_loop(0.5).simulate(t, r=1.0, compiled=False)
    assert np.max(np.abs(fused.y - slow.y)) <= 1e-12 * np.max(np.abs(slow.y)) and np.array_equal(fused.mode, slow.mode)
    monkeypatch.setattr(_kernels, "ENABLED", False)
    r = pid_loop(0.5).element.runner(2e-6, 10)
    assert r.run_loop(blocks.LoopFeed.open_loop(np.ones(10))) is None


@pytest.mark.parametrize("row", range(9))
def test_compiled_reset_steady_state_is_the_simulated_one(row, monkeypatch):
    """The reset elements' periodic steady state, a compiled period at a time (SimulatedPeriodicMap through the
    runner's run_loop): the Python loop's samples, modes, jumps and convergence record, bit for bit, on the
    verification grid's points (fewer samples)."""
    from higsym.periodic import SimulatedPeriodicMap
    from higsym.reset import ResetRunner
    from higsym.verification import RESET_GRID, reset_element

    omega_r, gamma_r, k, omega, _ = RESET_GRID[row]
    el = reset_element(omega_r, gamma_r, k)
    a, b = (SimulatedPeriodicMap(el, float(omega), 256, "paper", el.settle_periods) for _ in range(2))
    v = np.sin(np.arange(256) * (2 * np.pi / 256))
    wa, ma, ja = a.steady_state(v)
    monkeypatch.setattr(ResetRunner, "run_loop", None)  # the Python loop, sample by sample
    wb, mb, jb = b.steady_state(v)
    assert np.array_equal(wa, wb) and np.array_equal(ma, mb) and ja == jb
    assert a.steady_state_change == b.steady_state_change or (np.isnan(a.steady_state_change)
                                                             and np.isnan(b.steady_state_change))


@pytest.mark.parametrize("alpha", [0.68, 1.0])
def test_a_lead_behind_a_composite_and_the_compiled_periodic_steady_state(alpha, monkeypatch):
    """The kernel's lead stage (a CgLp's a*w + (1 - a)*LP(w)) is the lead runner's step, bit for bit, and
    periodic_steady_state is SimulatedPeriodicMap.steady_state (samples, modes, convergence record)."""
    from higsym import cglp
    from higsym.periodic import SimulatedPeriodicMap
    from higsym.timedomain.blocks import LoopFeed, periodic_steady_state

    C = cglp.higs_cglp(alpha, 1.0)
    v = np.sin(np.arange(3000) * (2 * np.pi / 256)) + 0.2
    ref = C.runner(2 * np.pi / 256, v.size)
    w_ref = np.array([ref.step(x) for x in v])
    r = C.runner(2 * np.pi / 256, v.size)
    feed = LoopFeed.open_loop(v)
    assert r.run_loop(feed) == v.size and np.array_equal(feed.w, w_ref) and r.state() == ref.state()
    pm = SimulatedPeriodicMap(C, 1.0, 128, "paper", 60)
    u = np.sin(np.arange(128) * (2 * np.pi / 128))
    w, mode, jumps, change = periodic_steady_state(C, C.runner(pm.T / 128, 60 * 128 + 1), u, 60, pm.T / 128)
    monkeypatch.setattr(cglp._LeadRunner, "run_loop", None)
    w2, mode2, jumps2 = pm.steady_state(u)
    assert np.array_equal(w, w2) and np.array_equal(mode, mode2) and jumps == jumps2 == []
    assert change == pm.steady_state_change
