"""The one contract every element honours (in the spirit of python-control's describing-function nonlinearities).

:class:`Element` is a :class:`typing.Protocol`: :class:`~higsym.FractionalHIGS` (and the HIGS),
:class:`~higsym.GeneralizedHIGS` (architecture a) and :class:`~higsym.ParallelHIGS`
(architecture b) all have

* ``hosidf(n, omega, dps=None)`` and ``describing_function(omega, dps=None)`` (conventions of
  docs/conventions.md, float64 or mpmath);
* ``parameters``: a ``dict`` of the parameters as given (the effective ones included);
* ``frequency_response(omega, n=1)``: a :class:`~higsym.response.HosidfResponse` with
  ``.plot()``, ``.to_table()`` and ``.to_frd()``;
* ``simulate(t, e, method="periodic", variant="paper", periods=1)``: the time-domain output
  for a sampled input (a :class:`~higsym.timedomain.simulator.Simulation`);
* ``simulated_harmonics(omega, n_max, ...)``: ``N_n`` from the simulated periodic steady
  state (route 3, a :class:`~higsym.timedomain.simulator.SimulatedHarmonics`);
* a readable ``repr``.

Tables, sweeps, plots, the loop and the CLI take any element through it.

Examples
--------
>>> from higsym import HIGS, GeneralizedHIGS, ParallelHIGS
>>> all(isinstance(m, Element) for m in (HIGS(), GeneralizedHIGS(0.5), ParallelHIGS(0.5)))
True
>>> GeneralizedHIGS(0.5).parameters["omega_h_tuned"]
True
"""

from __future__ import annotations

from typing import Any, Protocol, runtime_checkable

import numpy as np

from ._mp import phasor


@runtime_checkable
class Element(Protocol):
    """What every element of higsym provides (module docstring).

    Examples
    --------
    >>> from higsym import HIGS, GeneralizedHIGS, ParallelHIGS
    >>> all(isinstance(m, Element) for m in (HIGS(), GeneralizedHIGS(alpha=0.5), ParallelHIGS(beta=0.5)))
    True
    """

    @property
    def parameters(self) -> dict: ...

    def hosidf(self, n: Any, omega: Any, dps: int | None = None): ...

    def describing_function(self, omega: Any, dps: int | None = None): ...

    def frequency_response(self, omega: Any, n: Any = 1): ...

    def simulate(self, t, e, method: str = "periodic", variant: str = "paper", periods: int = 1): ...

    def simulated_harmonics(self, omega: float, n_max: int, **options): ...


class FrequencyResponseMixin:
    """``frequency_response`` for every element class (they inherit it).

    Examples
    --------
    >>> from higsym import ParallelHIGS
    >>> r = ParallelHIGS(beta=0.5).frequency_response([1.0, 10.0], n=[1, 3])
    >>> r.N.shape, r.n.tolist()
    ((2, 2), [1, 3])
    """

    def frequency_response(self, omega: Any, n: Any = 1):
        """``N_n(omega)`` as a :class:`~higsym.response.HosidfResponse`: ``.plot()``, ``.to_table()``, ``.to_frd()``."""
        from .response import frequency_response

        return frequency_response(self, omega, n)


def hosidf_grid(element, ns, omegas, dps: int | None = None) -> np.ndarray:
    """``N[i, j] = N_{ns[i]}(omegas[j])`` of any element: complex float64, or ``mpc`` objects with ``dps``.

    For a :class:`~higsym.FractionalHIGS` and odd ``ns`` in arithmetic progression (harmonic
    tables, sweeps over n) by the recurrence :func:`higsym.harmonics.harmonic_range`; otherwise
    the element's own ``hosidf``, broadcast over the grid (float64) or one frequency at a time.

    Examples
    --------
    >>> from higsym import HIGS
    >>> N = hosidf_grid(HIGS(), np.array([1, 3, 5]), [1.0, 2.0])
    >>> N.shape, bool(abs(N[0, 1] - HIGS().describing_function(2.0)) < 1e-15)
    ((3, 2), True)
    """
    from .harmonics import harmonic_range, is_odd_progression

    ns = np.asarray(ns)
    if hasattr(element, "float_params") and is_odd_progression(ns):
        p = element.parameters
        a, b = harmonic_range(p["alpha"], p["omega_h"], p["k_h"], ns,
                              list(omegas) if dps else [float(w) for w in omegas], dps=dps)
        return phasor(a, b, dps)
    if dps is None:
        return np.asarray(element.hosidf(ns[:, None], np.asarray([float(w) for w in omegas])[None, :]), dtype=complex)
    return np.stack([np.asarray(element.hosidf(ns, w, dps=dps), dtype=object) for w in omegas], axis=1)


def simulated_harmonics(element: Element, omega: float, n_max: int, **options):
    """``N_n``, ``n = 1..n_max``, of any element from its simulated periodic steady state (route 3).

    The element's own :meth:`Element.simulated_harmonics`; the options are its options
    (``samples``, ``periods``, ``variant`` for the fractional-order HIGS;
    ``samples_per_period``, ``settle``, ``variant`` for the architectures).

    Examples
    --------
    >>> from higsym import GeneralizedHIGS
    >>> H = GeneralizedHIGS(0.68)
    >>> r = simulated_harmonics(H, 100.0, 3, samples_per_period=1024)
    >>> N1 = H.describing_function(100.0)
    >>> bool(abs(r.N[0] - N1) < 1e-4 * abs(N1))
    True
    """
    if not isinstance(element, Element):
        raise TypeError(f"element must be a FractionalHIGS, GeneralizedHIGS or ParallelHIGS; "
                        f"got {type(element).__name__}")
    return element.simulated_harmonics(omega, n_max, **options)


__all__ = ["Element", "FrequencyResponseMixin", "hosidf_grid", "simulated_harmonics"]
