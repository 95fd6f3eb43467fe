"""Exact periodic orbits of loops (the old path): the names it held, re-exported from :mod:`higsym.orbits` (their home).

A name that was private here has moved or gone; asking for it raises an ``ImportError`` that names
its new place.
"""

from __future__ import annotations

from .orbits.blas import BLAS_THREADS
from .orbits.checks import OrbitCheck, verify_orbit
from .orbits.orbit import BUDGET, PeriodicOrbit, periodic_orbit
from .orbits.solver import COUPLING, DISTINCT, MAX_ITERATIONS, SOURCES, STARTS, TOL, OrbitError, UnstableLoopWarning
from .orbits.stability import OrbitStability
from .orbits.starts import SYMMETRIES, diagnose
from .orbits.sweep import BASES, NAMES, ClosedLoopHOSIDF, closed_loop_hosidf, describing_function_prediction

#: private names that lived here -> where they are now
MOVED = {
    "_CompressedPeriodMap": "higsym.orbits.periodmap.CompressedPeriodMap",
    "_LoopHarmonics": "higsym.orbits.solver.LoopHarmonics",
    "_newton": "higsym.orbits.solver.newton",
    "_solve": "higsym.orbits.solver.solve_balance",
    "_start": "higsym.orbits.starts.orbit_start",
    "_memory_multipliers": "higsym.orbits.stability.memory_multipliers",
    "_blas_libraries": "higsym.orbits.blas.blas_libraries",
    "_blas_threads": "higsym.orbits.blas.blas_threads",
    "_reachable": "the runners' explicit state (higsym.element.Runner: state_vector, load_state, copy)",
    "_STEPPER_STATES": "higsym.timedomain.stepper.Stepper.STATES",
}


def __getattr__(name: str):
    if name in MOVED:
        raise ImportError(f"{__name__}.{name} is gone: use {MOVED[name]}")
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


__all__ = ["SOURCES", "STARTS", "SYMMETRIES", "BASES", "NAMES", "OrbitError", "PeriodicOrbit", "periodic_orbit",
           "describing_function_prediction", "ClosedLoopHOSIDF", "closed_loop_hosidf", "OrbitCheck", "verify_orbit",
           "diagnose", "OrbitStability", "UnstableLoopWarning", "TOL", "MAX_ITERATIONS", "COUPLING", "DISTINCT",
           "BUDGET", "BLAS_THREADS"]
