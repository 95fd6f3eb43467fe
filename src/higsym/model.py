"""The public model object: :class:`FractionalHIGS` (eq. ``eq.FrHIGSSS``; HIGS at alpha = 1)."""

from __future__ import annotations

import copy
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from . import _params, harmonics, switching
from ._mp import phasor
from .element import ElementBase, Sector
from .periodic import HIGSPeriodicMap
from .timedomain import simulator
from .timedomain.stepper import Stepper


@dataclass(frozen=True)
class FractionalHIGS(ElementBase):
    """The fractional-order HIGS of eq. ``eq.FrHIGSSS`` with parameters as in the paper.

    Parameters
    ----------
    alpha : real
        Order of the fractional integrator, ``0 <= alpha <= 1``; ``alpha = 1`` is the HIGS
        of eq. ``eq.HIGSSS``.
    omega_h : real
        Integrator frequency, ``> 0``.
    k_h : real
        Gain, ``> 0``.

    Parameters are kept exactly as given (ints, floats, strings, fractions, mpmath numbers),
    so that a call with ``dps`` sees ``"0.68"`` as the decimal 0.68.

    Examples
    --------
    >>> m = FractionalHIGS(alpha=1, omega_h=1, k_h=1)
    >>> m.regime(10.0)
    'integrator-gain'
    >>> N1 = m.describing_function(1e9)
    >>> round(float(abs(N1)) * 1e9, 6)      # |1 + 4j/pi|: eq. HDF far above the cut-off
    1.618993
    """

    alpha: Any
    omega_h: Any = 1.0
    k_h: Any = 1.0
    _float: tuple = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "_float", _params.check_model(self.alpha, self.omega_h, self.k_h))

    @property
    def _args(self) -> tuple[Any, Any, Any]:
        return self.alpha, self.omega_h, self.k_h

    @property
    def parameters(self) -> dict:
        """``{"alpha", "omega_h", "k_h"}`` as given (the :class:`~higsym.element.Element` contract)."""
        return {"alpha": self.alpha, "omega_h": self.omega_h, "k_h": self.k_h}

    @property
    def float_params(self) -> tuple[float, float, float]:
        """``(alpha, omega_h, k_h)`` as float64."""
        return self._float

    def switching_angle(self, omega: Any, dps: int | None = None):
        """gamma in radians (eq. ``eq:gamma``, 0 in the gain regime); mpmath.mpf when ``dps`` is set."""
        return switching.switching_angle(*self._args, omega, dps=dps)

    def regime(self, omega: Any):
        """The regime's name at ``omega``: ``"gain"``, ``"integrator-gain"`` or ``"integrator"``."""
        return switching.regime(*self._args, omega)

    def regime_boundary_frequency(self, dps: int | None = None):
        """The frequency below which the model is a pure gain (see :mod:`higsym.switching`)."""
        return switching.regime_boundary_frequency(*self._args, dps=dps)

    def coefficients(self, n: Any, omega: Any, e_hat: Any = 1.0, dps: int | None = None):
        """``(a_n, b_n)`` of the steady-state output for ``e = e_hat*sin(omega*t)``."""
        return harmonics.coefficients(*self._args, n, omega, e_hat, dps=dps)

    def hosidf(self, n: Any, omega: Any, dps: int | None = None):
        """``N_n = (b_n + 1j*a_n)/e_hat``; ``n`` and ``omega`` broadcast."""
        return harmonics.hosidf(*self._args, n, omega, dps=dps)

    def describing_function(self, omega: Any, dps: int | None = None):
        """``N_1``, the describing function of eq. ``Df``."""
        return harmonics.describing_function(*self._args, omega, dps=dps)

    def hosidf_grid(self, ns, omegas, dps: int | None = None) -> np.ndarray:
        """``N[i, j] = N_{ns[i]}(omegas[j])``; odd ``ns`` in arithmetic progression (harmonic tables,
        sweeps over n) by the recurrence :func:`higsym.harmonics.harmonic_range`."""
        ns = np.asarray(ns)
        if harmonics.is_odd_progression(ns):
            a, b = harmonics.harmonic_range(*self._args, ns, list(omegas) if dps else [float(w) for w in omegas],
                                            dps=dps)
            return phasor(a, b, dps)
        return super().hosidf_grid(ns, omegas, dps)

    # -- dynamics (the element contract) ---------------------------------------------------------

    @property
    def has_memory(self) -> bool:
        """A fractional integrator (``0 < alpha < 1``) keeps the whole input history."""
        return 0 < self._float[0] < 1

    def sector(self) -> Sector:
        """``[0, k_h]``: the output stays between 0 and ``k_h*e`` (the regions of eq. ``eq.FrHIGSSS``)."""
        return Sector(upper=self._float[2])

    def runner(self, h: float, steps: int, variant: str = "paper", memory: str = "compressed", impulse: float = 0.0,
               state: dict | None = None) -> "HIGSRunner":
        """The element one sample at a time: :class:`~higsym.timedomain.stepper.Stepper` (:class:`HIGSRunner`)."""
        return HIGSRunner(self, h, steps, variant, memory, impulse, state)

    def periodic(self, omega: float, samples: int, variant: str = "paper") -> HIGSPeriodicMap:
        """The exact periodic map and its exact Jacobian (:class:`~higsym.periodic.HIGSPeriodicMap`)."""
        return HIGSPeriodicMap(*self._float, omega, samples, variant)

    def simulate(self, t, e, method: str = "periodic", variant: str = "paper", periods: int = 1, **options):
        """The time-domain output for samples ``e`` on ``t``: :func:`higsym.timedomain.simulator.simulate`."""
        return simulator.simulate(self, t, e, method=method, variant=variant, periods=periods, **options)

    def simulated_harmonics(self, omega: float, n_max: int, **options):
        """``N_n`` from the simulated steady state: :func:`higsym.timedomain.simulator.simulated_harmonics`."""
        return simulator.simulated_harmonics(self, omega, n_max, **options)


class HIGSRunner:
    """The fractional-order HIGS's runner: its :class:`~higsym.timedomain.stepper.Stepper`.

    ``impulse``: the weight of an impulse in the input at ``t[0]``; at ``alpha = 0`` the element
    is the static gain ``min(omega_h, k_h)`` there and passes it on (:attr:`passed`).
    ``state``: ``{"u": output at t[0]}`` (none at rest).

    Examples
    --------
    >>> r = HIGS().runner(1e-2, 100, state={"u": 0.0})
    >>> r.step(0.0), r.mode, r.state()
    (0.0, 1, {'u': 0.0})
    """

    def __init__(self, model: FractionalHIGS, h: float, steps: int, variant: str, memory: str, impulse: float,
                 state: dict | None):
        alpha, omega_h, k_h = model.float_params
        state = state or {}
        self.stepper = Stepper(model, h, steps, variant=variant, memory=memory,
                               impulse=impulse if alpha > 0 else 0.0, u0=state.get("u"))
        self.passed = impulse * min(omega_h, k_h) if alpha == 0 else 0.0
        self.step = self.stepper.step  # the hot path: no extra Python frame per sample
        if hasattr(self.stepper, "run_loop"):  # the compiled stepper's whole sample loop in one call (Loop.simulate)
            self.run_loop = self.stepper.run_loop

    @property
    def mode(self) -> int:
        return self.stepper.mode

    def state(self) -> dict:
        """``{"u": the output at the last sample}``."""
        return {"u": self.stepper.u}

    def state_vector(self) -> np.ndarray:
        """The stepper's finite state (:meth:`~higsym.timedomain.stepper.Stepper.state_vector`)."""
        return self.stepper.state_vector()

    def load_state(self, vector) -> None:
        """Set the stepper's state (:meth:`~higsym.timedomain.stepper.Stepper.load_state`)."""
        self.stepper.load_state(vector)

    def copy(self) -> "HIGSRunner":
        """An independent runner in the same state."""
        new = copy.copy(self)
        new.stepper = self.stepper.copy()
        new.step = new.stepper.step
        if hasattr(new.stepper, "run_loop"):
            new.run_loop = new.stepper.run_loop
        return new

    def memories(self) -> tuple:
        """The stepper's compressed fractional memory (none for ``alpha`` 0 or 1)."""
        return self.stepper.memories()

    def set_periodic_past(self, records: list) -> list:
        """The stepper's memory set to its input's infinite periodic past
        (:meth:`~higsym.timedomain.stepper.Stepper.set_periodic_past`)."""
        return self.stepper.set_periodic_past(records)


#: the orders alpha of the paper's figures, tables and PID example (Sections III and IV)
ALPHAS = (0.0, 0.1, 0.2, 0.4, 0.7, 0.9, 1.0)


def higs(omega_h: Any = 1.0, k_h: Any = 1.0) -> FractionalHIGS:
    """The integer-order HIGS of eq. ``eq.HIGSSS``: :class:`FractionalHIGS` with ``alpha = 1``.

    ``HIGS`` is an alias of this function (``HIGS(omega_h, k_h)``, the spelling of the paper and of
    most examples here).

    Examples
    --------
    >>> h = higs(omega_h=2.0, k_h=1.0)
    >>> h.parameters
    {'alpha': 1, 'omega_h': 2.0, 'k_h': 1.0}
    >>> h.regime(1.0)   # at alpha = 1 there is no gain regime
    'integrator-gain'
    """
    return FractionalHIGS(1, omega_h, k_h)


#: the same function as :func:`higs`
HIGS = higs

__all__ = ["ALPHAS", "FractionalHIGS", "HIGS", "HIGSRunner", "higs"]
