"""The circle criterion of a loop and the helpers of loops with measured parts.

:func:`circle_criterion` (a :class:`CircleCriterion`) certifies absolute stability of a
:class:`higsym.loop.Loop` for the element's sector, from the model's parts or worst case over the
interpolation's error bound where parts are measured (FRD); :func:`seen_with_error`,
:func:`measured_samples` and :class:`HarmonicsNotCovered` are what the loop's measured-data
harmonic balance uses. All public names are also importable from :mod:`higsym.loop`.
"""
from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from scipy.optimize import minimize_scalar

from . import _params
from ._plotting import new_axes
from .frd import coarse_near, winding_number
from .linear import control, evaluate, evaluate_with_error


class HarmonicsNotCovered(UserWarning):
    """A measured loop's harmonic balance took fewer harmonics than the default, the data ending below them.

    Examples
    --------
    >>> issubclass(HarmonicsNotCovered, UserWarning)
    True
    """


#: the model's default number of samples per period in the harmonic balance
DEFAULT_SAMPLES = 2048


def measured_samples(loop: Any, omega: float, samples) -> tuple[int, bool, float]:
    """``(samples, chosen, top)``: the harmonic balance's samples per period for the measured loop at ``omega``.

    The balance needs every part at ``k*omega`` for ``k = 1 .. samples/2``; ``top`` is the highest
    frequency every measured part covers. ``samples=None`` takes the largest multiple of 4 up to
    :data:`DEFAULT_SAMPLES` with ``samples/2*omega <= top`` (``chosen`` True); a given ``samples`` is
    checked against ``top``, and either is refused below 64 with the options that answer.

    Examples
    --------
    >>> import warnings
    >>> import control as ct
    >>> from higsym import HIGS
    >>> from higsym.loop import Loop
    >>> s, w = ct.tf("s"), np.logspace(-1, 3, 400)
    >>> loop = Loop(ct.frd((1 / (s * (s + 1)))(1j * w), w), HIGS(1, 2), pre=2.0)
    >>> with warnings.catch_warnings():
    ...     warnings.simplefilter("ignore", HarmonicsNotCovered)  # 2000 < 2048: the data end at 1000 rad/s
    ...     measured_samples(loop, 1.0, None)
    (2000, True, 1000.0)
    """
    tops = [float(np.asarray(getattr(loop, k).omega, dtype=float)[-1]) for k in loop.measured if k != "element"]
    if "element" in loop.measured:
        tops.append(float(np.asarray(loop.linear_element.omega, dtype=float)[-1]))
    top = min(tops)
    covered = int(math.floor(top / omega * (1 + 1e-12)))  # the harmonics k*omega inside the data
    fits = min(DEFAULT_SAMPLES, 4 * (covered // 2))
    if samples is None:
        if fits < 64:
            raise ValueError(f"the data reach {top:.6g} rad/s, harmonic {covered} of omega = {omega:.6g} rad/s; the "
                             f"harmonic balance needs harmonics up to at least 32 (samples >= 64): ask for omega <= "
                             f"{top / 32:.6g} rad/s, or extend the data")
        if fits < DEFAULT_SAMPLES:
            warnings.warn(f"the data reach {top:.6g} rad/s: the harmonic balance at omega = {omega:.6g} rad/s takes "
                          f"samples = {fits}, harmonics up to k = {fits // 2} (the highest covered), instead of "
                          f"{DEFAULT_SAMPLES}; the rest's estimated share is in the result's notes",
                          HarmonicsNotCovered, stacklevel=4)
        return fits, True, top
    samples = _params.check_integer("samples", samples, 64, multiple_of=4)
    if samples // 2 > covered:
        raise ValueError(f"samples = {samples} needs the parts at k*omega up to {samples // 2}*omega = "
                         f"{samples // 2 * omega:.6g} rad/s, beyond the data (to {top:.6g} rad/s); use samples <= "
                         f"{fits} (a multiple of 4 with samples/2*omega inside the data) or samples=None (chosen "
                         f"from the data)" + ("" if fits >= 64 else f", or omega <= {top / 32:.6g} rad/s"))
    return samples, False, top


def harmonics_bound(loop: Any, omega: float, samples: int) -> str:
    """The interpolation's bound on ``G`` at the balance's harmonics, in words (where the data do not resolve it)."""
    k = np.arange(1, samples // 2 + 1)
    bound = loop.interpolation_error(omega, k)["G"]
    if np.all(np.isfinite(bound)):
        return f"the interpolation's bound on G at those harmonics: at most {float(np.max(bound)):.2g} (relative)"
    unbounded = k[~np.isfinite(bound)] * omega
    near = [x for x in (coarse_near(getattr(loop, name), name) for name in loop.measured if name != "element")
            if x is not None]
    where = f"near {near[0]:.6g} rad/s" if near else f"at {unbounded[0]:.6g} rad/s"
    return (f"the data do not resolve G {where} ({unbounded.size} harmonics from {unbounded[0]:.6g} to "
            f"{unbounded[-1]:.6g} rad/s have no bound on the interpolation): the orbit rests on the spline there")


def uncovered_share(found, samples: int) -> float:
    """The estimated share of the error's RMS above harmonic ``samples/4``: the top octave's.

    ``sqrt(sum |S_n|^2)`` over the odd ``n`` in ``(samples/8, samples/4]`` over that over all odd
    ``n <= samples/4``; if ``|S_n|`` falls at least as ``1/n`` beyond, the harmonics above
    ``samples/4`` (those the data do not cover among them) hold at most that.
    """
    n = np.arange(1, samples // 4 + 1, 2)
    S = np.abs(found.hosidf("e", n))
    total = float(np.sqrt(np.sum(S**2)))
    return float(np.sqrt(np.sum(S[n > samples // 8] ** 2))) / total if total > 0 else 0.0


# --- stability -----------------------------------------------------------------------------------

@dataclass
class CircleCriterion:
    """The circle criterion for the sector ``[0, k]`` of the element's nonlinear core.

    ``certified`` when the linear loop seen by the core, ``G``, is stable and
    ``Re(1 + k*G(j*omega)) > 0`` for every ``omega``; ``margin`` is the minimum of that real
    part (over the grid and ``omega`` to 0 and infinity), at ``worst_omega``. For an infinite
    sector (``k = inf``, e.g. a reset integrator: ``e*u >= 0``) the limit of that condition,
    ``Re(1/k + G) > 0``, i.e. ``Re G >= 0``, is taken in the form ``Re(1/G(j*omega)) > 0`` with a
    margin, i.e. ``Re G >= margin*|G|**2``: ``G`` output strictly passive, which with ``e*u >= 0``
    gives stability; ``margin`` is the minimum of ``Re(1/G)``. A ``G`` of relative degree 2 or more
    sends ``Re(1/G)`` to ``-inf`` as ``omega -> inf`` (its phase passes -90 degrees, no passivity):
    that is never certified, and ``margin`` is then ``Re(1/G)`` at the frequency where ``Re G`` is
    most negative (``worst_omega``, finite: where the curve is deepest in the forbidden half-plane
    ``Re <= 0``), with the reason in ``note``.

    From measured parts (FRD) every value of the criterion is the worst case over the plants within
    the interpolation's error bound (``G_error``, :func:`higsym.frd.interpolate`), on the data's
    frequencies and between them; where the data do not resolve the response the answer is not
    certified, ``too_coarse_near`` names the frequency and ``note`` says so.

    Examples
    --------
    >>> from higsym.loop import Loop
    >>> import control as ct
    >>> from higsym import FractionalHIGS
    >>> s = ct.tf("s")
    >>> c = circle_criterion(Loop(1 / ((s + 1) * (s + 2)), FractionalHIGS(0.7, 1.0, 2.0), pre=3.0))
    >>> c.certified, c.k, round(c.margin, 6)
    (True, 2.0, 0.656854)
    """

    certified: bool
    stable_linear_part: bool
    margin: float
    worst_omega: float
    k: float
    omega: np.ndarray = field(repr=False)
    G: np.ndarray = field(repr=False)
    worst_G: complex = field(default=complex(math.nan, math.nan), repr=False)
    #: where ``stable_linear_part`` comes from: the model's poles, the user's statement, or the data's Nyquist curve
    stability_from: str = "the poles of the model"
    #: what the verdict rests on beyond the margin, in words ("" when nothing): an unbounded criterion, coarse data
    note: str = ""
    #: measured parts: the data frequency (rad/s) near which the data do not resolve the response, else None
    too_coarse_near: float | None = None
    #: measured parts: the bound on ``|G - G_true|`` at ``omega`` (0 on the data's frequencies), else None
    G_error: np.ndarray | None = field(default=None, repr=False)

    def __str__(self) -> str:
        if self.too_coarse_near is not None:
            return f"not certified: {self.note}"
        verdict = "certified" if self.certified else "not certified"
        text = f"{verdict}: margin {self.margin:.4g} at omega = {self.worst_omega:.4g} rad/s"
        if not self.stable_linear_part:
            text += "; the linear part seen by the core is unstable"
        return text + (f"; {self.note}" if self.note else "")

    def decisive_point(self) -> tuple[float, complex]:
        """``(omega, G(j*omega))``: the point of the curve that decides the verdict, to be shown.

        The worst frequency's point, unless that lies at an end of the grid (or beyond) far from
        the origin, the curve running off there (an integrator: ``G -> -c - j*inf`` as
        ``omega -> 0``); then the grid point nearest the origin whose criterion value is within
        5 % of ``max(1, |margin|)`` of the margin.

        Examples
        --------
        >>> from higsym.loop import Loop
        >>> import control as ct
        >>> from higsym import HIGS
        >>> s = ct.tf("s")
        >>> w, G = circle_criterion(Loop(1 / (s * (s + 1)), HIGS(1, 2), pre=2.0)).decisive_point()
        >>> bool(abs(G.real + 1.9) < 0.1 and abs(G) < 20)   # on the asymptote Re G = -2, not at omega = 1e-4
        True
        """
        G, w = self.G, self.omega
        finite = np.isfinite(G)
        interior = w.size and w[0] < self.worst_omega < w[-1]
        near = math.isfinite(abs(self.worst_G)) and abs(self.worst_G) <= 10 * self._scale()
        if interior or near or not finite.any():
            return self.worst_omega, self.worst_G
        value = _criterion(G, self.k)
        close = finite & (value <= self.margin + 0.05 * max(1.0, abs(self.margin)))
        if not close.any():
            return self.worst_omega, self.worst_G
        i = int(np.flatnonzero(close)[np.argmin(np.abs(G[close]))])
        return float(w[i]), complex(G[i])

    def _scale(self) -> float:
        """The size of the picture's decisive region: ``1/k``, or the curve's median modulus for ``k = inf``."""
        if math.isfinite(self.k) and self.k > 0:
            return 1 / self.k
        G = self.G[np.isfinite(self.G)]
        return max(float(np.median(np.abs(G))), 1e-12) if G.size else 1.0

    def view(self) -> tuple[tuple[float, float], tuple[float, float]]:
        """``(xlim, ylim)`` of :meth:`plot`: the forbidden edge ``-1/k``, the origin and the decisive point
        (:meth:`decisive_point`) with a margin around them, or the whole curve if it is not much larger.

        Examples
        --------
        >>> from higsym.loop import pid_loop
        >>> (x0, x1), (y0, y1) = circle_criterion(pid_loop(1.0)).view()
        >>> bool(x0 < -31.4 and y0 < -48.2 and x1 - x0 < 200)   # G(worst) = -31.4 - 48.2j; |G(j 1e-4)| = 6e5
        True
        """
        edge = -1 / self.k if math.isfinite(self.k) else 0.0
        _, Gd = self.decisive_point()
        pts = [complex(edge, 0.0), 0j] + ([Gd] if math.isfinite(abs(Gd)) else [])
        xs, ys = [p.real for p in pts], [p.imag for p in pts]
        span = max(max(xs) - min(xs), max(ys) - min(ys), 2 * self._scale())
        G = self.G[np.isfinite(self.G)]
        if G.size:  # the whole curve (both signs of omega) if it is not much larger than the decisive region
            curve = np.concatenate([G, np.conj(G)])
            cx = (float(curve.real.min()), float(curve.real.max()))
            cy = (float(curve.imag.min()), float(curve.imag.max()))
            if max(cx[1] - cx[0], cy[1] - cy[0]) <= 4 * span:
                xs += list(cx)
                ys += list(cy)
                span = max(max(xs) - min(xs), max(ys) - min(ys))
        half = 0.6 * span  # a square view around the points' box, 20 % margin
        xc, yc = (max(xs) + min(xs)) / 2, (max(ys) + min(ys)) / 2
        return (xc - half, xc + half), (yc - half, yc + half)

    def plot(self, ax=None) -> np.ndarray:
        """Nyquist plot of ``G`` with the forbidden half-plane ``Re(s) <= -1/k`` shaded (one Axes).

        The view (:meth:`view`) is the region that decides the verdict: the forbidden edge, the
        origin and the worst frequency's point (marked), whatever the loop's low-frequency gain;
        the whole curve when it is not much larger. A curve that runs off to infinity (an
        integrator in ``G``) leaves the view along its asymptote.

        Examples
        --------
        >>> from higsym.loop import pid_loop
        >>> axes = circle_criterion(pid_loop(0.68)).plot()
        >>> axes.shape, bool(axes[0].get_xlim()[1] - axes[0].get_xlim()[0] < 100)
        ((1,), True)
        """
        (axis,) = axes = new_axes(ax, 1, figsize=(5, 4.5))
        edge = -1 / self.k if math.isfinite(self.k) else 0.0
        finite = np.isfinite(self.G)
        G = self.G[finite]
        axis.plot(G.real, G.imag, color="C0", label=r"$G(j\omega)$")
        axis.plot(G.real, -G.imag, color="C0", ls=":", lw=0.8)
        (x0, x1), (y0, y1) = self.view()
        wd, Gd = self.decisive_point()
        if math.isfinite(abs(Gd)):
            at = "worst" if wd == self.worst_omega else f"near the worst ({self.worst_omega:.3g})"
            axis.plot([Gd.real], [Gd.imag], "o", color="C3", ms=5, label=rf"{at}: $\omega = {wd:.3g}$")
        label = (rf"forbidden: Re $\leq -1/k$, $k = {self.k:g}$" if math.isfinite(self.k)
                 else r"forbidden: Re $\leq 0$ ($k = \infty$)")
        axis.axvspan(min(x0, edge), edge, color="C3", alpha=0.15, label=label)
        axis.set_xlim(x0, x1)
        axis.set_ylim(y0, y1)
        axis.axhline(0, color="k", lw=0.5)
        axis.axvline(0, color="k", lw=0.5)
        axis.set_xlabel(r"Re $G(j\omega)$")
        axis.set_ylabel(r"Im $G(j\omega)$")
        verdict = "certified" if self.certified else "not certified"
        axis.set_title(f"circle criterion: {verdict}, margin {self.margin:.3g}", fontsize=10)
        axis.legend(fontsize=7)
        return axes


def circle_criterion(loop: Any, omega=None, stable: bool | None = None) -> CircleCriterion:
    """Check the circle criterion for the loop's nonlinear core and its sector (the element's ``sector()``).

    The element declares the sector ``[0, k]`` of its nonlinear core and the linear filters
    around it (:class:`higsym.element.Sector`): inside architecture a, the complementary
    filter ``(1 + s/omega_r)**-(1-alpha)`` counts as part of the linear loop; in architecture b
    the core is ``beta*HIGS``, sector ``[0, beta*k_h]``, and the low-pass branch is closed
    around the loop. The criterion is sufficient, not necessary: a loop with an integrator
    behind the element (as the paper's PID loop) has a linear part that is not stable and is
    never certified.

    ``stable``: whether the linear loop seen by the core is stable, stated by the user; ``None``
    (the default) reads it from the model's poles, or, for a loop with measured parts (FRD),
    from the data (:func:`_measured_stability`: the model parts' poles counted, the measured
    parts assumed free of poles in the closed right half-plane but an integrator at the data's
    low end, and no encirclement of the origin by ``1 + pre*P*parallel`` on the data's Nyquist
    curve).
    ``result.stability_from`` says which. For measured parts the grid is the data's (the
    frequencies common to all measured parts) with :data:`BETWEEN` points between each adjacent
    pair, or ``omega`` inside them, and every value of the criterion is the worst case over the
    plants within the interpolation's error bound (:func:`higsym.frd.interpolate`: it holds under
    a stated assumption on the curvature between samples, and is ``inf`` where the data do not
    resolve the response). The verdict then holds for every such plant, or is "not certified: the
    data are too coarse near omega = ..." (``result.too_coarse_near``). Beyond the data's range
    nothing is checked (``result.note`` says so).

    Raises
    ------
    TypeError
        For an element that declares no sector (a linear loop among them).
    ValueError
        For ``omega`` outside a measured part's frequencies.

    Examples
    --------
    >>> from higsym.loop import Loop
    >>> import control as ct
    >>> from higsym import HIGS
    >>> s = ct.tf("s")
    >>> circle_criterion(Loop(1 / (s + 1), HIGS(1, 1))).certified   # Re(1 + 1/(1 + j w)) > 0
    True
    """
    sector = loop.element.sector()
    if sector is None:
        raise TypeError("the circle criterion needs a nonlinear element with a sector (element.sector()); "
                        + ("this loop is linear" if loop.is_linear else f"{loop.element!r} declares none"))
    if stable is not None and not isinstance(stable, (bool, np.bool_)):
        raise TypeError(f"stable must be True, False or None (read it from the model or the data); got {stable!r}")
    if loop.is_measured:
        return _measured_circle_criterion(loop, sector, omega, stable)
    w = np.logspace(-4, 6, 3000) if omega is None else np.asarray(_params.check_positive("omega", omega), float)
    G0 = loop.linear_system_seen_by_element()
    Gs = control().feedback(G0, sector.parallel) if sector.parallel is not None else G0
    k = float(sector.upper)
    infinite = not math.isfinite(k)

    def seen(x):
        x = np.atleast_1d(np.asarray(x, dtype=float))
        G = np.asarray(Gs(1j * x), dtype=complex).reshape(x.shape)
        return G * sector.after(x) if sector.after is not None else G

    def value(G):  # what must stay positive: Re(1 + k*G), or Re(1/G) for an infinite sector
        return _criterion(G, k)

    poles = Gs.poles()
    source = "the poles of the model"
    if stable is None:
        stable = bool(np.all(poles.real < 0)) if poles.size else True
    else:
        stable, source = bool(stable), "stated by the user"
    G = seen(w)
    re = value(G)
    i = int(np.argmin(re))
    margin, worst = float(re[i]), float(w[i])
    if omega is None and 0 < i < w.size - 1:  # refine the minimum between the neighbouring grid points
        best = minimize_scalar(lambda lw: float(value(seen(10.0**lw))[0]), bounds=(np.log10(w[i - 1]),
                               np.log10(w[i + 1])), method="bounded", options={"xatol": 1e-12})
        if best.fun < margin:
            margin, worst = float(best.fun), float(10.0**best.x)
    note = ""
    if infinite:  # the end: Re(1/G) far above the grid, finite for a relative degree of 0 or 1
        top = 1e3 * float(w[-1])
        far, farther = (float(value(seen(x))[0]) for x in (top, 10 * top))
        if farther < 0 and farther <= 10 * far:  # grows without bound (a relative degree of 2 or more)
            margin, worst, note = _unbounded_passivity(lambda x: seen(x), w, omega is None)
            ends = []
        else:
            ends = [(far, math.inf)]
    else:
        ends = [(1 + k * float(np.real(np.asarray(Gs.D).ravel()[0])), math.inf)]
    if stable:  # G(0) is finite only then
        at_zero = complex(np.asarray(Gs(0.0)).ravel()[0]) * (complex(sector.after(np.array([0.0]))[0])
                                                                if sector.after is not None else 1)
        if not note:
            ends.append((float(value(np.array([at_zero]))[0]), 0.0))
    for end_value, at in ends:
        if end_value < margin:
            margin, worst = end_value, at
    if worst == math.inf:
        worst_G = complex(seen(1e3 * float(w[-1]))[0])
    elif worst == 0.0:
        worst_G = at_zero
    else:
        worst_G = complex(seen(worst)[0])
    # strictly positive beyond round-off: a margin of 0 (the Nyquist curve touching -1/k) is not certified
    return CircleCriterion(certified=stable and margin > 1e-9 and not note, stable_linear_part=stable, margin=margin,
                           worst_omega=worst, k=k, omega=w, G=G, worst_G=worst_G, stability_from=source, note=note)


def _criterion(G: np.ndarray, k: float) -> np.ndarray:
    """What the circle criterion needs positive at each frequency: ``1 + k*Re G``, or ``Re(1/G)`` for ``k = inf``."""
    G = np.asarray(G, dtype=complex)
    if math.isfinite(k):
        return 1 + k * np.real(G)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.real(1 / G)


def _unbounded_passivity(seen, w: np.ndarray, refine: bool) -> tuple[float, float, str]:
    """``(margin, worst_omega, note)`` for ``k = inf`` when ``Re(1/G) -> -inf`` (relative degree 2 or more).

    The margin is ``Re(1/G)`` where ``Re G`` is most negative on the grid (refined between its neighbours):
    the point deepest in the forbidden half-plane ``Re <= 0``, a finite frequency.
    """
    G = np.asarray(seen(w), dtype=complex)
    re = np.real(G)
    i = int(np.argmin(re))
    worst = float(w[i])
    if refine and 0 < i < w.size - 1:
        best = minimize_scalar(lambda lw: float(np.real(seen(10.0**lw))[0]), bounds=(np.log10(w[i - 1]),
                               np.log10(w[i + 1])), method="bounded", options={"xatol": 1e-12})
        if best.fun < re[i]:
            worst = float(10.0**best.x)
    Gw = complex(np.asarray(seen(worst)).ravel()[0])
    note = (f"Re(1/G) -> -inf as omega -> inf (G has relative degree 2 or more: not output strictly passive), so the "
            f"infinite sector is never certified; Re G is most negative, {Gw.real:.4g}, at omega = {worst:.4g} rad/s "
            f"(the finite sector [0, k] is certified by the circle criterion at most for k < {-1 / Gw.real:.4g})"
            if Gw.real < 0 else
            "Re(1/G) -> -inf as omega -> inf (G has relative degree 2 or more: not output strictly passive), so the "
            "infinite sector is never certified")
    return float(_criterion(np.array([Gw]), math.inf)[0]), worst, note


def _measured_grid(loop: Any) -> np.ndarray:
    """The frequencies of the first measured part inside every measured part's range."""
    grids = [np.asarray(getattr(loop, k).omega, dtype=float) for k in loop.measured
             if k != "element"] or [np.asarray(loop.linear_element.omega, dtype=float)]
    lo, hi = max(g[0] for g in grids), min(g[-1] for g in grids)
    w = grids[0]
    return w[(w >= lo) & (w <= hi)]


def _measured_stability(loop: Any, w: np.ndarray) -> tuple[bool, str]:
    """Whether ``G = pre*P*post/(1 + pre*P*parallel)`` is stable, read from the data on ``w``.

    The parts given as models count with their poles (one in the closed right half-plane, an
    integrator among them, makes ``G`` not stable); the measured parts are assumed to have no
    poles in the closed right half-plane (data cannot show them), except an integrator (a pole at
    0), which shows at the data's low end as their product's magnitude rising with a log-log
    slope of -0.9 or steeper, and is reported as not stable. With a parallel branch, the inner
    loop ``1/(1 + pre*P*parallel)`` is stable when its Nyquist curve over the data (``omega`` and
    its mirror) does not encircle the origin, its ends closing: ``|pre*P*parallel|`` small at the
    data's ends or the curve's two ends meeting.
    """
    s = 1j * w
    names = ("plant", "pre", "post", "parallel")
    for k in names:
        part = getattr(loop, k)
        if k not in loop.measured and not isinstance(part, (int, float, np.integer, np.floating)):
            poles = np.asarray(part.poles())
            if poles.size and np.any(poles.real >= -1e-12 * np.maximum(1.0, np.abs(poles))):
                p0 = complex(poles[np.argmax(poles.real)])
                return False, f"{k} (a model) has a pole at s = {p0:.4g}, in the closed right half-plane; not stable"
    P, pre, post, par = (evaluate(getattr(loop, k), s, k) for k in names)
    data = np.ones(w.size)
    for k, value in zip(names, (P, pre, post, par)):
        if k in loop.measured and k != "parallel":
            data = data * np.abs(value)
    m = max(3, w.size // 50)
    slope = float(np.polyfit(np.log(w[:m]), np.log(np.maximum(data[:m], 1e-300)), 1)[0])
    if slope <= -0.9:
        return False, (f"the data's Nyquist curve: the measured parts' magnitude rises towards low frequencies "
                       f"with log-log slope {slope:.2f} (an integrator, a pole at s = 0); not stable")
    inner = pre * P * par
    if not np.any(inner):
        return True, ("the data, assuming the measured parts have no poles in the closed right half-plane "
                      "(no parallel branch: G = pre*P*post)")
    curve = 1 + np.concatenate([np.conj(inner[::-1]), inner])
    ends = max(abs(inner[0] - np.conj(inner[0])), abs(inner[-1])) if abs(inner[-1]) > 0.05 else abs(inner[0].imag)
    if ends > 0.05 * max(1.0, float(np.max(np.abs(inner)))):
        return False, ("the data's Nyquist curve of 1 + pre*P*parallel does not close at the data's ends; "
                       "not read as stable (state stable=True if it is)")
    turns = winding_number(curve)
    return turns == 0, (f"the data's Nyquist curve: 1 + pre*P*parallel encircles the origin {abs(turns)} times "
                        "(the measured parts assumed free of poles in the closed right half-plane)")


#: points placed between adjacent data frequencies (geometrically) where a criterion from data is evaluated
BETWEEN = 8


def relative_bound(value: np.ndarray, error: np.ndarray) -> np.ndarray:
    """``error/|value|``, 0 where there is no error (a part that is 0, e.g. no parallel branch).

    Examples
    --------
    >>> relative_bound(np.array([2.0, 0.0]), np.array([0.1, 0.0])).tolist()
    [0.05, 0.0]
    """
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(error > 0, error / np.abs(value), 0.0)


def _product_error(*relative: np.ndarray) -> np.ndarray:
    """The relative error bound of a product from those of its factors: ``prod(1 + r) - 1``."""
    out = np.ones_like(relative[0])
    for r in relative:
        out = out * (1 + r)
    return out - 1


def _feedback_error(inner: np.ndarray, r_inner: np.ndarray) -> np.ndarray:
    """The relative error bound of ``1/(1 + inner)`` when ``inner`` has the relative error bound ``r_inner``.

    ``|d(1 + inner)| <= |inner|*r_inner``; ``1/(1 + inner)`` then moves by at most that over
    ``|1 + inner| - |inner|*r_inner`` relative to itself (``inf`` when the bound reaches 0).
    """
    with np.errstate(invalid="ignore"):  # no inner loop (0) has no error, whatever its factors' bounds
        shift = np.where(inner == 0, 0.0, np.abs(inner) * r_inner)
    room = np.abs(1 + inner) - shift
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(shift == 0, 0.0, np.where(room > 0, shift / room, math.inf))


def seen_with_error(loop: Any, w: np.ndarray, sector=None) -> tuple[np.ndarray, np.ndarray]:
    """``(G, bound)``: the loop seen by the element (or by the sector's core) at ``w`` and a bound on its error.

    Each measured part's interpolation error bound (:func:`higsym.frd.interpolate`; ``inf`` where
    the data do not resolve it) is carried through ``G = pre*P*post/(1 + pre*P*parallel)`` (and the
    sector's ``parallel`` closed around it, its ``after`` behind it, both models) exactly: products
    by ``prod(1 + r) - 1``, the feedbacks by :func:`_feedback_error`. The bound is absolute, on ``|G|``.

    Examples
    --------
    >>> import control as ct
    >>> from higsym import HIGS
    >>> from higsym.loop import Loop
    >>> s, w = ct.tf("s"), np.logspace(-1, 3, 400)
    >>> loop = Loop(ct.frd((1 / (s * (s + 1)))(1j * w), w), HIGS(1, 2), pre=2.0)
    >>> G, bound = seen_with_error(loop, np.array([2.0]))
    >>> exact = 2 / (2j * (2j + 1))                 # pre*P at 2 rad/s, the model the data sample
    >>> bool(abs(G[0] - exact) <= bound[0] < 1e-4)
    True
    """
    s = 1j * w
    values, rel = {}, {}
    for k in ("plant", "pre", "post", "parallel"):
        value, error = evaluate_with_error(getattr(loop, k), s, k)
        values[k], rel[k] = value, relative_bound(value, error)
    inner = values["pre"] * values["plant"] * values["parallel"]
    r_inner = _product_error(rel["pre"], rel["plant"], rel["parallel"])
    G = values["pre"] * values["plant"] * values["post"] / (1 + inner)
    r = _product_error(rel["pre"], rel["plant"], rel["post"], _feedback_error(inner, r_inner))
    if sector is not None and sector.parallel is not None:  # the branch beside the core, closed around G
        closed = G * evaluate(sector.parallel, s, "sector.parallel")
        r = _product_error(r, _feedback_error(closed, r))
        G = G / (1 + closed)
    if sector is not None and sector.after is not None:
        G = G * sector.after(w)
    return G, np.abs(G) * r


def _criterion_lower(G: np.ndarray, bound: np.ndarray, k: float) -> np.ndarray:
    """The least value of :func:`_criterion` over every ``G_true`` with ``|G_true - G| <= bound``.

    ``1 + k*(Re G - bound)``; for ``k = inf``, ``Re(1/G) - bound/(|G|*(|G| - bound))`` (``1/G`` moves by
    at most that), ``-inf`` when the bound reaches the origin.
    """
    if math.isfinite(k):
        return 1 + k * (np.real(G) - bound)
    room = np.abs(G) - bound
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(room > 0, _criterion(G, k) - bound / (np.abs(G) * room), -math.inf)


def _with_between(w: np.ndarray, between: int = BETWEEN) -> np.ndarray:
    """``w`` with ``between`` geometric points added in each interval (the data's own points kept exactly)."""
    if w.size < 2:
        return w
    t = np.arange(between + 1) / (between + 1)
    inner = np.exp(np.log(w[:-1])[:, None] + np.diff(np.log(w))[:, None] * t[None, :]).ravel()
    inner[::between + 1] = w[:-1]
    return np.concatenate([inner, w[-1:]])


def _measured_circle_criterion(loop: Any, sector, omega, stable) -> CircleCriterion:
    """:func:`circle_criterion` from data: worst case over the interpolation's error bound (a loop with FRD parts).

    The criterion is evaluated on the data's frequencies and :data:`BETWEEN` points between each
    adjacent pair (or on ``omega``), each value the least over every ``G`` within the error bound
    (:func:`seen_with_error`, :func:`_criterion_lower`). Where the data do not resolve a measured
    part (the bound is ``inf``), the answer is not certified and names the data frequency.
    """
    data = _measured_grid(loop)
    w = (_with_between(data) if omega is None
         else np.asarray(_params.check_positive("omega", omega), float).ravel())
    G, bound = seen_with_error(loop, w, sector)
    k = float(sector.upper)
    lower = _criterion_lower(G, bound, k)
    if stable is None:
        stable, source = _measured_stability(loop, data if omega is None else w)
    else:
        stable, source = bool(stable), "stated by the user"
    coarse, note = None, ""
    if not np.all(np.isfinite(bound)):
        names = [name for name in loop.measured if name != "element"]
        near = [x for x in (coarse_near(getattr(loop, name), name) for name in names) if x is not None]
        j = int(np.flatnonzero(~np.isfinite(bound))[0])
        coarse = float(near[0]) if near else float(w[j])
        note = (f"the data are too coarse near omega = {coarse:.4g} rad/s (adjacent samples bend by "
                f"more than higsym.frd.MAX_BEND there: a resonance or a phase jump between them), so no bound on "
                f"the response between them holds; measure more densely there")
    i = int(np.argmin(np.where(np.isfinite(bound), lower, math.inf))) if np.any(np.isfinite(bound)) else 0
    margin = -math.inf if coarse is not None else float(lower[i])
    worst = coarse if coarse is not None else float(w[i])
    worst_G = complex(G[np.argmin(np.abs(w - worst))])
    if coarse is None:
        nominal = float(_criterion(G[i:i + 1], k)[0])
        note = (f"from the data on [{data[0]:.4g}, {data[-1]:.4g}] rad/s, the worst case over the interpolation's "
                f"error bound (largest {float(np.max(bound)):.3g}; the margin without it {nominal:.4g}); beyond "
                f"the data's range nothing is checked")
        if not math.isfinite(k) and margin < 0 and float(np.real(G[-1])) < 0:
            note += "; Re G < 0 at the data's end (a relative degree of 2 or more is never certified)"
    return CircleCriterion(certified=bool(stable) and margin > 1e-9, stable_linear_part=bool(stable), margin=margin,
                           worst_omega=worst, k=k, omega=w, G=G, worst_G=worst_G, stability_from=source, note=note,
                           too_coarse_near=coarse, G_error=bound)



# harmonics_bound and uncovered_share are the measured loop's notes (Loop.closed_loop_hosidf), not an API of their own
__all__ = ["CircleCriterion", "circle_criterion", "HarmonicsNotCovered", "measured_samples", "seen_with_error",
           "relative_bound", "BETWEEN", "DEFAULT_SAMPLES"]
