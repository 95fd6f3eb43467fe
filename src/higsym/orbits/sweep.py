"""The closed-loop HOSIDFs from exact orbits over a frequency grid (:func:`closed_loop_hosidf`,
:class:`ClosedLoopHOSIDF`), the describing-function prediction beside them, and the sweep of a loop with a
measured plant (:func:`measured_closed_loop_hosidf`).
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .. import _params, sweeps
from .._plotting import new_axes
from ..tables import table_from_hosidf
from .blas import with_blas_threads
from .orbit import BUDGET, periodic_orbit
from .solver import SOURCES, LoopHarmonics, OrbitError, UnstableLoopWarning
from .starts import SYMMETRIES

# --- closed-loop HOSIDFs ---------------------------------------------------------------------------

BASES = ("incremental", "df")
#: what each signal's harmonics are called for each source (None: no conventional name)
NAMES = {"r": {"e": "S", "y": "T", "u": "CS"}, "d": {"e": "-PS", "y": "PS", "u": "-T"}}


def describing_function_prediction(loop, omega: float, source: str = "r", amplitude: float = 1.0,
                                   samples: int = 2048, base: str = "incremental", n_max: int = 101,
                                   variant: str = "paper") -> dict:
    """The closed-loop harmonics predicted from the open-loop HOSIDFs, without solving for the orbit.

    The fundamental is the describing-function loop, ``S_DF = 1/(1 + L_DF)``: the element's
    input is the sinusoid ``V_1 = F_1/(1 + G_1*N_1)``. Each odd harmonic ``n >= 3`` is generated
    by the element at that input, ``W_n = N_n(omega)*|V_1|*exp(j*n*phase(V_1))`` (in the two-sided
    normalization), and passed through the loop at ``n*omega`` with the element seen as the
    linear gain ``N_b``: ``V_n = -G_n*W_n/(1 + G_n*N_b)`` (the reset-control construction
    ``S_n = -L_n*S_bl(j*n*omega)*|S_1|*exp(j*n*phase(S_1))`` with the base-linear loop replaced by
    the element's gain at ``n*omega``). ``base="incremental"``: ``N_b`` is the element's
    incremental gain at ``n*omega`` along the describing-function input (the diagonal of the
    orbit solver's Jacobian); ``base="df"``: its describing function at ``n*omega``.

    Returns ``{"e", "y", "u"}``: normalized harmonics ``(b_n + 1j*a_n)/amplitude`` for odd
    ``n = 1..n_max``.

    Examples
    --------
    >>> import control as ct
    >>> from higsym.loop import Loop
    >>> s = ct.tf("s")
    >>> p = describing_function_prediction(Loop(1 / (s + 1), 2.0), 1.0, n_max=3)   # a linear loop: exact
    >>> bool(abs(p["e"][0] - 1 / (1 + 2 / (1 + 1j))) < 1e-12), bool(abs(p["e"][1]) < 1e-15)
    (True, True)
    """
    _params.check_choice("base", base, BASES)
    lh = LoopHarmonics(loop, omega, samples, source, amplitude)
    o = lh.odd
    ns = np.arange(1, n_max + 1, 2)
    if ns[-1] > o[-1]:
        raise ValueError(f"n_max must be at most {o[-1]} with samples = {samples}; got {n_max}")
    idx = (ns - 1) // 2
    V = np.zeros(lh.k.size, dtype=complex)
    W = np.zeros_like(V)
    if loop.is_linear:
        pe = loop.element.periodic(omega, samples, variant)
        V[o] = lh.F / (1 + lh.G * pe.linear[o])
        W[o] = pe.linear[o] * V[o]
    else:
        N = np.asarray(loop.element.hosidf(ns, omega), dtype=complex)
        V1 = lh.F[0] / (1 + lh.G[0] * N[0])
        ehat = 2 * abs(V1)
        gen = -0.5j * N * ehat * (2j * V1 / ehat) ** ns if V1 else np.zeros(ns.size, dtype=complex)
        if base == "df":
            Nb = np.asarray(loop.element.describing_function(ns * omega), dtype=complex)
        else:
            pe = loop.element.periodic(omega, samples, variant)
            Vdf = np.zeros(lh.k.size, dtype=complex)
            Vdf[1] = V1
            pe(Vdf)
            Nb = np.diag(pe.jacobian(o[idx])[0]).copy()
        Gn = lh.G[idx]
        Vn = -Gn * gen / (1 + Gn * Nb)
        Vn[0], gen[0], Nb[0] = V1, N[0] * V1, 0.0
        V[o[idx]] = Vn
        W[o[idx]] = gen + Nb * Vn
    X = lh.signals(V, W)
    return {name: 2j * X[name][ns] / amplitude for name in ("e", "y", "u")}


@dataclass
class ClosedLoopHOSIDF:
    """Closed-loop HOSIDFs of a loop over frequency: ``e[i, j]`` is harmonic ``n[i]`` of the error at
    ``omega[j]``, normalized as ``(b_n + 1j*a_n)/amplitude`` (docs/conventions.md), likewise ``y``
    and ``u`` (the control effort).

    For ``source="r"`` these are ``S_n``, ``T_n`` and ``CS_n``; for ``source="d"``, ``y`` is the
    process sensitivity ``PS_n``. ``e``, ``y``, ``u`` (the loop's signals, for either source) are the
    stored values; :attr:`S`, :attr:`T`, :attr:`CS` (``source="r"``) and :attr:`PS` (``source="d"``)
    are read-only aliases of them under the paper's names (the same arrays, refused for the other source).
    ``*_df`` hold the prediction from the open-loop HOSIDFs
    (:func:`describing_function_prediction`; its first harmonic is ``S_DF = 1/(1 + L_DF)``).
    Frequencies where no orbit was found are NaN, their reasons (with a diagnosis) in ``failures``.
    ``symmetric[j]``: whether the orbit at ``omega[j]`` is half-wave symmetric; where it is not,
    ``mean[j]`` (``S_0``) and ``even[j]`` (the largest even ``|S_n|``, ``n <= n_max``) say by
    how much, and ``notes`` has the orbit's note (docs/conventions.md, docs/orbits.md).

    Figures of merit per frequency:

    * :attr:`sigma_2`: ``(sqrt(sum_n |S_n|^2) - |S_1|)/|S_1|``, how much the harmonics raise the
      RMS error above that of its first harmonic (the robustness factor of the reset-control
      literature);
    * :attr:`rms_excess_df`: ``sqrt(sum_n |S_n|^2)/|S_DF| - 1``, how much the exact RMS error
      exceeds the describing-function prediction;
    * :attr:`df_error`: ``|S_1 - S_DF|/|S_1|``; :attr:`prediction_error`: ``|S_n - S_n^pred|/|S_1|``.

    Examples
    --------
    >>> import control as ct
    >>> from higsym import HIGS
    >>> from higsym.loop import Loop
    >>> s = ct.tf("s")
    >>> r = Loop(1 / (s * (s + 1)), HIGS(1, 2), pre=2.0).closed_loop_hosidf([0.5, 1.0], n_max=5, progress=False)
    >>> r.n.tolist(), r.S.shape, bool(np.all(r.sigma_2 >= 0))
    ([1, 3, 5], (3, 2), True)
    """

    loop: Any = field(repr=False)
    source: str
    variant: str
    amplitude: float
    samples: int
    base: str
    omega: np.ndarray
    n: np.ndarray
    e: np.ndarray = field(repr=False)
    y: np.ndarray = field(repr=False)
    u: np.ndarray = field(repr=False)
    e_df: np.ndarray = field(repr=False)
    y_df: np.ndarray = field(repr=False)
    u_df: np.ndarray = field(repr=False)
    iterations: np.ndarray = field(repr=False)
    orbits_found: np.ndarray = field(repr=False)
    failures: dict = field(default_factory=dict)
    symmetric: np.ndarray | None = field(default=None, repr=False)
    mean: np.ndarray | None = field(default=None, repr=False)
    even: np.ndarray | None = field(default=None, repr=False)
    notes: dict = field(default_factory=dict, repr=False)
    stable: np.ndarray | None = field(default=None, repr=False)

    def _named(self, name: str, source: str) -> np.ndarray:
        if self.source != source:
            raise ValueError(f"{name} is defined for source={source!r}; these harmonics are for source="
                             f"{self.source!r} (use .e, .y, .u)")
        return {"S": self.e, "T": self.y, "CS": self.u, "PS": self.y}[name]

    @property
    def S(self) -> np.ndarray:
        """``S_n``, the sensitivity: :attr:`e` itself (source ``"r"`` only)."""
        return self._named("S", "r")

    @property
    def T(self) -> np.ndarray:
        """``T_n``, the complementary sensitivity: :attr:`y` itself (source ``"r"`` only)."""
        return self._named("T", "r")

    @property
    def CS(self) -> np.ndarray:
        """``CS_n``, the control sensitivity: :attr:`u` itself (source ``"r"`` only)."""
        return self._named("CS", "r")

    @property
    def PS(self) -> np.ndarray:
        """``PS_n``, the process sensitivity: :attr:`y` itself (source ``"d"`` only)."""
        return self._named("PS", "d")

    @property
    def _e_total(self) -> np.ndarray:
        """``sqrt(sum_n |e_n|**2)`` per frequency: the error's harmonics taken together."""
        return np.sqrt(np.sum(np.abs(self.e) ** 2, axis=0))

    @property
    def sigma_2(self) -> np.ndarray:
        return (self._e_total - np.abs(self.e[0])) / np.abs(self.e[0])

    @property
    def rms_excess_df(self) -> np.ndarray:
        return self._e_total / np.abs(self.e_df[0]) - 1

    @property
    def df_error(self) -> np.ndarray:
        return np.abs(self.e[0] - self.e_df[0]) / np.abs(self.e[0])

    @property
    def prediction_error(self) -> np.ndarray:
        return np.abs(self.e - self.e_df) / np.abs(self.e[0])

    def _row(self, n: int) -> int:
        if n not in self.n:
            raise ValueError(f"n must be one of the computed harmonics (odd, 1..{int(self.n[-1])}); got {n!r}")
        return int(np.flatnonzero(self.n == n)[0])

    def signal(self, name: str) -> np.ndarray:
        return getattr(self, _params.check_choice("signal", name, ("e", "y", "u")))

    def plot(self, ax=None, n=(1, 3, 5), signal: str = "e", prediction: bool = True) -> np.ndarray:
        """Magnitude of the chosen harmonics against frequency, the prediction dashed beside each (one Axes)."""
        X, Xp = self.signal(signal), getattr(self, f"{signal}_df")
        result = new_axes(ax, 1, figsize=(6.4, 4))
        axes = result[0]
        sym = NAMES[self.source][signal]
        for i, k in enumerate(n):
            row = self._row(k)
            axes.loglog(self.omega, np.abs(X[row]), color=f"C{i}", label=rf"$|{sym}_{{{k}}}|$ (exact orbit)")
            if prediction:
                axes.loglog(self.omega, np.abs(Xp[row]), color=f"C{i}", ls="--", lw=1,
                            label=rf"$|{sym}_{{{k}}}|$ (from $N_n$, DF loop)")
        self._mark(axes, X[self._row(n[0])])
        axes.set_xlabel(r"$\omega$ (rad/s)")
        axes.set_ylabel(rf"$|{sym}_n(\omega)|$")
        axes.legend(fontsize=7)
        return result

    def _mark(self, axes, first: np.ndarray) -> None:
        """Markers on the first curve: orbits that are unstable, marginal, unverified or not half-wave
        symmetric; a grey line where no orbit was found."""
        stable = self.stable if self.stable is not None else np.full(self.omega.size, "unverified")
        symmetric = self.symmetric if self.symmetric is not None else np.ones(self.omega.size, dtype=bool)
        y = np.abs(first)
        for verdict, style in (("unstable", dict(marker="x", color="red", label="orbit unstable")),
                               ("marginal", dict(marker="^", color="orange", label="orbit marginal")),
                               ("unverified", dict(marker="o", mfc="none", color="0.4", ms=4,
                                                   label="stability not checked"))):
            at = stable == verdict
            if np.any(at):
                axes.plot(self.omega[at], y[at], ls="none", **style)
        asym = ~symmetric & np.isfinite(y)
        if np.any(asym):
            axes.plot(self.omega[asym], y[asym], ls="none", marker="s", mfc="none", color="C4", ms=7,
                      label="no half-wave symmetry")
        for j, x in enumerate(self.omega):
            if not np.isfinite(y[j]):
                axes.axvline(x, color="0.7", lw=0.8, ls=":", label="no orbit" if j == np.flatnonzero(~np.isfinite(y))[0]
                             else None)

    def to_table(self, signal: str = "e"):
        """A :class:`~higsym.tables.HarmonicTable` of one signal's harmonics (CSV, JSON, LaTeX, DataFrame)."""
        X = self.signal(signal)
        sym = NAMES[self.source][signal].lstrip("-")
        table = table_from_hosidf(self, list(self.omega), self.n, [X[:, j] for j in range(self.omega.size)],
                                  symbol=sym)
        table.metadata["convention"] = (f"{self.source} = amplitude*sin(omega*t); {signal} = sum_n a_n*cos(n*omega*t)"
                                        f" + b_n*sin(n*omega*t); {sym}_n = (b_n + 1j*a_n)/amplitude"
                                        + (" (with a minus sign: -PS for e, -T for u)"
                                           if NAMES[self.source][signal].startswith("-") else ""))
        return table

    @property
    def parameters(self) -> dict:
        return {"loop": repr(self.loop), "source": self.source, "variant": self.variant, "samples": self.samples}

    def to_frd(self, n: int = 1, signal: str = "e"):
        """Harmonic ``n`` of ``signal`` as a ``control.FrequencyResponseData`` (NaN frequencies dropped)."""
        import control

        X = self.signal(signal)[self._row(n)]
        ok = np.isfinite(X)
        return control.frd(X[ok], self.omega[ok], name=f"{NAMES[self.source][signal]}_{n}")


@with_blas_threads
def orbit_task(loop, omegas: list, options: dict) -> list:
    """Consecutive frequencies of :func:`closed_loop_hosidf`, each orbit started from its predecessor's
    (then from the describing function): per frequency ``(e, y, u, prediction, iterations, found, failure)``."""
    n_max, base = options["n_max"], options["base"]
    ns = np.arange(1, n_max + 1, 2)
    keys = ("source", "amplitude", "samples", "variant")
    out, previous = [], None
    for omega in omegas:
        pred = describing_function_prediction(loop, omega, base=base, n_max=n_max, **{k: options[k] for k in keys})
        starts = tuple(options["starts"]) if previous is None else (previous, *options["starts"])
        try:
            orbit = periodic_orbit(loop, omega, starts=starts, all_starts=options["all_starts"],
                                   symmetry=options["symmetry"], budget=options.get("budget", BUDGET),
                                   **{k: options[k] for k in keys})
        except OrbitError as exc:
            nan = np.full(ns.size, np.nan + 0j)
            out.append((nan, nan, nan, pred, 0, 0, str(exc), (True, math.nan, math.nan, None, "no orbit")))
            previous = None
            continue
        previous = orbit
        even = np.arange(2, n_max + 1, 2)
        verdict = "unverified"
        if options["stability"] is not None:
            try:
                verdict = orbit.stability(**options["stability"]).verdict
            except ValueError as exc:  # e.g. a period map that cannot resolve the loop's fastest pole
                orbit.notes.append(f"stability not checked: {exc}")
        shape = (orbit.half_wave_symmetric, orbit.mean("e"),
                 float(np.max(np.abs(orbit.hosidf("e", even)))) if even.size else 0.0,
                 "; ".join(orbit.notes) or None, verdict)
        out.append((orbit.hosidf("e", ns), orbit.hosidf("y", ns), orbit.hosidf("u", ns), pred, orbit.iterations,
                    1 + len(orbit.alternatives), None, shape))
    return out


def warn_if_unstable_gain_mode(loop) -> None:
    """:class:`UnstableLoopWarning` when ``loop.gain_mode_poles()`` (:meth:`higsym.loop.Loop.gain_mode_poles`)
    has one in the open right half-plane (beyond rounding); nothing for a loop that has no such poles."""
    poles = loop.gain_mode_poles() if hasattr(loop, "gain_mode_poles") else None
    if poles is None or not len(poles):
        return
    poles = np.asarray(poles, dtype=complex)
    i = int(np.argmax(poles.real))
    if poles[i].real > 1e-9 * max(1.0, float(np.max(np.abs(poles)))):
        warnings.warn(f"the loop's linear part with the element at its gain mode has a pole at s = {poles[i]:.4g} "
                      f"(unstable): its closed-loop HOSIDFs describe orbits the loop need not reach; ask "
                      f"stability=True for each orbit's verdict", UnstableLoopWarning, stacklevel=3)


def closed_loop_hosidf(loop, omega: Any, n_max: int = 101, source: str = "r", amplitude: float = 1.0,
                       samples: int = 2048, variant: str = "paper", starts: Any = ("df",), base: str = "incremental",
                       executor: Any = "serial", progress: Any = None, chunk: int = 5,
                       all_starts: bool = False, symmetry: str = "auto", stability: Any = False,
                       budget: float | None = BUDGET) -> ClosedLoopHOSIDF:
    """The closed-loop HOSIDFs ``S_n``, ``T_n``, ``CS_n`` (odd ``n <= n_max``) of ``loop`` over ``omega``.

    One exact periodic orbit per frequency (:func:`periodic_orbit`), beside the prediction from
    the open-loop HOSIDFs (:func:`describing_function_prediction`). ``executor``: ``"serial"``
    (default), ``None`` (a process pool for the call) or any ``concurrent.futures.Executor``
    (``dask.distributed``'s ``client.get_executor()`` too); ``progress``: ``True`` for a tqdm
    bar, a callable called with ``(done, total)``, ``None`` for a bar when there are 10
    tasks or more and tqdm is installed, ``False`` for nothing. Each task takes ``chunk``
    consecutive frequencies and starts each orbit from the one before (continuation in
    frequency), then from the describing function; ``all_starts=True`` iterates every start at
    every frequency (``orbits_found`` then counts the distinct orbits). ``symmetry``: as in
    :func:`periodic_orbit`; where the orbit is not half-wave symmetric (``symmetric[j]`` False,
    its note in ``notes``), ``e``, ``y``, ``u`` still hold its odd harmonics, ``mean`` and
    ``even`` its mean ``S_0`` and largest even ``|S_n|``. A frequency without an orbit is NaN with
    its diagnosis (:func:`diagnose`) in ``failures``: never a NaN without a reason.
    ``stability``: ``False`` (default: ``stable[j]`` is ``"unverified"``), ``True`` or a dict of
    options for :meth:`PeriodicOrbit.stability` (with fractional memory about 3-10 s a frequency):
    ``stable[j]`` is then its verdict, ``"attracting"``, ``"unstable"`` or ``"marginal"``
    (``"no orbit"`` where none was found); :meth:`ClosedLoopHOSIDF.plot` marks the frequencies
    whose orbit is unstable, marginal, unverified or not half-wave symmetric. ``budget``: the CPU
    seconds of Newton's iterations each frequency's search may spend (:func:`periodic_orbit`).
    Without ``stability``, a loop whose linear part with the element at its gain mode is unstable
    (:meth:`higsym.loop.Loop.gain_mode_poles`: for the HIGS, ``k_h`` in its place) warns
    (:class:`UnstableLoopWarning`).

    Raises
    ------
    ValueError
        For non-positive or non-finite frequencies, ``n_max`` above ``samples/4`` (what the
        sampling resolves) or below 1, and the errors of :func:`periodic_orbit`.

    Examples
    --------
    >>> import control as ct
    >>> from higsym import HIGS
    >>> from higsym.loop import Loop
    >>> s = ct.tf("s")
    >>> r = closed_loop_hosidf(Loop(1 / (s * (s + 1)), HIGS(1, 2), pre=2.0), [0.5, 1.0], n_max=5, progress=False)
    >>> r.S.shape, r.failures
    ((3, 2), {})
    """
    w = np.atleast_1d(np.asarray(_params.check_positive("omega", omega), dtype=float)).ravel()
    if w.size == 0:
        raise ValueError("omega must hold at least one frequency (it is empty)")
    samples = _params.check_integer("samples", samples, 64, multiple_of=4)
    _params.check_integer("n_max", n_max, 1, samples // 4)  # what the samples per period resolve
    _params.check_choice("source", source, SOURCES)
    _params.check_choice("base", base, BASES)
    _params.check_variant(variant)
    _params.check_choice("symmetry", symmetry, SYMMETRIES)
    if not isinstance(stability, (bool, dict)):
        raise TypeError(f"stability must be True, False or a dict of PeriodicOrbit.stability options; got "
                        f"{stability!r}")
    options = dict(stability=({} if stability is True else stability) if stability is not False else None,
                   n_max=int(n_max), base=base, source=source, amplitude=_params.check_positive_scalar(
        "amplitude", amplitude), samples=samples, variant=variant, starts=starts, all_starts=bool(all_starts),
        symmetry=symmetry, budget=None if budget is None else _params.check_positive_scalar("budget", budget))
    if isinstance(chunk, bool) or not isinstance(chunk, (int, np.integer)) or chunk < 1:
        raise ValueError(f"chunk must be a positive integer; got {chunk!r}")
    if stability is False:
        warn_if_unstable_gain_mode(loop)
    blocks = [[float(x) for x in w[i:i + chunk]] for i in range(0, w.size, chunk)]
    results = [r for block in sweeps.map_tasks(orbit_task, [(loop, b, options) for b in blocks], executor, progress,
                                               "closed-loop HOSIDF") for r in block]
    ns = np.arange(1, n_max + 1, 2)
    cols = list(zip(*results))
    stack = [np.stack(c, axis=1) for c in cols[:3]]
    preds = cols[3]
    return ClosedLoopHOSIDF(loop=loop, source=source, variant=variant, amplitude=options["amplitude"],
                            samples=samples, base=base, omega=w, n=ns, e=stack[0], y=stack[1], u=stack[2],
                            e_df=np.stack([p["e"] for p in preds], axis=1),
                            y_df=np.stack([p["y"] for p in preds], axis=1),
                            u_df=np.stack([p["u"] for p in preds], axis=1),
                            iterations=np.array(cols[4]), orbits_found=np.array(cols[5]),
                            failures={float(x): msg for x, msg in zip(w, cols[6]) if msg},
                            symmetric=np.array([c[0] for c in cols[7]], dtype=bool),
                            mean=np.array([c[1] for c in cols[7]]), even=np.array([c[2] for c in cols[7]]),
                            notes={float(x): c[3] for x, c in zip(w, cols[7]) if c[3]},
                            stable=np.array([c[4] for c in cols[7]]))


def measured_closed_loop_hosidf(loop, w: np.ndarray, n_max: int, samples: int, note, source: str = "r",
                                amplitude: float = 1.0, variant: str = "paper", starts=("df", "gain", "integrator"),
                                base: str = "incremental", all_starts: bool = False) -> ClosedLoopHOSIDF:
    """The sweep of a loop with measured parts (:meth:`~higsym.loop.Loop.closed_loop_hosidf` checks its options and
    chooses ``samples``): serial, half-wave symmetric orbits, each frequency's orbit started from the one before,
    then from ``starts``; ``note(orbit, omega)`` is the text kept in ``notes`` for each frequency solved.

    Examples
    --------
    >>> import control as ct
    >>> from higsym import HIGS
    >>> from higsym.loop import Loop
    >>> x = np.logspace(-2, 3, 2000)
    >>> data = Loop(ct.frd(1 / (1j * x * (1j * x + 1)), x), HIGS(1, 2), pre=2.0)
    >>> r = measured_closed_loop_hosidf(data, np.array([0.5]), 5, 256, lambda o, w: "")
    >>> r.S.shape, r.failures
    ((3, 1), {})
    """
    ns = np.arange(1, int(n_max) + 1, 2)
    notes = {}
    keys = dict(source=source, amplitude=amplitude, samples=samples, variant=variant)
    rows, previous, failures = [], None, {}
    for x in w:
        pred = describing_function_prediction(loop, float(x), base=base, n_max=int(n_max), **keys)
        tried = tuple(starts) if previous is None else (previous, *starts)
        try:
            found = loop.periodic_orbit(float(x), starts=tried, all_starts=all_starts, **keys)
        except OrbitError as exc:
            nan = np.full(ns.size, np.nan + 0j)
            rows.append((nan, nan, nan, pred, 0, 0))
            failures[float(x)], previous = str(exc), None
            continue
        previous = found
        notes[float(x)] = note(found, float(x))
        rows.append((found.hosidf("e", ns), found.hosidf("y", ns), found.hosidf("u", ns), pred, found.iterations,
                     1 + len(found.alternatives)))
    cols = list(zip(*rows))
    stack = [np.stack(c, axis=1) for c in cols[:3]]
    return ClosedLoopHOSIDF(loop=loop, source=source, variant=variant, amplitude=float(amplitude),
                            samples=samples, base=base, omega=w, n=ns, e=stack[0], y=stack[1], u=stack[2],
                            e_df=np.stack([p["e"] for p in cols[3]], axis=1),
                            y_df=np.stack([p["y"] for p in cols[3]], axis=1),
                            u_df=np.stack([p["u"] for p in cols[3]], axis=1),
                            iterations=np.array(cols[4]), orbits_found=np.array(cols[5]), failures=failures,
                            notes=notes)


__all__ = ["BASES", "NAMES", "describing_function_prediction", "ClosedLoopHOSIDF", "closed_loop_hosidf",
           "measured_closed_loop_hosidf"]
