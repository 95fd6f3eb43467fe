"""The paper's figures, one function each, named after the figure labels (the originals are missing).

Each function draws the result objects it is given (:func:`paper_data` computes the paper's when
none are) and returns a ``matplotlib.figure.Figure`` (lines carry labels, so tests and
notebooks can read the curves back). Magnitudes are in dB
and phases in degrees (docs/conventions.md). Matplotlib is imported on first use; the
notebooks and ``higsym reproduce`` save these figures.

* :func:`bode`: any models' ``N_n`` (FractionalHIGS, GeneralizedHIGS, ParallelHIGS)
* :func:`fig_higs`: ``fig.HIGS``: HIGS response to ``sin t + 0.7 sin 3t``, modes shaded
* :func:`fig_higs_freq`: ``fig.HIGS freq``: describing function of the HIGS, varied omega_h, k_h
* :func:`fig_single`: ``fig:single``: sine responses of the fractional-order HIGS, alpha 1 -> 0
* :func:`fig_sector`: ``fig:sectore``: the same in the e-u plane, inside the sector
* :func:`fig_fr_higs_freq`: ``fig.Fr HIGS freq``: describing function for several alpha, regimes marked
* :func:`fig_frhigs_imp`: ``fig.FrHIGS Imp``: describing function of the generalized HIGS
* :func:`fig_harmonics`: ``fig:harmonics``: ``|N_n|``, n = 1..15, architectures a and b
* :func:`fig_third`: ``fig:3rd``: ``|N_3|`` against the phase of ``N_1``, both architectures
* :func:`fig_vary_alpha`: ``fig.VaryAlpha``: closed-loop step responses of the PID example
* :func:`fig_harmonic_decay`: harmonic tables to high n: ``|N_n|`` against n
* :func:`fig_loop_step`, :func:`fig_loop_circle`: your own loop (notebook 07)
* :func:`fig_closed_loop_sensitivity`: the PID loop's closed-loop ``|S_n|`` from exact orbits
* :func:`paper_data`: the results each figure shows in the paper's setting
"""

from __future__ import annotations

import numpy as np

from .._cache import DiskCache
from .._params import check_choice
from .._plotting import pyplot as _plt
from ..architectures import GeneralizedHIGS, ParallelHIGS, third_harmonic_curves
from ..linear import control
from ..loop import Loop, circle_criterion, pid_loop
from ..model import ALPHAS, HIGS, FractionalHIGS
from ..response import HosidfResponse, bode_axes, bode_lines
from ..timedomain.simulator import simulate
from .closedloop import step_response


def bode(models, omega=None, title: str = "Describing function", n: int = 1, **line_kw):
    """Bode plot of ``N_n`` (default the describing function) of elements or of computed responses.

    Parameters
    ----------
    models : dict or sequence
        ``{label: element or HosidfResponse}``, or a sequence of them (labelled by their repr). An
        element is evaluated at ``omega``; a :class:`~higsym.response.HosidfResponse` is drawn as
        computed (its first harmonic row).
    omega : array_like, optional
        Frequencies in rad/s for the elements (default ``logspace(-3, 4, 400)``).
    title : str
    n : int
        The harmonic of the elements (and the axis labels).

    Examples
    --------
    >>> from higsym import GeneralizedHIGS, ParallelHIGS
    >>> fig = bode({"a": GeneralizedHIGS(0.68), "b": ParallelHIGS(0.5)}, np.logspace(-1, 3, 50))
    >>> [line.get_label() for line in fig.axes[1].lines]
    ['a', 'b']
    """
    w = np.logspace(-3, 4, 400) if omega is None else np.asarray(omega, dtype=float)
    items = models.items() if isinstance(models, dict) else ((repr(m), m) for m in models)
    axes = bode_axes(title, n)
    fig = axes[0].figure
    for label, model in items:
        r = model if isinstance(model, HosidfResponse) else model.frequency_response(w, n)
        bode_lines(axes, r.omega, r.N[0], label, **line_kw)
    axes[0].legend(fontsize=7)
    return fig


def _legend_of_marks(ax):
    """A legend of the reference marks only (the curves are named in the magnitude panel)."""
    marks = [ln for ln in ax.lines if ln.get_color() == "k" and not ln.get_label().startswith("_")]
    ax.legend(handles=marks, fontsize=7, loc="lower left")


def _mode_spans(ax, t, mode):
    colors = {2: ("tab:orange", r"gain mode $\mathcal{F}_2$ ($u = k_h e$)"),
              3: ("tab:green", r"gain mode $\mathcal{F}_3$ ($u = 0$)")}
    seen = set()
    edges = np.flatnonzero(np.diff(mode)) + 1
    starts = np.r_[0, edges]
    ends = np.r_[edges, len(mode) - 1]
    for s, e in zip(starts, ends):
        m = int(mode[s])
        if m in colors:
            c, lab = colors[m]
            ax.axvspan(t[s], t[e], color=c, alpha=0.15, lw=0, label=None if m in seen else lab)
            seen.add(m)


def _last_period(sim, samples: int):
    """The last ``samples`` samples of a simulation (one period of its steady state), on the first period's times."""
    from dataclasses import replace

    cut = slice(-samples, None)
    return replace(sim, t=sim.t[:samples], e=sim.e[cut], u=sim.u[cut], mode=sim.mode[cut],
                   core_output=None if sim.core_output is None else sim.core_output[cut])


def _steady_outputs(alphas, w=3.0, M=2048):

    t = np.linspace(0, 2 * np.pi / w, M, endpoint=False)
    return {a: _last_period(simulate(FractionalHIGS(a, 1.0, 1.0), t, np.sin(w * t), periods=2), M) for a in alphas}


SINGLE_ALPHAS = (1.0, 0.8, 0.6, 0.4, 0.2, 0.0)
#: the alphas of the closed-loop sensitivity figure (the PID loop, Section IV)
CLOSED_LOOP_ALPHAS = (1.0, 0.68, 0.3)


def _paper_higs():

    t = np.linspace(0, 2 * np.pi, 4096, endpoint=False)
    return _last_period(simulate(HIGS(1.0, 1.0), t, np.sin(t) + 0.7 * np.sin(3 * t), periods=2), t.size)


def _paper_higs_freq():

    w = np.logspace(-2, 3, 400)
    out = {rf"$\omega_h = {wh:g}$, $k_h = 1$": HIGS(wh, 1.0).frequency_response(w) for wh in (0.5, 1.0, 2.0)}
    out.update({rf"$\omega_h = 1$, $k_h = {kh:g}$": HIGS(1.0, kh).frequency_response(w) for kh in (0.5, 2.0)})
    return out


def _paper_fr_higs_freq():

    w = np.logspace(-3, 4, 500)
    return {a: FractionalHIGS(a, 1.0, 1.0).frequency_response(w) for a in ALPHAS}


def _paper_frhigs_imp():

    w = np.logspace(-2, 4, 500)
    return {a: GeneralizedHIGS(a).frequency_response(w) for a in ALPHAS}


def _paper_harmonics(alpha: float = 0.68, beta: float = 0.5, omega: float = 100.0):

    n = np.arange(1, 16)
    return {rf"architecture a, $\alpha = {alpha:g}$": GeneralizedHIGS(alpha).frequency_response(omega, n),
            rf"architecture b, $\beta = {beta:g}$": ParallelHIGS(beta).frequency_response(omega, n)}


def _paper_third(omega: float = 100.0):

    return third_harmonic_curves(omega)


def _paper_vary_alpha():

    return [step_response(a, variant=v) for v in ("paper", "projection") for a in ALPHAS]


def _paper_harmonic_decay(n_max: int = 10001, omega: float = 100.0):

    n = np.arange(1, n_max + 1, 2)
    return {a: FractionalHIGS(a, 1.0, 1.0).frequency_response(omega, n) for a in (0.2, 0.5, 0.68, 1.0)}


def _example_loops():
    ct = control()

    s = ct.tf("s")
    motor = {a: Loop(1 / (s * (s + 1)), FractionalHIGS(a, 1.0, 2.0), pre=2.0) for a in (0.4, 0.7, 1.0)}
    certified = Loop(1 / ((s + 1) * (s + 2)), FractionalHIGS(0.7, 1.0, 2.0), pre=3.0)
    return motor, certified


def _paper_loop_step():
    motor, _ = _example_loops()
    return {(a, variant): loop.step(t_end=40.0, variant=variant) for a, loop in motor.items()
            for variant in ("paper", "projection")}


def _paper_loop_circle():

    return circle_criterion(_example_loops()[1])


def _paper_closed_loop_sensitivity(frequencies: int = 12, executor=None, done=None):
    """The PID loop's closed-loop HOSIDFs (n <= 101) from 50 to 1e4 rad/s; ``done(alpha, result)`` after each."""

    w = np.logspace(np.log10(50.0), 4, frequencies)
    out = {}
    for a in CLOSED_LOOP_ALPHAS:
        out[a] = pid_loop(a).closed_loop_hosidf(w, n_max=101, executor=executor, progress=False)
        if done is not None:
            done(a, out[a])
    return out


def paper_data(stem: str, **options):
    """The results that the figure ``stem`` (a key of :data:`FIGURES`) shows in the paper's setting.

    Each figure function draws what it is given; called without results it draws this. The
    results are higsym's own result objects: :class:`~higsym.response.HosidfResponse`,
    :class:`~higsym.timedomain.simulator.Simulation`,
    :class:`~higsym.loop.LoopResponse` (step responses too), :class:`~higsym.loop.CircleCriterion`,
    :class:`~higsym.architectures.ThirdHarmonicCurves`, :class:`~higsym.orbit.ClosedLoopHOSIDF`.
    ``options`` go to the computation (``frequencies``, ``executor`` and a callback
    ``done(alpha, result)`` for ``"fig_closed_loop_sensitivity"``). Without options the results are
    kept in the disk cache (:class:`higsym._cache.DiskCache`, keyed by the package's source).

    Examples
    --------
    >>> responses = paper_data("fig_Fr_HIGS_freq")
    >>> sorted(responses) == sorted(ALPHAS), responses[1.0].N.shape
    (True, (1, 500))
    """
    compute = _PAPER_DATA[check_choice("stem", stem, _PAPER_DATA)]
    if options:  # an executor, a callback, another grid: computed as asked
        return compute(**options)
    # the paper's setting is pure: kept in the disk cache (higsym._cache), so the notebooks, the tests
    # and `higsym reproduce`, each in its own process, compute it once
    return DiskCache("plots").compute(("paper_data", stem), compute)


def fig_higs(simulation=None):
    """Fig. ``fig.HIGS``: the HIGS (omega_h = k_h = 1) driven by ``sin t + 0.7 sin 3t`` (periodic steady state).

    Parameters
    ----------
    simulation : Simulation, optional
        One period of the steady state (default: ``paper_data("fig_HIGS")``).

    Examples
    --------
    >>> fig = fig_higs()
    >>> [line.get_label() for line in fig.axes[0].lines]
    ['$e$ ($= k_h e$)', '$u$ (HIGS)']
    """
    sim = paper_data("fig_HIGS") if simulation is None else simulation
    plt = _plt()
    fig, ax = plt.subplots(figsize=(6.4, 3.6))
    ax.plot(sim.t, sim.e, "k", lw=0.8, label=r"$e$ ($= k_h e$)")
    ax.plot(sim.t, sim.u, "tab:blue", label=r"$u$ (HIGS)")
    _mode_spans(ax, sim.t, sim.mode)
    ax.set_xlabel(r"$t$ (s)")
    ax.set_ylabel(r"$e$, $u$")
    ax.legend(fontsize=7, loc="lower left")
    ax.set_title(r"HIGS response to $\sin t + 0.7 \sin 3t$ ($\omega_h = k_h = 1$)", fontsize=10)
    return fig


def fig_higs_freq(responses=None):
    """Fig. ``fig.HIGS freq``: describing function of the HIGS (eq. ``HDF``) for varied omega_h and k_h.

    Parameters
    ----------
    responses : dict of str to HosidfResponse, optional
        Curves by label; those with ``k_h != 1`` are dashed (default: ``paper_data("fig_HIGS_freq")``).

    Examples
    --------
    >>> fig = fig_higs_freq()
    >>> round(float(fig.axes[1].lines[1].get_ydata()[-1]), 1)   # omega_h = k_h = 1 at 1000 rad/s
    -38.1
    """
    responses = paper_data("fig_HIGS_freq") if responses is None else responses
    axes = bode_axes("Describing function of the HIGS")
    fig = axes[0].figure
    for label, r in responses.items():
        bode_lines(axes, r.omega, r.N[0], label, ls="--" if r.element.parameters["k_h"] != 1 else "-")
    axes[1].axhline(-38.146, color="k", lw=0.6, ls=":", label=r"$-38.15^\circ$ (HIGS limit)")
    axes[0].legend(fontsize=7)
    _legend_of_marks(axes[1])
    return fig


def fig_single(simulations=None):
    """Fig. ``fig:single``: steady-state response to ``sin 3t`` as alpha goes from 1 to 0 (omega_h = k_h = 1).

    Parameters
    ----------
    simulations : dict of alpha to Simulation, optional
        One period of each steady state (default: ``paper_data("fig_single")``).

    Examples
    --------
    >>> fig = fig_single()
    >>> len(fig.axes[0].lines)   # the input and six alphas
    7
    """
    sims = paper_data("fig_single") if simulations is None else simulations
    plt = _plt()
    fig, ax = plt.subplots(figsize=(6.4, 3.6))
    first = next(iter(sims.values()))
    ax.plot(first.t, first.e, "k", lw=0.8, label=r"$e = k_h e$")
    for a, sim in sims.items():
        ax.plot(sim.t, sim.u, label=rf"$\alpha = {a:g}$")
    ax.set_xlabel(r"$t$ (s)")
    ax.set_ylabel(r"$u$")
    ax.legend(fontsize=7, ncol=2)
    ax.set_title(r"Fractional-order HIGS, input $\sin 3t$ ($\omega_h = k_h = 1$)", fontsize=10)
    return fig


def fig_sector(simulations=None):
    """Fig. ``fig:sectore``: the e-u plane; every output stays in the sector ``0 <= e*u``, ``|u| <= k_h*|e|``.

    Parameters
    ----------
    simulations : dict of alpha to Simulation, optional
        As for :func:`fig_single` (default: ``paper_data("fig_sectore")``).

    Examples
    --------
    >>> fig = fig_sector()
    >>> all(bool(np.all(ln.get_xdata() * ln.get_ydata() >= -1e-12)) for ln in fig.axes[0].lines)
    True
    """
    sims = paper_data("fig_sectore") if simulations is None else simulations
    plt = _plt()
    fig, ax = plt.subplots(figsize=(4.8, 4.4))
    ax.fill_between([-1, 0, 1], [-1, 0, 1], 0, color="0.9", label=r"sector $\mathcal{F}$ ($k_h = 1$)")
    for a, sim in sims.items():
        ax.plot(sim.e, sim.u, label=rf"$\alpha = {a:g}$")
    ax.set_xlabel(r"$e$")
    ax.set_ylabel(r"$u$")
    ax.legend(fontsize=7)
    ax.set_title(r"$e$-$u$ plane", fontsize=10)
    return fig


def fig_fr_higs_freq(responses=None):
    r"""Fig. ``fig.Fr HIGS freq``: ``N_1`` for several alpha; dots mark the regime boundary omega_b.

    Parameters
    ----------
    responses : dict of alpha to HosidfResponse, optional
        Describing functions of fractional-order HIGS (default: ``paper_data("fig_Fr_HIGS_freq")``).

    Examples
    --------
    >>> fig = fig_fr_higs_freq()
    >>> [ln.get_label() for ln in fig.axes[1].get_legend().get_lines()]
    ['regime boundary $\\omega_b$ (gain below)', '$-38.15^\\circ$ (HIGS limit)']
    """
    responses = paper_data("fig_Fr_HIGS_freq") if responses is None else responses
    axes = bode_axes(r"Describing function of the fractional-order HIGS ($\omega_h = k_h = 1$)")
    fig = axes[0].figure
    marked = False
    for a, r in responses.items():
        bode_lines(axes, r.omega, r.N[0], rf"$\alpha = {a:g}$")
        wb = r.element.regime_boundary_frequency()
        if 0 < wb < np.inf and r.omega[0] <= wb <= r.omega[-1]:
            N = r.element.describing_function(wb)
            axes[1].plot([wb], [np.degrees(np.angle(N))], "k.", ms=4,
                         label=None if marked else r"regime boundary $\omega_b$ (gain below)")
            marked = True
    axes[1].axhline(-38.146, color="k", lw=0.6, ls=":", label=r"$-38.15^\circ$ (HIGS limit)")
    _legend_of_marks(axes[1])
    axes[0].legend(fontsize=7, ncol=2)
    return fig


def fig_frhigs_imp(responses=None):
    """Fig. ``fig.FrHIGS Imp``: ``N_1`` of the generalized HIGS (architecture a, cut-off tuned, omega_r = 1).

    Parameters
    ----------
    responses : dict of alpha to HosidfResponse, optional
        Describing functions of architecture a (default: ``paper_data("fig_FrHIGS_Imp")``).

    Examples
    --------
    >>> fig = fig_frhigs_imp()
    >>> lpf = fig.axes[1].lines[0]   # alpha = 0: the low-pass filter 1/(1 + s)
    >>> bool(np.allclose(lpf.get_ydata(), -np.degrees(np.arctan(lpf.get_xdata()))))
    True
    """
    responses = paper_data("fig_FrHIGS_Imp") if responses is None else responses
    fig = bode({rf"$\alpha = {a:g}$": r for a, r in responses.items()},
               title=r"Generalized HIGS, architecture a ($\omega_r = \omega_{cf} = 1$)")
    fig.axes[1].axhline(-38.146, color="k", lw=0.6, ls=":", label=r"$-38.15^\circ$ and $-90^\circ$")
    fig.axes[1].axhline(-90, color="k", lw=0.6, ls=":")
    _legend_of_marks(fig.axes[1])
    return fig


def fig_harmonics(responses=None):
    """Fig. ``fig:harmonics``: ``|N_n|``, n = 1..15, of both architectures at the design point.

    Parameters
    ----------
    responses : dict of str to HosidfResponse, optional
        Two responses at one frequency over ``n`` (default: ``paper_data("fig_harmonics")``: alpha = 0.68,
        beta = 0.5, omega = 100 rad/s).

    Examples
    --------
    >>> fig = fig_harmonics()
    >>> len(fig.axes[0].patches)   # 15 bars per architecture
    30
    """
    responses = paper_data("fig_harmonics") if responses is None else responses
    plt = _plt()
    fig, ax = plt.subplots(figsize=(6.4, 3.6))
    width = 0.8 / len(responses)
    for i, (label, r) in enumerate(responses.items()):
        ax.bar(r.n + (i - (len(responses) - 1) / 2) * width, r.magnitude[:, 0], width, label=label)
    omega = float(next(iter(responses.values())).omega[0])
    ax.set_yscale("log")
    ax.set_xlabel(r"harmonic $n$")
    ax.set_ylabel(r"$|N_n|$")
    ax.set_xticks(next(iter(responses.values())).n)
    ax.legend(fontsize=7)
    ax.set_title(rf"Harmonics at $\omega = {omega:g}$ rad/s (even $n$ vanish)", fontsize=10)
    return fig


def fig_third(curves=None):
    r"""Fig. ``fig:3rd``: ``|N_3|`` against the phase of ``N_1`` as alpha (a) and beta (b) go over [0, 1].

    Parameters
    ----------
    curves : ThirdHarmonicCurves, optional
        Default: ``paper_data("fig_3rd")`` (omega = 100 rad/s).

    Examples
    --------
    >>> fig = fig_third()
    >>> [ln.get_label() for ln in fig.axes[0].lines]
    ['architecture a ($\\alpha$)', 'architecture b ($\\beta$)', 'HIGS']
    """
    c = paper_data("fig_3rd") if curves is None else curves
    plt = _plt()
    fig, ax = plt.subplots(figsize=(6.4, 3.6))
    ax.plot(c.phase_a, c.n3_a, label=r"architecture a ($\alpha$)")
    ax.plot(c.phase_b, c.n3_b, label=r"architecture b ($\beta$)")
    ax.plot([c.phase_a[-1]], [c.n3_a[-1]], "o", color="tab:green", label="HIGS")
    ax.set_xlabel(r"$\angle N_1$ (deg)")
    ax.set_ylabel(r"$|N_3|$")
    ax.legend(fontsize=7)
    ax.set_title(rf"Third harmonic at $\omega = {c.omega:g}$ rad/s", fontsize=10)
    return fig


def fig_vary_alpha(responses=None):
    r"""Fig. ``fig.VaryAlpha``: step responses of the PID example for the paper's alphas, one panel per variant.

    Parameters
    ----------
    responses : list of LoopResponse, optional
        Default: ``paper_data("fig_VaryAlpha")`` (every alpha of the paper, both variants).

    Examples
    --------
    >>> from higsym.paper.closedloop import step_response
    >>> fig = fig_vary_alpha([step_response(1.0, t_end=0.01, step=1e-5)])
    >>> [line.get_label() for line in fig.axes[0].lines][:1]
    ['$\\alpha = 1$']
    """
    responses = paper_data("fig_VaryAlpha") if responses is None else responses
    plt = _plt()
    variants = list(dict.fromkeys(r.info["variant"] for r in responses))
    fig, axes = plt.subplots(1, len(variants), figsize=(6.4 * len(variants) ** 0.75, 3.8), sharey=True, squeeze=False)
    for ax, variant in zip(axes[0], variants):
        for r in (r for r in responses if r.info["variant"] == variant):
            ax.plot(r.t * 1e3, r.y, label=rf"$\alpha = {r.info['alpha']:g}$")
        ax.axhline(1.0, color="k", lw=0.6)
        ax.axhspan(0.98, 1.02, color="0.9", lw=0)
        ax.set_xlabel(r"$t$ (ms)")
        ax.set_title(f"{variant} variant", fontsize=10)
    axes[0][0].set_ylabel(r"$y$")
    axes[0][-1].legend(fontsize=7, ncol=2)
    fig.suptitle("Step response with the generalized-HIGS integrator", fontsize=10)
    return fig


def fig_harmonic_decay(responses=None):
    """``|N_n|/|N_1|`` against odd n up to ``n_max`` for several alpha (the harmonic tables).

    Parameters
    ----------
    responses : dict of alpha to HosidfResponse, optional
        Odd harmonics at one frequency (default: ``paper_data("fig_harmonic_decay")``: n to 10001 at
        omega = 100 rad/s).

    Examples
    --------
    >>> fig = fig_harmonic_decay()
    >>> int(fig.axes[0].lines[0].get_xdata()[-1])
    10001
    """
    responses = paper_data("fig_harmonic_decay") if responses is None else responses
    plt = _plt()
    fig, ax = plt.subplots(figsize=(6.4, 3.6))
    for a, r in responses.items():
        N = r.magnitude[:, 0]
        ax.loglog(r.n, N / N[0], lw=0.8, label=rf"$\alpha = {a:g}$")
    first = next(iter(responses.values()))
    ax.set_xlabel(r"odd harmonic $n$")
    ax.set_ylabel(r"$|N_n| / |N_1|$")
    ax.legend(fontsize=7)
    ax.set_title(rf"Harmonics to $n = {int(first.n[-1])}$ at $\omega = {float(first.omega[0]):g}$ rad/s",
                 fontsize=10)
    return fig


def fig_loop_step(responses=None):
    """Your own loop (notebook 07): ``1/(s(s + 1))`` with a fractional-order HIGS, both variants.

    Parameters
    ----------
    responses : dict of (alpha, variant) to LoopResponse, optional
        Default: ``paper_data("fig_loop_step")``.

    Examples
    --------
    >>> fig = fig_loop_step()
    >>> len(fig.axes[0].lines)   # three alphas, two variants
    6
    """
    responses = paper_data("fig_loop_step") if responses is None else responses
    plt = _plt()
    fig, ax = plt.subplots(figsize=(6.4, 3.6))
    for (a, variant), r in responses.items():
        ax.plot(r.t, r.y, ls="-" if variant == "paper" else "--", label=rf"$\alpha = {a:g}$, {variant}")
    ax.set_xlabel(r"$t$ (s)")
    ax.set_ylabel(r"$y$")
    ax.legend(fontsize=7, ncol=2)
    ax.set_title(r"Step response, plant $1/(s(s+1))$, element $\mathcal{H}_f(\alpha, \omega_h = 1, k_h = 2)$",
                 fontsize=10)
    return fig


def fig_loop_circle(criterion=None):
    r"""The circle criterion for the sector ``[0, k_h]`` on a loop it certifies (notebook 07).

    Parameters
    ----------
    criterion : CircleCriterion, optional
        Default: ``paper_data("fig_loop_circle")``.

    Examples
    --------
    >>> fig = fig_loop_circle()
    >>> fig.axes[0].get_xlabel()
    'Re $G(j\\omega)$'
    """
    criterion = paper_data("fig_loop_circle") if criterion is None else criterion
    plt = _plt()
    fig, ax = plt.subplots(figsize=(5.2, 4.6))
    criterion.plot(ax)
    return fig


def fig_closed_loop_sensitivity(results=None):
    r"""Closed-loop ``|S_1|``, ``|S_3|``, ``|S_5|`` of the PID loop from exact periodic orbits (solid) beside the
    describing-function prediction (dashed), one panel per alpha.

    Parameters
    ----------
    results : dict of alpha to ClosedLoopHOSIDF, optional
        Default: ``paper_data("fig_closed_loop_sensitivity")`` (12 frequencies from 50 to 1e4 rad/s;
        ``higsym reproduce`` draws it from its 40).

    Examples
    --------
    >>> from higsym.loop import pid_loop
    >>> r = pid_loop(1.0).closed_loop_hosidf([1e3, 1e4], n_max=5, progress=False)
    >>> fig = fig_closed_loop_sensitivity({1.0: r})
    >>> fig.axes[0].get_title()
    '$\\alpha = 1$'
    """
    results = paper_data("fig_closed_loop_sensitivity") if results is None else results
    plt = _plt()
    fig, axes = plt.subplots(1, len(results), figsize=(4.2 * len(results), 3.8), sharey=True, squeeze=False)
    for ax, (alpha, r) in zip(axes[0], results.items()):
        r.plot(ax, n=(1, 3, 5))
        ax.set_title(rf"$\alpha = {alpha:g}$" + (f" ({len(r.failures)} frequencies without an orbit)"
                                                 if r.failures else ""), fontsize=10)
        if ax is not axes[0][0]:
            ax.set_ylabel("")
            ax.get_legend().remove()
    fig.suptitle(r"PID loop, $r = \sin(\omega t)$: harmonics of the error $e$", fontsize=10)
    return fig


#: every figure, by the file stem that ``higsym reproduce`` uses
FIGURES = {
    "fig_HIGS": fig_higs,
    "fig_HIGS_freq": fig_higs_freq,
    "fig_single": fig_single,
    "fig_sectore": fig_sector,
    "fig_Fr_HIGS_freq": fig_fr_higs_freq,
    "fig_FrHIGS_Imp": fig_frhigs_imp,
    "fig_harmonics": fig_harmonics,
    "fig_3rd": fig_third,
    "fig_VaryAlpha": fig_vary_alpha,
    "fig_harmonic_decay": fig_harmonic_decay,
    "fig_loop_step": fig_loop_step,
    "fig_loop_circle": fig_loop_circle,
    "fig_closed_loop_sensitivity": fig_closed_loop_sensitivity,
}

_PAPER_DATA = {
    "fig_HIGS": _paper_higs,
    "fig_HIGS_freq": _paper_higs_freq,
    "fig_single": lambda: _steady_outputs(SINGLE_ALPHAS),
    "fig_sectore": lambda: _steady_outputs(SINGLE_ALPHAS),
    "fig_Fr_HIGS_freq": _paper_fr_higs_freq,
    "fig_FrHIGS_Imp": _paper_frhigs_imp,
    "fig_harmonics": _paper_harmonics,
    "fig_3rd": _paper_third,
    "fig_VaryAlpha": _paper_vary_alpha,
    "fig_harmonic_decay": _paper_harmonic_decay,
    "fig_loop_step": _paper_loop_step,
    "fig_loop_circle": _paper_loop_circle,
    "fig_closed_loop_sensitivity": _paper_closed_loop_sensitivity,
}

__all__ = ["FIGURES", "SINGLE_ALPHAS", "CLOSED_LOOP_ALPHAS", "paper_data", "bode",
           *(f.__name__ for f in FIGURES.values())]
