"""Validation and conversion of user parameters (one place for every public entry point).

Invalid input raises ``ValueError`` (or ``TypeError`` for a wrong kind of object) whose
message names the parameter, its value and the allowed range (docs/conventions.md, "Numerics").
"""

from __future__ import annotations

import math
from decimal import Decimal
from fractions import Fraction
from numbers import Integral, Real
from typing import Any

import mpmath
import numpy as np

_SCALAR_TYPES = (Real, str, Decimal, Fraction, mpmath.mpf, np.floating, np.integer)


def _describe(value: Any) -> str:
    """A short, plain rendering of a user's value (numpy scalars as plain numbers)."""
    if isinstance(value, np.generic):
        value = value.item()
    elif isinstance(value, np.ndarray) and value.ndim == 0:
        value = value.item()
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


def _scalar_to_float(name: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, _SCALAR_TYPES):
        raise TypeError(f"{name} must be a real number (int, float, str, Fraction, Decimal or mpmath.mpf); "
                        f"got {_describe(value)} of type {type(value).__name__}")
    try:
        return float(value)
    except (ValueError, OverflowError):
        raise ValueError(f"{name} must be a finite real number; got {_describe(value)}") from None


def as_float_array(name: str, value: Any) -> np.ndarray:
    """``value`` as a float64 array (any shape), type-checked element by element."""
    if isinstance(value, np.ndarray) and value.dtype.kind in "fiu":
        return value.astype(float, copy=False)
    if isinstance(value, (list, tuple, np.ndarray)):
        flat = [_scalar_to_float(name, v) for v in np.asarray(value, dtype=object).ravel()]
        return np.asarray(flat, dtype=float).reshape(np.shape(np.asarray(value, dtype=object)))
    return np.asarray(_scalar_to_float(name, value))


def check_positive(name: str, value: Any) -> np.ndarray:
    """A float64 array of ``value``, which must be positive and finite everywhere."""
    arr = as_float_array(name, value)
    bad = ~(np.isfinite(arr) & (arr > 0))
    if bad.any():
        raise ValueError(f"{name} must be positive and finite (0 < {name} < inf); got {_describe(arr[bad].flat[0])}")
    return arr


def check_alpha(value: Any) -> float:
    """alpha as a float in ``[0, 1]``."""
    return check_fraction("alpha", value)


def check_fraction(name: str, value: Any) -> float:
    """A scalar in ``[0, 1]`` (alpha, beta)."""
    if np.ndim(value) != 0:
        raise TypeError(f"{name} must be a scalar; got {_describe(value)}")
    x = _scalar_to_float(name, value)
    if not (0.0 <= x <= 1.0):
        raise ValueError(f"{name} must be in [0, 1]; got {_describe(value)}")
    return x


def check_positive_scalar(name: str, value: Any) -> float:
    if np.ndim(value) != 0:
        raise TypeError(f"{name} must be a scalar; got {_describe(value)}")
    return float(check_positive(name, value))


def check_harmonic(value: Any) -> np.ndarray:
    """``n`` as an int64 array of positive integers."""
    arr = np.asarray(value, dtype=object) if not isinstance(value, np.ndarray) else value
    flat = arr.ravel() if isinstance(arr, np.ndarray) else [arr]
    out = []
    for v in flat:
        if isinstance(v, bool) or not isinstance(v, (Integral, np.integer)):
            if isinstance(v, (float, np.floating)) and float(v).is_integer() and v >= 1:
                out.append(int(v))
                continue
            raise (ValueError if isinstance(v, Real) else TypeError)(
                f"n must be a positive integer (n >= 1); got {_describe(v)}")
        if v < 1:
            raise ValueError(f"n must be a positive integer (n >= 1); got {_describe(v)}")
        out.append(int(v))
    return np.asarray(out, dtype=np.int64).reshape(np.shape(arr))


#: the largest ``dps``: at 10000 digits gamma takes 0.4 s and a pair (a_n, b_n) 0.9 s on 2 cores
#: (``benchmarks/run.py``), at 20000 already 1.4 s and 3.5 s
MAX_DPS = 10000


class IntegerRequired(TypeError, ValueError):
    """A parameter that must be an integer got another type: a ``ValueError`` as the parameter checks
    promise, and a ``TypeError`` as Python's own conventions have it."""


def check_dps(dps: Any) -> int | None:
    """``None`` (float64) or an int number of decimal digits, ``1 <= dps <= MAX_DPS``."""
    if dps is None:
        return None
    if isinstance(dps, bool) or not isinstance(dps, (Integral, np.integer)):
        raise IntegerRequired(f"dps must be None or an integer in [1, {MAX_DPS}]; got {_describe(dps)}")
    if not (1 <= dps <= MAX_DPS):
        raise ValueError(f"dps must be an integer in [1, {MAX_DPS}]; got {_describe(dps)}")
    return int(dps)


def check_integer(name: str, value: Any, low: int, high: int | None = None, *, high_open: bool = False,
                  multiple_of: int | None = None) -> int:
    """An int ``low <= value <= high`` (``< high`` when ``high_open``), optionally a multiple of ``multiple_of``.

    Booleans and non-integral numbers are refused with an :class:`IntegerRequired` that names the range.
    """
    if high is None:
        allowed = f"an integer >= {low}"
    else:
        allowed = f"an integer in [{low}, {high}{')' if high_open else ']'}"
    if multiple_of is not None:
        allowed += f" and a multiple of {multiple_of}"
    if isinstance(value, bool) or not isinstance(value, (Integral, np.integer)):
        raise IntegerRequired(f"{name} must be {allowed}; got {_describe(value)}")
    v = int(value)
    if v < low or (high is not None and (v >= high if high_open else v > high)) or (multiple_of and v % multiple_of):
        raise ValueError(f"{name} must be {allowed}; got {_describe(value)}")
    return v


def check_choice(name: str, value: Any, choices) -> Any:
    """``value`` if it is one of ``choices``; otherwise a ``ValueError`` that lists them."""
    choices = tuple(choices)
    if not isinstance(value, str) or value not in choices:
        raise ValueError(f"{name} must be one of {', '.join(map(repr, choices))}; got {_describe(value)}")
    return value


#: the two readings of the model (docs/conventions.md, "The model"): the paper's regions as printed,
#: or the projection form
VARIANTS = ("paper", "projection")


def check_variant(variant: Any) -> bool:
    """``True`` for ``"paper"``, ``False`` for ``"projection"``; anything else is refused."""
    return check_choice("variant", variant, VARIANTS) == "paper"


def check_finite_scalar(name: str, value: Any) -> float:
    """A finite real scalar as a float."""
    if np.ndim(value) != 0:
        raise TypeError(f"{name} must be a scalar; got {_describe(value)}")
    x = _scalar_to_float(name, value)
    if not np.isfinite(x):
        raise ValueError(f"{name} must be finite; got {_describe(value)}")
    return x


def check_step(h: Any) -> float:
    """A sampling step: positive and finite."""
    return check_positive_scalar("h", h)


def check_causal(x: Any, h: Any) -> np.ndarray:
    """Finite samples ``x`` on a positive, finite step ``h`` (the causal operators' input)."""
    x = as_float_array("x", x)
    if not np.all(np.isfinite(x)):
        first = int(np.flatnonzero(~np.isfinite(x.ravel()))[0])
        raise ValueError(f"x must be finite; got a non-finite sample at index {first}")
    check_step(h)
    return x


def check_samples(t: Any, x: Any, name: str = "e") -> tuple[np.ndarray, np.ndarray, float]:
    """A uniform, strictly increasing time grid ``t`` and finite samples ``x`` of equal length, with the step."""
    t = np.asarray(t, dtype=float)
    x = np.asarray(x, dtype=float)
    if t.ndim != 1 or t.size < 4:
        raise ValueError(f"t must be a 1-D array of at least 4 samples; got shape {t.shape}")
    if x.shape != t.shape:
        raise ValueError(f"{name} must have the same length as t ({t.size}); got shape {x.shape}")
    if not np.all(np.isfinite(t)):
        raise ValueError("t must be finite; got non-finite samples")
    if not np.all(np.isfinite(x)):
        first = int(np.flatnonzero(~np.isfinite(x))[0])
        raise ValueError(f"{name} must be finite; got non-finite samples at index {first}")
    dt = np.diff(t)
    if not np.all(dt > 0):
        raise ValueError("t must be strictly increasing")
    h = (t[-1] - t[0]) / (t.size - 1)
    if np.max(np.abs(dt - h)) > 1e-9 * h:
        raise ValueError("t must be uniformly spaced for this method")
    return t, x, float(h)


def check_fractional_higs(element: Any, where: str = "element") -> tuple[float, float, float]:
    """The float parameters ``(alpha, omega_h, k_h)`` of a fractional-order HIGS, or a ``TypeError``.

    A fractional-order HIGS is what has ``float_params`` (``higsym.FractionalHIGS`` and the HIGS);
    the generalized architectures are compositions with their own ``simulate``.
    """
    params = getattr(element, "float_params", None)
    if not (isinstance(params, tuple) and len(params) == 3):
        raise TypeError(f"{where} must be a FractionalHIGS (or HIGS); got {type(element).__name__}. The generalized "
                        "architectures have their own .simulate and go through higsym.simulated_harmonics")
    return params


def to_mpf(name: str, value: Any) -> mpmath.mpf:
    """``value`` exactly as given (``"0.68"`` is decimal 0.68): numbers at the current mpmath precision,
    strings and decimals at the precision of their digits when that is higher, so that no digit
    given is rounded away."""
    if isinstance(value, bool) or not isinstance(value, _SCALAR_TYPES):
        raise TypeError(f"{name} must be a real number; got {_describe(value)} of type {type(value).__name__}")
    if isinstance(value, Fraction):
        return mpmath.mpf(value.numerator) / value.denominator
    if isinstance(value, (Decimal, str)):
        text = str(value).strip()
        digits = sum(ch.isdigit() for ch in text.lower().split("e")[0])
        try:
            with mpmath.workdps(max(mpmath.mp.dps, digits + 5)):
                return mpmath.mpf(text)
        except ValueError:
            raise ValueError(f"{name} must be a real number; got {_describe(value)}") from None
    if isinstance(value, (np.floating, np.integer)):
        value = value.item()
    return mpmath.mpf(value)


def to_mpf_array(name: str, value: Any) -> np.ndarray:
    """An object array of :func:`to_mpf` values (0-d for a scalar)."""
    arr = np.asarray(value, dtype=object)
    return np.vectorize(lambda v: to_mpf(name, v), otypes=[object])(arr)


def guard_positive_mp(name: str, arr: np.ndarray) -> None:
    for v in arr.ravel():
        if not (mpmath.isfinite(v) and v > 0):
            raise ValueError(f"{name} must be positive and finite (0 < {name} < inf); got {v}")


def check_model(alpha: Any, omega_h: Any, k_h: Any) -> tuple[float, float, float]:
    """``(alpha, omega_h, k_h)`` validated, as float64: ``0 <= alpha <= 1``, ``omega_h, k_h > 0``."""
    return check_alpha(alpha), check_positive_scalar("omega_h", omega_h), check_positive_scalar("k_h", k_h)


def model_to_mpf(alpha: Any, omega_h: Any, k_h: Any) -> tuple[mpmath.mpf, mpmath.mpf, mpmath.mpf]:
    """``(alpha, omega_h, k_h)`` as mpmath numbers at the current precision, exactly as given."""
    return to_mpf("alpha", alpha), to_mpf("omega_h", omega_h), to_mpf("k_h", k_h)


def finite_or_raise(what: str, arr: np.ndarray) -> np.ndarray:
    """Refuse a float64 result that over- or underflowed instead of returning inf/NaN."""
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{what} is outside the float64 range for these parameters; pass dps=... "
                         f"to compute it with mpmath")
    return arr


def finite_output(element: Any, w: float, t: float, v: float) -> float:
    """``w`` if it is finite, else a ``FloatingPointError`` naming the element, the time and the input.

    Examples
    --------
    >>> finite_output("H", 1.5, 0.0, 1.0)
    1.5
    >>> finite_output("H", float("nan"), 0.25, 1.0)
    Traceback (most recent call last):
    ...
    FloatingPointError: 'H' produced a non-finite output nan at t = 0.25 for the input v = 1.0
    """
    if not math.isfinite(w):
        raise FloatingPointError(f"{element!r} produced a non-finite output {w} at t = {t:.17g} for the input "
                                 f"v = {v!r}")
    return w


# --- work budgets: what an entry point starts without ``force=True`` (the command line's ``--force``) -------

#: the work, in estimated seconds, that an entry point with a command-line twin starts without ``force=True``
#: (``--force``): the same budget for both, so that a request the command refuses is refused from Python too
WORK_BUDGET_S = 120.0


def refuse_work(request: str, reason: str, advice: str, flags: bool = False) -> None:
    """Raise the ``ValueError`` of a request beyond a work budget: what was asked, why it is too much, and how on.

    ``request`` names the parameters and their values, ``reason`` the limit, ``advice`` what to ask for
    instead; the message ends with ``pass force=True to lift the budget`` (``flags``: ``add --force``, the
    command line's spelling).

    Examples
    --------
    >>> refuse_work("n_max = 10001", "about 3e+04 s of work (budget 120 s)", "ask for fewer harmonics")
    Traceback (most recent call last):
    ...
    ValueError: n_max = 10001 is about 3e+04 s of work (budget 120 s); ask for fewer harmonics, or pass force=True ...
    """
    lift = "add --force" if flags else "pass force=True to lift the budget"
    raise ValueError(f"{request} is {reason}; {advice}, or {lift}")


def check_work(seconds: float, request: str, advice: str, force: bool = False, flags: bool = False,
               budget: float = WORK_BUDGET_S) -> float:
    """``seconds``, an estimate of a request's work, unless it exceeds ``budget`` without ``force``
    (then :func:`refuse_work`, before any of the work is done).

    Examples
    --------
    >>> check_work(3.0, "n_max = 11", "ask for fewer harmonics")
    3.0
    >>> check_work(500.0, "n_max = 10001", "ask for fewer harmonics", force=True)
    500.0
    >>> check_work(500.0, "n_max = 10001", "ask for fewer harmonics", flags=True)
    Traceback (most recent call last):
    ...
    ValueError: n_max = 10001 is about 500 s of work (budget 120 s); ask for fewer harmonics, or add --force
    """
    if seconds > budget and not force:
        refuse_work(request, f"about {seconds:.3g} s of work (budget {budget:g} s)", advice, flags)
    return seconds


__all__ = [
    "finite_output",
    "as_float_array", "check_positive", "check_alpha", "check_fraction", "check_positive_scalar",
    "check_harmonic", "check_dps", "check_model", "model_to_mpf", "to_mpf", "to_mpf_array", "guard_positive_mp",
    "finite_or_raise", "check_integer", "check_choice", "VARIANTS", "check_variant", "check_finite_scalar",
    "check_step", "check_causal", "check_samples", "check_fractional_higs",
    "WORK_BUDGET_S", "refuse_work", "check_work",
]


def _flat_values(x: Any) -> list:
    """Every number in nested lists, tuples and arrays (a python-control part's coefficients)."""
    if isinstance(x, (list, tuple)):
        return [v for item in x for v in _flat_values(item)]
    return list(np.ravel(np.asarray(x)))


def check_finite_part(name: str, part: Any) -> None:
    """A loop's linear part (a number, a ``TransferFunction`` or a ``StateSpace``) with finite coefficients.

    Only the coefficients are checked here (what the part is, SISO and proper, is checked where it is
    converted); measured data (an FRD) is checked by :func:`higsym.frd.check_frd`.

    Examples
    --------
    >>> check_finite_part("pre", 2.0)
    >>> check_finite_part("plant", float("nan"))
    Traceback (most recent call last):
    ...
    ValueError: plant must have finite coefficients; got nan
    """
    if np.ndim(part) == 0 and isinstance(part, (int, float, complex, np.number)):
        if not np.isfinite(part):
            raise ValueError(f"{name} must have finite coefficients; got {part!r}")
        return
    fields = ("num", "den") if hasattr(part, "den") else ("A", "B", "C", "D") if hasattr(part, "A") else ()
    for attr in fields:
        values = np.asarray(_flat_values(getattr(part, attr)), dtype=complex)
        if values.size and not np.all(np.isfinite(values)):
            bad = values[~np.isfinite(values)][0]
            where = {"num": "numerator", "den": "denominator"}.get(attr, f"matrix {attr}")
            raise ValueError(f"{name} must have finite coefficients; got {bad.real if bad.imag == 0 else bad} in its "
                             f"{where}")
