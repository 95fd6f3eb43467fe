"""The mpmath conventions of higsym, written once (docs/conventions.md, "Numerics").

* :func:`guarded`: work at ``dps + GUARD`` digits, the guard every mpmath route carries;
* :func:`rounded`: a result (number or object array) rounded to the ``dps`` the caller asked for;
* :func:`broadcast`: a scalar function evaluated elementwise over numpy-broadcast arguments
  (object arrays; a 0-d result comes back as a scalar);
* :func:`phasor`: ``N = b + 1j*a`` from coefficient arrays, in float64 or at ``dps``;
* :func:`format_number`: the one text form of a number in tables, reports and the CLI: float64 as
  its shortest round-trip ``repr``, an mpmath value with all ``dps`` digits (``mpmath.nstr``).
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from contextlib import contextmanager
from numbers import Integral
from typing import Any

import mpmath
import numpy as np

#: guard digits carried above the requested ``dps`` by every mpmath evaluation
GUARD = 15


@contextmanager
def guarded(dps: int, guard: int = GUARD) -> Iterator[None]:
    """``mpmath.workdps(dps + guard)``: the working precision of a result wanted to ``dps`` digits."""
    with mpmath.workdps(dps + guard):
        yield


def rounded(value: Any, dps: int) -> Any:
    """``value`` (an mpmath number, or an object array of them) rounded to ``dps`` digits."""
    with mpmath.workdps(dps):
        if isinstance(value, np.ndarray):
            out = np.empty(value.shape, dtype=object)
            for idx in np.ndindex(value.shape):
                out[idx] = +value[idx]
            return out
        return +value


def broadcast(fn: Callable[..., Any], *args: Any) -> Any:
    """``fn(*elements)`` over the numpy broadcast of ``args`` (as object arrays), scalar for 0-d."""
    arrays = np.broadcast_arrays(*(np.asarray(a, dtype=object) for a in args))
    out = np.empty(arrays[0].shape, dtype=object)
    for idx in np.ndindex(out.shape):
        out[idx] = fn(*(a[idx] for a in arrays))
    return out[()] if out.ndim == 0 else out


def phasor(a: Any, b: Any, dps: int | None) -> Any:
    """``b + 1j*a`` (the HOSIDF convention ``N_n = (b_n + 1j*a_n)/e_hat``): complex, or ``mpc`` at ``dps``."""
    if dps is None:
        return b + 1j * a
    with mpmath.workdps(dps):
        return broadcast(lambda x, y: mpmath.mpc(y, x), a, b)


def format_number(x: Any, dps: int | None = None) -> str:
    """The text of one number: integers as integers; ``dps=None`` (float64) as ``repr(float(x))``,
    which round-trips; otherwise ``dps`` significant digits of the mpmath value (``mpmath.nstr``:
    positional notation for moderate exponents, an exponent otherwise), and ``"0"`` for zero.

    Complex values are written ``re+imj`` with each part formatted the same way.
    """
    if isinstance(x, (bool, np.bool_)):
        return str(bool(x))
    if isinstance(x, (Integral, np.integer)):
        return str(int(x))
    if isinstance(x, (complex, np.complexfloating, mpmath.mpc)):
        re, im = format_number(x.real, dps), format_number(x.imag, dps)
        return f"{re}{'' if im.startswith('-') else '+'}{im}j"
    if dps is None:
        return repr(float(x))
    if x == 0:
        return "0"
    with mpmath.workdps(dps):
        return mpmath.nstr(mpmath.mpf(x), dps)


__all__ = ["GUARD", "guarded", "rounded", "broadcast", "phasor", "format_number"]
