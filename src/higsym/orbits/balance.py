"""The harmonic balance as a function of the unknowns and the drive's frequency (:class:`Balance`), for
continuation and subharmonic orbits (base frequency ``omega/k``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .solver import COUPLING, LoopHarmonics, balance_jacobian, real_system

#: relative step in ``omega`` of the central differences ``dR/domega``
OMEGA_STEP = 1e-6


# --- the harmonic balance as a function of (V, omega) --------------------------------------------------------

class SubharmonicHarmonics(LoopHarmonics):
    """The loop's linear parts at the harmonics of the base frequency ``omega/k`` with the drive at harmonic ``k``
    (``k = 1``: :class:`~higsym.orbit.LoopHarmonics` itself)."""

    def __init__(self, loop, omega: float, k: int, samples: int, source: str, amplitude: float, symmetric: bool):
        super().__init__(loop, omega / k, samples, source, amplitude, symmetric)
        self.drive_harmonic = k
        if k == 1:
            return
        drive = self.R if source == "r" else self.D
        drive[1], drive[k] = 0.0, amplitude / 2j
        o = self.odd[self.odd > 0]
        den = 1 + self.pre[o] * self.P[o] * self.par[o]
        F = self.pre[o] * (self.R[o] - self.P[o] * self.D[o]) / den
        self.F = F if symmetric else np.concatenate([[0.0], F])


class Balance:
    """``R(x, omega)`` for one family of orbits (drive harmonic ``k``, half-wave symmetric or not), with its
    Jacobians; ``x`` holds the real and imaginary parts of the solved harmonics of the coupled block."""

    def __init__(self, loop, samples, source, amplitude, variant, symmetric, k=1):
        self.loop, self.samples, self.source, self.amplitude = loop, samples, source, amplitude
        self.variant, self.symmetric, self.k = variant, symmetric, k
        self._cache: dict = {}
        self.evaluations = 0

    def at(self, omega: float):
        key = float(omega)
        if key not in self._cache:
            if len(self._cache) > 6:
                self._cache.pop(next(iter(self._cache)))
            lh = SubharmonicHarmonics(self.loop, key, self.k, self.samples, self.source, self.amplitude,
                                       self.symmetric)
            pe = self.loop.element.periodic(key / self.k, self.samples, self.variant)
            self._cache[key] = (lh, pe)
        return self._cache[key]

    def block(self, omega: float, V: np.ndarray) -> int:
        """How many solved harmonics take Newton steps (as :func:`higsym.orbit.newton`: the coupled ones)."""
        lh, pe = self.at(omega)
        pe(V)
        coupled = np.flatnonzero(np.abs(lh.G) * pe.gain_bound(lh.odd) >= COUPLING)
        return max(int(coupled[-1]) + 1 if coupled.size else 1, min(8, lh.odd.size))

    def residual(self, V: np.ndarray, omega: float):
        """``(R over the solved harmonics, W)`` at the full harmonic vector ``V`` (``k = 0..samples/2``)."""
        lh, pe = self.at(omega)
        W = pe(V)
        self.evaluations += 1
        return lh.C * (V[lh.odd] - lh.F) + lh.G * W[lh.odd], W

    def jacobian(self, V: np.ndarray, omega: float, nb: int) -> np.ndarray:
        """The real form of ``dR/dV`` over the first ``nb`` solved harmonics (the map's last call must be at ``V``)."""
        lh, pe = self.at(omega)
        block = lh.odd[:nb]
        A, B = balance_jacobian(pe, lh, V, block)
        G = lh.G[:nb, None]
        return real_system(G * A, G * B, lh.C[:nb], not self.symmetric)

    def d_omega(self, V: np.ndarray, omega: float, nb: int) -> np.ndarray:
        """Central differences of ``R`` in ``omega`` at fixed ``V``, real form over the block."""
        d = OMEGA_STEP * omega
        Rp, _ = self.residual(V, omega + d)
        Rm, _ = self.residual(V, omega - d)
        dR = (Rp - Rm)[:nb] / (2 * d)
        self.residual(V, omega)  # leave the map at V, omega
        return np.concatenate([dR.real, dR.imag])

    def full(self, omega: float, Vb: np.ndarray) -> np.ndarray:
        lh, _ = self.at(omega)
        V = np.zeros(lh.k.size, dtype=complex)
        V[lh.odd[:Vb.size]] = Vb
        return V


@dataclass
class BranchPoint:
    """A converged point of a branch: scaled unknowns, its harmonics, tangent, corrector iterations."""

    omega: float
    V: np.ndarray
    W: np.ndarray
    residual: float
    iterations: int
    tangent: np.ndarray | None = None
    s: float = 0.0
    switches: int = 0


def multiplier_counts(mu: np.ndarray, margin: float) -> tuple[int, int, int]:
    """Real multipliers above ``1 + margin``, real ones below ``-1 - margin``, complex ones outside ``1 + margin``."""
    real = np.abs(mu.imag) <= 1e-12 * np.maximum(np.abs(mu), 1e-300)
    return (int(np.count_nonzero(real & (mu.real > 1 + margin))), int(np.count_nonzero(real & (mu.real < -1 - margin))),
            int(np.count_nonzero(~real & (np.abs(mu) > 1 + margin))))


def switch_count(bal: Balance, p: BranchPoint) -> int:
    _, pe = bal.at(p.omega)
    pe(p.V)
    return int(pe.last["switches"]) if pe.last is not None and "switches" in pe.last else 0


__all__ = ["OMEGA_STEP"]
