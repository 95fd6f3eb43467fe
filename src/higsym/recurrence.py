"""The loop's linear parts as a sampled recurrence: their exact discretization and the state kernels.

:func:`discretize` gives ``x+ = Phi x + Gamma u_j + Lambda s_j`` for inputs linear between samples (the
matrix exponential kept for the last matrices and steps), :func:`rows_matmul` the long, narrow products
without BLAS threads, :func:`linear_states` the states of a linear loop on every sample and
:func:`advance_python` (compiled: ``advance_compiled``) one step of a loop around an element, as
:meth:`higsym.loop.Loop.simulate` runs them.
"""
from __future__ import annotations

import numpy as np
from scipy.linalg import expm

from .timedomain.blocks import feedback

try:  # the linear loop's recurrence compiled (higsym[fast]); numpy otherwise
    import numba
except ImportError:  # pragma: no cover - the test extra installs numba
    numba = None

#: the last discretizations (:func:`discretize`): ``expm``'s matrix, by the matrices' bytes and the step
DISCRETIZED: dict = {}


def discretize(A: np.ndarray, B: np.ndarray, h: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(Phi, Gamma, Lambda)``: ``x+ = Phi x + Gamma u_j + Lambda s_j`` for ``u = u_j + (t - t_j)*s_j``.

    The matrix exponential is kept for the 32 matrices and steps used last (a step study, both
    variants and every element in the same linear parts ask for it again); each call returns views
    of a fresh copy, laid out as without the cache.

    Examples
    --------
    >>> Phi, Gamma, Lam = discretize(np.array([[-1.0]]), np.array([[1.0]]), 0.5)
    >>> # x' = -x + u: Phi = exp(-h), Gamma = 1 - exp(-h), Lambda = h - (1 - exp(-h)) for the ramp's slope
    >>> bool(np.allclose([Phi[0, 0], Gamma[0, 0], Lam[0, 0]], [np.exp(-0.5), 1 - np.exp(-0.5), np.exp(-0.5) - 0.5]))
    True
    """
    n, m = A.shape[0], B.shape[1]
    key = (A.shape, B.shape, A.tobytes(), B.tobytes(), float(h))
    E = DISCRETIZED.get(key)
    if E is None:
        M = np.zeros((n + 2 * m, n + 2 * m))
        M[:n, :n], M[:n, n:n + m], M[n:n + m, n + m:] = A * h, B * h, np.eye(m)
        E = expm(M)
        if len(DISCRETIZED) >= 32:
            DISCRETIZED.pop(next(iter(DISCRETIZED)))
        DISCRETIZED[key] = E
    E = E.copy()
    return E[:n, :n], E[:n, n:n + m], E[:n, n + m:] * h




#: rows per product in :func:`rows_matmul`
ROWS = 1024


def rows_matmul(a: np.ndarray, B: np.ndarray) -> np.ndarray:
    """``a @ B`` for a long, narrow ``a``, in blocks of :data:`ROWS` rows: the same numbers as one product (each
    row's sums are BLAS's either way), without the threads BLAS starts for the whole array, which on this
    kind of product spin for 5-10 times the arithmetic's CPU time.

    Examples
    --------
    >>> a = np.arange(6.0).reshape(3, 2)
    >>> bool(np.array_equal(rows_matmul(a, np.array([[1.0], [2.0]])), a @ np.array([[1.0], [2.0]])))
    True
    """
    out = np.empty((a.shape[0], B.shape[1]))
    for i in range(0, a.shape[0], ROWS):
        np.matmul(a[i:i + ROWS], B, out=out[i:i + ROWS])
    return out


def _linear_states_python(Phi: np.ndarray, x0: np.ndarray, U: np.ndarray) -> np.ndarray:
    """``X[j]``, the state at sample ``j`` of ``x[j+1] = Phi x[j] + U[j]`` from ``x0`` (the linear loop)."""
    N = U.shape[0]
    X = np.empty((N, x0.size))
    x = x0.copy()
    for j in range(N):
        X[j] = x
        if j + 1 < N:
            x = Phi @ x + U[j]
    return X


def advance_python(Phi, X, KX, g_w, l_w, c_v, z_v, j, w, dw):
    """``X[j+1] = Phi X[j] + KX[j] + g_w*w + l_w*dw``; returns the element's next input ``c_v X[j+1] + z_v[j+1]``."""
    x = Phi @ X[j] + KX[j] + g_w * w + l_w * dw
    X[j + 1] = x
    return float(c_v @ x) + z_v[j + 1]


if numba is not None:
    _linear_states_compiled = numba.njit(cache=True)(_linear_states_python)
    advance_compiled = feedback  # the fused loop's own update (compiled), the same arithmetic
else:  # pragma: no cover - the test extra installs numba
    _linear_states_compiled = advance_compiled = None

#: whether the loop's linear update runs compiled by default (numba installed)
COMPILED = numba is not None


def linear_states(Phi: np.ndarray, x0: np.ndarray, U: np.ndarray, compiled: bool = True) -> np.ndarray:
    """The linear loop's states on every sample, compiled (numba) where available and ``compiled``.

    Examples
    --------
    >>> X = linear_states(np.array([[0.5]]), np.array([1.0]), np.zeros((4, 1)))
    >>> X.ravel().tolist()
    [1.0, 0.5, 0.25, 0.125]
    """
    if compiled and _linear_states_compiled is not None and x0.size:
        return _linear_states_compiled(np.ascontiguousarray(Phi), np.ascontiguousarray(x0), np.ascontiguousarray(U))
    return _linear_states_python(Phi, x0, U)



# advance_python and advance_compiled are the step Loop.simulate runs, not an API of their own
__all__ = ["discretize", "rows_matmul", "linear_states", "COMPILED", "ROWS", "DISCRETIZED"]
