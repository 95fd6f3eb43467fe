"""The band orbits' multipliers with fractional memory: ``python benchmarks/orbit_stability.py``.

The paper's PID loop at alpha = 0.68, the orbit without half-wave symmetry (1024 samples) at 74.0, 75.157 and
76.9 rad/s (continued from 75.157 in three steps each way, as tests/test_orbit_band.py), and its
``PeriodicOrbit.stability`` (400 steps per period, 100 periods of history) with the memories' infinite periodic
past (``past="infinite"``, the default) and with the finite history only (``past="finite"``): the leading loop
multiplier, the approach per period of the recurrence started next to the orbit along its eigenvector
(``check_periods``), the verdict, the history error and CPU seconds (``time.process_time``). Not part of the test
run; the tests assert correctness.
"""

from __future__ import annotations

import sys
import time

import numpy as np


def main() -> int:
    from higsym.loop import pid_loop
    from higsym.orbit import periodic_orbit

    band = float(np.logspace(np.log10(50.0), 4, 40)[3])
    loop = pid_loop(0.68)
    centre = periodic_orbit(loop, band, samples=1024, symmetry="none")
    print(f"{'omega':>8} {'past':>8} {'periods':>7} {'loop |mu|':>10} {'approach':>9} {'verdict':>10} "
          f"{'history_error':>13} {'CPU-s':>6}")
    for target, periods in ((74.0, 10), (band, 10), (76.9, 30)):
        o = centre
        for w in np.linspace(band, target, 4)[1:] if target != band else ():
            o = periodic_orbit(loop, float(w), samples=1024, starts=(o,), all_starts=False, fallback=False)
        for past in ("finite", "infinite"):
            c0 = time.process_time()
            st = o.stability(steps_per_period=400, history=100, check_periods=periods, past=past)
            print(f"{o.omega:8.3f} {past:>8} {periods:7d} {st.largest:10.4f} {st.approach:9.4f} {st.verdict:>10} "
                  f"{st.history_error:13.2g} {time.process_time() - c0:6.1f}", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
