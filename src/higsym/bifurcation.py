"""Orbits followed in frequency (the old path): the names it held, re-exported from :mod:`higsym.orbits` (their home).

A name that was private here has moved or gone; asking for it raises an ``ImportError`` that names
its new place.
"""

from __future__ import annotations

from .orbits.balance import OMEGA_STEP
from .orbits.branch import EVENT_KINDS, STOP_REASONS, Branch, BranchEvent, ContinuationWarning
from .orbits.checks import APPROACH_KICK, OnOrbitCheck, check_on_orbit
from .orbits.continuation import continue_orbit
from .orbits.periodmap import PAST_ROUNDS, SLOW_MODES
from .orbits.polynomial import PolynomialElement
from .orbits.subharmonic import (
    SUBHARMONIC_BELOW,
    SUBHARMONIC_SETTLE,
    SteadyState,
    SteadyStates,
    SubharmonicOrbit,
    steady_states,
    subharmonic_orbit,
)

#: private names that lived here -> where they are now
MOVED = {
    "_InfinitePastPeriodMap": "higsym.orbits.periodmap.InfinitePastPeriodMap",
    "_RecordedPeriodMap": "higsym.orbits.periodmap.RecordedPeriodMap",
    "_lump_slow_modes": "higsym.timedomain.memory.CompressedMemory.lump_slow_modes",
    "_set_periodic_past": "higsym.timedomain.memory.CompressedMemory.set_periodic_past",
    "_periodic_steady_state": "higsym.timedomain.memory.periodic_steady_state",
    "_Balance": "higsym.orbits.balance.Balance",
    "_Continuation": "higsym.orbits.continuation.Continuation",
}


def __getattr__(name: str):
    if name in MOVED:
        raise ImportError(f"{__name__}.{name} is gone: use {MOVED[name]}")
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


__all__ = ["EVENT_KINDS", "STOP_REASONS", "ContinuationWarning", "SUBHARMONIC_BELOW", "SUBHARMONIC_SETTLE",
           "PolynomialElement", "Branch", "BranchEvent", "continue_orbit", "SubharmonicOrbit", "subharmonic_orbit",
           "SteadyState", "SteadyStates", "steady_states", "OnOrbitCheck", "check_on_orbit", "OMEGA_STEP",
           "PAST_ROUNDS", "APPROACH_KICK", "SLOW_MODES"]
