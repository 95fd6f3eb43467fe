"""Reset elements and CgLps in the loop: ``python benchmarks/reset.py [--quick]`` prints two tables.

1. Accuracy: the exact periodic orbit of the paper's PID loop with the Clegg integrator, a PI+CI and the
   reset CgLp (both sequences) against simulations of the loop (:func:`higsym.orbit.verify_orbit`,
   started on the orbit, 8000/16000/32000 steps per period): the first harmonic's and the worst other
   harmonic's (n <= 25) difference relative to ``|S_1|``, raw (finest step) and extrapolated.
2. Speed: one orbit of the Clegg loop at ``omega_c/3`` with the reset element's exact periodic map
   (closed-form harmonics and Jacobian, :class:`higsym.reset.ResetPeriodicMap`) against the generic
   map (the runner simulated to a steady state, central differences), and
   :func:`higsym.cglp.pid_comparison` as a whole; every time also as a multiple of the calibration
   (numpy ``sin`` and ``cos`` of 1e6 values), so that runs on different machines compare.

3. The tasks of ``higsym reproduce`` (issue 22), CPU seconds on a cold cache: ``_reset_control_task()``
   (``pid_comparison`` and ``cglp_table``; target 6) and the reset elements' points of the verification
   gate (``verify_point("reset", row)`` over ``RESET_GRID``; target 4), and one gate point's simulated
   steady state with the compiled periods (:class:`higsym.periodic.SimulatedPeriodicMap` through the reset
   runner's ``run_loop``) against the same map's Python loop (``run_loop`` hidden).

4. A reset loop in time (``1/((s + 1)(s + 2))``, ``pre = 10``, the Clegg integrator): its step response's
   difference between successive halvings of the step and the observed order (the loop's step split at each
   reset: 2), and ``Loop.simulate`` of 1000 periods at 1000 steps (2000 resets) with the fused compiled loop
   against the runner stepped from Python (``run_loop`` hidden), CPU seconds.

``--quick``: the accuracy table at half the steps, the pid_comparison without orbits; ``--tasks``: part 3 only.
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np
from run import calibration  # benchmarks/run.py: numpy's sin+cos of 1e6 values


def accuracy(quick: bool) -> list[str]:
    from higsym.cglp import comparison_loops
    from higsym.orbit import verify_orbit

    loops = comparison_loops()
    wc = 200 * math.pi
    steps = tuple(m // (2 if quick else 1) for m in (8000, 16000, 32000))
    lines = [f"{'loop':>16} {'omega':>8} {'raw S_1':>9} {'raw n>1':>9} {'ext S_1':>9} {'ext n>1':>9} {'time [s]':>8}"]
    for name in ("Clegg", "PI+CI", "reset-CgLp LRL", "reset-CgLp RLL"):
        loop, _ = loops[name]
        for w in (wc / 3, wc):
            o = loop.periodic_orbit(w, samples=512, all_starts=False)
            c = verify_orbit(o, steps_per_period=steps)
            lines.append(f"{name:>16} {w:8.1f} {c.raw[0]:9.1e} {np.max(c.raw[1:]):9.1e} {c.extrapolated[0]:9.1e} "
                         f"{np.max(c.extrapolated[1:]):9.1e} {c.seconds:8.1f}")
    return lines


def speed(quick: bool, unit: float) -> list[str]:
    from higsym.cglp import comparison_loops, pid_comparison
    from higsym.loop import Loop
    from higsym.periodic import SimulatedPeriodicMap
    from higsym.reset import CleggIntegrator

    class GenericClegg(CleggIntegrator):
        def periodic(self, omega, samples, variant="paper"):
            return SimulatedPeriodicMap(self, omega, samples, variant, self.settle_periods)

    loop, _ = comparison_loops()["Clegg"]
    generic = Loop(loop.plant, GenericClegg(1.0), pre=loop.pre, post=loop.post, parallel=loop.parallel)
    w = 200 * math.pi / 3
    lines = [f"{'what':>52} {'time [s]':>9} {'x calibration':>14}"]
    S = {}
    for name, lp in (("Clegg loop orbit, exact map (512 samples)", loop),
                     ("Clegg loop orbit, generic map (512 samples)", generic)):
        t0 = time.perf_counter()
        S[name] = lp.periodic_orbit(w, samples=512, all_starts=False).hosidf("e", [1])[0]
        dt = time.perf_counter() - t0
        lines.append(f"{name:>52} {dt:9.3f} {dt / unit:14.0f}")
    values = list(S.values())
    lines.append(f"{'the two orbits S_1 differ by (relative)':>52} {abs(values[0] - values[1]) / abs(values[0]):9.1e}")
    t0 = time.perf_counter()
    pid_comparison(frequencies=() if quick else None)
    dt = time.perf_counter() - t0
    lines.append(f"{'pid_comparison()' + (' without orbits' if quick else ''):>52} {dt:9.3f} {dt / unit:14.0f}")
    return lines


def tasks(unit: float) -> list[str]:
    import os
    import tempfile

    os.environ["HIGSYM_CACHE_DIR"] = tempfile.mkdtemp(prefix="higsym-bench-")  # cold: nothing from a cache
    from higsym import verification
    from higsym.paper import reproduce
    from higsym.reset import GFORE, ResetRunner

    run_loop = ResetRunner.run_loop

    lines = [f"{'what':>52} {'CPU [s]':>9} {'x calibration':>14} {'target':>7}"]
    t0 = time.process_time()
    reproduce._reset_control_task()
    dt = time.process_time() - t0
    lines.append(f"{'_reset_control_task()':>52} {dt:9.2f} {dt / unit:14.0f} {'6':>7}")
    t0 = time.process_time()
    for row in verification.RESET_GRID:
        verification.verify_point("reset", row)
    dt = time.process_time() - t0
    lines.append(f"{'the reset points of the gate (9 x verify_point)':>52} {dt:9.2f} {dt / unit:14.0f} {'4':>7}")
    el = GFORE(2.0, -0.9, 1.0)  # the gate's slowest point: about 300 periods to a steady state
    N = {}
    for name, hidden in (("its simulated harmonics, compiled periods", False),
                         ("its simulated harmonics, the generic Python loop", True)):
        if hidden:  # the map's Python loop, sample by sample
            ResetRunner.run_loop = None
        try:
            t0 = time.process_time()
            r = el.simulated_harmonics(50.0, 15, samples=verification.RESET_SIMULATOR_SAMPLES)
            dt = time.process_time() - t0
        finally:
            ResetRunner.run_loop = run_loop
        lines.append(f"{name:>52} {dt:9.2f} {dt / unit:14.0f} {'-':>7}")
        N[name] = r.N
    a, b = N.values()
    lines.append(f"{'the two agree (max |difference|)':>52} {np.max(np.abs(a - b)):9.1e}")
    return lines


def reset_loop(unit: float) -> list[str]:
    import warnings

    import control as ct

    from higsym.loop import Loop
    from higsym.reset import CleggIntegrator, ResetRunner

    s = ct.tf("s")
    loop = Loop(1 / ((s + 1) * (s + 2)), CleggIntegrator(1.0), pre=10.0)
    ys = []
    for n in (200, 400, 800, 1600, 3200):
        t = np.arange(n + 1) * (10.0 / n)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            ys.append(loop.simulate(t, r=1.0).y[:: n // 200])
    d = [float(np.max(np.abs(a - b))) for a, b in zip(ys, ys[1:])]
    lines = [f"{'step response: differences as the step halves from 0.05':>52} " + " ".join(f"{x:.2e}" for x in d),
             f"{'observed orders':>52} " + " ".join(f"{math.log2(a / b):.2f}" for a, b in zip(d, d[1:]))]
    t = np.arange(10**6 + 1) * (2 * math.pi / 1000)
    r = np.sin(t)
    run_loop = ResetRunner.run_loop
    for name, hidden in (("1e6 samples, 2000 resets: fused compiled loop", False),
                         ("1e6 samples, 2000 resets: runner stepped from Python", True)):
        if hidden:
            ResetRunner.run_loop = None
        try:
            with warnings.catch_warnings():  # the kernels loaded: 100 samples are too short to judge
                warnings.simplefilter("ignore")
                loop.simulate(t[:100], r=r[:100])
            t0 = time.process_time()
            loop.simulate(t, r=r, period=2 * math.pi)
            dt = time.process_time() - t0
        finally:
            ResetRunner.run_loop = run_loop
        lines.append(f"{name:>52} {dt:9.3f} {dt / unit:14.0f}")
    return lines


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--quick", action="store_true")
    p.add_argument("--tasks", action="store_true")
    ns = p.parse_args(argv)
    unit = calibration()
    print(f"calibration (numpy sin+cos of 1e6 values): {unit * 1e3:.1f} ms\n")
    if ns.tasks:
        print("3. the tasks of higsym reproduce, cold cache")
        print("\n".join(tasks(unit)))
        return 0
    print("1. accuracy of the exact orbits against simulations of the loop")
    print("\n".join(accuracy(ns.quick)))
    print("\n2. speed")
    print("\n".join(speed(ns.quick, unit)))
    print("\n3. the tasks of higsym reproduce, cold cache")
    print("\n".join(tasks(unit)))
    print("\n4. a reset loop in time (CPU [s], x calibration)")
    print("\n".join(reset_loop(unit)))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
