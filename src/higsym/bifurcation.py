"""Periodic orbits followed in frequency: continuation, folds, pitchforks, period doublings, subharmonics.

Issue 26 (docs/orbits.md). The harmonic balance of :mod:`higsym.orbit` (``R(V) = C*(V - F) +
G*W(V) = 0`` over the solved harmonics ``V`` of the element's input) is taken as a function of the
unknowns *and* the drive's frequency ``omega``:

* :func:`continue_orbit`: pseudo-arclength continuation of an orbit in ``omega``. In the scaled
  unknowns ``z = (x/|V_1|, omega/omega_0)`` (``x``: real and imaginary parts of the solved
  harmonics), the predictor steps ``ds`` along the branch's unit tangent ``t`` (the null vector
  of ``[dR/dx, dR/domega]``), the corrector is Newton on the system augmented by the arclength
  condition ``t . (z - z_pred) = 0``; the step grows after a corrector of at most 2 iterations,
  shrinks after 5 or more and is halved on a failure. ``dR/dx`` is the element's exact Jacobian
  (:mod:`higsym.periodic`), ``dR/domega`` central differences of the residual in ``omega`` (the
  loop's parts and the element's map at ``omega*(1 +- 1e-6)``). The switching structure is
  whatever the element's map simulates at each point (``switches`` per period), so the branch is
  followed across its changes; a change of the count is an event located by bisection.
* Along the branch (``stability=...``) the multipliers of each orbit's period map
  (:meth:`~higsym.orbit.PeriodicOrbit.stability`) are computed; a real multiplier through ``+1``
  where ``d omega/ds`` changes sign is a **fold**, through ``+1`` with ``omega`` going on a
  **symmetry-breaking pitchfork** on a half-wave symmetric branch (a branch point otherwise),
  through ``-1`` a **period doubling**, a complex pair through the unit circle a torus
  (Neimark-Sacker) bifurcation. Each is located by the secant method on the test function (the
  tangent's ``omega`` component for a fold, the crossing multiplier minus ``+-1`` otherwise) to
  ``locate_tol`` relative in ``omega`` (:class:`Branch`, :class:`BranchEvent`).
* :func:`subharmonic_orbit`: the harmonic balance on the base frequency ``omega/k`` with the drive
  at harmonic ``k`` (every harmonic of ``omega/k`` solved for; for odd ``k`` the half-wave
  symmetric ones of the base period first): a steady state of period ``k*T``
  (:class:`SubharmonicOrbit`, harmonics on its own base frequency, docs/conventions.md).
* :func:`steady_states`: every orbit found at one frequency, period-``T`` and subharmonic, with its
  period, stability verdict and how it was found.
* :func:`check_on_orbit`: an orbit against the loop's own sampled recurrence with the memory
  compressed (:class:`~higsym.orbit._CompressedPeriodMap`, the route of
  :meth:`~higsym.orbit.PeriodicOrbit.stability`) iterated for many periods from the orbit's state:
  the FFT of the last period against the orbit, Richardson-extrapolated in the step, and the
  deviation's ratio per period (the approach rate).

:class:`PolynomialElement` (``w = c_1 v + c_2 v^2 + c_3 v^3``, with an exact periodic map) makes the
forced oscillators where these bifurcations are known (Duffing's hardening resonance with its two
folds; the quadratic oscillator's period doubling near twice its natural frequency and the
subharmonic born there), on which the tests check this module.
"""

from __future__ import annotations

import csv
import io
import math
import time
import warnings
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from . import _params
from ._io import atomic_write
from ._plotting import new_axes
from .element import ElementBase, StaticRunner
from .linear import evaluate
from .orbit import (
    COUPLING,
    ODD_BELOW,
    SOURCES,
    OrbitError,
    PeriodicOrbit,
    _CompressedPeriodMap,
    _difference_steps,
    _even_defect,
    _jacobian,
    _linear_state_on_orbit,
    _LoopHarmonics,
    _not_odd_text,
    _odd_at,
    _period_map_multipliers,
    _real_system,
    periodic_orbit,
)
from .timedomain.memory import CompressedMemory
from .timedomain.stepper import Stepper

#: relative step in ``omega`` of the central differences ``dR/domega``
OMEGA_STEP = 1e-6
#: kinds of :class:`BranchEvent`
EVENT_KINDS = ("fold", "pitchfork", "branch point", "period doubling", "torus", "switching", "end")
#: why :func:`continue_orbit` stopped (:attr:`Branch.stop_reason`); all but the first stop short of ``omega_stop``
STOP_REASONS = ("reached omega_stop", "left the interval at the start", "max_points", "corrector failed")


class ContinuationWarning(RuntimeWarning):
    """:func:`continue_orbit` stopped short of ``omega_stop`` (:attr:`Branch.stop_reason` says why).

    Examples
    --------
    >>> issubclass(ContinuationWarning, RuntimeWarning)
    True
    """


# --- a memoryless polynomial element with an exact periodic map -----------------------------------------------

class _PolynomialMap:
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

    def periodic(self, omega: float, samples: int, variant: str = "paper") -> _PolynomialMap:
        """The exact periodic map (``W`` by one FFT, the Jacobian from the harmonics of ``p'(v)``)."""
        return _PolynomialMap(self.c, omega, samples, variant)


# --- the harmonic balance as a function of (V, omega) --------------------------------------------------------

class _SubharmonicHarmonics(_LoopHarmonics):
    """The loop's linear parts at the harmonics of the base frequency ``omega/k`` with the drive at harmonic ``k``
    (``k = 1``: :class:`~higsym.orbit._LoopHarmonics` itself)."""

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


class _Balance:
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
            lh = _SubharmonicHarmonics(self.loop, key, self.k, self.samples, self.source, self.amplitude,
                                       self.symmetric)
            pe = self.loop.element.periodic(key / self.k, self.samples, self.variant)
            self._cache[key] = (lh, pe)
        return self._cache[key]

    def block(self, omega: float, V: np.ndarray) -> int:
        """How many solved harmonics take Newton steps (as :func:`higsym.orbit._newton`: the coupled ones)."""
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
        A, B = _jacobian(pe, lh, V, block)
        G = lh.G[:nb, None]
        return _real_system(G * A, G * B, lh.C[:nb], not self.symmetric)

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
class _Point:
    """A converged point of a branch: scaled unknowns, its harmonics, tangent, corrector iterations."""

    omega: float
    V: np.ndarray
    W: np.ndarray
    residual: float
    iterations: int
    tangent: np.ndarray | None = None
    s: float = 0.0
    switches: int = 0


class _Continuation:
    """Predictor and corrector of :func:`continue_orbit` in the scaled unknowns ``(x/scale, omega/omega0)``."""

    def __init__(self, balance: _Balance, omega0: float, V0: np.ndarray, tol: float, max_iterations: int):
        self.b, self.omega0, self.tol, self.max_iterations = balance, omega0, tol, max_iterations
        lh, _ = balance.at(omega0)
        self.nb = balance.block(omega0, V0)
        self.sel = lh.odd[:self.nb]
        self.rest = lh.odd[self.nb:]
        first = np.flatnonzero(lh.odd == 1)
        drive = np.flatnonzero(lh.odd == balance.k)
        self.scale = max(float(np.max(np.abs(V0[lh.odd]))), float(np.abs(lh.F[drive[0]])) if drive.size else 0.0,
                         float(abs(V0[lh.odd[first[0]]])) if first.size else 0.0, 1e-300)

    def pack(self, V: np.ndarray, omega: float) -> np.ndarray:
        Vb = V[self.sel]
        return np.concatenate([Vb.real / self.scale, Vb.imag / self.scale, [omega / self.omega0]])

    def unpack(self, z: np.ndarray, V_rest: np.ndarray) -> tuple[np.ndarray, float]:
        omega = float(z[-1]) * self.omega0
        x = z[:-1] * self.scale
        V = self.b.full(omega, x[:self.nb] + 1j * x[self.nb:])
        if self.rest.size:
            V[self.rest] = V_rest
        if not self.b.symmetric:
            V[0] = V[0].real
        return V, omega

    def system(self, z, V_rest):
        """``(V, omega, R over all solved, W, real block residual / scale, [dR/dz] over the block)``."""
        V, omega = self.unpack(z, V_rest)
        R, W = self.b.residual(V, omega)
        Rb = R[:self.nb] / self.scale
        Jx = self.b.jacobian(V, omega, self.nb)
        Jw = self.b.d_omega(V, omega, self.nb) * (self.omega0 / self.scale)
        return V, omega, R, W, np.concatenate([Rb.real, Rb.imag]), np.column_stack([Jx, Jw])

    def tangent(self, J: np.ndarray, previous: np.ndarray) -> np.ndarray:
        t = np.linalg.solve(np.vstack([J, previous]), np.concatenate([np.zeros(J.shape[0]), [1.0]]))
        return t / np.linalg.norm(t)

    def correct(self, z_pred: np.ndarray, direction: np.ndarray, V_rest: np.ndarray, fixed_omega: bool = False,
                origin: np.ndarray | None = None):
        """Newton on ``R = 0`` with ``direction . (z - z_pred) = 0`` (``fixed_omega``: ``omega`` held instead).
        ``(point, J)`` or ``(None, None)``; with ``origin`` (the point the predictor stepped from), a corrected
        point farther from the prediction than the step is refused (it belongs to another piece of branch)."""
        z = z_pred.copy()
        row = np.zeros(z.size)
        row[-1] = 1.0
        constraint = row if fixed_omega else direction
        last = math.inf
        for it in range(self.max_iterations + 1):
            V, omega, R, W, Rb, J = self.system(z, V_rest)
            res = float(np.max(np.abs(R))) / self.scale
            if not np.isfinite(res):
                return None, None
            if res <= self.tol:
                if origin is not None and np.linalg.norm(z - z_pred) > np.linalg.norm(z_pred - origin):
                    return None, None  # the corrector left for another piece of the branch (or another branch)
                return _Point(omega, V, W, res, it), J
            if it >= 3 and res > 0.5 * last or res > 1e3 * last:
                return None, None
            last = res
            if self.rest.size:  # the harmonics the loop attenuates: substitution V_k = F_k - G_k*W_k
                V_rest = V[self.rest] - R[self.nb:]
            lhs = np.vstack([J, constraint])
            rhs = -np.concatenate([Rb, [constraint @ (z - z_pred)]])
            try:
                z = z + np.linalg.solve(lhs, rhs)
            except np.linalg.LinAlgError:
                return None, None
        return None, None


# --- the branch -------------------------------------------------------------------------------------------

@dataclass
class BranchEvent:
    """A bifurcation (or a change of the switching structure, or the branch's end) found along a branch.

    ``kind``: one of :data:`EVENT_KINDS`; ``omega``: where it was located (to ``tolerance``
    relative, the bracket's width); ``multiplier``: the crossing multiplier there (``nan`` for
    ``"switching"``/``"end"``); ``detail``: a sentence (switches per period either side, the
    bracket, the reason a branch ended).

    Examples
    --------
    >>> BranchEvent("fold", 1.5, 1.0 + 0j, 1e-4, "").kind
    'fold'
    """

    kind: str
    omega: float
    multiplier: complex
    tolerance: float
    detail: str


@dataclass
class Branch:
    """:func:`continue_orbit`: the points of a branch of periodic orbits in ``omega``.

    ``omega[i]``, ``orbits[i]`` (:class:`~higsym.orbit.PeriodicOrbit`), ``s[i]`` (scaled
    arclength), ``d_omega[i]`` (the tangent's ``omega`` component: its sign change is a fold),
    ``switches[i]`` (switches per period), ``multipliers[i]`` (every multiplier of the period map,
    largest first; empty without ``stability``), ``verdicts[i]``; ``events``: the
    :class:`BranchEvent` list, located; ``symmetric``: whether the branch is half-wave symmetric;
    ``stop_reason``: why the continuation stopped, one of :data:`STOP_REASONS` (``"reached
    omega_stop"``, or short of it: ``"left the interval at the start"`` for a branch that folded
    back past its start, ``"max_points"``, ``"corrector failed"`` at ``ds_min``), with
    ``stop_detail`` a sentence. The ``repr`` is a summary (points, ranges, verdict counts, events,
    the stop).

    Examples
    --------
    >>> b = Branch(symmetric=True)
    >>> b.to_rows(), b
    ([], Branch(symmetric=True, no points))
    """

    symmetric: bool
    omega: np.ndarray = field(default_factory=lambda: np.zeros(0))
    orbits: list = field(default_factory=list, repr=False)
    s: np.ndarray = field(default_factory=lambda: np.zeros(0), repr=False)
    d_omega: np.ndarray = field(default_factory=lambda: np.zeros(0), repr=False)
    switches: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=int))
    multipliers: list = field(default_factory=list, repr=False)
    verdicts: list = field(default_factory=list)
    events: list = field(default_factory=list)
    iterations: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=int), repr=False)
    seconds: float = 0.0
    stop_reason: str = ""
    stop_detail: str = ""

    def __repr__(self) -> str:
        if not len(self.omega):
            return f"Branch(symmetric={self.symmetric}, no points)"
        counts = {v: self.verdicts.count(v) for v in dict.fromkeys(self.verdicts)}
        big = self.largest()
        lines = [f"Branch(symmetric={self.symmetric}, {len(self.omega)} points, omega {float(self.omega[0]):.6g} to "
                 f"{float(self.omega[-1]):.6g} rad/s (range {float(np.min(self.omega)):.6g} to "
                 f"{float(np.max(self.omega)):.6g}),",
                 f"  switches per period {int(np.min(self.switches))} to {int(np.max(self.switches))}, verdicts "
                 + ", ".join(f"{k} {n}" for k, n in counts.items())
                 + (f", largest |mu| {np.nanmin(big):.4g} to {np.nanmax(big):.4g}" if np.any(np.isfinite(big)) else ""),
                 f"  {len(self.events)} events" + (": " if self.events else "")
                 + ", ".join(f"{e.kind} at {e.omega:.6g}" for e in self.events[:6])
                 + (f", ... {len(self.events) - 6} more" if len(self.events) > 6 else ""),
                 f"  stopped: {self.stop_reason or 'not recorded'}"
                 + (f" ({self.stop_detail})" if self.stop_detail else "") + f"; {self.seconds:.3g} s)"]
        return "\n".join(lines)

    def S(self, n: int = 1) -> np.ndarray:
        """``S_n`` (``n >= 1``; the mean ``S_0`` is :meth:`mean`) at every point (docs/conventions.md)."""
        return np.array([complex(o.hosidf("e", n)) for o in self.orbits])

    def mean(self) -> np.ndarray:
        """``S_0``, the mean of ``e`` over the amplitude, at every point."""
        return np.array([o.mean("e") for o in self.orbits])

    def largest(self) -> np.ndarray:
        """The largest multiplier magnitude at every point (NaN without stability)."""
        return np.array([float(np.max(np.abs(m))) if len(m) else math.nan for m in self.multipliers])

    def to_rows(self) -> list[dict]:
        """One dict per point (``omega``, ``|S_1|``, ``S_0``, switches, verdict, largest ``|mu|``), then the events."""
        rows = [dict(kind="point", omega=float(w), S1=float(abs(self.orbits[i].hosidf("e", 1))),
                     S0=float(self.orbits[i].mean("e")), switches=int(self.switches[i]), verdict=self.verdicts[i],
                     largest_multiplier=float(self.largest()[i]), d_omega_ds=float(self.d_omega[i]))
                for i, w in enumerate(self.omega)]
        rows += [dict(kind=e.kind, omega=e.omega, multiplier=str(complex(e.multiplier)), tolerance=e.tolerance,
                      detail=e.detail) for e in self.events]
        return rows

    def to_dataframe(self):
        """The points and events as a pandas DataFrame (:meth:`to_rows`)."""
        import pandas as pd

        return pd.DataFrame(self.to_rows())

    def write(self, path) -> None:
        """The points and events as CSV (``.csv``: every key of :meth:`to_rows` a column, empty where a row
        lacks it; the standard library's ``csv``) or JSON (``.json``), written atomically.

        Examples
        --------
        >>> import os, tempfile
        >>> path = os.path.join(tempfile.mkdtemp(), "branch.csv")
        >>> Branch(symmetric=True).write(path)
        >>> open(path).read()
        ''
        """
        import json

        path = str(path)
        if path.endswith(".json"):
            atomic_write(path, json.dumps(self.to_rows(), indent=1))
        elif path.endswith(".csv"):
            rows = self.to_rows()
            columns = list(dict.fromkeys(k for row in rows for k in row))
            text = io.StringIO()
            if rows:
                writer = csv.DictWriter(text, fieldnames=columns, lineterminator="\n")
                writer.writeheader()
                writer.writerows(rows)
            atomic_write(path, text.getvalue())
        else:
            raise ValueError(f"path must end in .csv or .json; got {path!r}")

    def plot(self, ax=None) -> np.ndarray:
        """``|S_1|`` and the mean ``S_0`` against ``omega`` (stable points filled), the largest ``|mu|`` below,
        the events marked (2 Axes)."""
        a0, a1 = axes = new_axes(ax, 2, figsize=(6.4, 5), sharex=True)
        S1 = np.abs(self.S(1)) if self.orbits else np.zeros(0)
        a0.plot(self.omega, S1, color="C0", lw=1, label=r"$|S_1|$")
        stable = np.array([v == "attracting" for v in self.verdicts], dtype=bool)
        if stable.size and any(len(m) for m in self.multipliers):  # only where the multipliers were computed
            a0.plot(self.omega[stable], S1[stable], "o", color="C0", ms=3, label="attracting")
            a0.plot(self.omega[~stable], S1[~stable], "o", mfc="none", color="C3", ms=3, label="not attracting")
        if not self.symmetric:
            a0.plot(self.omega, np.abs(self.mean()), color="C2", lw=1, label=r"$|S_0|$")
        a1.plot(self.omega, self.largest(), color="C1", marker=".", lw=1)
        a1.axhline(1.0, color="0.6", lw=0.8, ls="--")
        for j, e in enumerate(self.events):
            for a in axes:
                a.axvline(e.omega, color=f"C{4 + j % 5}", lw=0.8, ls=":", label=e.kind if a is a0 else None)
        a0.set_ylabel(r"$|S_n|$")
        a1.set_ylabel(r"largest $|\mu|$")
        a1.set_xlabel(r"$\omega$ (rad/s)")
        a0.legend(fontsize=7)
        return axes


def _orbit_at(balance: _Balance, point: _Point, tol: float) -> PeriodicOrbit:
    """The :class:`~higsym.orbit.PeriodicOrbit` of a converged point (the solver started on it returns at once)."""
    b = balance
    start = PeriodicOrbit(loop=b.loop, omega=point.omega, source=b.source, amplitude=b.amplitude, variant=b.variant,
                          samples=b.samples, harmonics={"v": point.V}, t=np.zeros(0), signals={},
                          mode=np.zeros(0), half_wave_symmetric=b.symmetric)
    orbit = periodic_orbit(b.loop, point.omega, source=b.source, amplitude=b.amplitude, samples=b.samples,
                           variant=b.variant, starts=(start,), tol=max(tol, point.residual) * 1.0001,
                           all_starts=False, fallback=False, symmetry="auto")
    return orbit


def _real_nearest(mu: np.ndarray, target: float) -> float:
    real = mu[np.abs(mu.imag) <= 1e-12 * np.maximum(np.abs(mu), 1e-300)].real
    return float(real[np.argmin(np.abs(real - target))]) if real.size else math.nan


def _counts(mu: np.ndarray, margin: float) -> tuple[int, int, int]:
    """Real multipliers above ``1 + margin``, real ones below ``-1 - margin``, complex ones outside ``1 + margin``."""
    real = np.abs(mu.imag) <= 1e-12 * np.maximum(np.abs(mu), 1e-300)
    return (int(np.count_nonzero(real & (mu.real > 1 + margin))), int(np.count_nonzero(real & (mu.real < -1 - margin))),
            int(np.count_nonzero(~real & (np.abs(mu) > 1 + margin))))


def continue_orbit(orbit: PeriodicOrbit, omega_stop: float, ds: float = 0.01, ds_min: float = 1e-5,
                   ds_max: float = 0.05, max_points: int = 200, stability: Any = False, tol: float = 1e-11,
                   locate_tol: float = 1e-5, max_iterations: int = 8) -> Branch:
    """Follow ``orbit``'s branch in ``omega`` towards ``omega_stop`` by pseudo-arclength continuation.

    Parameters
    ----------
    orbit : PeriodicOrbit
        The start (:func:`~higsym.orbit.periodic_orbit`); its loop, source, amplitude, samples,
        variant and symmetry class (half-wave symmetric or not) are those of the branch.
    omega_stop : float
        ``> 0``, ``!= orbit.omega``; the continuation starts towards it and stops when ``omega``
        leaves the interval between ``orbit.omega`` and ``omega_stop`` (a branch that folds back
        is followed until it does).
    ds, ds_min, ds_max : float
        First, smallest and largest step in the scaled arclength (``0 < ds_min <= ds <= ds_max``);
        the branch ends (an ``"end"`` event) when the corrector fails at ``ds_min``.
    max_points : int
        At most this many points (``>= 2``).
    stability : bool or dict
        ``False``: no multipliers (folds and switching changes are still found); ``True`` or a
        dict of :meth:`~higsym.orbit.PeriodicOrbit.stability` options: the multipliers at every
        point and at every step of locating an event.
    tol : float
        Corrector tolerance, ``max|R_k| <= tol*scale`` (``scale``: the largest solved ``|V_k|``).
    locate_tol : float
        Events are located to this relative width in ``omega`` (at most 12 secant or bisection
        steps each).

    Returns
    -------
    Branch
        With ``stop_reason`` (:data:`STOP_REASONS`); a continuation that stops short of ``omega_stop``
        (points exhausted, the branch folded back past its start, the corrector failed) warns
        (:class:`ContinuationWarning`) with the reason and the last ``omega``.

    Raises
    ------
    ValueError
        For ``omega_stop`` not positive or equal to ``orbit.omega``, or bad step sizes.

    Examples
    --------
    >>> import control as ct
    >>> from higsym.loop import Loop
    >>> s = ct.tf("s")
    >>> duffing = Loop(1 / (s**2 + 0.1 * s + 1), PolynomialElement(c3=1.0), parallel=1.0)   # y'' + .1y' + 2y + y^3 = d
    >>> o = duffing.periodic_orbit(1.2, source="d", samples=64, starts=("df",), all_starts=False)
    >>> b = continue_orbit(o, 4.0, ds=0.05, ds_max=0.3)
    >>> [(e.kind, round(e.omega, 4)) for e in b.events], b.stop_reason
    ([('fold', 3.1279), ('fold', 1.9247)], 'reached omega_stop')
    """
    if not isinstance(orbit, PeriodicOrbit):
        raise TypeError(f"orbit must be a PeriodicOrbit (higsym.orbit.periodic_orbit); got {type(orbit).__name__}")
    w_stop = _params.check_positive_scalar("omega_stop", omega_stop)
    if w_stop == orbit.omega:
        raise ValueError(f"omega_stop must differ from the orbit's omega = {orbit.omega}; got {omega_stop!r}")
    for name, value in (("ds", ds), ("ds_min", ds_min), ("ds_max", ds_max), ("tol", tol), ("locate_tol", locate_tol)):
        _params.check_positive_scalar(name, value)
    if not ds_min <= ds <= ds_max:
        raise ValueError(f"the steps must satisfy 0 < ds_min <= ds <= ds_max; got ds_min={ds_min}, ds={ds}, "
                         f"ds_max={ds_max}")
    max_points = _params.check_integer("max_points", max_points, 2)
    max_iterations = _params.check_integer("max_iterations", max_iterations, 1)
    if not isinstance(stability, (bool, dict)):
        raise TypeError(f"stability must be True, False or a dict of PeriodicOrbit.stability options; got "
                        f"{stability!r}")
    t_start = time.perf_counter()
    sym = orbit.half_wave_symmetric
    bal = _Balance(orbit.loop, orbit.samples, orbit.source, orbit.amplitude, orbit.variant, sym)
    lh, _ = bal.at(orbit.omega)
    V0 = np.zeros(lh.k.size, dtype=complex)
    V0[lh.odd] = orbit.harmonics["v"][lh.odd]
    cont = _Continuation(bal, orbit.omega, V0, tol, max_iterations)
    lo, hi = sorted((orbit.omega, w_stop))
    direction = np.zeros(2 * cont.nb + 1)
    direction[-1] = 1.0 if w_stop > orbit.omega else -1.0
    first, J = cont.correct(cont.pack(V0, orbit.omega), direction, V0[cont.rest], fixed_omega=True)
    if first is None:
        raise OrbitError(f"the start orbit at omega = {orbit.omega} does not satisfy the harmonic balance to "
                         f"tol = {tol} (its residual: {orbit.residual:.3g}); solve it with a smaller tol")
    first.tangent = cont.tangent(J, direction)
    first.switches = _switches(bal, first)
    points = [first]
    options = None if stability is False else ({} if stability is True else dict(stability))

    def describe(p: _Point):
        o = _orbit_at(bal, p, tol)
        if options is None:
            return o, np.zeros(0, dtype=complex), "unverified", 0.0
        st = o.stability(**options)
        return o, st.multipliers, st.verdict, st.margin

    infos = [describe(first)]
    step = ds
    ended = None
    reason = "max_points"
    while len(points) < max_points:
        p = points[-1]
        z = cont.pack(p.V, p.omega)
        new, J = cont.correct(z + step * p.tangent, p.tangent, p.V[cont.rest], origin=z)
        if new is None:
            if step / 2 < ds_min:
                ended = (f"the corrector failed at the smallest step ds_min = {ds_min} after omega = {p.omega:.8g} "
                         f"({p.switches} switches per period): the branch cannot be followed further with "
                         f"{bal.samples} samples per period")
                reason = "corrector failed"
                break
            step /= 2
            continue
        new.tangent = cont.tangent(J, p.tangent)
        new.s = p.s + step
        new.switches = _switches(bal, new)
        if not lo - 1e-12 * hi <= new.omega <= hi * (1 + 1e-12):
            # beyond omega_stop's side: done; beyond the start's: the branch folded back out of the interval
            reason = "reached omega_stop" if (new.omega - orbit.omega) * (w_stop - orbit.omega) > 0 else \
                "left the interval at the start"
            break
        points.append(new)
        infos.append(describe(new))
        step = min(step * 1.5, ds_max) if new.iterations <= 2 else max(step * 0.7, ds_min) if new.iterations >= 5 \
            else step
    branch = Branch(symmetric=sym, omega=np.array([p.omega for p in points]), orbits=[i[0] for i in infos],
                    s=np.array([p.s for p in points]), d_omega=np.array([p.tangent[-1] for p in points]),
                    switches=np.array([p.switches for p in points]), multipliers=[i[1] for i in infos],
                    verdicts=[i[2] for i in infos], iterations=np.array([p.iterations for p in points]))
    for i in range(len(points) - 1):
        branch.events += _events_between(cont, bal, points[i], points[i + 1], infos[i], infos[i + 1], describe,
                                         locate_tol, sym)
    if ended:
        branch.events.append(BranchEvent("end", points[-1].omega, complex(math.nan), 0.0, ended))
    branch.stop_reason = reason
    branch.stop_detail = {
        "reached omega_stop": f"the next point lies beyond omega_stop = {w_stop:.6g}",
        "left the interval at the start": f"the branch folded back past its start, omega = {orbit.omega:.6g}",
        "max_points": f"max_points = {max_points} points used up",
        "corrector failed": ended or ""}[reason]
    branch.seconds = time.perf_counter() - t_start
    if reason != "reached omega_stop":
        warnings.warn(f"continue_orbit stopped at omega = {points[-1].omega:.6g} rad/s, short of omega_stop = "
                      f"{w_stop:.6g}: {reason} ({branch.stop_detail})", ContinuationWarning, stacklevel=2)
    return branch


def _switches(bal: _Balance, p: _Point) -> int:
    _, pe = bal.at(p.omega)
    pe(p.V)
    return int(pe.last["switches"]) if pe.last is not None and "switches" in pe.last else 0


def _between(cont: _Continuation, a: _Point, s: float):
    """The branch's point at arclength ``s`` between ``a`` and the next point (from ``a`` along its tangent)."""
    z0 = cont.pack(a.V, a.omega)
    p, J = cont.correct(z0 + (s - a.s) * a.tangent, a.tangent, a.V[cont.rest], origin=z0)
    if p is None:
        return None
    p.tangent = cont.tangent(J, a.tangent)
    p.s = s
    return p


def _events_between(cont, bal, a: _Point, b: _Point, ia, ib, describe, locate_tol, sym) -> list:
    events = []
    fold = a.tangent[-1] * b.tangent[-1] < 0
    if fold:  # secant on d omega/ds
        lo, hi, flo, fhi = a, b, a.tangent[-1], b.tangent[-1]
        best = lo if abs(flo) < abs(fhi) else hi
        for _ in range(12):
            s = lo.s - flo * (hi.s - lo.s) / (fhi - flo)
            s = min(max(s, lo.s + 0.02 * (hi.s - lo.s)), hi.s - 0.02 * (hi.s - lo.s))
            p = _between(cont, lo, s)
            if p is None:
                break
            best = p
            if p.tangent[-1] * flo > 0:
                lo, flo = p, p.tangent[-1]
            else:
                hi, fhi = p, p.tangent[-1]
            if abs(hi.omega - lo.omega) <= locate_tol * best.omega and abs(best.tangent[-1]) < 1e-3:
                break
        info = describe(best)
        mu = _real_nearest(info[1], 1.0) if info[1].size else math.nan
        width = abs(hi.omega - lo.omega) / best.omega
        events.append(BranchEvent("fold", best.omega, complex(mu), width,
                                  f"d omega/ds changes sign ({a.tangent[-1]:+.3g} at {a.omega:.8g}, "
                                  f"{b.tangent[-1]:+.3g} at {b.omega:.8g}); {best.switches} switches per period"))
    if a.switches != b.switches:  # bisection on the switch count
        lo, hi = a, b
        for _ in range(30):
            if abs(hi.omega - lo.omega) <= locate_tol * lo.omega:
                break
            p = _between(cont, lo, 0.5 * (lo.s + hi.s))
            if p is None:
                break
            if p.switches == a.switches:
                lo = p
            else:
                hi = p
        events.append(BranchEvent("switching", 0.5 * (lo.omega + hi.omega), complex(math.nan),
                                  abs(hi.omega - lo.omega) / lo.omega,
                                  f"{a.switches} -> {b.switches} switches per period between omega = {lo.omega:.8g} "
                                  f"and {hi.omega:.8g}"))
    if not ia[1].size or not ib[1].size:
        return events
    margin = max(ia[3], ib[3])
    ca, cb = _counts(ia[1], margin), _counts(ib[1], margin)
    for index, target, kind in ((0, 1.0, "pitchfork" if sym else "branch point"), (1, -1.0, "period doubling"),
                                (2, None, "torus")):
        if ca[index] == cb[index] or (index == 0 and fold):
            continue

        def test(info):
            if target is None:
                mu = info[1][np.abs(info[1].imag) > 1e-12 * np.abs(info[1])]
                m = mu[np.argmin(np.abs(np.abs(mu) - 1))] if mu.size else complex(math.nan)
                return float(abs(m) - 1), complex(m)
            mu = info[1]  # the two multipliers nearest the target: a complex pair gives |mu - target|**2 > 0
            near = mu[np.argsort(np.abs(mu - target))[:2]]
            m = _real_nearest(near, target)
            return float(np.real(np.prod(near - target)) * (1 if target > 0 else 1)), complex(m)

        lo, hi, flo, fhi = a, b, test(ia)[0], test(ib)[0]
        best, best_mu = (lo, test(ia)[1]) if abs(flo) < abs(fhi) else (hi, test(ib)[1])
        for _ in range(12):
            if not (np.isfinite(flo) and np.isfinite(fhi)) or flo * fhi > 0:
                break
            s = lo.s - flo * (hi.s - lo.s) / (fhi - flo)
            s = min(max(s, lo.s + 0.02 * (hi.s - lo.s)), hi.s - 0.02 * (hi.s - lo.s))
            p = _between(cont, lo, s)
            if p is None:
                break
            f, m = test(describe(p))
            best, best_mu = p, m
            if f * flo > 0:
                lo, flo = p, f
            else:
                hi, fhi = p, f
            if abs(hi.omega - lo.omega) <= locate_tol * p.omega:
                break
        events.append(BranchEvent(kind, best.omega, best_mu, abs(hi.omega - lo.omega) / best.omega,
                                  f"a multiplier crosses {'the unit circle' if target is None else f'{target:+.0f}'} "
                                  f"between omega = {a.omega:.8g} and {b.omega:.8g}; {best.switches} switches per "
                                  "period"))
    return events


# --- subharmonic orbits ------------------------------------------------------------------------------------

#: an orbit solved on the base frequency omega/k whose harmonics off the multiples of k are below this (relative to
#: its largest) is the period-T orbit, not a subharmonic
SUBHARMONIC_BELOW = 1e-6
#: periods of the drive the "simulation" start of :func:`subharmonic_orbit` runs from rest
SUBHARMONIC_SETTLE = 200


@dataclass
class SubharmonicOrbit:
    """A periodic steady state of period ``k*T`` (``T = 2*pi/omega``), solved on its base frequency ``omega/k``.

    ``harmonics[name][n]``: two-sided Fourier coefficients of ``e, y, u, v, w`` on the base frequency
    (``x(t) = sum_n X_n exp(j*n*omega*t/k)``); the drive is harmonic ``k``. :meth:`hosidf` gives
    ``S_n^(k) = (b_n + 1j*a_n)/amplitude`` on the base frequency (docs/conventions.md, "subharmonic
    steady states"). ``genuine``: whether it is a subharmonic (harmonics off the multiples of ``k``
    above :data:`SUBHARMONIC_BELOW` of the largest) rather than the period-``T`` orbit seen on the
    longer period. ``start``: how it was found; ``notes``: what was asked and answered.

    Examples
    --------
    >>> import control as ct
    >>> from higsym.loop import Loop
    >>> s = ct.tf("s")
    >>> loop = Loop(1 / (s**2 + 0.1 * s + 1), PolynomialElement(c3=1.0), parallel=1.0)
    >>> o = subharmonic_orbit(loop, 1.0, 3, source="d", samples=96, start="simulation")
    >>> o.genuine, o.period_multiple, bool(abs(o.hosidf("e", 3)) > 0)   # far from 3x resonance: the period-T orbit
    (False, 3, True)
    """

    loop: Any = field(repr=False)
    omega: float
    period_multiple: int
    source: str
    amplitude: float
    variant: str
    samples: int
    harmonics: dict = field(repr=False)
    t: np.ndarray = field(repr=False)
    signals: dict = field(repr=False)
    residual: float = 0.0
    iterations: int = 0
    start: str = ""
    genuine: bool = True
    half_wave_symmetric: bool = False
    switches_per_period: int = 0
    notes: list = field(default_factory=list, repr=False)
    periodic_map: Any = field(default=None, repr=False)

    @property
    def base(self) -> float:
        """The orbit's own base frequency ``omega/k``."""
        return self.omega / self.period_multiple

    def hosidf(self, signal: str = "e", n: Any = 1, frequency: str = "base") -> np.ndarray:
        """``(b_n + 1j*a_n)/amplitude`` of ``signal`` on the base frequency ``omega/k`` (harmonic ``k`` is the
        drive's). ``frequency="drive"``, harmonics at the drive's frequency, is answered on the base frequency
        too, with a note in :attr:`notes` (the steady state has no period ``T``: docs/conventions.md)."""
        _params.check_choice("signal", signal, self.harmonics)
        _params.check_choice("frequency", frequency, ("base", "drive"))
        ns = np.asarray(n)
        if np.any(ns < 1) or np.any(ns > self.samples // 4):
            raise ValueError(f"n must be in [1, samples/4 = {self.samples // 4}]; got {n!r}")
        if frequency == "drive":
            note = (f"harmonics at the drive's frequency asked of a steady state of period {self.period_multiple}T: "
                    f"answered on its base frequency omega/{self.period_multiple} = {self.base:.6g} rad/s (harmonic "
                    f"{self.period_multiple} is the drive's)")
            if note not in self.notes:
                self.notes.append(note)
        return 2j * self.harmonics[signal][ns] / self.amplitude

    def mean(self, signal: str = "e") -> float:
        """The mean of ``signal`` over ``amplitude`` (``S_0``)."""
        return float(self.harmonics[signal][0].real / self.amplitude)

    def _linear_state(self, t0: float) -> np.ndarray:
        return _linear_state_on_orbit(self.loop, self.harmonics, self.base, self.period_multiple, self.source,
                                      self.amplitude, True, t0)

    def stability(self, steps_per_period: int = 2000, delta: float = 1e-6):
        """The multipliers of the loop's map over ``k*T`` (``steps_per_period`` steps per ``T``), by central
        differences of :meth:`~higsym.loop.Loop.simulate` from the orbit's state: ``(multipliers, verdict)``.
        Elements with fractional memory are refused (their state cannot be given to a simulation)."""
        loop = self.loop
        if loop.has_memory():
            raise ValueError("the stability of a subharmonic orbit needs an element without fractional memory "
                             "(alpha = 1 or a memoryless element); this loop's element has memory")
        steps = _params.check_integer("steps_per_period", steps_per_period, 16) * self.period_multiple
        pe = self.periodic_map
        pe(self.harmonics["v"])
        st0 = pe.state_at(0, self.harmonics["v"], self.harmonics["w"])
        keys = list(st0)
        z0 = np.concatenate([self._linear_state(0.0), [st0[k] for k in keys]])
        t = np.arange(steps + 1) * (2 * math.pi / self.base / steps)
        drive = {self.source: self.amplitude * np.sin(self.omega * t)}

        def period_map(z):
            state = {k: float(z[loop.nx + i]) for i, k in enumerate(keys)}
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", RuntimeWarning)
                res = loop.simulate(t, variant=self.variant, x0=z[:loop.nx], element_state=state, **drive)
            xf, sf = res.final_state
            return np.concatenate([xf, [sf[k] for k in keys]])

        # each state's step relative to its own swing on the orbit (as PeriodicOrbit.floquet_multipliers)
        size = _difference_steps(z0, loop.nx, self._linear_state, 2 * math.pi / self.base, self.signals["w"], delta)
        mu = _period_map_multipliers(period_map, z0, size)
        largest = float(np.max(np.abs(mu)))
        margin = 100 * delta
        verdict = "attracting" if largest < 1 - margin else "unstable" if largest > 1 + margin else "marginal"
        return mu, verdict


def _simulated_subharmonic_start(loop, omega, k, samples, source, amplitude, variant, periods):
    """Harmonics on ``omega/k`` of ``v`` over the last ``k`` periods of the loop simulated from rest."""
    T = 2 * math.pi / omega
    M = int(min(max(samples // (2 * k), math.ceil(T * loop.fastest_rate() / 0.4)), 1 << 15))
    periods = k * max(1, int(periods) // k)
    t = np.arange(periods * M + 1) * (T / M)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        res = loop.simulate(t, variant=variant, **{source: amplitude * np.sin(omega * t)})
    V = np.fft.rfft(res.v[-k * M - 1:-1]) / (k * M)
    out = np.zeros(samples // 2 + 1, dtype=complex)
    n = min(out.size - 1, V.size)
    out[:n] = V[:n]
    return out


def subharmonic_orbit(loop, omega: float, k: int, source: str = "r", amplitude: float = 1.0,
                      samples: int | None = None, variant: str = "paper", start: Any = "simulation",
                      tol: float = 1e-11, max_iterations: int = 30, symmetry: str = "auto") -> SubharmonicOrbit:
    """The steady state of period ``k*T`` for ``amplitude*sin(omega*t)`` in ``source``: harmonic balance on the
    base frequency ``omega/k`` with the drive at harmonic ``k`` (every harmonic of ``omega/k`` solved for).

    Parameters
    ----------
    loop : Loop
    omega : float
        The drive's frequency (rad/s, ``> 0``).
    k : int
        The period multiple, ``>= 2``.
    samples : int, optional
        Samples per base period ``k*T`` (a multiple of 4, at least 64; default ``1024*k``).
    start : {"simulation"} or array or SubharmonicOrbit
        ``"simulation"``: the last ``k`` periods of the loop simulated from rest for
        :data:`SUBHARMONIC_SETTLE` periods; an array: the harmonics of ``v`` on the base frequency
        (``k = 0..samples/2``); a :class:`SubharmonicOrbit` (same ``k`` and ``samples``), e.g. at a
        nearby frequency.
    symmetry : {"auto", "half-wave", "none"}
        ``"half-wave"`` (odd ``k`` only): the half-wave symmetric orbits of the base period (odd base
        harmonics); ``"none"``: every harmonic; ``"auto"``: half-wave first for odd ``k``, then every
        harmonic.

    Raises
    ------
    OrbitError
        When Newton does not converge from the start.
    ValueError
        For bad ``omega``, ``k``, ``samples``, ``source``, ``variant``, ``symmetry`` or ``start``.

    Examples
    --------
    >>> import control as ct
    >>> from higsym.loop import Loop
    >>> s = ct.tf("s")
    >>> loop = Loop(1 / (s**2 + 0.02 * s + 1), PolynomialElement(c2=1.0, c3=1.0), parallel=1.0)
    >>> o = subharmonic_orbit(loop, 2.83, 2, source="d", amplitude=0.5, samples=128)
    >>> o.genuine, o.residual < 1e-11, round(float(abs(o.hosidf("y", 1))), 4)  # the period-2T orbit
    (True, True, 0.793)
    """
    w = _params.check_positive_scalar("omega", omega)
    k = _params.check_integer("k", k, 2)
    a = _params.check_positive_scalar("amplitude", amplitude)
    _params.check_choice("source", source, SOURCES)
    _params.check_variant(variant)
    _params.check_choice("symmetry", symmetry, ("auto", "half-wave", "none"))
    samples = _params.check_integer("samples", 1024 * k if samples is None else samples, 64, multiple_of=4)
    if k >= samples // 4:
        raise ValueError(f"k must be below samples/4 = {samples // 4}; got {k}")
    if symmetry == "half-wave" and k % 2 == 0:
        raise ValueError(f"symmetry='half-wave' needs an odd k (the drive at an odd harmonic of omega/k); got k = {k}")
    if isinstance(start, SubharmonicOrbit):
        if start.period_multiple != k or start.samples != samples:
            raise ValueError(f"a SubharmonicOrbit start must have k = {k} and samples = {samples}")
        V0, how = start.harmonics["v"] * (a / start.amplitude), f"subharmonic orbit at omega = {start.omega:.6g}"
    elif isinstance(start, str):
        _params.check_choice("start", start, ("simulation",))
        V0 = _simulated_subharmonic_start(loop, w, k, samples, source, a, variant, SUBHARMONIC_SETTLE)
        how = f"simulation ({SUBHARMONIC_SETTLE} periods from rest)"
    else:
        V0 = np.asarray(start, dtype=complex)
        if V0.shape != (samples // 2 + 1,):
            raise ValueError(f"start as an array must hold the harmonics k = 0..samples/2 ({samples // 2 + 1}); got "
                             f"shape {V0.shape}")
        how = "given harmonics"
    tried = []
    classes = ([True] if symmetry == "half-wave" else [True, False] if symmetry == "auto" and k % 2 else [False])
    checked = None  # the half-wave class needs an odd element (as periodic_orbit): said by the map, or checked
    if True in classes:
        lh, pe = _Balance(loop, samples, source, a, variant, True, k).at(w)
        probe = np.zeros(lh.k.size, dtype=complex)
        probe[lh.odd] = V0[lh.odd]
        odd, checked = _odd_at(pe, probe)
        if not odd and symmetry == "half-wave":
            raise ValueError(_not_odd_text(loop, w, checked))
        if not odd:
            classes = [False]
    for sym in classes:
        bal = _Balance(loop, samples, source, a, variant, sym, k)
        lh, pe = bal.at(w)
        V = np.zeros(lh.k.size, dtype=complex)
        V[lh.odd] = V0[lh.odd]
        if not sym:
            V[0] = V[0].real
        cont = _Continuation(bal, w, V, tol, max_iterations)
        point, _ = cont.correct(cont.pack(V, w), np.zeros(2 * cont.nb + 1), V[cont.rest], fixed_omega=True)
        if point is not None and sym and checked is not None and _even_defect(point.W) > ODD_BELOW:
            if symmetry == "half-wave":
                raise ValueError(_not_odd_text(loop, w, _even_defect(point.W)))
            point = None  # the output has a mean or even harmonics there: the element is not odd, this is no orbit
        if point is None:
            tried.append("half-wave symmetric" if sym else "every harmonic")
            continue
        pe(point.V)
        X = lh.signals(point.V, point.W)
        off = np.array([n % k != 0 for n in lh.k])
        off[-1] = False
        size = float(np.max(np.abs(point.V)))
        genuine = bool(np.max(np.abs(point.V[off])) > SUBHARMONIC_BELOW * size)
        signals = {name: np.fft.irfft(X[name] * samples, n=samples) for name in X}
        orbit = SubharmonicOrbit(loop=loop, omega=w, period_multiple=k, source=source, amplitude=a, variant=variant,
                                 samples=samples, harmonics=X, t=np.arange(samples) * (2 * math.pi * k / w / samples),
                                 signals=signals, residual=point.residual, iterations=point.iterations, start=how,
                                 genuine=genuine, half_wave_symmetric=sym,
                                 switches_per_period=int((pe.last or {}).get("switches", 0)), periodic_map=pe)
        if not genuine:
            orbit.notes.append(f"the harmonics off the multiples of k = {k} are below {SUBHARMONIC_BELOW} of the "
                               f"largest: this is the period-T orbit, not a subharmonic")
        return orbit
    raise OrbitError(f"no orbit of period {k}T found at omega = {w} from the start '{how}' (Newton on the harmonic "
                     f"balance on omega/{k} did not reach {tol}; tried: {', '.join(tried)})")


@dataclass
class SteadyState:
    """One entry of :func:`steady_states`: an orbit, its period (in drive periods), stability verdict and how it
    was found.

    Examples
    --------
    >>> SteadyState(None, 1, "attracting", "df", False).period
    1
    """

    orbit: Any
    period: int
    verdict: str
    found_by: str
    symmetric: bool
    multipliers: np.ndarray = field(default_factory=lambda: np.zeros(0), repr=False)


@dataclass
class SteadyStates:
    """:func:`steady_states`: every orbit found at ``omega`` (``found``) and what each search gave (``attempts``).

    Examples
    --------
    >>> SteadyStates(1.0).summary()
    'omega = 1 rad/s: no orbit found'
    """

    omega: float
    found: list = field(default_factory=list)
    attempts: list = field(default_factory=list)

    def summary(self) -> str:
        """One line per orbit, then the attempts."""
        if not self.found:
            return f"omega = {self.omega:g} rad/s: no orbit found"
        lines = [f"omega = {self.omega:g} rad/s:"]
        lines += [f"  period {f.period}T, {'half-wave symmetric' if f.symmetric else 'not half-wave symmetric'}, "
                  f"{f.verdict} (found by {f.found_by})" for f in self.found]
        lines += [f"  tried: {a}" for a in self.attempts]
        return "\n".join(lines)


def steady_states(loop, omega: float, ks: Any = (2, 3), source: str = "r", amplitude: float = 1.0,
                  samples: int = 2048, variant: str = "paper", stability: Any = True) -> SteadyStates:
    """Every steady state found at ``omega``: the period-``T`` orbits (:func:`~higsym.orbit.periodic_orbit` from
    every start, the mirror image of an orbit without half-wave symmetry included), then the subharmonic ones of
    period ``k*T`` for each ``k`` in ``ks`` (:func:`subharmonic_orbit` from a simulation from rest, ``k*samples/2``
    samples per base period), each with its
    stability verdict (``stability``: ``True`` or a dict of options for the period-``T`` orbits'
    :meth:`~higsym.orbit.PeriodicOrbit.stability`; ``False``: ``"unverified"``). A subharmonic search that lands
    on the period-``T`` orbit, or fails, is reported in ``attempts``, not in ``found``.

    Examples
    --------
    >>> import control as ct
    >>> from higsym.loop import Loop
    >>> s = ct.tf("s")
    >>> loop = Loop(1 / (s**2 + 0.02 * s + 1), PolynomialElement(c2=1.0, c3=1.0), parallel=1.0)
    >>> r = steady_states(loop, 2.83, ks=(2,), source="d", amplitude=0.5, samples=64, stability=False)
    >>> [(f.period, f.found_by.split(" ")[0]) for f in r.found]   # not odd (c2): every harmonic, from a simulation
    [(1, 'simulation'), (2, 'simulation')]
    """
    w = _params.check_positive_scalar("omega", omega)
    ks = [_params.check_integer("ks", kk, 2) for kk in np.atleast_1d(ks)] if ks is not None else []
    if not isinstance(stability, (bool, dict)):
        raise TypeError(f"stability must be True, False or a dict of PeriodicOrbit.stability options; got "
                        f"{stability!r}")
    result = SteadyStates(w)
    try:
        o = periodic_orbit(loop, w, source=source, amplitude=amplitude, samples=samples, variant=variant)
    except OrbitError as exc:
        result.attempts.append(f"period T: {exc}")
    else:
        mu, verdict = np.zeros(0), "unverified"
        if stability is not False:
            st = o.stability(**({} if stability is True else stability))
            mu, verdict = st.multipliers, st.verdict
        result.found.append(SteadyState(o, 1, verdict, o.start, o.half_wave_symmetric, mu))
        for alt in o.alternatives:
            mirror = not o.half_wave_symmetric and alt is o.alternatives[0]
            result.found.append(SteadyState(alt, 1, verdict if mirror else "unverified",
                                            "mirror image -e(t + T/2)" if mirror else "another start",
                                            o.half_wave_symmetric))
        result.attempts.append(f"period T: {len(o.tried)} starts, {1 + len(o.alternatives)} orbits")
    for kk in ks:
        try:
            sub = subharmonic_orbit(loop, w, kk, source=source, amplitude=amplitude,
                                    samples=max(64, samples * kk // 8 * 4), variant=variant)
        except OrbitError as exc:
            result.attempts.append(f"period {kk}T: {exc}")
            continue
        if not sub.genuine:
            result.attempts.append(f"period {kk}T: Newton from {sub.start} converged (residual {sub.residual:.2g}) to "
                                   f"the period-T orbit (harmonics off the multiples of {kk} below "
                                   f"{SUBHARMONIC_BELOW} of the largest)")
            continue
        mu, verdict = np.zeros(0), "unverified"
        if stability is not False and not loop.has_memory():
            mu, verdict = sub.stability()
        result.found.append(SteadyState(sub, kk, verdict, sub.start, sub.half_wave_symmetric, mu))
        result.attempts.append(f"period {kk}T: a subharmonic orbit ({sub.start})")
    return result


# --- an orbit against the loop's sampled recurrence started on it --------------------------------------------

#: rounds of the memories' infinite periodic past (:class:`_InfinitePastPeriodMap`): one period of the orbit's input
#: then each memory set to the periodic steady state of what it took in that period; a memory fed by another (the
#: filter behind the core) is exact once the one before it is, so the rounds repeat until the states stand still
PAST_ROUNDS = 4
#: the linear states' move, relative to their swing on the orbit, of the start next to it (:func:`check_on_orbit`)
APPROACH_KICK = 1e-4
#: a memory's exponentials slower than this over a period are lumped into one decaying mode (:func:`_lump_slow_modes`)
SLOW_MODES = 1e-6


class _RecordedPeriodMap(_CompressedPeriodMap):
    """:class:`~higsym.orbit._CompressedPeriodMap` that records the element's input over each period."""

    def record(self, periods: int) -> np.ndarray:
        """The harmonics of ``v`` (``k = 0..M/2``) over each of ``periods`` periods from the orbit's state."""
        self._restore()
        z = self.base
        self._write(z[self.nx + 1:])
        x, w_prev = z[:self.nx].copy(), float(z[self.nx])
        step, Phi, KX, zv, cv, gw, lw = self.runner.step, self.Phi, self.known_x, self.z_v, self.c_v, self.g_w, self.l_w
        out = np.empty((periods, self.M // 2 + 1), dtype=complex)
        v = np.empty(self.M)
        for p in range(periods):
            for j in range(self.M):
                v[j] = float(cv @ x) + zv[j]
                wj = step(v[j])
                x = Phi @ x + KX[j] + gw * wj + lw * (wj - w_prev)
                w_prev = wj
            out[p] = np.fft.rfft(v) / self.M
        return out


def _periodic_steady_state(E: np.ndarray, f: np.ndarray, mean_free: bool) -> np.ndarray:
    """The state after the last of ``f`` (``f[:, k]``, ``k = 0..M-1``, oldest first) of ``S <- E*S + f`` (per row)
    for ``f`` repeated forever: ``sum_m E**m f[-1-m]/(1 - E**M)``, written as ``mean(f)/(1 - E)`` (0 when
    ``mean_free``: the slopes of a periodic signal) plus ``sum_m (E**m - 1) f~[-1-m]/(1 - E**M)`` of the mean-free
    part ``f~`` (whose plain sum is 0), so that rows with ``E`` next to 1 lose no digits; ``E == 1`` takes the limit
    ``-m/M`` of the factor (the mean-free part of a pure sum)."""
    M = f.shape[1]
    m = np.arange(M)
    near = E > 0.5
    lE = np.log1p(np.where(near, E, 1.0) - 1.0)  # E - 1 is exact
    one = E >= 1.0
    power = np.where(near[:, None], np.expm1(np.multiply.outer(lE, m)), np.power.outer(E, m) - 1.0)  # E**m - 1
    with np.errstate(divide="ignore", invalid="ignore"):
        factor = np.where(one[:, None], -m[None, :] / M,
                          power / np.where(near, -np.expm1(M * lE), 1.0 - E ** M)[:, None])
        base = np.where(one | mean_free, 0.0, f.mean(axis=1) / (1.0 - E))
    tilde = f - f.mean(axis=1, keepdims=True)
    return base + np.sum(factor * tilde[:, ::-1], axis=1)


def _lump_slow_modes(mem, period: float) -> None:
    """The exponentials of a memory slower than ``SLOW_MODES/period`` (the rate-0 node that lumps those far below
    ``1/horizon`` among them) made one decaying mode, at the fastest of their rates with the sum of their weights.

    Over an infinite past whose input has a mean, a rate-0 node would add the mean forever (``J`` would drift by
    ``w_0*mean`` a unit time) where the exponentials it stands for forget it; and a slow mode holds ``mean/rate``,
    so that the memory's value (``I^alpha`` of the mean over the whole past) grows to ``1e4`` and more, whose
    rounding the stepper's differences of it then carry (the orbit's mean moved by 1.8e-6 of ``|S_1|`` between two
    kernel fits at 8000 steps a period; 0 when lumped). In the periodic steady state every mode with
    ``rate*period << 1`` adds its weight times the same mean-free signal, to first order in ``rate*period``, so
    lumping them moves the orbit by about ``SLOW_MODES`` of their share: measured at 75.157 rad/s, 8000 steps, the
    harmonics moved by 1.6e-8, 1e-9 and < 1e-9 of ``|S_1|`` for ``SLOW_MODES`` = 1e-4, 1e-5 and 1e-7 against 1e-6."""
    h = mem.h
    rate = -np.log(mem.E) / h  # the rate-0 node: 0
    slow = np.flatnonzero(rate * period < SLOW_MODES)
    if slow.size == 0:
        return
    keep = int(slow[np.argmax(rate[slow])])
    z = float(rate[keep]) * h
    if z == 0.0:  # nothing but the rate-0 node: a rate below the slowest exponential's and the threshold
        fast = rate[rate > 0]
        z = min(SLOW_MODES / period, float(np.min(fast)) / 2 if fast.size else math.inf) * h
    phi1, psi = 1 - z / 2 + z * z / 6, 0.5 - z / 6 + z * z / 24  # as CompressedMemory for z < 1e-4
    mem.w_far[keep] = float(np.sum(mem.w_far[slow]))
    mem.E[keep], mem.a[keep], mem.b[keep], mem.c[keep] = math.exp(-z), h * (phi1 - psi), h * psi, h * phi1
    others = slow[slow != keep]
    mem.w_far[others] = mem.E[others] = mem.a[others] = mem.b[others] = mem.c[others] = 0.0  # idle from here
    mem.H[others] = mem.K[others] = 0.0


def _set_periodic_past(mem, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """A :class:`~higsym.timedomain.memory.CompressedMemory` set to the infinite periodic past of its input: ``q``
    holds the sample that left its local window (``ring[local]``) before one period of pushes and after each; its
    exponentials' ``H`` and ``K`` become the periodic steady states (:func:`_periodic_steady_state`), the start's
    step ``x0`` is removed. Returns the changes of ``H`` and ``K``."""
    H0, K0 = mem.H.copy(), mem.K.copy()
    fH = np.outer(mem.a, q[:-1]) + np.outer(mem.b, q[1:])
    fK = np.outer(mem.c, np.diff(q) / mem.h)
    mem.H[:] = _periodic_steady_state(mem.E.copy(), fH, False)
    mem.K[:] = _periodic_steady_state(mem.E.copy(), fK, True)
    mem.x0 = 0.0
    return mem.H - H0, mem.K - K0


class _InfinitePastPeriodMap(_RecordedPeriodMap):
    """:class:`_RecordedPeriodMap` whose memories hold the orbit's infinite periodic past instead of a finite one.

    Each exponential of a :class:`~higsym.timedomain.memory.CompressedMemory` is a linear, time-invariant recursion
    in the samples leaving the local window (``H <- E*H + a*x_k + b*x_{k+1}``, ``K <- E*K + c*(x_{k+1} - x_k)/h``),
    so for an input that has been periodic forever its state at a phase is the one-period response from zero over
    ``1 - E**M`` (:func:`_periodic_steady_state`), exact for every ``E < 1``. The modes slower than ``SLOW_MODES``
    a period, the lumped rate-0 node of a memory without decay among them, are made one decaying mode
    (:func:`_lump_slow_modes`); the step at the start (``x0``) is removed; the local window (ring) already holds
    the last samples. The finite history before (``history`` periods) only brings the window, the modes and the
    tolerances' scales on. One round: one period
    of the orbit's input, recording each memory's leaving samples, then each memory set to its steady state, the
    stepper's last memory values (``J``, ``_J_prev``, ``r``) moved with it; ``PAST_ROUNDS`` rounds (the filter
    behind the core takes the core's output, periodic once the core's memory is), then one period more, whose
    end is the map's state. ``change``: the largest relative change of a memory's states in the last round.
    """

    def __init__(self, orbit: PeriodicOrbit, steps: int, history: int, rounds: int = PAST_ROUNDS):
        super().__init__(orbit, steps, history)
        M, h = self.M, self.h
        V = np.zeros(M // 2 + 1, dtype=complex)
        n = min(V.size - 1, orbit.harmonics["v"].size - 1)
        V[:n] = orbit.harmonics["v"][:n]
        v = np.fft.irfft(V * M, n=M)
        s = int(round(orbit.t[orbit._integrator_midpoint()] / h)) % M  # where the history left the runner
        memories = [o for o in self.objects if isinstance(o, CompressedMemory)]
        owner = {id(o.memory): o for o in self.objects if isinstance(o, Stepper)}
        for mem in memories:
            _lump_slow_modes(mem, M * h)
        self.change = 0.0
        w_prev = float(self.base[self.nx])
        for r in range(rounds + 1):
            q = np.empty((len(memories), M + 1))  # the sample that left each window, before and after each step
            q[:, 0] = [mem.ring[mem.local] for mem in memories]
            for j in range(M):
                w_prev = self.runner.step(float(v[(s + j) % M]))
                for i, mem in enumerate(memories):
                    q[i, j + 1] = mem.ring[mem.local]
            if r == rounds:
                break
            self.change = 0.0
            for i, mem in enumerate(memories):
                x0 = mem.x0
                dH, dK = _set_periodic_past(mem, q[i])
                self.change = max(self.change, float(np.max(np.abs(dH)) / max(float(np.max(np.abs(mem.H))), 1e-300)),
                                  float(np.max(np.abs(dK)) / max(float(np.max(np.abs(mem.K))), 1e-300)))
                st = owner.get(id(mem))
                if st is not None:  # the stepper's memory values at the last two samples, moved with the states
                    st.J += st.omega_h * float(mem.w_far @ dH)
                    back = np.divide(dH, mem.E, out=np.zeros_like(dH), where=mem.E > 0)  # one sample before
                    st._J_prev += st.omega_h * float(mem.w_far @ back)
                    st.r += st.omega_h * (float(mem.w_far @ dK) - x0 * mem.kernel(mem.j * h))
        self.saved = [(o, {k: (x.copy() if isinstance(x, np.ndarray) else list(x) if isinstance(x, list) else x)
                           for k, x in vars(o).items()}) for o in self.objects]
        self.base = np.concatenate([orbit._linear_state(s * h), [w_prev], self._read()])


@dataclass
class OnOrbitCheck:
    """:func:`check_on_orbit`: the orbit against the loop's sampled recurrence started on it.

    ``n``: the harmonics compared (``0`` is the mean ``S_0``); every difference is ``|S_n(recurrence) -
    S_n(orbit)|/|S_1|`` over the last of ``periods`` periods: ``raw`` at the finest step, ``step_extrapolated``
    after Richardson's extrapolation in the step (observed order ``step_order``, from ``S_1``); ``extrapolated`` is
    the same (the memories hold the orbit's infinite periodic past, :class:`_InfinitePastPeriodMap`, so nothing
    else is left to extrapolate). ``histories``: the finite histories (periods of the orbit's input from rest,
    the route of :meth:`~higsym.orbit.PeriodicOrbit.stability`) run at the coarsest step as an independent check
    of that past, ``history_differences`` their ``max_n`` difference from the infinite past's run and
    ``history_exponent`` its decay exponent in the time since rest (``H + periods - 1/2`` periods at the last
    period; ``1 - alpha`` when the element's input has a mean, ``2 - alpha`` otherwise); ``nan`` without them.
    ``memory_change``: the relative change of the memories' states in the last round of their steady state (at the
    finest step). ``deviation[p]``: ``max_n`` of the difference in period ``p`` (finest step); ``change[p]``: the
    period-to-period change of ``S_1``;
    ``approach``: the decay per period of the distance (``max_n``) between the recurrence started on the orbit and
    started next to it (the loop's linear states moved by ``APPROACH_KICK`` of their swing), ``2*periods`` periods
    at the coarsest step (a fit of its logarithm over the second half of the periods from the second on while it
    stands above 1e-4 of its start): the leading multiplier's magnitude.

    Examples
    --------
    >>> z = np.zeros(2)
    >>> c = OnOrbitCheck(np.arange(2), (100,), (4,), 4, z, z, z, 2.0, 0.3, np.zeros(4), np.zeros(3), 0.5, 1.0)
    >>> c.n.tolist()
    [0, 1]
    """

    n: np.ndarray
    steps_per_period: tuple
    histories: tuple
    periods: int
    raw: np.ndarray
    step_extrapolated: np.ndarray
    extrapolated: np.ndarray
    step_order: float
    history_exponent: float
    deviation: np.ndarray = field(repr=False)
    change: np.ndarray = field(repr=False)
    approach: float = math.nan
    seconds: float = 0.0
    history_differences: np.ndarray = field(default_factory=lambda: np.zeros(0), repr=False)
    memory_change: float = 0.0


def check_on_orbit(orbit: PeriodicOrbit, steps_per_period: tuple = (4000, 8000, 16000), history: int = 8,
                   periods: int = 20, n_max: int = 6, cross_check: tuple = ()) -> OnOrbitCheck:
    """Iterate the loop's sampled recurrence with the memory compressed (:class:`~higsym.orbit._CompressedPeriodMap`,
    the route of :meth:`~higsym.orbit.PeriodicOrbit.stability`) ``periods`` periods from the orbit's state and
    compare the harmonics ``n = 0..n_max`` of the error over the last period with the orbit's
    (:class:`OnOrbitCheck`), at each ``steps_per_period``, Richardson-extrapolated in the step. The memories hold
    the orbit's infinite periodic past (:class:`_InfinitePastPeriodMap`: each exponential at the periodic steady
    state of the orbit's input, after ``history`` periods of it from rest that bring the rest of the element on);
    ``cross_check``: finite histories (periods from rest, no steady state) run at the coarsest step, whose
    difference from it must decay as ``H**(alpha - 1)`` (an input with a mean) or faster. ``e`` is taken from the
    element's input, ``E_n = V_n/pre(j*n*omega)``. For elements without memory the past is irrelevant.

    Examples
    --------
    >>> import control as ct
    >>> from higsym import FractionalHIGS
    >>> from higsym.loop import Loop
    >>> s = ct.tf("s")
    >>> o = Loop(ct.tf([1], [1, 0.2, 1]), FractionalHIGS(0.5, 1, 1), pre=1 + 0.3 / s).periodic_orbit(0.3)
    >>> c = check_on_orbit(o, steps_per_period=(100, 200), history=4, periods=4, n_max=3)
    >>> c.n.tolist(), bool(c.raw[1] < 1e-2)
    ([0, 1, 2, 3], True)
    """
    if not isinstance(orbit, PeriodicOrbit):
        raise TypeError(f"orbit must be a PeriodicOrbit; got {type(orbit).__name__}")
    periods = _params.check_integer("periods", periods, 2)
    history = _params.check_integer("history", history, 4)
    n_max = _params.check_integer("n_max", n_max, 1, orbit.samples // 4)
    steps = tuple(_params.check_integer("steps_per_period", M, 16) for M in steps_per_period)
    if not steps:
        raise ValueError("steps_per_period must hold at least one number of steps")
    cross = tuple(_params.check_integer("cross_check", H, 4) for H in cross_check)
    t0 = time.perf_counter()
    w = orbit.omega
    ns = np.arange(n_max + 1)
    pre = np.array([complex(np.ravel(evaluate(orbit.loop.pre, np.array([1j * w * max(n, 1e-9)])))[0]) for n in ns])
    exact = orbit.harmonics["v"][ns] / pre
    S1 = abs(exact[1])

    def run(pm, count=periods):
        start = int(round(orbit.t[orbit._integrator_midpoint()] / pm.h)) % pm.M
        return pm.record(count)[:, ns] * np.exp(-1j * ns * w * start * pm.h) / pre  # the record starts there

    records, memory_change = {}, 0.0
    for M in steps:
        pm = _InfinitePastPeriodMap(orbit, M, history)
        records[M], memory_change = run(pm), pm.change
    finals = [records[M][-1] for M in steps]
    order = 2.0
    if len(finals) >= 3 and abs(finals[-1][1] - finals[-2][1]) > 0 and abs(finals[-2][1] - finals[-3][1]) > 0:
        order = float(np.log2(abs(finals[-2][1] - finals[-3][1]) / abs(finals[-1][1] - finals[-2][1])))
    stepped = finals[-1]
    if len(finals) >= 2:
        stepped = finals[-1] + (finals[-1] - finals[-2]) / (2.0 ** min(max(order, 1.0), 4.0) - 1)
    # the independent check of the infinite past: finite histories from rest at the coarsest step
    differences = np.array([float(np.max(np.abs(run(_RecordedPeriodMap(orbit, steps[0], H))[-1] - finals[0]))) / S1
                            for H in cross])
    exponent = math.nan
    if differences.size >= 2 and np.all(differences > 0):
        # in the time since rest at the last period compared: the history and the periods recorded after it
        exponent = float(-np.polyfit(np.log(np.add(cross, periods - 0.5)), np.log(differences), 1)[0])
    E = records[steps[-1]]
    dev = np.max(np.abs(E - exact), axis=1) / S1
    change = np.abs(np.diff(E[:, 1])) / S1
    # the approach: the recurrence at the coarsest step started next to the orbit (its linear states moved by
    # APPROACH_KICK of their swing) against the one started on it, 2*periods periods; their distance's decay per
    # period (a least-squares fit of its logarithm over the second half, where the slowest mode leads, of the
    # periods from the second on while it stands above 1e-4 of its start)
    pm = _InfinitePastPeriodMap(orbit, steps[0], history)
    on = run(pm, 2 * periods)
    kick = np.zeros(pm.base.size)
    kick[:pm.nx] = APPROACH_KICK * pm.swing
    pm.base = pm.base + kick
    distance = np.max(np.abs(run(pm, 2 * periods) - on), axis=1) / S1
    approach = math.nan
    c = distance[1:]
    c = c[:int(np.argmax(c < 1e-4 * distance[0])) if np.any(c < 1e-4 * distance[0]) else c.size]
    c = c[c.size // 2:]
    if c.size >= 3 and np.all(c > 0):
        approach = float(np.exp(np.polyfit(np.arange(c.size), np.log(c), 1)[0]))
    best = np.abs(stepped - exact) / S1
    return OnOrbitCheck(n=ns, steps_per_period=steps, histories=cross, periods=periods,
                        raw=np.abs(finals[-1] - exact) / S1, step_extrapolated=best, extrapolated=best.copy(),
                        step_order=order, history_exponent=exponent, deviation=dev, change=change, approach=approach,
                        seconds=time.perf_counter() - t0, history_differences=differences,
                        memory_change=memory_change)


__all__ = ["EVENT_KINDS", "STOP_REASONS", "ContinuationWarning",
           "SUBHARMONIC_BELOW", "SUBHARMONIC_SETTLE", "PolynomialElement", "Branch", "BranchEvent",
           "continue_orbit", "SubharmonicOrbit", "subharmonic_orbit", "SteadyState", "SteadyStates", "steady_states",
           "OnOrbitCheck", "check_on_orbit"]
