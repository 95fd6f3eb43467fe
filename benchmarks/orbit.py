"""Closed-loop frequency-response benchmarks: ``python benchmarks/orbit.py [--quick]`` prints two tables.

1. Verification: the exact periodic orbit (:func:`higsym.orbit.periodic_orbit`) against
   simulations of the loop (:func:`higsym.orbit.verify_orbit`): the paper's PID loop at several
   alpha and both variants, and two other plants. Elements without memory start the simulation
   on the orbit (steps 8000/16000/32000 per period); fractional elements start from rest
   (80 periods, 2000/4000/8000 steps, the start-up tail removed by Aitken's extrapolation).
   Columns: the first harmonic's and the worst other harmonic's (n <= 25) difference relative to
   |S_1|, raw (finest step, last period) and extrapolated; the largest Floquet multiplier (or,
   with memory, the observed approach ratio per period).
2. Speed: a 100-frequency sweep of the PID loop (alpha = 0.68, n up to 101) on a 2-process pool,
   and the number of frequencies per second in one process; the calibration (numpy sin + cos of
   1e6 values) beside, so that runs on a loaded machine compare as ratios.
3. The transition band (issue 26, docs/orbits.md): each frequency of the paper's 40-frequency sweep
   in 50-100 rad/s for alpha = 0.68, 1 and 0.3 solved alone (``periodic_orbit`` from the
   describing function, no predecessor): seconds, whether the orbit is half-wave symmetric, its
   mean ``S_0`` and ``|S_1|``; and the orbit stability (``PeriodicOrbit.stability``) at two of them.

4. The search's cost (issue 26 part 4, issue 22 part 1; docs/orbits.md, Low frequencies): single
   ``periodic_orbit(pid_loop(alpha), omega)`` calls (the defaults: every start, ``BUDGET`` CPU-s) at
   found and failing frequencies, CPU seconds each and what was found or why not; the paper's sweep
   (``closed_loop_hosidf``, 40 frequencies from 50 to 1e4 rad/s, n <= 101, serial) per alpha in CPU
   seconds; the 100-frequency sweep per alpha with the default executor in wall seconds.

``--quick`` halves the steps and periods; ``--speed`` runs only parts 2 and 3; ``--search`` only part 4
(``HIGSYM_CACHE_DIR`` does not matter: nothing here is cached). Not part of the test run; the tests
assert correctness. CPU seconds are ``time.process_time`` (every thread of the process).
"""

from __future__ import annotations

import argparse
import sys
import time

import numpy as np
from run import calibration  # benchmarks/run.py: numpy's sin+cos of 1e6 values


def cases():
    import control as ct

    from higsym import HIGS, FractionalHIGS
    from higsym.loop import Loop, pid_loop

    s = ct.tf("s")
    out = [(f"PID, alpha = {a}", pid_loop(a), 1000.0) for a in (1.0, 0.68, 0.3)]
    out.append(("HIGS on 1/(s(s+1))", Loop(1 / (s * (s + 1)), HIGS(omega_h=1, k_h=2), pre=2.0), 0.5))
    out.append(("FrHIGS(0.5) on a resonance", Loop(1 / (s**2 + 0.2 * s + 4), FractionalHIGS(0.5, 1.0, 2.0),
                                                 pre=3 * (1 + s) / (1 + s / 30)), 1.5))
    return out


def verification(quick: bool) -> list[str]:
    from higsym.orbit import verify_orbit

    scale = 2 if quick else 1
    head = (f"{'loop':>28} {'variant':>10} {'omega':>7} {'raw S_1':>9} {'raw n>1':>9} {'ext S_1':>9} "
            f"{'ext n>1':>9} {'|mu|max / approach':>19} {'time [s]':>8}")
    lines = [head]
    for name, loop, w in cases():
        for variant in ("paper", "projection"):
            o = loop.periodic_orbit(w, variant=variant)
            if loop.has_memory():
                c = verify_orbit(o, steps_per_period=tuple(m // scale for m in (2000, 4000, 8000)), periods=80 // scale)
                stab = f"approach {c.approach:.3f}"
            else:
                c = verify_orbit(o, steps_per_period=tuple(m // scale for m in (8000, 16000, 32000)))
                stab = f"|mu| {np.max(np.abs(o.floquet_multipliers())):.4f}"
            lines.append(f"{name:>28} {variant:>10} {w:7.4g} {c.raw[0]:9.1e} {np.max(c.raw[1:]):9.1e} "
                         f"{c.extrapolated[0]:9.1e} {np.max(c.extrapolated[1:]):9.1e} {stab:>19} {c.seconds:8.1f}")
    return lines


def band() -> list[str]:
    from higsym.loop import pid_loop

    w = np.logspace(np.log10(50.0), 4, 40)
    w = w[w <= 100.0]
    lines = [f"{'alpha':>6} {'omega':>8} {'time [s]':>9} {'/calib':>7} {'symmetric':>9} {'S_0':>10} {'|S_1|':>10}"]
    for a in (0.68, 1.0, 0.3):
        loop = pid_loop(a)
        for x in w:
            c = calibration()
            t0 = time.perf_counter()
            o = loop.periodic_orbit(float(x), starts=("df",), all_starts=False)
            dt = time.perf_counter() - t0
            lines.append(f"{a:6.2f} {x:8.3f} {dt:9.2f} {dt / c:7.0f} {str(o.half_wave_symmetric):>9} "
                         f"{o.mean('e'):10.3g} {abs(complex(o.hosidf('e', 1))):10.5g}")
    for a, x in ((0.68, float(w[3])), (1.0, float(w[3]))):
        o = pid_loop(a).periodic_orbit(x, starts=("df",), all_starts=False)
        st = o.stability(steps_per_period=400, history=100) if a < 1 else o.stability()
        lines.append(f"stability alpha = {a}, omega = {x:.3f}: {st.verdict}, largest loop |mu| {st.largest:.4f}, "
                     f"max |mu| {np.max(np.abs(st.multipliers)):.6f} (margin {st.margin:.1e}, {st.dimension} states, "
                     f"{st.seconds:.1f} s)")
    return lines


def speed() -> list[str]:
    from concurrent.futures import ProcessPoolExecutor

    from higsym.loop import pid_loop

    loop = pid_loop(0.68)
    w = np.logspace(np.log10(50.0), 4, 100)
    lines = [f"calibration (numpy sin + cos of 1e6 values): {calibration():.4f} s"]
    with ProcessPoolExecutor(2) as pool:
        t0 = time.perf_counter()
        r = loop.closed_loop_hosidf(w, n_max=101, executor=pool, progress=False)
        dt = time.perf_counter() - t0
    lines.append(f"100 frequencies (50 to 1e4 rad/s), n <= 101, 2 processes: {dt:.1f} s "
                 f"({len(r.failures)} without an orbit; median {np.median(r.iterations):.0f} Newton steps)")
    t0 = time.perf_counter()
    loop.closed_loop_hosidf(w[50:60], n_max=101, progress=False)
    dt = time.perf_counter() - t0
    lines.append(f"one process, 10 frequencies around the crossover: {dt / 10:.2f} s per frequency")
    return lines


#: (alpha, omega) of the single calls in part 4: the brief's found and failing frequencies
SEARCH_CASES = [(1.0, 5.0), (1.0, 30.0), (1.0, 75.16), (1.0, 150.0), (1.0, 600.0), (0.68, 5.0), (0.68, 30.0),
                (0.68, 75.16), (0.68, 150.0), (0.3, 5.0), (0.3, 30.0), (0.3, 75.16), (0.3, 150.0)]


def search() -> list[str]:
    from higsym.loop import pid_loop
    from higsym.orbit import BUDGET, OrbitError, periodic_orbit

    lines = [f"calibration (numpy sin + cos of 1e6 values): {calibration():.4f} s; budget {BUDGET:g} CPU-s per call",
             f"{'alpha':>6} {'omega':>7} {'CPU [s]':>8} {'wall [s]':>8}  result"]
    pid_loop(1.0).periodic_orbit(1000.0)  # the compiled kernels loaded once, outside the measurements
    for a, w in SEARCH_CASES:
        loop = pid_loop(a)
        c0, t0 = time.process_time(), time.perf_counter()
        try:
            o = periodic_orbit(loop, w)
            what = (f"found from {o.start!r}, residual {o.residual:.1e}, {o.switches_per_period} switches, "
                    f"{'symmetric' if o.half_wave_symmetric else 'not half-wave symmetric'}, "
                    f"|S_1| {abs(complex(o.hosidf('e', 1))):.6g}")
        except OrbitError as exc:
            text = str(exc)
            best = min((float(x.split()[0]) for x in text.split("residual ")[1:] if x.split()[0][0].isdigit()),
                       default=float("nan"))
            what = f"OrbitError (best residual {best:.2g}); diagnosis: " + text.split("Diagnosis: ")[1].split(";")[0]
        lines.append(f"{a:6.2f} {w:7.2f} {time.process_time() - c0:8.2f} {time.perf_counter() - t0:8.2f}  {what}")
    return lines


def sweeps() -> list[str]:
    from higsym.loop import pid_loop

    lines = [f"calibration: {calibration():.4f} s"]
    total = 0.0
    for a in (1.0, 0.68, 0.3):
        w = np.logspace(np.log10(50.0), 4, 40)
        c0, t0 = time.process_time(), time.perf_counter()
        r = pid_loop(a).closed_loop_hosidf(w, n_max=101, progress=False)
        cpu = time.process_time() - c0
        total += cpu
        lines.append(f"paper sweep, alpha = {a}: 40 frequencies in {cpu:.1f} CPU-s ({time.perf_counter() - t0:.1f} s "
                     f"wall), {len(r.failures)} without an orbit, {int(np.sum(~r.symmetric))} not half-wave symmetric")
    lines.append(f"paper sweep, 3 x 40 frequencies: {total:.1f} CPU-s")
    for a in (1.0, 0.68, 0.3):
        w = np.logspace(np.log10(50.0), 4, 100)
        c0, t0 = time.process_time(), time.perf_counter()
        r = pid_loop(a).closed_loop_hosidf(w, n_max=101, progress=False)
        lines.append(f"100 frequencies, alpha = {a}, default executor: {time.perf_counter() - t0:.1f} s wall "
                     f"({time.process_time() - c0:.1f} CPU-s), {len(r.failures)} without an orbit")
    return lines


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--quick", action="store_true", help="half the steps and periods")
    p.add_argument("--speed", action="store_true", help="only the speed and the band (parts 2 and 3)")
    p.add_argument("--search", action="store_true", help="only the search's cost and the sweeps (part 4)")
    ns = p.parse_args(argv)
    if ns.search:
        print("# 4. the search's cost: single calls (defaults), then the sweeps")
        print("\n".join(search()))
        print("\n".join(sweeps()))
        return 0
    if not ns.speed:
        print("# 1. orbit against loop simulations (differences relative to |S_1|)")
        print("\n".join(verification(ns.quick)))
    print("\n# 2. speed")
    print("\n".join(speed()))
    print("\n# 3. the transition band, each frequency alone (docs/orbits.md)")
    print("\n".join(band()))
    return 0


if __name__ == "__main__":
    sys.exit(main())
