"""One name per quantity (issue 32): the names the toolkit uses and the aliases it keeps, and higsym.loop split into
modules of one job that it re-exports. Each alias is the same object as the name, each figure is checked against an
independent route (python-control's closed-loop responses, a figure drawn the other way)."""

from __future__ import annotations

import ast
import importlib
import math
from pathlib import Path

import control as ct
import numpy as np
import pytest

import higsym
from higsym import FractionalHIGS
from higsym.model import HIGS, higs

SRC = Path(__file__).resolve().parents[1] / "src" / "higsym"
s = ct.tf("s")


# --- higsym.loop split: modules of one job, every old import still there ----------------------------------------

SPLIT = ("loop", "verdicts", "circle", "recurrence")


@pytest.mark.parametrize("module", SPLIT)
def test_the_loop_modules_are_under_a_thousand_lines_with_functions_under_120(module):
    text = (SRC / f"{module}.py").read_text()
    assert text.count("\n") <= 1000, f"{module}.py: {text.count(chr(10))} lines"
    long = [f"{node.name} ({node.end_lineno - node.lineno + 1} lines)" for node in ast.walk(ast.parse(text))
            if isinstance(node, ast.FunctionDef) and node.end_lineno - node.lineno + 1 > 120]
    assert not long, long


def test_higsym_loop_re_exports_every_name_it_offered_from_its_new_module():
    loop = importlib.import_module("higsym.loop")
    assert set(loop.__all__) == {
        "Loop", "LoopResponse", "CircleCriterion", "DivergenceWarning", "Verdict", "judge_record", "warn_if_diverging",
        "SETTLE_BAND", "GROWTH_FACTOR", "GROWTH_FLOOR", "VERDICTS", "as_element", "circle_criterion", "hosidf_frd",
        "linear_states", "pid_loop", "COMPILED", "HOLDS", "halve_until_converged", "relative_change", "rise_time",
        "settling_time", "BETWEEN", "DEFAULT_SAMPLES", "HarmonicsNotCovered"}
    for name in loop.__all__ + ["check_record_size", "REFINED", "STEP_FIGURES", "RECORD_FLOATS", "MAX_RECORD_BYTES",
                                "MIN_TIME_CONSTANTS", "PERIODIC_GROWTH_FLOOR"]:
        homes = [m for m in SPLIT[1:] if name in importlib.import_module(f"higsym.{m}").__all__]
        assert len(homes) <= 1, (name, homes)
        if homes:
            assert getattr(loop, name) is getattr(importlib.import_module(f"higsym.{homes[0]}"), name), name
    for name in ("LoopResponse", "DivergenceWarning", "circle_criterion"):
        assert getattr(higsym, name) is getattr(loop, name)


# --- HIGS: the lower-case function, HIGS its alias ---------------------------------------------------------------

def test_higs_and_its_alias_HIGS_are_one_function_giving_the_fractional_higs_at_alpha_1():
    assert HIGS is higs and higsym.HIGS is higs and higsym.higs is higs
    for h in (higs(2.0, 3.0), HIGS(2.0, 3.0), HIGS(omega_h=2.0, k_h=3.0)):
        assert type(h) is FractionalHIGS and h == FractionalHIGS(1, 2.0, 3.0)
        assert hash(h) == hash(FractionalHIGS(1, 2.0, 3.0))
        assert repr(h) == "FractionalHIGS(alpha=1, omega_h=2.0, k_h=3.0)"
    assert higs() == FractionalHIGS(1, 1.0, 1.0)
    with pytest.raises(ValueError, match="omega_h"):
        higs(-1.0)
    with pytest.raises(ValueError, match="k_h"):
        HIGS(1.0, 0.0)


# --- HOSIDFResponse, HosidfResponse its alias ---------------------------------------------------------------------

def test_hosidf_response_and_its_alias_are_one_class_with_the_closed_form_values():
    from higsym.response import HOSIDFResponse, HosidfResponse, frequency_response

    assert HosidfResponse is HOSIDFResponse
    h = FractionalHIGS(0.6, 2.0, 1.5)
    r = frequency_response(h, [0.5, 5.0], n=[1, 3])
    assert isinstance(r, HOSIDFResponse) and isinstance(r, HosidfResponse)
    # against the mpmath path at 30 digits (route 1 at high precision, not the float64 grid)
    for i, n in enumerate((1, 3)):
        for j, w in enumerate((0.5, 5.0)):
            assert abs(r.N[i, j] - complex(h.hosidf(n, w, dps=30))) <= 1e-12 * abs(r.N[i, j])


# --- LoopResponse.record_metrics, figures its alias ---------------------------------------------------------------

def _same(a: dict, b: dict) -> bool:
    return a.keys() == b.keys() and all(a[k] == b[k] or (math.isnan(a[k]) and math.isnan(b[k])) for k in a)


def test_record_metrics_and_its_alias_figures_give_one_dict_and_metrics_adds_the_verdict():
    from higsym.loop import Loop

    res = Loop(5 / (s**2 + 0.4 * s + 4), 1.0).step(t_end=80.0)
    m = res.record_metrics()
    assert _same(m, res.figures()) and _same(res.record_metrics((0.0, 10.0)), res.figures(window=(0.0, 10.0)))
    assert set(res.metrics()) == set(m) | {"verdict", "verdict_rate_per_s", "verdict_note"}
    # the closed loop 5/(s^2 + 0.4 s + 9): steady state 5/9, overshoot exp(-pi*zeta/sqrt(1 - zeta^2)) of a second-order
    # system, zeta = 0.4/(2*3) (python-control's step_info on its default grid misses the peak by 0.6 %)
    zeta = 0.4 / 6
    assert m["final_value"] == pytest.approx(5 / 9, rel=1e-9)
    assert m["overshoot_pct"] == pytest.approx(100 * math.exp(-math.pi * zeta / math.sqrt(1 - zeta**2)), rel=1e-4)


# --- ClosedLoopHOSIDF: e, y, u stored; S, T, CS, PS read-only aliases ----------------------------------------------

@pytest.fixture(scope="module")
def linear_sweeps():
    from higsym.loop import Loop

    P = 1 / (s * (s + 1))
    loop = Loop(P, 2.0)
    w = np.array([0.5, 1.0, 3.0])
    return P, w, (loop.closed_loop_hosidf(w, n_max=3, progress=False),
                  loop.closed_loop_hosidf(w, n_max=3, source="d", progress=False))


def test_the_paper_names_are_the_stored_signals_themselves(linear_sweeps):
    _, _, (r, d) = linear_sweeps
    assert r.S is r.e and r.T is r.y and r.CS is r.u and d.PS is d.y
    for name in ("S", "T", "CS", "PS"):
        with pytest.raises(AttributeError):
            setattr(r, name, r.e)
    for res, names, source in ((r, ("PS",), "r"), (d, ("S", "T", "CS"), "d")):
        for name in names:
            with pytest.raises(ValueError, match=f"source={source!r}"):
                getattr(res, name)


def test_the_first_harmonics_of_a_linear_loop_are_python_controls_sensitivities(linear_sweeps):
    P, w, (r, d) = linear_sweeps
    L = (2 * P)(1j * w)
    np.testing.assert_allclose(r.S[0], 1 / (1 + L), rtol=1e-9)
    np.testing.assert_allclose(r.T[0], L / (1 + L), rtol=1e-9)
    np.testing.assert_allclose(r.CS[0], 2 / (1 + L), rtol=1e-9)
    np.testing.assert_allclose(d.PS[0], P(1j * w) / (1 + L), rtol=1e-9)


# --- cglp: Table.plot, plot_cglp_table its wrapper ----------------------------------------------------------------

def test_the_cglp_table_plots_itself_and_the_function_draws_the_same_figure():
    from higsym.cglp import Table, cglp_table, plot_cglp_table

    table = cglp_table(alphas=(0.0, 0.5, 1.0), samples=256)
    a, b = table.plot(), plot_cglp_table(table)
    assert a.shape == b.shape == (3,)
    for x, y in zip(a, b):
        lines = [(ln.get_xdata(), ln.get_ydata()) for ln in x.get_lines()]
        assert lines and len(lines) == len(y.get_lines())
        for (x0, y0), ln in zip(lines, y.get_lines()):
            assert np.array_equal(x0, ln.get_xdata()) and np.array_equal(y0, ln.get_ydata())
    # the drawn lead is the table's, the table's the describing function's phase at omega_c = 1
    assert np.allclose(a[0].get_lines()[0].get_ydata(), [r["lead_deg"] for r in table.rows])
    with pytest.raises(ValueError, match="lead_deg"):
        Table("demo", ["alpha"], [{"alpha": 0.0}]).plot()


# --- Loop.__init__: each part asked once whether it is measured ----------------------------------------------------

def test_the_loop_asks_each_part_once_whether_it_is_measured(monkeypatch):
    import higsym.loop as loop_module

    asked = []
    original = loop_module.is_frd

    def counting(part):
        asked.append(id(part))
        return original(part)

    monkeypatch.setattr(loop_module, "is_frd", counting)
    w = np.logspace(-2, 2, 200)
    plant = ct.frd((1 / (s * (s + 1)))(1j * w), w)
    element = ct.frd((2 / (s + 3))(1j * w), w)
    loop = loop_module.Loop(plant, element, pre=2.0)
    assert loop.measured == ("plant", "element")
    assert len(asked) == 5  # the element and the four linear parts, once each
    asked.clear()
    assert loop_module.Loop(1 / (s + 1), FractionalHIGS(0.5, 1.0, 1.0)).measured == ()
    assert len(asked) == 4  # the four linear parts (the element is no linear part)
