"""Whole sample loops in one compiled call: an element's runner and the loop's state update it drives.

:meth:`higsym.loop.Loop.simulate` steps the element's runner once per sample and, from its output,
advances the loop's linear parts to the element's next input (:func:`feedback`). A runner that
offers ``run_loop(feed)`` takes that whole loop itself: ``feed`` is a :class:`LoopFeed` (the
loop's discretized matrices and the arrays to fill), the runner fills ``feed.w`` and ``feed.mode``
for every sample and ``feed.X`` behind them, and returns the number of samples it took (all of
them, or fewer when the last one's output is not finite: the loop then raises the
``FloatingPointError`` that names the element, the time and the input). The contract is optional
(docs/your_own_element.md); a runner without it is stepped in Python.

The runners of higsym offer it through one compiled kernel, :func:`run_block`, that knows their
parts by a code: the core (:data:`CORE_HIGS`, the fractional-order HIGS's compiled
:class:`~higsym.timedomain.stepper.Stepper`; :data:`CORE_RESET`, the reset element's exact runner)
and up to two streaming filters of a :class:`~higsym.composite.Composite` (:data:`FILTER_IDENTITY`,
:data:`FILTER_ORDER1`, :data:`FILTER_COMPRESSED`, :data:`FILTER_FULL`). :func:`run_block` performs
the same floating-point operations in the same order as the Python steps and the loop's compiled
update (:func:`feedback`), so the fused loop reproduces the per-sample loop bit for bit (the tests
hold the two to 0 difference, the same modes and events). Every state stays in the runner's own
arrays and attributes (the kernel reads them at the start and writes them back), so a runner
stepped in Python after a fused block (or before one) continues seamlessly.

A block that cannot finish a sample for want of room (the stepper's event record) returns early
with a status; :func:`drive` grows the room and resumes, and raises what the Python step raises
for a full memory, a non-finite state or a failed root search.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .. import _params
from . import _kernels as K
from ._kernels import jit
from .simulator import REL_TOL_E, REL_TOL_R, REL_TOL_U

#: core codes of :func:`run_block`
CORE_HIGS, CORE_RESET = 1, 2
#: filter codes of :func:`run_block` (0: no filter)
FILTER_NONE, FILTER_IDENTITY, FILTER_ORDER1, FILTER_COMPRESSED, FILTER_FULL = 0, 1, 2, 3, 4
#: the composite's float slots: weight, parallel gain, step, the impulses into the filters and their corners,
#: the runner's sample counter (read and written back), a lead's high-frequency gain ``a`` behind it all
#: (``w -> a*w + (1 - a)*LP(w)``, :meth:`Block.set_lead`), and whether the loop's step is split at a reset
#: core's jumps (a bare reset runner, :meth:`Block.split_at_jumps`)
C_WEIGHT, C_GAIN, C_H, C_AFTER_IMPULSE, C_AFTER_WR, C_PAR_IMPULSE, C_PAR_WR, C_J, C_LEAD_A, C_SPLIT = range(10)
NC = 10
#: an order-1 filter's slots: output, last input, started, and its update's coefficients
F_Y, F_X, F_STARTED, F_E, F_A, F_B = range(6)
NF = 6
#: the reset runner's slots: omega_r, gamma_r, k, h, the full step's (exp(-z), p, g), the state x, the last
#: input v (with a flag: none yet), the reset count, the last step's jump (theta, size, flag) and the state
#: just after it (:func:`reset_amend` flows on from there)
(R_WR, R_GAMMA, R_K, R_H, R_EZ, R_P, R_G, R_X, R_V, R_HAS_V, R_RESETS, R_THETA, R_SIZE, R_JUMPED,
 R_AFTER) = range(15)
NR = 15
#: statuses of :func:`run_block` besides the stepper's (``_kernels.OK`` ... ``_kernels.NEED_ROOM``)
FILTER_FULL_STATUS = 6


@dataclass
class LoopFeed:
    """What a loop hands to a runner's ``run_loop``:
    ``X[j+1] = Phi X[j] + KX[j] + g_w*w[j] + l_w*(w[j] - w[j-1] - J_j)`` (the last term 0 at ``j = 0``;
    ``J_j`` the output's jumps inside the step that ends at sample ``j``), and
    the element's next input ``v[j+1] = c_v . X[j+1] + z_v[j+1]`` (:func:`feedback`); ``v0`` is the first
    input. The runner fills ``w`` and ``mode`` (``int8``) for every sample and ``X[1:]``; a reset runner also
    its jumps into ``jump_theta``, ``jump_size`` where these have a slot per sample (:meth:`open_loop` with
    ``jumps=True``; ``theta = -1``: no jump). ``A`` and ``b_w`` are the linear parts' own matrix and the
    column through which the element's output enters them (``dX/dt = A X + b_w*w + ...``): where the output
    jumps by ``J`` at the fraction ``theta`` of a step, the step is split there (:func:`split_at_jump`:
    ``X[j+1]`` gains ``J*int_0^((1 - theta)*h) exp(A s) ds b_w`` and the element's input is taken anew);
    empty (an open-loop feed) they split nothing.

    Examples
    --------
    >>> feed = LoopFeed.open_loop(np.array([1.0, 2.0]))      # no loop: the inputs given
    >>> feed.v0, feed.X.shape
    (1.0, (2, 0))
    """

    Phi: np.ndarray
    X: np.ndarray
    KX: np.ndarray
    g_w: np.ndarray
    l_w: np.ndarray
    c_v: np.ndarray
    z_v: np.ndarray
    w: np.ndarray
    mode: np.ndarray
    v0: float
    jump_theta: np.ndarray = field(default_factory=lambda: np.zeros(1))
    jump_size: np.ndarray = field(default_factory=lambda: np.zeros(1))
    A: np.ndarray = field(default_factory=lambda: np.zeros((0, 0)))
    b_w: np.ndarray = field(default_factory=lambda: np.zeros(0))

    @property
    def size(self) -> int:
        """The number of samples."""
        return int(self.w.size)

    def split(self, j: int, tau: float, size: float, compiled: bool = True) -> float:
        """Split the step that ends at sample ``j`` at a jump of the element's output by ``size``, ``tau`` before
        the sample (:func:`split_at_jump`, compiled or in Python); returns the element's input at ``j`` anew.
        A feed without ``b_w`` (no loop) returns it unchanged.

        Examples
        --------
        >>> feed = LoopFeed.open_loop(np.array([1.0, 2.0]))
        >>> feed.split(1, 0.5, 3.0)
        2.0
        """
        if not self.b_w.size:
            return float(self.z_v[j]) + float(self.c_v @ self.X[j]) if self.c_v.size else float(self.z_v[j])
        run = split_at_jump if compiled else K.python(split_at_jump)
        return float(run(self.A, self.b_w, float(tau), float(size), self.X, int(j), self.c_v, self.z_v,
                         np.empty(self.b_w.size)))

    @classmethod
    def open_loop(cls, v: np.ndarray, jumps: bool = False) -> LoopFeed:
        """A feed without a loop: the element's inputs are the samples ``v`` (``jumps``: record a reset runner's)."""
        v = np.ascontiguousarray(v, dtype=float)
        N = v.size
        feed = cls(np.zeros((0, 0)), np.zeros((N, 0)), np.zeros((N, 0)), np.zeros(0), np.zeros(0), np.zeros(0), v,
                   np.empty(N), np.empty(N, dtype=np.int8), float(v[0]) if N else 0.0)
        if jumps:
            feed.jump_theta, feed.jump_size = np.full(N, -1.0), np.zeros(N)
        return feed


@jit
def feedback(Phi, X, KX, g_w, l_w, c_v, z_v, j, w, dw):
    """``X[j+1] = Phi X[j] + KX[j] + g_w*w + l_w*dw`` in scalar loops; returns ``c_v . X[j+1] + z_v[j+1]``.

    Examples
    --------
    >>> X = np.zeros((2, 1))
    >>> float(feedback(np.eye(1), X, np.zeros((2, 1)), np.ones(1), np.zeros(1), np.ones(1), np.zeros(2), 0, 3.0, 0.0))
    3.0
    """
    n = X.shape[1]
    v = z_v[j + 1]
    for a in range(n):
        acc = KX[j, a] + g_w[a] * w + l_w[a] * dw
        for b in range(n):
            acc += Phi[a, b] * X[j, b]
        X[j + 1, a] = acc
        v += c_v[a] * acc
    return v


@jit
def hold_response(A, b, tau, out):
    """``out = int_0^tau exp(A*s) ds b``: the linear parts' state at the end of ``tau`` after a unit step of the
    input whose column is ``b`` (the exact discretization of the piece of a step after a jump).

    The augmented exponential ``exp([[A, b], [0, 0]]*tau) = [[E, out], [0, 1]]`` by scaling and squaring:
    ``tau`` halved until ``|A|*tau/2**s <= 1/2`` (infinity norm), 18 Taylor terms there (the next one below
    ``1e-21`` of the first), then ``s`` squarings ``out <- E out + out``, ``E <- E E``. Scalar loops, so that
    the compiled and the Python runs do the same operations in the same order.

    Examples
    --------
    >>> out = np.zeros(1)
    >>> hold_response(np.array([[-2.0]]), np.array([1.0]), 0.5, out)
    >>> bool(abs(out[0] + math.expm1(-1.0) / 2) < 1e-15 * out[0])          # (1 - exp(-2*0.5))/2
    True
    """
    n = b.size
    norm = 0.0
    for a in range(n):
        row = 0.0
        for c in range(n):
            row += abs(A[a, c])
        norm = max(norm, row)
    norm *= tau
    s = 0
    while norm > 0.5:
        norm *= 0.5
        s += 1
    dt = tau / 2.0 ** s
    E, P, Q = np.eye(n), np.eye(n), np.empty((n, n))
    term, nxt = np.empty(n), np.empty(n)
    for a in range(n):
        term[a] = dt * b[a]
        out[a] = term[a]
    for k in range(1, 19):
        for a in range(n):  # P <- P (A dt)/k: the k-th term of exp(A dt)
            for c in range(n):
                acc = 0.0
                for m in range(n):
                    acc += P[a, m] * A[m, c]
                Q[a, c] = acc * dt / k
        for a in range(n):  # term <- (A dt) term/(k + 1): the k-th term of the integral
            acc = 0.0
            for m in range(n):
                acc += A[a, m] * term[m]
            nxt[a] = acc * dt / (k + 1)
        for a in range(n):
            term[a] = nxt[a]
            out[a] += term[a]
            for c in range(n):
                P[a, c] = Q[a, c]
                E[a, c] += Q[a, c]
    for _ in range(s):
        for a in range(n):
            acc = out[a]
            for m in range(n):
                acc += E[a, m] * out[m]
            nxt[a] = acc
        for a in range(n):
            out[a] = nxt[a]
            for c in range(n):
                acc = 0.0
                for m in range(n):
                    acc += E[a, m] * E[m, c]
                Q[a, c] = acc
        for a in range(n):
            for c in range(n):
                E[a, c] = Q[a, c]


@jit
def split_at_jump(A, b_w, tau, size, X, j, c_v, z_v, scratch):
    """The loop's step that ends at sample ``j`` split at a jump of the element's output by ``size``, ``tau``
    before the sample: ``X[j] += size*int_0^tau exp(A s) ds b_w`` (:func:`hold_response`; the step was
    taken with the output before the jump continued); returns the element's input there anew,
    ``c_v . X[j] + z_v[j]``.

    Examples
    --------
    >>> X = np.zeros((2, 1))
    >>> v = split_at_jump(np.zeros((1, 1)), np.ones(1), 0.25, 2.0, X, 1, np.ones(1), np.zeros(2), np.zeros(1))
    >>> float(v), X[1].tolist()
    (0.5, [0.5])
    """
    hold_response(A, b_w, tau, scratch)
    v = z_v[j]
    for a in range(b_w.size):
        X[j, a] += size * scratch[a]
        v += c_v[a] * X[j, a]
    return v


@jit
def exp_step(z):
    """``(exp(-z), (1 - exp(-z))/z, (z - 1 + exp(-z))/z**2)`` without cancellation (the reset flow's; higsym.reset
    runs the same function in Python).

    Examples
    --------
    >>> [round(float(c), 12) for c in exp_step(0.0)]
    [1.0, 1.0, 0.5]
    """
    if z == 0.0:
        return 1.0, 1.0, 0.5
    if z < 0.25:
        term, g, k = 0.5, 0.0, 0
        while True:  # g = sum_k (-z)**k/(k + 2)!
            g += term
            k += 1
            term *= -z / (k + 2)
            if abs(term) < 1e-18 * abs(g):
                break
        return math.exp(-z), -math.expm1(-z) / z, g
    return math.exp(-z), -math.expm1(-z) / z, (z + math.expm1(-z)) / (z * z)


@jit
def _reset_flow(wr, x, a, b, dt, ez, p, g):
    return ez * x + dt * (a * p + (b - a) * g)


@jit
def reset_step(v, rs):
    """One sample of :class:`higsym.reset.ResetRunner` on its slots ``rs`` (``R_*``); returns ``k*x``.

    Examples
    --------
    >>> rs = np.zeros(NR)
    >>> rs[R_K], rs[R_H], rs[R_EZ], rs[R_P], rs[R_G] = 1.0, 0.5, 1.0, 1.0, 0.5   # the Clegg integrator
    >>> [float(reset_step(x, rs)) for x in (1.0, 1.0, -1.0)]
    [0.0, 0.5, -0.125]
    """
    rs[R_JUMPED] = 0.0
    wr, h = rs[R_WR], rs[R_H]
    b = v
    if rs[R_HAS_V] != 0.0:
        a = rs[R_V]
        if a * b < 0 or (b == 0 and a != 0):
            theta = a / (a - b)
            ez, p, g = exp_step(wr * (theta * h))
            before = _reset_flow(wr, rs[R_X], a, 0.0, theta * h, ez, p, g)
            after = rs[R_GAMMA] * before
            rs[R_THETA], rs[R_SIZE], rs[R_JUMPED] = theta, rs[R_K] * (after - before), 1.0
            rs[R_AFTER] = after
            rs[R_RESETS] += 1.0
            ez, p, g = exp_step(wr * ((1 - theta) * h))
            rs[R_X] = _reset_flow(wr, after, 0.0, b, (1 - theta) * h, ez, p, g)
        else:
            rs[R_X] = _reset_flow(wr, rs[R_X], a, b, h, rs[R_EZ], rs[R_P], rs[R_G])
    rs[R_V], rs[R_HAS_V] = b, 1.0
    return rs[R_K] * rs[R_X]


@jit
def reset_amend(v, rs):
    """The last sample of :func:`reset_step`, if it reset, again with its input ``v``: the reset kept where it
    was located, the state after it flowing on to ``v`` (a sample without a reset is left as it was);
    returns ``k*x``. :meth:`higsym.reset.ResetRunner.amend`.

    Examples
    --------
    >>> rs = np.zeros(NR)
    >>> rs[R_K], rs[R_H], rs[R_EZ], rs[R_P], rs[R_G] = 1.0, 0.5, 1.0, 1.0, 0.5   # the Clegg integrator
    >>> [float(reset_step(x, rs)) for x in (1.0, 1.0, -1.0)], float(reset_amend(-3.0, rs))
    ([0.0, 0.5, -0.125], -0.375)
    """
    wr, h = rs[R_WR], rs[R_H]
    if rs[R_JUMPED] != 0.0:
        theta = rs[R_THETA]
        ez, p, g = exp_step(wr * ((1 - theta) * h))
        rs[R_X] = _reset_flow(wr, rs[R_AFTER], 0.0, v, (1 - theta) * h, ez, p, g)
        rs[R_V] = v
    return rs[R_K] * rs[R_X]


@jit
def _push_filter(kind, f, x):
    """One sample into a composite's filter (``kind`` a ``FILTER_*`` code, ``f`` its slots or memory buffer)."""
    if kind == FILTER_IDENTITY:
        return x
    if kind == FILTER_ORDER1:
        if f[F_STARTED] != 0.0:
            f[F_Y] = f[F_E] * f[F_Y] + f[F_A] * f[F_X] + f[F_B] * x
        f[F_STARTED], f[F_X] = 1.0, x
        return f[F_Y]
    if kind == FILTER_COMPRESSED:
        return K.compressed_push(f, x)[0]
    return K.full_push(f, x)[0]


@jit
def _filter_full(kind, f):
    return kind == FILTER_FULL and int(f[K.M_J]) + 1 >= int(f[K.M_SIZE])


@jit
def run_block(core, fs, ist, mem, ev_t, ev_m, cp, akind, af, pkind, pf, lkind, lf, Phi, X, KX, g_w, l_w, c_v, z_v,
              A, b_w, w, mode, jt, js, j0, v, w_prev, rel_e, rel_u, rel_r):
    """Samples ``j0 ..`` of the loop (:class:`LoopFeed`) with the runner ``w = after(weight*core(v)) +
    gain*parallel(v)`` (module docstring; a bare core has weight 1, no filters, gain 0), and where
    ``lkind`` is a filter, the lead ``a*w + (1 - a)*lead(w)`` behind it (``a = cp[C_LEAD_A]``).

    ``v`` is the element's input at ``j0``, ``w_prev`` its output at ``j0 - 1``. ``jt``, ``js``: where
    they have a slot per sample, a reset core's jump in the interval that ends at each sample
    (its fraction ``theta`` of the step and its size; ``theta = -1``: none). Where ``cp[C_SPLIT]`` is set (a bare
    reset core) and ``b_w`` is not empty, the loop's step is split at each jump (:func:`split_at_jump`), the
    core's sample taken again with the input found there (:func:`reset_amend`) and the jump left out of the
    next step's slope (:class:`LoopFeed`). Returns
    ``(j, status, v, w_prev)``: ``j`` the samples done; with ``status`` 0 all (or the last one's
    output not finite: ``j`` counts it), else the status of sample ``j``, not taken when the core's
    status is ``NEED_ROOM`` or ``MEMORY_FULL``; ``v`` and ``w_prev`` to resume from.

    Examples
    --------
    >>> rs = np.zeros(NR); rs[R_K], rs[R_H], rs[R_EZ], rs[R_P], rs[R_G] = 1.0, 0.5, 1.0, 1.0, 0.5
    >>> feed = LoopFeed.open_loop(np.array([1.0, 1.0, -1.0]))
    >>> cp = np.zeros(NC); cp[C_WEIGHT] = 1.0
    >>> no = np.zeros(1)
    >>> j, status, _, _ = run_block(CORE_RESET, rs, np.zeros(K.NIS, np.int64), no, no, np.zeros(1, np.int64), cp,
    ...     0, no, 0, no, 0, no, feed.Phi, feed.X, feed.KX, feed.g_w, feed.l_w, feed.c_v, feed.z_v, feed.A,
    ...     feed.b_w, feed.w, feed.mode, no, no, 0, 1.0, 0.0, 0.0, 0.0, 0.0)
    >>> int(j), int(status), feed.w.tolist()
    (3, 0, [0.0, 0.5, -0.125])
    """
    N = w.size
    weight, gain, h = cp[C_WEIGHT], cp[C_GAIN], cp[C_H]
    record = jt.size == N
    split = core == CORE_RESET and cp[C_SPLIT] != 0.0 and b_w.size > 0
    terms, iv = np.empty((3, 3)), np.empty(K.NIV)  # the stepper's scratch, once for the block
    scratch = np.empty(b_w.size)
    for j in range(j0, N):
        jumped = 0.0
        # the core
        if core == CORE_HIGS:
            u = K.stepper_step_into(v, fs, ist, mem, ev_t, ev_m, rel_e, rel_u, rel_r, terms, iv)
            if u != u:
                status = ist[K.I_STAT]
                if status != K.OK:
                    return j, status, v, w_prev
            m = ist[K.I_MODE]
        else:
            u = reset_step(v, fs)
            m = 1
            if record:
                jt[j], js[j] = (fs[R_THETA], fs[R_SIZE]) if fs[R_JUMPED] != 0.0 else (-1.0, 0.0)
            if split and j and fs[R_JUMPED] != 0.0:  # the reset inside the step that ends here: split it there
                jumped = fs[R_SIZE]
                v = split_at_jump(A, b_w, (1 - fs[R_THETA]) * fs[R_H], jumped, X, j, c_v, z_v, scratch)
                u = reset_amend(v, fs)
        wj = weight * u
        if akind != FILTER_NONE or pkind != FILTER_NONE:
            if _filter_full(akind, af) or _filter_full(pkind, pf):
                return j, FILTER_FULL_STATUS, v, w_prev
            t = cp[C_J] * h
            if akind != FILTER_NONE:
                wj = _push_filter(akind, af, wj)
                c = cp[C_AFTER_IMPULSE]
                if c:
                    wj += c * cp[C_AFTER_WR] * math.exp(-cp[C_AFTER_WR] * t)
            if pkind != FILTER_NONE:
                x = _push_filter(pkind, pf, v)
                c = cp[C_PAR_IMPULSE]
                if c:
                    x += c * cp[C_PAR_WR] * math.exp(-cp[C_PAR_WR] * t)
                wj += gain * x
            elif gain:
                wj += gain * v
        elif gain:
            wj += gain * v
        if lkind != FILTER_NONE:
            if _filter_full(lkind, lf):
                return j, FILTER_FULL_STATUS, v, w_prev
            la = cp[C_LEAD_A]
            wj = la * wj + (1 - la) * _push_filter(lkind, lf, wj)
        cp[C_J] += 1.0
        w[j] = wj
        mode[j] = m
        if not math.isfinite(wj):
            return j + 1, K.OK, v, w_prev
        if j + 1 < N:
            v = feedback(Phi, X, KX, g_w, l_w, c_v, z_v, j, wj, wj - w_prev - jumped if j else 0.0)
        w_prev = wj
    return N, K.OK, v, w_prev


# --- the Python side: the runners' parts as the kernel's arrays --------------------------------------------------

_NO = np.zeros(1)
_NO_INT = np.zeros(1, dtype=np.int64)


class Block:
    """A runner's parts laid out for :func:`run_block`; :meth:`store` writes the plain attributes back.

    Built by the runners (:meth:`higsym.composite.CompositeRunner.run_loop`, ...), fresh for each
    block, so that a runner whose arrays were replaced (an orbit's state restored) is read anew.

    Examples
    --------
    >>> from higsym.reset import ResetRunner
    >>> r = ResetRunner(0.0, 0.0, 1.0, 0.5)
    >>> b = Block.of_core(r)
    >>> b.core == CORE_RESET
    True
    """

    def __init__(self):
        self.core = 0
        self.fs, self.ist, self.mem, self.ev_t, self.ev_m = _NO, _NO_INT, _NO, _NO, _NO_INT
        self.cp = np.zeros(NC)
        self.cp[C_WEIGHT] = 1.0
        self.akind = self.pkind = self.lkind = FILTER_NONE
        self.af = self.pf = self.lf = _NO
        self.stepper = self.reset = self.counter = None
        self.filters: list = []

    @classmethod
    def of_core(cls, runner) -> Block | None:
        """The block of a bare core runner (a compiled stepper, a reset runner, or a runner that names its stepper
        as ``.stepper``), or ``None`` when the kernel does not know it."""
        b = cls()
        return b if b._set_core(runner) else None

    def _set_core(self, runner) -> bool:
        kernel_core = getattr(runner, "kernel_core", None)
        if kernel_core is None:
            stepper = getattr(runner, "stepper", None)  # higsym.model.HIGSRunner: its Stepper does the steps
            kernel_core = getattr(stepper, "kernel_core", None)
            if kernel_core is None or getattr(runner, "step", None) != stepper.step:
                return False
        return kernel_core(self)

    def set_stepper(self, stepper) -> bool:
        """The core is the compiled :class:`~higsym.timedomain.stepper.Stepper` ``stepper``."""
        self.core, self.stepper = CORE_HIGS, stepper
        self.fs, self.ist, self.mem, self.ev_t, self.ev_m = (stepper._fs, stepper._ist, stepper._mem, stepper._ev_t,
                                                            stepper._ev_m)
        return True

    def set_reset(self, runner, slots: np.ndarray) -> bool:
        """The core is a reset runner whose state is ``slots`` (written back by :meth:`store`)."""
        self.core, self.reset, self.fs = CORE_RESET, (runner, slots), slots
        return True

    def set_filter(self, where: str, stream, impulse: float) -> bool:
        """The composite's filter ``where`` (``"after"`` or ``"parallel"``), a
        :class:`~higsym.timedomain.filters.StreamingLowPass`, with the impulse that reaches it."""
        kind, f = stream.kernel_filter()
        if kind is None:
            return False
        if where == "after":
            self.akind, self.af = kind, f
            self.cp[C_AFTER_IMPULSE], self.cp[C_AFTER_WR] = impulse, stream.omega_r
        else:
            self.pkind, self.pf = kind, f
            self.cp[C_PAR_IMPULSE], self.cp[C_PAR_WR] = impulse, stream.omega_r
        if kind == FILTER_ORDER1:
            self.filters.append((stream, f))
        return True

    def set_lead(self, a: float, stream) -> bool:
        """The lead ``a*w + (1 - a)*stream(w)`` behind the runner's output (``stream`` an order-1
        :class:`~higsym.timedomain.filters.StreamingLowPass`; a CgLp's lead, :mod:`higsym.cglp`)."""
        kind, f = stream.kernel_filter()
        if kind is None:
            return False
        self.lkind, self.lf, self.cp[C_LEAD_A] = kind, f, float(a)
        if kind == FILTER_ORDER1:
            self.filters.append((stream, f))
        return True

    def split_at_jumps(self) -> None:
        """Split the loop's step at the core's jumps (a bare reset core, whose jumps are the runner's output's;
        :func:`run_block`)."""
        self.cp[C_SPLIT] = 1.0

    def count_samples(self, runner) -> None:
        """The composite's sample counter ``runner.j`` (the time of the filters' impulse responses)."""
        self.counter = runner
        self.cp[C_J] = runner.j

    def store(self) -> None:
        """The plain attributes the kernel worked on, back into their objects."""
        if self.counter is not None:
            self.counter.j = int(self.cp[C_J])
        for stream, f in self.filters:
            stream.load_kernel_filter(f)
        if self.reset is not None:
            runner, slots = self.reset
            runner.load_slots(slots)


def drive(make_block, feed: LoopFeed, first=None, element: str = "the element") -> int:
    """Run ``feed``'s samples through :func:`run_block` for the block ``make_block()`` builds; returns the
    samples done (see :class:`LoopFeed`).

    ``first``: a runner whose Python ``step`` takes the first sample, which the kernel does not (a
    stepper's initial output is decided there); the block is built after it. Grows the stepper's event record
    when it is full and resumes; raises as the Python step does for a full memory, a non-finite state
    or a failed root search.

    Examples
    --------
    >>> from higsym.reset import ResetRunner
    >>> feed = LoopFeed.open_loop(np.array([1.0, 1.0, -1.0]))
    >>> r = ResetRunner(0.0, 0.0, 1.0, 0.5)
    >>> drive(lambda: Block.of_core(r), feed), feed.w.tolist(), r.state()
    (3, [0.0, 0.5, -0.125], {'x': -0.125})
    """
    N = feed.size
    j, v, w_prev = 0, float(feed.v0), 0.0
    if N and first is not None:
        w0 = float(first.step(v))
        feed.w[0], feed.mode[0] = w0, first.mode
        if not math.isfinite(w0):
            return 1
        if N > 1:
            v = feedback(feed.Phi, feed.X, feed.KX, feed.g_w, feed.l_w, feed.c_v, feed.z_v, 0, w0, 0.0)
        j, w_prev = 1, w0
    if j >= N:
        return j
    b = make_block()
    try:
        while True:
            j, status, v, w_prev = run_block(b.core, b.fs, b.ist, b.mem, b.ev_t, b.ev_m, b.cp, b.akind, b.af,
                                             b.pkind, b.pf, b.lkind, b.lf, feed.Phi, feed.X, feed.KX, feed.g_w,
                                             feed.l_w, feed.c_v, feed.z_v, feed.A, feed.b_w, feed.w, feed.mode,
                                             feed.jump_theta, feed.jump_size, j, v, w_prev, REL_TOL_E, REL_TOL_U,
                                             REL_TOL_R)
            j = int(j)
            if status == K.OK:
                return j
            if status == FILTER_FULL_STATUS:
                raise ValueError("the memory was sized for fewer samples; give a larger steps")
            st = b.stepper
            if status == K.NEED_ROOM:
                st._ist[K.I_STAT] = K.OK
                st._grow_events()
                b.ev_t, b.ev_m = st._ev_t, st._ev_m
                continue
            st._incomplete(v)  # raises what the Python step raises (a full memory, a non-finite state, ...)
            raise RuntimeError(f"{element}: the compiled step stopped with status {status}")  # pragma: no cover
    finally:
        b.store()


def periodic_steady_state(element, runner, v: np.ndarray, max_periods: int, h: float):
    """The periodic steady state of ``runner`` for the samples ``v`` of one period, a period per compiled call
    (the runner's ``run_loop`` on :meth:`LoopFeed.open_loop`): periods until the output's last two agree to
    ``1e-13`` of its magnitude, at most ``max_periods``, as
    :meth:`higsym.periodic.SimulatedPeriodicMap.steady_state` does it sample by sample, with the same
    numbers. Returns ``(w, mode, jumps, change)`` (``jumps`` as there: ``(j, theta, size)``; ``change``
    the last two periods' difference), or ``None`` when the runner has no ``run_loop`` or declines it.

    Examples
    --------
    >>> from higsym.reset import CleggIntegrator
    >>> v = np.sin(np.arange(64) * (2 * np.pi / 64))
    >>> el = CleggIntegrator()
    >>> w, mode, jumps, change = periodic_steady_state(el, el.runner(0.1, 10**4), v, 400, 2 * np.pi / 64)
    >>> len(jumps), change
    (2, 0.0)
    """
    run_loop = getattr(runner, "run_loop", None)
    if run_loop is None:
        return None
    v = np.ascontiguousarray(v, dtype=float)
    M = v.size
    w_prev, change = None, math.nan
    scale = max(float(np.max(np.abs(v))), 1e-300)
    for p in range(max_periods):
        feed = LoopFeed.open_loop(v, jumps=True)
        done = run_loop(feed)
        if done is None:
            if p:  # pragma: no cover - a runner that took a period takes the next
                raise RuntimeError(f"{element!r}: run_loop declined after {p} periods")
            return None
        w = feed.w
        if done < M or not math.isfinite(w[M - 1]):
            j = done - 1
            _params.finite_output(element, float(w[j]), (p * M + j) * h, float(v[j]))
        at = np.flatnonzero(feed.jump_theta >= 0)
        jumps = [(int(j), float(feed.jump_theta[j]), float(feed.jump_size[j])) for j in at]
        if w_prev is not None:
            change = float(np.max(np.abs(w - w_prev)) / max(float(np.max(np.abs(w))), scale))
            if change <= 1e-13:
                break
        w_prev = w
    return w, feed.mode, jumps, change


__all__ = ["Block", "CORE_HIGS", "CORE_RESET", "FILTER_COMPRESSED", "FILTER_FULL", "FILTER_IDENTITY",
           "FILTER_NONE", "FILTER_ORDER1", "LoopFeed", "drive", "exp_step", "feedback", "hold_response",
           "periodic_steady_state", "reset_amend", "reset_step", "run_block", "split_at_jump"]
