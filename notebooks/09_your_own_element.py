# ---
# jupyter:
#   jupytext:
#     text_representation:
#       extension: .py
#       format_name: percent
#   kernelspec:
#     display_name: Python 3
#     language: python
#     name: python3
# ---

# %% [markdown]
# # 09 Write your own element: Clegg's reset integrator
#
# Every element of higsym honours one contract, `higsym.element.Element`: the frequency domain
# (`hosidf`), the time domain (`runner`: one input sample at a time) and stability (`sector`).
# Subclass `higsym.element.ElementBase`, define `parameters`, `hosidf` and `runner` (and `sector`
# where you know it), and the element goes through `Loop.step`, `Loop.periodic_orbit`,
# `Loop.closed_loop_hosidf`, `circle_criterion` and `hosidf_frd` with no change to higsym. The
# defaults fill in the rest: `simulate` and `simulated_harmonics` run the runner, and the orbit
# solver's periodic map simulates it to a periodic steady state with a finite-difference
# Jacobian (`higsym.periodic.SimulatedPeriodicMap`).
#
# The element here is the one the paper measures the HIGS against: Clegg's integrator,
# `dx/dt = omega_i*v`, its state reset to 0 whenever the input crosses zero, output `w = x`.
# Its runner is exact for an input linear between samples and reports each reset (`jumps`), so
# the periodic map takes the output's jumps in closed form.

# %%
import math

import control as ct
import matplotlib.pyplot as plt
import numpy as np

from higsym import HIGS
from higsym.element import ElementBase, Sector
from higsym.loop import Loop, circle_criterion, hosidf_frd
from higsym.orbit import verify_orbit


class CleggIntegrator(ElementBase):
    """Clegg's reset integrator: dx/dt = omega_i*v, x = 0 whenever v crosses zero; w = x."""

    def __init__(self, omega_i=1.0):
        self.omega_i = float(omega_i)

    def __repr__(self):
        return f"CleggIntegrator(omega_i={self.omega_i:g})"

    @property
    def parameters(self):
        return {"omega_i": self.omega_i}

    def hosidf(self, n, omega, dps=None):
        # v = sin(omega*t): w = omega_i*(sign(sin tau) - cos tau)/omega, so a_1 = -omega_i/omega and
        # b_n = 4*omega_i/(n*pi*omega) for odd n: N_1 = omega_i*(1 + 4j/pi)/(j*omega), N_n = b_n for odd n >= 3
        n, w = np.broadcast_arrays(np.asarray(n), np.asarray(omega, dtype=float))
        odd = 4 * self.omega_i / (np.pi * n * w) + 0j
        return np.where(n == 1, self.omega_i * (1 + 4j / np.pi) / (1j * w), np.where(n % 2 == 1, odd, 0j))

    def sector(self):
        return Sector(upper=math.inf)  # the reset keeps v*w >= 0

    def runner(self, h, steps, variant="paper", memory="compressed", impulse=0.0, state=None):
        return CleggRunner(self.omega_i, h, (state or {}).get("x", 0.0) + self.omega_i * impulse)


class CleggRunner:
    """One sample at a time, exact for an input linear between samples."""

    passed, mode = 0.0, 1

    def __init__(self, omega_i, h, x):
        self.omega_i, self.h, self.x, self.v, self.jumps = omega_i, h, x, None, []

    def step(self, v):
        self.jumps = []
        if self.v is not None:
            a, b, wh = self.v, v, self.omega_i * self.h
            if a * b < 0 or (b == 0 and a != 0):  # v crosses zero at the fraction theta of the step
                theta = a / (a - b)
                self.jumps = [(theta, -(self.x + wh * theta * a / 2))]  # the reset, for the FFT
                self.x = wh * (1 - theta) * b / 2
            else:
                self.x += wh * (a + b) / 2
        self.v = v
        return self.x

    def state(self):
        return {"x": self.x}


# %% [markdown]
# The describing function is the literature's `(1 + 4j/pi)/(j*omega)`: gain `1.62/omega`, phase
# lag 38.15 degrees (the paper's introduction). The simulated steady state (route 3, through the
# runner) agrees with the closed form to the sampling's second order.

# %%
C = CleggIntegrator(1.0)
N1 = complex(C.describing_function(2.0))
print(f"|N_1| * omega = {abs(N1) * 2.0:.6f}, phase = {math.degrees(math.atan2(N1.imag, N1.real)):.4f} deg")
assert abs(abs(N1) * 2.0 - abs(1 + 4j / math.pi)) < 1e-14
r = C.simulated_harmonics(2.0, 7, samples=4096)
err = np.max(np.abs(r.N - C.hosidf(np.arange(1, 8), 2.0))) / abs(N1)
print(f"simulated N_1..N_7 against the closed form: {err:.2e} of |N_1|")
assert err < 1e-6

# %% [markdown]
# The same loop around the Clegg integrator and around the HIGS, `P = 1/(s + 1)`: step
# responses (the step halved until the metrics change by less than 0.1 %).

# %%
s = ct.tf("s")
loops = {"Clegg": Loop(1 / (s + 1), C), "HIGS": Loop(1 / (s + 1), HIGS(1.0, 1.0))}
fig, ax = plt.subplots(figsize=(7, 3.4))
for name, loop in loops.items():
    res = loop.step(t_end=15.0)
    ax.plot(res.t, res.y, label=f"{name}: overshoot {res.overshoot:.2f} %")
ax.set_xlabel("$t$ (s)")
ax.set_ylabel("$y$")
ax.legend(fontsize=8);

# %% [markdown]
# Exact periodic orbits and the closed-loop HOSIDFs: the harmonic balance is solved with the
# default periodic map (the runner simulated to its periodic steady state, a finite-difference
# Jacobian), and the orbit is checked against simulations of the loop started on it. A reset
# puts a jump into `w`, and so kinks into `e` and `y` at the element's zero crossings; a
# truncated harmonic series and a sampled simulation both resolve those to first order in the
# step, so the two agree to about `1e-4` of `|S_1|` here, not to the `1e-8` of the HIGS loops
# (whose output is continuous). Below about 1.5 rad/s this loop's error grazes zero after each
# reset and is reset again (several resets per half period): the solver then reports no orbit.
# The finite-difference Jacobian costs one periodic steady state per harmonic, so Newton needs
# about 3 CPU-s a frequency here, the default budget for the search: an element of your own
# without an exact Jacobian gets a larger `budget` (CPU seconds of Newton at one frequency).

# %%
orbit = loops["Clegg"].periodic_orbit(3.0, samples=512, budget=30.0)
print("orbit residual", f"{orbit.residual:.1e}", "after", orbit.iterations, "Newton steps from", orbit.start)
check = verify_orbit(orbit, n_max=5, steps_per_period=(1024, 2048, 4096))
print("orbit against simulations (relative to |S_1|):", np.array2string(check.extrapolated, precision=2))
assert check.extrapolated[0] < 2e-4
cl = loops["Clegg"].closed_loop_hosidf(np.logspace(0.3, 1.3, 6), n_max=5, samples=256, progress=False, budget=30.0)
print("|S_DF - S_1|/|S_1|:", np.array2string(cl.df_error, precision=2))
cl.plot(n=(1, 3, 5));

# %% [markdown]
# Stability: the reset keeps `v*w >= 0`, the infinite sector. The circle criterion for it asks
# that the loop seen by the element be output strictly passive, `Re(1/G) > 0`: here `1/G = 1 + s`.
# The describing function as a python-control `FrequencyResponseData` closes the tour.

# %%
cc = circle_criterion(loops["Clegg"])
print("certified:", cc.certified, " margin:", round(cc.margin, 6))
assert cc.certified and abs(cc.margin - 1) < 1e-6
frd = hosidf_frd(C, np.logspace(-1, 1, 5))
print(frd)
