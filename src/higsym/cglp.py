"""Constant-in-gain lead-in-phase elements (CgLp): a nonlinear lag in series with a linear lead.

A CgLp (Saikumar, Sinha, HosseinNia 2019; docs/reset.md) is a lag whose describing function lags
less than its linear counterpart, followed by the lead ``L(s) = (1 + s/omega_a)/(1 + s/omega_f)``
whose zero undoes the lag's gain slope: between the corners the gain is (nearly) constant and the
phase leads. Two lags are built here, through the element contract (:class:`CgLp`):

* **reset CgLp** (:func:`reset_cglp`): the GFORE ``k/(s + omega_r)`` with reset ratio ``gamma_r``
  (:class:`higsym.reset.GFORE`, ``k = omega_r``: unit gain at low frequency);
* **HIGS CgLp** (:func:`higs_cglp`, the paper's future work): the generalized HIGS of architecture a
  (:class:`higsym.GeneralizedHIGS`, the fractional-order HIGS of order ``alpha`` and the filter
  ``(1 + s/omega_r)**-(1-alpha)``, cut-off tuned), whose output has no jump.

Design relations (derived from the closed forms; docs/reset.md). With ``N_1^lag`` the lag's
describing function at the design frequency ``omega_c``:

* the lead zero is set for unit gain at ``omega_c``:
  ``|N_1^lag(omega_c)|*|1 + j*omega_c/omega_a|/|1 + j*omega_c/omega_f| = 1``, i.e.
  ``omega_a = omega_c/sqrt(q**2 - 1)``, ``q = |1 + j*omega_c/omega_f|/|N_1^lag(omega_c)|`` (needs ``q > 1``);
* the phase lead at ``omega_c`` is ``angle(N_1^lag) + atan(omega_c/omega_a) - atan(omega_c/omega_f)``;
  for the GFORE far inside the band (``omega_r << omega << omega_f``) it tends to the literature's
  ``atan(Theta_inf)``, ``Theta_inf = 4*(1 - gamma_r)/(pi*(1 + gamma_r))`` (:func:`reset_phase_lead`,
  inverse :func:`reset_ratio_for_lead`), and the lead zero to ``omega_r*sqrt(1 + Theta_inf**2)``
  (the literature's correction factor ``omega_r_alpha = omega_r/sqrt(1 + Theta_inf**2)``);
* for the HIGS CgLp the lead far inside the band tends to ``90 deg + angle(N_1^HIGS)``: 0 at
  ``alpha = 0`` (linear) up to ``51.85`` degrees at ``alpha = 1`` (the HIGS' ``-38.15`` degrees);
  no ``alpha`` gives more.

:func:`cglp_table` tabulates both against ``alpha`` (lead at ``omega_c``, gain flatness over the
band, ``|N_3|/|N_1|``, the output's largest jump); :func:`pid_comparison` puts them and the reset
integrators into the paper's PID loop (:func:`higsym.loop.pid_loop`).
"""

from __future__ import annotations

import copy
import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from scipy.linalg import expm

from . import _params
from ._io import atomic_write
from ._plotting import new_axes
from .architectures import GeneralizedHIGS
from .element import (
    ElementBase,
    Sector,
    check_element,
    joined_memories,
    joined_periodic_past,
    joined_state,
    load_joined_state,
)
from .linear import control
from .loop import Loop, pid_loop
from .periodic import FilteredPeriodicMap
from .reset import GFORE, CleggIntegrator, ResetElement, check_reset_ratio
from .timedomain import _kernels, blocks
from .timedomain.filters import StreamingLowPass


def check_lead(omega_a: Any, omega_f: Any) -> tuple[float, float]:
    """``(omega_a, omega_f)`` as floats: positive, finite corners with the pole above the zero.

    Examples
    --------
    >>> check_lead(1.0, 10.0)
    (1.0, 10.0)
    >>> check_lead(10.0, 1.0)
    Traceback (most recent call last):
    ...
    ValueError: omega_f (the lead's pole) must be above omega_a, omega_a < omega_f < inf; got omega_f=1.0, omega_a=10.0
    """
    a = _params.check_positive_scalar("omega_a", omega_a)
    f = _params.check_positive_scalar("omega_f", omega_f)
    if not f > a:
        raise ValueError(f"omega_f (the lead's pole) must be above omega_a, omega_a < omega_f < inf; "
                         f"got omega_f={omega_f!r}, omega_a={omega_a!r}")
    return a, f


def lead_response(omega: Any, omega_a: float, omega_f: float) -> np.ndarray:
    """``L(j*omega) = (1 + j*omega/omega_a)/(1 + j*omega/omega_f)``.

    Examples
    --------
    >>> complex(lead_response(1.0, 1.0, 1e300))
    (1+1j)
    """
    w = np.asarray(omega, dtype=float)
    return (1 + 1j * w / omega_a) / (1 + 1j * w / omega_f)


class _ResetLeadRunner:
    """A reset core and the lead, exact for an input linear between samples: the state ``(x, z)``
    with ``dx/dt = -omega_r*x + v``, ``dz/dt = omega_f*(k*x - z)`` flows by the matrix exponential of the
    system augmented with the input's value and slope; at a zero crossing ``x -> gamma_r*x``.
    The output is ``a*k*x + (1 - a)*z``, ``a = omega_f/omega_a`` (the lead's high-frequency gain). ``amend``
    takes a step that reset again from the reset with another input at its end (the loop's, once it has
    split its own step at the output's jump: :meth:`higsym.loop.Loop.simulate`)."""

    passed = 0.0
    mode = 1

    def __init__(self, core: ResetElement, omega_a: float, omega_f: float, h: float, x: float, z: float):
        self.omega_r, self.gamma_r, self.k = core.float_parameters
        self.wf, self.a, self.h = omega_f, omega_f / omega_a, h
        self.A = np.array([[-self.omega_r, 0, 1, 0], [omega_f * self.k, -omega_f, 0, 0], [0, 0, 0, 1], [0, 0, 0, 0.0]])
        self.full = expm(self.A * h)
        self.x, self.z, self.v, self.jumps = float(x), float(z), None, []

    def _flow(self, x, z, a, b, dt, E=None):
        E = expm(self.A * dt) if E is None else E
        s = (b - a) / dt if dt else 0.0
        out = E @ np.array([x, z, a, s])
        return float(out[0]), float(out[1])

    def _out(self) -> float:
        return self.a * self.k * self.x + (1 - self.a) * self.z

    def step(self, v: float) -> float:
        self.jumps = []
        a, b = self.v, float(v)
        if a is not None:
            if a * b < 0 or (b == 0 and a != 0):
                theta = a / (a - b)
                x, z = self._flow(self.x, self.z, a, 0.0, theta * self.h)
                after = self.gamma_r * x
                self.jumps = [(theta, self.a * self.k * (after - x))]
                self._reset = (after, z)
                self.x, self.z = self._flow(after, z, 0.0, b, (1 - theta) * self.h)
            else:
                self.x, self.z = self._flow(self.x, self.z, a, b, self.h, self.full)
        self.v = b
        return self._out()

    def amend(self, v: float) -> float:
        if self.jumps:  # the state just after the reset flows on to the new input
            after, z = self._reset
            self.x, self.z = self._flow(after, z, 0.0, float(v), (1 - self.jumps[0][0]) * self.h)
            self.v = float(v)
        return self._out()

    def state(self) -> dict:
        return {"x": self.x, "lead": self.z}

    def state_vector(self) -> np.ndarray:
        """``(x, z, v)``: the reset state, the lead's and the input at the last sample (``v`` NaN before the first)."""
        return np.array([self.x, self.z, math.nan if self.v is None else self.v])

    def load_state(self, vector) -> None:
        """Set ``(x, z, v)`` (:meth:`state_vector`)."""
        v = np.asarray(vector, dtype=float)
        if v.shape != (3,):
            raise ValueError(f"vector must hold 3 numbers (x, z, v of the reset lead runner); got shape {v.shape}")
        self.x, self.z, self.v = float(v[0]), float(v[1]), None if math.isnan(v[2]) else float(v[2])

    def copy(self) -> "_ResetLeadRunner":
        """An independent runner in the same state."""
        new = copy.copy(self)
        new.jumps = list(self.jumps)
        return new


class _LeadRunner:
    """Any core's runner followed by the lead ``a*w + (1 - a)*LP(w)`` (``LP = 1/(1 + s/omega_f)``,
    exact for ``w`` linear between samples: second order in the step where ``w`` is smooth)."""

    def __init__(self, core_runner, omega_a: float, omega_f: float, h: float, steps: int, memory: str, z: float):
        self.core = core_runner
        self.a = omega_f / omega_a
        self.lp = StreamingLowPass(1.0, omega_f, h, steps, memory=memory, y0=z)
        if getattr(core_runner, "passed", 0.0):
            raise ValueError("an impulse reaches the CgLp's lead through its core (give the core a pole)")
        self.passed = 0.0

    @property
    def mode(self) -> int:
        return self.core.mode

    def step(self, v: float) -> float:
        w = self.core.step(v)
        return self.a * w + (1 - self.a) * self.lp.push(w)

    def run_loop(self, feed):
        inner = getattr(self.core, "kernel_block", None)
        if not _kernels.ENABLED or inner is None or inner() is None:
            return None

        def make():
            b = inner()
            b.set_lead(self.a, self.lp)
            return b

        return blocks.drive(make, feed, first=self if self.core.j == 0 else None)

    def state(self) -> dict:
        state = dict(self.core.state())
        state["lead"] = self.lp.y
        return state

    def state_vector(self) -> np.ndarray:
        """The core's state, the lead's (``y``, ``x``), then the core's memories'
        (:func:`~higsym.element.joined_state`)."""
        return joined_state((self.core, self.lp))

    def load_state(self, vector) -> None:
        """Set the core's and the lead's states."""
        load_joined_state((self.core, self.lp), vector)

    def copy(self) -> "_LeadRunner":
        """An independent runner in the same state."""
        new = copy.copy(self)
        new.core, new.lp = self.core.copy(), self.lp.copy()
        return new

    def memories(self) -> tuple:
        """The core's compressed fractional memories."""
        return joined_memories((self.core, self.lp))

    def set_periodic_past(self, records: list) -> list:
        """The core's memories set to their inputs' infinite periodic past."""
        return joined_periodic_past((self.core, self.lp), records)


class CgLp(ElementBase):
    """A lag element in series with the lead ``(1 + s/omega_a)/(1 + s/omega_f)``: ``N_n = N_n^lag*L(j*n*omega)``.

    Parameters
    ----------
    lag : Element
        The lag (a :class:`~higsym.reset.GFORE`, a :class:`~higsym.GeneralizedHIGS`, any element).
    omega_a : real
        The lead's zero, ``0 < omega_a < omega_f``.
    omega_f : real
        The lead's pole, ``omega_a < omega_f < inf``.

    Examples
    --------
    >>> C = CgLp(GFORE(10.0, 0.0, 10.0), 16.0, 1e4)
    >>> N = complex(C.describing_function(100.0))
    >>> bool(abs(N - complex(GFORE(10.0, 0.0, 10.0).describing_function(100.0)) * lead_response(100.0, 16.0, 1e4))
    ...      < 1e-15)
    True
    """

    def __init__(self, lag, omega_a: Any, omega_f: Any):
        self.lag = check_element(lag, "lag")
        self.omega_a, self.omega_f = check_lead(omega_a, omega_f)

    def __repr__(self) -> str:
        return f"CgLp({self.lag!r}, omega_a={self.omega_a:.6g}, omega_f={self.omega_f:.6g})"

    @property
    def parameters(self) -> dict:
        """The lag's parameters and the lead's corners."""
        return {"lag": self.lag.parameters, "omega_a": self.omega_a, "omega_f": self.omega_f}

    @property
    def has_memory(self) -> bool:
        return bool(self.lag.has_memory)

    @property
    def is_reset(self) -> bool:
        """Whether the lag is a reset element (its output, and the CgLp's, jumps)."""
        return isinstance(self.lag, ResetElement)

    def lead(self, omega: Any) -> np.ndarray:
        """The lead's frequency response at ``omega``."""
        return lead_response(omega, self.omega_a, self.omega_f)

    def hosidf(self, n: Any, omega: Any, dps: int | None = None):
        """``N_n^lag(omega)*L(j*n*omega)`` (float64; the lead acts on the n-th harmonic of the lag's output)."""
        if dps is not None:
            raise ValueError("dps: a CgLp evaluates in float64; pass dps=None")
        ns = _params.check_harmonic(n)
        w = _params.check_positive("omega", omega)
        return np.asarray(self.lag.hosidf(ns, w), dtype=complex) * self.lead(np.multiply(ns, w))

    def runner(self, h: float, steps: int, variant: str = "paper", memory: str = "compressed", impulse: float = 0.0,
               state: dict | None = None):
        """The lag's runner and the lead (exact with a reset lag; a first-order-hold lead otherwise)."""
        h = _params.check_step(h)
        state = dict(state or {})
        z = float(state.pop("lead", 0.0))
        if self.is_reset:
            return _ResetLeadRunner(self.lag, self.omega_a, self.omega_f, h, float(state.get("x", 0.0)) + impulse, z)
        core = self.lag.runner(h, steps, variant=variant, memory=memory, impulse=impulse, state=state or None)
        return _LeadRunner(core, self.omega_a, self.omega_f, h, steps, memory, z)

    def periodic(self, omega: float, samples: int, variant: str = "paper") -> FilteredPeriodicMap:
        """The lag's periodic map with the lead applied harmonic by harmonic (exact where the lag's is)."""
        core = self.lag.periodic(omega, samples, variant)
        k = np.arange(int(samples) // 2 + 1)
        after = np.ones(k.size, dtype=complex)
        after[1:] = self.lead(k[1:] * float(omega))
        lp = np.ones(k.size, dtype=complex)
        lp[1:] = 1 / (1 + 1j * k[1:] * float(omega) / self.omega_f)

        def states(index, V, W, t0):
            odd = k[(k % 2 == 1) & (k < k[-1])]
            core_w = W[odd] / after[odd]
            return {"lead": float(2 * np.real((lp[odd] * core_w) @ np.exp(1j * odd * float(omega) * t0)))}

        return FilteredPeriodicMap(core, 1.0, after, np.zeros(k.size), states)

    def sector(self) -> Sector | None:
        """The lag's sector, with the lead counted in the linear loop (``None`` where the lag has none, or has a
        parallel linear branch, which the lead would filter as well)."""
        core = self.lag.sector()
        if core is None or core.parallel is not None:
            return None

        def after(omega, _c=core.after, _s=self):
            return _s.lead(omega) * (_c(omega) if _c is not None else 1.0)

        return Sector(upper=core.upper, after=after)


# --- design relations ---------------------------------------------------------------------------

def reset_phase_lead(gamma_r: Any) -> float:
    """The GFORE-CgLp's phase lead far inside its band, radians: ``atan(4*(1 - gamma_r)/(pi*(1 + gamma_r)))``.

    The limit ``omega_r << omega << omega_f`` of the closed form (``Theta -> Theta_inf``,
    :mod:`higsym.reset`); ``gamma_r = 0`` gives the Clegg integrator's ``atan(4/pi) = 51.85`` degrees.

    Examples
    --------
    >>> round(math.degrees(reset_phase_lead(0.0)), 2), round(math.degrees(reset_phase_lead(1.0)), 2)
    (51.85, 0.0)
    """
    g = check_reset_ratio(gamma_r)
    return math.atan(4 * (1 - g) / (math.pi * (1 + g)))


def reset_ratio_for_lead(phase_lead: Any) -> float:
    """The reset ratio whose asymptotic lead (:func:`reset_phase_lead`) is ``phase_lead`` (radians, ``[0, pi/2)``).

    ``gamma_r = (4 - pi*tan(phi))/(4 + pi*tan(phi))``.

    Examples
    --------
    >>> round(reset_ratio_for_lead(reset_phase_lead(0.3)), 12)
    0.3
    >>> reset_ratio_for_lead(2.0)
    Traceback (most recent call last):
    ...
    ValueError: phase_lead must be in [0, pi/2) radians (0 <= phase_lead < 1.5707963267948966); got 2.0
    """
    phi = _params.check_finite_scalar("phase_lead", phase_lead)
    if not 0 <= phi < math.pi / 2:
        raise ValueError(f"phase_lead must be in [0, pi/2) radians (0 <= phase_lead < {math.pi / 2}); "
                         f"got {phase_lead!r}")
    t = math.pi * math.tan(phi)
    return (4 - t) / (4 + t)


def unit_gain_zero(lag, omega_c: float, omega_f: float) -> float:
    """The lead zero ``omega_a`` for unit describing-function gain at ``omega_c`` (module docstring).

    Raises
    ------
    ValueError
        When the lag's gain at ``omega_c`` is already at or above ``|1 + j*omega_c/omega_f|`` (no lead
        zero gives unit gain).

    Examples
    --------
    >>> wa = unit_gain_zero(GFORE(10.0, 0.0, 10.0), 100.0, 1e4)
    >>> round(abs(complex(CgLp(GFORE(10.0, 0.0, 10.0), wa, 1e4).describing_function(100.0))), 14)
    1.0
    """
    N = abs(complex(np.asarray(lag.describing_function(float(omega_c)))))
    q = abs(1 + 1j * omega_c / omega_f) / N
    if not q > 1:
        raise ValueError(f"omega_c: the lag's gain {N:.6g} at omega_c = {omega_c:g} leaves no lead zero for unit gain "
                         f"(it must be below |1 + j*omega_c/omega_f| = {q * N:.6g}); lower the lag's corner")
    return float(omega_c / math.sqrt(q * q - 1))


def _corners(omega_c: Any, ratio_r: Any, ratio_f: Any) -> tuple[float, float, float]:
    wc = _params.check_positive_scalar("omega_c", omega_c)
    rr = _params.check_positive_scalar("ratio_r", ratio_r)
    rf = _params.check_positive_scalar("ratio_f", ratio_f)
    if rr <= 1 or rf <= 1:
        raise ValueError(f"ratio_r and ratio_f must be above 1 (the corners omega_c/ratio_r < omega_c < "
                         f"omega_c*ratio_f); got ratio_r={ratio_r!r}, ratio_f={ratio_f!r}")
    return wc, wc / rr, wc * rf


def reset_cglp(gamma_r: Any, omega_c: Any = 1.0, ratio_r: Any = 10.0, ratio_f: Any = 10.0) -> CgLp:
    """The reset CgLp: GFORE ``(omega_r = omega_c/ratio_r, gamma_r, k = omega_r)``, then the lead with
    ``omega_f = ratio_f*omega_c`` and ``omega_a`` for unit gain at ``omega_c`` (:func:`unit_gain_zero`).

    Parameters
    ----------
    gamma_r : real
        The reset ratio, ``-1 < gamma_r <= 1`` (1: no reset, the linear lag-lead).
    omega_c : real
        The design frequency (the loop's crossover), ``> 0``.
    ratio_r, ratio_f : real
        ``omega_c/omega_r`` and ``omega_f/omega_c``, both ``> 1``.

    Examples
    --------
    >>> C = reset_cglp(0.0, omega_c=100.0)
    >>> N = complex(C.describing_function(100.0))
    >>> round(abs(N), 12), round(math.degrees(np.angle(N)), 2)
    (1.0, 39.06)
    """
    g = check_reset_ratio(gamma_r)
    wc, wr, wf = _corners(omega_c, ratio_r, ratio_f)
    lag = GFORE(wr, g, wr)
    return CgLp(lag, unit_gain_zero(lag, wc, wf), wf)


def higs_cglp(alpha: Any, omega_c: Any = 1.0, ratio_r: Any = 10.0, ratio_f: Any = 10.0) -> CgLp:
    """The HIGS CgLp: :class:`~higsym.GeneralizedHIGS` ``(alpha, k_h = 1, omega_r = omega_c/ratio_r)``
    (cut-off tuned), then the lead with ``omega_f = ratio_f*omega_c`` and ``omega_a`` for unit gain at ``omega_c``.

    Parameters
    ----------
    alpha : real
        The fractional order, ``0 <= alpha <= 1`` (0: the linear lag-lead, no phase lead; 1: the HIGS).
    omega_c, ratio_r, ratio_f : real
        As in :func:`reset_cglp`.

    Examples
    --------
    >>> C = higs_cglp(1.0, omega_c=100.0)
    >>> N = complex(C.describing_function(100.0))
    >>> round(abs(N), 12), round(math.degrees(np.angle(N)), 2)
    (1.0, 40.86)
    """
    a = _params.check_alpha(alpha)
    wc, wr, wf = _corners(omega_c, ratio_r, ratio_f)
    lag = GeneralizedHIGS(a, k_h=1.0, omega_r=wr)
    return CgLp(lag, unit_gain_zero(lag, wc, wf), wf)


def gain_flatness(element, band: tuple[float, float], points: int = 41) -> float:
    """``max |20*log10|N_1(omega)|| `` in dB over ``points`` log-spaced frequencies of ``band``: the
    deviation from the constant unit gain a CgLp aims at.

    Examples
    --------
    >>> bool(gain_flatness(reset_cglp(1.0, 1.0, 100, 100), (0.5, 2.0)) < 0.1)   # linear lag-lead, wide corners
    True
    """
    lo = _params.check_positive_scalar("band[0]", band[0])
    hi = _params.check_positive_scalar("band[1]", band[1])
    if not hi > lo:
        raise ValueError(f"band must be (low, high) with low < high; got {band!r}")
    w = np.geomspace(lo, hi, _params.check_integer("points", points, 2))
    return float(np.max(np.abs(20 * np.log10(np.abs(np.asarray(element.describing_function(w), dtype=complex))))))


def largest_jump(element, omega: float, samples: int = 2048) -> float:
    """The largest jump of the output's periodic steady state for ``sin(omega*t)`` (route 3).

    ``J(M)``, the largest change of the output over one of ``M`` samples per period of the simulated
    steady state, is ``jump + c/M + ...``: a jump stays as the sampling is refined, a continuous output's
    change falls as ``1/M``. Returned: the extrapolation ``max(0, 2*J(2*samples) - J(samples))``.

    Examples
    --------
    >>> bool(largest_jump(reset_cglp(0.0, 1.0), 1.0, 512) > 1), largest_jump(higs_cglp(0.0, 1.0), 1.0, 512) < 1e-3
    (True, True)
    """
    w = _params.check_positive_scalar("omega", omega)
    M = _params.check_integer("samples", samples, 8)

    def change(m):
        t = np.arange(m) * (2 * math.pi / w / m)
        u = element.simulate(t, np.sin(w * t), method="periodic").u
        return float(np.max(np.abs(np.diff(np.concatenate([u, u[:1]])))))

    return max(0.0, 2 * change(2 * M) - change(M))


@dataclass
class Table:
    """Rows of named figures with a title and notes: ``str()`` is a fixed-width table; ``to_csv``, ``to_markdown``.

    Examples
    --------
    >>> t = Table("demo", ["a", "b"], [{"a": 1, "b": 0.5}])
    >>> print(t.to_markdown())
    | a | b |
    | --- | --- |
    | 1 | 0.5 |
    """

    title: str
    columns: list
    rows: list
    notes: list = field(default_factory=list)

    @staticmethod
    def _text(x) -> str:
        if isinstance(x, float):
            return "nan" if math.isnan(x) else ("inf" if math.isinf(x) else f"{x:.4g}")
        return str(x)

    def to_markdown(self) -> str:
        """The rows as a Markdown table."""
        lines = ["| " + " | ".join(self.columns) + " |", "| " + " | ".join("---" for _ in self.columns) + " |"]
        lines += ["| " + " | ".join(self._text(r[c]) for c in self.columns) + " |" for r in self.rows]
        return "\n".join(lines)

    def to_csv(self, path) -> None:
        """Write the rows (full precision) to ``path`` atomically, the title and notes as ``#`` lines."""
        lines = [f"# {self.title}"] + [f"# {n}" for n in self.notes] + [",".join(self.columns)]
        lines += [",".join(repr(r[c]) if isinstance(r[c], float) else str(r[c]) for c in self.columns)
                  for r in self.rows]
        atomic_write(path, "\n".join(lines) + "\n")

    def __str__(self) -> str:
        cells = [self.columns] + [[self._text(r[c]) for c in self.columns] for r in self.rows]
        width = [max(len(row[i]) for row in cells) for i in range(len(self.columns))]
        out = [self.title] + ["  ".join(x.rjust(wd) for x, wd in zip(row, width)) for row in cells]
        return "\n".join(out + self.notes)

    #: the columns :meth:`plot` draws (those of :func:`cglp_table`)
    PLOTTED = ("alpha", "lead_deg", "gamma_r", "higs_N3_over_N1", "reset_N3_over_N1", "higs_jump", "reset_jump")

    def plot(self, ax=None) -> np.ndarray:
        """The figure of :func:`cglp_table`: the lead against ``alpha`` (with the matched ``gamma_r``),
        ``|N_3|/|N_1|`` of both CgLps, and their output's largest jump (three Axes); a table without
        these columns (:attr:`PLOTTED`) is refused.

        Examples
        --------
        >>> axes = cglp_table(alphas=(0.0, 1.0), samples=256).plot()
        >>> axes.shape
        (3,)
        """
        missing = [c for c in self.PLOTTED if c not in self.columns]
        if missing:
            raise ValueError(f"table must have the columns of cglp_table to be plotted; {self.title!r} lacks "
                             f"{', '.join(missing)} (it has {', '.join(self.columns)})")
        a0, a1, a2 = axes = new_axes(ax, 3, figsize=(6.4, 7), sharex=True)
        al = np.array([r["alpha"] for r in self.rows])
        a0.plot(al, [r["lead_deg"] for r in self.rows], "o-", color="C0")
        a0.set_ylabel("phase at $\\omega_c$ (deg)")
        for r in self.rows:
            a0.annotate(f"$\\gamma_r$ = {r['gamma_r']:.2f}", (r["alpha"], r["lead_deg"]), fontsize=7,
                        textcoords="offset points", xytext=(4, -10))
        for name, color, label in (("higs", "C0", "HIGS CgLp"), ("reset", "C3", "reset CgLp (same lead)")):
            a1.plot(al, [r[f"{name}_N3_over_N1"] for r in self.rows], "o-", color=color, label=label)
            a2.plot(al, [r[f"{name}_jump"] for r in self.rows], "o-", color=color, label=label)
        a1.set_ylabel("$|N_3|/|N_1|$ at $\\omega_c$")
        a2.set_ylabel("largest output jump")
        a2.set_xlabel("$\\alpha$")
        a1.legend(fontsize=8)
        return axes


def cglp_table(alphas=(0.0, 0.2, 0.4, 0.6, 0.68, 0.8, 1.0), omega_c: float = 1.0, ratio_r: float = 10.0,
               ratio_f: float = 10.0, band: tuple[float, float] | None = None, samples: int = 1024) -> Table:
    """The HIGS CgLp against ``alpha`` beside the reset CgLp of the same lead at ``omega_c``.

    Per ``alpha``: the HIGS CgLp's phase lead at ``omega_c`` (degrees), its gain flatness over
    ``band`` (default ``(omega_c/3, 3*omega_c)``, dB), ``|N_3|/|N_1|`` at ``omega_c`` and its output's
    largest jump for a unit sine at ``omega_c`` (:func:`largest_jump` with ``samples``); then the reset
    ratio whose reset CgLp (same corners) has the same lead at ``omega_c`` (found by bisection on the
    closed form) with the same three figures.

    Examples
    --------
    >>> t = cglp_table(alphas=(0.0, 1.0), samples=512)
    >>> [round(r["lead_deg"], 2) for r in t.rows]      # alpha = 0: the linear lag-lead's phase at omega_c
    [-5.68, 40.86]
    """
    wc, wr, wf = _corners(omega_c, ratio_r, ratio_f)
    band = (wc / 3, 3 * wc) if band is None else band
    rows = []
    for alpha in alphas:
        H = higs_cglp(alpha, wc, ratio_r, ratio_f)
        lead = float(np.angle(complex(H.describing_function(wc))))
        g = _matching_reset_ratio(lead, wc, ratio_r, ratio_f)
        R = reset_cglp(g, wc, ratio_r, ratio_f)
        row = {"alpha": float(alpha), "lead_deg": math.degrees(lead)}
        for name, C in (("higs", H), ("reset", R)):
            N = np.asarray(C.hosidf([1, 3], wc), dtype=complex)
            row[f"{name}_flatness_db"] = gain_flatness(C, band)
            row[f"{name}_N3_over_N1"] = float(abs(N[1]) / abs(N[0]))
            row[f"{name}_jump"] = largest_jump(C, wc, samples)
        row["gamma_r"] = g
        rows.append(row)
    columns = ["alpha", "lead_deg", "higs_flatness_db", "higs_N3_over_N1", "higs_jump", "gamma_r",
               "reset_flatness_db", "reset_N3_over_N1", "reset_jump"]
    notes = [f"omega_c = {wc:g}, omega_r = omega_c/{ratio_r:g}, omega_f = {ratio_f:g}*omega_c, unit DF gain at "
             f"omega_c; flatness = max |20 log10 |N_1|| over [{band[0]:.4g}, {band[1]:.4g}]; jump = the output's "
             f"largest jump in the simulated steady state for sin(omega_c t) (largest_jump: the change over one "
             f"sample at {samples} and {2 * samples} samples per period, extrapolated)"]
    return Table("CgLp: the HIGS-based lag (alpha) against the reset lag (gamma_r) of the same lead", columns, rows,
                 notes)


def plot_cglp_table(table: Table, ax=None) -> np.ndarray:
    """The figure of :func:`cglp_table`: ``table.plot(ax)`` (:meth:`Table.plot`), as a function.

    Examples
    --------
    >>> axes = plot_cglp_table(cglp_table(alphas=(0.0, 1.0), samples=256))
    >>> axes.shape
    (3,)
    """
    return table.plot(ax=ax)


def _matching_reset_ratio(lead: float, wc: float, ratio_r: float, ratio_f: float) -> float:
    """The reset ratio whose reset CgLp has the phase ``lead`` at ``omega_c``: bisection between the
    ``gamma_r`` of the largest lead (a grid) and 1, where the lead falls as ``gamma_r`` grows; 1 for no lead."""
    if lead <= 0:
        return 1.0

    def phase(g):
        return float(np.angle(complex(reset_cglp(g, wc, ratio_r, ratio_f).describing_function(wc))))

    grid = np.linspace(-0.95, 1.0, 40)  # at finite corners the lead peaks at a negative gamma_r, then falls
    phases = [phase(g) for g in grid]
    lo, hi = float(grid[int(np.argmax(phases))]), 1.0
    if max(phases) < lead:
        raise ValueError(f"no reset ratio in [-0.95, 1] gives the lead {math.degrees(lead):.4g} deg at omega_c "
                         f"(the most is {math.degrees(max(phases)):.4g} deg at gamma_r = {lo:.3g})")
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if phase(mid) > lead else (lo, mid)
    return 0.5 * (lo + hi)


# --- the paper's loop with each of them -------------------------------------------------------

def _control_rate(t: np.ndarray, u: np.ndarray) -> tuple[float, float]:
    """``(peak |du/dt| away from jumps, largest jump)`` of a sampled control signal: an interval whose
    change exceeds 20 times both neighbours' (and 1e-6 of the signal's range) holds a jump."""
    du = np.abs(np.diff(u))
    h = float(t[1] - t[0])
    scale = max(float(np.ptp(u)), 1e-300)
    nb = np.maximum(np.concatenate([[0.0], du[:-1]]), np.concatenate([du[1:], [0.0]]))
    jump = (du > 20 * nb) & (du > 1e-6 * scale)
    jump[0] = False  # the first interval follows the step's own jump at t = 0 (taken in the state)
    rate = float(np.max(du[~jump]) / h) if np.any(~jump) else 0.0
    return rate, float(np.max(du[jump], initial=0.0))


def comparison_loops(omega_c: float = 200 * math.pi, alpha_f: float = 0.68, p_reset: float = 0.5,
                     cglp_alpha: float = 1.0, ratio_r: float = 10.0, ratio_f: float = 10.0) -> dict:
    """The loops of :func:`pid_comparison`, by name: ``{name: (Loop, description)}``.

    The paper's PID of eq. ``Cpid`` (ideal PD, :func:`higsym.loop.pid_loop`) with, in the
    integrator's place, ``"linear"`` (``I = 1/s``, a linear loop), ``"HIGS"`` (``pid_loop(1)``),
    ``"FrHIGS"`` (``pid_loop(alpha_f)``), ``"Clegg"`` (``I`` = the Clegg integrator) and ``"PI+CI"``
    (``I = (1 - p_reset)/s + p_reset*CI``); then the linear PID with a CgLp tuned at ``omega_c``:
    ``"HIGS-CgLp"`` (:func:`higs_cglp` ``(cglp_alpha)``) and the reset CgLp of the same lead at
    ``omega_c``, each as built (the lag element, then its lead). The sequences: ``"HIGS-CgLp"`` and
    ``"reset-CgLp LRL"`` are Lead-Reset-Lag (the PD before the nonlinear lag, which switches on the
    zero crossings of the PD's output; the CgLp's lead, the PI and the low-pass after it: ``u`` stays
    continuous), ``"reset-CgLp RLL"`` is Reset-Lead-Lag (the GFORE on the error, the PD and the CgLp's
    lead after it: its jumps reach ``u`` through their direct feedthrough).

    Examples
    --------
    >>> sorted(comparison_loops())[:3]
    ['Clegg', 'FrHIGS', 'HIGS']
    """
    s = control().tf("s")
    wc = _params.check_positive_scalar("omega_c", omega_c)
    p = _params.check_fraction("p_reset", p_reset)
    K_p, w_d, w_t, w_i = wc**2 / 1.8, wc / 1.8, 1.8 * wc, wc / 10
    lag = K_p / (1 + s / w_t)
    pd = 1 + s / w_d
    plant = 1 / s**2
    loops = {
        "linear": (Loop(plant, 1 / s, pre=pd, post=lag * w_i, parallel=lag), "I = 1/s (the linear PID)"),
        "HIGS": (pid_loop(1.0, omega_c=wc), "I = HIGS*(1 + omega_r/s), eq. I"),
        "FrHIGS": (pid_loop(alpha_f, omega_c=wc), f"I = generalized HIGS (alpha = {alpha_f:g})*(1 + omega_r/s)"),
        "Clegg": (Loop(plant, CleggIntegrator(1.0), pre=pd, post=lag * w_i, parallel=lag), "I = Clegg integrator"),
        "PI+CI": (Loop(plant, CleggIntegrator(p), pre=pd, post=lag * w_i, parallel=lag * (1 + (1 - p) * w_i / s)),
                  f"I = {1 - p:g}/s + {p:g}*CI"),
    }
    H = higs_cglp(cglp_alpha, wc, ratio_r, ratio_f)
    lead_H = float(np.angle(complex(H.describing_function(wc))))
    R = reset_cglp(_matching_reset_ratio(lead_H, wc, ratio_r, ratio_f), wc, ratio_r, ratio_f)
    pi = lag * (1 + w_i / s)
    for name, C, where in (("HIGS-CgLp", H, "lead-HIGS-lag"), ("reset-CgLp LRL", R, "lead-reset-lag")):
        lead = (1 + s / C.omega_a) / (1 + s / C.omega_f)
        loops[name] = (Loop(plant, C.lag, pre=pd, post=lead * pi),
                       f"I = 1/s; {where}: PD, {C.lag!r}, its lead ({C.omega_a:.5g}, {C.omega_f:.5g}), PI and LPF")
    lead = (1 + s / R.omega_a) / (1 + s / R.omega_f)
    loops["reset-CgLp RLL"] = (Loop(plant, R.lag, pre=1.0, post=pd * lead * pi),
                               f"I = 1/s; reset-lead-lag: {R.lag!r}, PD, its lead ({R.omega_a:.5g}, "
                               f"{R.omega_f:.5g}), PI and LPF")
    return loops


def pid_comparison(names=None, t_end: float = 0.05, step: float = 2e-6, frequencies=None, samples: int = 512,
                   tol: float = 1e-3, omega_c: float = 200 * math.pi, **design) -> Table:
    """The paper's PID loop with each integrator and CgLp of :func:`comparison_loops`: one table.

    Per loop: overshoot [%], settling time [s] (2 % band), peak control and peak control rate (the
    largest ``|du/dt|`` away from jumps) and the largest jump of ``u`` after ``t = 0`` (a reset
    element's output through a lead with direct feedthrough) from :meth:`higsym.loop.Loop.step`
    (the step halved from ``step``, up to six times, until the figures change by less than ``tol``:
    ``converged`` and the final step reported; a control signal that jumps inside a step, a reset's jump
    through the lead's direct feedthrough, has its RMS from the samples only to first order in the step,
    so it takes more halvings than the state's second order would), then ``|S_1|`` and ``sigma_2`` at
    ``frequencies`` (default ``omega_c*(1/3, 1, 3)``) from the exact periodic orbits
    (:meth:`higsym.loop.Loop.closed_loop_hosidf`, ``samples`` per period, harmonics up to ``samples/4``);
    ``frequencies=()`` skips them.

    Examples
    --------
    >>> t = pid_comparison(["linear", "Clegg"], t_end=0.01, step=1e-5, frequencies=())
    >>> [round(r["overshoot_pct"], 1) for r in t.rows]
    [60.8, 47.6]
    """
    loops = comparison_loops(omega_c, **design)
    names = list(loops) if names is None else list(names)
    for n in names:
        _params.check_choice("names", n, tuple(loops))
    ws = [omega_c / 3, omega_c, 3 * omega_c] if frequencies is None else [float(w) for w in frequencies]
    rows = []
    for n in names:
        loop, what = loops[n]
        # the PID loop's integral action sets the steady state y = r; six halvings for the RMS of a jumping u
        r = loop.step(t_end, step=step, tol=tol, steady_state=1.0, refinements=6)
        rate, jump = _control_rate(r.t, r.u)
        ref = r.step_refinement
        row = {"loop": n, "overshoot_pct": r.overshoot, "settling_time_s": r.settling_time,
               "peak_control": r.peak_control, "peak_control_rate": rate, "control_jump": jump,
               "step_s": ref["step"], "converged": ref["converged"], "verdict": r.verdict.state}
        if ws:
            ch = loop.closed_loop_hosidf(ws, n_max=samples // 4 - 1, samples=samples, progress=False)
            for j, w in enumerate(ws):
                row[f"S1_{j}"] = float(abs(ch.S[0, j]))
                row[f"sigma2_{j}"] = float(ch.sigma_2[j])
        row["description"] = what
        rows.append(row)
    columns = ["loop", "overshoot_pct", "settling_time_s", "peak_control", "peak_control_rate", "control_jump",
               "step_s", "converged", "verdict"]
    for j in range(len(ws)):
        columns += [f"S1_{j}", f"sigma2_{j}"]
    columns.append("description")
    notes = [f"unit step, t_end = {t_end:g} s, step halved from {step:g} s until the figures change < {tol:g}; "
             + ("" if not ws else "S1_j = |S_1|, sigma2_j = sigma_2 at omega_j = " + ", ".join(f"{w:.5g}" for w in ws)
                + f" rad/s (exact orbits, {samples} samples per period)")]
    return Table("The paper's PID loop (eq. Cpid, unit mass) with each integrator and CgLp", columns, rows, notes)


__all__ = ["CgLp", "Table", "check_lead", "cglp_table", "comparison_loops", "gain_flatness", "higs_cglp",
           "largest_jump", "lead_response", "pid_comparison", "plot_cglp_table", "reset_cglp", "reset_phase_lead",
           "reset_ratio_for_lead", "unit_gain_zero"]
