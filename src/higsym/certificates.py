"""Stability certificates beyond the circle criterion: LMIs on the HIGS's flow sets.

The circle criterion (:func:`higsym.loop.circle_criterion`) uses only the sector ``[0, k_h]`` of
the element, and needs the linear loop around it to be stable: it never certifies a loop with an
integrator behind the element (the paper's PID loop, any type-1 plant). The HIGS literature
(Deenen, Heertjes, Heemels, Nijmeijer 2017/2021, "Projection-based integrators for improved
motion control"; van den Eijnden, Heertjes, Heemels, Nijmeijer 2020, "Hybrid integrator-gain
systems: a remedy for overshoot limitations in linear control?") uses the element's dynamics
instead: with the HIGS state ``u`` the closed loop (``r = d = noise = 0``) is a bimodal piecewise
linear system,

* integrator mode (``F_1`` of eq. ``eq.HIGSSS``): ``d/dt (x, u) = A_1 (x, u)`` with
  ``du/dt = omega_h*e``, on the flow set ``e*u >= u**2/k_h``;
* gain mode (``F_2``): ``u = k_h*e``, ``dx/dt = A_g x``, on ``omega_h*e**2 >= k_h*e*de/dt``,

and a (piecewise) quadratic Lyapunov function that decreases in each mode on its flow set, the
flow sets entering through the S-procedure, is a certificate of global exponential stability of
the origin. :func:`lmi_certificate` searches one by semidefinite programming: ``pieces = 1`` is
one quadratic form ``V = z'Pz``; ``pieces = N`` splits the sector into ``N`` cones
``(j/N)*k_h*e**2 <= u*e <= ((j+1)/N)*k_h*e**2`` with one form on each, continuous across the rays
between them (Johansson and Rantzer's piecewise quadratic functions). The loop's solutions then
go to rest from every initial state (for a well-posed loop, whose solutions exist: Deenen et al.
2021 give conditions), at least as fast as the decay rate the form proves.

What each certificate covers (and the refusal, with its reason, elsewhere):

* the HIGS (``alpha = 1``), in both time-domain variants: at ``alpha = 1`` the second condition
  of ``F_2`` and all of ``F_3`` are never active (the paper's remark after eq. ``eq:zeroset2``),
  so ``"paper"`` and ``"projection"`` are the same bimodal system;
* the generalized HIGS at ``alpha = 1``: architecture a (its complementary filter is then 1) and
  architecture b (``beta*HIGS`` with the low-pass ``(1 - beta)/(1 + s/omega_r)`` closed around
  the loop, as the circle criterion does);
* ``alpha = 0`` with nothing behind the core: the element is the linear gain
  ``min(omega_h, k_h)``; the certificate is then exact (the closed loop's poles);
* not ``0 < alpha < 1``: the fractional integrator's state is its whole history. Its compressed
  memory is a finite sum of exponentials, so the element with compressed memory is a finite
  switched system, but a certificate of that approximation is not one of the element unless the
  compression's error is carried into the LMI as a bounded perturbation; that is not done here,
  and such loops are refused with that reason;
* not a filter behind the core other than 1 (a fractional one in architecture a), nor an element
  whose describing function is not that of a weighted HIGS with its parameters (an element of
  your own: give it a sector for the circle criterion).

The LMIs are solved with cvxpy and an open solver (Clarabel, else SCS): ``pip install
'higsym[lmi]'``. The LMIs are solved in balanced coordinates, and again after a Lyapunov whitening
of the integrator mode's matrix when that answer does not pass (:data:`CONDITIONINGS`): a
congruence, which changes the numerics, not what is proved. The answer is never "certified" from a
solver that did not report an optimal solution; and the returned matrices are checked afterwards
in numpy: every block that must be positive definite is, by its smallest eigenvalue
(``LMICertificate.eigenvalues``), beyond a relative tolerance. The decay rate (``decay_rate=True``,
a bisection) says by how much a certificate fails: the best rate ``lambda`` with
``dV/dt <= -2*lambda*V`` that the form can prove; negative when it fails (it then only bounds the growth).
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from scipy.linalg import matrix_balance, solve_continuous_lyapunov

from . import _params, harmonics
from .linear import control, evaluate
from .loop import CircleCriterion, Loop, circle_criterion

#: the solvers tried in turn by default: Clarabel, an open interior-point conic solver. SCS (first order,
#: ``solvers=("CLARABEL", "SCS")``) rarely reaches "optimal" on these ill-conditioned LMIs and takes seconds
SOLVERS = ("CLARABEL",)
#: a block's smallest eigenvalue must exceed this fraction of its norm for the check to pass
EIG_TOL = 1e-9
#: the normalization: ``P_i - (S-procedure) >= I`` and ``P_i <= KAPPA*I`` (scaled coordinates)
KAPPA = 1e6
#: the bound on every S-procedure multiplier (the flow sets' forms have norm 1)
MULTIPLIER_BOUND = 1e6


class OutOfScope(ValueError):
    """The certificate does not apply to this loop (the message names the certificate and the reason).

    Examples
    --------
    >>> issubclass(OutOfScope, ValueError)
    True
    """


def _solver_module():
    try:
        import cvxpy
    except ImportError as exc:
        raise ImportError("the LMI certificate needs cvxpy and an open solver: pip install 'higsym[lmi]' "
                          "(cvxpy, clarabel)") from exc
    return cvxpy


def lmi_available() -> bool:
    """Whether cvxpy (and so :func:`lmi_certificate`) is installed.

    Examples
    --------
    >>> isinstance(lmi_available(), bool)
    True
    """
    try:
        _solver_module()
    except ImportError:
        return False
    return True


def _sym(M: np.ndarray) -> np.ndarray:
    return (M + M.T) / 2


# --- the loop as a bimodal piecewise-linear system ------------------------------------------------

def _core_parameters(params: Any) -> tuple[float, float, float] | None:
    """``(alpha, omega_h, k_h)`` of the element's core read from its ``parameters``, or ``None``."""
    if not isinstance(params, dict):
        return None
    if isinstance(params.get("core"), dict):
        return _core_parameters(params["core"])
    try:
        if all(k in params for k in ("alpha", "omega_h", "k_h")):
            return float(params["alpha"]), float(params["omega_h"]), float(params["k_h"])
        if all(k in params for k in ("beta", "omega_h", "k_h")):  # architecture b: the core is the HIGS
            return 1.0, float(params["omega_h"]), float(params["k_h"])
    except (TypeError, ValueError):
        return None
    return None


@dataclass(frozen=True)
class HybridForm:
    """The loop (``r = d = noise = 0``) as the bimodal piecewise-linear system of the module docstring.

    The linear part closed around the element's core (:meth:`higsym.loop.Loop.linear_system_seen_by_element`,
    with the element's parallel branch closed around it): ``dx/dt = A x + B*weight*u``, the core's
    input ``e = -C x``; the core is the HIGS ``(alpha, omega_h, k_h)`` with output ``u``.

    Examples
    --------
    >>> import control as ct
    >>> from higsym import HIGS
    >>> s = ct.tf("s")
    >>> f = hybrid_form(Loop(1 / (s * (s + 1)), HIGS(1, 2), pre=2.0))
    >>> f.A.shape, f.omega_h, f.k_h, f.weight
    ((2, 2), 1.0, 2.0, 1.0)
    """

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    alpha: float
    omega_h: float
    k_h: float
    weight: float
    element: str

    @property
    def n(self) -> int:
        """The number of linear states."""
        return self.A.shape[0]

    @property
    def A_integrator(self) -> np.ndarray:
        """``A_1``: the state ``(x, u)`` in integrator mode, ``du/dt = omega_h*e``."""
        n = self.n
        Z = np.zeros((n + 1, n + 1))
        Z[:n, :n], Z[:n, n] = self.A, self.weight * self.B[:, 0]
        Z[n, :n] = -self.omega_h * self.C[0]
        return Z

    @property
    def A_gain(self) -> np.ndarray:
        """``A_g``: ``dx/dt`` in gain mode, ``u = k_h*e``."""
        return self.A - self.weight * self.k_h * self.B @ self.C

    @property
    def T(self) -> np.ndarray:
        """``(x, u) = T x`` on the gain mode's plane ``u = k_h*e``."""
        return np.vstack([np.eye(self.n), -self.k_h * self.C])

    @property
    def Q_gain(self) -> np.ndarray:
        """``x'Qx >= 0``: the gain mode's flow condition ``omega_h*e**2 >= k_h*e*de/dt``."""
        CtC = self.C.T @ self.C
        return self.omega_h * CtC - self.k_h * _sym(CtC @ self.A_gain)


def hybrid_form(loop: Loop) -> HybridForm:
    """The loop as a :class:`HybridForm`, or :class:`OutOfScope` with the reason.

    The element is reached through its contract: its ``sector()`` (the core's bound, the filter
    behind it, the linear part beside it) and its ``parameters`` (the core's ``alpha``,
    ``omega_h``, ``k_h``); the reading is checked against the element's own describing function
    (``weight*after*N_HIGS + parallel`` at five frequencies, to ``1e-8``).

    Raises
    ------
    OutOfScope
        For a loop with a measured part (an FRD: the LMIs need a model), a linear loop, an element without
        a sector or without HIGS parameters, ``0 < alpha < 1``,
        a filter behind the core, a describing function that is not the reading's, an improper
        linear part seen by the core.

    Examples
    --------
    >>> from higsym.loop import pid_loop
    >>> hybrid_form(pid_loop(1.0)).n
    5
    >>> hybrid_form(pid_loop(0.5))
    Traceback (most recent call last):
    ...
    higsym.certificates.OutOfScope: lmi certificate: alpha = 0.5 (0 < alpha < 1): ...
    """
    where = "lmi certificate"
    if not isinstance(loop, Loop):
        raise TypeError(f"loop must be a higsym.loop.Loop; got {type(loop).__name__}")
    if loop.is_measured:
        names = ", ".join(loop.measured)
        raise OutOfScope(f"{where}: refused: needs a model of the {loop.measured[0]} ({names} measured data, an FRD): "
                         "the LMIs are on the loop's state-space form; the circle criterion can use the data")
    if loop.is_linear:
        raise OutOfScope(f"{where}: the loop is linear (its poles decide; see Loop.linear_system_seen_by_element)")
    sector = loop.element.sector()
    if sector is None:
        raise OutOfScope(f"{where}: {loop.element!r} declares no sector (element.sector() is None)")
    core = _core_parameters(loop.element.parameters)
    if core is None:
        raise OutOfScope(f"{where}: {loop.element!r} names no HIGS core in its parameters (alpha, omega_h, k_h); "
                         "the certificate covers the HIGS family and its architectures")
    alpha, omega_h, k_h = core
    if 0 < alpha < 1:
        raise OutOfScope(f"{where}: alpha = {alpha:g} (0 < alpha < 1): the fractional integrator's state is its "
                         "whole history; a certificate of its compressed memory (a finite sum of exponentials) "
                         "would not carry the compression's error, so none is given (circle criterion only)")
    if not (math.isfinite(sector.upper) and sector.upper > 0 and omega_h > 0 and k_h > 0):
        raise OutOfScope(f"{where}: the sector [0, {sector.upper}] is not that of a HIGS with k_h = {k_h}")
    weight = float(sector.upper) / k_h
    w = omega_h * np.logspace(-2, 2, 5)
    after = np.ones(w.size, complex) if sector.after is None else np.asarray(sector.after(w), complex)
    if np.max(np.abs(after - 1)) > 1e-12:
        raise OutOfScope(f"{where}: a linear filter behind the core (|after - 1| up to {np.max(np.abs(after - 1)):.3g})"
                         " is not in the LMI's state; the certificate covers alpha = 1 (architecture a's filter "
                         "is 1 there) and alpha = 0 with nothing behind the core")
    beside = evaluate(sector.parallel, 1j * w) if sector.parallel is not None else 0.0
    expected = weight * np.asarray(harmonics.describing_function(alpha, omega_h, k_h, w), complex) + beside
    actual = np.asarray(loop.element.describing_function(w), complex)
    if np.max(np.abs(actual - expected)) > 1e-8 * np.max(np.abs(actual)):
        raise OutOfScope(f"{where}: {loop.element!r}'s describing function is not that of weight*HIGS(alpha={alpha:g}, "
                         f"omega_h={omega_h:g}, k_h={k_h:g}) beside its parallel part")
    G0 = loop.linear_system_seen_by_element()
    Gs = control().feedback(G0, sector.parallel) if sector.parallel is not None else G0
    Gs = control().ss(Gs)
    A, B, C, D = (np.atleast_2d(np.asarray(M, dtype=float)) for M in (Gs.A, Gs.B, Gs.C, Gs.D))
    if A.size == 0 or abs(D[0, 0]) > 0:
        raise OutOfScope(f"{where}: the linear part seen by the core has direct feedthrough (D = {D[0, 0]:g}) or no "
                         "state; the flow sets need de/dt as a function of the state")
    return HybridForm(A, B, C, alpha, omega_h, k_h, weight, repr(loop.element))


# --- the LMI ---------------------------------------------------------------------------------------

#: the congruences tried in turn (:func:`_conditioning`): the LMIs are solved in the first coordinates whose
#: answer passes the check; a problem infeasible or failed in all of them is reported from the best
CONDITIONINGS = ("balance", "whiten")


def _conditioning(M: np.ndarray, rate: float, kind: str) -> np.ndarray:
    """A congruence ``S`` (``z = S*z_scaled``) that conditions the LMIs: ``"balance"``, a diagonal balancing of
    ``M``; ``"whiten"``, ``X**-1/2`` for ``M'X + XM = -I`` when ``M`` is Hurwitz (the balancing otherwise).
    Neither changes what is proved: definiteness is kept by a congruence."""
    m = M.shape[0]
    if kind == "whiten" and np.all(np.linalg.eigvals(M).real < 0):
        X = solve_continuous_lyapunov((M / rate).T, -np.eye(m))
        lam, V = np.linalg.eigh(_sym(X))
        if lam.min() > 0 and lam.max() / lam.min() < 1e12:
            return V @ np.diag(lam**-0.5) @ V.T
    _, (scale, _) = matrix_balance(M, separate=True, permute=False)
    return np.diag(scale)


@dataclass
class LMICertificate:
    """The result of :func:`lmi_certificate`.

    ``certified`` only when the solver reported an optimal solution (``status``), its margin
    ``t`` is positive, and the check of the returned matrices passes: ``eigenvalues`` holds the
    smallest eigenvalue of every block that must be positive definite (positivity of ``V`` on
    each cone, decrease in integrator mode on each cone, decrease in gain mode), in the scaled
    coordinates the LMIs were solved in (a congruence, which keeps definiteness); each must exceed
    :data:`EIG_TOL` times the block's norm. ``P`` are the quadratic forms in the loop's
    coordinates ``(x, u)`` (one per cone), ``decay_rate`` the best certified rate [1/s]
    (``decay_rate=True``; negative: the certificate fails by that much), ``reason`` the verdict
    in words.

    Examples
    --------
    >>> import control as ct
    >>> from higsym import HIGS
    >>> s = ct.tf("s")
    >>> c = lmi_certificate(Loop(1 / ((s + 1) * (s + 2)), HIGS(1, 2), pre=3.0))
    >>> c.certified, c.status
    (True, 'optimal')
    """

    certified: bool
    reason: str
    status: str
    solver: str
    pieces: int
    margin: float
    eigenvalues: dict = field(repr=False)
    P: list = field(repr=False)
    form: HybridForm = field(repr=False)
    decay_rate: float | None = None

    def __str__(self) -> str:
        return ("certified" if self.certified else "not certified") + f": {self.reason}"


def _solve_any(form: HybridForm, pieces: int, shift: float, solvers) -> tuple:
    """:func:`_solve` in each of :data:`CONDITIONINGS` until one passes the check; else the best optimal answer."""
    best = None
    for kind in CONDITIONINGS:
        answer = _solve(form, pieces, shift, solvers, kind)
        if _passes(answer[0], answer[2], answer[3]):
            return answer
        if best is None or (answer[0] == "optimal" and (best[0] != "optimal" or answer[2] > best[2])):
            best = answer
    return best


def _solve(form: HybridForm, pieces: int, shift: float, solvers, conditioning: str = "balance") -> tuple:
    """One LMI at the decay rate ``shift`` [1/s]: ``(status, solver, t, eigenvalues, P in loop coordinates)``."""
    cp = _solver_module()
    n = form.n
    A1, Ag = form.A_integrator, form.A_gain
    rate = max(float(np.max(np.abs(np.linalg.eigvals(A1)))), float(np.max(np.abs(np.linalg.eigvals(Ag)))),
               form.omega_h, 1e-12)
    S, Sx = _conditioning(A1, rate, conditioning), _conditioning(Ag, rate, conditioning)
    A1s = np.linalg.solve(S, A1 @ S) / rate + (shift / rate) * np.eye(n + 1)
    Ags = np.linalg.solve(Sx, Ag @ Sx) / rate + (shift / rate) * np.eye(n)
    Ts = np.linalg.solve(S, form.T @ Sx)
    Qg = Sx.T @ form.Q_gain @ Sx
    Qg = Qg / max(np.linalg.norm(Qg), 1e-300)
    ce = np.concatenate([-form.C[0], [0.0]]) @ S  # e = ce z, u = cu z (scaled z)
    cu = np.concatenate([np.zeros(n), [1.0]]) @ S
    k = form.k_h
    theta = np.linspace(0.0, 1.0, pieces + 1)
    I1, In = np.eye(n + 1), np.eye(n)
    P0 = cp.Variable((n + 1, n + 1), symmetric=True)
    t = cp.Variable()
    cons, P, forms, mult, links = [], [P0], [], [], []
    for j in range(1, pieces):  # continuity across the ray u = theta_j*k*e: P_j - P_{j-1} = h'l + l'h
        h = (cu - theta[j] * k * ce).reshape(1, -1)
        h = h / np.linalg.norm(h)
        lj = cp.Variable((1, n + 1))
        links.append((h, lj))
        P.append(P[-1] + h.T @ lj + lj.T @ h)
    whole = [M / np.linalg.norm(M) for M in (_sym(np.outer(cu, ce)), _sym(np.outer(k * ce - cu, ce)),
                                             _sym(np.outer(cu, k * ce - cu)))]
    for i in range(pieces):
        Ea = _sym(np.outer(cu - theta[i] * k * ce, ce))
        Eb = _sym(np.outer(theta[i + 1] * k * ce - cu, ce))
        Ec = _sym(np.outer(cu - theta[i] * k * ce, theta[i + 1] * k * ce - cu))  # the cone's own sector form
        E = [M / np.linalg.norm(M) for M in (Ea, Eb, Ec)] + (whole if pieces > 1 else [])  # the sector's hold too
        m = len(E)
        sig, tau = cp.Variable(m, nonneg=True), cp.Variable(m, nonneg=True)
        pos = P[i] - sum(sig[j] * E[j] for j in range(m))
        dec = -(A1s.T @ P[i] + P[i] @ A1s + sum(tau[j] * E[j] for j in range(m)))
        cons += [pos >> I1, (dec + dec.T) / 2 >> t * I1, P[i] << KAPPA * I1, sig <= MULTIPLIER_BOUND,
                 tau <= MULTIPLIER_BOUND]
        forms.append(E)
        mult.append((sig, tau))
    tg = cp.Variable(nonneg=True)
    Pg = Ts.T @ P[-1] @ Ts
    decg = -(Ags.T @ Pg + Pg @ Ags + tg * Qg)
    cons += [(decg + decg.T) / 2 >> t * In, tg <= MULTIPLIER_BOUND]
    problem = cp.Problem(cp.Maximize(t), cons + [t <= 1])  # only the sign matters: a bounded objective solves better
    status, used = "not solved", ""
    for name in solvers:
        if name not in cp.installed_solvers():
            continue
        used = name
        try:
            with warnings.catch_warnings():  # an inaccurate solution is reported by its status, not a warning
                warnings.simplefilter("ignore")
                problem.solve(solver=name)
            status = problem.status
        except cp.error.SolverError as exc:
            status = f"solver error ({exc})"
        if status == "optimal":
            break
    if used == "":
        raise ImportError(f"lmi certificate: none of the solvers {', '.join(solvers)} is installed "
                          "(pip install 'higsym[lmi]')")
    if P0.value is None:
        return status, used, math.nan, {}, []
    # the check, in numpy, of the matrices returned: rebuild every P_i from P_0 and the links
    Pv = [_sym(np.asarray(P0.value))]
    for h, lj in links:
        L = np.asarray(lj.value).reshape(1, -1)
        Pv.append(Pv[-1] + h.T @ L + L.T @ h)
    eig = {}
    for i, (E, (sig, tau)) in enumerate(zip(forms, mult)):
        sv, tv = np.maximum(0.0, np.asarray(sig.value)), np.maximum(0.0, np.asarray(tau.value))
        pos = Pv[i] - sum(sv[j] * E[j] for j in range(len(E)))
        dec = -_sym(A1s.T @ Pv[i] + Pv[i] @ A1s + sum(tv[j] * E[j] for j in range(len(E))))
        eig[f"V > 0 on cone {i}"] = float(np.linalg.eigvalsh(pos)[0]) / max(np.linalg.norm(pos, 2), 1e-300)
        eig[f"dV/dt < 0, integrator mode, cone {i}"] = float(np.linalg.eigvalsh(dec)[0]) / max(np.linalg.norm(dec, 2),
                                                                                                1e-300)
    Pg = Ts.T @ Pv[-1] @ Ts
    decg = -_sym(Ags.T @ Pg + Pg @ Ags + max(0.0, float(tg.value)) * Qg)
    eig["dV/dt < 0, gain mode"] = float(np.linalg.eigvalsh(decg)[0]) / max(np.linalg.norm(decg, 2), 1e-300)
    Sinv = np.linalg.inv(S)
    return status, used, float(t.value), eig, [Sinv.T @ Pi @ Sinv for Pi in Pv]


def _passes(status: str, t: float, eig: dict) -> bool:
    return status == "optimal" and t > 0 and bool(eig) and all(v > EIG_TOL for v in eig.values())


def lmi_certificate(loop: Loop, pieces: int = 4, decay_rate: bool = False, solvers=SOLVERS) -> LMICertificate:
    """Search a (piecewise) quadratic Lyapunov function for the loop's HIGS (module docstring).

    Parameters
    ----------
    loop : Loop
        A loop whose element is in the certificate's scope (:func:`hybrid_form`; else
        :class:`OutOfScope` with the reason).
    pieces : int
        The number of cones the sector is split into, 1 to 8 (1: one quadratic form; 4, the default,
        certifies type-1 loops that one form does not, e.g. ``1/(s*(s + 1))`` with ``HIGS(1, 2)``).
        When that problem gives no certificate, one form is tried too (it is contained in the
        problem with cones, but its numerics may succeed where those fail); ``result.pieces``
        says which certified.
    decay_rate : bool
        Also find, by bisection, the best rate the form can certify (``result.decay_rate``,
        1/s; negative: by how much the certificate fails). About 10 to 20 more solves.
    solvers : sequence of str
        cvxpy solver names, tried in turn until one reports an optimal solution.

    Returns
    -------
    LMICertificate

    Raises
    ------
    OutOfScope
        Where the certificate does not apply (:func:`hybrid_form`).
    ImportError
        When cvxpy or every solver is missing (``pip install 'higsym[lmi]'``).

    Examples
    --------
    >>> import control as ct
    >>> from higsym import HIGS
    >>> s = ct.tf("s")
    >>> lmi_certificate(Loop(1 / ((s + 1) * (s + 2)), HIGS(1, 2), pre=3.0)).certified
    True
    >>> lmi_certificate(Loop(1 / ((s + 1) * (s + 2)), HIGS(1, 2), pre=3.0), pieces=0)
    Traceback (most recent call last):
    ...
    ValueError: pieces must be an integer in [1, 8]; got 0
    """
    pieces = _params.check_integer("pieces", pieces, 1, 8)
    form = hybrid_form(loop)
    if form.alpha == 0:  # the linear gain min(omega_h, k_h): the closed loop's poles decide, exactly
        g = min(form.omega_h, form.k_h)
        poles = np.linalg.eigvals(form.A - form.weight * g * form.B @ form.C)
        rate = float(-np.max(poles.real))
        ok = rate > 0
        return LMICertificate(ok, f"alpha = 0: the linear gain {g:g}; closed-loop poles' largest real part "
                              f"{-rate:.4g}", "exact", "eigenvalues", 0, rate, {"-max Re(pole)": rate}, [], form,
                              rate if decay_rate else None)
    status, used, t, eig, P = _solve_any(form, pieces, 0.0, solvers)
    ok = _passes(status, t, eig)
    if not ok and pieces > 1:  # one form is contained in the problem with cones: its numerics may succeed
        one = _solve_any(form, 1, 0.0, solvers)
        if _passes(one[0], one[2], one[3]):
            (status, used, t, eig, P), ok, pieces = one, True, 1
    if ok:
        reason = f"a {'quadratic' if pieces == 1 else f'{pieces}-piece quadratic'} Lyapunov function; margin {t:.3g}"
    elif status != "optimal":
        reason = f"the solver ({used}) reported {status!r}: no certificate is read from it"
    elif not (t > 0):
        reason = f"the LMIs are infeasible: the best margin is {t:.3g} (must be > 0)"
    else:
        worst = min(eig, key=eig.get)
        reason = f"the returned matrices fail the check: {worst} has eigenvalue {eig[worst]:.3g} (relative)"
    rate = None
    if decay_rate:
        rate = _best_rate(form, pieces, solvers, t > 0 and ok)
        reason += f"; best certified decay rate {rate:.4g} 1/s"
    return LMICertificate(ok, reason, status, used, pieces, t, eig, P, form, rate)


def _best_rate(form: HybridForm, pieces: int, solvers, certified: bool) -> float:
    """The largest ``lambda`` [1/s] with the LMIs feasible for ``A + lambda*I``: decades, then 8 geometric bisections.

    Certified: the largest feasible ``lambda > 0`` (up to the loop's fastest rate); not certified:
    the feasible ``lambda < 0`` nearest to 0 (``-inf`` if even the fastest rate is not; to 1e-9 of
    that rate), so that a small shortfall is told from a large one.
    """
    scale = max(float(np.max(np.abs(np.linalg.eigvals(form.A_integrator)))), form.omega_h)
    sign = 1.0 if certified else -1.0

    def feasible(magnitude):  # the first solver only: a failed solve counts as infeasible (a conservative rate)
        status, _, t, eig, _ = _solve_any(form, pieces, sign * magnitude, solvers[:1])
        return _passes(status, t, eig)

    # the magnitudes scale*10**-k: certified, the first feasible one from above; else the last feasible one
    previous = None
    for k in range(10):
        m = scale * 10.0**-k
        ok = feasible(m)
        if certified and ok:
            if previous is None:
                return m
            lo, hi = m, previous  # feasible, infeasible
            break
        if not certified and not ok:
            if previous is None:
                return -math.inf
            lo, hi = previous, m  # feasible (larger growth allowed), infeasible
            break
        previous = m
    else:
        return sign * (scale * 1e-9 if not certified else 0.0)
    for _ in range(8):
        mid = math.sqrt(lo * hi)
        lo, hi = (mid, hi) if feasible(mid) else (lo, mid)
    return sign * lo


# --- every certificate at once ----------------------------------------------------------------------

@dataclass
class Certification:
    """What every certificate says of a loop (:func:`certify`): the circle criterion and the LMI.

    ``certified`` when one of them certifies; ``by`` lists those that do; ``reasons`` holds each
    one's verdict or refusal in words.

    Examples
    --------
    >>> import control as ct
    >>> from higsym import HIGS
    >>> s = ct.tf("s")
    >>> c = certify(Loop(1 / ((s + 1) * (s + 2)), HIGS(1, 2), pre=3.0), lmi=False)
    >>> c.certified, c.by
    (True, ['circle'])
    """

    circle: CircleCriterion | None
    lmi: LMICertificate | None
    reasons: dict

    @property
    def by(self) -> list:
        """The certificates that certify the loop."""
        return [name for name, c in (("circle", self.circle), ("lmi", self.lmi)) if c is not None and c.certified]

    @property
    def certified(self) -> bool:
        """Whether any certificate certifies the loop."""
        return bool(self.by)


def certify(loop: Loop, lmi: bool = True, pieces: int = 4, decay_rate: bool = False) -> Certification:
    """The circle criterion and (``lmi=True``, cvxpy installed) :func:`lmi_certificate`, with the reasons.

    Each certificate is tried on its own: one that does not apply (out of scope, solver missing, a
    measured part the LMI cannot use) is ``None`` with its reason, and the other still answers. A loop
    with a measured part (an FRD) gets the circle criterion from the data (the worst case over the
    interpolation's error bound, :func:`higsym.loop.circle_criterion`) and the LMI's refusal.

    Examples
    --------
    >>> from higsym.loop import pid_loop
    >>> c = certify(pid_loop(0.5))
    >>> c.certified, c.reasons["lmi"].split(":")[0]
    (False, 'lmi certificate')
    >>> import control as ct
    >>> from higsym import HIGS
    >>> from higsym.loop import Loop
    >>> w = np.logspace(-3, 4, 2000)
    >>> measured = Loop(ct.frd(1 / ((1j * w + 1) * (1j * w + 2)), w), HIGS(1, 2), pre=3.0)
    >>> c = certify(measured)
    >>> c.by, c.reasons["lmi"].split(": ")[1]
    (['circle'], 'refused')
    """
    if not isinstance(loop, Loop):
        raise TypeError(f"loop must be a higsym.loop.Loop; got {type(loop).__name__}")
    reasons = {}
    try:
        circle = circle_criterion(loop)
        reasons["circle"] = str(circle)
    except (TypeError, ValueError) as exc:  # no sector; measured parts without a common frequency range
        circle, reasons["circle"] = None, f"circle criterion: refused: {exc}"
    cert = None
    if not lmi:
        reasons["lmi"] = "lmi certificate: not asked for"
    else:
        try:
            cert = lmi_certificate(loop, pieces=pieces, decay_rate=decay_rate)
            reasons["lmi"] = str(cert)
        except (OutOfScope, ImportError) as exc:
            reasons["lmi"] = str(exc)
    return Certification(circle, cert, reasons)


__all__ = ["CONDITIONINGS", "Certification", "EIG_TOL", "HybridForm", "KAPPA", "LMICertificate", "MULTIPLIER_BOUND",
           "OutOfScope", "SOLVERS", "certify", "hybrid_form", "lmi_available", "lmi_certificate"]
