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
# # 05 The PID example (Section IV)
#
# A unit mass controlled by the PID of eq. `Cpid` whose integrator is the generalized HIGS
# (eq. `I`), arranged lead-HIGS-lag (eq. `divid`). See `higsym.closedloop` for the model and
# the time stepping. The element is run in both variants of `higsym.timedomain`: the regions
# as printed (`"paper"`) and the projection-based integrator (`"projection"`).

# %%
import numpy as np

from higsym.paper import plots
from higsym.paper.closedloop import ALPHAS, linear_reference, step_response

responses = [step_response(a, variant=v) for v in ("paper", "projection") for a in ALPHAS]

# %% [markdown]
# `alpha = 0` is the linear loop: the simulation against python-control's step response of
# the ideal loop (eq. `Cpid` exactly, `P = 1/s^2`):

# %%
r0 = responses[0]
print("max |y - y_control| =", np.max(np.abs(r0.y - linear_reference(r0.t))))

# %% [markdown]
# Fig. `fig.VaryAlpha` and the metrics:

# %%
plots.fig_vary_alpha(responses);

# %%
print(f"{'variant':>10} {'alpha':>6} {'overshoot %':>12} {'rise [ms]':>10} {'settling [ms]':>14} {'peak u':>10}")
for r in responses:
    print(f"{r.info['variant']:>10} {r.info['alpha']:6g} {r.overshoot:12.3f} {r.rise_time * 1e3:10.3f} "
          f"{r.settling_time * 1e3:14.3f} {r.peak_control:10.3g}")

# %% [markdown]
# The paper: "by increasing the nonlinearity of the controller, overshoot and settling time are
# decreased". It depends on the variant. With the regions as printed, the PD's impulse leaves
# H on its upper gain face (`u_H = k_h*v`, the second condition of `F_2`), and overshoot
# *rises* with alpha from 0.1 to 0.9, above the linear loop's from alpha = 0.7 on; the HIGS
# (where the variants coincide) settles fastest. With the projection form every nonlinear
# integrator has less overshoot than the linear one, but neither
# metric falls monotonically with alpha: overshoot is least near alpha = 0.4, and small alphas
# settle slower than the linear loop (alpha = 0.4 not within 50 ms); the HIGS settles fastest.
