"""Speed and accuracy benchmarks: ``python benchmarks/run.py`` prints a table (``--quick``: the fast rows only).

``--markdown docs/performance.md`` also writes the table as the documentation's performance page, with the
machine, the library versions and the calibration (numpy's sin and cos of 1e6 values) it was measured with.
Not part of the test run; the tests assert correctness, this measures.
"""

from __future__ import annotations

import argparse
import datetime
import os
import platform
import statistics
import subprocess
import sys
import time

import mpmath
import numpy as np


def _best(fn, repeat=5):
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times)


def calibration() -> float:
    """Seconds for numpy's sin and cos of 1e6 values (the best of 5): the calibration the benchmarks print."""
    x = np.random.default_rng(0).random(1_000_000)
    return _best(lambda: (np.sin(x), np.cos(x)), 5)


def bench_import() -> tuple[str, str]:
    code = ("import time; t=time.perf_counter(); import higsym, sys; "
            "print(time.perf_counter()-t, 'sympy' in sys.modules)")
    runs = [subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout.split()
            for _ in range(5)]
    t = statistics.median(float(r[0]) for r in runs)
    return "import higsym", f"{t * 1e3:.0f} ms (sympy imported: {runs[0][1]})"


def bench_derivation() -> tuple[str, str]:
    code = ("import time; t=time.perf_counter(); from higsym.symbolic import harmonics as h; "
            "h.coefficients_direct(); h.coefficients_direct(1); h.coefficients_reduced(); "
            "print(time.perf_counter()-t)")
    t = float(subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout)
    return "cold SymPy derivation of a_n, b_n (general odd n and n = 1)", f"{t:.2f} s"


def _piecewise_output(alpha, omega_h, k_h, omega):
    """float64 steady-state output ``u(tau)`` of eq. ``eq.Fr HIGS TD`` (for the quad and FFT baselines)."""
    from higsym import switching_angle

    g = float(switching_angle(alpha, omega_h, k_h, omega))
    phi = np.pi * alpha / 2
    amp = omega_h * omega ** -alpha

    def u(tau):
        tau = np.mod(tau, 2 * np.pi)
        s = np.where(tau < np.pi, 1.0, -1.0)
        x = np.where(tau < np.pi, tau, tau - np.pi)
        return s * np.where(x < g, amp * (np.sin(x - phi) + np.sin(phi)), k_h * np.sin(x))

    return u, g


def bench_float64() -> list[tuple[str, str]]:
    """The closed form (1000 omegas x 500 odd n) against scipy quad per coefficient and an FFT of samples."""
    from scipy.integrate import quad

    from higsym import FractionalHIGS

    alpha, m = 0.68, FractionalHIGS(0.68, 1.0, 1.0)
    w = np.logspace(-3, 3, 1000)[None, :]
    n = np.arange(1, 1000, 2)[:, None]
    t = _best(lambda: m.hosidf(n, w))
    count = 2 * w.size * n.size  # a_n and b_n
    rate = count / t
    # quad: a sample of coefficients, each integrated over the pieces of one period
    sample_w, sample_n = np.logspace(-3, 3, 5), np.arange(1, 1000, 50)

    def quad_all():
        out = []
        for wv in sample_w:
            u, g = _piecewise_output(alpha, 1.0, 1.0, wv)
            pts = sorted({0.0, g, np.pi, np.pi + g, 2 * np.pi})
            for k in sample_n:
                for wvar in ("cos", "sin"):  # quad's own oscillatory weight (QAWO) on each piece
                    out.append(sum(quad(lambda x: float(u(x)), lo, hi, weight=wvar, wvar=k, limit=200)[0]
                                   for lo, hi in zip(pts[:-1], pts[1:]) if hi > lo) / np.pi)
        return out

    t_q = _best(quad_all, repeat=1)
    quad_rate = 2 * sample_w.size * sample_n.size / t_q
    ref = m.hosidf(sample_n[:, None], sample_w[None, :])
    vals = np.array(quad_all()).reshape(sample_w.size, sample_n.size, 2)
    quad_err = np.max(np.abs(vals[..., 1] + 1j * vals[..., 0] - ref.T) / np.abs(ref[0])[:, None])
    # FFT of the sampled output: 4096 samples per period resolve n <= 999 (but alias the kinks)
    M = 4096
    tau = 2 * np.pi * np.arange(M) / M

    def fft_all():
        U = np.stack([_piecewise_output(alpha, 1.0, 1.0, wv)[0](tau) for wv in w.ravel()])
        return 2j * np.fft.rfft(U, axis=1)[:, 1:1000:2] / M

    t_f = _best(fft_all, repeat=2)
    fft_err = np.max(np.abs(fft_all() - m.hosidf(n, w).T) / np.abs(m.hosidf(1, w).T))
    return [
        ("float64 hosidf, 1000 omegas x 500 odd n",
         f"{t * 1e3:.1f} ms = {rate:.3g} coefficients/s ({rate / 2:.3g} N_n/s)"),
        ("scipy quad (QAWO cos/sin weight) per coefficient",
         f"{quad_rate:.3g} coefficients/s: closed form {rate / quad_rate:.3g}x faster; "
         f"quad error {quad_err:.1e}*|N_1|"),
        ("FFT of 4096 samples per period, same 1000 x 500", f"{t_f * 1e3:.1f} ms: closed form {t_f / t:.2g}x faster; "
                                                           f"FFT error {fft_err:.1e}*|N_1|"),
    ]


def bench_mp(dps=50, count=200) -> tuple[str, str]:
    from higsym import coefficients

    ns = list(range(1, 2 * count, 2))
    t = _best(lambda: coefficients("0.68", 1, 1, ns, 100, dps=dps), repeat=3)
    return (f"mpmath coefficients at {dps} digits",
            f"{t / count * 1e6:.0f} us per (a_n, b_n) = {2 * count / t:.0f} coefficients/s")


def bench_gamma(dps=1000) -> tuple[str, str]:
    from higsym import switching_angle

    t = _best(lambda: switching_angle("0.68", 1, 1, 100, dps=dps), repeat=5)
    return f"gamma at {dps} digits (closed form)", f"{t * 1e3:.2f} ms"


def bench_dps_bound() -> tuple[str, str]:
    """gamma and one (a_1, b_1), (a_3, b_3) pair at the largest dps allowed (the bound's reason)."""
    from higsym import FractionalHIGS
    from higsym._params import MAX_DPS

    m = FractionalHIGS("0.68", 1, 1)
    tg = _best(lambda: m.switching_angle(100, dps=MAX_DPS), repeat=1)
    tc = _best(lambda: m.coefficients([1, 3], 100, dps=MAX_DPS), repeat=1)
    return f"at MAX_DPS = {MAX_DPS} digits: gamma, and (a_n, b_n) for n = 1, 3", f"{tg:.2f} s, {tc:.2f} s"


def bench_accuracy() -> tuple[str, str]:
    """Worst float64 error against mpmath over a hostile grid, relative to |N_1|."""
    from higsym import coefficients

    worst = 0.0
    n = np.arange(1, 102, 2)
    for alpha in (0.0, 1e-9, 0.3, 0.68, 1 - 1e-9, 1.0):
        for w in np.logspace(-6, 6, 13):
            for wh, kh in ((1.0, 1.0), (1e3, 1e-3), (1e-3, 1e3)):
                a, b = coefficients(alpha, wh, kh, n, w)
                am, bm = coefficients(alpha, wh, kh, n, w, dps=30)
                n1 = abs(complex(float(bm[0]), float(am[0])))
                err = max(np.max(np.abs(a - am.astype(float))), np.max(np.abs(b - bm.astype(float)))) / n1
                worst = max(worst, err)
    return "float64 vs mpmath, n <= 101, 234 points (alpha, omega 12 decades, omega_h, k_h 6)", f"{worst:.2e} x |N_1|"


def bench_simulator_convergence() -> list[tuple[str, str]]:
    """Route 3: error of the simulated HOSIDF against the closed form, by samples per period."""
    from higsym import FractionalHIGS, simulated_harmonics

    rows = []
    for params, w in (((0.68, 1.0, 1.0), 100.0), ((1.0, 1.0, 1.0), 1.0), ((0.8, 1.0, 1.0), 1e4)):
        m = FractionalHIGS(*params)
        N = m.hosidf(np.arange(1, 26), w)
        errs, times = [], []
        sizes = [2**k for k in range(12, 21, 2)]
        for S in sizes:
            t0 = time.perf_counter()
            r = simulated_harmonics(m, w, 25, samples=S)
            times.append(time.perf_counter() - t0)
            errs.append(np.max(np.abs(r.N - N)) / abs(N[0]))
        order = -np.polyfit(np.log(sizes), np.log(errs), 1)[0]
        first = next((i for i, e in enumerate(errs) if e <= 1e-8), None)
        at = f"{sizes[first]} samples, {times[first]:.2f} s" if first is not None else "not reached by 2**20"
        rows.append((f"simulator FFT, alpha={params[0]}, omega={w:g}: max|dN_n|/|N_1|, n<=25, by samples "
                     f"{sizes[0]}..{sizes[-1]}",
                     " ".join(f"{e:.1e}" for e in errs) + f" (order {order:.2f}); 1e-8 at {at}"))
    return rows


def bench_gl_order() -> tuple[str, str]:
    from higsym.timedomain.operators import grunwald_letnikov

    f = lambda s: s**2 * np.exp(-s) * np.sin(2 * s)  # noqa: E731
    with mpmath.workdps(25):
        ref = float(mpmath.differint(lambda s: s**2 * mpmath.exp(-s) * mpmath.sin(2 * s), 2.0, 0.6))
    Ms = [250, 500, 1000, 2000, 4000, 8000]
    errs = [abs(grunwald_letnikov(f(np.arange(M + 1) * 2.0 / M), 2.0 / M, 0.6)[-1] - ref) for M in Ms]
    order = -np.polyfit(np.log(Ms), np.log(errs), 1)[0]
    return ("Grunwald-Letnikov D^0.6 at t = 2 vs mpmath.differint, steps 250..8000",
            " ".join(f"{e:.1e}" for e in errs) + f" (order {order:.2f})")


def bench_closedloop() -> list[tuple[str, str]]:
    """All seven step responses at the converged step, and the step-halving study."""
    from higsym.paper.closedloop import ALPHAS, DEFAULT_STEP, convergence_study, step_response

    t0 = time.perf_counter()
    rs = [step_response(a) for a in ALPHAS]
    total = time.perf_counter() - t0
    rows = [(f"7 PID step responses, step {DEFAULT_STEP:g} s, t_end 0.05 s", f"{total:.1f} s (target < 60 s)")]
    for a, r in zip(ALPHAS, rs):
        c = convergence_study(a)
        rows.append((f"  alpha = {a:g}: overshoot, settling (2 %), halving-step change",
                     f"{r.overshoot:.3f} %, {r.settling_time * 1e3:.3f} ms; {c['overshoot_change']:.1e}, "
                     f"{c['settling_time_change']:.1e}"))
    return rows


def bench_architectures() -> list[tuple[str, str]]:
    """Time-domain FFT of both architectures against their HOSIDFs (n <= 7)."""
    from higsym import GeneralizedHIGS, ParallelHIGS, simulated_harmonics

    rows = []
    for model in (GeneralizedHIGS(0.68), ParallelHIGS(0.5)):
        t0 = time.perf_counter()
        sim = simulated_harmonics(model, 100.0, 7)
        dt = time.perf_counter() - t0
        ref = model.hosidf(np.arange(1, 8), 100.0)
        err = np.max(np.abs(sim.N - ref)) / abs(ref[0])
        rows.append((f"{type(model).__name__} at omega = 100: simulated vs HOSIDF, n <= 7",
                     f"{err:.1e}*|N_1| ({sim.simulation.t.size} samples, {dt:.1f} s)"))
    return rows


def _machine() -> list[str]:
    import scipy

    import higsym

    cpu = next((line.split(":", 1)[1].strip() for line in open("/proc/cpuinfo") if line.startswith("model name")),
               platform.processor() or platform.machine()) if os.path.exists("/proc/cpuinfo") else platform.machine()
    return [f"machine: {cpu}, {os.cpu_count()} cores, {platform.system()} {platform.release()}",
            f"Python {platform.python_version()}, numpy {np.__version__}, scipy {scipy.__version__}, "
            f"mpmath {mpmath.__version__}, higsym {higsym.__version__}",
            f"calibration: numpy's sin and cos of 1e6 values in {calibration() * 1e3:.1f} ms (best of 5)"]


def markdown(rows, machine: list[str], quick: bool) -> str:
    """The performance page: what was measured, on what, and the table."""
    command = "python benchmarks/run.py" + (" --quick" if quick else "") + " --markdown docs/performance.md"
    lines = ["# Performance", "",
             f"Measured by `{command}` (from the clone's root) on {datetime.date.today().isoformat()}; the page is",
             "written by that command, so re-running it on your machine gives your figures. Machines differ by",
             "several times: compare the calibration line before the absolute figures. The topic pages give the",
             "figures of their own benchmarks (`benchmarks/*.py`) next to what they measure.", ""]
    lines += [f"- {m}" for m in machine]
    lines += ["", "| benchmark | result |", "| --- | --- |"]
    lines += [f"| {name.strip()} | {value.replace('|', '&#124;')} |" for name, value in rows]
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__)
    p.add_argument("--quick", action="store_true", help="skip the slower rows")
    p.add_argument("--markdown", metavar="PATH", help="also write the table as a Markdown page (docs/performance.md)")
    ns = p.parse_args(argv)
    machine = _machine()
    for m in machine:
        print(m)
    rows = [bench_import(), bench_derivation(), *bench_float64(), bench_mp(), bench_gamma()]
    if not ns.quick:
        rows.append(bench_accuracy())
        rows.append(bench_dps_bound())
        rows += bench_simulator_convergence()
        rows.append(bench_gl_order())
        rows += bench_architectures()
        rows += bench_closedloop()
    width = max(len(r[0]) for r in rows)
    print(f"{'benchmark'.ljust(width)} | result")
    print(f"{'-' * width}-|-------")
    for name, value in rows:
        print(f"{name.ljust(width)} | {value}")
    if ns.markdown:
        from pathlib import Path

        Path(ns.markdown).write_text(markdown(rows, machine, ns.quick))
    return 0


if __name__ == "__main__":
    sys.exit(main())
