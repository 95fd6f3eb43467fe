"""Periodic orbits of loops: the harmonic-balance solver, the period maps, stability, sweeps, continuation,
subharmonics and the checks, one job a module.

=================  ==================================================================================
module             job
=================  ==================================================================================
``system``         :class:`~higsym.orbits.system.LinearSystem`: the loop's linear parts, one typed object
``blas``           the solver's BLAS threads
``solver``         the loop's harmonics and Newton's method on the harmonic balance
``starts``         the starts, the element's oddness, the diagnosis of a frequency without an orbit
``periodmap``      the loop over one period as a finite map on the runners' explicit state
``stability``      the multipliers, the memory's set apart (:meth:`PeriodicOrbit.stability`)
``orbit``          :class:`PeriodicOrbit` and :func:`periodic_orbit`
``sweep``          :func:`closed_loop_hosidf`, its measured-plant form, the describing-function prediction
``checks``         :func:`verify_orbit`, :func:`check_on_orbit`
``polynomial``     :class:`PolynomialElement`, the test bed of the bifurcations
``balance``        the balance as a function of the frequency (continuation, subharmonics)
``branch``         :class:`Branch`, :class:`BranchEvent`
``continuation``   :func:`continue_orbit`
``subharmonic``    :func:`subharmonic_orbit`, :func:`steady_states`
=================  ==================================================================================

``higsym.orbit`` and ``higsym.bifurcation`` re-export the names they held.
"""

from __future__ import annotations

from .balance import OMEGA_STEP
from .blas import BLAS_THREADS
from .branch import EVENT_KINDS, STOP_REASONS, Branch, BranchEvent, ContinuationWarning
from .checks import APPROACH_KICK, OnOrbitCheck, OrbitCheck, check_on_orbit, verify_orbit
from .continuation import continue_orbit
from .orbit import BUDGET, PeriodicOrbit, periodic_orbit
from .periodmap import PAST_ROUNDS, SLOW_MODES
from .polynomial import PolynomialElement
from .solver import COUPLING, DISTINCT, MAX_ITERATIONS, SOURCES, STARTS, TOL, OrbitError, UnstableLoopWarning
from .stability import PASTS, OrbitStability, orbit_stability
from .starts import SYMMETRIES, diagnose
from .subharmonic import (
    SUBHARMONIC_BELOW,
    SUBHARMONIC_SETTLE,
    SteadyState,
    SteadyStates,
    SubharmonicOrbit,
    steady_states,
    subharmonic_orbit,
)
from .sweep import (
    BASES,
    NAMES,
    ClosedLoopHOSIDF,
    closed_loop_hosidf,
    describing_function_prediction,
    measured_closed_loop_hosidf,
)
from .system import LinearSystem

__all__ = ["LinearSystem", "BLAS_THREADS", "SOURCES", "STARTS", "TOL", "MAX_ITERATIONS", "COUPLING", "DISTINCT",
           "UnstableLoopWarning", "OrbitError", "SYMMETRIES", "diagnose", "PAST_ROUNDS", "SLOW_MODES",
           "OrbitStability", "PASTS", "orbit_stability", "PeriodicOrbit", "BUDGET", "periodic_orbit", "BASES", "NAMES",
           "describing_function_prediction", "ClosedLoopHOSIDF", "closed_loop_hosidf", "measured_closed_loop_hosidf",
           "OrbitCheck", "verify_orbit", "APPROACH_KICK", "OnOrbitCheck", "check_on_orbit", "PolynomialElement",
           "OMEGA_STEP", "EVENT_KINDS", "STOP_REASONS", "ContinuationWarning", "BranchEvent", "Branch",
           "continue_orbit", "SUBHARMONIC_BELOW", "SUBHARMONIC_SETTLE", "SubharmonicOrbit", "subharmonic_orbit",
           "SteadyState", "SteadyStates", "steady_states"]
