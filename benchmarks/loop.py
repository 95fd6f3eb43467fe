"""Loop benchmarks: ``python benchmarks/loop.py`` prints a table.

0. ``Loop.simulate`` of the paper's PID loop (ideal PD, 0.1 s at 2e-6 s: 50 001 samples) against
   python-control's ``forced_response`` of the alpha = 0 loop (the linear PID loop's closed-loop
   transfer function, proper) on the same samples, with a calibration row (numpy's sin and cos of
   a fixed array). Targets (issue 20): alpha = 0 within 2x, 0 < alpha < 1 within 5x.
1. A 0.1 s simulation of the paper's PID loop (ideal PD, alpha = 0.68, both variants) at the
   converged step (2e-6 s: 50 001 steps) with full and compressed fractional memory, and the
   largest difference between the two.
2. The proper-PD study: overshoot against the PD's pole ``omega_f`` at alpha = 0.68, the ideal-PD
   value, the limit estimated from the last three poles and the rate.
3. The fused sample loop (issue 22): ``Loop.simulate`` of the PID loop with the runner's whole
   sample loop in one compiled call (``run_loop``, :mod:`higsym.timedomain.blocks`) against the
   per-sample loop (the runner stepped from Python, its run_loop hidden), CPU seconds, and the 42
   PID rows of ``higsym reproduce`` (``reproduce._pid_row_task`` over ALPHAS x both variants x
   the ideal PD, 10 and 100 omega_t) in CPU seconds on a cold cache (target: 15 CPU-s), with the
   calibration.

``--quick``: part 0 only; ``--rows``: part 3 only.

Not part of the test run; the tests assert correctness, this measures.
"""

from __future__ import annotations

import sys
import time
import warnings

import numpy as np
from run import _best  # benchmarks/run.py: the best of several timings


def against_python_control() -> list[str]:
    import control as ct

    from higsym.loop import pid_loop

    x = np.linspace(0.0, 100.0, 10**6)
    calibration = _best(lambda: (np.sin(x), np.cos(x)), 3)
    t = np.arange(50001) * 2e-6
    s = ct.tf("s")
    wc = 200 * np.pi
    K_p, w_d, w_t, w_i = wc**2 / 1.8, wc / 1.8, 1.8 * wc, wc / 10
    T = ct.feedback(K_p * (1 + s / w_d) / (1 + s / w_t) * (1 + w_i / s) / s**2, 1)
    floor = _best(lambda: ct.forced_response(T, t, np.ones_like(t)), 3)
    lines = [f"calibration (numpy sin+cos of 1e6 values): {calibration * 1e3:.1f} ms",
             f"{'':>28} {'time [s]':>9} {'us/step':>8} {'ratio':>7} {'target':>7}",
             f"{'control.forced_response':>28} {floor:9.3f} {floor / t.size * 1e6:8.2f} {1:7.2f} {'floor':>7}"]
    for alpha in (0.0, 0.3, 0.68, 1.0):
        loop = pid_loop(alpha)
        with warnings.catch_warnings():  # 100 samples of the step's rise: no verdict wanted, only the kernels loaded
            warnings.simplefilter("ignore")
            loop.simulate(t[:100], r=1.0)
        dt = _best(lambda: loop.simulate(t, r=1.0, hold="zoh"), 2)
        target = "2x" if alpha == 0 else ("5x" if alpha < 1 else "-")
        lines.append(f"{f'Loop.simulate, alpha = {alpha:g}':>28} {dt:9.3f} {dt / t.size * 1e6:8.2f} {dt / floor:7.2f}"
                     f" {target:>7}")
    y = pid_loop(0.0).simulate(t, r=1.0, hold="zoh").y
    lines.append(f"alpha = 0 against forced_response: max |y - y_control| = "
                 f"{np.max(np.abs(y - ct.forced_response(T, t, np.ones_like(t)).outputs)):.1e}")
    return lines


def loop_timing() -> list[str]:
    from higsym.loop import pid_loop

    t = np.arange(50001) * 2e-6
    lines = [f"{'variant':>10} {'memory':>10} {'time [s]':>9} {'us/step':>8} {'max |y_c - y_f|':>16}"]
    for variant in ("paper", "projection"):
        ys = {}
        for memory in ("full", "compressed"):
            loop = pid_loop(0.68)
            t0 = time.perf_counter()
            r = loop.simulate(t, r=1.0, variant=variant, memory=memory, hold="zoh")
            dt = time.perf_counter() - t0
            ys[memory] = r.y
            diff = f"{np.max(np.abs(ys['full'] - r.y)):16.1e}" if memory == "compressed" else f"{'-':>16}"
            lines.append(f"{variant:>10} {memory:>10} {dt:9.2f} {dt / t.size * 1e6:8.1f} {diff}")
    return lines


def pd_study() -> list[str]:
    from higsym.paper.closedloop import pd_pole_study

    lines = []
    for variant in ("paper", "projection"):
        r = pd_pole_study(0.68, factors=(10, 30, 100, 300, 1000), variant=variant)
        lines.append(f"{variant}: overshoot at omega_f/omega_t = {r['factors']}: "
                     + ", ".join(f"{o:.3f}" for o in r["overshoot"])
                     + f" %; ideal PD {r['ideal']:.3f} %; limit {r['limit']:.3f} %, rate omega_f^-{r['rate']:.2f}, "
                       f"gap to the ideal {r['gap_to_ideal']:.2f} points")
    return lines


def fused_loop() -> list[str]:
    """CPU seconds of the fused and the per-sample loop, and of the 42 PID rows on a cold cache."""
    import os
    import tempfile

    os.environ["HIGSYM_CACHE_DIR"] = tempfile.mkdtemp(prefix="higsym-bench-")  # cold: nothing from a cache
    from run import calibration

    from higsym.composite import CompositeRunner
    from higsym.loop import pid_loop
    from higsym.model import ALPHAS
    from higsym.paper import reproduce
    from higsym.paper.closedloop import PIDParameters

    unit = calibration()
    lines = [f"calibration (numpy sin+cos of 1e6 values): {unit * 1e3:.1f} ms",
             f"{'PID loop, 0.1 s at 2e-6 s':>34} {'fused [CPU-s]':>14} {'per sample':>11} {'ratio':>6} {'max |dy|':>9}"]
    t = np.arange(50001) * 2e-6
    for alpha, variant in ((0.1, "projection"), (0.68, "paper"), (1.0, "paper")):
        loop = pid_loop(alpha)
        with warnings.catch_warnings():  # 100 samples of the step's rise: only the kernels loaded
            warnings.simplefilter("ignore")
            loop.simulate(t[:100], r=1.0)
        t0 = time.process_time()
        fast = loop.simulate(t, r=1.0, variant=variant, hold="zoh")
        fused = time.process_time() - t0
        saved, CompositeRunner.run_loop = CompositeRunner.run_loop, None
        try:
            t0 = time.process_time()
            slow = loop.simulate(t, r=1.0, variant=variant, hold="zoh")
            stepped = time.process_time() - t0
        finally:
            CompositeRunner.run_loop = saved
        lines.append(f"{f'alpha = {alpha:g}, {variant}':>34} {fused:14.3f} {stepped:11.3f} {stepped / fused:6.1f} "
                     f"{np.max(np.abs(fast.y - slow.y)):9.1e}")
    omega_t = PIDParameters().omega_t
    t0 = time.process_time()
    slowest = []
    for a in ALPHAS:
        for v in ("paper", "projection"):
            for f in (None, 10.0, 100.0):
                t1 = time.process_time()
                reproduce._pid_row_task(float(a), v, None if f is None else f * omega_t)
                slowest.append((time.process_time() - t1, a, v, f))
    total = time.process_time() - t0
    lines.append(f"the 42 PID rows of reproduce (cold cache): {total:.1f} CPU-s ({total / unit:.0f} x calibration; "
                 f"target 15 CPU-s); slowest: " + ", ".join(f"alpha {a:g} {v} {f or 'ideal'}: {c:.1f} s"
                                                              for c, a, v, f in sorted(slowest)[::-1][:3]))
    return lines


def main() -> int:
    if "--rows" in sys.argv:
        print("\n".join(fused_loop()))
        return 0
    print("PID loop against python-control, 0.1 s at step 2e-6 s (ideal PD, a unit step)")
    print("\n".join(against_python_control()))
    print()
    if "--quick" in sys.argv:
        return 0
    print("PID loop, 0.1 s at step 2e-6 s (alpha = 0.68, ideal PD)")
    print("\n".join(loop_timing()))
    print()
    print("proper PD (1 + s/omega_d)/(1 + s/omega_f) against the ideal PD, alpha = 0.68")
    print("\n".join(pd_study()))
    print()
    print("the fused sample loop (issue 22)")
    print("\n".join(fused_loop()))
    return 0


if __name__ == "__main__":
    sys.exit(main())
