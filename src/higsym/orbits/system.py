"""The loop's linear parts as one typed object handed to the orbit code (:class:`LinearSystem`)."""

from __future__ import annotations

from dataclasses import dataclass
from types import MappingProxyType
from typing import Mapping

import numpy as np


def _frozen(matrix) -> np.ndarray:
    out = np.array(matrix, dtype=float)
    out.flags.writeable = False
    return out


@dataclass(frozen=True)
class LinearSystem:
    """The loop's linear parts with the element cut out: ``dx/dt = A x + B i``, ``z = Cz x + Dz i``.

    ``i`` holds the loop's inputs in the order of ``IN`` (``r``, ``d``, ``noise``, their slopes ``rdot``,
    ``noisedot``, and the element's output ``w``), ``z`` its signals in the order of ``OUT`` (``e``, ``v``,
    ``u``, ``y``, ``w``); ``nx`` is the state's size. :class:`~higsym.loop.Loop` builds it once
    (:attr:`~higsym.loop.Loop.linear_system`); the arrays are read-only. A loop with measured parts has no
    state-space form: its system is :meth:`unmodelled` (``nx = 0``, ``modelled`` false).

    Examples
    --------
    >>> import control as ct
    >>> from higsym import HIGS
    >>> from higsym.loop import Loop
    >>> ls = Loop(1 / (ct.tf("s") + 1), HIGS()).linear_system
    >>> ls.nx, ls.A.shape, ls.B.shape, ls.OUT["v"], ls.IN["w"]
    (1, (1, 1), (1, 6), 1, 5)
    """

    A: np.ndarray
    B: np.ndarray
    Cz: np.ndarray
    Dz: np.ndarray
    nx: int
    IN: Mapping[str, int]
    OUT: Mapping[str, int]
    modelled: bool = True

    def __reduce__(self):
        # a mappingproxy does not pickle: the loop (and its system) goes to worker processes, so the indices
        # travel as plain dicts and are frozen again on arrival
        return (_rebuild, (self.A, self.B, self.Cz, self.Dz, self.nx, dict(self.IN), dict(self.OUT), self.modelled))

    @classmethod
    def of(cls, A, B, Cz, Dz, IN: Mapping[str, int], OUT: Mapping[str, int]) -> "LinearSystem":
        """The system of these matrices (copied, read-only) and signal indices.

        Examples
        --------
        >>> LinearSystem.of(np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)), np.ones((1, 1)), {"w": 0},
        ...                 {"v": 0}).nx
        0
        """
        A = _frozen(A)
        return cls(A, _frozen(B), _frozen(Cz), _frozen(Dz), int(A.shape[0]), MappingProxyType(dict(IN)),
                   MappingProxyType(dict(OUT)))

    @classmethod
    def unmodelled(cls, IN: Mapping[str, int], OUT: Mapping[str, int]) -> "LinearSystem":
        """The stand-in of a loop with measured parts: no states, no matrices to act on.

        Examples
        --------
        >>> LinearSystem.unmodelled({"w": 0}, {"v": 0}).modelled
        False
        """
        ni, nz = len(IN), len(OUT)
        return cls(_frozen(np.zeros((0, 0))), _frozen(np.zeros((0, ni))), _frozen(np.zeros((nz, 0))),
                   _frozen(np.zeros((nz, ni))), 0, MappingProxyType(dict(IN)), MappingProxyType(dict(OUT)), False)


def _rebuild(A, B, Cz, Dz, nx, IN, OUT, modelled) -> LinearSystem:
    return LinearSystem(_frozen(A), _frozen(B), _frozen(Cz), _frozen(Dz), int(nx), MappingProxyType(IN),
                        MappingProxyType(OUT), bool(modelled))


__all__ = ["LinearSystem"]
