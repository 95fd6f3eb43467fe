"""The simulation's verdict on random linear loops against their closed-loop poles.

``python benchmarks/verdicts.py [N] [seed]`` (default 300 loops, seed 1): plants of order 1 to 3 (real poles in
[-2, 0.5], resonances with damping in [-0.2, 0.8]) behind a gain in [0.1, 10], each stepped (``Loop.step``) for
8 time constants of its slowest closed-loop mode (at most 400 s); prints how often each verdict met a stable and an
unstable loop, and the median relative error of the diverging loops' growth rate against the largest pole.
"""
import collections
import sys
import warnings

import control as ct
import numpy as np

from higsym import Loop

rng = np.random.default_rng(int(sys.argv[2]) if len(sys.argv) > 2 else 1)
N = int(sys.argv[1]) if len(sys.argv) > 1 else 300
tally = collections.Counter()
rates = []
for i in range(N):
    order = rng.integers(1, 4)
    poles = []
    while len(poles) < order:
        if order - len(poles) >= 2 and rng.random() < 0.5:
            wn, z = 10 ** rng.uniform(-0.5, 0.5), rng.uniform(-0.2, 0.8)
            poles += [complex(-z * wn, wn * np.sqrt(1 - z * z)), complex(-z * wn, -wn * np.sqrt(1 - z * z))]
        else:
            poles.append(rng.uniform(-2, 0.5))
    den = np.real(np.poly(poles))
    plant = ct.tf([1.0], den)
    k = 10 ** rng.uniform(-1, 1)
    cl = ct.feedback(k * plant, 1)
    p = ct.poles(cl)
    stable, unstable = np.max(p.real) < -1e-3, np.max(p.real) > 1e-3
    slow = np.min(np.abs(p.real[np.abs(p.real) > 1e-3])) if np.any(np.abs(p.real) > 1e-3) else 1.0
    T = min(8 / slow, 400.0)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = Loop(plant, k).step(t_end=T)
    v = res.verdict
    kind = "stable" if stable else ("unstable" if unstable else "marginal")
    tally[(kind, v.state)] += 1
    if kind == "unstable" and v.state == "diverging":
        rates.append(abs(v.rate - np.max(p.real)) / np.max(p.real))
print(f"{N} random linear loops, stepped for 8 time constants of the slowest closed-loop mode")
print(f"{'poles':<10} {'verdict':<20} count")
for (kind, state), count in sorted(tally.items()):
    print(f"{kind:<10} {state:<20} {count}")
if rates:
    print(f"diverging loops' growth rate against the largest pole: median relative error {np.median(rates):.3g}")
