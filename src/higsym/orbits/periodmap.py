"""The loop over one period as a finite-dimensional map, built on the runners' explicit state
(:class:`~higsym.element.Runner`: ``state_vector``, ``load_state``, ``copy``): the compressed-memory map
(:class:`CompressedPeriodMap`), the one that records the element's input (:class:`RecordedPeriodMap`) and the
one whose memories hold the orbit's infinite periodic past (:class:`InfinitePastPeriodMap`).
"""

from __future__ import annotations

import math

import numpy as np
from scipy.linalg import expm

from ..element import check_state_contract, runner_memories


class CompressedPeriodMap:
    """The loop over one period as a finite-dimensional map: the linear parts' state, the element's output
    one sample before, and the element's runner's explicit state (:class:`~higsym.element.Runner`'s
    ``state_vector``) with its fractional memories compressed (each a sum of exponentials,
    :class:`~higsym.timedomain.memory.CompressedMemory`): the runner's own states (the steppers' last
    sample, the order-1 filters' states), then the memories' (their exponentials' states but the rate-0
    node that lumps the history beyond the memory's horizon, the local window of samples).

    The runner is brought onto the orbit by feeding it the orbit's ``v`` for ``history`` periods from
    a zero crossing (the history before is missing: a relative error of about ``history**(alpha-2)``
    in the memory, which :class:`InfinitePastPeriodMap` removes); the loop's linear parts start from the
    orbit's state. One period is the loop's own sampled recurrence (as :meth:`~higsym.loop.Loop.simulate`:
    the linear parts exact for inputs linear between samples, the element's output held linearly with the
    previous interval's slope). Each evaluation starts from a copy of the runner on the orbit
    (``copy()``) with the given state loaded (``load_state``).

    Raises
    ------
    TypeError
        When the element's runner lacks the explicit state (:func:`~higsym.element.check_state_contract`).
    """

    def __init__(self, orbit, steps: int, history: int):  # orbit: a higsym.orbits.orbit.PeriodicOrbit
        loop, w = orbit.loop, orbit.omega
        ls = loop.linear_system
        self.loop, self.M = loop, int(steps)
        T = 2 * math.pi / w
        h = self.h = T / self.M
        v = self.orbit_input(orbit, self.M)
        s = self.start = int(round(orbit.t[orbit.integrator_midpoint()] / h)) % self.M  # mid integrator stretch
        crossings = np.flatnonzero(np.sign(v) != np.sign(np.roll(v, 1)))
        z = int(crossings[np.argmin((s - crossings) % self.M)]) if crossings.size else s
        z = z if abs(v[z]) <= abs(v[z - 1]) else z - 1
        count = history * self.M + (s - z) % self.M
        runner = loop.element.runner(h, (history + 64) * self.M, variant=orbit.variant, memory="compressed")
        self.runner = check_state_contract(runner, "the period map of an orbit with fractional memory "
                                                   "(PeriodicOrbit.stability, check_on_orbit)")
        w_prev = 0.0
        for j in range(count):  # the orbit's input, open loop: the memory's history
            w_prev = self.runner.step(float(v[(z + j) % self.M]))
        self.saved = self.runner.copy()
        self.memories = runner_memories(self.runner)
        sizes = [int(m.state_vector().size) for m in self.memories]
        own = int(np.asarray(self.runner.state_vector()).size) - sum(sizes)
        self.kernel_error = max((float(m.kernel_error) for m in self.memories), default=0.0)
        self.rates = np.concatenate([m.rates for m in self.memories]) if self.memories else np.zeros(0)
        # the loop's recurrence over one period from t_s = s*h
        A, B = ls.A, ls.B
        nx, m = A.shape[0], B.shape[1]
        Mexp = np.zeros((nx + 2 * m, nx + 2 * m))
        Mexp[:nx, :nx], Mexp[:nx, nx:nx + m], Mexp[nx:nx + m, nx + m:] = A * h, B * h, np.eye(m)
        E = expm(Mexp)
        self.Phi, Gam, Lam = E[:nx, :nx], E[:nx, nx:nx + m], E[:nx, nx + m:] * h
        IN, vi = ls.IN, ls.OUT["v"]
        tt = s * h + np.arange(-1, self.M + 2) * h
        drive = orbit.amplitude * np.sin(w * tt)
        inputs = np.zeros((tt.size, m))
        inputs[:, IN[orbit.source]] = drive
        if orbit.source == "r":
            inputs[1:-1, IN["rdot"]] = (drive[2:] - drive[:-2]) / (2 * h)  # as Loop.simulate: the mean slope
        inputs = inputs[1:-1]
        slopes = np.zeros_like(inputs)
        slopes[:-1] = np.diff(inputs, axis=0) / h
        self.known_x = inputs @ Gam.T + slopes @ Lam.T
        self.z_v = inputs @ ls.Dz[vi]
        self.c_v, self.g_w, self.l_w = ls.Cz[vi], Gam[:, IN["w"]], Lam[:, IN["w"]] / h
        self.base = np.concatenate([orbit.linear_state(s * h), [w_prev], self.runner.state_vector()])
        # each linear state's swing on the orbit: its difference step (the states' sizes differ by decades)
        swing = np.max(np.abs([orbit.linear_state(tk) for tk in np.arange(16) * (T / 16)]), axis=0)
        self.swing = np.maximum(swing, 1e-9 * max(float(np.max(swing)), 1e-300))
        self.nx = nx
        # the loop's own states: the linear parts, the element's output, the runner's own (its memories' after)
        self.loop_states = nx + 1 + own
        # each memory's states, which share one difference scale
        edges = np.cumsum([self.loop_states] + sizes)
        self.memory_slices = [slice(int(lo), int(hi)) for lo, hi in zip(edges[:-1], edges[1:])]

    @staticmethod
    def orbit_input(orbit, M: int | None = None) -> np.ndarray:
        """The orbit's element input ``v`` at ``M`` samples a period (default: the map's own) from ``t = 0``."""
        V = np.zeros(M // 2 + 1, dtype=complex)
        n = min(V.size - 1, orbit.harmonics["v"].size - 1)
        V[:n] = orbit.harmonics["v"][:n]
        return np.fft.irfft(V * M, n=M)

    def restart(self, z: np.ndarray) -> tuple[np.ndarray, float]:
        """The runner restarted at ``z``'s element states (a copy of the one on the orbit); ``z``'s linear state
        and the element's output one sample before."""
        self.runner = self.saved.copy()
        self.runner.load_state(z[self.nx + 1:])
        return z[:self.nx].copy(), float(z[self.nx])

    def __call__(self, z: np.ndarray, periods: int = 1) -> np.ndarray:
        """The state after ``periods`` periods from ``z`` (the runner restored, then set to ``z``)."""
        x, w_prev = self.restart(z)
        step, Phi, KX, zv, cv, gw, lw = self.runner.step, self.Phi, self.known_x, self.z_v, self.c_v, self.g_w, self.l_w
        for _ in range(periods):
            for j in range(self.M):
                wj = step(float(cv @ x) + zv[j])
                x = Phi @ x + KX[j] + gw * wj + lw * (wj - w_prev)
                w_prev = wj
        return np.concatenate([x, [w_prev], self.runner.state_vector()])

    def steps(self, delta: float) -> np.ndarray:
        """The difference steps of the element's states: ``delta`` times each state's size, the memories' states
        sharing one size (the largest of them; the linear states' are set by :meth:`jacobian`)."""
        z0 = self.base
        groups = np.arange(z0.size, dtype=float)
        for sl in self.memory_slices:  # the memories' states share one scale (one group for all of them)
            groups[sl] = -1 - len(groups)
        size = np.empty(z0.size)
        for g in np.unique(groups):
            sel = groups == g
            size[sel] = delta * max(float(np.max(np.abs(z0[sel]))), 1e-300)
        return size

    def jacobian(self, delta: float) -> np.ndarray:
        """Central differences of the period map at the orbit, each coordinate's step from :meth:`steps`."""
        z0 = self.base
        size = self.steps(delta)
        size[:self.nx] = delta * self.swing
        self.size = size
        J = np.empty((z0.size, z0.size))
        for i in range(z0.size):
            dz = np.zeros(z0.size)
            dz[i] = size[i]
            J[:, i] = (self(z0 + dz) - self(z0 - dz)) / (2 * size[i])
        return J


def linear_state_on_orbit(loop, harmonics: dict, base: float, drive_harmonic: int, source: str, amplitude: float,
                           every_harmonic: bool, t0: float) -> np.ndarray:
    """The linear parts' state at ``t0`` on an orbit of base frequency ``base`` (harmonics ``harmonics`` of
    ``base``, the drive ``amplitude*sin`` at harmonic ``drive_harmonic``): ``X_k = (j*k*base - A)^-1 B U_k``
    over the odd harmonics or, with ``every_harmonic``, over all of them plus the mean state (``A x + B u = 0``
    with the loop's signals' means). :class:`PeriodicOrbit` (``drive_harmonic = 1``) and the subharmonic
    orbits of :mod:`higsym.orbits.subharmonic` (``base = omega/k``, the drive at harmonic ``k``) share it."""
    H = harmonics
    k = np.arange(H["e"].size)
    sel = k[((k % 2 == 1) | bool(every_harmonic)) & (k < k[-1]) & (k > 0)]
    ls = loop.linear_system
    IN = ls.IN
    x = np.zeros(ls.nx)
    if not ls.nx:
        return x
    U = np.zeros((ls.B.shape[1], sel.size), dtype=complex)
    R = np.zeros(k.size, dtype=complex)
    D = np.zeros(k.size, dtype=complex)
    (R if source == "r" else D)[drive_harmonic] = amplitude / 2j
    U[IN["r"]], U[IN["d"]], U[IN["rdot"]], U[IN["w"]] = R[sel], D[sel], 1j * sel * base * R[sel], H["w"][sel]
    X = np.stack([np.linalg.solve(1j * kk * base * np.eye(ls.nx) - ls.A, ls.B @ U[:, i])
                  for i, kk in enumerate(sel)], axis=1)
    x = 2 * np.real(X @ np.exp(1j * sel * base * t0))
    if every_harmonic:  # the mean state: A x + B u = 0 with the loop's signals' means
        u0 = np.zeros(ls.B.shape[1])
        u0[IN["w"]] = H["w"][0].real
        o = ls.OUT
        rows = [o[name] for name in ("e", "v", "u", "y")]
        z0 = np.array([H[name][0].real for name in ("e", "v", "u", "y")])
        lhs = np.vstack([ls.A, ls.Cz[rows]])
        rhs = np.concatenate([-ls.B @ u0, z0 - ls.Dz[rows] @ u0])
        x += np.linalg.lstsq(lhs, rhs, rcond=None)[0]
    return x


def difference_steps(z0: np.ndarray, nx: int, linear_state, period: float, w: np.ndarray, delta: float) -> np.ndarray:
    """The central-difference steps of a period map's states: ``delta`` times each state's own swing on the
    orbit (the linear parts' from ``linear_state`` at 16 points of ``period``; the element's relative to its
    output ``w``'s). The PID loop's states differ by nine decades (swings 1e-7 to 77): one step of ``delta``
    times the largest state moved the smallest by hundreds of their swings, out of the linear range (alpha = 1,
    75.157 rad/s: a leading multiplier 0.9256 instead of 0.9471, which a simulation started along its
    eigenvector decays at)."""
    scale = np.abs(np.asarray(z0, dtype=float))
    if nx:
        scale[:nx] = np.max(np.abs([linear_state(tk) for tk in np.arange(16) * (period / 16)]), axis=0)
    scale[nx:] = np.maximum(scale[nx:], float(np.max(np.abs(w))))
    return delta * np.maximum(scale, 1e-9 * max(float(np.max(scale)), 1e-300))


def period_map_multipliers(period_map, z0: np.ndarray, size: np.ndarray) -> np.ndarray:
    """The eigenvalues of ``period_map``'s Jacobian at ``z0`` (central differences of steps ``size``), largest
    magnitude first."""
    J = np.empty((z0.size, z0.size))
    for i in range(z0.size):
        dz = np.zeros(z0.size)
        dz[i] = size[i]
        J[:, i] = (period_map(z0 + dz) - period_map(z0 - dz)) / (2 * size[i])
    mu = np.linalg.eigvals(J)
    return mu[np.argsort(-np.abs(mu))]


# --- an orbit against the loop's sampled recurrence started on it --------------------------------------------

#: rounds of the memories' infinite periodic past (:class:`InfinitePastPeriodMap`): one period of the orbit's input
#: then each memory set to the periodic steady state of what it took in that period; a memory fed by another (the
#: filter behind the core) is exact once the one before it is, so the rounds repeat until the states stand still
PAST_ROUNDS = 4
#: a memory's exponentials slower than this over a period are lumped into one decaying mode
#: (:meth:`~higsym.timedomain.memory.CompressedMemory.lump_slow_modes`)
SLOW_MODES = 1e-6


class RecordedPeriodMap(CompressedPeriodMap):
    """:class:`CompressedPeriodMap` that records the element's input over each period."""

    def record(self, periods: int) -> np.ndarray:
        """The harmonics of ``v`` (``k = 0..M/2``) over each of ``periods`` periods from the orbit's state."""
        x, w_prev = self.restart(self.base)
        step, Phi, KX, zv, cv, gw, lw = self.runner.step, self.Phi, self.known_x, self.z_v, self.c_v, self.g_w, self.l_w
        out = np.empty((periods, self.M // 2 + 1), dtype=complex)
        v = np.empty(self.M)
        for p in range(periods):
            for j in range(self.M):
                v[j] = float(cv @ x) + zv[j]
                wj = step(v[j])
                x = Phi @ x + KX[j] + gw * wj + lw * (wj - w_prev)
                w_prev = wj
            out[p] = np.fft.rfft(v) / self.M
        return out


class InfinitePastPeriodMap(RecordedPeriodMap):
    """:class:`RecordedPeriodMap` whose memories hold the orbit's infinite periodic past instead of a finite one.

    Each exponential of a :class:`~higsym.timedomain.memory.CompressedMemory` is a linear, time-invariant recursion
    in the samples leaving the local window (``H <- E*H + a*x_k + b*x_{k+1}``, ``K <- E*K + c*(x_{k+1} - x_k)/h``),
    so for an input that has been periodic forever its state at a phase is the one-period response from zero over
    ``1 - E**M`` (:func:`~higsym.timedomain.memory.periodic_steady_state`), exact for every ``E < 1``. The modes
    slower than ``SLOW_MODES`` a period, the lumped rate-0 node of a memory without decay among them, are made one
    decaying mode (:meth:`~higsym.timedomain.memory.CompressedMemory.lump_slow_modes`); the step at the start
    (``x0``) is removed; the local window (ring) already holds the last samples. The finite history before
    (``history`` periods) only brings the window, the modes and the tolerances' scales on. One round: one period
    of the orbit's input, recording each memory's leaving samples (``leaving``), then the runner's memories set to
    their steady states (the runner's ``set_periodic_past``, which moves the stepper's last memory values with
    them); ``PAST_ROUNDS`` rounds (the filter behind the core takes the core's output, periodic once the core's
    memory is), then one period more, whose end is the map's state. ``change``: the largest relative change of a
    memory's states in the last round. ``rates``: the memories' rates after the lumping (``inf`` for the idle
    modes, whose multipliers are 0).
    """

    def __init__(self, orbit, steps: int, history: int, rounds: int = PAST_ROUNDS):
        super().__init__(orbit, steps, history)
        M, h, s = self.M, self.h, self.start
        v = self.orbit_input(orbit, M)
        memories = self.memories
        for mem in memories:
            mem.lump_slow_modes(M * h, SLOW_MODES)
        self.change = 0.0
        w_prev = float(self.base[self.nx])
        for r in range(rounds + 1):
            q = np.empty((len(memories), M + 1))  # the sample that left each window, before and after each step
            q[:, 0] = [mem.leaving for mem in memories]
            for j in range(M):
                w_prev = self.runner.step(float(v[(s + j) % M]))
                for i, mem in enumerate(memories):
                    q[i, j + 1] = mem.leaving
            if r == rounds:
                break
            self.change = 0.0
            for mem, (dH, dK) in zip(memories, self.runner.set_periodic_past(list(q))):
                self.change = max(self.change, float(np.max(np.abs(dH)) / max(float(np.max(np.abs(mem.H))), 1e-300)),
                                  float(np.max(np.abs(dK)) / max(float(np.max(np.abs(mem.K))), 1e-300)))
        self.saved = self.runner.copy()
        self.rates = np.concatenate([m.rates for m in memories]) if memories else np.zeros(0)
        self.base = np.concatenate([orbit.linear_state(s * h), [w_prev], self.runner.state_vector()])

    def steps(self, delta: float) -> np.ndarray:
        """The difference steps with each exponential's step set by its effect on the memory's value: ``delta``
        times the far part's size ``sum_i |w_i*H_i|`` over the exponential's weight ``|w_i|`` (likewise for ``K``,
        the derivative's part; the local window's samples ``delta`` times their largest).

        Over the infinite past the slow exponentials hold ``mean/rate`` (117 for the PID loop at 75.157 rad/s,
        400 steps; 1e-2 and below for the fast ones, whose weights are the largest): one step for all, ``delta``
        times the largest, moved the memory's value out of the linear range and the differences gave a
        multiplier 1.0007 (1.0012 at 74.0 rad/s; 0.9999 to 2.07 with ``delta`` and ``SLOW_MODES``), where these
        steps give 0.9324-0.9328 for ``delta`` 1e-7 to 1e-5 and no multiplier above the slow modes' 0.999999.
        A weight below 1e-3 of the typical one (the idle modes: 0) takes the step of that floor.
        """
        size = super().steps(delta)
        z0 = self.base
        for mem, sl in zip(self.memories, self.memory_slices):
            z = z0[sl]
            n, w = mem.E.size - 1, np.abs(mem.w_far[1:])
            for part in (slice(0, n), slice(n, 2 * n)):
                x = np.abs(z[part])
                Y = float(np.sum(w * x))
                floor = 1e-3 * Y / max(float(np.max(x)), 1e-300)
                size[sl][part] = delta * max(Y, 1e-300) / np.maximum(w, max(floor, 1e-300))
            size[sl][2 * n:] = delta * max(float(np.max(np.abs(z[2 * n:]))), 1e-300)
        return size


__all__ = ["PAST_ROUNDS", "SLOW_MODES"]
