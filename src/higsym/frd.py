"""Measured linear parts (``control.FrequencyResponseData``, FRD): checked, interpolated, refused for models.

A loop's plant and its linear parts may be measured frequency responses (an FRF from a
shaker test or a closed-loop identification) instead of models. Everything that needs the
parts only at frequencies (the describing-function loop gain, the pseudo-sensitivity, the
circle criterion, the closed-loop HOSIDFs by harmonic balance, which need them at
``k*omega``) works from the data; the time domain needs a model and refuses the data
(:func:`refuse_time_domain`).

Interpolation (:func:`interpolate`): between the data's frequencies the response is taken as
a cubic spline in ``log(omega)`` of ``log|G|`` and of the unwrapped phase (a smooth,
minimum-assumption interpolant that keeps a resonance's shape and a delay's linear phase).

Its error is bounded (:attr:`Interpolated.error`; zero on the data's own frequencies, where the
value is the datum). Samples alone bound nothing between them; the bound rests on one assumption about
the response, stated in terms of the data: between adjacent samples the curvature of ``ln G`` in
``ln(omega)``, ``|d^2 ln G/d(ln omega)^2|``, is at most :data:`CURVATURE_SAFETY` (4) times the
largest second divided difference of the data on the stencils around the interval
(:func:`curvature_bounds`). On an interval of width ``h`` in ``ln(omega)`` with that curvature bound
``K``, the linear interpolant of ``ln G`` is off by at most ``K*t*(h - t)/2`` at the distance ``t``
from its left end, so ``|G - exp(linear)| <= |exp(linear)|*(exp(K*t*(h - t)/2) - 1)``; the bound is
that plus the cubic's distance from the linear interpolant (and a relative :data:`ROUNDING`). A
response the data do not resolve violates the assumption visibly: where the data bend at a sample
by more than :data:`MAX_BEND` (1: the slope of ``ln G`` turning by more than 1 from one interval to
the next, e.g. the phase of a lightly damped resonance falling by most of 180 degrees between two
samples), the bound is ``inf`` on the intervals around it (:attr:`Interpolated.resolved`,
:func:`coarse_near` names the frequency), and every decision taken from the data there says that
the data are too coarse. What no rule on samples can see, a feature that leaves every sample as it
would be without it (a resonance and an anti-resonance of equal damping together between two
samples), is excluded by the assumption, not detected. On resonances of damping 0.005 to 0.5
between the samples of 5, 50 and 333 points per decade the true error is at most 0.43, 0.12 and 0.07
of the bound wherever one is given (``tests/test_frd.py`` asserts it at 5 and 50).

The data's own noise is not in the bound: it enters every answer as it is. Outside
``[omega[0], omega[-1]]`` nothing is extrapolated: a ``ValueError`` names the part, the frequency
asked for and the data's range.

Examples
--------
>>> import control as ct
>>> w = np.logspace(0, 3, 400)
>>> data = ct.frd(1 / (1j * w) ** 2, w)          # a unit mass, measured
>>> r = interpolate(data, np.array([10.0, 12.3456]), "plant")
>>> bool(abs(r.value[1] * (1j * 12.3456) ** 2 - 1) < 1e-6), bool(r.error[0] == 0)
(True, True)
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np


def _control():
    import control as ct

    return ct


def is_frd(part: Any) -> bool:
    """Whether ``part`` is a ``control.FrequencyResponseData``.

    Examples
    --------
    >>> import control as ct
    >>> is_frd(ct.frd([1, 1], [1, 2])), is_frd(ct.tf([1], [1, 1])), is_frd(2.0)
    (True, False, False)
    """
    if isinstance(part, (int, float, complex, np.number, type(None), str)):
        return False
    return isinstance(part, _control().FrequencyResponseData)


def check_frd(part: Any, name: str):
    """``(omega, values)`` of a SISO FRD, checked: increasing positive finite frequencies, finite values.

    Raises
    ------
    ValueError
        For a MIMO FRD, fewer than two frequencies, frequencies that are not positive, finite and
        strictly increasing, or values that are not finite (the part named).

    Examples
    --------
    >>> import control as ct
    >>> w, G = check_frd(ct.frd([1, 0.5], [1, 2]), "plant")
    >>> w.tolist(), G.tolist()
    ([1.0, 2.0], [(1+0j), (0.5+0j)])
    >>> check_frd(ct.frd([1, 0.5], [-1, 2]), "plant")
    Traceback (most recent call last):
    ...
    ValueError: plant (an FRD) must have positive, finite, strictly increasing frequencies; got omega[0] = -1 rad/s
    """
    if part.ninputs != 1 or part.noutputs != 1:
        raise ValueError(f"{name} (an FRD) must be SISO; got {part.ninputs} inputs and {part.noutputs} outputs")
    w = np.asarray(part.omega, dtype=float).ravel()
    G = np.asarray(part.frdata, dtype=complex).reshape(-1)
    if w.size < 2:
        raise ValueError(f"{name} (an FRD) must have at least two frequencies; got {w.size}")
    bad = np.flatnonzero(~np.isfinite(w) | (w <= 0))
    if bad.size:
        raise ValueError(f"{name} (an FRD) must have positive, finite, strictly increasing frequencies; "
                         f"got omega[{bad[0]}] = {w[bad[0]]:g} rad/s")
    step = np.flatnonzero(np.diff(w) <= 0)
    if step.size:
        raise ValueError(f"{name} (an FRD) must have positive, finite, strictly increasing frequencies; got omega["
                         f"{step[0] + 1}] = {w[step[0] + 1]:g} after omega[{step[0]}] = {w[step[0]]:g} rad/s")
    bad = np.flatnonzero(~np.isfinite(G))
    if bad.size:
        raise ValueError(f"{name} (an FRD) must have finite values; got {G[bad[0]]} at omega = {w[bad[0]]:g} rad/s")
    zero = np.flatnonzero(G == 0)
    if zero.size:
        raise ValueError(f"{name} (an FRD) must have non-zero values (its log-magnitude is interpolated); got 0 at "
                         f"omega = {w[zero[0]]:g} rad/s")
    return w, G


@dataclass(frozen=True)
class Interpolated:
    """An FRD's values at requested frequencies: ``value``, the error bound ``error`` (absolute; ``inf``
    where the data do not resolve the response, module docstring), and ``on_grid`` (the frequencies that
    are data points, where ``error`` is 0).

    Examples
    --------
    >>> Interpolated(np.ones(1), np.zeros(1), np.ones(1, bool)).relative_error.tolist()
    [0.0]
    """

    value: np.ndarray
    error: np.ndarray
    on_grid: np.ndarray

    @property
    def relative_error(self) -> np.ndarray:
        """``error/|value|``."""
        return self.error / np.abs(self.value)

    @property
    def resolved(self) -> np.ndarray:
        """Where the error bound holds (finite): the data resolve the response there (module docstring)."""
        return np.isfinite(self.error)


#: frequencies within this relative distance of a data frequency are that data point
ON_GRID = 1e-12
#: the bound's assumption: between adjacent data points ``|d^2 ln G/d(ln omega)^2|`` is at most this factor times
#: the largest second divided difference of the data over the (up to four) stencils around the interval
CURVATURE_SAFETY = 4.0
#: the data resolve the response at a point when its bend, ``|second divided difference|*h**2`` (``h`` the mean
#: spacing in ``ln(omega)``: how much ``ln G``'s slope turns from one interval to the next), is at most this
MAX_BEND = 1.0
#: the relative rounding of the interpolation's own arithmetic (logarithms, exponentials), added to the bound
ROUNDING = 1e-12


def _log_data(w: np.ndarray, G: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(ln omega, ln G)`` with the phase unwrapped (the interpolated quantities)."""
    return np.log(w), np.log(np.abs(G)) + 1j * np.unwrap(np.angle(G))


def curvature_bounds(w: np.ndarray, G: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per interval between adjacent data points: the curvature bound ``K``, whether the data resolve it, the bend.

    ``K[i]`` bounds ``|d^2 ln G/d(ln omega)^2|`` on ``[omega[i], omega[i+1]]`` under the module's
    assumption (:data:`CURVATURE_SAFETY` times the largest second divided difference of
    ``ln G`` on the stencils ``i-1 .. i+2``); ``resolved[i]`` is False where a stencil touching the
    interval bends by more than :data:`MAX_BEND` (a resonance or a phase jump between the samples) or
    where there are fewer than three points; ``bend[j]`` is the bend at each data point (0 at the ends).

    Examples
    --------
    >>> w = np.logspace(0, 2, 11)
    >>> K, ok, bend = curvature_bounds(w, 1 / (1j * w + 1))
    >>> bool(ok.all()), bool(K.max() <= 4 * 0.5)   # |(ln G)''| of 1/(1 + j w) is at most 1/2 in ln(omega)
    (True, True)
    >>> G = 1 / ((1j * w) ** 2 + 0.02j * w * 7.0 + 49.0)   # damping 0.01 at 7 rad/s, between the points
    >>> bool(curvature_bounds(w, G)[1].all())
    False
    """
    lw, f = _log_data(np.asarray(w, dtype=float), np.asarray(G, dtype=complex))
    n = lw.size
    h = np.diff(lw)
    bend = np.zeros(n)
    if n < 3:
        return np.full(n - 1, math.inf), np.zeros(n - 1, bool), bend
    slope = np.diff(f) / h
    second = 2 * np.diff(slope) / (h[:-1] + h[1:])  # at the interior points 1 .. n-2
    mean_h = (h[:-1] + h[1:]) / 2
    bend[1:-1] = np.abs(second) * mean_h**2
    size = np.zeros(n)
    size[1:-1] = np.abs(second)
    K = np.zeros(n - 1)
    resolved = np.ones(n - 1, bool)
    for i in range(n - 1):
        stencils = np.arange(max(i - 1, 1), min(i + 2, n - 2) + 1)
        K[i] = CURVATURE_SAFETY * float(np.max(size[stencils]))
        resolved[i] = bool(np.all(bend[stencils] <= MAX_BEND))
    return K, resolved, bend


def interpolate(part, omega: Any, name: str = "part") -> Interpolated:
    """The FRD ``part`` at the frequencies ``omega`` (rad/s, any shape), with an error bound (module docstring).

    Raises
    ------
    ValueError
        For a frequency outside the data's range (no extrapolation), and the errors of :func:`check_frd`.

    Examples
    --------
    >>> import control as ct
    >>> w = np.logspace(0, 2, 200)
    >>> data = ct.frd(np.exp(-1j * w * 0.01) / (1j * w + 1), w)
    >>> r = interpolate(data, np.array([3.3]))
    >>> exact = np.exp(-0.033j) / (3.3j + 1)
    >>> bool(abs(r.value[0] - exact) <= r.error[0]), bool(r.error[0] < 1e-4 * abs(exact))
    (True, True)
    >>> interpolate(data, np.array([200.0]), "plant")  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    ValueError: plant (an FRD) is known on [1, 100] rad/s; it is needed at 200 rad/s (no extrapolation: ...)
    """
    w, G = check_frd(part, name)
    x = np.asarray(omega, dtype=float)
    shape = x.shape
    x = x.ravel()
    lo, hi = w[0] * (1 - ON_GRID), w[-1] * (1 + ON_GRID)
    out = np.flatnonzero(~np.isfinite(x) | (x < lo) | (x > hi))
    if out.size:
        raise ValueError(f"{name} (an FRD) is known on [{w[0]:.6g}, {w[-1]:.6g}] rad/s; it is needed at "
                         f"{x[out[0]]:.6g} rad/s (no extrapolation: extend the data, or ask for lower frequencies; "
                         f"a harmonic balance needs the parts at k*omega up to samples/2*omega, so a smaller "
                         f"samples=, a multiple of 4 up to 2*{w[-1]:.6g}/omega, answers)")
    from scipy.interpolate import CubicSpline

    lw, f = _log_data(w, G)
    lx = np.log(np.clip(x, w[0], w[-1]))
    if w.size >= 4:
        cubic = CubicSpline(lw, f.real)(lx) + 1j * CubicSpline(lw, f.imag)(lx)
    else:
        cubic = np.interp(lx, lw, f.real) + 1j * np.interp(lx, lw, f.imag)
    linear = np.interp(lx, lw, f.real) + 1j * np.interp(lx, lw, f.imag)
    value = np.exp(cubic)
    # the bound: |ln G - linear| <= K*t*(h - t)/2 on an interval where |(ln G)''| <= K (t, h in ln(omega)), so
    # |G - exp(linear)| <= |exp(linear)|*(exp(that) - 1); the cubic's distance from the linear one is added
    K, resolved, _ = curvature_bounds(w, G)
    i = np.clip(np.searchsorted(lw, lx, side="right") - 1, 0, w.size - 2)
    t = np.clip(lx - lw[i], 0.0, None)
    span = lw[i + 1] - lw[i]
    with np.errstate(over="ignore", invalid="ignore"):
        deviation = np.where(resolved[i], K[i] * t * np.clip(span - t, 0.0, None) / 2, math.inf)
        error = (np.abs(value - np.exp(linear)) + np.abs(np.exp(linear)) * np.expm1(deviation)
                 + ROUNDING * np.abs(value))
    index = np.clip(np.searchsorted(w, x), 0, w.size - 1)
    near = np.minimum(np.abs(w[index] - x), np.abs(w[np.maximum(index - 1, 0)] - x))
    on_grid = near <= ON_GRID * x
    exact = np.where(np.abs(w[index] - x) <= ON_GRID * x, index, np.maximum(index - 1, 0))
    value = np.where(on_grid, G[exact], value)
    error = np.where(on_grid, 0.0, error)
    return Interpolated(value.reshape(shape), error.reshape(shape), on_grid.reshape(shape))


def coarse_near(part, name: str = "part") -> float | None:
    """Where the data resolve the response least (rad/s), or None where they resolve it everywhere.

    The geometric midpoint of the interval, next to the sample with the largest bend, across which
    ``ln G`` changes most: a resonance between two samples is named at their midpoint.

    Examples
    --------
    >>> import control as ct
    >>> w = np.logspace(0, 2, 11)
    >>> coarse_near(ct.frd(1 / (1j * w + 1), w)) is None
    True
    >>> round(coarse_near(ct.frd(1 / ((1j * w) ** 2 + 0.14j * w + 49.0), w)), 2)   # 7 rad/s: between 6.31 and 10
    7.94
    """
    w, G = check_frd(part, name)
    _, resolved, bend = curvature_bounds(w, G)
    if resolved.all():
        return None
    j = int(np.argmax(bend))
    step = np.abs(np.diff(_log_data(w, G)[1]))
    i = j - 1 if j == w.size - 1 or (j > 0 and step[j - 1] >= step[j]) else j
    return float(math.sqrt(w[i] * w[i + 1]))


class ModelNeeded(ValueError):
    """A method that needs a model (the time domain) was called on measured data.

    Examples
    --------
    >>> issubclass(ModelNeeded, ValueError)
    True
    """


def refuse_time_domain(name: str, what: str = "the time domain") -> ModelNeeded:
    """The :class:`ModelNeeded` (a ``ValueError``) a time-domain method raises for a measured part.

    Examples
    --------
    >>> str(refuse_time_domain("plant"))[:60]
    'plant is measured data (a control.FrequencyResponseData): th'
    """
    return ModelNeeded(f"{name} is measured data (a control.FrequencyResponseData): {what} needs a model "
                      "(fit one, e.g. a TransferFunction, or use the frequency-domain methods: loop_gain_df, "
                      "sensitivity_df, circle_criterion, periodic_orbit, closed_loop_hosidf)")


def winding_number(values: np.ndarray) -> int:
    """How often the closed curve ``values`` (complex, in order) winds counter-clockwise around 0.

    Examples
    --------
    >>> winding_number(np.exp(1j * np.linspace(0, 4 * np.pi, 200)))
    2
    """
    z = np.asarray(values, dtype=complex)
    z = np.concatenate([z, z[:1]])
    return int(round(float(np.sum(np.angle(z[1:] / z[:-1]))) / (2 * math.pi)))


__all__ = ["CURVATURE_SAFETY", "MAX_BEND", "ON_GRID", "ROUNDING", "Interpolated", "ModelNeeded", "check_frd",
           "coarse_near", "curvature_bounds", "interpolate", "is_frd", "refuse_time_domain",
           "winding_number"]
