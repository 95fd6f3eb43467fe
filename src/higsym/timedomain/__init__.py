"""Every time-domain form of the fractional-order HIGS, one job per module.

* :mod:`~higsym.timedomain.operators`: fractional operators on sampled signals;
* :mod:`~higsym.timedomain.events`: the element's mode logic over one sampling interval, both
  variants (``"paper"``, ``"projection"``): the one copy of the model that everything runs;
* :mod:`~higsym.timedomain.simulator`: the event-driven simulator of a known input and the
  steady-state harmonics (route 3 of docs/conventions.md);
* :mod:`~higsym.timedomain.memory`: streaming fractional memories, full (product
  integration) and compressed (sum of exponentials);
* :mod:`~higsym.timedomain.stepper`: the element stepped one sample at a time, for loops;
* :mod:`~higsym.timedomain.filters`: the generalized architectures' linear filters;
* :mod:`~higsym.timedomain.blocks`: a loop's whole sample loop in one compiled call (the runners'
  ``run_loop``: the stepper, the composites' filters, the reset runner, and the loop's state update).
"""

from .events import INTEGRATOR, LOWER_GAIN, UPPER_GAIN, VARIANTS, region
from .simulator import METHODS, SimulatedHarmonics, Simulation, simulate, simulated_harmonics

__all__ = ["INTEGRATOR", "UPPER_GAIN", "LOWER_GAIN", "VARIANTS", "METHODS", "region", "Simulation",
           "SimulatedHarmonics", "simulate", "simulated_harmonics"]
