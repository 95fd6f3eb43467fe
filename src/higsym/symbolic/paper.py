"""The paper's equations exactly as printed, transcribed into SymPy by reading their LaTeX.

Each :class:`PrintedEquation` keeps the LaTeX text copied from the paper's LaTeX source
(``tests/test_paper.py`` checks, token by token, that it stands in the source under its
label, when the source is given by ``HIGSYM_PAPER_SOURCE``) and the SymPy form
read from that text by :func:`higsym.symbolic.latex.read`. :mod:`higsym.symbolic.errata` compares
them with the derivation. This module imports SymPy: it is not loaded by ``import higsym``.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import sympy as sp

from .._params import check_choice
from .latex import read


@dataclass(frozen=True)
class PrintedEquation:
    """One printed equation (or one side/branch of it) with its label.

    Examples
    --------
    >>> eq = equation("Df", "D(omega, e_hat)")
    >>> eq.label, eq.part
    ('Df', 'D(omega, e_hat)')
    """

    label: str
    part: str
    latex: str  # the right-hand side as printed (or the whole line for `relation`)

    @cached_property
    def expr(self) -> sp.Expr:
        return read(self.latex)


_EQUATIONS = [
    PrintedEquation("HDF", "D(j omega)", r"""\frac{\omega_h}{j\omega}(\frac{\gamma}{\pi}+j\frac{e^{-2j\gamma}-1}{2\pi}-4j\frac{e^{-j\gamma}-1}{2\pi}) \nonumber \\
		+k_h(\frac{\pi-\gamma}{\pi}+\frac{e^{-2j\gamma}-1}{2\pi})"""),
    PrintedEquation("eq:gamma calc", "lhs", r"""\frac{\omega_h\hat{e}}{\omega^{\alpha}} \big(\sin(\gamma -\frac{\pi \alpha}{2})+\sin(\frac{\pi \alpha}{2})\big)"""),
    PrintedEquation("eq:gamma calc", "rhs", r"""k_h\hat{e} \sin(\gamma)"""),
    PrintedEquation("eq:gamma", "gamma", r"""2\arctan\left(\frac{\frac{k_h\omega^\alpha}{\omega_h}-\cos(\frac{\pi\alpha}{2})}{\sin(\frac{\pi\alpha}{2})} \right)"""),
    PrintedEquation("eq.Fr HIGS TD", "0 <= tau < gamma", r"""\frac{\omega_h \hat{e}}{\omega^\alpha} \big( \sin(\tau-\frac{\pi \alpha}{2}) + \sin(\frac{\pi \alpha}{2}) \big)"""),
    PrintedEquation("eq.Fr HIGS TD", "gamma <= tau < pi", r"""k_h \hat{e} \sin(\tau)"""),
    PrintedEquation("eq.Fr HIGS TD", "pi <= tau < gamma + pi", r"""\frac{\omega_h \hat{e}}{\omega^\alpha} \big(\sin(\tau-\frac{\pi \alpha}{2})-\sin(\frac{\pi \alpha}{2})\big)"""),
    PrintedEquation("Fourier", "a_0 term", r"""\frac{a_0}{2}"""),
    PrintedEquation("eq:anbn", "prefactor", r"""\frac{1}{T}"""),
    PrintedEquation("a1b1", "a_1", r"""\frac{\omega_h\hat{e}}{4\pi\omega^{\alpha}}\bigg[\cos(\frac{\pi \alpha}{2})-\cos(2\gamma-\frac{\pi \alpha}{2})-2\gamma \sin(\frac{\pi \alpha}{2}) \nonumber  \\
			&+2\cos(\gamma-\frac{\pi \alpha}{2})-2\cos(\gamma+\frac{\pi \alpha}{2})\bigg] \nonumber \\
			&+\frac{k_h\hat{e}}{4\pi}[\cos(2\gamma -1)]"""),
    PrintedEquation("a1b1", "b_1", r"""\frac{\omega_h\hat{e}}{4\pi\omega^{\alpha}}\bigg[2\gamma \cos(\frac{\pi \alpha}{2})-\sin(2\gamma -\frac{\pi \alpha}{2})+3\sin(\frac{\pi \alpha}{2}) \nonumber \\
			&-2\sin(\gamma + \frac{\pi \alpha}{2})+2\sin(\gamma-\frac{\pi \alpha}{2})\bigg] \nonumber \\
			&+\frac{k_h\hat{e}}{4\pi}[2\pi - 2\gamma+\sin(2\gamma)]"""),
    PrintedEquation("Df", "D(omega, e_hat)", r"""\frac{b_1 + ja_1}{\hat{e}}"""),
]

#: the LaTeX of ``eq:anbn`` and ``Fourier`` around the transcribed parts, for the source check
CONTEXT = {
    "eq:anbn": r"a_n=\frac{1}{T}\int_{0}^{T}u(t)\cos(n\omega t) \mathrm{d}t",
    "Fourier": r"u(t)=\frac{a_0}{2}+\sum_{n=1}^{\infty}(a_n \cos(n\omega t)+b_n \sin(n\omega t))",
}

LABELS = tuple(dict.fromkeys(eq.label for eq in _EQUATIONS))


def equations(label: str | None = None) -> list[PrintedEquation]:
    """The transcriptions, all or those of one label (``ValueError`` for an unknown label).

    Examples
    --------
    >>> [eq.part for eq in equations("a1b1")]
    ['a_1', 'b_1']
    """
    if label is None:
        return list(_EQUATIONS)
    check_choice("label", label, LABELS)
    return [eq for eq in _EQUATIONS if eq.label == label]


def equation(label: str, part: str) -> PrintedEquation:
    """The printed equation ``label`` (one of :data:`LABELS`), its ``part`` (a side or branch).

    Examples
    --------
    >>> equation("eq:gamma", "gamma").expr
    2*atan((k_h*omega**alpha/omega_h - cos(pi*alpha/2))/sin(pi*alpha/2))
    """
    for eq in equations(label):
        if eq.part == part:
            return eq
    raise ValueError(f"no part {part!r} of {label!r}")


__all__ = ["PrintedEquation", "equations", "equation", "LABELS", "CONTEXT"]
