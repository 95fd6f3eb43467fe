"""Cut-off tuning of the fractional-order HIGS (Section IV), derived with SymPy.

The paper picks, for each alpha, the omega_h that gives the fractional-order HIGS "a same
cut-off frequency (omega_cf = 1) as H" and lists omega_h = -, 0.874, 0.794, 0.716, 0.743,
0.874, 1 for alpha = 0, 0.1, 0.2, 0.4, 0.7, 0.9, 1 (k_h = 1). The definition that reproduces
that list is: **the cut-off frequency is where the switching angle is gamma = pi/2** (the
integrator branch meets the sector bound ``k_h*e`` exactly at the input's peak). For the HIGS
(alpha = 1) it is ``omega_h/k_h``, where the integrator ``omega_h/s`` crosses the gain ``k_h``.
By eq. ``eq:gamma``, ``gamma = pi/2`` iff ``Q = K``, which solves to

    ``omega_h = k_h*omega_cf**alpha/(cos(pi*alpha/2) + sin(pi*alpha/2))``.

At alpha = 0 the fractional-order HIGS is the linear gain ``min(omega_h, k_h)`` at every
frequency (``D^1`` of the input is in phase with ``de/dt``, so one branch holds throughout), so
no omega_h gives it a cut-off frequency and the paper lists "-"; the formula's limit,
``omega_h = k_h``, is where the two branches coincide.
"""

from __future__ import annotations

import sympy as sp

from .symbols import K, Q, e_hat, omega, omega_cf, omega_h


def cutoff_condition() -> sp.Eq:
    """``gamma(omega_cf) = pi/2``, i.e. ``tan(gamma/2) = Q/K = 1`` (eq. ``eq:gamma``).

    Examples
    --------
    >>> cutoff_condition().lhs
    e_hat*k_h - e_hat*omega_h*cos(pi*alpha/2)/omega_cf**alpha
    """
    return sp.Eq(Q.subs(omega, omega_cf), K.subs(omega, omega_cf))


def cutoff_omega_h() -> sp.Expr:
    """``omega_h(alpha, k_h, omega_cf)`` solving :func:`cutoff_condition`.

    Examples
    --------
    >>> from higsym.symbolic.symbols import alpha, k_h, omega_cf
    >>> round(float(cutoff_omega_h().subs({alpha: 0.4, k_h: 1, omega_cf: 1})), 3)   # the paper's 0.716
    0.716
    """
    (root,) = sp.solve(cutoff_condition(), omega_h)
    return sp.simplify(root.subs(e_hat, 1))


__all__ = ["cutoff_condition", "cutoff_omega_h"]
