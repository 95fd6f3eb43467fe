"""Two arithmetic contexts with one interface, so each algorithm is written once.

In the manner of mpmath's contexts (the style of mpmath's contexts): :data:`FLOAT64` evaluates with
numpy ufuncs on float64 arrays, :data:`MP` with mpmath at the current working precision
on scalars. ``where`` selects without branching for numpy, with a plain ``if`` for mpmath; pi comes
from :func:`pi`, since mpmath's depends on the working precision.
"""

from __future__ import annotations

from types import SimpleNamespace

import mpmath
import numpy as np

FLOAT64 = SimpleNamespace(
    name="float64",
    sin=np.sin,
    cos=np.cos,
    atan2=np.arctan2,
    log=np.log,
    exp=np.exp,
    expm1=np.expm1,
    where=np.where,
)

MP = SimpleNamespace(
    name="mpmath",
    sin=lambda x: mpmath.sin(x),
    cos=lambda x: mpmath.cos(x),
    atan2=lambda y, x: mpmath.atan2(y, x),
    log=lambda x: mpmath.log(x),
    exp=lambda x: mpmath.exp(x),
    expm1=lambda x: mpmath.expm1(x),
    where=lambda c, a, b: a if c else b,
)


def pi(ctx: SimpleNamespace):
    """pi in ``ctx`` at its current precision."""
    return mpmath.mp.pi if ctx is MP else np.pi
