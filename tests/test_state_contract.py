"""The runners' explicit state (higsym.element.Runner: state_vector, load_state, copy), the orbit code's house
(higsym.orbits: modules of one job, no private name imported across modules) and its front door (a runner without
the state refused by name)."""

from __future__ import annotations

import ast
import importlib
from pathlib import Path

import control as ct
import numpy as np
import pytest

from higsym import FORE, HIGS, CleggIntegrator, Composite, FractionalHIGS, GeneralizedHIGS, LowPass, ParallelHIGS
from higsym.cglp import higs_cglp, reset_cglp
from higsym.discrete import DiscreteGeneralizedHIGS, DiscreteHIGS
from higsym.element import STATE_METHODS, ElementBase, check_state_contract, runner_memories
from higsym.loop import Loop
from higsym.orbits.polynomial import PolynomialElement
from higsym.timedomain.filters import StreamingLowPass
from higsym.timedomain.memory import CompressedMemory, FullMemory
from higsym.timedomain.stepper import Stepper

SRC = Path(__file__).resolve().parents[1] / "src" / "higsym"
s = ct.tf("s")

#: every built-in runner kind: the steppers (alpha 1, 0 and fractional, compiled and Python), the composites
#: (a fractional filter after, an order-1 filter after, a filter in parallel), the reset runner, the CgLp's two
#: (reset lead, a HIGS core's lead), the discrete ones and a static one
RUNNERS = {
    "HIGS": lambda: HIGS(2.0, 1.0).runner(0.01, 400),
    "fractional": lambda: FractionalHIGS(0.5, 1.0, 1.0).runner(0.01, 400),
    "alpha 0": lambda: FractionalHIGS(0.0, 1.0, 1.0).runner(0.01, 400),
    "generalized (fractional filter)": lambda: GeneralizedHIGS(0.5).runner(0.01, 400),
    "parallel (order-1 filter)": lambda: ParallelHIGS(0.5).runner(0.01, 400),
    "composite (order-1 filter after)": lambda: Composite(HIGS(), after=LowPass(1.0, 1.0)).runner(0.01, 400),
    "Clegg": lambda: CleggIntegrator().runner(0.01, 400),
    "FORE": lambda: FORE(1.0).runner(0.01, 400),
    "reset CgLp": lambda: reset_cglp(0.2).runner(0.01, 400),
    "HIGS CgLp": lambda: higs_cglp(0.5).runner(0.01, 400),
    "discrete": lambda: DiscreteHIGS(1.0, 10.0, 1.0, T_s=0.01).runner(0.01, 400),
    "discrete fractional": lambda: DiscreteHIGS(0.5, 10.0, 1.0, T_s=0.01).runner(0.01, 400),
    "discrete generalized": lambda: DiscreteGeneralizedHIGS(0.5, 10.0, T_s=0.01).runner(0.01, 400),
    "static": lambda: PolynomialElement(1.0, 0.2, 0.5).runner(0.01, 400),
}
INPUT = np.sin(0.07 * np.arange(300)) + 0.3 * np.sin(0.31 * np.arange(300) + 1.0) + 0.05


def _run(runner, samples) -> list:
    return [runner.step(float(v)) for v in samples]


@pytest.mark.parametrize("kind", list(RUNNERS))
def test_the_state_vector_round_trip_reproduces_the_next_outputs_bit_for_bit(kind):
    r = RUNNERS[kind]()
    _run(r, INPUT[:200])
    v = r.state_vector()
    assert v.dtype == float and v.ndim == 1 and np.all(np.isfinite(v) | np.isnan(v))
    c = r.copy()
    c.load_state(np.random.default_rng(1).normal(size=v.size))  # every entry overwritten ...
    c.load_state(v)  # ... and set back
    assert np.array_equal(c.state_vector(), v, equal_nan=True)
    assert _run(c, INPUT[200:]) == _run(r, INPUT[200:])


@pytest.mark.parametrize("kind", [k for k in RUNNERS if k not in ("static", "alpha 0")])
def test_the_state_vector_is_the_state_a_changed_entry_changes_the_next_outputs(kind):
    """Each runner's vector is wired to its state: moving its entries moves the outputs that follow (not for the
    static runner, which has none, nor alpha = 0, whose output ``omega_h*e`` projected onto the sector forgets its
    state: its states only give the steps' tolerances and slopes)."""
    r = RUNNERS[kind]()
    _run(r, INPUT[:200])
    v = r.state_vector()
    c = r.copy()
    c.load_state(np.where(np.isnan(v), v, v + 1e-3 * (1 + np.abs(v))))
    assert _run(c, INPUT[200:230]) != _run(r, INPUT[200:230])


@pytest.mark.parametrize("kind", list(RUNNERS))
def test_a_copy_is_independent(kind):
    r = RUNNERS[kind]()
    _run(r, INPUT[:150])
    c = r.copy()
    before = r.state_vector()
    _run(c, -2.0 * INPUT[150:])  # the copy driven elsewhere leaves the original as it was
    assert np.array_equal(r.state_vector(), before, equal_nan=True)
    twin = r.copy()
    assert _run(r, INPUT[150:]) == _run(twin, INPUT[150:])


def test_the_compiled_and_python_steppers_and_memories_have_the_same_state():
    el = FractionalHIGS(0.5, 1.0, 1.0)
    a, b = (Stepper(el, 0.01, 400, compiled=flag) for flag in (True, False))
    _run(a, INPUT[:200])
    _run(b, INPUT[:200])
    np.testing.assert_allclose(a.state_vector(), b.state_vector(), rtol=1e-12, atol=1e-14)
    assert len(a.STATES) + a.memory.state_size == a.state_vector().size
    full = FullMemory(0.5, 0.0, 0.01, 50)
    for x in INPUT[:20]:
        full.push(x)
    other = full.copy()
    other.load_state(full.state_vector())
    assert other.push(0.4) == full.push(0.4)


def test_memories_are_named_by_the_runners_that_hold_them():
    assert len(runner_memories(GeneralizedHIGS(0.5).runner(0.01, 400))) == 2  # the core's and the filter's
    assert runner_memories(HIGS().runner(0.01, 400)) == ()
    assert runner_memories(ParallelHIGS(0.5).runner(0.01, 400)) == ()  # an order-1 filter: no memory
    assert all(isinstance(m, CompressedMemory) for m in runner_memories(higs_cglp(0.5).runner(0.01, 400)))
    f = StreamingLowPass(0.5, 1.0, 0.01, 100)
    assert f.memories() == (f.memory,)


def test_load_state_refuses_a_vector_of_the_wrong_size_naming_it():
    r = FractionalHIGS(0.5, 1.0, 1.0).runner(0.01, 100)
    with pytest.raises(ValueError, match=r"vector must hold \d+ numbers"):
        r.load_state(np.zeros(3))
    with pytest.raises(ValueError, match="vector must hold 2 numbers"):
        CleggIntegrator().runner(0.01, 10).load_state([1.0])


# --- the front door: a user runner without the explicit state --------------------------------------------------

class _PlainRunner:
    """A runner of the old contract only: step, mode, state, passed (no state_vector, load_state, copy)."""

    passed = 0.0

    def __init__(self, inner):
        self.inner = inner

    @property
    def mode(self) -> int:
        return self.inner.mode

    def step(self, v: float) -> float:
        return self.inner.step(v)

    def state(self) -> dict:
        return self.inner.state()


class _UserFractional(ElementBase):
    """The fractional-order HIGS behind a runner of the old contract (an element written before the state)."""

    def __init__(self):
        self.core = FractionalHIGS(0.5, 1.0, 1.0)

    @property
    def parameters(self) -> dict:
        return self.core.parameters

    def hosidf(self, n, omega, dps=None):
        return self.core.hosidf(n, omega, dps)

    def runner(self, h, steps, variant="paper", memory="compressed", impulse=0.0, state=None):
        return _PlainRunner(self.core.runner(h, steps, variant, memory, impulse, state))

    def periodic(self, omega, samples, variant="paper"):
        return self.core.periodic(omega, samples, variant)

    @property
    def has_memory(self) -> bool:
        return True


def test_a_runner_without_the_state_is_refused_by_name_where_an_orbit_needs_it():
    loop = Loop(ct.tf([1], [1, 0.2, 1]), _UserFractional(), pre=1 + 0.3 / s)
    o = loop.periodic_orbit(0.3)  # the orbit itself needs no runner state
    reference = Loop(ct.tf([1], [1, 0.2, 1]), FractionalHIGS(0.5, 1, 1), pre=1 + 0.3 / s).periodic_orbit(0.3)
    assert np.max(np.abs(o.harmonics["e"] - reference.harmonics["e"])) == 0.0
    with pytest.raises(TypeError, match="the runner _PlainRunner lacks state_vector, load_state, copy") as info:
        o.stability(steps_per_period=100, history=8)
    assert "fractional memory" in str(info.value) and "Floquet multipliers" in str(info.value)
    from higsym.orbits.checks import check_on_orbit

    with pytest.raises(TypeError, match="lacks state_vector"):
        check_on_orbit(o, steps_per_period=(100,), history=4, periods=2, n_max=2)
    with pytest.raises(TypeError, match="lacks load_state, copy"):
        check_state_contract(type("Half", (), {"state_vector": lambda self: np.zeros(0)})())
    assert STATE_METHODS == ("state_vector", "load_state", "copy")


# --- the house: the orbit package's modules and imports --------------------------------------------------------

def _module_of(path: Path) -> tuple[str, str]:
    parts = list(path.relative_to(SRC.parent).with_suffix("").parts)
    name = ".".join(parts[:-1] if parts[-1] == "__init__" else parts)
    package = name if path.name == "__init__.py" else name.rsplit(".", 1)[0]
    return name, package


def _is_module(dotted: str) -> bool:
    base = SRC.parent.joinpath(*dotted.split("."))
    return base.with_suffix(".py").exists() or (base / "__init__.py").exists()


def test_no_module_imports_a_private_name_from_another():
    """A private name (``_x``) stays in its module; private modules (``_params``, ``_kernels``, ...) may be imported,
    and their public names from them."""
    found = []
    for path in sorted(SRC.rglob("*.py")):
        if "_generated" in path.parts:
            continue
        name, package = _module_of(path)
        for node in ast.walk(ast.parse(path.read_text())):
            if not isinstance(node, ast.ImportFrom):
                continue
            if node.level:
                base = package.split(".")[: len(package.split(".")) - (node.level - 1)]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module or ""
            for alias in node.names:
                private = alias.name.startswith("_") and not alias.name.startswith("__")
                if private and not _is_module(f"{target}.{alias.name}"):
                    found.append(f"{name} imports {alias.name} from {target} (line {node.lineno})")
    assert not found, "; ".join(found)


def test_the_orbit_package_is_modules_of_a_few_hundred_lines_and_short_functions():
    longest = []
    for path in sorted((SRC / "orbits").glob("*.py")):
        text = path.read_text()
        assert text.count("\n") <= 600, f"{path.name}: {text.count(chr(10))} lines"
        for node in ast.walk(ast.parse(text)):
            if isinstance(node, ast.FunctionDef) and node.end_lineno - node.lineno + 1 > 120:
                longest.append(f"{path.name}:{node.name} ({node.end_lineno - node.lineno + 1} lines)")
    assert not longest, longest


def test_the_old_paths_re_export_and_name_the_new_place_of_a_private_one():
    import higsym.bifurcation as bifurcation
    import higsym.orbit as orbit
    import higsym.orbits as orbits

    for old in (orbit, bifurcation):
        for name in old.__all__:
            assert getattr(old, name) is getattr(orbits, name)
    with pytest.raises(ImportError, match="higsym.orbits.stability.memory_multipliers"):
        exec("from higsym.orbit import _memory_multipliers", {})
    with pytest.raises(ImportError, match="CompressedMemory.lump_slow_modes"):
        exec("from higsym.bifurcation import _lump_slow_modes", {})
    for name in ("periodic_orbit", "closed_loop_hosidf", "continue_orbit", "OrbitError"):
        assert getattr(importlib.import_module("higsym"), name) is getattr(orbits, name)


def test_the_loop_hands_its_linear_system_over_as_one_read_only_object():
    loop = Loop(1 / (s * (s + 1)), HIGS(1, 2), pre=2.0)
    ls = loop.linear_system
    assert ls.nx == loop.nx and ls.modelled and np.array_equal(ls.A, loop.A) and np.array_equal(ls.Dz, loop.Dz)
    with pytest.raises(ValueError):
        ls.A[0, 0] = 1.0
    with pytest.raises(TypeError):
        ls.IN["w"] = 0
    import pickle  # the loop goes to worker processes (reproduce, executors): its system travels with it

    back = pickle.loads(pickle.dumps(loop)).linear_system
    assert back.IN == ls.IN and back.OUT == ls.OUT and np.array_equal(back.A, ls.A) and not back.A.flags.writeable
    with pytest.raises(TypeError):
        back.OUT["v"] = 0
    G = loop.linear_system_seen_by_element()
    w = np.array([0.3, 2.0])
    # the loop seen by the element, from the typed system, against the transfer functions: v = -pre*P*post/(1+...) w
    expected = 2.0 / (1j * w * (1j * w + 1)) / (1 + 0 * w)
    np.testing.assert_allclose(np.ravel(G(1j * w)), expected, rtol=1e-12)
