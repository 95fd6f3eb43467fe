"""Time-domain engine benchmarks: ``python benchmarks/timedomain.py [--quick]`` prints the tables.

1. ``simulate`` on broadband input (filtered noise) of ``N`` samples, ``N = 2**12 .. 2**20``, for
   each method and variant: wall time and peak resident memory (each run in a fresh
   process, so the peak is that run's), and the exponent fitted to time against ``N``.
2. The streaming stepper: cost per step with full and compressed memory against the record
   length, and the compressed memory's largest deviation from the full one.

Not part of the test run; the tests assert correctness, this measures.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import time

import numpy as np

_RUN = r"""
import json, resource, sys, time
import numpy as np
from scipy.signal import butter, lfilter
from higsym import FractionalHIGS, simulate
N, method, variant = int(sys.argv[1]), sys.argv[2], sys.argv[3]
rng = np.random.default_rng(1)
b, a = butter(2, 0.05)
t = np.arange(N) * 1e-2
e = lfilter(b, a, rng.standard_normal(N)) + 0.3 * np.sin(0.5 * t)
base = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
t0 = time.perf_counter()
sim = simulate(FractionalHIGS(0.6, 1.3, 0.9), t, e, method=method, variant=variant)
dt = time.perf_counter() - t0
peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
print(json.dumps({"time": dt, "peak_mb": peak / 1024, "extra_mb": (peak - base) / 1024,
                  "events": len(sim.events), "fallbacks": sim.fallbacks}))
"""


def simulate_scaling(sizes) -> list[str]:
    lines = [f"{'N':>8} {'method':>9} {'variant':>11} {'time [s]':>9} {'peak RSS [MB]':>14} "
             f"{'events':>8} {'fallbacks':>9}"]
    fits = []
    for method in ("periodic", "causal"):
        for variant in ("paper", "projection"):
            times = []
            for N in sizes:
                out = subprocess.run([sys.executable, "-c", _RUN, str(N), method, variant], capture_output=True,
                                     text=True, check=True).stdout
                r = json.loads(out)
                times.append(r["time"])
                lines.append(f"{N:>8} {method:>9} {variant:>11} {r['time']:>9.2f} {r['peak_mb']:>14.0f} "
                             f"{r['events']:>8} {r['fallbacks']:>9}")
            big = [i for i, n in enumerate(sizes) if n >= 2**14] or list(range(len(sizes)))
            slope = np.polyfit(np.log([sizes[i] for i in big]), np.log([times[i] for i in big]), 1)[0]
            fits.append(f"  {method}/{variant}: time ~ N^{slope:.2f} (fitted for N >= {sizes[big[0]]})")
    return lines + ["", "fitted exponents:"] + fits


def stepper_cost(lengths) -> list[str]:
    from higsym import FractionalHIGS
    from higsym.timedomain.stepper import Stepper

    m = FractionalHIGS(0.6, 1.3, 0.9)
    h = 1e-3
    lines = [f"{'steps':>8} {'full [us/step]':>15} {'compressed [us/step]':>21} {'max |u_c - u_f|':>16}"]
    for n in lengths:
        e = np.sin(3 * h * np.arange(n)) + 0.4 * np.sin(17 * h * np.arange(n))
        res = {}
        for memory in ("full", "compressed"):
            if memory == "full" and n > 2**17:
                continue
            s = Stepper(m, h, n, memory=memory)
            t0 = time.perf_counter()
            u = np.array([s.step(x) for x in e])
            res[memory] = (time.perf_counter() - t0) / n * 1e6, u
        full = f"{res['full'][0]:15.1f}" if "full" in res else f"{'(skipped)':>15}"
        dev = f"{np.max(np.abs(res['full'][1] - res['compressed'][1])):16.1e}" if "full" in res else f"{'-':>16}"
        lines.append(f"{n:>8} {full} {res['compressed'][0]:21.1f} {dev}")
    return lines


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__)
    p.add_argument("--quick", action="store_true", help="sizes up to 2**16 and stepper records up to 2**14")
    ns = p.parse_args(argv)
    sizes = [2**k for k in range(12, 17 if ns.quick else 21, 2 if ns.quick else 1)]
    print("simulate, broadband input (filtered noise plus a sine), FractionalHIGS(0.6, 1.3, 0.9)")
    print("\n".join(simulate_scaling(sizes)))
    print()
    print("streaming stepper, FractionalHIGS(0.6, 1.3, 0.9), two-tone input, step 1 ms")
    print("\n".join(stepper_cost([2**k for k in range(12, 15 if ns.quick else 21, 2)])))
    return 0


if __name__ == "__main__":
    sys.exit(main())
