"""Every transcription stands, token by token, in the paper's LaTeX source under its label."""

import os
import re
from pathlib import Path

import pytest
import sympy as sp

from higsym.symbolic import paper
from higsym.symbolic.symbols import alpha, e_hat, gamma, k_h, omega, omega_h

# The paper's LaTeX source is not part of the repository. These checks run where it is given
# (.ci/run gives it); a path that is given but missing is a failure, not a skip.
SOURCE_VARIABLE = "HIGSYM_PAPER_SOURCE"


def _tokens(text: str) -> str:
    return "".join(text.split())


@pytest.fixture(scope="module")
def source() -> str:
    given = os.environ.get(SOURCE_VARIABLE)
    if not given:
        pytest.skip(f"the paper's LaTeX source is not part of the repository; set {SOURCE_VARIABLE}"
                    " to its path to check the transcriptions against it")
    path = Path(given)
    if not path.is_file():
        pytest.fail(f"{SOURCE_VARIABLE}={given!r} is not a file")
    return path.read_text()


def _labels_around(src: str, pos: int) -> list[str]:
    ends = [r"\end{equation}", r"\end{subequations}", r"\end{align}"]
    prev = max(src.rfind(e, 0, pos) for e in ends)
    nxt = min(i for i in (src.find(e, pos) for e in ends) if i >= 0)
    return re.findall(r"\\label\{([^}]*)\}", src[prev:nxt])


@pytest.mark.parametrize("eq", paper.equations(), ids=lambda e: f"{e.label}:{e.part}")
def test_transcription_is_in_the_source_under_its_label(source, eq):
    # compare with white space removed, on the uncommented lines only
    live = "\n".join(line for line in source.splitlines() if not line.lstrip().startswith("%"))
    flat, offsets = [], []
    for i, ch in enumerate(live):
        if not ch.isspace():
            flat.append(ch)
            offsets.append(i)
    flat = "".join(flat)
    pos = flat.find(_tokens(eq.latex))
    assert pos >= 0, f"{eq.label} {eq.part} not found in the paper"
    assert eq.label in _labels_around(live, offsets[pos])


@pytest.mark.parametrize("label", list(paper.CONTEXT))
def test_context_lines_are_in_the_source(source, label):
    assert _tokens(paper.CONTEXT[label]) in _tokens(source)


def test_reader_gives_the_expected_forms():
    g = paper.equation("eq:gamma", "gamma").expr
    assert sp.simplify(g - 2 * sp.atan((k_h * omega**alpha / omega_h - sp.cos(sp.pi * alpha / 2))
                                       / sp.sin(sp.pi * alpha / 2))) == 0
    a1 = paper.equation("a1b1", "a_1").expr
    assert a1.has(sp.cos(2 * gamma - 1))  # the misprint is read as printed
    assert paper.equation("Df", "D(omega, e_hat)").expr == (sp.Symbol("b_1") + sp.I * sp.Symbol("a_1")) / e_hat


def test_unknown_label():
    with pytest.raises(ValueError, match="label must be one of"):
        paper.equations("eq:nope")
