"""The PID example of Section IV (the old path): its names, re-exported from their home,
:mod:`higsym.paper.closedloop`.
"""

from __future__ import annotations

from .paper.closedloop import (
    ALPHAS,
    DEFAULT_STEP,
    OMEGA_C,
    PIDParameters,
    converged_response,
    convergence_study,
    linear_reference,
    metrics_table,
    pd_pole_study,
    proper_pd_step,
    step_response,
)

__all__ = ["OMEGA_C", "ALPHAS", "DEFAULT_STEP", "PIDParameters", "step_response", "pd_pole_study", "metrics_table",
           "converged_response", "proper_pd_step", "linear_reference", "convergence_study"]
