"""The generalized architectures' linear filters in the time domain (Section III.C).

* :func:`fractional_low_pass`: the causal filter ``(1 + s/omega_r)**-order`` of a signal at
  rest before ``t[0]``: the complementary filter of architecture a (``order = 1 - alpha``)
  and, at ``order = 1``, the first-order low-pass filter of architecture b. Exact for the
  piecewise-linear interpolant of the samples (product integration), so second order in the step.
"""

from __future__ import annotations

import numpy as np
from scipy.signal import fftconvolve

from .operators import check_causal, check_order, hat_weights, product_weights


def fractional_low_pass(x, h: float, order: float, omega_r: float) -> np.ndarray:
    """``(1 + s/omega_r)**-order`` applied causally to samples ``x(t0 + j*h)`` (at rest before ``t0``).

    ``y_j = int_0^{t_j - t_0} g(t) x(t_j - t) dt`` with ``x`` linear between samples: with the
    moments of :func:`product_weights` (``g`` times ``omega_r**order``), ``y_j = sum_k x_{j-k}*(A_k - B_k) + x_{j-k-1}*B_k``
    (``k < j``), applied at once by FFT convolution. ``order = 0`` is the identity, ``order = 1``
    the first-order low-pass filter ``1/(1 + s/omega_r)``.
    """
    q = check_order(order)
    x = check_causal(x, h)
    if not (np.isfinite(omega_r) and omega_r > 0):
        raise ValueError(f"omega_r must be positive and finite (0 < omega_r < inf); got {omega_r!r}")
    if q == 0:
        return x.copy()
    A, B = product_weights(q, float(omega_r), float(h), x.size)
    # the sums stop at k < j: remove the k = j term of A - B (x_0 at lag j)
    y = fftconvolve(x, hat_weights(A, B))[: x.size] - x[0] * (A - B)
    return y * float(omega_r) ** q


__all__ = ["fractional_low_pass"]
