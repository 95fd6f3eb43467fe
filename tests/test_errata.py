"""One regression test per erratum: fails if a correction regresses or a printed form starts to match."""

import json
import subprocess
import sys
from pathlib import Path

import mpmath
import pytest
import sympy as sp

from higsym.symbolic import errata, paper
from higsym.symbolic import harmonics as sh
from higsym.symbolic import switching as ss
from higsym.symbolic.latex import read
from higsym.symbolic.symbols import e_hat, gamma, k_h

TOL = mpmath.mpf("1e-25")


@pytest.fixture(scope="module")
def found():
    return {e.label: e for e in errata.find_errata()}


def test_the_errata_found_are_exactly_these(found):
    assert set(found) == {"a1b1", "eq:anbn", "HDF", "eq:gamma"}


def test_a1b1_gain_term(found):
    printed = paper.equation("a1b1", "a_1").expr
    derived = sh.coefficients_direct(1)[0] / 2  # the paper's 1/T normalization
    assert errata.max_difference(printed, derived) > mpmath.mpf("1e-3")
    # the whole discrepancy is the gain term cos(2 gamma - 1) versus cos(2 gamma) - 1
    term = k_h * e_hat / (4 * sp.pi) * (sp.cos(2 * gamma - 1) - (sp.cos(2 * gamma) - 1))
    assert errata.max_difference(printed - term, derived) < TOL
    assert errata.max_difference(read(errata.CORRECTED["a1b1"]), 2 * derived) < TOL
    w = found["a1b1"].witness
    assert abs(float(w["model"]) - float(w["simulator"])) < 1e-8 and abs(float(w["printed"]) - float(w["model"])) > 1e-3


def test_anbn_normalization(found):
    w = found["eq:anbn"].witness
    assert float(w["model"]) == pytest.approx(2 * float(w["printed"]), rel=1e-12)
    assert float(w["simulator"]) == pytest.approx(float(w["model"]), rel=1e-8)
    assert "2}{T}" in found["eq:anbn"].corrected


def test_hdf_missing_j(found):
    printed = paper.equation("HDF", "D(j omega)").expr
    derived = sh.describing_function_alpha1()
    assert errata.max_difference(printed, derived) > mpmath.mpf("1e-2")
    assert errata.max_difference(read(errata.CORRECTED["HDF"]), derived) < TOL
    w = found["HDF"].witness
    assert abs(complex(w["model"]) - complex(w["simulator"])) < 1e-8
    assert abs(complex(w["printed"]) - complex(w["model"])) > 1e-2


def test_eq_gamma_negative_in_the_gain_regime(found):
    w = found["eq:gamma"].witness
    assert float(w["printed"]) < 0 and float(w["model"]) == 0 and float(w["simulator"]) == 0
    # in its own regime eq. gamma agrees with the derivation
    assert errata.agrees(sp.tan(paper.equation("eq:gamma", "gamma").expr / 2), sp.tan(ss.gamma_closed_form() / 2))


def test_agreements():
    assert all(errata.agreements().values())


def test_prose_claims():
    claims = {c.claim: c for c in errata.check_claims()}
    assert not claims["substituting alpha = 1 in a1b1 gives the describing function HDF"].holds
    assert claims["HIGS phase lag at high frequency"].holds
    assert claims["HIGS phase advantage over the linear integrator"].holds
    assert claims["fractional-order HIGS: phase between -38 deg and 0 deg"].holds


def test_json_report_schema():
    data = json.loads(errata.report("json"))
    assert isinstance(data, list) and data
    for item in data:
        assert set(item) == {"label", "printed", "corrected", "witness", "cause"}
        assert {"parameters", "printed", "model", "simulator"} <= set(item["witness"])


def test_errata_tex_is_current():
    script = Path(__file__).resolve().parents[1] / "derivations" / "errata.py"
    proc = subprocess.run([sys.executable, str(script), "--check"], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stdout


@pytest.mark.parametrize("argv", [["errata", "--format", "xml"], ["errata", "--label", "nope"]])
def test_cli_bad_input(argv):
    proc = subprocess.run([sys.executable, "-m", "higsym.cli", *argv], capture_output=True, text=True)
    assert proc.returncode == 2 and len(proc.stderr.strip().splitlines()) == 1 and proc.stdout == ""
