"""Orbits followed in frequency (issue 26): ``python benchmarks/bifurcation.py [--pid] [--band]`` prints the cost.

1. Reference oscillators (:class:`higsym.bifurcation.PolynomialElement`, memoryless, exact periodic map):
   Duffing's resonance continued from 1.2 to 4 rad/s (its two folds) without and with the multipliers, the
   quadratic oscillator continued through its period-doubling tongue, and the period-2T orbit inside it.
   Columns: CPU seconds, points, events found (with their frequencies and multipliers).
2. ``--pid``: the paper's PID loop at alpha = 0.68 (2048 samples per period): the half-wave symmetric branch
   continued from 74 rad/s upwards (where it ends), the asymmetric band orbit continued down and up, and
   :func:`~higsym.bifurcation.steady_states` at 75.157 rad/s (the period-T orbit, its mirror image, the
   period-2T search).
3. ``--band``: part 3 of the issue: the band orbit at three frequencies against the loop's sampled recurrence
   started on it (:func:`~higsym.bifurcation.check_on_orbit`: the memory's infinite periodic past, extrapolated
   in the step; finite histories from rest as the independent check).

CPU times (``time.process_time``) on a shared machine are upper bounds; the calibration (numpy's sin and cos of
1e6 values, ``benchmarks/run.py``) is printed beside. Set ``HIGSYM_CACHE_DIR`` to a fresh folder for cold runs.
"""

from __future__ import annotations

import argparse
import sys
import time

import numpy as np
from run import calibration  # benchmarks/run.py: numpy's sin+cos of 1e6 values


def _cpu(fn):
    t = time.process_time()
    out = fn()
    return out, time.process_time() - t


def _events(branch) -> str:
    return "; ".join(f"{e.kind} {e.omega:.6f} (mu {complex(e.multiplier).real:+.5f})" for e in branch.events) or "-"


def oscillators() -> list[str]:
    import control as ct

    from higsym.bifurcation import PolynomialElement, continue_orbit, subharmonic_orbit
    from higsym.loop import Loop

    s = ct.tf("s")
    lines = ["case | CPU s | points | events", "--- | --- | --- | ---"]
    duffing = Loop(1 / (s**2 + 0.1 * s + 1), PolynomialElement(c3=1.0), parallel=1.0)
    o = duffing.periodic_orbit(1.2, source="d", samples=64, starts=("df",), all_starts=False)
    for stab in (False, True):
        b, t = _cpu(lambda: continue_orbit(o, 4.0, ds=0.05, ds_max=0.3, stability=stab))
        lines.append(f"Duffing 1.2 -> 4 rad/s, stability={stab} | {t:.2f} | {b.omega.size} | {_events(b)}")
    quad = Loop(1 / (s**2 + 0.02 * s + 1), PolynomialElement(c2=1.0, c3=1.0), parallel=1.0)
    o = quad.periodic_orbit(2.2, source="d", amplitude=0.5, samples=64, starts=("df",), all_starts=False,
                            symmetry="none")
    b, t = _cpu(lambda: continue_orbit(o, 3.2, ds=0.02, ds_max=0.02, stability=True))
    lines.append(f"quadratic oscillator 2.2 -> 3.2 rad/s, stability | {t:.2f} | {b.omega.size} | {_events(b)}")
    sub, t = _cpu(lambda: subharmonic_orbit(quad, 2.83, 2, source="d", amplitude=0.5, samples=128))
    mu, verdict = sub.stability()
    lines.append(f"its period-2T orbit at 2.83 rad/s (from a simulation) | {t:.2f} | 1 | genuine {sub.genuine}, "
                 f"|Y_1| = {abs(sub.hosidf('y', 1)):.5f}, {verdict}, largest |mu| {np.max(np.abs(mu)):.4f}")
    return lines


def pid() -> list[str]:
    from higsym.bifurcation import continue_orbit, steady_states
    from higsym.loop import pid_loop
    from higsym.orbit import periodic_orbit

    loop = pid_loop(0.68)
    band = float(np.logspace(np.log10(50.0), 4, 40)[3])
    lines = ["PID loop, alpha = 0.68 | CPU s | points | switches per period | events", "--- | --- | --- | --- | ---"]
    o, t0 = _cpu(lambda: loop.periodic_orbit(74.0, starts=("df",), all_starts=False))
    b, t = _cpu(lambda: continue_orbit(o, 78.0, ds=0.002, ds_min=1e-6, ds_max=0.005, max_points=60))
    lines.append(f"symmetric branch from 74 rad/s up (start {t0:.1f} s) | {t:.1f} | {b.omega.size} | "
                 f"{sorted(set(b.switches.tolist()))} | {_events(b)}")
    a, t0 = _cpu(lambda: periodic_orbit(loop, band, symmetry="none"))
    for stop in (74.5, 78.5):
        b, t = _cpu(lambda: continue_orbit(a, stop, ds=0.002, ds_min=1e-6, ds_max=0.005, max_points=80))
        lines.append(f"asymmetric branch from {band:.3f} towards {stop} (start {t0:.1f} s) | {t:.1f} | "
                     f"{b.omega.size} | {sorted(set(b.switches.tolist()))} | {_events(b)}; omega {b.omega.min():.5f}"
                     f"..{b.omega.max():.5f}, S_0 {b.mean().min():.4g}..{b.mean().max():.4g}")
    r, t = _cpu(lambda: steady_states(loop, band, ks=(2,), stability={"steps_per_period": 400, "history": 100}))
    lines.append(f"steady_states at {band:.3f} | {t:.1f} | {len(r.found)} | | " + r.summary().replace("\n", " /"))
    return lines


def band() -> list[str]:
    from higsym.bifurcation import check_on_orbit
    from higsym.loop import pid_loop
    from higsym.orbit import periodic_orbit

    loop = pid_loop(0.68)
    cross = (32, 64, 128)
    lines = ["omega | CPU s | mean S_0 | raw (finest) S_0, S_1, max n<=6 | extrapolated S_0, S_1, max n<=6 | "
             f"step order | finite history {cross} from rest: difference, exponent | approach per period | "
             "memory change", "--- | --- | --- | --- | --- | --- | --- | --- | ---"]
    for w in (75.0, 75.157, 76.0):
        o = periodic_orbit(loop, w, symmetry="none")
        c, t = _cpu(lambda: check_on_orbit(o, cross_check=cross))
        lines.append(f"{w} | {t:.1f} | {o.mean('e'):.6e} | {c.raw[0]:.2e}, {c.raw[1]:.2e}, {np.max(c.raw):.2e} | "
                     f"{c.extrapolated[0]:.2e}, {c.extrapolated[1]:.2e}, {np.max(c.extrapolated):.2e} | "
                     f"{c.step_order:.2f} | {', '.join(f'{d:.2e}' for d in c.history_differences)}, "
                     f"{c.history_exponent:.3f} | {c.approach:.4f} | {c.memory_change:.1e}")
        lines.append(f"  (extrapolated, n = 0..6: {', '.join(f'{d:.1e}' for d in c.extrapolated)}; raw: "
                     f"{', '.join(f'{d:.1e}' for d in c.raw)})")
    return lines


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--pid", action="store_true", help="the PID loop's branches (minutes)")
    p.add_argument("--band", action="store_true", help="part 3: the band orbits against the recurrence (minutes)")
    args = p.parse_args(argv)
    print(f"calibration (numpy sin + cos of 1e6 values): {calibration():.4f} s")
    for part in [oscillators] + ([pid] if args.pid else []) + ([band] if args.band else []):
        print()
        print("\n".join(part()), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
