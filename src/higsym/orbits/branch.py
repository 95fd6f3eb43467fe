"""A branch of periodic orbits followed in frequency (:class:`Branch`) and its events (:class:`BranchEvent`).
"""

from __future__ import annotations

import csv
import io
import math
from dataclasses import dataclass, field

import numpy as np

from .._io import atomic_write
from .._plotting import new_axes

#: kinds of :class:`BranchEvent`
EVENT_KINDS = ("fold", "pitchfork", "branch point", "period doubling", "torus", "switching", "end")
#: why :func:`continue_orbit` stopped (:attr:`Branch.stop_reason`); all but the first stop short of ``omega_stop``
STOP_REASONS = ("reached omega_stop", "left the interval at the start", "max_points", "corrector failed")


class ContinuationWarning(RuntimeWarning):
    """:func:`continue_orbit` stopped short of ``omega_stop`` (:attr:`Branch.stop_reason` says why).

    Examples
    --------
    >>> issubclass(ContinuationWarning, RuntimeWarning)
    True
    """


# --- the branch -------------------------------------------------------------------------------------------

@dataclass
class BranchEvent:
    """A bifurcation (or a change of the switching structure, or the branch's end) found along a branch.

    ``kind``: one of :data:`EVENT_KINDS`; ``omega``: where it was located (to ``tolerance``
    relative, the bracket's width); ``multiplier``: the crossing multiplier there (``nan`` for
    ``"switching"``/``"end"``); ``detail``: a sentence (switches per period either side, the
    bracket, the reason a branch ended).

    Examples
    --------
    >>> BranchEvent("fold", 1.5, 1.0 + 0j, 1e-4, "").kind
    'fold'
    """

    kind: str
    omega: float
    multiplier: complex
    tolerance: float
    detail: str


@dataclass
class Branch:
    """:func:`continue_orbit`: the points of a branch of periodic orbits in ``omega``.

    ``omega[i]``, ``orbits[i]`` (:class:`~higsym.orbit.PeriodicOrbit`), ``s[i]`` (scaled
    arclength), ``d_omega[i]`` (the tangent's ``omega`` component: its sign change is a fold),
    ``switches[i]`` (switches per period), ``multipliers[i]`` (every multiplier of the period map,
    largest first; empty without ``stability``), ``verdicts[i]``; ``events``: the
    :class:`BranchEvent` list, located; ``symmetric``: whether the branch is half-wave symmetric;
    ``stop_reason``: why the continuation stopped, one of :data:`STOP_REASONS` (``"reached
    omega_stop"``, or short of it: ``"left the interval at the start"`` for a branch that folded
    back past its start, ``"max_points"``, ``"corrector failed"`` at ``ds_min``), with
    ``stop_detail`` a sentence. The ``repr`` is a summary (points, ranges, verdict counts, events,
    the stop).

    Examples
    --------
    >>> b = Branch(symmetric=True)
    >>> b.to_rows(), b
    ([], Branch(symmetric=True, no points))
    """

    symmetric: bool
    omega: np.ndarray = field(default_factory=lambda: np.zeros(0))
    orbits: list = field(default_factory=list, repr=False)
    s: np.ndarray = field(default_factory=lambda: np.zeros(0), repr=False)
    d_omega: np.ndarray = field(default_factory=lambda: np.zeros(0), repr=False)
    switches: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=int))
    multipliers: list = field(default_factory=list, repr=False)
    verdicts: list = field(default_factory=list)
    events: list = field(default_factory=list)
    iterations: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=int), repr=False)
    seconds: float = 0.0
    stop_reason: str = ""
    stop_detail: str = ""

    def __repr__(self) -> str:
        if not len(self.omega):
            return f"Branch(symmetric={self.symmetric}, no points)"
        counts = {v: self.verdicts.count(v) for v in dict.fromkeys(self.verdicts)}
        big = self.largest()
        lines = [f"Branch(symmetric={self.symmetric}, {len(self.omega)} points, omega {float(self.omega[0]):.6g} to "
                 f"{float(self.omega[-1]):.6g} rad/s (range {float(np.min(self.omega)):.6g} to "
                 f"{float(np.max(self.omega)):.6g}),",
                 f"  switches per period {int(np.min(self.switches))} to {int(np.max(self.switches))}, verdicts "
                 + ", ".join(f"{k} {n}" for k, n in counts.items())
                 + (f", largest |mu| {np.nanmin(big):.4g} to {np.nanmax(big):.4g}" if np.any(np.isfinite(big)) else ""),
                 f"  {len(self.events)} events" + (": " if self.events else "")
                 + ", ".join(f"{e.kind} at {e.omega:.6g}" for e in self.events[:6])
                 + (f", ... {len(self.events) - 6} more" if len(self.events) > 6 else ""),
                 f"  stopped: {self.stop_reason or 'not recorded'}"
                 + (f" ({self.stop_detail})" if self.stop_detail else "") + f"; {self.seconds:.3g} s)"]
        return "\n".join(lines)

    def S(self, n: int = 1) -> np.ndarray:
        """``S_n`` (``n >= 1``; the mean ``S_0`` is :meth:`mean`) at every point (docs/conventions.md)."""
        return np.array([complex(o.hosidf("e", n)) for o in self.orbits])

    def mean(self) -> np.ndarray:
        """``S_0``, the mean of ``e`` over the amplitude, at every point."""
        return np.array([o.mean("e") for o in self.orbits])

    def largest(self) -> np.ndarray:
        """The largest multiplier magnitude at every point (NaN without stability)."""
        return np.array([float(np.max(np.abs(m))) if len(m) else math.nan for m in self.multipliers])

    def to_rows(self) -> list[dict]:
        """One dict per point (``omega``, ``|S_1|``, ``S_0``, switches, verdict, largest ``|mu|``), then the events."""
        rows = [dict(kind="point", omega=float(w), S1=float(abs(self.orbits[i].hosidf("e", 1))),
                     S0=float(self.orbits[i].mean("e")), switches=int(self.switches[i]), verdict=self.verdicts[i],
                     largest_multiplier=float(self.largest()[i]), d_omega_ds=float(self.d_omega[i]))
                for i, w in enumerate(self.omega)]
        rows += [dict(kind=e.kind, omega=e.omega, multiplier=str(complex(e.multiplier)), tolerance=e.tolerance,
                      detail=e.detail) for e in self.events]
        return rows

    def to_dataframe(self):
        """The points and events as a pandas DataFrame (:meth:`to_rows`)."""
        import pandas as pd

        return pd.DataFrame(self.to_rows())

    def write(self, path) -> None:
        """The points and events as CSV (``.csv``: every key of :meth:`to_rows` a column, empty where a row
        lacks it; the standard library's ``csv``) or JSON (``.json``), written atomically.

        Examples
        --------
        >>> import os, tempfile
        >>> path = os.path.join(tempfile.mkdtemp(), "branch.csv")
        >>> Branch(symmetric=True).write(path)
        >>> open(path).read()
        ''
        """
        import json

        path = str(path)
        if path.endswith(".json"):
            atomic_write(path, json.dumps(self.to_rows(), indent=1))
        elif path.endswith(".csv"):
            rows = self.to_rows()
            columns = list(dict.fromkeys(k for row in rows for k in row))
            text = io.StringIO()
            if rows:
                writer = csv.DictWriter(text, fieldnames=columns, lineterminator="\n")
                writer.writeheader()
                writer.writerows(rows)
            atomic_write(path, text.getvalue())
        else:
            raise ValueError(f"path must end in .csv or .json; got {path!r}")

    def plot(self, ax=None) -> np.ndarray:
        """``|S_1|`` and the mean ``S_0`` against ``omega`` (stable points filled), the largest ``|mu|`` below,
        the events marked (2 Axes)."""
        a0, a1 = axes = new_axes(ax, 2, figsize=(6.4, 5), sharex=True)
        S1 = np.abs(self.S(1)) if self.orbits else np.zeros(0)
        a0.plot(self.omega, S1, color="C0", lw=1, label=r"$|S_1|$")
        stable = np.array([v == "attracting" for v in self.verdicts], dtype=bool)
        if stable.size and any(len(m) for m in self.multipliers):  # only where the multipliers were computed
            a0.plot(self.omega[stable], S1[stable], "o", color="C0", ms=3, label="attracting")
            a0.plot(self.omega[~stable], S1[~stable], "o", mfc="none", color="C3", ms=3, label="not attracting")
        if not self.symmetric:
            a0.plot(self.omega, np.abs(self.mean()), color="C2", lw=1, label=r"$|S_0|$")
        a1.plot(self.omega, self.largest(), color="C1", marker=".", lw=1)
        a1.axhline(1.0, color="0.6", lw=0.8, ls="--")
        for j, e in enumerate(self.events):
            for a in axes:
                a.axvline(e.omega, color=f"C{4 + j % 5}", lw=0.8, ls=":", label=e.kind if a is a0 else None)
        a0.set_ylabel(r"$|S_n|$")
        a1.set_ylabel(r"largest $|\mu|$")
        a1.set_xlabel(r"$\omega$ (rad/s)")
        a0.legend(fontsize=7)
        return axes


__all__ = ["EVENT_KINDS", "STOP_REASONS", "ContinuationWarning", "BranchEvent", "Branch"]
