"""A small LaTeX-to-SymPy reader for the paper's equations (only the constructs they use).

It lets :mod:`higsym.symbolic.paper` transcribe each equation by reading the exact LaTeX text of
the paper, so that a typing slip in a transcription cannot pass as a misprint.
"""

from __future__ import annotations

import re

import sympy as sp
from sympy.parsing.sympy_parser import implicit_multiplication, parse_expr, standard_transformations

from .symbols import alpha, e_hat, gamma, k_h, omega, omega_h, tau

_NOISE = [r"\nonumber", r"\\", r"\bigg", r"\Big", r"\big", r"\left", r"\right", "&", r"\quad", r"\,",
          r"\hspace{3pt}", "..."]
_WORDS = {r"\omega_h": "omega_h", r"\omega": "omega", r"\hat{e}": "e_hat", r"\gamma": "gamma",
          r"\alpha": "alpha", r"\pi": "pi", r"\tau": "tau", r"\sin": "sin", r"\cos": "cos",
          r"\arctan": "atan", "k_h": "k_h"}
_LOCALS = {"omega_h": omega_h, "omega": omega, "e_hat": e_hat, "gamma": gamma, "alpha": alpha,
           "k_h": k_h, "tau": tau, "pi": sp.pi, "I": sp.I, "sin": sp.sin, "cos": sp.cos,
           "atan": sp.atan, "exp": sp.exp}


def _group(text: str, start: int) -> tuple[str, int]:
    """The brace group opening at ``text[start] == '{'``: its content and the index after it."""
    depth = 0
    for i in range(start, len(text)):
        depth += {"{": 1, "}": -1}.get(text[i], 0)
        if depth == 0:
            return text[start + 1:i], i + 1
    raise ValueError(f"unbalanced braces in {text!r}")


def _rewrite(text: str) -> str:
    out = []
    i = 0
    while i < len(text):
        if text.startswith(r"\frac", i):
            num, i = _group(text, i + 5)
            den, i = _group(text, i)
            out.append(f"(({_rewrite(num)})/({_rewrite(den)}))")
        elif text.startswith("e^{", i):
            arg, i = _group(text, i + 2)
            out.append(f" exp({_rewrite(arg)}) ")
        elif text.startswith("^{", i):
            arg, i = _group(text, i + 1)
            out.append(f"**({_rewrite(arg)})")
        elif text[i] == "^":
            m = re.match(r"\^(\\[a-zA-Z]+|\w)", text[i:])
            out.append(f"**({_rewrite(m.group(1))})")
            i += m.end()
        elif text[i] == "\\":
            m = re.match(r"\\[a-zA-Z]+(_h|\{e\})?", text[i:])
            word = m.group(0)
            if word not in _WORDS:
                raise ValueError(f"unsupported LaTeX command {word!r}")
            out.append(f" {_WORDS[word]} ")
            i += m.end()
        elif text.startswith("k_h", i):
            out.append(" k_h ")
            i += 3
        elif text[i] == "j" and not text[i - 1:i].isalpha():
            out.append(" I ")
            i += 1
        elif text[i] in "[{":
            out.append("(")
            i += 1
        elif text[i] in "]}":
            out.append(")")
            i += 1
        else:
            out.append(text[i])
            i += 1
    return "".join(out)


def read(latex: str) -> sp.Expr:
    r"""SymPy expression of one side of a printed equation (no ``=``).

    Examples
    --------
    >>> read(r"\frac{\omega_h}{k_h\omega^{\alpha}}")
    omega_h/(k_h*omega**alpha)
    """
    text = latex
    for noise in _NOISE:
        text = text.replace(noise, " ")
    code = " ".join(_rewrite(text).split())  # one line: the parser reads Python
    return parse_expr(code, local_dict=dict(_LOCALS),
                      transformations=standard_transformations + (implicit_multiplication,))


__all__ = ["read"]
