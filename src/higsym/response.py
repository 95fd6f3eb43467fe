"""The HOSIDF response of an element, a result object in python-control's style.

:func:`frequency_response` (also ``element.frequency_response(omega, n)`` on every element)
returns a :class:`HOSIDFResponse`: the element, the harmonics ``n``, the frequencies ``omega``
and ``N[i, j] = N_{n_i}(omega_j)`` in the convention of docs/conventions.md, with
:meth:`~HOSIDFResponse.plot` (Bode plot of each harmonic), :meth:`~HOSIDFResponse.to_table`
(a :class:`~higsym.tables.HarmonicTable`: CSV, JSON, LaTeX, DataFrame) and
:meth:`~HOSIDFResponse.to_frd` (a ``control.FrequencyResponseData``).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from . import _params
from ._plotting import axes_array, pyplot
from .tables import table_from_hosidf


def bode_lines(axes, w, N, label, **kw) -> None:
    """Draw ``N`` against ``w`` on Bode axes: magnitude in dB (a vanishing harmonic left out), phase in degrees.

    Examples
    --------
    >>> axes = bode_axes("N_1")
    >>> bode_lines(axes, [1.0, 10.0], np.array([1.0, 0.1j]), "x")
    >>> [len(a.lines) for a in axes]
    [1, 1]
    """
    mag = np.abs(N)
    with np.errstate(divide="ignore"):  # a harmonic that vanishes (the gain regime) is left out of the dB plot
        db = np.where(mag > 0, 20 * np.log10(np.where(mag > 0, mag, 1.0)), np.nan)
    axes[0].semilogx(w, db, label=label, **kw)
    axes[1].semilogx(w, np.degrees(np.angle(N)), label=label, **kw)


def bode_axes(title: str, n: Any = 1, ax=None) -> np.ndarray:
    """Magnitude and phase Axes for a Bode plot of ``N_n`` (new ones when ``ax`` is ``None``).

    Examples
    --------
    >>> bode_axes("N_1").shape
    (2,)
    """
    if ax is None:
        _, ax = pyplot().subplots(2, 1, sharex=True, figsize=(6.4, 5.4))
    axes = axes_array(ax, 2)
    axes[0].set_ylabel(rf"$|N_{{{n}}}|$ (dB)")
    axes[1].set_ylabel(rf"$\angle N_{{{n}}}$ (deg)")
    axes[1].set_xlabel(r"$\omega$ (rad/s)")
    axes[0].set_title(title, fontsize=10)
    for a in axes:
        a.grid(True, which="both", lw=0.3)
    return axes


@dataclass
class HOSIDFResponse:
    """``N[i, j] = N_{n[i]}(omega[j])`` of ``element`` (float64). ``HosidfResponse`` is an alias of this class.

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

    def plot(self, ax=None) -> np.ndarray:
        """Bode plot, one line per harmonic: magnitude in dB and phase in degrees against omega.

        ``ax``: two Axes (magnitude, phase) or ``None`` for a new figure; returns the Axes drawn.
        """
        axes = bode_axes(f"HOSIDF of {self.element!r}", int(self.n[0]) if self.n.size == 1 else "n", ax)
        for i, k in enumerate(self.n):
            bode_lines(axes, self.omega, self.N[i], rf"$n = {int(k)}$")
        axes[0].legend(fontsize=7)
        return axes

    def to_table(self):
        """A :class:`~higsym.tables.HarmonicTable` of these values (write it as CSV, JSON or LaTeX)."""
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


def frequency_response(element, omega: Any, n: Any = 1) -> HOSIDFResponse:
    """The HOSIDF response ``N_n(omega)`` of any element, as a :class:`HOSIDFResponse`.

    Examples
    --------
    >>> from higsym import HIGS
    >>> r = frequency_response(HIGS(), [1.0, 10.0], n=[1, 3])
    >>> r.N.shape, r.omega.tolist()
    ((2, 2), [1.0, 10.0])
    >>> r.to_table().columns[:4]
    ('omega', 'n', 'a_n', 'b_n')
    """
    if not callable(getattr(element, "hosidf_grid", None)):
        raise TypeError(f"element must satisfy higsym.Element (a hosidf_grid method); got {type(element).__name__}")
    w = np.atleast_1d(_params.check_positive("omega", omega)).astype(float).ravel()
    if w.size == 0:
        raise ValueError("omega must hold at least one frequency (it is empty)")
    ns = np.atleast_1d(_params.check_harmonic(n)).ravel()
    N = element.hosidf_grid(ns, w)
    return HOSIDFResponse(element=element, n=ns, omega=w, N=N)


#: the same class as :class:`HOSIDFResponse`
HosidfResponse = HOSIDFResponse

__all__ = ["HOSIDFResponse", "HosidfResponse", "bode_axes", "bode_lines", "frequency_response"]
