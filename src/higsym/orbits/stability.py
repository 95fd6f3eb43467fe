"""Whether an orbit attracts: the multipliers of its period map (:class:`OrbitStability`), the memory's own set
apart from the loop's (:func:`memory_multipliers`).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from .. import _params
from .periodmap import CompressedPeriodMap, InfinitePastPeriodMap


def memory_multipliers(mu: np.ndarray, bare: np.ndarray, count: int, margin: float) -> np.ndarray:
    """Which of the compressed period map's multipliers ``mu`` are the memory's own (a boolean mask).

    The memory's ``count`` states are two per exponential (its value and slope parts, ``H`` and ``K``), whose
    multipliers lie next to that exponential's bare mode ``exp(-mu_i*T)`` (``bare``), and the local window's
    samples, flushed within a period (multipliers next to 0). Those are the slots: each claims one multiplier,
    by the assignment of least total distance (:func:`scipy.optimize.linear_sum_assignment`); the multipliers left
    over are the loop's. Being near a bare mode is not enough on its own: the bare modes of a kernel compressed
    to 1e-10 fill (0, 1) so densely that every real multiplier there is near one (the PID loop's slow mode,
    0.93 a period at 74-77 rad/s, was classed with the memory, and with it every multiplier); but each bare mode
    has only two multipliers to give. Multipliers outside ``1 + margin`` are never the memory's (its modes decay).
    """
    from scipy.optimize import linear_sum_assignment

    own = np.zeros(mu.size, dtype=bool)
    slots = np.concatenate([bare, bare, np.zeros(max(count - 2 * bare.size, 0))])[:count]
    if slots.size == 0:
        return own
    cost = np.abs(mu[None, :] - slots[:, None])
    cost[:, np.abs(mu) > 1 + margin] = 1e6  # a growing mode is the loop's
    _, claimed = linear_sum_assignment(cost)
    own[claimed] = True
    own &= np.abs(mu) <= 1 + margin
    return own


def verdict_of(largest: float, margin: float) -> str:
    return "attracting" if largest < 1 - margin else "unstable" if largest > 1 + margin else "marginal"


@dataclass
class OrbitStability:
    """:meth:`PeriodicOrbit.stability`: whether the orbit attracts, from the multipliers of its period map.

    ``multipliers``: every eigenvalue of the period map's Jacobian, largest magnitude first. For an
    element with fractional memory (compressed: :class:`CompressedPeriodMap`) they are split into
    ``memory`` (two next to each bare memory mode ``exp(-mu_i*T)`` of the compressed kernel's
    exponentials, which lie in (0, 1) and crowd towards 1, the memory's algebraic forgetting, and
    the local window's, next to 0: assigned by least total distance, :func:`memory_multipliers`) and
    ``loop`` (the ones left over, as many as the loop has states: its own modes, coupled through the
    element).
    ``largest``: the largest ``|mu|`` of the loop multipliers and of any memory multiplier
    outside the unit circle; ``verdict``: ``"attracting"`` when it is below ``1 - margin``,
    ``"unstable"`` above ``1 + margin``, ``"marginal"`` between, with ``margin`` the error bound
    of the route (the differences' error, and for memory the kernel's relative error
    ``kernel_error`` and the missing history's ``history_error``). ``approach``: where checked,
    the ratio per period of the distance between two trajectories of the nonlinear period map
    started on the orbit and next to it along the dominant loop multiplier's eigenvector (it
    tends to that multiplier's magnitude); ``dimension``: the map's state size.

    Examples
    --------
    >>> import control as ct
    >>> from higsym import HIGS
    >>> from higsym.loop import Loop
    >>> s = ct.tf("s")
    >>> st = Loop(1 / (s * (s + 1)), HIGS(1, 2), pre=2.0).periodic_orbit(0.5, all_starts=False).stability()
    >>> st.verdict, bool(st.largest < 1)
    ('attracting', True)
    """

    multipliers: np.ndarray
    loop: np.ndarray
    memory: np.ndarray
    largest: float
    verdict: str
    margin: float
    kernel_error: float = 0.0
    history_error: float = 0.0
    approach: float = math.nan
    dimension: int = 0
    seconds: float = 0.0

    @property
    def stable(self) -> bool:
        """Whether the orbit attracts (``verdict == "attracting"``)."""
        return self.verdict == "attracting"

    def __repr__(self) -> str:
        lead = complex(self.multipliers[0]) if len(self.multipliers) else complex(math.nan)
        errors = f"kernel_error {self.kernel_error:.2g}, history_error {self.history_error:.2g}, " \
            if self.kernel_error or self.history_error else ""
        return (f"OrbitStability({self.verdict}: largest |mu| {self.largest:.6g} (margin {self.margin:.2g}), "
                f"leading multiplier {lead:.6g};\n"
                f"  {len(self.multipliers)} multipliers ({len(self.loop)} loop, {len(self.memory)} memory), dimension "
                f"{self.dimension}, {errors}approach {self.approach:.4g}; {self.seconds:.3g} s)")


#: the memories' past in :meth:`~higsym.orbits.orbit.PeriodicOrbit.stability`
PASTS = ("infinite", "finite")


def orbit_stability(orbit, steps_per_period: int | None = None, delta: float = 1e-6, history: int = 200,
                    check_periods: int = 0, past: str = "infinite") -> OrbitStability:
    """:meth:`PeriodicOrbit.stability <higsym.orbits.orbit.PeriodicOrbit.stability>` itself: the multipliers of
    the orbit's period map, the memory's set apart from the loop's (:class:`OrbitStability`).

    ``past="infinite"``: the memories at the orbit's infinite periodic past (:class:`InfinitePastPeriodMap`;
    ``history_error`` is then the relative change of the memories' states in the last round of their steady
    state); ``"finite"``: ``history`` periods of the orbit's input from rest (:class:`CompressedPeriodMap`,
    ``history_error = history**(alpha - 2)``, or ``history**(alpha - 1)`` for an orbit with a mean).

    Examples
    --------
    >>> import control as ct
    >>> from higsym import FractionalHIGS
    >>> from higsym.loop import Loop
    >>> s = ct.tf("s")
    >>> o = Loop(ct.tf([1], [1, 0.2, 1]), FractionalHIGS(0.5, 1, 1), pre=1 + 0.3 / s).periodic_orbit(0.3)
    >>> a, b = (orbit_stability(o, 100, history=8, past=p) for p in PASTS)
    >>> a.verdict, b.verdict, bool(abs(a.largest - b.largest) < 0.05)
    ('attracting', 'attracting', True)
    """
    t0 = time.perf_counter()
    _params.check_choice("past", past, PASTS)
    if not orbit.loop.has_memory():
        mu = orbit.floquet_multipliers(2000 if steps_per_period is None else steps_per_period, delta)
        margin = 100 * delta
        largest = float(np.max(np.abs(mu))) if mu.size else 0.0
        return OrbitStability(mu, mu, mu[:0], largest, verdict_of(largest, margin), margin, dimension=mu.size,
                              seconds=time.perf_counter() - t0)
    M = _params.check_integer("steps_per_period", 1000 if steps_per_period is None else steps_per_period, 16)
    history = _params.check_integer("history", history, 4)
    T = 2 * math.pi / orbit.omega
    least = math.ceil(2 * T * orbit.loop.fastest_rate())
    if M < least:
        raise ValueError(f"steps_per_period must resolve the loop's fastest pole (step times |lambda| <= 0.5): "
                         f"at least {least}; got {M}")
    if past == "infinite":
        pm = InfinitePastPeriodMap(orbit, M, history)
        history_error = float(pm.change)
    else:
        pm = CompressedPeriodMap(orbit, M, history)
        alpha = min((float(m.nu) for m in pm.memories), default=1.0)
        # the missing history's relative error: history**(alpha - 2) for an input without a mean; an orbit with one
        # (not half-wave symmetric) misses its mean's past too, which decays only as history**(alpha - 1)
        history_error = float(history ** (alpha - (2 if orbit.half_wave_symmetric else 1)))
    mu, vecs = np.linalg.eig(pm.jacobian(delta))
    order = np.argsort(-np.abs(mu))
    mu, vecs = mu[order], vecs[:, order]
    margin = max(100 * delta, pm.kernel_error)
    own = memory_multipliers(mu, np.exp(-pm.rates * T), mu.size - pm.loop_states, margin)
    loop_mu, memory_mu = mu[~own], mu[own]
    largest = float(np.max(np.abs(mu))) if mu.size else 0.0
    largest_loop = float(np.max(np.abs(loop_mu))) if loop_mu.size else 0.0
    verdict = "unstable" if largest > 1 + margin else verdict_of(largest_loop, margin)
    result = OrbitStability(mu, loop_mu, memory_mu, largest_loop if verdict != "unstable" else largest, verdict,
                            margin, kernel_error=pm.kernel_error, history_error=history_error, dimension=mu.size)
    if check_periods:  # the nonlinear map from next to the orbit along the leading loop multiplier's eigenvector
        lead = np.flatnonzero(~own)
        vec = np.real(vecs[:, lead[0]]) if lead.size else np.ones(mu.size)
        dz = vec / max(float(np.max(np.abs(vec) / pm.size)), 1e-300)  # at most one difference step a coordinate
        a, b = pm(pm.base, int(check_periods)), pm(pm.base + dz, int(check_periods))
        d = float(np.linalg.norm((b - a) / pm.size) / np.linalg.norm(dz / pm.size))
        result.approach = d ** (1 / int(check_periods))
    result.seconds = time.perf_counter() - t0
    return result


__all__ = ["OrbitStability", "PASTS", "orbit_stability"]
