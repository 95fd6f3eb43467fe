"""A memoryless polynomial element ``w = c_1 v + c_2 v^2 + c_3 v^3`` with an exact periodic map: the forced
oscillators (Duffing, the quadratic oscillator) on which continuation and subharmonics are tested.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from .. import _params
from ..element import ElementBase, StaticRunner

# --- a memoryless polynomial element with an exact periodic map -----------------------------------------------

class PolynomialMap:
    """The periodic map of ``w = c1*v + c2*v**2 + c3*v**3``: ``W = FFT(p(v))``, ``dW = FFT(p'(v)*dv)`` (exact)."""

    linear = None

    def __init__(self, c, omega: float, samples: int, variant: str):
        self.c = c
        self.omega, self.M, self.variant = float(omega), int(samples), variant
        self.T = 2 * math.pi / self.omega
        self.k = np.arange(self.M // 2 + 1)
        self.last = None

    def __call__(self, V: np.ndarray) -> np.ndarray:
        v = np.fft.irfft(np.asarray(V, dtype=complex) * self.M, n=self.M)
        c1, c2, c3 = self.c
        w = v * (c1 + v * (c2 + v * c3))
        self.last = dict(v=v, w=w, mode=np.full(self.M, 1, dtype=np.int8), switches=0)
        return np.fft.rfft(w) / self.M

    def jacobian(self, ks: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``A[k, l] = P'[k - l]``, ``B[k, l] = P'[k + l]`` with ``P'`` the two-sided harmonics of ``p'(v)``."""
        c1, c2, c3 = self.c
        v = self.last["v"]
        P = np.fft.fft(c1 + v * (2 * c2 + 3 * c3 * v)) / self.M
        ks = np.asarray(ks)
        return P[(ks[:, None] - ks[None, :]) % self.M], P[(ks[:, None] + ks[None, :]) % self.M]

    def gain_bound(self, ks: np.ndarray) -> np.ndarray:
        c1, c2, c3 = self.c
        vmax = float(np.max(np.abs(self.last["v"]))) if self.last is not None else 1.0
        return np.full(np.size(ks), abs(c1) + 2 * abs(c2) * vmax + 3 * abs(c3) * vmax**2)

    def linearization(self, how: str, s: np.ndarray):
        return np.full(s.shape, self.c[0], dtype=complex) if how == "gain" and self.c[0] else None

    def state_at(self, index: int, V: np.ndarray, W: np.ndarray) -> dict:
        return {}


class PolynomialElement(ElementBase):
    """The memoryless element ``w = c1*v + c2*v**2 + c3*v**3``, with an exact periodic map and Jacobian.

    Not homogeneous: :meth:`hosidf` is at the input ``sin(omega*t)`` (``e_hat = 1``). In a loop
    with a lightly damped plant it makes the forced oscillators whose bifurcations are known:
    ``c3 > 0`` Duffing's hardening resonance (two folds), ``c2 != 0`` the quadratic oscillator's
    period doubling near twice the natural frequency (module docstring).

    Examples
    --------
    >>> el = PolynomialElement(c3=1.0)
    >>> complex(el.describing_function(1.0)), complex(el.hosidf(3, 1.0))     # sin**3 = (3 sin - sin 3t)/4
    ((0.75+0j), (-0.25+0j))
    >>> pm = el.periodic(1.0, 64)
    >>> V = np.zeros(33, dtype=complex); V[1] = -0.5j
    >>> bool(abs(pm(V)[3] - (-0.25) / 2j) < 1e-15)
    True
    """

    def __init__(self, c1: float = 0.0, c2: float = 0.0, c3: float = 0.0):
        self.c = tuple(_params.check_finite_scalar(name, value) for name, value in (("c1", c1), ("c2", c2),
                                                                                      ("c3", c3)))

    @property
    def parameters(self) -> dict:
        return dict(zip(("c1", "c2", "c3"), self.c))

    def __repr__(self) -> str:
        return "PolynomialElement(c1={}, c2={}, c3={})".format(*self.c)

    def hosidf(self, n: Any, omega: Any, dps: int | None = None):
        """``N_n`` for the input ``sin(omega*t)``: ``N_1 = c1 + 3*c3/4``, ``N_2 = -1j*c2/2``, ``N_3 = -c3/4``."""
        c1, c2, c3 = self.c
        n = np.asarray(n)
        out = np.select([n == 1, n == 2, n == 3], [c1 + 0.75 * c3 + 0j, -0.5j * c2 + 0j, -0.25 * c3 + 0j], 0j)
        return out + 0 * np.asarray(omega, dtype=float)

    def runner(self, h, steps, variant="paper", memory="compressed", impulse=0.0, state=None):
        c1, c2, c3 = self.c
        return StaticRunner(lambda v: v * (c1 + v * (c2 + v * c3)))

    def periodic(self, omega: float, samples: int, variant: str = "paper") -> PolynomialMap:
        """The exact periodic map (``W`` by one FFT, the Jacobian from the harmonics of ``p'(v)``)."""
        return PolynomialMap(self.c, omega, samples, variant)


__all__ = ["PolynomialElement"]
