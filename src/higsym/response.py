"""The HOSIDF response of an element, a result object in python-control's style.

:func:`frequency_response` (also ``element.frequency_response(omega, n)`` on every element)
returns a :class:`HosidfResponse`: the element, the harmonics ``n``, the frequencies ``omega``
and ``N[i, j] = N_{n_i}(omega_j)`` in the convention of docs/conventions.md, with
:meth:`~HosidfResponse.plot` (Bode plot of each harmonic), :meth:`~HosidfResponse.to_table`
(a :class:`~higsym.tables.HarmonicTable`: CSV, JSON, LaTeX, DataFrame) and
:meth:`~HosidfResponse.to_frd` (a ``control.FrequencyResponseData``).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from . import _params


@dataclass
class HosidfResponse:
    """``N[i, j] = N_{n[i]}(omega[j])`` of ``element`` (float64).

    Examples
    --------
    >>> from higsym import HIGS
    >>> r = frequency_response(HIGS(), [1.0, 10.0], n=[1, 3])
    >>> r.N.shape, r.magnitude.shape
    ((2, 2), (2, 2))
    >>> r.to_table().columns[:3]
    ('omega', 'n', 'a_n')
    """

    element: Any
    n: np.ndarray
    omega: np.ndarray
    N: np.ndarray

    @property
    def magnitude(self) -> np.ndarray:
        return np.abs(self.N)

    @property
    def phase_deg(self) -> np.ndarray:
        return np.degrees(np.angle(self.N))

    def plot(self, axes=None):
        """Bode plot, one line per harmonic: magnitude in dB and phase in degrees against omega."""
        from .plots import _bode, _bode_axes

        fig = None
        if axes is None:
            fig, axes = _bode_axes(f"HOSIDF of {self.element!r}", int(self.n[0]) if self.n.size == 1 else "n")
        for i, k in enumerate(self.n):
            _bode(axes, self.omega, self.N[i], rf"$n = {int(k)}$")
        axes[0].legend(fontsize=7)
        return fig if fig is not None else axes[0].figure

    def to_table(self):
        """A :class:`~higsym.tables.HarmonicTable` of these values (write it as CSV, JSON or LaTeX)."""
        from .tables import table_from_hosidf

        columns = [self.N[:, j] for j in range(self.omega.size)]
        return table_from_hosidf(self.element, list(self.omega), self.n, columns)

    def to_frd(self, n: int = 1):
        """``N_n`` as a ``control.FrequencyResponseData`` (python-control's ``bode_plot``, products, ...)."""
        import control

        k = int(n)
        if k not in self.n:
            raise ValueError(f"n must be one of the computed harmonics {self.n.tolist()}; got {n!r}")
        name = f"N_{k} of {type(self.element).__name__}"
        return control.frd(self.N[list(self.n).index(k)], self.omega, name=name)


def frequency_response(element, omega: Any, n: Any = 1) -> HosidfResponse:
    """The HOSIDF response ``N_n(omega)`` of any element, as a :class:`HosidfResponse`.

    Examples
    --------
    >>> from higsym import HIGS
    >>> r = frequency_response(HIGS(), [1.0, 10.0], n=[1, 3])
    >>> r.N.shape, r.omega.tolist()
    ((2, 2), [1.0, 10.0])
    >>> r.to_table().columns[:4]
    ('omega', 'n', 'a_n', 'b_n')
    """
    from .element import Element, hosidf_grid

    if not isinstance(element, Element):
        raise TypeError(f"element must be a FractionalHIGS, GeneralizedHIGS or ParallelHIGS; "
                        f"got {type(element).__name__}")
    w = np.atleast_1d(_params.check_positive("omega", omega)).astype(float).ravel()
    ns = np.atleast_1d(_params.check_harmonic(n)).ravel()
    N = hosidf_grid(element, ns, w)
    return HosidfResponse(element=element, n=ns, omega=w, N=N)


__all__ = ["HosidfResponse", "frequency_response"]
