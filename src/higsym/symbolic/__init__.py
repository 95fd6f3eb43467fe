"""The SymPy side of higsym: every closed form derived from the model (imported on request only).

* :mod:`~higsym.symbolic.symbols`: the symbols, declared once with their assumptions;
* :mod:`~higsym.symbolic.model`: regions, integrator and gain outputs, eq. ``eq.Fr HIGS TD``;
* :mod:`~higsym.symbolic.switching`: eq. ``eq:gamma calc``, eq. ``eq:gamma``, the regimes;
* :mod:`~higsym.symbolic.harmonics`: ``a_n``, ``b_n`` (eqs. ``eq:anbn``, ``a1b1``, ``HDF``);
* :mod:`~higsym.symbolic.architectures`: the cut-off tuning of Section IV;
* :mod:`~higsym.symbolic.latex`: a reader for the paper's printed LaTeX;
* :mod:`~higsym.symbolic.codegen` and :mod:`~higsym.symbolic.emit`: the emitted code.
"""

__all__: list[str] = []  # the derivations live in the submodules listed above
