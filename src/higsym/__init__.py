"""higsym: frequency-domain analysis of hybrid integrator-gain systems (HIGS) and the
fractional-order HIGS of Hosseini, Tavazoei, van Eijk and HosseinNia.

The numerical API imports numpy, scipy and mpmath only; SymPy lives in
:mod:`higsym.symbolic`, imported on request. The loop, orbit, certificate, reset-control and
digital-control names (``higsym.Loop``, ``higsym.pid_loop``, ``higsym.certify``, ...) are loaded
on first use, so ``import higsym`` does not import python-control.
"""

from __future__ import annotations

from ._version import __version__
from .architectures import GeneralizedHIGS, ParallelHIGS, cutoff_omega_h
from .composite import Composite, LowPass
from .element import Element, ElementBase, Sector, simulated_harmonics
from .harmonics import coefficients, describing_function, hosidf
from .model import HIGS, FractionalHIGS
from .reset import FORE, GFORE, CleggIntegrator
from .switching import regime, regime_boundary_frequency, switching_angle
from .timedomain.simulator import simulate

# name -> module: loaded on first attribute access (PEP 562), to keep `import higsym` light
_LAZY = {
    "Loop": "loop", "LoopResponse": "verdicts", "DivergenceWarning": "verdicts", "circle_criterion": "circle",
    "hosidf_frd": "loop", "pid_loop": "loop",
    "periodic_orbit": "orbits.orbit", "closed_loop_hosidf": "orbits.sweep", "verify_orbit": "orbits.checks",
    "OrbitError": "orbits.solver", "continue_orbit": "orbits.continuation", "steady_states": "orbits.subharmonic",
    "subharmonic_orbit": "orbits.subharmonic",
    "certify": "certificates", "lmi_certificate": "certificates",
    "CgLp": "cglp", "reset_cglp": "cglp", "higs_cglp": "cglp",
    "DiscreteHIGS": "discrete", "DiscreteGeneralizedHIGS": "discrete", "SampledLoop": "discrete",
    "sampled_pid_loop": "discrete",
    "harmonic_table": "tables",
    "higs": "model",
}


def __getattr__(name: str):
    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f"module 'higsym' has no attribute {name!r}")
    import importlib

    value = getattr(importlib.import_module(f".{module}", __name__), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_LAZY))


__all__ = [
    "Element",
    "ElementBase",
    "Sector",
    "Composite",
    "LowPass",
    "FractionalHIGS",
    "HIGS",
    "GeneralizedHIGS",
    "ParallelHIGS",
    "CleggIntegrator",
    "FORE",
    "GFORE",
    "cutoff_omega_h",
    "coefficients",
    "describing_function",
    "hosidf",
    "regime",
    "regime_boundary_frequency",
    "switching_angle",
    "simulate",
    "simulated_harmonics",
    *_LAZY,
    "__version__",
]

