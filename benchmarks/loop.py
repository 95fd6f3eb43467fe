"""Loop benchmarks: ``python benchmarks/loop.py`` prints a table.

1. A 0.1 s simulation of the paper's PID loop (ideal PD, alpha = 0.68, both variants) at the
   converged step (2e-6 s: 50 001 steps) with full and compressed fractional memory, and the
   largest difference between the two.
2. The proper-PD study: overshoot against the PD's pole ``omega_f`` at alpha = 0.68, the ideal-PD
   value, the limit estimated from the last three poles and the rate.

Not part of the test run; the tests assert correctness, this measures.
"""

from __future__ import annotations

import sys
import time

import numpy as np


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
    from higsym.closedloop import pd_pole_study

    lines = []
    for variant in ("paper", "projection"):
        r = pd_pole_study(0.68, factors=(10, 30, 100, 300, 1000), variant=variant)
        lines.append(f"{variant}: overshoot at omega_f/omega_t = {r['factors']}: "
                     + ", ".join(f"{o:.3f}" for o in r["overshoot"])
                     + f" %; ideal PD {r['ideal']:.3f} %; limit {r['limit']:.3f} %, rate omega_f^-{r['rate']:.2f}, "
                       f"gap to the ideal {r['gap_to_ideal']:.2f} points")
    return lines


def main() -> int:
    print("PID loop, 0.1 s at step 2e-6 s (alpha = 0.68, ideal PD)")
    print("\n".join(loop_timing()))
    print()
    print("proper PD (1 + s/omega_d)/(1 + s/omega_f) against the ideal PD, alpha = 0.68")
    print("\n".join(pd_study()))
    return 0


if __name__ == "__main__":
    sys.exit(main())
