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
# # 13 Measured plants and the element in a digital controller
#
# Motion-control engineers design from a **measured frequency response** of their plant and run the
# controller **in discrete time**. This notebook takes the paper's PID loop (Section IV) both ways:
#
# 1. *From a measured FRF to the closed-loop harmonics*: the plant given as a
#    `control.FrequencyResponseData` (a mass-spring-damper behind a small delay, measured on 2000
#    log-spaced points with 1 % noise); `Loop` answers in the frequency domain from the data
#    (`higsym.frd`: interpolated between the data's points, with an error bound, refused beyond).
# 2. *The element in a digital controller*: `higsym.discrete.DiscreteHIGS` computed once per
#    sample, its HOSIDFs for a sine whose period is a whole number of samples, and the sampled PID
#    loop (zero-order hold, controller at 10 and 50 kHz) against the continuous one.

# %%
import math

import control as ct
import matplotlib.pyplot as plt
import numpy as np

from higsym import FractionalHIGS
from higsym.discrete import DiscreteHIGS, sampled_pid_loop
from higsym.loop import Loop, circle_criterion, pid_loop

s = ct.tf("s")
tau = 2e-5  # a 20 us delay: no rational model has its response

w = np.logspace(0, 6, 2000)
exact = np.exp(-1j * w * tau) / ((1j * w) ** 2 + 30j * w + 300**2)
rng = np.random.default_rng(1)
noisy = exact * (1 + 0.01 * (rng.standard_normal(w.size) + 1j * rng.standard_normal(w.size)) / math.sqrt(2))
measured = ct.frd(noisy, w)
model = ct.tf(*ct.pade(tau, 16)) / (s**2 + 30 * s + 300**2)   # the parametric route: a high-order Pade

fig, ax = plt.subplots(2, 1, figsize=(6.4, 4.5), sharex=True)
ax[0].loglog(w, np.abs(noisy), ".", ms=1, label="measured (1 % noise)")
ax[0].loglog(w, np.abs(exact), lw=0.8, label="exact")
ax[1].semilogx(w, np.degrees(np.unwrap(np.angle(noisy))), ".", ms=1)
ax[1].semilogx(w, np.degrees(np.unwrap(np.angle(exact))), lw=0.8)
ax[0].set_ylabel("|P|")
ax[1].set_ylabel("phase (deg)")
ax[1].set_xlabel(r"$\omega$ (rad/s)")
ax[0].legend(fontsize=8)
plt.show()

# %% [markdown]
# ## From a measured FRF to the closed-loop harmonics
#
# The controller is the paper's (the PD, the lag, the HIGS-based integrator of `pid_loop`); only
# the plant is data. The describing-function loop gain and the pseudo-sensitivity need the plant
# at the frequencies asked for; the circle criterion reads the linear part's stability from the
# data (here: an integrator behind the element, so it is not stable and nothing is certified, as for
# the model); the closed-loop HOSIDFs by harmonic balance need it at every harmonic `k*omega`.

# %%
base = pid_loop(1.0)


def with_plant(plant):
    return Loop(plant, base.element, pre=base.pre, post=base.post, parallel=base.parallel)


from_data, from_model = with_plant(measured), with_plant(model)
omega = np.logspace(2, 4.5, 40)
S_data = np.squeeze(from_data.sensitivity_df(omega).frdata)
S_model = np.squeeze(from_model.sensitivity_df(omega).frdata)
print(f"pseudo-sensitivity: max |S_DF(data) - S_DF(model)|/|S_DF(model)| = "
      f"{np.max(np.abs(S_data - S_model) / np.abs(S_model)):.2e}  (the 1 % noise)")
c = circle_criterion(from_data)
print(f"circle criterion from data: certified = {c.certified}; stability: {c.stability_from}")

# %%
ns = np.array([1, 3, 5, 7])
rows = []
for wk in 2 * math.pi * np.array([50.0, 200.0, 800.0]):
    Sd = from_data.periodic_orbit(wk, samples=256).hosidf("e", ns)
    Sm = from_model.periodic_orbit(wk, samples=256).hosidf("e", ns)
    est = from_data.interpolation_error(wk, ns)["G"]
    rows.append((wk / (2 * math.pi), np.abs(Sd), np.abs(Sd - Sm) / abs(Sm[0]), est))
print(f"{'f [Hz]':>7} {'|S_1|':>8} {'|S_3|':>8} {'|S_5|':>8} {'max|dS_n|/|S_1|':>16} {'interp. bound':>17}")
for f, S, d, est in rows:
    print(f"{f:7.0f} {S[0]:8.4f} {S[1]:8.4f} {S[2]:8.4f} {np.max(d):16.2e} {np.max(est):17.2e}")

# %% [markdown]
# The data's noise enters the answers as it is (about its 1 %); the interpolation between the
# data's points adds its own error, bounded per harmonic (`higsym.frd`: under the assumption that
# the curvature of `ln G` in `log(omega)` between samples is at most 4 times the data's own around
# them; infinite where the data do not resolve the response, and a certificate from the data then
# says so). With exact data on a grid that contains the harmonics the two routes agree to
# the solver's tolerance (`tests/test_frd.py`; the table in `benchmarks/digital.py`). The time
# domain needs a model:

# %%
try:
    from_data.step(0.05)
except ValueError as exc:
    print("refused:", exc)

# %% [markdown]
# ## The element in a digital controller
#
# `DiscreteHIGS(alpha, omega_h, k_h, T_s)` is the HIGS computed once per sample: the integrator
# by the product rule of the samples joined linearly (Tustin's rule at `alpha = 1`, the stepper's
# compressed fractional memory below), the modes by the sector (trimodal: the projection onto
# `0 <= u*e <= k_h*e**2`; bimodal: the gain mode wherever the integrator would leave it). Its
# periodic steady state is exact (the fractional memory's periodic part in closed form), so its
# HOSIDFs converge to the continuous element's at second order in `T_s`:

# %%
Ms = np.array([25, 50, 100, 200, 400, 800])
plt.figure(figsize=(5.5, 3.5))
for alpha in (1.0, 0.68):
    N_c = complex(FractionalHIGS(alpha, 1.0, 1.0).describing_function(1.0))
    err = [abs(complex(DiscreteHIGS(alpha, 1.0, 1.0, T_s=2 * math.pi / M).describing_function(1.0)) - N_c)
           / abs(N_c) for M in Ms]
    plt.loglog(Ms, err, "o-", label=rf"$\alpha = {alpha}$")
plt.loglog(Ms, 1.0 / Ms**2, "k:", label=r"$\propto T_s^2$")
plt.xlabel(r"samples per period $2\pi/(\omega T_s)$")
plt.ylabel(r"$|N_1 - N_1^{cont}|/|N_1^{cont}|$")
plt.legend(fontsize=8)
plt.show()

# %% [markdown]
# In the paper's loop at 10 kHz the 200 Hz crossover has only 50 samples per period, and the
# element's gain-mode stretch before each zero crossing (`~2*omega_h/(k_h*omega)` rad) is far
# shorter than a sample: there the discrete element leads the continuous one by about 2 degrees,
# while the hold lags by half a sample (3.6 degrees):

# %%
wc = 2 * math.pi * 200
Lc = complex(np.squeeze(base.loop_gain_df([wc]).frdata))
for Ts in (1e-4, 2e-5):
    d = sampled_pid_loop(Ts)
    Nd = complex(d.element.describing_function(wc))
    Nc = complex(base.element.describing_function(wc))
    Ld = complex(d.loop_gain_df([wc])[0])
    print(f"{1 / Ts / 1e3:3.0f} kHz: element {math.degrees(np.angle(Nd / Nc)):+.2f} deg, hold "
          f"{-math.degrees(wc * Ts / 2):+.2f} deg, whole loop gain {math.degrees(np.angle(Ld / Lc)):+.2f} deg")

# %% [markdown]
# The sampled loop: the unit mass behind a zero-order hold, the PD as a backward difference, the
# lag and the integrator by Tustin's rule, the HIGS as `DiscreteHIGS`, simulated exactly at the
# samples (the plant's ZOH discretization), against the continuous-time loop:

# %%
cont = base.step(t_end=0.04)
plt.figure(figsize=(6.4, 3.5))
plt.plot(cont.t * 1e3, cont.y, "k", lw=1.2, label="continuous")
print(f"{'loop':>14} {'overshoot [%]':>14} {'settling [ms]':>14}")
print(f"{'continuous':>14} {cont.overshoot:14.2f} {cont.settling_time * 1e3:14.3f}")
for Ts in (1e-4, 2e-5):
    r = sampled_pid_loop(Ts).step(0.04)
    plt.step(r.t * 1e3, r.y, where="post", lw=0.9, label=f"sampled, {1 / Ts / 1e3:g} kHz")
    print(f"{f'{1 / Ts / 1e3:g} kHz':>14} {r.overshoot:14.2f} {r.settling_time * 1e3:14.3f}")
plt.xlabel("t (ms)")
plt.ylabel("y")
plt.xlim(0, 25)
plt.legend(fontsize=8)
plt.show()
